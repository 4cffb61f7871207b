//! The subcommands: run, compare, inspect. Physics stays in core; this is I/O.

use crate::report;
use crate::{AllocatorArg, ArmDriveArg, CompensationArg, ModelArg, RunArgs, UavModelArg};
use aeromanip_cli::mcap_log::write_run_mcap;
use aeromanip_cli::plot::write_svg;
use aeromanip_core::sim::{
    compare as compare_models, ModelKind, RunSummary, Scenario, SimError, Simulation,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// A failed command, with its exit code.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: a scenario, file or option that cannot work (exit 2).
    BadInput(String),
    /// The simulation diverged (exit 3).
    Diverged(String),
    /// Interrupted (exit 130).
    Interrupted(String),
}

impl CliError {
    /// Process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Diverged(_) => 3,
            CliError::Interrupted(_) => 130,
        }
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CliError::BadInput(m) | CliError::Diverged(m) | CliError::Interrupted(m) => {
                f.write_str(m)
            }
        }
    }
}

impl From<SimError> for CliError {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Diverged { .. } => CliError::Diverged(e.to_string()),
            SimError::Interrupted { .. } => CliError::Interrupted(e.to_string()),
            e => CliError::BadInput(e.to_string()),
        }
    }
}

/// Writes to stdout; a closed pipe (`aeromanip … | head`) is not an error.
fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|_| out.flush());
}

fn bad(e: impl std::fmt::Display) -> CliError {
    CliError::BadInput(e.to_string())
}

/// The scenario named (or at the path) `name`, with the command line's overrides.
fn load_scenario(name: &str, args: &RunArgs) -> Result<Scenario, CliError> {
    let scenario = Scenario::load(name).map_err(bad)?;
    scenario.with_overrides(&overrides(args)?).map_err(bad)
}

fn overrides(args: &RunArgs) -> Result<Vec<(String, toml::Value)>, CliError> {
    use toml::Value::{Float, String as Str};
    let mut o: Vec<(String, toml::Value)> = Vec::new();
    let mut put = |k: &str, v: toml::Value| o.push((k.to_string(), v));
    if let Some(m) = args.model {
        let name = match m {
            ModelArg::Coupled => "coupled",
            ModelArg::Decoupled => "decoupled",
            ModelArg::Corrected => "corrected",
        };
        put("simulation.model", Str(name.into()));
    }
    if let Some(m) = args.uav_model {
        put(
            "simulation.uav_model",
            Str(match m {
                UavModelArg::Nonlinear => "nonlinear",
                UavModelArg::Paper => "paper",
            }
            .into()),
        );
    }
    if let Some(a) = args.arm_drive {
        put(
            "simulation.arm_drive",
            Str(match a {
                ArmDriveArg::Prescribed => "prescribed",
                ArmDriveArg::Servo => "servo",
            }
            .into()),
        );
    }
    if let Some(c) = args.compensation {
        let name = match c {
            CompensationArg::None => "none",
            CompensationArg::PositionHold => "position_hold",
            CompensationArg::FeedForward => "feed_forward",
            CompensationArg::Both => "feed_forward_and_position_hold",
        };
        put("simulation.compensation", Str(name.into()));
    }
    if let Some(a) = args.allocator {
        let value = match a {
            AllocatorArg::Pinv => Str("pseudo_inverse".into()),
            AllocatorArg::Qp => toml::Value::Table(
                [("qp".to_string(), toml::Value::Table(Default::default()))]
                    .into_iter()
                    .collect(),
            ),
        };
        put("allocator", value);
    }
    for (key, value) in [
        ("simulation.step_s", args.step),
        ("simulation.duration_s", args.duration),
        ("simulation.log_rate_hz", args.log_rate),
    ] {
        if let Some(v) = value {
            put(key, Float(v));
        }
    }
    for item in &args.set {
        let (key, value) = item
            .split_once('=')
            .ok_or_else(|| bad(format!("--set '{item}': expected KEY=VALUE")))?;
        put(key.trim(), parse_value(value.trim()));
    }
    if let Some(kg) = args.payload {
        o.push(("payload.mass_kg".into(), Float(kg)));
    }
    Ok(o)
}

/// A `--set` value as TOML (number, bool, array, table), or else as a string.
fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

fn progress_bar(args: &RunArgs, total: u64) -> ProgressBar {
    if args.quiet || args.json || !std::io::stdout().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    let style = ProgressStyle::with_template(
        "{spinner} {msg} [{bar:40}] {percent:>3}% ({elapsed} elapsed, ETA {eta})",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .progress_chars("=> ");
    bar.set_style(style);
    bar
}

/// `aeromanip run` and the named scenario commands.
pub fn run(name: &str, args: &RunArgs) -> Result<(), CliError> {
    let scenario = load_scenario(name, args)?;
    let mut sim = Simulation::new(&scenario)?;
    let bar = progress_bar(args, sim.total_steps());
    bar.set_message(format!(
        "{} ({})",
        scenario.file.name,
        sim.model_kind().name()
    ));
    let result = sim.run(1000, |done, _| {
        bar.set_position(done);
        ControlFlow::Continue(())
    });
    bar.finish_and_clear();
    let summary = result?;
    let log_path = log_path(args, &scenario, sim.model_kind());
    if let Some(path) = &log_path {
        write_log(path, &sim, &summary)?;
    }
    if let Some(path) = &args.plot {
        write_svg(
            path,
            &report::plot_title(&scenario),
            &[(sim.model_kind().name(), sim.log())],
        )
        .map_err(bad)?;
    }
    if args.json {
        emit(&(serde_json::to_string_pretty(&summary).map_err(bad)? + "\n"));
    } else if !args.quiet {
        emit(&report::summary_text(
            &scenario,
            &summary,
            log_path.as_deref(),
            sim.log().len(),
        ));
    }
    Ok(())
}

fn log_path(args: &RunArgs, scenario: &Scenario, kind: ModelKind) -> Option<PathBuf> {
    if args.no_log {
        return None;
    }
    Some(
        args.out.clone().unwrap_or_else(|| {
            PathBuf::from(format!("{}-{}.mcap", scenario.file.name, kind.name()))
        }),
    )
}

fn write_log(path: &Path, sim: &Simulation, summary: &RunSummary) -> Result<(), CliError> {
    write_run_mcap(path, sim.scenario(), sim.model_kind(), sim.log(), summary).map_err(bad)?;
    Ok(())
}

/// `aeromanip compare`.
pub fn compare(name: &str, args: &RunArgs) -> Result<(), CliError> {
    let scenario = load_scenario(name, args)?;
    let comparison = compare_models(&scenario)?;
    if let Some(out) = &args.out {
        for (kind, run) in &comparison.runs {
            let path = with_model_suffix(out, kind.name());
            write_run_mcap(&path, &scenario, *kind, &run.log, &run.summary).map_err(bad)?;
        }
    }
    if let Some(path) = &args.plot {
        let runs: Vec<(&str, &aeromanip_core::sim::SimLog)> = comparison
            .runs
            .iter()
            .map(|(k, r)| (k.name(), &r.log))
            .collect();
        write_svg(path, &report::plot_title(&scenario), &runs).map_err(bad)?;
    }
    if args.json {
        emit(
            &(serde_json::to_string_pretty(&report::comparison_json(&comparison)).map_err(bad)?
                + "\n"),
        );
    } else if !args.quiet {
        emit(&report::comparison_text(&scenario, &comparison));
    }
    Ok(())
}

/// `out.mcap` → `out-coupled.mcap`.
fn with_model_suffix(path: &Path, model: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map_or("compare".into(), |s| s.to_string_lossy().to_string());
    let ext = path
        .extension()
        .map_or("mcap".into(), |e| e.to_string_lossy().to_string());
    path.with_file_name(format!("{stem}-{model}.{ext}"))
}

/// `aeromanip inspect`.
pub fn inspect(file: &str) -> Result<(), CliError> {
    emit(&report::inspect_text(file).map_err(bad)?);
    Ok(())
}
