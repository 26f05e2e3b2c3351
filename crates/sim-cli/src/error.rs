//! Engine errors: typed, naming the offending field or the time of divergence.

use std::fmt;

/// Everything that can go wrong building or running a simulation.
#[derive(Debug)]
#[non_exhaustive]
pub enum EngineError {
    /// A config field is invalid.
    Config {
        /// Dotted field path, e.g. `control.control_period_s`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The config file could not be parsed (syntax, unknown field, wrong type).
    Parse(String),
    /// The simulation diverged.
    Diverged {
        /// Simulated time [s].
        t_s: f64,
        /// Control step index.
        step: u64,
        /// What left its bounds.
        detail: String,
    },
    /// Unknown scenario name.
    UnknownScenario(String),
    /// File system error.
    Io(std::io::Error),
    /// MCAP writer error.
    Mcap(String),
}

impl fmt::Display for EngineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config { field, message } => write!(f, "invalid config field `{field}`: {message}"),
            Self::Parse(m) => write!(f, "config parse error: {m}"),
            Self::Diverged { t_s, step, detail } => {
                write!(f, "simulation diverged at t = {t_s:.6} s (control step {step}): {detail}")
            }
            Self::UnknownScenario(s) => write!(f, "unknown scenario `{s}`"),
            Self::Io(e) => write!(f, "i/o error: {e}"),
            Self::Mcap(e) => write!(f, "mcap error: {e}"),
        }
    }
}

impl std::error::Error for EngineError {}

impl From<pmsm::ParamError> for EngineError {
    fn from(e: pmsm::ParamError) -> Self {
        Self::Config { field: e.field.to_string(), message: format!("{} (got {})", e.expected, e.value) }
    }
}

impl From<std::io::Error> for EngineError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

impl From<mcap::McapError> for EngineError {
    fn from(e: mcap::McapError) -> Self {
        Self::Mcap(e.to_string())
    }
}

/// Shorthand for a config error.
pub fn config_err(field: &str, message: impl Into<String>) -> EngineError {
    EngineError::Config { field: field.to_string(), message: message.into() }
}

/// Engine result type.
pub type Result<T> = std::result::Result<T, EngineError>;
