//! The paper's scenes from their files (Sect. 5): every file parses, the quick variants
//! run and obey the KKT conditions of eqs (2)-(3) and Archard's balance (eqs 4, 7), and
//! the block converges with no artificial support, carrying exactly Q1 times its top.
mod common;
use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::run::Run;
use fretting::scene::Scene;
use fretting::surface::Profile;
use std::path::Path;

fn scene(name: &str) -> (Scene, String) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    (Scene::parse(&text).unwrap_or_else(|e| panic!("{name}: {e}")), text)
}

#[test]
fn every_scene_file_parses() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes");
    let mut n = 0;
    for f in std::fs::read_dir(dir).unwrap() {
        let p = f.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            Scene::from_file(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert!(n >= 5, "{n} scene files");
}

#[test]
fn punch_scene_file_is_the_built_in_punch() {
    let (s, _) = scene("fig2_punch1.toml");
    let m = Model::punch(Profile::paper_punch(1).unwrap(), PunchMesh::PAPER).unwrap();
    for a in 0..3 {
        let (x, y) = (&s.model.body.fe().unwrap().mesh.axes[a], &m.body.fe().unwrap().mesh.axes[a]);
        assert_eq!(x.len(), y.len());
        assert!(x.iter().zip(y).all(|(p, q)| (p - q).abs() <= 1e-15), "axis {a}");
    }
    assert_eq!(s.model.surface.nodes, m.surface.nodes);
    assert_eq!(s.model.surface.gaps, m.surface.gaps);
    assert_eq!(s.model.body.fe().unwrap().supports, m.body.fe().unwrap().supports);
}

/// Runs a scene's quick variant, checking every increment with `check`, each increment
/// in one backward-Euler step (`fixed_steps`).
fn run_quick(name: &str, check: impl FnMut(&Run)) -> Run {
    let (_, text) = scene(name);
    run_quick_text(name, &fixed_steps(&text), check)
}

/// The scene `text` with `[solver] stepping = "fixed"` unless it chooses its stepping:
/// each increment in one backward-Euler step, so that the increment-level identities
/// (KKT at its end, Archard's law from its start's and end's forces) can be checked from
/// outside; adaptive sub-steps, the default, are checked by their own tests.
fn fixed_steps(text: &str) -> String {
    if text.contains("\nstepping = ") {
        return text.to_string();
    }
    const SOLVER: &str = "\n[solver]\n";
    match text.find(SOLVER).map(|i| i + SOLVER.len()) {
        Some(at) => format!("{}stepping = \"fixed\"\n{}", &text[..at], &text[at..]),
        None => format!("{text}{SOLVER}stepping = \"fixed\"\n"),
    }
}

/// The last increment's worn volume by Archard's law (eq. 4) under the run's wear rule
/// and contact entry, from the start's normal forces `p0`: that of the nodes in contact
/// over the whole increment, and that of the nodes that closed or opened in it, which
/// wear only a share of it.
fn archard_volumes(run: &Run, p0: &[f64]) -> (f64, f64) {
    use fretting::stepping::{Entry, WearRule};
    let (s, k) = (&run.solver, run.scene.tribology.wear);
    let (st, o) = (s.state(), s.options());
    let (mut whole, mut share) = (0.0, 0.0);
    for i in 0..s.n_nodes() {
        let (a, b) = (p0[3 * i].max(0.0), st.p[3 * i].max(0.0));
        let trapezoidal = o.wear_rule == WearRule::Trapezoidal;
        let force = if trapezoidal { 0.5 * (a + b) } else { b };
        let v = k * force * st.last_slip[i][0].hypot(st.last_slip[i][1]);
        let closed = o.entry == Entry::Interpolated && a == 0.0 && b > 0.0;
        let opened = trapezoidal && b == 0.0 && a > 0.0;
        *if closed || opened { &mut share } else { &mut whole } += v;
    }
    (whole, share)
}

/// `run_quick` on a scene's text (`name` labels the failures).
fn run_quick_text(name: &str, text: &str, mut check: impl FnMut(&Run)) -> Run {
    let s = Scene::parse(text).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut run = Run::new(s.quick().unwrap(), text).unwrap();
    let (mut archard, mut partial) = (0.0, 0.0);
    while !run.is_done() {
        let p0 = run.solver.state().p.clone();
        run.step().unwrap_or_else(|e| panic!("{name}: {e}"));
        let s = &run.solver;
        let st = s.state();
        // KKT within what the converged residual |H| allows (each row of H is at most
        // |H|): P_n >= -|H|, |P_T| <= mu P_n + |H|, penetration <= |H| / r_i.
        let res = st.last.newton.residual * (1.0 + 1e-9) + 1e-300;
        let r_min = s.laws().iter().map(|l| l.r).fold(f64::INFINITY, f64::min);
        let kkt = s.kkt();
        assert!(
            kkt.negative_pressure <= res,
            "{name} increment {}: {kkt:?}, |H| = {res}",
            st.increments
        );
        assert!(
            kkt.friction_excess <= res,
            "{name} increment {}: {kkt:?}, |H| = {res}",
            st.increments
        );
        assert!(
            kkt.penetration <= res / r_min,
            "{name} increment {}: {kkt:?}, bound {}",
            st.increments,
            res / r_min
        );
        assert!(kkt.complementarity <= res / r_min, "{name} increment {}: {kkt:?}", st.increments);
        // Archard: the increment's worn volume is k sum P_n |ū| (to round-off), P_n
        // the end's or, under the trapezoidal rule, the mean of the start's and the
        // end's; a node that closed (interpolated entry) or opened (trapezoidal rule)
        // wears a share of that (between none and all of it).
        let (here, share) = archard_volumes(&run, &p0);
        let worn = st.last.worn_volume;
        let round = 1e-12 * (here + share).max(1e-300);
        assert!(
            worn >= here - round && worn <= here + share + round,
            "{name} increment {}: worn {worn:e}, Archard {here:e} + up to {share:e}",
            st.increments
        );
        (archard, partial) = (archard + here, partial + share);
        check(&run);
    }
    let s = &run.solver;
    let (worn, round) = (s.summary().worn_volume, 1e-12 * (archard + partial).max(1e-300));
    assert!(
        worn >= archard - round && worn <= archard + partial + round,
        "{name}: worn volume {worn} vs Archard {archard} + up to {partial}"
    );
    for i in 0..s.n_nodes() {
        assert!(s.state().wear[i] >= 0.0);
        if s.state().wear[i] > 0.0 {
            assert!(s.state().slip_path[i] > 0.0, "{name}: node {i} wore without slipping");
        }
    }
    run
}

#[test]
fn fig2_punches_quick() {
    for k in 1..=3 {
        let run = run_quick(&format!("fig2_punch{k}.toml"), |_| {});
        let s = &run.solver;
        assert!(
            s.summary().force[0] > 0.0 && s.state().last.stick > 0 && s.state().last.slip > 0,
            "punch {k}"
        );
        let t = &run.totals;
        eprintln!("punch {k}: {:.2} iterations/increment, {:.2} line-search reductions/iteration (paper: 5, 3)", t.iterations as f64 / t.increments as f64, t.line_search_reductions as f64 / t.iterations as f64);
    }
}

#[test]
fn fig3_paper_quick() {
    let mut first_cycle_max = 0.0f64;
    let run = run_quick("fig3_paper.toml", |r| {
        if r.schedule.get(r.next - 1).unwrap().cycle == 1 {
            first_cycle_max = first_cycle_max.max(r.solver.summary().max_pressure);
        }
    });
    assert_eq!(run.totals.increments, 5 * 20);
    assert!(run.solver.summary().worn_volume > 0.0);
    assert!(first_cycle_max > 0.0);
}

/// Chord steps (the default, `fretting::newton::solve`) against Newton alone
/// (`solver.chord-steps = false`) on the quick Fig. 3 and Fig. 4-5 (5 cycles), both
/// against a reference of Newton alone at the relative tolerance 1e-14. Every increment
/// of every run passes `run_quick`'s KKT and Archard checks. After the first cycle
/// chord steps replace many Newton iterations (asserted: fewer than 0.6 times as many in
/// cycles 2 to 5; measured 0.37 on Fig. 3, 0.55 on the block, whose first cycles
/// differ most). At the paper's tolerance (|H| <= 0.14 N an increment, forces up to
/// 1e5 N) both runs' worn volume and largest pressure lie within 1e-4 of the reference
/// (measured: worn volume 9.3e-6 Newton alone, 2.5e-5 with chord steps on Fig. 3, below
/// 1e-7 on the block; the largest pressure within 2.5e-6): the wear sums slips whose
/// error the bound leaves at up to 6e-4 of a slowly slipping increment's. With chord
/// steps at the reference's tolerance the run is the reference's to 1e-9 (measured:
/// 1.1e-14; on the full 500 cycles of Fig. 3 the same printed digits).
#[test]
fn chord_steps_keep_the_paper_scenes_answers() {
    for name in ["fig3_paper.toml", "fig45_block.toml"] {
        let (_, text) = scene(name);
        let tight = text.replacen(
            "tolerance = { paper-theta = 1e-2 }",
            "tolerance = { relative = 1e-14 }",
            1,
        );
        let alone = |t: &str| t.replacen("[solver]\n", "[solver]\nchord-steps = false\n", 1);
        assert!(
            tight.contains("relative = 1e-14") && alone(&text).contains("chord-steps = false"),
            "{name}"
        );
        // Newton iterations after the first cycle.
        let later = |r: &Run| {
            if r.schedule.get(r.next - 1).unwrap().cycle > 1 {
                r.solver.state().last.newton.iterations
            } else {
                0
            }
        };
        let (mut with_chords, mut without) = (0, 0);
        let chord = run_quick_text(name, &text, |r| with_chords += later(r));
        let newton = run_quick_text(name, &alone(&text), |r| without += later(r));
        let reference = run_quick_text(name, &alone(&tight), |_| {});
        let tight_chord = run_quick_text(name, &tight, |_| {});
        assert_eq!(newton.totals.chord_steps + reference.totals.chord_steps, 0, "{name}");
        assert!(chord.totals.chord_steps > 0 && tight_chord.totals.chord_steps > 0 && 10 * with_chords < 6 * without, "{name}: after cycle 1 {with_chords} iterations (and {} chord steps in all) against {without}", chord.totals.chord_steps);
        let off = |r: &Run| {
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
            (
                rel(r.totals.worn_volume, reference.totals.worn_volume),
                rel(r.totals.peak_pressure.0, reference.totals.peak_pressure.0),
            )
        };
        for (what, r, bound) in [
            ("Newton alone", &newton, 1e-4),
            ("chord steps", &chord, 1e-4),
            ("chord steps at 1e-14", &tight_chord, 1e-9),
        ] {
            let (worn, peak) = off(r);
            eprintln!("{name}, {what}: {} Newton iterations, {} chord steps; worn volume {worn:.1e}, largest pressure {peak:.1e} from the reference", r.totals.iterations, r.totals.chord_steps);
            assert!(worn <= bound && peak <= bound, "{name}, {what}: worn volume {worn:e}, largest pressure {peak:e} from the reference");
        }
    }
}

/// The block is held in z by the contact alone: the condensation keeps the rigid mode,
/// and the normal contact force balances Q1 on the 0.1 x 0.1 m top at every increment
/// (1e-9 relative: the balance rows are linear and exact after a full Newton step;
/// the remaining error is the line-search fraction times round-off).
#[test]
fn fig45_block_quick_balances_q1_without_support() {
    let (s, _) = scene("fig45_block.toml");
    assert_eq!(s.model.body.rigid_modes(), 1);
    let mut worst = 0.0f64;
    let run = run_quick("fig45_block.toml", |r| {
        let step = &r.schedule.get(r.next - 1).unwrap();
        let q1 = step.to.amplitudes[0];
        let expected = q1 * 0.1 * 0.1;
        let err = (r.solver.summary().force[0] - expected).abs() / expected;
        worst = worst.max(err);
        assert!(
            err <= 1e-9,
            "increment {}: sum P_n = {} vs Q1 A = {expected}",
            step.number,
            r.solver.summary().force[0]
        );
    });
    eprintln!("block: worst relative force balance error {worst:.2e}; {:.2} iterations/increment, {:.2} line-search reductions/iteration (paper: 10, 13)", run.totals.iterations as f64 / run.totals.increments as f64, run.totals.line_search_reductions as f64 / run.totals.iterations as f64);
    let st = run.solver.state();
    assert!(st.last.stick > 0 && st.last.slip > 0, "stick {} slip {}", st.last.stick, st.last.slip);
}

/// Running-in (issue 21): a rough sphere slid to and fro wears its asperities down; at
/// the full load of every cycle the real contact area grows and the largest pressure
/// falls (towards the smooth sphere's), with KKT and Archard's balance checked at every
/// increment (`run_quick`).
#[test]
fn running_in_of_a_rough_sphere_quick() {
    use fretting::summary::Topography;
    let mut full_load: Vec<(f64, f64)> = vec![];
    let mut topography: Vec<Topography> = vec![];
    let run = run_quick("running_in.toml", |r| {
        let s = r.solver.summary();
        // The end of the indentation, and of each cycle's first ramp (at +2 um).
        let step = &r.schedule.get(r.next - 1).unwrap();
        if step.ramp_end && step.ramp == 0 {
            full_load.push((s.contact_area, s.max_pressure));
            topography.push(Topography::of(&r.scene.model.surface, r.solver.state(), &s));
        }
    });
    // The asperities' contact falls into several clusters, and wearing them down lowers
    // the rms of the worn surface every cycle (over 20 cycles the clusters merge from 4
    // to 2 and the rms, scar included, falls to cycle 9, then rises as the scar deepens:
    // `fretting run examples/scenes/running_in.toml`, history.csv).
    assert!(topography[1].clusters >= 2, "{topography:?}");
    for w in topography[1..].windows(2) {
        assert!(
            w[1].worn_rms < w[0].worn_rms,
            "the worn surface's rms must fall in the first cycles: {topography:?}"
        );
    }
    assert_eq!(full_load.len(), 6, "the indentation and 5 cycles");
    for w in full_load.windows(2) {
        assert!(
            w[1].0 > w[0].0 && w[1].1 < w[0].1,
            "area must grow and the peak pressure fall: {full_load:?}"
        );
    }
    assert!(run.solver.summary().worn_volume > 0.0);
}

/// Force control (issue 17): the rig holds the normal force while the foundation
/// oscillates; every increment carries the prescribed force (to 1e-9), and the
/// foundation's approach grows as the surface wears (at every cycle's end).
#[test]
fn force_controlled_fretting_quick() {
    let mut approach_at_cycle_end: Vec<f64> = vec![];
    let run = run_quick("force_controlled_fretting.toml", |r| {
        let step = &r.schedule.get(r.next - 1).unwrap();
        let target = step.to.force[0].expect("the normal direction is force-driven");
        let f = r.solver.summary().force[0];
        assert!(
            (f - target).abs() <= 1e-9 * 9e5,
            "increment {}: P = {f}, prescribed {target}",
            step.number
        );
        if step.cycle_end {
            approach_at_cycle_end.push(r.solver.state().foundation.d_n);
        }
    });
    assert_eq!(approach_at_cycle_end.len(), 6, "the indentation ramp and 5 cycles");
    assert!(
        approach_at_cycle_end.windows(2).all(|w| w[1] > w[0]),
        "the approach must grow with wear: {approach_at_cycle_end:?}"
    );
    assert!(run.solver.summary().worn_volume > 0.0);
}

/// The ball-on-flat rig (steel ball on an aluminium flat, both elastic, 50 N dead
/// weight, +-10 um stroke, mu = 0.6, wear), quick (5 cycles): every increment carries
/// the prescribed force (to 1e-9); after the indentation the largest pressure is
/// Hertz's p0 with both bodies' E* (692 MPa) within 5 % (25 um spacing, 7 nodes over
/// the contact radius: the discrete peak lies below the smooth one); the sliding is
/// gross, so each cycle dissipates between 0.6 and 1 times 4 mu P times the stroke
/// amplitude (the elastic part of the stroke does not slide); the scar grows.
#[test]
fn ball_on_flat_quick() {
    use fretting::analytic::Hertz;
    let mut dissipation_at_cycle_end: Vec<f64> = vec![];
    let mut p0_seen = None;
    let run = run_quick("ball_on_flat.toml", |r| {
        let step = &r.schedule.get(r.next - 1).unwrap();
        let target = step.to.force[0].expect("the normal direction is force-driven");
        let sum = r.solver.summary();
        assert!(
            (sum.force[0] - target).abs() <= 1e-9 * 25.0,
            "increment {}: P = {}, prescribed {target}",
            step.number,
            sum.force[0]
        );
        if r.next == 10 {
            p0_seen = Some(sum.max_pressure);
        }
        if step.cycle_end {
            dissipation_at_cycle_end.push(sum.dissipation_total);
        }
    });
    let e_star = 1.0 / ((1.0 - 0.33f64.powi(2)) / 70e9 + (1.0 - 0.3f64.powi(2)) / 210e9);
    let hertz = Hertz::loaded(e_star, 0.01, 50.0);
    let p0 = p0_seen.expect("the indentation ramp");
    eprintln!(
        "ball on flat: p0 {p0:.4e} Pa (Hertz with E* = {e_star:.4e} Pa: {:.4e}, {:+.2} %)",
        hertz.max_pressure,
        100.0 * (p0 / hertz.max_pressure - 1.0)
    );
    assert!((p0 / hertz.max_pressure - 1.0).abs() < 0.05);
    let per_cycle: Vec<f64> = dissipation_at_cycle_end.windows(2).map(|w| w[1] - w[0]).collect();
    let gross = 4.0 * 0.6 * 25.0 * 1e-5;
    eprintln!(
        "dissipation per cycle (modelled half) {per_cycle:?} J, 4 mu P delta = {gross:.4e} J"
    );
    assert!(per_cycle.iter().all(|e| *e > 0.6 * gross && *e < gross), "{per_cycle:?}");
    assert!(run.solver.summary().worn_volume > 0.0);
}

/// The cylinder-on-flat rig (R = 10 mm, L = 1 mm, both bodies steel, 70 N, +-5 um,
/// mu = 0.6, wear), quick (5 cycles): every increment carries the prescribed force (to
/// 1e-9); after the indentation the pressure at mid-length's centre lies between 0.85
/// and 1 of Hertz's line-contact p0 under the mean P / L (measured 0.90: the sharp ends
/// carry more than the middle, whose load per unit length is about 0.84 P / L,
/// `tests/halfspace.rs`, so p0 there is about sqrt(0.84) = 0.92 of it); the sliding is
/// gross, each cycle dissipating between 0.6 and 1 times 4 mu P delta.
#[test]
fn cylinder_on_flat_quick() {
    use fretting::analytic::HertzLine;
    let (mut centre, mut dissipation_at_cycle_end) = (None, vec![]);
    let run = run_quick("cylinder_on_flat.toml", |r| {
        let step = &r.schedule.get(r.next - 1).unwrap();
        let sum = r.solver.summary();
        let target = step.to.force[0].expect("the normal direction is force-driven");
        assert!((sum.force[0] - target).abs() <= 1e-9 * 35.0, "increment {}", step.number);
        if r.next == 10 {
            let st = &r.scene.model.surface.st;
            let i = (0..st.len()).find(|&i| st[i] == [0.0, 0.0]).expect("a node at the centre");
            centre = Some(r.solver.pressure()[i]);
        }
        if step.cycle_end {
            dissipation_at_cycle_end.push(sum.dissipation_total);
        }
    });
    let e_star = 0.5 * 210e9 / (1.0 - 0.3f64 * 0.3);
    let p0 = HertzLine::loaded(e_star, 0.01, 70.0 / 1e-3).max_pressure;
    let ratio = centre.expect("the indentation ramp") / p0;
    eprintln!("cylinder on flat: centre pressure {ratio:.3} of the line contact's p0 {p0:.4e} Pa");
    assert!(ratio > 0.85 && ratio < 1.0, "{ratio}");
    let per_cycle: Vec<f64> = dissipation_at_cycle_end.windows(2).map(|w| w[1] - w[0]).collect();
    let gross = 4.0 * 0.6 * 35.0 * 5e-6;
    assert!(
        per_cycle.iter().all(|e| *e > 0.6 * gross && *e < gross),
        "{per_cycle:?} against {gross}"
    );
    assert!(run.solver.summary().worn_volume > 0.0);
}

/// Heavy wear below the softening limit: Fig. 3 at k = 3e-8 1/Pa, three times the
/// paper's accelerated wear (wear softening up to 0.92 over the 500 cycles of the main
/// job's stepping; `Solver::softening`), runs and passes every check of `run_quick`
/// (KKT, Archard).
#[test]
fn fig3_at_three_times_the_wear_converges_quick() {
    let (_, text) = scene("fig3_paper.toml");
    let heavy = text.replace("wear = 1e-8 ", "wear = 3e-8 ");
    assert!(heavy.contains("wear = 3e-8 "));
    let run = run_quick_text("fig3 at k = 3e-8", &fixed_steps(&heavy), |_| {});
    assert!(run.solver.summary().worn_volume > 0.0);
}

/// Fig. 3 at ten times the paper's wear (k = 1e-7 1/Pa) is refused in the first loading
/// (increment 4): a slipping node's wear softening passes 1, where the increment's
/// solution stops being unique (measured: three Newton formulations with the same
/// solutions gave worn volumes 7 % apart past it, docs/method.md). The error says so
/// (`FailureKind::WearCoupling`, the wear per unit slip within 1 % of k times the
/// pressure the message gives, the softening above 1, a wear coefficient below the
/// limit) and what to change, and the state is the last converged one, bit for bit.
#[test]
fn fig3_at_ten_times_the_wear_is_refused_naming_the_wear_softening() {
    use fretting::error::FailureKind;
    let (_, text) = scene("fig3_paper.toml");
    let heavy = text.replace("wear = 1e-8 ", "wear = 1e-7 ");
    assert!(heavy.contains("wear = 1e-7 "));
    let mut r = Run::new(Scene::parse(&heavy).unwrap(), &heavy).unwrap();
    let e = loop {
        let before = r.solver.state().clone();
        match r.step() {
            Ok(_) => continue,
            Err(e) => {
                assert_eq!(r.solver.state(), &before, "a failed increment changed the state");
                break e;
            }
        }
    };
    let f = e.failure().expect("a Newton failure");
    assert_eq!((f.kind, f.increment), (FailureKind::WearCoupling, Some(4)), "{e}");
    let message = e.to_string();
    assert!(message.contains("--jump"), "{message}");
    let number = |after: &str| -> f64 {
        let rest = &message[message.find(after).unwrap() + after.len()..];
        rest.split([' ', ')', ',']).next().unwrap().parse().unwrap()
    };
    let (per_slip, pressure) = (number(" wears "), number("(pressure "));
    assert!((per_slip / (1e-7 * pressure) - 1.0).abs() < 0.01, "{message}");
    assert!(number("wear softening is ") > 1.0, "{message}");
    let lower = number("coefficient below about ");
    assert!(lower > 1e-8 && lower < 1e-7, "{message}");
}

/// Cycle jumping (`fretting::jump`, `RunOptions::jump`) on Fig. 3 shortened to 100
/// cycles (k = 1e-8, outputs every 50): against the run of every cycle, the worn volume
/// and the largest wear gap after 100 cycles are within 1 % at the tolerances 3e-2 and
/// 1e-2 (measured 0.13 % and 0.11 %, 32 and 44 of 100 cycles computed, one jump taken
/// back at 3e-2), the error shrinks at 1e-3 (0.022 %, 67 computed), and the jumped runs
/// compute fewer cycles. (The tolerance bounds each jump's estimated error
/// relative to the largest wear gap; errors add over the jumps, so the bound is not a
/// bound on the final error, which the test measures.)
#[test]
fn cycle_jumping_error_shrinks_with_the_tolerance() {
    let (_, text) = scene("fig3_paper.toml");
    let text = text.replace("repeat = 500", "repeat = 100");
    let run = |jump: Option<f64>| {
        let mut r = Run::new(Scene::parse(&text).unwrap(), &text).unwrap();
        let dir =
            std::env::temp_dir().join(format!("fretting-jump-{}-{:?}", std::process::id(), jump));
        r.execute(
            &dir,
            &fretting::run::RunOptions { replace: true, jump: jumping(jump), ..Default::default() },
            &mut |_, _| {},
        )
        .unwrap();
        // The history holds the computed cycles once each, in order: a check cycle
        // whose jump was taken back leaves no rows (nor snapshots).
        let history = std::fs::read_to_string(dir.join("history.csv")).unwrap();
        let cycles: Vec<usize> = history
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect();
        assert!(
            cycles.windows(2).all(|c| c[0] <= c[1]),
            "jump {jump:?}: the history's cycles go back"
        );
        assert_eq!(
            cycles.len(),
            20 * (r.scene.program.cycles() - r.jumping.jumped),
            "jump {jump:?}: rows other than the computed cycles'"
        );
        // The run's totals are those of the rows kept: of the computed cycles, none of
        // a check cycle taken back.
        let names: Vec<&str> = history.lines().next().unwrap().split(',').collect();
        let column = |name: &str| -> Vec<f64> {
            let at = names.iter().position(|n| *n == name).unwrap();
            history
                .lines()
                .skip(1)
                .map(|l| l.split(',').nth(at).unwrap().parse().unwrap())
                .collect()
        };
        let t = &r.totals;
        let worn: f64 = column(fretting::output::column::WORN_VOLUME_INCREMENT).iter().sum();
        assert!(
            (worn - t.worn_volume).abs() <= 1e-9 * worn,
            "jump {jump:?}: worn increment by increment {:e}, the rows' sum {worn:e}",
            t.worn_volume
        );
        let top = |name: &str| column(name).iter().fold(0.0f64, |m, v| m.max(*v));
        let (force, pressure) = (
            top(fretting::output::column::NORMAL_FORCE),
            top(fretting::output::column::MAX_PRESSURE),
        );
        assert!(
            (t.peak_force.0 - force).abs() <= 1e-9 * force && t.peak_pressure.0 == pressure,
            "jump {jump:?}: the run's peaks {:?} {:?}, the rows' {force:e} {pressure:e}",
            t.peak_force,
            t.peak_pressure
        );
        let snapshots = std::fs::read_to_string(dir.join("snapshots.csv")).unwrap();
        assert_eq!(
            snapshots.lines().count(),
            1 + 2 * 3,
            "jump {jump:?}: snapshots of cycles 1, 50, 100 (both ramps)\n{snapshots}"
        );
        std::fs::remove_dir_all(&dir).ok();
        let s = r.solver.summary();
        eprintln!("jump {jump:?}: {} jumps taken back", r.jumping.rejected);
        (s.worn_volume, s.max_wear, r.scene.program.cycles() - r.jumping.jumped, r.jumping.rejected)
    };
    let (v, w, n, _) = run(None);
    assert_eq!(n, 100);
    let mut last = f64::INFINITY;
    let mut taken_back = 0;
    for tol in [3e-2, 1e-2, 1e-3] {
        let (vj, wj, nj, rejected) = run(Some(tol));
        taken_back += rejected;
        let err = ((vj - v) / v).abs().max(((wj - w) / w).abs());
        eprintln!("jump tolerance {tol:e}: {nj} of 100 cycles computed, worn volume {vj:.6e} (full {v:.6e}), max wear gap {wj:.6e} (full {w:.6e}), error {err:.2e}");
        assert!(nj < 100, "tolerance {tol}: no cycle jumped");
        assert!(err <= 1e-2, "tolerance {tol}: error {err:e}");
        assert!(
            err < last,
            "tolerance {tol}: error {err:e} not below the looser tolerance's {last:e}"
        );
        last = err;
    }
    assert!(taken_back > 0, "no jump taken back: the history's and totals' take-back untested");
}

/// The README's main job, `fig3_wear_cycles.toml` as it is (fixed steps of 50 increments
/// per cycle, the scene defaults' interpolated entry and trapezoidal rule, its own cycle
/// jumps of tolerance 2e-2), ends within 2 % of the worn volume that the paper's mesh
/// converges to in time, 9.87e-8 m^3 (fixed steps of 160, 320 and 640 increments per
/// cycle give 9.786, 9.836 and 9.858e-8, differences shrinking by 0.43 per doubling:
/// docs/time-study.md), computing under a third of its cycles, and its summary warns of
/// nothing; so does the same scene under adaptive stepping, the default (measured: fixed
/// -0.9 %, 72 of 500 cycles; adaptive +0.12 %, 66 cycles); the paper's own stepping
/// (`fig3_paper.toml`) is +33 %.
#[test]
fn the_main_job_is_converged_in_time() {
    let (_, text) = scene("fig3_wear_cycles.toml");
    let adaptive = text.replace("stepping = \"fixed\"\n", "");
    assert_ne!(adaptive, text, "the main job no longer says stepping = \"fixed\"");
    for (t, tag) in [(&text, "fixed"), (&adaptive, "adaptive")] {
        let mut r = Run::new(Scene::parse(t).unwrap(), t).unwrap();
        let dir =
            std::env::temp_dir().join(format!("fretting-main-job-{tag}-{}", std::process::id()));
        let opts = fretting::run::RunOptions { replace: true, ..Default::default() };
        r.execute(&dir, &opts, &mut |_, _| {}).unwrap();
        let summary = std::fs::read_to_string(dir.join("summary.txt")).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        let v = r.solver.summary().worn_volume;
        let computed = r.scene.program.cycles() - r.jumping.jumped;
        eprintln!("main job, {tag} steps: worn volume {v:.6e} m^3 ({:+.2} % from 9.87e-8), {computed} of 500 cycles computed", 100.0 * (v / 9.87e-8 - 1.0));
        assert!((v / 9.87e-8 - 1.0).abs() < 0.02, "{tag}: worn volume {v:e}");
        assert!(computed < 500 / 3, "{tag}: {computed} cycles computed");
        assert!(!summary.contains("warning"), "the main job ({tag}) warns:\n{summary}");
    }
}

/// `--jump TOL` for `Some(TOL)`, `--jump off` for `None`.
fn jumping(jump: Option<f64>) -> fretting::run::JumpChoice {
    jump.map_or(fretting::run::JumpChoice::Off, fretting::run::JumpChoice::Tolerance)
}

/// The scene `text` run to its end in a temporary folder (named by `tag`) with `--jump`
/// at `jump`: the worn volume (m^3), the largest wear gap (m) and the cycles computed.
fn jumped_run(text: &str, tag: &str, jump: Option<f64>) -> (f64, f64, usize) {
    let mut r = Run::new(Scene::parse(text).unwrap(), text).unwrap();
    let dir =
        std::env::temp_dir().join(format!("fretting-jump-{tag}-{}-{:?}", std::process::id(), jump));
    let opts =
        fretting::run::RunOptions { replace: true, jump: jumping(jump), ..Default::default() };
    r.execute(&dir, &opts, &mut |_, _| {}).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let s = r.solver.summary();
    (s.worn_volume, s.max_wear, r.scene.program.cycles() - r.jumping.jumped)
}

/// Cycle jumps whose error is what the tolerance says, on the half-space fretting-wear
/// scene (200 cycles of heavy running-in wear): against the run of every cycle, the worn
/// volume and the largest wear gap after 200 cycles are within the tolerance at 1e-2
/// and 1e-3 (measured 6.6e-4 and 3.1e-5: the jumps neither start in running-in nor wear
/// the re-equilibration of a jumped state; before, +27 % at every tolerance).
#[test]
fn cycle_jumps_on_a_running_in_surface_stay_within_their_tolerance() {
    // The increment's own statuses: the probe of the instant after changes no force,
    // slip or wear, and would take more than half of this test's time.
    let (_, text) = scene("halfspace_fretting_wear.toml");
    let text = text.replacen("[solver]\n", "[solver]\nstatuses = \"increment\"\n", 1);
    assert!(text.contains("statuses = \"increment\""));
    let run = |jump: Option<f64>| jumped_run(&text, "hs", jump);
    let (v, w, n) = run(None);
    assert_eq!(n, 200);
    for tol in [1e-2, 1e-3] {
        let (vj, wj, nj) = run(Some(tol));
        let err = ((vj - v) / v).abs().max(((wj - w) / w).abs());
        eprintln!("jump tolerance {tol:e}: {nj} of 200 cycles computed, error {err:.2e}");
        assert!(nj < 200, "tolerance {tol}: no cycle jumped");
        assert!(err <= tol, "tolerance {tol}: error {err:e}");
    }
}

/// Cycle jumps on random fretting scenes: a sphere on a half-space (13 x 7 nodes of the
/// half model) indented 40-80 µm, then 60 cycles of ±3-12 µm tangential motion, mu
/// 0.2-0.6, k 5e-10 to 4e-9 1/Pa (running-in to gross wear), `--jump` at 1e-2 or 1e-3.
/// Against every cycle computed, the worn volume and the largest wear gap at the end
/// stay within `FACTOR` times the tolerance. A jump's estimate bounds its own error
/// relative to the largest wear gap and errors add over the jumps; `FACTOR` = 3 allows
/// for that (measured over the seeds 20261224 and 1 to 4, 30 cases: at most 0.88 of the
/// tolerance, 0.12 on the default seed; the eprintln gives each case's).
/// Seeded: `FRETTING_JUMP_SEED` (default fixed), printed.
#[test]
fn random_cycle_jumps_stay_within_a_small_multiple_of_their_tolerance() {
    const FACTOR: f64 = 3.0;
    let seed: u64 =
        std::env::var("FRETTING_JUMP_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(20261224);
    eprintln!("FRETTING_JUMP_SEED={seed}");
    let (_, base) = scene("halfspace_fretting_wear.toml");
    let mut rng = common::Rng(seed);
    let mut worst: f64 = 0.0;
    for case in 0..6 {
        let (d, a) = (rng.range(4e-5, 8e-5), rng.range(3e-6, 1.2e-5));
        let (mu, k) = (rng.range(0.2, 0.6), 10f64.powf(rng.range(-9.3, -8.4)));
        let tol = if rng.chance(0.5) { 1e-2 } else { 1e-3 };
        let text = base
            .replace("elements = [24, 12]", "elements = [12, 6]")
            .replace("indentation = 7e-5", &format!("indentation = {d:e}"))
            .replace("tangential = [1.2e-5, 0.0]", &format!("tangential = [{a:e}, 0.0]"))
            .replace("tangential = [-1.2e-5, 0.0]", &format!("tangential = [{:e}, 0.0]", -a))
            .replace("mu = 0.3", &format!("mu = {mu}"))
            .replace("wear = 2e-9", &format!("wear = {k:e}"))
            .replace("repeat = 200", "repeat = 60")
            .replace("every = 50", "every = 30");
        let run = |jump: Option<f64>| jumped_run(&text, &format!("random-{case}"), jump);
        let ((v, w, _), (vj, wj, n)) = (run(None), run(Some(tol)));
        let err = ((vj - v) / v).abs().max(((wj - w) / w).abs());
        eprintln!("case {case}: d {d:.2e} m, ±{a:.2e} m, mu {mu:.2}, k {k:.2e} 1/Pa, jump {tol:e}: {n} of 60 cycles computed, error {err:.2e} ({:.2} of the tolerance)", err / tol);
        assert!(
            err <= FACTOR * tol,
            "seed {seed}, case {case}: error {err:e} at tolerance {tol:e}"
        );
        worst = worst.max(err / tol);
    }
    eprintln!("worst error over tolerance: {worst:.2}");
}

/// `--until-steady 1e-3` on Fig. 3 stops only where the state is steady: from the
/// declared cycle to cycle 500 the largest pressure of a cycle and the wear per cycle
/// change by less than 5 % (measured: declared at cycle 488, 0.6 % and 1.0 %; before,
/// one cycle's change under 1e-3 declared cycle 370, with 8.1 % and 26 % still to come).
#[test]
fn a_steady_state_is_steady_to_the_end_of_the_program() {
    let (_, text) = scene("fig3_paper.toml");
    let run = |until_steady: Option<f64>| {
        let mut r = Run::new(Scene::parse(&text).unwrap(), &text).unwrap();
        let dir = std::env::temp_dir().join(format!(
            "fretting-steady-{}-{:?}",
            std::process::id(),
            until_steady
        ));
        let opts = fretting::run::RunOptions { replace: true, until_steady, ..Default::default() };
        r.execute(&dir, &opts, &mut |_, _| {}).unwrap();
        let history = std::fs::read_to_string(dir.join("history.csv")).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        let names: Vec<&str> = history.lines().next().unwrap().split(',').collect();
        let at = |name: &str| names.iter().position(|n| *n == name).unwrap();
        let (cycle, pressure, worn) = (
            at(fretting::output::column::CYCLE),
            at(fretting::output::column::MAX_PRESSURE),
            at(fretting::output::column::WORN_VOLUME),
        );
        // Per cycle: its largest pressure and the worn volume at its end.
        let mut per_cycle = std::collections::BTreeMap::<usize, (f64, f64)>::new();
        for l in history.lines().skip(1) {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
            let e = per_cycle.entry(v[cycle] as usize).or_insert((0.0, 0.0));
            *e = (e.0.max(v[pressure]), v[worn]);
        }
        (r.steady.map(|s| s.cycle), per_cycle)
    };
    let (steady, _) = run(Some(1e-3));
    let (_, full) = run(None);
    let last = *full.keys().last().unwrap();
    let s = steady.expect("no steady state declared (measured: cycle 488)");
    assert!(s < last, "declared at the program's last cycle {s}");
    let rate = |c: usize| full[&c].1 - full[&(c - 1)].1;
    let dp = (full[&last].0 / full[&s].0 - 1.0).abs();
    let dr = (rate(last) / rate(s) - 1.0).abs();
    eprintln!("steady at cycle {s}: to cycle {last} the pressure changes {dp:.2e}, the wear per cycle {dr:.2e}");
    assert!(dp < 0.05 && dr < 0.05, "steady at {s}: {dp:e} {dr:e}");
}

/// A jumped run stopped in a check cycle resumes from before that cycle's jump (Fig. 3
/// shortened to 100 cycles, `--jump 1e-2`, stopped 5 increments into its third check
/// cycle): the resumed history holds the cycle after the last computed one before the
/// jump (jumped over before the stop, computed again after it) and no row of the check
/// cycle's start, and the run ends within 1 % of the uninterrupted jumped run's worn
/// volume (both under the error control; measured 2.0e-4: stopped in cycle 9, jumped to
/// from 7). Before, the resumed run took the jump unchecked (stopped in the first check
/// cycle, 3: cycle 2 never computed, +0.76 %). The jump counts go on
/// across the resume: the cycles jumped over are those without rows (before, the
/// summary counted only the resumed part's jumps).
#[test]
fn a_jumped_run_stopped_in_a_check_cycle_resumes_from_before_its_jump() {
    let (_, text) = scene("fig3_paper.toml");
    let text = text.replace("repeat = 500", "repeat = 100");
    let dir = |name: &str| {
        std::env::temp_dir().join(format!("fretting-jump-resume-{}-{name}", std::process::id()))
    };
    let jump = Some(1e-2);
    let execute = |out: &Path, opts: fretting::run::RunOptions| {
        let mut r = Run::new(Scene::parse(&text).unwrap(), &text).unwrap();
        r.execute(out, &opts, &mut |_, _| {}).unwrap();
        let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
        let cycles: Vec<usize> = history
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect();
        // The counts (kept across the resume) say which cycles were computed.
        if r.is_done() {
            assert_eq!(
                cycles.len(),
                20 * (100 - r.jumping.jumped),
                "{opts:?}: {} cycles jumped over, {} rows",
                r.jumping.jumped,
                cycles.len()
            );
        }
        (r.solver.summary().worn_volume, cycles)
    };
    let whole = dir("whole");
    let (volume, cycles) = execute(
        &whole,
        fretting::run::RunOptions { replace: true, jump: jumping(jump), ..Default::default() },
    );
    // The third check cycle: the cycle after the third gap in the history's cycles.
    let (before, check) = cycles
        .windows(2)
        .map(|c| (c[0], c[1]))
        .filter(|(a, b)| *b > a + 1)
        .nth(2)
        .expect("three jumps");
    let part = dir("part");
    execute(
        &part,
        fretting::run::RunOptions {
            replace: true,
            jump: jumping(jump),
            stop_after: Some(20 * (check - 1) + 5),
            ..Default::default()
        },
    );
    let (resumed, cycles) = execute(
        &part,
        fretting::run::RunOptions { resume: true, jump: jumping(jump), ..Default::default() },
    );
    let rows = |c: usize| cycles.iter().filter(|x| **x == c).count();
    eprintln!("jumped from cycle {before} to the check cycle {check}, stopped in it; resumed: rows of cycle {}: {}, worn volume {resumed:.6e} against {volume:.6e} uninterrupted", before + 1, rows(before + 1));
    assert!(
        cycles.windows(2).all(|c| c[0] <= c[1]),
        "the resumed history's cycles go back: {cycles:?}"
    );
    assert_eq!(rows(before + 1), 20, "the cycle after {before} is not computed again after the stop in check cycle {check}: {cycles:?}");
    assert!(
        rows(check) == 0 || rows(check) == 20,
        "a partial check cycle {check} kept: {cycles:?}"
    );
    assert!(
        ((resumed - volume) / volume).abs() < 1e-2,
        "resumed {resumed:e}, uninterrupted {volume:e}"
    );
    for d in [whole, part] {
        std::fs::remove_dir_all(d).ok();
    }
}

/// A paper scene's text without its contact entry and wear rule (the defaults then).
fn without_paper_rules(text: &str) -> String {
    let rules = "contact-entry = \"increment\"\nwear-rule = \"implicit\"\n";
    assert!(text.contains(rules), "the paper scene no longer sets its entry and rule");
    text.replace(rules, "")
}

/// Adaptive increments (`[solver] stepping = "adaptive"`, `accuracy`): Fig. 3
/// shortened to 5 cycles of 20 increments (interpolated entry, trapezoidal rule), each
/// increment sub-divided until step doubling agrees within the accuracy (every cycle
/// checked here, `CHECK_EVERY` being 8). Against the same scene with 160 fixed
/// increments per cycle, the worn volume's error falls with the accuracy and stays
/// below it (the estimate is per increment and errors add: the bound is the
/// accuracy itself; measured in the eprintln).
#[test]
fn adaptive_increments_error_falls_with_the_accuracy() {
    let text = without_paper_rules(&scene("fig3_paper.toml").1);
    let cycles = |n: usize, accuracy: Option<f64>| {
        let rules = "contact-entry = \"interpolated\"\nwear-rule = \"trapezoidal\"";
        let stepping = accuracy.map_or("\nstepping = \"fixed\"".to_string(), |a| {
            format!("\nstepping = \"adaptive\"\naccuracy = {a}")
        });
        let t = text
            .replace("stepping = \"fixed\"\n", "")
            .replace("repeat = 500", "repeat = 5")
            .replace("increments = 10, indentation", &format!("increments = {n}, indentation"))
            .replace(
                "tolerance = { paper-theta = 1e-2 }",
                &format!("tolerance = {{ paper-theta = 1e-2 }}\n{rules}{stepping}"),
            );
        let mut r = Run::new(Scene::parse(&t).unwrap(), &t).unwrap();
        while !r.is_done() {
            r.step().unwrap();
        }
        (r.solver.summary().worn_volume, r.totals.substeps)
    };
    let (reference, _) = cycles(80, None);
    let (fixed, _) = cycles(10, None);
    let fixed_error = ((fixed - reference) / reference).abs();
    for accuracy in [0.3, 0.1, 0.03, 0.01] {
        let (v, substeps) = cycles(10, Some(accuracy));
        let err = ((v - reference) / reference).abs();
        eprintln!("accuracy {accuracy}: worn volume {v:.6e} against {reference:.6e} (160 increments per cycle), error {err:.2e} (fixed 20 increments: {fixed_error:.2e}), {substeps} sub-steps for 100 increments");
        assert!(err < accuracy, "accuracy {accuracy}: error {err:e}");
    }
}

/// `[solver] contact-entry = "interpolated"`: a node that closes during an increment
/// wears only over the share after it touches. Fig. 3 shortened to 5 cycles: against
/// the paper's rule at 160 increments per cycle, the worn volume's error at the paper's
/// 20 falls to less than half, and at 160 both rules agree within 1 % (measured: +14.7 %
/// with the paper's rule, +5.3 % interpolated; 0.17 % apart at 160; after 20 cycles
/// +9.6 % and +0.4 %).
#[test]
fn interpolated_contact_entry_removes_most_of_the_time_step_error() {
    let text = without_paper_rules(&scene("fig3_paper.toml").1);
    let worn = |n: usize, entry: &str| {
        let t = text
                        .replace("repeat = 500", "repeat = 5")
            .replace("increments = 10, indentation", &format!("increments = {n}, indentation"))
            .replace(
                "tolerance = { paper-theta = 1e-2 }",
                &format!("tolerance = {{ paper-theta = 1e-2 }}\ncontact-entry = \"{entry}\"\nwear-rule = \"implicit\""),
            );
        let mut r = Run::new(Scene::parse(&t).unwrap(), &t).unwrap();
        while !r.is_done() {
            r.step().unwrap();
        }
        r.solver.summary().worn_volume
    };
    let reference = worn(80, "increment");
    let error = |v: f64| (v - reference) / reference;
    let (paper, interpolated, fine) = (
        error(worn(10, "increment")),
        error(worn(10, "interpolated")),
        error(worn(80, "interpolated")),
    );
    eprintln!("worn volume after 5 cycles against {reference:.6e} m^3 (the paper's rule, 160 increments per cycle): at 20 increments per cycle {paper:+.4} (the paper's rule), {interpolated:+.4} (interpolated); interpolated at 160: {fine:+.4}");
    assert!(
        interpolated.abs() < 0.5 * paper.abs(),
        "paper's rule {paper:+.4}, interpolated {interpolated:+.4}"
    );
    assert!(fine.abs() < 0.01, "the rules differ by {fine:+.4} at 160 increments per cycle");
}

/// Withdrawn to zero indentation, the worn punch touches nowhere: the increment's data
/// close no node, P = 0 solves it exactly and it takes no Newton iteration. From the
/// last forces instead, the FFT half-space's Krylov directions (with the trapezoidal
/// rule) chased P -> 0 against a bound relative to |P| for 30 iterations and refused the
/// result for a P_n of -6e-166 N.
#[test]
fn withdrawal_to_zero_indentation_opens_every_node_at_once() {
    for compliance in ["fft", "dense"] {
        let text = format!(
            "title = \"withdrawal\"\n[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\nsymmetry = [\"xmin\", \"ymin\"]\ncompliance = \"{compliance}\"\n\
             [solver]\npenalty = {{ per-weight = 1e12 }}\ntolerance = {{ relative = 1e-10 }}\ncontact-entry = \"interpolated\"\nwear-rule = \"trapezoidal\"\nstepping = \"fixed\"\n\
             [contact]\nregion = [[0.0, 0.1], [0.0, 0.1]]\nelements = [10, 10]\nprofile = {{ kind = \"square-quartic\", c = 0.75 }}\nmu = 0.3\nwear = 1e-8\n\
             [[program]]\nkind = \"cycles\"\nrepeat = 1\nramps = [{{ increments = 40, indentation = 7e-5 }}, {{ increments = 40, indentation = 0.0 }}]\n"
        );
        let mut r = Run::new(Scene::parse(&text).unwrap(), &text).unwrap();
        while r.next + 1 < r.schedule.len() {
            let next = r.next + 1;
            r.step().unwrap_or_else(|e| panic!("{compliance}: increment {next}: {e}"));
        }
        assert!(
            r.solver.state().p.iter().any(|p| *p > 0.0),
            "{compliance}: the increment before the last is loaded"
        );
        let (iterations, open) = r
            .step()
            .map(|(_, report)| (report.newton.iterations, report.open))
            .unwrap_or_else(|e| panic!("{compliance}: the last increment: {e}"));
        assert_eq!((iterations, open), (0, 121), "{compliance}: the last increment");
        assert!(
            r.solver.state().p.iter().all(|p| *p == 0.0),
            "{compliance}: forces left after the withdrawal"
        );
    }
}

/// `[solver] wear-rule = "trapezoidal"` on the first loading of Fig. 3's punch on the
/// paper's 10 x 10 half-space grid: the worn volume at 40 increments against the
/// Richardson limit (first order) of the paper's rule at 160 and 640. Measured: +9.9 %
/// with the paper's rule, -0.3 % trapezoidal; asserted: less than a quarter of the
/// paper's error and under 2 %. The friction work stays `mu / k` times the worn volume.
/// The paper's rule's run estimates the rules' difference (`StepReport::rule_excess`, the
/// local excess over the trapezoidal rule summed along its own solutions): at k = 1e-14
/// the wear changes the solutions by round-off, so the estimate is the difference
/// (measured 9.24666 % both; asserted to 1e-6 of it); at the scene's k = 1e-8 the worn
/// profile changes the pressures, and the estimate is one (measured 8.76 % against
/// 9.40 %; asserted within a tenth).
#[test]
fn trapezoidal_wear_rule_removes_most_of_the_first_loadings_time_step_error() {
    let text = |n: usize, rule: &str, k: f64| {
        format!(
            "title = \"first loading of punch 3\"\n[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\nsymmetry = [\"xmin\", \"ymin\"]\n\
             [solver]\ntolerance = {{ relative = 1e-10 }}\nwear-rule = \"{rule}\"\nstepping = \"fixed\"\n\
             [contact]\nregion = [[0.0, 0.1], [0.0, 0.1]]\nelements = [10, 10]\nprofile = {{ kind = \"square-quartic\", c = 0.75 }}\nmu = 0.3\nwear = {k:e}\n\
             [[program]]\nkind = \"ramp\"\nincrements = {n}\nindentation = 7e-5\n"
        )
    };
    let worn_at = |n: usize, rule: &str, k: f64| {
        let t = text(n, rule, k);
        let mut r = Run::new(Scene::parse(&t).unwrap(), &t).unwrap();
        while !r.is_done() {
            r.step().unwrap();
        }
        let s = r.solver.summary();
        (s.worn_volume, s.dissipation_total, r.totals.rule_excess / r.totals.worn_volume)
    };
    let worn = |n: usize, rule: &str| worn_at(n, rule, 1e-14);
    let (v160, v640) = (worn(160, "implicit").0, worn(640, "implicit").0);
    let limit = v640 + (v640 - v160) / 3.0;
    let error = |v: f64| (v - limit) / limit;
    let ((paper_volume, _, estimate), (trapezoidal, work, none)) =
        (worn(40, "implicit"), worn(40, "trapezoidal"));
    let (paper, trapezoidal_error) = (error(paper_volume), error(trapezoidal));
    let difference = (paper_volume - trapezoidal) / paper_volume;
    eprintln!("first loading, 40 increments, worn volume against {limit:.6e} m^3: the paper's rule {paper:+.4}, trapezoidal {trapezoidal_error:+.4}; the rules differ by {difference:+.7} of the paper's, estimated {estimate:+.7}");
    assert!(
        trapezoidal_error.abs() < 0.25 * paper.abs() && trapezoidal_error.abs() < 0.02,
        "paper's rule {paper:+.4}, trapezoidal {trapezoidal_error:+.4}"
    );
    assert!(
        (estimate - difference).abs() < 1e-6 * difference.abs() && none == 0.0,
        "the rules differ by {difference:+.7}, estimated {estimate:+.7} (trapezoidal: {none})"
    );
    let consistent = (work * 1e-14 / 0.3 - trapezoidal).abs() / trapezoidal;
    assert!(consistent < 1e-9, "friction work and worn volume disagree by {consistent:.3e}");
    let ((paper, _, estimate), (trapezoidal, ..)) =
        (worn_at(40, "implicit", 1e-8), worn_at(40, "trapezoidal", 1e-8));
    let difference = (paper - trapezoidal) / paper;
    eprintln!(
        "at k = 1e-8 the rules differ by {difference:+.5} of the paper's, estimated {estimate:+.5}"
    );
    assert!(
        (estimate - difference).abs() < 0.1 * difference.abs(),
        "k = 1e-8: the rules differ by {difference:+.5}, estimated {estimate:+.5}"
    );
}

/// The checkpoint on disk is the run's state at every stop: stopped between output
/// points (written once the loop ends), finished (written at the last cycle's end, not
/// again), and resumed with nothing left to do (left as it was).
#[test]
fn the_checkpoint_on_disk_is_the_state_at_every_stop() {
    let (_, text) = scene("halfspace_fretting_wear.toml");
    let text = text.replace("repeat = 200", "repeat = 3").replace("every = 50", "every = 2");
    let out =
        std::env::temp_dir().join(format!("fretting-checkpoint-stops-{}", std::process::id()));
    let on_disk = || std::fs::read(out.join("checkpoint.bin")).unwrap();
    for (opts, what) in [
        (
            fretting::run::RunOptions { replace: true, stop_after: Some(13), ..Default::default() },
            "stopped mid-cycle",
        ),
        (fretting::run::RunOptions { resume: true, ..Default::default() }, "finished"),
        (fretting::run::RunOptions { resume: true, ..Default::default() }, "resumed when finished"),
    ] {
        let mut run = Run::new(Scene::parse(&text).unwrap(), &text).unwrap();
        run.execute(&out, &opts, &mut |_, _| {}).unwrap();
        assert!(
            on_disk() == run.checkpoint(),
            "{what}: checkpoint.bin is not the run's state after increment {}",
            run.next
        );
    }
    std::fs::remove_dir_all(&out).ok();
}
