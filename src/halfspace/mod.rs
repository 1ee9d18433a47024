//! The elastic half-space as bulk model: the compliance `W` of the contact nodes
//! straight from the Boussinesq and Cerruti solutions (Love's closed forms), with
//! each node's force spread uniformly over its trapezoidal tributary rectangle, and
//! symmetry planes x = 0 and/or y = 0 by images. No mesh and no factorisation: the
//! scene is only its surface.
//!
//! Surface z = 0 of the solid z < 0, frames n = +z (out of the solid, towards the
//! foundation), t = +x, o = +y, as for the FE body's top face. A node force `-P` acts on
//! the body (the contact force of eq. 1), so `W_ab(i, j)` is the displacement along `a`
//! at node i per unit force along `b` on node j's rectangle. With `ξ = x_i - x'`,
//! `η = y_i - y'`, `ρ = |(ξ, η)|` and the traction `1/I_j` over the rectangle:
//! - normal-normal (Boussinesq): `(1-ν)/(2πG) ∫∫ 1/ρ`
//! - tangential (Cerruti): `1/(2πG) ∫∫ [(1-ν)/ρ + ν ξ²/ρ³]` along the force,
//!   `ν/(2πG) ∫∫ ξη/ρ³` across it
//! - coupling through `(1-2ν)`: the radial surface displacement of a normal force,
//!   `W_tn = (1-2ν)/(4πG) ∫∫ ξ/ρ²` (outward for a pulling force), and by Betti's
//!   reciprocity `W_nt = -(1-2ν)/(4πG) ∫∫ ξ/ρ²`.
//!
//! The integrals have closed antiderivatives (`antiderivative`), evaluated at the
//! rectangle's corners.
pub mod fft;
pub mod periodic;
pub mod stress;

use crate::error::{invalid, Result};
use crate::fe::Material;
use crate::surface::ContactSurface;
use faer::Mat;
use std::time::Instant;

/// The double antiderivatives `G(ξ, η)` with `∂²G/∂ξ∂η` = 1/ρ, ξ²/ρ³, η²/ρ³, ξη/ρ³, ξ/ρ², η/ρ².
fn antiderivative(x: f64, y: f64) -> [f64; 6] {
    let r = x.hypot(y);
    // ln(a + r) for a + r > 0 computed without cancellation when a < 0: a + r = b²/(r - a).
    let ln_plus = |a: f64, b: f64| if a >= 0.0 { (a + r).ln() } else { (b * b / (r - a)).ln() };
    let xl = if x == 0.0 { 0.0 } else { x * ln_plus(y, x) };
    let yl = if y == 0.0 { 0.0 } else { y * ln_plus(x, y) };
    let ln_r2 = if r == 0.0 { 0.0 } else { (r * r).ln() };
    let at = |a: f64, b: f64| if a == 0.0 { 0.0 } else { a * (b / a).atan() };
    [
        xl + yl,                                                 // 1/ρ: ξ ln(η + ρ) + η ln(ξ + ρ)
        yl,                                                      // ξ²/ρ³: η ln(ξ + ρ)
        xl,                                                      // η²/ρ³: ξ ln(η + ρ)
        -r,                                                      // ξη/ρ³
        at(x, y) + 0.5 * if y == 0.0 { 0.0 } else { y * ln_r2 }, // ξ/ρ²: ξ atan(η/ξ) + (η/2) ln ρ²
        at(y, x) + 0.5 * if x == 0.0 { 0.0 } else { x * ln_r2 }, // η/ρ²
    ]
}

/// The six integrals over `[x0, x1] x [y0, y1]` seen from `(px, py)` (the direct
/// evaluation the tabulated one in `HalfSpace::new` is tested against).
#[cfg(test)]
fn rectangle(px: f64, py: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> [f64; 6] {
    // ξ = px - x' runs from px - x1 to px - x0 (the sign flip of dξ = -dx' cancels in pairs).
    let (a0, a1, b0, b1) = (px - x1, px - x0, py - y1, py - y0);
    let (g11, g01, g10, g00) = (
        antiderivative(a1, b1),
        antiderivative(a0, b1),
        antiderivative(a1, b0),
        antiderivative(a0, b0),
    );
    std::array::from_fn(|k| g11[k] - g01[k] - g10[k] + g00[k])
}

/// The influence coefficients of a rectangular grid of contact nodes on the
/// half-space: each node's force spread over its tributary rectangle, symmetry planes
/// by images. Columns and blocks of `W` in O(n) each from tabulated antiderivatives.
pub struct Influence {
    /// Nodes per row along s (x).
    ns: usize,
    weights: Vec<f64>,
    /// Per node whether (n, t, o) carry an unknown (a direction normal to a symmetry
    /// plane does not: its row and column of W are zero).
    pub free: Vec<bool>,
    /// Corner lines of the tributary rectangles: node (a, b) covers [cx_a, cx_a+1] x [cy_b, cy_b+1].
    cx: Vec<f64>,
    cy: Vec<f64>,
    /// Images: (mirror x, mirror y) signs, the identity first.
    images: Vec<(f64, f64)>,
    /// Offset tables: `ix[a][k][s]` indexes the value `x_a - s X_k` (s = +1, -1) among
    /// the `vx` distinct x offsets (likewise y).
    vx: usize,
    ix: Vec<Vec<[usize; 2]>>,
    iy: Vec<Vec<[usize; 2]>>,
    /// The antiderivatives at every (vx, vy) pair.
    table: Vec<[f64; 6]>,
    /// The kernels' constants (one body, or the body and an elastic counter-body).
    pub k: Constants,
}

/// The constants of the Boussinesq–Cerruti surface kernels (Johnson, Contact
/// Mechanics, eqs. 3.19 and 3.86): a unit normal force displaces the surface normally
/// by `nn / r`, a unit tangential force along x tangentially by `t1 / r + t2 x² / r³`
/// (and `t2 x y / r³` across), and each couples into the other direction by
/// `coup x / r²`. One body: `nn = t1 = (1-ν)/(2πG)`, `t2 = ν/(2πG)`,
/// `coup = (1-2ν)/(4πG)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constants {
    pub nn: f64,
    pub t1: f64,
    pub t2: f64,
    pub coup: f64,
}

impl Constants {
    pub fn of(m: Material) -> Constants {
        let (g, nu) = (m.shear_modulus(), m.poisson);
        let c = 1.0 / (2.0 * std::f64::consts::PI * g);
        Constants {
            nn: (1.0 - nu) * c,
            t1: (1.0 - nu) * c,
            t2: nu * c,
            coup: (1.0 - 2.0 * nu) / (4.0 * std::f64::consts::PI * g),
        }
    }

    /// The relative displacement of the body and an elastic `counter` body pressed
    /// together (two half-spaces, equal and opposite tractions): the compliances add,
    /// and the normal–tangential coupling, whose sign follows each body's outward
    /// normal, is the difference, which vanishes for identical materials (Dundurs'
    /// β = 0) and is `β nn` in general.
    pub fn with_counter(self, counter: Material) -> Constants {
        let c = Constants::of(counter);
        Constants {
            nn: self.nn + c.nn,
            t1: self.t1 + c.t1,
            t2: self.t2 + c.t2,
            coup: self.coup - c.coup,
        }
    }

    /// Dundurs' second parameter β = coup / nn (Johnson eq. 5.4b: β = [(1-2ν1)/G1 -
    /// (1-2ν2)/G2] / [2 ((1-ν1)/G1 + (1-ν2)/G2)]).
    pub fn beta(&self) -> f64 {
        self.coup / self.nn
    }
}

impl Influence {
    /// The influence coefficients of `surface` (its node grid, weights and (s, t) =
    /// (x, y)) on the half-space(s) of kernel constants `k`, with symmetry planes x = 0
    /// (`symmetry[0]`) and y = 0 (`symmetry[1]`).
    pub fn new(surface: &ContactSurface, k: Constants, symmetry: [bool; 2]) -> Result<Influence> {
        let n = surface.len();
        if n == 0 {
            return invalid!("nodes", "the half-space needs at least one contact node");
        }
        for (a, on) in symmetry.iter().enumerate() {
            if *on && surface.st.iter().any(|p| p[a] < -1e-12) {
                return invalid!(
                    "symmetry",
                    "symmetry plane {} = 0: the contact patch must lie on one side of it",
                    ["x", "y"][a]
                );
            }
        }
        let [ns, nt] = surface.grid;
        // Corner lines of the tributary rectangles: the patch edges and the midpoints
        // between grid lines.
        let corners = |c: Vec<f64>| -> Vec<f64> {
            let mut out = vec![c[0]];
            out.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
            out.push(*c.last().unwrap());
            out
        };
        let xs: Vec<f64> = (0..ns).map(|a| surface.st[a][0]).collect();
        let ys: Vec<f64> = (0..nt).map(|b| surface.st[ns * b][1]).collect();
        let (cx, cy) = (corners(xs.clone()), corners(ys.clone()));
        let size = (cx[ns] - cx[0]).max(cy[nt] - cy[0]);
        let images: Vec<(f64, f64)> = [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)]
            .into_iter()
            .filter(|&(mx, my)| (mx > 0.0 || symmetry[0]) && (my > 0.0 || symmetry[1]))
            .collect();
        // The antiderivatives are needed at the offsets ξ = p - s X_c only; on a uniform
        // grid these repeat, so each distinct value (to 1e-13 of the patch) is one table
        // entry: O(n) evaluations of G instead of O(n^2).
        let quantum = 1e-13 * size;
        let offsets = |p: &[f64], c: &[f64]| -> (Vec<f64>, Vec<Vec<[usize; 2]>>) {
            let mut keys = std::collections::HashMap::new();
            let mut values = Vec::new();
            let mut idx = vec![vec![[0usize; 2]; c.len()]; p.len()];
            for (i, pi) in p.iter().enumerate() {
                for (k, ck) in c.iter().enumerate() {
                    for (s, sign) in [1.0, -1.0].into_iter().enumerate() {
                        let v = pi - sign * ck;
                        idx[i][k][s] =
                            *keys.entry((v / quantum).round() as i64).or_insert_with(|| {
                                values.push(v);
                                values.len() - 1
                            });
                    }
                }
            }
            (values, idx)
        };
        let ((vx, ix), (vy, iy)) = (offsets(&xs, &cx), offsets(&ys, &cy));
        let table: Vec<[f64; 6]> =
            vy.iter().flat_map(|&y| vx.iter().map(move |&x| antiderivative(x, y))).collect();
        let free: Vec<bool> = (0..3 * n)
            .map(|r| {
                let (i, a) = (r / 3, r % 3);
                let p = surface.st[i];
                !(a == 1 && symmetry[0] && p[0].abs() <= 1e-12
                    || a == 2 && symmetry[1] && p[1].abs() <= 1e-12)
            })
            .collect();
        Ok(Influence {
            ns,
            weights: surface.weights.clone(),
            free,
            cx,
            cy,
            images,
            vx: vx.len(),
            ix,
            iy,
            table,
            k,
        })
    }

    pub fn n_nodes(&self) -> usize {
        self.weights.len()
    }

    /// `W_ab(i, j)` for a, b in (n, t, o), with the images, before the free directions
    /// are applied: the displacement along a at node i per unit force along b on node j.
    fn pair(&self, i: usize, j: usize) -> [[f64; 3]; 3] {
        let (a, b) = (j % self.ns, j / self.ns);
        let (ai, bi) = (i % self.ns, i / self.ns);
        let mut w = [[0.0; 3]; 3];
        if self.cx[a + 1] - self.cx[a] <= 0.0 || self.cy[b + 1] - self.cy[b] <= 0.0 {
            return w;
        }
        let area = self.weights[j];
        let g_at = |ux: usize, uy: usize| &self.table[ux + self.vx * uy];
        let Constants { nn, t1, t2, coup } = self.k;
        for &(mx, my) in &self.images {
            // ξ0 = p - hi, ξ1 = p - lo of the (image) rectangle: for a mirror,
            // [-X_a+1, -X_a] gives ξ0 = p + X_a, ξ1 = p + X_a+1.
            let (sx, cx0, cx1) = if mx > 0.0 { (0, a + 1, a) } else { (1, a, a + 1) };
            let (sy, cy0, cy1) = if my > 0.0 { (0, b + 1, b) } else { (1, b, b + 1) };
            let (x0, x1) = (self.ix[ai][cx0][sx], self.ix[ai][cx1][sx]);
            let (y0, y1) = (self.iy[bi][cy0][sy], self.iy[bi][cy1][sy]);
            let (g11, g01, g10, g00) = (g_at(x1, y1), g_at(x0, y1), g_at(x1, y0), g_at(x0, y0));
            let [i1, ixx, iyy, ixy, ixn, iyn]: [f64; 6] =
                std::array::from_fn(|k| g11[k] - g01[k] - g10[k] + g00[k]);
            // Response to a unit force along n, t or o on the (image) rectangle; the
            // image of a force component normal to the mirror is reversed.
            let cols = [
                [nn * i1, coup * ixn, coup * iyn],
                [-coup * ixn, t1 * i1 + t2 * ixx, t2 * ixy],
                [-coup * iyn, t2 * ixy, t1 * i1 + t2 * iyy],
            ];
            for (c, sign) in [(0, 1.0), (1, mx), (2, my)] {
                for (row, v) in cols[c].iter().enumerate() {
                    w[row][c] += sign * v / area;
                }
            }
        }
        w
    }

    /// The 3 x 3 block of `W` between nodes i and j (zero in directions without an unknown).
    pub fn block(&self, i: usize, j: usize) -> [[f64; 3]; 3] {
        let mut w = self.pair(i, j);
        for a in 0..3 {
            for b in 0..3 {
                if !self.free[3 * i + a] || !self.free[3 * j + b] {
                    w[a][b] = 0.0;
                }
            }
        }
        w
    }
}

/// How the half-space holds its compliance.
// One per half-space, inside the bulk's `Arc`: the variants' sizes cost nothing.
#[allow(clippy::large_enum_variant)]
pub enum Storage {
    /// `W` as a dense matrix, 3 n_c square (72 n_c^2 bytes).
    Dense(Mat<f64>),
    /// `W` as an operator: products by FFT convolution (O(n) memory).
    Fft(fft::FftOperator),
    /// A periodic surface (`ContactSurface::periodic`): products by DFT, no padding.
    Periodic(periodic::PeriodicOperator),
}

/// Which storage a scene asks for (`body.compliance`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Choice {
    /// Dense up to `FFT_NODES` nodes on a uniform grid, FFT above.
    #[default]
    Auto,
    Dense,
    Fft,
    /// The grid is one period of a periodic surface (frictionless, normal force prescribed).
    Periodic,
}

/// Above this many contact nodes `Choice::Auto` takes the FFT operator.
pub const FFT_NODES: usize = 1600;

impl Choice {
    /// Whether `n` contact nodes (on a uniform grid or not) get the FFT operator.
    pub fn fft(self, uniform: bool, n: usize) -> bool {
        match self {
            Choice::Dense => false,
            Choice::Fft | Choice::Periodic => true,
            Choice::Auto => uniform && n > FFT_NODES,
        }
    }
}

/// Memory the half-space's compliance takes on `surface` with the storage `choice`
/// selects (bytes): the FFT operator's `fft::BYTES_PER_NODE` per node, or the dense W's
/// 72 n_c^2.
pub fn memory_estimate(choice: Choice, surface: &ContactSurface) -> u64 {
    let n = surface.len();
    if choice.fft(fft::uniform_grid(surface).is_some(), n) {
        fft::BYTES_PER_NODE * n as u64
    } else {
        72 * (n as u64).saturating_mul(n as u64)
    }
}

/// An elastic half-space condensed onto a rectangular grid of contact nodes.
pub struct HalfSpace {
    pub influence: Influence,
    pub storage: Storage,
    /// Each node's diagonal 3 x 3 block of W.
    pub diagonal: Vec<[[f64; 3]; 3]>,
    /// Components that carry an unknown (a direction normal to a symmetry plane does not).
    pub free: Vec<bool>,
    /// No rigid modes: an empty 3 n_c x 0 matrix.
    pub g: Mat<f64>,
    /// Seconds to form W or the FFT operator.
    pub seconds: f64,
}

impl HalfSpace {
    /// `W` of `surface` (its node grid, weights and (s, t) = (x, y)) on the half-space(s)
    /// of kernel constants `k` (`Constants::of` one material, `with_counter` for two
    /// bodies), with symmetry planes x = 0 (`symmetry[0]`) and y = 0 (`symmetry[1]`),
    /// dense or as an FFT operator as `choice` says.
    pub fn new(
        surface: &ContactSurface,
        k: Constants,
        symmetry: [bool; 2],
        choice: Choice,
    ) -> Result<HalfSpace> {
        let t0 = Instant::now();
        let influence = Influence::new(surface, k, symmetry)?;
        let n = influence.n_nodes();
        let uniform = fft::uniform_grid(surface).is_some();
        if choice == Choice::Fft && !uniform {
            return invalid!(
                "body.compliance",
                "body.compliance = \"fft\" needs a uniform contact grid"
            );
        }
        if choice == Choice::Periodic {
            if symmetry.contains(&true) {
                return invalid!(
                    "symmetry",
                    "a periodic half-space takes no symmetry planes (its period is the whole grid)"
                );
            }
            let op = periodic::PeriodicOperator::new(surface, k)?;
            let diagonal = vec![op.diagonal; n];
            let free = vec![true; 3 * n];
            return Ok(HalfSpace {
                influence,
                storage: Storage::Periodic(op),
                diagonal,
                free,
                g: Mat::zeros(3 * n, 0),
                seconds: t0.elapsed().as_secs_f64(),
            });
        }
        let storage = if choice.fft(uniform, n) {
            Storage::Fft(fft::FftOperator::new(&influence, surface, symmetry)?)
        } else {
            crate::sizes::require(
                "surface",
                &format!("the half-space's W of {n} contact nodes"),
                crate::sizes::dense_bytes("W", 3 * n)?,
            )?;
            let mut w = Mat::<f64>::zeros(3 * n, 3 * n);
            for j in 0..n {
                for i in 0..n {
                    let b = influence.block(i, j);
                    for a in 0..3 {
                        for c in 0..3 {
                            w[(3 * i + a, 3 * j + c)] = b[a][c];
                        }
                    }
                }
            }
            Storage::Dense(w)
        };
        let diagonal = (0..n).map(|i| influence.block(i, i)).collect();
        let free = influence.free.clone();
        Ok(HalfSpace {
            influence,
            storage,
            diagonal,
            free,
            g: Mat::zeros(3 * n, 0),
            seconds: t0.elapsed().as_secs_f64(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tabulated W against rectangle-by-rectangle evaluation, with an x mirror and
    /// a non-uniform grid; and W symmetric (Betti) between nodes whose rectangles are
    /// equal squares once mirrored (all but the outer edge of a uniform grid).
    #[test]
    fn tabulated_compliance_matches_direct_evaluation() {
        let mat = Material::new(210e9, 0.3).unwrap();
        let mesh = crate::mesh::BoxMesh::new(
            vec![0.0, 0.01, 0.025, 0.03],
            vec![-0.02, 0.0, 0.01, 0.02],
            vec![-1.0, 0.0],
        )
        .unwrap();
        let surf = ContactSurface::on_face(
            &mesh,
            crate::mesh::Face::ZMax,
            [[0.0, 0.03], [-0.02, 0.02]],
            crate::surface::Profile::Flat,
        )
        .unwrap();
        let hs = HalfSpace::new(&surf, Constants::of(mat), [true, false], Choice::Dense).unwrap();
        let Storage::Dense(w) = &hs.storage else { unreachable!() };
        let (g, nu) = (mat.shear_modulus(), mat.poisson);
        let pi = std::f64::consts::PI;
        let (cb, cc, cp) =
            ((1.0 - nu) / (2.0 * pi * g), 1.0 / (2.0 * pi * g), (1.0 - 2.0 * nu) / (4.0 * pi * g));
        let xs = [0.0, 0.005, 0.0175, 0.0275, 0.03];
        let ys = [-0.02, -0.01, 0.005, 0.015, 0.02];
        let n = surf.len();
        let scale = w[(3, 3)];
        for j in 0..n {
            let (a, b) = (j % 4, j / 4);
            for i in 0..n {
                let p = surf.st[i];
                let mut wd = [[0.0; 3]; 3];
                for mx in [1.0, -1.0] {
                    let (x0, x1) = if mx > 0.0 { (xs[a], xs[a + 1]) } else { (-xs[a + 1], -xs[a]) };
                    let [i1, ixx, iyy, ixy, ixn, iyn] =
                        rectangle(p[0], p[1], x0, x1, ys[b], ys[b + 1]);
                    let cols = [
                        [cb * i1, cp * ixn, cp * iyn],
                        [-cp * ixn, cc * ((1.0 - nu) * i1 + nu * ixx), cc * nu * ixy],
                        [-cp * iyn, cc * nu * ixy, cc * ((1.0 - nu) * i1 + nu * iyy)],
                    ];
                    for (c, sign) in [(0, 1.0), (1, mx), (2, 1.0)] {
                        for r in 0..3 {
                            wd[r][c] += sign * cols[c][r] / surf.weights[j];
                        }
                    }
                }
                for r in 0..3 {
                    for c in 0..3 {
                        let (row, col) = (3 * i + r, 3 * j + c);
                        let want = if hs.free[row] && hs.free[col] { wd[r][c] } else { 0.0 };
                        assert!(
                            (w[(row, col)] - want).abs() <= 1e-11 * scale,
                            "W[{row},{col}] = {} vs {want}",
                            w[(row, col)]
                        );
                    }
                }
            }
        }
        let uni = ContactSurface::half_space(
            [[0.0, 0.05], [0.0, 0.05]],
            [5, 5],
            crate::surface::Profile::Flat,
            [true, true],
        )
        .unwrap();
        let hs = HalfSpace::new(&uni, Constants::of(mat), [true, true], Choice::Dense).unwrap();
        let Storage::Dense(w) = &hs.storage else { unreachable!() };
        let inner = |r: usize| (r / 3) % 6 < 5 && (r / 3) / 6 < 5;
        for r in (0..w.nrows()).filter(|&r| inner(r)) {
            for c in (0..r).filter(|&c| inner(c)) {
                assert!(
                    (w[(r, c)] - w[(c, r)]).abs() <= 1e-10 * w[(0, 0)],
                    "W[{r},{c}] not symmetric"
                );
            }
        }
    }

    /// The closed forms against a midpoint-rule quadrature far from the singularity.
    #[test]
    fn antiderivatives_integrate_the_kernels() {
        let (px, py) = (0.37, -0.21);
        let (x0, x1, y0, y1) = (0.5, 0.9, 0.1, 0.6);
        let exact = rectangle(px, py, x0, x1, y0, y1);
        let m = 400;
        let mut q = [0.0; 6];
        for a in 0..m {
            for b in 0..m {
                let x = x0 + (x1 - x0) * (a as f64 + 0.5) / m as f64;
                let y = y0 + (y1 - y0) * (b as f64 + 0.5) / m as f64;
                let (xi, eta) = (px - x, py - y);
                let r = xi.hypot(eta);
                let f = [
                    1.0 / r,
                    xi * xi / r.powi(3),
                    eta * eta / r.powi(3),
                    xi * eta / r.powi(3),
                    xi / (r * r),
                    eta / (r * r),
                ];
                for k in 0..6 {
                    q[k] += f[k] * (x1 - x0) * (y1 - y0) / (m * m) as f64;
                }
            }
        }
        for k in 0..6 {
            assert!(
                (exact[k] - q[k]).abs() <= 1e-5 * exact[k].abs().max(1e-3),
                "kernel {k}: {} vs {}",
                exact[k],
                q[k]
            );
        }
        // The self-influence of a square: ∫∫ 1/ρ over [-h, h]^2 from its centre is 8 h asinh(1).
        let s = rectangle(0.0, 0.0, -1.0, 1.0, -1.0, 1.0);
        assert!((s[0] - 8.0 * 1f64.asinh()).abs() < 1e-14);
        assert!(s[4].abs() < 1e-15 && s[5].abs() < 1e-15 && s[3].abs() < 1e-15);
    }
}
