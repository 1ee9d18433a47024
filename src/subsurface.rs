//! The stresses below the contact surface of a solved state, on the box of
//! `[output.stresses]` (`scene::StressSpec`): a half-space's in closed form from the
//! contact tractions (`halfspace::stress`), an FE body's from its displacement field
//! under the load patterns' amplitudes (`fe::Body::nodal_stresses`). The program's
//! snapshots and criteria, the C ABI and the FMU all read them here.
use crate::bulk::Bulk;
use crate::error::Result;
use crate::halfspace::stress::{box_lines, StressField, Tractions};
use crate::model::Model;
use crate::scene::StressSpec;
use crate::stepping::Solver;

/// The stresses (Pa) on `spec`'s box at `solver`'s state of `model`, the load patterns
/// at `amplitudes` (an FE body's only: a half-space carries no patterns).
pub fn on_box(
    model: &Model,
    solver: &Solver,
    spec: &StressSpec,
    amplitudes: &[f64],
) -> Result<StressField> {
    let Bulk::HalfSpace(hs) = solver.bulk() else {
        return in_body(model, solver, spec, amplitudes);
    };
    let tractions = Tractions::of(&hs.influence, &model.surface, &solver.state().p);
    let all = [f64::NEG_INFINITY, f64::INFINITY];
    tractions.on_box(
        spec.x.unwrap_or(all),
        spec.y.unwrap_or(all),
        &spec.depths()?,
        model.body.material(),
    )
}

/// The full displacement field (m) of `model`'s FE body at `solver`'s state under the
/// load patterns at `amplitudes`: one back-substitution.
pub fn displacement(model: &Model, solver: &Solver, amplitudes: &[f64]) -> Result<Vec<f64>> {
    let body = model.fe_body("output.body")?;
    let mut f = vec![0.0; body.n_free];
    for (a, p) in amplitudes.iter().zip(&model.patterns) {
        f.iter_mut().zip(&p.force).for_each(|(x, y)| *x += a * y);
    }
    solver.displacement(&f)
}

/// An FE body's stresses on the box of `spec`: at its mesh's nodes inside the box's x
/// and y (default: the contact surface's extent), from the top face (the contact's)
/// down to `spec.depth`, the mesh's own layers.
fn in_body(
    model: &Model,
    solver: &Solver,
    spec: &StressSpec,
    amplitudes: &[f64],
) -> Result<StressField> {
    let body = model.fe_body("output.stresses")?;
    let mut nodal = body.nodal_stresses(&displacement(model, solver, amplitudes)?);
    let surface = &model.surface;
    // On the contact face the stress vector is the contact's traction (the body's
    // share of -(P_n n + P_t t + P_o o) / I, n outward = +z): exact where the
    // elements' corner values are least accurate.
    let p = &solver.state().p;
    for (i, &node) in surface.nodes.iter().enumerate() {
        let [n, t, o] = surface.frames[i];
        let traction: [f64; 3] = std::array::from_fn(|k| {
            -(p[3 * i] * n[k] + p[3 * i + 1] * t[k] + p[3 * i + 2] * o[k]) / surface.weights[i]
        });
        [nodal[node][4], nodal[node][3], nodal[node][2]] = traction;
    }
    let extent = |k: usize| {
        let v = surface.st.iter().map(|p| p[k]);
        [v.clone().fold(f64::INFINITY, f64::min), v.fold(f64::NEG_INFINITY, f64::max)]
    };
    let [xs, ys, zs] = &body.mesh.axes;
    let top = zs[zs.len() - 1];
    let (ia, ib) = box_lines([xs, ys], spec.x.unwrap_or(extent(0)), spec.y.unwrap_or(extent(1)))?;
    let kz: Vec<usize> =
        (0..zs.len()).rev().filter(|&k| top - zs[k] <= spec.depth * (1.0 + 1e-12)).collect();
    let mut stress = Vec::with_capacity(ia.len() * ib.len() * kz.len());
    for &k in &kz {
        for &j in &ib {
            stress.extend(ia.iter().map(|&i| nodal[body.mesh.node([i, j, k])]));
        }
    }
    Ok(StressField {
        x: ia.iter().map(|&i| xs[i]).collect(),
        y: ib.iter().map(|&j| ys[j]).collect(),
        z: kz.iter().map(|&k| top - zs[k]).collect(),
        stress,
    })
}
