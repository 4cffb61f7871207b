//! The `aeromanip` binary end to end: summaries, logs, exit codes, and that a failed run
//! leaves no file behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn aeromanip(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_aeromanip"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the binary runs")
}

fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("aeromanip-cli-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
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

/// Runs a failing command and checks the exit code, that stderr names `needle`, and
/// that the log asked for was not written.
fn fails(args: &[&str], code: i32, needles: &[&str]) {
    let dir = scratch(&format!("fail{}", args.len()));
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

#[test]
fn diverging_run_exits_3_and_leaves_no_log() {
    fails(
        &[
            "pick-place",
            "--set",
            "controller.roll.kp=5000",
            "--set",
            "simulation.control_rate_hz=10",
        ],
        3,
        &["diverged", "t = ", "roll"],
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
    assert!(
        text.contains("total mass 1.3150 kg") && text.contains("joint3") && text.contains("nv = "),
        "{text}"
    );
    let o = aeromanip(&["inspect", "pick-place"], &dir);
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("8 rotors"));
}
