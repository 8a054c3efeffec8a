"""Starting a run from a posture (`simulate(x0=…)`: a dict by name, an array, a trim result,
a posture file), chaining runs through `Result.final_state`, the refusals (the runtime's one
check: unknown names, values that are not finite, coordinates outside their limits), and
joint limits reported as `LimitWarning` — each against what `cellc simulate` does."""

import json
import math
import os
import subprocess
import warnings
from pathlib import Path
from typing import Any, List, Tuple, cast

import numpy as np
import numpy.typing as npt
import pytest

import cellarray as ca
from conftest import Cellc

ARM = "examples/arm26.cell"


def read_csv(text: str) -> Tuple[List[str], npt.NDArray[np.float64]]:
    lines = text.strip().splitlines()
    return lines[0].split(","), np.array([[float(v) for v in l.split(",")] for l in lines[1:]])


@pytest.fixture(scope="module")
def ep(tmp_path_factory: pytest.TempPathFactory, cellc: Cellc) -> Path:
    """The trimmed posture of the first EP of movement 1→4, as `cellc trim` writes it."""
    path = tmp_path_factory.mktemp("start") / "ep.json"
    path.write_text(
        cellc("trim", ARM, "--model", "Arm26", "--hold", "psi=76.4deg", "--hold", "phi=61.1deg", "--free", "*.u", "--u-des", "0.1", "--format", "json")
    )
    return path


def test_every_form_of_x0_starts_where_the_cli_starts(ep: Path, cellc: Cellc) -> None:
    m = ca.load(ARM, "Arm26")
    trim = json.loads(ep.read_text())
    inputs = {k: v for k, v in trim["inputs"].items()}
    out = cellc("simulate", ARM, "--model", "Arm26", "--t-end", "0.05", "--dt", "1e-3", "--states", "--init", str(ep), "--init-inputs")
    header, data = read_csv(out)
    x_cli = data[:, 1 + len(m.output_names) :]
    runs = {
        "path": m.simulate(0.05, dt=1e-3, inputs=inputs, record_states=True, x0=ep),
        "str path": m.simulate(0.05, dt=1e-3, inputs=inputs, record_states=True, x0=str(ep)),
        "trim dict": m.simulate(0.05, dt=1e-3, inputs=inputs, record_states=True, x0=trim),
        "states dict": m.simulate(0.05, dt=1e-3, inputs=inputs, record_states=True, x0=trim["states"]),
        "array": m.simulate(0.05, dt=1e-3, inputs=inputs, record_states=True, x0=np.array([trim["states"][s] for s in m.state_names])),
        "list": m.simulate(0.05, dt=1e-3, inputs=inputs, record_states=True, x0=[trim["states"][s] for s in m.state_names]),
    }
    for what, r in runs.items():
        np.testing.assert_array_equal(r.x, x_cli, err_msg=what)
    x = runs["path"].x
    assert x is not None
    np.testing.assert_array_equal(x[0], [trim["states"][s] for s in m.state_names])


def test_names_degrees_and_defaults(cellc: Cellc) -> None:
    m = ca.load(ARM, "ArmMechanics")
    r = m.simulate(0.01, dt=1e-3, record_states=True, x0={"psi": "30deg", "phi.rate": 2.0})
    assert r.x is not None
    x = dict(zip(m.state_names, r.x[0]))
    assert x["psi.q"] == 30 * math.pi / 180
    assert x["phi.rate"] == 2.0
    assert x["phi.q"] == m.x0[m.state_names.index("phi.q")], "not given: the model's initial value"
    _, data = read_csv(cellc("simulate", ARM, "--model", "ArmMechanics", "--t-end", "0.01", "--dt", "1e-3", "--states", "--state", "psi=30deg,phi.rate=2"))
    np.testing.assert_array_equal(r.x, data[:, 1 + len(m.output_names) :])


def test_runs_chain_through_the_final_state() -> None:
    m = ca.load(ARM, "ArmMechanics")
    start = {"psi": 40 * math.pi / 180, "phi": 80 * math.pi / 180}
    whole = m.simulate(0.8, dt=1e-3, record_states=True, x0=start)
    first = m.simulate(0.4, dt=1e-3, record_states=True, x0=start)
    second = m.simulate(0.4, dt=1e-3, record_states=True, x0=first.final_state)
    assert whole.x is not None and first.x is not None and second.x is not None
    np.testing.assert_array_equal(second.x[0], first.x[-1])
    assert tuple(first.final_state) == m.state_names
    end_whole = np.array(list(whole.final_state.values()))
    end_chain = np.array(list(second.final_state.values()))
    np.testing.assert_allclose(end_chain, end_whole, rtol=1e-12, atol=1e-12)
    assert abs(whole.x[-1, 0] - whole.x[0, 0]) > 0.1, "the arm moved"


def test_bad_start_values_are_refused_by_name(tmp_path: Path) -> None:
    m = ca.load(ARM, "Arm26")
    with pytest.raises(KeyError, match="no state or coordinate `ph`; did you mean `phi`"):
        m.simulate(0.01, dt=1e-3, x0={"ph": 1.0})
    with pytest.raises(KeyError, match="did you mean `MEF.lCE`"):
        m.simulate(0.01, dt=1e-3, x0={"MEF.lce": 0.1})
    with pytest.raises(ValueError, match="`psi.rate` = NaN is not a finite number"):
        m.simulate(0.01, dt=1e-3, x0={"psi.rate": math.nan})
    with pytest.raises(ValueError, match="`phi` = inf is not a finite number"):
        m.simulate(0.01, dt=1e-3, x0={"phi": math.inf})
    with pytest.raises(ValueError, match=r"`phi` = 170.0° is outside the limits of `phi`, \[0.0°, 160.0°\]"):
        m.simulate(0.01, dt=1e-3, x0={"phi": "170deg"})
    with pytest.raises(ValueError, match="outside the limits of `psi`"):
        m.simulate(0.01, dt=1e-3, x0={"states": {"psi.q": -2.0}})
    x = m.x0.copy()
    x[m.state_names.index("phi.q")] = 3.0
    with pytest.raises(ValueError, match=r"x0: `phi` = 3 is outside the limits of `phi`, \[0, 2.79"):
        m.simulate(0.01, dt=1e-3, x0=x)
    with pytest.raises(ValueError, match="one value per state, 16"):
        m.simulate(0.01, dt=1e-3, x0=[0.0, 1.0])
    with pytest.raises(ValueError, match="is not a number"):
        m.simulate(0.01, dt=1e-3, x0={"psi": "north"})
    with pytest.raises(TypeError, match="must be a number"):
        m.simulate(0.01, dt=1e-3, x0={"psi": None})
    with pytest.raises(TypeError, match="x0 must be"):
        m.simulate(0.01, dt=1e-3, x0=cast(Any, object()))  # not a start, on purpose
    bad = tmp_path / "bad.json"
    bad.write_text('{"states": {"phi.q": null}}')
    with pytest.raises(ValueError, match="`phi.q` = NaN is not a finite number"):
        m.simulate(0.01, dt=1e-3, x0=bad)
    bad.write_text('{"x": {}}')
    with pytest.raises(ValueError, match='no "states"'):
        m.simulate(0.01, dt=1e-3, x0=bad)
    with pytest.raises(ValueError, match="cannot read"):
        m.simulate(0.01, dt=1e-3, x0=tmp_path / "missing.json")


def test_a_coordinate_leaving_its_limits_warns_as_the_cli_does(repo: str) -> None:
    m = ca.load(ARM, "Arm26")
    # muscles off: the arm falls, the elbow past 0 at t = 0.358 and the shoulder past -60°
    with pytest.warns(ca.LimitWarning) as got:
        m.simulate(1.0, dt=1e-3)
    messages = [str(w.message) for w in got if issubclass(w.category, ca.LimitWarning)]
    assert any(s.startswith("coordinate `phi` left its limits [0, 2.79") and "at t = 0.358 (phi = -0.00835" in s for s in messages), messages
    assert any(s.startswith("coordinate `psi` left its limits [-1.047") for s in messages), messages
    cli = subprocess.run(
        [os.environ.get("CELLARRAY_CELLC") or os.path.join(repo, "target", "debug", "cellc"), "simulate", ARM, "--model", "Arm26", "--t-end", "1", "--dt", "1e-3"], capture_output=True, text=True, cwd=repo
    )
    shown = [l.removeprefix("warning: ") for l in cli.stderr.splitlines() if "left its limits" in l]
    assert messages == shown
    # the warning points at the caller, and a run within its limits says nothing
    assert got[0].filename == __file__
    with warnings.catch_warnings():
        warnings.simplefilter("error", ca.LimitWarning)
        m.simulate(0.05, dt=1e-3)
