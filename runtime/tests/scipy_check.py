#!/usr/bin/env python3
"""Cross-check for runtime/tests/scipy_check.rs: integrate a stamped linear model with SciPy.

    scipy_check.py MODEL.json T_END OUT.csv

MODEL.json is `StateSpace::to_json()` (the form of `cellc matrices --format json`: "A",
"B", "C", "D" as {"shape": [rows, cols], "entries": [[i, j, v], ...]}, "outputs") plus
"u", the input values of a step at t = 0, and optionally "x0" (default 0) and "samples"
(the number of output intervals, default 200). Integrates dx/dt = A x + B u with
scipy.integrate.solve_ivp(method="RK45", rtol=1e-10, atol=1e-12) and writes
Y = C x + D u at t_k = k * T_END / samples, k = 0..samples, as CSV: t,<outputs...>.
"""

import csv
import json
import sys

import numpy as np
from scipy.integrate import solve_ivp


def dense(m):
    rows, cols = m["shape"]
    out = np.zeros((rows, cols))
    for i, j, v in m["entries"]:
        out[i, j] = v
    return out


def main(argv):
    if len(argv) != 4:
        sys.exit(f"usage: {argv[0]} MODEL.json T_END OUT.csv")
    with open(argv[1]) as f:
        model = json.load(f)
    t_end = float(argv[2])
    a, b, c, d = (dense(model[k]) for k in ("A", "B", "C", "D"))
    u = np.asarray(model["u"], dtype=float)
    if u.shape != (b.shape[1],):
        sys.exit(f"'u' has {u.size} values; the model has {b.shape[1]} inputs")
    x0 = np.asarray(model.get("x0", np.zeros(a.shape[0])), dtype=float)
    samples = int(model.get("samples", 200))
    t_eval = np.arange(samples + 1) * (t_end / samples)
    t_eval[-1] = t_end
    bu = b @ u
    sol = solve_ivp(
        lambda t, x: a @ x + bu,
        (0.0, t_end),
        x0,
        method="RK45",
        rtol=1e-10,
        atol=1e-12,
        t_eval=t_eval,
    )
    if not sol.success:
        sys.exit(f"solve_ivp failed: {sol.message}")
    y = c @ sol.y + (d @ u)[:, None]
    with open(argv[3], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t", *model["outputs"]])
        for k, t in enumerate(sol.t):
            w.writerow([repr(float(t)), *(repr(float(v)) for v in y[:, k])])
    print(f"scipy RK45: {sol.nfev} evaluations, {len(sol.t)} samples", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv)
