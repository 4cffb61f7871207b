//! The inputs a simulation was given from outside, and a simulation rebuilt from them.
//!
//! A [`Simulation`] is deterministic: its scenario and the inputs it was given, each at
//! the step it was given at, fix every bit of its state. So a run in progress can be
//! stored as those (Python pickles a `Simulator` so) and rebuilt by running it again:
//! cheaper than it sounds, at a few hundred times real time.
#![allow(non_snake_case)]

use super::scenario::Scenario;
use super::simulation::{SimError, Simulation};
use nalgebra::{Vector3, Vector4};

/// An input given to a running simulation (see the setters of [`Simulation`]).
#[derive(Clone, Debug, PartialEq)]
pub enum Input {
    /// [`Simulation::set_position_setpoint`] (m).
    PositionSetpoint(Vector3<f64>),
    /// [`Simulation::set_attitude_setpoint`]: roll, pitch, yaw (rad).
    AttitudeSetpoint([f64; 3]),
    /// [`Simulation::set_control_input`].
    ControlInput(Option<Vector4<f64>>),
    /// [`Simulation::set_rotor_speed_command`] (rad/s).
    RotorSpeeds(Option<Vec<f64>>),
    /// [`Simulation::set_joint_torque_command`] (N·m or N).
    JointTorques(Option<Vec<f64>>),
    /// [`Simulation::set_external_wrench`]: force (N) and torque (N·m), world axes.
    ExternalWrench(Option<([f64; 3], [f64; 3])>),
}

/// An [`Input`] and the step count when it was given (it acts from the next step on).
#[derive(Clone, Debug, PartialEq)]
pub struct TimedInput {
    /// [`Simulation::step_count`] when the input was given.
    pub step: u64,
    /// What was given.
    pub input: Input,
}

/// What an input sets: a control input and a rotor command set the same thing (each
/// replaces the other).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum InputKind {
    Position,
    Attitude,
    Command,
    JointTorques,
    ExternalWrench,
}

impl Input {
    pub(super) fn kind(&self) -> InputKind {
        match self {
            Input::PositionSetpoint(_) => InputKind::Position,
            Input::AttitudeSetpoint(_) => InputKind::Attitude,
            Input::ControlInput(_) | Input::RotorSpeeds(_) => InputKind::Command,
            Input::JointTorques(_) => InputKind::JointTorques,
            Input::ExternalWrench(_) => InputKind::ExternalWrench,
        }
    }
}

impl Simulation {
    /// Gives `input` as its setter does (refused, saying why, as the setter refuses it).
    pub fn apply(&mut self, input: &Input) -> Result<(), String> {
        match input {
            Input::PositionSetpoint(p) => self.set_position_setpoint(*p),
            Input::AttitudeSetpoint([roll, pitch, yaw]) => {
                self.set_attitude_setpoint(*roll, *pitch, *yaw)
            }
            Input::ControlInput(u) => self.set_control_input(*u),
            Input::RotorSpeeds(speeds) => self.set_rotor_speed_command(speeds.as_deref()),
            Input::JointTorques(torques) => self.set_joint_torque_command(torques.as_deref()),
            Input::ExternalWrench(wrench) => self.set_external_wrench(*wrench),
        }
    }

    /// The simulation of `scenario` given `inputs` (in order) and stepped to `step`,
    /// diverged there when `diverged`: bit for bit the one whose [`Simulation::inputs`],
    /// step count and [`Simulation::diverged`] these were. Refused, saying why, when an
    /// input is refused or out of order, or when the run does not reach `step` (or
    /// diverges where it was not said to: inputs of another scenario).
    pub fn replayed(
        scenario: &Scenario,
        inputs: &[TimedInput],
        step: u64,
        diverged: bool,
    ) -> Result<Simulation, SimError> {
        let mut sim = Simulation::new(scenario)?;
        let refused = |why: String| SimError::Invalid {
            source_name: scenario.source_name.clone(),
            message: format!("cannot replay the run: {why}"),
        };
        for (k, timed) in inputs.iter().enumerate() {
            if timed.step > step || timed.step < sim.step_count() {
                return Err(refused(format!(
                    "input {k} is at step {}, out of order (steps 0 to {step})",
                    timed.step
                )));
            }
            sim.step_until(timed.step);
            sim.apply(&timed.input)
                .map_err(|why| refused(format!("input {k} (step {}): {why}", timed.step)))?;
        }
        sim.step_until(step);
        if diverged && !sim.diverged() {
            // The failing step leaves the step count where it was.
            let _ = sim.step();
        }
        if sim.step_count() != step || sim.diverged() != diverged {
            return Err(refused(format!(
                "it ends at step {} ({}), not at step {step} ({})",
                sim.step_count(),
                divergence(sim.diverged()),
                divergence(diverged),
            )));
        }
        Ok(sim)
    }

    /// Steps until the step count is `step`, the end, or a divergence.
    fn step_until(&mut self, step: u64) {
        let left = step.saturating_sub(self.step_count());
        // A divergence ends the replay early: `replayed` says where.
        let _ = self.step_n(left);
    }
}

fn divergence(diverged: bool) -> &'static str {
    match diverged {
        true => "diverged",
        false => "not diverged",
    }
}
