#!/usr/bin/env bash
# CalculiX end to end: CalculiX 2.20 (Debian calculix-ccx, installed with apt-get when
# missing) writes the stiffness of hertz_block.inp; the C and the Fortran reader drive
# fretting with it and check it against the library's own FE body on the same grid
# (1e-9), the C one also against Hertz and, after the fretting run, CalculiX's analysis
# of the worn geometry under our contact forces. Run from anywhere; works in
# target/calculix. Exit status 0 when every check holds.
set -uo pipefail
cd "$(dirname "$0")/../.."
command -v ccx >/dev/null || (apt-get update -qq && apt-get install -y -qq calculix-ccx) >/dev/null 2>&1 || { echo "could not install calculix-ccx"; exit 1; }
command -v gfortran >/dev/null || (apt-get update -qq && apt-get install -y -qq gfortran) >/dev/null 2>&1 || { echo "could not install gfortran"; exit 1; }
. .ci/portable.sh || exit 1
cargo build --release -p fretting --lib -q || exit 1
lib=${FRETTING_BUILD:-$PWD/target/release}
out=target/calculix
mkdir -p "$out"
# The committed deck is what make_deck.py writes.
python3 examples/calculix/make_deck.py --out "$out/fresh.inp" && cmp -s "$out/fresh.inp" examples/calculix/hertz_block.inp \
  || { echo "examples/calculix/hertz_block.inp differs from make_deck.py's output"; exit 1; }
cp examples/calculix/hertz_block.inp "$out/"
gcc -std=c99 -Wall -Wextra -pedantic -Werror -O2 -Iinclude examples/calculix/ccx_fretting.c -o "$out/ccx_fretting" -L"$lib" -lfretting -Wl,-rpath,"$lib" -lm || exit 1
gfortran -std=f2008 -Wall -Werror -O2 -J"$out" include/fretting.f90 examples/calculix/ccx_fretting.f90 -o "$out/ccx_fretting_f90" -L"$lib" -lfretting -Wl,-rpath,"$lib" || exit 1
cd "$out"
ccx hertz_block > ccx.log 2>&1 && [ -s hertz_block.sti ] && [ -s hertz_block.dof ] || { echo "ccx did not write hertz_block.sti/.dof:"; tail -n 5 ccx.log; exit 1; }
# Hertz: the quarter block's normal force after indentation is 10.9 % above Hertz on
# this 16 x 16 x 12 grid (the built-in body on the paper's 20^3 mesh: 8 %, tests/hertz.rs):
# the finite 1 m body, the graded outer mesh and friction; 12 % is that with a margin.
./ccx_fretting hertz_block --builtin 10 6 12 --hertz 0.12 --condensed --worn ccx || exit 1
./ccx_fretting_f90 hertz_block 10 6 12 || exit 1
echo "calculix: C and Fortran readers agree with the built-in body; worn re-analysis agrees"
