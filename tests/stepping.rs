//! Time stepping with wear (eqs 5-7): Archard's balance, wear only where nodes slip,
//! the paper's convergence statistics, and failure that leaves the state untouched.
use fretting::error::FailureKind;
use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::newton::Tolerance;
use fretting::state::Foundation;
use fretting::stepping::{Entry, Load, Solver, SolverOptions, Tribology, WearRule};
use fretting::surface::Profile;
use fretting::Error;

/// A cheaper body than the paper's (coarser outside the patch): same patch, same laws.
const SMALL: PunchMesh = PunchMesh { size: 1.0, patch: 10, outer: 5, depth: 10 };

fn solver(mu: f64, wear: f64, opts: SolverOptions) -> Solver {
    Model::punch(Profile::paper_punch(1).unwrap(), SMALL)
        .unwrap()
        .solver(Tribology { mu, wear }, opts)
        .unwrap()
}

fn at(d: f64) -> Foundation {
    Foundation { d_n: d, ..Default::default() }
}

/// Archard (eqs 4, 7): the worn volume sum I_i w_i equals the sum over increments of
/// k sum_i P_n |ū_i| computed here from the converged states, to round-off (1e-12
/// relative: the two sums differ only in the order of additions); wear only where a
/// node has slipped; dissipation positive.
#[test]
fn archard_balance_and_wear_only_where_slipping() {
    let k = 1e-9;
    // The paper's rule and entry: the end's P_n over the whole increment.
    let paper = SolverOptions {
        entry: Entry::Increment,
        wear_rule: WearRule::Implicit,
        ..Default::default()
    };
    let mut s = solver(0.3, k, paper);
    let mut archard = 0.0;
    for cycle in 0..2 {
        for inc in 1..=20 {
            let phase = inc as f64 / 20.0;
            let d = 7e-5 * if phase <= 0.5 { 2.0 * phase } else { 2.0 - 2.0 * phase };
            let r = s.step(1.0, Load::Patterns(&[]), at(d.max(1e-6))).unwrap().clone();
            let st = s.state();
            let here: f64 = (0..s.n_nodes())
                .map(|i| k * st.p[3 * i] * st.last_slip[i][0].hypot(st.last_slip[i][1]))
                .sum();
            assert!(
                (r.worn_volume - here).abs() <= 1e-12 * here.max(1e-300),
                "cycle {cycle} inc {inc}"
            );
            archard += here;
        }
    }
    let st = s.state();
    assert!(archard > 0.0);
    assert!(
        (s.summary().worn_volume - archard).abs() <= 1e-12 * archard,
        "{} vs {archard}",
        s.summary().worn_volume
    );
    for i in 0..s.n_nodes() {
        if st.wear[i] > 0.0 {
            assert!(st.slip_path[i] > 0.0, "node {i} wore without slipping");
        }
        assert!(st.wear[i] >= 0.0);
    }
    assert!(st.wear.iter().filter(|w| **w == 0.0).count() > 0, "the stick centre does not wear");
    assert!(st.dissipation > 0.0);
}

/// The paper's first punch with its settings (r_i = 1e12 I_i, θ <= 1e-2, mu = 0.3,
/// k = 1e-11, 40 increments). The paper: 5 Newton iterations per increment, 3 line
/// searches per iteration. We require at most 8 iterations per increment on average.
#[test]
fn paper_convergence_statistics() {
    let model = Model::punch(Profile::paper_punch(1).unwrap(), PunchMesh::PAPER).unwrap();
    for (name, opts) in [("paper", SolverOptions::paper()), ("default", SolverOptions::default())] {
        let mut s = model.solver(Tribology { mu: 0.3, wear: 1e-11 }, opts).unwrap();
        let (mut it, mut ls) = (0, 0);
        for inc in 1..=40 {
            let r = s.step(1.0, Load::Patterns(&[]), at(7e-5 * inc as f64 / 40.0)).unwrap();
            it += r.newton.iterations;
            ls += r.newton.line_search_reductions;
        }
        let (ipi, lpi) = (it as f64 / 40.0, ls as f64 / it as f64);
        eprintln!("{name}: {ipi:.2} Newton iterations per increment, {lpi:.2} line-search reductions per iteration (paper: 5 and 3)");
        // The paper's figures (Sect. 5: about 5 iterations per increment, 3 line-search
        // reductions per iteration) bound ours: the same method on the same mesh must not
        // take more (measured 3.62 and 2.19 with the paper's options, 3.95 and 0 by default).
        assert!(ipi <= 5.0 && lpi <= 3.0, "{name}: {ipi} iterations, {lpi} reductions");
    }
}

#[test]
fn nan_load_and_bad_input_leave_the_state_untouched() {
    let mut s = solver(0.3, 1e-11, SolverOptions::default());
    s.step(1.0, Load::Patterns(&[]), at(3e-5)).unwrap();
    let before = s.state().clone();
    let e = s.step(1.0, Load::Patterns(&[]), at(f64::NAN)).unwrap_err();
    assert!(matches!(&e, Error::NonFinite { key, .. } if key == "drive[0]"), "{e}");
    let e = s.step(f64::NAN, Load::Patterns(&[]), at(4e-5)).unwrap_err();
    assert_eq!(e.key(), Some("dt"), "{e}");
    let e = s.step(1.0, Load::Patterns(&[1.0]), at(4e-5)).unwrap_err();
    assert_eq!(e.key(), Some("amplitudes"), "{e}");
    let mut f = vec![0.0; s.bulk().n_dofs()];
    f[3] = f64::INFINITY;
    let e = s.step(1.0, Load::Force(&f), at(4e-5)).unwrap_err();
    assert!(matches!(&e, Error::NonFinite { key, .. } if key == "F[3]"), "{e}");
    let e = s.step(1.0, Load::Force(&[0.0; 5]), at(4e-5)).unwrap_err();
    assert_eq!(e.key(), Some("F"), "{e}");
    assert_eq!(s.state(), &before);
    let e = s.set_tribology(Tribology { mu: -0.1, wear: 0.0 }).unwrap_err();
    assert_eq!(e.key(), Some("mu"), "{e}");
    let e = s.set_tribology(Tribology { mu: 0.1, wear: -1.0 }).unwrap_err();
    assert_eq!(e.key(), Some("wear"), "{e}");
}

/// An increment that hits the iteration limit fails with a message naming the cause
/// and the worst nodes, and the state is exactly the last converged one; the same
/// increment then succeeds when the solver may cut it.
#[test]
fn iteration_limit_fails_cleanly_and_cutting_recovers() {
    let mut opts = SolverOptions::default();
    opts.newton.max_iterations = 2;
    opts.newton.tolerance = Tolerance::Relative(1e-12);
    let mut s = solver(0.3, 1e-11, opts);
    let before = s.state().clone();
    let e = s.step(1.0, Load::Patterns(&[]), at(7e-5)).unwrap_err();
    let f = e.failure().expect("a failed increment");
    assert!(
        f.kind == FailureKind::IterationLimit && f.iterations == 2 && !f.worst_nodes.is_empty(),
        "{e}"
    );
    assert_eq!(s.state(), &before);
    opts.max_cuts = 8;
    opts.newton.max_iterations = 4;
    opts.newton.tolerance = Tolerance::Relative(1e-10);
    let mut s = solver(0.3, 1e-11, opts);
    let r = s.step(1.0, Load::Patterns(&[]), at(7e-5)).unwrap();
    assert!(r.substeps > 1, "{r:?}");
    assert!(s.state().p.iter().all(|x| x.is_finite()) && s.summary().force[0] > 0.0);
}

/// A step that fails at every halving, with the most halvings allowed (`MAX_CUTS`), in a
/// thread of a 64 kB stack (a co-simulation master's workers have 512 kB): a clean
/// iteration-limit error, the state untouched, in 0.06 s. The halvings are a stack of
/// targets, so the depth does not grow with the cuts (the recursion of before, one level
/// per halving, ended a master with SIGSEGV at 6000 cuts; at 20 it also fits in 64 kB).
#[test]
fn the_most_halvings_fail_cleanly_on_a_small_stack() {
    use fretting::stepping::MAX_CUTS;
    let failing = std::thread::Builder::new().stack_size(64 << 10).spawn(|| {
        let mut opts = SolverOptions::default();
        (opts.newton.max_iterations, opts.max_cuts) = (1, MAX_CUTS);
        opts.newton.tolerance = Tolerance::Relative(1e-14);
        let mut s = solver(0.3, 0.0, opts);
        let before = s.state().clone();
        let e = s.step(1.0, Load::Patterns(&[]), at(7e-5)).unwrap_err();
        assert_eq!(e.failure().map(|f| f.kind), Some(FailureKind::IterationLimit), "{e}");
        assert_eq!(s.state(), &before);
    });
    failing.unwrap().join().expect("the failing step panicked or overflowed");
}

/// A whole-F load (as the C ABI gives it) is the same as the equivalent pattern.
#[test]
fn force_vector_and_load_pattern_agree() {
    let model = Model::punch(Profile::Flat, SMALL).unwrap();
    let mut m = model.clone();
    // A point force pushing one contact node against the flat foundation.
    let node = m.surface.nodes[60];
    let body = m.body.fe().unwrap();
    let mut force = vec![0.0; body.n_free];
    force[body.node_dofs(node)[2].unwrap()] = 1e5;
    m.patterns.push(fretting::model::LoadPattern { name: "push".into(), force: force.clone() });
    let mut a = m.solver(Tribology { mu: 0.2, wear: 0.0 }, SolverOptions::default()).unwrap();
    let mut b = m.solver(Tribology { mu: 0.2, wear: 0.0 }, SolverOptions::default()).unwrap();
    a.step(1.0, Load::Patterns(&[1.0]), at(0.0)).unwrap();
    b.step(1.0, Load::Force(&force), at(0.0)).unwrap();
    assert!(
        (a.summary().force[0] - 1e5).abs() < 1e-6 * 1e5,
        "force balance: {:?}",
        a.summary().force
    );
    for (x, y) in a.state().p.iter().zip(&b.state().p) {
        assert!((x - y).abs() <= 1e-9 * 1e5);
    }
}

/// A checkpoint taken mid-run and restored gives bit-identical continuation.
#[test]
fn checkpoint_round_trip_is_bit_identical() {
    let mut s = solver(0.3, 1e-9, SolverOptions::default());
    for k in 1..=5 {
        s.step(1.0, Load::Patterns(&[]), at(1e-5 * k as f64)).unwrap();
    }
    let bytes = s.save(&[]);
    let run_on = |s: &mut Solver| {
        for k in 6..=9 {
            s.step(1.0, Load::Patterns(&[]), at(1e-5 * k as f64)).unwrap();
        }
        s.state().clone()
    };
    let first = run_on(&mut s);
    let after_first = s.save(&[]);
    s.restore(&bytes, 0).unwrap();
    let second = run_on(&mut s);
    assert_eq!(first, second);
    assert_eq!(after_first, s.save(&[]), "the images are bit-identical too");
    assert!(s.restore(&bytes[..bytes.len() - 8], 0).is_err());
    assert_eq!(s.restore(b"garbage!garbage!", 0).unwrap_err().key(), Some("checkpoint"));
    assert_eq!(s.state(), &second, "a rejected checkpoint leaves the state untouched");
}

/// Every increment's report adds up to the state: the worn volumes to sum I_i w_i and
/// the friction works to the total, whether the increment is solved in one step, cut
/// after a failure, or refined by adaptive increments (whose checks solve more than
/// they keep: their reports counted the first try's wear and work too, 2.5 times the
/// state's here), to round-off (1e-12 relative).
#[test]
fn increment_reports_add_up_to_the_state() {
    let mut cut = SolverOptions { max_cuts: 8, ..SolverOptions::default() };
    cut.newton.max_iterations = 4;
    cut.newton.tolerance = Tolerance::Relative(1e-10);
    for (name, opts) in [
        ("one step", SolverOptions::default()),
        (
            "adaptive",
            SolverOptions {
                stepping: fretting::stepping::Stepping::Adaptive { accuracy: 0.05 },
                ..SolverOptions::default()
            },
        ),
        ("cut", cut),
    ] {
        let mut s = solver(0.3, 1e-8, opts);
        let (mut volume, mut work, mut substeps) = (0.0, 0.0, 0);
        for inc in 1..=20 {
            let phase = inc as f64 / 20.0;
            let d = 7e-5 * if phase <= 0.5 { 2.0 * phase } else { 2.0 - 2.0 * phase };
            let r = s.step(1.0, Load::Patterns(&[]), at(d.max(1e-6))).unwrap().clone();
            (volume, work, substeps) =
                (volume + r.worn_volume, work + r.dissipation, substeps + r.substeps);
        }
        assert!(
            name.starts_with("one") == (substeps == 20),
            "{name}: {substeps} substeps in 20 increments"
        );
        let (v, w) = (s.summary().worn_volume, s.state().dissipation);
        eprintln!("{name}: reports {volume:e} m^3, {work:e} J; state {v:e} m^3, {w:e} J");
        assert!(
            v > 0.0 && (volume - v).abs() <= 1e-12 * v,
            "{name}: worn volumes of the reports {volume:e}, of the state {v:e}"
        );
        assert!(
            w > 0.0 && (work - w).abs() <= 1e-12 * w,
            "{name}: friction works of the reports {work:e}, of the state {w:e}"
        );
    }
}

/// One node on K = diag(1e8, 1e8, 4e8) N/m (normal along z), I = 1e-4 m^2, mu = 0.3,
/// indented 1 um then slid 2 um: it slips, so |P_T| = mu P_n = 120 N. With the
/// augmentation parameter r = 1 I_i = 1e-4 N/m (r W_ii = 2.5e-13) Newton's test in
/// force units saw nothing of the slip: it returned P_T = 0 as converged. The
/// acceptance now judges displacements to `DISPLACEMENT_SLACK tol_f W_ii` whatever r,
/// and an increment it rejects is solved again with the force test tightened by r W_ii:
/// here that reaches Coulomb's 120 N for every penalty from r W_ii = 2.5e-13 to 1e3
/// (measured); where it cannot, the step is refused naming the penalty (the state
/// untouched). Never a wrong OK step.
#[test]
fn a_small_penalty_is_refused_or_right_never_wrong() {
    use fretting::stepping::Penalty;
    let slid = Foundation { d_n: 1e-6, d_t: 2e-6, ..Default::default() };
    let penalties = [Penalty::PerWeight(1.0), Penalty::ScaleFree(1e-9), Penalty::ScaleFree(1e-6)];
    let scale_free = [1e-3, 1e-2, 1.0, 1e3].map(Penalty::ScaleFree);
    for penalty in penalties.into_iter().chain(scale_free) {
        let mut s = one_node(1e-4, penalty, 0.0).unwrap();
        s.step(1.0, Load::Patterns(&[]), at(1e-6)).unwrap();
        match s.step(1.0, Load::Patterns(&[]), slid) {
            Ok(_) => {
                let p = &s.state().p;
                let ok = (p[0] - 400.0).abs() < 1e-6 && (p[1].hypot(p[2]) - 120.0).abs() < 1e-6;
                assert!(ok, "{penalty:?}: an OK step with P = {p:?}");
            }
            Err(e) => {
                let e = e.to_string();
                assert!(
                    e.contains("augmentation parameter") && e.contains("raise the penalty"),
                    "{e}"
                );
                assert_eq!(
                    s.state().foundation.d_t,
                    0.0,
                    "the failed step left the state as it was"
                );
            }
        }
    }
}

/// One node on K = diag(1e8, 1e8, 4e8) N/m, its normal along z, of weight `weight`,
/// mu = 0.3, Archard's `wear`.
fn one_node(
    weight: f64,
    penalty: fretting::stepping::Penalty,
    wear: f64,
) -> fretting::Result<Solver> {
    use fretting::bulk::Bulk;
    use fretting::condense::Condensation;
    use fretting::csr::{Storage, SymmetricCsr};
    let k =
        SymmetricCsr::from_raw(3, &[0, 1, 2, 3], &[0, 1, 2], &[1e8, 1e8, 4e8], Storage::Full, 0)?;
    let frame = [[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let cond = Condensation::new(
        k.matrix(),
        vec![[Some(0), Some(1), Some(2)]],
        vec![frame],
        None,
        vec![],
    )?;
    let opts = SolverOptions { penalty, ..Default::default() };
    Solver::new(Bulk::Fe(cond), vec![0.0], vec![weight], Tribology { mu: 0.3, wear }, opts)
}

/// A denormal weight (5e-324 m^2) gave an OK step with a NaN wear gap; weights below
/// `MIN_WEIGHT` (1e-30 m^2) are refused by key, and one at it gives a finite state
/// without wear; with k = 1e-12 1/Pa its pressure of 4e22 Pa would wear 4e10 m per
/// metre of slip, which is refused as heavy wear, the state untouched.
#[test]
fn weights_below_a_square_femtometre_are_refused() {
    use fretting::stepping::{Penalty, MIN_WEIGHT};
    for w in [5e-324, 1e-31, 0.0, -1.0] {
        let e = one_node(w, Penalty::Automatic, 1e-12).err().expect("refused");
        assert_eq!(e.key(), Some("weights[0]"), "{e}");
    }
    let at = Foundation { d_n: 1e-6, d_t: 2e-6, ..Default::default() };
    let mut s = one_node(MIN_WEIGHT, Penalty::Automatic, 0.0).unwrap();
    s.step(1.0, Load::Patterns(&[]), at).unwrap();
    assert!(s.state().p.iter().chain(&s.state().wear).all(|x| x.is_finite()));
    let mut s = one_node(MIN_WEIGHT, Penalty::Automatic, 1e-12).unwrap();
    let before = s.state().clone();
    let e = s.step(1.0, Load::Patterns(&[]), at).expect_err("refused");
    let kind = e.failure().map(|f| f.kind);
    assert_eq!(kind, Some(fretting::error::FailureKind::WearCoupling), "{e}");
    assert_eq!(s.state(), &before);
}

/// `one_node` pressed and slid by one step, and its checkpoint.
fn stepped_node() -> (fretting::stepping::Solver, Vec<u8>) {
    let mut s = one_node(1e-4, fretting::stepping::Penalty::Automatic, 0.0).unwrap();
    s.step(1.0, Load::Patterns(&[]), Foundation { d_n: 1e-6, d_t: 2e-6, ..Default::default() })
        .unwrap();
    let saved = s.save(&[]);
    (s, saved)
}

/// A checkpoint's checksum (its last 8 bytes) recomputed after an edit.
fn reseal(bytes: &mut [u8]) {
    let n = bytes.len() - 8;
    let sum = fretting::hash::Hasher::default().bytes(&bytes[..n]).finish();
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
}

/// A checkpoint whose bytes are sound (checksum recomputed) but whose meaning is not —
/// a negative time, friction work or normal force — is refused, the state untouched.
#[test]
fn a_checkpoint_that_no_state_could_write_is_refused() {
    let (mut s, good) = stepped_node();
    // The state's time, its friction work and node 0's P_n (after the 32-byte header:
    // time, increments, dissipation, foundation, 9 counts, 6 reals of the last step).
    for (offset, what) in [(32, "time"), (48, "friction work"), (200, "pulls on the foundation")] {
        let mut bad = good.clone();
        let v = f64::from_le_bytes(bad[offset..offset + 8].try_into().unwrap());
        assert!(v > 0.0, "{what}: the field at {offset} is {v}");
        bad[offset..offset + 8].copy_from_slice(&(-v).to_le_bytes());
        reseal(&mut bad);
        let e = s.restore(&bad, 0).expect_err(what).to_string();
        assert!(e.contains(what), "{what}: {e}");
        assert_eq!(s.save(&[]), good, "{what}: the refused checkpoint changed the state");
    }
}

/// A state Newton accepted may pull by up to its residual (`|P_n^-| <= |H|_2`; Fig. 3's
/// paper-theta tolerance leaves tens of mN): its checkpoint is read back whatever the
/// ratio to the largest force, and a pull beyond the residual is refused. The residual
/// (152 bytes in) is set to 1 N, node 0's P_n to -0.5 N and then -2 N.
#[test]
fn a_checkpoint_pulling_within_its_residual_is_read_back() {
    let (_, good) = stepped_node();
    let with = |pn: f64| {
        let mut b = good.clone();
        b[152..160].copy_from_slice(&1.0f64.to_le_bytes());
        b[200..208].copy_from_slice(&pn.to_le_bytes());
        reseal(&mut b);
        b
    };
    let mut t = one_node(1e-4, fretting::stepping::Penalty::Automatic, 0.0).unwrap();
    t.restore(&with(-0.5), 0).expect("a pull within the residual");
    assert_eq!(t.state().p[0], -0.5);
    assert_eq!(t.state().last.newton.residual, 1.0);
    let e = t.restore(&with(-2.0), 0).expect_err("a pull beyond the residual").to_string();
    assert!(e.contains("pulls on the foundation"), "{e}");
}

/// Heavy wear on one node of `one_node` (weight I = 1e-4 m^2, mu 0.3, K_n = 4e8 and K_t
/// = 1e8 N/m), pressed by d = 1 um and then slid by d_t = 1.3 um (0.1 um beyond the 1.2 um
/// its friction holds unworn), against the increment's closed form: with `kappa = k/I`,
/// `P/K_n = d - kappa P s` and `s = d_t - mu P / K_t` give `A P^2 - B P + d = 0`,
/// `A = kappa mu / K_t`, `B = 1/K_n + kappa d_t`, whose smaller root (the one that
/// continues from no wear) the solver must return to 1e-8 over k = 1e-8 ... 1e-5 1/Pa.
/// Its wear softening `psi = kappa P mu K_n / K_t` stays below 1 at every k and tends
/// to `K_n mu d / (K_t d_t)` = 0.923: the physical branch does not cross the limit the
/// solver refuses (at k = 1e-6 the larger root has psi 5.3 and a negative slip).
#[test]
fn one_node_under_heavy_wear_follows_the_closed_form_below_the_softening_limit() {
    use fretting::stepping::Penalty;
    let (kn, kt, mu, d, dt, weight) = (4e8, 1e8, 0.3, 1e-6, 1.3e-6, 1e-4);
    let press = Foundation { d_n: d, ..Default::default() };
    let slide = Foundation { d_n: d, d_t: dt, ..Default::default() };
    let mut last = 0.0;
    for j in 0..=12 {
        let k = 1e-8 * 10f64.powf(j as f64 / 4.0);
        let kappa = k / weight;
        let mut s = one_node(weight, Penalty::Automatic, k).unwrap();
        s.step(1.0, Load::Patterns(&[]), press).unwrap();
        s.step(1.0, Load::Patterns(&[]), slide).unwrap();
        let (a, b) = (kappa * mu / kt, 1.0 / kn + kappa * dt);
        let root = (b - (b * b - 4.0 * a * d).sqrt()) / (2.0 * a);
        let p_n = s.state().p[0];
        assert!((p_n / root - 1.0).abs() < 1e-8, "k = {k:e}: P_n = {p_n}, closed form {root}");
        let psi = kappa * p_n * mu * kn / kt;
        assert!(psi < 1.0 && psi > last, "k = {k:e}: psi = {psi} after {last}");
        last = psi;
    }
    let limit = kn * mu * d / (kt * dt);
    assert!((last / limit - 1.0).abs() < 2e-3, "psi {last} against its limit {limit}");
}
