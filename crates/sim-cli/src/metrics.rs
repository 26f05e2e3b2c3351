//! Test-1 metrics of spec motor-control §8.2, accumulated online on the plant sub-step grid.

use pmsm::math::Real;
use serde::Serialize;

/// Running mean / population variance / min / max (Welford; fixed order ⇒ deterministic).
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    n: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl Stats {
    /// Adds a sample.
    #[inline]
    pub fn push(&mut self, x: f64) {
        if self.n == 0 {
            self.min = x;
            self.max = x;
        } else {
            self.min = self.min.min(x);
            self.max = self.max.max(x);
        }
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }
    /// Mean (0 if empty).
    pub fn mean(&self) -> f64 {
        self.mean
    }
    /// Population standard deviation.
    pub fn std(&self) -> f64 {
        if self.n == 0 { 0.0 } else { Real::sqrt(self.m2 / self.n as f64) }
    }
    /// max − min.
    pub fn pp(&self) -> f64 {
        self.max - self.min
    }
    /// Minimum.
    pub fn min(&self) -> f64 {
        self.min
    }
    /// Maximum.
    pub fn max(&self) -> f64 {
        self.max
    }
    /// Sample count.
    pub fn count(&self) -> u64 {
        self.n
    }
}

/// Accumulators of one steady-state window.
#[derive(Clone, Copy, Debug, Default)]
pub struct WindowAcc {
    /// Window start [s].
    pub t0: f64,
    /// Window end [s] (exclusive).
    pub t1: f64,
    /// Speed Ω [rad/s].
    pub speed: Stats,
    /// Ω* − Ω [rad/s].
    pub speed_err: Stats,
    /// True T_e [N·m].
    pub torque: Stats,
    /// True |ψ_s| [Wb].
    pub flux: Stats,
    /// |i_s|² [A²].
    pub current_sq: Stats,
    /// Leg changes counted at control instants inside the window.
    pub leg_changes: u64,
}

impl WindowAcc {
    /// New accumulator for [t0, t1).
    pub fn new(t0: f64, t1: f64) -> Self {
        Self { t0, t1, ..Default::default() }
    }
    /// True if t ∈ [t0, t1).
    #[inline]
    pub fn contains(&self, t: f64) -> bool {
        t >= self.t0 && t < self.t1
    }
    /// Summary, per spec §8.2.
    pub fn summary(&self) -> WindowMetrics {
        let tm = self.torque.mean();
        let fm = self.flux.mean();
        WindowMetrics {
            t0_s: self.t0,
            t1_s: self.t1,
            speed_mean_rad_s: self.speed.mean(),
            speed_error_mean_rad_s: self.speed_err.mean(),
            torque_mean_nm: tm,
            torque_ripple_std_pct: 100.0 * self.torque.std() / tm.abs(),
            torque_ripple_pp_pct: 100.0 * self.torque.pp() / tm.abs(),
            flux_mean_wb: fm,
            flux_ripple_std_pct: 100.0 * self.flux.std() / fm,
            flux_ripple_pp_pct: 100.0 * self.flux.pp() / fm,
            switching_frequency_hz: self.leg_changes as f64 / (2.0 * 3.0 * (self.t1 - self.t0)),
            // Amplitude-invariant frame: i_a² + i_b² + i_c² = (3/2)|i_s|², so the phase RMS is √(mean|i_s|²/2).
            phase_current_rms_a: Real::sqrt(self.current_sq.mean() / 2.0),
        }
    }
}

/// Metrics of one window (keys of `metrics.json`).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct WindowMetrics {
    /// Window start [s].
    pub t0_s: f64,
    /// Window end [s].
    pub t1_s: f64,
    /// mean Ω [rad/s].
    pub speed_mean_rad_s: f64,
    /// mean(Ω* − Ω) [rad/s].
    pub speed_error_mean_rad_s: f64,
    /// mean T_e [N·m].
    pub torque_mean_nm: f64,
    /// std(T_e)/|mean| [%].
    pub torque_ripple_std_pct: f64,
    /// (max − min)/|mean| [%].
    pub torque_ripple_pp_pct: f64,
    /// mean |ψ_s| [Wb].
    pub flux_mean_wb: f64,
    /// std(|ψ|)/mean [%].
    pub flux_ripple_std_pct: f64,
    /// (max − min)/mean [%].
    pub flux_ripple_pp_pct: f64,
    /// Average device switching frequency [Hz].
    pub switching_frequency_hz: f64,
    /// Phase current RMS [A].
    pub phase_current_rms_a: f64,
}

/// Observer error accumulator (control instants).
#[derive(Clone, Copy, Debug, Default)]
pub struct ObserverAcc {
    speed: Stats,
    speed_sq: Stats,
    speed_abs_max: f64,
    angle: Stats,
    angle_abs_max: f64,
}

impl ObserverAcc {
    /// Adds e_Ω = Ω̂ − Ω [rad/s] and e_θ = wrap(θ̂_e − θ_e) [rad].
    #[inline]
    pub fn push(&mut self, e_speed: f64, e_angle: f64) {
        self.speed.push(e_speed);
        self.speed_sq.push(e_speed * e_speed);
        self.speed_abs_max = self.speed_abs_max.max(e_speed.abs());
        self.angle.push(e_angle);
        self.angle_abs_max = self.angle_abs_max.max(e_angle.abs());
    }
    /// Summary.
    pub fn summary(&self) -> ObserverMetrics {
        ObserverMetrics {
            speed_error_mean_rad_s: self.speed.mean(),
            speed_error_rms_rad_s: Real::sqrt(self.speed_sq.mean()),
            speed_error_max_rad_s: self.speed_abs_max,
            angle_error_mean_rad: self.angle.mean(),
            angle_error_max_rad: self.angle_abs_max,
        }
    }
}

/// MRAS errors over one window (spec §8.2).
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct ObserverMetrics {
    /// mean(Ω̂ − Ω) [rad/s].
    pub speed_error_mean_rad_s: f64,
    /// RMS(Ω̂ − Ω) [rad/s].
    pub speed_error_rms_rad_s: f64,
    /// max |Ω̂ − Ω| [rad/s].
    pub speed_error_max_rad_s: f64,
    /// mean wrap(θ̂_e − θ_e) [rad].
    pub angle_error_mean_rad: f64,
    /// max |wrap(θ̂_e − θ_e)| [rad].
    pub angle_error_max_rad: f64,
}

/// Speed-response metrics (spec §8.2). A settling time the run never reached (the speed is still
/// outside the band at the last sample of its window, or the window has no sample) is `null`,
/// never the window's length, and then `settled` is `false`.
#[derive(Clone, Copy, Debug, Serialize, PartialEq)]
pub struct SpeedMetrics {
    /// (max_{t<t_step} Ω − Ω*)/Ω* [%], 0 if negative.
    pub overshoot_pct: f64,
    /// Earliest t with |Ω − Ω*| ≤ 2 % Ω* until the load step [s]; `null` if never.
    pub settling_time_2pct_s: Option<f64>,
    /// Same with 0.5 % [s]; `null` if never.
    pub settling_time_0p5pct_s: Option<f64>,
    /// Time after the end of the reference ramp from which |Ω − Ω*| ≤ 0.5 % holds until the step
    /// [s]; `null` if never.
    pub settling_after_ramp_s: Option<f64>,
    /// Ω* − min Ω over [t_step, t_step + 0.2 s) [rad/s]; `null` if the run ends before the step.
    pub load_step_dip_rad_s: Option<f64>,
    /// Time after the step from which |Ω − Ω*| ≤ 0.1 % Ω* holds until t_step + 0.2 s [s]; `null`
    /// if it never recovers within the run.
    pub load_step_recovery_s: Option<f64>,
    /// `false` when any settling metric above is `null`. Written only then: a run that settled has
    /// the same `metrics.json` as before the flag existed.
    #[serde(skip_serializing_if = "is_true")]
    pub settled: bool,
}

fn is_true(b: &bool) -> bool {
    *b
}

/// Online speed-metric tracker.
#[derive(Clone, Copy, Debug)]
pub struct SpeedTracker {
    target: f64,
    t_step: f64,
    t_ramp_end: f64,
    h: f64,
    max_before: f64,
    viol_2: Option<f64>,
    viol_05: Option<f64>,
    viol_ramp: Option<f64>,
    min_after: f64,
    viol_recovery: Option<f64>,
    last_before: Option<f64>,
    last_after: Option<f64>,
}

impl SpeedTracker {
    /// New tracker for target Ω* [rad/s], load step time, end of the reference ramp and sample step h [s].
    pub fn new(target: f64, t_step: f64, t_ramp_end: f64, h: f64) -> Self {
        Self {
            target,
            t_step,
            t_ramp_end,
            h,
            max_before: f64::NEG_INFINITY,
            viol_2: None,
            viol_05: None,
            viol_ramp: None,
            min_after: f64::INFINITY,
            viol_recovery: None,
            last_before: None,
            last_after: None,
        }
    }

    /// Adds the sample Ω(t).
    #[inline]
    pub fn push(&mut self, t: f64, speed: f64) {
        let e = (speed - self.target).abs();
        let w = self.target.abs();
        if t < self.t_step {
            self.last_before = Some(t);
            self.max_before = self.max_before.max(speed * self.target.signum0());
            if e > 0.02 * w {
                self.viol_2 = Some(t);
            }
            if e > 0.005 * w {
                self.viol_05 = Some(t);
                if t >= self.t_ramp_end {
                    self.viol_ramp = Some(t);
                }
            }
        } else if t < self.t_step + 0.2 {
            self.last_after = Some(t);
            self.min_after = self.min_after.min(speed * self.target.signum0());
            if e > 0.001 * w && t > self.t_step {
                self.viol_recovery = Some(t);
            }
        }
    }

    /// Final metrics.
    pub fn summary(&self) -> SpeedMetrics {
        let w = self.target.abs();
        // A violation at the window's last sample: never settled (`None`); no violation: 0.
        let settle = |v: Option<f64>, last: Option<f64>, f: &dyn Fn(f64) -> f64| match (v, last) {
            (_, None) => None,
            (Some(t), Some(l)) if t >= l => None,
            (Some(t), _) => Some(f(t)),
            (None, _) => Some(0.0),
        };
        let before = |v| settle(v, self.last_before, &|t| t + self.h);
        let m = SpeedMetrics {
            overshoot_pct: if self.last_before.is_some() {
                (100.0 * (self.max_before - w) / w).max(0.0)
            } else {
                0.0
            },
            settling_time_2pct_s: before(self.viol_2),
            settling_time_0p5pct_s: before(self.viol_05),
            settling_after_ramp_s: settle(self.viol_ramp, self.last_before, &|t| {
                (t + self.h - self.t_ramp_end).max(0.0)
            }),
            load_step_dip_rad_s: self.last_after.map(|_| w - self.min_after),
            load_step_recovery_s: settle(self.viol_recovery, self.last_after, &|t| t + self.h - self.t_step),
            settled: true,
        };
        let settled = [m.settling_time_2pct_s, m.settling_time_0p5pct_s, m.settling_after_ramp_s]
            .iter()
            .chain(&[m.load_step_dip_rad_s, m.load_step_recovery_s])
            .all(Option::is_some);
        SpeedMetrics { settled, ..m }
    }
}

/// Test 1 metrics (`metrics.json`).
#[derive(Clone, Debug, Serialize)]
pub struct Test1Metrics {
    /// `"test1"`.
    pub scenario: &'static str,
    /// `"dtc"`, …
    pub controller: crate::config::ControllerKind,
    /// `"encoder"`, …
    pub speed_source: crate::config::SpeedSource,
    /// T_s [s].
    pub control_period_s: f64,
    /// Duration [s].
    pub t_end_s: f64,
    /// sha256 of the full-resolution trace.
    pub trace_sha256: String,
    /// Speed-response metrics.
    pub speed: SpeedMetrics,
    /// Window metrics.
    pub windows: Windows,
    /// MRAS observer errors (the observer runs in every mode; it closes the loop only with
    /// `speed_source = "mras"`).
    pub observer: ObserverSummary,
    /// Field-weakening metrics, with `[control] field_weakening` on only (left out otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub field_weakening: Option<crate::field_weakening::FwSummary>,
    /// DC-link metrics, with `[inverter.dc_link]` only (left out otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dc_link: Option<crate::dc_link::DcLinkSummary>,
}

/// Observer errors per window and after start-up (spec §8.2).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ObserverSummary {
    /// Pre-step window.
    pub pre: ObserverMetrics,
    /// Post-step window.
    pub post: ObserverMetrics,
    /// max |Ω̂ − Ω| over [0.05 s, t_end) [rad/s].
    pub speed_error_max_after_50ms_rad_s: f64,
}

/// The two steady-state windows.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Windows {
    /// Before the load step.
    pub pre: WindowMetrics,
    /// After the load step.
    pub post: WindowMetrics,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_match_two_pass() {
        let xs = [1.0, 2.0, 4.0, 7.0, 11.0];
        let mut s = Stats::default();
        xs.iter().for_each(|x| s.push(*x));
        let m = xs.iter().sum::<f64>() / 5.0;
        let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / 5.0;
        assert!((s.mean() - m).abs() < 1e-12 && (s.std() - Real::sqrt(v)).abs() < 1e-12);
        assert_eq!(s.pp(), 10.0);
    }

    #[test]
    fn speed_tracker_on_synthetic_response() {
        // Ramp to 400 in 0.2 s, overshoot 1 % at 0.21 s, settle at 0.25 s; dip of 2 at 0.41 s.
        let h = 1e-3;
        let mut t = SpeedTracker::new(400.0, 0.4, 0.2, h);
        for n in 0..600 {
            let tt = n as f64 * h;
            let w = if tt < 0.2 {
                2000.0 * tt
            } else if tt < 0.25 {
                404.0
            } else if (0.41..0.45).contains(&tt) {
                398.0
            } else {
                400.0
            };
            t.push(tt, w);
        }
        let s = t.summary();
        assert!((s.overshoot_pct - 1.0).abs() < 1e-12);
        assert!((s.settling_after_ramp_s.unwrap() - 0.05).abs() < 1e-9, "{s:?}");
        assert!((s.load_step_dip_rad_s.unwrap() - 2.0).abs() < 1e-12);
        assert!((s.load_step_recovery_s.unwrap() - 0.05).abs() < 1e-9, "{s:?}");
        assert!((s.settling_time_2pct_s.unwrap() - 0.196).abs() < 1e-9, "{s:?}");
        assert!(s.settled);
        assert!(serde_json::to_value(s).unwrap().get("settled").is_none());
    }

    #[test]
    fn a_response_that_never_settles_is_null_not_the_window_length() {
        // Still ramping at the load step; the run ends before the step's recovery window closes.
        let h = 1e-3;
        let mut t = SpeedTracker::new(400.0, 0.1, 0.2, h);
        for n in 0..150 {
            let tt = n as f64 * h;
            t.push(tt, 2000.0 * tt);
        }
        let s = t.summary();
        assert_eq!(s.settling_time_2pct_s, None);
        assert_eq!(s.settling_time_0p5pct_s, None);
        assert_eq!(s.load_step_recovery_s, None);
        assert!(s.load_step_dip_rad_s.is_some() && !s.settled);
        let v = serde_json::to_value(s).unwrap();
        assert_eq!(v["settled"], false);
        assert!(v["settling_time_2pct_s"].is_null());
        // A run that ends before the step has no dip (not -inf).
        let mut t = SpeedTracker::new(400.0, 0.4, 0.2, h);
        (0..100).for_each(|n| t.push(n as f64 * h, 0.0));
        assert_eq!(t.summary().load_step_dip_rad_s, None);
    }
}
