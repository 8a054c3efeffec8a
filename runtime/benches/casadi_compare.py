#!/usr/bin/env python3
"""Generated C and Rust against CasADi's generated C, for two 1,000-cell models (issue #20).

For each model the script builds the same equations twice:

* cellarray: `cellc emit --target c` with every strategy `cellc emit` offers (`inline`,
  `csr`, `cells`; which one `auto` picks is found by comparing its output with theirs);
* CasADi: an SX expression graph of the same equations, turned into C by CasADi's
  `CodeGenerator`.

  - `big1000`: the 1,000 damped Hill cells of runtime/benches/models/big1000.cell (array
    `Big`). The equations are linear: dX/dt = A X + B U with the sparse A and B that
    `cellc matrices --format json` prints; CasADi gets them as sparse constant matrices
    times the symbolic x and u (an SX function, every nonzero one multiply-add).
  - `haeufle1000`: 1,000 Haeufle 2014 muscle cells (examples/lib/haeufle2014.cell, its
    default MEF params) in the array of runtime/benches/haeufle.rs: 10 layers of 100 cells
    in parallel, joined in series by 0.1 kg masses, both ends held, one control group.
    CasADi gets the cell's equations written out below (`haeufle_cell`, the params read
    from the .cell file) as an SX function of one cell, mapped over the 1,000 cells
    (`Function.map`), and Newton's law on the 9 inner masses from the incidence matrices
    G, H that `cellc topology --format json` prints.

Both C sources are compiled with the same `gcc -std=c99 -O2` into one C driver, which runs
the same classical RK4 (written once, around a pointer to each derivative function
`f(t, x, u, dx)`). Before anything is timed the driver evaluates every derivative function
at random states, inputs and times; each state's derivative must agree with CasADi's to
1e-12 of the largest derivative of its kind (`check_derivatives` says why not of its own
size), or the script stops with exit code 1.

The generated Rust is measured the same way in a second driver, a cargo crate (release
profile) written by the script: `cellc emit --target rust` of every strategy as modules, a
module with `cellarray!(file = ..., model = ...)` (the macro, which emits `auto`'s code: its
derivatives and RK4 states must equal that strategy's bit for bit), and CasADi's object from
the C build linked as a static library, all called through one RK4 written in Rust like the
C driver's (each derivative function behind a `Box<dyn FnMut>`, as the C driver calls
through a function pointer). Its derivatives are checked against CasADi's like the C ones.
Its target directory, target/bench-casadi-rust, is kept between runs (the runtime crate
and the macro's compiler are built once); `--no-rust` skips it.

Timing, in each driver process: 7 interleaved rounds (cellarray `inline`, `csr`, `cells`,
CasADi, `inline`, ...), each round a batch of RK4 steps from the same initial state (the
model's, with the control input at 1), then 7 interleaved rounds of a batch of derivative
evaluations at the state such a batch ends in (not the initial state: gamma = 0 there, and
pow(0, y) takes a fast path); median and best per implementation. Build time: the wall time
of `cellc emit` + `gcc -O2 -c` of the emitted model, against CasADi's graph building +
code generation + `gcc -O2 -c` of its source, per model, in the same run.

Prints a markdown table and writes one JSON line per model and implementation (and a first
line describing the run) to --json.

Setup and run (from the repository root):

    cargo build --release -p cellc-cli
    runtime/benches/casadi_setup.sh
    nice -n 19 target/bench-venv-casadi/bin/python runtime/benches/casadi_compare.py

Exit codes: 0 ok; 1 the derivatives disagree or a step failed; 3 skipped (casadi is not
importable: run runtime/benches/casadi_setup.sh and use its venv's python).
"""

import argparse
import datetime
import json
import os
import platform
import random
import re
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
GCC_FLAGS = ["-std=c99", "-O2"]
REL_TOL = 1e-12
# the muscle array, as runtime/benches/haeufle.rs builds it
HAEUFLE_LAYERS = 10
HAEUFLE_PER_LAYER = 100
HAEUFLE_MASS = 0.1


class Failure(Exception):
    """A step of the comparison failed; the message says which (exit code 1)."""


def parse_args():
    """The command line: the cellc binary, the work and JSON paths, batch sizes."""
    p = argparse.ArgumentParser(
        description="Generated C of cellarray against CasADi's (issue #20).",
        epilog="Exit codes: 0 ok, 1 failure (derivatives disagree, a build failed), 3 skipped.",
    )
    p.add_argument("--cellc", default=str(ROOT / "target/release/cellc"),
                   help="the cellc binary (cargo build --release -p cellc-cli)")
    p.add_argument("--work", default=str(ROOT / "target/bench-casadi"),
                   help="directory for sources, objects and the driver (recreated)")
    p.add_argument("--json", default=None,
                   help="JSON lines output (default: WORK/casadi_compare.jsonl)")
    p.add_argument("--rounds", type=int, default=7, help="interleaved rounds")
    p.add_argument("--samples", type=int, default=8,
                   help="random states at which the derivatives are compared")
    p.add_argument("--seed", type=int, default=20, help="seed of the random states")
    p.add_argument("--models", default="big1000,haeufle1000",
                   help="comma-separated: big1000, haeufle1000")
    p.add_argument("--no-rust", action="store_true",
                   help="skip the generated Rust and the macro (no cargo build)")
    return p.parse_args()


# ---------------------------------------------------------------- processes and timing

def run(cmd, cwd=None, env=None):
    """Run a command; return its stdout, or raise Failure with its output."""
    out = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if out.returncode != 0:
        raise Failure(f"{' '.join(map(str, cmd))} failed ({out.returncode}):\n"
                      f"{out.stdout}{out.stderr}")
    return out.stdout


def timed(fn, *args, **kwargs):
    """(fn's result, wall seconds it took)."""
    t0 = time.perf_counter()
    result = fn(*args, **kwargs)
    return result, time.perf_counter() - t0


def gcc_object(src, obj):
    """Compile one C file to an object with the comparison's flags; wall seconds."""
    _, seconds = timed(run, ["gcc", *GCC_FLAGS, "-c", str(src), "-o", str(obj)])
    return seconds


def rename_globals(obj, prefix):
    """Prefix every global symbol that `obj` defines (objcopy), so that several emitted
    models with the same C names link into one driver; the source stays as emitted."""
    names = []
    for line in run(["nm", "-g", "--defined-only", str(obj)]).splitlines():
        parts = line.split()
        if len(parts) == 3:
            names.append(parts[2])
    args = []
    for name in names:
        args += ["--redefine-sym", f"{name}={prefix}{name}"]
    if args:
        run(["objcopy", *args, str(obj)])


# ---------------------------------------------------------------- the models

def haeufle_model_text():
    """examples/lib/haeufle2014.cell plus the 1,000-cell array `Haeufle1000`, exactly as
    runtime/benches/haeufle.rs builds it."""
    lib = (ROOT / "examples/lib/haeufle2014.cell").read_text()
    mask = "F" * (HAEUFLE_PER_LAYER // 4)  # every cell of the previous layer
    front = " | ".join(["#"] + [mask] * HAEUFLE_LAYERS)
    back = " | ".join([str(HAEUFLE_PER_LAYER)] * HAEUFLE_LAYERS + ["#"])
    return (f"{lib}\narray Haeufle1000 {{\n    cell = Haeufle2014;\n    mass = {HAEUFLE_MASS};\n"
            f"    fingerprint = [{front} ; {back}];\n    group all = [1..1000];\n}}\n")


def cell_params(text, cell):
    """The params of `cell` in a .cell source with their default values: each
    `param NAME = EXPR;` evaluated in order (`^` is a power), as cellc does."""
    body = re.search(r"\bcell\s+" + cell + r"\s*\{(.*?)\n\}", text, re.S).group(1)
    body = re.sub(r"//[^\n]*", "", body)
    values = {}
    for name, expr in re.findall(r"\bparam\s+(\w+)\s*=\s*([^;]+);", body):
        values[name] = float(eval(expr.replace("^", "**"), {"__builtins__": {}}, dict(values)))
    return values


def haeufle_cell(ca, p, xL, xR, vL, vR, t, lCE, gamma, u):
    """The Haeufle 2014 cell's equations (examples/lib/haeufle2014.cell, line by line) in
    CasADi: (F_MTU, der(lCE), der(gamma)). `p` holds the params. The delay line of the
    spinal reflex reads lCE tau ago; with the default gain kp = 0 it does not change the
    result, and cellc drops it too, so it is left out here."""
    if p["kp"] != 0.0:
        raise Failure("haeufle_cell: the reflex delay (kp != 0) is not modelled in CasADi")
    ie = ca.if_else
    l_MTU = p["l_MTU0"] + (xR - xL)
    dl_MTU = vR - vL
    L = lCE / p["lCEopt"]
    u_cpg = ie(t < p["t_cpg_off"],
               p["u_cpg_amp"] * ca.sin(2 * 3.141592653589793 * p["f_cpg"] * t + p["phi_cpg"]), 0)
    u_eff = ca.fmin(ca.fmax(u + u_cpg, 0), 1)
    rho = ((p["c_act"] * p["eta"] * (p["k_act"] - 1)) / (p["k_act"] - L)) * L
    rg = (gamma * rho) ** p["nu_act"]
    q = (p["q0"] + rg) / (1 + rg)
    F_isom = ie(lCE >= p["lCEopt"], ca.exp(-(ca.fabs((L - 1) / p["dW_des"])) ** p["nu_des"]),
                ca.exp(-(ca.fabs((L - 1) / p["dW_asc"])) ** p["nu_asc"]))
    F_PEE = ie(lCE >= p["l_PEE0"], p["K_PEE"] * ca.fmax(lCE - p["l_PEE0"], 0) ** p["nu_PEE"], 0)
    l_SEE = ca.fabs(l_MTU - lCE)
    F_SEE = ie(l_SEE > p["l_SEE0"],
               ie(l_SEE < p["l_nll"], p["K_nl"] * ca.fmax(l_SEE - p["l_SEE0"], 0) ** p["nu_SEE"],
                  p["dF_SEE0"] + p["K_l"] * (l_SEE - p["l_nll"])),
               0)
    Fmax, lCEopt, d_max, R_SE = p["Fmax"], p["lCEopt"], p["d_max"], p["R_SE"]
    A_c = ie(lCE < lCEopt, 1, F_isom) * p["A_rel0"] * (1 + 3 * q) / 4
    B_c = p["B_rel0"] * (3 + 4 * q) / 7
    D0_c = lCEopt * B_c * d_max * (R_SE + (1 - R_SE) * (q * F_isom + F_PEE / Fmax))
    C2_c = d_max * (R_SE - (A_c - F_PEE / Fmax) * (1 - R_SE))
    C1_c = -C2_c * dl_MTU - D0_c - F_SEE + F_PEE - Fmax * A_c
    C0_c = D0_c * dl_MTU + lCEopt * B_c * (F_SEE - F_PEE - Fmax * q * F_isom)
    disc_c = C1_c ** 2 - 4 * C2_c * C0_c
    v_c = ie(disc_c < 0, 0, (-C1_c - ca.sqrt(ca.fmax(disc_c, 0))) / (2 * C2_c))
    B_e = q * F_isom * (1 - p["F_ecc"]) / (q * F_isom + A_c) * B_c / p["S_ecc"]
    A_e = -p["F_ecc"] * q * F_isom
    D0_e = lCEopt * B_e * d_max * (R_SE + (1 - R_SE) * (q * F_isom + F_PEE / Fmax))
    C2_e = d_max * (R_SE - (A_e - F_PEE / Fmax) * (1 - R_SE))
    C1_e = -C2_e * dl_MTU - D0_e - F_SEE + F_PEE - Fmax * A_e
    C0_e = D0_e * dl_MTU + lCEopt * B_e * (F_SEE - F_PEE - Fmax * q * F_isom)
    disc_e = C1_e ** 2 - 4 * C2_e * C0_e
    v_e = ie(disc_e < 0, 0, (-C1_e + ca.sqrt(ca.fmax(disc_e, 0))) / (2 * C2_e))
    dlCE = ie(v_c > 0, v_e, v_c)
    A_rel = ie(v_c > 0, A_e, A_c)
    B_rel = ie(v_c > 0, B_e, B_c)
    F_CE = Fmax * ((q * F_isom + A_rel) / (1 - dlCE / (lCEopt * B_rel)) - A_rel)
    F_SDE = d_max * ((1 - R_SE) * ((F_CE + F_PEE) / Fmax) + R_SE) * (dl_MTU - dlCE)
    F_MTU = F_SEE + F_SDE
    return F_MTU, dlCE, p["m_act"] * (u_eff - gamma)


def casadi_linear(ca, mats):
    """dx = A x + B u as one SX function f(t, x, u) -> dx (dense), from the JSON of
    `cellc matrices`."""
    nx, nu = len(mats["states"]), len(mats["inputs"])

    def sparse(m, rows, cols):
        e = m["entries"]
        return ca.DM.triplet([r for r, _, _ in e], [c for _, c, _ in e],
                             [v for _, _, v in e], rows, cols)

    t = ca.SX.sym("t")
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    dx = ca.mtimes(sparse(mats["A"], nx, nx), x) + ca.mtimes(sparse(mats["B"], nx, nu), u)
    return ca.Function("casadi_model", [t, x, u], [ca.densify(dx)])


def casadi_haeufle(ca, mats, topo, params):
    """The muscle array as f(t, x, u) -> dx: the SX cell function mapped over the cells
    (serially), the cells' ends gathered from the mass positions and velocities, their
    tensions scattered to the inner masses through G and H (Newton: phi dv/dt = sum of
    E_L of the cells starting at the mass + E_R of the cells ending there, E_L = F = -E_R)."""
    states, inputs = mats["states"], mats["inputs"]
    masses, n = topo["masses"], topo["cells"]
    inner = list(range(2, masses))  # masses are numbered from 1; 1 and M are the ends
    expected = ([f"p{m}" for m in inner] + [f"v{m}" for m in inner]
                + [f"lCE[{c}]" for c in range(1, n + 1)]
                + [f"gamma[{c}]" for c in range(1, n + 1)])
    if states != expected or inputs != ["zL", "zR", "vL", "vR", "all"]:
        raise Failure("haeufle1000: the state or input order is not the one casadi_haeufle assumes")
    ni = len(inner)
    cs = [ca.SX.sym(s) for s in ["xL", "xR", "vL", "vR", "t", "lCE", "gamma", "u"]]
    cell = ca.Function("haeufle_cell", cs, list(haeufle_cell(ca, params, *cs)))
    cells = cell.map(n)

    t = ca.MX.sym("t")
    x = ca.MX.sym("x", len(states))
    u = ca.MX.sym("u", len(inputs))
    pos = ca.vertcat(u[0], x[0:ni], u[1])  # masses 1..M
    vel = ca.vertcat(u[2], x[ni:2 * ni], u[3])
    left = [next(m for m in range(masses) if topo["G"][m][c]) for c in range(n)]
    right = [next(m for m in range(masses) if topo["H"][c][m]) for c in range(n)]
    lce = x[2 * ni:2 * ni + n]
    gam = x[2 * ni + n:2 * ni + 2 * n]
    force, dlce, dgam = cells(pos[left].T, pos[right].T, vel[left].T, vel[right].T,
                              ca.repmat(t, 1, n), lce.T, gam.T, ca.repmat(u[4], 1, n))
    rows, cols, vals = [], [], []
    for c in range(n):
        for m, sign in ((left[c], 1.0), (right[c], -1.0)):
            if 1 <= m <= masses - 2:
                rows.append(m - 1)
                cols.append(c)
                vals.append(sign / HAEUFLE_MASS)
    scatter = ca.DM.triplet(rows, cols, vals, ni, n)
    dx = ca.vertcat(x[ni:2 * ni], ca.mtimes(scatter, force.T), dlce.T, dgam.T)
    return ca.Function("casadi_model", [t, x, u], [ca.densify(dx)])


def random_linear(rng, mats):
    """A random (t, x, u) for the linear model: every state and input in [-1, 1]."""
    nx, nu = len(mats["states"]), len(mats["inputs"])
    return (rng.uniform(0, 5), [rng.uniform(-1, 1) for _ in range(nx)],
            [rng.uniform(-1, 1) for _ in range(nu)])


def random_haeufle(rng, mats, params):
    """A random (t, x, u) for the muscle array in its working range: mass displacements
    within 2 cm (every SEE branch: slack, nonlinear, linear), velocities within 0.5 m/s,
    lCE within 0.6..1.4 lCEopt, gamma in 0..1, the control in -0.2..1.2 (both clamps)."""
    x = []
    for s in mats["states"]:
        if s.startswith("p"):
            x.append(rng.uniform(-0.02, 0.02))
        elif s.startswith("v"):
            x.append(rng.uniform(-0.5, 0.5))
        elif s.startswith("lCE"):
            x.append(params["lCEopt"] * rng.uniform(0.6, 1.4))
        else:
            x.append(rng.uniform(0.0, 1.0))
    u = [rng.uniform(-0.01, 0.01), rng.uniform(-0.01, 0.01),
         rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.2, 1.2)]
    return rng.uniform(0, 6), x, u


# ---------------------------------------------------------------- building

def cellc_json(cellc, *args):
    """Run cellc and parse its JSON output."""
    return json.loads(run([cellc, *args]))


def emit_c(cellc, cell_file, model, strategy, out):
    """`cellc emit --target c` into `out`: (the .c file, wall seconds)."""
    if out.exists():
        shutil.rmtree(out)
    _, seconds = timed(run, [cellc, "emit", str(cell_file), "--model", model, "--target", "c",
                             "--strategy", strategy, "--out", str(out)])
    sources = sorted(out.glob("*.c"))
    if len(sources) != 1:
        raise Failure(f"emit {model} ({strategy}): expected one .c file in {out}")
    return sources[0], seconds


def emit_strategies(cellc):
    """The strategies `cellc emit --help` lists for --strategy, without `auto`."""
    help_text = run([cellc, "emit", "--help"])
    found = re.search(r"--strategy.*?\[possible values: ([^\]]+)\]", help_text, re.S)
    if not found:
        raise Failure("cellc emit --help names no strategies")
    names = [n.strip() for n in found.group(1).split(",")]
    return [n for n in names if n != "auto"]


def build_cellarray(cellc, cell_file, model, work):
    """Emit and compile every strategy; find the one `auto` picks (its output is identical
    to that strategy's). Returns (list of dicts per strategy, the C name prefix)."""
    built = []
    for strategy in emit_strategies(cellc):
        src, emit_s = emit_c(cellc, cell_file, model, strategy, work / f"emit-{strategy}")
        obj = work / f"{strategy}.o"
        gcc_s = gcc_object(src, obj)
        built.append({"impl": f"cellarray {strategy}", "strategy": strategy, "src": src,
                      "obj": obj, "emit_s": emit_s, "gcc_s": gcc_s, "auto": False,
                      "source_bytes": src.stat().st_size})
    auto_src, _ = emit_c(cellc, cell_file, model, "auto", work / "emit-auto")
    mark_auto(built, auto_src, f"{model} (C)")
    prefix = auto_src.stem  # the C prefix: <p>_derivatives, <p>_initial_state
    for b in built:
        rename_globals(b["obj"], f"{b['strategy']}_")
    return built, prefix


def mark_auto(built, auto_src, what):
    """Mark the record whose emitted source (`src`) is byte for byte `auto`'s; its index."""
    auto_text = auto_src.read_bytes()
    picks = [i for i, b in enumerate(built) if b["src"].read_bytes() == auto_text]
    if len(picks) != 1:
        raise Failure(f"{what}: `auto` output matches {len(picks)} strategies")
    built[picks[0]]["auto"] = True
    return picks[0]


def build_casadi(make_function, work):
    """Build CasADi's function (make_function()), generate its C and compile it: a dict
    like build_cellarray's, with the graph building and code generation timed together."""
    import casadi as ca

    def generate():
        f = make_function()
        cg = ca.CodeGenerator("casadi_model.c", {"with_header": False})
        cg.add(f)
        cg.generate(str(work) + os.sep)
        return f

    f, gen_s = timed(generate)
    src = work / "casadi_model.c"
    obj = work / "casadi_model.o"
    gcc_s = gcc_object(src, obj)
    return {"impl": "CasADi SX -> C", "strategy": None, "src": src, "obj": obj,
            "emit_s": gen_s, "gcc_s": gcc_s, "auto": False,
            "source_bytes": src.stat().st_size, "function": str(f)}


DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define NX @NX@
#define NU @NU@
#define NIMPL @NIMPL@
typedef void (*deriv_fn)(double t, const double *x, const double *u, double *dx);
@DECLS@
int casadi_model(const double **arg, double **res, long long *iw, double *w, int mem);
int casadi_model_work(long long *sz_arg, long long *sz_res, long long *sz_iw, long long *sz_w);

static const double **cas_arg;
static double **cas_res;
static long long *cas_iw;
static double *cas_w;

/* CasADi's function behind the same signature as cellarray's derivatives. */
static void casadi_derivatives(double t, const double *x, const double *u, double *dx)
{
    cas_arg[0] = &t;
    cas_arg[1] = x;
    cas_arg[2] = u;
    cas_res[0] = dx;
    casadi_model(cas_arg, cas_res, cas_iw, cas_w, 0);
}

static void casadi_setup(void)
{
    long long na, nr, ni, nw;
    casadi_model_work(&na, &nr, &ni, &nw);
    cas_arg = malloc((size_t)(na > 3 ? na : 3) * sizeof *cas_arg);
    cas_res = malloc((size_t)(nr > 1 ? nr : 1) * sizeof *cas_res);
    cas_iw = malloc((size_t)(ni > 0 ? ni : 1) * sizeof *cas_iw);
    cas_w = malloc((size_t)(nw > 0 ? nw : 1) * sizeof *cas_w);
}

static const deriv_fn IMPL[NIMPL] = { @IMPLS@ };
static double k1[NX], k2[NX], k3[NX], k4[NX], tmp[NX];

/* One classical RK4 step of x from t, u held over the step: the same for every
   implementation (as the generated <p>_step_rk4). */
static void rk4(deriv_fn f, double t, double *x, const double *u, double h)
{
    int i;
    f(t, x, u, k1);
    for (i = 0; i < NX; i++) tmp[i] = x[i] + 0.5 * h * k1[i];
    f(t + 0.5 * h, tmp, u, k2);
    for (i = 0; i < NX; i++) tmp[i] = x[i] + 0.5 * h * k2[i];
    f(t + 0.5 * h, tmp, u, k3);
    for (i = 0; i < NX; i++) tmp[i] = x[i] + h * k3[i];
    f(t + h, tmp, u, k4);
    for (i = 0; i < NX; i++) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* check: lines of t, x[NX], u[NU] on stdin; for each, every implementation's dx. */
static int check(void)
{
    static double x[NX], dx[NX];
    double t, u[NU > 0 ? NU : 1];
    int i, k;
    while (scanf("%lf", &t) == 1) {
        for (i = 0; i < NX; i++) if (scanf("%lf", &x[i]) != 1) return 1;
        for (i = 0; i < NU; i++) if (scanf("%lf", &u[i]) != 1) return 1;
        for (k = 0; k < NIMPL; k++) {
            for (i = 0; i < NX; i++) dx[i] = 1e300; /* every entry must be written */
            IMPL[k](t, x, u, dx);
            printf("%d", k);
            for (i = 0; i < NX; i++) printf(" %.17g", dx[i]);
            printf("\n");
        }
    }
    return 0;
}

/* time ROUNDS STEPS EVALS H u...: interleaved rounds of RK4 batches from the initial
   state, then of derivative batches at the state the batch reached; prints
   "rk4|deriv round impl seconds-per-call" and each implementation's state after its last
   RK4 batch. */
static int timing(int argc, char **argv)
{
    static double x0[NX], x[NX], xf[NIMPL][NX], dx[NX];
    double u[NU > 0 ? NU : 1], h, a, t;
    int rounds, steps, evals, r, k, s, i;
    if (argc != 6 + NU) return 1;
    rounds = atoi(argv[2]);
    steps = atoi(argv[3]);
    evals = atoi(argv[4]);
    h = atof(argv[5]);
    for (i = 0; i < NU; i++) u[i] = atof(argv[6 + i]);
    @INIT@(x0);
    for (r = 0; r < rounds; r++) {
        for (k = 0; k < NIMPL; k++) {
            memcpy(x, x0, sizeof x);
            t = 0.0;
            a = now();
            for (s = 0; s < steps; s++) {
                rk4(IMPL[k], t, x, u, h);
                t += h;
            }
            printf("rk4 %d %d %.9g\n", r, k, (now() - a) / steps);
            memcpy(xf[k], x, sizeof x);
        }
    }
    /* derivatives at the state one RK4 batch reached (not at the initial state, where
       zeros take the fast paths of pow and friends) */
    t = steps * h;
    for (r = 0; r < rounds; r++) {
        for (k = 0; k < NIMPL; k++) {
            a = now();
            for (s = 0; s < evals; s++) IMPL[k](t, xf[0], u, dx);
            printf("deriv %d %d %.9g\n", r, k, (now() - a) / evals);
        }
    }
    for (k = 0; k < NIMPL; k++) {
        printf("final %d", k);
        for (i = 0; i < NX; i++) printf(" %.17g", xf[k][i]);
        printf("\n");
    }
    return 0;
}

int main(int argc, char **argv)
{
    casadi_setup();
    if (argc >= 2 && strcmp(argv[1], "check") == 0) return check();
    if (argc >= 2 && strcmp(argv[1], "time") == 0) return timing(argc, argv);
    fprintf(stderr, "usage: driver check < samples | driver time ROUNDS STEPS EVALS H u...\n");
    return 2;
}
"""


def build_driver(work, nx, nu, built, prefix):
    """Write the C driver for these implementations (cellarray's, then CasADi's) and link
    it with their objects (gcc -O2 too)."""
    decls, impls = [], []
    for b in built:
        if b["strategy"] is None:
            impls.append("casadi_derivatives")
        else:
            name = f"{b['strategy']}_{prefix}_derivatives"
            decls.append(f"void {name}(double t, const double *x, const double *u, double *dx);")
            impls.append(name)
    init = f"{built[0]['strategy']}_{prefix}_initial_state"
    decls.append(f"void {init}(double *x0);")
    text = (DRIVER.replace("@NX@", str(nx)).replace("@NU@", str(nu))
            .replace("@NIMPL@", str(len(built))).replace("@DECLS@", "\n".join(decls))
            .replace("@IMPLS@", ", ".join(impls)).replace("@INIT@", init))
    (work / "driver.c").write_text(text)
    run(["gcc", *GCC_FLAGS, "-o", str(work / "driver"), str(work / "driver.c"),
         *[str(b["obj"]) for b in built], "-lm"])
    return work / "driver"


RUST_MAIN = r"""
//! The Rust side of casadi_compare.py: cellarray's generated Rust (every strategy, and
//! the `cellarray!` macro with `auto`) and CasADi's C, called through one RK4.
use std::io::Read;
use std::time::Instant;

@MODS@

const NX: usize = @NX@;
const NU: usize = @NU@;

extern "C" {
    fn casadi_model(arg: *mut *const f64, res: *mut *mut f64, iw: *mut i64, w: *mut f64,
                    mem: i32) -> i32;
    fn casadi_model_work(sz_arg: *mut i64, sz_res: *mut i64, sz_iw: *mut i64,
                         sz_w: *mut i64) -> i32;
}

/// CasADi's function and its work arrays behind the same signature as cellarray's
/// `eval_derivatives`.
struct Casadi {
    arg: Vec<*const f64>,
    res: Vec<*mut f64>,
    iw: Vec<i64>,
    w: Vec<f64>,
}

impl Casadi {
    fn new() -> Casadi {
        let (mut na, mut nr, mut ni, mut nw) = (0i64, 0i64, 0i64, 0i64);
        // SAFETY: CasADi writes the four sizes.
        unsafe { casadi_model_work(&mut na, &mut nr, &mut ni, &mut nw) };
        Casadi {
            arg: vec![std::ptr::null(); na.max(3) as usize],
            res: vec![std::ptr::null_mut(); nr.max(1) as usize],
            iw: vec![0; ni.max(1) as usize],
            w: vec![0.0; nw.max(1) as usize],
        }
    }

    fn eval(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let t = [t];
        self.arg[0] = t.as_ptr();
        self.arg[1] = x.as_ptr();
        self.arg[2] = u.as_ptr();
        self.res[0] = dx.as_mut_ptr();
        // SAFETY: the arrays are as large as casadi_model_work asked; x, u, dx hold NX, NU
        // and NX values, the sizes of the function's arguments.
        unsafe {
            casadi_model(self.arg.as_mut_ptr(), self.res.as_mut_ptr(), self.iw.as_mut_ptr(),
                         self.w.as_mut_ptr(), 0)
        };
    }
}

type Deriv = Box<dyn FnMut(f64, &[f64], &[f64], &mut [f64])>;

fn implementations() -> Vec<Deriv> {
    let mut cas = Casadi::new();
    vec![@IMPLS@, Box::new(move |t: f64, x: &[f64], u: &[f64], dx: &mut [f64]| {
        cas.eval(t, x, u, dx)
    }) as Deriv]
}

/// One classical RK4 step of x from t, u held over the step: the same for every
/// implementation (as the generated `step_rk4`, and as the C driver's).
struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

impl Rk4 {
    fn new() -> Rk4 {
        Rk4 { k1: vec![0.0; NX], k2: vec![0.0; NX], k3: vec![0.0; NX], k4: vec![0.0; NX],
              tmp: vec![0.0; NX] }
    }

    fn step(&mut self, f: &mut Deriv, t: f64, x: &mut [f64], u: &[f64], h: f64) {
        f(t, x, u, &mut self.k1);
        for ((s, xi), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k1) {
            *s = xi + 0.5 * h * k;
        }
        f(t + 0.5 * h, &self.tmp, u, &mut self.k2);
        for ((s, xi), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k2) {
            *s = xi + 0.5 * h * k;
        }
        f(t + 0.5 * h, &self.tmp, u, &mut self.k3);
        for ((s, xi), k) in self.tmp.iter_mut().zip(x.iter()).zip(&self.k3) {
            *s = xi + h * k;
        }
        f(t + h, &self.tmp, u, &mut self.k4);
        for (i, xi) in x.iter_mut().enumerate() {
            *xi += h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
    }
}

fn fmt(v: &[f64]) -> String {
    v.iter().map(|a| format!(" {a:?}")).collect()
}

/// check: lines of t, x[NX], u[NU] on stdin; for each, every implementation's dx.
fn check(impls: &mut [Deriv]) {
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text).expect("stdin");
    let vals: Vec<f64> = text.split_whitespace().map(|v| v.parse().expect("a number")).collect();
    let mut dx = vec![0.0; NX];
    for s in vals.chunks(1 + NX + NU) {
        assert_eq!(s.len(), 1 + NX + NU, "a short sample line");
        for (k, f) in impls.iter_mut().enumerate() {
            dx.fill(1e300); // every entry must be written
            f(s[0], &s[1..1 + NX], &s[1 + NX..], &mut dx);
            println!("{k}{}", fmt(&dx));
        }
    }
}

/// time ROUNDS STEPS EVALS H u...: interleaved rounds of RK4 batches, then of derivative
/// evaluations at the state a batch ends in; the state after each implementation's batch.
fn timing(impls: &mut [Deriv], a: &[String]) {
    let num = |s: &String| -> f64 { s.parse().expect("a number") };
    let (rounds, steps, evals) = (num(&a[0]) as usize, num(&a[1]) as usize, num(&a[2]) as usize);
    let h = num(&a[3]);
    let u: Vec<f64> = a[4..].iter().map(num).collect();
    assert_eq!(u.len(), NU, "time: NU inputs");
    let mut rk4 = Rk4::new();
    let mut xf = vec![vec![0.0; NX]; impls.len()];
    for r in 0..rounds {
        for (k, f) in impls.iter_mut().enumerate() {
            let mut x = X0.to_vec();
            let mut t = 0.0;
            let start = Instant::now();
            for _ in 0..steps {
                rk4.step(f, t, &mut x, &u, h);
                t += h;
            }
            println!("rk4 {r} {k} {:e}", start.elapsed().as_secs_f64() / steps as f64);
            xf[k] = std::hint::black_box(x);
        }
    }
    let t = steps as f64 * h;
    let mut dx = vec![0.0; NX];
    for r in 0..rounds {
        for (k, f) in impls.iter_mut().enumerate() {
            let start = Instant::now();
            for _ in 0..evals {
                f(t, std::hint::black_box(&xf[0]), &u, &mut dx);
                std::hint::black_box(&mut dx);
            }
            println!("deriv {r} {k} {:e}", start.elapsed().as_secs_f64() / evals as f64);
        }
    }
    for (k, x) in xf.iter().enumerate() {
        println!("final {k}{}", fmt(x));
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut impls = implementations();
    match args.first().map(String::as_str) {
        Some("check") => check(&mut impls),
        Some("time") if args.len() >= 5 => timing(&mut impls, &args[1..]),
        _ => {
            eprintln!("usage: driver check < samples | driver time ROUNDS STEPS EVALS H u...");
            std::process::exit(2);
        }
    }
}
"""

BUILD_RS = r"""
fn main() {
    println!("cargo:rustc-link-search=native=@LIBDIR@");
    println!("cargo:rustc-link-lib=static=casadi_model");
    println!("cargo:rustc-link-lib=m");
    println!("cargo:rerun-if-changed=@LIBDIR@/libcasadi_model.a");
}
"""


def emit_rust(cellc, cell_file, model, strategy, out):
    """`cellc emit --target rust` into the file `out`: (its type name, wall seconds)."""
    _, seconds = timed(run, [cellc, "emit", str(cell_file), "--model", model, "--target",
                             "rust", "--strategy", strategy, "--out", str(out)])
    found = re.search(r"^pub struct (\w+)", out.read_text(), re.M)
    if not found:
        raise Failure(f"emit {model} ({strategy}, rust): no model struct in {out}")
    return found.group(1), seconds


def build_rust_driver(cellc, cell_file, model, work, nx, nu, casadi_obj, key):
    """The Rust driver: a cargo crate with the emitted Rust of every strategy as modules,
    a module with `cellarray!(file, model)` (the macro, `auto`), and CasADi's object as a
    static library, built with `cargo build --release` (its target directory is kept
    between runs, under target/, so the runtime crate is compiled once). Returns (the
    driver, records like build_cellarray's: the strategies, the macro, CasADi last)."""
    crate = work / "rust-driver"
    (crate / "src").mkdir(parents=True)
    built, mods, impls = [], [], []
    for strategy in emit_strategies(cellc):
        src = crate / "src" / f"{strategy}.rs"
        ty, emit_s = emit_rust(cellc, cell_file, model, strategy, src)
        mods.append(f"mod {strategy};")
        impls.append(f"Box::new({strategy}::{ty}::eval_derivatives) as Deriv")
        built.append({"impl": f"cellarray Rust {strategy}", "strategy": strategy,
                      "emit_s": emit_s, "auto": False, "source_bytes": src.stat().st_size,
                      "src": src, "lang": "Rust"})
    auto_src = work / "auto.rs"
    ty, _ = emit_rust(cellc, cell_file, model, "auto", auto_src)
    pick = mark_auto(built, auto_src, f"{model} (Rust)")
    mods.append(f"mod via_macro {{\n    ::cellarray::cellarray!(file = {json.dumps(str(cell_file))}, "
                f"model = {json.dumps(model)});\n}}\nuse via_macro::{ty} as Macro;\n"
                f"const X0: [f64; {nx}] = Macro::X0;")
    impls.append("Box::new(Macro::eval_derivatives) as Deriv")
    built.append({"impl": f"cellarray! macro (`auto` = {built[pick]['strategy']})",
                  "strategy": "macro", "emit_s": None, "auto": False, "source_bytes": None,
                  "lang": "Rust", "same_as": pick})
    built.append({"impl": "CasADi SX -> C (called from Rust)", "strategy": None,
                  "emit_s": None, "auto": False, "source_bytes": None, "lang": "Rust"})
    libdir = work / "casadi-lib"
    libdir.mkdir()
    run(["ar", "crs", str(libdir / "libcasadi_model.a"), str(casadi_obj)])
    runtime = (ROOT / "runtime").resolve()
    (crate / "Cargo.toml").write_text(
        f'[package]\nname = "casadi_compare_{key}"\nversion = "0.1.0"\nedition = "2021"\n'
        f'[dependencies]\ncellarray = {{ path = {json.dumps(str(runtime))}, '
        f'default-features = false, features = ["macros"] }}\n'
        f'[profile.release]\ndebug = 0\n[workspace]\n')
    shutil.copy(ROOT / "Cargo.lock", crate / "Cargo.lock")
    (crate / "build.rs").write_text(BUILD_RS.replace("@LIBDIR@", str(libdir)))
    (crate / "src" / "main.rs").write_text(
        RUST_MAIN.replace("@MODS@", "\n".join(mods)).replace("@NX@", str(nx))
        .replace("@NU@", str(nu)).replace("@IMPLS@", ", ".join(impls)))
    target = ROOT / "target" / "bench-casadi-rust"
    cmd = ["cargo", "build", "--release", "--quiet", "--offline",
           "--manifest-path", str(crate / "Cargo.toml")]
    _, build_s = timed(run, cmd, env=dict(os.environ, CARGO_TARGET_DIR=str(target)))
    for b in built:
        b["cargo_build_s"] = build_s
    return target / "release" / f"casadi_compare_{key}", built


# ---------------------------------------------------------------- checking and timing

def state_kinds(states):
    """Each state's kind, its name without the mass number or the cell index (`p`, `v`,
    `w`, `lCE`, ...): the blocks whose largest derivative scales the comparison."""
    return [re.sub(r"(\[\d+\]|\d+)$", "", s) for s in states]


def check_derivatives(driver, built, samples, states):
    """Every implementation's derivative at each sample (t, x, u) against CasADi's (the
    last implementation). The difference of each state's derivative is measured relative
    to the largest derivative of its kind in that sample (`state_kinds`: a CE velocity
    against the largest CE velocity): the roots of the Hill quadratic lose digits by
    cancellation near v = 0, in both implementations alike, so a plain per-state ratio
    measures that cancellation, not a disagreement; it is recorded as well
    (`check_rel_per_state`). Raises Failure when the scaled difference exceeds REL_TOL;
    an implementation with `same_as` (the macro) must equal that one's bit for bit."""
    lines = [" ".join(repr(v) for v in [t, *x, *u]) for t, x, u in samples]
    out = subprocess.run([str(driver), "check"], input="\n".join(lines) + "\n",
                         capture_output=True, text=True)
    if out.returncode != 0:
        raise Failure(f"driver check failed: {out.stderr}")
    rows = [line.split() for line in out.stdout.splitlines()]
    nimpl = len(built)
    if len(rows) != nimpl * len(samples):
        raise Failure("driver check: wrong number of rows")
    kinds = state_kinds(states)
    worst = [0.0] * nimpl
    worst_plain = [0.0] * nimpl
    where = [None] * nimpl
    for s in range(len(samples)):
        block = [[float(v) for v in rows[s * nimpl + k][1:]] for k in range(nimpl)]
        ref = block[-1]
        scale = {}
        for kind, b in zip(kinds, ref):
            scale[kind] = max(scale.get(kind, 0.0), abs(b))
        for k in range(nimpl):
            for i, (a, b) in enumerate(zip(block[k], ref)):
                if abs(a) >= 1e299:
                    raise Failure(f"{built[k]['impl']}: derivative {i} not written")
                diff = abs(a - b)
                big = max(abs(a), abs(b))
                plain = diff / big if big > 0 else 0.0
                rel = diff / scale[kinds[i]] if scale[kinds[i]] > 0 else diff
                worst_plain[k] = max(worst_plain[k], plain)
                if rel > worst[k] or rel != rel:
                    worst[k], where[k] = rel, (s, i, a, b)
    for k, b in enumerate(built):
        b["check_rel"] = worst[k]
        b["check_rel_per_state"] = worst_plain[k]
        if not worst[k] <= REL_TOL:
            s, i, a, r = where[k]
            raise Failure(f"{b['impl']}: derivative of {states[i]} at sample {s} is {a!r}, "
                          f"CasADi's {r!r}: difference {worst[k]:.3e} of the largest "
                          f"{kinds[i]} derivative > {REL_TOL:g}")
    for k, b in enumerate(built):
        twin = b.get("same_as")
        if twin is not None and any(rows[s * nimpl + k][1:] != rows[s * nimpl + twin][1:]
                                    for s in range(len(samples))):
            raise Failure(f"{b['impl']}: derivatives differ from {built[twin]['impl']}'s")


def time_driver(driver, built, rounds, steps, evals, h, u):
    """Run the timing mode; per implementation the RK4 step and derivative times of every
    round (seconds), and the state after the last RK4 batch."""
    out = run([str(driver), "time", str(rounds), str(steps), str(evals), repr(h),
               *[repr(v) for v in u]])
    rk4 = [[] for _ in built]
    deriv = [[] for _ in built]
    final = [None] * len(built)
    for line in out.splitlines():
        f = line.split()
        if f[0] == "rk4":
            rk4[int(f[2])].append(float(f[3]))
        elif f[0] == "deriv":
            deriv[int(f[2])].append(float(f[3]))
        elif f[0] == "final":
            final[int(f[1])] = [float(v) for v in f[2:]]
    return rk4, deriv, final


# ---------------------------------------------------------------- one model

def prepare_big1000(ca, cellc, work, rng, n_samples):
    """The linear array: (cell file, model, matrices, CasADi builder, samples, cells)."""
    cell_file = ROOT / "runtime/benches/models/big1000.cell"
    mats = cellc_json(cellc, "matrices", str(cell_file), "--model", "Big", "--format", "json")
    samples = [random_linear(rng, mats) for _ in range(n_samples)]
    cells = sum(1 for s in mats["states"] if s.startswith("w["))
    return cell_file, "Big", mats, lambda: casadi_linear(ca, mats), samples, cells


def prepare_haeufle1000(ca, cellc, work, rng, n_samples):
    """The muscle array, its model file written into `work`: like prepare_big1000."""
    cell_file = work / "haeufle1000.cell"
    cell_file.write_text(haeufle_model_text())
    model = "Haeufle1000"
    mats = cellc_json(cellc, "matrices", str(cell_file), "--model", model, "--format", "json")
    topo = cellc_json(cellc, "topology", "--from", str(cell_file), "--array", model,
                      "--format", "json")
    params = cell_params(cell_file.read_text(), "Haeufle2014")
    samples = [random_haeufle(rng, mats, params) for _ in range(n_samples)]
    return (cell_file, model, mats, lambda: casadi_haeufle(ca, mats, topo, params), samples,
            topo["cells"])


MODELS = {
    "big1000": {
        "title": "1,000 damped Hill cells (runtime/benches/models/big1000.cell)",
        "prepare": prepare_big1000, "steps": 2000, "evals": 4000, "h": 1e-5,
    },
    "haeufle1000": {
        "title": "1,000 Haeufle 2014 muscle cells (runtime/benches/haeufle.rs's array)",
        "prepare": prepare_haeufle1000, "steps": 200, "evals": 800, "h": 1e-5,
    },
}


def run_model(ca, args, key, work):
    """Build, check and time one model; the list of implementation records."""
    spec = MODELS[key]
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    rng = random.Random(args.seed)
    cell_file, model, mats, make, samples, n_cells = spec["prepare"](
        ca, args.cellc, work, rng, args.samples)
    nx, nu = len(mats["states"]), len(mats["inputs"])
    built, prefix = build_cellarray(args.cellc, cell_file, model, work)
    built.append(build_casadi(make, work))
    driver = build_driver(work, nx, nu, built, prefix)
    check_derivatives(driver, built, samples, mats["states"])
    u = [0.0] * nu
    u[mats["inputs"].index("all")] = 1.0
    results = {"C": built}
    if not args.no_rust:
        casadi_obj = built[-1]["obj"]
        rdriver, rbuilt = build_rust_driver(args.cellc, cell_file, model, work, nx, nu,
                                            casadi_obj, key)
        check_derivatives(rdriver, rbuilt, samples, mats["states"])
        results["Rust"] = rbuilt
    for lang, recs in results.items():
        exe = driver if lang == "C" else rdriver
        rk4, deriv, final = time_driver(exe, recs, args.rounds, spec["steps"], spec["evals"],
                                        spec["h"], u)
        scale = max(abs(v) for v in final[-1]) or 1.0
        for k, b in enumerate(recs):
            if b.get("same_as") is not None and final[k] != final[b["same_as"]]:
                raise Failure(f"{b['impl']}: RK4 state differs from "
                              f"{recs[b['same_as']]['impl']}'s")
            b.update({
                "lang": lang, "model": key, "states": nx, "cells": n_cells,
                "samples": len(samples),
                "rk4_median_s": statistics.median(rk4[k]), "rk4_best_s": min(rk4[k]),
                "deriv_median_s": statistics.median(deriv[k]), "deriv_best_s": min(deriv[k]),
                "rk4_steps_per_round": spec["steps"], "deriv_evals_per_round": spec["evals"],
                "final_state_diff": max(abs(a - c) for a, c in zip(final[k], final[-1])) / scale,
            })
    return results


# ---------------------------------------------------------------- report

def fmt_time(s):
    """Seconds as ns/µs/ms with three significant digits."""
    for unit, f in (("ns", 1e9), ("µs", 1e6), ("ms", 1e3)):
        if s * f < 1000:
            return f"{s * f:.3g} {unit}"
    return f"{s:.3g} s"


def print_table(results):
    """The markdown tables: per model and implementation, times and ratios to CasADi;
    generated C first (built into the C driver), then generated Rust and the macro (the
    Rust driver, which calls the same CasADi object)."""
    print("| model | implementation | RK4 step, median (best) | × CasADi | derivative per cell,"
          " median (best) | × CasADi | generate | gcc -O2 | build total | × CasADi | C source |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for key, langs in results.items():
        built = langs["C"]
        cas = built[-1]
        cas_build = cas["emit_s"] + cas["gcc_s"]
        for b in built:
            build = b["emit_s"] + b["gcc_s"]
            print(f"| {key} | {label(b)} | {timing_cells(b, cas)} "
                  f"| {b['emit_s']:.2f} s | {b['gcc_s']:.2f} s | {build:.2f} s "
                  f"| {build / cas_build:.3f} | {b['source_bytes'] // 1024} KB |")
    print()
    print("(× CasADi: ours / CasADi's in this run; below 1 = faster than CasADi. Medians and"
          " bests of interleaved rounds; derivative per cell = one evaluation of the whole"
          " array's derivative / cells. generate = `cellc emit` or CasADi's graph + codegen.)")
    rust = {key: langs["Rust"] for key, langs in results.items() if "Rust" in langs}
    if rust:
        print()
        print("| model | implementation (Rust driver) | RK4 step, median (best) | × CasADi |"
              " derivative per cell, median (best) | × CasADi | emit | Rust source |")
        print("|---|---|---:|---:|---:|---:|---:|---:|")
        for key, built in rust.items():
            cas = built[-1]
            for b in built:
                emit = f"{b['emit_s']:.2f} s" if b["emit_s"] is not None else "—"
                size = f"{b['source_bytes'] // 1024} KB" if b["source_bytes"] else "—"
                print(f"| {key} | {label(b)} | {timing_cells(b, cas)} | {emit} | {size} |")
        print()
        for key, built in rust.items():
            print(f"{key}: the Rust driver crate (every strategy, the macro, CasADi's object)"
                  f" built in {built[0]['cargo_build_s']:.1f} s (cargo build --release); the"
                  f" macro's derivatives and RK4 states equal the `auto` strategy's bit for bit.")
    for key, langs in results.items():
        for lang, built in langs.items():
            worst = max(b["check_rel"] for b in built)
            drift = max(b["final_state_diff"] for b in built)
            plain = max(b["check_rel_per_state"] for b in built)
            print(f"{key} ({lang}): {MODELS[key]['title']}; at {built[0]['samples']} random"
                  f" states the derivatives of {len(built) - 1} cellarray implementations agree"
                  f" with CasADi's to {worst:.1e} of the largest derivative of the same kind"
                  f" ({plain:.1e} of the state's own); states after an RK4 batch agree to"
                  f" {drift:.1e} of max|x|.")


def label(b):
    """An implementation's name, `auto`'s pick marked."""
    return b["impl"] + (" (`auto`)" if b["auto"] else "")


def timing_cells(b, cas):
    """The four timing columns of a record against CasADi's record `cas`."""
    n = b["cells"]
    return (f"{fmt_time(b['rk4_median_s'])} ({fmt_time(b['rk4_best_s'])})"
            f" | {b['rk4_median_s'] / cas['rk4_median_s']:.2f} "
            f"| {fmt_time(b['deriv_median_s'] / n)} ({fmt_time(b['deriv_best_s'] / n)})"
            f" | {b['deriv_median_s'] / cas['deriv_median_s']:.2f}")


def machine():
    """A description of this machine and the run."""
    load = run(["uptime"]).strip()
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    gcc = run(["gcc", "--version"]).splitlines()[0]
    return {"cpu": cpu, "cores": os.cpu_count(), "uptime": load, "gcc": gcc,
            "python": platform.python_version()}


def main():
    """Run the comparison; the exit code (0 ok, 1 failure, 3 skipped)."""
    args = parse_args()
    try:
        import casadi as ca
    except ImportError:
        print("skipped: casadi is not importable; run runtime/benches/casadi_setup.sh and use "
              "target/bench-venv-casadi/bin/python", file=sys.stderr)
        return 3
    if not Path(args.cellc).exists():
        print(f"error: no cellc at {args.cellc}; cargo build --release -p cellc-cli",
              file=sys.stderr)
        return 1
    work = Path(args.work)
    json_path = Path(args.json) if args.json else work / "casadi_compare.jsonl"
    keys = [k for k in args.models.split(",") if k]
    for k in keys:
        if k not in MODELS:
            print(f"error: unknown model {k}; use {', '.join(MODELS)}", file=sys.stderr)
            return 1
    info = machine()
    info.update({"run": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                 "casadi": ca.__version__, "gcc_flags": GCC_FLAGS, "rounds": args.rounds,
                 "cellc": args.cellc})
    print(f"# {info['run']}: casadi {info['casadi']}, {info['gcc']} {' '.join(GCC_FLAGS)}, "
          f"{info['cpu']} ({info['cores']} cores); uptime: {info['uptime']}")
    results = {}
    try:
        for key in keys:
            results[key] = run_model(ca, args, key, work / key)
    except Failure as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print_table(results)
    json_path.parent.mkdir(parents=True, exist_ok=True)
    with open(json_path, "w") as f:
        f.write(json.dumps({"kind": "run", **info}) + "\n")
        for key, langs in results.items():
            for b in (b for built in langs.values() for b in built):
                rec = {k: v for k, v in b.items() if k not in ("src", "obj")}
                rec["kind"] = "result"
                f.write(json.dumps(rec) + "\n")
    print(f"(JSON lines: {json_path}; uptime after: {run(['uptime']).strip()})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
