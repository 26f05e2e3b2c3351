//! `Result`: what `run()` returns — metrics, the decimated trace as numpy arrays, units, digest,
//! and the engine's writers.

use crate::convert::json_to_py;
use crate::errors::guarded;
use evtraction::error::IoContext;
use evtraction::scenario::RunOutput;
use evtraction::trace::Trace;
use evtraction::{output, scenario};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::PyDict;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

/// Builds a dict of read-only float64 arrays, one per signal, from the kept rows of a trace.
pub(crate) fn trace_arrays<'py>(
    py: Python<'py>,
    trace: &Trace,
    read_only: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (s, col) in trace.signals().iter().zip(trace.columns()) {
        let a = PyArray1::<f64>::from_slice(py, col);
        if read_only {
            a.getattr("flags")?.setattr("writeable", false)?;
        }
        d.set_item(s.name, a)?;
    }
    Ok(d)
}

/// A dict signal name → attribute (unit or topic).
pub(crate) fn signal_map<'py>(
    py: Python<'py>,
    trace: &Trace,
    f: impl Fn(&evtraction::trace::Signal) -> &'static str,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for s in trace.signals() {
        d.set_item(s.name, f(s))?;
    }
    Ok(d)
}

/// The outcome of one scenario run.
///
/// Attributes:
///     scenario (str): the scenario name.
///     metrics (dict): the metrics (the content of ``metrics.json``; for ``test1`` spec §8.2:
///         ``speed``, ``windows.pre``/``windows.post``, ``trace_sha256``, ...).
///     trace (dict[str, numpy.ndarray]): one read-only float64 array per signal, the rows kept
///         after ``[output] decimation`` (default 10 → every 200 µs for Test 1). Column names carry
///         their unit (``speed_mech_rad_s``, ``torque_nm``, ``i_a_a``, ...).
///     units (dict[str, str]): signal name → SI unit (``"rad/s"``, ``"N*m"``, ``"Wb"``, ``"A"``, ...).
///     topics (dict[str, str]): signal name → MCAP channel (``/motor``, ``/control``, ``/inverter``).
///     log_time_ns (numpy.ndarray): uint64 time stamp of each kept row [ns].
///     digest (str): sha256 (hex) of the full-resolution trace — equal to the CLI's
///         ``trace_sha256`` for the same config.
///     rows_total (int): number of full-resolution rows hashed into the digest.
///     config (str): the effective config as TOML (every field, defaults filled in); the CLI
///         writes it as ``config.toml``, and running it again gives the same ``digest``.
///     metadata (dict[str, str]): what the run records about itself, as in the MCAP Metadata
///         record ``evtraction``: ``scenario``, ``config``, ``engine_version``, ``git_commit``,
///         ``trace_sha256``.
///
/// ``len(result)`` is the number of kept rows.
#[pyclass(name = "Result", module = "evtraction_rs", frozen)]
pub(crate) struct RunResult {
    out: RunOutput,
    arrays: PyOnceLock<Py<PyDict>>,
}

impl RunResult {
    pub(crate) fn new(out: RunOutput) -> Self {
        Self { out, arrays: PyOnceLock::new() }
    }

    fn write(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&RunOutput) -> evtraction::Result<()> + Send,
    ) -> PyResult<()> {
        let out = &self.out;
        let r = py.detach(|| catch_unwind(AssertUnwindSafe(|| f(out))));
        guarded(py, r)
    }
}

#[pymethods]
impl RunResult {
    /// The scenario name.
    #[getter]
    fn scenario(&self) -> &str {
        &self.out.scenario
    }

    /// The metrics as a (fresh) dict.
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &self.out.metrics)
    }

    /// Signal name → read-only numpy float64 array of the kept rows.
    #[getter]
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let cached =
            self.arrays.get_or_try_init(py, || trace_arrays(py, &self.out.trace, true).map(Bound::unbind))?;
        cached.bind(py).copy()
    }

    /// Signal name → SI unit.
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        signal_map(py, &self.out.trace, |s| s.unit)
    }

    /// Signal name → MCAP topic.
    #[getter]
    fn topics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        signal_map(py, &self.out.trace, |s| s.topic)
    }

    /// uint64 log time of each kept row [ns].
    #[getter]
    fn log_time_ns<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, self.out.trace.log_time_ns())
    }

    /// sha256 (hex) of the full-resolution trace.
    #[getter]
    fn digest(&self) -> &str {
        &self.out.digest
    }

    /// The effective config as TOML.
    #[getter]
    fn config(&self) -> &str {
        &self.out.config
    }

    /// Scenario, effective config, engine version, git commit and digest (the MCAP metadata).
    #[getter]
    fn metadata(&self) -> std::collections::BTreeMap<String, String> {
        self.out.metadata()
    }

    /// Number of full-resolution rows in the digest.
    #[getter]
    fn rows_total(&self) -> u64 {
        self.out.trace.rows_seen()
    }

    fn __len__(&self) -> usize {
        self.out.trace.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "<evtraction_rs.Result scenario={:?} signals={} rows={} digest={}>",
            self.out.scenario,
            self.out.trace.signals().len(),
            self.out.trace.len(),
            &self.out.digest[..self.out.digest.len().min(12)]
        )
    }

    /// Writes the kept rows as MCAP (JSON messages, one JSON Schema per channel, log_time in ns,
    /// LZ4-compressed chunks with indexes and a summary, and the Metadata record ``evtraction``
    /// holding ``metadata``), the file Foxglove opens. Raises ``OutputError`` if the file cannot
    /// be written.
    fn to_mcap(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        self.write(py, move |o| output::write_mcap(&path, o, schema_prefix(o)))
    }

    /// Writes the kept rows as CSV (header = signal names, which carry the unit).
    fn to_csv(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        self.write(py, move |o| output::write_csv(&path, &o.trace))
    }

    /// Writes the metrics as pretty JSON (the CLI's ``metrics.json``).
    fn to_json(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        self.write(py, move |o| std::fs::write(&path, &o.metrics_json).at(&path, "write"))
    }

    /// Writes ``config.toml``, ``metrics.json``, ``trace.csv`` and ``trace.mcap`` into
    /// ``directory`` (created if needed), as ``sim-cli`` does.
    fn save(&self, py: Python<'_>, directory: PathBuf) -> PyResult<()> {
        self.write(py, move |o| output::write_run(&directory, o, schema_prefix(o)))
    }
}

/// The MCAP schema prefix of the run's scenario (from the registry).
fn schema_prefix(o: &RunOutput) -> &'static str {
    scenario::find(&o.scenario).map_or("evtraction.", |s| s.schema_prefix)
}
