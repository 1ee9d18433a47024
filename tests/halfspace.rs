//! The half-space bulk model (Boussinesq-Cerruti compliance) against Hertz,
//! Cattaneo-Mindlin and Mindlin-Deresiewicz, and against the FE body.
mod common;
use common::{contact_radius, hertz, stick_radius};
use fretting::analytic::{CattaneoMindlin, HertzLine};
use fretting::fe::Material;
use fretting::halfspace::Choice;
use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::state::Foundation;
use fretting::stepping::{Load, Solver, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Profile};
use std::time::Instant;

const R: f64 = 100.0;
const DEPTH: f64 = 7e-5;

fn half_space(region: [[f64; 2]; 2], elements: [usize; 2], symmetry: [bool; 2], nu: f64) -> Model {
    half_space_as(region, elements, symmetry, nu, Choice::Auto)
}

fn half_space_as(
    region: [[f64; 2]; 2],
    elements: [usize; 2],
    symmetry: [bool; 2],
    nu: f64,
    choice: Choice,
) -> Model {
    let surface =
        ContactSurface::half_space(region, elements, Profile::Paraboloid { c: 0.5 / R }, symmetry)
            .unwrap();
    Model::half_space(surface, Material::new(210e9, nu).unwrap(), symmetry, choice)
}

fn indent(s: &mut Solver, increments: usize) {
    for k in 1..=increments {
        s.step(
            1.0,
            Load::Patterns(&[]),
            Foundation { d_n: DEPTH * (k as f64 / increments as f64), ..Default::default() },
        )
        .unwrap();
    }
}

/// Frictionless Hertz on the quarter half-space: the errors of force, contact radius
/// and maximum pressure fall under refinement of the patch grid (h = 0.01, 0.005,
/// 0.0025 m on a 0.12 m patch; a = 0.0837 m). Measured: see the eprintln; the test
/// asserts the finest errors below 1 % (force, p_max) and 1.5 % (radius, which is read
/// from the node spacing) and the force error shrinking with each refinement.
#[test]
fn hertz_converges_under_refinement() {
    let mut last = f64::INFINITY;
    for n in [12, 24, 48] {
        let m = half_space([[0.0, 0.12], [0.0, 0.12]], [n, n], [true, true], 0.3);
        let t0 = Instant::now();
        let mut s = m.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default()).unwrap();
        let setup = t0.elapsed().as_secs_f64();
        indent(&mut s, 1);
        let (f, a, p0) = hertz(m.body.material().contact_modulus(), R, DEPTH);
        // The quarter model carries a quarter of the load.
        let ef = (4.0 * s.summary().force[0] - f) / f;
        let ea = (contact_radius(&s, &m.surface) - a) / a;
        let ep = (s.summary().max_pressure - p0) / p0;
        eprintln!("half-space {n}x{n}: force {:+.2} %, radius {:+.2} %, p_max {:+.2} % (setup {setup:.2} s, {} nodes)", 100.0 * ef, 100.0 * ea, 100.0 * ep, m.surface.len());
        assert!(ef.abs() < last, "force error grows: {ef}");
        last = ef.abs();
        if n == 48 {
            assert!(ef.abs() < 0.01 && ep.abs() < 0.01 && ea.abs() < 0.015);
        }
    }
}

/// The half-space and the paper's FE body on the same 10 x 10 patch grid: the FE
/// compliance is smaller (a finite 1 m block with a fixed base, and the hexahedra's
/// stiffness), so the FE force is larger; both agree within that discretisation error
/// (the FE force is 7.98 % above Hertz, tests/hertz.rs). Same sign and similar size of
/// the normal-tangential coupling of W.
#[test]
fn fe_body_and_half_space_agree_on_the_punch() {
    let t0 = Instant::now();
    let fe = Model::punch(Profile::paper_punch(1).unwrap(), PunchMesh::PAPER).unwrap();
    let mut sf = fe.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default()).unwrap();
    let fe_setup = t0.elapsed().as_secs_f64();
    let hs = half_space([[0.0, 0.1], [0.0, 0.1]], [10, 10], [true, true], 0.3);
    let t1 = Instant::now();
    let mut sh = hs.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default()).unwrap();
    let hs_setup = t1.elapsed().as_secs_f64();
    let (t2, _) = (Instant::now(), indent(&mut sf, 40));
    let fe_inc = t2.elapsed().as_secs_f64() / 40.0;
    let (t3, _) = (Instant::now(), indent(&mut sh, 40));
    let hs_inc = t3.elapsed().as_secs_f64() / 40.0;
    let (ff, fh) = (sf.summary().force[0], sh.summary().force[0]);
    eprintln!(
        "punch 1, mu = 0.3: FE force {ff:.4e} N (setup {fe_setup:.2} s, {:.2} ms/increment), half-space {fh:.4e} N (setup {hs_setup:.4} s, {:.2} ms/increment); difference {:+.2} %",
        1e3 * fe_inc,
        1e3 * hs_inc,
        100.0 * (ff - fh) / fh
    );
    assert!(ff > fh && (ff - fh) / fh < 0.10, "FE {ff} vs half-space {fh}");
    assert!(
        (sf.summary().max_pressure - sh.summary().max_pressure).abs() / sh.summary().max_pressure
            < 0.06
    );
    let (wf, wh) = (sf.bulk().w().dense().unwrap(), sh.bulk().w().dense().unwrap());
    // Away from the loaded node the two compliances are the same physics (the nodal
    // values differ: an FE nodal force is spread by the shape functions, the
    // half-space's uniformly over the tributary square): W_nn and the coupling
    // W_tn between node 5 = (0.05, 0) or node 60 = (0.05, 0.05) and node 0.
    for (r, c) in [(15, 0), (16, 0), (180, 0), (181, 0), (182, 0)] {
        let rel = (wf[(r, c)] - wh[(r, c)]) / wh[(r, c)];
        eprintln!(
            "W[{r},{c}]: FE {:.4e}, half-space {:.4e} ({:+.1} %)",
            wf[(r, c)],
            wh[(r, c)],
            100.0 * rel
        );
        assert!(wf[(r, c)] * wh[(r, c)] > 0.0 && rel.abs() < 0.25, "W[{r},{c}]");
    }
    assert!(hs_setup < fe_setup / 10.0);
}

/// The half model (symmetry y = 0) of the Mindlin tests, nu = 0.5, mu = 0.3, indented
/// 0.07 mm: the full sphere's normal force P and Hertz's contact radius a for it.
struct Mindlin {
    m: Model,
    s: Solver,
    mu: f64,
    g: f64,
    nu: f64,
    p: f64,
    a: f64,
}

fn mindlin() -> Mindlin {
    let m = half_space([[-0.12, 0.12], [0.0, 0.12]], [24, 12], [false, true], 0.5);
    let mu = 0.3;
    let mut s = m.solver(Tribology { mu, wear: 0.0 }, SolverOptions::default()).unwrap();
    indent(&mut s, 4);
    let mat = m.body.material();
    let p = 2.0 * s.summary().force[0];
    let a = fretting::analytic::Hertz::loaded(mat.contact_modulus(), R, p).radius;
    Mindlin { m, s, mu, g: mat.shear_modulus(), nu: mat.poisson, p, a }
}

/// Cattaneo-Mindlin, nu = 0.5 (no normal-tangential coupling): a half model (symmetry
/// y = 0) indented 0.07 mm, then the foundation moves along x. At each Q/(mu P): the
/// stick radius c/a = (1 - Q/(mu P))^(1/3) within one node spacing (h/a = 0.12), and
/// the tangential displacement d_t = 3 mu P (2 - nu) / (16 G a) [1 - (1 - Q/(mu P))^(2/3)]
/// within 6 % (the grid's error on a; measured in the eprintln).
#[test]
fn cattaneo_mindlin_stick_radius_and_compliance() {
    let Mindlin { m, mut s, mu, g, nu, p, a } = mindlin();
    let cm = CattaneoMindlin { mu, force: p, radius: a, shear_modulus: g, poisson: nu };
    let h = 0.01;
    let steps = 40;
    let d_full = cm.slip_displacement();
    let mut worst_c: f64 = 0.0;
    let mut worst_d: f64 = 0.0;
    for k in 1..=steps {
        let d = 0.9 * d_full * k as f64 / steps as f64;
        s.step(1.0, Load::Patterns(&[]), Foundation { d_n: DEPTH, d_t: d, d_o: 0.0 }).unwrap();
        if k % 8 != 0 {
            continue;
        }
        let q = 2.0 * s.summary().force[1].abs();
        let ratio = q / (mu * p);
        let c = stick_radius(&s, &m.surface);
        let c_theory = a * CattaneoMindlin::stick_ratio(ratio);
        let d_theory = cm.displacement(ratio);
        eprintln!("Q/muP = {ratio:.3}: c/a = {:.3} (theory {:.3}), d_t = {d:.4e} m (theory {d_theory:.4e}, {:+.2} %)", c / a, c_theory / a, 100.0 * (d - d_theory) / d_theory);
        worst_c = worst_c.max((c - c_theory).abs() / h);
        worst_d = worst_d.max(((d - d_theory) / d_theory).abs());
    }
    assert!(worst_c <= 1.0, "stick radius off by {worst_c} node spacings");
    assert!(worst_d <= 0.06, "tangential compliance off by {worst_d}");
}

/// Mindlin-Deresiewicz: the foundation oscillates between +-d* (Q* = 0.5 mu P); the
/// friction work of a full cycle equals (9 mu^2 P^2 S/(10 a)) [1 - (1-t)^(5/3) -
/// (5t/6)(1 + (1-t)^(2/3))], S = (2 - nu)/G, t = Q*/(mu P), within 8 % (measured in
/// the eprintln; the grid resolves the slip annulus with two or three nodes), and the
/// loop closes after the first cycle: cycles 2 and 3 agree to 1e-4 of the force
/// amplitude (measured 1e-5: the incremental slip of the discrete problem forgets the
/// first loading only up to the Newton tolerance and the slip-zone nodes that switch).
#[test]
fn mindlin_deresiewicz_energy_per_cycle() {
    let Mindlin { mut s, mu, g, nu, p, a, .. } = mindlin();
    let cm = CattaneoMindlin { mu, force: p, radius: a, shear_modulus: g, poisson: nu };
    let d_star = cm.displacement(0.5);
    let n = 20;
    let mut path = vec![];
    for k in 1..=n / 2 {
        path.push(d_star * k as f64 / (n / 2) as f64);
    }
    let mut work = vec![];
    let mut forces = vec![];
    for _cycle in 0..3 {
        let e0 = s.state().dissipation;
        let mut f = vec![];
        for k in 1..=n {
            path.push(d_star * (1.0 - 2.0 * k as f64 / n as f64));
        }
        for k in 1..=n {
            path.push(d_star * (-1.0 + 2.0 * k as f64 / n as f64));
        }
        for d in path.drain(..) {
            s.step(1.0, Load::Patterns(&[]), Foundation { d_n: DEPTH, d_t: d, d_o: 0.0 }).unwrap();
            f.push(s.summary().force[1]);
        }
        work.push(2.0 * (s.state().dissipation - e0));
        forces.push(f);
    }
    let q_star = 2.0 * forces[2].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let tt = q_star / (mu * p);
    let theory = cm.energy_per_cycle(tt);
    eprintln!("Q*/muP = {tt:.3}: work per cycle {:.4e} J (cycle 3; cycle 2 {:.4e}), Mindlin-Deresiewicz {theory:.4e} J ({:+.2} %)", work[2], work[1], 100.0 * (work[2] - theory) / theory);
    assert!(((work[2] - theory) / theory).abs() < 0.08);
    let amp = q_star / 2.0;
    let same = forces[1].iter().zip(&forces[2]).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    eprintln!("loop closure: cycles 2 and 3 differ by {:.2e} of the force amplitude", same / amp);
    assert!(same <= 1e-4 * amp, "cycles 2 and 3 differ by {same} (amplitude {amp})");
    assert!(((work[1] - work[2]) / work[2]).abs() < 1e-4);
}

/// Wear in partial slip (nu = 0.5, k = 5e-9 1/Pa, accelerated): 30 cycles of
/// +-22 um at constant indentation. With c the first cycle's stick radius at full
/// amplitude and h the node spacing: the outer annulus r > c + h loses its pressure
/// (its largest pressure falls below 10 % of the first cycle's; measured in the
/// eprintln), the stick zone r < c - h keeps sticking, and the disc r <= c + h ends up
/// carrying over 95 % of the normal force.
const CYCLES: usize = 30;

#[test]
fn wear_empties_the_slip_annulus_and_the_stick_zone_carries_the_load() {
    use fretting::laws::Status;
    let m = half_space([[-0.12, 0.12], [0.0, 0.12]], [24, 12], [false, true], 0.5);
    let mut s = m.solver(Tribology { mu: 0.3, wear: 5e-9 }, SolverOptions::default()).unwrap();
    indent(&mut s, 5);
    let amp = 2.2e-5;
    let cycle = |s: &mut Solver| -> (Vec<f64>, Vec<Status>) {
        let mut at_amp = (vec![], vec![]);
        for k in 1..=16 {
            let phase = k as f64 / 16.0;
            let d = amp
                * if phase <= 0.25 {
                    4.0 * phase
                } else if phase <= 0.75 {
                    2.0 - 4.0 * phase
                } else {
                    4.0 * phase - 4.0
                };
            s.step(1.0, Load::Patterns(&[]), Foundation { d_n: DEPTH, d_t: d, d_o: 0.0 }).unwrap();
            if k == 4 {
                at_amp = (s.pressure(), s.state().status.clone());
            }
        }
        at_amp
    };
    let (p1, st1) = cycle(&mut s);
    let h = 0.01;
    let r = |i: usize| m.surface.st[i][0].hypot(m.surface.st[i][1]);
    let c = (0..p1.len()).filter(|&i| st1[i] == Status::Stick).map(r).fold(0.0, f64::max) + 0.5 * h;
    let outer: Vec<usize> = (0..p1.len()).filter(|&i| r(i) > c + h && p1[i] > 0.0).collect();
    let inner: Vec<usize> = (0..p1.len()).filter(|&i| r(i) < c - h).collect();
    let (mut p, mut st) = (p1.clone(), st1.clone());
    for _ in 1..CYCLES {
        (p, st) = cycle(&mut s);
    }
    let max_first = outer.iter().map(|&i| p1[i]).fold(0.0, f64::max);
    let max_now = outer.iter().map(|&i| p[i]).fold(0.0, f64::max);
    let weights = &m.surface.weights;
    let load = |keep: &dyn Fn(usize) -> bool| {
        (0..p.len()).filter(|&i| keep(i)).map(|i| p[i] * weights[i]).sum::<f64>()
    };
    let share = load(&|i| r(i) <= c + h) / load(&|_| true);
    eprintln!(
        "first stick radius {c:.3} m; after {CYCLES} cycles: outer-annulus pressure max {max_now:.3e} Pa ({:.1} % of the first cycle's {max_first:.3e}), load on r <= c + h {:.1} %",
        100.0 * max_now / max_first,
        100.0 * share
    );
    assert!(outer.len() >= 4 && inner.len() >= 4);
    assert!(max_now < 0.1 * max_first);
    assert!(inner.iter().all(|&i| st[i] == Status::Stick), "the stick zone keeps sticking");
    assert!(share > 0.95);
}

/// Newton–Krylov on the FFT operator against Newton with dense LU on the same grids:
/// frictionless and frictional indentation (quarter, Spence-type with nu = 0.3) and a
/// tangential cycle on the half model; forces equal to 1e-8 relative (a hundred times
/// the termination tolerance: both solve H = 0 to 1e-10), statuses identical except
/// at nodes whose friction force lies on the cone (|P_T| = mu P_n within 1e-8 of the
/// largest force: a node that stopped slipping sits on the boundary of stick and slip,
/// and round-off decides the name).
#[test]
fn newton_krylov_on_the_fft_operator_matches_dense_lu() {
    for (mu, symmetry, region, elements, tangential) in [
        (0.0, [true, true], [[0.0, 0.12], [0.0, 0.12]], [20, 20], 0.0),
        (0.3, [true, true], [[0.0, 0.12], [0.0, 0.12]], [20, 20], 0.0),
        (0.3, [false, true], [[-0.12, 0.12], [0.0, 0.12]], [24, 12], 1.5e-5),
    ] {
        let surface = ContactSurface::half_space(
            region,
            elements,
            Profile::Paraboloid { c: 0.5 / R },
            symmetry,
        )
        .unwrap();
        let run = |choice| {
            let m = Model::half_space(
                surface.clone(),
                Material::new(210e9, 0.3).unwrap(),
                symmetry,
                choice,
            );
            let mut s = m.solver(Tribology { mu, wear: 0.0 }, SolverOptions::default()).unwrap();
            let mut krylov = 0;
            for k in 1..=10 {
                let d_t = if k > 4 {
                    tangential * (std::f64::consts::PI * (k - 4) as f64 / 3.0).sin()
                } else {
                    0.0
                };
                s.step(
                    1.0,
                    Load::Patterns(&[]),
                    Foundation { d_n: DEPTH * (k.min(4) as f64 / 4.0), d_t, d_o: 0.0 },
                )
                .unwrap();
                krylov += s.state().last.newton.krylov_iterations;
            }
            (s.state().clone(), s.summary(), krylov)
        };
        let (dense, sd, _) = run(Choice::Dense);
        let (fft, sf, krylov) = run(Choice::Fft);
        let scale = dense.p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = dense.p.iter().zip(&fft.p).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let differ = (0..dense.status.len())
            .filter(|&i| dense.status[i] != fft.status[i])
            .collect::<Vec<_>>();
        for &i in &differ {
            let (pn, pt) = (dense.p[3 * i], dense.p[3 * i + 1].hypot(dense.p[3 * i + 2]));
            assert!(
                (pt - mu * pn).abs() <= 1e-8 * scale,
                "node {i}: {:?} against {:?} off the cone",
                dense.status[i],
                fft.status[i]
            );
        }
        let differ = differ.len();
        eprintln!("mu = {mu}, symmetry {symmetry:?}, {elements:?}: force {:.6e} (dense) {:.6e} (FFT), max |dP| / max |P| = {:.2e}, {differ} statuses differ, {krylov} Krylov iterations over 10 increments", sd.force[0], sf.force[0], err / scale);
        assert!(err <= 1e-8 * scale, "{err} of {scale}");
    }
}

/// Property, over random half-space contacts (seeded; a failing case prints its seed and
/// `FRETTING_HS_CASE=<seed>` reruns it alone): the FFT operator with Newton-Krylov gives
/// the dense W's answer with LU at every increment of random programs that indent, slide
/// and withdraw, down to no contact at all, on random grids, symmetries, profiles,
/// Poisson ratios, friction, wear (up to a wear increment of a tenth of the indentation),
/// wear rules and contact-entry rules. Both accept every increment, with forces and wear
/// gaps equal within 1e-7 of the largest (wear gaps: or of a millionth of the
/// indentation): both solve H = 0 to the relative 1e-10, and the
/// wear history carries the difference on, which the 8 to 16 increments keep below that
/// (the deterministic test above holds 1e-8 after 10 increments without wear). The
/// refused withdrawal that c098470 fixed does not arise in these short programs (checked
/// with the fix taken out): `tests/scenes.rs::withdrawal_to_zero_indentation_opens_every_node_at_once`
/// covers it.
#[test]
fn fft_and_dense_agree_on_random_programs() {
    use common::Rng;
    use fretting::stepping::{Entry, WearRule};
    let one: Option<u64> = std::env::var("FRETTING_HS_CASE").ok().and_then(|v| v.parse().ok());
    let seeds: Vec<u64> = match one {
        Some(s) => vec![s],
        None => (0..120u64).map(|n| (20261215 + n).wrapping_mul(0x9E3779B97F4A7C15) | 1).collect(),
    };
    let mut broken = Vec::new();
    let (mut increments, mut withdrawals) = (0, 0);
    for seed in seeds {
        let mut rng = Rng(seed);
        let symmetry = [rng.chance(0.5), rng.chance(0.5)];
        let n = 4 + rng.below(7);
        let side = |s: bool| if s { [0.0, 0.1] } else { [-0.1, 0.1] };
        let region = [side(symmetry[0]), side(symmetry[1])];
        let elements = [if symmetry[0] { n } else { 2 * n }, if symmetry[1] { n } else { 2 * n }];
        // The profile's gap at the patch's edge (0.1 m from the centre), and the indentation that
        // closes about half of it.
        let edge_gap = 10f64.powf(rng.range(-4.5, -3.5));
        let profile = if rng.chance(0.5) {
            Profile::Paraboloid { c: edge_gap / 0.01 }
        } else {
            Profile::SquareQuartic { c: edge_gap / 1e-4 }
        };
        let depth = 0.4 * edge_gap;
        let nu = rng.range(0.0, 0.45);
        let mu = if rng.chance(0.2) { 0.0 } else { rng.range(0.05, 1.0) };
        // Archard k: none, mild, or a wear increment of up to about a tenth of the indentation.
        let wear = match rng.below(3) {
            0 => 0.0,
            1 => 10f64.powf(rng.range(-13.0, -11.0)),
            _ => 10f64.powf(rng.range(-10.0, -9.0)),
        };
        let options = SolverOptions {
            wear_rule: if rng.chance(0.3) { WearRule::Trapezoidal } else { WearRule::Implicit },
            entry: if rng.chance(0.3) { Entry::Interpolated } else { Entry::Increment },
            ..Default::default()
        };
        let steps = 8 + rng.below(9);
        let mut f = Foundation::default();
        let mut path = Vec::new();
        for k in 0..steps {
            // A withdrawal clears the surface or just touches it at the unworn apex (a node at
            // zero gap and zero force, where eq. (9)'s projection has its kink).
            f.d_n = if k > 2 && rng.chance(0.2) {
                if rng.chance(0.5) {
                    0.0
                } else {
                    -0.1 * depth
                }
            } else {
                (f.d_n.max(0.0) + rng.range(-0.5, 1.0) * 0.4 * depth).clamp(-0.1 * depth, depth)
            };
            f.d_t = rng.range(-1.0, 1.0) * 0.02 * depth;
            f.d_o = rng.range(-1.0, 1.0) * 0.02 * depth;
            path.push(f);
        }
        let surface =
            ContactSurface::half_space(region, elements, profile.clone(), symmetry).unwrap();
        let solver = |choice| {
            Model::half_space(surface.clone(), Material::new(210e9, nu).unwrap(), symmetry, choice)
                .solver(Tribology { mu, wear }, options)
                .unwrap()
        };
        let (mut dense, mut fft) = (solver(Choice::Dense), solver(Choice::Fft));
        let case = format!("seed {seed}: {elements:?} elements, symmetry {symmetry:?}, {profile:?}, nu {nu:.3}, mu {mu:.3}, k {wear:.3e}, {:?}, {:?}", options.wear_rule, options.entry);
        for (k, f) in path.iter().enumerate() {
            let (a, b) = (
                dense.step(1.0, Load::Patterns(&[]), *f).map(|_| ()),
                fft.step(1.0, Load::Patterns(&[]), *f).map(|_| ()),
            );
            if let Err(e) = a.and(b) {
                broken.push(format!("{case}: increment {k} ({f:?}): {e}"));
                break;
            }
            increments += 1;
            withdrawals += usize::from(dense.state().p.iter().all(|p| *p == 0.0));
            let (sd, sf) = (dense.state(), fft.state());
            let differ = |x: &[f64], y: &[f64], floor: f64| {
                let scale = x.iter().fold(floor, |m, v| m.max(v.abs()));
                x.iter().zip(y).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale
            };
            // Wear gaps against the largest or a millionth of the indentation: a sticking node's
            // ū, zero to the termination tolerance, wears 1e-20 m that the two paths round apart.
            let (dp, dw) =
                (differ(&sd.p, &sf.p, f64::MIN_POSITIVE), differ(&sd.wear, &sf.wear, 1e-6 * depth));
            if dp > 1e-7 || dw > 1e-7 {
                broken.push(format!("{case}: increment {k} ({f:?}): forces differ by {dp:.2e}, wear gaps by {dw:.2e} of the largest"));
                break;
            }
        }
    }
    eprintln!("{increments} increments compared, {withdrawals} of them with no contact left");
    assert!(
        broken.is_empty(),
        "{} of the cases broke (rerun one with FRETTING_HS_CASE=<seed>):\n{}",
        broken.len(),
        broken.join("\n")
    );
}

/// Spence's frictional indentation (rigid sphere, nu = 0.3, mu = 0.3, 24 x 24 quarter
/// grid): the stick ratio c/a = sqrt(stick area / contact area) at full indentation does
/// not depend on the number of load increments. Without the statuses of the instant
/// after the increment (`stepping::probe`) it lags by one increment's growth: 0.874 at 10
/// increments against 0.894 at 80 on a 64 x 64 grid (`examples/spence_increments.sh`).
/// Asserted: 10 and 80 increments within 0.005 (the bound; a node spacing moves
/// c/a by about 0.05 here, so the stick zone is the same to a tenth of a node).
#[test]
fn spence_stick_ratio_does_not_depend_on_the_increments() {
    let m = half_space([[0.0, 0.1], [0.0, 0.1]], [24, 24], [true, true], 0.3);
    let ratio = |increments| {
        let mut s = m.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default()).unwrap();
        indent(&mut s, increments);
        let sum = s.summary();
        (sum.stick_area / sum.contact_area).sqrt()
    };
    let (coarse, fine) = (ratio(10), ratio(80));
    eprintln!("Spence c/a: {coarse:.4} at 10 increments, {fine:.4} at 80");
    assert!((coarse - fine).abs() < 0.005, "{coarse} against {fine}");
    assert!(coarse > 0.8 && coarse < 0.95, "a stick zone inside the contact: {coarse}");
}

/// A long cylinder (R = 10 mm, L = 2 mm, its axis along t) pressed into the quarter
/// half-space, frictionless: at mid-length (t = 0), far from the ends (L / a = 20), the
/// contact is Hertz's line contact (plane strain, Johnson Sect. 4.2): p = p0 sqrt(1 -
/// s^2/a^2), `p0 = a E* / (2R)`, a load per unit length `P' = pi a^2 E* / (4R)`. The
/// test reads a from the t = 0 line (`contact_radius`), then p(0) and P' (trapezoids
/// over that line) against Hertz. Measured: -0.15 % and -0.36 % at a / h = 21 (at a / h
/// = 10: +1.3 % and +2.5 %, the half-width extrapolation and the trapezoids over the
/// square-root rim); asserted within 1 %. The load at mid-length is 0.84 of the mean
/// P / L: the cylinder's sharp ends carry more.
#[test]
fn a_long_cylinder_is_hertz_line_contact_at_mid_length() {
    let (r, length, h) = (0.01, 2e-3, 5e-6);
    let profile = Profile::Cylinder { radius: r, length };
    let region = [[0.0, 0.2e-3], [0.0, 1.2e-3]];
    let elements = [40, 240];
    let surface = ContactSurface::half_space(region, elements, profile, [true, true]).unwrap();
    let material = Material::new(210e9, 0.3).unwrap();
    let m = Model::half_space(surface, material, [true, true], Choice::Auto);
    let mut s = m.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default()).unwrap();
    let depth = 2.4e-6;
    s.step(1.0, Load::Patterns(&[]), Foundation { d_n: depth, ..Default::default() }).unwrap();
    let e_star = material.contact_modulus();
    let a = contact_radius(&s, &m.surface);
    let p = s.pressure();
    let line: Vec<f64> =
        (0..m.surface.len()).filter(|&i| m.surface.st[i][1] == 0.0).map(|i| p[i]).collect();
    let per_length = 2.0 * h * (line.iter().sum::<f64>() - 0.5 * line[0]);
    let hertz = HertzLine::of_half_width(e_star, r, a);
    let ep = line[0] / hertz.max_pressure - 1.0;
    let el = per_length / hertz.force_per_length - 1.0;
    let mean = 4.0 * s.summary().force[0] / length;
    eprintln!("cylinder at mid-length: a = {a:.4e} m ({:.1} nodes), p(0) {:+.2} % and P' {:+.2} % against Hertz's line contact; P' / (P / L) = {:.3}", a / h, 100.0 * ep, 100.0 * el, per_length / mean);
    assert!(ep.abs() < 0.01 && el.abs() < 0.01, "p(0) {ep:+.4}, P' {el:+.4}");
    assert!(per_length < mean, "the sharp ends carry more than the middle");
}

/// The stresses below a solved frictionless Hertz contact (the quarter half-space, 48 x
/// 48 on a 0.12 m patch, a = 0.0837 m) against Hertz's closed forms on the axis (Johnson
/// eq. 3.45) and the largest shear (0.31 p0 at 0.48 a for ν = 0.3). Measured 1e-4 of p0
/// on the axis: stresses there are integrals of the pressure, whose force is within 1 %
/// at this grid (`hertz_converges_under_refinement`) and whose local errors sit at the
/// edge, far from the axis; the
/// tolerance is 1e-3, the largest shear's within 0.01 p0 and 0.05 a (the depth step).
#[test]
fn stresses_below_a_solved_hertz_contact_are_hertz_stresses() {
    use fretting::bulk::Bulk;
    use fretting::halfspace::stress::Tractions;
    let m = half_space([[0.0, 0.12], [0.0, 0.12]], [48, 48], [true, true], 0.3);
    let mut s = m.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default()).unwrap();
    indent(&mut s, 1);
    let Bulk::HalfSpace(hs) = s.bulk() else { unreachable!() };
    let tractions = Tractions::of(&hs.influence, &m.surface, &s.state().p);
    let (f, a, p0) = hertz(m.body.material().contact_modulus(), R, DEPTH);
    let hz = fretting::analytic::Hertz { force: f, radius: a, max_pressure: p0 };
    let depths: Vec<f64> = (0..=40).map(|k| 0.05 * a * k as f64).collect();
    let field = tractions.on_box([0.0, 0.0], [0.0, 0.0], &depths, m.body.material()).unwrap();
    let mut worst: f64 = 0.0;
    let (mut tau, mut at) = (0.0, 0.0);
    for (&z, st) in depths.iter().zip(&field.stress) {
        let [sr, sz] = hz.axis_stress(z, 0.3);
        worst = worst.max((st[0] - sr).abs().max((st[1] - sr).abs()).max((st[2] - sz).abs()) / p0);
        if 0.5 * (st[0] - st[2]) > tau {
            (tau, at) = (0.5 * (st[0] - st[2]), z);
        }
    }
    eprintln!("below the solved Hertz contact: axis stresses within {:.2} % of p0; largest shear {:.4} p0 at {:.3} a", 100.0 * worst, tau / p0, at / a);
    assert!(worst < 1e-3, "{worst}");
    assert!((tau / p0 - 0.31).abs() < 0.01 && (at / a - 0.48).abs() < 0.05, "{tau} {at}");
}

/// The closed-form stresses of one loaded cell against CONTACT's own output for it
/// (`tests/data/contact_subsurf.subs`: CONTACT's reference of its subsurface example,
/// pn = 1 and px = 0.999 on a unit element, G = 1, ν = 0.28, 1230 points on the axis
/// and on a 9 x 9 x 15 box from the surface to 5 element widths down). CONTACT prints
/// six significant digits: the tolerance is 5e-6 of each value plus 2e-6 of the load.
#[test]
fn one_cells_stresses_are_contacts() {
    use fretting::halfspace::stress::Gradients;
    let text = include_str!("data/contact_subsurf.subs");
    let (mut n, mut worst) = (0, 0.0f64);
    for line in text.lines().filter(|l| !l.starts_with('%')) {
        let v: Vec<f64> = line.split_whitespace().map(|x| x.parse().unwrap()).collect();
        let (x, y, z) = (v[0], v[1], v[2]);
        // CONTACT's SIGXX, SIGXY, SIGXZ, SIGYY, SIGYZ, SIGZZ in this crate's Voigt order.
        let want = [v[8], v[11], v[13], v[12], v[10], v[9]];
        let g = Gradients::rectangle(1e-4 - x, 2e-4 - y, 0.5, 0.5, z);
        let got = g.stress([0.999, 0.0, 1.0], 1.0, 0.28);
        for c in 0..6 {
            let e = (got[c] - want[c]).abs();
            worst = worst.max(e);
            assert!(
                e <= 5e-6 * want[c].abs() + 2e-6,
                "({x}, {y}, {z}) component {c}: {} against CONTACT's {}",
                got[c],
                want[c]
            );
        }
        n += 1;
    }
    eprintln!("{n} points: largest difference from CONTACT {worst:.1e} N/mm^2 (of a unit load)");
    assert_eq!(n, 1230);
}

/// Where cracks start under partial slip: a sphere pressed onto a steel half-space (a =
/// 0.084 m) and rubbed at +-12 um (Q*/(mu P) about 0.65, a stick zone of about 0.7 a),
/// its second cycle's stress history on the plane y = 0 from the surface to 0.5 a. The
/// Smith–Watson–Topper parameter is largest on the surface at the contact's edge, as
/// the literature finds it for partial slip (Szolwinski and Farris, Wear 198, 1996;
/// Araújo and Nowell, Int. J. Fatigue 24, 2002), not at the stick–slip boundary nor
/// below the surface: asserted at depth 0 and |x| within a node spacing (0.12 a) of a.
#[test]
fn partial_slip_cracks_start_at_the_contact_edge() {
    use fretting::bulk::Bulk;
    use fretting::fatigue::{over_box, Planes};
    use fretting::halfspace::stress::Tractions;
    let m = half_space([[-0.12, 0.12], [0.0, 0.12]], [24, 12], [false, true], 0.3);
    let mut s = m.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default()).unwrap();
    indent(&mut s, 5);
    let delta = 1.2e-5;
    let path: Vec<f64> = (1..=5)
        .map(|k| delta * k as f64 / 5.0)
        .chain((1..=10).map(|k| delta * (1.0 - 2.0 * k as f64 / 10.0)))
        .chain((1..=5).map(|k| -delta * (1.0 - k as f64 / 5.0)))
        .collect();
    let (_, a, _) = hertz(m.body.material().contact_modulus(), R, DEPTH);
    let depths: Vec<f64> = (0..6).map(|k| 0.1 * a * k as f64).collect();
    let mut history = Vec::new();
    for cycle in 0..2 {
        for &d_t in &path {
            let f = Foundation { d_n: DEPTH, d_t, ..Default::default() };
            s.step(1.0, Load::Patterns(&[]), f).unwrap();
            if cycle == 1 {
                let Bulk::HalfSpace(hs) = s.bulk() else { unreachable!() };
                let t = Tractions::of(&hs.influence, &m.surface, &s.state().p);
                history
                    .push(t.on_box([-1.0, 1.0], [0.0, 0.0], &depths, m.body.material()).unwrap());
            }
        }
    }
    let planes = Planes::hemisphere(10.0).unwrap();
    let criteria =
        over_box(&history, None, m.body.material(), &planes, Some((0.6, 350e6))).unwrap();
    let value = |v: &[fretting::fatigue::Critical]| criteria.largest(v.iter().map(|c| c.value));
    let (best, [x, _, depth]) = value(&criteria.swt);
    let (fs, [xf, _, df]) = value(criteria.fatemi_socie.as_ref().unwrap());
    eprintln!(
        "partial slip: the largest Fatemi-Socie {fs:.3e} at x = {:.3} a, depth {:.2} a",
        xf / a,
        df / a
    );
    eprintln!(
        "partial slip: the largest SWT {best:.3e} Pa at x = {:.3} a, depth {:.2} a",
        x / a,
        depth / a
    );
    assert_eq!(depth, 0.0, "the largest SWT below the surface");
    assert!((x.abs() - a).abs() <= 0.12 * a, "the largest SWT at x = {x} m, a = {a} m");
}

/// A force-driven approach onto the FFT half-space starts Newton from the frictionless
/// normal contact solved by projected conjugate gradients (`newton::condensed`,
/// Polonsky and Keer), not from every node bonded (the dense path's start). A sphere
/// pressed by 300 kN (quarter, 32 x 32 nodes): frictionless, the first increment takes
/// at most one Newton iteration; with mu = 0.3 on this rigid-on-elastic pair (Dundurs'
/// beta is not zero, so the stuck nodes carry tangential forces the start lacks) fewer
/// than the bonded start's (measured 6 against 12). Either way the forces are the dense
/// LU path's to Newton's tolerance (1e-10 of |P|, amplified by the conditioning; bound
/// 1e-7 of the largest force, as in `fft_and_dense_agree_on_random_programs`).
#[test]
fn a_force_driven_approach_starts_from_the_projected_normal_contact() {
    use fretting::state::Drive;
    let solve = |choice: Choice, mu: f64| {
        let model = half_space_as([[0.0, 0.12], [0.0, 0.12]], [31, 31], [true, true], 0.3, choice);
        let mut s = model.solver(Tribology { mu, wear: 0.0 }, SolverOptions::default()).unwrap();
        let drive = [Drive::Force(3e5), Drive::Position(0.0), Drive::Position(0.0)];
        let report = s.step_driven(1.0, Load::Patterns(&[]), drive, None).unwrap();
        (report.newton.iterations, s.state().p.clone(), s.state().foundation.d_n)
    };
    for mu in [0.0, 0.3] {
        let (fft, dense) = (solve(Choice::Fft, mu), solve(Choice::Dense, mu));
        let largest = dense.1.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let diff = fft.1.iter().zip(&dense.1).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        eprintln!("mu {mu}: first increment in {} Newton iterations on the FFT operator, {} dense; forces {:.1e} of the largest apart, approach {:.6e} / {:.6e} m", fft.0, dense.0, diff / largest, fft.2, dense.2);
        if mu == 0.0 {
            assert!(fft.0 <= 1, "frictionless: {} Newton iterations", fft.0);
        } else {
            assert!(fft.0 < dense.0, "mu {mu}: {} against {}", fft.0, dense.0);
        }
        assert!(diff <= 1e-7 * largest && (fft.2 - dense.2).abs() <= 1e-7 * dense.2);
    }
}
