"""Shared fixtures: the repository root and the `cellc` binary the results are compared with
(built by `cargo test` before the Python tests run; built here when missing)."""

import os
import subprocess
from typing import Protocol

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class Cellc(Protocol):
    """The `cellc` fixture: run `cellc ARGS…` in the repository, its stdout."""

    def __call__(self, *args: str) -> str: ...


def _cellc() -> str:
    path = os.environ.get("CELLARRAY_CELLC") or os.path.join(REPO, "target", "debug", "cellc")
    if not os.path.exists(path):
        subprocess.run(["cargo", "build", "--quiet", "-p", "cellc-cli"], cwd=REPO, check=True)
    return path


@pytest.fixture(scope="session")
def repo() -> str:
    return REPO


@pytest.fixture(scope="session")
def cellc() -> Cellc:
    """Run `cellc ARGS…` in the repository; returns its stdout (it must succeed)."""
    exe = _cellc()

    def run(*args: str) -> str:
        p = subprocess.run([exe, *args], cwd=REPO, capture_output=True, text=True)
        assert p.returncode == 0, f"cellc {' '.join(args)} failed:\n{p.stderr}"
        return p.stdout

    return run


@pytest.fixture(autouse=True)
def _in_repo(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)
