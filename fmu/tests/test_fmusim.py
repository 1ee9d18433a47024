"""The FMUs under fmusim, the Reference-FMUs' master (its own model-description reader,
zip, input interpolation and intermediate update: a second importer beside fmpy).
Skipped unless FMUSIM names its binary (`bash fmu/fmusim/build.sh REFERENCE_FMUS_DIR`
builds it; GitHub is not reachable from CI, so the test command does not):

    FMUSIM=target/fmusim/fmusim fmu/.venv/bin/pytest -q fmu/tests/test_fmusim.py

fmusim sets each input at a communication point before the step from it (a zero-order
hold: the FMU ramps over the step from the values it reached to those) and prints
values with 16 significant digits, hence the 1e-15 relative comparisons below.
"""
import csv
import os
import subprocess
import tempfile

import pytest

from test_fmu import Slave, fmu_path

FMUSIM = os.environ.get("FMUSIM")
pytestmark = pytest.mark.skipif(not FMUSIM, reason="FMUSIM (the fmusim binary) is not set")


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def fmi(request):
    return request.param


def fmusim(path, inputs=None, *options, stop=2.0):
    """Runs fmusim on `path` with the input table `inputs` ({name: [(t, value), ...]} on
    one time grid) and `options`; returns (return code, log text, rows as dicts of
    lists of floats: an FMI 3.0 array is one field of space-separated values)."""
    d = tempfile.mkdtemp()
    args = [FMUSIM, "--interface-type", "cs", "--stop-time", str(stop), "--output-interval", "1", "--output-file", f"{d}/out.csv", *options]
    if inputs:
        names = list(inputs)
        with open(f"{d}/in.csv", "w") as f:
            f.write(",".join(["time"] + names) + "\n")
            for k, (t, _) in enumerate(inputs[names[0]]):
                f.write(",".join([repr(t)] + [repr(inputs[n][k][1]) for n in names]) + "\n")
        args += ["--input-file", f"{d}/in.csv"]
    r = subprocess.run(args + [path], capture_output=True, text=True, timeout=300)
    rows = []
    if os.path.exists(f"{d}/out.csv"):
        with open(f"{d}/out.csv") as f:
            rows = [{k: [float(x) for x in v.split()] for k, v in row.items()} for row in csv.DictReader(f)]
    return r.returncode, r.stdout + r.stderr, rows


def close(a, b):
    return abs(a - b) <= 1e-15 * max(abs(a), abs(b)) + 1e-300


# The half sphere pressed to 70 um at t = 0, slid 4 um along t from t = 1 to 2 and back
# from 2 to 3 (fmusim holds each value over the step after it).
SLIDE = {"indentation": [(0.0, 7e-5), (1.0, 7e-5), (2.0, 7e-5), (3.0, 7e-5)], "tangential_t": [(0.0, 0.0), (1.0, 4e-6), (2.0, 0.0), (3.0, 0.0)]}


def test_fmusim_steps_the_sphere_as_fmpy_does(fmi):
    """The half sphere in partial slip under fmusim and under fmpy with the same held
    inputs: the forces, dissipation and every node's pressure at t = 1, 2, 3 agree to
    fmusim's 16 printed digits."""
    code, log, rows = fmusim(fmu_path("fretting_sphere_half", fmi), SLIDE, stop=3.0)
    assert code == 0, log
    s = Slave(fmu_path("fretting_sphere_half", fmi))
    names = ["normal_force", "tangential_force_t", "dissipation_total"]
    for k in range(3):
        s.step(1.0, indentation=SLIDE["indentation"][k][1], tangential_t=SLIDE["tangential_t"][k][1])
        row = next(r for r in rows if r["time"] == [k + 1.0])
        for n, v in zip(names, s.get(*names)):
            assert close(row[n][0], v), (k, n, row[n][0], v)
        pressure = list(s.array("pressure")) if fmi == 3 else s.get(*[f"pressure[{i}]" for i in range(1, 1 + len([c for c in row if c.startswith("pressure[")]))])
        got = row["pressure"] if fmi == 3 else [row[f"pressure[{i}]"][0] for i in range(1, 1 + len(pressure))]
        assert len(got) == len(pressure) > 50 and all(close(a, b) for a, b in zip(got, pressure)), k
    assert rows[-1]["tangential_force_t"][0] != 0.0
    s.close()


@pytest.mark.parametrize("name, value, words", [
    ("mu", "-0.5", "mu = -0.5 must be >= 0"),
    ("control_t", "2", "control_t = 2 must be 0 (position) or 1 (force)"),
    ("max_cuts", "21", "max_cuts"),
    ("accuracy", "1.5", "accuracy"),
    ("increments_per_step", "0", "increments_per_step"),
])
def test_fmusim_gets_out_of_range_values_refused_by_name(fmi, name, value, words):
    code, log, _ = fmusim(fmu_path("fretting_sphere_half", fmi), None, "--start-value", name, value)
    assert code != 0 and words in log, (code, log)


def test_fmusim_drives_a_direction_by_force_through_the_enumeration(fmi):
    """control_n = 1 (Drive's item `force`; FMI 3.0 sets it as Int64): the normal force
    follows prescribed_normal_force (1 MN at t = 1, 2) to 1e-9 of it."""
    inputs = {"prescribed_normal_force": [(0.0, 1e6), (1.0, 1e6), (2.0, 1e6)]}
    code, log, rows = fmusim(fmu_path("fretting_sphere_half", fmi), inputs, "--start-value", "control_n", "1")
    assert code == 0, log
    for row in rows[1:]:
        assert abs(row["normal_force"][0] - 1e6) <= 1e-9 * 1e6, row["normal_force"]
        assert row["foundation_d_n"][0] > 0


def test_fmusim_reads_node_weights_that_turn_pressures_into_the_normal_force(fmi):
    """node_weight (a constant output) times pressure summed over the nodes is
    normal_force at every communication point, to 1e-12 (round-off of the sums)."""
    code, log, rows = fmusim(fmu_path("fretting_sphere_half", fmi), SLIDE, stop=3.0)
    assert code == 0, log
    for row in rows[1:]:
        if fmi == 3:
            p, w = row["pressure"], row["node_weight"]
        else:
            n = len([c for c in row if c.startswith("pressure[")])
            p, w = [row[f"pressure[{i}]"][0] for i in range(1, n + 1)], [row[f"node_weight[{i}]"][0] for i in range(1, n + 1)]
        force = sum(a * b for a, b in zip(p, w))
        assert abs(force - row["normal_force"][0]) <= 1e-12 * force, (force, row["normal_force"])


def test_fmusim_records_each_increment_through_the_intermediate_update():
    """FMI 3.0, 4 increments per step, fmusim's --record-intermediate-values: a row at
    each increment's end (t = 0.25, 0.5, ...) with the forces of an FMU stepped once per
    increment through the same ramped inputs, to fmusim's 16 digits."""
    code, log, rows = fmusim(fmu_path("fretting_sphere_half", 3), SLIDE, "--start-value", "increments_per_step", "4", "--record-intermediate-values", stop=3.0)
    assert code == 0, log
    names = ["normal_force", "tangential_force_t"]
    s = Slave(fmu_path("fretting_sphere_half", 3))
    held = {n: v[0][1] for n, v in SLIDE.items()}
    for k in range(3):
        target = {n: v[k][1] for n, v in SLIDE.items()}
        for j in range(1, 5):
            s.step(0.25, **{n: a + (target[n] - a) * (j / 4) for n, a in held.items()})
            t = k + 0.25 * j
            row = next(r for r in rows if abs(r["time"][0] - t) < 1e-12)
            for n, v in zip(names, s.get(*names)):
                assert close(row[n][0], v), (t, n, row[n][0], v)
        held = target
    s.close()
