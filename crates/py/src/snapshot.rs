//! `Snapshot`: an exact copy of a simulation's or environment's whole state (an opaque handle
//! for `restore`), and the pickle support of `Simulation` / `VehicleSimulation` (config + the
//! input log, rebuilt by replay; bit-exact).

use crate::envs::EnvState;
use crate::errors::guarded;
use evtraction::external::{EventLog, ExternalTest1, ExternalTest2};
use evtraction::test1::Test1Sim;
use evtraction::test2::Test2Sim;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// What a snapshot holds.
#[derive(Clone)]
pub(crate) enum Held {
    Sim1(Box<(Test1Sim, EventLog)>),
    Sim2(Box<(Test2Sim, EventLog)>),
    Env(Box<EnvState>),
}

/// An exact snapshot of a ``Simulation``, ``VehicleSimulation`` or environment, taken by
/// ``snapshot()`` and given back to ``restore()`` of an object of the same kind (any number of
/// times). After a restore the same inputs give the same states and the same ``digest``.
#[pyclass(module = "evtraction_rs", frozen)]
pub(crate) struct Snapshot {
    pub(crate) held: Held,
}

#[pymethods]
impl Snapshot {
    /// What the snapshot is of: ``"Simulation"``, ``"VehicleSimulation"`` or ``"env"``.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.held {
            Held::Sim1(_) => "Simulation",
            Held::Sim2(_) => "VehicleSimulation",
            Held::Env(_) => "env",
        }
    }

    fn __repr__(&self) -> String {
        format!("<evtraction_rs.Snapshot of {}>", self.kind())
    }
}

/// The `TypeError` of a snapshot restored into the wrong kind of object.
pub(crate) fn wrong_kind(s: &Snapshot, want: &str) -> PyErr {
    pyo3::exceptions::PyTypeError::new_err(format!("a snapshot of {} cannot restore a {want}", s.kind()))
}

/// `(callable, args)` for `__reduce__`: `evtraction_rs._native.<fun>(*args)` rebuilds the object.
pub(crate) fn reduce<'py>(
    py: Python<'py>,
    fun: &str,
    args: (String, Option<String>, Vec<u8>),
) -> PyResult<Bound<'py, PyTuple>> {
    let f = py.import("evtraction_rs._native")?.getattr(fun)?;
    let (config, weights, log) = args;
    let a = (config, weights, PyBytes::new(py, &log)).into_pyobject(py)?;
    PyTuple::new(py, [f.into_any(), a.into_any()])
}

/// Rebuilds a `Simulation` from its pickle (config TOML, DTNC weights, input log).
#[pyfunction]
#[pyo3(signature = (config, weights, log))]
pub(crate) fn _restore_simulation(
    py: Python<'_>,
    config: String,
    weights: Option<String>,
    log: Vec<u8>,
) -> PyResult<crate::simulation::Simulation> {
    let r = py.detach(|| {
        catch_unwind(AssertUnwindSafe(|| {
            let cfg = evtraction::config::load_test1(&config, &[])?;
            let net = weights.as_deref().map(evtraction::models::parse).transpose()?;
            let log = EventLog::decode(&log)?;
            let sim = ExternalTest1::replay(Test1Sim::with_network(cfg, net)?, &log.events())?.into_sim();
            Ok((sim, config, log))
        }))
    });
    let (sim, config, log) = guarded(py, r)?;
    Ok(crate::simulation::Simulation::from_parts(sim, config, weights, log))
}

/// Rebuilds a `VehicleSimulation` from its pickle.
#[pyfunction]
#[pyo3(signature = (config, weights, log))]
pub(crate) fn _restore_vehicle_simulation(
    py: Python<'_>,
    config: String,
    weights: Option<String>,
    log: Vec<u8>,
) -> PyResult<crate::vehicle_simulation::VehicleSimulation> {
    let _ = weights;
    let r = py.detach(|| {
        catch_unwind(AssertUnwindSafe(|| {
            let cfg = evtraction::test2::load_config(&config, &[])?;
            let log = EventLog::decode(&log)?;
            let sim = ExternalTest2::replay(Test2Sim::new(cfg)?, &log.events())?.into_sim();
            Ok((sim, config, log))
        }))
    });
    let (sim, config, log) = guarded(py, r)?;
    Ok(crate::vehicle_simulation::VehicleSimulation::from_parts(sim, config, log))
}
