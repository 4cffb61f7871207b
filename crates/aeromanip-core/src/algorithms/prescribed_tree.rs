//! A floating base carrying a tree whose joints all follow a prescribed motion (an arm on
//! its trajectory: the coupled model). The system moves as one body whose internal motion
//! is a known function of time, so its Newton–Euler equations about the base origin, in
//! base axes, split into terms of the joint motion alone and the base velocity `V₀`:
//!
//! ```text
//!   I a₀ + V₀ ×f (I V₀ + H) + C V₀ + h₀ = τ₀ + Σᵢ X₀ᵢ* fᵢ
//! ```
//!
//! With `Wᵢ` the velocity of body i relative to the base (`Vᵢ = V₀ + Wᵢ`), `Sᵢ` its joint's
//! motion subspace and `Iᵢ` its inertia, all in base coordinates:
//! - `I = Σᵢ Iᵢ`, the inertia of the whole system (base included);
//! - `H = Σᵢ Iᵢ Wᵢ`, the momentum of the motion relative to the base;
//! - `C = Σᵢ (Bᵢ + Bᵢᵀ)` with `Bᵢ = crf(Wᵢ) Iᵢ`: the terms linear in `V₀` of
//!   `Σᵢ Iᵢ (V₀ ×m Wᵢ) + Vᵢ ×f Iᵢ Vᵢ` other than `V₀ ×f H`, that is
//!   `Σᵢ Wᵢ ×f Iᵢ V₀ − Iᵢ (Wᵢ ×m V₀)` (as `−Iᵢ crm(Wᵢ) = Bᵢᵀ`);
//! - `h₀ = Σᵢ Iᵢ αᵢ + Wᵢ ×f Iᵢ Wᵢ`, with `αᵢ = α_λ(i) + Sᵢ q̈ᵢ + Wᵢ ×m Sᵢ q̇ᵢ` the
//!   acceleration relative to the base at `V₀ = 0` (the base's own part `V₀ ×m Wᵢ`
//!   is in `C`).
//!
//! The joint wrenches are internal and cancel. [`PrescribedTree::update`] computes the
//! terms from the joint motion; [`PrescribedTree::base_acceleration`] then costs a few
//! 6-vector products per evaluation. When some of the base's coordinates are prescribed
//! too (the decoupled model's stage A: the base slides in x and y only), their rows hold
//! the unknown constraint wrench and are dropped: the other rows, with the prescribed
//! accelerations moved to the right, give the rest
//! ([`PrescribedTree::constrained_base_acceleration`]). An integrator whose stages share
//! times (RK4's two midpoints, and each step's end with the next one's start) updates
//! twice per step instead of running a dynamics algorithm four times. The hybrid articulated-body
//! algorithm ([`super::hybrid_dynamics`]) solves the same equations and is the reference
//! of the tests.
#![allow(non_snake_case)]

use crate::model::{JointKind, Model};
use crate::spatial::{
    mul_coordinate_rotation, parallel_axis, rotate_symmetric, Force, Inertia, Motion, RotationKind,
    Transform,
};
use nalgebra::{Matrix3, Vector3, Vector6};

/// Spatial inertia about a frame's origin: mass, first moment `h = m c`, rotational
/// inertia about the origin. Inertias about one origin add entry by entry.
#[derive(Clone, Copy, Debug)]
struct OriginInertia {
    mass: f64,
    h: Vector3<f64>,
    I: Matrix3<f64>,
}

impl OriginInertia {
    const ZERO: Self = Self {
        mass: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        I: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// Body inertia `I` (about its centre of mass, body axes) at `pose` (as
    /// [`Inertia::transformed`], without building the intermediate inertia).
    fn placed(I: &Inertia, pose: &Transform) -> Self {
        let com = pose.transform_point(&I.com);
        Self::about_origin(
            I.mass,
            com,
            rotate_symmetric(&pose.rotation, &I.inertia_com),
        )
    }

    /// Mass `mass` at `com` with rotational inertia `inertia_com` about it.
    fn about_origin(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        Self {
            mass,
            h: com * mass,
            I: inertia_com + parallel_axis(mass, &com),
        }
    }

    /// Entry `(r, c)` of the 6×6 matrix `[[I, [h]×], [[h]×ᵀ, m 1]]` (angular first, as
    /// [`Motion`]; the matrix of [`OriginInertia::mul_motion`]).
    fn entry(&self, r: usize, c: usize) -> f64 {
        // [h]× at (i, j): ε_ikj h_k, that is −ε_ijk h_k.
        let skew = |i: usize, j: usize| match (i + 3 - j) % 3 {
            0 => 0.0,
            1 => self.h[(i + 1) % 3],
            _ => -self.h[(j + 1) % 3],
        };
        match (r < 3, c < 3) {
            (true, true) => self.I[(r, c)],
            (true, false) => skew(r, c - 3),
            (false, true) => skew(c, r - 3),
            (false, false) => {
                if r == c {
                    self.mass
                } else {
                    0.0
                }
            }
        }
    }

    fn add(&mut self, other: &Self) {
        self.mass += other.mass;
        self.h += other.h;
        self.I += other.I;
    }

    /// Momentum `I v`: angular `I ω + h × v`, linear `m v − h × ω`.
    #[inline]
    fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            torque: self.I * v.angular + self.h.cross(&v.linear),
            force: v.linear * self.mass - self.h.cross(&v.angular),
        }
    }

    /// The same inertia about its centre of mass (`None` for no mass), for
    /// [`Inertia::solve_motion`].
    fn about_com(&self) -> Option<Inertia> {
        (self.mass > 0.0).then(|| {
            let com = self.h / self.mass;
            Inertia::new(self.mass, com, self.I - parallel_axis(self.mass, &com))
        })
    }
}

/// `[w]× J`: column by column, `w × J_c`.
#[inline]
fn cross_columns(w: &Vector3<f64>, J: &Matrix3<f64>) -> Matrix3<f64> {
    let col = |c: usize| w.cross(&J.column(c).into_owned());
    Matrix3::from_columns(&[col(0), col(1), col(2)])
}

/// `R_p R_pi` for a joint rotation of kind `kind`: about a coordinate axis, two columns
/// of `R_p` mix.
fn compose_rotation(R_p: &Matrix3<f64>, R_pi: &Matrix3<f64>, kind: RotationKind) -> Matrix3<f64> {
    match kind {
        RotationKind::Identity => *R_p,
        RotationKind::Axis { k, c, s } => mul_coordinate_rotation(R_p, k, c, s),
        RotationKind::General => R_p * R_pi,
    }
}

/// Gravity in the axes of the base at pose `q[0..7]`. The equations are written for
/// accelerations offset by it, as in ABA: the world accelerates upward, `(0, −Rᵀ g)`, so
/// a true acceleration is a solved one plus `(0, Rᵀ g)`.
#[inline]
fn base_gravity(model: &Model, q: &[f64]) -> Vector3<f64> {
    let R = model.joints[0].parent_transform(q).rotation;
    R.tr_mul(&model.gravity)
}

/// Solves `M_FF x_F = b_F` over the rows and columns `F` that are not `prescribed`, by
/// Cholesky on that block alone (two rows for the decoupled model's guide), `M` given by
/// its entries; `x` is zero in the prescribed rows. `None` unless the block is positive
/// definite.
fn solve_rows(
    M: impl Fn(usize, usize) -> f64,
    b: &Vector6<f64>,
    prescribed: &[bool; 6],
) -> Option<Vector6<f64>> {
    let mut free = [0usize; 6];
    let mut n = 0;
    for k in (0..6).filter(|&k| !prescribed[k]) {
        free[n] = k;
        n += 1;
    }
    let free = &free[..n];
    // M_FF = L Lᵀ, row by row.
    let mut L = [[0.0f64; 6]; 6];
    for i in 0..n {
        for j in 0..=i {
            let s = M(free[i], free[j]) - (0..j).map(|k| L[i][k] * L[j][k]).sum::<f64>();
            if i == j {
                // Not positive (or NaN): no solution.
                if s.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return None;
                }
                L[i][i] = s.sqrt();
            } else {
                L[i][j] = s / L[j][j];
            }
        }
    }
    let mut y = [0.0f64; 6];
    for i in 0..n {
        y[i] = (b[free[i]] - (0..i).map(|k| L[i][k] * y[k]).sum::<f64>()) / L[i][i];
    }
    let mut x = Vector6::zeros();
    for i in (0..n).rev() {
        let s = (i + 1..n).map(|k| L[k][i] * x[free[k]]).sum::<f64>();
        x[free[i]] = (y[i] - s) / L[i][i];
    }
    Some(x)
}

/// Base coordinates held to given accelerations, for
/// [`PrescribedTree::constrained_base_acceleration`]: `prescribed[k]` says whether
/// coordinate `k` of the base's velocity (angular first) is held, `accel[k]` its true
/// acceleration (not offset by gravity) when it is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseConstraint {
    pub prescribed: [bool; 6],
    pub accel: [f64; 6],
}

impl BaseConstraint {
    /// Stage A's guide of the decoupled model: the base slides in its x and y, neither
    /// rotating nor moving along z.
    pub const HORIZONTAL_SLIDE: Self = Self {
        prescribed: [true, true, true, false, false, true],
        accel: [0.0; 6],
    };
}

/// The terms of a prescribed tree on a floating base at one instant of the joint motion
/// (see the module documentation); a workspace for one model.
#[derive(Clone, Debug)]
pub struct PrescribedTree {
    /// `I` about the base origin, and about the system's centre of mass for the solve
    /// (`None`: no mass).
    inertia: OriginInertia,
    inertia_com: Option<Inertia>,
    /// `H`.
    momentum: Force,
    /// `C = [[C_aa, [c]×], [[c]×ᵀ, 0]]` (angular, linear blocks; the linear-linear block
    /// of a sum `B + Bᵀ` with `B_ll = m [w]×` vanishes, and the off-diagonal one is
    /// skew): `C_aa` and `c`.
    coriolis_aa: Matrix3<f64>,
    coriolis_al: Vector3<f64>,
    /// `h₀`.
    bias: Force,
    /// Per body: pose in the base, relative velocity `W` and acceleration `α`.
    poses: Vec<Transform>,
    relative_velocity: Vec<Motion>,
    relative_acceleration: Vec<Motion>,
}

impl PrescribedTree {
    /// True when `model` is one tree on a free root joint with one-coordinate joints
    /// elsewhere: the systems this solves (with every joint prescribed).
    pub fn applies(model: &Model) -> bool {
        matches!(model.joints.first().map(|j| &j.kind), Some(JointKind::Free))
            && model.joints[1..]
                .iter()
                .zip(&model.bodies[1..])
                .all(|(j, b)| b.parent.is_some() && !matches!(j.kind, JointKind::Free))
    }

    /// A workspace for `model`, or `None` unless [`PrescribedTree::applies`] to it; use
    /// it with that model (or one of the same tree, such as the model with a payload).
    pub fn new(model: &Model) -> Option<Self> {
        if !Self::applies(model) {
            return None;
        }
        let nb = model.body_count();
        Some(Self {
            inertia: OriginInertia::ZERO,
            inertia_com: None,
            momentum: Force::zero(),
            coriolis_aa: Matrix3::zeros(),
            coriolis_al: Vector3::zeros(),
            bias: Force::zero(),
            poses: vec![Transform::identity(); nb],
            relative_velocity: vec![Motion::zero(); nb],
            relative_acceleration: vec![Motion::zero(); nb],
        })
    }

    /// Computes the terms for the joint positions, rates and accelerations in `q`, `v`
    /// and `accel` (the model's layouts; the base's entries are not read).
    pub fn update(&mut self, model: &Model, q: &[f64], v: &[f64], accel: &[f64]) {
        let I0 = &model.bodies[0].inertia;
        self.inertia = OriginInertia::about_origin(I0.mass, I0.com, I0.inertia_com);
        self.momentum = Force::zero();
        self.bias = Force::zero();
        // Sums of the blocks of Bᵢ = crf(Wᵢ) Iᵢ, Wᵢ = (w, u), Iᵢ = [[J, [h]×], [[h]×ᵀ, m]]:
        // B_aa = [w]× J − [u]×[h]×, B_al = [w]×[h]× + m [u]×, B_la = −[w]×[h]×,
        // B_ll = m [w]×. With [a]×[b]× = b aᵀ − (a·b) 1 and b aᵀ − a bᵀ = [a × b]×:
        // C_aa = Σ [w]× J − J [w]× − h uᵀ − u hᵀ + 2 (u·h) 1 and C_al = [Σ w × h + m u]×.
        let (mut wJ, mut hu) = (Matrix3::zeros(), Matrix3::zeros());
        let (mut uh, mut c_al) = (0.0, Vector3::zeros());
        for i in 1..model.body_count() {
            let (joint, body) = (&model.joints[i], &model.bodies[i]);
            let p = body.parent.expect("checked by `applies`");
            let (X, kind) = joint.parent_transform_and_rotation(q);
            let Xp = self.poses[p];
            let pose = Transform {
                rotation: compose_rotation(&Xp.rotation, &X.rotation, kind),
                translation: Xp.rotation * X.translation + Xp.translation,
            };
            let axis = match (joint.subspace_index(), &joint.kind) {
                (Some(k), _) => pose.rotation.column(k % 3).into_owned(),
                (None, JointKind::Revolute { axis } | JointKind::Prismatic { axis }) => {
                    pose.rotation * axis
                }
                (None, JointKind::Free) => unreachable!("checked by `applies`"),
            };
            let S = match joint.kind {
                JointKind::Prismatic { .. } => Motion::new(Vector3::zeros(), axis),
                _ => Motion::new(axis, pose.translation.cross(&axis)),
            };
            let iv = joint.v_index;
            let Sqd = S * v[iv];
            let W = self.relative_velocity[p] + Sqd;
            let alpha = self.relative_acceleration[p] + S * accel[iv] + W.cross_motion(&Sqd);
            let Ii = OriginInertia::placed(&body.inertia, &pose);
            let hW = Ii.mul_motion(&W);
            self.momentum += hW;
            self.bias += Ii.mul_motion(&alpha) + W.cross_force(&hW);
            let (w, u) = (&W.angular, &W.linear);
            wJ += cross_columns(w, &Ii.I);
            hu += Ii.h * u.transpose();
            uh += u.dot(&Ii.h);
            c_al += w.cross(&Ii.h) + u * Ii.mass;
            self.inertia.add(&Ii);
            self.poses[i] = pose;
            self.relative_velocity[i] = W;
            self.relative_acceleration[i] = alpha;
        }
        self.coriolis_aa =
            wJ + wJ.transpose() - hu - hu.transpose() + Matrix3::from_diagonal_element(2.0 * uh);
        self.coriolis_al = c_al;
        self.inertia_com = self.inertia.about_com();
    }

    /// The free base's acceleration (its rows of `q̈`: the body-axes derivative of its
    /// velocity) at base pose `q[0..7]` and velocity `v[0..6]` under the generalised force
    /// `tau[0..6]` and the bodies' external wrenches `f_ext` (body axes), with the joint
    /// motion of the last [`PrescribedTree::update`]. `None` if the system has no
    /// positive-definite inertia.
    pub fn base_acceleration(
        &self,
        model: &Model,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        f_ext: &[Force],
    ) -> Option<Motion> {
        let rhs = self.right_hand_side(v, tau, f_ext);
        let mut a = self.inertia_com?.solve_motion(&rhs)?;
        a.linear += base_gravity(model, q);
        Some(a)
    }

    /// [`PrescribedTree::base_acceleration`] with some of the base's coordinates held as
    /// `held` says: the free ones solve their rows, `I_FF a_F = b_F − I_FP a_P` (the
    /// held rows carry the unknown constraint wrench). The held entries of the result are
    /// `held.accel`'s. `None` if the free block of the system's inertia is not positive
    /// definite.
    pub fn constrained_base_acceleration(
        &self,
        model: &Model,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
        f_ext: &[Force],
        held: &BaseConstraint,
    ) -> Option<Motion> {
        let BaseConstraint { prescribed, accel } = held;
        // In the equations the acceleration is offset by gravity (see `base_gravity`).
        let g = base_gravity(model, q);
        let offset = [0.0, 0.0, 0.0, g.x, g.y, g.z];
        let a_p = Vector6::from_fn(|k, _| match prescribed[k] {
            true => accel[k] - offset[k],
            false => 0.0,
        });
        let rhs = self.right_hand_side(v, tau, f_ext)
            - self.inertia.mul_motion(&Motion::from_vector(&a_p));
        let a_f = solve_rows(
            |r, c| self.inertia.entry(r, c),
            &rhs.to_vector(),
            prescribed,
        )?;
        let a = Vector6::from_fn(|k, _| match prescribed[k] {
            true => accel[k],
            false => a_f[k] + offset[k],
        });
        Some(Motion::from_vector(&a))
    }

    /// `τ₀ + Σᵢ X₀ᵢ* fᵢ − V₀ ×f (I V₀ + H) − C V₀ − h₀`: what `I a₀` equals.
    #[inline]
    fn right_hand_side(&self, v: &[f64], tau: &[f64], f_ext: &[Force]) -> Force {
        let V0 = Motion::from_slice(&v[..6]);
        let mut rhs = Force::from_slice(&tau[..6])
            - V0.cross_force(&(self.inertia.mul_motion(&V0) + self.momentum))
            - self.coriolis_mul(&V0)
            - self.bias;
        for (pose, f) in self.poses.iter().zip(f_ext) {
            if *f != Force::zero() {
                rhs += pose.act_force(f);
            }
        }
        rhs
    }

    /// `C V₀`.
    #[inline]
    fn coriolis_mul(&self, V0: &Motion) -> Force {
        let c = &self.coriolis_al;
        Force {
            torque: self.coriolis_aa * V0.angular + c.cross(&V0.linear),
            force: V0.angular.cross(c),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::hybrid_dynamics;
    use crate::algorithms::test_models::{
        random_axis_tree, random_state, random_tree, s1000_arm3, Rng,
    };
    use crate::data::Data;

    /// Checks `solve` against the base acceleration of `hybrid_dynamics` with every joint
    /// prescribed, on the S1000 and `kinds` random floating trees of each kind (general
    /// and coordinate axes; trees from `seed`), `trials` random states each, with external
    /// wrenches on some bodies. `held` picks the base coordinates also prescribed for a
    /// trial, and may set the state to suit them.
    fn assert_matches_hybrid(
        seed: u64,
        kinds: u64,
        trials: usize,
        held: impl Fn(usize, &mut Rng, &mut [f64], &mut [f64], &mut [f64]) -> [bool; 6],
        solve: impl Fn(&PrescribedTree, &Model, &[&[f64]; 3], &[Force], &BaseConstraint) -> Motion,
    ) {
        let mut rng = Rng::new(seed);
        let mut models = vec![s1000_arm3()];
        for k in 0..kinds {
            models.push(random_tree(seed * 10 + k, 2 + k as usize, true));
            models.push(random_axis_tree(seed * 10 + 5 + k, 3 + k as usize, true));
        }
        for model in &models {
            let mut tree = PrescribedTree::new(model).expect("a floating tree");
            let mut data = Data::new(model);
            for trial in 0..trials {
                let (mut q, mut v, mut accel) = random_state(model, &mut rng);
                let base = held(trial, &mut rng, &mut q, &mut v, &mut accel);
                let prescribed: Vec<bool> = (0..model.nv).map(|k| k >= 6 || base[k]).collect();
                let tau: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-3.0, 3.0)).collect();
                for (i, f) in data.f_ext.iter_mut().enumerate() {
                    *f = if (i + trial) % 3 == 0 {
                        Force::new(rng.vector3(1.0), rng.vector3(5.0))
                    } else {
                        Force::zero()
                    };
                }
                hybrid_dynamics(model, &mut data, &q, &v, &tau, &accel, &prescribed).unwrap();
                tree.update(model, &q, &v, &accel);
                let constraint = BaseConstraint {
                    prescribed: base,
                    accel: std::array::from_fn(|k| accel[k]),
                };
                let a = solve(&tree, model, &[&q, &v, &tau], &data.f_ext, &constraint).to_vector();
                let expected = data.ddq.rows(0, 6);
                let scale = 1.0 + expected.amax();
                assert!(
                    (a - expected).amax() < 1e-11 * scale,
                    "{} trial {trial} ({base:?}): {a} vs {expected}",
                    model.name
                );
            }
        }
    }

    /// On floating trees of every kind of joint, with external wrenches: the base
    /// acceleration of the hybrid articulated-body algorithm with every joint prescribed.
    #[test]
    fn base_acceleration_matches_hybrid_dynamics() {
        assert_matches_hybrid(
            50,
            5,
            6,
            |_, _, _, _, _| [false; 6],
            |tree, model, [q, v, tau], f_ext, _| {
                tree.base_acceleration(model, q, v, tau, f_ext).unwrap()
            },
        );
    }

    /// With some base coordinates prescribed as well (the decoupled model's guide, none
    /// and all among them), the base acceleration of the hybrid articulated-body
    /// algorithm, on tilted and level bases.
    #[test]
    fn constrained_base_acceleration_matches_hybrid_dynamics() {
        let guide = BaseConstraint::HORIZONTAL_SLIDE.prescribed;
        let held = |trial: usize, rng: &mut Rng, q: &mut [f64], v: &mut [f64], a: &mut [f64]| {
            if trial == 0 {
                // The guide as stage A uses it: level, not turning, no vertical motion.
                q[3..7].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
                for k in [0, 1, 2, 5] {
                    v[k] = 0.0;
                    a[k] = 0.0;
                }
            }
            match trial {
                0 | 1 => guide,
                2 => [false; 6],
                3 => [true; 6],
                _ => std::array::from_fn(|_| rng.uniform(0.0, 1.0) < 0.5),
            }
        };
        assert_matches_hybrid(54, 4, 8, held, |tree, model, [q, v, tau], f_ext, c| {
            tree.constrained_base_acceleration(model, q, v, tau, f_ext, c)
                .unwrap()
        });
    }

    /// `OriginInertia::entry` is the matrix of `mul_motion`, column by column.
    #[test]
    fn inertia_entries_are_the_matrix_of_the_product() {
        let mut rng = Rng::new(79);
        let J = Matrix3::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let inertia = OriginInertia {
            mass: 2.5,
            h: rng.vector3(1.0),
            I: J * J.transpose(),
        };
        for c in 0..6 {
            let e = Motion::from_vector(&Vector6::from_fn(|k, _| (k == c) as u8 as f64));
            let column = inertia.mul_motion(&e).to_vector();
            for r in 0..6 {
                assert_eq!(inertia.entry(r, c), column[r], "entry ({r}, {c})");
            }
        }
    }

    /// The free block's Cholesky solve: a random positive-definite block, every row
    /// held (nothing to solve), and blocks that are singular or not a number.
    #[test]
    fn solve_rows_solves_the_free_block_or_refuses() {
        let mut rng = Rng::new(80);
        let A = nalgebra::Matrix6::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let M = A * A.transpose() + nalgebra::Matrix6::identity();
        let b = Vector6::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let held = [false, true, false, false, true, false];
        let x = solve_rows(|r, c| M[(r, c)], &b, &held).unwrap();
        let free: Vec<usize> = (0..6).filter(|&k| !held[k]).collect();
        for &r in &free {
            let row: f64 = free.iter().map(|&c| M[(r, c)] * x[c]).sum();
            assert!((row - b[r]).abs() < 1e-12, "row {r}: {row} vs {}", b[r]);
        }
        assert!(held.iter().zip(x.iter()).all(|(&h, &x)| !h || x == 0.0));
        assert_eq!(
            solve_rows(|_, _| f64::NAN, &b, &[true; 6]),
            Some(Vector6::zeros())
        );
        assert_eq!(solve_rows(|_, _| 0.0, &b, &held), None);
        assert_eq!(solve_rows(|_, _| f64::NAN, &b, &held), None);
    }

    #[test]
    fn applies_to_floating_trees_only() {
        assert!(PrescribedTree::new(&random_tree(3, 4, false)).is_none());
        assert!(PrescribedTree::new(&random_tree(3, 4, true)).is_some());
    }
}
