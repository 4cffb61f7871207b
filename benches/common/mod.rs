//! Models and states shared by the benches: the DJI S1000 body (floating base) with the
//! planar 1-DOF or 3-DOF arm mounted 0.12 m below its CoM, built as in `tests/no_alloc.rs`.
#![allow(dead_code)]

use aeromanip_core::model::{BaseKind, Model, ModelBuilder, UrdfSource};
use aeromanip_core::spatial::Transform;
use nalgebra::Vector3;

/// Which arm the UAV carries.
#[derive(Clone, Copy, Debug)]
pub enum Arm {
    None,
    OneDof,
    ThreeDof,
}

/// The S1000 with `arm`.
pub fn s1000(arm: Arm) -> Model {
    let asset = |p: &str| format!("{}/assets/urdf/{p}", env!("CARGO_MANIFEST_DIR"));
    let body = UrdfSource::from_file(asset("s1000_body.urdf")).unwrap();
    let mut b = ModelBuilder::from_urdf(&body, BaseKind::Floating).unwrap();
    let arm_file = match arm {
        Arm::None => None,
        Arm::OneDof => Some("arm_1dof.urdf"),
        Arm::ThreeDof => Some("arm_3dof.urdf"),
    };
    if let Some(f) = arm_file {
        let arm = UrdfSource::from_file(asset(f)).unwrap();
        b.attach_urdf(
            &arm,
            0,
            Transform::from_translation(Vector3::new(0.0, 0.0, -0.12)),
        )
        .unwrap();
    }
    b.build().unwrap()
}

/// A generic moving state: tilted base, arm bent, every velocity non-zero.
pub fn moving_state(model: &Model) -> (Vec<f64>, Vec<f64>) {
    let mut q = model.neutral_configuration();
    q[..3].copy_from_slice(&[0.1, -0.2, 10.0]);
    // Unit quaternion (x, y, z, w) of a small tilt and yaw.
    let (x, y, z) = (0.03, -0.02, 0.1);
    let w = (1.0f64 - x * x - y * y - z * z).sqrt();
    q[3..7].copy_from_slice(&[x, y, z, w]);
    for (k, qk) in q.iter_mut().enumerate().skip(7) {
        *qk = [1.2, -1.9, 1.6][(k - 7) % 3];
    }
    let mut v = vec![0.0; model.nv()];
    v[..6].copy_from_slice(&[0.05, -0.08, 0.2, 0.3, -0.1, 0.05]);
    for (k, vk) in v.iter_mut().enumerate().skip(6) {
        *vk = [0.6, -0.9, 1.1][(k - 6) % 3];
    }
    (q, v)
}

/// Constant generalised forces of the free-dynamics problem: a rotor wrench that holds
/// the total weight plus a small torque in `tau[0..6]` (`[torque; force]`, body axes),
/// arm motor torques in `tau[6..]`.
pub fn hover_forces(model: &Model) -> Vec<f64> {
    let mut tau = vec![0.0; model.nv()];
    let weight = model.total_mass() * -model.gravity.z;
    tau[..6].copy_from_slice(&[0.02, -0.01, 0.005, 0.0, 0.0, weight]);
    for (k, t) in tau.iter_mut().enumerate().skip(6) {
        *t = [0.4, -0.2, 0.05][(k - 6) % 3];
    }
    tau
}
