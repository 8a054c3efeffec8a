"""The Python half of the Python-overhead benchmark, from Python alone: the 1,000-cell
benchmark model (runtime/benches/models/big1000.cell) simulated with RK4 at dt = 1e-4 over
4 s through ``cellarray.Model.simulate``, as `cargo bench -p cellarray --bench
python_overhead` runs it against the runtime. Prints each round's time and the median.

    python runtime/benches/python_overhead.py [--rounds 7]
"""

import argparse
import pathlib
import statistics
import time

import cellarray as ca

MODEL = pathlib.Path(__file__).resolve().parent / "models" / "big1000.cell"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--t-end", type=float, default=4.0)
    args = p.parse_args()
    m = ca.load(MODEL, "Big")
    m.simulate(args.t_end / 10, dt=1e-4, all_inputs="sine(0.5, 2, 0)")  # warm-up
    times = []
    for k in range(args.rounds):
        t0 = time.perf_counter()
        r = m.simulate(args.t_end, dt=1e-4, all_inputs="sine(0.5, 2, 0)")
        times.append(time.perf_counter() - t0)
        print(f"round {k + 1}: {times[-1]:.3f} s ({len(r.t)} samples, F_L[-1] = {r['F_L'][-1]:.6g})")
    print(f"median of {args.rounds}: {statistics.median(times):.3f} s for {len(m.state_names)} states, {int(args.t_end / 1e-4)} RK4 steps")


if __name__ == "__main__":
    main()
