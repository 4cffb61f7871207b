//! Centre of mass of the whole system.
#![allow(non_snake_case)]

use crate::data::Data;
use crate::model::Model;
use nalgebra::Vector3;

/// Total mass (kg) and world position of the centre of mass (m); valid after
/// `forward_kinematics`.
pub fn center_of_mass(model: &Model, data: &Data) -> (f64, Vector3<f64>) {
    let mut mass = 0.0;
    let mut moment = Vector3::zeros();
    for (b, X) in model.bodies.iter().zip(&data.X_world) {
        mass += b.inertia.mass;
        moment += X.transform_point(&b.inertia.com) * b.inertia.mass;
    }
    (mass, if mass > 0.0 { moment / mass } else { moment })
}
