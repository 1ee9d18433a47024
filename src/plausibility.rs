//! Warnings on a scene that parses but is probably not what its author meant: a modulus
//! off by 1e9 (GPa meant), a contact that never happens or falls on a node or two (mm
//! meant), a stroke out of scale with the patch. `fretting check` and `fretting run`
//! print them; nothing here refuses a scene.
use crate::program::{Ramp, Segment};
use crate::scene::Scene;

/// Moduli outside this range (Pa) are warned about: polymers to diamond.
pub const MODULI: [f64; 2] = [1e8, 1e12];

/// A contact of fewer nodes across its diameter is warned about.
pub const NODES_ACROSS: f64 = 5.0;

/// Wear per unit slip times `mu` at Hertz's peak pressure (`k p0 mu`) above which heavy
/// wear is warned about: at about 1 a slipping node's increments are refused
/// (`stepping`'s wear softening, docs/method.md "Heavy wear"); realistic k (1e-17 to
/// 1e-13 1/Pa) give 1e-8 to 1e-4 at a GPa.
pub const HEAVY_WEAR: f64 = 0.5;

/// The warnings on `scene`, each one line naming the key and what to check.
pub fn warnings(scene: &Scene) -> Vec<String> {
    let mut out = moduli(scene);
    let ramps: Vec<&Ramp> = scene.program.segments.iter().flat_map(Segment::ramps).collect();
    let top = |f: &dyn Fn(&Ramp) -> Option<f64>| {
        ramps.iter().filter_map(|r| f(r)).fold(f64::NEG_INFINITY, f64::max)
    };
    let indentation = top(&|r| r.indentation);
    let force = top(&|r| r.normal_force);
    let stroke = top(&|r| r.tangential.map(|t| t[0].hypot(t[1])));
    let loaded = ramps.iter().any(|r| r.loads.iter().any(|(_, a)| *a != 0.0));
    let surface = &scene.model.surface;
    let g_min = surface.gaps.iter().copied().fold(f64::INFINITY, f64::min);
    let normal_driven = ramps.iter().any(|r| r.normal_force.is_some());
    if !loaded && normal_driven && !(force > 0.0) {
        out.push(format!("program: the normal force is never above 0 (largest {force:e} N): the body and the foundation never touch"));
    }
    if !loaded && !normal_driven && !(indentation > g_min) {
        out.push(format!("program: the largest indentation {indentation:e} m does not reach the smallest initial gap {g_min:e} m: the foundation never touches the body (indentation is in m, positive towards the body)"));
    }
    let patch = patch_size(scene);
    if stroke > patch {
        out.push(format!("program: the tangential stroke {stroke:e} m exceeds the contact patch ({patch:e} m across): the contact would leave the patch (displacements are in m)"));
    }
    out.extend(hertz(scene, indentation - g_min, force, patch));
    out
}

/// Young's moduli of the body and the counter-body outside `MODULI`.
fn moduli(scene: &Scene) -> Vec<String> {
    let mut pairs = vec![("body.young", scene.file.body.young)];
    if let Some(c) = scene.model.counter {
        pairs.push(("counter-body.young", c.young));
    }
    pairs
        .into_iter()
        .filter(|(_, e)| !(MODULI[0]..=MODULI[1]).contains(e))
        .map(|(key, e)| {
            format!(
                "{key} = {e:e} Pa lies outside {:e}..{:e} Pa: the unit is Pa (steel: 210e9)",
                MODULI[0], MODULI[1]
            )
        })
        .collect()
}

/// The smallest extent of the contact surface across the global axes it spans, the
/// mirror images of a symmetric model included (m).
fn patch_size(scene: &Scene) -> f64 {
    let mirror = scene.model.symmetry_axes();
    (0..3)
        .map(|a| crate::regime::extent(scene.model.surface.xyz.iter(), a, &mirror))
        .filter(|e| *e > 0.0)
        .fold(f64::INFINITY, f64::min)
}

/// For a sphere, paraboloid or cylinder: Hertz's contact at the largest load (the
/// approach `d` of a sphere or the modelled part's normal force `force`) against the
/// node spacing and the patch, and its peak pressure's wear per unit slip.
fn hertz(scene: &Scene, d: f64, force: f64, patch: f64) -> Vec<String> {
    use crate::regime::Curvature;
    let Some((curvature, e_star)) = crate::regime::hertzian(scene) else { return vec![] };
    let (a, p0) = match curvature {
        _ if force > 0.0 => curvature.loaded(e_star, force / scene.model.modelled_fraction()),
        Curvature::Sphere { radius } if d > 0.0 => {
            let h = crate::analytic::Hertz::indented(e_star, radius, d);
            (h.radius, h.max_pressure)
        }
        _ => return vec![],
    };
    let surface = &scene.model.surface;
    let spacing = (surface.area() / surface.len() as f64).sqrt();
    let mut out = vec![];
    if 2.0 * a / spacing < NODES_ACROSS {
        out.push(format!("contact: Hertz's contact at the largest load (radius {a:.3e} m) spans about {:.1} nodes of spacing {spacing:.3e} m across: too few to resolve its pressure and stick zone ({NODES_ACROSS} or more; refine contact.elements or the mesh, or check the units: radius and region in m)", 2.0 * a / spacing));
    }
    if 2.0 * a > patch {
        out.push(format!("contact.region: Hertz's contact at the largest load ({:.3e} m across) is larger than the patch ({patch:.3e} m): enlarge the region", 2.0 * a));
    }
    let (k, mu) = (scene.tribology.wear, scene.tribology.mu);
    if k * p0 * mu > HEAVY_WEAR {
        out.push(format!("contact.wear: at Hertz's peak pressure {p0:.3e} Pa each metre of slip wears {:.3e} m, times mu {:.2}: near 1 a slipping node wears less under more pressure, and such increments are refused as heavy wear (realistic k are 1e-17 to 1e-13 1/Pa; reach a large wear with more cycles or --jump)", k * p0, k * p0 * mu));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The ball-on-flat scene draws no warning; the same with the modulus in GPa, the
    /// radius in mm, the region in mm, no normal force, a stroke of 25 m or a wear
    /// coefficient of 1e-8 1/Pa (k p0 mu about 4) draws the one that names it.
    #[test]
    fn implausible_scenes_are_named() {
        let text = include_str!("../examples/scenes/ball_on_flat.toml");
        let w = |t: &str| warnings(&Scene::parse(t).unwrap_or_else(|e| panic!("{e}")));
        assert!(w(text).is_empty(), "{:?}", w(text));
        let cases = [
            ("young = 70e9 ", "young = 70 ", "body.young = 7e1 Pa lies outside"),
            ("radius = 0.01 }", "radius = 10.0 }", "larger than the patch"),
            (
                "region = [[-4e-4, 4e-4], [0.0, 4e-4]]",
                "region = [[-4e-1, 4e-1], [0.0, 4e-1]]",
                "spans about 0.",
            ),
            ("normal-force = 25.0", "normal-force = 0.0", "the normal force is never above 0"),
            ("wear = 1e-12 ", "wear = 1e-8 ", "refused as heavy wear"),
            (
                "tangential = [1.0e-5, 0.0] }",
                "tangential = [25.0, 0.0] }",
                "exceeds the contact patch",
            ),
        ];
        let point = include_str!("../examples/scenes/halfspace_fretting.toml");
        let got = w(&point.replacen("indentation = 7e-5", "indentation = -7e-5", 1));
        assert!(got.iter().any(|m| m.contains("never touches the body")), "{got:?}");
        for (from, to, says) in cases {
            assert!(text.contains(from), "{from}");
            let got = w(&text.replacen(from, to, 1));
            assert!(got.iter().any(|m| m.contains(says)), "{to}: {got:?}");
        }
    }
}
