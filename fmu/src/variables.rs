//! The FMU's variables: one table, built from the packaged scene, from which both the
//! binary (value references, roles) and `modelDescription.xml` come, so they cannot drift.
use fretting::scene::Scene;
use std::fmt::Write as _;

/// Per-node outputs (`pressure[i]`, `wear_gap[i]`) are listed for scenes up to this size.
pub const MAX_NODE_OUTPUTS: usize = 2500;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    String,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

/// What a variable stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    SceneFile,
    Mu,
    Wear,
    IncrementsPerStep,
    MaxCuts,
    Tolerance,
    Indentation,
    TangentialT,
    TangentialO,
    /// Amplitude of load pattern k.
    Load(usize),
    NormalForce,
    TangentialForceT,
    TangentialForceO,
    MaxPressure,
    ContactArea,
    StickArea,
    WornVolume,
    MaxWear,
    DissipationStep,
    DissipationTotal,
    NewtonIterations,
    EdgeContact,
    /// `EXTENSIVE[k]` of the full body (a symmetric scene's modelled part scaled up).
    FullBody(usize),
    Pressure(usize),
    WearGap(usize),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i32),
    String(String),
}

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
}

/// `(name, kg, m, s)` exponents of the units used.
const UNITS: [(&str, i32, i32, i32); 8] = [("m", 0, 1, 0), ("m2", 0, 2, 0), ("m3", 0, 3, 0), ("N", 1, 1, -2), ("Pa", 1, -1, -2), ("J", 1, 2, -2), ("1/Pa", -1, 1, 2), ("1", 0, 0, 0)];

/// The resultants that scale with the modelled part of a symmetric scene.
pub const EXTENSIVE: [Role; 6] = [Role::NormalForce, Role::TangentialForceT, Role::TangentialForceO, Role::ContactArea, Role::WornVolume, Role::DissipationTotal];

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
    };
    use Causality::*;
    let tol = match scene.options.newton.tolerance {
        fretting::newton::Tolerance::Relative(t) => t,
        fretting::newton::Tolerance::PaperTheta(_) => 0.0,
    };
    let mut v = vec![
        Var {
            name: "scene".into(),
            kind: Kind::String,
            causality: Parameter,
            role: Role::SceneFile,
            unit: None,
            description: "Scene file (TOML): a name in the FMU's resources/ or an absolute path; it must define the packaged scene's load patterns and number of contact nodes".into(),
            start: Some(Start::String("scene.toml".into())),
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
        },
        Var {
            name: "max_cuts".into(),
            kind: Kind::Integer,
            causality: Parameter,
            role: Role::MaxCuts,
            unit: None,
            description: "Halvings of a solver increment that fails before the step is discarded (0: none); a step that still fails ends the simulation (fmi2Terminated)".into(),
            start: Some(Start::Integer(crate::instance::DEFAULT_CUTS)),
        },
        real("tolerance", Parameter, Role::Tolerance, None, "Newton termination |H| <= tolerance |P| (relative); 0 keeps the scene's test", Some(tol)),
        real("indentation", Input, Role::Indentation, Some("m"), "Foundation displacement towards the body, d_n, reached at the end of the step", Some(0.0)),
        real("tangential_t", Input, Role::TangentialT, Some("m"), "Foundation tangential displacement d_t (along the surface's s axis) at the end of the step", Some(0.0)),
        real("tangential_o", Input, Role::TangentialO, Some("m"), "Foundation tangential displacement d_o (along o = n x t) at the end of the step", Some(0.0)),
    ];
    for (k, p) in scene.model.patterns.iter().enumerate() {
        // A pattern of unit pressure or traction (1 Pa) has its amplitude in Pa; any
        // other is scaled by a dimensionless amplitude.
        let spec = scene.file.body.loads.iter().find(|l| l.name == p.name);
        let unit_pattern = spec.is_some_and(|l| l.pressure == Some(1.0) || l.traction.is_some_and(|t| (t.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-12));
        let (unit, meaning) = if unit_pattern { ("Pa", "the traction it applies (Pa)") } else { ("1", "the factor of the pattern's traction") };
        v.push(real(&format!("load.{}", p.name), Input, Role::Load(k), Some(unit), &format!("Amplitude of load pattern {} at the end of the step: {meaning}", p.name), Some(0.0)));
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
    ];
    // Resultants of a symmetric model are those of the modelled part.
    let planes = scene.model.symmetry_planes();
    let part = match scene.model.modelled_part() {
        None => String::new(),
        Some(part) => format!(", of the modelled {part} (symmetry planes {}; the full body's is {} times this)", planes.join(", "), 1 << planes.len()),
    };
    for (name, role, unit, d) in outputs {
        let extensive = !matches!(role, Role::MaxPressure | Role::MaxWear);
        v.push(real(name, Output, role, unit, &format!("{d}{}", if extensive { part.as_str() } else { "" }), None));
    }
    if !planes.is_empty() {
        for (k, role) in EXTENSIVE.iter().enumerate() {
            let (name, _, unit, d) = outputs.iter().find(|o| o.1 == *role).copied().expect("an extensive output");
            v.push(real(&format!("full_body_{name}"), Output, Role::FullBody(k), unit, &format!("{d}, of the full body ({} times the modelled part's {name})", 1 << planes.len()), None));
        }
    }
    v.push(Var { name: "newton_iterations".into(), kind: Kind::Integer, causality: Output, role: Role::NewtonIterations, unit: None, description: "Newton iterations of the last communication step".into(), start: None });
    v.push(Var {
        name: "edge_contact_nodes".into(),
        kind: Kind::Integer,
        causality: Output,
        role: Role::EdgeContact,
        unit: None,
        description: "Nodes of the contact patch's edge in contact: above 0 the patch may cut the contact off and the forces be too small (enlarge contact.region)".into(),
        start: None,
    });
    let n = scene.model.surface.len();
    if n <= MAX_NODE_OUTPUTS {
        // Node positions rounded to a nanometre (the grid's sums print 0.060000000000000005).
        let at = |i: usize| {
            let x = scene.model.surface.xyz[i].map(|c| (c * 1e9).round() / 1e9 + 0.0);
            format!("x = {} m, y = {} m, z = {} m", x[0], x[1], x[2])
        };
        for i in 0..n {
            v.push(real(&format!("pressure[{}]", i + 1), Output, Role::Pressure(i), Some("Pa"), &format!("Contact pressure at node {} ({})", i + 1, at(i)), None));
        }
        for i in 0..n {
            v.push(real(&format!("wear_gap[{}]", i + 1), Output, Role::WearGap(i), Some("m"), &format!("Wear gap at node {} ({})", i + 1, at(i)), None));
        }
    }
    v
}

/// A GUID from the scene text and the variable names (FNV-1a, hex in GUID layout).
pub fn guid(scene_text: &str, vars: &[Var]) -> String {
    let mut h = 0xcbf29ce484222325u64;
    let mut g = 0x84222325cbf29ce4u64;
    for b in scene_text.bytes().chain(vars.iter().flat_map(|v| v.name.bytes().chain([0]))).chain(env!("CARGO_PKG_VERSION").bytes()) {
        h = (h ^ b as u64).wrapping_mul(0x100000001b3);
        g = (g ^ b as u64).wrapping_mul(0x100000001b3).rotate_left(5);
    }
    let x = format!("{h:016x}{g:016x}");
    format!("{{{}-{}-{}-{}-{}}}", &x[0..8], &x[8..12], &x[12..16], &x[16..20], &x[20..32])
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `modelDescription.xml` for the variables of `scene`.
pub fn model_description(scene: &Scene, scene_text: &str, vars: &[Var]) -> String {
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"fretting\" guid=\"{}\" description=\"{}\" generationTool=\"fretting-fmu {}\" variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
        guid(scene_text, vars),
        escape(&format!("Quasi-static fretting contact (Signorini, Coulomb, Archard; Stromberg 1999): {}", scene.file.title)),
        env!("CARGO_PKG_VERSION")
    )
    .unwrap();
    x.push_str("  <CoSimulation modelIdentifier=\"fretting\" canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" canNotUseMemoryManagementFunctions=\"true\" needsExecutionTool=\"false\"/>\n");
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
    // The scene's own program as the default experiment: 1 s per increment unless it says otherwise.
    let stop = scene.program.steps().last().map_or(1.0, |s| s.to.time);
    writeln!(x, "  <DefaultExperiment startTime=\"0\" stopTime=\"{stop:e}\" stepSize=\"1\"/>").unwrap();
    x.push_str("  <ModelVariables>\n");
    for (vr, v) in vars.iter().enumerate() {
        let (causality, variability, initial) = match (v.causality, v.kind) {
            (Causality::Parameter, Kind::String) => ("parameter", "fixed", Some("exact")),
            (Causality::Parameter, _) => ("parameter", "tunable", Some("exact")),
            (Causality::Input, _) => ("input", "continuous", None),
            (Causality::Output, Kind::Integer) => ("output", "discrete", Some("calculated")),
            (Causality::Output, _) => ("output", "continuous", Some("calculated")),
        };
        write!(x, "    <ScalarVariable name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{causality}\" variability=\"{variability}\"", escape(&v.name), escape(&v.description)).unwrap();
        if let Some(i) = initial {
            write!(x, " initial=\"{i}\"").unwrap();
        }
        x.push('>');
        let start = match &v.start {
            Some(Start::Real(r)) => format!(" start=\"{r:e}\""),
            Some(Start::Integer(i)) => format!(" start=\"{i}\""),
            Some(Start::String(s)) => format!(" start=\"{}\"", escape(s)),
            None => String::new(),
        };
        let unit = v.unit.map(|u| format!(" unit=\"{}\"", escape(u))).unwrap_or_default();
        match v.kind {
            Kind::Real => write!(x, "<Real{unit}{start}/>").unwrap(),
            Kind::Integer => write!(x, "<Integer{start}/>").unwrap(),
            Kind::String => write!(x, "<String{start}/>").unwrap(),
        }
        x.push_str("</ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let outputs: Vec<usize> = (0..vars.len()).filter(|&i| vars[i].causality == Causality::Output).collect();
    // The outputs are those of the state after the last fmi2DoStep: setting an input
    // changes none of them until the next step (no direct feedthrough), and before the
    // first step they are the unloaded surface's.
    for i in &outputs {
        writeln!(x, "      <Unknown index=\"{}\" dependencies=\"\"/>", i + 1).unwrap();
    }
    x.push_str("    </Outputs>\n    <InitialUnknowns>\n");
    for i in &outputs {
        writeln!(x, "      <Unknown index=\"{}\" dependencies=\"\"/>", i + 1).unwrap();
    }
    x.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    x
}
