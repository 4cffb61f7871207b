//! The implementation before the step-rate work (issue 6), kept verbatim beside the new
//! one so that `cargo bench` times both in the same run (as MuJoCo's benchmark keeps its
//! old code for A/B timing). Only what the A/B benches need: forward kinematics, ABA,
//! RNEA, CRBA, hybrid dynamics, the RK4 manifold maps and the RK4 step itself.
//!
//! Copied from `crates/aeromanip-core/src/{algorithms/*, integrator.rs}` at the state
//! the benches were first run against, together with the old versions of the shared
//! helpers that the optimisation changed (`axis_angle_matrix`, `Inertia::to_matrix`,
//! `Inertia::plus`, `Transform::act_inertia_matrix`, `quaternion_rotate_body`), so that
//! `baseline/…` measures the old code whole. It uses only the public API of the crate.
#![allow(non_snake_case, dead_code, clippy::needless_range_loop)]

use aeromanip_core::data::Data;
use aeromanip_core::integrator::{ConfigurationSpace, Dynamics, StepError};
use aeromanip_core::model::joint::quaternion_to_matrix;
use aeromanip_core::model::{Joint, JointKind, Model};
use aeromanip_core::spatial::{skew, Force, Inertia, Motion, Transform};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix6, Quaternion, Vector3, Vector6};

// ---- the old shared helpers -----------------------------------------------------------

fn axis_angle_matrix(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let K = skew(axis);
    Matrix3::identity() + K * s + K * K * (1.0 - c)
}

fn motion_transform(joint: &Joint, q: &[f64]) -> Transform {
    let qi = &q[joint.q_index..];
    match &joint.kind {
        JointKind::Free => Transform {
            rotation: quaternion_to_matrix(&qi[3..7]),
            translation: Vector3::new(qi[0], qi[1], qi[2]),
        },
        JointKind::Revolute { axis } => Transform {
            rotation: axis_angle_matrix(axis, qi[0]),
            translation: Vector3::zeros(),
        },
        JointKind::Prismatic { axis } => Transform::from_translation(axis * qi[0]),
    }
}

fn to_matrix(I: &Inertia) -> Matrix6<f64> {
    let c = skew(&I.com);
    let m = I.mass;
    let mut M = Matrix6::zeros();
    M.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(I.inertia_com - m * c * c));
    M.fixed_view_mut::<3, 3>(0, 3).copy_from(&(m * c));
    M.fixed_view_mut::<3, 3>(3, 0).copy_from(&(-m * c));
    M.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(m * Matrix3::identity()));
    M
}

fn plus(a: &Inertia, b: &Inertia) -> Inertia {
    let mass = a.mass + b.mass;
    if mass <= 0.0 {
        return Inertia::zero();
    }
    let com = (a.com * a.mass + b.com * b.mass) / mass;
    let shift = |x: &Inertia| {
        let d = skew(&(x.com - com));
        x.inertia_com - x.mass * d * d
    };
    Inertia {
        mass,
        com,
        inertia_com: shift(a) + shift(b),
    }
}

fn act_inertia_matrix(X: &Transform, I_B: &Matrix6<f64>) -> Matrix6<f64> {
    let R = &X.rotation;
    let Rt = R.transpose();
    let a = R * I_B.fixed_view::<3, 3>(0, 0) * Rt;
    let b = R * I_B.fixed_view::<3, 3>(0, 3) * Rt;
    let d = R * I_B.fixed_view::<3, 3>(3, 3) * Rt;
    let P = skew(&X.translation);
    let bt = b.transpose();
    let b2 = b + P * d;
    let a2 = a + P * bt - b2 * P;
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a2);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&b2);
    out.fixed_view_mut::<3, 3>(3, 0).copy_from(&b2.transpose());
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&d);
    out
}

fn quaternion_rotate_body(q0: &[f64], theta: &Vector3<f64>) -> [f64; 4] {
    let t = theta.norm();
    let half = 0.5 * t;
    let s = if t < 1e-6 {
        0.5 - t * t / 48.0
    } else {
        half.sin() / t
    };
    let dq = Quaternion::new(half.cos(), theta.x * s, theta.y * s, theta.z * s);
    let q = Quaternion::new(q0[3], q0[0], q0[1], q0[2]) * dq;
    let n = q.norm();
    [q.i / n, q.j / n, q.k / n, q.w / n]
}

// ---- forward kinematics -----------------------------------------------------------------

fn world_gravity_offset(gravity: &Vector3<f64>) -> Motion {
    Motion::new(Vector3::zeros(), -gravity)
}

pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    for (i, (joint, body)) in model.joints().iter().zip(model.bodies()).enumerate() {
        let X_PC = joint.placement.compose(&motion_transform(joint, q));
        data.X_parent[i] = X_PC;
        data.X_world[i] = match body.parent {
            Some(p) => data.X_world[p].compose(&X_PC),
            None => X_PC,
        };
    }
}

// ---- ABA ----------------------------------------------------------------------------

pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Option<&'d DVector<f64>> {
    forward_kinematics(model, data, q);
    aba_velocity_pass(model, data, v);
    aba_backward_pass(model, data, tau)?;
    aba_acceleration_pass(model, data, tau)?;
    Some(&data.ddq)
}

fn aba_velocity_pass(model: &Model, data: &mut Data, v: &[f64]) {
    for (i, (joint, body)) in model.joints().iter().zip(model.bodies()).enumerate() {
        let v_parent = body.parent.map_or(Motion::zero(), |p| data.v[p]);
        let vJ = joint.motion(v);
        let vi = data.X_parent[i].inv_act_motion(&v_parent) + vJ;
        data.v[i] = vi;
        data.c[i] = vi.cross_motion(&vJ);
        let I = &body.inertia;
        data.IA[i] = to_matrix(I);
        data.pA[i] = (vi.cross_force(&I.mul_motion(&vi)) - data.f_ext[i]).to_vector();
    }
}

fn aba_backward_pass(model: &Model, data: &mut Data, tau: &[f64]) -> Option<()> {
    for i in (0..model.body_count()).rev() {
        let joint = &model.joints()[i];
        let Some(S) = joint.subspace() else { continue };
        let S = S.to_vector();
        let U = data.IA[i] * S;
        let D = S.dot(&U);
        if D <= 0.0 || !D.is_finite() {
            return None;
        }
        let u = tau[joint.v_index] - S.dot(&data.pA[i]);
        data.U[i] = U;
        data.D[i] = D;
        data.u[i] = u;
        if let Some(p) = model.bodies()[i].parent {
            let Ia = data.IA[i] - U * (U.transpose() / D);
            let pa = data.pA[i] + Ia * data.c[i].to_vector() + U * (u / D);
            let X = &data.X_parent[i];
            data.IA[p] += act_inertia_matrix(X, &Ia);
            data.pA[p] += X.act_force(&Force::from_vector(&pa)).to_vector();
        }
    }
    Some(())
}

fn aba_acceleration_pass(model: &Model, data: &mut Data, tau: &[f64]) -> Option<()> {
    let a_world = world_gravity_offset(&model.gravity);
    for (i, (joint, body)) in model.joints().iter().zip(model.bodies()).enumerate() {
        let a_parent = body.parent.map_or(a_world, |p| data.a[p]);
        let ai = data.X_parent[i].inv_act_motion(&a_parent) + data.c[i];
        let a_vec = ai.to_vector();
        match &joint.kind {
            JointKind::Free => {
                let rhs = Vector6::from_column_slice(&tau[joint.v_index..joint.v_index + 6])
                    - data.pA[i]
                    - data.IA[i] * a_vec;
                let qdd = data.IA[i].cholesky()?.solve(&rhs);
                data.ddq.rows_mut(joint.v_index, 6).copy_from(&qdd);
                data.a[i] = Motion::from_vector(&(a_vec + qdd));
            }
            _ => {
                let qdd = (data.u[i] - data.U[i].dot(&a_vec)) / data.D[i];
                data.ddq[joint.v_index] = qdd;
                let S = joint.subspace().expect("one-DOF joint");
                data.a[i] = ai + S * qdd;
            }
        }
    }
    Some(())
}

// ---- RNEA ---------------------------------------------------------------------------

pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> &'d DVector<f64> {
    forward_kinematics(model, data, q);
    let a_world = world_gravity_offset(&model.gravity);
    for (i, (joint, body)) in model.joints().iter().zip(model.bodies()).enumerate() {
        let X = &data.X_parent[i];
        let (v_parent, a_parent) = match body.parent {
            Some(p) => (data.v[p], data.a[p]),
            None => (Motion::zero(), a_world),
        };
        let vJ = joint.motion(v);
        let vi = X.inv_act_motion(&v_parent) + vJ;
        let ai = X.inv_act_motion(&a_parent) + joint.motion(a) + vi.cross_motion(&vJ);
        let I = &body.inertia;
        data.f[i] = I.mul_motion(&ai) + vi.cross_force(&I.mul_motion(&vi)) - data.f_ext[i];
        data.v[i] = vi;
        data.a[i] = ai;
    }
    for i in (0..model.body_count()).rev() {
        let fi = data.f[i];
        model.joints()[i].project_force(&fi, data.tau.as_mut_slice());
        if let Some(p) = model.bodies()[i].parent {
            let f_in_parent = data.X_parent[i].act_force(&fi);
            data.f[p] += f_in_parent;
        }
    }
    &data.tau
}

// ---- CRBA ---------------------------------------------------------------------------

pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    forward_kinematics(model, data, q);
    for (i, b) in model.bodies().iter().enumerate() {
        data.composite[i] = b.inertia;
    }
    for i in (0..model.body_count()).rev() {
        if let Some(p) = model.bodies()[i].parent {
            let in_parent = data.composite[i].transformed(&data.X_parent[i]);
            data.composite[p] = plus(&data.composite[p], &in_parent);
        }
    }
    data.M.fill(0.0);
    for i in 0..model.body_count() {
        let joint = &model.joints()[i];
        match &joint.kind {
            JointKind::Free => {
                let Ic = to_matrix(&data.composite[i]);
                data.M
                    .view_mut((joint.v_index, joint.v_index), (6, 6))
                    .copy_from(&Ic);
            }
            _ => {
                let S = joint.subspace().expect("one-DOF joint");
                let F = data.composite[i].mul_motion(&S);
                crba_fill_column(model, data, i, joint.v_index, F, &S);
            }
        }
    }
    &data.M
}

fn crba_fill_column(
    model: &Model,
    data: &mut Data,
    i: usize,
    col: usize,
    mut F: Force,
    S: &Motion,
) {
    data.M[(col, col)] = S.dot(&F);
    let mut j = i;
    while let Some(p) = model.bodies()[j].parent {
        F = data.X_parent[j].act_force(&F);
        j = p;
        let pj = &model.joints()[j];
        match &pj.kind {
            JointKind::Free => {
                for k in 0..6 {
                    let value = F.to_vector()[k];
                    data.M[(pj.v_index + k, col)] = value;
                    data.M[(col, pj.v_index + k)] = value;
                }
            }
            _ => {
                let value = pj.subspace().expect("one-DOF joint").dot(&F);
                data.M[(pj.v_index, col)] = value;
                data.M[(col, pj.v_index)] = value;
            }
        }
    }
}

// ---- hybrid dynamics (its scratch lives here: the crate's is private) ---------------

/// Scratch of the baseline `hybrid_dynamics`.
pub struct HybridScratch {
    matrix: DMatrix<f64>,
    vector: DVector<f64>,
    accel: Vec<f64>,
    free_index: Vec<usize>,
}

impl HybridScratch {
    pub fn new(model: &Model) -> Self {
        let nv = model.nv();
        Self {
            matrix: DMatrix::zeros(nv, nv),
            vector: DVector::zeros(nv),
            accel: vec![0.0; nv],
            free_index: Vec::with_capacity(nv),
        }
    }
}

#[allow(clippy::too_many_arguments)]
pub fn hybrid_dynamics(
    model: &Model,
    data: &mut Data,
    s: &mut HybridScratch,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    accel: &[f64],
    prescribed: &[bool],
) -> Option<()> {
    let nv = model.nv();
    s.free_index.clear();
    for k in 0..nv {
        s.accel[k] = if prescribed[k] { accel[k] } else { 0.0 };
        if !prescribed[k] {
            s.free_index.push(k);
        }
    }
    rnea(model, data, q, v, &s.accel);
    s.vector.copy_from(&data.tau);
    crba(model, data, q);
    let nf = s.free_index.len();
    for (r, &i) in s.free_index.iter().enumerate() {
        for (c, &j) in s.free_index.iter().enumerate() {
            s.matrix[(r, c)] = data.M[(i, j)];
        }
    }
    let factored = cholesky_in_place(&mut s.matrix, nf);
    let ddq = &mut data.ddq;
    if factored {
        for (r, &i) in s.free_index.iter().enumerate() {
            ddq[r] = tau[i] - s.vector[i];
        }
        cholesky_solve_in_place(&s.matrix, nf, ddq.as_mut_slice());
        for r in (0..nf).rev() {
            let i = s.free_index[r];
            ddq[i] = ddq[r];
        }
        for k in 0..nv {
            if prescribed[k] {
                ddq[k] = accel[k];
            }
        }
        for k in 0..nv {
            let coupling: f64 = s.free_index.iter().map(|&j| data.M[(k, j)] * ddq[j]).sum();
            data.tau[k] = if prescribed[k] {
                s.vector[k] + coupling
            } else {
                tau[k]
            };
        }
    }
    factored.then_some(())
}

fn cholesky_in_place(A: &mut DMatrix<f64>, n: usize) -> bool {
    for j in 0..n {
        let mut d = A[(j, j)];
        for k in 0..j {
            d -= A[(j, k)] * A[(j, k)];
        }
        if d <= 0.0 || !d.is_finite() {
            return false;
        }
        let d = d.sqrt();
        A[(j, j)] = d;
        for i in j + 1..n {
            let mut s = A[(i, j)];
            for k in 0..j {
                s -= A[(i, k)] * A[(j, k)];
            }
            A[(i, j)] = s / d;
        }
    }
    true
}

fn cholesky_solve_in_place(L: &DMatrix<f64>, n: usize, b: &mut [f64]) {
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= L[(i, k)] * b[k];
        }
        b[i] = s / L[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= L[(k, i)] * b[k];
        }
        b[i] = s / L[(i, i)];
    }
}

// ---- RK4 on the configuration manifold ------------------------------------------------

/// The model's manifold as the old `retract` / `tangent_rate` implemented it.
pub struct OldSpace<'m>(pub &'m Model);

impl ConfigurationSpace for OldSpace<'_> {
    fn nq(&self) -> usize {
        self.0.nq()
    }
    fn nv(&self) -> usize {
        self.0.nv()
    }
    fn retract(&self, q0: &[f64], theta: &[f64], q: &mut [f64]) {
        for j in self.0.joints() {
            let (iq, iv) = (j.q_index, j.v_index);
            match j.kind {
                JointKind::Free => {
                    for k in 0..3 {
                        q[iq + k] = q0[iq + k] + theta[iv + 3 + k];
                    }
                    let rot = Vector3::new(theta[iv], theta[iv + 1], theta[iv + 2]);
                    let quat = quaternion_rotate_body(&q0[iq + 3..iq + 7], &rot);
                    q[iq + 3..iq + 7].copy_from_slice(&quat);
                }
                _ => q[iq] = q0[iq] + theta[iv],
            }
        }
    }
    fn tangent_rate(&self, q: &[f64], v: &[f64], theta: &[f64], out: &mut [f64]) {
        for j in self.0.joints() {
            let (iq, iv) = (j.q_index, j.v_index);
            match j.kind {
                JointKind::Free => {
                    let w = Vector3::new(v[iv], v[iv + 1], v[iv + 2]);
                    let th = Vector3::new(theta[iv], theta[iv + 1], theta[iv + 2]);
                    let tw = th.cross(&w);
                    let rate = w + 0.5 * tw + th.cross(&tw) / 12.0;
                    let R = quaternion_to_matrix(&q[iq + 3..iq + 7]);
                    let p_dot = R * Vector3::new(v[iv + 3], v[iv + 4], v[iv + 5]);
                    out[iv..iv + 3].copy_from_slice(rate.as_slice());
                    out[iv + 3..iv + 6].copy_from_slice(p_dot.as_slice());
                }
                _ => out[iv] = v[iv],
            }
        }
    }
}

/// The old `FreeDynamics`: the baseline ABA under constant forces.
pub struct OldFreeDynamics<'m> {
    pub model: &'m Model,
    pub data: Data,
    pub tau: Vec<f64>,
}

impl Dynamics for OldFreeDynamics<'_> {
    fn evaluate(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        _x: &[f64],
        dv: &mut [f64],
        _dx: &mut [f64],
    ) -> Result<(), StepError> {
        match aba(self.model, &mut self.data, q, v, &self.tau) {
            Some(ddq) => {
                dv.copy_from_slice(ddq.as_slice());
                Ok(())
            }
            None => Err(StepError::Dynamics {
                time_s: t,
                reason: "singular articulated inertia".into(),
            }),
        }
    }
}

/// The old `Rk4` (state `(q, v, x)`, stages in `Vec`s).
pub struct OldRk4 {
    q_stage: Vec<f64>,
    v_stage: Vec<f64>,
    x_stage: Vec<f64>,
    theta: Vec<f64>,
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    kx: [Vec<f64>; 4],
}

impl OldRk4 {
    pub fn new(space: &impl ConfigurationSpace, nx: usize) -> Self {
        let nv = space.nv();
        let z = |n: usize| [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        Self {
            q_stage: vec![0.0; space.nq()],
            v_stage: vec![0.0; nv],
            x_stage: vec![0.0; nx],
            theta: vec![0.0; nv],
            kq: z(nv),
            kv: z(nv),
            kx: z(nx),
        }
    }

    pub fn step(
        &mut self,
        space: &impl ConfigurationSpace,
        sys: &mut impl Dynamics,
        t: f64,
        dt: f64,
        state: &mut aeromanip_core::integrator::State,
    ) -> Result<(), StepError> {
        const C: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
        for s in 0..4 {
            if s == 0 {
                self.q_stage.copy_from_slice(&state.q);
                self.v_stage.copy_from_slice(&state.v);
                self.x_stage.copy_from_slice(&state.x);
                self.theta.fill(0.0);
            } else {
                let h = C[s] * dt;
                axpy_into(&mut self.theta, h, &self.kq[s - 1], None);
                space.retract(&state.q, &self.theta, &mut self.q_stage);
                axpy_into(&mut self.v_stage, h, &self.kv[s - 1], Some(&state.v));
                axpy_into(&mut self.x_stage, h, &self.kx[s - 1], Some(&state.x));
            }
            let ts = t + C[s] * dt;
            sys.evaluate(
                ts,
                &self.q_stage,
                &self.v_stage,
                &self.x_stage,
                &mut self.kv[s],
                &mut self.kx[s],
            )?;
            check_finite(ts, "dv", &self.kv[s])?;
            check_finite(ts, "dx", &self.kx[s])?;
            space.tangent_rate(&self.q_stage, &self.v_stage, &self.theta, &mut self.kq[s]);
        }
        let w = dt / 6.0;
        for k in 0..self.theta.len() {
            self.theta[k] =
                w * (self.kq[0][k] + 2.0 * (self.kq[1][k] + self.kq[2][k]) + self.kq[3][k]);
        }
        space.retract(&state.q, &self.theta, &mut self.q_stage);
        state.q.copy_from_slice(&self.q_stage);
        combine(&mut state.v, w, &self.kv);
        combine(&mut state.x, w, &self.kx);
        let t1 = t + dt;
        check_finite(t1, "q", &state.q)?;
        check_finite(t1, "v", &state.v)?;
        check_finite(t1, "x", &state.x)
    }
}

fn axpy_into(out: &mut [f64], h: f64, k: &[f64], base: Option<&[f64]>) {
    match base {
        Some(b) => out
            .iter_mut()
            .zip(b)
            .zip(k)
            .for_each(|((o, b), k)| *o = b + h * k),
        None => out.iter_mut().zip(k).for_each(|(o, k)| *o = h * k),
    }
}

fn combine(y: &mut [f64], w: f64, k: &[Vec<f64>; 4]) {
    for (i, y) in y.iter_mut().enumerate() {
        *y += w * (k[0][i] + 2.0 * (k[1][i] + k[2][i]) + k[3][i]);
    }
}

fn check_finite(time_s: f64, quantity: &'static str, x: &[f64]) -> Result<(), StepError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(StepError::Diverged {
            time_s,
            quantity,
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}
