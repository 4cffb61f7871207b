//! Shared fixtures of the CLI crate's integration tests: the S1000 + 3-DOF arm model, the
//! S1000 vehicle, and a synthetic, smoothly varying log.
#![allow(dead_code)]

use aeromanip_core::model::joint::matrix_to_quaternion;
use aeromanip_core::model::{BaseKind, Model, ModelBuilder, UrdfSource};
use aeromanip_core::sim::{AllocationCode, SimLog};
use aeromanip_core::spatial::Transform;
use aeromanip_core::vehicle::Vehicle;
use nalgebra::{Rotation3, Vector3};
use std::path::PathBuf;

pub fn asset(rel: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")).join(rel)
}

pub fn model() -> Model {
    let body = UrdfSource::from_file(asset("urdf/s1000_body.urdf")).unwrap();
    let mut b = ModelBuilder::from_urdf(&body, BaseKind::Floating).unwrap();
    let arm = UrdfSource::from_file(asset("urdf/arm_3dof.urdf")).unwrap();
    b.attach_urdf(
        &arm,
        0,
        Transform::from_translation(Vector3::new(0.0, 0.0, -0.12)),
    )
    .unwrap();
    b.build().unwrap()
}

pub fn vehicle() -> Vehicle {
    Vehicle::from_file(asset("vehicles/s1000.toml")).unwrap()
}

/// `n` samples every 10 steps of 1 ms, three joints, eight rotors; `phase` shifts the
/// signals so that different runs differ.
pub fn synthetic_log(n: usize, phase: f64) -> SimLog {
    let names = vec![
        "joint1".to_string(),
        "joint2".to_string(),
        "joint3".to_string(),
    ];
    let mut log = SimLog::with_capacity(names, 8, 1_000_000, n).expect("a small log");
    for k in 0..n {
        let step = 10 * k as u64;
        let t = step as f64 * 1e-3;
        let s = (t * 0.7 + phase).sin();
        log.step.push(step);
        log.time_s.push(t);
        log.position_m.push([
            0.01 * s,
            0.06 * (1.0 - (-t * 0.3).exp()) + 0.005 * s,
            1.5 - 0.02 * (t * 0.5).sin(),
        ]);
        log.velocity_m_s.push([
            0.007 * (t * 0.7).cos(),
            0.018 * (-t * 0.3).exp(),
            -0.01 * (t * 0.5).cos(),
        ]);
        let (roll, pitch, yaw) = (0.05 * (t * 1.1 + phase).sin(), 0.01 * s, 0.002 * t);
        log.attitude_rad.push([roll, pitch, yaw]);
        log.angular_velocity_rad_s
            .push([0.055 * (t * 1.1).cos(), 0.007 * (t * 0.7).cos(), 0.002]);
        let r = Rotation3::from_euler_angles(roll, pitch, yaw);
        log.quaternion_xyzw.push(matrix_to_quaternion(r.matrix()));
        let q = [1.2 * (t * 0.3).cos(), -1.5 + 0.8 * s, 1.0 + 0.5 * s];
        for (j, &qj) in q.iter().enumerate() {
            log.joint_position_rad.push(qj);
            log.joint_velocity_rad_s
                .push(0.3 * (t * 0.3 + j as f64).cos());
            log.joint_torque_n_m.push(0.5 * (t + j as f64).sin());
        }
        for i in 0..8 {
            let w = 391.5 + 20.0 * (t * 2.0 + i as f64).sin();
            log.rotor_speed_rad_s.push(w);
            log.rotor_thrust_n.push(7.2e-5 * w * w);
        }
        log.reaction_force_n.push([0.0, 0.3 * s, -12.9 + 0.1 * s]);
        log.reaction_torque_n_m.push([0.2 * s, 0.0, 0.0]);
        log.external_force_n.push([1.5 * s, 0.0, 0.0]);
        log.external_torque_n_m.push([0.0, 0.0, 0.05 * s]);
        log.drag_force_n.push([-0.3 * s, 0.0, 0.0]);
        log.control_u.push([101.2 + s, 0.2 * s, 0.01 * s, 0.0]);
        let saturated = if k % 17 == 5 { 2 } else { 0 };
        log.allocation_status.push(if saturated > 0 {
            AllocationCode::Saturated
        } else {
            AllocationCode::Solved
        });
        log.saturated_rotors.push(saturated);
    }
    log
}

/// A fresh, empty folder for one test under cargo's per-target temporary directory.
pub fn scratch_dir(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("aeromanip-cli-{test}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Names of the files in `dir`, sorted.
pub fn files_in(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Makes a FIFO at `path` with `mkfifo` and starts a thread that reads it to the end; the
/// bytes arrive on the receiver. A FIFO stands in for a device in these tests: they must
/// never write to the real `/dev/null` or `/dev/full` (a broken writer replaces them).
#[cfg(unix)]
pub fn fifo_reader(path: &std::path::Path) -> std::sync::mpsc::Receiver<Vec<u8>> {
    let made = std::process::Command::new("mkfifo").arg(path).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo {}", path.display());
    let (tx, rx) = std::sync::mpsc::channel();
    let path = path.to_owned();
    // Blocks in open until a writer comes; if none ever does, the thread is left behind
    // and the test fails on its own checks or on the receiver's timeout.
    std::thread::spawn(move || {
        let _ = tx.send(std::fs::read(&path).unwrap_or_default());
    });
    rx
}

/// What a FIFO reader got, or a failure after a minute.
pub fn received(rx: &std::sync::mpsc::Receiver<Vec<u8>>) -> Vec<u8> {
    rx.recv_timeout(std::time::Duration::from_secs(60))
        .expect("the FIFO's reader got the whole output")
}

/// Whether `path` is (still) a FIFO.
#[cfg(unix)]
pub fn is_fifo(path: &std::path::Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_fifo())
}

/// Whether `path` is (still) a character device.
#[cfg(unix)]
pub fn is_char_device(path: &std::path::Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_char_device())
}

/// A private "full" device (Linux: character 1:7, as `/dev/full`) at `path`, made with
/// `mknod`, so that no test writes to the real one. `false` where that is not allowed (not
/// root, a container without the capability, a `nodev` mount): the test then skips.
#[cfg(target_os = "linux")]
pub fn full_device(path: &std::path::Path) -> bool {
    use std::io::Write;
    let made = std::process::Command::new("mknod")
        .arg(path)
        .args(["c", "1", "7"])
        .stderr(std::process::Stdio::null())
        .status();
    let writes_full = || {
        let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
        f.write_all(b"x")
    };
    // 28 is Linux's ENOSPC, what the full device answers every write with.
    let ok = made.is_ok_and(|s| s.success())
        && is_char_device(path)
        && writes_full().is_err_and(|e| e.raw_os_error() == Some(28));
    if !ok {
        let _ = std::fs::remove_file(path);
        eprintln!("skipped: no usable full device at {}", path.display());
    }
    ok
}
