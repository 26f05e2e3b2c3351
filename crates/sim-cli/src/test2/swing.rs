//! Swing-mode metrics of a master–slave pair (spec motor-control §2.3 "log the slave's speed
//! difference and its growth", vehicle §6.5 #15).
//!
//! The signal is the slave speed difference ΔΩ = Ω_front − Ω_rear [rad/s] of one inverter, sampled
//! every 1 ms (the trace rate, vehicle §6.4) from t = 1 s (after the launch transient) to the end.
//!
//! * **Dominant frequency** f_sw [Hz]: ΔΩ is high-passed, x = ΔΩ − ΔΩ_lp with ΔΩ_lp the first-order
//!   low-pass of τ_hp = 1 s (it removes the kinematic and slip offsets, which move with the steering
//!   over seconds, and keeps the swing mode, 0.2 Hz and above); the power
//!   P(f) = |Σ_n x_n e^{−j2πf nΔt}|² of x is evaluated by the Goertzel recursion
//!   s_n = x_n + 2cos(ω)s_{n−1} − s_{n−2}, ω = 2πfΔt, P = s₁² + s₂² − 2cos(ω)s₁s₂ on the grid
//!   f = 0.25, 0.5, … 50 Hz (resolution 0.25 Hz, one cosine per bin through the math gateway), and
//!   f_sw is the bin of largest P. The RMS of x [rad/s] is reported with it.
//! * **Growth rate** λ [1/s]: the least-squares line σ_j ≈ a + b t_j through the standard deviations
//!   σ_j of ΔΩ in the whole seconds j ≥ 1 (t_j = j + ½ s), divided by their mean: λ = b/σ̄. For a
//!   mode σ ∝ e^{λt} this is the exponential growth rate as long as |λ| T ≪ 1 over the run T, and
//!   it needs no logarithm. λ ≤ 0 (or a few 10⁻² s⁻¹ of scenario-driven variation, the turns
//!   raise σ_j while they last) means the pair is not oscillating away from synchronism.

use crate::metrics::Stats;
use pmsm::math::Real;

/// Sampling interval of the swing signal [s] (1 ms, vehicle §6.4).
pub(super) const SWING_DT_S: f64 = 1e-3;
/// Start of the analysed interval [s].
pub(super) const SWING_T0_S: f64 = 1.0;
/// Time constant of the offset-removing low-pass τ_hp [s].
const HP_TAU_S: f64 = 1.0;
/// Frequency grid of the power spectrum [Hz]: `F_STEP`·1 … `F_STEP`·`F_BINS`.
const F_STEP_HZ: f64 = 0.25;
const F_BINS: usize = 200;

/// High-passed 1 ms samples of one inverter's ΔΩ.
#[derive(Clone, Debug, Default)]
pub(super) struct SwingAcc {
    lp: Option<f64>,
    x: Vec<f64>,
}

impl SwingAcc {
    /// Takes one 1 ms sample ΔΩ [rad/s].
    pub fn push(&mut self, d: f64) {
        let a = SWING_DT_S / (HP_TAU_S + SWING_DT_S);
        let lp = match self.lp {
            None => d,
            Some(prev) => prev + a * (d - prev),
        };
        self.lp = Some(lp);
        self.x.push(d - lp);
    }

    /// (dominant frequency [Hz], RMS [rad/s]) of the high-passed samples; (0, 0) if empty.
    pub fn spectrum_peak(&self) -> (f64, f64) {
        if self.x.is_empty() {
            return (0.0, 0.0);
        }
        let mut rms = Stats::default();
        for &v in &self.x {
            rms.push(v * v);
        }
        let (mut best_f, mut best_p) = (0.0, -1.0);
        for bin in 1..=F_BINS {
            let f = F_STEP_HZ * bin as f64;
            let p = goertzel_power(&self.x, 2.0 * Real::cos(2.0 * core::f64::consts::PI * f * SWING_DT_S));
            if p > best_p {
                (best_f, best_p) = (f, p);
            }
        }
        (best_f, Real::sqrt(rms.mean()))
    }
}

/// Highest frequency of the T* spectrum [Hz].
const TREF_F_MAX_HZ: f64 = 500.0;

/// Goertzel power |Σ_n x_n e^{−jωnΔt}|² of `x` at the bin whose `coeff` = 2 cos(ωΔt):
/// s_n = x_n + coeff·s_{n−1} − s_{n−2}, P = s₁² + s₂² − coeff·s₁s₂ after the last sample.
fn goertzel_power(x: &[f64], coeff: f64) -> f64 {
    let (mut s1, mut s2) = (0.0, 0.0);
    for &v in x {
        let s0 = v + coeff * s1 - s2;
        s2 = s1;
        s1 = s0;
    }
    s1 * s1 + s2 * s2 - coeff * s1 * s2
}

/// Dominant line of a window's spectrum (vehicle Decision 10, "no limit cycle"): `x` sampled every
/// `dt` [s] over T_w = n·dt is detrended (its least-squares line removed, so a slow drift is not
/// read as a tone), and its power P(f_m) = |Σ_n x_n e^{−j2πf_m nΔt}|² is evaluated by the Goertzel
/// recursion on the grid f_m = m/T_w, m = 1 … min(⌊`f_max`·T_w⌋, n/2 − 1). Returns (f_peak [Hz],
/// fraction): the bin of largest P, and the share of x's variance in it and its two neighbours,
/// 2(P_{m−1} + P_m + P_{m+1})/(n² σ²) — ≈ 1 for a sinusoid (a limit cycle), a few
/// bins' worth for broadband noise. (0, 0) for fewer than 8 samples or σ = 0.
pub(super) fn dominant_line(x: &[f64], dt: f64, f_max: f64) -> (f64, f64) {
    let n = x.len();
    if n < 8 {
        return (0.0, 0.0);
    }
    let nf = n as f64;
    let (mt, mx) = x.iter().enumerate().fold((0.0, 0.0), |(a, b), (i, v)| (a + i as f64 / nf, b + v / nf));
    let (sxt, stt) = x.iter().enumerate().fold((0.0, 0.0), |(a, b), (i, v)| {
        let t = i as f64 - mt;
        (a + t * (v - mx), b + t * t)
    });
    let slope = sxt / stt;
    let d: Vec<f64> = x.iter().enumerate().map(|(i, v)| v - mx - slope * (i as f64 - mt)).collect();
    let var = d.iter().map(|v| v * v).sum::<f64>() / nf;
    if var <= 0.0 {
        return (0.0, 0.0);
    }
    let tw = nf * dt;
    let m_max = ((f_max * tw).floor() as usize).min(n / 2 - 1);
    let power: Vec<f64> = (1..=m_max)
        .map(|m| goertzel_power(&d, 2.0 * Real::cos(2.0 * core::f64::consts::PI * m as f64 / nf)))
        .collect();
    let Some((i, _)) =
        power.iter().enumerate().fold(None, |best: Option<(usize, f64)>, (i, &p)| match best {
            Some((_, bp)) if bp >= p => best,
            _ => Some((i, p)),
        })
    else {
        return (0.0, 0.0);
    };
    let band: f64 = power[i.saturating_sub(1)..(i + 2).min(power.len())].iter().sum();
    ((i + 1) as f64 / tw, 2.0 * band / (nf * nf * var))
}

/// [`dominant_line`] up to 500 Hz of T* sampled every `step_ns` [ns]: the speed loop's period
/// N_ω·T_s, the grid T* changes on.
pub(super) fn torque_ref_line(x: &[f64], step_ns: u64) -> (f64, f64) {
    dominant_line(x, step_ns as f64 * 1e-9, TREF_F_MAX_HZ)
}

/// Relative least-squares slope λ = b/σ̄ [1/s] of the per-second standard deviations `sigma[j]`
/// over the seconds j ≥ 1 (t_j = j + ½); 0 with fewer than two seconds or σ̄ = 0.
pub(super) fn growth_rate_per_s(sigma: &[f64]) -> f64 {
    let pts: Vec<(f64, f64)> = sigma.iter().enumerate().skip(1).map(|(j, s)| (j as f64 + 0.5, *s)).collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return 0.0;
    }
    let (mt, ms) = pts.iter().fold((0.0, 0.0), |(a, b), (t, s)| (a + t / n, b + s / n));
    let (sts, stt) =
        pts.iter().fold((0.0, 0.0), |(a, b), (t, s)| (a + (t - mt) * (s - ms), b + (t - mt) * (t - mt)));
    if ms > 0.0 { sts / stt / ms } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 7 Hz test tone on an offset is found at 7 Hz; a growing envelope gives λ > 0.
    #[test]
    fn goertzel_finds_the_tone_and_the_slope_the_growth() {
        let mut acc = SwingAcc::default();
        for n in 0..20_000 {
            let t = n as f64 * SWING_DT_S;
            acc.push(0.01 + 1e-3 * Real::sin(2.0 * core::f64::consts::PI * 7.0 * t));
        }
        let (f, rms) = acc.spectrum_peak();
        assert_eq!(f, 7.0);
        assert!((rms - 1e-3 * core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-4, "{rms}");
        let grow: Vec<f64> = (0..20).map(|j| 1.0 + 0.02 * j as f64).collect();
        let g = growth_rate_per_s(&grow);
        assert!(g > 0.01 && g < 0.03, "{g}");
        assert_eq!(growth_rate_per_s(&[1.0; 20]), 0.0);
    }

    /// A 37 Hz tone on a drift is a line holding nearly all the variance; seeded white noise
    /// spreads over the 500 bins, with or without a drift.
    #[test]
    fn dominant_line_tells_a_tone_from_noise_and_drift() {
        let dt = 1e-4;
        let tone: Vec<f64> = (0..10_000)
            .map(|n| {
                let t = n as f64 * dt;
                5.0 + 2.0 * t + 0.3 * Real::sin(2.0 * core::f64::consts::PI * 37.0 * t)
            })
            .collect();
        let (f, frac) = dominant_line(&tone, dt, 500.0);
        assert_eq!(f, 37.0);
        assert!(frac > 0.95, "{frac}");
        // xorshift noise, uniform in [−0.5, 0.5).
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let noise: Vec<f64> = (0..10_000)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let (_, frac) = dominant_line(&noise, dt, 500.0);
        assert!(frac < 0.01, "{frac}");
        // A drift 100× the noise's σ is removed, not read as a line at 1/T_w.
        let drift: Vec<f64> = noise.iter().enumerate().map(|(n, v)| v + 30.0 * n as f64 * dt).collect();
        let (_, frac) = dominant_line(&drift, dt, 500.0);
        assert!(frac < 0.01, "{frac}");
    }
}
