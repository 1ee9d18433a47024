//! Work-precision study: error against the analytic answer (frictionless Hertz) or a
//! fine independent computation (frictional indentation, mu = 0.3: the half-space on a
//! 48 x 48 grid) against wall time, for a ladder of contact grids, both bulk models,
//! solver tolerances and the comparison methods (full Newton steps, pure penalty).
//! Each time is the median of 3 runs in this process (1 for runs over 5 s). The
//! predecessor formulation (its dense 6 n_c Newton system) runs on grids up to 12 x 12. Writes
//! `docs/speed_accuracy.csv` and `docs/speed_accuracy.png` (`--quick`: a small subset
//! into `out/`).
//!
//!     cargo run --release --example speed_accuracy [-- --quick]
use fretting_examples as common;

use common::study::{half_space_punch, indentation, machine_and_commit, Measured, Method};
use fretting::mesh::PunchMesh;
use fretting::model::Model;
use fretting::newton::Tolerance;
use fretting::stepping::{Penalty, SolverOptions, Tribology};
use fretting::surface::Profile;
use std::fmt::Write as _;

const DEPTH: f64 = 7e-5;
const INCREMENTS: usize = 10;

struct Point {
    scene: &'static str,
    bulk: String,
    method: Method,
    variant: String,
    seconds: f64,
    force_error: f64,
    pressure_error: f64,
    m: Measured,
}

fn timed(model: &Model, mu: f64, opts: SolverOptions) -> Measured {
    let mut runs: Vec<Measured> = vec![];
    for _ in 0..3 {
        let m = indentation(model, Tribology { mu, wear: 0.0 }, opts, DEPTH, INCREMENTS, 0, None)
            .expect("model builds");
        let long = m.setup_seconds + m.solve_seconds > 5.0;
        runs.push(m);
        if long {
            break;
        }
    }
    runs.sort_by(|a, b| {
        (a.setup_seconds + a.solve_seconds).total_cmp(&(b.setup_seconds + b.solve_seconds))
    });
    runs.swap_remove(runs.len() / 2)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let e_star = fretting::fe::Material::steel().contact_modulus();
    let hertz = fretting::analytic::Hertz::indented(e_star, 100.0, DEPTH);
    let (hertz_force, hertz_p0) = (hertz.force / 4.0, hertz.max_pressure); // quarter model
    let grids: &[usize] = if quick { &[8, 16] } else { &[6, 8, 12, 16, 24, 32] };
    let reference_grid = if quick { 24 } else { 48 };
    let reference = indentation(
        &half_space_punch(reference_grid)?,
        Tribology { mu: 0.3, wear: 0.0 },
        SolverOptions::default(),
        DEPTH,
        INCREMENTS,
        0,
        None,
    )?;
    let mut points = vec![];
    let mut add = |scene: &'static str,
                   bulk: String,
                   method: Method,
                   variant: String,
                   m: Measured| {
        let (f_ref, p_ref) = if scene == "frictionless" {
            (hertz_force, hertz_p0)
        } else {
            (reference.force, reference.max_pressure)
        };
        let seconds = m.setup_seconds + m.solve_seconds;
        let (force_error, pressure_error) =
            ((m.force - f_ref).abs() / f_ref, (m.max_pressure - p_ref).abs() / p_ref);
        eprintln!("{scene} | {bulk} | {} | {variant} | {seconds:.4} s | force {force_error:.3e} | p_max {pressure_error:.3e} | converged {}", method.short(), m.converged);
        points.push(Point {
            scene,
            bulk,
            method,
            variant,
            seconds,
            force_error,
            pressure_error,
            m,
        });
    };
    for (scene, mu) in [("frictionless", 0.0), ("frictional", 0.3)] {
        // Grid ladders: the paper's method, full steps, and penalty at rho = 100.
        for &n in grids {
            let model = half_space_punch(n)?;
            for method in Method::ALL {
                // The predecessor's Newton system (6 n_c, not condensable) is run on small grids only.
                if method == Method::Predecessor && n > 12 {
                    continue;
                }
                let base = if method == Method::Penalty {
                    SolverOptions { penalty: Penalty::ScaleFree(100.0), ..Default::default() }
                } else {
                    SolverOptions::default()
                };
                add(
                    scene,
                    format!("half-space {n}x{n}"),
                    method,
                    "grid".into(),
                    timed(&model, mu, method.options(base)),
                );
            }
        }
        // FE bodies of growing size and resolution.
        let fe: &[(f64, usize, usize, usize)] =
            if quick { &[(1.0, 10, 10, 20)] } else { &[(1.0, 10, 10, 20), (3.0, 15, 14, 24)] };
        for &(size, patch, outer, depth) in fe {
            let model =
                Model::punch(Profile::paper_punch(1)?, PunchMesh { size, patch, outer, depth })?;
            add(
                scene,
                format!("FE {size} m block, patch {patch}x{patch}"),
                Method::Paper,
                "grid".into(),
                timed(&model, mu, SolverOptions::default()),
            );
        }
        // Tolerance and penalty ladders on one grid.
        let n = if quick { 16 } else { 24 };
        let model = half_space_punch(n)?;
        for tol in [1e-3, 1e-5, 1e-7, 1e-9, 1e-11] {
            let mut o = SolverOptions::default();
            o.newton.tolerance = Tolerance::Relative(tol);
            add(
                scene,
                format!("half-space {n}x{n}"),
                Method::Paper,
                format!("tolerance {tol:e}"),
                timed(&model, mu, o),
            );
        }
        for rho in [0.1, 1.0, 10.0, 100.0, 1e3, 1e4] {
            let o = Method::Penalty
                .options(SolverOptions { penalty: Penalty::ScaleFree(rho), ..Default::default() });
            add(
                scene,
                format!("half-space {n}x{n}"),
                Method::Penalty,
                format!("penalty rho {rho:e}"),
                timed(&model, mu, o),
            );
        }
    }
    let mut csv = String::from("scene,bulk,method,variant,seconds,force_error,max_pressure_error,converged,increments,newton_iterations,line_search_reductions,kkt_force,kkt_penetration\n");
    for p in &points {
        writeln!(
            csv,
            "{},{},{},{},{:.6e},{:.6e},{:.6e},{},{},{},{},{:.3e},{:.3e}",
            p.scene,
            p.bulk,
            p.method.short(),
            p.variant,
            p.seconds,
            p.force_error,
            p.pressure_error,
            p.m.converged,
            p.m.increments,
            p.m.iterations,
            p.m.line_search_reductions,
            p.m.kkt_force,
            p.m.kkt_penetration
        )
        .unwrap();
    }
    let dir = if quick { "out" } else { "docs" };
    std::fs::create_dir_all(dir)?;
    std::fs::write(format!("{dir}/speed_accuracy.csv"), csv)?;
    for scene in ["frictionless", "frictional"] {
        let mut series: Vec<(String, Vec<(f64, f64)>)> = vec![];
        let mut push = |name: String, keep: &dyn Fn(&Point) -> bool| {
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.scene == scene && p.m.converged && keep(p))
                .map(|p| (p.seconds, p.force_error.max(1e-12)))
                .collect();
            if !pts.is_empty() {
                series.push((name, pts));
            }
        };
        for method in Method::ALL {
            push(format!("half-space grids, {}", method.name()), &|p| {
                p.variant == "grid" && p.bulk.starts_with("half") && p.method == method
            });
        }
        push("FE bodies (1 m / 3 m block), paper's method".into(), &|p| p.bulk.starts_with("FE"));
        push("half-space, tolerance 1e-3 ... 1e-11".into(), &|p| {
            p.variant.starts_with("tolerance")
        });
        push("half-space, pure penalty rho = 0.1 ... 1e4".into(), &|p| {
            p.variant.starts_with("penalty")
        });
        let what = if scene == "frictionless" {
            "frictionless Hertz: error of the total force against Hertz"
        } else {
            "frictional indentation (mu = 0.3): force error against the 48 x 48 half-space"
        };
        let (title, caption) = (
            format!("Work-precision, {what}"),
            format!(
                "median wall time of 3 runs (setup + 10 increments to 0.07 mm); {}",
                machine_and_commit()
            ),
        );
        common::plot::chart(
            std::path::Path::new(&format!("{dir}/speed_accuracy_{scene}.png")),
            &common::plot::Chart {
                title: &title,
                caption: &caption,
                x: "wall time (s)",
                y: "relative force error",
                log: true,
                lines: true,
                points: true,
            },
            &series,
        )?;
    }
    println!("wrote {dir}/speed_accuracy.csv, {dir}/speed_accuracy_frictionless.png, {dir}/speed_accuracy_frictional.png ({} points)", points.len());
    Ok(())
}
