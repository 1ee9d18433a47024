//! Stability cases drawn from `cargo run --release --example stability` (docs/stability.csv):
//! where the paper's method must converge, and that every failure is a clear error
//! with the state untouched, never a NaN or a panic. Scene: the paper's first punch on
//! the quarter half-space (12 x 12), mu = 0.3, 20 increments to 0.07 mm.
// The study's measured runs are the examples' (examples/common/study.rs).
use fretting_examples::study;

use fretting::error::FailureKind;
use fretting::state::Foundation;
use fretting::stepping::{Load, SolverOptions, Tribology};
use study::{half_space_punch, indentation, per_weight, Method};

const DEPTH: f64 = 7e-5;

/// The paper reports r = 1e9 ... 1e13 I_i working; ours converges on 1e8 ... 1e14 I_i
/// to the reference (scale-free r) within 1e-10, with KKT forces within 1e-8 of the
/// largest P_n (the termination test is |H|_2 <= 1e-10 |P|_2, and |P|_2 is up to
/// sqrt(169) = 13 times the largest P_n).
#[test]
fn paper_method_converges_across_its_range_of_r() {
    let model = half_space_punch(12).unwrap();
    let trib = Tribology { mu: 0.3, wear: 0.0 };
    let reference =
        indentation(&model, trib, SolverOptions::default(), DEPTH, 20, 0, None).unwrap();
    for e in 8..=14 {
        let m = indentation(
            &model,
            trib,
            Method::Paper.options(per_weight(SolverOptions::default(), 10f64.powi(e))),
            DEPTH,
            20,
            0,
            None,
        )
        .unwrap();
        assert!(m.converged, "r = 1e{e} I_i: {}", m.failure);
        assert!(
            (m.force - reference.force).abs() <= 1e-10 * reference.force,
            "r = 1e{e}: {} vs {}",
            m.force,
            reference.force
        );
        assert!(m.kkt_force <= 1e-8 && !m.non_finite, "r = 1e{e}: KKT {}", m.kkt_force);
    }
}

/// High friction, one increment for the whole indentation, 100 increments, heavy wear
/// over cycles, and a start 1e6 times the contact forces: all converge to the reference.
#[test]
fn paper_method_is_stable_where_methods_usually_fail() {
    let model = half_space_punch(12).unwrap();
    let o = Method::Paper.options(per_weight(SolverOptions::default(), 1e12));
    let reference = |mu: f64, wear: f64, incs: usize, cycles: usize| {
        indentation(
            &model,
            Tribology { mu, wear },
            SolverOptions::default(),
            DEPTH,
            incs,
            cycles,
            None,
        )
        .unwrap()
        .force
    };
    // (name, mu, wear, increments, cycles, start's multiple of the contact forces)
    type Case<'a> = (&'a str, f64, f64, usize, usize, Option<f64>);
    let cases: [Case; 5] = [
        ("mu = 5", 5.0, 0.0, 20, 0, None),
        ("1 increment", 0.3, 0.0, 1, 0, None),
        ("100 increments", 0.3, 0.0, 100, 0, None),
        ("wear 1e-8, 5 cycles", 0.3, 1e-8, 20, 5, None),
        ("far start", 0.3, 0.0, 20, 0, Some(1e6)),
    ];
    for (name, mu, wear, incs, cycles, far) in cases {
        let m = indentation(&model, Tribology { mu, wear }, o, DEPTH, incs, cycles, far).unwrap();
        assert!(m.converged, "{name}: {}", m.failure);
        let f = reference(mu, wear, incs, cycles);
        assert!((m.force - f).abs() <= 1e-9 * f, "{name}: {} vs {f}", m.force);
        assert!(m.kkt_force <= 1e-8 && !m.non_finite, "{name}: KKT {}", m.kkt_force);
    }
}

/// Outside its range (r = 1e6 and 1e16 I_i) the paper's method fails, as the paper
/// says: a NotConverged error naming the iteration limit, and the state of the last
/// converged increment, bit for bit. No method produces a NaN anywhere in the sweep.
#[test]
fn failures_are_clear_errors_with_the_state_untouched() {
    let model = half_space_punch(12).unwrap();
    for factor in [1e6, 1e16] {
        let mut s = model
            .solver(
                Tribology { mu: 0.3, wear: 0.0 },
                Method::Paper.options(per_weight(SolverOptions::default(), factor)),
            )
            .unwrap();
        let mut failed = false;
        for k in 1..=20 {
            let before = s.state().clone();
            match s.step(
                1.0,
                Load::Patterns(&[]),
                Foundation { d_n: DEPTH * (k as f64 / 20.0), ..Default::default() },
            ) {
                Ok(_) => assert!(s.state().p.iter().all(|x| x.is_finite())),
                Err(e) => {
                    assert!(
                        e.failure().is_some_and(|f| f.kind == FailureKind::IterationLimit),
                        "{e}"
                    );
                    assert_eq!(s.state(), &before, "state changed by a failed step");
                    failed = true;
                    break;
                }
            }
        }
        assert!(failed, "r = {factor:e} I_i was expected to fail");
    }
    // The sweep on a coarser grid (8 x 8): failing cases run to the iteration limit.
    let coarse = half_space_punch(8).unwrap();
    let model = &coarse;
    for method in Method::ALL {
        for factor in [1e6, 1e9, 1e12, 1e15, 1e16] {
            for mu in [0.0, 5.0] {
                let m = indentation(
                    model,
                    Tribology { mu, wear: 1e-9 },
                    method.options(per_weight(SolverOptions::default(), factor)),
                    DEPTH,
                    10,
                    1,
                    None,
                )
                .unwrap();
                assert!(!m.non_finite, "{method:?} r = {factor:e} mu = {mu}: non-finite state");
                assert!(m.converged || !m.failure.is_empty());
            }
        }
    }
}

/// The paper's predecessor formulation (projections in the equilibrium equations)
/// solves the same problem: same forces as the paper's method within 1e-9 (8 x 8 grid,
/// an indentation cycle with wear), with KKT within 1e-8.
#[test]
fn predecessor_formulation_reaches_the_same_solution() {
    let model = half_space_punch(8).unwrap();
    let trib = Tribology { mu: 0.3, wear: 1e-9 };
    let paper = indentation(
        &model,
        trib,
        Method::Paper.options(per_weight(SolverOptions::default(), 1e12)),
        DEPTH,
        20,
        1,
        None,
    )
    .unwrap();
    let pred = indentation(
        &model,
        trib,
        Method::Predecessor.options(per_weight(SolverOptions::default(), 1e12)),
        DEPTH,
        20,
        1,
        None,
    )
    .unwrap();
    assert!(paper.converged && pred.converged, "{} / {}", paper.failure, pred.failure);
    assert!(
        (paper.force - pred.force).abs() <= 1e-9 * paper.force,
        "{} vs {}",
        paper.force,
        pred.force
    );
    assert!(pred.kkt_force <= 1e-8);
}
