//! Scenario files (TOML): what to simulate, with which vehicle, arm, gains and options.
//!
//! A scenario names its vehicle file and arm URDF by path relative to itself. Shipped
//! scenarios are embedded (see [`crate::assets`]) and load by name: `pick-place`,
//! `swing-1dof`, `hover`, `rotor-failure`. Any field can be overridden by its dotted key
//! (`simulation.step_s`, `payload.mass_kg`, …) before the scenario is built.

use crate::assets;
use crate::control::FlightControllerConfig;
use crate::model::{ModelError, UrdfSource};
use crate::trajectory::SegmentSpec;
use crate::vehicle::{AllocatorChoice, Vehicle, VehicleError};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use thiserror::Error;

/// Why a scenario could not be loaded.
#[derive(Debug, Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read scenario '{path}': {message}")]
    Io { path: String, message: String },
    /// TOML syntax, unknown key or wrong type; toml's message gives line, column and key.
    #[error("scenario '{source_name}': {message}")]
    Parse {
        source_name: String,
        message: String,
    },
    /// No shipped scenario of that name.
    #[error("no shipped scenario named '{name}' (shipped: {known})")]
    UnknownScenario { name: String, known: String },
    /// A field has a value that cannot work.
    #[error("scenario '{source_name}': {field} = {value}: {reason}")]
    InvalidField {
        source_name: String,
        field: String,
        value: String,
        reason: String,
    },
    /// An override names no field of the scenario, or has the wrong type.
    #[error("override '{key}': {reason}")]
    InvalidOverride { key: String, reason: String },
    /// The vehicle file is invalid.
    #[error("scenario '{source_name}': {error}")]
    Vehicle {
        source_name: String,
        error: VehicleError,
    },
    /// A URDF is invalid.
    #[error("scenario '{source_name}': {error}")]
    Model {
        source_name: String,
        error: ModelError,
    },
}

/// Which model of the arm–UAV interaction to simulate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// UAV and arm as one floating-base multibody system (the exact reference).
    #[default]
    Coupled,
    /// The paper's decoupled model: the arm on a sliding base, its reaction applied to the UAV.
    Decoupled,
    /// Decoupled with the arm folded into a time-varying composite rigid body.
    Corrected,
}

impl ModelKind {
    /// The name used in files, the CLI and summaries.
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Coupled => "coupled",
            ModelKind::Decoupled => "decoupled",
            ModelKind::Corrected => "corrected",
        }
    }
}

/// Equations of the UAV in the decoupled models (the coupled model is always the full
/// nonlinear multibody system).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum UavModelKind {
    /// Full nonlinear rigid body.
    #[default]
    Nonlinear,
    /// The paper's small-angle hover model, eq. (1).
    Paper,
}

/// How the arm joints are driven in the coupled model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ArmDriveKind {
    /// Exactly on the trajectory (hybrid dynamics).
    #[default]
    Prescribed,
    /// A PD servo with inverse-dynamics feed-forward and the URDF's effort limits.
    Servo,
}

/// What the flight controller does about the arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Compensation {
    /// The paper's controller: altitude and attitude only.
    #[default]
    None,
    /// Close the x/y position loop (`position-hold`, the CLI's spelling, is taken too).
    #[serde(alias = "position-hold")]
    PositionHold,
    /// Feed the arm's reaction wrench forward into U (`feed-forward` is taken too).
    #[serde(alias = "feed-forward")]
    FeedForward,
    /// Both (`both`, the CLI's short name, is taken too).
    #[serde(alias = "both")]
    FeedForwardAndPositionHold,
}

impl Compensation {
    /// The name used in files and summaries.
    pub fn name(self) -> &'static str {
        match self {
            Compensation::None => "none",
            Compensation::PositionHold => "position_hold",
            Compensation::FeedForward => "feed_forward",
            Compensation::FeedForwardAndPositionHold => "feed_forward_and_position_hold",
        }
    }
    /// Whether the x/y loop is closed.
    pub fn position_hold(self) -> bool {
        matches!(
            self,
            Compensation::PositionHold | Compensation::FeedForwardAndPositionHold
        )
    }
    /// Whether the reaction wrench is fed forward.
    pub fn feed_forward(self) -> bool {
        matches!(
            self,
            Compensation::FeedForward | Compensation::FeedForwardAndPositionHold
        )
    }
}

/// Time settings and model choices.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSettings {
    /// Simulated time (s).
    pub duration_s: f64,
    /// RK4 step (s). Default 0.001.
    #[serde(default = "default_step_s")]
    pub step_s: f64,
    /// Flight controller rate (Hz); its period must be a whole number of steps. Default 500.
    #[serde(default = "default_control_rate_hz")]
    pub control_rate_hz: f64,
    /// Log rate (Hz); its period must be a whole number of steps. Default 100. The log
    /// holds the initial state, one sample per period, and the final state (also when the
    /// period does not divide the duration).
    #[serde(default = "default_log_rate_hz")]
    pub log_rate_hz: f64,
    /// Interaction model. Default coupled.
    #[serde(default)]
    pub model: ModelKind,
    /// UAV equations of the decoupled models. Default nonlinear.
    #[serde(default)]
    pub uav_model: UavModelKind,
    /// Arm drive of the coupled model. Default prescribed.
    #[serde(default)]
    pub arm_drive: ArmDriveKind,
    /// Arm compensation by the flight controller. Default none.
    #[serde(default)]
    pub compensation: Compensation,
}

fn default_step_s() -> f64 {
    0.001
}
fn default_control_rate_hz() -> f64 {
    500.0
}
fn default_log_rate_hz() -> f64 {
    100.0
}

/// The state a scenario starts from (an equilibrium: see `Simulation::new`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// UAV CoM position in the world (m). Default the origin.
    #[serde(default)]
    pub position_m: [f64; 3],
    /// UAV CoM velocity in the world (m/s). Default at rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_m_s: Option<[f64; 3]>,
    /// UAV roll, pitch, yaw (deg, Z-Y-X). Default level, heading +x. The controller holds
    /// this yaw and levels roll and pitch: a tilted start is a disturbance it recovers
    /// from. The rotors start at hover speeds whatever the attitude.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub attitude_deg: Option<[f64; 3]>,
    /// UAV angular velocity in the body axes (deg/s). Default zero.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angular_velocity_deg_s: Option<[f64; 3]>,
    /// Arm joint angles (deg). Default zeros; the trajectory starts from them.
    #[serde(default)]
    pub joint_positions_deg: Option<Vec<f64>>,
    /// Arm joint positions in the joints' own units, rad or, for a prismatic joint, m
    /// (instead of `joint_positions_deg`, which only revolute joints take).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_positions: Option<Vec<f64>>,
}

/// The arm's trajectory, starting from the initial joint angles.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySettings {
    /// Moves and dwells, in order.
    #[serde(default)]
    pub segments: Vec<SegmentSpec>,
}

/// A payload grasped by the gripper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PayloadSettings {
    /// Mass (kg); 0 disables the payload.
    pub mass_kg: f64,
    /// Frame of the arm it attaches to. Default `gripper_tip`.
    #[serde(default = "default_payload_frame")]
    pub frame: String,
    /// When it is grasped (s).
    pub attach_at_s: f64,
    /// When it is released (s); never if absent.
    #[serde(default)]
    pub release_at_s: Option<f64>,
}

fn default_payload_frame() -> String {
    "gripper_tip".into()
}

/// Arm servo (arm_drive = servo): per-joint PD around inverse-dynamics feed-forward, with
/// gains `kp = ω² M_jj`, `kd = 2 ζ ω M_jj` from each joint's inertia `M_jj` at the start
/// configuration, so that light distal joints stay stable at the control rate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ServoSettings {
    /// Closed-loop bandwidth ω of each joint (rad/s). Default 30.
    #[serde(default = "default_servo_bandwidth")]
    pub bandwidth_rad_s: f64,
    /// Damping ratio ζ. Default 1 (critically damped).
    #[serde(default = "default_servo_damping")]
    pub damping_ratio: f64,
    /// Whether the joints are stopped at their URDF position limits
    /// ([`crate::sim::coupled::JointStop`]). Default true; false lets a joint the servo
    /// cannot hold pass them (and warns of it).
    #[serde(default = "default_true")]
    pub joint_stops: bool,
}

impl Default for ServoSettings {
    fn default() -> Self {
        Self {
            bandwidth_rad_s: default_servo_bandwidth(),
            damping_ratio: default_servo_damping(),
            joint_stops: true,
        }
    }
}
fn default_servo_bandwidth() -> f64 {
    30.0
}
fn default_servo_damping() -> f64 {
    1.0
}

/// A rotor that stops during the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RotorFailureSettings {
    /// Index of the rotor (0-based, order of the vehicle file).
    pub rotor: usize,
    /// When it fails (s).
    pub at_s: f64,
    /// Whether the allocator is told (its bounds updated). Default true.
    #[serde(default = "default_true")]
    pub allocator_informed: bool,
}

fn default_true() -> bool {
    true
}

/// A steady wind (`[wind]`): the air's velocity, which the airframe's drag acts against.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSettings {
    /// The air's velocity, world axes (m/s): `[5, 0, 0]` blows towards +x.
    pub velocity_m_s: [f64; 3],
}

/// A wrench from outside (wind, a gust, a push, a tether) on the UAV body over a span of
/// the run: what [`Simulation::set_external_wrench`](super::Simulation::set_external_wrench)
/// applies, scheduled in the file. World axes, at the airframe frame's origin; the
/// disturbances active at a step add up (and to the one set from Python).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSettings {
    /// Force, world axes (N). Default zero.
    #[serde(default)]
    pub force_n: [f64; 3],
    /// Torque, world axes (N·m). Default zero.
    #[serde(default)]
    pub torque_n_m: [f64; 3],
    /// When it starts (s; rounded to the nearest step, as every event). Default 0.
    #[serde(default)]
    pub from_s: f64,
    /// When it ends (s); none: it lasts to the end of the run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub until_s: Option<f64>,
    /// How it varies over its span. Default constant.
    #[serde(default, skip_serializing_if = "DisturbanceShape::is_constant")]
    pub shape: DisturbanceShape,
}

/// The time course of a [`DisturbanceSettings`] over its span, as a factor on its wrench.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceShape {
    /// The whole wrench from start to end (a step up and down).
    #[default]
    Constant,
    /// The discrete gust of the airworthiness codes: `½ (1 − cos(2π (t − from) / (until −
    /// from)))`, rising from zero to the whole wrench at the span's middle and back;
    /// needs `until_s`, two steps or more after `from_s`. Its impulse is half the
    /// constant one's.
    OneMinusCosine,
}

impl DisturbanceShape {
    fn is_constant(&self) -> bool {
        *self == DisturbanceShape::Constant
    }
}

/// When a run counts as diverged.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DivergenceLimits {
    /// Largest roll or pitch (deg) before the run stops as diverged. Default 80.
    #[serde(default = "default_max_tilt_deg")]
    pub max_tilt_deg: f64,
    /// Largest distance from the start position (m). Default 100.
    #[serde(default = "default_max_excursion_m")]
    pub max_excursion_m: f64,
}

impl Default for DivergenceLimits {
    fn default() -> Self {
        Self {
            max_tilt_deg: default_max_tilt_deg(),
            max_excursion_m: default_max_excursion_m(),
        }
    }
}
fn default_max_tilt_deg() -> f64 {
    80.0
}
fn default_max_excursion_m() -> f64 {
    100.0
}

fn default_mass_scale() -> f64 {
    1.0
}

fn is_one(x: &f64) -> bool {
    *x == 1.0
}

pub(crate) fn default_mount() -> [f64; 3] {
    [0.0, 0.0, -0.12]
}

/// The contents of a scenario file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Scenario name.
    pub name: String,
    /// What it shows.
    #[serde(default)]
    pub description: String,
    /// Vehicle file, relative to the scenario.
    pub vehicle: String,
    /// Settings of the vehicle file replaced for this scenario, by the file's own keys
    /// (`rotor_defaults.thrust_coefficient`, `name`): merged into its TOML before it is
    /// read, so that a sweep over a rotor coefficient needs no file per value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_overrides: Option<toml::Table>,
    /// Arm URDF, relative to the scenario; none for a bare UAV.
    #[serde(default)]
    pub arm: Option<String>,
    /// Position of the arm's root link in the UAV body frame (m). Default 0.12 m below the CoM.
    #[serde(default = "default_mount")]
    pub mount_xyz_m: [f64; 3],
    /// Factor on every arm link's mass and inertia (the same arm of a denser material), for
    /// a sweep over the arm's mass without a URDF per value. Default 1.
    #[serde(default = "default_mass_scale", skip_serializing_if = "is_one")]
    pub arm_mass_scale: f64,
    /// Time and model settings.
    pub simulation: SimulationSettings,
    /// Initial state.
    #[serde(default)]
    pub initial: InitialState,
    /// Arm trajectory.
    #[serde(default)]
    pub trajectory: TrajectorySettings,
    /// Payload grasped on the way.
    #[serde(default)]
    pub payload: Option<PayloadSettings>,
    /// Flight controller gains (defaults: DESIGN.md §5).
    #[serde(default)]
    pub controller: FlightControllerConfig,
    /// Thrust allocator. Default pseudo-inverse.
    #[serde(default)]
    pub allocator: AllocatorChoice,
    /// Arm servo gains.
    #[serde(default)]
    pub servo: ServoSettings,
    /// A rotor failure.
    #[serde(default)]
    pub rotor_failure: Option<RotorFailureSettings>,
    /// Wrenches from outside on the UAV, each over its span (`[[disturbance]]` tables).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub disturbance: Vec<DisturbanceSettings>,
    /// A steady wind, which the airframe feels through its drag (the vehicle file's
    /// `[drag]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<WindSettings>,
    /// Divergence limits.
    #[serde(default)]
    pub limits: DivergenceLimits,
}

/// Where a scenario's files come from.
#[derive(Clone, Debug, PartialEq)]
pub enum ScenarioOrigin {
    /// Embedded: path relative to `assets/`.
    Embedded(String),
    /// On disk.
    File(PathBuf),
}

/// A scenario with its vehicle and URDFs loaded and checked.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// The settings (after overrides).
    pub file: ScenarioFile,
    /// Name of its source, for messages.
    pub source_name: String,
    /// Where it came from (relative paths resolve against it).
    pub origin: ScenarioOrigin,
    /// The vehicle.
    pub vehicle: Vehicle,
    /// The airframe URDF.
    pub body_urdf: UrdfSource,
    /// The arm URDF, if any.
    pub arm_urdf: Option<UrdfSource>,
    /// Where the vehicle file was found.
    pub vehicle_origin: ScenarioOrigin,
    /// Where the arm URDF was found, if any.
    pub arm_origin: Option<ScenarioOrigin>,
    /// The texts of the user's files it was built from (the vehicle file, the airframe and
    /// arm URDFs), by their paths as [`Scenario::to_toml`] names them: a log records them,
    /// so that its run is made again from the same files ([`Scenario::from_record`]).
    /// Shipped assets are not among them (they are part of the program).
    pub source_files: SourceFiles,
    /// Texts read instead of the files at their paths (a scenario made again from a log's
    /// record), also after overrides.
    pinned_files: Arc<SourceFiles>,
}

/// Texts of files by path ([`Scenario::source_files`]).
pub type SourceFiles = BTreeMap<PathBuf, String>;

pub use crate::assets::SHIPPED_PREFIX;

/// The fields in which the settings table `given` (named `table`) differs from
/// `default`, each as `table.key = value` (a field `given` leaves unset as `= none`), in
/// key order, but for those named in `except`; empty when they are equal.
pub(crate) fn changed_fields<T: Serialize + PartialEq>(
    table: &str,
    given: &T,
    default: &T,
    except: &[&str],
) -> Vec<String> {
    let tables = (toml::Table::try_from(given), toml::Table::try_from(default));
    let (Ok(given_table), Ok(default_table)) = tables else {
        // Settings tables always serialize; were one not to, name the table whole.
        return if given == default {
            vec![]
        } else {
            vec![table.to_string()]
        };
    };
    let keys: std::collections::BTreeSet<&String> =
        given_table.keys().chain(default_table.keys()).collect();
    keys.into_iter()
        .filter(|k| !except.contains(&k.as_str()))
        .filter(|k| given_table.get(*k) != default_table.get(*k))
        .map(|k| match given_table.get(k) {
            Some(value) => format!("{table}.{k} = {value}"),
            None => format!("{table}.{k} = none"),
        })
        .collect()
}

impl ScenarioFile {
    /// The wind's velocity (`wind.velocity_m_s`, world axes, m/s); zero without a
    /// `[wind]`.
    pub fn wind_m_s(&self) -> [f64; 3] {
        self.wind.as_ref().map_or([0.0; 3], |w| w.velocity_m_s)
    }

    /// Parses scenario TOML; `source_name` names it in errors.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, ScenarioError> {
        if text.trim().is_empty() {
            return Err(ScenarioError::Parse {
                source_name: source_name.into(),
                message: "the file is empty".into(),
            });
        }
        if text.trim_start().starts_with('<') {
            return Err(ScenarioError::Parse {
                source_name: source_name.into(),
                message: "this is XML (a URDF?), not a scenario's TOML; a scenario names \
                          its arm's URDF with `arm = \"….urdf\"`"
                    .into(),
            });
        }
        toml::from_str(text).map_err(|e| ScenarioError::Parse {
            source_name: source_name.into(),
            message: match misplaced_key_hint(e.message()).or_else(|| single_header_hint(&e, text))
            {
                Some(hint) => plain_type_names(&format!("{e}{hint}")),
                None => plain_type_names(&e.to_string()),
            },
        })
    }

    /// Sets the field at dotted `key` (e.g. `simulation.step_s`) to `value`, checking
    /// that the key exists and the type fits.
    pub fn set(&mut self, key: &str, value: toml::Value) -> Result<(), ScenarioError> {
        self.set_all(&[(key.to_string(), value)])
    }

    /// [`ScenarioFile::set`] of each override in turn, except that a table the overrides
    /// start may be completed by the ones after it: `payload.mass_kg`, then
    /// `payload.attach_at_s`, … on a scenario without a payload. An error names the
    /// override that does not fit, or the one that started a table left incomplete.
    pub fn set_all(&mut self, overrides: &[(String, toml::Value)]) -> Result<(), ScenarioError> {
        let invalid = |key: &str, reason: String| ScenarioError::InvalidOverride {
            key: key.into(),
            reason,
        };
        let first_key = overrides.first().map_or("", |(k, _)| k.as_str());
        let mut root =
            toml::Value::try_from(&*self).map_err(|e| invalid(first_key, e.to_string()))?;
        // The tables the overrides started that still lack fields, each with the override
        // that started it. The scenario without them always parses (each was absent).
        let mut started: Vec<(String, &str)> = Vec::new();
        let mut updated = None;
        for (key, value) in overrides {
            if let Some(table) =
                insert_dotted(&mut root, key, value).map_err(|r| invalid(key, r))?
            {
                started.push((table, key));
            }
            let e = match ScenarioFile::deserialize(root.clone()) {
                Ok(file) => {
                    (updated, started) = (Some(file), Vec::new());
                    continue;
                }
                Err(e) => e,
            };
            // Outside the tables being filled, this override is at fault; inside them,
            // only a missing field waits for the overrides after it.
            let outside = without_tables(&root, started.iter().map(|(t, _)| t.as_str()));
            if let Err(outer) = ScenarioFile::deserialize(outside) {
                return Err(invalid(key, override_reason(outer.message(), value)));
            }
            if !e.message().contains("missing field") {
                return Err(invalid(key, override_reason(e.message(), value)));
            }
            // Another table's missing field may hide this override's error in its own.
            let own = started
                .iter()
                .position(|(t, _)| key == t || key.starts_with(&format!("{t}.")));
            if let Some(own) = own {
                let others = started.iter().enumerate().filter(|(j, _)| *j != own);
                let alone = without_tables(&root, others.map(|(_, (t, _))| t.as_str()));
                if let Err(e) = ScenarioFile::deserialize(alone) {
                    if !e.message().contains("missing field") {
                        return Err(invalid(key, override_reason(e.message(), value)));
                    }
                }
            }
        }
        if started.is_empty() {
            if let Some(file) = updated {
                *self = file;
            }
            return Ok(());
        }
        // A table left incomplete: the first whose fields alone do not parse.
        for (i, (table, key)) in started.iter().enumerate() {
            let others = started.iter().enumerate().filter(|(j, _)| *j != i);
            let alone = without_tables(&root, others.map(|(_, (t, _))| t.as_str()));
            if let Err(e) = ScenarioFile::deserialize(alone) {
                return Err(invalid(
                    key,
                    format!(
                        "{} (the scenario has no [{table}] table, so this override starts \
                         one: set its other fields too, or the whole table in one override \
                         of '{table}' by a table of its fields)",
                        e.message()
                    ),
                ));
            }
        }
        // Incomplete only together (each alone parses): named by the first table's override.
        let reason = ScenarioFile::deserialize(root)
            .err()
            .map(|e| e.message().to_string());
        Err(invalid(started[0].1, reason.unwrap_or_default()))
    }
}

/// `root` without the tables at the dotted keys `tables`. Those keys never index an array
/// (`insert_dotted` creates no table inside one: no array's entries have sub-tables), so
/// their parts are names alone.
fn without_tables<'a>(root: &toml::Value, tables: impl Iterator<Item = &'a str>) -> toml::Value {
    let mut out = root.clone();
    for key in tables {
        let (parent, last) = key.rsplit_once('.').map_or(("", key), |(p, l)| (p, l));
        let mut node = Some(&mut out);
        for part in parent.split('.').filter(|p| !p.is_empty()) {
            node = node.and_then(|n| n.get_mut(part));
        }
        if let Some(t) = node.and_then(|n| n.as_table_mut()) {
            t.remove(last);
        }
    }
    out
}

/// Inserts `value` at dotted `key` in the table `root`, creating the tables on the way;
/// returns the first table it created, as a dotted key. A part may index an existing
/// array, as the summary names its entries (`disturbance[1].from_s`,
/// `initial.position_m[2]`); a table given for an existing table merges into it
/// (`set_or_merge`). Fails when a part of the key is not a table, or indexes past an
/// array.
fn insert_dotted(
    root: &mut toml::Value,
    key: &str,
    value: &toml::Value,
) -> Result<Option<String>, String> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = root;
    let mut created: Option<String> = None;
    for (i, part) in parts.iter().enumerate() {
        let path = parts[..i].join(".");
        if !node.is_table() {
            return Err(not_a_table(&path, node));
        }
        let table = node.as_table_mut().expect("a table");
        let (name, index) = indexed(part)?;
        let last = i + 1 == parts.len();
        if let Some(index) = index {
            let here = if path.is_empty() {
                name.to_string()
            } else {
                format!("{path}.{name}")
            };
            node = array_entry(table.get_mut(name), &here, index)?;
            if last {
                // An entry is replaced whole, not merged: a segment's move becomes a
                // dwell, a disturbance another (their fields would mix).
                *node = value.clone();
            }
            continue;
        }
        if last {
            drop_alternative(table, name);
            match table.get_mut(name) {
                Some(node) => set_or_merge(node, value, &parts.join(".")),
                None => drop(table.insert(name.to_string(), value.clone())),
            }
            break;
        }
        if created.is_none() && !table.contains_key(name) {
            created = Some(parts[..=i].join("."));
        }
        node = table
            .entry(name.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
    }
    Ok(created)
}

/// Sets `node` (at dotted `path`) to `value`, or merges `value` into it where both are
/// tables: a table given for an existing one sets the fields it names and keeps the
/// others, as the same fields by dotted keys would (`simulation = { duration_s = 1 }`
/// keeps the file's `step_s`); its sub-tables merge likewise, its arrays replace. The
/// allocator is a choice whose one key names it: a table naming another allocator
/// replaces the file's (merged, the two would sit side by side).
fn set_or_merge(node: &mut toml::Value, value: &toml::Value, path: &str) {
    match (node, value) {
        (toml::Value::Table(old), toml::Value::Table(new)) if !another_choice(path, old, new) => {
            for (key, v) in new {
                if !alternative_of(key).is_some_and(|other| new.contains_key(other)) {
                    drop_alternative(old, key);
                }
                match old.get_mut(key) {
                    Some(existing) => set_or_merge(existing, v, &format!("{path}.{key}")),
                    None => drop(old.insert(key.clone(), v.clone())),
                }
            }
        }
        (node, value) => *node = value.clone(),
    }
}

/// Fields that give one setting in two units: an override of one drops the file's
/// other (`initial.joint_positions` over a file's `joint_positions_deg`), which would
/// otherwise be refused as both set.
const ALTERNATIVES: [(&str, &str); 2] = [
    ("joint_positions_deg", "joint_positions"),
    ("to_deg", "to_rad"),
];

/// The field that gives `name`'s setting in other units, if any.
fn alternative_of(name: &str) -> Option<&'static str> {
    ALTERNATIVES.iter().find_map(|&(a, b)| match name {
        _ if name == a => Some(b),
        _ if name == b => Some(a),
        _ => None,
    })
}

/// Removes from `table` the alternative of the field `name` being set.
fn drop_alternative(table: &mut toml::Table, name: &str) {
    if let Some(other) = alternative_of(name) {
        table.remove(other);
    }
}

/// Whether `new`, given for the allocator table `old`, names another allocator.
fn another_choice(path: &str, old: &toml::Table, new: &toml::Table) -> bool {
    path == "allocator" && !old.keys().eq(new.keys())
}

/// The error of a dotted key going through `node` at `path`, which is not a table.
fn not_a_table(path: &str, node: &toml::Value) -> String {
    // The pseudo-inverse allocator has no settings: `allocator.qp.*` needs the QP
    // allocator chosen first.
    let hint = match path {
        "allocator" => " (QP settings need the QP allocator, as a table: allocator = { qp = {} }; \
                         the CLI's --allocator qp and Python's allocator=\"qp\" choose it)"
            .to_string(),
        _ if node.is_array() => {
            let of_tables = node
                .as_array()
                .and_then(|a| a.first())
                .is_some_and(|e| e.is_table());
            match of_tables {
                true => format!(
                    " (an entry's field is set by its index, {path}[0].field; the array whole \
                     by '{path}' = [{{ … }}, …])"
                ),
                false => format!(
                    " (an entry is set by its index, {path}[0]; the array whole by \
                     '{path}' = [ … ])"
                ),
            }
        }
        _ => String::new(),
    };
    format!("'{path}' is {node}, not a table{hint}")
}

/// A key's part `name` or `name[index]`: one index, of decimal digits alone.
fn indexed(part: &str) -> Result<(&str, Option<usize>), String> {
    let Some((name, rest)) = part.split_once('[') else {
        return Ok((part, None));
    };
    let digits =
        (rest.strip_suffix(']')).filter(|i| !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()));
    let plain_name = !name.is_empty() && !name.contains(char::is_whitespace);
    match digits.map(str::parse) {
        Some(Ok(index)) if plain_name => Ok((name, Some(index))),
        _ => Err(format!(
            "'{part}': an index is written name[0], name[1], … (one index a part, no spaces)"
        )),
    }
}

/// Entry `index` of the array `value` at dotted `path`, which must have it.
fn array_entry<'a>(
    value: Option<&'a mut toml::Value>,
    path: &str,
    index: usize,
) -> Result<&'a mut toml::Value, String> {
    let Some(toml::Value::Array(entries)) = value else {
        return Err(match value {
            None => {
                format!("the scenario has no '{path}' to index (set it whole: '{path}' = [ … ])")
            }
            Some(other) => format!("'{path}' is {other}, not an array"),
        });
    };
    let n = entries.len();
    entries.get_mut(index).ok_or_else(|| match n {
        0 => format!("'{path}' is empty: no entry {path}[{index}]"),
        _ => format!(
            "'{path}' has {n} entries ({path}[0] to {path}[{}]): no {path}[{index}]",
            n - 1
        ),
    })
}

/// For toml's "unknown field `arm`" in a table where `arm` is a top-level key: TOML puts
/// a key written after a `[table]` header into that table, a rule a newcomer trips on.
fn misplaced_key_hint(message: &str) -> Option<String> {
    let key = message.split_once("unknown field `")?.1.split_once('`')?.0;
    if key.is_empty() || !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return None;
    }
    // Known at the top level: a probe there fails on its value, not its name.
    let probe = toml::from_str::<ScenarioFile>(&format!("{key} = {{}}")).err()?;
    if probe.message().contains("unknown field") {
        return None;
    }
    Some(format!(
        "(if this is the scenario's top-level `{key}`, write it before the first [table] \
         header: TOML puts a key written after a header into that table)"
    ))
}

/// For a `[name]` header where an array of tables is expected (`[[disturbance]]`): serde
/// says only "invalid type: map, expected a sequence".
fn single_header_hint(e: &toml::de::Error, text: &str) -> Option<String> {
    let header = text.get(e.span()?)?;
    let single = header.starts_with('[') && !header.starts_with("[[");
    (single
        && e.message()
            .contains("invalid type: map, expected a sequence"))
    .then(|| {
        let name = header.trim_matches(|c| c == '[' || c == ']');
        format!(
            "({name} is an array of tables: write its header with double brackets, \
             [[{name}]], once per entry)"
        )
    })
}

/// serde's message with the Rust types it expected in words: "expected usize" said
/// nothing to a user giving a rotor's index as −1.
pub(crate) fn plain_type_names(message: &str) -> String {
    const WORDS: [(&str, &str); 9] = [
        ("expected usize", "expected a whole number, 0 or more"),
        ("expected u64", "expected a whole number, 0 or more"),
        ("expected u32", "expected a whole number, 0 or more"),
        ("expected u16", "expected a whole number, 0 or more"),
        ("expected u8", "expected a whole number, 0 or more"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
    ];
    let mut out = message.to_string();
    for (rust, words) in WORDS {
        out = out.replace(rust, words);
    }
    out
}

/// serde's message for an override that does not fit, with toml's word for a name
/// given as something else ("invalid type: unit variant, expected string only", said to
/// `simulation.model = 3`) put plainly.
fn override_reason(message: &str, value: &toml::Value) -> String {
    let message = &plain_type_names(message);
    if message.contains("unit variant, expected string only") {
        return format!("expected a name (a string in quotes), got {value}");
    }
    if message.contains("invalid type: map, expected a sequence") {
        return "expected an array here, not a table: an array of tables is set whole, as \
                [{ … }, …], or an existing entry's field by its index, as name[0].field"
            .into();
    }
    // "expected struct SimulationSettings": a Rust type's name says nothing to a user.
    if message.contains("expected struct ") {
        let told = format!("expected a table (field = value, …), got {value}");
        return match quoted_value(value) {
            Some(hint) => format!("{told} {hint}"),
            None => told,
        };
    }
    match value {
        toml::Value::String(text) if message.contains("invalid type: string") => {
            match (quoted_value(value), unreadable_number(text)) {
                (Some(hint), _) => format!("{message} {hint}"),
                // The command line takes text that is not TOML as a string.
                (None, true) => format!(
                    "{message} ('{text}' is not a TOML number, so it is a string: TOML \
                     writes not-a-number nan, infinity inf, and numbers within ±1.8e308)"
                ),
                _ => message.to_string(),
            }
        }
        // numpy's (3, 1) for a field of 3 numbers: the message says what was wanted, the
        // shape what was given.
        toml::Value::Array(_)
            if message.contains("invalid type") || message.contains("invalid length") =>
        {
            let text = value.to_string();
            let shown = match text.chars().count() > 60 {
                true => format!("{}…", text.chars().take(60).collect::<String>()),
                false => text,
            };
            format!("{message} (given {}: {shown})", shape_of(value))
        }
        _ => message.to_string(),
    }
}

/// What kind of value `value` is, with an array's shape: "a number", "an array of 3
/// numbers", "a 3×1 array" (of numbers, in rows of one length), "an array of 2 entries".
fn shape_of(value: &toml::Value) -> String {
    let number = |v: &toml::Value| v.is_float() || v.is_integer();
    let of = |n: usize, one: &str, many: &str| match n {
        1 => format!("an array of 1 {one}"),
        _ => format!("an array of {n} {many}"),
    };
    let toml::Value::Array(rows) = value else {
        return match value {
            toml::Value::Table(_) => "a table".into(),
            toml::Value::String(_) => "a string".into(),
            toml::Value::Boolean(_) => "a boolean".into(),
            _ => "a number".into(),
        };
    };
    if rows.is_empty() {
        return "an empty array".into();
    }
    if rows.iter().all(number) {
        return of(rows.len(), "number", "numbers");
    }
    let row_of_numbers =
        |r: &toml::Value| r.as_array().filter(|r| r.iter().all(number)).map(Vec::len);
    let lengths: Option<Vec<usize>> = rows.iter().map(row_of_numbers).collect();
    match lengths.as_deref() {
        Some([n, rest @ ..]) if rest.iter().all(|m| m == n) => {
            format!("a {}×{n} array", rows.len())
        }
        _ => of(rows.len(), "entry", "entries"),
    }
}

/// For a string that holds a TOML value of another kind (Python's "150", the command
/// line's '"150"'): that it is a string, and to give the value itself.
fn quoted_value(value: &toml::Value) -> Option<String> {
    let text = value.as_str()?;
    let inner = toml_value(text).filter(|v| !v.is_str())?;
    Some(format!(
        "('{text}' is a string: give the {} itself, without quotes)",
        toml_kind(&inner)
    ))
}

/// What a TOML value is, in a user's words.
fn toml_kind(value: &toml::Value) -> &'static str {
    match value {
        toml::Value::Integer(_) | toml::Value::Float(_) => "number",
        toml::Value::Boolean(_) => "boolean",
        toml::Value::Array(_) => "array",
        toml::Value::Table(_) => "table",
        toml::Value::Datetime(_) => "date",
        toml::Value::String(_) => "string",
    }
}

/// `text` read as one TOML value, if it is one.
fn toml_value(text: &str) -> Option<toml::Value> {
    let table: toml::Table = format!("value = {text}").parse().ok()?;
    table.get("value").cloned()
}

/// Whether `text` (an override TOML could not read) looks like a number or an array of
/// numbers spelled another way: `NaN`, `Infinity`, or one too large for a double.
fn unreadable_number(text: &str) -> bool {
    let items = text.trim().trim_start_matches('[').trim_end_matches(']');
    items.split(',').any(|x| {
        let x = x.trim();
        x.parse::<f64>().is_ok()
            || x.to_ascii_lowercase().contains("nan")
            || x.to_ascii_lowercase().contains("inf")
    })
}

/// Whether `overrides` set the interaction model (`simulation.model`, or a whole
/// `simulation` table that holds it): what a comparison of all three models cannot take.
pub fn sets_model(overrides: &[(String, toml::Value)]) -> bool {
    overrides
        .iter()
        .any(|(key, value)| match (key.as_str(), value) {
            ("simulation.model", _) => true,
            ("simulation", toml::Value::Table(t)) => t.contains_key("model"),
            _ => false,
        })
}

/// The setting a single run of `model` would ignore, when one was asked for
/// ([`ignored_override`]): the decoupled models' UAV equations on the coupled model, or
/// the servo drive on a model that replays the arm's prescribed motion. The shipped files
/// set both fields with comments saying where they apply; a user who names one expects
/// it to matter. Returns the field and why.
fn ignored_setting(
    model: ModelKind,
    uav_model_named: bool,
    servo_named: bool,
) -> Option<(&'static str, String)> {
    let coupled = model == ModelKind::Coupled;
    if uav_model_named && coupled {
        let why = "sets the UAV equations of the decoupled models; this run is coupled";
        return Some(("simulation.uav_model", why.into()));
    }
    if servo_named && !coupled {
        let why = format!(
            "servo drives the coupled model's joints; the {} model replays the arm's \
             prescribed motion",
            model.name()
        );
        return Some(("simulation.arm_drive", why));
    }
    None
}

/// The setting a single run of `model` would ignore (the decoupled models' UAV equations
/// on the coupled model, the servo drive on the others) among those `overrides` name
/// (the CLI's named options and `--set`, Python's keywords and `overrides`), in order: a
/// later one replaces an earlier; a `simulation` table merges into the scenario's, so it
/// replaces only the fields it holds. `simulation.uav_model` counts when named at all,
/// `simulation.arm_drive` when named `"servo"`. Returns the field and why.
pub fn ignored_override(
    model: ModelKind,
    overrides: &[(String, toml::Value)],
) -> Option<(&'static str, String)> {
    let (mut uav_model, mut arm_drive) = (false, None);
    for (key, value) in overrides {
        match (key.as_str(), value) {
            ("simulation.uav_model", _) => uav_model = true,
            ("simulation.arm_drive", v) => arm_drive = v.as_str(),
            ("simulation", toml::Value::Table(t)) => {
                uav_model |= t.contains_key("uav_model");
                arm_drive = t.get("arm_drive").and_then(|v| v.as_str()).or(arm_drive);
            }
            _ => {}
        }
    }
    ignored_setting(model, uav_model, arm_drive == Some("servo"))
}

/// The allocator a front end names (the CLI's `--allocator`, Python's `allocator=`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NamedAllocator {
    /// `allocator = "pseudo_inverse"`.
    PseudoInverse,
    /// `[allocator.qp]`, with the settings the other overrides give it.
    Qp,
}

/// `overrides` for a scenario whose allocator is `current`, with the allocator `named`
/// put first, so that `allocator.qp.*` overrides refine the QP allocator it names instead
/// of being replaced by its defaults; naming the QP allocator keeps the settings of a
/// scenario that already uses it. An override that chooses the allocator otherwise (the
/// other one, or a whole `allocator` value that is not a QP table) is refused: one of the
/// two would win unsaid.
pub fn with_named_allocator(
    current: &AllocatorChoice,
    named: Option<NamedAllocator>,
    overrides: Vec<(String, toml::Value)>,
) -> Result<Vec<(String, toml::Value)>, ScenarioError> {
    let Some(named) = named else {
        return Ok(overrides);
    };
    for (key, value) in &overrides {
        let refines_qp = key.starts_with("allocator.qp.")
            || key == "allocator.qp"
            || (key == "allocator" && value.as_table().is_some_and(|t| t.contains_key("qp")));
        let chooses = key == "allocator" || key.starts_with("allocator.");
        if chooses && !(named == NamedAllocator::Qp && refines_qp) {
            let name = match named {
                NamedAllocator::PseudoInverse => "the pseudo-inverse",
                NamedAllocator::Qp => "the QP",
            };
            return Err(ScenarioError::InvalidOverride {
                key: key.clone(),
                reason: format!(
                    "the allocator is also named ({name}); give one choice (settings of \
                     the QP allocator go under allocator.qp.*)"
                ),
            });
        }
    }
    let value = match (named, current) {
        (NamedAllocator::Qp, AllocatorChoice::Qp(_)) => return Ok(overrides),
        (NamedAllocator::PseudoInverse, _) => toml::Value::String("pseudo_inverse".into()),
        (NamedAllocator::Qp, _) => {
            let qp = [("qp".to_string(), toml::Value::Table(Default::default()))];
            toml::Value::Table(qp.into_iter().collect())
        }
    };
    let mut all = vec![("allocator".to_string(), value)];
    all.extend(overrides);
    Ok(all)
}

impl Scenario {
    /// Loads a shipped scenario by name.
    pub fn builtin(name: &str) -> Result<Self, ScenarioError> {
        let path = format!("scenarios/{name}.toml");
        let text = assets::embedded(&path).ok_or_else(|| ScenarioError::UnknownScenario {
            name: name.into(),
            known: assets::scenario_names().join(", "),
        })?;
        let file = ScenarioFile::parse(text, &format!("{name} (shipped)"))?;
        Self::resolve(
            file,
            format!("{name} (shipped)"),
            ScenarioOrigin::Embedded(path),
            Arc::default(),
        )
    }

    /// Loads a scenario file from disk.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: name.clone(),
            message: match e.kind() {
                std::io::ErrorKind::InvalidData => {
                    "not text (an MCAP log? a scenario is a TOML file)".into()
                }
                _ => e.to_string(),
            },
        })?;
        Self::from_file_text(&text, path)
    }

    /// A scenario file's text, already read from `path` (a pipe can be read only once):
    /// its relative paths are resolved against `path`'s folder, as [`Scenario::from_file`]
    /// does.
    pub fn from_file_text(text: &str, path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let name = path.display().to_string();
        let file = ScenarioFile::parse(text, &name)?;
        Self::resolve(
            file,
            name,
            ScenarioOrigin::File(path.to_path_buf()),
            Arc::default(),
        )
    }

    /// A scenario from TOML text (as [`Scenario::to_toml`] writes it), named
    /// `source_name` in messages; relative paths in it are relative to the working
    /// directory.
    pub fn from_toml_text(text: &str, source_name: &str) -> Result<Self, ScenarioError> {
        let file = ScenarioFile::parse(text, source_name)?;
        Self::resolve(
            file,
            source_name.into(),
            ScenarioOrigin::File(PathBuf::new()),
            Arc::default(),
        )
    }

    /// A scenario made again from a record of it: its TOML text (as [`Scenario::to_toml`]
    /// writes it) and the texts of the user's files it was built from
    /// ([`Scenario::source_files`]), which are read instead of the files at those paths
    /// (they may have changed since, or be on another machine). A path `files` does not
    /// hold is read from disk.
    pub fn from_record(
        text: &str,
        source_name: &str,
        files: SourceFiles,
    ) -> Result<Self, ScenarioError> {
        let file = ScenarioFile::parse(text, source_name)?;
        Self::resolve(
            file,
            source_name.into(),
            ScenarioOrigin::File(PathBuf::new()),
            Arc::new(files),
        )
    }

    /// A shipped scenario's name (no folder, no extension), or else a path.
    pub fn load(name_or_path: &str) -> Result<Self, ScenarioError> {
        if is_shipped_name(name_or_path) {
            Self::builtin(name_or_path)
        } else if let Some(asset) = name_or_path.strip_prefix(SHIPPED_PREFIX) {
            // `shipped:scenarios/hover.toml`, as `to_toml` names shipped files.
            let normal = assets::normalize(asset);
            let name = (normal.strip_prefix("scenarios/"))
                .and_then(|file| file.strip_suffix(".toml"))
                .unwrap_or(&normal);
            Self::builtin(name)
        } else if looks_like_path(name_or_path) || Path::new(name_or_path).exists() {
            // A missing file is named as one.
            Self::from_file(name_or_path)
        } else {
            Self::builtin(name_or_path)
        }
    }

    /// The scenario file (after overrides) as TOML text that loads from any folder: the
    /// vehicle and the arm are named where they were found, a shipped asset as
    /// `shipped:…` and a file by its absolute path (the text as written has paths relative
    /// to the file it came from, or to the shipped scenarios).
    pub fn to_toml(&self) -> Result<String, ScenarioError> {
        toml::to_string(&self.portable_file()).map_err(|e| ScenarioError::Parse {
            source_name: self.source_name.clone(),
            message: format!("cannot be written as TOML: {e}"),
        })
    }

    /// The scenario file with its vehicle and arm named where they were found, as
    /// [`Scenario::to_toml`] writes it: `shipped:…` for a shipped asset, an absolute path
    /// for a file (the paths as written are relative to a folder the text may leave).
    pub fn portable_file(&self) -> ScenarioFile {
        let mut file = self.file.clone();
        file.vehicle = portable_path(&self.vehicle_origin);
        if let (Some(arm), Some(found)) = (&mut file.arm, &self.arm_origin) {
            *arm = portable_path(found);
        }
        file
    }

    /// The vehicle file's path as [`Scenario::to_toml`] names it (`shipped:…` for a shipped
    /// one), for messages about the vehicle: "with vehicle_overrides" where they changed
    /// what the file says.
    pub fn vehicle_path(&self) -> String {
        let path = portable_path(&self.vehicle_origin);
        match self.file.vehicle_overrides {
            Some(_) => format!("{path} with vehicle_overrides"),
            None => path,
        }
    }

    /// Applies dotted-key overrides and reloads. A relative path given for `arm` or
    /// `vehicle` is relative to the working directory, as a path typed on a command line
    /// is (inside a scenario file, paths are relative to the file).
    pub fn with_overrides(
        &self,
        overrides: &[(String, toml::Value)],
    ) -> Result<Self, ScenarioError> {
        let overrides: Vec<(String, toml::Value)> = overrides
            .iter()
            .map(|(key, value)| (key.clone(), self.path_from_working_directory(key, value)))
            .collect();
        let overrides = overrides.as_slice();
        let mut file = self.file.clone();
        let payload = overrides
            .iter()
            .find(|(k, _)| k == "payload" || k.starts_with("payload."));
        let arm_given = overrides.iter().any(|(k, _)| k == "arm");
        if let (Some((key, _)), None, false) = (payload, &file.arm, arm_given) {
            // Before the payload table's own complaints (a missing `attach_at_s`): no
            // payload field can help a scenario that has nothing to hold it.
            return Err(ScenarioError::InvalidOverride {
                key: key.clone(),
                reason: "the scenario has no arm to carry a payload (set `arm` to a URDF)".into(),
            });
        }
        file.set_all(overrides)?;
        Self::resolve(
            file,
            self.source_name.clone(),
            self.origin.clone(),
            self.pins_kept_by(overrides),
        )
    }

    /// The pinned files that stay pinned under `overrides`: a file an override names is
    /// read where it names it (the user typed it), so an `arm` override unpins the arm,
    /// and a `vehicle` override the vehicle file and its airframe.
    fn pins_kept_by(&self, overrides: &[(String, toml::Value)]) -> Arc<SourceFiles> {
        let named = |key: &str| overrides.iter().any(|(k, _)| k == key);
        let (arm, vehicle) = (named("arm"), named("vehicle"));
        if !arm && !vehicle {
            return self.pinned_files.clone();
        }
        let arm_path = match &self.arm_origin {
            Some(ScenarioOrigin::File(path)) => Some(path),
            _ => None,
        };
        let kept = (self.pinned_files.iter())
            .filter(|(path, _)| match arm_path == Some(*path) {
                true => !arm,
                false => !vehicle,
            })
            .map(|(path, text)| (path.clone(), text.clone()));
        Arc::new(kept.collect())
    }

    /// The user's files this scenario read from its record instead of from disk
    /// ([`Scenario::from_record`]), by path, with the text read.
    pub fn files_read_from_record(&self) -> impl Iterator<Item = (&Path, &str)> {
        (self.source_files.iter())
            .filter(|(path, _)| self.pinned_files.contains_key(*path))
            .map(|(path, text)| (path.as_path(), text.as_str()))
    }

    /// `value` of the override `key`, a relative `arm` or `vehicle` path made absolute
    /// against the working directory, where the user who typed it is: a scenario's own
    /// paths are relative to its folder, or to the shipped assets' for a shipped one, so
    /// `--set arm=../urdf/arm_1dof.urdf` on `swing` used to load the shipped arm of that
    /// name instead of the user's file. A shipped asset is named `shipped:…`.
    fn path_from_working_directory(&self, key: &str, value: &toml::Value) -> toml::Value {
        match (key, value) {
            ("arm" | "vehicle", toml::Value::String(path))
                if !path.starts_with(SHIPPED_PREFIX)
                    && !path.trim().is_empty()
                    && Path::new(path).is_relative() =>
            {
                toml::Value::String(absolute(Path::new(path)).display().to_string())
            }
            _ => value.clone(),
        }
    }

    fn resolve(
        file: ScenarioFile,
        source_name: String,
        origin: ScenarioOrigin,
        pinned_files: Arc<SourceFiles>,
    ) -> Result<Self, ScenarioError> {
        check_name(&file.name, &source_name)?;
        let mut files = FileReader::new(&pinned_files);
        let (vehicle_text, vehicle_name, vehicle_origin) =
            files.read_relative(&origin, &file.vehicle, &source_name, "vehicle")?;
        // Messages about the merged text name the overrides with the file.
        let (original_text, original_name) = (vehicle_text.clone(), vehicle_name.clone());
        let (vehicle_text, vehicle_name) = match &file.vehicle_overrides {
            Some(overrides) => (
                with_vehicle_overrides(&vehicle_text, overrides, &source_name)?,
                format!("{vehicle_name} with vehicle_overrides"),
            ),
            None => (vehicle_text, vehicle_name),
        };
        let vehicle = Vehicle::from_toml_str(&vehicle_text, &vehicle_name).map_err(|error| {
            // The merged text is not the user's: where the file fails alone, its own error
            // (its line numbers) says what to mend.
            let error = match file.vehicle_overrides {
                Some(_) => Vehicle::from_toml_str(&original_text, &original_name)
                    .err()
                    .unwrap_or_else(|| at_overridden_key(error, &vehicle_text)),
                None => error,
            };
            ScenarioError::Vehicle {
                source_name: source_name.clone(),
                error,
            }
        })?;
        let body_path = vehicle.body_urdf_path().to_string_lossy().to_string();
        let (body_urdf, _) = files.load_urdf(
            &vehicle_origin,
            &body_path,
            &source_name,
            "vehicle.body_urdf",
        )?;
        if let Some(joint) = body_urdf.first_moving_joint() {
            // The airframe is the floating base: one rigid body. An arm in it would be
            // simulated as a bare UAV's extra coordinates that nothing drives.
            return Err(ScenarioError::InvalidField {
                source_name,
                field: "vehicle.body_urdf".into(),
                value: format!("'{}'", body_urdf.source_name),
                reason: format!(
                    "the airframe must be one rigid body, but its joint '{}' is not fixed; \
                     give an arm as the scenario's `arm` URDF instead",
                    joint.name
                ),
            });
        }
        let (arm_urdf, arm_origin) = match &file.arm {
            Some(arm) => {
                let (mut urdf, found) = files.load_urdf(&origin, arm, &source_name, "arm")?;
                urdf.scale_masses(checked_mass_scale(&file, &source_name)?);
                (Some(urdf), Some(found))
            }
            None => (None, None),
        };
        Ok(Scenario {
            file,
            source_name,
            origin,
            vehicle,
            body_urdf,
            arm_urdf,
            vehicle_origin,
            arm_origin,
            source_files: files.read,
            pinned_files,
        })
    }
}

/// `arm_mass_scale`, finite and positive (and, as it multiplies masses checked below
/// 1e6 kg, at most 1e6).
fn checked_mass_scale(file: &ScenarioFile, source_name: &str) -> Result<f64, ScenarioError> {
    let k = file.arm_mass_scale;
    match k.is_finite() && k > 0.0 && k <= 1e6 {
        true => Ok(k),
        false => Err(ScenarioError::InvalidField {
            source_name: source_name.into(),
            field: "arm_mass_scale".into(),
            value: super::simulation::number(k),
            reason: "must be finite, > 0 and at most 1e6".into(),
        }),
    }
}

/// A parse error of a vehicle's text `merged` with its `vehicle_overrides` (the file alone
/// parses), named by the dotted key at fault, as the overrides give it: a line of the
/// merged text, which the user never wrote, says nothing. Other errors are left as they
/// are.
fn at_overridden_key(error: VehicleError, merged: &str) -> VehicleError {
    let VehicleError::Parse { source_name, .. } = &error else {
        return error;
    };
    let Err(e) = toml::from_str::<crate::vehicle::config::VehicleFile>(merged) else {
        return error;
    };
    let Some(start) = e
        .span()
        .map(|span| span.start)
        .filter(|&i| i <= merged.len())
    else {
        return error;
    };
    let (before, after) = merged.split_at(start);
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_end = after.find('\n').map_or(merged.len(), |i| start + i);
    let line = &merged[line_start..line_end];
    let key = line.split_once('=').map_or(line, |(k, _)| k).trim();
    let header = merged[..line_start]
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('['));
    // An array of tables' entry by its index (`[[rotors]]`, the third: `rotors[2]`).
    let table = header.map(|h| {
        let name = h.trim().trim_matches(['[', ']']).trim();
        match h.trim_start().starts_with("[[") {
            true => {
                let same = |l: &&str| l.trim() == h.trim();
                let index = merged[..line_start].lines().filter(same).count() - 1;
                format!("{name}[{index}]")
            }
            false => name.to_string(),
        }
    });
    let at = match table {
        Some(table) if !key.starts_with('[') => format!("{table}.{key}"),
        _ => key.trim_matches(['[', ']']).to_string(),
    };
    VehicleError::Parse {
        source_name: source_name.clone(),
        message: format!("at {at}: {}", plain_type_names(e.message().trim())),
    }
}

/// A vehicle file's `text` with `overrides` (`vehicle_overrides`) merged in, table by
/// table, as TOML text. Refused where a default it sets changes nothing (every rotor sets
/// its own value). A file that is no TOML is left as it is, for the vehicle's own error.
fn with_vehicle_overrides(
    text: &str,
    overrides: &toml::Table,
    source_name: &str,
) -> Result<String, ScenarioError> {
    let Ok(mut table) = text.parse::<toml::Table>() else {
        return Ok(text.to_string());
    };
    merge_tables(&mut table, overrides, "vehicle_overrides").map_err(|(field, kind)| {
        ScenarioError::InvalidField {
            source_name: source_name.into(),
            value: "a table".into(),
            reason: {
                let key = field.trim_start_matches("vehicle_overrides.");
                let remedy = match key {
                    // Entries by index are what a rotor's own setting would need.
                    "rotors" => {
                        "replace the array whole (`vehicle_overrides.rotors = \
                                 [...]`), or set a value the rotors leave unset in \
                                 vehicle_overrides.rotor_defaults"
                    }
                    _ => "give it as the file does",
                };
                format!(
                    "the vehicle file's `{key}` is a TOML {kind}, which a table cannot be \
                     merged into: {remedy}"
                )
            },
            field,
        }
    })?;
    let defaults = overrides
        .get("rotor_defaults")
        .and_then(toml::Value::as_table);
    let rotors = table.get("rotors").and_then(toml::Value::as_array);
    for key in defaults.into_iter().flat_map(|d| d.keys()) {
        let every_rotor_sets_it = rotors.is_some_and(|rotors| {
            !rotors.is_empty() && rotors.iter().all(|r| r.get(key).is_some())
        });
        if every_rotor_sets_it {
            return Err(ScenarioError::InvalidField {
                source_name: source_name.into(),
                field: format!("vehicle_overrides.rotor_defaults.{key}"),
                value: defaults.map_or(String::new(), |d| d[key].to_string()),
                reason: format!(
                    "every rotor of the vehicle file sets its own {key}, so the default \
                     changes nothing"
                ),
            });
        }
    }
    toml::to_string(&table).map_err(|e| ScenarioError::Parse {
        source_name: source_name.into(),
        message: format!("vehicle_overrides: {e}"),
    })
}

/// `into` with `from`'s entries: a table into a table entry by entry, any other value
/// in place of what was there. A table over a value of another kind (an array of rotors
/// by index, `rotors.0.spin`) is refused with its dotted key under `at` and the kind.
fn merge_tables(
    into: &mut toml::Table,
    from: &toml::Table,
    at: &str,
) -> Result<(), (String, &'static str)> {
    for (key, value) in from {
        let field = format!("{at}.{key}");
        match (into.get_mut(key), value) {
            (Some(toml::Value::Table(old)), toml::Value::Table(new)) => {
                merge_tables(old, new, &field)?
            }
            (Some(old), toml::Value::Table(_)) => return Err((field, old.type_str())),
            _ => {
                into.insert(key.clone(), value.clone());
            }
        }
    }
    Ok(())
}

/// The scenario's name makes the default log and plot file names (`NAME-MODEL.mcap` in
/// the working directory), so it must be one plain file-name part: `../x` wrote a log
/// outside that directory, and an empty name or one starting with `-` a file that
/// commands take for an option.
fn check_name(name: &str, source_name: &str) -> Result<(), ScenarioError> {
    let reason = if name.trim().is_empty() {
        Some("empty")
    } else if name.contains(['/', '\\']) || name.chars().any(char::is_control) {
        Some("a path or control character in it")
    } else if name.starts_with(['-', '.']) {
        Some("starts with '-' or '.'")
    } else {
        None
    };
    match reason {
        None => Ok(()),
        Some(reason) => Err(ScenarioError::InvalidField {
            source_name: source_name.into(),
            field: "name".into(),
            value: format!("{name:?}"),
            reason: format!(
                "{reason}: the name makes the default output file names (NAME-MODEL.mcap), \
                 so it must be a plain file name"
            ),
        }),
    }
}

/// Whether `name` is a shipped scenario's name, which [`Scenario::load`] (and the CLI's
/// `inspect`) take before any file: one that does not look like a path.
pub fn is_shipped_name(name: &str) -> bool {
    !looks_like_path(name) && assets::scenario_names().contains(&name)
}

/// A folder or an extension: shipped names have neither, so `./hover` or `run.mcap` is a
/// file, never a shipped scenario (however it normalises).
pub fn looks_like_path(name: &str) -> bool {
    name.contains(std::path::MAIN_SEPARATOR)
        || name.contains('/')
        || Path::new(name).extension().is_some()
}

/// `path` from the working directory of now, so that where a file was found stays true
/// after the directory changes (`to_toml` writes it later).
fn absolute(path: &Path) -> PathBuf {
    std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf())
}

/// A path to what was found at `found` that means the same from any folder.
fn portable_path(found: &ScenarioOrigin) -> String {
    match found {
        ScenarioOrigin::Embedded(asset) => format!("{SHIPPED_PREFIX}{asset}"),
        ScenarioOrigin::File(path) => record_path(path).display().to_string(),
    }
}

fn relative_origin(origin: &ScenarioOrigin, relative: &str) -> ScenarioOrigin {
    if let Some(asset) = relative.strip_prefix(SHIPPED_PREFIX) {
        return ScenarioOrigin::Embedded(assets::normalize(asset));
    }
    match origin {
        // An absolute path names a file on disk, whatever the scenario's origin.
        _ if Path::new(relative).is_absolute() => ScenarioOrigin::File(relative.into()),
        ScenarioOrigin::Embedded(base) => ScenarioOrigin::Embedded(assets::join(base, relative)),
        ScenarioOrigin::File(base) => {
            ScenarioOrigin::File(base.parent().unwrap_or(Path::new(".")).join(relative))
        }
    }
}

/// Reads a scenario's files: a user's file from its pinned text where there is one, else
/// from disk, and keeps what it read ([`Scenario::source_files`]).
struct FileReader<'p> {
    pinned: &'p SourceFiles,
    read: SourceFiles,
}

impl<'p> FileReader<'p> {
    /// The key a file found at `path` for `field` is kept under: its record path, but
    /// the vehicle's `body_urdf` as derived from the vehicle file's record path, so that
    /// a record read elsewhere derives it the same way.
    fn key_of(field: &str, path: &Path) -> PathBuf {
        match field {
            "vehicle.body_urdf" => absolute(path),
            _ => record_path(path),
        }
    }

    fn new(pinned: &'p SourceFiles) -> Self {
        FileReader {
            pinned,
            read: SourceFiles::new(),
        }
    }

    /// The text of the user's file at `path`, kept under `key`: the path a scenario made
    /// again from its record reads it at ([`FileReader::read_relative`]).
    fn read_user_file(&mut self, path: &Path, key: PathBuf) -> std::io::Result<String> {
        // A record written before keys were as derived named every file by its record path.
        let pinned = (self.pinned.get(&key)).or_else(|| self.pinned.get(&record_path(path)));
        let text = match pinned {
            Some(text) => text.clone(),
            None => std::fs::read_to_string(path)?,
        };
        self.read.insert(key, text.clone());
        Ok(text)
    }

    /// Reads a file named relative to `origin`: embedded assets first for embedded origins.
    /// Returns its text, its name for messages, and where it was found (what paths in it
    /// are relative to).
    fn read_relative(
        &mut self,
        origin: &ScenarioOrigin,
        relative: &str,
        source_name: &str,
        field: &str,
    ) -> Result<(String, String, ScenarioOrigin), ScenarioError> {
        let target = relative_origin(origin, relative);
        let missing = |reason: String| ScenarioError::InvalidField {
            source_name: source_name.into(),
            field: field.into(),
            value: format!("'{relative}'"),
            reason,
        };
        if relative.trim().is_empty() {
            return Err(missing("an empty path".into()));
        }
        match target {
            ScenarioOrigin::Embedded(p) if relative.starts_with(SHIPPED_PREFIX) => {
                match assets::embedded(&p) {
                    Some(text) => Ok((
                        text.to_string(),
                        format!("{p} (shipped)"),
                        ScenarioOrigin::Embedded(p),
                    )),
                    None => Err(missing(format!("no shipped asset '{p}'"))),
                }
            }
            // A shipped scenario's path that names no shipped asset may name a file of the
            // user's, relative to the working directory (`--set arm=my_arm.urdf`).
            ScenarioOrigin::Embedded(p) => match assets::embedded(&p) {
                Some(text) => Ok((
                    text.to_string(),
                    format!("{p} (shipped)"),
                    ScenarioOrigin::Embedded(p),
                )),
                None => {
                    let key = record_path(Path::new(relative));
                    (self.read_user_file(Path::new(relative), key.clone()))
                        .map(|text| (text, relative.to_string(), ScenarioOrigin::File(key)))
                        .map_err(|e| {
                            missing(format!(
                                "no shipped asset '{p}', and the file '{relative}' cannot be \
                                 read: {e}"
                            ))
                        })
                }
            },
            // Found at its record path, which the TOML names and the paths in it are relative
            // to, so that a run made again from the record reads the same files. A path a
            // file names (the vehicle's `body_urdf`) is kept as derived from that file's
            // record path: where the file is not (another machine), it can be derived the
            // same way, not resolved.
            ScenarioOrigin::File(p) => match self.read_user_file(&p, Self::key_of(field, &p)) {
                Ok(text) => Ok((
                    text,
                    p.display().to_string(),
                    ScenarioOrigin::File(record_path(&p)),
                )),
                Err(e) => {
                    // Relative to the file that names it: the scenario, or the vehicle file
                    // for its `body_urdf`.
                    let note = match (Path::new(relative).is_relative(), origin) {
                        // Text without a file (`Scenario.from_toml`): the working directory.
                        (true, ScenarioOrigin::File(from)) if from.as_os_str().is_empty() => {
                            " (the path is relative to the working directory)".to_string()
                        }
                        (true, ScenarioOrigin::File(from)) => format!(
                            " (the path is relative to the folder of '{}')",
                            from.display()
                        ),
                        _ => String::new(),
                    };
                    let at = absolute(&p);
                    let shipped = match shipped_hint(relative, field) {
                        Some(hint) => format!("; {hint}"),
                        None => String::new(),
                    };
                    Err(missing(format!(
                        "cannot read '{}'{note}: {e}{shipped}",
                        at.display()
                    )))
                }
            },
        }
    }

    /// The URDF at `relative` (see [`FileReader::read_relative`]) and where it was found.
    fn load_urdf(
        &mut self,
        origin: &ScenarioOrigin,
        relative: &str,
        source_name: &str,
        field: &str,
    ) -> Result<(UrdfSource, ScenarioOrigin), ScenarioError> {
        let (text, name, found) = self.read_relative(origin, relative, source_name, field)?;
        let urdf = UrdfSource::from_str(&text, &name).map_err(|error| ScenarioError::Model {
            source_name: source_name.into(),
            error: error.in_file(name),
        })?;
        Ok((urdf, found))
    }
}

/// For a path of `field` that cannot be read, the shipped asset of its kind and file name
/// (`'shipped:vehicles/s1000.toml' names the shipped one`): the paths of a scenario copied
/// out of `assets/` are relative. The vehicle's `body_urdf` comes resolved against its
/// file, so any path of it is looked at.
pub fn shipped_hint(path: &str, field: &str) -> Option<String> {
    let (folder, resolved) = match field {
        "vehicle" => ("vehicles", false),
        "vehicle.body_urdf" => ("urdf", true),
        _ => ("urdf", false),
    };
    if !resolved && !Path::new(path).is_relative() {
        return None;
    }
    assets::shipped_name_like(path, folder).map(|name| format!("'{name}' names the shipped one"))
}

/// The path of a file as a record names it ([`Scenario::to_toml`]): the same from any
/// folder and for any spelling of it (symbolic links and `..` resolved), or as it is,
/// made absolute, where there is no file (a record's path on another machine).
fn record_path(path: &Path) -> PathBuf {
    path.canonicalize().unwrap_or_else(|_| absolute(path))
}
