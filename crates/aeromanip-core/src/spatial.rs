//! Spatial (6D) algebra: motion and force vectors, rigid transforms, spatial inertia.
//!
//! **Vector order: angular first**, as in Featherstone's *Rigid Body Dynamics Algorithms*.
//! A [`Motion`] is `[ω; v]` (angular velocity, then the linear velocity of the frame's
//! origin); a [`Force`] is `[n; f]` (moment about the frame's origin, then force). Every
//! spatial quantity in aeromanip, including the floating-base part of the generalised
//! velocity `v = [ω_B; v_Bo_B; q̇_arm]`, uses this order.
//!
//! A [`Transform`] `X_AB` is the pose of frame B in frame A (rotation `R_AB`, translation
//! `p_AoBo_A`), as in Drake's monogram notation. `X_AB.act_motion(m_B)` re-expresses a motion
//! given in B in A; `inv_act_*` goes the other way. Applying the 3×3 pieces is about twice as
//! fast as building the 6×6 matrices, which exist only for articulated-body inertias.
#![allow(non_snake_case)]

use nalgebra::{Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// Skew-symmetric matrix `[x]×` such that `[x]× y = x × y`.
#[inline]
pub fn skew(x: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

macro_rules! spatial_vector {
    ($name:ident, $ang:ident, $lin:ident, $doc:literal) => {
        #[doc = $doc]
        #[derive(Clone, Copy, Debug, PartialEq, Default)]
        pub struct $name {
            /// Angular part (first three components).
            pub $ang: Vector3<f64>,
            /// Linear part (last three components).
            pub $lin: Vector3<f64>,
        }

        impl $name {
            /// The zero vector.
            #[inline]
            pub fn zero() -> Self {
                Self {
                    $ang: Vector3::zeros(),
                    $lin: Vector3::zeros(),
                }
            }
            /// Builds from the angular and the linear part.
            #[inline]
            pub fn new($ang: Vector3<f64>, $lin: Vector3<f64>) -> Self {
                Self { $ang, $lin }
            }
            /// From a 6-vector, angular part first.
            #[inline]
            pub fn from_vector(x: &Vector6<f64>) -> Self {
                Self {
                    $ang: x.fixed_rows::<3>(0).into(),
                    $lin: x.fixed_rows::<3>(3).into(),
                }
            }
            /// From six slice entries, angular part first.
            #[inline]
            pub fn from_slice(x: &[f64]) -> Self {
                Self {
                    $ang: Vector3::new(x[0], x[1], x[2]),
                    $lin: Vector3::new(x[3], x[4], x[5]),
                }
            }
            /// As a 6-vector, angular part first.
            #[inline]
            pub fn to_vector(&self) -> Vector6<f64> {
                let (a, l) = (&self.$ang, &self.$lin);
                Vector6::new(a.x, a.y, a.z, l.x, l.y, l.z)
            }
            /// Writes the six components, angular first, into `out[..6]`.
            #[inline]
            pub fn write_to(&self, out: &mut [f64]) {
                out[..3].copy_from_slice(self.$ang.as_slice());
                out[3..6].copy_from_slice(self.$lin.as_slice());
            }
            /// True when every component is finite.
            #[inline]
            pub fn is_finite(&self) -> bool {
                self.$ang
                    .iter()
                    .chain(self.$lin.iter())
                    .all(|x| x.is_finite())
            }
        }

        impl Add for $name {
            type Output = Self;
            #[inline]
            fn add(self, o: Self) -> Self {
                Self {
                    $ang: self.$ang + o.$ang,
                    $lin: self.$lin + o.$lin,
                }
            }
        }
        impl Sub for $name {
            type Output = Self;
            #[inline]
            fn sub(self, o: Self) -> Self {
                Self {
                    $ang: self.$ang - o.$ang,
                    $lin: self.$lin - o.$lin,
                }
            }
        }
        impl AddAssign for $name {
            #[inline]
            fn add_assign(&mut self, o: Self) {
                self.$ang += o.$ang;
                self.$lin += o.$lin;
            }
        }
        impl SubAssign for $name {
            #[inline]
            fn sub_assign(&mut self, o: Self) {
                self.$ang -= o.$ang;
                self.$lin -= o.$lin;
            }
        }
        impl Neg for $name {
            type Output = Self;
            #[inline]
            fn neg(self) -> Self {
                Self {
                    $ang: -self.$ang,
                    $lin: -self.$lin,
                }
            }
        }
        impl Mul<f64> for $name {
            type Output = Self;
            #[inline]
            fn mul(self, s: f64) -> Self {
                Self {
                    $ang: self.$ang * s,
                    $lin: self.$lin * s,
                }
            }
        }
    };
}

spatial_vector!(
    Motion,
    angular,
    linear,
    "Spatial motion vector `[ω; v]`: a twist or a spatial acceleration, expressed in some frame."
);
spatial_vector!(
    Force,
    torque,
    force,
    "Spatial force vector `[n; f]`: a wrench (moment about the frame origin, force)."
);

impl Force {
    /// The wrench, given in frame A's axes, in frame B's (about the same point): each part
    /// turned by `R_ABᵀ`. A world wrench on a body in its axes, for `R_AB = R_WB`.
    #[inline]
    pub fn in_axes_of(&self, R_AB: &Matrix3<f64>) -> Force {
        Force::new(R_AB.tr_mul(&self.torque), R_AB.tr_mul(&self.force))
    }
}

impl Motion {
    /// Motion cross product `self ×m m` (Featherstone's `crm(self) m`).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            angular: self.angular.cross(&m.angular),
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        }
    }
    /// Force cross product `self ×f f` (Featherstone's `crf(self) f`).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            torque: self.angular.cross(&f.torque) + self.linear.cross(&f.force),
            force: self.angular.cross(&f.force),
        }
    }
    /// Power pairing `self · f` of a motion with a force.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.angular.dot(&f.torque) + self.linear.dot(&f.force)
    }
}

/// Rigid transform `X_AB`: the pose of frame B in frame A.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Orientation of B in A, `R_AB`.
    pub rotation: Matrix3<f64>,
    /// Position of B's origin in A, expressed in A, `p_AoBo_A` (m).
    pub translation: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self::identity()
    }
}

impl Transform {
    /// The identity transform.
    #[inline]
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }
    /// From a rotation matrix and a translation.
    #[inline]
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }
    /// A pure translation.
    #[inline]
    pub fn from_translation(translation: Vector3<f64>) -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation,
        }
    }
    /// From URDF-style roll–pitch–yaw (fixed-axis X, then Y, then Z) and a translation.
    pub fn from_rpy_xyz(rpy: [f64; 3], xyz: [f64; 3]) -> Self {
        let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]);
        Self {
            rotation: *r.matrix(),
            translation: Vector3::from(xyz),
        }
    }
    /// Rotation by `angle` (rad) about the unit vector `axis`.
    #[inline]
    pub fn from_axis_angle(axis: &Vector3<f64>, angle: f64) -> Self {
        Self {
            rotation: axis_angle_matrix(axis, angle),
            translation: Vector3::zeros(),
        }
    }
    /// The orientation as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_matrix(&self.rotation)
    }
    /// Composition `X_AC = X_AB * X_BC`.
    #[inline]
    pub fn compose(&self, X_BC: &Transform) -> Transform {
        Transform {
            rotation: self.rotation * X_BC.rotation,
            translation: self.translation + self.rotation * X_BC.translation,
        }
    }
    /// Inverse `X_BA` of `X_AB`.
    #[inline]
    pub fn inverse(&self) -> Transform {
        let Rt = self.rotation.transpose();
        Transform {
            rotation: Rt,
            translation: -(Rt * self.translation),
        }
    }
    /// Maps a point given in B to A: `p_AoQ_A = p_AoBo_A + R_AB p_BoQ_B`.
    #[inline]
    pub fn transform_point(&self, p_BoQ_B: &Vector3<f64>) -> Vector3<f64> {
        self.translation + self.rotation * p_BoQ_B
    }
    /// Re-expresses a motion given in B (about B's origin) in A.
    #[inline]
    pub fn act_motion(&self, m_B: &Motion) -> Motion {
        let angular = self.rotation * m_B.angular;
        let linear = self.rotation * m_B.linear + self.translation.cross(&angular);
        Motion { angular, linear }
    }
    /// Re-expresses a motion given in A in B.
    #[inline]
    pub fn inv_act_motion(&self, m_A: &Motion) -> Motion {
        let Rt = self.rotation.transpose();
        Motion {
            angular: Rt * m_A.angular,
            linear: Rt * (m_A.linear - self.translation.cross(&m_A.angular)),
        }
    }
    /// Re-expresses a force given in B (moment about B's origin) in A.
    #[inline]
    pub fn act_force(&self, f_B: &Force) -> Force {
        let force = self.rotation * f_B.force;
        let torque = self.rotation * f_B.torque + self.translation.cross(&force);
        Force { torque, force }
    }
    /// [`Transform::act_force`] for a rotation of kind `rotation`: about a coordinate
    /// axis two components of each vector mix instead of a 3×3 product.
    #[inline]
    pub fn act_force_kind(&self, rotation: RotationKind, f_B: &Force) -> Force {
        let (torque, force) = match rotation {
            RotationKind::Identity => (f_B.torque, f_B.force),
            RotationKind::Axis { k: 0, c, s } => (
                rotate_vector::<0>(&f_B.torque, c, s),
                rotate_vector::<0>(&f_B.force, c, s),
            ),
            RotationKind::Axis { k: 1, c, s } => (
                rotate_vector::<1>(&f_B.torque, c, s),
                rotate_vector::<1>(&f_B.force, c, s),
            ),
            RotationKind::Axis { c, s, .. } => (
                rotate_vector::<2>(&f_B.torque, c, s),
                rotate_vector::<2>(&f_B.force, c, s),
            ),
            RotationKind::General => return self.act_force(f_B),
        };
        Force {
            torque: torque + self.translation.cross(&force),
            force,
        }
    }
    /// Re-expresses a force given in A in B.
    #[inline]
    pub fn inv_act_force(&self, f_A: &Force) -> Force {
        let Rt = self.rotation.transpose();
        Force {
            torque: Rt * (f_A.torque - self.translation.cross(&f_A.force)),
            force: Rt * f_A.force,
        }
    }
    /// The 6×6 matrix that maps motions from A to B (`inv_act_motion` as a matrix):
    /// `[[Rᵀ, 0], [−Rᵀ[p]×, Rᵀ]]`.
    pub fn motion_matrix_a_to_b(&self) -> Matrix6<f64> {
        let Rt = self.rotation.transpose();
        let mut X = Matrix6::zeros();
        X.fixed_view_mut::<3, 3>(0, 0).copy_from(&Rt);
        X.fixed_view_mut::<3, 3>(3, 3).copy_from(&Rt);
        X.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(-Rt * skew(&self.translation)));
        X
    }
    /// Re-expresses a 6×6 (articulated) inertia given in B in A: `X* I X⁻¹`.
    ///
    /// Uses the block structure (`X = [[Rᵀ,0],[−Rᵀ[p],Rᵀ]]` from A to B) rather than two
    /// dense 6×6 products: rotate the blocks, then shift them by `p`.
    pub fn act_inertia_matrix(&self, I_B: &Matrix6<f64>) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        self.add_act_inertia_matrix(RotationKind::General, I_B, &mut out);
        out
    }

    /// `out += X* I_B X⁻¹`: adds the 6×6 (articulated) inertia `I_B`, given in B, to
    /// `out`, given in A. `rotation` says what `self.rotation` is (see [`RotationKind`]),
    /// so that a rotation about a coordinate axis mixes two rows and columns instead of
    /// three dense 3×3 products per block.
    #[inline]
    pub fn add_act_inertia_matrix(
        &self,
        rotation: RotationKind,
        I_B: &Matrix6<f64>,
        out: &mut Matrix6<f64>,
    ) {
        let a: Matrix3<f64> = I_B.fixed_view::<3, 3>(0, 0).into_owned();
        let b: Matrix3<f64> = I_B.fixed_view::<3, 3>(0, 3).into_owned();
        let d: Matrix3<f64> = I_B.fixed_view::<3, 3>(3, 3).into_owned();
        let (a, b, d) = match rotation {
            RotationKind::Identity => (a, b, d),
            RotationKind::Axis { k: 0, c, s } => (
                rotate_about::<0>(&a, c, s),
                rotate_about::<0>(&b, c, s),
                rotate_about::<0>(&d, c, s),
            ),
            RotationKind::Axis { k: 1, c, s } => (
                rotate_about::<1>(&a, c, s),
                rotate_about::<1>(&b, c, s),
                rotate_about::<1>(&d, c, s),
            ),
            RotationKind::Axis { c, s, .. } => (
                rotate_about::<2>(&a, c, s),
                rotate_about::<2>(&b, c, s),
                rotate_about::<2>(&d, c, s),
            ),
            RotationKind::General => {
                let R = &self.rotation;
                let Rt = R.transpose();
                (R * a * Rt, R * b * Rt, R * d * Rt)
            }
        };
        // Shift the rotated inertia by p: with P = [p]× and I_rot = [[a, b], [bᵀ, d]],
        // I_A = [[1, P], [0, 1]] · I_rot · [[1, 0], [−P, 1]], written out per block:
        // b₂ = b + P d, a₂ = a + P bᵀ − b₂ P (each P product is three cross products).
        let p = &self.translation;
        let b2 = b + skew_mul(p, &d);
        let a2 = a + skew_mul(p, &b.transpose()) - mul_skew(&b2, p);
        for c in 0..3 {
            for r in 0..3 {
                out[(r, c)] += a2[(r, c)];
                out[(r, c + 3)] += b2[(r, c)];
                out[(c + 3, r)] += b2[(r, c)];
                out[(r + 3, c + 3)] += d[(r, c)];
            }
        }
    }
}

/// What the rotation of a [`Transform`] is, for the cheapest congruence `R M Rᵀ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RotationKind {
    /// `R = 1`.
    Identity,
    /// A rotation about coordinate axis `k` (0, 1, 2) by the angle with cosine `c` and
    /// sine `s`.
    Axis { k: usize, c: f64, s: f64 },
    /// Any rotation.
    General,
}

/// `R M Rᵀ` for the rotation about coordinate axis `K` by the angle with cosine `c`
/// and sine `s`: only rows and columns `K + 1`, `K + 2` (mod 3) change.
#[inline]
fn rotate_about<const K: usize>(M: &Matrix3<f64>, c: f64, s: f64) -> Matrix3<f64> {
    let (i1, i2) = ((K + 1) % 3, (K + 2) % 3);
    let mut A = *M;
    for col in 0..3 {
        let (x, y) = (A[(i1, col)], A[(i2, col)]);
        A[(i1, col)] = c * x - s * y;
        A[(i2, col)] = s * x + c * y;
    }
    for row in 0..3 {
        let (x, y) = (A[(row, i1)], A[(row, i2)]);
        A[(row, i1)] = c * x - s * y;
        A[(row, i2)] = s * x + c * y;
    }
    A
}

/// `R x` for the rotation about coordinate axis `K` with cosine `c` and sine `s`.
#[inline]
fn rotate_vector<const K: usize>(x: &Vector3<f64>, c: f64, s: f64) -> Vector3<f64> {
    let (i1, i2) = ((K + 1) % 3, (K + 2) % 3);
    let mut y = *x;
    y[i1] = c * x[i1] - s * x[i2];
    y[i2] = s * x[i1] + c * x[i2];
    y
}

/// `[p]× M`: the cross product of `p` with each column of `M`.
#[inline]
fn skew_mul(p: &Vector3<f64>, M: &Matrix3<f64>) -> Matrix3<f64> {
    let mut out = Matrix3::zeros();
    for c in 0..3 {
        let (x, y, z) = (M[(0, c)], M[(1, c)], M[(2, c)]);
        out[(0, c)] = p.y * z - p.z * y;
        out[(1, c)] = p.z * x - p.x * z;
        out[(2, c)] = p.x * y - p.y * x;
    }
    out
}

/// `M [p]×`: row r is `m_r × p` for each row `m_r` of `M`.
#[inline]
fn mul_skew(M: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix3<f64> {
    let mut out = Matrix3::zeros();
    for r in 0..3 {
        let (x, y, z) = (M[(r, 0)], M[(r, 1)], M[(r, 2)]);
        out[(r, 0)] = y * p.z - z * p.y;
        out[(r, 1)] = z * p.x - x * p.z;
        out[(r, 2)] = x * p.y - y * p.x;
    }
    out
}

/// `−m [d]×²` = `m (|d|² 1 − d dᵀ)`: the parallel-axis term of mass `m` at offset `d`.
#[inline]
pub fn parallel_axis(m: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    let (x, y, z) = (d.x, d.y, d.z);
    let (xy, xz, yz) = (-m * x * y, -m * x * z, -m * y * z);
    Matrix3::new(
        m * (y * y + z * z),
        xy,
        xz,
        xy,
        m * (x * x + z * z),
        yz,
        xz,
        yz,
        m * (x * x + y * y),
    )
}

/// Rotation matrix of `angle` about the unit vector `axis` (Rodrigues).
#[inline]
pub fn axis_angle_matrix(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    rotation_about(axis, s, c)
}

/// The rotation `R_k` by the angle with cosine `c` and sine `s` about coordinate axis `k`
/// (0, 1, 2): the identity but for the 2×2 block on the other two axes.
#[inline]
pub fn coordinate_rotation(k: usize, c: f64, s: f64) -> Matrix3<f64> {
    // The two other axes in cyclic order (a match: `k % 3` is a multiply and shifts).
    let (i1, i2) = match k {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let mut R = Matrix3::identity();
    R[(i1, i1)] = c;
    R[(i2, i1)] = s;
    R[(i1, i2)] = -s;
    R[(i2, i2)] = c;
    R
}

/// `R J Rᵀ` for a symmetric `J`, written out: `M = R J`, then the upper triangle of
/// `M Rᵀ` mirrored (the generic 3×3 products cost half as much again).
#[inline]
pub fn rotate_symmetric(R: &Matrix3<f64>, J: &Matrix3<f64>) -> Matrix3<f64> {
    let M =
        |r: usize, c: usize| R[(r, 0)] * J[(0, c)] + R[(r, 1)] * J[(1, c)] + R[(r, 2)] * J[(2, c)];
    let rows = [
        [M(0, 0), M(0, 1), M(0, 2)],
        [M(1, 0), M(1, 1), M(1, 2)],
        [M(2, 0), M(2, 1), M(2, 2)],
    ];
    let e = |r: usize, c: usize| {
        rows[r][0] * R[(c, 0)] + rows[r][1] * R[(c, 1)] + rows[r][2] * R[(c, 2)]
    };
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// `R R_k` for the rotation `R_k` about coordinate axis `k` by the angle with cosine `c`
/// and sine `s` ([`coordinate_rotation`]): columns `k + 1` and `k + 2` of `R` mix, the
/// third stays (12 products, no 3×3 product).
#[inline]
pub fn mul_coordinate_rotation(R: &Matrix3<f64>, k: usize, c: f64, s: f64) -> Matrix3<f64> {
    let (i1, i2) = match k {
        0 => (1, 2),
        1 => (2, 0),
        _ => (0, 1),
    };
    let (c1, c2) = (R.column(i1).into_owned(), R.column(i2).into_owned());
    let mut out = *R;
    out.set_column(i1, &(c1 * c + c2 * s));
    out.set_column(i2, &(c2 * c - c1 * s));
    out
}

/// Rotation by the angle with sine `s` and cosine `c` about the unit vector `axis`:
/// `c 1 + s [a]× + (1 − c) a aᵀ`, written out (no 3×3 product).
#[inline]
pub fn rotation_about(axis: &Vector3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let t = 1.0 - c;
    let (txy, txz, tyz) = (t * x * y, t * x * z, t * y * z);
    let (sx, sy, sz) = (s * x, s * y, s * z);
    Matrix3::new(
        c + t * x * x,
        txy - sz,
        txz + sy,
        txy + sz,
        c + t * y * y,
        tyz - sx,
        txz - sy,
        tyz + sx,
        c + t * z * z,
    )
}

/// Rotation matrix `exp([θ]×)` of a rotation vector θ (rad), accurate near zero.
#[inline]
pub fn exp_so3(theta: &Vector3<f64>) -> Matrix3<f64> {
    let t2 = theta.norm_squared();
    let K = skew(theta);
    // Taylor series below 1e-4 rad keeps full precision where sin(t)/t cancels.
    let (a, b) = if t2 < 1e-8 {
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0)
    } else {
        let t = t2.sqrt();
        (t.sin() / t, (1.0 - t.cos()) / t2)
    };
    Matrix3::identity() + K * a + K * K * b
}

/// Cofactors `[c00, c01, c02, c11, c12, c22]` and determinant of the symmetric 3×3
/// `[[a, b, c], [b, d, e], [c, e, f]]` given by its upper triangle `[a, b, c, d, e, f]`:
/// with `a` and `c22 = ad − b²` its leading minors (Sylvester's criterion), and the
/// inverse `cofactors / det`.
#[inline(always)]
pub(crate) fn sym3_cofactors([a, b, c, d, e, f]: [f64; 6]) -> ([f64; 6], f64) {
    let (c00, c01, c02) = (d * f - e * e, c * e - b * f, b * e - c * d);
    let (c11, c12, c22) = (a * f - c * c, b * c - a * e, a * d - b * b);
    let det = a * c00 + b * c01 + c * c02;
    ([c00, c01, c02, c11, c12, c22], det)
}

/// Spatial inertia of a rigid body about its frame origin, stored as mass, centre of mass
/// and rotational inertia about the centre of mass, all expressed in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame, `p_BoBcm_B` (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in body axes (kg·m²).
    pub inertia_com: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// A massless body.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }
    /// From mass, centre of mass and inertia about the centre of mass.
    pub fn new(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        Self {
            mass,
            com,
            inertia_com,
        }
    }
    /// Rotational inertia about the frame origin (parallel-axis theorem).
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        self.inertia_com + parallel_axis(self.mass, &self.com)
    }
    /// Momentum `I v` of a body moving with spatial velocity `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let vcom = v.linear + v.angular.cross(&self.com);
        let force = vcom * self.mass;
        let torque = self.inertia_com * v.angular + self.com.cross(&force);
        Force { torque, force }
    }
    /// The motion `a` with `I a = f` (the inverse of [`Inertia::mul_motion`]), by
    /// Newton–Euler about the centre of mass: `α = Ī⁻¹ (n − c × F)`, `a = F/m − α × c`.
    /// `None` unless the mass and the rotational inertia are positive definite.
    #[inline]
    pub fn solve_motion(&self, f: &Force) -> Option<Motion> {
        let m = self.mass;
        let I = &self.inertia_com;
        let upper = [
            I[(0, 0)],
            I[(0, 1)],
            I[(0, 2)],
            I[(1, 1)],
            I[(1, 2)],
            I[(2, 2)],
        ];
        // Cofactors of the symmetric Ī; Sylvester's criterion on its leading minors.
        let ([c00, c01, c02, c11, c12, c22], det) = sym3_cofactors(upper);
        let a = upper[0];
        if !(m > 0.0 && a > 0.0 && c22 > 0.0 && det > 0.0 && det.is_finite() && m.is_finite()) {
            return None;
        }
        let r = f.torque - self.com.cross(&f.force);
        let inv = 1.0 / det;
        let alpha = Vector3::new(
            c00 * r.x + c01 * r.y + c02 * r.z,
            c01 * r.x + c11 * r.y + c12 * r.z,
            c02 * r.x + c12 * r.y + c22 * r.z,
        ) * inv;
        let linear = f.force / m - alpha.cross(&self.com);
        Some(Motion {
            angular: alpha,
            linear,
        })
    }
    /// The 6×6 matrix of this inertia (angular first).
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut I = Matrix6::zeros();
        self.write_matrix(&mut I);
        I
    }
    /// Writes the 6×6 matrix of this inertia (angular first) into `out`, in place.
    #[inline]
    pub fn write_matrix(&self, out: &mut Matrix6<f64>) {
        let m = self.mass;
        let Io = self.inertia_origin();
        let mc = self.com * m;
        // m [c]× in the upper right, its transpose −m [c]× in the lower left.
        let mC = Matrix3::new(0.0, -mc.z, mc.y, mc.z, 0.0, -mc.x, -mc.y, mc.x, 0.0);
        for c in 0..3 {
            for r in 0..3 {
                out[(r, c)] = Io[(r, c)];
                out[(r, c + 3)] = mC[(r, c)];
                out[(r + 3, c)] = -mC[(r, c)];
                out[(r + 3, c + 3)] = if r == c { m } else { 0.0 };
            }
        }
    }
    /// Re-expresses an inertia given in B in frame A, where `X_AB` is B's pose in A.
    pub fn transformed(&self, X_AB: &Transform) -> Inertia {
        let R = &X_AB.rotation;
        Inertia {
            mass: self.mass,
            com: X_AB.transform_point(&self.com),
            inertia_com: rotate_symmetric(R, &self.inertia_com),
        }
    }
    /// [`Inertia::transformed`] for a transform whose rotation is of kind `rotation`: a
    /// rotation about a coordinate axis mixes two rows and columns of the inertia.
    #[inline]
    pub fn transformed_kind(&self, X_AB: &Transform, rotation: RotationKind) -> Inertia {
        let I = &self.inertia_com;
        let (inertia_com, com) = match rotation {
            RotationKind::Identity => (*I, self.com + X_AB.translation),
            RotationKind::Axis { k: 0, c, s } => (
                rotate_about::<0>(I, c, s),
                rotate_vector::<0>(&self.com, c, s) + X_AB.translation,
            ),
            RotationKind::Axis { k: 1, c, s } => (
                rotate_about::<1>(I, c, s),
                rotate_vector::<1>(&self.com, c, s) + X_AB.translation,
            ),
            RotationKind::Axis { c, s, .. } => (
                rotate_about::<2>(I, c, s),
                rotate_vector::<2>(&self.com, c, s) + X_AB.translation,
            ),
            RotationKind::General => return self.transformed(X_AB),
        };
        Inertia {
            mass: self.mass,
            com,
            inertia_com,
        }
    }
    /// Sum of two inertias expressed in the same frame (a rigid union of the two bodies).
    pub fn plus(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Inertia::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        // Both parallel-axis shifts to the joint centre of mass in one: they sum to the
        // reduced mass m₁m₂/m at the distance between the two centres.
        let reduced_mass = self.mass * other.mass / mass;
        Inertia {
            mass,
            com,
            inertia_com: self.inertia_com
                + other.inertia_com
                + parallel_axis(reduced_mass, &(self.com - other.com)),
        }
    }
    /// Kinetic energy `½ vᵀ I v` of the body moving with `v`.
    #[inline]
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_transform() -> Transform {
        Transform::from_rpy_xyz([0.3, -0.7, 1.1], [0.2, -0.5, 0.9])
    }

    #[test]
    fn act_and_inverse_act_are_inverse_and_match_the_matrix() {
        let X = sample_transform();
        let m = Motion::new(Vector3::new(0.1, -0.4, 0.7), Vector3::new(1.0, 2.0, -3.0));
        let back = X.inv_act_motion(&X.act_motion(&m));
        assert!((back.to_vector() - m.to_vector()).norm() < 1e-14);
        let via_matrix = X.motion_matrix_a_to_b() * m.to_vector();
        assert!((via_matrix - X.inv_act_motion(&m).to_vector()).norm() < 1e-14);
        let f = Force::new(Vector3::new(0.3, 0.2, -0.1), Vector3::new(-2.0, 0.5, 4.0));
        // Power is frame independent.
        assert!((X.act_motion(&m).dot(&X.act_force(&f)) - m.dot(&f)).abs() < 1e-13);
        let fb = X.inv_act_force(&X.act_force(&f));
        assert!((fb.to_vector() - f.to_vector()).norm() < 1e-14);
    }

    /// `in_axes_of` is the inverse action of a pure rotation, and keeps the power of a
    /// motion turned the same way.
    #[test]
    fn a_wrench_in_another_frames_axes_is_the_pure_rotations_inverse_action() {
        let R = sample_transform().rotation;
        let f = Force::new(Vector3::new(0.3, 0.2, -0.1), Vector3::new(-2.0, 0.5, 4.0));
        let turned = Transform::new(R, Vector3::zeros()).inv_act_force(&f);
        assert!((f.in_axes_of(&R).to_vector() - turned.to_vector()).norm() < 1e-15);
        let m_B = Motion::new(Vector3::new(0.1, -0.4, 0.7), Vector3::new(1.0, 2.0, -3.0));
        let m_A = Motion::new(R * m_B.angular, R * m_B.linear);
        assert!((m_B.dot(&f.in_axes_of(&R)) - m_A.dot(&f)).abs() < 1e-13);
    }

    #[test]
    fn inertia_transform_matches_the_dense_congruence() {
        let X = sample_transform();
        let I = Inertia::new(
            2.5,
            Vector3::new(0.1, -0.2, 0.3),
            Matrix3::new(0.4, 0.01, 0.02, 0.01, 0.5, -0.03, 0.02, -0.03, 0.6),
        );
        let Xab = X.motion_matrix_a_to_b();
        let dense = Xab.transpose() * I.to_matrix() * Xab;
        assert!((X.act_inertia_matrix(&I.to_matrix()) - dense).norm() < 1e-13);
        assert!((I.transformed(&X).to_matrix() - dense).norm() < 1e-13);
        let v = Motion::new(Vector3::new(0.3, 0.1, -0.2), Vector3::new(0.5, -1.0, 0.2));
        let h = I.to_matrix() * v.to_vector();
        assert!((I.mul_motion(&v).to_vector() - h).norm() < 1e-14);
    }

    #[test]
    fn solve_motion_inverts_mul_motion() {
        let I = Inertia::new(
            2.5,
            Vector3::new(0.1, -0.2, 0.3),
            Matrix3::new(0.4, 0.01, 0.02, 0.01, 0.5, -0.03, 0.02, -0.03, 0.6),
        );
        let v = Motion::new(Vector3::new(0.3, 0.1, -0.2), Vector3::new(0.5, -1.0, 0.2));
        let back = I.solve_motion(&I.mul_motion(&v)).unwrap();
        assert!((back.to_vector() - v.to_vector()).amax() < 1e-14);
        assert!(Inertia::new(0.0, Vector3::zeros(), Matrix3::identity())
            .solve_motion(&Force::zero())
            .is_none());
        assert!(Inertia::new(
            1.0,
            Vector3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0))
        )
        .solve_motion(&Force::zero())
        .is_none());
    }

    #[test]
    fn cross_products_are_dual() {
        let v = Motion::new(Vector3::new(0.3, 0.1, -0.2), Vector3::new(0.5, -1.0, 0.2));
        let m = Motion::new(Vector3::new(-0.1, 0.4, 0.2), Vector3::new(0.2, 0.3, -0.6));
        let f = Force::new(Vector3::new(0.7, -0.3, 0.1), Vector3::new(1.0, 0.2, 0.4));
        // (v ×m m) · f = −m · (v ×f f)
        assert!((v.cross_motion(&m).dot(&f) + m.dot(&v.cross_force(&f))).abs() < 1e-14);
    }

    #[test]
    fn exp_so3_matches_axis_angle_and_is_exact_near_zero() {
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        for angle in [1e-9, 1e-5, 0.3, 2.9] {
            let e = exp_so3(&(axis * angle));
            assert!((e - axis_angle_matrix(&axis, angle)).norm() < 1e-15 * (1.0 + angle));
        }
    }

    #[test]
    fn sum_of_inertias_is_additive_as_matrices() {
        let a = Inertia::new(
            1.0,
            Vector3::new(0.1, 0.0, -0.2),
            Matrix3::identity() * 0.01,
        );
        let b = Inertia::new(
            3.0,
            Vector3::new(-0.3, 0.2, 0.1),
            Matrix3::identity() * 0.05,
        );
        let sum = a.plus(&b);
        assert!((sum.to_matrix() - (a.to_matrix() + b.to_matrix())).norm() < 1e-14);
    }
}
