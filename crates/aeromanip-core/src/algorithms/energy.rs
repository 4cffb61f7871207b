//! Momentum and energy, for conservation checks and reporting.
#![allow(non_snake_case)]

use crate::data::Data;
use crate::model::Model;
use crate::spatial::Force;

/// Kinetic energy (J); valid after `forward_kinematics_velocity` (or rnea/aba).
pub fn kinetic_energy(model: &Model, data: &Data) -> f64 {
    model
        .bodies
        .iter()
        .zip(&data.v)
        .map(|(b, v)| b.inertia.kinetic_energy(v))
        .sum()
}

/// Gravitational potential energy (J) relative to the world origin; valid after
/// `forward_kinematics`.
pub fn potential_energy(model: &Model, data: &Data) -> f64 {
    model
        .bodies
        .iter()
        .zip(&data.X_world)
        .map(|(b, X)| -b.inertia.mass * model.gravity.dot(&X.transform_point(&b.inertia.com)))
        .sum()
}

/// Total momentum in world axes, angular part about the world origin; valid after
/// `forward_kinematics_velocity` (or rnea/aba).
pub fn momentum(model: &Model, data: &Data) -> Force {
    let mut h = Force::zero();
    for ((b, v), X) in model.bodies.iter().zip(&data.v).zip(&data.X_world) {
        h += X.act_force(&b.inertia.mul_motion(v));
    }
    h
}
