"""A fretting map of the ball-on-flat rig over stroke x normal load, the map tribologists
draw (Vingsbo and Soderberg 1988): each run's regime over its cycles (partial, mixed or
gross slip), the worn volume's contours, the cracking axis (the last cycle's largest
Smith-Watson-Topper parameter below the flat, dashed contours), and Mindlin's gross-slip
stroke of the unworn contact as a line. Writes the sweep's table (CSV) and the map (PNG) and prints the table.

    python/.venv/bin/python python/examples/stroke_load_map.py [--quick] [--out DIR] [--cycles N]

Full: 5 strokes (1 to 16 um) x 4 loads (20 to 200 N on the ball), the scene's 50 cycles,
on a local Dask cluster of one worker per core. --quick: 3 x 2 at 3 cycles.
(`bash python/run-tests.sh` makes python/.venv with the package installed.)
"""
import argparse
import os
import time

import numpy as np

import fretting

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCENE = os.path.join(ROOT, "examples", "scenes", "ball_on_flat.toml")
LOAD = "program[0].normal-force"  # N on the modelled half (symmetry about y = 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 strokes x 2 loads, 3 cycles")
    ap.add_argument("--out", default="stroke_load_map", help="folder of the runs, sweep.csv and the map")
    ap.add_argument("--cycles", type=int, help="cycles per run (default: the scene's 50, 3 with --quick)")
    a = ap.parse_args()
    scene = fretting.load_scene(SCENE)
    cycles = a.cycles or (3 if a.quick else scene["program"][1]["repeat"])
    scene["program"][1]["repeat"] = cycles
    # The cracking axis: the stresses on the plane of the motion (y = 0) to 0.3 mm deep,
    # and the largest SWT parameter over the first and the last cycle.
    scene["output"] = {
        "every": cycles,
        "stresses": {"depth": 3e-4, "layers": 7, "y": [0.0, 0.0]},
        "fatigue": {"plane-step": 10, "every": max(cycles - 1, 1)},
    }
    strokes = [2e-6, 8e-6, 1.6e-5] if a.quick else [1e-6, 2e-6, 4e-6, 8e-6, 1.6e-5]
    loads = [10.0, 100.0] if a.quick else [10.0, 25.0, 50.0, 100.0]
    t0 = time.perf_counter()
    table = fretting.sweep(scene, {"stroke": strokes, LOAD: loads}, out=a.out)
    seconds = time.perf_counter() - t0
    table["stroke_um"] = table["stroke"] * 1e6
    table["normal_load_N"] = 2 * table[LOAD]
    print(f"{len(table)} runs of {cycles} cycles in {seconds:.1f} s (ball_on_flat.toml, mu = {scene['contact']['mu']})")
    columns = ["stroke_um", "normal_load_N", "regime", "q_star_over_mu_p", "worn_volume_m3", "energy_per_cycle_J", "max_swt_Pa", "swt_x_m", "swt_depth_m"]
    print(table[columns].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    fig = fretting.plot.fretting_map(table, x="stroke_um", y="normal_load_N")
    ax = fig.axes[0]
    load = np.linspace(min(table["normal_load_N"]), max(table["normal_load_N"]), 50)
    ax.plot([fretting.maps.mindlin(scene, p)[1] * 1e6 for p in load], load, "k--", lw=1, label="Mindlin: gross slip starts")
    ax.set_xlabel("stroke amplitude (um)")
    ax.set_ylabel("normal load on the ball (N)")
    ax.set_title(f"ball on flat, mu = {scene['contact']['mu']}, {cycles} cycles: regime, worn volume, SWT")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    path = os.path.join(a.out, "stroke_load_map.png")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    table.to_csv(os.path.join(a.out, "stroke_load_map.csv"), index=False)
    print(f"map: {path}")


if __name__ == "__main__":
    main()
