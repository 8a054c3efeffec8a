"""Time per step of SciPy's solve_ivp (RK45) on a cellarray model's matrices.

Usage: python scipy_step.py model.json  → prints two numbers, seconds per accepted RK45
step with the matrices as scipy.sparse CSR and as dense numpy arrays.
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

    dense = a.toarray()

    def sparse_rhs(t, x):
        return a @ x + bu

    def dense_rhs(t, x):
        return dense @ x + bu

    h = 1e-5
    out = []
    for f, steps in [(sparse_rhs, 2000), (dense_rhs, 200)]:
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            sol = solve_ivp(f, (0.0, h * steps), np.zeros(n), method="RK45", first_step=h, max_step=h, rtol=1e3, atol=1e3)
            dt = time.perf_counter() - t0
            best = min(best, dt / max(len(sol.t) - 1, 1))
        out.append(best)
    print(out[0], out[1])


if __name__ == "__main__":
    main()
