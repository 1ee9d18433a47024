"""The fretting Python package, installed from its wheel (`python/run-tests.sh`).

Bit-for-bit comparisons: the package runs the library's own `Run` on the same scene
text, so its history equals the `fretting` program's in every column but the wall
clock (`seconds`); a dict scene is turned into TOML text and parsed by the same code.
"""
import math
import os
import re
import subprocess

import numpy as np
import pandas
import pytest

import fretting

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCENES = os.path.join(ROOT, "examples", "scenes")
HERTZ = os.path.join(SCENES, "halfspace_hertz.toml")
FRETTING_WEAR = os.path.join(SCENES, "halfspace_fretting_wear.toml")
BALL_ON_FLAT = os.path.join(SCENES, "ball_on_flat.toml")
# The program as built for the tests (.ci/portable.sh's folder, else target/release).
PROGRAM = os.path.join(os.environ.get("FRETTING_BUILD") or os.path.join(ROOT, "target", "release"), "fretting")


def same(a, b):
    """Two histories equal in every column but the wall clock."""
    cols = [c for c in a.columns if c != "seconds"]
    assert list(a.columns) == list(b.columns)
    pandas.testing.assert_frame_equal(a[cols], b[cols], check_exact=True)


def quick_wear(tmp_path):
    """The fretting-wear scene cut to 6 cycles (the program's quick variant is another)."""
    scene = fretting.load_scene(FRETTING_WEAR)
    for segment in scene["program"]:
        if segment.get("kind") == "cycles":
            segment["repeat"] = 6
    scene["output"] = {"every": 2}
    return scene


def test_a_file_runs_as_the_program_runs_it(tmp_path):
    r = fretting.run(HERTZ)
    out = tmp_path / "program"
    subprocess.run([PROGRAM, "run", HERTZ, "--out", str(out), "--quiet"], check=True, capture_output=True)
    same(r.history, pandas.read_csv(out / "history.csv"))
    assert r.out is None and "normal force" in r.summary


def test_a_dict_scene_is_the_file_it_was_read_from():
    scene = fretting.load_scene(HERTZ)
    same(fretting.run(scene, base=SCENES).history, fretting.run(HERTZ).history)


def test_fields_are_arrays_with_units_that_add_up_to_the_history():
    """The final contact nodes: P_n sums to the last row's normal force (1e-12, the same
    numbers summed in another order), pressure is P_n over the node weight."""
    r = fretting.run(HERTZ)
    f, last = r.fields, r.history.iloc[-1]
    p = f["P_n_N"].to_numpy()
    assert isinstance(p, np.ndarray) and len(p) == len(f) > 0
    assert abs(p.sum() - last["normal_force_N"]) <= 1e-12 * last["normal_force_N"]
    np.testing.assert_allclose(f["pressure_Pa"].to_numpy(), p / f["weight_m2"].to_numpy(), rtol=1e-12)
    assert set(f["status"]) <= {"open", "stick", "slip"}


@pytest.mark.parametrize(
    "change, kind, key",
    [
        (("contact", "mu", -0.5), "invalid_input", "contact.mu"),
        (("contact", "mu", math.nan), "non_finite", "contact.mu"),
        (("body", "young", 0.0), "invalid_input", "body.young"),
        (("contact", "colour", "red"), "invalid_input", None),
    ],
)
def test_bad_scenes_raise_with_kind_and_key(change, kind, key):
    scene = fretting.load_scene(HERTZ)
    table, name, value = change
    scene[table][name] = value
    with pytest.raises(fretting.FrettingError) as e:
        fretting.run(scene, base=SCENES)
    assert e.value.kind == kind and e.value.key == key, (e.value.kind, e.value.key, str(e.value))
    assert name in str(e.value)


def test_values_that_are_not_scene_values_are_refused_by_key():
    scene = fretting.load_scene(HERTZ)
    scene["contact"]["mu"] = object()
    with pytest.raises(TypeError, match="contact.mu"):
        fretting.run(scene, base=SCENES)


def test_a_stopped_run_resumes_to_the_uninterrupted_one(tmp_path):
    scene = quick_wear(tmp_path)
    whole = fretting.run(scene, base=SCENES)
    out = tmp_path / "run"
    part = fretting.run(scene, out=out, base=SCENES, stop_after=20)
    assert len(part.history) < len(whole.history)
    rest = fretting.run(scene, out=out, resume=True, base=SCENES)
    same(rest.history, whole.history)
    assert rest.out == out and (out / "checkpoint.bin").exists()


def test_a_sweep_on_two_dask_workers_equals_the_serial_runs(tmp_path):
    """A 2 x 2 map on a local dask.distributed cluster of 2 worker processes (a real
    scheduler): one row per run, each equal to the run done here in the test's process."""
    from dask.distributed import Client, LocalCluster

    grid = {"contact.mu": [0.0, 0.3], "body.young": [2.1e11, 7.0e10]}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, Client(cluster) as client:
        table = fretting.sweep(HERTZ, grid, client=client, out=tmp_path / "map")
    assert len(table) == 4 and (tmp_path / "map" / "sweep.csv").exists()
    # The Parquet file is the table, types included.
    import pandas

    back = pandas.read_parquet(tmp_path / "map" / "sweep.parquet")
    pandas.testing.assert_frame_equal(back, table.reset_index(drop=True), check_like=False)
    for _, row in table.iterrows():
        scene = fretting.load_scene(HERTZ)
        scene["contact"]["mu"], scene["body"]["young"] = row["contact.mu"], row["body.young"]
        last = fretting.run(scene, base=SCENES).history.iloc[-1]
        for c in fretting.maps.REPORTED:
            assert row[c] == last[c], (c, row[c], last[c])
    # The same indentation: three times the modulus, about three times the force (not
    # exactly: the scene wears, and the wear grows with the pressure).
    f = table.set_index(["contact.mu", "body.young"])["normal_force_N"]
    assert abs(f[(0.0, 2.1e11)] / f[(0.0, 7.0e10)] - 3.0) <= 1e-3


def test_a_sweep_survives_a_worker_killed_mid_run(tmp_path):
    """One worker process of a 2-worker local cluster is killed (SIGKILL) while its run
    is under way, after the run's first checkpoint: its nanny starts a new worker, the
    scheduler runs the task again, the run resumes from its checkpoint, and every row
    equals the serial run's."""
    import signal
    import threading
    import time

    from dask.distributed import Client, LocalCluster

    scene = fretting.load_scene(FRETTING_WEAR)
    for segment in scene["program"]:
        if segment.get("kind") == "cycles":
            segment["repeat"] = 8
    scene["output"] = {"every": 2}
    grid = {"contact.mu": [0.3, 0.5]}
    out = tmp_path / "map"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster, Client(cluster) as client:
        box = {}
        sweep = threading.Thread(target=lambda: box.update(table=fretting.sweep(scene, grid, client=client, out=out)))
        sweep.start()
        checkpoint = out / "run_0" / "checkpoint.bin"
        deadline = time.time() + 120
        while not checkpoint.exists() and time.time() < deadline:
            time.sleep(0.02)
        assert checkpoint.exists(), "run 0 wrote no checkpoint"
        victim = next(w for w, keys in client.processing().items() if any("fretting-run-0-" in str(k) for k in keys))
        os.kill(client.run(os.getpid)[victim], signal.SIGKILL)
        sweep.join(timeout=300)
        assert "table" in box, "the sweep did not finish"
        table = box["table"]
    serial = [fretting.run(scene | {"contact": scene["contact"] | {"mu": mu}}, base=SCENES).history.iloc[-1] for mu in grid["contact.mu"]]
    assert set(table["regime"]) <= {"partial slip", "mixed slip", "gross slip"}, table["regime"]
    for (_, row), last in zip(table.iterrows(), serial):
        for c in fretting.maps.REPORTED:
            assert row[c] == last[c], (c, row[c], last[c])


def test_a_fretting_map_of_regimes_and_wear(tmp_path):
    """A 2 x 2 map of the fretting-wear scene (3 cycles) over mu and the indentation (the
    normal load): each row has its regime; where mu is low the ratio Q*/(mu P) of a
    gross-slip run is 1 (the whole contact slides) and above that of the partial-slip
    run at high mu; the cracking axis (`[output.fatigue]` on the plane y = 0): each
    row's largest SWT is its run's fatigue.csv's last row, on the surface, larger at
    high mu (larger frictional tractions) at either load; the map is drawn with one
    marker per run, the worn volume's and the SWT's contours, and written as a PNG."""
    pytest.importorskip("matplotlib")
    scene = fretting.load_scene(FRETTING_WEAR)
    scene["program"][1]["repeat"] = 3
    scene["output"] = {
        "every": 3,
        "stresses": {"depth": 0.042, "layers": 6, "x": [-0.12, 0.12], "y": [0.0, 0.0]},
        "fatigue": {"plane-step": 10},
    }
    grid = {"contact.mu": [0.1, 0.8], "program[0].indentation": [4e-5, 7e-5]}
    table = fretting.sweep(scene, grid, out=tmp_path / "map")
    assert set(table["regime"]) <= set(fretting.plot.MARKERS) - {None}, table["regime"]
    by = table.set_index(["contact.mu", "program[0].indentation"])
    low, high = by.loc[(0.1, 7e-5)], by.loc[(0.8, 7e-5)]
    print(table[["contact.mu", "program[0].indentation", "regime", "q_star_over_mu_p", "worn_volume_m3", "max_swt_Pa", "swt_x_m"]].to_string())
    assert low["q_star_over_mu_p"] > high["q_star_over_mu_p"], (low, high)
    for _, row in table.iterrows():
        last = pandas.read_csv(os.path.join(row["folder"], "fatigue.csv")).iloc[-1]
        assert row["max_swt_Pa"] == last["max_swt_Pa"] > 0 and row["swt_depth_m"] == 0.0, row
        assert row["max_ruiz_fdp_Pa2m"] == last["max_ruiz_fdp_Pa2m"] > 0, row
    for depth in (4e-5, 7e-5):
        assert by.loc[(0.8, depth)]["max_swt_Pa"] > by.loc[(0.1, depth)]["max_swt_Pa"], table
    png = tmp_path / "map.png"
    fig = fretting.plot.fretting_map(table, path=png)
    assert png.stat().st_size > 10_000
    assert sum(len(c.get_offsets()) for c in fig.axes[0].collections if hasattr(c, "get_offsets")) >= 4
    assert "SWT" in fig.axes[0].get_title()


def test_the_stresses_below_the_surface_come_back_as_a_table():
    """With `[output.stresses]`, `Result.stresses` is the last snapshot's box (the
    quarter's node lines unfolded: 21 x 21 points on each of the 17 layers): below the
    indented sphere of `halfspace_hertz` the largest shear is Hertz's 0.31 p0 within
    0.03 p0 (as the program's own test, `cli/tests/cli.rs`), and the layers run from the
    surface to the box's depth; without the table, empty."""
    scene = fretting.load_scene(HERTZ)
    scene["output"] = {"stresses": {"depth": 0.08, "layers": 17}}
    r = fretting.run(scene, base=SCENES)
    p0 = float(re.search(r"a = [0-9.e+-]+ m, p0 = ([0-9.e+-]+) Pa", r.summary).group(1))
    s = r.stresses
    assert list(s.columns)[:3] == ["x_m", "y_m", "depth_m"] and len(s) == 21 * 21 * 17
    assert s["depth_m"].min() == 0 and abs(s["depth_m"].max() - 0.08) < 1e-12
    assert abs(s["max_shear_Pa"].max() / p0 - 0.31) < 0.03
    # The scalars are the tensor's: von Mises from the six components.
    v = np.sqrt(0.5 * ((s.sxx_Pa - s.syy_Pa) ** 2 + (s.syy_Pa - s.szz_Pa) ** 2 + (s.szz_Pa - s.sxx_Pa) ** 2)
                + 3 * (s.sxy_Pa ** 2 + s.syz_Pa ** 2 + s.sxz_Pa ** 2))
    assert np.allclose(v, s.von_mises_Pa, rtol=1e-10, atol=1e-6 * p0)
    assert fretting.run(HERTZ).stresses.empty


def test_the_crack_initiation_criteria_come_back_as_a_table(tmp_path):
    """With `[output.fatigue]`, `Result.fatigue` is fatigue.csv (one row per evaluated
    cycle: SWT, Fatemi-Socie and Ruiz and where), the values to the bit; without, empty."""
    scene = fretting.load_scene(FRETTING_WEAR)
    scene["program"][1]["repeat"] = 2
    scene["output"] = {
        "every": 2,
        "stresses": {"depth": 0.042, "layers": 4, "x": [-0.12, 0.12], "y": [0.0, 0.0]},
        "fatigue": {"plane-step": 15, "fatemi-socie": {"k": 0.5, "yield": 350e6}},
    }
    r = fretting.run(scene, out=tmp_path / "run", base=SCENES)
    assert list(r.fatigue["cycle"]) == [1, 2]
    pandas.testing.assert_frame_equal(r.fatigue, pandas.read_csv(tmp_path / "run" / "fatigue.csv"), check_exact=True)
    assert (r.fatigue[["max_swt_Pa", "max_fatemi_socie", "max_ruiz_fdp_Pa2m"]] > 0).all().all()
    assert fretting.run(HERTZ).fatigue.empty


def test_a_stroke_by_load_map_follows_mindlin(tmp_path):
    """The ball-on-flat rig (one cycle, the ball of the flat's material so that Mindlin's
    solution is exact: no normal-tangential coupling) swept over the derived key `stroke`
    and the normal force: at 0.6 and 2 times the light load's gross-slip stroke, and a
    load 8 times larger (its gross-slip stroke 4 times larger), partial slip where the
    stroke is below Mindlin's and gross slip above, and Q*/(mu P) of the partial-slip runs
    within 3e-3 of 1 - (1 - stroke/stroke_t)^(3/2) (measured: 6e-4 with 6 to 12 nodes on
    the contact radius; the tolerance is the mesh's, 25 um spacing)."""
    scene = fretting.load_scene(BALL_ON_FLAT)
    scene["program"][1]["repeat"] = 1
    scene["output"] = {"every": 1}
    scene["counter-body"].update(young=scene["body"]["young"], poisson=scene["body"]["poisson"])
    light, heavy = 12.5, 100.0  # N on the modelled half
    transition = {p: fretting.maps.mindlin(scene, 2 * p)[1] for p in (light, heavy)}
    assert abs(transition[heavy] / transition[light] - 4.0) < 1e-12
    grid = {"stroke": [0.6 * transition[light], 2.0 * transition[light]], "program[0].normal-force": [light, heavy]}
    table = fretting.sweep(scene, grid, out=tmp_path / "map")
    print(table[["stroke", "program[0].normal-force", "regime", "q_star_over_mu_p"]].to_string())
    assert len(table) == 4
    for _, row in table.iterrows():
        ratio = row["stroke"] / transition[row["program[0].normal-force"]]
        if ratio > 1.0:
            assert row["regime"] == "gross slip" and row["q_star_over_mu_p"] > 1 - 1e-6, row
        else:
            assert row["regime"] == "partial slip", row
            assert abs(row["q_star_over_mu_p"] - (1 - (1 - ratio) ** 1.5)) < 3e-3, (ratio, row)
    # The stroke scaled the cycles' waveform only: its shape and the normal program kept.
    s = fretting.load_scene(BALL_ON_FLAT)
    fretting.maps.stroke(s, 2e-6)
    assert [r["tangential"] for r in s["program"][1]["ramps"]] == [[2e-6, 0.0], [-2e-6, 0.0], [0.0, 0.0]]
    assert s["program"][0] == fretting.load_scene(BALL_ON_FLAT)["program"][0]
    with pytest.raises(KeyError, match="stroke"):
        fretting.maps.stroke(fretting.load_scene(HERTZ), 1e-6)
    # Keys and values the scene cannot take are refused before any run, by name.
    with pytest.raises(fretting.FrettingError, match="muu"):
        fretting.sweep(scene, {"contact.muu": [0.1]}, out=tmp_path / "bad")
    with pytest.raises(fretting.FrettingError) as e:
        fretting.sweep(scene, {"contact.mu": [0.3, -1.0]}, out=tmp_path / "bad")
    assert e.value.key == "contact.mu"
    assert not (tmp_path / "bad").exists()


def test_ctrl_c_stops_a_run_with_a_checkpoint_that_resumes(tmp_path):
    """SIGINT to a Python process inside `fretting.run` (the GIL released, the library
    solving): it stops after the increment under way with KeyboardInterrupt and a
    checkpoint in `out`; resumed, the run ends as the uninterrupted one, to the bit."""
    import signal
    import sys
    import time

    scene = fretting.load_scene(FRETTING_WEAR)
    scene["program"][1]["repeat"] = 12
    scene["output"] = {"every": 4}
    path = tmp_path / "long.toml"
    path.write_text(fretting._native.scene_text(scene))
    out = tmp_path / "run"
    script = (
        "import sys, fretting\n"
        "try:\n"
        f"    fretting.run({str(path)!r}, out={str(out)!r})\n"
        "except KeyboardInterrupt as e:\n"
        "    print('interrupted:', e); sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    history = out / "history.csv"
    deadline = time.time() + 60
    while (not history.exists() or history.stat().st_size < 1500) and time.time() < deadline:
        time.sleep(0.02)
    p.send_signal(signal.SIGINT)
    stdout, stderr = p.communicate(timeout=60)
    assert p.returncode == 3 and "resume=True" in stdout, (p.returncode, stdout, stderr)
    assert (out / "checkpoint.bin").exists()
    rest = fretting.run(path, out=out, resume=True)
    same(rest.history, fretting.run(path).history)
