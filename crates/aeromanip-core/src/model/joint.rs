//! Joints: their kinds, their motion subspaces, and where their coordinates live in q, v.
#![allow(non_snake_case)]

use crate::spatial::{Force, Motion, Transform};
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Kind of a joint, with its axis in the joint frame.
#[derive(Clone, Debug, PartialEq)]
pub enum JointKind {
    /// Six degrees of freedom; only between the world and a root body.
    /// `q = [p_WB, quat_WB (x, y, z, w)]`, `v = [ω_B, v_Bo_B]` (body frame, angular first).
    Free,
    /// Rotation about a unit axis (rad).
    Revolute { axis: Vector3<f64> },
    /// Translation along a unit axis (m).
    Prismatic { axis: Vector3<f64> },
}

/// Position, velocity and effort limits of a one-degree-of-freedom joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position limit (rad or m); `-inf` when unlimited.
    pub lower: f64,
    /// Upper position limit (rad or m); `inf` when unlimited.
    pub upper: f64,
    /// Maximum effort (N·m or N); `inf` when unlimited.
    pub effort: f64,
    /// Maximum speed (rad/s or m/s); `inf` when unlimited.
    pub velocity: f64,
}

impl JointLimits {
    /// No limits at all.
    pub fn unlimited() -> Self {
        Self { lower: f64::NEG_INFINITY, upper: f64::INFINITY, effort: f64::INFINITY, velocity: f64::INFINITY }
    }
}

/// A joint: what moves body `i` relative to its parent.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Name (the URDF joint name).
    pub name: String,
    /// Kind and axis.
    pub kind: JointKind,
    /// Pose of the joint frame in the parent body (or the world), `X_PJ`. The child body's
    /// frame coincides with the joint frame at zero joint coordinate.
    pub placement: Transform,
    /// First index of the joint's coordinates in `q`.
    pub q_index: usize,
    /// First index of the joint's coordinates in `v`.
    pub v_index: usize,
    /// Limits (unlimited for free joints).
    pub limits: JointLimits,
}

impl Joint {
    /// Number of configuration coordinates.
    pub fn nq(&self) -> usize {
        match self.kind {
            JointKind::Free => 7,
            _ => 1,
        }
    }

    /// Number of velocity coordinates.
    pub fn nv(&self) -> usize {
        match self.kind {
            JointKind::Free => 6,
            _ => 1,
        }
    }

    /// Joint transform `X_JC(q)`: pose of the child frame in the joint frame.
    #[inline]
    pub fn motion_transform(&self, q: &[f64]) -> Transform {
        let qi = &q[self.q_index..];
        match &self.kind {
            JointKind::Free => Transform {
                rotation: quaternion_to_matrix(&qi[3..7]),
                translation: Vector3::new(qi[0], qi[1], qi[2]),
            },
            JointKind::Revolute { axis } => Transform::from_axis_angle(axis, qi[0]),
            JointKind::Prismatic { axis } => Transform::from_translation(axis * qi[0]),
        }
    }

    /// Joint velocity `S q̇` as a spatial motion in the child frame.
    #[inline]
    pub fn motion(&self, v: &[f64]) -> Motion {
        let vi = &v[self.v_index..];
        match &self.kind {
            JointKind::Free => Motion::from_slice(&vi[..6]),
            JointKind::Revolute { axis } => Motion::new(axis * vi[0], Vector3::zeros()),
            JointKind::Prismatic { axis } => Motion::new(Vector3::zeros(), axis * vi[0]),
        }
    }

    /// Projects a force onto the joint's motion subspace, `Sᵀ f`, into `out[v_index..]`.
    #[inline]
    pub fn project_force(&self, f: &Force, out: &mut [f64]) {
        let o = &mut out[self.v_index..];
        match &self.kind {
            JointKind::Free => f.write_to(o),
            JointKind::Revolute { axis } => o[0] = axis.dot(&f.torque),
            JointKind::Prismatic { axis } => o[0] = axis.dot(&f.force),
        }
    }

    /// The motion subspace column of a one-degree-of-freedom joint (`None` for free joints).
    #[inline]
    pub fn subspace(&self) -> Option<Motion> {
        match &self.kind {
            JointKind::Free => None,
            JointKind::Revolute { axis } => Some(Motion::new(*axis, Vector3::zeros())),
            JointKind::Prismatic { axis } => Some(Motion::new(Vector3::zeros(), *axis)),
        }
    }
}

/// Rotation matrix of a unit quaternion stored `(x, y, z, w)`.
#[inline]
pub fn quaternion_to_matrix(xyzw: &[f64]) -> Matrix3<f64> {
    let (x, y, z, w) = (xyzw[0], xyzw[1], xyzw[2], xyzw[3]);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz, wx, wy, wz) = (x * y, x * z, y * z, w * x, w * y, w * z);
    Matrix3::new(
        1.0 - 2.0 * (yy + zz),
        2.0 * (xy - wz),
        2.0 * (xz + wy),
        2.0 * (xy + wz),
        1.0 - 2.0 * (xx + zz),
        2.0 * (yz - wx),
        2.0 * (xz - wy),
        2.0 * (yz + wx),
        1.0 - 2.0 * (xx + yy),
    )
}

/// Quaternion `(x, y, z, w)` of a rotation matrix.
pub fn matrix_to_quaternion(R: &Matrix3<f64>) -> [f64; 4] {
    let q = UnitQuaternion::from_matrix(R);
    [q.i, q.j, q.k, q.w]
}

/// `q0 ⊗ exp(θ/2)`: rotates the unit quaternion `q0` (x, y, z, w) by the body-frame
/// rotation vector θ (rad), returning a unit quaternion.
#[inline]
pub fn quaternion_rotate_body(q0: &[f64], theta: &Vector3<f64>) -> [f64; 4] {
    let t = theta.norm();
    let half = 0.5 * t;
    // sin(t/2)/t by its series near zero, where the quotient loses precision.
    let s = if t < 1e-6 { 0.5 - t * t / 48.0 } else { half.sin() / t };
    let dq = Quaternion::new(half.cos(), theta.x * s, theta.y * s, theta.z * s);
    let q = Quaternion::new(q0[3], q0[0], q0[1], q0[2]) * dq;
    let n = q.norm();
    [q.i / n, q.j / n, q.k / n, q.w / n]
}
