//! Thrust allocation as a bound-constrained QP, solved by clarabel.
//!
//! Variables are rotor-normalised squared speeds `y_i = Ω_i² / Ω_max,i²` and errors are
//! normalised by each input's typical magnitude `s` (see
//! [`AllocationMatrix::typical_input_magnitude`]), so every number the solver sees is of
//! order one. With `M = S⁻¹ B D` (`D = diag(Ω_max²)`), `t = S⁻¹ U` and priorities `p`:
//!
//! ```text
//! minimise   Σ_k p_k (M y − t)_k²  +  ε ‖P_N y‖²
//! subject to Ω_min,i² / Ω_max,i² ≤ y_i ≤ 1
//! ```
//!
//! `P_N = I − M⁺M` projects onto the null space of `M`. The regulariser therefore only
//! picks *which* of the equally good rotor combinations to use (the one closest to the
//! pseudo-inverse family) and never trades wrench accuracy for it: for a wrench the rotors
//! can produce without saturating, the optimum is exactly the pseudo-inverse solution.
//! (A plain `ε ‖y − y_hover‖²` would bias the produced wrench by `O(ε)`.)
//!
//! The interior-point answer is then *polished*: the bounds it found active are fixed and
//! the remaining unconstrained QP is solved directly (by `B⁺` when no bound is active, by
//! Cholesky with iterative refinement otherwise); the polished point is kept when it
//! satisfies the KKT conditions. That removes the barrier's `O(tolerance / ε)` error in
//! the null space, so results match the pseudo-inverse to round-off.
#![allow(non_snake_case)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, Vector4};
use serde::{Deserialize, Serialize};

use super::allocation::{
    clipped_pseudo_inverse, report, AllocationMatrix, AllocationReport, AllocationStatus, Allocator,
};
use super::error::{check_non_negative, check_positive, VehicleError};

/// Settings of the [`QpAllocator`]. Every field has a default, so a scenario file may
/// give only the ones it changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QpAllocatorSettings {
    /// Return the pseudo-inverse solution without calling the solver when it lies within
    /// the rotor bounds (it is then the QP optimum). Default `true`.
    pub fast_path: bool,
    /// Priorities `p` on the normalised errors of `[thrust, roll, pitch, yaw]`
    /// (dimensionless, > 0). Default `[1e4, 1e4, 1e4, 1]`: when the rotors saturate, keep
    /// thrust and attitude torques and give up yaw first (a multirotor's yaw authority is
    /// small and yaw errors are harmless near hover). The cost is quadratic, so the
    /// priority is soft: a yaw request `e` half-ranges beyond reach costs roughly
    /// `e · p_yaw / p_thrust` of the thrust scale. With `[100, 100, 100, 1]` a yaw request
    /// 13× the S1000's authority cost 27 N of thrust; with `1e4` it costs about 0.3 N.
    pub priority_weights: [f64; 4],
    /// Weight ε of the null-space regulariser (dimensionless, > 0, relative to the
    /// priorities). Default `1e-4`.
    pub null_space_weight: f64,
    /// clarabel's absolute and relative gap and feasibility tolerance (dimensionless).
    /// Default `1e-8`.
    pub solver_tolerance: f64,
    /// clarabel's iteration limit. Default `50` (typically 8–15 are used).
    pub max_iterations: u32,
    /// Polish the interior-point solution on its active set. Default `true`.
    pub polish: bool,
    /// Largest normalised input error `|U_k − (BΩ²)_k| / s_k` still reported as
    /// `Solved` rather than `Saturated` (dimensionless). Default `1e-4`.
    pub saturation_tolerance: f64,
}

impl Default for QpAllocatorSettings {
    fn default() -> Self {
        QpAllocatorSettings {
            fast_path: true,
            priority_weights: [1e4, 1e4, 1e4, 1.0],
            null_space_weight: 1e-4,
            solver_tolerance: 1e-8,
            max_iterations: 50,
            polish: true,
            saturation_tolerance: 1e-4,
        }
    }
}

impl QpAllocatorSettings {
    /// Checks every field; errors name it as `allocator.qp.<field>`, its scenario key.
    pub fn validate(&self) -> Result<(), VehicleError> {
        for (k, &w) in self.priority_weights.iter().enumerate() {
            check_positive(|| format!("allocator.qp.priority_weights[{k}]"), w)?;
        }
        check_positive(
            || "allocator.qp.null_space_weight".into(),
            self.null_space_weight,
        )?;
        check_positive(
            || "allocator.qp.solver_tolerance".into(),
            self.solver_tolerance,
        )?;
        check_non_negative(
            || "allocator.qp.saturation_tolerance".into(),
            self.saturation_tolerance,
        )?;
        if self.max_iterations == 0 {
            return Err(VehicleError::InvalidValue {
                field: "allocator.qp.max_iterations".into(),
                value: 0.0,
                requirement: "must be ≥ 1",
            });
        }
        Ok(())
    }

    fn clarabel_settings(&self) -> DefaultSettings<f64> {
        let tol = self.solver_tolerance;
        DefaultSettingsBuilder::default()
            .verbose(false)
            // Needed for update_q on a reused solver (see STACK.md).
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            // The problem is normalised by hand; without equilibration a reused solver
            // sees exactly the data a fresh one would (clarabel's cost scaling depends
            // on q), and it is faster.
            .equilibrate_enable(false)
            .tol_gap_abs(tol)
            .tol_gap_rel(tol)
            .tol_feas(tol)
            .max_iter(self.max_iterations)
            // The polish makes the final answer exact; clarabel's own refinement only
            // costs time here (~57 → ~43 µs per saturated call, release build).
            .iterative_refinement_enable(false)
            .build()
            .expect("every builder field has a default")
    }
}

/// Most active-set corrections the polish tries before keeping the interior-point iterate.
const POLISH_ROUNDS: usize = 4;

/// Bound-constrained least-squares allocator (see the module documentation).
///
/// One clarabel solver is built at construction and reused: each call only rewrites
/// the linear cost `q` through `update_q`. If clarabel fails, the clipped pseudo-inverse
/// is returned with status [`AllocationStatus::FellBack`].
pub struct QpAllocator {
    matrix: AllocationMatrix,
    settings: QpAllocatorSettings,
    /// Typical input magnitudes `s`, `[N, N·m, N·m, N·m]`.
    input_scale: Vector4<f64>,
    /// Row i: `q_i = −cost_rows[i] · U` (the cost's linear term per unit input).
    cost_rows: Vec<Vector4<f64>>,
    /// Hessian `H = MᵀWM + εP_N`, dense, row-major N×N.
    hessian: Vec<f64>,
    /// Lower bounds on y.
    y_min: Vec<f64>,
    /// Constraint data, kept to build a fresh solver.
    P: CscMatrix<f64>,
    A: CscMatrix<f64>,
    b: Vec<f64>,
    cones: [SupportedConeT<f64>; 1],
    /// `None` in a clone (clarabel's solver is not `Clone`): built again from the data
    /// above at the clone's first solve, which then solves bit for bit as the reused one
    /// would (`reused_solver_equals_fresh_solver`).
    solver: Option<DefaultSolver<f64>>,
    /// Workspace: linear cost q, written every call.
    q: Vec<f64>,
    /// Workspace for polishing: reduced KKT matrix, then its Cholesky factor (N×N).
    polish_matrix: Vec<f64>,
    /// Workspace for polishing: right-hand side, solution and refinement residual.
    polish_rhs: Vec<f64>,
    polish_solution: Vec<f64>,
    polish_residual: Vec<f64>,
    /// Workspace: the normalised solution y.
    y: Vec<f64>,
    /// Workspace: bit i set when bound i is active (upper), and the lower-bound mask.
    active_upper: u64,
    active_lower: u64,
}

impl Clone for QpAllocator {
    fn clone(&self) -> Self {
        QpAllocator {
            matrix: self.matrix.clone(),
            settings: self.settings.clone(),
            input_scale: self.input_scale,
            cost_rows: self.cost_rows.clone(),
            hessian: self.hessian.clone(),
            y_min: self.y_min.clone(),
            P: self.P.clone(),
            A: self.A.clone(),
            b: self.b.clone(),
            cones: self.cones.clone(),
            solver: None,
            q: self.q.clone(),
            polish_matrix: self.polish_matrix.clone(),
            polish_rhs: self.polish_rhs.clone(),
            polish_solution: self.polish_solution.clone(),
            polish_residual: self.polish_residual.clone(),
            y: self.y.clone(),
            active_upper: self.active_upper,
            active_lower: self.active_lower,
        }
    }
}

impl std::fmt::Debug for QpAllocator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpAllocator")
            .field("rotor_count", &self.matrix.rotor_count())
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}

impl QpAllocator {
    /// Builds the QP for `matrix` and its solver.
    pub fn new(
        matrix: AllocationMatrix,
        settings: QpAllocatorSettings,
    ) -> Result<Self, VehicleError> {
        settings.validate()?;
        let n = matrix.rotor_count();
        let input_scale = matrix.typical_input_magnitude();
        let M = normalised_control_matrix(&matrix, &input_scale);
        let weights = Vector4::from(settings.priority_weights);
        let hessian = hessian(&M, &weights, settings.null_space_weight);
        let cost_rows = (0..n)
            .map(|i| Vector4::from_fn(|k, _| M[(k, i)] * weights[k] / input_scale[k]))
            .collect();
        let y_min: Vec<f64> = (0..n)
            .map(|i| matrix.speed_sq_min()[i] / matrix.speed_sq_max()[i])
            .collect();
        let P = upper_triangle_csc(&hessian, n);
        let A = box_constraint_csc(n);
        let b: Vec<f64> = (0..n)
            .map(|_| 1.0)
            .chain(y_min.iter().map(|&lo| -lo))
            .collect();
        let q = vec![0.0; n];
        let cones = [SupportedConeT::NonnegativeConeT(2 * n)];
        let solver = build_solver(&P, &q, &A, &b, &cones, &settings)?;
        Ok(QpAllocator {
            matrix,
            settings,
            input_scale,
            cost_rows,
            hessian,
            y_min,
            P,
            A,
            b,
            cones,
            solver: Some(solver),
            q,
            polish_matrix: vec![0.0; n * n],
            polish_rhs: vec![0.0; n],
            polish_solution: vec![0.0; n],
            polish_residual: vec![0.0; n],
            y: vec![0.0; n],
            active_upper: 0,
            active_lower: 0,
        })
    }

    /// The allocation matrices used.
    pub fn matrix(&self) -> &AllocationMatrix {
        &self.matrix
    }

    /// The settings used.
    pub fn settings(&self) -> &QpAllocatorSettings {
        &self.settings
    }

    /// Replaces the solver by a freshly built one (with the current cost), as if the
    /// allocator had just been constructed. For tests that reuse equals rebuild.
    pub fn rebuild_solver(&mut self) -> Result<(), VehicleError> {
        self.solver = None;
        self.ensure_solver()
    }

    /// Builds the solver if this allocator is a clone.
    fn ensure_solver(&mut self) -> Result<(), VehicleError> {
        if self.solver.is_none() {
            let (P, A, b, cones) = (&self.P, &self.A, &self.b, &self.cones);
            self.solver = Some(build_solver(P, &self.q, A, b, cones, &self.settings)?);
        }
        Ok(())
    }

    /// Sets the linear cost for input `u` in the workspace `q`.
    fn write_cost(&mut self, u: &Vector4<f64>) {
        for (q, row) in self.q.iter_mut().zip(&self.cost_rows) {
            *q = -row.dot(u);
        }
    }

    /// Runs clarabel on the current cost; on success leaves its solution in `self.y` and
    /// the active bounds in the masks.
    fn solve_qp(&mut self) -> bool {
        if self.ensure_solver().is_err() {
            return false;
        }
        let Some(solver) = self.solver.as_mut() else {
            return false;
        };
        if solver.update_q(&self.q).is_err() {
            return false;
        }
        solver.solve();
        let solution = &solver.solution;
        if !matches!(
            solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            return false;
        }
        let n = self.y.len();
        self.y.copy_from_slice(&solution.x);
        // A bound is active where its multiplier exceeds its slack.
        let (z, s) = (&solution.z, &solution.s);
        self.active_upper = (0..n).filter(|&i| z[i] > s[i]).fold(0, |m, i| m | 1 << i);
        self.active_lower = (0..n)
            .filter(|&i| z[n + i] > s[n + i])
            .fold(0, |m, i| m | 1 << i)
            & !self.active_upper;
        true
    }

    /// Replaces the interior-point iterate by the exact optimum on its active set.
    ///
    /// Fixes the active bounds, solves the remaining unconstrained QP, and checks the KKT
    /// conditions; where they fail (the interior point's active set is only a guess near
    /// degenerate bounds) the offending bounds are freed or added and the solve repeated,
    /// up to [`POLISH_ROUNDS`] times. Without success the interior-point iterate stays.
    fn polish(&mut self, u: &Vector4<f64>) {
        let (mut upper, mut lower) = (self.active_upper, self.active_lower);
        for _ in 0..POLISH_ROUNDS {
            let solved = if upper | lower == 0 {
                self.solve_unconstrained(u);
                true
            } else {
                self.solve_with_fixed_bounds(upper, lower)
            };
            if !solved {
                return;
            }
            match self.corrected_active_set(upper, lower) {
                None => {
                    self.y.copy_from_slice(&self.polish_solution);
                    self.active_upper = upper;
                    self.active_lower = lower;
                    return;
                }
                Some((new_upper, new_lower)) => (upper, lower) = (new_upper, new_lower),
            }
        }
    }

    /// With no bound active the optimum is the pseudo-inverse solution `y = M⁺t` (the
    /// regulariser vanishes on it). Computing it from `B⁺` directly avoids the
    /// ill-conditioned `H` (condition ~ p_max/ε ≈ 1e8), whose round-off would otherwise
    /// leave ~1e-8 relative error in the null space.
    fn solve_unconstrained(&mut self, u: &Vector4<f64>) {
        self.matrix
            .pseudo_inverse_solve(u, &mut self.polish_solution);
        for (y, &x_max) in self
            .polish_solution
            .iter_mut()
            .zip(self.matrix.speed_sq_max())
        {
            *y /= x_max;
        }
    }

    /// Solves the QP with the bounds in `upper`/`lower` fixed into `polish_solution`;
    /// false if the reduced Hessian is not positive definite (it always is, in exact
    /// arithmetic).
    fn solve_with_fixed_bounds(&mut self, upper: u64, lower: u64) -> bool {
        self.write_polish_system(upper, lower);
        if !cholesky_factor_in_place(&mut self.polish_matrix, self.y.len()) {
            return false;
        }
        self.polish_solution.copy_from_slice(&self.polish_rhs);
        cholesky_solve_in_place(&self.polish_matrix, &mut self.polish_solution);
        // H is ill-conditioned by design (priorities 1e4 against ε = 1e-4): iterative
        // refinement recovers the digits the factorisation loses.
        for _ in 0..2 {
            self.write_polish_residual(upper | lower);
            cholesky_solve_in_place(&self.polish_matrix, &mut self.polish_residual);
            for (y, dy) in self.polish_solution.iter_mut().zip(&self.polish_residual) {
                *y += dy;
            }
        }
        true
    }

    /// The value a fixed variable takes.
    fn fixed_value(&self, i: usize, upper: u64) -> f64 {
        if upper & (1 << i) != 0 {
            1.0
        } else {
            self.y_min[i]
        }
    }

    /// The reduced system `K y = rhs`: free rows of H with the fixed variables moved to
    /// the right-hand side, identity rows for the fixed ones. Row-major, symmetric.
    fn write_polish_system(&mut self, upper: u64, lower: u64) {
        let n = self.y.len();
        let fixed = upper | lower;
        for i in 0..n {
            if fixed & (1 << i) != 0 {
                let row = &mut self.polish_matrix[i * n..(i + 1) * n];
                row.fill(0.0);
                row[i] = 1.0;
                self.polish_rhs[i] = self.fixed_value(i, upper);
                continue;
            }
            let mut rhs = -self.q[i];
            for j in 0..n {
                let h = self.hessian[i * n + j];
                if fixed & (1 << j) != 0 {
                    self.polish_matrix[i * n + j] = 0.0;
                    rhs -= h * self.fixed_value(j, upper);
                } else {
                    self.polish_matrix[i * n + j] = h;
                }
            }
            self.polish_rhs[i] = rhs;
        }
    }

    /// `rhs − K y` for the current polish solution (K rebuilt from H, as the matrix
    /// buffer now holds the factor).
    fn write_polish_residual(&mut self, fixed: u64) {
        let n = self.y.len();
        let y = &self.polish_solution;
        for i in 0..n {
            let k_y = if fixed & (1 << i) != 0 {
                y[i]
            } else {
                (0..n)
                    .filter(|&j| fixed & (1 << j) == 0)
                    .map(|j| self.hessian[i * n + j] * y[j])
                    .sum()
            };
            self.polish_residual[i] = self.polish_rhs[i] - k_y;
        }
    }

    /// `None` when `polish_solution` satisfies the KKT conditions for the active set
    /// (`upper`, `lower`); otherwise the active set with each violation corrected: a
    /// bound whose multiplier has the wrong sign is freed, a free variable beyond a bound
    /// is fixed to it.
    fn corrected_active_set(&self, upper: u64, lower: u64) -> Option<(u64, u64)> {
        const TOL: f64 = 1e-9;
        let y = &self.polish_solution;
        let n = y.len();
        let (mut new_upper, mut new_lower) = (upper, lower);
        for i in 0..n {
            let bit = 1u64 << i;
            let gradient: f64 =
                (0..n).map(|j| self.hessian[i * n + j] * y[j]).sum::<f64>() + self.q[i];
            // At an upper bound the objective must decrease upward (gradient ≤ 0).
            if upper & bit != 0 && gradient > TOL {
                new_upper &= !bit;
            } else if lower & bit != 0 && gradient < -TOL {
                new_lower &= !bit;
            } else if (upper | lower) & bit == 0 {
                if y[i] > 1.0 + TOL {
                    new_upper |= bit;
                } else if y[i] < self.y_min[i] - TOL {
                    new_lower |= bit;
                }
            }
        }
        (new_upper != upper || new_lower != lower).then_some((new_upper, new_lower))
    }

    /// Ω² from `self.y`, clipped into the bounds (the interior-point iterate may sit a
    /// round-off outside them).
    fn write_speed_sq(&self, out_speed_sq: &mut [f64]) {
        let limits = self
            .matrix
            .speed_sq_min()
            .iter()
            .zip(self.matrix.speed_sq_max());
        for ((out, &y), (&lo, &hi)) in out_speed_sq.iter_mut().zip(&self.y).zip(limits) {
            *out = (y * hi).clamp(lo, hi);
        }
    }

    fn status_of(&self, deficit: &Vector4<f64>) -> AllocationStatus {
        let normalised = deficit.component_div(&self.input_scale);
        if normalised.amax() > self.settings.saturation_tolerance {
            AllocationStatus::Saturated
        } else {
            AllocationStatus::Solved
        }
    }
}

impl Allocator for QpAllocator {
    fn rotor_count(&self) -> usize {
        self.matrix.rotor_count()
    }

    fn allocate(&mut self, u: &Vector4<f64>, out_speed_sq: &mut [f64]) -> AllocationReport {
        assert_eq!(out_speed_sq.len(), self.rotor_count(), "one Ω² per rotor");
        if self.settings.fast_path {
            let pinv =
                clipped_pseudo_inverse(&self.matrix, u, out_speed_sq, AllocationStatus::Saturated);
            if pinv.status == AllocationStatus::Solved {
                return pinv;
            }
        }
        self.write_cost(u);
        // A non-finite request (a diverged controller) never reaches the solver.
        if !u.iter().all(|x| x.is_finite()) || !self.solve_qp() {
            let fallback =
                clipped_pseudo_inverse(&self.matrix, u, out_speed_sq, AllocationStatus::FellBack);
            return AllocationReport {
                status: AllocationStatus::FellBack,
                ..fallback
            };
        }
        if self.settings.polish {
            self.polish(u);
        }
        self.write_speed_sq(out_speed_sq);
        let saturated = self.active_upper | self.active_lower;
        let mut result = report(
            &self.matrix,
            u,
            out_speed_sq,
            AllocationStatus::Solved,
            saturated,
        );
        result.status = self.status_of(&result.deficit);
        result
    }
}

/// `M = S⁻¹ B D`: the control matrix in normalised units (4×N).
fn normalised_control_matrix(
    matrix: &AllocationMatrix,
    input_scale: &Vector4<f64>,
) -> DMatrix<f64> {
    DMatrix::from_fn(4, matrix.rotor_count(), |k, i| {
        matrix.control_columns()[i][k] * matrix.speed_sq_max()[i] / input_scale[k]
    })
}

/// `H = Mᵀ W M + ε (I − M⁺M)`, row-major N×N. Positive definite for a full-rank `M`.
fn hessian(M: &DMatrix<f64>, weights: &Vector4<f64>, epsilon: f64) -> Vec<f64> {
    let n = M.ncols();
    let weighted = DMatrix::from_fn(4, n, |k, i| M[(k, i)] * weights[k]);
    let pinv = M
        .clone()
        .pseudo_inverse(0.0)
        .expect("non-negative tolerance");
    let null_projector = DMatrix::identity(n, n) - pinv * M;
    let H = M.transpose() * weighted + null_projector * epsilon;
    // Symmetrise away round-off so the upper triangle describes H exactly.
    let H = (&H + H.transpose()) * 0.5;
    (0..n * n).map(|idx| H[(idx / n, idx % n)]).collect()
}

/// The upper triangle of a dense symmetric row-major N×N matrix, keeping every entry
/// (zeros included) so the sparsity pattern is fixed.
fn upper_triangle_csc(dense: &[f64], n: usize) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::with_capacity(n * (n + 1) / 2);
    let mut nzval = Vec::with_capacity(n * (n + 1) / 2);
    colptr.push(0);
    for col in 0..n {
        for row in 0..=col {
            rowval.push(row);
            nzval.push(dense[row * n + col]);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

/// `A = [I; −I]` (2N×N), so `A y + s = b`, `s ≥ 0` reads `y ≤ 1`, `−y ≤ −y_min`.
fn box_constraint_csc(n: usize) -> CscMatrix<f64> {
    let colptr = (0..=n).map(|col| 2 * col).collect();
    let rowval = (0..n).flat_map(|col| [col, n + col]).collect();
    let nzval = (0..n).flat_map(|_| [1.0, -1.0]).collect();
    CscMatrix::new(2 * n, n, colptr, rowval, nzval)
}

fn build_solver(
    P: &CscMatrix<f64>,
    q: &[f64],
    A: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    settings: &QpAllocatorSettings,
) -> Result<DefaultSolver<f64>, VehicleError> {
    DefaultSolver::new(P, q, A, b, cones, settings.clarabel_settings()).map_err(|e| {
        VehicleError::Solver {
            message: e.to_string(),
        }
    })
}

/// Overwrites the lower triangle of a symmetric positive definite row-major `K` (n×n)
/// with its Cholesky factor L (`K = L Lᵀ`). Returns false if `K` is not positive
/// definite. Allocates nothing.
fn cholesky_factor_in_place(K: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let diag = K[j * n + j] - (0..j).map(|k| K[j * n + k].powi(2)).sum::<f64>();
        if diag.is_nan() || diag <= 0.0 {
            return false;
        }
        let l_jj = diag.sqrt();
        K[j * n + j] = l_jj;
        for i in j + 1..n {
            let dot: f64 = (0..j).map(|k| K[i * n + k] * K[j * n + k]).sum();
            K[i * n + j] = (K[i * n + j] - dot) / l_jj;
        }
    }
    true
}

/// Solves `L Lᵀ x = rhs` in place with the factor from [`cholesky_factor_in_place`].
fn cholesky_solve_in_place(L: &[f64], rhs: &mut [f64]) {
    let n = rhs.len();
    for i in 0..n {
        let dot: f64 = (0..i).map(|k| L[i * n + k] * rhs[k]).sum();
        rhs[i] = (rhs[i] - dot) / L[i * n + i];
    }
    for i in (0..n).rev() {
        let dot: f64 = (i + 1..n).map(|k| L[k * n + i] * rhs[k]).sum();
        rhs[i] = (rhs[i] - dot) / L[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::test_vehicle::s1000;
    use crate::vehicle::{speeds_from_squared, PseudoInverseAllocator};

    /// SplitMix64: a tiny seeded generator, so every run draws the same wrenches.
    struct SplitMix64(u64);

    impl SplitMix64 {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        }

        /// Uniform in [lo, hi).
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }

        /// A wrench around hover, each component scaled by `spread`.
        fn wrench(&mut self, spread: f64) -> Vector4<f64> {
            Vector4::new(
                88.3 * (1.0 + spread * self.uniform(-0.7, 0.7)),
                spread * self.uniform(-15.0, 15.0),
                spread * self.uniform(-15.0, 15.0),
                spread * self.uniform(-1.5, 1.5),
            )
        }
    }

    fn allocators(settings: QpAllocatorSettings) -> (PseudoInverseAllocator, QpAllocator) {
        let vehicle = s1000();
        (
            vehicle.pseudo_inverse_allocator(),
            vehicle.qp_allocator(settings).unwrap(),
        )
    }

    fn no_fast_path() -> QpAllocatorSettings {
        QpAllocatorSettings {
            fast_path: false,
            ..Default::default()
        }
    }

    fn max_speed_difference_rad_s(a_sq: &[f64], b_sq: &[f64]) -> f64 {
        let (mut a, mut b) = ([0.0; 8], [0.0; 8]);
        speeds_from_squared(a_sq, &mut a);
        speeds_from_squared(b_sq, &mut b);
        a.iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    }

    /// Σ p_k (deficit_k / s_k)²: the QP's wrench cost.
    fn weighted_cost(qp: &QpAllocator, report: &AllocationReport) -> f64 {
        let normalised = report.deficit.component_div(&qp.input_scale);
        let p = Vector4::from(qp.settings.priority_weights);
        normalised.component_mul(&normalised).dot(&p)
    }

    /// Wrenches whose pseudo-inverse solution lies within the rotor bounds.
    fn feasible_wrenches(count: usize) -> Vec<Vector4<f64>> {
        let (mut pinv, _) = allocators(QpAllocatorSettings::default());
        let mut rng = SplitMix64(0x5eed_0001);
        let mut out = [0.0; 8];
        std::iter::repeat_with(|| rng.wrench(1.0))
            .filter(|u| pinv.allocate(u, &mut out).status == AllocationStatus::Solved)
            .take(count)
            .collect()
    }

    #[test]
    fn feasible_wrenches_match_pseudo_inverse() {
        let (mut pinv, mut qp_fast) = allocators(QpAllocatorSettings::default());
        let (_, mut qp_solver) = allocators(no_fast_path());
        let (mut x_pinv, mut x_fast, mut x_solver) = ([0.0; 8], [0.0; 8], [0.0; 8]);
        for u in feasible_wrenches(200) {
            pinv.allocate(&u, &mut x_pinv);
            let fast = qp_fast.allocate(&u, &mut x_fast);
            let solved = qp_solver.allocate(&u, &mut x_solver);
            assert_eq!(
                x_fast, x_pinv,
                "the fast path returns the pseudo-inverse itself"
            );
            assert_eq!(fast.status, AllocationStatus::Solved);
            assert_eq!(solved.status, AllocationStatus::Solved, "{u:?}");
            let difference = max_speed_difference_rad_s(&x_pinv, &x_solver);
            assert!(
                difference < 1e-6,
                "{u:?}: speeds differ by {difference} rad/s"
            );
            assert!(
                solved.deficit.norm() < 1e-6 * u.norm(),
                "{:?}",
                solved.deficit
            );
        }
    }

    #[test]
    fn interior_point_alone_reproduces_wrench_but_not_null_space() {
        // Why polishing exists: without it the barrier leaves an O(tolerance / ε) error
        // in the null space of B (the wrench is still right).
        let settings = QpAllocatorSettings {
            polish: false,
            solver_tolerance: 1e-10,
            ..no_fast_path()
        };
        let (mut pinv, mut qp) = allocators(settings);
        let (mut x_pinv, mut x_qp) = ([0.0; 8], [0.0; 8]);
        let mut worst = 0.0f64;
        for u in feasible_wrenches(50) {
            pinv.allocate(&u, &mut x_pinv);
            let report = qp.allocate(&u, &mut x_qp);
            assert_eq!(report.status, AllocationStatus::Solved, "{u:?}");
            assert!(
                report.deficit.norm() < 1e-6 * u.norm(),
                "{:?}",
                report.deficit
            );
            worst = worst.max(max_speed_difference_rad_s(&x_pinv, &x_qp));
        }
        eprintln!("interior point alone: worst speed difference {worst:.3e} rad/s");
    }

    #[test]
    fn huge_yaw_keeps_thrust_and_attitude_within_bounds() {
        // Yaw 20 N·m is 13× the S1000's yaw authority at hover thrust.
        let (mut pinv, mut qp) = allocators(QpAllocatorSettings::default());
        let u = Vector4::new(9.0 * 9.81, 2.0, -1.0, 20.0);
        let (mut x_clip, mut x_qp) = ([0.0; 8], [0.0; 8]);
        let clipped = pinv.allocate(&u, &mut x_clip);
        let optimal = qp.allocate(&u, &mut x_qp);
        assert_eq!(optimal.status, AllocationStatus::Saturated);
        assert_ne!(optimal.saturated_rotors, 0);
        assert!(
            x_qp.iter().all(|&x| (0.0..=650.0 * 650.0).contains(&x)),
            "{x_qp:?}"
        );
        let thrust_error = |r: &AllocationReport| r.deficit[0].abs();
        let attitude_error = |r: &AllocationReport| r.deficit.fixed_rows::<2>(1).norm();
        assert!(thrust_error(&clipped) > 30.0, "{:?}", clipped.deficit);
        assert!(
            thrust_error(&optimal) < 0.01 * u[0],
            "{:?}",
            optimal.deficit
        );
        assert!(attitude_error(&optimal) < 0.01, "{:?}", optimal.deficit);
        assert!(attitude_error(&optimal) < attitude_error(&clipped));
        // Yaw is produced as far as the rotors allow at that thrust (2.2 N·m), same sign.
        assert!(optimal.produced[3] > 2.0, "{:?}", optimal.produced);
        eprintln!(
            "huge yaw: QP deficit {:?}, clipping deficit {:?}",
            optimal.deficit, clipped.deficit
        );
    }

    #[test]
    fn saturated_wrenches_cost_no_more_than_clipping() {
        let (mut pinv, mut qp) = allocators(QpAllocatorSettings::default());
        let mut rng = SplitMix64(0x5eed_0002);
        let (mut x_clip, mut x_qp) = ([0.0; 8], [0.0; 8]);
        let mut saturated = 0;
        for _ in 0..300 {
            let u = rng.wrench(4.0);
            let clipped = pinv.allocate(&u, &mut x_clip);
            let optimal = qp.allocate(&u, &mut x_qp);
            assert_ne!(optimal.status, AllocationStatus::FellBack, "{u:?}");
            assert!(x_qp.iter().all(|&x| (0.0..=650.0 * 650.0).contains(&x)));
            let (cost_qp, cost_clip) = (weighted_cost(&qp, &optimal), weighted_cost(&qp, &clipped));
            assert!(
                cost_qp <= cost_clip * (1.0 + 1e-9) + 1e-12,
                "{u:?}: {cost_qp} > {cost_clip}"
            );
            saturated += usize::from(optimal.status == AllocationStatus::Saturated);
        }
        assert!(
            saturated > 50,
            "only {saturated} saturated draws: widen the spread"
        );
    }

    #[test]
    fn reused_solver_equals_fresh_solver() {
        // Polishing off, so the interior-point iterates themselves are compared; without
        // equilibration they agree bit for bit.
        let settings = QpAllocatorSettings {
            polish: false,
            ..no_fast_path()
        };
        let (_, mut reused) = allocators(settings.clone());
        let (_, mut fresh) = allocators(settings);
        let mut rng = SplitMix64(0x5eed_0003);
        let (mut x_reused, mut x_fresh) = ([0.0; 8], [0.0; 8]);
        for i in 0..60 {
            let u = rng.wrench(if i % 2 == 0 { 1.0 } else { 4.0 });
            let a = reused.allocate(&u, &mut x_reused);
            fresh.write_cost(&u);
            fresh.rebuild_solver().unwrap();
            let b = fresh.allocate(&u, &mut x_fresh);
            assert_eq!(a.status, b.status);
            assert_eq!(x_reused, x_fresh, "draw {i}");
        }
    }

    /// A clone (its solver built again at its first solve) allocates bit for bit as the
    /// allocator it was cloned from, and apart from it.
    #[test]
    fn a_clone_allocates_as_its_original() {
        let (_, mut original) = allocators(no_fast_path());
        let mut rng = SplitMix64(0x5eed_0004);
        let mut x = [0.0; 8];
        for _ in 0..5 {
            original.allocate(&rng.wrench(4.0), &mut x);
        }
        let mut clone = original.clone();
        assert!(clone.solver.is_none());
        let (mut x_original, mut x_clone) = ([0.0; 8], [0.0; 8]);
        for i in 0..40 {
            let u = rng.wrench(if i % 2 == 0 { 1.0 } else { 4.0 });
            let a = original.allocate(&u, &mut x_original);
            let b = clone.allocate(&u, &mut x_clone);
            assert_eq!(a, b, "draw {i}");
            assert_eq!(
                x_original.map(f64::to_bits),
                x_clone.map(f64::to_bits),
                "draw {i}"
            );
        }
    }

    #[test]
    fn solver_failure_falls_back_to_clipped_pseudo_inverse() {
        let settings = QpAllocatorSettings {
            max_iterations: 1,
            ..no_fast_path()
        };
        let (mut pinv, mut qp) = allocators(settings);
        let u = Vector4::new(88.0, 0.0, 0.0, 20.0);
        let (mut x_clip, mut x_qp) = ([0.0; 8], [0.0; 8]);
        pinv.allocate(&u, &mut x_clip);
        let report = qp.allocate(&u, &mut x_qp);
        assert_eq!(report.status, AllocationStatus::FellBack);
        assert_eq!(x_qp, x_clip);
    }

    #[test]
    fn non_finite_request_falls_back_within_bounds() {
        let (_, mut qp) = allocators(no_fast_path());
        let mut x_qp = [0.0; 8];
        let report = qp.allocate(&Vector4::new(f64::NAN, 0.0, 0.0, 0.0), &mut x_qp);
        assert_eq!(report.status, AllocationStatus::FellBack);
        assert!(x_qp.iter().all(|&x| x == 0.0), "{x_qp:?}");
    }

    #[test]
    fn settings_errors_name_the_field() {
        let settings = QpAllocatorSettings {
            priority_weights: [1.0, 1.0, -2.0, 1.0],
            ..Default::default()
        };
        let message = s1000().qp_allocator(settings).unwrap_err().to_string();
        assert!(
            message.contains("allocator.qp.priority_weights[2] = -2.0"),
            "{message}"
        );
        let settings = QpAllocatorSettings {
            null_space_weight: 0.0,
            ..Default::default()
        };
        let message = settings.validate().unwrap_err().to_string();
        assert!(
            message.contains("allocator.qp.null_space_weight = 0.0"),
            "{message}"
        );
    }

    #[test]
    fn settings_deserialize_with_defaults() {
        let settings: QpAllocatorSettings = toml::from_str("fast_path = false").unwrap();
        assert_eq!(settings, no_fast_path());
        assert!(toml::from_str::<QpAllocatorSettings>("fastpath = false").is_err());
    }

    #[test]
    fn cholesky_solves_spd_system() {
        let mut k = [4.0, 2.0, 0.0, 2.0, 5.0, 1.0, 0.0, 1.0, 3.0];
        let mut rhs = [2.0, 1.0, 4.0];
        let expected = nalgebra::Matrix3::from_row_slice(&k)
            .lu()
            .solve(&nalgebra::Vector3::from(rhs))
            .unwrap();
        assert!(cholesky_factor_in_place(&mut k, 3));
        cholesky_solve_in_place(&k, &mut rhs);
        assert!((nalgebra::Vector3::from(rhs) - expected).norm() < 1e-12);
        assert!(!cholesky_factor_in_place(&mut [1.0, 2.0, 2.0, 1.0], 2));
    }

    #[test]
    fn saturated_allocations_end_at_verified_optimum() {
        // The polish's KKT check, re-run on the returned point, for many saturated draws.
        let (mut pinv, mut qp) = allocators(QpAllocatorSettings::default());
        let mut rng = SplitMix64(0x5eed_0004);
        let (mut x_clip, mut x_qp) = ([0.0; 8], [0.0; 8]);
        let (mut saturated, mut rescued) = (0, 0);
        let started = std::time::Instant::now();
        for _ in 0..500 {
            let u = rng.wrench(2.0);
            if pinv.allocate(&u, &mut x_clip).status == AllocationStatus::Solved {
                continue;
            }
            let report = qp.allocate(&u, &mut x_qp);
            saturated += 1;
            let y = qp.y.clone();
            qp.polish_solution.copy_from_slice(&y);
            let kkt = qp.corrected_active_set(qp.active_upper, qp.active_lower);
            assert!(kkt.is_none(), "{u:?}: not a KKT point");
            // Clipping failed, but the null space of B reached the wrench within bounds.
            if report.status == AllocationStatus::Solved {
                assert_ne!(report.saturated_rotors, 0);
                assert!(report.deficit.component_div(&qp.input_scale).amax() < 1e-4);
                rescued += 1;
            }
        }
        let per_call = started.elapsed() / saturated.max(1);
        eprintln!("{saturated} saturated draws, {rescued} rescued exactly; ~{per_call:?} per call");
        assert!(
            saturated > 100 && rescued > 10,
            "{saturated} saturated, {rescued} rescued"
        );
    }
}
