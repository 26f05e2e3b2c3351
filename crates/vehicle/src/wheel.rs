//! Wheels: contact-point velocities, slip ratio and slip angle, spin dynamics (spec vehicle §2).
//!
//! One mechanical state per wheel, the wheel speed Ω_i [mechanical rad/s]; with a gear ratio G the
//! motor turns at G·Ω_i (Decision 7). The wheel+rotor spin inertia J_i = J_w + G²J_m and the motor's
//! viscous friction G²f_vΩ are owned by this crate ([`spin_acceleration`]).

use crate::params::{Kinematics, Params};
use numerics::Kernels;
use numerics::gateway as math;

/// Velocity of a wheel's contact point in the wheel frame (spec vehicle §2.2) [m/s].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactVelocity {
    /// Along the wheel heading, u_i (the paper's u_t,i) [m/s].
    pub u_mps: f64,
    /// Perpendicular to it, positive to the wheel's left, w_i [m/s].
    pub w_mps: f64,
}

/// Contact-point velocity of the wheel at body position (`x_i`, `y_i`) [m] with heading `delta` [rad]
/// for body velocities `vx`, `vy` [m/s] and yaw rate `r` [rad/s] (spec vehicle §2.2):
/// v_x,i = v_x − r y_i, v_y,i = v_y + r x_i, u = v_x,i cos δ + v_y,i sin δ,
/// w = −v_x,i sin δ + v_y,i cos δ. `sin_cos_delta` = (sin δ, cos δ) (pass (0, 1) in linear mode).
#[inline]
pub fn contact_velocity(
    vx: f64,
    vy: f64,
    r: f64,
    x_i: f64,
    y_i: f64,
    sin_cos_delta: (f64, f64),
) -> ContactVelocity {
    let (s, c) = sin_cos_delta;
    let vxi = vx - r * y_i;
    let vyi = vy + r * x_i;
    ContactVelocity { u_mps: vxi * c + vyi * s, w_mps: -vxi * s + vyi * c }
}

/// Longitudinal slip ratio κ = (R_wΩ − u)/max(|R_wΩ|, |u|, v_ε) [-] for the wheel's rolling speed
/// `rolling_speed_mps` = R_w·Ω and contact speed `u_mps` [m/s] (spec vehicle §2.3, with the
/// start-from-rest floor v_ε of §2.4, `floor_mps`).
#[inline]
pub fn slip_ratio(rolling_speed_mps: f64, u_mps: f64, floor_mps: f64) -> f64 {
    let den = math::max(math::max(math::abs(rolling_speed_mps), math::abs(u_mps)), floor_mps);
    (rolling_speed_mps - u_mps) / den
}

/// Slip angle α_i [rad] (spec vehicle §3.2, sign convention §0.1, α = δ − β):
/// exact α = −atan(w/max(|u|, v_ε)); linear mode (§8) α = δ − w/max(|v_x|, v_ε) where w is the
/// body-frame lateral contact velocity v_y + r x_i (the contact velocity computed with δ = 0).
#[inline]
pub fn slip_angle(kinematics: Kinematics, cv: ContactVelocity, delta: f64, vx: f64, floor_mps: f64) -> f64 {
    match kinematics {
        Kinematics::Exact => -math::atan(cv.w_mps / math::max(math::abs(cv.u_mps), floor_mps)),
        Kinematics::Linear => delta - cv.w_mps / math::max(math::abs(vx), floor_mps),
    }
}

/// [`slip_angle`] of the four wheels (code order) at once, bit-identical lane by lane; in exact
/// kinematics the four atan are evaluated together ([`math::atan4`]).
#[inline(always)]
pub fn slip_angles(
    kinematics: Kinematics,
    cv: &[ContactVelocity; 4],
    delta: &[f64; 4],
    vx: f64,
    floor_mps: f64,
) -> [f64; 4] {
    slip_angles_with(kinematics, cv, delta, vx, floor_mps, Kernels::Libm)
}

/// [`slip_angles`] with the chosen atan kernel in exact kinematics ([`Kernels::Own`] in the
/// `fast` scheme: ≤ 1 ulp, not libm's bits).
#[inline(always)]
pub fn slip_angles_with(
    kinematics: Kinematics,
    cv: &[ContactVelocity; 4],
    delta: &[f64; 4],
    vx: f64,
    floor_mps: f64,
    kernels: Kernels,
) -> [f64; 4] {
    match kinematics {
        Kinematics::Exact => {
            let q = core::array::from_fn(|i| cv[i].w_mps / math::max(math::abs(cv[i].u_mps), floor_mps));
            math::atan4_with(q, kernels).map(|a| -a)
        }
        Kinematics::Linear => {
            core::array::from_fn(|i| slip_angle(kinematics, cv[i], delta[i], vx, floor_mps))
        }
    }
}

/// Wheel spin acceleration dΩ/dt = (T_drive − T_load − G²f_vΩ)/J_i [rad/s²] (spec vehicle §2.1,
/// Decision 7), with `drive_torque_nm` = G·T_em on the wheel, `load_torque_nm` = R_w F_x + M_rr,
/// `wheel_speed` Ω [rad/s].
#[inline]
pub fn spin_acceleration(p: &Params, drive_torque_nm: f64, load_torque_nm: f64, wheel_speed: f64) -> f64 {
    (drive_torque_nm - load_torque_nm - p.wheel_friction_nms() * wheel_speed) / p.wheel_spin_inertia_kgm2()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_velocity_reproduces_eq_43() {
        // Wheel 1 (front right) at (L_f, −d): u_1 = (v_x + d r) cos δ + (v_y + L_f r) sin δ.
        let (vx, vy, r, d, lf, delta) = (10.0, 0.3, 0.2, 0.75, 1.104, 0.05);
        let cv = contact_velocity(vx, vy, r, lf, -d, math::sin_cos(delta));
        let u1 = (vx + d * r) * math::cos(delta) + (vy + lf * r) * math::sin(delta);
        assert!((cv.u_mps - u1).abs() < 1e-14);
        // Speed is preserved by the rotation.
        let sp2 = (vx + d * r) * (vx + d * r) + (vy + lf * r) * (vy + lf * r);
        assert!((cv.u_mps * cv.u_mps + cv.w_mps * cv.w_mps - sp2).abs() < 1e-12);
    }

    #[test]
    fn slip_angles_match_slip_angle_bit_for_bit() {
        let cv = [
            ContactVelocity { u_mps: 20.1, w_mps: -0.31 },
            ContactVelocity { u_mps: -3.0, w_mps: 2.5 },
            ContactVelocity { u_mps: 0.01, w_mps: 0.2 },
            ContactVelocity { u_mps: 15.0, w_mps: 0.0 },
        ];
        let delta = [0.03, 0.0, -0.02, 0.0];
        for k in [Kinematics::Exact, Kinematics::Linear] {
            let all = slip_angles(k, &cv, &delta, 19.0, 0.5);
            for i in 0..4 {
                assert_eq!(all[i].to_bits(), slip_angle(k, cv[i], delta[i], 19.0, 0.5).to_bits());
            }
        }
    }

    #[test]
    fn slip_ratio_branches_and_floor() {
        assert_eq!(slip_ratio(0.0, 0.0, 0.5), 0.0);
        assert!((slip_ratio(11.0, 10.0, 0.5) - (1.0 - 10.0 / 11.0)).abs() < 1e-15);
        assert!((slip_ratio(9.0, 10.0, 0.5) - (9.0 / 10.0 - 1.0)).abs() < 1e-15);
        // Below the floor the contact is viscous: κ = (R_wΩ − u)/v_ε.
        assert!((slip_ratio(0.1, 0.05, 0.5) - 0.1).abs() < 1e-15);
    }
}
