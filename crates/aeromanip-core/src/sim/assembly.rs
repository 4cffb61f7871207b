//! Building the multibody models a scenario needs: the UAV with its arm mounted, with
//! and without the payload in the gripper.

use super::scenario::{Scenario, ScenarioError};
use crate::model::{BaseKind, Model, ModelBuilder, ModelError};
use crate::spatial::{Inertia, Transform};
use nalgebra::{Matrix3, Vector3};

/// The coupled model of `scenario`: airframe on a floating base, the arm's root fixed at
/// the mount, and, when `payload_kg > 0`, a point mass at the payload frame.
pub fn coupled_model(scenario: &Scenario, payload_kg: f64) -> Result<Model, ScenarioError> {
    let model_error = |error: ModelError| ScenarioError::Model {
        source_name: scenario.source_name.clone(),
        error,
    };
    let mut b =
        ModelBuilder::from_urdf(&scenario.body_urdf, BaseKind::Floating).map_err(model_error)?;
    if let Some(arm) = &scenario.arm_urdf {
        let mount = Transform::from_translation(Vector3::from(scenario.file.mount_xyz_m));
        b.attach_urdf(arm, 0, mount).map_err(model_error)?;
    }
    if payload_kg > 0.0 {
        let name = scenario
            .file
            .payload
            .as_ref()
            .map_or("gripper_tip".to_string(), |p| p.frame.clone());
        let frame = b
            .frame(&name)
            .cloned()
            .ok_or_else(|| ScenarioError::InvalidField {
                source_name: scenario.source_name.clone(),
                field: "payload.frame".into(),
                value: format!("'{name}'"),
                reason: "no such frame in the arm".into(),
            })?;
        let point = Inertia::new(payload_kg, Vector3::zeros(), Matrix3::zeros());
        b.merge_inertia(frame.body, &frame.placement, &point);
    }
    b.build().map_err(model_error)
}
