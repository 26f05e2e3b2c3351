//! Honest comparison of conventional DTC and the neural variants on Test 1 at equal control
//! period, then conventional DTC re-tuned to the DTNC's switching frequency (spec §7.3).

use crate::config::{ControllerKind, DtncModel, Test1Config};
use crate::error::Result;
use crate::metrics::WindowMetrics;
use crate::test1;
use serde::Serialize;

/// One row of the comparison.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Label.
    pub label: String,
    /// Torque half-band h_T [N·m] (DTC rows).
    pub torque_band_nm: Option<f64>,
    /// Flux half-band h_ψ [Wb] (DTC rows).
    pub flux_band_wb: Option<f64>,
    /// Pre-step window.
    pub pre: WindowMetrics,
    /// Post-step window.
    pub post: WindowMetrics,
    /// Trace digest.
    pub trace_sha256: String,
}

fn row(label: &str, cfg: Test1Config, dtc: bool) -> Result<Row> {
    let (torque_band_nm, flux_band_wb) = (cfg.control.torque_band_nm, cfg.control.flux_band_wb);
    let (m, _) = test1::run(cfg)?;
    Ok(Row {
        label: label.to_string(),
        torque_band_nm: dtc.then_some(torque_band_nm),
        flux_band_wb: dtc.then_some(flux_band_wb),
        pre: m.windows.pre,
        post: m.windows.post,
        trace_sha256: m.trace_sha256,
    })
}

/// Runs the comparison from `base` (speed source and everything else as given).
pub fn run(base: &Test1Config) -> Result<Vec<Row>> {
    let with = |c: ControllerKind, model: DtncModel| {
        let mut cfg = base.clone();
        cfg.control.controller = c;
        cfg.control.dtnc_model = model;
        cfg
    };
    let mut rows = vec![
        row("DTC (default bands)", with(ControllerKind::Dtc, DtncModel::Raw), true)?,
        row("DTNC raw", with(ControllerKind::Dtnc, DtncModel::Raw), false)?,
        row("DTNC sincos", with(ControllerKind::Dtnc, DtncModel::SinCos), false)?,
        row("AnnPwm (raw net)", with(ControllerKind::AnnPwm, DtncModel::Raw), false)?,
    ];
    // Re-tune (spec §7.3): bisection on log κ until the DTC's average switching frequency over both
    // windows matches the raw DTNC's; once with both half-bands scaled by κ, once with h_T alone.
    let f = |r: &Row| 0.5 * (r.pre.switching_frequency_hz + r.post.switching_frequency_hz);
    let target = f(&rows[1]);
    for (what, scale_flux) in [("both bands", true), ("torque band only", false)] {
        let dtc_at = |kappa: f64| {
            let mut cfg = with(ControllerKind::Dtc, DtncModel::Raw);
            cfg.control.torque_band_nm = base.control.torque_band_nm * kappa;
            if scale_flux {
                cfg.control.flux_band_wb = base.control.flux_band_wb * kappa;
            }
            row(&format!("DTC re-tuned to DTNC raw f_sw, {what} (κ = {kappa:.4})"), cfg, true)
        };
        let (mut lo, mut hi) = (libm::log(0.02), libm::log(50.0));
        let mut best = dtc_at(1.0)?;
        for _ in 0..14 {
            let mid = 0.5 * (lo + hi);
            let r = dtc_at(libm::exp(mid))?;
            // Wider bands ⇒ lower switching frequency.
            if f(&r) > target {
                lo = mid
            } else {
                hi = mid
            }
            if (f(&r) - target).abs() < (f(&best) - target).abs() {
                best = r;
            }
        }
        rows.push(best);
    }
    Ok(rows)
}

/// Markdown table and verdict.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| controller | h_T [N·m] | h_ψ [mWb] | f_sw pre / post [Hz] | torque σ pre / post [%] | torque p-p pre / post [%] | flux σ pre / post [%] | flux p-p pre / post [%] | speed pre / post [rad/s] |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let b = |x: Option<f64>, k: f64| x.map_or("–".to_string(), |v| format!("{:.3}", v * k));
        s.push_str(&format!(
            "| {} | {} | {} | {:.0} / {:.0} | {:.2} / {:.2} | {:.1} / {:.1} | {:.2} / {:.2} | {:.1} / {:.1} | {:.2} / {:.2} |\n",
            r.label,
            b(r.torque_band_nm, 1.0),
            b(r.flux_band_wb, 1e3),
            r.pre.switching_frequency_hz,
            r.post.switching_frequency_hz,
            r.pre.torque_ripple_std_pct,
            r.post.torque_ripple_std_pct,
            r.pre.torque_ripple_pp_pct,
            r.post.torque_ripple_pp_pct,
            r.pre.flux_ripple_std_pct,
            r.post.flux_ripple_std_pct,
            r.pre.flux_ripple_pp_pct,
            r.post.flux_ripple_pp_pct,
            r.pre.speed_mean_rad_s,
            r.post.speed_mean_rad_s,
        ));
    }
    s
}
