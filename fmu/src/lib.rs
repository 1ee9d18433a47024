//! FMI 2.0 co-simulation over the `fretting` library: all 34 functions of the
//! interface, each checking its arguments and the state machine, logging misuse and
//! returning `fmi2Error`; no panic leaves the library (every entry point catches).
//! The variables come from `variables::table` of the packaged scene, like the
//! `modelDescription.xml` that `fmu/build.sh` writes.
pub mod instance;
pub mod variables;

use instance::{Call, Fault, Instance, Mode, Snapshot};
use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

pub type Fmi2Status = i32;
pub const FMI2_OK: Fmi2Status = 0;
pub const FMI2_WARNING: Fmi2Status = 1;
pub const FMI2_DISCARD: Fmi2Status = 2;
pub const FMI2_ERROR: Fmi2Status = 3;
pub const FMI2_FATAL: Fmi2Status = 4;

type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, Fmi2Status, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct Callbacks {
    pub logger: Option<Logger>,
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, Fmi2Status)>,
    pub component_environment: *mut c_void,
}

/// What `fmi2Component` points to.
pub struct Component {
    inst: Option<Instance>,
    name: CString,
    logger: Option<Logger>,
    env: *mut c_void,
    logging: bool,
    /// Storage behind the pointers fmi2GetString returns.
    strings: Vec<CString>,
}

impl Component {
    fn log(&self, status: Fmi2Status, category: &str, msg: &str) {
        if let Some(logger) = self.logger {
            if self.logging || status >= FMI2_DISCARD {
                let cat = CString::new(category).unwrap_or_default();
                let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
                // printf-style logger: our text goes through "%s", never as the format.
                unsafe { logger(self.env, self.name.as_ptr(), status, cat.as_ptr(), c"%s".as_ptr(), m.as_ptr()) };
            }
        }
    }
}

/// Runs `f` on the component once the state machine allows `call` (the one check,
/// `instance::allowed`), mapping faults and panics to a logged FMI status.
unsafe fn with(c: *mut c_void, what: &str, call: Call, f: impl FnOnce(&mut Component) -> instance::Result<()>) -> Fmi2Status {
    if c.is_null() {
        return FMI2_ERROR;
    }
    let comp = &mut *(c as *mut Component);
    let r = catch_unwind(AssertUnwindSafe(|| {
        inst(comp)?.check(call, what)?;
        f(comp)
    }));
    match r {
        Ok(Ok(())) => FMI2_OK,
        Ok(Err(Fault::Discard(m))) => {
            comp.log(FMI2_DISCARD, "logStatusDiscard", &format!("{what}: {m}"));
            FMI2_DISCARD
        }
        Ok(Err(Fault::Error(m))) => {
            comp.log(FMI2_ERROR, "logStatusError", &format!("{what}: {m}"));
            FMI2_ERROR
        }
        Err(_) => {
            comp.log(FMI2_FATAL, "logStatusFatal", &format!("{what}: internal error (panic); please report it"));
            FMI2_FATAL
        }
    }
}

fn inst(c: &mut Component) -> instance::Result<&mut Instance> {
    c.inst.as_mut().ok_or_else(|| Fault::Error("the instance failed to initialise".into()))
}

unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> instance::Result<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(Fault::Error(format!("{what} is NULL")));
    }
    Ok(std::slice::from_raw_parts(p, n))
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> instance::Result<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(Fault::Error(format!("{what} is NULL")));
    }
    Ok(std::slice::from_raw_parts_mut(p, n))
}

/// `file:///a/b%20c` or `file:/a/b` -> `/a/b c`.
fn uri_to_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:"))?;
    let rest = if rest.starts_with('/') { rest.to_string() } else { format!("/{rest}") };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let h = std::str::from_utf8(&bytes[i + 1..i + 3]).ok().and_then(|h| u8::from_str_radix(h, 16).ok())?;
            out.push(h);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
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
pub unsafe extern "C" fn fmi2SetDebugLogging(c: *mut c_void, on: i32, n: usize, _categories: *const *const c_char) -> Fmi2Status {
    with(c, "fmi2SetDebugLogging", Call::SetDebugLogging, |comp| {
        let _ = n;
        comp.logging = on != 0;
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
    let r = catch_unwind(AssertUnwindSafe(|| {
        let (logger, env) = if functions.is_null() { (None, std::ptr::null_mut()) } else { ((*functions).logger, (*functions).component_environment) };
        let cstr = |p: *const c_char| if p.is_null() { None } else { CStr::from_ptr(p).to_str().ok().map(str::to_string) };
        let name_s = cstr(name).unwrap_or_else(|| "fretting".into());
        let mut comp = Box::new(Component { inst: None, name: CString::new(name_s.clone()).unwrap_or_default(), logger, env, logging: logging_on != 0, strings: vec![] });
        let made = (|| {
            if fmu_type != 1 {
                return Err(format!("fmuType {fmu_type}: this FMU supports co-simulation (1) only"));
            }
            let guid = cstr(guid).ok_or("fmuGUID is NULL")?;
            let uri = cstr(resources).ok_or("fmuResourceLocation is NULL")?;
            let dir = uri_to_path(&uri).ok_or_else(|| format!("fmuResourceLocation {uri} is not a file: URI"))?;
            Instance::new(&name_s, &guid, dir).map_err(|f| match f {
                Fault::Error(m) | Fault::Discard(m) => m,
            })
        })();
        match made {
            Ok(i) => {
                comp.inst = Some(i);
                Box::into_raw(comp) as *mut c_void
            }
            Err(m) => {
                comp.log(FMI2_ERROR, "logStatusError", &format!("fmi2Instantiate: {m}"));
                std::ptr::null_mut()
            }
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(c as *mut Component))));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(c: *mut c_void, _tol_defined: i32, _tol: f64, start: f64, stop_defined: i32, stop: f64) -> Fmi2Status {
    with(c, "fmi2SetupExperiment", Call::SetupExperiment, |comp| inst(comp)?.setup_experiment(start, (stop_defined != 0).then_some(stop)))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2EnterInitializationMode", Call::EnterInitializationMode, |comp| inst(comp)?.enter_initialization())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2ExitInitializationMode", Call::ExitInitializationMode, |comp| inst(comp)?.exit_initialization())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2Terminate", Call::Terminate, |comp| inst(comp)?.terminate())
}

#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2Reset", Call::Reset, |comp| {
        inst(comp)?.reset();
        Ok(())
    })
}

macro_rules! getter {
    ($name:ident, $t:ty, $method:ident) => {
        #[no_mangle]
        pub unsafe extern "C" fn $name(c: *mut c_void, vr: *const u32, n: usize, value: *mut $t) -> Fmi2Status {
            with(c, stringify!($name), Call::Get, |comp| {
                let vr = slice(vr, n, "vr")?;
                let out = slice_mut(value, n, "value")?;
                let i = inst(comp)?;
                for (o, r) in out.iter_mut().zip(vr) {
                    *o = i.$method(*r)?.into();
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
        pub unsafe extern "C" fn $name(c: *mut c_void, vr: *const u32, n: usize, value: *const $t) -> Fmi2Status {
            with(c, stringify!($name), Call::Set, |comp| {
                let vr = slice(vr, n, "vr")?;
                let vals = slice(value, n, "value")?;
                let i = inst(comp)?;
                for (r, v) in vr.iter().zip(vals) {
                    i.$method(*r, *v)?;
                }
                Ok(())
            })
        }
    };
}
setter!(fmi2SetReal, f64, set_real);
setter!(fmi2SetInteger, i32, set_integer);

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(c: *mut c_void, vr: *const u32, n: usize, _value: *mut i32) -> Fmi2Status {
    with(c, "fmi2GetBoolean", Call::Get, |_| if n == 0 || vr.is_null() { Ok(()) } else { Err(Fault::Error(format!("this FMU has no Boolean variables (value reference {})", *vr))) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(c: *mut c_void, vr: *const u32, n: usize, _value: *const i32) -> Fmi2Status {
    with(c, "fmi2SetBoolean", Call::Set, |_| if n == 0 || vr.is_null() { Ok(()) } else { Err(Fault::Error(format!("this FMU has no Boolean variables (value reference {})", *vr))) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(c: *mut c_void, vr: *const u32, n: usize, value: *mut *const c_char) -> Fmi2Status {
    with(c, "fmi2GetString", Call::Get, |comp| {
        let vr = slice(vr, n, "vr")?;
        let out = slice_mut(value, n, "value")?;
        let strings = vr.iter().map(|r| inst(comp)?.get_string(*r)).collect::<instance::Result<Vec<_>>>()?;
        comp.strings = strings.into_iter().map(|s| CString::new(s).unwrap_or_default()).collect();
        for (o, s) in out.iter_mut().zip(&comp.strings) {
            *o = s.as_ptr();
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(c: *mut c_void, vr: *const u32, n: usize, value: *const *const c_char) -> Fmi2Status {
    with(c, "fmi2SetString", Call::SetString, |comp| {
        let vr = slice(vr, n, "vr")?;
        let vals = slice(value, n, "value")?;
        for (r, v) in vr.iter().zip(vals) {
            if v.is_null() {
                return Err(Fault::Error(format!("value for reference {r} is NULL")));
            }
            let s = CStr::from_ptr(*v).to_str().map_err(|_| Fault::Error("string is not UTF-8".into()))?;
            inst(comp)?.set_string(*r, s)?;
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    with(c, "fmi2GetFMUstate", Call::FmuState, |comp| {
        if state.is_null() {
            return Err(Fault::Error("FMUstate pointer is NULL".into()));
        }
        let snap = inst(comp)?.snapshot();
        if !(*state).is_null() {
            *((*state) as *mut Snapshot) = snap;
        } else {
            *state = Box::into_raw(Box::new(snap)) as *mut c_void;
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Fmi2Status {
    with(c, "fmi2SetFMUstate", Call::FmuState, |comp| {
        if state.is_null() {
            return Err(Fault::Error("FMUstate is NULL".into()));
        }
        let snap = &*(state as *const Snapshot);
        inst(comp)?.restore(snap)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    with(c, "fmi2FreeFMUstate", Call::FmuState, |_| {
        if !state.is_null() && !(*state).is_null() {
            drop(Box::from_raw(*state as *mut Snapshot));
            *state = std::ptr::null_mut();
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: *mut c_void, state: *mut c_void, size: *mut usize) -> Fmi2Status {
    with(c, "fmi2SerializedFMUstateSize", Call::FmuState, |comp| {
        if state.is_null() || size.is_null() {
            return Err(Fault::Error("FMUstate or size is NULL".into()));
        }
        *size = (*(state as *const Snapshot)).to_bytes(inst(comp)?).len();
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(c: *mut c_void, state: *mut c_void, buf: *mut u8, size: usize) -> Fmi2Status {
    with(c, "fmi2SerializeFMUstate", Call::FmuState, |comp| {
        if state.is_null() {
            return Err(Fault::Error("FMUstate is NULL".into()));
        }
        let bytes = (*(state as *const Snapshot)).to_bytes(inst(comp)?);
        if size < bytes.len() {
            return Err(Fault::Error(format!("buffer of {size} bytes, the state needs {}", bytes.len())));
        }
        slice_mut(buf, bytes.len(), "buffer")?.copy_from_slice(&bytes);
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: *mut c_void, buf: *const u8, size: usize, state: *mut *mut c_void) -> Fmi2Status {
    with(c, "fmi2DeSerializeFMUstate", Call::FmuState, |comp| {
        if state.is_null() {
            return Err(Fault::Error("FMUstate pointer is NULL".into()));
        }
        let bytes = slice(buf, size, "buffer")?;
        let snap = Snapshot::from_bytes(bytes, inst(comp)?)?;
        *state = Box::into_raw(Box::new(snap)) as *mut c_void;
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: *mut c_void, _u: *const u32, _nu: usize, _z: *const u32, _nz: usize, _dv: *const f64, _dz: *mut f64) -> Fmi2Status {
    with(c, "fmi2GetDirectionalDerivative", Call::GetDirectionalDerivative, |_| Err(Fault::Error("directional derivatives are not provided (providesDirectionalDerivative is false)".into())))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: *mut c_void, vr: *const u32, n: usize, order: *const i32, value: *const f64) -> Fmi2Status {
    with(c, "fmi2SetRealInputDerivatives", Call::SetRealInputDerivatives, |comp| {
        let (vr, order, vals) = (slice(vr, n, "vr")?, slice(order, n, "order")?, slice(value, n, "value")?);
        let i = inst(comp)?;
        for k in 0..n {
            i.set_input_derivative(vr[k], order[k], vals[k])?;
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: *mut c_void, _vr: *const u32, _n: usize, _order: *const i32, _v: *mut f64) -> Fmi2Status {
    with(c, "fmi2GetRealOutputDerivatives", Call::GetRealOutputDerivatives, |_| Err(Fault::Error("output derivatives are not provided (maxOutputDerivativeOrder is 0)".into())))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_prior: i32) -> Fmi2Status {
    with(c, "fmi2DoStep", Call::DoStep, |comp| {
        inst(comp)?.do_step(t, h)?;
        let edge = inst(comp)?.edge_contact();
        if edge > 0 {
            comp.log(FMI2_WARNING, "logStatusWarning", &format!("fmi2DoStep to t = {}: {edge} nodes of the contact patch's edge are in contact; the patch may cut the contact off (output edge_contact_nodes)", t + h));
        }
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    with(c, "fmi2CancelStep", Call::CancelStep, |_| Err(Fault::Error("steps run synchronously; there is nothing to cancel".into())))
}

/// fmi2StatusKind: 0 DoStepStatus, 1 PendingStatus, 2 LastSuccessfulTime, 3 Terminated.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, kind: i32, value: *mut Fmi2Status) -> Fmi2Status {
    with(c, "fmi2GetStatus", Call::GetStatus, |comp| {
        if value.is_null() || kind != 0 {
            return Err(Fault::Error(format!("status kind {kind} is not available as an fmi2Status (only fmi2DoStepStatus)")));
        }
        *value = if inst(comp)?.mode == Mode::StepFailed { FMI2_DISCARD } else { FMI2_OK };
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: i32, value: *mut f64) -> Fmi2Status {
    with(c, "fmi2GetRealStatus", Call::GetStatus, |comp| {
        if value.is_null() || kind != 2 {
            return Err(Fault::Error(format!("status kind {kind} is not a Real status (only fmi2LastSuccessfulTime)")));
        }
        *value = inst(comp)?.last_successful_time;
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(c: *mut c_void, kind: i32, _value: *mut i32) -> Fmi2Status {
    with(c, "fmi2GetIntegerStatus", Call::GetStatus, |_| Err(Fault::Error(format!("status kind {kind} is not an Integer status"))))
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, kind: i32, value: *mut i32) -> Fmi2Status {
    with(c, "fmi2GetBooleanStatus", Call::GetStatus, |comp| {
        if value.is_null() || kind != 3 {
            return Err(Fault::Error(format!("status kind {kind} is not a Boolean status (only fmi2Terminated)")));
        }
        // A step that failed although cut asks the master to stop (fmpy retries a
        // discarded step forever otherwise); one that rolls back with fmi2SetFMUstate
        // and retries still may.
        *value = inst(comp)?.wants_termination() as i32;
        Ok(())
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(c: *mut c_void, kind: i32, _value: *mut *const c_char) -> Fmi2Status {
    with(c, "fmi2GetStringStatus", Call::GetStatus, |_| Err(Fault::Error(format!("status kind {kind} is not a String status (steps are never pending)"))))
}

#[cfg(test)]
mod tests {
    use super::uri_to_path;
    use std::path::PathBuf;

    #[test]
    fn resource_uris() {
        assert_eq!(uri_to_path("file:///tmp/a%20b/resources"), Some(PathBuf::from("/tmp/a b/resources")));
        assert_eq!(uri_to_path("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(uri_to_path("http://x"), None);
    }
}
