#!/usr/bin/env bash
# Builds the Python package's wheel with maturin (abi3 for CPython >= 3.8, linked for
# the glibc 2.17 baseline by .ci/portable.sh like the other binaries), installs it into
# python/.venv with numpy, pandas, scipy, dask[distributed], matplotlib, pyarrow and pytest (once), and runs
# python/tests with pytest on the installed package (CalculiX installed when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
if ! python3 -m venv --help >/dev/null 2>&1 || ! python3 -c "import ensurepip" >/dev/null 2>&1; then
  (apt-get update -qq && apt-get install -y -qq python3-venv) >/dev/null 2>&1 || { echo "could not install python3-venv"; exit 1; }
fi
# CalculiX for the deck tool's tests (tests/test_calculix.py), as examples/calculix/run.sh.
command -v ccx >/dev/null || (apt-get update -qq && apt-get install -y -qq calculix-ccx) >/dev/null 2>&1 \
  || { echo "could not install calculix-ccx"; exit 1; }
venv=python/.venv
if ! "$venv/bin/python" -c "import maturin, numpy, pandas, scipy, distributed, matplotlib, pyarrow, pytest" 2>/dev/null; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "maturin==1.16.0" "numpy==2.4.6" "pandas==3.1.2" "scipy==1.17.1" "dask[distributed]==2026.11.0" \
    "matplotlib==3.10.8" "pyarrow==26.0.1" "pytest==9.2.0"
fi
. .ci/portable.sh
rm -rf target/wheels
"$venv/bin/maturin" build --release -q --compatibility manylinux2014 -m python/Cargo.toml -o target/wheels
"$venv/bin/pip" install -q --force-reinstall --no-deps target/wheels/fretting-*.whl
# The program the tests compare with, and the C library as shipped (capi-tests/run.sh
# writes it first in the test command; built here when missing).
cargo build --release -q -p fretting-cli --bin fretting
[ -f target/capi-tests/dist/lib/libfretting.so ] || bash include/build.sh target/capi-tests/dist >/dev/null
# From outside the source folder, so that the installed package is the one imported.
cd target && "../$venv/bin/pytest" -q ../python/tests -p no:cacheprovider "$@"
