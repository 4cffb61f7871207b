//! Building the multibody models a scenario needs: the UAV with its arm mounted, with
//! and without the payload in the gripper.

use super::scenario::{Scenario, ScenarioError};
use crate::model::{BaseKind, Model, ModelBuilder, ModelError, UrdfSource};
use crate::spatial::{Inertia, Transform};
use nalgebra::{Matrix3, Vector3};

/// What a payload's mass must be, in the messages of every path that takes one (the
/// scenario's `payload.mass_kg`, the CLI's `--payload`, Python's `payload_kg`).
pub(crate) const PAYLOAD_RANGE: &str = "must be finite, ≥ 0 and under 1e6 kg";

/// The coupled model of `scenario`: airframe on a floating base, the arm's root fixed at
/// the mount, and, when `payload_kg > 0`, a point mass at the payload frame.
pub fn coupled_model(scenario: &Scenario, payload_kg: f64) -> Result<Model, ScenarioError> {
    let model_error = |error: ModelError| ScenarioError::Model {
        source_name: scenario.source_name.clone(),
        error,
    };
    // A URDF's errors name its file (the scenario only says which scenario loaded it).
    let in_urdf = |urdf: &UrdfSource| {
        let name = urdf.source_name.clone();
        move |error: ModelError| model_error(error.in_file(name))
    };
    let body = &scenario.body_urdf;
    let mut b = ModelBuilder::from_urdf(body, BaseKind::Floating).map_err(in_urdf(body))?;
    if let Some(arm) = &scenario.arm_urdf {
        let xyz = scenario.file.mount_xyz_m;
        // Else the build blames the airframe's inertia, into which the mount merges.
        if let Some(k) = xyz.iter().position(|x| !(x.is_finite() && x.abs() < 1e6)) {
            return Err(ScenarioError::InvalidField {
                source_name: scenario.source_name.clone(),
                field: format!("mount_xyz_m[{k}]"),
                value: super::simulation::number(xyz[k]),
                reason: "must be finite (m), and less than 1e6 m from the body's origin".into(),
            });
        }
        let mount = Transform::from_translation(Vector3::from(xyz));
        b.attach_urdf(arm, 0, mount).map_err(in_urdf(arm))?;
    }
    if !(0.0..1e6).contains(&payload_kg) {
        return Err(ScenarioError::InvalidField {
            source_name: scenario.source_name.clone(),
            field: "payload.mass_kg".into(),
            value: super::simulation::number(payload_kg),
            reason: PAYLOAD_RANGE.into(),
        });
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
                reason: match &scenario.arm_urdf {
                    None => "the scenario has no arm to carry a payload (set `arm`)".into(),
                    Some(_) => {
                        let names: Vec<_> = b.frame_names().collect();
                        let moving = match b.has_body(&name) {
                            true => {
                                " (it is a moving link: a payload is held on a frame, a \
                                     link fixed to one, such as a tool tip)"
                            }
                            false => "",
                        };
                        format!("no such frame{moving}; the frames are {}", names.join(", "))
                    }
                },
            })?;
        let point = Inertia::new(payload_kg, Vector3::zeros(), Matrix3::zeros());
        b.merge_inertia(frame.body, &frame.placement, &point);
    }
    b.build().map_err(|error| {
        // A link's inertia is checked on the assembled model: name the URDF it is in.
        let link = match &error {
            ModelError::NonPositiveMass { link, .. } | ModelError::InvalidInertia { link, .. } => {
                Some(link.as_str())
            }
            _ => None,
        };
        let urdf = [Some(&scenario.body_urdf), scenario.arm_urdf.as_ref()]
            .into_iter()
            .flatten()
            .find(|u| link.is_some_and(|l| u.robot.links.iter().any(|k| k.name == l)));
        match urdf {
            Some(u) => model_error(error.in_file(u.source_name.clone())),
            None => model_error(error),
        }
    })
}
