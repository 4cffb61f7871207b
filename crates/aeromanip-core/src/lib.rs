//! aeromanip-core: dynamics of aerial manipulators.
//!
//! A multirotor UAV carrying a robot arm, modelled as one floating-base multibody system
//! (the *coupled* model) or, as in the paper, as an arm on a sliding base whose reaction
//! wrench drives a separate UAV model (the *decoupled* model).
//!
//! Layout follows Pinocchio: an immutable [`model::Model`], a preallocated [`data::Data`]
//! workspace, and algorithms as free functions in [`algorithms`], one per file.

pub mod algorithms;
pub mod assets;
pub mod control;
pub mod data;
pub mod integrator;
pub mod model;
pub mod sim;
pub mod spatial;
pub mod trajectory;
mod validation;
pub mod vehicle;
