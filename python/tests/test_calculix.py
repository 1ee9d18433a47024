"""CalculiX decks by a scene file (`fretting.calculix`), against the library's own FE
body on the punch deck and against CalculiX's own contact on a curved C3D20 deck.

The references:
- the punch deck (`examples/calculix/hertz_block.inp`, C3D8) is the built-in punch body
  on the same grid: the same K up to the `.sti` file's 14 digits, the same facets; the
  tool's sphere gap is exact where the scene's is Hertz's paraboloid, 5e-7 of the gap
  apart at the patch's corner (r^2 / 4R^2, r = 0.14 m, R = 100 m);
- the dome (`examples/calculix/make_dome.py`: C3D20, a spherical cap with jittered
  nodes, no symmetry) pressed by a rigid flat is solved by CalculiX with its own
  node-to-surface penalty contact on the same mesh: its force approaches fretting's as
  the penalty grows (its error is about force / penalty), down to CalculiX's own
  convergence tolerance;
- a slide on the dome, whose jittered mesh is mirror-symmetric about y = 0, has no
  sideways force when the frames are one field;
- the worn deck, loaded with the contact forces, balances in CalculiX.
"""
import os
import subprocess
import sys

import numpy as np
import pytest

import fretting
from fretting import calculix

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DECKS = os.path.join(ROOT, "examples", "calculix")

def ccx(job, folder):
    """Runs CalculiX on `folder/job.inp`; its .dat file's text."""
    env = dict(os.environ, OMP_NUM_THREADS="1")
    r = subprocess.run(["ccx", job], cwd=folder, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    return open(os.path.join(folder, job + ".dat")).read()


def printed(dat, header):
    """The numbers of the first line after each line of CalculiX's .dat that holds `header`."""
    lines, out = dat.splitlines(), []
    for k, line in enumerate(lines):
        if header in line:
            row = next(l for l in lines[k + 1:] if l.strip())
            out.append([float(v) for v in row.split()])
    return np.array(out)


def dome(folder, *args):
    """Writes the dome deck with make_dome.py's arguments; its path."""
    out = os.path.join(folder, "dome.inp" if "--contact" not in args else "dome_contact.inp")
    subprocess.run([sys.executable, os.path.join(DECKS, "make_dome.py"), "--out", out, *args], check=True)
    return out


def dome_scene(mu=0.0, wear=0.0, program=None, frames="counter-body"):
    return {
        "title": "dome against a flat",
        "calculix": {"deck": "dome.inp", "surface": "SCONTACT", "frames": frames},
        "counter-body": {"shape": "plane", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0],
                         "approach": [0.0, 0.0, -1.0], "slide": [1.0, 0.0, 0.0]},
        "contact": {"mu": mu, "wear": wear},
        "solver": {"stepping": "fixed"},
        "program": program or [{"kind": "ramp", "increments": 2, "indentation": 3.2e-5}],
    }


def test_the_punch_deck_is_the_builtin_body(tmp_path):
    program = [{"kind": "ramp", "increments": 5, "indentation": 7e-5}]
    scene = {
        "title": "punch deck", "calculix": {"deck": os.path.join(DECKS, "hertz_block.inp"), "surface": "SCONTACT"},
        "counter-body": {"shape": "sphere", "point": [0.0, 0.0, 100.0], "radius": 100.0,
                         "approach": [0.0, 0.0, -1.0], "slide": [1.0, 0.0, 0.0]},
        "contact": {"mu": 0.3}, "solver": {"stepping": "fixed", "tolerance": {"relative": 1e-12}},
        "program": program,
    }
    r = calculix.run(scene, tmp_path / "deck")
    axis = {"segments": [{"to": 0.1, "elements": 10}, {"to": 1.0, "elements": 6, "first": 0.01}]}
    builtin = fretting.run({
        "title": "punch", "body": {"young": 210e9, "poisson": 0.3, "mesh": {
            "x": axis, "y": axis, "z": {"from": -1.0, "segments": [{"to": 0.0, "elements": 12, "last": 0.01}]}},
            "supports": [{"face": "zmin", "kind": "fixed"}, {"face": "xmin", "kind": "symmetry"},
                         {"face": "ymin", "kind": "symmetry"}]},
        "contact": {"region": [[0.0, 0.1], [0.0, 0.1]], "profile": {"kind": "paraboloid", "c": 5e-3}, "mu": 0.3},
        "solver": {"stepping": "fixed", "tolerance": {"relative": 1e-12}}, "program": program})
    assert "symmetry planes: x = 0, y = 0" in r.summary
    assert len(r.fields) == 121 and abs(r.fields["weight_m2"].sum() - 0.01) < 1e-15
    a, b = r.history["normal_force_N"].to_numpy(), builtin.history["normal_force_N"].to_numpy()
    print("punch deck against the built-in body, normal force:", np.abs(a / b - 1).max())
    assert np.abs(a / b - 1).max() < 1e-5
    assert np.array_equal(r.history["stick_area_m2"] > 0, builtin.history["stick_area_m2"] > 0)


def test_a_c3d20_dome_agrees_with_calculix_contact(tmp_path):
    dome(tmp_path)
    r = calculix.run(dome_scene(), tmp_path / "run", base=tmp_path)
    ours = r.history["normal_force_N"].to_numpy()
    errors = []
    for penalty in (1e17, 1e18):
        dome(tmp_path, "--contact", "3.2e-5", "--penalty", str(penalty), "--increments", "2")
        dat = ccx("dome_contact", tmp_path)
        theirs = -printed(dat, "forces (fx,fy,fz) for set NREF")[:, 3]
        assert len(theirs) == 2, dat
        errors.append(theirs / ours - 1)
        print(f"penalty {penalty:g} Pa/m: CalculiX / fretting - 1 = {errors[-1]}")
    # The penalty error at the first increment falls with the penalty; both within 1e-3.
    assert abs(errors[1][0]) < abs(errors[0][0]) / 3
    assert np.abs(errors).max() < 1e-3 and np.abs(errors[1]).max() < 1e-4
    # A curved quadratic face: corner and midside nodes, linear sub-facets.
    assert len(r.fields) == 225 and "320 facets" in r.summary


def test_a_slide_on_the_dome_has_no_sideways_force(tmp_path):
    dome(tmp_path)
    program = [{"kind": "ramp", "increments": 2, "indentation": 3.2e-5},
               {"kind": "ramp", "increments": 2, "tangential": [3e-6, 0.0]}]
    r = calculix.run(dome_scene(mu=0.3, program=program), tmp_path / "run", base=tmp_path)
    h = r.history.iloc[-1]
    print("slide on the dome: F_y / F_x =", h.force_y_N / h.force_x_N, "F_x / (mu F_z) =",
          h.force_x_N / (0.3 * h.force_z_N))
    assert abs(h.force_x_N) > 0.05 * 0.3 * h.force_z_N
    assert abs(h.force_y_N) < 1e-3 * abs(h.force_x_N)
    assert (r.fields["status"] == "slip").any() and (r.fields["status"] == "stick").any()


def test_the_worn_dome_deck_balances_in_calculix(tmp_path):
    dome(tmp_path)
    program = [{"kind": "ramp", "increments": 2, "indentation": 3.2e-5},
               {"kind": "cycles", "repeat": 2, "ramps": [{"increments": 2, "tangential": [3e-6, 0.0]},
                                                          {"increments": 2, "tangential": [-3e-6, 0.0]}]}]
    r = calculix.run(dome_scene(mu=0.3, wear=1e-13, program=program), tmp_path / "run", base=tmp_path)
    worn = r.fields["wear_m"].to_numpy()
    assert worn.max() > 0
    deck = calculix.read(tmp_path / "run" / "dome_worn.inp")
    moved = np.array([deck.nodes[i][2] for i in r.fields["node"]])
    assert np.abs(moved - (r.fields["z_m"].to_numpy() - worn)).max() < 1e-15
    dat = ccx("dome_worn", tmp_path / "run")
    reaction = printed(dat, "total force (fx,fy,fz) for set FRETTING_SUPPORTS")[-1]
    h = r.history.iloc[-1]
    applied = -np.array([h.force_x_N, h.force_y_N, h.force_z_N])
    print("worn deck: supports' reaction", reaction, "contact forces on the body", applied)
    assert np.abs(reaction + applied).max() < 1e-6 * np.abs(applied).max()
    assert (tmp_path / "run" / "surface.pvd").exists() and (tmp_path / "run" / "surface_00000.vtu").exists()


@pytest.mark.parametrize("change, message", [
    (lambda s: s.update(extra=1), "extra: unknown key"),
    (lambda s: s["counter-body"].update(radius=1.0), "counter-body.radius: a plane takes"),
    (lambda s: s["counter-body"].pop("approach"), "counter-body.approach is required"),
    (lambda s: s["contact"].update(mu=-1.0), "contact.mu = -1.0"),
    (lambda s: s["calculix"].update(surface="NOPE"), "no element *SURFACE named NOPE"),
    (lambda s: s["counter-body"].update(shape="sphere", normal=None) or s["counter-body"].pop("normal")
     or s["counter-body"].update(point=[0.0, 0.0, 1e-3], radius=1e-4), "does not lie on node"),
    (lambda s: s.update(program=[{"kind": "ramp", "increments": 0, "indentation": 1e-6}]),
     "program[0].increments"),
    (lambda s: s.update({"counter-body": {"shape": "surface", "surface": 3, "approach": [0.0, 0.0, -1.0]}}),
     "counter-body.surface = 3 must be a name"),
    (lambda s: s.update({"counter-body": {"shape": "surface", "approach": [0.0, 0.0, -1.0]}}),
     "counter-body.surface is required"),
    (lambda s: s.update({"counter-body": {"shape": "surface", "surface": "NOPE", "approach": [0.0, 0.0, -1.0]}}),
     "no element *SURFACE named NOPE"),
    (lambda s: s.update({"counter-body": {"shape": "plane", "deck": "x.inp", "point": [0.0, 0.0, 0.0],
                                          "normal": [0.0, 0.0, 1.0], "approach": [0.0, 0.0, -1.0]}}),
     "counter-body.deck: a plane takes"),
])
def test_bad_scenes_are_refused_by_key(tmp_path, change, message):
    dome(tmp_path)
    scene = dome_scene()
    change(scene)
    with pytest.raises((calculix.DeckError, fretting.FrettingError), match=message.replace("*", r"\*")
                       .replace("[", r"\[").replace("]", r"\]")):
        calculix.run(scene, tmp_path / "run", base=tmp_path)


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("*ELEMENT, TYPE=C3D20", "*ELEMENT, TYPE=C3D15"), "element 193 is a C3D15"),
    (lambda t: t.replace("NBASE, 1, 3", "NBASE, 1, 3, 1e-3"), "a prescribed displacement"),
    (lambda t: t.replace("ETOP, S2", "ETOP, S9"), "has no face S9"),
    (lambda t: t.replace("*NODE, NSET=NALL\n1, ", "*NODE, NSET=NALL\n1, x"), "dome.inp:4: not a number"),
])
def test_bad_decks_are_refused_with_their_line(tmp_path, edit, message):
    path = dome(tmp_path)
    with open(path) as f:
        text = f.read()
    with open(path, "w") as f:
        f.write(edit(text))
    with pytest.raises(calculix.DeckError, match=message):
        calculix.run(dome_scene(), tmp_path / "run", base=tmp_path)


def test_a_slide_across_a_symmetry_plane_is_refused(tmp_path):
    scene = {
        "title": "punch deck", "calculix": {"deck": os.path.join(DECKS, "hertz_block.inp"), "surface": "SCONTACT"},
        "counter-body": {"shape": "sphere", "point": [0.0, 0.0, 100.0], "radius": 100.0,
                         "approach": [0.0, 0.0, -1.0], "slide": [1.0, 0.0, 0.0]},
        "contact": {"mu": 0.3},
        "program": [{"kind": "ramp", "increments": 1, "indentation": 7e-5},
                    {"kind": "ramp", "increments": 1, "tangential": [1e-6, 0.0]}],
    }
    with pytest.raises(calculix.DeckError, match="across the symmetry plane x = 0"):
        calculix.run(scene, tmp_path / "run")


def test_the_example_deck_scene_runs(tmp_path):
    """examples/calculix/dome.toml as committed, on the deck make_dome.py writes."""
    fresh = dome(tmp_path, "--element", "C3D8", "--elements", "12", "--layers", "6", "--depth", "2e-3")
    with open(fresh) as a, open(os.path.join(DECKS, "dome.inp")) as b:
        assert a.read() == b.read(), "examples/calculix/dome.inp differs from make_dome.py's output"
    r = calculix.run(os.path.join(DECKS, "dome.toml"), tmp_path / "run")
    assert len(r.history) == 84 and r.history["worn_volume_m3"].iloc[-1] > 0
    # Partial slip: a worn annulus around an unworn stick zone.
    f = r.fields.assign(r=np.hypot(r.fields["x_m"], r.fields["y_m"]))
    assert f.loc[f["r"] < 0.2e-3, "wear_m"].max() < 0.05 * f["wear_m"].max()
    assert len(r.cycles) == 5 and (r.cycles["regime"] == "partial_slip").all(), r.cycles
    assert "regime       partial slip in all 5 computed cycles" in r.summary
    for name in ("cycles.csv", "contact.png", "surface.pvd", "dome_worn.inp", "summary.txt", "fields.csv"):
        assert (tmp_path / "run" / name).exists(), name


@pytest.mark.parametrize("kind", ["C3D4", "C3D10"])
def test_tetrahedral_faces_are_split_outward(tmp_path, kind):
    """A tetrahedron's faces, each the surface alone: outward normals, weights summing to
    the face's area; a 6-node face's corners 1/12 of it, its midsides 1/4 (its four
    linear sub-triangles'), where consistent weights would give the corners 0."""
    corners = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    pairs = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
    xyz = corners + ([tuple((np.add(corners[a], corners[b]) / 2).tolist()) for a, b in pairs] if kind == "C3D10" else [])
    lines = ["*NODE"] + [f"{k + 1}, {x}, {y}, {z}" for k, (x, y, z) in enumerate(xyz)]
    lines += [f"*ELEMENT, TYPE={kind}, ELSET=E", "1, " + ", ".join(str(k + 1) for k in range(len(xyz)))]
    for face in range(1, 5):
        lines += [f"*SURFACE, NAME=S{face}", f"E, S{face}"]
    (tmp_path / "tet.inp").write_text("\n".join(lines) + "\n")
    deck = calculix.read(tmp_path / "tet.inp")
    centre = np.mean(corners, axis=0)
    for face in range(1, 5):
        faces = deck.faces(f"S{face}")
        ids = sorted({i for c, m in faces for i in c + (m or [])})
        index = {i: k for k, i in enumerate(ids)}
        facets = calculix._facets(faces, index)
        points = np.array([deck.nodes[i] for i in ids], dtype=float)
        weights, frames = fretting.surface_facets(points, facets)
        area = np.linalg.norm(calculix._area_vector(points[[index[i] for i in faces[0][0]]]))
        assert abs(weights.sum() - area) < 1e-14
        outward = points.mean(axis=0) - centre
        assert (frames[:, 0, :] @ outward > 0).all()
        if kind == "C3D10":
            corner = np.isin(ids, faces[0][0])
            assert np.allclose(weights[corner], area / 12) and np.allclose(weights[~corner], area / 4)


def test_wear_moved_into_the_mesh_agrees_with_the_wear_gap(tmp_path):
    """`remesh-every = 1`: after every cycle the worn nodes move into the deck, CalculiX
    writes K of the worn deck and the state is carried onto it. The worn volume agrees
    with the run that keeps the first K and the wear in the gap (eq. 2) to the change of
    K with the geometry (wear gaps of 1 um on 0.33 mm elements)."""
    from fretting import _toml

    with open(os.path.join(DECKS, "dome.toml"), "rb") as f:
        scene = _toml.load(f)
    scene["calculix"]["deck"] = os.path.join(DECKS, "dome.inp")
    kept = calculix.run(scene, tmp_path / "kept")
    scene["calculix"]["remesh-every"] = 1
    moved = calculix.run(scene, tmp_path / "moved")
    assert "re-meshed    4 times" in moved.summary
    a, b = (r.history["worn_volume_m3"].iloc[-1] for r in (kept, moved))
    w = kept.fields["wear_m"].to_numpy()
    print(f"worn volume: wear in the gap {a:.6e}, moved into the mesh every cycle {b:.6e} ({b / a - 1:+.2e})")
    assert abs(b / a - 1) < 5e-3
    assert np.abs(moved.fields["wear_m"].to_numpy() - w).max() < 5e-3 * w.max()
    # The last K came from the worn deck.
    job = (tmp_path / "moved" / "calculix" / "stiffness.inp").read_text()
    assert job != (tmp_path / "kept" / "calculix" / "stiffness.inp").read_text()


def test_a_deck_in_millimetres_with_includes_and_generated_sets(tmp_path):
    """The dome written in mm, N and MPa (`length-unit = 1e-3`), its nodes in an
    *INCLUDE file and its top elements as a GENERATE range, gives the SI deck's
    forces (to the .sti file's 14 digits) and a worn deck in millimetres."""
    si = dome(tmp_path)
    reference = calculix.run(dome_scene(), tmp_path / "si", base=tmp_path)
    text = open(si).read()
    head, rest = text.split("*NODE, NSET=NALL\n", 1)
    nodes, rest = rest.split("*ELEMENT", 1)
    mm = "\n".join(f"{i}, " + ", ".join(f"{1e3 * float(v):.14g}" for v in xyz)
                   for i, *xyz in (l.split(",") for l in nodes.splitlines()))
    (tmp_path / "nodes_mm.inp").write_text(mm + "\n")
    body, elset = rest.split("*ELSET, ELSET=ETOP\n", 1)
    elset = elset.split("*SURFACE", 1)[1]
    deck = (head + "*NODE, NSET=NALL\n*INCLUDE, INPUT=nodes_mm.inp\n*ELEMENT" + body
            + "*ELSET, ELSET=ETOP, GENERATE\n193, 256\n*SURFACE" + elset).replace("210e9, 0.3", "210000, 0.3")
    (tmp_path / "dome_mm.inp").write_text(deck)
    scene = dome_scene()
    scene["calculix"].update(deck="dome_mm.inp", **{"length-unit": 1e-3})
    r = calculix.run(scene, tmp_path / "mm", base=tmp_path)
    a, b = (x.history["normal_force_N"].to_numpy() for x in (reference, r))
    print("the deck in mm against the deck in m, normal force:", np.abs(b / a - 1).max())
    assert np.abs(b / a - 1).max() < 1e-9
    # Without wear the worn deck's nodes are the deck's, in millimetres.
    worn, given = (calculix.read(tmp_path / p) for p in ("mm/dome_mm_worn.inp", "dome_mm.inp"))
    assert max(abs(a - b) for i in given.nodes for a, b in zip(worn.nodes[i], given.nodes[i])) < 1e-12
    assert max(abs(c) for c in given.nodes[1]) == 4.0


def test_a_failed_increment_keeps_the_converged_ones(tmp_path):
    """Newton limited to 2 iterations fails in the slide: FrettingError is raised after
    the outputs of the increments before it are written, the summary says where it
    stopped."""
    dome(tmp_path)
    program = [{"kind": "ramp", "increments": 1, "indentation": 1e-7},
               {"kind": "ramp", "increments": 2, "indentation": 3.2e-5}]
    scene = dome_scene(mu=0.3, program=program)
    scene["solver"]["max-iterations"] = 2
    with pytest.raises(fretting.FrettingError) as e:
        calculix.run(scene, tmp_path / "run", base=tmp_path)
    assert e.value.kind == "not_converged", e.value
    history = (tmp_path / "run" / "history.csv").read_text().splitlines()
    summary = (tmp_path / "run" / "summary.txt").read_text()
    assert 1 <= len(history) - 1 < 3 and "stopped:" in summary, summary


def test_body_frames_move_the_counter_body_rigidly(tmp_path):
    """With `frames = "body"` the contact acts along each node's own normal and the
    counter-body's motion is its rigid translation projected onto each node
    (`Solver.set_foundation_frame`): a slide on the mirror-symmetric dome has no
    sideways force, and the resultant stays within the frames' modelling difference of
    the counter-body frames' (the normals tilt by up to a / R = 0.13 rad across the
    contact; measured 2026-12-25: F_z -0.19 %, F_x -0.67 %, F_y / F_x 1.2e-13; before the
    projection, the counter-body moved along each node's own frame: F_z -0.47 % and a
    sideways force)."""
    dome(tmp_path)
    program = [{"kind": "ramp", "increments": 2, "indentation": 3.2e-5},
               {"kind": "ramp", "increments": 2, "tangential": [3e-6, 0.0]}]
    runs = {f: calculix.run(dome_scene(mu=0.3, program=program, frames=f), tmp_path / f, base=tmp_path)
            for f in ("counter-body", "body")}
    flat, body = (runs[f].history.iloc[-1] for f in ("counter-body", "body"))
    print("body frames against the counter-body's: F_z", body.force_z_N / flat.force_z_N - 1,
          "F_x", body.force_x_N / flat.force_x_N - 1, "F_y / F_x", body.force_y_N / body.force_x_N)
    assert abs(body.force_y_N) < 1e-3 * abs(body.force_x_N)
    assert abs(body.force_z_N / flat.force_z_N - 1) < 5e-3
    assert abs(body.force_x_N / flat.force_x_N - 1) < 2e-2
    summary = (tmp_path / "body" / "summary.txt").read_text()
    assert "rigid translation, projected onto each node" in summary


def test_a_counter_body_surface_from_a_deck_is_its_shape(tmp_path):
    """`shape = "surface"`: the counter-body is an element-face surface of a deck, each
    node's gap the distance along its normal to the surface's triangles. The lower face
    of the plate CalculiX's own contact presses onto the dome (`make_dome.py --contact`,
    one C3D8 at z = 0) gives the plane z = 0's gaps to round-off, and so its forces and
    wear; a surface smaller than the contact surface leaves the nodes it misses out of
    contact, and the summary says how many."""
    dome(tmp_path)
    dome(tmp_path, "--contact", "1e-5")
    program = [{"kind": "ramp", "increments": 2, "indentation": 3.2e-5},
               {"kind": "ramp", "increments": 2, "tangential": [3e-6, 0.0]}]
    plane = dome_scene(mu=0.3, wear=1e-13, program=program)
    surface = dome_scene(mu=0.3, wear=1e-13, program=program)
    surface["counter-body"] = {"shape": "surface", "deck": "dome_contact.inp", "surface": "SMASTER",
                               "approach": [0.0, 0.0, -1.0], "slide": [1.0, 0.0, 0.0]}
    a = calculix.run(plane, tmp_path / "plane", base=tmp_path)
    b = calculix.run(surface, tmp_path / "surface", base=tmp_path)
    ha, hb = a.history.iloc[-1], b.history.iloc[-1]
    for key in ("force_x_N", "force_z_N", "worn_volume_m3"):
        print(key, ha[key], hb[key])
        assert abs(hb[key] - ha[key]) <= 1e-9 * abs(ha[key])
    assert "counter-body surface SMASTER of dome_contact.inp" in (tmp_path / "surface" / "summary.txt").read_text()
    # The gaps themselves, and a miss: triangles over half the face's x range only.
    tri = np.array([[[-1.0, -1.0, 1e-3], [0.0, -1.0, 1e-3], [0.0, 1.0, 1e-3]],
                    [[-1.0, -1.0, 1e-3], [0.0, 1.0, 1e-3], [-1.0, 1.0, 1e-3]]])
    xyz = np.array([[-0.5, 0.2, 0.0], [0.5, 0.0, 0.0], [-0.2, -0.3, -2e-3]])
    normals = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.6, 0.8]])
    gaps = calculix._ray_gaps(xyz, normals, tri)
    assert gaps[0] == pytest.approx(1e-3, rel=1e-12) and gaps[1] == calculix.FAR
    assert gaps[2] == pytest.approx(3e-3 / 0.8, rel=1e-12)


def _corner_volumes(deck, positions):
    """Per hexahedron of `deck` the volumes of its 8 corner tetrahedra (a corner and its
    three edge neighbours) at `positions` {id: xyz} (deck.nodes elsewhere)."""
    at = lambda i: np.asarray(positions.get(i, deck.nodes[i]), dtype=float)
    out = []
    for kind, ids in deck.elements.values():
        if not kind.startswith("C3D20") and not kind.startswith("C3D8"):
            continue
        c = [at(i) for i in ids[:8]]
        vols = []
        for k in range(8):
            base = 4 * (k // 4)
            nxt, prv, other = base + (k - base + 1) % 4, base + (k - base + 3) % 4, (k + 4) % 8
            vols.append(np.linalg.det(np.array([c[nxt] - c[k], c[prv] - c[k], c[other] - c[k]])) / 6)
        out.append(vols)
    return np.array(out)


def test_relaxed_neighbours_share_the_wear_of_the_top_elements(tmp_path):
    """`smooth-layers = N` (`calculix.relaxed`): a wear scar 0.6 of the top element
    layer deep at the dome's apex (1.5 mm wide, 1.5 layers) squashes the top elements'
    corner tetrahedra to 0.40 of their volume when only the contact nodes move; relaxed
    over 1, 2, 3 layers the smallest ratio is 0.62, 0.67, 0.69 (measured 2026-12-25;
    bound 0.65 at 3): a harmonic field decays over the scar's width, so layers below
    about its width add little. The contact nodes keep their worn positions, nodes
    deeper than 3 layers and the fixed base do not move. A run that moves the wear into the deck every
    cycle gives the same worn volume with and without relaxing (1 um of wear on 1 mm
    layers), to 1e-3."""
    deck = calculix.read(dome(tmp_path))
    faces = deck.faces("SCONTACT")
    ids = sorted({i for corners, mids in faces for i in corners + (mids or [])})
    xyz = np.array([deck.nodes[i] for i in ids])
    layer = 4e-3 / 4  # make_dome.py's depth over its layers
    w = 0.6 * layer * np.clip(1 - (xyz[:, 0] ** 2 + xyz[:, 1] ** 2) / 1.5e-3 ** 2, 0, None)
    moved = {i: xyz[k] - [0.0, 0.0, w[k]] for k, i in enumerate(ids)}
    original = dict(deck.nodes)
    before = _corner_volumes(deck, {})
    squashed = (_corner_volumes(deck, moved) / before).min()
    relaxed = calculix.relaxed(deck, original, moved, 3)
    shared = (_corner_volumes(deck, relaxed) / before).min()
    print(f"smallest corner-volume ratio: contact nodes alone {squashed:.3f}, relaxed over 3 layers {shared:.3f}")
    assert squashed < 0.45 and shared > 0.65
    assert all(np.array_equal(relaxed[i], moved[i]) for i in ids)
    deep = [i for i, x in original.items() if x[2] < -3.3 * layer]  # the cap drops 0.2 layers at the corners
    assert deep and not any(i in relaxed for i in deep)
    base = {n for n, _, _, step in deck.supports if step == 0}
    assert all(np.allclose(relaxed.get(i, original[i]), original[i], atol=1e-18) for i in base)

    from fretting import _toml

    with open(os.path.join(DECKS, "dome.toml"), "rb") as f:
        scene = _toml.load(f)
    scene["calculix"].update(deck=os.path.join(DECKS, "dome.inp"), **{"remesh-every": 1})
    plain = calculix.run(scene, tmp_path / "plain")
    scene["calculix"]["smooth-layers"] = 2
    smooth = calculix.run(scene, tmp_path / "smooth")
    a, b = (r.history["worn_volume_m3"].iloc[-1] for r in (plain, smooth))
    print(f"worn volume re-meshed every cycle: {a:.6e}, relaxed over 2 layers {b:.6e} ({b / a - 1:+.2e})")
    assert abs(b / a - 1) < 1e-3
    worn = calculix.read(tmp_path / "smooth" / "dome_worn.inp")
    assert any(worn.nodes[i] != deck.nodes[i] for i in deck.nodes if i not in set(ids))
