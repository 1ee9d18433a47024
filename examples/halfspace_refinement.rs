//! The half-space checks of `tests/halfspace.rs` at the resolutions the FFT operator
//! reaches: Cattaneo–Mindlin (nu = 0.5, mu = 0.3, half model, 0.07 mm then the
//! foundation along x) at Q/(mu P) near 0.25, 0.5 and 0.75, stick radius c/a and the
//! tangential compliance against Mindlin's closed forms; and the Spence-type frictional
//! indentation (nu = 0.3, mu = 0.3, quarter model), force and stick radius against the
//! finest grid. Prints one line per grid and a table for docs/measurements.md.
//!
//!     cargo run --release --example halfspace_refinement [-- --quick]
use fretting::analytic::{CattaneoMindlin, Hertz};
use fretting::fe::Material;
use fretting::halfspace::Choice;
use fretting::laws::Status;
use fretting::model::Model;
use fretting::state::Foundation;
use fretting::stepping::{Load, Solver, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Profile};
use std::time::Instant;

const R: f64 = 100.0;
const DEPTH: f64 = 7e-5;

fn solver(
    region: [[f64; 2]; 2],
    elements: [usize; 2],
    symmetry: [bool; 2],
    nu: f64,
) -> (Model, Solver) {
    let surface =
        ContactSurface::half_space(region, elements, Profile::Paraboloid { c: 0.5 / R }, symmetry)
            .unwrap();
    // The FFT operator from 600 nodes on: frictional dense LU is slower there already.
    let choice = if surface.len() > 600 { Choice::Fft } else { Choice::Dense };
    let m = Model::half_space(surface, Material::new(210e9, nu).unwrap(), symmetry, choice);
    let s = m.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default()).unwrap();
    (m, s)
}

/// Stick radius along the line t = 0 (s >= 0): midway between the last sticking node and
/// the next one.
fn stick_radius(s: &Solver, m: &Model) -> f64 {
    let line: Vec<usize> = (0..m.surface.len())
        .filter(|&i| m.surface.st[i][1] == 0.0 && m.surface.st[i][0] >= 0.0)
        .collect();
    let k = line.iter().rposition(|&i| s.state().status[i] == Status::Stick).expect("a stick zone");
    0.5 * (m.surface.st[line[k]][0] + m.surface.st[line[k + 1]][0])
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let grids: &[usize] = if quick { &[12, 24] } else { &[12, 24, 48, 96] };
    println!("Cattaneo-Mindlin, nu = 0.5, mu = 0.3 (half model, patch 0.24 x 0.12 m):");
    println!("grid | nodes | h/a | c/a error at Q/muP = 0.25, 0.5, 0.75 | compliance error at 0.5 | seconds");
    for &n in grids {
        let t0 = Instant::now();
        let (m, mut s) = solver([[-0.12, 0.12], [0.0, 0.12]], [2 * n, n], [false, true], 0.5);
        for k in 1..=4 {
            s.step(
                1.0,
                Load::Patterns(&[]),
                Foundation { d_n: DEPTH * k as f64 / 4.0, ..Default::default() },
            )
            .unwrap();
        }
        let mat = m.body.material();
        let p = 2.0 * s.summary().force[0];
        let a = Hertz::loaded(mat.contact_modulus(), R, p).radius;
        let cm = CattaneoMindlin {
            mu: 0.3,
            force: p,
            radius: a,
            shear_modulus: mat.shear_modulus(),
            poisson: 0.5,
        };
        let h = 0.12 / n as f64;
        let (mut c_err, mut d_err) = (vec![], f64::NAN);
        for t in [0.25, 0.5, 0.75] {
            // Drive the foundation to the displacement of Q/(mu P) = t, in 10 increments.
            let from = s.state().foundation.d_t;
            let to = cm.displacement(t);
            for k in 1..=10 {
                s.step(
                    1.0,
                    Load::Patterns(&[]),
                    Foundation { d_n: DEPTH, d_t: from + (to - from) * k as f64 / 10.0, d_o: 0.0 },
                )
                .unwrap();
            }
            let ratio = 2.0 * s.summary().force[1].abs() / (0.3 * p);
            let c = stick_radius(&s, &m);
            c_err.push((c - a * CattaneoMindlin::stick_ratio(ratio)) / a);
            if t == 0.5 {
                d_err = (to - cm.displacement(ratio)) / cm.displacement(ratio);
            }
        }
        println!(
            "{}x{n} | {} | {:.3} | {:+.4}, {:+.4}, {:+.4} | {:+.2} % | {:.1}",
            2 * n,
            m.surface.len(),
            h / a,
            c_err[0],
            c_err[1],
            c_err[2],
            100.0 * d_err,
            t0.elapsed().as_secs_f64()
        );
    }
    println!("\nSpence-type frictional indentation, nu = 0.3, mu = 0.3 (quarter, patch 0.1 m, 10 increments):");
    println!("grid | nodes | force (N, quarter) | stick radius c/a | seconds");
    let mut rows = vec![];
    for &n in grids {
        let t0 = Instant::now();
        let (m, mut s) = solver([[0.0, 0.1], [0.0, 0.1]], [2 * n, 2 * n], [true, true], 0.3);
        for k in 1..=10 {
            s.step(
                1.0,
                Load::Patterns(&[]),
                Foundation { d_n: DEPTH * k as f64 / 10.0, ..Default::default() },
            )
            .unwrap();
        }
        let a = (R * DEPTH).sqrt();
        let row = (
            2 * n,
            m.surface.len(),
            s.summary().force[0],
            stick_radius(&s, &m) / a,
            t0.elapsed().as_secs_f64(),
        );
        println!("{}x{} | {} | {:.6e} | {:.4} | {:.1}", row.0, row.0, row.1, row.2, row.3, row.4);
        rows.push(row);
    }
    let last = rows.last().unwrap();
    println!("differences to the finest grid ({}x{}):", last.0, last.0);
    for r in &rows[..rows.len() - 1] {
        println!(
            "{}x{}: force {:+.2e}, c/a {:+.4}",
            r.0,
            r.0,
            (r.2 - last.2) / last.2,
            r.3 - last.3
        );
    }
}
