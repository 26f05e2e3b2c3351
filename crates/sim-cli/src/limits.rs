//! Limits on work: a run whose size is absurd (10⁹ control steps, a trace larger than memory,
//! a sweep of 10⁶ cases) is refused before it starts, with the figure, the cap and how to raise
//! it. The caps come from a `[limits]` section (of a scenario config or a sweep file) or from the
//! CLI's `--max-steps`, `--max-trace-mb` and `--max-cases`.
//!
//! The defaults allow every scenario and documented long run the project ships: the 200 s Test 2
//! (10⁷ control steps), a 1000 s Test 1 (5·10⁷), the open-loop reference runs.

use crate::config::Test1Config;
use crate::error::{EngineError, Result, config_err};
use crate::open_loop::OpenLoopConfig;
use serde::{Deserialize, Serialize};

/// Caps on the size of a run or a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Most simulation steps of one run: control steps (Test 1, Test 2) or plant integration
    /// steps (open-loop). Default 5·10⁷.
    pub max_steps: u64,
    /// Most memory for the kept (decimated) trace of one run [MiB]. Default 4096.
    pub max_trace_mb: u64,
    /// Most cases of one sweep. Default 10 000.
    pub max_cases: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Self { max_steps: 50_000_000, max_trace_mb: 4096, max_cases: 10_000 }
    }
}

/// The size of one run, estimated from its config before it starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// Simulation steps (see [`Limits::max_steps`]).
    pub steps: u64,
    /// Rows the trace keeps (after decimation).
    pub trace_rows: u64,
    /// Memory of the kept trace: rows × (columns × 8 + 8) [bytes].
    pub trace_bytes: u64,
}

/// `n / d` rounded up, saturating, for finite non-negative `n` and positive `d`; `u64::MAX`
/// otherwise (so an absurd value is refused, never wrapped).
fn count(n: f64, d: f64) -> u64 {
    let q = n / d;
    if q.is_finite() && q >= 0.0 && q < u64::MAX as f64 {
        libm::ceil(q - 1e-9).max(0.0) as u64
    } else {
        u64::MAX
    }
}

fn trace_estimate(steps: u64, decimation: u64, columns: usize) -> (u64, u64) {
    let rows = steps / decimation.max(1) + 1;
    (rows, rows.saturating_mul(columns as u64 * 8 + 8))
}

impl Estimate {
    /// Test 1: t_end / T_s control steps, every `output.decimation`-th kept.
    pub fn test1(c: &Test1Config) -> Self {
        let steps = count(c.scenario.t_end_s, c.control.control_period_s);
        let (trace_rows, trace_bytes) =
            trace_estimate(steps, c.output.decimation, crate::test1::SIGNALS.len());
        Self { steps, trace_rows, trace_bytes }
    }

    /// Test 2: t_end / T_s control steps, every `output.decimation`-th kept.
    pub fn test2(c: &crate::test2::Test2Config) -> Self {
        let steps = count(c.scenario.t_end_s, c.control.control_period_s);
        let (trace_rows, trace_bytes) = trace_estimate(steps, c.output.decimation, crate::test2::N_COLS);
        Self { steps, trace_rows, trace_bytes }
    }

    /// Open loop: t_end / dt rows, ⌈dt / h⌉ RK4 steps each; every row kept (4 columns).
    pub fn open_loop(c: &OpenLoopConfig) -> Self {
        let rows = count(c.t_end_s, c.dt_s).saturating_add(1);
        let sub = count(c.dt_s, c.h_s).max(1);
        Self {
            steps: rows.saturating_mul(sub),
            trace_rows: rows,
            trace_bytes: rows.saturating_mul(4 * 8 + 8),
        }
    }

    /// Refuses the run if it exceeds `limits`, saying by how much and how to allow it.
    pub fn check(&self, limits: &Limits) -> Result<()> {
        if self.steps > limits.max_steps {
            return Err(EngineError::Limit {
                what: "steps",
                message: format!(
                    "the run needs {} simulation steps, more than the limit of {}; shorten the run or \
                     lengthen the step, or raise the limit (`--max-steps N` or `[limits] max_steps = N`)",
                    self.steps, limits.max_steps
                ),
            });
        }
        let cap = limits.max_trace_mb.saturating_mul(1 << 20);
        if self.trace_bytes > cap {
            return Err(EngineError::Limit {
                what: "trace memory",
                message: format!(
                    "the kept trace needs about {} MiB ({} rows), more than the limit of {} MiB; raise \
                     `output.decimation`, shorten the run, or raise the limit (`--max-trace-mb N` or \
                     `[limits] max_trace_mb = N`)",
                    self.trace_bytes >> 20,
                    self.trace_rows,
                    limits.max_trace_mb
                ),
            });
        }
        Ok(())
    }
}

/// The estimate of a registry scenario's run from its config text and overrides (the config is
/// loaded as the run would load it; an invalid config is the run's own error).
pub fn estimate(scenario: &str, text: &str, overrides: &[(String, toml::Value)]) -> Result<Estimate> {
    match scenario {
        "test1" => Ok(Estimate::test1(&crate::config::load_test1(text, overrides)?)),
        "test1-fw" => Ok(Estimate::test1(&crate::scenario::load_test1_fw(text, overrides)?)),
        "test2" => Ok(Estimate::test2(&crate::test2::load_config(text, overrides)?)),
        "open-loop" => Ok(Estimate::open_loop(&crate::config::load_toml(text, overrides)?)),
        other => Err(EngineError::UnknownScenario { name: other.to_string() }),
    }
}

/// Refuses a run of `scenario` that exceeds `limits` (see [`Estimate::check`]).
pub fn check(
    scenario: &str,
    text: &str,
    overrides: &[(String, toml::Value)],
    limits: &Limits,
) -> Result<Estimate> {
    let e = estimate(scenario, text, overrides)?;
    e.check(limits)?;
    Ok(e)
}

/// Refuses a sweep of more than [`Limits::max_cases`] cases.
pub fn check_cases(n: u128, limits: &Limits) -> Result<()> {
    if n > limits.max_cases as u128 {
        return Err(EngineError::Limit {
            what: "cases",
            message: format!(
                "the sweep has {n} cases, more than the limit of {}; shrink the grid or raise the limit \
                 (`--max-cases N` or `[limits] max_cases = N` in the sweep file)",
                limits.max_cases
            ),
        });
    }
    Ok(())
}

/// Dotted overrides, owned.
pub type Overrides = Vec<(String, toml::Value)>;

/// Splits a `[limits]` section (and `limits.*` overrides) off a config: returns the config text
/// without it, the remaining overrides and the limits (over `base`).
pub fn split(
    text: &str,
    overrides: &[(String, toml::Value)],
    base: Limits,
) -> Result<(String, Overrides, Limits)> {
    let mut table: toml::Table =
        text.parse().map_err(|e: toml::de::Error| EngineError::parse(e.to_string()))?;
    let mut section = match table.remove("limits") {
        Some(toml::Value::Table(t)) => t,
        None => toml::Table::new(),
        Some(_) => return Err(config_err("limits", "must be a table")),
    };
    let mut rest = Vec::new();
    for (k, v) in overrides {
        match k.strip_prefix("limits.") {
            Some(field) => {
                section.insert(field.to_string(), v.clone());
            }
            None => rest.push((k.clone(), v.clone())),
        }
    }
    let limits = over(base, section)?;
    let text = if table.is_empty() { String::new() } else { toml::to_string(&table).expect("a table") };
    Ok((text, rest, limits))
}

/// `section` (fields of [`Limits`]) layered over `base`.
pub fn over(base: Limits, section: toml::Table) -> Result<Limits> {
    let toml::Value::Table(mut t) = toml::Value::try_from(base).expect("limits serialise") else {
        unreachable!("a struct serialises to a table")
    };
    for (k, v) in section {
        t.insert(k, v);
    }
    let l: Limits = toml::Value::Table(t).try_into().map_err(|e: toml::de::Error| {
        EngineError::parse(format!("{e}").replace("in `", "in `limits.").trim().to_string())
    })?;
    Ok(l)
}

/// The worker-thread count of a sweep: `requested` (0 = every core), capped at 4 × the cores;
/// the second value is a warning when the request was capped.
pub fn threads(requested: usize) -> (usize, Option<String>) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let cap = 4 * cores;
    if requested == 0 {
        (cores, None)
    } else if requested > cap {
        (cap, Some(format!("--threads {requested} capped at {cap} (4 × {cores} cores)")))
    } else {
        (requested, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_runs_are_allowed_and_absurd_ones_refused() {
        let l = Limits::default();
        check("test1", "", &[], &l).unwrap();
        check("test2", "[scenario]\nt_end_s = 200.0\n", &[], &l).unwrap();
        check("test1", "[scenario]\nt_end_s = 1000.0\n", &[], &l).unwrap();
        let e = check("test1", "[control]\ncontrol_period_s = 1e-9\n", &[], &l).unwrap_err().to_string();
        assert!(e.contains("1000000000 simulation steps") && e.contains("--max-steps"), "{e}");
        let e = check("open-loop", "t_end_s = 1e4\ndt_s = 1e-3\n", &[], &l).unwrap_err().to_string();
        assert!(e.contains("2000000200 simulation steps"), "{e}");
        let e = check("test1", "[output]\ndecimation = 1\n[scenario]\nt_end_s = 1000.0\n", &[], &l)
            .unwrap_err()
            .to_string();
        assert!(e.contains("MiB") && e.contains("output.decimation"), "{e}");
        let raised = Limits { max_steps: 2_000_000_000, ..l };
        check("test1", "[control]\ncontrol_period_s = 5e-7\n", &[], &raised).unwrap();
        assert!(check_cases(1_000_000, &l).unwrap_err().to_string().contains("--max-cases"));
        check_cases(10_000, &l).unwrap();
    }

    #[test]
    fn a_limits_section_and_overrides_are_split_off() {
        let ov = vec![("limits.max_cases".to_string(), toml::Value::Integer(5))];
        let (text, rest, l) =
            split("[limits]\nmax_steps = 7\n[scenario]\nt_end_s = 0.1\n", &ov, Limits::default()).unwrap();
        assert_eq!((l.max_steps, l.max_cases, l.max_trace_mb), (7, 5, 4096));
        assert!(rest.is_empty() && !text.contains("limits") && text.contains("t_end_s"));
        let e = split("[limits]\nbogus = 1\n", &[], Limits::default()).unwrap_err().to_string();
        assert!(e.contains("bogus"), "{e}");
        assert!(split("[limits]\nmax_steps = -1\n", &[], Limits::default()).is_err());
    }

    #[test]
    fn threads_are_capped_with_a_warning() {
        let (n, w) = threads(1_000_000);
        assert!(n <= 4 * std::thread::available_parallelism().unwrap().get());
        assert!(w.unwrap().contains("capped"));
        assert_eq!(threads(1), (1, None));
        assert!(threads(0).0 >= 1);
    }
}
