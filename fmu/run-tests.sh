#!/usr/bin/env bash
# Builds the FMUs (FMI 2.0 and 3.0) and the fretting program, installs fmpy 0.3.32 and pytest into
# fmu/.venv (once), and runs fmu/tests with pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! python3 -m venv --help >/dev/null 2>&1 || ! python3 -c "import ensurepip" >/dev/null 2>&1; then
  (apt-get update -qq && apt-get install -y -qq python3-venv) >/dev/null 2>&1 || { echo "could not install python3-venv"; exit 1; }
fi
if [ ! -x fmu/.venv/bin/pytest ] || ! fmu/.venv/bin/python -c "import fmpy; assert fmpy.__version__ == '0.3.32'" 2>/dev/null; then
  python3 -m venv fmu/.venv
  fmu/.venv/bin/pip install -q "fmpy==0.3.32" "pytest>=7"
fi
. .ci/portable.sh
cargo build --release -q -p fretting-cli --bin fretting -p fretting --lib
bash fmu/build.sh examples/scenes/fig2_punch1.toml target/fmu/fretting.fmu >/dev/null
bash fmu/build.sh examples/scenes/fretting_sphere_half.toml target/fmu/fretting_sphere_half.fmu >/dev/null
bash fmu/build.sh examples/scenes/fig45_block.toml target/fmu/fretting_block.fmu >/dev/null
# The main job's scene (Fig. 3), for the fmpy loop at 20 communication steps per cycle.
bash fmu/build.sh examples/scenes/fig3_wear_cycles.toml target/fmu/fretting_fig3.fmu >/dev/null
# A half-space with a stress box: the subsurface outputs.
bash fmu/build.sh fmu/tests/scenes/hertz_stresses.toml target/fmu/fretting_hertz_stresses.fmu >/dev/null
# The same scenes as FMI 3.0 FMUs (the same binary).
bash fmu/build.sh examples/scenes/fig2_punch1.toml target/fmu/fretting-fmi3.fmu 3 >/dev/null
bash fmu/build.sh examples/scenes/fretting_sphere_half.toml target/fmu/fretting_sphere_half-fmi3.fmu 3 >/dev/null
bash fmu/build.sh examples/scenes/fig45_block.toml target/fmu/fretting_block-fmi3.fmu 3 >/dev/null
bash fmu/build.sh fmu/tests/scenes/hertz_stresses.toml target/fmu/fretting_hertz_stresses-fmi3.fmu 3 >/dev/null
fmu/.venv/bin/pytest -q fmu/tests "$@"
