//! The half-space bulk model against the FE body on the paper's first punch: accuracy
//! against Hertz (frictionless), setup time, time per increment (mu = 0.3, 10
//! increments to 0.07 mm) and the memory of W, for patch grids up to 50 x 50.
//!
//!     cargo run --release --example bench_halfspace [-- --quick]
use fretting::fe::Material;
use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::state::Foundation;
use fretting::stepping::{Load, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Profile};
use std::time::Instant;

fn run(model: &Model, label: &str) -> Result<(), Box<dyn std::error::Error>> {
    let e_star = model.body.material().contact_modulus();
    let (r, d): (f64, f64) = (100.0, 7e-5);
    let fretting::analytic::Hertz { force: f_hertz, max_pressure: p_hertz, .. } =
        fretting::analytic::Hertz::indented(e_star, r, d);
    let t0 = Instant::now();
    let mut s = model.solver(Tribology { mu: 0.0, wear: 0.0 }, SolverOptions::default())?;
    let setup = t0.elapsed().as_secs_f64();
    s.step(1.0, Load::Patterns(&[]), Foundation { d_n: d, ..Default::default() })?;
    let (ef, ep) = (
        (4.0 * s.summary().force[0] - f_hertz) / f_hertz,
        (s.summary().max_pressure - p_hertz) / p_hertz,
    );
    let mut s = model.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default())?;
    let t1 = Instant::now();
    for k in 1..=10 {
        s.step(
            1.0,
            Load::Patterns(&[]),
            Foundation { d_n: d * (k as f64 / 10.0), ..Default::default() },
        )?;
    }
    let inc = t1.elapsed().as_secs_f64() / 10.0;
    let mb = (s.bulk().w().dim().pow(2) * 8) as f64 / 1e6;
    println!(
        "{label} | {} | {:+.2} | {:+.2} | {setup:.3} | {:.1} | {mb:.1}",
        model.surface.len(),
        100.0 * ef,
        100.0 * ep,
        1e3 * inc
    );
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    println!("model | contact nodes | force vs Hertz % | p_max vs Hertz % | setup s | ms/increment (mu = 0.3) | W MB");
    run(&Model::punch(Profile::paper_punch(1)?, PunchMesh::PAPER)?, "FE, paper mesh (1 m block)")?;
    let grids: &[usize] = if quick { &[10, 20] } else { &[10, 20, 30, 50] };
    for &n in grids {
        let surface = ContactSurface::half_space(
            [[0.0, 0.1], [0.0, 0.1]],
            [n, n],
            Profile::paper_punch(1)?,
            [true, true],
        )?;
        let model = Model::half_space(
            surface,
            Material::steel(),
            [true, true],
            fretting::halfspace::Choice::Dense,
        );
        run(&model, &format!("half-space {n}x{n}"))?;
    }
    Ok(())
}
