//! The FMI 2.0 co-simulation interface: 34 functions, marshalling only. Value
//! references are FMI 2.0 scalars (`Instance::scalar`): the per-node arrays element
//! by element.
use crate::instance::{Call, Fault, Instance, Mode};
use crate::{instantiate, slice, slice_mut, states, text, uri_to_path, with, Status, DISCARD, OK};
use std::ffi::{c_char, c_void};

pub type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Callbacks {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    pub component_environment: *mut c_void,
}

#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    on: i32,
    _n: usize,
    _categories: *const *const c_char,
) -> Status {
    with(c, "fmi2SetDebugLogging", Call::SetDebugLogging, |comp, _| {
        comp.logging.set(on != 0);
        Ok(())
    })
}

/// Returns NULL (after logging why, when a logger was given) on failure.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    name: *const c_char,
    fmu_type: i32,
    guid: *const c_char,
    resources: *const c_char,
    functions: *const Callbacks,
    _visible: i32,
    logging_on: i32,
) -> *mut c_void {
    let (logger, env) = if functions.is_null() {
        (None, std::ptr::null_mut())
    } else {
        ((*functions).logger.map(crate::Logger::V2), (*functions).component_environment)
    };
    let name = text(name).unwrap_or_else(|| "fretting".into());
    instantiate(name.clone(), logger, env, logging_on != 0, "fmi2Instantiate", || {
        if fmu_type != 1 {
            return Err(format!("fmuType {fmu_type}: this FMU supports co-simulation (1) only"));
        }
        let guid = text(guid).ok_or("fmuGUID is NULL")?;
        let uri = text(resources).ok_or("fmuResourceLocation is NULL")?;
        let dir = uri_to_path(&uri)
            .ok_or_else(|| format!("fmuResourceLocation {uri} is not a file: URI"))?;
        Ok((Instance::new(&name, &guid, dir).map_err(Fault::message)?, Default::default()))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    crate::free(c)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tol_defined: i32,
    _tol: f64,
    start: f64,
    stop_defined: i32,
    stop: f64,
) -> Status {
    with(c, "fmi2SetupExperiment", Call::SetupExperiment, |_, i| {
        i.setup_experiment(start, (stop_defined != 0).then_some(stop))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Status {
    with(c, "fmi2EnterInitializationMode", Call::EnterInitializationMode, |_, i| {
        i.enter_initialization()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Status {
    with(c, "fmi2ExitInitializationMode", Call::ExitInitializationMode, |_, i| {
        i.exit_initialization()
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Status {
    with(c, "fmi2Terminate", Call::Terminate, |_, i| i.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Status {
    with(c, "fmi2Reset", Call::Reset, |_, i| {
        i.reset();
        Ok(())
    })
}

macro_rules! getter {
    ($name:ident, $t:ty, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: *mut c_void,
            vr: *const u32,
            n: usize,
            value: *mut $t,
        ) -> Status {
            with(c, stringify!($name), Call::Get, |_, i| {
                let vr = slice(vr, n, "vr")?;
                let out = slice_mut(value, n, "value")?;
                for (o, r) in out.iter_mut().zip(vr) {
                    let (var, e) = i.scalar(*r)?;
                    *o = i.$method(var, e)?.into();
                }
                Ok(())
            })
        }
    };
}
getter!(fmi2GetReal, f64, get_real);
getter!(fmi2GetInteger, i32, get_integer);

macro_rules! setter {
    ($name:ident, $t:ty, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: *mut c_void,
            vr: *const u32,
            n: usize,
            value: *const $t,
        ) -> Status {
            with(c, stringify!($name), Call::Set, |_, i| {
                let vr = slice(vr, n, "vr")?;
                let vals = slice(value, n, "value")?;
                for (r, v) in vr.iter().zip(vals) {
                    let (var, _) = i.scalar(*r)?;
                    i.$method(var, *v)?;
                }
                Ok(())
            })
        }
    };
}
setter!(fmi2SetReal, f64, set_real);
setter!(fmi2SetInteger, i32, set_integer);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    _value: *mut i32,
) -> Status {
    with(c, "fmi2GetBoolean", Call::Get, |_, _| no_booleans(vr, n))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    _value: *const i32,
) -> Status {
    with(c, "fmi2SetBoolean", Call::Set, |_, _| no_booleans(vr, n))
}

unsafe fn no_booleans(vr: *const u32, n: usize) -> crate::instance::Result<()> {
    if n == 0 || vr.is_null() {
        Ok(())
    } else {
        Err(Fault::Error(format!("this FMU has no Boolean variables (value reference {})", *vr)))
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *mut *const c_char,
) -> Status {
    with(c, "fmi2GetString", Call::Get, |comp, i| {
        let vr = slice(vr, n, "vr")?;
        let out = slice_mut(value, n, "value")?;
        let strings = vr
            .iter()
            .map(|r| i.get_string(i.scalar(*r)?.0))
            .collect::<crate::instance::Result<Vec<_>>>()?;
        crate::hand_out(comp, strings, out);
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    value: *const *const c_char,
) -> Status {
    with(c, "fmi2SetString", Call::SetString, |_, i| {
        let vr = slice(vr, n, "vr")?;
        let vals = slice(value, n, "value")?;
        for (r, v) in vr.iter().zip(vals) {
            let s = text(*v).ok_or_else(|| {
                Fault::Error(format!("value for reference {r} is NULL or not UTF-8"))
            })?;
            i.set_string(i.scalar(*r)?.0, &s)?;
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    states::get(c, "fmi2GetFMUstate", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Status {
    states::set(c, "fmi2SetFMUstate", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Status {
    states::free(c, "fmi2FreeFMUstate", state)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Status {
    states::size(c, "fmi2SerializedFMUstateSize", state, size)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    state: *mut c_void,
    buf: *mut u8,
    size: usize,
) -> Status {
    states::serialize(c, "fmi2SerializeFMUstate", state, buf, size)
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    buf: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Status {
    states::deserialize(c, "fmi2DeSerializeFMUstate", buf, size, state)
}

/// The derivative of the outputs `unknown` along `dv_known` of the inputs `known`:
/// that of the last communication step's map (`Instance::directional_derivative`).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    unknown: *const u32,
    n_unknown: usize,
    known: *const u32,
    n_known: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> Status {
    with(c, "fmi2GetDirectionalDerivative", Call::GetDirectionalDerivative, |_, i| {
        let scalars = |vr: *const u32, n: usize, what: &str, i: &Instance| {
            slice(vr, n, what)?.iter().map(|&r| i.scalar(r)).collect::<Result<Vec<_>, _>>()
        };
        let unknowns = scalars(unknown, n_unknown, "vUnknown_ref", i)?;
        let knowns = scalars(known, n_known, "vKnown_ref", i)?;
        let seed = slice(dv_known, n_known, "dvKnown")?;
        let d = i.directional_derivative(&unknowns, &knowns, seed)?;
        slice_mut(dv_unknown, n_unknown, "dvUnknown")?.copy_from_slice(&d);
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    vr: *const u32,
    n: usize,
    order: *const i32,
    value: *const f64,
) -> Status {
    with(c, "fmi2SetRealInputDerivatives", Call::SetRealInputDerivatives, |_, i| {
        let (vr, order, vals) =
            (slice(vr, n, "vr")?, slice(order, n, "order")?, slice(value, n, "value")?);
        for k in 0..n {
            i.set_input_derivative(i.scalar(vr[k])?.0, order[k], vals[k])?;
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const u32,
    _n: usize,
    _order: *const i32,
    _v: *mut f64,
) -> Status {
    with(c, "fmi2GetRealOutputDerivatives", Call::GetRealOutputDerivatives, |_, _| {
        Err(Fault::Error(
            "output derivatives are not provided (maxOutputDerivativeOrder is 0)".into(),
        ))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_prior: i32) -> Status {
    with(c, "fmi2DoStep", Call::DoStep, |comp, i| {
        i.do_step(t, h, None)?;
        crate::warn_edge(comp, i, "fmi2DoStep");
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Status {
    with(c, "fmi2CancelStep", Call::CancelStep, |_, _| {
        Err(Fault::Error("steps run synchronously; there is nothing to cancel".into()))
    })
}

/// fmi2StatusKind: 0 DoStepStatus, 1 PendingStatus, 2 LastSuccessfulTime, 3 Terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, kind: i32, value: *mut Status) -> Status {
    with(c, "fmi2GetStatus", Call::GetStatus, |_, i| {
        if value.is_null() || kind != 0 {
            return Err(Fault::Error(format!(
                "status kind {kind} is not available as an fmi2Status (only fmi2DoStepStatus)"
            )));
        }
        *value = if i.mode == Mode::StepFailed { DISCARD } else { OK };
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: i32, value: *mut f64) -> Status {
    with(c, "fmi2GetRealStatus", Call::GetStatus, |_, i| {
        if value.is_null() || kind != 2 {
            return Err(Fault::Error(format!(
                "status kind {kind} is not a Real status (only fmi2LastSuccessfulTime)"
            )));
        }
        *value = i.last_successful_time;
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    kind: i32,
    _value: *mut i32,
) -> Status {
    with(c, "fmi2GetIntegerStatus", Call::GetStatus, |_, _| {
        Err(Fault::Error(format!("status kind {kind} is not an Integer status")))
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: *mut c_void,
    kind: i32,
    value: *mut i32,
) -> Status {
    with(c, "fmi2GetBooleanStatus", Call::GetStatus, |_, i| {
        if value.is_null() || kind != 3 {
            return Err(Fault::Error(format!(
                "status kind {kind} is not a Boolean status (only fmi2Terminated)"
            )));
        }
        // A step that failed although cut asks the master to stop (fmpy retries a
        // discarded step forever otherwise); one that rolls back with fmi2SetFMUstate
        // and retries still may.
        *value = i.wants_termination() as i32;
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    kind: i32,
    _value: *mut *const c_char,
) -> Status {
    with(c, "fmi2GetStringStatus", Call::GetStatus, |_, _| {
        Err(Fault::Error(format!(
            "status kind {kind} is not a String status (steps are never pending)"
        )))
    })
}
