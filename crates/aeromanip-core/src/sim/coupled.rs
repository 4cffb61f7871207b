//! The coupled model: UAV and arm as one floating-base multibody system.
//!
//! The arm either follows its trajectory exactly (hybrid dynamics: the base is free, the
//! joints prescribed — the paper's "prescribed motion") or is driven by a joint servo
//! whose torques are held between control samples (forward dynamics).
#![allow(non_snake_case)]

use super::rotors::RotorBank;
use crate::algorithms::{
    aba_joint_accelerations, hybrid_accelerations, reaction_wrench_on_parent, rnea, BaseConstraint,
    PrescribedTree,
};
use crate::data::Data;
use crate::integrator::{Dynamics, StepError};
use crate::model::joint::quaternion_to_matrix;
use crate::model::Model;
use crate::spatial::Force;
use crate::trajectory::JointTrajectory;
use nalgebra::Vector3;

/// How the arm joints move.
#[derive(Clone, Debug)]
pub enum ArmDrive {
    /// The UAV carries no arm.
    None,
    /// Joints follow the trajectory exactly; the needed torques are an output. The
    /// dynamics read the joint motion from the trajectory at each evaluation's time
    /// ([`PrescribedTree`]; the joint torques, by RNEA, from the state). The state's joint
    /// entries are integrated alongside and put back on the trajectory after each step, so
    /// the two agree on every state a simulation reaches.
    Prescribed(JointTrajectory),
    /// Joints are driven by torques held between control samples (`held_torque_n_m`),
    /// and stopped at their position limits (`stops`, one per joint).
    Servo {
        trajectory: JointTrajectory,
        held_torque_n_m: Vec<f64>,
        stops: Vec<JointStop>,
    },
}

/// A stop at a joint's position limits: a spring and damper that act only past a limit
/// and only push the joint back (never pull it in), as a penalty model of a hard stop.
/// Nothing else keeps a torque-driven joint within its URDF limits (a prescribed one is
/// checked against them when its trajectory is built).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointStop {
    /// Position limits (rad or m); infinite where there is none.
    pub lower: f64,
    pub upper: f64,
    /// Spring rate (N·m/rad or N/m) and damping (N·m·s/rad or N·s/m) past a limit.
    pub stiffness: f64,
    pub damping: f64,
}

impl JointStop {
    /// No stop: a joint free past its limits.
    pub const NONE: JointStop = JointStop {
        lower: f64::NEG_INFINITY,
        upper: f64::INFINITY,
        stiffness: 0.0,
        damping: 0.0,
    };

    /// A critically damped stop of natural period `period_s` on a joint of effective
    /// inertia `inertia` (kg·m² or kg) between `lower` and `upper`.
    pub fn new(lower: f64, upper: f64, inertia: f64, period_s: f64) -> Self {
        let w = std::f64::consts::TAU / period_s;
        Self {
            lower,
            upper,
            stiffness: inertia * w * w,
            damping: 2.0 * inertia * w,
        }
    }

    /// Each of `stops`' torque ([`JointStop::torque`]) at the arm joints' coordinates of
    /// a model's `q` and `v` (`q[7 + j]`, `v[6 + j]`: a floating base, then one coordinate
    /// a joint), by joint.
    #[inline]
    pub fn pushes<'a>(
        stops: &'a [JointStop],
        q: &'a [f64],
        v: &'a [f64],
    ) -> impl Iterator<Item = Option<f64>> + 'a {
        (stops.iter().enumerate()).map(|(j, stop)| stop.torque(q[7 + j], v[6 + j]))
    }

    /// The stop's torque (or force) at joint position `q` and rate `v`: `None` within the
    /// limits, else towards them and never away.
    #[inline]
    pub fn torque(&self, q: f64, v: f64) -> Option<f64> {
        if q > self.upper {
            Some((-self.stiffness * (q - self.upper) - self.damping * v).min(0.0))
        } else if q < self.lower {
            Some((self.stiffness * (self.lower - q) - self.damping * v).max(0.0))
        } else {
            None
        }
    }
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
    /// guide (world x and y), cannot rotate or move vertically, and feels no rotor wrench
    /// (the rotors are not evaluated; their states in `x` do not change).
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
    /// Workspace (same layout for both models). After `evaluate` of a bare UAV or a free
    /// servo arm, the links' accelerations `data.a[1..]` are not set
    /// (`aba_joint_accelerations`), nor anything but `data.ddq` and the angle anchors
    /// for the paper's 3-DOF servo arm (its mass-matrix form); `arm_reaction` computes
    /// its own by RNEA.
    pub data: Data,
    /// The rotors.
    pub rotors: RotorBank,
    /// The arm's motion (crate-visible only: a prescribed trajectory's last sample is
    /// cached, see [`CoupledPlant::arm`]).
    pub(crate) arm: ArmDrive,
    /// How the base moves (crate-visible: fixed at construction, see
    /// [`CoupledPlant::base`]).
    pub(crate) base: BaseMotion,
    /// A wrench from outside on the UAV body at its frame's origin, world axes (wind, a
    /// push: `Simulation::set_external_wrench`); the free base's only.
    pub(crate) external_wrench_W: Option<Force>,
    /// The airframe's drag in the wind, on the free base's frame; `None` without drag.
    pub(crate) drag: Option<super::drag::Drag>,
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
    arm_sampled_at: Option<u64>,
    /// For a prescribed arm: the system's terms (see [`PrescribedTree`]) for the model
    /// `tree_model` (`None`: not computed yet) at the joint motion in `tree_q[7..]`,
    /// `tree_v[6..]`, `tree_accel`. They depend on that motion alone, so they are kept
    /// while it stays the same bit for bit: across RK4's two midpoints, a step's end and
    /// the next one's start, and every step of an arm at rest.
    tree: Option<Box<PrescribedTree>>,
    tree_model: Option<usize>,
    /// `arm_sampled_at` when the terms were last checked against the sample.
    tree_checked_sample: Option<u64>,
    /// Joint motion in the model's `q`, `v` layouts, for [`PrescribedTree::update`].
    tree_q: Vec<f64>,
    tree_v: Vec<f64>,
    tree_accel: Vec<f64>,
}

impl CoupledPlant {
    /// A plant over `models` (without, with payload), rotors and arm drive.
    pub fn new(models: [Model; 2], rotors: RotorBank, arm: ArmDrive, base: BaseMotion) -> Self {
        let model = &models[0];
        let nv = model.nv;
        let arm_prescribed = matches!(arm, ArmDrive::Prescribed(_));
        // On the guide, rotation (v[0..3]) and vertical motion (v[5]) are held at zero:
        // prescribed with zero acceleration (`accel[..6]` stays zero). The base starts at
        // rest and level.
        let slide = base == BaseMotion::HorizontalSlide;
        let guide = BaseConstraint::HORIZONTAL_SLIDE;
        let prescribed = (0..nv)
            .map(|k| match k {
                0..6 => slide && guide.prescribed[k],
                _ => arm_prescribed,
            })
            .collect();
        let na = nv - 6;
        let tree = arm_prescribed
            .then(|| PrescribedTree::new(model).map(Box::new))
            .flatten();
        Self {
            external_wrench_W: None,
            drag: None,
            tree,
            tree_model: None,
            tree_checked_sample: None,
            tree_q: model.neutral_configuration(),
            tree_v: vec![0.0; nv],
            tree_accel: vec![0.0; na],
            data: Data::new(model),
            prescribed,
            tau: vec![0.0; nv],
            accel: vec![0.0; nv],
            arm_q: vec![0.0; na],
            arm_v: vec![0.0; na],
            scratch_dv: vec![0.0; nv],
            scratch_dx: vec![0.0; rotors.count()],
            arm_sampled_at: None,
            models,
            active: 0,
            rotors,
            arm,
            base,
        }
    }

    /// The plant with the prescribed arm solved by the hybrid articulated-body algorithm
    /// at every evaluation (no [`PrescribedTree`]): the reference of the tests.
    #[cfg(test)]
    pub(crate) fn without_prescribed_tree(mut self) -> Self {
        self.tree = None;
        self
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
            if Some(t.to_bits()) != self.arm_sampled_at {
                traj.sample(t, &mut self.arm_q, &mut self.arm_v, &mut self.accel[6..]);
                self.arm_sampled_at = Some(t.to_bits());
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

    /// The base acceleration of a prescribed arm by the arm's terms at the joint motion
    /// sampled for `t` (updated only when that motion or the model changes): on the free
    /// base under the rotor wrench (already in `self.tau`), or on the guide with the
    /// base's held coordinates prescribed.
    fn evaluate_prescribed_tree(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        dv: &mut [f64],
    ) -> Result<(), StepError> {
        let tree = self.tree.as_mut().expect("checked by the caller");
        let model = &self.models[self.active];
        // The sample checked last is still there (RK4's second midpoint, a step's first
        // stage): nothing to compare.
        let same_sample = self.tree_checked_sample == self.arm_sampled_at;
        let unchanged = self.tree_model == Some(self.active)
            && (same_sample
                || same_bits(&self.tree_q[7..], &self.arm_q)
                    && same_bits(&self.tree_v[6..], &self.arm_v)
                    && same_bits(&self.tree_accel, &self.accel[6..]));
        self.tree_checked_sample = self.arm_sampled_at;
        if !unchanged {
            self.tree_q[7..].copy_from_slice(&self.arm_q);
            self.tree_v[6..].copy_from_slice(&self.arm_v);
            self.tree_accel.copy_from_slice(&self.accel[6..]);
            tree.update(model, &self.tree_q, &self.tree_v, &self.accel);
            self.tree_model = Some(self.active);
        }
        let (tau, f_ext) = (&self.tau, &self.data.f_ext);
        let a = match self.base {
            BaseMotion::Free => tree.base_acceleration(model, q, v, tau, f_ext),
            BaseMotion::HorizontalSlide => {
                let guide = &BaseConstraint::HORIZONTAL_SLIDE;
                tree.constrained_base_acceleration(model, q, v, tau, f_ext, guide)
            }
        }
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
    /// the torques are in `joint_torques_out`: the actuators' (a servo arm's stops not
    /// counted).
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
        // The actuators' torques: a stop's is the limit's reaction, not theirs.
        if let ArmDrive::Servo { stops, .. } = &self.arm {
            let pushes = JointStop::pushes(stops, q, v);
            for (out, pushed) in joint_torques_out.iter_mut().zip(pushes) {
                if let Some(pushed) = pushed {
                    *out -= pushed;
                }
            }
        }
        let mut w = Force::zero();
        for &child in model.children(0) {
            w += reaction_wrench_on_parent(model, &self.data, child);
        }
        self.scratch_dv = dv;
        self.scratch_dx = dx;
        evaluated.map(|_| w)
    }
}

/// The servo arm's joint torques: held ones, plus the stops' where a joint is past a
/// limit. Within the limits the held torque is kept as it is, bit for bit.
fn servo_torques(tau: &mut [f64], held: &[f64], stops: &[JointStop], q: &[f64], v: &[f64]) {
    let pushes = JointStop::pushes(stops, q, v);
    for (tau, (&held, push)) in tau.iter_mut().zip(held.iter().zip(pushes)) {
        *tau = match push {
            Some(pushed) => held + pushed,
            None => held,
        };
    }
}

/// Equal bit for bit (so `-0.0` differs from `0.0`, and the terms computed from one are
/// the terms of the other exactly).
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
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
        if self.base == BaseMotion::Free {
            let w_B = Vector3::new(v[0], v[1], v[2]);
            let wrench = self.rotors.evaluate(x, dx, &w_B);
            let (mut torque_B, mut force_B) = (wrench.torque_B, wrench.force_B);
            if let Some(w) = &self.external_wrench_W {
                let w_B = w.in_axes_of(&quaternion_to_matrix(&q[3..7]));
                (torque_B, force_B) = (torque_B + w_B.torque, force_B + w_B.force);
            }
            if let Some(drag) = &self.drag {
                let v_B = Vector3::new(v[3], v[4], v[5]);
                force_B += drag.force_B(&quaternion_to_matrix(&q[3..7]), &v_B);
            }
            self.tau[..3].copy_from_slice(torque_B.as_slice());
            self.tau[3..6].copy_from_slice(force_B.as_slice());
        } else {
            // Stage A's base feels no rotor wrench: the rotors are not evaluated, and their
            // states stay as they are.
            dx.fill(0.0);
        }
        self.sample_prescribed(t);
        if self.tree.is_some() {
            return self.evaluate_prescribed_tree(t, q, v, dv);
        }
        let model = &self.models[self.active];
        // Only the joint accelerations are read (`arm_reaction` takes them to its RNEA):
        // the links' accelerations of a floating planar chain are not computed.
        let solved = match &self.arm {
            ArmDrive::None => {
                aba_joint_accelerations(model, &mut self.data, q, v, &self.tau).is_some()
            }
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
                held_torque_n_m,
                stops,
                ..
            } if self.base == BaseMotion::Free => {
                servo_torques(&mut self.tau[6..], held_torque_n_m, stops, q, v);
                aba_joint_accelerations(model, &mut self.data, q, v, &self.tau).is_some()
            }
            ArmDrive::Servo {
                held_torque_n_m,
                stops,
                ..
            } => {
                // On the guide the base dofs are prescribed: hybrid with free arm joints.
                servo_torques(&mut self.tau[6..], held_torque_n_m, stops, q, v);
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

    fn begin_step(&mut self) {
        // A servo-driven arm on the free base takes the lean passes, which then find the
        // later stages' `sin_cos` from the first's (the other drives never read them).
        self.data.anchor_angles_at_next_call();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::test_models::{random_state, Rng};
    use crate::sim::assembly::coupled_model;
    use crate::sim::Scenario;
    use crate::trajectory::{Profile, Segment};

    /// A free mass thrown at a stop: critically damped, it goes in as `δ(t) = v0 t
    /// e^(−ωt)`, by `v0 / (e ω)` at most (at `t = 1/ω`), then comes out slower than it went
    /// in (the stop never adds energy, and it never pulls: past the point where spring and
    /// damper would, it lets go). Integrated by RK4 at twenty steps a period, as a
    /// simulation's stops are, it follows within 0.1 % of the depth, with RK4's order;
    /// from a millisecond into the contact (the step across the contact itself meets the
    /// damper's jump there, and is first-order).
    #[test]
    fn a_stop_takes_a_throw_as_a_critically_damped_spring_and_lets_go() {
        let (mass, period, v0) = (0.5, 0.02, 2.0);
        let stop = JointStop::new(-1.0, 1.0, mass, period);
        let w = std::f64::consts::TAU / period;
        assert_eq!(stop.torque(0.5, 10.0), None, "within the limits");
        assert_eq!(stop.torque(1.0, 10.0), None, "on a limit");
        assert_eq!(stop.torque(1.01, -1e6), Some(0.0), "never pulls in");
        assert_eq!(stop.torque(-1.01, 1e6), Some(0.0), "never pulls in");
        let accel = |x: f64, v: f64| stop.torque(x, v).unwrap_or(0.0) / mass;
        let analytic = |t: f64| v0 * t * (-w * t).exp();
        // The largest error while going in, and the state after twenty periods.
        let throw = |steps_a_period: f64| {
            let (dt, t0) = (period / steps_a_period, 1e-3);
            let decay = (-w * t0).exp();
            let (mut x, mut v) = (1.0 + v0 * t0 * decay, v0 * (1.0 - w * t0) * decay);
            let mut worst: f64 = 0.0;
            for n in 1..=(20.0 * steps_a_period) as usize {
                (x, v) = rk4_step(&accel, x, v, dt);
                if v > 0.0 {
                    worst = worst.max((x - 1.0 - analytic(t0 + n as f64 * dt)).abs());
                }
            }
            (worst, x, v)
        };
        let deepest = analytic(1.0 / w);
        assert!((deepest - v0 / (std::f64::consts::E * w)).abs() < 1e-15);
        let ((worst, x, v), (finer, _, _)) = (throw(20.0), throw(40.0));
        assert!(worst < 1e-3 * deepest, "{worst} of {deepest}");
        // RK4's fourth order: half the step, a sixteenth of the error.
        assert!((12.0..20.0).contains(&(worst / finer)), "{worst} / {finer}");
        assert!(x < 1.0 && v < 0.0 && -v < v0, "out again, slower: {x}, {v}");
    }

    /// One RK4 step of `ẍ = accel(x, ẋ)`.
    fn rk4_step(accel: &impl Fn(f64, f64) -> f64, x: f64, v: f64, dt: f64) -> (f64, f64) {
        let (k1x, k1v) = (v, accel(x, v));
        let (x2, v2) = (x + 0.5 * dt * k1x, v + 0.5 * dt * k1v);
        let (k2x, k2v) = (v2, accel(x2, v2));
        let (x3, v3) = (x + 0.5 * dt * k2x, v + 0.5 * dt * k2v);
        let (k3x, k3v) = (v3, accel(x3, v3));
        let (x4, v4) = (x + dt * k3x, v + dt * k3v);
        let (k4x, k4v) = (v4, accel(x4, v4));
        (
            x + dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
            v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
        )
    }

    /// A joint `r` times lighter than its stop was made for sees it `√r` times faster and
    /// `√r` times overdamped: its fast root `λ = −√r ω (√r + √(r − 1))`. RK4 is stable
    /// where its stability function `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24` has `|R(λ dt)| ≤
    /// 1`: at twenty steps a period, for `r = 4` (`λ dt ≈ −2.34`), not for `r = 5` (`≈
    /// −2.97`; the real-axis bound is −2.785), as the docs say ("about four times
    /// lighter"). Pressed into the stop by a steady force, the `r = 4` joint comes to rest
    /// at `F / k`; the `r = 5` one never does (the clamp keeps it bounded).
    #[test]
    fn a_stop_holds_a_joint_four_times_lighter_than_it_was_made_for() {
        let (mass, period, force) = (0.5, 0.02, 3.0);
        let stop = JointStop::new(-1.0, 1.0, mass, period);
        let (w, dt) = (std::f64::consts::TAU / period, period / 20.0);
        let rk4 = |z: f64| 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
        let rest = 1.0 + force / stop.stiffness;
        let settles = |r: f64| {
            let fast = -r.sqrt() * w * (r.sqrt() + (r - 1.0).sqrt()) * dt;
            let light = mass / r;
            let accel = |x: f64, v: f64| (force + stop.torque(x, v).unwrap_or(0.0)) / light;
            let (mut x, mut v) = (rest, 0.1);
            for _ in 0..2000 {
                (x, v) = rk4_step(&accel, x, v, dt);
            }
            (
                rk4(fast).abs() <= 1.0,
                (x - rest).abs() < 1e-9 * rest && v.abs() < 1e-6,
            )
        };
        assert_eq!(settles(4.0), (true, true));
        assert_eq!(settles(5.0), (false, false));
    }

    /// A plant of the pick-and-place scenario's models with the arm on `trajectory`; the
    /// second model holds a 0.4 kg payload at the gripper.
    fn plant(trajectory: &JointTrajectory) -> CoupledPlant {
        let scenario = Scenario::builtin("pick-place").unwrap();
        let model = coupled_model(&scenario, 0.0).unwrap();
        let with_payload = coupled_model(&scenario, 0.4).unwrap();
        let vehicle = scenario.vehicle;
        let rotors = RotorBank::new(vehicle.clone(), &vec![420.0; vehicle.rotor_count()]);
        let arm = ArmDrive::Prescribed(trajectory.clone());
        CoupledPlant::new([model, with_payload], rotors, arm, BaseMotion::Free)
    }

    /// Evaluates the plant's fast path and the hybrid articulated-body algorithm at each
    /// `(trajectory, time, active model)`, the arm on its trajectory and the base moving,
    /// and checks that they agree. A new trajectory replaces the arm's (at a new time, so
    /// that it is sampled).
    fn check_against_hybrid(samples: &[(&JointTrajectory, f64, usize)]) {
        let mut fast = plant(samples[0].0);
        let mut reference = plant(samples[0].0).without_prescribed_tree();
        assert!(fast.tree.is_some());
        let mut rng = Rng::new(11);
        let model = fast.models[0].clone();
        let (mut q, mut v, _) = random_state(&model, &mut rng);
        let x = vec![410.0; fast.rotors.count()];
        let mut dx = x.clone();
        let (mut dv_fast, mut dv_ref) = (vec![0.0; model.nv], vec![0.0; model.nv]);
        let mut arm = samples[0].0;
        for &(trajectory, t, active) in samples {
            if !std::ptr::eq(trajectory, arm) {
                assert_ne!(fast.arm_sampled_at, Some(t.to_bits()), "a new time");
                fast.arm = ArmDrive::Prescribed(trajectory.clone());
                reference.arm = ArmDrive::Prescribed(trajectory.clone());
                arm = trajectory;
            }
            fast.active = active;
            reference.active = active;
            fast.snap_arm_to_trajectory(t, &mut q, &mut v);
            for x in &mut v[..6] {
                *x = rng.uniform(-1.0, 1.0);
            }
            fast.evaluate(t, &q, &v, &x, &mut dv_fast, &mut dx).unwrap();
            reference
                .evaluate(t, &q, &v, &x, &mut dv_ref, &mut dx)
                .unwrap();
            for k in 0..model.nv {
                let scale = 1.0 + dv_ref[k].abs();
                assert!(
                    (dv_fast[k] - dv_ref[k]).abs() < 1e-11 * scale,
                    "t = {t}, model {active}, dv[{k}]: {} vs {}",
                    dv_fast[k],
                    dv_ref[k]
                );
            }
        }
    }

    /// The terms of the prescribed arm are kept while the joint motion stays the same and
    /// recomputed when it or the model changes: along moves, a dwell, rest after the end,
    /// repeated times and payload switches, the base acceleration is the hybrid
    /// articulated-body algorithm's.
    #[test]
    fn cached_arm_terms_give_the_hybrid_dynamics_base_acceleration() {
        // Moving, the same time again, the dwell (5–6 s) with the payload switched on and
        // off, rest after the end (11 s), a switch at rest, and moving again.
        let pick_place = JointTrajectory::pick_place_reference();
        let samples: Vec<_> = [
            (0.3, 0),
            (0.3, 0),
            (2.0, 0),
            (5.2, 0),
            (5.4, 1),
            (5.6, 1),
            (5.6, 0),
            (5.8, 1),
            (12.0, 1),
            (14.0, 1),
            (14.0, 0),
            (20.0, 0),
            (7.5, 1),
        ]
        .into_iter()
        .map(|(t, active)| (&pick_place, t, active))
        .collect();
        check_against_hybrid(&samples);
    }

    /// Each part of the joint motion alone renews the terms: a move starting from a dwell
    /// (the dwell's position and rate, bit for bit, a new acceleration), and a hold at a
    /// position a move passed through while cruising (the same position and acceleration,
    /// +0, a new rate).
    #[test]
    fn a_new_acceleration_or_rate_alone_renews_the_arm_terms() {
        // Every joint goes up, so zero rates and accelerations are +0 throughout.
        let start = vec![0.5, -0.8, 0.6];
        let up: Vec<f64> = start.iter().map(|x| x + 0.5).collect();
        let segments = vec![
            Segment::Dwell { duration_s: 1.0 },
            Segment::Move {
                to: up.clone(),
                duration_s: 2.0,
                profile: Profile::Trapezoidal {
                    accel_fraction: 0.25,
                },
            },
        ];
        let dwell_then_move = JointTrajectory::new(start, segments).unwrap();
        // Mid-cruise of the move: a rate, no acceleration.
        let t_cruise = 2.0;
        let n = up.len();
        let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        dwell_then_move.sample(t_cruise, &mut q, &mut qd, &mut qdd);
        assert!(qdd.iter().all(|a| a.to_bits() == 0) && qd.iter().all(|w| *w > 0.0));
        let hold = JointTrajectory::new(q, vec![]).unwrap();
        check_against_hybrid(&[
            (&dwell_then_move, 0.5, 0),
            (&dwell_then_move, 1.0, 0),
            (&dwell_then_move, 1.0, 0),
            (&dwell_then_move, t_cruise, 0),
            (&hold, 3.0, 0),
            (&hold, 4.0, 0),
        ]);
    }
}
