//! Articulated-body algorithm: forward dynamics `q̈ = M⁻¹(τ − h)` in O(n).
#![allow(non_snake_case)]

use super::{forward_kinematics, world_gravity_offset};
use crate::data::Data;
use crate::model::{JointKind, Model};
use crate::spatial::{Force, Motion};
use nalgebra::{DVector, Vector6};

/// Accelerations produced by generalised forces `tau` at `(q, v)`, with gravity and
/// `data.f_ext`. Writes `data.ddq` and returns it; `data.a` holds the body accelerations.
///
/// Returns `None` when an articulated inertia is singular (a massless end body), which a
/// validated model never has.
pub fn aba<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], tau: &[f64]) -> Option<&'d DVector<f64>> {
    forward_kinematics(model, data, q);
    velocity_pass(model, data, v);
    backward_pass(model, data, tau)?;
    acceleration_pass(model, data, tau)?;
    Some(&data.ddq)
}

/// Body velocities, velocity-product accelerations and the rigid-body inertias and biases.
fn velocity_pass(model: &Model, data: &mut Data, v: &[f64]) {
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        let v_parent = body.parent.map_or(Motion::zero(), |p| data.v[p]);
        let vJ = joint.motion(v);
        let vi = data.X_parent[i].inv_act_motion(&v_parent) + vJ;
        data.v[i] = vi;
        data.c[i] = vi.cross_motion(&vJ);
        let I = &body.inertia;
        data.IA[i] = I.to_matrix();
        data.pA[i] = (vi.cross_force(&I.mul_motion(&vi)) - data.f_ext[i]).to_vector();
    }
}

/// Leaves to root: articulated inertias, projected onto each parent.
fn backward_pass(model: &Model, data: &mut Data, tau: &[f64]) -> Option<()> {
    for i in (0..model.body_count()).rev() {
        let joint = &model.joints[i];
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
        if let Some(p) = model.bodies[i].parent {
            let Ia = data.IA[i] - U * (U.transpose() / D);
            let pa = data.pA[i] + Ia * data.c[i].to_vector() + U * (u / D);
            let X = &data.X_parent[i];
            data.IA[p] += X.act_inertia_matrix(&Ia);
            data.pA[p] += X.act_force(&Force::from_vector(&pa)).to_vector();
        }
    }
    Some(())
}

/// Root to leaves: accelerations.
fn acceleration_pass(model: &Model, data: &mut Data, tau: &[f64]) -> Option<()> {
    let a_world = world_gravity_offset(&model.gravity);
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        let a_parent = body.parent.map_or(a_world, |p| data.a[p]);
        let ai = data.X_parent[i].inv_act_motion(&a_parent) + data.c[i];
        let a_vec = ai.to_vector();
        match &joint.kind {
            JointKind::Free => {
                // IA (a' + q̈) + pA = τ: solve the 6×6 articulated system at the root.
                let rhs = Vector6::from_column_slice(&tau[joint.v_index..joint.v_index + 6]) - data.pA[i] - data.IA[i] * a_vec;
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
