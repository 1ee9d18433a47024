//! Hertz indentation of the paper's punch (Sect. 5.1, first punch): frictionless and
//! frictional, against Hertz's half-space solution, with KKT and equilibrium checks.
mod common;
use common::{contact_radius, hertz, stick_radius};
use fretting::laws::Status;
use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::state::Foundation;
use fretting::stepping::{Load, Solver, SolverOptions, Tribology};
use fretting::surface::Profile;

const DEPTH: f64 = 7e-5;

fn indent(s: &mut Solver, increments: usize, mut check: impl FnMut(&Solver)) {
    for k in 1..=increments {
        s.step(
            1.0,
            Load::Patterns(&[]),
            Foundation { d_n: DEPTH * k as f64 / increments as f64, ..Default::default() },
        )
        .unwrap();
        check(s);
    }
}

/// (force, radius, max pressure) relative errors against Hertz, quarter model.
fn errors(model: &Model, s: &Solver) -> [f64; 3] {
    let (f, a, p0) = hertz(model.body.material().contact_modulus(), 100.0, DEPTH);
    [
        s.summary().force[0] * 4.0 / f - 1.0,
        contact_radius(s, &model.surface) / a - 1.0,
        s.summary().max_pressure / p0 - 1.0,
    ]
}

/// Frictionless Hertz on the paper's mesh. Measured: force +7.98 %, radius +1.23 %,
/// maximum pressure +2.69 %. The force error is the model's, not the solver's: the
/// 1 m block with a fixed base is stiffer than a half-space (the refinement test
/// below shows it fall with the block size). Bounds: the measured values + 0.5 %.
#[test]
fn frictionless_hertz_on_the_paper_mesh() {
    let model = Model::punch(Profile::paper_punch(1).unwrap(), PunchMesh::PAPER).unwrap();
    let mut s = model.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default()).unwrap();
    indent(&mut s, 10, |_| {});
    let e = errors(&model, &s);
    eprintln!(
        "paper mesh, frictionless: force {:+.2}% radius {:+.2}% p_max {:+.2}%",
        100.0 * e[0],
        100.0 * e[1],
        100.0 * e[2]
    );
    assert!(e[0] > 0.0 && e[0] < 0.085, "force {e:?}");
    assert!(e[1].abs() < 0.018, "radius {e:?}");
    assert!(e[2].abs() < 0.032, "pressure {e:?}");
}

/// Refinement toward the half-space: the patch mesh refined 10 -> 15 -> 20 elements
/// while the block grows 1 -> 3 -> 6 m (the graded outer mesh keeps the cost down).
/// The force and pressure errors must shrink at each level, the finest within 2.5 %
/// (force) and 1.5 % (pressure), its radius within 2.5 % (the estimate from the
/// nodal pressures is only as good as the node spacing, 0.005 m of a = 0.084 m = 6 %).
#[test]
fn frictionless_hertz_refinement_study() {
    let levels = [
        PunchMesh::PAPER,
        PunchMesh { size: 3.0, patch: 15, outer: 14, depth: 24 },
        PunchMesh { size: 6.0, patch: 20, outer: 16, depth: 26 },
    ];
    let mut errs = vec![];
    for mesh in levels {
        let model = Model::punch(Profile::paper_punch(1).unwrap(), mesh).unwrap();
        let mut s =
            model.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default()).unwrap();
        indent(&mut s, 4, |_| {});
        let e = errors(&model, &s);
        eprintln!(
            "{mesh:?}: force {:+.2}% radius {:+.2}% p_max {:+.2}%",
            100.0 * e[0],
            100.0 * e[1],
            100.0 * e[2]
        );
        errs.push(e);
    }
    for q in [0, 2] {
        assert!(
            errs[1][q].abs() < errs[0][q].abs() && errs[2][q].abs() < errs[1][q].abs(),
            "error {q} does not shrink: {errs:?}"
        );
    }
    assert!(
        errs[2][0].abs() < 0.025 && errs[2][2].abs() < 0.015 && errs[2][1].abs() < 0.025,
        "{errs:?}"
    );
}

/// Frictional Hertz, mu = 0.3, 40 increments (the paper's first punch without wear)
/// on the 3 m block: KKT at every converged increment, equilibrium of the recovered
/// displacement field, a central stick zone surrounded by slip, and the load within
/// 6 % of Hertz (the frictionless load on this mesh is +2.9 %; friction adds to it).
#[test]
fn frictional_hertz_kkt_and_stick_zone() {
    let mesh = PunchMesh { size: 3.0, patch: 10, outer: 14, depth: 24 };
    // Full fields: the displacement field is recovered below.
    let model = Model {
        full_fields: true,
        ..Model::punch(Profile::paper_punch(1).unwrap(), mesh).unwrap()
    };
    let mut s = model.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default()).unwrap();
    let mut worst = fretting::stepping::Kkt::default();
    indent(&mut s, 40, |s| {
        let k = s.kkt();
        let pmax = s.state().p.iter().step_by(3).fold(0.0f64, |a, b| a.max(*b));
        // Tolerances: the Newton tolerance is |H| <= 1e-10 |P|, so forces are exact to
        // ~1e-10 pmax and gaps to ~1e-10 pmax W_ii (~1e-16 m here); we allow 1e-8.
        assert!(k.negative_pressure <= 1e-8 * pmax, "{k:?}");
        assert!(k.penetration <= 1e-12, "{k:?}");
        assert!(k.complementarity <= 1e-12, "{k:?}");
        assert!(k.friction_excess <= 1e-8 * pmax, "{k:?}");
        assert!(k.misalignment <= 1e-6, "{k:?}");
        worst.misalignment = worst.misalignment.max(k.misalignment);
    });
    eprintln!("worst misalignment at slipping nodes {:.2e}", worst.misalignment);
    let st = s.state();
    assert!(st.last.stick > 0 && st.last.slip > 0, "stick {} slip {}", st.last.stick, st.last.slip);
    // Centre sticks, the edge of the contact slips.
    assert_eq!(st.status[0], Status::Stick);
    let c = stick_radius(&s, &model.surface);
    let a = contact_radius(&s, &model.surface);
    eprintln!("frictional Hertz: c/a = {:.3} (c = {c:.4} m, a = {a:.4} m)", c / a);
    assert!(c / a > 0.2 && c / a < 0.95);
    let (f, _, _) = hertz(model.body.material().contact_modulus(), 100.0, DEPTH);
    let rel = s.summary().force[0] * 4.0 / f - 1.0;
    eprintln!("frictional Hertz load {:+.2}% of Hertz", 100.0 * rel);
    assert!(rel.abs() < 0.06);
    // Equilibrium: the full field recovered from P satisfies K u = -C^T P and its
    // contact displacements are the condensed ones.
    let u = s.displacement(&vec![0.0; s.bulk().n_dofs()]).unwrap();
    let k = model.body.fe().unwrap().stiffness().unwrap();
    let ctp = s.bulk().fe().unwrap().apply_ct(&st.p);
    let mut r = ctp.clone();
    for (j, uj) in u.iter().enumerate().take(k.ncols()) {
        for (i, v) in k.row_idx_of_col(j).zip(k.val_of_col(j)) {
            r[i] += v * uj;
        }
    }
    let scale = ctp.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(r.iter().all(|x| x.abs() <= 1e-9 * scale));
    let cu = s.bulk().fe().unwrap().apply_c(&u);
    let umax = cu.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(cu.iter().zip(&st.u).all(|(a, b)| (a - b).abs() <= 1e-10 * umax));
    // The frame resultant balances the recovered reactions: sum P_n = load on the body.
    let pn: f64 = st.p.iter().step_by(3).sum();
    assert!((pn - s.summary().force[0]).abs() <= 1e-12 * pn);
}
