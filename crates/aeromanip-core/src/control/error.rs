//! Errors of the control module; each names the offending field and value.

/// A controller configuration that cannot work.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A number is out of its allowed range (negative, zero, NaN or infinite).
    #[error("{field} = {value:?}: {requirement}")]
    InvalidValue {
        /// Path of the field, e.g. `roll.kp`.
        field: String,
        /// The offending value.
        value: f64,
        /// What the value must be.
        requirement: &'static str,
    },

    /// A lower limit is not below its upper limit.
    #[error("{field_min} = {min:?} must be below {field_max} = {max:?}")]
    LimitsReversed {
        /// Path of the lower limit, e.g. `altitude.output_min`.
        field_min: String,
        /// The lower limit.
        min: f64,
        /// Path of the upper limit.
        field_max: String,
        /// The upper limit.
        max: f64,
    },

    /// Loops that run together have different sample periods.
    #[error("{field} = {value:?} s differs from {reference_field} = {reference:?} s: loops of one controller share its sample period")]
    SamplePeriodMismatch {
        /// The differing field.
        field: String,
        /// Its value, s.
        value: f64,
        /// The field it must equal.
        reference_field: String,
        /// That field's value, s.
        reference: f64,
    },

    /// A controller's sample period is not a whole number of simulation steps.
    #[error("sample_period_s = {sample_period_s:?} s is not a positive whole multiple of the simulation step {step_s:?} s")]
    SamplePeriodNotMultiple {
        /// Controller sample period, s.
        sample_period_s: f64,
        /// Simulation step, s.
        step_s: f64,
    },
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn check_non_negative(
    field: impl FnOnce() -> String,
    value: f64,
) -> Result<(), ControlError> {
    crate::validation::non_negative(value).map_err(|requirement| ControlError::InvalidValue {
        field: field(),
        value,
        requirement,
    })
}

/// Checks that `value` is finite and > 0.
pub(crate) fn check_positive(
    field: impl FnOnce() -> String,
    value: f64,
) -> Result<(), ControlError> {
    crate::validation::positive(value).map_err(|requirement| ControlError::InvalidValue {
        field: field(),
        value,
        requirement,
    })
}
