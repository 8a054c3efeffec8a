"""The package as its users meet it: pickling (a model travels as its source and compiles
again into an equal model; results pickle), the one naming scheme and its deprecated
aliases, errors that name their argument, located diagnostics as data, the version, and how
a model and a result show themselves in a notebook."""

from __future__ import annotations

import multiprocessing
import os
import pickle
import re
import subprocess
import warnings
from pathlib import Path
from typing import Any, Callable, Tuple, Type

import numpy as np
import pytest

import cellarray as ca
from conftest import REPO, Cellc


def _last_outputs(model: ca.Model) -> Tuple[float, ...]:
    """Run in a spawned worker: the model arrived pickled."""
    r = model.simulate(0.2, dt=1e-4, all_inputs="step(0.05, 1)")
    return tuple(float(v) for v in r.y[-1])


def test_a_model_pickles_as_its_source_and_comes_back_equal(tmp_path: Path) -> None:
    # a model with an import: the bundle carries both files
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "cells.cell").write_text("cell Spring { param k = 3.0; force = k*(xR - xL); }\n")
    (tmp_path / "main.cell").write_text('import "lib/cells.cell";\narray Two { cell = Spring; mass = 0.1; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; }\n')
    m = ca.load(tmp_path / "main.cell")
    data = pickle.dumps(m)
    assert b"param k = 3.0" in data, "the import's text travels in the pickle"
    for f in ("main.cell", "lib/cells.cell"):
        (tmp_path / f).unlink()  # the copy does not need the files any more
    back = pickle.loads(data)
    assert back == m and back is not m
    assert back.name == "Two" and back.state_names == m.state_names
    for key in "ABCD":
        assert (back.matrices()[key] != m.matrices()[key]).nnz == 0


def test_a_result_pickles_with_its_model() -> None:
    m = ca.load("examples/thesis6.cell")
    r = m.simulate(0.1, dt=1e-3, all_inputs="step(0.05, 1)", record_states=True, record_inputs=True)
    back = pickle.loads(pickle.dumps(r))
    for a, b in ((r.t, back.t), (r.y, back.y), (r.x, back.x), (r.u, back.u)):
        np.testing.assert_array_equal(a, b)
    assert back.model == m and back.final_state == r.final_state and back.stats == r.stats
    assert not back.y.flags.writeable, "read-only, as the original"
    assert pickle.loads(pickle.dumps(r.outputs)) == r.outputs


def test_models_go_to_spawned_processes_as_they_are() -> None:
    m = ca.load("examples/tunable.cell", "Tuned")
    want = _last_outputs(m)
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        got = pool.map(_last_outputs, [m, m, m])
    assert got == [want] * 3, "bit for bit the run in this process"


def test_one_naming_scheme() -> None:
    m = ca.load("examples/thesis6.cell")
    assert isinstance(m.state_names, tuple) and all(isinstance(n, str) for n in m.state_names)
    assert m.control_names == m.input_names[-6:] and m.param_names == tuple(m.params)
    r = m.simulate(0.05, dt=1e-3, all_inputs=1.0, record_states=True)
    assert r.x is not None
    # arrays by name through one mapping type, which is also the array in name order
    for named, names, arr in ((r.outputs, m.output_names, r.y), (r.states, m.state_names, r.x)):
        assert isinstance(named, ca.Named) and named.names == names and tuple(named) == names
        np.testing.assert_array_equal(np.asarray(named), arr)
        np.testing.assert_array_equal(named[names[0]], arr[:, 0])
    op = m.linearize(u={n: 1.0 for n in m.control_names})["operating_point"]
    for key, names in (("x", m.state_names), ("u", m.input_names), ("dx", m.state_names), ("y", m.output_names)):
        assert isinstance(op[key], ca.Named) and op[key].names == names, key
    assert op["u"]["theta[1]"] == 1.0
    # arithmetic stays what it was on the arrays
    assert isinstance(op["dx"] - op["dx"], np.ndarray) and np.linalg.norm(op["y"]) >= 0
    with pytest.raises(KeyError, match="no output `nope`; the outputs are: F_L, F_R"):
        r.outputs["nope"]


@pytest.mark.parametrize(
    "old, call",
    [
        ("Model.states", lambda m: m.states),
        ("Model.inputs", lambda m: m.inputs),
        ("Model.outputs", lambda m: m.outputs),
        ("Model.controls", lambda m: m.controls),
        ("simulate(states=…)", lambda m: m.simulate(0.01, dt=1e-3, states=True).x),
        ("indexing by position", lambda m: m.linearize()["operating_point"]["dx"][0]),
    ],
)
def test_the_old_spellings_still_work_and_warn(old: str, call: Callable[[ca.Model], Any]) -> None:
    m = ca.load("examples/thesis6.cell")
    with pytest.warns(DeprecationWarning, match=re.escape(old)):
        v = call(m)
    assert v is not None


def test_paths_that_are_not_files_raise_os_errors(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError) as e:
        ca.load(tmp_path / "missing.cell")
    assert e.value.filename == str(tmp_path / "missing.cell")
    with pytest.raises(IsADirectoryError):
        ca.load(tmp_path)


def test_compile_errors_carry_their_diagnostics() -> None:
    text = "cell X {\n  force = k*(xR - xL);\n}\narray A { cell = X; fingerprint = [# ; 1 | #]; }\n"
    with pytest.raises(ca.CompileError) as e:
        ca.loads(text, "A", name="bad.cell")
    ds = e.value.diagnostics
    assert ds and all(isinstance(d, ca.Diagnostic) for d in ds)
    first = ds[0]
    assert (first.severity, first.file, first.line) == ("error", "bad.cell", 2)
    assert re.fullmatch(r"E\d{4}", first.code or "") and first.column == 11 and "`k`" in first.message
    # the text is the CLI's, the data agree with it
    assert f"bad.cell:{first.line}:{first.column}" in str(e.value)


def test_load_takes_the_one_model_of_a_file_and_asks_when_there_are_several() -> None:
    assert ca.load("examples/thesis6.cell").name == "Thesis6"
    with pytest.raises(ValueError, match=r"defines 9 models \(ArmMechanics, Arm26, .*name the one to load"):
        ca.load("examples/arm26.cell")


@pytest.mark.parametrize(
    "call, exc, text",
    [
        (lambda m: m.simulate(1, dt=1e-3, every=2**64), ValueError, "every must be at most the run's number of steps, 1000"),
        (lambda m: m.simulate(1, dt=1e-3, every=10**18), ValueError, "every must be at most"),
        (lambda m: m.simulate(1, dt=1e-3, every=1.5), ValueError, "every must be a whole number"),
        (lambda m: list(ca.topologies(-1)), ValueError, "n (the number of cells) must be 1 to 50, not -1"),
        (lambda m: list(ca.topologies(2**70)), ValueError, "n (the number of cells) must be 1 to 50"),
        (lambda m: list(ca.topologies(4, start=-1)), ValueError, "start must be an index ≥ 0"),
        (lambda m: ca.topology_table(4, start=5, end=2), ValueError, "start must be below end (2), not 5"),
        (lambda m: ca.topology_table(4, end=10**9), ValueError, "end must be at most"),
        (lambda m: ca.mc((np.zeros(10), np.zeros(10)), lag=0), ValueError, "lag must be a whole number from 1"),
        (lambda m: ca.mc((np.zeros(10), np.zeros(10)), bins=1), ValueError, "bins must be a whole number from 2"),
        (lambda m: ca.mc((np.zeros(10), np.zeros(10)), estimator="kde"), ValueError, "estimator must be 'binning' or 'knn'"),
    ],
)
def test_argument_errors_name_the_argument_and_its_range(call: Callable[[ca.Model], Any], exc: Type[Exception], text: str) -> None:
    m = ca.load("examples/thesis6.cell")
    with pytest.raises(exc) as e:
        call(m)
    assert text in str(e.value)


def test_the_version_is_the_workspace_version(cellc: Cellc) -> None:
    assert re.fullmatch(r"\d+\.\d+\.\d+", ca.__version__)
    assert cellc("--version").split()[-1] == ca.__version__
    import importlib.metadata

    assert importlib.metadata.version("cellarray") == ca.__version__


def test_a_model_shows_its_drawing_and_names_in_a_notebook() -> None:
    m = ca.load("examples/thesis6.cell")
    page = m._repr_html_()
    assert "<svg" in page and "Thesis6" in page
    for name in (*m.output_names, "theta[1]"):
        assert f"<code>{name}</code>" in page
    assert page.count("<svg") == 1 and m.svg() in page, "the drawing is cellc draw's"
    arm = ca.load("examples/arm26.cell", "Arm26")
    assert "<svg" in arm._repr_html_() and "… and" in arm._repr_html_(), "long name lists are cut"


def test_a_result_becomes_a_dataframe_and_a_plot() -> None:
    pd = pytest.importorskip("pandas")
    m = ca.load("examples/thesis6.cell")
    r = m.simulate(0.05, dt=1e-3, all_inputs=1.0, record_states=True)
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame) and df.index.name == "t"
    assert list(df.columns) == list(m.output_names) + list(m.state_names)
    np.testing.assert_array_equal(df["F_L"].to_numpy(), r["F_L"])
    import matplotlib

    matplotlib.use("Agg")
    ax = r.plot()
    assert [line.get_label() for line in ax.get_lines()] == list(m.output_names)
    assert ax.get_xlabel() == "t (s)" and ax.get_title() == "Thesis6"
    ax = r.plot("p2", "v2")
    assert [line.get_label() for line in ax.get_lines()] == ["p2", "v2"]


def test_the_python_half_of_the_overhead_benchmark_runs_from_python_alone() -> None:
    """runtime/benches/python_overhead.py: the 1,000-cell model file, a short run."""
    out = subprocess.run(
        [os.environ.get("CELLARRAY_PYTHON", "python3"), "runtime/benches/python_overhead.py", "--rounds", "1", "--t-end", "0.01"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert "1198 states, 100 RK4 steps" in out, out


def test_no_warnings_from_a_clean_model() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ca.load("examples/thesis6.cell").simulate(0.01, dt=1e-3)


def test_topologies_from_start_none_begin_at_the_first() -> None:
    assert list(ca.topologies(4, start=None)) == list(ca.topologies(4)) == list(ca.topologies(4, start=0))
    assert (ca.topology_table(4, start=None) == ca.topology_table(4)).all()


def test_the_expansion_limit_is_set_checked_and_pickled(monkeypatch: pytest.MonkeyPatch) -> None:
    text = "cell C { param k = 1.0; force = k*(xR - xL); }\narray A { cell = C; mass = 0.01; fingerprint = [# | 3 | 3 ; 2 | 2 | #]; }\n"
    # four cells and one inner mass: a limit of 4 refuses the array, with E0130 at its cells
    ca.loads(text, "A", max_cells=5)
    with pytest.raises(ca.CompileError) as e:
        ca.loads(text, "A", max_cells=4)
    assert [d.code for d in e.value.diagnostics] == ["E0130"]
    assert e.value.diagnostics[0].line == 2
    m = ca.loads(text, "A", max_cells=100)
    assert m.max_cells == 100 and ca.loads(text, "A").max_cells is None
    # a pickled model carries its limit, and opens under it
    back = pickle.loads(pickle.dumps(m))
    assert back == m and back.max_cells == 100 and back.bundle().max_cells == 100
    # the CLI's environment variable, when no limit is given
    monkeypatch.setenv("CELLC_MAX_CELLS", "4")
    with pytest.raises(ca.CompileError, match="E0130"):
        ca.loads(text, "A")
    assert ca.loads(text, "A", max_cells=100).max_cells == 100
    monkeypatch.setenv("CELLC_MAX_CELLS", "lots")
    with pytest.raises(ValueError, match="CELLC_MAX_CELLS='lots' is not a count"):
        ca.loads(text, "A")
    monkeypatch.delenv("CELLC_MAX_CELLS")
    for bad, exc in [(True, TypeError), (2.5, TypeError), ("9", TypeError), (-1, ValueError), (2**64, ValueError)]:
        with pytest.raises(exc, match="max_cells"):
            ca.loads(text, "A", max_cells=bad)  # type: ignore[arg-type]
