"""The wheel `./scripts/test` built (CELLARRAY_WHEEL) installs into a fresh venv on a PATH
without cargo or rustc, with binary packages only (nothing is compiled), and the tour
notebook runs there from top to bottom. Without CELLARRAY_WHEEL the test is skipped, unless
CELLARRAY_REQUIRE_WHEEL=1 (set by the test command) makes that a failure."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import REPO

RUN_NOTEBOOK = """
import os, sys, cellarray, nbformat
from nbclient import NotebookClient
assert cellarray.__file__.startswith(sys.prefix), cellarray.__file__
path = sys.argv[1]
nb = nbformat.read(path, as_version=4)
NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": os.path.dirname(path)}}).execute()
errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.get("output_type") == "error"]
assert not errors, errors
print("notebook ran with cellarray", cellarray.__version__, "from", cellarray.__file__)
"""


def _wheel() -> Path:
    wheel = os.environ.get("CELLARRAY_WHEEL")
    if not wheel:
        if os.environ.get("CELLARRAY_REQUIRE_WHEEL") == "1":
            raise AssertionError("CELLARRAY_REQUIRE_WHEEL=1 but CELLARRAY_WHEEL names no wheel")
        pytest.skip("CELLARRAY_WHEEL is not set (./scripts/test builds the wheel and sets it)")
    return Path(wheel)


def _path_without_rust() -> str:
    """PATH with every folder holding cargo or rustc left out."""
    keep = [d for d in os.environ.get("PATH", "").split(os.pathsep) if d and not any(os.path.exists(os.path.join(d, t)) for t in ("cargo", "rustc"))]
    return os.pathsep.join(keep)


def test_the_wheel_is_abi3_and_carries_its_metadata() -> None:
    wheel = _wheel()
    assert "-cp39-abi3-manylinux_" in wheel.name, wheel.name
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        meta = z.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    for f in ("cellarray/__init__.py", "cellarray/py.typed", "cellarray/_native.pyi", "cellarray/dask.py"):
        assert f in names, f
    assert any(n.startswith("cellarray/_native") and n.endswith(".so") for n in names)
    for field in ("Name: cellarray", "License: MIT OR Apache-2.0", "Classifier: Typing :: Typed", "Requires-Python: >=3.9", "Description-Content-Type: text/markdown"):
        assert field in meta, field


def test_the_wheel_installs_without_rust_and_runs_the_notebook(tmp_path: Path) -> None:
    wheel = _wheel()
    path = _path_without_rust()
    assert shutil.which("cargo", path=path) is None and shutil.which("rustc", path=path) is None
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CARGO", "RUSTUP", "PYTHON", "VIRTUAL_ENV"))}
    env.update(PATH=path, CARGO_HOME=str(tmp_path / "no-cargo"), RUSTUP_HOME=str(tmp_path / "no-rustup"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, env=env)
    py = str(venv / "bin" / "python")
    # binary packages only: had anything needed compiling (Rust or C), this would fail
    subprocess.run(
        [py, "-m", "pip", "install", "--quiet", "--disable-pip-version-check", "--only-binary", ":all:", f"{wheel}[notebook,dask]", "nbclient", "nbformat"],
        check=True,
        env=env,
    )
    notebook = os.path.join(REPO, "examples", "notebooks", "tour.ipynb")
    out = subprocess.run([py, "-c", RUN_NOTEBOOK, notebook], check=True, env=env, cwd=tmp_path, capture_output=True, text=True)
    assert "notebook ran with cellarray" in out.stdout and str(venv) in out.stdout, out.stdout + out.stderr
