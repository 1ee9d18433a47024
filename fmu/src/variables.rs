//! The FMU's variables: one table, built from the packaged scene, from which the binary
//! (value references, roles) and both model descriptions come, so they cannot drift.
//! FMI 3.0 keeps the per-node fields as arrays (value reference = place in the table);
//! FMI 2.0 has no arrays, so `fmi2_scalars` lists them element by element.
use fretting::scene::Scene;
use std::fmt::Write as _;

/// FMI 2.0 lists the per-node outputs (`pressure[i]`, `wear_gap[i]`, `status[i]`) as
/// scalars for scenes up to this size (FMI 3.0 has them as arrays at any size).
pub const MAX_NODE_OUTPUTS: usize = 2500;

/// `max_cuts` at the start: a failed increment is halved up to four times.
pub const DEFAULT_CUTS: i32 = 4;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Independent,
    Parameter,
    Input,
    Output,
}

/// What a variable stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Time,
    SceneFile,
    Mu,
    Wear,
    IncrementsPerStep,
    MaxCuts,
    Tolerance,
    /// Adaptive sub-increments' accuracy (0: each increment one backward-Euler step).
    Accuracy,
    Indentation,
    TangentialT,
    TangentialO,
    /// Drive of foundation direction k (n, t, o): 0 its position, 1 its force.
    Control(usize),
    /// The prescribed resultant force of direction k (inputs of force control).
    ForceInput(usize),
    /// Amplitude of load pattern k.
    Load(usize),
    /// The foundation's position along direction k (given or, under force control, solved).
    FoundationPosition(usize),
    /// Component k (x, y, z) of the resultant contact force in global coordinates.
    GlobalForce(usize),
    NormalForce,
    TangentialForceT,
    TangentialForceO,
    MaxPressure,
    ContactArea,
    StickArea,
    WornVolume,
    MaxWear,
    DissipationStep,
    WornVolumeStep,
    EntryWornVolumeStep,
    WearRuleExcessStep,
    WornVolumeErrorStep,
    DissipationTotal,
    NewtonIterations,
    Substeps,
    EdgeContact,
    /// `EXTENSIVE[k]` of the full body (a symmetric scene's modelled part scaled up).
    FullBody(usize),
    /// Per-node arrays (one element per contact node).
    Pressure,
    WearGap,
    Status,
    /// Constant `[n][3]` node coordinates (FMI 3.0; FMI 2.0 names them in descriptions).
    NodePosition,
    /// Constant node weights `I_i` (m^2): `pressure[i] * node_weight[i]` is node i's P_n.
    NodeWeight,
    /// The largest von Mises stress (0), shear (1) or principal stress (2) on the box of
    /// the scene's `[output.stresses]` at the current state, and where it is.
    SubsurfaceMax(usize),
    SubsurfaceMaxPoint(usize),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    Real(f64),
    Reals(Vec<f64>),
    Integer(i32),
    String(String),
}

/// An enumeration type (FMI 3.0 `EnumerationType`, FMI 2.0 `SimpleType` with items):
/// its name and `(item, value, description)`s.
#[derive(Debug, PartialEq, Eq)]
pub struct Enumeration {
    pub name: &'static str,
    pub items: &'static [(&'static str, i32, &'static str)],
}

/// How a foundation direction is driven (`control_n`, `control_t`, `control_o`).
pub const DRIVE: Enumeration = Enumeration {
    name: "Drive",
    items: &[
        ("position", 0, "the direction's position is the input"),
        ("force", 1, "the direction's resultant force is the input, its position solved"),
    ],
};

/// A contact node's status (`status`).
pub const CONTACT_STATUS: Enumeration = Enumeration {
    name: "ContactStatus",
    items: &[
        ("open", 0, "no contact"),
        ("stick", 1, "in contact, sticking"),
        ("slip", 2, "in contact, slipping"),
    ],
};

#[derive(Debug, Clone, PartialEq)]
pub struct Var {
    pub name: String,
    pub kind: Kind,
    pub causality: Causality,
    pub role: Role,
    pub unit: Option<&'static str>,
    pub description: String,
    /// Start value (parameters and inputs).
    pub start: Option<Start>,
    /// Array dimensions; empty for a scalar.
    pub dims: Vec<usize>,
    /// The range the instance accepts (`min`, `max` in the model description).
    pub range: (Option<f64>, Option<f64>),
    /// The enumeration an Integer variable's values are items of (FMI 3.0 reads and
    /// writes it as Int64, FMI 2.0 as Integer).
    pub enumeration: Option<&'static Enumeration>,
    /// The magnitude a master scales the variable by (`nominal`): see `nominal`.
    pub nominal: Option<f64>,
}

impl Var {
    /// Number of values (1 for a scalar).
    pub fn n_values(&self) -> usize {
        self.dims.iter().product()
    }
}

/// `(name, kg, m, s)` exponents of the units used.
const UNITS: [(&str, i32, i32, i32); 9] = [
    ("s", 0, 0, 1),
    ("m", 0, 1, 0),
    ("m2", 0, 2, 0),
    ("m3", 0, 3, 0),
    ("N", 1, 1, -2),
    ("Pa", 1, -1, -2),
    ("J", 1, 2, -2),
    ("1/Pa", -1, 1, 2),
    ("1", 0, 0, 0),
];

/// The resultants that scale with the modelled part of a symmetric scene.
pub const EXTENSIVE: [Role; 6] = [
    Role::NormalForce,
    Role::TangentialForceT,
    Role::TangentialForceO,
    Role::ContactArea,
    Role::WornVolume,
    Role::DissipationTotal,
];

/// The variables of an FMU packaging `scene` (value reference = position in the list).
pub fn table(scene: &Scene) -> Vec<Var> {
    let real = |name: &str, causality, role, unit, description: &str, start: Option<f64>| Var {
        name: name.into(),
        kind: Kind::Real,
        causality,
        role,
        unit,
        description: description.into(),
        start: start.map(Start::Real),
        dims: vec![],
        range: (None, None),
        enumeration: None,
        nominal: None,
    };
    use Causality::*;
    let tol = match scene.options.newton.tolerance {
        fretting::newton::Tolerance::Relative(t) => t,
        fretting::newton::Tolerance::PaperTheta(_) => 0.0,
    };
    // The packaged scene's stepping: its accuracy, or 0 for fixed increments.
    let accuracy = scene.options.stepping.accuracy();
    let mut v = vec![
        real("time", Independent, Role::Time, Some("s"), "Simulation time: one communication step of h seconds takes increments_per_step solver increments of h / increments_per_step (the wear law's dt)", None),
        Var {
            name: "scene".into(),
            kind: Kind::String,
            causality: Parameter,
            role: Role::SceneFile,
            unit: None,
            description: "Scene file (TOML): a name in the FMU's resources/ or an absolute path; it must define the packaged scene's load patterns and number of contact nodes".into(),
            start: Some(Start::String("scene.toml".into())),
            dims: vec![],
            range: (None, None),
            enumeration: None,
            nominal: None,
        },
        real("mu", Parameter, Role::Mu, None, "Coulomb friction coefficient (>= 0)", Some(scene.tribology.mu)),
        real("wear_coefficient", Parameter, Role::Wear, Some("1/Pa"), "Archard wear coefficient k of eq. (4) (>= 0)", Some(scene.tribology.wear)),
        Var {
            name: "increments_per_step".into(),
            kind: Kind::Integer,
            causality: Parameter,
            role: Role::IncrementsPerStep,
            unit: None,
            description: "Solver increments per communication step; the inputs ramp linearly from their previous values to the new ones over them".into(),
            start: Some(Start::Integer(1)),
            dims: vec![],
            range: (None, None),
            enumeration: None,
            nominal: None,
        },
        Var {
            name: "max_cuts".into(),
            kind: Kind::Integer,
            causality: Parameter,
            role: Role::MaxCuts,
            unit: None,
            description: "Halvings of a solver increment that fails before the step is discarded (0: none, at most 20); a step that still fails ends the simulation (FMI 2.0: fmi2GetBooleanStatus fmi2Terminated; FMI 3.0: fmi3DoStep's terminateSimulation)".into(),
            start: Some(Start::Integer(DEFAULT_CUTS)),
            dims: vec![],
            range: (None, None),
            enumeration: None,
            nominal: None,
        },
        real("tolerance", Parameter, Role::Tolerance, None, "Newton termination |H| <= tolerance |P| (relative); 0 keeps the scene's test", Some(tol)),
        real("accuracy", Parameter, Role::Accuracy, None, "Relative accuracy of each increment, as a scene's [solver] accuracy (below 1): an increment is taken in as many equal backward-Euler sub-increments as step doubling finds the worn volume and the normal force of two sub-divisions to agree within it (substeps_step, worn_volume_error_step); 0: each increment one backward-Euler step (the paper's, increments_per_step then sets the time step). Start: the packaged scene's (its accuracy, 0 if it says stepping = \"fixed\")", Some(accuracy)),
        real("indentation", Input, Role::Indentation, Some("m"), "Foundation displacement towards the body, d_n, reached at the end of the step (when control_n = 0)", Some(0.0)),
        real("tangential_t", Input, Role::TangentialT, Some("m"), "Foundation tangential displacement d_t (along the surface's s axis) at the end of the step (when control_t = 0)", Some(0.0)),
        real("tangential_o", Input, Role::TangentialO, Some("m"), "Foundation tangential displacement d_o (along o = n x t) at the end of the step (when control_o = 0)", Some(0.0)),
    ];
    // The ranges the instance accepts (`Instance::set_real`, `set_integer`).
    for var in v.iter_mut() {
        var.range = match var.role {
            Role::Mu | Role::Wear | Role::Tolerance => (Some(0.0), None),
            Role::Accuracy => (Some(0.0), Some(1.0)),
            Role::IncrementsPerStep => (Some(1.0), None),
            Role::MaxCuts => (Some(0.0), Some(fretting::stepping::MAX_CUTS as f64)),
            _ => (None, None),
        };
    }
    // Force control per direction (a rig's dead weight or servo): the structural choice,
    // the prescribed resultants, and the foundation's position as outputs.
    let dirs = [
        ("n", "normal_force", "the rig pushing the foundation towards the body"),
        ("t", "tangential_force_t", "pulling the foundation along t"),
        ("o", "tangential_force_o", "pulling the foundation along o"),
    ];
    for (k, (d, _, _)) in dirs.iter().enumerate() {
        v.push(Var {
            name: format!("control_{d}"),
            kind: Kind::Integer,
            causality: Parameter,
            role: Role::Control(k),
            unit: None,
            description: format!("Drive of the foundation's direction {d}: 0 its position (input {}), 1 its resultant force (input prescribed_{}); fixed before the first step", ["indentation", "tangential_t", "tangential_o"][k], dirs[k].1),
            start: Some(Start::Integer(0)),
            dims: vec![],
            range: (Some(0.0), Some(1.0)),
            enumeration: Some(&DRIVE),
            nominal: None,
        });
    }
    for (k, (d, name, meaning)) in dirs.iter().enumerate() {
        v.push(real(&format!("prescribed_{name}"), Input, Role::ForceInput(k), Some("N"), &format!("Resultant contact force of direction {d} reached at the end of the step when control_{d} = 1 ({meaning}; the output {name} then equals it{})", if k == 0 { "" } else { " with the opposite sign" }), Some(0.0)));
    }
    for (k, p) in scene.model.patterns.iter().enumerate() {
        // A pattern of unit pressure or traction (1 Pa) has its amplitude in Pa; any
        // other is scaled by a dimensionless amplitude.
        let spec = scene.file.body.loads.iter().find(|l| l.name == p.name);
        let unit_pattern = spec.is_some_and(|l| {
            l.pressure == Some(1.0)
                || l.traction
                    .is_some_and(|t| (t.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12)
        });
        let (unit, meaning) = if unit_pattern {
            ("Pa", "the traction it applies (Pa)")
        } else {
            ("1", "the factor of the pattern's traction")
        };
        v.push(real(
            &format!("load.{}", p.name),
            Input,
            Role::Load(k),
            Some(unit),
            &format!("Amplitude of load pattern {} at the end of the step: {meaning}", p.name),
            Some(0.0),
        ));
    }
    let outputs = [
        ("normal_force", Role::NormalForce, Some("N"), "Resultant normal contact force, sum of P_n: the force the body exerts on the foundation, > 0 in compression"),
        ("tangential_force_t", Role::TangentialForceT, Some("N"), "Resultant friction force along t, sum of P_t, exerted by the body on the foundation"),
        ("tangential_force_o", Role::TangentialForceO, Some("N"), "Resultant friction force along o, sum of P_o, exerted by the body on the foundation"),
        ("max_pressure", Role::MaxPressure, Some("Pa"), "Maximum contact pressure P_n / I_i"),
        ("contact_area", Role::ContactArea, Some("m2"), "Area of the nodes in contact (pressure above 1e-9 of the largest)"),
        ("stick_area", Role::StickArea, Some("m2"), "Area of the sticking nodes"),
        ("worn_volume", Role::WornVolume, Some("m3"), "Worn volume sum I_i w_i"),
        ("max_wear", Role::MaxWear, Some("m"), "Maximum wear gap"),
        ("dissipation_step", Role::DissipationStep, Some("J"), "Friction work in the last communication step"),
        ("dissipation_total", Role::DissipationTotal, Some("J"), "Friction work since the start"),
        ("worn_volume_step", Role::WornVolumeStep, Some("m3"), "Volume worn in the last communication step"),
        (
            "entry_worn_volume_step",
            Role::EntryWornVolumeStep,
            Some("m3"),
            "Of worn_volume_step, the part worn by nodes open at their increment's start: the paper's contact entry wears their slip over the whole increment, an error of the time step (a large share: more increments_per_step)",
        ),
        (
            "wear_rule_excess_step",
            Role::WearRuleExcessStep,
            Some("m3"),
            "In the last communication step, the paper's wear rule (Archard with the increment's end P_n) less the trapezoidal rule at the same solutions: the leading term of its time error (a large share of worn_volume_step: more increments_per_step)",
        ),
        (
            "worn_volume_error_step",
            Role::WornVolumeErrorStep,
            Some("m3"),
            "Estimated time error of worn_volume_step: the step doubling's |dV_n - dV_2n| summed over the step's increments (0 at accuracy 0)",
        ),
    ];
    // Resultants of a symmetric model are those of the modelled part.
    let planes = scene.model.symmetry_planes();
    let part = match scene.model.modelled_part() {
        None => String::new(),
        Some(part) => format!(
            ", of the modelled {part} (symmetry planes {}; the full body's is {} times this)",
            planes.join(", "),
            1 << planes.len()
        ),
    };
    for (name, role, unit, d) in outputs {
        let extensive = !matches!(role, Role::MaxPressure | Role::MaxWear);
        v.push(real(
            name,
            Output,
            role,
            unit,
            &format!("{d}{}", if extensive { part.as_str() } else { "" }),
            None,
        ));
    }
    if !planes.is_empty() {
        for (k, role) in EXTENSIVE.iter().enumerate() {
            let (name, _, unit, d) =
                outputs.iter().find(|o| o.1 == *role).copied().expect("an extensive output");
            v.push(real(
                &format!("full_body_{name}"),
                Output,
                Role::FullBody(k),
                unit,
                &format!(
                    "{d}, of the full body ({} times the modelled part's {name})",
                    1 << planes.len()
                ),
                None,
            ));
        }
    }
    for (k, d) in ["x", "y", "z"].iter().enumerate() {
        v.push(real(&format!("force_{d}"), Output, Role::GlobalForce(k), Some("N"), &format!("Resultant contact force along the global {d} axis, sum of P_n n + P_t t + P_o o over the nodes' frames: the force the body exerts on the foundation (of the modelled part)"), None));
    }
    for (k, d) in ["n", "t", "o"].iter().enumerate() {
        v.push(real(&format!("foundation_d_{d}"), Output, Role::FoundationPosition(k), Some("m"), &format!("Foundation position d_{d}: the input under position control, solved with the contact under force control"), None));
    }
    v.push(Var {
        name: "newton_iterations".into(),
        kind: Kind::Integer,
        causality: Output,
        role: Role::NewtonIterations,
        unit: None,
        description: "Newton iterations of the last communication step".into(),
        start: None,
        dims: vec![],
        range: (None, None),
        enumeration: None,
        nominal: None,
    });
    v.push(Var {
        name: "substeps_step".into(),
        kind: Kind::Integer,
        causality: Output,
        role: Role::Substeps,
        unit: None,
        description: "Backward-Euler sub-increments the last communication step was taken in (increments_per_step at accuracy 0, unless halved by max_cuts)".into(),
        start: None,
        dims: vec![],
        range: (None, None),
        enumeration: None,
        nominal: None,
    });
    v.push(Var {
        name: "edge_contact_nodes".into(),
        kind: Kind::Integer,
        causality: Output,
        role: Role::EdgeContact,
        unit: None,
        description: "Nodes of the contact patch's edge in contact: above 0 the patch may cut the contact off and the forces be too small (enlarge contact.region)".into(),
        start: None,
        dims: vec![],
        range: (None, None),
        enumeration: None,
        nominal: None,
    });
    let n = scene.model.surface.len();
    let node = |name: &str, kind, role, unit, description: &str| Var {
        name: name.into(),
        kind,
        causality: Output,
        role,
        unit,
        description: description.into(),
        start: None,
        dims: vec![n],
        range: (None, None),
        enumeration: None,
        nominal: None,
    };
    v.push(node(
        "pressure",
        Kind::Real,
        Role::Pressure,
        Some("Pa"),
        "Contact pressure P_n / I_i of the contact nodes",
    ));
    v.push(node(
        "wear_gap",
        Kind::Real,
        Role::WearGap,
        Some("m"),
        "Wear gap w_i of the contact nodes",
    ));
    v.push(Var {
        enumeration: Some(&CONTACT_STATUS),
        nominal: None,
        ..node(
            "status",
            Kind::Integer,
            Role::Status,
            None,
            "Contact status of the contact nodes: 0 open, 1 stick, 2 slip",
        )
    });
    // Node positions rounded to a nanometre (the grid's sums print 0.060000000000000005).
    let xyz: Vec<f64> = scene
        .model
        .surface
        .xyz
        .iter()
        .flat_map(|x| x.map(|c| (c * 1e9).round() / 1e9 + 0.0))
        .collect();
    v.push(Var {
        name: "node_weight".into(),
        kind: Kind::Real,
        causality: Output,
        role: Role::NodeWeight,
        unit: Some("m2"),
        description: "Weight (tributary area) I_i of each contact node in the packaged scene: pressure times node_weight is the node's normal force, and their sum over the nodes is normal_force".into(),
        start: Some(Start::Reals(scene.model.surface.weights.clone())),
        dims: vec![n],
        range: (None, None),
        enumeration: None,
        nominal: None,
    });
    v.push(Var {
        name: "node_position".into(),
        kind: Kind::Real,
        causality: Output,
        role: Role::NodePosition,
        unit: Some("m"),
        description:
            "Coordinates (x, y, z) of each contact node, the order of pressure, wear_gap and status"
                .into(),
        start: Some(Start::Reals(xyz)),
        dims: vec![n, 3],
        range: (None, None),
        enumeration: None,
        nominal: None,
    });
    if scene.file.output.stresses.is_some() {
        v.extend(subsurface());
    }
    for var in v.iter_mut() {
        var.nominal = nominal(&scene.program, var.role);
    }
    v
}

/// The outputs of a scene with `[output.stresses]`: per `stress::scalars` its largest
/// value on the box and the point (x, y, depth) where it is.
fn subsurface() -> Vec<Var> {
    let what = [
        ("von_mises", "von Mises stress"),
        ("shear", "shear stress (Tresca's: half the principal range)"),
        ("principal", "principal stress (tension positive: where cracks open)"),
    ];
    let box_ = "on the box of the scene's [output.stresses] below the contact surface at the current state (a half-space's from the contact tractions in closed form, an FE body's from its displacement field)";
    let mut v = vec![];
    for (k, (name, d)) in what.into_iter().enumerate() {
        let var = |suffix: &str, role, dims: Vec<usize>, description: String| Var {
            name: format!("subsurface_{name}_max{suffix}"),
            kind: Kind::Real,
            causality: Causality::Output,
            role,
            unit: Some(if dims.is_empty() { "Pa" } else { "m" }),
            description,
            start: None,
            dims,
            range: (None, None),
            enumeration: None,
            nominal: None,
        };
        v.push(var("", Role::SubsurfaceMax(k), vec![], format!("The largest {d} {box_}")));
        v.push(var("_point", Role::SubsurfaceMaxPoint(k), vec![3], format!("Where subsurface_{name}_max is: x, y (m, the model's axes) and depth below the surface (m)")));
    }
    v
}

/// A Real input's or output's `nominal` (the scale a master's error control and
/// Jacobians take it at; FMI assumes 1 without one, which is 1e5 times a micrometre
/// stroke): the largest magnitude the packaged scene's program gives the quantity (the
/// positions, the prescribed forces and the forces that answer them, the load
/// amplitudes); None where the program gives none.
fn nominal(program: &fretting::program::Program, role: Role) -> Option<f64> {
    let of = |r: &fretting::program::Ramp| -> Option<f64> {
        match role {
            Role::Indentation | Role::FoundationPosition(0) => r.indentation,
            Role::TangentialT | Role::FoundationPosition(1) => r.tangential.map(|t| t[0]),
            Role::TangentialO | Role::FoundationPosition(2) => r.tangential.map(|t| t[1]),
            Role::ForceInput(0) | Role::NormalForce => r.normal_force,
            Role::ForceInput(1) | Role::TangentialForceT => r.tangential_force.map(|t| t[0]),
            Role::ForceInput(2) | Role::TangentialForceO => r.tangential_force.map(|t| t[1]),
            Role::Load(k) => r.loads.iter().find(|(i, _)| *i == k).map(|(_, a)| *a),
            _ => None,
        }
    };
    let ramps = program.segments.iter().flat_map(fretting::program::Segment::ramps);
    let largest = ramps.filter_map(|r| of(r).map(f64::abs)).fold(0.0, f64::max);
    (largest > 0.0).then_some(largest)
}

/// The FMI 2.0 scalars: `(variable, element)` per value reference. An array becomes
/// `name[i]` (1-based) with the node's position in the description; the positions
/// themselves and arrays above `MAX_NODE_OUTPUTS` are left out.
pub fn fmi2_scalars(vars: &[Var]) -> Vec<(usize, usize)> {
    let mut out = vec![];
    for (i, v) in vars.iter().enumerate() {
        match v.dims.len() {
            0 => out.push((i, 0)),
            _ if v.role == Role::NodePosition || v.n_values() > MAX_NODE_OUTPUTS => {}
            _ => out.extend((0..v.n_values()).map(|e| (i, e))),
        }
    }
    out
}

/// A GUID from the scene text and the variable names (FNV-1a, hex in GUID layout).
pub fn guid(scene_text: &str, vars: &[Var]) -> String {
    let mut h = 0xcbf29ce484222325u64;
    let mut g = 0x84222325cbf29ce4u64;
    for b in scene_text
        .bytes()
        .chain(vars.iter().flat_map(|v| v.name.bytes().chain([0])))
        .chain(env!("CARGO_PKG_VERSION").bytes())
    {
        h = (h ^ b as u64).wrapping_mul(0x100000001b3);
        g = (g ^ b as u64).wrapping_mul(0x100000001b3).rotate_left(5);
    }
    let x = format!("{h:016x}{g:016x}");
    format!("{{{}-{}-{}-{}-{}}}", &x[0..8], &x[8..12], &x[12..16], &x[16..20], &x[20..32])
}

/// `s` with XML's (and HTML's) special characters escaped.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The FMI version of a model description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fmi {
    V2,
    V3,
}

/// The `binaries/` folder of the platform in each version.
pub fn platform_folder(fmi: Fmi) -> &'static str {
    match fmi {
        Fmi::V2 => "linux64",
        Fmi::V3 => "x86_64-linux",
    }
}

/// Causality, variability and initial of a variable.
pub fn roles(v: &Var) -> (&'static str, &'static str, Option<&'static str>) {
    match (v.causality, v.kind) {
        (Causality::Independent, _) => ("independent", "continuous", None),
        (Causality::Parameter, Kind::String) => ("parameter", "fixed", Some("exact")),
        (Causality::Parameter, _) if matches!(v.role, Role::Control(_)) => {
            ("parameter", "fixed", Some("exact"))
        }
        (Causality::Parameter, _) => ("parameter", "tunable", Some("exact")),
        (Causality::Input, _) => ("input", "continuous", None),
        (Causality::Output, _) if matches!(v.role, Role::NodePosition | Role::NodeWeight) => {
            ("output", "constant", Some("exact"))
        }
        (Causality::Output, Kind::Integer) => ("output", "discrete", Some("calculated")),
        (Causality::Output, _) => ("output", "continuous", Some("calculated")),
    }
}

/// Whether output `v` depends, through the communication step, on the inputs: the
/// Real outputs the solve computes. Setting an input changes none of them until the
/// next step, which they are the result of; their directional derivatives are those
/// of the step's map (`Instance::directional_derivative`).
pub fn depends_on_inputs(v: &Var) -> bool {
    v.causality == Causality::Output && v.kind == Kind::Real && roles(v).2 == Some("calculated")
}

/// The variables (FMI 3.0 value references) output `var` depends on: every input for
/// the Real outputs the step computes (`depends_on_inputs`), none for the others.
pub fn input_dependencies(vars: &[Var], var: usize) -> Vec<usize> {
    if !depends_on_inputs(&vars[var]) {
        return vec![];
    }
    (0..vars.len()).filter(|&v| vars[v].causality == Causality::Input).collect()
}

/// `dependencies` and `dependenciesKind` of an output on the inputs `inputs` (their
/// indices or value references).
fn dependencies(depends: bool, inputs: &[usize]) -> String {
    let list =
        |f: &dyn Fn(usize) -> String| inputs.iter().map(|&i| f(i)).collect::<Vec<_>>().join(" ");
    if depends {
        format!(
            "dependencies=\"{}\" dependenciesKind=\"{}\"",
            list(&|i| i.to_string()),
            list(&|_| "dependent".into())
        )
    } else {
        "dependencies=\"\"".into()
    }
}

/// `modelDescription.xml` of `scene` in FMI version `fmi`: the same variables, as
/// scalars (2.0, `fmi2_scalars`) or with arrays (3.0). The outputs are those of the
/// state after the last step; the Real ones the solve computes depend on every input
/// through the step (`depends_on_inputs`), the others on none; before the first step
/// they are the unloaded surface's, so the initial unknowns depend on nothing.
pub fn model_description(scene: &Scene, scene_text: &str, vars: &[Var], fmi: Fmi) -> String {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let (version, token) = match fmi {
        Fmi::V2 => ("2.0", "guid"),
        Fmi::V3 => ("3.0", "instantiationToken"),
    };
    writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"{version}\" modelName=\"fretting\" {token}=\"{}\" description=\"{}\" generationTool=\"fretting-fmu {}\" variableNamingConvention=\"structured\"{}>",
        guid(scene_text, vars),
        escape(&format!("Quasi-static fretting contact (Signorini, Coulomb, Archard; Stromberg 1999): {}", scene.file.title)),
        env!("CARGO_PKG_VERSION"),
        if fmi == Fmi::V2 { " numberOfEventIndicators=\"0\"" } else { "" }
    )
    .unwrap();
    match fmi {
        Fmi::V2 => x.push_str("  <CoSimulation modelIdentifier=\"fretting\" canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" canNotUseMemoryManagementFunctions=\"true\" needsExecutionTool=\"false\" providesDirectionalDerivative=\"true\"/>\n"),
        // Inputs between communication points come through the intermediate update (the
        // FMU asks for them at each solver increment), not through input derivatives.
        Fmi::V3 => x.push_str("  <CoSimulation modelIdentifier=\"fretting\" canHandleVariableCommunicationStepSize=\"true\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" needsExecutionTool=\"false\" hasEventMode=\"false\" providesIntermediateUpdate=\"true\" canReturnEarlyAfterIntermediateUpdate=\"true\" providesDirectionalDerivatives=\"true\"/>\n"),
    }
    x.push_str("  <UnitDefinitions>\n");
    for (name, kg, m, s) in UNITS {
        let mut base = String::new();
        for (k, e) in [("kg", kg), ("m", m), ("s", s)] {
            if e != 0 {
                write!(base, " {k}=\"{e}\"").unwrap();
            }
        }
        writeln!(x, "    <Unit name=\"{}\"><BaseUnit{base}/></Unit>", escape(name)).unwrap();
    }
    x.push_str("  </UnitDefinitions>\n");
    x.push_str(&type_definitions(vars, fmi));
    // The scene's own program as the default experiment: 1 s per increment unless it says otherwise.
    let stop = scene.program.schedule().end_time();
    writeln!(x, "  <DefaultExperiment startTime=\"0\" stopTime=\"{stop:e}\" stepSize=\"1\"/>")
        .unwrap();
    x.push_str("  <ModelVariables>\n");
    let outputs: Vec<usize> = match fmi {
        Fmi::V2 => variables2(&mut x, vars),
        Fmi::V3 => variables3(&mut x, vars),
    };
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    match fmi {
        Fmi::V2 => {
            // FMI 2.0 indices are 1-based positions in ModelVariables.
            let scalars = fmi2_scalars(vars);
            let inputs: Vec<usize> = (0..scalars.len())
                .filter(|&i| vars[scalars[i].0].causality == Causality::Input)
                .map(|i| i + 1)
                .collect();
            x.push_str("    <Outputs>\n");
            for i in &outputs {
                let d = dependencies(depends_on_inputs(&vars[scalars[*i].0]), &inputs);
                writeln!(x, "      <Unknown index=\"{}\" {d}/>", i + 1).unwrap();
            }
            x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
            for i in outputs.iter().filter(|&&i| roles(&vars[scalars[i].0]).2 == Some("calculated"))
            {
                writeln!(x, "      <Unknown index=\"{}\" dependencies=\"\"/>", i + 1).unwrap();
            }
            x.push_str("    </InitialUnknowns>\n");
        }
        Fmi::V3 => {
            for vr in &outputs {
                let inputs = input_dependencies(vars, *vr);
                let d = dependencies(!inputs.is_empty(), &inputs);
                writeln!(x, "    <Output valueReference=\"{vr}\" {d}/>").unwrap();
            }
            for vr in outputs.iter().filter(|&&vr| roles(&vars[vr]).2 == Some("calculated")) {
                writeln!(x, "    <InitialUnknown valueReference=\"{vr}\" dependencies=\"\"/>")
                    .unwrap();
            }
        }
    }
    x.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    x
}

/// The `TypeDefinitions` of the enumerations the variables use, each once.
fn type_definitions(vars: &[Var], fmi: Fmi) -> String {
    let mut types: Vec<&Enumeration> = vec![];
    for e in vars.iter().filter_map(|v| v.enumeration) {
        if !types.contains(&e) {
            types.push(e);
        }
    }
    if types.is_empty() {
        return String::new();
    }
    let mut x = String::from("  <TypeDefinitions>\n");
    for t in types {
        let (open, close) = match fmi {
            Fmi::V2 => (
                format!("    <SimpleType name=\"{}\">\n      <Enumeration>\n", t.name),
                "      </Enumeration>\n    </SimpleType>\n",
            ),
            Fmi::V3 => {
                (format!("    <EnumerationType name=\"{}\">\n", t.name), "    </EnumerationType>\n")
            }
        };
        x.push_str(&open);
        for (item, value, description) in t.items {
            writeln!(
                x,
                "        <Item name=\"{item}\" value=\"{value}\" description=\"{}\"/>",
                escape(description)
            )
            .unwrap();
        }
        x.push_str(close);
    }
    x.push_str("  </TypeDefinitions>\n");
    x
}

/// FMI 2.0 `ScalarVariable`s, value reference = place in `fmi2_scalars`; returns the
/// positions of the outputs.
fn variables2(x: &mut String, vars: &[Var]) -> Vec<usize> {
    let mut outputs = vec![];
    // Node positions rounded as in FMI 3.0's node_position.
    let position =
        vars.iter().find(|v| v.role == Role::NodePosition).and_then(|v| match &v.start {
            Some(Start::Reals(xyz)) => Some(xyz.clone()),
            _ => None,
        });
    for (vr, (i, e)) in fmi2_scalars(vars).into_iter().enumerate() {
        let v = &vars[i];
        let (causality, variability, initial) = roles(v);
        let (name, description) = match (&position, v.dims.is_empty()) {
            (Some(p), false) => (
                format!("{}[{}]", v.name, e + 1),
                format!(
                    "{}: node {} at x = {} m, y = {} m, z = {} m",
                    v.description,
                    e + 1,
                    p[3 * e],
                    p[3 * e + 1],
                    p[3 * e + 2]
                ),
            ),
            _ => (v.name.clone(), v.description.clone()),
        };
        if v.causality == Causality::Output {
            outputs.push(vr);
        }
        write!(x, "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"", escape(&name), escape(&description)).unwrap();
        if let Some(i) = initial {
            write!(x, " initial=\"{i}\"").unwrap();
        }
        x.push('>');
        let start = match &v.start {
            Some(Start::Real(r)) => format!(" start=\"{r:e}\""),
            Some(Start::Integer(i)) => format!(" start=\"{i}\""),
            Some(Start::String(s)) => format!(" start=\"{}\"", escape(s)),
            Some(Start::Reals(r)) => format!(" start=\"{:e}\"", r[e]),
            None => String::new(),
        };
        let unit = v.unit.map(|u| format!(" unit=\"{}\"", escape(u))).unwrap_or_default();
        let range = range(v);
        let declared = v.enumeration.map(|e| format!(" declaredType=\"{}\"", e.name));
        let attributes = match v.kind {
            Kind::Real => format!("{unit}{range}{start}"),
            Kind::Integer => format!("{}{range}{start}", declared.unwrap_or_default()),
            Kind::String => start,
        };
        write!(x, "<{}{attributes}/>", type_name(v, Fmi::V2)).unwrap();
        x.push_str("</ScalarVariable>\n");
    }
    outputs
}

/// The ` min="..." max="..." nominal="..."` attributes of a variable (integers as integers).
fn range(v: &Var) -> String {
    let value = |x: f64| match v.kind {
        Kind::Integer => format!("{}", x as i64),
        _ => format!("{x:e}"),
    };
    let (lo, hi) = v.range;
    lo.map(|x| format!(" min=\"{}\"", value(x))).unwrap_or_default()
        + &hi.map(|x| format!(" max=\"{}\"", value(x))).unwrap_or_default()
        + &v.nominal.map(|x| format!(" nominal=\"{x:e}\"")).unwrap_or_default()
}

/// A variable's type in FMI version `fmi`: an enumerated Integer is an `Enumeration`
/// (read and written as Integer in 2.0, as Int64 in 3.0).
pub fn type_name(v: &Var, fmi: Fmi) -> &'static str {
    match (v.kind, v.enumeration, fmi) {
        (Kind::Integer, Some(_), _) => "Enumeration",
        (Kind::String, ..) => "String",
        (Kind::Real, _, Fmi::V2) => "Real",
        (Kind::Real, _, Fmi::V3) => "Float64",
        (Kind::Integer, None, Fmi::V2) => "Integer",
        (Kind::Integer, None, Fmi::V3) => "Int32",
    }
}

/// FMI 3.0 typed variables with `Dimension`s, value reference = place in the table;
/// returns the value references of the outputs.
fn variables3(x: &mut String, vars: &[Var]) -> Vec<usize> {
    let mut outputs = vec![];
    for (vr, v) in vars.iter().enumerate() {
        let (causality, variability, initial) = roles(v);
        if v.causality == Causality::Output {
            outputs.push(vr);
        }
        let tag = type_name(v, Fmi::V3);
        write!(x, "    <{tag} name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"", escape(&v.name), escape(&v.description)).unwrap();
        if let Some(i) = initial {
            write!(x, " initial=\"{i}\"").unwrap();
        }
        // Inputs are set, outputs read in the intermediate update (fmi3).
        if matches!(v.causality, Causality::Input | Causality::Output) {
            x.push_str(" intermediateUpdate=\"true\"");
        }
        if let Some(u) = v.unit {
            write!(x, " unit=\"{}\"", escape(u)).unwrap();
        }
        if let Some(e) = v.enumeration {
            write!(x, " declaredType=\"{}\"", e.name).unwrap();
        }
        x.push_str(&range(v));
        match &v.start {
            Some(Start::Real(r)) => write!(x, " start=\"{r:e}\"").unwrap(),
            Some(Start::Integer(i)) => write!(x, " start=\"{i}\"").unwrap(),
            Some(Start::Reals(r)) => write!(
                x,
                " start=\"{}\"",
                r.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(" ")
            )
            .unwrap(),
            Some(Start::String(_)) | None => {}
        }
        x.push('>');
        if let Some(Start::String(s)) = &v.start {
            write!(x, "<Start value=\"{}\"/>", escape(s)).unwrap();
        }
        for d in &v.dims {
            write!(x, "<Dimension start=\"{d}\"/>").unwrap();
        }
        writeln!(x, "</{tag}>").unwrap();
    }
    outputs
}
