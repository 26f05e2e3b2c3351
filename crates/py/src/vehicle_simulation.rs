//! `VehicleSimulation`: Test 2 stepped from Python (adapter over `evtraction::test2::Test2Sim`),
//! with steering and speed-reference setters for one's own manoeuvres.

use crate::convert::config_text;
use crate::errors::{config_error, guarded};
use crate::result::RunResult;
use crate::snapshot::{Held, Snapshot, reduce, wrong_kind};
use crate::stepped::Stepped;
use evtraction::external::{Event, EventLog};
use evtraction::test2::{Test2Sim, load_config};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Test 2 (the four-wheel vehicle, two shared inverters), advanced step by step.
///
/// ``VehicleSimulation(config=None, **overrides)`` takes the same config and overrides as
/// ``run("test2", ...)`` (e.g. ``scenario={"variant": "hs"}``). One ``step()`` is one control
/// period (20 µs); stepping ``steps_total`` times records the trace of ``run("test2", ...)``.
#[pyclass(module = "evtraction_rs")]
pub(crate) struct VehicleSimulation {
    core: Stepped<Test2Sim>,
    /// Every input since construction (pickling replays it).
    log: EventLog,
}

impl VehicleSimulation {
    /// From a replayed simulation (unpickling).
    pub(crate) fn from_parts(sim: Test2Sim, config: String, log: EventLog) -> Self {
        Self { core: Stepped::new((sim, config)), log }
    }
}

#[pymethods]
impl VehicleSimulation {
    #[new]
    #[pyo3(signature = (config=None, **overrides))]
    fn new(
        py: Python<'_>,
        config: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let text = config_text(py, config, overrides)?;
        let r = catch_unwind(AssertUnwindSafe(|| {
            let (text, ov) = crate::sized("test2", &text)?;
            let cfg = load_config(&text, &ov)?;
            let toml = evtraction::config::to_toml(&cfg);
            Ok((Test2Sim::new(cfg)?, toml))
        }));
        Ok(Self { core: Stepped::new(guarded(py, r)?), log: EventLog::default() })
    }

    /// Advances ``n`` control periods (default 1), never past ``steps_total``: a request beyond
    /// the end is clamped to the steps left (``step_index`` tells how far it got), and at the end
    /// nothing is stepped. Long batches run without the GIL.
    ///
    /// Raises ``DivergenceError`` if the plant diverges (the state is then the diverged one).
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let k0 = self.core.sim.step_index();
        let r = self.core.advance(py, n);
        self.log.push_n(Event::Step, self.core.sim.step_index() - k0);
        r.map(|_| ())
    }

    /// Steers δ [rad] (front-axle reference angle, ISO: positive = left) from the next step on;
    /// ``None`` returns to the scenario's timeline.
    #[pyo3(signature = (delta_rad))]
    fn set_steering(&mut self, py: Python<'_>, delta_rad: Option<f64>) -> PyResult<()> {
        if let Some(d) = delta_rad
            && !(d.is_finite() && d.abs() <= 0.5)
        {
            return Err(config_error(
                py,
                Some("steering"),
                format!("steering must be finite, |δ| ≤ 0.5 rad (got {d})"),
            ));
        }
        self.log.push(Event::Steering(delta_rad));
        self.core.sim.set_steering(delta_rad);
        Ok(())
    }

    /// Sets the vehicle speed reference v* [m/s] from the next step on; ``None`` returns to the
    /// scenario's timeline.
    #[pyo3(signature = (v_mps))]
    fn set_speed_ref(&mut self, py: Python<'_>, v_mps: Option<f64>) -> PyResult<()> {
        if let Some(v) = v_mps
            && !(v.is_finite() && (0.0..=60.0).contains(&v))
        {
            return Err(config_error(
                py,
                Some("speed_ref"),
                format!("speed_ref must be in [0, 60] m/s (got {v})"),
            ));
        }
        self.log.push(Event::SpeedRef(v_mps));
        self.core.sim.set_speed_ref(v_mps);
        Ok(())
    }

    /// The vehicle state as float64 ``[vx, vy, r, x, y, psi, w1, w2, w3, w4]``: body velocities
    /// [m/s], yaw rate [rad/s], position [m], heading [rad], wheel (= motor, G = 1) speeds [rad/s].
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v = &self.core.sim.state().vehicle;
        let w = v.wheel_speed;
        PyArray1::from_slice(py, &[v.vx, v.vy, v.r, v.x, v.y, v.psi, w[0], w[1], w[2], w[3]])
    }

    /// Simulated time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.core.sim.time_s()
    }

    /// Control steps taken so far.
    #[getter]
    fn step_index(&self) -> u64 {
        self.core.sim.step_index()
    }

    /// Control steps of the full scenario.
    #[getter]
    fn steps_total(&self) -> u64 {
        self.core.sim.steps_total()
    }

    /// Metrics of the run so far (keys of ``run("test2").metrics``).
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.core.metrics(py)
    }

    /// The kept trace rows so far: signal name → float64 array (a copy).
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.core.trace(py)
    }

    /// Signal name → SI unit.
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.core.units(py)
    }

    /// sha256 (hex) of the full-resolution trace so far.
    #[getter]
    fn digest(&self) -> String {
        self.core.digest()
    }

    /// The effective config this simulation was built from, as TOML (every field).
    #[getter]
    fn config(&self) -> &str {
        self.core.config()
    }

    /// A snapshot of the run so far as a ``Result``.
    fn result(&self) -> RunResult {
        self.core.result()
    }

    /// An exact snapshot of the whole state; ``restore(snap)`` returns to it.
    fn snapshot(&self) -> Snapshot {
        Snapshot { held: Held::Sim2(Box::new((self.core.sim.clone(), self.log.clone()))) }
    }

    /// Returns to ``snap`` (taken from a ``VehicleSimulation``).
    fn restore(&mut self, snap: &Snapshot) -> PyResult<()> {
        let Held::Sim2(b) = &snap.held else { return Err(wrong_kind(snap, "VehicleSimulation")) };
        (self.core.sim, self.log) = (b.0.clone(), b.1.clone());
        Ok(())
    }

    /// Pickles as (config, input log); unpickling replays the inputs (bit-exact).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let args = (self.core.config().to_string(), None, self.log.encode());
        reduce(py, "_restore_vehicle_simulation", args)
    }

    fn __repr__(&self) -> String {
        self.core.repr("VehicleSimulation")
    }
}
