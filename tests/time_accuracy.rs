//! Adaptive stepping's accuracy over random cyclic programs (`[solver] stepping =
//! "adaptive"`, the default): a sphere on a coarse half-space grid, indented and then
//! fretted tangentially (and, in half the cases, with the indentation cycled too), with
//! random friction, wear, amplitudes, cycles and increments per ramp. Each case runs at
//! accuracies 0.1, 0.05 and 0.025 from the case's increments, and with fixed steps of 16
//! and 64 times as many increments; the reference is their first-order Richardson limit
//! `V_64 + (V_64 - V_16) / 3` (backward Euler with the trapezoidal rule is first order
//! where the contact front crosses nodes; 8 and 16 times converge too erratically for a
//! reference, up to 6 % apart). The worn volume's error at accuracy `a` must stay below
//! `FACTOR a`:
//!
//! - `FACTOR = 2`: the controller bounds each checked increment's step-doubling
//!   estimate by `a` times the larger of its own wear and the run's mean per increment
//!   (`Solver::disagreement`), which sums to at most `2 a` of the worn volume; the
//!   estimate is the finer solution's error for a first-order method.
//!
//! Halving the accuracy does not halve the error, and that is printed, not asserted:
//! the error has a floor where an increment's `m` and `2m` sub-steps agree while both
//! miss an event (a node's slip onset, the contact front crossing a node) that only
//! finer steps resolve, and where later cycles wear a small difference that the
//! tractions locked in by earlier ones decide (docs/time-study.md, "The floor of the
//! per-increment estimate"). Measured (2026-12-25, 24 cases, with the worn-volume
//! floor `WEAR_FLOOR`): median error 0.50 % at 0.025, the largest 3.8 %; the error
//! at `a/2` over that at `a` has median 0.98 (most cases need no sub-steps at these
//! accuracies). Case 2036834664918305613 is the worst: 3.8 % at 0.025, 0.01 and
//! 0.005 alike against this test's reference, which is itself 0.6 % above its
//! limit (fixed steps of 128 to 2048 times its increments: 5.4804, 5.4795, 5.4622,
//! 5.4616, 5.4609e-10 m^3: fixed steps converge erratically too). Its later cycles
//! wear only where the slip annulus re-slips at the end of the forward ramp, and a
//! tangential force locked in at the end of cycle 1 that the per-increment estimate
//! finds right at accuracy 1e-3 (17 N of 124 kN, 1.4e-4 of the forces) wears them
//! 12 % more.
//! Against fixed steps at the case's own increments (printed too: median 6.0 %, up to
//! 64 %) accuracy 0.025 is better in every case, 3.2 to 160 times (median about 9).
//!
//! Seeded: `FRETTING_TIME_SEED` (default fixed) and `FRETTING_TIME_CASES` (default 24);
//! a failing case prints its seed and scene, and `FRETTING_TIME_CASE=<case seed>` reruns
//! it alone.
mod common;
use common::Rng;
use fretting::run::Run;
use fretting::scene::Scene;

const FACTOR: f64 = 2.0;
const ACCURACIES: [f64; 3] = [0.1, 0.05, 0.025];

/// A random case (`Case::text` makes its scene).
struct Case {
    n: usize,
    indentation: f64,
    mu: f64,
    wear: f64,
    amplitude: f64,
    normal_cycle: bool,
    cycles: usize,
    per_ramp: usize,
}

fn case(rng: &mut Rng) -> Case {
    Case {
        n: 4 + rng.below(3),
        indentation: rng.range(4e-5, 1e-4),
        mu: rng.range(0.2, 0.6),
        wear: rng.range(5e-10, 4e-9),
        amplitude: rng.range(0.3, 1.5),
        normal_cycle: rng.chance(0.5),
        cycles: 2 + rng.below(4),
        per_ramp: 2 + rng.below(4),
    }
}

impl Case {
    /// The scene with the `[solver]` line `solver` and each ramp's increments times `times`.
    fn text(&self, times: usize, solver: &str) -> String {
        let (n, d, inc) = (self.n, self.indentation, self.per_ramp * times);
        // Tangential amplitude scaled with the indentation (Mindlin's slip onset grows
        // with mu a^2 / R, a^2 = R d): from partial to gross slip.
        let t = self.amplitude * 1.2e-5 * (d / 7e-5) * (self.mu / 0.3);
        let lift = if self.normal_cycle {
            format!(", indentation = {:e}", 0.6 * d)
        } else {
            String::new()
        };
        let back = if self.normal_cycle { format!(", indentation = {d:e}") } else { String::new() };
        format!(
            "title = \"time accuracy\"\n[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\nsymmetry = [\"ymin\"]\n\
             [contact]\nregion = [[-0.12, 0.12], [0.0, 0.12]]\nelements = [{}, {n}]\nprofile = {{ kind = \"sphere\", radius = 100.0 }}\nmu = {}\nwear = {:e}\n\
             [solver]\nmax-cuts = 4\n{solver}\n\
             [[program]]\nkind = \"ramp\"\nincrements = {inc}\nindentation = {d:e}\n\
             [[program]]\nkind = \"cycles\"\nrepeat = {}\nramps = [{{ increments = {inc}, tangential = [{t:e}, 0.0]{lift} }}, {{ increments = {}, tangential = [{:e}, 0.0] }}, {{ increments = {inc}, tangential = [0.0, 0.0]{back} }}]\n",
            2 * n,
            self.mu,
            self.wear,
            self.cycles,
            2 * inc,
            -t,
        )
    }
}

/// The worn volume at the end of `text` (m^3).
fn worn(text: &str) -> f64 {
    let mut r = Run::new(Scene::parse(text).unwrap(), text).unwrap();
    while !r.is_done() {
        r.step().unwrap_or_else(|e| panic!("{e}\n{text}"));
    }
    r.solver.summary().worn_volume
}

#[test]
fn adaptive_error_stays_within_twice_the_accuracy_over_random_cyclic_programs() {
    let seed: u64 =
        std::env::var("FRETTING_TIME_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(20261224);
    let cases: usize =
        std::env::var("FRETTING_TIME_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(24);
    eprintln!("seed {seed} (FRETTING_TIME_SEED), {cases} cases (FRETTING_TIME_CASES)");
    let mut master = Rng(seed);
    let seeds: Vec<u64> =
        match std::env::var("FRETTING_TIME_CASE").ok().and_then(|v| v.parse().ok()) {
            Some(one) => vec![one],
            None => (0..cases).map(|_| master.next_u64() | 1).collect(),
        };
    let halving: Vec<f64> = std::thread::scope(|scope| {
        let handles: Vec<_> = seeds
            .chunks(cases.div_ceil(2).max(1))
            .map(|chunk| {
                scope.spawn(move || chunk.iter().flat_map(|&s| one(s)).collect::<Vec<_>>())
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    let mut sorted = halving.clone();
    sorted.sort_by(f64::total_cmp);
    if let Some(m) = sorted.get(sorted.len() / 2) {
        eprintln!("error at a/2 over the error at a: median {m:.2} of {} pairs", sorted.len());
    }
}

/// Case `seed`: asserts the bound at every accuracy and returns the ratios of the errors
/// at consecutive accuracies.
fn one(seed: u64) -> Vec<f64> {
    let c = case(&mut Rng(seed));
    let fixed = |times: usize| worn(&c.text(times, "stepping = \"fixed\""));
    let (v1, v16, v64) = (fixed(1), fixed(16), fixed(64));
    let reference = v64 + (v64 - v16) / 3.0;
    let as_given = ((v1 - reference) / reference).abs();
    let errors: Vec<f64> = ACCURACIES
        .iter()
        .map(|a| {
            let v = worn(&c.text(1, &format!("accuracy = {a}")));
            let error = ((v - reference) / reference).abs();
            eprintln!("case {seed}: accuracy {a}: worn volume {v:.6e} against {reference:.6e} (fixed 16x, 64x: {v16:.6e}, {v64:.6e}), error {error:.2e} (fixed at the given increments: {as_given:.2e})");
            assert!(
                error <= FACTOR * a,
                "case {seed} (FRETTING_TIME_CASE={seed} reruns it; its scene below): accuracy {a}: error {error:.3e} above {FACTOR} times it\n{}",
                c.text(1, &format!("accuracy = {a}"))
            );
            error
        })
        .collect();
    errors.windows(2).filter(|w| w[0] > 0.0).map(|w| w[1] / w[0]).collect()
}

/// Before a run has worn, its mean wear per increment is no scale for an increment's
/// worn-volume error: the indentation's inward slips wear many orders below the cycles,
/// and judged against their own wear alone every increment of the first ramp was
/// sub-divided to the 64 sub-steps of the limit. Judged against a thousandth of the
/// wear of gross slip over the program's travel per increment (`WEAR_FLOOR`), the ramp
/// takes the sub-steps its tractions need, and its wear stays negligible.
#[test]
fn an_indentation_is_not_sub_divided_for_the_wear_of_its_inward_slips() {
    let c = case(&mut Rng(2036834664918305613));
    let text = c.text(1, "accuracy = 1e-2");
    let mut r = Run::new(Scene::parse(&text).unwrap(), &text).unwrap();
    let (mut first_ramp, mut indentation_wear) = (vec![], 0.0);
    while !r.is_done() {
        let (step, report) = r.step().unwrap();
        if step.cycle == 0 {
            first_ramp.push(report.substeps);
            indentation_wear += report.worn_volume;
        }
    }
    let indented = first_ramp.len();
    eprintln!("sub-steps of the indentation's {indented} increments: {first_ramp:?}");
    assert_eq!(indented, c.per_ramp);
    assert!(first_ramp.iter().all(|&n| n < 64), "{first_ramp:?}");
    let worn = r.solver.summary().worn_volume;
    eprintln!("worn by the indentation {indentation_wear:.3e} m^3 of {worn:.3e}");
    assert!(indentation_wear < 1e-3 * worn);
}
