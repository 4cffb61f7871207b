//! The coupled model: UAV and arm as one floating-base multibody system.
//!
//! The arm either follows its trajectory exactly (hybrid dynamics: the base is free, the
//! joints prescribed — the paper's "prescribed motion") or is driven by a joint servo
//! whose torques are held between control samples (forward dynamics).
#![allow(non_snake_case)]

use super::rotors::RotorBank;
use crate::algorithms::{
    aba, hybrid_accelerations, reaction_wrench_on_parent, rnea, PrescribedTree,
};
use crate::data::Data;
use crate::integrator::{Dynamics, StepError};
use crate::model::Model;
use crate::spatial::Force;
use crate::trajectory::JointTrajectory;
use nalgebra::Vector3;

/// How the arm joints move.
#[derive(Clone, Debug)]
pub enum ArmDrive {
    /// The UAV carries no arm.
    None,
    /// Joints follow the trajectory exactly; the needed torques are an output. On the
    /// free base the dynamics read the joint motion from the trajectory at each
    /// evaluation's time ([`PrescribedTree`]); on the guide (stage A) from the state. The
    /// state's joint entries are integrated alongside and put back on the trajectory after
    /// each step, so the two agree on every state a simulation reaches.
    Prescribed(JointTrajectory),
    /// Joints are driven by torques held between control samples (`held_torque_n_m`).
    Servo {
        trajectory: JointTrajectory,
        held_torque_n_m: Vec<f64>,
    },
}

impl ArmDrive {
    /// The reference trajectory, if the UAV has an arm.
    pub fn trajectory(&self) -> Option<&JointTrajectory> {
        match self {
            ArmDrive::None => None,
            ArmDrive::Prescribed(t) | ArmDrive::Servo { trajectory: t, .. } => Some(t),
        }
    }
}

/// How the UAV base moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseMotion {
    /// Free flight under the rotor wrench: the coupled model.
    Free,
    /// Stage A of the paper's decoupled model: the base slides freely on a horizontal
    /// guide (world x and y), cannot rotate or move vertically, and feels no rotor wrench.
    HorizontalSlide,
}

/// Plant of the coupled model, as an RK4 [`Dynamics`]. State: `q` and `v` of the model
/// (base first, then arm joints), `x` the rotor speeds.
#[derive(Clone, Debug)]
pub struct CoupledPlant {
    /// Model without payload, and with the payload merged into the gripper link
    /// (crate-visible: the plant's caches are built for them, see [`CoupledPlant::model`]).
    pub(crate) models: [Model; 2],
    /// Index into `models` of the active one (1 while the payload is held).
    pub active: usize,
    /// Workspace (same layout for both models).
    pub data: Data,
    /// The rotors.
    pub rotors: RotorBank,
    /// The arm's motion (crate-visible only: a prescribed trajectory's last sample is
    /// cached, see [`CoupledPlant::arm`]).
    pub(crate) arm: ArmDrive,
    /// How the base moves (crate-visible: fixed at construction, see
    /// [`CoupledPlant::base`]).
    pub(crate) base: BaseMotion,
    prescribed: Vec<bool>,
    tau: Vec<f64>,
    accel: Vec<f64>,
    arm_q: Vec<f64>,
    arm_v: Vec<f64>,
    scratch_dv: Vec<f64>,
    scratch_dx: Vec<f64>,
    /// Time (as bits) of the prescribed sample in `arm_q`, `arm_v`, `accel[6..]`: RK4's
    /// second and third stages share a time, and a step's end is the next step's start,
    /// so a step samples twice.
    arm_sampled_at: u64,
    /// For a prescribed arm on the free base: the system's terms at the joint motion of
    /// `tree_at` (time bits, active model), see [`PrescribedTree`].
    tree: Option<Box<PrescribedTree>>,
    tree_at: (u64, usize),
    /// Joint motion in the model's `q`, `v` layouts, for [`PrescribedTree::update`].
    tree_q: Vec<f64>,
    tree_v: Vec<f64>,
}

impl CoupledPlant {
    /// A plant over `models` (without, with payload), rotors and arm drive.
    pub fn new(models: [Model; 2], rotors: RotorBank, arm: ArmDrive, base: BaseMotion) -> Self {
        let model = &models[0];
        let nv = model.nv;
        let arm_prescribed = matches!(arm, ArmDrive::Prescribed(_));
        // On the guide, rotation (v[0..3]) and vertical motion (v[5]) are held at zero:
        // prescribed with zero acceleration. The base starts at rest and level.
        let slide = base == BaseMotion::HorizontalSlide;
        let prescribed = (0..nv)
            .map(|k| {
                if k < 6 {
                    slide && !(k == 3 || k == 4)
                } else {
                    arm_prescribed
                }
            })
            .collect();
        let na = nv - 6;
        let tree = (arm_prescribed && !slide)
            .then(|| PrescribedTree::new(model).map(Box::new))
            .flatten();
        Self {
            tree,
            tree_at: (f64::NAN.to_bits(), 0),
            tree_q: model.neutral_configuration(),
            tree_v: vec![0.0; nv],
            data: Data::new(model),
            prescribed,
            tau: vec![0.0; nv],
            accel: vec![0.0; nv],
            arm_q: vec![0.0; na],
            arm_v: vec![0.0; na],
            scratch_dv: vec![0.0; nv],
            scratch_dx: vec![0.0; rotors.count()],
            arm_sampled_at: f64::NAN.to_bits(),
            models,
            active: 0,
            rotors,
            arm,
            base,
        }
    }

    /// How the arm moves.
    pub fn arm(&self) -> &ArmDrive {
        &self.arm
    }

    /// How the base moves.
    pub fn base(&self) -> BaseMotion {
        self.base
    }

    /// The models without and with the payload.
    pub fn models(&self) -> &[Model; 2] {
        &self.models
    }

    /// Samples the prescribed trajectory at `t` into `arm_q`, `arm_v` and `accel[6..]`,
    /// unless that sample is already there.
    fn sample_prescribed(&mut self, t: f64) {
        if let ArmDrive::Prescribed(traj) = &self.arm {
            if t.to_bits() != self.arm_sampled_at {
                traj.sample(t, &mut self.arm_q, &mut self.arm_v, &mut self.accel[6..]);
                self.arm_sampled_at = t.to_bits();
            }
        }
    }

    /// The active model.
    pub fn model(&self) -> &Model {
        &self.models[self.active]
    }

    /// Number of arm joints.
    pub fn arm_joint_count(&self) -> usize {
        self.models[0].nv - 6
    }

    /// Puts the arm joints exactly on their trajectory at time `t` (prescribed drive only),
    /// removing the integrator's round-off drift from the prescribed motion.
    pub fn snap_arm_to_trajectory(&mut self, t: f64, q: &mut [f64], v: &mut [f64]) {
        if let ArmDrive::Prescribed(_) = &self.arm {
            self.sample_prescribed(t);
            q[7..].copy_from_slice(&self.arm_q);
            v[6..].copy_from_slice(&self.arm_v);
        }
    }

    /// The base acceleration of a prescribed arm on the free base by the arm's terms at
    /// `t` (updated once per time; the rotor wrench is already in `self.tau`).
    fn evaluate_prescribed_tree(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        dv: &mut [f64],
    ) -> Result<(), StepError> {
        let tree = self.tree.as_mut().expect("checked by the caller");
        let model = &self.models[self.active];
        if self.tree_at != (t.to_bits(), self.active) {
            self.tree_q[7..].copy_from_slice(&self.arm_q);
            self.tree_v[6..].copy_from_slice(&self.arm_v);
            tree.update(model, &self.tree_q, &self.tree_v, &self.accel);
            self.tree_at = (t.to_bits(), self.active);
        }
        let a = tree
            .base_acceleration(model, q, v, &self.tau, &self.data.f_ext)
            .ok_or_else(|| StepError::Dynamics {
                time_s: t,
                reason: "singular mass matrix".into(),
            })?;
        a.write_to(&mut dv[..6]);
        dv[6..].copy_from_slice(&self.accel[6..]);
        Ok(())
    }

    /// Evaluates the dynamics at `(t, q, v, x)`, then the joint torques and the wrench
    /// the arm exerts on the UAV body (body axes, about its CoM). Returns the wrench;
    /// the torques are in `joint_torques_out`.
    pub fn arm_reaction(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        x: &[f64],
        joint_torques_out: &mut [f64],
    ) -> Result<Force, StepError> {
        let mut dv = std::mem::take(&mut self.scratch_dv);
        let mut dx = std::mem::take(&mut self.scratch_dx);
        let evaluated = self.evaluate(t, q, v, x, &mut dv, &mut dx);
        let model = &self.models[self.active];
        let tau = rnea(model, &mut self.data, q, v, &dv);
        joint_torques_out.copy_from_slice(&tau.as_slice()[6..]);
        let mut w = Force::zero();
        for &child in model.children(0) {
            w += reaction_wrench_on_parent(model, &self.data, child);
        }
        self.scratch_dv = dv;
        self.scratch_dx = dx;
        evaluated.map(|_| w)
    }
}

impl Dynamics for CoupledPlant {
    fn evaluate(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        x: &[f64],
        dv: &mut [f64],
        dx: &mut [f64],
    ) -> Result<(), StepError> {
        let w_B = Vector3::new(v[0], v[1], v[2]);
        let wrench = self.rotors.evaluate(x, dx, &w_B);
        if self.base == BaseMotion::Free {
            self.tau[..3].copy_from_slice(wrench.torque_B.as_slice());
            self.tau[3..6].copy_from_slice(wrench.force_B.as_slice());
        }
        self.sample_prescribed(t);
        if self.tree.is_some() {
            return self.evaluate_prescribed_tree(t, q, v, dv);
        }
        let model = &self.models[self.active];
        let solved = match &self.arm {
            ArmDrive::None => aba(model, &mut self.data, q, v, &self.tau).is_some(),
            ArmDrive::Prescribed(_) => hybrid_accelerations(
                model,
                &mut self.data,
                q,
                v,
                &self.tau,
                &self.accel,
                &self.prescribed,
            )
            .is_some(),
            ArmDrive::Servo {
                held_torque_n_m, ..
            } if self.base == BaseMotion::Free => {
                self.tau[6..].copy_from_slice(held_torque_n_m);
                aba(model, &mut self.data, q, v, &self.tau).is_some()
            }
            ArmDrive::Servo {
                held_torque_n_m, ..
            } => {
                // On the guide the base dofs are prescribed: hybrid with free arm joints.
                self.tau[6..].copy_from_slice(held_torque_n_m);
                hybrid_accelerations(
                    model,
                    &mut self.data,
                    q,
                    v,
                    &self.tau,
                    &self.accel,
                    &self.prescribed,
                )
                .is_some()
            }
        };
        if !solved {
            return Err(StepError::Dynamics {
                time_s: t,
                reason: "singular mass matrix".into(),
            });
        }
        dv.copy_from_slice(self.data.ddq.as_slice());
        Ok(())
    }
}
