//! The vehicle's ODE state and inputs (spec vehicle §1, §2.1, §3.4, §6.5 #10, §7).

use crate::params::Params;
use numerics::gateway as math;
use serde::{Deserialize, Serialize};

/// Energy accumulators [J], integrated as ODE states in the same RK4 (spec vehicle §6.5 #10).
/// Their derivatives are the powers of [`crate::Powers`]. Over a run,
/// `drive_j = ΔE_kin + slip_j + drag_j + rolling_j + friction_j + grade_j`
/// ([`State::energy_residual_j`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Energy {
    /// ∫ Σ T_drive,i Ω_i dt: mechanical energy delivered by the motors to the wheels [J].
    pub drive_j: f64,
    /// ∫ Σ (F_x,i (R_wΩ_i − u_i) − F_y,i w_i) dt: tyre slip losses [J].
    pub slip_j: f64,
    /// ∫ F_aero v_x dt: aerodynamic drag work [J].
    pub drag_j: f64,
    /// ∫ Σ M_rr,i Ω_i dt: rolling-resistance losses [J].
    pub rolling_j: f64,
    /// ∫ Σ G² f_v Ω_i² dt: motor viscous friction losses [J].
    pub friction_j: f64,
    /// ∫ M g sin θ v_x dt: work against the grade (potential energy gained) [J].
    pub grade_j: f64,
}

impl Energy {
    /// `self + k·d` component-wise (RK4 stage arithmetic, spec vehicle §7).
    #[inline]
    pub fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            drive_j: self.drive_j + k * d.drive_j,
            slip_j: self.slip_j + k * d.slip_j,
            drag_j: self.drag_j + k * d.drag_j,
            rolling_j: self.rolling_j + k * d.rolling_j,
            friction_j: self.friction_j + k * d.friction_j,
            grade_j: self.grade_j + k * d.grade_j,
        }
    }

    /// Total dissipated plus grade energy E_diss [J] (spec vehicle §6.5 #10).
    #[inline]
    pub fn dissipated_j(&self) -> f64 {
        self.slip_j + self.drag_j + self.rolling_j + self.friction_j + self.grade_j
    }
}

/// The vehicle state (spec vehicle §7): body velocities and pose, the two load-transfer lag
/// states, the four wheel speeds and the energy accumulators. Code wheel order (§0.2):
/// 0 = front right (M1), 1 = rear right (M2), 2 = front left (M3), 3 = rear left (M4).
///
/// The wheel speed **is** the motor speed (times G): the coupled integrator must hold it only here,
/// never in a second copy in the motor model (§2.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Longitudinal velocity of the CG in the body frame v_x [m/s].
    pub vx: f64,
    /// Lateral velocity of the CG in the body frame v_y, + left [m/s].
    pub vy: f64,
    /// Yaw rate r = dψ/dt, + counter-clockwise [rad/s].
    pub r: f64,
    /// Ground-frame position X [m].
    pub x: f64,
    /// Ground-frame position Y [m].
    pub y: f64,
    /// Heading ψ [rad] (not wrapped).
    pub psi: f64,
    /// Lagged longitudinal ground-force acceleration â_x for the load transfer [m/s²] (§3.4).
    pub ax_f: f64,
    /// Lagged lateral ground-force acceleration â_y for the load transfer [m/s²] (§3.4).
    pub ay_f: f64,
    /// Wheel speeds Ω_i, mechanical [rad/s]; the motor speed is G·Ω_i.
    pub wheel_speed: [f64; 4],
    /// Energy accumulators [J].
    pub energy: Energy,
}

impl State {
    /// `self + k·d` component-wise, in a fixed order (RK4 stage arithmetic, spec vehicle §7).
    #[inline]
    pub fn axpy(&self, k: f64, d: &Self) -> Self {
        Self {
            vx: self.vx + k * d.vx,
            vy: self.vy + k * d.vy,
            r: self.r + k * d.r,
            x: self.x + k * d.x,
            y: self.y + k * d.y,
            psi: self.psi + k * d.psi,
            ax_f: self.ax_f + k * d.ax_f,
            ay_f: self.ay_f + k * d.ay_f,
            wheel_speed: core::array::from_fn(|i| self.wheel_speed[i] + k * d.wheel_speed[i]),
            energy: self.energy.axpy(k, &d.energy),
        }
    }

    /// At rest at the origin, heading +X (spec vehicle §6.2).
    pub const fn at_rest() -> Self {
        Self {
            vx: 0.0,
            vy: 0.0,
            r: 0.0,
            x: 0.0,
            y: 0.0,
            psi: 0.0,
            ax_f: 0.0,
            ay_f: 0.0,
            wheel_speed: [0.0; 4],
            energy: Energy {
                drive_j: 0.0,
                slip_j: 0.0,
                drag_j: 0.0,
                rolling_j: 0.0,
                friction_j: 0.0,
                grade_j: 0.0,
            },
        }
    }

    /// Straight running at `v` [m/s] with every wheel at Ω = v/R_w (zero slip) and â = 0: the flying
    /// start of Test 2-HS (spec vehicle §6.3).
    pub fn rolling(p: &Params, v: f64) -> Self {
        let w = v / p.wheel_radius_m;
        Self { vx: v, wheel_speed: [w; 4], ..Self::at_rest() }
    }

    /// Kinetic energy E_kin = ½M(v_x² + v_y²) + ½J_z r² + Σ½J_iΩ_i² [J] (spec vehicle §6.5 #10).
    pub fn kinetic_energy_j(&self, p: &Params) -> f64 {
        let ji = p.wheel_spin_inertia_kgm2();
        let w = &self.wheel_speed;
        let spin = (w[0] * w[0] + w[2] * w[2]) + (w[1] * w[1] + w[3] * w[3]);
        0.5 * p.mass_kg * (self.vx * self.vx + self.vy * self.vy)
            + 0.5 * p.yaw_inertia_kgm2 * self.r * self.r
            + 0.5 * ji * spin
    }

    /// Energy-balance residual E_in − ΔE_kin − E_diss [J] between `start` and `self` (spec vehicle
    /// §6.5 #10); divide by `self.energy.drive_j − start.energy.drive_j` for the relative residual.
    pub fn energy_residual_j(&self, p: &Params, start: &Self) -> f64 {
        let e_in = self.energy.drive_j - start.energy.drive_j;
        let diss = self.energy.dissipated_j() - start.energy.dissipated_j();
        e_in - (self.kinetic_energy_j(p) - start.kinetic_energy_j(p)) - diss
    }

    /// Body sideslip angle β = atan2(v_y, v_x) [rad] (spec vehicle §8, β ≈ v_y/v_x).
    #[inline]
    pub fn sideslip_rad(&self) -> f64 {
        math::atan2(self.vy, self.vx)
    }
}

/// Inputs held over one control period (spec vehicle §7): wheel steering angles and wheel drive
/// torques, code wheel order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// Road-wheel angles δ_i [rad] (δ_2 = δ_4 = 0; from [`crate::steering::wheel_angles_for`]).
    pub delta_wheel: [f64; 4],
    /// Drive torque applied to each wheel by its motor, G·T_em,i [N·m] (air-gap torque referred to
    /// the wheel; the motor's viscous friction and rotor inertia are **not** subtracted here, they
    /// are in [`crate::rhs`]).
    pub wheel_torque: [f64; 4],
}

impl Inputs {
    /// Inputs from the bicycle steering angle `delta` [rad] through the geometry of `p` (spec
    /// vehicle §5.1) and the wheel drive torques [N·m].
    #[inline]
    pub fn from_steering(p: &Params, delta: f64, wheel_torque: [f64; 4]) -> Self {
        Self { delta_wheel: crate::steering::wheel_angles_for(p, delta), wheel_torque }
    }
}
