//! The part of `Simulation` and `VehicleSimulation` that does not depend on the scenario: stepping
//! with the GIL released and panics caught, metrics, trace, units, digest, snapshot.

use crate::convert::json_to_py;
use crate::errors::{guarded, panic_error};
use crate::result::{RunResult, signal_map, trace_arrays};
use evtraction::Stepper;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Batches at least this long release the GIL (below it, releasing costs more than it frees).
const DETACH_MIN_STEPS: u64 = 64;

/// A step-wise engine simulation held by a Python object.
pub(crate) struct Stepped<S> {
    /// The engine simulation.
    pub(crate) sim: S,
    /// Set when a panic left the state unknown.
    poisoned: bool,
    /// The effective config (TOML) the simulation was built from.
    config: String,
}

impl<S: Stepper + Send> Stepped<S> {
    /// Wraps `sim`, built from the effective `config` (TOML).
    pub(crate) fn new((sim, config): (S, String)) -> Self {
        Self { sim, poisoned: false, config }
    }

    /// The effective config (TOML).
    pub(crate) fn config(&self) -> &str {
        &self.config
    }

    /// Advances `n` control periods, never past `steps_total` (a longer request is clamped to
    /// the steps left; at the end nothing is stepped); returns the steps taken. Long batches run
    /// without the GIL.
    pub(crate) fn advance(&mut self, py: Python<'_>, n: u64) -> PyResult<u64> {
        let n = n.min(self.sim.steps_total().saturating_sub(self.sim.step_index()));
        if self.poisoned {
            return Err(panic_error(
                py,
                Box::new("this simulation was left in an unknown state by an earlier internal error"),
            ));
        }
        let sim = &mut self.sim;
        let r = if n >= DETACH_MIN_STEPS {
            py.detach(|| catch_unwind(AssertUnwindSafe(|| sim.step_n(n))))
        } else {
            catch_unwind(AssertUnwindSafe(|| sim.step_n(n)))
        };
        if r.is_err() {
            self.poisoned = true;
        }
        guarded(py, r).map(|()| n)
    }

    /// Steps to the end of the scenario.
    pub(crate) fn run_to_end(&mut self, py: Python<'_>) -> PyResult<()> {
        self.advance(py, u64::MAX).map(|_| ())
    }

    pub(crate) fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &serde_json::to_value(self.sim.metrics_so_far()).expect("metrics serialise"))
    }

    pub(crate) fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        trace_arrays(py, self.sim.trace(), false)
    }

    pub(crate) fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        signal_map(py, self.sim.trace(), |s| s.unit)
    }

    pub(crate) fn digest(&self) -> String {
        self.sim.trace().digest()
    }

    pub(crate) fn result(&self) -> RunResult {
        RunResult::new(self.sim.snapshot(self.config.clone()))
    }

    pub(crate) fn repr(&self, class: &str) -> String {
        format!(
            "<evtraction_rs.{class} {} t={:.6} s step={}/{}>",
            S::SCENARIO,
            self.sim.time_s(),
            self.sim.step_index(),
            self.sim.steps_total()
        )
    }
}
