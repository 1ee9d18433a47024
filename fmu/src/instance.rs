//! One FMU instance in safe Rust: the co-simulation state machine (FMI 2.0's, which
//! FMI 3.0's step mode follows), the parameters, inputs and outputs of `variables`
//! (addressed by their place in the table and the element of an array), and the step
//! solver of the scene.
use crate::variables::{self, Causality, Kind, Role, Var, DEFAULT_CUTS};
use fretting::checkpoint::{Hasher, Kind as Image, Model, Reader, Writer};
use fretting::newton::Tolerance;
use fretting::scene::Scene;
use fretting::state::{Drive, State, StepReport};
use fretting::stepping::{Load, Solver, SolverOptions, Stepping, Tribology, MAX_CUTS};
use std::path::{Path, PathBuf};

/// The FMI states this implementation distinguishes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Instantiated,
    Initialization,
    StepComplete,
    /// A step failed (`fmi2Discard`): the state is the last good one, stepping may go on.
    StepFailed,
    Terminated,
}

/// The co-simulation calls whose validity depends on the state (FMI 2.0's names; the
/// FMI 3.0 calls map onto them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    /// fmi2GetReal / Integer / Boolean / String.
    Get,
    /// fmi2SetReal / Integer / Boolean.
    Set,
    SetString,
    /// fmi2Get/Set/FreeFMUstate and the (de)serialization calls.
    FmuState,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    GetDirectionalDerivative,
    DoStep,
    CancelStep,
    /// fmi2Get*Status.
    GetStatus,
    /// fmi3GetNumberOfVariableDependencies and fmi3GetVariableDependencies.
    Dependencies,
    /// A function of an interface or feature this FMU does not provide (it refuses
    /// in every state, saying why).
    Unsupported,
}

/// Where each call is allowed: the masks of the Reference-FMUs' `fmi2Functions.c`
/// for co-simulation, with one difference: after a discarded step (`StepFailed`) the
/// state is the last good one, so setting inputs and stepping may go on.
pub fn allowed(call: Call) -> &'static [Mode] {
    use Mode::*;
    match call {
        Call::SetDebugLogging
        | Call::Reset
        | Call::FmuState
        | Call::Dependencies
        | Call::Unsupported => {
            &[Instantiated, Initialization, StepComplete, StepFailed, Terminated]
        }
        Call::SetupExperiment | Call::EnterInitializationMode => &[Instantiated],
        Call::ExitInitializationMode => &[Initialization],
        Call::Terminate => &[StepComplete, StepFailed],
        Call::Get | Call::GetDirectionalDerivative => {
            &[Initialization, StepComplete, StepFailed, Terminated]
        }
        Call::Set => &[Instantiated, Initialization, StepComplete, StepFailed],
        Call::SetString => &[Instantiated, Initialization],
        Call::SetRealInputDerivatives => &[Instantiated, Initialization, StepComplete, StepFailed],
        Call::GetRealOutputDerivatives | Call::GetStatus => &[StepComplete, StepFailed, Terminated],
        Call::DoStep => &[StepComplete, StepFailed],
        Call::CancelStep => &[],
    }
}

/// A misuse or failure: the FMI status to return and the message to log.
#[derive(Debug)]
pub enum Fault {
    /// `fmi2Discard`: the step could not be finished; the state is untouched.
    Discard(String),
    /// `fmi2Error`.
    Error(String),
}

pub type Result<T> = std::result::Result<T, Fault>;

impl Fault {
    pub fn message(self) -> String {
        match self {
            Fault::Error(m) | Fault::Discard(m) => m,
        }
    }
}

/// The one mapping of the library's errors: an increment that did not converge is a
/// discarded step (the state stays the last good one), anything else an error. The
/// message starts with the error's name in brackets (`tag`).
impl From<fretting::Error> for Fault {
    fn from(e: fretting::Error) -> Fault {
        let m = tagged(tag(&e), &e);
        match e.failure() {
            Some(_) => Fault::Discard(m),
            None => Fault::Error(m),
        }
    }
}

/// What an error names, to match on rather than its wording: a failed increment's kind
/// (`iteration_limit`, `patch_edge`, `wear_coupling`, ...) or the key of a refused input.
fn tag(e: &fretting::Error) -> &str {
    e.failure().map(|f| f.kind.name()).or(e.key()).unwrap_or("")
}

/// `[tag] message` (the message alone for an empty tag).
fn tagged(tag: &str, message: impl std::fmt::Display) -> String {
    if tag.is_empty() {
        message.to_string()
    } else {
        format!("[{tag}] {message}")
    }
}

fn error<T>(msg: impl Into<String>) -> Result<T> {
    Err(Fault::Error(msg.into()))
}

/// What an FMU state (`fmi2GetFMUstate`) holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub mode: Mode,
    pub time: f64,
    pub params: Params,
    pub inputs: Vec<f64>,
    pub previous_inputs: Vec<f64>,
    pub state: Option<State>,
    pub last_step: StepReport,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub scene: String,
    pub mu: f64,
    pub wear: f64,
    pub increments: i32,
    pub tolerance: f64,
    /// Adaptive stepping's accuracy of each increment; 0: one backward-Euler step each.
    pub accuracy: f64,
    /// Halvings of a failed increment before the step is discarded.
    pub max_cuts: i32,
    /// Force control of the foundation's directions (n, t, o); false: position.
    pub control: [bool; 3],
}

/// A master's part in a step's increments (FMI 3.0's intermediate update).
pub trait Intermediate {
    /// The inputs the master sets for the increment that ends at `time`, as `(place in
    /// the inputs, value)`.
    fn inputs(&mut self, time: f64) -> Result<Vec<(usize, f64)>>;
    /// The increment that ends at `time` is solved: the master may read `instance`'s
    /// outputs there (the `*_step` ones over the step so far); true ends the step at
    /// `time` (early return).
    fn solved(&mut self, time: f64, instance: &Instance) -> bool;
}

pub struct Instance {
    pub name: String,
    guid: String,
    resources: PathBuf,
    /// The packaged scene: it fixes the variables.
    packaged: Scene,
    pub vars: Vec<Var>,
    /// `(variable, element)` of each FMI 2.0 value reference.
    fmi2: Vec<(usize, usize)>,
    pub mode: Mode,
    params: Params,
    /// Foundation (d_n, d_t, d_o), prescribed forces (F_n, Q_t, Q_o), then one
    /// amplitude per load pattern (`input_index`).
    inputs: Vec<f64>,
    previous_inputs: Vec<f64>,
    pub time: f64,
    pub last_successful_time: f64,
    solver: Option<Solver>,
    /// The model of the scene in use and the box of its `[output.stresses]` (the
    /// packaged scene's when it has none), when the packaged scene asks for stresses.
    below: Option<(Box<fretting::model::Model>, fretting::scene::StressSpec)>,
    /// The subsurface outputs (`StressField::extremes`) of the state they were
    /// computed for, by its key (`below_key`): a master reads them element by element.
    extremes: std::cell::RefCell<Option<(u64, Extremes)>>,
    initial: Option<State>,
    /// The last communication step's increments summed (`StepReport::add`).
    last_step: StepReport,
    /// The solver options of the scene in use (the `tolerance` parameter 0 restores them).
    scene_options: Option<SolverOptions>,
    /// The stop time of `fmi2SetupExperiment`, when defined.
    stop_time: Option<f64>,
    /// The last step failed although cut: `fmi2Terminated` tells the master to stop.
    gave_up: bool,
    /// An input whose last value was refused (NaN): no step until it is set again.
    refused_input: Option<String>,
    /// First time derivatives of the inputs for the next step (`canInterpolateInputs`):
    /// the step reaches `input + derivative * h`; zero (hold) unless set for it.
    derivatives: Vec<f64>,
    /// The last completed step's start, for its directional derivatives.
    last_start: Option<StepStart>,
}

/// Where a completed communication step started: the solver state, the inputs it
/// ramped from and those it reached, its time, length and increments.
#[derive(Debug, Clone)]
struct StepStart {
    state: State,
    from: Vec<f64>,
    to: Vec<f64>,
    t: f64,
    h: f64,
    increments: usize,
}

impl Instance {
    /// Reads `resources/scene.toml` and checks the GUID against it.
    pub fn new(name: &str, guid: &str, resources: PathBuf) -> Result<Instance> {
        let path = resources.join("scene.toml");
        let text = Scene::read(&path)
            .map_err(|e| Fault::Error(format!("cannot read the packaged scene: {e}")))?;
        let packaged = Scene::parse(&text).map_err(|e| e.in_file(&path))?;
        let vars = variables::table(&packaged);
        let expected = variables::guid(&text, &vars);
        if guid != expected {
            return error(format!("GUID {guid} does not match this FMU's {expected} (modelDescription.xml and binary from different builds?)"));
        }
        let params = Params::start(&packaged, &vars);
        let n_inputs = LOADS + packaged.model.patterns.len();
        Ok(Instance {
            name: name.into(),
            guid: expected,
            resources,
            packaged,
            fmi2: variables::fmi2_scalars(&vars),
            vars,
            mode: Mode::Instantiated,
            params,
            inputs: vec![0.0; n_inputs],
            previous_inputs: vec![0.0; n_inputs],
            time: 0.0,
            last_successful_time: 0.0,
            solver: None,
            below: None,
            extremes: Default::default(),
            initial: None,
            last_step: StepReport::default(),
            scene_options: None,
            stop_time: None,
            gave_up: false,
            refused_input: None,
            derivatives: vec![0.0; n_inputs],
            last_start: None,
        })
    }

    /// Whether the master should stop: terminated, or the last step failed although cut.
    pub fn wants_termination(&self) -> bool {
        self.mode == Mode::Terminated || self.gave_up
    }

    /// The solver's tribology and options from the parameters: the scene's options with
    /// `tolerance` (when > 0), `max_cuts` and the stepping of `accuracy`.
    fn apply_params(&mut self) -> Result<()> {
        let (Some(solver), Some(base)) = (self.solver.as_mut(), self.scene_options) else {
            return Ok(());
        };
        let mut opts = base;
        if self.params.tolerance > 0.0 {
            opts.newton.tolerance = Tolerance::Relative(self.params.tolerance);
        }
        opts.max_cuts = self.params.max_cuts as usize;
        opts.stepping = Stepping::of_accuracy(self.params.accuracy);
        solver.set_options(opts)?;
        solver.set_tribology(Tribology { mu: self.params.mu, wear: self.params.wear })?;
        Ok(())
    }

    /// Identifies this FMU's states: the packaged scene and the variables.
    fn fingerprint(&self) -> u64 {
        let mut h = Hasher::default();
        h.bytes(self.guid.as_bytes());
        h.finish()
    }

    fn var(&self, var: usize, kind: Kind) -> Result<&Var> {
        match self.vars.get(var) {
            Some(v) if v.kind == kind => Ok(v),
            Some(v) => error(format!("{} is not of type {kind:?}", v.name)),
            None => error(format!("variable {var} out of range 0..{}", self.vars.len())),
        }
    }

    /// The `(variable, element)` of FMI 2.0 value reference `vr`.
    pub fn scalar(&self, vr: u32) -> Result<(usize, usize)> {
        self.fmi2.get(vr as usize).copied().ok_or_else(|| {
            Fault::Error(format!("value reference {vr} out of range 0..{}", self.fmi2.len()))
        })
    }

    /// The variable of FMI 3.0 value reference `vr` (its place in the table).
    pub fn variable(&self, vr: u32) -> Result<&Var> {
        self.vars.get(vr as usize).ok_or_else(|| {
            Fault::Error(format!("value reference {vr} out of range 0..{}", self.vars.len()))
        })
    }

    /// The inputs as `(variable, place in the inputs)`.
    pub fn input_slots(&self) -> Vec<(usize, usize)> {
        self.vars.iter().enumerate().filter_map(|(i, v)| Some((i, input_index(v.role)?))).collect()
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<()> {
        if !start.is_finite() {
            return error(format!("start time {start} is not finite"));
        }
        if let Some(t) = stop {
            if !(t >= start && t.is_finite()) {
                return error(format!(
                    "stop time {t} must be finite and not before the start time {start}"
                ));
            }
        }
        self.stop_time = stop;
        self.time = start;
        self.last_successful_time = start;
        Ok(())
    }

    /// The one check of the state machine, made by every entry point before it acts.
    pub fn check(&self, call: Call, what: &str) -> Result<()> {
        if allowed(call).contains(&self.mode) {
            Ok(())
        } else {
            error(format!("{what} is not allowed in state {:?}", self.mode))
        }
    }

    pub fn enter_initialization(&mut self) -> Result<()> {
        self.mode = Mode::Initialization;
        Ok(())
    }

    /// Builds the solver of the chosen scene with the parameters. Each of a step's
    /// `increments_per_step` increments is sub-divided to the `accuracy` parameter, or
    /// one backward-Euler step at accuracy 0, whatever the scene's `stepping` (which is
    /// the program's): the master's steps are the load's samples.
    pub fn exit_initialization(&mut self) -> Result<()> {
        let scene = self.scene_file()?;
        let options = scene.options;
        let solver = scene
            .model
            .solver(Tribology { mu: self.params.mu, wear: self.params.wear }, options)
            .map_err(|e| e.in_file(&self.params.scene))?;
        let packaged = self.packaged.file.output.stresses.as_ref();
        self.below = packaged.map(|p| {
            let spec = scene.file.output.stresses.clone().unwrap_or_else(|| p.clone());
            (Box::new(scene.model), spec)
        });
        self.initial = Some(solver.state().clone());
        self.solver = Some(solver);
        self.scene_options = Some(options);
        self.apply_params()?;
        self.previous_inputs = self.inputs.clone();
        // A box the model cannot give is refused here, not at the master's first read.
        self.extremes()?;
        self.mode = Mode::StepComplete;
        Ok(())
    }

    /// The scene named by the `scene` parameter, checked against the packaged one.
    fn scene_file(&self) -> Result<Scene> {
        if self.params.scene == "scene.toml" {
            return Ok(self.packaged.clone());
        }
        let p = Path::new(&self.params.scene);
        let path = if p.is_absolute() { p.to_path_buf() } else { self.resources.join(p) };
        let scene = Scene::from_file(&path)?;
        let names = |s: &Scene| s.model.patterns.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
        if names(&scene) != names(&self.packaged)
            || scene.model.surface.len() != self.packaged.model.surface.len()
        {
            return error(format!(
                "scene {} has load patterns {:?} and {} contact nodes; this FMU's variables are for {:?} and {}",
                path.display(),
                names(&scene),
                scene.model.surface.len(),
                names(&self.packaged),
                self.packaged.model.surface.len()
            ));
        }
        Ok(scene)
    }

    pub fn terminate(&mut self) -> Result<()> {
        self.mode = Mode::Terminated;
        Ok(())
    }

    /// Back to the state after instantiation, parameters and inputs at their start values.
    pub fn reset(&mut self) {
        self.mode = Mode::Instantiated;
        self.params = Params::start(&self.packaged, &self.vars);
        self.inputs.iter_mut().for_each(|x| *x = 0.0);
        self.previous_inputs.iter_mut().for_each(|x| *x = 0.0);
        self.time = 0.0;
        self.last_successful_time = 0.0;
        self.solver = None;
        self.below = None;
        self.initial = None;
        self.last_step = StepReport::default();
        self.scene_options = None;
        self.stop_time = None;
        self.gave_up = false;
        self.refused_input = None;
        self.derivatives.iter_mut().for_each(|d| *d = 0.0);
        self.last_start = None;
    }

    pub fn set_real(&mut self, var: usize, value: f64) -> Result<()> {
        let v = self.var(var, Kind::Real)?.clone();
        if !value.is_finite() {
            if v.causality == Causality::Input {
                self.refused_input = Some(v.name.clone());
            }
            return error(format!("{} = {value} is not finite", v.name));
        }
        if v.causality == Causality::Input && self.refused_input.as_deref() == Some(v.name.as_str())
        {
            self.refused_input = None;
        }
        match v.role {
            Role::Mu | Role::Wear => {
                if value < 0.0 {
                    return error(format!("{} = {value} must be >= 0", v.name));
                }
                if v.role == Role::Mu {
                    self.params.mu = value
                } else {
                    self.params.wear = value
                }
                self.apply_params()?;
            }
            Role::Tolerance => {
                if value < 0.0 {
                    return error(format!(
                        "tolerance = {value} must be >= 0 (0: the scene's test)"
                    ));
                }
                self.params.tolerance = value;
                self.apply_params()?;
            }
            Role::Accuracy => {
                if !(0.0..1.0).contains(&value) {
                    return error(format!("accuracy = {value} must be 0 (one backward-Euler step per increment) or lie strictly between 0 and 1"));
                }
                self.params.accuracy = value;
                self.apply_params()?;
            }
            role => match input_index(role) {
                Some(k) => {
                    self.check_input(k, value, &self.inputs)
                        .map_err(|e| Fault::Error(tagged(&v.name, e)))?;
                    self.check_drive(k, value, &v.name)?;
                    self.inputs[k] = value;
                }
                None => {
                    return error(format!(
                        "{} is {}",
                        v.name,
                        if v.causality == Causality::Output { "an output" } else { "not settable" }
                    ))
                }
            },
        }
        Ok(())
    }

    /// Whether input `k` may take `value` beside the other `inputs`: the packaged
    /// scene's symmetry planes allow only tangential motion (and forces) along them.
    fn check_input(&self, k: usize, value: f64, inputs: &[f64]) -> fretting::Result<()> {
        if let Some(base) = [1, 4].into_iter().find(|b| k == *b || k == b + 1) {
            let mut d = [inputs[base], inputs[base + 1]];
            d[k - base] = value;
            self.packaged.model.check_tangential(d)?;
        }
        Ok(())
    }

    /// A non-zero position of a force-controlled direction, or force of a
    /// position-controlled one, would be ignored: refused, naming the parameter.
    fn check_drive(&self, k: usize, value: f64, name: &str) -> Result<()> {
        const DIR: [&str; 3] = ["n", "t", "o"];
        match k {
            0..3 if self.params.control[k] && value != 0.0 => error(format!("{name} = {value}: direction {0} is force-controlled (control_{0} = 1); its force input drives it", DIR[k])),
            3..6 if !self.params.control[k - 3] && value != 0.0 => error(format!("{name} = {value}: direction {0} is position-controlled (control_{0} = 0); set control_{0} = 1 before the first step to prescribe its force", DIR[k - 3])),
            _ => Ok(()),
        }
    }

    /// `fmi2SetRealInputDerivatives`: the first derivative of a real input for the next
    /// step (higher orders are refused: the inputs are interpolated linearly).
    pub fn set_input_derivative(&mut self, var: usize, order: i32, value: f64) -> Result<()> {
        let v = self.var(var, Kind::Real)?.clone();
        let Some(k) = input_index(v.role) else {
            return error(format!("{} is not an input: no derivative", v.name));
        };
        if order != 1 {
            return error(format!(
                "derivative of order {order} of {}: only order 1 is used (linear interpolation)",
                v.name
            ));
        }
        if !value.is_finite() {
            return error(format!("derivative of {} = {value} is not finite", v.name));
        }
        if value != 0.0 {
            self.check_input(k, value, &vec![0.0; self.inputs.len()])
                .map_err(|e| Fault::Error(tagged(&format!("der({})", v.name), e)))?;
            self.check_drive(k, value, &format!("derivative of {}", v.name))?;
        }
        self.derivatives[k] = value;
        Ok(())
    }

    pub fn set_integer(&mut self, var: usize, value: i32) -> Result<()> {
        let v = self.var(var, Kind::Integer)?;
        match v.role {
            Role::IncrementsPerStep if value >= 1 => {
                self.params.increments = value;
                Ok(())
            }
            Role::IncrementsPerStep => error(format!("increments_per_step = {value} must be >= 1")),
            Role::MaxCuts if (0..=MAX_CUTS as i32).contains(&value) => {
                self.params.max_cuts = value;
                self.apply_params()
            }
            Role::MaxCuts => error(format!("max_cuts = {value} must lie in 0..={MAX_CUTS}")),
            Role::Control(_) if !matches!(self.mode, Mode::Instantiated | Mode::Initialization) => {
                error(format!("{} is fixed: set it before the first step", v.name))
            }
            Role::Control(k) if value == 0 || value == 1 => {
                let name = v.name.clone();
                self.params.control[k] = value == 1;
                // The inputs of the drive no longer in use must be zero.
                let unused = if value == 1 { k } else { k + 3 };
                if self.inputs[unused] != 0.0 {
                    self.params.control[k] = value != 1;
                    return error(format!("{name} = {value}: the input of the other drive of this direction is {} (set it to 0 first)", self.inputs[unused]));
                }
                Ok(())
            }
            Role::Control(_) => {
                error(format!("{} = {value} must be 0 (position) or 1 (force)", v.name))
            }
            _ => error(format!("{} cannot be set", v.name)),
        }
    }

    pub fn set_string(&mut self, var: usize, value: &str) -> Result<()> {
        let v = self.var(var, Kind::String)?;
        if v.role != Role::SceneFile {
            return error(format!("{} cannot be set", v.name));
        }
        let p = Path::new(value);
        let path = if p.is_absolute() { p.to_path_buf() } else { self.resources.join(p) };
        if !path.is_file() {
            return error(format!("scene file {} does not exist", path.display()));
        }
        self.params.scene = value.to_string();
        Ok(())
    }

    /// Element `e` of Real variable `var`.
    pub fn get_real(&self, var: usize, e: usize) -> Result<f64> {
        let v = self.var(var, Kind::Real)?;
        if matches!(v.role, Role::SubsurfaceMax(_) | Role::SubsurfaceMaxPoint(_)) {
            self.extremes()?;
        }
        self.real_of(v, e).ok_or_else(|| Fault::Error(format!("{} has no element {e}", v.name)))
    }

    /// The value of element `e` of `v` (None for roles that are not Real).
    fn real_of(&self, v: &Var, e: usize) -> Option<f64> {
        if e >= v.n_values() {
            return None;
        }
        let solver = self.solver.as_ref();
        let summary = || solver.map(|s| s.summary()).unwrap_or_default();
        let out = |f: &dyn Fn(&Solver) -> f64| Some(solver.map_or(0.0, f));
        let ok = Some;
        match v.role {
            Role::Time => ok(self.time),
            Role::Mu => ok(self.params.mu),
            Role::Wear => ok(self.params.wear),
            Role::Tolerance => ok(self.params.tolerance),
            Role::Accuracy => ok(self.params.accuracy),
            Role::WornVolumeErrorStep => ok(self.last_step.worn_volume_error),
            Role::Indentation
            | Role::TangentialT
            | Role::TangentialO
            | Role::ForceInput(_)
            | Role::Load(_) => ok(self.inputs[input_index(v.role)?]),
            Role::GlobalForce(k) => out(&|s| s.force_global()[k]),
            Role::FoundationPosition(k) => out(&|s| {
                let f = s.state().foundation;
                [f.d_n, f.d_t, f.d_o][k]
            }),
            Role::NormalForce => ok(summary().force[0]),
            Role::TangentialForceT => ok(summary().force[1]),
            Role::TangentialForceO => ok(summary().force[2]),
            Role::MaxPressure => ok(summary().max_pressure),
            Role::ContactArea => ok(summary().contact_area),
            Role::StickArea => ok(summary().stick_area),
            Role::WornVolume => ok(summary().worn_volume),
            Role::MaxWear => ok(summary().max_wear),
            Role::DissipationStep => ok(self.last_step.dissipation),
            Role::WornVolumeStep => ok(self.last_step.worn_volume),
            Role::EntryWornVolumeStep => ok(self.last_step.entry_worn_volume),
            Role::WearRuleExcessStep => ok(self.last_step.rule_excess),
            Role::DissipationTotal => ok(summary().dissipation_total),
            Role::Pressure => out(&|s| s.state().p[3 * e] / s.weights()[e]),
            Role::WearGap => out(&|s| s.state().wear[e]),
            Role::NodePosition => ok(self.packaged.model.surface.xyz[e / 3][e % 3]),
            Role::NodeWeight => ok(self.packaged.model.surface.weights[e]),
            Role::SubsurfaceMax(k) => self.extremes().ok().map(|x| x[k].0),
            Role::SubsurfaceMaxPoint(k) => self.extremes().ok().map(|x| x[k].1[e]),
            Role::FullBody(k) => {
                let extensive = self.vars.iter().find(|x| x.role == variables::EXTENSIVE[k])?;
                ok(self.real_of(extensive, 0)? / self.packaged.model.modelled_fraction())
            }
            _ => None,
        }
    }

    /// The largest von Mises, shear and principal stress on the box below the surface
    /// at the current state, and where (`StressField::extremes`; zero before the solver
    /// exists), computed once per state.
    fn extremes(&self) -> Result<Extremes> {
        let (Some(solver), Some((model, spec))) = (&self.solver, &self.below) else {
            return Ok([(0.0, [0.0; 3]); 3]);
        };
        let amplitudes = &self.previous_inputs[LOADS..];
        let key = below_key(&solver.state().p, amplitudes);
        if let Some((k, x)) = *self.extremes.borrow() {
            if k == key {
                return Ok(x);
            }
        }
        let field = fretting::subsurface::on_box(model, solver, spec, amplitudes)
            .map_err(|e| Fault::Error(format!("the stresses below the surface: {e}")))?;
        let x = field.extremes();
        *self.extremes.borrow_mut() = Some((key, x));
        Ok(x)
    }

    /// Every element of variable `var` (Real or Integer) as f64.
    pub fn values(&self, var: usize) -> Result<Vec<f64>> {
        (0..self.vars[var].n_values())
            .map(|e| match self.vars[var].kind {
                Kind::Integer => self.get_integer(var, e).map(f64::from),
                _ => self.get_real(var, e),
            })
            .collect()
    }

    /// Element `e` of Integer variable `var`.
    pub fn get_integer(&self, var: usize, e: usize) -> Result<i32> {
        let v = self.var(var, Kind::Integer)?;
        match v.role {
            _ if e >= v.n_values() => error(format!("{} has no element {e}", v.name)),
            Role::IncrementsPerStep => Ok(self.params.increments),
            Role::MaxCuts => Ok(self.params.max_cuts),
            Role::Control(k) => Ok(self.params.control[k] as i32),
            Role::NewtonIterations => {
                Ok(self.last_step.newton.iterations.min(i32::MAX as usize) as i32)
            }
            Role::Substeps => Ok(self.last_step.substeps.min(i32::MAX as usize) as i32),
            Role::EdgeContact => Ok(self.edge_contact() as i32),
            Role::Status => Ok(self.solver.as_ref().map_or(0, |s| s.state().status[e] as i32)),
            _ => error(format!("{} is not an Integer", v.name)),
        }
    }

    /// Nodes of the patch's edge in contact at the current state.
    pub fn edge_contact(&self) -> usize {
        self.solver.as_ref().map_or(0, |s| s.summary().edge_contact)
    }

    pub fn get_string(&self, var: usize) -> Result<String> {
        self.var(var, Kind::String)?;
        Ok(self.params.scene.clone())
    }

    /// One communication step from `t` of length `h`: `increments_per_step` solver
    /// increments ramping the inputs from their previous values to the current ones
    /// (moved on by their derivatives). `intermediate` (FMI 3.0's intermediate update)
    /// is asked for each increment's inputs, which replace the ramp's, and told of each
    /// increment solved; when it ends the step early, the step ends there (at the time
    /// returned, which is then the FMU's). A failure leaves the state at `t` and returns
    /// `Fault::Discard`.
    pub fn do_step(
        &mut self,
        t: f64,
        h: f64,
        intermediate: Option<&mut dyn Intermediate>,
    ) -> Result<f64> {
        if !(h > 0.0 && h.is_finite() && t.is_finite()) {
            return error(format!("communication step t = {t}, h = {h} must be finite with h > 0"));
        }
        if (t - self.time).abs() > 1e-9 * (1.0 + self.time.abs()) {
            return error(format!("the step starts at t = {t}, the FMU is at t = {} (no rollback without restoring an FMU state)", self.time));
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop + 1e-9 * (1.0 + stop.abs()) {
                return error(format!("the step to t = {} goes past the stop time {stop}", t + h));
            }
        }
        if let Some(name) = &self.refused_input {
            return error(format!("input {name} was refused (not finite) and not set since: set it before the next step"));
        }
        let saved =
            self.solver.as_ref().expect("solver exists after initialization").state().clone();
        // The inputs reached at t + h: the values set, moved on by their derivatives.
        let target: Vec<f64> =
            self.inputs.iter().zip(&self.derivatives).map(|(u, d)| u + d * h).collect();
        let from = self.previous_inputs.clone();
        let n = self.params.increments as usize;
        let (reached, step, taken) = match self.ramp(t, h, n, &from, &target, intermediate) {
            Ok(done) => done,
            Err(e) => {
                let solver = self.solver.as_mut().unwrap();
                solver.set_state(saved).expect("restoring the state it had");
                self.mode = Mode::StepFailed;
                self.gave_up = matches!(e, Fault::Discard(_));
                return Err(e);
            }
        };
        // A step ended early took `taken` of its `n` increments: h taken / n.
        let h = if taken == n { h } else { h * taken as f64 / n as f64 };
        self.last_start =
            Some(StepStart { state: saved, from, to: reached.clone(), t, h, increments: taken });
        self.inputs = reached;
        self.previous_inputs = self.inputs.clone();
        self.derivatives.iter_mut().for_each(|d| *d = 0.0);
        self.time = t + h;
        self.last_successful_time = self.time;
        self.last_step = step;
        self.mode = Mode::StepComplete;
        self.gave_up = false;
        Ok(self.time)
    }

    /// The `n` increments of a step from `t` by `h` that ramp the inputs from `from` to
    /// `to`, the intermediate update's inputs replacing the ramp's where given; the
    /// inputs reached, the increments' report summed and the increments taken (fewer
    /// than `n` when the intermediate update ended the step early). On failure the
    /// caller restores the state.
    fn ramp(
        &mut self,
        t: f64,
        h: f64,
        n: usize,
        from: &[f64],
        to: &[f64],
        mut intermediate: Option<&mut dyn Intermediate>,
    ) -> Result<(Vec<f64>, StepReport, usize)> {
        let mut step = StepReport::default();
        let mut at = from.to_vec();
        for k in 1..=n {
            let s = k as f64 / n as f64;
            at = from.iter().zip(to).map(|(a, b)| a + (b - a) * s).collect();
            if let Some(update) = intermediate.as_mut() {
                for (j, value) in update.inputs(t + h * s)? {
                    if let Err(e) = self.check_input(j, value, &at) {
                        let when = t + h * s;
                        return error(format!(
                            "input set in the intermediate update at t = {when}: {e}"
                        ));
                    }
                    at[j] = value;
                }
            }
            let drive: [Drive; 3] = std::array::from_fn(|d| {
                if self.params.control[d] {
                    Drive::Force(at[3 + d])
                } else {
                    Drive::Position(at[d])
                }
            });
            let solver = self.solver.as_mut().expect("solver exists after initialization");
            match solver.step_driven(h / n as f64, Load::Patterns(&at[LOADS..]), drive, None) {
                Ok(r) => step.add(r),
                Err(e) => {
                    return Err(Fault::Discard(tagged(tag(&e), format!("step from t = {t} by {h} failed at increment {k} of {n}: {e}; the FMU stays at t = {t}"))));
                }
            }
            if let Some(update) = intermediate.as_mut() {
                // The `*_step` outputs read there are the step's so far.
                std::mem::swap(&mut self.last_step, &mut step);
                let early = update.solved(t + h * s, self);
                std::mem::swap(&mut self.last_step, &mut step);
                if early && k < n {
                    return Ok((at, step, k));
                }
            }
        }
        Ok((at, step, n))
    }

    /// The directional derivative of the Real outputs `unknowns` ((variable, element)
    /// each) along `seed` of the Real inputs `knowns`: that of the last completed step's
    /// map, its outputs at its end against the inputs it reached there, from the state
    /// at its start held (what a master that iterates a step with rollback linearises:
    /// the contact's tangent stiffness over the step). A one-sided difference of two
    /// re-solves of the step from its start (Newton to 1e-13 of |P|) with the inputs
    /// at its end moved by `eps seed`, `eps` 1e-6 of their size: the contact's response
    /// is B-differentiable, so where a node changes status this is the derivative in
    /// the seed's direction, not a linear map. The state is left as it was.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[(usize, usize)],
        knowns: &[(usize, usize)],
        seed: &[f64],
    ) -> Result<Vec<f64>> {
        for &(var, _) in unknowns {
            let v = self.var(var, Kind::Real)?;
            if v.causality != Causality::Output {
                return error(format!("unknown {} is not an output", v.name));
            }
        }
        let mut slots = Vec::with_capacity(knowns.len());
        for &(var, _) in knowns {
            let v = self.var(var, Kind::Real)?;
            match (v.causality, input_index(v.role)) {
                (Causality::Input, Some(j)) => slots.push(j),
                _ => return error(format!("known {} is not an input", v.name)),
            }
        }
        if seed.len() != knowns.len() || seed.iter().any(|x| !x.is_finite()) {
            return error(format!(
                "the seed must hold {} finite values, one per known",
                knowns.len()
            ));
        }
        let Some(start) = self.last_start.clone() else {
            return error("directional derivatives are those of the last communication step: none has been completed since initialization, a reset or an FMU state set");
        };
        // The size of each input: 1 µm for positions, 1 N for forces, 1 for amplitudes.
        let unit = |j: usize| if j < 3 { 1e-6 } else { 1.0 };
        let eps = slots
            .iter()
            .zip(seed)
            .filter(|(_, v)| **v != 0.0)
            .map(|(&j, v)| 1e-6 * (start.to[j].abs() + unit(j)) / v.abs())
            .fold(f64::INFINITY, f64::min);
        if eps == f64::INFINITY {
            return Ok(vec![0.0; unknowns.len()]);
        }
        let mut moved = start.to.clone();
        for (&j, v) in slots.iter().zip(seed) {
            moved[j] += eps * v;
        }
        let (now, now_step) =
            (self.solver.as_ref().unwrap().state().clone(), self.last_step.clone());
        let mut opts = *self.solver.as_ref().unwrap().options();
        opts.newton.tolerance = Tolerance::Relative(1e-13);
        self.solver.as_mut().unwrap().set_options(opts)?;
        let outputs = |me: &mut Self, to: &[f64]| -> Result<Vec<f64>> {
            me.solver.as_mut().unwrap().set_state(start.state.clone())?;
            me.last_step = me.ramp(start.t, start.h, start.increments, &start.from, to, None)?.1;
            unknowns.iter().map(|&(var, e)| me.get_real(var, e)).collect()
        };
        let done = outputs(self, &start.to).and_then(|y0| Ok((y0, outputs(self, &moved)?)));
        self.solver.as_mut().unwrap().set_state(now)?;
        self.last_step = now_step;
        self.apply_params()?;
        let (y0, y1) = done?;
        Ok(y0.iter().zip(&y1).map(|(a, b)| (b - a) / eps).collect())
    }

    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            mode: self.mode,
            time: self.time,
            params: self.params.clone(),
            inputs: self.inputs.clone(),
            previous_inputs: self.previous_inputs.clone(),
            state: self.solver.as_ref().map(|s| s.state().clone()),
            last_step: self.last_step.clone(),
        }
    }

    pub fn restore(&mut self, s: &Snapshot) -> Result<()> {
        if s.inputs.len() != self.inputs.len() {
            return error("FMU state of a different model");
        }
        match (&s.state, s.mode) {
            (Some(state), _) => {
                if self.solver.is_none() || s.params.scene != self.params.scene {
                    // Rebuild for the snapshot's scene and parameters, then restore.
                    self.mode = Mode::Initialization;
                    self.params = s.params.clone();
                    self.exit_initialization()?;
                }
                self.params = s.params.clone();
                self.apply_params()?;
                self.solver.as_mut().unwrap().set_state(state.clone())?;
            }
            (None, _) => {
                self.solver = None;
                self.below = None;
                self.initial = None;
            }
        }
        self.mode = s.mode;
        self.time = s.time;
        self.last_successful_time = s.time;
        self.params = s.params.clone();
        self.inputs = s.inputs.clone();
        self.previous_inputs = s.previous_inputs.clone();
        self.last_step = s.last_step.clone();
        self.gave_up = false;
        self.derivatives.iter_mut().for_each(|d| *d = 0.0);
        self.last_start = None;
        Ok(())
    }
}

impl Params {
    /// The start values of the modelDescription: the packaged scene's mu, k and stepping.
    fn start(packaged: &Scene, vars: &[Var]) -> Params {
        let start = |role| {
            vars.iter()
                .find(|v| v.role == role)
                .and_then(|v| match v.start {
                    Some(variables::Start::Real(x)) => Some(x),
                    _ => None,
                })
                .unwrap_or(0.0)
        };
        let (tolerance, accuracy) = (start(Role::Tolerance), start(Role::Accuracy));
        Params {
            scene: "scene.toml".into(),
            mu: packaged.tribology.mu,
            wear: packaged.tribology.wear,
            increments: 1,
            tolerance,
            accuracy,
            max_cuts: DEFAULT_CUTS,
            control: [false; 3],
        }
    }
}

/// Where the load patterns' amplitudes start in `Instance::inputs`.
const LOADS: usize = 6;

/// The place of an input in `Instance::inputs`: the foundation (d_n, d_t, d_o), the
/// prescribed forces, then one amplitude per load pattern.
fn input_index(role: Role) -> Option<usize> {
    match role {
        Role::Indentation => Some(0),
        Role::TangentialT => Some(1),
        Role::TangentialO => Some(2),
        Role::ForceInput(k) => Some(3 + k),
        Role::Load(k) => Some(LOADS + k),
        _ => None,
    }
}

/// `StressField::extremes`: per scalar its largest value and where.
type Extremes = [(f64, [f64; 3]); 3];

/// What the stresses below the surface depend on: the contact forces and the load
/// patterns' amplitudes, bit for bit.
fn below_key(p: &[f64], amplitudes: &[f64]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    p.iter().chain(amplitudes).for_each(|v| v.to_bits().hash(&mut h));
    h.finish()
}

/// Serialized mode numbers.
const MODES: [Mode; 5] = [
    Mode::Instantiated,
    Mode::Initialization,
    Mode::StepComplete,
    Mode::StepFailed,
    Mode::Terminated,
];

impl Snapshot {
    /// An image of the shared checkpoint codec (`checkpoint::Kind::Fmu`) marked with the
    /// fingerprint of the packaged scene: mode, time, parameters, inputs, then the
    /// solver state if there is one.
    pub fn to_bytes(&self, inst: &Instance) -> Vec<u8> {
        let mut w = Writer::new(Image::Fmu, inst.fingerprint());
        w.usize(MODES.iter().position(|m| *m == self.mode).unwrap()).f64(self.time);
        w.f64(self.params.mu)
            .f64(self.params.wear)
            .u64(self.params.increments as u64)
            .f64(self.params.tolerance)
            .f64(self.params.accuracy)
            .u64(self.params.max_cuts as u64)
            .bytes(self.params.scene.as_bytes());
        for c in self.params.control {
            w.u64(c as u64);
        }
        let l = &self.last_step;
        w.f64s(&[
            l.dissipation,
            l.worn_volume,
            l.entry_worn_volume,
            l.rule_excess,
            l.worn_volume_error,
        ])
        .u64(l.newton.iterations as u64)
        .usize(l.substeps);
        w.usize(self.inputs.len()).f64s(&self.inputs).f64s(&self.previous_inputs);
        w.u64(self.state.is_some() as u64);
        if let Some(s) = &self.state {
            s.write(&mut w);
        }
        w.finish()
    }

    /// Reads `to_bytes` of an instance of this FMU; every value is validated.
    pub fn from_bytes(bytes: &[u8], inst: &Instance) -> Result<Snapshot> {
        Self::decode(bytes, inst).map_err(|e| Fault::Error(format!("serialized FMU state: {e}")))
    }

    fn decode(bytes: &[u8], inst: &Instance) -> fretting::Result<Snapshot> {
        let mut r = Reader::open(bytes, Image::Fmu, Model::Same(inst.fingerprint()))?;
        let mode = MODES[r.count("mode", MODES.len() - 1)?];
        let time = r.f64("time")?;
        let (mu, wear) = (r.f64("mu")?, r.f64("wear coefficient")?);
        let increments = r.count("increments per step", i32::MAX as usize)? as i32;
        let tolerance = r.f64("tolerance")?;
        let accuracy = r.f64("accuracy")?;
        let max_cuts = r.count("max cuts", MAX_CUTS)? as i32;
        let scene = String::from_utf8(r.bytes("scene", 1 << 16)?.to_vec())
            .map_err(|_| fretting::Error::invalid("scene", "the scene name is not UTF-8"))?;
        let mut control = [false; 3];
        for c in &mut control {
            *c = r.count("control", 1)? == 1;
        }
        let mut last_step = StepReport::default();
        let l = r.f64s("the last step's work and volumes", 5)?;
        (
            last_step.dissipation,
            last_step.worn_volume,
            last_step.entry_worn_volume,
            last_step.rule_excess,
            last_step.worn_volume_error,
        ) = (l[0], l[1], l[2], l[3], l[4]);
        last_step.newton.iterations = r.count("iterations", usize::MAX)?;
        last_step.substeps = r.count("sub-increments", usize::MAX)?;
        let n = r.count("inputs", inst.inputs.len())?;
        if n != inst.inputs.len()
            || mu < 0.0
            || wear < 0.0
            || increments < 1
            || tolerance < 0.0
            || !(0.0..1.0).contains(&accuracy)
        {
            return Err(fretting::Error::invalid(
                "state",
                "it holds inputs or parameters this FMU does not accept",
            ));
        }
        let inputs = r.f64s("inputs", n)?;
        let previous_inputs = r.f64s("previous inputs", n)?;
        let state = match r.count("state flag", 1)? {
            1 => Some(fretting::state::State::read(
                &mut r,
                inst.packaged.model.surface.len(),
                inst.packaged.model.body.rigid_modes(),
            )?),
            _ => None,
        };
        r.end()?;
        Ok(Snapshot {
            mode,
            time,
            params: Params { scene, mu, wear, increments, tolerance, accuracy, max_cuts, control },
            inputs,
            previous_inputs,
            state,
            last_step,
        })
    }
}
