//! Sweeps from Python: the native half of `evtraction_rs.sweep`.
//!
//! A sweep travels as the text of a sweep file (the format of `sim-cli sweep`, with `[samples]`):
//! every task — on the Rust pool, a Dask worker or a process pool — gets that text and a list of
//! case indices, and rebuilds the cases in Rust. So the draws and overrides of a case are the
//! engine's, the same whatever runs it, and a task's payload is a few hundred bytes. Rows come
//! back as plain dicts with the columns of `sweep.csv`.

use crate::convert::{config_text, json_to_py, to_toml};
use crate::errors::{config_error, guarded};
use evtraction::samples::{self, SweepFile};
use evtraction::sweep::SweepRow;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Builds (and checks) the text of a sweep file from Python values.
///
/// Args:
///     scenario: a scenario name.
///     base: the base config (dict / TOML path / None), as ``run``'s ``config``.
///     grid: ``{"dotted.key": [values, ...]}`` or None.
///     samples: ``{"n": 1000, "seed": 1, "fields": {"dotted.key": {"dist": "uniform", "low":
///         0.9, "high": 1.1}, ...}}`` or None.
///
/// Raises:
///     ConfigError: a malformed grid or samples table, an unknown scenario or field.
#[pyfunction]
#[pyo3(signature = (scenario, base=None, grid=None, samples=None))]
pub(crate) fn _sweep_file(
    py: Python<'_>,
    scenario: &str,
    base: Option<&Bound<'_, PyAny>>,
    grid: Option<&Bound<'_, PyAny>>,
    samples: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let mut t = toml::Table::new();
    t.insert("scenario".into(), toml::Value::String(scenario.to_string()));
    let base_text = config_text(py, base, None)?;
    let base_table: toml::Table =
        base_text.parse().map_err(|e| config_error(py, Some("base"), format!("{e}")))?;
    t.insert("base".into(), toml::Value::Table(base_table));
    for (name, v) in [("grid", grid), ("samples", samples)] {
        if let Some(v) = v.filter(|v| !v.is_none()) {
            t.insert(name.into(), to_toml(py, v, name)?);
        }
    }
    let text = toml::to_string(&t)
        .map_err(|e| config_error(py, None, format!("sweep cannot be written as TOML: {e}")))?;
    let r =
        catch_unwind(AssertUnwindSafe(|| SweepFile::from_toml(&text).and_then(|f| f.validate()).map(|_| ())));
    guarded(py, r)?;
    Ok(text)
}

/// What a sweep file holds: ``{"scenario", "n_cases", "parameters"}`` (the override columns,
/// in `sweep.csv` order). Raises ``ConfigError`` for a bad file.
#[pyfunction]
pub(crate) fn _sweep_plan<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyDict>> {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let f = SweepFile::from_toml(text)?;
        let cases = f.validate()?;
        Ok((f, cases))
    }));
    let (f, cases) = guarded(py, r)?;
    let mut keys: Vec<String> =
        cases.first().map(|c| c.overrides.iter().map(|(k, _)| k.clone()).collect()).unwrap_or_default();
    keys.sort();
    let d = PyDict::new(py);
    d.set_item("scenario", &f.spec.scenario)?;
    d.set_item("n_cases", cases.len())?;
    d.set_item("parameters", keys)?;
    Ok(d)
}

/// Runs the cases ``indices`` (None: all) of a sweep file on ``threads`` threads (0: all cores)
/// and returns one dict per case, in the order of ``indices``, with the columns of `sweep.csv`:
/// ``case``, the parameters, ``trace_sha256``, ``error`` (None, or why the case did not finish —
/// a divergence is a row, not an exception), then every metric leaf (``a.b.c``). Parameters that
/// are tables or arrays are given as JSON text. Releases the GIL.
#[pyfunction]
#[pyo3(signature = (text, indices=None, threads=0))]
pub(crate) fn _sweep_run<'py>(
    py: Python<'py>,
    text: &str,
    indices: Option<Vec<usize>>,
    threads: usize,
) -> PyResult<Bound<'py, PyList>> {
    let text = text.to_string();
    let r = py.detach(move || {
        catch_unwind(AssertUnwindSafe(|| {
            let f = SweepFile::from_toml(&text)?;
            let all = f.cases()?;
            let cases = match indices {
                None => all,
                Some(ix) => {
                    let mut v = Vec::with_capacity(ix.len());
                    for i in ix {
                        let c = all.get(i).ok_or_else(|| {
                            evtraction::error::config_err(
                                "indices",
                                format!("case {i} is not in a sweep of {} cases", all.len()),
                            )
                        })?;
                        v.push(c.clone());
                    }
                    v
                }
            };
            samples::run_cases(&f.spec.scenario, &f.spec.base, &cases, threads, &|_, _| {})
        }))
    });
    let rows = guarded(py, r)?;
    let out = PyList::empty(py);
    for row in &rows {
        out.append(row_dict(py, row)?)?;
    }
    Ok(out)
}

fn row_dict<'py>(py: Python<'py>, r: &SweepRow) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("case", r.case)?;
    for (k, v) in &r.overrides {
        match v {
            serde_json::Value::Array(_) | serde_json::Value::Object(_) => d.set_item(k, v.to_string())?,
            x => d.set_item(k, json_to_py(py, x)?)?,
        }
    }
    d.set_item("trace_sha256", r.trace_sha256.as_deref())?;
    d.set_item("error", r.error.as_deref())?;
    if let Some(m) = &r.metrics {
        for (k, v) in samples::flat_metrics(m) {
            d.set_item(k, json_to_py(py, &v)?)?;
        }
    }
    Ok(d)
}
