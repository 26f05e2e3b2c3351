//! The neural switching controller "DTNC" (spec motor-control §7.1): an MLP replaces the hysteresis
//! comparators and the switching table; outputs are thresholded at 0.5. [`Selector`] lets one
//! drive controller run either the table or the network.

use crate::controller::{HysteresisTable, SwitchSelector};
use nn::AnyMlp;
use pmsm::inverter::SwitchState;
use pmsm::math::Real;

/// MLP switch selector; keeps the last raw outputs (for the per-leg duty variant `AnnPwm`, §7.4(3)).
#[derive(Clone, Debug)]
pub struct NeuralSelector<T> {
    net: AnyMlp<T>,
    last: [T; 3],
}

impl<T: Real> NeuralSelector<T> {
    /// Wraps a trained network.
    pub fn new(net: AnyMlp<T>) -> Self {
        Self { net, last: [T::ZERO; 3] }
    }
    /// The network.
    pub fn net(&self) -> &AnyMlp<T> {
        &self.net
    }
    /// Last network outputs y (unclamped).
    pub fn last_outputs(&self) -> [T; 3] {
        self.last
    }
    /// Last outputs clamped to [0, 1]: per-leg duty cycles d_a, d_b, d_c (spec §7.4(3)).
    pub fn last_duties(&self) -> [T; 3] {
        self.last.map(|y| if y.is_finite() { y.clamp(T::ZERO, T::ONE) } else { T::ZERO })
    }
}

impl<T: Real> SwitchSelector<T> for NeuralSelector<T> {
    #[inline]
    fn select(&mut self, e_t: T, e_psi: T, theta_s: T, _prev: SwitchState) -> SwitchState {
        self.last = self.net.outputs(e_t, e_psi, theta_s);
        nn::threshold(self.last)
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
