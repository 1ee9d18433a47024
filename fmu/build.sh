#!/usr/bin/env bash
# Builds target/fmu/fretting.fmu (FMI 2.0 co-simulation, linux64) for a scene file:
#   bash fmu/build.sh [SCENE.toml]     (default: the paper's first punch)
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-examples/scenes/fig2_punch1.toml}
out=${2:-target/fmu/fretting.fmu}
cargo build --release -q -p fretting-fmu --lib --bin package
mkdir -p "$(dirname "$out")"
target/release/package "$scene" target/release/libfretting_fmu.so "$out"
