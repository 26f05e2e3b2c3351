//! Motor and shaft parameters (spec motor-control §0 Table 1, §8.1).

use crate::ParamError;
use crate::math::Real;
use numerics::validate::{in_range, non_negative, positive};
use serde::{Deserialize, Serialize};

/// IPMSM electrical parameters. Defaults: Table 1 with the `table1_reproduce` current limit (94 A).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorParams {
    /// Stator resistance R_s [Ω]. Default 0.45.
    pub rs_ohm: f64,
    /// d-axis inductance L_d [H]. Default 0.54e-3.
    pub ld_h: f64,
    /// q-axis inductance L_q [H]. Default 1.05e-3.
    pub lq_h: f64,
    /// Permanent-magnet flux linkage Φ_f [Wb]. Default 0.148.
    pub flux_pm_wb: f64,
    /// Pole pairs p [–]. Default 3.
    pub pole_pairs: u32,
    /// Current limit |I_s| max, phase peak [A]. Default 94 (`table1_reproduce`, spec §4.4).
    pub i_max_a: f64,
    /// Stator voltage-vector limit V_sn used by the base-speed formulas [V] (peak phase). Default 230.
    pub v_sn_v: f64,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self::table1_reproduce()
    }
}

impl MotorParams {
    /// Table 1 with I_max = 94 A, which reproduces the paper's 65.55 N·m and 466.81 rad/s (spec §4.4).
    pub const fn table1_reproduce() -> Self {
        Self {
            rs_ohm: 0.45,
            ld_h: 0.54e-3,
            lq_h: 1.05e-3,
            flux_pm_wb: 0.148,
            pole_pairs: 3,
            i_max_a: 94.0,
            v_sn_v: 230.0,
        }
    }

    /// Table 1 as printed, I_max = 100 A (gives 70.11 N·m, 460.97 rad/s; spec §4.4, E8).
    pub const fn table1_stated() -> Self {
        let mut p = Self::table1_reproduce();
        p.i_max_a = 100.0;
        p
    }

    /// Looks up a named preset.
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "table1_reproduce" => Some(Self::table1_reproduce()),
            "table1_stated" => Some(Self::table1_stated()),
            _ => None,
        }
    }

    /// Validates every field (signs, finiteness, L_q ≥ L_d is *not* required but L_d, L_q > 0 is).
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("motor.rs_ohm", "", self.rs_ohm)?;
        positive("motor.ld_h", "", self.ld_h)?;
        positive("motor.lq_h", "", self.lq_h)?;
        positive("motor.flux_pm_wb", "", self.flux_pm_wb)?;
        in_range("motor.pole_pairs", "", self.pole_pairs as f64, 1.0, 64.0, "must be an integer in 1..=64")?;
        positive("motor.i_max_a", "", self.i_max_a)?;
        positive("motor.v_sn_v", "", self.v_sn_v)?;
        Ok(())
    }

    /// Saliency ΔL = L_q − L_d [H].
    #[inline]
    pub fn delta_l(&self) -> f64 {
        self.lq_h - self.ld_h
    }

    /// Pole pairs as f64.
    #[inline]
    pub fn p(&self) -> f64 {
        self.pole_pairs as f64
    }

    /// Returns a copy with every electrical parameter scaled (for controller-model mismatch studies).
    pub fn scaled(&self, rs: f64, ld: f64, lq: f64, flux: f64) -> Self {
        Self {
            rs_ohm: self.rs_ohm * rs,
            ld_h: self.ld_h * ld,
            lq_h: self.lq_h * lq,
            flux_pm_wb: self.flux_pm_wb * flux,
            ..*self
        }
    }
}

/// What a controller believes about the machine (spec motor-control §3.1, §4, §5.1): R̂_s, L̂_d,
/// L̂_q, Φ̂_f and p in the controller's scalar `T` (f64 in the simulator, f32 on the MCU). Shared by
/// the DTC estimator and MTPA (`dtc`) and the MRAS observer (`observer`). It may differ from the
/// true plant (robustness studies, spec §5.5): build it with [`MotorModel::from_motor`] on
/// [`MotorParams::scaled`] for a mismatch.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorModel<T = f64> {
    /// Stator resistance R̂_s \[Ω\]. Default 0.45 (Table 1).
    pub rs_ohm: T,
    /// d-axis inductance L̂_d \[H\]. Default 0.54e-3.
    pub ld_h: T,
    /// q-axis inductance L̂_q \[H\]. Default 1.05e-3.
    pub lq_h: T,
    /// Permanent-magnet flux linkage Φ̂_f \[Wb\]. Default 0.148.
    pub flux_pm_wb: T,
    /// Pole pairs p \[–\] as a scalar (converts between electrical and mechanical speed). Default 3.
    pub pole_pairs: T,
}

impl<T: Real> Default for MotorModel<T> {
    fn default() -> Self {
        Self::from_motor(&MotorParams::default())
    }
}

impl<T: Real> MotorModel<T> {
    /// Takes R_s, L_d, L_q, Φ_f and p from plant parameters (each rounded to `T`).
    pub fn from_motor(m: &MotorParams) -> Self {
        Self {
            rs_ohm: T::from_f64(m.rs_ohm),
            ld_h: T::from_f64(m.ld_h),
            lq_h: T::from_f64(m.lq_h),
            flux_pm_wb: T::from_f64(m.flux_pm_wb),
            pole_pairs: T::from_f64(m.p()),
        }
    }

    /// Converts to another scalar type (through f64).
    pub fn cast<U: Real>(&self) -> MotorModel<U> {
        MotorModel {
            rs_ohm: U::from_f64(self.rs_ohm.to_f64()),
            ld_h: U::from_f64(self.ld_h.to_f64()),
            lq_h: U::from_f64(self.lq_h.to_f64()),
            flux_pm_wb: U::from_f64(self.flux_pm_wb.to_f64()),
            pole_pairs: U::from_f64(self.pole_pairs.to_f64()),
        }
    }
}

/// Shaft mechanics (spec motor-control §1.3, §8.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MechParams {
    /// Total inertia on the shaft J [kg·m²]. Default 0.02 (Test 1 bench, spec §8.1).
    pub inertia_kgm2: f64,
    /// Viscous friction f [N·m·s/rad] on the mechanical speed. Default 0.005.
    pub friction_nms: f64,
}

impl Default for MechParams {
    fn default() -> Self {
        Self { inertia_kgm2: 0.02, friction_nms: 0.005 }
    }
}

impl MechParams {
    /// Validates: J > 0, f ≥ 0.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("mechanics.inertia_kgm2", "", self.inertia_kgm2)?;
        non_negative("mechanics.friction_nms", "", self.friction_nms)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_bad_values_name_the_field() {
        MotorParams::table1_reproduce().validate().unwrap();
        MotorParams::table1_stated().validate().unwrap();
        let mut p = MotorParams::table1_reproduce();
        p.ld_h = -1e-3;
        assert_eq!(p.validate().unwrap_err().field, "motor.ld_h");
        p.ld_h = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field, "motor.ld_h");
        let mut p = MotorParams::table1_reproduce();
        p.pole_pairs = 0;
        assert_eq!(p.validate().unwrap_err().field, "motor.pole_pairs");
        assert_eq!(MotorParams::preset("table1_stated").unwrap().i_max_a, 100.0);
        assert!(MotorParams::preset("nope").is_none());
    }
}
