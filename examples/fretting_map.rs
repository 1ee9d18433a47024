//! A fretting map on the half-space: normal load against tangential displacement
//! amplitude, each point classified as partial slip (a stick zone survives at the
//! amplitude) or gross slip, with the energy ratio A = W_cycle / (4 Q* d*) (about 0.2
//! marks the transition in the fretting literature), and the cracking axis: the second
//! cycle's largest Smith–Watson–Topper parameter on the plane y = 0 to 0.04 m deep and
//! its largest Ruiz fretting damage parameter on the surface (`fatigue::CycleHistory`).
//! Sphere R = 100 m on steel, half model 16 x 8, mu = 0.3, two cycles per point (the
//! second is measured). Writes `docs/fretting_map.csv` and `docs/fretting_map.png`
//! (`--quick`: 3 x 3 points, `out/`).
//!
//!     cargo run --release --example fretting_map [-- --quick]
use fretting_examples as common;

use fretting::bulk::Bulk;
use fretting::fatigue::{CycleHistory, Planes};
use fretting::fe::Material;
use fretting::halfspace::stress::Tractions;
use fretting::laws::Status;
use fretting::model::Model;
use fretting::state::Foundation;
use fretting::stepping::{Load, SolverOptions, Tribology};
use fretting::surface::{ContactSurface, Profile};
use std::fmt::Write as _;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let quick = std::env::args().any(|a| a == "--quick");
    let surface = ContactSurface::half_space(
        [[-0.12, 0.12], [0.0, 0.12]],
        [16, 8],
        Profile::Paraboloid { c: 0.005 },
        [false, true],
    )?;
    let model = Model::half_space(
        surface,
        Material::steel(),
        [false, true],
        fretting::halfspace::Choice::Auto,
    );
    let depths: Vec<f64> =
        if quick { vec![3e-5, 7e-5] } else { vec![2e-5, 3e-5, 4e-5, 5e-5, 6e-5, 7e-5] };
    let amplitudes: Vec<f64> =
        if quick { vec![3e-6, 3e-5] } else { (0..9).map(|k| 2e-6 * 1.6f64.powi(k)).collect() };
    let mut csv = String::from("indentation_m,normal_force_N,amplitude_m,tangential_force_amplitude_N,energy_per_cycle_J,energy_ratio,stick_nodes_at_amplitude,regime,max_swt_Pa,max_ruiz_fdp_Pa2m\n");
    let (planes, depths_below) = (Planes::hemisphere(10.0)?, [0.0, 0.01, 0.02, 0.03, 0.04]);
    let (mut partial, mut gross) = (vec![], vec![]);
    for &d in &depths {
        for &amp in &amplitudes {
            let mut s = model.solver(Tribology { mu: 0.3, wear: 0.0 }, SolverOptions::default())?;
            for k in 1..=5 {
                s.step(
                    1.0,
                    Load::Patterns(&[]),
                    Foundation { d_n: d * (k as f64 / 5.0), ..Default::default() },
                )?;
            }
            let p = 2.0 * s.summary().force[0];
            let (mut q_star, mut stick, mut e0) = (0.0f64, 0, 0.0);
            let mut history = CycleHistory::default();
            for cycle in 0..2 {
                if cycle == 1 {
                    e0 = s.state().dissipation;
                    history.start();
                }
                for k in 1..=16 {
                    let ph = k as f64 / 16.0;
                    let t = amp
                        * if ph <= 0.25 {
                            4.0 * ph
                        } else if ph <= 0.75 {
                            2.0 - 4.0 * ph
                        } else {
                            4.0 * ph - 4.0
                        };
                    s.step(1.0, Load::Patterns(&[]), Foundation { d_n: d, d_t: t, d_o: 0.0 })?;
                    if cycle == 1 {
                        let Bulk::HalfSpace(hs) = s.bulk() else {
                            return Err("not a half-space".into());
                        };
                        let field = Tractions::of(&hs.influence, &model.surface, &s.state().p)
                            .on_box([-0.12, 0.12], [0.0, 0.0], &depths_below, Material::steel())?;
                        let slips = field
                            .surface_nodes(&model.surface)?
                            .into_iter()
                            .map(|(j, [sx, sy])| {
                                [sx * s.state().slip_ref[j][0], sy * s.state().slip_ref[j][1]]
                            })
                            .collect();
                        history.push(field, slips);
                        q_star = q_star.max(2.0 * s.summary().force[1].abs());
                        if k == 4 {
                            stick =
                                s.state().status.iter().filter(|x| **x == Status::Stick).count();
                        }
                    }
                }
            }
            let w = 2.0 * (s.state().dissipation - e0);
            let ratio = w / (4.0 * q_star * amp);
            let regime = if stick > 0 { "partial slip" } else { "gross slip" };
            let c = history.finish(Material::steel(), &planes, None)?.ok_or("no whole cycle")?;
            let (swt, _) = c.largest(c.swt.iter().map(|x| x.value));
            let (ruiz, _) = c.largest(c.ruiz.iter().flatten().copied());
            eprintln!("P = {p:.3e} N, d* = {amp:.2e} m: Q* = {q_star:.3e} N, W = {w:.3e} J, A = {ratio:.3}, {regime}, SWT {swt:.3e} Pa, Ruiz {ruiz:.3e} Pa2 m");
            writeln!(
                csv,
                "{d:e},{p:e},{amp:e},{q_star:e},{w:e},{ratio:.4},{stick},{regime},{swt:e},{ruiz:e}"
            )
            .unwrap();
            if stick > 0 {
                partial.push((p, amp))
            } else {
                gross.push((p, amp))
            };
        }
    }
    let dir = if quick { "out" } else { "docs" };
    std::fs::create_dir_all(dir)?;
    std::fs::write(format!("{dir}/fretting_map.csv"), csv)?;
    let caption = format!(
        "regime in the second cycle (partial slip: a stick zone at the amplitude); {}",
        common::study::machine_and_commit()
    );
    common::plot::chart(
        std::path::Path::new(&format!("{dir}/fretting_map.png")),
        &common::plot::Chart {
            title: "Fretting map: sphere R = 100 m on a steel half-space, mu = 0.3",
            caption: &caption,
            x: "normal force P (N, full sphere)",
            y: "tangential displacement amplitude d* (m)",
            log: true,
            points: true,
            lines: false,
        },
        &[("partial slip".into(), partial), ("gross slip".into(), gross)],
    )?;
    println!("wrote {dir}/fretting_map.csv and {dir}/fretting_map.png");
    Ok(())
}
