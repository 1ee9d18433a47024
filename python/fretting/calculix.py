"""A CalculiX deck in fretting, by a scene file instead of glue code.

    python -m fretting.calculix dome.toml --out runs/dome

or from Python, `fretting.calculix.run("dome.toml", out="runs/dome")`. The scene names
the deck, its contact surface (an element-face `*SURFACE`), a rigid counter-body in the
deck's global coordinates (a plane, sphere or cylinder, or an element-face surface of a
deck), the friction and wear, and a
load program of the `fretting` program's `[[program]]` tables (docs/calculix.md, "A deck
by a scene file"). The tool reads the deck (`*NODE`, `*ELEMENT` of C3D8/C3D8R/C3D8I,
C3D20/C3D20R, C3D4 and C3D10, `*NSET`, `*ELSET`, `*SURFACE`, `*BOUNDARY`, `*INCLUDE`),
has CalculiX write K of its free DOFs (a `*FREQUENCY, SOLVER=MATRIXSTORAGE` step on the
deck's model; run again only when the model changes), builds the contact nodes' DOFs,
weights, frames and gaps, steps `fretting.Solver` through the program and writes:

    history.csv            one row per increment (the program's history columns)
    cycles.csv             one row per cycle: regime, Q*, Q*/(mu P), delta*, energy
    fields.csv             the contact nodes at the end
    surface_NNNNN.vtu, surface.pvd   the contact surface at the snapshots (ParaView)
    NAME_worn.inp          the deck's model with each contact node moved by its wear
                           gap, and one *STATIC step loading it with the last contact
                           forces (CalculiX's stresses of the worn body)
    contact.png            normal force, fretting loop, pressure and wear at the end
                           (with matplotlib)
    summary.txt            the model, the counter-body, the end state

Quadratic faces (8 and 6 nodes) are split into linear facets through their midside
nodes (four corner triangles and the midside quad or triangle): the consistent weights
of a serendipity face are negative at its corners (-1/12 of a flat square's area) and
those of a 6-node triangle zero, which the contact law cannot use (P_n / I_i)."""
import argparse
import hashlib
import math
import os
import pathlib
import shutil
import subprocess
import sys

import numpy

from . import Result, _native, _toml
from .host import Solver, surface_facets

__all__ = ["DeckError", "Deck", "read", "stiffness", "model", "run"]


class DeckError(ValueError):
    """A deck or deck scene fretting cannot use; the message names the file and line or
    the key."""


# Faces of the element families (element-local corner indices, Abaqus/CalculiX face
# numbering S1..S6) and, for the quadratic ones, the midside node of each corner pair.
_HEX_FACES = [(0, 1, 2, 3), (4, 7, 6, 5), (0, 4, 5, 1), (1, 5, 6, 2), (2, 6, 7, 3), (3, 7, 4, 0)]
_TET_FACES = [(0, 1, 2), (0, 3, 1), (1, 3, 2), (2, 3, 0)]
_HEX_EDGES = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]
_TET_EDGES = [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
# Per element type: its node count, corner count, faces and midside edges.
_FAMILIES = {
    "C3D8": (8, 8, _HEX_FACES, None), "C3D8R": (8, 8, _HEX_FACES, None), "C3D8I": (8, 8, _HEX_FACES, None),
    "C3D20": (20, 8, _HEX_FACES, _HEX_EDGES), "C3D20R": (20, 8, _HEX_FACES, _HEX_EDGES),
    "C3D4": (4, 4, _TET_FACES, None), "C3D10": (10, 4, _TET_FACES, _TET_EDGES),
}


class Deck:
    """A CalculiX deck as fretting reads it: `nodes` {id: (x, y, z)}, `elements` {id:
    (type, node ids)}, `nsets` / `elsets` {NAME: [ids]}, `surfaces` {NAME: [(element,
    face 1..6)]}, `supports` [(node, first DOF, last DOF, step: 0 in the model)], the
    model part's lines (before the first `*STEP`, `*INCLUDE`s inlined) and where each
    node is defined in them."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        self.nodes, self.elements, self.nsets, self.elsets, self.surfaces = {}, {}, {}, {}, {}
        self.supports, self.model_lines, self.node_line = [], [], {}
        self.has_density = False

    def lines_with(self, moved):
        """The model part's lines with the nodes of `moved` {id: position} there."""
        lines = list(self.model_lines)
        for i, x in moved.items():
            if i in self.node_line:
                lines[self.node_line[i]] = f"{i}, " + ", ".join(f"{v:.14g}" for v in x)
        return lines

    def move(self, moved):
        """Moves the nodes of `moved` {id: position} in the deck (and its model lines)."""
        self.model_lines = self.lines_with(moved)
        self.nodes.update({i: tuple(float(v) for v in x) for i, x in moved.items()})

    def nodes_of(self, name_or_id, where):
        """Node ids of a set name or one node id (a `*BOUNDARY` or set entry)."""
        return self._members(name_or_id, self.nsets, where, "node set")

    def _members(self, token, sets, where, what):
        if token.lstrip("-").isdigit():
            return [int(token)]
        if token.upper() not in sets:
            raise DeckError(f"{where}: no {what} named {token}")
        return sets[token.upper()]

    def faces(self, surface):
        """The facets of an element-face surface: each face's node ids, oriented so that
        their right-hand normal points out of its element."""
        if surface.upper() not in self.surfaces:
            raise DeckError(f"{self.path}: no element *SURFACE named {surface} (defined: {sorted(self.surfaces)})")
        out = []
        for element, face in self.surfaces[surface.upper()]:
            if element not in self.elements:
                raise DeckError(f"{self.path}: surface {surface}: element {element} is not in the deck")
            kind, ids = self.elements[element]
            missing = [i for i in ids if i not in self.nodes]
            if missing:
                raise DeckError(f"{self.path}: element {element} names node {missing[0]}, which has no *NODE line")
            if kind not in _FAMILIES:
                raise DeckError(f"{self.path}: surface {surface}: element {element} is a {kind}; "
                                f"contact faces are read of {', '.join(sorted(_FAMILIES))}")
            _, n_corners, faces, edges = _FAMILIES[kind]
            if face > len(faces):
                raise DeckError(f"{self.path}: surface {surface}: a {kind} has no face S{face}")
            corners = list(faces[face - 1])
            centre = numpy.mean([self.nodes[i] for i in ids], axis=0)
            xyz = numpy.array([self.nodes[ids[c]] for c in corners])
            normal = _area_vector(xyz)
            if numpy.dot(normal, xyz.mean(axis=0) - centre) < 0:
                corners.reverse()
            mids = None
            if edges is not None:
                index = {frozenset(e): n_corners + k for k, e in enumerate(edges)}
                mids = [ids[index[frozenset((a, b))]] for a, b in zip(corners, corners[1:] + corners[:1])]
            out.append(([ids[c] for c in corners], mids))
        return out


def _area_vector(xyz):
    """The area vector of a polygon (m^2), right-handed in its node order."""
    c = xyz.mean(axis=0)
    return 0.5 * sum(numpy.cross(xyz[k] - c, xyz[(k + 1) % len(xyz)] - c) for k in range(len(xyz)))


def _keyword(line):
    """(KEYWORD, {PARAM: value or True}) of a keyword line."""
    parts = [p.strip() for p in line[1:].split(",")]
    params = {}
    for p in parts[1:]:
        if p:
            k, _, v = p.partition("=")
            params[k.strip().upper()] = v.strip() if v else True
    return parts[0].upper(), params


def _lines(path, seen=()):
    """(file, line number, text) of a deck with its *INCLUDEs inlined."""
    path = pathlib.Path(path)
    if path.resolve() in seen:
        raise DeckError(f"{path}: *INCLUDE of itself")
    try:
        text = path.read_text(errors="strict")
    except (OSError, UnicodeDecodeError) as e:
        raise DeckError(f"{path}: cannot read the deck ({e})") from None
    for number, line in enumerate(text.splitlines(), 1):
        stripped = line.strip()
        if stripped.upper().startswith("*INCLUDE"):
            _, params = _keyword(stripped)
            if "INPUT" not in params or params["INPUT"] is True:
                raise DeckError(f"{path}:{number}: *INCLUDE needs INPUT=file")
            yield from _lines(path.parent / params["INPUT"], seen + (path.resolve(),))
        else:
            yield path, number, line


def _numbers(fields, where):
    """The numbers of a data line's fields."""
    try:
        values = [float(f) for f in fields if f.strip()]
    except ValueError:
        raise DeckError(f"{where}: not a number in {', '.join(fields)}") from None
    if not all(math.isfinite(v) for v in values):
        raise DeckError(f"{where}: a number is not finite")
    return values


def read(path, supports=True):
    """Reads a CalculiX deck (`Deck`); raises `DeckError` naming the file and line.
    `supports=False`: a counter-body's deck, whose geometry alone is read (its
    `*BOUNDARY` lines, a prescribed motion among them, are not)."""
    deck = Deck(path)
    keyword, params, step, pending = None, {}, 0, []
    for file, number, line in _lines(path):
        where = f"{file}:{number}"
        s = line.strip()
        if s.startswith("*") and not s.startswith("**"):
            if pending:
                raise DeckError(f"{where}: the element before has fewer nodes than its type")
            keyword, params = _keyword(s)
            step += keyword == "STEP"
            _open(deck, keyword, params, where)
        if step == 0:
            deck.model_lines.append(line)
        if s and not s.startswith("*"):
            fields = [f.strip() for f in s.split(",")]
            if supports or keyword != "BOUNDARY":
                _data(deck, keyword, params, fields, pending, step, where, len(deck.model_lines) - 1)
    if pending:
        raise DeckError(f"{path}: the deck ends inside an element's node list")
    if not deck.nodes:
        raise DeckError(f"{path}: no *NODE in the deck")
    return deck


def _open(deck, keyword, params, where):
    """What a keyword line itself declares: a set or surface by name, a density."""
    deck.has_density |= keyword == "DENSITY"
    name_key = {"NSET": "NSET", "ELSET": "ELSET", "SURFACE": "NAME"}.get(keyword)
    if name_key is None:
        return
    name = params.get(name_key)
    if not isinstance(name, str):
        raise DeckError(f"{where}: *{keyword} needs {name_key}=name")
    if keyword == "SURFACE":
        if str(params.get("TYPE", "ELEMENT")).upper() == "ELEMENT":
            deck.surfaces[name.upper()] = []
    else:
        (deck.nsets if keyword == "NSET" else deck.elsets).setdefault(name.upper(), [])


def _data(deck, keyword, params, fields, pending, step, where, line_index):
    """One data line of `keyword`."""
    if keyword == "NODE":
        v = _numbers(fields, where)
        if len(v) < 2 or v[0] != int(v[0]):
            raise DeckError(f"{where}: a *NODE line is `id, x, y, z`")
        nid = int(v[0])
        deck.nodes[nid] = tuple(v[1:4]) + (0.0,) * (4 - len(v))
        if step == 0:
            deck.node_line[nid] = line_index
        if isinstance(params.get("NSET"), str):
            deck.nsets.setdefault(params["NSET"].upper(), []).append(nid)
    elif keyword == "ELEMENT":
        kind = str(params.get("TYPE", "")).upper()
        pending.extend(f for f in fields if f)
        count = _FAMILIES[kind][0] if kind in _FAMILIES else None
        if (len(pending) < count + 1) if count is not None else fields[-1] == "":
            return
        ids = [int(_numbers([f], where)[0]) for f in pending]
        pending.clear()
        if count is not None and len(ids) != count + 1:
            raise DeckError(f"{where}: a {kind} element is `id` and {count} nodes, this one has {len(ids) - 1}")
        deck.elements[ids[0]] = (kind, ids[1:])
        if isinstance(params.get("ELSET"), str):
            deck.elsets.setdefault(params["ELSET"].upper(), []).append(ids[0])
    elif keyword in ("NSET", "ELSET"):
        sets = deck.nsets if keyword == "NSET" else deck.elsets
        name = params[keyword].upper()
        if params.get("GENERATE"):
            a, b, *c = (int(x) for x in _numbers(fields, where))
            sets[name].extend(range(a, b + 1, c[0] if c else 1))
        else:
            for f in filter(None, fields):
                sets[name].extend(deck._members(f, sets, where, keyword.lower()))
    elif keyword == "SURFACE" and str(params.get("TYPE", "ELEMENT")).upper() == "ELEMENT":
        if len(fields) < 2 or not fields[1].upper().startswith("S") or not fields[1][1:].isdigit():
            raise DeckError(f"{where}: an element *SURFACE line is `element or elset, S1..S6`")
        for e in deck._members(fields[0], deck.elsets, where, "element set"):
            deck.surfaces[params["NAME"].upper()].append((e, int(fields[1][1:])))
    elif keyword == "BOUNDARY":
        v = _numbers(fields[1:], where)
        if not v:
            raise DeckError(f"{where}: a *BOUNDARY line is `node or nset, first DOF[, last DOF[, 0]]`")
        first, last = int(v[0]), int(v[1]) if len(v) > 1 else int(v[0])
        if len(v) > 2 and v[2] != 0.0:
            raise DeckError(f"{where}: a prescribed displacement ({v[2]:g}) is a load, not a support: "
                            "move the counter-body by the scene's program instead")
        for n in deck.nodes_of(fields[0], where):
            deck.supports.append((n, first, last, step))


def _step_supports(deck):
    """The supports a deck sets inside its steps, as model-definition cards."""
    held = [f"{n}, {a}, {b}" for n, a, b, step in deck.supports if step > 0]
    return ["*BOUNDARY"] + held if held else []


def _k_job(deck):
    """The deck's model, its supports and a K export step, as CalculiX input."""
    lines = list(deck.model_lines)
    if not deck.has_density:
        # CalculiX's frequency step needs a density; K does not depend on it.
        lines = [x for l in lines for x in ([l, "*DENSITY", "1.0"] if l.strip().upper().startswith("*MATERIAL") else [l])]
    lines += _step_supports(deck)
    lines += ["*STEP", "*FREQUENCY, SOLVER=MATRIXSTORAGE", "1", "*END STEP"]
    return "\n".join(lines) + "\n"


def stiffness(deck, ccx="ccx", workdir="."):
    """K of the deck's free DOFs by CalculiX (`*FREQUENCY, SOLVER=MATRIXSTORAGE`): (K as
    scipy.sparse CSR, upper triangle, {(node, direction 1..3): equation}). CalculiX runs
    in `workdir` only when its job differs from the one it last wrote there."""
    import scipy.sparse

    workdir = pathlib.Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    job = _k_job(deck)
    digest = hashlib.sha256(job.encode()).hexdigest()
    sti, dof, stamp = (workdir / f"stiffness.{x}" for x in ("sti", "dof", "sha256"))
    if not (sti.exists() and dof.exists() and stamp.exists() and stamp.read_text() == digest):
        (workdir / "stiffness.inp").write_text(job)
        if shutil.which(ccx) is None:
            raise DeckError(f"CalculiX ({ccx}) is not on PATH: install it (Debian: apt-get install calculix-ccx) "
                            "or name it in [calculix] ccx")
        r = subprocess.run([ccx, "stiffness"], cwd=workdir, capture_output=True, text=True)
        (workdir / "stiffness.log").write_text(r.stdout + r.stderr)
        if r.returncode != 0 or not sti.exists() or not dof.exists():
            tail = "\n".join((r.stdout + r.stderr).strip().splitlines()[-5:])
            raise DeckError(f"CalculiX did not write K of {deck.path} (log: {workdir / 'stiffness.log'}):\n{tail}")
        stamp.write_text(digest)
    eqs = {}
    for k, line in enumerate(dof.read_text().split()):
        node, _, direction = line.partition(".")
        eqs[int(node), int(direction)] = k
    entries = numpy.loadtxt(sti, ndmin=2)
    n = len(eqs)
    K = scipy.sparse.csr_matrix((entries[:, 2], (entries[:, 0].astype(int) - 1, entries[:, 1].astype(int) - 1)),
                                shape=(n, n))
    return K, eqs


def _unit(v, key):
    v = numpy.asarray(v, dtype=float)
    if v.shape != (3,) or not numpy.all(numpy.isfinite(v)) or numpy.linalg.norm(v) == 0:
        raise DeckError(f"{key} = {v.tolist()} is not a direction (three finite numbers, not all zero)")
    return v / numpy.linalg.norm(v)


def _gaps(shape, xyz, normals, ids, counter=None):
    """Each node's gap (m) along its normal to the counter-body `shape` (a scene's
    [counter-body] table, checked), the distance the counter-body moves along -n to touch it;
    for a "surface", to the triangles `counter` (t, 3, 3) (m), and a node whose normal line
    misses them gets `FAR` (its gap is then no contact's)."""
    kind = shape["shape"]
    if kind == "surface":
        return _ray_gaps(xyz, normals, counter)
    if kind == "plane":
        m = _unit(shape["normal"], "counter-body.normal")
        nm = normals @ m
        if numpy.any(abs(nm) < 1e-12):
            bad = ids[numpy.argmax(abs(nm) < 1e-12)]
            raise DeckError(f"counter-body: the plane is parallel to node {bad}'s normal")
        return ((numpy.asarray(shape["point"], dtype=float) - xyz) @ m) / nm
    centre = numpy.asarray(shape["point"], dtype=float)
    r = numpy.broadcast_to(xyz - centre, xyz.shape).copy()
    n = normals.copy()
    if kind == "cylinder":
        a = _unit(shape["axis"], "counter-body.axis")
        r -= numpy.outer(r @ a, a)
        n -= numpy.outer(n @ a, a)
        scale = numpy.linalg.norm(n, axis=1)
        if numpy.any(scale < 1e-12):
            raise DeckError(f"counter-body: node {ids[numpy.argmax(scale < 1e-12)]}'s normal runs along the cylinder's axis")
    else:
        scale = numpy.ones(len(xyz))
    n = n / scale[:, None]
    b = numpy.einsum("ij,ij->i", n, r)
    c = numpy.einsum("ij,ij->i", r, r) - shape["radius"] ** 2
    disc = b * b - c
    bad = (disc < 0) | ((c > 0) & (b > 0))
    if numpy.any(bad):
        raise DeckError(f"counter-body: the {kind} does not lie on node {ids[numpy.argmax(bad)]}'s normal line: "
                        "the contact surface reaches beyond the counter-body")
    return (-b - numpy.sqrt(disc)) / scale


# The gap of a node whose normal line misses a counter-surface (m): no contact within it.
FAR = 1.0


def _ray_gaps(xyz, normals, triangles):
    """Per node the signed distance along its normal from the node to the nearest of the
    `triangles` (t, 3, 3) its normal line crosses (Moller and Trumbore's test, edges
    included to 1e-12), or `FAR` where it crosses none; by blocks of nodes."""
    a, e1, e2 = triangles[:, 0], triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]
    gaps = numpy.full(len(xyz), FAR)
    for start in range(0, len(xyz), 256):
        o, d = xyz[start:start + 256, None, :], normals[start:start + 256, None, :]
        p = numpy.cross(d, e2[None])
        det = numpy.einsum("ntk,tk->nt", p, e1)
        ok = numpy.abs(det) > 1e-300
        inv = numpy.where(ok, 1.0 / numpy.where(ok, det, 1.0), 0.0)
        s_ = o - a[None]
        u = numpy.einsum("ntk,ntk->nt", s_, p) * inv
        q = numpy.cross(s_, e1[None])
        v = numpy.einsum("ntk,ntk->nt", d, q) * inv
        t = numpy.einsum("tk,ntk->nt", e2, q) * inv
        hit = ok & (u >= -1e-12) & (v >= -1e-12) & (u + v <= 1 + 1e-12)
        nearest = numpy.where(hit, numpy.abs(t), numpy.inf).argmin(axis=1)
        rows = numpy.arange(len(o))
        found = hit[rows, nearest]
        gaps[start:start + 256][found] = t[rows, nearest][found]
    return gaps


def _face_nodes(faces):
    """The node ids of `faces` (`Deck.faces`), corners and midsides, sorted."""
    return sorted({i for corners, mids in faces for i in corners + (mids or [])})


def _counter_triangles(deck, surface, length):
    """The element-face `surface` of `deck` as triangles (t, 3, 3) (m): each linear facet
    of its faces (`_facets`) in two or one."""
    faces = deck.faces(surface)
    ids = _face_nodes(faces)
    xyz = numpy.array([deck.nodes[i] for i in ids]) * length
    tris = []
    for f in _facets(faces, {i: k for k, i in enumerate(ids)}):
        tris.append(xyz[f[:3]])
        if f[3] >= 0:
            tris.append(xyz[[f[0], f[2], f[3]]])
    return numpy.array(tris)


def _symmetry_planes(deck, ids, xyz, eqs):
    """The symmetry planes the supports make through the contact nodes: nodes with one
    or two translations constrained, on a coordinate plane (a x = d rows)."""
    planes, size = [], float(numpy.ptp(xyz, axis=0).max()) or 1.0
    for axis in range(3):
        held = [k for k, i in enumerate(ids)
                if (i, axis + 1) not in eqs and any((i, d) in eqs for d in (1, 2, 3))]
        if not held:
            continue
        at = xyz[held, axis]
        if numpy.ptp(at) > 1e-9 * size:
            raise DeckError(f"contact nodes with their {'xyz'[axis]} displacement held do not lie on one plane "
                            f"(node {ids[held[numpy.argmax(abs(at - at[0]))]]}): fretting takes such supports "
                            "as symmetry planes")
        planes.append([1.0 if d == axis else 0.0 for d in range(3)] + [float(at.mean())])
    return numpy.array(planes).reshape(-1, 4)


def _facets(faces, index):
    """Linear facets (m, 4) of contact-node indices (-1 fourth: a triangle): linear
    faces as they are, quadratic ones through their midside nodes."""
    out = []
    for corners, mids in faces:
        c = [index[i] for i in corners]
        if mids is None:
            out.append(c + [-1] * (4 - len(c)))
            continue
        m = [index[i] for i in mids]
        for k in range(len(c)):
            out.append([c[k], m[k], m[k - 1], -1])
        out.append(m + [-1] * (4 - len(m)))
    return numpy.array(out, dtype=numpy.int64)


def model(deck, surface, counter, frames="counter-body", ccx="ccx", workdir=".", length=1.0, counter_deck=None):
    """The arrays of `Solver.from_stiffness` for the deck's element-face `surface`
    against the rigid `counter` (a [counter-body] table: shape, point, normal | radius,
    axis, approach, slide), with `frames` "counter-body" (every node's n the approach
    reversed, t the slide: the counter-body's motion is one rigid translation) or
    "body" (each node's own outward normal, t the slide projected; the counter-body's
    (n, t) then go to `Solver.set_foundation_frame` as "foundation_frame", so that its
    motion is the same rigid translation, projected onto each node's frame). `length`: metres per
    length unit of the deck (1e-3 for a deck in mm, N and MPa); the arrays are SI. Also
    the nodes' deck ids and positions (m), the linear facets and the symmetry planes.
    A counter-body of shape "surface" is the element-face surface it names of
    `counter_deck` (default: `deck`), in the same length unit."""
    faces = deck.faces(surface)
    ids = _face_nodes(faces)
    index = {i: k for k, i in enumerate(ids)}
    xyz = numpy.array([deck.nodes[i] for i in ids]) * length
    K, eqs = stiffness(deck, ccx, workdir)
    K = K / length  # N per deck length unit -> N/m
    dofs = numpy.array([[eqs.get((i, d), -1) for d in (1, 2, 3)] for i in ids], dtype=numpy.int64)
    planes = _symmetry_planes(deck, ids, xyz, eqs)
    facets = _facets(faces, index)
    approach = _unit(counter["approach"], "counter-body.approach")
    slide = _unit(counter.get("slide", numpy.eye(3)[numpy.argmin(abs(approach))]), "counter-body.slide")
    weights, body = surface_facets(xyz, facets, planes, slide)
    counter_frame = _counter_frames(approach, slide, planes, len(ids))
    frame = body if frames == "body" else counter_frame
    triangles = None
    if counter["shape"] == "surface":
        triangles = _counter_triangles(counter_deck or deck, counter["surface"], length)
    gaps = _gaps(counter, xyz, frame[:, 0, :], ids, triangles)
    # Each equation's node position orders K by nested dissection.
    positions = numpy.zeros((K.shape[0], 3))
    for (node, _), k in eqs.items():
        positions[k] = deck.nodes[node]
    # Each quadratic face's corners with the midside nodes beside them.
    flanks = [(index[c], [index[mids[k]], index[mids[k - 1]]]) for corners, mids in faces if mids
              for k, c in enumerate(corners)]
    return {"K": K, "contact_dofs": dofs, "frames": frame, "gaps": gaps, "weights": weights,
            "ids": ids, "xyz": xyz, "facets": facets, "planes": planes, "flanks": flanks, "length": length,
            "dof_positions": positions, "foundation_frame": None if frames != "body" else counter_frame[0, :2]}


def _counter_frames(approach, slide, planes, n_nodes):
    """Every node's frame (n, t, o) from the counter-body: n the approach reversed, t
    the slide made normal to it."""
    n = -approach
    t = slide - (slide @ n) * n
    if numpy.linalg.norm(t) < 1e-9:
        raise DeckError("counter-body.slide runs along the approach")
    t /= numpy.linalg.norm(t)
    for p in planes:
        if abs(n @ p[:3]) > 1e-9:
            raise DeckError(f"counter-body.approach crosses the symmetry plane {_plane_text(p)}")
    return numpy.broadcast_to(numpy.array([n, t, numpy.cross(n, t)]), (n_nodes, 3, 3)).copy()


def _plane_text(p):
    return f"{'xyz'[int(numpy.argmax(abs(p[:3])))]} = {p[3]:g}"


# The deck scene's tables and keys (the library checks [solver] and [[program]]).
_KEYS = {
    "": {"title", "description", "calculix", "counter-body", "contact", "solver", "program", "output"},
    "calculix": {"deck", "surface", "ccx", "frames", "remesh-every", "length-unit", "smooth-layers"},
    "counter-body": {"shape", "point", "normal", "radius", "axis", "approach", "slide", "surface", "deck"},
    "contact": {"mu", "wear"},
    "output": {"every", "worn-deck"},
}
_SHAPES = {"plane": {"point", "normal"}, "sphere": {"point", "radius"}, "cylinder": {"point", "axis", "radius"},
           "surface": {"surface"}}
# Keys a shape may have beside its own: the deck a counter-surface is read from.
_OPTIONAL = {"surface": {"deck"}}


def _check(scene):
    """Refuses unknown or missing keys and bad values of a deck scene, by key."""
    for table, keys in _KEYS.items():
        values = scene if table == "" else scene.get(table, {})
        if not isinstance(values, dict):
            raise DeckError(f"{table} must be a table")
        for k in values:
            if k not in keys:
                raise DeckError(f"{(table + '.') if table else ''}{k}: unknown key (known: {', '.join(sorted(keys))})")

    def need(table, key):
        values = scene if table == "" else scene.get(table, {})
        if key not in values:
            raise DeckError(f"{(table + '.') if table else ''}{key} is required")
        return values[key]

    def number(table, key, value, least, strict):
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not ok or value < least or (strict and value == least):
            raise DeckError(f"{table}.{key} = {value} must be a finite number {'>' if strict else '>='} {least}")

    need("", "title")
    need("calculix", "deck"), need("calculix", "surface")
    if scene["calculix"].get("frames", "counter-body") not in ("counter-body", "body"):
        raise DeckError('calculix.frames must be "counter-body" or "body"')
    remesh = scene["calculix"].get("remesh-every", 1)
    if not (isinstance(remesh, int) and not isinstance(remesh, bool) and remesh >= 1):
        raise DeckError(f"calculix.remesh-every = {remesh} must be a number of cycles >= 1")
    number("calculix", "length-unit", scene["calculix"].get("length-unit", 1.0), 0.0, True)
    layers = scene["calculix"].get("smooth-layers", 0)
    if not (isinstance(layers, int) and not isinstance(layers, bool) and 0 <= layers <= 100):
        raise DeckError(f"calculix.smooth-layers = {layers} must be a number of element layers from 0 to 100")
    c = scene.get("counter-body", {})
    shape = need("counter-body", "shape")
    if shape not in _SHAPES:
        raise DeckError(f'counter-body.shape = "{shape}": use {", ".join(_SHAPES)}')
    for key in sorted(_SHAPES[shape] | {"approach"}):
        need("counter-body", key)
    for key in sorted(c.keys() - _SHAPES[shape] - _OPTIONAL.get(shape, set()) - {"shape", "approach", "slide"}):
        raise DeckError(f"counter-body.{key}: a {shape} takes {', '.join(sorted(_SHAPES[shape]))}")
    for key in ("surface", "deck"):
        if key in c and not isinstance(c[key], str):
            raise DeckError(f"counter-body.{key} = {c[key]!r} must be a name (a string)")
    for key in ("point", "normal", "axis", "approach", "slide"):
        if key in c and not (isinstance(c[key], list) and len(c[key]) == 3
                             and all(isinstance(v, (int, float)) and math.isfinite(v) for v in c[key])):
            raise DeckError(f"counter-body.{key} = {c[key]} must be [x, y, z] (three finite numbers)")
    if "radius" in c:
        number("counter-body", "radius", c["radius"], 0.0, True)
    number("contact", "mu", need("contact", "mu"), 0.0, False)
    number("contact", "wear", scene["contact"].get("wear", 0.0), 0.0, False)
    every = scene.get("output", {}).get("every", 1)
    if not (isinstance(every, int) and every >= 1):
        raise DeckError(f"output.every = {every} must be an integer >= 1")


def _program(scene):
    """The program's increments (`_native.program_steps`) as numpy arrays."""
    text = _native.scene_text({"program": scene.get("program", [])})
    dt, time, cycle, ramp_end, cycle_end, forced, value = _native.program_steps(text)
    f, i = (lambda b: numpy.frombuffer(b, dtype="<f8")), (lambda b: numpy.frombuffer(b, dtype="<i8"))
    return {"dt": f(dt), "time": f(time), "cycle": i(cycle), "ramp_end": i(ramp_end).astype(bool),
            "cycle_end": i(cycle_end).astype(bool), "forced": i(forced).reshape(-1, 3).astype(bool),
            "value": f(value).reshape(-1, 3)}


def _check_planes(m, steps):
    """Refuses a program that moves the counter-body across a symmetry plane."""
    for p in m["planes"]:
        for k, name in ((1, "t"), (2, "o")):
            crosses = abs(m["frames"][:, k, :] @ p[:3]).max() > 1e-9
            if crosses and numpy.any(steps["value"][:, k] != 0):
                raise DeckError(f"program: the counter-body moves along {name}, across the symmetry plane "
                                f"{_plane_text(p)}: the mirrored part would slide the other way")


_HISTORY = ["increment", "cycle", "time_s", "d_n_m", "d_t_m", "d_o_m", "modelled_fraction", "normal_force_N", "tangential_force_t_N",
            "tangential_force_o_N", "force_x_N", "force_y_N", "force_z_N", "max_pressure_Pa", "contact_area_m2",
            "stick_area_m2", "edge_contact_nodes", "worn_volume_m3", "max_wear_m", "worn_volume_increment_m3",
            "dissipation_increment_J", "dissipation_total_J", "newton_iterations", "substeps"]


def _row(k, steps, info, edge_contact, fraction):
    d = info["foundation"]
    return [k + 1, int(steps["cycle"][k]), float(steps["time"][k]), *d, fraction, *info["force"], *info["force_global"],
            info["max_pressure"], info["contact_area"], info["stick_area"], edge_contact, info["worn_volume"],
            info["max_wear"], info["worn_volume_step"], info["dissipation_step"], info["dissipation_total"],
            info["iterations"], info["substeps"]]


def _edge_nodes(facets, planes, xyz):
    """Nodes on sides that belong to one facet and do not lie in a symmetry plane: where
    contact reaching them may be cut off by the surface's end."""
    count = {}
    for f in facets:
        f = [i for i in f if i >= 0]
        for a, b in zip(f, f[1:] + f[:1]):
            count[frozenset((a, b))] = count.get(frozenset((a, b)), 0) + 1
    edge = numpy.zeros(len(xyz), dtype=bool)
    on_plane = lambda i: any(abs(xyz[i] @ p[:3] - p[3]) < 1e-9 * (1 + abs(p[3])) for p in planes)
    for side, c in count.items():
        a, b = tuple(side)
        if c == 1 and not (on_plane(a) and on_plane(b)):
            edge[[a, b]] = True
    return edge


def _fields(m, state):
    import pandas

    p = state["p"]
    return pandas.DataFrame({
        "node": m["ids"], "x_m": m["xyz"][:, 0], "y_m": m["xyz"][:, 1], "z_m": m["xyz"][:, 2],
        "weight_m2": m["weights"], "gap0_m": m["gaps"], "pressure_Pa": state["pressure"], "P_n_N": p[:, 0],
        "P_t_N": p[:, 1], "P_o_N": p[:, 2], "slip_t_m": state["slip"][:, 0], "slip_o_m": state["slip"][:, 1],
        "wear_m": state["wear"], "status": numpy.array(["open", "stick", "slip"])[state["status"]],
    })


def write_worn(deck, m, state, path, moved=None):
    """The deck's model with each contact node moved by its wear gap along -n (or the
    nodes of `moved` {id: position} where given), and one *STATIC step loading it with
    the contact forces the counter-body exerts on the body, -(P_n n + P_t t + P_o o), the
    supports' reactions printed (FRETTING_SUPPORTS)."""
    lines = deck.lines_with(_worn(m, state) if moved is None else moved)
    held = sorted({n for n, _, _, _ in deck.supports})
    lines += ["*NSET, NSET=FRETTING_SUPPORTS"] + [", ".join(map(str, held[s:s + 16])) for s in range(0, len(held), 16)]
    lines += _step_supports(deck)
    force = -numpy.einsum("ij,ijk->ik", state["p"], m["frames"])
    lines += ["*STEP", "*STATIC", "*CLOAD"]
    for k, i in enumerate(m["ids"]):
        lines += [f"{i}, {d + 1}, {force[k, d]:.14g}" for d in range(3) if force[k, d] != 0.0]
    lines += ["*NODE PRINT, NSET=FRETTING_SUPPORTS, TOTALS=ONLY", "RF", "*NODE FILE", "U", "*EL FILE", "S", "*END STEP"]
    pathlib.Path(path).write_text("\n".join(lines) + "\n")


def _worn(m, state):
    """{node id: position in the deck's units} of the contact nodes moved by their wear
    gap along -n."""
    moved = (m["xyz"] - state["wear"][:, None] * m["frames"][:, 0, :]) / m["length"]
    return dict(zip(m["ids"], moved))


def relaxed(deck, original, moved, layers):
    """The contact nodes' motion `moved` {id: position} spread over the `layers` element
    layers below them: every node within `layers` elements of a moved node (through the
    elements' nodes) takes the harmonic interpolation (the graph Laplacian's, one
    equation per node and component) between the moved nodes' displacements and zero on
    the nodes one layer further, a component its support holds staying zero; positions
    from `original` {id: position}. So the wear that squashes the top elements alone is
    shared by `layers` of them. {id: position} of the moved and relaxed nodes."""
    import scipy.sparse
    import scipy.sparse.linalg

    neighbours = {}
    for _, ids in deck.elements.values():
        for i in ids:
            neighbours.setdefault(i, set()).update(ids)
    ring, seen = set(moved), set(moved)
    free = []
    for _ in range(layers + 1):
        ring = {j for i in ring for j in neighbours.get(i, ()) if j not in seen}
        seen |= ring
        free.append(ring)
    free = sorted(set().union(*free[:-1]))
    index = {i: k for k, i in enumerate(free)}
    shift = {i: numpy.asarray(x, dtype=float) - numpy.asarray(original[i], dtype=float) for i, x in moved.items()}
    held = {(n, d) for n, first, last, step in deck.supports if step == 0 for d in range(first, last + 1)}
    out = dict(moved)
    if not free:
        return out
    u = numpy.zeros((len(free), 3))
    for d in range(3):
        rows, cols, vals, rhs = [], [], [], numpy.zeros(len(free))
        for k, i in enumerate(free):
            if (i, d + 1) in held:
                rows.append(k), cols.append(k), vals.append(1.0)
                continue
            links = neighbours[i] - {i}
            rows.append(k), cols.append(k), vals.append(float(len(links)))
            for j in links:
                if j in index:
                    rows.append(k), cols.append(index[j]), vals.append(-1.0)
                elif j in shift:
                    rhs[k] += shift[j][d]
        a = scipy.sparse.csr_matrix((vals, (rows, cols)), shape=(len(free), len(free)))
        u[:, d] = scipy.sparse.linalg.spsolve(a.tocsc(), rhs)
    for i, k in index.items():
        out[i] = numpy.asarray(original[i], dtype=float) + u[k]
    return out


class _Host:
    """The deck's solver stepped through a program. With `remesh-every = N` the wear of
    every N cycles goes into the deck's geometry (the contact nodes moved by their wear
    gap along -n), CalculiX writes K of the worn deck, and a new solver on it (the old
    one's analysis reused) carries the state on (`Solver.carry`): the host's practice of
    applying wear to its mesh, without losing the tractions locked in by friction. The
    new solver keeps the first model's gaps, frames and weights, so its wear stays the
    whole run's and the gap g + w is the worn node's distance to the counter-body."""

    def __init__(self, scene, deck, out, counter_deck=None):
        self.scene, self.deck, self.out, self.counter_deck = scene, deck, out, counter_deck
        self.original = dict(deck.nodes)
        self.m = self._model()
        self.solver = self._solver(self.m["K"], None)
        self.remeshes = 0

    def _model(self):
        cx = self.scene["calculix"]
        return model(self.deck, cx["surface"], self.scene["counter-body"], cx.get("frames", "counter-body"),
                     cx.get("ccx", "ccx"), self.out / "calculix", cx.get("length-unit", 1.0), self.counter_deck)

    def _solver(self, K, previous):
        m, contact = self.m, self.scene["contact"]
        solver = Solver.from_stiffness(K, m["contact_dofs"], m["frames"], m["gaps"], m["weights"],
                                       mu=contact["mu"], wear=contact.get("wear", 0.0),
                                       solver=self.scene.get("solver"), upper=True, analysis_of=previous,
                                       dof_positions=None if previous else m["dof_positions"])
        if m["foundation_frame"] is not None:
            solver.set_foundation_frame(*m["foundation_frame"])
        return solver

    def step(self, dt, forced, value):
        """One step of `dt` to the drives `value` (forces where `forced`)."""
        for d in range(3):
            v = float(value[d])
            self.solver.set_drive(d, force=v) if forced[d] else self.solver.set_drive(d, position=v)
        self.solver.step(float(dt))

    def fraction(self):
        """The share of the body the deck models: a half per symmetry plane."""
        return 0.5 ** len(self.m["planes"])

    def worn(self):
        """{id: position} of the worn deck's nodes that move: the contact nodes by their
        wear gap along -n, and with `smooth-layers = N` the nodes of N element layers
        below them relaxed (`relaxed`)."""
        moved = _worn(self.m, self.solver.state())
        layers = self.scene["calculix"].get("smooth-layers", 0)
        return relaxed(self.deck, self.original, moved, layers) if layers else moved

    def remesh(self):
        """Moves the worn contact nodes into the deck, has CalculiX write K again and
        carries the state onto a solver of it."""
        self.deck.move(self.worn())
        cx = self.scene["calculix"]
        K = stiffness(self.deck, cx.get("ccx", "ccx"), self.out / "calculix")[0] / self.m["length"]
        previous = self.solver
        self.solver = self._solver(K, previous)
        self.solver.carry(previous.checkpoint())
        self.remeshes += 1


def run(scene, out, base=None, progress=None):
    """Runs a deck scene (a TOML path or a dict) into the folder `out` and returns a
    `fretting.Result` (history, fields, cycles, summary, out). `base`: the
    folder a dict scene's file names are relative to. `progress(k, n)` is called after
    each increment. A failed increment raises FrettingError after the outputs of the
    increments before it are written."""
    if not isinstance(scene, dict):
        path = pathlib.Path(scene)
        try:
            with open(path, "rb") as f:
                scene = _toml.load(f)
        except (OSError, ValueError) as e:
            raise DeckError(f"{path}: {e}") from None
        base = path.parent
    _check(scene)
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    folder = pathlib.Path(base or os.getcwd())
    deck = read(folder / scene["calculix"]["deck"])
    c = scene["counter-body"]
    counter_deck = read(folder / c["deck"], supports=False) if c["shape"] == "surface" and "deck" in c else None
    host = _Host(scene, deck, out, counter_deck)
    steps = _program(scene)
    _check_planes(host.m, steps)
    edge = _edge_nodes(host.m["facets"], host.m["planes"], host.m["xyz"])
    every = scene.get("output", {}).get("every", 1)
    remesh = scene["calculix"].get("remesh-every")
    rows, snaps, failure = [], [], None
    last_cycle = int(steps["cycle"].max()) if len(steps["cycle"]) else 0
    for k in range(len(steps["dt"])):
        try:
            host.step(steps["dt"][k], steps["forced"][k], steps["value"][k])
            c = int(steps["cycle"][k])
            if remesh and steps["cycle_end"][k] and c > 0 and c % remesh == 0 and c < last_cycle:
                host.remesh()
        except Exception as e:  # FrettingError: the state stays at the last converged increment
            failure = e
            break
        edge_contact = int(numpy.sum(edge & (host.solver.state()["status"] > 0)))
        rows.append(_row(k, steps, host.solver.info, edge_contact, host.fraction()))
        if steps["ramp_end"][k] and (c <= 1 or c == last_cycle or (c - 1) % every == 0):
            _snapshot(host, out, snaps, float(steps["time"][k]))
        if progress is not None:
            progress(k + 1, len(steps["dt"]))
    return _finish(scene, host, rows, snaps, out, failure)


def _snapshot(host, out, snaps, time):
    m = host.m
    text = host.solver._native.surface_vtu(m["xyz"].tobytes(), m["frames"].tobytes(), m["facets"].tobytes())
    (out / f"surface_{len(snaps):05}.vtu").write_text(text)
    snaps.append(time)
    (out / "surface.pvd").write_text(_native.series_pvd(snaps, "surface"))


def _finish(scene, host, rows, snaps, out, failure):
    import pandas

    history = pandas.DataFrame(rows, columns=_HISTORY)
    history.to_csv(out / "history.csv", index=False)
    (out / "cycles.csv").unlink(missing_ok=True)
    regime = _native.write_cycles(out, scene["contact"]["mu"], failure is None, host.fraction())
    cycles = pandas.read_csv(out / "cycles.csv") if regime else pandas.DataFrame()
    fields = _fields(host.m, host.solver.state())
    fields.to_csv(out / "fields.csv", index=False)
    if scene.get("output", {}).get("worn-deck", True):
        write_worn(host.deck, host.m, host.solver.state(), out / f"{host.deck.path.stem}_worn.inp", host.worn())
    try:
        from .plot import contact_run

        contact_run(history, fields, host.m["facets"], host.m["frames"], out / "contact.png")
    except ImportError:  # matplotlib is optional (fretting[plot])
        pass
    summary = _summary(scene, host, history, fields, failure, regime)
    (out / "summary.txt").write_text(summary)
    if failure is not None:
        raise failure
    return Result(history, fields, cycles, pandas.DataFrame(), pandas.DataFrame(), summary, out)


def _summary(scene, host, history, fields, failure, regime):
    c, deck, m = scene["counter-body"], host.deck, host.m
    planes = ", ".join(_plane_text(p) for p in m["planes"]) or "none"
    lines = [scene["title"], "",
             f"deck         {deck.path} ({len(deck.nodes)} nodes, {len(deck.elements)} elements, {m['K'].shape[0]} equations)",
             f"surface      {scene['calculix']['surface']}: {len(m['ids'])} contact nodes, {len(m['facets'])} facets, "
             f"area {m['weights'].sum():.6g} m^2; symmetry planes: {planes}",
             f"frames       {scene['calculix'].get('frames', 'counter-body')}; counter-body {c['shape']}"
             + (f" {c['surface']} of {c.get('deck', scene['calculix']['deck'])}" if c["shape"] == "surface" else "")
             + f", approach {c['approach']}",
             f"increments   {len(history)} of the program's" + ("" if failure is None else f"; stopped: {failure}")]
    if "remesh-every" in scene["calculix"]:
        lines.append(f"re-meshed    {host.remeshes} times (the wear moved into the deck, K written again)")
    if len(history):
        h = history.iloc[-1]
        lines += [f"at the end   force (x, y, z) = ({h.force_x_N:.6g}, {h.force_y_N:.6g}, {h.force_z_N:.6g}) N, "
                  f"largest pressure {h.max_pressure_Pa:.6g} Pa, contact area {h.contact_area_m2:.6g} m^2",
                  f"wear         worn volume {h.worn_volume_m3:.6g} m^3, largest wear gap {h.max_wear_m:.6g} m"]
        if regime:
            lines.append(f"regime       {regime} (cycles.csv)")
        lines += _quadratic_warning(m, fields)
        if scene["calculix"].get("frames") == "body":
            lines.append("note         frames = body: gaps and contact forces along each node's own normal; the "
                         "program's (d_n, d_t, d_o) is the counter-body's rigid translation, projected onto each node")
        far = int(numpy.sum(m["gaps"] >= FAR)) if scene["counter-body"]["shape"] == "surface" else 0
        if far:
            lines.append(f"warning      {far} contact nodes see no counter-body surface along their normal "
                         f"(their gap is taken as {FAR:g} m: no contact): the counter-body's surface ends before the "
                         "contact surface does")
        if history["edge_contact_nodes"].max() > 0:
            lines.append(f"warning      contact reached {history['edge_contact_nodes'].max()} nodes on the surface's "
                         "edge: the surface may cut the contact off (name a larger *SURFACE)")
    return "\n".join(lines) + "\n"


def _quadratic_warning(m, fields):
    """A warning when corner nodes of quadratic faces are open between midside nodes in
    contact: nodal contact on 20- and 10-node faces carries the load on the midside
    nodes (a serendipity face's consistent corner forces under a uniform pressure are
    negative), in fretting as in CalculiX's node-to-surface contact."""
    touching = (fields["status"] != "open").to_numpy()
    corners = {c for c, beside in m["flanks"] if not touching[c] and touching[beside].all()}
    if not corners:
        return []
    return [f"warning      {len(corners)} corner nodes of quadratic faces carry no contact force between "
            "midside nodes that do: the force is right, but pressure, slip and wear are the midside nodes' "
            "(linear elements, C3D8, on the contact layer give smooth fields)"]


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m fretting.calculix", description=__doc__.split("\n")[0])
    ap.add_argument("scene", help="a deck scene (TOML)")
    ap.add_argument("--out", required=True, help="the run folder")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)

    tty = sys.stderr.isatty()

    def progress(k, n):
        if not a.quiet and (k == n or k % max(1, n // (20 if tty else 10)) == 0):
            end = "" if tty and k < n else "\n"
            print(f"{chr(13) if tty else ''}increment {k} of {n}", end=end, file=sys.stderr, flush=True)

    try:
        r = run(a.scene, a.out, progress=progress)
    except (DeckError, _native.FrettingError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(r.summary, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
