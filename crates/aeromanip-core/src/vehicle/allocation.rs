//! Allocation matrices and the pseudo-inverse allocator.
//!
//! - The *wrench* allocation matrix (6×N) maps squared rotor speeds Ω² to the body wrench
//!   about the CoM in B, rows `[τx, τy, τz, Fx, Fy, Fz]` (angular first, as everywhere in
//!   aeromanip).
//! - The *control* allocation matrix `B` (4×N) maps Ω² to the control input
//!   `U = [U1 thrust along body +z (N), U2 roll, U3 pitch, U4 yaw torque (N·m)]`.
//!
//! Both are stored column by column in static `Vector6`/`Vector4`s so that products
//! allocate nothing. Allocators solve `B Ω² = U` for Ω² within the rotor limits.
//!
//! The pseudo-inverse used here is weighted by the rotors' limits: it minimises
//! `Σ (Ω_i² / Ω_max,i²)²` subject to `B Ω² = U`, i.e. `D (B D)⁺` with `D = diag(Ω_max²)`.
//! When every rotor has the same maximum speed (the S1000) that is exactly the
//! Moore–Penrose `B⁺`; with unequal limits it gives weaker rotors a smaller share.

use nalgebra::{DMatrix, Matrix4, Vector4, Vector6};

use super::error::VehicleError;
use super::rotor::Rotor;

/// Most rotors an allocator reports in its saturation bitmask.
pub const MAX_ROTORS: usize = 64;

/// Relative singular-value threshold below which the control allocation matrix is
/// considered rank deficient (after each row is scaled to unit maximum). The singular
/// values come from the eigenvalues of `M Mᵀ`, whose rounding (ε λ_max) puts an exactly
/// singular matrix's smallest at up to √ε σ_max ≈ 1.5e-8 σ_max: the threshold stays well
/// above that (at 1e-9, the S1000 with every rotor spinning one way passed as rank 4).
const RANK_TOLERANCE: f64 = 1e-6;

/// The rotors' allocation matrices, their limits and the limit-weighted pseudo-inverse.
#[derive(Debug, Clone)]
pub struct AllocationMatrix {
    /// Column i: body wrench `[τ; F]` in B per unit Ω_i², N·m/(rad/s)² and N/(rad/s)².
    wrench_columns: Vec<Vector6<f64>>,
    /// Column i: control input `[U1, U2, U3, U4]` per unit Ω_i².
    control_columns: Vec<Vector4<f64>>,
    /// Row i of the limit-weighted pseudo-inverse: `Ω_i² = row_i · U`.
    pseudo_inverse_rows: Vec<Vector4<f64>>,
    /// Lower bound on Ω_i², (rad/s)².
    speed_sq_min: Vec<f64>,
    /// Upper bound on Ω_i², (rad/s)².
    speed_sq_max: Vec<f64>,
}

impl AllocationMatrix {
    /// Builds the matrices from validated rotors. Fails when the rotors cannot produce
    /// every control input (rank of `B` below 4).
    pub fn from_rotors(rotors: &[Rotor]) -> Result<Self, VehicleError> {
        check_rotor_count(rotors.len())?;
        let wrench_columns: Vec<Vector6<f64>> = rotors
            .iter()
            .map(|rotor| {
                let w = rotor.wrench_per_speed_sq();
                Vector6::new(
                    w.torque_B.x,
                    w.torque_B.y,
                    w.torque_B.z,
                    w.force_B.x,
                    w.force_B.y,
                    w.force_B.z,
                )
            })
            .collect();
        let control_columns: Vec<Vector4<f64>> = wrench_columns
            .iter()
            .map(|w| Vector4::new(w[5], w[0], w[1], w[2]))
            .collect();
        let speed_sq_min = rotors.iter().map(|r| r.speed_min_rad_s.powi(2)).collect();
        let speed_sq_max: Vec<f64> = rotors.iter().map(|r| r.speed_max_rad_s.powi(2)).collect();
        let scaled = scaled_control_matrix(&control_columns, &speed_sq_max);
        check_full_rank(&scaled)?;
        let pseudo_inverse_rows = limit_weighted_pseudo_inverse(&scaled, &speed_sq_max);
        Ok(AllocationMatrix {
            wrench_columns,
            control_columns,
            pseudo_inverse_rows,
            speed_sq_min,
            speed_sq_max,
        })
    }

    /// Number of rotors N.
    pub fn rotor_count(&self) -> usize {
        self.control_columns.len()
    }

    /// The 6×N wrench allocation matrix, rows `[τx, τy, τz, Fx, Fy, Fz]` per unit Ω²
    /// (a copy, for inspection; allocates).
    pub fn wrench_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(6, self.rotor_count(), |row, col| {
            self.wrench_columns[col][row]
        })
    }

    /// The 4×N control allocation matrix `B`, rows `[U1, U2, U3, U4]` per unit Ω²
    /// (a copy, for inspection; allocates).
    pub fn control_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(4, self.rotor_count(), |row, col| {
            self.control_columns[col][row]
        })
    }

    /// The N×4 limit-weighted pseudo-inverse of `B` (a copy, for inspection; allocates).
    pub fn pseudo_inverse_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.rotor_count(), 4, |row, col| {
            self.pseudo_inverse_rows[row][col]
        })
    }

    /// Columns of `B`: control input per unit Ω_i².
    pub fn control_columns(&self) -> &[Vector4<f64>] {
        &self.control_columns
    }

    /// Lower bounds on Ω², (rad/s)².
    pub fn speed_sq_min(&self) -> &[f64] {
        &self.speed_sq_min
    }

    /// Upper bounds on Ω², (rad/s)².
    pub fn speed_sq_max(&self) -> &[f64] {
        &self.speed_sq_max
    }

    /// Body wrench `[τ; F]` in B of squared speeds `speed_sq` ((rad/s)²), without the
    /// gyroscopic and spin-up terms.
    pub fn wrench(&self, speed_sq: &[f64]) -> Vector6<f64> {
        assert_eq!(speed_sq.len(), self.rotor_count(), "one Ω² per rotor");
        self.wrench_columns
            .iter()
            .zip(speed_sq)
            .map(|(c, &x)| c * x)
            .sum()
    }

    /// Control input `B Ω²` of squared speeds `speed_sq` ((rad/s)²).
    pub fn control_input(&self, speed_sq: &[f64]) -> Vector4<f64> {
        assert_eq!(speed_sq.len(), self.rotor_count(), "one Ω² per rotor");
        self.control_columns
            .iter()
            .zip(speed_sq)
            .map(|(c, &x)| c * x)
            .sum()
    }

    /// Unclipped pseudo-inverse solution `Ω² = B⁺ U` written into `out_speed_sq`.
    pub fn pseudo_inverse_solve(&self, u: &Vector4<f64>, out_speed_sq: &mut [f64]) {
        assert_eq!(out_speed_sq.len(), self.rotor_count(), "one Ω² per rotor");
        for (out, row) in out_speed_sq.iter_mut().zip(&self.pseudo_inverse_rows) {
            *out = row.dot(u);
        }
    }

    /// Clips `speed_sq` into the rotor bounds in place; returns the bitmask of the rotors
    /// that were clipped (bit i for rotor i) by more than round-off: a billionth of the
    /// largest speed² bound. (A failed rotor's bounds close to zero, and the solution puts
    /// it there to within round-off: that is no saturation.)
    pub fn clip_to_bounds(&self, speed_sq: &mut [f64]) -> u64 {
        let tolerance = 1e-9 * self.speed_sq_max.iter().fold(0.0f64, |a, &b| a.max(b));
        let mut clipped = 0u64;
        let bounds = self.speed_sq_min.iter().zip(&self.speed_sq_max);
        for (i, (x, (&lo, &hi))) in speed_sq.iter_mut().zip(bounds).enumerate() {
            let inside = if x.is_nan() { lo } else { x.clamp(lo, hi) };
            if x.is_nan() || (inside - *x).abs() > tolerance {
                clipped |= 1 << i;
            }
            *x = inside;
        }
        clipped
    }

    /// Holds the speed commands `command_rad_s` (one per rotor) instead of allocating:
    /// writes their squares, limited to the rotor bounds, into `out_speed_sq` (a negative
    /// command is limited to the lower bound); a rotor marked in `failed` is held at zero
    /// whatever its command, and is not counted as saturated. The report's `produced` is
    /// the input the held speeds give, its `deficit` zero (no input was asked for); a
    /// rotor whose command was limited (by more than round-off, see
    /// [`Self::clip_to_bounds`]) is saturated. Use the vehicle's own matrix (its rotors'
    /// bounds), not an allocator's told of a failure.
    ///
    /// # Panics
    /// If a length is not the rotor count (a caller bug).
    pub fn hold_speeds(
        &self,
        command_rad_s: &[f64],
        failed: &[bool],
        out_speed_sq: &mut [f64],
    ) -> AllocationReport {
        let n = self.rotor_count();
        assert!(
            command_rad_s.len() == n && failed.len() == n && out_speed_sq.len() == n,
            "one command, failure flag and output per rotor"
        );
        for (x, w) in out_speed_sq.iter_mut().zip(command_rad_s) {
            // Signed, so that a negative command lies below every bound.
            *x = w * w.abs();
        }
        let mut saturated_rotors = self.clip_to_bounds(out_speed_sq);
        for (i, (x, _)) in out_speed_sq
            .iter_mut()
            .zip(failed)
            .enumerate()
            .filter(|(_, (_, f))| **f)
        {
            *x = 0.0;
            saturated_rotors &= !(1 << i);
        }
        let status = match saturated_rotors {
            0 => AllocationStatus::Solved,
            _ => AllocationStatus::Saturated,
        };
        AllocationReport {
            status,
            produced: self.control_input(out_speed_sq),
            deficit: Vector4::zeros(),
            saturated_rotors,
        }
    }

    /// Maximum thrust along body +z with every rotor at its maximum speed, N.
    #[allow(non_snake_case)]
    pub fn max_thrust_N(&self) -> f64 {
        self.control_input(&self.speed_sq_max)[0]
    }

    /// Half the range of each control input over the rotor box (`½ Σ_i |B_ki| Ω_max,i²`):
    /// a typical magnitude used to normalise allocation errors, `[N, N·m, N·m, N·m]`.
    pub fn typical_input_magnitude(&self) -> Vector4<f64> {
        let full_range: Vector4<f64> = self
            .control_columns
            .iter()
            .zip(&self.speed_sq_max)
            .map(|(c, &x_max)| c.abs() * x_max)
            .sum();
        // The thrust row is one-signed: its "half range" is the full range.
        Vector4::new(
            full_range[0],
            0.5 * full_range[1],
            0.5 * full_range[2],
            0.5 * full_range[3],
        )
    }
}

/// Fails for no rotors or more than [`MAX_ROTORS`].
pub(crate) fn check_rotor_count(count: usize) -> Result<(), VehicleError> {
    match count {
        0 => Err(VehicleError::NoRotors),
        n if n > MAX_ROTORS => Err(VehicleError::TooManyRotors {
            count: n,
            max: MAX_ROTORS,
        }),
        _ => Ok(()),
    }
}

/// `B D` with `D = diag(Ω_max²)`: the control matrix in rotor-normalised units.
fn scaled_control_matrix(control_columns: &[Vector4<f64>], speed_sq_max: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(4, control_columns.len(), |row, col| {
        control_columns[col][row] * speed_sq_max[col]
    })
}

/// Fails unless `scaled` (4×N) has rank 4. Rows are scaled to unit maximum first, so the
/// test does not depend on the units (N against N·m). The eigenvectors of `M Mᵀ` (4×4)
/// span the input space for any N; the weakest one is the unreachable direction.
fn check_full_rank(scaled: &DMatrix<f64>) -> Result<(), VehicleError> {
    let mut normalised = scaled.clone();
    for mut row in normalised.row_iter_mut() {
        let row_max = row.amax();
        if row_max > 0.0 {
            row /= row_max;
        }
    }
    let gram = &normalised * normalised.transpose();
    let gram = Matrix4::from_fn(|row, col| gram[(row, col)]);
    let eigen = gram.symmetric_eigen();
    let sigma = eigen.eigenvalues.map(|lambda| lambda.max(0.0).sqrt());
    let threshold = RANK_TOLERANCE * sigma.max().max(f64::MIN_POSITIVE);
    let rank = sigma.iter().filter(|&&s| s > threshold).count();
    if rank == 4 {
        return Ok(());
    }
    let weakest = eigen.eigenvectors.column(sigma.imin());
    Err(VehicleError::RankDeficient {
        rank,
        unreachable_direction: [weakest[0], weakest[1], weakest[2], weakest[3]],
    })
}

/// Rows of `D (B D)⁺`, `D = diag(Ω_max²)`, for a full-rank `scaled = B D`.
fn limit_weighted_pseudo_inverse(scaled: &DMatrix<f64>, speed_sq_max: &[f64]) -> Vec<Vector4<f64>> {
    let pinv = scaled
        .clone()
        .pseudo_inverse(0.0)
        .expect("pseudo_inverse only fails for a negative tolerance");
    (0..speed_sq_max.len())
        .map(|i| {
            Vector4::new(pinv[(i, 0)], pinv[(i, 1)], pinv[(i, 2)], pinv[(i, 3)]) * speed_sq_max[i]
        })
        .collect()
}

/// How an allocation went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AllocationStatus {
    /// The requested input is produced within the rotor limits.
    Solved,
    /// The rotor limits prevent producing the requested input; the report's deficit says
    /// by how much.
    Saturated,
    /// The optimiser failed; the clipped pseudo-inverse was used instead.
    FellBack,
}

/// What an allocator produced for one request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AllocationReport {
    /// How the allocation went.
    pub status: AllocationStatus,
    /// Control input the returned Ω² actually produce, `[N, N·m, N·m, N·m]`.
    pub produced: Vector4<f64>,
    /// Requested minus produced input, `[N, N·m, N·m, N·m]`.
    pub deficit: Vector4<f64>,
    /// Bit i set when rotor i was clipped to (or, for the QP, ends on) a speed bound.
    pub saturated_rotors: u64,
}

impl AllocationReport {
    /// Number of rotors at a bound.
    pub fn saturated_rotor_count(&self) -> u32 {
        self.saturated_rotors.count_ones()
    }
}

/// Maps a requested control input to squared rotor speeds within the rotor limits.
pub trait Allocator {
    /// Number of rotors N (length of `out_speed_sq`).
    fn rotor_count(&self) -> usize;

    /// Writes the squared rotor speeds Ω² ((rad/s)²) for input `u` = `[U1 (N), U2, U3, U4
    /// (N·m)]` into `out_speed_sq`, within `[Ω_min², Ω_max²]`. Allocates nothing.
    ///
    /// # Panics
    /// If `out_speed_sq.len() != self.rotor_count()` (a caller bug).
    fn allocate(&mut self, u: &Vector4<f64>, out_speed_sq: &mut [f64]) -> AllocationReport;
}

/// Rotor speeds (rad/s) from squared speeds, for the motor commands. Negative inputs
/// (which allocators never return) map to 0.
pub fn speeds_from_squared(speed_sq: &[f64], out_speed_rad_s: &mut [f64]) {
    assert_eq!(speed_sq.len(), out_speed_rad_s.len(), "one speed per Ω²");
    for (out, &x) in out_speed_rad_s.iter_mut().zip(speed_sq) {
        *out = x.max(0.0).sqrt();
    }
}

/// `Ω² = B⁺ U`, clipped to the rotor bounds. Fast (an N×4 product) and exact whenever no
/// rotor saturates; when one does, clipping distorts every input component.
#[derive(Debug, Clone)]
pub struct PseudoInverseAllocator {
    matrix: AllocationMatrix,
}

impl PseudoInverseAllocator {
    /// Precomputes `B⁺` (held in `matrix`).
    pub fn new(matrix: AllocationMatrix) -> Self {
        PseudoInverseAllocator { matrix }
    }

    /// The allocation matrices used.
    pub fn matrix(&self) -> &AllocationMatrix {
        &self.matrix
    }
}

impl Allocator for PseudoInverseAllocator {
    fn rotor_count(&self) -> usize {
        self.matrix.rotor_count()
    }

    fn allocate(&mut self, u: &Vector4<f64>, out_speed_sq: &mut [f64]) -> AllocationReport {
        clipped_pseudo_inverse(&self.matrix, u, out_speed_sq, AllocationStatus::Saturated)
    }
}

/// Clipped pseudo-inverse allocation, reported with `status_if_clipped` when a rotor was
/// clipped and `Solved` otherwise.
pub(crate) fn clipped_pseudo_inverse(
    matrix: &AllocationMatrix,
    u: &Vector4<f64>,
    out_speed_sq: &mut [f64],
    status_if_clipped: AllocationStatus,
) -> AllocationReport {
    matrix.pseudo_inverse_solve(u, out_speed_sq);
    let saturated_rotors = matrix.clip_to_bounds(out_speed_sq);
    let status = if saturated_rotors == 0 {
        AllocationStatus::Solved
    } else {
        status_if_clipped
    };
    report(matrix, u, out_speed_sq, status, saturated_rotors)
}

/// Builds a report from the final Ω².
pub(crate) fn report(
    matrix: &AllocationMatrix,
    u: &Vector4<f64>,
    speed_sq: &[f64],
    status: AllocationStatus,
    saturated_rotors: u64,
) -> AllocationReport {
    let produced = matrix.control_input(speed_sq);
    AllocationReport {
        status,
        produced,
        deficit: u - produced,
        saturated_rotors,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::rotors_body_wrench;
    use crate::vehicle::test_vehicle::s1000;
    use nalgebra::{Matrix4, Vector3};

    const GRAVITY_M_S2: f64 = 9.81;

    /// Held speeds give the input of `B Ω²` unchanged within the bounds, exactly the
    /// speed (√(ω²) = ω in IEEE arithmetic); a negative command and one past the top are
    /// held at the bounds and reported.
    #[test]
    fn held_speeds_are_limited_to_the_bounds_and_reported() {
        let allocator = s1000().pseudo_inverse_allocator();
        let matrix = allocator.matrix();
        let mut command = [391.5; 8];
        command[1] = -20.0;
        command[6] = 900.0;
        let mut speed_sq = [0.0; 8];
        let report = matrix.hold_speeds(&command, &[false; 8], &mut speed_sq);
        assert_eq!(report.status, AllocationStatus::Saturated);
        assert_eq!(report.saturated_rotors, 0b0100_0010);
        let mut speeds = [0.0; 8];
        speeds_from_squared(&speed_sq, &mut speeds);
        let mut held = command;
        (held[1], held[6]) = (0.0, 650.0);
        assert_eq!(speeds, held);
        assert_eq!(report.produced, matrix.control_input(&speed_sq));
        assert_eq!(report.deficit, Vector4::zeros());
        let inside = matrix.hold_speeds(&[391.5; 8], &[false; 8], &mut speed_sq);
        assert_eq!(
            (inside.status, inside.saturated_rotors),
            (AllocationStatus::Solved, 0)
        );
        let thrust = 8.0 * 7.2e-5 * 391.5f64.powi(2);
        assert!((inside.produced - Vector4::new(thrust, 0.0, 0.0, 0.0)).norm() < 1e-9);
        // A failed rotor is held at zero, whatever it was told, and is no saturation: the
        // thrust is the seven others'.
        let mut failed = [false; 8];
        failed[2] = true;
        let mut held = [391.5; 8];
        held[2] = 900.0;
        let one_out = matrix.hold_speeds(&held, &failed, &mut speed_sq);
        assert_eq!(
            (one_out.status, speed_sq[2]),
            (AllocationStatus::Solved, 0.0)
        );
        assert!((one_out.produced[0] - 7.0 / 8.0 * thrust).abs() < 1e-9);
    }

    #[test]
    fn hover_trim_gives_weight_and_zero_torque() {
        let vehicle = s1000();
        let weight_N = 9.0 * GRAVITY_M_S2;
        let mut allocator = vehicle.pseudo_inverse_allocator();
        let mut speed_sq = [0.0; 8];
        let report = allocator.allocate(&Vector4::new(weight_N, 0.0, 0.0, 0.0), &mut speed_sq);
        assert_eq!(report.status, AllocationStatus::Solved);
        let hover_speed = (weight_N / (8.0 * 7.2e-5)).sqrt();
        let mut speeds = [0.0; 8];
        speeds_from_squared(&speed_sq, &mut speeds);
        for speed in speeds {
            assert!(
                (speed - hover_speed).abs() < 1e-9,
                "{speed} vs {hover_speed}"
            );
        }
        let wrench = rotors_body_wrench(vehicle.rotors(), &speeds, &[0.0; 8], &Vector3::zeros());
        assert!((wrench.force_B - Vector3::new(0.0, 0.0, weight_N)).norm() < 1e-9);
        assert!(wrench.torque_B.norm() < 1e-9, "{:?}", wrench.torque_B);
        // Net spin of eq. (2) is zero at hover: no gyroscopic torque when rolling.
        let rolling = rotors_body_wrench(vehicle.rotors(), &speeds, &[0.0; 8], &Vector3::x());
        assert!(rolling.torque_B.norm() < 1e-9);
    }

    #[test]
    fn wrench_matrix_matches_rotor_model() {
        let vehicle = s1000();
        let matrix = vehicle.allocation();
        let speeds = [300.0, 320.0, 410.0, 390.0, 200.0, 500.0, 450.0, 380.0];
        let speed_sq = speeds.map(|s| s * s);
        let wrench = rotors_body_wrench(vehicle.rotors(), &speeds, &[0.0; 8], &Vector3::zeros());
        let from_matrix = matrix.wrench(&speed_sq);
        let expected = Vector6::new(
            wrench.torque_B.x,
            wrench.torque_B.y,
            wrench.torque_B.z,
            wrench.force_B.x,
            wrench.force_B.y,
            wrench.force_B.z,
        );
        assert!((from_matrix - expected).norm() < 1e-9);
        let (w, b) = (matrix.wrench_matrix(), matrix.control_matrix());
        for col in 0..8 {
            assert_eq!(
                [b[(0, col)], b[(1, col)], b[(2, col)], b[(3, col)]],
                [w[(5, col)], w[(0, col)], w[(1, col)], w[(2, col)]]
            );
        }
    }

    #[test]
    fn pseudo_inverse_is_a_right_inverse() {
        let matrix = s1000().allocation().clone();
        let product = matrix.control_matrix() * matrix.pseudo_inverse_matrix();
        let product = Matrix4::from_fn(|r, c| product[(r, c)]);
        assert!((product - Matrix4::identity()).norm() < 1e-9, "{product}");
        // Equal rotor limits: the limit-weighted pseudo-inverse is Moore–Penrose's.
        let moore_penrose = matrix.control_matrix().pseudo_inverse(0.0).unwrap();
        assert!((moore_penrose - matrix.pseudo_inverse_matrix()).norm() < 1e-9 * 1e5);
    }

    #[test]
    fn positive_yaw_speeds_up_clockwise_rotors() {
        // A cw rotor's drag reaction points along +z, so +U4 needs cw rotors faster.
        let vehicle = s1000();
        let mut allocator = vehicle.pseudo_inverse_allocator();
        let mut speed_sq = [0.0; 8];
        allocator.allocate(&Vector4::new(90.0, 0.0, 0.0, 0.5), &mut speed_sq);
        for (rotor, &x) in vehicle.rotors().iter().zip(&speed_sq) {
            let hover = 90.0 / (8.0 * 7.2e-5);
            match rotor.spin {
                crate::vehicle::Spin::Cw => assert!(x > hover),
                crate::vehicle::Spin::Ccw => assert!(x < hover),
            }
        }
        let mut speeds = [0.0; 8];
        speeds_from_squared(&speed_sq, &mut speeds);
        let wrench = vehicle.body_wrench(&speeds, &[0.0; 8], &Vector3::zeros());
        assert!((wrench.torque_B.z - 0.5).abs() < 1e-9);
    }

    #[test]
    fn clipping_reports_saturated_rotors() {
        let mut allocator = s1000().pseudo_inverse_allocator();
        let mut speed_sq = [0.0; 8];
        let report = allocator.allocate(&Vector4::new(88.0, 0.0, 0.0, 20.0), &mut speed_sq);
        assert_eq!(report.status, AllocationStatus::Saturated);
        assert_eq!(report.saturated_rotors, 0xff);
        assert_eq!(report.saturated_rotor_count(), 8);
        assert!(speed_sq.iter().all(|&x| (0.0..=650.0 * 650.0).contains(&x)));
        assert!(
            (report.deficit - (Vector4::new(88.0, 0.0, 0.0, 20.0) - report.produced)).norm()
                < 1e-12
        );
    }
}
