//! The immutable multibody [`Model`]: bodies in topological order, the joint that moves
//! each of them, operational frames, and the layout of `q` and `v`.
//!
//! Configuration layout: a free (floating-base) joint takes 7 entries of `q`,
//! `[p_WB (3), quat_WB (x, y, z, w)]`, and 6 of `v`, the spatial velocity of B expressed
//! in B, angular first: `[ω_B (3), v_Bo_B (3)]`. Revolute and prismatic joints take one
//! entry of each. Fixed joints are merged into their parent body when a model is built.
#![allow(non_snake_case)]

mod builder;
mod error;
pub mod joint;
mod urdf;
mod visual;

pub use builder::{ModelBuilder, WORLD_FRAME};
pub use error::ModelError;
pub use joint::{Joint, JointKind, JointLimits};
pub use urdf::{BaseKind, UrdfSource};
pub use visual::{LinkVisual, VisualShape};

use crate::spatial::{Inertia, Transform};
use nalgebra::Vector3;

/// Standard gravity (m/s²); the world z axis points up.
pub const STANDARD_GRAVITY_M_S2: f64 = 9.81;

/// A rigid body of the model: one moving link with every link fixed to it merged in.
///
/// Built by [`ModelBuilder`]; read through [`Model::bodies`]. The builder classifies the
/// structure the algorithms branch on from the bodies' inertias ([`Model::planar_axis`]),
/// so a built model hands out its bodies and joints for reading only: to change one, build
/// a new model (a payload is merged by the builder, see `sim::assembly::coupled_model`).
#[derive(Clone, Debug)]
pub struct Body {
    /// Name of the body's link (the moving link of the merged group).
    pub name: String,
    /// Spatial inertia about the body origin, in body axes.
    pub inertia: Inertia,
    /// Index of the parent body; `None` when the body's joint connects it to the world.
    pub parent: Option<usize>,
}

/// An operational frame rigidly attached to a body (a merged fixed link, a tool tip).
#[derive(Clone, Debug)]
pub struct Frame {
    /// Name of the frame (the URDF link name for merged links).
    pub name: String,
    /// Index of the body it is fixed to.
    pub body: usize,
    /// Pose of the frame in the body, `X_BF`.
    pub placement: Transform,
}

/// Immutable description of a multibody system. Build it with [`ModelBuilder`] or
/// [`Model::from_urdf_file`]; pair it with a [`crate::data::Data`] workspace. Its bodies,
/// joints, frames and sizes are read through methods ([`Model::bodies`], …): the builder
/// derives what the algorithms branch on from them, which a change in place would leave
/// stale. `name` and `gravity` may be set.
///
/// ```
/// fn total(model: &aeromanip_core::model::Model) -> f64 {
///     model.bodies().iter().map(|b| b.inertia.mass).sum()
/// }
/// ```
///
/// A body changed in place would not be reclassified, so it does not compile:
///
/// ```compile_fail,E0616
/// fn heavier(model: &mut aeromanip_core::model::Model) {
///     model.bodies[0].inertia.mass *= 2.0;
/// }
/// ```
#[derive(Clone, Debug)]
pub struct Model {
    /// Name of the model (the URDF robot name, or the builder's).
    pub name: String,
    /// Bodies in topological order: a parent always precedes its children.
    pub(crate) bodies: Vec<Body>,
    /// `joints[i]` moves `bodies[i]` relative to its parent (or the world).
    pub(crate) joints: Vec<Joint>,
    /// Operational frames.
    pub(crate) frames: Vec<Frame>,
    /// Number of configuration coordinates.
    pub(crate) nq: usize,
    /// Number of velocity coordinates (degrees of freedom).
    pub(crate) nv: usize,
    /// Gravity acceleration in the world frame (m/s²), `(0, 0, −9.81)` by default.
    pub gravity: Vector3<f64>,
    /// Children of each body, for subtree walks.
    children: Vec<Vec<usize>>,
    /// [`Model::planar_axis`] of each body, classified by the builder.
    planar_axis: Vec<Option<usize>>,
    /// [`Model::floating_planar_chain`], classified by the builder.
    floating_planar_chain: Option<usize>,
    /// [`Model::floating_planar_base`], classified by the builder.
    floating_planar_base: bool,
    /// [`Model::only_free_joint_first`], classified by the builder.
    only_free_joint_first: bool,
}

impl Model {
    /// Bodies in topological order: a parent always precedes its children.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// `joints()[i]` moves `bodies()[i]` relative to its parent (or the world).
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// A warning for each revolute joint whose limits reach past a full turn: a URDF's
    /// are radians, so degrees were likely written (a scenario's run warns of them too).
    pub fn limits_past_a_turn(&self) -> Vec<String> {
        self.joints.iter().filter_map(limits_past_a_turn).collect()
    }

    /// Operational frames.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Number of configuration coordinates.
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of velocity coordinates (degrees of freedom).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Number of bodies.
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }

    /// Index of the body named `name`.
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Index of the joint named `name`.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Index of the frame named `name`.
    pub fn frame_index(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Children of body `i`.
    pub fn children(&self, i: usize) -> &[usize] {
        &self.children[i]
    }

    /// The coordinate axis `k` when body `i` and its subtree move in the plane normal to
    /// axis `k` of body `i`'s frame, whatever the joint angles: joint `i` and every joint
    /// below it are revolute about axis `k` of their frames, with unrotated placements
    /// offset in that plane (no component along `k`), and every body's centre of mass lies
    /// in the plane with no product of inertia between axis `k` and the plane. A planar
    /// arm, such as both of the paper's. Then the subtree's articulated inertia never
    /// couples the in-plane motion (rotation about `k`, translation in the plane) with the
    /// out-of-plane motion, and `aba` skips the coupling terms, which are exactly zero.
    pub fn planar_axis(&self, i: usize) -> Option<usize> {
        self.planar_axis[i]
    }

    /// The axis `k` when the model is a floating base carrying one planar chain: body 0 is
    /// the only root, on a free joint, each other body `i` hangs from body `i − 1`, and
    /// body 1 (so the whole chain) is planar about axis `k` ([`Model::planar_axis`]). The
    /// paper's UAV with either arm. `aba` then runs a dedicated form of its passes that
    /// keeps the chain's articulated inertias as their two 3×3 blocks. A free body alone
    /// is a chain of no links when its inertia is planar about some axis `k` (the first,
    /// of x, y, z), as [`Model::floating_planar_base`] says: the UAV without an arm.
    pub fn floating_planar_chain(&self) -> Option<usize> {
        self.floating_planar_chain
    }

    /// True when the base of a floating planar chain ([`Model::floating_planar_chain`],
    /// axis `k`) has its centre of mass in the chain's plane and no product of inertia
    /// between axis `k` and the plane, as the paper's UAV: the base's articulated inertia
    /// then never couples in-plane and out-of-plane motion either, and `aba` solves two
    /// 3×3 systems for the base's acceleration instead of one 6×6.
    pub fn floating_planar_base(&self) -> bool {
        self.floating_planar_base
    }

    /// True when joint 0 is free and no other joint is: every model with a floating base
    /// and one root, the paper's UAV with or without an arm. The layout is then fixed,
    /// `q = [base (7), one per other joint]` and `v = [base (6), one per other joint]`,
    /// and the integrator's retraction and tangent rate take it without a walk over the
    /// joints.
    pub(crate) fn only_free_joint_first(&self) -> bool {
        self.only_free_joint_first
    }

    /// This model with no body classified planar and no floating planar chain: `aba` then
    /// takes its general kernels everywhere (the reference of the planar kernels' tests).
    #[cfg(test)]
    pub(crate) fn without_planar_kernels(self) -> Model {
        let mut model = self.without_floating_planar_chain();
        model.planar_axis.fill(None);
        model
    }

    /// This model with its planar subtrees but no floating planar chain: `aba` takes its
    /// tree passes with the planar kernel (a reference of the chain's tests).
    #[cfg(test)]
    pub(crate) fn without_floating_planar_chain(mut self) -> Model {
        self.floating_planar_chain = None;
        self.floating_planar_base = false;
        self
    }

    /// This model with its layout walked joint by joint in the integrator (the reference
    /// of [`Model::only_free_joint_first`]'s tests).
    #[cfg(test)]
    pub(crate) fn without_fixed_layout(mut self) -> Model {
        self.only_free_joint_first = false;
        self
    }

    /// This model with its floating planar chain but the base solved as a general 6×6
    /// system (a reference of the planar base's tests).
    #[cfg(test)]
    pub(crate) fn without_floating_planar_base(mut self) -> Model {
        self.floating_planar_base = false;
        self
    }

    /// True when body `j` is `i` or one of its descendants.
    pub fn is_in_subtree(&self, i: usize, mut j: usize) -> bool {
        loop {
            if j == i {
                return true;
            }
            match self.bodies[j].parent {
                Some(p) => j = p,
                None => return false,
            }
        }
    }

    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.mass).sum()
    }

    /// True when the first joint is a free (floating-base) joint.
    pub fn has_floating_base(&self) -> bool {
        matches!(self.joints.first().map(|j| &j.kind), Some(JointKind::Free))
    }

    /// The neutral configuration: identity base pose, zero joint angles.
    pub fn neutral_configuration(&self) -> Vec<f64> {
        let mut q = vec![0.0; self.nq];
        for j in &self.joints {
            if let JointKind::Free = j.kind {
                q[j.q_index + 6] = 1.0;
            }
        }
        q
    }

    /// A name for each configuration coordinate: a free joint's `name.x`, `.y`, `.z` (its
    /// position) and `.qx`, `.qy`, `.qz`, `.qw` (its quaternion), another joint's name.
    pub fn configuration_names(&self) -> Vec<String> {
        self.coordinate_names(&["x", "y", "z", "qx", "qy", "qz", "qw"])
    }

    /// Names of the velocity coordinates, one per entry of `v` (e.g. `base.wx`, `joint1`).
    pub fn velocity_names(&self) -> Vec<String> {
        self.coordinate_names(&["wx", "wy", "wz", "vx", "vy", "vz"])
    }

    /// A free joint's name with each of `free_parts`, another joint's name alone (it has
    /// one coordinate).
    fn coordinate_names(&self, free_parts: &[&str]) -> Vec<String> {
        let mut names = Vec::new();
        for j in &self.joints {
            match j.kind {
                JointKind::Free => {
                    names.extend(free_parts.iter().map(|c| format!("{}.{c}", j.name)));
                }
                _ => names.push(j.name.clone()),
            }
        }
        names
    }

    /// Checks that `q` and `v` have the model's sizes and finite entries, and that every
    /// free joint's quaternion is unit to within 1e-6.
    pub fn check_state(&self, q: &[f64], v: &[f64]) -> Result<(), ModelError> {
        check_vector("q", q, self.nq)?;
        check_vector("v", v, self.nv)?;
        for j in &self.joints {
            if let JointKind::Free = j.kind {
                let quat = &q[j.q_index + 3..j.q_index + 7];
                let norm = quat.iter().map(|x| x * x).sum::<f64>().sqrt();
                if (norm - 1.0).abs() > 1e-6 {
                    return Err(ModelError::InvalidState {
                        field: format!("q (quaternion of joint '{}')", j.name),
                        reason: format!("norm {norm} is not 1"),
                    });
                }
            }
        }
        Ok(())
    }
}

/// Checks a vector's length and that its entries are finite.
pub(crate) fn check_vector(field: &str, x: &[f64], expected: usize) -> Result<(), ModelError> {
    if x.len() != expected {
        return Err(ModelError::InvalidState {
            field: field.to_string(),
            reason: format!("length {} but the model needs {expected}", x.len()),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(ModelError::InvalidState {
            field: format!("{field}[{i}]"),
            reason: format!("value {} is not finite", x[i]),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests;

/// [`Model::limits_past_a_turn`] of one joint.
fn limits_past_a_turn(joint: &Joint) -> Option<String> {
    let l = &joint.limits;
    // A percent past a turn: a limit of 2π written to four decimals (6.2832) is a turn.
    let finite_past = |x: f64| x.is_finite() && x.abs() > std::f64::consts::TAU * 1.01;
    let revolute = matches!(joint.kind, JointKind::Revolute { .. });
    (revolute && (finite_past(l.lower) || finite_past(l.upper))).then(|| {
        format!(
            "joint '{}' has limits [{:.1}°, {:.1}°], past a full turn: a URDF gives them in \
             radians (were degrees written?)",
            joint.name,
            l.lower.to_degrees(),
            l.upper.to_degrees()
        )
    })
}
