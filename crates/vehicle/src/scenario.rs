//! Test 2 timelines (spec vehicle §6.2, §6.3, Decisions 1-2) and the §8 step-steer anchor: the
//! steering angle δ(t) and the speed command v*(t) as pure functions of an integer time.
//!
//! Time is an integer tick: pass the step index `k` and the step length in nanoseconds, so
//! t = k·step_ns is exact and every breakpoint of the timeline is hit exactly (§7).

use crate::differential::EdMode;
use crate::params::Params;
use crate::state::State;
use serde::{Deserialize, Serialize};

/// Nanoseconds per second.
pub const NS_PER_S: u64 = 1_000_000_000;

/// Breakpoints of the turn-pair steering timeline [ns] (spec vehicle §6.2, Decision 1): ramp
/// 6.0→7.5 s to the first (right, δ < 0) peak, hold to 11.5 s, ramp back to 0 at 13.0 s, straight to
/// 13.5 s, ramp to the second (left) peak at 15.0 s, hold to 19.0 s, ramp back to 0 at 20.5 s.
pub const TURN_PAIR_BREAKS_NS: [u64; 8] = [
    6_000_000_000,
    7_500_000_000,
    11_500_000_000,
    13_000_000_000,
    13_500_000_000,
    15_000_000_000,
    19_000_000_000,
    20_500_000_000,
];

/// Which steering timeline (spec vehicle §6.2, §8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Timeline {
    /// Right turn then left turn, [`TURN_PAIR_BREAKS_NS`]. Default.
    #[default]
    TurnPair,
    /// δ = peak for all t ≥ 0 (the §8 anchor).
    Step,
}

/// A Test 2 scenario (spec vehicle §6.2, §6.3): steering timeline, speed command, ED mode, start.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Steering timeline. Default turn pair.
    pub timeline: Timeline,
    /// Peak |δ| of the bicycle road-wheel angle [rad]. Default 0.05 (`test2.paper`).
    pub peak_steer_rad: f64,
    /// Speed command v*, a step at t = 0 [m/s]. Default 2.0.
    pub speed_ref_mps: f64,
    /// Initial speed (0 = from rest; otherwise a flying start with Ω_i = v/R_w) [m/s]. Default 0.
    pub initial_speed_mps: f64,
    /// Electric-differential mode. Default kinematic.
    pub ed_mode: EdMode,
    /// Duration [s]. Default 24.
    pub duration_s: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        Self::paper()
    }
}

impl Scenario {
    /// `test2.paper` (spec vehicle §6.2, Decision 2): from rest, v* = 2.0 m/s, peak 0.05 rad, kinematic
    /// ED, 24 s.
    pub const fn paper() -> Self {
        Self {
            timeline: Timeline::TurnPair,
            peak_steer_rad: 0.05,
            speed_ref_mps: 2.0,
            initial_speed_mps: 0.0,
            ed_mode: EdMode::Kinematic,
            duration_s: 24.0,
        }
    }

    /// `test2.hs` (spec vehicle §6.3, Decision 2): flying start at 20 m/s, v* = 20 m/s, peak 0.02 rad,
    /// steady-state-yaw ED, 24 s.
    pub const fn hs() -> Self {
        Self {
            timeline: Timeline::TurnPair,
            peak_steer_rad: 0.02,
            speed_ref_mps: 20.0,
            initial_speed_mps: 20.0,
            ed_mode: EdMode::SteadyStateYaw,
            duration_s: 24.0,
        }
    }

    /// `anchor.step_steer` (spec vehicle §8): δ = 0.02 rad step at t = 0 from straight running at
    /// 20 m/s, 3 s.
    pub const fn step_steer_anchor() -> Self {
        Self {
            timeline: Timeline::Step,
            peak_steer_rad: 0.02,
            speed_ref_mps: 20.0,
            initial_speed_mps: 20.0,
            ed_mode: EdMode::SteadyStateYaw,
            duration_s: 3.0,
        }
    }

    /// Looks up a named preset: `test2.paper` (§6.2), `test2.hs` (§6.3), `anchor.step_steer` (§8).
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "test2.paper" => Some(Self::paper()),
            "test2.hs" => Some(Self::hs()),
            "anchor.step_steer" => Some(Self::step_steer_anchor()),
            _ => None,
        }
    }

    /// Bicycle road-wheel angle δ(t) [rad] at t = `t_ns` [ns] (spec vehicle §6.2, Decision 1):
    /// piecewise linear, right turn (δ < 0) first; exact at every breakpoint.
    pub fn steering_at_ns(&self, t_ns: u64) -> f64 {
        let pk = self.peak_steer_rad;
        match self.timeline {
            Timeline::Step => pk,
            Timeline::TurnPair => {
                let b = &TURN_PAIR_BREAKS_NS;
                let ramp = |t0: u64, t1: u64| (t_ns - t0) as f64 / (t1 - t0) as f64;
                if t_ns <= b[0] {
                    0.0
                } else if t_ns < b[1] {
                    -pk * ramp(b[0], b[1])
                } else if t_ns <= b[2] {
                    -pk
                } else if t_ns < b[3] {
                    -pk * (1.0 - ramp(b[2], b[3]))
                } else if t_ns <= b[4] {
                    0.0
                } else if t_ns < b[5] {
                    pk * ramp(b[4], b[5])
                } else if t_ns <= b[6] {
                    pk
                } else if t_ns < b[7] {
                    pk * (1.0 - ramp(b[6], b[7]))
                } else {
                    0.0
                }
            }
        }
    }

    /// δ at step `k` of length `step_ns` [ns] (spec vehicle §6.2, §7: t = k·step_ns).
    #[inline]
    pub fn steering(&self, k: u64, step_ns: u64) -> f64 {
        self.steering_at_ns(k * step_ns)
    }

    /// Speed command v*(t) [m/s] at t = `t_ns` (a step at t = 0, spec vehicle §6.2, §6.3).
    #[inline]
    pub fn speed_ref_at_ns(&self, _t_ns: u64) -> f64 {
        self.speed_ref_mps
    }

    /// v* at step `k` of length `step_ns` [ns] [m/s] (spec vehicle §7).
    #[inline]
    pub fn speed_ref(&self, k: u64, step_ns: u64) -> f64 {
        self.speed_ref_at_ns(k * step_ns)
    }

    /// Number of steps of length `step_ns` [ns] in the run, duration rounded to whole ns (spec vehicle §7).
    pub fn steps(&self, step_ns: u64) -> u64 {
        let dur_ns = (self.duration_s * NS_PER_S as f64 + 0.5) as u64;
        dur_ns / step_ns
    }

    /// Initial vehicle state (spec vehicle §6.2: at rest; §6.3: flying start, Ω_i = v/R_w).
    pub fn initial_state(&self, p: &Params) -> State {
        if self.initial_speed_mps == 0.0 {
            State::at_rest()
        } else {
            State::rolling(p, self.initial_speed_mps)
        }
    }
}

/// Reference values of the §6.5 sanity checks and the §8 anchor (spec vehicle §6.5, §8).
///
/// Spec v1.2 (Decision 9) states #2, #3, #4 and #13 for the **electrically coupled** shared-inverter
/// drive (`COUPLED_*`); the `*_SHARED_*`, `STRAIGHT_TORQUE_2MPS_NM` and `HOLD_SCRUB_FX_N` values are
/// those of a side with its two wheels rigidly speed-locked (v1.1), the limit the coupled drive
/// approaches only over minutes (τ ≈ 105 s at 2 m/s); they remain the reference of the locked-side
/// vehicle model's own tests.
pub mod sanity {
    /// Static load per front tyre [N] (§6.5 #1).
    pub const STATIC_FZ_FRONT_N: f64 = 4311.7;
    /// Static load per rear tyre [N] (§6.5 #1).
    pub const STATIC_FZ_REAR_N: f64 = 3349.9;
    /// Launch a_x with each side's wheels rigidly speed-locked [m/s²] (v1.1's value, never reached
    /// by the coupled drive).
    pub const LAUNCH_AX_SHARED_MPS2: f64 = 0.404;
    /// Launch a_x over 0.5–2 s, coupled shared-inverter DTC drive [m/s²] (§6.5 #2, v1.2; ± 0.004).
    pub const COUPLED_LAUNCH_AX_MPS2: f64 = 0.453;
    /// v_x at t = 2 s, coupled drive [m/s] (§6.5 #2, v1.2).
    pub const COUPLED_VX_AT_2S_MPS: f64 = 0.91;
    /// Time to 0.99 v*, coupled drive [s] (§6.5 #2, v1.2; ± 0.1 s).
    pub const COUPLED_T99_S: f64 = 4.36;
    /// Front / rear wheel loads during the launch, coupled drive [N] (§6.5 #3, v1.2; ± 5 N).
    pub const COUPLED_LAUNCH_FZ_N: (f64, f64) = (4242.0, 3420.0);
    /// Straight split per front / rear motor after 5 s of hold at 2 m/s, coupled drive [N·m]
    /// (§6.5 #4, v1.2; ± 0.1 encoder, ± 0.2 sensorless; side total 22.77 ± 0.5).
    pub const COUPLED_STRAIGHT_TORQUE_2MPS_NM: (f64, f64) = (11.39, 11.38);
    /// Straight split per front / rear motor in Test 2-HS, 5–6 s [N·m] (§6.5 #4, v1.2; ± 0.3).
    pub const COUPLED_STRAIGHT_TORQUE_HS_NM: (f64, f64) = (22.0, 19.2);
    /// Front-minus-rear tyre force in the Test 2 turn holds, coupled drive [N] (§6.5 #13, v1.2;
    /// ± 1 N): the rolling-resistance difference over R_w.
    pub const COUPLED_HOLD_FRONT_MINUS_REAR_FX_N: f64 = -9.6;
    /// Launch a_x, four independent wheels at T_max [m/s²] (§6.1, §6.5 #2).
    pub const LAUNCH_AX_INDEPENDENT_MPS2: f64 = 0.455;
    /// Front / rear wheel loads during the independent-wheel launch [N] (§3.4).
    pub const LAUNCH_FZ_INDEPENDENT_N: (f64, f64) = (4241.0, 3420.0);
    /// Front / rear wheel loads during the launch with rigidly speed-locked sides [N] (v1.1).
    pub const LAUNCH_FZ_SHARED_N: (f64, f64) = (4249.0, 3412.0);
    /// Straight-running torque per front / rear wheel at 2 m/s, sides rigidly locked [N·m] (v1.1's
    /// §6.5 #4; the F_z-proportional split the coupled drive relaxes to over minutes).
    pub const STRAIGHT_TORQUE_2MPS_NM: (f64, f64) = (12.8, 9.9);
    /// Outer/inner speed ratio at 0.05 rad (§6.5 #5).
    pub const OUTER_INNER_RATIO_005: f64 = 1.0301;
    /// |r| in the Test 2 hold [rad/s] (§6.5 #6), linear bicycle 0.0393.
    pub const HOLD_YAW_RATE_PAPER_RADPS: f64 = 0.0394;
    /// |r| in the Test 2-HS hold [rad/s] (§6.5 #6), linear bicycle 0.0871.
    pub const HOLD_YAW_RATE_HS_RADPS: f64 = 0.0876;
    /// a_y in the Test 2-HS hold [m/s²] (§6.5 #6).
    pub const HOLD_AY_HS_MPS2: f64 = 1.75;
    /// |v_y| in the Test 2-HS hold [m/s] (§6.5 #6).
    pub const HOLD_VY_HS_MPS: f64 = 0.107;
    /// Lateral load transfer per wheel, Test 2 / Test 2-HS [N] (§6.5 #7).
    pub const LATERAL_TRANSFER_N: (f64, f64) = (20.5, 455.0);
    /// Front / rear axle ΣF_y in the Test 2-HS hold [N] (§6.5 #8).
    pub const HS_AXLE_FY_N: (f64, f64) = (1530.0, 1190.0);
    /// Coast-down deceleration after the slip transient, from 20 m/s [m/s²] (§6.5 #12).
    pub const COASTDOWN_DECEL_MPS2: f64 = 0.170;
    /// Scrub forces in the Test 2 holds with rigidly locked sides: fronts (−51, −35) N, rears
    /// (+39, +48) N (v1.1's §6.5 #13; the limit of a constant turn after two minutes or more).
    pub const HOLD_SCRUB_FX_N: [(f64, f64); 2] = [(-51.0, -35.0), (39.0, 48.0)];
    /// Linear anchor: steady r [rad/s], v_y [m/s], a_y [m/s²] (§8).
    pub const ANCHOR_STEADY: (f64, f64, f64) = (0.0870692, -0.105343, 1.7414);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn turn_pair_timeline_breakpoints() {
        let s = Scenario::paper();
        let ms = 1_000_000u64;
        assert_eq!(s.steering(6000, ms), 0.0);
        assert_eq!(s.steering(6750, ms), -0.025);
        assert_eq!(s.steering(7500, ms), -0.05);
        assert_eq!(s.steering(11_500, ms), -0.05);
        assert_eq!(s.steering(13_000, ms), 0.0);
        assert_eq!(s.steering(13_250, ms), 0.0);
        assert_eq!(s.steering(15_000, ms), 0.05);
        assert_eq!(s.steering(19_750, ms), 0.025);
        assert_eq!(s.steering(20_500, ms), 0.0);
        assert_eq!(s.steering(24_000, ms), 0.0);
        assert_eq!(s.steps(20_000), 1_200_000);
        assert_eq!(Scenario::preset("test2.hs"), Some(Scenario::hs()));
    }
}
