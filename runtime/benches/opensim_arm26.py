#!/usr/bin/env python3
"""Forward simulation of OpenSim's arm26 model, timed: the peer figure for the arm benchmark.

What it measures
----------------
OpenSim's classic arm26 model (2 degrees of freedom, shoulder elevation and elbow flexion;
6 Thelen 2003 muscle-tendon units -- not the Haeufle muscles of cellarray's Arm26, so the
two models are comparable in size and kind, not in their muscles) is simulated forward for
--t-end seconds (default 10 s) from its default posture (both coordinates 0, at rest), the
muscles in equilibrium at the start (Model.equilibrateMuscles), every muscle driven by a
PrescribedController with a constant excitation (default 0.5). The integrator is the
OpenSim Manager's default (Runge-Kutta-Merson, error-controlled) at each requested accuracy
(default 1e-5 and 1e-3). For each accuracy the model is set up afresh --repeats times
(default 3); only Manager.integrate() is timed (wall clock, time.perf_counter), and the best
(smallest) of the repeats is reported with the real-time factor t_end / wall_s (> 1: faster
than real time).

What the default workload does: with all six muscles at 0.5 the triceps heads win, and the
arm settles within about 2 s to a held posture (shoulder -0.18 rad, elbow -0.545 rad: beyond
the elbow's range 0 ... 2.27 rad, which the model does not enforce -- its coordinates are not
clamped and it has no limit forces), so most of the 10 s is a static hold and the integrator
takes long steps. A time-varying excitation (flexors against extensors) would keep the arm
moving, but with no joint limits it swings the elbow through whole turns, and some such
runs make the integrator crawl; so the benchmark keeps the constant excitation.

Output: one JSON object per line and accuracy, e.g.
    {"accuracy": 1e-05, "wall_s": 5.1, "realtime_factor": 1.96, "t_end": 10.0,
     "excitation": 0.5, "repeats": 3, "walls_s": [...], "integrator": "RungeKuttaMerson",
     "final": {"r_shoulder_elev": ..., "r_elbow_flex": ...}, "opensim": "4.6-..."}
("final": the coordinates in rad at t_end, to see that every run did the same simulation.)

Usage
-----
    runtime/benches/opensim_setup.sh          # once: target/bench-venv with opensim 4.6
    target/bench-venv/bin/python runtime/benches/opensim_arm26.py --model PATH/arm26.osim
    CELLARRAY_OPENSIM_ARM26=PATH/arm26.osim target/bench-venv/bin/python runtime/benches/opensim_arm26.py
    options: --accuracy 1e-5 --accuracy 1e-3 (repeatable), --t-end 10, --excitation 0.5,
             --repeats 3

Exit codes: 0 ok; 1 bad arguments or a failed simulation; 3 skipped: no model path given
(neither --model nor CELLARRAY_OPENSIM_ARM26), the file does not exist, or the opensim
package is not importable (run opensim_setup.sh) -- with a message on stderr saying which.
"""

import argparse
import json
import math
import os
import sys
import time

SKIPPED = 3
ENV = "CELLARRAY_OPENSIM_ARM26"


def simulate(osim, path, accuracy, t_end, excitation):
    """One run: returns (wall seconds of integrate(), final coordinate values)."""
    model = osim.Model(path)
    ctrl = osim.PrescribedController()
    ctrl.setName("constant_excitation")
    muscles = model.getMuscles()
    for i in range(muscles.getSize()):
        m = muscles.get(i)
        ctrl.addActuator(m)
        ctrl.prescribeControlForActuator(m.getName(), osim.Constant(excitation))
    model.addController(ctrl)
    state = model.initSystem()
    model.equilibrateMuscles(state)
    manager = osim.Manager(model)
    manager.setIntegratorAccuracy(accuracy)
    state.setTime(0.0)
    manager.initialize(state)
    t0 = time.perf_counter()
    final = manager.integrate(t_end)
    wall = time.perf_counter() - t0
    coords = model.getCoordinateSet()
    values = {coords.get(i).getName(): coords.get(i).getValue(final) for i in range(coords.getSize())}
    return wall, values


def main(argv=None):
    ap = argparse.ArgumentParser(description="Time OpenSim's arm26 forward simulation.")
    ap.add_argument("--model", default=None, help="path of arm26.osim (else $%s)" % ENV)
    ap.add_argument("--accuracy", type=float, action="append", default=None,
                    help="integrator accuracy (repeatable; default 1e-5 and 1e-3)")
    ap.add_argument("--t-end", type=float, default=10.0, help="simulated time, s")
    ap.add_argument("--excitation", type=float, default=0.5, help="constant, every muscle")
    ap.add_argument("--repeats", type=int, default=3, help="runs per accuracy (best is kept)")
    a = ap.parse_args(argv)

    path = a.model or os.environ.get(ENV)
    if not path:
        print("opensim_arm26: skipped: no model; pass --model PATH or set %s to the path of "
              "OpenSim's arm26.osim" % ENV, file=sys.stderr)
        return SKIPPED
    if not os.path.isfile(path):
        print("opensim_arm26: skipped: model file %s does not exist (from %s)"
              % (path, "--model" if a.model else ENV), file=sys.stderr)
        return SKIPPED
    accuracies = a.accuracy or [1e-5, 1e-3]
    if not all(x > 0 and math.isfinite(x) for x in accuracies):
        print("opensim_arm26: error: --accuracy must be positive", file=sys.stderr)
        return 1
    if not (a.t_end > 0 and math.isfinite(a.t_end)) or a.repeats < 1:
        print("opensim_arm26: error: --t-end must be positive and --repeats at least 1",
              file=sys.stderr)
        return 1
    if not (0.0 <= a.excitation <= 1.0):
        print("opensim_arm26: error: --excitation must be in [0, 1]", file=sys.stderr)
        return 1
    try:
        import opensim as osim
    except ImportError as e:
        print("opensim_arm26: skipped: cannot import opensim (%s); run "
              "runtime/benches/opensim_setup.sh and use target/bench-venv/bin/python" % e,
              file=sys.stderr)
        return SKIPPED
    # errors only: the model's mesh files (.vtp, display only) are not needed and not shipped;
    # and no opensim.log in the working directory
    osim.Logger.setLevelString("error")
    osim.Logger.removeFileSink()

    for acc in accuracies:
        walls = []
        final = None
        for _ in range(a.repeats):
            try:
                wall, final = simulate(osim, path, acc, a.t_end, a.excitation)
            except Exception as e:  # OpenSim raises RuntimeError with its own message
                print("opensim_arm26: error: simulation failed at accuracy %g: %s" % (acc, e),
                      file=sys.stderr)
                return 1
            walls.append(wall)
        best = min(walls)
        print(json.dumps({
            "accuracy": acc,
            "wall_s": best,
            "realtime_factor": a.t_end / best,
            "t_end": a.t_end,
            "excitation": a.excitation,
            "repeats": a.repeats,
            "walls_s": walls,
            "integrator": "RungeKuttaMerson",
            "final": final,
            "opensim": osim.GetVersion(),
        }), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
