//! Monte-Carlo sweeps: seeded draws over any config field (the `[samples]` table of a sweep
//! file), combined with the `[grid]`, and an explicit list of cases run across threads.
//!
//! Every draw comes from a counter-based generator: the value of field `k` in draw `s` is a pure
//! function of `(seed, s, k)` (three rounds of the splitmix64 finaliser over the seed, the draw
//! index and a hash of the field name). So one seed fixes every draw whatever runs the cases —
//! the rayon pool of `sim-cli sweep`, a Dask cluster through the Python package — and however
//! they are batched; adding a field to `[samples]` does not change the draws of the others.
//!
//! A sweep file with samples:
//! ```toml
//! scenario = "test1"
//! [grid]
//! "control.speed_source" = ["encoder", "mras"]
//! [samples]
//! n = 1000            # draws per grid case
//! seed = 1
//! [samples.fields]
//! "control.model_scale.rs" = { dist = "uniform", low = 0.9, high = 1.1 }
//! "motor.rs_ohm" = { dist = "normal", mean = 0.0172, std = 0.0005 }
//! "motor.ld_h" = { dist = "tolerance", rel = 0.1 }   # nominal ×(1 ± 0.1), nominal from the config
//! ```
//! Case `g·n + s` is grid case `g` with draw `s`: every grid case sees the same `n` draws
//! (common random numbers), so grid cases are compared on the same perturbations.

use crate::error::{EngineError, Result, config_err};
use crate::limits;
use crate::scenario;
use crate::sweep::{SweepRow, SweepSpec};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The distribution of one sampled field.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Uniform in `[low, high]` (field units).
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound (≥ `low`).
        high: f64,
    },
    /// Gaussian (Box–Muller over two counter draws).
    Normal {
        /// Mean (field units).
        mean: f64,
        /// Standard deviation (field units, ≥ 0).
        std: f64,
    },
    /// Uniform in `nominal·[1 − rel, 1 + rel]`; `nominal` defaults to the field's value in the
    /// case's effective config (base plus grid overrides).
    Tolerance {
        /// Relative half-width (0.1 = ±10 %).
        rel: f64,
        /// Nominal value; absent → taken from the config.
        #[serde(default)]
        nominal: Option<f64>,
    },
}

/// The `[samples]` table: `n` seeded draws of the fields.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplesSpec {
    /// Draws per grid case (≥ 1).
    pub n: usize,
    /// Seed of every draw. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Dotted config field → distribution (sorted by name).
    pub fields: BTreeMap<String, Distribution>,
}

fn default_seed() -> u64 {
    1
}

impl SamplesSpec {
    /// Checks the table: `n ≥ 1`, at least one field, finite parameters, `low ≤ high`,
    /// `std ≥ 0`, `0 ≤ rel`.
    pub fn validate(&self) -> Result<()> {
        if self.n == 0 {
            return Err(config_err("samples.n", "must be at least 1"));
        }
        if self.fields.is_empty() {
            return Err(config_err("samples.fields", "needs at least one field"));
        }
        for (k, d) in &self.fields {
            let field = format!("samples.fields.{k}");
            let ok = match *d {
                Distribution::Uniform { low, high } => low.is_finite() && high.is_finite() && low <= high,
                Distribution::Normal { mean, std } => mean.is_finite() && std.is_finite() && std >= 0.0,
                Distribution::Tolerance { rel, nominal } => {
                    rel.is_finite() && rel >= 0.0 && nominal.is_none_or(f64::is_finite)
                }
            };
            if !ok {
                return Err(config_err(
                    &field,
                    "needs finite parameters with low ≤ high (uniform), std ≥ 0 (normal), rel ≥ 0 (tolerance)",
                ));
            }
            if k.split('.').any(str::is_empty) {
                return Err(config_err(&field, "malformed field name"));
            }
        }
        Ok(())
    }

    /// The value of `field` (distributed as `d`, nominal `nominal` for a tolerance) in draw `draw`.
    pub fn draw(&self, field: &str, d: Distribution, draw: u64, nominal: f64) -> f64 {
        let stream = fnv1a(field.as_bytes());
        let u = unit(self.seed, draw, stream.wrapping_mul(2));
        match d {
            Distribution::Uniform { low, high } => low + (high - low) * u,
            Distribution::Tolerance { rel, nominal: n } => {
                n.unwrap_or(nominal) * (1.0 + rel * (2.0 * u - 1.0))
            }
            Distribution::Normal { mean, std } => {
                let u2 = unit(self.seed, draw, stream.wrapping_mul(2).wrapping_add(1));
                let r = numerics::gateway::sqrt(-2.0 * libm::log(u));
                mean + std * r * numerics::gateway::cos(core::f64::consts::TAU * u2)
            }
        }
    }
}

/// splitmix64's finaliser (a bijection of u64 with full avalanche).
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The counter-based generator: a uniform in the open interval (0, 1) from `(seed, draw, stream)`.
pub fn unit(seed: u64, draw: u64, stream: u64) -> f64 {
    const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;
    let k = mix(seed.wrapping_add(GOLDEN));
    let z = mix(mix(k ^ draw.wrapping_mul(GOLDEN)) ^ stream.wrapping_add(GOLDEN));
    ((z >> 11) as f64 + 0.5) * (1.0 / 9_007_199_254_740_992.0)
}

/// FNV-1a of a field name (its stream number).
fn fnv1a(b: &[u8]) -> u64 {
    b.iter().fold(0xCBF2_9CE4_8422_2325, |h, &x| (h ^ u64::from(x)).wrapping_mul(0x0000_0100_0000_01B3))
}

/// A sweep file: the grid sweep of [`SweepSpec`] plus an optional `[samples]` table.
#[derive(Clone, Debug)]
pub struct SweepFile {
    /// Scenario, `[base]` and `[grid]`.
    pub spec: SweepSpec,
    /// The Monte-Carlo draws, if any.
    pub samples: Option<SamplesSpec>,
}

/// One case: its index in the sweep and its dotted overrides (grid values, then draws).
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Case index (`g·n + s` for grid case `g`, draw `s`).
    pub index: usize,
    /// Overrides applied over `[base]`.
    pub overrides: Vec<(String, toml::Value)>,
}

impl SweepFile {
    /// Parses a sweep file: `scenario`, `[base]`, `[grid]` as [`SweepSpec::from_toml`], and
    /// `[samples]` (see the module docs).
    pub fn from_toml(text: &str) -> Result<Self> {
        let mut t: toml::Table =
            text.parse().map_err(|e: toml::de::Error| EngineError::parse(e.to_string()))?;
        let samples = match t.remove("samples") {
            None => None,
            Some(v @ toml::Value::Table(_)) => {
                let s: SamplesSpec = v.try_into().map_err(|e: toml::de::Error| {
                    config_err("samples", e.to_string().trim_end().to_string())
                })?;
                s.validate()?;
                Some(s)
            }
            Some(_) => return Err(config_err("samples", "must be a table")),
        };
        let spec = SweepSpec::from_toml(&toml::to_string(&t).expect("a table serialises"))?;
        if let Some(s) = &samples
            && let Some(k) = s.fields.keys().find(|k| spec.grid.contains_key(*k))
        {
            return Err(config_err(&format!("samples.fields.{k}"), "is also a grid axis"));
        }
        Ok(Self { spec, samples })
    }

    /// Number of cases: grid cases × draws.
    pub fn len(&self) -> usize {
        self.spec.cases().len() * self.samples.as_ref().map_or(1, |s| s.n)
    }

    /// Whether the sweep has no case (never: an empty grid is one case).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Validates the whole sweep before any case runs and returns every case: the grid as
    /// [`SweepSpec::validate`] does, the total count (grid cases × draws) within
    /// [`limits::Limits::max_cases`], and each drawn case's config valid and within the step and
    /// trace limits (the offending draw named). Shells call this once, up front; workers that
    /// re-expand a checked file call [`Self::cases`].
    pub fn validate(&self) -> Result<Vec<Case>> {
        let spec = &self.spec;
        let draws = self.samples.as_ref().map_or(1, |s| s.n as u128);
        limits::check_cases(spec.case_count().saturating_mul(draws), &spec.limits)?;
        spec.validate()?;
        let cases = self.cases()?;
        if self.samples.is_some() {
            for c in &cases {
                let named = |e: EngineError| {
                    let vals: Vec<String> = c.overrides.iter().map(|(k, v)| format!("{k} = {v}")).collect();
                    let field = e.field().map_or_else(|| "samples".to_string(), |f| format!("samples.{f}"));
                    config_err(&field, format!("case {} ({}): {e}", c.index, vals.join(", ")))
                };
                scenario::effective_config(&spec.scenario, &spec.base, &c.overrides).map_err(named)?;
                limits::check(&spec.scenario, &spec.base, &c.overrides, &spec.limits).map_err(named)?;
            }
        }
        Ok(cases)
    }

    /// Every case, in index order. Validates the base config (one clear error for a typo) and,
    /// for tolerance fields without a nominal, reads the nominal from each grid case's effective
    /// config (an error if the field is not a number there).
    pub fn cases(&self) -> Result<Vec<Case>> {
        let spec = &self.spec;
        scenario::effective_config(&spec.scenario, &spec.base, &[])?;
        let grid = spec.cases();
        let Some(s) = &self.samples else {
            return Ok(grid
                .into_iter()
                .enumerate()
                .map(|(index, overrides)| Case { index, overrides })
                .collect());
        };
        let mut out = Vec::with_capacity(grid.len() * s.n);
        for (g, gov) in grid.iter().enumerate() {
            let mut nominal = BTreeMap::new();
            for (k, d) in &s.fields {
                if let Distribution::Tolerance { nominal: None, .. } = d {
                    nominal.insert(k.clone(), nominal_of(&spec.scenario, &spec.base, gov, k)?);
                }
            }
            for i in 0..s.n {
                let mut ov = gov.clone();
                for (k, d) in &s.fields {
                    let x = s.draw(k, *d, i as u64, nominal.get(k).copied().unwrap_or(0.0));
                    ov.push((k.clone(), toml::Value::Float(x)));
                }
                out.push(Case { index: g * s.n + i, overrides: ov });
            }
        }
        Ok(out)
    }
}

/// The numeric value of dotted `field` in the effective config of `scenario` with `overrides`.
fn nominal_of(scenario_name: &str, base: &str, overrides: &scenario::Overrides, field: &str) -> Result<f64> {
    let text = scenario::effective_config(scenario_name, base, overrides)?;
    let t: toml::Table = text.parse().map_err(|e: toml::de::Error| EngineError::parse(e.to_string()))?;
    let mut cur = &toml::Value::Table(t);
    for p in field.split('.') {
        cur = cur.get(p).ok_or_else(|| {
            config_err(&format!("samples.fields.{field}"), "is not a field of the scenario's config")
        })?;
    }
    match cur {
        toml::Value::Float(x) => Ok(*x),
        toml::Value::Integer(i) => Ok(*i as f64),
        _ => Err(config_err(&format!("samples.fields.{field}"), "a tolerance needs a numeric field")),
    }
}

/// Runs one case (any error — divergence, an invalid value — becomes the row's `error`).
pub fn run_case(scenario_name: &str, base: &str, case: &Case) -> SweepRow {
    let overrides = case
        .overrides
        .iter()
        .map(|(k, v)| (k.clone(), serde_json::to_value(v).unwrap_or_default()))
        .collect();
    match scenario::run(scenario_name, base, &case.overrides) {
        Ok(o) => SweepRow {
            case: case.index,
            overrides,
            trace_sha256: Some(o.digest),
            metrics: Some(o.metrics),
            error: None,
        },
        Err(e) => SweepRow {
            case: case.index,
            overrides,
            trace_sha256: None,
            metrics: None,
            error: Some(e.to_string()),
        },
    }
}

/// Runs `cases` on `threads` worker threads (0 = all cores), reporting progress; rows come back
/// in the order of `cases`. For the cases of a plain grid this is [`crate::sweep::run`].
pub fn run_cases(
    scenario_name: &str,
    base: &str,
    cases: &[Case],
    threads: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<SweepRow>> {
    scenario::effective_config(scenario_name, base, &[])?;
    let n = cases.len();
    let done = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| config_err("threads", e.to_string()))?;
    Ok(pool.install(|| {
        cases
            .par_iter()
            .map(|c| {
                let r = run_case(scenario_name, base, c);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, n);
                r
            })
            .collect()
    }))
}

/// The metric leaves of a row as `a.b.c` → value (numbers, strings, booleans; arrays indexed
/// `a.0`), the metric columns of `sweep.csv`, without the metric `trace_sha256` (a column of its own).
pub fn flat_metrics(v: &serde_json::Value) -> BTreeMap<String, serde_json::Value> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, serde_json::Value>) {
        let key = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
        match v {
            serde_json::Value::Object(m) => m.iter().for_each(|(k, x)| walk(&key(k), x, out)),
            serde_json::Value::Array(a) => {
                a.iter().enumerate().for_each(|(i, x)| walk(&key(&i.to_string()), x, out))
            }
            serde_json::Value::Null => {}
            x => {
                out.insert(prefix.to_string(), x.clone());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk("", v, &mut out);
    out.remove("trace_sha256");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = r#"
scenario = "test1"
[grid]
"control.speed_source" = ["encoder", "mras"]
[samples]
n = 2000
seed = 7
[samples.fields]
"control.model_scale.rs" = { dist = "uniform", low = 0.9, high = 1.1 }
"sensors.current_noise_std_a" = { dist = "normal", mean = 1.0, std = 0.5 }
"motor.ld_h" = { dist = "tolerance", rel = 0.1 }
"#;

    #[test]
    fn draws_are_a_function_of_seed_draw_and_field() {
        let f = SweepFile::from_toml(FILE).unwrap();
        let cases = f.cases().unwrap();
        assert_eq!(cases.len(), 4000);
        assert_eq!(f.len(), 4000);
        // Grid case 1 sees the same draws as grid case 0 (common random numbers).
        let val = |c: &Case, k: &str| c.overrides.iter().find(|(x, _)| x == k).unwrap().1.as_float().unwrap();
        assert_eq!(val(&cases[5], "motor.ld_h"), val(&cases[2005], "motor.ld_h"));
        assert_eq!(cases[2005].overrides[0].1.as_str(), Some("mras"));
        // Moments and bounds.
        let rs: Vec<f64> = cases[..2000].iter().map(|c| val(c, "control.model_scale.rs")).collect();
        assert!(rs.iter().all(|x| (0.9..=1.1).contains(x)));
        let mean = rs.iter().sum::<f64>() / 2000.0;
        assert!((mean - 1.0).abs() < 0.005, "{mean}");
        let nz: Vec<f64> = cases[..2000].iter().map(|c| val(c, "sensors.current_noise_std_a")).collect();
        let m = nz.iter().sum::<f64>() / 2000.0;
        let sd = numerics::gateway::sqrt(nz.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / 2000.0);
        assert!((m - 1.0).abs() < 0.05 && (sd - 0.5).abs() < 0.05, "{m} {sd}");
        let ld0 = crate::config::Test1Config::default().motor.ld_h;
        assert!(cases[..2000].iter().all(|c| (val(c, "motor.ld_h") / ld0 - 1.0).abs() <= 0.1));
        // Another seed gives other draws; the same seed the same bits.
        let g = SweepFile::from_toml(&FILE.replace("seed = 7", "seed = 8")).unwrap().cases().unwrap();
        assert_ne!(val(&g[0], "motor.ld_h"), val(&cases[0], "motor.ld_h"));
        assert_eq!(SweepFile::from_toml(FILE).unwrap().cases().unwrap(), cases);
        // Adding a field leaves the others' draws alone.
        let more = FILE.replace(
            "[samples.fields]",
            "[samples.fields]\n\"motor.lq_h\" = { dist = \"tolerance\", rel = 0.1 }",
        );
        let h = SweepFile::from_toml(&more).unwrap().cases().unwrap();
        assert_eq!(val(&h[9], "motor.ld_h"), val(&cases[9], "motor.ld_h"));
    }

    #[test]
    fn bad_samples_are_named() {
        let e = |s: &str| SweepFile::from_toml(s).unwrap_err().to_string();
        let head = "scenario = \"test1\"\n[samples]\n";
        assert!(
            e(&format!(
                "{head}n = 0\n[samples.fields]\n\"motor.ld_h\" = {{ dist = \"tolerance\", rel = 0.1 }}\n"
            ))
            .contains("samples.n")
        );
        assert!(
            e(&format!(
                "{head}n = 3\n[samples.fields]\nx = {{ dist = \"uniform\", low = 2.0, high = 1.0 }}\n"
            ))
            .contains("samples.fields.x")
        );
        assert!(
            e(&format!("{head}n = 3\n[samples.fields]\nx = {{ dist = \"beta\" }}\n")).contains("samples")
        );
        assert!(e(&format!("{head}n = 3\nbogus = 1\n[samples.fields]\nx = {{ dist = \"normal\", mean = 0.0, std = 1.0 }}\n")).contains("bogus"));
        let f = SweepFile::from_toml(&format!(
            "{head}n = 3\n[samples.fields]\n\"motor.nope\" = {{ dist = \"tolerance\", rel = 0.1 }}\n"
        ))
        .unwrap();
        assert!(f.cases().unwrap_err().to_string().contains("samples.fields.motor.nope"));
        let g = "scenario = \"test1\"\n[grid]\n\"motor.ld_h\" = [0.001]\n[samples]\nn = 2\n[samples.fields]\n\"motor.ld_h\" = { dist = \"tolerance\", rel = 0.1 }\n";
        assert!(e(g).contains("grid axis"));
    }

    #[test]
    fn grid_cases_match_the_grid_sweep() {
        let f =
            SweepFile::from_toml("scenario = \"open-loop\"\n[grid]\n\"speed_mech_rad_s\" = [100.0, 200.0]\n")
                .unwrap();
        let cases = f.cases().unwrap();
        let a = run_cases(&f.spec.scenario, &f.spec.base, &cases, 1, &|_, _| {}).unwrap();
        let b = crate::sweep::run(&f.spec, 2, &|_, _| {}).unwrap();
        let d = |r: &[SweepRow]| r.iter().map(|x| x.trace_sha256.clone()).collect::<Vec<_>>();
        assert_eq!(d(&a), d(&b));
        assert!(a.iter().all(|r| r.trace_sha256.is_some()));
        assert!(!flat_metrics(a[0].metrics.as_ref().unwrap()).contains_key("trace_sha256"));
    }
}
