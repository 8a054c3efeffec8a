"""Model.fit: the same answer as `cellc fit` (one library function), the same optimum as an
independent solver (scipy.optimize.least_squares over runs of Model.simulate, to 1e-6
relative), and its refusals."""

import json
import os
import tempfile
from typing import Dict

import numpy as np
import numpy.typing as npt
import pytest
from scipy.optimize import least_squares

import cellarray as ca
from conftest import Cellc

TUNED = "examples/tunable.cell"
STEP = "step(0.01, 1)"


def _measured(m: ca.Model, noise: float, seed: int) -> Dict[str, npt.NDArray[np.float64]]:
    r = m.simulate(0.2, 1e-4, all_inputs=STEP, every=20)
    rng = np.random.default_rng(seed)
    return {"t": r.t, "x": r["x"] + noise * rng.standard_normal(r.t.size)}


def test_fit_equals_the_cli(cellc: Cellc) -> None:
    m = ca.load(TUNED, "TunedBench")
    data = _measured(m, 1e-5, 1)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.csv")
        with open(path, "w") as f:
            f.write("t,x\n" + "".join(f"{float(t)!r},{float(x)!r}\n" for t, x in zip(data["t"], data["x"])))
        got = m.fit(path, {"kload": (20, 1, 100)}, columns=["x"], sigma={"x": 1e-5}, dt=1e-4, all_inputs=STEP)
        out = cellc("fit", TUNED, "--model", "TunedBench", "--data", path, "--dt", "1e-4",
                    "--all-inputs", STEP, "--var", "kload=20,1,100", "--column", "x",
                    "--sigma", "x=1e-5", "--format", "json")
    assert got == json.loads(out)
    assert got["variables"][0]["derivatives"] == "sensitivities"
    assert abs(got["variables"][0]["value"] - 30) < 4 * got["variables"][0]["std_error"]


def test_fit_starts_at_x0_as_the_cli_starts_at_state(cellc: Cellc) -> None:
    m = ca.load(TUNED, "TunedBench")
    r = m.simulate(0.2, 1e-4, all_inputs=STEP, every=20, x0={"tip.x": 0.002})
    data = {"t": r.t, "x": r["x"]}
    got = m.fit(data, {"kload": (20, 1, 100)}, columns=["x"], dt=1e-4, all_inputs=STEP, x0={"tip.x": 0.002})
    assert abs(got["variables"][0]["value"] / 30 - 1) < 1e-6
    # from the model's own start the same data give something else
    other = m.fit(data, {"kload": (20, 1, 100)}, columns=["x"], dt=1e-4, all_inputs=STEP)
    assert abs(other["variables"][0]["value"] / 30 - 1) > 1e-3
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.csv")
        with open(path, "w") as f:
            f.write("t,x\n" + "".join(f"{float(t)!r},{float(x)!r}\n" for t, x in zip(data["t"], data["x"])))
        out = cellc("fit", TUNED, "--model", "TunedBench", "--data", path, "--dt", "1e-4",
                    "--all-inputs", STEP, "--var", "kload=20,1,100", "--column", "x",
                    "--state", "tip.x=0.002", "--format", "json")
    assert json.loads(out)["variables"][0]["value"] == pytest.approx(got["variables"][0]["value"], rel=1e-12)
    with pytest.raises(KeyError, match="tip.y"):
        m.fit(data, {"kload": 20}, columns=["x"], dt=1e-4, all_inputs=STEP, x0={"tip.y": 1.0})


def test_fit_reaches_scipys_least_squares_optimum() -> None:
    m = ca.load(TUNED, "TunedBench")
    data = _measured(m, 2e-5, 2)
    start = np.array([20.0, 60.0])
    got = m.fit(data, {"kload": (start[0], 1, 100), "act.k": (start[1], 1, 200)}, columns=["x"], dt=1e-4, all_inputs=STEP)

    def residuals(p: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        r = m.simulate(0.2, 1e-4, all_inputs=STEP, every=20, params={"kload": p[0], "act.k": p[1]})
        out: npt.NDArray[np.float64] = r["x"] - data["x"]
        return out

    ref = least_squares(residuals, start, bounds=([1, 1], [100, 200]), xtol=1e-14, ftol=1e-14, gtol=1e-14)
    ours = np.array([v["value"] for v in got["variables"]])
    assert np.allclose(ours, ref.x, rtol=1e-6, atol=0), (ours, ref.x)


def test_fit_refusals() -> None:
    m = ca.load(TUNED, "TunedBench")
    data = _measured(m, 0.0, 3)
    with pytest.raises(ValueError, match="`b` is neither a tunable param"):
        m.fit(data, {"b": 450.0}, dt=1e-4, all_inputs=STEP)
    with pytest.raises(ValueError, match="no column `F`"):
        m.fit(data, {"kload": 20.0}, columns=["F"], dt=1e-4, all_inputs=STEP)
    with pytest.raises(ValueError, match="placeholder `\\$t_on` has no value"):
        m.fit(data, {"kload": 20.0}, dt=1e-4, all_inputs="step($t_on, 1)")
    with pytest.raises(ValueError, match="not within the bounds"):
        m.fit(data, {"kload": (200.0, 1.0, 100.0)}, dt=1e-4, all_inputs=STEP)
    with pytest.raises(KeyError, match="no input `nope`"):
        m.fit(data, {"kload": 20.0}, dt=1e-4, inputs={"nope": 1.0})
    # a switching time is a variable by its placeholder
    got = m.fit(data, {"t_on": (0.02, 0.0, 0.05)}, dt=1e-4, all_inputs="step($t_on, 1)", solver="nelder-mead")
    assert abs(got["variables"][0]["value"] - 0.01) < 2e-4
    assert got["variables"][0]["derivatives"] == "differences (a signal placeholder)"
