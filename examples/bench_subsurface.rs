//! The stresses below the surface (`halfspace::stress`) against the contact solve they
//! come from: a sphere (R = 100 m) pressed 0.07 mm into a steel half-space with
//! friction (mu = 0.3, 10 increments: Spence's partial slip), the quarter grid n x n
//! of a 0.12 m patch (`study::half_space_punch`), unfolded to (2n + 1)² points; then
//! the stresses on that whole surface at 16 depths down to the patch's half-width
//! (`Tractions::on_box`, one FFT convolution per depth). Prints per grid the contact solve's and the stresses'
//! wall times (best of 3) and their ratio.
//!
//!     cargo run --release --example bench_subsurface [-- N...]   (default 32 64)
use fretting_examples as common;

use fretting::bulk::Bulk;
use fretting::fe::Material;
use fretting::halfspace::stress::Tractions;
use fretting::state::Foundation;
use fretting::stepping::{Load, SolverOptions, Tribology};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut grids: Vec<usize> =
        std::env::args().skip(1).map(|a| a.parse()).collect::<Result<_, _>>()?;
    if grids.is_empty() {
        grids = vec![32, 64];
    }
    let depths: Vec<f64> = (0..16).map(|k| 0.06 * k as f64 / 15.0).collect();
    println!("quarter grid | box points | contact solve s (10 increments) | stresses s | ratio");
    for n in grids {
        let model = common::study::half_space_punch(n)?;
        let (mut solve, mut stress, mut points) = (f64::INFINITY, f64::INFINITY, 0);
        for _ in 0..3 {
            let t0 = Instant::now();
            let mut s = model.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default())?;
            for k in 1..=10 {
                let d_n = 7e-5 * k as f64 / 10.0;
                s.step(1.0, Load::Patterns(&[]), Foundation { d_n, ..Default::default() })?;
            }
            solve = solve.min(t0.elapsed().as_secs_f64());
            let Bulk::HalfSpace(hs) = s.bulk() else { unreachable!() };
            let t1 = Instant::now();
            let tractions = Tractions::of(&hs.influence, &model.surface, &s.state().p);
            let all = [f64::NEG_INFINITY, f64::INFINITY];
            let field = tractions.on_box(all, all, &depths, Material::steel())?;
            stress = stress.min(t1.elapsed().as_secs_f64());
            points = field.stress.len();
        }
        println!("{n} x {n} | {points} | {solve:.3} | {stress:.3} | {:.2}", stress / solve);
    }
    Ok(())
}
