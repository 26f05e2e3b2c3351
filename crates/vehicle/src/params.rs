//! Vehicle parameters: all of spec vehicle §0.3, plus Decisions 7 (gear ratio) and 8 (motor rotor
//! inertia and viscous friction).
//!
//! A plain serde struct (`deny_unknown_fields`, missing fields take the [`Params::paper`] value), so a
//! TOML table such as `[vehicle] mass_kg = 1600.0` overrides only what it names.

use crate::ParamError;
use crate::steering::SteeringGeometry;
use crate::tyre::LongitudinalTyre;
use numerics::validate::{in_range, non_negative, positive};
use serde::{Deserialize, Serialize};

/// Kinematic fidelity of the tyre/body coupling (spec vehicle §8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kinematics {
    /// The full nonlinear four-wheel equations of §1–§3 (atan slip angles, sin/cos δ projection,
    /// d·r terms in the contact velocities). Default.
    #[default]
    Exact,
    /// The "linear mode" of §8: cos δ = 1, sin δ = 0 in the force projection and the contact
    /// velocities, and the small-angle slip angle α_i = δ_i − (v_y + r·x_i)/max(|v_x|, v_ε) (the
    /// d·r term dropped from its denominator). With parallel steering and F_x = 0 this is exactly
    /// the linear single-track model of `linear_single_track_step.csv`.
    Linear,
}

/// All vehicle parameters (spec vehicle §0.3; Decisions 7, 8). SI units; every field's doc gives
/// its symbol, unit and default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// Total vehicle mass M, wheels included [kg]. Default 1562 (Table 2).
    pub mass_kg: f64,
    /// Yaw moment of inertia J_z [kg·m²]. Default 2630 (Table 2 "J_v").
    pub yaw_inertia_kgm2: f64,
    /// Rotating inertia per wheel J_w, without the motor rotor [kg·m²]. Default 1.284 (Table 2).
    pub wheel_inertia_kgm2: f64,
    /// Motor rotor inertia J_m on the motor shaft [kg·m²]. Default 0.02 (Decision 8). It is seen on
    /// the wheel as G²·J_m.
    pub motor_inertia_kgm2: f64,
    /// Motor viscous friction f_v on the motor shaft [N·m·s/rad]. Default 0.005 (Decision 8). It is
    /// seen on the wheel as G²·f_v·Ω.
    pub motor_friction_nms: f64,
    /// Gear ratio G between motor and wheel, motor speed = G·Ω_wheel [-]. Default 1.0 (direct
    /// drive, Decision 7).
    pub gear_ratio: f64,
    /// Distance CG → front axle L_f [m]. Default 1.104 (Table 2).
    pub lf_m: f64,
    /// Distance CG → rear axle L_r [m]. Default 1.421 (Table 2).
    pub lr_m: f64,
    /// CG height h [m]. Default 0.5 (Table 2).
    pub cg_height_m: f64,
    /// Track width t_w, front = rear (half track d = t_w/2) [m]. Default 1.50 (proposed, §3.5).
    pub track_width_m: f64,
    /// Wheel rolling radius R_w [m]. Default 0.294 (Table 2).
    pub wheel_radius_m: f64,
    /// Air density ρ [kg/m³]. Default 1.2 (Table 2).
    pub air_density_kgpm3: f64,
    /// Frontal area S_f [m²]. Default 2.04 (Table 2).
    pub frontal_area_m2: f64,
    /// Drag coefficient C_d [-]. Default 0.25 (Table 2).
    pub drag_coeff: f64,
    /// Rolling-resistance coefficient C_rr [-]. Default 0.01 (Table 2).
    pub rolling_coeff: f64,
    /// Cornering stiffness **per front tyre** C_αf [N/rad]. Default 37407 (Table 2, §3.2).
    pub cornering_stiffness_front_npr: f64,
    /// Cornering stiffness **per rear tyre** C_αr [N/rad]. Default 51918 (Table 2, §3.2).
    pub cornering_stiffness_rear_npr: f64,
    /// Peak road friction μ (Magic-Formula D and friction-circle radius) [-]. Default 1.0 (proposed).
    pub friction_coeff: f64,
    /// Longitudinal tyre law (§3.1; Decision 4). Default Magic Formula.
    pub longitudinal_tyre: LongitudinalTyre,
    /// Magic-Formula stiffness factor B [-]. Default 10 (proposed, §3.1).
    pub mf_b: f64,
    /// Magic-Formula shape factor C [-]. Default 1.9.
    pub mf_c: f64,
    /// Magic-Formula curvature factor E [-]. Default 0.97.
    pub mf_e: f64,
    /// Burckhardt c1 [-]. Default 1.2801 (dry asphalt, §3.1).
    pub burckhardt_c1: f64,
    /// Burckhardt c2 [-]. Default 23.99.
    pub burckhardt_c2: f64,
    /// Burckhardt c3 [-]. Default 0.52.
    pub burckhardt_c3: f64,
    /// Front steering geometry (§5.1). Default Ackermann.
    pub steering: SteeringGeometry,
    /// Exact or linear (§8 anchor) kinematics. Default exact.
    pub kinematics: Kinematics,
    /// Slip regularisation speed v_ε [m/s]. Default 0.5 (proposed, §2.4).
    pub slip_speed_floor_mps: f64,
    /// Rolling-resistance sign smoothing speed v_rr [m/s]. Default 0.05 (proposed, §4).
    pub rolling_smoothing_mps: f64,
    /// Load-transfer acceleration lag τ_lt [s]. Default 0.02 (proposed, §3.4).
    pub load_transfer_lag_s: f64,
    /// Road grade θ, uphill > 0 [rad]. Default 0 (Test 2).
    pub grade_rad: f64,
    /// Gravity g [m/s²]. Default 9.81.
    pub gravity_mps2: f64,
    /// Motor torque limit T_max on the motor shaft [N·m]. Default 65.55 (Table 1); used only by
    /// helper torque laws and checks, never inside [`crate::rhs`].
    pub motor_torque_max_nm: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self::paper()
    }
}

impl Params {
    /// Table 2 of the paper plus the spec's proposals and Decisions 7, 8 (spec vehicle §0.3).
    pub const fn paper() -> Self {
        Self {
            mass_kg: 1562.0,
            yaw_inertia_kgm2: 2630.0,
            wheel_inertia_kgm2: 1.284,
            motor_inertia_kgm2: 0.02,
            motor_friction_nms: 0.005,
            gear_ratio: 1.0,
            lf_m: 1.104,
            lr_m: 1.421,
            cg_height_m: 0.5,
            track_width_m: 1.5,
            wheel_radius_m: 0.294,
            air_density_kgpm3: 1.2,
            frontal_area_m2: 2.04,
            drag_coeff: 0.25,
            rolling_coeff: 0.01,
            cornering_stiffness_front_npr: 37407.0,
            cornering_stiffness_rear_npr: 51918.0,
            friction_coeff: 1.0,
            longitudinal_tyre: LongitudinalTyre::MagicFormula,
            mf_b: 10.0,
            mf_c: 1.9,
            mf_e: 0.97,
            burckhardt_c1: 1.2801,
            burckhardt_c2: 23.99,
            burckhardt_c3: 0.52,
            steering: SteeringGeometry::Ackermann,
            kinematics: Kinematics::Exact,
            slip_speed_floor_mps: 0.5,
            rolling_smoothing_mps: 0.05,
            load_transfer_lag_s: 0.02,
            grade_rad: 0.0,
            gravity_mps2: 9.81,
            motor_torque_max_nm: 65.55,
        }
    }

    /// The §8 constant-speed harness configuration: [`Params::paper`] with no aerodynamic drag, no
    /// rolling resistance, free-rolling tyres (F_x = 0), no motor friction, and the given steering
    /// geometry and kinematics (spec vehicle §8).
    pub const fn linear_anchor(steering: SteeringGeometry, kinematics: Kinematics) -> Self {
        let mut p = Self::paper();
        p.drag_coeff = 0.0;
        p.rolling_coeff = 0.0;
        p.motor_friction_nms = 0.0;
        p.longitudinal_tyre = LongitudinalTyre::FreeRolling;
        p.steering = steering;
        p.kinematics = kinematics;
        p
    }

    /// Looks up a named preset: `"paper"` (spec vehicle §0.3).
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(Self::paper()),
            _ => None,
        }
    }

    /// Validates every field; the error names the field and its unit (spec vehicle §0.3).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("vehicle.mass_kg", "kg", self.mass_kg)?;
        positive("vehicle.yaw_inertia_kgm2", "kg m^2", self.yaw_inertia_kgm2)?;
        positive("vehicle.wheel_inertia_kgm2", "kg m^2", self.wheel_inertia_kgm2)?;
        non_negative("vehicle.motor_inertia_kgm2", "kg m^2", self.motor_inertia_kgm2)?;
        non_negative("vehicle.motor_friction_nms", "N m s/rad", self.motor_friction_nms)?;
        positive("vehicle.gear_ratio", "-", self.gear_ratio)?;
        positive("vehicle.lf_m", "m", self.lf_m)?;
        positive("vehicle.lr_m", "m", self.lr_m)?;
        non_negative("vehicle.cg_height_m", "m", self.cg_height_m)?;
        positive("vehicle.track_width_m", "m", self.track_width_m)?;
        positive("vehicle.wheel_radius_m", "m", self.wheel_radius_m)?;
        non_negative("vehicle.air_density_kgpm3", "kg/m^3", self.air_density_kgpm3)?;
        non_negative("vehicle.frontal_area_m2", "m^2", self.frontal_area_m2)?;
        non_negative("vehicle.drag_coeff", "-", self.drag_coeff)?;
        non_negative("vehicle.rolling_coeff", "-", self.rolling_coeff)?;
        positive("vehicle.cornering_stiffness_front_npr", "N/rad", self.cornering_stiffness_front_npr)?;
        positive("vehicle.cornering_stiffness_rear_npr", "N/rad", self.cornering_stiffness_rear_npr)?;
        positive("vehicle.friction_coeff", "-", self.friction_coeff)?;
        positive("vehicle.mf_b", "-", self.mf_b)?;
        in_range("vehicle.mf_c", "-", self.mf_c, 1e-9, 2.0, "must be in (0, 2]")?;
        in_range("vehicle.mf_e", "-", self.mf_e, -1e9, 1.0, "must be finite and <= 1")?;
        positive("vehicle.burckhardt_c1", "-", self.burckhardt_c1)?;
        positive("vehicle.burckhardt_c2", "-", self.burckhardt_c2)?;
        non_negative("vehicle.burckhardt_c3", "-", self.burckhardt_c3)?;
        positive("vehicle.slip_speed_floor_mps", "m/s", self.slip_speed_floor_mps)?;
        positive("vehicle.rolling_smoothing_mps", "m/s", self.rolling_smoothing_mps)?;
        positive("vehicle.load_transfer_lag_s", "s", self.load_transfer_lag_s)?;
        in_range("vehicle.grade_rad", "rad", self.grade_rad, -1.5, 1.5, "must be in [-1.5, 1.5] rad")?;
        positive("vehicle.gravity_mps2", "m/s^2", self.gravity_mps2)?;
        positive("vehicle.motor_torque_max_nm", "N m", self.motor_torque_max_nm)?;
        Ok(())
    }

    /// Wheelbase L = L_f + L_r [m] (spec vehicle §0.3).
    #[inline]
    pub fn wheelbase_m(&self) -> f64 {
        self.lf_m + self.lr_m
    }

    /// Half track d = t_w/2 [m] (spec vehicle §0.2).
    #[inline]
    pub fn half_track_m(&self) -> f64 {
        0.5 * self.track_width_m
    }

    /// Spin inertia on each wheel J_i = J_w + G²·J_m [kg·m²] (spec vehicle §2.1, Decision 7).
    /// 1.304 kg·m² with the defaults.
    #[inline]
    pub fn wheel_spin_inertia_kgm2(&self) -> f64 {
        self.wheel_inertia_kgm2 + self.gear_ratio * self.gear_ratio * self.motor_inertia_kgm2
    }

    /// Viscous friction seen on the wheel G²·f_v [N·m·s/rad] (spec vehicle Decision 7).
    #[inline]
    pub fn wheel_friction_nms(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.motor_friction_nms
    }

    /// Motor mechanical speed from the wheel speed, G·Ω [rad/s] (spec vehicle Decision 7).
    #[inline]
    pub fn motor_speed_mech(&self, wheel_speed: f64) -> f64 {
        self.gear_ratio * wheel_speed
    }

    /// Drive torque on the wheel from the motor's air-gap torque, G·T_em [N·m] (spec vehicle
    /// Decision 7).
    #[inline]
    pub fn wheel_torque_from_motor(&self, t_em: f64) -> f64 {
        self.gear_ratio * t_em
    }

    /// Body-frame position (x_i, y_i) of wheel `i` (code index 0..4) relative to the CG [m]
    /// (spec vehicle §0.2: 0 = front right, 1 = rear right, 2 = front left, 3 = rear left).
    #[inline]
    pub fn wheel_position_m(&self, i: usize) -> (f64, f64) {
        let d = self.half_track_m();
        match i {
            0 => (self.lf_m, -d),
            1 => (-self.lr_m, -d),
            2 => (self.lf_m, d),
            _ => (-self.lr_m, d),
        }
    }

    /// Cornering stiffness of wheel `i` [N/rad] (spec vehicle §3.2: per tyre).
    #[inline]
    pub fn cornering_stiffness_npr(&self, i: usize) -> f64 {
        if is_front(i) { self.cornering_stiffness_front_npr } else { self.cornering_stiffness_rear_npr }
    }

    /// Understeer gradient K_us = (M/L)(L_r/C_F − L_f/C_R) with axle stiffness C_F = 2C_αf,
    /// C_R = 2C_αr [rad/(m/s²)] (spec vehicle §3.2). 5.173·10⁻³ with the defaults.
    pub fn understeer_gradient(&self) -> f64 {
        let cf = 2.0 * self.cornering_stiffness_front_npr;
        let cr = 2.0 * self.cornering_stiffness_rear_npr;
        self.mass_kg / self.wheelbase_m() * (self.lr_m / cf - self.lf_m / cr)
    }
}

/// True for the steered front wheels, code indices 0 and 2 (spec vehicle §0.2).
#[inline]
pub const fn is_front(i: usize) -> bool {
    i == 0 || i == 2
}

/// Right-side wheels (code 0, 1) get s_y = +1, left (2, 3) get −1 (spec vehicle §3.4).
#[inline]
pub const fn side_sign(i: usize) -> f64 {
    if i < 2 { 1.0 } else { -1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_is_valid_and_derived_values_match_spec() {
        let p = Params::paper();
        p.validate().unwrap();
        assert!((p.wheel_spin_inertia_kgm2() - 1.304).abs() < 1e-12);
        assert!((p.wheelbase_m() - 2.525).abs() < 1e-12);
        assert!((p.understeer_gradient() - 5.173e-3).abs() < 1e-6);
        let ch = numerics::gateway::sqrt(p.wheelbase_m() / p.understeer_gradient());
        assert!((ch - 22.1).abs() < 0.05, "characteristic speed {ch}");
    }

    #[test]
    fn bad_field_is_named_with_unit() {
        let p = Params { track_width_m: -1.0, ..Params::paper() };
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, "vehicle.track_width_m");
        assert_eq!(e.unit, "m");
    }
}
