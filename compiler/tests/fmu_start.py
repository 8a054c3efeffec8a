#!/usr/bin/env python3
"""Start values of an FMU's states, and its joint-limit warnings, with fmpy, for
compiler/tests/fmu_start.rs.

Usage: fmu_start.py CONFIG.json

CONFIG holds {"work": DIR, "name", "fmu", "start_values": {state or input: value},
"stop_time", "interval", "variables": [names], "out": PATH}. The FMU is compiled as
fmu_check.py compiles it, then simulated with `simulate_fmu(start_values=…)` as
Co-Simulation and as Model Exchange (CVode), each with a logger that keeps what the FMU
logs. Writes to PATH {"cs": [[time, variables…]…], "me": […], "cs_log": [[status,
message]…], "me_log": […]}.
"""

import json
import os
import sys

from fmpy import simulate_fmu

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fmu_check import compile_fmu  # noqa: E402


def main():
    with open(sys.argv[1]) as f:
        cfg = json.load(f)
    compiled, _ = compile_fmu(cfg, cfg["work"])
    out = {}
    for kind, fmi_type in (("cs", "CoSimulation"), ("me", "ModelExchange")):
        log = []

        def logger(env, instance, status, category, message, log=log):
            log.append([status, message.decode("utf-8", "replace")])

        extra = {"relative_tolerance": 1e-10} if kind == "me" else {}
        r = simulate_fmu(
            compiled,
            fmi_type=fmi_type,
            stop_time=cfg["stop_time"],
            output_interval=cfg["interval"],
            start_values=cfg["start_values"],
            output=cfg["variables"],
            logger=logger,
            **extra,
        )
        out[kind] = [[float(row[n]) for n in ["time"] + cfg["variables"]] for row in r]
        out[f"{kind}_log"] = log
    with open(cfg["out"], "w") as f:
        json.dump(out, f)
    print(f"{cfg['name']}: CS {len(out['cs'])} and ME {len(out['me'])} samples")


if __name__ == "__main__":
    main()
