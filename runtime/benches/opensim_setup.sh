#!/usr/bin/env bash
# Creates the OpenSim benchmark's own Python environment, target/bench-venv (relative to the
# repository root), and installs the `opensim` package (4.6, CPython 3.11 wheels on PyPI) into
# it. Used by runtime/benches/opensim_arm26.py; nothing else in the repository needs it.
#
#   ./runtime/benches/opensim_setup.sh            # create or update target/bench-venv
#   PYTHON=python3.11 ./runtime/benches/opensim_setup.sh
#
# Exit codes: 0 ok, 1 no suitable Python or the install failed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
venv="$root/target/bench-venv"
python="${PYTHON:-python3}"
opensim_version="${OPENSIM_VERSION:-4.6}"

if ! command -v "$python" >/dev/null 2>&1; then
    echo "error: $python not found; set PYTHON to a CPython 3.11 interpreter" >&2
    exit 1
fi
pyver="$("$python" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
if [ "$pyver" != "3.11" ]; then
    echo "warning: $python is CPython $pyver; opensim $opensim_version ships wheels for 3.11" >&2
fi

if [ ! -x "$venv/bin/python" ]; then
    mkdir -p "$root/target"
    "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --upgrade pip
if ! "$venv/bin/python" -m pip install --quiet "opensim==$opensim_version"; then
    echo "error: pip could not install opensim==$opensim_version into $venv" >&2
    exit 1
fi
"$venv/bin/python" -c 'import opensim; print("opensim", opensim.GetVersionAndDate())'
echo "ok: $venv (run: $venv/bin/python runtime/benches/opensim_arm26.py --model PATH)"
