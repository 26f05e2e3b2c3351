//! # evtraction — the simulation engine
//!
//! Composes the physics (`pmsm`) and controller (`dtc`) crates into scenarios, steps them with
//! integer time, computes the metrics of spec motor-control §8.2 and writes `metrics.json`,
//! `trace.csv` and `trace.mcap`. The `sim-cli` binary and the Python package are thin shells over
//! this library: they hold no physics.
#![warn(missing_docs)]

pub mod atomic;
pub mod compare;
pub mod config;
pub mod dataset;
pub mod dc_link;
pub(crate) mod encode;
pub mod error;
pub mod external;
pub mod field_weakening;
pub mod floatfmt;
pub mod integrator;
pub mod limits;
pub mod metrics;
pub mod models;
pub mod noise;
pub mod open_loop;
pub mod output;
pub mod pil;
pub mod precision;
pub mod robustness;
pub mod samples;
pub mod scenario;
pub mod stepper;
pub mod summary;
pub mod sweep;
pub mod test1;
pub mod test2;
pub mod trace;
pub mod training;

pub use error::{EngineError, Result};

/// Engine version (the workspace's package version).
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Git commit (40 hex digits) the engine was built from, `unknown` when built outside a git
/// checkout or without git (set by `build.rs`).
pub const GIT_COMMIT: &str = env!("EVTRACTION_GIT_COMMIT");
pub use stepper::Stepper;
