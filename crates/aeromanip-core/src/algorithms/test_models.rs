//! Models and random states shared by the algorithm tests.
#![allow(non_snake_case)]

use crate::data::Data;
use crate::model::{BaseKind, JointKind, JointLimits, Model, ModelBuilder, UrdfSource};
use crate::spatial::{axis_angle_matrix, Force, Inertia, Transform};
use nalgebra::{Matrix3, Vector3};

/// Deterministic splitmix64 generator: seeded tests without a dependency.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn vector3(&mut self, r: f64) -> Vector3<f64> {
        Vector3::new(
            self.uniform(-r, r),
            self.uniform(-r, r),
            self.uniform(-r, r),
        )
    }
    pub fn unit3(&mut self) -> Vector3<f64> {
        loop {
            let v = self.vector3(1.0);
            if v.norm() > 0.1 {
                return v.normalize();
            }
        }
    }
}

pub fn asset(path: &str) -> String {
    format!("{}/../../assets/{path}", env!("CARGO_MANIFEST_DIR"))
}

/// A physical random inertia: principal moments satisfying the triangle inequality, in a
/// random orientation, about a random centre of mass.
pub fn random_inertia(rng: &mut Rng) -> Inertia {
    let mass = rng.uniform(0.2, 3.0);
    let (a, b) = (rng.uniform(0.01, 0.2), rng.uniform(0.01, 0.2));
    let c = rng.uniform((a - b).abs() + 1e-3, a + b);
    let R = axis_angle_matrix(&rng.unit3(), rng.uniform(0.0, 3.0));
    let I = R * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * R.transpose();
    Inertia::new(mass, rng.vector3(0.3), I)
}

/// [`random_inertia`] of a body moving in the plane normal to axis `k`: centre of mass in
/// the plane, principal axes turned about `k` only (no product of inertia with `k`).
pub fn random_planar_inertia(rng: &mut Rng, k: usize) -> Inertia {
    let mass = rng.uniform(0.2, 3.0);
    let (a, b) = (rng.uniform(0.01, 0.2), rng.uniform(0.01, 0.2));
    let c = rng.uniform((a - b).abs() + 1e-3, a + b);
    let R = crate::spatial::coordinate_rotation(k, 0.3f64.cos(), 0.3f64.sin());
    let I = R * Matrix3::from_diagonal(&Vector3::new(a, b, c)) * R.transpose();
    let mut com = rng.vector3(0.3);
    com[k] = 0.0;
    Inertia::new(mass, com, I)
}

/// A random tree of `n` bodies whose joints are all revolute about coordinate axis `k`
/// with unrotated placements in the plane normal to it, and bodies from
/// [`random_planar_inertia`]: planar about `k` ([`Model::planar_axis`]) except for about
/// half of the joints at the roots of the arms, offset along `k`; on a floating base with a
/// general inertia when `floating`.
pub fn random_planar_tree(seed: u64, n: usize, floating: bool, k: usize) -> Model {
    random_planar_tree_with(seed, n, floating, |_| (k, false))
}

/// A random tree like [`random_planar_tree`] in which a joint turns about another axis
/// (one in five) and a body's centre of mass leaves the plane (one in eight): planar
/// subtrees under bodies that are not, planar bodies with a child that is not.
pub fn random_mixed_planar_tree(seed: u64, n: usize, floating: bool) -> Model {
    random_planar_tree_with(seed, n, floating, |rng| {
        let k = if rng.uniform(0.0, 1.0) < 0.8 {
            0
        } else {
            1 + (rng.next_u64() % 2) as usize
        };
        (k, rng.uniform(0.0, 1.0) < 0.125)
    })
}

/// The trees of [`random_planar_tree`], each joint's axis and whether its body's centre of
/// mass is off its plane drawn by `draw`.
fn random_planar_tree_with(
    seed: u64,
    n: usize,
    floating: bool,
    mut draw: impl FnMut(&mut Rng) -> (usize, bool),
) -> Model {
    let mut rng = Rng::new(seed);
    let (mut b, first) = builder_with_base(format!("random_planar{seed}"), floating, &mut rng);
    for i in first..n {
        let parent = (i > 0).then(|| (rng.next_u64() % i as u64) as usize);
        let (k, off_plane) = draw(&mut rng);
        let mut axis = Vector3::zeros();
        axis[k] = 1.0;
        let mut offset = rng.vector3(0.5);
        // Half of the arms' roots (on the world or the base) are offset along `k`: their
        // joints are not planar, the subtrees below them are.
        if parent.is_some_and(|p| p >= first) || rng.uniform(0.0, 1.0) < 0.5 {
            offset[k] = 0.0;
        }
        let mut inertia = random_planar_inertia(&mut rng, k);
        if off_plane {
            inertia.com[k] = 0.05;
        }
        add_revolute(&mut b, i, parent, axis, offset, inertia);
    }
    b.build().unwrap()
}

/// A floating base carrying a chain of `links` bodies, each on a revolute joint about
/// coordinate axis `k` with an unrotated placement in the plane normal to it, bodies from
/// [`random_planar_inertia`]: a [`Model::floating_planar_chain`].
pub fn random_planar_chain(seed: u64, links: usize, k: usize) -> Model {
    random_planar_chain_with(seed, links, k, random_inertia)
}

/// [`random_planar_chain`] whose base's inertia is planar about `k` too
/// ([`random_planar_inertia`]): a [`Model::floating_planar_base`].
pub fn random_planar_chain_on_planar_base(seed: u64, links: usize, k: usize) -> Model {
    random_planar_chain_with(seed, links, k, |rng| random_planar_inertia(rng, k))
}

fn random_planar_chain_with(
    seed: u64,
    links: usize,
    k: usize,
    base_inertia: impl Fn(&mut Rng) -> Inertia,
) -> Model {
    let mut rng = Rng::new(seed);
    let mut b = ModelBuilder::new(format!("random_chain{seed}"));
    let base = base_inertia(&mut rng);
    let (free, limits) = (JointKind::Free, JointLimits::unlimited());
    b.add_body(
        "base",
        None,
        "base_free",
        free,
        Transform::identity(),
        base,
        limits,
    )
    .unwrap();
    for i in 1..=links {
        let mut axis = Vector3::zeros();
        axis[k] = 1.0;
        let mut offset = rng.vector3(0.5);
        offset[k] = 0.0;
        let inertia = random_planar_inertia(&mut rng, k);
        add_revolute(&mut b, i, Some(i - 1), axis, offset, inertia);
    }
    b.build().unwrap()
}

/// A random state of `model`, joint forces in [−3, 3] and external wrenches on every
/// body, the same wrenches set in both `a` and `b` (two workspaces whose passes are
/// compared).
pub fn random_inputs(
    model: &Model,
    rng: &mut Rng,
    a: &mut Data,
    b: &mut Data,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let (q, v, _) = random_state(model, rng);
    let tau = (0..model.nv).map(|_| rng.uniform(-3.0, 3.0)).collect();
    for (x, y) in a.f_ext.iter_mut().zip(b.f_ext.iter_mut()) {
        *x = Force::new(rng.vector3(1.0), rng.vector3(5.0));
        *y = *x;
    }
    (q, v, tau)
}

/// A random tree of `n` bodies on a floating base (or hanging from the world).
pub fn random_tree(seed: u64, n: usize, floating: bool) -> Model {
    random_tree_with(format!("random{seed}"), seed, n, floating, |rng| {
        let axis = rng.unit3();
        let kind = if rng.uniform(0.0, 1.0) < 0.75 {
            JointKind::Revolute { axis }
        } else {
            JointKind::Prismatic { axis }
        };
        let placement = Transform::new(
            axis_angle_matrix(&rng.unit3(), rng.uniform(0.0, 3.0)),
            rng.vector3(0.5),
        );
        (kind, placement)
    })
}

/// A random tree like [`random_tree`] whose joints mostly take the specialised paths:
/// revolute about a coordinate axis with an unrotated placement (the axis kernels of
/// `aba` and `hybrid_dynamics`), mixed with prismatic joints along coordinate axes and
/// general revolute joints, so that every path hands inertias to every other.
pub fn random_axis_tree(seed: u64, n: usize, floating: bool) -> Model {
    random_tree_with(format!("random_axis{seed}"), seed, n, floating, |rng| {
        let mut axis = Vector3::zeros();
        axis[(rng.next_u64() % 3) as usize] = 1.0;
        let pick = rng.uniform(0.0, 1.0);
        let kind = if pick < 0.7 {
            JointKind::Revolute { axis }
        } else if pick < 0.85 {
            JointKind::Prismatic { axis }
        } else {
            JointKind::Revolute { axis: rng.unit3() }
        };
        let rotation = if rng.uniform(0.0, 1.0) < 0.8 {
            Matrix3::identity()
        } else {
            axis_angle_matrix(&rng.unit3(), rng.uniform(0.0, 3.0))
        };
        (kind, Transform::new(rotation, rng.vector3(0.5)))
    })
}

/// A tree of `n` random bodies, each on a random earlier parent, whose joints (kind and
/// placement) `joint` draws.
fn random_tree_with(
    name: String,
    seed: u64,
    n: usize,
    floating: bool,
    mut joint: impl FnMut(&mut Rng) -> (JointKind, Transform),
) -> Model {
    let mut rng = Rng::new(seed);
    let (mut b, first) = builder_with_base(name, floating, &mut rng);
    for i in first..n {
        let parent = if i == 0 {
            None
        } else {
            Some((rng.next_u64() % i as u64) as usize)
        };
        let (kind, placement) = joint(&mut rng);
        let inertia = random_inertia(&mut rng);
        b.add_body(
            &format!("b{i}"),
            parent,
            &format!("j{i}"),
            kind,
            placement,
            inertia,
            JointLimits::unlimited(),
        )
        .unwrap();
    }
    b.build().unwrap()
}

/// A builder for model `name` holding a floating base of random inertia when `floating`,
/// and the index of the first body to add after it.
pub fn builder_with_base(name: String, floating: bool, rng: &mut Rng) -> (ModelBuilder, usize) {
    let mut b = ModelBuilder::new(name);
    if !floating {
        return (b, 0);
    }
    b.add_body(
        "base",
        None,
        "base_free",
        JointKind::Free,
        Transform::identity(),
        random_inertia(rng),
        JointLimits::unlimited(),
    )
    .unwrap();
    (b, 1)
}

/// Adds body `b{i}` on revolute joint `j{i}` about `axis`, its frame unrotated at
/// `offset` in `parent` (or the world).
pub fn add_revolute(
    b: &mut ModelBuilder,
    i: usize,
    parent: Option<usize>,
    axis: Vector3<f64>,
    offset: Vector3<f64>,
    inertia: Inertia,
) {
    b.add_body(
        &format!("b{i}"),
        parent,
        &format!("j{i}"),
        JointKind::Revolute { axis },
        Transform::from_translation(offset),
        inertia,
        JointLimits::unlimited(),
    )
    .unwrap();
}

/// The S1000 airframe with an arm URDF mounted 0.12 m below its CoM.
pub fn s1000_with_arm(arm: &str) -> Model {
    let body = UrdfSource::from_file(asset("urdf/s1000_body.urdf")).unwrap();
    let mut b = ModelBuilder::from_urdf(&body, BaseKind::Floating).unwrap();
    let arm = UrdfSource::from_file(asset(arm)).unwrap();
    b.attach_urdf(
        &arm,
        0,
        Transform::from_translation(Vector3::new(0.0, 0.0, -0.12)),
    )
    .unwrap();
    b.build().unwrap()
}

/// The S1000 without an arm.
pub fn s1000_alone() -> Model {
    let body = UrdfSource::from_file(asset("urdf/s1000_body.urdf")).unwrap();
    ModelBuilder::from_urdf(&body, BaseKind::Floating)
        .unwrap()
        .build()
        .unwrap()
}

pub fn s1000_arm3() -> Model {
    s1000_with_arm("urdf/arm_3dof.urdf")
}

/// A random state `(q, v, a)` for `model`, quaternions unit.
pub fn random_state(model: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut q: Vec<f64> = (0..model.nq).map(|_| rng.uniform(-1.5, 1.5)).collect();
    for j in &model.joints {
        if let JointKind::Free = j.kind {
            let quat = nalgebra::Vector4::new(
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1.0, 1.0),
            )
            .normalize();
            q[j.q_index + 3..j.q_index + 7].copy_from_slice(quat.as_slice());
        }
    }
    let v = (0..model.nv).map(|_| rng.uniform(-2.0, 2.0)).collect();
    let a = (0..model.nv).map(|_| rng.uniform(-2.0, 2.0)).collect();
    (q, v, a)
}
