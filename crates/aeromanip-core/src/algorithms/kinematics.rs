//! Forward kinematics: body poses (and velocities) from the configuration.
#![allow(non_snake_case)]

use crate::data::Data;
use crate::model::Model;
use crate::spatial::{Motion, Transform};

/// Sets `data.X_parent` and `data.X_world` for configuration `q`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) {
    let nb = model.body_count();
    let (X_parent, X_world) = (&mut data.X_parent[..nb], &mut data.X_world[..nb]);
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        let X_PC = joint.parent_transform(q);
        X_parent[i] = X_PC;
        X_world[i] = match body.parent {
            Some(p) => X_world[p].compose(&X_PC),
            None => X_PC,
        };
    }
}

/// Forward kinematics plus the body velocities `data.v` (body axes) for `(q, v)`.
pub fn forward_kinematics_velocity(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    forward_kinematics(model, data, q);
    for (i, (joint, body)) in model.joints.iter().zip(&model.bodies).enumerate() {
        let parent_v = body.parent.map_or(Motion::zero(), |p| data.v[p]);
        data.v[i] = data.X_parent[i].inv_act_motion(&parent_v) + joint.motion(v);
    }
}

/// World pose of operational frame `frame`; valid after `forward_kinematics`.
pub fn frame_pose(model: &Model, data: &Data, frame: usize) -> Transform {
    let f = &model.frames[frame];
    data.X_world[f.body].compose(&f.placement)
}
