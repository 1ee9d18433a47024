"""The fretting FMU (FMI 2.0 co-simulation) driven by fmpy 0.3.32.

Reference runs come from the library itself: the `fretting` program on the same scene
(history.csv, printed with shortest round-trip precision) and the C ABI through ctypes.
Tolerances: 1e-10 relative where the FMU and the library take the same increments
from the same start (they run the same code; the bound leaves room for nothing but the
printed digits). In cycles the program starts Newton from the previous cycle's forces,
the FMU (which knows no cycles) from the last increment's: both end within Newton's
termination bound, 1e-10 of the contact forces' norm, so there the bound is 1e-9 of the
largest normal force.
"""
import csv
import ctypes
import math
import os
import re
import shutil
import subprocess
import tempfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PUNCH = os.path.join(ROOT, "target", "fmu", "fretting.fmu")
HALF = os.path.join(ROOT, "target", "fmu", "fretting_sphere_half.fmu")
BLOCK = os.path.join(ROOT, "target", "fmu", "fretting_block.fmu")
FRETTING = os.path.join(ROOT, "target", "release", "fretting")


def library_history(scene, tmp):
    """Runs the fretting program on a scene file and returns history.csv as dicts."""
    out = os.path.join(tmp, "run")
    subprocess.run([FRETTING, "run", scene, "--out", out, "--quiet"], check=True, capture_output=True)
    with open(os.path.join(out, "history.csv")) as f:
        return list(csv.DictReader(f))


def refs(md):
    return {v.name: v.valueReference for v in md.modelVariables}


class Slave:
    """An instantiated and initialised FMU2Slave with name-based access."""

    def __init__(self, path, log=None, stop=None, **params):
        self.dir = tempfile.mkdtemp()
        from fmpy import extract

        extract(path, self.dir)
        self.md = read_model_description(path)
        self.vr = refs(self.md)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier="fretting", instanceName="test")
        self.log = log if log is not None else []
        self.fmu.instantiate(loggingOn=True, callbacks=None)
        self.fmu.setupExperiment(startTime=0.0, stopTime=stop)
        self.fmu.enterInitializationMode()
        for k, v in params.items():
            self.set(k, v)
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def set(self, name, value):
        if isinstance(value, str):
            self.fmu.setString([self.vr[name]], [value])
        elif isinstance(value, int):
            self.fmu.setInteger([self.vr[name]], [value])
        else:
            self.fmu.setReal([self.vr[name]], [value])

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def step(self, h=1.0, **inputs):
        for k, v in inputs.items():
            self.set(k, v)
        self.fmu.doStep(currentCommunicationPoint=self.t, communicationStepSize=h)
        self.t += h

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def test_model_description_is_valid_and_documented():
    for path in (PUNCH, HALF, BLOCK):
        assert validate_fmu(path) == [], path
        md = read_model_description(path)
        assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
        for v in md.modelVariables:
            assert v.description, v.name
            assert not re.search(r"\d\.\d{10,}", v.description), v.description
            if v.type == "Real" and v.causality in ("input", "output"):
                assert v.unit, v.name
    block = read_model_description(BLOCK)
    names = [v.name for v in block.modelVariables]
    assert "load.Q1" in names and "load.Q2" in names
    assert all(v.unit == "Pa" for v in block.modelVariables if v.name.startswith("load."))
    # No direct feedthrough: the outputs change only in fmi2DoStep.
    assert block.outputs and all(u.dependencies == [] for u in block.outputs)
    punch = [v.name for v in read_model_description(PUNCH).modelVariables]
    assert "pressure[1]" in punch and "wear_gap[121]" in punch


def test_simulate_fmu_indentation_matches_the_library(tmp_path):
    """Ramp to 0.07 mm in 40 steps: fmpy sets the input at t_n, the step goes to it.
    The values are computed as the library's program computes them (start + (end -
    start) * (k / n)), so both solve bit-identical increments."""
    t = np.arange(41.0)
    signal = np.array([(ti, 7e-5 * (min(ti + 1.0, 40.0) / 40.0), 0.0, 0.0) for ti in t],
                      dtype=[("time", float), ("indentation", float), ("tangential_t", float), ("tangential_o", float)])
    res = simulate_fmu(PUNCH, input=signal, output=["normal_force", "max_pressure", "worn_volume"], output_interval=1.0, stop_time=40.0)
    hist = library_history(os.path.join(ROOT, "examples/scenes/fig2_punch1.toml"), str(tmp_path))
    assert len(hist) == 40
    for k, row in enumerate(hist, start=1):
        r = res[res["time"] == float(k)][0]
        for fmu_name, lib_name in (("normal_force", "normal_force_N"), ("max_pressure", "max_pressure_Pa")):
            want = float(row[lib_name])
            assert abs(r[fmu_name] - want) <= 1e-10 * abs(want), (k, fmu_name, r[fmu_name], want)
    assert res["normal_force"][-1] > 4e5


def test_input_derivatives_align_the_inputs_with_the_step_end(tmp_path):
    """A master that sets u(t) and du/dt before doStep(t, h) (fmi2SetRealInputDerivatives,
    canInterpolateInputs) gets a step that reaches u(t) + h du/dt = u(t + h) on a linear
    signal: the state at t + h answers the input at t + h. Driven here as fmpy's
    simulate_fmu(set_input_derivatives=True) does (fmpy 0.3.32's own loop sizes its
    derivative buffer for exactly 9 inputs and fails on this FMU's 3). The FMU at
    t = k matches the fretting program's increment k of the same 40-increment ramp to
    1e-10; without derivatives (zero-order hold) it is one increment behind."""
    # The values as the program computes them, u(k) = 7e-5 (k / 40), and the slope
    # u(k+1) - u(k) (exact by Sterbenz' lemma, so u(k) + slope = u(k+1) to the bit): both
    # then solve bit-identical increments (the scene's absolute termination test would
    # otherwise let round-off of the input move the answer by up to 1e-5).
    u = lambda k: 7e-5 * (k / 40)
    hist = library_history(os.path.join(ROOT, "examples/scenes/fig2_punch1.toml"), str(tmp_path))
    for with_derivatives in (True, False):
        s = Slave(PUNCH)
        for k in range(40):
            s.set("indentation", u(k))  # u(t) at t = k
            if with_derivatives:
                s.fmu.setRealInputDerivatives([s.vr["indentation"]], [1], [u(k + 1) - u(k)])
            s.fmu.doStep(currentCommunicationPoint=float(k), communicationStepSize=1.0)
            reached = k + 1 if with_derivatives else k
            if reached >= 1:
                for fmu_name, lib_name in (("normal_force", "normal_force_N"), ("max_pressure", "max_pressure_Pa")):
                    want = float(hist[reached - 1][lib_name])
                    got = s.get(fmu_name)[0]
                    assert abs(got - want) <= 1e-10 * abs(want), (with_derivatives, k, fmu_name, got, want)
        s.close()
    s = Slave(PUNCH)
    with pytest.raises(FMICallException):
        s.fmu.setRealInputDerivatives([s.vr["indentation"]], [2], [1.0])
    with pytest.raises(FMICallException):
        s.fmu.setRealInputDerivatives([s.vr["normal_force"]], [1], [1.0])
    s.close()


def half_program():
    """The inputs of fretting_sphere_half.toml's program, one value per increment."""
    d_n, d_t = [], []
    for k in range(1, 21):
        d_n.append(7e-5 * (k / 20))
        d_t.append(0.0)
    x = 0.0
    for _ in range(3):
        for n, target in ((5, 5e-6), (10, -5e-6), (5, 0.0)):
            start = x
            for k in range(1, n + 1):
                d_n.append(7e-5)
                d_t.append(start + (target - start) * (k / n))
            x = target
    return d_n, d_t


def test_cyclic_fretting_hysteresis_and_dissipation(tmp_path):
    d_n, d_t = half_program()
    s = Slave(HALF)
    force, total = [], []
    for a, b in zip(d_n, d_t):
        s.step(indentation=a, tangential_t=b)
        f, e = s.get("tangential_force_t", "dissipation_total")
        force.append(f)
        total.append(e)
    s.close()
    hist = library_history(os.path.join(ROOT, "examples/scenes/fretting_sphere_half.toml"), str(tmp_path))
    # The cycles start Newton differently (see the module's docstring): the forces agree
    # to 1e-9 of the normal force (measured 2.9e-12), the work to 1e-9 of its largest
    # value (measured 1.1e-10: each increment's work carries the force difference).
    f_scale = max(abs(float(r["normal_force_N"])) for r in hist)
    e_scale = max(float(r["dissipation_total_J"]) for r in hist)
    for k, row in enumerate(hist):
        assert abs(force[k] - float(row["tangential_force_t_N"])) <= 1e-9 * f_scale, k
        assert abs(total[k] - float(row["dissipation_total_J"])) <= 1e-9 * e_scale, k
    # Cycles are increments 21-40, 41-60, 61-80: dissipation per cycle positive.
    per_cycle = [total[39] - total[19], total[59] - total[39], total[79] - total[59]]
    assert all(e > 0 for e in per_cycle), per_cycle
    # The loop closes: at every displacement of the cycle the force of cycle 3 equals
    # that of cycle 2 to 1e-3 of the force amplitude (nu = 0.3 couples normal and
    # tangential tractions, so the loop settles over cycles: measured 7e-4 here, and
    # 1.6e-5 by cycle 10) and the loop encloses positive work.
    amplitude = max(abs(f) for f in force[40:80])
    assert max(abs(force[60 + i] - force[40 + i]) for i in range(20)) <= 1e-3 * amplitude
    loop = sum(0.5 * (force[60 + i] + force[59 + i]) * (d_t[60 + i] - d_t[59 + i]) for i in range(20))
    assert abs(loop) > 0


def outputs(s):
    names = ["normal_force", "tangential_force_t", "max_pressure", "worn_volume", "dissipation_total", "pressure[61]", "wear_gap[61]"]
    return list(s.get(*names)) + [s.fmu.getInteger([s.vr["newton_iterations"]])[0]]


def test_get_set_and_serialize_state_reproduce_the_run():
    s = Slave(PUNCH, wear_coefficient=1e-9)
    d = lambda k: 7e-5 * (0.5 + 0.5 * math.sin(0.3 * k))
    for k in range(10):
        s.step(indentation=d(k))
    state = s.fmu.getFMUstate()
    blob = s.fmu.serializeFMUstate(state)
    run_on = []
    for k in range(10, 20):
        s.step(indentation=d(k))
        run_on.append(outputs(s))
    s.fmu.setFMUstate(state)
    s.t = 10.0
    again = []
    for k in range(10, 20):
        s.step(indentation=d(k))
        again.append(outputs(s))
    assert again == run_on
    restored = s.fmu.deSerializeFMUstate(blob)
    s.fmu.setFMUstate(restored)
    s.t = 10.0
    third = []
    for k in range(10, 20):
        s.step(indentation=d(k))
        third.append(outputs(s))
    assert third == run_on
    s.fmu.freeFMUstate(state)
    s.fmu.freeFMUstate(restored)
    # fmi2Reset: back to the start; the same inputs give the same first outputs.
    s.fmu.reset()
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set("wear_coefficient", 1e-9)
    s.fmu.exitInitializationMode()
    s.t = 0.0
    assert s.get("normal_force")[0] == 0.0
    s.close()


def test_bad_parameters_and_inputs_are_rejected_with_a_message(capfd):
    md = read_model_description(PUNCH)
    vr = refs(md)
    tmp = tempfile.mkdtemp()
    from fmpy import extract

    extract(PUNCH, tmp)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier="fretting", instanceName="bad")
    fmu.instantiate(loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.setReal([vr["mu"]], [-0.1])
    with pytest.raises(FMICallException):
        fmu.setString([vr["scene"]], ["no_such_scene.toml"])
    with pytest.raises(FMICallException):
        fmu.setReal([vr["indentation"]], [float("nan")])
    with pytest.raises(FMICallException):
        fmu.setInteger([vr["increments_per_step"]], [0])
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)  # before initialisation ends
    fmu.exitInitializationMode()
    fmu.setReal([vr["indentation"]], [1e-5])
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=1.0)  # not where the FMU is
    fmu.terminate()
    fmu.freeInstance()
    out = capfd.readouterr().out
    for word in ("mu = -0.1 must be >= 0", "no_such_scene.toml", "indentation = NaN", "increments_per_step = 0", "not allowed in state", "the FMU is at t = 1"):
        assert word in out, (word, out)
    # A wrong GUID is refused at instantiation.
    fmu = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=tmp, modelIdentifier="fretting", instanceName="guid")
    with pytest.raises(Exception):
        fmu.instantiate(loggingOn=True)
    assert "does not match" in capfd.readouterr().out
    shutil.rmtree(tmp, ignore_errors=True)


def test_failed_step_is_discarded_and_keeps_the_last_good_state(capfd):
    """An unreachable tolerance (1e-300 relative) makes Newton hit its iteration limit."""
    s = Slave(PUNCH)
    s.step(indentation=3e-5)
    good = outputs(s)
    s.set("tolerance", 1e-300)
    s.set("indentation", 7e-5)
    with pytest.raises(FMICallException) as e:
        s.fmu.doStep(currentCommunicationPoint=1.0, communicationStepSize=1.0)
    assert e.value.status == 2  # fmi2Discard
    value = ctypes.c_double()
    s.fmu.fmi2GetRealStatus(s.fmu.component, 2, ctypes.byref(value))  # fmi2LastSuccessfulTime
    assert value.value == 1.0
    assert outputs(s) == good
    assert "iteration limit" in capfd.readouterr().out
    s.set("tolerance", 1e-10)
    s.step(indentation=7e-5)  # retried from the last good state
    assert s.get("normal_force")[0] > good[0]
    s.close()


def test_contact_at_the_patch_edge_is_an_output_and_a_warning(capfd):
    """The paper's first punch (R = 100 m, 0.1 m patch): 0.05 mm of indentation gives a
    Hertz contact radius of 0.071 m, inside the patch; 0.2 mm one of 0.14 m, beyond it,
    so the 21 nodes of the sides x = 0.1 m and y = 0.1 m are in contact."""
    s = Slave(PUNCH)
    edge = lambda: s.fmu.getInteger([s.vr["edge_contact_nodes"]])[0]
    s.step(indentation=5e-5)
    assert edge() == 0
    s.step(indentation=2e-4)
    assert edge() == 21
    assert "nodes of the contact patch's edge are in contact" in capfd.readouterr().out
    s.close()


def test_a_step_that_fails_although_cut_ends_simulate_fmu(capfd):
    """fmpy retries a discarded step until fmi2Terminated says stop: with an unreachable
    tolerance every step fails (after max_cuts = 4 halvings), and simulate_fmu must end
    at t = 0 with the reason logged instead of retrying forever (an alarm guards it)."""
    import signal

    def hang(*_):
        raise TimeoutError("simulate_fmu did not stop after a failed step")

    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(120)
    try:
        res = simulate_fmu(PUNCH, start_values={"tolerance": 1e-300}, input=np.array([(0.0, 3e-5)], dtype=[("time", float), ("indentation", float)]),
                           output=["normal_force"], output_interval=1.0, stop_time=5.0, logger=None, debug_logging=False)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert res["time"][-1] == 0.0, res
    assert "iteration limit" in capfd.readouterr().out


def test_parameters_round_trip_and_steps_are_checked(capfd):
    """tolerance back to 0 restores the scene's test; h = 0, a step past the stop time
    and a step after a refused (NaN) input are refused with a message."""
    ref = Slave(PUNCH)
    ref.step(indentation=3e-5)
    want = ref.get("normal_force")[0]
    ref.close()
    s = Slave(PUNCH, stop=2.0)
    s.set("tolerance", 1e-300)
    s.set("indentation", 3e-5)
    with pytest.raises(FMICallException):
        s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    assert s.fmu.getBooleanStatus(3)  # fmi2Terminated: failed although cut
    s.set("tolerance", 0.0)
    s.step(indentation=3e-5)
    assert not s.fmu.getBooleanStatus(3)
    assert abs(s.get("normal_force")[0] - want) <= 1e-10 * want
    assert s.fmu.getInteger([s.vr["max_cuts"]])[0] == 4
    for h, word in ((0.0, "h > 0"), (1.5, "past the stop time 2")):
        with pytest.raises(FMICallException):
            s.fmu.doStep(currentCommunicationPoint=1.0, communicationStepSize=h)
        assert word in capfd.readouterr().out, word
    with pytest.raises(FMICallException):
        s.set("indentation", float("nan"))
    with pytest.raises(FMICallException):
        s.fmu.doStep(currentCommunicationPoint=1.0, communicationStepSize=1.0)
    assert "input indentation was refused (not finite) and not set since" in capfd.readouterr().out
    s.step(indentation=4e-5)
    assert s.get("normal_force")[0] > want
    s.close()


def test_quarter_model_refuses_tangential_inputs_across_its_planes(capfd):
    """The punch is a quarter (symmetry planes x = 0 and y = 0): no tangential motion is
    symmetric about both, so tangential inputs other than 0 are refused; the half
    sphere (plane y = 0) takes tangential_t (along x) but not tangential_o."""
    s = Slave(PUNCH)
    with pytest.raises(FMICallException):
        s.set("tangential_t", 1e-6)
    assert "moves the foundation across the symmetry plane x = 0" in capfd.readouterr().out
    s.set("tangential_t", 0.0)
    s.close()
    h = Slave(HALF)
    h.set("tangential_t", 1e-6)
    with pytest.raises(FMICallException):
        h.set("tangential_o", 1e-6)
    assert "symmetry plane y = 0" in capfd.readouterr().out
    h.close()


def test_variable_communication_steps_as_a_master_would():
    """Steps of 0.5, 1 and 2.5 s with 2 increments each; time and force advance."""
    s = Slave(BLOCK, increments_per_step=2)
    t, q1 = 0.0, 0.0
    for h in (0.5, 1.0, 2.5, 1.0, 0.5):
        q1 += 2e7
        s.step(h, **{"load.Q1": q1, "load.Q2": 0.5 * q1})
        t += h
        force = s.get("normal_force")[0]
        # The block on its foundation carries exactly Q1 times its 0.1 x 0.1 m top.
        assert abs(force - q1 * 0.01) <= 1e-9 * q1 * 0.01
        # The quarter's resultants and the full body's (symmetry planes x = 0, y = 0).
        full, area, full_area = s.get("full_body_normal_force", "contact_area", "full_body_contact_area")
        assert full == 4 * force and full_area == 4 * area
    assert abs(s.t - 5.5) < 1e-12
    assert s.fmu.getInteger([s.vr["newton_iterations"]])[0] > 0
    s.close()


def test_binary_exports_only_the_fmi_interface():
    """The packaged binary carries the FMI functions and nothing of the C ABI (the
    library's `capi` feature is off in the FMU crate)."""
    d = tempfile.mkdtemp()
    from fmpy import extract

    extract(PUNCH, d)
    so = os.path.join(d, "binaries", "linux64", "fretting.so")
    out = subprocess.run(["nm", "-D", "--defined-only", so], check=True, capture_output=True, text=True).stdout
    names = [line.split()[-1] for line in out.splitlines() if " T " in line]
    assert len([n for n in names if n.startswith("fmi2")]) == 34, names
    assert [n for n in names if not n.startswith("fmi2")] == [], names
