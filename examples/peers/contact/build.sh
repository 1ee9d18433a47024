#!/bin/bash
# Builds CONTACT (Vollebregt & Kalker, Apache-2.0; github eve70a/CONTACT) with gfortran
# and oneMKL from PyPI into DIR (default target/peers/contact), about 3 min on 2 cores:
#   bash examples/peers/contact/build.sh [DIR] [CONTACT_GIT_DIR]
# CONTACT_GIT_DIR: a clone of eve70a/CONTACT (default: cloned from GitHub into DIR/repo).
# Prints the binary's path. The patch (contact-gfortran.patch, beside this script) makes
# the ifort sources compile with gfortran and sets the output strides oneMKL 2026 needs
# (without them the FFT preconditioner returned NaN forces); with it CONTACT's
# examples/cattaneo.inp reproduces examples/cattaneo.ref_out to every printed digit.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
dir=$(mkdir -p "${1:-target/peers/contact}" && cd "${1:-target/peers/contact}" && pwd)
git_dir=${2:-$dir/repo}
exe=$dir/src/bin/contact_gnu_mkl
if [ -x "$exe" ]; then echo "$exe"; exit 0; fi
command -v gfortran >/dev/null || { echo "build.sh: needs gfortran (apt-get install -y gfortran)" >&2; exit 1; }
[ -d "$git_dir" ] || git clone -q https://github.com/eve70a/CONTACT "$git_dir"
rm -rf "$dir/src" && mkdir -p "$dir/src"
# Name paths: the snapshot lacks two blobs of doc/ and examples/.
git -C "$git_dir" archive HEAD src bin examples/cattaneo.inp examples/cattaneo.ref_out | tar -x -C "$dir/src"
(cd "$dir/src" && patch -s -p1 < "$here/contact-gfortran.patch")
if [ ! -d "$dir/mkl" ]; then
  python3 -m pip download -q mkl==2026.2.0 --no-deps -d "$dir/wheels"
  unzip -q "$dir"/wheels/mkl-2026.2.0-*.whl 'mkl-2026.2.0.data/data/lib/*' -d "$dir/mkl"
fi
mkl=$dir/mkl/mkl-2026.2.0.data/data/lib
(cd "$dir/src/src" && mkdir -p obj/gnumkl_exe && make -s -f makefile.gfortran -j2 USE_MKL=1 MKLLIBDIR="$mkl" OBJSUFFIX=mkl EXESUFFIX=_mkl >"$dir/build.log" 2>&1) \
  || { echo "build.sh: the build failed, see $dir/build.log" >&2; exit 1; }
echo "$exe"
