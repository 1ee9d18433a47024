//! Two elastic bodies: the counter-body an elastic half-space instead of the rigid
//! foundation (`Model::counter`). The compliances add (Hertz with E* of both bodies);
//! the normal-tangential coupling is the difference of the bodies' and vanishes for
//! identical materials (Dundurs' beta = 0); for dissimilar ones the frictionless
//! relative slip is the difference of the two bodies' Hertz surface displacements
//! (Johnson eq. 3.41a), and with friction the stick zone is self-similar (Spence).
mod common;
use common::{contact_radius, hertz};
use fretting::fe::Material;
use fretting::halfspace::{Choice, Constants};
use fretting::model::Model;
use fretting::state::{Drive, Foundation};
use fretting::stepping::{Load, Solver, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Profile};

const R: f64 = 100.0;
const DEPTH: f64 = 7e-5;

fn steel() -> Material {
    Material::new(210e9, 0.3).unwrap()
}
fn aluminium() -> Material {
    Material::new(70e9, 0.33).unwrap()
}

fn model(
    region: [[f64; 2]; 2],
    elements: [usize; 2],
    symmetry: [bool; 2],
    body: Material,
    counter: Option<Material>,
    choice: Choice,
) -> Model {
    let surface =
        ContactSurface::half_space(region, elements, Profile::Paraboloid { c: 0.5 / R }, symmetry)
            .unwrap();
    let mut m = Model::half_space(surface, body, symmetry, choice);
    m.counter = counter;
    m
}

/// 1 / E* = (1 - nu1^2) / E1 + (1 - nu2^2) / E2.
fn combined_modulus(a: Material, b: Material) -> f64 {
    1.0 / (1.0 / a.contact_modulus() + 1.0 / b.contact_modulus())
}

fn indent(m: &Model, mu: f64, steps: usize) -> Solver {
    let mut s = m.solver(Tribology { mu, wear: 0.0 }, SolverOptions::default()).unwrap();
    for k in 1..=steps {
        s.step(
            1.0,
            Load::Patterns(&[]),
            Foundation { d_n: DEPTH * k as f64 / steps as f64, ..Default::default() },
        )
        .unwrap();
    }
    s
}

/// Steel on aluminium, frictionless, under Hertz's force for 0.07 mm with the combined
/// E* (quarter, 24 x 24, h = 5 mm, a = 84 mm): the approach is 0.07 mm within 1 % and
/// the contact radius sqrt(R d) within 1 % (the grid's force error at this spacing is
/// 0.8 %, tests/halfspace.rs; approach and radius go as its 2/3 and 1/3).
#[test]
fn hertz_between_steel_and_aluminium_under_a_prescribed_force() {
    let m = model(
        [[0.0, 0.12], [0.0, 0.12]],
        [24, 24],
        [true, true],
        steel(),
        Some(aluminium()),
        Choice::Dense,
    );
    let e_star = combined_modulus(steel(), aluminium());
    let (p, a, _) = hertz(e_star, R, DEPTH);
    let mut s = m.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default()).unwrap();
    for k in 1..=4 {
        s.step_driven(
            1.0,
            Load::Patterns(&[]),
            [Drive::Force(p / 4.0 * k as f64 / 4.0), Drive::Position(0.0), Drive::Position(0.0)],
            None,
        )
        .unwrap();
    }
    let approach = s.state().foundation.d_n;
    let radius = contact_radius(&s, &m.surface);
    eprintln!("steel on aluminium, E* = {e_star:.4e} Pa, P = {p:.4e} N: approach {approach:.5e} m ({:+.2} %), radius {radius:.5} m ({:+.2} %)", 100.0 * (approach / DEPTH - 1.0), 100.0 * (radius / a - 1.0));
    assert!((approach / DEPTH - 1.0).abs() < 0.01);
    assert!((radius / a - 1.0).abs() < 0.01);
}

/// Identical materials (beta = 0): no normal-tangential coupling, so indenting with
/// friction builds no tangential traction at all (every P_t, P_o is 0 to 1e-12 of the
/// largest P_n), while a single steel body (nu = 0.3) against the rigid foundation
/// builds tractions above 1e-3 of it. Frictionless, the pair's normal compliance is
/// twice the single body's (E* / 2), so it carries half the force at the same
/// indentation, to 1e-8 (Newton's tolerance is 1e-10 of the forces).
#[test]
fn identical_materials_decouple() {
    let region = [[-0.12, 0.12], [0.0, 0.12]];
    let two = indent(
        &model(region, [24, 12], [false, true], steel(), Some(steel()), Choice::Dense),
        0.6,
        4,
    );
    let one = indent(&model(region, [24, 12], [false, true], steel(), None, Choice::Dense), 0.6, 4);
    let largest = |s: &Solver, c: usize| {
        s.state().p.iter().skip(c).step_by(3).fold(0.0f64, |a, b| a.max(b.abs()))
    };
    let (pn2, pt2) = (largest(&two, 0), largest(&two, 1).max(largest(&two, 2)));
    let (pn1, pt1) = (largest(&one, 0), largest(&one, 1).max(largest(&one, 2)));
    eprintln!("largest tangential over normal nodal force: two steel bodies {:.2e}, one against rigid {:.2e}", pt2 / pn2, pt1 / pn1);
    assert!(pt2 <= 1e-12 * pn2);
    assert!(pt1 >= 1e-3 * pn1);
    assert_eq!(Constants::of(steel()).with_counter(steel()).beta(), 0.0);
    // Hertz: the pair carries the force of E*/2 = half the single body's (frictionless).
    let f = |s: &Solver| s.summary().force[0];
    let two0 = indent(
        &model(region, [24, 12], [false, true], steel(), Some(steel()), Choice::Dense),
        0.0,
        1,
    );
    let one0 =
        indent(&model(region, [24, 12], [false, true], steel(), None, Choice::Dense), 0.0, 1);
    let ratio = f(&two0) / f(&one0);
    eprintln!("force of two steel bodies over one against rigid: {ratio:.6} (Hertz: 0.5 at equal contact radius)");
    assert!((ratio - 0.5).abs() <= 1e-8, "{ratio}");
}

/// Steel on aluminium (beta = -0.117), frictionless: the relative tangential
/// displacement of the surfaces under the Hertz pressure is the difference of the two
/// bodies' radial displacements, u_r = -(1 - 2 nu) / (6 G) (a^2 / r) p0 [1 - (1 - r^2 /
/// a^2)^(3/2)] each (Johnson eq. 3.41a), so body 1 relative to body 2 moves
/// -(a^2 p0 / 6 r) [1 - (1 - r^2/a^2)^(3/2)] ((1 - 2 nu1) / G1 - (1 - 2 nu2) / G2):
/// outward here (the aluminium's surface is drawn in further). Along the symmetry line,
/// within 0.9 a, the model's relative displacement matches it within 3 % of its
/// largest value (the discrete pressure deviates from Hertz's by about 1 % and more
/// near the edge; measured in the output).
#[test]
fn dissimilar_frictionless_relative_slip_is_the_difference_of_hertz_displacements() {
    let (b1, b2) = (steel(), aluminium());
    let k = Constants::of(b1).with_counter(b2);
    let beta = k.beta();
    let beta_johnson = 0.5
        * ((1.0 - 2.0 * b1.poisson) / b1.shear_modulus()
            - (1.0 - 2.0 * b2.poisson) / b2.shear_modulus())
        / ((1.0 - b1.poisson) / b1.shear_modulus() + (1.0 - b2.poisson) / b2.shear_modulus());
    eprintln!("Dundurs beta steel/aluminium: {beta:.4} (Johnson's formula {beta_johnson:.4})");
    assert!((beta - beta_johnson).abs() <= 1e-14);
    let m = model([[0.0, 0.12], [0.0, 0.12]], [48, 48], [true, true], b1, Some(b2), Choice::Dense);
    let s = indent(&m, 0.0, 1);
    let e_star = combined_modulus(b1, b2);
    let (_, a, p0) = hertz(e_star, R, DEPTH);
    let mismatch = (1.0 - 2.0 * b1.poisson) / b1.shear_modulus()
        - (1.0 - 2.0 * b2.poisson) / b2.shear_modulus();
    let theory =
        |r: f64| -(a * a * p0 / (6.0 * r)) * (1.0 - (1.0 - (r / a).powi(2)).powf(1.5)) * mismatch;
    let line: Vec<usize> = (0..m.surface.len())
        .filter(|&i| {
            m.surface.st[i][1] == 0.0 && m.surface.st[i][0] > 0.0 && m.surface.st[i][0] < 0.9 * a
        })
        .collect();
    let scale = line.iter().map(|&i| theory(m.surface.st[i][0]).abs()).fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for &i in &line {
        let r = m.surface.st[i][0];
        let u = s.state().u[3 * i + 1];
        worst = worst.max((u - theory(r)).abs() / scale);
    }
    eprintln!("relative tangential displacement along t = 0 (r < 0.9 a, {} nodes): worst deviation {:.2} % of the largest {scale:.3e} m", line.len(), 100.0 * worst);
    assert!(worst < 0.03);
    assert!(theory(0.5 * a) > 0.0, "steel relative to aluminium moves outward");
}

/// Steel on aluminium with friction mu = 0.1: the coupling makes the surfaces want to
/// slip (outward, see above) and friction holds a central stick zone whose radius grows
/// in proportion to the contact radius (Spence's self-similarity for Hertz loading):
/// c / a is the same at half and at full indentation within one node spacing; in the
/// slip annulus the body slips outward, as without friction, and the friction on it
/// points inward (the force it exerts, P_t, outward).
#[test]
fn dissimilar_frictional_indentation_has_a_self_similar_stick_zone() {
    use fretting::laws::Status;
    let h = 0.12 / 48.0;
    let m = model(
        [[0.0, 0.12], [0.0, 0.12]],
        [48, 48],
        [true, true],
        steel(),
        Some(aluminium()),
        Choice::Dense,
    );
    let mut s = m.solver(Tribology { mu: 0.1, wear: 0.0 }, SolverOptions::default()).unwrap();
    let line: Vec<usize> = (0..m.surface.len()).filter(|&i| m.surface.st[i][1] == 0.0).collect();
    let mut ratios = vec![];
    for k in 1..=8 {
        s.step(
            1.0,
            Load::Patterns(&[]),
            Foundation { d_n: DEPTH * k as f64 / 8.0, ..Default::default() },
        )
        .unwrap();
        if k == 4 || k == 8 {
            let a = contact_radius(&s, &m.surface);
            let stick = line
                .iter()
                .rposition(|&i| s.state().status[i] == Status::Stick)
                .expect("a stick zone");
            let c = m.surface.st[line[stick]][0] + 0.5 * h;
            let slip: Vec<usize> =
                line.iter().copied().filter(|&i| s.state().status[i] == Status::Slip).collect();
            assert!(!slip.is_empty(), "a slip annulus");
            for &i in &slip {
                // P is the force the body exerts on the counter-body: along the body's
                // slip (outward), so the friction on the body points inward.
                assert!(
                    s.state().p[3 * i + 1] > 0.0,
                    "the body's friction force at x = {} points outward",
                    m.surface.st[i][0]
                );
            }
            eprintln!(
                "indentation {:.3e} m: a = {a:.4} m, c = {c:.4} m, c/a = {:.3}",
                DEPTH * k as f64 / 8.0,
                c / a
            );
            ratios.push((c / a, h / a));
        }
    }
    assert!((ratios[0].0 - ratios[1].0).abs() <= ratios[0].1, "{ratios:?}");
}

/// The FFT operator (uniform grid) and the dense W hold the same two-body kernel: the
/// frictional indentation of steel on aluminium gives the same forces to 1e-8.
#[test]
fn fft_and_dense_agree_for_two_bodies() {
    let region = [[0.0, 0.12], [0.0, 0.12]];
    let dense = indent(
        &model(region, [16, 16], [true, true], steel(), Some(aluminium()), Choice::Dense),
        0.1,
        2,
    );
    let fft = indent(
        &model(region, [16, 16], [true, true], steel(), Some(aluminium()), Choice::Fft),
        0.1,
        2,
    );
    let pmax = dense.state().p.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let dp =
        dense.state().p.iter().zip(&fft.state().p).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(dp <= 1e-8 * pmax, "dense and FFT differ by {dp:e} of {pmax:e}");
}

/// An FE body against an elastic half-space counter-body: the paper's punch 1 (steel
/// block, R = 100 m, the 10 x 10 patch mesh) on a steel counter-body. Its W is the
/// condensed body's plus the counter-body's half-space W on the same nodes (to
/// round-off), and indented 0.07 mm frictionless it carries Hertz's force for the pair
/// (E* / 2) within 6 % (the FE body alone is 8 % stiffer than Hertz's half-space on
/// this mesh, docs/measurements.md; the pair halves that error's share) and less than the body alone.
#[test]
fn fe_body_against_an_elastic_counter_body() {
    use fretting::mesh::PunchMesh;
    let profile = Profile::Paraboloid { c: 0.5 / R };
    let alone = Model::punch(profile.clone(), PunchMesh::PAPER).unwrap();
    let mut pair = alone.clone();
    pair.counter = Some(steel());
    let (w1, w2) = (alone.condense().unwrap(), pair.condense().unwrap());
    let hs = fretting::halfspace::HalfSpace::new(
        &alone.surface,
        Constants::of(steel()),
        [true, true],
        Choice::Dense,
    )
    .unwrap();
    let fretting::halfspace::Storage::Dense(wh) = &hs.storage else { unreachable!() };
    let (a, b) = (w1.w().dense().unwrap(), w2.w().dense().unwrap());
    let scale = (0..a.nrows()).map(|i| a[(i, i)].abs()).fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for i in 0..a.nrows() {
        for j in 0..a.ncols() {
            let expect =
                if w1.free()[i] && w1.free()[j] { a[(i, j)] + wh[(i, j)] } else { a[(i, j)] };
            worst = worst.max((b[(i, j)] - expect).abs());
        }
    }
    assert!(worst <= 1e-14 * scale, "W of the pair differs from the sum by {worst:e}");
    let f = |m: &Model| indent(m, 0.0, 1).summary().force[0] * 4.0;
    let (p_alone, p_pair) = (f(&alone), f(&pair));
    let (p_hertz, _, _) = hertz(steel().contact_modulus() / 2.0, R, DEPTH);
    eprintln!("FE punch on a steel counter-body: P = {p_pair:.4e} N (Hertz for the pair {p_hertz:.4e}, {:+.2} %; the body alone on a rigid one {p_alone:.4e})", 100.0 * (p_pair / p_hertz - 1.0));
    assert!((p_pair / p_hertz - 1.0).abs() < 0.06);
    assert!(p_pair < p_alone);
}

/// The frictional coupling against an independent closed form: a flat-ended circular
/// punch bonded to the half-space (no slip anywhere: mu = 10, far above what the
/// coupling asks) needs more force for the same indentation than a frictionless one,
/// by Mossakovskii's factor (1 - nu) ln(3 - 4 nu) / (1 - 2 nu) for a rigid punch
/// (Borodich and Keer 2004: the no-slip over the frictionless stiffness, for any
/// axisymmetric punch), which in Dundurs' beta is artanh(beta) / beta: ln 3 = 1.0986
/// for nu = 0 (beta = 0.5), 1.0286 for nu = 0.3, 1 for nu = 0.5 (beta = 0). Two elastic
/// bodies enter through beta alone: a nu = 0 body against a counter-body of the same
/// G and nu = 0.5 has beta = 1/3, factor 1.0397. On a 32 x 32 quarter grid (24 nodes
/// across the punch's radius) the ratio's excess over 1 is the closed form's within
/// 5 % (measured -1.4 % to -2.1 %: the discrete punch edge, where the bonded tractions
/// oscillate, carries the error of both runs).
#[test]
fn bonded_flat_punch_stiffens_by_mossakovskii_factor() {
    let radius = 0.1;
    let g = 80e9;
    let mat = |nu: f64| Material::new(2.0 * g * (1.0 + nu), nu).unwrap();
    for (body, counter) in
        [(mat(0.0), None), (mat(0.3), None), (mat(0.5), None), (mat(0.0), Some(mat(0.5)))]
    {
        let surface = ContactSurface::half_space(
            [[0.0, 0.4 / 3.0], [0.0, 0.4 / 3.0]],
            [32, 32],
            Profile::FlatPunch { radius },
            [true, true],
        )
        .unwrap();
        let mut m = Model::half_space(surface, body, [true, true], Choice::Dense);
        m.counter = counter;
        let force = |mu: f64| {
            let mut s = m.solver(Tribology { mu, wear: 0.0 }, SolverOptions::default()).unwrap();
            s.step(1.0, Load::Patterns(&[]), Foundation { d_n: 1e-6, ..Default::default() })
                .unwrap();
            s.summary().force[0]
        };
        let ratio = force(10.0) / force(0.0);
        let k = Constants::of(body);
        let beta = counter.map_or(k, |c| k.with_counter(c)).beta();
        let theory = if beta == 0.0 { 1.0 } else { beta.atanh() / beta };
        eprintln!("bonded over frictionless flat punch, nu = {}{}: beta = {beta:.4}, {ratio:.5} (Mossakovskii {theory:.5})", body.poisson, counter.map_or(String::new(), |c| format!(" on nu = {}", c.poisson)));
        if beta == 0.0 {
            assert!((ratio - 1.0).abs() <= 1e-9, "{ratio}");
        } else {
            assert!(((ratio - 1.0) / (theory - 1.0) - 1.0).abs() <= 0.05, "{ratio} vs {theory}");
        }
    }
}
