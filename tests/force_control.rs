//! Force-controlled foundation directions (`Drive::Force`): the resultant contact force
//! is prescribed, the foundation's position solved with the contact. Checked against
//! the displacement-controlled solution of the same problem (the same state to Newton's
//! tolerance) and against Hertz and Cattaneo-Mindlin under prescribed loads.
mod common;
use common::{hertz, stick_radius};
use fretting::analytic::{CattaneoMindlin, Hertz};
use fretting::fe::Material;
use fretting::halfspace::Choice;
use fretting::model::Model;
use fretting::state::{Drive, Foundation};
use fretting::stepping::{Load, Solver, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Profile};

const R: f64 = 100.0;
const DEPTH: f64 = 7e-5;

fn half_space(region: [[f64; 2]; 2], elements: [usize; 2], symmetry: [bool; 2], nu: f64) -> Model {
    let surface =
        ContactSurface::half_space(region, elements, Profile::Paraboloid { c: 0.5 / R }, symmetry)
            .unwrap();
    Model::half_space(surface, Material::new(210e9, nu).unwrap(), symmetry, Choice::Dense)
}

fn step(s: &mut Solver, drive: [Drive; 3]) {
    s.step_driven(1.0, Load::Patterns(&[]), drive, None)
        .unwrap_or_else(|e| panic!("{drive:?}: {e}"));
}

/// Frictionless: `m` indented DEPTH by position, and driven in 4 increments by the
/// normal force that gives; (by position, by force, that force).
fn indented_both_ways(m: &Model) -> (Solver, Solver, f64) {
    let tribology = Tribology { mu: 0.0, wear: 0.0 };
    let mut by_position = m.solver(tribology, SolverOptions::default()).unwrap();
    by_position
        .step(1.0, Load::Patterns(&[]), Foundation { d_n: DEPTH, ..Default::default() })
        .unwrap();
    let f = by_position.summary().force[0];
    let mut by_force = m.solver(tribology, SolverOptions::default()).unwrap();
    for k in 1..=4 {
        step(
            &mut by_force,
            [Drive::Force(f * k as f64 / 4.0), Drive::Position(0.0), Drive::Position(0.0)],
        );
    }
    (by_position, by_force, f)
}

/// Hertz under a prescribed normal force on the quarter half-space (24 x 24, h = 5 mm,
/// a = 84 mm), frictionless: the force-controlled run reaches the indentation of the
/// displacement-controlled one to 1e-9 (its forces to 1e-9 of the largest), and the
/// approach under Hertz's force for 0.07 mm is 0.07 mm within 1 % (the grid's force
/// error at this spacing is 0.8 %, tests/halfspace.rs; the approach goes as its 2/3).
#[test]
fn hertz_under_a_prescribed_normal_force() {
    let m = half_space([[0.0, 0.12], [0.0, 0.12]], [24, 24], [true, true], 0.3);
    let tribology = Tribology { mu: 0.0, wear: 0.0 };
    let (by_position, by_force, f) = indented_both_ways(&m);
    let d = by_force.state().foundation.d_n;
    assert!((d - DEPTH).abs() <= 1e-9 * DEPTH, "indentation {d} under the force of {DEPTH}");
    assert!((by_force.summary().force[0] - f).abs() <= 1e-9 * f);
    let pmax = by_position.state().p.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let dp = by_force
        .state()
        .p
        .iter()
        .zip(&by_position.state().p)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(dp <= 1e-9 * pmax, "forces differ by {dp:e} of {pmax:e}");
    // Hertz's load for the indentation DEPTH, on the quarter.
    let (p_hertz, _, _) = hertz(m.body.material().contact_modulus(), R, DEPTH);
    let mut s = m.solver(tribology, SolverOptions::default()).unwrap();
    step(&mut s, [Drive::Force(p_hertz / 4.0), Drive::Position(0.0), Drive::Position(0.0)]);
    let approach = s.state().foundation.d_n;
    eprintln!(
        "Hertz under P = {p_hertz:.4e} N: approach {approach:.5e} m (Hertz {DEPTH:e}, {:+.2} %)",
        100.0 * (approach / DEPTH - 1.0)
    );
    assert!((approach / DEPTH - 1.0).abs() < 0.01);
}

/// Cattaneo-Mindlin under a prescribed tangential force (nu = 0.5, no coupling; the half
/// model about y = 0, 24 x 12, h = 10 mm), the normal force held: Q ramps to 0.8 mu P.
/// Driven by displacement along the solved positions, the forces are the prescribed
/// ones to 1e-8; the stick radius is within one node spacing of (1 - Q/(mu P))^(1/3) a
/// and the tangential displacement within 1 % of Cattaneo-Mindlin's.
#[test]
fn cattaneo_mindlin_under_a_prescribed_tangential_force() {
    let m = half_space([[-0.12, 0.12], [0.0, 0.12]], [24, 12], [false, true], 0.5);
    let mu = 0.3;
    let tribology = Tribology { mu, wear: 0.0 };
    let mut s = m.solver(tribology, SolverOptions::default()).unwrap();
    let (p_full, _, _) = hertz(m.body.material().contact_modulus(), R, DEPTH);
    let p = p_full / 2.0;
    step(&mut s, [Drive::Force(p), Drive::Position(0.0), Drive::Position(0.0)]);
    let a = Hertz::loaded(m.body.material().contact_modulus(), R, p_full).radius;
    let mat = m.body.material();
    let cm = CattaneoMindlin {
        mu,
        force: p_full,
        radius: a,
        shear_modulus: mat.shear_modulus(),
        poisson: mat.poisson,
    };
    let mut worst_c: f64 = 0.0;
    let mut path = vec![];
    for k in 1..=8 {
        let q = 0.8 * mu * p * k as f64 / 8.0;
        step(&mut s, [Drive::Force(p), Drive::Force(q), Drive::Position(0.0)]);
        let ratio = q / (mu * p);
        let c = stick_radius(&s, &m.surface);
        let c_theory = a * CattaneoMindlin::stick_ratio(ratio);
        let d = s.state().foundation.d_t;
        path.push(d);
        eprintln!(
            "Q/muP = {ratio:.3}: d_t = {d:.4e} m (theory {:.4e}), c/a = {:.3} (theory {:.3})",
            cm.displacement(ratio),
            c / a,
            c_theory / a
        );
        worst_c = worst_c.max((c - c_theory).abs() / 0.01);
        assert!(
            (d / cm.displacement(ratio) - 1.0).abs() < 0.01,
            "d_t {d} vs {}",
            cm.displacement(ratio)
        );
        // The rig's force along +t moves the foundation along +t; the contact pulls back.
        assert!(
            (s.summary().force[1] + q).abs() <= 1e-9 * p,
            "sum P_t = {} for Q = {q}",
            s.summary().force[1]
        );
        assert!(d > 0.0);
    }
    assert!(worst_c <= 1.0, "stick radius off by {worst_c} node spacings");
    // The solved positions, driven as displacements along the same path, give the forces.
    let d_n = s.state().foundation.d_n;
    let mut by_position = m.solver(tribology, SolverOptions::default()).unwrap();
    by_position.step(1.0, Load::Patterns(&[]), Foundation { d_n, d_t: 0.0, d_o: 0.0 }).unwrap();
    for d_t in path {
        by_position.step(1.0, Load::Patterns(&[]), Foundation { d_n, d_t, d_o: 0.0 }).unwrap();
    }
    let sum = by_position.summary();
    eprintln!("displacement-driven along the solved path: P {:.6e} (prescribed {p:.6e}), Q {:.6e} (prescribed {:.6e})", sum.force[0], -sum.force[1], 0.8 * mu * p);
    assert!(
        (sum.force[0] - p).abs() <= 1e-8 * p && (sum.force[1] + 0.8 * mu * p).abs() <= 1e-8 * p
    );
    // Gross sliding: more than mu P cannot be carried; the increment fails, the state stays.
    let before = s.state().clone();
    let e = s
        .step_driven(
            1.0,
            Load::Patterns(&[]),
            [Drive::Force(p), Drive::Force(1.2 * mu * p), Drive::Position(0.0)],
            None,
        )
        .unwrap_err();
    assert!(e.failure().is_some(), "{e}");
    assert_eq!(s.state(), &before);
}

/// Force control on the FFT operator (Newton-Krylov: the balance rows border the GMRES
/// system, preconditioned by its block LU with the node-block inverse; the bonded start
/// solved matrix-free). Normal: a 64 x 64 quarter grid (4225 nodes, above the dense
/// limit), the force that 0.07 mm gives by position brings the foundation to 0.07 mm
/// within 1e-7 (inexact Krylov directions; Newton's bound, 1e-10 of the forces, holds
/// the residual) with the same forces to 1e-7 of the largest. Tangential: on a 32 x 16
/// half grid (nu = 0.5) P and Q = 0.6 mu P prescribed give the dense W's positions on
/// the same grid within 1e-7.
#[test]
fn force_control_on_the_fft_operator() {
    let surface = ContactSurface::half_space(
        [[0.0, 0.12], [0.0, 0.12]],
        [64, 64],
        Profile::Paraboloid { c: 0.5 / R },
        [true, true],
    )
    .unwrap();
    let m =
        Model::half_space(surface, Material::new(210e9, 0.3).unwrap(), [true, true], Choice::Fft);
    let (by_position, by_force, _) = indented_both_ways(&m);
    let d = by_force.state().foundation.d_n;
    let pmax = by_position.state().p.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let dp = by_force
        .state()
        .p
        .iter()
        .zip(&by_position.state().p)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!("FFT, 64 x 64: indentation {d:.9e} under the force of {DEPTH:e} ({:+.2e}), forces within {:.1e} of the largest; Krylov iterations {}", d / DEPTH - 1.0, dp / pmax, by_force.state().last.newton.krylov_iterations);
    assert!((d - DEPTH).abs() <= 1e-7 * DEPTH);
    assert!(dp <= 1e-7 * pmax);
    let positions = |choice: Choice| {
        let surface = ContactSurface::half_space(
            [[-0.12, 0.12], [0.0, 0.12]],
            [32, 16],
            Profile::Paraboloid { c: 0.5 / R },
            [false, true],
        )
        .unwrap();
        let m =
            Model::half_space(surface, Material::new(210e9, 0.5).unwrap(), [false, true], choice);
        let mut s = m.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default()).unwrap();
        let p = hertz(m.body.material().contact_modulus(), R, DEPTH).0 / 2.0;
        step(&mut s, [Drive::Force(p), Drive::Position(0.0), Drive::Position(0.0)]);
        for k in 1..=4 {
            step(
                &mut s,
                [
                    Drive::Force(p),
                    Drive::Force(0.6 * 0.3 * p * k as f64 / 4.0),
                    Drive::Position(0.0),
                ],
            );
        }
        let fd = s.state().foundation;
        (fd.d_n, fd.d_t)
    };
    let (dense, fft) = (positions(Choice::Dense), positions(Choice::Fft));
    eprintln!("Cattaneo-Mindlin under force, dense {dense:?}, FFT {fft:?}");
    assert!((dense.0 - fft.0).abs() <= 1e-7 * dense.0 && (dense.1 - fft.1).abs() <= 1e-7 * dense.1);
}

/// Mindlin-Deresiewicz under force control: two identical steel bodies (beta = 0, no
/// coupling; the tangential compliance of the pair is twice one body's, so the closed
/// forms take G / 2), P held, Q cycled between +-Q* = 0.6 mu P after a first loading,
/// 12 increments per half cycle (the half model about y = 0, 24 x 12, h = 10 mm).
/// The friction work of the second cycle is Mindlin-Deresiewicz's within 5 % (the
/// discrete stick zone moves by whole nodes, a 10 % step in c at 0.6 mu P, and the
/// work of a cycle goes as the area between the branches); the rig's work over the
/// cycle equals the dissipated one to 1 % (nothing else stores energy in a closed
/// cycle); and the unloading branch is Masing's: d(Q*) - d(Q) = 2 d_load((Q* - Q) / 2)
/// within 2 % of the loop's width.
#[test]
fn mindlin_deresiewicz_loop_under_force_control() {
    let surface = ContactSurface::half_space(
        [[-0.12, 0.12], [0.0, 0.12]],
        [24, 12],
        Profile::Paraboloid { c: 0.5 / R },
        [false, true],
    )
    .unwrap();
    let steel = Material::new(210e9, 0.3).unwrap();
    let mut m = Model::half_space(surface, steel, [false, true], Choice::Dense);
    m.counter = Some(steel);
    let mu = 0.3;
    let mut s = m.solver(Tribology { mu, wear: 0.0 }, SolverOptions::default()).unwrap();
    let e_star = steel.contact_modulus() / 2.0;
    let (p_full, a, _) = hertz(e_star, R, DEPTH);
    let p = p_full / 2.0;
    step(&mut s, [Drive::Force(p), Drive::Position(0.0), Drive::Position(0.0)]);
    let cm = CattaneoMindlin {
        mu,
        force: p_full,
        radius: a,
        shear_modulus: steel.shear_modulus() / 2.0,
        poisson: steel.poisson,
    };
    let q_star = 0.6 * mu * p;
    let n = 12;
    // First loading 0 -> Q*, then Q* -> -Q* -> Q* twice; record (Q, d_t, dissipation).
    let mut targets: Vec<f64> = (1..=n).map(|k| q_star * k as f64 / n as f64).collect();
    for _ in 0..2 {
        targets.extend((1..=2 * n).map(|k| q_star * (1.0 - k as f64 / n as f64)));
        targets.extend((1..=2 * n).map(|k| -q_star * (1.0 - k as f64 / n as f64)));
    }
    let mut rec = vec![(0.0, s.state().foundation.d_t, 0.0)];
    for &q in &targets {
        step(&mut s, [Drive::Force(p), Drive::Force(q), Drive::Position(0.0)]);
        rec.push((q, s.state().foundation.d_t, s.state().dissipation));
    }
    // The second full cycle: records n + 4n .. n + 8n.
    let (c0, c1) = (n + 4 * n, n + 8 * n);
    let dissipated = rec[c1].2 - rec[c0].2;
    let rig_work: f64 =
        (c0 + 1..=c1).map(|i| 0.5 * (rec[i].0 + rec[i - 1].0) * (rec[i].1 - rec[i - 1].1)).sum();
    // The modelled half: half the full contact's work.
    let theory = 0.5 * cm.energy_per_cycle(0.6);
    eprintln!("Mindlin-Deresiewicz at Q* = 0.6 mu P: dissipated {dissipated:.5e} J, rig's work {rig_work:.5e} J, theory {theory:.5e} J ({:+.2} %)", 100.0 * (dissipated / theory - 1.0));
    assert!((dissipated / theory - 1.0).abs() < 0.05);
    assert!((rig_work / dissipated - 1.0).abs() < 0.01);
    // Masing: along the unloading branch Q* -> -Q* of the second cycle (records c0 .. c0 + 2n).
    let d_star = rec[c0].1;
    let width = rec[c0].1 - rec[c0 + 2 * n].1;
    let mut worst: f64 = 0.0;
    for &(q, d, _) in &rec[c0..=c0 + 2 * n] {
        let masing = 2.0 * cm.displacement((q_star - q) / 2.0 / (mu * p));
        worst = worst.max(((d_star - d) - masing).abs() / width);
    }
    eprintln!(
        "Masing unloading branch: worst deviation {:.2} % of the loop's width {width:.4e} m",
        100.0 * worst
    );
    assert!(worst < 0.02);
}

/// The fretting-wear limit state under a constant normal force and a force-controlled
/// tangential oscillation +-Q* (partial slip, nu = 0.5 so that nothing couples): the
/// slip annulus wears until it carries no pressure, the stick zone (radius c, where
/// nothing slides and nothing wears) keeps the sphere's profile and carries all of P,
/// as Hertz's pressure of a contact of radius c plus a flat punch of radius c carrying
/// the rest: p(r) = 2 E* sqrt(c^2 - r^2) / (pi R) + (P - 4 E* c^3 / (3 R)) / (2 pi c
/// sqrt(c^2 - r^2)). Here c is the Cattaneo-Mindlin stick radius a (1 - Q*/(mu P))^(1/3)
/// of the first cycle (the stick zone neither wears nor grows). Checked after the wear
/// has settled (the worn volume per cycle below 1e-3 of the first cycle's): the
/// pressure in the annulus beyond c + h is below 1 % of the peak, and the pressure
/// along the symmetry line inside 0.8 c is the superposition's within 2 % of p(0) (24 x
/// 12 half grid, h = 10 mm, c = 66.6 mm: the flat punch's edge singularity is smeared
/// over the node next to c, which moves the pressure inside by about 1 %: measured
/// 0.70 % after 6 cycles, and 1.08 % on the 48 x 24 grid at k = 5e-9, 7 min). k = 2e-8
/// 1/Pa (it converges through the continuation on the wear term).
#[test]
fn fretting_wear_limit_state_under_constant_force() {
    let region = [[-0.12, 0.12], [0.0, 0.12]];
    let elements = [24, 12];
    let h = 0.24 / 24.0;
    let m = half_space(region, elements, [false, true], 0.5);
    let mu = 0.3;
    let mut s = m.solver(Tribology { mu, wear: 2e-8 }, SolverOptions::default()).unwrap();
    let e_star = m.body.material().contact_modulus();
    let (p_full, a, _) = hertz(e_star, R, DEPTH);
    let p = p_full / 2.0;
    for k in 1..=4 {
        step(
            &mut s,
            [Drive::Force(p * k as f64 / 4.0), Drive::Position(0.0), Drive::Position(0.0)],
        );
    }
    let q_star = 0.5 * mu * p;
    let c = a * CattaneoMindlin::stick_ratio(0.5);
    let n = 5;
    let mut per_cycle = vec![];
    let mut cycles = 0;
    loop {
        let before = s.summary().worn_volume;
        let path: Vec<f64> = (1..=n)
            .map(|k| q_star * k as f64 / n as f64)
            .chain((1..=2 * n).map(|k| q_star * (1.0 - k as f64 / n as f64)))
            .chain((1..=n).map(|k| -q_star * (1.0 - k as f64 / n as f64)))
            .collect();
        for q in path {
            if let Err(e) = s.step_driven(
                1.0,
                Load::Patterns(&[]),
                [Drive::Force(p), Drive::Force(q), Drive::Position(0.0)],
                None,
            ) {
                panic!("cycle {}: {e}; worn per cycle so far {per_cycle:?}", cycles + 1);
            }
        }
        cycles += 1;
        per_cycle.push(s.summary().worn_volume - before);
        if per_cycle.last().unwrap() < &(1e-3 * per_cycle[0]) || cycles == 400 {
            break;
        }
    }
    let pressure = s.pressure();
    let peak = pressure.iter().fold(0.0f64, |x, y| x.max(*y));
    let r = |i: usize| m.surface.st[i][0].hypot(m.surface.st[i][1]);
    let annulus =
        (0..m.surface.len()).filter(|&i| r(i) > c + h).map(|i| pressure[i]).fold(0.0f64, f64::max);
    let limit = |r: f64| {
        2.0 * e_star * (c * c - r * r).sqrt() / (std::f64::consts::PI * R)
            + (p_full - 4.0 * e_star * c.powi(3) / (3.0 * R))
                / (2.0 * std::f64::consts::PI * c * (c * c - r * r).sqrt())
    };
    let line: Vec<usize> = (0..m.surface.len())
        .filter(|&i| m.surface.st[i][1] == 0.0 && m.surface.st[i][0].abs() < 0.8 * c)
        .collect();
    let worst =
        line.iter().map(|&i| (pressure[i] - limit(r(i))).abs()).fold(0.0, f64::max) / limit(0.0);
    eprintln!(
        "wear limit after {cycles} cycles (worn per cycle {:.2e} of the first): annulus pressure {:.2e} of the peak, p(0) {:.4e} Pa (limit {:.4e}), worst deviation inside 0.8 c {:.2} % of p(0); Hertz's p0 was {:.4e}",
        per_cycle.last().unwrap() / per_cycle[0],
        annulus / peak,
        pressure[line[line.len() / 2]],
        limit(0.0),
        100.0 * worst,
        hertz(e_star, R, DEPTH).2
    );
    assert!(annulus <= 0.01 * peak);
    assert!(worst <= 0.02);
}

/// A prescribed tangential force beyond mu P has no equilibrium: the increment fails as
/// `FailureKind::Sliding`, naming both forces, with the state untouched (it failed as a
/// singular Jacobian before); one just below mu P converges.
#[test]
fn a_tangential_force_beyond_mu_p_is_named_as_sliding() {
    use fretting::error::FailureKind;
    let m = half_space([[-0.12, 0.12], [0.0, 0.12]], [12, 6], [false, true], 0.5);
    let mut s = m.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default()).unwrap();
    let p = 4e5;
    step(&mut s, [Drive::Force(p), Drive::Position(0.0), Drive::Position(0.0)]);
    step(&mut s, [Drive::Force(p), Drive::Force(0.95 * 0.3 * p), Drive::Position(0.0)]);
    let before = s.state().clone();
    let e = s
        .step_driven(
            1.0,
            Load::Patterns(&[]),
            [Drive::Force(p), Drive::Force(0.4 * p), Drive::Position(0.0)],
            None,
        )
        .expect_err("Q = 0.4 P with mu = 0.3 has no equilibrium");
    assert_eq!(e.failure().map(|f| f.kind), Some(FailureKind::Sliding), "{e}");
    assert!(e.to_string().contains("mu P = 1.200000e5 N"), "{e}");
    assert!(s.state() == &before, "the failed increment changed the state");
}
