#!/usr/bin/env bash
# Builds fmusim, the FMI master of the Modelica Association's Reference-FMUs (an
# independent importer: its own model description reader, zip, input interpolation and
# intermediate update), for fmu/tests/test_fmusim.py:
#
#   bash fmu/fmusim/build.sh REFERENCE_FMUS_GIT_DIR [OUT]
#
# REFERENCE_FMUS_GIT_DIR: a clone of https://github.com/modelica/Reference-FMUs (fmusim
# left that repository in #682; c8d4e6d, fmusim 0.0.39, is the last commit with it).
# OUT defaults to target/fmusim/fmusim. It compiles fmusim's C sources with gcc against
# Debian's libxml2, zlib, minizip and SUNDIALS 6 (installed with apt-get when missing;
# SUNDIALS 6 takes NULL where 7 has SUN_COMM_NULL). Then:
#
#   FMUSIM=target/fmusim/fmusim fmu/.venv/bin/pytest -q fmu/tests/test_fmusim.py
set -euo pipefail
cd "$(dirname "$0")/../.."
src=${1:?usage: bash fmu/fmusim/build.sh REFERENCE_FMUS_GIT_DIR [OUT]}
out=${2:-target/fmusim/fmusim}
commit=c8d4e6d
if ! dpkg -s libxml2-dev zlib1g-dev libminizip-dev libsundials-dev >/dev/null 2>&1; then
  (apt-get update -qq && apt-get install -y -qq libxml2-dev zlib1g-dev libminizip-dev libsundials-dev) >/dev/null \
    || { echo "could not install libxml2-dev zlib1g-dev libminizip-dev libsundials-dev"; exit 1; }
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git -C "$src" archive "$commit" fmusim/ include/ src/ | tar -x -C "$work"
cd "$work/fmusim"
sources="../src/FMI.c ../src/FMI1.c ../src/FMI2.c ../src/FMI3.c csv.c FMIUtil.c FMIEuler.c FMICVode.c
  FMIModelDescription.c FMIRecorder.c FMIZip.c FMISimulation.c FMIStaticInput.c FMI1CSSimulation.c
  FMI1MESimulation.c FMI2CSSimulation.c FMI2MESimulation.c FMI3CSSimulation.c FMI3MESimulation.c fmusim.c
  miniunzip.c ../src/structured_variable_name.yy.c ../src/structured_variable_name.tab.c"
# shellcheck disable=SC2086
gcc -O2 -w -o fmusim $sources -I. -I../include -I/usr/include/libxml2 -I/usr/include/minizip \
  '-DFMUSIM_VERSION="0.0.39"' -DSUN_COMM_NULL=NULL \
  -lxml2 -lminizip -lz -lsundials_cvode -lsundials_nvecserial -lm -ldl
cd - >/dev/null
mkdir -p "$(dirname "$out")"
cp "$work/fmusim/fmusim" "$out"
"$out" --version
