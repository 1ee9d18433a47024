//! Crack initiation under fretting (not part of the paper; issue 53): multiaxial
//! critical-plane criteria over a load cycle's stress history at a point, for the
//! elastic histories of `halfspace::stress` (strains by Hooke's law).
//!
//! - Smith–Watson–Topper (Smith, Watson and Topper, J. Materials 5, 1970; in its
//!   critical-plane form, Socie 1987): `SWT = σ_n,max ε_a`, the largest normal stress on
//!   a plane times the amplitude of its normal strain, on the plane where it is largest.
//! - Fatemi–Socie (Fatemi and Socie, Fatigue Fract. Eng. Mater. Struct. 11, 1988):
//!   `FS = γ_a (1 + k σ_n,max / σ_y)`, the shear strain amplitude `γ_a` (engineering
//!   shear) of a plane raised by its largest normal stress, with the material's `k` and
//!   yield stress, on the plane where the whole parameter is largest (Socie and
//!   Marquis' form: taken on the plane of the largest `γ_a` alone, near ties between
//!   planes of different normal stress make it jump, by 5 % under 2.5° rotations).
//!
//! - Ruiz's fretting damage parameter (Ruiz, Boddington and Chen, Exp. Mech. 24,
//!   1984) on the surface: `FDP = σ_T τ δ`, the surface stress along the slip times
//!   the frictional shear traction times the relative slip amplitude (`ruiz`).
//!
//! Planes are searched over normals on a hemisphere at a stated angular step; a
//! plane's shear amplitude is the largest half range of the shear strain along the
//! in-plane directions at the same step.

use crate::error::{invalid, Result};
use crate::fe::Material;
use crate::halfspace::stress::{Stress, StressField};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Candidate plane normals: a hemisphere at an angular step (radians), the coordinate
/// axes among them.
#[derive(Debug, Clone, PartialEq)]
pub struct Planes {
    pub step: f64,
    pub normals: Vec<[f64; 3]>,
}

impl Planes {
    /// Normals at polar angles `0, step, .., π/2` and, on each circle of latitude,
    /// azimuths at about `step` of arc (`step` in degrees, 0.5 to 30).
    pub fn hemisphere(step_degrees: f64) -> Result<Planes> {
        if !(0.5..=30.0).contains(&step_degrees) {
            return invalid!(
                "fatigue.plane-step",
                "fatigue.plane-step = {step_degrees} degrees must be 0.5 to 30"
            );
        }
        let step = step_degrees.to_radians();
        let rings = (0.5 * PI / step).round() as usize;
        let mut normals = vec![[0.0, 0.0, 1.0]];
        for r in 1..=rings {
            let theta = 0.5 * PI * r as f64 / rings as f64;
            // A multiple of 4 azimuths (the axes x and y on the equator), half a turn on
            // the equator (n and -n are one plane).
            let count = (4 * ((2.0 * PI * theta.sin() / step / 4.0).round() as usize)).max(4);
            let turn = if r == rings { count / 2 } else { count };
            for k in 0..turn {
                let phi = 2.0 * PI * k as f64 / count as f64;
                normals.push([theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos()]);
            }
        }
        Ok(Planes { step, normals })
    }
}

/// A criterion's value on its critical plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Critical {
    pub value: f64,
    pub normal: [f64; 3],
}

/// The strain tensor (Voigt, tensor shears) of the stress `s` on material `m`.
fn strain(s: Stress, m: Material) -> Stress {
    let (e, nu) = (m.young, m.poisson);
    let tr = s[0] + s[1] + s[2];
    std::array::from_fn(|i| {
        let d = if i < 3 { nu * tr } else { 0.0 };
        ((1.0 + nu) * s[i] - d) / e
    })
}

/// `t · a n` for a symmetric tensor `a` (Voigt: xx, yy, zz, yz, xz, xy).
fn project(a: Stress, t: [f64; 3], n: [f64; 3]) -> f64 {
    let an = [
        a[0] * n[0] + a[5] * n[1] + a[4] * n[2],
        a[5] * n[0] + a[1] * n[1] + a[3] * n[2],
        a[4] * n[0] + a[3] * n[1] + a[2] * n[2],
    ];
    t[0] * an[0] + t[1] * an[1] + t[2] * an[2]
}

/// Half the range of `v`.
fn amplitude(v: impl Iterator<Item = f64>) -> f64 {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(x), h.max(x)));
    0.5 * (hi - lo)
}

/// Smith–Watson–Topper over the stress `history` of a point (Pa; the value in Pa).
pub fn smith_watson_topper(history: &[Stress], m: Material, planes: &Planes) -> Critical {
    let strains: Vec<Stress> = history.iter().map(|s| strain(*s, m)).collect();
    best(planes, |n| {
        let sigma_max = history.iter().map(|s| project(*s, n, n)).fold(f64::NEG_INFINITY, f64::max);
        sigma_max.max(0.0) * amplitude(strains.iter().map(|e| project(*e, n, n)))
    })
}

/// Fatemi–Socie over the stress `history` of a point, with the material's constant `k`
/// and yield stress `yield_stress` (Pa); the value is a strain (dimensionless).
pub fn fatemi_socie(
    history: &[Stress],
    m: Material,
    k: f64,
    yield_stress: f64,
    planes: &Planes,
) -> Critical {
    let strains: Vec<Stress> = history.iter().map(|s| strain(*s, m)).collect();
    best(planes, |n| {
        let gamma = 2.0 * shear_amplitude(&strains, n, planes.step);
        let sigma_max = history.iter().map(|s| project(*s, n, n)).fold(f64::NEG_INFINITY, f64::max);
        gamma * (1.0 + k * sigma_max.max(0.0) / yield_stress)
    })
}

/// The largest half range over in-plane directions (at `step`) of the tensor shear
/// strain `t · ε n` on the plane of normal `n`.
fn shear_amplitude(strains: &[Stress], n: [f64; 3], step: f64) -> f64 {
    // Two unit vectors spanning the plane.
    let a = if n[2].abs() < 0.9 { [0.0, 0.0, 1.0] } else { [1.0, 0.0, 0.0] };
    let cross = |u: [f64; 3], v: [f64; 3]| {
        [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    };
    let unit = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        v.map(|x| x / l)
    };
    let (u, v) = (unit(cross(n, a)), unit(cross(n, unit(cross(n, a)))));
    let count = (PI / step).round().max(2.0) as usize;
    (0..count)
        .map(|k| {
            let psi = PI * k as f64 / count as f64;
            let t = std::array::from_fn(|i| psi.cos() * u[i] + psi.sin() * v[i]);
            amplitude(strains.iter().map(|e| project(*e, t, n)))
        })
        .fold(0.0, f64::max)
}

/// The plane of `planes` where `f` is largest.
/// Ruiz's fretting damage parameter at a surface point over a cycle, from its stresses
/// (the surface traction is their σ_xz, σ_yz) and its slips (the tangential position
/// relative to the counter-face, (x, y) m, one per increment): `σ_T,max τ_max δ`, with
/// δ the relative slip amplitude (half the largest distance between two of the slips),
/// s the direction between those two, σ_T = s·σ·s the surface stress along the slip
/// (its largest tensile value over the cycle, 0 when it is never tensile) and τ the
/// shear traction |(σ_xz, σ_yz)| (its largest). Zero where the point does not slip.
pub fn ruiz(stresses: &[Stress], slips: &[[f64; 2]]) -> f64 {
    let mut far = (0.0, [1.0, 0.0]);
    for (i, a) in slips.iter().enumerate() {
        for b in &slips[i + 1..] {
            let d = [b[0] - a[0], b[1] - a[1]];
            let r = d[0].hypot(d[1]);
            if r > far.0 {
                far = (r, [d[0] / r, d[1] / r]);
            }
        }
    }
    let (range, s) = far;
    if range == 0.0 {
        return 0.0;
    }
    let along = |t: &Stress| s[0] * s[0] * t[0] + s[1] * s[1] * t[1] + 2.0 * s[0] * s[1] * t[5];
    let tension = stresses.iter().map(along).fold(0.0, f64::max);
    let shear = stresses.iter().map(|t| t[3].hypot(t[4])).fold(0.0, f64::max);
    tension * shear * range / 2.0
}

fn best(planes: &Planes, f: impl Fn([f64; 3]) -> f64) -> Critical {
    planes.normals.iter().map(|&n| Critical { value: f(n), normal: n }).fold(
        Critical { value: f64::NEG_INFINITY, normal: [0.0, 0.0, 1.0] },
        |b, c| if c.value > b.value { c } else { b },
    )
}

/// The criteria at every point of a box over a cycle's stress `history` (one field per
/// increment, all on the same box), on rayon's threads; Fatemi–Socie when its
/// constants `(k, yield stress)` are given; Ruiz's parameter on the box's surface
/// layer when `slips` gives, per increment, each surface point's slip (`ruiz`).
pub fn over_box(
    history: &[StressField],
    slips: Option<&[Vec<[f64; 2]>]>,
    m: Material,
    planes: &Planes,
    fatemi_socie_constants: Option<(f64, f64)>,
) -> Result<CriticalField> {
    let Some(first) = history.first() else {
        return invalid!("fatigue", "the criteria need the stresses of at least one increment");
    };
    let points = first.stress.len();
    if history.iter().any(|f| f.x != first.x || f.y != first.y || f.z != first.z) {
        return invalid!("fatigue", "the stress history's fields lie on different boxes");
    }
    let at = |p: usize| -> (Critical, Option<Critical>) {
        let h: Vec<Stress> = history.iter().map(|f| f.stress[p]).collect();
        let swt = smith_watson_topper(&h, m, planes);
        (swt, fatemi_socie_constants.map(|(k, sy)| fatemi_socie(&h, m, k, sy, planes)))
    };
    // The points are independent: rayon's threads share them.
    let (swt, fs): (Vec<Critical>, Vec<Option<Critical>>) =
        (0..points).into_par_iter().map(at).unzip();
    let fs = fs.into_iter().collect::<Option<Vec<_>>>();
    let surface = first.x.len() * first.y.len();
    let ruiz = match slips {
        None => None,
        Some(s) if s.len() != history.len() || s.iter().any(|v| v.len() != surface) => {
            return invalid!(
                "fatigue",
                "Ruiz's parameter needs one slip per surface point and increment"
            );
        }
        Some(_) if first.z.first() != Some(&0.0) => {
            return invalid!("fatigue", "Ruiz's parameter needs the box's surface layer (depth 0)");
        }
        Some(s) => Some(
            (0..surface)
                .map(|p| {
                    let h: Vec<Stress> = history.iter().map(|f| f.stress[p]).collect();
                    ruiz(&h, &s.iter().map(|v| v[p]).collect::<Vec<_>>())
                })
                .collect(),
        ),
    };
    Ok(CriticalField {
        x: first.x.clone(),
        y: first.y.clone(),
        z: first.z.clone(),
        swt,
        fatemi_socie: fs,
        ruiz,
    })
}

/// One cycle's stress history on a box, gathered increment by increment by a run:
/// whole only when it began with the cycle (a run resumed inside a cycle, or a jump's
/// check cycle taken back, has none).
#[derive(Debug, Clone, Default)]
pub struct CycleHistory {
    fields: Vec<StressField>,
    /// Per increment, each surface point's slip (for Ruiz's parameter).
    slips: Vec<Vec<[f64; 2]>>,
    whole: bool,
}

impl CycleHistory {
    /// A new cycle begins: the history starts empty and whole.
    pub fn start(&mut self) {
        (self.fields, self.slips, self.whole) = (Vec::new(), Vec::new(), true);
    }
    /// An increment's stresses and its surface points' slips.
    pub fn push(&mut self, field: StressField, slips: Vec<[f64; 2]>) {
        self.fields.push(field);
        self.slips.push(slips);
    }
    /// The history is dropped and no longer whole.
    pub fn discard(&mut self) {
        (self.fields, self.slips, self.whole) = (Vec::new(), Vec::new(), false);
    }
    /// At the cycle's end: the criteria over the whole history (`over_box`), or None
    /// when it is not whole; the history is dropped.
    pub fn finish(
        &mut self,
        m: Material,
        planes: &Planes,
        fatemi_socie_constants: Option<(f64, f64)>,
    ) -> Result<Option<CriticalField>> {
        let done = match self.whole && !self.fields.is_empty() {
            true => {
                Some(over_box(&self.fields, Some(&self.slips), m, planes, fatemi_socie_constants)?)
            }
            false => None,
        };
        self.discard();
        Ok(done)
    }
}

/// The criteria on a box (`over_box`), point `a + nx (b + ny k)` at `(x[a], y[b])`,
/// depth `z[k]`; Ruiz's parameter on the surface layer (`a + nx b`).
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalField {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub swt: Vec<Critical>,
    pub fatemi_socie: Option<Vec<Critical>>,
    pub ruiz: Option<Vec<f64>>,
}

impl CriticalField {
    /// The largest of `values` (the box's points from the first, in order) and where:
    /// `(value, [x, y, depth])`.
    pub fn largest(&self, values: impl IntoIterator<Item = f64>) -> (f64, [f64; 3]) {
        crate::halfspace::stress::largest_on([&self.x, &self.y, &self.z], values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn steel() -> Material {
        Material::new(210e9, 0.3).unwrap()
    }

    /// A cycle of 36 steps of `f(phase)`.
    fn cycle(f: impl Fn(f64) -> Stress) -> Vec<Stress> {
        (0..36).map(|k| f(2.0 * PI * k as f64 / 36.0)).collect()
    }

    #[test]
    fn the_hemisphere_holds_the_axes_once() {
        let p = Planes::hemisphere(5.0).unwrap();
        for axis in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] {
            let hits =
                p.normals.iter().filter(|n| (0..3).all(|i| (n[i] - axis[i]).abs() < 1e-12)).count();
            assert_eq!(hits, 1, "{axis:?}");
        }
        // No plane twice (n and -n).
        for (i, a) in p.normals.iter().enumerate() {
            for b in &p.normals[i + 1..] {
                let dot: f64 = (0..3).map(|k| a[k] * b[k]).sum();
                assert!(dot.abs() < 1.0 - 1e-9, "{a:?} {b:?}");
            }
        }
        assert!(Planes::hemisphere(0.1).is_err() && Planes::hemisphere(f64::NAN).is_err());
    }

    #[test]
    fn uniaxial_cycles_give_the_closed_forms() {
        // σxx = σm + σa sin: SWT = (σm + σa) σa / E on the plane normal to x. On the
        // plane at θ to x (normal (cos θ, 0, sin θ)), γa = (1 + ν) σa sin 2θ / E and
        // σn,max = (σm + σa) cos² θ: FS is the largest of γa (1 + k σn,max / σy) over
        // the hemisphere's θ (multiples of 5 degrees), each exact there.
        let m = steel();
        let (sm, sa) = (50e6, 200e6);
        let h = cycle(|p| [sm + sa * p.sin(), 0.0, 0.0, 0.0, 0.0, 0.0]);
        let planes = Planes::hemisphere(5.0).unwrap();
        let swt = smith_watson_topper(&h, m, &planes);
        let want = (sm + sa) * sa / m.young;
        assert!((swt.value - want).abs() < 1e-12 * want, "{swt:?} {want}");
        assert!((swt.normal[0].abs() - 1.0).abs() < 1e-12, "{swt:?}");
        let (k, sy) = (0.6, 350e6);
        let fs = fatemi_socie(&h, m, k, sy, &planes);
        let want = (0..=18)
            .map(|i| (5.0 * i as f64).to_radians())
            .map(|t| {
                (1.0 + m.poisson) * sa * (2.0 * t).sin() / m.young
                    * (1.0 + k * (sm + sa) * t.cos().powi(2) / sy)
            })
            .fold(0.0, f64::max);
        assert!((fs.value - want).abs() < 1e-9 * want, "{fs:?} {want}");
    }

    #[test]
    fn ruiz_is_the_tension_along_the_slip_times_the_shear_times_the_slip_amplitude() {
        // σ_T = σm + σa sin along the slip, the shear traction q cos, the slip δ sin: FDP
        // = (σm + σa) q δ, whichever in-plane direction the slip takes (here x, then y
        // with the tension in σyy: σxx is then not along the slip); no slip, no damage.
        let (sm, sa, q, d) = (20e6, 150e6, 80e6, 3e-6);
        let phases: Vec<f64> = (0..36).map(|k| 2.0 * PI * k as f64 / 36.0).collect();
        let along_x: Vec<Stress> =
            phases.iter().map(|p| [sm + sa * p.sin(), -5e8, 0.0, 0.0, q * p.cos(), 0.0]).collect();
        let slips_x: Vec<[f64; 2]> = phases.iter().map(|p| [d * p.sin(), 0.0]).collect();
        let want = (sm + sa) * q * d;
        assert!((ruiz(&along_x, &slips_x) - want).abs() < 1e-12 * want);
        let along_y: Vec<Stress> =
            phases.iter().map(|p| [9e8, sm + sa * p.sin(), 0.0, q * p.cos(), 0.0, 0.0]).collect();
        let slips_y: Vec<[f64; 2]> = slips_x.iter().map(|s| [0.0, s[0]]).collect();
        assert!((ruiz(&along_y, &slips_y) - want).abs() < 1e-12 * want);
        assert_eq!(ruiz(&along_x, &vec![[1e-6, 2e-6]; 36]), 0.0);
        // Never tensile along the slip: no damage.
        let compressed: Vec<Stress> =
            along_x.iter().map(|t| [-1e8, t[1], 0.0, 0.0, t[4], 0.0]).collect();
        assert_eq!(ruiz(&compressed, &slips_x), 0.0);
    }

    #[test]
    fn torsion_cycles_give_the_closed_forms() {
        // τxy = τa sin: on the plane of normal (cos φ, sin φ, 0), γa = τa cos 2φ / G and
        // σn,max = τa |sin 2φ|, FS the largest of γa (1 + k σn,max / σy) over φ
        // (multiples of 5 degrees); SWT on the 45-degree planes, σn = τ: τa (1 + ν) τa / E.
        let m = steel();
        let (ta, k, sy) = (150e6, 0.6, 350e6);
        let h = cycle(|p| [0.0, 0.0, 0.0, 0.0, 0.0, ta * p.sin()]);
        let planes = Planes::hemisphere(5.0).unwrap();
        let fs = fatemi_socie(&h, m, k, sy, &planes);
        let want = (0..=18)
            .map(|i| (5.0 * i as f64).to_radians())
            .map(|f| {
                ta * (2.0 * f).cos().abs() / m.shear_modulus()
                    * (1.0 + k * ta * (2.0 * f).sin().abs() / sy)
            })
            .fold(0.0, f64::max);
        assert!((fs.value - want).abs() < 1e-9 * want, "{fs:?} {want}");
        let swt = smith_watson_topper(&h, m, &planes);
        let want = ta * (1.0 + m.poisson) * ta / m.young;
        assert!((swt.value - want).abs() < 1e-9 * want, "{swt:?} {want}");
    }

    #[test]
    fn criteria_do_not_depend_on_the_axes_beyond_the_plane_step() {
        // Random non-proportional cycles, rotated by random rotations: the criteria's
        // values change by no more than the plane search's resolution allows. A plane
        // (or an in-plane direction) is off by up to half a step, 2.5 degrees, and a
        // maximised value moves at second order: 1 - cos²(2 x 2.5°) = 0.8 % (1 %
        // stated).
        let seed = 20261224u64;
        eprintln!("seed {seed}");
        let mut s = seed;
        let mut rand = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let (m, planes) = (steel(), Planes::hemisphere(5.0).unwrap());
        let mut worst = [0.0f64; 2];
        for _ in 0..20 {
            let amp: [f64; 6] = std::array::from_fn(|_| 2e8 * rand());
            let mean: [f64; 6] = std::array::from_fn(|_| 1e8 * rand());
            let lag: [f64; 6] = std::array::from_fn(|_| PI * rand());
            let h = cycle(|p| std::array::from_fn(|i| mean[i] + amp[i] * (p + lag[i]).sin()));
            // A rotation from a random unit quaternion.
            let q = {
                let v: [f64; 4] = std::array::from_fn(|_| rand());
                let l = v.iter().map(|x| x * x).sum::<f64>().sqrt();
                v.map(|x| x / l)
            };
            let [w, x, y, z] = q;
            let r = [
                [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
                [2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)],
                [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)],
            ];
            let rotate = |s: Stress| -> Stress {
                let t = [[s[0], s[5], s[4]], [s[5], s[1], s[3]], [s[4], s[3], s[2]]];
                let m = |i: usize, j: usize| {
                    (0..3)
                        .map(|a| (0..3).map(|b| r[i][a] * t[a][b] * r[j][b]).sum::<f64>())
                        .sum::<f64>()
                };
                [m(0, 0), m(1, 1), m(2, 2), m(1, 2), m(0, 2), m(0, 1)]
            };
            let g: Vec<Stress> = h.iter().map(|s| rotate(*s)).collect();
            let (a, b) = (
                smith_watson_topper(&h, m, &planes).value,
                smith_watson_topper(&g, m, &planes).value,
            );
            worst[0] = worst[0].max((a - b).abs() / a.max(b));
            assert!((a - b).abs() <= 0.01 * a.max(b), "SWT {a} {b}");
            let (a, b) = (
                fatemi_socie(&h, m, 0.6, 350e6, &planes).value,
                fatemi_socie(&g, m, 0.6, 350e6, &planes).value,
            );
            worst[1] = worst[1].max((a - b).abs() / a.max(b));
            assert!((a - b).abs() <= 0.01 * a.max(b), "FS {a} {b}");
        }
        eprintln!(
            "rotated cycles: SWT within {:.2} %, FS within {:.2} %",
            100.0 * worst[0],
            100.0 * worst[1]
        );
    }
}
