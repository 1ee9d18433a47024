#!/usr/bin/env bash
# Spence's stick ratio c/a = sqrt(stick area / contact area) against the load increments
# on a 64 x 64 quarter grid (examples/scenes/spence_256.toml coarsened): one ramp of N
# increments to the indentation d.
# Usage (repo root): bash examples/spence_increments.sh
# The figures of docs/method.md ("The stick zone against the increment") come from it.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p fretting-cli --bin fretting
out=$(mktemp -d)
base=$(sed -e 's/elements = \[256, 256\]/elements = [64, 64]/' examples/scenes/spence_256.toml)
head=${base%%\[\[program\]\]*}
ramp() { printf '\n[[program]]\nkind = "ramp"\nincrements = %s\nindentation = %s\n' "$1" "$2"; }
ratio() { # name, scene text
  printf '%s' "$2" > "$out/$1.toml"
  target/release/fretting run "$out/$1.toml" --out "$out/$1" --quiet > "$out/$1.log"
  python3 -c "
import csv, math, sys
r = list(csv.DictReader(open('$out/$1/history.csv')))[-1]
print('%-22s c/a = %.4f' % ('$1', math.sqrt(float(r['stick_area_m2']) / float(r['contact_area_m2']))))"
}
for n in 5 10 20 80 160; do ratio "ramp-$n" "$head$(ramp $n 7e-5)"; done
rm -rf "$out"
