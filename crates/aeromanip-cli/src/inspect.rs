//! `inspect`: what a URDF, a vehicle file, a scenario or an MCAP log holds, as text or
//! (`--json`) as one JSON object with the same facts in SI units (an infinite limit is
//! `null`).

use aeromanip_core::algorithms::{center_of_mass, forward_kinematics};
use aeromanip_core::data::Data;
use aeromanip_core::model::{BaseKind, Joint, JointKind, Model, UrdfSource};
use aeromanip_core::sim::assembly::coupled_model;
use aeromanip_core::sim::{is_shipped_name, looks_like_path, RunPlan, Scenario, Simulation};
use aeromanip_core::vehicle::Vehicle;
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::Path;

/// What `inspect` prints, and a problem it found in what it printed (the command then
/// fails, after printing: a vehicle whose airframe does not load).
pub struct Inspected {
    /// The report.
    pub text: String,
    /// Why the file would not work where it is used.
    pub problem: Option<String>,
}

impl From<String> for Inspected {
    fn from(text: String) -> Self {
        Inspected {
            text,
            problem: None,
        }
    }
}

/// What `inspect` looks at: the file named, read once (a pipe cannot be read twice) and
/// told apart.
enum Subject {
    Scenario(Box<Scenario>),
    /// A URDF and its model: a rigid robot on a floating base (an airframe, a load), or
    /// an arm on its root fixed, as a scenario mounts it.
    Urdf(Box<(UrdfSource, Model)>),
    Vehicle(Box<Vehicle>),
    /// An MCAP log's bytes.
    Log(Vec<u8>),
}

/// The file `inspect` is given (`-`: standard input), loaded: a shipped scenario's name
/// (or `shipped:` name) first, as `run` takes it; an MCAP log by its magic bytes; a URDF
/// by its extension or its first `<`; a vehicle file by its `rotors` or `body_urdf`; else
/// a scenario.
fn subject(file: &str) -> Result<Subject, String> {
    let path = Path::new(file);
    let scenario = |name: &str| {
        let loaded = Scenario::load(name).map_err(|e| e.to_string());
        loaded.map(|sc| Subject::Scenario(Box::new(sc)))
    };
    // A shipped scenario's name first, as `run` takes it (a folder `hover` is not it).
    if is_shipped_name(file) {
        return scenario(file);
    }
    // A shipped scenario by its `shipped:` name too, as `run` takes it; another shipped
    // asset (`shipped:urdf/arm_3dof.urdf`) by its text.
    let scenario_asset = file.strip_prefix(aeromanip_core::assets::SHIPPED_PREFIX);
    if scenario_asset
        .is_some_and(|a| aeromanip_core::assets::normalize(a).starts_with("scenarios/"))
    {
        return scenario(file);
    }
    let read = match aeromanip_core::assets::shipped(file) {
        // `-`: what is on standard input, any of the kinds.
        None if file == crate::commands::STDIN => crate::commands::read_standard_input(),
        Some(text) => text
            .map(|t| t.as_bytes().to_vec())
            .map_err(std::io::Error::other),
        None => std::fs::read(path),
    };
    let bytes = match read {
        Ok(bytes) => bytes,
        // Not a path and not there: loading says it is not a shipped name.
        Err(_) if !path.exists() && !looks_like_path(file) => {
            return scenario(crate::commands::shipped_alias(file));
        }
        Err(e) => return Err(format!("cannot read '{file}': {e}")),
    };
    let stdin = file == crate::commands::STDIN;
    let (file, path) = match stdin {
        true => (
            crate::commands::STDIN_NAME,
            Path::new(crate::commands::STDIN_NAME),
        ),
        false => (file, path),
    };
    let extension = path.extension().map(|e| e.to_string_lossy().to_lowercase());
    if aeromanip_cli::mcap_info::is_mcap(&bytes) {
        return Ok(Subject::Log(bytes));
    }
    if bytes.is_empty() {
        return Err(format!("'{file}' is empty"));
    }
    if extension.as_deref() == Some("mcap") {
        // A log cut short still starts with the magic; one that does not is no log.
        return Err(format!(
            "'{file}' is not an MCAP log: it does not start with MCAP's magic bytes"
        ));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        format!(
            "'{file}' is not an MCAP log, and not text (a URDF, vehicle or scenario file): \
             byte {} is not UTF-8",
            e.utf8_error().valid_up_to()
        )
    })?;
    if extension.as_deref() == Some("urdf") || text.trim_start().starts_with('<') {
        let src = UrdfSource::from_str(&text, file).map_err(|e| e.in_file(file).to_string())?;
        let model = urdf_model(&src).map_err(|e| e.in_file(file).to_string())?;
        return Ok(Subject::Urdf(Box::new((src, model))));
    }
    // A vehicle file has rotors or a body URDF at its top level (a scenario has neither);
    // one that is only half written is still reported as a vehicle.
    // Not TOML at all: not a scenario either (it used to be reported as one).
    let top_level = text.parse::<toml::Table>().map_err(|e| {
        format!("'{file}' is not a URDF and not valid TOML (a vehicle or scenario file): {e}")
    })?;
    if top_level.contains_key("rotors") || top_level.contains_key("body_urdf") {
        let vehicle = Vehicle::from_file_text(&text, path).map_err(|e| e.to_string())?;
        return Ok(Subject::Vehicle(Box::new(vehicle)));
    }
    // Text without a file: its relative paths are relative to the working directory.
    let sc = match stdin {
        true => Scenario::from_toml_text(&text, file),
        false => Scenario::from_file_text(&text, path),
    };
    Ok(Subject::Scenario(Box::new(sc.map_err(|e| e.to_string())?)))
}

/// A URDF's model: a rigid robot (no moving joint) is an airframe or a load, on a floating
/// base as a scenario flies the airframe; else (or where its massless root cannot float)
/// an arm on its root fixed, as a scenario mounts it on the UAV, which carries it.
fn urdf_model(src: &UrdfSource) -> Result<Model, aeromanip_core::model::ModelError> {
    if src.first_moving_joint().is_none() {
        if let Ok(model) = Model::from_urdf(src, BaseKind::Floating) {
            return Ok(model);
        }
    }
    Model::from_urdf(src, BaseKind::Fixed)
}

/// Whether `model` floats (its first joint is free).
fn floats(model: &Model) -> bool {
    matches!(
        model.joints().first().map(|j| &j.kind),
        Some(JointKind::Free)
    )
}

/// For an arm on its fixed root: the root link's name, and the mass of every
/// `<inertial>` of the URDF (the root and the links fixed to it carry the rest).
fn fixed_root(src: &UrdfSource, file: &str) -> Result<(String, f64), String> {
    let root = src.root_link().map_err(|e| e.in_file(file).to_string())?;
    Ok((root.to_string(), src.total_mass()))
}

/// The name `inspect` gives `file` in what it prints: standard input's for `-`.
fn shown(file: &str) -> &str {
    match file == crate::commands::STDIN {
        true => crate::commands::STDIN_NAME,
        false => file,
    }
}

/// `inspect`: a URDF, a vehicle file, a scenario, or an MCAP log.
pub fn inspect_text(file: &str) -> Result<Inspected, String> {
    let subject = subject(file)?;
    let file = shown(file);
    match subject {
        Subject::Scenario(sc) => scenario_text(&sc),
        Subject::Urdf(urdf) => urdf_text(file, &urdf.0, &urdf.1).map(Into::into),
        Subject::Vehicle(vehicle) => {
            let (airframe, problem) = match airframe_text(&vehicle, file) {
                Ok(text) => (text, None),
                Err(why) => (String::new(), Some(why)),
            };
            let text = vehicle_text(&vehicle) + &airframe;
            Ok(Inspected { text, problem })
        }
        Subject::Log(bytes) => aeromanip_cli::mcap_info::inspect_text(file, &bytes).map(Into::into),
    }
}

/// `inspect --json`: the same facts as [`inspect_text`], as one JSON object with its
/// `kind` (`scenario`, `urdf`, `vehicle`, `log`), and the problem found (a vehicle whose
/// airframe does not load: its `airframe.error`).
pub fn inspect_json(file: &str) -> Result<(Value, Option<String>), String> {
    let subject = subject(file)?;
    let file = shown(file);
    let value = match subject {
        Subject::Scenario(sc) => return scenario_json(&sc),
        Subject::Urdf(urdf) => urdf_json(file, &urdf.0, &urdf.1)?,
        Subject::Vehicle(vehicle) => {
            let airframe = airframe_json(&vehicle, file);
            let problem = airframe.as_ref().err().cloned();
            let mut value = vehicle_json(&vehicle);
            value["kind"] = json!("vehicle");
            value["file"] = json!(file);
            value["airframe"] = match airframe {
                Ok(a) => a,
                Err(why) => json!({ "file": vehicle.body_urdf_path(), "error": why }),
            };
            return Ok((value, problem));
        }
        Subject::Log(bytes) => aeromanip_cli::mcap_info::inspect_json(file, &bytes)?,
    };
    Ok((value, None))
}

/// `inspect` of a URDF: its model, and for an arm the mass its fixed root carries, then
/// its limits that look like degrees.
fn urdf_text(file: &str, src: &UrdfSource, model: &Model) -> Result<String, String> {
    let mut out = urdf_model_text(file, src, model)?;
    for warning in model.limits_past_a_turn() {
        let _ = writeln!(out, "  warning: {warning}");
    }
    Ok(out)
}

fn urdf_model_text(file: &str, src: &UrdfSource, model: &Model) -> Result<String, String> {
    if floats(model) {
        let title = format!("URDF {file} (one rigid body, floating)");
        return Ok(model_text(model, &title));
    }
    let (root, every_inertial) = fixed_root(src, file)?;
    let mut out = model_text(model, &format!("URDF {file} (root link '{root}' fixed)"));
    let moving = model.total_mass();
    let _ = writeln!(
        out,
        "  root link '{root}' and the links fixed to it: {:.4} kg (carried by the mount); \
         every <inertial>: {every_inertial:.4} kg",
        every_inertial - moving
    );
    let _ = writeln!(
        out,
        "  payload frames once mounted as a scenario's arm (payload.frame): {}",
        payload_frames(&root, model).join(", ")
    );
    Ok(out)
}

/// The frames a payload can be held on once the arm of `model`, on its fixed root link
/// `root`, is mounted on the UAV: the root (fixed to the airframe then) and the links
/// fixed to a moving one (`model`'s frames), as the assembled model has them.
fn payload_frames<'m>(root: &'m str, model: &'m Model) -> Vec<&'m str> {
    let fixed = model.frames().iter().map(|f| f.name.as_str());
    std::iter::once(root).chain(fixed).collect()
}

fn urdf_json(file: &str, src: &UrdfSource, model: &Model) -> Result<Value, String> {
    let mut value = json!({
        "kind": "urdf",
        "file": file,
        "model": model_json(model),
        "warnings": model.limits_past_a_turn(),
    });
    if floats(model) {
        value["base"] = json!("floating");
        return Ok(value);
    }
    let (root, every_inertial) = fixed_root(src, file)?;
    let moving = model.total_mass();
    value["base"] = json!("fixed");
    value["root_link"] = json!(root);
    value["root_carried_mass_kg"] = json!(every_inertial - moving);
    value["payload_frames"] = json!(payload_frames(&root, model));
    value["inertial_mass_kg"] = json!(every_inertial);
    Ok(value)
}

/// `inspect` of a scenario: its coupled model, its vehicle, then what a run of it does
/// (or why it would be refused: the problem, after the rest is printed).
fn scenario_text(scenario: &Scenario) -> Result<Inspected, String> {
    let model = coupled_model(scenario, 0.0).map_err(|e| e.to_string())?;
    let mut text = model_text(
        &model,
        &format!("scenario {} ({})", scenario.file.name, scenario.source_name),
    );
    text.push_str(&vehicle_text(&scenario.vehicle));
    for line in settings_applied(scenario) {
        text.push_str(&format!("  applied above: {line}\n"));
    }
    let (plan, problem) = match Simulation::new(scenario) {
        Ok(sim) => (plan_text(&sim.plan()), None),
        Err(e) => (String::new(), Some(format!("a run of it is refused: {e}"))),
    };
    text.push_str(&plan);
    Ok(Inspected { text, problem })
}

/// What a run of the scenario does: its model and choices, length and rates, its
/// scheduled events and the warnings known before it runs.
fn plan_text(plan: &RunPlan) -> String {
    let mut out = format!(
        "run: {} model ({} UAV), allocator {}, arm {}, compensation {}\n",
        plan.model, plan.uav_model, plan.allocator, plan.arm_drive, plan.compensation
    );
    let _ = writeln!(
        out,
        "  {} s in {} steps of {} s; control at {} Hz, log at {} Hz ({} samples)",
        plan.duration_s,
        plan.steps,
        plan.step_s,
        plan.control_rate_hz,
        plan.log_rate_hz,
        plan.log_samples
    );
    if plan.wind_m_s != [0.0; 3] {
        let [x, y, z] = plan.wind_m_s;
        let _ = writeln!(
            out,
            "  wind [{x}, {y}, {z}] m/s, world axes (against the drag)"
        );
    }
    if plan.events.is_empty() {
        out.push_str("  no scheduled events\n");
    }
    for e in &plan.events {
        let _ = writeln!(
            out,
            "  event at {:>9.3} s  {} ({})",
            e.time_s, e.what, e.field
        );
    }
    for warning in &plan.warnings {
        let _ = writeln!(out, "  warning: {warning}");
    }
    out
}

/// The scenario's settings that changed the model or vehicle shown from what their files
/// say, as `key = value` lines: `arm_mass_scale` and each `vehicle_overrides` entry.
fn settings_applied(scenario: &Scenario) -> Vec<String> {
    let mut lines = Vec::new();
    if scenario.file.arm_mass_scale != 1.0 {
        lines.push(format!(
            "arm_mass_scale = {} (the arm's masses and inertias)",
            scenario.file.arm_mass_scale
        ));
    }
    if let Some(overrides) = &scenario.file.vehicle_overrides {
        dotted_entries(overrides, "vehicle_overrides", &mut lines);
    }
    lines
}

/// `table`'s leaves as `prefix.key = value` lines, tables entered.
fn dotted_entries(table: &toml::Table, prefix: &str, lines: &mut Vec<String>) {
    for (key, value) in table {
        match value {
            toml::Value::Table(inner) => dotted_entries(inner, &format!("{prefix}.{key}"), lines),
            _ => lines.push(format!("{prefix}.{key} = {value}")),
        }
    }
}

fn model_text(model: &Model, title: &str) -> String {
    let mut out = String::new();
    let mut data = Data::new(model);
    let q = model.neutral_configuration();
    forward_kinematics(model, &mut data, &q);
    let (mass, com) = center_of_mass(model, &data);
    let _ = writeln!(out, "{title}: model '{}'", model.name);
    let _ = writeln!(
        out,
        "  degrees of freedom nv = {}, configuration size nq = {}, bodies = {}",
        model.nv(),
        model.nq(),
        model.body_count()
    );
    let _ = writeln!(
        out,
        "  mass of the bodies {mass:.4} kg, centre of mass at q = 0: [{:.4}, {:.4}, {:.4}] m",
        com.x, com.y, com.z
    );
    let _ = writeln!(
        out,
        "  bodies (fixed links merged; CoM and inertia in the body's frame):"
    );
    for b in model.bodies() {
        let i = &b.inertia;
        let d = i.inertia_com;
        let _ = writeln!(
            out,
            "    {:<14} mass {:.4} kg, CoM [{:.4}, {:.4}, {:.4}] m, inertia about CoM diag [{:.4e}, {:.4e}, {:.4e}] kg·m²",
            b.name, i.mass, i.com.x, i.com.y, i.com.z, d[(0, 0)], d[(1, 1)], d[(2, 2)]
        );
    }
    let _ = writeln!(out, "  joints:");
    for j in model.joints() {
        let kind = match &j.kind {
            JointKind::Free => "free (6 DOF)".to_string(),
            // A URDF's `continuous` joint: revolute without position limits.
            JointKind::Revolute { axis } => format!(
                "{} about [{:.3}, {:.3}, {:.3}]",
                if unlimited_position(j) {
                    "continuous"
                } else {
                    "revolute"
                },
                axis.x,
                axis.y,
                axis.z
            ),
            JointKind::Prismatic { axis } => format!(
                "prismatic along [{:.3}, {:.3}, {:.3}]",
                axis.x, axis.y, axis.z
            ),
        };
        let _ = writeln!(out, "    {:<14} {kind}{}", j.name, limits_text(j));
    }
    if !model.frames().is_empty() {
        let names: Vec<&str> = model.frames().iter().map(|f| f.name.as_str()).collect();
        let _ = writeln!(out, "  frames: {}", names.join(", "));
    }
    out
}

/// Whether `j` has no position limits (both infinite).
fn unlimited_position(j: &Joint) -> bool {
    j.limits.lower == f64::NEG_INFINITY && j.limits.upper == f64::INFINITY
}

/// `x` with its unit, or "unlimited" (an infinite limit).
fn limit(x: f64, unit: &str) -> String {
    match x.is_infinite() {
        true => "unlimited".into(),
        false => format!("{x} {unit}"),
    }
}

/// A joint's limits in its own units: a revolute joint's in degrees, N·m and rad/s, a
/// prismatic joint's (linear) in metres, N and m/s; a free joint has none.
fn limits_text(j: &Joint) -> String {
    let l = &j.limits;
    let (effort, speed) = match j.kind {
        JointKind::Prismatic { .. } => (limit(l.effort, "N"), limit(l.velocity, "m/s")),
        _ => (limit(l.effort, "N·m"), limit(l.velocity, "rad/s")),
    };
    match j.kind {
        JointKind::Free => String::new(),
        JointKind::Revolute { .. } if unlimited_position(j) => {
            format!(", no position limits, effort {effort}, speed {speed}")
        }
        JointKind::Revolute { .. } => format!(
            ", limits [{:.1}°, {:.1}°], effort {effort}, speed {speed}",
            l.lower.to_degrees(),
            l.upper.to_degrees(),
        ),
        JointKind::Prismatic { .. } => format!(
            ", limits [{:.3}, {:.3}] m, effort {effort}, speed {speed}",
            l.lower, l.upper
        ),
    }
}

/// A vehicle file's airframe: its path, mass and max thrust / weight (without an arm), or
/// why the URDF cannot be loaded: an error, as a scenario flying the vehicle would fail
/// there (a check of the file in a script must not pass).
fn airframe(v: &Vehicle, file: &str) -> Result<(f64, f64), String> {
    let path = v.body_urdf_path();
    let loaded =
        UrdfSource::from_file(path).and_then(|src| Model::from_urdf(&src, BaseKind::Floating));
    match loaded {
        Ok(model) => {
            let mass = model.total_mass();
            let weight = mass * aeromanip_core::model::STANDARD_GRAVITY_M_S2;
            Ok((mass, v.max_thrust_N() / weight))
        }
        Err(e) => {
            let path_text = path.to_string_lossy();
            let hint = aeromanip_core::sim::scenario::shipped_hint(&path_text, "vehicle.body_urdf")
                .map_or(String::new(), |h| format!("; {h}"));
            Err(format!(
                "vehicle '{file}': its airframe {} (body_urdf) cannot be loaded: {e}{hint}",
                path.display()
            ))
        }
    }
}

/// `inspect`'s line of a vehicle file's airframe ([`airframe`]).
fn airframe_text(v: &Vehicle, file: &str) -> Result<String, String> {
    let (mass, thrust_to_weight) = airframe(v, file)?;
    Ok(format!(
        "  airframe {}: mass {mass:.4} kg; max thrust / weight {thrust_to_weight:.2} (without an arm)\n",
        v.body_urdf_path().display(),
    ))
}

fn airframe_json(v: &Vehicle, file: &str) -> Result<Value, String> {
    let (mass, thrust_to_weight) = airframe(v, file)?;
    Ok(json!({
        "file": v.body_urdf_path(),
        "mass_kg": mass,
        "max_thrust_to_weight": thrust_to_weight,
    }))
}

fn vehicle_text(v: &Vehicle) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "vehicle '{}': {} rotors, max thrust {:.1} N",
        v.name(),
        v.rotor_count(),
        v.max_thrust_N()
    );
    for (i, r) in v.rotors().iter().enumerate() {
        let _ = writeln!(
            out,
            "    rotor {i}: at [{:.4}, {:.4}, {:.4}] m, spin {}, k_f {:.3e}, k_m {:.3e}, speed {}–{} rad/s, τ {} s",
            r.position_m.x, r.position_m.y, r.position_m.z, spin_name(r.spin), r.thrust_coefficient, r.drag_torque_coefficient, r.speed_min_rad_s, r.speed_max_rad_s, r.time_constant_s
        );
    }
    let drag = v.drag();
    let _ = match drag.is_none() {
        true => writeln!(out, "    airframe drag: none"),
        false => writeln!(
            out,
            "    airframe drag: linear {:?} N·s/m, quadratic {:?} N·s²/m² (body axes)",
            drag.linear_n_s_m, drag.quadratic_n_s2_m2
        ),
    };
    out
}

/// A spin as vehicle files write it (`ccw`, `cw`).
fn spin_name(spin: aeromanip_core::vehicle::Spin) -> String {
    json!(spin).as_str().unwrap_or_default().to_string()
}

/// `inspect --json` of a scenario: its settings' name and source, its coupled model, its
/// vehicle, and what a run of it does (`run`: `Simulation::plan`), or why it is refused
/// (`run.error`, and the problem).
fn scenario_json(scenario: &Scenario) -> Result<(Value, Option<String>), String> {
    let model = coupled_model(scenario, 0.0).map_err(|e| e.to_string())?;
    let (run, problem) = match Simulation::new(scenario) {
        Ok(sim) => (json!(sim.plan()), None),
        Err(e) => {
            let why = format!("a run of it is refused: {e}");
            (json!({ "error": e.to_string() }), Some(why))
        }
    };
    let value = json!({
        "kind": "scenario",
        "name": scenario.file.name,
        "source": scenario.source_name,
        "model": model_json(&model),
        "vehicle": vehicle_json(&scenario.vehicle),
        "arm_mass_scale": scenario.file.arm_mass_scale,
        "vehicle_overrides": scenario.file.vehicle_overrides,
        "run": run,
    });
    Ok((value, problem))
}

/// A finite number, or `null` (JSON has no infinity: an unlimited joint's limit).
fn finite(x: f64) -> Value {
    match x.is_finite() {
        true => json!(x),
        false => Value::Null,
    }
}

fn vector(v: &nalgebra::Vector3<f64>) -> Value {
    json!([v.x, v.y, v.z])
}

/// A model at q = 0: its sizes, mass and centre of mass, bodies (inertia about the CoM,
/// in body axes) and joints (limits in SI units: rad or m, N·m or N, rad/s or m/s).
fn model_json(model: &Model) -> Value {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, &model.neutral_configuration());
    let (mass, com) = center_of_mass(model, &data);
    let bodies: Vec<Value> = (model.bodies().iter())
        .map(|b| {
            let i = &b.inertia;
            let rows: Vec<[f64; 3]> = (0..3)
                .map(|r| {
                    [
                        i.inertia_com[(r, 0)],
                        i.inertia_com[(r, 1)],
                        i.inertia_com[(r, 2)],
                    ]
                })
                .collect();
            json!({
                "name": b.name,
                "mass_kg": i.mass,
                "com_m": vector(&i.com),
                "inertia_com_kg_m2": rows,
            })
        })
        .collect();
    let joints: Vec<Value> = model.joints().iter().map(joint_json).collect();
    let frames: Vec<&str> = model.frames().iter().map(|f| f.name.as_str()).collect();
    json!({
        "name": model.name,
        "nq": model.nq(),
        "nv": model.nv(),
        "mass_kg": mass,
        "com_m": vector(&com),
        "bodies": bodies,
        "joints": joints,
        "frames": frames,
    })
}

/// A joint: its type, axis and limits, each key with its unit (a revolute joint's in
/// rad, N·m and rad/s, a prismatic one's in m, N and m/s).
fn joint_json(j: &Joint) -> Value {
    let (kind, axis, [position, effort, speed]) = match &j.kind {
        JointKind::Free => return json!({ "name": j.name, "type": "free" }),
        JointKind::Revolute { axis } if unlimited_position(j) => ("continuous", axis, ANGULAR),
        JointKind::Revolute { axis } => ("revolute", axis, ANGULAR),
        JointKind::Prismatic { axis } => ("prismatic", axis, LINEAR),
    };
    let l = &j.limits;
    let mut value = json!({ "name": j.name, "type": kind, "axis": vector(axis) });
    value[format!("lower_limit_{position}")] = finite(l.lower);
    value[format!("upper_limit_{position}")] = finite(l.upper);
    value[format!("effort_limit_{effort}")] = finite(l.effort);
    value[format!("velocity_limit_{speed}")] = finite(l.velocity);
    value
}

/// The unit suffixes of a joint's position, effort and speed keys.
const ANGULAR: [&str; 3] = ["rad", "n_m", "rad_s"];
const LINEAR: [&str; 3] = ["m", "n", "m_s"];

/// A vehicle's rotors (positions in the body frame about the CoM, m) and their limits.
fn vehicle_json(v: &Vehicle) -> Value {
    let rotors: Vec<Value> = (v.rotors().iter())
        .map(|r| {
            json!({
                "position_m": vector(&r.position_m),
                "axis": vector(&r.axis_B),
                "spin": r.spin,
                "thrust_coefficient": r.thrust_coefficient,
                "drag_torque_coefficient": r.drag_torque_coefficient,
                "speed_min_rad_s": r.speed_min_rad_s,
                "speed_max_rad_s": r.speed_max_rad_s,
                "time_constant_s": r.time_constant_s,
                "inertia_kg_m2": r.inertia_kg_m2,
            })
        })
        .collect();
    json!({
        "name": v.name(),
        "rotor_count": v.rotor_count(),
        "max_thrust_n": v.max_thrust_N(),
        "rotors": rotors,
        "drag": v.drag(),
    })
}
