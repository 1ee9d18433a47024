//! `fretting._native`: the Python package's shell over the library. It only marshals:
//! a scene (its TOML text, or a dict turned into it) is parsed and validated by the
//! library (`Scene::parse_in`, the program's messages), run by `Run::execute` into an
//! output folder with the GIL released, and its summary and final surface fields
//! (`output::surface_csv`, the library's one codec) are handed back; the pure-Python
//! part (`fretting/__init__.py`) reads them into pandas and numpy. A host's own K is
//! stepped through `host::HostSolver` (`fretting.Solver`).
use fretting::run::{Event, JumpChoice, Run, RunOptions};
use fretting::scene::Scene;
use pyo3::exceptions::{PyKeyboardInterrupt, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

mod host;

pyo3::create_exception!(
    _native,
    FrettingError,
    pyo3::exceptions::PyException,
    "A failure of the fretting library: `kind` (invalid_input, non_finite, singular, \
     not_converged, io) and `key` (the scene key, argument or failure it names)."
);

/// Set when Python has a pending signal (Ctrl-C): the run stops after the increment
/// under way, with a checkpoint (`RunOptions::interrupt`).
static INTERRUPT: AtomicBool = AtomicBool::new(false);

/// The library's error as a `FrettingError` with its kind and key (`Error::kind_name`,
/// `Error::subject`; None where it names nothing).
fn raise(e: fretting::Error) -> PyErr {
    let key = Some(e.subject()).filter(|k| !k.is_empty());
    Python::attach(|py| {
        let err = FrettingError::new_err(e.to_string());
        let value = err.value(py);
        let _ = value.setattr("kind", e.kind_name());
        let _ = value.setattr("key", key);
        err
    })
}

/// A Python value of a scene dict as TOML: tables, arrays, strings, booleans, integers
/// and floats (what the scene format has).
fn toml_value(v: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("scene key {key}: its keys must be strings"))
            })?;
            let path = if key.is_empty() { k.clone() } else { format!("{key}.{k}") };
            table.insert(k, toml_value(&x, &path)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v.try_iter()?.enumerate().map(|(i, x)| toml_value(&x?, &format!("{key}[{i}]")));
        return Ok(toml::Value::Array(items.collect::<PyResult<_>>()?));
    }
    // numpy scalars and other numbers: as floats.
    match v.extract::<f64>() {
        Ok(x) => Ok(toml::Value::Float(x)),
        Err(_) => Err(PyTypeError::new_err(format!(
            "scene key {key}: a {} is not a scene value (tables, lists, strings, numbers, booleans)",
            v.get_type().name()?
        ))),
    }
}

/// The TOML text of a scene dict (`fretting.run({...})`).
#[pyfunction]
fn scene_text(scene: &Bound<'_, PyDict>) -> PyResult<String> {
    let toml::Value::Table(table) = toml_value(scene.as_any(), "")? else {
        unreachable!("a dict is a table")
    };
    toml::to_string(&table).map_err(|e| PyTypeError::new_err(format!("scene: {e}")))
}

/// Checks a scene's text (`dir`: the folder its file names are relative to) as the
/// program does; raises `FrettingError` naming the key.
#[pyfunction]
fn check_scene(text: &str, dir: PathBuf) -> PyResult<()> {
    Scene::parse_in(text, &dir).map(|_| ()).map_err(raise)
}

/// Runs a scene's program into the folder `out` (the program's outputs, checkpoints and
/// resume) with the GIL released; returns `(summary, surface CSV at the end)`.
#[pyfunction]
#[pyo3(signature = (text, dir, out, resume=false, replace=false, jump=None, quick=false, stop_after=None))]
#[allow(clippy::too_many_arguments)]
fn run_scene(
    py: Python<'_>,
    text: &str,
    dir: PathBuf,
    out: PathBuf,
    resume: bool,
    replace: bool,
    jump: Option<f64>,
    quick: bool,
    stop_after: Option<usize>,
) -> PyResult<(String, String, Option<String>)> {
    let mut scene = Scene::parse_in(text, &dir).map_err(raise)?;
    if quick {
        scene = scene.quick().map_err(raise)?;
    }
    let mut run = Run::new(scene, text).map_err(raise)?;
    let opts = RunOptions {
        resume,
        replace,
        interrupt: Some(&INTERRUPT),
        jump: jump.map_or(JumpChoice::Scene, |t| {
            if t > 0.0 {
                JumpChoice::Tolerance(t)
            } else {
                JumpChoice::Off
            }
        }),
        stop_after,
        ..RunOptions::default()
    };
    INTERRUPT.store(false, Ordering::Relaxed);
    let done = py.detach(|| execute(&mut run, &out, &opts));
    let summary = done.map_err(raise)?;
    if run.interrupted {
        return Err(PyKeyboardInterrupt::new_err(format!(
            "interrupted after increment {} of {}; the state is in {}: fretting.run(..., out=..., resume=True) continues",
            run.next,
            run.schedule.len(),
            out.display()
        )));
    }
    let surface = fretting::output::surface_csv(&run.scene.model.surface, run.solver.state());
    let stresses = run.stresses_now().map_err(raise)?.map(|f| fretting::output::stress_csv(&f));
    Ok((summary, surface, stresses))
}

/// `Run::execute`, asking Python between increments whether a signal is pending.
fn execute(run: &mut Run, out: &Path, opts: &RunOptions) -> fretting::Result<String> {
    run.execute(out, opts, &mut |_, event| {
        if let Event::Increment(_) = event {
            if Python::attach(|py| py.check_signals()).is_err() {
                INTERRUPT.store(true, Ordering::Relaxed);
            }
        }
    })
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(scene_text, m)?)?;
    m.add_function(wrap_pyfunction!(check_scene, m)?)?;
    m.add_function(wrap_pyfunction!(run_scene, m)?)?;
    m.add_function(wrap_pyfunction!(host::surface_facets, m)?)?;
    m.add_function(wrap_pyfunction!(host::export_model, m)?)?;
    m.add_function(wrap_pyfunction!(host::program_steps, m)?)?;
    m.add_function(wrap_pyfunction!(host::series_pvd, m)?)?;
    m.add_function(wrap_pyfunction!(host::write_cycles, m)?)?;
    m.add_class::<host::HostSolver>()?;
    m.add("FrettingError", m.py().get_type::<FrettingError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
