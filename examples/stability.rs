//! Stability matrix: each method across the augmentation (penalty) parameter
//! r = 1e6 ... 1e16 I_i, friction coefficients 0 ... 5, 1 to 100 increments per ramp,
//! wear coefficients 0 ... 1e-8 (5 indentation cycles), the semi-definite block
//! (paper's Fig. 4-5 scene, 2 cycles) and a start far from the solution. Baseline: the
//! paper's first punch on the quarter half-space, 12 x 12 grid, mu = 0.3, 20 increments
//! to 0.07 mm, r = 1e12 I_i. Prints the table and writes it to `docs/stability.txt`
//! and `docs/stability.csv`
//! (`--quick`: fewer rows, into `out/`).
//!
//!     cargo run --release --example stability [-- --quick]
use fretting_examples as common;

use common::study::{half_space_punch, indentation, per_weight, record_kkt, Measured, Method};
use fretting::run::Run;
use fretting::stepping::{SolverOptions, Tribology};
use std::fmt::Write as _;
use std::path::Path;

const DEPTH: f64 = 7e-5;

struct Row {
    case: String,
    method: Method,
    m: Measured,
    difference: f64,
}

/// The semi-definite block: the first `cycles` cycles of its scene with `r = factor I_i`.
fn block(method: Method, factor: f64, cycles: usize) -> Measured {
    let path = Path::new("examples/scenes/fig45_block.toml");
    let text = std::fs::read_to_string(path).expect("block scene");
    let mut scene = fretting::scene::Scene::parse(&text).expect("block scene parses");
    scene.options = method.options(per_weight(scene.options, factor));
    let mut m = Measured::default();
    let t0 = std::time::Instant::now();
    let mut run = match Run::new(scene, &text) {
        Ok(r) => r,
        Err(e) => {
            m.failure = e.to_string();
            return m;
        }
    };
    m.setup_seconds = t0.elapsed().as_secs_f64();
    let steps = 4 + 8 * cycles;
    m.converged = true;
    while run.next < steps {
        if !m.record_step(run.step().map(|(_, r)| r)) {
            break;
        }
        record_kkt(&run.solver, 1e-5, &mut m);
        let q1 = run.schedule.get(run.next - 1).unwrap().to.amplitudes[0] * 0.01;
        m.force = run.solver.summary().force[0];
        if q1 > 0.0 {
            m.kkt_force = m.kkt_force.max((m.force - q1).abs() / q1);
        }
    }
    m.solve_seconds = t0.elapsed().as_secs_f64() - m.setup_seconds;
    m
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let model = half_space_punch(12)?;
    let base = SolverOptions::default();
    let reference = |mu: f64, wear: f64, cycles: usize| {
        indentation(&model, Tribology { mu, wear }, base, DEPTH, 20, cycles, None).map(|m| m.force)
    };
    let mut rows: Vec<Row> = vec![];
    let header = "case                         | method     | conv. | incs  | Newton | l.s.   | KKT force | KKT pen.  | vs ref.   | failure";
    println!("{header}");
    let mut table = format!("{header}\n");
    let mut add = |case: String, method: Method, m: Measured, reference: f64| {
        let difference = if m.converged {
            (m.force - reference).abs() / reference.abs().max(1e-300)
        } else {
            f64::NAN
        };
        let line = format!(
            "{case:<28} | {:<10} | {:<5} | {:>5} | {:>6} | {:>6} | {:>9.2e} | {:>9.2e} | {:>9.2e} | {}",
            method.short(),
            m.converged,
            m.increments,
            m.iterations,
            m.line_search_reductions,
            m.kkt_force,
            m.kkt_penetration,
            difference,
            m.failure.chars().take(80).collect::<String>()
        );
        println!("{line}");
        table.push_str(&line);
        table.push('\n');
        rows.push(Row { case, method, m, difference });
    };
    let exps: Vec<i32> = if quick { vec![6, 9, 12, 16] } else { (6..=16).collect() };
    let f_ref = reference(0.3, 0.0, 0)?;
    for method in Method::ALL {
        for &e in &exps {
            let o = method.options(per_weight(base, 10f64.powi(e)));
            add(
                format!("r = 1e{e} I_i"),
                method,
                indentation(&model, Tribology { mu: 0.3, wear: 0.0 }, o, DEPTH, 20, 0, None)?,
                f_ref,
            );
        }
    }
    let paper = |m: Method| m.options(per_weight(base, 1e12));
    for mu in [0.0, 0.1, 0.3, 1.0, 5.0] {
        let f = reference(mu, 0.0, 0)?;
        for method in Method::ALL {
            add(
                format!("mu = {mu}"),
                method,
                indentation(
                    &model,
                    Tribology { mu, wear: 0.0 },
                    paper(method),
                    DEPTH,
                    20,
                    0,
                    None,
                )?,
                f,
            );
        }
    }
    for incs in [1, 10, 100] {
        let f = indentation(&model, Tribology { mu: 0.3, wear: 0.0 }, base, DEPTH, incs, 0, None)?
            .force;
        for method in Method::ALL {
            add(
                format!("{incs} increments"),
                method,
                indentation(
                    &model,
                    Tribology { mu: 0.3, wear: 0.0 },
                    paper(method),
                    DEPTH,
                    incs,
                    0,
                    None,
                )?,
                f,
            );
        }
    }
    let wears: &[f64] = if quick { &[0.0, 1e-8] } else { &[0.0, 1e-10, 1e-9, 1e-8] };
    for &k in wears {
        let f = reference(0.3, k, 5)?;
        for method in Method::ALL {
            add(
                format!("wear k = {k:e}, 5 cycles"),
                method,
                indentation(
                    &model,
                    Tribology { mu: 0.3, wear: k },
                    paper(method),
                    DEPTH,
                    20,
                    5,
                    None,
                )?,
                f,
            );
        }
    }
    for factor in [1e3, 1e6] {
        for method in Method::ALL {
            add(
                format!("far start (P x {factor:e})"),
                method,
                indentation(
                    &model,
                    Tribology { mu: 0.3, wear: 0.0 },
                    paper(method),
                    DEPTH,
                    20,
                    0,
                    Some(factor),
                )?,
                f_ref,
            );
        }
    }
    let cycles = if quick { 1 } else { 2 };
    for factor in [1e9, 1e12, 1e15] {
        for method in Method::ALL {
            let m = block(method, factor, cycles);
            let f = m.force;
            add(format!("block (semi-definite), r = {factor:e} I_i"), method, m, f);
        }
    }
    let mut csv = String::from("case,method,converged,increments,newton_iterations,line_search_reductions,kkt_force,kkt_penetration,difference_from_reference,non_finite,failure\n");
    for r in &rows {
        let m = &r.m;
        writeln!(
            csv,
            "{},{},{},{},{},{},{:.3e},{:.3e},{:.3e},{},\"{}\"",
            r.case,
            r.method.short(),
            m.converged,
            m.increments,
            m.iterations,
            m.line_search_reductions,
            m.kkt_force,
            m.kkt_penetration,
            r.difference,
            m.non_finite,
            m.failure.replace('"', "'")
        )
        .unwrap();
    }
    let dir = if quick { "out" } else { "docs" };
    std::fs::create_dir_all(dir)?;
    std::fs::write(format!("{dir}/stability.csv"), csv)?;
    std::fs::write(format!("{dir}/stability.txt"), table)?;
    let nan = rows.iter().filter(|r| r.m.non_finite).count();
    println!(
        "wrote {dir}/stability.csv: {} runs, {} converged, {} with a non-finite value",
        rows.len(),
        rows.iter().filter(|r| r.m.converged).count(),
        nan
    );
    Ok(())
}
