//! Stage A of the paper's decoupled model: the arm on a base of the UAV's mass sliding
//! freely on a horizontal guide, neither rotating nor moving vertically. It records the
//! wrench the arm exerts on the base (world axes = base axes, about the UAV CoM) every
//! half step, so that stage B's RK4 finds a sample at each of its stage times.
//!
//! Stage A runs alongside stage B, a sample ahead of it, rather than over the whole run
//! before it: its time then counts in the run's wall time, progress reports and
//! cancellation cover it, and a run stopped early simulates no more of it than needed.
//! The samples are the same bits either way (the same steps in the same order).

use super::coupled::{ArmDrive, BaseMotion, CoupledPlant};
use super::log::clone_with_room;
use super::rotors::RotorBank;
use super::scenario::PayloadSettings;
use super::simulation::multibody_coordinate;
use crate::integrator::{Rk4, State, StepError};
use crate::model::Model;
use crate::spatial::Force;
use crate::trajectory::JointTrajectory;
use crate::vehicle::Vehicle;
use std::collections::TryReserveError;

/// Stage A's simulation and the samples it has recorded so far.
#[derive(Debug)]
pub struct StageA {
    plant: CoupledPlant,
    model: Model,
    state: State,
    rk4: Rk4,
    payload: Option<PayloadSettings>,
    /// Sample spacing: half of stage B's step.
    sample_dt_s: f64,
    /// Samples of the whole run (the last one past its end).
    sample_count: usize,
    samples: Vec<Force>,
    /// Motor torques stage A needed, row-major samples × joints.
    joint_torques: Vec<f64>,
    tau: Vec<f64>,
    /// The error that stopped stage A, returned again by every later request (its state
    /// is not usable after a failed step).
    failed: Option<StepError>,
}

/// A clone keeps the room reserved for the samples still to come (as `SimLog`'s does),
/// so that a branch of a decoupled simulation records without allocating too.
impl Clone for StageA {
    fn clone(&self) -> Self {
        Self {
            plant: self.plant.clone(),
            model: self.model.clone(),
            state: self.state.clone(),
            rk4: self.rk4.clone(),
            payload: self.payload.clone(),
            sample_dt_s: self.sample_dt_s,
            sample_count: self.sample_count,
            samples: clone_with_room(&self.samples),
            joint_torques: clone_with_room(&self.joint_torques),
            tau: self.tau.clone(),
            failed: self.failed.clone(),
        }
    }
}

impl StageA {
    /// Stage A for a run of `total_steps` steps of `step_s` with the arm on `trajectory`,
    /// its models (without, with payload) and the payload, if any. Reserves room for
    /// every sample up front (so that recording allocates nothing), or returns the
    /// allocator's refusal.
    pub fn new(
        vehicle: &Vehicle,
        models: &[Model; 2],
        trajectory: JointTrajectory,
        payload: Option<PayloadSettings>,
        step_s: f64,
        total_steps: u64,
    ) -> Result<Self, TryReserveError> {
        let rotors = RotorBank::new(vehicle.clone(), &vec![0.0; vehicle.rotor_count()]);
        let plant = CoupledPlant::new(
            models.clone(),
            rotors,
            ArmDrive::Prescribed(trajectory.clone()),
            BaseMotion::HorizontalSlide,
        );
        let model = models[0].clone();
        let mut q = model.neutral_configuration();
        let nj = trajectory.joint_count();
        let (mut qa, mut va, mut aa) = (vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]);
        trajectory.sample(0.0, &mut qa, &mut va, &mut aa);
        q[7..].copy_from_slice(&qa);
        let nx = plant.rotors.count();
        let state = State {
            q,
            v: vec![0.0; model.nv],
            x: vec![0.0; nx],
        };
        let sample_count = Self::sample_count(total_steps);
        let mut samples = Vec::new();
        samples.try_reserve_exact(sample_count)?;
        let mut joint_torques = Vec::new();
        joint_torques.try_reserve_exact(sample_count.saturating_mul(nj))?;
        Ok(Self {
            rk4: Rk4::new(&model, nx),
            plant,
            model,
            state,
            payload: payload.filter(|p| p.mass_kg > 0.0),
            sample_dt_s: 0.5 * step_s,
            sample_count,
            samples,
            joint_torques,
            tau: vec![0.0; nj],
            failed: None,
        })
    }

    /// Samples a run of `total_steps` steps needs: one every half step, and one past the
    /// end for the last step's last RK4 stage.
    pub fn sample_count(total_steps: u64) -> usize {
        usize::try_from(total_steps)
            .ok()
            .and_then(|n| n.checked_mul(2)?.checked_add(2))
            .unwrap_or(usize::MAX)
    }

    /// Bytes one sample takes with `joint_count` joints.
    pub fn bytes_per_sample(joint_count: usize) -> usize {
        std::mem::size_of::<Force>() + joint_count * std::mem::size_of::<f64>()
    }

    /// Sample spacing (s).
    pub fn sample_dt_s(&self) -> f64 {
        self.sample_dt_s
    }

    /// Index of the sample nearest to `t`, within the run.
    fn index_at(&self, t: f64) -> usize {
        ((t / self.sample_dt_s).round() as usize).min(self.sample_count - 1)
    }

    /// The wrench recorded nearest to `t` (world axes), simulating stage A up to there.
    pub fn wrench_at(&mut self, t: f64) -> Result<Force, StepError> {
        let k = self.index_at(t);
        self.record_through(k)?;
        Ok(self.samples[k])
    }

    /// The joint torques recorded nearest to `t` into `out`, simulating stage A up to there.
    pub fn joint_torques_at(&mut self, t: f64, out: &mut [f64]) -> Result<(), StepError> {
        let k = self.index_at(t);
        self.record_through(k)?;
        let nj = self.tau.len();
        out.copy_from_slice(&self.joint_torques[k * nj..(k + 1) * nj]);
        Ok(())
    }

    /// Records every sample of the run now.
    pub fn record_all(&mut self) -> Result<(), StepError> {
        self.record_through(self.sample_count - 1)
    }

    /// Records samples up to and including `k`. A failure is said as stage A's, and
    /// again on every later call.
    fn record_through(&mut self, k: usize) -> Result<(), StepError> {
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
        while self.samples.len() <= k {
            if let Err(e) = self.record_next() {
                let e = in_stage_a(e, &self.model);
                self.failed = Some(e.clone());
                return Err(e);
            }
        }
        Ok(())
    }

    /// Records the wrench at the next sample time, then steps to the one after.
    fn record_next(&mut self) -> Result<(), StepError> {
        let h = self.sample_dt_s;
        let t = self.samples.len() as f64 * h;
        self.plant.active = self
            .payload
            .as_ref()
            .is_some_and(|p| t >= p.attach_at_s && p.release_at_s.is_none_or(|r| t < r))
            as usize;
        let (q, v, x) = (&self.state.q, &self.state.v, &self.state.x);
        let w = self.plant.arm_reaction(t, q, v, x, &mut self.tau)?;
        self.samples.push(w);
        self.joint_torques.extend_from_slice(&self.tau);
        // The step ends at the next sample's time, bit for bit (`t + h` is not always
        // `(k + 1) h`): the state is snapped there and the sample taken there.
        let t_end = self.samples.len() as f64 * h;
        let (model, plant, state) = (&self.model, &mut self.plant, &mut self.state);
        self.rk4.step_ending_at(model, plant, t, h, t_end, state)?;
        let (q, v) = (&mut self.state.q, &mut self.state.v);
        self.plant.snap_arm_to_trajectory(t_end, q, v);
        Ok(())
    }
}

/// A failure of stage A, said as one, with the coordinate of `model` that diverged named
/// (the message it ends in gives the time once).
fn in_stage_a(e: StepError, model: &Model) -> StepError {
    let (time_s, what) = match e {
        StepError::Diverged {
            time_s,
            quantity,
            index,
            value,
        } => {
            let name = multibody_coordinate(model, quantity, index)
                .map_or_else(String::new, |n| format!(" ({n})"));
            (time_s, format!("{quantity}[{index}]{name} = {value}"))
        }
        StepError::Dynamics { time_s, reason } => (time_s, reason),
    };
    StepError::Dynamics {
        time_s,
        reason: format!("stage A (the arm on the sliding base): {what}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::assembly::coupled_model;
    use crate::sim::Scenario;

    #[test]
    fn a_divergence_in_stage_a_names_its_coordinate() {
        let model = coupled_model(&Scenario::builtin("pick-place").unwrap(), 0.0).unwrap();
        let diverged = |quantity, index| StepError::Diverged {
            time_s: 2.5,
            quantity,
            index,
            value: f64::INFINITY,
        };
        let said = in_stage_a(diverged("dv", 6), &model).to_string();
        // The time once, as the messages of the other models give it.
        let expected = "dynamics failed at t = 2.500 s: stage A (the arm on the sliding \
                        base): dv[6] (joint1) = inf";
        assert_eq!(said, expected);
        let said = in_stage_a(diverged("x", 3), &model).to_string();
        assert!(said.contains("x[3] = inf"), "{said}");
    }

    /// Stage A through the prescribed arm's terms records the wrenches and torques of the
    /// hybrid articulated-body algorithm, over the moves, the grasp, rest after them and a
    /// payload held from 5.5 s to 9 s.
    #[test]
    fn prescribed_tree_records_what_hybrid_dynamics_records() {
        // The pick-and-place scenario's models, the payload at its gripper frame.
        let scenario = Scenario::builtin("pick-place").unwrap();
        let model = coupled_model(&scenario, 0.0).unwrap();
        let with_payload = coupled_model(&scenario, 0.3).unwrap();
        let payload = PayloadSettings {
            mass_kg: 0.3,
            frame: "gripper_tip".into(),
            attach_at_s: 5.5,
            release_at_s: Some(9.0),
        };
        let new = || {
            StageA::new(
                &scenario.vehicle,
                &[model.clone(), with_payload.clone()],
                JointTrajectory::pick_place_reference(),
                Some(payload.clone()),
                2e-3,
                6500,
            )
            .unwrap()
        };
        let mut fast = new();
        let mut reference = new();
        reference.plant = reference.plant.clone().without_prescribed_tree();
        fast.record_all().unwrap();
        reference.record_all().unwrap();
        let worst = |a: &[f64], b: &[f64]| {
            let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let diff = a
                .iter()
                .zip(b)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            (diff, scale)
        };
        let flat =
            |s: &[Force]| -> Vec<f64> { s.iter().flat_map(|f| f.to_vector().data.0[0]).collect() };
        let (diff, scale) = worst(&flat(&fast.samples), &flat(&reference.samples));
        assert!(diff < 1e-11 * scale, "wrench: {diff:e} of {scale:e}");
        let (diff, scale) = worst(&fast.joint_torques, &reference.joint_torques);
        assert!(diff < 1e-11 * scale, "joint torques: {diff:e} of {scale:e}");
        // The base has moved: the comparison is not of two bases at rest.
        assert!(fast.state.q[1].abs() > 1e-3, "y = {}", fast.state.q[1]);
    }
}
