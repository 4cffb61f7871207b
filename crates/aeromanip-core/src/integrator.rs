//! Fixed-step classical RK4 on the configuration manifold.
//!
//! The state is `(q, v, x)`: the multibody configuration, its velocity, and any other
//! continuous states (motor speeds, …) in `x`. Free-joint orientations are integrated as
//! Runge–Kutta–Munthe-Kaas: each stage's orientation is `R0 exp([Θ]×)` with Θ a body-frame
//! rotation vector, and the stage rate is `Θ̇ = J_r⁻¹(Θ) ω` (the inverse right Jacobian of
//! SO(3), truncated after the second-order term, enough for fourth order). Positions of
//! free joints are integrated in world axes, `ṗ = R v_B`. Quaternions stay unit.
#![allow(non_snake_case)]

use crate::algorithms::aba_joint_accelerations_into;
use crate::model::{joint::quaternion_rotate_body, JointKind, Model};
use nalgebra::Vector3;
use thiserror::Error;

/// A run's time `t` (s) in a message: three decimals, or as many more as it has to the
/// nanosecond. A state that is no longer finite is found at an RK4 stage, half a step
/// into it (0.0005 s, which three decimals made 0.001 s, the summary's `time_s` not).
pub fn time_text(t: f64) -> String {
    let mut text = format!("{t:.9}");
    let three_decimals = text.find('.').map_or(text.len(), |dot| dot + 4);
    while text.len() > three_decimals && text.ends_with('0') {
        text.pop();
    }
    text
}

/// Why a step failed.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StepError {
    /// A state or a derivative became NaN or infinite.
    #[error("simulation diverged at t = {} s: {quantity}[{index}] = {value}", time_text(*time_s))]
    Diverged {
        time_s: f64,
        quantity: &'static str,
        index: usize,
        value: f64,
    },
    /// The dynamics could not be evaluated (e.g. a singular inertia).
    #[error("dynamics failed at t = {} s: {reason}", time_text(*time_s))]
    Dynamics { time_s: f64, reason: String },
}

/// A continuous-time system `v̇ = f(t, q, v, x)`, `ẋ = g(t, q, v, x)`.
pub trait Dynamics {
    /// Writes the accelerations `dv` (nv) and the rates of the other states `dx` (nx).
    fn evaluate(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        x: &[f64],
        dv: &mut [f64],
        dx: &mut [f64],
    ) -> Result<(), StepError>;

    /// Called by [`Rk4`] before a step's first stage, so that the stages can share what
    /// the first finds (`FreeDynamics`: each joint's angle, or each link's in the base on
    /// the mass-matrix form, and its sine and cosine, from which the other stages find
    /// theirs). Nothing by default.
    fn begin_step(&mut self) {}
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

/// The manifold of the configuration `q`: how to move along a tangent increment and what
/// the tangent rate is for a velocity `v`. Implemented by [`Model`] (free joints as
/// SO(3) × R³) and by [`EuclideanSpace`] (plain vectors).
pub trait ConfigurationSpace {
    /// Number of configuration coordinates.
    fn nq(&self) -> usize;
    /// Number of velocity coordinates.
    fn nv(&self) -> usize;
    /// `q = q0 ⊕ Θ`.
    fn retract(&self, q0: &[f64], theta: &[f64], q: &mut [f64]);
    /// Rate of the local coordinate Θ at `q`, `v`, when `q = q0 ⊕ Θ`.
    fn tangent_rate(&self, q: &[f64], v: &[f64], theta: &[f64], out: &mut [f64]);
}

impl ConfigurationSpace for Model {
    fn nq(&self) -> usize {
        self.nq
    }
    fn nv(&self) -> usize {
        self.nv
    }
    // Inlined into `Rk4`'s step, which is generic and so compiled in the caller's crate:
    // out of line, each of a step's nine calls paid for two calls and their checks.
    #[inline]
    fn retract(&self, q0: &[f64], theta: &[f64], q: &mut [f64]) {
        retract(self, q0, theta, q)
    }
    #[inline]
    fn tangent_rate(&self, q: &[f64], v: &[f64], theta: &[f64], out: &mut [f64]) {
        tangent_rate(self, q, v, theta, out)
    }
}

/// `Rⁿ` with `q̇ = v`: for models such as the paper's small-angle UAV equations.
#[derive(Clone, Copy, Debug)]
pub struct EuclideanSpace(pub usize);

impl ConfigurationSpace for EuclideanSpace {
    fn nq(&self) -> usize {
        self.0
    }
    fn nv(&self) -> usize {
        self.0
    }
    fn retract(&self, q0: &[f64], theta: &[f64], q: &mut [f64]) {
        q.iter_mut()
            .zip(q0)
            .zip(theta)
            .for_each(|((q, a), b)| *q = a + b);
    }
    fn tangent_rate(&self, _q: &[f64], v: &[f64], _theta: &[f64], out: &mut [f64]) {
        out.copy_from_slice(v);
    }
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

    /// Advances `state` from `t` by `dt`.
    pub fn step(
        &mut self,
        space: &impl ConfigurationSpace,
        sys: &mut impl Dynamics,
        t: f64,
        dt: f64,
        state: &mut State,
    ) -> Result<(), StepError> {
        self.step_ending_at(space, sys, t, dt, t + dt, state)
    }

    /// [`Rk4::step`] whose last stage is evaluated at `t_end` (`t + dt` up to rounding):
    /// a caller that counts time in steps, `t = n dt`, passes `(n + 1) dt`, so that a
    /// step's last stage and the next step's first have the same time, bit for bit
    /// (dynamics that cache by time then compute once for both).
    pub fn step_ending_at(
        &mut self,
        space: &impl ConfigurationSpace,
        sys: &mut impl Dynamics,
        t: f64,
        dt: f64,
        t_end: f64,
        state: &mut State,
    ) -> Result<(), StepError> {
        // The first stage reads the state itself and the sums zip over it: a state of
        // another size than the workspace would be integrated in part.
        let sizes = [state.q.len(), state.v.len(), state.x.len()];
        let workspace = [self.q_stage.len(), self.v_stage.len(), self.x_stage.len()];
        assert_eq!(
            sizes, workspace,
            "state sizes (nq, nv, nx) against the Rk4 workspace"
        );
        sys.begin_step();
        const C: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
        let times = [t, t + 0.5 * dt, t + 0.5 * dt, t_end];
        for (s, (&c, &ts)) in C.iter().zip(&times).enumerate() {
            // The first stage is evaluated at the state itself, not at a copy of it.
            let (q, v, x): (&[f64], &[f64], &[f64]) = if s == 0 {
                self.theta.fill(0.0);
                (&state.q, &state.v, &state.x)
            } else {
                let h = c * dt;
                axpy_into(&mut self.theta, h, &self.kq[s - 1], None);
                space.retract(&state.q, &self.theta, &mut self.q_stage);
                axpy_into(&mut self.v_stage, h, &self.kv[s - 1], Some(&state.v));
                axpy_into(&mut self.x_stage, h, &self.kx[s - 1], Some(&state.x));
                (&self.q_stage, &self.v_stage, &self.x_stage)
            };
            sys.evaluate(ts, q, v, x, &mut self.kv[s], &mut self.kx[s])?;
            check_finite(ts, [("dv", &self.kv[s]), ("dx", &self.kx[s])])?;
            space.tangent_rate(q, v, &self.theta, &mut self.kq[s]);
        }
        let w = dt / 6.0;
        for (theta, rk4_sum) in self.theta.iter_mut().zip(rk4_sums(&self.kq)) {
            *theta = w * rk4_sum;
        }
        space.retract(&state.q, &self.theta, &mut self.q_stage);
        state.q.copy_from_slice(&self.q_stage);
        combine(&mut state.v, w, &self.kv);
        combine(&mut state.x, w, &self.kx);
        check_finite(t_end, [("q", &state.q), ("v", &state.v), ("x", &state.x)])
    }
}

// The helpers of `Rk4`'s step are `#[inline]` for the reason of `Model`'s
// `ConfigurationSpace` methods: the step is compiled in the caller's crate.

/// `out = base + h k` (or `out = 0 + h k` into a fresh accumulator when `base` is `None`,
/// which for Θ means the stage increment from `q0`).
#[inline]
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

/// `y += w (k₀ + 2 (k₁ + k₂) + k₃)`, element by element.
#[inline]
fn combine(y: &mut [f64], w: f64, k: &[Vec<f64>; 4]) {
    for (y, rk4_sum) in y.iter_mut().zip(rk4_sums(k)) {
        *y += w * rk4_sum;
    }
}

/// `k₀ + 2 (k₁ + k₂) + k₃`, element by element.
#[inline]
fn rk4_sums(k: &[Vec<f64>; 4]) -> impl Iterator<Item = f64> + '_ {
    let stages = k[0].iter().zip(&k[1]).zip(k[2].iter().zip(&k[3]));
    stages.map(|((k0, k1), (k2, k3))| k0 + 2.0 * (k1 + k2) + k3)
}

/// Fails with the first non-finite entry of the named `parts`, in order.
fn check_finite<const N: usize>(
    time_s: f64,
    parts: [(&'static str, &[f64]); N],
) -> Result<(), StepError> {
    // Σ xᵢ is NaN or infinite when some xᵢ is (and, rarely, when finite terms overflow,
    // where the search below finds nothing): one branch-free pass over all the parts
    // (four partial sums, one addition a term), and the search for the index only then.
    let mut acc = [0.0f64; 4];
    for (_, x) in &parts {
        let mut chunks = x.chunks_exact(4);
        for c in &mut chunks {
            for k in 0..4 {
                acc[k] += c[k];
            }
        }
        for (k, v) in chunks.remainder().iter().enumerate() {
            acc[k] += v;
        }
    }
    if (acc[0] + acc[1] + acc[2] + acc[3]).is_finite() {
        return Ok(());
    }
    for (quantity, x) in parts {
        if let Some(index) = x.iter().position(|v| !v.is_finite()) {
            return Err(StepError::Diverged {
                time_s,
                quantity,
                index,
                value: x[index],
            });
        }
    }
    Ok(())
}

/// `q = q0 ⊕ Θ`: free joints rotate by the body-frame rotation vector `Θ[0..3]` and
/// translate by the world-frame `Θ[3..6]`; other joints add.
#[inline]
pub fn retract(model: &Model, q0: &[f64], theta: &[f64], q: &mut [f64]) {
    if model.only_free_joint_first() {
        // The layout is fixed: the base's 7 coordinates, then one per joint (the same
        // arithmetic as the walk below, without it: issue 6's RK4 bookkeeping).
        let (nq, nv) = (model.nq, model.nv);
        let (q_base, q_joints) = q[..nq].split_at_mut(7);
        retract_free(
            free_q(q0, 0),
            free_v(theta, 0),
            q_base.try_into().expect("7 coordinates"),
        );
        add_into(q_joints, &q0[7..nq], &theta[6..nv]);
        return;
    }
    retract_joint_by_joint(model, q0, theta, q);
}

/// [`retract`] by a walk over the joints, for any layout.
fn retract_joint_by_joint(model: &Model, q0: &[f64], theta: &[f64], q: &mut [f64]) {
    for j in &model.joints {
        let (iq, iv) = (j.q_index, j.v_index);
        match j.kind {
            JointKind::Free => {
                // Fixed-size views: one bounds check for the joint, none per coordinate.
                let q: &mut [f64; 7] = (&mut q[iq..iq + 7]).try_into().expect("7 coordinates");
                retract_free(free_q(q0, iq), free_v(theta, iv), q);
            }
            _ => q[iq] = q0[iq] + theta[iv],
        }
    }
}

/// A free joint's `q = q0 ⊕ Θ`.
#[inline(always)]
fn retract_free(q0: &[f64; 7], th: &[f64; 6], q: &mut [f64; 7]) {
    for k in 0..3 {
        q[k] = q0[k] + th[3 + k];
    }
    let rot = Vector3::new(th[0], th[1], th[2]);
    let quat = quaternion_rotate_body(&q0[3..7], &rot);
    q[3..7].copy_from_slice(&quat);
}

/// `out = a + b`, element by element (equal lengths).
#[inline(always)]
fn add_into(out: &mut [f64], a: &[f64], b: &[f64]) {
    out.iter_mut()
        .zip(a.iter().zip(b))
        .for_each(|(o, (a, b))| *o = a + b);
}

/// The 7 configuration coordinates of a free joint at `iq`.
#[inline(always)]
fn free_q(q: &[f64], iq: usize) -> &[f64; 7] {
    q[iq..iq + 7].try_into().expect("7 coordinates")
}

/// The 6 velocity (or tangent) coordinates of a free joint at `iv`.
#[inline(always)]
fn free_v(v: &[f64], iv: usize) -> &[f64; 6] {
    v[iv..iv + 6].try_into().expect("6 coordinates")
}

/// Rate of the local coordinate Θ at stage configuration `q` with velocity `v`.
#[inline]
fn tangent_rate(model: &Model, q: &[f64], v: &[f64], theta: &[f64], out: &mut [f64]) {
    if model.only_free_joint_first() {
        let nv = model.nv;
        let (out_base, out_joints) = out[..nv].split_at_mut(6);
        let out_base = out_base.try_into().expect("6 rates");
        free_tangent_rate(free_q(q, 0), free_v(v, 0), free_v(theta, 0), out_base);
        out_joints.copy_from_slice(&v[6..nv]);
        return;
    }
    tangent_rate_joint_by_joint(model, q, v, theta, out);
}

/// [`tangent_rate`] by a walk over the joints, for any layout.
fn tangent_rate_joint_by_joint(
    model: &Model,
    q: &[f64],
    v: &[f64],
    theta: &[f64],
    out: &mut [f64],
) {
    for j in &model.joints {
        let (iq, iv) = (j.q_index, j.v_index);
        match j.kind {
            JointKind::Free => {
                let out: &mut [f64; 6] = (&mut out[iv..iv + 6]).try_into().expect("6 rates");
                free_tangent_rate(free_q(q, iq), free_v(v, iv), free_v(theta, iv), out);
            }
            _ => out[iv] = v[iv],
        }
    }
}

/// A free joint's `(Θ̇, ṗ)` at configuration `qf`, velocity `vf` and rotation vector `th`.
#[inline(always)]
fn free_tangent_rate(qf: &[f64; 7], vf: &[f64; 6], th: &[f64; 6], out: &mut [f64; 6]) {
    let w = Vector3::new(vf[0], vf[1], vf[2]);
    let th = Vector3::new(th[0], th[1], th[2]);
    let tw = th.cross(&w);
    let rate = w + 0.5 * tw + th.cross(&tw) / 12.0;
    // ṗ = R(quat) v_B, rotating by the quaternion directly:
    // v + 2w (u × v) + 2 u × (u × v) with quat = (u, w).
    let (u, qw) = (Vector3::new(qf[3], qf[4], qf[5]), qf[6]);
    let vb = Vector3::new(vf[3], vf[4], vf[5]);
    let t = u.cross(&vb) * 2.0;
    let p_dot = vb + t * qw + u.cross(&t);
    (out[0], out[1], out[2]) = (rate.x, rate.y, rate.z);
    (out[3], out[4], out[5]) = (p_dot.x, p_dot.y, p_dot.z);
}

/// Forward dynamics of a bare multibody model under constant generalised forces, as an
/// RK4 [`Dynamics`]: the reference problem of the conservation tests and benchmarks.
pub struct FreeDynamics<'m> {
    /// The model.
    pub model: &'m Model,
    /// Its workspace: what `aba` writes, but for the links' accelerations `data.a[1..]`
    /// and `data.ddq` on a floating planar chain, which RK4 does not read (`q̈` goes
    /// to RK4's stage buffer: `aba_joint_accelerations_into`); on such a chain of two or
    /// three links on a planar base (the paper's 3-DOF arm), solved by its mass matrix,
    /// nothing of it but the angle anchors.
    pub data: crate::data::Data,
    /// Generalised forces held constant over the step (nv).
    pub tau: Vec<f64>,
}

impl<'m> FreeDynamics<'m> {
    /// Zero forces on `model`.
    pub fn new(model: &'m Model) -> Self {
        Self {
            model,
            data: crate::data::Data::new(model),
            tau: vec![0.0; model.nv],
        }
    }
}

impl Dynamics for FreeDynamics<'_> {
    // Inlined into `Rk4`'s step (compiled in the caller's crate, see `Model`'s
    // `ConfigurationSpace`): out of line, each of a step's four calls paid for its
    // arguments and its `Result` in memory before the call to the ABA itself.
    #[inline]
    fn evaluate(
        &mut self,
        t: f64,
        q: &[f64],
        v: &[f64],
        _x: &[f64],
        dv: &mut [f64],
        _dx: &mut [f64],
    ) -> Result<(), StepError> {
        // `q̈` straight into RK4's stage buffer (no copy from `data.ddq`).
        match aba_joint_accelerations_into(self.model, &mut self.data, q, v, &self.tau, dv) {
            Some(()) => Ok(()),
            None => Err(StepError::Dynamics {
                time_s: t,
                reason: "singular mass matrix".into(),
            }),
        }
    }

    #[inline]
    fn begin_step(&mut self) {
        self.data.anchor_angles_at_next_call();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algorithms::test_models::{random_state, random_tree, s1000_alone, s1000_arm3, Rng};
    use crate::algorithms::{forward_kinematics_velocity, kinetic_energy, momentum};
    use crate::data::Data;
    use crate::model::joint::AngleAnchor;
    use crate::spatial::Inertia;
    use nalgebra::{Matrix3, Vector3};

    fn zero_gravity(mut model: Model) -> Model {
        model.gravity = Vector3::zeros();
        model
    }

    fn invariants(model: &Model, state: &State) -> (nalgebra::Vector6<f64>, f64) {
        let mut data = Data::new(model);
        forward_kinematics_velocity(model, &mut data, &state.q, &state.v);
        (
            momentum(model, &data).to_vector(),
            kinetic_energy(model, &data),
        )
    }

    fn run(model: &Model, state: &mut State, dt: f64, steps: usize) {
        let mut sys = FreeDynamics::new(model);
        let mut rk = Rk4::new(model, 0);
        for k in 0..steps {
            rk.step(model, &mut sys, k as f64 * dt, dt, state).unwrap();
        }
    }

    fn moving_state(model: &Model, seed: u64) -> State {
        let mut rng = Rng::new(seed);
        let (q, v, _) = random_state(model, &mut rng);
        let v = v.iter().map(|x| 0.5 * x).collect();
        State { q, v, x: vec![] }
    }

    #[test]
    fn momentum_is_conserved_without_gravity_or_input() {
        for model in [
            zero_gravity(s1000_arm3()),
            zero_gravity(random_tree(4, 5, true)),
        ] {
            // Rates up to 0.5 rad/s and 0.5 m/s: the scale of the paper's manoeuvres.
            let mut state = moving_state(&model, 3);
            state.v.iter_mut().for_each(|x| *x *= 0.5);
            let (h0, _) = invariants(&model, &state);
            run(&model, &mut state, 1e-3, 10_000);
            let (h1, _) = invariants(&model, &state);
            let drift = (h1 - h0).amax();
            assert!(drift < 1e-10, "{}: momentum drift {drift:e}", model.name);
            let quat = &state.q[3..7];
            assert!((quat.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn energy_error_is_fourth_order() {
        let model = zero_gravity(s1000_arm3());
        // Largest energy error over 1 s: the error at one instant can cross zero.
        let max_drift = |dt: f64| {
            let mut state = moving_state(&model, 5);
            // Faster arm motion so the error is well above round-off.
            for k in 6..model.nv {
                state.v[k] *= 8.0;
            }
            let (_, e0) = invariants(&model, &state);
            let mut sys = FreeDynamics::new(&model);
            let mut rk = Rk4::new(&model, 0);
            let mut worst: f64 = 0.0;
            for k in 0..(1.0 / dt).round() as usize {
                rk.step(&model, &mut sys, k as f64 * dt, dt, &mut state)
                    .unwrap();
                worst = worst.max((invariants(&model, &state).1 - e0).abs());
            }
            worst
        };
        let (coarse, fine) = (max_drift(0.004), max_drift(0.002));
        let ratio = coarse / fine;
        assert!(
            (13.0..19.0).contains(&ratio),
            "energy drift ratio {ratio} (coarse {coarse:e}, fine {fine:e})"
        );
    }

    #[test]
    fn torque_free_tumbling_body_keeps_its_energy() {
        let mut b = crate::model::ModelBuilder::new("box");
        let inertia = Inertia::new(
            2.0,
            Vector3::zeros(),
            Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.25)),
        );
        let free = crate::model::JointKind::Free;
        let limits = crate::model::JointLimits::unlimited();
        b.add_body(
            "box",
            None,
            "free",
            free,
            crate::spatial::Transform::identity(),
            inertia,
            limits,
        )
        .unwrap();
        let model = zero_gravity(b.build().unwrap());
        // Spin near the unstable intermediate axis: the hardest case for the integrator.
        let mut state = State {
            q: model.neutral_configuration(),
            v: vec![0.05, 3.0, 0.05, 0.1, 0.0, 0.0],
            x: vec![],
        };
        let (h0, e0) = invariants(&model, &state);
        run(&model, &mut state, 1e-3, 20_000);
        let (h1, e1) = invariants(&model, &state);
        assert!(
            ((e1 - e0) / e0).abs() < 1e-9,
            "relative energy drift {:e}",
            (e1 - e0) / e0
        );
        assert!((h1 - h0).amax() < 1e-9);
    }

    #[test]
    fn the_fixed_layout_retracts_and_integrates_as_the_joint_walk_bit_for_bit() {
        let trees: Vec<Model> = (0..6)
            .map(|seed| random_tree(40 + seed, 1 + seed as usize, true))
            .collect();
        let prismatic = |m: &Model| {
            let kinds = m.joints().iter().map(|j| &j.kind);
            kinds
                .filter(|k| matches!(k, JointKind::Prismatic { .. }))
                .count()
        };
        assert!(trees.iter().map(prismatic).sum::<usize>() > 0);
        for model in [s1000_arm3(), s1000_alone()].into_iter().chain(trees) {
            assert!(model.only_free_joint_first(), "{}", model.name);
            let walked = model.clone().without_fixed_layout();
            let mut rng = Rng::new(9);
            let (q0, v, _) = random_state(&model, &mut rng);
            let theta: Vec<f64> = (0..model.nv).map(|_| rng.uniform(-0.1, 0.1)).collect();
            let (mut fixed, mut walk) = (vec![0.0; model.nq], vec![0.0; model.nq]);
            retract(&model, &q0, &theta, &mut fixed);
            retract(&walked, &q0, &theta, &mut walk);
            assert_eq!(bits(&fixed), bits(&walk), "{}: retract", model.name);
            let (mut fixed, mut walk) = (vec![0.0; model.nv], vec![0.0; model.nv]);
            tangent_rate(&model, &q0, &v, &theta, &mut fixed);
            tangent_rate(&walked, &q0, &v, &theta, &mut walk);
            assert_eq!(bits(&fixed), bits(&walk), "{}: tangent rate", model.name);

            let (mut a, mut b) = (moving_state(&model, 4), moving_state(&model, 4));
            run(&model, &mut a, 1e-3, 200);
            run(&walked, &mut b, 1e-3, 200);
            assert_eq!(bits(&a.q), bits(&b.q), "{}: q after 200 steps", model.name);
            assert_eq!(bits(&a.v), bits(&b.v), "{}: v after 200 steps", model.name);
        }
        // Two free roots: no fixed layout, the walk.
        let mut two = crate::model::ModelBuilder::new("two");
        for name in ["a", "b"] {
            let inertia = Inertia::new(1.0, Vector3::zeros(), Matrix3::identity());
            let (free, limits) = (JointKind::Free, crate::model::JointLimits::unlimited());
            let origin = crate::spatial::Transform::identity();
            two.add_body(name, None, name, free, origin, inertia, limits)
                .unwrap();
        }
        assert!(!two.build().unwrap().only_free_joint_first());
    }

    /// `FreeDynamics` without its `begin_step`: every stage's `sin_cos` in full.
    struct Unanchored<'m>(FreeDynamics<'m>);

    impl Dynamics for Unanchored<'_> {
        fn evaluate(
            &mut self,
            t: f64,
            q: &[f64],
            v: &[f64],
            x: &[f64],
            dv: &mut [f64],
            dx: &mut [f64],
        ) -> Result<(), StepError> {
            self.0.evaluate(t, q, v, x, dv, dx)
        }
    }

    /// On the 3-DOF arm (the mass-matrix form, anchoring each link's angle in the base)
    /// and the 1-DOF arm (the articulated lean passes, anchoring each joint's angle).
    #[test]
    fn stages_from_the_first_stages_angles_agree_with_full_sin_cos_to_rounding() {
        let arm1 = crate::algorithms::test_models::s1000_with_arm("urdf/arm_1dof.urdf");
        for model in [s1000_arm3(), arm1] {
            stages_from_the_first_stages_angles_agree_on(&model);
        }
    }

    fn stages_from_the_first_stages_angles_agree_on(model: &Model) {
        let model = model.clone();
        let in_the_base = crate::algorithms::by_mass_matrix(&model);
        let worst_gap = |a: &[f64], b: &[f64]| {
            let gap = a.iter().zip(b).map(|(x, y)| (x - y).abs());
            gap.fold(0.0, f64::max) / b.iter().fold(1.0f64, |m, v| m.max(v.abs()))
        };
        for (dt, arm_rate) in [(1e-3, 2.0), (1e-2, 4.0)] {
            // At 4 rad/s and 10 ms a stage moves a joint by up to 0.04 rad, near the
            // anchor's bound (π/64): some stages beyond it, which take `sin_cos` in full.
            let mut start = moving_state(&model, 8);
            let rates = [arm_rate, -arm_rate, 0.5 * arm_rate];
            let links = model.nv - 6;
            start.v[6..].copy_from_slice(&rates[..links]);
            let mut anchored = start.clone();
            let mut sys = FreeDynamics::new(&model);
            let mut plain = Unanchored(FreeDynamics::new(&model));
            let mut rk = Rk4::new(&model, 0);
            let mut steps_in_other_bits = 0;
            for k in 0..300 {
                let t = k as f64 * dt;
                // Each step from the same state both ways: rounding, not its growth over
                // a run (a tumbling body with an arm amplifies it).
                let mut full = anchored.clone();
                let q0 = anchored.q.clone();
                rk.step(&model, &mut sys, t, dt, &mut anchored).unwrap();
                rk.step(&model, &mut plain, t, dt, &mut full).unwrap();
                let gap = worst_gap(&anchored.v, &full.v).max(worst_gap(&anchored.q, &full.q));
                assert!(gap < 1e-14, "dt {dt}, step {k}: states differ by {gap:e}");
                steps_in_other_bits += usize::from(bits(&anchored.v) != bits(&full.v));
                // The anchors are the step's first-stage angles: of the joints, or of the
                // links in the base on the mass-matrix form (the sums of the joint angles
                // up to each).
                let links = sys.data.angle_anchor.iter().zip(model.joints()).skip(1);
                let mut theta = 0.0;
                for (anchor, joint) in links {
                    let q = q0[joint.q_index];
                    theta = if in_the_base { theta + q } else { q };
                    assert_eq!(*anchor, AngleAnchor::at(theta), "{}", model.name);
                }
            }
            // The later stages did take the anchors' path (one joint's angle rounds as the
            // library's in all but a few steps: 2 of 300 at 1 ms).
            let fewest = if links > 1 { 100 } else { 0 };
            assert!(
                steps_in_other_bits > fewest,
                "{} at dt {dt}: {steps_in_other_bits} of 300",
                model.name
            );
            // And the same bits run to run.
            let mut again = start.clone();
            let mut sys = FreeDynamics::new(&model);
            for k in 0..300 {
                rk.step(&model, &mut sys, k as f64 * dt, dt, &mut again)
                    .unwrap();
            }
            assert_eq!(bits(&again.q), bits(&anchored.q));
            assert_eq!(bits(&again.v), bits(&anchored.v));
        }
    }

    #[test]
    #[should_panic(expected = "state sizes (nq, nv, nx)")]
    fn a_state_of_another_size_than_the_workspace_is_refused() {
        let model = s1000_arm3();
        let mut state = moving_state(&model, 1);
        state.v.push(0.0);
        run(&model, &mut state, 1e-3, 1);
    }

    fn bits(x: &[f64]) -> Vec<u64> {
        x.iter().map(|v| v.to_bits()).collect()
    }

    #[test]
    fn a_divergence_names_the_first_non_finite_part_and_index() {
        let parts = |dv: &[f64], dx: &[f64]| check_finite(2.5, [("dv", dv), ("dx", dx)]);
        assert_eq!(parts(&[1.0; 9], &[]), Ok(()));
        assert_eq!(parts(&[1.0; 9], &[0.0, 1e308, -2.0]), Ok(()));
        for n in 0..10 {
            let mut dv = vec![1.0; n + 1];
            dv[n] = f64::INFINITY;
            let err = parts(&dv, &[f64::NAN]).unwrap_err();
            let expected = StepError::Diverged {
                time_s: 2.5,
                quantity: "dv",
                index: n,
                value: f64::INFINITY,
            };
            assert_eq!(err, expected, "length {}", n + 1);
        }
        let err = parts(&[1.0; 5], &[3.0, 4.0, f64::NEG_INFINITY]).unwrap_err();
        let message = err.to_string();
        assert!(message.contains("dx[2] = -inf"), "{message}");
        assert!(message.contains("t = 2.500 s"), "{message}");
    }
}
