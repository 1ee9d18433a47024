//! Benchmark of the setup (issue 15): for each scene file, the phases from the scene
//! to the step solver: parsing, assembling K, its analysis (`Model::analysis`: nested
//! dissection and symbolic factorisation, of the x-y mirror's two blocks where the body
//! has one), numeric factorisation, forming W, and the whole `Model::solver` (which
//! repeats them, the assembly beside the analysis), best of 3 runs each; the
//! condensation on the analysis is what a host's repeated creation for one mesh costs
//! (`Condensation::new_like`: ordering and symbolic factorisation skipped). Prints one JSON
//! object per scene, with the factorisation's rate in GFlop/s; first, as its ceiling,
//! faer's dense product of two 1000 x 1000 matrices on one thread and on all
//! (`RAYON_NUM_THREADS`).
//! `cargo run --release --example bench_setup [-- SCENE.toml ...]` (default: the paper's scenes)
use fretting::condense::Condensation;
use fretting::scene::Scene;
use std::path::Path;
use std::time::Instant;

/// The least wall time (s) of `f` over 3 runs, and its last result.
fn best<T>(mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = None;
    let mut t = f64::INFINITY;
    for _ in 0..3 {
        let t0 = Instant::now();
        out = Some(f());
        t = t.min(t0.elapsed().as_secs_f64());
    }
    (t, out.expect("three runs"))
}

/// GFlop/s of faer's dense product `c = a b` of `n x n` matrices with parallelism `par`.
fn dense_product_rate(n: usize, par: faer::Par) -> f64 {
    let a = faer::Mat::<f64>::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
    let mut c = faer::Mat::<f64>::zeros(n, n);
    let (t, _) = best(|| {
        faer::linalg::matmul::matmul(
            c.as_mut(),
            faer::Accum::Replace,
            a.as_ref(),
            a.as_ref(),
            1.0,
            par,
        )
    });
    2.0 * (n as f64).powi(3) / t * 1e-9
}

fn main() -> Result<(), fretting::Error> {
    let n = 1000;
    println!(
        "{{\"dense_product_rows\": {n}, \"gflops_one_thread\": {:.1}, \"gflops_all_threads\": {:.1}}}",
        dense_product_rate(n, faer::Par::Seq),
        dense_product_rate(n, faer::Par::rayon(0))
    );
    let mut scenes: Vec<String> = std::env::args().skip(1).collect();
    if scenes.is_empty() {
        scenes = ["fig2_punch1", "fig3_paper", "fig45_block"]
            .iter()
            .map(|s| format!("examples/scenes/{s}.toml"))
            .collect();
    }
    for path in &scenes {
        let (t_load, loaded) = best(|| Scene::load(Path::new(path)));
        let (scene, _) = loaded?;
        let body = scene.model.fe_body("bench_setup")?;
        let (t_k, k) = best(|| body.stiffness());
        let k = k?;
        let (t_analysis, analysis) = best(|| scene.model.analysis(k.symbolic()));
        let analysis = analysis?;
        let dofs: Vec<_> = scene.model.surface.nodes.iter().map(|&n| body.node_dofs(n)).collect();
        let frames = &scene.model.surface.frames;
        let (t_new, c) = best(|| {
            Condensation::with_analysis(
                &analysis,
                k.as_ref(),
                dofs.clone(),
                frames.clone(),
                body.rigid_modes(),
                true,
            )
        });
        let c = c?;
        let s = c.stats;
        let (t_solver, solver) = best(|| scene.model.solver(scene.tribology, scene.options));
        solver?;
        println!(
            "{{\"scene\": \"{path}\", \"dofs\": {}, \"contact_nodes\": {}, \"nnz_L\": {}, \"factor_flops\": {:.3e}, \"factor_gflops\": {:.1}, \"seconds_parse\": {t_load:.4}, \"seconds_assembly\": {t_k:.4}, \"mirrored\": {}, \"seconds_analysis\": {t_analysis:.4}, \"seconds_factorization\": {:.4}, \"seconds_compliance\": {:.4}, \"seconds_solver_total\": {t_solver:.4}, \"seconds_condensation_on_the_analysis\": {t_new:.4}}}",
            s.n_dofs, dofs.len(), s.nnz_l, s.factor_flops, s.factor_flops / s.seconds_factorization * 1e-9, s.mirrored, s.seconds_factorization, s.seconds_compliance
        );
    }
    Ok(())
}
