//! Robustness suite: Test 1 with the controller's model wrong, for each speed source and flux
//! estimator, plus seeded current-sensor noise (spec motor-control §3.1, §5.5).

use crate::config::{SpeedSource, Test1Config};
use crate::error::{EngineError, Result};
use crate::test1;
use dtc::FluxEstimatorKind;
use serde::Serialize;

/// One perturbation of the controller's knowledge or of the sensors.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct Perturbation {
    /// Short label, e.g. `rs x1.1`.
    pub label: &'static str,
    /// R̂_s/R_s.
    pub rs: f64,
    /// L̂_d/L_d.
    pub ld: f64,
    /// L̂_q/L_q.
    pub lq: f64,
    /// Φ̂_f/Φ_f.
    pub flux_pm: f64,
    /// Current-sensor noise σ [A].
    pub noise_std_a: f64,
}

const fn p(label: &'static str, rs: f64, ld: f64, lq: f64, flux_pm: f64, noise_std_a: f64) -> Perturbation {
    Perturbation { label, rs, ld, lq, flux_pm, noise_std_a }
}

/// The suite's perturbations: exact, R_s ×{0.7, 0.9, 1.1, 1.3}, Φ_f ×{0.9, 1.1}, L_q ×{0.8, 1.2},
/// L_d ×{0.8, 1.2}, noise σ = 0.5 A and 2 A.
pub const PERTURBATIONS: [Perturbation; 13] = [
    p("exact", 1.0, 1.0, 1.0, 1.0, 0.0),
    p("rs x0.7", 0.7, 1.0, 1.0, 1.0, 0.0),
    p("rs x0.9", 0.9, 1.0, 1.0, 1.0, 0.0),
    p("rs x1.1", 1.1, 1.0, 1.0, 1.0, 0.0),
    p("rs x1.3", 1.3, 1.0, 1.0, 1.0, 0.0),
    p("flux x0.9", 1.0, 1.0, 1.0, 0.9, 0.0),
    p("flux x1.1", 1.0, 1.0, 1.0, 1.1, 0.0),
    p("lq x0.8", 1.0, 1.0, 0.8, 1.0, 0.0),
    p("lq x1.2", 1.0, 1.0, 1.2, 1.0, 0.0),
    p("ld x0.8", 1.0, 0.8, 1.0, 1.0, 0.0),
    p("ld x1.2", 1.0, 1.2, 1.0, 1.0, 0.0),
    p("noise 0.5 A", 1.0, 1.0, 1.0, 1.0, 0.5),
    p("noise 2 A", 1.0, 1.0, 1.0, 1.0, 2.0),
];

/// Corner of the `Hybrid` estimator used by the suite [rad/s] (spec §3.1 recommendation).
pub const HYBRID_CORNER_RAD_S: f64 = 300.0;

/// The outcome of one case.
#[derive(Clone, Debug, Serialize)]
pub struct CaseResult {
    /// `encoder` or `mras`.
    pub speed_source: SpeedSource,
    /// `pure` or `hybrid`.
    pub flux_estimator: &'static str,
    /// The perturbation.
    pub perturbation: Perturbation,
    /// Speed within 1 % of the target in both windows and no divergence.
    pub held: bool,
    /// Divergence message, if the run stopped.
    pub diverged: Option<String>,
    /// The run's metrics (absent if it diverged).
    pub metrics: Option<test1::Test1Metrics>,
}

/// Runs every case from `base` (normally the default Test 1).
pub fn run(
    base: &Test1Config,
    mut progress: impl FnMut(usize, usize, &CaseResult),
) -> Result<Vec<CaseResult>> {
    let mut out = Vec::new();
    let total = 4 * PERTURBATIONS.len();
    for source in [SpeedSource::Encoder, SpeedSource::Mras] {
        for (est_name, est) in [
            ("pure", FluxEstimatorKind::Pure),
            ("hybrid", FluxEstimatorKind::Hybrid { corner_rad_s: HYBRID_CORNER_RAD_S }),
        ] {
            for pert in PERTURBATIONS {
                let mut cfg = *base;
                cfg.control.speed_source = source;
                cfg.control.flux_estimator = est;
                cfg.control.model_scale = crate::config::ModelScale {
                    rs: pert.rs,
                    ld: pert.ld,
                    lq: pert.lq,
                    flux_pm: pert.flux_pm,
                };
                cfg.sensors.current_noise_std_a = pert.noise_std_a;
                let target = cfg.scenario.speed_ref_rad_s;
                let r = match test1::run(cfg) {
                    Ok((m, _)) => {
                        let ok = |w: &crate::metrics::WindowMetrics| {
                            (w.speed_mean_rad_s - target).abs() <= 0.01 * target.abs()
                        };
                        let held = ok(&m.windows.pre) && ok(&m.windows.post);
                        CaseResult {
                            speed_source: source,
                            flux_estimator: est_name,
                            perturbation: pert,
                            held,
                            diverged: None,
                            metrics: Some(m),
                        }
                    }
                    Err(EngineError::Diverged { t_s, detail, .. }) => CaseResult {
                        speed_source: source,
                        flux_estimator: est_name,
                        perturbation: pert,
                        held: false,
                        diverged: Some(format!("t = {t_s:.4} s: {detail}")),
                        metrics: None,
                    },
                    Err(e) => return Err(e),
                };
                progress(out.len() + 1, total, &r);
                out.push(r);
            }
        }
    }
    Ok(out)
}

/// The markdown table of the results.
pub fn markdown(results: &[CaseResult]) -> String {
    let mut s = String::from(
        "| speed source | flux estimator | case | held | speed pre / post [rad/s] | torque σ pre [%] | flux pre [Wb] | observer RMS pre [rad/s] | observer angle max pre [rad] | note |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let src = match r.speed_source {
            SpeedSource::Encoder => "encoder",
            SpeedSource::Mras => "mras",
        };
        match &r.metrics {
            Some(m) => s.push_str(&format!(
                "| {src} | {} | {} | {} | {:.2} / {:.2} | {:.2} | {:.5} | {:.3} | {:.4} | |\n",
                r.flux_estimator,
                r.perturbation.label,
                if r.held { "yes" } else { "**no**" },
                m.windows.pre.speed_mean_rad_s,
                m.windows.post.speed_mean_rad_s,
                m.windows.pre.torque_ripple_std_pct,
                m.windows.pre.flux_mean_wb,
                m.observer.pre.speed_error_rms_rad_s,
                m.observer.pre.angle_error_max_rad,
            )),
            None => s.push_str(&format!(
                "| {src} | {} | {} | **no** | – | – | – | – | – | diverged {} |\n",
                r.flux_estimator,
                r.perturbation.label,
                r.diverged.as_deref().unwrap_or("")
            )),
        }
    }
    s
}
