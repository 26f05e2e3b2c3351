//! The DTNC training set (spec motor-control §7.2): conventional DTC with `Classic` zero vectors,
//! sensored, logged at every control step as (e_T, e_ψ, θ_s) → S(k), balanced per
//! (sector, c_ψ, c_T) cell.

use crate::config::{ControllerKind, SpeedSource, Test1Config};
use crate::error::{Result, config_err};
use crate::test1::Test1Sim;
use dtc::ZeroVectorMode;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// One source run: Test 1 with this speed target and load profile.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceRun {
    /// Speed target Ω* [rad/s].
    pub speed_ref_rad_s: f64,
    /// Load before the step [N·m].
    pub load_initial_nm: f64,
    /// Load after the step [N·m].
    pub load_final_nm: f64,
}

/// Data-set recipe.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DatasetSpec {
    /// Runs: Test 1 itself, a speed sweep 100–500 rad/s and a torque sweep 5–60 N·m (spec §7.2).
    pub runs: Vec<SourceRun>,
    /// Duration of each run [s]. Default 0.6.
    pub t_end_s: f64,
    /// Load step time of each run [s]. Default 0.3.
    pub load_step_s: f64,
    /// At most this many samples per (sector, c_ψ, c_T) cell. Default 2000.
    pub max_per_cell: usize,
}

impl Default for DatasetSpec {
    fn default() -> Self {
        let r = |w, a, b| SourceRun { speed_ref_rad_s: w, load_initial_nm: a, load_final_nm: b };
        Self {
            runs: vec![
                r(400.0, 15.0, 20.0),
                r(100.0, 15.0, 20.0),
                r(200.0, 15.0, 20.0),
                r(300.0, 15.0, 20.0),
                r(500.0, 15.0, 20.0),
                r(400.0, 5.0, 10.0),
                r(400.0, 30.0, 40.0),
                r(300.0, 50.0, 60.0),
            ],
            t_end_s: 0.6,
            load_step_s: 0.3,
            max_per_cell: 2000,
        }
    }
}

/// The balanced data set.
#[derive(Clone, Debug)]
pub struct Dataset {
    /// (e_T [N·m], e_ψ [Wb], θ_s [rad]).
    pub inputs: Vec<[f64; 3]>,
    /// (S_a, S_b, S_c) as 0/1.
    pub labels: Vec<[f64; 3]>,
    /// Samples logged before balancing.
    pub raw_samples: usize,
    /// sha256 of inputs and labels (little-endian f64, row by row).
    pub digest: String,
}

/// Runs the source simulations and balances the samples.
pub fn generate(base: &Test1Config, spec: &DatasetSpec) -> Result<Dataset> {
    if spec.runs.is_empty() {
        return Err(config_err("dataset.runs", "must not be empty"));
    }
    if spec.max_per_cell == 0 {
        return Err(config_err("dataset.max_per_cell", "must be >= 1"));
    }
    // cells[(sector-1)*6 + c_psi*3 + (c_t+1)]
    let mut cells: Vec<Vec<([f64; 3], [f64; 3])>> = vec![Vec::new(); 36];
    let mut raw = 0;
    for run in &spec.runs {
        let mut cfg = base.clone();
        cfg.control.controller = ControllerKind::Dtc;
        cfg.control.speed_source = SpeedSource::Encoder;
        cfg.control.zero_vector = ZeroVectorMode::Classic;
        cfg.scenario.speed_ref_rad_s = run.speed_ref_rad_s;
        cfg.scenario.load_initial_nm = run.load_initial_nm;
        cfg.scenario.load_final_nm = run.load_final_nm;
        cfg.scenario.t_end_s = spec.t_end_s;
        cfg.scenario.load_step_s = spec.load_step_s;
        cfg.scenario.window_pre_s = [0.0, spec.load_step_s];
        cfg.scenario.window_post_s = [spec.load_step_s, spec.t_end_s];
        cfg.output.decimation = 1 << 40;
        let mut sim = Test1Sim::new(cfg)?;
        for _ in 0..sim.steps_total() {
            sim.step()?;
            let d = sim.last_decision();
            let (c_psi, c_t) = sim.comparator_states().expect("table in use");
            let e_t = d.torque_ref - d.estimate.torque;
            let e_psi = d.flux_ref - d.estimate.magnitude;
            let theta = d.estimate.angle;
            let sector = dtc::sector::sector(theta);
            let s = d.switch;
            let label = [s.a() as u8 as f64, s.b() as u8 as f64, s.c() as u8 as f64];
            cells[(sector as usize - 1) * 6 + c_psi as usize * 3 + (c_t + 1) as usize]
                .push(([e_t, e_psi, theta], label));
            raw += 1;
        }
    }
    let (mut inputs, mut labels) = (Vec::new(), Vec::new());
    for cell in &cells {
        let n = cell.len();
        let take = n.min(spec.max_per_cell);
        for i in 0..take {
            // Uniform deterministic subsample: index ⌊i·n/take⌋.
            let (x, y) = cell[i * n / take];
            inputs.push(x);
            labels.push(y);
        }
    }
    let mut ds = Dataset::from_arrays(inputs, labels)?;
    ds.raw_samples = raw;
    Ok(ds)
}

impl Dataset {
    /// A data set from given samples (e.g. built in Python); validates shapes, finiteness and 0/1
    /// labels, and computes the digest.
    pub fn from_arrays(inputs: Vec<[f64; 3]>, labels: Vec<[f64; 3]>) -> Result<Self> {
        if inputs.len() != labels.len() {
            return Err(config_err(
                "dataset",
                format!("{} inputs but {} labels", inputs.len(), labels.len()),
            ));
        }
        if inputs.is_empty() {
            return Err(config_err("dataset", "is empty"));
        }
        if let Some(i) = inputs.iter().position(|x| x.iter().any(|v| !v.is_finite())) {
            return Err(config_err("dataset.inputs", format!("row {i} is not finite")));
        }
        if let Some(i) = labels.iter().position(|y| y.iter().any(|v| *v != 0.0 && *v != 1.0)) {
            return Err(config_err("dataset.labels", format!("row {i}: labels must be 0 or 1")));
        }
        let mut h = Sha256::new();
        for (x, y) in inputs.iter().zip(&labels) {
            for v in x.iter().chain(y) {
                h.update(v.to_le_bytes());
            }
        }
        let digest = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
        Ok(Dataset { raw_samples: inputs.len(), inputs, labels, digest })
    }
}
