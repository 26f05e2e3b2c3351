//! The vehicle right-hand side: all forces, torques and loads from one state (spec vehicle §1–§4,
//! §6.5 #10, §7). It is evaluated inside every RK4 stage of the coupled integrator.

use crate::body::{self, BodyForces};
use crate::load_transfer::lag_rate;
use crate::params::{Kinematics, Params, is_front, side_sign};
use crate::resistance::grade_force;
use crate::state::{Energy, Inputs, State};
use crate::tyre::{LongitudinalTyre, friction_circle, lateral_force, longitudinal_force};
use crate::wheel::{ContactVelocity, contact_velocity, slip_angles_with, slip_ratio};
use numerics::Kernels;
use numerics::gateway as math;

/// Power terms of the energy balance [W] (spec vehicle §6.5 #10); they are the derivatives of
/// [`Energy`]. Along the exact solution dE_kin/dt = drive − slip − drag − rolling − friction − grade.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Powers {
    /// Σ T_drive,i Ω_i [W].
    pub drive_w: f64,
    /// Σ F_x,i (R_wΩ_i − u_i) − F_y,i w_i, tyre slip losses (≥ 0) [W].
    pub slip_w: f64,
    /// F_aero v_x [W].
    pub drag_w: f64,
    /// Σ M_rr,i Ω_i [W].
    pub rolling_w: f64,
    /// Σ G² f_v Ω_i² [W].
    pub friction_w: f64,
    /// M g sin θ v_x [W].
    pub grade_w: f64,
}

/// Everything the right-hand side computed on the way, for logging (spec vehicle §6.4) and checks.
/// Per-wheel arrays are in code order (§0.2).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Diagnostics {
    /// Longitudinal tyre force F_x,i, wheel frame, + traction [N].
    pub fx_n: [f64; 4],
    /// Lateral tyre force F_y,i, wheel frame, + to the wheel's left [N].
    pub fy_n: [f64; 4],
    /// Normal load F_z,i [N].
    pub fz_n: [f64; 4],
    /// Slip ratio κ_i [-].
    pub slip_ratio: [f64; 4],
    /// Slip angle α_i = δ_i − β_i [rad].
    pub slip_angle_rad: [f64; 4],
    /// Friction utilisation ρ_i [-] (> 1 means the friction circle saturated the forces).
    pub friction_use: [f64; 4],
    /// Load torque T_load,i = R_w F_x,i + M_rr,i [N·m] (Fig. 14b).
    pub load_torque_nm: [f64; 4],
    /// Rolling-resistance moment M_rr,i [N·m].
    pub rolling_moment_nm: [f64; 4],
    /// Contact-point speed along the wheel heading u_i [m/s].
    pub contact_u_mps: [f64; 4],
    /// Contact-point speed across the wheel w_i [m/s].
    pub contact_w_mps: [f64; 4],
    /// Longitudinal acceleration a_x = dv_x/dt − r v_y [m/s²].
    pub ax_mps2: f64,
    /// Lateral acceleration a_y = dv_y/dt + r v_x [m/s²].
    pub ay_mps2: f64,
    /// Aerodynamic drag F_aero [N].
    pub drag_n: f64,
    /// Tyre resultant on the body.
    pub body: BodyForces,
    /// Energy-balance powers.
    pub powers: Powers,
}

/// Everything [`rhs`] needs that does not depend on the state, computed once: the parameter-derived
/// constants (wheel positions, static loads, load-transfer and resistance factors, J_i, G² f_v,
/// grade force) and the sin/cos of the road-wheel angles held over one control period (spec
/// vehicle §7: the steering is held, so the projection of §1/§2.2 is evaluated once per period
/// instead of once per RK4 stage).
///
/// Every value is computed with exactly the operations [`rhs`] uses, so [`rhs_with`] gives the
/// same bits as [`rhs`] for the same wheel angles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RhsContext {
    p: Params,
    delta_wheel: [f64; 4],
    /// (sin δ_i, cos δ_i), or (0, 1) in linear kinematics.
    sin_cos_delta: [(f64, f64); 4],
    /// Body-frame wheel positions (x_i, y_i) [m].
    pos: [(f64, f64); 4],
    /// Static normal loads per front and per rear wheel, M g cos θ L_r/(2L), M g cos θ L_f/(2L) [N].
    fz_static: (f64, f64),
    /// M h [kg·m].
    mass_height: f64,
    /// 2L [m].
    two_wheelbase: f64,
    /// 2 t_w [m].
    two_track: f64,
    /// ½ ρ S_f C_d [kg/m].
    drag_factor: f64,
    /// C_rr R_w [m].
    rolling_factor: f64,
    /// J_i [kg·m²].
    spin_inertia: f64,
    /// G² f_v [N·m·s/rad].
    wheel_friction: f64,
    /// M g sin θ [N].
    grade_force: f64,
    /// Cornering stiffness per wheel [N/rad].
    cornering: [f64; 4],
    /// The atan kernel of the tyre model: libm's bits (default) or the `fast` scheme's own.
    kernels: Kernels,
}

impl RhsContext {
    /// The constants of `p` with the road-wheel angles `delta_wheel` [rad] held (spec vehicle §7).
    pub fn new(p: &Params, delta_wheel: &[f64; 4]) -> Self {
        let l = p.wheelbase_m();
        let mg = p.mass_kg * p.gravity_mps2 * math::cos(p.grade_rad);
        let mut ctx = Self {
            p: *p,
            delta_wheel: [0.0; 4],
            sin_cos_delta: [(0.0, 1.0); 4],
            pos: core::array::from_fn(|i| p.wheel_position_m(i)),
            fz_static: (mg * p.lr_m / (2.0 * l), mg * p.lf_m / (2.0 * l)),
            mass_height: p.mass_kg * p.cg_height_m,
            two_wheelbase: 2.0 * l,
            two_track: 2.0 * p.track_width_m,
            drag_factor: 0.5 * p.air_density_kgpm3 * p.frontal_area_m2 * p.drag_coeff,
            rolling_factor: p.rolling_coeff * p.wheel_radius_m,
            spin_inertia: p.wheel_spin_inertia_kgm2(),
            wheel_friction: p.wheel_friction_nms(),
            grade_force: grade_force(p),
            cornering: core::array::from_fn(|i| p.cornering_stiffness_npr(i)),
            kernels: Kernels::Libm,
        };
        ctx.set_steering(delta_wheel);
        ctx
    }

    /// Holds new road-wheel angles `delta_wheel` [rad] (one sin/cos per wheel, spec vehicle §7).
    #[inline]
    pub fn set_steering(&mut self, delta_wheel: &[f64; 4]) {
        self.delta_wheel = *delta_wheel;
        self.sin_cos_delta = match self.p.kinematics {
            Kinematics::Exact => core::array::from_fn(|i| math::sin_cos(delta_wheel[i])),
            Kinematics::Linear => [(0.0, 1.0); 4],
        };
    }

    /// The atan kernel of the slip angles and the Magic Formula: [`Kernels::Libm`] (default, the
    /// `reference` scheme) or [`Kernels::Own`] (the `fast` scheme, ≤ 1 ulp, other bits).
    #[inline]
    pub fn set_kernels(&mut self, kernels: Kernels) {
        self.kernels = kernels;
    }

    /// The parameters.
    #[inline]
    pub fn params(&self) -> &Params {
        &self.p
    }

    /// The held road-wheel angles δ_i [rad].
    #[inline]
    pub fn delta_wheel(&self) -> &[f64; 4] {
        &self.delta_wheel
    }

    /// [`crate::load_transfer::normal_loads`] from the stored constants (same operations, same bits).
    #[inline(always)]
    fn normal_loads(&self, ax_f: f64, ay_f: f64) -> [f64; 4] {
        let (front, rear) = self.fz_static;
        let dx = self.mass_height * ax_f / self.two_wheelbase;
        let dy = self.mass_height * ay_f / self.two_track;
        core::array::from_fn(|i| {
            let fz = if is_front(i) { front - dx } else { rear + dx } + side_sign(i) * dy;
            math::max(fz, 0.0)
        })
    }
}

/// The vehicle ODE right-hand side (spec vehicle §1 body, §2 wheels, §3 tyres and loads, §4
/// resistances): returns dx/dt as a [`State`] (whose `energy` field holds the [`Powers`]) and the
/// [`Diagnostics`]. Cannot fail; pure and deterministic (fixed summation order, libm only).
///
/// Per wheel i: F_z from the lagged â (§3.4); contact velocity (§2.2); κ (§2.3, floor §2.4);
/// α (§3.2); F_x0 = F_z μ_x(κ) (§3.1), F_y0 = C_α α; friction circle (§3.3); T_load = R_w F_x + M_rr
/// (§2.1); J_i dΩ/dt = T_drive − T_load − G² f_v Ω (§2.1, Decision 7). Body: §1 with drag and grade
/// (§4); dâ/dt = (Σf/M − â)/τ_lt (§3.4).
///
/// Inside an integrator with held inputs prefer [`rhs_with`] / [`derivative_with`] and one
/// [`RhsContext`] per period: same bits, without the per-call constants and steering sin/cos.
pub fn rhs(p: &Params, s: &State, inp: &Inputs) -> (State, Diagnostics) {
    rhs_with(&RhsContext::new(p, &inp.delta_wheel), s, &inp.wheel_torque)
}

/// [`rhs`] with the constants and held wheel angles of `ctx` and the wheel drive torques
/// `wheel_torque` = G·T_em,i [N·m] (spec vehicle §7). Bit-identical to [`rhs`].
pub fn rhs_with(ctx: &RhsContext, s: &State, wheel_torque: &[f64; 4]) -> (State, Diagnostics) {
    let mut dg = Diagnostics::default();
    let ds = rhs_core(ctx, s, wheel_torque, Some(&mut dg));
    (ds, dg)
}

/// The derivative of [`rhs_with`] without the [`Diagnostics`] (the RK4 stages that only need dx/dt,
/// spec vehicle §7). Bit-identical to `rhs_with(..).0`.
pub fn derivative_with(ctx: &RhsContext, s: &State, wheel_torque: &[f64; 4]) -> State {
    rhs_core(ctx, s, wheel_torque, None)
}

/// The right-hand side; fills every field of `diag` if given (the derivative does not depend on
/// it, and without it nothing of the [`Diagnostics`] is built).
#[inline(always)]
fn rhs_core(
    ctx: &RhsContext,
    s: &State,
    wheel_torque: &[f64; 4],
    mut diag: Option<&mut Diagnostics>,
) -> State {
    let p = &ctx.p;
    let fz_n = ctx.normal_loads(s.ax_f, s.ay_f);
    let rw = p.wheel_radius_m;
    let v_eps = p.slip_speed_floor_mps;
    let mut body_f = [(0.0, 0.0); 4];
    let mut d_wheel = [0.0; 4];
    let mut slip_p = [0.0; 4];
    let mut drive_p = [0.0; 4];
    let mut roll_p = [0.0; 4];
    let mut fric_p = [0.0; 4];
    let pos = &ctx.pos;
    // The wheels are evaluated phase by phase (all contact velocities and slips, then each
    // transcendental function for the four wheels in a row): the four chains are independent, so
    // this only reorders them — every value is computed with the same operations as wheel by wheel.
    // The four-wheel atan, sin and tanh phases are evaluated together (math::atan4, math::sin4,
    // math::tanh4: the bits of the scalar libm calls).
    let (s_psi, c_psi) = math::sin_cos(s.psi);
    let cv: [ContactVelocity; 4] =
        core::array::from_fn(|i| contact_velocity(s.vx, s.vy, s.r, pos[i].0, pos[i].1, ctx.sin_cos_delta[i]));
    let kappa: [f64; 4] = core::array::from_fn(|i| slip_ratio(rw * s.wheel_speed[i], cv[i].u_mps, v_eps));
    let alpha = slip_angles_with(p.kinematics, &cv, &ctx.delta_wheel, s.vx, v_eps, ctx.kernels);
    let fx0: [f64; 4] = match p.longitudinal_tyre {
        LongitudinalTyre::MagicFormula => {
            // magic_formula (§3.1), F_x0 = F_z D sin(C atan(Bκ − E(Bκ − atan Bκ))).
            let (b, c, d, e) = (p.mf_b, p.mf_c, p.friction_coeff, p.mf_e);
            let bk: [f64; 4] = core::array::from_fn(|i| b * kappa[i]);
            let a1 = math::atan4_with(bk, ctx.kernels);
            let a2 = math::atan4_with(core::array::from_fn(|i| bk[i] - e * (bk[i] - a1[i])), ctx.kernels);
            let sn = math::sin4(core::array::from_fn(|i| c * a2[i]));
            core::array::from_fn(|i| fz_n[i] * (d * sn[i]))
        }
        _ => core::array::from_fn(|i| longitudinal_force(p, kappa[i], fz_n[i])),
    };
    // rolling_moment (§4) with C_rr R_w stored.
    let th = math::tanh4(core::array::from_fn(|i| rw * s.wheel_speed[i] / p.rolling_smoothing_mps));
    for i in 0..4 {
        let sc = ctx.sin_cos_delta[i];
        let cv = cv[i];
        let omega = s.wheel_speed[i];
        let fz = fz_n[i];
        let f = friction_circle(p.friction_coeff, fz, fx0[i], lateral_force(ctx.cornering[i], alpha[i]));
        let mrr = ctx.rolling_factor * fz * th[i];
        let t_load = rw * f.fx_n + mrr;
        // spin_acceleration (§2.1) with G² f_v and J_i stored.
        d_wheel[i] = (wheel_torque[i] - t_load - ctx.wheel_friction * omega) / ctx.spin_inertia;
        body_f[i] = body::to_body(f.fx_n, f.fy_n, sc);
        slip_p[i] = f.fx_n * (rw * omega - cv.u_mps) - f.fy_n * cv.w_mps;
        drive_p[i] = wheel_torque[i] * omega;
        roll_p[i] = mrr * omega;
        fric_p[i] = ctx.wheel_friction * omega * omega;
        if let Some(dg) = diag.as_deref_mut() {
            dg.fx_n[i] = f.fx_n;
            dg.fy_n[i] = f.fy_n;
            dg.slip_ratio[i] = kappa[i];
            dg.slip_angle_rad[i] = alpha[i];
            dg.friction_use[i] = f.friction_use;
            dg.load_torque_nm[i] = t_load;
            dg.rolling_moment_nm[i] = mrr;
            dg.contact_u_mps[i] = cv.u_mps;
            dg.contact_w_mps[i] = cv.w_mps;
        }
    }
    let bf = BodyForces::sum(&body_f, pos);
    // aero_drag (§4) with ½ρS_fC_d stored; body::accelerations with drag and grade force reused.
    let drag = ctx.drag_factor * s.vx * math::abs(s.vx);
    let (ax, ay) = ((bf.fx_n - drag - ctx.grade_force) / p.mass_kg, bf.fy_n / p.mass_kg);
    let (dvx, dvy, dr) = body::velocity_rates(p, ax, ay, bf.mz_nm, s.vx, s.vy, s.r);
    // body::position_rates (§1) with sin/cos ψ from above.
    let (dx, dy) = (s.vx * c_psi - s.vy * s_psi, s.vx * s_psi + s.vy * c_psi);
    let pair = |a: &[f64; 4]| (a[0] + a[2]) + (a[1] + a[3]);
    let powers = Powers {
        drive_w: pair(&drive_p),
        slip_w: pair(&slip_p),
        drag_w: drag * s.vx,
        rolling_w: pair(&roll_p),
        friction_w: pair(&fric_p),
        grade_w: ctx.grade_force * s.vx,
    };
    if let Some(dg) = diag {
        dg.fz_n = fz_n;
        dg.ax_mps2 = ax;
        dg.ay_mps2 = ay;
        dg.drag_n = drag;
        dg.body = bf;
        dg.powers = powers;
    }
    State {
        vx: dvx,
        vy: dvy,
        r: dr,
        x: dx,
        y: dy,
        psi: s.r,
        ax_f: lag_rate(p, bf.fx_n / p.mass_kg, s.ax_f),
        ay_f: lag_rate(p, bf.fy_n / p.mass_kg, s.ay_f),
        wheel_speed: d_wheel,
        energy: Energy {
            drive_j: powers.drive_w,
            slip_j: powers.slip_w,
            drag_j: powers.drag_w,
            rolling_j: powers.rolling_w,
            friction_j: powers.friction_w,
            grade_j: powers.grade_w,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The held-input entry points give the bits of [`rhs`] (the coupled integrator relies on it).
    #[test]
    fn held_context_matches_rhs_bit_for_bit() {
        let p = Params::paper();
        let mut s = State::rolling(&p, 20.0);
        s.vy = -0.105;
        s.r = 0.087;
        s.psi = 0.3;
        s.ax_f = 0.08;
        s.ay_f = 1.74;
        s.wheel_speed = [68.3, 68.2, 67.9, 67.8];
        let mut ctx = RhsContext::new(&p, &[0.0; 4]);
        for delta in [0.0, 0.02, -0.05] {
            let inp = Inputs::from_steering(&p, delta, [23.0, 18.0, 22.0, 17.0]);
            ctx.set_steering(&inp.delta_wheel);
            let (ds, dg) = rhs(&p, &s, &inp);
            assert_eq!(rhs_with(&ctx, &s, &inp.wheel_torque), (ds, dg));
            assert_eq!(derivative_with(&ctx, &s, &inp.wheel_torque), ds);
        }
    }

    /// The `fast` scheme's atan kernel (≤ 1 ulp, other bits) moves the derivatives only at
    /// rounding level, and does move some; with `Kernels::Libm` set back the bits are libm's.
    #[test]
    fn own_atan_kernel_changes_bits_only_at_rounding_level() {
        let p = Params::paper();
        let inp = Inputs::from_steering(&p, 0.02, [23.0, 18.0, 22.0, 17.0]);
        let v = |d: &State| {
            [d.vx, d.vy, d.r, d.wheel_speed[0], d.wheel_speed[1], d.wheel_speed[2], d.wheel_speed[3]]
        };
        let mut differ = 0;
        for j in 0..2000 {
            let mut s = State::rolling(&p, 20.0);
            s.vy = -0.105 + 1e-4 * j as f64;
            s.r = 0.087;
            s.wheel_speed = core::array::from_fn(|i| 67.0 + 0.001 * (j * (i + 1)) as f64);
            let mut ctx = RhsContext::new(&p, &inp.delta_wheel);
            let libm = derivative_with(&ctx, &s, &inp.wheel_torque);
            ctx.set_kernels(Kernels::Own);
            let own = derivative_with(&ctx, &s, &inp.wheel_torque);
            differ += (v(&libm) != v(&own)) as u32;
            for (x, y) in v(&libm).iter().zip(&v(&own)) {
                assert!((x - y).abs() <= 1e-12 * x.abs().max(1.0), "{x:e} vs {y:e}");
            }
            ctx.set_kernels(Kernels::Libm);
            assert_eq!(derivative_with(&ctx, &s, &inp.wheel_torque), libm);
        }
        assert!(differ > 0, "the own kernel is not in use");
    }
}
