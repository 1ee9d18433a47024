//! Stresses below the surface of the half-space: the displacement gradients at a point
//! of depth `z` under a uniform traction on a rectangle of the surface, in closed form
//! (Kalker, "Numerical calculation of the elastic field in a half-space", Comm. Appl.
//! Num. Meth. 2, 1986, 401-410: the Boussinesq–Cerruti potentials integrated over the
//! rectangle and evaluated at its corners; the algorithm as CONTACT's `stres1_pcwcns`,
//! Apache 2.0, transcribed), and Hooke's law.
//!
//! Frame of this module (Kalker's): the solid is `z >= 0`, the traction acts on the
//! solid along +x, +y, +z (+z pushes into it). The solid of the rest of the crate is
//! `z < 0` with n = +z; `Tractions::of` and `to_crate_frame` map between the two by
//! the reflection z' = -z (x and y kept): a traction's z component and the shear
//! stresses with one z index change sign.

use super::fft::{smooth, uniform_grid};
use super::Influence;
use crate::error::{invalid, Result};
use crate::fe::Material;
use crate::surface::ContactSurface;
use rayon::prelude::*;
use realfft::num_complex::Complex64;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

/// The symmetric stress tensor (Pa) as `[σxx, σyy, σzz, σyz, σxz, σxy]` (Voigt order).
pub type Stress = [f64; 6];

/// The gradients `∂u_j/∂x_k` (m/m) at a point under a unit traction (1 Pa) along each
/// of x, y, z: `g[i][j][k]`, load direction i, displacement j, derivative k, split as
/// `direct + ν poisson` (the Boussinesq–Cerruti fields are linear in ν), times `4πG`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Gradients {
    pub direct: [[[f64; 3]; 3]; 3],
    pub poisson: [[[f64; 3]; 3]; 3],
}

/// A corner's vector `y` is moved off zero by this share of its length in each
/// component (Kalker's `epsrel`, there 5e-7), so that the logs and quotients stay
/// finite; `y_k + |y|` is formed without cancellation (`corner`), so the share can be
/// this small and the stresses are continuous across a cell's side to ~1e-12.
const EPS_REL: f64 = 1e-13;

/// Components below this share of `|y|` are zero (positions' round-off).
const SNAP: f64 = 1e-12;

impl Gradients {
    /// The rectangle `[cx - hx, cx + hx] x [cy - hy, cy + hy]` of the surface seen from
    /// the point `(0, 0, z)`, `z >= 0` (so `cx, cy` are the centre's offsets from it).
    pub fn rectangle(cx: f64, cy: f64, hx: f64, hy: f64, z: f64) -> Gradients {
        let mut g = Gradients::default();
        for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
            corner(&mut g, [cx + sx * hx, cy + sy * hy, z], sx * sy);
        }
        g
    }

    /// `self += s other`, both parts.
    fn add(&mut self, s: f64, other: &Gradients) {
        let pairs = [(&mut self.direct, &other.direct), (&mut self.poisson, &other.poisson)];
        for (a, b) in pairs {
            let b = b.as_flattened().as_flattened();
            a.as_flattened_mut()
                .as_flattened_mut()
                .iter_mut()
                .zip(b)
                .for_each(|(x, y)| *x += s * y);
        }
    }

    /// The stress (Pa) of traction `t` (Pa, along x, y, z) through these gradients, on a
    /// solid of shear modulus `g` and Poisson's ratio `nu`.
    pub fn stress(&self, t: [f64; 3], g: f64, nu: f64) -> Stress {
        let mut du = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    du[j][k] += t[i] * (self.direct[i][j][k] + nu * self.poisson[i][j][k]);
                }
            }
        }
        let c = 1.0 / (4.0 * PI * g);
        let e = |j: usize, k: usize| 0.5 * c * (du[j][k] + du[k][j]);
        let lame = 2.0 * g * nu / (1.0 - 2.0 * nu) * (e(0, 0) + e(1, 1) + e(2, 2));
        [
            2.0 * g * e(0, 0) + lame,
            2.0 * g * e(1, 1) + lame,
            2.0 * g * e(2, 2) + lame,
            2.0 * g * e(1, 2),
            2.0 * g * e(0, 2),
            2.0 * g * e(0, 1),
        ]
    }
}

/// One corner `y` (its offset from the point, z = the depth) of the rectangle, with
/// the sign `s` of its term in the double integral (Kalker's points 10-15).
fn corner(g: &mut Gradients, y: [f64; 3], s: f64) {
    const SGN: [f64; 3] = [-1.0, -1.0, 1.0]; // ∂/∂x_k of y = corner - point
    const IP: [usize; 3] = [1, 2, 0];
    let delta = |a: usize, b: usize| if a == b { 1.0 } else { 0.0 };
    let w = (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt().max(1e-12);
    // A component of round-off size (a point on a cell's side) is taken as on it.
    let y = y.map(|v| if v.abs() < SNAP * w { 0.0 } else { v });
    let eps = EPS_REL * w;
    let ye: [f64; 3] =
        std::array::from_fn(|i| if y[i] >= 0.0 { y[i].max(eps) } else { y[i].min(-eps) });
    let we = (ye[0] * ye[0] + ye[1] * ye[1] + ye[2] * ye[2]).sqrt().max(1e-12);
    // y_k + |y| without cancellation where y_k < 0: the sum of the other two squares
    // over |y| - y_k.
    let plus: [f64; 3] = std::array::from_fn(|k| {
        if y[k] >= 0.0 {
            y[k] + we
        } else {
            (ye[IP[k]].powi(2) + ye[IP[IP[k]]].powi(2)) / (we - ye[k])
        }
    });
    let al: [f64; 3] = plus.map(f64::ln);
    let at: [f64; 3] = std::array::from_fn(|k| ((y[IP[k]] + y[IP[IP[k]]] + w) / ye[k]).atan());
    let wm: [f64; 3] = std::array::from_fn(|k| SGN[k] * y[k] / we);
    // a(i, j, k) and t(i, j, k): the derivatives along k of y_i ln(y_j + w) and
    // y_i atan(...), the building blocks of the potentials' second derivatives.
    let a = |i: usize, j: usize, k: usize| {
        SGN[k] * (delta(i, k) * al[j] + y[i] * (delta(j, k) * w + y[k]) / (we * plus[j]))
    };
    let t = |i: usize, j: usize, k: usize| {
        let num = y[j] * (y[k] + w) - delta(j, k) * w * (y[0] + y[1] + y[2] + w);
        let den = 2.0 * we * plus[IP[j]] * plus[IP[IP[j]]];
        SGN[k] * (delta(i, k) * at[j] + y[i] * num / den)
    };
    let (v, vnu) = (&mut g.direct, &mut g.poisson);
    for k in 0..3 {
        for i in 0..2 {
            let l = 1 - i;
            v[i][i][k] +=
                s * (2.0 * a(i, l, k) + 2.0 * a(l, i, k) + 4.0 * t(2, 2, k) - 2.0 * t(2, i, k));
            vnu[i][i][k] += s * -2.0 * (a(i, l, k) - 2.0 * t(2, i, k));
            v[i][l][k] -= s * a(2, 2, k);
            vnu[i][l][k] += s * 2.0 * (a(2, 2, k) - wm[k]);
            let q = 2.0 * (a(l, 2, k) + a(2, l, k) + 2.0 * t(i, i, k));
            vnu[i][2][k] += s * q;
            vnu[2][i][k] -= s * q;
            let q = -a(l, 2, k) - 2.0 * t(i, i, k);
            v[i][2][k] += s * q;
            v[2][i][k] += s * (2.0 * a(2, l, k) - q);
        }
        let q = a(0, 1, k) + a(1, 0, k) + 2.0 * t(2, 2, k);
        vnu[2][2][k] -= s * 2.0 * q;
        v[2][2][k] += s * (-2.0 * t(2, 2, k) + 2.0 * q);
    }
}

/// The principal stresses of `s`, largest first (the eigenvalues of a symmetric 3 x 3
/// matrix by the trigonometric solution of its characteristic cubic).
pub fn principal(s: Stress) -> [f64; 3] {
    let [xx, yy, zz, yz, xz, xy] = s;
    let m = (xx + yy + zz) / 3.0;
    let off = yz * yz + xz * xz + xy * xy;
    let q = ((xx - m).powi(2) + (yy - m).powi(2) + (zz - m).powi(2) + 2.0 * off) / 6.0;
    if q <= 1e-30 * (m * m + off) {
        return [m; 3];
    }
    let p = q.sqrt();
    let (a, b, c) = ((xx - m) / p, (yy - m) / p, (zz - m) / p);
    let (d, e, f) = (yz / p, xz / p, xy / p);
    let det = a * (b * c - d * d) - f * (f * c - d * e) + e * (f * d - b * e);
    let phi = (0.5 * det).clamp(-1.0, 1.0).acos() / 3.0;
    let s1 = m + 2.0 * p * phi.cos();
    let s3 = m + 2.0 * p * (phi + 2.0 * PI / 3.0).cos();
    [s1, 3.0 * m - s1 - s3, s3]
}

/// Von Mises' stress, the largest shear (Tresca's, half the principal range) and the
/// largest principal stress of `s` (Pa): what a field's outputs summarise it by.
pub fn scalars(s: Stress) -> [f64; 3] {
    let p = principal(s);
    [von_mises(s), 0.5 * (p[0] - p[2]), p[0]]
}

/// The largest of `values` on the box of lines `x`, `y` and depths `z` (the points in
/// the order `a + nx (b + ny k)`) and where: `(value, [x, y, depth])`.
pub fn largest_on(
    [x, y, z]: [&[f64]; 3],
    values: impl IntoIterator<Item = f64>,
) -> (f64, [f64; 3]) {
    let (nx, ny) = (x.len(), y.len());
    let (p, v) = values.into_iter().enumerate().fold((0, f64::NEG_INFINITY), |b, (p, v)| {
        if v > b.1 {
            (p, v)
        } else {
            b
        }
    });
    (v, [x[p % nx], y[(p / nx) % ny], z[p / (nx * ny)]])
}

/// Von Mises' equivalent stress of `s` (Pa).
pub fn von_mises(s: Stress) -> f64 {
    let [xx, yy, zz, yz, xz, xy] = s;
    (0.5 * ((xx - yy).powi(2) + (yy - zz).powi(2) + (zz - xx).powi(2))
        + 3.0 * (yz * yz + xz * xz + xy * xy))
        .sqrt()
}

/// A traction `t` (Pa, on the solid, Kalker's frame) uniform over the rectangle
/// `rect = [x0, x1, y0, y1]` of the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub rect: [f64; 4],
    pub t: [f64; 3],
}

impl Cell {
    /// Its stress (Kalker's frame) at `(x, y, z)`, `z >= 0`.
    fn stress_at(&self, [x, y, z]: [f64; 3], g: f64, nu: f64) -> Stress {
        let [x0, x1, y0, y1] = self.rect;
        let (cx, cy) = (0.5 * (x0 + x1) - x, 0.5 * (y0 + y1) - y);
        Gradients::rectangle(cx, cy, 0.5 * (x1 - x0), 0.5 * (y1 - y0), z).stress(self.t, g, nu)
    }
}

/// `start` plus the stress (Kalker's frame) of `cells` at `p`, added cell by cell.
fn sum_over(start: Stress, cells: &[Cell], p: [f64; 3], g: f64, nu: f64) -> Stress {
    let mut s = start;
    for c in cells {
        s.iter_mut().zip(c.stress_at(p, g, nu)).for_each(|(a, b)| *a += b);
    }
    s
}

/// A uniform grid unfolded across its symmetry planes: a full cell `h` centred on each
/// point `origin + (a h_x, b h_y)`, with its node's traction (its image's, mirrored),
/// and the outer half cells of the edge nodes taken back (`corrections`).
struct Lattice {
    origin: [f64; 2],
    h: [f64; 2],
    n: [usize; 2],
    t: Vec<[f64; 3]>,
    corrections: Vec<Cell>,
}

/// The contact tractions of a half-space as uniform cells: each node's force `-P` (eq. 1)
/// over its tributary rectangle, symmetry planes unfolded into images (a component
/// normal to a mirror reversed in it).
pub struct Tractions {
    cells: Vec<Cell>,
    /// Sorted node coordinates of the unfolded surface along x and y.
    lines: [Vec<f64>; 2],
    lattice: Option<Lattice>,
}

/// The stresses on a box below the surface: points `x[a], y[b]` (m) at depths `z[k]`
/// (m, >= 0 below the surface), `stress[a + nx (b + ny k)]` (Pa, the crate's frame: the
/// solid z < 0, so a point is at height -z[k]).
#[derive(Debug, Clone, PartialEq)]
pub struct StressField {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub stress: Vec<Stress>,
}

/// The indices of the node lines `lines` (along x and y) inside `x_range` x
/// `y_range` (m, to round-off), or an error naming the ranges when either holds none.
pub fn box_lines(
    lines: [&[f64]; 2],
    x_range: [f64; 2],
    y_range: [f64; 2],
) -> Result<(Vec<usize>, Vec<usize>)> {
    let inside = |c: &[f64], r: [f64; 2]| -> Vec<usize> {
        (0..c.len())
            .filter(|&i| {
                c[i] >= r[0] - 1e-12 * r[0].abs().max(1.0)
                    && c[i] <= r[1] + 1e-12 * r[1].abs().max(1.0)
            })
            .collect()
    };
    let (ia, ib) = (inside(lines[0], x_range), inside(lines[1], y_range));
    if ia.is_empty() || ib.is_empty() {
        return invalid!(
            "stresses.box",
            "stresses.box: x in [{}, {}] m and y in [{}, {}] m hold no node of the surface",
            x_range[0],
            x_range[1],
            y_range[0],
            y_range[1]
        );
    }
    Ok((ia, ib))
}

impl StressField {
    /// The largest of each of `scalars` (von Mises, shear, principal) over the box, and
    /// where: `(value, [x, y, depth])`.
    pub fn extremes(&self) -> [(f64, [f64; 3]); 3] {
        let values: Vec<[f64; 3]> = self.stress.iter().map(|s| scalars(*s)).collect();
        let lines = [&self.x[..], &self.y[..], &self.z[..]];
        std::array::from_fn(|k| largest_on(lines, values.iter().map(|v| v[k])))
    }

    /// The points `[x, y, depth]` (m) in the order of `stress`: x fastest, then y, then
    /// depth.
    pub fn points(&self) -> impl Iterator<Item = [f64; 3]> + '_ {
        self.z.iter().flat_map(move |&z| {
            self.y.iter().flat_map(move |&y| self.x.iter().map(move |&x| [x, y, z]))
        })
    }

    /// The node under each point of the surface layer (`a + nx b`) of a box on
    /// `surface`'s unfolded node lines, and the signs of its tangential components
    /// there: a point at a coordinate mirrored by a symmetry plane is the node's image,
    /// its t or o component reversed.
    pub fn surface_nodes(&self, surface: &ContactSurface) -> Result<Vec<(usize, [f64; 2])>> {
        let [ns, nt] = surface.grid;
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
        let line = |v: f64, n: usize, coordinate: &dyn Fn(usize) -> f64| -> Result<(usize, f64)> {
            let at = |sign: f64| (0..n).find(|&i| same(coordinate(i), sign * v));
            match (at(1.0), at(-1.0)) {
                (Some(i), _) => Ok((i, 1.0)),
                (None, Some(i)) => Ok((i, -1.0)),
                (None, None) => invalid!(
                    "stresses.box",
                    "stresses.box: {v} m is on no node line of the surface"
                ),
            }
        };
        let xs: Vec<(usize, f64)> =
            self.x.iter().map(|&x| line(x, ns, &|a| surface.st[a][0])).collect::<Result<_>>()?;
        let ys: Vec<(usize, f64)> = self
            .y
            .iter()
            .map(|&y| line(y, nt, &|b| surface.st[ns * b][1]))
            .collect::<Result<_>>()?;
        Ok(ys
            .iter()
            .flat_map(|&(b, sy)| xs.iter().map(move |&(a, sx)| (a + ns * b, [sx, sy])))
            .collect())
    }
}

/// Kalker's frame is the crate's reflected in z = 0: the shear stresses with one z
/// index change sign (and a traction's z component, `Tractions::of`).
fn to_crate_frame(s: Stress) -> Stress {
    [s[0], s[1], s[2], -s[3], -s[4], s[5]]
}

impl Tractions {
    /// The tractions of the contact forces `p` (P_n, P_t, P_o per node, N) on the
    /// half-space of `inf` over `surface`.
    pub fn of(inf: &Influence, surface: &ContactSurface, p: &[f64]) -> Tractions {
        let mut cells = Vec::new();
        for j in 0..inf.n_nodes() {
            let (a, b) = (j % inf.ns, j / inf.ns);
            let (x0, x1, y0, y1) = (inf.cx[a], inf.cx[a + 1], inf.cy[b], inf.cy[b + 1]);
            if x1 <= x0 || y1 <= y0 {
                continue;
            }
            let w = inf.weights[j];
            for &(mx, my) in &inf.images {
                let (xa, xb) = if mx > 0.0 { (x0, x1) } else { (-x1, -x0) };
                let (ya, yb) = if my > 0.0 { (y0, y1) } else { (-y1, -y0) };
                let t = [-mx * p[3 * j + 1] / w, -my * p[3 * j + 2] / w, p[3 * j] / w];
                cells.push(Cell { rect: [xa, xb, ya, yb], t });
            }
        }
        let unfolded = |c: Vec<f64>, mirrored: bool| {
            let mut v: Vec<f64> =
                c.iter().copied().chain(c.iter().filter(|_| mirrored).map(|x| -x)).collect();
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * (1.0 + b.abs()));
            v
        };
        let [ns, nt] = surface.grid;
        let mirrored = [inf.images.iter().any(|i| i.0 < 0.0), inf.images.iter().any(|i| i.1 < 0.0)];
        let lines = [
            unfolded((0..ns).map(|a| surface.st[a][0]).collect(), mirrored[0]),
            unfolded((0..nt).map(|b| surface.st[ns * b][1]).collect(), mirrored[1]),
        ];
        let lattice = uniform_grid(surface).and_then(|h| Lattice::of(&cells, &lines, [h.0, h.1]));
        Tractions { cells, lines, lattice }
    }

    /// The stress (Pa, the crate's frame) at `(x, y)` on the surface's plane, depth `z`
    /// (m, >= 0), summed over every cell in closed form.
    pub fn at(&self, x: f64, y: f64, z: f64, m: Material) -> Stress {
        to_crate_frame(sum_over([0.0; 6], &self.cells, [x, y, z], m.shear_modulus(), m.poisson))
    }

    /// The stresses at the unfolded surface's node lines inside `x_range` x `y_range`
    /// (m) at `depths` (m): by FFT convolution, slice by slice, on a uniform grid, else
    /// cell by cell (`at`).
    pub fn on_box(
        &self,
        x_range: [f64; 2],
        y_range: [f64; 2],
        depths: &[f64],
        m: Material,
    ) -> Result<StressField> {
        if let Some(d) = depths.iter().find(|d| !(**d >= 0.0 && d.is_finite())) {
            return invalid!(
                "stresses.depths",
                "stresses.depths: {d} m is not a depth (>= 0) below the surface"
            );
        }
        let (ia, ib) = box_lines([&self.lines[0], &self.lines[1]], x_range, y_range)?;
        let x: Vec<f64> = ia.iter().map(|&i| self.lines[0][i]).collect();
        let y: Vec<f64> = ib.iter().map(|&i| self.lines[1][i]).collect();
        let stress = match &self.lattice {
            Some(l) => l.on_box(&ia, &ib, depths, m),
            None => {
                let mut out = Vec::with_capacity(x.len() * y.len() * depths.len());
                for &z in depths {
                    for &yb in &y {
                        out.extend(x.iter().map(|&xa| self.at(xa, yb, z, m)));
                    }
                }
                out
            }
        };
        Ok(StressField { x, y, z: depths.to_vec(), stress })
    }
}

impl Lattice {
    /// The lattice of `cells` on node `lines` of spacing `h`, or None when a cell is no
    /// full, half or quarter cell of a line point (then `Tractions::at` serves).
    fn of(cells: &[Cell], lines: &[Vec<f64>; 2], h: [f64; 2]) -> Option<Lattice> {
        let origin = [lines[0][0], lines[1][0]];
        let n = [lines[0].len(), lines[1].len()];
        let mut t = vec![[0.0; 3]; n[0] * n[1]];
        let mut at: Vec<Vec<Cell>> = vec![Vec::new(); n[0] * n[1]];
        let mut corrections = Vec::new();
        let index = |v: f64, a: usize| -> Option<usize> {
            let k = ((v - origin[a]) / h[a]).round();
            ((v - origin[a] - k * h[a]).abs() <= 1e-9 * h[a] && k >= 0.0 && (k as usize) < n[a])
                .then_some(k as usize)
        };
        for c in cells {
            let [x0, x1, y0, y1] = c.rect;
            // The node of a cell is its lattice point inside it; the cell is that point's
            // full cell cut at the point on a side where it is half.
            let node = |lo: f64, hi: f64, a: usize| {
                index(0.5 * (lo + hi), a)
                    .filter(|_| ((hi - lo) - h[a]).abs() <= 1e-9 * h[a])
                    .or_else(|| {
                        index(lo, a).filter(|_| ((hi - lo) - 0.5 * h[a]).abs() <= 1e-9 * h[a])
                    })
                    .or_else(|| {
                        index(hi, a).filter(|_| ((hi - lo) - 0.5 * h[a]).abs() <= 1e-9 * h[a])
                    })
            };
            let (a, b) = (node(x0, x1, 0)?, node(y0, y1, 1)?);
            at[a + n[0] * b].push(*c);
        }
        // A point's full cell carries its cells' mean traction; where they do not tile
        // it with one traction (an outer edge's half cell, not a node on a symmetry
        // plane with its image), the difference is corrected cell by cell.
        let full_area = h[0] * h[1];
        for (k, cs) in at.iter().enumerate() {
            let area = |c: &Cell| (c.rect[1] - c.rect[0]) * (c.rect[3] - c.rect[2]);
            t[k] = std::array::from_fn(|i| {
                cs.iter().map(|c| c.t[i] * area(c)).sum::<f64>() / full_area
            });
            let tiled = (cs.iter().map(area).sum::<f64>() - full_area).abs() <= 1e-9 * full_area;
            if tiled && cs.iter().all(|c| c.t == cs[0].t) || cs.iter().all(|c| c.t == [0.0; 3]) {
                continue;
            }
            let (px, py) =
                (origin[0] + (k % n[0]) as f64 * h[0], origin[1] + (k / n[0]) as f64 * h[1]);
            let full = [px - 0.5 * h[0], px + 0.5 * h[0], py - 0.5 * h[1], py + 0.5 * h[1]];
            corrections.extend(cs.iter().copied());
            corrections.push(Cell { rect: full, t: t[k].map(|v| -v) });
        }
        Some(Lattice { origin, h, n, t, corrections })
    }

    /// The stresses at lattice points `ia` x `ib` and `depths`: one FFT convolution
    /// per depth of the full cells, plus the corrections cell by cell.
    fn on_box(&self, ia: &[usize], ib: &[usize], depths: &[f64], m: Material) -> Vec<Stress> {
        let (g, nu) = (m.shear_modulus(), m.poisson);
        let [nx, ny] = self.n;
        let fft = Fft2::new(smooth(2 * nx - 1), smooth(2 * ny - 1));
        let spectra: [Vec<Complex64>; 3] = std::array::from_fn(|i| {
            let mut real = vec![0.0; fft.lx * fft.ly];
            for b in 0..ny {
                for a in 0..nx {
                    real[a + fft.lx * b] = self.t[a + nx * b][i];
                }
            }
            fft.forward(&mut real)
        });
        let layer = |z: f64| -> Vec<Stress> {
            let slice = self.slice(&fft, &spectra, z, g, nu);
            let mut out = Vec::with_capacity(ia.len() * ib.len());
            for &b in ib {
                for &a in ia {
                    let p = [
                        self.origin[0] + a as f64 * self.h[0],
                        self.origin[1] + b as f64 * self.h[1],
                        z,
                    ];
                    let s = sum_over(slice[a + fft.lx * b], &self.corrections, p, g, nu);
                    out.push(to_crate_frame(s));
                }
            }
            out
        };
        // The layers are independent: rayon's threads share them.
        let layers: Vec<Vec<Stress>> = depths.par_iter().map(|&z| layer(z)).collect();
        layers.into_iter().flatten().collect()
    }

    /// The full cells' stresses (Kalker's frame) at every lattice point at depth `z`,
    /// row-major in the FFT's `lx`: the 18 kernels (unit traction along x, y, z on a
    /// cell at each offset; 6 components each) from the corners they share.
    fn slice(
        &self,
        fft: &Fft2,
        spectra: &[Vec<Complex64>; 3],
        z: f64,
        g: f64,
        nu: f64,
    ) -> Vec<Stress> {
        let [nx, ny] = self.n;
        let [hx, hy] = self.h;
        // Corner k of an axis sits at (k - n + 1/2) h from the point.
        let corners: Vec<Gradients> = (0..2 * ny)
            .flat_map(|l| (0..2 * nx).map(move |k| (k, l)))
            .map(|(k, l)| {
                let mut c = Gradients::default();
                corner(
                    &mut c,
                    [(k as f64 - nx as f64 + 0.5) * hx, (l as f64 - ny as f64 + 0.5) * hy, z],
                    1.0,
                );
                c
            })
            .collect();
        let at = |k: usize, l: usize| &corners[k + 2 * nx * l];
        let mut kernels = vec![vec![0.0; fft.lx * fft.ly]; 18];
        for e in -(ny as i64 - 1)..ny as i64 {
            for d in -(nx as i64 - 1)..nx as i64 {
                // Output minus source = (d, e): the cell's centre is at -(d, e) h, its
                // corners k = n - d - 1 and n - d.
                let (k, l) = ((nx as i64 - d - 1) as usize, (ny as i64 - e - 1) as usize);
                let mut r = Gradients::default();
                for (dk, dl, s) in [(0, 0, 1.0), (1, 0, -1.0), (0, 1, -1.0), (1, 1, 1.0)] {
                    r.add(s, at(k + dk, l + dl));
                }
                let slot = d.rem_euclid(fft.lx as i64) as usize
                    + fft.lx * e.rem_euclid(fft.ly as i64) as usize;
                for i in 0..3 {
                    let mut unit = [0.0; 3];
                    unit[i] = 1.0;
                    for (c, v) in r.stress(unit, g, nu).into_iter().enumerate() {
                        kernels[6 * i + c][slot] = v;
                    }
                }
            }
        }
        let kernels: Vec<Vec<Complex64>> =
            kernels.into_iter().map(|mut k| fft.forward(&mut k)).collect();
        let mut slice = vec![[0.0; 6]; fft.lx * fft.ly];
        for c in 0..6 {
            let mut spec: Vec<Complex64> = (0..spectra[0].len())
                .map(|f| (0..3).map(|i| kernels[6 * i + c][f] * spectra[i][f]).sum())
                .collect();
            for (s, v) in slice.iter_mut().zip(fft.inverse(&mut spec)) {
                s[c] = v;
            }
        }
        slice
    }
}

/// Two-dimensional real FFTs of `lx` x `ly` (row-major real arrays, rows of `lx`),
/// spectra column-major (`lx / 2 + 1` columns of `ly`).
struct Fft2 {
    lx: usize,
    ly: usize,
    r2c: Arc<dyn RealToComplex<f64>>,
    c2r: Arc<dyn ComplexToReal<f64>>,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
}

impl Fft2 {
    fn new(lx: usize, ly: usize) -> Fft2 {
        let (mut real, mut complex) = (RealFftPlanner::<f64>::new(), FftPlanner::<f64>::new());
        Fft2 {
            lx,
            ly,
            r2c: real.plan_fft_forward(lx),
            c2r: real.plan_fft_inverse(lx),
            forward: complex.plan_fft_forward(ly),
            inverse: complex.plan_fft_inverse(ly),
        }
    }

    fn forward(&self, real: &mut [f64]) -> Vec<Complex64> {
        let cx = self.lx / 2 + 1;
        let mut rows = vec![Complex64::new(0.0, 0.0); cx * self.ly];
        for (r, out) in real.chunks_exact_mut(self.lx).zip(rows.chunks_exact_mut(cx)) {
            self.r2c.process(r, out).expect("FFT lengths are consistent");
        }
        let mut cols: Vec<Complex64> = (0..cx)
            .flat_map(|k| (0..self.ly).map(move |r| (k, r)))
            .map(|(k, r)| rows[k + cx * r])
            .collect();
        self.forward.process(&mut cols);
        cols
    }

    /// The inverse of `forward`, scaled by `1 / (lx ly)`.
    fn inverse(&self, spec: &mut [Complex64]) -> Vec<f64> {
        let cx = self.lx / 2 + 1;
        self.inverse.process(spec);
        let scale = 1.0 / (self.lx * self.ly) as f64;
        let mut real = vec![0.0; self.lx * self.ly];
        let mut row = vec![Complex64::new(0.0, 0.0); cx];
        for (r, out) in real.chunks_exact_mut(self.lx).enumerate() {
            for k in 0..cx {
                row[k] = spec[r + self.ly * k] * scale;
            }
            row[0].im = 0.0;
            if self.lx % 2 == 0 {
                row[cx - 1].im = 0.0;
            }
            self.c2r.process(&mut row, out).expect("FFT lengths are consistent");
        }
        real
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 80e9;
    const NU: f64 = 0.3;

    /// The stress at `(0, 0, z)` of a traction `t` on a small square of side `h`
    /// centred at `(x, y)`, as a point force `t h²`.
    fn small_square(x: f64, y: f64, z: f64, t: [f64; 3], h: f64) -> Stress {
        Gradients::rectangle(x, y, h / 2.0, h / 2.0, z).stress(t, G, NU)
    }

    /// Boussinesq's unit normal force pushing into the solid (Johnson, Contact
    /// Mechanics, eq. 3.20; Kalker's frame, z into the solid) at the offset `(rx, ry)`
    /// of the point from the force, depth `z`.
    fn boussinesq(rx: f64, ry: f64, z: f64) -> Stress {
        let (r2, rho) = (rx * rx + ry * ry, (rx * rx + ry * ry + z * z).sqrt());
        let c = -3.0 / (2.0 * PI * rho.powi(5));
        let rr =
            ((1.0 - 2.0 * NU) / r2 * (1.0 - z / rho) - 3.0 * z * r2 / rho.powi(5)) / (2.0 * PI);
        let tt = -(1.0 - 2.0 * NU) * ((1.0 - z / rho) / r2 - z / rho.powi(3)) / (2.0 * PI);
        let (cx, cy) = (rx / r2.sqrt(), ry / r2.sqrt());
        let (xx, yy, xy) =
            (rr * cx * cx + tt * cy * cy, rr * cy * cy + tt * cx * cx, (rr - tt) * cx * cy);
        [xx, yy, c * z.powi(3), c * ry * z * z, c * rx * z * z, xy]
    }

    /// Cerruti's unit tangential force along +x on the solid (Johnson eq. 3.22), as
    /// `boussinesq`.
    fn cerruti(rx: f64, ry: f64, z: f64) -> Stress {
        let rho = (rx * rx + ry * ry + z * z).sqrt();
        let c = -3.0 / (2.0 * PI * rho.powi(5));
        let (b, m) = (1.0 - 2.0 * NU, (rho + z).powi(2));
        let p = 1.0 / (2.0 * PI * rho.powi(3));
        let xx = p
            * rx
            * (-3.0 * rx * rx / (rho * rho)
                + b / m * (rho * rho - ry * ry - 2.0 * rho * ry * ry / (rho + z)));
        let yy = p
            * rx
            * (-3.0 * ry * ry / (rho * rho)
                + b / m * (3.0 * rho * rho - rx * rx - 2.0 * rho * rx * rx / (rho + z)));
        let xy = p
            * ry
            * (-3.0 * rx * rx / (rho * rho)
                + b / m * (-rho * rho + rx * rx + 2.0 * rho * rx * rx / (rho + z)));
        [xx, yy, c * rx * z * z, c * rx * ry * z, c * rx * rx * z, xy]
    }

    #[test]
    fn a_small_square_acts_as_boussinesq_and_cerruti_point_forces() {
        // Johnson, Contact Mechanics, eqs. 3.20 and 3.22 (z into the solid, a force P
        // pushing in, Q along +x): σzz = -3P z³/(2πρ⁵); σxz = -3P r_x z²/(2πρ⁵) with r
        // the point's offset from the force; Cerruti: σzz = -3Q x z²/(2πρ⁵), σxz =
        // -3Q x² z/(2πρ⁵), σyz = -3Q x y z/(2πρ⁵). A square of side h = ρ/1000 is a
        // point force to O(h²/ρ²) = 1e-6; the tolerance is 1e-5 of the largest term.
        let (x, y, z): (f64, f64, f64) = (0.3e-3, -0.2e-3, 0.5e-3);
        let h = 1e-6;
        let f = h * h;
        // The point is at (0, 0, z), the force at (x, y): its offset from the force is
        // (-x, -y).
        let (rx, ry) = (-x, -y);
        let scale = (3.0 * z.powi(3) / (2.0 * PI * (rx * rx + ry * ry + z * z).powi(5).sqrt())) * f;
        let n = small_square(x, y, z, [0.0, 0.0, 1.0], h);
        let q = small_square(x, y, z, [1.0, 0.0, 0.0], h);
        for (got, want) in [(n, boussinesq(rx, ry, z)), (q, cerruti(rx, ry, z))] {
            for k in 0..6 {
                assert!((got[k] - want[k] * f).abs() < 1e-5 * scale, "{k}: {got:?} {want:?}");
            }
        }
    }

    #[test]
    fn a_wide_uniform_traction_is_carried_through_the_depth() {
        // Under a rectangle much wider than the depth, the stress on the plane below
        // its centre is the traction itself (σzz = -p, σxz = -q, σyz = -r: the solid
        // below the plane holds the layer above against it), to O(z/L) = 1e-4.
        let (z, half) = (1e-3, 10.0);
        let s = Gradients::rectangle(0.0, 0.0, half, half, z).stress([0.2, -0.3, 1.0], G, NU);
        assert!((s[2] + 1.0).abs() < 1e-4, "{s:?}");
        assert!((s[4] + 0.2).abs() < 1e-4, "{s:?}");
        assert!((s[3] - 0.3).abs() < 1e-4, "{s:?}");
    }

    /// A uniform grid of `nx` x `ny` nodes of spacing `h` from `(x0, y0)` (a face of a
    /// box), its influence on a steel half-space and the surface.
    fn grid(
        nx: usize,
        ny: usize,
        h: f64,
        x0: f64,
        y0: f64,
        symmetry: [bool; 2],
    ) -> (Influence, ContactSurface) {
        let line = |n: usize, o: f64| (0..n).map(|i| o + i as f64 * h).collect::<Vec<_>>();
        let (xs, ys) = (line(nx, x0), line(ny, y0));
        let mesh = crate::mesh::BoxMesh::new(xs.clone(), ys.clone(), vec![-1.0, 0.0]).unwrap();
        let region = [[xs[0], xs[nx - 1]], [ys[0], ys[ny - 1]]];
        let surf = ContactSurface::on_face(
            &mesh,
            crate::mesh::Face::ZMax,
            region,
            crate::surface::Profile::Flat,
        )
        .unwrap();
        let mat = Material::new(2.0 * G * (1.0 + NU), NU).unwrap();
        (Influence::new(&surf, super::super::Constants::of(mat), symmetry).unwrap(), surf)
    }

    #[test]
    fn fft_slices_equal_the_cell_by_cell_sum() {
        // Random forces on every node, the outer edges included (their half cells are
        // the lattice's corrections), with and without symmetry planes: the FFT
        // convolution against the direct sum over every cell, to 1e-10 of the largest
        // stress (round-off of the transforms).
        let mat = Material::new(2.0 * G * (1.0 + NU), NU).unwrap();
        let mut seed = 12345u64;
        let mut rand = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (symmetry, x0, y0) in [
            ([false, false], -0.3e-3, -0.2e-3),
            ([true, true], 0.0, 0.0),
            ([true, false], 0.0, -0.2e-3),
        ] {
            let (inf, surf) = grid(7, 6, 0.1e-3, x0, y0, symmetry);
            let p: Vec<f64> = (0..3 * surf.len())
                .map(|r| {
                    let (i, a) = (r / 3, r % 3);
                    let on = |k: usize| symmetry[k] && surf.st[i][k].abs() < 1e-12;
                    if a == 1 && on(0) || a == 2 && on(1) {
                        0.0
                    } else {
                        1e3 * (rand() + if a == 0 { 0.6 } else { 0.0 })
                    }
                })
                .collect();
            let tr = Tractions::of(&inf, &surf, &p);
            assert!(tr.lattice.is_some(), "{symmetry:?}");
            // On the surface itself a point on an edge of the patch sits on the edge of
            // a loaded cell, where the stress jumps: the depths start just below it.
            let depths = [0.002e-3, 0.05e-3, 0.25e-3];
            let f = tr.on_box([-1.0, 1.0], [-1.0, 1.0], &depths, mat).unwrap();
            let scale = f.stress.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            let mut k = 0;
            for &z in &depths {
                for &y in &f.y {
                    for &x in &f.x {
                        let d = tr.at(x, y, z, mat);
                        for c in 0..6 {
                            assert!(
                                (f.stress[k][c] - d[c]).abs() <= 1e-10 * scale,
                                "{symmetry:?} ({x}, {y}, {z}) {c}: {} {}",
                                f.stress[k][c],
                                d[c]
                            );
                        }
                        k += 1;
                    }
                }
            }
        }
    }

    /// Hertz's pressure on a quarter grid of `n` nodes per contact radius: the axis
    /// stresses' largest error (share of p0) over depths 0.1 a .. 2 a and the surface
    /// radial stress at the edge.
    fn hertz_errors(n: usize) -> (f64, f64, f64) {
        let a = 1e-3;
        let h = a / n as f64;
        let hz = crate::analytic::Hertz { force: 0.0, radius: a, max_pressure: 1e9 };
        let (inf, surf) = grid(n + n / 2 + 1, n + n / 2 + 1, h, 0.0, 0.0, [true, true]);
        let p: Vec<f64> = (0..surf.len())
            .flat_map(|i| {
                let r2 = (surf.st[i][0].powi(2) + surf.st[i][1].powi(2)) / (a * a);
                [1e9 * (1.0 - r2).max(0.0).sqrt() * surf.weights[i], 0.0, 0.0]
            })
            .collect();
        let mat = Material::new(2.0 * G * (1.0 + NU), NU).unwrap();
        let tr = Tractions::of(&inf, &surf, &p);
        let depths: Vec<f64> = (1..=20).map(|k| 0.1 * a * k as f64).collect();
        let f = tr.on_box([0.0, 0.0], [0.0, 0.0], &depths, mat).unwrap();
        let axis = depths
            .iter()
            .zip(&f.stress)
            .map(|(&z, s)| {
                let [sr, sz] = hz.axis_stress(z, NU);
                ((s[0] - sr).abs().max((s[1] - sr).abs()).max((s[2] - sz).abs())) / 1e9
            })
            .fold(0.0, f64::max);
        // The largest shear on the axis, (σz - σr)/2 over depths 0.3 a .. 0.7 a at a / 100.
        let fine: Vec<f64> = (30..=70).map(|k| 0.01 * a * k as f64).collect();
        let g = tr.on_box([0.0, 0.0], [0.0, 0.0], &fine, mat).unwrap();
        let tau = g.stress.iter().map(|s| 0.5 * (s[0] - s[2]).abs()).fold(0.0, f64::max);
        let want = fine
            .iter()
            .map(|&z| {
                let [sr, sz] = hz.axis_stress(z, NU);
                0.5 * (sr - sz).abs()
            })
            .fold(0.0, f64::max);
        let edge = tr.on_box([a, a], [0.0, 0.0], &[0.0], mat).unwrap().stress[0][0];
        (axis, (tau - want).abs() / 1e9, (edge - hz.edge_stress(NU)).abs() / 1e9)
    }

    #[test]
    fn hertz_pressure_gives_hertz_stresses_below_the_surface() {
        // Johnson eqs. 3.44-3.45 (ν = 0.3): on the axis σr = σθ and σz, the largest
        // shear 0.31 p0 at 0.48 a; on the surface at the edge σr = (1 - 2ν) p0 / 3. The
        // pressure is sampled at the nodes, uniform over each cell, so the error is the
        // discretisation's: it must shrink with the grid (halving h at least halves
        // the axis error) and be below 0.3 % of p0 at 32 nodes per radius on the axis,
        // 2 % at the edge (where the pressure's square-root edge sits inside a cell).
        let (c, f) = (hertz_errors(16), hertz_errors(32));
        eprintln!("Hertz: 16 nodes per radius {c:?}, 32 {f:?} (shares of p0)");
        assert!(f.0 < 3e-3 && f.0 < 0.5 * c.0, "axis {c:?} {f:?}");
        assert!(f.1 < 3e-3, "largest shear {f:?}");
        assert!(f.2 < 2e-2 && f.2 < c.2, "edge {c:?} {f:?}");
        let want = (0..=1000)
            .map(|k| 1e-3 * k as f64)
            .map(|z| {
                let hz = crate::analytic::Hertz { force: 0.0, radius: 1.0, max_pressure: 1.0 };
                let [sr, sz] = hz.axis_stress(z, NU);
                (0.5 * (sr - sz), z)
            })
            .fold((0.0, 0.0), |m, v| if v.0 > m.0 { v } else { m });
        assert!((want.0 - 0.31).abs() < 0.005 && (want.1 - 0.48).abs() < 0.01, "{want:?}");
    }

    /// A sliding sphere's tractions on a grid of `n` nodes per radius `a` over 1.5 a
    /// (the half y >= 0): the pressure `p0 sqrt(1 - r²/a²)` and the friction
    /// `q0 sqrt(1 - r²/a²)` along +x on the solid, sampled at the nodes. Slip along x
    /// keeps the mirror y = 0 only (across x = 0 the traction would be reversed).
    fn sliding_tractions(n: usize, a: f64, p0: f64, q0: f64) -> Tractions {
        let (h, m) = (a / n as f64, n + n / 2);
        let (inf, surf) = grid(2 * m + 1, m + 1, h, -(m as f64) * h, 0.0, [false, true]);
        let p: Vec<f64> = (0..surf.len())
            .flat_map(|i| {
                let r2 = (surf.st[i][0].powi(2) + surf.st[i][1].powi(2)) / (a * a);
                let shape = (1.0 - r2).max(0.0).sqrt() * surf.weights[i];
                // P_t is the force on the foundation: the solid's traction is -P_t / I.
                [p0 * shape, -q0 * shape, 0.0]
            })
            .collect();
        Tractions::of(&inf, &surf, &p)
    }

    /// A traction q0 sqrt(1 - r²/a²) along +x on the solid on a grid of `n` nodes per
    /// radius: the worst error of σx, σy, σxy on the surface inside r < 0.7 a against
    /// Hamilton and Goodman's linear fields (share of q0).
    fn hamilton_error(n: usize) -> f64 {
        let (a, q0) = (1e-3, 1e8);
        let mat = Material::new(2.0 * G * (1.0 + NU), NU).unwrap();
        let tr = sliding_tractions(n, a, 0.0, q0);
        let f = tr.on_box([-0.7 * a, 0.7 * a], [-0.7 * a, 0.7 * a], &[0.0], mat).unwrap();
        let mut worst: f64 = 0.0;
        let mut k = 0;
        for &y in &f.y {
            for &x in &f.x {
                let s = f.stress[k];
                k += 1;
                if x * x + y * y > (0.7 * a).powi(2) {
                    continue;
                }
                let c = PI / 8.0 * q0 / a;
                let want = [-c * (4.0 + NU) * x, -c * 3.0 * NU * x, -c * (2.0 - NU) * y];
                for (got, w) in [s[0], s[1], s[5]].into_iter().zip(want) {
                    worst = worst.max((got - w).abs() / q0);
                }
            }
        }
        worst
    }

    #[test]
    fn a_hertzian_shear_traction_gives_hamiltons_surface_stresses() {
        // A sliding sphere's friction, q0 = mu p0: inside the contact on the surface
        // (Hamilton and Goodman 1966; Johnson, Contact Mechanics, Sect. 7.1) σx = -π (4 +
        // ν)/8 q0 x/a, σy = -π 3ν/8 q0 x/a, σxy = -π (2 - ν)/8 q0 y/a. The error is the
        // cells' discretisation: it must fall with the grid, under 1.5 % of q0 at 32
        // nodes per radius.
        let (c, f) = (hamilton_error(16), hamilton_error(32));
        eprintln!(
            "Hamilton's surface stresses: worst {c:.2e} q0 at 16 nodes per radius, {f:.2e} at 32"
        );
        assert!(f < 1.5e-2 && f < 0.8 * c, "{c} {f}");
    }

    /// Gauss–Legendre nodes and weights on [0, 1] (Newton on P_n from Chebyshev guesses).
    fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
                let mut dp = 1.0;
                for _ in 0..100 {
                    let (mut p0, mut p1) = (1.0, x);
                    for k in 2..=n {
                        (p0, p1) =
                            (p1, ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64);
                    }
                    dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                    let dx = p1 / dp;
                    x -= dx;
                    if dx.abs() < 1e-15 {
                        break;
                    }
                }
                ((1.0 - x) / 2.0, 1.0 / ((1.0 - x * x) * dp * dp))
            })
            .collect()
    }

    /// A sliding sphere's tractions (Hertz's pressure p0 sqrt(1 - r²/a²) and the
    /// friction mu p0 sqrt(1 - r²/a²) along +x on the solid) at `(x, y)`, depth `z`:
    /// Boussinesq's and Cerruti's point forces integrated over the disc by quadrature
    /// (Kalker's frame), the integral Hamilton's explicit equations (1983) evaluate in
    /// closed form. With r = a sin t the traction is p0 cos t and the integrand smooth:
    /// Gauss–Legendre in t, the trapezoidal rule (spectral for a periodic integrand) in
    /// the angle.
    fn sliding_sphere(x: f64, y: f64, z: f64, a: f64, p0: f64, mu: f64, nodes: usize) -> Stress {
        let mut s = [0.0; 6];
        let angles = 2 * nodes;
        for (u, w) in gauss_legendre(nodes) {
            let t = 0.5 * PI * u;
            let (r, q) = (a * t.sin(), p0 * t.cos());
            let weight = 0.5 * PI * w * a * r * t.cos() * 2.0 * PI / angles as f64;
            for k in 0..angles {
                let phi = 2.0 * PI * k as f64 / angles as f64;
                let (rx, ry) = (x - r * phi.cos(), y - r * phi.sin());
                let (n, c) = (boussinesq(rx, ry, z), cerruti(rx, ry, z));
                for i in 0..6 {
                    s[i] += weight * q * (n[i] + mu * c[i]);
                }
            }
        }
        s
    }

    /// Hertz's pressure p0 sqrt(1 - r²/a²) alone at `(x, y)`, depth `z > 0`, in closed
    /// form: Hamilton's explicit equations (1983, the normal load's part; Kalker's
    /// frame), with A = r² + z² - a², S = sqrt(A² + 4a²z²), M = sqrt((S + A)/2), N =
    /// sqrt((S - A)/2), phi = atan(a/M), G = M² - N² + zM - aN, H = 2MN + aM + zN.
    fn hamilton_normal(x: f64, y: f64, z: f64, a: f64, p0: f64) -> Stress {
        let c = p0 / a;
        let r2 = x * x + y * y;
        if r2 < 1e-24 * a * a {
            let xx =
                c * ((1.0 + NU) * (z * (a / z).atan() - a) + a.powi(3) / (2.0 * (a * a + z * z)));
            return [xx, xx, -c * a.powi(3) / (a * a + z * z), 0.0, 0.0, 0.0];
        }
        let aa = r2 + z * z - a * a;
        let s = (aa * aa + 4.0 * a * a * z * z).sqrt();
        let (m, n) = (((s + aa) / 2.0).sqrt(), ((s - aa) / 2.0).sqrt());
        let phi = (a / m).atan();
        let g = m * m - n * n + z * m - a * n;
        let h = 2.0 * m * n + a * m + z * n;
        let common = (1.0 - NU) * n * z * z
            - (1.0 - 2.0 * NU) / 3.0 * (n * s + 2.0 * aa * n + a.powi(3))
            - NU * m * z * a;
        let xx = c
            * ((1.0 + NU) * z * phi
                + ((y * y - x * x) / r2 * common
                    - n * (x * x + 2.0 * NU * y * y)
                    - m * x * x * z * a / s)
                    / r2);
        let yy = c
            * ((1.0 + NU) * z * phi
                + ((x * x - y * y) / r2 * common
                    - n * (y * y + 2.0 * NU * x * x)
                    - m * y * y * z * a / s)
                    / r2);
        let zz = c * (-n + a * z * m / s);
        let xy = c
            * (x * y * (1.0 - 2.0 * NU) / (r2 * r2)
                * (-n * r2 + 2.0 / 3.0 * n * (s + 2.0 * aa) - z * (z * n + a * m)
                    + 2.0 / 3.0 * a.powi(3))
                + x * y * z / (r2 * r2) * (-a * m * r2 / s - z * n + a * m));
        let shear = |v: f64| c * (-z * (v * n / s - v * z * h / (g * g + h * h)));
        [xx, yy, zz, shear(y), shear(x), xy]
    }

    #[test]
    fn hertzs_pressure_gives_hamiltons_explicit_stresses_below_the_surface() {
        // Two independent evaluations of the same field off the axis: Hamilton's closed
        // form and Boussinesq's point force integrated over the disc (`sliding_sphere`
        // at mu = 0), inside, at and outside the contact's edge, at depths a/10 to 2 a.
        // They agree to the quadrature's error (measured 1.3e-8 p0, largest at a/10
        // below the edge, where the integrand is least smooth; bound 1e-7), so the
        // quadrature, whose friction half is Cerruti's force checked above, is the
        // reference the cells' stresses are held to (`sliding_sphere_error`).
        let (a, p0) = (1e-3, 1.0);
        let mut worst: f64 = 0.0;
        for &(x, y) in &[(0.0, 0.0), (0.3, 0.1), (-0.7, 0.4), (1.0, 0.0), (0.6, -0.8), (1.4, 0.5)] {
            for &z in &[0.1, 0.25, 0.5, 1.0, 2.0] {
                let (x, y, z) = (x * a, y * a, z * a);
                let want = hamilton_normal(x, y, z, a, p0);
                let got = sliding_sphere(x, y, z, a, p0, 0.0, 96);
                for i in 0..6 {
                    worst = worst.max((got[i] - want[i]).abs() / p0);
                }
            }
        }
        eprintln!("Hamilton's explicit normal-load stresses against the integrated point forces: {worst:.2e} p0");
        assert!(worst < 1e-7, "{worst:e}");
    }

    /// A sliding sphere's tractions on a grid of `n` nodes per radius: the worst error
    /// of all six stresses (share of p0) on the box x in [-a, a], y in [0, a/2] at
    /// depths a/4, a/2 and a against `sliding_sphere`.
    fn sliding_sphere_error(n: usize, mu: f64) -> f64 {
        let (a, p0) = (1e-3, 1e9);
        let mat = Material::new(2.0 * G * (1.0 + NU), NU).unwrap();
        let tr = sliding_tractions(n, a, p0, mu * p0);
        let depths = [0.25 * a, 0.5 * a, a];
        let f = tr.on_box([-a, a], [0.0, 0.5 * a], &depths, mat).unwrap();
        let mut worst: f64 = 0.0;
        let mut k = 0;
        for &z in &f.z {
            for &y in &f.y {
                for &x in &f.x {
                    let want = to_crate_frame(sliding_sphere(x, y, z, a, p0, mu, 48));
                    let got = f.stress[k];
                    k += 1;
                    for i in 0..6 {
                        worst = worst.max((got[i] - want[i]).abs() / p0);
                    }
                }
            }
        }
        worst
    }

    #[test]
    fn a_sliding_sphere_gives_the_integrated_point_force_stresses_below_the_surface() {
        // The quadrature is converged: 48 and 96 nodes agree to 1e-9 p0 at a/4 below the
        // contact's edge, where the integrand is least smooth.
        let (a, mu) = (1e-3, 0.3);
        let (c, f) = (
            sliding_sphere(-a, 0.0, 0.25 * a, a, 1.0, mu, 48),
            sliding_sphere(-a, 0.0, 0.25 * a, a, 1.0, mu, 96),
        );
        let q = c.iter().zip(&f).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        assert!(q < 1e-9, "quadrature {q:.2e}: {c:?} {f:?}");
        // The cells carry the tractions sampled at the nodes, uniform over each cell:
        // the error is the discretisation's and must shrink with the grid (measured
        // 2026-12-25: 6.5e-3 p0 at 16 nodes per radius, 1.8e-3 at 32; the friction's
        // share is 0.1 p0 and more, so a wrong sign or direction fails by far).
        let (e16, e32) = (sliding_sphere_error(16, mu), sliding_sphere_error(32, mu));
        eprintln!("sliding sphere below the surface: worst {e16:.2e} p0 at 16 nodes per radius, {e32:.2e} at 32");
        assert!(e32 < 3e-3 && e32 < 0.5 * e16, "{e16:.2e} {e32:.2e}");
    }

    #[test]
    fn principal_stresses_are_the_eigenvalues() {
        // A diagonal tensor rotated by a known rotation: its principal stresses back,
        // and von Mises' stress unchanged by the rotation.
        let d = [3.0e8, -1.0e8, -5.0e8];
        let (c, s) = (0.6f64, 0.8f64);
        // Rotation about z by (c, s), then about x by 90 degrees: R = Rx Rz.
        let rz = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        let rx = [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]];
        let r: [[f64; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..3).map(|k| rx[i][k] * rz[k][j]).sum())
        });
        let m = |i: usize, j: usize| (0..3).map(|k| r[i][k] * d[k] * r[j][k]).sum::<f64>();
        let t = [m(0, 0), m(1, 1), m(2, 2), m(1, 2), m(0, 2), m(0, 1)];
        let got = principal(t);
        for (g, w) in got.iter().zip(d) {
            assert!((g - w).abs() < 1e-6, "{got:?}");
        }
        let vm = von_mises([d[0], d[1], d[2], 0.0, 0.0, 0.0]);
        assert!((von_mises(t) - vm).abs() < 1e-6 * vm);
        assert_eq!(principal([2.0, 2.0, 2.0, 0.0, 0.0, 0.0]), [2.0; 3]);
    }
}
