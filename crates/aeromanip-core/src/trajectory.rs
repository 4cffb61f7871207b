//! Joint-space trajectories of the arm: rest-to-rest moves between waypoints, and dwells.
//!
//! A [`JointTrajectory`] starts at a joint position and runs through a list of
//! [`Segment`]s. A [`Segment::Move`] takes every joint from the previous waypoint to a new one
//! in the same time: each joint follows the same normalised [`Profile`] `s(t) ∈ [0, 1]`,
//! scaled by its own distance, `q_j(t) = a_j + (b_j − a_j)·s(t)`, so all joints start and
//! finish together (synchronised). A [`Segment::Dwell`] holds the position.
//!
//! Units: joint positions in rad, rates in rad/s, accelerations in rad/s², times in s.
//! Every profile is monotone between its end points, so the joints stay between consecutive
//! waypoints: checking the waypoints against the joint limits ([`JointTrajectory::check_limits`])
//! checks the whole trajectory.
//!
//! [`JointTrajectory::sample`] gives the exact `q`, `q̇`, `q̈` at any time without allocating
//! (segment start times and waypoints are precomputed), so it can be called in every RK4
//! stage. Scenario files describe segments with [`SegmentSpec`]:
//!
//! ```toml
//! segments = [
//!     { to_deg = [16.4, -36.58, 20.18], duration_s = 5.0, profile = "triangular" },
//!     { dwell_s = 1.0 },
//!     { to_deg = [90.0, -160.0, 140.0], duration_s = 5.0, profile = "trapezoidal", accel_fraction = 0.25 },
//! ]
//! ```
#![allow(non_snake_case)]

use serde::{Deserialize, Serialize};
use std::fmt;
use thiserror::Error;

/// Why a trajectory (or a segment description) was rejected. Every message names the
/// segment index, the joint and the offending value where they apply.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrajectoryError {
    /// A move's target has a different number of joints than the start position.
    #[error("segment {segment}: target has {actual} joint positions, expected {expected} (the start position's count)")]
    JointCountMismatch {
        /// Index of the segment (0-based).
        segment: usize,
        /// Number of joints of the start position.
        expected: usize,
        /// Number of positions in the segment's target.
        actual: usize,
    },

    /// A segment's duration is zero, negative, NaN or infinite.
    #[error("segment {segment}: duration {duration_s:?} s must be positive and finite")]
    InvalidDuration {
        /// Index of the segment (0-based).
        segment: usize,
        /// The offending duration, s.
        duration_s: f64,
    },

    /// The durations add up to an infinite total.
    #[error("segment {segment}: the total duration overflows ({total_s:?} s)")]
    DurationOverflow {
        /// Index of the segment at which the total became infinite.
        segment: usize,
        /// The running total, s.
        total_s: f64,
    },

    /// A joint position (start or target) is NaN or infinite.
    #[error("{waypoint}: joint {joint} position {value_rad:?} rad is not finite")]
    NonFinitePosition {
        /// Which waypoint.
        waypoint: Waypoint,
        /// Index of the joint (0-based).
        joint: usize,
        /// The offending value, rad.
        value_rad: f64,
    },

    /// A trapezoidal profile's acceleration fraction is outside `(0, 0.5]`.
    #[error(
        "segment {segment}: trapezoidal accel_fraction {accel_fraction:?} must be in (0, 0.5]"
    )]
    InvalidAccelFraction {
        /// Index of the segment (0-based).
        segment: usize,
        /// The offending fraction (dimensionless).
        accel_fraction: f64,
    },

    /// A list of per-joint limits or names has the wrong length.
    #[error("{what} has {actual} entries, expected {expected} (one per joint)")]
    LimitCountMismatch {
        /// Which list (e.g. `"lower position limits"`).
        what: &'static str,
        /// Number of joints of the trajectory.
        expected: usize,
        /// Length of the list.
        actual: usize,
    },

    /// A joint's position limits are NaN or reversed.
    #[error("joint '{joint}': position limits [{lower_rad:?}, {upper_rad:?}] rad are invalid (NaN or lower > upper)")]
    InvalidPositionLimits {
        /// Name of the joint.
        joint: String,
        /// Lower limit, rad.
        lower_rad: f64,
        /// Upper limit, rad.
        upper_rad: f64,
    },

    /// A waypoint lies outside a joint's position limits, so the arm cannot reach it.
    #[error(
        "unreachable waypoint: {waypoint}: joint '{joint}' at {} is outside its limits [{lower_rad:.6}, {upper_rad:.6}] {}",
        position_text(*value_rad, *linear),
        if *linear { "m" } else { "rad" }
    )]
    UnreachableWaypoint {
        /// Which waypoint.
        waypoint: Waypoint,
        /// Name of the joint.
        joint: String,
        /// The offending joint position, rad (m for a linear joint).
        value_rad: f64,
        /// Lower limit, rad (m).
        lower_rad: f64,
        /// Upper limit, rad (m).
        upper_rad: f64,
        /// Whether the joint is linear ([`JointTrajectory::with_linear_joints`]).
        linear: bool,
    },

    /// A joint's speed limit is zero, negative or NaN.
    #[error("joint '{joint}': velocity limit {limit_rad_s:?} rad/s must be positive")]
    InvalidVelocityLimit {
        /// Name of the joint.
        joint: String,
        /// The offending limit, rad/s.
        limit_rad_s: f64,
    },

    /// A joint's peak speed in a segment exceeds its limit.
    #[error(
        "segment {segment}: joint '{joint}' peaks at {peak_rad_s:.6} {unit}, above its velocity limit {limit_rad_s:.6} {unit} (lengthen the segment)",
        unit = if *linear { "m/s" } else { "rad/s" }
    )]
    VelocityLimitExceeded {
        /// Index of the segment (0-based).
        segment: usize,
        /// Name of the joint.
        joint: String,
        /// Peak speed of the joint in the segment, rad/s (m/s for a linear joint).
        peak_rad_s: f64,
        /// The joint's limit, rad/s (m/s).
        limit_rad_s: f64,
        /// Whether the joint is linear ([`JointTrajectory::with_linear_joints`]).
        linear: bool,
    },

    /// A segment description is neither a move (`to_deg`/`to_rad` + `duration_s`) nor a
    /// dwell (`dwell_s`).
    #[error(
        "segment {index}: neither a move (to_deg or to_rad, with duration_s) nor a dwell (dwell_s)"
    )]
    SpecNeitherMoveNorDwell {
        /// Index of the segment (0-based).
        index: usize,
    },

    /// A segment description has both a move's keys and `dwell_s`.
    #[error("segment {index}: both a move (to_deg/to_rad/duration_s/profile) and a dwell (dwell_s); split it into two segments")]
    SpecBothMoveAndDwell {
        /// Index of the segment (0-based).
        index: usize,
    },

    /// A move description gives both `to_deg` and `to_rad`.
    #[error("segment {index}: give either to_deg or to_rad, not both")]
    SpecBothDegAndRad {
        /// Index of the segment (0-based).
        index: usize,
    },

    /// A move description lacks `to_deg`/`to_rad` or `duration_s`.
    #[error("segment {index}: a move needs {missing}")]
    SpecIncompleteMove {
        /// Index of the segment (0-based).
        index: usize,
        /// The missing key(s).
        missing: &'static str,
    },

    /// `accel_fraction` is missing for a trapezoidal profile or given for another profile.
    #[error("segment {index}: {reason}")]
    SpecAccelFraction {
        /// Index of the segment (0-based).
        index: usize,
        /// What is wrong.
        reason: &'static str,
    },
}

/// A waypoint of a trajectory, named in errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Waypoint {
    /// The start position.
    Start,
    /// The end position of the segment with this index (0-based).
    EndOfSegment(usize),
}

/// A joint position as the limit errors give it: metres for a linear joint, radians and
/// degrees for an angular one.
fn position_text(x: f64, linear: bool) -> String {
    match linear {
        true => format!("{x:.6} m"),
        false => format!("{x:.6} rad ({:.3}°)", x.to_degrees()),
    }
}

impl fmt::Display for Waypoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Waypoint::Start => write!(f, "start position"),
            Waypoint::EndOfSegment(i) => write!(f, "segment {i}"),
        }
    }
}

/// A normalised rest-to-rest motion `s(t)` from `s = 0` at `t = 0` to `s = 1` at `t = T`,
/// with `ṡ = 0` at both ends.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// The paper's profile: constant acceleration `4/T²` to the midpoint, then constant
    /// deceleration. Peak rate `2/T` (1/s) at `T/2`, i.e. peak joint speed
    /// `2·distance/duration`.
    #[default]
    Triangular,
    /// Constant acceleration for `accel_fraction·T`, cruise, then constant deceleration for
    /// `accel_fraction·T`. Peak rate `1/((1 − f)·T)` (1/s). `0 < f ≤ 0.5`; `f = 0.5` is
    /// [`Profile::Triangular`].
    Trapezoidal {
        /// Fraction of the duration spent accelerating (dimensionless), in `(0, 0.5]`.
        accel_fraction: f64,
    },
    /// Minimum-jerk quintic `s = 10u³ − 15u⁴ + 6u⁵`, `u = t/T`: zero rate and zero
    /// acceleration at both ends. Peak rate `15/(8T)` (1/s).
    Quintic,
}

impl Profile {
    /// Exact `(s, ṡ, s̈)` (dimensionless, 1/s, 1/s²) at time `time_s` (s) into a move of
    /// `duration_s` (s, must be positive). Before the move (`time_s < 0`, or NaN) gives
    /// `(0, 0, 0)`; at or after its end gives `(1, 0, 0)`. At an acceleration switch the
    /// later branch's acceleration is returned.
    pub fn evaluate(&self, time_s: f64, duration_s: f64) -> (f64, f64, f64) {
        if time_s.is_nan() || time_s < 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if time_s >= duration_s {
            return (1.0, 0.0, 0.0);
        }
        let T = duration_s;
        match *self {
            Profile::Triangular => Self::trapezoid(time_s, T, 0.5),
            Profile::Trapezoidal { accel_fraction } => Self::trapezoid(time_s, T, accel_fraction),
            Profile::Quintic => {
                let u = time_s / T;
                let u2 = u * u;
                let s = u2 * u * (10.0 + u * (-15.0 + 6.0 * u));
                let sd = u2 * (30.0 + u * (-60.0 + 30.0 * u)) / T;
                let sdd = u * (60.0 + u * (-180.0 + 120.0 * u)) / (T * T);
                (s, sd, sdd)
            }
        }
    }

    /// Trapezoidal velocity profile with acceleration phase `f·T`, for `0 ≤ t < T`.
    fn trapezoid(t: f64, T: f64, f: f64) -> (f64, f64, f64) {
        let ta = f * T; // acceleration time, s
        let v = 1.0 / (T - ta); // cruise rate, 1/s
        let a = v / ta; // acceleration, 1/s²
        if t < ta {
            (0.5 * a * t * t, a * t, a)
        } else if t < T - ta {
            (0.5 * a * ta * ta + v * (t - ta), v, 0.0)
        } else {
            let r = T - t;
            (1.0 - 0.5 * a * r * r, a * r, -a)
        }
    }

    /// Peak normalised rate `max ṡ` (1/s) over a move of `duration_s` (s). A joint moving a
    /// distance `d` (rad) peaks at `|d|` times this (rad/s).
    pub fn peak_rate(&self, duration_s: f64) -> f64 {
        match *self {
            Profile::Triangular => 2.0 / duration_s,
            Profile::Trapezoidal { accel_fraction } => 1.0 / ((1.0 - accel_fraction) * duration_s),
            Profile::Quintic => 15.0 / (8.0 * duration_s),
        }
    }

    /// Peak normalised acceleration `max |s̈|` (1/s²) over a move of `duration_s` (s).
    pub fn peak_acceleration(&self, duration_s: f64) -> f64 {
        let T2 = duration_s * duration_s;
        match *self {
            Profile::Triangular => 4.0 / T2,
            Profile::Trapezoidal { accel_fraction: f } => 1.0 / (f * (1.0 - f) * T2),
            Profile::Quintic => 10.0 / (3f64.sqrt() * T2),
        }
    }

    /// Checks the profile's parameters; `segment` is only used in the error.
    fn validate(&self, segment: usize) -> Result<(), TrajectoryError> {
        if let Profile::Trapezoidal { accel_fraction } = *self {
            if !(accel_fraction > 0.0 && accel_fraction <= 0.5) {
                return Err(TrajectoryError::InvalidAccelFraction {
                    segment,
                    accel_fraction,
                });
            }
        }
        Ok(())
    }
}

/// One piece of a [`JointTrajectory`].
#[derive(Debug, Clone, PartialEq)]
pub enum Segment {
    /// Move all joints from the previous waypoint to `to` together, each following
    /// `profile` scaled by its own distance.
    Move {
        /// Target joint positions, rad (one per joint).
        to: Vec<f64>,
        /// Duration of the move, s (positive).
        duration_s: f64,
        /// Normalised time law shared by all joints.
        profile: Profile,
    },
    /// Hold the previous waypoint.
    Dwell {
        /// Duration of the hold, s (positive).
        duration_s: f64,
    },
}

impl Segment {
    /// Duration of the segment, s.
    pub fn duration_s(&self) -> f64 {
        match self {
            Segment::Move { duration_s, .. } | Segment::Dwell { duration_s } => *duration_s,
        }
    }
}

/// Name of a profile in a [`SegmentSpec`] (`profile = "triangular"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProfileKind {
    /// [`Profile::Triangular`].
    #[default]
    Triangular,
    /// [`Profile::Trapezoidal`]; needs `accel_fraction`.
    Trapezoidal,
    /// [`Profile::Quintic`].
    Quintic,
}

/// A segment as written in a scenario file: a move
/// `{ to_deg = [..], duration_s = 5.0, profile = "triangular" }` (or `to_rad`; `profile`
/// defaults to triangular; trapezoidal also needs `accel_fraction = 0.25`) or a dwell
/// `{ dwell_s = 1.0 }`. Convert with [`SegmentSpec::to_segment`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    /// Move target, degrees (one per joint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_deg: Option<Vec<f64>>,
    /// Move target in the joints' own units, rad or, for a prismatic joint, m (one per
    /// joint).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_rad: Option<Vec<f64>>,
    /// Move duration, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration_s: Option<f64>,
    /// Dwell duration, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dwell_s: Option<f64>,
    /// Move profile (default triangular).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<ProfileKind>,
    /// Fraction of a trapezoidal move spent accelerating (dimensionless), in `(0, 0.5]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel_fraction: Option<f64>,
}

impl SegmentSpec {
    /// Converts to a [`Segment`] (degrees to rad). `index` is the segment's position in its
    /// list, used in errors. Rejects a spec that is neither or both a move and a dwell, that
    /// gives both `to_deg` and `to_rad`, a move without a target or `duration_s`, and an
    /// `accel_fraction` missing for, or given without, a trapezoidal profile. Durations and
    /// values are checked by [`JointTrajectory::new`].
    pub fn to_segment(&self, index: usize) -> Result<Segment, TrajectoryError> {
        let is_move = self.to_deg.is_some()
            || self.to_rad.is_some()
            || self.duration_s.is_some()
            || self.profile.is_some()
            || self.accel_fraction.is_some();
        match (is_move, self.dwell_s) {
            (true, Some(_)) => Err(TrajectoryError::SpecBothMoveAndDwell { index }),
            (false, None) => Err(TrajectoryError::SpecNeitherMoveNorDwell { index }),
            (false, Some(duration_s)) => Ok(Segment::Dwell { duration_s }),
            (true, None) => {
                let to = match (&self.to_deg, &self.to_rad) {
                    (Some(_), Some(_)) => return Err(TrajectoryError::SpecBothDegAndRad { index }),
                    (Some(deg), None) => deg.iter().map(|d| d.to_radians()).collect(),
                    (None, Some(rad)) => rad.clone(),
                    (None, None) => {
                        return Err(TrajectoryError::SpecIncompleteMove {
                            index,
                            missing: "a target (to_deg or to_rad)",
                        })
                    }
                };
                let Some(duration_s) = self.duration_s else {
                    return Err(TrajectoryError::SpecIncompleteMove {
                        index,
                        missing: "duration_s",
                    });
                };
                let profile = match (self.profile.unwrap_or_default(), self.accel_fraction) {
                    (ProfileKind::Trapezoidal, Some(accel_fraction)) => {
                        Profile::Trapezoidal { accel_fraction }
                    }
                    (ProfileKind::Trapezoidal, None) => {
                        return Err(TrajectoryError::SpecAccelFraction {
                            index,
                            reason: "profile = \"trapezoidal\" needs accel_fraction (in (0, 0.5])",
                        })
                    }
                    (_, Some(_)) => {
                        return Err(TrajectoryError::SpecAccelFraction {
                            index,
                            reason: "accel_fraction is only for profile = \"trapezoidal\"",
                        })
                    }
                    (ProfileKind::Triangular, None) => Profile::Triangular,
                    (ProfileKind::Quintic, None) => Profile::Quintic,
                };
                Ok(Segment::Move {
                    to,
                    duration_s,
                    profile,
                })
            }
        }
    }
}

impl From<&Segment> for SegmentSpec {
    /// The spec of a segment (targets in rad), for writing it back to a file.
    fn from(segment: &Segment) -> Self {
        match segment {
            Segment::Dwell { duration_s } => SegmentSpec {
                dwell_s: Some(*duration_s),
                ..Default::default()
            },
            Segment::Move {
                to,
                duration_s,
                profile,
            } => {
                let (kind, accel_fraction) = match *profile {
                    Profile::Triangular => (ProfileKind::Triangular, None),
                    Profile::Trapezoidal { accel_fraction } => {
                        (ProfileKind::Trapezoidal, Some(accel_fraction))
                    }
                    Profile::Quintic => (ProfileKind::Quintic, None),
                };
                SegmentSpec {
                    to_rad: Some(to.clone()),
                    duration_s: Some(*duration_s),
                    profile: Some(kind),
                    accel_fraction,
                    ..Default::default()
                }
            }
        }
    }
}

/// A validated joint-space trajectory: a start position and a list of segments, with the
/// waypoints, start times and peak speeds precomputed so that [`JointTrajectory::sample`]
/// allocates nothing. Time runs from 0 to [`JointTrajectory::duration_s`].
#[derive(Debug, Clone, PartialEq)]
pub struct JointTrajectory {
    segments: Vec<Segment>,
    /// `waypoints[0]` is the start; `waypoints[i + 1]` the end of segment `i` (rad).
    waypoints: Vec<Vec<f64>>,
    /// Start time of each segment, s.
    start_times_s: Vec<f64>,
    /// Peak speed of each joint in each segment, rad/s.
    peak_speeds_rad_s: Vec<Vec<f64>>,
    duration_s: f64,
    /// Which joints are linear (their numbers are m, m/s): only the limit errors' units
    /// depend on it. Empty: none.
    linear: Vec<bool>,
}

impl JointTrajectory {
    /// Builds a trajectory from `start` (rad, one per joint) through `segments`. Checks that
    /// every move's target has one position per joint, that positions are finite, that
    /// durations are positive and finite, and that trapezoidal fractions are in `(0, 0.5]`.
    /// No segments is allowed (the trajectory holds `start`).
    pub fn new(start: Vec<f64>, segments: Vec<Segment>) -> Result<Self, TrajectoryError> {
        for (joint, &value_rad) in start.iter().enumerate() {
            if !value_rad.is_finite() {
                return Err(TrajectoryError::NonFinitePosition {
                    waypoint: Waypoint::Start,
                    joint,
                    value_rad,
                });
            }
        }
        let mut total_s = 0.0;
        for (segment, seg) in segments.iter().enumerate() {
            let duration_s = seg.duration_s();
            if !(duration_s > 0.0 && duration_s.is_finite()) {
                return Err(TrajectoryError::InvalidDuration {
                    segment,
                    duration_s,
                });
            }
            total_s += duration_s;
            if !total_s.is_finite() {
                return Err(TrajectoryError::DurationOverflow { segment, total_s });
            }
            if let Segment::Move { to, profile, .. } = seg {
                if to.len() != start.len() {
                    return Err(TrajectoryError::JointCountMismatch {
                        segment,
                        expected: start.len(),
                        actual: to.len(),
                    });
                }
                for (joint, &value_rad) in to.iter().enumerate() {
                    if !value_rad.is_finite() {
                        return Err(TrajectoryError::NonFinitePosition {
                            waypoint: Waypoint::EndOfSegment(segment),
                            joint,
                            value_rad,
                        });
                    }
                }
                profile.validate(segment)?;
            }
        }
        Ok(Self::precompute(start, segments))
    }

    /// Builds a trajectory from scenario-file segment descriptions (see [`SegmentSpec`]);
    /// `start` in rad.
    pub fn from_specs(start: Vec<f64>, specs: &[SegmentSpec]) -> Result<Self, TrajectoryError> {
        let segments = specs
            .iter()
            .enumerate()
            .map(|(i, spec)| spec.to_segment(i))
            .collect::<Result<Vec<_>, _>>()?;
        Self::new(start, segments)
    }

    /// Waypoints, start times and peak speeds of already validated input.
    fn precompute(start: Vec<f64>, segments: Vec<Segment>) -> Self {
        let mut waypoints = Vec::with_capacity(segments.len() + 1);
        let mut start_times_s = Vec::with_capacity(segments.len());
        let mut peak_speeds_rad_s = Vec::with_capacity(segments.len());
        waypoints.push(start);
        let mut t = 0.0;
        for seg in &segments {
            start_times_s.push(t);
            t += seg.duration_s();
            let from = &waypoints[waypoints.len() - 1];
            let (to, peaks) = match seg {
                Segment::Move {
                    to,
                    duration_s,
                    profile,
                } => {
                    let rate = profile.peak_rate(*duration_s);
                    let peaks = from
                        .iter()
                        .zip(to)
                        .map(|(a, b)| (b - a).abs() * rate)
                        .collect();
                    (to.clone(), peaks)
                }
                Segment::Dwell { .. } => (from.clone(), vec![0.0; from.len()]),
            };
            waypoints.push(to);
            peak_speeds_rad_s.push(peaks);
        }
        Self {
            segments,
            waypoints,
            start_times_s,
            peak_speeds_rad_s,
            duration_s: t,
            linear: Vec::new(),
        }
    }

    /// The paper's 1-DOF swing (§IV): joint 0 from 0 to 65° in 5 s, then back to 0 in 5 s,
    /// triangular profiles (peak `2·65°/5 s ≈ 0.4538 rad/s`); 10 s in all, one joint.
    pub fn swing_1dof() -> Self {
        let up = 65f64.to_radians();
        Self::precompute(
            vec![0.0],
            vec![
                Segment::Move {
                    to: vec![up],
                    duration_s: 5.0,
                    profile: Profile::Triangular,
                },
                Segment::Move {
                    to: vec![0.0],
                    duration_s: 5.0,
                    profile: Profile::Triangular,
                },
            ],
        )
    }

    /// Pick and place (§V): `stowed` → `reach` in `move_s` (triangular, synchronised) →
    /// dwell `grasp_s` → back to `stowed` in `move_s`. Positions in rad, times in s (both
    /// positive). Segment 1 is the grasp: it starts at `move_s`.
    pub fn pick_place(
        stowed: &[f64],
        reach: &[f64],
        move_s: f64,
        grasp_s: f64,
    ) -> Result<Self, TrajectoryError> {
        Self::new(
            stowed.to_vec(),
            vec![
                Segment::Move {
                    to: reach.to_vec(),
                    duration_s: move_s,
                    profile: Profile::Triangular,
                },
                Segment::Dwell {
                    duration_s: grasp_s,
                },
                Segment::Move {
                    to: stowed.to_vec(),
                    duration_s: move_s,
                    profile: Profile::Triangular,
                },
            ],
        )
    }

    /// The 3-DOF pick and place with the reference configurations of DESIGN.md §5: stowed
    /// (90°, −160°, 140°), reach (16.40°, −36.58°, 20.18°), 5 s moves, 1 s grasp; 11 s in all.
    pub fn pick_place_reference() -> Self {
        let stowed = [90.0f64, -160.0, 140.0].map(f64::to_radians).to_vec();
        let reach = [16.40f64, -36.58, 20.18].map(f64::to_radians).to_vec();
        Self::precompute(
            stowed.clone(),
            vec![
                Segment::Move {
                    to: reach,
                    duration_s: 5.0,
                    profile: Profile::Triangular,
                },
                Segment::Dwell { duration_s: 1.0 },
                Segment::Move {
                    to: stowed,
                    duration_s: 5.0,
                    profile: Profile::Triangular,
                },
            ],
        )
    }

    /// Checks every waypoint (the start included) against the joint limits `lower`/`upper`
    /// (rad, one per joint; ±∞ for an unlimited joint). `names` (one per joint, or empty for
    /// `joint 0`, `joint 1`, …) name the joints in errors. Since every profile is monotone,
    /// this checks the whole trajectory. A waypoint outside the limits gives
    /// [`TrajectoryError::UnreachableWaypoint`].
    pub fn check_limits(
        &self,
        lower: &[f64],
        upper: &[f64],
        names: &[String],
    ) -> Result<(), TrajectoryError> {
        let n = self.joint_count();
        check_count("lower position limits", n, lower.len())?;
        check_count("upper position limits", n, upper.len())?;
        check_names(n, names)?;
        for j in 0..n {
            let (lo, hi) = (lower[j], upper[j]);
            if lo.is_nan() || hi.is_nan() || lo > hi {
                return Err(TrajectoryError::InvalidPositionLimits {
                    joint: joint_name(names, j),
                    lower_rad: lo,
                    upper_rad: hi,
                });
            }
        }
        for (k, wp) in self.waypoints.iter().enumerate() {
            let waypoint = if k == 0 {
                Waypoint::Start
            } else {
                Waypoint::EndOfSegment(k - 1)
            };
            for (j, &value_rad) in wp.iter().enumerate() {
                if value_rad < lower[j] || value_rad > upper[j] {
                    return Err(TrajectoryError::UnreachableWaypoint {
                        waypoint,
                        joint: joint_name(names, j),
                        value_rad,
                        lower_rad: lower[j],
                        upper_rad: upper[j],
                        linear: self.is_linear(j),
                    });
                }
            }
        }
        Ok(())
    }

    /// Marks the linear (prismatic) joints, `linear[j]` for joint `j`: their positions are
    /// metres and speeds m/s, which the limit errors then say instead of rad and rad/s.
    /// Nothing else depends on it (the trajectory's numbers are the joints' own units).
    pub fn with_linear_joints(mut self, linear: Vec<bool>) -> Self {
        self.linear = linear;
        self
    }

    fn is_linear(&self, joint: usize) -> bool {
        self.linear.get(joint).copied().unwrap_or(false)
    }

    /// [`JointTrajectory::check_limits`] as a builder: returns the trajectory if it passes.
    pub fn with_position_limits(
        self,
        lower: &[f64],
        upper: &[f64],
        names: &[String],
    ) -> Result<Self, TrajectoryError> {
        self.check_limits(lower, upper, names)?;
        Ok(self)
    }

    /// Checks the peak speed of every joint in every segment against `limits_rad_s` (rad/s,
    /// one per joint, positive; `f64::INFINITY` for none). `names` as in
    /// [`JointTrajectory::check_limits`]. A joint that would move too fast gives
    /// [`TrajectoryError::VelocityLimitExceeded`].
    pub fn check_velocity_limits(
        &self,
        limits_rad_s: &[f64],
        names: &[String],
    ) -> Result<(), TrajectoryError> {
        let n = self.joint_count();
        check_count("velocity limits", n, limits_rad_s.len())?;
        check_names(n, names)?;
        for (j, &limit_rad_s) in limits_rad_s.iter().enumerate() {
            if limit_rad_s.is_nan() || limit_rad_s <= 0.0 {
                return Err(TrajectoryError::InvalidVelocityLimit {
                    joint: joint_name(names, j),
                    limit_rad_s,
                });
            }
        }
        for (segment, peaks) in self.peak_speeds_rad_s.iter().enumerate() {
            for (j, (&peak_rad_s, &limit_rad_s)) in peaks.iter().zip(limits_rad_s).enumerate() {
                if peak_rad_s > limit_rad_s {
                    return Err(TrajectoryError::VelocityLimitExceeded {
                        segment,
                        joint: joint_name(names, j),
                        peak_rad_s,
                        limit_rad_s,
                        linear: self.is_linear(j),
                    });
                }
            }
        }
        Ok(())
    }

    /// [`JointTrajectory::check_velocity_limits`] as a builder: returns the trajectory if it
    /// passes.
    pub fn with_velocity_limits(
        self,
        limits_rad_s: &[f64],
        names: &[String],
    ) -> Result<Self, TrajectoryError> {
        self.check_velocity_limits(limits_rad_s, names)?;
        Ok(self)
    }

    /// Writes the exact joint positions `q` (rad), rates `qd` (rad/s) and accelerations
    /// `qdd` (rad/s²) at time `t` (s). Before 0 (or NaN): the start at rest; at or after
    /// [`JointTrajectory::duration_s`]: the last waypoint at rest. At a segment boundary the
    /// later segment is used (positions and rates are continuous; accelerations may jump).
    /// Allocates nothing. Each slice should have [`JointTrajectory::joint_count`] entries
    /// (checked in debug builds); only the common length is written otherwise.
    pub fn sample(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = self.joint_count();
        debug_assert!(
            q.len() == n && qd.len() == n && qdd.len() == n,
            "sample: slices of {}, {}, {} entries for {n} joints",
            q.len(),
            qd.len(),
            qdd.len()
        );
        let hold = |wp: &[f64], q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]| {
            for (((qj, qdj), qddj), &w) in
                q.iter_mut().zip(qd.iter_mut()).zip(qdd.iter_mut()).zip(wp)
            {
                *qj = w;
                *qdj = 0.0;
                *qddj = 0.0;
            }
        };
        if t.is_nan() || t < 0.0 {
            // Before the start, or NaN.
            hold(&self.waypoints[0], q, qd, qdd);
            return;
        }
        if t >= self.duration_s {
            // After the end (or no segments at all).
            hold(&self.waypoints[self.waypoints.len() - 1], q, qd, qdd);
            return;
        }
        // start_times_s[0] = 0 ≤ t, so the partition point is at least 1.
        let i = self
            .start_times_s
            .partition_point(|&s| s <= t)
            .saturating_sub(1);
        let from = &self.waypoints[i];
        match &self.segments[i] {
            Segment::Dwell { .. } => hold(from, q, qd, qdd),
            Segment::Move {
                to,
                duration_s,
                profile,
            } => {
                let (s, sd, sdd) = profile.evaluate(t - self.start_times_s[i], *duration_s);
                for ((((qj, qdj), qddj), &a), &b) in q
                    .iter_mut()
                    .zip(qd.iter_mut())
                    .zip(qdd.iter_mut())
                    .zip(from)
                    .zip(to)
                {
                    let d = b - a;
                    *qj = a + d * s;
                    *qdj = d * sd;
                    *qddj = d * sdd;
                }
            }
        }
    }

    /// Total duration, s (0 with no segments).
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.waypoints[0].len()
    }

    /// The segments, as given.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Waypoints, rad: the start, then the end position of each segment (segment count + 1
    /// entries; a dwell repeats the previous one).
    pub fn waypoints(&self) -> &[Vec<f64>] {
        &self.waypoints
    }

    /// Start time of each segment, s (the first is 0).
    pub fn segment_start_times(&self) -> &[f64] {
        &self.start_times_s
    }

    /// Peak speed of each joint in each segment, rad/s: `peak_speeds()[segment][joint]`
    /// (0 in a dwell).
    pub fn peak_speeds(&self) -> &[Vec<f64>] {
        &self.peak_speeds_rad_s
    }

    /// Position held after the end, rad.
    pub fn final_position(&self) -> &[f64] {
        &self.waypoints[self.waypoints.len() - 1]
    }
}

fn check_count(what: &'static str, expected: usize, actual: usize) -> Result<(), TrajectoryError> {
    if expected == actual {
        Ok(())
    } else {
        Err(TrajectoryError::LimitCountMismatch {
            what,
            expected,
            actual,
        })
    }
}

fn check_names(expected: usize, names: &[String]) -> Result<(), TrajectoryError> {
    if names.is_empty() {
        Ok(())
    } else {
        check_count("joint names", expected, names.len())
    }
}

fn joint_name(names: &[String], j: usize) -> String {
    names
        .get(j)
        .cloned()
        .unwrap_or_else(|| format!("joint {j}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    const PROFILES: [Profile; 5] = [
        Profile::Triangular,
        Profile::Trapezoidal {
            accel_fraction: 0.25,
        },
        Profile::Trapezoidal {
            accel_fraction: 0.1,
        },
        Profile::Trapezoidal {
            accel_fraction: 0.5,
        },
        Profile::Quintic,
    ];

    fn sample_vec(traj: &JointTrajectory, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let n = traj.joint_count();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        traj.sample(t, &mut q, &mut qd, &mut qdd);
        (q, qd, qdd)
    }

    #[test]
    fn profile_end_conditions() {
        let T = 3.7;
        for p in PROFILES {
            let (s0, sd0, _) = p.evaluate(0.0, T);
            let (s1, sd1, sdd1) = p.evaluate(T, T);
            assert_eq!((s0, sd0), (0.0, 0.0), "{p:?}");
            assert_eq!((s1, sd1, sdd1), (1.0, 0.0, 0.0), "{p:?}");
            // Approaching the end from inside: continuous position and rate.
            let (s, sd, _) = p.evaluate(T * (1.0 - 1e-12), T);
            assert!((s - 1.0).abs() < 1e-9 && sd.abs() < 1e-9, "{p:?}: {s} {sd}");
            assert_eq!(p.evaluate(-1.0, T), (0.0, 0.0, 0.0));
            assert_eq!(p.evaluate(f64::NAN, T), (0.0, 0.0, 0.0));
            assert_eq!(p.evaluate(T + 1.0, T), (1.0, 0.0, 0.0));
            // Monotone and within [0, 1]; midpoint at one half by symmetry.
            let mut prev = 0.0;
            for k in 0..=1000 {
                let (s, sd, _) = p.evaluate(T * k as f64 / 1000.0, T);
                assert!((0.0..=1.0).contains(&s) && s >= prev && sd >= 0.0, "{p:?}");
                prev = s;
            }
            assert!((p.evaluate(T / 2.0, T).0 - 0.5).abs() < 1e-14, "{p:?}");
        }
        let (_, _, sdd0) = Profile::Quintic.evaluate(0.0, T);
        let (_, _, sdd1) = Profile::Quintic.evaluate(T * (1.0 - 1e-12), T);
        assert_eq!(sdd0, 0.0);
        assert!(sdd1.abs() < 1e-9);
    }

    #[test]
    fn profile_peaks_match_closed_forms() {
        let T = 2.5;
        for p in PROFILES {
            let (mut max_sd, mut max_sdd) = (0.0f64, 0.0f64);
            for k in 0..=100_000 {
                let (_, sd, sdd) = p.evaluate(T * k as f64 / 100_000.0, T);
                max_sd = max_sd.max(sd);
                max_sdd = max_sdd.max(sdd.abs());
            }
            assert!((max_sd - p.peak_rate(T)).abs() < 1e-8, "{p:?}: {max_sd}");
            assert!(
                (max_sdd - p.peak_acceleration(T)).abs() < 1e-6,
                "{p:?}: {max_sdd}"
            );
        }
        assert!((Profile::Triangular.peak_rate(T) - 2.0 / T).abs() < 1e-15);
        // f = 0.5 is the triangular profile.
        for k in 0..=100 {
            let t = T * k as f64 / 100.0;
            let a = Profile::Triangular.evaluate(t, T);
            let b = Profile::Trapezoidal {
                accel_fraction: 0.5,
            }
            .evaluate(t, T);
            assert!(
                (a.0 - b.0).abs() < 1e-15 && (a.1 - b.1).abs() < 1e-15 && (a.2 - b.2).abs() < 1e-15
            );
        }
    }

    /// A 3-joint trajectory with every profile, a dwell, zero and negative distances.
    fn mixed() -> JointTrajectory {
        JointTrajectory::new(
            vec![0.1, -0.3, 1.0],
            vec![
                Segment::Move {
                    to: vec![1.2, -0.3, -0.5],
                    duration_s: 2.0,
                    profile: Profile::Triangular,
                },
                Segment::Dwell { duration_s: 0.7 },
                Segment::Move {
                    to: vec![-0.4, 0.8, 0.2],
                    duration_s: 1.6,
                    profile: Profile::Trapezoidal {
                        accel_fraction: 0.25,
                    },
                },
                Segment::Move {
                    to: vec![0.0, 0.0, 0.0],
                    duration_s: 2.3,
                    profile: Profile::Quintic,
                },
                Segment::Move {
                    to: vec![0.5, 0.5, 0.5],
                    duration_s: 1.1,
                    profile: Profile::Trapezoidal {
                        accel_fraction: 0.1,
                    },
                },
            ],
        )
        .unwrap()
    }

    /// Times at which the acceleration may jump.
    fn breakpoints(traj: &JointTrajectory) -> Vec<f64> {
        let mut b = vec![traj.duration_s()];
        for (seg, &t0) in traj.segments().iter().zip(traj.segment_start_times()) {
            b.push(t0);
            if let Segment::Move {
                duration_s: T,
                profile,
                ..
            } = seg
            {
                match profile {
                    Profile::Triangular => b.push(t0 + T / 2.0),
                    Profile::Trapezoidal { accel_fraction: f } => {
                        b.push(t0 + f * T);
                        b.push(t0 + T - f * T);
                    }
                    Profile::Quintic => {}
                }
            }
        }
        b
    }

    #[test]
    fn derivatives_match_central_differences() {
        let traj = mixed();
        let kinks = breakpoints(&traj);
        let h = 1e-5;
        let mut checked = 0;
        let mut t = -0.5;
        while t < traj.duration_s() + 0.5 {
            t += 0.00731;
            if kinks.iter().any(|&b| (t - b).abs() < 10.0 * h) {
                continue;
            }
            let (_, qd, qdd) = sample_vec(&traj, t);
            let (qp, qdp, _) = sample_vec(&traj, t + h);
            let (qm, qdm, _) = sample_vec(&traj, t - h);
            for j in 0..3 {
                let v_fd = (qp[j] - qm[j]) / (2.0 * h);
                let a_fd = (qdp[j] - qdm[j]) / (2.0 * h);
                assert!(
                    (v_fd - qd[j]).abs() < 1e-6,
                    "t = {t}, joint {j}: {v_fd} vs {}",
                    qd[j]
                );
                assert!(
                    (a_fd - qdd[j]).abs() < 1e-6,
                    "t = {t}, joint {j}: {a_fd} vs {}",
                    qdd[j]
                );
            }
            checked += 1;
        }
        assert!(checked > 1000);
    }

    #[test]
    fn position_and_rate_continuous_at_boundaries() {
        let traj = mixed();
        for &b in &breakpoints(&traj) {
            let (q0, qd0, _) = sample_vec(&traj, b - 1e-10);
            let (q1, qd1, _) = sample_vec(&traj, b);
            for j in 0..3 {
                assert!(
                    (q0[j] - q1[j]).abs() < 1e-8 && (qd0[j] - qd1[j]).abs() < 1e-8,
                    "t = {b}"
                );
            }
        }
        // Waypoints are hit exactly at segment starts.
        for (i, &t0) in traj.segment_start_times().iter().enumerate() {
            assert_eq!(sample_vec(&traj, t0).0, traj.waypoints()[i]);
        }
    }

    #[test]
    fn synchronised_joints_finish_together() {
        let traj = JointTrajectory::new(
            vec![0.0, 1.0, -2.0],
            vec![Segment::Move {
                to: vec![3.0, 0.5, -2.0],
                duration_s: 4.0,
                profile: Profile::Quintic,
            }],
        )
        .unwrap();
        for k in 1..400 {
            let t = 4.0 * k as f64 / 400.0;
            let (q, qd, _) = sample_vec(&traj, t);
            // Same normalised progress on every moving joint; the still joint does not move.
            let s0 = q[0] / 3.0;
            let s1 = (q[1] - 1.0) / -0.5;
            assert!((s0 - s1).abs() < 1e-12 && q[2] == -2.0 && qd[2] == 0.0);
            assert!(qd[0] > 0.0 && qd[1] < 0.0);
        }
        let (q, qd, qdd) = sample_vec(&traj, 4.0);
        assert_eq!(
            (q, qd, qdd),
            (vec![3.0, 0.5, -2.0], vec![0.0; 3], vec![0.0; 3])
        );
        let peaks = &traj.peak_speeds()[0];
        assert!(
            (peaks[0] - 3.0 * 15.0 / 32.0).abs() < 1e-12
                && (peaks[1] - 0.5 * 15.0 / 32.0).abs() < 1e-12
        );
        assert_eq!(peaks[2], 0.0);
    }

    #[test]
    fn dwell_holds_and_end_holds() {
        let traj = mixed();
        let t0 = traj.segment_start_times()[1];
        for k in 0..50 {
            let (q, qd, qdd) = sample_vec(&traj, t0 + 0.7 * k as f64 / 50.0);
            assert_eq!(q, traj.waypoints()[1]);
            assert_eq!((qd, qdd), (vec![0.0; 3], vec![0.0; 3]));
        }
        for t in [
            traj.duration_s(),
            traj.duration_s() + 1e-9,
            100.0,
            f64::INFINITY,
        ] {
            let (q, qd, qdd) = sample_vec(&traj, t);
            assert_eq!(q, traj.final_position());
            assert_eq!((qd, qdd), (vec![0.0; 3], vec![0.0; 3]));
        }
        for t in [-1e-9, -5.0, f64::NEG_INFINITY, f64::NAN] {
            let (q, qd, qdd) = sample_vec(&traj, t);
            assert_eq!(q, vec![0.1, -0.3, 1.0]);
            assert_eq!((qd, qdd), (vec![0.0; 3], vec![0.0; 3]));
        }
        assert_eq!(traj.final_position(), &[0.5, 0.5, 0.5]);
        assert!((traj.duration_s() - 7.7).abs() < 1e-12);
        assert_eq!(traj.waypoints().len(), 6);
        assert_eq!(traj.peak_speeds()[1], vec![0.0; 3]);
    }

    #[test]
    fn empty_trajectory_holds_start() {
        let traj = JointTrajectory::new(vec![0.3, 0.4], vec![]).unwrap();
        assert_eq!(traj.duration_s(), 0.0);
        for t in [-1.0, 0.0, 1.0] {
            assert_eq!(
                sample_vec(&traj, t),
                (vec![0.3, 0.4], vec![0.0; 2], vec![0.0; 2])
            );
        }
    }

    #[test]
    fn swing_1dof_matches_the_paper() {
        let traj = JointTrajectory::swing_1dof();
        assert_eq!(traj.joint_count(), 1);
        assert_eq!(traj.duration_s(), 10.0);
        assert_eq!(traj.segment_start_times(), &[0.0, 5.0]);
        let peak = 2.0 * 65f64.to_radians() / 5.0;
        assert!((peak - 0.4538).abs() < 1e-4);
        assert!((traj.peak_speeds()[0][0] - peak).abs() < 1e-12);
        assert!((traj.peak_speeds()[1][0] - peak).abs() < 1e-12);
        let (q, qd, _) = sample_vec(&traj, 2.5);
        assert!((q[0] - 32.5f64.to_radians()).abs() < 1e-12 && (qd[0] - peak).abs() < 1e-12);
        let (q, qd, _) = sample_vec(&traj, 5.0);
        assert!((q[0] - 65f64.to_radians()).abs() < 1e-12 && qd[0] == 0.0);
        let (_, qd, _) = sample_vec(&traj, 7.5);
        assert!((qd[0] + peak).abs() < 1e-12);
        assert_eq!(sample_vec(&traj, 10.0), (vec![0.0], vec![0.0], vec![0.0]));
        let (q, _, _) = sample_vec(&traj, 10.0 - 1e-9);
        assert!(q[0].abs() < 1e-12);
        // Same as the validated constructor.
        let checked =
            JointTrajectory::new(traj.waypoints()[0].clone(), traj.segments().to_vec()).unwrap();
        assert_eq!(checked, traj);
    }

    #[test]
    fn pick_place_timing_and_grasp() {
        let stowed = [90.0f64, -160.0, 140.0].map(f64::to_radians);
        let reach = [16.40f64, -36.58, 20.18].map(f64::to_radians);
        let traj = JointTrajectory::pick_place(&stowed, &reach, 5.0, 1.0).unwrap();
        assert_eq!(traj, JointTrajectory::pick_place_reference());
        assert_eq!(traj.duration_s(), 11.0);
        assert_eq!(traj.segment_start_times(), &[0.0, 5.0, 6.0]);
        for t in [5.0, 5.3, 5.999] {
            let (q, qd, qdd) = sample_vec(&traj, t);
            assert_eq!(q, reach.to_vec());
            assert_eq!((qd, qdd), (vec![0.0; 3], vec![0.0; 3]));
        }
        assert_eq!(sample_vec(&traj, 0.0).0, stowed.to_vec());
        assert_eq!(sample_vec(&traj, 11.0).0, stowed.to_vec());
        // Synchronised: every joint is halfway at 2.5 s and 8.5 s.
        for t in [2.5, 8.5] {
            let (q, _, _) = sample_vec(&traj, t);
            for j in 0..3 {
                assert!((q[j] - 0.5 * (stowed[j] + reach[j])).abs() < 1e-12);
            }
        }
        for j in 0..3 {
            assert!(
                (traj.peak_speeds()[0][j] - 2.0 * (reach[j] - stowed[j]).abs() / 5.0).abs() < 1e-12
            );
        }
        assert!(matches!(
            JointTrajectory::pick_place(&stowed, &reach[..2], 5.0, 1.0),
            Err(TrajectoryError::JointCountMismatch {
                segment: 0,
                expected: 3,
                actual: 2
            })
        ));
        assert!(matches!(
            JointTrajectory::pick_place(&stowed, &reach, 5.0, 0.0),
            Err(TrajectoryError::InvalidDuration { segment: 1, .. })
        ));
    }

    #[test]
    fn error_length_mismatch() {
        let err = JointTrajectory::new(
            vec![0.0, 0.0],
            vec![
                Segment::Move {
                    to: vec![1.0, 1.0],
                    duration_s: 1.0,
                    profile: Profile::Triangular,
                },
                Segment::Dwell { duration_s: 1.0 },
                Segment::Move {
                    to: vec![1.0, 1.0, 1.0],
                    duration_s: 1.0,
                    profile: Profile::Triangular,
                },
            ],
        )
        .unwrap_err();
        assert_eq!(
            err,
            TrajectoryError::JointCountMismatch {
                segment: 2,
                expected: 2,
                actual: 3
            }
        );
        let msg = err.to_string();
        assert!(
            msg.contains("segment 2")
                && msg.contains("3 joint positions")
                && msg.contains("expected 2"),
            "{msg}"
        );
    }

    #[test]
    fn error_bad_durations_and_values() {
        for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let err = JointTrajectory::new(
                vec![0.0],
                vec![
                    Segment::Dwell { duration_s: 1.0 },
                    Segment::Move {
                        to: vec![1.0],
                        duration_s: d,
                        profile: Profile::Quintic,
                    },
                ],
            )
            .unwrap_err();
            assert!(
                matches!(err, TrajectoryError::InvalidDuration { segment: 1, .. }),
                "{err}"
            );
            assert!(err.to_string().contains("segment 1"));
            let err = JointTrajectory::new(vec![0.0], vec![Segment::Dwell { duration_s: d }])
                .unwrap_err();
            assert!(
                matches!(err, TrajectoryError::InvalidDuration { segment: 0, .. }),
                "{err}"
            );
        }
        let err = JointTrajectory::new(
            vec![0.0],
            vec![
                Segment::Dwell {
                    duration_s: f64::MAX,
                },
                Segment::Dwell {
                    duration_s: f64::MAX,
                },
            ],
        )
        .unwrap_err();
        assert!(
            matches!(err, TrajectoryError::DurationOverflow { segment: 1, .. }),
            "{err}"
        );
        let err = JointTrajectory::new(vec![0.0, f64::NAN], vec![]).unwrap_err();
        assert!(matches!(
            err,
            TrajectoryError::NonFinitePosition {
                waypoint: Waypoint::Start,
                joint: 1,
                ..
            }
        ));
        let err = JointTrajectory::new(
            vec![0.0, 0.0],
            vec![Segment::Move {
                to: vec![f64::INFINITY, 0.0],
                duration_s: 1.0,
                profile: Profile::Triangular,
            }],
        )
        .unwrap_err();
        assert!(matches!(
            err,
            TrajectoryError::NonFinitePosition {
                waypoint: Waypoint::EndOfSegment(0),
                joint: 0,
                ..
            }
        ));
        for f in [0.0, -0.1, 0.51, f64::NAN] {
            let err = JointTrajectory::new(
                vec![0.0],
                vec![Segment::Move {
                    to: vec![1.0],
                    duration_s: 1.0,
                    profile: Profile::Trapezoidal { accel_fraction: f },
                }],
            )
            .unwrap_err();
            assert!(
                matches!(
                    err,
                    TrajectoryError::InvalidAccelFraction { segment: 0, .. }
                ),
                "{err}"
            );
        }
    }

    #[test]
    fn error_waypoint_outside_limits_names_joint() {
        let traj = JointTrajectory::pick_place_reference();
        let names: Vec<String> = ["shoulder", "elbow", "wrist"].map(String::from).to_vec();
        let pi = std::f64::consts::PI;
        // Wide limits pass.
        traj.check_limits(&[-pi; 3], &[pi; 3], &names).unwrap();
        traj.check_limits(&[f64::NEG_INFINITY; 3], &[f64::INFINITY; 3], &[])
            .unwrap();
        // Elbow limited to [-120°, 120°]: the start (-160°) is unreachable.
        let lower = [-pi, -120f64.to_radians(), -pi];
        let upper = [pi, 120f64.to_radians(), pi];
        let err = traj.check_limits(&lower, &upper, &names).unwrap_err();
        match &err {
            TrajectoryError::UnreachableWaypoint {
                waypoint,
                joint,
                value_rad,
                ..
            } => {
                assert_eq!(*waypoint, Waypoint::Start);
                assert_eq!(joint, "elbow");
                assert!((value_rad - (-160f64).to_radians()).abs() < 1e-12);
            }
            other => panic!("{other}"),
        }
        let msg = err.to_string();
        assert!(
            msg.contains("unreachable waypoint")
                && msg.contains("'elbow'")
                && msg.contains("-160.000°"),
            "{msg}"
        );
        // A reach target beyond the wrist's limit names segment 0.
        let lower = [-pi, -pi, 30f64.to_radians()];
        let err = traj
            .clone()
            .with_position_limits(&lower, &[pi; 3], &[])
            .unwrap_err();
        assert!(
            matches!(&err, TrajectoryError::UnreachableWaypoint { waypoint: Waypoint::EndOfSegment(0), joint, .. } if joint == "joint 2"),
            "{err}"
        );
        assert!(err.to_string().contains("segment 0"));
        // Malformed limits.
        assert!(matches!(
            traj.check_limits(&[0.0; 2], &[1.0; 3], &[]),
            Err(TrajectoryError::LimitCountMismatch {
                expected: 3,
                actual: 2,
                ..
            })
        ));
        assert!(matches!(
            traj.check_limits(&[-pi; 3], &[pi; 3], &names[..1]),
            Err(TrajectoryError::LimitCountMismatch {
                what: "joint names",
                ..
            })
        ));
        assert!(matches!(
            traj.check_limits(&[-pi, 1.0, -pi], &[pi, 0.0, pi], &names),
            Err(TrajectoryError::InvalidPositionLimits { ref joint, .. }) if joint == "elbow"
        ));
    }

    #[test]
    fn velocity_limits() {
        let traj = JointTrajectory::swing_1dof();
        let names = vec!["swing".to_string()];
        let traj = traj.with_velocity_limits(&[0.5], &names).unwrap();
        let err = traj.check_velocity_limits(&[0.45], &names).unwrap_err();
        match &err {
            TrajectoryError::VelocityLimitExceeded {
                segment,
                joint,
                peak_rad_s,
                limit_rad_s,
                ..
            } => {
                assert_eq!((*segment, joint.as_str(), *limit_rad_s), (0, "swing", 0.45));
                assert!((peak_rad_s - 0.45379).abs() < 1e-5);
            }
            other => panic!("{other}"),
        }
        assert!(err.to_string().contains("'swing'") && err.to_string().contains("segment 0"));
        for bad in [0.0, -1.0, f64::NAN] {
            assert!(matches!(
                traj.check_velocity_limits(&[bad], &[]),
                Err(TrajectoryError::InvalidVelocityLimit { .. })
            ));
        }
        traj.check_velocity_limits(&[f64::INFINITY], &[]).unwrap();
        assert!(matches!(
            traj.check_velocity_limits(&[], &[]),
            Err(TrajectoryError::LimitCountMismatch { .. })
        ));
    }

    #[derive(Deserialize)]
    struct File {
        segments: Vec<SegmentSpec>,
    }

    #[test]
    fn specs_from_toml() {
        let text = r#"
            segments = [
                { to_deg = [16.4, -36.58, 20.18], duration_s = 5.0, profile = "triangular" },
                { dwell_s = 1.0 },
                { to_rad = [1.0, 2.0, 3.0], duration_s = 2.0, profile = "trapezoidal", accel_fraction = 0.25 },
                { to_deg = [0.0, 0.0, 0.0], duration_s = 3.0, profile = "quintic" },
                { to_deg = [10.0, 0.0, 0.0], duration_s = 3.0 },
            ]
        "#;
        let file: File = toml::from_str(text).unwrap();
        let segs: Vec<Segment> = file
            .segments
            .iter()
            .enumerate()
            .map(|(i, s)| s.to_segment(i).unwrap())
            .collect();
        match &segs[0] {
            Segment::Move {
                to,
                duration_s,
                profile,
            } => {
                assert!((to[1] - (-36.58f64).to_radians()).abs() < 1e-15);
                assert_eq!((*duration_s, *profile), (5.0, Profile::Triangular));
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(segs[1], Segment::Dwell { duration_s: 1.0 });
        assert_eq!(
            segs[2],
            Segment::Move {
                to: vec![1.0, 2.0, 3.0],
                duration_s: 2.0,
                profile: Profile::Trapezoidal {
                    accel_fraction: 0.25
                }
            }
        );
        assert!(matches!(
            segs[3],
            Segment::Move {
                profile: Profile::Quintic,
                ..
            }
        ));
        assert!(matches!(
            segs[4],
            Segment::Move {
                profile: Profile::Triangular,
                ..
            }
        ));
        let traj = JointTrajectory::from_specs(vec![0.0; 3], &file.segments).unwrap();
        assert_eq!(traj.duration_s(), 14.0);
        // Round trip through SegmentSpec.
        for seg in &segs {
            assert_eq!(&SegmentSpec::from(seg).to_segment(0).unwrap(), seg);
        }
        // Profile's own serde form.
        #[derive(Deserialize, Serialize)]
        struct Wrap {
            a: Profile,
            b: Profile,
        }
        let w: Wrap =
            toml::from_str("a = \"quintic\"\nb = { trapezoidal = { accel_fraction = 0.2 } }")
                .unwrap();
        assert_eq!(
            (w.a, w.b),
            (
                Profile::Quintic,
                Profile::Trapezoidal {
                    accel_fraction: 0.2
                }
            )
        );
        let back: Wrap = toml::from_str(&toml::to_string(&w).unwrap()).unwrap();
        assert_eq!((back.a, back.b), (w.a, w.b));
    }

    #[test]
    fn spec_errors_name_the_index() {
        let parse = |s: &str| -> SegmentSpec { toml::from_str(s).unwrap() };
        let err = parse("to_deg = [1.0]\nduration_s = 1.0\ndwell_s = 1.0")
            .to_segment(4)
            .unwrap_err();
        assert_eq!(err, TrajectoryError::SpecBothMoveAndDwell { index: 4 });
        assert!(err.to_string().contains("segment 4"));
        assert_eq!(
            parse("dwell_s = 1.0\nprofile = \"quintic\"").to_segment(1),
            Err(TrajectoryError::SpecBothMoveAndDwell { index: 1 })
        );
        assert_eq!(
            SegmentSpec::default().to_segment(2),
            Err(TrajectoryError::SpecNeitherMoveNorDwell { index: 2 })
        );
        assert_eq!(
            parse("to_deg = [1.0]\nto_rad = [1.0]\nduration_s = 1.0").to_segment(0),
            Err(TrajectoryError::SpecBothDegAndRad { index: 0 })
        );
        assert!(matches!(
            parse("to_deg = [1.0]").to_segment(3),
            Err(TrajectoryError::SpecIncompleteMove {
                index: 3,
                missing: "duration_s"
            })
        ));
        assert!(matches!(
            parse("duration_s = 1.0").to_segment(3),
            Err(TrajectoryError::SpecIncompleteMove { index: 3, .. })
        ));
        assert!(matches!(
            parse("to_deg = [1.0]\nduration_s = 1.0\nprofile = \"trapezoidal\"").to_segment(5),
            Err(TrajectoryError::SpecAccelFraction { index: 5, .. })
        ));
        assert!(matches!(
            parse("to_deg = [1.0]\nduration_s = 1.0\naccel_fraction = 0.2").to_segment(6),
            Err(TrajectoryError::SpecAccelFraction { index: 6, .. })
        ));
        // Unknown keys and unknown profiles are refused by serde.
        assert!(toml::from_str::<SegmentSpec>("to_deg = [1.0]\nduration = 1.0").is_err());
        assert!(toml::from_str::<SegmentSpec>(
            "to_deg = [1.0]\nduration_s = 1.0\nprofile = \"cubic\""
        )
        .is_err());
        // from_specs reports the failing index, and checks values after conversion.
        let specs = vec![
            parse("dwell_s = 1.0"),
            parse("dwell_s = 1.0\nto_deg = [2.0]"),
        ];
        assert_eq!(
            JointTrajectory::from_specs(vec![0.0], &specs),
            Err(TrajectoryError::SpecBothMoveAndDwell { index: 1 })
        );
        let specs = vec![parse("dwell_s = -1.0")];
        assert!(matches!(
            JointTrajectory::from_specs(vec![0.0], &specs),
            Err(TrajectoryError::InvalidDuration { segment: 0, .. })
        ));
    }
}
