//! Elimination orders of K against each other on the paper's punch body (the FE grid
//! CalculiX's K of `examples/calculix/make_deck.py --outer 10 --depth 20` has): the
//! non-zeros of the factor and the seconds of ordering + symbolic analysis and of the
//! numeric factorisation (with W), for AMD (what `fretting_create` takes without DOF
//! positions) and the nested dissection by coordinates (`fretting::ordering`, what the
//! built-in body and `fretting_create` with `options.dof_positions` take).
//! `cargo run --release --example bench_ordering [-- PATCH OUTER DEPTH]`
use fretting::condense::Condensation;
use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::ordering::nested_dissection;
use fretting::surface::Profile;
use std::time::Instant;

fn main() -> Result<(), fretting::Error> {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .map(|s| s.parse().expect("PATCH OUTER DEPTH are integers"))
        .collect();
    let mesh = if a.len() == 3 {
        PunchMesh { size: 1.0, patch: a[0], outer: a[1], depth: a[2] }
    } else {
        PunchMesh::PAPER
    };
    let model = Model::punch(Profile::paper_punch(1)?, mesh)?;
    let body = model.body.fe().expect("the punch is an FE model");
    let k = body.stiffness()?;
    let dofs: Vec<_> = model.surface.nodes.iter().map(|&n| body.node_dofs(n)).collect();
    let xyz = body.dof_positions();
    println!(
        "punch mesh {mesh:?}: {} DOFs, {} stored entries of K, {} contact nodes",
        body.n_free,
        k.compute_nnz(),
        dofs.len()
    );
    for name in ["AMD", "nested dissection"] {
        let t0 = Instant::now();
        let o = if name == "AMD" { None } else { Some(nested_dissection(k.symbolic(), &xyz)?) };
        let t_order = t0.elapsed().as_secs_f64();
        let c = Condensation::new(
            k.as_ref(),
            dofs.clone(),
            model.surface.frames.clone(),
            o.as_deref(),
            vec![],
        )?;
        let s = c.stats;
        println!(
            "{name:18} nnz(L) = {:>10}  order {:.3} s + symbolic {:.3} s, factorisation {:.3} s, W {:.3} s",
            s.nnz_l, t_order, s.seconds_ordering, s.seconds_factorization, s.seconds_compliance
        );
    }
    Ok(())
}
