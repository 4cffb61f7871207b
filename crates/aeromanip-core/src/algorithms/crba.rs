//! Composite rigid-body algorithm: the joint-space mass matrix `M(q)`.
#![allow(non_snake_case)]

use super::forward_kinematics;
use crate::data::Data;
use crate::model::{JointKind, Model};
use crate::spatial::{Force, Motion};
use nalgebra::DMatrix;

/// Mass matrix at `q` (both triangles). Writes `data.M` and `data.composite`, returns `M`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> &'d DMatrix<f64> {
    forward_kinematics(model, data, q);
    for (i, b) in model.bodies.iter().enumerate() {
        data.composite[i] = b.inertia;
    }
    for i in (0..model.body_count()).rev() {
        if let Some(p) = model.bodies[i].parent {
            let X = &data.X_parent[i];
            let in_parent = data.composite[i].transformed_kind(X, model.joints[i].rotation_kind(X));
            data.composite[p] = data.composite[p].plus(&in_parent);
        }
    }
    data.M.fill(0.0);
    for i in 0..model.body_count() {
        let joint = &model.joints[i];
        match &joint.kind {
            JointKind::Free => {
                // S = identity: the block is the composite inertia itself.
                let Ic = data.composite[i].to_matrix();
                data.M
                    .view_mut((joint.v_index, joint.v_index), (6, 6))
                    .copy_from(&Ic);
            }
            _ => {
                let S = joint.subspace().expect("one-DOF joint");
                let F = data.composite[i].mul_motion(&S);
                fill_column(model, data, i, joint.v_index, F, &S);
            }
        }
    }
    &data.M
}

/// Writes column `col` of M for one-DOF joint `i` with `F = Ic_i S_i`, walking to the root.
fn fill_column(model: &Model, data: &mut Data, i: usize, col: usize, mut F: Force, S: &Motion) {
    data.M[(col, col)] = S.dot(&F);
    let mut j = i;
    while let Some(p) = model.bodies[j].parent {
        F = data.X_parent[j].act_force(&F);
        j = p;
        let pj = &model.joints[j];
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
