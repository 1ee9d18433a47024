//! The FMI 3.0 interface: all 75 functions, marshalling only. Co-simulation is
//! supported (without event mode); Model Exchange and Scheduled Execution refuse to
//! instantiate, and the functions of those interfaces, clocks and the types this FMU
//! has no variables of return fmi3Error with a message. A value reference is a
//! variable's place in the table; an array (the per-node fields) takes as many values
//! as it has elements.
//!
//! Inputs between communication points come through the intermediate update: when the
//! master gives the callback and lists inputs in `requiredIntermediateVariables`, the
//! FMU calls it at the end time of each solver increment with
//! `intermediateVariableSetRequested`, and the inputs the master sets there are that
//! increment's; the others ramp from their previous values to those set before
//! fmi3DoStep (a zero-order hold over the step, as FMI 2.0 without derivatives).
//! Outputs listed there can be read after each increment (those summed over a step,
//! `*_step`, over the step so far), when the FMU calls back with
//! `intermediateVariableGetAllowed` and `intermediateStepFinished`; with
//! `earlyReturnAllowed` at instantiation that call also offers `canReturnEarly`, and a
//! master that requests it ends the step at the first increment's end at or after its
//! `earlyReturnTime` (`earlyReturn` and `lastSuccessfulTime` say where).
use crate::instance::{Call, Fault, Instance, Result};
use crate::variables::{type_name, Causality, Fmi};
use crate::{
    instantiate, slice, slice_mut, states, text, with, Component, Status, ERROR, FATAL, OK,
};
use std::ffi::{c_char, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

pub type Logger = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);
pub type IntermediateUpdate =
    unsafe extern "C" fn(*mut c_void, f64, bool, bool, bool, bool, *mut bool, *mut f64);

/// The intermediate update of one instance: the master's callback, the inputs it may
/// set (`(value reference, place in the inputs)`), the outputs it may get, whether it
/// may return early, and what it set or may read in the running call.
#[derive(Default)]
pub struct Intermediate {
    callback: Option<IntermediateUpdate>,
    slots: Vec<(u32, usize)>,
    outputs: Vec<u32>,
    early_allowed: bool,
    /// Some while the callback runs with inputs requested: the inputs set so far.
    set: Option<Vec<(usize, f64)>>,
    /// Some while the callback runs after an increment: the outputs' type names and
    /// values there.
    got: Option<Vec<(u32, &'static str, Vec<f64>)>>,
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: *mut c_void,
    on: bool,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with(c, "fmi3SetDebugLogging", Call::SetDebugLogging, |comp, _| {
        comp.logging.set(on);
        Ok(())
    })
}

/// Returns NULL (after logging why) on failure.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    name: *const c_char,
    token: *const c_char,
    resources: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    early_return_allowed: bool,
    required: *const u32,
    n_required: usize,
    env: *mut c_void,
    logger: Option<Logger>,
    intermediate_update: Option<IntermediateUpdate>,
) -> *mut c_void {
    let name = text(name).unwrap_or_else(|| "fretting".into());
    instantiate(
        name.clone(),
        logger.map(crate::Logger::V3),
        env,
        logging_on,
        "fmi3InstantiateCoSimulation",
        || {
            if event_mode_used {
                return Err(
                    "eventModeUsed: this FMU has no event mode (hasEventMode is false)".into()
                );
            }
            let token = text(token).ok_or("instantiationToken is NULL")?;
            let dir = PathBuf::from(text(resources).ok_or("resourcePath is NULL")?);
            let inst = Instance::new(&name, &token, dir).map_err(Fault::message)?;
            let inputs = inst.input_slots();
            let required = slice(required, n_required, "requiredIntermediateVariables")
                .map_err(Fault::message)?;
            let (mut slots, mut outputs) = (vec![], vec![]);
            for &vr in required {
                match inputs.iter().find(|(var, _)| *var == vr as usize) {
                    Some(&(_, k)) => slots.push((vr, k)),
                    None if inst.vars.get(vr as usize).is_some_and(|v| v.causality == Causality::Output) => outputs.push(vr),
                    None => return Err(format!("requiredIntermediateVariables: value reference {vr} is neither an input nor an output (inputs are set and outputs read in the intermediate update)")),
                }
            }
            let early_allowed = early_return_allowed;
            let callback = intermediate_update;
            Ok((
                inst,
                Intermediate { callback, slots, outputs, early_allowed, set: None, got: None },
            ))
        },
    )
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _name: *const c_char,
    _token: *const c_char,
    _resources: *const c_char,
    _visible: bool,
    _logging: bool,
    env: *mut c_void,
    logger: Option<Logger>,
) -> *mut c_void {
    refuse_instantiation(env, logger, "Model Exchange")
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _name: *const c_char,
    _token: *const c_char,
    _resources: *const c_char,
    _visible: bool,
    _logging: bool,
    env: *mut c_void,
    logger: Option<Logger>,
    _clock_update: *const c_void,
    _lock: *const c_void,
    _unlock: *const c_void,
) -> *mut c_void {
    refuse_instantiation(env, logger, "Scheduled Execution")
}

unsafe fn refuse_instantiation(
    env: *mut c_void,
    logger: Option<Logger>,
    kind: &str,
) -> *mut c_void {
    if let Some(log) = logger {
        let m = std::ffi::CString::new(format!("this FMU supports Co-Simulation only, not {kind}"))
            .unwrap_or_default();
        log(env, ERROR, c"logStatusError".as_ptr(), m.as_ptr());
    }
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(c: *mut c_void) {
    crate::free(c)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: *mut c_void,
    _tol_defined: bool,
    _tol: f64,
    start: f64,
    stop_defined: bool,
    stop: f64,
) -> Status {
    with(c, "fmi3EnterInitializationMode", Call::EnterInitializationMode, |_, i| {
        i.setup_experiment(start, stop_defined.then_some(stop))?;
        i.enter_initialization()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: *mut c_void) -> Status {
    with(c, "fmi3ExitInitializationMode", Call::ExitInitializationMode, |_, i| {
        i.exit_initialization()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(c: *mut c_void) -> Status {
    with(c, "fmi3Terminate", Call::Terminate, |_, i| i.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(c: *mut c_void) -> Status {
    with(c, "fmi3Reset", Call::Reset, |_, i| {
        i.reset();
        Ok(())
    })
}

/// The variables of `vrs` of `kind`, checked to hold `n_values` values in all.
fn variables(i: &Instance, vrs: &[u32], kind: &str, n_values: usize) -> Result<Vec<usize>> {
    let mut total = 0;
    for &vr in vrs {
        let v = i.variable(vr)?;
        if type_name(v, Fmi::V3) != kind {
            return Err(Fault::Error(format!(
                "{} (value reference {vr}) is of type {}, not {kind}",
                v.name,
                type_name(v, Fmi::V3)
            )));
        }
        total += v.n_values();
    }
    if total != n_values {
        return Err(Fault::Error(format!(
            "nValues = {n_values}, the {} value references hold {total} values",
            vrs.len()
        )));
    }
    Ok(vrs.iter().map(|&vr| vr as usize).collect())
}

/// The `(variable, element)` of every value of the Float64 variables `vrs`, checked
/// to hold `n_values` values in all (`what` names the array in errors).
fn elements(i: &Instance, vrs: &[u32], n_values: usize, what: &str) -> Result<Vec<(usize, usize)>> {
    let vars = variables(i, vrs, "Float64", n_values)
        .map_err(|e| Fault::Error(format!("{what}: {}", e.message())))?;
    Ok(vars.into_iter().flat_map(|v| (0..i.vars[v].n_values()).map(move |e| (v, e))).collect())
}

/// The derivative of the outputs `unknowns` along `seed` of the inputs `knowns`: that
/// of the last communication step's map (`Instance::directional_derivative`).
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    c: *mut c_void,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> Status {
    with(c, "fmi3GetDirectionalDerivative", Call::GetDirectionalDerivative, |_, i| {
        let u = elements(i, slice(unknowns, n_unknowns, "unknowns")?, n_sensitivity, "unknowns")?;
        let k = elements(i, slice(knowns, n_knowns, "knowns")?, n_seed, "knowns")?;
        let d = i.directional_derivative(&u, &k, slice(seed, n_seed, "seed")?)?;
        slice_mut(sensitivity, n_sensitivity, "sensitivity")?.copy_from_slice(&d);
        Ok(())
    })
}

/// fmi3DependencyKind's `fmi3Dependent`.
const DEPENDENT: i32 = 5;

/// How many variables `dependent` depends on (`variables::input_dependencies`, as
/// `ModelStructure` declares).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    c: *mut c_void,
    dependent: u32,
    n: *mut usize,
) -> Status {
    with(c, "fmi3GetNumberOfVariableDependencies", Call::Dependencies, |_, i| {
        i.variable(dependent)?;
        *slice_mut(n, 1, "nDependencies")?.first_mut().unwrap() =
            crate::variables::input_dependencies(&i.vars, dependent as usize).len();
        Ok(())
    })
}

/// The variables `dependent` depends on, all of it on each whole (element index 0) and
/// `fmi3Dependent`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    c: *mut c_void,
    dependent: u32,
    elements_of_dependent: *mut usize,
    independents: *mut u32,
    elements_of_independents: *mut usize,
    kinds: *mut i32,
    n: usize,
) -> Status {
    with(c, "fmi3GetVariableDependencies", Call::Dependencies, |_, i| {
        i.variable(dependent)?;
        let deps = crate::variables::input_dependencies(&i.vars, dependent as usize);
        if n != deps.len() {
            let m = deps.len();
            return Err(Fault::Error(format!(
                "nDependencies = {n}, the variable has {m} (fmi3GetNumberOfVariableDependencies)"
            )));
        }
        slice_mut(elements_of_dependent, n, "elementIndicesOfDependent")?.fill(0);
        slice_mut(elements_of_independents, n, "elementIndicesOfIndependents")?.fill(0);
        slice_mut(kinds, n, "dependencyKinds")?.fill(DEPENDENT);
        for (o, v) in slice_mut(independents, n, "independents")?.iter_mut().zip(deps) {
            *o = v as u32;
        }
        Ok(())
    })
}

macro_rules! getter {
    ($name:ident, $t:ty, $kind:expr, $method:ident, $convert:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: *mut c_void,
            vr: *const u32,
            nvr: usize,
            values: *mut $t,
            n_values: usize,
        ) -> Status {
            // Inside the intermediate update: the values of its increment.
            if let Some(status) = get_intermediate(c, vr, nvr, values, n_values, $kind, $convert) {
                return status;
            }
            with(c, stringify!($name), Call::Get, |_, i| {
                let vars = variables(i, slice(vr, nvr, "valueReferences")?, $kind, n_values)?;
                let out = slice_mut(values, n_values, "values")?;
                let mut o = 0;
                for var in vars {
                    for e in 0..i.vars[var].n_values() {
                        out[o] = i.$method(var, e)?.into();
                        o += 1;
                    }
                }
                Ok(())
            })
        }
    };
}
getter!(fmi3GetFloat64, f64, "Float64", get_real, |x| x);

/// A getter inside the intermediate update after an increment: the outputs listed at
/// instantiation, at that increment's end; None when no such call runs.
unsafe fn get_intermediate<T: Copy>(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut T,
    n_values: usize,
    kind: &str,
    convert: fn(f64) -> T,
) -> Option<Status> {
    in_intermediate_update(c, "fmi3Get (intermediate update)", |im| {
        let got = im.got.as_ref()?;
        let run = || -> Result<()> {
            let mut found = Vec::with_capacity(n_values);
            for &r in slice(vr, nvr, "valueReferences")? {
                let (_, name, v) = got.iter().find(|(s, ..)| *s == r).ok_or_else(|| {
                    Fault::Error(format!(
                        "value reference {r} is not among the requiredIntermediateVariables"
                    ))
                })?;
                if *name != kind {
                    return Err(Fault::Error(format!(
                        "value reference {r} is of type {name}, not {kind}"
                    )));
                }
                found.extend(v.iter().map(|&x| convert(x)));
            }
            if found.len() != n_values {
                return Err(Fault::Error(format!(
                    "nValues = {n_values}, the variables have {} values",
                    found.len()
                )));
            }
            slice_mut(values, n_values, "values")?.copy_from_slice(&found);
            Ok(())
        };
        Some(run())
    })
}

/// A get or set while the master's intermediate update runs: `f` sees the instance's
/// intermediate update and returns None when the call is not one of that update's (the
/// caller then takes its ordinary path), else its result, reported as `what` on failure.
unsafe fn in_intermediate_update(
    c: *mut c_void,
    what: &str,
    f: impl FnOnce(&mut Intermediate) -> Option<Result<()>>,
) -> Option<Status> {
    if c.is_null() {
        return Some(ERROR);
    }
    let comp = &*(c as *const Component);
    let r = catch_unwind(AssertUnwindSafe(|| {
        let mut im = comp.intermediate.try_borrow_mut().ok()?;
        f(&mut im)
    }));
    match r {
        Ok(None) => None,
        Ok(Some(Ok(()))) => Some(OK),
        Ok(Some(Err(f))) => Some(comp.report(what, f)),
        Err(_) => Some(FATAL),
    }
}
getter!(fmi3GetInt32, i32, "Int32", get_integer, |x| x as i32);
// Enumerations are read and written as Int64 (FMI 3.0, 2.4.7.5).
getter!(fmi3GetInt64, i64, "Enumeration", get_integer, |x| x as i64);

/// Sets scalar variables one value each through `set`.
unsafe fn set_scalars<T: Copy>(
    i: &mut Instance,
    vr: *const u32,
    nvr: usize,
    values: *const T,
    n_values: usize,
    kind: &str,
    set: impl Fn(&mut Instance, usize, T) -> Result<()>,
) -> Result<()> {
    let vars = variables(i, slice(vr, nvr, "valueReferences")?, kind, n_values)?;
    let vals = slice(values, n_values, "values")?;
    for (var, v) in vars.into_iter().zip(vals) {
        set(i, var, *v)?;
    }
    Ok(())
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> Status {
    if let Some(status) = set_intermediate(c, vr, nvr, values, n_values) {
        return status;
    }
    with(c, "fmi3SetFloat64", Call::Set, |_, i| {
        set_scalars(i, vr, nvr, values, n_values, "Float64", |i, var, v| i.set_real(var, v))
    })
}

/// fmi3SetFloat64 inside the intermediate update: the inputs listed at instantiation,
/// finite values, one each; None when no intermediate update is running.
unsafe fn set_intermediate(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
    n_values: usize,
) -> Option<Status> {
    in_intermediate_update(c, "fmi3SetFloat64 (intermediate update)", |im| {
        let Intermediate { slots, set, .. } = im;
        let set = set.as_mut()?;
        let mut run = || -> Result<()> {
            if nvr != n_values {
                return Err(Fault::Error(format!("nValues = {n_values} for {nvr} scalar inputs")));
            }
            for (&r, &v) in
                slice(vr, nvr, "valueReferences")?.iter().zip(slice(values, n_values, "values")?)
            {
                let &(_, k) = slots.iter().find(|(s, _)| *s == r).ok_or_else(|| {
                    Fault::Error(format!(
                        "value reference {r} is not among the requiredIntermediateVariables"
                    ))
                })?;
                if !v.is_finite() {
                    return Err(Fault::Error(format!("value reference {r} = {v} is not finite")));
                }
                set.push((k, v));
            }
            Ok(())
        };
        Some(run())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt32(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const i32,
    n_values: usize,
) -> Status {
    with(c, "fmi3SetInt32", Call::Set, |_, i| {
        set_scalars(i, vr, nvr, values, n_values, "Int32", |i, var, v| i.set_integer(var, v))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetInt64(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const i64,
    n_values: usize,
) -> Status {
    with(c, "fmi3SetInt64", Call::Set, |_, i| {
        set_scalars(i, vr, nvr, values, n_values, "Enumeration", |i, var, v| {
            let item = i32::try_from(v).map_err(|_| {
                Fault::Error(format!(
                    "{} = {v} is not an item of its enumeration",
                    i.vars[var].name
                ))
            })?;
            i.set_integer(var, item)
        })
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetString(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *mut *const c_char,
    n_values: usize,
) -> Status {
    with(c, "fmi3GetString", Call::Get, |comp, i| {
        let vars = variables(i, slice(vr, nvr, "valueReferences")?, "String", n_values)?;
        let out = slice_mut(values, n_values, "values")?;
        let strings = vars.into_iter().map(|var| i.get_string(var)).collect::<Result<Vec<_>>>()?;
        crate::hand_out(comp, strings, out);
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetString(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    values: *const *const c_char,
    n_values: usize,
) -> Status {
    with(c, "fmi3SetString", Call::SetString, |_, i| {
        set_scalars(i, vr, nvr, values, n_values, "String", |i, var, p| {
            let s = text(p).ok_or_else(|| {
                Fault::Error(format!("value for {} is NULL or not UTF-8", i.vars[var].name))
            })?;
            i.set_string(var, &s)
        })
    })
}

/// Getters and setters of the types this FMU has no variables of: no value
/// reference is valid (an empty call succeeds).
macro_rules! no_variables {
    ($($name:ident($call:expr, $ptr:ty $(, $extra:ty)?)),* $(,)?) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: *mut c_void, vr: *const u32, nvr: usize, _values: $ptr $(, _: $extra)?) -> Status {
            with(c, stringify!($name), $call, |_, _| {
                let vr = slice(vr, nvr, "valueReferences")?;
                match vr.first() {
                    None => Ok(()),
                    Some(r) => Err(Fault::Error(format!("this FMU has no variables of this type (value reference {r})"))),
                }
            })
        }
    )*};
}
no_variables!(
    fmi3GetFloat32(Call::Get, *mut f32, usize),
    fmi3GetInt8(Call::Get, *mut i8, usize),
    fmi3GetUInt8(Call::Get, *mut u8, usize),
    fmi3GetInt16(Call::Get, *mut i16, usize),
    fmi3GetUInt16(Call::Get, *mut u16, usize),
    fmi3GetUInt32(Call::Get, *mut u32, usize),
    fmi3GetUInt64(Call::Get, *mut u64, usize),
    fmi3GetBoolean(Call::Get, *mut bool, usize),
    fmi3SetFloat32(Call::Set, *const f32, usize),
    fmi3SetInt8(Call::Set, *const i8, usize),
    fmi3SetUInt8(Call::Set, *const u8, usize),
    fmi3SetInt16(Call::Set, *const i16, usize),
    fmi3SetUInt16(Call::Set, *const u16, usize),
    fmi3SetUInt32(Call::Set, *const u32, usize),
    fmi3SetUInt64(Call::Set, *const u64, usize),
    fmi3SetBoolean(Call::Set, *const bool, usize),
    fmi3GetClock(Call::Get, *mut bool),
    fmi3SetClock(Call::Set, *const bool),
);

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    _sizes: *mut usize,
    _values: *mut *const u8,
    _n: usize,
) -> Status {
    with(c, "fmi3GetBinary", Call::Get, |_, _| no_binaries(vr, nvr))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    c: *mut c_void,
    vr: *const u32,
    nvr: usize,
    _sizes: *const usize,
    _values: *const *const u8,
    _n: usize,
) -> Status {
    with(c, "fmi3SetBinary", Call::Set, |_, _| no_binaries(vr, nvr))
}

unsafe fn no_binaries(vr: *const u32, nvr: usize) -> Result<()> {
    match slice(vr, nvr, "valueReferences")?.first() {
        None => Ok(()),
        Some(r) => {
            Err(Fault::Error(format!("this FMU has no Binary variables (value reference {r})")))
        }
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(c: *mut c_void, state: *mut *mut c_void) -> Status {
    states::get(c, "fmi3GetFMUState", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(c: *mut c_void, state: *mut c_void) -> Status {
    states::set(c, "fmi3SetFMUState", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(c: *mut c_void, state: *mut *mut c_void) -> Status {
    states::free(c, "fmi3FreeFMUState", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Status {
    states::size(c, "fmi3SerializedFMUStateSize", state, size)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: *mut c_void,
    state: *mut c_void,
    buf: *mut u8,
    size: usize,
) -> Status {
    states::serialize(c, "fmi3SerializeFMUState", state, buf, size)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: *mut c_void,
    buf: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Status {
    states::deserialize(c, "fmi3DeserializeFMUState", buf, size, state)
}

/// The master's callback asked at each increment of a step (`instance::Intermediate`).
struct Update<'a> {
    comp: &'a Component,
    callback: IntermediateUpdate,
    /// The time at or after which the master asked the step to end.
    early_at: Option<f64>,
}

impl Update<'_> {
    /// Calls back with no borrow held (the master calls fmi3SetFloat64/fmi3GetFloat64),
    /// returning the early return the master asked for, if any.
    fn call(&self, time: f64, set: bool, finished: bool, early_ok: bool) -> Option<f64> {
        let (mut requested, mut at) = (false, time);
        // SAFETY: the master's callback, called as FMI 3.0 specifies.
        unsafe {
            (self.callback)(
                self.comp.env,
                time,
                set,
                finished,
                finished,
                early_ok,
                &mut requested,
                &mut at,
            )
        };
        (early_ok && requested).then_some(if at.is_finite() { at } else { time })
    }
}

impl crate::instance::Intermediate for Update<'_> {
    fn inputs(&mut self, time: f64) -> Result<Vec<(usize, f64)>> {
        if self.comp.intermediate.borrow().slots.is_empty() {
            return Ok(vec![]);
        }
        self.comp.intermediate.borrow_mut().set = Some(vec![]);
        self.call(time, true, false, false);
        Ok(self.comp.intermediate.borrow_mut().set.take().unwrap_or_default())
    }

    fn solved(&mut self, time: f64, instance: &Instance) -> bool {
        let (outputs, early_ok) = {
            let im = self.comp.intermediate.borrow();
            (im.outputs.clone(), im.early_allowed)
        };
        if !outputs.is_empty() || early_ok {
            let got = outputs
                .iter()
                .map(|&vr| {
                    let v = &instance.vars[vr as usize];
                    (vr, type_name(v, Fmi::V3), instance.values(vr as usize).unwrap_or_default())
                })
                .collect();
            self.comp.intermediate.borrow_mut().got = Some(got);
            let asked = self.call(time, false, true, early_ok);
            self.comp.intermediate.borrow_mut().got = None;
            if let Some(at) = asked {
                self.early_at = Some(self.early_at.map_or(at, |e| e.min(at)));
            }
        }
        self.early_at.is_some_and(|at| time >= at - 1e-12 * (1.0 + at.abs()))
    }
}

/// One communication step; the inputs of its increments come from the intermediate
/// update when the master gave one, which may also read outputs after each increment
/// and end the step early (see the module's doc). A step that fails although cut
/// returns fmi3Discard with `terminateSimulation` set; the state stays at `t`.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    c: *mut c_void,
    t: f64,
    h: f64,
    _no_prior: bool,
    event: *mut bool,
    terminate: *mut bool,
    early: *mut bool,
    last: *mut f64,
) -> Status {
    with(c, "fmi3DoStep", Call::DoStep, |comp, i| {
        if event.is_null() || terminate.is_null() || early.is_null() || last.is_null() {
            return Err(Fault::Error("eventHandlingNeeded, terminateSimulation, earlyReturn and lastSuccessfulTime must not be NULL".into()));
        }
        let callback = comp.intermediate.borrow().callback;
        let r = match callback {
            Some(callback) => i.do_step(t, h, Some(&mut Update { comp, callback, early_at: None })),
            None => i.do_step(t, h, None),
        };
        *event = false;
        *early = r.as_ref().is_ok_and(|&end| end < t + h);
        *terminate = i.wants_termination();
        *last = i.last_successful_time;
        r?;
        crate::warn_edge(comp, i, "fmi3DoStep");
        Ok(())
    })
}

/// Functions of the interfaces and features this FMU does not provide.
macro_rules! unsupported {
    ($($name:ident($($arg:ty),*) => $why:expr),* $(,)?) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: *mut c_void $(, _: $arg)*) -> Status {
            with(c, stringify!($name), Call::Unsupported, |_, _| Err(Fault::Error($why.into())))
        }
    )*};
}
const CS_ONLY: &str = "this FMU is Co-Simulation only (no Model Exchange)";
const NO_EVENTS: &str = "this FMU has no event mode and no clocks (hasEventMode is false)";
unsupported!(
    fmi3EnterEventMode() => NO_EVENTS,
    fmi3EnterStepMode() => NO_EVENTS,
    fmi3UpdateDiscreteStates(*mut bool, *mut bool, *mut bool, *mut bool, *mut bool, *mut f64) => NO_EVENTS,
    fmi3EvaluateDiscreteStates() => NO_EVENTS,
    fmi3EnterConfigurationMode() => "this FMU has no structural parameters (no configuration mode)",
    fmi3ExitConfigurationMode() => "this FMU has no structural parameters (no configuration mode)",
    fmi3GetIntervalDecimal(*const u32, usize, *mut f64, *mut i32) => NO_EVENTS,
    fmi3GetIntervalFraction(*const u32, usize, *mut u64, *mut u64, *mut i32) => NO_EVENTS,
    fmi3GetShiftDecimal(*const u32, usize, *mut f64) => NO_EVENTS,
    fmi3GetShiftFraction(*const u32, usize, *mut u64, *mut u64) => NO_EVENTS,
    fmi3SetIntervalDecimal(*const u32, usize, *const f64) => NO_EVENTS,
    fmi3SetIntervalFraction(*const u32, usize, *const u64, *const u64) => NO_EVENTS,
    fmi3SetShiftDecimal(*const u32, usize, *const f64) => NO_EVENTS,
    fmi3SetShiftFraction(*const u32, usize, *const u64, *const u64) => NO_EVENTS,
    fmi3GetAdjointDerivative(*const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize) => "adjoint derivatives are not provided (providesAdjointDerivatives is false)",
    fmi3GetOutputDerivatives(*const u32, usize, *const i32, *mut f64, usize) => "output derivatives are not provided (maxOutputDerivativeOrder is 0)",
    fmi3EnterContinuousTimeMode() => CS_ONLY,
    fmi3CompletedIntegratorStep(bool, *mut bool, *mut bool) => CS_ONLY,
    fmi3SetTime(f64) => CS_ONLY,
    fmi3SetContinuousStates(*const f64, usize) => CS_ONLY,
    fmi3GetContinuousStateDerivatives(*mut f64, usize) => CS_ONLY,
    fmi3GetEventIndicators(*mut f64, usize) => CS_ONLY,
    fmi3GetContinuousStates(*mut f64, usize) => CS_ONLY,
    fmi3GetNominalsOfContinuousStates(*mut f64, usize) => CS_ONLY,
    fmi3GetNumberOfEventIndicators(*mut usize) => CS_ONLY,
    fmi3GetNumberOfContinuousStates(*mut usize) => CS_ONLY,
    fmi3ActivateModelPartition(u32, f64) => "this FMU is Co-Simulation only (no Scheduled Execution)",
);
