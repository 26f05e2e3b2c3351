//! Typed validation errors (no panics on user input).

use crate::math::Real;
use core::fmt;

/// A parameter failed validation. `field` is the config field name (with its unit suffix).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ParamError {
    /// Config field name, e.g. `"motor.ld_h"`.
    pub field: &'static str,
    /// The offending value.
    pub value: f64,
    /// What was expected, e.g. `"must be > 0"`.
    pub expected: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid `{}` = {}: {}", self.field, self.value, self.expected)
    }
}

impl core::error::Error for ParamError {}

/// Checks `value` is finite and strictly positive.
pub fn positive<T: Real>(field: &'static str, value: T) -> Result<T, ParamError> {
    if value.is_finite() && value > T::ZERO {
        Ok(value)
    } else {
        Err(ParamError { field, value: value.to_f64(), expected: "must be a finite number > 0" })
    }
}

/// Checks `value` is finite and ≥ 0.
pub fn non_negative<T: Real>(field: &'static str, value: T) -> Result<T, ParamError> {
    if value.is_finite() && value >= T::ZERO {
        Ok(value)
    } else {
        Err(ParamError { field, value: value.to_f64(), expected: "must be a finite number >= 0" })
    }
}

/// Checks `value` is finite.
pub fn finite<T: Real>(field: &'static str, value: T) -> Result<T, ParamError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParamError { field, value: value.to_f64(), expected: "must be a finite number" })
    }
}

/// Checks `lo <= value <= hi` (and finite).
pub fn in_range<T: Real>(
    field: &'static str,
    value: T,
    lo: T,
    hi: T,
    expected: &'static str,
) -> Result<T, ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(ParamError { field, value: value.to_f64(), expected })
    }
}
