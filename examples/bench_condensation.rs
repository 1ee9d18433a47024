//! Benchmark of the foundation (issue 2): builds the paper's punch mesh, assembles K,
//! factorises it with the contact DOFs last (in its x-y mirror's two blocks, as
//! `Model::condense` does) and forms W, keeping the whole factor, or with `surface` only
//! the contact DOFs' part of it (a model without full fields).
//! Prints JSON. `cargo run --release --example bench_condensation [-- REFINE [surface]]`
use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::surface::Profile;
use std::time::Instant;

fn main() -> Result<(), fretting::Error> {
    let refine: usize =
        std::env::args().nth(1).map(|s| s.parse().expect("REFINE must be an integer")).unwrap_or(1);
    let keep_factor = std::env::args().nth(2).as_deref() != Some("surface");
    let t0 = Instant::now();
    let model = Model::punch(
        Profile::paper_punch(1)?,
        PunchMesh { size: 1.0, patch: 10 * refine, outer: 10, depth: 20 },
    )?;
    let body = model.body.fe().expect("the punch is an FE model");
    let k = body.stiffness()?;
    let assembly = t0.elapsed().as_secs_f64();
    let dofs: Vec<_> = model.surface.nodes.iter().map(|&n| body.node_dofs(n)).collect();
    let t1 = Instant::now();
    let analysis = model.analysis(k.symbolic())?;
    let c = fretting::condense::Condensation::with_analysis(
        &analysis,
        k.as_ref(),
        dofs,
        model.surface.frames.clone(),
        body.rigid_modes(),
        keep_factor,
    )?;
    let total = t1.elapsed().as_secs_f64();
    let s = c.stats;
    println!(
        "{{\"refine\": {refine}, \"factor_kept\": {keep_factor}, \"mirrored\": {}, \"dofs\": {}, \"contact_nodes\": {}, \"contact_dofs\": {}, \"nnz_K\": {}, \"nnz_L\": {}, \"seconds_assembly\": {assembly:.3}, \"seconds_ordering\": {:.3}, \"seconds_factorization\": {:.3}, \"seconds_compliance\": {:.3}, \"seconds_condensation_total\": {total:.3}}}",
        s.mirrored, s.n_dofs, model.surface.len(), s.n_contact_dofs, s.nnz_k, s.nnz_l, s.seconds_ordering, s.seconds_factorization, s.seconds_compliance
    );
    Ok(())
}
