//! Parallel parameter sweeps: a grid of overrides over one scenario, run across threads (rayon).
//! Every case is an independent deterministic run, so the results (and their digests) do not
//! depend on the thread count; rows come back in grid order.

use crate::error::{EngineError, Result, config_err};
use crate::limits::{self, Limits};
use crate::scenario;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A sweep: `scenario`, a `[base]` config and a `[grid]` of dotted keys → value lists.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    /// Scenario name (`test1`, `test2`, …).
    pub scenario: String,
    /// Base config (TOML text of the scenario's format).
    pub base: String,
    /// Grid axes in key order (sorted, so the case order is deterministic).
    pub grid: BTreeMap<String, Vec<toml::Value>>,
    /// Caps on the sweep and on each case (the sweep file's `[limits]`).
    pub limits: Limits,
}

impl SweepSpec {
    /// Parses a sweep file:
    /// ```toml
    /// scenario = "test1"
    /// [base.control]
    /// speed_source = "encoder"
    /// [grid]
    /// "control.torque_band_nm" = [0.25, 0.5]
    /// "control.controller" = ["dtc", "dtnc"]
    /// [limits]
    /// max_cases = 100
    /// ```
    pub fn from_toml(text: &str) -> Result<Self> {
        let mut t: toml::Table =
            text.parse().map_err(|e: toml::de::Error| EngineError::parse(e.to_string()))?;
        let scenario = match t.remove("scenario") {
            Some(toml::Value::String(s)) => s,
            _ => return Err(config_err("scenario", "a sweep needs `scenario = \"<name>\"`")),
        };
        if let Err(e) = scenario::find(&scenario) {
            return Err(config_err("scenario", e.to_string()));
        }
        let base = match t.remove("base") {
            Some(toml::Value::Table(b)) => toml::to_string(&b).expect("table"),
            None => String::new(),
            Some(_) => return Err(config_err("base", "must be a table")),
        };
        let mut grid = BTreeMap::new();
        match t.remove("grid") {
            Some(toml::Value::Table(g)) => {
                for (k, v) in g {
                    match v {
                        toml::Value::Array(a) if !a.is_empty() => {
                            grid.insert(k, a);
                        }
                        _ => return Err(config_err(&format!("grid.{k}"), "must be a non-empty array")),
                    }
                }
            }
            None => {}
            Some(_) => return Err(config_err("grid", "must be a table")),
        }
        let limits = match t.remove("limits") {
            Some(toml::Value::Table(l)) => limits::over(Limits::default(), l)?,
            None => Limits::default(),
            Some(_) => return Err(config_err("limits", "must be a table")),
        };
        if let Some(k) = t.keys().next() {
            return Err(config_err(k, "unknown sweep key (scenario, base, grid, limits)"));
        }
        Ok(Self { scenario, base, grid, limits })
    }

    /// The number of cases (the product of the axis lengths), without expanding them.
    pub fn case_count(&self) -> u128 {
        self.grid.values().fold(1u128, |n, v| n.saturating_mul(v.len() as u128))
    }

    /// Validates the whole sweep before any case runs and returns the case count: at most
    /// [`Limits::max_cases`] cases; the base config valid; every case's config valid (an unknown
    /// key, a wrong type, an invalid value or combination refused with the grid key and value
    /// named) and within [`Limits::max_steps`]/[`Limits::max_trace_mb`]. Shells that expand a
    /// sweep themselves call this first.
    pub fn validate(&self) -> Result<usize> {
        limits::check_cases(self.case_count(), &self.limits)?;
        scenario::effective_config(&self.scenario, &self.base, &[])
            .map_err(|e| config_err("base", e.to_string()))?;
        let cases = self.cases();
        for (i, ov) in cases.iter().enumerate() {
            let named = |e: EngineError| {
                let vals: Vec<String> = ov.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                let field = e.field().map_or_else(|| "grid".to_string(), |f| format!("grid.{f}"));
                config_err(&field, format!("case {i} ({}): {e}", vals.join(", ")))
            };
            scenario::effective_config(&self.scenario, &self.base, ov).map_err(named)?;
            limits::check(&self.scenario, &self.base, ov, &self.limits).map_err(named)?;
        }
        Ok(cases.len())
    }

    /// The cases: every combination of the grid values (last key fastest).
    pub fn cases(&self) -> Vec<Vec<(String, toml::Value)>> {
        let mut cases = vec![Vec::new()];
        for (k, vals) in &self.grid {
            let mut next = Vec::with_capacity(cases.len() * vals.len());
            for c in &cases {
                for v in vals {
                    let mut c2: Vec<(String, toml::Value)> = c.clone();
                    c2.push((k.clone(), v.clone()));
                    next.push(c2);
                }
            }
            cases = next;
        }
        cases
    }
}

/// One row of the result table.
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    /// Case index in grid order.
    pub case: usize,
    /// The overrides of this case.
    pub overrides: BTreeMap<String, serde_json::Value>,
    /// Trace digest, if the run finished.
    pub trace_sha256: Option<String>,
    /// The run's metrics, if it finished.
    pub metrics: Option<serde_json::Value>,
    /// The error, if it did not (e.g. divergence).
    pub error: Option<String>,
}

/// Runs every case on `threads` worker threads (0 = all cores), reporting progress.
pub fn run(
    spec: &SweepSpec,
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<SweepRow>> {
    // Validate the whole grid first, so a typo is one clear error before any case runs.
    spec.validate()?;
    let cases = spec.cases();
    let n = cases.len();
    let done = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| config_err("threads", e.to_string()))?;
    let rows = pool.install(|| {
        cases
            .par_iter()
            .enumerate()
            .map(|(i, ov)| {
                let r = scenario::run(&spec.scenario, &spec.base, ov);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, n);
                let overrides = ov
                    .iter()
                    .map(|(k, v)| (k.clone(), serde_json::to_value(v).unwrap_or_default()))
                    .collect();
                match r {
                    Ok(o) => SweepRow {
                        case: i,
                        overrides,
                        trace_sha256: Some(o.digest),
                        metrics: Some(o.metrics),
                        error: None,
                    },
                    Err(e) => SweepRow {
                        case: i,
                        overrides,
                        trace_sha256: None,
                        metrics: None,
                        error: Some(e.to_string()),
                    },
                }
            })
            .collect::<Vec<_>>()
    });
    Ok(rows)
}

/// Flattens numeric metric leaves to `a.b.c` columns.
fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                flatten(&if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") }, x, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                flatten(&format!("{prefix}.{i}"), x, out);
            }
        }
        serde_json::Value::Number(n) => {
            out.insert(prefix.to_string(), n.to_string());
        }
        serde_json::Value::String(s) => {
            out.insert(prefix.to_string(), s.clone());
        }
        serde_json::Value::Bool(b) => {
            out.insert(prefix.to_string(), b.to_string());
        }
        serde_json::Value::Null => {}
    }
}

/// A CSV cell of an override value: a string as itself (quoted once by the CSV escaping when
/// needed, never as JSON text), anything else as its JSON text.
fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The result table as CSV: case, overrides, digest, error, then every metric leaf.
pub fn to_csv(rows: &[SweepRow]) -> String {
    let flat: Vec<BTreeMap<String, String>> = rows
        .iter()
        .map(|r| {
            let mut m = BTreeMap::new();
            if let Some(x) = &r.metrics {
                flatten("", x, &mut m);
            }
            m
        })
        .collect();
    let mut cols: Vec<String> = flat.iter().flat_map(|m| m.keys().cloned()).collect();
    cols.sort();
    cols.dedup();
    cols.retain(|c| c != "trace_sha256");
    let ov_keys: Vec<String> =
        rows.first().map(|r| r.overrides.keys().cloned().collect()).unwrap_or_default();
    let esc = |s: &str| {
        if s.contains([',', '"', '\n', '\r']) {
            format!("\"{}\"", s.replace('"', "\"\""))
        } else {
            s.to_string()
        }
    };
    let mut s = String::new();
    let mut header = vec!["case".to_string()];
    header.extend(ov_keys.iter().cloned());
    header.extend(["trace_sha256".to_string(), "error".to_string()]);
    header.extend(cols.iter().cloned());
    s.push_str(&header.iter().map(|h| esc(h)).collect::<Vec<_>>().join(","));
    s.push('\n');
    for (r, m) in rows.iter().zip(&flat) {
        let mut line = vec![r.case.to_string()];
        line.extend(ov_keys.iter().map(|k| esc(&r.overrides.get(k).map(cell).unwrap_or_default())));
        line.push(r.trace_sha256.clone().unwrap_or_default());
        line.push(esc(r.error.as_deref().unwrap_or("")));
        line.extend(cols.iter().map(|c| esc(m.get(c).map(String::as_str).unwrap_or(""))));
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}
