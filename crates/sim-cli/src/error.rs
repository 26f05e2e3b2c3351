//! Engine errors: typed, each variant carrying what a shell needs to report it — the offending
//! field, the file and what was being done with it, or the time of divergence. The CLI prints the
//! `Display` text; the Python layer maps the variants to exception classes by their fields.

use std::fmt;
use std::path::{Path, PathBuf};

/// Everything that can go wrong building or running a simulation.
#[derive(Debug)]
#[non_exhaustive]
pub enum EngineError {
    /// A config field has an invalid value.
    Config {
        /// Dotted field path, e.g. `control.control_period_s`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A config text could not be read as the scenario's config: TOML syntax, an unknown field, a
    /// wrong type.
    Parse {
        /// Dotted path of the field concerned, when the parser names one (`motor.bogus`).
        field: Option<String>,
        /// The parser's message.
        message: String,
    },
    /// The simulation diverged.
    Diverged {
        /// Simulated time [s].
        t_s: f64,
        /// Control step index.
        step: u64,
        /// What left its bounds.
        detail: String,
    },
    /// A scenario name that is not in [`crate::scenario::REGISTRY`].
    UnknownScenario {
        /// The name asked for.
        name: String,
    },
    /// A file-system operation failed.
    Io {
        /// The file or directory concerned.
        path: PathBuf,
        /// What was being done, e.g. `"reading config"`, `"writing"`.
        action: &'static str,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    Mcap {
        /// The MCAP file.
        path: PathBuf,
        /// The writer's message.
        message: String,
    },
    /// DTNC training could not run (e.g. a data set too small for the network).
    Training {
        /// What went wrong.
        message: String,
    },
    /// The run is larger than a limit of [`crate::limits::Limits`] allows (refused before it starts).
    Limit {
        /// What is over the limit: `"steps"`, `"trace memory"`, `"cases"`.
        what: &'static str,
        /// The figure, the limit and how to raise it.
        message: String,
    },
    /// Cases of a sweep failed (the results were written; `--keep-going` makes this a success).
    SweepFailed {
        /// Failed cases.
        failed: usize,
        /// Every case.
        total: usize,
        /// The first failure: case index and its error.
        first: String,
    },
    /// SIGINT or SIGTERM arrived while the outputs were being written: the run's files were
    /// removed, no `metrics.json` was written.
    Interrupted {
        /// The output directory.
        path: PathBuf,
    },
    /// The processor-in-the-loop target failed: the emulator could not start, the image did not
    /// boot, a frame was malformed or a read timed out.
    Pil {
        /// What was being done, e.g. `"starting qemu-system-arm"`, `"waiting for a decision"`.
        stage: &'static str,
        /// What went wrong.
        message: String,
    },
}

impl fmt::Display for EngineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config { field, message } => write!(f, "invalid config field `{field}`: {message}"),
            Self::Parse { message, .. } => write!(f, "config parse error: {message}"),
            Self::Diverged { t_s, step, detail } => {
                write!(f, "simulation diverged at t = {t_s:.6} s (control step {step}): {detail}")
            }
            Self::UnknownScenario { name } => {
                write!(f, "unknown scenario `{name}` (known: {})", crate::scenario::SCENARIOS.join(", "))
            }
            Self::Io { path, action, source } => {
                let what = match source.kind() {
                    std::io::ErrorKind::NotFound => "not found".to_string(),
                    std::io::ErrorKind::PermissionDenied => "permission denied".to_string(),
                    _ => source.to_string(),
                };
                write!(f, "cannot {action} {}: {what}", path.display())
            }
            Self::Mcap { path, message } => write!(f, "cannot write MCAP {}: {message}", path.display()),
            Self::Training { message } => write!(f, "training failed: {message}"),
            Self::Limit { what, message } => write!(f, "run refused (limit on {what}): {message}"),
            Self::SweepFailed { failed, total, first } => {
                write!(
                    f,
                    "{failed} of {total} sweep cases failed (first: {first}); --keep-going accepts this"
                )
            }
            Self::Interrupted { path } => {
                write!(f, "interrupted while writing {}: no metrics.json was written", path.display())
            }
            Self::Pil { stage, message } => {
                write!(f, "processor-in-the-loop target failed {stage}: {message}")
            }
        }
    }
}

impl std::error::Error for EngineError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<pmsm::ParamError> for EngineError {
    fn from(e: pmsm::ParamError) -> Self {
        let message = if e.unit.is_empty() {
            format!("{} (got {})", e.expected, e.value)
        } else {
            format!("{} [{}] (got {})", e.expected, e.unit, e.value)
        };
        Self::Config { field: e.field.to_string(), message }
    }
}

impl EngineError {
    /// The dotted config field this error names, if any (`Config`, and `Parse` when the parser
    /// named one).
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Config { field, .. } => Some(field),
            Self::Parse { field, .. } => field.as_deref(),
            _ => None,
        }
    }

    /// A parse error from a TOML message, with the field path the message names (see
    /// [`field_in_toml_message`]).
    pub fn parse(message: impl Into<String>) -> Self {
        let message = message.into();
        Self::Parse { field: field_in_toml_message(&message), message }
    }
}

/// The dotted field path named by a TOML deserialisation message such as
/// "unknown field `bogus`, expected … in `motor`" (→ `motor.bogus`) or
/// "invalid type … in `scenario.t_end_s`" (→ `scenario.t_end_s`); `None` for a syntax error.
pub fn field_in_toml_message(m: &str) -> Option<String> {
    let ticked = |after: &str| -> Option<String> {
        let i = m.find(after)? + after.len();
        let rest = &m[i..];
        let j = rest.find('`')?;
        Some(rest[..j].to_string())
    };
    let path = ticked("in `");
    let name = ticked("unknown field `").or_else(|| ticked("missing field `"));
    match (path, name) {
        (Some(p), Some(n)) => Some(format!("{p}.{n}")),
        (p, n) => n.or(p),
    }
}

/// Attaches the path and the action to an I/O result: `fs::read(p).at(p, "read")?`.
pub trait IoContext<T> {
    /// Maps the error to [`EngineError::Io`] naming `path` and `action`.
    fn at(self, path: &Path, action: &'static str) -> Result<T>;
}

impl<T> IoContext<T> for std::io::Result<T> {
    fn at(self, path: &Path, action: &'static str) -> Result<T> {
        self.map_err(|source| EngineError::Io { path: path.to_path_buf(), action, source })
    }
}

/// Reads a text file (a config, a sweep, a weights document), naming it on failure:
/// "cannot read config FILE: not found".
pub fn read_text(path: &Path, what: &'static str) -> Result<String> {
    std::fs::read_to_string(path).at(path, what)
}

/// Shorthand for a config error.
pub fn config_err(field: &str, message: impl Into<String>) -> EngineError {
    EngineError::Config { field: field.to_string(), message: message.into() }
}

/// Engine result type.
pub type Result<T> = std::result::Result<T, EngineError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_messages_name_the_field() {
        let m = "unknown field `bogus`, expected one of `rs_ohm`, `ld_h`\nin `motor`";
        assert_eq!(field_in_toml_message(m).as_deref(), Some("motor.bogus"));
        let m = "missing field `corner_rad_s`\nin `control.flux_estimator`";
        assert_eq!(field_in_toml_message(m).as_deref(), Some("control.flux_estimator.corner_rad_s"));
        let m = "invalid type: string \"x\", expected f64\nin `scenario.t_end_s`";
        assert_eq!(field_in_toml_message(m).as_deref(), Some("scenario.t_end_s"));
        assert_eq!(field_in_toml_message("expected `=`"), None);
    }

    #[test]
    fn io_errors_name_the_path_and_the_action() {
        let p = Path::new("no/such/dir/cfg.toml");
        let e = read_text(p, "read config").unwrap_err();
        assert_eq!(e.to_string(), "cannot read config no/such/dir/cfg.toml: not found");
        assert!(matches!(e, EngineError::Io { action: "read config", .. }));
    }
}
