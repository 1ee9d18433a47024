//! Scaling of the half-space solver with the contact grid: dense W (LU or dense GMRES)
//! against the FFT operator (matrix-free Newton–Krylov), frictionless and frictional
//! (mu = 0.3) indentation of the paper's first punch (R = 100 m, 0.07 mm in 5
//! increments) on the quarter grid n x n of a 0.1 m patch. Each case runs in a child
//! process so that its peak memory (VmHWM) is its own. Writes docs/fft_scaling.csv and
//! the log-log charts docs/fft_scaling_time.png and docs/fft_scaling_memory.png
//! (`--quick`: three small grids into out/).
//!
//!     cargo run --release --example fft_scaling [-- --quick]
use fretting_examples as common;

use fretting::analytic::Hertz;
use fretting::fe::Material;
use fretting::halfspace::Choice;
use fretting::model::Model;
use fretting::state::Foundation;
use fretting::stepping::{Load, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Profile};
use std::fmt::Write as _;
use std::process::Command;
use std::time::Instant;

const DEPTH: f64 = 7e-5;
const INCREMENTS: usize = 5;

/// One case in this process: prints `seconds_per_increment,newton_per_increment,krylov_per_newton,force_error`.
fn case(n: usize, choice: Choice, mu: f64) {
    let surface = ContactSurface::half_space(
        [[0.0, 0.1], [0.0, 0.1]],
        [n, n],
        Profile::Paraboloid { c: 0.005 },
        [true, true],
    )
    .unwrap();
    let model = Model::half_space(surface, Material::steel(), [true, true], choice);
    let t0 = Instant::now();
    let mut s = model.solver(Tribology { mu, wear: 0.0 }, SolverOptions::default()).unwrap();
    let setup = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let (mut newton, mut krylov) = (0, 0);
    for k in 1..=INCREMENTS {
        let r = s
            .step(
                1.0,
                Load::Patterns(&[]),
                Foundation { d_n: DEPTH * k as f64 / INCREMENTS as f64, ..Default::default() },
            )
            .unwrap();
        newton += r.newton.iterations;
        krylov += r.newton.krylov_iterations;
    }
    let per = t1.elapsed().as_secs_f64() / INCREMENTS as f64;
    let hertz = Hertz::indented(Material::steel().contact_modulus(), 100.0, DEPTH);
    let err = (4.0 * s.summary().force[0] - hertz.force) / hertz.force;
    println!(
        "{setup:e},{per:e},{},{},{err:e}",
        newton as f64 / INCREMENTS as f64,
        krylov as f64 / newton.max(1) as f64
    );
}

/// Peak resident memory of this process (kB).
fn peak_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() == 5 && args[1] == "--case" {
        let choice = if args[3] == "fft" { Choice::Fft } else { Choice::Dense };
        case(args[2].parse()?, choice, args[4].parse()?);
        eprintln!("peak {}", peak_kb());
        return Ok(());
    }
    let quick = args.iter().any(|a| a == "--quick");
    let grids: &[usize] =
        if quick { &[10, 16, 32] } else { &[10, 16, 24, 32, 48, 64, 96, 128, 192, 256] };
    // The dense W of n x n nodes holds 72 (n+1)^4 bytes: 48 x 48 is 415 MB.
    let dense_max = if quick { 16 } else { 48 };
    let mut csv = String::from("nodes,grid,compliance,mu,setup_s,seconds_per_increment,newton_per_increment,krylov_per_newton,force_error_frictionless_vs_hertz,peak_memory_mb\n");
    let mut series: Vec<(String, Vec<(f64, f64)>)> = vec![];
    let mut memory: Vec<(String, Vec<(f64, f64)>)> = vec![];
    for (compliance, mu) in [("dense", 0.0), ("dense", 0.3), ("fft", 0.0), ("fft", 0.3)] {
        let (mut time, mut mem) = (vec![], vec![]);
        for &n in grids.iter().filter(|&&n| compliance == "fft" || n <= dense_max) {
            let out = Command::new(std::env::current_exe()?)
                .args(["--case", &n.to_string(), compliance, &mu.to_string()])
                .output()?;
            let line = String::from_utf8_lossy(&out.stdout).trim().to_string();
            let peak: f64 = String::from_utf8_lossy(&out.stderr)
                .lines()
                .find_map(|l| l.strip_prefix("peak ")?.trim().parse().ok())
                .unwrap_or(f64::NAN);
            let f: Vec<f64> = line.split(',').filter_map(|x| x.parse().ok()).collect();
            if f.len() != 5 {
                eprintln!(
                    "{n}x{n} {compliance} mu = {mu}: failed: {}",
                    String::from_utf8_lossy(&out.stderr)
                );
                continue;
            }
            let nodes = (n + 1) * (n + 1);
            let mb = peak / 1024.0;
            eprintln!("{n}x{n} ({nodes} nodes) {compliance} mu = {mu}: setup {:.3} s, {:.4} s per increment, {:.1} Newton it/inc, {:.1} Krylov it/Newton it, force error {:+.2e}, peak {mb:.0} MB", f[0], f[1], f[2], f[3], f[4]);
            writeln!(
                csv,
                "{nodes},{n},{compliance},{mu},{:e},{:e},{},{},{:e},{mb:.1}",
                f[0], f[1], f[2], f[3], f[4]
            )?;
            time.push((nodes as f64, f[1]));
            mem.push((nodes as f64, mb));
        }
        let name =
            format!("{compliance} W, {}", if mu == 0.0 { "frictionless" } else { "mu = 0.3" });
        series.push((name.clone(), time));
        memory.push((name, mem));
    }
    let dir = if quick { "out" } else { "docs" };
    std::fs::create_dir_all(dir)?;
    std::fs::write(format!("{dir}/fft_scaling.csv"), &csv)?;
    let caption = format!(
        "quarter Hertz punch, 0.07 mm in {INCREMENTS} increments, each case in its own process; {}",
        common::study::machine_and_commit()
    );
    for (file, title, y, data) in [
        (
            "fft_scaling_time.png",
            "Half-space: seconds per increment against contact nodes",
            "seconds per increment",
            &series,
        ),
        (
            "fft_scaling_memory.png",
            "Half-space: peak memory against contact nodes",
            "peak resident memory (MB)",
            &memory,
        ),
    ] {
        common::plot::chart(
            std::path::Path::new(&format!("{dir}/{file}")),
            &common::plot::Chart {
                title,
                caption: &caption,
                x: "contact nodes",
                y,
                log: true,
                lines: true,
                points: true,
            },
            data,
        )?;
    }
    println!(
        "wrote {dir}/fft_scaling.csv, {dir}/fft_scaling_time.png, {dir}/fft_scaling_memory.png"
    );
    Ok(())
}
