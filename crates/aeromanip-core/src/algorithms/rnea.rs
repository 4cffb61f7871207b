//! Recursive Newton–Euler algorithm: inverse dynamics `τ = M(q) q̈ + h(q, v)`.
#![allow(non_snake_case)]

use super::aba::axis_inv_act;
use super::world_gravity_offset;
use crate::data::Data;
use crate::model::Model;
use crate::spatial::{Motion, RotationKind};
use nalgebra::{DVector, Vector3};

/// Generalised forces that produce accelerations `a` at `(q, v)`, with gravity and the
/// external wrenches `data.f_ext`. Writes `data.tau` (and `data.v`, `data.a`, `data.f`:
/// `data.f[i]` is the wrench joint i transmits into body i's subtree) and returns it.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> &'d DVector<f64> {
    let a_world = world_gravity_offset(&model.gravity);
    let nb = model.body_count();
    let (X_parent, X_world, vel, acc, f, f_ext) = (
        &mut data.X_parent[..nb],
        &mut data.X_world[..nb],
        &mut data.v[..nb],
        &mut data.a[..nb],
        &mut data.f[..nb],
        &data.f_ext[..nb],
    );
    // Forward kinematics fused with the velocity and acceleration recursion.
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        let (X, kind) = joint.parent_transform_and_rotation(q);
        // A root's velocity is its joint's, and v ×m v = 0.
        let (Xw, vi, ai) = match body.parent {
            Some(p) => {
                let (vi, ai) = match kind {
                    RotationKind::Axis { k, c, s } => {
                        let (qd, qdd) = (v[joint.v_index], a[joint.v_index]);
                        match k {
                            0 => axis_motion::<0>(c, s, &X.translation, &vel[p], &acc[p], qd, qdd),
                            1 => axis_motion::<1>(c, s, &X.translation, &vel[p], &acc[p], qd, qdd),
                            _ => axis_motion::<2>(c, s, &X.translation, &vel[p], &acc[p], qd, qdd),
                        }
                    }
                    _ => {
                        let (vJ, aJ) = (joint.motion(v), joint.motion(a));
                        let vi = X.inv_act_motion(&vel[p]) + vJ;
                        (vi, X.inv_act_motion(&acc[p]) + aJ + vi.cross_motion(&vJ))
                    }
                };
                (X_world[p].compose(&X), vi, ai)
            }
            None => (
                X,
                joint.motion(v),
                X.inv_act_motion(&a_world) + joint.motion(a),
            ),
        };
        let I = &body.inertia;
        f[i] = I.mul_motion(&ai) + vi.cross_force(&I.mul_motion(&vi)) - f_ext[i];
        X_parent[i] = X;
        X_world[i] = Xw;
        vel[i] = vi;
        acc[i] = ai;
    }
    let tau = data.tau.as_mut_slice();
    for i in (0..nb).rev() {
        let fi = f[i];
        model.joints[i].project_force(&fi, tau);
        if let Some(p) = model.bodies[i].parent {
            let f_in_parent = X_parent[i].act_force(&fi);
            f[p] += f_in_parent;
        }
    }
    &data.tau
}

/// Velocity and acceleration of a body on a revolute joint about coordinate axis K with
/// an unrotated joint frame: `v = X⁻¹ v_p + e_K q̇`, `a = X⁻¹ a_p + e_K q̈ + v ×m e_K q̇`.
#[inline(always)]
fn axis_motion<const K: usize>(
    c: f64,
    s: f64,
    p: &Vector3<f64>,
    v_p: &Motion,
    a_p: &Motion,
    qd: f64,
    qdd: f64,
) -> (Motion, Motion) {
    let (i1, i2) = ((K + 1) % 3, (K + 2) % 3);
    let mut vi = axis_inv_act::<K>(c, s, p, v_p);
    vi.angular[K] += qd;
    let mut ai = axis_inv_act::<K>(c, s, p, a_p);
    ai.angular[K] += qdd;
    // v × e_K q̇: x × e_K = x[i2] e_i1 − x[i1] e_i2.
    ai.angular[i1] += vi.angular[i2] * qd;
    ai.angular[i2] -= vi.angular[i1] * qd;
    ai.linear[i1] += vi.linear[i2] * qd;
    ai.linear[i2] -= vi.linear[i1] * qd;
    (vi, ai)
}
