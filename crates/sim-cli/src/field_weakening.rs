//! Field weakening in Test 1 (`[control] field_weakening`, `dtc::field_weakening`): the metrics
//! of a run with it on, and the `test1-fw` scenario, a ramp to 1.5 × base speed under load.
//!
//! The metrics are taken at control instants with the **true** plant flux, torque and current
//! against the controller's limits: ψ_max = k V_dc/(√3 |ω̂_e|) and T_lim(ψ_max) (docs
//! `docs/FIELD_WEAKENING.md`).

use crate::config::{ControllerKind, SpeedSource, Test1Config};
use crate::metrics::Stats;
use dtc::{FieldWeakening, FwReference, LimitKind};
use serde::Serialize;

/// The `test1-fw` speed target: 1.5 × the spec's base speed Ω_b = 466.81 rad/s (spec §4.4),
/// rounded [rad/s].
pub const TEST1_FW_SPEED_RAD_S: f64 = 700.0;

/// The `test1-fw` defaults: Test 1 (spec §8.1) with field weakening on, the R̂_s drop in the
/// voltage limit and the margin k = 1 (steady state on the hexagon's inscribed circle V_dc/√3;
/// the hexagon's excess, up to 2/√3 at its vertices, is the DTC's dynamic reserve), conventional
/// DTC with the encoder, the reference ramped at 1000 rad/s² to 700 rad/s (1.5 × Ω_b), 5 N·m of
/// load from the start stepping to 10 N·m at 1.0 s, 1.3 s. At 700 rad/s the limit torque is
/// 18.8 N·m, so the end of the ramp runs on the torque limit and 10 N·m + fΩ = 13.5 N·m is held.
pub fn test1_fw_defaults() -> Test1Config {
    let mut c = Test1Config::default();
    c.control.controller = ControllerKind::Dtc;
    c.control.speed_source = SpeedSource::Encoder;
    c.control.field_weakening = true;
    c.control.fw_stator_resistance = true;
    c.control.fw_voltage_margin = 1.0;
    let s = &mut c.scenario;
    s.t_end_s = 1.3;
    s.speed_ref_rad_s = TEST1_FW_SPEED_RAD_S;
    s.profile = dtc::SpeedProfile::Ramp { accel_rad_s2: 1000.0 };
    s.load_initial_nm = 5.0;
    s.load_final_nm = 10.0;
    s.load_step_s = 1.0;
    (s.window_pre_s, s.window_post_s) = s.default_windows();
    c
}

/// Field-weakening accumulators of one window (control instants).
#[derive(Clone, Copy, Debug, Default)]
pub struct FwWindowAcc {
    flux_limit: Stats,
    flux_to_limit: Stats,
    flux_ref_to_limit: Stats,
    torque_limit: Stats,
    torque_ref: Stats,
    current: Stats,
    weakened: u64,
    limited: u64,
    n: u64,
}

impl FwWindowAcc {
    /// Adds one control instant: the controller's decision `d`, ψ* [Wb], the true |ψ_s| [Wb] and
    /// |i_s| [A].
    pub fn push(&mut self, d: &FwReference<f64>, flux_ref: f64, flux: f64, current: f64) {
        self.n += 1;
        if let Some(l) = d.flux_limit {
            self.flux_limit.push(l);
            self.flux_to_limit.push(flux / l);
            self.flux_ref_to_limit.push(flux_ref / l);
        }
        self.torque_limit.push(d.torque_limit);
        self.torque_ref.push(d.torque_request.clamp(-d.torque_limit, d.torque_limit));
        self.current.push(current);
        self.weakened += d.flux_weakened() as u64;
        self.limited += d.torque_limited() as u64;
    }

    /// Summary.
    pub fn summary(&self) -> FwWindowMetrics {
        let frac = |k: u64| if self.n == 0 { 0.0 } else { k as f64 / self.n as f64 };
        let has = self.flux_to_limit.count() > 0;
        let opt = |s: &Stats, f: fn(&Stats) -> f64| has.then(|| f(s));
        FwWindowMetrics {
            flux_limit_mean_wb: opt(&self.flux_limit, Stats::mean),
            flux_to_limit_mean: opt(&self.flux_to_limit, Stats::mean),
            flux_to_limit_min: opt(&self.flux_to_limit, Stats::min),
            flux_to_limit_max: opt(&self.flux_to_limit, Stats::max),
            flux_ref_to_limit_mean: opt(&self.flux_ref_to_limit, Stats::mean),
            flux_weakened_fraction: frac(self.weakened),
            torque_limited_fraction: frac(self.limited),
            torque_limit_mean_nm: self.torque_limit.mean(),
            torque_ref_mean_nm: self.torque_ref.mean(),
            current_mean_a: self.current.mean(),
        }
    }
}

/// Field-weakening metrics of one window.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct FwWindowMetrics {
    /// mean ψ_max(ω̂_e, V_dc) [Wb] (`null` if the controller's speed was 0 throughout).
    pub flux_limit_mean_wb: Option<f64>,
    /// mean of true |ψ_s| / ψ_max [–] (1 = at the voltage limit).
    pub flux_to_limit_mean: Option<f64>,
    /// min of |ψ_s| / ψ_max [–].
    pub flux_to_limit_min: Option<f64>,
    /// max of |ψ_s| / ψ_max [–].
    pub flux_to_limit_max: Option<f64>,
    /// mean ψ*/ψ_max [–].
    pub flux_ref_to_limit_mean: Option<f64>,
    /// Share of control instants with ψ_max < ψ_MTPA(T*) [–].
    pub flux_weakened_fraction: f64,
    /// Share of control instants with |T*_request| > T_lim [–].
    pub torque_limited_fraction: f64,
    /// mean T_lim(ψ_max) [N·m].
    pub torque_limit_mean_nm: f64,
    /// mean T* after the limit [N·m].
    pub torque_ref_mean_nm: f64,
    /// mean true |i_s| [A].
    pub current_mean_a: f64,
}

/// Accumulators over the control instants at which the torque request was limited.
#[derive(Clone, Copy, Debug, Default)]
pub struct FwLimitedAcc {
    torque_limit: Stats,
    torque: Stats,
    current: Stats,
    flux_to_limit: Stats,
    speed: Stats,
    current_bound: u64,
    mtpv_bound: u64,
    ts: f64,
}

impl FwLimitedAcc {
    /// New accumulator for control period T_s [s].
    pub fn new(ts: f64) -> Self {
        Self { ts, ..Default::default() }
    }

    /// Adds a control instant if its torque request was limited: the decision, the true T_e
    /// [N·m], |i_s| [A], |ψ_s| [Wb] and Ω [rad/s].
    pub fn push(&mut self, d: &FwReference<f64>, torque: f64, current: f64, flux: f64, speed: f64) {
        if !d.torque_limited() {
            return;
        }
        self.torque_limit.push(d.torque_limit);
        self.torque.push(torque);
        self.current.push(current);
        if let Some(l) = d.flux_limit {
            self.flux_to_limit.push(flux / l);
        }
        self.speed.push(speed);
        self.current_bound += (d.kind == LimitKind::Current) as u64;
        self.mtpv_bound += (d.kind == LimitKind::Mtpv) as u64;
    }

    /// Summary.
    pub fn summary(&self) -> FwLimitedMetrics {
        let n = self.torque.count();
        let some = |s: &Stats| (n > 0).then(|| s.mean());
        FwLimitedMetrics {
            time_s: n as f64 * self.ts,
            current_bound_s: self.current_bound as f64 * self.ts,
            mtpv_bound_s: self.mtpv_bound as f64 * self.ts,
            torque_limit_mean_nm: some(&self.torque_limit),
            torque_mean_nm: some(&self.torque),
            current_mean_a: some(&self.current),
            flux_to_limit_mean: (self.flux_to_limit.count() > 0).then(|| self.flux_to_limit.mean()),
            speed_min_rad_s: (n > 0).then(|| self.speed.min()),
            speed_max_rad_s: (n > 0).then(|| self.speed.max()),
        }
    }
}

/// While the torque request was limited (the whole run).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct FwLimitedMetrics {
    /// Time on the limit [s].
    pub time_s: f64,
    /// ... of which the current limit bound [s].
    pub current_bound_s: f64,
    /// ... of which MTPV bound [s].
    pub mtpv_bound_s: f64,
    /// mean T_lim(ψ_max) [N·m].
    pub torque_limit_mean_nm: Option<f64>,
    /// mean true T_e [N·m].
    pub torque_mean_nm: Option<f64>,
    /// mean true |i_s| [A] (I_max when the current limit binds and the drive tracks it).
    pub current_mean_a: Option<f64>,
    /// mean true |ψ_s|/ψ_max [–].
    pub flux_to_limit_mean: Option<f64>,
    /// Speed range over these instants [rad/s].
    pub speed_min_rad_s: Option<f64>,
    /// Speed range over these instants [rad/s].
    pub speed_max_rad_s: Option<f64>,
}

/// Field-weakening section of Test 1's `metrics.json` (present only with the option on).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct FwSummary {
    /// Voltage margin k [–].
    pub voltage_margin: f64,
    /// Corner flux ψ_c = ψ_MTPA(I_max) [Wb] (controller's model).
    pub corner_flux_wb: f64,
    /// Base speed at the configured V_dc [rad/s] (mechanical): k V_dc/(√3 p ψ_c), with the R̂_s
    /// drop (`fw_stator_resistance`) (k V_dc/√3 − R̂_s T_max/((3/2) p ψ_c))/(p ψ_c).
    pub base_speed_mech_rad_s: f64,
    /// Highest speed with any torque, k V_dc/(√3 p (Φ_f − L_d I_max)) [rad/s]; `null` if
    /// Φ_f ≤ L_d I_max (MTPV reachable: no finite limit).
    pub max_speed_mech_rad_s: Option<f64>,
    /// Highest true speed of the run [rad/s].
    pub speed_max_rad_s: f64,
    /// Pre-step window.
    pub pre: FwWindowMetrics,
    /// Post-step window.
    pub post: FwWindowMetrics,
    /// While T* was limited.
    pub torque_limited: FwLimitedMetrics,
}

/// Online field-weakening metrics of one Test 1 run.
#[derive(Clone, Copy, Debug)]
pub struct FwTracker {
    pre: FwWindowAcc,
    post: FwWindowAcc,
    limited: FwLimitedAcc,
    speed_max: f64,
    statics: (f64, f64, f64, Option<f64>),
}

impl FwTracker {
    /// For the controller's field-weakening stage `fw`, the configured V_dc [V], the controller's
    /// model (for Φ_f, L_d, p), the current limit I_max [A] and T_s [s].
    pub fn new(fw: &FieldWeakening<f64>, v_dc: f64, model: &pmsm::MotorParams, ts: f64) -> Self {
        let k = fw.margin();
        let v_lim = FieldWeakening::<f64>::voltage_limit(v_dc);
        let psi_min = model.flux_pm_wb - model.ld_h * model.i_max_a;
        let w_max = (psi_min > 0.0).then(|| k * v_lim / (model.p() * psi_min));
        Self {
            pre: FwWindowAcc::default(),
            post: FwWindowAcc::default(),
            limited: FwLimitedAcc::new(ts),
            speed_max: f64::NEG_INFINITY,
            statics: (k, fw.corner_flux(), fw.base_speed_mech(v_dc), w_max),
        }
    }

    /// Adds a control instant: in the pre/post windows (flags), always to the limited-torque
    /// accumulator. `o` is the plant sampled at the instant, `flux_ref` ψ* [Wb].
    pub fn push(
        &mut self,
        d: &FwReference<f64>,
        flux_ref: f64,
        o: &pmsm::MachineOutputs,
        in_pre: bool,
        in_post: bool,
    ) {
        let flux = o.psi_ab.norm();
        let current = o.i_dq.norm();
        if in_pre {
            self.pre.push(d, flux_ref, flux, current);
        }
        if in_post {
            self.post.push(d, flux_ref, flux, current);
        }
        self.limited.push(d, o.torque, current, flux, o.speed_mech);
        self.speed_max = self.speed_max.max(o.speed_mech);
    }

    /// Summary.
    pub fn summary(&self) -> FwSummary {
        let (voltage_margin, corner_flux_wb, base_speed_mech_rad_s, max_speed_mech_rad_s) = self.statics;
        FwSummary {
            voltage_margin,
            corner_flux_wb,
            base_speed_mech_rad_s,
            max_speed_mech_rad_s,
            speed_max_rad_s: self.speed_max,
            pre: self.pre.summary(),
            post: self.post.summary(),
            torque_limited: self.limited.summary(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_reach_one_and_a_half_base_speed() {
        let c = test1_fw_defaults();
        c.validate().unwrap();
        let wb = dtc::mtpa::base_speed_mech(&c.motor);
        assert!((c.scenario.speed_ref_rad_s / wb - 1.5).abs() < 1e-3, "{wb}");
        assert_eq!(c.scenario.window_pre_s, [0.75, 1.0]);
        assert_eq!(c.scenario.window_post_s, [1.2, 1.3]);
    }
}
