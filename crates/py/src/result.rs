//! `Result`: what `run()` returns — metrics, the decimated trace as numpy arrays, units, digest,
//! and the engine's writers.

use crate::convert::json_to_py;
use crate::errors::guarded;
use evtraction::scenario::RunOutput;
use evtraction::trace::Trace;
use evtraction::{output, scenario};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBytes, PyDict};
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
    rows_total: u64,
    arrays: PyOnceLock<Py<PyDict>>,
}

/// Version of the pickled state of a `Result`.
const STATE_VERSION: u32 = 1;

/// The engine's signal set with these names (Test 1, Test 2, open-loop), if any.
fn signals_named(names: &[String]) -> Option<Vec<evtraction::trace::Signal>> {
    let sets: [&[evtraction::trace::Signal]; 3] =
        [evtraction::test1::SIGNALS, evtraction::test2::SIGNALS, &evtraction::open_loop::SIGNALS];
    sets.into_iter()
        .find(|set| set.len() == names.len() && set.iter().zip(names).all(|(s, n)| s.name == n))
        .map(<[_]>::to_vec)
}

impl RunResult {
    pub(crate) fn new(out: RunOutput) -> Self {
        Self { rows_total: out.trace.rows_seen(), out, arrays: PyOnceLock::new() }
    }

    /// The pickled state: a JSON header (length-prefixed), then the kept columns as
    /// little-endian f64 and the log times as little-endian u64.
    fn state(&self) -> Vec<u8> {
        let t = &self.out.trace;
        let names: Vec<&str> = t.signals().iter().map(|s| s.name).collect();
        let header = serde_json::json!({
            "version": STATE_VERSION,
            "scenario": self.out.scenario,
            "metrics_json": self.out.metrics_json,
            "summary": self.out.summary,
            "config": self.out.config,
            "digest": self.out.digest,
            "rows_total": self.rows_total,
            "signals": names,
            "rows": t.len(),
        });
        let h = serde_json::to_vec(&header).expect("header serialises");
        let mut b = Vec::with_capacity(8 + h.len() + t.len() * 8 * (t.signals().len() + 1));
        b.extend_from_slice(&(h.len() as u64).to_le_bytes());
        b.extend_from_slice(&h);
        for col in t.columns() {
            col.iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
        }
        t.log_time_ns().iter().for_each(|v| b.extend_from_slice(&v.to_le_bytes()));
        b
    }

    /// Rebuilds a `Result` from [`RunResult::state`].
    fn from_state(b: &[u8]) -> Result<Self, String> {
        let word = |i: usize| -> Result<[u8; 8], String> {
            b.get(i..i + 8).and_then(|s| s.try_into().ok()).ok_or_else(|| "truncated state".to_string())
        };
        let hl = u64::from_le_bytes(word(0)?) as usize;
        let h: serde_json::Value =
            serde_json::from_slice(b.get(8..8usize.saturating_add(hl)).ok_or("truncated state")?)
                .map_err(|e| e.to_string())?;
        let text = |k: &str| h[k].as_str().map(str::to_string).ok_or_else(|| format!("state lacks `{k}`"));
        let int = |k: &str| h[k].as_u64().ok_or_else(|| format!("state lacks `{k}`"));
        if int("version")? != u64::from(STATE_VERSION) {
            return Err(format!("state version {} (this build reads {STATE_VERSION})", h["version"]));
        }
        let names: Vec<String> = h["signals"]
            .as_array()
            .map(|a| a.iter().filter_map(|v| v.as_str().map(str::to_string)).collect())
            .unwrap_or_default();
        let signals = signals_named(&names).ok_or("unknown signal set")?;
        let (n, c) = (usize::try_from(int("rows")?).map_err(|e| e.to_string())?, signals.len());
        let body = 8 + hl;
        let need = n.checked_mul(8 * (c + 1)).ok_or("state too large")?;
        if b.len() != body + need {
            return Err("state length does not match its header".to_string());
        }
        let f = |i: usize| f64::from_le_bytes(b[i..i + 8].try_into().expect("8 bytes"));
        let mut trace = Trace::new(signals, 1);
        let mut row = vec![0.0; c];
        for r in 0..n {
            for (k, v) in row.iter_mut().enumerate() {
                *v = f(body + 8 * (k * n + r));
            }
            let t_ns = u64::from_le_bytes(b[body + 8 * (c * n + r)..][..8].try_into().expect("8 bytes"));
            trace.record(t_ns, &row);
        }
        let metrics_json = text("metrics_json")?;
        let metrics = serde_json::from_str(&metrics_json).map_err(|e| e.to_string())?;
        let out = RunOutput {
            scenario: text("scenario")?,
            metrics,
            metrics_json,
            summary: text("summary")?,
            trace,
            digest: text("digest")?,
            config: text("config")?,
        };
        Ok(Self { out, rows_total: int("rows_total")?, arrays: PyOnceLock::new() })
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
        self.rows_total
    }

    /// Pickling (and ``copy.deepcopy``): the state is the metrics, config, digest and the kept
    /// rows, bit for bit; an unpickled ``Result`` equals the original in every attribute.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyBytes>,))> {
        let f = py.import("evtraction_rs._native")?.getattr("_result_from_state")?;
        Ok((f, (PyBytes::new(py, &self.state()),)))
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
        self.write(py, move |o| output::write_file(&path, |w| w.write_all(o.metrics_json.as_bytes())))
    }

    /// Writes ``config.toml``, ``metrics.json``, ``trace.csv`` and ``trace.mcap`` into
    /// ``directory`` (created if needed), as ``sim-cli`` does.
    fn save(&self, py: Python<'_>, directory: PathBuf) -> PyResult<()> {
        self.write(py, move |o| output::write_run(&directory, o, schema_prefix(o)))
    }
}

/// Rebuilds a pickled ``Result`` (the callable of ``Result.__reduce__``).
#[pyfunction]
pub(crate) fn _result_from_state(py: Python<'_>, state: &[u8]) -> PyResult<RunResult> {
    RunResult::from_state(state).map_err(|m| {
        crate::errors::engine_error(
            py,
            evtraction::error::config_err("state", format!("cannot unpickle a Result: {m}")),
        )
    })
}

/// The MCAP schema prefix of the run's scenario (from the registry).
fn schema_prefix(o: &RunOutput) -> &'static str {
    scenario::find(&o.scenario).map_or("evtraction.", |s| s.schema_prefix)
}
