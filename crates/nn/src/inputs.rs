//! What the network's inputs mean, as stored with the weights (spec motor-control §7.2): the
//! angle encoding (which fixes the input count) and the two comparator half-bands that normalise
//! the error inputs. These are data of the weights document and its content hash; the encoding of
//! controller signals into network inputs, and the decision rule on the outputs, belong to the
//! DTNC controller (`dtc::dtnc`).

use crate::error::WeightsError;
use numerics::Real;
use serde::{Deserialize, Serialize};

/// How the stator-flux angle θ_s enters the net (spec §7.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleEncoding {
    /// x₃ = θ_s/π ∈ (−1, 1]: the paper's 3-10-10-3 net (reproduction). Discontinuous at ±π.
    Raw,
    /// x₃ = sin θ_s, x₄ = cos θ_s: the continuous 4-10-10-3 variant.
    SinCos,
}

impl AngleEncoding {
    /// Number of network inputs of this encoding (3 or 4).
    #[inline]
    pub const fn inputs(self) -> usize {
        match self {
            Self::Raw => 3,
            Self::SinCos => 4,
        }
    }

    /// The encoding of a network with `inputs` inputs, if any.
    #[inline]
    pub const fn for_inputs(inputs: usize) -> Option<Self> {
        match inputs {
            3 => Some(Self::Raw),
            4 => Some(Self::SinCos),
            _ => None,
        }
    }

    /// Name used in the weights document: `"raw"` or `"sin_cos"`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Raw => "raw",
            Self::SinCos => "sin_cos",
        }
    }
}

/// Input normalisation of spec §7.2, stored with the weights (applied by `dtc::dtnc::encode`):
/// x₁ = clamp(e_T/(4h_T), −1, 1), x₂ = clamp(e_ψ/(4h_ψ), −1, 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputScaling<T> {
    /// Torque comparator half-band h_T [N·m] of the DTC the data came from. Default 0.5 (spec §3.3).
    pub h_torque_nm: T,
    /// Flux comparator half-band h_ψ [Wb] of the DTC the data came from. Default 0.002 (spec §3.3).
    pub h_flux_wb: T,
}

impl<T: Real> Default for InputScaling<T> {
    fn default() -> Self {
        Self { h_torque_nm: T::from_f64(0.5), h_flux_wb: T::from_f64(0.002) }
    }
}

impl<T: Real> InputScaling<T> {
    /// Checks both half-bands are finite and > 0.
    pub fn validate(&self) -> Result<(), WeightsError> {
        for (field, v) in [("h_torque_nm", self.h_torque_nm), ("h_flux_wb", self.h_flux_wb)] {
            if !(v.is_finite() && v > T::ZERO) {
                return Err(WeightsError::Scaling { field, value: v.to_f64() });
            }
        }
        Ok(())
    }

    /// Converts to another scalar type (rounding to nearest).
    pub fn cast<U: Real>(&self) -> InputScaling<U> {
        InputScaling {
            h_torque_nm: U::from_f64(self.h_torque_nm.to_f64()),
            h_flux_wb: U::from_f64(self.h_flux_wb.to_f64()),
        }
    }
}
