//! `Simulation`: Test 1 stepped from Python (adapter over `evtraction::test1::Test1Sim`).

use crate::convert::config_text;
use crate::errors::{config_error, guarded};
use crate::result::RunResult;
use crate::snapshot::{Held, Snapshot, reduce, wrong_kind};
use crate::stepped::Stepped;
use evtraction::config;
use evtraction::external::{Event, EventLog};
use evtraction::test1::Test1Sim;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Test 1 (one motor on the bench, closed speed loop), advanced step by step.
///
/// ``Simulation(config=None, **overrides)`` takes the same config and overrides as
/// ``run("test1", ...)``. One ``step()`` is one control period T_s (default 20 µs) with its
/// N_sub RK4 plant sub-steps. Stepping ``steps_total`` times records exactly the trace of
/// ``run("test1", ...)``: the same ``digest``.
#[pyclass(module = "evtraction_rs")]
pub(crate) struct Simulation {
    core: Stepped<Test1Sim>,
    /// Every input since construction (pickling replays it).
    log: EventLog,
    /// The DTNC weights document given at construction, if any.
    weights: Option<String>,
}

impl Simulation {
    /// From a replayed simulation (unpickling).
    pub(crate) fn from_parts(sim: Test1Sim, config: String, weights: Option<String>, log: EventLog) -> Self {
        Self { core: Stepped::new((sim, config)), log, weights }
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
            let (text, ov) = crate::sized("test1", &text)?;
            let cfg = config::load_test1(&text, &ov)?;
            let net = weights.as_deref().map(evtraction::models::parse).transpose()?;
            let printed = config::to_toml(&cfg);
            Ok((Test1Sim::with_network(cfg, net)?, printed))
        }));
        Ok(Self { core: Stepped::new(guarded(py, r)?), log: EventLog::default(), weights })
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

    /// Steps to the end of the scenario (``scenario.t_end_s``); does nothing if already there.
    fn run_to_end(&mut self, py: Python<'_>) -> PyResult<()> {
        let k0 = self.core.sim.step_index();
        let r = self.core.run_to_end(py);
        self.log.push_n(Event::Step, self.core.sim.step_index() - k0);
        r
    }

    /// The plant state as a float64 array ``[psi_d, psi_q, speed_mech, theta_mech]``:
    /// stator flux linkage in the rotor frame ψ_d, ψ_q [Wb], mechanical speed Ω [rad/s] and
    /// mechanical angle θ_m [rad] (unwrapped).
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let x = self.core.sim.plant_state();
        PyArray1::from_slice(py, &[x.psi.d, x.psi.q, x.speed_mech, x.theta_mech])
    }

    /// Simulated time [s] (control steps taken × T_s).
    #[getter]
    fn time(&self) -> f64 {
        self.core.sim.time_s()
    }

    /// Control steps taken so far.
    #[getter]
    fn step_index(&self) -> u64 {
        self.core.sim.step_index()
    }

    /// Control steps of the full scenario (``t_end_s / T_s``).
    #[getter]
    fn steps_total(&self) -> u64 {
        self.core.sim.steps_total()
    }

    /// Control period T_s [s].
    #[getter]
    fn control_period(&self) -> f64 {
        self.core.sim.config().control.control_period_s
    }

    /// The effective config as TOML text.
    #[getter]
    fn config(&self) -> String {
        config::to_toml(self.core.sim.config())
    }

    /// Overrides the mechanical speed target Ω* [rad/s] from now on; ``None`` returns to the
    /// scenario's reference profile.
    #[pyo3(signature = (speed_mech))]
    fn set_speed_ref(&mut self, py: Python<'_>, speed_mech: Option<f64>) -> PyResult<()> {
        let w = finite(py, "speed_ref", speed_mech)?;
        self.log.push(Event::SpeedRef(w));
        self.core.sim.set_speed_ref(w);
        Ok(())
    }

    /// Overrides the load torque [N·m] from now on; ``None`` returns to the scenario timeline.
    #[pyo3(signature = (torque_nm))]
    fn set_load_torque(&mut self, py: Python<'_>, torque_nm: Option<f64>) -> PyResult<()> {
        let t = finite(py, "load_torque", torque_nm)?;
        self.log.push(Event::Load(t));
        self.core.sim.set_load_torque(t);
        Ok(())
    }

    /// Metrics of the run so far (same keys as ``run("test1").metrics``).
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

    /// A snapshot of the run so far as a ``Result`` (metrics, trace, writers).
    fn result(&self) -> RunResult {
        self.core.result()
    }

    /// An exact snapshot of the whole state (plant, controller, observer, noise, metrics,
    /// trace and digest): ``restore(snap)`` returns to it, any number of times.
    fn snapshot(&self) -> Snapshot {
        Snapshot { held: Held::Sim1(Box::new((self.core.sim.clone(), self.log.clone()))) }
    }

    /// Returns to ``snap`` (taken from a ``Simulation``); the same steps then give the same
    /// ``digest``.
    fn restore(&mut self, snap: &Snapshot) -> PyResult<()> {
        let Held::Sim1(b) = &snap.held else { return Err(wrong_kind(snap, "Simulation")) };
        (self.core.sim, self.log) = (b.0.clone(), b.1.clone());
        Ok(())
    }

    /// Pickles as (config, DTNC weights, input log); unpickling replays the inputs (bit-exact).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyTuple>> {
        let args = (self.core.config().to_string(), self.weights.clone(), self.log.encode());
        reduce(py, "_restore_simulation", args)
    }

    fn __repr__(&self) -> String {
        self.core.repr("Simulation")
    }
}
