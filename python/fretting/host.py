"""A host's own stiffness stepped from Python: the C ABI's `fretting_create`,
`fretting_step` and `fretting_get_state` (docs/c-abi.md), for a K from any FE code
(scipy.sparse), the contact nodes' DOFs, frames, gaps and weights.

    import fretting
    m = fretting.export_model("examples/scenes/fig3_wear_cycles.toml")  # or your own K
    s = fretting.Solver.from_stiffness(**m, mu=0.3, wear=1e-11)
    s.set_foundation(d_n=5e-5)
    s.step(1.0)
    s.info["force"], s.state()["pressure"]

Units are SI: K in N/m, gaps and positions in m, weights in m^2, forces in N.
"""
import numpy

from . import _native

__all__ = ["Solver", "export_model", "surface_facets"]

_DIRECTIONS = {"n": 0, "t": 1, "o": 2, 0: 0, 1: 1, 2: 2}


def _f64(x, shape=None, name="array"):
    a = numpy.ascontiguousarray(x, dtype="<f8")
    if shape is not None and a.shape[1:] != shape[1:]:
        raise ValueError(f"{name} has shape {a.shape}, expected (n,) + {shape[1:]}")
    return a.tobytes()


def _i64(x):
    return numpy.ascontiguousarray(x, dtype="<i8").tobytes()


def _solver_text(solver):
    """The TOML text of a `[solver]` table given as a dict (the scene's keys)."""
    return _native.scene_text(dict(solver or {}))


class Solver:
    """A solver of a host's K, stepped one call at a time (`from_stiffness`).

    Between steps set how the foundation moves (`set_foundation`, `set_drive`); each
    `step(dt, F)` solves to the load F on K's DOFs at the step's end, sub-divided to the
    solver's accuracy (`solver={"accuracy": 1e-2}` by default, as a scene's; `{"stepping":
    "fixed"}` takes exactly one increment per step). A failed step raises FrettingError
    and leaves the state at the last converged step. The solves release the GIL."""

    def __init__(self, native, weights):
        self._native = native
        self._weights = numpy.array(weights, dtype=float)

    @classmethod
    def from_stiffness(cls, K, contact_dofs, frames, gaps, weights, mu=0.0, wear=0.0, solver=None,
                       dof_positions=None, analysis_of=None, upper=False):
        """K: a square scipy.sparse matrix (or anything with `tocsr()`), both triangles
        unless `upper` (only col >= row stored). `contact_dofs[n][3]`: the DOF of each
        contact node's x, y, z displacement, -1 where that component is constrained.
        `frames[n][3][3]`: rows n (towards the foundation), t, o. `gaps[n]` (m),
        `weights[n]` I_i (m^2), `mu`, `wear` Archard's k (1/Pa). `solver`: a dict of the
        scene's `[solver]` keys (docs/scenes.md). `dof_positions[n_dofs][3]` (m): order K
        by nested dissection; `analysis_of`: an earlier Solver of a K of the same pattern
        (its ordering and symbolic factorisation reused)."""
        K = K.tocsr()
        K.sum_duplicates()
        K.sort_indices()
        if K.shape[0] != K.shape[1]:
            raise ValueError(f"K must be square, it is {K.shape[0]} x {K.shape[1]}")
        native = _native.HostSolver.from_stiffness(
            K.shape[0], _i64(K.indptr), _i64(K.indices), _f64(K.data), bool(upper),
            _i64(contact_dofs), _f64(frames), _f64(gaps), _f64(weights), float(mu), float(wear),
            _solver_text(solver), None if dof_positions is None else _f64(dof_positions),
            None if analysis_of is None else analysis_of._native)
        return cls(native, weights)

    def set_foundation(self, d_n=0.0, d_t=0.0, d_o=0.0):
        """Every direction of the foundation driven to this position (m) for the next steps."""
        self._native.set_foundation(float(d_n), float(d_t), float(d_o))

    def set_foundation_frame(self, n=None, t=None):
        """The foundation's own frame for the next steps: `n` the body's outward normal it
        faces, `t` its first tangent (global, unit, orthogonal; o = n x t). The
        positions and forces of `set_foundation` and `set_drive` are then along it, the
        foundation moved rigidly and projected onto each node's frame (the rig's force
        along n is `info["force_global"] . n`, along t minus `. t`). No arguments: along
        each contact node's own frame (the default). Set it before the first step: the
        foundation's position is read in the frame in use."""
        as3 = lambda v: None if v is None else [float(x) for x in numpy.asarray(v, dtype=float).reshape(3)]
        self._native.set_foundation_frame(as3(n), as3(t))

    def set_drive(self, direction, position=None, force=None):
        """Direction "n", "t" or "o" (or 0, 1, 2) driven to a `position` (m) or by a
        `force` (N) the rig applies to the foundation."""
        if (position is None) == (force is None):
            raise ValueError("give one of position and force")
        if direction not in _DIRECTIONS:
            raise ValueError(f"direction {direction!r}: use 'n', 't' or 'o'")
        value = force if position is None else position
        self._native.set_drive(_DIRECTIONS[direction], position is None, float(value))

    def step(self, dt, F=None):
        """One step of `dt` (s) to the external load `F` (N, on K's DOFs; None: none)."""
        self._native.step(float(dt), None if F is None else _f64(F))

    @property
    def info(self):
        """The state's scalars as a dict (the C ABI's FrettingInfo by name; SI units)."""
        return self._native.info()

    def state(self):
        """Per contact node: `p` (n, 3) forces (P_n, P_t, P_o) the body exerts on the
        foundation in each node's frame (N), `pressure` P_n / I_i (Pa), `slip` (n, 2)
        the last step's slip along (t, o) (m), `wear` gap (m), `status` (0 open, 1
        stick, 2 slip)."""
        raw = self._native.state()
        p = numpy.frombuffer(raw["p"], dtype="<f8").reshape(-1, 3)
        return {
            "p": p,
            "pressure": p[:, 0] / self._weights,
            "slip": numpy.frombuffer(raw["slip"], dtype="<f8").reshape(-1, 2),
            "wear": numpy.frombuffer(raw["wear"], dtype="<f8"),
            "status": numpy.frombuffer(raw["status"], dtype="<i8"),
        }

    def checkpoint(self):
        """The state and the drive as bytes (`restore` takes them back)."""
        return self._native.save()

    def restore(self, data):
        """Restores a `checkpoint` of a solver of the same surface."""
        self._native.restore(bytes(data))

    def carry(self, data):
        """Carries a `checkpoint` of a solver of the same contact nodes on another K (your
        mesh after its geometry changed, the wear moved into it): forces, wear, slip
        references, statuses and the drive go on here; the first step measures its slips
        from the carried displacements. Only the sizes are checked."""
        self._native.carry(bytes(data))


def export_model(scene, base=None):
    """A scene's FE body as a host would give it: a dict of `K` (scipy.sparse CSR, N/m),
    `contact_dofs`, `frames`, `gaps` and `weights` for `Solver.from_stiffness`."""
    import scipy.sparse

    from . import _scene

    text, folder = _scene(scene, base)
    n, (indptr, indices, data, dofs, frames, gaps, weights) = _native.export_model(text, folder)
    f = lambda b: numpy.frombuffer(b, dtype="<f8")
    i = lambda b: numpy.frombuffer(b, dtype="<i8")
    return {
        "K": scipy.sparse.csr_matrix((f(data), i(indices), i(indptr)), shape=(n, n)),
        "contact_dofs": i(dofs).reshape(-1, 3),
        "frames": f(frames).reshape(-1, 3, 3),
        "gaps": f(gaps),
        "weights": f(weights),
    }


def surface_facets(xyz, facets, planes=None, tangent=None):
    """Weights I_i (m^2) and frames (n, 3, 3) of contact nodes `xyz` (n, 3) from their
    facets (m, 4) of node indices counter-clockwise seen from the foundation (-1 as
    the 4th makes a triangle), with symmetry planes (k, 4) = (a, b, c, d) of
    a x + b y + c z = d. t is the one `tangent` direction (default: the global axis
    least aligned with the surface's total area vector) projected onto every node."""
    planes = numpy.zeros((0, 4)) if planes is None else planes
    w, fr, _ = _native.surface_facets(_f64(xyz), _i64(facets), _f64(planes),
                                      None if tangent is None else tuple(float(c) for c in tangent))
    return numpy.frombuffer(w, dtype="<f8"), numpy.frombuffer(fr, dtype="<f8").reshape(-1, 3, 3)
