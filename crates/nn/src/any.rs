//! A DTNC net of either angle encoding, chosen at run time (e.g. from a scenario config or from
//! the `angle_encoding` of a weights document; spec motor-control §7.2).

use crate::inputs::{AngleEncoding, InputScaling};
use crate::mlp::Mlp;
use numerics::Real;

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

    /// The input scaling stored with the weights (spec §7.2).
    pub fn scaling(&self) -> &InputScaling<T> {
        match self {
            Self::Raw(n) => n.scaling(),
            Self::SinCos(n) => n.scaling(),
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
