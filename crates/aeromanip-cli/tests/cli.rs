//! The `aeromanip` binary end to end: summaries, logs, exit codes, and that a failed run
//! leaves no file behind.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

fn aeromanip(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_aeromanip"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

/// `aeromanip args` in `dir` with `input` on its standard input.
fn aeromanip_fed(args: &[&str], dir: &Path, input: &[u8]) -> Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_aeromanip"))
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    child.stdin.take().unwrap().write_all(input).unwrap();
    child.wait_with_output().unwrap()
}

/// A fresh, empty folder for one test, under cargo's per-target temporary directory (not
/// the system's, which would collect one folder per test per run).
fn scratch(test: &str) -> PathBuf {
    common::scratch_dir(&format!("run-{test}"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// The message of a command refused as bad input (exit 2), for the test to look at.
fn refused(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(2), "{}", stderr(o));
    stderr(o)
}

#[test]
fn pick_place_prints_the_summary_and_writes_a_log() {
    let dir = scratch("summary");
    let o = aeromanip(&["pick-place", "--duration", "12"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for line in [
        "final lateral displacement",
        "peak roll",
        "final horizontal distance",
        "peak pitch",
        "peak altitude error",
        "peak rotor use",
        "saturation",
        "wall time",
        "real time",
        "pick-place-coupled.mcap",
    ] {
        assert!(text.contains(line), "missing '{line}' in\n{text}");
    }
    assert!(dir.join("pick-place-coupled.mcap").exists());
}

#[test]
fn the_summary_says_when_each_event_happened_and_which_the_run_did_not_reach() {
    let dir = scratch("events");
    let args = ["rotor-failure", "--duration", "3", "--no-log"];
    let o = aeromanip(&args, &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("2.000 s  rotor 0 fails\n"), "{text}");
    let late = [&args[..], &["--set", "rotor_failure.at_s=100"]].concat();
    let o = aeromanip(&late, &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let expected =
        "100.000 s  rotor 0 fails (not reached: the run ended at 3.000 s; rotor_failure.at_s)";
    assert!(text.contains(expected), "{text}");
}

#[test]
fn compare_with_a_servo_says_that_only_the_coupled_arm_is_servo_driven() {
    let dir = scratch("compare-servo");
    let args = ["compare", "swing-1dof", "--duration", "2"];
    let o = aeromanip(&[&args[..], &["--arm-drive", "servo"]].concat(), &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let note = "the coupled model's arm is servo-driven";
    assert!(String::from_utf8_lossy(&o.stdout).contains(note));
    let o = aeromanip(&args, &dir);
    assert!(!String::from_utf8_lossy(&o.stdout).contains(note));
}

/// On a terminal `compare` draws a progress bar per model on standard error (it used to
/// show a blank screen until its table); without one, as here, there is no bar: the
/// table alone, on standard output, and nothing on standard error.
#[test]
fn compare_without_a_terminal_writes_its_table_and_no_progress() {
    let dir = scratch("compare-no-terminal");
    let o = aeromanip(&["compare", "hover", "--duration", "0.5"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with("hover — coupled vs decoupled vs corrected"),
        "{text}"
    );
}

#[test]
fn json_summary_has_the_documented_fields() {
    let dir = scratch("json");
    let o = aeromanip(&["swing", "--duration", "3", "--json", "--no-log"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "final_lateral_m",
        "peak_lateral_m",
        "peak_roll_deg",
        "peak_altitude_error_m",
        "peak_rotor_use",
        "saturation_s",
        "wall_s",
        "realtime_factor",
    ] {
        assert!(v[key].is_number(), "{key} in {v}");
    }
    assert!(
        std::fs::read_dir(&dir).unwrap().next().is_none(),
        "--no-log wrote a file"
    );
}

#[test]
fn compare_json_has_one_summary_per_model() {
    let dir = scratch("compare");
    let o = aeromanip(
        &[
            "compare",
            "swing-1dof",
            "--duration",
            "3",
            "--json",
            "--plot",
            "cmp.svg",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scenario"], "swing-1dof");
    for model in ["coupled", "decoupled", "corrected"] {
        assert!(
            v["models"][model]["final_lateral_m"].is_number(),
            "{model} in {v}"
        );
    }
    let svg = std::fs::read_to_string(dir.join("cmp.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("decoupled"));
}

#[test]
fn repeated_runs_write_bit_identical_logs() {
    let dir = scratch("repeat");
    for name in ["a.mcap", "b.mcap"] {
        let o = aeromanip(
            &[
                "pick-place",
                "--duration",
                "4",
                "--allocator",
                "qp",
                "--out",
                name,
                "--quiet",
            ],
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert_eq!(
        std::fs::read(dir.join("a.mcap")).unwrap(),
        std::fs::read(dir.join("b.mcap")).unwrap()
    );
}

/// The scenario file's names of the allocator and compensation work on the command line
/// too (a value copies from a file), and mean what the short names do.
#[test]
fn option_values_take_the_scenario_files_names() {
    let dir = scratch("file-names");
    let json = |allocator: &str, compensation: &str| {
        let args = ["pick-place", "--duration", "0.2", "--no-log", "--json"];
        let more = ["--allocator", allocator, "--compensation", compensation];
        let o = aeromanip(&[&args[..], &more[..]].concat(), &dir);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        (
            v["allocator"].clone(),
            v["compensation"].clone(),
            v["final_lateral_m"].clone(),
        )
    };
    let short = json("pinv", "both");
    assert_eq!(short.0, "pseudo_inverse");
    assert_eq!(short.1, "feed_forward_and_position_hold");
    assert_eq!(
        json("pseudo_inverse", "feed_forward_and_position_hold"),
        short
    );
    assert_eq!(
        json("pseudo-inverse", "feed-forward-and-position-hold"),
        short
    );
    assert_eq!(json("pinv", "position_hold").1, "position_hold");
    assert_eq!(json("pinv", "feed_forward").1, "feed_forward");
}

/// A path given with `--set` is relative to the working directory, for a scenario file
/// in another folder too (whose own paths are relative to that folder).
#[test]
fn a_set_path_is_relative_to_the_working_directory() {
    let dir = scratch("set-path");
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");
    std::fs::copy(
        format!("{assets}/urdf/arm_1dof.urdf"),
        dir.join("mine.urdf"),
    )
    .unwrap();
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    let scenario = "name = \"s\"\nvehicle = \"shipped:vehicles/s1000.toml\"\n\
                    arm = \"shipped:urdf/arm_3dof.urdf\"\n[simulation]\nduration_s = 0.2\n";
    std::fs::write(dir.join("sub/s.toml"), scenario).unwrap();
    let args = [
        "run",
        "sub/s.toml",
        "--no-log",
        "--json",
        "--set",
        "arm=mine.urdf",
    ];
    let o = aeromanip(&args, &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["steps"], 200);
    // Not the scenario's folder: sub/mine.urdf does not exist, and is not what is named.
    let o = aeromanip(
        &["run", "sub/s.toml", "--no-log", "--set", "arm=other.urdf"],
        &dir,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let wanted = dir.canonicalize().unwrap().join("other.urdf");
    assert!(
        err.contains(&format!("cannot read '{}'", wanted.display())),
        "{err}"
    );
}

/// Runs a failing command and checks the exit code, that stderr names `needle`, and
/// that the log asked for was not written.
fn fails(args: &[&str], code: i32, needles: &[&str]) {
    // One folder per call: tests run in parallel, and calls of one length used to share.
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let dir = scratch(&format!("fail{}", CALLS.fetch_add(1, Ordering::Relaxed)));
    let mut all = args.to_vec();
    all.extend(["--out", "run.mcap"]);
    let o = aeromanip(&all, &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: '{n}' not in {err}");
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "{args:?} left {left:?}");
}

#[test]
fn bad_input_exits_2_and_names_the_key() {
    fails(
        &["pick-place", "--set", "simulation.no_such_key=1"],
        2,
        &["no_such_key"],
    );
    fails(
        &["pick-place", "--set", "simulation.duration_s=\"long\""],
        2,
        &["simulation.duration_s", "string"],
    );
    fails(
        &["pick-place", "--step=0"],
        2,
        &["simulation.step_s", "positive"],
    );
    fails(
        &[
            "pick-place",
            "--set",
            "trajectory.segments=[{to_deg=[150,0,0],duration_s=5}]",
        ],
        2,
        &["unreachable", "joint1", "150"],
    );
    fails(&["run", "no-such-scenario"], 2, &["no-such-scenario"]);
    // compare runs all three models and writes logs only with --out: neither option
    // is offered (--help listed both, and --no-log did nothing), nor the model's field.
    for option in ["--model", "--no-log"] {
        let args = ["compare", "swing-1dof", option];
        fails(&args, 2, &["unexpected argument", option]);
    }
    let set_model = [
        "compare",
        "swing-1dof",
        "--set",
        "simulation.model=decoupled",
    ];
    fails(&set_model, 2, &["simulation.model cannot be set"]);
    // A name with an extension is a file, never a shipped scenario's name.
    fails(&["run", "my.scn"], 2, &["cannot read scenario 'my.scn'"]);
    fails(
        &["hover", "--duration", "0.1", "--plot", "p.png"],
        2,
        &["the plot 'p.png'", "must end in .svg"],
    );
    // compare's --out is checked as given, before each model's suffix.
    let dir = scratch("compare-extension");
    let o = aeromanip(
        &["compare", "hover", "--duration", "0.1", "--out", "x.png"],
        &dir,
    );
    assert!(
        stderr(&o).contains("the MCAP log 'x.png'"),
        "{}",
        stderr(&o)
    );
    let dir = scratch("log-extension");
    let o = aeromanip(&["hover", "--duration", "0.1", "--out", "run.log"], &dir);
    let e = refused(&o);
    assert!(
        e.contains("'run.log'") && stderr(&o).contains(".mcap"),
        "{e}"
    );
    assert!(
        std::fs::read_dir(&dir).unwrap().next().is_none(),
        "wrote a file"
    );
    // Options the run's model would ignore.
    fails(
        &["swing", "--uav-model", "paper"],
        2,
        &["--uav-model", "coupled"],
    );
    fails(
        &["swing", "--model", "decoupled", "--arm-drive", "servo"],
        2,
        &["--arm-drive servo", "decoupled"],
    );
    // The same fields by `--set`, or in a whole `simulation` table.
    fails(
        &["swing", "--set", "simulation.uav_model=paper"],
        2,
        &[
            "--set simulation.uav_model=paper",
            "coupled",
            "--model decoupled",
        ],
    );
    fails(
        &[
            "swing",
            "--model",
            "decoupled",
            "--set",
            "simulation.arm_drive=\"servo\"",
        ],
        2,
        &[
            "--set simulation.arm_drive=\"servo\"",
            "decoupled",
            "--model coupled",
        ],
    );
    // A named option wins over a `--set` of its field: prescribed, so nothing is ignored.
    let dir = scratch("named-wins");
    let args = ["swing", "--model", "decoupled", "--arm-drive", "prescribed"];
    let servo_set = ["--set", "simulation.arm_drive=servo", "--no-log", "--quiet"];
    let o = aeromanip(&[&args[..], &servo_set[..]].concat(), &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    // No whole step; a NaN limit (it turned the check off); a NaN event time.
    fails(
        &["hover", "--duration", "1e-9"],
        2,
        &["simulation.duration_s = 1e-9", "whole number of steps"],
    );
    fails(
        &["swing", "--set", "limits.max_tilt_deg=nan"],
        2,
        &["limits.max_tilt_deg = NaN"],
    );
    fails(
        &["hover", "--set", "rotor_failure={rotor=0, at_s=nan}"],
        2,
        &["rotor_failure.at_s = NaN"],
    );
    // Huge values in exponent form, not 309 digits; the field that is at fault.
    for (args, needle) in [
        (["hover", "--step", "1e308"], "simulation.step_s = 1e308"),
        (
            ["hover", "--log-rate", "1e308"],
            "simulation.log_rate_hz = 1e308",
        ),
        (
            ["pick-place", "--payload", "1e308"],
            "payload.mass_kg = 1e308",
        ),
        (
            ["pick-place", "--set", "mount_xyz_m=[nan,0,0]"],
            "mount_xyz_m[0] = NaN",
        ),
    ] {
        let o = aeromanip(&args, &scratch("huge"));
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle) && err.len() < 400, "{args:?}: {err}");
    }
}

#[test]
fn bad_scenario_file_names_file_line_and_key() {
    let dir = scratch("badfile");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/scenarios/swing-1dof.toml"
    ))
    .unwrap();
    let text = text.replace("[simulation]", "[simulation]\nstep_size = 0.001");
    std::fs::write(dir.join("bad.toml"), text).unwrap();
    let o = aeromanip(&["run", "bad.toml", "--no-log"], &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("line") && err.contains("step_size"),
        "{err}"
    );
}

/// A run that diverges at 0.6 s: a roll loop far too stiff for its 10 Hz rate.
const DIVERGING: [&str; 5] = [
    "pick-place",
    "--set",
    "controller.roll.kp=5000",
    "--set",
    "simulation.control_rate_hz=10",
];

/// A diverged run's message ends with the run's warnings, one a line: what led to it (a
/// payload the altitude loop could not lift) was only in `--json`'s summary.
#[test]
fn a_diverged_run_says_its_warnings() {
    let dir = scratch("diverged-warnings");
    let args = [
        "pick-place",
        "--payload",
        "6",
        "--set",
        "limits.max_excursion_m=3",
        "--no-log",
    ];
    let o = aeromanip(&args, &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert!(
        lines[0].starts_with("error: simulation diverged at t = "),
        "{err}"
    );
    let altitude = "  warning: the altitude loop's command was at its upper limit";
    assert!(
        lines[1..].iter().all(|l| l.starts_with("  warning: ")),
        "{err}"
    );
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with(altitude) && l.contains("leaves out the payload (6 kg)")),
        "{err}"
    );
    let o = aeromanip(&[&args[..], &["--json"]].concat(), &dir);
    assert_eq!(
        stderr(&o).lines().count(),
        1,
        "the summary has them: {}",
        stderr(&o)
    );
}

/// A diverged run exits 3 and leaves nothing under the names asked for; its flight up to
/// the failure goes beside them (`run.diverged.mcap`, `run.diverged.svg`: there used to
/// be nothing to look at, and the plot went unsaid), and `--json` gives the summary so
/// far with the divergence (it used to print nothing), as the log's summary does.
#[test]
fn diverging_run_exits_3_and_keeps_its_flight_apart() {
    let dir = scratch("diverged");
    let args = [
        &DIVERGING[..],
        &["--out", "run.mcap", "--plot", "run.svg", "--json"],
    ]
    .concat();
    let o = aeromanip(&args, &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("diverged at t = ")
            && err.contains("roll")
            && err.contains("the flight up to it is in 'run.diverged.mcap' and 'run.diverged.svg'"),
        "{err}"
    );
    assert_eq!(left_in(&dir), ["run.diverged.mcap", "run.diverged.svg"]);
    let flight = std::fs::read(dir.join("run.diverged.mcap")).unwrap();
    assert!(flight.starts_with(b"\x89MCAP0\r\n"));
    let plot = std::fs::read_to_string(dir.join("run.diverged.svg")).unwrap();
    assert!(
        plot.starts_with("<svg") && plot.contains("(diverged)"),
        "{}",
        &plot[..200.min(plot.len())]
    );
    let inspected = aeromanip(&["inspect", "run.diverged.mcap"], &dir);
    let text = String::from_utf8_lossy(&inspected.stdout);
    assert!(text.contains("diverged = {\"reason\":"), "{text}");
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let t = json["diverged"]["time_s"].as_f64().unwrap();
    assert!(t > 0.0 && json["duration_s"].as_f64() == Some(t), "{json}");
    assert!(json["diverged"]["reason"]
        .as_str()
        .unwrap()
        .contains("roll"));
    // A stream has no "beside": nothing more is written, and the message says so.
    let o = aeromanip(&[&DIVERGING[..], &["--out", "/dev/null"]].concat(), &dir);
    assert!(
        stderr(&o).contains("no log was written (the log is a stream)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn inspect_prints_mass_joints_and_dofs() {
    let dir = scratch("inspect");
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/urdf/arm_3dof.urdf"
    );
    let o = aeromanip(&["inspect", urdf], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    // Every arm on its root fixed, as a scenario mounts it: the joints are the degrees of
    // freedom, and what the root carries (a servo on the 3-DOF arm's mount) is counted
    // apart. Both used to differ with the root's mass: 6 DOF more for a root with one.
    assert!(
        text.contains("arm_3dof.urdf (root link 'arm_mount' fixed)")
            && text.contains("nv = 3,")
            && text.contains("joint3")
            && text.contains("every <inertial>: 1.3150 kg"),
        "{text}"
    );
    let arm1 = urdf.replace("arm_3dof", "arm_1dof");
    let o = aeromanip(&["inspect", &arm1], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("(root link 'arm_mount' fixed)") && text.contains("nv = 1,"),
        "{text}"
    );
    // A rigid robot is an airframe (or a load): floating, as a scenario flies it.
    let body = urdf.replace("arm_3dof", "s1000_body");
    let o = aeromanip(&["inspect", &body], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("(one rigid body, floating)")
            && text.contains("mass of the bodies 9.0000 kg"),
        "{text}"
    );
    // A link fixed to a massless root used to leave a total mass of 0 kg.
    let fixed_only = r#"<robot name="f"><link name="mount"/><link name="box"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link><joint name="bolt" type="fixed"><parent link="mount"/><child link="box"/></joint></robot>"#;
    std::fs::write(dir.join("fixed.urdf"), fixed_only).unwrap();
    let o = aeromanip(&["inspect", "fixed.urdf"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("links fixed to it: 1.0000 kg") && text.contains("nv = 0,"),
        "{text}"
    );
    // Limits in degrees, where a URDF takes radians: warned of by the URDF's own inspect,
    // not only by a scenario's run.
    let arm = std::fs::read_to_string(urdf).unwrap();
    let degrees = arm.replacen(r#"lower="-1.7453292519943295""#, r#"lower="-140""#, 1);
    assert_ne!(degrees, arm, "the arm's first lower limit");
    std::fs::write(dir.join("degrees.urdf"), degrees).unwrap();
    let o = aeromanip(&["inspect", "degrees.urdf"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("  warning: joint 'joint1' has limits [-8021.4°,")
            && text.contains("past a full turn: a URDF gives them in radians"),
        "{text}"
    );
    let json = inspected_json(&["degrees.urdf"], &dir);
    assert_eq!(json["warnings"].as_array().map(Vec::len), Some(1), "{json}");
    let json = inspected_json(&[urdf], &dir);
    assert_eq!(json["warnings"], serde_json::json!([]), "{json}");
    // A scenario's settings that change what its files say are named after the model
    // and vehicle they changed.
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/scenarios/pick-place.toml"
    );
    let scaled = std::fs::read_to_string(shipped).unwrap().replace(
        "arm = \"../urdf/arm_3dof.urdf\"",
        "arm = \"shipped:urdf/arm_3dof.urdf\"\narm_mass_scale = 2.0\n\
         vehicle_overrides = { rotor_defaults = { time_constant_s = 0.05 } }",
    );
    let scaled = scaled.replace("../vehicles/", "shipped:vehicles/");
    std::fs::write(dir.join("scaled.toml"), scaled).unwrap();
    let o = aeromanip(&["inspect", "scaled.toml"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("link3          mass 0.9100 kg")
            && text.contains("τ 0.05 s")
            && text.contains("applied above: arm_mass_scale = 2 (the arm's masses")
            && text
                .contains("applied above: vehicle_overrides.rotor_defaults.time_constant_s = 0.05"),
        "{text}"
    );
    // A shipped name is the shipped scenario, even beside a folder of that name.
    std::fs::create_dir_all(dir.join("pick-place")).unwrap();
    let o = aeromanip(&["inspect", "pick-place"], &dir);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("8 rotors"));
    // A URDF that does not validate is named.
    let mut bad = std::fs::read_to_string(urdf).unwrap();
    let start = bad.find("<mass value=\"").unwrap() + "<mass value=\"".len();
    let end = start + bad[start..].find('"').unwrap();
    bad.replace_range(start..end, "nan");
    std::fs::write(dir.join("bad.urdf"), bad).unwrap();
    let o = aeromanip(&["inspect", "bad.urdf"], &dir);
    assert!(stderr(&o).contains("bad.urdf: link"), "{}", stderr(&o));
    // A vehicle file without its rotors is still read as a vehicle, and says what is missing.
    let vehicle = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/vehicles/s1000.toml"
    ))
    .unwrap();
    let cut = vehicle.find("[[rotors]]").unwrap();
    std::fs::write(dir.join("no_rotors.toml"), &vehicle[..cut]).unwrap();
    let o = aeromanip(&["inspect", "no_rotors.toml"], &dir);
    let e = refused(&o);
    assert!(e.contains("no rotors"), "{e}");
    // A whole one: its airframe's mass and thrust-to-weight, or why its URDF does not load
    // (an error: a scenario flying it fails there).
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/vehicles/s1000.toml"
    );
    let o = aeromanip(&["inspect", shipped], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("mass 9.0000 kg; max thrust / weight 2.76"),
        "{text}"
    );
    let moved = vehicle.replace("../urdf/s1000_body.urdf", "gone.urdf");
    std::fs::write(dir.join("moved.toml"), moved).unwrap();
    let o = aeromanip(&["inspect", "moved.toml"], &dir);
    let e = refused(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("8 rotors"));
    let why =
        "vehicle 'moved.toml': its airframe gone.urdf (body_urdf) cannot be loaded: cannot read";
    assert!(e.contains(why) && !e.contains("shipped"), "{e}");
    // What inspect cannot read says so: a file that is not MCAP, an empty file, a path
    // that is not there.
    std::fs::write(dir.join("run.mcap"), b"not a log").unwrap();
    std::fs::write(dir.join("empty.toml"), "").unwrap();
    for (file, needle) in [
        (
            "run.mcap",
            "is not an MCAP log: it does not start with MCAP's magic bytes",
        ),
        ("empty.toml", "is empty"),
        ("no/such.toml", "cannot read"),
        ("./no-such", "cannot read"),
        ("no-such.mcap", "cannot read 'no-such.mcap'"),
    ] {
        let o = aeromanip(&["inspect", file], &dir);
        assert_eq!(o.status.code(), Some(2), "{file}");
        assert!(stderr(&o).contains(needle), "{file}: {}", stderr(&o));
    }
}

/// `inspect` of a scenario says what a run of it does, as the run then does it: its
/// choices, length and rates, its events and the warnings known before it; a scenario
/// whose run would be refused prints what it can, then fails with the run's error.
#[test]
fn inspect_of_a_scenario_tells_what_its_run_does() {
    let dir = scratch("inspect-plan");
    let o = aeromanip(&["inspect", "rotor-failure"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    let plan = [
        "run: coupled model (multibody UAV), allocator qp, arm none, compensation none\n",
        "  10 s in 10000 steps of 0.001 s; control at 500 Hz, log at 100 Hz (1001 samples)\n",
        "  event at     2.000 s  rotor 0 fails (rotor_failure.at_s)\n",
    ]
    .concat();
    assert!(text.ends_with(&plan), "{text}");
    let run = &inspected_json(&["pick-place"], &dir)["run"];
    assert_eq!(run["steps"], 30000);
    assert_eq!(run["log_samples"], 3001);
    assert_eq!(run["events"], serde_json::json!([]));
    // The run's log and summary say the same: its samples, its event.
    let o = aeromanip(
        &[
            "rotor-failure",
            "--json",
            "--out",
            "run.mcap",
            "--duration",
            "3",
        ],
        &dir,
    );
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let planned = &inspected_json(&["rotor-failure"], &dir)["run"];
    let mut event = planned["events"][0].clone();
    event["happened"] = true.into();
    assert_eq!(summary["events"][0], event);
    let log = inspected_json(&["run.mcap"], &dir);
    let samples = log["channels"][0]["messages"].as_u64().unwrap();
    assert_eq!(samples, 301, "{log}");
    // A failure after the end warns; a control rate the step cannot take is refused.
    let shipped = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/scenarios/rotor-failure.toml"
    );
    let file = std::fs::read_to_string(shipped)
        .unwrap()
        .replace("../vehicles/", "shipped:vehicles/");
    let late = file.replace("at_s = 2.0", "at_s = 20.0");
    assert_ne!(late, file);
    std::fs::write(dir.join("late.toml"), late).unwrap();
    let o = aeromanip(&["inspect", "late.toml"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    let warned = "  warning: rotor_failure.at_s = 20 s is not before the run's end (10 s, \
                  simulation.duration_s): no rotor fails\n";
    assert!(o.status.success() && text.ends_with(warned), "{text}");
    let rate = file.replace("control_rate_hz = 500.0", "control_rate_hz = 300.0");
    assert_ne!(rate, file);
    std::fs::write(dir.join("rate.toml"), rate).unwrap();
    let o = aeromanip(&["inspect", "rate.toml"], &dir);
    let e = refused(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("8 rotors"));
    let why = "a run of it is refused: scenario 'rate.toml': simulation.control_rate_hz = 300";
    assert!(e.contains(why), "{e}");
    let o = aeromanip(&["inspect", "--json", "rate.toml"], &dir);
    let value: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let error = value["run"]["error"].as_str().unwrap();
    assert!(
        error.contains("simulation.control_rate_hz = 300"),
        "{error}"
    );
    assert_eq!(o.status.code(), Some(2));
}

/// `inspect /dev/stdin` (or `<(cat file)`): a pipe is read once, and what it holds is
/// told by its contents, as it has no extension.
#[test]
fn inspect_reads_a_pipe_once_and_tells_its_kind_by_its_contents() {
    let dir = scratch("inspect-pipe");
    let o = aeromanip(
        &["pick-place", "--duration", "0.1", "--out", "run.mcap"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let asset = |p: &str| {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/");
        std::fs::read(format!("{root}{p}")).unwrap()
    };
    for (bytes, needle) in [
        (asset("urdf/arm_3dof.urdf"), "every <inertial>: 1.3150 kg"),
        (asset("vehicles/s1000.toml"), "8 rotors"),
        (
            std::fs::read(dir.join("run.mcap")).unwrap(),
            "MCAP log /dev/stdin",
        ),
    ] {
        let o = aeromanip_fed(&["inspect", "/dev/stdin"], &dir, &bytes);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(text.contains(needle), "{needle}: {text}");
        // The vehicle's airframe path is relative to its file, which a pipe has not: it
        // is reported, and the check fails after it.
        if needle == "8 rotors" {
            let e = refused(&o);
            let why = "(body_urdf) cannot be loaded: cannot read '/dev/../urdf/s1000_body.urdf'";
            assert!(e.contains(why), "{e}");
            // A copy of the shipped vehicle is pointed to its shipped airframe.
            let shipped = "; 'shipped:urdf/s1000_body.urdf' names the shipped one";
            assert!(e.trim_end().ends_with(shipped), "{e}");
        } else {
            assert!(o.status.success(), "{needle}: {}", stderr(&o));
        }
    }
}

/// `inspect run.mcap`: the run's metadata and each channel's messages; a log cut short is
/// read as far as it goes, and says so.
#[test]
fn inspect_summarises_a_log_and_a_log_cut_short() {
    let dir = scratch("inspect-mcap");
    let o = aeromanip(
        &["hover", "--duration", "0.5", "--out", "run.mcap", "--quiet"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = aeromanip(&["inspect", "run.mcap"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    // 0.5 s at the shipped 100 Hz log rate: samples 0 to 50, on 8 per-sample channels.
    for needle in [
        "scenario = hover",
        "model_kind = coupled",
        "from t = 0.000 s to 0.500 s",
        "/uav/state",
        "51 messages  aeromanip.UavState (json)",
        "/scene",
    ] {
        assert!(text.contains(needle), "{needle}: {text}");
    }
    assert!(!text.contains("cut short"), "{text}");
    let log = std::fs::read(dir.join("run.mcap")).unwrap();
    std::fs::write(dir.join("cut.mcap"), &log[..log.len() / 2]).unwrap();
    let o = aeromanip(&["inspect", "cut.mcap"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("no end of file") && text.contains("/uav/state"),
        "{text}"
    );
    // A chunk that claims 2⁶³ bytes: read up to it, no panic, no allocation of that size.
    let mut damaged = log[..log.len() / 2].to_vec();
    let mut at = 8;
    while damaged[at] != 0x06 {
        let length = u64::from_le_bytes(damaged[at + 1..at + 9].try_into().unwrap());
        at += 9 + length as usize;
    }
    // Chunk: opcode, record length, start time, end time, then the uncompressed size.
    damaged[at + 25..at + 33].copy_from_slice(&(1u64 << 63).to_le_bytes());
    std::fs::write(dir.join("damaged.mcap"), &damaged).unwrap();
    std::fs::write(dir.join("empty.mcap"), b"").unwrap();
    let o = aeromanip(&["inspect", "damaged.mcap"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success() && text.contains("the records stop"),
        "{text}{}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    let o = aeromanip(&["inspect", "empty.mcap"], &dir);
    let e = refused(&o);
    assert!(e.contains("is empty"), "{e}");
}

/// `--payload -1` used to stop at clap ("unexpected argument '-1' found") instead of the
/// range check that `--payload=-1` reached.
#[test]
fn negative_numbers_reach_the_range_check() {
    fails(
        &["pick-place", "--payload", "-1"],
        2,
        &["payload.mass_kg = -1", "≥ 0"],
    );
    fails(
        &["pick-place", "--duration", "-5"],
        2,
        &["simulation.duration_s = -5", "positive"],
    );
    fails(&["swing", "--step", "-1e-3"], 2, &["simulation.step_s"]);
    fails(
        &["hover", "--log-rate", "-10"],
        2,
        &["simulation.log_rate_hz"],
    );
}

/// Files in `dir`, sorted.
fn left_in(dir: &Path) -> Vec<String> {
    common::files_in(dir)
}

/// Two outputs on one file used to be written one over the other.
#[test]
fn two_outputs_on_one_file_are_refused_before_running() {
    let dir = scratch("same-output");
    let name = dir.file_name().unwrap().to_string_lossy();
    for plot in ["same.mcap", "./same.mcap", &format!("../{name}/same.mcap")] {
        let o = aeromanip(&["pick-place", "--out", "same.mcap", "--plot", plot], &dir);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{plot}: {err}");
        assert!(err.contains("same file") && err.contains(plot), "{err}");
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("same.mcap", dir.join("link.svg")).unwrap();
        let o = aeromanip(&["hover", "--out", "same.mcap", "--plot", "link.svg"], &dir);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("same file"), "{}", stderr(&o));
        std::fs::remove_file(dir.join("link.svg")).unwrap();
    }
    // `compare` writes one log per model: OUT-coupled.mcap is one of them.
    let o = aeromanip(
        &[
            "compare",
            "hover",
            "--out",
            "c.mcap",
            "--plot",
            "c-coupled.mcap",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("same file"), "{}", stderr(&o));
    assert!(left_in(&dir).is_empty(), "{:?}", left_in(&dir));
}

/// Output paths used to be checked only after the whole run: a typo in `--plot` failed
/// after the log was written, and a bad `--out` after a long simulation. A run that
/// diverges (exit 3) shows which comes first.
#[test]
fn output_folders_are_checked_before_running() {
    let dir = scratch("out-folders");
    let o = aeromanip(
        &[
            "pick-place",
            "--duration",
            "3",
            "--out",
            "ok.mcap",
            "--plot",
            "no/x.svg",
        ],
        &dir,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("no/x.svg") && err.contains("'no' does not exist"),
        "{err}"
    );
    assert!(left_in(&dir).is_empty(), "{:?}", left_in(&dir));

    let o = aeromanip(&[&DIVERGING[..], &["--out", "no/x.mcap"]].concat(), &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "ran before checking: {err}");
    assert!(err.contains("MCAP log 'no/x.mcap'"), "{err}");

    let o = aeromanip(
        &["compare", "hover", "--duration", "1", "--out", "no/c.mcap"],
        &dir,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("no/c-coupled.mcap"), "{}", stderr(&o));

    std::fs::create_dir(dir.join("folder")).unwrap();
    let o = aeromanip(&["hover", "--duration", "1", "--out", "folder"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("'folder'"), "{}", stderr(&o));
    assert_eq!(left_in(&dir), ["folder"]);
    // compare's --out is the stem of three logs: a folder used to put them beside it.
    for out in ["folder", "folder/", "new/", ".."] {
        let o = aeromanip(&["compare", "hover", "--duration", "1", "--out", out], &dir);
        assert_eq!(o.status.code(), Some(2), "{out}: {}", stderr(&o));
        assert!(stderr(&o).contains("is a folder"), "{out}: {}", stderr(&o));
        assert_eq!(left_in(&dir), ["folder"], "{out}");
    }
}

/// `--out fifo` used to replace the FIFO (and `/dev/null`, as root) by a regular file.
#[cfg(unix)]
#[test]
fn fifo_and_symlink_outputs_are_kept() {
    let dir = scratch("special-outputs");
    let run = |out: &str, plot: &str| {
        let args = [
            "hover",
            "--duration",
            "2",
            "--quiet",
            "--out",
            out,
            "--plot",
            plot,
        ];
        let o = aeromanip(&args, &dir);
        assert!(o.status.success(), "{out}: {}", stderr(&o));
    };
    run("direct.mcap", "direct.svg");
    let log_rx = common::fifo_reader(&dir.join("log.fifo"));
    let plot_rx = common::fifo_reader(&dir.join("plot.fifo"));
    // The log's reader is opened first by the CLI (it writes the log first).
    run("log.fifo", "plot.fifo");
    assert!(common::is_fifo(&dir.join("log.fifo")) && common::is_fifo(&dir.join("plot.fifo")));
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    assert!(common::received(&log_rx) == read("direct.mcap"));
    assert!(common::received(&plot_rx) == read("direct.svg"));

    std::os::unix::fs::symlink("direct.mcap", dir.join("link.mcap")).unwrap();
    std::fs::remove_file(dir.join("direct.mcap")).unwrap();
    run("link.mcap", "other.svg");
    assert!(std::fs::symlink_metadata(dir.join("link.mcap"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(read("direct.mcap").starts_with(b"\x89MCAP"));
}

/// A full device (a private one: never the real `/dev/full`) used to be replaced and the
/// run to exit 0; a summary lost to a full stdout also exited 0.
#[cfg(target_os = "linux")]
#[test]
fn full_device_outputs_and_stdout_fail_with_no_space() {
    let dir = scratch("full-device");
    let full = dir.join("full");
    if !common::full_device(&full) {
        return;
    }
    for args in [
        &["hover", "--duration", "1", "--out", "full"][..],
        &["hover", "--duration", "1", "--no-log", "--plot", "full"],
    ] {
        let o = aeromanip(args, &dir);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("'full'") && err.contains("No space left"),
            "{err}"
        );
        assert!(
            common::is_char_device(&full),
            "{args:?} replaced the device"
        );
    }
    for args in [
        &["hover", "--duration", "1", "--no-log", "--json"][..],
        &["inspect", "hover"],
        &[
            "hover",
            "--duration",
            "1",
            "--out",
            "j.mcap",
            "--plot",
            "j.svg",
        ],
    ] {
        let sink = std::fs::OpenOptions::new().write(true).open(&full).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_aeromanip"))
            .args(args)
            .current_dir(&dir)
            .stdout(sink)
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("standard output") && err.contains("No space left"),
            "{err}"
        );
        // The outputs written before it are complete, and named.
        if args.contains(&"j.mcap") {
            let written = "(written before it: the MCAP log 'j.mcap', the plot 'j.svg')";
            assert!(err.contains(written), "{err}");
        }
    }
}

/// A reader that stops early (`| head`) is not an error, and nothing panics.
#[test]
fn closed_stdout_pipe_is_quiet() {
    let dir = scratch("closed-pipe");
    let mut child = Command::new(env!("CARGO_BIN_EXE_aeromanip"))
        .args(["compare", "hover", "--duration", "2"])
        .current_dir(&dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
}

/// Whether process `pid` has a SIGINT handler (bit 2 of `SigCgt` in `/proc/PID/status`):
/// a signal sent before the CLI installs it would kill it the default way.
#[cfg(target_os = "linux")]
fn catches_sigint(pid: u32) -> bool {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let mask = status.lines().find_map(|l| l.strip_prefix("SigCgt:"));
    mask.and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
        .is_some_and(|m| m & (1 << (2 - 1)) != 0)
}

/// Ctrl-C used to kill the run silently (the shell showed 130, and nothing said whether a
/// log was written).
#[cfg(target_os = "linux")]
#[test]
fn ctrl_c_says_it_interrupted_and_writes_nothing() {
    let dir = scratch("ctrl-c");
    for args in [
        &[
            "pick-place",
            "--duration",
            "3600",
            "--out",
            "x.mcap",
            "--plot",
            "x.svg",
        ][..],
        &[
            // Short: the decoupled model's set-up does not look at Ctrl-C and lasts
            // with the run.
            "compare",
            "pick-place",
            "--duration",
            "200",
            "--out",
            "c.mcap",
        ],
    ] {
        let child = spawn(args, &dir);
        let start = std::time::Instant::now();
        while !catches_sigint(child.id()) && start.elapsed().as_secs() < 10 {
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        sigint(&child);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(ended_by(o.status, 2), "{args:?}: {:?} {err}", o.status);
        // The simulated time is in the message once a run has started; the signal can
        // land before (the handler is installed first thing).
        assert!(
            err.contains("interrupted") && err.contains("no output was written"),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(left_in(&dir).is_empty(), "{:?}", left_in(&dir));
    }
}

/// What Ctrl-C does to the outputs is a promise to scripts: `--help` states it.
#[test]
fn help_states_the_exit_codes_and_what_ctrl_c_writes() {
    let o = aeromanip(&["--help"], &std::env::temp_dir());
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    for needle in [
        "130 interrupted by Ctrl-C",
        "143 SIGTERM",
        "stays ignored",
        "temporary file is removed",
        "names those",
    ] {
        assert!(help.contains(needle), "{needle}: {help}");
    }
}

/// Starts the CLI in `dir` with stdout and stderr piped, and SIGINT, SIGTERM and SIGHUP
/// at their default actions: a test run in the background or under `nohup` has them
/// ignored, and the CLI keeps an ignored signal ignored.
#[cfg(unix)]
fn spawn(args: &[&str], dir: &Path) -> std::process::Child {
    spawn_with(args, dir, &[])
}

/// [`spawn`] with the signals `ignored` ignored, as `nohup` or a shell's background job
/// start a program.
#[cfg(unix)]
fn spawn_with(args: &[&str], dir: &Path, ignored: &'static [i32]) -> std::process::Child {
    use std::os::unix::process::CommandExt;
    extern "C" {
        fn signal(signum: std::ffi::c_int, handler: usize) -> usize;
    }
    let mut command = Command::new(env!("CARGO_BIN_EXE_aeromanip"));
    command
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    // SAFETY: `signal` is async-signal-safe, as the code between fork and exec must be;
    // 1, 2 and 15 are SIGHUP, SIGINT and SIGTERM, 0 the default action.
    unsafe {
        command.pre_exec(move || {
            for signum in [1, 2, 15] {
                // 1 is SIG_IGN.
                signal(signum, usize::from(ignored.contains(&signum)));
            }
            Ok(())
        });
    }
    command.spawn().unwrap()
}

/// Waits, up to a minute, until `ready`; false if it never was.
#[cfg(unix)]
fn wait_until(ready: impl Fn() -> bool) -> bool {
    let start = std::time::Instant::now();
    while !ready() {
        if start.elapsed().as_secs() > 60 {
            return false;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    true
}

/// Sends signal `signum` to process `pid` (by `kill(2)`: no `kill` program needed).
#[cfg(unix)]
fn send(pid: u32, signum: i32) {
    extern "C" {
        fn kill(pid: i32, sig: std::ffi::c_int) -> std::ffi::c_int;
    }
    let pid = i32::try_from(pid).expect("a process id");
    // SAFETY: sends a signal to a child this test started.
    assert_eq!(unsafe { kill(pid, signum) }, 0, "kill({pid}, {signum})");
}

#[cfg(unix)]
fn sigint(child: &std::process::Child) {
    send(child.id(), 2);
}

/// Whether the CLI ended by signal `signum` (its default action, after its clean-up), as
/// a shell reports with status 128 + `signum`.
#[cfg(unix)]
fn ended_by(status: std::process::ExitStatus, signum: i32) -> bool {
    use std::os::unix::process::ExitStatusExt;
    status.signal() == Some(signum)
}

/// A Ctrl-C once the run was over used to be ignored while the log was written (exit 0),
/// and a second one killed the process and left `.x.mcap.tmp-PID` behind.
#[cfg(target_os = "linux")]
#[test]
fn ctrl_c_while_writing_leaves_no_temporary_file_and_the_old_log() {
    let dir = scratch("ctrl-c-writing");
    let child = writing_a_long_log(&dir, &["--plot", "x.svg"]);
    sigint(&child);
    std::thread::sleep(std::time::Duration::from_millis(20));
    sigint(&child);
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(ended_by(o.status, 2), "{:?} {err}", o.status);
    assert!(
        err.contains("while writing") && err.contains("no output was written"),
        "{err}"
    );
    assert_the_old_log_alone(&dir);
}

/// The CLI in `dir`, over a file `x.mcap` holding "old", once it writes a 100 s log at
/// 1 kHz to it (about a second of writing; the run before it takes much less), with the
/// `extra` options.
#[cfg(target_os = "linux")]
fn writing_a_long_log(dir: &Path, extra: &[&str]) -> std::process::Child {
    std::fs::write(dir.join("x.mcap"), "old").unwrap();
    let mut args = vec![
        "hover",
        "--duration",
        "100",
        "--log-rate",
        "1000",
        "--out",
        "x.mcap",
    ];
    args.extend_from_slice(extra);
    let child = spawn(&args, dir);
    // Not the empty file that probes the folder before the run: one being written.
    let writing = || {
        (left_in(dir).iter())
            .filter(|f| f.starts_with(".x.mcap.tmp-"))
            .any(|f| std::fs::metadata(dir.join(f)).is_ok_and(|m| m.len() > 0))
    };
    assert!(wait_until(writing), "no temporary file: {:?}", left_in(dir));
    child
}

/// `dir` holds `x.mcap` as [`writing_a_long_log`] found it, and nothing else.
#[cfg(target_os = "linux")]
fn assert_the_old_log_alone(dir: &Path) {
    assert_eq!(left_in(dir), ["x.mcap"]);
    assert_eq!(std::fs::read_to_string(dir.join("x.mcap")).unwrap(), "old");
}

/// The signal masks `(caught, ignored)` of process `pid` (`SigCgt`, `SigIgn` in
/// `/proc/PID/status`; bit n − 1 is signal n).
#[cfg(target_os = "linux")]
fn signal_masks(pid: u32) -> (u64, u64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let mask = |key: &str| {
        let line = status.lines().find_map(|l| l.strip_prefix(key));
        line.and_then(|m| u64::from_str_radix(m.trim(), 16).ok())
            .unwrap_or(0)
    };
    (mask("SigCgt:"), mask("SigIgn:"))
}

/// A batch scheduler's SIGTERM at a job's time limit (or a closed terminal's SIGHUP) used
/// to kill the CLI the default way: a log being written left `.x.mcap.tmp-PID` behind, and
/// nothing said what was written. Now it stops as Ctrl-C does, with the shell's status
/// for the signal.
#[cfg(target_os = "linux")]
#[test]
fn sigterm_and_sighup_while_writing_leave_no_temporary_file_and_the_old_log() {
    for (signum, what) in [(15, "terminated (SIGTERM)"), (1, "hung up (SIGHUP)")] {
        let dir = scratch(&format!("signal{signum}"));
        let child = writing_a_long_log(&dir, &[]);
        send(child.id(), signum);
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(ended_by(o.status, signum), "{signum}: {:?} {err}", o.status);
        assert!(
            err.contains(&format!("{what} while writing")) && err.contains("no output was written"),
            "{err}"
        );
        assert_the_old_log_alone(&dir);
    }
}

/// A signal ignored by whoever started the CLI stays ignored: `nohup aeromanip …` must
/// survive the hang-up it was started to survive.
#[cfg(target_os = "linux")]
#[test]
fn a_signal_ignored_at_start_stays_ignored() {
    let dir = scratch("nohup");
    let args = ["pick-place", "--duration", "3600", "--no-log", "--quiet"];
    // SIGHUP ignored, as `nohup` starts it.
    let child = spawn_with(&args, &dir, &[1]);
    let pid = child.id();
    let (hup, term, int) = (1u64 << 0, 1u64 << 14, 1u64 << 1);
    assert!(wait_until(|| signal_masks(pid).0 & int != 0), "no handler");
    let (caught, ignored) = signal_masks(pid);
    send(pid, 1);
    std::thread::sleep(std::time::Duration::from_millis(100));
    send(pid, 15);
    let o = child.wait_with_output().unwrap();
    assert!(
        ignored & hup != 0 && caught & hup == 0,
        "SIGHUP no longer ignored"
    );
    assert!(caught & term != 0, "SIGTERM not caught");
    // The hang-up did nothing; the SIGTERM stopped the run.
    let err = stderr(&o);
    assert!(ended_by(o.status, 15), "{:?} {err}", o.status);
    assert!(err.contains("terminated (SIGTERM) at simulated t"), "{err}");
}

/// After Ctrl-C the outputs not yet started are not written, and the message names those
/// that were. The plot goes to a FIFO whose reader comes only after the Ctrl-C, so the
/// CLI is either blocked opening it or has not started it.
#[cfg(target_os = "linux")]
#[test]
fn ctrl_c_between_outputs_says_which_were_written() {
    let dir = scratch("ctrl-c-between");
    let fifo = dir.join("p.fifo");
    let made = Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|s| s.success()));
    let args = [
        "hover",
        "--duration",
        "2",
        "--out",
        "x.mcap",
        "--plot",
        "p.fifo",
    ];
    let child = spawn(&args, &dir);
    assert!(wait_until(|| dir.join("x.mcap").exists()), "no log");
    sigint(&child);
    // Never joined: it stays blocked if the CLI did not open the FIFO.
    std::thread::spawn(move || std::fs::read(fifo));
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(ended_by(o.status, 2), "{:?} {err}", o.status);
    assert!(
        err.contains("written: the MCAP log 'x.mcap'")
            && err.contains("not written (an existing file is left as it was): the plot 'p.fifo'"),
        "{err}"
    );
    assert!(o.stdout.is_empty(), "no summary after Ctrl-C");
    assert!(std::fs::read(dir.join("x.mcap"))
        .unwrap()
        .starts_with(b"\x89MCAP"));
    assert_eq!(left_in(&dir), ["p.fifo", "x.mcap"]);
}

/// Ctrl-C while the log waited for a FIFO's reader that never came did nothing: the
/// blocking open was restarted after the handler, for as long as the reader stayed away.
#[cfg(target_os = "linux")]
#[test]
fn ctrl_c_ends_a_wait_for_a_fifo_reader() {
    let dir = scratch("ctrl-c-fifo");
    let made = Command::new("mkfifo").arg(dir.join("x.mcap")).status();
    assert!(made.is_ok_and(|s| s.success()));
    let child = spawn(&["hover", "--duration", "1", "--out", "x.mcap"], &dir);
    // The run takes milliseconds; then the CLI waits for a reader.
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(
        catches_sigint(child.id()),
        "the CLI ended or never caught SIGINT"
    );
    let start = std::time::Instant::now();
    sigint(&child);
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(ended_by(o.status, 2), "{:?} {err}", o.status);
    assert!(start.elapsed().as_secs() < 5, "{:?}", start.elapsed());
    assert!(
        err.contains("interrupted") && err.contains("while writing"),
        "{err}"
    );
    assert!(common::is_fifo(&dir.join("x.mcap")));
}

/// A folder the CLI may not write to used to fail only after the whole run, when the log
/// was written: hours lost. A temporary file is tried there first. (A read-only folder
/// for an ordinary user; for root, who writes anywhere else, sysfs.)
#[cfg(target_os = "linux")]
#[test]
fn an_unwritable_folder_fails_before_the_run() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("read-only");
    let locked = dir.join("locked");
    std::fs::create_dir(&locked).unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
    let root = std::fs::write(locked.join("probe"), b"").is_ok();
    let out = match root {
        true => "/sys/aeromanip-test.mcap".to_string(),
        false => "locked/x.mcap".to_string(),
    };
    let start = std::time::Instant::now();
    let o = aeromanip(&["pick-place", "--duration", "3000", "--out", &out], &dir);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("cannot write MCAP log") && err.contains("cannot create temporary file"),
        "{err}"
    );
    // 3000 simulated seconds take seconds; refusing takes milliseconds.
    assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
    assert!(
        left_in(&locked).iter().all(|f| f == "probe"),
        "{:?}",
        left_in(&locked)
    );
}

/// A refused named option is named as typed (`--payload 0.5`, not "override
/// 'payload.mass_kg'"), and a `--set` without a field name says what it lacks.
#[test]
fn refused_options_are_named_as_typed() {
    let dir = scratch("named-options");
    let o = aeromanip(&["swing", "--payload", "0.5"], &dir);
    let e = refused(&o);
    assert!(
        e.starts_with("error: --payload 0.5: scenario 'swing-1dof' has no [payload] table"),
        "{e}"
    );
    // The `--set` it suggests runs as given (the 1-DOF arm's frame is `tip`, not the
    // default `gripper_tip`, which the hint used to leave to the default).
    let err = stderr(&o);
    let (_, suggested) = err.split_once("--set '").unwrap();
    let suggested = suggested
        .trim_end()
        .trim_end_matches('\'')
        .replace("= T", "= 3.0");
    assert!(suggested.contains("frame = \"tip\""), "{suggested}");
    let o = aeromanip(
        &["swing", "--no-log", "--duration", "4", "--set", &suggested],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("payload (0.5 kg) grasped"));
    // A scenario without an arm says that is what it lacks.
    let o = aeromanip(&["hover", "--payload", "0.5"], &dir);
    assert!(
        stderr(&o)
            .starts_with("error: --payload 0.5: scenario 'hover' has no arm to carry a payload"),
        "{}",
        stderr(&o)
    );
    // ... unless one is given: then the [payload] table is what it lacks.
    let arm = ["--set", "arm=shipped:urdf/arm_3dof.urdf"];
    let o = aeromanip(&[&["hover", "--payload", "0.5"][..], &arm].concat(), &dir);
    assert!(
        stderr(&o).contains("has no [payload] table")
            && stderr(&o).contains("{mass_kg = 0.5, attach_at_s = T}"),
        "{}",
        stderr(&o)
    );
    let o = aeromanip(&["swing", "--set", "=3"], &dir);
    assert!(
        stderr(&o).contains("--set '=3': expected KEY=VALUE"),
        "{}",
        stderr(&o)
    );
    std::fs::write(dir.join("notes.mcap"), "not a log\n").unwrap();
    let o = aeromanip(&["inspect", "notes.mcap"], &dir);
    assert!(
        stderr(&o).contains("'notes.mcap' is not an MCAP log: it does not start with MCAP's magic"),
        "{}",
        stderr(&o)
    );
}

/// `--out -` streams the log to standard output (into another program) and the summary
/// to standard error; `--out /dev/stdout` on a pipe used to fail ("cannot create
/// temporary file '/proc/PID/fd/.pipe:[…]'"), and `-` made a file of that name.
#[cfg(target_os = "linux")]
#[test]
fn a_log_streams_to_standard_output() {
    let dir = scratch("stdout-log");
    let o = aeromanip(&["hover", "--duration", "1", "--out", "-"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stdout.starts_with(b"\x89MCAP0\r\n") && o.stdout.ends_with(b"\x89MCAP0\r\n"));
    assert!(
        stderr(&o).contains("final lateral displacement"),
        "{}",
        stderr(&o)
    );
    let quiet = aeromanip(
        &[
            "hover",
            "--duration",
            "1",
            "--quiet",
            "--out",
            "/dev/stdout",
        ],
        &dir,
    );
    assert!(quiet.status.success(), "{}", stderr(&quiet));
    assert_eq!(quiet.stdout, o.stdout, "the same log, bit for bit");
    assert!(left_in(&dir).is_empty(), "{:?}", left_in(&dir));
    // Through the descriptor itself: a shell's `>>` appends, and what came before stays.
    let appended = dir.join("appended.out");
    std::fs::write(&appended, b"before\n").unwrap();
    let to_file = Command::new(env!("CARGO_BIN_EXE_aeromanip"))
        .args(["hover", "--duration", "1", "--quiet", "--out", "-"])
        .current_dir(&dir)
        .stdout(
            std::fs::OpenOptions::new()
                .append(true)
                .open(&appended)
                .unwrap(),
        )
        .status()
        .unwrap();
    assert!(to_file.success());
    let written = std::fs::read(&appended).unwrap();
    assert!(written.starts_with(b"before\n\x89MCAP0") && written.len() == 7 + o.stdout.len());
    std::fs::remove_file(&appended).unwrap();
    // A diverged run's flight has no "beside" standard output: nothing lands in /dev.
    let o = aeromanip(&[&DIVERGING[..], &["--out", "-"]].concat(), &dir);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("the log is a stream"), "{}", stderr(&o));
    let both = aeromanip(&["hover", "--out", "-", "--json"], &dir);
    assert!(stderr(&both).contains("--out - and --json both write to standard output"));
    let compare = aeromanip(&["compare", "hover", "--out", "-"], &dir);
    assert!(stderr(&compare).contains("--out - cannot be standard output"));
}

/// `aeromanip swing` runs `swing-1dof`; `run swing`, `compare swing` and `inspect swing`
/// used to refuse the name.
#[test]
fn the_short_name_swing_works_wherever_a_scenario_goes() {
    let dir = scratch("swing-alias");
    for args in [
        &["run", "swing", "--duration", "0.1", "--no-log"][..],
        &["compare", "swing", "--duration", "0.1"],
        &["inspect", "swing"],
    ] {
        let o = aeromanip(args, &dir);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(
            String::from_utf8_lossy(&o.stdout).contains("swing-1dof"),
            "{args:?}"
        );
    }
}

#[test]
fn named_options_win_over_set_of_the_same_field() {
    let dir = scratch("precedence");
    for args in [
        &[
            "hover",
            "--duration",
            "0.5",
            "--set",
            "simulation.duration_s=0.2",
            "--json",
            "--no-log",
        ][..],
        &[
            "hover",
            "--set",
            "simulation.duration_s=0.2",
            "--duration",
            "0.5",
            "--json",
            "--no-log",
        ],
    ] {
        let o = aeromanip(args, &dir);
        assert!(o.status.success(), "{}", stderr(&o));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains("\"duration_s\": 0.5"), "{out}");
        // ... and says so, where the values differ.
        assert!(
            stderr(&o).contains(
                "note: --duration 0.5 overrules --set 'simulation.duration_s=0.2' (a named \
                 option wins over a --set of its field)"
            ),
            "{}",
            stderr(&o)
        );
    }
    // The same value either way (1 and 1.0, two names of one choice too): no note.
    for (named, set) in [
        (["--duration", "1"], "simulation.duration_s=1"),
        (["--model", "coupled"], "simulation.model=\"coupled\""),
        (["--compensation", "both"], "simulation.compensation=both"),
    ] {
        let o = aeromanip(
            &[&["hover", "--no-log"][..], &named, &["--set", set]].concat(),
            &dir,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(!stderr(&o).contains("overrules"), "{}", stderr(&o));
    }
    let set = ["--set", "simulation.model=decoupled"];
    let o = aeromanip(
        &[&["hover", "--no-log", "--model", "coupled"][..], &set].concat(),
        &dir,
    );
    assert!(
        stderr(&o).contains("note: --model coupled overrules --set 'simulation.model=decoupled'"),
        "{}",
        stderr(&o)
    );
}

/// `-` is standard input: `run -` and `compare -` run the scenario TOML (its relative
/// paths from the working directory) or the log piped in, `inspect -` tells its kind as
/// for a file.
#[test]
fn a_dash_reads_the_scenario_from_standard_input() {
    let dir = scratch("stdin-dash");
    let o = aeromanip(
        &[
            "run",
            "hover",
            "--duration",
            "0.1",
            "--out",
            "h.mcap",
            "--json",
        ],
        &dir,
    );
    let from_name: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let toml = std::fs::read_to_string(format!(
        "{}/../../assets/scenarios/hover.toml",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace("../vehicles/s1000.toml", "shipped:vehicles/s1000.toml");
    let args = [
        "run",
        "-",
        "--duration",
        "0.1",
        "--out",
        "piped.mcap",
        "--json",
    ];
    let o = aeromanip_fed(&args, &dir, toml.as_bytes());
    assert!(o.status.success(), "{}", stderr(&o));
    let piped: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(piped["final_velocity_m_s"], from_name["final_velocity_m_s"]);
    assert_eq!(piped["steps"], 100);
    let o = aeromanip_fed(
        &["compare", "-", "--duration", "0.1", "--quiet"],
        &dir,
        toml.as_bytes(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = aeromanip_fed(&["inspect", "-"], &dir, toml.as_bytes());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.starts_with("scenario hover (<stdin>)") && text.contains("8 rotors"),
        "{text}"
    );
    // A log piped in runs its scenario again, as `run LOG.mcap` does.
    let log = std::fs::read(dir.join("piped.mcap")).unwrap();
    let again = ["run", "-", "--out", "again.mcap", "--quiet"];
    let o = aeromanip_fed(&again, &dir, &log);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read(dir.join("again.mcap")).unwrap() == log,
        "the logs differ"
    );
    // Not over the log it reads, piped in from that file.
    let file = std::fs::File::open(dir.join("piped.mcap")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_aeromanip"))
        .args(["run", "-", "--out", "piped.mcap", "--quiet"])
        .current_dir(&dir)
        .stdin(file)
        .output()
        .unwrap();
    assert!(refused(&o).contains("is the one this run reads its scenario from"));
    assert!(
        std::fs::read(dir.join("piped.mcap")).unwrap() == log,
        "overwritten"
    );
    let o = aeromanip_fed(&["run", "-", "--no-log"], &dir, b"name = 3");
    let e = refused(&o);
    assert!(
        e.starts_with("error: scenario '<stdin>': TOML parse error"),
        "{e}"
    );
}

/// What `inspect --json ARGS` prints, run in `dir`, which must succeed.
fn inspected_json(args: &[&str], dir: &Path) -> serde_json::Value {
    let o = aeromanip(&[&["inspect", "--json"], args].concat(), dir);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// `inspect --json` gives each kind's facts in SI units, as the model and files hold them:
/// the shipped arm's 1.315 kg and its joints' limits in radians; a continuous joint's
/// limits null; a vehicle's rotors; a log's summary as the run printed it. A vehicle
/// whose airframe does not load prints its JSON, then fails.
#[test]
fn inspect_json_gives_each_kind_in_si_units() {
    let dir = scratch("inspect-json");
    let json_of = |args: &[&str]| inspected_json(args, &dir);
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");
    let arm = json_of(&[&format!("{assets}/urdf/arm_3dof.urdf")]);
    assert_eq!(
        (arm["kind"].as_str(), arm["base"].as_str()),
        (Some("urdf"), Some("fixed"))
    );
    assert_eq!(arm["root_link"], "arm_mount");
    assert!((arm["inertial_mass_kg"].as_f64().unwrap() - 1.315).abs() < 1e-12);
    let joint = &arm["model"]["joints"][0];
    assert_eq!(
        (joint["type"].as_str(), arm["model"]["nv"].as_u64()),
        (Some("revolute"), Some(3))
    );
    let limit = |key: &str| joint[key].as_f64();
    assert_eq!(
        limit("lower_limit_rad"),
        Some(-100f64.to_radians()),
        "{joint}"
    );
    assert_eq!(limit("effort_limit_n_m"), Some(6.0), "{joint}");
    let scenario = json_of(&["pick-place"]);
    assert_eq!(scenario["kind"], "scenario");
    assert_eq!(scenario["model"]["nv"], 9);
    assert!((scenario["model"]["mass_kg"].as_f64().unwrap() - 10.315).abs() < 1e-12);
    assert_eq!(scenario["model"]["joints"][0]["type"], "free");
    assert_eq!(scenario["vehicle"]["rotor_count"], 8);
    let spin = |i: usize| {
        scenario["vehicle"]["rotors"][i]["spin"]
            .as_str()
            .unwrap()
            .to_string()
    };
    assert_ne!(spin(0), spin(1), "neighbouring rotors spin opposite ways");
    let urdf = std::fs::read_to_string(format!("{assets}/urdf/arm_1dof.urdf")).unwrap();
    let spinning = urdf.replacen("type=\"revolute\"", "type=\"continuous\"", 1);
    assert_ne!(spinning, urdf);
    std::fs::write(dir.join("spin.urdf"), spinning).unwrap();
    let joint = json_of(&["spin.urdf"])["model"]["joints"][0].clone();
    assert_eq!(joint["type"], "continuous");
    assert!(
        joint["lower_limit_rad"].is_null() && joint["upper_limit_rad"].is_null(),
        "{joint}"
    );
    let o = aeromanip(
        &["hover", "--duration", "0.3", "--out", "h.mcap", "--json"],
        &dir,
    );
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let log = json_of(&["h.mcap"]);
    assert_eq!(log["kind"], "log");
    assert_eq!(
        log["summary"]["final_velocity_m_s"],
        printed["final_velocity_m_s"]
    );
    assert_eq!(log["summary"]["steps"], 300);
    // 0.3 s exactly (3e8 ns × 1e-9 would be 0.30000000000000004).
    assert_eq!(
        (log["start_s"].as_f64(), log["end_s"].as_f64()),
        (Some(0.0), Some(0.3))
    );
    assert_eq!(log["channels"].as_array().unwrap().len(), 9);
    assert!(log["cut_short"].is_null());
    let toml = log["metadata"]["aeromanip.scenario"]["toml"]
        .as_str()
        .unwrap();
    assert!(toml.contains("name = \"hover\""), "{toml}");
    let vehicle = std::fs::read_to_string(format!("{assets}/vehicles/s1000.toml")).unwrap();
    let line = vehicle
        .lines()
        .find(|l| l.starts_with("body_urdf"))
        .unwrap();
    let broken = vehicle.replace(line, "body_urdf = \"nowhere.urdf\"");
    std::fs::write(dir.join("v.toml"), broken).unwrap();
    let o = aeromanip(&["inspect", "--json", "v.toml"], &dir);
    let e = refused(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (v["kind"].as_str(), v["rotor_count"].as_u64()),
        (Some("vehicle"), Some(8))
    );
    let why = v["airframe"]["error"].as_str().unwrap();
    assert!(
        why.contains("nowhere.urdf") && e.contains(why),
        "{why}\n{e}"
    );
}

/// Prismatic joints used to show their limits in degrees.
#[test]
fn inspect_shows_prismatic_limits_in_metres() {
    let dir = scratch("prismatic");
    let inertial = |m: f64| {
        format!(
            r#"<inertial><mass value="{m}"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#
        )
    };
    let urdf = format!(
        r#"<?xml version="1.0"?>
<robot name="slider">
  <link name="base">{}</link>
  <link name="carriage">{}</link>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="carriage"/><axis xyz="0 0 1"/>
    <limit lower="-0.25" upper="0.4" effort="30" velocity="0.5"/>
  </joint>
</robot>
"#,
        inertial(1.0),
        inertial(0.5)
    );
    std::fs::write(dir.join("slider.urdf"), &urdf).unwrap();
    let o = aeromanip(&["inspect", "slider.urdf"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("slide "))
        .unwrap_or_default();
    assert!(
        line.contains("limits [-0.250, 0.400] m, effort 30 N, speed 0.5 m/s")
            && !line.contains('°'),
        "{text}"
    );
    // A continuous joint is called that, and its infinite limits are none (they read
    // "revolute …, limits [-inf°, inf°], effort inf N·m").
    let spinner = urdf
        .replace(r#"type="prismatic""#, r#"type="continuous""#)
        .replace(
            r#"lower="-0.25" upper="0.4" effort="30""#,
            r#"effort="1e400""#,
        );
    std::fs::write(dir.join("spinner.urdf"), spinner).unwrap();
    let o = aeromanip(&["inspect", "spinner.urdf"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    let want = "continuous about [0.000, 0.000, 1.000], no position limits, effort unlimited, speed 0.5 rad/s";
    assert!(text.contains(want) && !text.contains("inf"), "{text}");
}

/// `--set arm=PATH` on a shipped scenario reads PATH from the working directory, as the
/// docs say, even where PATH from the shipped scenarios' folder names a shipped asset:
/// `../urdf/arm_1dof.urdf` used to load the shipped 1 kg arm instead of the user's 2 kg
/// one, silently. The same for `vehicle`.
#[test]
fn an_override_path_is_read_from_the_working_directory() {
    let dir = scratch("override-path");
    let shipped_arm = format!(
        "{}/../../assets/urdf/arm_1dof.urdf",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(shipped_arm).unwrap();
    let heavier = text.replace(r#"<mass value="1.0"/>"#, r#"<mass value="2.0"/>"#);
    assert_ne!(heavier, text);
    std::fs::create_dir_all(dir.join("urdf")).unwrap();
    std::fs::create_dir_all(dir.join("work")).unwrap();
    std::fs::write(dir.join("urdf/arm_1dof.urdf"), heavier).unwrap();
    let work = dir.join("work");
    let lateral = |args: &[&str]| {
        let o = aeromanip(args, &work);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["final_lateral_m"].as_f64().unwrap()
    };
    let run = ["swing", "--no-log", "--json", "--duration", "8", "--set"];
    let with_arm = |arm: &str| {
        let mut args = run.to_vec();
        args.push(arm);
        lateral(&args)
    };
    let relative = with_arm("arm=../urdf/arm_1dof.urdf");
    let absolute = format!("arm={}", dir.join("urdf/arm_1dof.urdf").display());
    assert_eq!(relative, with_arm(&absolute));
    // The heavier arm moves the UAV further than the shipped one.
    let shipped = with_arm("arm=shipped:urdf/arm_1dof.urdf");
    assert!(
        relative > 1.5 * shipped && shipped > 0.0,
        "{relative} {shipped}"
    );
    // A vehicle path likewise: from the working directory, where there is none.
    let o = aeromanip(
        &[
            "hover",
            "--no-log",
            "--set",
            "vehicle=../vehicles/s1000.toml",
        ],
        &work,
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let missing = work.join("../vehicles/s1000.toml");
    assert!(
        stderr(&o).contains(&format!("cannot read '{}'", missing.display())),
        "{}",
        stderr(&o)
    );
}

/// `inspect` takes the shipped assets by their `shipped:` names (the binary carries them;
/// a pip or cargo-install user has no assets folder), a vehicle file whose airframe is a
/// shipped URDF shows its mass (it said "cannot be loaded"), and a name that is no asset
/// lists those there are.
#[test]
fn inspect_takes_shipped_assets() {
    let dir = scratch("inspect-shipped");
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let out = |args: &[&str]| {
        let o = aeromanip(args, &dir);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).to_string()
    };
    let shipped = out(&["inspect", "shipped:urdf/arm_3dof.urdf"]);
    let on_disk = out(&["inspect", &format!("{assets}/urdf/arm_3dof.urdf")]);
    let body = |text: &str| text.lines().skip(1).collect::<Vec<_>>().join("\n");
    assert_eq!(body(&shipped), body(&on_disk));
    let airframe = "airframe shipped:urdf/s1000_body.urdf: mass 9.0000 kg";
    assert!(out(&["inspect", "shipped:vehicles/s1000.toml"]).contains(airframe));
    let vehicle = std::fs::read_to_string(format!("{assets}/vehicles/s1000.toml")).unwrap();
    let mine = vehicle.replace("../urdf/s1000_body.urdf", "shipped:urdf/s1000_body.urdf");
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    std::fs::write(dir.join("sub/mine.toml"), mine).unwrap();
    assert!(out(&["inspect", "sub/mine.toml"]).contains(airframe));
    // A shipped scenario by its `shipped:` name, as to_toml writes shipped files.
    let run = [
        "run",
        "shipped:scenarios/hover.toml",
        "--duration",
        "0.2",
        "--no-log",
    ];
    assert!(out(&run).starts_with("hover — coupled model"));
    let o = aeromanip(&["inspect", "shipped:urdf/nope.urdf"], &dir);
    let e = refused(&o);
    assert!(
        e.contains("no shipped asset 'urdf/nope.urdf' (shipped: shipped:urdf/"),
        "{e}"
    );
}

/// `compare` where one model diverges (the decoupled one drifts past 0.118 m, the others
/// stop at 0.111 m): every finished model's log and the diverged one's flight
/// (`-decoupled.diverged.mcap`) are written, and `--json` gives each model's summary, the
/// diverged one's so far with its `diverged` entry. It used to write nothing, print
/// nothing and name only the first model that failed.
#[test]
fn compare_with_a_diverged_model_writes_what_ran() {
    let dir = scratch("compare-diverged");
    let o = aeromanip(
        &[
            "compare",
            "pick-place",
            "--set",
            "limits.max_excursion_m=0.118",
            "--out",
            "c.mcap",
            "--plot",
            "c.svg",
            "--json",
        ],
        &dir,
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("the decoupled model diverged at t = ")
            && !err.contains("the coupled model diverged")
            && err.contains("'c-decoupled.diverged.mcap'")
            && err.contains("(no comparison)"),
        "{err}"
    );
    for file in [
        "c-coupled.mcap",
        "c-corrected.mcap",
        "c-decoupled.diverged.mcap",
    ] {
        assert!(dir.join(file).is_file(), "{file}");
    }
    assert!(!dir.join("c-decoupled.mcap").exists() && !dir.join("c.svg").exists());
    // The plot of the three flights so far, beside the one asked for (it was dropped).
    let plot = std::fs::read_to_string(dir.join("c.diverged.svg")).unwrap();
    assert!(
        plot.contains("(diverged)")
            && ["coupled", "decoupled", "corrected"]
                .iter()
                .all(|m| plot.contains(m)),
        "{}",
        &plot[..300.min(plot.len())]
    );
    assert!(err.contains("'c.diverged.svg'"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let models = v["models"].as_object().unwrap();
    assert_eq!(models.len(), 3);
    for (name, summary) in models {
        let diverged = &summary["diverged"];
        match name.as_str() {
            "decoupled" => {
                let t = diverged["time_s"].as_f64().unwrap();
                assert!(0.0 < t && t < 30.0, "{t}");
                assert_eq!(summary["duration_s"].as_f64(), Some(t));
            }
            _ => {
                assert!(diverged.is_null(), "{name}: {diverged}");
                assert_eq!(summary["steps"].as_u64(), Some(30_000), "{name}");
            }
        }
    }
}

/// A text file that is not TOML (a duplicated key in a vehicle file) is called that, with
/// the parser's line, not a "scenario"; a rotor speed past any rotor's is refused by its
/// field (it gave a NaN rank message).
#[test]
fn inspect_names_bad_toml_and_absurd_rotor_speeds() {
    let dir = scratch("inspect-bad-toml");
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let vehicle = std::fs::read_to_string(format!("{assets}/vehicles/s1000.toml")).unwrap();
    let vehicle = vehicle.replace("../urdf/s1000_body.urdf", "shipped:urdf/s1000_body.urdf");
    std::fs::write(dir.join("dup.toml"), format!("name = \"again\"\n{vehicle}")).unwrap();
    let o = aeromanip(&["inspect", "dup.toml"], &dir);
    let err = refused(&o);
    assert!(
        err.starts_with("error: 'dup.toml' is not a URDF and not valid TOML")
            && err.contains("duplicate key")
            && !err.contains("scenario '"),
        "{err}"
    );
    let fast = vehicle.replace("speed_max_rad_s = 650.0", "speed_max_rad_s = 1e200");
    assert_ne!(fast, vehicle);
    std::fs::write(dir.join("fast.toml"), fast).unwrap();
    let o = aeromanip(&["inspect", "fast.toml"], &dir);
    let e = refused(&o);
    assert!(
        e.contains("rotor_defaults.speed_max_rad_s = 1e200: at most 1e6 rad/s"),
        "{e}"
    );
}

/// A log keeps copies of the user's files its run read, and `run LOG.mcap` reads them
/// there: the same log after the file was edited (with a note that says so) or removed
/// (as on another machine). `inspect` names each copy without printing it.
#[test]
fn a_log_runs_again_from_its_copies_of_the_users_files() {
    let dir = scratch("rerun-copies");
    let shipped_arm = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/urdf/arm_3dof.urdf"
    );
    let arm = std::fs::read_to_string(shipped_arm).unwrap();
    std::fs::write(dir.join("my_arm.urdf"), &arm).unwrap();
    let first = [
        "pick-place",
        "--duration",
        "0.3",
        "--set",
        "arm=my_arm.urdf",
    ];
    let o = aeromanip(
        &[&first[..], &["--out", "first.mcap", "--quiet"]].concat(),
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    let heavier = arm.replacen("<mass value=\"0.25\"/>", "<mass value=\"0.75\"/>", 1);
    assert_ne!(heavier, arm);
    std::fs::write(dir.join("my_arm.urdf"), &heavier).unwrap();
    // The edited file makes another run; the log's copy makes the logged one.
    let o = aeromanip(
        &[&first[..], &["--out", "edited.mcap", "--quiet"]].concat(),
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        read("edited.mcap") != read("first.mcap"),
        "the edit changed nothing"
    );
    let o = aeromanip(
        &["run", "first.mcap", "--out", "again.mcap", "--quiet"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let note = "my_arm.urdf' has changed since the log was written: the run reads the log's \
                copy of it";
    assert!(
        stderr(&o).starts_with("note: '") && stderr(&o).contains(note),
        "{}",
        stderr(&o)
    );
    assert!(read("first.mcap") == read("again.mcap"), "the logs differ");
    // An arm the rerun's own override names is read where it names it: the edited run.
    let named = [
        "run",
        "first.mcap",
        "--set",
        "arm=my_arm.urdf",
        "--out",
        "named.mcap",
    ];
    let o = aeromanip(&[&named[..], &["--quiet"]].concat(), &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "", "no copy was read");
    assert!(
        read("named.mcap") == read("edited.mcap"),
        "not the edited run"
    );
    std::fs::remove_file(dir.join("my_arm.urdf")).unwrap();
    let o = aeromanip(
        &["run", "first.mcap", "--out", "moved.mcap", "--quiet"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "", "a file not there is no news");
    assert!(read("first.mcap") == read("moved.mcap"), "the logs differ");
    let o = aeromanip(&["inspect", "first.mcap"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    let lines = arm.lines().count();
    let copy = format!("my_arm.urdf = (a copy: {lines} lines, {} bytes)", arm.len());
    assert!(
        text.contains("    file:/") && text.contains(&copy),
        "{text}"
    );
    assert!(!text.contains("<mass"), "the copy is printed: {text}");
}

/// Files reached through symbolic links are found again from a log's copies with the
/// links gone (as on another machine): a vehicle file that is a link, whose airframe is
/// beside the file it links to, through a linked folder.
#[test]
fn a_log_runs_again_from_copies_of_files_reached_through_links() {
    let dir = scratch("rerun-links");
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets");
    for folder in ["store", "elsewhere", "proj"] {
        std::fs::create_dir_all(dir.join(folder)).unwrap();
    }
    let vehicle = std::fs::read_to_string(format!("{assets}/vehicles/s1000.toml")).unwrap();
    let line = vehicle
        .lines()
        .find(|l| l.starts_with("body_urdf"))
        .unwrap();
    let vehicle = vehicle.replace(line, "body_urdf = \"models/body.urdf\"");
    std::fs::write(dir.join("store/v.toml"), vehicle).unwrap();
    let body = format!("{assets}/urdf/s1000_body.urdf");
    std::fs::copy(body, dir.join("elsewhere/body.urdf")).unwrap();
    std::os::unix::fs::symlink("../elsewhere", dir.join("store/models")).unwrap();
    std::os::unix::fs::symlink("../store/v.toml", dir.join("proj/v.toml")).unwrap();
    let proj = dir.join("proj");
    let args = [
        "hover",
        "--duration",
        "0.2",
        "--set",
        "vehicle=v.toml",
        "--out",
        "first.mcap",
    ];
    let o = aeromanip(&[&args[..], &["--quiet"]].concat(), &proj);
    assert!(o.status.success(), "{}", stderr(&o));
    for gone in ["store", "elsewhere"] {
        std::fs::remove_dir_all(dir.join(gone)).unwrap();
    }
    std::fs::remove_file(proj.join("v.toml")).unwrap();
    let o = aeromanip(
        &["run", "first.mcap", "--out", "again.mcap", "--quiet"],
        &proj,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let read = |name: &str| std::fs::read(proj.join(name)).unwrap();
    assert!(read("first.mcap") == read("again.mcap"), "the logs differ");
}

/// `run LOG.mcap` runs again the scenario a log recorded, overrides included: the same
/// log, byte for byte; `inspect` prints the scenario and says so. A file named `.mcap`
/// that is no log is refused by name.
#[test]
fn run_takes_the_scenario_a_log_recorded() {
    let dir = scratch("rerun-log");
    let first = [
        "pick-place",
        "--duration",
        "0.3",
        "--payload",
        "0.2",
        "--set",
        "controller.roll.kp=150",
        "--out",
        "first.mcap",
        "--quiet",
    ];
    assert!(aeromanip(&first, &dir).status.success());
    let o = aeromanip(
        &["run", "first.mcap", "--out", "again.mcap", "--quiet"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap();
    assert!(read("first.mcap") == read("again.mcap"), "the logs differ");
    let o = aeromanip(&["inspect", "first.mcap"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("  aeromanip.scenario:\n    toml = (")
            && text.contains("      kp = 150.0")
            && text.contains("(`aeromanip run first.mcap` runs it again)"),
        "{text}"
    );
    // A further override goes on top of the recorded ones.
    let o = aeromanip(
        &[
            "run",
            "first.mcap",
            "--duration",
            "0.1",
            "--no-log",
            "--json",
        ],
        &dir,
    );
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(summary["duration_s"], 0.1);
    // Not over the log it reads: the default name of its log is that log's name.
    let o = aeromanip(&["pick-place", "--duration", "0.2", "--quiet"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = read("pick-place-coupled.mcap");
    let o = aeromanip(&["run", "pick-place-coupled.mcap", "--quiet"], &dir);
    let why = "the log 'pick-place-coupled.mcap' is the one this run reads its scenario from";
    let e = refused(&o);
    assert!(e.contains(why), "{e}");
    assert!(
        read("pick-place-coupled.mcap") == before,
        "the log was overwritten"
    );
    // Each of compare's logs runs its own model again.
    let o = aeromanip(
        &[
            "compare",
            "pick-place",
            "--duration",
            "0.3",
            "--out",
            "cmp.mcap",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for model in ["coupled", "decoupled", "corrected"] {
        let (log, again) = (format!("cmp-{model}.mcap"), format!("again-{model}.mcap"));
        let o = aeromanip(&["run", &log, "--out", &again, "--quiet"], &dir);
        assert!(o.status.success(), "{model}: {}", stderr(&o));
        assert!(read(&log) == read(&again), "{model}: the logs differ");
    }
    // A log cut short still holds its scenario (written before the messages), as
    // inspect shows it.
    let whole = read("first.mcap");
    std::fs::write(dir.join("cut.mcap"), &whole[..whole.len() / 2]).unwrap();
    let o = aeromanip(
        &["run", "cut.mcap", "--out", "from-cut.mcap", "--quiet"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        read("from-cut.mcap") == whole,
        "the run from a cut log differs"
    );
    std::fs::write(dir.join("not-a-log.mcap"), "text").unwrap();
    let o = aeromanip(&["run", "not-a-log.mcap", "--no-log"], &dir);
    let e = refused(&o);
    assert!(
        e.contains("'not-a-log.mcap' is not a readable MCAP log"),
        "{e}"
    );
}

/// `inspect` of an arm's URDF lists the frames a payload can take once it is mounted:
/// those of the scenario that mounts it, as its assembled model has them.
#[test]
fn inspect_of_an_arm_lists_the_payload_frames_of_the_mounted_arm() {
    let dir = scratch("payload-frames");
    let json_of = |args: &[&str]| inspected_json(args, &dir);
    for (urdf, scenario) in [("arm_3dof", "pick-place"), ("arm_1dof", "swing-1dof")] {
        let arm = json_of(&[&format!("shipped:urdf/{urdf}.urdf")]);
        let mounted = json_of(&[scenario]);
        assert_eq!(arm["payload_frames"], mounted["model"]["frames"], "{urdf}");
        let text = aeromanip(&["inspect", &format!("shipped:urdf/{urdf}.urdf")], &dir);
        let names: Vec<&str> = (arm["payload_frames"].as_array().unwrap().iter())
            .map(|f| f.as_str().unwrap())
            .collect();
        let line = format!(
            "payload frames once mounted as a scenario's arm (payload.frame): {}",
            names.join(", ")
        );
        assert!(
            String::from_utf8_lossy(&text.stdout).contains(&line),
            "{line}"
        );
    }
}

/// A scenario file's `[[disturbance]]`s: the summary lists them as events, the log has
/// the wrench at every sample on `/uav/external_wrench` (world axes), and the log runs
/// again (`run LOG.mcap`) to the same bytes.
#[test]
fn a_scenario_files_disturbances_are_events_and_logged() {
    let dir = scratch("disturbance");
    let file = r#"
name = "gust"
vehicle = "shipped:vehicles/s1000.toml"

[simulation]
duration_s = 1.0
step_s = 0.001
control_rate_hz = 500.0
log_rate_hz = 100.0
compensation = "position_hold"

[initial]
position_m = [0.0, 0.0, 10.0]

[[disturbance]]
force_n = [5.0, 0.0, 0.0]
from_s = 0.2
until_s = 0.5

[[disturbance]]
force_n = [0.0, -1.0, 0.0]
torque_n_m = [0.0, 0.0, 0.25]
from_s = 0.4
"#;
    std::fs::write(dir.join("gust.toml"), file).unwrap();
    let o = aeromanip(&["run", "gust.toml", "--out", "gust.mcap"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for line in [
        "0.200 s  disturbance 0 starts: force (5, 0, 0) N, world axes\n",
        "0.400 s  disturbance 1 starts: force (0, -1, 0) N, torque (0, 0, 0.25) N·m, world axes\n",
        "0.500 s  disturbance 0 ends\n",
    ] {
        assert!(text.contains(line), "missing '{line}' in\n{text}");
    }
    let bytes = std::fs::read(dir.join("gust.mcap")).unwrap();
    let mut wrenches = Vec::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/uav/external_wrench" {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            let xyz = |key: &str| ["x", "y", "z"].map(|c| v[key][c].as_f64().unwrap());
            assert_eq!(v["frame_id"], "world");
            wrenches.push((m.log_time, xyz("force_n"), xyz("torque_n_m")));
        }
    }
    assert_eq!(wrenches.len(), 101);
    let at = |ms: u64| wrenches.iter().find(|w| w.0 == ms * 1_000_000).unwrap();
    assert_eq!(at(190).1, [0.0; 3]);
    assert_eq!(at(200).1, [5.0, 0.0, 0.0]);
    assert_eq!((at(450).1, at(450).2), ([5.0, -1.0, 0.0], [0.0, 0.0, 0.25]));
    assert_eq!(at(500).1, [0.0, -1.0, 0.0]);
    let o = aeromanip(&["run", "gust.mcap", "--out", "again.mcap"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read(dir.join("again.mcap")).unwrap(), bytes);
}
