#!/usr/bin/env bash
# `pip install --no-build-isolation .` into a fresh virtual environment (with the system's site
# packages: Debian's numpy, h5py and pytest; no package index), reusing the configured build
# tree (setup.py, SPHSTREAM_BUILD_DIR), then the pytest suite against the installed package,
# from outside the source tree and without PYTHONPATH.
# Usage (ctest Python.PipInstall): pip_install.sh ROOT BUILD WORK PROGRAM DATA
set -euo pipefail
root=$1 build=$2 work=$3 program=$4 data=$5
rm -rf "$work"
/usr/bin/python3 -m venv --system-site-packages "$work/venv"
(cd "$root" && SPHSTREAM_BUILD_DIR="$build" "$work/venv/bin/pip" install --no-build-isolation \
  --no-deps --no-index -q .)
cd "$work"
"$work/venv/bin/python" -c "
import sphstream, sys
assert sphstream.__file__.startswith('$work/venv/'), sphstream.__file__
print('installed:', sphstream.__file__)"
SPHSTREAM_BINARY="$program" SPHSTREAM_DATA="$data" "$work/venv/bin/python" -m pytest -q \
  -p no:cacheprovider "$root/tests/python"
