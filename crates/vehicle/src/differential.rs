//! Electric differential: wheel speed references from the speed command and the steering angle
//! (spec vehicle §5.2, §5.3).
//!
//! One inverter feeds each side (M1+M2 on A = right, M3+M4 on B = left), so the ED gives **one speed
//! reference per side**, referred to the rear axle (Decision 3). References are wheel speeds in
//! mechanical rad/s; the motor's reference is G·Ω* ([`Params::motor_speed_mech`]).

use crate::params::Params;
use numerics::gateway as math;
use serde::{Deserialize, Serialize};

/// Yaw-rate model of the ED (spec vehicle §5.2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EdMode {
    /// Kinematic (Ackermann) yaw rate r = v* tan δ/L, as in the paper. Default (Test 2).
    #[default]
    Kinematic,
    /// Linear-bicycle steady yaw rate r = v* tan δ/(L + K_us v*²) (Test 2-HS).
    SteadyStateYaw,
}

/// Per-side wheel speed references [rad/s] (spec vehicle §5.2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SideRefs {
    /// Inverter A, right side: M1 (front right, code 0) and M2 (rear right, code 1) [rad/s].
    pub right: f64,
    /// Inverter B, left side: M3 (front left, code 2) and M4 (rear left, code 3) [rad/s].
    pub left: f64,
}

impl SideRefs {
    /// The side references expanded to the four wheels in code order [rad/s] (spec vehicle §0.2, §5.2).
    #[inline]
    pub fn per_wheel(&self) -> [f64; 4] {
        [self.right, self.right, self.left, self.left]
    }
}

/// Effective wheelbase of the ED's yaw-rate model [m]: L (kinematic) or L + K_us v*² (steady-state
/// yaw) for the speed command `v_ref` [m/s] (spec vehicle §5.2).
#[inline]
pub fn effective_wheelbase_m(p: &Params, v_ref: f64, mode: EdMode) -> f64 {
    match mode {
        EdMode::Kinematic => p.wheelbase_m(),
        EdMode::SteadyStateYaw => p.wheelbase_m() + p.understeer_gradient() * v_ref * v_ref,
    }
}

/// Per-side speed references for the command `v_ref` [m/s] (desired v_x of the centreline) and the
/// bicycle steering angle `delta` [rad] (spec vehicle §5.2):
/// Ω*_right = (v*/R_w)(1 + d tan δ/L_e), Ω*_left = (v*/R_w)(1 − d tan δ/L_e), L_e from
/// [`effective_wheelbase_m`]. Outer/inner = (L_e + d tan|δ|)/(L_e − d tan|δ|).
pub fn side_refs(p: &Params, v_ref: f64, delta: f64, mode: EdMode) -> SideRefs {
    let base = v_ref / p.wheel_radius_m;
    let k = p.half_track_m() * math::tan(delta) / effective_wheelbase_m(p, v_ref, mode);
    SideRefs { right: base * (1.0 + k), left: base * (1.0 - k) }
}

/// Kinematic (no-slip) speed of each of the four wheels [rad/s] in code order for `v_ref` [m/s] and
/// `delta` [rad], rear axle centre moving at v* (spec vehicle §5.3): rear (v*/R_w)(1 ± d tan δ/L_e),
/// front (v*/R_w)√((1 ± d tan δ/L_e)² + tan²δ·(L/L_e)²) (+ right, − left). The front factor is the
/// front-master variant of §5.3; independent-wheel studies use all four.
pub fn wheel_refs(p: &Params, v_ref: f64, delta: f64, mode: EdMode) -> [f64; 4] {
    let base = v_ref / p.wheel_radius_m;
    let le = effective_wheelbase_m(p, v_ref, mode);
    let t = math::tan(delta);
    let k = p.half_track_m() * t / le;
    let lat = t * p.wheelbase_m() / le;
    let right = 1.0 + k;
    let left = 1.0 - k;
    [
        base * math::sqrt(right * right + lat * lat),
        base * right,
        base * math::sqrt(left * left + lat * lat),
        base * left,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratio_of_spec_at_005_rad() {
        let p = Params::paper();
        let s = side_refs(&p, 2.0, -0.05, EdMode::Kinematic);
        // Right turn: left side outer and faster (6.904 against 6.702 rad/s, §6.5 #5).
        assert!((s.left / s.right - 1.0301).abs() < 1e-4);
        assert!((s.left - 6.904).abs() < 2e-3 && (s.right - 6.702).abs() < 2e-3, "{s:?}");
        let z = side_refs(&p, 2.0, 0.0, EdMode::Kinematic);
        assert_eq!(z.right, z.left);
    }
}
