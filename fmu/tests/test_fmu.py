"""The fretting FMUs (FMI 2.0 and 3.0 co-simulation, one binary) driven by fmpy 0.3.32.
Every test that a version allows runs on both (the `fmi` fixture); FMI 2.0's input
derivatives and FMI 3.0's intermediate update each have their own.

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
import sys
import tempfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave, fmi3IntermediateUpdateCallback
from fmpy.validation import validate_fmu

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from held_inputs import shift_for_held_inputs  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def fmu_path(name, fmi):
    """target/fmu/NAME.fmu (FMI 2.0) or NAME-fmi3.fmu (FMI 3.0), built by fmu/run-tests.sh."""
    return os.path.join(ROOT, "target", "fmu", name + ("-fmi3" if fmi == 3 else "") + ".fmu")


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def fmi(request):
    return request.param

# The builds of .ci/portable.sh (fmu/run-tests.sh sources it).
FRETTING = os.path.join(os.environ.get("FRETTING_BUILD", os.path.join(ROOT, "target", "release")), "fretting")


def library_history(scene, tmp):
    """Runs the fretting program on a scene file and returns history.csv as dicts."""
    out = os.path.join(tmp, "run")
    subprocess.run([FRETTING, "run", scene, "--out", out, "--quiet"], check=True, capture_output=True)
    with open(os.path.join(out, "history.csv")) as f:
        return list(csv.DictReader(f))


def refs(md):
    return {v.name: v.valueReference for v in md.modelVariables}


class Slave:
    """An instantiated and initialised FMU2Slave or FMU3Slave with name-based access.
    `intermediate(time)`, when given (FMI 3.0), answers the FMU's intermediate update
    with the inputs at `time` as a dict."""

    def __init__(self, path, log=None, stop=None, intermediate=None, **params):
        self.dir = tempfile.mkdtemp()
        from fmpy import extract

        extract(path, self.dir)
        self.md = read_model_description(path)
        self.vr = refs(self.md)
        self.v3 = self.md.fmiVersion.startswith("3")
        self.log = log if log is not None else []
        self.flags = None
        if self.v3:
            self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier="fretting", instanceName="test")
            kwargs = {}
            if intermediate is not None:
                def update(_env, time, set_requested, _get, _finished, _early_ok, _early, _early_time):
                    if set_requested:
                        for name, value in intermediate(time).items():
                            self.fmu.setFloat64([self.vr[name]], [value])
                inputs = [v.valueReference for v in self.md.modelVariables if v.causality == "input"]
                kwargs = dict(intermediateUpdate=update, requiredIntermediateVariables=inputs)
            self.fmu.instantiate(loggingOn=True, **kwargs)
            self.fmu.enterInitializationMode(startTime=0.0, stopTime=stop)
        else:
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier="fretting", instanceName="test")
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
            self.integer_access(name, "set")([self.vr[name]], [value])
        else:
            (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)([self.vr[name]], [value])

    def get(self, *names):
        """Real outputs; `pressure[61]` is element 61 (1-based) of an FMI 3.0 array."""
        if not self.v3:
            return self.fmu.getReal([self.vr[n] for n in names])
        out = []
        for n in names:
            m = re.fullmatch(r"(\w+)\[(\d+)\]", n)
            if m:
                out.append(self.array(m.group(1))[int(m.group(2)) - 1])
            else:
                out.append(self.fmu.getFloat64([self.vr[n]])[0])
        return out

    def integer_access(self, name, how):
        """fmiGet/SetInteger (FMI 2.0); Int32, or Int64 for an Enumeration (FMI 3.0)."""
        if not self.v3:
            return getattr(self.fmu, how + "Integer")
        v = next(v for v in self.md.modelVariables if v.name == name)
        return getattr(self.fmu, how + ("Int64" if v.type == "Enumeration" else "Int32"))

    def array(self, name):
        v = next(v for v in self.md.modelVariables if v.name == name)
        n = math.prod(int(d.start) for d in v.dimensions)
        if v.type in ("Int32", "Enumeration"):
            return self.integer_access(name, "get")([v.valueReference], nValues=n)
        return self.fmu.getFloat64([v.valueReference], nValues=n)

    def get_int(self, name):
        return self.integer_access(name, "get")([self.vr[name]])[0]

    def do_step(self, t, h):
        if self.v3:
            self.flags = self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        else:
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def step(self, h=1.0, **inputs):
        for k, v in inputs.items():
            self.set(k, v)
        self.do_step(self.t, h)
        self.t += h

    def failed_step(self, t, h):
        """A step expected to be discarded: (status, terminate, lastSuccessfulTime)."""
        if self.v3:
            flags = [ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()]
            with pytest.raises(FMICallException) as e:
                self.fmu.fmi3DoStep(self.fmu.component, t, h, True, *map(ctypes.byref, flags))
            return e.value.status, flags[1].value, flags[3].value
        with pytest.raises(FMICallException) as e:
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        value = ctypes.c_double()
        self.fmu.fmi2GetRealStatus(self.fmu.component, 2, ctypes.byref(value))  # fmi2LastSuccessfulTime
        return e.value.status, bool(self.fmu.getBooleanStatus(3)), value.value  # fmi2Terminated

    def get_state(self):
        return self.fmu.getFMUState() if self.v3 else self.fmu.getFMUstate()

    def set_state(self, state):
        (self.fmu.setFMUState if self.v3 else self.fmu.setFMUstate)(state)

    def free_state(self, state):
        (self.fmu.freeFMUState if self.v3 else self.fmu.freeFMUstate)(state)

    def serialize(self, state):
        return self.fmu.serializeFMUState(state) if self.v3 else self.fmu.serializeFMUstate(state)

    def deserialize(self, blob):
        return self.fmu.deserializeFMUState(blob) if self.v3 else self.fmu.deSerializeFMUstate(blob)

    def restart(self, **params):
        """fmiReset, then initialisation again with `params`."""
        self.fmu.reset()
        if self.v3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        for k, v in params.items():
            self.set(k, v)
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def test_model_description_is_valid_and_documented(fmi):
    for name in ("fretting", "fretting_sphere_half", "fretting_block", "fretting_hertz_stresses"):
        path = fmu_path(name, fmi)
        assert validate_fmu(path) == [], path
        md = read_model_description(path)
        assert md.fmiVersion == ("3.0" if fmi == 3 else "2.0")
        assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
        for v in md.modelVariables:
            assert v.description, v.name
            assert not re.search(r"\d\.\d{10,}", v.description), v.description
            if v.type in ("Real", "Float64") and v.causality in ("input", "output"):
                assert v.unit, v.name
    block = read_model_description(fmu_path("fretting_block", fmi))
    names = [v.name for v in block.modelVariables]
    assert "load.Q1" in names and "load.Q2" in names
    assert all(v.unit == "Pa" for v in block.modelVariables if v.name.startswith("load."))
    # The outputs change only in the step, which makes the Real ones it computes depend
    # on every input (their directional derivatives are the step's); counts, statuses,
    # node positions and weights depend on none.
    inputs = {v.name for v in block.modelVariables if v.causality == "input"}
    for u in block.outputs:
        v = u.variable
        computed = v.type in ("Real", "Float64") and v.variability == "continuous"
        assert {d.name for d in u.dependencies} == (inputs if computed else set()), v.name
    assert any(u.dependencies for u in block.outputs) and any(not u.dependencies for u in block.outputs)
    punch = read_model_description(fmu_path("fretting", fmi))
    if fmi == 2:
        assert punch.coSimulation.canInterpolateInputs
        names = [v.name for v in punch.modelVariables]
        assert "pressure[1]" in names and "wear_gap[121]" in names and "status[121]" in names
    else:
        # The per-node fields as arrays of the scene's 121 contact nodes, their
        # positions as a constant [121][3] array; inputs set in the intermediate update.
        assert punch.coSimulation.providesIntermediateUpdate
        dims = {v.name: [int(d.start) for d in v.dimensions] for v in punch.modelVariables if v.dimensions}
        assert dims == {"pressure": [121], "wear_gap": [121], "status": [121], "node_weight": [121], "node_position": [121, 3]}
        import zipfile

        xml = zipfile.ZipFile(fmu_path("fretting", 3)).read("modelDescription.xml").decode()
        inputs = [v.name for v in punch.modelVariables if v.causality == "input"]
        assert len(re.findall(r'causality="input"[^>]*intermediateUpdate="true"', xml)) == len(inputs) == 6


def test_simulate_fmu_indentation_matches_the_library(tmp_path, fmi):
    """Ramp to 0.07 mm in 40 steps as a table of the indentation at each time, shifted by
    one step for fmpy's held inputs (`held_inputs.shift_for_held_inputs`): fmpy sets the
    shifted value at t_n and the step to t_n + 1 reaches the table's value there. The
    values are computed as the library's program computes them (end * (k / n)), and
    interpolation at the table's own times returns them exactly, so both solve
    bit-identical increments."""
    t = np.arange(41.0)
    table = np.array([(ti, 7e-5 * (ti / 40.0), 0.0, 0.0) for ti in t],
                     dtype=[("time", float), ("indentation", float), ("tangential_t", float), ("tangential_o", float)])
    signal = shift_for_held_inputs(table, 1.0)
    assert list(signal["indentation"]) == [7e-5 * (min(ti + 1.0, 40.0) / 40.0) for ti in t]
    res = simulate_fmu(fmu_path("fretting", fmi), input=signal, output=["normal_force", "max_pressure", "worn_volume"], output_interval=1.0, stop_time=40.0)
    hist = library_history(os.path.join(ROOT, "examples/scenes/fig2_punch1.toml"), str(tmp_path))
    assert len(hist) == 40
    for k, row in enumerate(hist, start=1):
        r = res[res["time"] == float(k)][0]
        for fmu_name, lib_name in (("normal_force", "normal_force_N"), ("max_pressure", "max_pressure_Pa")):
            want = float(row[lib_name])
            assert abs(r[fmu_name] - want) <= 1e-10 * abs(want), (k, fmu_name, r[fmu_name], want)
    assert res["normal_force"][-1] > 4e5


# The values as the program computes them, u(k) = 7e-5 (k / 40): the FMU and the program
# then solve bit-identical increments (the scene's absolute termination test would
# otherwise let round-off of the input move the answer by up to 1e-5).
def punch_input(k):
    return 7e-5 * (k / 40)


def assert_reached(s, hist, reached, label, tol=1e-10):
    """The FMU's forces equal the program's increment `reached` (1-based) to `tol`."""
    for fmu_name, lib_name in (("normal_force", "normal_force_N"), ("max_pressure", "max_pressure_Pa")):
        want = float(hist[reached - 1][lib_name])
        got = s.get(fmu_name)[0]
        assert abs(got - want) <= tol * abs(want), (label, reached, fmu_name, got, want)


def test_input_derivatives_align_the_inputs_with_the_step_end(tmp_path):
    """FMI 2.0: a master that sets u(t) and du/dt before doStep(t, h)
    (fmi2SetRealInputDerivatives, canInterpolateInputs) gets a step that reaches
    u(t) + h du/dt = u(t + h) on a linear signal: the state at t + h answers the input
    at t + h. Driven here as fmpy's simulate_fmu(set_input_derivatives=True) does
    (fmpy 0.3.32's own loop sizes its derivative buffer for exactly 9 inputs and fails
    on this FMU's 3). The FMU at t = k matches the fretting program's increment k of
    the same 40-increment ramp to 1e-10; without derivatives (zero-order hold) it is
    one increment behind. The slope u(k+1) - u(k) is exact by Sterbenz' lemma, so
    u(k) + slope = u(k+1) to the bit."""
    u = punch_input
    hist = library_history(os.path.join(ROOT, "examples/scenes/fig2_punch1.toml"), str(tmp_path))
    for with_derivatives in (True, False):
        s = Slave(fmu_path("fretting", 2))
        for k in range(40):
            s.set("indentation", u(k))  # u(t) at t = k
            if with_derivatives:
                s.fmu.setRealInputDerivatives([s.vr["indentation"]], [1], [u(k + 1) - u(k)])
            s.do_step(float(k), 1.0)
            reached = k + 1 if with_derivatives else k
            if reached >= 1:
                assert_reached(s, hist, reached, with_derivatives)
        s.close()
    s = Slave(fmu_path("fretting", 2))
    with pytest.raises(FMICallException):
        s.fmu.setRealInputDerivatives([s.vr["indentation"]], [2], [1.0])
    with pytest.raises(FMICallException):
        s.fmu.setRealInputDerivatives([s.vr["normal_force"]], [1], [1.0])
    s.close()


def test_intermediate_update_aligns_the_inputs_with_each_increment(tmp_path, capfd):
    """FMI 3.0: a master that sets u(t) before fmi3DoStep(t, h) and answers the
    intermediate update with u at the time the FMU asks (the end of each solver
    increment) gets the state at t + h answering u(t + h): with 2 increments per step
    of 2 s, step j covers the program's increments 2j+1 and 2j+2, matched to 1e-10.
    Without the callback (zero-order hold) the step ramps to the value set before it.
    Only inputs listed in requiredIntermediateVariables may be set there."""
    u = punch_input
    hist = library_history(os.path.join(ROOT, "examples/scenes/fig2_punch1.toml"), str(tmp_path))
    asked = []

    def inputs(time):
        asked.append(time)
        return {"indentation": u(round(time))}

    s = Slave(fmu_path("fretting", 3), intermediate=inputs, increments_per_step=2)
    for j in range(20):
        s.set("indentation", u(2 * j))  # u(t) at t = 2j
        s.do_step(2.0 * j, 2.0)
        assert s.flags == (False, False, False, 2.0 * (j + 1))
        assert_reached(s, hist, 2 * j + 2, "intermediate")
    assert asked == [float(k) for k in range(1, 41)]
    s.close()
    # Zero-order hold: u(2j + 2) set before the step, two increments ramp to it. The
    # ramp's midpoints differ from the program's u(2j + 1) by round-off, which the
    # scene's absolute termination test lets move the forces by up to 1e-5 relative
    # (measured 6e-10), hence the looser bound.
    s = Slave(fmu_path("fretting", 3), increments_per_step=2)
    for j in range(20):
        s.set("indentation", u(2 * j + 2))
        s.do_step(2.0 * j, 2.0)
        assert_reached(s, hist, 2 * j + 2, "hold", tol=1e-5)
    s.close()
    # An input outside requiredIntermediateVariables, or not finite, is refused.
    md = read_model_description(fmu_path("fretting", 3))
    tmp = tempfile.mkdtemp()
    from fmpy import extract

    extract(fmu_path("fretting", 3), tmp)
    for value, word in ((1e-5, "not among the requiredIntermediateVariables"), (float("nan"), "is not finite")):
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier="fretting", instanceName="im")
        vr = refs(md)
        target = "tangential_t" if math.isfinite(value) else "indentation"
        statuses = []

        def update(_env, _time, _set, _get, _fin, _early_ok, _early, _early_time):
            try:
                fmu.setFloat64([vr[target]], [value])
                statuses.append(0)
            except FMICallException as e:
                statuses.append(e.status)

        fmu.instantiate(loggingOn=True, intermediateUpdate=update, requiredIntermediateVariables=[vr["indentation"]])
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        fmu.setFloat64([vr["indentation"]], [1e-5])
        fmu.doStep(0.0, 1.0)
        assert statuses == [3], statuses
        assert word in capfd.readouterr().out, word
        fmu.terminate()
        fmu.freeInstance()
    # A parameter cannot be required.
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier="fretting", instanceName="req")
    with pytest.raises(Exception):
        fmu.instantiate(loggingOn=True, intermediateUpdate=lambda *a: None, requiredIntermediateVariables=[refs(md)["mu"]])
    assert "is neither an input nor an output" in capfd.readouterr().out
    shutil.rmtree(tmp, ignore_errors=True)


class Intermediate:
    """An FMI 3.0 instance of `path` whose intermediate update reads the Float64 outputs
    `names` after each solver increment (`seen`: [time, values...] per call) and, while
    `early_at` is set, asks to return early at that time; `wrong` also tries to read an
    output not required (the statuses of those reads in `refused`)."""

    def __init__(self, path, names, early=False, wrong=None, **params):
        self.dir = tempfile.mkdtemp()
        from fmpy import extract

        extract(path, self.dir)
        self.md = read_model_description(path)
        self.vr = refs(self.md)
        self.sizes = {v.name: math.prod(int(d.start) for d in v.dimensions) for v in self.md.modelVariables}
        self.seen, self.refused, self.early_at = [], [], None
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier="fretting", instanceName="im")

        def update(_env, time, _set, get_allowed, finished, can_return_early, early_requested, early_time):
            if get_allowed and finished:
                row = [time]
                for n in names:
                    row += self.fmu.getFloat64([self.vr[n]], nValues=self.sizes[n])
                self.seen.append(row)
                if wrong is not None:
                    try:
                        self.fmu.getFloat64([self.vr[wrong]])
                        self.refused.append(0)
                    except FMICallException as e:
                        self.refused.append(e.status)
            if can_return_early and self.early_at is not None:
                early_requested[0] = True
                early_time[0] = self.early_at

        self.fmu.instantiate(loggingOn=True, earlyReturnAllowed=early, intermediateUpdate=update, requiredIntermediateVariables=[self.vr[n] for n in names])
        self.fmu.enterInitializationMode(startTime=0.0)
        for k, v in params.items():
            (self.fmu.setInt32 if isinstance(v, int) else self.fmu.setFloat64)([self.vr[k]], [v])
        self.fmu.exitInitializationMode()

    def step(self, t, h, **inputs):
        for k, v in inputs.items():
            self.fmu.setFloat64([self.vr[k]], [v])
        return self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def test_intermediate_outputs_are_each_increments_and_a_step_can_return_early(capfd):
    """FMI 3.0: a master that lists outputs in requiredIntermediateVariables reads them
    after each solver increment (intermediateVariableGetAllowed, intermediateStepFinished):
    the half sphere indented to 70 um in one step of 4 increments, then slid 4 um
    (partial slip) in another, gives at each of the 8 increments' ends the forces, the
    resultant along x, the worn volume and the whole pressure field of an FMU stepped once
    per increment through the same inputs, to the bit; the step's friction work so far
    (dissipation_step) sums those increments' to round-off. With earlyReturnAllowed, a master
    that asks to return at 1.4 s in a step from 1 to 2 s gets earlyReturn at the first
    increment's end at or after it (1.5 s), the state there, and goes on from it; without
    asking, a step never returns early. An output not required cannot be read there."""
    half = fmu_path("fretting_sphere_half", 3)
    names = ["normal_force", "tangential_force_t", "force_x", "worn_volume", "pressure", "dissipation_step"]
    steps = [(0.0, {"indentation": 7e-5, "tangential_t": 0.0}), (1.0, {"indentation": 7e-5, "tangential_t": 4e-6})]
    s = Intermediate(half, names, wrong="worn_volume_step", increments_per_step=4)
    for t, inputs in steps:
        assert s.step(t, 1.0, **inputs) == (False, False, False, t + 1.0)
    seen, refused = s.seen, s.refused
    s.close()
    def reference(increments):
        """The rows of an FMU stepped once per increment: (t, h, inputs) each."""
        ref, rows = Slave(half), []
        for t, h, inputs in increments:
            ref.step(h, **inputs)
            rows.append([t + h] + ref.get(*names[:4]) + list(ref.array("pressure")) + ref.get(names[5]))
        ref.close()
        return rows

    def ramp(t, h, n, start, end):
        """The n increments of a step from t by h, its inputs ramped from start to end."""
        return [(t + h * (k - 1) / n, h / n, {x: a + (end[x] - a) * (k / n) for x, a in start.items()}) for k in range(1, n + 1)]

    zero = {"indentation": 0.0, "tangential_t": 0.0}
    expected = reference(ramp(0.0, 1.0, 4, zero, steps[0][1]) + ramp(1.0, 1.0, 4, steps[0][1], steps[1][1]))
    assert len(seen) == 8 and all(len(row) == len(expected[0]) for row in seen)
    for k, (got, want) in enumerate(zip(seen, expected)):
        assert got[:-1] == want[:-1], (got[:5], want[:5])
        so_far = sum(row[-1] for row in expected[4 * (k // 4) : k + 1])
        assert abs(got[-1] - so_far) <= 1e-12 * so_far + 1e-300, (k, got[-1], so_far)
    assert expected[-1][2] < 0 < expected[-1][1], "the slide loads the contact tangentially"
    assert refused == [3] * 8 and "not among the requiredIntermediateVariables" in capfd.readouterr().out
    # Early return: asked for 1.4 s, the step from 1 s returns at 1.5 s (2 of its 4
    # increments, the slide at 2 um), in the reference's state of its 6th increment;
    # the next step goes on from there: 1.5 s by 0.5 s, 4 increments ramping on to 4 um.
    s = Intermediate(half, names, early=True, increments_per_step=4)
    assert s.step(0.0, 1.0, **steps[0][1]) == (False, False, False, 1.0)
    s.early_at = 1.4
    assert s.step(1.0, 1.0, **steps[1][1]) == (False, False, True, 1.5)
    assert s.seen[-1][:-1] == expected[5][:-1]
    s.early_at = None
    assert s.step(1.5, 0.5, **steps[1][1]) == (False, False, False, 2.0)
    halfway = {"indentation": 7e-5, "tangential_t": 0.0 + (4e-6 - 0.0) * (2 / 4)}
    cont = reference(ramp(0.0, 1.0, 4, zero, steps[0][1]) + ramp(1.0, 1.0, 4, steps[0][1], steps[1][1])[:2] + ramp(1.5, 0.5, 4, halfway, steps[1][1]))
    assert [row[:-1] for row in s.seen[-4:]] == [row[:-1] for row in cont[-4:]]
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


def test_cyclic_fretting_hysteresis_and_dissipation(tmp_path, fmi):
    d_n, d_t = half_program()
    s = Slave(fmu_path("fretting_sphere_half", fmi))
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
    names = ["normal_force", "tangential_force_t", "max_pressure", "worn_volume", "dissipation_total", "worn_volume_step", "entry_worn_volume_step", "wear_rule_excess_step", "worn_volume_error_step", "pressure[61]", "wear_gap[61]"]
    return list(s.get(*names)) + [s.get_int("newton_iterations")]


@pytest.mark.parametrize("accuracy", [0.0, 1e-2], ids=["one-increment", "adaptive"])
def test_get_set_and_serialize_state_reproduce_the_run(fmi, accuracy):
    """A restored state (in memory, or serialized) runs on to the same outputs bit for
    bit, also when the steps are sub-divided to an accuracy (a step and its state are
    one unit whatever its sub-increments: substeps_step is reproduced too)."""
    s = Slave(fmu_path("fretting", fmi), wear_coefficient=1e-9, accuracy=accuracy)
    d = lambda k: 7e-5 * (0.5 + 0.5 * math.sin(0.3 * k))
    for k in range(10):
        s.step(indentation=d(k))
    state = s.get_state()
    blob = s.serialize(state)
    run_on = []
    for k in range(10, 20):
        s.step(indentation=d(k))
        run_on.append((outputs(s), s.get_int("substeps_step")))
    s.set_state(state)
    s.t = 10.0
    again = []
    for k in range(10, 20):
        s.step(indentation=d(k))
        again.append((outputs(s), s.get_int("substeps_step")))
    assert again == run_on
    restored = s.deserialize(blob)
    s.set_state(restored)
    s.t = 10.0
    third = []
    for k in range(10, 20):
        s.step(indentation=d(k))
        third.append((outputs(s), s.get_int("substeps_step")))
    assert third == run_on
    assert (max(n for _, n in run_on) > 1) == (accuracy > 0), run_on
    s.free_state(state)
    s.free_state(restored)
    # Reset: back to the start; the same inputs give the same first outputs.
    s.restart(wear_coefficient=1e-9, accuracy=accuracy)
    assert s.get("normal_force")[0] == 0.0
    s.close()


def test_per_node_fields_agree_with_the_scalars(fmi):
    """pressure, wear_gap and status (FMI 3.0 arrays, FMI 2.0 scalars) against the
    resultants: the largest pressure is max_pressure, and stick/slip nodes are exactly
    those with pressure."""
    s = Slave(fmu_path("fretting", fmi), wear_coefficient=1e-9)
    s.step(indentation=7e-5)
    if fmi == 3:
        p, w, st, xyz = s.array("pressure"), s.array("wear_gap"), s.array("status"), s.array("node_position")
        assert len(xyz) == 3 * 121 and xyz[3 * 120:] == [0.1, 0.1, 0.0]
    else:
        p = s.get(*[f"pressure[{i}]" for i in range(1, 122)])
        w = s.get(*[f"wear_gap[{i}]" for i in range(1, 122)])
        st = [s.fmu.getInteger([s.vr[f"status[{i}]"]])[0] for i in range(1, 122)]
    assert max(p) == s.get("max_pressure")[0]
    assert max(w) == s.get("max_wear")[0]
    assert all((x > 0) == (c in (1, 2)) for x, c in zip(p, st))
    assert st[0] in (1, 2) and st[-1] == 0
    s.close()


def test_shifting_a_held_input_table_refuses_what_it_cannot_shift():
    """The helper names the problem: no time column, a step that is not positive,
    times that go back."""
    ok = np.array([(0.0, 1.0), (1.0, 2.0)], dtype=[("time", float), ("indentation", float)])
    for bad, word in (
        (np.array([(1.0, 0.0)], dtype=[("indentation", float), ("time", float)]), "'time'"),
        (ok, "step = 0"),
        (np.array([(1.0, 1.0), (0.0, 2.0)], dtype=[("time", float), ("indentation", float)]), "decrease"),
    ):
        with pytest.raises(ValueError, match=word):
            shift_for_held_inputs(bad, 0.0 if word == "step = 0" else 1.0)


def test_node_weights_turn_the_pressures_into_the_normal_force(fmi):
    """node_weight (constant: an FMI 3.0 array, FMI 2.0 scalars with their start values)
    times pressure, summed over the nodes, is normal_force: the same P_n each way, so to
    round-off of 121 products (1e-12 relative); the weights sum to the patch's area
    (0.1 m x 0.1 m of the quarter) to 1e-12."""
    s = Slave(fmu_path("fretting", fmi), wear_coefficient=1e-9)
    s.step(indentation=7e-5)
    names = [f"{n}[{i}]" for n in ("pressure", "node_weight") for i in range(1, 122)]
    values = s.get(*names)
    p, w = values[:121], values[121:]
    if fmi == 2:
        starts = {v.name: float(v.start) for v in s.md.modelVariables if v.name.startswith("node_weight")}
        assert [starts[f"node_weight[{i}]"] for i in range(1, 122)] == w
    force = sum(a * b for a, b in zip(p, w))
    assert abs(force - s.get("normal_force")[0]) <= 1e-12 * force, (force, s.get("normal_force"))
    assert abs(sum(w) - 0.01) <= 1e-12 * 0.01, sum(w)
    s.close()


def test_inputs_and_their_answers_carry_the_programs_scale_as_nominal(fmi):
    """`nominal` (what a master scales a variable by; 1 when absent, 1e5 times the
    stroke) of the half sphere's inputs is the largest value its packaged program gives
    them: the 70 um indentation and the 5 um stroke, also on the foundation positions
    that follow them; quantities the program does not set (the prescribed forces of a
    position-driven scene, the areas) have none."""
    md = read_model_description(fmu_path("fretting_sphere_half", fmi))
    nominal = {v.name: v.nominal for v in md.modelVariables}
    for name, value in (("indentation", 7e-5), ("foundation_d_n", 7e-5), ("tangential_t", 5e-6), ("foundation_d_t", 5e-6)):
        assert nominal[name] is not None and float(nominal[name]) == value, (name, nominal[name])
    for name in ("prescribed_normal_force", "tangential_o", "contact_area", "mu"):
        assert nominal[name] is None, (name, nominal[name])


def test_drives_and_statuses_are_enumerations(capfd, fmi):
    """control_n/t/o take the items of Drive (0 position, 1 force), status those of
    ContactStatus (0 open, 1 stick, 2 slip), declared in the model description's
    TypeDefinitions; FMI 3.0 reads and writes them as Int64 (Int32 refuses them), an
    item outside the type is refused by name."""
    path = fmu_path("fretting_sphere_half", fmi)
    md = read_model_description(path)
    types = {t.name: {i.name: int(i.value) for i in t.items} for t in md.typeDefinitions}
    assert types == {"Drive": {"position": 0, "force": 1}, "ContactStatus": {"open": 0, "stick": 1, "slip": 2}}, types
    declared = {v.name: v.declaredType.name for v in md.modelVariables if v.declaredType is not None}
    assert all(declared[f"control_{d}"] == "Drive" for d in "nto"), declared
    assert declared.get("status", declared.get("status[1]")) == "ContactStatus", declared
    s = Slave(path, control_n=1)
    assert s.get_int("control_n") == 1
    if fmi == 3:
        with pytest.raises(FMICallException):
            s.fmu.getInt32([s.vr["control_n"]])
    s.close()
    with pytest.raises(FMICallException):
        Slave(path, control_t=2)
    out = capfd.readouterr().out
    assert "control_t = 2 must be 0 (position) or 1 (force)" in out, out
    assert fmi == 2 or "control_n (value reference" in out and "is of type Enumeration, not Int32" in out, out


def test_the_global_resultant_is_the_frame_resultants_turned(fmi):
    """force_x/y/z sum each node's P_n n + P_t t + P_o o. The half sphere's frames are
    n = +z (towards the foundation), t = +x, o = +y, so under indentation and a
    tangential slide they are tangential_force_t, tangential_force_o and normal_force
    to round-off (1e-12 of the normal force), with a non-zero x component."""
    s = Slave(fmu_path("fretting_sphere_half", fmi))
    s.step(indentation=7e-5)
    s.step(indentation=7e-5, tangential_t=3e-6)
    fx, fy, fz, ft, fo, fn = s.get("force_x", "force_y", "force_z", "tangential_force_t", "tangential_force_o", "normal_force")
    assert abs(ft) > 1e-3 * fn
    for a, b in ((fx, ft), (fy, fo), (fz, fn)):
        assert abs(a - b) <= 1e-12 * fn, (a, b)
    s.close()


def test_documentation_inside_the_fmu_lists_every_variable(fmi):
    """documentation/index.html is in the archive, written from the variable table: every
    variable's name and unit, the input timing and the sign conventions; and the icon,
    a PNG of at least 100 x 100 pixels (FMI 2.0: model.png; FMI 3.0:
    terminalsAndIcons/icon.png)."""
    import struct
    import zipfile

    for name in ("fretting", "fretting_sphere_half", "fretting_block"):
        path = fmu_path(name, fmi)
        icon = zipfile.ZipFile(path).read("model.png" if fmi == 2 else "terminalsAndIcons/icon.png")
        assert icon[:8] == b"\x89PNG\r\n\x1a\n" and min(struct.unpack(">II", icon[16:24])) >= 100
        html = zipfile.ZipFile(path).read("documentation/index.html").decode()
        md = read_model_description(path)
        listed = {m.group(1) for m in re.finditer(r"<tr><td><code>([^<]+)</code>", html)}
        names = {re.sub(r"\[\d+\]$", "", v.name) for v in md.modelVariables}
        assert names == listed, names ^ listed
        assert "Input timing" in html and "Sign conventions" in html and "node_weight" in html
        if name == "fretting_sphere_half":
            assert "nominal 7e-5" in html, "the page shows the nominals"


def test_bad_parameters_and_inputs_are_rejected_with_a_message(capfd, fmi):
    path = fmu_path("fretting", fmi)
    md = read_model_description(path)
    vr = refs(md)
    tmp = tempfile.mkdtemp()
    from fmpy import extract

    extract(path, tmp)
    if fmi == 3:
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier="fretting", instanceName="bad")
        fmu.instantiate(loggingOn=True)
        fmu.enterInitializationMode(startTime=0.0)
        real, integer = fmu.setFloat64, fmu.setInt32
    else:
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=tmp, modelIdentifier="fretting", instanceName="bad")
        fmu.instantiate(loggingOn=True)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        real, integer = fmu.setReal, fmu.setInteger
    with pytest.raises(FMICallException):
        real([vr["mu"]], [-0.1])
    with pytest.raises(FMICallException):
        fmu.setString([vr["scene"]], ["no_such_scene.toml"])
    with pytest.raises(FMICallException):
        real([vr["indentation"]], [float("nan")])
    with pytest.raises(FMICallException):
        integer([vr["increments_per_step"]], [0])
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)  # before initialisation ends
    fmu.exitInitializationMode()
    real([vr["indentation"]], [1e-5])
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1.0)
    with pytest.raises(FMICallException):
        fmu.doStep(currentCommunicationPoint=5.0, communicationStepSize=1.0)  # not where the FMU is
    words = ["mu = -0.1 must be >= 0", "no_such_scene.toml", "indentation = NaN", "increments_per_step = 0", "not allowed in state", "the FMU is at t = 1"]
    if fmi == 3:
        # Arrays take as many values as they have elements; the other interfaces refuse.
        with pytest.raises(FMICallException):
            fmu.getFloat64([vr["pressure"]], nValues=1)
        with pytest.raises(FMICallException):
            fmu.enterEventMode()
        words += ["the 1 value references hold 121 values", "no event mode"]
    fmu.terminate()
    fmu.freeInstance()
    out = capfd.readouterr().out
    for word in words:
        assert word in out, (word, out)
    # A wrong GUID (instantiation token) is refused at instantiation.
    cls = FMU3Slave if fmi == 3 else FMU2Slave
    fmu = cls(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=tmp, modelIdentifier="fretting", instanceName="guid")
    with pytest.raises(Exception):
        fmu.instantiate(loggingOn=True)
    assert "does not match" in capfd.readouterr().out
    shutil.rmtree(tmp, ignore_errors=True)


def test_failed_step_is_discarded_and_keeps_the_last_good_state(capfd, fmi):
    """An unreachable tolerance (1e-300 relative) makes Newton hit its iteration limit."""
    s = Slave(fmu_path("fretting", fmi))
    s.step(indentation=3e-5)
    good = outputs(s)
    s.set("tolerance", 1e-300)
    s.set("indentation", 7e-5)
    status, terminate, last = s.failed_step(1.0, 1.0)
    assert status == 2  # Discard
    assert terminate and last == 1.0
    assert outputs(s) == good
    assert "[iteration_limit]" in capfd.readouterr().out
    s.set("tolerance", 1e-10)
    s.step(indentation=7e-5)  # retried from the last good state
    assert s.get("normal_force")[0] > good[0]
    s.close()


def test_max_cuts_at_its_bound_discards_a_failing_step_in_bounded_time(capfd, fmi):
    """max_cuts at the most the model description allows (its max, 20) with a step that
    fails at every halving: Discard, the last good state kept, no crash, within seconds
    (the halvings are a stack, not recursion: 6000 cuts ended a master with SIGSEGV);
    one more than the max is refused by name."""
    import time

    md = read_model_description(fmu_path("fretting", fmi))
    cuts = next(v for v in md.modelVariables if v.name == "max_cuts")
    assert (int(cuts.min), int(cuts.max)) == (0, 20)
    s = Slave(fmu_path("fretting", fmi))
    s.step(indentation=3e-5)
    good = outputs(s)
    s.set("max_cuts", int(cuts.max))
    s.set("tolerance", 1e-300)
    s.set("indentation", 7e-5)
    t0 = time.monotonic()
    status, _, _ = s.failed_step(1.0, 1.0)
    assert status == 2 and time.monotonic() - t0 < 30 and outputs(s) == good
    assert "[iteration_limit]" in capfd.readouterr().out
    with pytest.raises(FMICallException):
        s.set("max_cuts", int(cuts.max) + 1)
    assert "max_cuts" in capfd.readouterr().out
    s.close()


def test_contact_at_the_patch_edge_is_an_output_and_a_warning(capfd, fmi):
    """The paper's first punch (R = 100 m, 0.1 m patch): 0.05 mm of indentation gives a
    Hertz contact radius of 0.071 m, inside the patch; 0.2 mm one of 0.14 m, beyond it,
    so the 21 nodes of the sides x = 0.1 m and y = 0.1 m are in contact."""
    s = Slave(fmu_path("fretting", fmi))
    s.step(indentation=5e-5)
    assert s.get_int("edge_contact_nodes") == 0
    s.step(indentation=2e-4)
    assert s.get_int("edge_contact_nodes") == 21
    assert "nodes of the contact patch's edge are in contact" in capfd.readouterr().out
    s.close()


def test_a_step_that_fails_although_cut_ends_simulate_fmu(capfd, fmi):
    """fmpy (FMI 2.0) retries a discarded step until fmi2Terminated says stop: with an
    unreachable tolerance every step fails (after max_cuts = 4 halvings), and
    simulate_fmu must end at t = 0 with the reason logged instead of retrying forever
    (an alarm guards it). With FMI 3.0 fmpy raises on the discarded step (the FMU also
    sets terminateSimulation): the run ends with the reason too."""
    import signal

    def hang(*_):
        raise TimeoutError("simulate_fmu did not stop after a failed step")

    old = signal.signal(signal.SIGALRM, hang)
    signal.alarm(120)
    run = lambda: simulate_fmu(fmu_path("fretting", fmi), start_values={"tolerance": 1e-300}, input=np.array([(0.0, 3e-5)], dtype=[("time", float), ("indentation", float)]),
                               output=["normal_force"], output_interval=1.0, stop_time=5.0, logger=None, debug_logging=False)
    try:
        if fmi == 3:
            with pytest.raises(FMICallException) as e:
                run()
            assert e.value.status == 2
        else:
            res = run()
            assert res["time"][-1] == 0.0, res
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    assert "[iteration_limit]" in capfd.readouterr().out


def test_parameters_round_trip_and_steps_are_checked(capfd, fmi):
    """tolerance back to 0 restores the scene's test; h = 0, a step past the stop time
    and a step after a refused (NaN) input are refused with a message."""
    ref = Slave(fmu_path("fretting", fmi))
    ref.step(indentation=3e-5)
    want = ref.get("normal_force")[0]
    ref.close()
    s = Slave(fmu_path("fretting", fmi), stop=2.0)
    s.set("tolerance", 1e-300)
    s.set("indentation", 3e-5)
    _, terminate, _ = s.failed_step(0.0, 1.0)
    assert terminate  # failed although cut
    s.set("tolerance", 0.0)
    s.step(indentation=3e-5)
    if fmi == 2:
        assert not s.fmu.getBooleanStatus(3)
    else:
        assert s.flags[1] is False
    assert abs(s.get("normal_force")[0] - want) <= 1e-10 * want
    assert s.get_int("max_cuts") == 4
    for h, word in ((0.0, "h > 0"), (1.5, "past the stop time 2")):
        with pytest.raises(FMICallException):
            s.do_step(1.0, h)
        assert word in capfd.readouterr().out, word
    with pytest.raises(FMICallException):
        s.set("indentation", float("nan"))
    with pytest.raises(FMICallException):
        s.do_step(1.0, 1.0)
    assert "input indentation was refused (not finite) and not set since" in capfd.readouterr().out
    s.step(indentation=4e-5)
    assert s.get("normal_force")[0] > want
    s.close()


def test_quarter_model_refuses_tangential_inputs_across_its_planes(capfd, fmi):
    """The punch is a quarter (symmetry planes x = 0 and y = 0): no tangential motion is
    symmetric about both, so tangential inputs other than 0 are refused; the half
    sphere (plane y = 0) takes tangential_t (along x) but not tangential_o."""
    s = Slave(fmu_path("fretting", fmi))
    with pytest.raises(FMICallException):
        s.set("tangential_t", 1e-6)
    assert "[tangential_t]" in capfd.readouterr().out
    s.set("tangential_t", 0.0)
    s.close()
    h = Slave(fmu_path("fretting_sphere_half", fmi))
    h.set("tangential_t", 1e-6)
    with pytest.raises(FMICallException):
        h.set("tangential_o", 1e-6)
    assert "[tangential_o]" in capfd.readouterr().out
    h.close()


def test_variable_communication_steps_as_a_master_would(fmi):
    """Steps of 0.5, 1 and 2.5 s with 2 increments each; time and force advance."""
    s = Slave(fmu_path("fretting_block", fmi), increments_per_step=2)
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
    if fmi == 3:  # FMI 3.0 exposes the independent variable; FMI 2.0 has none to read
        assert s.get("time")[0] == 5.5
    assert s.get_int("newton_iterations") > 0
    s.close()


def test_wear_per_step_adds_up_and_reports_its_time_error(fmi):
    """The communication step's worn volume, its contact-entry part and the paper's
    rule's excess over the trapezoidal rule: the steps' volumes add up to worn_volume
    (1e-12: sums of the same numbers in another order); from an all-open start the
    first increment's wear is all contact entry and the paper's rule (the end's P_n)
    wears twice the trapezoidal mean of 0 and P_n, so its excess is half (1e-12); later
    steps' parts lie between 0 and their volume; four increments per step against one:
    the excess's share of the worn volume shrinks (measured 0.286 -> 0.228: the
    first step's jump to 0.65 of the largest indentation and the contact's entries and exits
    keep it from halving twice)."""
    d = lambda k: 7e-5 * (0.5 + 0.5 * math.sin(0.3 * k))
    shares = {}
    for n in (1, 4):
        s = Slave(fmu_path("fretting", fmi), wear_coefficient=1e-9, increments_per_step=n)
        worn, excess = 0.0, 0.0
        for k in range(1, 21):
            s.step(indentation=d(k))
            step, entry, rule = s.get("worn_volume_step", "entry_worn_volume_step", "wear_rule_excess_step")
            worn, excess = worn + step, excess + rule
            assert 0.0 <= entry <= step, (n, k, entry, step)
            if k == 1 and n == 1:
                assert step > 0.0 and entry == step and abs(rule - 0.5 * step) <= 1e-12 * step, (step, entry, rule)
        total = s.get("worn_volume")[0]
        assert total > 0.0 and abs(worn - total) <= 1e-12 * total, (n, worn, total)
        shares[n] = excess / total
        s.close()
    assert 0.0 < shares[4] < 0.9 * shares[1], shares


def test_binary_exports_only_the_fmi_interface():
    """The packaged binary (the same in both FMUs) carries the 34 functions of FMI 2.0
    and the 75 of FMI 3.0, and nothing of the C ABI (the library's `capi` feature is
    off in the FMU crate)."""
    from fmpy import extract

    binaries = []
    for fmi, folder in ((2, "linux64"), (3, "x86_64-linux")):
        d = tempfile.mkdtemp()
        extract(fmu_path("fretting", fmi), d)
        so = os.path.join(d, "binaries", folder, "fretting.so")
        binaries.append(open(so, "rb").read())
        out = subprocess.run(["nm", "-D", "--defined-only", so], check=True, capture_output=True, text=True).stdout
        names = [line.split()[-1] for line in out.splitlines() if " T " in line]
        assert len([n for n in names if n.startswith("fmi2")]) == 34, names
        assert len([n for n in names if n.startswith("fmi3")]) == 75, names
        assert [n for n in names if not n.startswith(("fmi2", "fmi3"))] == [], names
        # Stripped: no symbol table beyond the dynamic one.
        assert subprocess.run(["nm", so], capture_output=True, text=True).stdout.strip() == ""
    assert binaries[0] == binaries[1]


def test_binaries_need_no_glibc_above_the_baseline():
    """Every FMU's binary links against glibc 2.17 at most (.ci/glibc-baseline reads
    the symbol versions the binary requires)."""
    fmus = [fmu_path(n, v) for n in ("fretting", "fretting_sphere_half", "fretting_block") for v in (2, 3)]
    r = subprocess.run(["bash", os.path.join(ROOT, ".ci", "glibc-baseline"), *fmus], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.count("ok:") == 6, r.stdout


def test_force_control_holds_the_resultants_and_solves_the_foundation(capfd, fmi):
    """Force control per direction (control_n/t/o = 1, inputs prescribed_*): the half
    sphere held by the normal force that 0.07 mm of indentation gives sits at 0.07 mm
    (to 1e-8: the balance row and the displacement-driven run meet within Newton's
    termination bound) with the same pressure; during a tangential displacement cycle
    the normal force stays at its prescribed value to 1e-9 while the foundation's
    normal position moves (nu = 0.3 couples normal and tangential tractions). Then a
    force-controlled tangential cycle below mu P: the friction force answers the
    prescribed one (opposite sign) to 1e-9 and the solved tangential position traces a
    loop that encloses positive work (the fretting loop an experimenter records)."""
    half = fmu_path("fretting_sphere_half", fmi)
    ref = Slave(half)
    ref.step(indentation=7e-5)
    p0, pmax0 = ref.get("normal_force", "max_pressure")
    ref.close()
    s = Slave(half, control_n=1)
    s.step(prescribed_normal_force=p0)
    d_n, p, pmax = s.get("foundation_d_n", "normal_force", "max_pressure")
    assert abs(d_n - 7e-5) <= 1e-8 * 7e-5, d_n
    assert abs(p - p0) <= 1e-9 * p0 and abs(pmax - pmax0) <= 1e-8 * pmax0
    normal_positions = []
    for x in (2e-6, 5e-6, 0.0, -5e-6, 0.0):
        s.step(prescribed_normal_force=p0, tangential_t=x)
        assert abs(s.get("normal_force")[0] - p0) <= 1e-9 * p0
        normal_positions.append(s.get("foundation_d_n")[0])
    assert max(normal_positions) - min(normal_positions) > 1e-10, normal_positions
    # Setting the drive that is not in use, or the control after the start, is refused.
    with pytest.raises(FMICallException):
        s.set("indentation", 1e-5)
    with pytest.raises(FMICallException):
        s.set("control_t", 1)
    assert "direction n is force-controlled (control_n = 1)" in capfd.readouterr().out
    s.close()
    with pytest.raises(FMICallException):
        Slave(half, prescribed_normal_force=1.0)
    assert "set control_n = 1 before the first step" in capfd.readouterr().out
    # Tangential force control at constant P: Q up to 0.6 mu P and back.
    q_max = 0.6 * 0.3 * p0
    s = Slave(half, control_n=1, control_t=1)
    s.step(prescribed_normal_force=p0)
    qs = [q_max * f for f in (0.25, 0.5, 0.75, 1.0, 0.5, 0.0, -0.5, -1.0, -0.5, 0.0, 0.5, 1.0)]
    loop = []
    for q in qs:
        s.step(prescribed_normal_force=p0, prescribed_tangential_force_t=q)
        f_t, d_t = s.get("tangential_force_t", "foundation_d_t")
        assert abs(f_t + q) <= 1e-9 * p0, (q, f_t)
        loop.append((q, d_t))
    s.close()
    # Unloading from +Q to -Q and reloading to +Q (steps 4..12): the work done on the
    # foundation over the closed cycle is the energy dissipated, > 0.
    cycle = loop[3:]
    work = sum(0.5 * (cycle[i][0] + cycle[i - 1][0]) * (cycle[i][1] - cycle[i - 1][1]) for i in range(1, len(cycle)))
    assert work > 0, loop
    # The loop is open: at Q = 0 unloading and reloading sit at different positions.
    assert abs(loop[5][1] - loop[9][1]) > 0, loop


# The worn volume of Fig. 3 after 20 cycles on the paper's mesh, converged in time
# (capi-tests/fig3_host.c: one increment per host step at 320, 640, 1280 steps per
# cycle, first order, extrapolated; within 2e-4).
FIG3_REFERENCE = 1.5305e-8


def fig3_triangle(k, steps=20):
    """Fig. 3's indentation at host step k of a cycle of `steps`: to 0.07 mm and back."""
    half = steps // 2
    k = k % steps
    return 7e-5 * (k if k <= half else steps - k) / half


def test_fig3_with_20_steps_per_cycle_is_converged_in_time(tmp_path):
    """The Fig. 3 FMU (the main job's scene) stepped by fmpy as a master samples it, 20
    communication steps per cycle for 20 cycles, at accuracy 1e-2: within 2 % of the
    time-converged worn volume, and within twice the accuracy of the fretting program
    on the same 20 cycles (10 increments per ramp, adaptive stepping); the steps were
    sub-divided (more than one sub-increment per step) and report an estimate. Measured
    (2026-12-24): the FMU -1.16 %, the program -1.07 % (capi-tests/fig3_host.c, the C
    ABI, takes the same sub-increments as the FMU)."""
    s = Slave(fmu_path("fretting_fig3", 2), accuracy=1e-2)
    substeps, estimate = 0, 0.0
    for k in range(1, 20 * 20 + 1):
        s.step(1.0 / 20, indentation=fig3_triangle(k))
        substeps += s.get_int("substeps_step")
        estimate += s.get("worn_volume_error_step")[0]
    worn = s.get("worn_volume")[0]
    s.close()
    assert abs(worn / FIG3_REFERENCE - 1) <= 0.02, worn
    assert substeps > 400 and 0 < estimate < 0.02 * worn, (substeps, estimate)
    text = open(os.path.join(ROOT, "examples", "scenes", "fig3_wear_cycles.toml")).read()
    text = text.replace("repeat = 500", "repeat = 20").replace('stepping = "fixed"', "").replace("jump = 2e-2", "")
    text = text.replace("increments = 25", "increments = 10").replace("every = 50", "every = 10")
    scene = tmp_path / "fig3_20.toml"
    scene.write_text(text)
    program = float(library_history(str(scene), str(tmp_path))[-1]["worn_volume_m3"])
    print(f"Fig. 3, 20 cycles of 20 steps: FMU {worn:.5e} m^3 ({100 * (worn / FIG3_REFERENCE - 1):+.2f} %), "
          f"{substeps / 400:.2f} sub-increments per step; the program {program:.5e} ({100 * (program / FIG3_REFERENCE - 1):+.2f} %)")
    assert abs(worn / program - 1) <= 2e-2, (worn, program)


def test_the_accuracy_parameter_is_honoured_on_a_small_model(fmi):
    """The sphere-on-block FMU with wear (mu = 0.4, k = 2e-9 1/Pa): indented in 3 steps,
    then 3 cycles of tangential motion 0 -> 10 um -> -10 um -> 0 in 3 steps per quarter.
    At accuracies 0.1, 0.05, 0.025 (one increment per step) the worn volume's error
    against fixed steps of 16 and 64 increments per step, extrapolated (first order), is
    at most twice the accuracy (the factor of tests/time_accuracy.rs), and far below the
    error of one backward-Euler step per communication step. Halving the accuracy does
    not halve the error (the floor of tests/time_accuracy.rs: events the step doubling
    does not resolve), so that is not asserted."""
    def worn(accuracy, n):
        s = Slave(fmu_path("fretting_sphere_half", fmi), mu=0.4, wear_coefficient=2e-9, accuracy=accuracy, increments_per_step=n)
        for k in range(1, 4):
            s.step(indentation=7e-5 * k / 3)
        path = [0.0, 1e-5, 0.0, -1e-5, 0.0]
        for _ in range(3):
            for q in range(4):
                for k in range(1, 4):
                    s.step(indentation=7e-5, tangential_t=path[q] + (path[q + 1] - path[q]) * k / 3)
        v = s.get("worn_volume")[0]
        s.close()
        return v
    v16, v64 = worn(0.0, 16), worn(0.0, 64)
    reference = v64 + (v64 - v16) / 3
    fixed = abs(worn(0.0, 1) / reference - 1)
    errors = {a: abs(worn(a, 1) / reference - 1) for a in (0.1, 0.05, 0.025)}
    print(f"reference {reference:.6e} m^3; one step per step {100 * fixed:.2f} %; adaptive", {a: f"{100 * e:.3f} %" for a, e in errors.items()})
    for a, e in errors.items():
        assert e <= 2 * a and e < fixed, (a, e, fixed)


def test_directional_derivatives_are_the_steps_tangent(fmi):
    """The sphere on the block (mu = 0.3), indented to 50 um, then slid 2 um along t in
    one step (partial slip): the directional derivatives of the normal and tangential
    force along the indentation and the slide are those of the last step's map, which a
    master computes on its own by restoring the FMU state before the step and stepping
    to the inputs moved by +-0.1 % of their size (central differences): they agree
    within 1e-6 of each force's largest derivative (measured 6e-8: the central
    differences' own error; the stiffnesses are 1.9e10 and 1.1e10 N/m). The
    derivative leaves the state as it was: the run goes on to the same outputs as one
    that never asked. Before the first step there is no step to differentiate."""
    names = ["normal_force", "tangential_force_t"]
    knowns = {"indentation": 5e-5, "tangential_t": 2e-6}
    def derivative(s, known):
        return s.fmu.getDirectionalDerivative([s.vr[n] for n in names], [s.vr[known]], [1.0])
    s = Slave(fmu_path("fretting_sphere_half", fmi), mu=0.3)
    with pytest.raises(FMICallException):
        derivative(s, "indentation")
    s.step(indentation=5e-5)
    before = s.get_state()
    s.step(**knowns)
    after = s.get(*names)
    tangent = {k: derivative(s, k) for k in knowns}
    assert s.get(*names) == after
    central = {}
    for k, v in knowns.items():
        ys = []
        for sign in (1, -1):
            s.set_state(before)
            s.t = 1.0
            s.step(**dict(knowns, **{k: v * (1 + sign * 1e-3)}))
            ys.append(s.get(*names))
        central[k] = [(a - b) / (2e-3 * v) for a, b in zip(*ys)]
    s.set_state(before)
    s.t = 1.0
    s.step(**knowns)
    print({k: (tangent[k], central[k]) for k in knowns})
    scale = {n: max(abs(tangent[k][i]) for k in knowns) for i, n in enumerate(names)}
    for k in knowns:
        for i, n in enumerate(names):
            assert abs(tangent[k][i] - central[k][i]) <= 1e-6 * scale[n], (k, n, tangent[k][i], central[k][i])
    assert tangent["indentation"][0] > 0 and tangent["tangential_t"][1] < 0
    # The state after the derivatives is the step's: the same next step, bit for bit.
    s.step(indentation=5e-5, tangential_t=3e-6)
    asked = s.get(*names)
    t = Slave(fmu_path("fretting_sphere_half", fmi), mu=0.3)
    t.step(indentation=5e-5)
    t.step(**knowns)
    t.step(indentation=5e-5, tangential_t=3e-6)
    assert t.get(*names) == asked
    s.free_state(before)
    s.close()
    t.close()


def test_variable_dependencies_are_the_model_descriptions():
    """FMI 3.0's fmi3GetNumberOfVariableDependencies and fmi3GetVariableDependencies
    (called through ctypes: fmpy 0.3.32's wrapper passes the type c_size_t by
    reference) give what ModelStructure declares: the normal force depends on every
    input, fmi3Dependent (5), on each whole; the node weights on none."""
    s = Slave(fmu_path("fretting", 3))
    inputs = sorted(v.valueReference for v in s.md.modelVariables if v.causality == "input")
    declared = {u.variable.name: sorted(d.valueReference for d in u.dependencies) for u in s.md.outputs}
    for name, expected in [("normal_force", inputs), ("node_weight", [])]:
        vr = s.vr[name]
        n = ctypes.c_size_t()
        s.fmu.fmi3GetNumberOfVariableDependencies(s.fmu.component, vr, ctypes.byref(n))
        assert n.value == len(expected) == len(declared[name]), name
        if not expected:
            continue
        k = n.value
        arrays = [(ctypes.c_size_t * k)(), (ctypes.c_uint32 * k)(), (ctypes.c_size_t * k)(), (ctypes.c_int * k)()]
        s.fmu.fmi3GetVariableDependencies(s.fmu.component, vr, *arrays, k)
        assert sorted(arrays[1]) == expected == declared[name]
        assert list(arrays[0]) == [0] * k and list(arrays[2]) == [0] * k and list(arrays[3]) == [5] * k
    s.close()


def test_directional_derivatives_under_force_control_are_the_inverse(fmi):
    """The half sphere indented in one step to 50 um (mu = 0.3), once by position and
    once by the normal force that gives (control_n = 1): the two steps solve the same
    map from the same start, so d(foundation_d_n)/d(prescribed_normal_force) under force
    control is the inverse of d(normal_force)/d(indentation) under position control
    (measured 3e-10; asserted 1e-6, the derivatives' difference error)."""
    half = fmu_path("fretting_sphere_half", fmi)
    ref = Slave(half, mu=0.3)
    ref.step(indentation=5e-5)
    p0 = ref.get("normal_force")[0]
    stiffness = ref.fmu.getDirectionalDerivative([ref.vr["normal_force"]], [ref.vr["indentation"]], [1.0])[0]
    ref.close()
    s = Slave(half, mu=0.3, control_n=1)
    s.step(prescribed_normal_force=p0)
    compliance = s.fmu.getDirectionalDerivative([s.vr["foundation_d_n"]], [s.vr["prescribed_normal_force"]], [1.0])[0]
    s.close()
    print(f"stiffness {stiffness:.6e} N/m, compliance {compliance:.6e} m/N, product - 1 = {stiffness * compliance - 1:.2e}")
    assert abs(stiffness * compliance - 1) <= 1e-6


def test_the_stresses_below_the_surface_are_hertz_stresses(fmi):
    """A scene with [output.stresses] (fmu/tests/scenes/hertz_stresses.toml: a frictionless
    sphere on a 24 x 24 quarter half-space grid, 20 nodes per contact radius) gives the
    box's largest von Mises, shear and principal stresses and where they are. Against
    Hertz at the FMU's own normal force (Johnson eqs. 3.45 and 3.44, nu = 0.3): the largest
    shear 0.31 p0 at 0.48 a on the axis and von Mises' 0.62 p0 there (within 0.005 and
    0.01 p0: Johnson's figures are rounded to two digits; the library's unit test has
    the discrete error at 1e-4 p0), the largest tension the radial stress (1 - 2 nu) p0 / 3
    at the surface just outside the contact's edge (within 3 % of it: the box's points
    are nodes, h = 0.05 a, and the stress falls as a^2 / r^2 outside). A state restored
    gives its own stresses again (computed once per state), and an unloaded body none."""
    s = Slave(fmu_path("fretting_hertz_stresses", fmi))
    try:
        assert s.get("subsurface_von_mises_max") == [0.0]
        s.step(indentation=7e-5)
        loaded = s.get_state()
        p = 4 * s.get("normal_force")[0]
        e_star = 210e9 / (1 - 0.3**2)
        a = (3 * p * 100.0 / (4 * e_star)) ** (1 / 3)
        p0 = 3 * p / (2 * math.pi * a * a)
        names = ["subsurface_%s_max" % k for k in ("von_mises", "shear", "principal")]
        at = lambda name: s.get(*("%s_point[%d]" % (name, i) for i in (1, 2, 3)))
        vm, tau, sigma1 = s.get(*names)
        print(f"a = {a:.4f} m, p0 = {p0:.4e} Pa: von Mises {vm / p0:.4f} p0 at {at(names[0])}, "
              f"shear {tau / p0:.4f} p0 at {at(names[1])}, tension {sigma1 / p0:.4f} p0 at {at(names[2])}")
        x, y, depth = at(names[1])
        assert abs(tau / p0 - 0.31) <= 5e-3 and x == 0 and y == 0 and abs(depth / a - 0.48) <= 0.03
        assert abs(vm / p0 - 0.62) <= 1e-2 and at(names[0]) == [x, y, depth]
        x, y, depth = at(names[2])
        assert depth == 0 and a < math.hypot(x, y) <= a + 0.1 / 24
        edge = (1 - 2 * 0.3) / 3 * p0 * (a / math.hypot(x, y)) ** 2
        assert abs(sigma1 / edge - 1) <= 0.03, (sigma1, edge)
        s.step(indentation=3e-5)
        assert s.get(names[1])[0] < 0.7 * tau
        s.set_state(loaded)
        assert s.get(*names) == [vm, tau, sigma1]
        s.free_state(loaded)
    finally:
        s.close()
