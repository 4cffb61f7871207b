//! The vehicle file (TOML) and its resolution into [`Rotor`]s.
//!
//! ```toml
//! name = "DJI S1000"
//! body_urdf = "../urdf/s1000_body.urdf"   # relative to this file
//!
//! [rotor_defaults]                        # any rotor field except position/axis/spin
//! thrust_coefficient = 7.2e-5             # N/(rad/s)²
//! drag_torque_coefficient = 1.8e-6        # N·m/(rad/s)²
//! time_constant_s = 0.03
//! speed_min_rad_s = 0.0
//! speed_max_rad_s = 650.0
//! inertia_kg_m2 = 1.6e-4
//!
//! [[rotors]]
//! position_m = [0.4827, 0.2000, 0.08]
//! axis = [0.0, 0.0, 1.0]                  # optional, default +z; normalised on load
//! spin = "ccw"                            # or "cw"
//! thrust_coefficient = 7.0e-5             # optional per-rotor override
//!
//! [drag]                                  # optional: the airframe's drag, body axes
//! linear_n_s_m = [0.3, 0.3, 0.5]          # N per m/s of airspeed
//! quadratic_n_s2_m2 = [0.0, 0.0, 0.0]     # N per (m/s)², times the airspeed's norm
//! ```
//!
//! Unknown keys are rejected. Errors name fields as `rotors[i].<field>` (index from 0,
//! in file order) or `rotor_defaults.<field>` when the value came from the defaults.

use nalgebra::Vector3;
use serde::Deserialize;

use super::error::VehicleError;
use super::rotor::{unit_axis, Rotor, Spin};

/// The whole vehicle file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct VehicleFile {
    pub name: String,
    pub body_urdf: String,
    #[serde(default)]
    pub rotor_defaults: RotorParameters,
    #[serde(default)]
    pub rotors: Vec<RotorEntry>,
    #[serde(default)]
    pub drag: super::AirframeDrag,
}

/// Rotor parameters that `[rotor_defaults]` may set and each rotor may override.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RotorParameters {
    pub thrust_coefficient: Option<f64>,
    pub drag_torque_coefficient: Option<f64>,
    pub time_constant_s: Option<f64>,
    pub speed_min_rad_s: Option<f64>,
    pub speed_max_rad_s: Option<f64>,
    pub inertia_kg_m2: Option<f64>,
}

/// One `[[rotors]]` entry. (serde's `flatten` cannot be combined with
/// `deny_unknown_fields`, so the overridable parameters are repeated here.)
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RotorEntry {
    pub position_m: [f64; 3],
    pub axis: Option<[f64; 3]>,
    pub spin: Spin,
    pub thrust_coefficient: Option<f64>,
    pub drag_torque_coefficient: Option<f64>,
    pub time_constant_s: Option<f64>,
    pub speed_min_rad_s: Option<f64>,
    pub speed_max_rad_s: Option<f64>,
    pub inertia_kg_m2: Option<f64>,
}

impl VehicleFile {
    /// Parses TOML text; toml's message carries the line, column and key.
    pub fn parse(text: &str, source_name: &str) -> Result<Self, VehicleError> {
        toml::from_str(text).map_err(|e| VehicleError::Parse {
            source_name: source_name.to_owned(),
            message: crate::sim::scenario::plain_type_names(&e.to_string()),
        })
    }

    /// Resolves every rotor against the defaults and validates it.
    pub fn rotors(&self) -> Result<Vec<Rotor>, VehicleError> {
        if self.rotors.is_empty() {
            return Err(VehicleError::NoRotors);
        }
        self.rotors
            .iter()
            .enumerate()
            .map(|(index, entry)| entry.resolve(index, &self.rotor_defaults))
            .collect()
    }
}

impl RotorEntry {
    fn resolve(&self, index: usize, defaults: &RotorParameters) -> Result<Rotor, VehicleError> {
        let prefix = format!("rotors[{index}]");
        let axis = Vector3::from(self.axis.unwrap_or([0.0, 0.0, 1.0]));
        let axis_B = unit_axis(&axis).ok_or_else(|| VehicleError::InvalidAxis {
            field: format!("{prefix}.axis"),
            axis: axis.into(),
        })?;
        let pick = |own: Option<f64>,
                    default: Option<f64>,
                    name: &str|
         -> Result<(f64, String), VehicleError> {
            match (own, default) {
                (Some(value), _) => Ok((value, format!("{prefix}.{name}"))),
                (None, Some(value)) => Ok((value, format!("rotor_defaults.{name}"))),
                (None, None) => Err(VehicleError::MissingField {
                    field: format!("{prefix}.{name}"),
                }),
            }
        };
        let fields = [
            pick(
                self.thrust_coefficient,
                defaults.thrust_coefficient,
                "thrust_coefficient",
            )?,
            pick(
                self.drag_torque_coefficient,
                defaults.drag_torque_coefficient,
                "drag_torque_coefficient",
            )?,
            pick(
                self.time_constant_s,
                defaults.time_constant_s,
                "time_constant_s",
            )?,
            pick(
                self.speed_min_rad_s,
                defaults.speed_min_rad_s,
                "speed_min_rad_s",
            )?,
            pick(
                self.speed_max_rad_s,
                defaults.speed_max_rad_s,
                "speed_max_rad_s",
            )?,
            pick(self.inertia_kg_m2, defaults.inertia_kg_m2, "inertia_kg_m2")?,
        ];
        let rotor = Rotor {
            position_m: Vector3::from(self.position_m),
            axis_B,
            spin: self.spin,
            thrust_coefficient: fields[0].0,
            drag_torque_coefficient: fields[1].0,
            time_constant_s: fields[2].0,
            speed_min_rad_s: fields[3].0,
            speed_max_rad_s: fields[4].0,
            inertia_kg_m2: fields[5].0,
        };
        // Validate, then rename the field to where its value came from (a bad default
        // should be reported as `rotor_defaults.x`, not as the first rotor's).
        rotor
            .validate(&prefix)
            .map_err(|error| rename_field(error, &fields))?;
        Ok(rotor)
    }
}

/// Replaces a `rotors[i].<name>` field path in `error` by the path the value came from.
fn rename_field(error: VehicleError, origins: &[(f64, String)]) -> VehicleError {
    let origin_of = |field: String| {
        origins
            .iter()
            .map(|(_, origin)| origin)
            .find(|origin| origin.rsplit('.').next() == field.rsplit('.').next())
            .cloned()
            .unwrap_or(field)
    };
    match error {
        VehicleError::InvalidValue {
            field,
            value,
            requirement,
        } => VehicleError::InvalidValue {
            field: origin_of(field),
            value,
            requirement,
        },
        VehicleError::SpeedLimitsReversed {
            field_min,
            min_rad_s,
            field_max,
            max_rad_s,
        } => VehicleError::SpeedLimitsReversed {
            field_min: origin_of(field_min),
            min_rad_s,
            field_max: origin_of(field_max),
            max_rad_s,
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use crate::vehicle::test_vehicle::{s1000, S1000_PATH};
    use crate::vehicle::{Spin, Vehicle, VehicleError};

    /// A valid two-line-per-rotor quadrotor "X" file whose pieces tests replace.
    fn quad(defaults: &str, rotor_extra: [&str; 4]) -> String {
        let positions = [
            "[0.2, 0.2, 0.0]",
            "[-0.2, 0.2, 0.0]",
            "[-0.2, -0.2, 0.0]",
            "[0.2, -0.2, 0.0]",
        ];
        let spins = ["ccw", "cw", "ccw", "cw"];
        let mut text =
            format!("name = \"quad\"\nbody_urdf = \"quad.urdf\"\n[rotor_defaults]\n{defaults}\n");
        for i in 0..4 {
            text += &format!(
                "[[rotors]]\nposition_m = {}\nspin = \"{}\"\n{}\n",
                positions[i], spins[i], rotor_extra[i]
            );
        }
        text
    }

    const DEFAULTS: &str = "thrust_coefficient = 1e-5\ndrag_torque_coefficient = 2e-7\n\
        time_constant_s = 0.02\nspeed_min_rad_s = 0.0\nspeed_max_rad_s = 1000.0\n\
        inertia_kg_m2 = 1e-5";

    fn error_of(text: &str) -> String {
        Vehicle::from_toml_str(text, "test.toml")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn s1000_asset_loads_with_paper_layout() {
        let vehicle = s1000();
        assert_eq!(vehicle.rotor_count(), 8);
        assert_eq!(vehicle.name(), "DJI S1000");
        for (k, rotor) in vehicle.rotors().iter().enumerate() {
            let azimuth = (22.5 + 45.0 * k as f64).to_radians();
            let radius = rotor.position_m.xy().norm();
            assert!((radius - 0.5225).abs() < 1e-5, "rotor {k} radius {radius}");
            let rotor_azimuth = rotor.position_m.y.atan2(rotor.position_m.x);
            let wrapped = (rotor_azimuth - azimuth + std::f64::consts::PI)
                .rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            assert!(wrapped.abs() < 1e-5, "rotor {k} azimuth");
            let expected_spin = if k % 2 == 0 { Spin::Ccw } else { Spin::Cw };
            assert_eq!(rotor.spin, expected_spin);
            assert_eq!(rotor.thrust_coefficient, 7.2e-5);
            assert_eq!(rotor.speed_max_rad_s, 650.0);
        }
        // body_urdf is resolved relative to the vehicle file.
        let expected = std::path::Path::new(S1000_PATH)
            .parent()
            .unwrap()
            .join("../urdf/s1000_body.urdf");
        assert_eq!(vehicle.body_urdf_path(), expected);
    }

    /// A `shipped:` airframe is named wherever the vehicle file is (it was joined to the
    /// file's folder), and a shipped vehicle's own airframe resolves among the shipped
    /// assets; both load.
    #[test]
    fn a_shipped_airframe_is_found_from_any_vehicle_file() {
        let shipped = crate::assets::embedded("vehicles/s1000.toml").unwrap();
        let vehicle = Vehicle::from_file_text(shipped, "shipped:vehicles/s1000.toml").unwrap();
        let body = std::path::Path::new("shipped:urdf/s1000_body.urdf");
        assert_eq!(vehicle.body_urdf_path(), body);
        let mine = shipped.replace("../urdf/s1000_body.urdf", "shipped:urdf/s1000_body.urdf");
        assert_ne!(mine, shipped);
        let vehicle = Vehicle::from_file_text(&mine, "/some/folder/v.toml").unwrap();
        assert_eq!(vehicle.body_urdf_path(), body);
        // `from_file` takes the shipped name too, and so `load` a shipped scenario's.
        let by_name = Vehicle::from_file("shipped:vehicles/s1000.toml").unwrap();
        assert_eq!(by_name.body_urdf_path(), body);
        let e = Vehicle::from_file("shipped:vehicles/nope.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("no shipped asset 'vehicles/nope.toml'"), "{e}");
        let hover = crate::sim::Scenario::load("shipped:scenarios/hover.toml").unwrap();
        assert_eq!(
            hover.file,
            crate::sim::Scenario::builtin("hover").unwrap().file
        );
        let src = crate::model::UrdfSource::from_file(body).unwrap();
        let text = crate::assets::embedded("urdf/s1000_body.urdf").unwrap();
        assert_eq!(
            src.robot.name,
            urdf_rs::read_from_string(text).unwrap().name
        );
        let e = crate::model::UrdfSource::from_file("shipped:urdf/nope.urdf").unwrap_err();
        let e = e.to_string();
        assert!(
            e.contains("no shipped asset 'urdf/nope.urdf'")
                && e.contains("shipped:urdf/arm_3dof.urdf")
                && !e.contains(".toml"),
            "{e}"
        );
    }

    #[test]
    fn per_rotor_override_and_axis_normalisation() {
        let text = quad(
            DEFAULTS,
            [
                "thrust_coefficient = 2e-5\naxis = [0.0, 0.0, 3.0]",
                "",
                "",
                "",
            ],
        );
        let vehicle = Vehicle::from_toml_str(&text, "test.toml").unwrap();
        assert_eq!(vehicle.rotors()[0].thrust_coefficient, 2e-5);
        assert_eq!(vehicle.rotors()[1].thrust_coefficient, 1e-5);
        assert_eq!(vehicle.rotors()[0].axis_B, nalgebra::Vector3::z());
        assert_eq!(vehicle.body_urdf_path(), std::path::Path::new("quad.urdf"));
    }

    #[test]
    fn missing_file_names_the_file() {
        let message = Vehicle::from_file("/no/such/vehicle.toml")
            .unwrap_err()
            .to_string();
        assert!(message.contains("/no/such/vehicle.toml"), "{message}");
    }

    #[test]
    fn parse_error_names_file_line_and_key() {
        let text = quad(DEFAULTS, ["", "", "thrust_coeficient = 1e-5", ""]);
        let message = error_of(&text);
        assert!(message.starts_with("test.toml: "), "{message}");
        assert!(message.contains("thrust_coeficient"), "{message}");
        assert!(message.contains("line"), "{message}");
    }

    #[test]
    fn unknown_top_level_key_is_rejected() {
        let text = format!("mass_kg = 3.0\n{}", quad(DEFAULTS, ["", "", "", ""]));
        assert!(error_of(&text).contains("mass_kg"));
    }

    #[test]
    fn no_rotors_is_rejected() {
        let text = format!("name = \"x\"\nbody_urdf = \"x.urdf\"\n[rotor_defaults]\n{DEFAULTS}\n");
        let message = error_of(&text);
        assert!(
            message.contains("rotors") && message.contains("no rotors"),
            "{message}"
        );
        assert!(matches!(
            Vehicle::new("x", "x.urdf", vec![]),
            Err(VehicleError::NoRotors)
        ));
    }

    #[test]
    fn negative_coefficient_names_rotor_and_value() {
        let text = quad(DEFAULTS, ["", "", "", "thrust_coefficient = -1e-5"]);
        let message = error_of(&text);
        assert!(
            message.contains("rotors[3].thrust_coefficient = -1e-5"),
            "{message}"
        );
    }

    #[test]
    fn bad_default_is_reported_as_the_default() {
        let defaults = DEFAULTS.replace(
            "drag_torque_coefficient = 2e-7",
            "drag_torque_coefficient = nan",
        );
        let message = error_of(&quad(&defaults, ["", "", "", ""]));
        assert!(
            message.contains("rotor_defaults.drag_torque_coefficient = NaN"),
            "{message}"
        );
    }

    #[test]
    fn infinite_inertia_is_rejected() {
        let message = error_of(&quad(DEFAULTS, ["", "inertia_kg_m2 = inf", "", ""]));
        assert!(
            message.contains("rotors[1].inertia_kg_m2 = inf"),
            "{message}"
        );
    }

    #[test]
    fn reversed_speed_limits_are_rejected() {
        let message = error_of(&quad(DEFAULTS, ["", "", "speed_min_rad_s = 1200.0", ""]));
        assert!(
            message.contains("rotors[2].speed_min_rad_s = 1200")
                && message.contains("rotor_defaults.speed_max_rad_s = 1000"),
            "{message}"
        );
    }

    #[test]
    fn negative_speed_limit_is_rejected() {
        let message = error_of(&quad(DEFAULTS, ["speed_min_rad_s = -10.0", "", "", ""]));
        assert!(
            message.contains("rotors[0].speed_min_rad_s = -10.0"),
            "{message}"
        );
    }

    #[test]
    fn zero_axis_is_rejected() {
        let message = error_of(&quad(DEFAULTS, ["", "axis = [0.0, 0.0, 0.0]", "", ""]));
        assert!(
            message.contains("rotors[1].axis = [0.0, 0.0, 0.0]"),
            "{message}"
        );
    }

    #[test]
    fn missing_parameter_is_named() {
        let defaults = DEFAULTS.replace("time_constant_s = 0.02\n", "");
        let message = error_of(&quad(&defaults, ["", "", "", ""]));
        assert!(
            message.contains("rotors[0].time_constant_s: missing"),
            "{message}"
        );
    }

    /// Neighbours spinning the same way (the two front rotors one way, the two back ones
    /// the other): pitching the body yaws it too, and the hint says the spins are the
    /// cause (it said "too few rotors, or rotors on one line").
    #[test]
    fn neighbours_spinning_one_way_tie_a_tilt_to_yaw() {
        let rotors = quad(DEFAULTS, ["", "", "", ""]);
        let mut parts: Vec<String> = rotors.split("[[rotors]]").map(str::to_string).collect();
        // Rotors 0 and 3 are the front pair, 1 and 2 the back one.
        parts[3] = parts[3].replace("\"ccw\"", "\"cw\"");
        parts[4] = parts[4].replace("\"cw\"", "\"ccw\"");
        let message = error_of(&parts.join("[[rotors]]"));
        assert!(
            message.contains("rank 3 < 4")
                && message.contains("tied to the yaw torque: the rotors on one side spin")
                && !message.contains("on one line"),
            "{message}"
        );
    }

    #[test]
    fn rotors_all_spinning_one_way_cannot_yaw() {
        let text = quad(DEFAULTS, ["", "", "", ""]).replace("\"cw\"", "\"ccw\"");
        let message = error_of(&text);
        assert!(
            message.contains("rank 3 < 4")
                && message.contains("rotors")
                && message.contains("all rotors spin the same way"),
            "{message}"
        );
        // The unreachable direction mixes thrust and yaw: every rotor that lifts also
        // yaws the body clockwise.
        let Err(VehicleError::InSource { error, .. }) = Vehicle::from_toml_str(&text, "t") else {
            panic!("expected a tagged error");
        };
        let VehicleError::RankDeficient {
            unreachable_direction,
            ..
        } = *error
        else {
            panic!("expected RankDeficient");
        };
        assert!(
            unreachable_direction[3].abs() > 0.5,
            "{unreachable_direction:?}"
        );
        assert!((unreachable_direction[0] - unreachable_direction[3]).abs() < 1e-9);
    }

    /// The S1000 with every rotor spinning one way: its singular value comes out of the
    /// Gram matrix at ~1e-8 of the largest, not zero, and must still count as rank 3.
    #[test]
    fn the_s1000_with_one_spin_cannot_yaw() {
        let text = std::fs::read_to_string(super::super::test_vehicle::S1000_PATH).unwrap();
        let one_spin = text.replace("spin = \"cw\"", "spin = \"ccw\"");
        assert_ne!(one_spin, text);
        let message = error_of(&one_spin);
        assert!(message.contains("rank 3 < 4"), "{message}");
    }

    #[test]
    fn too_few_rotors_cannot_control_every_axis() {
        let text = format!(
            "name = \"x\"\nbody_urdf = \"x.urdf\"\n[rotor_defaults]\n{DEFAULTS}\n\
             [[rotors]]\nposition_m = [0.2, 0.0, 0.0]\nspin = \"ccw\"\n"
        );
        let message = error_of(&text);
        assert!(
            message.contains("rank 1 < 4") && message.contains("too few rotors"),
            "{message}"
        );
    }

    /// Each cause of a missing input gets its own hint, and a rotor without thrust is
    /// refused by its field before any rank is taken.
    #[test]
    fn a_missing_input_is_explained_by_its_cause() {
        let text = std::fs::read_to_string(S1000_PATH).unwrap();
        let set = |key: &str, value: &str| {
            let line = text.lines().find(|l| l.starts_with(key)).unwrap();
            text.replace(line, &format!("{key} = {value}"))
        };
        let message = error_of(&set("drag_torque_coefficient", "0.0"));
        assert!(
            message.contains("rank 3 < 4") && message.contains("no yaw torque"),
            "{message}"
        );
        assert!(!message.contains("spin the same way"), "{message}");
        let message = error_of(&set("thrust_coefficient", "0.0"));
        assert!(
            message.contains("rotor_defaults.thrust_coefficient = 0.0: must be finite and > 0"),
            "{message}"
        );
    }

    #[test]
    fn weight_above_max_thrust_cannot_be_lifted() {
        let vehicle = s1000();
        assert!(vehicle.check_can_lift(9.0 * 9.81).is_ok());
        let message = vehicle.check_can_lift(300.0).unwrap_err().to_string();
        assert!(
            message.contains("243.36 N") && message.contains("300.00 N"),
            "{message}"
        );
        let message = vehicle.check_can_lift(-1.0).unwrap_err().to_string();
        assert!(message.contains("weight_N = -1.0"), "{message}");
    }
}
