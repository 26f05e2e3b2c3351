//! Robustness suite: Test 1 with the controller's model wrong, for each speed source and flux
//! estimator, plus seeded current-sensor noise (spec motor-control §3.1, §5.5) and a saturated
//! plant under a controller that assumes the linear machine (`docs/SATURATION.md`), and an inverter
//! with dead time and device drops that the controller does not compensate (`docs/INVERTER.md`).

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
    /// The plant on the saturated Table 1 flux map ([`SATURATED_MAP`]) while the controller keeps
    /// the closed-form MTPA and the models of the linear parameters (`flux_map_mtpa = false`).
    pub saturated_plant: bool,
    /// Inverter dead time t_d [s] (`inverter.dead_time_s`); 0: the ideal inverter.
    pub dead_time_s: f64,
    /// The device drops [`DEVICE_DROPS`] on the inverter's switches and diodes.
    pub device_drops: bool,
    /// The controller's dead-time compensation t̂_d [s] (`control.dead_time_compensation_s`); 0: off.
    pub dead_time_compensation_s: f64,
}

const fn p(label: &'static str, rs: f64, ld: f64, lq: f64, flux_pm: f64, noise_std_a: f64) -> Perturbation {
    Perturbation {
        label,
        rs,
        ld,
        lq,
        flux_pm,
        noise_std_a,
        saturated_plant: false,
        dead_time_s: 0.0,
        device_drops: false,
        dead_time_compensation_s: 0.0,
    }
}

/// An exact controller on an inverter with dead time `dead_time_s` [s] and the [`DEVICE_DROPS`].
const fn dead_time(label: &'static str, dead_time_s: f64) -> Perturbation {
    Perturbation { dead_time_s, device_drops: true, ..p(label, 1.0, 1.0, 1.0, 1.0, 0.0) }
}

/// The conduction drops of the dead-time cases, (V_ce0 [V], R_on [Ω], V_f [V]): an IGBT with its
/// diode, the example of `docs/INVERTER.md`.
pub const DEVICE_DROPS: (f64, f64, f64) = (1.1, 0.02, 0.9);

/// The saturated Table 1 flux map of the `saturated plant` case, relative to the working directory
/// (the repository root); [`run_with_map`] takes another path.
pub const SATURATED_MAP: &str = "models/flux-maps/table1-saturated.csv";

/// The suite's perturbations: exact, R_s ×{0.7, 0.9, 1.1, 1.3}, Φ_f ×{0.9, 1.1}, L_q ×{0.8, 1.2},
/// L_d ×{0.8, 1.2}, noise σ = 0.5 A and 2 A, the saturated plant, and dead time t_d = 0.5, 1 and
/// 2 µs with the device drops (the controller uncompensated: it takes the commanded voltage as
/// applied), and t_d = 2 µs with the drops under the controller's compensation t̂_d = t_d.
pub const PERTURBATIONS: [Perturbation; 18] = [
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
    Perturbation { saturated_plant: true, ..p("saturated plant", 1.0, 1.0, 1.0, 1.0, 0.0) },
    dead_time("td 0.5 us + drops", 0.5e-6),
    dead_time("td 1 us + drops", 1e-6),
    dead_time("td 2 us + drops", 2e-6),
    Perturbation { dead_time_compensation_s: 2e-6, ..dead_time("td 2 us + drops, compensated", 2e-6) },
];

/// The suite's flux estimators, named as in the table.
pub const ESTIMATORS: [(&str, FluxEstimatorKind); 2] = [
    ("pure", FluxEstimatorKind::Pure),
    ("hybrid", FluxEstimatorKind::Hybrid { corner_rad_s: HYBRID_CORNER_RAD_S }),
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

/// Runs every case from `base` (normally the default Test 1), the saturated plant on
/// [`SATURATED_MAP`].
pub fn run(base: &Test1Config, progress: impl FnMut(usize, usize, &CaseResult)) -> Result<Vec<CaseResult>> {
    run_with_map(base, SATURATED_MAP, progress)
}

/// [`run`] with the saturated plant's flux map read from `saturated_map` (a CSV path).
pub fn run_with_map(
    base: &Test1Config,
    saturated_map: &str,
    progress: impl FnMut(usize, usize, &CaseResult),
) -> Result<Vec<CaseResult>> {
    run_cases(base, saturated_map, &PERTURBATIONS, progress)
}

/// Runs `perturbations` for {encoder, mras} × {pure, hybrid} from `base`, the saturated plant on
/// `saturated_map` (a CSV path), in that order (speed source outermost).
pub fn run_cases(
    base: &Test1Config,
    saturated_map: &str,
    perturbations: &[Perturbation],
    mut progress: impl FnMut(usize, usize, &CaseResult),
) -> Result<Vec<CaseResult>> {
    let mut out = Vec::new();
    let total = 4 * perturbations.len();
    for source in [SpeedSource::Encoder, SpeedSource::Mras] {
        for (est_name, est) in ESTIMATORS {
            for &pert in perturbations {
                let mut cfg = base.clone();
                cfg.control.speed_source = source;
                cfg.control.flux_estimator = est;
                cfg.control.model_scale = crate::config::ModelScale {
                    rs: pert.rs,
                    ld: pert.ld,
                    lq: pert.lq,
                    flux_pm: pert.flux_pm,
                };
                cfg.sensors.current_noise_std_a = pert.noise_std_a;
                if pert.saturated_plant {
                    cfg.motor.model = crate::config::MagneticModel::FluxMap;
                    cfg.motor.flux_map_csv = Some(saturated_map.to_string());
                    cfg.motor.flux_map_mtpa = false;
                }
                if pert.dead_time_s > 0.0 {
                    cfg.inverter.dead_time_s = pert.dead_time_s;
                }
                cfg.control.dead_time_compensation_s = pert.dead_time_compensation_s;
                if pert.device_drops {
                    (cfg.inverter.switch_v0_v, cfg.inverter.switch_r_on_ohm, cfg.inverter.diode_vf_v) =
                        DEVICE_DROPS;
                }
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
