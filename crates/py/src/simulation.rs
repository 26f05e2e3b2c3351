//! `Simulation`: Test 1 stepped from Python (adapter over `evtraction::test1::Test1Sim`).

use crate::convert::{config_text, json_to_py};
use crate::errors::{config_error, guarded, panic_error};
use crate::result::{RunResult, signal_map, trace_arrays};
use evtraction::config::{self, Test1Config};
use evtraction::scenario::RunOutput;
use evtraction::test1::Test1Sim;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Batches at least this long release the GIL (below it, releasing costs more than it frees).
const DETACH_MIN_STEPS: u64 = 64;

/// Test 1 (one motor on the bench, closed speed loop), advanced step by step.
///
/// ``Simulation(config=None, **overrides)`` takes the same config and overrides as
/// ``run("test1", ...)``. One ``step()`` is one control period T_s (default 20 µs) with its
/// N_sub RK4 plant sub-steps. Stepping ``steps_total`` times records exactly the trace of
/// ``run("test1", ...)``: the same ``digest``.
#[pyclass(module = "evtraction_rs")]
pub(crate) struct Simulation {
    sim: Test1Sim,
    /// Set when a panic left the state unknown.
    poisoned: bool,
}

impl Simulation {
    fn check(&self, py: Python<'_>) -> PyResult<()> {
        if self.poisoned {
            Err(panic_error(
                py,
                Box::new("this Simulation was left in an unknown state by an earlier internal error"),
            ))
        } else {
            Ok(())
        }
    }

    fn advance(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        self.check(py)?;
        let sim = &mut self.sim;
        let r = if n >= DETACH_MIN_STEPS {
            py.detach(|| catch_unwind(AssertUnwindSafe(|| sim.step_n(n))))
        } else {
            catch_unwind(AssertUnwindSafe(|| sim.step_n(n)))
        };
        if r.is_err() {
            self.poisoned = true;
        }
        guarded(py, r)
    }
}

fn finite(py: Python<'_>, name: &str, v: Option<f64>) -> PyResult<Option<f64>> {
    match v {
        Some(x) if !x.is_finite() => {
            Err(config_error(py, Some(name), format!("`{name}` must be finite (got {x})")))
        }
        _ => Ok(v),
    }
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (config=None, **overrides))]
    fn new(
        py: Python<'_>,
        config: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (weights, overrides) = crate::split_weights(py, overrides)?;
        let text = config_text(py, config, overrides.as_ref())?;
        let r = catch_unwind(AssertUnwindSafe(|| {
            let cfg = config::load_toml::<Test1Config>(&text, &[])?;
            let net = weights.as_deref().map(evtraction::models::parse).transpose()?;
            Test1Sim::with_network(cfg, net)
        }));
        Ok(Self { sim: guarded(py, r)?, poisoned: false })
    }

    /// Advances ``n`` control periods (default 1). Long batches run without the GIL.
    ///
    /// Raises ``DivergenceError`` if the plant diverges (the state is then the diverged one).
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        self.advance(py, n)
    }

    /// Steps to the end of the scenario (``scenario.t_end_s``); does nothing if already there.
    fn run_to_end(&mut self, py: Python<'_>) -> PyResult<()> {
        let n = self.sim.steps_total().saturating_sub(self.sim.step_index());
        self.advance(py, n)
    }

    /// The plant state as a float64 array ``[psi_d, psi_q, speed_mech, theta_mech]``:
    /// stator flux linkage in the rotor frame ψ_d, ψ_q [Wb], mechanical speed Ω [rad/s] and
    /// mechanical angle θ_m [rad] (unwrapped).
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let x = self.sim.plant_state();
        PyArray1::from_slice(py, &[x.psi.d, x.psi.q, x.speed_mech, x.theta_mech])
    }

    /// Simulated time [s] (control steps taken × T_s).
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time_s()
    }

    /// Control steps taken so far.
    #[getter]
    fn step_index(&self) -> u64 {
        self.sim.step_index()
    }

    /// Control steps of the full scenario (``t_end_s / T_s``).
    #[getter]
    fn steps_total(&self) -> u64 {
        self.sim.steps_total()
    }

    /// Control period T_s [s].
    #[getter]
    fn control_period(&self) -> f64 {
        self.sim.config().control.control_period_s
    }

    /// The effective config as TOML text.
    #[getter]
    fn config(&self) -> String {
        config::to_toml(self.sim.config())
    }

    /// Overrides the mechanical speed target Ω* [rad/s] from now on; ``None`` returns to the
    /// scenario's reference profile.
    #[pyo3(signature = (speed_mech))]
    fn set_speed_ref(&mut self, py: Python<'_>, speed_mech: Option<f64>) -> PyResult<()> {
        self.sim.set_speed_ref(finite(py, "speed_ref", speed_mech)?);
        Ok(())
    }

    /// Overrides the load torque [N·m] from now on; ``None`` returns to the scenario timeline.
    #[pyo3(signature = (torque_nm))]
    fn set_load_torque(&mut self, py: Python<'_>, torque_nm: Option<f64>) -> PyResult<()> {
        self.sim.set_load_torque(finite(py, "load_torque", torque_nm)?);
        Ok(())
    }

    /// Metrics of the run so far (same keys as ``run("test1").metrics``).
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(self.sim.metrics())
            .map_err(|e| panic_error(py, Box::new(format!("metrics do not serialise: {e}"))))?;
        json_to_py(py, &v)
    }

    /// The kept trace rows so far: signal name → float64 array (a copy).
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        trace_arrays(py, self.sim.trace(), false)
    }

    /// Signal name → SI unit.
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        signal_map(py, self.sim.trace(), |s| s.unit)
    }

    /// sha256 (hex) of the full-resolution trace so far.
    #[getter]
    fn digest(&self) -> String {
        self.sim.trace().digest()
    }

    /// A snapshot of the run so far as a ``Result`` (metrics, trace, writers).
    fn result(&self, py: Python<'_>) -> PyResult<RunResult> {
        let m = self.sim.metrics();
        let metrics = serde_json::to_value(&m)
            .map_err(|e| panic_error(py, Box::new(format!("metrics do not serialise: {e}"))))?;
        Ok(RunResult::new(RunOutput {
            scenario: "test1".into(),
            metrics,
            trace: self.sim.trace().clone(),
            digest: m.trace_sha256,
        }))
    }

    fn __repr__(&self) -> String {
        format!(
            "<evtraction_rs.Simulation test1 t={:.6} s step={}/{}>",
            self.sim.time_s(),
            self.sim.step_index(),
            self.sim.steps_total()
        )
    }
}
