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
    command_rad_s: Vec<f64>,
    /// Rotors that have failed (speed forced to zero).
    failed: Vec<bool>,
    /// What each motor is driven towards, from the two above (see [`Self::target_rad_s`]):
    /// kept current by the setters, so the stages of a step do not clamp again.
    target_rad_s: Vec<f64>,
    speed: Vec<f64>,
    rate: Vec<f64>,
}

impl RotorBank {
    /// All rotors commanded to `initial_speed_rad_s`.
    pub fn new(vehicle: Vehicle, initial_speed_rad_s: &[f64]) -> Self {
        let n = vehicle.rotor_count();
        let mut bank = Self {
            vehicle,
            command_rad_s: vec![0.0; n],
            failed: vec![false; n],
            target_rad_s: vec![0.0; n],
            speed: vec![0.0; n],
            rate: vec![0.0; n],
        };
        bank.set_commands(initial_speed_rad_s);
        bank
    }

    /// Number of rotors, also the number of extra states.
    pub fn count(&self) -> usize {
        self.command_rad_s.len()
    }

    /// Holds `command_rad_s` (one per rotor) until the next call.
    ///
    /// # Panics
    /// If the length is not the rotor count (a caller bug).
    pub fn set_commands(&mut self, command_rad_s: &[f64]) {
        self.command_rad_s.copy_from_slice(command_rad_s);
        self.update_targets();
    }

    /// The held speed commands (rad/s).
    pub fn commands(&self) -> &[f64] {
        &self.command_rad_s
    }

    /// Marks rotor `i` as failed: from now on it is driven to zero speed.
    pub fn fail(&mut self, i: usize) {
        self.failed[i] = true;
        self.update_targets();
    }

    /// Which rotors have failed.
    pub fn failed(&self) -> &[bool] {
        &self.failed
    }

    /// The speed each rotor is driven towards: its clamped command, or zero once it has
    /// failed (a failed motor spins down with its lag).
    fn update_targets(&mut self) {
        let rotors = self.vehicle.rotors();
        for (i, target) in self.target_rad_s.iter_mut().enumerate() {
            *target = match self.failed[i] {
                true => 0.0,
                false => rotors[i].clamp_speed_rad_s(self.command_rad_s[i]),
            };
        }
    }

    /// Current speeds given the lag states `x`; writes the motor-lag rates into `dx`.
    /// Returns the rotors' wrench on the body for body rate `w_B`.
    pub fn evaluate(&mut self, x: &[f64], dx: &mut [f64], w_B: &Vector3<f64>) -> BodyWrench {
        let rotors = self.vehicle.rotors();
        let n = rotors.len();
        // Equal lengths up front, so the loop below runs without bounds checks.
        let (speed, rate, dx) = (&mut self.speed[..n], &mut self.rate[..n], &mut dx[..n]);
        let (target, x) = (&self.target_rad_s[..n], &x[..n]);
        for i in 0..n {
            let rotor = &rotors[i];
            (speed[i], rate[i]) = if rotor.has_motor_lag() {
                (x[i], (target[i] - x[i]) / rotor.time_constant_s)
            } else {
                (target[i], 0.0)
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
                self.target_rad_s[i]
            };
        }
    }
}
