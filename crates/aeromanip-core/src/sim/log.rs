//! The time series a simulation records, column by column, at the log rate.
//!
//! Columns are preallocated for the whole run, so recording allocates nothing. Arrays of
//! per-joint or per-rotor values are stored row-major: sample `k`, joint `j` is at
//! `k * joint_count + j`.

use serde::{Deserialize, Serialize};
use std::collections::TryReserveError;

/// Allocation outcome of a control sample, as stored in the log.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AllocationCode {
    /// Every rotor within its limits.
    Solved = 0,
    /// Some rotor at a limit; the wrench asked for could not be produced exactly.
    Saturated = 1,
    /// The QP failed and the clipped pseudo-inverse was used.
    FellBack = 2,
}

/// Recorded signals of one run.
#[derive(Debug, Default, Serialize)]
pub struct SimLog {
    /// Names of the arm joints (columns of the joint arrays).
    pub joint_names: Vec<String>,
    /// Number of rotors (columns of the rotor arrays).
    pub rotor_count: usize,
    /// Integration step (ns); log time of sample k is `step[k] * step_ns`.
    pub step_ns: u64,
    /// Step counter of each sample.
    pub step: Vec<u64>,
    /// Time of each sample (s): the MCAP log time `step × step_ns` ns over 1e9, bit for
    /// bit, when the step is a whole number of nanoseconds (`Simulation::time_s`), so
    /// that a sample at 2.002 s reads `2.002`, not `2.0020000000000002`.
    pub time_s: Vec<f64>,
    /// UAV CoM position in the world `p_WB` (m).
    pub position_m: Vec<[f64; 3]>,
    /// UAV CoM velocity in world axes (m/s).
    pub velocity_m_s: Vec<[f64; 3]>,
    /// Roll, pitch, yaw (ZYX Euler angles of B in W, rad).
    pub attitude_rad: Vec<[f64; 3]>,
    /// Body angular velocity ω_B (rad/s).
    pub angular_velocity_rad_s: Vec<[f64; 3]>,
    /// Orientation quaternion of B in W (x, y, z, w).
    pub quaternion_xyzw: Vec<[f64; 4]>,
    /// Arm joint positions (rad; m for a prismatic joint), row-major samples × joints.
    pub joint_position_rad: Vec<f64>,
    /// Arm joint rates (rad/s; m/s for a prismatic joint), row-major samples × joints.
    pub joint_velocity_rad_s: Vec<f64>,
    /// Arm joint torques (N·m; N for a prismatic joint), row-major samples × joints.
    pub joint_torque_n_m: Vec<f64>,
    /// Rotor speeds (rad/s), row-major samples × rotors.
    pub rotor_speed_rad_s: Vec<f64>,
    /// Rotor thrusts (N), row-major samples × rotors.
    pub rotor_thrust_n: Vec<f64>,
    /// Force the arm exerts on the UAV, body axes (N): its mount's reaction, the arm's
    /// weight included (in the decoupled model, stage A's sliding base's).
    pub reaction_force_n: Vec<[f64; 3]>,
    /// Torque the arm exerts on the UAV about its CoM, body axes (N·m), as the force.
    pub reaction_torque_n_m: Vec<[f64; 3]>,
    /// External force on the UAV from the sample on, world axes (N): the scenario's
    /// disturbances active then plus the one set by `Simulation::set_external_wrench`
    /// (set between steps, it shows from the next sample); zero without one. At the
    /// run's last sample, the one over its last step.
    pub external_force_n: Vec<[f64; 3]>,
    /// External torque with that force, world axes (N·m), at the airframe's origin.
    pub external_torque_n_m: Vec<[f64; 3]>,
    /// The airframe's aerodynamic drag at the sample (the vehicle's `[drag]` in the
    /// scenario's `[wind]`), world axes (N), at the airframe's origin; zero without drag.
    pub drag_force_n: Vec<[f64; 3]>,
    /// Controller outputs U1 (N), U2, U3, U4 (N·m).
    pub control_u: Vec<[f64; 4]>,
    /// Allocation outcome of the latest control sample.
    pub allocation_status: Vec<AllocationCode>,
    /// Number of rotors at a limit after allocation.
    pub saturated_rotors: Vec<u32>,
}

/// A copy of `v` with its capacity, not only its length (as `Vec::clone` gives).
pub(crate) fn clone_with_room<T: Clone>(v: &Vec<T>) -> Vec<T> {
    let mut copy = Vec::with_capacity(v.capacity());
    copy.extend_from_slice(v);
    copy
}

/// A clone keeps each column's capacity, where a derived one keeps only its length: the
/// room reserved for the rest of the run is what lets recording allocate nothing, in a
/// branch of a simulation as in the original.
impl Clone for SimLog {
    fn clone(&self) -> Self {
        Self {
            joint_names: self.joint_names.clone(),
            rotor_count: self.rotor_count,
            step_ns: self.step_ns,
            step: clone_with_room(&self.step),
            time_s: clone_with_room(&self.time_s),
            position_m: clone_with_room(&self.position_m),
            velocity_m_s: clone_with_room(&self.velocity_m_s),
            attitude_rad: clone_with_room(&self.attitude_rad),
            angular_velocity_rad_s: clone_with_room(&self.angular_velocity_rad_s),
            quaternion_xyzw: clone_with_room(&self.quaternion_xyzw),
            joint_position_rad: clone_with_room(&self.joint_position_rad),
            joint_velocity_rad_s: clone_with_room(&self.joint_velocity_rad_s),
            joint_torque_n_m: clone_with_room(&self.joint_torque_n_m),
            rotor_speed_rad_s: clone_with_room(&self.rotor_speed_rad_s),
            rotor_thrust_n: clone_with_room(&self.rotor_thrust_n),
            reaction_force_n: clone_with_room(&self.reaction_force_n),
            reaction_torque_n_m: clone_with_room(&self.reaction_torque_n_m),
            external_force_n: clone_with_room(&self.external_force_n),
            external_torque_n_m: clone_with_room(&self.external_torque_n_m),
            drag_force_n: clone_with_room(&self.drag_force_n),
            control_u: clone_with_room(&self.control_u),
            allocation_status: clone_with_room(&self.allocation_status),
            saturated_rotors: clone_with_room(&self.saturated_rotors),
        }
    }
}

impl SimLog {
    /// An empty log with room for `capacity` samples, or the allocator's refusal (a run
    /// too long for this machine's memory) instead of an abort.
    pub fn with_capacity(
        joint_names: Vec<String>,
        rotor_count: usize,
        step_ns: u64,
        capacity: usize,
    ) -> Result<Self, TryReserveError> {
        fn room<T>(n: usize) -> Result<Vec<T>, TryReserveError> {
            let mut v = Vec::new();
            v.try_reserve_exact(n)?;
            Ok(v)
        }
        let nj = joint_names.len();
        let per_sample = |k: usize| capacity.saturating_mul(k);
        Ok(Self {
            step: room(capacity)?,
            time_s: room(capacity)?,
            position_m: room(capacity)?,
            velocity_m_s: room(capacity)?,
            attitude_rad: room(capacity)?,
            angular_velocity_rad_s: room(capacity)?,
            quaternion_xyzw: room(capacity)?,
            joint_position_rad: room(per_sample(nj))?,
            joint_velocity_rad_s: room(per_sample(nj))?,
            joint_torque_n_m: room(per_sample(nj))?,
            rotor_speed_rad_s: room(per_sample(rotor_count))?,
            rotor_thrust_n: room(per_sample(rotor_count))?,
            reaction_force_n: room(capacity)?,
            reaction_torque_n_m: room(capacity)?,
            external_force_n: room(capacity)?,
            external_torque_n_m: room(capacity)?,
            drag_force_n: room(capacity)?,
            control_u: room(capacity)?,
            allocation_status: room(capacity)?,
            saturated_rotors: room(capacity)?,
            joint_names,
            rotor_count,
            step_ns,
        })
    }

    /// Every column has one entry per sample (times the joints or rotors), as a
    /// simulation records them: for a log that came from elsewhere (a file, a pickle).
    pub fn check_columns(&self) -> Result<(), String> {
        let n = self.step.len();
        let (nj, nr) = (n * self.joint_count(), n * self.rotor_count);
        let lengths = [
            ("time_s", self.time_s.len(), n),
            ("position_m", self.position_m.len(), n),
            ("velocity_m_s", self.velocity_m_s.len(), n),
            ("attitude_rad", self.attitude_rad.len(), n),
            (
                "angular_velocity_rad_s",
                self.angular_velocity_rad_s.len(),
                n,
            ),
            ("quaternion_xyzw", self.quaternion_xyzw.len(), n),
            ("joint_position_rad", self.joint_position_rad.len(), nj),
            ("joint_velocity_rad_s", self.joint_velocity_rad_s.len(), nj),
            ("joint_torque_n_m", self.joint_torque_n_m.len(), nj),
            ("rotor_speed_rad_s", self.rotor_speed_rad_s.len(), nr),
            ("rotor_thrust_n", self.rotor_thrust_n.len(), nr),
            ("reaction_force_n", self.reaction_force_n.len(), n),
            ("reaction_torque_n_m", self.reaction_torque_n_m.len(), n),
            ("external_force_n", self.external_force_n.len(), n),
            ("external_torque_n_m", self.external_torque_n_m.len(), n),
            ("drag_force_n", self.drag_force_n.len(), n),
            ("control_u", self.control_u.len(), n),
            ("allocation_status", self.allocation_status.len(), n),
            ("saturated_rotors", self.saturated_rotors.len(), n),
        ];
        match lengths.iter().find(|(_, len, want)| len != want) {
            Some((name, len, want)) => Err(format!(
                "log column `{name}` has {len} entries, expected {want} ({n} samples)"
            )),
            None => Ok(()),
        }
    }

    /// Bytes one sample takes with `joint_count` joints and `rotor_count` rotors.
    pub fn bytes_per_sample(joint_count: usize, rotor_count: usize) -> usize {
        let f = std::mem::size_of::<f64>();
        // step; time, nine three-vectors, quaternion, U; status; saturation count; and
        // three values per joint and two per rotor.
        8 + f * (1 + 9 * 3 + 4 + 4) + 1 + 4 + f * (3 * joint_count + 2 * rotor_count)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.step.len()
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.step.is_empty()
    }

    /// Number of arm joints.
    pub fn joint_count(&self) -> usize {
        self.joint_names.len()
    }

    /// Log time of sample `k` (ns), from the integer step counter.
    pub fn log_time_ns(&self, k: usize) -> u64 {
        self.step[k] * self.step_ns
    }

    /// Joint positions of sample `k`.
    pub fn joints_at(&self, k: usize) -> &[f64] {
        let nj = self.joint_count();
        &self.joint_position_rad[k * nj..(k + 1) * nj]
    }

    /// Rotor speeds of sample `k`.
    pub fn rotor_speeds_at(&self, k: usize) -> &[f64] {
        let nr = self.rotor_count;
        &self.rotor_speed_rad_s[k * nr..(k + 1) * nr]
    }
}

#[cfg(test)]
mod tests {
    use crate::sim::{Scenario, Simulation};

    /// A simulation's log has whole columns; one cut short, or with a joint too many, is
    /// named with its length and the one expected.
    #[test]
    fn check_columns_names_a_column_of_the_wrong_length() {
        let sc = Scenario::builtin("swing-1dof").unwrap();
        let mut sim = Simulation::new(&sc).unwrap();
        sim.step_n(30).unwrap();
        let log = sim.log().clone();
        assert_eq!(log.check_columns(), Ok(()));
        let mut short = log.clone();
        short.control_u.pop();
        let e = short.check_columns().unwrap_err();
        assert_eq!(
            e,
            "log column `control_u` has 3 entries, expected 4 (4 samples)"
        );
        let mut extra = log;
        extra.joint_torque_n_m.push(0.0);
        let e = extra.check_columns().unwrap_err();
        assert!(
            e.starts_with("log column `joint_torque_n_m` has 5 entries, expected 4"),
            "{e}"
        );
    }
}
