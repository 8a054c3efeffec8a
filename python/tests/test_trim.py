"""Model.trim: the same equilibrium posture as `cellc trim`, from the one library request
(`cellarray_studio::control::trim_request`), and its refusals by argument."""

import json
import math
from typing import Any, cast

import pytest

import cellarray as ca
from conftest import Cellc

ARM = "examples/arm26.cell"


def test_trim_equals_the_cli_and_starts_a_run_at_rest(cellc: Cellc) -> None:
    m = ca.load(ARM, "Arm26")
    t = m.trim({"psi": "76.4deg", "phi": "61.1deg"}, "*.u", u_des=0.1)
    out = cellc("trim", ARM, "--model", "Arm26", "--hold", "psi=76.4deg,phi=61.1deg",
                "--free", "*.u", "--u-des", "0.1", "--format", "json")
    assert t == json.loads(out)
    assert t["states"]["psi.q"] == pytest.approx(math.radians(76.4), abs=1e-15)
    assert t["residual"] < 1e-5
    assert sorted(t["free"]) == sorted(n for n in m.input_names if n.endswith(".u"))
    # a run from the trimmed state, its inputs held, stays put
    held = {n: f"const({v!r})" for n, v in t["inputs"].items()}
    r = m.simulate(0.2, dt=1e-3, x0=t, inputs=held)
    assert abs(r["psi"][-1] - r["psi"][0]) < 1e-6


def test_trim_refuses_by_argument() -> None:
    m = ca.load(ARM, "Arm26")
    with pytest.raises(KeyError, match="no coordinate or state `elbow`"):
        m.trim({"elbow": 1.0}, "*.u")
    with pytest.raises(KeyError, match=r"`\*\.x` matches no input"):
        m.trim({"psi": 1.0}, "*.x")
    with pytest.raises(ValueError, match="outside the limits of `phi`, \\[0.0°, 160.0°\\]"):
        m.trim({"phi": "170deg", "psi": 0.0}, "*.u")
    with pytest.raises(ValueError, match="bounds"):
        m.trim({"psi": 1.0}, "*.u", bounds=(1.0, 0.0))
    with pytest.raises(ValueError, match="u_des"):
        m.trim({"psi": 1.0}, "*.u", u_des=float("nan"))
    with pytest.raises(KeyError, match="no tunable param `nope`"):
        m.trim({"psi": 1.0}, "*.u", params={"nope": 1.0})
    with pytest.raises(ValueError, match="also free"):
        m.trim({"psi": 1.0}, "*.u", inputs={"MEF.u": 0.1})
    with pytest.raises(TypeError):
        m.trim(cast(Any, [("psi", 1.0)]), "*.u")  # not a mapping, on purpose
    with pytest.raises(ca.TrimInfeasible, match="the generalized force about `psi` cannot be balanced"):
        m.trim({"psi": "120deg", "phi": "10deg"}, "*.u", bounds=(0.0, 0.02))
