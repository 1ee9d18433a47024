//! Benchmark of the solver (issue 3): the paper's first punch, 40 increments to
//! 0.07 mm, mu = 0.3, k = 1e-11 1/Pa, with the paper's settings and our defaults.
//! Prints one JSON object per setting. `cargo run --release --example bench_punch`
use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::state::Foundation;
use fretting::stepping::{Load, SolverOptions, Tribology};
use fretting::surface::Profile;
use std::time::Instant;

fn main() -> Result<(), fretting::Error> {
    let repeats = 5;
    for (name, opts) in [("paper", SolverOptions::paper()), ("default", SolverOptions::default())] {
        let t0 = Instant::now();
        let model = Model::punch(Profile::paper_punch(1)?, PunchMesh::PAPER)?;
        let mut s = model.solver(Tribology { mu: 0.3, wear: 1e-11 }, opts)?;
        let setup = t0.elapsed().as_secs_f64();
        let initial = s.state().clone();
        let mut times = vec![];
        let (mut it, mut ls) = (0, 0);
        for _ in 0..repeats {
            s.set_state(initial.clone())?;
            (it, ls) = (0, 0);
            for inc in 1..=40 {
                let t = Instant::now();
                let r = s.step(
                    1.0,
                    Load::Patterns(&[]),
                    Foundation { d_n: 7e-5 * inc as f64 / 40.0, ..Default::default() },
                )?;
                times.push(t.elapsed().as_secs_f64());
                it += r.newton.iterations;
                ls += r.newton.line_search_reductions;
            }
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        let max = times[times.len() - 1];
        println!(
            "{{\"settings\": \"{name}\", \"dofs\": {}, \"contact_nodes\": {}, \"seconds_setup\": {setup:.3}, \"ms_per_increment_median\": {:.3}, \"ms_per_increment_max\": {:.3}, \"newton_iterations_per_increment\": {:.2}, \"line_search_reductions_per_iteration\": {:.2}, \"force_N_quarter\": {:.6e}, \"worn_volume_m3\": {:.6e}}}",
            s.bulk().n_dofs(), s.n_nodes(), median * 1e3, max * 1e3, it as f64 / 40.0, ls as f64 / it as f64, s.summary().force[0], s.summary().worn_volume
        );
    }
    Ok(())
}
