//! Typed validation errors (no panics on user input; CONVENTIONS 6).

use core::fmt;

/// A vehicle parameter failed validation. `field` is the config field name (it carries its unit
/// suffix) and `unit` repeats the SI unit in words, so the message names both.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ParamError {
    /// Config field name, e.g. `"vehicle.mass_kg"`.
    pub field: &'static str,
    /// SI unit of the field, e.g. `"kg"` (`"-"` for dimensionless).
    pub unit: &'static str,
    /// The offending value.
    pub value: f64,
    /// What was expected, e.g. `"must be a finite number > 0"`.
    pub expected: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "invalid `{}` = {} [{}]: {}", self.field, self.value, self.unit, self.expected)
    }
}

impl core::error::Error for ParamError {}

/// Checks `value` is finite and strictly positive (spec vehicle §0.3 validation).
pub(crate) fn positive(field: &'static str, unit: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ParamError { field, unit, value, expected: "must be a finite number > 0" })
    }
}

/// Checks `value` is finite and ≥ 0 (spec vehicle §0.3 validation).
pub(crate) fn non_negative(field: &'static str, unit: &'static str, value: f64) -> Result<(), ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ParamError { field, unit, value, expected: "must be a finite number >= 0" })
    }
}

/// Checks `lo <= value <= hi` and finite (spec vehicle §0.3 validation).
pub(crate) fn in_range(
    field: &'static str,
    unit: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ParamError { field, unit, value, expected })
    }
}
