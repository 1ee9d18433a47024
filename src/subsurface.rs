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
/// and y (default: the contact surface's extent), from the contact face (z's top or
/// bottom) into the body down to `spec.depth`, the mesh's own layers.
fn in_body(
    model: &Model,
    solver: &Solver,
    spec: &StressSpec,
    amplitudes: &[f64],
) -> Result<StressField> {
    let body = model.fe_body("output.stresses")?;
    let mut nodal = body.nodal_stresses(&displacement(model, solver, amplitudes)?);
    let surface = &model.surface;
    // The face's outward normal along z: +1 on the top, -1 on the bottom.
    let outward = surface.frames[0][0][2].signum();
    // On the contact face the stress vector sigma n = t is the contact's traction on
    // the body, t = -(P_n n + P_t t + P_o o) / I: exact where the elements' corner
    // values are least accurate; (sigma_xz, sigma_yz, sigma_zz) = outward t.
    let p = &solver.state().p;
    for (i, &node) in surface.nodes.iter().enumerate() {
        let [n, t, o] = surface.frames[i];
        let traction: [f64; 3] = std::array::from_fn(|k| {
            -outward * (p[3 * i] * n[k] + p[3 * i + 1] * t[k] + p[3 * i + 2] * o[k])
                / surface.weights[i]
        });
        [nodal[node][4], nodal[node][3], nodal[node][2]] = traction;
    }
    let extent = |k: usize| {
        let v = surface.st.iter().map(|p| p[k]);
        [v.clone().fold(f64::INFINITY, f64::min), v.fold(f64::NEG_INFINITY, f64::max)]
    };
    let [xs, ys, zs] = &body.mesh.axes;
    let face = if outward > 0.0 { zs[zs.len() - 1] } else { zs[0] };
    let (ia, ib) = box_lines([xs, ys], spec.x.unwrap_or(extent(0)), spec.y.unwrap_or(extent(1)))?;
    let mut kz: Vec<usize> =
        (0..zs.len()).filter(|&k| (face - zs[k]).abs() <= spec.depth * (1.0 + 1e-12)).collect();
    if outward > 0.0 {
        kz.reverse();
    }
    let mut stress = Vec::with_capacity(ia.len() * ib.len() * kz.len());
    for &k in &kz {
        for &j in &ib {
            stress.extend(ia.iter().map(|&i| nodal[body.mesh.node([i, j, k])]));
        }
    }
    Ok(StressField {
        x: ia.iter().map(|&i| xs[i]).collect(),
        y: ib.iter().map(|&j| ys[j]).collect(),
        z: kz.iter().map(|&k| (face - zs[k]).abs()).collect(),
        stress,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;
    use crate::state::Foundation;
    use crate::stepping::Load;

    /// A block pressed by a frictionless flat on its contact face (`face`, z's top or
    /// bottom), rollers on x = 0, y = 0 and the opposite face, and squeezed by a
    /// pressure `q` on x = 0.1 m: trilinear elements give the uniform stress
    /// sigma_xx = -q, sigma_zz = -E d / h - nu q exactly, at every point of the box.
    fn squeezed(face: &str, opposite: &str) -> StressField {
        let text = format!(
            "title = \"block\"\n[body]\nyoung = 210e9\npoisson = 0.3\n\
             mesh.x = {{ segments = [{{ to = 0.1, elements = 3 }}] }}\n\
             mesh.y = {{ segments = [{{ to = 0.1, elements = 3 }}] }}\n\
             mesh.z = {{ segments = [{{ to = 0.1, elements = 4 }}] }}\n\
             supports = [{{ face = \"xmin\", kind = \"symmetry\" }}, {{ face = \"ymin\", kind = \"symmetry\" }}, {{ face = \"{opposite}\", kind = \"symmetry\" }}]\n\
             loads = [{{ name = \"Q\", faces = [\"xmax\"], pressure = 1.0 }}]\n\
             [contact]\nface = \"{face}\"\nregion = [[0.0, 0.1], [0.0, 0.1]]\nprofile = {{ kind = \"flat\" }}\nmu = 0.0\nwear = 0.0\n\
             [[program]]\nkind = \"ramp\"\nincrements = 1\nindentation = 1e-5\n\
             [output.stresses]\ndepth = 0.05\n"
        );
        let scene = Scene::parse(&text).unwrap();
        let mut solver = scene.model.solver(scene.tribology, scene.options).unwrap();
        let q = [2e6];
        let at = Foundation { d_n: 1e-5, ..Foundation::default() };
        solver.step(1.0, Load::Patterns(&q), at).unwrap();
        on_box(&scene.model, &solver, scene.file.output.stresses.as_ref().unwrap(), &q).unwrap()
    }

    /// Fails if the face's traction is set with the top's sign on the bottom (4.3e7 Pa
    /// off there) or the layers are taken from the wrong face.
    #[test]
    fn a_squeezed_block_has_its_uniform_stress_below_either_z_face() {
        for (face, opposite) in [("zmax", "zmin"), ("zmin", "zmax")] {
            let field = squeezed(face, opposite);
            // The face and the layers to half the block's height, 0.025 m apart.
            let layers = [0.0, 0.025, 0.05];
            assert!(field.z.iter().zip(layers).all(|(z, l)| (z - l).abs() < 1e-15), "{face}");
            assert_eq!(field.z.len(), 3);
            assert_eq!((field.x.len(), field.y.len()), (4, 4));
            let want = [-2e6, 0.0, -210e9 * 1e-5 / 0.1 - 0.3 * 2e6, 0.0, 0.0, 0.0];
            let worst = field
                .stress
                .iter()
                .flat_map(|s| s.iter().zip(&want).map(|(a, b)| (a - b).abs()))
                .fold(0.0, f64::max);
            assert!(worst <= 1e-9 * want[2].abs(), "{face}: off by {worst:e} Pa");
        }
    }
}
