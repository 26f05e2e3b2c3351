//! The vehicle right-hand side: all forces, torques and loads from one state (spec vehicle §1–§4,
//! §6.5 #10, §7). It is evaluated inside every RK4 stage of the coupled integrator.

use crate::body::{self, BodyForces};
use crate::load_transfer::{lag_rate, normal_loads};
use crate::math;
use crate::params::{Kinematics, Params};
use crate::resistance::{aero_drag, grade_force, rolling_moment};
use crate::state::{Energy, Inputs, State};
use crate::tyre::{friction_circle, lateral_force, longitudinal_force};
use crate::wheel::{contact_velocity, slip_angle, slip_ratio, spin_acceleration};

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

/// The vehicle ODE right-hand side (spec vehicle §1 body, §2 wheels, §3 tyres and loads, §4
/// resistances): returns dx/dt as a [`State`] (whose `energy` field holds the [`Powers`]) and the
/// [`Diagnostics`]. Cannot fail; pure and deterministic (fixed summation order, libm only).
///
/// Per wheel i: F_z from the lagged â (§3.4); contact velocity (§2.2); κ (§2.3, floor §2.4);
/// α (§3.2); F_x0 = F_z μ_x(κ) (§3.1), F_y0 = C_α α; friction circle (§3.3); T_load = R_w F_x + M_rr
/// (§2.1); J_i dΩ/dt = T_drive − T_load − G² f_v Ω (§2.1, Decision 7). Body: §1 with drag and grade
/// (§4); dâ/dt = (Σf/M − â)/τ_lt (§3.4).
pub fn rhs(p: &Params, s: &State, inp: &Inputs) -> (State, Diagnostics) {
    let mut dg = Diagnostics { fz_n: normal_loads(p, s.ax_f, s.ay_f), ..Diagnostics::default() };
    let rw = p.wheel_radius_m;
    let v_eps = p.slip_speed_floor_mps;
    let mut body_f = [(0.0, 0.0); 4];
    let mut pos = [(0.0, 0.0); 4];
    let mut d_wheel = [0.0; 4];
    let mut slip_p = [0.0; 4];
    let mut drive_p = [0.0; 4];
    let mut roll_p = [0.0; 4];
    let mut fric_p = [0.0; 4];
    for i in 0..4 {
        let delta = inp.delta_wheel[i];
        let sc = match p.kinematics {
            Kinematics::Exact => math::sin_cos(delta),
            Kinematics::Linear => (0.0, 1.0),
        };
        pos[i] = p.wheel_position_m(i);
        let cv = contact_velocity(s.vx, s.vy, s.r, pos[i].0, pos[i].1, sc);
        let omega = s.wheel_speed[i];
        let fz = dg.fz_n[i];
        let kappa = slip_ratio(rw * omega, cv.u_mps, v_eps);
        let alpha = slip_angle(p.kinematics, cv, delta, s.vx, v_eps);
        let f = friction_circle(
            p.friction_coeff,
            fz,
            longitudinal_force(p, kappa, fz),
            lateral_force(p.cornering_stiffness_npr(i), alpha),
        );
        let mrr = rolling_moment(p, fz, omega);
        let t_load = rw * f.fx_n + mrr;
        d_wheel[i] = spin_acceleration(p, inp.wheel_torque[i], t_load, omega);
        body_f[i] = body::to_body(f.fx_n, f.fy_n, sc);
        slip_p[i] = f.fx_n * (rw * omega - cv.u_mps) - f.fy_n * cv.w_mps;
        drive_p[i] = inp.wheel_torque[i] * omega;
        roll_p[i] = mrr * omega;
        fric_p[i] = p.wheel_friction_nms() * omega * omega;
        dg.fx_n[i] = f.fx_n;
        dg.fy_n[i] = f.fy_n;
        dg.slip_ratio[i] = kappa;
        dg.slip_angle_rad[i] = alpha;
        dg.friction_use[i] = f.friction_use;
        dg.load_torque_nm[i] = t_load;
        dg.rolling_moment_nm[i] = mrr;
        dg.contact_u_mps[i] = cv.u_mps;
        dg.contact_w_mps[i] = cv.w_mps;
    }
    let bf = BodyForces::sum(&body_f, &pos);
    let (ax, ay) = body::accelerations(p, &bf, s.vx);
    let (dvx, dvy, dr) = body::velocity_rates(p, ax, ay, bf.mz_nm, s.vx, s.vy, s.r);
    let (dx, dy) = body::position_rates(s.vx, s.vy, s.psi);
    let drag = aero_drag(p, s.vx);
    let pair = |a: &[f64; 4]| (a[0] + a[2]) + (a[1] + a[3]);
    let powers = Powers {
        drive_w: pair(&drive_p),
        slip_w: pair(&slip_p),
        drag_w: drag * s.vx,
        rolling_w: pair(&roll_p),
        friction_w: pair(&fric_p),
        grade_w: grade_force(p) * s.vx,
    };
    dg.ax_mps2 = ax;
    dg.ay_mps2 = ay;
    dg.drag_n = drag;
    dg.body = bf;
    dg.powers = powers;
    let ds = State {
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
    };
    (ds, dg)
}
