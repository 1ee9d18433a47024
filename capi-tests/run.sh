#!/usr/bin/env bash
# Builds the C and Fortran programs against the shared library and the static
# archive, runs them, and runs the C ones under valgrind memcheck (no errors, no
# leaks). Installs gcc, gfortran and valgrind with apt-get where missing.
set -uo pipefail
cd "$(dirname "$0")/.."
need=()
command -v gcc >/dev/null || need+=(gcc)
command -v gfortran >/dev/null || need+=(gfortran)
command -v valgrind >/dev/null || need+=(valgrind)
if [ ${#need[@]} -gt 0 ]; then
  (apt-get update -qq && apt-get install -y -qq "${need[@]}") >/dev/null 2>&1 || { echo "could not install ${need[*]}"; exit 1; }
fi
. .ci/portable.sh || exit 1
cargo build --release -p fretting --lib -q || exit 1
lib=${FRETTING_BUILD:-$PWD/target/release}
out=target/capi-tests
mkdir -p "$out"
cflags=(-std=c99 -Wall -Wextra -pedantic -Werror -O2 -Iinclude -Icapi-tests)
static_libs=(-lgcc_s -lutil -lrt -lpthread -lm -ldl -lc)
passed=0 failed=0
run() { # name, command... (prints each program's last line and its wall time)
  local name=$1 t0=$SECONDS; shift
  if "$@" > "$out/$name.log" 2>&1; then passed=$((passed + 1)); echo "$(tail -n 1 "$out/$name.log") [$((SECONDS - t0)) s]"
  else failed=$((failed + 1)); echo "FAILED: $name [$((SECONDS - t0)) s]"; cat "$out/$name.log"; fi
}
# The shipped library needs no glibc symbol above the 2.17 baseline; a program gcc links
# natively here needs a newer one, which the check must refuse (it can fail).
run glibc-baseline-lib bash .ci/glibc-baseline "$lib/libfretting.so"
printf 'int main(void) { return 0; }\n' > "$out/native.c"
run glibc-baseline-refuses bash -c "gcc '$out/native.c' -o '$out/native' && ! bash .ci/glibc-baseline '$out/native' && echo 'ok: a natively linked program is refused'"
for prog in punch bad_input checkpoint threads scene properties edge force analysis scene_sizes fig3_host stresses; do
  run "build-$prog" gcc "${cflags[@]}" "capi-tests/$prog.c" -o "$out/$prog" -L"$lib" -lfretting -Wl,-rpath,"$lib" -lm -lpthread
  run "$prog" "$out/$prog"
done
# The accuracy honoured through the C ABI on a small fretting model (fig3_host runs
# Fig. 3's 20 cycles above against the time-converged worn volume).
run fig3_host-small "$out/fig3_host" small
run build-punch-static gcc "${cflags[@]}" capi-tests/punch.c -o "$out/punch-static" "$lib/libfretting.a" "${static_libs[@]}"
run punch-static "$out/punch-static"
# The Fortran example of docs/c-abi.md, as a user would copy it (gfortran -std=f2008).
sed -n '/^program punch$/,/^end program punch$/p' docs/c-abi.md > "$out/readme_punch.f90"
run build-readme-fortran gfortran -std=f2008 -Wall -Werror -J"$out" include/fretting.f90 "$out/readme_punch.f90" -o "$out/readme-f90" -L"$lib" -lfretting -Wl,-rpath,"$lib"
run readme-f90 "$out/readme-f90"
run build-fortran gfortran -std=f2008 -Wall -Werror -O2 -J"$out" include/fretting.f90 capi-tests/punch.f90 -o "$out/punch-f90" -L"$lib" -lfretting -Wl,-rpath,"$lib"
run punch-f90 "$out/punch-f90"
# The library as shipped (include/build.sh: stripped, glibc 2.17, headers) links and runs.
run dist bash include/build.sh target/capi-tests/dist
run build-punch-dist gcc "${cflags[@]}" capi-tests/punch.c -o "$out/punch-dist" -Itarget/capi-tests/dist/include -Ltarget/capi-tests/dist/lib -lfretting -Wl,-rpath,"$PWD/target/capi-tests/dist/lib" -lm -lpthread
run punch-dist "$out/punch-dist"
# CalculiX end to end (examples/calculix/run.sh: installs calculix-ccx, runs ccx on the
# deck, the C and Fortran readers against the built-in body, Hertz and the worn re-analysis).
run calculix bash examples/calculix/run.sh
# memcheck slows the FE factorisation ~50x: under it the programs run on the coarse
# punch mesh ("coarse"), bad_input.c on its 2-DOF model, scene.c for two increments ("short"),
# properties.c on 40 random models. The thread stacks of rayon's global pool (the
# parallel factorisation of K) live until the process ends: 'possibly lost', not shown.
# The absurd sizes of bad_input.c again under a 3 GB address-space limit (a batch job's):
# refused against the limit, never an allocation abort.
run bad_input-under-ulimit bash -c "ulimit -v 3000000 && '$out/bad_input'"
run scene_sizes-under-ulimit bash -c "ulimit -v 3000000 && '$out/scene_sizes'"
run valgrind-bad_input valgrind --error-exitcode=9 --leak-check=full --errors-for-leak-kinds=definite,indirect --show-possibly-lost=no -q "$out/bad_input"
for prog in checkpoint threads edge analysis; do
  run "valgrind-$prog" valgrind --error-exitcode=9 --leak-check=full --errors-for-leak-kinds=definite,indirect --show-possibly-lost=no -q "$out/$prog" coarse
done
run valgrind-scene valgrind --error-exitcode=9 --leak-check=full --errors-for-leak-kinds=definite,indirect --show-possibly-lost=no -q "$out/scene" short
run valgrind-stresses valgrind --error-exitcode=9 --leak-check=full --errors-for-leak-kinds=definite,indirect --show-possibly-lost=no -q "$out/stresses" short
run valgrind-properties valgrind --error-exitcode=9 --leak-check=full --errors-for-leak-kinds=definite,indirect --show-possibly-lost=no -q "$out/properties" 40
echo "capi-tests: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
