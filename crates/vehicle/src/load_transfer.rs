//! Normal loads with quasi-static load transfer (spec vehicle §3.4, Eq. 44 corrected).
//!
//! The transfer uses two lagged ground-force accelerations â_x, â_y (states of
//! [`crate::State`]), dâ/dt = (a_g − â)/τ_lt, which breaks the algebraic loop a ↔ F_z.

use crate::params::{Params, is_front, side_sign};
use numerics::gateway as math;

/// Normal loads F_z,i in code order [N] for the lagged accelerations `ax_f`, `ay_f` [m/s²] (spec
/// vehicle §3.4):
/// F_z,i = M g cos θ (L_r or L_f)/(2L) − s_x M h â_x/(2L) + s_y M h â_y/(2 t_w), clamped at 0;
/// s_x = +1 front, −1 rear; s_y = +1 right (code 0, 1), −1 left (2, 3). Unclamped, ΣF_z = M g cos θ.
#[inline]
pub fn normal_loads(p: &Params, ax_f: f64, ay_f: f64) -> [f64; 4] {
    let l = p.wheelbase_m();
    let mg = p.mass_kg * p.gravity_mps2 * math::cos(p.grade_rad);
    let front = mg * p.lr_m / (2.0 * l);
    let rear = mg * p.lf_m / (2.0 * l);
    let dx = p.mass_kg * p.cg_height_m * ax_f / (2.0 * l);
    let dy = p.mass_kg * p.cg_height_m * ay_f / (2.0 * p.track_width_m);
    core::array::from_fn(|i| {
        let fz = if is_front(i) { front - dx } else { rear + dx } + side_sign(i) * dy;
        math::max(fz, 0.0)
    })
}

/// Derivative of a lag state, (a_g − â)/τ_lt [m/s³] (spec vehicle §3.4).
#[inline]
pub fn lag_rate(p: &Params, ground_accel_mps2: f64, lagged_mps2: f64) -> f64 {
    (ground_accel_mps2 - lagged_mps2) / p.load_transfer_lag_s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_loads_of_spec() {
        let p = Params::paper();
        let fz = normal_loads(&p, 0.0, 0.0);
        assert!((fz[0] - 4311.7).abs() < 0.05);
        assert!((fz[1] - 3349.9).abs() < 0.05);
        assert_eq!(fz[0], fz[2]);
        assert_eq!(fz[1], fz[3]);
        let sum = fz[0] + fz[1] + fz[2] + fz[3];
        assert!((sum - 15323.22).abs() < 1e-9);
    }

    #[test]
    fn acceleration_moves_load_rearward_and_turn_loads_outer() {
        let p = Params::paper();
        let fz = normal_loads(&p, 0.455, 1.75);
        let sum = fz[0] + fz[1] + fz[2] + fz[3];
        assert!((sum / (p.mass_kg * p.gravity_mps2) - 1.0).abs() < 1e-12);
        // Left turn (a_y > 0): right wheels (0, 1) are outer and gain.
        assert!(fz[0] > fz[2] && fz[1] > fz[3]);
        let dy = p.mass_kg * p.cg_height_m * 1.75 / (2.0 * p.track_width_m);
        assert!((fz[0] - fz[2] - 2.0 * dy).abs() < 1e-9);
        assert!((dy - 455.6).abs() < 0.5);
    }
}
