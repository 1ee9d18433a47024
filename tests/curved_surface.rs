//! A slide on a curved contact face whose frames come from its facets
//! (`FacetGeometry`): the frames are one field, so a foundation motion along t slides the
//! whole face one way and the contact pulls back along it only.
//!
//! The body: an elliptic dome z = -x^2/2Rx - y^2/2Ry with bumps, on a grid off its
//! centre in x (mirror-symmetric about y = 0 only), its compliance the flat half-space's influence coefficients at the nodes' (x, y),
//! turned into global coordinates and given to the solver as a host's condensed
//! compliance on (x, y, z) of every node (`Condensation::of_condensed`), which projects
//! it onto each node's frame. The foundation: the plane z = 0, gaps along the normals.
use fretting::bulk::Bulk;
use fretting::condense::{Condensation, Condensed};
use fretting::fe::Material;
use fretting::halfspace::{Constants, Influence};
use fretting::state::Foundation;
use fretting::stepping::{Load, Solver, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Facet, FacetGeometry, Profile};

type Frame = [[f64; 3]; 3];
const N: [usize; 2] = [20, 18];
const H: f64 = 1.5e-4;
const R: [f64; 2] = [0.010, 0.007];
const DEPTH: f64 = 4e-5;
/// Gross slip would start near mu DEPTH (2-nu)/(2(1-nu)) = 2.9e-5 m: partial slip.
const SLIDE: f64 = 1e-5;

/// The dome's height (m): elliptic, with bumps of 2 µm that are odd in x.
fn height(x: f64, y: f64) -> f64 {
    -x * x / (2.0 * R[0]) - y * y / (2.0 * R[1]) + 2e-6 * (7e3 * x + 1.0).sin() * (5e3 * y).cos()
}

struct Dome {
    xyz: Vec<[f64; 3]>,
    facets: Vec<Facet>,
    /// Global compliance (m/N) on (x, y, z) of every node, row-major.
    compliance: Vec<f64>,
}

fn dome() -> Dome {
    let (hx, hy) = (H * N[0] as f64 / 2.0, H * N[1] as f64 / 2.0);
    let region = [[-hx + 3.7e-5, hx + 3.7e-5], [-hy, hy]];
    let surface = ContactSurface::half_space(region, N, Profile::Flat, [false, false]).unwrap();
    let w = Influence::new(&surface, Constants::of(Material::steel()), [false, false]).unwrap();
    let n = surface.len();
    let xyz: Vec<[f64; 3]> = surface.st.iter().map(|&[x, y]| [x, y, height(x, y)]).collect();
    let nx = N[0] + 1;
    let facets = (0..N[1])
        .flat_map(|j| {
            (0..N[0]).map(move |i| {
                let a = i + nx * j;
                Facet::Quad([a, a + 1, a + 1 + nx, a + nx])
            })
        })
        .collect();
    // The half-space's frame rows (n, t, o) = (z, x, y): global component of each.
    const AXIS: [usize; 3] = [2, 0, 1];
    let mut compliance = vec![0.0; 9 * n * n];
    for i in 0..n {
        for j in 0..n {
            let (b, bt) = (w.block(i, j), w.block(j, i));
            for a in 0..3 {
                for c in 0..3 {
                    // Symmetrised: the edge nodes' half rectangles break reciprocity.
                    compliance[(3 * i + AXIS[a]) * 3 * n + 3 * j + AXIS[c]] =
                        0.5 * (b[a][c] + bt[c][a]);
                }
            }
        }
    }
    assert_eq!(surface.xyz.len(), n);
    Dome { xyz, facets, compliance }
}

/// Indents the dome by DEPTH, then slides the foundation along t by `slide` in 4
/// increments; per increment the change since the indentation of the frame sums
/// (P_n, P_t, P_o) and of the global resultant (N): the slide's forces, without the
/// indentation's (whose tangential parts cancel only to the grid's asymmetry).
fn slide(d: &Dome, frames: Vec<Frame>, weights: Vec<f64>, slide: f64) -> Vec<([f64; 3], [f64; 3])> {
    let n = d.xyz.len();
    let dofs = (0..n).map(|i| [Some(3 * i), Some(3 * i + 1), Some(3 * i + 2)]).collect();
    let gaps = d.xyz.iter().zip(&frames).map(|(x, f)| -x[2] / f[0][2]).collect();
    let matrix = faer::MatRef::from_row_major_slice(&d.compliance, 3 * n, 3 * n);
    let bulk = Condensation::of_condensed(matrix, Condensed::Compliance, dofs, frames).unwrap();
    let mut s = Solver::new(
        Bulk::Fe(bulk),
        gaps,
        weights,
        Tribology { mu: 0.5, wear: 1e-13 },
        SolverOptions::default(),
    )
    .unwrap();
    let mut out = vec![];
    s.step(1.0, Load::Patterns(&[]), Foundation { d_n: DEPTH, ..Default::default() }).unwrap();
    let (f0, g0) = (s.summary().force, s.force_global());
    for k in 1..=4 {
        let d_t = slide * k as f64 / 4.0;
        s.step(1.0, Load::Patterns(&[]), Foundation { d_n: DEPTH, d_t, d_o: 0.0 }).unwrap();
        let (f, g) = (s.summary().force, s.force_global());
        out.push(([0, 1, 2].map(|a| f[a] - f0[a]), [0, 1, 2].map(|a| g[a] - g0[a])));
    }
    out
}

/// Each node's frame by the former rule: t the global axis least aligned with its own
/// normal, projected.
fn frames_by_node(frames: &[Frame]) -> Vec<Frame> {
    frames
        .iter()
        .map(|f| {
            let n = f[0];
            let k = (0..3).min_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs())).unwrap();
            let mut t = [0.0; 3];
            t[k] = 1.0;
            let s = n[k];
            let t = [0, 1, 2].map(|c| t[c] - s * n[c]);
            let l = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
            let t = t.map(|c| c / l);
            [
                n,
                t,
                [n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]],
            ]
        })
        .collect()
}

/// A 10 µm slide along x on the dome (partial slip; the tangent direction given as x):
/// with the facet frames (t = x projected at every node) the contact pulls back along x
/// only. The body and its grid are mirror-symmetric about y = 0, so the exact sideways
/// force is zero: in frame sums and in global coordinates it is under 1e-9 of the
/// along-slide one at every increment (measured 2e-13: Newton's tolerance), where the
/// issue asked under 1e-3. With the former rule (each node's own least aligned axis) the
/// nodes where |n_x| > |n_y| slid along y: |F_y / F_x| = 0.80.
#[test]
fn a_slide_on_a_dome_pulls_back_along_the_slide_only() {
    let d = dome();
    let g = FacetGeometry::new(&d.xyz, &d.facets, &[], Some([1.0, 0.0, 0.0])).unwrap();
    let steep = g.frames.iter().map(|f| f[0][2]).fold(1.0, f64::min);
    assert!(steep < 0.985, "the dome is curved enough to matter: n_z down to {steep}");
    let mut worst = 0.0f64;
    for (k, (f, global)) in slide(&d, g.frames.clone(), g.weights.clone(), SLIDE).iter().enumerate()
    {
        let (frame, glob) = ((f[2] / f[1]).abs(), (global[1] / global[0]).abs());
        eprintln!("facet frames, increment {k}: |sum P_o / sum P_t| = {frame:.2e}, |F_y / F_x| = {glob:.2e}, F = {global:?} N, sums {f:?} N");
        assert!(f[1] < 0.0 && frame < 1e-9 && glob < 1e-9, "increment {k}: {f:?}, {global:?}");
        worst = worst.max(glob);
    }
    let old = slide(&d, frames_by_node(&g.frames), g.weights.clone(), SLIDE);
    let (_, global) = old.last().unwrap();
    let sideways = (global[1] / global[0]).abs();
    eprintln!("former per-node rule: |F_y / F_x| = {sideways:.3}");
    assert!(sideways > 0.1, "the test would not see the defect: {sideways} (worst {worst:e})");
}
