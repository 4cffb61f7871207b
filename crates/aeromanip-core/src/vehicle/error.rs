//! Errors of the vehicle module: loading a vehicle file, validating rotors, building
//! allocators. Every variant names the offending field and value so a user can fix the
//! file without reading the code.

use std::path::PathBuf;

/// What can go wrong when building a [`Vehicle`](super::Vehicle) or an allocator.
#[derive(Debug, thiserror::Error)]
pub enum VehicleError {
    /// The vehicle file could not be read.
    #[error("cannot read vehicle file {}: {source}", path.display())]
    Io {
        /// The file that was asked for.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },

    /// The TOML text does not parse or does not match the vehicle schema (unknown key,
    /// wrong type, missing field). `message` is toml's, with line, column and key.
    #[error("{source_name}: {message}")]
    Parse {
        /// File name or other label of the text.
        source_name: String,
        /// toml's description of the problem.
        message: String,
    },

    /// A validation error, tagged with the file (or label) it came from.
    #[error("{source_name}: {error}")]
    InSource {
        /// File name or other label of the text.
        source_name: String,
        /// The validation error.
        #[source]
        error: Box<VehicleError>,
    },

    /// The vehicle has no rotors.
    #[error("rotors: the vehicle has no rotors")]
    NoRotors,

    /// More rotors than the allocators' saturation bitmask can report.
    #[error("rotors: {count} rotors, at most {max} are supported")]
    TooManyRotors {
        /// Number of rotors given.
        count: usize,
        /// Largest supported count.
        max: usize,
    },

    /// A required rotor parameter is set neither on the rotor nor in `[rotor_defaults]`.
    #[error("{field}: missing (set it on the rotor or in [rotor_defaults])")]
    MissingField {
        /// Path of the field, e.g. `rotors[3].thrust_coefficient`.
        field: String,
    },

    /// A number is out of its allowed range (negative, zero, NaN or infinite).
    #[error("{field} = {value:?}: {requirement}")]
    InvalidValue {
        /// Path of the field, e.g. `rotors[3].thrust_coefficient`.
        field: String,
        /// The offending value.
        value: f64,
        /// What the value must be.
        requirement: &'static str,
    },

    /// A rotor's minimum speed exceeds its maximum.
    #[error("{field_min} = {min_rad_s} rad/s exceeds {field_max} = {max_rad_s} rad/s")]
    SpeedLimitsReversed {
        /// Path of the minimum, e.g. `rotors[2].speed_min_rad_s`.
        field_min: String,
        /// Minimum speed, rad/s.
        min_rad_s: f64,
        /// Path of the maximum.
        field_max: String,
        /// Maximum speed, rad/s.
        max_rad_s: f64,
    },

    /// A rotor axis is zero or not finite, so it has no direction.
    #[error("{field} = {axis:?}: the axis must be a finite, non-zero vector")]
    InvalidAxis {
        /// Path of the field, e.g. `rotors[0].axis`.
        field: String,
        /// The offending axis.
        axis: [f64; 3],
    },

    /// The rotors cannot produce every control input (thrust, roll, pitch, yaw torque).
    #[error(
        "rotors: the control allocation matrix has rank {rank} < 4, so the rotors cannot \
         produce the input direction [thrust, roll, pitch, yaw] ≈ {unreachable_direction:.3?} \
         ({})",
        rank_hint(.unreachable_direction)
    )]
    RankDeficient {
        /// Numerical rank of the row-normalised 4×N control allocation matrix.
        rank: usize,
        /// Unit direction in the row-normalised input space that no rotor speed reaches.
        unreachable_direction: [f64; 4],
    },

    /// The rotors at full speed produce less thrust than the weight to lift.
    #[error(
        "the rotors' maximum thrust along body +z, {max_thrust_N:.2} N, is below the weight \
         {weight_N:.2} N"
    )]
    CannotLift {
        /// Sum of the rotors' thrust along body +z at their maximum speeds, N.
        #[allow(non_snake_case)]
        max_thrust_N: f64,
        /// Weight that was asked for, N.
        #[allow(non_snake_case)]
        weight_N: f64,
    },

    /// The QP solver could not be built (a bug in the problem setup, reported not panicked).
    #[error("cannot build the allocation QP solver: {message}")]
    Solver {
        /// clarabel's message.
        message: String,
    },
}

/// The likely cause of a rank-deficient allocation, read from the unreachable direction
/// `[thrust, roll, pitch, yaw]` (row-normalised, so each component weighs alike).
fn rank_hint(direction: &[f64; 4]) -> &'static str {
    let [thrust, roll, pitch, yaw] = direction.map(f64::abs);
    if yaw > 0.99 {
        "no yaw torque: every rotor's drag_torque_coefficient is 0, or their torques cancel"
    } else if thrust > 0.3 && yaw > 0.3 && roll.max(pitch) < 0.3 {
        "thrust and yaw torque tied: e.g. all rotors spin the same way, so every rotor \
         that lifts also yaws the body"
    } else if thrust < 0.3 && yaw > 0.3 && roll.max(pitch) > 0.3 {
        "a roll or pitch torque tied to the yaw torque: the rotors on one side spin the \
         same way (spins should alternate around the frame)"
    } else {
        "a roll or pitch torque is missing: too few rotors, or rotors on one line"
    }
}

impl VehicleError {
    /// Tags this error with the file or label it came from.
    pub(crate) fn in_source(self, source_name: &str) -> Self {
        VehicleError::InSource {
            source_name: source_name.to_owned(),
            error: Box::new(self),
        }
    }
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn check_non_negative(
    field: impl FnOnce() -> String,
    value: f64,
) -> Result<(), VehicleError> {
    crate::validation::non_negative(value).map_err(|requirement| VehicleError::InvalidValue {
        field: field(),
        value,
        requirement,
    })
}

/// Checks that `value` is finite and > 0.
pub(crate) fn check_positive(
    field: impl FnOnce() -> String,
    value: f64,
) -> Result<(), VehicleError> {
    crate::validation::positive(value).map_err(|requirement| VehicleError::InvalidValue {
        field: field(),
        value,
        requirement,
    })
}
