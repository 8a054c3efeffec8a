"""The Python API against the `cellc` command line (the same library, reached another way:
the numbers must be the same to the last bit) and against first principles."""

import csv
import io
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from typing import Any, Callable, Dict, List, Tuple, Type, cast

import numpy as np
import numpy.typing as npt
import pytest

import cellarray as ca
from conftest import Cellc


def read_csv(text: str) -> Tuple[List[str], npt.NDArray[np.float64]]:
    rows = list(csv.reader(io.StringIO(text)))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


# --- simulation equals the CLI's, bit for bit


@pytest.mark.parametrize(
    "file,model,args,kwargs",
    [
        ("examples/thesis6.cell", "Thesis6", ["--dt", "1e-3", "--all-inputs", "step(0.5, 1)"], dict(dt=1e-3, all_inputs="step(0.5, 1)")),
        ("examples/loads.cell", "Bench", ["--dt", "1e-4", "--input", "act.all=sine(0.5, 2, 0)"], dict(dt=1e-4, inputs={"act.all": "sine(0.5, 2, 0)"})),
        ("examples/tunable.cell", "Tuned", ["--dt", "1e-4", "--param", "k=70", "--all-inputs", "ramp(0, 0.5, 1)"], dict(dt=1e-4, params={"k": 70}, all_inputs="ramp(0, 0.5, 1)")),
        ("examples/thesis6.cell", "Thesis6", ["--all-inputs", "pulse(0.2, 0.1, 1)"], dict(all_inputs="pulse(0.2, 0.1, 1)")),
        ("examples/thesis6.cell", "Thesis6", ["--dt", "1e-2", "--method", "trapezoid", "--all-inputs", "1"], dict(dt=1e-2, method="trapezoid", all_inputs=1.0)),
        ("examples/mc_load.cell", "Rod", ["--dt", "1e-3", "--every", "10", "--all-inputs", "broadcast(0.5, 20, 1)"], dict(dt=1e-3, every=10, all_inputs="broadcast(0.5, 20, 1)")),
    ],
)
def test_simulate_equals_the_cli(cellc: Cellc, file: str, model: str, args: List[str], kwargs: Dict[str, Any]) -> None:
    out = cellc("simulate", file, "--model", model, "--t-end", "1", "--states", *args)
    header, data = read_csv(out)
    m = ca.load(file, model)
    r = m.simulate(1.0, record_states=True, **kwargs)
    assert tuple(header) == ("t",) + m.output_names + m.state_names
    assert r.x is not None
    assert r.y.shape == (len(data), len(m.output_names)) and r.x.shape == (len(data), len(m.state_names))
    np.testing.assert_array_equal(r.t, data[:, 0])
    np.testing.assert_array_equal(r.y, data[:, 1 : 1 + len(m.output_names)])
    np.testing.assert_array_equal(r.x, data[:, 1 + len(m.output_names) :])
    for k, name in enumerate(m.output_names):
        np.testing.assert_array_equal(r[name], data[:, 1 + k])
    assert r.stats["samples"] == len(data)


def test_arrays_callables_and_table_files_give_the_same_run(tmp_path: Path) -> None:
    m = ca.load("examples/thesis6.cell", "Thesis6")
    t = np.linspace(0, 1, 11)
    v = np.sin(3 * t)
    path = tmp_path / "profile.csv"
    path.write_text("t,v\n" + "".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(t, v)))
    from_file = m.simulate(1.0, dt=1e-3, all_inputs=f"table({path})")
    from_arrays = m.simulate(1.0, dt=1e-3, all_inputs=(t, v))
    np.testing.assert_array_equal(from_file.y, from_arrays.y)
    # a callable: the same piecewise-linear profile, evaluated in Python
    from_callable = m.simulate(1.0, dt=1e-3, all_inputs=lambda s: float(np.interp(s, t, v)))
    np.testing.assert_allclose(from_callable.y, from_arrays.y, rtol=0, atol=1e-12 * np.abs(from_arrays.y).max())
    # a number is a constant
    np.testing.assert_array_equal(m.simulate(0.5, dt=1e-3, all_inputs=0.7).y, m.simulate(0.5, dt=1e-3, all_inputs="const(0.7)").y)


def test_results_are_views_of_one_buffer_not_copies_per_sample() -> None:
    m = ca.load("examples/thesis6.cell", "Thesis6")
    r = m.simulate(1.0, dt=1e-3, all_inputs="step(0.5, 1)", record_states=True)
    assert isinstance(r.y.base, (bytes, memoryview)) or isinstance(getattr(r.y.base, "base", None), bytes)
    assert np.shares_memory(r["F_L"], r.y) and np.shares_memory(r.states[m.state_names[0]], r.x)
    assert not r.y.flags.writeable


def test_a_newton_check_on_the_thesis_worked_example() -> None:
    """Thesis6 driven fully on: at rest the end force equals what the matrices say, f = 0 →
    x = -A⁻¹ B u, and F_L = C x + D u (first principles, not the simulator)."""
    m = ca.load("examples/thesis6.cell", "Thesis6")
    mats = m.matrices()
    a, b, c, d = (mats[k].toarray() for k in "ABCD")
    u = np.zeros(len(m.input_names))
    for name in m.control_names:
        u[m.input_names.index(name)] = 1.0
    r = m.simulate(60.0, dt=1e-3, all_inputs=1.0, every=1000, record_states=True)
    assert r.x is not None
    x_end = r.x[-1]
    free = [i for i in range(len(m.state_names))]
    x_eq = np.linalg.lstsq(a[np.ix_(free, free)], -(b @ u)[free], rcond=None)[0]
    np.testing.assert_allclose(c @ x_eq + d @ u, r.y[-1], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(x_end, x_eq, rtol=1e-6, atol=1e-9)


# --- matrices, linearisation, analysis, topologies equal the CLI's


def test_matrices_equal_the_cli(cellc: Cellc) -> None:
    want = json.loads(cellc("matrices", "examples/tour.cell", "--model", "Bridge"))
    m = ca.load("examples/tour.cell", "Bridge")
    assert (tuple(want["states"]), tuple(want["inputs"]), tuple(want["outputs"])) == (m.state_names, m.input_names, m.output_names)
    got = m.matrices()
    for k in "ABCD":
        dense = np.zeros(want[k]["shape"])
        for i, j, v in want[k]["entries"]:
            dense[i, j] = v
        np.testing.assert_array_equal(got[k].toarray(), dense)


def test_linearize_equals_the_cli(cellc: Cellc, tmp_path: Path) -> None:
    file, name = "examples/tour.cell", "Bridge"
    m = ca.load(file, name)
    x = m.x0 + 0.01 * np.arange(len(m.state_names))
    point = tmp_path / "op.json"
    point.write_text(json.dumps({"x": dict(zip(m.state_names, x.tolist())), "t": 0.25}))
    want = json.loads(cellc("linearize", file, "--model", name, "--at", str(point)))
    got = m.linearize(x=x, t=0.25)
    for k in "ABCD":
        dense = np.zeros(want[k]["shape"])
        for i, j, v in want[k]["entries"]:
            dense[i, j] = v
        np.testing.assert_array_equal(got[k].toarray(), dense)
    np.testing.assert_array_equal(got["operating_point"]["dx"], want["operating_point"]["dx"])
    # by names: the rest keep their initial value
    first = m.state_names[0]
    one = m.linearize(x={first: 0.5})
    assert one["operating_point"]["x"][first] == 0.5


def test_linearize_of_a_nonlinear_model_matches_finite_differences() -> None:
    """A (and B) of a nonlinear model against central differences of dx = f(x, u), the
    derivative the linearisation reports at each point."""
    m = ca.load("examples/stiffening.cell", _first_model("examples/stiffening.cell"))
    x = m.x0 + 1e-2 * (1 + np.arange(len(m.state_names))) / len(m.state_names)
    u = np.full(len(m.input_names), 0.3)
    lin = m.linearize(x=x, u=u)
    assert not m.is_linear
    f: Callable[[npt.NDArray[np.float64], npt.NDArray[np.float64]], ca.Named] = lambda xx, uu: m.linearize(x=xx, u=uu)["operating_point"]["dx"]
    h = 1e-6
    a = np.column_stack([(f(x + h * e, u) - f(x - h * e, u)) / (2 * h) for e in np.eye(len(x))])
    b = np.column_stack([(f(x, u + h * e) - f(x, u - h * e)) / (2 * h) for e in np.eye(len(u))])
    scale = max(1.0, np.abs(lin["A"].toarray()).max())
    np.testing.assert_allclose(lin["A"].toarray(), a, rtol=0, atol=1e-6 * scale)
    np.testing.assert_allclose(lin["B"].toarray(), b, rtol=0, atol=1e-6 * scale)


def _first_model(path: str) -> str:
    with open(path) as f:
        for line in f:
            if line.startswith(("array ", "system ")):
                return line.split()[1]
    raise AssertionError(f"no model in {path}")


def test_analyze_equals_the_cli(cellc: Cellc) -> None:
    for model in ["FourParallel", "Solenoid18"]:
        want = json.loads(cellc("analyze", "examples/analysis.cell", "--model", model, "--pmf", "0.5"))
        got = ca.load("examples/analysis.cell", model).analyze(pmf=0.5)
        assert got == want


def test_topologies_and_their_table_equal_the_cli(cellc: Cellc) -> None:
    assert list(ca.topologies(5)) == cellc("enumerate", "5").split("\n")[:-1]
    assert ca.count_topologies(12) == int(cellc("enumerate", "12", "--count"))
    assert list(ca.topologies(6, start=10, end=20)) == cellc("enumerate", "6").split("\n")[10:20]
    text = cellc("enumerate", "6", "--analyze")
    lines = text.strip().split("\n")
    header = lines[0].split(",")
    table = ca.topology_table(6)
    assert header == ["fingerprint"] + list(ca.TOPOLOGY_COLUMNS)
    assert len(table) == len(lines) - 1
    for row, line in zip(table, lines[1:]):
        fp, rest = line.rsplit('"', 1)
        assert row["fingerprint"] == fp.strip('"')
        assert [row[c] for c in ca.TOPOLOGY_COLUMNS] == [float(v) for v in rest.strip(",").split(",")]
    part = ca.topology_table(6, start=5, end=17)
    assert (part == table[5:17]).all()


def test_topology_table_with_another_cell(cellc: Cellc, tmp_path: Path) -> None:
    cells = tmp_path / "cells.cell"
    cells.write_text("cell Stiff { param k = 1.0; input theta; force = k*(xR - xL) + theta; }\n")
    want = cellc("enumerate", "4", "--analyze", "--cells", str(cells), "--cell", "Stiff(k = 3)").strip().split("\n")[1:]
    got = ca.topology_table(4, cells=cells, cell="Stiff(k = 3)")
    assert [float(v) for v in want[0].rsplit('"', 1)[1].strip(",").split(",")] == [got[0][c] for c in ca.TOPOLOGY_COLUMNS]
    # four springs of stiffness 3 in series: 3/4
    series = got[got["fingerprint"] == "[# | 1 | 1 | 1 | 1 ; 1 | 1 | 1 | 1 | #]"]
    assert math.isclose(series["stiffness"][0], 3 / 4, rel_tol=1e-12)


def test_same_and_mirror_equal_the_cli(cellc: Cellc) -> None:
    a, b = "[# | 3 | 1 ; 2 | 1 | #]", "[# | 1 | 3 ; 1 | 2 | #]"
    assert ca.same(a, b) == cellc("same", a, b).strip() == "mirror"
    assert ca.same(a, a) == "identical"
    assert ca.same(a, "[# | 1 | 1 ; 1 | 1 | #]") == "neither"
    assert ca.mirror(a) == cellc("mirror", a).strip()
    m = ca.load("examples/thesis6.cell", "Thesis6")
    fp = m.topology()
    assert fp is not None
    assert ca.same(m, fp) == "identical"


# --- morphological computation against a plug-in estimate written here


def _entropy(*cols: npt.NDArray[np.int_]) -> float:
    _, counts = np.unique(np.stack(cols, axis=1), axis=0, return_counts=True)
    p = counts / counts.sum()
    return float(-(p * np.log2(p)).sum())


def _bins(x: npt.NDArray[np.float64], n: int) -> npt.NDArray[np.int_]:
    lo, hi = x.min(), x.max()
    binned: npt.NDArray[np.int_] = np.minimum(((x - lo) / (hi - lo) * n).astype(int), n - 1)
    return binned


def test_mc_binning_equals_plug_in_entropies() -> None:
    rng = np.random.default_rng(7)
    a = rng.random(4000)
    w = np.cumsum(rng.standard_normal(4000)) * 0.1 + a
    got = ca.mc((w, a), lag=1, estimator="binning", bins=6)
    wb, ab = _bins(w, 6), _bins(a, 6)
    wn, w0, a0 = wb[1:], wb[:-1], ab[:-1]
    # I(W'; W | A) = H(W', A) + H(W, A) − H(W', W, A) − H(A)
    mc_w = _entropy(wn, a0) + _entropy(w0, a0) - _entropy(wn, w0, a0) - _entropy(a0)
    mc_a = _entropy(wn, w0) + _entropy(a0, w0) - _entropy(wn, a0, w0) - _entropy(w0)
    assert math.isclose(got["mc_w_bits"], mc_w, rel_tol=1e-12, abs_tol=1e-12)
    assert math.isclose(got["mc_a_bits"], mc_a, rel_tol=1e-12, abs_tol=1e-12)
    assert got["samples"] == 3999
    knn = ca.mc([(w, a)], estimator="knn", k=4)
    assert knn["mc_w_bits"] > 0


# --- bad input: exceptions with clear messages, never a crash


def test_compile_errors_are_located() -> None:
    with pytest.raises(ca.CompileError) as e:
        ca.loads("cell X {\n  force = k*(xR - xL);\n}\narray A { cell = X; fingerprint = [# ; 1 | #]; }\n", "A", name="bad.cell")
    msg = str(e.value)
    assert "bad.cell:2:" in msg and "^" in msg and "error[E" in msg
    with pytest.raises(ca.CompileError, match="no array or system named `Nope`; the models are: Thesis6"):
        ca.load("examples/thesis6.cell", "Nope")
    with pytest.raises(FileNotFoundError, match="no_such_file.cell"):
        ca.load("examples/no_such_file.cell", "X")
    assert issubclass(ca.CompileError, ValueError)


def test_bad_arguments_raise_clear_exceptions() -> None:
    m = ca.load("examples/thesis6.cell", "Thesis6")
    cases: List[Tuple[Dict[str, Any], Type[Exception], str]] = [
        (dict(t_end=1, dt=1e-3, inputs={"nope": 1}), ValueError, "has no input `nope`; its inputs are: zL, zR"),
        (dict(t_end=1, dt=1e-3, inputs={"zR": float("nan")}), ValueError, "must be a finite number"),
        (dict(t_end=1, dt=1e-3, inputs={"zR": "stepp(1)"}), ValueError, "bad signal for input `zR`"),
        (dict(t_end=1, dt=1e-3, inputs={"zR": [1, 2, 3]}), TypeError, "expected a number, a signal text"),
        (dict(t_end=1, dt=1e-3, inputs={"zR": (np.array([0, 1]), np.array([1]))}), ValueError, "as many values as times"),
        (dict(t_end=1, dt=1e-3, inputs={"zR": (np.array([1, 0]), np.array([1, 2]))}), ValueError, "times must increase"),
        (dict(t_end=1, dt=1e-3, params={"k": 1}), ValueError, "no tunable param `k`"),
        (dict(t_end="1", dt=1e-3), TypeError, "t_end must be a number"),
        (dict(t_end=-1, dt=1e-3), ValueError, "t_end must be a positive time"),
        (dict(t_end=1, dt=0), ValueError, "dt must be a positive step"),
        (dict(t_end=1, method="euler", dt=1e-3), ValueError, "method must be one of 'rk4', 'dopri5', 'trapezoid', not 'euler'"),
        (dict(t_end=1, method="rk4"), ValueError, "needs a step"),
        (dict(t_end=1, dt=1e-3, rtol=1e-3, method="rk4"), ValueError, "rtol and atol"),
        (dict(t_end=1, dt=1e-3, every=0), ValueError, "every must be"),
    ]
    for kwargs, exc, text in cases:
        with pytest.raises(exc) as e:
            m.simulate(**kwargs)
        assert text in str(e.value), (kwargs, str(e.value))
    # a caret under the bad part of a signal
    with pytest.raises(ValueError) as e:
        m.simulate(1, dt=1e-3, inputs={"zR": "step(0.1, x)"})
    assert "^" in str(e.value) and "the forms are" in str(e.value)
    t = ca.load("examples/tunable.cell", "Tuned")
    with pytest.raises(ValueError, match="a mass must be positive"):
        t.simulate(0.1, dt=1e-4, params={"m": -1})
    with pytest.raises(TypeError):
        ca.load(cast(Any, 3), "Thesis6")  # not a path, on purpose
    with pytest.raises(ValueError, match="1 to"):
        ca.count_topologies(0)
    with pytest.raises(ValueError):
        ca.same("[# | 3 | 1 ; 2 | #]", "[# ; 1 | #]")
    with pytest.raises(ValueError, match="has no state `nope`"):
        m.linearize(x={"nope": 1})
    with pytest.raises(ValueError, match="a value is not finite"):
        ca.mc((np.array([1.0, np.nan, 2.0]), np.array([1.0, 2.0, 3.0])))


def test_a_failing_callable_is_an_exception_and_the_interpreter_lives_on() -> None:
    m = ca.load("examples/thesis6.cell", "Thesis6")

    def boom(t: float) -> float:
        if t > 0.01:
            raise RuntimeError("boom at %g" % t)
        return 0.0

    with pytest.raises(RuntimeError, match="boom"):
        m.simulate(1.0, dt=1e-3, all_inputs=boom)
    with pytest.raises(ValueError, match="returned NaN"):
        m.simulate(1.0, dt=1e-3, inputs={"zR": lambda t: float("nan")})
    with pytest.raises(TypeError, match="must return a number"):
        m.simulate(1.0, dt=1e-3, inputs={"zR": cast(Any, lambda t: "x")})  # not a number, on purpose
    assert m.simulate(0.01, dt=1e-3).t[-1] == 0.01


def test_a_diverging_run_is_a_simulation_error() -> None:
    # RK4 far beyond its stability limit (the CLI's divergence case)
    m = ca.load("examples/thesis6.cell", "Thesis6")
    with pytest.raises(ca.SimulationError, match="(?s)diverged at t = .* became .*method=\"trapezoid\""):
        m.simulate(5000.0, dt=0.5, all_inputs=1.0)


def test_long_calls_release_the_gil() -> None:
    m = ca.load("runtime/benches/models/big1000.cell", _big_model())
    ticks: List[float] = []
    done = threading.Event()

    def count() -> None:
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.005)

    th = threading.Thread(target=count)
    th.start()
    t0 = time.perf_counter()
    m.simulate(3.0, dt=1e-4, all_inputs=1.0)
    t1 = time.perf_counter()
    done.set()
    th.join()
    during = [t for t in ticks if t0 < t < t1]
    # the other thread ran all along: ticks every ~5 ms, not one stall for the whole run
    assert t1 - t0 > 0.2 and len(during) > 0.3 * (t1 - t0) / 0.005


def _big_model() -> str:
    with open("runtime/benches/models/big1000.cell") as f:
        for line in f:
            if line.startswith("array "):
                return line.split()[1]
    raise AssertionError("no array in big1000.cell")


LONG_CALLS = {
    "simulate": f"""
m = ca.load("runtime/benches/models/big1000.cell", "{_big_model()}")
go = lambda: m.simulate(1e4, dt=1e-4, all_inputs=1.0)
""",
    # the MC estimate has no place to stop: it runs on a thread of its own that Ctrl-C abandons
    "mc": """
import numpy as np
rng = np.random.default_rng(1)
w, a = rng.random((400000, 2)), rng.random((400000, 2))
go = lambda: ca.mc((w, a), estimator="knn", k=4)
""",
}


@pytest.mark.parametrize("call", sorted(LONG_CALLS))
def test_ctrl_c_interrupts_a_long_call(call: str) -> None:
    # the child installs Python's Ctrl-C handler itself: a runner started in the background
    # (`nohup ./scripts/test &`) passes SIGINT on as ignored, and Python then installs none
    code = "import signal, sys, time, cellarray as ca\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n" + LONG_CALLS[call] + textwrap.dedent(
        """
        print("ready", flush=True)
        t0 = time.perf_counter()
        try:
            go()
        except KeyboardInterrupt:
            print("interrupted after %.2f s" % (time.perf_counter() - t0), flush=True)
            sys.exit(0)
        sys.exit(3)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout is not None
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    try:
        out, _ = p.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        p.kill()
        raise AssertionError("Ctrl-C did not stop the call within 20 s")
    assert p.returncode == 0 and "interrupted after" in out, out


def test_loading_one_model_warns_only_about_that_model() -> None:
    """examples/analysis.cell warns (W0202) about its array Recruit14: loading another model
    of the file says nothing, loading Recruit14 gives the located warning."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ca.load("examples/analysis.cell", "FourParallel")
    with pytest.warns(UserWarning, match=r"W0202.*Recruit14"):
        ca.load("examples/analysis.cell", "Recruit14")


@pytest.mark.parametrize("method", ["binning", "knn"])
def test_mc_equals_the_cli(cellc: Cellc, tmp_path: Path, method: str) -> None:
    # one simulated run of the MC example model, read by both from the same CSV
    run = tmp_path / "run.csv"
    cellc("simulate", "examples/mc_load.cell", "--model", "Rod", "--t-end", "4", "--dt", "1e-3",
          "--every", "10", "--all-inputs", "broadcast(0.5, 20, 1)", "--controls", "--out", str(run))
    head = run.read_text().splitlines()[0].split(",")
    data = np.loadtxt(run, delimiter=",", skiprows=1)
    world = data[:, [head.index("x"), head.index("v")]]
    action = data[:, [head.index("act.g1"), head.index("act.g2")]]
    want = json.loads(cellc("mc", str(run), "--world", "x,v", "--action", "act.g1,act.g2", "--lag", "3",
                            "--method", method, "--bins", "6", "--format", "json"))
    got = ca.mc([(world, action)], lag=3, estimator=method, bins=6)
    for key in ("mc_w_bits", "mc_a_bits", "mc_w_normalised", "mc_a_normalised", "world_states", "samples"):
        assert got[key] == want[key], key
