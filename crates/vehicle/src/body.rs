//! Vehicle body: longitudinal, lateral and yaw dynamics and the ground-frame pose (spec vehicle §1,
//! corrected Eq. 39-42).

use crate::params::Params;
use crate::resistance::{aero_drag, grade_force};
use numerics::gateway as math;

/// Wheel-frame tyre force (F_x, F_y) [N] turned into the body frame through the wheel angle, given as
/// `sin_cos_delta` = (sin δ_i, cos δ_i) (spec vehicle §1):
/// f_x = F_x cos δ − F_y sin δ, f_y = F_x sin δ + F_y cos δ.
#[inline]
pub fn to_body(fx: f64, fy: f64, sin_cos_delta: (f64, f64)) -> (f64, f64) {
    let (s, c) = sin_cos_delta;
    (fx * c - fy * s, fx * s + fy * c)
}

/// Resultant of the four tyre forces on the body (spec vehicle §1).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyForces {
    /// Σ f_x,i [N].
    pub fx_n: f64,
    /// Σ f_y,i [N].
    pub fy_n: f64,
    /// Yaw moment Σ (x_i f_y,i − y_i f_x,i) [N·m].
    pub mz_nm: f64,
}

impl BodyForces {
    /// Sums per-wheel body-frame forces `f[i] = (f_x,i, f_y,i)` at positions `pos[i] = (x_i, y_i)` [m]
    /// (spec vehicle §1). Mirror pairs are summed first, (0 + 2) + (1 + 3) = (front right + front
    /// left) + (rear right + rear left), a fixed order that keeps straight running exactly symmetric
    /// (§6.5 #4).
    #[inline]
    pub fn sum(f: &[(f64, f64); 4], pos: &[(f64, f64); 4]) -> Self {
        let m = |i: usize| pos[i].0 * f[i].1 - pos[i].1 * f[i].0;
        Self {
            fx_n: (f[0].0 + f[2].0) + (f[1].0 + f[3].0),
            fy_n: (f[0].1 + f[2].1) + (f[1].1 + f[3].1),
            mz_nm: (m(0) + m(2)) + (m(1) + m(3)),
        }
    }
}

/// Body-frame CG accelerations (a_x, a_y) [m/s²] for the tyre resultant `f` and the speed `vx`
/// [m/s] (spec vehicle §1, §0.1): M a_x = Σf_x − F_aero − M g sin θ, M a_y = Σf_y, with
/// a_x = dv_x/dt − r v_y, a_y = dv_y/dt + r v_x.
#[inline]
pub fn accelerations(p: &Params, f: &BodyForces, vx: f64) -> (f64, f64) {
    ((f.fx_n - aero_drag(p, vx) - grade_force(p)) / p.mass_kg, f.fy_n / p.mass_kg)
}

/// Velocity derivatives (dv_x/dt, dv_y/dt, dr/dt) [m/s², m/s², rad/s²] from the accelerations
/// `ax`, `ay` [m/s²], the yaw moment `mz` [N·m] and the state's `vx`, `vy`, `r` (spec vehicle §1).
#[inline]
pub fn velocity_rates(p: &Params, ax: f64, ay: f64, mz: f64, vx: f64, vy: f64, r: f64) -> (f64, f64, f64) {
    (ax + r * vy, ay - r * vx, mz / p.yaw_inertia_kgm2)
}

/// Ground-frame pose rates (dX/dt, dY/dt) [m/s] for heading `psi` [rad] (spec vehicle §1):
/// dX/dt = v_x cos ψ − v_y sin ψ, dY/dt = v_x sin ψ + v_y cos ψ (and dψ/dt = r).
#[inline]
pub fn position_rates(vx: f64, vy: f64, psi: f64) -> (f64, f64) {
    let (s, c) = math::sin_cos(psi);
    (vx * c - vy * s, vx * s + vy * c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_moment_matches_spec_expansion() {
        // Σ [F_x sin δ x + F_y cos δ x − F_x cos δ y + F_y sin δ y] for one wheel.
        let (fx, fy, d, x, y) = (300.0, -120.0, 0.07, 1.104, -0.75);
        let sc = math::sin_cos(d);
        let b = to_body(fx, fy, sc);
        let mut f = [(0.0, 0.0); 4];
        f[0] = b;
        let pos = [(x, y), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)];
        let s = BodyForces::sum(&f, &pos);
        let expect = fx * sc.0 * x + fy * sc.1 * x - fx * sc.1 * y + fy * sc.0 * y;
        assert!((s.mz_nm - expect).abs() < 1e-12);
    }
}
