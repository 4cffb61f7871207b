//! The rules for numbers in user files, shared by every module that validates one; each
//! module wraps the broken rule in its own error type, naming the field.

/// `Err(requirement)` unless `value` is finite and ≥ 0.
pub(crate) fn non_negative(value: f64) -> Result<(), &'static str> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err("must be finite and ≥ 0")
    }
}

/// `Err(requirement)` unless `value` is finite and > 0.
pub(crate) fn positive(value: f64) -> Result<(), &'static str> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err("must be finite and > 0")
    }
}
