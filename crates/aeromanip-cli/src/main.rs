//! `aeromanip`: runs the paper's scenarios (or any scenario file), compares the coupled,
//! decoupled and corrected models, writes MCAP logs for Foxglove and SVG plots.
//!
//! Exit codes, Ctrl-C, SIGTERM and SIGHUP: see [`AFTER_HELP`], which `--help` prints.

mod commands;
mod inspect;
mod interrupt;
mod report;

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

/// The end of `aeromanip --help`: what a script needs to know of the exit status.
const AFTER_HELP: &str = "\
Exit codes: 0 ok; 2 bad input, or an output (log, plot, standard output) that cannot be
written (the message names the outputs written before it); 3 the simulation diverged;
130 interrupted by Ctrl-C; 143 SIGTERM; 129 SIGHUP (after its clean-up the process ends
by the signal itself, as a shell expects of a program the signal stopped).

Ctrl-C during a simulation stops it and writes nothing. Ctrl-C while the outputs are
being written stops the one being written: its temporary file is removed and a file
already at its path is left as it was (a FIFO or device stops where it was); the outputs
after it are not written, and the message names those completed before. A further Ctrl-C
cannot cut that cleanup short; at other times a second Ctrl-C kills the process at once.
SIGTERM and SIGHUP do the same as Ctrl-C; a signal ignored at start (nohup) stays ignored.";

#[derive(Parser, Debug)]
#[command(
    name = "aeromanip",
    version,
    about = "Fast simulator of aerial manipulators: a multirotor UAV carrying a robot arm",
    after_help = AFTER_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The paper's §V: 3-DOF arm pick-and-place under the S1000 (scenario `pick-place`).
    PickPlace(RunArgs),
    /// The paper's §IV: 1-DOF arm swing 0° → 65° → 0° (scenario `swing-1dof`).
    Swing(RunArgs),
    /// The S1000 alone, trimmed in hover (scenario `hover`).
    Hover(RunArgs),
    /// One rotor stops in hover (scenario `rotor-failure`).
    RotorFailure(RunArgs),
    /// Runs a scenario file, a shipped scenario by name, or again the scenario of a log.
    Run {
        /// Scenario TOML file, a shipped name (pick-place, swing-1dof, hover, rotor-failure),
        /// an MCAP log of aeromanip's (the scenario it ran, every setting and override), or
        /// `-` for scenario TOML on standard input.
        scenario: String,
        #[command(flatten)]
        args: RunArgs,
    },
    /// Runs the coupled, decoupled and corrected models of one scenario and prints their
    /// differences.
    Compare {
        /// Scenario file, shipped name, an MCAP log of aeromanip's (the scenario it ran), or
        /// `-` (standard input).
        #[arg(default_value = "pick-place")]
        scenario: String,
        #[command(flatten)]
        args: CompareArgs,
    },
    /// Prints mass, centre of mass, inertia, joints and degrees of freedom of a URDF,
    /// a vehicle file or a scenario (and for a scenario what a run does: its length,
    /// rates, events and warnings); or the run, scenario, time span and channels of an
    /// MCAP log.
    Inspect {
        /// A `.urdf`, a vehicle `.toml`, a scenario `.toml`, a shipped scenario name, an
        /// `.mcap` log, or `-` (standard input).
        file: String,
        /// The same as one JSON object on stdout (SI units; an unlimited joint's limit
        /// is null).
        #[arg(long)]
        json: bool,
    },
}

/// The interaction model (`--model`).
#[derive(Clone, Copy, Debug, ValueEnum)]
enum ModelArg {
    Coupled,
    Decoupled,
    Corrected,
}

/// UAV equations of the decoupled models (`--uav-model`).
#[derive(Clone, Copy, Debug, ValueEnum)]
enum UavModelArg {
    Nonlinear,
    Paper,
}

/// Thrust allocator (`--allocator`). Each value also takes the scenario file's name
/// for it, so that a value copies from a file to the command line.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum AllocatorArg {
    /// Pseudo-inverse with clipping.
    #[value(alias = "pseudo_inverse", alias = "pseudo-inverse")]
    Pinv,
    /// Quadratic program with rotor bounds (clarabel).
    Qp,
}

/// Compensation of the arm by the flight controller (`--compensation`); the scenario
/// file's names are aliases.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum CompensationArg {
    None,
    #[value(alias = "position_hold")]
    PositionHold,
    #[value(alias = "feed_forward")]
    FeedForward,
    /// Feed-forward of the reaction wrench plus position hold.
    #[value(
        alias = "feed_forward_and_position_hold",
        alias = "feed-forward-and-position-hold"
    )]
    Both,
}

/// Arm drive of the coupled model (`--arm-drive`).
#[derive(Clone, Copy, Debug, ValueEnum)]
enum ArmDriveArg {
    Prescribed,
    Servo,
}

/// The scenario's settings that a run and a comparison both take.
#[derive(Args, Debug, Clone)]
struct ScenarioArgs {
    /// UAV equations of the decoupled models.
    #[arg(long, value_enum)]
    uav_model: Option<UavModelArg>,
    /// Thrust allocator.
    #[arg(long, value_enum)]
    allocator: Option<AllocatorArg>,
    /// Arm drive.
    #[arg(long, value_enum)]
    arm_drive: Option<ArmDriveArg>,
    /// Compensation of the arm's effect.
    #[arg(long, value_enum)]
    compensation: Option<CompensationArg>,
    /// RK4 step (s).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    step: Option<f64>,
    /// Simulated time (s).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Payload mass grasped by the gripper (kg).
    #[arg(long, value_name = "KG", allow_hyphen_values = true)]
    payload: Option<f64>,
    /// Log rate (Hz).
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    log_rate: Option<f64>,
    /// Any scenario field by dotted key, e.g. `--set controller.roll.kp=150` (repeatable;
    /// a named option such as `--duration` wins over a `--set` of the same field).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// A run's options (the shipped scenarios' commands and `run`).
#[derive(Args, Debug, Clone)]
struct RunArgs {
    /// Interaction model.
    #[arg(long, value_enum)]
    model: Option<ModelArg>,
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// MCAP log to write (default: SCENARIO-MODEL.mcap in the current directory; `-`
    /// streams it to standard output, and the summary to standard error).
    #[arg(long, value_name = "FILE.mcap")]
    out: Option<PathBuf>,
    /// Write no MCAP log.
    #[arg(long, conflicts_with = "out")]
    no_log: bool,
    /// SVG plot of lateral displacement, altitude and roll against time (and x and
    /// pitch when the run moves there).
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Machine-readable summary on stdout.
    #[arg(long)]
    json: bool,
    /// No progress bar and no summary text.
    #[arg(long)]
    quiet: bool,
}

/// `compare`'s options: no `--model` (it runs all three) and no log unless asked for.
#[derive(Args, Debug, Clone)]
struct CompareArgs {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// MCAP logs to write, one per model: FILE-coupled.mcap, FILE-decoupled.mcap,
    /// FILE-corrected.mcap (none by default).
    #[arg(long, value_name = "FILE.mcap")]
    out: Option<PathBuf>,
    /// SVG plot of the three models' lateral displacement, altitude and roll (and x and
    /// pitch when a run moves there).
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Machine-readable summaries and errors against the coupled model on stdout.
    #[arg(long)]
    json: bool,
    /// No progress bar and no table.
    #[arg(long)]
    quiet: bool,
}

impl From<CompareArgs> for RunArgs {
    fn from(c: CompareArgs) -> Self {
        let no_log = c.out.is_none();
        RunArgs {
            model: None,
            scenario: c.scenario,
            out: c.out,
            no_log,
            plot: c.plot,
            json: c.json,
            quiet: c.quiet,
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    interrupt::install();
    let outcome = match cli.command {
        Command::PickPlace(args) => commands::run("pick-place", &args),
        Command::Swing(args) => commands::run("swing-1dof", &args),
        Command::Hover(args) => commands::run("hover", &args),
        Command::RotorFailure(args) => commands::run("rotor-failure", &args),
        Command::Run { scenario, args } => commands::run(&scenario, &args),
        Command::Compare { scenario, args } => commands::compare(&scenario, &args.into()),
        Command::Inspect { file, json } => commands::inspect(&file, json),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            report_error(&e);
            if let commands::CliError::Interrupted { .. } = e {
                interrupt::end_by_signal();
            }
            ExitCode::from(e.exit_code())
        }
    }
}

/// Prints `e` on stderr. Ctrl-C is the user's doing, not an error; and a stderr that cannot
/// be written must not turn the exit code into a panic's.
fn report_error(e: &commands::CliError) {
    use std::io::Write;
    let line = match e {
        commands::CliError::Interrupted { message: m, .. } => format!("aeromanip: {m}\n"),
        e => format!("error: {e}\n"),
    };
    let _ = std::io::stderr().write_all(line.as_bytes());
}
