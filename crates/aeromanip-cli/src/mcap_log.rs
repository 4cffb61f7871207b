//! MCAP logging of a simulation run, with Foxglove's well-known schemas so the log opens
//! in Foxglove with a 3D view (`/tf`, `/scene`) and plots (the time-series topics).
//!
//! Every message is JSON (`message_encoding = "json"`) with a `jsonschema` schema named by
//! the schema's `title` (`foxglove.FrameTransforms`, `aeromanip.UavState`, ...); the
//! schemas are embedded from `src/schemas/`. Channels, in channel-id order:
//!
//! | topic | schema | messages |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | one per sample: `world → base_link`, each arm body in its parent body, each operational frame in its body |
//! | `/scene` | `foxglove.SceneUpdate` | at the first sample: airframe, rotor discs, arm links, gripper (`frame_locked`), and the payload at its pick spot; at the grasp and the release samples: the payload on its frame, then where it was let go |
//! | `/uav/state` | `aeromanip.UavState` | one per sample |
//! | `/arm/joints` | `aeromanip.ArmJoints` | one per sample: each joint's unit (`rad`, or `m` for a prismatic joint), position, degrees (null for a prismatic joint), rate and effort |
//! | `/rotors` | `aeromanip.Rotors` | one per sample |
//! | `/arm/reaction_wrench` | `aeromanip.ReactionWrench` | one per sample |
//! | `/control` | `aeromanip.Control` | one per sample |
//! | `/allocation` | `aeromanip.Allocation` | one per sample |
//! | `/uav/external_wrench` | `aeromanip.ExternalWrench` | one per sample: the disturbances' and Python's push (world axes), zero without one; and the airframe's drag beside it (`drag_force_n`) |
//!
//! A metadata record `aeromanip.run` names the scenario, model kind, versions and step;
//! `aeromanip.summary` carries the run summary when one is given, and `aeromanip.scenario`
//! the scenario as run (its key `toml`: every setting, overrides applied, paths absolute
//! or `shipped:`), from which the run can be made again.
//!
//! Log time of sample k is `step[k] * step_ns` (integer ns), never a float. The output is
//! a pure function of the inputs (no wall clock, fixed record order), so identical runs
//! give identical bytes. A regular file is written under a temporary name in the target
//! folder and renamed at the end: a failed write never leaves a file under the requested
//! name. A symbolic link is followed; a device or FIFO is written in place
//! ([`crate::atomic`]).
#![allow(non_snake_case)]

use std::collections::BTreeMap;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use aeromanip_core::algorithms::{forward_kinematics, frame_pose};
use aeromanip_core::data::Data;
use aeromanip_core::model::joint::matrix_to_quaternion;
use aeromanip_core::model::{JointKind, LinkVisual, Model, VisualShape};
use aeromanip_core::sim::{AllocationCode, SimLog};
use aeromanip_core::spatial::Transform;
use aeromanip_core::vehicle::{Spin, Vehicle};
use mcap::records::{MessageHeader, Metadata};
use mcap::write::NoSeek;
use mcap::{Compression, WriteOptions};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

use crate::atomic::{Interrupt, Output};

/// Name of the root frame of `/tf`: the model's world frame, which no link may take.
pub use aeromanip_core::model::WORLD_FRAME;

/// Embedded JSON schemas: `(schema name = title, schema text)`.
pub const SCHEMAS: [(&str, &str); 9] = [
    (
        "foxglove.FrameTransforms",
        include_str!("schemas/foxglove.FrameTransforms.json"),
    ),
    (
        "foxglove.SceneUpdate",
        include_str!("schemas/foxglove.SceneUpdate.json"),
    ),
    (
        "aeromanip.UavState",
        include_str!("schemas/aeromanip.UavState.json"),
    ),
    (
        "aeromanip.ArmJoints",
        include_str!("schemas/aeromanip.ArmJoints.json"),
    ),
    (
        "aeromanip.Rotors",
        include_str!("schemas/aeromanip.Rotors.json"),
    ),
    (
        "aeromanip.ReactionWrench",
        include_str!("schemas/aeromanip.ReactionWrench.json"),
    ),
    (
        "aeromanip.Control",
        include_str!("schemas/aeromanip.Control.json"),
    ),
    (
        "aeromanip.Allocation",
        include_str!("schemas/aeromanip.Allocation.json"),
    ),
    (
        "aeromanip.ExternalWrench",
        include_str!("schemas/aeromanip.ExternalWrench.json"),
    ),
];

/// `(topic, schema name)` of every channel, in channel-id order.
pub const CHANNELS: [(&str, &str); 9] = [
    ("/tf", "foxglove.FrameTransforms"),
    ("/scene", "foxglove.SceneUpdate"),
    ("/uav/state", "aeromanip.UavState"),
    ("/arm/joints", "aeromanip.ArmJoints"),
    ("/rotors", "aeromanip.Rotors"),
    ("/arm/reaction_wrench", "aeromanip.ReactionWrench"),
    ("/control", "aeromanip.Control"),
    ("/allocation", "aeromanip.Allocation"),
    ("/uav/external_wrench", "aeromanip.ExternalWrench"),
];

/// Topics with exactly one message per log sample.
pub const TIME_SERIES_TOPICS: [&str; 8] = [
    "/tf",
    "/uav/state",
    "/arm/joints",
    "/rotors",
    "/arm/reaction_wrench",
    "/control",
    "/allocation",
    "/uav/external_wrench",
];

/// What to log: one run and what it ran on.
#[derive(Clone, Copy, Debug)]
pub struct McapRun<'a> {
    /// Scenario name (e.g. `pick-place`).
    pub scenario: &'a str,
    /// Model kind (e.g. `coupled`, `decoupled`).
    pub model_kind: &'a str,
    /// Multibody model whose first joint is the UAV's free joint; arm joints are matched to
    /// the log's `joint_names` by name. Used for `/tf` and `/scene`.
    pub model: &'a Model,
    /// The vehicle (rotor geometry and limits); must have the log's rotor count.
    pub vehicle: &'a Vehicle,
    /// The recorded time series.
    pub log: &'a SimLog,
    /// Optional run summary, stored in the `aeromanip.summary` metadata record.
    pub summary_json: Option<&'a serde_json::Value>,
    /// Optional scenario as run, stored in the `aeromanip.scenario` metadata record.
    pub scenario_record: Option<ScenarioRecord<'a>>,
    /// The URDFs' `<visual>` shapes (airframe and arm): a link that has one is drawn by
    /// them instead of the generic tube, servo or airframe; none gives the generic scene.
    /// A mesh is not drawn (its file is not read), and says so in its entity's metadata.
    pub visuals: &'a [LinkVisual],
    /// The payload the gripper holds over part of the run; none draws no payload.
    pub payload: Option<LoggedPayload<'a>>,
}

/// The scenario a run ran, for the `aeromanip.scenario` record: what makes it again.
#[derive(Clone, Copy, Debug)]
pub struct ScenarioRecord<'a> {
    /// The scenario as TOML (`Scenario::to_toml`: every setting, paths absolute or
    /// `shipped:`).
    pub toml: &'a str,
    /// Inputs given to the run besides its scenario (a Python `Simulator`'s set-points,
    /// control inputs, rotor or joint commands, external wrenches): with any, the
    /// scenario alone does not make the run again, and `run LOG.mcap` refuses it.
    pub inputs_given: usize,
    /// The texts of the user's files the scenario was built from
    /// (`Scenario::source_files`), each under the key `file:PATH`: a run made again from
    /// the log reads them there, not from disk.
    pub files: &'a aeromanip_core::sim::SourceFiles,
}

/// A payload held over part of a run, for `/scene`: drawn where the gripper picks it up
/// until the grasp, on its frame while held, and where the gripper let it go after the
/// release. The spots are the frame's pose at the first log sample at or after the grasp
/// and the release (the log's rate, not the step's).
#[derive(Clone, Copy, Debug)]
pub struct LoggedPayload<'a> {
    /// Mass (kg), > 0: it is drawn as a sphere of water's density (0.5 kg: 9.8 cm across).
    pub mass_kg: f64,
    /// The model frame it is held on (`payload.frame`).
    pub frame: &'a str,
    /// Log time of the grasp (ns).
    pub attach_ns: u64,
    /// Log time of the release (ns); none if it is held to the end.
    pub release_ns: Option<u64>,
}

/// Density of the sphere that stands for a payload (kg/m³): water's.
const PAYLOAD_DENSITY_KG_M3: f64 = 1000.0;

/// What [`write_mcap`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct McapStats {
    /// Log samples written.
    pub sample_count: usize,
    /// Messages over all channels.
    pub message_count: u64,
    /// Channels.
    pub channel_count: usize,
    /// Size of the file (bytes).
    pub bytes: u64,
}

/// Why an MCAP log could not be written. Every variant names the requested path.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// The run cannot be logged as given (inconsistent log, model or vehicle).
    #[error("cannot write MCAP log '{}': {reason}", .path.display())]
    Input { path: PathBuf, reason: String },
    /// File system error (creating, writing or renaming the file).
    #[error("cannot write MCAP log '{}': {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("cannot write MCAP log '{}': MCAP writer: {source}", .path.display())]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    /// A message could not be serialised.
    #[error("cannot write MCAP log '{}': JSON: {source}", .path.display())]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
}

/// Writes `run` to the MCAP file `path` (lz4 chunks, JSON messages).
///
/// A file appears under `path` only when complete; on error no file is left there (nor a
/// temporary one), and an existing file at `path` is left untouched. A link at `path` is
/// followed and kept; a device or FIFO there is written in place (see [`crate::atomic`]).
pub fn write_mcap(path: &Path, run: &McapRun) -> Result<McapStats, LogError> {
    write_mcap_interruptible(path, run, None)
}

/// [`write_mcap`], stopped by `interrupt` where given: once it is requested the write
/// fails, no temporary file is left and an existing file at `path` is left as it was.
pub fn write_mcap_interruptible(
    path: &Path,
    run: &McapRun,
    interrupt: Option<Interrupt>,
) -> Result<McapStats, LogError> {
    let input = |reason: String| LogError::Input {
        path: path.to_owned(),
        reason,
    };
    check_run(run).map_err(input)?;
    let plan = Plan::new(run).map_err(input)?;

    let io = |source| LogError::Io {
        path: path.to_owned(),
        source,
    };
    let mut out = Output::create(path, interrupt).map_err(io)?;
    // A device or FIFO cannot seek: the writer then buffers each chunk instead of going
    // back to fill in its header. The bytes are the same.
    let counts = if out.is_stream() {
        write_records(
            path,
            run,
            &plan,
            NoSeek::new(BufWriter::new(&mut out)),
            false,
        )?
    } else {
        write_records(path, run, &plan, BufWriter::new(&mut out), true)?
    };
    out.commit().map_err(io)?;
    Ok(counts)
}

// ---- input checks ------------------------------------------------------------------------

/// Checks column lengths, rotor count, finiteness and the time base of the run.
fn check_run(run: &McapRun) -> Result<(), String> {
    let log = run.log;
    let n = log.step.len();
    let nj = log.joint_count();
    let nr = log.rotor_count;
    log.check_columns()?;
    if nr != run.vehicle.rotor_count() {
        return Err(format!(
            "log has {nr} rotors but vehicle '{}' has {}",
            run.vehicle.name(),
            run.vehicle.rotor_count()
        ));
    }
    if log.step_ns == 0 {
        return Err("log step_ns is 0".into());
    }
    for k in 0..n {
        if k > 0 && log.step[k] < log.step[k - 1] {
            return Err(format!(
                "log step counter decreases at sample {k} ({} after {})",
                log.step[k],
                log.step[k - 1]
            ));
        }
    }
    if let Some(&last) = log.step.last() {
        if last.checked_mul(log.step_ns).is_none() {
            return Err(format!(
                "log time of step {last} × {} ns overflows u64",
                log.step_ns
            ));
        }
    }
    let mut columns: Vec<(&str, Box<dyn Iterator<Item = f64> + '_>, usize)> = vec![
        (
            "position_m",
            Box::new(log.position_m.iter().flatten().copied()),
            3,
        ),
        (
            "velocity_m_s",
            Box::new(log.velocity_m_s.iter().flatten().copied()),
            3,
        ),
        (
            "attitude_rad",
            Box::new(log.attitude_rad.iter().flatten().copied()),
            3,
        ),
        (
            "angular_velocity_rad_s",
            Box::new(log.angular_velocity_rad_s.iter().flatten().copied()),
            3,
        ),
        (
            "quaternion_xyzw",
            Box::new(log.quaternion_xyzw.iter().flatten().copied()),
            4,
        ),
        (
            "joint_position_rad",
            Box::new(log.joint_position_rad.iter().copied()),
            nj,
        ),
        (
            "joint_velocity_rad_s",
            Box::new(log.joint_velocity_rad_s.iter().copied()),
            nj,
        ),
        (
            "joint_torque_n_m",
            Box::new(log.joint_torque_n_m.iter().copied()),
            nj,
        ),
        (
            "rotor_speed_rad_s",
            Box::new(log.rotor_speed_rad_s.iter().copied()),
            nr,
        ),
        (
            "rotor_thrust_n",
            Box::new(log.rotor_thrust_n.iter().copied()),
            nr,
        ),
        (
            "reaction_force_n",
            Box::new(log.reaction_force_n.iter().flatten().copied()),
            3,
        ),
        (
            "reaction_torque_n_m",
            Box::new(log.reaction_torque_n_m.iter().flatten().copied()),
            3,
        ),
        (
            "external_force_n",
            Box::new(log.external_force_n.iter().flatten().copied()),
            3,
        ),
        (
            "external_torque_n_m",
            Box::new(log.external_torque_n_m.iter().flatten().copied()),
            3,
        ),
        (
            "drag_force_n",
            Box::new(log.drag_force_n.iter().flatten().copied()),
            3,
        ),
        (
            "control_u",
            Box::new(log.control_u.iter().flatten().copied()),
            4,
        ),
        ("time_s", Box::new(log.time_s.iter().copied()), 1),
    ];
    for (name, values, width) in columns.iter_mut() {
        if let Some((i, x)) = values.enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(format!(
                "log column `{name}` is not finite at sample {} ({x}): JSON has no NaN or infinity",
                i / *width
            ));
        }
    }
    for (k, q) in log.quaternion_xyzw.iter().enumerate() {
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(format!(
                "log quaternion at sample {k} has norm {norm}, not 1"
            ));
        }
    }
    Ok(())
}

/// Everything about the model needed per sample, resolved once.
struct Plan {
    /// Index of the free joint's first `q` entry.
    free_q_index: usize,
    /// `(log joint column, q index)` of each logged arm joint.
    joint_q: Vec<(usize, usize)>,
    /// Each logged arm joint's position unit (`rad`, or `m` for a prismatic joint), in
    /// log column order.
    joint_unit: Vec<&'static str>,
    /// Name of the root body (`base_link`).
    root_name: String,
    /// Indices of the operational frames to publish (those not named like a body).
    frames: Vec<usize>,
    /// Rotor speed limits (rad/s).
    speed_max_rad_s: Vec<f64>,
    /// The payload's frame and samples, when it is grasped within the log.
    payload: Option<PayloadPlan>,
}

/// Where and when `/scene` draws the payload ([`LoggedPayload`]).
struct PayloadPlan {
    /// Its model frame.
    frame: usize,
    /// Radius of its sphere (m).
    radius_m: f64,
    /// The first sample at or after the grasp.
    attach: usize,
    /// The first sample at or after the release, if the log has one.
    release: Option<usize>,
}

impl PayloadPlan {
    fn new(run: &McapRun) -> Result<Option<Self>, String> {
        let Some(p) = run.payload else {
            return Ok(None);
        };
        let frame = run.model.frame_index(p.frame).ok_or_else(|| {
            format!(
                "payload frame '{}' is not a frame of model '{}'",
                p.frame, run.model.name
            )
        })?;
        if !(p.mass_kg.is_finite() && p.mass_kg > 0.0) {
            return Err(format!(
                "payload mass {} kg: must be finite and > 0",
                p.mass_kg
            ));
        }
        let log = run.log;
        let sample_at = |ns: u64| {
            let k = log
                .step
                .partition_point(|&s| s.saturating_mul(log.step_ns) < ns);
            (k < log.len()).then_some(k)
        };
        let Some(attach) = sample_at(p.attach_ns) else {
            return Ok(None);
        };
        let volume_m3 = p.mass_kg / PAYLOAD_DENSITY_KG_M3;
        Ok(Some(PayloadPlan {
            frame,
            radius_m: (3.0 * volume_m3 / (4.0 * std::f64::consts::PI)).cbrt(),
            attach,
            release: p.release_ns.and_then(sample_at),
        }))
    }

    /// The payload as a scene entity on `frame_id`, at `pose` in it.
    fn entity(&self, stamp: Time, frame_id: &str, pose: &Transform) -> SceneEntity {
        let mut e = SceneEntity::new(stamp, frame_id, "payload".into(), "payload");
        e.spheres.push(Sphere {
            pose: Pose {
                position: pose.translation.into(),
                orientation: Quat::from(&pose.rotation),
            },
            size: [2.0 * self.radius_m; 3].into(),
            color: PAYLOAD,
        });
        e
    }
}

impl Plan {
    fn new(run: &McapRun) -> Result<Self, String> {
        let model = run.model;
        let (root_joint, root_body) = match (model.joints().first(), model.bodies().first()) {
            (Some(j), Some(b)) if matches!(j.kind, JointKind::Free) => (j, b),
            _ => {
                return Err(format!(
                    "model '{}' has no floating base: its first joint must be the UAV's free joint",
                    model.name
                ))
            }
        };
        if let Some(j) = model
            .joints()
            .iter()
            .skip(1)
            .find(|j| matches!(j.kind, JointKind::Free))
        {
            return Err(format!(
                "model '{}' has a second free joint '{}'",
                model.name, j.name
            ));
        }
        let mut joint_q = Vec::with_capacity(run.log.joint_count());
        let mut joint_unit = Vec::with_capacity(run.log.joint_count());
        for (col, name) in run.log.joint_names.iter().enumerate() {
            let j = model.joint_index(name).ok_or_else(|| {
                format!(
                    "log joint '{name}' is not a joint of model '{}'",
                    model.name
                )
            })?;
            let joint = &model.joints()[j];
            joint_q.push((col, joint.q_index));
            let linear = matches!(joint.kind, JointKind::Prismatic { .. });
            joint_unit.push(if linear { "m" } else { "rad" });
        }
        let frames = model
            .frames()
            .iter()
            .enumerate()
            .filter(|(_, f)| f.name != WORLD_FRAME && model.body_index(&f.name).is_none())
            .map(|(i, _)| i)
            .collect();
        Ok(Plan {
            free_q_index: root_joint.q_index,
            joint_q,
            joint_unit,
            root_name: root_body.name.clone(),
            frames,
            speed_max_rad_s: run
                .vehicle
                .rotors()
                .iter()
                .map(|r| r.speed_max_rad_s)
                .collect(),
            payload: PayloadPlan::new(run)?,
        })
    }

    /// Sets the model configuration `q` to log sample `k`: the base pose from the log,
    /// the arm joints by name.
    fn configuration_at(&self, log: &SimLog, k: usize, q: &mut [f64]) {
        let i = self.free_q_index;
        q[i..i + 3].copy_from_slice(&log.position_m[k]);
        q[i + 3..i + 7].copy_from_slice(&log.quaternion_xyzw[k]);
        let joints = log.joints_at(k);
        for &(col, qi) in &self.joint_q {
            q[qi] = joints[col];
        }
    }
}

// ---- message types (field order = JSON key order) ------------------------------------------

#[derive(Serialize, Clone, Copy)]
struct Time {
    sec: u64,
    nsec: u32,
}

impl Time {
    fn from_ns(ns: u64) -> Self {
        Time {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Duration {
    sec: i64,
    nsec: u32,
}

#[derive(Serialize, Clone, Copy)]
struct Vec3 {
    x: f64,
    y: f64,
    z: f64,
}

impl From<[f64; 3]> for Vec3 {
    fn from(v: [f64; 3]) -> Self {
        Vec3 {
            x: v[0],
            y: v[1],
            z: v[2],
        }
    }
}

impl From<Vector3<f64>> for Vec3 {
    fn from(v: Vector3<f64>) -> Self {
        Vec3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl From<[f64; 4]> for Quat {
    fn from(q: [f64; 4]) -> Self {
        Quat {
            x: q[0],
            y: q[1],
            z: q[2],
            w: q[3],
        }
    }
}

impl From<&Matrix3<f64>> for Quat {
    fn from(R: &Matrix3<f64>) -> Self {
        Quat::from(matrix_to_quaternion(R))
    }
}

const IDENTITY: Quat = Quat {
    x: 0.0,
    y: 0.0,
    z: 0.0,
    w: 1.0,
};

#[derive(Serialize)]
struct FrameTransform<'a> {
    timestamp: Time,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: Vec3,
    rotation: Quat,
}

#[derive(Serialize)]
struct FrameTransforms<'a> {
    transforms: &'a [FrameTransform<'a>],
}

#[derive(Serialize, Clone, Copy)]
struct Pose {
    position: Vec3,
    orientation: Quat,
}

#[derive(Serialize, Clone, Copy)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

#[derive(Serialize)]
struct Cube {
    pose: Pose,
    size: Vec3,
    color: Color,
}

#[derive(Serialize)]
struct Cylinder {
    pose: Pose,
    size: Vec3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

#[derive(Serialize)]
struct Sphere {
    pose: Pose,
    size: Vec3,
    color: Color,
}

#[derive(Serialize)]
struct KeyValue {
    key: &'static str,
    value: String,
}

/// Placeholder element type of the primitive arrays we leave empty.
type Unused = [u8; 0];

#[derive(Serialize)]
struct SceneEntity {
    timestamp: Time,
    frame_id: String,
    id: String,
    lifetime: Duration,
    frame_locked: bool,
    metadata: Vec<KeyValue>,
    arrows: Vec<Unused>,
    cubes: Vec<Cube>,
    spheres: Vec<Sphere>,
    cylinders: Vec<Cylinder>,
    lines: Vec<Unused>,
    triangles: Vec<Unused>,
    texts: Vec<Unused>,
    models: Vec<Unused>,
}

impl SceneEntity {
    fn new(timestamp: Time, frame_id: &str, id: String, kind: &str) -> Self {
        SceneEntity {
            timestamp,
            frame_id: frame_id.to_owned(),
            id,
            lifetime: Duration { sec: 0, nsec: 0 },
            frame_locked: true,
            metadata: vec![KeyValue {
                key: "part",
                value: kind.to_owned(),
            }],
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }
}

#[derive(Serialize)]
struct SceneUpdate {
    deletions: Vec<Unused>,
    entities: Vec<SceneEntity>,
}

#[derive(Serialize)]
struct UavState {
    timestamp: Time,
    step: u64,
    position_m: Vec3,
    velocity_m_s: Vec3,
    roll_rad: f64,
    pitch_rad: f64,
    yaw_rad: f64,
    roll_deg: f64,
    pitch_deg: f64,
    yaw_deg: f64,
    angular_velocity_rad_s: Vec3,
    orientation: Quat,
}

#[derive(Serialize)]
struct ArmJoints<'a> {
    timestamp: Time,
    step: u64,
    name: &'a [String],
    unit: &'a [&'static str],
    position_rad: &'a [f64],
    /// `None` (JSON null) for a prismatic joint, whose position is a length.
    position_deg: &'a [Option<f64>],
    velocity_rad_s: &'a [f64],
    torque_n_m: &'a [f64],
}

#[derive(Serialize)]
struct Rotors<'a> {
    timestamp: Time,
    step: u64,
    speed_rad_s: &'a [f64],
    speed_fraction: &'a [f64],
    thrust_n: &'a [f64],
    total_thrust_n: f64,
}

#[derive(Serialize)]
/// `aeromanip.ReactionWrench`, and `aeromanip.ExternalWrench`'s wrench.
struct Wrench<'a> {
    timestamp: Time,
    step: u64,
    frame_id: &'a str,
    force_n: Vec3,
    torque_n_m: Vec3,
}

#[derive(Serialize)]
/// `aeromanip.ExternalWrench`: the wrench from outside, and the drag beside it.
struct ExternalWrench<'a> {
    #[serde(flatten)]
    wrench: Wrench<'a>,
    drag_force_n: Vec3,
}

#[derive(Serialize)]
struct Control {
    timestamp: Time,
    step: u64,
    u1_n: f64,
    u2_n_m: f64,
    u3_n_m: f64,
    u4_n_m: f64,
}

#[derive(Serialize)]
struct Allocation {
    timestamp: Time,
    step: u64,
    status: &'static str,
    saturated_rotors: u32,
}

fn allocation_status_name(code: AllocationCode) -> &'static str {
    match code {
        AllocationCode::Solved => "solved",
        AllocationCode::Saturated => "saturated",
        AllocationCode::FellBack => "fell_back",
    }
}

// ---- writing -------------------------------------------------------------------------------

/// Writes every record through an MCAP writer over `sink` and finishes it; `seekable`
/// says whether the writer may seek back in `sink` (a device or FIFO cannot).
fn write_records<W: Write + Seek>(
    path: &Path,
    run: &McapRun,
    plan: &Plan,
    sink: W,
    seekable: bool,
) -> Result<McapStats, LogError> {
    // The writer's I/O errors are reported as such: its own message ("I/O error from
    // writing…") would hide the cause, e.g. "No space left on device".
    let mcap_err = |source: mcap::McapError| match source {
        mcap::McapError::Io(source) => LogError::Io {
            path: path.to_owned(),
            source,
        },
        source => LogError::Mcap {
            path: path.to_owned(),
            source,
        },
    };
    let json_err = |source| LogError::Json {
        path: path.to_owned(),
        source,
    };
    let mut w = WriteOptions::new()
        .compression(Some(Compression::Lz4))
        .profile("")
        .disable_seeking(!seekable)
        .create(sink)
        .map_err(mcap_err)?;

    let mut schema_ids = BTreeMap::new();
    for (name, text) in SCHEMAS {
        let compact = minify_json(text);
        schema_ids.insert(
            name,
            w.add_schema(name, "jsonschema", compact.as_bytes())
                .map_err(mcap_err)?,
        );
    }
    let mut channel = [0u16; CHANNELS.len()];
    for (c, (topic, schema)) in CHANNELS.iter().enumerate() {
        channel[c] = w
            .add_channel(schema_ids[schema], topic, "json", &BTreeMap::new())
            .map_err(mcap_err)?;
    }
    let [tf_ch, scene_ch, uav_ch, joints_ch, rotors_ch, wrench_ch, control_ch, alloc_ch, external_ch] =
        channel;

    for record in metadata_records(run) {
        w.write_metadata(&record).map_err(mcap_err)?;
    }

    let log = run.log;
    let n = log.len();
    let nj = log.joint_count();
    let nr = log.rotor_count;
    let mut sequence = [0u32; CHANNELS.len()];
    let mut message_count = 0u64;
    let mut buf = Vec::with_capacity(4096);
    let mut emit = |w: &mut mcap::Writer<W>, channel_id: u16, log_time: u64, data: &[u8]| {
        let slot = channel.iter().position(|&c| c == channel_id).unwrap_or(0);
        let header = MessageHeader {
            channel_id,
            sequence: sequence[slot],
            log_time,
            publish_time: log_time,
        };
        sequence[slot] += 1;
        message_count += 1;
        w.write_to_known_channel(&header, data).map_err(mcap_err)
    };

    let model = run.model;
    let mut data = Data::new(model);
    let mut q = model.neutral_configuration();

    // The scene at the first sample (time 0 for an empty log), with the payload where
    // the gripper will pick it up.
    let t0_ns = if n > 0 { log.log_time_ns(0) } else { 0 };
    let mut scene = scene_update(run, plan, Time::from_ns(t0_ns));
    if let Some(pp) = &plan.payload {
        plan.configuration_at(log, pp.attach, &mut q);
        forward_kinematics(model, &mut data, &q);
        let spot = frame_pose(model, &data, pp.frame);
        scene
            .entities
            .push(pp.entity(Time::from_ns(t0_ns), WORLD_FRAME, &spot));
    }
    buf.clear();
    serde_json::to_writer(&mut buf, &scene).map_err(json_err)?;
    emit(&mut w, scene_ch, t0_ns, &buf)?;
    let frame_names: Vec<&str> = plan
        .frames
        .iter()
        .map(|&f| model.frames()[f].name.as_str())
        .collect();
    let mut transforms = Vec::with_capacity(model.body_count() + plan.frames.len());
    let mut position_deg = vec![None; nj];
    let mut speed_fraction = vec![0.0; nr];

    for k in 0..n {
        let t_ns = log.log_time_ns(k);
        let stamp = Time::from_ns(t_ns);
        let step = log.step[k];

        // /tf: the base pose straight from the log, the arm from forward kinematics.
        let (p, quat) = (log.position_m[k], log.quaternion_xyzw[k]);
        plan.configuration_at(log, k, &mut q);
        forward_kinematics(model, &mut data, &q);
        transforms.clear();
        transforms.push(FrameTransform {
            timestamp: stamp,
            parent_frame_id: WORLD_FRAME,
            child_frame_id: &plan.root_name,
            translation: p.into(),
            rotation: quat.into(),
        });
        for (i, body) in model.bodies().iter().enumerate().skip(1) {
            let X = &data.X_parent[i];
            let parent = body
                .parent
                .map_or(WORLD_FRAME, |p| model.bodies()[p].name.as_str());
            transforms.push(frame_transform(stamp, parent, &body.name, X));
        }
        for (&f, name) in plan.frames.iter().zip(&frame_names) {
            let frame = &model.frames()[f];
            transforms.push(frame_transform(
                stamp,
                &model.bodies()[frame.body].name,
                name,
                &frame.placement,
            ));
        }
        buf.clear();
        serde_json::to_writer(
            &mut buf,
            &FrameTransforms {
                transforms: &transforms,
            },
        )
        .map_err(json_err)?;
        emit(&mut w, tf_ch, t_ns, &buf)?;

        // The payload: on its frame from the grasp, then left where it was let go.
        if let Some(pp) = &plan.payload {
            let frame = &model.frames()[pp.frame];
            let mut moved = |entity: SceneEntity| {
                buf.clear();
                let update = SceneUpdate {
                    deletions: Vec::new(),
                    entities: vec![entity],
                };
                serde_json::to_writer(&mut buf, &update).map_err(json_err)?;
                emit(&mut w, scene_ch, t_ns, &buf)
            };
            if k == pp.attach {
                moved(pp.entity(stamp, &frame.name, &Transform::identity()))?;
            }
            if pp.release == Some(k) {
                let spot = frame_pose(model, &data, pp.frame);
                moved(pp.entity(stamp, WORLD_FRAME, &spot))?;
            }
        }

        let att = log.attitude_rad[k];
        let msg = UavState {
            timestamp: stamp,
            step,
            position_m: p.into(),
            velocity_m_s: log.velocity_m_s[k].into(),
            roll_rad: att[0],
            pitch_rad: att[1],
            yaw_rad: att[2],
            roll_deg: att[0].to_degrees(),
            pitch_deg: att[1].to_degrees(),
            yaw_deg: att[2].to_degrees(),
            angular_velocity_rad_s: log.angular_velocity_rad_s[k].into(),
            orientation: quat.into(),
        };
        buf.clear();
        serde_json::to_writer(&mut buf, &msg).map_err(json_err)?;
        emit(&mut w, uav_ch, t_ns, &buf)?;

        let joints = log.joints_at(k);
        for ((d, r), unit) in position_deg.iter_mut().zip(joints).zip(&plan.joint_unit) {
            *d = (*unit == "rad").then(|| r.to_degrees());
        }
        let rows = k * nj..(k + 1) * nj;
        let msg = ArmJoints {
            timestamp: stamp,
            step,
            name: &log.joint_names,
            unit: &plan.joint_unit,
            position_rad: joints,
            position_deg: &position_deg,
            velocity_rad_s: &log.joint_velocity_rad_s[rows.clone()],
            torque_n_m: &log.joint_torque_n_m[rows],
        };
        buf.clear();
        serde_json::to_writer(&mut buf, &msg).map_err(json_err)?;
        emit(&mut w, joints_ch, t_ns, &buf)?;

        let speeds = log.rotor_speeds_at(k);
        for ((fr, s), max) in speed_fraction
            .iter_mut()
            .zip(speeds)
            .zip(&plan.speed_max_rad_s)
        {
            *fr = s / max;
        }
        let thrust = &log.rotor_thrust_n[k * nr..(k + 1) * nr];
        let msg = Rotors {
            timestamp: stamp,
            step,
            speed_rad_s: speeds,
            speed_fraction: &speed_fraction,
            thrust_n: thrust,
            total_thrust_n: thrust.iter().sum(),
        };
        buf.clear();
        serde_json::to_writer(&mut buf, &msg).map_err(json_err)?;
        emit(&mut w, rotors_ch, t_ns, &buf)?;

        let msg = Wrench {
            timestamp: stamp,
            step,
            frame_id: &plan.root_name,
            force_n: log.reaction_force_n[k].into(),
            torque_n_m: log.reaction_torque_n_m[k].into(),
        };
        buf.clear();
        serde_json::to_writer(&mut buf, &msg).map_err(json_err)?;
        emit(&mut w, wrench_ch, t_ns, &buf)?;

        let u = log.control_u[k];
        let msg = Control {
            timestamp: stamp,
            step,
            u1_n: u[0],
            u2_n_m: u[1],
            u3_n_m: u[2],
            u4_n_m: u[3],
        };
        buf.clear();
        serde_json::to_writer(&mut buf, &msg).map_err(json_err)?;
        emit(&mut w, control_ch, t_ns, &buf)?;

        let msg = Allocation {
            timestamp: stamp,
            step,
            status: allocation_status_name(log.allocation_status[k]),
            saturated_rotors: log.saturated_rotors[k],
        };
        buf.clear();
        serde_json::to_writer(&mut buf, &msg).map_err(json_err)?;
        emit(&mut w, alloc_ch, t_ns, &buf)?;

        let msg = ExternalWrench {
            wrench: Wrench {
                timestamp: stamp,
                step,
                frame_id: WORLD_FRAME,
                force_n: log.external_force_n[k].into(),
                torque_n_m: log.external_torque_n_m[k].into(),
            },
            drag_force_n: log.drag_force_n[k].into(),
        };
        buf.clear();
        serde_json::to_writer(&mut buf, &msg).map_err(json_err)?;
        emit(&mut w, external_ch, t_ns, &buf)?;
    }

    w.finish().map_err(mcap_err)?;
    let mut sink = w.into_inner();
    let io = |source| LogError::Io {
        path: path.to_owned(),
        source,
    };
    sink.flush().map_err(io)?;
    // The writer ends at the end of the file, seekable or not (`NoSeek` counts).
    let bytes = sink.stream_position().map_err(io)?;
    Ok(McapStats {
        sample_count: n,
        message_count,
        channel_count: CHANNELS.len(),
        bytes,
    })
}

/// `text` without the whitespace between JSON tokens (key order kept, strings untouched).
fn minify_json(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let (mut in_string, mut escaped) = (false, false);
    for c in text.chars() {
        if in_string {
            out.push(c);
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
            }
        } else if c == '"' {
            in_string = true;
            out.push(c);
        } else if !c.is_whitespace() {
            out.push(c);
        }
    }
    out
}

fn frame_transform<'a>(
    timestamp: Time,
    parent: &'a str,
    child: &'a str,
    X: &Transform,
) -> FrameTransform<'a> {
    FrameTransform {
        timestamp,
        parent_frame_id: parent,
        child_frame_id: child,
        translation: X.translation.into(),
        rotation: Quat::from(&X.rotation),
    }
}

/// The `aeromanip.run` record, and `aeromanip.summary` when a summary is given.
fn metadata_records(run: &McapRun) -> Vec<Metadata> {
    let log = run.log;
    let mut m = BTreeMap::new();
    m.insert("scenario".to_owned(), run.scenario.to_owned());
    m.insert("model_kind".to_owned(), run.model_kind.to_owned());
    m.insert(
        "aeromanip_version".to_owned(),
        env!("CARGO_PKG_VERSION").to_owned(),
    );
    m.insert("model".to_owned(), run.model.name.clone());
    m.insert("vehicle".to_owned(), run.vehicle.name().to_owned());
    m.insert("step_ns".to_owned(), log.step_ns.to_string());
    m.insert("sample_count".to_owned(), log.len().to_string());
    m.insert("joint_names".to_owned(), log.joint_names.join(","));
    m.insert("rotor_count".to_owned(), log.rotor_count.to_string());
    let mut records = vec![Metadata {
        name: "aeromanip.run".to_owned(),
        metadata: m,
    }];
    if let Some(summary) = run.summary_json {
        let mut s = BTreeMap::new();
        match summary {
            serde_json::Value::Object(map) => {
                for (key, value) in map {
                    let text = match value {
                        serde_json::Value::String(t) => t.clone(),
                        other => other.to_string(),
                    };
                    s.insert(key.clone(), text);
                }
            }
            other => {
                s.insert("summary".to_owned(), other.to_string());
            }
        }
        records.push(Metadata {
            name: "aeromanip.summary".to_owned(),
            metadata: s,
        });
    }
    if let Some(record) = run.scenario_record {
        let mut m = BTreeMap::from([("toml".to_owned(), record.toml.to_owned())]);
        if record.inputs_given > 0 {
            m.insert("inputs_given".to_owned(), record.inputs_given.to_string());
        }
        for (path, text) in record.files {
            m.insert(format!("{FILE_KEY}{}", path.display()), text.clone());
        }
        records.push(Metadata {
            name: SCENARIO_RECORD.to_owned(),
            metadata: m,
        });
    }
    records
}

/// The metadata record with the scenario as run (its key `toml`).
pub const SCENARIO_RECORD: &str = "aeromanip.scenario";

/// The prefix of a key of the scenario record that holds a file's text (`file:PATH`).
pub const FILE_KEY: &str = "file:";

// ---- scene geometry ------------------------------------------------------------------------

const CARBON: Color = rgba(0.15, 0.15, 0.17, 1.0);
const BATTERY: Color = rgba(0.85, 0.72, 0.12, 1.0);
const ROTOR_CCW: Color = rgba(0.20, 0.45, 0.90, 0.45);
const ROTOR_CW: Color = rgba(0.90, 0.30, 0.20, 0.45);
const MOTOR: Color = rgba(0.35, 0.35, 0.38, 1.0);
const ALUMINIUM: Color = rgba(0.75, 0.75, 0.78, 1.0);
/// A URDF visual whose material gives no colour.
const UNPAINTED: Color = rgba(0.6, 0.6, 0.6, 1.0);
const SERVO: Color = rgba(0.10, 0.10, 0.10, 1.0);
const GRIPPER: Color = rgba(0.95, 0.55, 0.10, 1.0);
const PAYLOAD: Color = rgba(0.20, 0.65, 0.30, 1.0);

/// Quaternion turning +z onto the direction `d` (identity for a zero vector).
fn quat_z_to(d: &Vector3<f64>) -> Quat {
    let n = d.norm();
    if n < 1e-12 {
        return IDENTITY;
    }
    let u = d / n;
    let c = u.z; // cos of the angle between +z and u
    if c < -1.0 + 1e-12 {
        return Quat {
            x: 1.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
        };
    }
    // Half-angle form: q = (z × u, 1 + z·u) normalised.
    let axis = Vector3::z().cross(&u);
    let w = 1.0 + c;
    let norm = (axis.norm_squared() + w * w).sqrt();
    Quat {
        x: axis.x / norm,
        y: axis.y / norm,
        z: axis.z / norm,
        w: w / norm,
    }
}

/// A cylinder of diameter `diameter` from point `a` to point `b`.
fn segment(a: Vector3<f64>, b: Vector3<f64>, diameter: f64, color: Color) -> Cylinder {
    let d = b - a;
    Cylinder {
        pose: Pose {
            position: ((a + b) * 0.5).into(),
            orientation: quat_z_to(&d),
        },
        size: Vec3 {
            x: diameter,
            y: diameter,
            z: d.norm(),
        },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color,
    }
}

/// A box of `size` centred at `c`, its z axis along `dir`.
fn block(c: Vector3<f64>, dir: &Vector3<f64>, size: [f64; 3], color: Color) -> Cube {
    Cube {
        pose: Pose {
            position: c.into(),
            orientation: quat_z_to(dir),
        },
        size: size.into(),
        color,
    }
}

/// The URDF's visuals, one entity per link on the link's frame (every link is one in
/// `/tf`: a body, or an operational frame for a link on a fixed joint).
fn urdf_visual_entities(visuals: &[LinkVisual], stamp: Time) -> Vec<SceneEntity> {
    let mut entities: Vec<SceneEntity> = Vec::new();
    for v in visuals {
        let at = entities.iter().position(|e| e.frame_id == v.link);
        let e = match at {
            Some(k) => &mut entities[k],
            None => {
                let id = format!("visual_{}", v.link);
                entities.push(SceneEntity::new(stamp, &v.link, id, "urdf_visual"));
                entities.last_mut().expect("just pushed")
            }
        };
        let color = v.rgba.map_or(UNPAINTED, |[r, g, b, a]| rgba(r, g, b, a));
        let pose = |offset: Vector3<f64>| Pose {
            position: (v.pose.translation + v.pose.rotation * offset).into(),
            orientation: Quat::from(&v.pose.rotation),
        };
        let ball = |radius: f64, offset| Sphere {
            pose: pose(offset),
            size: [2.0 * radius; 3].into(),
            color,
        };
        match &v.shape {
            VisualShape::Box(size) => e.cubes.push(Cube {
                pose: pose(Vector3::zeros()),
                size: (*size).into(),
                color,
            }),
            VisualShape::Cylinder { radius, length } => {
                e.cylinders
                    .push(tube(pose(Vector3::zeros()), *radius, *length, color))
            }
            VisualShape::Sphere { radius } => e.spheres.push(ball(*radius, Vector3::zeros())),
            VisualShape::Capsule { radius, length } => {
                e.cylinders
                    .push(tube(pose(Vector3::zeros()), *radius, *length, color));
                for end in [0.5 * length, -0.5 * length] {
                    e.spheres.push(ball(*radius, Vector3::new(0.0, 0.0, end)));
                }
            }
            VisualShape::Mesh { filename } => e.metadata.push(KeyValue {
                key: "mesh_not_drawn",
                value: filename.clone(),
            }),
        }
    }
    entities
}

/// A cylinder of `radius` and `length` along its pose's z.
fn tube(pose: Pose, radius: f64, length: f64, color: Color) -> Cylinder {
    Cylinder {
        pose,
        size: Vec3 {
            x: 2.0 * radius,
            y: 2.0 * radius,
            z: length,
        },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color,
    }
}

/// Airframe, rotor discs, arm links and tool of the model, each locked to its frame.
fn scene_update(run: &McapRun, plan: &Plan, stamp: Time) -> SceneUpdate {
    let model = run.model;
    let rotors = run.vehicle.rotors();
    let mut entities = Vec::new();

    // The links the URDFs draw themselves; the generic parts stand in for the others.
    let drawn: std::collections::HashSet<&str> = (run.visuals.iter())
        .filter(|v| !matches!(v.shape, VisualShape::Mesh { .. }))
        .map(|v| v.link.as_str())
        .collect();
    entities.extend(urdf_visual_entities(run.visuals, stamp));

    // Airframe on the root body: booms from the hub to each rotor, centre plate, batteries.
    let mut body = SceneEntity::new(stamp, &plan.root_name, "airframe".into(), "airframe");
    let hub_height = if rotors.is_empty() {
        0.0
    } else {
        rotors.iter().map(|r| r.position_m.z).sum::<f64>() / rotors.len() as f64
    };
    let radius = rotors
        .iter()
        .map(|r| r.position_m.xy().norm())
        .fold(0.0, f64::max);
    let plate_diameter = if radius > 0.0 {
        (0.6 * radius).clamp(0.1, 0.4)
    } else {
        0.3
    };
    let hub = Vector3::new(0.0, 0.0, hub_height);
    body.cylinders.push(Cylinder {
        pose: Pose {
            position: hub.into(),
            orientation: IDENTITY,
        },
        size: Vec3 {
            x: plate_diameter,
            y: plate_diameter,
            z: 0.04,
        },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color: CARBON,
    });
    for r in rotors {
        let end = Vector3::new(r.position_m.x, r.position_m.y, hub_height);
        if (end - hub).norm() > 1e-9 {
            body.cylinders.push(segment(hub, end, 0.025, CARBON));
        }
    }
    body.cubes.push(block(
        Vector3::new(0.0, 0.0, -0.04),
        &Vector3::z(),
        [0.20, 0.15, 0.08],
        BATTERY,
    ));
    if !drawn.contains(plan.root_name.as_str()) {
        entities.push(body);
    }

    // Rotors: a motor can and a translucent disc per rotor, coloured by spin direction.
    let mut spacing = f64::INFINITY;
    for (i, a) in rotors.iter().enumerate() {
        for b in &rotors[i + 1..] {
            spacing = spacing.min((a.position_m - b.position_m).norm());
        }
    }
    let disc = if spacing.is_finite() {
        (0.9 * spacing).min(0.5)
    } else {
        0.38
    };
    for (i, r) in rotors.iter().enumerate() {
        let mut e = SceneEntity::new(stamp, &plan.root_name, format!("rotor_{i}"), "rotor");
        let axis = r.axis_B;
        let orientation = quat_z_to(&axis);
        let unit = axis.normalize();
        e.cylinders.push(Cylinder {
            pose: Pose {
                position: (r.position_m - unit * 0.02).into(),
                orientation,
            },
            size: Vec3 {
                x: 0.045,
                y: 0.045,
                z: 0.04,
            },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: MOTOR,
        });
        e.cylinders.push(Cylinder {
            pose: Pose {
                position: (r.position_m + unit * 0.005).into(),
                orientation,
            },
            size: Vec3 {
                x: disc,
                y: disc,
                z: 0.006,
            },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: if r.spin == Spin::Ccw {
                ROTOR_CCW
            } else {
                ROTOR_CW
            },
        });
        e.metadata.push(KeyValue {
            key: "spin",
            value: if r.spin == Spin::Ccw { "ccw" } else { "cw" }.into(),
        });
        entities.push(e);
    }

    // Arm links: a servo at the joint, a tube from the joint to the next joint (or tool
    // frame, or twice the centre of mass for a leaf link).
    for (i, b) in model.bodies().iter().enumerate().skip(1) {
        if drawn.contains(b.name.as_str()) {
            continue;
        }
        let mut e = SceneEntity::new(stamp, &b.name, format!("link_{}", b.name), "arm_link");
        let origin = Vector3::zeros();
        let end = model
            .children(i)
            .first()
            .map(|&c| model.joints()[c].placement.translation)
            .or_else(|| {
                model
                    .frames()
                    .iter()
                    .find(|f| f.body == i)
                    .map(|f| f.placement.translation)
            })
            .unwrap_or(b.inertia.com * 2.0);
        if end.norm() > 1e-9 {
            e.cylinders.push(segment(origin, end, 0.025, ALUMINIUM));
        }
        if let Some(axis) = model.joints()[i].subspace().map(|s| s.angular) {
            if axis.norm() > 0.5 {
                e.cylinders.push(Cylinder {
                    pose: Pose {
                        position: origin.into(),
                        orientation: quat_z_to(&axis),
                    },
                    size: Vec3 {
                        x: 0.04,
                        y: 0.04,
                        z: 0.045,
                    },
                    bottom_scale: 1.0,
                    top_scale: 1.0,
                    color: SERVO,
                });
            }
        }
        entities.push(e);
    }

    // Operational frames: the arm mount on the airframe, a gripper block at a tool frame.
    for &f in &plan.frames {
        let frame = &model.frames()[f];
        if drawn.contains(frame.name.as_str()) {
            continue;
        }
        if frame.body == 0 {
            let mut e =
                SceneEntity::new(stamp, &frame.name, format!("mount_{}", frame.name), "mount");
            e.cubes.push(block(
                Vector3::zeros(),
                &Vector3::z(),
                [0.04, 0.03, 0.05],
                SERVO,
            ));
            entities.push(e);
        } else {
            // Back toward the body origin, in the frame's axes: the gripper sits there.
            let back = frame.placement.rotation.transpose() * (-frame.placement.translation);
            let dir = if back.norm() > 1e-9 {
                back.normalize()
            } else {
                Vector3::z()
            };
            let mut e =
                SceneEntity::new(stamp, &frame.name, format!("tool_{}", frame.name), "tool");
            e.cubes
                .push(block(dir * 0.025, &dir, [0.03, 0.06, 0.05], GRIPPER));
            entities.push(e);
        }
    }

    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// The summary a log stores: everything but the wall-clock fields, so that a repeated
/// run writes a bit-identical file.
pub fn deterministic_summary(summary: &aeromanip_core::sim::RunSummary) -> serde_json::Value {
    let mut value = serde_json::to_value(summary).unwrap_or_default();
    if let Some(map) = value.as_object_mut() {
        map.remove("wall_s");
        map.remove("realtime_factor");
    }
    value
}

/// Writes a finished run of `scenario` with model `kind`: the coupled model gives the 3D
/// view whatever model ran, and the summary is stored without its wall-clock fields. The
/// CLI and the Python package both write logs through this, so their files are identical.
pub fn write_run_mcap(
    path: &Path,
    scenario: &aeromanip_core::sim::Scenario,
    kind: aeromanip_core::sim::ModelKind,
    log: &SimLog,
    summary: &aeromanip_core::sim::RunSummary,
) -> Result<McapStats, LogError> {
    write_run_mcap_interruptible(path, scenario, kind, log, summary, 0, None)
}

/// [`write_run_mcap`] of a run given `inputs_given` inputs besides its scenario
/// ([`ScenarioRecord::inputs_given`]), stopped by `interrupt` where given, as
/// [`write_mcap_interruptible`].
pub fn write_run_mcap_interruptible(
    path: &Path,
    scenario: &aeromanip_core::sim::Scenario,
    kind: aeromanip_core::sim::ModelKind,
    log: &SimLog,
    summary: &aeromanip_core::sim::RunSummary,
    inputs_given: usize,
    interrupt: Option<Interrupt>,
) -> Result<McapStats, LogError> {
    let model = aeromanip_core::sim::assembly::coupled_model(scenario, 0.0).map_err(|e| {
        LogError::Input {
            path: path.to_owned(),
            reason: e.to_string(),
        }
    })?;
    let summary_json = deterministic_summary(summary);
    let scenario_toml = scenario.to_toml().map_err(|e| LogError::Input {
        path: path.to_owned(),
        reason: e.to_string(),
    })?;
    let mut visuals = scenario.body_urdf.visuals();
    visuals.extend(scenario.arm_urdf.iter().flat_map(|arm| arm.visuals()));
    let run = McapRun {
        scenario: &scenario.file.name,
        model_kind: kind.name(),
        model: &model,
        vehicle: &scenario.vehicle,
        log,
        summary_json: Some(&summary_json),
        scenario_record: Some(ScenarioRecord {
            toml: &scenario_toml,
            inputs_given,
            files: &scenario.source_files,
        }),
        visuals: &visuals,
        payload: logged_payload(scenario, summary, log.step_ns),
    };
    write_mcap_interruptible(path, &run, interrupt)
}

/// The scenario's payload as the run held it: its grasp and release at the steps the
/// run applied them (`summary.events`); none when it has no mass or was never grasped.
fn logged_payload<'a>(
    scenario: &'a aeromanip_core::sim::Scenario,
    summary: &aeromanip_core::sim::RunSummary,
    step_ns: u64,
) -> Option<LoggedPayload<'a>> {
    let p = scenario.file.payload.as_ref().filter(|p| p.mass_kg > 0.0)?;
    // An event's time is its step times the step (s): back to the step, exactly, then
    // to log time as the log's samples have it (a step of 1/3 ms is no whole ns).
    let log_time_ns = |field: &str| {
        let event = summary
            .events
            .iter()
            .find(|e| e.field == field && e.happened)?;
        let step = (event.time_s / summary.step_s).round();
        (step.is_finite() && step >= 0.0).then_some(())?;
        (step as u64).checked_mul(step_ns)
    };
    Some(LoggedPayload {
        mass_kg: p.mass_kg,
        frame: &p.frame,
        attach_ns: log_time_ns("payload.attach_at_s")?,
        release_ns: log_time_ns("payload.release_at_s"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_schemas_parse_and_are_titled_by_their_name() {
        for (name, text) in SCHEMAS {
            let v: serde_json::Value =
                serde_json::from_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(v["title"], name, "schema title");
            assert_eq!(v["type"], "object");
        }
        for (_, schema) in CHANNELS {
            assert!(SCHEMAS.iter().any(|(n, _)| *n == schema));
        }
    }

    #[test]
    fn minified_schemas_are_the_same_json() {
        for (name, text) in SCHEMAS {
            let compact = minify_json(text);
            assert!(
                compact.len() < text.len() && !compact.contains('\n'),
                "{name}"
            );
            let a: serde_json::Value = serde_json::from_str(text).unwrap();
            let b: serde_json::Value = serde_json::from_str(&compact).unwrap();
            assert_eq!(a, b, "{name}");
        }
        assert_eq!(
            minify_json(r#"{ "a b": "c \" d" , "e": [1, 2] }"#),
            r#"{"a b":"c \" d","e":[1,2]}"#
        );
    }

    #[test]
    fn time_splits_nanoseconds() {
        let t = Time::from_ns(12_345_678_901);
        assert_eq!((t.sec, t.nsec), (12, 345_678_901));
    }

    #[test]
    fn quat_z_to_turns_z_onto_direction() {
        for d in [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(0.0, -2.0, 0.0),
            Vector3::new(0.0, 0.0, 3.0),
            Vector3::new(0.0, 0.0, -1.0),
            Vector3::new(0.3, -0.4, 0.5),
        ] {
            let q = quat_z_to(&d);
            let uq = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q.w, q.x, q.y, q.z,
            ));
            let z = uq * Vector3::z();
            assert!((z - d.normalize()).norm() < 1e-12, "{d:?} -> {z:?}");
        }
    }

    #[test]
    fn empty_primitive_arrays_serialise_as_empty_json_arrays() {
        let e = SceneEntity::new(Time::from_ns(0), "base_link", "x".into(), "test");
        let v = serde_json::to_value(&e).unwrap();
        assert_eq!(v["arrows"], serde_json::json!([]));
        assert_eq!(v["lifetime"], serde_json::json!({"sec": 0, "nsec": 0}));
    }
}
