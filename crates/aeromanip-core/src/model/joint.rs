//! Joints: their kinds, their motion subspaces, and where their coordinates live in q, v.
#![allow(non_snake_case)]

use crate::spatial::{
    coordinate_rotation, mul_coordinate_rotation, rotation_about, Force, Motion, RotationKind,
    Transform,
};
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
        Self {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            effort: f64::INFINITY,
            velocity: f64::INFINITY,
        }
    }
}

/// A joint: what moves body `i` relative to its parent.
///
/// Built by [`crate::model::ModelBuilder`]; its fields are public for reading. The
/// structure the algorithms branch on (a coordinate axis, an unrotated placement) is
/// classified once by [`Joint::new`], so a built model's joints are not to be changed
/// in place (a model is immutable, see [`crate::model::Model`]).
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
    /// [`Joint::subspace_index`], classified by [`Joint::new`].
    subspace_index: Option<usize>,
    /// The placement's rotation is exactly the identity.
    placement_unrotated: bool,
    /// The placement is exactly the identity transform.
    placement_identity: bool,
}

impl Joint {
    /// A joint of `kind` placed at `placement` in its parent, its coordinates starting at
    /// `q_index` in `q` and `v_index` in `v`.
    pub fn new(
        name: impl Into<String>,
        kind: JointKind,
        placement: Transform,
        q_index: usize,
        v_index: usize,
        limits: JointLimits,
    ) -> Self {
        let subspace_index = match &kind {
            JointKind::Free => None,
            JointKind::Revolute { axis } => coordinate_axis(axis),
            JointKind::Prismatic { axis } => coordinate_axis(axis).map(|k| k + 3),
        };
        let placement_unrotated = placement.rotation == Matrix3::identity();
        let placement_identity = placement_unrotated && placement.translation == Vector3::zeros();
        Self {
            name: name.into(),
            kind,
            placement,
            q_index,
            v_index,
            limits,
            subspace_index,
            placement_unrotated,
            placement_identity,
        }
    }

    /// True when the placement `X_PJ` does not rotate (its rotation is exactly the
    /// identity), so that `X_PC(q)` rotates by the joint's own motion only.
    #[inline]
    pub fn placement_is_unrotated(&self) -> bool {
        self.placement_unrotated
    }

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

    /// Pose of the child body in the parent, `X_PC(q) = X_PJ X_JC(q)`, without the
    /// general 3×3 product where the joint's structure allows: a revolute joint about a
    /// coordinate axis mixes two columns of the placement's rotation (12 products), a
    /// prismatic joint only offsets the translation. Equal to
    /// `placement.compose(&motion_transform(q))` to round-off.
    #[inline]
    pub fn parent_transform(&self, q: &[f64]) -> Transform {
        let qi = &q[self.q_index..];
        let X = &self.placement;
        match &self.kind {
            JointKind::Free => self.free_parent_transform(q),
            JointKind::Revolute { axis } => {
                let (s, c) = sin_cos(qi[0]);
                match self.subspace_index {
                    // R = R_k(q) itself: no columns to mix.
                    Some(k) if self.placement_unrotated => Transform {
                        rotation: coordinate_rotation(k, c, s),
                        translation: X.translation,
                    },
                    Some(k) => Transform {
                        rotation: mul_coordinate_rotation(&X.rotation, k, c, s),
                        translation: X.translation,
                    },
                    None => Transform {
                        rotation: X.rotation * rotation_about(axis, s, c),
                        translation: X.translation,
                    },
                }
            }
            JointKind::Prismatic { axis } => Transform {
                rotation: X.rotation,
                translation: X.translation + X.rotation * (axis * qi[0]),
            },
        }
    }

    /// How `X_PC = self.parent_transform(q)` rotates, read back from `X_PC`: a rotation
    /// about the coordinate axis of a revolute joint whose placement does not rotate (its
    /// cosine and sine are entries of `X_PC`), none for a prismatic joint so placed, else
    /// general. The algorithms pick the cheapest congruence by it.
    #[inline]
    pub fn rotation_kind(&self, X_PC: &Transform) -> RotationKind {
        if !self.placement_unrotated {
            return RotationKind::General;
        }
        match (&self.kind, self.subspace_index) {
            (JointKind::Prismatic { .. }, _) => RotationKind::Identity,
            // R = R_k(q): its (i1, i1) entry is cos q and its (i2, i1) entry sin q.
            (JointKind::Revolute { .. }, Some(k)) => {
                let (i1, i2) = ((k + 1) % 3, (k + 2) % 3);
                RotationKind::Axis {
                    k,
                    c: X_PC.rotation[(i1, i1)],
                    s: X_PC.rotation[(i2, i1)],
                }
            }
            _ => RotationKind::General,
        }
    }

    /// [`Joint::parent_transform`] of a free joint (`self.kind` is `Free`), without the
    /// dispatch on the kind: the floating-chain passes' base (issue 6), whose joint the
    /// model's classification makes free.
    #[inline(always)]
    pub(crate) fn free_parent_transform(&self, q: &[f64]) -> Transform {
        let qi = &q[self.q_index..self.q_index + 7];
        let X_J = Transform {
            rotation: quaternion_to_matrix(&qi[3..7]),
            translation: Vector3::new(qi[0], qi[1], qi[2]),
        };
        // A floating base's placement is the identity but for hand-built models.
        if self.placement_identity {
            X_J
        } else {
            self.placement.compose(&X_J)
        }
    }

    /// `Rᵀ x` for the rotation `R` of a free joint's [`Joint::free_parent_transform`] at
    /// `q`: `x` in the body's axes, given in its parent's. By the quaternion `(u, w)`
    /// itself, `x − w t + u × t` with `t = 2 u × x` (its conjugate's rotation), without
    /// the matrix: the mass-matrix form of the floating chain needs gravity alone in the
    /// base's axes.
    #[inline(always)]
    pub(crate) fn free_rotation_tr_mul(&self, q: &[f64], x: &Vector3<f64>) -> Vector3<f64> {
        let x = if self.placement_unrotated {
            *x
        } else {
            self.placement.rotation.tr_mul(x)
        };
        let qi = &q[self.q_index + 3..self.q_index + 7];
        let (u, w) = (Vector3::new(qi[0], qi[1], qi[2]), qi[3]);
        let t = 2.0 * u.cross(&x);
        x - w * t + u.cross(&t)
    }

    /// [`Joint::parent_transform`] with its [`Joint::rotation_kind`]; a revolute joint about
    /// a coordinate axis whose placement does not rotate builds both from one sine and
    /// cosine (same bits as the two calls).
    #[inline(always)]
    pub fn parent_transform_and_rotation(&self, q: &[f64]) -> (Transform, RotationKind) {
        if let (JointKind::Revolute { .. }, Some(k), true) =
            (&self.kind, self.subspace_index, self.placement_unrotated)
        {
            let (s, c) = sin_cos(q[self.q_index]);
            let X = Transform {
                rotation: coordinate_rotation(k, c, s),
                translation: self.placement.translation,
            };
            return (X, RotationKind::Axis { k, c, s });
        }
        let X = self.parent_transform(q);
        let kind = self.rotation_kind(&X);
        (X, kind)
    }

    /// Whether the placement's rotation is exactly the identity.
    #[inline]
    pub(crate) fn placement_unrotated(&self) -> bool {
        self.placement_unrotated
    }

    /// Index in a spatial 6-vector (angular first) of the joint's motion subspace when it
    /// is a coordinate unit vector — a revolute joint about the x, y or z axis of its frame
    /// (0, 1, 2) or a prismatic joint along one (3, 4, 5) — so that `IA S` is a column.
    #[inline]
    pub fn subspace_index(&self) -> Option<usize> {
        self.subspace_index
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

/// `(sin x, cos x)` to within an ulp or so of the correctly rounded values, about three
/// times cheaper than the C library's `sincos` for the angles of joints: Cody–Waite
/// reduction by π/32 (`n · PI32_1` exact for |n| < 2²⁰, so |x| < 1e5), the sine and cosine
/// of the multiple `a = (n mod 16) π/32` from a table, and short series in the rest
/// `r` (|r| ≤ π/64: Taylor to r⁷ and r⁸, truncated below half an ulp), combined as
/// `sin(a + r) = sin a + (sin a (cos r − 1) + cos a sin r)` (and the cosine alike), which
/// keeps the table's accuracy; then the quadrant `⌊n / 16⌋`. Its dependency chain is a
/// third shorter than the fdlibm kernels' after a reduction by π/2, which it replaced
/// (the links' `sin_cos` heads each link's chain in the ABA passes: `step/fd_rk4_arm3`
/// 2–3 % faster, nineteenth session). Falls back to `f64::sin_cos` for larger or
/// non-finite arguments.
#[inline]
#[allow(clippy::excessive_precision)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < 7.45e-9 {
        // Below 2⁻²⁷, sin x rounds to x (sign of zero kept) and cos x to 1.
        return (x, 1.0);
    }
    if x.abs() >= 1.0e5 || x.is_nan() {
        return x.sin_cos();
    }
    // π/32 = PI32_1 + PI32_1T: fdlibm's split of π/2 (33 significant bits in the first
    // part) over 16, exactly.
    const PI32_1: f64 = 1.570_796_326_734_125_614_17e+00 / 16.0;
    const PI32_1T: f64 = 6.077_100_506_506_192_249_32e-11 / 16.0;
    // Nearest integer by the 1.5·2⁵² trick: `f64::round` is a library call on x86-64
    // without SSE4.1, and Rust never reassociates floating-point sums.
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    let shifted = x * (32.0 / std::f64::consts::PI) + SHIFTER;
    let n = shifted - SHIFTER;
    let r = (x - n * PI32_1) - n * PI32_1T;
    // `shifted` is 1.5·2⁵² + n with an ulp of 1: its low bits are those of n (two's
    // complement), so they give the table's index and the quadrant without a conversion
    // to an integer.
    let bits = shifted.to_bits();
    let j = (bits & 15) as usize;
    let (sa, ca) = (SIN_PI_32THS[j], COS_PI_32THS[j]);
    let z = r * r;
    let z2 = z * z;
    // Estrin's scheme: the two halves of each series in parallel.
    let cos_r_minus_1 = z * ((-0.5 + z * (1.0 / 24.0)) + z2 * (-1.0 / 720.0 + z * (1.0 / 40320.0)));
    let sin_r = r + (r * z) * ((-1.0 / 6.0 + z * (1.0 / 120.0)) + z2 * (-1.0 / 5040.0));
    let s = sa + (sa * cos_r_minus_1 + ca * sin_r);
    let c = ca + (ca * cos_r_minus_1 - sa * sin_r);
    quadrant(bits >> 4, s, c)
}

/// A joint angle and its sine and cosine, from which [`AngleAnchor::sin_cos`] finds those
/// of angles near it by the angle-addition formula alone: RK4's later stages move a joint
/// by `c h q̇` from the first's angle, so an anchor set at the first stage
/// (`Data::anchor_angles_at_next_call`) gives theirs without a range reduction, a table
/// or a quadrant (issue 6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleAnchor {
    angle: f64,
    sin: f64,
    cos: f64,
}

impl AngleAnchor {
    /// No anchor: every angle takes [`sin_cos`] (a NaN angle is near none).
    pub const NONE: Self = Self {
        angle: f64::NAN,
        sin: f64::NAN,
        cos: f64::NAN,
    };

    /// Anchored at `angle`.
    #[inline(always)]
    pub fn at(angle: f64) -> Self {
        let (sin, cos) = sin_cos(angle);
        Self { angle, sin, cos }
    }

    /// The anchor's own `(sin, cos)`.
    #[inline(always)]
    pub fn sin_cos_of_anchor(&self) -> (f64, f64) {
        (self.sin, self.cos)
    }

    /// `(sin x, cos x)` of a lean call's angle: anchored at `x` first when `anchor_now`
    /// (RK4's first stage, `Data::anchor_angles_at_next_call`), else from the anchor
    /// ([`AngleAnchor::sin_cos`]). The floating chain's articulated passes and its
    /// mass-matrix form both take their angles' sines so.
    #[inline(always)]
    pub fn sin_cos_anchoring(&mut self, anchor_now: bool, x: f64) -> (f64, f64) {
        if anchor_now {
            *self = Self::at(x);
            self.sin_cos_of_anchor()
        } else {
            self.sin_cos(x)
        }
    }

    /// `(sin x, cos x)`: for `|x − angle| ≤ π/64` from the anchor's and the series of
    /// [`sin_cos`] in the difference `r` (exact when `|angle| ≥ π/32`, Sterbenz, and off by
    /// half an ulp of `r` at most nearer zero), combined as there; within an ulp of 1 of the
    /// library's, as [`sin_cos`] (tests). [`sin_cos`]
    /// otherwise, and for no anchor.
    #[inline(always)]
    pub fn sin_cos(&self, x: f64) -> (f64, f64) {
        let r = x - self.angle;
        // A NaN `r`: no anchor, or a NaN `x`.
        if r.abs() > std::f64::consts::PI / 64.0 || r.is_nan() {
            return sin_cos(x);
        }
        let (sa, ca) = (self.sin, self.cos);
        let z = r * r;
        let z2 = z * z;
        let cos_r_minus_1 =
            z * ((-0.5 + z * (1.0 / 24.0)) + z2 * (-1.0 / 720.0 + z * (1.0 / 40320.0)));
        let sin_r = r + (r * z) * ((-1.0 / 6.0 + z * (1.0 / 120.0)) + z2 * (-1.0 / 5040.0));
        let s = sa + (sa * cos_r_minus_1 + ca * sin_r);
        let c = ca + (ca * cos_r_minus_1 - sa * sin_r);
        (s, c)
    }
}

/// `cos(k π/32)` for k = 0..16: [`SIN_PI_32THS`] backwards, a table of its own (read at
/// `16 − k` with the sine's series to r⁹, that table measured no faster than the fdlibm
/// kernels; this form, 2–3 % faster).
const COS_PI_32THS: [f64; 16] = {
    let mut cos = [0.0; 16];
    let mut k = 0;
    while k < 16 {
        cos[k] = SIN_PI_32THS[16 - k];
        k += 1;
    }
    cos
};

/// `sin(k π/32)` for k = 0..=16, each correctly rounded (from 60-digit series).
#[allow(clippy::excessive_precision)]
const SIN_PI_32THS: [f64; 17] = [
    0.0,
    0.0980171403295606,
    0.19509032201612828,
    0.2902846772544624,
    0.3826834323650898,
    0.47139673682599764,
    0.5555702330196022,
    0.6343932841636455,
    std::f64::consts::FRAC_1_SQRT_2,
    0.773010453362737,
    0.8314696123025452,
    0.881921264348355,
    0.9238795325112867,
    0.9569403357322088,
    0.9807852804032304,
    0.9951847266721969,
    1.0,
];

/// `(sin x, cos x)` from those of `y`, `x = y + n π/2`, given the low bits of `n`: `(sr, cr)`, `(cr, −sr)`, `(−sr, −cr)` or `(−cr, sr)` for `n mod 4` = 0 to 3,
/// that is entries `n` and `n + 1` (mod 4) of `[sr, cr, −sr, −cr]`: two loads instead of a
/// four-way branch on the quadrant.
#[inline(always)]
fn quadrant(n_bits: u64, sr: f64, cr: f64) -> (f64, f64) {
    let turns = [sr, cr, -sr, -cr];
    let n = n_bits as usize;
    (turns[n & 3], turns[(n + 1) & 3])
}

/// `Some(k)` when `axis` is exactly the unit vector `e_k` (URDF axes such as `1 0 0`).
#[inline]
pub fn coordinate_axis(axis: &Vector3<f64>) -> Option<usize> {
    let (x, y, z) = (axis.x, axis.y, axis.z);
    if x == 1.0 && y == 0.0 && z == 0.0 {
        Some(0)
    } else if x == 0.0 && y == 1.0 && z == 0.0 {
        Some(1)
    } else if x == 0.0 && y == 0.0 && z == 1.0 {
        Some(2)
    } else {
        None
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
    let t2 = theta.norm_squared();
    // cos(t/2) and sin(t/2)/t. An RK4 stage turns by |ω| dt, well under 0.1 rad: there
    // the series to t⁸ is exact to double precision (the next terms are below 3e-20) and
    // costs no square root, sine or cosine.
    let (c, s) = if t2 < 1e-2 {
        let c = 1.0
            - t2 * (1.0 / 8.0
                - t2 * (1.0 / 384.0 - t2 * (1.0 / 46080.0 - t2 * (1.0 / 10321920.0))));
        let s = 0.5
            - t2 * (1.0 / 48.0
                - t2 * (1.0 / 3840.0 - t2 * (1.0 / 645120.0 - t2 * (1.0 / 185794560.0))));
        (c, s)
    } else {
        let t = t2.sqrt();
        let (sh, ch) = (0.5 * t).sin_cos();
        (ch, sh / t)
    };
    let dq = Quaternion::new(c, theta.x * s, theta.y * s, theta.z * s);
    let q = Quaternion::new(q0[3], q0[0], q0[1], q0[2]) * dq;
    // 1/√n by its series about 1, 1 − (n − 1)/2 (the next term, 3(n − 1)²/8, is below
    // 4e-17 for |n − 1| < 1e-8): a rotated unit quaternion is unit to rounding, and this
    // spares a square root and a division on the path to the next dynamics evaluation.
    let n = q.norm_squared();
    let inv = if (n - 1.0).abs() < 1e-8 {
        1.5 - 0.5 * n
    } else {
        1.0 / n.sqrt()
    };
    [q.i * inv, q.j * inv, q.k * inv, q.w * inv]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `free_rotation_tr_mul` is `Rᵀ x` of the transform's matrix, with a placement that
    /// rotates, one that does not, and a quaternion off unit length (the same polynomial).
    #[test]
    fn free_rotation_tr_mul_is_the_transposed_matrix_times_the_vector() {
        let turned = Transform {
            rotation: UnitQuaternion::from_euler_angles(0.4, -1.0, 2.0)
                .to_rotation_matrix()
                .into_inner(),
            translation: Vector3::new(0.1, 0.0, -0.2),
        };
        let shifted = Transform::from_translation(Vector3::new(0.0, 0.3, 0.0));
        let q = [1.0, 2.0, 3.0, 0.3, -0.6, 0.2, 0.8];
        let x = Vector3::new(0.2, -9.81, 3.0);
        for placement in [turned, shifted, Transform::identity()] {
            let joint = Joint::new(
                "free",
                JointKind::Free,
                placement,
                0,
                0,
                JointLimits::unlimited(),
            );
            let want = joint.free_parent_transform(&q).rotation.tr_mul(&x);
            let got = joint.free_rotation_tr_mul(&q, &x);
            assert!((got - want).amax() < 1e-14, "{got} vs {want}");
        }
    }

    #[test]
    fn quaternion_rotate_body_matches_the_exponential_on_both_sides_of_the_series() {
        let q0 = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        let xyzw = [q0.i, q0.j, q0.k, q0.w];
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        for angle in [0.0, 1e-9, 1e-4, 0.02, 0.0999, 0.1001, 0.7, 2.5] {
            let theta = axis * angle;
            let expected = q0 * UnitQuaternion::from_scaled_axis(theta);
            let got = quaternion_rotate_body(&xyzw, &theta);
            let err = (got[0] - expected.i)
                .abs()
                .max((got[1] - expected.j).abs())
                .max((got[2] - expected.k).abs())
                .max((got[3] - expected.w).abs());
            assert!(err < 4e-16, "angle {angle}: error {err:e}");
        }
    }

    #[test]
    fn quaternion_rotate_body_stays_unit_and_normalises_a_quaternion_off_unit() {
        let norm = |q: &[f64; 4]| q.iter().map(|x| x * x).sum::<f64>().sqrt();
        // A million RK4-sized turns: the norm stays within rounding of 1 (no drift).
        let mut q = [0.1, -0.2, 0.3, (1.0f64 - 0.14).sqrt()];
        let theta = Vector3::new(3e-4, -1e-4, 2e-4);
        let mut worst: f64 = 0.0;
        for _ in 0..1_000_000 {
            q = quaternion_rotate_body(&q, &theta);
            worst = worst.max((norm(&q) - 1.0).abs());
        }
        assert!(worst < 5e-16, "norm off 1 by {worst:e}");
        // Off unit by more than the series covers (1e-6, as `Model::check_state` allows),
        // or by less (1e-9): both come back unit to rounding.
        for off in [1e-6f64, 1e-9] {
            let s = (1.0 + off).sqrt();
            let q0 = [0.1 * s, -0.2 * s, 0.3 * s, (1.0f64 - 0.14).sqrt() * s];
            let q = quaternion_rotate_body(&q0, &theta);
            assert!((norm(&q) - 1.0).abs() < 5e-16, "off {off:e}: {}", norm(&q));
        }
    }

    #[test]
    fn sin_cos_is_within_two_ulps_of_the_library() {
        let mut worst: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = sin_cos(x);
            let (se, ce) = x.sin_cos();
            // Absolute error in units of the 2⁻⁵³ ulp of 1: what a rotation matrix needs.
            worst = worst.max((s - se).abs().max((c - ce).abs()) / f64::EPSILON);
            x += 0.000_731;
        }
        assert!(worst <= 1.0, "worst error {worst} ulp");
        for x in [0.0, -0.0, 1e-300, 1e6, -3e7, f64::NAN, f64::INFINITY] {
            let (s, c) = sin_cos(x);
            let (se, ce) = x.sin_cos();
            assert!(
                (s == se || (s.is_nan() && se.is_nan()))
                    && (c == ce || (c.is_nan() && ce.is_nan())),
                "{x}"
            );
        }
        let (s, _) = sin_cos(-0.0);
        assert!(s.is_sign_negative());
    }

    /// Relative to the result where it is small: tiny angles (where the table's first
    /// entry leaves the series alone) and angles near the table's multiples and the
    /// quadrants' edges; and the table against the library's sines.
    #[test]
    fn sin_cos_is_accurate_relative_to_small_results() {
        let ulps = |a: f64, b: f64| (a - b).abs() / (f64::EPSILON * b.abs().max(f64::MIN_POSITIVE));
        let mut worst: f64 = 0.0;
        for k in 0..2000 {
            let x = 1e-8 * 1.01f64.powi(k); // 1e-8 to 4e0
            for x in [x, -x] {
                let (s, c) = sin_cos(x);
                let (se, ce) = x.sin_cos();
                worst = worst.max(ulps(s, se));
                if x.abs() < 1.5 {
                    worst = worst.max(ulps(c, ce));
                }
            }
        }
        // Against the library's, itself within an ulp of the truth.
        assert!(worst <= 2.0, "worst {worst} ulp relative");
        for (k, &entry) in super::SIN_PI_32THS.iter().enumerate() {
            let expected = (k as f64 * std::f64::consts::PI / 32.0).sin();
            assert!(
                (entry - expected).abs() <= f64::EPSILON * expected,
                "entry {k}"
            );
        }
    }

    #[test]
    fn an_angle_anchor_gives_near_angles_within_an_ulp_of_the_library() {
        let bound = std::f64::consts::PI / 64.0;
        let mut worst: f64 = 0.0;
        // Anchors across several turns (and next to zero, where the difference is
        // rounded), each with angles up to the bound on either side.
        let mut angle = -20.0;
        while angle < 20.0 {
            let anchor = AngleAnchor::at(angle);
            assert_eq!(anchor.sin_cos_of_anchor(), sin_cos(angle));
            for k in -64..=64 {
                let x = angle + bound * (k as f64 / 64.0);
                let (s, c) = anchor.sin_cos(x);
                let (se, ce) = x.sin_cos();
                worst = worst.max((s - se).abs().max((c - ce).abs()) / f64::EPSILON);
            }
            angle += 0.013_7;
        }
        assert!(worst <= 1.0, "worst error {worst} ulp of 1");
        // At the anchor itself, its own values, bit for bit (RK4's first stage).
        let anchor = AngleAnchor::at(0.7);
        assert_eq!(anchor.sin_cos(0.7), sin_cos(0.7));
    }

    #[test]
    fn an_angle_anchor_leaves_far_angles_and_no_anchor_to_sin_cos() {
        let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
        let anchor = AngleAnchor::at(1.0);
        let far = 1.0 + std::f64::consts::PI / 64.0 * 1.001;
        for x in [far, 2.0 - far, -1.0, 40.0, f64::NAN, f64::INFINITY] {
            let (s, c) = anchor.sin_cos(x);
            let (se, ce) = sin_cos(x);
            assert!(
                (s.to_bits() == se.to_bits() || (s.is_nan() && se.is_nan()))
                    && (c.to_bits() == ce.to_bits() || (c.is_nan() && ce.is_nan())),
                "{x}"
            );
        }
        for x in [0.0, 0.3, -2.0, 1e-12] {
            assert_eq!(bits(AngleAnchor::NONE.sin_cos(x)), bits(sin_cos(x)), "{x}");
        }
    }

    #[test]
    fn quadrant_is_the_four_way_match_bit_for_bit() {
        let bits = |(s, c): (f64, f64)| (s.to_bits(), c.to_bits());
        for (sr, cr) in [(0.3, -0.8), (-0.0, 1.0), (0.0, -0.7)] {
            for n in -9i64..9 {
                let expected = match n & 3 {
                    0 => (sr, cr),
                    1 => (cr, -sr),
                    2 => (-sr, -cr),
                    _ => (-cr, sr),
                };
                // The low bits of 1.5·2⁵² + n, as `sin_cos` reads them.
                let shifted = 6_755_399_441_055_744.0 + n as f64;
                assert_eq!(
                    bits(quadrant(shifted.to_bits(), sr, cr)),
                    bits(expected),
                    "{n}"
                );
            }
        }
    }

    #[test]
    fn rotation_about_matches_nalgebra() {
        let axis = Vector3::new(-0.2, 0.9, 0.4).normalize();
        for angle in [0.0, 0.4, -2.0, 3.1] {
            let (s, c) = f64::sin_cos(angle);
            let expected =
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
            assert!((rotation_about(&axis, s, c) - expected.matrix()).amax() < 1e-15);
        }
    }
}
