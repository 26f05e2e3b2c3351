//! DC-link dynamics (`[inverter] dc_link`, off by default): a battery of EMF E_b [V] and internal
//! resistance R_b [Ω] feeding the DC-link capacitor C [F] that the inverter draws i_dc [A] from
//! (beyond the spec's stiff V_dc of motor-control §2.2; §1.4 lists DC-link ripple as a later
//! option). Independent of the machine model: the caller supplies i_dc = Σ S_x i_x (spec §2.1).
//!
//! i_b = (E_b − v_dc)/R_b,   C dv_dc/dt = i_b − i_dc.
//!
//! Power: E_b i_b = R_b i_b² + d(½ C v_dc²)/dt + v_dc i_dc. In steady state the capacitor's mean
//! current is zero, so the mean sag is E_b − v̄_dc = R_b ī_dc (exactly, over any interval, up to
//! C·Δv_dc/T).

use serde::{Deserialize, Serialize};

/// How the controller measures the link voltage for its voltage reconstruction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DcMeasurement {
    /// The scenario's own choice (default): `Sample` in Test 1 (its only mode), `PeriodMean` in
    /// Test 2, whose paper launch stalls on the sample alone (docs/INVERTER.md).
    #[default]
    Auto,
    /// v_dc(t_k) sampled at each control instant: the voltage applied over [t_k, t_{k+1}] is
    /// reconstructed as S(k)·v_dc(t_k).
    Sample,
    /// Test 2 only: besides v_dc(t_k), the mean of v_dc over the period just ended (an averaging
    /// ADC), so the reconstruction of the previous period's voltage becomes S(k−1)·v̄_dc[k−1, k]:
    /// the period's exact volt-seconds.
    PeriodMean,
}

/// `[inverter.dc_link]`: battery and DC-link capacitor.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DcLinkParams {
    /// Battery EMF E_b [V]. Default 400 (the spec's V_dc, §2.2).
    pub battery_emf_v: f64,
    /// Battery internal resistance R_b [Ω] (> 0). Default 0.1.
    pub battery_resistance_ohm: f64,
    /// DC-link capacitance C [F] (> 0). Default 500e-6.
    pub capacitance_f: f64,
    /// The controller's measurement of v_dc: `"auto"` (default: the scenario's), `"sample"` or
    /// `"period_mean"`.
    pub measurement: DcMeasurement,
}

impl Default for DcLinkParams {
    fn default() -> Self {
        Self {
            battery_emf_v: 400.0,
            battery_resistance_ohm: 0.1,
            capacitance_f: 500e-6,
            measurement: DcMeasurement::Auto,
        }
    }
}

impl DcLinkParams {
    /// Validates E_b, R_b, C > 0 and finite, naming the field.
    pub fn validate(&self) -> Result<(), crate::ParamError> {
        use numerics::validate::positive;
        positive("inverter.dc_link.battery_emf_v", "V", self.battery_emf_v)?;
        positive("inverter.dc_link.battery_resistance_ohm", "Ω", self.battery_resistance_ohm)?;
        positive("inverter.dc_link.capacitance_f", "F", self.capacitance_f)?;
        Ok(())
    }

    /// Battery current i_b = (E_b − v_dc)/R_b [A] at DC-link voltage `v_dc` [V].
    #[inline]
    pub fn battery_current(&self, v_dc: f64) -> f64 {
        (self.battery_emf_v - v_dc) / self.battery_resistance_ohm
    }

    /// dv_dc/dt = (i_b − i_dc)/C [V/s] for the inverter's input current `i_dc` [A].
    #[inline]
    pub fn voltage_derivative(&self, v_dc: f64, i_dc: f64) -> f64 {
        (self.battery_current(v_dc) - i_dc) / self.capacitance_f
    }

    /// Energy stored in the capacitor ½ C v_dc² [J].
    #[inline]
    pub fn capacitor_energy_j(&self, v_dc: f64) -> f64 {
        0.5 * self.capacitance_f * v_dc * v_dc
    }

    /// The open-circuit voltage the link starts at, v_dc(0) = E_b [V].
    pub fn initial_voltage(&self) -> f64 {
        self.battery_emf_v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_load_settles_to_the_resistive_sag_with_the_rc_time_constant() {
        // i_dc = 20 A constant: v(t) = E − R i (1 − e^{−t/RC}), RC = 50 µs.
        let p = DcLinkParams::default();
        let (h, i) = (1e-6, 20.0);
        let mut v = p.initial_voltage();
        for _ in 0..50 {
            let f = |v: f64| p.voltage_derivative(v, i);
            let k1 = f(v);
            let k2 = f(v + 0.5 * h * k1);
            let k3 = f(v + 0.5 * h * k2);
            let k4 = f(v + h * k3);
            v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        let tau = p.battery_resistance_ohm * p.capacitance_f;
        let exact = 400.0 - 0.1 * i * (1.0 - crate::math::Real::exp(-50e-6 / tau));
        assert!((v - exact).abs() < 1e-9, "{v} vs {exact}");
        // Power balance at an instant.
        let vv = 395.0;
        let ib = p.battery_current(vv);
        let dw = p.capacitance_f * vv * p.voltage_derivative(vv, i);
        assert!((p.battery_emf_v * ib - (0.1 * ib * ib + dw + vv * i)).abs() < 1e-9);
        let mut bad = p;
        bad.capacitance_f = 0.0;
        assert_eq!(bad.validate().unwrap_err().field, "inverter.dc_link.capacitance_f");
    }
}
