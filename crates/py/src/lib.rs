//! # evtraction_rs — Python bindings over the evtraction engine
//!
//! A pyo3 extension module (`evtraction_rs._native`, re-exported by the pure-Python package
//! `evtraction_rs` in `python/`). It holds no physics: only adapters between Python values and
//! the engine's TOML configs / JSON metrics / traces, the mapping of engine errors to Python
//! exceptions, and `#[pyclass]` wrappers (`Result`, `Simulation`). Every call into the engine
//! catches panics; long calls release the GIL.
#![warn(missing_docs)]

mod convert;
mod envs;
mod errors;
mod pool;
mod result;
mod simulation;
mod snapshot;
mod stepped;
mod sweep;
mod training;
mod vehicle_simulation;

use convert::config_text;
use errors::guarded;
use evtraction::scenario;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use result::RunResult;
use simulation::Simulation;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Runs a scenario to its end and returns a ``Result``.
///
/// Args:
///     scenario: a name from ``SCENARIOS`` (``"test1"``, ``"open-loop"``, ...).
///     config: ``None`` (all defaults), a dict (nested dicts are TOML sections:
///         ``{"control": {"torque_band_nm": 0.3}}``) or a path to a TOML file.
///     **overrides: fields applied over ``config``. A keyword naming a section takes a dict that
///         is merged into it field by field (``control={"torque_band_nm": 0.3}``); a dotted path
///         can be written with ``__`` (``control__torque_band_nm=0.3``) or with ``.`` through
///         ``**{"control.torque_band_nm": 0.3}``. A value of ``None`` removes the field (back to
///         its default).
///
/// Raises:
///     ConfigError: invalid, unknown or mistyped field (``.field`` names it).
///     UnknownScenarioError: ``scenario`` is not in ``SCENARIOS``.
///     DivergenceError: the simulation diverged (``.t_s``, ``.step``, ``.detail``).
///
/// The run releases the GIL.
#[pyfunction]
#[pyo3(signature = (scenario, /, config=None, **overrides))]
fn run(
    py: Python<'_>,
    scenario: &str,
    config: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<RunResult> {
    // `dtnc_weights=` (a weights document from `train_dtnc`/`load_dtnc_weights`) is not a config field.
    let (weights, overrides) = split_weights(py, overrides)?;
    let text = config_text(py, config, overrides.as_ref())?;
    let name = scenario.to_string();
    let r = py.detach(move || {
        catch_unwind(AssertUnwindSafe(|| {
            let (text, ov) = sized(&name, &text)?;
            scenario::run_with_weights(&name, &text, &ov, weights.as_deref())
        }))
    });
    guarded(py, r).map(RunResult::new)
}

/// Sizes a run before it starts, as `sim-cli` does (the engine's `limits`): a `limits` section of
/// the config (``limits={"max_steps": N, "max_trace_mb": M}``) raises the default caps, and a run
/// above them (e.g. ``control={"control_period_s": 1e-9}``) is refused with a `ConfigError` that
/// gives the figure and the cap. Returns the config text without that section.
pub(crate) fn sized(scenario: &str, text: &str) -> evtraction::Result<(String, Vec<(String, toml::Value)>)> {
    use evtraction::limits::{self, Limits};
    let (text, ov, caps) = limits::split(text, &[], Limits::default())?;
    // The config's own errors (a field named) come first; an absurd size only after.
    scenario::effective_config(scenario, &text, &ov)?;
    limits::check(scenario, &text, &ov, &caps)?;
    Ok((text, ov))
}

/// Removes `dtnc_weights` from the keyword overrides.
pub(crate) fn split_weights<'py>(
    py: Python<'py>,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<(Option<String>, Option<Bound<'py, PyDict>>)> {
    let Some(o) = overrides else { return Ok((None, None)) };
    let o = o.copy()?;
    let w = match o.get_item("dtnc_weights")? {
        Some(v) => {
            o.del_item("dtnc_weights")?;
            if v.is_none() { None } else { Some(weights_text(py, &v)?) }
        }
        None => None,
    };
    Ok((w, Some(o)))
}

/// `dtnc_weights=`: the weights document as JSON text (a `str` starting with `{`), or a path to
/// it (any other `str`, or an `os.PathLike`), read with the path named on failure
/// ("cannot read weights document FILE: not found", an `OutputError`).
fn weights_text(py: Python<'_>, v: &Bound<'_, PyAny>) -> PyResult<String> {
    let path: std::path::PathBuf = match v.extract::<String>() {
        Ok(s) if s.trim_start().starts_with('{') => return Ok(s),
        Ok(s) => s.into(),
        Err(_) => v.extract().map_err(|_| {
            errors::config_error(
                py,
                Some("dtnc_weights"),
                "`dtnc_weights` must be the weights document (JSON text) or a path to it".to_string(),
            )
        })?,
    };
    evtraction::error::read_text(&path, "read weights document").map_err(|e| errors::engine_error(py, e))
}

/// Returns the effective config of a scenario as TOML text: every field, defaults filled in,
/// presets expanded, validated. Takes the same arguments as ``run`` and raises the same
/// ``ConfigError`` / ``UnknownScenarioError``.
#[pyfunction]
#[pyo3(signature = (scenario, /, config=None, **overrides))]
fn config(
    py: Python<'_>,
    scenario: &str,
    config: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let text = config_text(py, config, overrides)?;
    let r = catch_unwind(AssertUnwindSafe(|| scenario::effective_config(scenario, &text, &[])));
    guarded(py, r)
}

/// The scenario names ``run`` accepts, as a list.
#[pyfunction]
fn scenarios() -> Vec<&'static str> {
    scenario::SCENARIOS.to_vec()
}

/// The native module `evtraction_rs._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SCENARIOS", pyo3::types::PyTuple::new(py, scenario::SCENARIOS)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(config, m)?)?;
    m.add_function(wrap_pyfunction!(scenarios, m)?)?;
    m.add_function(wrap_pyfunction!(training::dtnc_dataset, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_sweep_file, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::_sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(training::train_dtnc, m)?)?;
    m.add_function(wrap_pyfunction!(training::load_dtnc_weights, m)?)?;
    m.add_class::<RunResult>()?;
    m.add_function(wrap_pyfunction!(result::_result_from_state, m)?)?;
    m.add_class::<Simulation>()?;
    m.add_class::<vehicle_simulation::VehicleSimulation>()?;
    m.add_class::<snapshot::Snapshot>()?;
    m.add_class::<envs::EnvCore>()?;
    m.add_class::<envs::VecEnvCore>()?;
    m.add_function(wrap_pyfunction!(snapshot::_restore_simulation, m)?)?;
    m.add_function(wrap_pyfunction!(snapshot::_restore_vehicle_simulation, m)?)?;
    let x = errors::exceptions(py)?;
    m.add("EvtractionError", x.base.bind(py))?;
    m.add("ConfigError", x.config.bind(py))?;
    m.add("UnknownScenarioError", x.unknown_scenario.bind(py))?;
    m.add("DivergenceError", x.divergence.bind(py))?;
    m.add("OutputError", x.output.bind(py))?;
    m.add("InternalError", x.internal.bind(py))?;
    Ok(())
}
