//! One FMU instance in safe Rust: the FMI 2.0 co-simulation state machine, the
//! parameters, inputs and outputs of `variables`, and the step solver of the scene.
use crate::variables::{self, Causality, Kind, Role, Var};
use fretting::newton::Tolerance;
use fretting::scene::Scene;
use fretting::stepping::{Foundation, Load, Solver, State, Tribology};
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

/// A misuse or failure: the FMI status to return and the message to log.
#[derive(Debug)]
pub enum Fault {
    /// `fmi2Discard`: the step could not be finished; the state is untouched.
    Discard(String),
    /// `fmi2Error`.
    Error(String),
}

pub type Result<T> = std::result::Result<T, Fault>;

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
    pub last_dissipation: f64,
    pub last_iterations: i32,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    pub scene: String,
    pub mu: f64,
    pub wear: f64,
    pub increments: i32,
    pub tolerance: f64,
}

pub struct Instance {
    pub name: String,
    resources: PathBuf,
    /// The packaged scene: it fixes the variables.
    packaged: Scene,
    pub vars: Vec<Var>,
    pub mode: Mode,
    params: Params,
    /// Foundation (d_n, d_t, d_o) then one amplitude per load pattern.
    inputs: Vec<f64>,
    previous_inputs: Vec<f64>,
    pub time: f64,
    pub last_successful_time: f64,
    solver: Option<Solver>,
    initial: Option<State>,
    last_dissipation: f64,
    last_iterations: i32,
}

impl Instance {
    /// Reads `resources/scene.toml` and checks the GUID against it.
    pub fn new(name: &str, guid: &str, resources: PathBuf) -> Result<Instance> {
        let path = resources.join("scene.toml");
        let text = std::fs::read_to_string(&path).map_err(|e| Fault::Error(format!("cannot read the packaged scene {}: {e}", path.display())))?;
        let packaged = Scene::parse(&text).map_err(|e| Fault::Error(format!("packaged scene: {e}")))?;
        let vars = variables::table(&packaged);
        let expected = variables::guid(&text, &vars);
        if guid != expected {
            return error(format!("GUID {guid} does not match this FMU's {expected} (modelDescription.xml and binary from different builds?)"));
        }
        let params = Params::start(&packaged, &vars);
        let n_inputs = 3 + packaged.model.patterns.len();
        Ok(Instance {
            name: name.into(),
            resources,
            packaged,
            vars,
            mode: Mode::Instantiated,
            params,
            inputs: vec![0.0; n_inputs],
            previous_inputs: vec![0.0; n_inputs],
            time: 0.0,
            last_successful_time: 0.0,
            solver: None,
            initial: None,
            last_dissipation: 0.0,
            last_iterations: 0,
        })
    }

    fn var(&self, vr: u32, kind: Kind) -> Result<&Var> {
        match self.vars.get(vr as usize) {
            Some(v) if v.kind == kind => Ok(v),
            Some(v) => error(format!("value reference {vr} ({}) is not of type {kind:?}", v.name)),
            None => error(format!("value reference {vr} out of range 0..{}", self.vars.len())),
        }
    }

    pub fn setup_experiment(&mut self, start: f64) -> Result<()> {
        self.expect(&[Mode::Instantiated], "fmi2SetupExperiment")?;
        if !start.is_finite() {
            return error(format!("start time {start} is not finite"));
        }
        self.time = start;
        self.last_successful_time = start;
        Ok(())
    }

    fn expect(&self, modes: &[Mode], what: &str) -> Result<()> {
        if modes.contains(&self.mode) {
            Ok(())
        } else {
            error(format!("{what} is not allowed in state {:?}", self.mode))
        }
    }

    pub fn enter_initialization(&mut self) -> Result<()> {
        self.expect(&[Mode::Instantiated], "fmi2EnterInitializationMode")?;
        self.mode = Mode::Initialization;
        Ok(())
    }

    /// Builds the solver of the chosen scene with the parameters.
    pub fn exit_initialization(&mut self) -> Result<()> {
        self.expect(&[Mode::Initialization], "fmi2ExitInitializationMode")?;
        let scene = self.scene_file()?;
        let mut opts = scene.options;
        if self.params.tolerance > 0.0 {
            opts.newton.tolerance = Tolerance::Relative(self.params.tolerance);
        }
        let solver = scene
            .model
            .solver(Tribology { mu: self.params.mu, wear: self.params.wear }, opts)
            .map_err(|e| Fault::Error(format!("building the solver of {}: {e}", self.params.scene)))?;
        self.initial = Some(solver.state().clone());
        self.solver = Some(solver);
        self.previous_inputs = self.inputs.clone();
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
        let scene = Scene::from_file(&path).map_err(|e| Fault::Error(format!("scene parameter: {e}")))?;
        let names = |s: &Scene| s.model.patterns.iter().map(|p| p.name.clone()).collect::<Vec<_>>();
        if names(&scene) != names(&self.packaged) || scene.model.surface.len() != self.packaged.model.surface.len() {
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
        self.expect(&[Mode::StepComplete, Mode::StepFailed], "fmi2Terminate")?;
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
        self.initial = None;
        self.last_dissipation = 0.0;
        self.last_iterations = 0;
    }

    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<()> {
        let v = self.var(vr, Kind::Real)?.clone();
        if !value.is_finite() {
            return error(format!("{} = {value} is not finite", v.name));
        }
        match (v.causality, self.mode) {
            (Causality::Output, _) => return error(format!("{} is an output", v.name)),
            (_, Mode::Terminated) => return error(format!("cannot set {} after fmi2Terminate", v.name)),
            _ => {}
        }
        match v.role {
            Role::Mu | Role::Wear => {
                if value < 0.0 {
                    return error(format!("{} = {value} must be >= 0", v.name));
                }
                if v.role == Role::Mu { self.params.mu = value } else { self.params.wear = value }
                if let Some(s) = &mut self.solver {
                    s.set_tribology(Tribology { mu: self.params.mu, wear: self.params.wear }).map_err(|e| Fault::Error(e.to_string()))?;
                }
            }
            Role::Tolerance => {
                if value < 0.0 {
                    return error(format!("tolerance = {value} must be >= 0 (0: the scene's test)"));
                }
                self.params.tolerance = value;
                if let (Some(s), true) = (&mut self.solver, value > 0.0) {
                    s.options.newton.tolerance = Tolerance::Relative(value);
                }
            }
            Role::Indentation => self.inputs[0] = value,
            Role::TangentialT => self.inputs[1] = value,
            Role::TangentialO => self.inputs[2] = value,
            Role::Load(k) => self.inputs[3 + k] = value,
            _ => return error(format!("{} cannot be set", v.name)),
        }
        Ok(())
    }

    pub fn set_integer(&mut self, vr: u32, value: i32) -> Result<()> {
        let v = self.var(vr, Kind::Integer)?;
        match v.role {
            Role::IncrementsPerStep if value >= 1 => {
                self.params.increments = value;
                Ok(())
            }
            Role::IncrementsPerStep => error(format!("increments_per_step = {value} must be >= 1")),
            _ => error(format!("{} cannot be set", v.name)),
        }
    }

    pub fn set_string(&mut self, vr: u32, value: &str) -> Result<()> {
        let v = self.var(vr, Kind::String)?;
        if v.role != Role::SceneFile {
            return error(format!("{} cannot be set", v.name));
        }
        if !matches!(self.mode, Mode::Instantiated | Mode::Initialization) {
            return error("the scene parameter is fixed after initialization");
        }
        let p = Path::new(value);
        let path = if p.is_absolute() { p.to_path_buf() } else { self.resources.join(p) };
        if !path.is_file() {
            return error(format!("scene file {} does not exist", path.display()));
        }
        self.params.scene = value.to_string();
        Ok(())
    }

    pub fn get_real(&self, vr: u32) -> Result<f64> {
        let v = self.var(vr, Kind::Real)?;
        let solver = self.solver.as_ref();
        let out = |f: &dyn Fn(&Solver) -> f64| Ok(solver.map_or(0.0, f));
        match v.role {
            Role::Mu => Ok(self.params.mu),
            Role::Wear => Ok(self.params.wear),
            Role::Tolerance => Ok(self.params.tolerance),
            Role::Indentation => Ok(self.inputs[0]),
            Role::TangentialT => Ok(self.inputs[1]),
            Role::TangentialO => Ok(self.inputs[2]),
            Role::Load(k) => Ok(self.inputs[3 + k]),
            Role::NormalForce => out(&|s| s.resultant()[0]),
            Role::TangentialForceT => out(&|s| s.resultant()[1]),
            Role::TangentialForceO => out(&|s| s.resultant()[2]),
            Role::MaxPressure => out(&|s| s.max_pressure()),
            Role::ContactArea => out(&|s| s.contact_area()),
            Role::StickArea => out(&|s| s.stick_area()),
            Role::WornVolume => out(&|s| s.worn_volume()),
            Role::MaxWear => out(&|s| s.state().wear.iter().fold(0.0f64, |a, b| a.max(*b))),
            Role::DissipationStep => Ok(self.last_dissipation),
            Role::DissipationTotal => out(&|s| s.state().dissipation),
            Role::Pressure(i) => out(&|s| s.state().p[3 * i] / s.weights[i]),
            Role::WearGap(i) => out(&|s| s.state().wear[i]),
            _ => error(format!("{} is not a Real", v.name)),
        }
    }

    pub fn get_integer(&self, vr: u32) -> Result<i32> {
        let v = self.var(vr, Kind::Integer)?;
        match v.role {
            Role::IncrementsPerStep => Ok(self.params.increments),
            Role::NewtonIterations => Ok(self.last_iterations),
            _ => error(format!("{} is not an Integer", v.name)),
        }
    }

    pub fn get_string(&self, vr: u32) -> Result<String> {
        self.var(vr, Kind::String)?;
        Ok(self.params.scene.clone())
    }

    /// One communication step from `t` of length `h`: `increments_per_step` solver
    /// increments ramping the inputs from their previous values to the current ones.
    /// A failure leaves the state at `t` and returns `Fault::Discard`.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        self.expect(&[Mode::StepComplete, Mode::StepFailed], "fmi2DoStep")?;
        if !(h >= 0.0) || !h.is_finite() || !t.is_finite() {
            return error(format!("communication step t = {t}, h = {h} must be finite with h >= 0"));
        }
        if (t - self.time).abs() > 1e-9 * (1.0 + self.time.abs()) {
            return error(format!("fmi2DoStep at t = {t}, the FMU is at t = {} (no rollback without fmi2SetFMUstate)", self.time));
        }
        let solver = self.solver.as_mut().expect("solver exists after initialization");
        let saved = solver.state().clone();
        let n = self.params.increments as usize;
        let (mut dissipation, mut iterations) = (0.0, 0);
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let at: Vec<f64> = self.previous_inputs.iter().zip(&self.inputs).map(|(a, b)| a + (b - a) * s).collect();
            let foundation = Foundation { d_n: at[0], d_t: at[1], d_o: at[2] };
            match solver.step(h / n as f64, Load::Patterns(&at[3..]), foundation) {
                Ok(r) => {
                    dissipation += r.dissipation;
                    iterations += r.newton.iterations;
                }
                Err(e) => {
                    solver.set_state(saved).expect("restoring the state it had");
                    self.mode = Mode::StepFailed;
                    return Err(Fault::Discard(format!("step from t = {t} by {h} failed at increment {k} of {n}: {e}; the FMU stays at t = {t}")));
                }
            }
        }
        self.previous_inputs = self.inputs.clone();
        self.time = t + h;
        self.last_successful_time = self.time;
        self.last_dissipation = dissipation;
        self.last_iterations = iterations as i32;
        self.mode = Mode::StepComplete;
        Ok(())
    }

    pub fn snapshot(&self) -> Snapshot {
        Snapshot {
            mode: self.mode,
            time: self.time,
            params: self.params.clone(),
            inputs: self.inputs.clone(),
            previous_inputs: self.previous_inputs.clone(),
            state: self.solver.as_ref().map(|s| s.state().clone()),
            last_dissipation: self.last_dissipation,
            last_iterations: self.last_iterations,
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
                let solver = self.solver.as_mut().unwrap();
                solver.set_tribology(Tribology { mu: s.params.mu, wear: s.params.wear }).map_err(|e| Fault::Error(e.to_string()))?;
                if s.params.tolerance > 0.0 {
                    solver.options.newton.tolerance = Tolerance::Relative(s.params.tolerance);
                }
                solver.set_state(state.clone()).map_err(|e| Fault::Error(e.to_string()))?;
            }
            (None, _) => {
                self.solver = None;
                self.initial = None;
            }
        }
        self.mode = s.mode;
        self.time = s.time;
        self.last_successful_time = s.time;
        self.params = s.params.clone();
        self.inputs = s.inputs.clone();
        self.previous_inputs = s.previous_inputs.clone();
        self.last_dissipation = s.last_dissipation;
        self.last_iterations = s.last_iterations;
        Ok(())
    }
}

impl Params {
    /// The start values of the modelDescription: the packaged scene's mu and k.
    fn start(packaged: &Scene, vars: &[Var]) -> Params {
        let tolerance = vars
            .iter()
            .find(|v| v.role == Role::Tolerance)
            .and_then(|v| match v.start {
                Some(variables::Start::Real(x)) => Some(x),
                _ => None,
            })
            .unwrap_or(0.0);
        Params { scene: "scene.toml".into(), mu: packaged.tribology.mu, wear: packaged.tribology.wear, increments: 1, tolerance }
    }
}

const MAGIC: &[u8; 8] = b"FRTFMU01";
/// Serialized mode numbers.
const MODES: [Mode; 5] = [Mode::Instantiated, Mode::Initialization, Mode::StepComplete, Mode::StepFailed, Mode::Terminated];

impl Snapshot {
    /// Little-endian bytes: header, parameters, inputs, then the solver state's own image.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        let mut put = |x: f64| out.extend_from_slice(&x.to_le_bytes());
        let mode = MODES.iter().position(|m| *m == self.mode).unwrap();
        put(mode as f64);
        put(self.time);
        put(self.params.mu);
        put(self.params.wear);
        put(self.params.increments as f64);
        put(self.params.tolerance);
        put(self.last_dissipation);
        put(self.last_iterations as f64);
        put(self.inputs.len() as f64);
        self.inputs.iter().chain(&self.previous_inputs).for_each(|x| put(*x));
        let scene = self.params.scene.as_bytes();
        put(scene.len() as f64);
        out.extend_from_slice(scene);
        if let Some(s) = &self.state {
            out.extend_from_slice(&s.to_bytes());
        }
        out
    }

    /// Reads `to_bytes`; the solver state needs the instance's surface size to decode.
    pub fn from_bytes(bytes: &[u8], inst: &Instance) -> Result<Snapshot> {
        let bad = || Fault::Error("serialized FMU state is truncated or not from this FMU".into());
        if bytes.len() < 8 || &bytes[..8] != MAGIC {
            return Err(bad());
        }
        let mut at = 8;
        let mut get = || -> Result<f64> {
            let b = bytes.get(at..at + 8).ok_or_else(bad)?;
            at += 8;
            Ok(f64::from_le_bytes(b.try_into().unwrap()))
        };
        let mode = MODES.get(get()? as usize).copied().ok_or_else(bad)?;
        let (time, mu, wear, increments, tolerance, last_dissipation, last_iterations) = (get()?, get()?, get()?, get()? as i32, get()?, get()?, get()? as i32);
        let n = get()? as usize;
        if n != inst.inputs.len() {
            return Err(bad());
        }
        let inputs = (0..n).map(|_| get()).collect::<Result<Vec<_>>>()?;
        let previous_inputs = (0..n).map(|_| get()).collect::<Result<Vec<_>>>()?;
        let len = get()? as usize;
        let scene = String::from_utf8(bytes.get(at..at + len).ok_or_else(bad)?.to_vec()).map_err(|_| bad())?;
        let rest = &bytes[at + len..];
        let state = if rest.is_empty() {
            None
        } else {
            let n_rigid = inst.packaged.model.body.rigid_modes();
            Some(State::from_bytes(rest, inst.packaged.model.surface.len(), n_rigid).map_err(|e| Fault::Error(format!("serialized FMU state: {e}")))?)
        };
        Ok(Snapshot { mode, time, params: Params { scene, mu, wear, increments, tolerance }, inputs, previous_inputs, state, last_dissipation, last_iterations })
    }
}
