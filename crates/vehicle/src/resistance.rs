//! Driving resistances (spec vehicle §4): aerodynamic drag, rolling-resistance moment, grade.

use crate::load_transfer::normal_loads;
use crate::params::Params;
use numerics::gateway as math;

/// Aerodynamic drag F_aero = ½ ρ S_f C_d v_x|v_x| [N] on the body x axis at the CG, for the
/// longitudinal speed `vx` [m/s] (spec vehicle §4). 1.22 N at 2 m/s, 122.4 N at 20 m/s.
#[inline]
pub fn aero_drag(p: &Params, vx: f64) -> f64 {
    0.5 * p.air_density_kgpm3 * p.frontal_area_m2 * p.drag_coeff * vx * math::abs(vx)
}

/// Rolling-resistance moment on a wheel M_rr = C_rr R_w F_z tanh(R_w Ω/v_rr) [N·m] for normal load
/// `fz` [N] and wheel speed `wheel_speed` [rad/s] (spec vehicle §2.1, §4; it opposes rotation and is
/// not applied to the body a second time).
#[inline]
pub fn rolling_moment(p: &Params, fz: f64, wheel_speed: f64) -> f64 {
    let rw = p.wheel_radius_m;
    p.rolling_coeff * rw * fz * math::tanh(rw * wheel_speed / p.rolling_smoothing_mps)
}

/// Grade force M g sin θ [N], subtracted on the body x axis (spec vehicle §4, uphill > 0).
#[inline]
pub fn grade_force(p: &Params) -> f64 {
    p.mass_kg * p.gravity_mps2 * math::sin(p.grade_rad)
}

/// Steady straight-running drive torque per wheel [N·m] at speed `v` [m/s] with all wheels at one
/// speed, i.e. at one slip (spec vehicle §4, §6.5 #4): T_i = F_z,i R_w (C_rr + (F_aero + M g sin θ)/(M g
/// cos θ)) + G² f_v Ω, Ω = v/R_w (the slip's effect on Ω is neglected in the friction term).
/// With the defaults: 12.8/9.9 N·m at 2 m/s, 22.8/17.7 N·m at 20 m/s (+0.03/0.34 N·m friction).
/// Useful to preset speed-loop integrators for a flying start (§6.3).
pub fn steady_wheel_torques(p: &Params, v: f64) -> [f64; 4] {
    let fz = normal_loads(p, (aero_drag(p, v) + grade_force(p)) / p.mass_kg, 0.0);
    let mgc = p.mass_kg * p.gravity_mps2 * math::cos(p.grade_rad);
    let share = p.rolling_coeff + (aero_drag(p, v) + grade_force(p)) / mgc;
    let omega = v / p.wheel_radius_m;
    core::array::from_fn(|i| fz[i] * p.wheel_radius_m * share + p.wheel_friction_nms() * omega)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drag_and_rolling_values_of_spec() {
        let p = Params::paper();
        assert!((aero_drag(&p, 2.0) - 1.224).abs() < 1e-9);
        assert!((aero_drag(&p, 20.0) - 122.4).abs() < 1e-9);
        assert_eq!(aero_drag(&p, -2.0), -aero_drag(&p, 2.0));
        assert_eq!(rolling_moment(&p, 4000.0, 0.0), 0.0);
        let m = rolling_moment(&p, 4000.0, 10.0);
        assert!((m - 0.01 * 0.294 * 4000.0).abs() < 1e-9);
        let t = steady_wheel_torques(&Params { motor_friction_nms: 0.0, ..p }, 2.0);
        assert!((t[0] - 12.8).abs() < 0.05 && (t[1] - 9.9).abs() < 0.05, "{t:?}");
        let total: f64 = t.iter().sum();
        assert!((total - 45.4).abs() < 0.05, "{total}");
    }
}
