//! Stage B of the decoupled models: the UAV alone, driven by its rotors and by the arm's
//! load — either the wrench recorded in stage A (the paper's method) or, for the
//! corrected variant, the arm folded into a time-varying composite rigid body.
//!
//! Two UAV models share this file: the full nonlinear rigid body (Newton–Euler in body
//! axes, quaternion attitude) and the paper's eq. (1), the small-angle hover model with
//! the rotors' gyroscopic term `I_zr Ω`, `Ω = Ω1 − Ω2 + Ω3 − …` (eq. 2).
#![allow(non_snake_case)]

use super::measurement::rotation_from_euler_zyx;
use super::rotors::RotorBank;
use super::stage_a::StageA;
use crate::algorithms::{crba, reaction_wrench_on_parent, rnea};
use crate::data::Data;
use crate::integrator::{Dynamics, StepError};
use crate::model::joint::quaternion_to_matrix;
use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion};
use crate::trajectory::JointTrajectory;
use nalgebra::{Matrix3, Vector3, Vector6};

/// What the arm does to the UAV in stage B.
#[derive(Clone, Debug)]
pub enum ArmLoad {
    /// No arm.
    None,
    /// The paper's decoupled model: the reaction wrench recorded on the sliding base of
    /// stage A, in world axes about the UAV CoM, with the motor torques stage A needed;
    /// stage A runs alongside (see [`StageA`]).
    Recorded(Box<StageA>),
    /// The corrected decoupled model: the arm rides rigidly with the UAV (composite
    /// inertia of UAV + arm at the arm's configuration at t), and adds the wrench of its
    /// motion relative to the UAV, computed on a fixed base without gravity.
    Composite(Box<CompositeArm>),
}

/// Composite rigid body of the UAV and an arm following a known trajectory.
#[derive(Clone, Debug)]
pub struct CompositeArm {
    /// The coupled models (without, with payload), gravity set to zero.
    pub models: [Model; 2],
    /// The coupled models with gravity, for the joint torques a hovering UAV's arm needs.
    with_gravity: [Model; 2],
    /// Index of the active model (1 while the payload is held).
    pub active: usize,
    data: Data,
    trajectory: JointTrajectory,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
}

impl CompositeArm {
    /// From the coupled models (without, with payload) and the arm's trajectory.
    pub fn new(with_gravity: [Model; 2], trajectory: JointTrajectory) -> Self {
        let mut models = with_gravity.clone();
        for m in &mut models {
            m.gravity = Vector3::zeros();
        }
        let data = Data::new(&models[0]);
        let q = models[0].neutral_configuration();
        let nv = models[0].nv;
        Self {
            data,
            trajectory,
            q,
            v: vec![0.0; nv],
            a: vec![0.0; nv],
            models,
            with_gravity,
            active: 0,
        }
    }

    /// Composite inertia of UAV + arm about the UAV CoM in body axes, and the wrench the
    /// arm's motion relative to the UAV adds to the composite body moving with `v_B`.
    ///
    /// The base row of the coupled equations in momentum form is
    /// `d/dt(Ic v_B + h_rel) + v_B ×* (Ic v_B + h_rel) = w_ext`, with `h_rel` the arm's
    /// momentum relative to the UAV. The composite body integrates `Ic v̇_B + v_B ×* Ic v_B`;
    /// the rest is returned: `−ḣ_rel − İc v_B − v_B ×* h_rel`. `ḣ_rel` comes from RNEA on a
    /// fixed base without gravity (it is the wrench the arm's motion needs), `İc v_B` from
    /// each link's relative velocity (`İ = v ×* I − I v ×`).
    pub fn at(&mut self, t: f64, v_B: &Motion) -> (Inertia, Force) {
        let (q, v, a) = (&mut self.q, &mut self.v, &mut self.a);
        self.trajectory
            .sample(t, &mut q[7..], &mut v[6..], &mut a[6..]);
        let model = &self.models[self.active];
        rnea(model, &mut self.data, q, v, a);
        let mut w = Force::zero();
        for &child in model.children(0) {
            w += reaction_wrench_on_parent(model, &self.data, child);
        }
        let mut h_rel = Force::zero();
        let X_W0_inv = self.data.X_world[0].inverse();
        for i in 1..model.body_count() {
            let X_0i = X_W0_inv.compose(&self.data.X_world[i]);
            let I_0 = model.bodies[i].inertia.transformed(&X_0i);
            let v_rel = X_0i.act_motion(&self.data.v[i]);
            h_rel += I_0.mul_motion(&v_rel);
            // İ v_B of this link.
            w -= v_rel.cross_force(&I_0.mul_motion(v_B)) - I_0.mul_motion(&v_rel.cross_motion(v_B));
        }
        w -= v_B.cross_force(&h_rel);
        crba(model, &mut self.data, q);
        (self.data.composite[0], w)
    }

    /// Joint torques the arm needs at t on a level, unaccelerated UAV, with gravity.
    pub fn joint_torques(&mut self, t: f64, out: &mut [f64]) {
        let (q, v, a) = (&mut self.q, &mut self.v, &mut self.a);
        self.trajectory
            .sample(t, &mut q[7..], &mut v[6..], &mut a[6..]);
        let tau = rnea(&self.with_gravity[self.active], &mut self.data, q, v, a);
        out.copy_from_slice(&tau.as_slice()[6..]);
    }
}

/// Which equations the UAV obeys in stage B.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UavEquations {
    /// Full nonlinear rigid body: `q = [p_WB, quat]`, `v = [ω_B, v_B]`.
    Nonlinear,
    /// The paper's eq. (1): `q = [x, y, z, φ, θ, ψ]`, `v` their rates.
    Paper,
}

/// The UAV alone, as an RK4 [`Dynamics`]; `x` holds the rotor speeds.
#[derive(Clone, Debug)]
pub struct UavOnlyPlant {
    /// Inertia of the UAV body (with the arm's fixed parts merged in), about its CoM.
    pub inertia: Inertia,
    /// Gravity (m/s²), world axes.
    pub gravity: Vector3<f64>,
    /// The rotors.
    pub rotors: RotorBank,
    /// The arm's effect.
    pub load: ArmLoad,
    /// Equations of motion.
    pub equations: UavEquations,
    /// Wrench the arm exerted on the UAV at the last evaluation (body axes).
    pub last_arm_wrench: Force,
    /// A wrench from outside on the UAV at the airframe frame's origin, world axes (wind,
    /// a push: `Simulation::set_external_wrench`).
    pub external_wrench_W: Option<Force>,
    /// The airframe's drag in the wind; `None` without drag.
    pub drag: Option<super::drag::Drag>,
    speed_sq: Vec<f64>,
    /// Motor-lag rates of an evaluation made for [`Self::arm_wrench_at`], not for a step.
    scratch_dx: Vec<f64>,
}

/// The rotation about world z by the heading (yaw) of `R_WB`: from a level frame that
/// heads as the body does to world axes. Exactly the identity at heading 0 (its sine is
/// `R_WB[(1, 0)] = 0` there), so a run that never turns is unchanged bit for bit; the
/// identity too where the heading is undefined (body x vertical).
fn heading_rotation(R_WB: &Matrix3<f64>) -> Matrix3<f64> {
    let (c, s) = (R_WB[(0, 0)], R_WB[(1, 0)]);
    let h = c.hypot(s);
    if (s == 0.0 && c > 0.0) || h < 1e-12 {
        return Matrix3::identity();
    }
    let (c, s) = (c / h, s / h);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

impl UavOnlyPlant {
    /// A UAV of `inertia` with `rotors`, loaded by `load`.
    pub fn new(
        inertia: Inertia,
        gravity: Vector3<f64>,
        rotors: RotorBank,
        load: ArmLoad,
        equations: UavEquations,
    ) -> Self {
        let n = rotors.count();
        Self {
            inertia,
            gravity,
            rotors,
            load,
            equations,
            last_arm_wrench: Force::zero(),
            external_wrench_W: None,
            drag: None,
            speed_sq: vec![0.0; n],
            scratch_dx: vec![0.0; n],
        }
    }

    /// Inertia and arm wrench (body axes) at time t with orientation `R_WB` and body
    /// velocity `v_B`.
    fn load_at(
        &mut self,
        t: f64,
        R_WB: &Matrix3<f64>,
        v_B: &Motion,
    ) -> Result<(Inertia, Force), StepError> {
        Ok(match &mut self.load {
            ArmLoad::None => (self.inertia, Force::zero()),
            ArmLoad::Recorded(stage) => {
                // Stage A's base is level and heads along world x; the arm is the UAV's,
                // so its wrench turns with the UAV's heading, then into body axes.
                let w_H = stage.wrench_at(t)?;
                let to_body = R_WB.transpose() * heading_rotation(R_WB);
                (
                    self.inertia,
                    Force::new(to_body * w_H.torque, to_body * w_H.force),
                )
            }
            ArmLoad::Composite(arm) => arm.at(t, v_B),
        })
    }

    /// Holds or releases the payload (the corrected model's composite body changes; the
    /// recorded wrench of the decoupled model already includes it).
    pub fn set_payload_held(&mut self, held: bool) {
        if let ArmLoad::Composite(arm) = &mut self.load {
            arm.active = held as usize;
        }
    }

    /// The arm's wrench on the UAV at t and state `(q, v, x)` (body axes; the attitude
    /// `R_WB`), and the joint torques into `joint_torques_out`. For the corrected model,
    /// the wrench its mount carries: what the airframe alone needs, by its own
    /// Newton–Euler equation, to move with the composite body (the coupled model's mount
    /// reaction, arm weight included); for the decoupled model, stage A's.
    pub fn arm_wrench_at(
        &mut self,
        t: f64,
        (q, v, x): (&[f64], &[f64], &[f64]),
        R_WB: &Matrix3<f64>,
        joint_torques_out: &mut [f64],
    ) -> Result<Force, StepError> {
        match &mut self.load {
            ArmLoad::Recorded(stage) => stage.joint_torques_at(t, joint_torques_out)?,
            ArmLoad::Composite(arm) => arm.joint_torques(t, joint_torques_out),
            ArmLoad::None => {}
        }
        let v_B = Motion::from_slice(&v[..6]);
        if !matches!(self.load, ArmLoad::Composite(_)) {
            return Ok(self.load_at(t, R_WB, &v_B)?.1);
        }
        let mut dx = std::mem::take(&mut self.scratch_dx);
        let accelerated = self.nonlinear_acceleration(t, q, v, x, &mut dx);
        self.scratch_dx = dx;
        let (a, rotor) = accelerated?;
        let airframe = &self.inertia;
        let gravity = self.weight_wrench(airframe, &quaternion_to_matrix(&q[3..7]));
        let needed = airframe.mul_motion(&a) + v_B.cross_force(&airframe.mul_motion(&v_B));
        // An external wrench and the drag act on the airframe too: the mount carries the
        // rest.
        let R = quaternion_to_matrix(&q[3..7]);
        let mut mount = needed - rotor - gravity;
        if self.external_wrench_W.is_some() {
            mount -= self.external_wrench_B(&R);
        }
        if let Some(drag) = &self.drag {
            mount.force -= drag.force_B(&R, &v_B.linear);
        }
        Ok(mount)
    }

    /// The external wrench (`external_wrench_W`) in body axes at attitude `R_WB`; zero
    /// without one.
    fn external_wrench_B(&self, R_WB: &Matrix3<f64>) -> Force {
        (self.external_wrench_W).map_or(Force::zero(), |w| w.in_axes_of(R_WB))
    }

    /// The gravity wrench on a body of `inertia` with attitude `R_WB`, in body axes.
    fn weight_wrench(&self, inertia: &Inertia, R_WB: &Matrix3<f64>) -> Force {
        let weight = inertia.mass * (R_WB.transpose() * self.gravity);
        Force::new(inertia.com.cross(&weight), weight)
    }

    /// The (composite) body's acceleration `[ω̇_B, v̇_B]` under the nonlinear equations
    /// at `(t, q, v, x)`, and the rotors' wrench; writes the motor-lag rates into `dx`.
    /// Inlined into the RK4 evaluation, its hot caller: called from two places, it was
    /// not, and stage B's step took 3–5 % longer (`step/decoupled_stage_b`).
    #[inline(always)]
    fn nonlinear_acceleration(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        x: &[f64],
        dx: &mut [f64],
    ) -> Result<(Motion, Force), StepError> {
        let R = quaternion_to_matrix(&q[3..7]);
        let vel = Motion::from_slice(&v[..6]);
        let rotor = self.rotors.evaluate(x, dx, &vel.angular);
        let rotor = Force::new(rotor.torque_B, rotor.force_B);
        let (inertia, arm) = self.load_at(t, &R, &vel)?;
        self.last_arm_wrench = arm;
        let mut applied = rotor + self.weight_wrench(&inertia, &R) + arm;
        // Only where given: a run without one is unchanged bit for bit (not even a −0).
        if self.external_wrench_W.is_some() {
            applied += self.external_wrench_B(&R);
        }
        if let Some(drag) = &self.drag {
            applied.force += drag.force_B(&R, &vel.linear);
        }
        // Newton–Euler in body axes: I v̇ + v ×* (I v) = f.
        let bias = vel.cross_force(&inertia.mul_motion(&vel));
        let rhs: Vector6<f64> = (applied - bias).to_vector();
        let accel = inertia
            .to_matrix()
            .cholesky()
            .ok_or_else(|| StepError::Dynamics {
                time_s: t,
                reason: "UAV inertia not positive definite".into(),
            })?
            .solve(&rhs);
        Ok((Motion::from_vector(&accel), rotor))
    }

    fn evaluate_nonlinear(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        x: &[f64],
        dv: &mut [f64],
        dx: &mut [f64],
    ) -> Result<(), StepError> {
        let (a, _) = self.nonlinear_acceleration(t, q, v, x, dx)?;
        a.write_to(&mut dv[..6]);
        Ok(())
    }

    /// The paper's eq. (1), with the arm wrench added to the translational equations in
    /// world axes and to the rotational ones about the body axes.
    fn evaluate_paper(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        x: &[f64],
        dv: &mut [f64],
        dx: &mut [f64],
    ) -> Result<(), StepError> {
        let (phi, theta) = (q[3], q[4]);
        let (dphi, dtheta, dpsi) = (v[3], v[4], v[5]);
        // Rotor speeds and lag; the small-angle model takes ω_B ≈ Euler rates.
        self.rotors
            .evaluate(x, dx, &Vector3::new(dphi, dtheta, dpsi));
        let speeds = self.rotors.speeds();
        for (s, w) in self.speed_sq.iter_mut().zip(speeds) {
            *s = w * w;
        }
        let u = self
            .rotors
            .vehicle
            .allocation()
            .control_input(&self.speed_sq);
        let spin: f64 = self
            .rotors
            .vehicle
            .rotors()
            .iter()
            .zip(speeds)
            .map(|(r, w)| r.spin_sign() * w)
            .sum();
        let i_zr = self
            .rotors
            .vehicle
            .rotors()
            .first()
            .map_or(0.0, |r| r.inertia_kg_m2);
        let (arm_W, arm_B) = match &mut self.load {
            ArmLoad::None => (Vector3::zeros(), Vector3::zeros()),
            ArmLoad::Recorded(stage) => {
                let w = stage.wrench_at(t)?;
                (w.force, w.torque)
            }
            ArmLoad::Composite(_) => {
                return Err(StepError::Dynamics {
                    time_s: t,
                    reason: "the corrected model needs the nonlinear UAV equations".into(),
                })
            }
        };
        self.last_arm_wrench = Force::new(arm_B, arm_W);
        // The wrench from outside, added to the arm's: its force in world axes as the
        // translational equations are, its torque into body axes (q[3..6] are the Euler
        // angles here).
        let (arm_W, arm_B) = match &self.external_wrench_W {
            Some(w) => {
                let R_WB = rotation_from_euler_zyx(&Vector3::new(q[3], q[4], q[5]));
                (arm_W + w.force, arm_B + w.in_axes_of(&R_WB).torque)
            }
            None => (arm_W, arm_B),
        };
        // The drag in world axes, body ones taken as those (small angles).
        let arm_W = match &self.drag {
            Some(drag) => arm_W + drag.force_small_angle_W(&Vector3::new(v[0], v[1], v[2])),
            None => arm_W,
        };
        let m = self.inertia.mass;
        let I = self.inertia.inertia_com;
        let (ix, iy, iz) = (I[(0, 0)], I[(1, 1)], I[(2, 2)]);
        let g = -self.gravity.z;
        dv[0] = (theta * u[0] + arm_W.x) / m;
        dv[1] = (-phi * u[0] + arm_W.y) / m;
        dv[2] = (-m * g + u[0] + arm_W.z) / m;
        dv[3] = (dtheta * dpsi * (iy - iz) - i_zr * dtheta * spin + u[1] + arm_B.x) / ix;
        dv[4] = (dphi * dpsi * (iz - ix) + i_zr * dphi * spin + u[2] + arm_B.y) / iy;
        dv[5] = (dphi * dtheta * (ix - iy) + u[3] + arm_B.z) / iz;
        Ok(())
    }
}

impl Dynamics for UavOnlyPlant {
    fn evaluate(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        x: &[f64],
        dv: &mut [f64],
        dx: &mut [f64],
    ) -> Result<(), StepError> {
        match self.equations {
            UavEquations::Nonlinear => self.evaluate_nonlinear(t, q, v, x, dv, dx),
            UavEquations::Paper => self.evaluate_paper(t, q, v, x, dv, dx),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::hybrid_dynamics;
    use crate::algorithms::test_models::{s1000_arm3, Rng};
    use crate::model::joint::quaternion_to_matrix;

    /// The composite body plus the relative-motion wrench reproduces the coupled model's
    /// base acceleration at any state: the corrected model is the coupled base equation
    /// rewritten, with the arm's terms computed from its trajectory alone.
    #[test]
    fn composite_arm_matches_coupled_base_acceleration() {
        let model = s1000_arm3();
        let traj = JointTrajectory::pick_place_reference();
        let mut arm = CompositeArm::new([model.clone(), model.clone()], traj.clone());
        let mut data = Data::new(&model);
        let mut rng = Rng::new(3);
        for k in 0..10 {
            let t = 0.9 * k as f64 + 0.3;
            let mut q = model.neutral_configuration();
            let quat = nalgebra::Vector4::new(
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
                rng.uniform(-0.2, 0.2),
                1.0,
            )
            .normalize();
            q[3..7].copy_from_slice(quat.as_slice());
            let mut v = vec![0.0; model.nv];
            for x in v.iter_mut().take(6) {
                *x = rng.uniform(-0.5, 0.5);
            }
            let mut a = vec![0.0; model.nv];
            traj.sample(t, &mut q[7..], &mut v[6..], &mut a[6..]);
            let w_rotor: Vec<f64> = (0..6)
                .map(|_| rng.uniform(-5.0, 5.0))
                .chain([0.0; 3])
                .collect();
            let prescribed: Vec<bool> = (0..model.nv).map(|i| i >= 6).collect();
            hybrid_dynamics(&model, &mut data, &q, &v, &w_rotor, &a, &prescribed).unwrap();
            let expected = data.ddq.rows(0, 6).clone_owned();

            let vel = Motion::from_slice(&v[..6]);
            let (inertia, w_arm) = arm.at(t, &vel);
            let R = quaternion_to_matrix(&q[3..7]);
            let weight = inertia.mass * (R.transpose() * model.gravity);
            let gravity = Force::new(inertia.com.cross(&weight), weight);
            let f = Force::from_slice(&w_rotor[..6]) + gravity + w_arm
                - vel.cross_force(&inertia.mul_motion(&vel));
            let got = inertia
                .to_matrix()
                .cholesky()
                .unwrap()
                .solve(&f.to_vector());
            assert!(
                (got - &expected).amax() < 1e-10,
                "t = {t}: {got:?} vs {expected:?}"
            );
        }
    }
}
