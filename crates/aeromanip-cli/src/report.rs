//! Text and JSON the CLI prints of runs and comparisons (`inspect`'s are in `inspect`).

use aeromanip_core::sim::{Comparison, ModelKind, RunSummary, Scenario};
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
        "  peak tilt                   {:>9.4} ° (roll and pitch together)",
        s.peak_tilt_deg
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
            "  held by joint stops         {:>9.3} s (at a joint's position limit)",
            s.stop_held_s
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
        // The paper compares the two models in §IV only (the 1-DOF swing); its §V gives
        // the decoupled model's result alone.
        let comparison = match scenario.file.name.as_str() {
            "swing-1dof" => "decoupled within ≈ 10 % of coupled",
            _ => "decoupled model only; §IV has its ≈ 10 % to coupled for the 1-DOF swing",
        };
        let _ = writeln!(out, "  ({r}, {comparison})");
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

/// `x`, or +0 where it rounds to zero at `decimals` places: a signed column reads
/// `+0.0 %`, not `-0.0 %`, for a difference of −1e-12.
fn unsigned_zero(x: f64, decimals: i32) -> f64 {
    match (x * 10f64.powi(decimals)).round() == 0.0 {
        true => 0.0,
        false => x,
    }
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
