//! The run loop: plant, flight controller sampled at its own rate, allocation, events
//! (payload, rotor failure), logging and divergence checks, for one model kind.
#![allow(non_snake_case)]

use super::assembly::coupled_model;
use super::coupled::{ArmDrive, BaseMotion, CoupledPlant, JointStop};
use super::log::{AllocationCode, SimLog};
use super::measurement::{
    euler_rates, roll_pitch_of_quaternion, rotation_from_euler_zyx, UavKinematics,
};
use super::replay::{Input, TimedInput};
use super::rotors::RotorBank;
use super::scenario::{
    changed_fields, default_mount, ArmDriveKind, DisturbanceShape, InitialState, ModelKind,
    Scenario, ScenarioError, UavModelKind,
};
use super::stage_a::StageA;
use super::uav_only::{ArmLoad, CompositeArm, UavEquations, UavOnlyPlant};
use crate::algorithms::rnea;
use crate::control::{
    ControlError, FlightController, FlightControllerConfig, FlightSetpoint, FlightState, Saturation,
};
use crate::integrator::time_text;
use crate::integrator::{ConfigurationSpace, Dynamics, EuclideanSpace, Rk4, State, StepError};
use crate::model::joint::matrix_to_quaternion;
use crate::model::{JointKind, JointLimits, Model, ModelBuilder};
use crate::spatial::{Force, Transform};
use crate::trajectory::{JointTrajectory, TrajectoryError};
use crate::vehicle::{
    AllocationMatrix, AllocationReport, AllocationStatus, Allocator, AllocatorChoice,
    PseudoInverseAllocator, QpAllocator, Vehicle, VehicleError,
};
use nalgebra::{Vector3, Vector4};
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;
use thiserror::Error;

/// A UAV at this speed or more at the end of a run (m/s) is still moving: a warning says
/// its final values are not settled. The shipped scenarios end below 1e-4 m/s, and
/// pick-place with a payload under the position loop below 1e-4 m/s too; without the
/// loop a payload drifts on at about 3 mm/s per 0.1 kg.
pub const UNSETTLED_SPEED_M_S: f64 = 0.001;

/// Why a simulation could not be built or did not finish.
#[derive(Debug, Error)]
pub enum SimError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A setting the scenario gives is invalid.
    #[error("scenario '{source_name}': {message}")]
    Invalid {
        source_name: String,
        message: String,
    },
    /// The run diverged.
    #[error("simulation diverged at t = {} s: {reason}", time_text(*time_s))]
    Diverged { time_s: f64, reason: String },
    /// The caller stopped the run (e.g. Ctrl-C).
    #[error("simulation interrupted at t = {} s", time_text(*time_s))]
    Interrupted { time_s: f64 },
}

impl From<StepError> for SimError {
    fn from(e: StepError) -> Self {
        match e {
            StepError::Diverged {
                time_s,
                quantity,
                index,
                value,
            } => SimError::Diverged {
                time_s,
                reason: format!("{quantity}[{index}] = {value}"),
            },
            StepError::Dynamics { time_s, reason } => SimError::Diverged { time_s, reason },
        }
    }
}

/// The plant being integrated.
#[derive(Clone, Debug)]
enum Plant {
    Coupled(Box<CoupledPlant>),
    UavOnly(Box<UavOnlyPlant>),
}

impl Dynamics for Plant {
    fn evaluate(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        x: &[f64],
        dv: &mut [f64],
        dx: &mut [f64],
    ) -> Result<(), StepError> {
        match self {
            Plant::Coupled(p) => p.evaluate(t, q, v, x, dv, dx),
            Plant::UavOnly(p) => p.evaluate(t, q, v, x, dv, dx),
        }
    }

    fn begin_step(&mut self) {
        match self {
            Plant::Coupled(p) => p.begin_step(),
            Plant::UavOnly(p) => p.begin_step(),
        }
    }
}

impl Plant {
    fn rotors(&self) -> &RotorBank {
        match self {
            Plant::Coupled(p) => &p.rotors,
            Plant::UavOnly(p) => &p.rotors,
        }
    }
    fn rotors_mut(&mut self) -> &mut RotorBank {
        match self {
            Plant::Coupled(p) => &mut p.rotors,
            Plant::UavOnly(p) => &mut p.rotors,
        }
    }
    /// The wrench from outside on the UAV (world axes), while one acts.
    fn external_wrench_W(&self) -> Option<Force> {
        match self {
            Plant::Coupled(p) => p.external_wrench_W,
            Plant::UavOnly(p) => p.external_wrench_W,
        }
    }
    /// The airframe's drag in the wind, if it has any.
    fn drag(&self) -> Option<&super::drag::Drag> {
        match self {
            Plant::Coupled(p) => p.drag.as_ref(),
            Plant::UavOnly(p) => p.drag.as_ref(),
        }
    }

    fn external_wrench_W_mut(&mut self) -> &mut Option<Force> {
        match self {
            Plant::Coupled(p) => &mut p.external_wrench_W,
            Plant::UavOnly(p) => &mut p.external_wrench_W,
        }
    }
}

/// The configuration manifold of the plant.
#[derive(Clone, Debug)]
enum Space {
    Multibody(Model),
    Euclidean(EuclideanSpace),
}

impl ConfigurationSpace for Space {
    fn nq(&self) -> usize {
        match self {
            Space::Multibody(m) => m.nq,
            Space::Euclidean(e) => e.nq(),
        }
    }
    fn nv(&self) -> usize {
        match self {
            Space::Multibody(m) => m.nv,
            Space::Euclidean(e) => e.nv(),
        }
    }
    fn retract(&self, q0: &[f64], theta: &[f64], q: &mut [f64]) {
        match self {
            Space::Multibody(m) => m.retract(q0, theta, q),
            Space::Euclidean(e) => e.retract(q0, theta, q),
        }
    }
    fn tangent_rate(&self, q: &[f64], v: &[f64], theta: &[f64], out: &mut [f64]) {
        match self {
            Space::Multibody(m) => m.tangent_rate(q, v, theta, out),
            Space::Euclidean(e) => e.tangent_rate(q, v, theta, out),
        }
    }
}

/// One of the two allocators, unboxed so a simulation is `Send`.
#[derive(Clone, Debug)]
enum AnyAllocator {
    PseudoInverse(PseudoInverseAllocator),
    Qp(Box<QpAllocator>),
}

impl AnyAllocator {
    fn new(matrix: AllocationMatrix, choice: &AllocatorChoice) -> Result<Self, VehicleError> {
        Ok(match choice {
            AllocatorChoice::PseudoInverse => {
                AnyAllocator::PseudoInverse(PseudoInverseAllocator::new(matrix))
            }
            AllocatorChoice::Qp(settings) => {
                AnyAllocator::Qp(Box::new(QpAllocator::new(matrix, settings.clone())?))
            }
        })
    }
    fn allocate(&mut self, u: &Vector4<f64>, out: &mut [f64]) -> AllocationReport {
        match self {
            AnyAllocator::PseudoInverse(a) => a.allocate(u, out),
            AnyAllocator::Qp(a) => a.allocate(u, out),
        }
    }
}

/// What drives the rotors in place of the flight controller (RL policies, your own
/// controller): a control input for the allocator, or the rotor speeds themselves.
#[derive(Clone, Debug, PartialEq)]
enum ExternalCommand {
    /// `U = [U1 (N), U2, U3, U4 (N·m)]`, allocated as the controller's output would be.
    ControlInput(Vector4<f64>),
    /// Speed commands (rad/s), one per rotor, held as the allocator's would be.
    RotorSpeeds(Vec<f64>),
}

/// Summary of a run: the numbers the paper reports, and how fast it ran. The final values
/// are the state's at the end and the flight's peaks are taken over every step, so
/// neither depends on the log rate; `peak_effort_use` is taken at the log samples, where
/// the joint torques are computed, and the servo's at its samples. Every field, with its
/// unit: `docs/summary.md`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Model kind (`coupled`, `decoupled`, `corrected`).
    pub model: String,
    /// UAV equations: `multibody` for the coupled model (UAV and arm one system), else
    /// the scenario's `simulation.uav_model` (`nonlinear`, `paper`).
    pub uav_model: String,
    /// Thrust allocator (`pseudo_inverse`, `qp`).
    pub allocator: String,
    /// How this run drove the arm: `servo` (the coupled model's PD servo), `prescribed`
    /// (on the trajectory: the decoupled models always replay it), or `none` (no arm).
    pub arm_drive: String,
    /// What the flight controller did about the arm (`none`, `position_hold`,
    /// `feed_forward`, `feed_forward_and_position_hold`).
    pub compensation: String,
    /// Simulated time (s).
    pub duration_s: f64,
    /// RK4 step (s).
    pub step_s: f64,
    /// Number of steps.
    pub steps: u64,
    /// Lateral (world y) displacement of the UAV at the end, from its start (m).
    pub final_lateral_m: f64,
    /// Largest |lateral displacement| (m).
    pub peak_lateral_m: f64,
    /// Horizontal distance from the start at the end (m).
    pub final_horizontal_m: f64,
    /// Displacement of the UAV at the end from its start, world axes (m): which way it
    /// drifted (x forward at heading 0).
    pub final_displacement_m: [f64; 3],
    /// Velocity of the UAV at the end, world axes (m/s): whether the final values are
    /// settled (`warnings` says when it is [`UNSETTLED_SPEED_M_S`] or more).
    #[serde(default)]
    pub final_velocity_m_s: [f64; 3],
    /// Largest |roll| (deg).
    pub peak_roll_deg: f64,
    /// Largest |pitch| (deg).
    pub peak_pitch_deg: f64,
    /// Largest tilt (deg): the angle between the body's z axis and the world's, roll and
    /// pitch together (`acos(cos roll · cos pitch)`). Absent in summaries stored before
    /// it (read as 0).
    #[serde(default)]
    pub peak_tilt_deg: f64,
    /// Largest |altitude − start altitude| (m).
    pub peak_altitude_error_m: f64,
    /// Largest rotor speed as a fraction of its limit.
    pub peak_rotor_use: f64,
    /// Time with the allocation not solved within the rotor limits (s): saturated, or a
    /// QP that fell back to the pseudo-inverse.
    pub saturation_s: f64,
    /// Time with the arm's servo at a joint's effort limit (s; 0 unless `arm_drive` is
    /// `servo`): its torque was clamped, so the arm lagged its trajectory.
    pub servo_saturation_s: f64,
    /// Largest gap between the trajectory and a revolute joint, at the servo's samples
    /// (deg; 0 unless `arm_drive` is `servo`).
    pub peak_servo_error_deg: f64,
    /// The same for a prismatic joint (m; 0 without one).
    #[serde(default)]
    pub peak_servo_error_m: f64,
    /// Time with a servo arm's joint held by its stop at a URDF position limit (s; 0
    /// unless `arm_drive` is `servo`), over every step: the servo could not keep the arm
    /// within its limits.
    #[serde(default)]
    pub stop_held_s: f64,
    /// Largest joint torque (or force) the arm needed, as a fraction of that joint's
    /// URDF effort limit, at the log samples (where the torques are computed); over 1,
    /// the motion asks more than the joint has (a prescribed arm follows its trajectory
    /// regardless: see `warnings`). 0 without an arm or limits.
    pub peak_effort_use: f64,
    /// What the run did that a user should know and no error stopped: a joint needing
    /// more than its effort limit, the altitude loop or the arm's servo at their limits
    /// for half a second or more, a QP allocator that failed, a joint past its position
    /// limits, a grasp or rotor failure at or after the end, a trajectory longer than the
    /// run. Empty when none.
    pub warnings: Vec<String>,
    /// Wall-clock time spent in [`Simulation::run`] and [`Simulation::step_n`] (s); not
    /// deterministic, excluded from logs.
    pub wall_s: f64,
    /// Simulated seconds per wall second (infinite while `wall_s` is 0).
    pub realtime_factor: f64,
    /// The scenario's scheduled events (rotor failure, payload grasp and release), in
    /// time order, and whether the run reached each.
    pub events: Vec<RunEvent>,
    /// When and why the run diverged; absent (`None`) for a run that did not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged: Option<Divergence>,
}

/// Where a run stopped diverging ([`SimError::Diverged`]), as its summary keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Divergence {
    /// Simulated time of the divergence (s).
    pub time_s: f64,
    /// What diverged, for people.
    pub reason: String,
}

/// A scheduled event of a scenario, as a run saw it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEvent {
    /// The scenario field that schedules it (`rotor_failure.at_s`, `payload.attach_at_s`,
    /// `payload.release_at_s`).
    pub field: String,
    /// What happens (`rotor 2 fails`, `payload (0.5 kg) grasped`, `payload released`).
    pub what: String,
    /// When it happens: the start of the step nearest the scheduled time (s).
    pub time_s: f64,
    /// Whether the run got there (an event at or after the end of the run never does).
    pub happened: bool,
}

/// What a run will do, known before it runs ([`Simulation::plan`]): the summary's
/// choices and length, the rates, the scheduled events and the warnings of the
/// settings and the schedule.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunPlan {
    /// Scenario name.
    pub scenario: String,
    /// Model kind, as [`RunSummary::model`].
    pub model: String,
    /// UAV equations, as [`RunSummary::uav_model`].
    pub uav_model: String,
    /// Thrust allocator, as [`RunSummary::allocator`].
    pub allocator: String,
    /// Arm drive, as [`RunSummary::arm_drive`].
    pub arm_drive: String,
    /// Compensation, as [`RunSummary::compensation`].
    pub compensation: String,
    /// Simulated time the run is to reach (s): its steps times the step.
    pub duration_s: f64,
    /// RK4 step (s).
    pub step_s: f64,
    /// Number of steps.
    pub steps: u64,
    /// Flight controller rate (Hz).
    pub control_rate_hz: f64,
    /// Log rate (Hz).
    pub log_rate_hz: f64,
    /// Samples the whole run's log holds (the initial state, one a period, the final).
    pub log_samples: u64,
    /// The wind (`wind.velocity_m_s`, world axes, m/s); zero without one.
    pub wind_m_s: [f64; 3],
    /// The scheduled events, in time order.
    pub events: Vec<RunEvent>,
    /// The warnings known before the run (settings, schedule); a run's summary adds
    /// those of what happened.
    pub warnings: Vec<String>,
}

/// Extremes over every step of a run (not only the logged ones), for [`RunSummary`].
#[derive(Clone, Copy, Debug, Default)]
struct Peaks {
    lateral_m: f64,
    roll_rad: f64,
    pitch_rad: f64,
    /// `sin²(tilt / 2)`, which grows with the tilt and is cheap to take at every step.
    half_tilt_sin_sq: f64,
    altitude_error_m: f64,
    rotor_use: f64,
}

/// The joint that needed the most of its effort limit, at the log samples.
#[derive(Clone, Copy, Debug, Default)]
struct EffortWatch {
    /// `|τ| / effort limit` of that joint.
    peak_use: f64,
    /// Which joint (index among the arm's), its torque (N·m or N) and when (s).
    joint: usize,
    torque: f64,
    time_s: f64,
}

/// How the arm's servo kept up, at its samples (the controller's ticks).
#[derive(Clone, Copy, Debug, Default)]
struct ServoWatch {
    /// Samples at which some joint asked for more than its effort limit.
    saturated_ticks: u64,
    /// The first such sample's time (s) and joint.
    first_saturated: Option<(f64, usize)>,
    /// Largest |trajectory − joint position| at a sample, of a revolute joint (rad) and
    /// of a prismatic one (m).
    peak_error_rad: f64,
    peak_error_m: f64,
}

/// The farthest an arm joint went past its URDF position limits, at the log samples.
#[derive(Clone, Copy, Debug, Default)]
struct RangeWatch {
    /// How far past (rad or m), which joint, its position and when (s).
    excess: f64,
    joint: usize,
    position: f64,
    time_s: f64,
}

/// The fastest an arm joint went past its URDF velocity limit, at the log samples: only
/// a servo arm's can (a prescribed trajectory is checked against the limits when it is
/// built), under its servo or joint torque commands, as nothing in the simulation bounds
/// a joint's speed.
#[derive(Clone, Copy, Debug, Default)]
struct SpeedWatch {
    /// How far over its limit, as a share of the limit (0.2: 20 % over); which joint, its
    /// speed (rad/s or m/s), when (s), and whether the arm was under joint torque
    /// commands then (else under its servo).
    share: f64,
    joint: usize,
    speed: f64,
    time_s: f64,
    commanded: bool,
}

/// How far past its velocity limit a joint may go unremarked, as a share of the limit: a
/// servo tracking a trajectory that peaks at the limit overshoots it by its tracking error.
const SPEED_TOLERANCE: f64 = 0.01;

/// How long a servo arm's joints were held by their stops ([`JointStop`]), over the
/// steps: a joint counts as held where its stop pushes with more than
/// [`STOP_HOLD_SHARE`] of the joint's effort limit (a joint without one: where it is past
/// its limit by more than [`limit_tolerance`]), so that a trajectory ending on a limit,
/// which the servo overshoots by its tracking error, does not.
#[derive(Clone, Copy, Debug, Default)]
struct StopWatch {
    held_steps: u64,
    /// The first held step's time (s) and joint.
    first: Option<(f64, usize)>,
    /// The largest push of a stop (N·m or N), its joint and the limit it held.
    peak: (f64, usize, f64),
}

/// The share of a joint's effort limit above which its stop counts as holding it.
const STOP_HOLD_SHARE: f64 = 0.01;

/// The longest stretch of control samples over which the altitude loop's command sat at
/// one output limit: the UAV could not follow its altitude set-point there.
#[derive(Clone, Copy, Debug, Default)]
struct AltitudeWatch {
    /// The stretch going on: its steps (a control period per sample), start (s) and limit.
    current: Option<(u64, f64, Saturation)>,
    /// The longest that ended.
    longest_ended: Option<(u64, f64, Saturation)>,
}

impl AltitudeWatch {
    /// One control sample at time `t`, `control_every` steps long, clamped to `limit`.
    fn sample(&mut self, t: f64, control_every: u64, limit: Option<Saturation>) {
        match (self.current, limit) {
            (Some((steps, start, was)), Some(now)) if was == now => {
                self.current = Some((steps + control_every, start, was));
            }
            (_, now) => {
                self.longest_ended = self.longest();
                self.current = now.map(|now| (control_every, t, now));
            }
        }
    }

    /// The longest stretch so far, the one going on included.
    fn longest(&self) -> Option<(u64, f64, Saturation)> {
        match (self.longest_ended, self.current) {
            (Some(a), Some(b)) => Some(if b.0 > a.0 { b } else { a }),
            (a, b) => a.or(b),
        }
    }
}

/// Clamped commands (the altitude loop's for a stretch, the servo's in all) over at least
/// this long (s) are worth a warning: a brief clamp (a climb set-point step) is the limit
/// doing its job.
const SATURATION_WARNING_S: f64 = 0.5;

/// The ratio of the rotors' most thrust to the weight carried below which rotors at their
/// limits are put down to the thrust, not to the allocation or the gains (a quarter more
/// thrust than weight leaves little to tilt and climb with).
const THIN_THRUST_MARGIN: f64 = 1.25;

/// What to do about rotors at their speed limits, in the warnings that find them.
const ROTOR_SATURATION_REMEDY: &str = "allocator = \"qp\" gives thrust, roll and pitch \
    first (yaw last), or retune the attitude and yaw loops for this vehicle (the \
    controller's defaults are tuned for the S1000, and a loop that swings at the control \
    rate saturates the rotors: a control_rate_hz warning, if any, names the rate its \
    gains need)";

/// A simulation of one scenario with one model kind.
///
/// A clone is a branch: it continues from the same state, bit for bit as the original
/// would, and each goes on alone (an MPC rollout, a what-if from mid-run).
#[derive(Clone)]
pub struct Simulation {
    scenario: Scenario,
    kind: ModelKind,
    plant: Plant,
    space: Space,
    rk4: Rk4,
    state: State,
    controller: FlightController,
    allocator: AnyAllocator,
    setpoint: FlightSetpoint,
    trajectory: Option<JointTrajectory>,
    step_s: f64,
    step: u64,
    total_steps: u64,
    control_every: u64,
    log_every: u64,
    payload_steps: Option<(u64, u64)>,
    failure_step: Option<u64>,
    /// The scenario's `[[disturbance]]`s, in the file's order.
    disturbances: Vec<Disturbance>,
    /// The wrench set by [`Simulation::set_external_wrench`] (world axes), while set; the
    /// plant feels it plus the disturbances active at the step.
    set_wrench_W: Option<Force>,
    /// The allocator told of the rotor failure, which replaces `allocator` at it
    /// (`rotor_failure.allocator_informed`); built with the simulation, so that a failure
    /// the other rotors cannot fly is refused before the run.
    informed_allocator: Option<AnyAllocator>,
    /// The scenario's settings that look like a unit slip (`plausibility`) or that its
    /// other choices leave unused (`unused_settings`), warned of first.
    setting_warnings: Vec<String>,
    /// The first attitude or altitude loop that the motors' lag makes unstable
    /// (`plausibility::unstable_loops`), which the end-of-run warnings blame.
    unstable_loop: Option<&'static str>,
    /// The weight the rotors carry (N), in the model's gravity: UAV and arm, then with
    /// the payload.
    carried_n: [f64; 2],
    feed_forward: bool,
    /// What drives the rotors instead of the flight controller, while set.
    command: Option<ExternalCommand>,
    /// The joint torques (N·m or N) that drive a servo arm instead of its servo, while
    /// set ([`Simulation::set_joint_torque_command`]).
    joint_command: Option<Vec<f64>>,
    /// Every input given so far, in order (see [`Self::inputs`]).
    inputs: Vec<TimedInput>,
    u: Vector4<f64>,
    report: AllocationReport,
    speed_sq: Vec<f64>,
    speeds: Vec<f64>,
    joint_q: Vec<f64>,
    joint_v: Vec<f64>,
    joint_a: Vec<f64>,
    joint_torque: Vec<f64>,
    servo_gains: Vec<(f64, f64)>,
    /// Preallocated `(q, v, v̇)` of the servo's feed-forward; the base part of `v̇` stays 0.
    servo_reference: (Vec<f64>, Vec<f64>, Vec<f64>),
    saturated_steps: u64,
    /// When the allocation first left the controller's input short (s).
    first_saturated_s: Option<f64>,
    /// Control samples at which the QP allocator failed and the pseudo-inverse stood
    /// in, and the first one's time (s).
    fell_back: (u64, Option<f64>),
    altitude_watch: AltitudeWatch,
    servo_watch: ServoWatch,
    range_watch: RangeWatch,
    speed_watch: SpeedWatch,
    stop_watch: StopWatch,
    effort_watch: EffortWatch,
    /// The arm joints' effort limits (infinite for none), in log order, with their unit
    /// (N·m, or N for a prismatic joint).
    effort_limits: Vec<(f64, &'static str)>,
    /// The arm joints' position limits `(lower, upper)` and whether each is prismatic, in
    /// log order.
    position_limits: Vec<(f64, f64, bool)>,
    /// The arm joints' velocity limits (rad/s or m/s; infinite for none), in log order.
    speed_limits: Vec<f64>,
    peaks: Peaks,
    start_position: Vector3<f64>,
    log: SimLog,
    wall_s: f64,
    /// When and why a step diverged, once one has.
    diverged: Option<(f64, String)>,
    /// The steps whose events have been applied: those before this one. An event is
    /// applied when the run reaches its step (at the end of the step before, before that
    /// time is logged; at step 0, before the first sample).
    events_applied: u64,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scenario", &self.scenario.file.name)
            .field("model", &self.kind)
            .field("step", &self.step)
            .finish()
    }
}

/// `x` for a message: in exponent form when plain digits would run long (`1e308`
/// prints 309 of them).
pub(crate) fn number(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e9).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// How far `x` is past the limits `[lower, upper]` (negative within them).
fn past_limits(x: f64, lower: f64, upper: f64) -> f64 {
    (lower - x).max(x - upper)
}

/// How far past its position limits a joint may go unremarked: a thousandth of its range
/// (0.15 mm on a 0.15 m slider, 0.2° on a 200° joint), or of a unit (1 mm, 1 mrad) where a
/// side is unlimited. A trajectory may end on its limit, which a servo overshoots by its
/// tracking error, and RK4 by round-off.
fn limit_tolerance(lower: f64, upper: f64) -> f64 {
    let span = upper - lower;
    1e-3 * if span.is_finite() { span } else { 1.0 }
}

/// The wrench of a force and a torque, as `[x, y, z]` each.
fn wrench_of(force: [f64; 3], torque: [f64; 3]) -> Force {
    Force::new(Vector3::from(torque), Vector3::from(force))
}

/// A scenario's `[[disturbance]]` as the run applies it: over the steps `from..until`.
#[derive(Clone, Debug)]
struct Disturbance {
    from: u64,
    /// None: to the end of the run.
    until: Option<u64>,
    /// World axes; its peak, for a shape that varies.
    wrench_W: Force,
    shape: DisturbanceShape,
}

impl Disturbance {
    /// `d` on steps of `step_s`: its times rounded to the nearest step, as every event's.
    fn of(d: &super::scenario::DisturbanceSettings, step_s: f64) -> Self {
        Self {
            from: step_of(d.from_s, step_s),
            until: d.until_s.map(|t| step_of(t, step_s)),
            wrench_W: wrench_of(d.force_n, d.torque_n_m),
            shape: d.shape,
        }
    }

    /// Its wrench over `step`, where it acts: constant over the step, the shape's factor
    /// at the step's middle (a 1 − cos gust's samples then sum to half its span exactly).
    fn wrench_at(&self, step: u64) -> Option<Force> {
        if !self.acts_at(step) {
            return None;
        }
        match (self.shape, self.until) {
            (DisturbanceShape::OneMinusCosine, Some(until)) => {
                let phase = (step - self.from) as f64 + 0.5;
                let span = (until - self.from) as f64;
                let factor = 0.5 * (1.0 - (std::f64::consts::TAU * phase / span).cos());
                Some(self.wrench_W * factor)
            }
            _ => Some(self.wrench_W),
        }
    }

    fn acts_at(&self, step: u64) -> bool {
        step >= self.from && self.until.is_none_or(|until| step < until)
    }

    /// Whether it starts and ends on the same step (times closer than half a step).
    fn is_empty(&self) -> bool {
        self.until == Some(self.from)
    }
}

/// The largest magnitude of an external wrench's entry (N, N·m): a mega-newton on a
/// vehicle of kilograms is a slip, and the steps would overflow to NaN far from its cause.
const LARGEST_WRENCH_ENTRY: f64 = 1e6;

/// Whether `x` may be an external wrench's entry.
fn fits_a_wrench(x: f64) -> bool {
    x.is_finite() && x.abs() < LARGEST_WRENCH_ENTRY
}

/// The entries of an external wrench ([`Simulation::set_external_wrench`]), for messages.
const EXTERNAL_WRENCH_ENTRIES: [&str; 6] = [
    "force x (N)",
    "force y (N)",
    "force z (N)",
    "torque x (N·m)",
    "torque y (N·m)",
    "torque z (N·m)",
];

/// The error of a `rotor_failure.rotor` past the vehicle's rotors.
fn no_such_rotor(scenario: &Scenario, rotor: usize) -> SimError {
    let n = scenario.vehicle.rotor_count();
    let message = format!(
        "rotor_failure.rotor = {rotor}: the vehicle has {n} rotors (0..{})",
        n.saturating_sub(1)
    );
    invalid(scenario, message)
}

/// The allocator of `scenario` told that its rotor `failed` is gone: that rotor's speed
/// bound drops to (almost) zero. Refused, naming the failure, where the other rotors
/// cannot produce every control input (a quadrotor on three rotors).
fn allocator_without(scenario: &Scenario, failed: usize) -> Result<AnyAllocator, SimError> {
    let mut rotors = scenario.vehicle.rotors().to_vec();
    let Some(rotor) = rotors.get_mut(failed) else {
        // `Simulation::new` refuses such an index before it builds this allocator.
        return Err(no_such_rotor(scenario, failed));
    };
    rotor.speed_min_rad_s = 0.0;
    rotor.speed_max_rad_s = 1e-6;
    let name = scenario.vehicle.name();
    let degraded = Vehicle::new(name, scenario.vehicle.body_urdf_path(), rotors);
    let degraded = degraded.map_err(|e| {
        let others = scenario.vehicle.rotor_count() - 1;
        invalid(
            scenario,
            format!(
                "rotor_failure (rotor {failed}, allocator_informed = true): the other \
                 {others} rotors of '{name}' cannot give every control input, so no \
                 allocator told of the failure can fly it ({e}); set \
                 rotor_failure.allocator_informed = false to fly it with the allocator \
                 not told"
            ),
        )
    })?;
    AnyAllocator::new(degraded.allocation().clone(), &scenario.file.allocator)
        .map_err(|e| invalid(scenario, e.to_string()))
}

fn invalid(scenario: &Scenario, message: impl Into<String>) -> SimError {
    SimError::Invalid {
        source_name: scenario.source_name.clone(),
        message: message.into(),
    }
}

/// RK4 on a first-order lag `ẋ = −x/τ` is stable for `step/τ` up to 2.785, where the
/// modulus of its amplification `1 + z + z²/2 + z³/6 + z⁴/24` (`z = −step/τ`) reaches 1:
/// a motor faster than that would make the run diverge a few steps in, so it is refused
/// up front.
const RK4_LAG_STEP_LIMIT: f64 = 2.78;

fn check_motor_lags(sc: &Scenario, step_s: f64) -> Result<(), SimError> {
    for (i, rotor) in sc.vehicle.rotors().iter().enumerate() {
        let tau = rotor.time_constant_s;
        if rotor.has_motor_lag() && step_s > RK4_LAG_STEP_LIMIT * tau {
            return Err(invalid(
                sc,
                format!(
                    "vehicle '{}': rotor {i}'s time_constant_s = {} s (its [[rotors]] entry's \
                     or rotor_defaults') is too fast for simulation.step_s = {} s: RK4 is \
                     unstable on a lag shorter than step / {RK4_LAG_STEP_LIMIT}; use a step \
                     of at most {:.3e} s, or time_constant_s = 0 for a motor without lag",
                    sc.vehicle_path(),
                    number(tau),
                    number(step_s),
                    RK4_LAG_STEP_LIMIT * tau
                ),
            ));
        }
    }
    Ok(())
}

/// The vehicle's drag slow enough for RK4 at `step_s` on an airframe of `mass_kg`: the
/// airspeed decays at the rate `(k + 2 c |u|) / m` (`|u|` the wind's speed, where the UAV
/// starts at rest), which, as a motor lag's `1 / τ`, RK4 follows only while
/// `step × rate ≤ 2.78`. A faster one diverged a few steps in with a message about
/// the excursion, not the drag.
fn check_drag(sc: &Scenario, step_s: f64, mass_kg: f64) -> Result<(), SimError> {
    let drag = sc.vehicle.drag();
    let wind = Vector3::from(sc.file.wind_m_s()).norm();
    for i in 0..3 {
        let (k, c) = (drag.linear_n_s_m[i], drag.quadratic_n_s2_m2[i]);
        let rate = (k + 2.0 * c * wind) / mass_kg;
        if step_s * rate > RK4_LAG_STEP_LIMIT {
            return Err(invalid(
                sc,
                format!(
                    "vehicle '{}': drag.linear_n_s_m[{i}] = {} and drag.quadratic_n_s2_m2[{i}] \
                     = {} in a {} m/s wind slow the {} kg airframe at {} /s, too fast for \
                     simulation.step_s = {} s: RK4 is unstable past step × rate = \
                     {RK4_LAG_STEP_LIMIT}; use a step of at most {:.3e} s",
                    sc.vehicle_path(),
                    number(k),
                    number(c),
                    number(wind),
                    number(mass_kg),
                    number(seven_digits(rate)),
                    number(step_s),
                    RK4_LAG_STEP_LIMIT / rate
                ),
            ));
        }
    }
    Ok(())
}

/// The rate of a sample every `k` steps of `step_s`, to seven digits, and its steps
/// (`40 Hz (25 steps)`): typed back, it passes [`steps_per`] (to 1 ppm).
pub(super) fn rate_of_steps(k: f64, step_s: f64) -> String {
    let steps = if k == 1.0 {
        "1 step".to_string()
    } else {
        format!("{k} steps")
    };
    format!("{} Hz ({steps})", number(seven_digits(1.0 / (k * step_s))))
}

/// Steps per sample of the rate `rate_hz` given by `field`: its period must be a whole
/// number of steps of `step_s`.
fn steps_per(scenario: &Scenario, field: &str, rate_hz: f64, step_s: f64) -> Result<u64, SimError> {
    let period_s = 1.0 / rate_hz;
    let n = (period_s / step_s).round();
    let rate = |k: f64| rate_of_steps(k, step_s);
    if period_s < step_s * (1.0 - 1e-6) {
        return Err(invalid(
            scenario,
            format!(
                "{field} = {}: samples more often than the simulation steps; at most \
                 {} with simulation.step_s = {} s",
                number(rate_hz),
                rate(1.0),
                number(step_s)
            ),
        ));
    }
    // To 1 ppm, as the duration: a rate typed to seven digits (333.3333 Hz for 3 ms).
    if !(n >= 1.0 && ((n * step_s - period_s).abs() <= 1e-6 * period_s)) {
        // The rates of the whole numbers of steps on either side of the period.
        let steps = (period_s / step_s).floor().max(1.0);
        return Err(invalid(
            scenario,
            format!(
                "{field} = {}: its period {} s is not a whole number of steps of {} s \
                 (simulation.step_s); the nearest rates are {} and {}",
                number(rate_hz),
                number(period_s),
                number(step_s),
                rate(steps + 1.0),
                rate(steps)
            ),
        ));
    }
    Ok(n as u64)
}

/// `x` (> 0) rounded to seven significant digits.
fn seven_digits(x: f64) -> f64 {
    let scale = 10f64.powi(6 - x.log10().floor() as i32);
    (x * scale).round() / scale
}

/// What the positivity checks leave: the duration is a whole number of steps (at least
/// one, as the control and log periods are), the events happen at finite times and in
/// order, and the divergence limits are positive (infinite turns a check off; NaN would
/// have turned it off unsaid).
fn check_times_and_limits(sc: &Scenario, step_s: f64) -> Result<(), SimError> {
    let file = &sc.file;
    let duration_s = file.simulation.duration_s;
    let n = (duration_s / step_s).round();
    // To 1 ppm: a float32 duration (0.1 as 0.10000000149) counts as the whole number of
    // steps it rounds to.
    if !(n >= 1.0 && (n * step_s - duration_s).abs() <= 1e-6 * duration_s) {
        return Err(invalid(
            sc,
            format!(
                "simulation.duration_s = {}: not a whole number of steps of {} s \
                 (simulation.step_s); the nearest is {} s",
                number(duration_s),
                number(step_s),
                number(n.max(1.0) * step_s)
            ),
        ));
    }
    let time = |field: &str, t: f64| check_time(sc, field, t);
    if let Some(f) = &file.rotor_failure {
        time("rotor_failure.at_s", f.at_s)?;
    }
    if let Some(p) = &file.payload {
        time("payload.attach_at_s", p.attach_at_s)?;
        if let Some(release) = p.release_at_s {
            time("payload.release_at_s", release)?;
            if release <= p.attach_at_s {
                return Err(invalid(
                    sc,
                    format!(
                        "payload.release_at_s = {}: not after the grasp \
                         (payload.attach_at_s = {} s)",
                        number(release),
                        number(p.attach_at_s)
                    ),
                ));
            }
        }
    }
    check_disturbances(sc, step_s)?;
    check_wind(sc)?;
    let limit = |field: &str, x: f64| match x > 0.0 {
        true => Ok(()),
        false => Err(invalid(
            sc,
            format!(
                "{field} = {}: must be > 0 (inf turns the check off)",
                number(x)
            ),
        )),
    };
    limit("limits.max_tilt_deg", file.limits.max_tilt_deg)?;
    limit("limits.max_excursion_m", file.limits.max_excursion_m)
}

/// `t` (the scenario's `field`) is a finite time ≥ 0.
fn check_time(sc: &Scenario, field: &str, t: f64) -> Result<(), SimError> {
    match t.is_finite() && t >= 0.0 {
        true => Ok(()),
        false => Err(invalid(
            sc,
            format!("{field} = {}: must be a finite time ≥ 0 s", number(t)),
        )),
    }
}

/// The fastest wind a scenario takes (m/s): far past any a multirotor flies in (a
/// tornado's is about 100), so that a larger one is a slip, not a weather.
const FASTEST_WIND_M_S: f64 = 1000.0;

/// The wind's entries finite and within [`FASTEST_WIND_M_S`].
fn check_wind(sc: &Scenario) -> Result<(), SimError> {
    let Some(wind) = &sc.file.wind else {
        return Ok(());
    };
    let mut entries = wind.velocity_m_s.iter().enumerate();
    match entries.find(|(_, w)| !w.is_finite() || w.abs() > FASTEST_WIND_M_S) {
        Some((k, w)) => Err(invalid(
            sc,
            format!(
                "wind.velocity_m_s[{k}] = {} m/s: must be finite and at most {} m/s in \
                 magnitude",
                number(*w),
                number(FASTEST_WIND_M_S)
            ),
        )),
        None => Ok(()),
    }
}

/// The scenario's drag on the airframe: the vehicle's `[drag]` in the scenario's wind
/// (still air without one); `None` for a vehicle without drag.
fn drag_of(sc: &Scenario) -> Option<super::drag::Drag> {
    let wind = sc.file.wind_m_s();
    super::drag::Drag::of(sc.vehicle.drag(), Vector3::from(wind))
}

/// Each `[[disturbance]]` starts at a time ≥ 0, ends after it (if it ends), has finite
/// entries of a plausible size, and a gust's span is at least two steps of `step_s`.
fn check_disturbances(sc: &Scenario, step_s: f64) -> Result<(), SimError> {
    for (i, d) in sc.file.disturbance.iter().enumerate() {
        check_time(sc, &format!("disturbance[{i}].from_s"), d.from_s)?;
        check_gust(sc, i, d, step_s)?;
        if let Some(until) = d.until_s {
            check_time(sc, &format!("disturbance[{i}].until_s"), until)?;
            if until <= d.from_s {
                let (until, from) = (number(until), number(d.from_s));
                return Err(invalid(
                    sc,
                    format!(
                        "disturbance[{i}].until_s = {until} s: not after its start \
                         (disturbance[{i}].from_s = {from} s)"
                    ),
                ));
            }
        }
        for (name, values) in [("force_n", d.force_n), ("torque_n_m", d.torque_n_m)] {
            if let Some((k, x)) = values.iter().enumerate().find(|(_, x)| !fits_a_wrench(**x)) {
                let message = format!(
                    "disturbance[{i}].{name}[{k}] = {}: must be finite and under 1e6 in \
                     magnitude",
                    number(*x)
                );
                return Err(invalid(sc, message));
            }
        }
    }
    Ok(())
}

/// A 1 − cos gust has an end, and two steps or more to rise and fall in (over one step
/// it would be the whole wrench: the constant's impulse, not half of it).
fn check_gust(
    sc: &Scenario,
    i: usize,
    d: &super::scenario::DisturbanceSettings,
    step_s: f64,
) -> Result<(), SimError> {
    if d.shape != DisturbanceShape::OneMinusCosine {
        return Ok(());
    }
    let Some(until) = d.until_s else {
        return Err(invalid(
            sc,
            format!(
                "disturbance[{i}].shape = \"one_minus_cosine\" needs until_s: the gust rises \
                 and falls back between from_s and until_s"
            ),
        ));
    };
    let steps = step_of(until, step_s).saturating_sub(step_of(d.from_s, step_s));
    if steps >= 2 || until <= d.from_s {
        return Ok(()); // an end before the start is refused by its own message
    }
    Err(invalid(
        sc,
        format!(
            "disturbance[{i}] (shape = \"one_minus_cosine\", from_s = {} s, until_s = {} s) \
             spans {steps} step(s) of {} s (simulation.step_s): a gust needs 2 or more to \
             rise and fall in",
            number(d.from_s),
            number(until),
            number(step_s)
        ),
    ))
}

/// Arm settings on a scenario without an arm, which were accepted and did nothing.
fn check_no_arm_settings(sc: &Scenario) -> Result<(), SimError> {
    let initial = &sc.file.initial;
    let given = |v: &Option<Vec<f64>>| v.as_ref().is_some_and(|d| !d.is_empty());
    let servo = changed_fields("servo", &sc.file.servo, &Default::default(), &[]);
    let [x, y, z] = sc.file.mount_xyz_m.map(number);
    let settings = if given(&initial.joint_positions_deg) {
        "initial.joint_positions_deg is".to_string()
    } else if given(&initial.joint_positions) {
        "initial.joint_positions is".to_string()
    } else if !sc.file.trajectory.segments.is_empty() {
        "trajectory.segments is".to_string()
    } else if sc.file.simulation.arm_drive == ArmDriveKind::Servo {
        "simulation.arm_drive = \"servo\" is".to_string()
    } else if sc.file.arm_mass_scale != 1.0 {
        "arm_mass_scale is".to_string()
    } else if sc.file.mount_xyz_m != default_mount() {
        format!("mount_xyz_m = [{x}, {y}, {z}] is")
    } else if !servo.is_empty() {
        listed(&servo)
    } else {
        return Ok(());
    };
    Err(invalid(
        sc,
        format!("{settings} set, but the scenario has no arm (set `arm` to a URDF)"),
    ))
}

/// `a is` or `a, b are`.
fn listed(settings: &[String]) -> String {
    let verb = if settings.len() == 1 { "is" } else { "are" };
    format!("{} {verb}", settings.join(", "))
}

/// Settings a scenario gives that its other choices leave unused, so that a sweep over
/// one would run the same each time: a warning for each group, naming the fields and the
/// choice that leaves them unused. (A scenario without an arm refuses its arm's
/// settings instead: `check_no_arm_settings`.)
fn unused_settings(sc: &Scenario) -> Vec<String> {
    let (file, mut warnings) = (&sc.file, Vec::new());
    let s = &file.simulation;
    let mut servo = changed_fields("servo", &file.servo, &Default::default(), &[]);
    let servo_drive = s.arm_drive == ArmDriveKind::Servo;
    if sc.arm_urdf.is_some() && s.model != ModelKind::Coupled && servo_drive {
        // A file's choice (an override to it is refused): the decoupled models replay
        // the prescribed motion.
        servo.insert(0, "simulation.arm_drive = \"servo\"".into());
        warnings.push(format!(
            "{} set, but the {} model replays the arm's prescribed motion and no servo \
             drives it: unused (simulation.model = \"coupled\" drives the arm through the \
             servo)",
            listed(&servo),
            s.model.name()
        ));
    } else if sc.arm_urdf.is_some() && !servo_drive && !servo.is_empty() {
        warnings.push(format!(
            "{} set, but the arm is prescribed (simulation.arm_drive = \"prescribed\") and \
             no servo drives it: unused (arm_drive = \"servo\" drives the arm through the \
             servo settings)",
            listed(&servo)
        ));
    }
    let (c, defaults) = (&file.controller, FlightControllerConfig::default());
    if !(c.position_loop || s.compensation.position_hold()) {
        // Not the sample period: the simulation's control period sets every loop's.
        let period = ["sample_period_s"];
        let gains = [
            ("controller.position_x", &c.position_x, &defaults.position_x),
            ("controller.position_y", &c.position_y, &defaults.position_y),
        ]
        .map(|(table, given, default)| changed_fields(table, given, default, &period))
        .concat();
        if !gains.is_empty() {
            warnings.push(format!(
                "{} set, but the position loop is open (controller.position_loop = false, \
                 simulation.compensation = \"{}\"): its gains do nothing \
                 (controller.position_loop = true closes it)",
                listed(&gains),
                s.compensation.name()
            ));
        }
    }
    if file.wind_m_s() != [0.0; 3] && sc.vehicle.drag().is_none() {
        warnings.push(format!(
            "wind.velocity_m_s set, but vehicle '{}' has no drag (its file's [drag] is zero): \
             the wind does nothing (vehicle_overrides.drag.linear_n_s_m = [0.3, 0.3, 0.5] \
             gives the airframe some)",
            sc.vehicle.name()
        ));
    }
    warnings
}

/// The arm's start in the joints' units (rad, or m), from `initial.joint_positions_deg` or
/// `initial.joint_positions` (zeros when neither is given): one value per joint of
/// `names`, each finite.
fn initial_arm_positions(sc: &Scenario, names: &[String]) -> Result<Vec<f64>, SimError> {
    let initial = &sc.file.initial;
    let (field, given, start) = match (&initial.joint_positions_deg, &initial.joint_positions) {
        (Some(_), Some(_)) => {
            let both = "initial.joint_positions_deg and initial.joint_positions are both set: \
                        give one";
            return Err(invalid(sc, both));
        }
        (Some(deg), None) => (
            "initial.joint_positions_deg",
            Some(deg),
            deg.iter().map(|d| d.to_radians()).collect(),
        ),
        (None, Some(si)) => ("initial.joint_positions", Some(si), si.clone()),
        (None, None) => ("initial.joint_positions", None, vec![0.0; names.len()]),
    };
    if start.len() != names.len() {
        return Err(invalid(
            sc,
            format!(
                "{field} has {} value{} but the arm has {} joint{} ({})",
                start.len(),
                if start.len() == 1 { "" } else { "s" },
                names.len(),
                if names.len() == 1 { "" } else { "s" },
                names.join(", ")
            ),
        ));
    }
    if let Some(k) = start.iter().position(|x| !x.is_finite()) {
        let value = given.map_or(0.0, |d| d[k]);
        return Err(invalid(
            sc,
            format!(
                "{field}[{k}] = {} (joint '{}'): must be finite",
                number(value),
                names[k]
            ),
        ));
    }
    Ok(start)
}

/// Degrees (`initial.joint_positions_deg`, a segment's `to_deg`) are angles: an arm with
/// a prismatic joint takes its positions in the joints' own units (`initial.joint_positions`,
/// `to_rad`: rad, or m for the prismatic joint). Degrees were turned into metres ×π/180.
fn check_degrees_only_for_revolute(sc: &Scenario, model: &Model) -> Result<(), SimError> {
    let Some(slider) = model
        .joints
        .iter()
        .skip(1)
        .find(|j| matches!(j.kind, JointKind::Prismatic { .. }))
    else {
        return Ok(());
    };
    let segments = &sc.file.trajectory.segments;
    let field = if sc.file.initial.joint_positions_deg.is_some() {
        Some("initial.joint_positions_deg".to_string())
    } else {
        let k = segments.iter().position(|seg| seg.to_deg.is_some());
        k.map(|k| format!("trajectory.segments[{k}].to_deg"))
    };
    match field {
        None => Ok(()),
        Some(field) => Err(invalid(
            sc,
            format!(
                "{field}: joint '{}' is prismatic, and degrees do not apply to it; give the \
                 arm's positions in its joints' units (rad, or m for a prismatic joint) with \
                 initial.joint_positions and to_rad",
                slider.name
            ),
        )),
    }
}

/// A joint's effort limit and its unit.
fn effort_limit(joint: &crate::model::Joint) -> (f64, &'static str) {
    let unit = match joint.kind {
        JointKind::Prismatic { .. } => "N",
        _ => "N·m",
    };
    (joint.limits.effort, unit)
}

fn step_of(time_s: f64, step_s: f64) -> u64 {
    (time_s / step_s).round().max(0.0) as u64
}

impl Simulation {
    /// Builds the simulation of `scenario` and puts it in its trimmed initial state.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let sc = scenario.clone();
        let file = &sc.file;
        let s = &file.simulation;
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(
                    &sc,
                    format!("{field} = {}: must be positive and finite", number(v)),
                ))
            }
        };
        positive("simulation.step_s", s.step_s)?;
        positive("simulation.duration_s", s.duration_s)?;
        positive("simulation.control_rate_hz", s.control_rate_hz)?;
        positive("simulation.log_rate_hz", s.log_rate_hz)?;
        let step_s = s.step_s;
        let control_every =
            steps_per(&sc, "simulation.control_rate_hz", s.control_rate_hz, step_s)?;
        let log_every = steps_per(&sc, "simulation.log_rate_hz", s.log_rate_hz, step_s)?;
        check_motor_lags(&sc, step_s)?;
        // Step counts stay exact in f64 and far from u64 overflow in every count below.
        const MAX_STEPS: f64 = (1u64 << 52) as f64;
        if s.duration_s / step_s > MAX_STEPS {
            return Err(invalid(
                &sc,
                // Not the step count itself: it is infinite for a duration near f64's
                // largest.
                format!(
                    "simulation.duration_s = {} s is more than the {MAX_STEPS:e} steps of {} s \
                     a run can count (at most {:e} s)",
                    number(s.duration_s),
                    number(step_s),
                    MAX_STEPS * step_s
                ),
            ));
        }
        check_times_and_limits(&sc, step_s)?;
        let total_steps = step_of(s.duration_s, step_s);
        let payload_kg = file.payload.as_ref().map_or(0.0, |p| p.mass_kg);
        if !(0.0..1e6).contains(&payload_kg) {
            return Err(invalid(
                &sc,
                format!(
                    "payload.mass_kg = {}: {}",
                    number(payload_kg),
                    super::assembly::PAYLOAD_RANGE
                ),
            ));
        }
        check_initial_state(&sc)?;
        let models = [coupled_model(&sc, 0.0)?, coupled_model(&sc, payload_kg)?];
        check_drag(&sc, step_s, models[0].bodies[0].inertia.mass)?;
        let trajectory = Self::trajectory(&sc, &models[0])?;
        let weight = (models[1].total_mass()) * -models[0].gravity.z;
        if !weight.is_finite() {
            let heaviest = models[1]
                .bodies()
                .iter()
                .max_by(|a, b| a.inertia.mass.total_cmp(&b.inertia.mass));
            return Err(invalid(
                &sc,
                format!(
                    "the model's total mass {} kg has no finite weight (heaviest body '{}')",
                    number(models[1].total_mass()),
                    heaviest.map_or("", |b| b.name.as_str())
                ),
            ));
        }
        sc.vehicle.check_can_lift(weight).map_err(|e| {
            // What to lighten, part by part: the payload, when there is one, is the usual
            // culprit, and an arm in grams the other.
            let mut of = format!("UAV {:.3} kg", sc.body_urdf.total_mass());
            if let Some(arm) = &sc.arm_urdf {
                of += &format!(", arm {:.3} kg", arm.total_mass());
            }
            if let Some(p) = file.payload.as_ref().filter(|p| p.mass_kg > 0.0) {
                of += &format!(", payload.mass_kg = {}", number(p.mass_kg));
            }
            let mass = models[1].total_mass();
            invalid(&sc, format!("{e} ({mass:.3} kg: {of})"))
        })?;
        let mut controller_config = file.controller.clone();
        let period = control_every as f64 * step_s;
        for (name, pid) in [
            ("altitude", &mut controller_config.altitude),
            ("roll", &mut controller_config.roll),
            ("pitch", &mut controller_config.pitch),
            ("yaw", &mut controller_config.yaw),
            ("position_x", &mut controller_config.position_x),
            ("position_y", &mut controller_config.position_y),
        ] {
            // The loops run at the control rate; a period set here would be overwritten.
            // Equal to rounding, as the rates are: 1/111 Hz and 9 steps of 1 ms differ
            // in the last bit.
            let T = pid.sample_period_s.unwrap_or(period);
            let the_control_period = (T - period).abs() <= 1e-9 * period; // false for NaN
            if !the_control_period {
                return Err(invalid(
                    &sc,
                    format!(
                        "controller.{name}.sample_period_s = {}: the loops run at \
                         simulation.control_rate_hz ({} Hz, {} s): set that instead",
                        number(T),
                        number(s.control_rate_hz),
                        number(period)
                    ),
                ));
            }
            pid.sample_period_s = Some(period);
        }
        controller_config.position_loop |= s.compensation.position_hold();
        let feed_forward = s.compensation.feed_forward();
        let uav_mass = models[0].bodies[0].inertia.mass;
        // The feed-forward carries the arm's weight (every model's arm wrench is its
        // mount's, weight included), so the altitude loop's trim is the UAV's alone.
        let controller_mass = if feed_forward {
            uav_mass
        } else {
            models[0].total_mass()
        };
        let control_error = |e: ControlError| invalid(&sc, format!("controller.{e}"));
        let controller =
            FlightController::new(controller_config, controller_mass).map_err(control_error)?;
        let allocator = AnyAllocator::new(sc.vehicle.allocation().clone(), &file.allocator)
            .map_err(|e| invalid(&sc, e.to_string()))?;
        if let Some(f) = file
            .rotor_failure
            .as_ref()
            .filter(|f| f.rotor >= sc.vehicle.rotor_count())
        {
            return Err(no_such_rotor(&sc, f.rotor));
        }
        // Only for a failure within the run (one at or after its end is a warning).
        let informed_allocator = (file.rotor_failure.as_ref())
            .filter(|f| f.allocator_informed && step_of(f.at_s, step_s) < total_steps)
            .map(|f| allocator_without(&sc, f.rotor))
            .transpose()?;
        let n_rotors = sc.vehicle.rotor_count();
        let rotors = RotorBank::new(sc.vehicle.clone(), &vec![0.0; n_rotors]);
        let start_position = Vector3::from(file.initial.position_m);
        let arm_start: Vec<f64> = trajectory.as_ref().map_or(vec![], |t| {
            let mut q = vec![0.0; t.joint_count()];
            let (mut v, mut a) = (q.clone(), q.clone());
            t.sample(0.0, &mut q, &mut v, &mut a);
            q
        });
        let (plant, space, mut state) = Self::plant(
            &sc,
            &models,
            trajectory.clone(),
            rotors,
            &arm_start,
            start_position,
            step_s,
            total_steps,
        )?;
        set_initial_motion(&file.initial, &space, &mut state);
        let nj = arm_start.len();
        let payload_steps = file.payload.as_ref().filter(|p| p.mass_kg > 0.0).map(|p| {
            (
                step_of(p.attach_at_s, step_s),
                p.release_at_s.map_or(u64::MAX, |r| step_of(r, step_s)),
            )
        });
        let joint_names = models[0]
            .joints
            .iter()
            .skip(1)
            .map(|j| j.name.clone())
            .collect();
        let capacity = (total_steps / log_every + 2) as usize;
        let step_ns = (step_s * 1e9).round() as u64;
        let log_bytes = SimLog::bytes_per_sample(nj, n_rotors);
        let log =
            SimLog::with_capacity(joint_names, n_rotors, step_ns, capacity).map_err(|_| {
                let remedy = "lower simulation.log_rate_hz";
                too_long(&sc, "its log", capacity, log_bytes, remedy)
            })?;
        let nx = state.x.len();
        let rk4 = Rk4::new(&space, nx);
        let (unstable_warnings, unstable_loop) =
            super::plausibility::unstable_loops(&sc, &models[0], control_every, step_s);
        let mut sim = Simulation {
            kind: s.model,
            plant,
            space,
            rk4,
            state,
            controller,
            allocator,
            setpoint: FlightSetpoint {
                position_m: start_position,
                roll_rad: 0.0,
                pitch_rad: 0.0,
                yaw_rad: file.initial.attitude_deg.map_or(0.0, |a| a[2].to_radians()),
            },
            trajectory,
            step_s,
            step: 0,
            total_steps,
            control_every,
            log_every,
            payload_steps,
            failure_step: file.rotor_failure.as_ref().map(|f| step_of(f.at_s, step_s)),
            disturbances: (file.disturbance.iter())
                .map(|d| Disturbance::of(d, step_s))
                .collect(),
            set_wrench_W: None,
            informed_allocator,
            setting_warnings: [
                super::plausibility::unit_slips(&sc, &models[0]),
                unused_settings(&sc),
                super::plausibility::slow_control(&sc, &models[0], control_every, step_s)
                    .into_iter()
                    .collect(),
                unstable_warnings,
            ]
            .concat(),
            unstable_loop,
            carried_n: models.each_ref().map(|m| m.total_mass() * -m.gravity.z),
            feed_forward,
            command: None,
            joint_command: None,
            inputs: Vec::new(),
            u: Vector4::zeros(),
            report: AllocationReport {
                status: AllocationStatus::Solved,
                produced: Vector4::zeros(),
                deficit: Vector4::zeros(),
                saturated_rotors: 0,
            },
            speed_sq: vec![0.0; n_rotors],
            speeds: vec![0.0; n_rotors],
            joint_q: vec![0.0; nj],
            joint_v: vec![0.0; nj],
            joint_a: vec![0.0; nj],
            joint_torque: vec![0.0; nj],
            servo_reference: (
                vec![0.0; models[0].nq],
                vec![0.0; models[0].nv],
                vec![0.0; models[0].nv],
            ),
            servo_gains: servo_gains(&sc, &models[0], &arm_start)?,
            saturated_steps: 0,
            first_saturated_s: None,
            fell_back: (0, None),
            altitude_watch: AltitudeWatch::default(),
            servo_watch: ServoWatch::default(),
            range_watch: RangeWatch::default(),
            speed_watch: SpeedWatch::default(),
            stop_watch: StopWatch::default(),
            effort_watch: EffortWatch::default(),
            effort_limits: models[0].joints[1..].iter().map(effort_limit).collect(),
            position_limits: (models[0].joints[1..].iter())
                .map(|j| {
                    let linear = matches!(j.kind, JointKind::Prismatic { .. });
                    (j.limits.lower, j.limits.upper, linear)
                })
                .collect(),
            speed_limits: (models[0].joints[1..].iter())
                .map(|j| j.limits.velocity)
                .collect(),
            peaks: Peaks::default(),
            start_position,
            log,
            wall_s: 0.0,
            diverged: None,
            events_applied: 0,
            scenario: sc,
        };
        sim.trim(Self::static_wrench_needed(
            &models[0],
            &arm_start,
            &start_position,
        ))?;
        sim.events()?;
        sim.record()?;
        let (position, roll, pitch) = sim.position_roll_pitch();
        sim.check_divergence(&position, roll, pitch)
            .map_err(|e| match e {
                SimError::Diverged { reason, .. } => {
                    // Only a given attitude can start past the limits (the excursion is
                    // measured from the start).
                    let given = (sim.scenario.file.initial.attitude_deg)
                        .map(|a| format!("initial.attitude_deg = {a:?}: "))
                        .unwrap_or_default();
                    let message = format!("{given}the UAV starts past the limits: {reason}");
                    invalid(&sim.scenario, message)
                }
                e => e,
            })?;
        sim.track_peaks(&position, roll, pitch);
        Ok(sim)
    }

    fn trajectory(sc: &Scenario, model: &Model) -> Result<Option<JointTrajectory>, SimError> {
        if sc.arm_urdf.is_none() {
            return check_no_arm_settings(sc).map(|()| None);
        }
        let names: Vec<String> = model
            .joints
            .iter()
            .skip(1)
            .map(|j| j.name.clone())
            .collect();
        check_degrees_only_for_revolute(sc, model)?;
        let start = initial_arm_positions(sc, &names)?;
        let traj_error = |e: TrajectoryError| invalid(sc, format!("trajectory: {e}"));
        let linear = (model.joints.iter().skip(1))
            .map(|j| matches!(j.kind, JointKind::Prismatic { .. }))
            .collect();
        let traj = JointTrajectory::from_specs(start, &sc.file.trajectory.segments)
            .map_err(traj_error)?
            .with_linear_joints(linear);
        let limits: Vec<&JointLimits> = model.joints.iter().skip(1).map(|j| &j.limits).collect();
        let lower: Vec<f64> = limits.iter().map(|l| l.lower).collect();
        let upper: Vec<f64> = limits.iter().map(|l| l.upper).collect();
        let speed: Vec<f64> = limits.iter().map(|l| l.velocity).collect();
        traj.check_limits(&lower, &upper, &names)
            .map_err(traj_error)?;
        traj.check_velocity_limits(&speed, &names)
            .map_err(traj_error)?;
        Ok(Some(traj))
    }

    #[allow(clippy::too_many_arguments)]
    fn plant(
        sc: &Scenario,
        models: &[Model; 2],
        trajectory: Option<JointTrajectory>,
        rotors: RotorBank,
        arm_start: &[f64],
        p0: Vector3<f64>,
        step_s: f64,
        total_steps: u64,
    ) -> Result<(Plant, Space, State), SimError> {
        let s = &sc.file.simulation;
        let nx = rotors.count();
        let uav_inertia = models[0].bodies[0].inertia;
        let gravity = models[0].gravity;
        match s.model {
            ModelKind::Coupled => {
                let arm = match (trajectory, s.arm_drive) {
                    (None, _) => ArmDrive::None,
                    (Some(t), ArmDriveKind::Prescribed) => ArmDrive::Prescribed(t),
                    (Some(t), ArmDriveKind::Servo) => ArmDrive::Servo {
                        held_torque_n_m: vec![0.0; t.joint_count()],
                        stops: match sc.file.servo.joint_stops {
                            true => joint_stops(&models[0], arm_start, step_s),
                            false => vec![JointStop::NONE; arm_start.len()],
                        },
                        trajectory: t,
                    },
                };
                let mut q = models[0].neutral_configuration();
                q[..3].copy_from_slice(p0.as_slice());
                q[7..].copy_from_slice(arm_start);
                let state = State {
                    v: vec![0.0; models[0].nv],
                    q,
                    x: vec![0.0; nx],
                };
                let mut plant = CoupledPlant::new(models.clone(), rotors, arm, BaseMotion::Free);
                plant.drag = drag_of(sc);
                Ok((
                    Plant::Coupled(Box::new(plant)),
                    Space::Multibody(models[0].clone()),
                    state,
                ))
            }
            ModelKind::Decoupled | ModelKind::Corrected => {
                let load = match (s.model, trajectory) {
                    (_, None) => ArmLoad::None,
                    (ModelKind::Decoupled, Some(t)) => stage_a(sc, models, t, step_s, total_steps)?,
                    (_, Some(t)) => {
                        ArmLoad::Composite(Box::new(CompositeArm::new(models.clone(), t)))
                    }
                };
                let equations = match s.uav_model {
                    UavModelKind::Nonlinear => UavEquations::Nonlinear,
                    UavModelKind::Paper if s.model == ModelKind::Corrected => {
                        return Err(invalid(sc, "simulation.uav_model = \"paper\" is not available with model = \"corrected\" (the composite body needs the nonlinear equations)"))
                    }
                    UavModelKind::Paper => UavEquations::Paper,
                };
                let mut plant = UavOnlyPlant::new(uav_inertia, gravity, rotors, load, equations);
                plant.drag = drag_of(sc);
                let (space, q, nv) = match equations {
                    UavEquations::Nonlinear => {
                        let body = single_body_model(models)?;
                        let mut q = body.neutral_configuration();
                        q[..3].copy_from_slice(p0.as_slice());
                        (Space::Multibody(body), q, 6)
                    }
                    UavEquations::Paper => (
                        Space::Euclidean(EuclideanSpace(6)),
                        vec![p0.x, p0.y, p0.z, 0.0, 0.0, 0.0],
                        6,
                    ),
                };
                let state = State {
                    q,
                    v: vec![0.0; nv],
                    x: vec![0.0; nx],
                };
                Ok((Plant::UavOnly(Box::new(plant)), space, state))
            }
        }
    }

    /// Starts in equilibrium: the rotor speeds and controller integrators that hold the
    /// UAV level and still with the arm at its start (the arm's static load included).
    fn trim(&mut self, needed: Force) -> Result<(), SimError> {
        let u_trim = Vector4::new(
            needed.force.z,
            needed.torque.x,
            needed.torque.y,
            needed.torque.z,
        );
        let report = self.allocator.allocate(&u_trim, &mut self.speed_sq);
        if report.status != AllocationStatus::Solved {
            return Err(invalid(
                &self.scenario,
                format!(
                    "the rotors cannot hold the initial state in hover (missing U = {:?})",
                    report.deficit.as_slice()
                ),
            ));
        }
        crate::vehicle::speeds_from_squared(&self.speed_sq, &mut self.speeds);
        let rotors = self.plant.rotors_mut();
        rotors.set_commands(&self.speeds);
        self.state.x.copy_from_slice(&self.speeds);
        let ff = if self.feed_forward {
            self.feed_forward_u()
        } else {
            Vector4::zeros()
        };
        self.controller.preset_trim(&(u_trim - ff));
        self.u = u_trim;
        self.report = report;
        self.servo()
    }

    /// Body wrench (about the UAV CoM, body axes) the rotors must give to hold the
    /// coupled system still, level, with the arm at rest in its start configuration. Every
    /// model kind starts from this same physical equilibrium.
    fn static_wrench_needed(model: &Model, arm_start: &[f64], p0: &Vector3<f64>) -> Force {
        let mut data = crate::data::Data::new(model);
        let mut q = model.neutral_configuration();
        q[..3].copy_from_slice(p0.as_slice());
        q[7..].copy_from_slice(arm_start);
        let zeros = vec![0.0; model.nv];
        let tau = rnea(model, &mut data, &q, &zeros, &zeros);
        Force::from_slice(&tau.as_slice()[..6])
    }

    /// Feed-forward of the arm's reaction wrench: `−[f_z, n_x, n_y, n_z]` in body axes.
    fn feed_forward_u(&mut self) -> Vector4<f64> {
        let w = self.arm_wrench_now().unwrap_or_else(|_| Force::zero());
        Vector4::new(-w.force.z, -w.torque.x, -w.torque.y, -w.torque.z)
    }

    /// Wrench the arm exerts on the UAV now (body axes), and the joint torques into
    /// `self.joint_torque`.
    fn arm_wrench_now(&mut self) -> Result<Force, SimError> {
        let t = self.clock_s();
        match &mut self.plant {
            Plant::Coupled(p) => {
                if p.arm_joint_count() == 0 {
                    return Ok(Force::zero());
                }
                let (q, v, x) = (&self.state.q, &self.state.v, &self.state.x);
                Ok(p.arm_reaction(t, q, v, x, &mut self.joint_torque)?)
            }
            Plant::UavOnly(p) => {
                // Only an arm on a UAV-only plant needs the attitude as a matrix.
                let R =
                    rotation_from_euler_zyx(&uav_kinematics(&self.space, &self.state).attitude_rad);
                let (q, v, x) = (&self.state.q, &self.state.v, &self.state.x);
                Ok(p.arm_wrench_at(t, (q, v, x), &R, &mut self.joint_torque)?)
            }
        }
    }

    /// Current UAV kinematics.
    pub fn kinematics(&self) -> UavKinematics {
        uav_kinematics(&self.space, &self.state)
    }

    /// Simulated time (s), as the log, the summary and the errors give it: the step
    /// counter times the step in whole nanoseconds, over 1e9, when the step is a whole
    /// number of nanoseconds (every shipped scenario's), so that it is the MCAP log time
    /// to the bit and the decimal time a user writes (`0.35`, where `35 × 0.01` is
    /// `0.35000000000000003`); else the step counter times the step. The dynamics run on
    /// the latter (`clock_s`), within an ulp of it.
    pub fn time_s(&self) -> f64 {
        self.time_of_step(self.step)
    }

    /// [`Simulation::time_s`] at `step`: the time events, warnings and the log give it.
    fn time_of_step(&self, step: u64) -> f64 {
        let step_ns = self.log.step_ns;
        let whole_ns = (step_ns as f64 - self.step_s * 1e9).abs() <= 1e-6;
        match step.checked_mul(step_ns) {
            Some(ns) if whole_ns => ns as f64 / 1e9,
            _ => step as f64 * self.step_s,
        }
    }

    /// The dynamics' time (s): the step counter times the step, as RK4's stages are
    /// timed (the plants cache by time, bit for bit).
    fn clock_s(&self) -> f64 {
        self.step as f64 * self.step_s
    }

    /// Steps taken so far.
    pub fn step_count(&self) -> u64 {
        self.step
    }

    /// Steps in the whole run.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// The integrated state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The arm's joint positions (rad) and rates (rad/s) now: the coupled model's state,
    /// or, for the decoupled models (whose state is the UAV's alone), the prescribed
    /// motion they replay, at the current time. Empty for a bare UAV.
    pub fn arm_state(&self) -> (Vec<f64>, Vec<f64>) {
        match (&self.plant, &self.trajectory) {
            (Plant::Coupled(_), _) => (self.state.q[7..].to_vec(), self.state.v[6..].to_vec()),
            (Plant::UavOnly(_), Some(traj)) => {
                let n = traj.joint_count();
                let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                traj.sample(self.clock_s(), &mut q, &mut v, &mut a);
                (q, v)
            }
            (Plant::UavOnly(_), None) => (Vec::new(), Vec::new()),
        }
    }

    /// The recorded log.
    pub fn log(&self) -> &SimLog {
        &self.log
    }

    /// The summary so far and the log, without a copy of the log.
    pub fn into_summary_and_log(self) -> (RunSummary, SimLog) {
        (self.summary(), self.log)
    }

    /// The scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The model kind.
    pub fn model_kind(&self) -> ModelKind {
        self.kind
    }

    /// The flight controller, its loops at the control rate's period.
    pub fn controller(&self) -> &FlightController {
        &self.controller
    }

    /// The latest controller output `U` (after feed-forward).
    pub fn control_output(&self) -> Vector4<f64> {
        self.u
    }

    /// Number of rotors of the vehicle.
    pub fn rotor_count(&self) -> usize {
        self.speeds.len()
    }

    /// Rotor speeds (rad/s) and thrusts (N) now, in the vehicle's rotor order: what the
    /// log records at its samples.
    pub fn rotors_now(&self) -> (Vec<f64>, Vec<f64>) {
        let rotors = self.plant.rotors();
        let mut speeds = vec![0.0; self.speeds.len()];
        rotors.speeds_now(&self.state.x, &mut speeds);
        let thrusts = (rotors.vehicle.rotors().iter().zip(&speeds))
            .map(|(r, w)| r.thrust_N(*w))
            .collect();
        (speeds, thrusts)
    }

    /// The latest control sample's allocation: its outcome and how many rotors were at a
    /// bound.
    pub fn allocation_now(&self) -> (AllocationCode, u32) {
        let code = match self.report.status {
            AllocationStatus::Solved => AllocationCode::Solved,
            AllocationStatus::Saturated => AllocationCode::Saturated,
            AllocationStatus::FellBack => AllocationCode::FellBack,
        };
        (code, self.report.saturated_rotor_count())
    }

    /// Gives the allocator `u = [U1 (N), U2, U3, U4 (N·m)]` at every control sample from the
    /// next one on, instead of the flight controller's output (which then does not run:
    /// its integrators hold); `None` hands control back to it. It replaces a rotor speed
    /// command ([`Self::set_rotor_speed_command`]). Refused, saying why, when an entry is
    /// not finite, or once the run has diverged.
    pub fn set_control_input(&mut self, u: Option<Vector4<f64>>) -> Result<(), String> {
        self.check_running()?;
        if let Some((k, x)) = u.iter().flatten().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(format!("U{} = {x}: must be finite", k + 1));
        }
        self.command = u.map(ExternalCommand::ControlInput);
        self.record_input(Input::ControlInput(u));
        Ok(())
    }

    /// Holds the rotor speed commands `speeds_rad_s` (one per rotor, in the vehicle
    /// file's order) at every control sample from the next one on, in place of the flight
    /// controller and the allocator (neither runs meanwhile: the controller's integrators
    /// hold). Each command is limited to its rotor's speed range, as the allocator's are,
    /// and the motors follow it with their lag; a failed rotor stays stopped. `None` hands
    /// control back to the controller (so does [`Self::set_control_input`]). Refused,
    /// saying why, for a wrong count or an entry that is not finite, or once the run has
    /// diverged.
    pub fn set_rotor_speed_command(&mut self, speeds_rad_s: Option<&[f64]>) -> Result<(), String> {
        self.check_running()?;
        let Some(speeds) = speeds_rad_s else {
            self.command = None;
            self.record_input(Input::RotorSpeeds(None));
            return Ok(());
        };
        let n = self.speeds.len();
        if speeds.len() != n {
            return Err(format!(
                "{} rotor speeds given; the vehicle has {n} rotors",
                speeds.len()
            ));
        }
        if let Some((i, x)) = speeds.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(format!("rotor {i}: speed {x} rad/s: must be finite"));
        }
        // An RL policy sends one every env step: the held buffer is reused.
        match &mut self.command {
            Some(ExternalCommand::RotorSpeeds(held)) => held.copy_from_slice(speeds),
            other => *other = Some(ExternalCommand::RotorSpeeds(speeds.to_vec())),
        }
        self.record_input(Input::RotorSpeeds(Some(speeds.to_vec())));
        Ok(())
    }

    /// Holds the joint torques `torques` (N·m, or N for a prismatic joint; one per arm
    /// joint, in the log's joint order) at every control sample from the next one on, in
    /// place of the arm's servo: an arm controller of the caller's. Each is limited to its
    /// joint's URDF effort limit, as the servo's are (counted in `servo_saturation_s`),
    /// and the joints' stops still act. `None` hands the arm back to the servo. Refused,
    /// saying why, unless the arm is torque-driven (the coupled model with `arm_drive =
    /// "servo"`), for a wrong count or an entry that is not finite, or once the run has
    /// diverged.
    pub fn set_joint_torque_command(&mut self, torques: Option<&[f64]>) -> Result<(), String> {
        self.check_running()?;
        let joints = match &self.plant {
            Plant::Coupled(p) if matches!(p.arm, ArmDrive::Servo { .. }) => p.arm_joint_count(),
            _ if self.trajectory.is_none() => return Err("the scenario has no arm".into()),
            Plant::Coupled(_) => {
                return Err("joint torques drive a servo arm: this one follows its \
                            trajectory exactly (set simulation.arm_drive = \"servo\")"
                    .into())
            }
            Plant::UavOnly(_) => {
                return Err(format!(
                    "joint torques drive the coupled model's servo arm: the {} model \
                     replays the arm's trajectory",
                    self.kind.name()
                ))
            }
        };
        let Some(torques) = torques else {
            self.joint_command = None;
            self.record_input(Input::JointTorques(None));
            return Ok(());
        };
        if torques.len() != joints {
            return Err(format!(
                "{} joint torques given, one per arm joint: the arm has {joints}",
                torques.len()
            ));
        }
        if let Some((j, x)) = torques.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            let name = &self.log.joint_names[j];
            return Err(format!("joint '{name}': torque {x}: must be finite"));
        }
        match &mut self.joint_command {
            Some(held) => held.copy_from_slice(torques),
            other => *other = Some(torques.to_vec()),
        }
        self.record_input(Input::JointTorques(Some(torques.to_vec())));
        Ok(())
    }

    /// Applies the wrench `force_torque` from outside (wind, a push, a tether) to the UAV
    /// body from the next step on, until changed: `[f_x, f_y, f_z]` (N) and `[τ_x, τ_y,
    /// τ_z]` (N·m), world axes, at the origin of the airframe's frame (the bare S1000's
    /// centre of mass), as a constant over each step; `None` removes it. The scenario's
    /// `[[disturbance]]`s act besides it, added to it; `None` leaves them be. In every
    /// model (the decoupled ones apply it to their UAV equations; the arm's stage A does
    /// not feel it). Like every input set between steps, the log shows it from the next
    /// sample on: one taken at this step was taken before it (a disturbance, applied
    /// with the step's events, shows at its first step's sample). Refused for an entry
    /// that is not finite, or once the run has diverged.
    pub fn set_external_wrench(
        &mut self,
        force_torque: Option<([f64; 3], [f64; 3])>,
    ) -> Result<(), String> {
        self.check_running()?;
        if let Some((force, torque)) = &force_torque {
            let entries = force.iter().chain(torque).zip(EXTERNAL_WRENCH_ENTRIES);
            if let Some((x, name)) = entries.into_iter().find(|(x, _)| !fits_a_wrench(**x)) {
                return Err(format!(
                    "external wrench {name} = {}: must be finite and under 1e6 in magnitude",
                    number(*x)
                ));
            }
        }
        self.set_wrench_W = force_torque.map(|(f, t)| wrench_of(f, t));
        self.update_external_wrench();
        self.record_input(Input::ExternalWrench(force_torque));
        Ok(())
    }

    /// Gives the plant the external wrench of the current step: the one set
    /// ([`Simulation::set_external_wrench`]) plus the scenario's disturbances active at
    /// it, in the file's order. None where neither is.
    fn update_external_wrench(&mut self) {
        let active = (self.disturbances.iter()).filter_map(|d| d.wrench_at(self.step));
        let wrench = active.fold(self.set_wrench_W, |sum, w| Some(sum.map_or(w, |s| s + w)));
        *self.plant.external_wrench_W_mut() = wrench;
    }

    /// The external wrench on the UAV over the current step (world axes), zero without one.
    fn external_wrench_now(&self) -> Force {
        self.plant.external_wrench_W().unwrap_or(Force::zero())
    }

    /// The airframe's drag at the state now, world axes (N): as the plant evaluates it
    /// at a stage at this state (in the paper's equations, world axes as they are).
    fn drag_force_now(&self) -> Vector3<f64> {
        let Some(drag) = self.plant.drag() else {
            return Vector3::zeros();
        };
        let (q, v) = (&self.state.q, &self.state.v);
        match self.space {
            Space::Multibody(_) => {
                let R = crate::model::joint::quaternion_to_matrix(&q[3..7]);
                R * drag.force_B(&R, &Vector3::new(v[3], v[4], v[5]))
            }
            Space::Euclidean(_) => drag.force_small_angle_W(&Vector3::new(v[0], v[1], v[2])),
        }
    }

    /// The set-points the controller tracks now.
    pub fn setpoint(&self) -> &FlightSetpoint {
        &self.setpoint
    }

    /// Moves the position set-point (m) the position loop holds (altitude always).
    /// Refused once the run has diverged.
    pub fn set_position_setpoint(&mut self, position_m: Vector3<f64>) -> Result<(), String> {
        self.check_running()?;
        self.setpoint.position_m = position_m;
        self.record_input(Input::PositionSetpoint(position_m));
        Ok(())
    }

    /// Refuses an input once the run has diverged: it could act on nothing, and a run
    /// rebuilt from its inputs ([`Simulation::replayed`]) stops at the divergence.
    fn check_running(&self) -> Result<(), String> {
        match &self.diverged {
            Some((time_s, reason)) => Err(format!(
                "the run diverged at t = {} s ({reason}): it takes no more inputs",
                time_text(*time_s)
            )),
            None => Ok(()),
        }
    }

    /// The inputs given so far (set-points, control inputs, rotor and joint commands,
    /// external wrenches), each with
    /// the step count it was given at: with the scenario, all that fixes the run
    /// ([`Simulation::replayed`]). One entry per change: an input equal to what is held
    /// already is not recorded, and one replaces an earlier input of its kind at the same
    /// step (which never acted). A control input and a rotor command are one kind (each
    /// replaces the other).
    pub fn inputs(&self) -> &[TimedInput] {
        &self.inputs
    }

    fn record_input(&mut self, input: Input) {
        let step = self.step;
        let kind = input.kind();
        if let Some(last) = self.inputs.iter().rev().find(|t| t.input.kind() == kind) {
            if last.input == input {
                return;
            }
        }
        if self
            .inputs
            .last()
            .is_some_and(|t| t.step == step && t.input.kind() == kind)
        {
            self.inputs.pop();
        }
        self.inputs.push(TimedInput { step, input });
    }

    /// Sets the attitude set-points (rad); roll and pitch add to the position loop's output
    /// when it is on. Refused, saying why, when one is not finite, when roll or pitch
    /// reaches `limits.max_tilt_deg` (the run would diverge chasing it), for a yaw other
    /// than 0 under the paper's UAV equations (they leave yaw out of the translation: they
    /// hold at heading 0), or once the run has diverged.
    pub fn set_attitude_setpoint(
        &mut self,
        roll_rad: f64,
        pitch_rad: f64,
        yaw_rad: f64,
    ) -> Result<(), String> {
        self.check_running()?;
        let given = [("roll", roll_rad), ("pitch", pitch_rad), ("yaw", yaw_rad)];
        if let Some((name, x)) = given.iter().find(|(_, x)| !x.is_finite()) {
            return Err(format!("{name}_rad = {x}: must be finite"));
        }
        let max_tilt = self.scenario.file.limits.max_tilt_deg;
        if let Some((name, x)) = given[..2]
            .iter()
            .find(|(_, x)| x.abs().to_degrees() >= max_tilt)
        {
            return Err(format!(
                "{name}_rad = {x} ({:.1}°): at or past limits.max_tilt_deg = {max_tilt}",
                x.to_degrees()
            ));
        }
        if matches!(self.space, Space::Euclidean(_)) && yaw_rad != 0.0 {
            return Err(format!(
                "yaw_rad = {yaw_rad}: the paper's UAV equations hold at heading 0 (they leave \
                 yaw out of the translation); use uav_model = \"nonlinear\" to turn"
            ));
        }
        self.setpoint.roll_rad = roll_rad;
        self.setpoint.pitch_rad = pitch_rad;
        self.setpoint.yaw_rad = yaw_rad;
        self.record_input(Input::AttitudeSetpoint([roll_rad, pitch_rad, yaw_rad]));
        Ok(())
    }

    /// One controller sample at the current state.
    fn control(&mut self) -> Result<(), SimError> {
        let u = match &self.command {
            Some(ExternalCommand::RotorSpeeds(speeds)) => {
                // The vehicle's own bounds and failures: no allocator runs, so whether
                // one was told of a failure does not matter.
                let rotors = self.plant.rotors();
                let matrix = rotors.vehicle.allocation();
                self.report = matrix.hold_speeds(speeds, rotors.failed(), &mut self.speed_sq);
                self.report.produced
            }
            Some(ExternalCommand::ControlInput(u)) => {
                self.report = self.allocator.allocate(u, &mut self.speed_sq);
                *u
            }
            None => {
                // The divergence limits were checked at the end of the step before
                // (`step`); the start is level and at the reference position.
                let k = self.kinematics();
                let state = FlightState {
                    position_m: k.position_m,
                    velocity_m_s: Some(k.velocity_m_s),
                    euler_rad: k.attitude_rad,
                    euler_rate_rad_s: Some(k.attitude_rate_rad_s),
                };
                let mut u = self.controller.update(&self.setpoint, &state);
                let (t, limit) = (self.time_s(), self.controller.altitude_saturated());
                self.altitude_watch.sample(t, self.control_every, limit);
                if self.feed_forward {
                    u += self.feed_forward_u();
                }
                self.report = self.allocator.allocate(&u, &mut self.speed_sq);
                u
            }
        };
        crate::vehicle::speeds_from_squared(&self.speed_sq, &mut self.speeds);
        self.plant.rotors_mut().set_commands(&self.speeds);
        self.u = u;
        if self.report.status != AllocationStatus::Solved {
            self.saturated_steps += self.control_every;
            self.first_saturated_s.get_or_insert(self.time_s());
        }
        if self.report.status == AllocationStatus::FellBack {
            let t = self.time_s();
            self.fell_back.0 += 1;
            self.fell_back.1.get_or_insert(t);
        }
        self.servo()
    }

    /// PD servo with inverse-dynamics feed-forward (base assumed unaccelerated),
    /// clamped to each joint's effort limit; held until the next sample.
    fn servo(&mut self) -> Result<(), SimError> {
        let t = self.clock_s();
        let Plant::Coupled(p) = &mut self.plant else {
            return Ok(());
        };
        let ArmDrive::Servo {
            trajectory,
            held_torque_n_m,
            ..
        } = &mut p.arm
        else {
            return Ok(());
        };
        trajectory.sample(t, &mut self.joint_q, &mut self.joint_v, &mut self.joint_a);
        let model = &p.models[p.active];
        // The reference motion: base as measured (unaccelerated), arm on its trajectory.
        let (q_ref, v_ref, a_ref) = &mut self.servo_reference;
        q_ref.copy_from_slice(&self.state.q);
        q_ref[7..].copy_from_slice(&self.joint_q);
        v_ref.copy_from_slice(&self.state.v);
        v_ref[6..].copy_from_slice(&self.joint_v);
        a_ref[6..].copy_from_slice(&self.joint_a);
        let tau_ff = rnea(model, &mut p.data, q_ref, v_ref, a_ref);
        let mut saturated = false;
        for (j, &(kp, kd)) in self.servo_gains.iter().enumerate() {
            let e = self.joint_q[j] - self.state.q[7 + j];
            let de = self.joint_v[j] - self.state.v[6 + j];
            let limit = model.joints[1 + j].limits.effort;
            let wanted = match &self.joint_command {
                Some(given) => given[j],
                None => tau_ff[6 + j] + kp * e + kd * de,
            };
            if wanted.abs() > limit && !saturated {
                saturated = true;
                self.servo_watch.first_saturated.get_or_insert((t, j));
            }
            held_torque_n_m[j] = wanted.clamp(-limit, limit);
            let watch = &mut self.servo_watch;
            let peak = match model.joints[1 + j].kind {
                JointKind::Prismatic { .. } => &mut watch.peak_error_m,
                _ => &mut watch.peak_error_rad,
            };
            *peak = peak.max(e.abs());
        }
        if saturated {
            self.servo_watch.saturated_ticks += 1;
        }
        Ok(())
    }

    /// The UAV's position, roll and pitch: what [`Simulation::kinematics`] gives for them,
    /// bit for bit, at a fraction of its cost.
    fn position_roll_pitch(&self) -> (Vector3<f64>, f64, f64) {
        let q = &self.state.q;
        let position = Vector3::new(q[0], q[1], q[2]);
        let (roll, pitch) = match self.space {
            Space::Multibody(_) => roll_pitch_of_quaternion(&q[3..7]),
            Space::Euclidean(_) => (q[3], q[4]),
        };
        (position, roll, pitch)
    }

    /// `sin²(tilt / 2) = (1 − cos tilt) / 2` of the UAV now, given its roll and pitch: from
    /// the quaternion `(x, y, z, w)` as `x² + y²` (the body z axis's world z is
    /// `1 − 2 (x² + y²)`), else from the angles as `sin²(r/2) + cos r sin²(p/2)` (`1 − cos r
    /// cos p` without its cancellation).
    fn half_tilt_sin_sq(&self, roll: f64, pitch: f64) -> f64 {
        match self.space {
            // The retraction keeps the quaternion unit to rounding: no norm to divide by.
            Space::Multibody(_) => {
                let q = &self.state.q;
                q[3] * q[3] + q[4] * q[4]
            }
            Space::Euclidean(_) => {
                let (sr, sp) = ((0.5 * roll).sin(), (0.5 * pitch).sin());
                sr * sr + roll.cos() * sp * sp
            }
        }
    }

    fn track_peaks(&mut self, position: &Vector3<f64>, roll: f64, pitch: f64) {
        let half_tilt = self.half_tilt_sin_sq(roll, pitch);
        let d = position - self.start_position;
        let p = &mut self.peaks;
        p.lateral_m = p.lateral_m.max(d.y.abs());
        p.altitude_error_m = p.altitude_error_m.max(d.z.abs());
        p.roll_rad = p.roll_rad.max(roll.abs());
        p.pitch_rad = p.pitch_rad.max(pitch.abs());
        p.half_tilt_sin_sq = p.half_tilt_sin_sq.max(half_tilt);
        let rotors = self.plant.rotors();
        rotors.speeds_now(&self.state.x, &mut self.speeds);
        for (r, w) in rotors.vehicle.rotors().iter().zip(&self.speeds) {
            p.rotor_use = p.rotor_use.max(w / r.speed_max_rad_s);
        }
    }

    fn check_divergence(
        &self,
        position: &Vector3<f64>,
        roll: f64,
        pitch: f64,
    ) -> Result<(), SimError> {
        let limits = &self.scenario.file.limits;
        let t = self.time_s();
        let tilt = roll.abs().max(pitch.abs()).to_degrees();
        if tilt > limits.max_tilt_deg {
            // One decimal more than the limit is written with (a 0.01° limit read
            // "roll -0.0°"), and more until the angle past it reads past it (a 2° limit
            // read "roll 2.0° (limit 2°)").
            let written = limits.max_tilt_deg.to_string();
            let decimals = written.split_once('.').map_or(0, |(_, d)| d.len());
            let reads_past = |d: usize| {
                format!("{tilt:.d$}").parse::<f64>().unwrap_or(tilt) > limits.max_tilt_deg
            };
            let digits = ((decimals + 1).min(9)..9)
                .find(|&d| reads_past(d))
                .unwrap_or(9);
            return Err(SimError::Diverged {
                time_s: t,
                reason: format!(
                    "UAV tilted to roll {:.*}°, pitch {:.*}° (limit {}°, limits.max_tilt_deg) at position {} m",
                    digits, roll.to_degrees(),
                    digits, pitch.to_degrees(),
                    limits.max_tilt_deg,
                    format_point(position)
                ),
            });
        }
        let distance = (position - self.start_position).norm();
        if distance > limits.max_excursion_m {
            return Err(SimError::Diverged {
                time_s: t,
                reason: format!("UAV {distance:.3} m from its start (limit {} m, limits.max_excursion_m) at position {} m", limits.max_excursion_m, format_point(position)),
            });
        }
        Ok(())
    }

    /// Applies the events due at the current step: payload grasp/release, rotor failure,
    /// the disturbances' starts and ends.
    fn events(&mut self) -> Result<(), SimError> {
        if self.events_applied > self.step {
            return Ok(()); // applied when the step before ended
        }
        if let Some((attach, release)) = self.payload_steps {
            let held = self.step >= attach && self.step < release;
            match &mut self.plant {
                Plant::Coupled(p) => p.active = held as usize,
                Plant::UavOnly(p) => p.set_payload_held(held),
            }
        }
        if Some(self.step) == self.failure_step {
            self.fail_rotor()?;
        }
        if !self.disturbances.is_empty() {
            self.update_external_wrench();
        }
        self.events_applied = self.step + 1;
        Ok(())
    }

    fn fail_rotor(&mut self) -> Result<(), SimError> {
        let Some(f) = self.scenario.file.rotor_failure.clone() else {
            return Ok(());
        };
        self.plant.rotors_mut().fail(f.rotor);
        if let Some(informed) = self.informed_allocator.take() {
            self.allocator = informed;
        }
        Ok(())
    }

    /// Advances one RK4 step (with a controller sample first when one is due). After a
    /// divergence every further step returns that divergence again, without stepping: the
    /// state is past the limits, or not finite, and going on would only hide where.
    pub fn step(&mut self) -> Result<(), SimError> {
        if let Some((time_s, reason)) = &self.diverged {
            return Err(SimError::Diverged {
                time_s: *time_s,
                reason: format!("{reason} (the run stopped there)"),
            });
        }
        let stepped = self.step_once();
        if let Err(SimError::Diverged { time_s, reason }) = &stepped {
            self.diverged = Some((*time_s, reason.clone()));
        }
        stepped
    }

    /// Whether a step diverged (the run cannot go on).
    pub fn diverged(&self) -> bool {
        self.diverged.is_some()
    }

    /// When and why a step diverged, once one has.
    pub fn divergence(&self) -> Option<(f64, &str)> {
        self.diverged
            .as_ref()
            .map(|(t, reason)| (*t, reason.as_str()))
    }

    fn step_once(&mut self) -> Result<(), SimError> {
        self.events()?;
        if self.step.is_multiple_of(self.control_every) {
            self.control()?;
        }
        let t = self.clock_s();
        // The step ends where the next begins, bit for bit (the plant caches by time).
        let t_end = (self.step + 1) as f64 * self.step_s;
        let stepped = self.rk4.step_ending_at(
            &self.space,
            &mut self.plant,
            t,
            self.step_s,
            t_end,
            &mut self.state,
        );
        stepped.map_err(|e| self.named(e))?;
        self.step += 1;
        if let Plant::Coupled(p) = &mut self.plant {
            let t1 = self.step as f64 * self.step_s;
            p.snap_arm_to_trajectory(t1, &mut self.state.q, &mut self.state.v);
        }
        // Every step, whatever the control and log rates: the summary's extremes, then
        // the divergence limits.
        let (position, roll, pitch) = self.position_roll_pitch();
        self.track_peaks(&position, roll, pitch);
        self.watch_stops();
        if let Err(diverged) = self.check_divergence(&position, roll, pitch) {
            // The state past the limit is logged: the log of a run past its limits ends
            // where its summary does (a step on the log period is not logged twice: it
            // returns here). A non-finite state, caught above, is not logged. The
            // divergence is the error to return: a record that fails pushes nothing.
            let _ = self.record();
            return Err(diverged);
        }
        // The events of the time reached, before it is logged: a sample at an event's
        // time is after the event, on every model (a decoupled model's arm, recorded
        // ahead, already is). Not at the end: no step would see them, and an event at
        // or after the end of a run is one it did not reach.
        if self.step < self.total_steps {
            self.events()?;
        }
        // The last step is logged too when the log period does not divide the run: a
        // log ends where the run does.
        if self.step.is_multiple_of(self.log_every) || self.step == self.total_steps {
            self.record()?;
        }
        Ok(())
    }

    /// A divergence with the coordinate named: `dv[6]` says `dv[6] (joint1)`, a rotor
    /// speed its rotor.
    pub(super) fn named(&self, e: StepError) -> SimError {
        let StepError::Diverged {
            quantity, index, ..
        } = &e
        else {
            return e.into();
        };
        let name = match (*quantity, &self.space) {
            ("q" | "v" | "dv", Space::Multibody(m)) => multibody_coordinate(m, quantity, *index),
            // The paper's UAV equations: position and roll, pitch, yaw, and their rates.
            ("q" | "v" | "dv", Space::Euclidean(_)) => {
                let names = ["x", "y", "z", "roll", "pitch", "yaw"];
                let rate = if *quantity == "q" { "" } else { " rate" };
                names.get(*index).map(|n| format!("uav {n}{rate}"))
            }
            ("x", _) if *index < self.speeds.len() => Some(format!("rotor {index} speed")),
            ("dx", _) if *index < self.speeds.len() => Some(format!("rotor {index} speed's rate")),
            _ => None,
        };
        match (SimError::from(e), name) {
            (SimError::Diverged { time_s, reason }, Some(name)) => {
                let (head, value) = reason.split_once(" = ").unwrap_or((&reason, "?"));
                SimError::Diverged {
                    time_s,
                    reason: format!("{head} ({name}) = {value}"),
                }
            }
            (e, _) => e,
        }
    }

    /// Does now the work that does not depend on the flight: the decoupled model's stage
    /// A through the end of the run, which otherwise runs alongside the steps (a sample
    /// ahead of stage B). For timing stage B alone; nothing to do for the other models.
    pub fn record_ahead(&mut self) -> Result<(), SimError> {
        if let Plant::UavOnly(p) = &mut self.plant {
            if let ArmLoad::Recorded(stage) = &mut p.load {
                stage.record_all()?;
            }
        }
        Ok(())
    }

    /// Advances `n` steps, or to the end of the run if that comes first. The wall-clock
    /// time it takes counts in the summary's `wall_s` (a bare [`Simulation::step`] is not
    /// timed: that would read the clock at every step).
    pub fn step_n(&mut self, n: u64) -> Result<(), SimError> {
        let start = std::time::Instant::now();
        let mut stepped = Ok(());
        for _ in 0..n {
            if self.step >= self.total_steps {
                break;
            }
            stepped = self.step();
            if stepped.is_err() {
                break;
            }
        }
        self.wall_s += start.elapsed().as_secs_f64();
        stepped
    }

    /// Runs to the end. `progress` is called every `progress_every` steps with the steps
    /// done and in all, and once more at the end (`done == total`) if that was not a
    /// multiple; returning `ControlFlow::Break` stops the run as interrupted.
    pub fn run(
        &mut self,
        progress_every: u64,
        mut progress: impl FnMut(u64, u64) -> ControlFlow<()>,
    ) -> Result<RunSummary, SimError> {
        let start = std::time::Instant::now();
        let every = progress_every.max(1);
        while self.step < self.total_steps {
            if let Err(e) = self.step() {
                // A diverged run's summary says how long it ran too.
                self.wall_s += start.elapsed().as_secs_f64();
                return Err(e);
            }
            let due = self.step.is_multiple_of(every) || self.step == self.total_steps;
            if due && progress(self.step, self.total_steps).is_break() {
                self.wall_s += start.elapsed().as_secs_f64();
                return Err(SimError::Interrupted {
                    time_s: self.time_s(),
                });
            }
        }
        self.wall_s += start.elapsed().as_secs_f64();
        Ok(self.summary())
    }

    /// Runs to the end without progress reports.
    pub fn run_to_end(&mut self) -> Result<RunSummary, SimError> {
        self.run(u64::MAX, |_, _| ControlFlow::Continue(()))
    }

    /// Keeps the joint torque (just computed for the log) that needed the most of its
    /// effort limit.
    fn watch_efforts(&mut self, t: f64) {
        for (j, (tau, (limit, _))) in self
            .joint_torque
            .iter()
            .zip(&self.effort_limits)
            .enumerate()
        {
            let used = tau.abs() / limit;
            if used > self.effort_watch.peak_use {
                self.effort_watch = EffortWatch {
                    peak_use: used,
                    joint: j,
                    torque: *tau,
                    time_s: t,
                };
            }
        }
    }

    /// At the end of a run that did not diverge, a UAV still moving at
    /// [`UNSETTLED_SPEED_M_S`] or more: its final values depend on when the run stopped.
    /// Without the position loop, a drift (a payload the hover controller does not hold)
    /// goes on however long the run: the loop is the remedy, not a longer run.
    fn unsettled_warning(&self) -> Option<String> {
        if self.step < self.total_steps || self.diverged() {
            return None;
        }
        let v = self.kinematics().velocity_m_s;
        let (speed, horizontal) = (v.norm(), v.x.hypot(v.y));
        // The position loop is the remedy for a horizontal drift only; a fall is not one.
        let drift = horizontal >= v.z.abs();
        let last_step_s = self.step.saturating_sub(1) as f64 * self.step_s;
        // A push counts if it pushes along the motion that dominates: a drift or a fall.
        let dominant = match drift {
            true => Vector3::new(v.x, v.y, 0.0),
            false => Vector3::new(0.0, 0.0, v.z),
        };
        let unstable;
        let remedy = match (self.controller.config().position_loop, drift) {
            // A push lasting to the end keeps it moving however long the run.
            _ if self.disturbance_at(last_step_s, &dominant).is_some() => {
                "a [[disturbance]] was still pushing it at the end (its until_s ends the push)"
            }
            _ if self.unstable_loop.is_some() => {
                let name = self.unstable_loop.unwrap_or_default();
                unstable = format!(
                    "the {name} loop is unstable (the warning on controller.{name}): its \
                     gains, not the run, need changing"
                );
                &unstable
            }
            (false, true) => {
                "without the position loop nothing stops a drift (simulation.compensation \
                 = \"position_hold\" holds the position)"
            }
            _ => "a longer simulation.duration_s shows whether it settles",
        };
        (speed >= UNSETTLED_SPEED_M_S).then(|| {
            format!(
                "the UAV was still moving at {speed:.4} m/s at the end (horizontal {:.4}, \
                 vertical {:.4} m/s; final_velocity_m_s): the final values are not \
                 settled; {remedy}",
                horizontal, v.z
            )
        })
    }

    /// The [`RunSummary::warnings`] of the run so far.
    fn warnings(&self) -> Vec<String> {
        let mut warnings = self.setting_warnings.clone();
        let e = &self.effort_watch;
        // Past round-off: a servo clamped to its limit reads 1 + 1 ulp.
        if e.peak_use > 1.0 + 1e-9 {
            let (limit, unit) = self.effort_limits[e.joint];
            warnings.push(format!(
                "joint '{}' needed {:.3} {unit} at t = {:.3} s, {:.0} % of its effort limit {} \
                 {unit} (at the log samples); the prescribed arm follows its trajectory \
                 regardless (arm_drive = \"servo\" holds the limits)",
                self.log.joint_names[e.joint],
                e.torque.abs(),
                e.time_s,
                100.0 * e.peak_use,
                number(limit),
            ));
        }
        let altitude = self.altitude_warning();
        // The altitude loop's warning names the rotors' saturation where it caused it,
        // and the QP's fall-back warning where the clipped pseudo-inverse stood in.
        let rotors_named = altitude.as_ref().is_some_and(|(_, rotors)| *rotors);
        if !rotors_named && self.fell_back.0 == 0 {
            warnings.extend(self.rotor_saturation_warning());
        }
        warnings.extend(altitude.map(|(text, _)| text));
        if let (n, Some(first_s)) = self.fell_back {
            warnings.push(format!(
                "the QP allocator failed at {n} control samples from t = {first_s:.3} s, \
                 where the clipped pseudo-inverse stood in (counted in saturation_s): raise \
                 allocator.qp.max_iterations, or check that the rotors can give the input"
            ));
        }
        warnings.extend(self.servo_warning());
        warnings.extend(self.stop_warning());
        warnings.extend(self.range_warning());
        warnings.extend(self.speed_warning());
        warnings.extend(self.schedule_warnings());
        // A run ended mid-motion is not settled: the trajectory's warning says why.
        if !self.trajectory_cut_short() {
            warnings.extend(self.unsettled_warning());
        }
        warnings
    }

    /// The warnings the schedule gives before a run: an event at or after the end, a
    /// disturbance no log sample sees or that pushes with nothing, an arm trajectory
    /// longer than the run.
    fn schedule_warnings(&self) -> Vec<String> {
        let mut warnings = Vec::new();
        // A grasp or a failure scheduled at or after the end never happens in this run.
        let run_s = self.planned_s();
        let file = &self.scenario.file;
        let grasp = (self.payload_steps.zip(file.payload.as_ref())).map(|((attach, _), p)| {
            (
                attach,
                "payload.attach_at_s".to_string(),
                p.attach_at_s,
                "the payload is never grasped",
            )
        });
        let failure = (self.failure_step.zip(file.rotor_failure.as_ref()))
            .map(|(step, f)| (step, "rotor_failure.at_s".into(), f.at_s, "no rotor fails"));
        let never = "it is never applied";
        let disturbances =
            (self.disturbances.iter().zip(&file.disturbance).enumerate()).map(|(i, (d, set))| {
                (
                    d.from,
                    format!("disturbance[{i}].from_s"),
                    set.from_s,
                    never,
                )
            });
        let scheduled = grasp.into_iter().chain(failure).chain(disturbances);
        for (step, field, at_s, what) in scheduled {
            if step >= self.total_steps {
                warnings.push(format!(
                    "{field} = {} s is not before the run's end ({} s, \
                     simulation.duration_s): {what}",
                    number(at_s),
                    number(run_s)
                ));
            }
        }
        warnings.extend(self.unseen_disturbance_warnings());
        if let (true, Some(traj)) = (self.trajectory_cut_short(), &self.trajectory) {
            warnings.push(format!(
                "the arm's trajectory lasts {} s, past the run's {} s \
                 (simulation.duration_s): the run ends before its last segment does",
                number(traj.duration_s()),
                number(run_s)
            ));
        }
        warnings
    }

    /// The run's planned length (s): its steps, not the time reached so far.
    fn planned_s(&self) -> f64 {
        self.time_of_step(self.total_steps)
    }

    /// The samples a whole run's log holds: the initial state, one each log period, and
    /// the final state when the period does not divide the run.
    fn planned_log_samples(&self) -> u64 {
        let ragged_end = !self.total_steps.is_multiple_of(self.log_every);
        1 + self.total_steps / self.log_every + u64::from(ragged_end)
    }

    /// Whether the arm's trajectory lasts past the run's end.
    fn trajectory_cut_short(&self) -> bool {
        let planned_s = self.planned_s();
        (self.trajectory.as_ref()).is_some_and(|t| t.duration_s() > planned_s * (1.0 + 1e-12))
    }

    /// The warning of a run whose altitude loop sat at its output limits for
    /// [`SATURATION_WARNING_S`] or more, with what bounds the thrust it can ask
    /// for and the likely cause: a payload, whose weight the controller's mass leaves out,
    /// or rotors at their limits (then the second value is true).
    fn altitude_warning(&self) -> Option<(String, bool)> {
        let stretch = self.altitude_watch.longest();
        let (steps, start_s, limit) = stretch?;
        let held_s = steps as f64 * self.step_s;
        if held_s < SATURATION_WARNING_S {
            return None;
        }
        let limits = &self.controller.config().altitude;
        let (m, g) = (
            self.controller.total_mass_kg(),
            self.controller.config().gravity_m_s2,
        );
        let payload_kg = (self.scenario.file.payload.as_ref()).map_or(0.0, |p| p.mass_kg);
        let mut rotors_named = false;
        let (which, cause) = match (limit, limits.output_max) {
            (Saturation::Upper, Some(a)) => {
                // Level and without feed-forward, the thrust asked for is m (g + a).
                let most = match self.feed_forward {
                    true => String::new(),
                    false => format!(
                        ", so it asks for at most {m:.3} kg × (g + {}) = {:.1} N of thrust",
                        number(a),
                        m * (g + a)
                    ),
                };
                let saturated_s = self.saturated_s();
                let cause = match (self.payload_held_at(start_s), self.feed_forward) {
                    (true, false) => format!(
                        "the controller's mass ({m:.3} kg) leaves out the payload ({} kg): \
                         compensation = \"feed_forward\" adds its weight, or raise \
                         controller.altitude.output_max",
                        number(payload_kg)
                    ),
                    _ if saturated_s >= SATURATION_WARNING_S => {
                        rotors_named = true;
                        format!(
                            "the rotors were at their speed limits for {saturated_s:.3} s in \
                             all (saturation_s), so the thrust asked for was not all given: \
                             {}",
                            self.saturation_remedy(start_s)
                        )
                    }
                    _ => "raise controller.altitude.output_max, or check that the rotors \
                          can lift the vehicle"
                        .into(),
                };
                (format!("upper limit ({} m/s²{most})", number(a)), cause)
            }
            (Saturation::Upper, None) => ("upper limit".into(), String::new()),
            (Saturation::Lower, _) => (
                format!(
                    "lower limit ({} m/s²)",
                    limits.output_min.map_or("none".into(), number)
                ),
                "the UAV could not come down as fast as asked (a payload let go, a \
                 set-point far below): lower controller.altitude.output_min"
                    .into(),
            ),
        };
        // A disturbance pushing then is the likelier cause (a 1e5 N push was put down to
        // a payload let go).
        // Only one pushing the way the loop could not answer: down at its upper limit
        // (it asked for its most thrust), up at its lower one.
        let against = match limit {
            Saturation::Upper => -Vector3::z(),
            Saturation::Lower => Vector3::z(),
        };
        let cause = match (self.disturbance_at(start_s, &against), cause.is_empty()) {
            (Some(push), true) => format!(": {push}"),
            (Some(push), false) => format!(": {push}; else {cause}"),
            (None, true) => cause,
            (None, false) => format!(": {cause}"),
        };
        let text = format!(
            "the altitude loop's command was at its {which} for {held_s:.3} s from \
             t = {start_s:.3} s, and the altitude error reached {:.3} m{cause}",
            self.peaks.altitude_error_m,
        );
        Some((text, rotors_named))
    }

    /// The first `[[disturbance]]` acting at `time_s` with a force that has a component
    /// along `direction` (world axes), named with it: a sideways push is not why a UAV
    /// falls.
    fn disturbance_at(&self, time_s: f64, direction: &Vector3<f64>) -> Option<String> {
        let step = step_of(time_s, self.step_s);
        let file = &self.scenario.file.disturbance;
        let along = |set: &super::scenario::DisturbanceSettings| {
            Vector3::from(set.force_n).dot(direction) > 0.0
        };
        let (i, d) = (self.disturbances.iter().zip(file).enumerate())
            .find(|(_, (d, set))| d.acts_at(step) && along(set))
            .map(|(i, (_, set))| (i, set))?;
        let [fx, fy, fz] = d.force_n.map(number);
        Some(format!(
            "disturbance[{i}] was pushing the UAV then, with force ({fx}, {fy}, {fz}) N \
             (world axes): more than the loop's limits let it answer"
        ))
    }

    /// How long the run's rotors were at their speed limits (s), in `saturation_s`.
    fn saturated_s(&self) -> f64 {
        self.saturated_steps.min(self.step) as f64 * self.step_s
    }

    /// The warning of a run whose rotors were at their speed limits for
    /// [`SATURATION_WARNING_S`] or more: the controller's input was not all given.
    fn rotor_saturation_warning(&self) -> Option<String> {
        let saturated_s = self.saturated_s();
        let first_s = self.first_saturated_s?;
        (saturated_s >= SATURATION_WARNING_S).then(|| {
            format!(
                "the rotors were at their speed limits for {saturated_s:.3} s in all, first \
                 at t = {first_s:.3} s (saturation_s), so the controller's thrust and \
                 torques were not all given: {}",
                self.saturation_remedy(first_s)
            )
        })
    }

    /// What to do about rotors at their speed limits from `t` (s): with a rotor failed by
    /// then, the others carry its share; with little thrust above the weight carried
    /// then, the load or the vehicle; else the allocation or the gains.
    fn saturation_remedy(&self, t: f64) -> String {
        let failed = (self
            .failure_step
            .zip(self.scenario.file.rotor_failure.as_ref()))
        .filter(|(step, _)| (*step as f64) * self.step_s <= t + 0.5 * self.step_s);
        if let Some((_, f)) = failed {
            let told = match f.allocator_informed {
                true => "",
                false => {
                    ", and the allocator, not told (allocator_informed = false), \
                         still counts on it"
                }
            };
            return format!(
                "rotor {} failed at t = {} s (rotor_failure): the others carry its share \
                 at their limits{told}",
                f.rotor,
                number(f.at_s)
            );
        }
        let weight_n = self.carried_n[usize::from(self.payload_held_at(t))];
        let most_n = self.scenario.vehicle.max_thrust_N();
        if most_n < THIN_THRUST_MARGIN * weight_n {
            return format!(
                "the rotors' most thrust, {most_n:.1} N, is only {:.0} % above the \
                 {weight_n:.1} N weight carried: lighten the load, or fly a vehicle with \
                 more thrust",
                100.0 * (most_n / weight_n - 1.0)
            );
        }
        ROTOR_SATURATION_REMEDY.into()
    }

    /// Whether the payload is held at `t` (s): grasped at or before it, not yet let go.
    fn payload_held_at(&self, t: f64) -> bool {
        let step = (t / self.step_s).round() as u64;
        self.payload_steps
            .is_some_and(|(attach, release)| (attach..release).contains(&step))
    }

    /// The warning of a servo at a joint's effort limit for
    /// [`SATURATION_WARNING_S`] or more: the arm did not follow its trajectory.
    fn servo_warning(&self) -> Option<String> {
        let w = &self.servo_watch;
        let saturated_s =
            (w.saturated_ticks * self.control_every).min(self.step) as f64 * self.step_s;
        let (t, j) = w.first_saturated?;
        if saturated_s < SATURATION_WARNING_S {
            return None;
        }
        let (limit, unit) = self.effort_limits[j];
        let lag = match (w.peak_error_rad > 0.0, w.peak_error_m > 0.0) {
            (true, true) => format!(
                "{:.3}° and {:.4} m",
                w.peak_error_rad.to_degrees(),
                w.peak_error_m
            ),
            (false, true) => format!("{:.4} m", w.peak_error_m),
            _ => format!("{:.3}°", w.peak_error_rad.to_degrees()),
        };
        // Torques of the caller's are clamped as the servo's are: theirs to lower, then.
        let commanded =
            (self.inputs.iter()).any(|i| matches!(i.input, Input::JointTorques(Some(_))));
        let remedy = match commanded {
            true => {
                "the joint torque commands (set_joint_torque_command) asked for more than \
                     the joints have, or the servo did between them"
            }
            false => {
                "the joints cannot drive this motion (raise their URDF effort limits, or \
                      slow the trajectory)"
            }
        };
        Some(format!(
            "the arm's servo was at a joint's effort limit for {saturated_s:.3} s in all, first joint \
             '{}' ({} {unit}) at t = {t:.3} s, and lagged its trajectory by up to {lag}: {remedy}",
            self.log.joint_names[j],
            number(limit),
        ))
    }

    /// The warning of a joint that went past its URDF position limits
    /// ([`RangeWatch`]), in degrees for a revolute joint and metres for a prismatic one.
    fn range_warning(&self) -> Option<String> {
        let w = &self.range_watch;
        if w.excess <= 0.0 {
            return None;
        }
        let (lower, upper, linear) = self.position_limits[w.joint];
        let (unit, scale) = if linear {
            ("m", 1.0)
        } else {
            ("°", 1f64.to_degrees())
        };
        Some(format!(
            "joint '{}' went past its position limits [{}, {}] {unit} to {:.4} {unit} at \
             t = {:.3} s (at the log samples){}",
            self.log.joint_names[w.joint],
            number(lower * scale),
            number(upper * scale),
            w.position * scale,
            w.time_s,
            match self.scenario.file.servo.joint_stops {
                true =>
                    ", into its stop: a servo arm's stops are a stiff spring and damper, \
                         and that load or impact pressed it this far",
                false => ": nothing stops it there (servo.joint_stops = false)",
            },
        ))
    }

    /// Appends the current state to the log.
    fn record(&mut self) -> Result<(), SimError> {
        let k = self.kinematics();
        let t = self.time_s();
        let wrench = self.arm_wrench_now()?;
        let external = self.external_wrench_now();
        let drag = self.drag_force_now();
        let (status, saturated) = self.allocation_now();
        let log = &mut self.log;
        log.step.push(self.step);
        log.time_s.push(t);
        log.position_m.push(k.position_m.into());
        log.velocity_m_s.push(k.velocity_m_s.into());
        log.attitude_rad.push(k.attitude_rad.into());
        log.angular_velocity_rad_s
            .push(k.angular_velocity_rad_s.into());
        log.quaternion_xyzw.push(k.quaternion_xyzw);
        match (&self.plant, &self.trajectory) {
            (Plant::Coupled(p), _) if p.arm_joint_count() > 0 => {
                log.joint_position_rad.extend_from_slice(&self.state.q[7..]);
                log.joint_velocity_rad_s
                    .extend_from_slice(&self.state.v[6..]);
            }
            (Plant::UavOnly(_), Some(traj)) => {
                traj.sample(t, &mut self.joint_q, &mut self.joint_v, &mut self.joint_a);
                log.joint_position_rad.extend_from_slice(&self.joint_q);
                log.joint_velocity_rad_s.extend_from_slice(&self.joint_v);
            }
            _ => {}
        }
        log.joint_torque_n_m.extend_from_slice(&self.joint_torque);
        let rotors = self.plant.rotors();
        rotors.speeds_now(&self.state.x, &mut self.speeds);
        log.rotor_speed_rad_s.extend_from_slice(&self.speeds);
        for (r, w) in rotors.vehicle.rotors().iter().zip(&self.speeds) {
            log.rotor_thrust_n.push(r.thrust_N(*w));
        }
        log.reaction_force_n.push(wrench.force.into());
        log.reaction_torque_n_m.push(wrench.torque.into());
        log.external_force_n.push(external.force.into());
        log.external_torque_n_m.push(external.torque.into());
        log.drag_force_n.push(drag.into());
        log.control_u.push(self.u.into());
        log.allocation_status.push(status);
        log.saturated_rotors.push(saturated);
        self.watch_efforts(t);
        self.watch_ranges(t);
        self.watch_speeds(t);
        Ok(())
    }

    /// Counts a step at which a servo arm's stop held a joint ([`StopWatch`]).
    fn watch_stops(&mut self) {
        let Plant::Coupled(p) = &self.plant else {
            return;
        };
        let ArmDrive::Servo { stops, .. } = &p.arm else {
            return;
        };
        let (q, v) = (&self.state.q, &self.state.v);
        let mut held = false;
        let pushes = JointStop::pushes(stops, q, v);
        for (j, (pushed, (stop, &(effort, _)))) in pushes
            .zip(stops.iter().zip(&self.effort_limits))
            .enumerate()
        {
            let Some(pushed) = pushed else {
                continue;
            };
            let holds = match effort.is_finite() {
                true => pushed.abs() > STOP_HOLD_SHARE * effort,
                // Past its limit but let go (moving back out fast) is not held.
                false if pushed == 0.0 => false,
                false => {
                    let excess = past_limits(q[7 + j], stop.lower, stop.upper);
                    excess > limit_tolerance(stop.lower, stop.upper)
                }
            };
            if !holds {
                continue;
            }
            held = true;
            let now = self.time_of_step(self.step);
            let watch = &mut self.stop_watch;
            watch.first.get_or_insert((now, j));
            if pushed.abs() > watch.peak.0.abs() {
                let limit = if pushed < 0.0 { stop.upper } else { stop.lower };
                watch.peak = (pushed, j, limit);
            }
        }
        if held {
            self.stop_watch.held_steps += 1;
        }
    }

    /// How long a servo arm's joints were held by their stops (s), in `stop_held_s`.
    fn stop_held_s(&self) -> f64 {
        self.stop_watch.held_steps as f64 * self.step_s
    }

    /// The warning of a servo arm whose joints were held by their stops for
    /// [`SATURATION_WARNING_S`] or more in all.
    fn stop_warning(&self) -> Option<String> {
        let w = &self.stop_watch;
        let held_s = self.stop_held_s();
        let (first_s, first) = w.first?;
        if held_s < SATURATION_WARNING_S {
            return None;
        }
        let (pushed, j, limit) = w.peak;
        let (_, unit) = self.effort_limits[j];
        let scale = match self.position_limits[j].2 {
            true => ("m", 1.0),
            false => ("°", 1f64.to_degrees()),
        };
        Some(format!(
            "the arm's joints were held by their stops (at their URDF position limits) for \
             {held_s:.3} s in all (stop_held_s), first joint '{}' at t = {first_s:.3} s; the most a stop \
             pushed was {:.3} {unit}, joint '{}' at {} {}: the servo cannot keep the arm \
             within its limits on this trajectory (raise the joints' effort limits, or \
             change the trajectory)",
            self.log.joint_names[first],
            pushed.abs(),
            self.log.joint_names[j],
            number(limit * scale.1),
            scale.0,
        ))
    }

    /// Keeps the logged joint position (just recorded) farthest past its URDF limits: a
    /// servo arm that cannot hold its trajectory presses into its stops, a load or an
    /// impact that far (a prescribed trajectory is checked against them when it is built).
    fn watch_ranges(&mut self, t: f64) {
        let nj = self.log.joint_count();
        let logged = &self.log.joint_position_rad;
        let Some(q) = logged.get(logged.len().saturating_sub(nj)..) else {
            return;
        };
        for (j, (&x, &(lower, upper, _))) in q.iter().zip(&self.position_limits).enumerate() {
            let excess = past_limits(x, lower, upper);
            if excess > limit_tolerance(lower, upper) && excess > self.range_watch.excess {
                self.range_watch = RangeWatch {
                    excess,
                    joint: j,
                    position: x,
                    time_s: t,
                };
            }
        }
    }

    /// Keeps the logged joint velocity (just recorded) farthest past its URDF velocity
    /// limit ([`SpeedWatch`]).
    fn watch_speeds(&mut self, t: f64) {
        let nj = self.log.joint_count();
        let logged = &self.log.joint_velocity_rad_s;
        let Some(v) = logged.get(logged.len().saturating_sub(nj)..) else {
            return;
        };
        for (j, (&speed, &limit)) in v.iter().zip(&self.speed_limits).enumerate() {
            // An infinite limit (none) gives −1.
            let share = speed.abs() / limit - 1.0;
            if share > SPEED_TOLERANCE && share > self.speed_watch.share {
                self.speed_watch = SpeedWatch {
                    share,
                    joint: j,
                    speed,
                    time_s: t,
                    commanded: self.joint_command.is_some(),
                };
            }
        }
    }

    /// The warning of a joint that went past its URDF velocity limit ([`SpeedWatch`]).
    fn speed_warning(&self) -> Option<String> {
        let w = &self.speed_watch;
        if w.share <= 0.0 {
            return None;
        }
        let unit = if self.position_limits[w.joint].2 {
            "m/s"
        } else {
            "rad/s"
        };
        let driven = match w.commanded {
            true => "the arm under the joint torque commands",
            false => "the arm under its servo",
        };
        Some(format!(
            "joint '{}' reached {:.3} {unit} at t = {:.3} s, {:.0} % past its URDF velocity \
             limit {} {unit} (at the log samples): nothing in the simulation bounds a \
             joint's speed ({driven})",
            self.log.joint_names[w.joint],
            w.speed.abs(),
            w.time_s,
            100.0 * w.share,
            number(self.speed_limits[w.joint]),
        ))
    }

    /// Summary of the run so far.
    pub fn summary(&self) -> RunSummary {
        let (p0, peaks) = (self.start_position, &self.peaks);
        let now = self.kinematics();
        let last = now.position_m;
        let duration_s = self.time_s();
        let s = &self.scenario.file.simulation;
        RunSummary {
            scenario: self.scenario.file.name.clone(),
            model: self.kind.name().into(),
            uav_model: self.uav_model_name().into(),
            allocator: self.allocator_name().into(),
            arm_drive: self.arm_drive_name().into(),
            compensation: s.compensation.name().into(),
            duration_s,
            step_s: self.step_s,
            steps: self.step,
            final_lateral_m: last[1] - p0.y,
            peak_lateral_m: peaks.lateral_m,
            final_horizontal_m: ((last[0] - p0.x).powi(2) + (last[1] - p0.y).powi(2)).sqrt(),
            final_displacement_m: (last - p0).into(),
            final_velocity_m_s: now.velocity_m_s.into(),
            peak_roll_deg: peaks.roll_rad.to_degrees(),
            peak_pitch_deg: peaks.pitch_rad.to_degrees(),
            peak_tilt_deg: (2.0 * peaks.half_tilt_sin_sq.sqrt().min(1.0).asin()).to_degrees(),
            peak_altitude_error_m: peaks.altitude_error_m,
            peak_rotor_use: peaks.rotor_use,
            saturation_s: self.saturated_s(),
            servo_saturation_s: (self.servo_watch.saturated_ticks * self.control_every)
                .min(self.step) as f64
                * self.step_s,
            peak_servo_error_deg: self.servo_watch.peak_error_rad.to_degrees(),
            peak_servo_error_m: self.servo_watch.peak_error_m,
            stop_held_s: self.stop_held_s(),
            peak_effort_use: self.effort_watch.peak_use,
            warnings: self.warnings(),
            wall_s: self.wall_s,
            realtime_factor: if self.wall_s > 0.0 {
                duration_s / self.wall_s
            } else {
                f64::INFINITY
            },
            events: self.scheduled_events(),
            diverged: (self.divergence()).map(|(time_s, reason)| Divergence {
                time_s,
                reason: reason.to_string(),
            }),
        }
    }

    /// The scenario's disturbances a user would not see act: one that starts and ends on
    /// the same step (never applied), one of zero force and torque (applied, and does
    /// nothing), and one between two log samples (applied, and never logged: its impulse
    /// shows only in the motion). One that starts after the run's end is warned of with
    /// the other events.
    fn unseen_disturbance_warnings(&self) -> Vec<String> {
        let spans = self
            .disturbances
            .iter()
            .zip(&self.scenario.file.disturbance);
        let mut warnings = Vec::new();
        for (i, (d, set)) in spans.enumerate() {
            let span = match set.until_s {
                Some(until) => format!(
                    "from_s = {} s, until_s = {} s",
                    number(set.from_s),
                    number(until)
                ),
                None => format!("from_s = {} s", number(set.from_s)),
            };
            let why = if d.from >= self.total_steps {
                continue;
            } else if d.is_empty() {
                format!(
                    "starts and ends on the same step of {} s (simulation.step_s; times round \
                     to the nearest): it is never applied",
                    number(self.step_s)
                )
            } else if d.wrench_W == Force::zero() {
                "has neither force nor torque: it does nothing".to_string()
            } else if !self.logs_a_step_of(d) {
                format!(
                    "falls between two log samples (every {} s, simulation.log_rate_hz): the \
                     run applies it, the log never shows it",
                    number(self.log_every as f64 * self.step_s)
                )
            } else {
                continue;
            };
            warnings.push(format!("disturbance[{i}] ({span}) {why}"));
        }
        warnings
    }

    /// Whether a log sample shows `d`: one at a step it acts on, or the run's last (which
    /// shows the last step's wrench).
    fn logs_a_step_of(&self, d: &Disturbance) -> bool {
        let end = d.until.unwrap_or(self.total_steps).min(self.total_steps);
        let first_sample = d.from.div_ceil(self.log_every) * self.log_every;
        first_sample < end || end == self.total_steps
    }

    /// The summary's `uav_model`.
    fn uav_model_name(&self) -> &'static str {
        match (self.kind, self.scenario.file.simulation.uav_model) {
            (ModelKind::Coupled, _) => "multibody",
            (_, UavModelKind::Nonlinear) => "nonlinear",
            (_, UavModelKind::Paper) => "paper",
        }
    }

    /// The summary's `allocator`.
    fn allocator_name(&self) -> &'static str {
        match self.scenario.file.allocator {
            AllocatorChoice::PseudoInverse => "pseudo_inverse",
            AllocatorChoice::Qp(_) => "qp",
        }
    }

    /// The summary's `arm_drive`.
    fn arm_drive_name(&self) -> &'static str {
        let drive = self.scenario.file.simulation.arm_drive;
        match (&self.trajectory, self.kind, drive) {
            (None, _, _) => "none",
            (Some(_), ModelKind::Coupled, ArmDriveKind::Servo) => "servo",
            (Some(_), _, _) => "prescribed",
        }
    }

    /// What a run of this simulation will do, known before it runs: its model and
    /// choices, its length and rates, its scheduled events (each marked with whether
    /// the run has reached it) and the warnings its settings and schedule give
    /// (`inspect` of a scenario prints it).
    pub fn plan(&self) -> RunPlan {
        let s = &self.scenario.file.simulation;
        RunPlan {
            scenario: self.scenario.file.name.clone(),
            model: self.kind.name().into(),
            uav_model: self.uav_model_name().into(),
            allocator: self.allocator_name().into(),
            arm_drive: self.arm_drive_name().into(),
            compensation: s.compensation.name().into(),
            duration_s: self.planned_s(),
            step_s: self.step_s,
            steps: self.total_steps,
            control_rate_hz: s.control_rate_hz,
            log_rate_hz: s.log_rate_hz,
            log_samples: self.planned_log_samples(),
            wind_m_s: self.scenario.file.wind_m_s(),
            events: self.scheduled_events(),
            warnings: [self.setting_warnings.clone(), self.schedule_warnings()].concat(),
        }
    }

    /// The scheduled events with the steps they fall on (as `events` applies them), in
    /// time order, each marked with whether the run has reached it.
    fn scheduled_events(&self) -> Vec<RunEvent> {
        let file = &self.scenario.file;
        let mut scheduled: Vec<(String, String, u64)> = Vec::new();
        if let (Some(f), Some(step)) = (&file.rotor_failure, self.failure_step) {
            let what = format!("rotor {} fails", f.rotor);
            scheduled.push(("rotor_failure.at_s".into(), what, step));
        }
        if let (Some(p), Some((attach, release))) = (&file.payload, self.payload_steps) {
            let grasp = format!("payload ({} kg) grasped", number(p.mass_kg));
            scheduled.push(("payload.attach_at_s".into(), grasp, attach));
            if p.release_at_s.is_some() {
                let released = "payload released".into();
                scheduled.push(("payload.release_at_s".into(), released, release));
            }
        }
        // One that starts and ends on the same step is not applied: no event.
        let spans = self.disturbances.iter().zip(&file.disturbance).enumerate();
        for (i, (span, d)) in spans.filter(|(_, (span, _))| !span.is_empty()) {
            let [fx, fy, fz] = d.force_n.map(number);
            let torque = match d.torque_n_m.map(number) {
                _ if d.torque_n_m == [0.0; 3] => String::new(),
                [tx, ty, tz] => format!(", torque ({tx}, {ty}, {tz}) N·m"),
            };
            let what = match d.shape {
                DisturbanceShape::Constant => {
                    format!(
                        "disturbance {i} starts: force ({fx}, {fy}, {fz}) N{torque}, world axes"
                    )
                }
                DisturbanceShape::OneMinusCosine => format!(
                    "disturbance {i} starts: a 1 − cos gust to force ({fx}, {fy}, {fz}) \
                     N{torque} at its middle, world axes"
                ),
            };
            scheduled.push((format!("disturbance[{i}].from_s"), what, span.from));
            if let Some(until) = span.until {
                let ends = format!("disturbance {i} ends");
                scheduled.push((format!("disturbance[{i}].until_s"), ends, until));
            }
        }
        // Stable: events on the same step keep the order `events` applies them in.
        scheduled.sort_by_key(|(_, _, step)| *step);
        let event = |(field, what, step): (String, String, u64)| RunEvent {
            field,
            what,
            time_s: self.time_of_step(step),
            happened: step < self.events_applied,
        };
        scheduled.into_iter().map(event).collect()
    }

    /// The coupled model of this scenario (for visualisation of any model kind).
    pub fn visual_model(&self) -> Result<Model, SimError> {
        Ok(coupled_model(&self.scenario, 0.0)?)
    }
}

/// The name of coordinate `index` of the configuration (`"q"`) or of the velocity or its
/// rate (`"v"`, `"dv"`) of `model`: `base_link_free.qw`, `joint1`, …
pub(super) fn multibody_coordinate(model: &Model, quantity: &str, index: usize) -> Option<String> {
    match quantity {
        "q" => model.configuration_names().get(index).cloned(),
        "v" | "dv" => model.velocity_names().get(index).cloned(),
        _ => None,
    }
}

/// The UAV's kinematics in `state` on configuration space `space`.
fn uav_kinematics(space: &Space, state: &State) -> UavKinematics {
    let (q, v) = (&state.q, &state.v);
    match space {
        Space::Multibody(_) => UavKinematics::from_free_joint(q, v),
        Space::Euclidean(_) => {
            let rpy = Vector3::new(q[3], q[4], q[5]);
            let R = rotation_from_euler_zyx(&rpy);
            let quat = matrix_to_quaternion(&R);
            UavKinematics {
                position_m: Vector3::new(q[0], q[1], q[2]),
                velocity_m_s: Vector3::new(v[0], v[1], v[2]),
                attitude_rad: rpy,
                attitude_rate_rad_s: Vector3::new(v[3], v[4], v[5]),
                angular_velocity_rad_s: Vector3::new(v[3], v[4], v[5]),
                quaternion_xyzw: quat,
            }
        }
    }
}

/// Every number of `initial`'s UAV fields is finite, and a paper-model start's pitch is
/// away from gimbal lock.
fn check_initial_state(sc: &Scenario) -> Result<(), SimError> {
    check_paper_attitude(sc)?;
    let i = &sc.file.initial;
    let fields = [
        ("initial.position_m", Some(i.position_m)),
        ("initial.velocity_m_s", i.velocity_m_s),
        ("initial.attitude_deg", i.attitude_deg),
        ("initial.angular_velocity_deg_s", i.angular_velocity_deg_s),
    ];
    for (name, values) in fields {
        let values = values.unwrap_or_default();
        if let Some(k) = values.iter().position(|x| !x.is_finite()) {
            let message = format!("{name}[{k}] = {}: must be finite", values[k]);
            return Err(invalid(sc, message));
        }
    }
    Ok(())
}

/// The paper's UAV equations keep roll, pitch and yaw, whose rates grow without bound as
/// the pitch nears ±90° (gimbal lock): a start there would diverge at its first step.
/// They also hold at heading 0 only: their translation leaves yaw out.
fn check_paper_attitude(sc: &Scenario) -> Result<(), SimError> {
    const MAX_PITCH_DEG: f64 = 85.0;
    let s = &sc.file.simulation;
    let paper = s.uav_model == UavModelKind::Paper && s.model == ModelKind::Decoupled;
    let refused = |k: usize, value: f64, why: &str| {
        let message =
            format!("initial.attitude_deg[{k}] = {value}: the paper's UAV equations {why}");
        Err(invalid(sc, message))
    };
    match sc.file.initial.attitude_deg {
        Some(a) if paper && a[1].abs() >= MAX_PITCH_DEG => refused(
            1,
            a[1],
            &format!("(Euler angles) take a pitch within ±{MAX_PITCH_DEG}° (their rates are singular at ±90°)"),
        ),
        Some(a) if paper && a[2] != 0.0 => refused(
            2,
            a[2],
            "hold at heading 0 (they leave yaw out of the translation); use uav_model = \"nonlinear\" to turn",
        ),
        _ => Ok(()),
    }
}

/// Writes `initial`'s velocity, attitude and angular velocity into the UAV part of
/// `state`: the free joint's quaternion and body-axes velocity `(ω_B, v_B)`, or the paper
/// model's roll, pitch, yaw and their rates.
fn set_initial_motion(initial: &InitialState, space: &Space, state: &mut State) {
    let rpy = Vector3::from(initial.attitude_deg.unwrap_or_default()).map(f64::to_radians);
    let w_B =
        Vector3::from(initial.angular_velocity_deg_s.unwrap_or_default()).map(f64::to_radians);
    let v_W = Vector3::from(initial.velocity_m_s.unwrap_or_default());
    let (q, v) = (&mut state.q, &mut state.v);
    match space {
        Space::Multibody(_) => {
            let R = rotation_from_euler_zyx(&rpy);
            if initial.attitude_deg.is_some() {
                q[3..7].copy_from_slice(&matrix_to_quaternion(&R));
            }
            v[..3].copy_from_slice(w_B.as_slice());
            v[3..6].copy_from_slice((R.transpose() * v_W).as_slice());
        }
        Space::Euclidean(_) => {
            q[3..6].copy_from_slice(rpy.as_slice());
            v[..3].copy_from_slice(v_W.as_slice());
            v[3..6].copy_from_slice(euler_rates(&rpy, &w_B).as_slice());
        }
    }
}

/// Servo gains `(kp, kd)` per arm joint from the joint-space inertia at the start.
fn servo_gains(
    sc: &Scenario,
    model: &Model,
    arm_start: &[f64],
) -> Result<Vec<(f64, f64)>, SimError> {
    let servo = &sc.file.servo;
    let positive = |v: f64| v.is_finite() && v > 0.0;
    if !(positive(servo.bandwidth_rad_s) && positive(servo.damping_ratio)) {
        return Err(invalid(
            sc,
            format!(
                "servo: bandwidth_rad_s = {} and damping_ratio = {} must be positive",
                servo.bandwidth_rad_s, servo.damping_ratio
            ),
        ));
    }
    let mut data = crate::data::Data::new(model);
    let mut q = model.neutral_configuration();
    q[7..].copy_from_slice(arm_start);
    let M = crate::algorithms::crba(model, &mut data, &q);
    let w = servo.bandwidth_rad_s;
    Ok((6..model.nv)
        .map(|k| (w * w * M[(k, k)], 2.0 * servo.damping_ratio * w * M[(k, k)]))
        .collect())
}

/// A stop's natural period in simulation steps: RK4 follows a contact over twenty steps
/// closely (ω·dt ≈ 0.31), and a stop no stiffer than the step resolves is as hard as
/// this integration allows (Drake's discrete joint limits are a penalty sized by the
/// time step too).
const STOP_PERIOD_STEPS: f64 = 20.0;

/// A stop at each arm joint's URDF position limits ([`JointStop`]) of period
/// [`STOP_PERIOD_STEPS`] steps, for the joint's effective inertia: what a unit torque on
/// it alone accelerates, the UAV and the other joints free (`1 / (M⁻¹)_jj`), the least
/// of it at the start and with any one joint at one of its limits, where a stop acts. A
/// lighter joint than its stop was made for sees a stiffer, overdamped stop, which RK4
/// holds to about four times lighter; a payload only makes the joint heavier.
fn joint_stops(model: &Model, arm_start: &[f64], step_s: f64) -> Vec<JointStop> {
    let mut data = crate::data::Data::new(model);
    let mut q = model.neutral_configuration();
    q[7..].copy_from_slice(arm_start);
    let nj = arm_start.len();
    let mut least = vec![f64::INFINITY; nj];
    let mut weigh = |q: &[f64]| {
        let M = crate::algorithms::crba(model, &mut data, q);
        // A model that builds has a positive definite mass matrix; without one the stops
        // take the diagonal (never reached: the run's own solve fails first).
        let inverse = M.clone().cholesky().map(|c| c.inverse());
        for (j, least) in least.iter_mut().enumerate() {
            let inertia = match &inverse {
                Some(inverse) => 1.0 / inverse[(6 + j, 6 + j)],
                None => M[(6 + j, 6 + j)],
            };
            *least = least.min(inertia);
        }
    };
    weigh(&q);
    for j in 0..nj {
        let limits = &model.joints[1 + j].limits;
        for at in [limits.lower, limits.upper]
            .into_iter()
            .filter(|x| x.is_finite())
        {
            let mut at_limit = q.clone();
            at_limit[7 + j] = at;
            weigh(&at_limit);
        }
    }
    (model.joints[1..].iter().zip(least))
        .map(|(joint, inertia)| {
            let l = &joint.limits;
            JointStop::new(l.lower, l.upper, inertia, STOP_PERIOD_STEPS * step_s)
        })
        .collect()
}

fn format_point(p: &Vector3<f64>) -> String {
    format!("[{:.3}, {:.3}, {:.3}]", p.x, p.y, p.z)
}

/// A model of the UAV body alone (the arm's fixed parts merged), for stage B's manifold.
fn single_body_model(models: &[Model; 2]) -> Result<Model, SimError> {
    let mut b = ModelBuilder::new("uav");
    let body = &models[0].bodies[0];
    b.add_body(
        &body.name,
        None,
        &models[0].joints[0].name,
        JointKind::Free,
        Transform::identity(),
        body.inertia,
        JointLimits::unlimited(),
    )
    .and_then(|_| b.build())
    .map_err(|e| SimError::Invalid {
        source_name: models[0].name.clone(),
        message: e.to_string(),
    })
}

/// The error for a run whose preallocated record (`what`: `samples` samples of
/// `bytes_per_sample` bytes) does not fit in memory; `remedy` names the settings that
/// shrink it.
fn too_long(
    sc: &Scenario,
    what: &str,
    samples: usize,
    bytes_per_sample: usize,
    remedy: &str,
) -> SimError {
    let gib = samples as f64 * bytes_per_sample as f64 / f64::from(1u32 << 30);
    invalid(
        sc,
        format!(
            "simulation.duration_s = {}: {what} needs {samples} samples ({gib:.3e} GiB), \
             more memory than this machine gives; shorten the run or {remedy}",
            sc.file.simulation.duration_s
        ),
    )
}

/// Stage A of the paper's decoupled model (see [`StageA`]), with its memory reserved.
fn stage_a(
    sc: &Scenario,
    models: &[Model; 2],
    trajectory: JointTrajectory,
    step_s: f64,
    total_steps: u64,
) -> Result<ArmLoad, SimError> {
    let nj = trajectory.joint_count();
    let payload = sc.file.payload.clone();
    StageA::new(
        &sc.vehicle,
        models,
        trajectory,
        payload,
        step_s,
        total_steps,
    )
    .map(|stage| ArmLoad::Recorded(Box::new(stage)))
    .map_err(|_| {
        let record = "the decoupled model's record of the arm (stage A)";
        let samples = StageA::sample_count(total_steps);
        let remedy = "lengthen simulation.step_s";
        too_long(sc, record, samples, StageA::bytes_per_sample(nj), remedy)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::joint::AngleAnchor;

    /// A servo-driven arm on the free base takes the lean calls: the simulation's steps
    /// reach its plant's `begin_step` (through `Plant`), so that every arm link's angle
    /// is anchored at the step's first stage.
    #[test]
    fn a_servo_arms_steps_anchor_its_joint_angles() {
        let servo = (
            "simulation.arm_drive".to_string(),
            toml::Value::from("servo"),
        );
        let sc = Scenario::builtin("pick-place")
            .unwrap()
            .with_overrides(&[servo])
            .unwrap();
        let mut sim = Simulation::new(&sc).unwrap();
        sim.step_n(5).unwrap();
        let Plant::Coupled(plant) = &sim.plant else {
            panic!("the coupled plant");
        };
        let anchors = &plant.data.angle_anchor[1..];
        assert_eq!(anchors.len(), 3);
        // `AngleAnchor::NONE` is NaN throughout (and so unequal even to itself).
        let set = |a: &AngleAnchor| a.sin_cos_of_anchor().0.is_finite();
        assert!(anchors.iter().all(set), "{anchors:?}");
    }
}
