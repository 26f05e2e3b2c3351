//! A DTNC net of either angle encoding, chosen at run time (e.g. from a scenario config or from
//! the `angle_encoding` of a weights document; spec motor-control §7.2).

use crate::mlp::{AngleEncoding, Mlp, OUTPUTS};
use pmsm::SwitchState;
use pmsm::math::Real;

/// Either the 3-input raw-angle net or the 4-input sin/cos net (spec §7.2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnyMlp<T> {
    /// 3-10-10-3, x₃ = θ_s/π.
    Raw(Mlp<T, 3>),
    /// 4-10-10-3, x₃ = sin θ_s, x₄ = cos θ_s.
    SinCos(Mlp<T, 4>),
}

impl<T: Real> AnyMlp<T> {
    /// The angle encoding.
    pub fn encoding(&self) -> AngleEncoding {
        match self {
            Self::Raw(_) => AngleEncoding::Raw,
            Self::SinCos(_) => AngleEncoding::SinCos,
        }
    }

    /// Switch state for e_T [N·m], e_ψ [Wb], θ_s [rad] (spec §7.1; see [`Mlp::decide`]).
    #[inline]
    pub fn decide(&self, e_t: T, e_psi: T, theta_s: T) -> SwitchState {
        match self {
            Self::Raw(n) => n.decide(e_t, e_psi, theta_s),
            Self::SinCos(n) => n.decide(e_t, e_psi, theta_s),
        }
    }

    /// Per-leg duties in [0, 1] (spec §7.4(3); see [`Mlp::duties`]).
    #[inline]
    pub fn duties(&self, e_t: T, e_psi: T, theta_s: T) -> [T; OUTPUTS] {
        match self {
            Self::Raw(n) => n.duties(e_t, e_psi, theta_s),
            Self::SinCos(n) => n.duties(e_t, e_psi, theta_s),
        }
    }

    /// Raw network outputs for e_T [N·m], e_ψ [Wb], θ_s [rad].
    #[inline]
    pub fn outputs(&self, e_t: T, e_psi: T, theta_s: T) -> [T; OUTPUTS] {
        match self {
            Self::Raw(n) => n.forward(n.encode(e_t, e_psi, theta_s)),
            Self::SinCos(n) => n.forward(n.encode(e_t, e_psi, theta_s)),
        }
    }

    /// Converts to another scalar type (see [`Mlp::cast`]).
    pub fn cast<U: Real>(&self) -> AnyMlp<U> {
        match self {
            Self::Raw(n) => AnyMlp::Raw(n.cast()),
            Self::SinCos(n) => AnyMlp::SinCos(n.cast()),
        }
    }
}

impl<T> From<Mlp<T, 3>> for AnyMlp<T> {
    fn from(n: Mlp<T, 3>) -> Self {
        Self::Raw(n)
    }
}

impl<T> From<Mlp<T, 4>> for AnyMlp<T> {
    fn from(n: Mlp<T, 4>) -> Self {
        Self::SinCos(n)
    }
}
