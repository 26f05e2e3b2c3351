//! Exception classes and the mapping from [`EngineError`] (and panics) to them.
//!
//! The hierarchy is built at module initialisation with Python's `type(name, bases, dict)`, so
//! each class can have two bases (the package base and the matching builtin):
//!
//! ```text
//! EvtractionError(Exception)
//! ├── ConfigError(EvtractionError, ValueError)          .field
//! ├── UnknownScenarioError(EvtractionError, ValueError) .scenario
//! ├── DivergenceError(EvtractionError, RuntimeError)    .t_s .step .detail
//! ├── OutputError(EvtractionError, OSError)
//! └── InternalError(EvtractionError, RuntimeError)      (a Rust panic, caught)
//! ```

use evtraction::EngineError;
use pyo3::exceptions::{PyException, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use std::any::Any;

/// The exception classes of the package.
pub(crate) struct Exceptions {
    pub base: Py<PyType>,
    pub config: Py<PyType>,
    pub unknown_scenario: Py<PyType>,
    pub divergence: Py<PyType>,
    pub output: Py<PyType>,
    pub internal: Py<PyType>,
}

static EXCEPTIONS: PyOnceLock<Exceptions> = PyOnceLock::new();

fn new_class<'py>(
    py: Python<'py>,
    name: &str,
    bases: Vec<Bound<'py, PyType>>,
    doc: &str,
) -> PyResult<Py<PyType>> {
    let dict = PyDict::new(py);
    dict.set_item("__doc__", doc)?;
    dict.set_item("__module__", "evtraction_rs")?;
    let bases = PyTuple::new(py, bases)?;
    let cls = py.get_type::<PyType>().call1((name, bases, dict))?;
    Ok(cls.cast_into::<PyType>()?.unbind())
}

fn build(py: Python<'_>) -> PyResult<Exceptions> {
    let base = new_class(
        py,
        "EvtractionError",
        vec![py.get_type::<PyException>()],
        "Base class of every error raised by evtraction_rs.",
    )?;
    let b = || base.bind(py).clone();
    let config = new_class(
        py,
        "ConfigError",
        vec![b(), py.get_type::<PyValueError>()],
        "An invalid configuration: a bad value, an unknown field, a wrong type or a TOML syntax \
         error.\n\nAttribute ``field``: the dotted field name (e.g. ``control.torque_band_nm``), \
         or None when it cannot be told.",
    )?;
    let unknown_scenario = new_class(
        py,
        "UnknownScenarioError",
        vec![b(), py.get_type::<PyValueError>()],
        "The scenario name is not one of ``evtraction_rs.SCENARIOS``.\n\nAttribute ``scenario``: \
         the name given.",
    )?;
    let divergence = new_class(
        py,
        "DivergenceError",
        vec![b(), py.get_type::<PyRuntimeError>()],
        "The simulation diverged (non-finite state, current above 20 x i_max_a, runaway speed).\n\n\
         Attributes: ``t_s`` (simulated time [s]), ``step`` (control step index), ``detail``.",
    )?;
    let output = new_class(
        py,
        "OutputError",
        vec![b(), py.get_type::<PyOSError>()],
        "Writing an output file (CSV, JSON, MCAP) failed.",
    )?;
    let internal = new_class(
        py,
        "InternalError",
        vec![b(), py.get_type::<PyRuntimeError>()],
        "A bug in the engine (a Rust panic, caught at the binding boundary). Please report it.",
    )?;
    Ok(Exceptions { base, config, unknown_scenario, divergence, output, internal })
}

/// The exception classes (created on first use).
pub(crate) fn exceptions(py: Python<'_>) -> PyResult<&'static Exceptions> {
    EXCEPTIONS.get_or_try_init(py, || build(py))
}

/// Instantiates `cls(message)` with extra attributes and turns it into a `PyErr`.
fn raise(py: Python<'_>, cls: &Py<PyType>, message: String, attrs: &[(&str, Bound<'_, PyAny>)]) -> PyErr {
    let make = || -> PyResult<PyErr> {
        let inst = cls.bind(py).call1((message.clone(),))?;
        for (k, v) in attrs {
            inst.setattr(*k, v)?;
        }
        Ok(PyErr::from_value(inst))
    };
    make().unwrap_or_else(|e| e)
}

/// A `ConfigError` naming `field` (may be None).
pub(crate) fn config_error(py: Python<'_>, field: Option<&str>, message: String) -> PyErr {
    match exceptions(py) {
        Ok(x) => {
            let field =
                field.map_or_else(|| py.None().into_bound(py), |f| f.into_pyobject(py).unwrap().into_any());
            raise(py, &x.config, message, &[("field", field)])
        }
        Err(e) => e,
    }
}

/// Maps an engine error to the matching exception.
pub(crate) fn engine_error(py: Python<'_>, e: EngineError) -> PyErr {
    let x = match exceptions(py) {
        Ok(x) => x,
        Err(err) => return err,
    };
    let msg = e.to_string();
    match e {
        EngineError::Config { .. } | EngineError::Parse { .. } => config_error(py, e.field(), msg),
        EngineError::Diverged { t_s, step, detail } => {
            let attrs = [
                ("t_s", t_s.into_pyobject(py).unwrap().into_any()),
                ("step", step.into_pyobject(py).unwrap().into_any()),
                ("detail", detail.into_pyobject(py).unwrap().into_any()),
            ];
            raise(py, &x.divergence, msg, &attrs)
        }
        EngineError::UnknownScenario { name } => {
            raise(py, &x.unknown_scenario, msg, &[("scenario", name.into_pyobject(py).unwrap().into_any())])
        }
        EngineError::Io { .. } | EngineError::Mcap { .. } => raise(py, &x.output, msg, &[]),
        EngineError::Limit { .. } => config_error(py, Some("limits"), msg),
        _ => raise(py, &x.base, msg, &[]),
    }
}

/// Maps a caught panic payload to `InternalError`.
pub(crate) fn panic_error(py: Python<'_>, payload: Box<dyn Any + Send>) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string());
    match exceptions(py) {
        Ok(x) => raise(py, &x.internal, format!("internal error in the engine: {what}"), &[]),
        Err(e) => e,
    }
}

/// Runs `f`, catching a panic; both error kinds become Python exceptions.
pub(crate) fn guarded<T>(py: Python<'_>, r: std::thread::Result<evtraction::Result<T>>) -> PyResult<T> {
    match r {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(engine_error(py, e)),
        Err(p) => Err(panic_error(py, p)),
    }
}
