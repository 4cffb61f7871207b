//! Fixed-step classical RK4 on the configuration manifold.
//!
//! The state is `(q, v, x)`: the multibody configuration, its velocity, and any other
//! continuous states (motor speeds, …) in `x`. Free-joint orientations are integrated as
//! Runge–Kutta–Munthe-Kaas: each stage's orientation is `R0 exp([Θ]×)` with Θ a body-frame
//! rotation vector, and the stage rate is `Θ̇ = J_r⁻¹(Θ) ω` (the inverse right Jacobian of
//! SO(3), truncated after the second-order term, enough for fourth order). Positions of
//! free joints are integrated in world axes, `ṗ = R v_B`. Quaternions stay unit.
#![allow(non_snake_case)]

use crate::model::{joint::quaternion_rotate_body, joint::quaternion_to_matrix, JointKind, Model};
use nalgebra::Vector3;
use thiserror::Error;

/// Why a step failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StepError {
    /// A state or a derivative became NaN or infinite.
    #[error("simulation diverged at t = {time_s:.6} s: {quantity}[{index}] = {value}")]
    Diverged { time_s: f64, quantity: &'static str, index: usize, value: f64 },
    /// The dynamics could not be evaluated (e.g. a singular inertia).
    #[error("dynamics failed at t = {time_s:.6} s: {reason}")]
    Dynamics { time_s: f64, reason: String },
}

/// A continuous-time system `v̇ = f(t, q, v, x)`, `ẋ = g(t, q, v, x)`.
pub trait Dynamics {
    /// Writes the accelerations `dv` (nv) and the rates of the other states `dx` (nx).
    fn evaluate(&mut self, t: f64, q: &[f64], v: &[f64], x: &[f64], dv: &mut [f64], dx: &mut [f64]) -> Result<(), StepError>;
}

/// State integrated by [`Rk4`].
#[derive(Clone, Debug, PartialEq)]
pub struct State {
    /// Configuration (nq).
    pub q: Vec<f64>,
    /// Generalised velocity (nv).
    pub v: Vec<f64>,
    /// Other continuous states (nx).
    pub x: Vec<f64>,
}

/// Classical fourth-order Runge–Kutta with preallocated stages; a step allocates nothing.
#[derive(Clone, Debug)]
pub struct Rk4 {
    q_stage: Vec<f64>,
    v_stage: Vec<f64>,
    x_stage: Vec<f64>,
    theta: Vec<f64>,
    kq: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    kx: [Vec<f64>; 4],
}

impl Rk4 {
    /// Workspace for `model` with `nx` extra states.
    pub fn new(model: &Model, nx: usize) -> Self {
        let nv = model.nv;
        let z = |n: usize| [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        Self {
            q_stage: vec![0.0; model.nq],
            v_stage: vec![0.0; nv],
            x_stage: vec![0.0; nx],
            theta: vec![0.0; nv],
            kq: z(nv),
            kv: z(nv),
            kx: z(nx),
        }
    }

    /// Advances `state` from `t` by `dt`.
    pub fn step(&mut self, model: &Model, sys: &mut impl Dynamics, t: f64, dt: f64, state: &mut State) -> Result<(), StepError> {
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
                retract(model, &state.q, &self.theta, &mut self.q_stage);
                axpy_into(&mut self.v_stage, h, &self.kv[s - 1], Some(&state.v));
                axpy_into(&mut self.x_stage, h, &self.kx[s - 1], Some(&state.x));
            }
            let ts = t + C[s] * dt;
            sys.evaluate(ts, &self.q_stage, &self.v_stage, &self.x_stage, &mut self.kv[s], &mut self.kx[s])?;
            check_finite(ts, "dv", &self.kv[s])?;
            check_finite(ts, "dx", &self.kx[s])?;
            tangent_rate(model, &self.q_stage, &self.v_stage, &self.theta, &mut self.kq[s]);
        }
        let w = dt / 6.0;
        for k in 0..self.theta.len() {
            self.theta[k] = w * (self.kq[0][k] + 2.0 * (self.kq[1][k] + self.kq[2][k]) + self.kq[3][k]);
        }
        retract(model, &state.q, &self.theta, &mut self.q_stage);
        state.q.copy_from_slice(&self.q_stage);
        combine(&mut state.v, w, &self.kv);
        combine(&mut state.x, w, &self.kx);
        let t1 = t + dt;
        check_finite(t1, "q", &state.q)?;
        check_finite(t1, "v", &state.v)?;
        check_finite(t1, "x", &state.x)
    }
}

/// `out = base + h k` (or `out = 0 + h k` into a fresh accumulator when `base` is `None`,
/// which for Θ means the stage increment from `q0`).
fn axpy_into(out: &mut [f64], h: f64, k: &[f64], base: Option<&[f64]>) {
    match base {
        Some(b) => out.iter_mut().zip(b).zip(k).for_each(|((o, b), k)| *o = b + h * k),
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
        Some(index) => Err(StepError::Diverged { time_s, quantity, index, value: x[index] }),
        None => Ok(()),
    }
}

/// `q = q0 ⊕ Θ`: free joints rotate by the body-frame rotation vector `Θ[0..3]` and
/// translate by the world-frame `Θ[3..6]`; other joints add.
pub fn retract(model: &Model, q0: &[f64], theta: &[f64], q: &mut [f64]) {
    for j in &model.joints {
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

/// Rate of the local coordinate Θ at stage configuration `q` with velocity `v`.
fn tangent_rate(model: &Model, q: &[f64], v: &[f64], theta: &[f64], out: &mut [f64]) {
    for j in &model.joints {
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
