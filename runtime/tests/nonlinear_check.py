#!/usr/bin/env python3
"""Cross-check for runtime/tests/nonlinear_examples.rs: the thesis's §5.4.2 non-linear array
(examples/stiffening.cell), with its right-hand side written out here by hand from the
physics, not from the compiler's matrices or remainders.

    nonlinear_check.py F T_ON T_OFF T_END SAMPLES OUT.csv

Four cells in series between two fixed ends, inner masses m2..m4 at positions p2..p4 (the
ends p1 = p5 = 0). Cell i spans nodes i..i+1: a spring-damper (k1 ∥ b1, stretch a), the
stiffening spring K_nl·X·|X| with the actuator force theta across it, a spring-damper
(k2 ∥ b2, stretch c); massless internal nodes, so all three carry one tension
f = K_nl·X·|X| + theta with X = (p_{i+1} - p_i) - a - c, and
    da/dt = (f - k1·a)/b1,   dc/dt = (f - k2·c)/b2,
    m_j dv_j/dt = f_j - f_{j-1}   (cell j-1 pulls mass j left, cell j pulls it right).
theta(t) is the SMA profile of thesis §6.2.3: F/(1 + exp(-5(t - t_on) + 6)) before t_off,
F·(1 - 1/(1 + exp(-5(t - t_off) + 6))) after; the two pieces are integrated separately.
Integrated with scipy.integrate.solve_ivp(method="DOP853", rtol=1e-12, atol=1e-15);
writes t and every state, named as `cellc matrices` names them, at t_k = k·T_END/SAMPLES.
"""

import csv
import math
import sys

import numpy as np
from scipy.integrate import solve_ivp

# examples/stiffening.cell, copied by hand: defaults, then the overrides of cells 2 and 4
CELLS = [dict(k1=400.0, b1=5.0, k2=400.0, b2=5.0, knl=1.0e5) for _ in range(4)]
CELLS[1].update(knl=2.0e5, b1=3.0)
CELLS[3].update(k2=300.0)
MASSES = [0.02, 0.01, 0.01]  # inner masses 2..4 (masses 1 and 5 are the ends); mass 2 overridden


def theta(t, f, t_on, t_off):
    if t < t_off:
        return f / (1.0 + math.exp(-5.0 * (t - t_on) + 6.0))
    return f * (1.0 - 1.0 / (1.0 + math.exp(-5.0 * (t - t_off) + 6.0)))


def rhs(t, y, sig):
    p = np.concatenate(([0.0], y[0:3], [0.0]))  # node positions, ends fixed
    v = y[3:6]
    a = y[6:10]
    c = y[10:14]
    th = theta(t, *sig)
    f = np.empty(4)
    for i, cell in enumerate(CELLS):
        x = (p[i + 1] - p[i]) - a[i] - c[i]
        f[i] = cell["knl"] * x * abs(x) + th
    dy = np.empty(14)
    dy[0:3] = v
    for j in range(3):
        dy[3 + j] = (f[j + 1] - f[j]) / MASSES[j]
    for i, cell in enumerate(CELLS):
        dy[6 + i] = (f[i] - cell["k1"] * a[i]) / cell["b1"]
        dy[10 + i] = (f[i] - cell["k2"] * c[i]) / cell["b2"]
    return dy


def main(argv):
    if len(argv) != 7:
        sys.exit(f"usage: {argv[0]} F T_ON T_OFF T_END SAMPLES OUT.csv")
    f, t_on, t_off, t_end = (float(v) for v in argv[1:5])
    samples = int(argv[5])
    t_eval = np.arange(samples + 1) * (t_end / samples)
    t_eval[-1] = t_end
    sig = (f, t_on, t_off)
    y = np.zeros(14)
    ts, ys = [], []
    for lo, hi in ((0.0, min(t_off, t_end)), (min(t_off, t_end), t_end)):
        if hi <= lo:
            continue
        last = hi == t_end
        pts = t_eval[(t_eval >= lo) & ((t_eval <= hi) if last else (t_eval < hi))]
        sol = solve_ivp(rhs, (lo, hi), y, method="DOP853", rtol=1e-12, atol=1e-15,
                        t_eval=pts, dense_output=True, args=(sig,))
        if not sol.success:
            sys.exit(f"solve_ivp failed: {sol.message}")
        ts.extend(sol.t)
        ys.extend(sol.y.T)
        y = sol.sol(hi)
    names = ["p2", "p3", "p4", "v2", "v3", "v4"]
    names += [f"a[{i}]" for i in range(1, 5)] + [f"c[{i}]" for i in range(1, 5)]
    with open(argv[6], "w", newline="") as out:
        w = csv.writer(out)
        w.writerow(["t", *names])
        for t, row in zip(ts, ys):
            w.writerow([repr(float(t)), *(repr(float(v)) for v in row)])


if __name__ == "__main__":
    main(sys.argv)
