//! The paper's flight controller: independent PID loops on altitude, roll, pitch and yaw
//! producing `U = [U1 thrust along body +z (N), U2 roll, U3 pitch, U4 yaw torque (N·m)]`,
//! plus an optional position outer loop that turns x/y errors into roll/pitch set-points.
//!
//! - Altitude: `U1 = m (g + a)`, with `a` the altitude PID's output (an acceleration,
//!   m/s²); its gains are per unit mass, so `m × (14.4, 9.0, 6.4)` of DESIGN.md §5 are the
//!   defaults (14.4 s⁻², 9.0 s⁻³, 6.4 s⁻¹). Optionally divided by `cos φ cos θ` (tilt
//!   compensation, off by default as in the paper).
//! - Roll, pitch, yaw: torques from PIDs on the Euler angles, D on the measured rates.
//!   Plain right-handed torques (the paper's eq. 1 writes `−U3` for pitch; we do not).
//! - Position (off by default): world-frame PIDs on x and y whose outputs are tilt
//!   commands (rad, ≈ desired acceleration / g), rotated into the heading frame. With
//!   body x forward, y left, z up, positive pitch tilts thrust toward +x and positive
//!   roll toward −y, so `θ_ref = a_x`, `φ_ref = −a_y` in the heading frame.
//!
//! Call [`FlightController::update`] once per sample period and hold `U` in between.
#![allow(non_snake_case)]

use nalgebra::{Vector2, Vector3, Vector4};
use serde::{Deserialize, Serialize};

use super::error::{check_positive, ControlError};
use super::pid::{Pid, PidConfig};

/// Smallest `cos φ cos θ` the tilt compensation divides by (tilts beyond 60° get no more
/// thrust boost, so a tumbling vehicle does not get full thrust).
const MIN_TILT_COSINE: f64 = 0.5;

/// Gains and options of the flight controller. Defaults are DESIGN.md §5.
///
/// All loops run at one rate: their sample periods must be equal (an unset one is
/// [`DEFAULT_SAMPLE_PERIOD_S`](super::DEFAULT_SAMPLE_PERIOD_S)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlightControllerConfig {
    /// Gravity used for the weight feed-forward, m/s². Default 9.81.
    pub gravity_m_s2: f64,
    /// Altitude PID, per unit mass: output is a vertical acceleration (m/s²). Default
    /// (14.4 s⁻², 9.0 s⁻³, 6.4 s⁻¹), poles −1, −2.7 ± 1.3j; output ±5 m/s².
    #[serde(deserialize_with = "altitude_over_default")]
    pub altitude: PidConfig,
    /// Roll PID, N·m per rad. Default (120 N·m/rad, 513 N·m/(rad·s), 12 N·m·s/rad);
    /// output ±30 N·m (the S1000 reaches about ±40 N·m at hover thrust). Poles: −16.6,
    /// −6.7 ± 5.7j on the bare UAV (I_x = 0.40 kg·m²); DESIGN.md's −14.0, −6.9 ± 6.1j
    /// hold for I ≈ 0.432 kg·m², i.e. with the 1-DOF arm hanging below (≈ 0.436).
    #[serde(deserialize_with = "roll_over_default")]
    pub roll: PidConfig,
    /// Pitch PID, N·m per rad. Default as roll (poles −19.4, −6.5 ± 5.4j with
    /// I_y = 0.37 kg·m²).
    #[serde(deserialize_with = "pitch_over_default")]
    pub pitch: PidConfig,
    /// Yaw PID, N·m per rad. Default I_z × (18.25 s⁻², 18.75 s⁻³, 7.0 s⁻¹) with
    /// I_z = 0.65 kg·m², i.e. (11.86, 12.19, 4.55): poles −3, −2 ± 1.5j (ζ = 0.8), slow
    /// because yaw authority is small (the drag torques give the S1000 about ±2.2 N·m at
    /// hover thrust); output ±2 N·m.
    #[serde(deserialize_with = "yaw_over_default")]
    pub yaw: PidConfig,
    /// Divide U1 by `cos φ cos θ` (floored at 0.5) so the vertical thrust holds when
    /// tilted. Default false (the paper does not).
    pub tilt_compensation: bool,
    /// Close the x/y position loop. Default false (the paper's controller does not, which
    /// is why its UAV drifts 0.06 m in the 1-DOF swing).
    pub position_loop: bool,
    /// x position PID in W: rad of tilt per m. Default (0.065 rad/m, 0.01 rad/(m·s),
    /// 0.15 rad·s/m): with ẍ = g θ and a fast attitude loop, the PD part alone would give
    /// ωn ≈ 0.8 rad/s, ζ ≈ 0.9; the integral, which holds the position against a steady
    /// push, makes the poles −0.87 and −0.30 ± 0.15j rad/s with a zero at −0.15, so a
    /// set-point step overshoots 24 % and settles (2 %) in 18 s, as simulated. A gentle
    /// hold, not a fast mover. Output ±0.2 rad.
    #[serde(deserialize_with = "position_x_over_default")]
    pub position_x: PidConfig,
    /// y position PID in W, as `position_x`.
    #[serde(deserialize_with = "position_y_over_default")]
    pub position_y: PidConfig,
}

/// The fields a loop's table gives, laid over that loop's defaults: a file that retunes
/// `kp` keeps the loop's `ki`, `kd` and output limits, as `--set controller.roll.kp=…`
/// does (a table used to replace the loop whole, so limits left out became unbounded).
/// `output_min = -inf` / `output_max = inf` lift a limit.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PidFields {
    kp: Option<f64>,
    ki: Option<f64>,
    kd: Option<f64>,
    derivative_filter_time_constant_s: Option<f64>,
    output_min: Option<f64>,
    output_max: Option<f64>,
    integral_limit: Option<f64>,
    sample_period_s: Option<f64>,
}

impl PidFields {
    fn over(self, mut base: PidConfig) -> PidConfig {
        let replace = |x: &mut f64, given: Option<f64>| *x = given.unwrap_or(*x);
        replace(&mut base.kp, self.kp);
        replace(&mut base.ki, self.ki);
        replace(&mut base.kd, self.kd);
        replace(
            &mut base.derivative_filter_time_constant_s,
            self.derivative_filter_time_constant_s,
        );
        base.output_min = self.output_min.or(base.output_min);
        base.output_max = self.output_max.or(base.output_max);
        base.integral_limit = self.integral_limit.or(base.integral_limit);
        base.sample_period_s = self.sample_period_s.or(base.sample_period_s);
        base
    }
}

/// `fn NAME(d) -> PidConfig`: the loop `FIELD`'s table over its default ([`PidFields`]).
macro_rules! loop_over_default {
    ($name:ident, $field:ident) => {
        fn $name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PidConfig, D::Error> {
            let default = FlightControllerConfig::default().$field;
            PidFields::deserialize(d).map(|fields| fields.over(default))
        }
    };
}
loop_over_default!(altitude_over_default, altitude);
loop_over_default!(roll_over_default, roll);
loop_over_default!(pitch_over_default, pitch);
loop_over_default!(yaw_over_default, yaw);
loop_over_default!(position_x_over_default, position_x);
loop_over_default!(position_y_over_default, position_y);

impl Default for FlightControllerConfig {
    fn default() -> Self {
        let (i_z_kg_m2, position) = (0.65, PidConfig::with_gains(0.065, 0.01, 0.15, Some(0.2)));
        FlightControllerConfig {
            gravity_m_s2: 9.81,
            altitude: PidConfig::with_gains(14.4, 9.0, 6.4, Some(5.0)),
            roll: PidConfig::with_gains(120.0, 513.0, 12.0, Some(30.0)),
            pitch: PidConfig::with_gains(120.0, 513.0, 12.0, Some(30.0)),
            yaw: PidConfig::with_gains(
                i_z_kg_m2 * 18.25,
                i_z_kg_m2 * 18.75,
                i_z_kg_m2 * 7.0,
                Some(2.0),
            ),
            tilt_compensation: false,
            position_loop: false,
            position_x: position.clone(),
            position_y: position,
        }
    }
}

impl FlightControllerConfig {
    /// Checks every loop (errors name e.g. `roll.kp`) and that they share one period.
    pub fn validate(&self) -> Result<(), ControlError> {
        check_positive(|| "gravity_m_s2".into(), self.gravity_m_s2)?;
        let loops = self.loops();
        for (name, config) in loops {
            config.validate(name)?;
        }
        let reference = self.altitude.period_s();
        for (name, config) in &loops[1..] {
            if config.period_s() != reference {
                return Err(ControlError::SamplePeriodMismatch {
                    field: format!("{name}.sample_period_s"),
                    value: config.period_s(),
                    reference_field: "altitude.sample_period_s".into(),
                    reference,
                });
            }
        }
        Ok(())
    }

    /// Sample period of the controller (all loops), s.
    pub fn sample_period_s(&self) -> f64 {
        self.altitude.period_s()
    }

    fn loops(&self) -> [(&'static str, &PidConfig); 6] {
        [
            ("altitude", &self.altitude),
            ("roll", &self.roll),
            ("pitch", &self.pitch),
            ("yaw", &self.yaw),
            ("position_x", &self.position_x),
            ("position_y", &self.position_y),
        ]
    }
}

/// What the controller is asked to hold.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlightSetpoint {
    /// Desired position of the body origin in W, m. z always; x and y only with the
    /// position loop on.
    pub position_m: Vector3<f64>,
    /// Desired roll φ, rad; with the position loop on, added to its output (a trim).
    pub roll_rad: f64,
    /// Desired pitch θ, rad; with the position loop on, added to its output (a trim).
    pub pitch_rad: f64,
    /// Desired yaw ψ, rad (any value; the error is wrapped to (−π, π]).
    pub yaw_rad: f64,
}

/// What the controller measures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlightState {
    /// Position of the body origin in W, m.
    pub position_m: Vector3<f64>,
    /// Velocity of the body origin in W, m/s; `None` to differentiate the position.
    pub velocity_m_s: Option<Vector3<f64>>,
    /// ZYX Euler angles (roll φ, pitch θ, yaw ψ) of B in W, rad.
    pub euler_rad: Vector3<f64>,
    /// Euler angle rates (φ̇, θ̇, ψ̇), rad/s (near hover ≈ body rates); `None` to
    /// differentiate the angles.
    pub euler_rate_rad_s: Option<Vector3<f64>>,
}

/// Altitude + attitude PID controller of the paper, with an optional position loop.
#[derive(Debug, Clone)]
pub struct FlightController {
    config: FlightControllerConfig,
    total_mass_kg: f64,
    altitude: Pid,
    roll: Pid,
    pitch: Pid,
    yaw: Pid,
    position_x: Pid,
    position_y: Pid,
    /// Yaw measurement made continuous across ±π, rad; `None` before the first sample.
    yaw_unwrapped_rad: Option<f64>,
    /// Roll and pitch set-points of the last sample, rad.
    attitude_setpoint_rad: Vector2<f64>,
    /// Output of the last sample.
    output: Vector4<f64>,
}

impl FlightController {
    /// A controller at rest for a vehicle (UAV + arm + payload) of `total_mass_kg`.
    pub fn new(config: FlightControllerConfig, total_mass_kg: f64) -> Result<Self, ControlError> {
        config.validate()?;
        check_positive(|| "total_mass_kg".into(), total_mass_kg)?;
        let pid = |c: &PidConfig| Pid::new(c.clone());
        Ok(FlightController {
            altitude: pid(&config.altitude)?,
            roll: pid(&config.roll)?,
            pitch: pid(&config.pitch)?,
            yaw: pid(&config.yaw)?,
            position_x: pid(&config.position_x)?,
            position_y: pid(&config.position_y)?,
            config,
            total_mass_kg,
            yaw_unwrapped_rad: None,
            attitude_setpoint_rad: Vector2::zeros(),
            output: Vector4::zeros(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &FlightControllerConfig {
        &self.config
    }

    /// Sample period, s: call [`Self::update`] this often.
    pub fn sample_period_s(&self) -> f64 {
        self.config.sample_period_s()
    }

    /// Mass the weight feed-forward and altitude gains use, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.total_mass_kg
    }

    /// Changes the mass (e.g. a payload grasped); the altitude gains scale with it.
    pub fn set_total_mass_kg(&mut self, total_mass_kg: f64) -> Result<(), ControlError> {
        check_positive(|| "total_mass_kg".into(), total_mass_kg)?;
        self.total_mass_kg = total_mass_kg;
        Ok(())
    }

    /// The output limit the altitude loop's last acceleration command was clamped to
    /// ([`Pid::saturated`]): the thrust asked for, `m (g + a)`, could go no further.
    pub fn altitude_saturated(&self) -> Option<super::pid::Saturation> {
        self.altitude.saturated()
    }

    /// Roll and pitch set-points of the last sample (from the set-point, plus the
    /// position loop when on), rad.
    pub fn attitude_setpoint_rad(&self) -> Vector2<f64> {
        self.attitude_setpoint_rad
    }

    /// `U` of the last sample, `[N, N·m, N·m, N·m]`.
    pub fn output(&self) -> Vector4<f64> {
        self.output
    }

    /// Back to rest (integrators, derivative filters, yaw unwrapping).
    pub fn reset(&mut self) {
        for pid in self.pids_mut() {
            pid.reset();
        }
        self.yaw_unwrapped_rad = None;
        self.attitude_setpoint_rad = Vector2::zeros();
        self.output = Vector4::zeros();
    }

    /// Presets the integrators so that, at zero error and rate, the output is `trim`
    /// (`U1` in N: the altitude integrator takes `U1/m − g`). Values beyond a loop's
    /// limits are clamped; the trim actually set is returned.
    pub fn preset_trim(&mut self, trim: &Vector4<f64>) -> Vector4<f64> {
        let (m, g) = (self.total_mass_kg, self.config.gravity_m_s2);
        let acceleration = self.altitude.preset_integral(trim[0] / m - g);
        Vector4::new(
            m * (g + acceleration),
            self.roll.preset_integral(trim[1]),
            self.pitch.preset_integral(trim[2]),
            self.yaw.preset_integral(trim[3]),
        )
    }

    /// One controller sample: `U = [U1 (N), U2, U3, U4 (N·m)]`.
    pub fn update(&mut self, setpoint: &FlightSetpoint, state: &FlightState) -> Vector4<f64> {
        let attitude_setpoint = self.attitude_setpoint(setpoint, state);
        self.attitude_setpoint_rad = attitude_setpoint;
        let euler = state.euler_rad;
        let rates = state.euler_rate_rad_s;
        let rate = |i: usize| rates.map(|r| r[i]);
        let roll = sample(&mut self.roll, attitude_setpoint.x, euler.x, rate(0));
        let pitch = sample(&mut self.pitch, attitude_setpoint.y, euler.y, rate(1));
        let (yaw_setpoint, yaw_measured) = self.continuous_yaw(setpoint.yaw_rad, euler.z);
        let yaw = sample(&mut self.yaw, yaw_setpoint, yaw_measured, rate(2));
        let thrust = self.thrust_N(setpoint, state);
        self.output = Vector4::new(thrust, roll, pitch, yaw);
        self.output
    }

    /// `U1 = m (g + a_z)`, optionally tilt-compensated, never negative.
    fn thrust_N(&mut self, setpoint: &FlightSetpoint, state: &FlightState) -> f64 {
        let z_rate = state.velocity_m_s.map(|v| v.z);
        let acceleration = sample(
            &mut self.altitude,
            setpoint.position_m.z,
            state.position_m.z,
            z_rate,
        );
        let mut thrust = self.total_mass_kg * (self.config.gravity_m_s2 + acceleration);
        if self.config.tilt_compensation {
            let tilt_cosine = state.euler_rad.x.cos() * state.euler_rad.y.cos();
            thrust /= tilt_cosine.max(MIN_TILT_COSINE);
        }
        thrust.max(0.0)
    }

    /// Roll and pitch set-points: the requested ones, plus the position loop's tilt.
    fn attitude_setpoint(
        &mut self,
        setpoint: &FlightSetpoint,
        state: &FlightState,
    ) -> Vector2<f64> {
        let trim = Vector2::new(setpoint.roll_rad, setpoint.pitch_rad);
        if !self.config.position_loop {
            return trim;
        }
        let velocity = state.velocity_m_s;
        let (p_ref, p) = (setpoint.position_m, state.position_m);
        // Tilt commands (≈ acceleration / g) along world x and y.
        let tilt_x = sample(&mut self.position_x, p_ref.x, p.x, velocity.map(|v| v.x));
        let tilt_y = sample(&mut self.position_y, p_ref.y, p.y, velocity.map(|v| v.y));
        // Into the heading frame H (W rotated by yaw ψ): a_H = R_z(−ψ) a_W.
        let (sin_yaw, cos_yaw) = state.euler_rad.z.sin_cos();
        let forward = cos_yaw * tilt_x + sin_yaw * tilt_y;
        let left = -sin_yaw * tilt_x + cos_yaw * tilt_y;
        // Positive pitch tilts thrust forward (+x), positive roll tilts it to the right
        // (−y): to accelerate left, roll negative.
        let roll = clamp_to(&self.config.position_y, -left);
        let pitch = clamp_to(&self.config.position_x, forward);
        trim + Vector2::new(roll, pitch)
    }

    /// Yaw set-point and measurement on a continuous branch: the measurement is
    /// unwrapped across ±π (so its finite difference has no 2π jumps) and the set-point
    /// placed within π of it (so the error is the short way round).
    fn continuous_yaw(&mut self, setpoint_rad: f64, measured_rad: f64) -> (f64, f64) {
        let unwrapped = match self.yaw_unwrapped_rad {
            Some(previous) => previous + wrap_angle(measured_rad - previous),
            None => measured_rad,
        };
        self.yaw_unwrapped_rad = Some(unwrapped);
        (unwrapped + wrap_angle(setpoint_rad - unwrapped), unwrapped)
    }

    fn pids_mut(&mut self) -> [&mut Pid; 6] {
        [
            &mut self.altitude,
            &mut self.roll,
            &mut self.pitch,
            &mut self.yaw,
            &mut self.position_x,
            &mut self.position_y,
        ]
    }
}

/// One PID sample, with the measured rate when there is one.
fn sample(pid: &mut Pid, setpoint: f64, measurement: f64, rate: Option<f64>) -> f64 {
    match rate {
        Some(rate) => pid.update_with_rate(setpoint, measurement, rate),
        None => pid.update(setpoint, measurement),
    }
}

/// `value` clamped to a loop's output limits.
fn clamp_to(config: &PidConfig, value: f64) -> f64 {
    let min = config.output_min.unwrap_or(f64::NEG_INFINITY);
    let max = config.output_max.unwrap_or(f64::INFINITY);
    value.clamp(min, max)
}

/// Angle wrapped to (−π, π], rad.
fn wrap_angle(angle_rad: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let wrapped = (angle_rad + PI).rem_euclid(TAU) - PI;
    if wrapped == -PI {
        PI
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    const MASS_KG: f64 = 9.0;

    fn controller(config: FlightControllerConfig) -> FlightController {
        FlightController::new(config, MASS_KG).unwrap()
    }

    fn hover_state() -> FlightState {
        FlightState {
            velocity_m_s: Some(Vector3::zeros()),
            euler_rate_rad_s: Some(Vector3::zeros()),
            ..Default::default()
        }
    }

    /// Closed-loop poles of `J s² = PID` for gains (kp, ki, kd) on inertia J, as
    /// `(re, |im|)` in order.
    fn poles(config: &PidConfig, inertia: f64) -> Vec<(f64, f64)> {
        let poles = config.closed_loop_poles_on(inertia).unwrap();
        let mut roots: Vec<(f64, f64)> = poles.iter().map(|z| (z.re, z.im.abs())).collect();
        roots.sort_by(|p, q| p.partial_cmp(q).unwrap());
        roots
    }

    fn assert_poles(actual: Vec<(f64, f64)>, expected: &[(f64, f64)], tolerance: f64) {
        for ((re, im), (want_re, want_im)) in actual.iter().zip(expected) {
            assert!(
                (re - want_re).abs() < tolerance && (im - want_im).abs() < tolerance,
                "poles {actual:?}, expected {expected:?}"
            );
        }
    }

    #[test]
    fn default_gains_place_the_documented_poles() {
        let config = FlightControllerConfig::default();
        assert_poles(
            poles(&config.altitude, 1.0),
            &[(-2.7, 1.31), (-2.7, 1.31), (-1.0, 0.0)],
            0.02,
        );
        assert_poles(
            poles(&config.roll, 0.40),
            &[(-16.56, 0.0), (-6.72, 5.68), (-6.72, 5.68)],
            0.01,
        );
        // DESIGN.md's roll poles: the inertia including the 1-DOF arm below the UAV.
        assert_poles(
            poles(&config.roll, 0.432),
            &[(-14.0, 0.0), (-6.9, 6.1), (-6.9, 6.1)],
            0.1,
        );
        assert_poles(
            poles(&config.pitch, 0.37),
            &[(-19.40, 0.0), (-6.52, 5.39), (-6.52, 5.39)],
            0.01,
        );
        assert_poles(
            poles(&config.yaw, 0.65),
            &[(-3.0, 0.0), (-2.0, 1.5), (-2.0, 1.5)],
            1e-6,
        );
    }

    #[test]
    fn hover_outputs_the_weight_and_no_torque() {
        let mut c = controller(FlightControllerConfig::default());
        let u = c.update(&FlightSetpoint::default(), &hover_state());
        assert!((u - Vector4::new(MASS_KG * 9.81, 0.0, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn torque_signs_are_right_handed() {
        let mut c = controller(FlightControllerConfig::default());
        // Rolled and pitched positive, yawed positive: every torque pushes back.
        let state = FlightState {
            euler_rad: Vector3::new(0.05, 0.05, 0.05),
            ..hover_state()
        };
        let u = c.update(&FlightSetpoint::default(), &state);
        assert!(u[1] < 0.0 && u[2] < 0.0 && u[3] < 0.0, "{u:?}");
        // Below the set-point: more thrust than the weight.
        let mut c = controller(FlightControllerConfig::default());
        let setpoint = FlightSetpoint {
            position_m: Vector3::new(0.0, 0.0, 1.0),
            ..Default::default()
        };
        assert!(c.update(&setpoint, &hover_state())[0] > MASS_KG * 9.81);
    }

    #[test]
    fn derivative_uses_measured_rates() {
        let mut c = controller(FlightControllerConfig::default());
        let state = FlightState {
            euler_rate_rad_s: Some(Vector3::new(1.0, 0.0, 0.0)),
            ..hover_state()
        };
        let u = c.update(&FlightSetpoint::default(), &state);
        assert!(
            (u[1] + 12.0).abs() < 1e-12,
            "−kd · φ̇ = −12 N·m, got {}",
            u[1]
        );
    }

    #[test]
    fn yaw_error_takes_the_short_way_round() {
        let mut c = controller(FlightControllerConfig::default());
        let setpoint = FlightSetpoint {
            yaw_rad: 3.1,
            ..Default::default()
        };
        let state = FlightState {
            euler_rad: Vector3::new(0.0, 0.0, -3.1),
            ..hover_state()
        };
        // −3.1 to 3.1 is −0.083 rad the short way: negative torque.
        assert!(c.update(&setpoint, &state)[3] < 0.0);
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn tilt_compensation_divides_by_cosines() {
        let config = FlightControllerConfig {
            tilt_compensation: true,
            ..Default::default()
        };
        let mut c = controller(config);
        let state = FlightState {
            euler_rad: Vector3::new(0.2, 0.1, 0.0),
            ..hover_state()
        };
        let setpoint = FlightSetpoint {
            roll_rad: 0.2,
            pitch_rad: 0.1,
            ..Default::default()
        };
        let u = c.update(&setpoint, &state);
        assert!((u[0] - MASS_KG * 9.81 / (0.2f64.cos() * 0.1f64.cos())).abs() < 1e-9);
    }

    #[test]
    fn position_loop_tilts_toward_the_target() {
        let config = FlightControllerConfig {
            position_loop: true,
            ..Default::default()
        };
        // Target to the left (+y): roll negative tilts thrust toward +y.
        let mut c = controller(config.clone());
        let setpoint = FlightSetpoint {
            position_m: Vector3::new(0.0, 1.0, 0.0),
            ..Default::default()
        };
        c.update(&setpoint, &hover_state());
        let attitude = c.attitude_setpoint_rad();
        assert!(attitude.x < 0.0 && attitude.y.abs() < 1e-15, "{attitude:?}");
        // Target ahead (+x): pitch positive tilts thrust forward.
        let mut c = controller(config.clone());
        let setpoint = FlightSetpoint {
            position_m: Vector3::new(1.0, 0.0, 0.0),
            ..Default::default()
        };
        c.update(&setpoint, &hover_state());
        assert!(c.attitude_setpoint_rad().y > 0.0);
        // Yawed 90° (nose along world +y), a target along world +y is straight ahead.
        let mut c = controller(config.clone());
        let setpoint = FlightSetpoint {
            position_m: Vector3::new(0.0, 1.0, 0.0),
            yaw_rad: std::f64::consts::FRAC_PI_2,
            ..Default::default()
        };
        let state = FlightState {
            euler_rad: Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            ..hover_state()
        };
        c.update(&setpoint, &state);
        let attitude = c.attitude_setpoint_rad();
        assert!(attitude.y > 0.0 && attitude.x.abs() < 1e-12, "{attitude:?}");
        // Limits: a far target tilts by at most 0.2 rad.
        let mut c = controller(config);
        let setpoint = FlightSetpoint {
            position_m: Vector3::new(0.0, -100.0, 0.0),
            ..Default::default()
        };
        c.update(&setpoint, &hover_state());
        assert_eq!(c.attitude_setpoint_rad().x, 0.2);
    }

    /// Simulates the paper's small-angle lateral model in the y–z plane under the
    /// controller (sampled at its rate, output held; semi-implicit Euler at 1 ms).
    fn simulate_lateral(
        position_loop: bool,
        side_force_N: f64,
        duration_s: f64,
    ) -> (f64, f64, f64) {
        let config = FlightControllerConfig {
            position_loop,
            ..Default::default()
        };
        let mut c = controller(config);
        let (dt, inertia_x) = (0.001, 0.40);
        let steps_per_sample = (c.sample_period_s() / dt).round() as u64;
        let (mut y, mut y_rate, mut z, mut z_rate, mut roll, mut roll_rate) =
            (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let mut u = Vector4::zeros();
        let setpoint = FlightSetpoint {
            position_m: Vector3::new(0.0, 0.5, 1.0),
            ..Default::default()
        };
        for step in 0..(duration_s / dt) as u64 {
            if step % steps_per_sample == 0 {
                let state = FlightState {
                    position_m: Vector3::new(0.0, y, z),
                    velocity_m_s: Some(Vector3::new(0.0, y_rate, z_rate)),
                    euler_rad: Vector3::new(roll, 0.0, 0.0),
                    euler_rate_rad_s: Some(Vector3::new(roll_rate, 0.0, 0.0)),
                };
                u = c.update(&setpoint, &state);
            }
            // Paper eq. (1): m ÿ = −φ U1, m z̈ = U1 − m g, I_x φ̈ = U2.
            y_rate += dt * (-roll * u[0] + side_force_N) / MASS_KG;
            z_rate += dt * (u[0] / MASS_KG - 9.81);
            roll_rate += dt * u[1] / inertia_x;
            y += dt * y_rate;
            z += dt * z_rate;
            roll += dt * roll_rate;
        }
        (y, z, roll)
    }

    #[test]
    fn closed_loop_reaches_altitude_and_lateral_target() {
        let (y, z, roll) = simulate_lateral(true, 0.0, 30.0);
        assert!((z - 1.0).abs() < 1e-3, "z = {z}");
        assert!((y - 0.5).abs() < 1e-2, "y = {y}");
        assert!(roll.abs() < 1e-3, "roll = {roll}");
        // Without the position loop nothing pulls y toward 0.5.
        let (y, z, _) = simulate_lateral(false, 0.0, 30.0);
        assert!(y.abs() < 1e-9 && (z - 1.0).abs() < 1e-3, "y = {y}, z = {z}");
    }

    #[test]
    fn position_integral_rejects_a_steady_side_force() {
        // A 1 N side force (e.g. an arm pushing) is rejected by the position loop's integral.
        let (y, _, roll) = simulate_lateral(true, 1.0, 60.0);
        assert!((y - 0.5).abs() < 1e-2, "y = {y}");
        // Holding against +1 N along y needs thrust tilted toward −y: positive roll.
        assert!(
            (roll - 1.0 / (MASS_KG * 9.81)).abs() < 2e-3,
            "roll = {roll}"
        );
    }

    #[test]
    fn preset_trim_starts_at_the_trim() {
        let mut c = controller(FlightControllerConfig::default());
        let trim = Vector4::new(100.0, 0.5, -0.3, 0.1);
        assert_eq!(c.preset_trim(&trim), trim);
        let u = c.update(&FlightSetpoint::default(), &hover_state());
        assert!((u - trim).norm() < 1e-12, "{u:?}");
        // Beyond the altitude loop's ±5 m/s² the trim is clamped.
        let set = c.preset_trim(&Vector4::new(1000.0, 0.0, 0.0, 0.0));
        assert!((set[0] - MASS_KG * (9.81 + 5.0)).abs() < 1e-12);
        c.reset();
        assert_eq!(c.update(&FlightSetpoint::default(), &hover_state())[1], 0.0);
    }

    #[test]
    fn invalid_configs_name_the_field() {
        let mut config = FlightControllerConfig::default();
        config.roll.kp = -120.0;
        let message = FlightController::new(config, MASS_KG)
            .unwrap_err()
            .to_string();
        assert!(message.contains("roll.kp = -120.0"), "{message}");
        let mut config = FlightControllerConfig::default();
        config.yaw.sample_period_s = Some(0.01);
        let message = FlightController::new(config, MASS_KG)
            .unwrap_err()
            .to_string();
        assert!(message.contains("yaw.sample_period_s = 0.01"), "{message}");
        let message = FlightController::new(FlightControllerConfig::default(), 0.0)
            .unwrap_err()
            .to_string();
        assert!(message.contains("total_mass_kg = 0.0"), "{message}");
    }

    #[test]
    fn config_deserializes_with_defaults() {
        let text = "position_loop = true\n[roll]\nkp = 100.0\nki = 400.0\nkd = 10.0\n";
        let config: FlightControllerConfig = toml::from_str(text).unwrap();
        assert!(config.position_loop);
        assert_eq!(
            (config.roll.kp, config.roll.ki, config.roll.kd),
            (100.0, 400.0, 10.0)
        );
        // A loop's table is laid over that loop's defaults: its output limits stay (they
        // used to become unbounded), and a table of `kp` alone keeps `ki` and `kd`.
        let default = FlightControllerConfig::default();
        assert_eq!(config.roll.output_max, Some(30.0));
        assert_eq!(config.altitude, default.altitude);
        let kp: FlightControllerConfig = toml::from_str("[yaw]\nkp = 9.0").unwrap();
        let yaw = PidConfig {
            kp: 9.0,
            ..default.yaw.clone()
        };
        assert_eq!(kp.yaw, yaw);
        let unbounded: FlightControllerConfig =
            toml::from_str("[pitch]\noutput_min = -inf\noutput_max = inf").unwrap();
        assert_eq!(unbounded.pitch.output_max, Some(f64::INFINITY));
        assert!(FlightController::new(unbounded, MASS_KG).is_ok());
        // Every field of a loop reads back from its table: a field added to `PidConfig`
        // and not to `PidFields` would be refused here.
        let full = PidConfig {
            kp: 1.5,
            ki: 2.5,
            kd: 3.5,
            derivative_filter_time_constant_s: 0.01,
            output_min: Some(-4.0),
            output_max: Some(5.0),
            integral_limit: Some(0.5),
            sample_period_s: Some(0.002),
        };
        let mut table = toml::Table::new();
        table.insert("roll".into(), toml::Value::try_from(&full).unwrap());
        let read: FlightControllerConfig = toml::from_str(&table.to_string()).unwrap();
        assert_eq!(read.roll, full);
        // Typos are rejected, in a loop's table too.
        assert!(toml::from_str::<FlightControllerConfig>("[rol]\nkp = 1.0").is_err());
        let e = toml::from_str::<FlightControllerConfig>("[roll]\nkq = 1.0").unwrap_err();
        assert!(e.to_string().contains("unknown field `kq`"), "{e}");
    }
}
