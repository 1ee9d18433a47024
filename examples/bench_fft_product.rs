//! The product `W z` of the FFT half-space operator (`halfspace::fft::FftOperator::apply`),
//! the cost of each Krylov iteration on large surfaces: the quarter grid n x n of a
//! 0.1 m patch (symmetry planes x = 0, y = 0, unfolded to 2n x 2n), steel, with all
//! three traction components loaded inside r < 0.06 m (a contact that stays off the
//! patch's edge, as Fig. 3's). Prints per grid the best time of 5 rounds of 100
//! products and a hash of the result's bits (equal hashes: identical products).
//!
//!     cargo run --release --example bench_fft_product [-- N...]   (default 40 80 160)
use fretting::fe::Material;
use fretting::halfspace::fft::FftOperator;
use fretting::halfspace::{Constants, Influence};
use fretting::surface::{ContactSurface, Profile};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut grids: Vec<usize> =
        std::env::args().skip(1).map(|a| a.parse()).collect::<Result<_, _>>()?;
    if grids.is_empty() {
        grids = vec![40, 80, 160];
    }
    println!("grid | contact nodes | product ms (best of 5 x 100) | result bits");
    for n in grids {
        let surface = ContactSurface::half_space(
            [[0.0, 0.1], [0.0, 0.1]],
            [n, n],
            Profile::Paraboloid { c: 0.005 },
            [true, true],
        )?;
        let influence = Influence::new(&surface, Constants::of(Material::steel()), [true, true])?;
        let op = FftOperator::new(&influence, &surface, [true, true])?;
        // Nodal forces of a few kN with all three components, inside r < 0.06 m.
        let z: Vec<f64> = (0..3 * surface.len())
            .map(|i| {
                let [x, y, _] = surface.xyz[i / 3];
                if influence.free[i] && x.hypot(y) < 0.06 {
                    ((i * 7919) % 1000) as f64
                } else {
                    0.0
                }
            })
            .collect();
        let mut out = vec![0.0; z.len()];
        let mut scratch = op.scratch();
        let reps = 100;
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = Instant::now();
            for _ in 0..reps {
                op.apply(&z, 1.0, &mut out, &mut scratch);
            }
            best = best.min(t.elapsed().as_secs_f64() / reps as f64);
        }
        out.iter_mut().for_each(|v| *v = 0.0);
        op.apply(&z, 1.0, &mut out, &mut scratch);
        let bits = out.iter().fold(0u64, |h, v| h.rotate_left(5) ^ v.to_bits());
        println!("{n} x {n} | {} | {:.3} | {bits:016x}", surface.len(), 1e3 * best);
    }
    Ok(())
}
