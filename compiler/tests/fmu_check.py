#!/usr/bin/env python3
"""FMU checks with fmpy for compiler/tests/fmu.rs.

Usage: fmu_check.py CONFIG.json

CONFIG holds {"work": DIR, "fmus": [{"name", "fmu", "start_values": {input or tunable param: value},
"other_inputs": {input: value}, "stop_time", "cs_interval", "me_interval", "variables"}]}.
For each FMU:

1. `fmpy.validation.validate_fmu` must report no problem (source FMU and compiled FMU);
2. compile the platform binary with `fmpy.build.build_platform_binary` (what `fmpy compile`
   does; cmake comes from the venv), all warnings on and warnings as errors;
3. `simulate_fmu` as Model Exchange (CVode, relative tolerance 1e-12) and as Co-Simulation
   (output interval `cs_interval`), the inputs held at `start_values`; the results go to
   DIR/<name>_me.csv and DIR/<name>_cs.csv (header `time,<variables>`);
4. two instances of the one FMU in this process (`fmpy.fmi2.FMU2Slave`), with different
   inputs (`start_values` and `other_inputs`), stepped interleaved, must each give exactly
   what a single instance gives alone;
5. impossible calls are refused with fmi2Error and a message through the instance's logger,
   and leave the instance usable: `fmi2DoStep` with a step of NaN, +inf or 1e308, from a NaN
   point or from a point before the current time; `fmi2SetupExperiment` and `fmi2SetTime`
   with a NaN time; `fmi2SetContinuousStates` with a NaN or infinite state.

Prints one summary line per FMU; exits non-zero with a message on any failure.
"""

import ctypes
import json
import math
import os
import sys

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.build import build_platform_binary
from fmpy import fmi2
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.logging import addLoggerProxy
from fmpy.util import create_zip_archive
from fmpy.validation import validate_fmu


def fail(message):
    print(f"FAIL: {message}", file=sys.stderr)
    sys.exit(1)


def validate(path):
    problems = validate_fmu(path)
    if problems:
        fail(f"validate_fmu({path}) reports {len(problems)} problem(s):\n" + "\n".join(problems))


def write_csv(path, names, result):
    with open(path, "w") as f:
        f.write(",".join(["time"] + names) + "\n")
        for row in result:
            f.write(",".join(repr(float(row[n])) for n in ["time"] + names) + "\n")


def compile_fmu(spec, work):
    """Extract, build the binary, zip again; returns (compiled .fmu, extracted directory)."""
    name = spec["name"]
    unzipdir = os.path.join(work, f"{name}_unzipped")
    build_dir = os.path.join(work, f"{name}_build")
    os.makedirs(build_dir, exist_ok=True)
    extract(spec["fmu"], unzipdir=unzipdir)
    build_platform_binary(
        unzipdir=unzipdir,
        build_dir=build_dir,
        all_warnings=True,
        cmake_options={"CMAKE_COMPILE_WARNING_AS_ERROR:BOOL": "ON"},
    )
    compiled = os.path.join(work, f"{name}_compiled.fmu")
    create_zip_archive(compiled, unzipdir)
    return compiled, unzipdir


def instances(unzipdir, md, inputs_list, names, steps, dt, interleaved):
    """Run one CS instance per input set; interleaved: all instantiated first, stepped in
    turn. Returns one array (steps x names) per instance."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    refs = [vr[n] for n in names]
    slaves = []

    def start(k, inputs):
        s = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=f"instance{k}",
        )
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([vr[n] for n in inputs], [float(v) for v in inputs.values()])
        s.exitInitializationMode()
        return s

    def stop(s):
        s.terminate()
        s.freeInstance()

    out = [[] for _ in inputs_list]
    if interleaved:
        slaves = [start(k, inputs) for k, inputs in enumerate(inputs_list)]
        for step in range(steps):
            for k, s in enumerate(slaves):
                s.doStep(currentCommunicationPoint=step * dt, communicationStepSize=dt)
                out[k].append(s.getReal(refs))
        for s in slaves:
            stop(s)
    else:
        for k, inputs in enumerate(inputs_list):
            s = start(k, inputs)
            for step in range(steps):
                s.doStep(currentCommunicationPoint=step * dt, communicationStepSize=dt)
                out[k].append(s.getReal(refs))
            stop(s)
    return [np.array(o) for o in out]


def refused(name, unzipdir, md, what, slave, setup, call, expect):
    """A fresh instance (CS if slave, else ME), `setup(instance)`, then `call(instance)`
    must raise fmi2Error with a logged error message containing `expect`; the instance must
    still take a valid call afterwards (a unit step in CS, a derivative evaluation in ME)."""
    log = []

    def logger(env, instance, status, category, message):
        log.append((status, message.decode("utf-8", "replace")))

    callbacks = fmi2.fmi2CallbackFunctions()
    callbacks.logger = fmi2.fmi2CallbackLoggerTYPE(logger)
    callbacks.allocateMemory = fmi2.fmi2CallbackAllocateMemoryTYPE(fmi2.calloc)
    callbacks.freeMemory = fmi2.fmi2CallbackFreeMemoryTYPE(fmi2.free)
    addLoggerProxy(ctypes.byref(callbacks))
    kind = FMU2Slave if slave else FMU2Model
    ident = (md.coSimulation if slave else md.modelExchange).modelIdentifier
    f = kind(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=ident, instanceName="refusals")
    f.instantiate(callbacks=callbacks)
    try:
        setup(f)
        try:
            call(f)
        except FMICallException as e:
            if e.status != fmi2.fmi2Error:
                fail(f"{name}: {what} returned status {e.status}, not fmi2Error")
        else:
            fail(f"{name}: {what} was accepted (fmi2OK); it must return fmi2Error")
        errors = [m for s, m in log if s == fmi2.fmi2Error]
        if not any(expect in m for m in errors):
            fail(f"{name}: {what}: no logged error containing {expect!r}; the log: {log}")
        # still usable
        if slave:
            if setup is no_setup:
                f.setupExperiment(startTime=0.0)
                f.enterInitializationMode()
                f.exitInitializationMode()
                f.t_now = 0.0
            f.doStep(currentCommunicationPoint=f.t_now, communicationStepSize=1e-3)
        else:
            nx = len(md.derivatives)
            f.getDerivatives((fmi2.fmi2Real * max(nx, 1))(), nx)
    finally:
        f.freeInstance()


def no_setup(f):
    pass


def refusals(name, unzipdir, md):
    nx = len(md.derivatives)

    def cs_running(t0):
        def setup(f):
            f.setupExperiment(startTime=t0)
            f.enterInitializationMode()
            f.exitInitializationMode()
            f.t_now = t0
        return setup

    def me_running(f):
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        f.enterContinuousTimeMode()

    def stepped(f):
        cs_running(0.0)(f)
        f.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
        f.t_now = 0.01

    cases = [
        ("fmi2DoStep(0, NaN)", True, cs_running(0.0),
         lambda f: f.doStep(currentCommunicationPoint=0.0, communicationStepSize=math.nan),
         "positive and finite"),
        ("fmi2DoStep(0, +inf)", True, cs_running(0.0),
         lambda f: f.doStep(currentCommunicationPoint=0.0, communicationStepSize=math.inf),
         "positive and finite"),
        ("fmi2DoStep(0, 1e308)", True, cs_running(0.0),
         lambda f: f.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e308),
         "sub-steps"),
        ("fmi2DoStep(NaN, 1e-3)", True, cs_running(0.0),
         lambda f: f.doStep(currentCommunicationPoint=math.nan, communicationStepSize=1e-3),
         "must be finite"),
        ("fmi2DoStep back to 0 after a step to 0.01", True, stepped,
         lambda f: f.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3),
         "goes back"),
        ("fmi2DoStep from 0 with start time 1", True, cs_running(1.0),
         lambda f: f.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3),
         "goes back"),
        ("fmi2SetupExperiment(NaN)", True, no_setup,
         lambda f: f.setupExperiment(startTime=math.nan),
         "start time must be finite"),
        ("fmi2SetTime(NaN)", False, me_running, lambda f: f.setTime(math.nan),
         "time must be finite"),
    ]
    for bad in (math.nan, math.inf, -math.inf) if nx > 0 else ():
        x = [0.0] * nx
        x[nx - 1] = bad
        cases.append((
            f"fmi2SetContinuousStates with a state {bad}", False, me_running,
            lambda f, x=x: f.setContinuousStates((fmi2.fmi2Real * nx)(*x), nx),
            "NaN or infinite",
        ))
    for what, slave, setup, call, expect in cases:
        refused(name, unzipdir, md, what, slave, setup, call, expect)
    return len(cases)


def check(spec, work):
    name = spec["name"]
    validate(spec["fmu"])
    compiled, unzipdir = compile_fmu(spec, work)
    validate(compiled)
    md = read_model_description(compiled)
    names = spec["variables"]
    known = {v.name for v in md.modelVariables}
    missing = [n for n in names + list(spec["start_values"]) if n not in known]
    if missing:
        fail(f"{name}: the FMU has no variables {missing}; it has {sorted(known)}")

    me = simulate_fmu(
        compiled,
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=1e-12,
        stop_time=spec["stop_time"],
        output_interval=spec["me_interval"],
        start_values=spec["start_values"],
        output=names,
    )
    write_csv(os.path.join(work, f"{name}_me.csv"), names, me)
    cs = simulate_fmu(
        compiled,
        fmi_type="CoSimulation",
        stop_time=spec["stop_time"],
        output_interval=spec["cs_interval"],
        start_values=spec["start_values"],
        output=names,
    )
    write_csv(os.path.join(work, f"{name}_cs.csv"), names, cs)

    # two instances in one process do not interfere
    inputs_list = [spec["start_values"], spec["other_inputs"]]
    steps = int(round(spec["stop_time"] / spec["cs_interval"] / 4))
    dt = spec["cs_interval"]
    alone = instances(unzipdir, md, inputs_list, names, steps, dt, interleaved=False)
    together = instances(unzipdir, md, inputs_list, names, steps, dt, interleaved=True)
    for k in range(len(inputs_list)):
        if not np.array_equal(alone[k], together[k]):
            worst = np.max(np.abs(alone[k] - together[k]))
            fail(f"{name}: instance {k} run next to another differs from its run alone by {worst:e}")
    if np.array_equal(alone[0], alone[1]):
        fail(f"{name}: the two input sets give the same run; the interference check is vacuous")
    n_refused = refusals(name, unzipdir, md)
    print(
        f"{name}: validate_fmu clean; compiled; ME {len(me)} and CS {len(cs)} samples; "
        f"two interleaved instances each equal their single runs over {steps} steps; "
        f"{n_refused} impossible calls refused"
    )


def main():
    if len(sys.argv) != 2:
        fail("usage: fmu_check.py CONFIG.json")
    with open(sys.argv[1]) as f:
        config = json.load(f)
    for spec in config["fmus"]:
        check(spec, config["work"])


if __name__ == "__main__":
    main()
