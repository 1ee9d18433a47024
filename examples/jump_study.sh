#!/usr/bin/env bash
# Cycle jumps against every cycle computed: worn volume and largest wear gap at the end
# of SCENE (default halfspace_fretting_wear) with --jump 1e-2, 1e-3, 1e-4, relative to
# the run of every cycle, and the summary's jump counts. Usage (repo root):
#   bash examples/jump_study.sh [SCENE-NAME]     e.g. fig3_paper (a scene's own [solver] jump is overridden)
# The figures of docs/method.md ("Cycle jumping") come from this script.
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:-halfspace_fretting_wear}
cargo build --release -q -p fretting-cli --bin fretting
out=$(mktemp -d)
bin=target/release/fretting
"$bin" run "examples/scenes/$scene.toml" --out "$out/every" --quiet --jump off > /dev/null
for tol in 1e-2 1e-3 1e-4; do
  "$bin" run "examples/scenes/$scene.toml" --out "$out/$tol" --quiet --jump "$tol" > /dev/null
done
python3 - "$out" <<'PY'
import csv, sys
def last(d):
    r = list(csv.DictReader(open(d + "/history.csv")))[-1]
    return float(r["worn_volume_m3"]), float(r["max_wear_m"])
root = sys.argv[1]
v, w = last(root + "/every")
print("every cycle: worn volume %.6e m^3, max wear gap %.6e m" % (v, w))
for tol in ["1e-2", "1e-3", "1e-4"]:
    vj, wj = last(root + "/" + tol)
    jumps = [l for l in open(root + "/" + tol + "/summary.txt") if l.startswith("cycle jumping")]
    print("--jump %s: worn volume %+.3f %%, max wear gap %+.3f %% | %s" % (
        tol, 100 * (vj / v - 1), 100 * (wj / w - 1), jumps[0].strip() if jumps else "no jumps"))
PY
rm -rf "$out"
