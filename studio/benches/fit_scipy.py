"""`Model.fit` against SciPy's `least_squares` on the same problems, in the same run: each
problem's optimum (relative difference of the parameters), wall time and model runs, for
`Model.fit` with sensitivities, `Model.fit` with differences of whole runs, and
`scipy.optimize.least_squares` (trust-region reflective, its own 2-point differences) over
runs of `Model.simulate`; the time of one plain `Model.simulate` run is the baseline.

    python studio/benches/fit_scipy.py [--rounds 3]

Problems: examples/tunable.cell's TunedBench (the load's stiffness and the array's k from the
tip position, noise 2e-5), and a Haeufle muscle's Fmax and lCEopt from a noisy force trace
(studio/tests/models/fit_muscle.cell, the fit tests' model).
"""

import argparse
import pathlib
import statistics
import time
from typing import Any, Callable, Dict, List, Tuple

import numpy as np
from scipy.optimize import least_squares

import cellarray as ca

ROOT = pathlib.Path(__file__).resolve().parents[2]


def tuned() -> Tuple[ca.Model, Dict[str, Any]]:
    m = ca.load(ROOT / "examples" / "tunable.cell", "TunedBench")
    run = dict(t_end=0.2, dt=1e-4, every=20, all_inputs="step(0.01, 1)")
    return m, dict(
        run=run, output="x", noise=2e-5, truth={"kload": 30.0, "act.k": 50.0},
        start={"kload": (20.0, 1.0, 100.0), "act.k": (60.0, 1.0, 200.0)},
        fit=dict(dt=1e-4, all_inputs="step(0.01, 1)", columns=["x"]),
    )


def muscle() -> Tuple[ca.Model, Dict[str, Any]]:
    m = ca.load(ROOT / "studio" / "tests" / "models" / "fit_muscle.cell", "MEF_fit")
    inputs = {"u[1]": "1", "zR": "sine(0.01, 2, 0)", "vR": "sine(0.12566370614359174, 2, 1.5707963267948966)"}
    run = dict(t_end=0.5, dt=1e-3, every=10, inputs=inputs)
    return m, dict(
        run=run, output="F_L", noise=5.0, truth={"Fmax": 1420.0, "lCEopt": 0.092},
        start={"Fmax": (1200.0, 500.0, 3000.0), "lCEopt": (0.1, 0.06, 0.15)},
        fit=dict(dt=1e-3, method="rk4", inputs=inputs, columns=["F_L"]),
    )


def timed(f: Callable[[], Any], rounds: int) -> Tuple[float, Any]:
    ts, out = [], None
    for _ in range(rounds):
        t0 = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args()
    for name, make in [("TunedBench kload, act.k", tuned), ("Haeufle MEF Fmax, lCEopt", muscle)]:
        m, pb = make()
        run, out = pb["run"], pb["output"]
        clean = m.simulate(**run)
        rng = np.random.default_rng(1)
        y = clean[out] + pb["noise"] * rng.standard_normal(clean.t.size)
        data = {"t": clean.t, out: y}
        names = list(pb["start"])
        base, _ = timed(lambda: m.simulate(**run), args.rounds)
        rows: List[Tuple[str, float, int, np.ndarray]] = []
        for how, diff in [("Model.fit, sensitivities", False), ("Model.fit, differences", True)]:
            t, rep = timed(lambda: m.fit(data, pb["start"], differences=diff, sigma={out: pb["noise"]}, **pb["fit"]), args.rounds)
            rows.append((how, t, rep["runs"], np.array([v["value"] for v in rep["variables"]])))
        calls = [0]

        def residuals(x: np.ndarray) -> np.ndarray:
            calls[0] += 1
            r = m.simulate(**run, params=dict(zip(names, x)))
            res: np.ndarray = (r[out] - y) / pb["noise"]
            return res

        x0 = np.array([pb["start"][n][0] for n in names])
        lo = [pb["start"][n][1] for n in names]
        hi = [pb["start"][n][2] for n in names]
        calls[0] = 0
        t, ref = timed(lambda: least_squares(residuals, x0, bounds=(lo, hi), xtol=1e-14, ftol=1e-14, gtol=1e-14), args.rounds)
        rows.append(("scipy least_squares", t, calls[0] // args.rounds, ref.x))
        print(f"## {name}: one plain run {base * 1e3:.2f} ms (the baseline)")
        print("| solver | wall time | × one run | model runs | max relative difference from scipy |")
        print("|---|---:|---:|---:|---:|")
        for how, t, runs, x in rows:
            rel = float(np.max(np.abs(x / ref.x - 1)))
            print(f"| {how} | {t * 1e3:.1f} ms | {t / base:.1f} | {runs} | {rel:.1e} |")
        print()


if __name__ == "__main__":
    main()
