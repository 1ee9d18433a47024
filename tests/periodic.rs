//! The periodic half-space (`body.compliance = "periodic"`): the contact grid is one
//! period of a repeated surface. Checked against Westergaard's wavy surface (Johnson,
//! Contact Mechanics, Sect. 13.2): a sinusoidal height map h(x) = D cos(2 pi x / L), one
//! wave along x, pressed by a mean pressure p (force control: the mean has no
//! compliance on a periodic half-space). Full contact from p* = pi E* D / L on, with
//! p(x) = p + p* cos(2 pi x / L); below, contact over |x| < a with p = p* sin^2(pi a /
//! L) and p(x) = 2 p cos(pi x / L) sqrt(sin^2(pi a / L) - sin^2(pi x / L)) / sin^2(pi
//! a / L).
use fretting::fe::Material;
use fretting::halfspace::Choice;
use fretting::model::Model;
use fretting::roughness::HeightMap;
use fretting::state::Drive;
use fretting::stepping::{Load, Solver, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Profile};
use std::f64::consts::PI;
use std::sync::Arc;

const L: f64 = 1e-3;
const D: f64 = 1e-6;
const NX: usize = 64;
const NY: usize = 4;

fn wavy() -> (Model, f64) {
    let ly = L * NY as f64 / NX as f64;
    // Samples at the nodes x = k L / NX (and one period on), two rows covering y.
    let h: Vec<f64> = (0..2)
        .flat_map(|_| (0..=NX).map(|k| D * (2.0 * PI * k as f64 / NX as f64).cos()))
        .collect();
    let map = HeightMap::new([0.0, 0.0], [L / NX as f64, ly], [NX + 1, 2], h).unwrap();
    let profile = Profile::Rough { base: Box::new(Profile::Flat), map: Arc::new(map) };
    let surface = ContactSurface::periodic([[-0.0, L], [0.0, ly]], [NX, NY], profile).unwrap();
    let material = Material::new(210e9, 0.3).unwrap();
    let p_star = PI * material.contact_modulus() * D / L;
    (Model::half_space(surface, material, [false, false], Choice::Periodic), p_star)
}

fn press(m: &Model, mean: f64) -> Solver {
    let area: f64 = m.surface.weights.iter().sum();
    let mut s = m.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default()).unwrap();
    s.step_driven(
        1.0,
        Load::Patterns(&[]),
        [Drive::Force(mean * area), Drive::Position(0.0), Drive::Position(0.0)],
        None,
    )
    .unwrap();
    s
}

/// Full contact at 1.2 p*: the pressure is Westergaard's p + p* cos(2 pi x / L) at every
/// node to 1e-6 of p* (a single Fourier mode: the spectral operator is exact for it;
/// Newton's tolerance and the bilinear sampling of the height map at its own nodes
/// leave round-off).
#[test]
fn westergaard_full_contact() {
    let (m, p_star) = wavy();
    let mean = 1.2 * p_star;
    let s = press(&m, mean);
    let p = s.pressure();
    let worst = (0..m.surface.len())
        .map(|i| (p[i] - (mean + p_star * (2.0 * PI * m.surface.st[i][0] / L).cos())).abs())
        .fold(0.0, f64::max);
    eprintln!("Westergaard full contact at 1.2 p* (p* = {p_star:.4e} Pa): worst pressure deviation {:.2e} of p*", worst / p_star);
    assert!(worst <= 1e-6 * p_star);
}

/// Partial contact at p / p* = 0.1, 0.3, 0.5, 0.8: the contact half-width is
/// Westergaard's a = (L / pi) arcsin(sqrt(p / p*)) within one node spacing (the last
/// loaded node's cell straddles the edge), and inside |x| < 0.7 a the pressure is his
/// within 2 % of its peak (64 nodes a period: the contact spans 13 to 45 of them).
#[test]
fn westergaard_partial_contact() {
    let (m, p_star) = wavy();
    let h = L / NX as f64;
    for ratio in [0.1, 0.3, 0.5, 0.8] {
        let mean = ratio * p_star;
        let s = press(&m, mean);
        let p = s.pressure();
        let row: Vec<usize> = (0..m.surface.len()).filter(|&i| m.surface.st[i][1] == 0.0).collect();
        // x in (-L/2, L/2]: the period about the trough of the gap at x = 0.
        let x = |i: usize| {
            let v = m.surface.st[i][0];
            if v > 0.5 * L {
                v - L
            } else {
                v
            }
        };
        // The outermost node carrying pressure (above 1e-9 of the largest, the summary's
        // contact test): its cell straddles the contact edge, so it lies within one
        // spacing of a.
        let largest = row.iter().map(|&i| p[i]).fold(0.0, f64::max);
        let edge =
            row.iter().filter(|&&i| p[i] > 1e-9 * largest).map(|&i| x(i).abs()).fold(0.0, f64::max);
        let a = L / PI * ratio.sqrt().asin();
        let sa = (PI * a / L).sin().powi(2);
        let theory = |x: f64| {
            if x.abs() < a {
                2.0 * mean * (PI * x / L).cos() * (sa - (PI * x / L).sin().powi(2)).sqrt() / sa
            } else {
                0.0
            }
        };
        let peak = theory(0.0);
        let worst = row
            .iter()
            .filter(|&&i| x(i).abs() < 0.7 * a)
            .map(|&i| (p[i] - theory(x(i))).abs())
            .fold(0.0, f64::max);
        eprintln!("p/p* = {ratio}: outermost loaded node at {edge:.4e} m (Westergaard's a {a:.4e}, {:+.2} node spacings), pressure inside 0.7 a within {:.2} % of the peak {peak:.4e} Pa", (edge - a) / h, 100.0 * worst / peak);
        assert!((edge - a).abs() <= h);
        assert!(worst <= 0.02 * peak);
    }
}

/// What a periodic half-space cannot do is refused by name: friction (uniform shear has
/// no compliance either) and a prescribed indentation instead of the normal force.
#[test]
fn periodic_refusals() {
    let (m, _) = wavy();
    let e = m
        .solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default())
        .err()
        .expect("friction refused");
    assert_eq!(e.key(), Some("mu"), "{e}");
    let mut s = m.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default()).unwrap();
    let e = s
        .step_driven(
            1.0,
            Load::Patterns(&[]),
            [Drive::Position(1e-7), Drive::Position(0.0), Drive::Position(0.0)],
            None,
        )
        .unwrap_err();
    assert_eq!(e.key(), Some("drive"), "{e}");
}
