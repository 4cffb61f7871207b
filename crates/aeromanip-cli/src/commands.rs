//! The subcommands: run, compare, inspect. Physics stays in core; this is I/O.

use crate::{inspect, interrupt, report};
use crate::{AllocatorArg, ArmDriveArg, CompensationArg, ModelArg, RunArgs, UavModelArg};
use aeromanip_cli::atomic::{self, writable_destination, Interrupt};
use aeromanip_cli::mcap_log::write_run_mcap_interruptible;
use aeromanip_cli::plot::write_svg_interruptible;
use aeromanip_core::sim::compare::{
    comparison_scenarios, run_each_cancellable, RunResult, COMPARED_MODELS,
};
use aeromanip_core::sim::{
    ignored_override, sets_model, with_named_allocator, Comparison, ModelKind, NamedAllocator,
    RunSummary, Scenario, ScenarioError, SimError, Simulation,
};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use std::io::{self, IsTerminal, Write as _};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// A failed command, with its exit code.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: a scenario, file or option that cannot work, or an output (log, plot,
    /// standard output) that cannot be written (exit 2).
    BadInput(String),
    /// The simulation diverged (exit 3).
    Diverged(String),
    /// Stopped by Ctrl-C, SIGTERM or SIGHUP (exit 130, 143 or 129, as a shell reports
    /// the signal). The message says which outputs were written, if any.
    Interrupted { message: String, exit_code: u8 },
}

impl CliError {
    /// Process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::BadInput(_) => 2,
            CliError::Diverged(_) => 3,
            CliError::Interrupted { exit_code, .. } => *exit_code,
        }
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CliError::BadInput(m)
            | CliError::Diverged(m)
            | CliError::Interrupted { message: m, .. } => f.write_str(m),
        }
    }
}

impl From<SimError> for CliError {
    fn from(e: SimError) -> Self {
        match e {
            SimError::Diverged { .. } => CliError::Diverged(e.to_string()),
            SimError::Interrupted { time_s } => interrupted(Some(time_s)),
            e => CliError::BadInput(e.to_string()),
        }
    }
}

/// The error of a run stopped by a signal, at simulated time `time_s` where known.
fn interrupted(time_s: Option<f64>) -> CliError {
    let when = time_s.map_or(String::new(), |t| format!(" at simulated t = {t:.3} s"));
    stopped(format!("{when}; no output was written"))
}

/// [`CliError::Interrupted`] by the signal that arrived, its message `what` + `rest`.
fn stopped(rest: String) -> CliError {
    let cause = interrupt::cause();
    CliError::Interrupted {
        message: format!("{}{rest}", cause.what),
        exit_code: cause.exit_code,
    }
}

/// One output a command writes once it has simulated.
struct Job<'a> {
    /// [`LOG`] or [`PLOT`].
    what: &'static str,
    path: &'a Path,
    write: Box<dyn FnOnce(Interrupt<'static>) -> Result<(), String> + 'a>,
}

impl<'a> Job<'a> {
    fn new<T, E: std::fmt::Display>(
        what: &'static str,
        path: &'a Path,
        write: impl FnOnce(Interrupt<'static>) -> Result<T, E> + 'a,
    ) -> Self {
        let write = move |i| write(i).map(drop).map_err(|e| e.to_string());
        Job {
            what,
            path,
            write: Box::new(write),
        }
    }

    fn name(&self) -> String {
        format!("the {} '{}'", self.what, self.path.display())
    }
}

/// Writes `jobs` in order. Ctrl-C (or SIGTERM, SIGHUP) stops the output being written at
/// its next write (no temporary file is left, an existing file at its path is left as it
/// was) and the outputs after it are not started: a user who presses Ctrl-C wants the
/// process to stop, not to wait for a long log, and it stops during a simulation the same
/// way. The error then says which outputs were written; so does the error of an output
/// that cannot be written after others were. Returns the names of the outputs written,
/// for the message of a standard output that then fails.
fn write_outputs(jobs: Vec<Job>) -> Result<Vec<String>, CliError> {
    let names: Vec<String> = jobs.iter().map(Job::name).collect();
    for (k, job) in jobs.into_iter().enumerate() {
        if interrupt::requested() {
            return Err(interrupted_writing(&names, k));
        }
        if let Err(e) = (job.write)(interrupt::for_writers()) {
            // The write failed because of Ctrl-C, or failed anyway: either way it is not
            // there, and the user asked to stop.
            if interrupt::requested() {
                return Err(interrupted_writing(&names, k));
            }
            return Err(bad(failed_writing(e, &names[..k])));
        }
    }
    // After the last write's last look: the files are whole, but the user asked to stop.
    if interrupt::requested() {
        return Err(interrupted_writing(&names, names.len()));
    }
    Ok(names)
}

/// The message of an output that cannot be written (`e`), naming the outputs `done`
/// before it: they are complete, and a script must not take them for stale files.
fn failed_writing(e: String, done: &[String]) -> String {
    if done.is_empty() {
        e
    } else {
        format!("{e} (written before it: {})", done.join(", "))
    }
}

/// The error of a Ctrl-C (SIGTERM, SIGHUP) while writing the outputs `names`, the first
/// `written` of which are complete.
fn interrupted_writing(names: &[String], written: usize) -> CliError {
    let (done, left) = names.split_at(written);
    let outcome = match (done.is_empty(), left.is_empty()) {
        (true, _) => "no output was written (an existing file is left as it was)".to_string(),
        (false, true) => format!("every output was written: {}", done.join(", ")),
        (false, false) => format!(
            "written: {}; not written (an existing file is left as it was): {}",
            done.join(", "),
            left.join(", ")
        ),
    };
    stopped(format!(" while writing the outputs; {outcome}"))
}

/// Writes to stdout. A closed pipe (`aeromanip … | head`) is not an error: the reader took
/// what it wanted. Any other failure (a full disk, `> /dev/full`) is, or a script would
/// take a lost summary for success.
fn emit(text: &str) -> Result<(), CliError> {
    emit_after(text, &[])
}

/// [`emit`] after the outputs `written`, which its error names: they are complete.
fn emit_after(text: &str, written: &[String]) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(bad(failed_writing(
            format!("cannot write to standard output: {e}"),
            written,
        ))),
        _ => Ok(()),
    }
}

/// What [`check_outputs`] calls an MCAP log and a plot, as their writers' errors do.
const LOG: &str = "MCAP log";
const PLOT: &str = "plot";

/// Checks every output (`(what, path)`) before anything runs, so that a typo fails in
/// milliseconds, not after a long simulation or after the first output was written: its
/// folder exists, it is not a folder, and no two outputs are one file (after following
/// links and `./`), which would silently keep only the one written last.
fn check_outputs<'a>(
    outputs: impl IntoIterator<Item = (&'static str, &'a Path)>,
) -> Result<(), CliError> {
    let mut seen: Vec<(PathBuf, &str, &Path)> = Vec::new();
    for (what, path) in outputs {
        let dest = writable_destination(path, Some(interrupt::for_writers())).map_err(|e| {
            // The probe's temporary file was refused by a Ctrl-C, not by the folder.
            match interrupt::requested() {
                true => interrupted(None),
                false => bad(format!("cannot write {what} '{}': {e}", path.display())),
            }
        })?;
        if let Some((_, other, other_path)) = seen.iter().find(|(d, ..)| *d == dest.path) {
            return Err(bad(format!(
                "the {what} '{}' and the {other} '{}' are the same file: give each its own path",
                path.display(),
                other_path.display()
            )));
        }
        check_extension(what, path)?;
        seen.push((dest.path, what, path));
    }
    Ok(())
}

/// A run of the scenario a log recorded (`run LOG.mcap`, or `run - < LOG.mcap`) must not
/// write its log over that log: the default name of a run's log is the default name of
/// the log it reads.
fn refuse_overwriting_the_input<'a>(
    input: &str,
    logs: impl IntoIterator<Item = &'a Path>,
) -> Result<(), CliError> {
    // Standard input redirected from a file is that file.
    let input = Path::new(if input == STDIN { "/dev/stdin" } else { input });
    for log in logs {
        if same_file(log, input) {
            return Err(bad(format!(
                "the log '{}' is the one this run reads its scenario from: give the new log \
                 another name (--out NAME.mcap), or --no-log",
                log.display()
            )));
        }
    }
    Ok(())
}

/// Whether the paths `a` and `b` name one existing file: by their canonical paths, and
/// on Unix by device and inode too (`/dev/stdin` redirected from a file is that file).
fn same_file(a: &Path, b: &Path) -> bool {
    let canonical = |p: &Path| std::fs::canonicalize(p).ok();
    if canonical(a).is_some_and(|a| Some(a) == canonical(b)) {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let id = |p: &Path| std::fs::metadata(p).ok().filter(|m| m.is_file());
        let id = |p: &Path| id(p).map(|m| (m.dev(), m.ino()));
        id(a).is_some_and(|a| Some(a) == id(b))
    }
    #[cfg(not(unix))]
    false
}

/// A log is MCAP and a plot SVG (see [`atomic::extension_mismatch`]).
fn check_extension(what: &str, path: &Path) -> Result<(), CliError> {
    let expected = if what == PLOT { "svg" } else { "mcap" };
    match atomic::extension_mismatch(what, path, expected) {
        Some(message) => Err(bad(message)),
        None => Ok(()),
    }
}

fn bad(e: impl std::fmt::Display) -> CliError {
    CliError::BadInput(e.to_string())
}

/// The scenario named (or at the path) `name` with the command line's overrides, and
/// the overrides applied: `--allocator` first, so that `--set allocator.qp.*` refines it
/// (`sim::with_named_allocator`).
fn load_scenario(
    name: &str,
    args: &RunArgs,
) -> Result<(Scenario, Vec<(String, toml::Value)>), CliError> {
    let (scenario, logged) = scenario_named(name)?;
    let named = args.scenario.allocator.map(|a| match a {
        AllocatorArg::Pinv => NamedAllocator::PseudoInverse,
        AllocatorArg::Qp => NamedAllocator::Qp,
    });
    let listed = overrides(args)?;
    note_each(&overruled_sets(&listed, &args.scenario.set));
    let overrides = with_named_allocator(&scenario.file.allocator, named, listed).map_err(bad)?;
    let applied = scenario.with_overrides(&overrides);
    let applied = applied.map_err(|e| in_named_option(e, &scenario, args))?;
    if logged {
        note_each(&aeromanip_cli::mcap_info::changed_copy_notes(&applied));
    }
    Ok((applied, overrides))
}

/// Each of `notes` on standard error, a line each.
fn note_each(notes: &[String]) {
    for note in notes {
        let _ = writeln!(io::stderr(), "note: {note}");
    }
}

/// All of standard input (`-` as a file: read once, as a pipe can be).
pub(crate) fn read_standard_input() -> io::Result<Vec<u8>> {
    let mut bytes = Vec::new();
    io::Read::read_to_end(&mut io::stdin(), &mut bytes).map(|_| bytes)
}

/// The scenario `name` names, and whether a log's record made it: a shipped one, a
/// scenario file, the scenario an MCAP log of aeromanip's ran (its `aeromanip.scenario`
/// record: every setting, overrides applied), or for `-` what is on standard input, a
/// scenario's TOML (its relative paths relative to the working directory) or a log.
fn scenario_named(name: &str) -> Result<(Scenario, bool), CliError> {
    let logged = match name {
        STDIN => {
            let bytes = read_standard_input()
                .map_err(|e| bad(format!("cannot read standard input: {e}")))?;
            if !aeromanip_cli::mcap_info::is_mcap(&bytes) {
                let text = String::from_utf8(bytes).map_err(|e| {
                    bad(format!(
                        "standard input is not a scenario's TOML, nor an MCAP log: byte {} is \
                         not UTF-8",
                        e.utf8_error().valid_up_to()
                    ))
                })?;
                let scenario = Scenario::from_toml_text(&text, STDIN_NAME).map_err(bad)?;
                return Ok((scenario, false));
            }
            Some(aeromanip_cli::mcap_info::logged_scenario_of(
                STDIN_NAME, &bytes,
            ))
        }
        _ => aeromanip_cli::mcap_info::logged_scenario(name),
    };
    match logged {
        Some(logged) => {
            let logged = logged.map_err(bad)?;
            note_each(&logged.notes);
            Ok((logged.scenario, true))
        }
        None => Ok((Scenario::load(shipped_alias(name)).map_err(bad)?, false)),
    }
}

/// The scenario name that stands for standard input.
pub const STDIN: &str = "-";

/// What messages call a scenario read from standard input.
pub const STDIN_NAME: &str = "<stdin>";

/// The shipped scenario a command's short name stands for (`aeromanip swing` runs
/// `swing-1dof`, so `run swing` and `compare swing` do too), unless a file has that name.
pub fn shipped_alias(name: &str) -> &str {
    match name {
        "swing" if !Path::new(name).exists() => "swing-1dof",
        other => other,
    }
}

/// A refused override in the words the user typed: `--payload 0.5`, not the field it
/// sets, unless a `--set` of that field came too.
fn in_named_option(e: ScenarioError, scenario: &Scenario, args: &RunArgs) -> CliError {
    let ScenarioError::InvalidOverride { key, reason } = &e else {
        return bad(e);
    };
    let by_set = args.scenario.set.iter().any(|item| {
        let field = item.split_once('=').map_or("", |(k, _)| k.trim());
        field == key || key.starts_with(&format!("{field}."))
    });
    let option = match key.as_str() {
        "payload.mass_kg"
        | "simulation.step_s"
        | "simulation.duration_s"
        | "simulation.log_rate_hz" => option_of(key),
        _ => return bad(e),
    };
    if by_set {
        return bad(e);
    }
    if option == "--payload" && scenario.file.payload.is_none() {
        let kg = args.scenario.payload.unwrap_or_default();
        // The arm the run would have: a `--set arm=…` replaces the scenario's.
        let arm_set: Vec<(String, toml::Value)> = (overrides(args).unwrap_or_default())
            .into_iter()
            .filter(|(key, _)| key == "arm")
            .collect();
        let with_arm = match arm_set.is_empty() {
            true => None,
            false => scenario.with_overrides(&arm_set).ok(),
        };
        let arm_urdf = with_arm
            .as_ref()
            .map_or(&scenario.arm_urdf, |s| &s.arm_urdf);
        let Some(arm) = arm_urdf else {
            return bad(format!(
                "--payload {kg}: scenario '{}' has no arm to carry a payload (give it one: \
                 --set arm=shipped:urdf/arm_3dof.urdf, and a [payload] table)",
                scenario.file.name
            ));
        };
        // The default frame is `gripper_tip`; an arm without one names its own.
        let frame = match payload_frame_of(arm) {
            Some(f) if f != "gripper_tip" => format!(", frame = \"{f}\""),
            _ => String::new(),
        };
        return bad(format!(
            "--payload {kg}: scenario '{}' has no [payload] table (when and where the \
             gripper grasps it); give one: --set 'payload={{mass_kg = {kg}{frame}, \
             attach_at_s = T}}'",
            scenario.file.name
        ));
    }
    bad(format!("{option}: {reason}"))
}

/// The frame a payload would most likely take on `arm`: `gripper_tip` if it has one, else
/// the last link it attaches by a fixed joint (a tool), else its root.
fn payload_frame_of(arm: &aeromanip_core::model::UrdfSource) -> Option<String> {
    if arm.robot.links.iter().any(|l| l.name == "gripper_tip") {
        return Some("gripper_tip".into());
    }
    let tool = arm.fixed_links().last().map(String::from);
    tool.or_else(|| arm.root_link().ok())
}

fn overrides(args: &RunArgs) -> Result<Vec<(String, toml::Value)>, CliError> {
    use toml::Value::{Float, String as Str};
    let mut o: Vec<(String, toml::Value)> = Vec::new();
    let mut put = |k: &str, v: toml::Value| o.push((k.to_string(), v));
    // `--set` first: a named option says the same more specifically, so it wins
    // (`overruled_sets` notes where they differ).
    for item in &args.scenario.set {
        let (key, value) = item
            .split_once('=')
            .filter(|(key, _)| !key.trim().is_empty())
            .ok_or_else(|| {
                bad(format!(
                    "--set '{item}': expected KEY=VALUE (a dotted field name, '=', a value)"
                ))
            })?;
        put(key.trim(), parse_value(value.trim()));
    }
    if let Some(m) = args.model {
        let name = match m {
            ModelArg::Coupled => "coupled",
            ModelArg::Decoupled => "decoupled",
            ModelArg::Corrected => "corrected",
        };
        put("simulation.model", Str(name.into()));
    }
    if let Some(m) = args.scenario.uav_model {
        put(
            "simulation.uav_model",
            Str(match m {
                UavModelArg::Nonlinear => "nonlinear",
                UavModelArg::Paper => "paper",
            }
            .into()),
        );
    }
    if let Some(a) = args.scenario.arm_drive {
        put(
            "simulation.arm_drive",
            Str(match a {
                ArmDriveArg::Prescribed => "prescribed",
                ArmDriveArg::Servo => "servo",
            }
            .into()),
        );
    }
    if let Some(c) = args.scenario.compensation {
        let name = match c {
            CompensationArg::None => "none",
            CompensationArg::PositionHold => "position_hold",
            CompensationArg::FeedForward => "feed_forward",
            CompensationArg::Both => "feed_forward_and_position_hold",
        };
        put("simulation.compensation", Str(name.into()));
    }
    for (key, value) in [
        ("simulation.step_s", args.scenario.step),
        ("simulation.duration_s", args.scenario.duration),
        ("simulation.log_rate_hz", args.scenario.log_rate),
    ] {
        if let Some(v) = value {
            put(key, Float(v));
        }
    }
    if let Some(kg) = args.scenario.payload {
        o.push(("payload.mass_kg".into(), Float(kg)));
    }
    Ok(o)
}

/// The named option that sets `field` (each of `overrides`' after the `--set`s).
fn option_of(field: &str) -> &'static str {
    match field {
        "simulation.model" => "--model",
        "simulation.uav_model" => "--uav-model",
        "simulation.arm_drive" => "--arm-drive",
        "simulation.compensation" => "--compensation",
        "simulation.step_s" => "--step",
        "simulation.duration_s" => "--duration",
        "simulation.log_rate_hz" => "--log-rate",
        "payload.mass_kg" => "--payload",
        _ => "a named option",
    }
}

/// Whether `a` and `b` give the field `key` the same value: 5 and 5.0 do, and two
/// names of one choice (`both` and `feed_forward_and_position_hold`).
fn same_setting(key: &str, a: &toml::Value, b: &toml::Value) -> bool {
    use aeromanip_core::sim::scenario::{ArmDriveKind, Compensation, UavModelKind};
    fn as_choice<T: serde::de::DeserializeOwned + PartialEq>(
        a: &toml::Value,
        b: &toml::Value,
    ) -> Option<bool> {
        Some(a.clone().try_into::<T>().ok()? == b.clone().try_into::<T>().ok()?)
    }
    let choice = match key {
        "simulation.model" => as_choice::<ModelKind>(a, b),
        "simulation.uav_model" => as_choice::<UavModelKind>(a, b),
        "simulation.arm_drive" => as_choice::<ArmDriveKind>(a, b),
        "simulation.compensation" => as_choice::<Compensation>(a, b),
        _ => None,
    };
    choice.unwrap_or_else(|| match (a, b) {
        (toml::Value::Integer(i), toml::Value::Float(x))
        | (toml::Value::Float(x), toml::Value::Integer(i)) => *i as f64 == *x,
        _ => a == b,
    })
}

/// A note for each `--set` a named option of the same field overrules with another value
/// (`--duration 2` over `--set simulation.duration_s=5`), which would otherwise go
/// unremarked. `overrides` holds the `set` items first, then the named options'.
fn overruled_sets(overrides: &[(String, toml::Value)], set: &[String]) -> Vec<String> {
    let (by_set, named) = overrides.split_at(set.len());
    let mut notes = Vec::new();
    for (key, value) in named {
        let overruled = (by_set.iter().zip(set))
            .filter(|((k, v), _)| k == key && !same_setting(key, v, value))
            .map(|(_, item)| format!("--set '{item}'"));
        let overruled: Vec<String> = overruled.collect();
        if !overruled.is_empty() {
            // As the option sets it: `--duration 2`, `--model decoupled`.
            let shown = match value {
                toml::Value::String(text) => text.clone(),
                toml::Value::Float(x) => x.to_string(),
                other => other.to_string(),
            };
            notes.push(format!(
                "{} {shown} overrules {} (a named option wins over a --set of its field)",
                option_of(key),
                overruled.join(" and ")
            ));
        }
    }
    notes
}

/// A `--set` value as TOML (number, bool, array, table), or else as a string.
fn parse_value(text: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {text}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

/// Whether `run` and `compare` show progress: not with `--quiet` or `--json`, nor when
/// standard output is no terminal (a script reads it, or the log goes there with
/// `--out -`). The bars go to standard error, and indicatif draws nothing where that is
/// no terminal either.
fn shows_progress(args: &RunArgs) -> bool {
    !(args.quiet || args.json) && std::io::stdout().is_terminal()
}

/// The progress bar of `sim`'s run, hidden unless [`shows_progress`].
fn progress_bar(args: &RunArgs, sim: &Simulation) -> ProgressBar {
    match shows_progress(args) {
        true => labelled_bar(&progress_label(sim), sim.total_steps()),
        false => ProgressBar::hidden(),
    }
}

/// One progress bar per simulation of `sims`, one under the other (they run at the same
/// time), their labels padded so that the bars line up; hidden unless [`shows_progress`].
fn progress_bars(args: &RunArgs, sims: &[Simulation]) -> Vec<ProgressBar> {
    if !shows_progress(args) {
        return sims.iter().map(|_| ProgressBar::hidden()).collect();
    }
    let labels: Vec<String> = sims.iter().map(progress_label).collect();
    let width = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let lines = MultiProgress::new();
    (sims.iter().zip(&labels))
        .map(|(sim, label)| lines.add(labelled_bar(&format!("{label:width$}"), sim.total_steps())))
        .collect()
}

/// What `sim`'s progress bar says it runs: `pick-place (coupled)`.
fn progress_label(sim: &Simulation) -> String {
    format!("{} ({})", sim.scenario().file.name, sim.model_kind().name())
}

/// `⠖ pick-place (coupled) [=====>      ]  26% (2s elapsed, ETA 6s)` over `total` steps.
fn labelled_bar(label: &str, total: u64) -> ProgressBar {
    (ProgressBar::new(total))
        .with_style(progress_style())
        .with_message(label.to_string())
}

/// The bar takes the columns the text leaves, so that the line fits the terminal: a
/// 40-column bar made `pick-place (coupled)` two lines at 80 columns.
fn progress_style() -> ProgressStyle {
    ProgressStyle::with_template(
        "{spinner} {msg} [{wide_bar}] {percent:>3}% ({elapsed} elapsed, ETA {eta})",
    )
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .progress_chars("=> ")
}

/// `aeromanip run` and the named scenario commands.
pub fn run(name: &str, args: &RunArgs) -> Result<(), CliError> {
    if log_to_stdout(args) && args.json {
        return Err(bad(
            "--out - and --json both write to standard output: give the log a file, or \
             leave out --json (the summary then goes to standard error)",
        ));
    }
    let (scenario, overrides) = load_scenario(name, args)?;
    refuse_options_without_effect(args, &overrides, scenario.file.simulation.model)?;
    let mut sim = Simulation::new(&scenario)?;
    let log_path = log_path(args, &scenario, sim.model_kind());
    let log_output = log_path.as_deref().map(|p| (LOG, p));
    refuse_overwriting_the_input(name, log_path.iter().map(PathBuf::as_path))?;
    check_outputs(
        log_output
            .into_iter()
            .chain(args.plot.as_deref().map(|p| (PLOT, p))),
    )?;
    let bar = progress_bar(args, &sim);
    let result = sim.run(1000, |done, _| {
        bar.set_position(done);
        if interrupt::requested() {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    bar.finish_and_clear();
    let summary = match result {
        Err(SimError::Diverged { time_s, reason }) => {
            return Err(diverged(&sim, args, log_path.as_deref(), time_s, &reason))
        }
        other => other?,
    };
    // Ctrl-C during the last steps, after the loop's last look.
    if interrupt::requested() {
        return Err(interrupted(Some(sim.time_s())));
    }
    let title = report::plot_title(&scenario);
    let written = write_outputs(run_jobs(
        &sim,
        &summary,
        log_path.as_deref(),
        args.plot.as_deref(),
        &title,
    ))?;
    if args.json {
        let json = serde_json::to_string_pretty(&summary).map_err(bad)? + "\n";
        emit_after(&json, &written)?;
    } else if !args.quiet {
        let text = report::summary_text(&scenario, &summary, log_path.as_deref(), sim.log().len());
        match log_to_stdout(args) {
            true => eprint!("{text}"),
            false => emit_after(&text, &written)?,
        }
    }
    Ok(())
}

/// A run that diverged: the flight up to the failure goes to `NAME.diverged.mcap` beside
/// the log asked for (never under the name asked for, which stays as it was), and with
/// `--json` the summary so far, with the divergence, to standard output; the message
/// says what was written, and (without `--json`, whose summary holds them) the run's
/// warnings on lines of their own: what led to the divergence is often there.
fn diverged(
    sim: &Simulation,
    args: &RunArgs,
    log: Option<&Path>,
    time_s: f64,
    reason: &str,
) -> CliError {
    let mut message = SimError::Diverged {
        time_s,
        reason: reason.to_string(),
    }
    .to_string();
    let summary = sim.summary();
    let log_path = log.and_then(|l| diverged_path(l, "mcap"));
    let plot_path = args.plot.as_deref().and_then(|p| diverged_path(p, "svg"));
    let title = report::plot_title(sim.scenario()) + " (diverged)";
    let jobs = run_jobs(
        sim,
        &summary,
        log_path.as_deref(),
        plot_path.as_deref(),
        &title,
    );
    let names: Vec<String> = jobs
        .iter()
        .map(|j| format!("'{}'", j.path.display()))
        .collect();
    match write_outputs(jobs) {
        Ok(_) if !names.is_empty() => {
            message += &format!("; the flight up to it is in {}", names.join(" and "));
        }
        Ok(_) => {}
        // Ctrl-C while writing: the user asked to stop, and says so with its exit code.
        Err(e @ CliError::Interrupted { .. }) => return e,
        Err(e) => message += &format!("; its flight could not be written: {e}"),
    }
    let streams = [
        ("log", log, &log_path),
        ("plot", args.plot.as_deref(), &plot_path),
    ];
    for (what, asked, written) in streams {
        if asked.is_some() && written.is_none() {
            message += &format!("; no {what} was written (the {what} is a stream)");
        }
    }
    if args.json {
        // The summary has the divergence (`diverged`), as the log's summary does.
        let text = serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n";
        let _ = emit_after(&text, &[]);
    } else {
        for warning in &summary.warnings {
            message += &format!("\n  warning: {warning}");
        }
    }
    CliError::Diverged(message)
}

/// Where a diverged run's flight goes: `x.mcap` → `x.diverged.mcap` (and a plot `x.svg`
/// → `x.diverged.svg`, `extension`), beside it; none for a device or FIFO (a stream has
/// no "beside").
fn diverged_path(log: &Path, extension: &str) -> Option<PathBuf> {
    let dest = atomic::destination(log).ok()?;
    if dest.mode != atomic::WriteMode::Replace {
        return None;
    }
    // Beside the file the log would have replaced: a link's target, in the folder that
    // was probed, not beside the link; otherwise named as the user named the log.
    let is_link = std::fs::symlink_metadata(log).is_ok_and(|m| m.file_type().is_symlink());
    let beside = if is_link { dest.path.as_path() } else { log };
    let stem = beside.file_stem()?.to_string_lossy();
    Some(beside.with_file_name(format!("{stem}.diverged.{extension}")))
}

fn log_path(args: &RunArgs, scenario: &Scenario, kind: ModelKind) -> Option<PathBuf> {
    if args.no_log {
        return None;
    }
    if log_to_stdout(args) {
        return Some(PathBuf::from(atomic::STANDARD_OUTPUT));
    }
    Some(
        args.out.clone().unwrap_or_else(|| {
            PathBuf::from(format!("{}-{}.mcap", scenario.file.name, kind.name()))
        }),
    )
}

/// `--out -` (or `/dev/stdout`): the log goes to standard output (a pipe into another
/// program), and the summary to standard error.
fn log_to_stdout(args: &RunArgs) -> bool {
    args.out.as_deref().is_some_and(atomic::is_standard_output)
}

/// The outputs of `run`: the log, then the plot.
fn run_jobs<'a>(
    sim: &'a Simulation,
    summary: &'a RunSummary,
    log: Option<&'a Path>,
    plot: Option<&'a Path>,
    title: &'a str,
) -> Vec<Job<'a>> {
    let (scenario, kind, samples) = (sim.scenario(), sim.model_kind(), sim.log());
    let log = log.map(|path| {
        Job::new(LOG, path, move |i| {
            write_run_mcap_interruptible(path, scenario, kind, samples, summary, 0, Some(i))
        })
    });
    let plot = plot.map(|path| {
        Job::new(PLOT, path, move |i| {
            write_svg_interruptible(path, title, &[(kind.name(), samples)], Some(i))
        })
    });
    log.into_iter().chain(plot).collect()
}

/// `aeromanip compare`, with `args` made from its own (no model; a log only with
/// `--out`).
pub fn compare(name: &str, args: &RunArgs) -> Result<(), CliError> {
    let (scenario, overrides) = load_scenario(name, args)?;
    if sets_model(&overrides) {
        return Err(bad(
            "compare runs the coupled, decoupled and corrected models: simulation.model \
             cannot be set",
        ));
    }
    if let Some(out) = &args.out {
        if log_to_stdout(args) {
            return Err(bad(
                "compare writes one log per model (FILE-coupled.mcap, …): --out - cannot \
                 be standard output",
            ));
        }
        refuse_folder(out)?;
        // The name given, before each model's suffix is added to it.
        check_extension(LOG, out)?;
    }
    let logs: Vec<PathBuf> = match &args.out {
        Some(out) => COMPARED_MODELS
            .iter()
            .map(|k| with_model_suffix(out, k.name()))
            .collect(),
        None => Vec::new(),
    };
    let log_outputs = logs.iter().map(|p| (LOG, p.as_path()));
    refuse_overwriting_the_input(name, logs.iter().map(PathBuf::as_path))?;
    check_outputs(log_outputs.chain(args.plot.as_deref().map(|p| (PLOT, p))))?;
    let runs = run_compared_models(&scenario, args)?;
    if (runs.iter()).any(|(_, outcome)| matches!(outcome, Err(SimError::Diverged { .. }))) {
        return Err(compared_diverged(&runs, args, &logs));
    }
    // Each summary `run` returned is its simulation's at its end.
    let results = (runs.into_iter()).map(|(sim, outcome)| outcome.map(|_| RunResult::from(sim)));
    let comparison = Comparison::from_runs(&scenario, results)?;
    let title = report::plot_title(&scenario);
    let models = comparison_scenarios(&scenario);
    let written = write_outputs(compare_jobs(
        &models,
        &comparison,
        &logs,
        args.plot.as_deref(),
        &title,
    ))?;
    if args.json {
        let json = report::comparison_json(&comparison);
        let text = serde_json::to_string_pretty(&json).map_err(bad)? + "\n";
        emit_after(&text, &written)?;
    } else if !args.quiet {
        emit_after(&report::comparison_text(&scenario, &comparison), &written)?;
    }
    Ok(())
}

/// A named option, or a `--set` of its field, that the run's model ignores
/// (`sim::ignored_override`, over `overrides`, the list `overrides(args)` applied).
fn refuse_options_without_effect(
    args: &RunArgs,
    overrides: &[(String, toml::Value)],
    model: ModelKind,
) -> Result<(), CliError> {
    let Some((field, why)) = ignored_override(model, overrides) else {
        return Ok(());
    };
    let (named, remedy) = match field {
        "simulation.uav_model" => (
            args.scenario.uav_model.map(|_| "--uav-model".to_string()),
            "add --model decoupled, or run compare",
        ),
        _ => (
            args.scenario
                .arm_drive
                .map(|_| "--arm-drive servo".to_string()),
            "add --model coupled",
        ),
    };
    // Not by name: by the last `--set` of the field or of its whole table.
    let option = named.or_else(|| {
        let set = args.scenario.set.iter().rev().find(|item| {
            let key = item.split_once('=').map_or("", |(k, _)| k.trim());
            key == field || key == "simulation"
        });
        set.map(|item| format!("--set {item}"))
    });
    let option = option.unwrap_or_else(|| field.to_string());
    Err(bad(format!("{option}: {why} ({remedy})")))
}

/// The three models of `scenario` in parallel, as `sim::compare` runs them, each with its
/// progress bar as `run` shows one, stopped by Ctrl-C. The time reported is that of the
/// first model that was stopped.
fn run_compared_models(scenario: &Scenario, args: &RunArgs) -> Result<Vec<ComparedRun>, CliError> {
    let scenarios = comparison_scenarios(scenario);
    // Each simulation is built first: a setting one refuses is bad input, not a run.
    let mut sims: Vec<Simulation> = (scenarios.iter())
        .map(Simulation::new)
        .collect::<Result<_, _>>()?;
    let bars = progress_bars(args, &sims);
    let show = |i: usize, done, _total| bars[i].set_position(done);
    let outcomes = run_each_cancellable(&mut sims, &interrupt::REQUESTED, &show);
    // Cleared before anything else is written: the table, an error or the interruption.
    bars.iter().for_each(ProgressBar::finish_and_clear);
    if interrupt::requested() {
        let time_s = outcomes.iter().find_map(|r| match r {
            Err(SimError::Interrupted { time_s }) => Some(*time_s),
            _ => None,
        });
        return Err(interrupted(time_s));
    }
    Ok(sims.into_iter().zip(outcomes).collect())
}

/// A compared model's simulation, kept after its run, and how the run ended.
type ComparedRun = (Simulation, Result<RunSummary, SimError>);

/// `compare` where some model diverged: each diverged model's flight goes to
/// `FILE-MODEL.diverged.mcap` and each finished one's to its log, as `run` would write
/// them, and with `--json` every model's summary (so far, with `diverged`, for those that
/// diverged) goes to standard output. The message names every diverged model and what
/// was written. There is no comparison: the models did not cover the same flight.
fn compared_diverged(runs: &[ComparedRun], args: &RunArgs, logs: &[PathBuf]) -> CliError {
    // `logs` is empty without `--out`, else one per run; a model that failed otherwise
    // (no flight to show) writes none.
    let paths: Vec<Option<PathBuf>> = (runs.iter().enumerate())
        .map(|(k, (_, outcome))| match outcome {
            Ok(_) => logs.get(k).cloned(),
            Err(SimError::Diverged { .. }) => logs.get(k).and_then(|l| diverged_path(l, "mcap")),
            Err(_) => None,
        })
        .collect();
    // The plot of every model's flight so far, beside the one asked for.
    let plot = args.plot.as_deref().and_then(|p| diverged_path(p, "svg"));
    let flights: Vec<(&str, &aeromanip_core::sim::SimLog)> = runs
        .iter()
        .map(|(sim, _)| (sim.model_kind().name(), sim.log()))
        .collect();
    let title = runs.first().map_or(String::new(), |(sim, _)| {
        report::plot_title(sim.scenario()) + " (diverged)"
    });
    let mut jobs: Vec<Job> = (runs.iter().zip(&paths))
        .filter_map(|((sim, _), path)| {
            let path = path.as_deref()?;
            let (scenario, kind, summary) = (sim.scenario(), sim.model_kind(), sim.summary());
            Some(Job::new(LOG, path, move |i| {
                write_run_mcap_interruptible(path, scenario, kind, sim.log(), &summary, 0, Some(i))
            }))
        })
        .collect();
    if let Some(path) = plot.as_deref() {
        let (flights, title) = (&flights, &title);
        jobs.push(Job::new(PLOT, path, move |i| {
            write_svg_interruptible(path, title, flights, Some(i))
        }));
    }
    let written = write_outputs(jobs);
    if let Err(e @ CliError::Interrupted { .. }) = written {
        return e;
    }
    let failures: Vec<String> = (runs.iter())
        .filter_map(|(sim, outcome)| {
            let model = sim.model_kind().name();
            match outcome {
                Err(SimError::Diverged { time_s, reason }) => Some(format!(
                    "the {model} model diverged at t = {} s: {reason}",
                    aeromanip_core::sim::time_text(*time_s)
                )),
                Err(e) => Some(format!("the {model} model failed: {e}")),
                Ok(_) => None,
            }
        })
        .collect();
    let mut message = failures.join("; ");
    match &written {
        Ok(names) if !names.is_empty() => {
            message += &format!("; written: {} (no comparison)", names.join(", "))
        }
        Ok(_) => message += " (no comparison)",
        Err(e) => message += &format!("; the outputs could not all be written: {e}"),
    }
    if args.plot.is_some() && plot.is_none() {
        message += "; no plot was written (the plot is a stream)";
    }
    if args.json {
        let mut models = serde_json::Map::new();
        for (sim, _) in runs {
            let json = serde_json::to_value(sim.summary()).unwrap_or_default();
            models.insert(sim.model_kind().name().into(), json);
        }
        let scenario = runs
            .first()
            .map_or("", |(sim, _)| sim.scenario().file.name.as_str());
        let json = serde_json::json!({ "scenario": scenario, "models": models });
        let text = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
        let _ = emit_after(&text, &[]);
    }
    CliError::Diverged(message)
}

/// The outputs of `compare`: one log per run (`logs` is empty without `--out`, else one
/// per run in `COMPARED_MODELS` order), then the plot.
/// The logs of `comparison`'s runs, each with its model's scenario (`models`, in the
/// order of [`COMPARED_MODELS`]: a log records the scenario it ran, so that `run LOG`
/// runs that model again), and the plot.
fn compare_jobs<'a>(
    models: &'a [Scenario; 3],
    comparison: &'a Comparison,
    logs: &'a [PathBuf],
    plot: Option<&'a Path>,
    title: &'a str,
) -> Vec<Job<'a>> {
    let mut jobs: Vec<Job> = (comparison.runs.iter().zip(models).zip(logs))
        .map(|(((kind, run), scenario), path)| {
            Job::new(LOG, path, move |i| {
                write_run_mcap_interruptible(
                    path,
                    scenario,
                    *kind,
                    &run.log,
                    &run.summary,
                    0,
                    Some(i),
                )
            })
        })
        .collect();
    if let Some(path) = plot {
        let runs: Vec<(&str, &aeromanip_core::sim::SimLog)> = comparison
            .runs
            .iter()
            .map(|(k, r)| (k.name(), &r.log))
            .collect();
        jobs.push(Job::new(PLOT, path, move |i| {
            write_svg_interruptible(path, title, &runs, Some(i))
        }));
    }
    jobs
}

/// `compare --out` names the stem of its three logs: a folder (`runs/`, `..`) would put
/// them beside it, as `runs-coupled.mcap`.
fn refuse_folder(out: &Path) -> Result<(), CliError> {
    let text = out.to_string_lossy();
    let folder = out.is_dir()
        || out.file_name().is_none()
        || text.ends_with(std::path::MAIN_SEPARATOR)
        || text.ends_with('/');
    match folder {
        false => Ok(()),
        true => Err(bad(format!(
            "--out '{text}' is a folder; give a file name, e.g. '{}': compare writes one \
             log per model beside it (compare-coupled.mcap, …)",
            out.join("compare.mcap").display()
        ))),
    }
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
pub fn inspect(file: &str, json: bool) -> Result<(), CliError> {
    let (text, problem) = match json {
        true => {
            let (value, problem) = inspect::inspect_json(file).map_err(bad)?;
            (
                serde_json::to_string_pretty(&value).map_err(bad)? + "\n",
                problem,
            )
        }
        false => {
            let inspected = inspect::inspect_text(file).map_err(bad)?;
            (inspected.text, inspected.problem)
        }
    };
    emit(&text)?;
    problem.map_or(Ok(()), |why| Err(bad(why)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;
    use std::sync::atomic::Ordering;

    /// A terminal of `width` columns that keeps each text drawn on it.
    #[derive(Debug)]
    struct Terminal {
        width: u16,
        drawn: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
    }

    impl indicatif::TermLike for Terminal {
        fn width(&self) -> u16 {
            self.width
        }
        fn move_cursor_up(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn move_cursor_down(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn move_cursor_right(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn move_cursor_left(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn write_line(&self, s: &str) -> io::Result<()> {
            self.write_str(s)
        }
        fn write_str(&self, s: &str) -> io::Result<()> {
            self.drawn.lock().unwrap().push(s.to_string());
            Ok(())
        }
        fn clear_line(&self) -> io::Result<()> {
            Ok(())
        }
        fn flush(&self) -> io::Result<()> {
            Ok(())
        }
    }

    /// The bar line of `sim` drawn at 26 % on a terminal of `width` columns.
    fn drawn_bar(sim: &Simulation, width: u16) -> String {
        let drawn = std::sync::Arc::default();
        let terminal = Terminal {
            width,
            drawn: std::sync::Arc::clone(&drawn),
        };
        let bar = labelled_bar(&progress_label(sim), sim.total_steps());
        bar.set_draw_target(indicatif::ProgressDrawTarget::term_like(Box::new(terminal)));
        bar.set_position(sim.total_steps() * 26 / 100);
        bar.force_draw();
        let lines = drawn.lock().unwrap();
        let bar_line = lines.iter().rev().find(|text| text.contains('['));
        bar_line.expect("the bar was drawn").clone()
    }

    /// The bar took two lines at 80 columns: `⠖ pick-place (coupled) [` and a 40-column
    /// bar made 93. It now fits for every shipped scenario and compared model, with
    /// room left for the bar and for longer times (`89s elapsed, ETA 89m`).
    #[test]
    fn the_progress_bar_fits_80_columns() {
        for name in aeromanip_core::assets::scenario_names() {
            let scenario = Scenario::builtin(name).unwrap();
            for model in comparison_scenarios(&scenario) {
                let sim = Simulation::new(&model).unwrap();
                let line = drawn_bar(&sim, 80);
                assert_eq!(line.chars().count(), 80, "{line}");
                let bar = line.split_once('[').unwrap().1.split_once(']').unwrap().0;
                assert!(bar.len() >= 20, "{line}");
                assert!(line.contains("]  26% (0s elapsed, ETA "), "{line}");
            }
        }
    }

    #[test]
    fn an_interruption_says_when_it_is_known() {
        let message = |e: CliError| match e {
            CliError::Interrupted { message: m, .. } => m,
            _ => panic!("not an interruption"),
        };
        let during = message(interrupted(Some(12.5)));
        assert!(during.contains("at simulated t = 12.500 s"), "{during}");
        let before = message(interrupted(None));
        assert!(
            !before.contains("simulated t") && before.contains("no output"),
            "{before}"
        );
    }

    /// A job for `path` that gives `result`, pressing Ctrl-C first if `press`, and counts
    /// its calls in `calls`.
    fn job<'a>(
        path: &'a str,
        press: bool,
        result: Result<(), &'a str>,
        calls: &'a Cell<u32>,
    ) -> Job<'a> {
        Job::new(LOG, Path::new(path), move |_| {
            calls.set(calls.get() + 1);
            if press {
                interrupt::REQUESTED.store(true, Ordering::SeqCst);
            }
            result
        })
    }

    /// `write_outputs(jobs)`, from Ctrl-C not pressed; the message of an interruption.
    fn write_jobs(jobs: Vec<Job>) -> Result<Vec<String>, CliError> {
        let _lock = interrupt::TEST_LOCK
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        interrupt::REQUESTED.store(false, Ordering::SeqCst);
        let result = write_outputs(jobs);
        interrupt::REQUESTED.store(false, Ordering::SeqCst);
        result
    }

    fn interruption(e: Result<Vec<String>, CliError>) -> String {
        match e {
            Err(CliError::Interrupted { message: m, .. }) => m,
            e => panic!("not an interruption: {e:?}"),
        }
    }

    #[test]
    fn after_ctrl_c_no_further_output_is_started() {
        let calls = &Cell::new(0);
        let e = write_jobs(vec![
            job("a", true, Ok(()), calls),
            job("b", false, Ok(()), calls),
        ]);
        let m = interruption(e);
        assert!(m.contains("written: the MCAP log 'a'; not written"), "{m}");
        assert_eq!(calls.get(), 1, "the second output was started");
    }

    #[test]
    fn ctrl_c_during_the_last_output_is_reported_even_if_it_was_written() {
        let m = interruption(write_jobs(vec![job("a", true, Ok(()), &Cell::new(0))]));
        assert!(
            m.ends_with("every output was written: the MCAP log 'a'"),
            "{m}"
        );
    }

    #[test]
    fn a_failed_output_is_an_interruption_only_after_ctrl_c() {
        let calls = &Cell::new(0);
        let e = write_jobs(vec![job("a", false, Err("disk full"), calls)]);
        assert!(
            matches!(&e, Err(CliError::BadInput(m)) if m == "disk full"),
            "{e:?}"
        );
        let m = interruption(write_jobs(vec![job("a", true, Err("stopped"), calls)]));
        assert!(m.contains("no output was written"), "{m}");
    }

    /// An output that could not be written after another was used to say nothing of the
    /// first: a script saw exit 2 and could not tell a fresh log from a stale one.
    #[test]
    fn a_failed_output_names_those_written_before_it() {
        let calls = &Cell::new(0);
        let e = write_jobs(vec![
            job("a", false, Ok(()), calls),
            job("b", false, Err("disk full"), calls),
        ]);
        assert!(
            matches!(&e, Err(CliError::BadInput(m))
                if m == "disk full (written before it: the MCAP log 'a')"),
            "{e:?}"
        );
    }

    #[test]
    fn an_interruption_while_writing_names_what_was_written() {
        let message = |written| match interrupted_writing(&["A".into(), "B".into()], written) {
            CliError::Interrupted { message: m, .. } => m,
            _ => panic!("not an interruption"),
        };
        assert!(
            message(0).ends_with("; no output was written (an existing file is left as it was)")
        );
        assert!(message(1)
            .ends_with("; written: A; not written (an existing file is left as it was): B"));
        assert!(message(2).ends_with("; every output was written: A, B"));
    }
}
