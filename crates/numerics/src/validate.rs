//! Typed validation errors and the validators every parameter set uses (no panics on user input;
//! CONVENTIONS 6). Validation happens at construction (`new`/`validate`), never in a step path.

use crate::Real;
use core::fmt;

/// A parameter failed validation: it names the config field, its SI unit, the offending value and
/// what was expected.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct ParamError {
    /// Config field name, e.g. `"motor.ld_h"` (it carries its unit suffix).
    pub field: &'static str,
    /// SI unit of the field, e.g. `"kg"` (`"-"` for dimensionless), or `""` when the field name's
    /// suffix already says it; the message shows it in brackets when not empty.
    pub unit: &'static str,
    /// The offending value (widened to f64).
    pub value: f64,
    /// What was expected, e.g. `"must be a finite number > 0"`.
    pub expected: &'static str,
}

impl ParamError {
    /// An error for `field` [`unit`] = `value` that failed `expected`.
    pub const fn new(field: &'static str, unit: &'static str, value: f64, expected: &'static str) -> Self {
        Self { field, unit, value, expected }
    }
}

impl fmt::Display for ParamError {
    /// ``invalid `field` = value [unit]: expected`` (no brackets for an empty unit).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.unit.is_empty() {
            write!(f, "invalid `{}` = {}: {}", self.field, self.value, self.expected)
        } else {
            write!(f, "invalid `{}` = {} [{}]: {}", self.field, self.value, self.unit, self.expected)
        }
    }
}

impl core::error::Error for ParamError {}

/// Checks `value` is finite and strictly positive; returns it.
pub fn positive<T: Real>(field: &'static str, unit: &'static str, value: T) -> Result<T, ParamError> {
    if value.is_finite() && value > T::ZERO {
        Ok(value)
    } else {
        Err(ParamError::new(field, unit, value.to_f64(), "must be a finite number > 0"))
    }
}

/// Checks `value` is finite and ≥ 0; returns it.
pub fn non_negative<T: Real>(field: &'static str, unit: &'static str, value: T) -> Result<T, ParamError> {
    if value.is_finite() && value >= T::ZERO {
        Ok(value)
    } else {
        Err(ParamError::new(field, unit, value.to_f64(), "must be a finite number >= 0"))
    }
}

/// Checks `value` is finite (neither NaN nor ±∞); returns it.
pub fn finite<T: Real>(field: &'static str, unit: &'static str, value: T) -> Result<T, ParamError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParamError::new(field, unit, value.to_f64(), "must be a finite number"))
    }
}

/// Checks `lo <= value <= hi` (and finite); returns `value`, or an error saying `expected`.
pub fn in_range<T: Real>(
    field: &'static str,
    unit: &'static str,
    value: T,
    lo: T,
    hi: T,
    expected: &'static str,
) -> Result<T, ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(ParamError::new(field, unit, value.to_f64(), expected))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validators_accept_and_reject() {
        assert_eq!(positive("a", "", 2.0f32), Ok(2.0));
        assert!(positive("a", "", 0.0).is_err() && positive("a", "", f64::NAN).is_err());
        assert_eq!(non_negative("a", "", 0.0), Ok(0.0));
        assert!(non_negative("a", "", -1e-300).is_err());
        assert!(finite("a", "", f64::INFINITY).is_err());
        assert_eq!(in_range("a", "", 3.0, 1.0, 3.0, "in [1, 3]"), Ok(3.0));
        let e = in_range("a", "m", 4.0, 1.0, 3.0, "in [1, 3]").unwrap_err();
        assert_eq!((e.field, e.unit, e.value, e.expected), ("a", "m", 4.0, "in [1, 3]"));
    }

    #[test]
    fn message_names_field_and_unit() {
        extern crate std;
        use std::string::ToString;
        let e = positive("vehicle.mass_kg", "kg", -1.0).unwrap_err();
        assert_eq!(e.to_string(), "invalid `vehicle.mass_kg` = -1 [kg]: must be a finite number > 0");
        let e = positive("motor.ld_h", "", 0.0).unwrap_err();
        assert_eq!(e.to_string(), "invalid `motor.ld_h` = 0: must be a finite number > 0");
    }
}
