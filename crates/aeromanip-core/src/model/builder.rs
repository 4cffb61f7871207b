//! Programmatic construction of a [`Model`], used by the URDF loader and to assemble a
//! vehicle body with an arm, or the decoupled model's sliding base.

use super::{Body, Frame, Joint, JointKind, JointLimits, Model, ModelError, STANDARD_GRAVITY_M_S2};
use crate::spatial::{Inertia, Transform};
use nalgebra::{SymmetricEigen, Vector3};

/// Builds a [`Model`] body by body, in topological order.
#[derive(Clone, Debug)]
pub struct ModelBuilder {
    name: String,
    bodies: Vec<Body>,
    joints: Vec<Joint>,
    frames: Vec<Frame>,
    gravity: Vector3<f64>,
}

impl ModelBuilder {
    /// An empty model named `name`, with standard gravity along −z.
    pub fn new(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            bodies: Vec::new(),
            joints: Vec::new(),
            frames: Vec::new(),
            gravity: Vector3::new(0.0, 0.0, -STANDARD_GRAVITY_M_S2),
        }
    }

    /// Sets the gravity acceleration in the world frame (m/s²).
    pub fn gravity(mut self, gravity: Vector3<f64>) -> Self {
        self.gravity = gravity;
        self
    }

    /// Number of bodies added so far.
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }

    /// Adds a body moved by `joint` relative to `parent` (`None`: the world) and returns
    /// its index. The joint's axis is normalised; a zero axis is an error.
    // One call names the body, its joint and the joint's placement and limits together.
    #[allow(clippy::too_many_arguments)]
    pub fn add_body(
        &mut self,
        body_name: &str,
        parent: Option<usize>,
        joint_name: &str,
        kind: JointKind,
        placement: Transform,
        inertia: Inertia,
        limits: JointLimits,
    ) -> Result<usize, ModelError> {
        if let Some(p) = parent {
            if p >= self.bodies.len() {
                return Err(ModelError::UnknownParent {
                    joint: joint_name.into(),
                    parent: p.to_string(),
                });
            }
        }
        if matches!(kind, JointKind::Free) && parent.is_some() {
            return Err(ModelError::FreeJointNotAtRoot {
                joint: joint_name.into(),
            });
        }
        if self.bodies.iter().any(|b| b.name == body_name) {
            return Err(ModelError::DuplicateName {
                kind: "body",
                name: body_name.into(),
                note: String::new(),
            });
        }
        check_link_name(body_name, self.frames.iter().any(|f| f.name == body_name))?;
        if let Some(first) = self.joints.iter().position(|j| j.name == joint_name) {
            // The URDF loader names a floating base's joint after its root link.
            let free = first == 0 && matches!(self.joints[0].kind, JointKind::Free);
            let note = match free {
                true => format!(
                    " (the floating base's free joint, named after its root link '{}')",
                    self.bodies[0].name
                ),
                false => String::new(),
            };
            return Err(ModelError::DuplicateName {
                kind: "joint",
                name: joint_name.into(),
                note,
            });
        }
        check_limits(joint_name, &limits)?;
        let kind = normalized_kind(joint_name, kind)?;
        let (q_index, v_index) = self
            .joints
            .last()
            .map_or((0, 0), |j| (j.q_index + j.nq(), j.v_index + j.nv()));
        self.joints.push(Joint::new(
            joint_name, kind, placement, q_index, v_index, limits,
        ));
        self.bodies.push(Body {
            name: body_name.into(),
            inertia,
            parent,
        });
        Ok(self.bodies.len() - 1)
    }

    /// Merges a rigidly attached inertia, given in a frame whose pose in the body is
    /// `X_BF`, into body `body`.
    pub fn merge_inertia(&mut self, body: usize, X_BF: &Transform, inertia: &Inertia) {
        let b = &mut self.bodies[body].inertia;
        *b = b.plus(&inertia.transformed(X_BF));
    }

    /// The frame named `name`, if added.
    pub fn frame(&self, name: &str) -> Option<&Frame> {
        self.frames.iter().find(|f| f.name == name)
    }

    /// Whether a body named `name` was added.
    pub fn has_body(&self, name: &str) -> bool {
        self.bodies.iter().any(|b| b.name == name)
    }

    /// The names of the frames added so far, in order.
    pub fn frame_names(&self) -> impl Iterator<Item = &str> {
        self.frames.iter().map(|f| f.name.as_str())
    }

    /// Adds an operational frame fixed to `body` at pose `X_BF`.
    pub fn add_frame(
        &mut self,
        name: &str,
        body: usize,
        X_BF: Transform,
    ) -> Result<usize, ModelError> {
        if self.frames.iter().any(|f| f.name == name) {
            return Err(ModelError::DuplicateName {
                kind: "frame",
                name: name.into(),
                note: String::new(),
            });
        }
        check_link_name(name, self.bodies.iter().any(|b| b.name == name))?;
        self.frames.push(Frame {
            name: name.into(),
            body,
            placement: X_BF,
        });
        Ok(self.frames.len() - 1)
    }

    /// Finishes the model. Every body must have a physical inertia (positive mass), except
    /// massless connectors that carry children (e.g. the carriage of a two-axis slider).
    pub fn build(self) -> Result<Model, ModelError> {
        let mut children = vec![Vec::new(); self.bodies.len()];
        for (i, b) in self.bodies.iter().enumerate() {
            if let Some(p) = b.parent {
                children[p].push(i);
            }
        }
        for (b, kids) in self.bodies.iter().zip(&children) {
            // A massless connector (a slider carriage) is fine if something hangs from it.
            let massless =
                b.inertia.mass == 0.0 && b.inertia.inertia_com == nalgebra::Matrix3::zeros();
            if !massless || kids.is_empty() {
                validate_inertia(&b.name, &b.inertia)?;
            }
        }
        let (nq, nv) = self
            .joints
            .last()
            .map_or((0, 0), |j| (j.q_index + j.nq(), j.v_index + j.nv()));
        let planar_axis = planar_axes(&self.bodies, &self.joints, &children);
        let floating_planar_chain = floating_planar_chain(&self.bodies, &self.joints, &planar_axis);
        let floating_planar_base =
            floating_planar_chain.is_some_and(|k| inertia_in_plane(&self.bodies[0].inertia, k));
        let only_free_joint_first = only_free_joint_first(&self.joints);
        Ok(Model {
            name: self.name,
            bodies: self.bodies,
            joints: self.joints,
            frames: self.frames,
            nq,
            nv,
            gravity: self.gravity,
            children,
            planar_axis,
            floating_planar_chain,
            floating_planar_base,
            only_free_joint_first,
        })
    }
}

/// [`Model::only_free_joint_first`]: joint 0 is free and no other joint is.
fn only_free_joint_first(joints: &[Joint]) -> bool {
    let free = |j: &Joint| matches!(j.kind, JointKind::Free);
    joints.first().is_some_and(free) && !joints[1..].iter().any(free)
}

/// [`Model::planar_axis`] of every body, leaves first (a parent precedes its children).
fn planar_axes(bodies: &[Body], joints: &[Joint], children: &[Vec<usize>]) -> Vec<Option<usize>> {
    let mut axes = vec![None; bodies.len()];
    for i in (0..bodies.len()).rev() {
        let (joint, inertia) = (&joints[i], &bodies[i].inertia);
        let k = match (&joint.kind, joint.subspace_index()) {
            (JointKind::Revolute { .. }, Some(k)) if joint.placement_unrotated() => k,
            _ => continue,
        };
        let in_plane = joint.placement.translation[k] == 0.0 && inertia_in_plane(inertia, k);
        if in_plane && children[i].iter().all(|&c| axes[c] == Some(k)) {
            axes[i] = Some(k);
        }
    }
    axes
}

/// True when `inertia` has its centre of mass in the plane normal to axis `k` and no
/// product of inertia between `k` and the plane. Exact zeros: the planar kernels drop
/// these terms, so "nearly planar" is not planar.
fn inertia_in_plane(inertia: &Inertia, k: usize) -> bool {
    let (k1, k2) = ((k + 1) % 3, (k + 2) % 3);
    inertia.com[k] == 0.0
        && [(k, k1), (k1, k), (k, k2), (k2, k)]
            .iter()
            .all(|&rc| inertia.inertia_com[rc] == 0.0)
}

/// [`Model::floating_planar_chain`]: a free root, then a chain whose first body (so all of
/// it) is planar; or a free body alone whose inertia is planar.
fn floating_planar_chain(
    bodies: &[Body],
    joints: &[Joint],
    planar_axis: &[Option<usize>],
) -> Option<usize> {
    let free_root = matches!(joints.first()?.kind, JointKind::Free) && bodies[0].parent.is_none();
    if free_root && bodies.len() == 1 {
        // A chain of no links: about the first axis the base's inertia is planar about.
        return (0..3).find(|&k| inertia_in_plane(&bodies[0].inertia, k));
    }
    let chain = bodies
        .iter()
        .enumerate()
        .skip(1)
        .all(|(i, b)| b.parent == Some(i - 1));
    (free_root && chain).then_some(*planar_axis.get(1)?)?
}

fn normalized_kind(joint: &str, kind: JointKind) -> Result<JointKind, ModelError> {
    let unit = |axis: Vector3<f64>| {
        let n = axis.norm();
        if !n.is_finite() {
            return Err(ModelError::NonFinite {
                element: format!("joint '{joint}'"),
                field: "axis".into(),
                value: n,
            });
        }
        if n < 1e-12 {
            return Err(ModelError::ZeroAxis {
                joint: joint.into(),
                axis: axis.into(),
            });
        }
        Ok(axis / n)
    };
    Ok(match kind {
        JointKind::Free => JointKind::Free,
        JointKind::Revolute { axis } => JointKind::Revolute { axis: unit(axis)? },
        JointKind::Prismatic { axis } => JointKind::Prismatic { axis: unit(axis)? },
    })
}

fn check_limits(joint: &str, l: &JointLimits) -> Result<(), ModelError> {
    for (field, value) in [
        ("lower", l.lower),
        ("upper", l.upper),
        ("effort", l.effort),
        ("velocity", l.velocity),
    ] {
        if value.is_nan() {
            return Err(ModelError::NonFinite {
                element: format!("joint '{joint}' limit"),
                field: field.into(),
                value,
            });
        }
    }
    for (field, value) in [("effort", l.effort), ("velocity", l.velocity)] {
        if value <= 0.0 {
            return Err(ModelError::NegativeLimit {
                joint: joint.into(),
                field,
                value,
            });
        }
    }
    if l.lower > l.upper {
        return Err(ModelError::InvalidLimits {
            joint: joint.into(),
            lower: l.lower,
            upper: l.upper,
        });
    }
    Ok(())
}

/// Checks that a body's inertia is physical: positive finite mass, finite centre of mass,
/// a symmetric positive definite rotational inertia whose principal moments satisfy the
/// triangle inequality (`I1 + I2 ≥ I3`).
pub(crate) fn validate_inertia(link: &str, inertia: &Inertia) -> Result<(), ModelError> {
    let m = inertia.mass;
    if !(m.is_finite() && m > 0.0) {
        return Err(ModelError::NonPositiveMass {
            link: link.into(),
            mass: m,
        });
    }
    let finite = inertia
        .com
        .iter()
        .chain(inertia.inertia_com.iter())
        .all(|x| x.is_finite());
    if !finite {
        return Err(ModelError::InvalidInertia {
            link: link.into(),
            reason: "non-finite entry".into(),
        });
    }
    let I = &inertia.inertia_com;
    let asym = (I - I.transpose()).abs().max();
    if asym > 1e-12 * (1.0 + I.abs().max()) {
        return Err(ModelError::InvalidInertia {
            link: link.into(),
            reason: format!("not symmetric ({I:?})"),
        });
    }
    let eig = SymmetricEigen::new(*I).eigenvalues;
    let (mut e0, mut e1, mut e2) = (eig[0], eig[1], eig[2]);
    if e0 > e1 {
        std::mem::swap(&mut e0, &mut e1);
    }
    if e1 > e2 {
        std::mem::swap(&mut e1, &mut e2);
    }
    if e0 > e1 {
        std::mem::swap(&mut e0, &mut e1);
    }
    if e0 <= 0.0 {
        return Err(ModelError::InvalidInertia {
            link: link.into(),
            reason: format!(
                "not positive definite: principal moments {e0:.6e}, {e1:.6e}, {e2:.6e} kg·m²"
            ),
        });
    }
    let tol = 1e-9 * e2;
    if e0 + e1 < e2 - tol {
        return Err(ModelError::InvalidInertia {
            link: link.into(),
            reason: format!(
                "principal moments {e0:.6e} + {e1:.6e} < {e2:.6e} kg·m² break the triangle inequality"
            ),
        });
    }
    Ok(())
}

/// The name of the world frame, which no body or frame may take: it roots every pose (and
/// a log's transform tree), and ROS gives a link of that name the same meaning.
pub const WORLD_FRAME: &str = "world";

/// Refuses a body or frame name that is the world frame's, or that the other kind of link
/// already has (`taken`): a body and a frame of one name would be two frames of one name
/// in a transform tree.
fn check_link_name(name: &str, taken: bool) -> Result<(), ModelError> {
    let why = match (name == WORLD_FRAME, taken) {
        (true, _) => "'world' names the world frame, as in ROS (rename the link)",
        (false, true) => {
            "the model it is attached to already has a link of that name (an arm's links \
             must not repeat the airframe's: rename it in the arm URDF)"
        }
        (false, false) => return Ok(()),
    };
    Err(ModelError::ReservedName {
        name: name.into(),
        why,
    })
}
