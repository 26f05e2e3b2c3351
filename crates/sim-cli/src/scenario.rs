//! The scenario registry: one table of every scenario the engine runs by name, used by the CLI,
//! `sweep`, the Python package and [`effective_config`]. Adding a scenario is one entry here
//! (see `docs/ARCHITECTURE.md`).

use crate::config::{self, Test1Config};
use crate::error::{EngineError, Result, config_err};
use crate::trace::Trace;
use crate::{open_loop, test1, test2};
use serde::Serialize;

/// Dotted config overrides, applied in order over a config text.
pub type Overrides = [(String, toml::Value)];

/// One runnable scenario.
pub struct Scenario {
    /// Name used by every shell (`sim-cli sweep`, `evtraction_rs.run`).
    pub name: &'static str,
    /// One line on what it is, with its spec section.
    pub summary: &'static str,
    /// Prefix of the MCAP schema names (`evtraction.test1.`).
    pub schema_prefix: &'static str,
    /// Whether a DTNC weights document may replace the committed network.
    pub takes_weights: bool,
    config: fn(&str, &Overrides) -> Result<String>,
    /// (config text, overrides, DTNC weights, MCAP schema prefix to stream the outputs under).
    run: fn(&str, &Overrides, Option<&str>, Option<&str>) -> Result<RunOutput>,
}

impl Scenario {
    /// The effective config as TOML: every field, defaults filled in, presets expanded, validated.
    pub fn effective_config(&self, toml_text: &str, overrides: &Overrides) -> Result<String> {
        (self.config)(toml_text, overrides)
    }

    /// Runs the scenario with a TOML config text (may be empty), dotted overrides and, where
    /// [`Scenario::takes_weights`], a DTNC weights document (JSON).
    pub fn run(&self, toml_text: &str, overrides: &Overrides, weights: Option<&str>) -> Result<RunOutput> {
        self.start(toml_text, overrides, weights, None)
    }

    /// As [`Scenario::run`] for a run whose files are written next
    /// ([`crate::output::write_run`]): where the machine has a second core, its trace encodes
    /// `trace.csv` and `trace.mcap` while the run goes on (`Trace::stream_outputs`), the same
    /// bytes as when they are encoded after it.
    pub fn run_for_outputs(
        &self,
        toml_text: &str,
        ov: &Overrides,
        weights: Option<&str>,
    ) -> Result<RunOutput> {
        self.start(toml_text, ov, weights, Some(self.schema_prefix))
    }

    /// Checks that a weights document goes to a scenario that takes one, then runs.
    fn start(
        &self,
        text: &str,
        ov: &Overrides,
        weights: Option<&str>,
        stream: Option<&str>,
    ) -> Result<RunOutput> {
        if weights.is_some() && !self.takes_weights {
            return Err(config_err(
                "dtnc_weights",
                format!("only test1 and test1-fw take DTNC weights, not `{}`", self.name),
            ));
        }
        (self.run)(text, ov, weights, stream)
    }
}

/// Every scenario, in the order shells list them.
pub const REGISTRY: &[Scenario] = &[
    Scenario {
        name: "test1",
        summary: "one Table-1 motor on a bench, ramp to 400 rad/s, load 15 → 20 N·m at 0.4 s (motor §8.1)",
        schema_prefix: "evtraction.test1.",
        takes_weights: true,
        config: test1_config,
        run: test1_run,
    },
    Scenario {
        name: "test1-fw",
        summary: "Test 1 with field weakening: ramp to 700 rad/s = 1.5 × base speed under 5 → 10 N·m (docs/FIELD_WEAKENING.md)",
        schema_prefix: "evtraction.test1.",
        takes_weights: true,
        config: test1_fw_config,
        run: test1_fw_run,
    },
    Scenario {
        name: "test2",
        summary: "four in-wheel motors on two shared inverters, two turns (vehicle §6.2/§6.3)",
        schema_prefix: "evtraction.test2.",
        takes_weights: false,
        config: test2_config,
        run: test2_run,
    },
    Scenario {
        name: "open-loop",
        summary: "the plant at a fixed speed under constant dq voltage from zero current (motor §1)",
        schema_prefix: "evtraction.open_loop.",
        takes_weights: false,
        config: open_loop_config,
        run: open_loop_run,
    },
];

/// The names of [`REGISTRY`], in its order.
pub const SCENARIOS: [&str; REGISTRY.len()] = {
    let mut names = [""; REGISTRY.len()];
    let mut i = 0;
    while i < REGISTRY.len() {
        names[i] = REGISTRY[i].name;
        i += 1;
    }
    names
};

/// The scenario called `name`.
pub fn find(name: &str) -> Result<&'static Scenario> {
    REGISTRY
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| EngineError::UnknownScenario { name: name.to_string() })
}

/// What any scenario returns.
pub struct RunOutput {
    /// Scenario name.
    pub scenario: String,
    /// Metrics as JSON (the content of `metrics.json`).
    pub metrics: serde_json::Value,
    /// `metrics.json` itself: pretty JSON in the metric types' field order.
    pub metrics_json: String,
    /// A few lines for a terminal (the metric type's `Display`).
    pub summary: String,
    /// The recorded trace.
    pub trace: Trace,
    /// sha256 of the full-resolution trace.
    pub digest: String,
    /// The effective config as TOML (every field, defaults filled in): written as `config.toml`
    /// and into the MCAP metadata; running it again reproduces [`RunOutput::digest`].
    pub config: String,
}

impl RunOutput {
    /// What the run records about itself (the MCAP Metadata record `evtraction`): `scenario`,
    /// `config` (the effective TOML), `engine_version`, `git_commit` (of the engine's build,
    /// `unknown` outside a git checkout) and `trace_sha256`.
    pub fn metadata(&self) -> std::collections::BTreeMap<String, String> {
        [
            ("scenario", self.scenario.as_str()),
            ("config", self.config.as_str()),
            ("engine_version", crate::VERSION),
            ("git_commit", crate::GIT_COMMIT),
            ("trace_sha256", self.digest.as_str()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
    }

    pub(crate) fn new<M: Serialize + std::fmt::Display>(
        scenario: &str,
        m: &M,
        trace: Trace,
        digest: String,
        config: String,
    ) -> Self {
        Self {
            config,
            scenario: scenario.into(),
            metrics: serde_json::to_value(m).expect("metrics serialise"),
            metrics_json: serde_json::to_string_pretty(m).expect("metrics serialise") + "\n",
            summary: m.to_string(),
            trace,
            digest,
        }
    }
}

/// Effective config of scenario `name` as TOML (for `--print-config` and Python).
pub fn effective_config(name: &str, toml_text: &str, overrides: &Overrides) -> Result<String> {
    find(name)?.effective_config(toml_text, overrides)
}

/// Runs scenario `name` with a TOML config text (may be empty) and dotted overrides.
pub fn run(name: &str, toml_text: &str, overrides: &Overrides) -> Result<RunOutput> {
    find(name)?.run(toml_text, overrides, None)
}

/// As [`run`], with a DTNC weights document (JSON) replacing the committed network (`test1` only).
pub fn run_with_weights(
    name: &str,
    toml_text: &str,
    overrides: &Overrides,
    weights_json: Option<&str>,
) -> Result<RunOutput> {
    find(name)?.run(toml_text, overrides, weights_json)
}

fn test1_config(text: &str, ov: &Overrides) -> Result<String> {
    let c: Test1Config = config::load_test1(text, ov)?;
    c.validate()?;
    Ok(config::to_toml(&c))
}

fn test1_run(text: &str, ov: &Overrides, weights: Option<&str>, stream: Option<&str>) -> Result<RunOutput> {
    test1_like("test1", config::load_test1(text, ov)?, weights, stream)
}

/// Runs a Test 1 config `c` as scenario `name` (`test1`, `test1-fw`).
fn test1_like(
    name: &'static str,
    c: Test1Config,
    weights: Option<&str>,
    stream: Option<&str>,
) -> Result<RunOutput> {
    let net = weights.map(crate::models::parse).transpose()?;
    let config = config::to_toml(&c);
    let (mut m, trace) = test1::run_for_outputs(c, net, stream)?;
    m.scenario = name;
    let digest = m.trace_sha256.clone();
    Ok(RunOutput::new(name, &m, trace, digest, config))
}

fn test1_fw_config(text: &str, ov: &Overrides) -> Result<String> {
    let c = load_test1_fw(text, ov)?;
    c.validate()?;
    Ok(config::to_toml(&c))
}

/// A `test1-fw` config: the text and overrides over [`crate::field_weakening::test1_fw_defaults`].
pub fn load_test1_fw(text: &str, ov: &Overrides) -> Result<Test1Config> {
    config::load_test1_over(&crate::field_weakening::test1_fw_defaults(), text, ov)
}

fn test1_fw_run(
    text: &str,
    ov: &Overrides,
    weights: Option<&str>,
    stream: Option<&str>,
) -> Result<RunOutput> {
    test1_like("test1-fw", load_test1_fw(text, ov)?, weights, stream)
}

fn test2_config(text: &str, ov: &Overrides) -> Result<String> {
    let c = test2::load_config(text, ov)?;
    c.validate()?;
    Ok(config::to_toml(&c))
}

fn test2_run(text: &str, ov: &Overrides, _: Option<&str>, stream: Option<&str>) -> Result<RunOutput> {
    let c = test2::load_config(text, ov)?;
    let config = config::to_toml(&c);
    let (m, trace) = test2::run_for_outputs(c, stream)?;
    let digest = m.trace_sha256.clone();
    Ok(RunOutput::new("test2", &m, trace, digest, config))
}

/// Reads an open-loop config. The run has no controller, so a `[control]` table or a `control.*`
/// override (`control.precision = "f32"` included) is refused, naming the key, rather than reported
/// as an unknown section.
fn open_loop_load(text: &str, ov: &Overrides) -> Result<open_loop::OpenLoopConfig> {
    let in_overrides =
        ov.iter().map(|(k, _)| k.as_str()).find(|k| *k == "control" || k.starts_with("control."));
    let in_text = || {
        let t: toml::Table = text.parse().ok()?;
        let c = t.get("control")?;
        Some(match c.as_table().and_then(|c| c.keys().next()) {
            Some(k) => format!("control.{k}"),
            None => "control".to_string(),
        })
    };
    if let Some(key) = in_overrides.map(str::to_string).or_else(in_text) {
        return Err(config_err(
            &key,
            "the open-loop run has no controller (a constant dq voltage drives the plant): \
             no control setting applies, control.precision included",
        ));
    }
    config::load_toml(text, ov)
}

fn open_loop_config(text: &str, ov: &Overrides) -> Result<String> {
    let c = open_loop_load(text, ov)?;
    c.validate()?;
    Ok(config::to_toml(&c))
}

fn open_loop_run(text: &str, ov: &Overrides, _: Option<&str>, _: Option<&str>) -> Result<RunOutput> {
    let c = open_loop_load(text, ov)?;
    let rows = open_loop::run(&c)?;
    let mut trace = Trace::new(open_loop::SIGNALS.to_vec(), 1);
    for r in &rows {
        trace.record((r[0] * 1e9 + 0.5) as u64, r);
    }
    let digest = trace.digest();
    let m =
        open_loop::OpenLoopMetrics { scenario: "open-loop", rows: rows.len(), trace_sha256: digest.clone() };
    Ok(RunOutput::new("open-loop", &m, trace, digest, config::to_toml(&c)))
}
