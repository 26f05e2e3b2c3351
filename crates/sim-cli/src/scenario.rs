//! Scenario registry: one entry point by name for every shell (CLI, Python).

use crate::config::{self, Test1Config};
use crate::error::{EngineError, Result};
use crate::trace::{Trace, sig};
use crate::{open_loop, test1};

/// Names accepted by [`run`].
pub const SCENARIOS: &[&str] = &["test1", "test2", "open-loop"];

/// What any scenario returns.
pub struct RunOutput {
    /// Scenario name.
    pub scenario: String,
    /// Metrics as JSON (the content of `metrics.json`).
    pub metrics: serde_json::Value,
    /// The recorded trace.
    pub trace: Trace,
    /// sha256 of the full-resolution trace.
    pub digest: String,
}

/// Effective config of a scenario as TOML (for `--print-config` and Python).
pub fn effective_config(name: &str, toml_text: &str, overrides: &[(String, toml::Value)]) -> Result<String> {
    match name {
        "test1" => {
            let c: Test1Config = config::load_toml(toml_text, overrides)?;
            c.validate()?;
            Ok(config::to_toml(&c))
        }
        "test2" => {
            let c = crate::test2::load_config(toml_text, overrides)?;
            c.validate()?;
            Ok(config::to_toml(&c))
        }
        "open-loop" => {
            let c: open_loop::OpenLoopConfig = config::load_toml(toml_text, overrides)?;
            c.validate()?;
            Ok(config::to_toml(&c))
        }
        other => Err(EngineError::UnknownScenario(other.to_string())),
    }
}

/// Runs scenario `name` with a TOML config text (may be empty) and dotted overrides.
pub fn run(name: &str, toml_text: &str, overrides: &[(String, toml::Value)]) -> Result<RunOutput> {
    run_with_weights(name, toml_text, overrides, None)
}

/// As [`run`], with a DTNC weights document (JSON) replacing the committed network (`test1` only).
pub fn run_with_weights(
    name: &str,
    toml_text: &str,
    overrides: &[(String, toml::Value)],
    weights_json: Option<&str>,
) -> Result<RunOutput> {
    if weights_json.is_some() && name != "test1" {
        return Err(crate::error::config_err(
            "dtnc_weights",
            format!("only test1 takes DTNC weights, not `{name}`"),
        ));
    }
    match name {
        "test1" => {
            let c: Test1Config = config::load_toml(toml_text, overrides)?;
            let net = weights_json.map(crate::models::parse).transpose()?;
            let (m, trace) = test1::run_with_network(c, net)?;
            let digest = m.trace_sha256.clone();
            Ok(RunOutput {
                scenario: name.into(),
                metrics: serde_json::to_value(&m).expect("metrics serialise"),
                trace,
                digest,
            })
        }
        "test2" => {
            let c = crate::test2::load_config(toml_text, overrides)?;
            let (m, trace) = crate::test2::run(c)?;
            let digest = m.trace_sha256.clone();
            Ok(RunOutput {
                scenario: name.into(),
                metrics: serde_json::to_value(&m).expect("metrics serialise"),
                trace,
                digest,
            })
        }
        "open-loop" => {
            let c: open_loop::OpenLoopConfig = config::load_toml(toml_text, overrides)?;
            let rows = open_loop::run(&c)?;
            let mut trace = Trace::new(
                vec![
                    sig("t_s", "s", "/motor"),
                    sig("id_a", "A", "/motor"),
                    sig("iq_a", "A", "/motor"),
                    sig("torque_nm", "N*m", "/motor"),
                ],
                1,
            );
            for r in &rows {
                trace.record((r[0] * 1e9 + 0.5) as u64, r);
            }
            let digest = trace.digest();
            Ok(RunOutput {
                scenario: name.into(),
                metrics: serde_json::json!({ "scenario": name, "rows": rows.len(), "trace_sha256": digest }),
                trace,
                digest,
            })
        }
        other => Err(EngineError::UnknownScenario(format!("{other} (known: {})", SCENARIOS.join(", ")))),
    }
}
