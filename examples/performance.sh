#!/usr/bin/env bash
# The current performance figures of docs/performance.md, measured in one run on this
# machine: wall times of the `fretting` program on the example scenes (best of 2, setup,
# outputs and plots included) and the peers side by side (GetFEM on the Hertz punch
# with friction, Tamaas on frictionless Hertz), each script alternating the two codes.
# Usage (repo root): bash examples/performance.sh [--quick]   (--quick: scenes only)
# Peers: python3-getfem from apt-get, tamaas into target/peers-venv (the scripts install them).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p fretting-cli --bin fretting
out=$(mktemp -d)
echo "# $(date -u +%F), commit $(git rev-parse --short HEAD), $(nproc) cores: bash examples/performance.sh $*"
echo "| scene | increments computed | wall s (best of 2) | ms per increment |"
echo "| --- | --- | --- | --- |"
for s in fig2_punch1 fig3_wear_cycles fig3_paper fig45_block ball_on_flat cylinder_on_flat halfspace_fretting_wear; do
  best=""
  for i in 1 2; do
    /usr/bin/time -f %e -o "$out/$s.t" target/release/fretting run "examples/scenes/$s.toml" \
      --out "$out/$s" --force --quiet > /dev/null
    t=$(cat "$out/$s.t")
    best=$(python3 -c "print(min(float('$t'), float('${best:-inf}')))")
  done
  n=$(($(wc -l < "$out/$s/history.csv") - 1))
  python3 -c "print('| $s | $n | %.2f | %.2f |' % ($best, 1e3 * $best / $n))"
done
[ "${1:-}" = "--quick" ] && exit 0
python3 examples/peers/getfem_hertz.py --n 5 --repeat 2
python3 examples/peers/tamaas_hertz.py --quick
