//! Two-level three-leg voltage-source inverter with ideal switches (spec motor-control §2.1).

use crate::frames::{Abc, AlphaBeta};
use crate::math::Real;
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
    /// Generic over the scalar (f64 in the simulator, f32 on the MCU: no f64 arithmetic then).
    #[inline]
    pub fn voltage<T: Real>(self, v_dc: T) -> AlphaBeta<T> {
        let leg = |on: bool| if on { T::ONE } else { T::ZERO };
        let (a, b, c) = (leg(self.a()), leg(self.b()), leg(self.c()));
        AlphaBeta {
            alpha: v_dc / T::from_f64(3.0) * (T::from_f64(2.0) * a - b - c),
            beta: v_dc * T::from_f64(1.0 / 1.732_050_807_568_877_2) * (b - c),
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

/// Centre-aligned PWM of the three legs with duties d = (d_a, d_b, d_c) ∈ [0, 1]³ over one control
/// period T_s (spec motor-control §7.4 item 3, `AnnPwm`): leg x is high for
/// τ ∈ [T_s(1 − d_x)/2, T_s(1 + d_x)/2), τ the time since the start of the period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PwmDuties(pub [f64; 3]);

impl PwmDuties {
    /// Period-average stator voltage (spec §2.1 with S_x replaced by d_x) [V]:
    /// v̄_α = (V_dc/3)(2d_a − d_b − d_c), v̄_β = (V_dc/√3)(d_b − d_c).
    #[inline]
    pub fn average_voltage(self, v_dc: f64) -> AlphaBeta<f64> {
        let d = self.0;
        AlphaBeta {
            alpha: v_dc / 3.0 * (2.0 * d[0] - d[1] - d[2]),
            beta: v_dc * (1.0 / 1.732_050_807_568_877_2) * (d[1] - d[2]),
        }
    }

    /// Period-average DC-link current ī_dc = d_a i_a + d_b i_b + d_c i_c [A] (spec §2.1), for phase
    /// currents `i` taken as constant over the period.
    #[inline]
    pub fn average_dc_current(self, i: Abc<f64>) -> f64 {
        let d = self.0;
        d[0] * i.a + d[1] * i.b + d[2] * i.c
    }

    /// Leg changes in one period: two per leg with 0 < d_x < 1 (on, then off), none at d_x ∈ {0, 1}.
    #[inline]
    pub fn leg_changes(self) -> u32 {
        self.0.iter().filter(|&&x| x > 0.0 && x < 1.0).count() as u32 * 2
    }

    /// True if leg x (duty `dx`) is high at τ [s] into a period of T_s = `ts` [s].
    #[inline]
    fn leg_high(dx: f64, tau: f64, ts: f64) -> bool {
        tau >= 0.5 * ts * (1.0 - dx) && tau < 0.5 * ts * (1.0 + dx)
    }

    /// The leg states at τ [s] into a period of T_s = `ts` [s] (leg x high for
    /// τ ∈ [T_s(1 − d_x)/2, T_s(1 + d_x)/2), spec §7.4 item 3).
    #[inline]
    pub fn state_at(self, tau: f64, ts: f64) -> SwitchState {
        let [da, db, dc] = self.0;
        SwitchState::from_legs(
            Self::leg_high(da, tau, ts),
            Self::leg_high(db, tau, ts),
            Self::leg_high(dc, tau, ts),
        )
    }

    /// The six switching instants T_s(1 ∓ d_x)/2 [s since the period start] of legs a, b, c (rise,
    /// then fall; equal at d_x = 0, 0 and T_s at d_x = 1).
    #[inline]
    pub fn edges(self, ts: f64) -> [f64; 6] {
        let [da, db, dc] = self.0;
        let e = |d: f64| [0.5 * ts * (1.0 - d), 0.5 * ts * (1.0 + d)];
        let (a, b, c) = (e(da), e(db), e(dc));
        [a[0], a[1], b[0], b[1], c[0], c[1]]
    }

    /// The constant-switch-state segments of the plant sub-step [τ₀, τ₀ + h] (τ [s] since the start
    /// of the period T_s = `ts`): the sub-step is cut at every switching instant T_s(1 ∓ d_x)/2
    /// strictly inside it, so that RK4 integrates each piecewise-constant voltage segment exactly
    /// (spec §7.4 item 3, §1.4). Each segment's state is the one at its midpoint.
    pub fn segments(self, ts: f64, tau0: f64, h: f64) -> PwmSegments {
        let tau1 = tau0 + h;
        let mut cuts = [tau1; 7];
        let mut n = 0;
        for dx in self.0 {
            for e in [0.5 * ts * (1.0 - dx), 0.5 * ts * (1.0 + dx)] {
                if e > tau0 && e < tau1 {
                    cuts[n] = e;
                    n += 1;
                }
            }
        }
        // Equal values under `total_cmp` have equal bits: the unstable sort is deterministic.
        cuts[..n].sort_unstable_by(|a, b| a.total_cmp(b));
        PwmSegments { duties: self, ts, cuts, next: 0, end: n + 1, start: tau0 }
    }
}

/// One segment of a PWM sub-step: `[start, start + len)` [s since the period start] with the legs
/// held at `state`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PwmSegment {
    /// Segment start τ_a [s].
    pub start: f64,
    /// Segment length τ_b − τ_a [s] (> 0).
    pub len: f64,
    /// Leg states over the segment.
    pub state: SwitchState,
}

/// Iterator over the segments of [`PwmDuties::segments`], in time order (empty segments skipped).
#[derive(Clone, Debug)]
pub struct PwmSegments {
    duties: PwmDuties,
    ts: f64,
    /// Sorted cut instants, then τ₀ + h.
    cuts: [f64; 7],
    next: usize,
    end: usize,
    start: f64,
}

impl Iterator for PwmSegments {
    type Item = PwmSegment;

    fn next(&mut self) -> Option<PwmSegment> {
        while self.next < self.end {
            let (a, b) = (self.start, self.cuts[self.next]);
            self.next += 1;
            self.start = b;
            if b > a {
                let mid = 0.5 * (a + b);
                let [da, db, dc] = self.duties.0;
                let on = |dx: f64| PwmDuties::leg_high(dx, mid, self.ts);
                return Some(PwmSegment {
                    start: a,
                    len: b - a,
                    state: SwitchState::from_legs(on(da), on(db), on(dc)),
                });
            }
        }
        None
    }
}

/// `[inverter]`: the DC-link supply (stiff) and the optional switch non-idealities of
/// [`crate::nonideal`]. Every non-ideality defaults to 0 (the ideal inverter of spec §2.1) and is
/// left out of a serialised config while 0, so the paper configuration reads and prints as before.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InverterParams {
    /// DC-link voltage V_dc [V]. Default 400 (spec §2.2).
    pub v_dc_v: f64,
    /// Dead time t_d [s] inserted after every commanded leg edge (turn-on delay; both switches off,
    /// the freewheeling diode chosen by the sign of the leg current). Default 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub dead_time_s: f64,
    /// Switch (IGBT) threshold voltage V_ce0 [V] of the conduction drop V_ce0 + R_on·|i|. Default 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub switch_v0_v: f64,
    /// Switch on-state (slope) resistance R_on [Ω]; alone it models a MOSFET. Default 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub switch_r_on_ohm: f64,
    /// Freewheeling diode forward voltage V_f [V]. Default 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub diode_vf_v: f64,
    /// DC-link dynamics ([`crate::dc_link`]): battery EMF, internal resistance and capacitor;
    /// `None` (default, left out of a printed config): the stiff V_dc = `v_dc_v`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dc_link: Option<crate::dc_link::DcLinkParams>,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

impl Default for InverterParams {
    fn default() -> Self {
        Self {
            v_dc_v: 400.0,
            dead_time_s: 0.0,
            switch_v0_v: 0.0,
            switch_r_on_ohm: 0.0,
            diode_vf_v: 0.0,
            dc_link: None,
        }
    }
}

impl InverterParams {
    /// Validates V_dc > 0 and every non-ideality finite and ≥ 0, naming the field.
    pub fn validate(&self) -> Result<(), crate::ParamError> {
        use numerics::validate::{non_negative, positive};
        positive("inverter.v_dc_v", "", self.v_dc_v)?;
        non_negative("inverter.dead_time_s", "", self.dead_time_s)?;
        non_negative("inverter.switch_v0_v", "", self.switch_v0_v)?;
        non_negative("inverter.switch_r_on_ohm", "", self.switch_r_on_ohm)?;
        non_negative("inverter.diode_vf_v", "", self.diode_vf_v)?;
        if let Some(d) = &self.dc_link {
            d.validate()?;
        }
        Ok(())
    }

    /// True when every non-ideality is 0 (the ideal inverter of spec §2.1).
    pub fn is_ideal(&self) -> bool {
        self.dead_time_s == 0.0
            && self.switch_v0_v == 0.0
            && self.switch_r_on_ohm == 0.0
            && self.diode_vf_v == 0.0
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
    fn pwm_segments_cut_at_the_switching_instants() {
        let (ts, h) = (20e-6, 5e-6);
        // d_a = 0.3: leg a high on [7 µs, 13 µs): cut inside sub-steps 1 and 2.
        let d = PwmDuties([0.3, 0.0, 0.0]);
        let all: [(usize, f64, f64, SwitchState); 6] = [
            (0, 0.0, h, SwitchState::V0),
            (1, h, 2e-6, SwitchState::V0),
            (1, 7e-6, 3e-6, SwitchState::V1),
            (2, 10e-6, 3e-6, SwitchState::V1),
            (2, 13e-6, 2e-6, SwitchState::V0),
            (3, 15e-6, h, SwitchState::V0),
        ];
        let mut k = 0;
        for j in 0..4 {
            for seg in d.segments(ts, j as f64 * h, h) {
                let (jj, a, len, s) = all[k];
                assert_eq!((j, s), (jj, seg.state), "segment {k}");
                assert!((seg.start - a).abs() < 1e-18 && (seg.len - len).abs() < 1e-18, "{seg:?}");
                k += 1;
            }
        }
        assert_eq!(k, all.len());
        // Full duty on a leg: one segment per sub-step with the plain active vector.
        let full = PwmDuties([1.0, 1.0, 0.0]);
        for j in 0..4 {
            let mut it = full.segments(ts, j as f64 * h, h);
            assert_eq!(it.next().map(|s| s.state), Some(SwitchState::V2));
            assert!(it.next().is_none());
        }
        assert_eq!(d.leg_changes(), 2);
        assert_eq!(full.leg_changes(), 0);
    }

    #[test]
    fn pwm_averages_are_the_duty_weighted_switch_states() {
        let (vdc, i) = (400.0, crate::frames::AlphaBeta::new(12.0, -7.0).to_abc());
        for s in 0..8u8 {
            let s = SwitchState(s);
            let d = PwmDuties([s.a() as u8 as f64, s.b() as u8 as f64, s.c() as u8 as f64]);
            let (v, w) = (d.average_voltage(vdc), s.voltage(vdc));
            assert!((v.alpha - w.alpha).abs() < 1e-12 && (v.beta - w.beta).abs() < 1e-12, "{s:?}");
            assert!((d.average_dc_current(i) - s.dc_current(i)).abs() < 1e-12);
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
