//! Recursive Newton–Euler algorithm: inverse dynamics `τ = M(q) q̈ + h(q, v)`.
#![allow(non_snake_case)]

use super::{forward_kinematics, world_gravity_offset};
use crate::data::Data;
use crate::model::Model;
use nalgebra::DVector;

/// Generalised forces that produce accelerations `a` at `(q, v)`, with gravity and the
/// external wrenches `data.f_ext`. Writes `data.tau` (and `data.v`, `data.a`, `data.f`:
/// `data.f[i]` is the wrench joint i transmits into body i's subtree) and returns it.
pub fn rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> &'d DVector<f64> {
    forward_kinematics(model, data, q);
    let a_world = world_gravity_offset(&model.gravity);
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        let X = &data.X_parent[i];
        let (v_parent, a_parent) = match body.parent {
            Some(p) => (data.v[p], data.a[p]),
            None => (crate::spatial::Motion::zero(), a_world),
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
        model.joints[i].project_force(&fi, data.tau.as_mut_slice());
        if let Some(p) = model.bodies[i].parent {
            let f_in_parent = data.X_parent[i].act_force(&fi);
            data.f[p] += f_in_parent;
        }
    }
    &data.tau
}
