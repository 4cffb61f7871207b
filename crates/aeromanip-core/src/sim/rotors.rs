//! The rotors as the plant sees them: held speed commands, motor-lag states, failures.
#![allow(non_snake_case)]

use crate::vehicle::{BodyWrench, Vehicle};
use nalgebra::Vector3;

/// Rotor speeds between control samples. Motors with lag have their speed in the
/// integrator's extra state `x` (one entry per rotor); motors without lag follow the
/// held command instantly.
#[derive(Clone, Debug)]
pub struct RotorBank {
    /// The vehicle whose rotors these are.
    pub vehicle: Vehicle,
    /// Speed commands held since the last control sample (rad/s).
    pub command_rad_s: Vec<f64>,
    /// Rotors that have failed (speed forced to zero).
    pub failed: Vec<bool>,
    speed: Vec<f64>,
    rate: Vec<f64>,
}

impl RotorBank {
    /// All rotors commanded to `initial_speed_rad_s`.
    pub fn new(vehicle: Vehicle, initial_speed_rad_s: &[f64]) -> Self {
        let n = vehicle.rotor_count();
        Self {
            vehicle,
            command_rad_s: initial_speed_rad_s.to_vec(),
            failed: vec![false; n],
            speed: vec![0.0; n],
            rate: vec![0.0; n],
        }
    }

    /// Number of rotors, also the number of extra states.
    pub fn count(&self) -> usize {
        self.command_rad_s.len()
    }

    /// Current speeds given the lag states `x`; writes the motor-lag rates into `dx`.
    /// Returns the rotors' wrench on the body for body rate `w_B`.
    pub fn evaluate(&mut self, x: &[f64], dx: &mut [f64], w_B: &Vector3<f64>) -> BodyWrench {
        let rotors = self.vehicle.rotors();
        let n = rotors.len();
        // Equal lengths up front, so the loop below runs without bounds checks.
        let (speed, rate, dx) = (&mut self.speed[..n], &mut self.rate[..n], &mut dx[..n]);
        let (command, failed, x) = (&self.command_rad_s[..n], &self.failed[..n], &x[..n]);
        for i in 0..n {
            let rotor = &rotors[i];
            let target = if failed[i] {
                0.0
            } else {
                rotor.clamp_speed_rad_s(command[i])
            };
            (speed[i], rate[i]) = if rotor.has_motor_lag() {
                (x[i], (target - x[i]) / rotor.time_constant_s)
            } else {
                (target, 0.0)
            };
            dx[i] = rate[i];
        }
        self.vehicle.body_wrench(speed, rate, w_B)
    }

    /// Speeds of the last `evaluate` (rad/s).
    pub fn speeds(&self) -> &[f64] {
        &self.speed
    }

    /// Speeds implied by the states `x` and the held commands, without evaluating rates.
    pub fn speeds_now(&self, x: &[f64], out: &mut [f64]) {
        for (i, rotor) in self.vehicle.rotors().iter().enumerate() {
            out[i] = if rotor.has_motor_lag() {
                x[i]
            } else {
                self.target_rad_s(i, rotor)
            };
        }
    }

    /// The speed rotor `i` is driven towards: its clamped command, or zero once it has
    /// failed (a failed motor spins down with its lag).
    fn target_rad_s(&self, i: usize, rotor: &crate::vehicle::Rotor) -> f64 {
        if self.failed[i] {
            0.0
        } else {
            rotor.clamp_speed_rad_s(self.command_rad_s[i])
        }
    }
}
