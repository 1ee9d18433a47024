//! The step API for a host's own K (`fretting.Solver`): the library's `host::Host`,
//! as the C ABI's handle is. Arrays cross as little-endian bytes (numpy's `tobytes()`
//! and `frombuffer`), which the stable ABI of Python 3.8 allows; the pure-Python part
//! (`fretting/host.py`) shapes them.
use crate::raise;
use fretting::csr::{Storage, SymmetricCsr};
use fretting::host::{Host, HostArrays, Order};
use fretting::output::SurfaceNodes;
use fretting::state::Drive;
use fretting::stepping::Tribology;
use fretting::surface::{Facet, FacetGeometry, Plane};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::sync::Mutex;

/// The 8-byte little-endian values of `bytes` (numpy's `tobytes()` of a `dtype`
/// array), named `key` in errors.
fn values<T>(bytes: &[u8], key: &str, dtype: &str, of: fn([u8; 8]) -> T) -> PyResult<Vec<T>> {
    if bytes.len() % 8 != 0 {
        let n = bytes.len();
        return Err(PyValueError::new_err(format!("{key}: {n} bytes are no {dtype} array")));
    }
    Ok(bytes.chunks_exact(8).map(|c| of(c.try_into().unwrap())).collect())
}

fn f64s(bytes: &[u8], key: &str) -> PyResult<Vec<f64>> {
    values(bytes, key, "float64", f64::from_le_bytes)
}

fn i64s(bytes: &[u8], key: &str) -> PyResult<Vec<i64>> {
    values(bytes, key, "int64", i64::from_le_bytes)
}

fn f64_bytes<'py>(py: Python<'py>, v: impl IntoIterator<Item = f64>) -> Bound<'py, PyBytes> {
    let b: Vec<u8> = v.into_iter().flat_map(f64::to_le_bytes).collect();
    PyBytes::new(py, &b)
}

fn i64_bytes<'py>(py: Python<'py>, v: impl IntoIterator<Item = i64>) -> Bound<'py, PyBytes> {
    let b: Vec<u8> = v.into_iter().flat_map(i64::to_le_bytes).collect();
    PyBytes::new(py, &b)
}

/// `values` of length `n * per` (`key` names the array in errors).
fn sized(values: Vec<f64>, n: usize, per: usize, key: &str) -> PyResult<Vec<f64>> {
    if values.len() != n * per {
        return Err(raise(fretting::Error::invalid(
            key,
            format!("{key} has {} values, {n} contact nodes need {}", values.len(), n * per),
        )));
    }
    Ok(values)
}

/// A solver of a host's K stepped one call at a time.
#[pyclass(module = "fretting._native")]
pub struct HostSolver {
    host: Mutex<Host>,
}

impl HostSolver {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Host>> {
        self.host.lock().map_err(|_| PyValueError::new_err("the solver was poisoned by a panic"))
    }
    fn with<T>(&self, f: impl FnOnce(&mut Host) -> fretting::Result<T>) -> PyResult<T> {
        f(&mut *self.lock()?).map_err(raise)
    }
}

#[pymethods]
impl HostSolver {
    /// `Host::from_stiffness` of K (`n` DOFs, CSR arrays, `upper`: only col >= row
    /// stored), the contact nodes' DOFs (0-based, -1 where constrained), frames, gaps,
    /// weights, mu, k and the `[solver]` table's TOML text; the GIL released.
    #[staticmethod]
    #[pyo3(signature = (n, indptr, indices, data, upper, node_dofs, frames, gaps, weights, mu, wear, solver, dof_positions=None, analysis_of=None))]
    #[allow(clippy::too_many_arguments)]
    fn from_stiffness(
        py: Python<'_>,
        n: usize,
        indptr: &[u8],
        indices: &[u8],
        data: &[u8],
        upper: bool,
        node_dofs: &[u8],
        frames: &[u8],
        gaps: &[u8],
        weights: &[u8],
        mu: f64,
        wear: f64,
        solver: &str,
        dof_positions: Option<&[u8]>,
        analysis_of: Option<PyRef<'_, HostSolver>>,
    ) -> PyResult<HostSolver> {
        let raw_dofs = i64s(node_dofs, "contact_dofs")?;
        if raw_dofs.len() % 3 != 0 {
            return Err(raise(fretting::Error::invalid(
                "contact_dofs",
                "contact_dofs needs 3 DOFs (x, y, z) per contact node",
            )));
        }
        let nc = raw_dofs.len() / 3;
        let (row_ptr, col_idx, values) =
            (i64s(indptr, "K.indptr")?, i64s(indices, "K.indices")?, f64s(data, "K.data")?);
        let frames = fretting::host::frames(&sized(f64s(frames, "frames")?, nc, 9, "frames")?);
        let gaps = sized(f64s(gaps, "gaps")?, nc, 1, "gaps")?;
        let weights = sized(f64s(weights, "weights")?, nc, 1, "weights")?;
        let positions = dof_positions.map(|b| f64s(b, "dof_positions")).transpose()?;
        let options = fretting::scene::solver_options_of(solver).map_err(raise)?;
        let like = analysis_of.as_ref().map(|h| h.lock()).transpose()?;
        let build = |like: Option<&Host>| -> fretting::Result<Host> {
            let storage = if upper { Storage::Upper } else { Storage::Full };
            let k = SymmetricCsr::from_raw(n, &row_ptr, &col_idx, &values, storage, 0)?;
            let dofs = fretting::host::node_dofs(&raw_dofs, "contact_dofs", n, 0, "DOFs")?;
            let xyz: Vec<[f64; 3]>;
            let order = match (like, &positions) {
                (Some(h), _) => Order::Like(&h.solver),
                (None, Some(p)) => {
                    xyz = fretting::host::points(p);
                    Order::Positions(&xyz)
                }
                (None, None) => Order::Amd,
            };
            let tribology = Tribology { mu, wear };
            Host::from_stiffness(&k, dofs, frames, gaps, weights, tribology, options, order)
        };
        // The guard of `analysis_of` stays with the GIL; a solver of its own is built
        // without it.
        let host = match like {
            Some(h) => build(Some(&h)),
            None => py.detach(|| build(None)),
        };
        Ok(HostSolver { host: Mutex::new(host.map_err(raise)?) })
    }

    /// The foundation's position (d_n, d_t, d_o) for the next steps (m).
    fn set_foundation(&self, d_n: f64, d_t: f64, d_o: f64) -> PyResult<()> {
        self.with(|h| h.set_foundation([d_n, d_t, d_o]))
    }

    /// The foundation's own frame (n, t: global, unit, orthogonal), or None for each
    /// node's own frame.
    #[pyo3(signature = (n=None, t=None))]
    fn set_foundation_frame(&self, n: Option<[f64; 3]>, t: Option<[f64; 3]>) -> PyResult<()> {
        let frame = match (n, t) {
            (Some(n), Some(t)) => Some((n, t)),
            (None, None) => None,
            _ => {
                return Err(pyo3::exceptions::PyValueError::new_err(
                    "give both n and t, or neither",
                ))
            }
        };
        self.with(|h| h.set_foundation_frame(frame))
    }

    /// Direction 0 (n), 1 (t) or 2 (o) driven to a position (m) or by a force (N).
    fn set_drive(&self, direction: i64, force: bool, value: f64) -> PyResult<()> {
        let drive = if force { Drive::Force(value) } else { Drive::Position(value) };
        self.with(|h| h.set_drive(direction, drive))
    }

    /// One step of `dt` (s) to the load `f` on K's DOFs (float64 bytes; None: no
    /// load), the GIL released. On failure the state is untouched.
    #[pyo3(signature = (dt, f=None))]
    fn step(&self, py: Python<'_>, dt: f64, f: Option<&[u8]>) -> PyResult<()> {
        let f = f.map(|b| f64s(b, "F")).transpose()?;
        py.detach(|| self.with(|h| h.step(dt, f.as_deref()).map(|_| ())))
    }

    /// The state's scalars (`FrettingInfo`'s, by name).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let h = self.lock()?;
        let (s, st) = (&h.solver, h.solver.state());
        let (sum, f, d) = (s.summary(), st.foundation, PyDict::new(py));
        d.set_item("n_dofs", s.bulk().n_dofs())?;
        d.set_item("n_contact", s.n_nodes())?;
        d.set_item("n_rigid", s.bulk().n_rigid())?;
        d.set_item("time", st.time)?;
        d.set_item("increments", st.increments)?;
        d.set_item("iterations", st.last.newton.iterations)?;
        d.set_item("residual", st.last.newton.residual)?;
        d.set_item("n_open", sum.open)?;
        d.set_item("n_stick", sum.stick)?;
        d.set_item("n_slip", sum.slip)?;
        d.set_item("force", sum.force)?;
        d.set_item("force_global", s.force_global())?;
        d.set_item("max_pressure", sum.max_pressure)?;
        d.set_item("contact_area", sum.contact_area)?;
        d.set_item("stick_area", sum.stick_area)?;
        d.set_item("worn_volume", sum.worn_volume)?;
        d.set_item("max_wear", sum.max_wear)?;
        d.set_item("dissipation_step", sum.dissipation_step)?;
        d.set_item("dissipation_total", sum.dissipation_total)?;
        d.set_item("foundation", [f.d_n, f.d_t, f.d_o])?;
        d.set_item("worn_volume_step", st.last.worn_volume)?;
        d.set_item("substeps", st.last.substeps)?;
        d.set_item("worn_volume_error_step", st.last.worn_volume_error)?;
        Ok(d)
    }

    /// The per-node results as bytes: p (P_n, P_t, P_o per node, N), slip (the last
    /// step's, t and o, m), wear (m), status (int64: 0 open, 1 stick, 2 slip).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let (p, slip, wear, status) = self.with(|h| {
            let st = h.solver.state();
            Ok((
                st.p.clone(),
                st.last_slip.as_flattened().to_vec(),
                st.wear.clone(),
                st.status.iter().map(|s| *s as i64).collect::<Vec<_>>(),
            ))
        })?;
        d.set_item("p", f64_bytes(py, p))?;
        d.set_item("slip", f64_bytes(py, slip))?;
        d.set_item("wear", f64_bytes(py, wear))?;
        d.set_item("status", i64_bytes(py, status))?;
        Ok(d)
    }

    /// The state on the host's facets as VTU text (`output::facets_vtu`): nodes `xyz`
    /// and `frames` as given at creation, `facets` of 4 node indices each (-1 fourth
    /// for a triangle).
    fn surface_vtu(&self, xyz: &[u8], frames: &[u8], facets: &[u8]) -> PyResult<String> {
        let h = self.lock()?;
        let n = h.solver.n_nodes();
        let xyz = fretting::host::points(&sized(f64s(xyz, "xyz")?, n, 3, "xyz")?);
        let frames = fretting::host::frames(&sized(f64s(frames, "frames")?, n, 9, "frames")?);
        let cells: Vec<Vec<usize>> = Facet::from_rows(&i64s(facets, "facets")?, n, 0)
            .map_err(raise)?
            .iter()
            .map(|f| f.nodes().to_vec())
            .collect();
        let nodes = SurfaceNodes { xyz: &xyz, frames: &frames, weights: h.solver.weights() };
        Ok(fretting::output::facets_vtu(nodes, &cells, h.solver.state()))
    }

    /// A checkpoint of the state and the drive (`Host::save`).
    fn save<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b = self.with(|h| Ok(h.save()))?;
        Ok(PyBytes::new(py, &b))
    }

    /// Restores a checkpoint of `save` made on a solver of the same surface.
    fn restore(&self, bytes: &[u8]) -> PyResult<()> {
        self.with(|h| h.restore(bytes))
    }

    /// Carries a checkpoint of `save` made on another body of the same contact nodes
    /// (`Host::carry`).
    fn carry(&self, bytes: &[u8]) -> PyResult<()> {
        self.with(|h| h.carry(bytes))
    }
}

/// `FacetGeometry::new`: the weights and frames (bytes) and the tangent direction of
/// the surface of nodes `xyz`, facets (4 indices each, -1 fourth for a triangle),
/// symmetry planes (a, b, c, d each) and an optional tangent direction.
#[pyfunction]
#[pyo3(signature = (xyz, facets, planes, tangent=None))]
pub fn surface_facets<'py>(
    py: Python<'py>,
    xyz: &[u8],
    facets: &[u8],
    planes: &[u8],
    tangent: Option<[f64; 3]>,
) -> PyResult<(Bound<'py, PyBytes>, Bound<'py, PyBytes>, [f64; 3])> {
    let xyz = fretting::host::points(&f64s(xyz, "xyz")?);
    let list = Facet::from_rows(&i64s(facets, "facets")?, xyz.len(), 0).map_err(raise)?;
    let planes = Plane::from_rows(&f64s(planes, "planes")?);
    let g = FacetGeometry::new(&xyz, &list, &planes, tangent).map_err(raise)?;
    Ok((
        f64_bytes(py, g.weights),
        f64_bytes(py, g.frames.as_flattened().as_flattened().iter().copied()),
        g.tangent,
    ))
}

/// `HostArrays::of` a scene's model: (n, indptr, indices, data, node_dofs, frames, gaps,
/// weights) as bytes, K in full CSR, -1 for a constrained component.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn export_model<'py>(
    py: Python<'py>,
    text: &str,
    dir: std::path::PathBuf,
) -> PyResult<(usize, [Bound<'py, PyBytes>; 7])> {
    let scene = fretting::scene::Scene::parse_in(text, &dir).map_err(raise)?;
    let a = HostArrays::of(&scene.model, "export_model").map_err(raise)?;
    let (cp, ri, kv) = (a.k.symbolic().col_ptr(), a.k.symbolic().row_idx(), a.k.val());
    Ok((
        a.k.nrows(),
        [
            i64_bytes(py, cp.iter().map(|&v| v as i64)),
            i64_bytes(py, ri.iter().map(|&v| v as i64)),
            f64_bytes(py, kv.iter().copied()),
            i64_bytes(py, a.raw_node_dofs()),
            f64_bytes(py, a.frames.as_flattened().as_flattened().iter().copied()),
            f64_bytes(py, a.gaps),
            f64_bytes(py, a.weights),
        ],
    ))
}

/// A host's load program (`[[program]]` tables as TOML text, `scene::program_of`) as
/// arrays per increment: `(dt, time, cycle, ramp_end, cycle_end, forced, value)`, the
/// last two of three per increment (n, t, o): whether the direction is force-driven,
/// and its position (m) or force (N) at the increment's end.
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn program_steps<'py>(py: Python<'py>, text: &str) -> PyResult<[Bound<'py, PyBytes>; 7]> {
    let program = fretting::scene::program_of(text).map_err(raise)?;
    let steps: Vec<_> = program.schedule().iter().collect();
    let drives: Vec<[Drive; 3]> = steps.iter().map(|s| s.to.drive()).collect();
    let flag = |b: bool| b as i64;
    Ok([
        f64_bytes(py, steps.iter().map(|s| s.dt)),
        f64_bytes(py, steps.iter().map(|s| s.to.time)),
        i64_bytes(py, steps.iter().map(|s| s.cycle as i64)),
        i64_bytes(py, steps.iter().map(|s| flag(s.ramp_end))),
        i64_bytes(py, steps.iter().map(|s| flag(s.cycle_end))),
        i64_bytes(py, drives.iter().flatten().map(|d| flag(matches!(d, Drive::Force(_))))),
        f64_bytes(
            py,
            drives.iter().flatten().map(|d| match *d {
                Drive::Position(x) | Drive::Force(x) => x,
            }),
        ),
    ])
}

/// A ParaView series (`output::series_pvd`) of `kind_NNNNN.vtu` files at `times` (s),
/// numbered from 0.
#[pyfunction]
pub fn series_pvd(times: Vec<f64>, kind: &str) -> String {
    fretting::output::series_pvd(times.into_iter().zip(0..), kind)
}

/// The computed cycles of a host's run folder `dir` (its history.csv with the
/// program's columns, `regime::cycles`) written to cycles.csv (`output::write_cycles`,
/// of the modelled `fraction` of the body); returns the run's regime in words (empty
/// without cycles). `complete`: whether the last cycle ran to its end.
#[pyfunction]
pub fn write_cycles(
    dir: std::path::PathBuf,
    mu: f64,
    complete: bool,
    fraction: f64,
) -> PyResult<String> {
    use fretting::regime;
    let rows = fretting::output::history_columns(&dir, &regime::COLUMNS).map_err(raise)?;
    let cycles = regime::cycles(&rows, mu, complete);
    if cycles.is_empty() {
        return Ok(String::new());
    }
    fretting::output::write_cycles(&dir, &cycles, fraction).map_err(raise)?;
    Ok(regime::run_regime(&cycles))
}
