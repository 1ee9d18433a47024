#!/usr/bin/env bash
# Builds the C library as shipped: linked against glibc 2.17 (.ci/portable.sh: zig from
# PyPI, installed once), stripped, with the headers, into target/dist:
#   bash include/build.sh [DIR]        (default target/dist)
#   DIR/lib/libfretting.so, DIR/lib/libfretting.a, DIR/include/fretting.h, fretting.f90
# and checks that the library needs no glibc symbol above 2.17.
set -euo pipefail
cd "$(dirname "$0")/.."
dist=${1:-target/dist}
. .ci/portable.sh
cargo build --release -q -p fretting --lib
mkdir -p "$dist/lib" "$dist/include"
strip -o "$dist/lib/libfretting.so" "$FRETTING_BUILD/libfretting.so"
strip --strip-debug -o "$dist/lib/libfretting.a" "$FRETTING_BUILD/libfretting.a"
cp include/fretting.h include/fretting.f90 "$dist/include/"
bash .ci/glibc-baseline "$dist/lib/libfretting.so" >/dev/null
echo "wrote $dist: libfretting.so $(du -h "$dist/lib/libfretting.so" | cut -f1), libfretting.a $(du -h "$dist/lib/libfretting.a" | cut -f1), headers; glibc <= 2.17"
