#!/usr/bin/env bash
# `fretting check`'s memory estimate against the measured peak (maximum resident set,
# /usr/bin/time) of each example scene's run, stopped after N increments (default 200:
# the condensation and the first cycles hold the peak; the load program is generated as
# it runs, so later increments add nothing). Prints one line per scene and the worst
# ratio. Usage (repo root): bash examples/memory_check.sh [N] [SCENE.toml ...]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p fretting-cli --bin fretting
n=${1:-200}; shift || true
scenes=("$@"); [ ${#scenes[@]} -gt 0 ] || scenes=(examples/scenes/*.toml)
out=$(mktemp -d)
for s in "${scenes[@]}"; do
  name=$(basename "$s" .toml)
  est=$(target/release/fretting check "$s" 2>&1 | grep -oE 'about [0-9.]+ (kB|MB|GB)' | head -n 1 | cut -d' ' -f2-)
  /usr/bin/time -v target/release/fretting run "$s" --out "$out/$name" --stop-after "$n" --quiet \
    > "$out/$name.log" 2>&1 || { echo "$name: run failed ($(tail -n 1 "$out/$name.log"))"; continue; }
  kb=$(grep 'Maximum resident' "$out/$name.log" | awk '{print $NF}')
  python3 -c "
import sys
v, u = '$est'.split(); est = float(v) * {'kB': 1 / 1024, 'MB': 1, 'GB': 1024}[u]
mb = $kb / 1024
print('%-28s estimate %8.1f MB, peak %8.1f MB, ratio %.2f' % ('$name', est, mb, est / mb))"
done | tee "$out/table"
python3 -c "
r = [float(l.split()[-1]) for l in open('$out/table') if 'ratio' in l]
print('worst ratio %.2f (goal within 20 %%: 0.80 .. 1.20)' % max(r, key=lambda x: abs(x - 1)))"
rm -rf "$out"
