"""The step API for a host's own K (`fretting.Solver`), over the library's `host::Host`
as the C ABI's `fretting_create` and `fretting_step` are.

The reference: the program's run of the same scene. Its history records the
foundation's position and the time at every increment; a host that steps the scene's
body (exported as K and arrays, `fretting.export_model`) through those positions with
the same solver settings solves the same sequence of problems by the same code. Only
K's factorisation differs (the scene's splits the punch's mirror-symmetric K into two
blocks, a host's K is ordered whole), so the answers agree to Newton's tolerance: the
test sets it to 1e-12 of |P| and asks 1e-9.
"""
import os
import re

import numpy as np
import pytest

import fretting

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCENES = os.path.join(ROOT, "examples", "scenes")
PUNCH = os.path.join(SCENES, "fig3_wear_cycles.toml")


def short_punch():
    """The Fig. 3 punch (the paper's penalty), 2 cycles of 4 + 4 fixed increments, Newton
    alone (no chord steps from the cycle before, which a host's steps lack) to 1e-12."""
    scene = fretting.load_scene(PUNCH)
    scene["solver"].pop("jump")
    scene["solver"]["chord-steps"] = False
    scene["solver"]["tolerance"] = {"relative": 1e-12}
    scene["program"] = [{"kind": "cycles", "repeat": 2, "ramps": [
        {"increments": 4, "indentation": 7e-5}, {"increments": 4, "indentation": 0.0}]}]
    scene["output"] = {"every": 1}
    return scene


@pytest.fixture(scope="module")
def punch():
    scene = short_punch()
    model = fretting.export_model(scene, base=SCENES)
    history = fretting.run(scene, base=SCENES).history
    return scene, model, history


def host_solver(scene, model):
    c = scene["contact"]
    return fretting.Solver.from_stiffness(**model, mu=c["mu"], wear=c["wear"], solver=scene["solver"])


def test_a_hosts_K_steps_as_the_program_does(punch):
    scene, model, history = punch
    K = model["K"]
    assert K.shape[0] == K.shape[1] and abs(K - K.T).max() == 0.0
    assert model["contact_dofs"].shape == (121, 3) and model["frames"].shape == (121, 3, 3)
    assert model["weights"].sum() == pytest.approx(0.01, rel=1e-14)
    s = host_solver(scene, model)
    t = 0.0
    for row in history.itertuples():
        s.set_foundation(row.d_n_m, row.d_t_m, row.d_o_m)
        s.step(row.time_s - t)
        t = row.time_s
        info = s.info
        assert info["force"][0] == pytest.approx(row.normal_force_N, rel=1e-9), row.increment
        assert info["worn_volume"] == pytest.approx(row.worn_volume_m3, rel=1e-9, abs=1e-24), row.increment
        assert info["max_pressure"] == pytest.approx(row.max_pressure_Pa, rel=1e-9), row.increment
    assert info["worn_volume"] > 0.0
    state = s.state()
    assert state["p"].shape == (121, 3) and state["status"].shape == (121,)
    assert state["p"][:, 0].sum() == pytest.approx(info["force"][0], rel=1e-12)
    np.testing.assert_array_equal(state["pressure"], state["p"][:, 0] / model["weights"])
    # The punch's frames are (n, t, o) = (z, x, y): the global resultant is the sums reordered.
    np.testing.assert_allclose(info["force_global"], np.roll(info["force"], -1), rtol=1e-13, atol=1e-9)


def test_a_checkpoint_continues_to_the_bit_and_a_failed_step_leaves_the_state(punch):
    scene, model, history = punch
    s = host_solver(scene, model)
    s.set_foundation(d_n=5e-5)
    s.step(1.0)
    saved = s.checkpoint()
    s.set_foundation(d_n=7e-5)
    s.step(1.0)
    after = s.info
    s.restore(saved)
    assert s.info["foundation"] == [5e-5, 0.0, 0.0]
    s.set_foundation(d_n=7e-5)
    s.step(1.0)
    assert s.info == after
    # Gross sliding: a tangential force beyond mu P fails the step, the state as it was.
    before = s.checkpoint()
    s.set_drive("t", force=10 * after["force"][0])
    with pytest.raises(fretting.FrettingError) as e:
        s.step(1.0)
    assert e.value.kind == "not_converged"
    assert s.info == after
    s.set_drive("t", position=0.0)
    assert s.checkpoint() == before


def test_bad_input_names_the_argument(punch):
    scene, model, _ = punch

    def key(**change):
        with pytest.raises(fretting.FrettingError) as e:
            m = dict(model, **{k: v for k, v in change.items() if k != "solver"})
            fretting.Solver.from_stiffness(**m, mu=0.3, solver=change.get("solver"))
        return e.value.kind, e.value.key

    dofs = model["contact_dofs"].copy()
    dofs[3, 2] = model["K"].shape[0]
    assert key(contact_dofs=dofs) == ("invalid_input", "contact_dofs[3][2]")
    assert key(gaps=model["gaps"][:-1]) == ("invalid_input", "gaps")
    frames = model["frames"].copy()
    frames[7, 1] = [0.0, 0.0, 1.0]
    assert key(frames=frames)[1].startswith("frames")
    assert key(solver={"tolerance": {"relative": 1e-9}, "bogus": 1}) == ("invalid_input", "solver")
    assert key(solver={"jump": 0.02}) == ("invalid_input", "solver.jump")
    s = host_solver(scene, model)
    with pytest.raises(fretting.FrettingError) as e:
        s.set_foundation(d_n=float("nan"))
    assert (e.value.kind, e.value.key) == ("non_finite", "foundation.d_n")
    with pytest.raises(fretting.FrettingError) as e:
        s.step(1.0, F=np.zeros(5))
    assert (e.value.kind, e.value.key) == ("invalid_input", "F")
    with pytest.raises(ValueError):
        s.set_drive("x", position=0.0)


def test_facets_give_weights_and_frames_of_one_field():
    """A unit square of two triangles: a third and a sixth of the area at the corners;
    frames (z, x, y) by default, t = y with the tangent y; a tangent along the normal is
    refused at the first node."""
    xyz = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    facets = [[0, 1, 2, -1], [0, 2, 3, -1]]
    w, frames = fretting.surface_facets(xyz, facets)
    np.testing.assert_allclose(w, [1 / 3, 1 / 6, 1 / 3, 1 / 6], rtol=1e-15)
    np.testing.assert_array_equal(frames[0], [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    _, frames = fretting.surface_facets(xyz, facets, tangent=[0, 2, 0])
    np.testing.assert_array_equal(frames[2], [[0, 0, 1], [0, 1, 0], [-1, 0, 0]])
    with pytest.raises(fretting.FrettingError) as e:
        fretting.surface_facets(xyz, facets, tangent=[0.05, 0, 1])
    assert e.value.key == "nodes[0]"


def c_library():
    """The C library as shipped (`include/build.sh`, which capi-tests/run.sh and
    python/run-tests.sh run into target/capi-tests/dist) through ctypes."""
    import ctypes

    path = os.path.join(ROOT, "target", "capi-tests", "dist", "lib", "libfretting.so")
    lib = ctypes.CDLL(path)
    with open(os.path.join(ROOT, "include", "fretting.h")) as f:
        header = int(re.search(r"#define FRETTING_ABI_VERSION (\d+)", f.read()).group(1))
    assert lib.fretting_abi_version() == header, f"{path} is of another ABI: rerun bash include/build.sh target/capi-tests/dist"
    return lib


def test_the_step_api_gives_the_c_abis_answers_to_the_bit(punch):
    """The punch's arrays to `fretting_create` (NULL options) and to
    `Solver.from_stiffness` (no solver keys: the same defaults, adaptive steps to 1e-2),
    then the same foundation motions: the same forces, worn volume and per-node forces
    to the last bit, since both shells step the library's one `host::Host`."""
    import ctypes

    scene, model, _ = punch
    lib = c_library()
    K, nc = model["K"], len(model["gaps"])
    arrays = [np.ascontiguousarray(a, dtype=t) for a, t in [
        (K.indptr, np.int64), (K.indices, np.int64), (K.data, np.float64),
        (model["contact_dofs"], np.int64), (model["frames"], np.float64),
        (model["gaps"], np.float64), (model["weights"], np.float64)]]
    ptr = lambda a: a.ctypes.data_as(ctypes.c_void_p)
    h = ctypes.c_void_p()
    f64 = ctypes.c_double
    status = lib.fretting_create(ctypes.c_int64(K.shape[0]), ptr(arrays[0]), ptr(arrays[1]), ptr(arrays[2]),
                                 ctypes.c_int32(0), ctypes.c_int32(0), ctypes.c_int64(nc), ptr(arrays[3]),
                                 ptr(arrays[4]), ptr(arrays[5]), ptr(arrays[6]), f64(0.3), f64(1e-8), None,
                                 ctypes.byref(h))
    assert status == 0
    s = fretting.Solver.from_stiffness(**model, mu=0.3, wear=1e-8)
    info = np.zeros(64)
    p = np.zeros(3 * nc)
    for d_n, d_t in [(3e-5, 0.0), (7e-5, 0.0), (7e-5, 2e-5), (7e-5, -2e-5), (2e-5, 0.0)]:
        assert lib.fretting_set_foundation(h, f64(d_n), f64(d_t), f64(0.0)) == 0
        assert lib.fretting_step(h, f64(1.0), None, ctypes.c_int64(0)) == 0
        s.set_foundation(d_n=d_n, d_t=d_t)
        s.step(1.0)
        assert lib.fretting_get_info(h, ptr(info)) == 0
        assert lib.fretting_get_state(h, ctypes.c_int64(nc), ptr(p), None, None, None, None) == 0
        mine = s.info
        # FrettingInfo: force[3] at 10-12, max_pressure 16, worn_volume 19 (8-byte fields).
        assert list(info[10:13]) == mine["force"] and info[16] == mine["max_pressure"]
        assert info[19] == mine["worn_volume"]
        np.testing.assert_array_equal(p.reshape(-1, 3), s.state()["p"])
    assert mine["worn_volume"] > 0 and mine["substeps"] >= 1
    lib.fretting_free(h)


def test_a_checkpoint_is_carried_onto_a_stiffer_body(punch):
    """`restore` refuses a checkpoint of another K; `carry` takes it (the forces, the wear
    and the drive go on, equal to the checkpoint's) and the next step solves on the new
    K: at the same indentation the punch twice as stiff carries more than 1.5 times the
    force."""
    scene, model, _ = punch
    a = host_solver(scene, model)
    a.set_foundation(d_n=7e-5)
    a.step(1.0)
    saved = a.checkpoint()
    b = host_solver(scene, dict(model, K=2.0 * model["K"]))
    with pytest.raises(fretting.FrettingError) as e:
        b.restore(saved)
    assert "different model" in str(e.value)
    b.carry(saved)
    np.testing.assert_array_equal(b.state()["p"], a.state()["p"])
    assert b.info["foundation"] == [7e-5, 0.0, 0.0]
    b.step(1.0)
    assert b.info["force"][0] > 1.5 * a.info["force"][0]
