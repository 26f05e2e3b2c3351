//! What every step-wise scenario offers (Test 1, Test 2): one control period per `step`, the trace
//! so far, the metrics so far. Shells (Python `Simulation`, `VehicleSimulation`) are written once
//! against this trait.

use crate::error::Result;
use crate::scenario::RunOutput;
use crate::trace::Trace;

/// A scenario advanced one control period at a time.
pub trait Stepper {
    /// Scenario name (`"test1"`, `"test2"`).
    const SCENARIO: &'static str;
    /// Advances one control period.
    fn step(&mut self) -> Result<()>;
    /// Control steps taken.
    fn step_index(&self) -> u64;
    /// Control steps of the full scenario.
    fn steps_total(&self) -> u64;
    /// Simulated time [s].
    fn time_s(&self) -> f64;
    /// The trace so far.
    fn trace(&self) -> &Trace;
    /// The scenario's metric type (what `metrics.json` holds).
    type Metrics: serde::Serialize + std::fmt::Display;
    /// The metrics so far.
    fn metrics_so_far(&self) -> Self::Metrics;

    /// Runs `n` control steps (stops at the first error).
    fn step_n(&mut self, n: u64) -> Result<()> {
        for _ in 0..n {
            self.step()?;
        }
        Ok(())
    }

    /// Runs to the scenario end.
    fn run_to_end(&mut self) -> Result<()> {
        while self.step_index() < self.steps_total() {
            self.step()?;
        }
        Ok(())
    }

    /// A snapshot of the run so far (metrics, a copy of the trace, digest), recorded with the
    /// effective `config` (TOML) the simulation was built from.
    fn snapshot(&self, config: String) -> RunOutput {
        let (trace, digest) = (self.trace().clone(), self.trace().digest());
        RunOutput::new(Self::SCENARIO, &self.metrics_so_far(), trace, digest, config)
    }
}
