//! Settings that pass every check but are far from what a real aerial manipulator has,
//! most likely written in the wrong unit (degrees for radians, millimetres for metres,
//! grams for kilograms, milliseconds for seconds): a run goes on with them, and its
//! summary warns of each, naming the field and the value.

use super::scenario::Scenario;
use super::simulation::number;
use crate::model::{JointKind, Model};
use std::f64::consts::TAU;

/// A mount farther than this from the UAV's centre of mass (m).
const FARTHEST_MOUNT_M: f64 = 2.0;

/// A motor lag longer than this (s): real motors' are tens of milliseconds.
const SLOWEST_MOTOR_S: f64 = 1.0;

/// The warnings of `scenario`'s settings that look like a unit slip; `model` is its
/// coupled model (the UAV's body first, then the arm's).
pub(super) fn unit_slips(scenario: &Scenario, model: &Model) -> Vec<String> {
    let mut warnings: Vec<String> = model.joints[1..].iter().filter_map(turns_past).collect();
    warnings.extend(far_mount(scenario));
    warnings.extend(slow_motor(scenario));
    warnings.extend(heavy_arm(scenario));
    warnings
}

/// A revolute joint whose limits reach past a full turn: a URDF's are radians.
fn turns_past(joint: &crate::model::Joint) -> Option<String> {
    let l = &joint.limits;
    // A percent past a turn: a limit of 2π written to four decimals (6.2832) is a turn.
    let finite_past = |x: f64| x.is_finite() && x.abs() > TAU * 1.01;
    let revolute = matches!(joint.kind, JointKind::Revolute { .. });
    (revolute && (finite_past(l.lower) || finite_past(l.upper))).then(|| {
        format!(
            "joint '{}' has limits [{:.1}°, {:.1}°], past a full turn: a URDF gives them in \
             radians (were degrees written?)",
            joint.name,
            l.lower.to_degrees(),
            l.upper.to_degrees()
        )
    })
}

fn far_mount(scenario: &Scenario) -> Option<String> {
    let [x, y, z] = scenario.file.mount_xyz_m;
    let distance = (x * x + y * y + z * z).sqrt();
    (scenario.arm_urdf.is_some() && distance > FARTHEST_MOUNT_M).then(|| {
        format!(
            "mount_xyz_m = [{}, {}, {}] puts the arm's mount {distance:.1} m from the UAV's \
             centre of mass (metres: were millimetres written?)",
            number(x),
            number(y),
            number(z)
        )
    })
}

fn slow_motor(scenario: &Scenario) -> Option<String> {
    let mut rotors = scenario.vehicle.rotors().iter().enumerate();
    let (i, slow) = rotors.find(|(_, r)| r.time_constant_s > SLOWEST_MOTOR_S)?;
    Some(format!(
        "vehicle '{}': rotor {i}'s time_constant_s = {} s, a motor lag far beyond a real \
         motor's tens of milliseconds (seconds: were milliseconds written?)",
        scenario.vehicle_path(),
        number(slow.time_constant_s)
    ))
}

/// An arm (mount and links, as its URDF gives them) that outweighs the UAV's airframe.
fn heavy_arm(scenario: &Scenario) -> Option<String> {
    let uav_kg = scenario.body_urdf.total_mass();
    let arm_kg = scenario.arm_urdf.as_ref()?.total_mass();
    (arm_kg > uav_kg).then(|| {
        format!(
            "the arm weighs {arm_kg:.3} kg, more than the UAV's {uav_kg:.3} kg (a URDF's \
             masses are in kg: were grams written?)"
        )
    })
}
