//! How running-in moves the crack-initiation site (issue 53): the half-space
//! fretting-wear scene (`examples/scenes/halfspace_fretting_wear.toml`: a sphere rubbed
//! at +-12 um in partial slip, k = 2e-9 1/Pa, 200 cycles), stepped through the library
//! with the scene's program, and at chosen cycles the stresses on the plane y = 0 from
//! the surface to 0.5 a at every increment (`halfspace::stress`), then the largest
//! Smith–Watson–Topper parameter over that cycle and where it is (`fatigue::over_box`,
//! planes every 10 degrees). Writes `docs/fretting_fatigue.csv` and
//! `docs/fretting_fatigue.png` (`--quick`: 5 cycles, into `out/`). Measured (2026-12-25,
//! 57 s): the site starts on the surface at the contact's edge (1.08 a, the first node
//! outside it) and moves, as the slip annulus wears, inward to 0.84 a by cycle 10 (the
//! node spacing is 0.12 a), where the largest SWT grows to 3.1 times its first cycle's
//! by cycle 200.
//!
//!     cargo run --release --example fretting_fatigue [-- --quick]
use fretting_examples as common;

use common::plot::{chart, Chart};
use common::study::machine_and_commit;
use fretting::bulk::Bulk;
use fretting::fatigue::{over_box, Planes};
use fretting::halfspace::stress::Tractions;
use fretting::scene::Scene;
use fretting::state::Foundation;
use fretting::stepping::Load;
use std::fmt::Write as _;
use std::path::Path;

/// The scene's program, written out: indentation 7e-5 m in 10 increments, then cycles
/// of +-1.2e-5 m along x in 5, 10 and 5 increments.
const INDENTATION: f64 = 7e-5;
const STROKE: f64 = 1.2e-5;

fn cycle_path() -> Vec<f64> {
    (1..=5)
        .map(|k| STROKE * k as f64 / 5.0)
        .chain((1..=10).map(|k| STROKE * (1.0 - 2.0 * k as f64 / 10.0)))
        .chain((1..=5).map(|k| -STROKE * (1.0 - k as f64 / 5.0)))
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let (cycles, watched, dir): (usize, Vec<usize>, &str) = if quick {
        (5, vec![1, 2, 3, 5], "out")
    } else {
        (200, vec![1, 2, 3, 5, 10, 20, 50, 100, 150, 200], "docs")
    };
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes/halfspace_fretting_wear.toml");
    let scene = Scene::parse_in(&std::fs::read_to_string(&path)?, path.parent().unwrap())?;
    let material = scene.model.body.material();
    let mut s = scene.model.solver(scene.tribology, scene.options)?;
    for k in 1..=10 {
        let f = Foundation { d_n: INDENTATION * k as f64 / 10.0, ..Default::default() };
        s.step(1.0, Load::Patterns(&[]), f)?;
    }
    // Hertz's radius of the scene's sphere (R = 100 m) at this indentation.
    let a = (100.0 * INDENTATION).sqrt();
    let depths: Vec<f64> = (0..6).map(|k| 0.1 * a * k as f64).collect();
    let planes = Planes::hemisphere(10.0)?;
    let mut csv = String::from("cycle,worn_volume_m3,max_swt_Pa,x_m,depth_m,x_over_a\n");
    let mut rows = Vec::new();
    for c in 1..=cycles {
        let mut history = Vec::new();
        for &d_t in &cycle_path() {
            s.step(
                1.0,
                Load::Patterns(&[]),
                Foundation { d_n: INDENTATION, d_t, ..Default::default() },
            )?;
            if watched.contains(&c) {
                let Bulk::HalfSpace(hs) = s.bulk() else { unreachable!("a half-space scene") };
                let t = Tractions::of(&hs.influence, &scene.model.surface, &s.state().p);
                history.push(t.on_box([-1.0, 1.0], [0.0, 0.0], &depths, material)?);
            }
        }
        if history.is_empty() {
            continue;
        }
        let criteria = over_box(&history, None, material, &planes, None)?;
        let (swt, [x, _, depth]) = criteria.largest(criteria.swt.iter().map(|c| c.value));
        let worn = s.summary().worn_volume;
        println!("cycle {c:>3}: worn volume {worn:.4e} m3, largest SWT {swt:.4e} Pa at x = {:+.3} a, depth {:.2} a", x / a, depth / a);
        writeln!(csv, "{c},{worn:e},{swt:e},{x:e},{depth:e},{}", x / a)?;
        rows.push((c as f64, swt, x / a));
    }
    std::fs::create_dir_all(dir)?;
    std::fs::write(format!("{dir}/fretting_fatigue.csv"), csv)?;
    let first = rows[0].1;
    let series = vec![
        ("largest SWT / cycle 1's".to_string(), rows.iter().map(|r| (r.0, r.1 / first)).collect()),
        // The contact is symmetric in x: the site's two sides tie, |x| is where it is.
        ("its site |x| / a".to_string(), rows.iter().map(|r| (r.0, r.2.abs())).collect()),
    ];
    let caption = machine_and_commit();
    let c = Chart {
        title: "Partial-slip fretting wear: the largest SWT and its site against the cycle",
        caption: &caption,
        x: "cycle",
        y: "SWT / SWT of cycle 1;  |x| / a",
        log: false,
        lines: true,
        points: true,
    };
    chart(Path::new(&format!("{dir}/fretting_fatigue.png")), &c, &series)?;
    println!("wrote {dir}/fretting_fatigue.csv and {dir}/fretting_fatigue.png");
    Ok(())
}
