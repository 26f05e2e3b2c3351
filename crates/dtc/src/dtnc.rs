//! The neural switching controller "DTNC" (spec motor-control §7.1): an MLP replaces the hysteresis
//! comparators and the switching table; outputs are thresholded at 0.5. [`Selector`] lets one
//! drive controller run either the table or the network.
//!
//! The network itself (layers, weights document, training) is the `nn` crate; what makes it a
//! switching controller is here: [`encode`] turns (e_T, e_ψ, θ_s) into network inputs (spec §7.2,
//! raw or sin/cos angle), [`threshold`] turns the three outputs into a [`SwitchState`] (§7.1) and
//! [`duty`] into per-leg duties (§7.4(3)); [`DtncNet`] puts the three together on [`Mlp`] and
//! [`AnyMlp`].

use crate::controller::{HysteresisTable, SwitchSelector};
use nn::{AngleEncoding, AnyMlp, InputScaling, Mlp, OUTPUTS};
use numerics::Kernels;
use pmsm::inverter::SwitchState;
use pmsm::math::{Real, wrap_pi};

/// Network inputs for torque error `e_t` = T* − T̂_e [N·m], flux error `e_psi` = ψ* − |ψ̂_s| [Wb]
/// and stator-flux angle `theta_s` [rad] with the `scaling` stored with the weights (spec §7.2):
/// x₁ = clamp(e_T/(4h_T), −1, 1), x₂ = clamp(e_ψ/(4h_ψ), −1, 1), then x₃ = θ_s/π (raw) or
/// x₃ = sin θ_s, x₄ = cos θ_s (sin/cos). The encoding follows from `NI`: 3 = raw,
/// 4 = sin/cos (for any other `NI` only x₁, x₂ are filled, the rest is 0).
///
/// θ_s is expected in (−π, π] (the range of `atan2`); an angle outside it is wrapped first, so
/// the raw input is always in (−1, 1]. NaN inputs give NaN features (and the decision V0).
#[inline]
pub fn encode<T: Real, const NI: usize>(scaling: &InputScaling<T>, e_t: T, e_psi: T, theta_s: T) -> [T; NI] {
    let four = T::from_f64(4.0);
    let mut x = [T::ZERO; NI];
    let feats = [
        (e_t / (four * scaling.h_torque_nm)).clamp(-T::ONE, T::ONE),
        (e_psi / (four * scaling.h_flux_wb)).clamp(-T::ONE, T::ONE),
    ];
    for (slot, v) in x.iter_mut().zip(feats) {
        *slot = v;
    }
    let theta = if theta_s > T::PI || theta_s <= -T::PI { wrap_pi(theta_s) } else { theta_s };
    match AngleEncoding::for_inputs(NI) {
        Some(AngleEncoding::Raw) => {
            if let Some(slot) = x.get_mut(2) {
                *slot = theta / T::PI;
            }
        }
        Some(AngleEncoding::SinCos) => {
            let (s, c) = theta.sin_cos();
            if let [_, _, xs, xc, ..] = &mut x[..] {
                *xs = s;
                *xc = c;
            }
        }
        None => {}
    }
    x
}

/// [`encode`] of every raw training sample (e_T [N·m], e_ψ [Wb], θ_s [rad]) with `scaling`: the
/// same function the controller applies at run time (spec §7.2).
#[cfg(feature = "std")]
pub fn encode_all<const NI: usize>(
    scaling: &InputScaling<f64>,
    samples: &[[f64; 3]],
) -> std::vec::Vec<[f64; NI]> {
    samples.iter().map(|s| encode(scaling, s[0], s[1], s[2])).collect()
}

/// S_x = 1 iff y_x ≥ 0.5 (spec §7.1); NaN gives 0.
#[inline]
pub fn threshold<T: Real>(y: [T; OUTPUTS]) -> SwitchState {
    SwitchState::from_legs(y[0] >= T::HALF, y[1] >= T::HALF, y[2] >= T::HALF)
}

/// Per-leg duty cycle in [0, 1] from one network output (spec §7.4(3)): clamp to [0, 1], NaN → 0.
#[inline]
pub fn duty<T: Real>(y: T) -> T {
    if y >= T::ONE {
        T::ONE
    } else if y >= T::ZERO {
        y
    } else {
        T::ZERO
    }
}

/// A DTNC network used as switching controller: encode, forward, decide (spec §7.1, §7.2).
pub trait DtncNet<T: Real> {
    /// Raw network outputs y (estimates of S_a, S_b, S_c) for e_T [N·m], e_ψ [Wb], θ_s [rad].
    fn outputs(&self, e_t: T, e_psi: T, theta_s: T) -> [T; OUTPUTS] {
        self.outputs_with(e_t, e_psi, theta_s, Kernels::Libm)
    }

    /// [`DtncNet::outputs`] with the chosen f64 eˣ kernels of the logsigs ([`Kernels`]).
    fn outputs_with(&self, e_t: T, e_psi: T, theta_s: T, kernels: Kernels) -> [T; OUTPUTS];

    /// Switch state S(k) (spec §7.1): [`threshold`] of the outputs.
    #[inline]
    fn decide(&self, e_t: T, e_psi: T, theta_s: T) -> SwitchState {
        threshold(self.outputs(e_t, e_psi, theta_s))
    }

    /// Per-leg duty cycles d_a, d_b, d_c ∈ [0, 1] for the `AnnPwm` variant (spec §7.4(3)).
    #[inline]
    fn duties(&self, e_t: T, e_psi: T, theta_s: T) -> [T; OUTPUTS] {
        self.outputs(e_t, e_psi, theta_s).map(duty)
    }
}

impl<T: Real, const NI: usize> DtncNet<T> for Mlp<T, NI> {
    #[inline]
    fn outputs_with(&self, e_t: T, e_psi: T, theta_s: T, kernels: Kernels) -> [T; OUTPUTS] {
        self.forward_with(encode(self.scaling(), e_t, e_psi, theta_s), kernels)
    }
}

impl<T: Real> DtncNet<T> for AnyMlp<T> {
    #[inline]
    fn outputs_with(&self, e_t: T, e_psi: T, theta_s: T, kernels: Kernels) -> [T; OUTPUTS] {
        match self {
            Self::Raw(n) => n.outputs_with(e_t, e_psi, theta_s, kernels),
            Self::SinCos(n) => n.outputs_with(e_t, e_psi, theta_s, kernels),
        }
    }
}

/// MLP switch selector; keeps the last raw outputs (for the per-leg duty variant `AnnPwm`, §7.4(3)).
#[derive(Clone, Debug)]
pub struct NeuralSelector<T> {
    net: AnyMlp<T>,
    last: [T; 3],
    kernels: Kernels,
}

impl<T: Real> NeuralSelector<T> {
    /// Wraps a trained network (libm's eˣ; see [`NeuralSelector::set_kernels`]).
    pub fn new(net: AnyMlp<T>) -> Self {
        Self { net, last: [T::ZERO; 3], kernels: Kernels::Libm }
    }
    /// The f64 eˣ kernels of the logsigs: [`Kernels::Libm`] (default, the `reference` scheme) or
    /// [`Kernels::Own`] (the `fast` scheme). f32 networks ignore it.
    pub fn set_kernels(&mut self, kernels: Kernels) {
        self.kernels = kernels;
    }
    /// The network.
    pub fn net(&self) -> &AnyMlp<T> {
        &self.net
    }
    /// Last network outputs y (unclamped).
    pub fn last_outputs(&self) -> [T; 3] {
        self.last
    }
    /// Last outputs clamped to [0, 1] ([`duty`], NaN → 0): per-leg duty cycles d_a, d_b, d_c
    /// (spec §7.4(3)).
    pub fn last_duties(&self) -> [T; 3] {
        self.last.map(duty)
    }
}

impl<T: Real> SwitchSelector<T> for NeuralSelector<T> {
    #[inline]
    fn select(&mut self, e_t: T, e_psi: T, theta_s: T, _prev: SwitchState) -> SwitchState {
        self.last = self.net.outputs_with(e_t, e_psi, theta_s, self.kernels);
        threshold(self.last)
    }
}

/// Either switching strategy behind one type (no dynamic dispatch in the hot path).
#[derive(Clone, Debug)]
pub enum Selector<T> {
    /// Conventional DTC.
    Table(HysteresisTable<T>),
    /// DTNC.
    Neural(NeuralSelector<T>),
}

impl<T: Real> SwitchSelector<T> for Selector<T> {
    #[inline]
    fn select(&mut self, e_t: T, e_psi: T, theta_s: T, prev: SwitchState) -> SwitchState {
        match self {
            Self::Table(s) => s.select(e_t, e_psi, theta_s, prev),
            Self::Neural(s) => s.select(e_t, e_psi, theta_s, prev),
        }
    }
}

impl<T: Real> Selector<T> {
    /// Sets the f64 eˣ kernels of a neural selector ([`NeuralSelector::set_kernels`]); the table
    /// uses none.
    pub fn set_kernels(&mut self, kernels: Kernels) {
        if let Self::Neural(s) = self {
            s.set_kernels(kernels);
        }
    }
    /// The comparator states (c_ψ, c_T) when the table is in use.
    pub fn comparator_states(&self) -> Option<(u8, i8)> {
        match self {
            Self::Table(s) => Some((s.flux.state(), s.torque.state())),
            Self::Neural(_) => None,
        }
    }
    /// Per-leg duties when the network is in use.
    pub fn duties(&self) -> Option<[T; 3]> {
        match self {
            Self::Table(_) => None,
            Self::Neural(s) => Some(s.last_duties()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encode_clamps_and_wraps() {
        let s = InputScaling::<f64>::default();
        let x: [f64; 3] = encode(&s, 1.0, -0.004, core::f64::consts::FRAC_PI_2);
        assert_eq!(x, [0.5, -0.5, 0.5]);
        let x: [f64; 3] = encode(&s, 100.0, -1.0, -core::f64::consts::PI);
        assert_eq!(x, [1.0, -1.0, 1.0]);
        let x: [f64; 4] = encode(&s, 0.0, 0.0, 0.0);
        assert_eq!(x, [0.0, 0.0, 0.0, 1.0]);
        // An angle in [0, 2π) is wrapped into (−π, π].
        let x: [f64; 3] = encode(&s, 0.0, 0.0, 1.5 * core::f64::consts::PI);
        assert!((x[2] + 0.5).abs() < 1e-15);
    }

    #[test]
    fn duty_and_threshold_saturate() {
        assert_eq!(duty(1.5), 1.0);
        assert_eq!(duty(-0.1), 0.0);
        assert_eq!(duty(f64::NAN), 0.0);
        assert_eq!(threshold([0.5, 0.49, f64::NAN]), SwitchState::V1);
    }
}
