//! What the flight controller sees of the UAV: pose, velocity and rates.
#![allow(non_snake_case)]

use crate::model::joint::quaternion_to_matrix;
use nalgebra::{Matrix3, Vector3};

/// Kinematic state of the UAV body, in the units and frames of DESIGN.md §3.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct UavKinematics {
    /// Position of the UAV CoM in the world (m).
    pub position_m: Vector3<f64>,
    /// Velocity of the UAV CoM in world axes (m/s).
    pub velocity_m_s: Vector3<f64>,
    /// Roll, pitch, yaw: ZYX Euler angles of B in W (rad).
    pub attitude_rad: Vector3<f64>,
    /// Euler-angle rates (rad/s).
    pub attitude_rate_rad_s: Vector3<f64>,
    /// Body angular velocity ω_B (rad/s).
    pub angular_velocity_rad_s: Vector3<f64>,
    /// Orientation quaternion (x, y, z, w).
    pub quaternion_xyzw: [f64; 4],
}

impl UavKinematics {
    /// From a free joint's `q = [p_WB, quat]` and `v = [ω_B, v_B]`.
    pub fn from_free_joint(q: &[f64], v: &[f64]) -> Self {
        let R = quaternion_to_matrix(&q[3..7]);
        let w_B = Vector3::new(v[0], v[1], v[2]);
        let v_B = Vector3::new(v[3], v[4], v[5]);
        let attitude = euler_zyx(&R);
        Self {
            position_m: Vector3::new(q[0], q[1], q[2]),
            velocity_m_s: R * v_B,
            attitude_rad: attitude,
            attitude_rate_rad_s: euler_rates(&attitude, &w_B),
            angular_velocity_rad_s: w_B,
            quaternion_xyzw: [q[3], q[4], q[5], q[6]],
        }
    }
}

/// Roll, pitch, yaw (ZYX) of a rotation matrix; pitch in [−π/2, π/2].
pub fn euler_zyx(R: &Matrix3<f64>) -> Vector3<f64> {
    let pitch = (-R[(2, 0)]).clamp(-1.0, 1.0).asin();
    let roll = R[(2, 1)].atan2(R[(2, 2)]);
    let yaw = R[(1, 0)].atan2(R[(0, 0)]);
    Vector3::new(roll, pitch, yaw)
}

/// Roll and pitch (ZYX) of the unit quaternion `(x, y, z, w)`: [`euler_zyx`] of
/// `quaternion_to_matrix` bit for bit, from the matrix's last row alone (what the
/// divergence limits and the run's peaks need at every step).
pub fn roll_pitch_of_quaternion(xyzw: &[f64]) -> (f64, f64) {
    let (x, y, z, w) = (xyzw[0], xyzw[1], xyzw[2], xyzw[3]);
    let (xx, yy) = (x * x, y * y);
    let (xz, yz, wx, wy) = (x * z, y * z, w * x, w * y);
    let (r20, r21, r22) = (2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy));
    (r21.atan2(r22), (-r20).clamp(-1.0, 1.0).asin())
}

/// Euler-angle rates from body rates: `[φ̇, θ̇, ψ̇] = W(φ, θ) ω_B`.
pub fn euler_rates(rpy: &Vector3<f64>, w_B: &Vector3<f64>) -> Vector3<f64> {
    let (sr, cr) = rpy.x.sin_cos();
    let (tp, cp) = (rpy.y.tan(), rpy.y.cos().max(1e-9));
    Vector3::new(
        w_B.x + sr * tp * w_B.y + cr * tp * w_B.z,
        cr * w_B.y - sr * w_B.z,
        (sr * w_B.y + cr * w_B.z) / cp,
    )
}

/// Rotation matrix of ZYX Euler angles, `Rz(ψ) Ry(θ) Rx(φ)`.
pub fn rotation_from_euler_zyx(rpy: &Vector3<f64>) -> Matrix3<f64> {
    *nalgebra::Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z).matrix()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roll_and_pitch_of_a_quaternion_are_those_of_its_matrix_bit_for_bit() {
        let mut rng = crate::algorithms::test_models::Rng::new(3);
        for _ in 0..1000 {
            let axis = rng.unit3();
            let turn = nalgebra::UnitQuaternion::from_scaled_axis(axis * rng.uniform(-3.1, 3.1));
            let xyzw = [turn.i, turn.j, turn.k, turn.w];
            let rpy = euler_zyx(&crate::model::joint::quaternion_to_matrix(&xyzw));
            let (roll, pitch) = roll_pitch_of_quaternion(&xyzw);
            assert_eq!(
                (roll.to_bits(), pitch.to_bits()),
                (rpy.x.to_bits(), rpy.y.to_bits())
            );
        }
    }

    #[test]
    fn euler_angles_round_trip_and_rates_match_finite_differences() {
        let rpy = Vector3::new(0.3, -0.4, 1.2);
        let R = rotation_from_euler_zyx(&rpy);
        assert!((euler_zyx(&R) - rpy).norm() < 1e-14);
        let w = Vector3::new(0.2, -0.1, 0.4);
        let h = 1e-6;
        let R2 = R * crate::spatial::exp_so3(&(w * h));
        let fd = (euler_zyx(&R2) - rpy) / h;
        assert!((fd - euler_rates(&rpy, &w)).norm() < 1e-5);
    }
}
