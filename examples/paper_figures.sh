#!/usr/bin/env bash
# The figures docs/paper-scenes.md shows (docs/figures/): the paper's scenes run by the
# `fretting` program, their plots copied under the scene's name.
# Usage (repo root): bash examples/paper_figures.sh   (about 10 s)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p fretting-cli --bin fretting
out=$(mktemp -d)
copy() { # scene, figure prefix, plots...
  local scene=$1 prefix=$2; shift 2
  target/release/fretting run "examples/scenes/$scene.toml" --out "$out/$scene" --quiet > /dev/null
  for p in "$@"; do cp "$out/$scene/$p.png" "docs/figures/${prefix}_$p.png"; done
}
for k in 1 2 3; do copy "fig2_punch$k" "fig2_punch$k" pressure_map wear_map; done
copy fig3_paper fig3 pressure_profile wear_profile max_pressure_evolution
copy fig45_block fig45 pressure_profile wear_profile worn_volume_evolution
echo "docs/figures: $(ls docs/figures | wc -l) figures from the paper's scenes"
