//! Dynamics algorithms, one per file, as free functions over a [`Model`](crate::model::Model)
//! and its [`Data`](crate::data::Data) workspace. None of them allocates.

mod aba;
mod center_of_mass;
mod crba;
mod energy;
mod hybrid;
mod kinematics;
mod prescribed_tree;
mod reaction;
mod rnea;

pub use aba::aba;
#[cfg(test)]
pub(crate) use aba::by_mass_matrix;
pub(crate) use aba::{aba_joint_accelerations, aba_joint_accelerations_into};
pub use center_of_mass::center_of_mass;
pub use crba::crba;
pub use energy::{kinetic_energy, momentum, potential_energy};
pub use hybrid::{hybrid_accelerations, hybrid_dynamics};
pub use kinematics::{forward_kinematics, forward_kinematics_velocity, frame_pose};
pub use prescribed_tree::{BaseConstraint, PrescribedTree};
pub use reaction::reaction_wrench_on_parent;
pub use rnea::rnea;

use crate::spatial::Motion;
use nalgebra::Vector3;

/// Featherstone's trick: gravity enters as an upward acceleration of the world.
#[inline]
pub(crate) fn world_gravity_offset(gravity: &Vector3<f64>) -> Motion {
    Motion::new(Vector3::zeros(), -gravity)
}

#[cfg(test)]
pub(crate) mod test_models;

#[cfg(test)]
mod tests;
