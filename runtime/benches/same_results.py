#!/usr/bin/env python3
"""Same results from two `cellc` binaries' generated C (issue #20's "same results" rule).

For every model of the benchmark set and of the codegen goldens, and every `cellc emit`
strategy (`auto`, `inline`, `csr`, `cells`), the script emits C with both binaries (`--base`,
the commit before; `--new`, the one under test), compiles each with `gcc -std=c99 -O2` into a
driver that takes 1,000 steps of the generated `<p>_step_rk4` (h = 1e-5 s) from the model's
initial state, and compares the final states: every state of `--new` within 1e-13 of the
largest |state| of `--base` (`--tol`). It also runs the `--new` driver twice and requires the
same bytes (bit-for-bit reproducible between runs).

Inputs: input i is held at 0.8, -0.5, 1.2, 0.3 (cycling, as compiler/tests'
`constant_inputs` drives control inputs) scaled by `--input-scale` (1) for control inputs;
every prescribed position or velocity (`zL`, `zR`, `vL`, `vR`, ...) stays 0.

    cargo build --release -p cellc-cli          # the new binary, target/release/cellc
    python3 runtime/benches/same_results.py --base /path/to/old/cellc

Exit codes: 0 every model agrees; 1 a model disagrees, is not reproducible, or a step failed.
"""

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from casadi_compare import haeufle_model_text  # noqa: E402  (plain text, no casadi import)

STRATEGIES = ["auto", "inline", "csr", "cells"]
STEPS = 1000
H = 1e-5


def models():
    """(name, .cell path or None, text or None, model): the benchmark set and the goldens'."""
    return [
        ("big1000", ROOT / "runtime/benches/models/big1000.cell", None, "Big"),
        ("big10000", ROOT / "runtime/benches/models/big10000.cell", None, "Big"),
        ("haeufle1000", None, haeufle_model_text(), "Haeufle1000"),
        ("mef_isometric", ROOT / "examples/lib/haeufle2014.cell", None, "MEF_isometric"),
        ("thesis6", ROOT / "examples/thesis6.cell", None, "Thesis6"),
        ("soft6", ROOT / "compiler/tests/models/codegen_nonlinear.cell", None, "Soft6"),
        ("bench", ROOT / "examples/loads.cell", None, "Bench"),
        ("bridge", ROOT / "examples/tour.cell", None, "Bridge"),
        ("delayed", ROOT / "compiler/tests/models/delay.cell", None, "Delayed"),
        ("tuned", ROOT / "examples/tunable.cell", None, "Tuned"),
    ]


DRIVER = r"""
#include <stdio.h>
#include <string.h>
#include "MODEL.h"
static int prescribed(const char *n) {
    /* an end's position or velocity: zL, zR, vL, vR and their indexed forms */
    return (n[0] == 'z' || n[0] == 'v') && (n[1] == 'L' || n[1] == 'R')
        && (n[2] == 0 || n[2] == '[' || n[2] == '_');
}
int main(void) {
    static PREFIX_model m;
    const double cyc[4] = {0.8, -0.5, 1.2, 0.3};
    PREFIX_init(&m);
    for (int i = 0; i < UPPER_N_INPUTS; i++)
        m.u[i] = prescribed(PREFIX_input_names[i]) ? 0.0 : SCALE * cyc[i % 4];
    for (int k = 0; k < STEPS; k++) PREFIX_step_rk4(&m, H);
    for (int i = 0; i < UPPER_N_STATES; i++) printf("%a\n", m.x[i]);
    return 0;
}
"""


def run(cmd, cwd=None):
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed:\n{out.stdout}{out.stderr}")
    return out.stdout


def final_state(cellc, src, model, strategy, work, scale):
    """The states after STEPS RK4 steps of `cellc`'s C for `model`, as printed hex floats."""
    work.mkdir(parents=True, exist_ok=True)
    run([cellc, "emit", str(src), "--model", model, "--target", "c", "--out", f"{work}/",
         "--strategy", strategy])
    prefix = model.lower()
    driver = (DRIVER.replace("MODEL", prefix).replace("PREFIX", prefix)
              .replace("UPPER", model.upper()).replace("STEPS", str(STEPS))
              .replace("SCALE", repr(scale)).replace("H)", f"{H!r})"))
    (work / "driver.c").write_text(driver)
    exe = work / "driver"
    run(["gcc", "-std=c99", "-O2", "-o", str(exe), str(work / "driver.c"),
         str(work / f"{prefix}.c"), "-lm"])
    first = run([str(exe)])
    if run([str(exe)]) != first:
        raise RuntimeError(f"{model} {strategy}: two runs of the same driver differ")
    return [float.fromhex(v) for v in first.split()]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--base", required=True, help="cellc of the commit before")
    p.add_argument("--new", default=str(ROOT / "target/release/cellc"), help="cellc under test")
    p.add_argument("--tol", type=float, default=1e-13)
    p.add_argument("--input-scale", type=float, default=1.0)
    p.add_argument("--models", default=None, help="comma-separated names (default: all)")
    a = p.parse_args()
    wanted = a.models.split(",") if a.models else None
    bad = 0
    with tempfile.TemporaryDirectory(prefix="same_results") as tmp:
        tmp = Path(tmp)
        for name, path, text, model in models():
            if wanted and name not in wanted:
                continue
            if path is None:
                path = tmp / f"{name}.cell"
                path.write_text(text)
            for strategy in STRATEGIES:
                try:
                    old = final_state(a.base, path, model, strategy, tmp / name / "base",
                                      a.input_scale)
                    new = final_state(a.new, path, model, strategy, tmp / name / "new",
                                      a.input_scale)
                except RuntimeError as e:
                    print(f"{name:14} {strategy:6} FAILED: {e}")
                    bad += 1
                    continue
                big = max(abs(v) for v in old)
                worst = max(abs(x - y) for x, y in zip(old, new))
                ok = len(old) == len(new) and worst <= a.tol * big and all(
                    v == v for v in new)
                bad += not ok
                print(f"{name:14} {strategy:6} {len(new):6} states  max|x| {big:.3e}  "
                      f"max diff {worst:.3e} ({worst / big if big else 0.0:.2e} of max|x|)  "
                      f"{'ok' if ok else 'DIFFERENT'}")
    print("all agree" if bad == 0 else f"{bad} disagree or failed")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
