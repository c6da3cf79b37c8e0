//! Parameter validation shared by every parameter struct of the core.
//!
//! Every struct that configures the core has a `validate()` that names the offending parameter by
//! its full dotted path, so a user sees `velocity_controller_surge.mu_max` rather than "bad value".

use thiserror::Error;

/// Why a parameter set was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// The value is a number but outside its documented range.
    #[error("parameter `{name}` = {value} is out of range: it must be {bound}")]
    OutOfRange {
        name: String,
        value: f64,
        bound: String,
    },
    /// A pair of parameters contradict each other.
    #[error("parameters `{name}` = {value} and `{other}` = {other_value}: {reason}")]
    Inconsistent {
        name: String,
        value: f64,
        other: String,
        other_value: f64,
        reason: String,
    },
    /// A value of the right type that cannot work (a list of the wrong length, a TAM of too
    /// low a rank, a name the node does not know).
    #[error("parameter `{name}`: {reason}")]
    Invalid { name: String, reason: String },
    /// A parameter file could not be read into the typed parameters.
    #[error("{source_name}: {reason}")]
    File { source_name: String, reason: String },
}

/// A numeric range check; `name` is prefixed with `prefix.` when a prefix is given.
pub(crate) struct Checker<'a> {
    prefix: &'a str,
}

impl<'a> Checker<'a> {
    pub(crate) fn new(prefix: &'a str) -> Self {
        Self { prefix }
    }

    pub(crate) fn name(&self, field: &str) -> String {
        if self.prefix.is_empty() {
            field.to_string()
        } else {
            format!("{}.{}", self.prefix, field)
        }
    }

    fn fail(&self, field: &str, value: f64, bound: &str) -> Result<(), ParamError> {
        Err(ParamError::OutOfRange {
            name: self.name(field),
            value,
            bound: bound.to_string(),
        })
    }

    /// `value` must be finite and `> 0`.
    pub(crate) fn positive(&self, field: &str, value: f64) -> Result<(), ParamError> {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            self.fail(field, value, "a finite number > 0")
        }
    }

    /// `value` must be finite and `>= 0`.
    pub(crate) fn non_negative(&self, field: &str, value: f64) -> Result<(), ParamError> {
        if value.is_finite() && value >= 0.0 {
            Ok(())
        } else {
            self.fail(field, value, "a finite number >= 0")
        }
    }

    /// `value` must be finite.
    pub(crate) fn finite(&self, field: &str, value: f64) -> Result<(), ParamError> {
        if value.is_finite() {
            Ok(())
        } else {
            self.fail(field, value, "a finite number")
        }
    }

    /// `lo < value < hi`.
    pub(crate) fn open(&self, field: &str, value: f64, lo: f64, hi: f64) -> Result<(), ParamError> {
        if value.is_finite() && value > lo && value < hi {
            Ok(())
        } else {
            self.fail(field, value, &format!("in the open interval ({lo}, {hi})"))
        }
    }

    /// `lo < value <= hi`.
    pub(crate) fn half_open(
        &self,
        field: &str,
        value: f64,
        lo: f64,
        hi: f64,
    ) -> Result<(), ParamError> {
        if value.is_finite() && value > lo && value <= hi {
            Ok(())
        } else {
            self.fail(field, value, &format!("in the interval ({lo}, {hi}]"))
        }
    }

    /// `a < b`, both already checked finite.
    pub(crate) fn less(
        &self,
        field_a: &str,
        a: f64,
        field_b: &str,
        b: f64,
    ) -> Result<(), ParamError> {
        if a < b {
            Ok(())
        } else {
            Err(ParamError::Inconsistent {
                name: self.name(field_a),
                value: a,
                other: self.name(field_b),
                other_value: b,
                reason: format!("`{field_a}` must be less than `{field_b}`"),
            })
        }
    }
}
