//! Text and JSON the CLI prints.

use aeromanip_core::algorithms::{center_of_mass, forward_kinematics};
use aeromanip_core::data::Data;
use aeromanip_core::model::{BaseKind, Joint, JointKind, Model, UrdfSource};
use aeromanip_core::sim::assembly::coupled_model;
use aeromanip_core::sim::{
    is_shipped_name, looks_like_path, Comparison, ModelKind, RunSummary, Scenario,
};
use aeromanip_core::vehicle::Vehicle;
use std::fmt::Write;
use std::path::Path;

/// What the paper reports for its scenarios (final lateral displacement, m).
fn paper_reference(scenario: &Scenario) -> Option<&'static str> {
    let reference = match scenario.file.name.as_str() {
        "pick-place" => "paper §V: ≈ 0.11 m",
        "swing-1dof" => "paper §IV: ≈ 0.06 m",
        _ => return None,
    };
    // Only for the paper's settings: the shipped scenario, whatever the model compared.
    let shipped = Scenario::builtin(&scenario.file.name).ok()?;
    let mut file = scenario.file.clone();
    file.simulation.model = shipped.file.simulation.model;
    file.simulation.uav_model = shipped.file.simulation.uav_model;
    (file == shipped.file).then_some(reference)
}

/// Title of a plot of `scenario`.
pub fn plot_title(scenario: &Scenario) -> String {
    if scenario.file.description.is_empty() {
        scenario.file.name.clone()
    } else {
        format!("{} — {}", scenario.file.name, scenario.file.description)
    }
}

fn allocator_name(scenario: &Scenario) -> &'static str {
    match scenario.file.allocator {
        aeromanip_core::vehicle::AllocatorChoice::PseudoInverse => "pseudo-inverse",
        aeromanip_core::vehicle::AllocatorChoice::Qp(_) => "QP (clarabel)",
    }
}

/// The end-of-run summary.
pub fn summary_text(
    scenario: &Scenario,
    s: &RunSummary,
    log: Option<&Path>,
    samples: usize,
) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} — {} model ({} UAV), {} allocator, {:.1} s at {} ms",
        s.scenario,
        s.model,
        s.uav_model,
        allocator_name(scenario),
        s.duration_s,
        s.step_s * 1e3
    );
    let reference = paper_reference(scenario)
        .map(|r| format!("   ({r})"))
        .unwrap_or_default();
    let _ = writeln!(
        out,
        "  final lateral displacement  {:>+9.4} m{reference}",
        unsigned_zero(s.final_lateral_m, 4)
    );
    let _ = writeln!(
        out,
        "  peak lateral displacement   {:>9.4} m",
        s.peak_lateral_m
    );
    // Off the paper's y–z plane too (an arm swinging in x–z, a disturbed start).
    let [dx, dy] = [0, 1].map(|k| unsigned_zero(s.final_displacement_m[k], 4));
    let _ = writeln!(
        out,
        "  final horizontal distance   {:>9.4} m   (x {dx:+.4} m, y {dy:+.4} m)",
        s.final_horizontal_m
    );
    let _ = writeln!(
        out,
        "  peak roll                   {:>9.4} °",
        s.peak_roll_deg
    );
    let _ = writeln!(
        out,
        "  peak pitch                  {:>9.4} °",
        s.peak_pitch_deg
    );
    let _ = writeln!(
        out,
        "  peak altitude error         {:>9.4} m",
        s.peak_altitude_error_m
    );
    let _ = writeln!(
        out,
        "  peak rotor use              {:>9.1} % of the speed limit",
        100.0 * s.peak_rotor_use
    );
    let _ = writeln!(
        out,
        "  saturation                  {:>9.3} s",
        s.saturation_s
    );
    if s.arm_drive == "servo" {
        let _ = writeln!(
            out,
            "  servo saturation            {:>9.3} s (a joint at its effort limit)",
            s.servo_saturation_s
        );
        let _ = writeln!(
            out,
            "  peak servo tracking error   {:>9.4} °",
            s.peak_servo_error_deg
        );
        if s.peak_servo_error_m > 0.0 {
            let _ = writeln!(
                out,
                "  peak servo tracking error   {:>9.4} m (prismatic joints)",
                s.peak_servo_error_m
            );
        }
    }
    for event in &s.events {
        let when = if event.happened {
            String::new()
        } else {
            // The run stopped or ended first: say so rather than leave it out unsaid.
            format!(
                " (not reached: the run ended at {:.3} s; {})",
                s.duration_s, event.field
            )
        };
        let _ = writeln!(
            out,
            "  event                       {:>9.3} s  {}{when}",
            event.time_s, event.what
        );
    }
    for warning in &s.warnings {
        let _ = writeln!(out, "  warning: {warning}");
    }
    let _ = writeln!(
        out,
        "  wall time                   {:>9.3} s ({:.0}× real time)",
        s.wall_s, s.realtime_factor
    );
    if let Some(path) = log {
        let name = match aeromanip_cli::atomic::is_standard_output(path) {
            true => "standard output".to_string(),
            false => path.display().to_string(),
        };
        let _ = writeln!(
            out,
            "  log                         {name} ({samples} samples; open it in Foxglove)"
        );
    }
    out
}

/// The comparison table.
pub fn comparison_text(scenario: &Scenario, c: &Comparison) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{} — coupled vs decoupled vs corrected ({} allocator)",
        c.scenario,
        allocator_name(scenario)
    );
    let _ = writeln!(
        out,
        "  {:<10} {:<10} {:>12} {:>11} {:>10} {:>12} {:>13} {:>12}",
        "model",
        "UAV",
        "final y (m)",
        "peak y (m)",
        "roll (°)",
        "Δ final y",
        "max |Δy| (m)",
        "max |Δroll|"
    );
    for (kind, run) in &c.runs {
        let s = &run.summary;
        let (delta, max_dy, max_droll) = if *kind == ModelKind::Coupled {
            ("reference".to_string(), String::new(), String::new())
        } else {
            let e = c.error(*kind);
            (
                e.final_lateral_relative_error
                    .map_or("no y drift".into(), |r| {
                        format!("{:+.1} %", unsigned_zero(100.0 * r, 1))
                    }),
                format!("{:.4}", e.max_lateral_error_m),
                format!("{:.4}°", e.max_roll_error_deg),
            )
        };
        let _ = writeln!(
            out,
            "  {:<10} {:<10} {:>+12.4} {:>11.4} {:>10.4} {:>12} {:>13} {:>12}",
            kind.name(),
            s.uav_model,
            unsigned_zero(s.final_lateral_m, 4),
            s.peak_lateral_m,
            s.peak_roll_deg,
            delta,
            max_dy,
            max_droll
        );
    }
    // The paper's columns above see an arm that moves in the y–z plane; these see one
    // that moves in any plane (an arm swinging in x–z drifts the UAV along x).
    let _ = writeln!(
        out,
        "  {:<21} {:>12} {:>12} {:>14} {:>12}",
        "in any plane", "|Δ final xy|", "rel. Δ xy", "max |Δxy| (m)", "max |Δatt|"
    );
    for kind in [ModelKind::Decoupled, ModelKind::Corrected] {
        let e = c.error(kind);
        let _ = writeln!(
            out,
            "  {:<21} {:>10.4} m {:>12} {:>14.4} {:>11.4}°",
            kind.name(),
            e.final_horizontal_error_m,
            e.final_horizontal_relative_error
                .map_or("no drift".into(), |r| format!("{:.1} %", 100.0 * r)),
            e.max_horizontal_error_m,
            e.max_attitude_error_deg,
        );
    }
    if let Some(r) = paper_reference(scenario) {
        let _ = writeln!(
            out,
            "  ({r}; paper §IV: decoupled within ≈ 10 % of coupled)"
        );
    }
    if c.runs
        .iter()
        .any(|(_, run)| run.summary.arm_drive == "servo")
    {
        let _ = writeln!(
            out,
            "  note: the coupled model's arm is servo-driven; the decoupled and corrected \
             models replay the prescribed motion, so their differences include the servo's \
             tracking error"
        );
    }
    out
}

/// `compare --json`: one summary per model, and each model's error against coupled.
pub fn comparison_json(c: &Comparison) -> serde_json::Value {
    let mut models = serde_json::Map::new();
    let mut errors = serde_json::Map::new();
    for (kind, run) in &c.runs {
        models.insert(
            kind.name().into(),
            serde_json::to_value(&run.summary).unwrap_or_default(),
        );
        if *kind != ModelKind::Coupled {
            errors.insert(
                kind.name().into(),
                serde_json::to_value(c.error(*kind)).unwrap_or_default(),
            );
        }
    }
    serde_json::json!({ "scenario": c.scenario, "models": models, "errors_vs_coupled": errors })
}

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

/// `x`, or +0 where it rounds to zero at `decimals` places: a signed column reads
/// `+0.0 %`, not `-0.0 %`, for a difference of −1e-12.
fn unsigned_zero(x: f64, decimals: i32) -> f64 {
    match (x * 10f64.powi(decimals)).round() == 0.0 {
        true => 0.0,
        false => x,
    }
}

/// `inspect`: a URDF, a vehicle file, a scenario, or an MCAP log.
pub fn inspect_text(file: &str) -> Result<Inspected, String> {
    let path = Path::new(file);
    // A shipped scenario's name first, as `run` takes it (a folder `hover` is not it).
    if is_shipped_name(file) {
        return scenario_text(&Scenario::load(file).map_err(|e| e.to_string())?).map(Into::into);
    }
    // A shipped scenario by its `shipped:` name too, as `run` takes it; another shipped
    // asset (`shipped:urdf/arm_3dof.urdf`) by its text.
    let scenario_asset = file.strip_prefix(aeromanip_core::assets::SHIPPED_PREFIX);
    if scenario_asset
        .is_some_and(|a| aeromanip_core::assets::normalize(a).starts_with("scenarios/"))
    {
        return scenario_text(&Scenario::load(file).map_err(|e| e.to_string())?).map(Into::into);
    }
    // Read once, then look: a pipe (`inspect <(…)`) cannot be read a second time.
    let read = match aeromanip_core::assets::shipped(file) {
        Some(text) => text
            .map(|t| t.as_bytes().to_vec())
            .map_err(std::io::Error::other),
        None => std::fs::read(path),
    };
    let bytes = match read {
        Ok(bytes) => bytes,
        // Not a path and not there: loading says it is not a shipped name.
        Err(_) if !path.exists() && !looks_like_path(file) => {
            let name = crate::commands::shipped_alias(file);
            return scenario_text(&Scenario::load(name).map_err(|e| e.to_string())?)
                .map(Into::into);
        }
        Err(e) => return Err(format!("cannot read '{file}': {e}")),
    };
    let extension = path.extension().map(|e| e.to_string_lossy().to_lowercase());
    if bytes.starts_with(MCAP_MAGIC) {
        return aeromanip_cli::mcap_info::inspect_text(file, &bytes).map(Into::into);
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
        // A rigid robot (no moving joint) is an airframe or a load: on a floating base, as
        // a scenario flies the airframe.
        // (A massless root cannot float: then it is shown fixed, as an arm's mount.)
        if src.first_moving_joint().is_none() {
            if let Ok(model) = Model::from_urdf(&src, BaseKind::Floating) {
                let title = format!("URDF {file} (one rigid body, floating)");
                return Ok(model_text(&model, &title).into());
            }
        }
        // An arm on its root fixed, as a scenario mounts it (on the UAV, which carries
        // it): the degrees of freedom are the joints', whatever the root's mass, and the
        // mass the root carries is counted apart.
        let model =
            Model::from_urdf(&src, BaseKind::Fixed).map_err(|e| e.in_file(file).to_string())?;
        let root = src.root_link().map_err(|e| e.in_file(file).to_string())?;
        let every_inertial: f64 = (src.robot.links.iter())
            .filter(|l| src.link_has_inertial(&l.name))
            .map(|l| l.inertial.mass.value)
            .sum();
        let mut out = model_text(&model, &format!("URDF {file} (root link '{root}' fixed)"));
        let moving: f64 = model.bodies().iter().map(|b| b.inertia.mass).sum();
        let _ = writeln!(
            out,
            "  root link '{root}' and the links fixed to it: {:.4} kg (carried by the mount); \
             every <inertial>: {every_inertial:.4} kg",
            every_inertial - moving
        );
        return Ok(out.into());
    }
    // A vehicle file has rotors or a body URDF at its top level (a scenario has neither);
    // one that is only half written is still reported as a vehicle.
    // Not TOML at all: not a scenario either (it used to be reported as one).
    let top_level = text.parse::<toml::Table>().map_err(|e| {
        format!("'{file}' is not a URDF and not valid TOML (a vehicle or scenario file): {e}")
    })?;
    if top_level.contains_key("rotors") || top_level.contains_key("body_urdf") {
        let vehicle = Vehicle::from_file_text(&text, path).map_err(|e| e.to_string())?;
        let (airframe, problem) = match airframe_text(&vehicle, file) {
            Ok(text) => (text, None),
            Err(why) => (String::new(), Some(why)),
        };
        let text = vehicle_text(&vehicle) + &airframe;
        return Ok(Inspected { text, problem });
    }
    scenario_text(&Scenario::from_file_text(&text, path).map_err(|e| e.to_string())?)
        .map(Into::into)
}

/// `inspect` of a scenario: its coupled model, then its vehicle.
fn scenario_text(scenario: &Scenario) -> Result<String, String> {
    let model = coupled_model(scenario, 0.0).map_err(|e| e.to_string())?;
    let mut out = model_text(
        &model,
        &format!("scenario {} ({})", scenario.file.name, scenario.source_name),
    );
    out.push_str(&vehicle_text(&scenario.vehicle));
    Ok(out)
}

/// The first bytes of every MCAP file.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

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
    let _ = writeln!(out, "  bodies (fixed links merged):");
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

/// `inspect` of a vehicle file `file`: its airframe URDF's mass and the thrust-to-weight
/// ratio, or why the URDF cannot be loaded: an error, as a scenario flying the vehicle
/// would fail there (a check of the file in a script must not pass).
fn airframe_text(v: &Vehicle, file: &str) -> Result<String, String> {
    let path = v.body_urdf_path();
    let loaded =
        UrdfSource::from_file(path).and_then(|src| Model::from_urdf(&src, BaseKind::Floating));
    match loaded {
        Ok(model) => {
            let mass = model.total_mass();
            let weight = mass * aeromanip_core::model::STANDARD_GRAVITY_M_S2;
            Ok(format!(
                "  airframe {}: mass {mass:.4} kg; max thrust / weight {:.2} (without an arm)\n",
                path.display(),
                v.max_thrust_N() / weight
            ))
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
            "    rotor {i}: at [{:.4}, {:.4}, {:.4}] m, spin {:?}, k_f {:.3e}, k_m {:.3e}, speed {}–{} rad/s, τ {} s",
            r.position_m.x, r.position_m.y, r.position_m.z, r.spin, r.thrust_coefficient, r.drag_torque_coefficient, r.speed_min_rad_s, r.speed_max_rad_s, r.time_constant_s
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A signed column prints a value that rounds to zero as +0 (a corrected model's
    /// −1e-12 relative error read "-0.0 %"); other values keep their sign.
    #[test]
    fn a_value_that_rounds_to_zero_prints_unsigned() {
        assert_eq!(format!("{:+.1}", unsigned_zero(-1e-12, 1)), "+0.0");
        assert_eq!(format!("{:+.4}", unsigned_zero(-0.00004, 4)), "+0.0000");
        assert_eq!(format!("{:+.4}", unsigned_zero(-0.00006, 4)), "-0.0001");
        assert_eq!(format!("{:+.4}", unsigned_zero(-0.111, 4)), "-0.1110");
    }
    use aeromanip_core::sim::compare::compare;

    /// The paper's figure is quoted for its own settings only, whatever the model.
    #[test]
    fn the_paper_reference_is_for_the_papers_settings() {
        let set = |name: &str, key: &str, value: toml::Value| {
            let sc = Scenario::builtin(name).unwrap();
            sc.with_overrides(&[(key.to_string(), value)]).unwrap()
        };
        let shipped = Scenario::builtin("pick-place").unwrap();
        assert_eq!(paper_reference(&shipped), Some("paper §V: ≈ 0.11 m"));
        let decoupled = set("pick-place", "simulation.model", "decoupled".into());
        assert_eq!(paper_reference(&decoupled), Some("paper §V: ≈ 0.11 m"));
        assert_eq!(
            paper_reference(&set("pick-place", "payload.mass_kg", 0.3.into())),
            None
        );
        let held = set(
            "swing-1dof",
            "simulation.compensation",
            "position_hold".into(),
        );
        assert_eq!(paper_reference(&held), None);
        assert_eq!(paper_reference(&Scenario::builtin("hover").unwrap()), None);
    }

    /// The table's last rows are the errors of an arm moving in any plane, as core
    /// computes them, for each model against the coupled one.
    #[test]
    fn the_comparison_table_has_the_horizontal_and_attitude_errors() {
        let duration = [("simulation.duration_s".to_string(), 3.0.into())];
        let sc = Scenario::builtin("swing-1dof")
            .unwrap()
            .with_overrides(&duration)
            .unwrap();
        let c = compare(&sc).unwrap();
        let text = comparison_text(&sc, &c);
        for kind in [ModelKind::Decoupled, ModelKind::Corrected] {
            let e = c.error(kind);
            let row = text
                .lines()
                .skip_while(|l| !l.contains("in any plane"))
                .find(|l| l.trim_start().starts_with(kind.name()))
                .unwrap_or_else(|| panic!("no {} row in\n{text}", kind.name()));
            let cells: Vec<&str> = row.split_whitespace().collect();
            let relative = e.final_horizontal_relative_error.unwrap();
            let expected = [
                kind.name().to_string(),
                format!("{:.4}", e.final_horizontal_error_m),
                "m".into(),
                format!("{:.1}", 100.0 * relative),
                "%".into(),
                format!("{:.4}", e.max_horizontal_error_m),
                format!("{:.4}°", e.max_attitude_error_deg),
            ];
            assert_eq!(cells, expected, "{text}");
        }
    }
}
