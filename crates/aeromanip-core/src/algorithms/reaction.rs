//! Joint reaction wrenches: what a subtree exerts on its parent through a joint.
#![allow(non_snake_case)]

use crate::data::Data;
use crate::model::Model;
use crate::spatial::Force;

/// Wrench that body `i`'s subtree exerts on its parent body through joint `i` (motor
/// reaction included), expressed in the parent's axes about the parent's origin.
/// Valid after `rnea` was called with the motion's actual accelerations.
pub fn reaction_wrench_on_parent(_model: &Model, data: &Data, i: usize) -> Force {
    -data.X_parent[i].act_force(&data.f[i])
}
