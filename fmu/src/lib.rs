//! FMI co-simulation over the `fretting` library, in both versions from one binary:
//! `fmi2` (all 34 functions of FMI 2.0) and `fmi3` (all 75 of FMI 3.0, co-simulation;
//! the other interface types refuse). Every entry point checks its arguments and the
//! state machine, logs misuse and returns an error status; no panic leaves the library
//! (every entry point catches). The variables come from `variables::table` of the
//! packaged scene, like the model descriptions that `fmu/build.sh` writes.
// Every `unsafe extern "C"` function of `fmi2` and `fmi3` has the contract the FMI
// standard gives it (pointers valid for the sizes passed, an instance from its
// instantiate function): a `# Safety` section on each would copy the standard.
#![allow(clippy::missing_safety_doc)]
pub mod documentation;
pub mod fmi2;
pub mod fmi3;
pub mod instance;
pub mod variables;

use instance::{Call, Fault, Instance};
use std::cell::{Cell, RefCell};
use std::ffi::{c_char, c_void, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// The status codes, equal in FMI 2.0 and 3.0.
pub type Status = i32;
pub const OK: Status = 0;
pub const WARNING: Status = 1;
pub const DISCARD: Status = 2;
pub const ERROR: Status = 3;
pub const FATAL: Status = 4;

/// The master's logger: FMI 2.0's printf-style one or FMI 3.0's.
#[derive(Clone, Copy)]
pub enum Logger {
    V2(fmi2::Logger),
    V3(fmi3::Logger),
}

/// What an `fmi2Component` / `fmi3Instance` points to. Entry points see it shared
/// (`&Component`): FMI 3.0's intermediate update calls back into the FMU while a step
/// holds the instance, so the instance sits in a `RefCell` and the inputs set during
/// the callback go to `intermediate` instead.
pub struct Component {
    inst: RefCell<Option<Instance>>,
    name: CString,
    logger: Option<Logger>,
    env: *mut c_void,
    logging: Cell<bool>,
    /// Storage behind the pointers fmi2GetString / fmi3GetString return.
    strings: RefCell<Vec<CString>>,
    /// The inputs set in the running intermediate update (FMI 3.0).
    intermediate: RefCell<fmi3::Intermediate>,
}

impl Component {
    fn new(name: String, logger: Option<Logger>, env: *mut c_void, logging: bool) -> Component {
        Component {
            inst: RefCell::new(None),
            name: CString::new(name).unwrap_or_default(),
            logger,
            env,
            logging: Cell::new(logging),
            strings: RefCell::new(vec![]),
            intermediate: RefCell::new(fmi3::Intermediate::default()),
        }
    }

    fn log(&self, status: Status, category: &str, msg: &str) {
        if self.logging.get() || status >= DISCARD {
            let cat = CString::new(category).unwrap_or_default();
            let m = CString::new(msg.replace('\0', " ")).unwrap_or_default();
            match self.logger {
                // printf-style logger: our text goes through "%s", never as the format.
                Some(Logger::V2(logger)) => unsafe {
                    logger(
                        self.env,
                        self.name.as_ptr(),
                        status,
                        cat.as_ptr(),
                        c"%s".as_ptr(),
                        m.as_ptr(),
                    )
                },
                Some(Logger::V3(logger)) => unsafe {
                    logger(self.env, status, cat.as_ptr(), m.as_ptr())
                },
                None => {}
            }
        }
    }

    /// Logs a fault of `what` and returns its status.
    fn report(&self, what: &str, fault: Fault) -> Status {
        match fault {
            Fault::Discard(m) => {
                self.log(DISCARD, "logStatusDiscard", &format!("{what}: {m}"));
                DISCARD
            }
            Fault::Error(m) => {
                self.log(ERROR, "logStatusError", &format!("{what}: {m}"));
                ERROR
            }
        }
    }
}

/// Runs `f` on the instance once the state machine allows `call` (the one check,
/// `instance::allowed`), mapping faults and panics to a logged status.
unsafe fn with(
    c: *mut c_void,
    what: &str,
    call: Call,
    f: impl FnOnce(&Component, &mut Instance) -> instance::Result<()>,
) -> Status {
    if c.is_null() {
        return ERROR;
    }
    let comp = &*(c as *const Component);
    let r = catch_unwind(AssertUnwindSafe(|| {
        let Ok(mut guard) = comp.inst.try_borrow_mut() else {
            return Err(Fault::Error(
                "not allowed during the intermediate update (only setting inputs is)".into(),
            ));
        };
        let inst = guard
            .as_mut()
            .ok_or_else(|| Fault::Error("the instance failed to initialise".into()))?;
        inst.check(call, what)?;
        f(comp, inst)
    }));
    match r {
        Ok(Ok(())) => OK,
        Ok(Err(fault)) => comp.report(what, fault),
        Err(_) => {
            comp.log(
                FATAL,
                "logStatusFatal",
                &format!("{what}: internal error (panic); please report it"),
            );
            FATAL
        }
    }
}

/// Builds a component for `fmi2Instantiate` / `fmi3InstantiateCoSimulation`: NULL
/// (after logging why) when the instance cannot be made.
fn instantiate(
    name: String,
    logger: Option<Logger>,
    env: *mut c_void,
    logging: bool,
    what: &str,
    make: impl FnOnce() -> Result<(Instance, fmi3::Intermediate), String>,
) -> *mut c_void {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let comp = Box::new(Component::new(name, logger, env, logging));
        match make() {
            Ok((i, intermediate)) => {
                *comp.inst.borrow_mut() = Some(i);
                *comp.intermediate.borrow_mut() = intermediate;
                Box::into_raw(comp) as *mut c_void
            }
            Err(m) => {
                comp.log(ERROR, "logStatusError", &format!("{what}: {m}"));
                std::ptr::null_mut()
            }
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// After a step: the contact reaching the patch's edge is logged as a warning (and is
/// the output `edge_contact_nodes`).
fn warn_edge(comp: &Component, inst: &Instance, what: &str) {
    let edge = inst.edge_contact();
    if edge > 0 {
        comp.log(WARNING, "logStatusWarning", &format!("{what} to t = {}: {edge} nodes of the contact patch's edge are in contact; the patch may cut the contact off (output edge_contact_nodes)", inst.time));
    }
}

/// Frees what `instantiate` made.
unsafe fn free(c: *mut c_void) {
    if !c.is_null() {
        let _ = catch_unwind(AssertUnwindSafe(|| drop(Box::from_raw(c as *mut Component))));
    }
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

/// A C string argument, or None when NULL or not UTF-8.
unsafe fn text(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        std::ffi::CStr::from_ptr(p).to_str().ok().map(str::to_string)
    }
}

/// Makes `strings` the storage behind the pointers written to `out`.
fn hand_out(comp: &Component, strings: Vec<String>, out: &mut [*const c_char]) {
    let mut store = comp.strings.borrow_mut();
    *store = strings.into_iter().map(|s| CString::new(s).unwrap_or_default()).collect();
    for (o, s) in out.iter_mut().zip(store.iter()) {
        *o = s.as_ptr();
    }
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
            let h = std::str::from_utf8(&bytes[i + 1..i + 3])
                .ok()
                .and_then(|h| u8::from_str_radix(h, 16).ok())?;
            out.push(h);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(PathBuf::from(String::from_utf8(out).ok()?))
}

/// The FMU-state calls of both versions (`fmi2GetFMUstate`, `fmi3GetFMUState`, ...):
/// a state is a boxed `Snapshot`; serialized, the shared checkpoint codec's image.
mod states {
    use super::{slice, slice_mut, with, Status};
    use crate::instance::{Call, Fault, Snapshot};
    use std::ffi::c_void;

    pub unsafe fn get(c: *mut c_void, what: &str, state: *mut *mut c_void) -> Status {
        with(c, what, Call::FmuState, |_, inst| {
            if state.is_null() {
                return Err(Fault::Error("FMU state pointer is NULL".into()));
            }
            let snap = inst.snapshot();
            if !(*state).is_null() {
                *((*state) as *mut Snapshot) = snap;
            } else {
                *state = Box::into_raw(Box::new(snap)) as *mut c_void;
            }
            Ok(())
        })
    }

    pub unsafe fn set(c: *mut c_void, what: &str, state: *mut c_void) -> Status {
        with(c, what, Call::FmuState, |_, inst| {
            if state.is_null() {
                return Err(Fault::Error("FMU state is NULL".into()));
            }
            inst.restore(&*(state as *const Snapshot))
        })
    }

    pub unsafe fn free(c: *mut c_void, what: &str, state: *mut *mut c_void) -> Status {
        with(c, what, Call::FmuState, |_, _| {
            if !state.is_null() && !(*state).is_null() {
                drop(Box::from_raw(*state as *mut Snapshot));
                *state = std::ptr::null_mut();
            }
            Ok(())
        })
    }

    pub unsafe fn size(c: *mut c_void, what: &str, state: *mut c_void, size: *mut usize) -> Status {
        with(c, what, Call::FmuState, |_, inst| {
            if state.is_null() || size.is_null() {
                return Err(Fault::Error("FMU state or size is NULL".into()));
            }
            *size = (*(state as *const Snapshot)).to_bytes(inst).len();
            Ok(())
        })
    }

    pub unsafe fn serialize(
        c: *mut c_void,
        what: &str,
        state: *mut c_void,
        buf: *mut u8,
        size: usize,
    ) -> Status {
        with(c, what, Call::FmuState, |_, inst| {
            if state.is_null() {
                return Err(Fault::Error("FMU state is NULL".into()));
            }
            let bytes = (*(state as *const Snapshot)).to_bytes(inst);
            if size < bytes.len() {
                return Err(Fault::Error(format!(
                    "buffer of {size} bytes, the state needs {}",
                    bytes.len()
                )));
            }
            slice_mut(buf, bytes.len(), "buffer")?.copy_from_slice(&bytes);
            Ok(())
        })
    }

    pub unsafe fn deserialize(
        c: *mut c_void,
        what: &str,
        buf: *const u8,
        size: usize,
        state: *mut *mut c_void,
    ) -> Status {
        with(c, what, Call::FmuState, |_, inst| {
            if state.is_null() {
                return Err(Fault::Error("FMU state pointer is NULL".into()));
            }
            let snap = Snapshot::from_bytes(slice(buf, size, "buffer")?, inst)?;
            *state = Box::into_raw(Box::new(snap)) as *mut c_void;
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::uri_to_path;
    use std::path::PathBuf;

    #[test]
    fn resource_uris() {
        assert_eq!(
            uri_to_path("file:///tmp/a%20b/resources"),
            Some(PathBuf::from("/tmp/a b/resources"))
        );
        assert_eq!(uri_to_path("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(uri_to_path("http://x"), None);
    }
}
