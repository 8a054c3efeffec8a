"""A model's drawing from Python (``Model.svg``, shown by ``_repr_html_`` in a notebook) is
the one ``cellc draw`` writes: the same library function, byte for byte."""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import pytest

import cellarray as ca


@pytest.mark.parametrize("file, model", [("examples/thesis6.cell", "Thesis6"), ("examples/arm26.cell", "Arm26"), ("examples/loads.cell", "Bench")])
def test_the_drawing_is_cellc_draws(cellc: Callable[..., str], tmp_path: Path, file: str, model: str) -> None:
    out = tmp_path / "d.svg"
    cellc("draw", file, "--model", model, "--out", str(out))
    assert ca.load(file, model).svg() == out.read_text()
