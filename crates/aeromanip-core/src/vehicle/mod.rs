//! Multirotor vehicle: rotors, allocation matrix and thrust allocators.
//!
//! A [`Vehicle`] is loaded once from a TOML vehicle file (format in [`config`]) and is
//! immutable afterwards. Per-step functions ([`rotors_body_wrench`], [`Allocator::allocate`],
//! [`Vehicle::motor_speed_rates`]) allocate nothing.
#![allow(non_snake_case)]

pub mod allocation;
pub mod config;
pub mod error;
pub mod qp;
pub mod rotor;

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

pub use allocation::{
    speeds_from_squared, AllocationMatrix, AllocationReport, AllocationStatus, Allocator,
    PseudoInverseAllocator, MAX_ROTORS,
};
pub use error::VehicleError;
pub use qp::{QpAllocator, QpAllocatorSettings};
pub use rotor::{
    rotors_angular_momentum_B, rotors_body_wrench, BodyWrench, Rotor, RotorWrenchTerms, Spin,
};

use allocation::check_rotor_count;
use config::VehicleFile;

/// A multirotor: its rotors, the airframe's URDF, and the allocation matrices.
#[derive(Debug, Clone)]
pub struct Vehicle {
    name: String,
    body_urdf_path: PathBuf,
    rotors: Vec<Rotor>,
    wrench_terms: RotorWrenchTerms,
    allocation: AllocationMatrix,
    drag: AirframeDrag,
}

/// The airframe's aerodynamic drag (a vehicle file's `[drag]`): a force at the airframe
/// frame's origin against its airspeed `u` (body axes, the body's velocity less the
/// wind's), `F_i = −(k_i + c_i |u|) u_i` for each body axis `i`: linear coefficients `k`
/// (rotor and induced drag, N/(m/s)) and quadratic `c` (parasitic drag, ½ ρ C_d A,
/// N/(m/s)²). No torque. Zero by default: no drag, as the paper's model has none.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct AirframeDrag {
    /// `k` (N·s/m), body axes x, y, z.
    #[serde(default)]
    pub linear_n_s_m: [f64; 3],
    /// `c` (N·s²/m²), body axes x, y, z.
    #[serde(default)]
    pub quadratic_n_s2_m2: [f64; 3],
}

impl AirframeDrag {
    /// Whether it is zero: no drag, nothing to evaluate.
    pub fn is_none(&self) -> bool {
        self.linear_n_s_m == [0.0; 3] && self.quadratic_n_s2_m2 == [0.0; 3]
    }

    /// The drag force (N, body axes) at airspeed `u` (m/s, body axes).
    #[inline]
    pub fn force(&self, u: &Vector3<f64>) -> Vector3<f64> {
        let speed = u.norm();
        Vector3::from_fn(|i, _| -(self.linear_n_s_m[i] + self.quadratic_n_s2_m2[i] * speed) * u[i])
    }

    /// Each coefficient finite and ≥ 0 (a negative one would feed the motion energy).
    fn validate(&self) -> Result<(), VehicleError> {
        let fields = [
            ("drag.linear_n_s_m", self.linear_n_s_m),
            ("drag.quadratic_n_s2_m2", self.quadratic_n_s2_m2),
        ];
        for (name, values) in fields {
            for (i, &value) in values.iter().enumerate() {
                if !(value.is_finite() && (0.0..1e6).contains(&value)) {
                    return Err(VehicleError::InvalidValue {
                        field: format!("{name}[{i}]"),
                        value,
                        requirement: "must be finite, ≥ 0 (a negative drag would push the \
                                      airframe along its airspeed) and under 1e6",
                    });
                }
            }
        }
        Ok(())
    }
}

impl Vehicle {
    /// Builds a vehicle from rotors given in code. Validates every rotor (errors name
    /// `rotors[i].<field>`) and that the rotors can produce every control input.
    pub fn new(
        name: impl Into<String>,
        body_urdf_path: impl Into<PathBuf>,
        rotors: Vec<Rotor>,
    ) -> Result<Self, VehicleError> {
        check_rotor_count(rotors.len())?;
        for (index, rotor) in rotors.iter().enumerate() {
            rotor.validate(&format!("rotors[{index}]"))?;
        }
        let allocation = AllocationMatrix::from_rotors(&rotors)?;
        Ok(Vehicle {
            name: name.into(),
            body_urdf_path: body_urdf_path.into(),
            wrench_terms: RotorWrenchTerms::new(&rotors),
            rotors,
            allocation,
            drag: AirframeDrag::default(),
        })
    }

    /// Parses a vehicle file's text. `source_name` labels errors (usually the file
    /// name); `body_urdf` is kept as written (relative paths stay relative).
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, VehicleError> {
        let file = VehicleFile::parse(text, source_name)?;
        let rotors = file.rotors().map_err(|e| e.in_source(source_name))?;
        let vehicle = Vehicle::new(file.name, file.body_urdf, rotors);
        vehicle
            .and_then(|v| v.with_drag(file.drag))
            .map_err(|e| e.in_source(source_name))
    }

    /// The vehicle with the airframe's drag `drag` (validated).
    pub fn with_drag(mut self, drag: AirframeDrag) -> Result<Self, VehicleError> {
        drag.validate()?;
        self.drag = drag;
        Ok(self)
    }

    /// The airframe's drag (zero unless the vehicle file's `[drag]` sets it).
    pub fn drag(&self) -> &AirframeDrag {
        &self.drag
    }

    /// Reads and parses a vehicle file; `body_urdf` is resolved relative to the file's
    /// folder. The only function here that does I/O.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, VehicleError> {
        let path = path.as_ref();
        let io = |source| VehicleError::Io {
            path: path.to_owned(),
            source,
        };
        // A shipped vehicle by its `shipped:` name, as a URDF takes one.
        let text = match crate::assets::shipped(&path.to_string_lossy()) {
            Some(text) => text.map_err(|e| io(std::io::Error::other(e)))?.to_string(),
            None => std::fs::read_to_string(path).map_err(io)?,
        };
        Self::from_file_text(&text, path)
    }

    /// A vehicle file's text, already read from `path` (a pipe can be read only once):
    /// `body_urdf` is resolved relative to `path`'s folder, as [`Vehicle::from_file`] does.
    pub fn from_file_text(text: &str, path: impl AsRef<Path>) -> Result<Self, VehicleError> {
        let path = path.as_ref();
        let mut vehicle = Vehicle::from_toml_str(text, &path.display().to_string())?;
        let prefix = crate::assets::SHIPPED_PREFIX;
        let body = vehicle.body_urdf_path.to_string_lossy().to_string();
        let shipped_vehicle = path.to_str().and_then(|p| p.strip_prefix(prefix));
        if body.starts_with(prefix) || !vehicle.body_urdf_path.is_relative() {
            // Named wherever the vehicle file is.
        } else if let Some(asset) = shipped_vehicle {
            // A shipped vehicle's airframe is a shipped asset beside it.
            let joined = crate::assets::join(asset, &body);
            vehicle.body_urdf_path = format!("{prefix}{joined}").into();
        } else {
            let folder = path.parent().unwrap_or_else(|| Path::new(""));
            vehicle.body_urdf_path = folder.join(&vehicle.body_urdf_path);
        }
        Ok(vehicle)
    }

    /// Name from the vehicle file.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Path of the airframe's URDF (relative to the vehicle file's folder already
    /// applied when loaded with [`Vehicle::from_file`]).
    pub fn body_urdf_path(&self) -> &Path {
        &self.body_urdf_path
    }

    /// The rotors, in file order.
    pub fn rotors(&self) -> &[Rotor] {
        &self.rotors
    }

    /// Number of rotors N.
    pub fn rotor_count(&self) -> usize {
        self.rotors.len()
    }

    /// Allocation matrices of the rotors.
    pub fn allocation(&self) -> &AllocationMatrix {
        &self.allocation
    }

    /// A pseudo-inverse allocator for this vehicle.
    pub fn pseudo_inverse_allocator(&self) -> PseudoInverseAllocator {
        PseudoInverseAllocator::new(self.allocation.clone())
    }

    /// A QP allocator for this vehicle.
    pub fn qp_allocator(&self, settings: QpAllocatorSettings) -> Result<QpAllocator, VehicleError> {
        QpAllocator::new(self.allocation.clone(), settings)
    }

    /// The allocator a scenario asks for, boxed (`Send`, so runs can go to threads).
    pub fn allocator(
        &self,
        choice: &AllocatorChoice,
    ) -> Result<Box<dyn Allocator + Send>, VehicleError> {
        Ok(match choice {
            AllocatorChoice::PseudoInverse => Box::new(self.pseudo_inverse_allocator()),
            AllocatorChoice::Qp(settings) => Box::new(self.qp_allocator(settings.clone())?),
        })
    }

    /// Thrust along body +z with every rotor at its maximum speed, N.
    pub fn max_thrust_N(&self) -> f64 {
        self.allocation.max_thrust_N()
    }

    /// Fails with [`VehicleError::CannotLift`] (naming both numbers) unless the rotors at
    /// full speed out-thrust `weight_N` (N, finite and ≥ 0).
    pub fn check_can_lift(&self, weight_N: f64) -> Result<(), VehicleError> {
        error::check_non_negative(|| "weight_N".into(), weight_N)?;
        let max_thrust_N = self.max_thrust_N();
        if max_thrust_N > weight_N {
            Ok(())
        } else {
            Err(VehicleError::CannotLift {
                max_thrust_N,
                weight_N,
            })
        }
    }

    /// Total rotor wrench on the body (see [`rotors_body_wrench`]), from coefficients
    /// cached when the vehicle was built.
    pub fn body_wrench(
        &self,
        speed_rad_s: &[f64],
        speed_rate_rad_s2: &[f64],
        angular_velocity_B: &Vector3<f64>,
    ) -> BodyWrench {
        self.wrench_terms
            .wrench(speed_rad_s, speed_rate_rad_s2, angular_velocity_B)
    }

    /// Motor lag derivatives `Ω̇_i = (clamp(Ω_cmd,i) − Ω_i)/τ_i` into `out_rate_rad_s2`
    /// (0 for motors without lag, whose speed the caller sets to the clamped command).
    pub fn motor_speed_rates(
        &self,
        speed_rad_s: &[f64],
        command_rad_s: &[f64],
        out_rate_rad_s2: &mut [f64],
    ) {
        assert_eq!(speed_rad_s.len(), self.rotor_count(), "one speed per rotor");
        assert_eq!(
            command_rad_s.len(),
            self.rotor_count(),
            "one command per rotor"
        );
        assert_eq!(
            out_rate_rad_s2.len(),
            self.rotor_count(),
            "one rate per rotor"
        );
        let states = speed_rad_s.iter().zip(command_rad_s);
        for ((out, rotor), (&speed, &command)) in
            out_rate_rad_s2.iter_mut().zip(&self.rotors).zip(states)
        {
            *out = rotor.speed_rate_rad_s2(speed, command);
        }
    }
}

/// Which allocator a scenario uses (`allocator = "pseudo_inverse"` or
/// `[allocator.qp]` with [`QpAllocatorSettings`] fields; `allocator = "qp"` is the QP
/// allocator with its default settings).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AllocatorChoice {
    /// [`PseudoInverseAllocator`].
    PseudoInverse,
    /// [`QpAllocator`] with its settings.
    Qp(QpAllocatorSettings),
}

impl<'de> Deserialize<'de> for AllocatorChoice {
    /// A name (either allocator, the QP one with its defaults) or a table; serde's derived
    /// enum takes the QP allocator only as a table, and said "expected newtype variant"
    /// to `allocator = "qp"`.
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct Choice;
        impl<'de> serde::de::Visitor<'de> for Choice {
            type Value = AllocatorChoice;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"pseudo_inverse\", \"qp\" or a [allocator.qp] table")
            }
            fn visit_str<E: serde::de::Error>(self, name: &str) -> Result<Self::Value, E> {
                match name {
                    // The CLI's short name too, so that a value copies either way.
                    "pseudo_inverse" | "pinv" => Ok(AllocatorChoice::PseudoInverse),
                    "qp" => Ok(AllocatorChoice::Qp(QpAllocatorSettings::default())),
                    other => Err(E::unknown_variant(other, &["pseudo_inverse", "qp"])),
                }
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Self::Value, A::Error> {
                use serde::de::Error;
                // serde's derived enum said "invalid type: map, expected enum" to an empty
                // table and "invalid length 2" to one of two allocators.
                let one = "the allocator table holds exactly one of `qp = { … }` (the QP \
                           allocator's settings) and `pseudo_inverse = {}`";
                let choice = match map.next_key::<String>()?.as_deref() {
                    Some("qp") => AllocatorChoice::Qp(map.next_value()?),
                    Some("pseudo_inverse") => {
                        // It has no settings: a key there is a mistake, not ignored.
                        map.next_value::<NoSettings>()?;
                        AllocatorChoice::PseudoInverse
                    }
                    Some(other) => {
                        return Err(A::Error::unknown_variant(other, &["pseudo_inverse", "qp"]))
                    }
                    None => return Err(A::Error::custom(one)),
                };
                match map.next_key::<String>()? {
                    None => Ok(choice),
                    Some(_) => Err(A::Error::custom(one)),
                }
            }
        }
        deserializer.deserialize_any(Choice)
    }
}

/// The table of an allocator without settings (`pseudo_inverse = {}`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoSettings {}

/// The pseudo-inverse, as a scenario that names no allocator has.
impl Default for AllocatorChoice {
    fn default() -> Self {
        AllocatorChoice::PseudoInverse
    }
}

#[cfg(test)]
pub(crate) mod test_vehicle {
    //! The S1000 asset, for tests in this module tree.
    use super::Vehicle;

    /// Path of the S1000 vehicle file, from the crate folder.
    pub const S1000_PATH: &str = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/vehicles/s1000.toml"
    );

    /// The S1000 loaded from the asset.
    pub fn s1000() -> Vehicle {
        Vehicle::from_file(S1000_PATH).expect("the S1000 asset loads")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct Scenario {
        allocator: AllocatorChoice,
    }

    #[test]
    fn allocator_choice_reads_from_scenario_toml() {
        let pinv: Scenario = toml::from_str("allocator = \"pseudo_inverse\"").unwrap();
        assert_eq!(pinv.allocator, AllocatorChoice::PseudoInverse);
        let qp: Scenario = toml::from_str("[allocator.qp]\nfast_path = false").unwrap();
        let expected = QpAllocatorSettings {
            fast_path: false,
            ..Default::default()
        };
        assert_eq!(qp.allocator, AllocatorChoice::Qp(expected));
        assert!(toml::from_str::<Scenario>("allocator = \"lsq\"").is_err());
        let vehicle = test_vehicle::s1000();
        for choice in [pinv.allocator, qp.allocator] {
            let mut allocator = vehicle.allocator(&choice).unwrap();
            let mut speed_sq = [0.0; 8];
            let report =
                allocator.allocate(&nalgebra::Vector4::new(88.29, 0.0, 0.0, 0.0), &mut speed_sq);
            assert_eq!(report.status, AllocationStatus::Solved);
        }
    }

    #[test]
    fn allocators_and_vehicle_can_move_between_threads() {
        fn assert_send<T: Send + Sync>() {}
        assert_send::<Vehicle>();
        assert_send::<PseudoInverseAllocator>();
        assert_send::<QpAllocator>();
    }

    #[test]
    fn motor_speed_rates_follow_commands() {
        let vehicle = test_vehicle::s1000();
        let mut rates = [0.0; 8];
        vehicle.motor_speed_rates(&[400.0; 8], &[430.0; 8], &mut rates);
        assert!(
            rates.iter().all(|&r| (r - 1000.0).abs() < 1e-9),
            "{rates:?}"
        );
    }
}
