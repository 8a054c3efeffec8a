"""Time per step of SciPy's solve_ivp (RK45) on a cellarray model's matrices.

Usage: python scipy_step.py model.json  → prints seconds per accepted RK45 step.
The model is `cellc matrices` JSON; input 4 (the first control) is held at 1. Steps are
forced to a fixed size (first_step = max_step, huge tolerances) so that every step does the
same work as one RK4 step of the Rust side (RK45 uses 6 evaluations per step, RK4 4; both
are reported per step).
"""
import json
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.sparse import csr_matrix


def sparse(m):
    rows, cols = m["shape"]
    e = np.array(m["entries"], dtype=float).reshape(-1, 3)
    return csr_matrix((e[:, 2], (e[:, 0].astype(int), e[:, 1].astype(int))), shape=(rows, cols))


def main():
    model = json.load(open(sys.argv[1]))
    a, b = sparse(model["A"]), sparse(model["B"])
    u = np.zeros(b.shape[1])
    u[4] = 1.0
    bu = b @ u
    n = a.shape[0]

    def f(t, x):
        return a @ x + bu

    h, steps = 1e-5, 2000
    best = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        sol = solve_ivp(f, (0.0, h * steps), np.zeros(n), method="RK45", first_step=h, max_step=h, rtol=1e3, atol=1e3)
        dt = time.perf_counter() - t0
        best = min(best, dt / max(len(sol.t) - 1, 1))
    print(best)


if __name__ == "__main__":
    main()
