//! What a fretting engineer reads of a cyclic run (Vingsbo and Söderberg's fretting
//! map): per computed cycle the tangential force amplitude Q*, its ratio to mu P, the
//! displacement amplitude delta*, the energy dissipated and the smallest stick share,
//! hence the cycle's regime (partial slip: a stick zone all through the cycle; gross
//! slip: the whole contact slides); the run's regime (mixed when its cycles differ);
//! the scar the wear leaves; Hertz's contact for a sphere or a cylinder. Pure functions of the run's
//! history rows and final wear: the run writes and prints what they return.
use crate::output::column;

/// The history.csv columns a cycle is made of, in the order of `Row::from`.
pub const COLUMNS: [&str; 10] = [
    column::CYCLE,
    column::NORMAL_FORCE,
    column::TANGENTIAL_FORCE_T,
    "tangential_force_o_N",
    column::D_T,
    "d_o_m",
    "contact_area_m2",
    column::STICK_AREA,
    "dissipation_increment_J",
    column::MAX_PRESSURE,
];

/// A cycle slides as a whole when its contact has no stick node while the tangential
/// force is at least this share of mu P (all nodes on the cone, slipping one way).
pub const SLIDING: f64 = 0.95;

/// The fretting regime of one cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    /// A stick zone all through the cycle.
    PartialSlip,
    /// The whole contact slides at some instant of the cycle.
    GrossSlip,
    /// The foundation does not move tangentially: normal load cycles, no fretting.
    Normal,
}

impl Regime {
    pub fn name(self) -> &'static str {
        match self {
            Regime::PartialSlip => "partial slip",
            Regime::GrossSlip => "gross slip",
            Regime::Normal => "normal loading",
        }
    }
}

/// One computed cycle, of the modelled part (N, m, J).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle {
    pub cycle: usize,
    pub regime: Regime,
    /// The largest |Q| over the cycle, and the normal force P at that instant.
    pub q_star: f64,
    pub normal_force: f64,
    /// Q* / (mu P) at that instant (0 without normal force).
    pub q_ratio: f64,
    /// Half the range of the foundation's tangential position over the cycle.
    pub delta_star: f64,
    /// The friction work of the cycle.
    pub energy: f64,
    /// The smallest stick area / contact area over the cycle's increments in contact.
    pub stick_share: f64,
    pub max_pressure: f64,
}

/// The cycles (cycle > 0) of history rows of `COLUMNS`, in the order written; a cycle
/// is complete when the row of the next one follows (the last: when `last_complete`).
pub fn cycles(rows: &[Vec<f64>], mu: f64, last_complete: bool) -> Vec<Cycle> {
    let mut out = Vec::new();
    let mut start = 0;
    for k in 1..=rows.len() {
        let ends = k == rows.len() || rows[k][0] != rows[start][0];
        if !ends {
            continue;
        }
        let n = rows[start][0] as usize;
        if n > 0 && (k < rows.len() || last_complete) {
            out.push(cycle(n, &rows[start..k], mu));
        }
        start = k;
    }
    out
}

fn cycle(n: usize, rows: &[Vec<f64>], mu: f64) -> Cycle {
    let q = |r: &[f64]| r[2].hypot(r[3]);
    let peak = rows.iter().max_by(|a, b| q(a).total_cmp(&q(b))).expect("a cycle has rows");
    let range = |k: usize| {
        let (lo, hi) = rows
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| (lo.min(r[k]), hi.max(r[k])));
        hi - lo
    };
    let delta_star = 0.5 * range(4).hypot(range(5));
    let in_contact = rows.iter().filter(|r| r[6] > 0.0);
    let stick_share = in_contact.clone().map(|r| r[7] / r[6]).fold(1.0, f64::min);
    let slides = in_contact.clone().any(|r| r[7] == 0.0 && q(r) >= SLIDING * mu * r[1]);
    let regime = match (delta_star > 0.0, slides) {
        (false, _) => Regime::Normal,
        (true, true) => Regime::GrossSlip,
        (true, false) => Regime::PartialSlip,
    };
    let (q_star, normal_force) = (q(peak), peak[1]);
    Cycle {
        cycle: n,
        regime,
        q_star,
        normal_force,
        q_ratio: if mu * normal_force > 0.0 { q_star / (mu * normal_force) } else { 0.0 },
        delta_star,
        energy: rows.iter().map(|r| r[8]).sum(),
        stick_share,
        max_pressure: rows.iter().map(|r| r[9]).fold(0.0, f64::max),
    }
}

/// The run's regime in words: one regime in every computed cycle, or mixed.
pub fn run_regime(cycles: &[Cycle]) -> String {
    let count = |r: Regime| cycles.iter().filter(|c| c.regime == r).count();
    let (n, gross, partial) = (cycles.len(), count(Regime::GrossSlip), count(Regime::PartialSlip));
    let share = cycles.iter().map(|c| c.stick_share).fold(1.0, f64::min);
    if gross == n {
        format!(
            "gross slip in all {n} computed cycles (the whole contact slides at the stroke's ends)"
        )
    } else if partial == n {
        format!("partial slip in all {n} computed cycles (a stick zone throughout; its smallest share of the contact area {:.0} %)", 100.0 * share)
    } else if gross + partial == 0 {
        format!("none: the {n} computed cycles load normally, without tangential motion")
    } else {
        let first = |r: Regime| cycles.iter().find(|c| c.regime == r).map_or(0, |c| c.cycle);
        format!(
            "mixed: gross slip in {gross} and partial slip in {partial} of {n} computed cycles (gross slip first in cycle {}, partial slip first in cycle {})",
            first(Regime::GrossSlip),
            first(Regime::PartialSlip)
        )
    }
}

/// The scar's extent along x and y and its depth (m) for the full body: the nodes whose
/// wear gap exceeds `SCAR_SHARE` of the largest, mirrored about the symmetry planes
/// `mirror` (axis, position). None without wear.
pub fn scar(xyz: &[[f64; 3]], wear: &[f64], mirror: &[(usize, f64)]) -> Option<[f64; 3]> {
    let depth = wear.iter().copied().fold(0.0, f64::max);
    if !(depth > 0.0) {
        return None;
    }
    let worn: Vec<&[f64; 3]> =
        xyz.iter().zip(wear).filter(|(_, w)| **w > SCAR_SHARE * depth).map(|(x, _)| x).collect();
    let along = |a: usize| extent(worn.iter().copied(), a, mirror);
    Some([along(0), along(1), depth])
}

/// The extent (m) of `points` along the global axis `a`, mirrored about that axis's
/// symmetry plane among `mirror` (axis, position) when it has one: the full body's.
pub fn extent<'a>(
    points: impl Iterator<Item = &'a [f64; 3]>,
    a: usize,
    mirror: &[(usize, f64)],
) -> f64 {
    let (lo, hi) =
        points.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x[a]), hi.max(x[a])));
    match mirror.iter().find(|(axis, _)| *axis == a) {
        Some((_, x0)) => 2.0 * (hi - x0).abs().max((lo - x0).abs()),
        None => hi - lo,
    }
}

/// The smooth curved profiles Hertz's theory covers (`analytic`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Curvature {
    /// A sphere or a paraboloid of radius R.
    Sphere { radius: f64 },
    /// A cylinder of radius R and length L: the line contact under P / L per unit
    /// length (its sharp ends carry more, its middle less).
    Cylinder { radius: f64, length: f64 },
}

impl Curvature {
    /// Hertz's unworn contact under the full body's normal force `p` against the
    /// contact modulus `e_star`: the contact radius (half-width for a cylinder) and p0.
    pub fn loaded(&self, e_star: f64, p: f64) -> (f64, f64) {
        use crate::analytic::{Hertz, HertzLine};
        match *self {
            Curvature::Sphere { radius } => {
                let h = Hertz::loaded(e_star, radius, p);
                (h.radius, h.max_pressure)
            }
            Curvature::Cylinder { radius, length } => {
                let h = HertzLine::loaded(e_star, radius, p / length);
                (h.half_width, h.max_pressure)
            }
        }
    }
}

/// The scene's curved profile and the contact modulus E* of its bodies: what Hertz's
/// contact needs; None for other profiles.
pub fn hertzian(scene: &crate::scene::Scene) -> Option<(Curvature, f64)> {
    let p = &scene.file.contact.profile;
    let curvature = match (p.kind.as_str(), p.radius, p.c, p.length) {
        ("sphere", Some(radius), _, _) => Curvature::Sphere { radius },
        ("paraboloid", _, Some(c), _) if c > 0.0 => Curvature::Sphere { radius: 0.5 / c },
        ("cylinder", Some(radius), _, Some(length)) => Curvature::Cylinder { radius, length },
        _ => return None,
    };
    let b = &scene.file.body;
    let counter = scene.model.counter.map(|m| (m.young, m.poisson));
    Some((curvature, contact_modulus(b.young, b.poisson, counter)))
}

/// A node belongs to the scar when its wear gap exceeds this share of the largest.
pub const SCAR_SHARE: f64 = 0.01;

/// The contact modulus E* of the body (`young`, `poisson`) against a rigid counter-body
/// (None) or an elastic one: `1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2`.
pub fn contact_modulus(young: f64, poisson: f64, counter: Option<(f64, f64)>) -> f64 {
    let c = |e: f64, nu: f64| (1.0 - nu * nu) / e;
    1.0 / (c(young, poisson) + counter.map_or(0.0, |(e, nu)| c(e, nu)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row of `COLUMNS`: cycle, P, Q_t, Q_o, d_t, d_o, contact and stick area,
    /// dissipation, largest pressure.
    fn row(cycle: f64, p: f64, q: f64, d: f64, contact: f64, stick: f64, work: f64) -> Vec<f64> {
        vec![cycle, p, q, 0.0, d, 0.0, contact, stick, work, 1e8]
    }

    /// Two cycles of a stroke of +-10 um under P = 10 N, mu = 0.5: the first slides as
    /// a whole at its ends (no stick node, Q = mu P), the second keeps a stick zone;
    /// an unfinished third is left out. The amplitudes, ratio and energy are the rows'.
    #[test]
    fn cycles_and_their_regimes() {
        let rows = vec![
            row(0.0, 10.0, 0.0, 0.0, 1.0, 1.0, 0.0),
            row(1.0, 10.0, 5.0, 1e-5, 1.0, 0.0, 1e-4),
            row(1.0, 10.0, -5.0, -1e-5, 1.0, 0.0, 2e-4),
            row(2.0, 10.0, 3.0, 1e-5, 1.0, 0.4, 1e-5),
            row(2.0, 10.0, -3.0, -1e-5, 1.0, 0.3, 1e-5),
            row(3.0, 10.0, 3.0, 1e-5, 1.0, 0.3, 1e-5),
        ];
        let c = cycles(&rows, 0.5, false);
        assert_eq!(c.len(), 2);
        assert_eq!((c[0].cycle, c[0].regime), (1, Regime::GrossSlip));
        assert_eq!((c[1].cycle, c[1].regime), (2, Regime::PartialSlip));
        assert_eq!((c[0].q_star, c[0].q_ratio, c[0].delta_star), (5.0, 1.0, 1e-5));
        assert!((c[0].energy - 3e-4).abs() < 1e-18 && (c[1].stick_share - 0.3).abs() < 1e-15);
        assert_eq!(cycles(&rows, 0.5, true).len(), 3);
        let mixed = run_regime(&c);
        assert!(mixed.starts_with("mixed: gross slip in 1 and partial slip in 1 of 2"), "{mixed}");
        assert!(run_regime(&c[..1]).starts_with("gross slip in all 1"));
        assert!(run_regime(&c[1..]).starts_with("partial slip in all 1"));
    }

    /// Without tangential motion there is no fretting regime.
    #[test]
    fn normal_cycles_have_no_regime() {
        let rows =
            vec![row(1.0, 10.0, 1.0, 0.0, 1.0, 0.0, 0.0), row(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)];
        let c = cycles(&rows, 0.3, true);
        assert_eq!(c[0].regime, Regime::Normal);
        assert!(run_regime(&c).starts_with("none"));
    }

    /// The scar of a half model about y = 0 is mirrored across it; nodes below 1 % of
    /// the deepest are not part of it.
    #[test]
    fn scar_extent_mirrors_the_symmetry_plane() {
        let xyz = [[-1.0, 0.0, 0.0], [1.0, 0.5, 0.0], [3.0, 2.0, 0.0]];
        let wear = [1e-6, 2e-6, 1e-9];
        assert_eq!(scar(&xyz, &wear, &[(1, 0.0)]), Some([2.0, 1.0, 2e-6]));
        assert_eq!(scar(&xyz, &[0.0; 3], &[]), None);
    }

    /// E* of identical bodies is half that against a rigid one; Hertz's p0 for the
    /// ball-on-flat scene's 20 mm steel ball on aluminium under 50 N (692 MPa).
    #[test]
    fn contact_modulus_and_hertz() {
        use crate::analytic::Hertz;
        let rigid = contact_modulus(210e9, 0.3, None);
        assert!((contact_modulus(210e9, 0.3, Some((210e9, 0.3))) - 0.5 * rigid).abs() < 1e-3);
        let e = contact_modulus(70e9, 0.33, Some((210e9, 0.3)));
        let h = Hertz::loaded(e, 0.01, 50.0);
        assert!((e / 58.6e9 - 1.0).abs() < 2e-3 && (h.max_pressure / 692e6 - 1.0).abs() < 2e-3);
    }
}
