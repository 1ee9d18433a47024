//! Scene files (TOML, SI units): body, contact surface, tribology, solver settings, load
//! program and outputs. Unknown keys are rejected with their name and line (serde's
//! `deny_unknown_fields`); values are checked with the key named in the message.
//!
//! ```toml
//! title = "..."
//! [body]                      # the FE body: a box mesh of trilinear hexahedra
//! young = 210e9               # Pa
//! poisson = 0.3
//! mesh.x = { from = 0.0, segments = [{ to = 0.1, elements = 10 }, { to = 1.0, elements = 10, first = 0.01 }] }
//! supports = [{ face = "zmin", kind = "fixed" }, { face = "xmin", kind = "symmetry" }]
//! loads = [{ name = "Q1", faces = ["zmax"], pressure = 1.0 }]   # Pa per unit amplitude
//! [contact]
//! face = "zmax"
//! region = [[0.0, 0.1], [0.0, 0.1]]   # m, in the face's (s, t) axes
//! profile = { kind = "paraboloid", c = 5e-3 }
//! mu = 0.3
//! wear = 1e-11                # Archard k, 1/Pa
//! edge = "warn"               # contact reaching the patch's edge: "warn" (default) or "error"
//! [[program]]                 # ramps and cycles of ramps
//! kind = "ramp"
//! increments = 40
//! indentation = 7e-5          # m
//! ```
use crate::error::{invalid, Error, Result};
use crate::fe::{Body, Material, Support};
use crate::mesh::{geometric, uniform, BoxMesh, Face};
use crate::model::{BodyModel, LoadPattern, Model};
use crate::newton::Tolerance;
use crate::program::{Program, Ramp, Segment};
use crate::roughness::{HeightMap, Rms, SelfAffine};
use crate::stepping::{EdgePolicy, Penalty, SolverOptions, Statuses, Stepping, Tribology};
use crate::surface::{ContactSurface, Profile};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub title: String,
    #[serde(default)]
    pub description: String,
    pub body: BodySpec,
    pub contact: ContactSpec,
    #[serde(default)]
    pub solver: SolverSpec,
    pub program: Vec<SegmentSpec>,
    #[serde(default)]
    pub output: OutputSpec,
    /// The counter-body: rigid when absent (the paper's foundation), else
    /// `counter-body = { model = "half-space", young, poisson }`.
    #[serde(default, rename = "counter-body")]
    pub counter_body: Option<CounterBodySpec>,
    /// Where the files the scene names are found (the scene file's folder).
    #[serde(skip)]
    pub dir: std::path::PathBuf,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CounterBodySpec {
    /// "rigid" or "half-space" (an elastic half-space of `young`, `poisson`).
    pub model: String,
    pub young: Option<f64>,
    pub poisson: Option<f64>,
}

/// The counter-body's material: None for a rigid one.
/// The `[solver]` table's options, with `contact.edge`'s policy, validated.
fn solver_options(s: &SolverSpec, edge: Option<&str>) -> Result<SolverOptions> {
    let mut options = SolverOptions::default();
    if let Some(p) = s.penalty {
        options.penalty = match (p.per_weight, p.scale_free) {
            (Some(c), None) => Penalty::PerWeight(c),
            (None, Some(r)) => Penalty::ScaleFree(r),
            _ => return invalid!("solver.penalty", "give one of per-weight and scale-free"),
        };
    }
    if let Some(t) = s.tolerance {
        options.newton.tolerance = match (t.relative, t.paper_theta) {
            (Some(v), None) => Tolerance::Relative(v),
            (None, Some(v)) => Tolerance::PaperTheta(v),
            _ => return invalid!("solver.tolerance", "give one of relative and paper-theta"),
        };
    }
    if let Some(n) = s.max_iterations {
        options.newton.max_iterations = n;
    }
    if let Some(n) = s.max_cuts {
        options.max_cuts = n;
    }
    if let Some(c) = s.chord_steps {
        options.newton.chord_steps = c;
    }
    options.stepping = stepping(s)?;
    use crate::stepping::{Entry, WearRule};
    options.entry = choice(
        "solver.contact-entry",
        s.contact_entry.as_deref(),
        &[("interpolated", Entry::Interpolated), ("increment", Entry::Increment)],
    )?;
    options.statuses = choice(
        "solver.statuses",
        s.statuses.as_deref(),
        &[("after", Statuses::After), ("increment", Statuses::Increment)],
    )?;
    options.wear_rule = choice(
        "solver.wear-rule",
        s.wear_rule.as_deref(),
        &[("trapezoidal", WearRule::Trapezoidal), ("implicit", WearRule::Implicit)],
    )?;
    options.patch_edge =
        choice("contact.edge", edge, &[("warn", EdgePolicy::Warn), ("error", EdgePolicy::Refuse)])?;
    options.validate().map_err(|e| e.context("solver"))?;
    Ok(options)
}

/// The options of a `[solver]` table given as TOML text (a host's own steps: the
/// Python package's `Solver`), checked as a scene's are; a host's steps have no
/// program, so no cycle jumps.
pub fn solver_options_of(text: &str) -> Result<SolverOptions> {
    let spec: SolverSpec = toml::from_str(text)
        .map_err(|e| Error::invalid("solver", format!("solver options: {e}")))?;
    if spec.jump.is_some() {
        return invalid!(
            "solver.jump",
            "a cycle jump needs a scene's program of cycles; a host's own steps have none"
        );
    }
    solver_options(&spec, None)
}

/// A host's load program: the `[[program]]` tables of a TOML text, checked as a
/// scene's are (the Python package's CalculiX runs). A host's loads are its own, so
/// its ramps name no load patterns.
pub fn program_of(text: &str) -> Result<Program> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Programs {
        program: Vec<SegmentSpec>,
    }
    let spec: Programs =
        toml::from_str(text).map_err(|e| Error::invalid("program", format!("program: {e}")))?;
    program(&spec.program, &[])
}

/// The program of a scene's `[[program]]` segments over the load patterns `names`.
fn program(specs: &[SegmentSpec], names: &[String]) -> Result<Program> {
    let segments = specs
        .iter()
        .enumerate()
        .map(|(k, seg)| segment(seg, names, &format!("program[{k}]")))
        .collect::<Result<Vec<_>>>()?;
    Program::new(segments, names)
}

/// `solver.jump`: a tolerance strictly between 0 and 1.
fn jump_tolerance(t: f64) -> Result<f64> {
    if !(crate::error::finite("solver.jump", t)? > 0.0 && t < 1.0) {
        return invalid!("solver.jump", "jump = {t} must lie strictly between 0 and 1 (the tolerance of a cycle jump's error, relative to the largest wear gap)");
    }
    Ok(t)
}

/// The accuracy of adaptive stepping (the default) when none is given.
pub const DEFAULT_ACCURACY: f64 = 1e-2;

/// `solver.stepping` ("adaptive", the default, or "fixed", the paper's) and
/// `solver.accuracy` (adaptive only).
fn stepping(s: &SolverSpec) -> Result<Stepping> {
    let adaptive =
        choice("solver.stepping", s.stepping.as_deref(), &[("adaptive", true), ("fixed", false)])?;
    match (adaptive, s.accuracy) {
        (true, a) => Ok(Stepping::Adaptive { accuracy: a.unwrap_or(DEFAULT_ACCURACY) }),
        (false, None) => Ok(Stepping::Fixed),
        (false, Some(_)) => invalid!(
            "solver.accuracy",
            "an accuracy needs stepping = \"adaptive\" (fixed increments have none)"
        ),
    }
}

/// The value of the key `key` named `value` among `choices` (the first when absent).
fn choice<T: Copy>(key: &str, value: Option<&str>, choices: &[(&str, T)]) -> Result<T> {
    let Some(v) = value else { return Ok(choices[0].1) };
    match choices.iter().find(|(name, _)| *name == v) {
        Some((_, t)) => Ok(*t),
        None => {
            let names: Vec<&str> = choices.iter().map(|(name, _)| *name).collect();
            invalid!(key, "unknown value \"{v}\" ({})", names.join(", "))
        }
    }
}

/// `output.plot-ramp` picks a ramp of each cycle: refused without cycles or beyond them.
fn check_plot_ramp(plot_ramp: Option<usize>, program: &Program) -> Result<()> {
    let ramps_per_cycle =
        program
            .segments
            .iter()
            .filter_map(|s| {
                if let Segment::Cycles { ramps, .. } = s {
                    Some(ramps.len())
                } else {
                    None
                }
            })
            .max();
    match (plot_ramp, ramps_per_cycle) {
        (Some(_), None) => {
            return invalid!(
                "output.plot-ramp",
                "it picks a ramp of each cycle, and the program has no cycles"
            )
        }
        (Some(r), Some(n)) if r == 0 || r > n => {
            return invalid!(
                "output.plot-ramp",
                "{r} is not a ramp of a cycle: the program's cycles have ramps 1 to {n}"
            )
        }
        _ => {}
    }
    Ok(())
}

/// Every indentation target of the program must be smaller than the body's thickness
/// along the contact normal (the face `face`'s axis).
fn check_indentations(fe: &Body, face_name: &str, program: &[SegmentSpec]) -> Result<()> {
    let axis = &fe.mesh.axes[face(face_name, "contact.face")?.axis()];
    let thickness = axis[axis.len() - 1] - axis[0];
    for (k, seg) in program.iter().enumerate() {
        let targets = seg
            .indentation
            .into_iter()
            .chain(seg.ramps.iter().flatten().filter_map(|r| r.indentation));
        if let Some(d) = targets.into_iter().find(|d| d.abs() >= thickness) {
            return invalid!(format!("program[{k}].indentation"), "{d} m is not smaller than the body's thickness {thickness} m along the contact normal");
        }
    }
    Ok(())
}

fn counter_body(spec: &Option<CounterBodySpec>) -> Result<Option<Material>> {
    let Some(c) = spec else { return Ok(None) };
    match (c.model.as_str(), c.young, c.poisson) {
        ("rigid", None, None) => Ok(None),
        ("rigid", _, _) => {
            invalid!("counter-body", "a rigid counter-body takes no young or poisson")
        }
        ("half-space", Some(e), Some(nu)) => {
            Material::new(e, nu).map(Some).map_err(|e| e.context("counter-body"))
        }
        ("half-space", _, _) => {
            invalid!("counter-body", "an elastic half-space needs young (Pa) and poisson")
        }
        (other, _, _) => {
            invalid!("counter-body.model", "unknown model \"{other}\" (rigid, half-space)")
        }
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// "fe" (default): a box mesh of hexahedra; "half-space": only the surface.
    pub model: Option<String>,
    /// Young's modulus (Pa).
    pub young: f64,
    pub poisson: f64,
    pub mesh: Option<MeshSpec>,
    /// Half-space only: symmetry planes "xmin" (x = 0) and/or "ymin" (y = 0).
    #[serde(default)]
    pub symmetry: Vec<String>,
    /// Half-space only: how W is held, "auto" (default: dense up to 1600 contact nodes,
    /// an FFT operator above on uniform grids), "dense", "fft", or "periodic" (the patch
    /// is one period of a repeated surface: frictionless, the normal force prescribed).
    pub compliance: Option<String>,
    #[serde(default)]
    pub supports: Vec<SupportSpec>,
    #[serde(default)]
    pub loads: Vec<LoadSpec>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    pub x: AxisSpec,
    pub y: AxisSpec,
    pub z: AxisSpec,
}

/// Node coordinates along one axis: consecutive segments from `from`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    #[serde(default)]
    pub from: f64,
    pub segments: Vec<AxisSegment>,
}

/// `elements` intervals up to `to`: uniform, or graded geometrically from a `first`
/// interval length at the segment's start or to a `last` one at its end (m).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSegment {
    pub to: f64,
    pub elements: usize,
    pub first: Option<f64>,
    pub last: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    pub face: String,
    /// "fixed" (all components zero) or "symmetry" (normal component zero).
    pub kind: String,
}

/// A named load pattern: a uniform `pressure` (Pa, positive pushing into the body) or
/// `traction` (Pa, global axes) per unit amplitude on `faces`, optionally only on the
/// rectangle `region` of the face's (s, t) axes.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    pub name: String,
    pub faces: Vec<String>,
    pub pressure: Option<f64>,
    pub traction: Option<[f64; 3]>,
    pub region: Option<[[f64; 2]; 2]>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// The body face in contact (FE; default "zmax", the only one of a half-space).
    pub face: Option<String>,
    pub region: [[f64; 2]; 2],
    /// Half-space only: intervals of the uniform grid along s and t.
    pub elements: Option<[usize; 2]>,
    pub profile: ProfileSpec,
    /// Friction coefficient (-).
    pub mu: f64,
    /// Archard's wear coefficient k (1/Pa).
    #[serde(default)]
    pub wear: f64,
    /// Contact on the patch's edge (the patch may cut it off): "warn" (default: the
    /// run goes on, the progress line, history.csv and the summary say so) or "error"
    /// (the increment fails).
    pub edge: Option<String>,
}

/// Initial gap g(s, t) (m): `kind` = "flat", "paraboloid" (`c (s^2 + t^2)`, c in 1/m),
/// "sphere" (`radius` R in m: the paraboloid with c = 1/(2R)), "radial-quartic"
/// (`c (s^2 + t^2)^2`, 1/m^3), "square-quartic" (`c (s^4 + t^4)`, 1/m^3) or
/// "flat-punch" (a flat-ended circular punch of `radius` m, chamfered at 45°) or
/// "cylinder" (`radius` and `length` m, its axis along y, chamfered at 45° beyond
/// its ends).
///
/// Rough surfaces (heights h towards the foundation, m; the gap adds `max h - h`,
/// sampled bilinearly at the contact nodes, to `base`, a smooth profile, default flat):
/// "height-map" (`file`: CSV rows of heights along y, or a NumPy .npy 2-D array;
/// `spacing` = [hx, hy] m; `origin` = [x0, y0] m of the first sample, default [0, 0]) or
/// "self-affine" (generated: `hurst`, `rms-height` or `rms-slope`, `q-low`, `q-high`
/// rad/m, `seed`, `samples` = [nx, ny] of a periodic grid of `spacing` from `origin`).
/// A rough profile is not symmetric: model the whole surface.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct ProfileSpec {
    pub kind: String,
    pub c: Option<f64>,
    pub radius: Option<f64>,
    pub length: Option<f64>,
    pub file: Option<String>,
    pub spacing: Option<[f64; 2]>,
    pub origin: Option<[f64; 2]>,
    pub base: Option<Box<ProfileSpec>>,
    pub hurst: Option<f64>,
    pub rms_height: Option<f64>,
    pub rms_slope: Option<f64>,
    pub q_low: Option<f64>,
    pub q_high: Option<f64>,
    pub seed: Option<u64>,
    pub samples: Option<[usize; 2]>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct SolverSpec {
    /// `{ per-weight = c }` (r_i = c I_i, N/m^3) or `{ scale-free = rho }` (r_i = rho / W_ii).
    pub penalty: Option<PenaltySpec>,
    /// `{ relative = tol }` or `{ paper-theta = eps }` (N^2).
    pub tolerance: Option<ToleranceSpec>,
    pub max_iterations: Option<usize>,
    /// Halvings allowed for an increment Newton cannot finish.
    pub max_cuts: Option<usize>,
    /// "adaptive" (default: increments sub-divided until step doubling agrees within
    /// `accuracy`) or "fixed" (the paper's: each increment in one step).
    pub stepping: Option<String>,
    /// The relative accuracy of adaptive stepping (default `DEFAULT_ACCURACY`).
    pub accuracy: Option<f64>,
    /// "interpolated" (default) or "increment" (the paper's) (`stepping::Entry`).
    pub contact_entry: Option<String>,
    /// "trapezoidal" (default) or "implicit" (the paper's) (`stepping::WearRule`).
    pub wear_rule: Option<String>,
    /// "after" (default: an instant after the increment) or "increment" (the paper's;
    /// `stepping::Statuses`).
    pub statuses: Option<String>,
    /// Chord steps with the factored system of the same phase of the previous load
    /// cycle (default true; false: Newton alone, `newton::solve`).
    pub chord_steps: Option<bool>,
    /// Jump over cycles with this tolerance on each jump's wear-gap error, relative to
    /// the largest wear gap (`run::JumpChoice`; default: every cycle computed).
    pub jump: Option<f64>,
}

/// `solver.penalty`: one of its keys (a table of keys, so that an unknown or a second key
/// is refused by its name).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct PenaltySpec {
    pub per_weight: Option<f64>,
    pub scale_free: Option<f64>,
}

/// `solver.tolerance`: one of its keys.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct ToleranceSpec {
    pub relative: Option<f64>,
    pub paper_theta: Option<f64>,
}

/// A program segment: `kind = "ramp"` with the ramp's keys, or `kind = "cycles"` with
/// `repeat` and `ramps` (a list of ramps). (A plain struct rather than a tagged enum so
/// that parse errors keep the key's name and line.)
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    pub kind: String,
    pub increments: Option<usize>,
    pub duration: Option<f64>,
    pub indentation: Option<f64>,
    pub tangential: Option<[f64; 2]>,
    #[serde(rename = "normal-force")]
    pub normal_force: Option<f64>,
    #[serde(rename = "tangential-force")]
    pub tangential_force: Option<[f64; 2]>,
    #[serde(default)]
    pub loads: BTreeMap<String, f64>,
    pub repeat: Option<usize>,
    pub ramps: Option<Vec<RampSpec>>,
}

#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct RampSpec {
    pub increments: usize,
    /// s (default: 1 s per increment).
    pub duration: Option<f64>,
    /// Foundation indentation at the end (m).
    pub indentation: Option<f64>,
    /// Foundation tangential displacement (d_t, d_o) at the end (m).
    pub tangential: Option<[f64; 2]>,
    /// Instead of indentation: the normal force on the foundation at the end (N).
    pub normal_force: Option<f64>,
    /// Instead of tangential: the tangential forces (Q_t, Q_o) on the foundation (N).
    pub tangential_force: Option<[f64; 2]>,
    /// Load-pattern amplitudes at the end, by name.
    #[serde(default)]
    pub loads: BTreeMap<String, f64>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(default, deny_unknown_fields, rename_all = "kebab-case")]
pub struct OutputSpec {
    /// Write fields at the ramp ends of every `every`-th cycle (and of the first and
    /// last; every ramp end outside cycles).
    pub every: usize,
    /// Also write the deformed body (full field recovery) with each output.
    pub body: bool,
    /// The ramp (from 1) of each cycle whose outputs the profile plots compare
    /// (default: the last output's).
    pub plot_ramp: Option<usize>,
    /// Also the stresses below the surface on a box (a half-space body, or an FE body whose
    /// contact is on its top or bottom face).
    pub stresses: Option<StressSpec>,
    /// Also the crack-initiation criteria over cycles, on the box of `stresses`.
    pub fatigue: Option<FatigueSpec>,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec { every: 1, body: false, plot_ramp: None, stresses: None, fatigue: None }
    }
}

/// `[output.fatigue]`: Smith–Watson–Topper (and Fatemi–Socie with its constants) on
/// critical planes over every `every`-th cycle's stress history on the stresses' box
/// (`fatigue::over_box`), a row of fatigue.csv per such cycle.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct FatigueSpec {
    /// Degrees between the critical planes searched (0.5 to 30; default 10).
    #[serde(default = "FatigueSpec::default_plane_step")]
    pub plane_step: f64,
    /// The cycles evaluated: 1, 1 + every, 1 + 2 every, ... (default 1: every cycle).
    #[serde(default = "FatigueSpec::default_every")]
    pub every: usize,
    /// Fatemi–Socie's `k` (-) and the yield stress (Pa) it divides the normal stress by.
    pub fatemi_socie: Option<FatemiSocieSpec>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FatemiSocieSpec {
    pub k: f64,
    #[serde(rename = "yield")]
    pub yield_stress: f64,
}

impl FatigueSpec {
    fn default_plane_step() -> f64 {
        10.0
    }
    fn default_every() -> usize {
        1
    }

    /// The critical planes, or what is wrong with the table.
    pub fn planes(&self) -> Result<crate::fatigue::Planes> {
        let planes =
            crate::fatigue::Planes::hemisphere(self.plane_step).map_err(|e| e.context("output"))?;
        if self.every == 0 {
            return invalid!(
                "output.fatigue.every",
                "output.fatigue.every = 0: give 1 or more cycles"
            );
        }
        if let Some(FatemiSocieSpec { k, yield_stress }) = self.fatemi_socie {
            for (key, v) in [("k", k), ("yield", yield_stress)] {
                if !(v > 0.0 && v.is_finite()) {
                    return invalid!(
                        format!("output.fatigue.fatemi-socie.{key}"),
                        "output.fatigue.fatemi-socie.{key} = {v} must be positive and finite"
                    );
                }
            }
        }
        Ok(planes)
    }

    /// Whether cycle `cycle` (from 1) is one the criteria are evaluated over.
    pub fn evaluates(&self, cycle: usize) -> bool {
        cycle > 0 && (cycle - 1) % self.every == 0
    }
}

/// `[output.stresses]`: the box below the surface whose stresses each snapshot writes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct StressSpec {
    /// The deepest layer (m below the surface).
    pub depth: f64,
    /// Layers from the surface to `depth`, evenly spaced, both included.
    #[serde(default = "StressSpec::default_layers")]
    pub layers: usize,
    /// The box's extent along x and y (m; default: the whole surface, symmetry planes
    /// unfolded).
    pub x: Option<[f64; 2]>,
    pub y: Option<[f64; 2]>,
}

impl StressSpec {
    fn default_layers() -> usize {
        16
    }

    /// The layers' depths (m), or what is wrong with the table.
    pub fn depths(&self) -> Result<Vec<f64>> {
        if !(self.depth > 0.0 && self.depth.is_finite()) {
            return invalid!(
                "output.stresses.depth",
                "output.stresses.depth = {} m must be a positive depth below the surface",
                self.depth
            );
        }
        if !(2..=1000).contains(&self.layers) {
            return invalid!("output.stresses.layers", "output.stresses.layers = {} must be 2 to 1000 (the surface and the deepest layer included)", self.layers);
        }
        for (name, r) in [("x", self.x), ("y", self.y)] {
            if let Some([lo, hi]) = r {
                if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                    return invalid!(format!("output.stresses.{name}"), "output.stresses.{name} = [{lo}, {hi}] m must be a finite range [low, high]");
                }
            }
        }
        let last = (self.layers - 1) as f64;
        Ok((0..self.layers).map(|k| self.depth * k as f64 / last).collect())
    }
}

/// A parsed and checked scene, ready to run.
#[derive(Debug, Clone)]
pub struct Scene {
    pub file: SceneFile,
    pub model: Model,
    pub tribology: Tribology,
    pub options: SolverOptions,
    pub program: Program,
    /// `[solver] jump`: cycle jumping's tolerance (`run::JumpChoice`), none by default.
    pub jump: Option<f64>,
}

fn face(name: &str, key: &str) -> Result<Face> {
    Face::parse(name).ok_or_else(|| {
        Error::invalid(key, format!("unknown face \"{name}\" (xmin, xmax, ymin, ymax, zmin, zmax)"))
    })
}

fn axis(spec: &AxisSpec, key: &str) -> Result<Vec<f64>> {
    if spec.segments.is_empty() {
        return invalid!(&key, "needs at least one segment");
    }
    if !spec.from.is_finite() {
        return invalid!(format!("{key}.from"), "{key}.from = {} must be finite", spec.from);
    }
    let mut nodes = vec![spec.from];
    for (k, s) in spec.segments.iter().enumerate() {
        let key = format!("{key}.segments[{k}]");
        let a = *nodes.last().unwrap();
        if s.elements == 0 || !(s.to > a) || !s.to.is_finite() {
            return invalid!(
                &key,
                "needs elements >= 1 and to > {a}, got elements = {}, to = {}",
                s.elements,
                s.to
            );
        }
        for (name, h) in [("first", s.first), ("last", s.last)] {
            if let Some(h) = h.filter(|h| !(*h > 0.0 && h.is_finite())) {
                return invalid!(
                    format!("{key}.{name}"),
                    "{key}.{name} = {h} must be a positive length"
                );
            }
        }
        // Before the axis is built: each element along an axis is at least a slab of
        // hexahedra (`surface::NODE_BYTES` is far below what its DOFs take).
        let bytes = crate::sizes::product(&key, s.elements, crate::surface::NODE_BYTES)?;
        crate::sizes::require(
            &key,
            &format!("a mesh axis of {} elements", s.elements),
            bytes as u64,
        )?;
        let seg = match (s.first, s.last) {
            (None, None) => uniform(a, s.to, s.elements),
            (Some(h), None) => geometric(a, s.to, s.elements, h).map_err(|e| e.context(&key))?,
            (None, Some(h)) => {
                // Graded towards the end: mirror a grading from the end.
                let g = geometric(0.0, s.to - a, s.elements, h).map_err(|e| e.context(&key))?;
                g.iter().rev().map(|d| s.to - d).collect()
            }
            (Some(_), Some(_)) => return invalid!(&key, "give first or last, not both"),
        };
        nodes.extend_from_slice(&seg[1..]);
    }
    Ok(nodes)
}

fn profile(p: &ProfileSpec, dir: &Path) -> Result<Profile> {
    if p.kind == "height-map" || p.kind == "self-affine" {
        return rough(p, dir);
    }
    let rough_keys = [
        p.file.is_some(),
        p.spacing.is_some(),
        p.origin.is_some(),
        p.base.is_some(),
        p.hurst.is_some(),
        p.rms_height.is_some(),
        p.rms_slope.is_some(),
        p.q_low.is_some(),
        p.q_high.is_some(),
        p.seed.is_some(),
        p.samples.is_some(),
    ];
    if rough_keys.iter().any(|k| *k) {
        return invalid!("contact.profile", "kind \"{}\" is smooth; file, spacing, origin, base, hurst, rms-height, rms-slope, q-low, q-high, seed and samples belong to kind = \"height-map\" or \"self-affine\"", p.kind);
    }
    let key = "contact.profile";
    let value = |v: Option<f64>, name: &str| match v {
        Some(x) if x.is_finite() => Ok(x),
        Some(x) => invalid!(format!("{key}.{name}"), "{key}.{name} must be finite, got {x}"),
        None => invalid!(&key, "kind \"{}\" needs {name}", p.kind),
    };
    let only = |allowed: &[&str]| {
        let given = [("c", p.c), ("radius", p.radius), ("length", p.length)];
        match given.iter().find(|(name, v)| v.is_some() && !allowed.contains(name)) {
            Some((name, _)) => {
                invalid!(&key, "kind \"{}\" takes no {name} (its parameters: {allowed:?})", p.kind)
            }
            None => Ok(()),
        }
    };
    // The gap must open away from the contact point: a negative c would make it close.
    let value = |v: Option<f64>, name: &str| {
        let x = value(v, name)?;
        if x < 0.0 {
            return invalid!(format!("{key}.{name}"), "{x} must be >= 0: the gap c (...) of kind \"{}\" would close away from the centre, the body would hit the foundation at the patch's rim first", p.kind);
        }
        Ok(x)
    };
    let positive = |v: Option<f64>, name: &str| -> Result<f64> {
        let x = value(v, name)?;
        if !(x > 0.0) {
            return invalid!(format!("{key}.{name}"), "{key}.{name} must be positive, got {x}");
        }
        Ok(x)
    };
    let radius = || only(&["radius"]).and(positive(p.radius, "radius"));
    let c = || only(&["c"]).and(value(p.c, "c"));
    Ok(match p.kind.as_str() {
        "flat" => only(&[]).map(|_| Profile::Flat)?,
        "paraboloid" => Profile::Paraboloid { c: c()? },
        "sphere" => Profile::Paraboloid { c: 0.5 / radius()? },
        "radial-quartic" => Profile::RadialQuartic { c: c()? },
        "square-quartic" => Profile::SquareQuartic { c: c()? },
        "flat-punch" => Profile::FlatPunch { radius: radius()? },
        "cylinder" => {
            only(&["radius", "length"])?;
            Profile::Cylinder { radius: positive(p.radius, "radius")?, length: positive(p.length, "length")? }
        }
        other => return invalid!(format!("{key}.kind"), "unknown profile \"{other}\" (flat, paraboloid, sphere, radial-quartic, square-quartic, flat-punch, cylinder, height-map, self-affine)"),
    })
}

/// A rough profile: a height map read or generated, on a smooth base.
fn rough(p: &ProfileSpec, dir: &Path) -> Result<Profile> {
    let key = format!("contact.profile (kind \"{}\")", p.kind);
    if p.c.is_some() || p.radius.is_some() || p.length.is_some() {
        return invalid!(&key, "c, radius and length belong to a smooth profile; give it as base = {{ kind = \"sphere\", radius = ... }}");
    }
    let base = match &p.base {
        Some(b) if b.kind == "height-map" || b.kind == "self-affine" => {
            return invalid!(&key, "base must be a smooth profile")
        }
        Some(b) => profile(b, dir).map_err(|e| e.context("contact.profile.base"))?,
        None => Profile::Flat,
    };
    let Some(spacing) = p.spacing else {
        return invalid!(format!("{key}.spacing"), "{key} needs spacing = [hx, hy] (m)");
    };
    let origin = p.origin.unwrap_or([0.0, 0.0]);
    let map = if p.kind == "height-map" {
        if [
            p.hurst.is_some(),
            p.rms_height.is_some(),
            p.rms_slope.is_some(),
            p.q_low.is_some(),
            p.q_high.is_some(),
            p.seed.is_some(),
            p.samples.is_some(),
        ]
        .iter()
        .any(|k| *k)
        {
            return invalid!(&key, "hurst, rms-height, rms-slope, q-low, q-high, seed and samples belong to kind = \"self-affine\"");
        }
        let Some(file) = &p.file else {
            return invalid!(format!("{key}.file"), "{key} needs file = \"heights.csv\" (or .npy)");
        };
        HeightMap::read(&dir.join(file), origin, spacing).map_err(|e| e.context(&key))?
    } else {
        if p.file.is_some() {
            return invalid!(&key, "file belongs to kind = \"height-map\"");
        }
        let need = |v: Option<f64>, name: &str| {
            v.ok_or_else(|| Error::invalid(format!("{key}.{name}"), format!("{key} needs {name}")))
        };
        let rms = match (p.rms_height, p.rms_slope) {
            (Some(h), None) => Rms::Height(h),
            (None, Some(s)) => Rms::Slope(s),
            _ => {
                return invalid!(
                    format!("{key}.rms-height"),
                    "{key} needs rms-height or rms-slope (one of them)"
                )
            }
        };
        let Some(samples) = p.samples else {
            return invalid!(format!("{key}.samples"), "{key} needs samples = [nx, ny]");
        };
        let Some(seed) = p.seed else {
            return invalid!(
                format!("{key}.seed"),
                "{key} needs seed (the same seed gives the same surface)"
            );
        };
        let s = SelfAffine {
            hurst: need(p.hurst, "hurst")?,
            rms,
            q_low: need(p.q_low, "q-low")?,
            q_high: need(p.q_high, "q-high")?,
            seed,
        };
        s.generate(origin, spacing, samples).map_err(|e| e.context(&key))?
    };
    Ok(Profile::Rough { base: Box::new(base), map: std::sync::Arc::new(map) })
}

fn segment(s: &SegmentSpec, names: &[String], key: &str) -> Result<Segment> {
    let has_ramp_keys = s.increments.is_some()
        || s.duration.is_some()
        || s.indentation.is_some()
        || s.tangential.is_some()
        || s.normal_force.is_some()
        || s.tangential_force.is_some()
        || !s.loads.is_empty();
    match s.kind.as_str() {
        "ramp" => {
            if s.repeat.is_some() || s.ramps.is_some() {
                return invalid!(
                    &key,
                    "a ramp takes no repeat or ramps (those belong to kind = \"cycles\")"
                );
            }
            let Some(increments) = s.increments else {
                return invalid!(&key, "a ramp needs increments");
            };
            let r = RampSpec {
                increments,
                duration: s.duration,
                indentation: s.indentation,
                tangential: s.tangential,
                normal_force: s.normal_force,
                tangential_force: s.tangential_force,
                loads: s.loads.clone(),
            };
            Ok(Segment::Ramp(ramp(&r, names, key)?))
        }
        "cycles" => {
            if has_ramp_keys {
                return invalid!(
                    &key,
                    "cycles take repeat and ramps; increments and targets go in each ramp"
                );
            }
            let (Some(repeat), Some(ramps)) = (s.repeat, &s.ramps) else {
                return invalid!(&key, "cycles need repeat and ramps");
            };
            let ramps = ramps
                .iter()
                .enumerate()
                .map(|(j, r)| ramp(r, names, &format!("{key}.ramps[{j}]")))
                .collect::<Result<_>>()?;
            Ok(Segment::Cycles { repeat, ramps })
        }
        other => invalid!(format!("{key}.kind"), "unknown segment \"{other}\" (ramp, cycles)"),
    }
}

fn ramp(r: &RampSpec, names: &[String], key: &str) -> Result<Ramp> {
    let loads = r
        .loads
        .iter()
        .map(|(name, a)| match names.iter().position(|n| n == name) {
            Some(i) => Ok((i, *a)),
            None => invalid!(
                format!("{key}.loads"),
                "no load pattern named \"{name}\" (defined: {names:?})"
            ),
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(Ramp {
        increments: r.increments,
        duration: r.duration,
        indentation: r.indentation,
        tangential: r.tangential,
        normal_force: r.normal_force,
        tangential_force: r.tangential_force,
        loads,
    })
}

/// The finite-element body of a scene, its contact surface and load patterns.
fn fe_body(
    b: &BodySpec,
    c: &ContactSpec,
    material: Material,
    profile: Profile,
) -> Result<(BodyModel, ContactSurface, Vec<LoadPattern>)> {
    let Some(m) = &b.mesh else {
        return invalid!("body.mesh", "a finite-element body needs mesh.x, mesh.y and mesh.z");
    };
    if !b.symmetry.is_empty() || c.elements.is_some() || b.compliance.is_some() {
        return invalid!("body.model", "body.symmetry, body.compliance and contact.elements belong to model = \"half-space\"; an FE body takes supports and its mesh's node lines");
    }
    let count = |a: &AxisSpec, key: &str| {
        a.segments
            .iter()
            .try_fold(0usize, |n, s| n.checked_add(s.elements))
            .ok_or_else(|| Error::invalid(key, "the element counts overflow"))
    };
    let elements =
        [count(&m.x, "body.mesh.x")?, count(&m.y, "body.mesh.y")?, count(&m.z, "body.mesh.z")?];
    crate::sizes::require(
        "body.mesh",
        &format!("body.mesh of {} x {} x {} elements", elements[0], elements[1], elements[2]),
        crate::mesh::assembly_bytes(elements)?,
    )?;
    let mesh = BoxMesh::new(
        axis(&m.x, "body.mesh.x")?,
        axis(&m.y, "body.mesh.y")?,
        axis(&m.z, "body.mesh.z")?,
    )?;
    let supports = b
        .supports
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let key = format!("body.supports[{k}]");
            let f = face(&s.face, &format!("{key}.face"))?;
            match s.kind.as_str() {
                "fixed" => Ok(Support::Fixed(f)),
                "symmetry" => Ok(Support::Symmetry(f)),
                other => {
                    invalid!(format!("{key}.kind"), "unknown support \"{other}\" (fixed, symmetry)")
                }
            }
        })
        .collect::<Result<Vec<_>>>()?;
    let body = Body::new(mesh, material, supports)?;
    let contact_face = face(c.face.as_deref().unwrap_or("zmax"), "contact.face")?;
    if let Some(k) = body
        .supports
        .iter()
        .position(|s| matches!(s, Support::Fixed(f) | Support::Symmetry(f) if *f == contact_face))
    {
        return invalid!(
            "contact.face",
            "\"{}\" carries body.supports[{k}]: its nodes cannot move towards the foundation",
            c.face.as_deref().unwrap_or("zmax")
        );
    }
    let surface = ContactSurface::on_face(&body.mesh, contact_face, c.region, profile)
        .map_err(|e| e.context("contact"))?;
    held_by_contact(&body, &surface)?;
    let mut patterns = Vec::new();
    for (k, l) in b.loads.iter().enumerate() {
        let key = format!("body.loads[{k}] \"{}\"", l.name);
        if patterns.iter().any(|p: &LoadPattern| p.name == l.name) {
            return invalid!(&key, "a load pattern of that name already exists");
        }
        if l.faces.is_empty() {
            return invalid!(format!("{key}.faces"), "needs at least one face");
        }
        let mut force = vec![0.0; body.n_free];
        for name in &l.faces {
            let f = face(name, &format!("{key}.faces"))?;
            let t = match (l.pressure, l.traction) {
                (Some(p), None) => {
                    let mut t = [0.0; 3];
                    t[f.axis()] = -p * f.sign();
                    t
                }
                (None, Some(t)) => t,
                _ => return invalid!(&key, "give pressure or traction (exactly one)"),
            };
            let part = body.traction_load(f, l.region, t).map_err(|e| e.context(&key))?;
            force.iter_mut().zip(part).for_each(|(a, b)| *a += b);
        }
        patterns.push(LoadPattern { name: l.name.clone(), force });
    }
    Ok((BodyModel::Fe(body), surface, patterns))
}

/// Refuses rigid-body modes (those the supports leave free) that no contact node's
/// normal sees: the unilateral contact can hold a mode only through the normal
/// components of its motion at the contact nodes (friction alone cannot, and mu may be
/// 0), so the matrix of those components must have full column rank.
fn held_by_contact(body: &Body, surface: &ContactSurface) -> Result<()> {
    let modes = body.rigid_modes();
    if modes.is_empty() {
        return Ok(());
    }
    let m = modes.len();
    let mut ntn = nalgebra::DMatrix::<f64>::zeros(m, m);
    for (i, &node) in surface.nodes.iter().enumerate() {
        let n = surface.frames[i][0];
        let dofs = body.node_dofs(node);
        let row: Vec<f64> = modes
            .iter()
            .map(|r| (0..3).map(|c| dofs[c].map_or(0.0, |d| n[c] * r[d])).sum())
            .collect();
        for a in 0..m {
            for b in 0..m {
                ntn[(a, b)] += row[a] * row[b];
            }
        }
    }
    let eig = nalgebra::SymmetricEigen::new(ntn.clone());
    let scale = modes
        .iter()
        .map(|r| r.iter().map(|v| v * v).sum::<f64>())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let free = eig.eigenvalues.iter().filter(|v| **v <= 1e-10 * scale).count();
    if free > 0 {
        return invalid!(
            "body.supports",
            "the supports leave {m} rigid-body mode(s), and {free} of them move no contact node towards the foundation (a translation or rotation in the contact plane): \
             the contact cannot hold them; add supports (e.g. symmetry planes) that fix them"
        );
    }
    Ok(())
}

/// Refuses a symmetry plane about which the scene is not symmetric: the model's
/// mirror image must carry the mirrored contact, so the foundation may not move across
/// the plane (a tangential displacement along its normal) and the profile, even about
/// s = 0 and t = 0, must be even about the plane too.
fn symmetric(
    model: &Model,
    program: &Program,
    profile: &Profile,
    contact_face: &str,
) -> Result<()> {
    for (k, seg) in program.segments.iter().enumerate() {
        for d in seg.ramps().iter().flat_map(|r| r.tangential.into_iter().chain(r.tangential_force))
        {
            model.check_tangential(d).map_err(|e| e.context(format!("program[{k}]")))?;
        }
    }
    let [sa, ta] = face(contact_face, "contact.face")?.plane_axes();
    for (a, x0) in model.symmetry_axes() {
        if !profile.is_even() {
            return invalid!("contact.profile", "contact.profile is rough, not symmetric about the symmetry plane {} = {x0}: model the whole surface", ["x", "y", "z"][a]);
        }
        if *profile != Profile::Flat && (a == sa || a == ta) && x0 != 0.0 {
            return invalid!("contact.profile", "contact.profile is even about {name} = 0, not about the symmetry plane {name} = {x0}", name = ["x", "y", "z"][a]);
        }
    }
    Ok(())
}

/// An elastic half-space: only the contact surface, a uniform grid of
/// `contact.elements` on `contact.region` of z = 0, symmetry planes by images.
fn half_space(
    b: &BodySpec,
    c: &ContactSpec,
    material: Material,
    profile: Profile,
) -> Result<(BodyModel, ContactSurface, Vec<LoadPattern>)> {
    if b.mesh.is_some() || !b.supports.is_empty() || !b.loads.is_empty() {
        return invalid!("body.model", "body.model = \"half-space\" takes no mesh, supports or loads (drive it with the foundation; symmetry planes go in body.symmetry)");
    }
    if c.face.as_deref().is_some_and(|f| f != "zmax") {
        return invalid!("contact.face", "a half-space's surface is z = 0 (\"zmax\")");
    }
    let Some(elements) = c.elements else {
        return invalid!(
            "contact.elements",
            "a half-space needs the grid of its patch, e.g. [10, 10]"
        );
    };
    crate::sizes::product(
        "contact.elements",
        elements[0].saturating_add(1),
        elements[1].saturating_add(1),
    )?;
    let compliance = match b.compliance.as_deref().unwrap_or("auto") {
        "auto" => crate::halfspace::Choice::Auto,
        "dense" => crate::halfspace::Choice::Dense,
        "fft" => crate::halfspace::Choice::Fft,
        "periodic" => crate::halfspace::Choice::Periodic,
        other => {
            return invalid!(
                "body.compliance",
                "unknown choice \"{other}\" (auto, dense, fft, periodic)"
            )
        }
    };
    let mut symmetry = [false; 2];
    for (k, name) in b.symmetry.iter().enumerate() {
        match name.as_str() {
            "xmin" => symmetry[0] = true,
            "ymin" => symmetry[1] = true,
            other => return invalid!(format!("body.symmetry[{k}]"), "\"{other}\" is not a symmetry plane of a half-space (xmin = the plane x = 0, ymin = y = 0)"),
        }
    }
    for a in 0..2 {
        if symmetry[a] && c.region[a][0] != 0.0 {
            return invalid!(
                "contact.region",
                "with the symmetry plane {} = 0 the patch must start at 0, got {}",
                ["x", "y"][a],
                c.region[a][0]
            );
        }
    }
    let surface = if compliance == crate::halfspace::Choice::Periodic {
        // One period: contact.elements nodes per axis, the far end the first node's image.
        if symmetry.contains(&true) {
            return invalid!(
                "body.symmetry",
                "a periodic half-space (body.compliance = \"periodic\") takes no symmetry planes"
            );
        }
        ContactSurface::periodic(c.region, elements, profile)
    } else {
        ContactSurface::half_space(c.region, elements, profile, symmetry)
    };
    let surface = surface.map_err(|e| e.context("contact"))?;
    Ok((BodyModel::HalfSpace { material, symmetry, compliance }, surface, vec![]))
}

impl Scene {
    pub fn from_file(path: &Path) -> Result<Scene> {
        Ok(Scene::load(path)?.0)
    }

    /// Scene files are a few kB; larger ones (a runaway title, /dev/zero) are refused
    /// before they are read in full.
    pub const MAX_FILE_BYTES: u64 = 1 << 20;

    /// The text of the scene file `path`, refused above `MAX_FILE_BYTES`.
    pub fn read(path: &Path) -> Result<String> {
        let key = path.display().to_string();
        let bytes = crate::sizes::read_bounded(path, Self::MAX_FILE_BYTES, &key, "a scene file")?;
        match String::from_utf8(bytes) {
            Ok(text) => Ok(text),
            Err(_) => invalid!(&key, "a scene file is text (UTF-8); this one is not"),
        }
    }

    /// The scene of the file `path` (files it names found next to it) and its text.
    pub fn load(path: &Path) -> Result<(Scene, String)> {
        let text = Scene::read(path)?;
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        let scene = Scene::parse_in(&text, dir).map_err(|e| e.in_file(path))?;
        Ok((scene, text))
    }

    /// Parses and checks a scene, and builds its model; files it names (height maps)
    /// are found relative to the current directory.
    pub fn parse(text: &str) -> Result<Scene> {
        Scene::parse_in(text, Path::new("."))
    }

    /// `parse`, with the files a scene names relative to `dir` (the scene file's folder).
    pub fn parse_in(text: &str, dir: &Path) -> Result<Scene> {
        let mut file: SceneFile =
            toml::from_str(text).map_err(|e| Error::invalid("", format!("scene file: {e}")))?;
        file.dir = dir.to_path_buf();
        Scene::build(file)
    }

    /// The quick variant used by tests and `--quick`: at most `QUICK_CYCLES` cycles
    /// per cycles segment, everything else as the scene says.
    pub fn quick(self) -> Result<Scene> {
        let mut file = self.file;
        for s in &mut file.program {
            if let Some(r) = &mut s.repeat {
                *r = (*r).min(Self::QUICK_CYCLES);
            }
        }
        file.output.every = file.output.every.min(Self::QUICK_CYCLES);
        Scene::build(file)
    }
    pub const QUICK_CYCLES: usize = 5;

    /// Checks a parsed scene file and builds its model.
    pub fn build(file: SceneFile) -> Result<Scene> {
        let b = &file.body;
        let c = &file.contact;
        let material = Material::new(b.young, b.poisson).map_err(|e| e.context("body"))?;
        let profile = profile(&c.profile, &file.dir)?;
        let (body, surface, patterns) = match b.model.as_deref().unwrap_or("fe") {
            "fe" => fe_body(b, c, material, profile.clone())?,
            "half-space" => half_space(b, c, material, profile.clone())?,
            other => return invalid!("body.model", "unknown model \"{other}\" (fe, half-space)"),
        };
        let tribology = Tribology { mu: c.mu, wear: c.wear };
        tribology.validate().map_err(|e| e.context("contact"))?;
        let mut options = solver_options(&file.solver, c.edge.as_deref())?;
        if file.output.every == 0 {
            return invalid!("output.every", "output.every must be >= 1");
        }
        let names: Vec<String> = patterns.iter().map(|p| p.name.clone()).collect();
        let program = program(&file.program, &names)?;
        options.travel_per_increment = program.travel_per_increment();
        check_plot_ramp(file.output.plot_ramp, &program)?;
        if let Some(st) = &file.output.stresses {
            st.depths()?;
            let face = c.face.as_deref().unwrap_or("zmax");
            if body.fe().is_some() && !matches!(face, "zmax" | "zmin") {
                return invalid!("output.stresses", "output.stresses of a finite-element body needs the contact on its top or bottom face (contact.face = \"zmax\" or \"zmin\", here \"{face}\"): the box's depths are taken along z from it");
            }
        }
        if let Some(f) = &file.output.fatigue {
            f.planes()?;
            if file.output.stresses.is_none() {
                return invalid!(
                    "output.fatigue",
                    "output.fatigue needs [output.stresses]: the criteria are evaluated on its box"
                );
            }
        }
        if let Some(fe) = body.fe() {
            check_indentations(fe, c.face.as_deref().unwrap_or("zmax"), &file.program)?;
        }
        let counter = counter_body(&file.counter_body)?;
        // The body's displacement field, for its snapshots or its stresses.
        let full_fields =
            file.output.body || (file.output.stresses.is_some() && body.fe().is_some());
        let model = Model { body, surface, patterns, counter, full_fields };
        symmetric(&model, &program, &profile, c.face.as_deref().unwrap_or("zmax"))?;
        crate::sizes::require(
            "body",
            "the condensed model (K, its factor and W, estimated)",
            model.memory_estimate(),
        )?;
        let jump = file.solver.jump.map(jump_tolerance).transpose()?;
        Ok(Scene { file, model, tribology, options, program, jump })
    }

    /// Whether the ramp end of `step` is an output point under `output.every`.
    pub fn is_output(&self, step: &crate::program::Step) -> bool {
        let every = self.file.output.every;
        step.ramp_end
            && (step.cycle <= 1 || step.cycle % every == 0 || step.cycle == self.program.cycles())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HALF_SPACE: &str = include_str!("../examples/scenes/halfspace_hertz.toml");

    const MINIMAL: &str = r#"
title = "small"
[body]
young = 210e9
poisson = 0.3
mesh.x = { segments = [{ to = 0.1, elements = 2 }] }
mesh.y = { segments = [{ to = 0.1, elements = 2 }] }
mesh.z = { from = -0.1, segments = [{ to = 0.0, elements = 2, last = 0.03 }] }
supports = [{ face = "zmin", kind = "fixed" }]
loads = [{ name = "Q", faces = ["xmax", "ymax"], pressure = 1.0 }]
[contact]
face = "zmax"
region = [[0.0, 0.1], [0.0, 0.1]]
profile = { kind = "sphere", radius = 100.0 }
mu = 0.3
[[program]]
kind = "ramp"
increments = 2
indentation = 1e-5
loads = { Q = 1e6 }
[[program]]
kind = "cycles"
repeat = 3
ramps = [{ increments = 1, tangential = [1e-6, 0.0] }, { increments = 1, tangential = [-1e-6, 0.0] }]
"#;

    /// A host's program is a scene's `[[program]]` tables, with its checks and keys.
    #[test]
    fn a_hosts_program_is_parsed_and_checked_as_a_scenes() {
        let cycles = r#"
[[program]]
kind = "ramp"
increments = 2
indentation = 1e-5
[[program]]
kind = "cycles"
repeat = 3
ramps = [{ increments = 1, tangential = [1e-6, 0.0] }, { increments = 1, tangential = [-1e-6, 0.0] }]
"#;
        let p = program_of(cycles).unwrap();
        assert_eq!((p.len(), p.cycles()), (8, 3));
        let loads = cycles.replace("indentation = 1e-5", "loads = { Q = 1.0 }");
        let e = program_of(&loads).unwrap_err();
        assert_eq!(e.subject(), "program[0].loads", "{e}");
        let e = program_of(&cycles.replace("repeat = 3", "repeat = 3\nrepeats = 2")).unwrap_err();
        assert!(e.to_string().contains("repeats"), "{e}");
        let e = program_of(&cycles.replace("increments = 2", "increments = 0")).unwrap_err();
        assert_eq!(e.subject(), "program[0].increments", "{e}");
    }

    #[test]
    fn parses_a_scene_and_builds_its_model() {
        let s = Scene::parse(MINIMAL).unwrap();
        assert_eq!(s.model.surface.len(), 9);
        assert_eq!(s.model.patterns.len(), 1);
        assert_eq!(s.program.len(), 8);
        let z = &s.model.body.fe().unwrap().mesh.axes[2];
        assert!((z[2] - z[1] - 0.03).abs() < 1e-12, "last = 0.03 at the contact face: {z:?}");
        assert!((s.model.surface.gaps[1] - 0.5 / 100.0 * 0.05 * 0.05).abs() < 1e-18);
        // Pressure on xmax pushes in -x: total force -1 N/Pa times the face area.
        let f = &s.model.patterns[0].force;
        let b = s.model.body.fe().unwrap();
        let fx: f64 = (0..b.mesh.n_nodes()).filter_map(|n| b.node_dofs(n)[0]).map(|d| f[d]).sum();
        // The fixed bottom takes the share of the bottom nodes (half the lowest element, 0.07 m high).
        assert!((fx + 0.1 * (0.1 - 0.035)).abs() < 1e-15, "{fx}");
    }

    fn error_of(text: &str) -> String {
        Scene::parse(text).unwrap_err().to_string()
    }

    #[test]
    fn malformed_scenes_name_the_key() {
        let e = error_of(&MINIMAL.replace("mu = 0.3", "mu = 0.3\nfriction = 0.2"));
        assert!(e.contains("unknown field `friction`") && e.contains("line 16"), "{e}");
        let e = error_of(&MINIMAL.replace("mu = 0.3", "mu = -0.3"));
        assert!(e.contains("contact.mu") && e.contains("-0.3"), "{e}");
        let e = error_of(&MINIMAL.replace("increments = 2", "increments = \"two\""));
        assert!(e.contains("increments") && e.contains("line 18"), "{e}");
        let e = error_of(&MINIMAL.replace("loads = { Q = 1e6 }", "loads = { Q3 = 1e6 }"));
        assert!(e.contains("program[0].loads") && e.contains("Q3"), "{e}");
        let e = error_of(&MINIMAL.replace("\"xmax\", \"ymax\"", "\"xmax\", \"side\""));
        assert!(e.contains("body.loads[0]") && e.contains("side"), "{e}");
        let e = error_of(&MINIMAL.replace("kind = \"sphere\", radius = 100.0", "kind = \"cone\""));
        assert!(e.contains("cone"), "{e}");
        let e = error_of(&MINIMAL.replace("kind = \"fixed\"", "kind = \"glued\""));
        assert!(e.contains("body.supports[0].kind"), "{e}");
        let e = error_of(&MINIMAL.replace("region = [[0.0, 0.1]", "region = [[0.0, 0.07]"));
        assert!(e.contains("contact") && e.contains("node line"), "{e}");
        let e = error_of(&MINIMAL.replace("poisson = 0.3", "poisson = 0.5"));
        assert!(e.contains("incompressible"), "{e}");
        let e = error_of(&MINIMAL.replace("poisson = 0.3", "poisson = 0.6"));
        assert!(e.contains("Poisson"), "{e}");
        let e = error_of(&MINIMAL.replace("[contact]", "[contact]\nwear = -1.0"));
        assert!(e.contains("wear"), "{e}");
        // max-cuts is bounded (each halving recurses; 6000 overflowed a master's stack).
        let cuts = |n: usize| format!("{MINIMAL}[solver]\nmax-cuts = {n}\n");
        assert_eq!(Scene::parse(&cuts(20)).unwrap().options.max_cuts, 20);
        let e = error_of(&cuts(6000));
        assert!(e.contains("solver") && e.contains("max-cuts") && e.contains("6000"), "{e}");
    }

    /// What would fail only at run time (or run wrongly) is refused when the scene is read.
    #[test]
    fn scenes_that_cannot_run_are_refused_with_the_key() {
        let cases = [
            (MINIMAL.replace("kind = \"sphere\", radius = 100.0", "kind = \"paraboloid\", c = -0.005"), "contact.profile.c"),
            (MINIMAL.replace("kind = \"sphere\", radius = 100.0", "kind = \"square-quartic\", c = -1.0"), "contact.profile.c"),
            (MINIMAL.replace("region = [[0.0, 0.1], [0.0, 0.1]]", "region = [[0.1, 0.0], [0.0, 0.1]]"), "contact.region"),
            (MINIMAL.replace("face = \"zmin\", kind = \"fixed\"", "face = \"zmax\", kind = \"fixed\""), "contact.face"),
            // No supports: translations along x, y and the rotation about z move no node
            // towards the foundation.
            (MINIMAL.replace("supports = [{ face = \"zmin\", kind = \"fixed\" }]", "supports = []"), "body.supports"),
            (MINIMAL.replace("indentation = 1e-5", "indentation = 0.2"), "program[0].indentation"),
            (format!("{MINIMAL}[output]\nplot-ramp = 3\n"), "output.plot-ramp"),
            (format!("{MINIMAL}[output]\nplot-ramp = 0\n"), "output.plot-ramp"),
            // Stresses below the surface: an FE body's below its top face, a real box.
            (format!("{}[output.stresses]\ndepth = 0.01\n", MINIMAL.replace("face = \"zmax\"", "face = \"xmax\"").replace("region = [[0.0, 0.1], [0.0, 0.1]]", "region = [[0.0, 0.1], [-0.1, 0.0]]")), "output.stresses"),
            (format!("{}\n[output.stresses]\ndepth = -0.01\n", HALF_SPACE), "output.stresses.depth"),
            (format!("{}\n[output.stresses]\ndepth = 0.01\nlayers = 1\n", HALF_SPACE), "output.stresses.layers"),
            (format!("{}\n[output.stresses]\ndepth = 0.01\nx = [0.1, 0.0]\n", HALF_SPACE), "output.stresses.x"),
            (format!("{}\n[output.stresses]\ndepth = 0.01\ny = [0.0, nan]\n", HALF_SPACE), "output.stresses.y"),
            // Crack-initiation criteria: on the stresses' box, planes and constants in range.
            (format!("{}\n[output.fatigue]\n", HALF_SPACE), "output.fatigue"),
            (format!("{}\n[output.stresses]\ndepth = 0.01\n[output.fatigue]\nplane-step = 45\n", HALF_SPACE), "output.fatigue.plane-step"),
            (format!("{}\n[output.stresses]\ndepth = 0.01\n[output.fatigue]\nevery = 0\n", HALF_SPACE), "output.fatigue.every"),
            (format!("{}\n[output.stresses]\ndepth = 0.01\n[output.fatigue]\nfatemi-socie = {{ k = -1.0, yield = 3e8 }}\n", HALF_SPACE), "output.fatigue.fatemi-socie.k"),
            (format!("{}\n[output.stresses]\ndepth = 0.01\n[output.fatigue]\nfatemi-socie = {{ k = 0.5, yield = 0.0 }}\n", HALF_SPACE), "output.fatigue.fatemi-socie.yield"),
            // Tangential fretting along x with a symmetry plane x = 0.
            (MINIMAL.replace("supports = [{ face = \"zmin\", kind = \"fixed\" }]", "supports = [{ face = \"zmin\", kind = \"fixed\" }, { face = \"xmin\", kind = \"symmetry\" }]"), "program[1].tangential"),
            // A symmetry plane x = 0.1 (xmax) with the sphere centred at x = 0.
            (MINIMAL.replace("supports = [{ face = \"zmin\", kind = \"fixed\" }]", "supports = [{ face = \"zmin\", kind = \"fixed\" }, { face = \"xmax\", kind = \"symmetry\" }]").replace("tangential = [1e-6, 0.0]", "tangential = [0.0, 1e-6]").replace("tangential = [-1e-6, 0.0]", "tangential = [0.0, -1e-6]"), "contact.profile"),
        ];
        for (text, key) in cases {
            let e = Scene::parse(&text).unwrap_err();
            assert_eq!(e.key(), Some(key), "{e}");
        }
        // Supports that leave only the translation along the normal (the paper's block):
        // the contact holds it.
        let block = MINIMAL.replace("supports = [{ face = \"zmin\", kind = \"fixed\" }]", "supports = [{ face = \"xmin\", kind = \"symmetry\" }, { face = \"ymin\", kind = \"symmetry\" }]").replace("face = \"zmax\"\nregion", "face = \"zmin\"\nregion").replace("1e-6", "0.0");
        let s = Scene::parse(&block).unwrap();
        assert_eq!(s.model.body.rigid_modes(), 1);
        let dir = std::env::temp_dir().join(format!("fretting_scene_size_{}", std::process::id()));
        std::fs::write(&dir, format!("title = \"{}\"\n", "x".repeat(2 << 20))).unwrap();
        let e = Scene::read(&dir).unwrap_err().to_string();
        std::fs::remove_file(&dir).unwrap();
        assert!(e.contains("a scene file is at most 1048576 bytes"), "{e}");
    }

    #[test]
    fn contact_edge_policy() {
        assert_eq!(Scene::parse(MINIMAL).unwrap().options.patch_edge, EdgePolicy::Warn);
        assert_eq!(
            Scene::parse(&MINIMAL.replace("mu = 0.3", "mu = 0.3\nedge = \"error\""))
                .unwrap()
                .options
                .patch_edge,
            EdgePolicy::Refuse
        );
        let e = error_of(&MINIMAL.replace("mu = 0.3", "mu = 0.3\nedge = \"ignore\""));
        assert!(e.contains("contact.edge") && e.contains("ignore"), "{e}");
    }

    #[test]
    fn contact_entry_choice() {
        assert_eq!(
            Scene::parse(MINIMAL).unwrap().options.entry,
            crate::stepping::Entry::Interpolated
        );
        let with = |v: &str| format!("{MINIMAL}[solver]\ncontact-entry = \"{v}\"\n");
        assert_eq!(
            Scene::parse(&with("increment")).unwrap().options.entry,
            crate::stepping::Entry::Increment
        );
        let e = error_of(&with("halfway"));
        assert!(e.contains("solver.contact-entry") && e.contains("halfway"), "{e}");
    }

    /// The keys serde accepts in the table of type `T` (from its unknown-field error).
    fn keys_of<T: serde::de::DeserializeOwned + std::fmt::Debug>() -> Vec<String> {
        let e = toml::from_str::<T>("zz-unknown = 1").unwrap_err().to_string();
        let listed = e.split_once("expected").map_or("", |(_, l)| l);
        listed.split('`').skip(1).step_by(2).map(str::to_string).collect()
    }

    /// docs/scene-reference.md (what `fretting help scene` prints) lists every key the
    /// parser accepts in each table, and claims no key there that it refuses: a key line
    /// is a line of a section indented by 4 (a table's keys) or 6 spaces (a ramp's).
    #[test]
    fn the_scene_reference_lists_every_key_and_no_other() {
        let text = include_str!("../docs/scene-reference.md");
        let section = |title: &str| -> &str {
            let start =
                text.find(&format!("## {title}")).unwrap_or_else(|| panic!("no section {title}"));
            let rest = &text[start + 3..];
            &rest[..rest.find("\n## ").unwrap_or(rest.len())]
        };
        let words = |s: &str| -> Vec<String> {
            s.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '_'))
                .map(str::to_string)
                .collect()
        };
        let tables: Vec<(&str, Vec<String>)> = vec![
            ("Top level", keys_of::<SceneFile>()),
            (
                "[body]",
                [
                    keys_of::<BodySpec>(),
                    keys_of::<AxisSpec>(),
                    keys_of::<AxisSegment>(),
                    keys_of::<SupportSpec>(),
                    keys_of::<LoadSpec>(),
                    keys_of::<MeshSpec>(),
                ]
                .concat(),
            ),
            ("[contact]", [keys_of::<ContactSpec>(), keys_of::<ProfileSpec>()].concat()),
            ("[counter-body]", keys_of::<CounterBodySpec>()),
            (
                "[solver]",
                [keys_of::<SolverSpec>(), keys_of::<PenaltySpec>(), keys_of::<ToleranceSpec>()]
                    .concat(),
            ),
            ("[[program]]", [keys_of::<SegmentSpec>(), keys_of::<RampSpec>()].concat()),
            ("[output]", keys_of::<OutputSpec>()),
            ("[output.stresses]", keys_of::<StressSpec>()),
            ("[output.fatigue]", [keys_of::<FatigueSpec>(), keys_of::<FatemiSocieSpec>()].concat()),
        ];
        for (title, keys) in &tables {
            assert!(keys.len() >= 2, "{title}: no keys read from serde: {keys:?}");
            let body = section(title);
            let listed = words(body);
            for k in keys {
                // The top level's tables have sections of their own.
                let table = [format!("## [{k}]"), format!("## [[{k}]]")];
                let there = listed.contains(k)
                    || (*title == "Top level" && table.iter().any(|t| text.contains(t.as_str())));
                assert!(there, "{title}: the reference does not list {k}");
            }
            for line in body.lines() {
                let key_line = (line.starts_with("    ") && !line.starts_with("     "))
                    || (line.starts_with("      ") && !line.starts_with("       "));
                let Some(first) = line.split_whitespace().next().filter(|_| key_line) else {
                    continue;
                };
                let claimed: Vec<&str> =
                    first.split(['/', ',', '.']).filter(|w| !w.is_empty()).collect();
                let known = |w: &str| {
                    keys.iter().any(|k| k == w) || ["x", "y", "z", "kind", "A"].contains(&w)
                };
                assert!(
                    claimed.iter().all(|w| known(w))
                        || !first.chars().next().unwrap().is_ascii_lowercase(),
                    "{title}: the reference lists {first}, which the parser refuses"
                );
            }
        }
    }

    #[test]
    fn cycle_jump_tolerance() {
        assert_eq!(Scene::parse(MINIMAL).unwrap().jump, None);
        let with = |v: &str| format!("{MINIMAL}[solver]\njump = {v}\n");
        assert_eq!(Scene::parse(&with("1e-2")).unwrap().jump, Some(1e-2));
        for bad in ["0.0", "-1e-3", "1.5", "nan", "inf"] {
            let e = error_of(&with(bad));
            assert!(e.contains("solver.jump"), "{bad}: {e}");
        }
    }

    #[test]
    fn wear_rule_choice() {
        assert_eq!(
            Scene::parse(MINIMAL).unwrap().options.wear_rule,
            crate::stepping::WearRule::Trapezoidal
        );
        let with = |v: &str| format!("{MINIMAL}[solver]\nwear-rule = \"{v}\"\n");
        assert_eq!(
            Scene::parse(&with("implicit")).unwrap().options.wear_rule,
            crate::stepping::WearRule::Implicit
        );
        let e = error_of(&with("midpoint"));
        assert!(e.contains("solver.wear-rule") && e.contains("midpoint"), "{e}");
    }

    #[test]
    fn chord_steps_choice() {
        assert!(Scene::parse(MINIMAL).unwrap().options.newton.chord_steps);
        let with = |v: &str| format!("{MINIMAL}[solver]\nchord-steps = {v}\n");
        assert!(!Scene::parse(&with("false")).unwrap().options.newton.chord_steps);
        let e = error_of(&with("\"no\""));
        assert!(e.contains("chord-steps") || e.contains("chord_steps"), "{e}");
    }

    /// A half-space scene of the whole 2 x 2 mm patch with `profile`.
    fn rough_scene(profile: &str) -> String {
        format!(
            "title = \"rough\"\n[body]\nmodel = \"half-space\"\nyoung = 210e9\npoisson = 0.3\n[contact]\nregion = [[-1e-3, 1e-3], [-1e-3, 1e-3]]\nelements = [8, 8]\nprofile = {profile}\nmu = 0.3\nwear = 1e-10\n[[program]]\nkind = \"ramp\"\nincrements = 3\nindentation = 2e-6\n[[program]]\nkind = \"ramp\"\nincrements = 2\ntangential = [5e-7, 0.0]\n"
        )
    }

    /// The counter-body: rigid by default and when said, an elastic half-space with its
    /// material, and every malformed variant refused naming the key.
    #[test]
    fn counter_body_is_rigid_or_an_elastic_half_space() {
        let base = rough_scene("{ kind = \"sphere\", radius = 0.05 }");
        let with = |spec: &str| format!("{base}[counter-body]\n{spec}\n");
        // (The flat-ended punch of the bonded-punch test parses, and refuses a bad radius.)
        let gaps = Scene::parse(&rough_scene("{ kind = \"flat-punch\", radius = 5e-4 }"))
            .unwrap()
            .model
            .surface
            .gaps;
        assert_eq!(gaps.iter().fold(f64::INFINITY, |a, b| a.min(*b)), 0.0);
        // The corner node (-1, -1) mm: the chamfer's rise beyond the 0.5 mm face.
        assert!((gaps[0] - (1e-3f64.hypot(1e-3) - 5e-4)).abs() < 1e-15);
        assert!(
            error_of(&rough_scene("{ kind = \"flat-punch\", radius = -1.0 }")).contains("radius")
        );
        assert!(error_of(&rough_scene("{ kind = \"flat-punch\", c = 1.0 }")).contains("takes no c"));
        // A cylinder along y, 1 mm long, R = 10 mm: s^2/(2R) on its length, chamfered beyond.
        let cylinder = "{ kind = \"cylinder\", radius = 0.01, length = 1e-3 }";
        let model = Scene::parse(&rough_scene(cylinder)).unwrap().model;
        for (x, g) in model.surface.xyz.iter().zip(&model.surface.gaps) {
            let beyond = (x[1].abs() - 5e-4).max(0.0);
            assert!((g - (x[0] * x[0] / 0.02 + beyond)).abs() < 1e-15, "{x:?} {g}");
        }
        assert!(error_of(&rough_scene("{ kind = \"cylinder\", radius = 0.01 }"))
            .contains("needs length"));
        assert!(error_of(&rough_scene("{ kind = \"cylinder\", radius = 0.01, length = 0.0 }"))
            .contains("contact.profile.length must be positive"));
        assert!(error_of(&rough_scene("{ kind = \"sphere\", radius = 0.01, length = 1e-3 }"))
            .contains("takes no length"));
        assert_eq!(Scene::parse(&base).unwrap().model.counter, None);
        assert_eq!(Scene::parse(&with("model = \"rigid\"")).unwrap().model.counter, None);
        let steel =
            Scene::parse(&with("model = \"half-space\"\nyoung = 210e9\npoisson = 0.3")).unwrap();
        assert_eq!(steel.model.counter, Some(Material::new(210e9, 0.3).unwrap()));
        for (spec, key) in [
            ("model = \"half-space\"\nyoung = 210e9", Some("counter-body")),
            ("model = \"half-space\"\nyoung = -1.0\npoisson = 0.3", Some("counter-body.young")),
            ("model = \"rigid\"\nyoung = 1e9", Some("counter-body")),
            ("model = \"fe\"", Some("counter-body.model")),
            // A TOML error names its line, not a key.
            ("model = \"rigid\"\ncolour = 1", None),
        ] {
            let e = Scene::parse(&with(spec)).unwrap_err();
            assert_eq!(e.key(), key, "{spec}: {e}");
        }
    }

    #[test]
    fn a_flat_height_map_gives_the_smooth_profile_exactly() {
        let dir = std::env::temp_dir().join(format!("fretting_rough_scene_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("flat.csv"), "0,0,0,0,0\n".repeat(5)).unwrap();
        let smooth = Scene::parse(&rough_scene("{ kind = \"sphere\", radius = 0.05 }")).unwrap();
        let rough = Scene::parse_in(&rough_scene("{ kind = \"height-map\", file = \"flat.csv\", spacing = [5e-4, 5e-4], origin = [-1e-3, -1e-3], base = { kind = \"sphere\", radius = 0.05 } }"), &dir).unwrap();
        assert_eq!(rough.model.surface.gaps, smooth.model.surface.gaps);
        let run = |s: Scene| {
            let mut solver = s.model.solver(s.tribology, s.options).unwrap();
            for step in &s.program.schedule().iter().collect::<Vec<_>>() {
                solver
                    .step(step.dt, crate::stepping::Load::Patterns(&[]), step.to.foundation)
                    .unwrap();
            }
            solver.state().p.clone()
        };
        assert_eq!(run(rough), run(smooth), "bit for bit");
        // Errors that name the problem.
        let e =
            |profile: &str| Scene::parse_in(&rough_scene(profile), &dir).err().unwrap().to_string();
        assert!(e("{ kind = \"height-map\", file = \"flat.csv\", spacing = [1e-4, 1e-4], origin = [-1e-3, -1e-3] }").contains("must cover the patch"));
        assert!(e("{ kind = \"height-map\", file = \"none.csv\", spacing = [5e-4, 5e-4] }")
            .contains("none.csv"));
        assert!(e("{ kind = \"height-map\", file = \"flat.csv\" }").contains("needs spacing"));
        assert!(e(
            "{ kind = \"height-map\", file = \"flat.csv\", spacing = [5e-4, 5e-4], hurst = 0.5 }"
        )
        .contains("belong to kind = \"self-affine\""));
        assert!(e("{ kind = \"self-affine\", hurst = 0.8, q-low = 1e4, q-high = 1e5, seed = 1, samples = [9, 9], spacing = [2.5e-4, 2.5e-4] }").contains("rms-height or rms-slope"));
        assert!(e("{ kind = \"sphere\", radius = 0.05, seed = 3 }").contains("is smooth"));
        // Sizes no machine holds are refused before anything is allocated.
        let huge = "{ kind = \"self-affine\", hurst = 0.8, rms-height = 1e-7, q-low = 1e4, q-high = 1e5, seed = 1, samples = [2147483648, 2147483648], spacing = [2.5e-4, 2.5e-4] }";
        assert!(e(huge).contains("samples"), "{}", e(huge));
        let grid = rough_scene("{ kind = \"sphere\", radius = 0.05 }")
            .replace("elements = [8, 8]", "elements = [100000, 100000]");
        let msg = Scene::parse(&grid).err().unwrap().to_string();
        assert!(msg.contains("contact.region") && msg.contains("100001 x 100001"), "{msg}");
        assert!(e("{ kind = \"self-affine\", hurst = 0.8, rms-height = 1e-7, q-low = 1e4, q-high = 1e5, seed = 1, samples = [9, 9], spacing = [2.5e-4, 2.5e-4], base = { kind = \"self-affine\" } }").contains("base must be a smooth profile"));
        // A rough surface has no symmetry plane.
        let half = rough_scene("{ kind = \"height-map\", file = \"flat.csv\", spacing = [5e-4, 5e-4], origin = [-1e-3, -1e-3] }").replace("poisson = 0.3\n", "poisson = 0.3\nsymmetry = [\"ymin\"]\n").replace("[[-1e-3, 1e-3], [-1e-3, 1e-3]]", "[[-1e-3, 1e-3], [0.0, 1e-3]]");
        let msg = Scene::parse_in(&half, &dir).err().unwrap().to_string();
        assert!(msg.contains("rough, not symmetric"), "{msg}");
        std::fs::remove_dir_all(&dir).ok();
    }

    /// Every example scene file, mutated at one random place (a number made NaN, infinite,
    /// negated or zero; a string, an array or a key replaced; an unknown key added): the
    /// scene is read or refused, never a panic; a non-finite number and an unknown key are
    /// always refused, and the refusal names the key. Seeded (`FRETTING_PROPTEST_SEED`,
    /// `FRETTING_PROPTEST_CASES`, default 1500); a failure prints its case.
    #[test]
    fn every_mutated_scene_is_read_or_refused_by_name() {
        use crate::laws::tests::Lcg;
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes");
        let mut files: Vec<(std::path::PathBuf, toml::Table)> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|f| f.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .map(|p| {
                let table = std::fs::read_to_string(&p).unwrap().parse::<toml::Table>().unwrap();
                (p, table)
            })
            .collect();
        files.sort_by(|a, b| a.0.cmp(&b.0));
        let env = |name: &str, default: u64| {
            std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
        };
        let (seed, cases) =
            (env("FRETTING_PROPTEST_SEED", 20261221), env("FRETTING_PROPTEST_CASES", 1500));
        // The path (keys and array indices) of every value, tables included.
        fn paths(v: &toml::Value, at: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
            out.push(at.clone());
            let children: Vec<(String, &toml::Value)> = match v {
                toml::Value::Table(t) => t.iter().map(|(k, v)| (k.clone(), v)).collect(),
                toml::Value::Array(a) => {
                    a.iter().enumerate().map(|(i, v)| (format!("[{i}]"), v)).collect()
                }
                _ => Vec::new(),
            };
            for (k, child) in children {
                at.push(k);
                paths(child, at, out);
                at.pop();
            }
        }
        fn at<'a>(v: &'a mut toml::Value, path: &[String]) -> &'a mut toml::Value {
            path.iter().fold(v, |v, k| match v {
                toml::Value::Table(t) => t.get_mut(k).unwrap(),
                toml::Value::Array(a) => &mut a[k[1..k.len() - 1].parse::<usize>().unwrap()],
                _ => unreachable!("a path goes through tables and arrays"),
            })
        }
        let mut rng = Lcg(seed);
        let mut pick = |n: usize| ((rng.next() + 1.0) * 0.5 * n as f64) as usize % n.max(1);
        for case in 0..cases {
            let (file, table) = &files[pick(files.len())];
            let mut root = toml::Value::Table(table.clone());
            let mut all = Vec::new();
            paths(&root, &mut Vec::new(), &mut all);
            let path = all[pick(all.len())].clone();
            // The nearest two keys on the path: a refusal must name one of them (the key,
            // or the table it is in).
            let keys: Vec<String> = path
                .iter()
                .rev()
                .filter(|k| !k.starts_with('['))
                .take(2)
                .map(|k| k.to_lowercase())
                .collect();
            let target = at(&mut root, &path);
            let m = pick(4);
            let (what, must_refuse) = match target.clone() {
                toml::Value::Float(_) | toml::Value::Integer(_) if m < 2 => {
                    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][pick(3)];
                    *target = toml::Value::Float(bad);
                    (format!("made {bad}"), true)
                }
                toml::Value::Float(x) => {
                    *target = toml::Value::Float(if m == 2 { -x } else { 0.0 });
                    ("negated or made zero".to_string(), false)
                }
                toml::Value::Integer(i) => {
                    *target = toml::Value::Integer(if m == 2 { -i } else { 0 });
                    ("negated or made zero".to_string(), false)
                }
                toml::Value::Table(mut t) if m < 2 => {
                    t.insert("no-such-key".into(), toml::Value::Integer(1));
                    *target = toml::Value::Table(t);
                    ("with an unknown key added".to_string(), true)
                }
                toml::Value::Array(_) if m < 2 => {
                    *target = toml::Value::Array(Vec::new());
                    ("emptied".to_string(), false)
                }
                _ => {
                    *target = toml::Value::String("no-such-value".into());
                    ("replaced by a string".to_string(), false)
                }
            };
            // A mutation TOML cannot write (a string among an array's tables) is no case.
            let Ok(text) = toml::to_string(&root) else { continue };
            let label = format!(
                "case {case} (seed {seed}): {} at {} {what}",
                file.display(),
                path.join(".")
            );
            let result = std::panic::catch_unwind(|| Scene::parse_in(&text, &dir).map(|_| ()));
            let Ok(result) = result else { panic!("{label}: Scene::parse panicked") };
            if must_refuse {
                let e = result
                    .err()
                    .unwrap_or_else(|| panic!("{label}: accepted"))
                    .to_string()
                    .to_lowercase();
                let named =
                    if what.contains("unknown") { vec!["no-such-key".to_string()] } else { keys };
                assert!(
                    named.iter().any(|k| e.contains(k.as_str())),
                    "{label}: the refusal names none of {named:?}: {e}"
                );
            }
        }
    }
}
