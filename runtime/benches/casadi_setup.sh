#!/usr/bin/env bash
# Creates the CasADi comparison's own Python environment, target/bench-venv-casadi (relative to
# the repository root), and installs `casadi` and `numpy` from PyPI into it (CPython 3.11).
# Used by runtime/benches/casadi_compare.py; nothing else in the repository needs it.
#
#   ./runtime/benches/casadi_setup.sh            # create or update target/bench-venv-casadi
#   PYTHON=python3.11 ./runtime/benches/casadi_setup.sh
#   CASADI_VERSION=3.8.2 ./runtime/benches/casadi_setup.sh   # pin a version (default: newest)
#
# Exit codes: 0 ok, 1 no suitable Python or the install failed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
venv="$root/target/bench-venv-casadi"
python="${PYTHON:-python3}"
casadi_spec="casadi${CASADI_VERSION:+==$CASADI_VERSION}"

if ! command -v "$python" >/dev/null 2>&1; then
    echo "error: $python not found; set PYTHON to a CPython 3.11 interpreter" >&2
    exit 1
fi
pyver="$("$python" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
if [ "$pyver" != "3.11" ]; then
    echo "warning: $python is CPython $pyver; the comparison is run and documented with 3.11" >&2
fi

if [ ! -x "$venv/bin/python" ]; then
    mkdir -p "$root/target"
    "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade pip
if ! "$venv/bin/python" -m pip install --quiet "$casadi_spec" numpy; then
    echo "error: pip could not install $casadi_spec and numpy into $venv" >&2
    exit 1
fi
"$venv/bin/python" -c 'import casadi, numpy; print("casadi", casadi.__version__, "numpy", numpy.__version__)'
echo "ok: $venv (run: $venv/bin/python runtime/benches/casadi_compare.py)"
