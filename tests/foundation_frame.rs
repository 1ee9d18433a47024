//! The foundation's own frame (`Solver::set_foundation_frame`): a rigid motion of the
//! foundation given in a frame other than the contact nodes', projected onto each node.
mod common;
use common::Rng;
use fretting::scene::Scene;
use fretting::state::{Drive, State};
use fretting::stepping::{Load, Solver};

/// A steel block (0.2 x 0.2 x 0.1 m, 4 x 4 x 2 elements, its base fixed) under a
/// sphere (R = 50 m) on its top face, mu = 0.3, wear on: the contact frames are the
/// global (z, x, y).
fn block() -> Solver {
    let text = "title = \"block\"\n[body]\nyoung = 210e9\npoisson = 0.3\n\
        mesh.x = { from = -0.1, segments = [{ to = 0.1, elements = 4 }] }\n\
        mesh.y = { from = -0.1, segments = [{ to = 0.1, elements = 4 }] }\n\
        mesh.z = { from = -0.1, segments = [{ to = 0.0, elements = 2 }] }\n\
        supports = [{ face = \"zmin\", kind = \"fixed\" }]\n\
        [contact]\nface = \"zmax\"\nregion = [[-0.1, 0.1], [-0.1, 0.1]]\n\
        profile = { kind = \"sphere\", radius = 50.0 }\nmu = 0.3\nwear = 1e-11\n\
        [solver]\nstepping = \"fixed\"\n\
        [[program]]\nkind = \"ramp\"\nincrements = 1\nindentation = 1e-5\n";
    let scene = Scene::parse(text).unwrap();
    scene.model.solver(scene.tribology, scene.options).unwrap()
}

/// The foundation's frame turned by `theta` about y: N = (sin, 0, cos), T = (cos, 0,
/// -sin), O = y; on the block's frames a motion d of it is `M d` = (d_n cos + d_t sin,
/// -d_n sin + d_t cos, d_o) along the nodes' own.
fn turned_frame(theta: f64) -> ([[f64; 3]; 3], impl Fn([f64; 3]) -> [f64; 3]) {
    let (s, c) = theta.sin_cos();
    let frame = [[s, 0.0, c], [c, 0.0, -s], [0.0, 1.0, 0.0]];
    (frame, move |d: [f64; 3]| [d[0] * c + d[1] * s, -d[0] * s + d[1] * c, d[2]])
}

fn largest_difference(a: &State, b: &State) -> f64 {
    let scale = a.p.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    a.p.iter().zip(&b.p).map(|(x, y)| (x - y).abs() / scale).fold(0.0, f64::max)
}

/// Over random turns and paths (seeded, printed): the block driven in the turned
/// frame reaches the state of the block driven along its own frames by `M d`, to
/// Newton's tolerance (1e-10 of the forces; bound 1e-8); with the approach under
/// force control (the rig force of that state along N), the same state and the
/// same approach. Fails with the map's signs or rows wrong: the nodes carry a
/// tangential force of at least 1 % of the normal one.
#[test]
fn a_foundation_frame_of_its_own_moves_the_foundation_rigidly() {
    let seed: u64 =
        std::env::var("FRETTING_FRAME_SEED").ok().and_then(|v| v.parse().ok()).unwrap_or(20261225);
    eprintln!("seed {seed} (FRETTING_FRAME_SEED)");
    let mut rng = Rng(seed);
    for case in 0..4 {
        let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
        let theta = sign * (0.1 + 0.2 * rng.unit());
        let (frame, along) = turned_frame(theta);
        let path: Vec<[f64; 3]> = (1..=3)
            .map(|k| {
                let k = k as f64;
                [4e-6 * k, 1e-6 * (rng.unit() - 0.5) * k, 1e-6 * (rng.unit() - 0.5)]
            })
            .collect();
        let (mut own, mut turned) = (block(), block());
        turned.set_foundation_frame(Some(frame)).unwrap();
        let mut forced = block();
        forced.set_foundation_frame(Some(frame)).unwrap();
        for (k, d) in path.iter().enumerate() {
            let position = |v: [f64; 3]| v.map(Drive::Position);
            own.step_driven(1.0, Load::Patterns(&[]), position(along(*d)), None).unwrap();
            turned.step_driven(1.0, Load::Patterns(&[]), position(*d), None).unwrap();
            let error = largest_difference(own.state(), turned.state());
            let rig = turned.rig_force(own.state());
            let drive = [Drive::Force(rig[0]), Drive::Position(d[1]), Drive::Position(d[2])];
            forced.step_driven(1.0, Load::Patterns(&[]), drive, None).unwrap();
            let by_force = largest_difference(own.state(), forced.state());
            let approach = forced.state().foundation.d_n;
            eprintln!("case {case}, theta {theta:.3}, increment {k}: {error:.1e} by position, {by_force:.1e} by force, approach {approach:.6e} for {:.6e}", d[0]);
            assert!(error < 1e-8 && by_force < 1e-8, "case {case} increment {k}");
            assert!((approach - d[0]).abs() < 1e-8 * d[0]);
            // The nodes' own frames see the turned approach as a slide too.
            let p = &own.state().p;
            let (pn, pt): (f64, f64) =
                (0..p.len() / 3).fold((0.0, 0.0), |(a, b), i| (a + p[3 * i], b + p[3 * i + 1]));
            assert!(
                pt.abs() > 1e-2 * pn,
                "case {case} increment {k}: no tangential load ({pt:e} N of {pn:e} N)"
            );
        }
    }
}
