#!/usr/bin/env python3
"""Evaluate a compiled FMU's derivatives and outputs at given states (Model Exchange), for
compiler/tests/codegen_mechanism.rs.

Usage: fmu_eval.py CONFIG.json

CONFIG holds {"unzipdir": the extracted FMU with its binary (as fmu_check.py leaves it),
"inputs": {name: value}, "outputs": [names], "t": time, "states": [[x…]…], "out": PATH}.
Writes to PATH a JSON list with, per state, its derivatives then the outputs.
"""

import ctypes
import json
import sys

from fmpy import read_model_description
from fmpy.fmi2 import FMU2Model


def main():
    with open(sys.argv[1]) as f:
        cfg = json.load(f)
    md = read_model_description(cfg["unzipdir"])
    vr = {v.name: v.valueReference for v in md.modelVariables}
    nx = len(md.derivatives)
    m = FMU2Model(
        guid=md.guid,
        unzipDirectory=cfg["unzipdir"],
        modelIdentifier=md.modelExchange.modelIdentifier,
        instanceName="eval",
    )
    m.instantiate()
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    inputs = cfg["inputs"]
    m.setReal([vr[n] for n in inputs], [float(v) for v in inputs.values()])
    m.exitInitializationMode()
    m.enterContinuousTimeMode()
    result = []
    out_refs = [vr[n] for n in cfg["outputs"]]
    for x in cfg["states"]:
        if len(x) != nx:
            print(f"FAIL: a state of {len(x)} values for {nx} states", file=sys.stderr)
            sys.exit(1)
        m.setTime(float(cfg["t"]))
        m.setContinuousStates((ctypes.c_double * nx)(*x), nx)
        dx = (ctypes.c_double * nx)()
        m.getDerivatives(dx, nx)
        result.append(list(dx) + m.getReal(out_refs))
    m.terminate()
    m.freeInstance()
    with open(cfg["out"], "w") as f:
        json.dump(result, f)
    print(f"{len(result)} evaluations")


if __name__ == "__main__":
    main()
