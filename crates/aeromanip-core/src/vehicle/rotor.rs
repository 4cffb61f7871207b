//! One rotor (motor + propeller) and the body wrench the rotors exert on the airframe.
//!
//! Model: thrust `k_f Ω² a` applied at the rotor position `p_BoR_B`, drag reaction torque
//! `-s k_m Ω² a`, gyroscopic torque `-ω_B × h` with the rotors' angular momentum
//! `h = Σ I_zr s_i Ω_i a_i`, and the reaction to spinning a rotor up, `-Σ I_zr s_i Ω̇_i a_i`.
//! `a` is the unit rotor axis in B, `s = +1` for [`Spin::Ccw`] and `-1` for [`Spin::Cw`].
//! Speeds Ω are magnitudes (≥ 0); the spin direction carries the sign.
#![allow(non_snake_case)]

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::error::{check_non_negative, check_positive, VehicleError};

/// Direction a rotor spins, seen from above the tip of its axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Spin {
    /// Counter-clockwise seen from above the axis: rotor angular velocity along `+axis`.
    /// Its drag reaction torque on the body points along `-axis`.
    Ccw,
    /// Clockwise seen from above the axis: rotor angular velocity along `-axis`.
    Cw,
}

impl Spin {
    /// `+1` for [`Spin::Ccw`], `-1` for [`Spin::Cw`]: the sign of the rotor's angular
    /// velocity along its axis.
    pub fn sign(self) -> f64 {
        match self {
            Spin::Ccw => 1.0,
            Spin::Cw => -1.0,
        }
    }
}

/// A rotor: where it is, which way it pushes and spins, and its motor.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotor {
    /// Rotor hub position relative to the UAV centre of mass, in B (`p_BoR_B`), m.
    pub position_m: Vector3<f64>,
    /// Unit thrust axis in B (dimensionless); thrust points along `+axis_B`.
    pub axis_B: Vector3<f64>,
    /// Spin direction about `axis_B`.
    pub spin: Spin,
    /// Thrust coefficient `k_f`: thrust = `k_f Ω²`, N/(rad/s)².
    pub thrust_coefficient: f64,
    /// Drag-torque coefficient `k_m`: reaction torque = `k_m Ω²`, N·m/(rad/s)².
    pub drag_torque_coefficient: f64,
    /// First-order motor time constant τ, s; 0 means the speed follows the command at once.
    pub time_constant_s: f64,
    /// Lowest commanded speed, rad/s (≥ 0).
    pub speed_min_rad_s: f64,
    /// Highest commanded speed, rad/s (> 0, ≥ `speed_min_rad_s`).
    pub speed_max_rad_s: f64,
    /// Moment of inertia of the spinning parts about the rotor axis `I_zr`, kg·m².
    pub inertia_kg_m2: f64,
}

/// A wrench on the UAV body, about its centre of mass, expressed in B.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyWrench {
    /// Torque about the CoM, in B, N·m.
    pub torque_B: Vector3<f64>,
    /// Force, in B, N.
    pub force_B: Vector3<f64>,
}

impl std::ops::Add for BodyWrench {
    type Output = BodyWrench;
    fn add(self, other: BodyWrench) -> BodyWrench {
        BodyWrench {
            torque_B: self.torque_B + other.torque_B,
            force_B: self.force_B + other.force_B,
        }
    }
}

impl Rotor {
    /// `+1` for counter-clockwise, `-1` for clockwise spin.
    pub fn spin_sign(&self) -> f64 {
        self.spin.sign()
    }

    /// Body wrench per unit Ω² (N/(rad/s)² and N·m/(rad/s)²): thrust force, its moment
    /// about the CoM, and the drag reaction torque.
    pub fn wrench_per_speed_sq(&self) -> BodyWrench {
        let force_B = self.thrust_coefficient * self.axis_B;
        let drag_B = -self.spin_sign() * self.drag_torque_coefficient * self.axis_B;
        BodyWrench {
            torque_B: self.position_m.cross(&force_B) + drag_B,
            force_B,
        }
    }

    /// Thrust magnitude at `speed_rad_s`, N.
    pub fn thrust_N(&self, speed_rad_s: f64) -> f64 {
        self.thrust_coefficient * speed_rad_s * speed_rad_s
    }

    /// Angular momentum of the spinning parts per unit speed, `I_zr s a`, in B, kg·m².
    pub fn momentum_per_speed(&self) -> Vector3<f64> {
        (self.inertia_kg_m2 * self.spin_sign()) * self.axis_B
    }

    /// Angular momentum of the spinning parts at `speed_rad_s`, in B, kg·m²/s.
    pub fn angular_momentum_B(&self, speed_rad_s: f64) -> Vector3<f64> {
        (self.inertia_kg_m2 * self.spin_sign() * speed_rad_s) * self.axis_B
    }

    /// Speed command limited to `[speed_min_rad_s, speed_max_rad_s]`, rad/s. A NaN command
    /// becomes the minimum speed, so a bad controller output cannot poison the state.
    pub fn clamp_speed_rad_s(&self, command_rad_s: f64) -> f64 {
        if command_rad_s.is_nan() {
            return self.speed_min_rad_s;
        }
        command_rad_s.clamp(self.speed_min_rad_s, self.speed_max_rad_s)
    }

    /// Whether the motor has a first-order lag. Without one (`time_constant_s == 0`) the
    /// speed is not a state: set it to [`Self::clamp_speed_rad_s`] of the command.
    pub fn has_motor_lag(&self) -> bool {
        self.time_constant_s > 0.0
    }

    /// Motor lag derivative `Ω̇ = (clamp(Ω_cmd) − Ω)/τ`, rad/s². Returns 0 for a motor
    /// without lag (see [`Self::has_motor_lag`]).
    pub fn speed_rate_rad_s2(&self, speed_rad_s: f64, command_rad_s: f64) -> f64 {
        if !self.has_motor_lag() {
            return 0.0;
        }
        (self.clamp_speed_rad_s(command_rad_s) - speed_rad_s) / self.time_constant_s
    }

    /// Checks every field; `field_prefix` (e.g. `rotors[3]`) names the rotor in errors.
    /// The axis must already be non-zero; it is checked to be unit length here.
    pub fn validate(&self, field_prefix: &str) -> Result<(), VehicleError> {
        let field = |name: &str| format!("{field_prefix}.{name}");
        check_finite_vector(&field("position_m"), &self.position_m)?;
        let axis_norm = self.axis_B.norm();
        if !axis_norm.is_finite() || (axis_norm - 1.0).abs() > 1e-9 {
            return Err(VehicleError::InvalidAxis {
                field: field("axis"),
                axis: self.axis_B.into(),
            });
        }
        // A rotor without thrust can neither lift nor steer.
        check_positive(|| field("thrust_coefficient"), self.thrust_coefficient)?;
        check_non_negative(
            || field("drag_torque_coefficient"),
            self.drag_torque_coefficient,
        )?;
        check_non_negative(|| field("time_constant_s"), self.time_constant_s)?;
        check_non_negative(|| field("inertia_kg_m2"), self.inertia_kg_m2)?;
        check_non_negative(|| field("speed_min_rad_s"), self.speed_min_rad_s)?;
        check_positive(|| field("speed_max_rad_s"), self.speed_max_rad_s)?;
        // The allocation works in squared speeds, and the QP in their squares: far past
        // any rotor (a fast one turns under 2 000 rad/s), they would overflow to NaN.
        if self.speed_max_rad_s > MAX_SPEED_RAD_S {
            return Err(VehicleError::InvalidValue {
                field: field("speed_max_rad_s"),
                value: self.speed_max_rad_s,
                requirement: "at most 1e6 rad/s (a fast rotor turns under 2000)",
            });
        }
        if self.speed_min_rad_s > self.speed_max_rad_s {
            return Err(VehicleError::SpeedLimitsReversed {
                field_min: field("speed_min_rad_s"),
                min_rad_s: self.speed_min_rad_s,
                field_max: field("speed_max_rad_s"),
                max_rad_s: self.speed_max_rad_s,
            });
        }
        Ok(())
    }
}

/// The largest `speed_max_rad_s` a rotor may have (rad/s).
pub const MAX_SPEED_RAD_S: f64 = 1e6;

/// Normalises a rotor axis; `None` when it has no direction (zero, NaN or infinite).
pub fn unit_axis(axis: &Vector3<f64>) -> Option<Vector3<f64>> {
    let norm = axis.norm();
    (norm.is_finite() && norm > 0.0).then(|| axis / norm)
}

fn check_finite_vector(field: &str, value: &Vector3<f64>) -> Result<(), VehicleError> {
    match value.iter().find(|component| !component.is_finite()) {
        None => Ok(()),
        Some(&bad) => Err(VehicleError::InvalidValue {
            field: field.to_owned(),
            value: bad,
            requirement: "every component must be finite",
        }),
    }
}

/// Angular momentum of all rotors relative to the body, in B, kg·m²/s:
/// `h = Σ I_zr s_i Ω_i a_i`.
///
/// # Panics
/// If `speed_rad_s` has a length other than `rotors.len()` (a caller bug).
pub fn rotors_angular_momentum_B(rotors: &[Rotor], speed_rad_s: &[f64]) -> Vector3<f64> {
    assert_eq!(speed_rad_s.len(), rotors.len(), "one speed per rotor");
    rotors
        .iter()
        .zip(speed_rad_s)
        .map(|(rotor, &speed)| rotor.angular_momentum_B(speed))
        .sum()
}

/// Total wrench of the rotors on the body, about the CoM, in B.
///
/// `speed_rad_s` are the rotor speeds Ω_i (≥ 0), `speed_rate_rad_s2` their rates Ω̇_i (zero
/// for motors without lag), `angular_velocity_B` the body angular velocity ω_B in rad/s.
/// Sums thrust, thrust moments, drag torques, the gyroscopic torque `-ω_B × h` and the
/// spin-up reaction `-Σ I_zr s_i Ω̇_i a_i`. Allocates nothing.
///
/// # Panics
/// If a slice has a length other than `rotors.len()` (a caller bug).
pub fn rotors_body_wrench(
    rotors: &[Rotor],
    speed_rad_s: &[f64],
    speed_rate_rad_s2: &[f64],
    angular_velocity_B: &Vector3<f64>,
) -> BodyWrench {
    let terms = rotors
        .iter()
        .map(|r| (r.wrench_per_speed_sq(), r.momentum_per_speed()));
    sum_wrench(
        terms,
        rotors.len(),
        speed_rad_s,
        speed_rate_rad_s2,
        angular_velocity_B,
    )
}

/// The sum of [`rotors_body_wrench`] over `n` rotors given by their `(wrench per Ω²,
/// momentum per Ω)`.
///
/// # Panics
/// If a slice has a length other than `n` (a caller bug).
fn sum_wrench(
    terms: impl Iterator<Item = (BodyWrench, Vector3<f64>)>,
    n: usize,
    speed_rad_s: &[f64],
    speed_rate_rad_s2: &[f64],
    angular_velocity_B: &Vector3<f64>,
) -> BodyWrench {
    assert!(
        speed_rad_s.len() == n && speed_rate_rad_s2.len() == n,
        "one speed and one speed rate per rotor"
    );
    let (mut force, mut torque, mut h) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    for ((w, g), (&speed, &rate)) in terms.zip(speed_rad_s.iter().zip(speed_rate_rad_s2)) {
        let speed_sq = speed * speed;
        for k in 0..3 {
            force[k] += w.force_B[k] * speed_sq;
            // Spinning a rotor up takes torque from the body: the reaction is -dh/dt.
            torque[k] += w.torque_B[k] * speed_sq - g[k] * rate;
            h[k] += g[k] * speed;
        }
    }
    let h = Vector3::from(h);
    BodyWrench {
        torque_B: Vector3::from(torque) - angular_velocity_B.cross(&h),
        force_B: Vector3::from(force),
    }
}

/// The rotors' per-speed coefficients, computed once for a vehicle: the closed-loop step
/// evaluates the rotor wrench at every Runge–Kutta stage, and [`Rotor::wrench_per_speed_sq`]
/// (a cross product and the spin sign) and `I_zr s_i a_i` do not change between calls.
/// The same sum as [`rotors_body_wrench`].
#[derive(Debug, Clone, PartialEq)]
pub struct RotorWrenchTerms {
    /// Force and torque per Ω² of each rotor.
    per_speed_sq: Vec<BodyWrench>,
    /// Angular momentum per unit speed, `I_zr s_i a_i`, of each rotor.
    momentum_per_speed: Vec<Vector3<f64>>,
}

impl RotorWrenchTerms {
    /// The coefficients of `rotors`.
    pub fn new(rotors: &[Rotor]) -> Self {
        Self {
            per_speed_sq: rotors.iter().map(Rotor::wrench_per_speed_sq).collect(),
            momentum_per_speed: rotors.iter().map(Rotor::momentum_per_speed).collect(),
        }
    }

    /// [`rotors_body_wrench`] from the cached coefficients.
    ///
    /// # Panics
    /// If a slice has a length other than the rotor count (a caller bug).
    pub fn wrench(
        &self,
        speed_rad_s: &[f64],
        speed_rate_rad_s2: &[f64],
        angular_velocity_B: &Vector3<f64>,
    ) -> BodyWrench {
        let terms = self
            .per_speed_sq
            .iter()
            .copied()
            .zip(self.momentum_per_speed.iter().copied());
        let n = self.per_speed_sq.len();
        sum_wrench(terms, n, speed_rad_s, speed_rate_rad_s2, angular_velocity_B)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rotor_at(position_m: Vector3<f64>, spin: Spin) -> Rotor {
        Rotor {
            position_m,
            axis_B: Vector3::z(),
            spin,
            thrust_coefficient: 7.2e-5,
            drag_torque_coefficient: 1.8e-6,
            time_constant_s: 0.03,
            speed_min_rad_s: 0.0,
            speed_max_rad_s: 650.0,
            inertia_kg_m2: 1.6e-4,
        }
    }

    #[test]
    fn thrust_at_position_gives_force_and_moment() {
        let rotor = rotor_at(Vector3::new(0.5, 0.0, 0.08), Spin::Ccw);
        let wrench = rotors_body_wrench(&[rotor], &[400.0], &[0.0], &Vector3::zeros());
        let thrust_N = 7.2e-5 * 400.0 * 400.0;
        assert!((wrench.force_B - Vector3::new(0.0, 0.0, thrust_N)).norm() < 1e-12);
        // A rotor ahead of the CoM pushing up pitches the nose up: torque about -y.
        assert!((wrench.torque_B.y + 0.5 * thrust_N).abs() < 1e-12);
        assert!(wrench.torque_B.x.abs() < 1e-12);
    }

    #[test]
    fn ccw_rotor_drag_yaws_body_clockwise() {
        // Reaction to a counter-clockwise rotor: body torque along -z (negative yaw).
        let ccw = rotor_at(Vector3::zeros(), Spin::Ccw);
        let wrench = rotors_body_wrench(
            std::slice::from_ref(&ccw),
            &[500.0],
            &[0.0],
            &Vector3::zeros(),
        );
        assert!((wrench.torque_B.z + 1.8e-6 * 500.0 * 500.0).abs() < 1e-12);
        let cw = Rotor {
            spin: Spin::Cw,
            ..ccw
        };
        let wrench = rotors_body_wrench(&[cw], &[500.0], &[0.0], &Vector3::zeros());
        assert!((wrench.torque_B.z - 1.8e-6 * 500.0 * 500.0).abs() < 1e-12);
    }

    #[test]
    fn gyroscopic_torque_is_minus_omega_cross_h() {
        // One ccw rotor: h along +z. Body rolling about +x: -ω × h = -(x × z) p h = +y p h.
        let rotor = rotor_at(Vector3::zeros(), Spin::Ccw);
        let speed = 300.0;
        let roll_rate = 0.7;
        let without = rotors_body_wrench(
            std::slice::from_ref(&rotor),
            &[speed],
            &[0.0],
            &Vector3::zeros(),
        );
        let with = rotors_body_wrench(
            &[rotor],
            &[speed],
            &[0.0],
            &Vector3::new(roll_rate, 0.0, 0.0),
        );
        let gyro = with.torque_B - without.torque_B;
        let h = 1.6e-4 * speed;
        assert!((gyro - Vector3::new(0.0, roll_rate * h, 0.0)).norm() < 1e-12);
        // The paper's eq. (1), pitch row: I_y θ̈ = ... + I_zr φ̇ Ω, with Ω = Σ s_i Ω_i.
        assert!(gyro.y > 0.0);
    }

    #[test]
    fn spin_up_reaction_opposes_rotor_acceleration() {
        let rotor = rotor_at(Vector3::zeros(), Spin::Ccw);
        let wrench = rotors_body_wrench(&[rotor], &[0.0], &[1000.0], &Vector3::zeros());
        assert!((wrench.torque_B - Vector3::new(0.0, 0.0, -1.6e-4 * 1000.0)).norm() < 1e-12);
    }

    #[test]
    fn motor_lag_moves_towards_clamped_command() {
        let rotor = rotor_at(Vector3::zeros(), Spin::Cw);
        assert!((rotor.speed_rate_rad_s2(300.0, 330.0) - 1000.0).abs() < 1e-9);
        // A command above the limit is clamped to 650 rad/s first.
        assert!((rotor.speed_rate_rad_s2(600.0, 9000.0) - 50.0 / 0.03).abs() < 1e-9);
        assert_eq!(rotor.clamp_speed_rad_s(-5.0), 0.0);
        assert_eq!(rotor.clamp_speed_rad_s(f64::NAN), 0.0);
        let instantaneous = Rotor {
            time_constant_s: 0.0,
            ..rotor
        };
        assert!(!instantaneous.has_motor_lag());
        assert_eq!(instantaneous.speed_rate_rad_s2(300.0, 330.0), 0.0);
    }

    #[test]
    fn validate_names_the_field() {
        let rotor = rotor_at(Vector3::zeros(), Spin::Ccw);
        let bad = Rotor {
            inertia_kg_m2: f64::NAN,
            ..rotor.clone()
        };
        let message = bad.validate("rotors[5]").unwrap_err().to_string();
        assert!(
            message.contains("rotors[5].inertia_kg_m2 = NaN"),
            "{message}"
        );
        let bad = Rotor {
            axis_B: Vector3::new(0.0, 0.0, 2.0),
            ..rotor
        };
        let message = bad.validate("rotors[1]").unwrap_err().to_string();
        assert!(message.contains("rotors[1].axis"), "{message}");
        // A speed past any rotor's (its square's square overflowed to NaN in the
        // allocation's rank check) is refused by its field.
        let fast = Rotor {
            speed_max_rad_s: 1e200,
            ..rotor_at(Vector3::zeros(), Spin::Ccw)
        };
        let message = fast.validate("rotor_defaults").unwrap_err().to_string();
        assert!(
            message.contains("rotor_defaults.speed_max_rad_s = 1e200")
                && message.contains("at most 1e6 rad/s"),
            "{message}"
        );
    }

    #[test]
    fn cached_terms_equal_the_direct_sum() {
        let rotors = [
            rotor_at(Vector3::new(0.5, 0.1, 0.08), Spin::Ccw),
            rotor_at(Vector3::new(-0.3, 0.4, 0.02), Spin::Cw),
            Rotor {
                axis_B: Vector3::new(0.1, -0.2, 1.0).normalize(),
                ..rotor_at(Vector3::new(0.0, -0.45, 0.1), Spin::Cw)
            },
        ];
        let (speeds, rates) = ([410.0, 380.5, 12.0], [35.0, -120.0, 900.0]);
        let w_B = Vector3::new(0.3, -0.7, 1.1);
        let direct = rotors_body_wrench(&rotors, &speeds, &rates, &w_B);
        let cached = RotorWrenchTerms::new(&rotors).wrench(&speeds, &rates, &w_B);
        assert!((direct.force_B - cached.force_B).amax() < 1e-12);
        assert!((direct.torque_B - cached.torque_B).amax() < 1e-12);
    }
}
