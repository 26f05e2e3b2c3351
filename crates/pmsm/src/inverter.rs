//! Two-level three-leg voltage-source inverter with ideal switches (spec motor-control §2.1).

use crate::frames::{Abc, AlphaBeta};
use serde::{Deserialize, Serialize};

/// Leg states S_a, S_b, S_c ∈ {0, 1} (1 = upper switch on), packed as bits a = 4, b = 2, c = 1 so that
/// the value reads as the "S_a S_b S_c" string of spec §2.1 in binary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct SwitchState(pub u8);

impl SwitchState {
    /// V0 = 000.
    pub const V0: Self = Self(0b000);
    /// V1 = 100 (0°).
    pub const V1: Self = Self(0b100);
    /// V2 = 110 (60°).
    pub const V2: Self = Self(0b110);
    /// V3 = 010 (120°).
    pub const V3: Self = Self(0b010);
    /// V4 = 011 (180°).
    pub const V4: Self = Self(0b011);
    /// V5 = 001 (240°).
    pub const V5: Self = Self(0b001);
    /// V6 = 101 (300°).
    pub const V6: Self = Self(0b101);
    /// V7 = 111.
    pub const V7: Self = Self(0b111);
    /// Active vectors V1..V6, index 0 = V1.
    pub const ACTIVE: [Self; 6] = [Self::V1, Self::V2, Self::V3, Self::V4, Self::V5, Self::V6];

    /// From three leg states.
    #[inline]
    pub const fn from_legs(a: bool, b: bool, c: bool) -> Self {
        Self(((a as u8) << 2) | ((b as u8) << 1) | (c as u8))
    }
    /// S_a.
    #[inline]
    pub const fn a(self) -> bool {
        self.0 & 0b100 != 0
    }
    /// S_b.
    #[inline]
    pub const fn b(self) -> bool {
        self.0 & 0b010 != 0
    }
    /// S_c.
    #[inline]
    pub const fn c(self) -> bool {
        self.0 & 0b001 != 0
    }
    /// Number of legs that are high.
    #[inline]
    pub const fn legs_high(self) -> u32 {
        (self.0 & 0b111).count_ones()
    }
    /// Number of legs that change between `self` and `next` (0..=3).
    #[inline]
    pub const fn leg_changes(self, next: Self) -> u32 {
        ((self.0 ^ next.0) & 0b111).count_ones()
    }
    /// True for V0 and V7.
    #[inline]
    pub const fn is_zero(self) -> bool {
        self.0 & 0b111 == 0 || self.0 & 0b111 == 0b111
    }

    /// Stator voltage space vector (spec §2.1):
    /// v_α = (V_dc/3)(2S_a − S_b − S_c), v_β = (V_dc/√3)(S_b − S_c) [V].
    #[inline]
    pub fn voltage(self, v_dc: f64) -> AlphaBeta<f64> {
        let (a, b, c) = (self.a() as i32 as f64, self.b() as i32 as f64, self.c() as i32 as f64);
        AlphaBeta {
            alpha: v_dc / 3.0 * (2.0 * a - b - c),
            beta: v_dc * (1.0 / 1.732_050_807_568_877_2) * (b - c),
        }
    }

    /// Phase-to-neutral voltages v_an, v_bn, v_cn of an isolated-neutral star (spec §2.1) [V].
    #[inline]
    pub fn phase_voltages(self, v_dc: f64) -> Abc<f64> {
        let (a, b, c) = (self.a() as i32 as f64, self.b() as i32 as f64, self.c() as i32 as f64);
        let k = v_dc / 3.0;
        Abc { a: k * (2.0 * a - b - c), b: k * (2.0 * b - c - a), c: k * (2.0 * c - a - b) }
    }

    /// DC-link current i_dc = S_a i_a + S_b i_b + S_c i_c [A] (spec §2.1).
    #[inline]
    pub fn dc_current(self, i: Abc<f64>) -> f64 {
        let mut s = 0.0;
        if self.a() {
            s += i.a;
        }
        if self.b() {
            s += i.b;
        }
        if self.c() {
            s += i.c;
        }
        s
    }
}

/// DC-link supply (ideal, stiff).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InverterParams {
    /// DC-link voltage V_dc [V]. Default 400 (spec §2.2).
    pub v_dc_v: f64,
}

impl Default for InverterParams {
    fn default() -> Self {
        Self { v_dc_v: 400.0 }
    }
}

impl InverterParams {
    /// Validates V_dc > 0.
    pub fn validate(&self) -> Result<(), crate::ParamError> {
        numerics::validate::positive("inverter.v_dc_v", "", self.v_dc_v).map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_of_spec_2_1() {
        let vdc = 300.0;
        let s3 = 1.732_050_807_568_877_2;
        let expect = [
            (SwitchState::V0, 0.0, 0.0),
            (SwitchState::V1, 200.0, 0.0),
            (SwitchState::V2, 100.0, vdc / s3),
            (SwitchState::V3, -100.0, vdc / s3),
            (SwitchState::V4, -200.0, 0.0),
            (SwitchState::V5, -100.0, -vdc / s3),
            (SwitchState::V6, 100.0, -vdc / s3),
            (SwitchState::V7, 0.0, 0.0),
        ];
        for (s, a, b) in expect {
            let v = s.voltage(vdc);
            assert!((v.alpha - a).abs() < 1e-12 && (v.beta - b).abs() < 1e-12, "{s:?}");
            // αβ of the phase voltages equals the direct formula.
            let v2 = s.phase_voltages(vdc).to_alpha_beta();
            assert!((v2.alpha - a).abs() < 1e-12 && (v2.beta - b).abs() < 1e-12);
            if !s.is_zero() {
                assert!((v.norm() - 2.0 * vdc / 3.0).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn dc_power_equals_ac_power() {
        // P_dc = V_dc i_dc = (3/2) v_αβ·i_αβ for any state and any balanced current.
        let i = crate::frames::AlphaBeta::new(12.0, -7.0).to_abc();
        for s in 0..8u8 {
            let s = SwitchState(s);
            let p_dc = 400.0 * s.dc_current(i);
            let p_ac = 1.5 * s.voltage(400.0).dot(i.to_alpha_beta());
            assert!((p_dc - p_ac).abs() < 1e-9, "{s:?}: {p_dc} vs {p_ac}");
        }
        assert_eq!(SwitchState::V1.leg_changes(SwitchState::V7), 2);
        assert_eq!(SwitchState::from_legs(true, false, true), SwitchState::V6);
    }
}
