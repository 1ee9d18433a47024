#!/usr/bin/env bash
# Builds an FMU (co-simulation, Linux x86-64) for a scene file:
#   bash fmu/build.sh [SCENE.toml [OUT.fmu [FMI_VERSION]]]
# (defaults: the paper's first punch, target/fmu/fretting.fmu, FMI 2.0; FMI_VERSION 3
# packages the same binary as an FMI 3.0 FMU). The binary is linked against glibc 2.17
# (.ci/portable.sh: zig from PyPI, installed once) and stripped.
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-examples/scenes/fig2_punch1.toml}
out=${2:-target/fmu/fretting.fmu}
fmi=${3:-2}
. .ci/portable.sh
cargo build --release -q -p fretting-fmu --lib --bin package
mkdir -p "$(dirname "$out")"
strip -o "$FRETTING_BUILD/fretting-fmu-stripped.so" "$FRETTING_BUILD/libfretting_fmu.so"
"$FRETTING_BUILD/package" --fmi "$fmi" "$scene" "$FRETTING_BUILD/fretting-fmu-stripped.so" "$out"
