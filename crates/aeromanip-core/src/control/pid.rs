//! Discrete PID with derivative on the measurement, a filtered derivative, output limits
//! and anti-windup.
//!
//! At sample k (period T), with error `e = r − y`:
//!
//! ```text
//! d_k  = d_{k−1} + α (ẏ_k − d_{k−1}),   α = T / (τ_f + T)      (filtered ẏ, backward Euler)
//! u_k  = clamp(kp e_k + I_k − kd d_k, u_min, u_max)
//! I_{k+1} = clamp(I_k + ki T e_k, I_min, I_max)   unless the output saturated and e_k
//!                                                 pushes it further (conditional integration)
//! ```
//!
//! `ẏ` is the measured rate when the caller has it ([`Pid::update_with_rate`]) or the
//! backward difference of the measurement ([`Pid::update`]; zero on the first sample).
//! The derivative acts on the measurement, not the error, so set-point steps do not kick.
//! The integral is stored as its contribution to the output (output units), which makes
//! [`Pid::preset_integral`] and retuning `ki` bumpless.
//!
//! Anti-windup uses **both** measures: the integral term is clamped to
//! `[max(−integral_limit, output_min), min(integral_limit, output_max)]`, and it is not
//! advanced on a sample whose unclamped output is beyond a limit when the error would
//! drive it further beyond (conditional integration).

use serde::{Deserialize, Serialize};

use super::error::{check_non_negative, check_positive, ControlError};

/// PID gains, limits and sample period. Units: "unit" is the measured quantity's unit,
/// "out" the output's.
///
/// Read alone, the three gains are required (no default fits every loop, and a table
/// that gave only `kp` would otherwise silently zero `ki` and `kd`); the other fields
/// have defaults. A scenario's controller reads each loop's table over that loop's
/// defaults instead (`FlightControllerConfig`). [`PidConfig::default`] is a unit
/// proportional controller, for code.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidConfig {
    /// Proportional gain, out/unit. Required in files; 1 in [`PidConfig::default`].
    pub kp: f64,
    /// Integral gain, out/(unit·s). Required in files; 0 in [`PidConfig::default`].
    pub ki: f64,
    /// Derivative gain (on the measurement), out·s/unit. Required in files; 0 in
    /// [`PidConfig::default`].
    pub kd: f64,
    /// Time constant τ_f of the first-order filter on the measurement's derivative, s;
    /// 0 = unfiltered. Default 0.
    #[serde(default)]
    pub derivative_filter_time_constant_s: f64,
    /// Lower output limit, out; `None` = unbounded. Default `None`.
    #[serde(default)]
    pub output_min: Option<f64>,
    /// Upper output limit, out; `None` = unbounded. Default `None`.
    #[serde(default)]
    pub output_max: Option<f64>,
    /// Largest magnitude of the integral term, out; `None` = only the output limits
    /// bound it. Default `None`.
    #[serde(default)]
    pub integral_limit: Option<f64>,
    /// Sample period T, s. `None` (the default): [`DEFAULT_SAMPLE_PERIOD_S`], or in a
    /// simulation the period of its control rate, which sets every loop's; a period given
    /// there must equal it (an unset one is told apart from one set to the default).
    #[serde(default)]
    pub sample_period_s: Option<f64>,
}

/// The sample period of a [`PidConfig`] that sets none, s: 200 Hz (the fastest loop of
/// the paper's controller has a pole at 14 rad/s ≈ 2.2 Hz).
pub const DEFAULT_SAMPLE_PERIOD_S: f64 = 0.005;

impl Default for PidConfig {
    fn default() -> Self {
        PidConfig {
            kp: 1.0,
            ki: 0.0,
            kd: 0.0,
            derivative_filter_time_constant_s: 0.0,
            output_min: None,
            output_max: None,
            integral_limit: None,
            sample_period_s: None,
        }
    }
}

impl PidConfig {
    /// A config with gains (kp, ki, kd), symmetric output limit `±output_limit` and the
    /// other fields at their defaults.
    pub fn with_gains(kp: f64, ki: f64, kd: f64, output_limit: Option<f64>) -> Self {
        PidConfig {
            kp,
            ki,
            kd,
            output_min: output_limit.map(|limit| -limit),
            output_max: output_limit,
            ..PidConfig::default()
        }
    }

    /// The sample period T, s: `sample_period_s`, or [`DEFAULT_SAMPLE_PERIOD_S`] if unset.
    pub fn period_s(&self) -> f64 {
        self.sample_period_s.unwrap_or(DEFAULT_SAMPLE_PERIOD_S)
    }

    /// The closed-loop poles of this PID, continuous and with its derivative unfiltered,
    /// on the double integrator `J ẍ = u` (rad/s): the roots of `J s³ + kd s² + kp s +
    /// ki`, as the eigenvalues of its companion matrix. `None` for a `J` that is not
    /// positive and finite, or gains that are not finite over it.
    pub fn closed_loop_poles_on(&self, inertia: f64) -> Option<[nalgebra::Complex<f64>; 3]> {
        if !(inertia > 0.0 && inertia.is_finite()) {
            return None;
        }
        let roots = polynomial_roots(&[inertia, self.kd, self.kp, self.ki])?;
        roots.try_into().ok()
    }

    /// [`PidConfig::closed_loop_poles_on`] with the command delayed by first-order lags
    /// `lags_s` (s; 0 for none), such as a motor's and half a control period's hold: the
    /// roots of `(τ₁ s + 1)(τ₂ s + 1) J s³ + kd s² + kp s + ki`, less those at 0 exactly
    /// (no `ki`, or no gains at all: found by the companion matrix, a triple root at 0
    /// splits by rounding into poles of ±1e-7 that would read as growing).
    pub fn closed_loop_poles_with_lags(
        &self,
        inertia: f64,
        lags_s: [f64; 2],
    ) -> Option<Vec<nalgebra::Complex<f64>>> {
        // Coefficients, the highest power first: J s³, times each (τ s + 1).
        let mut p = vec![inertia, 0.0, 0.0, 0.0];
        for lag in lags_s {
            let times_s = (p.iter().map(|c| c * lag)).chain([0.0]);
            let times_1 = [0.0].into_iter().chain(p.iter().copied());
            p = times_s.zip(times_1).map(|(a, b)| a + b).collect();
        }
        let n = p.len();
        for (k, gain) in [self.kd, self.kp, self.ki].into_iter().enumerate() {
            p[n - 3 + k] += gain;
        }
        let trailing = p.iter().rev().take_while(|c| **c == 0.0).count();
        let leading = p.iter().position(|c| *c != 0.0)?;
        polynomial_roots(&p[leading..p.len() - trailing])
    }

    /// The largest magnitude of [`PidConfig::closed_loop_poles_on`] (rad/s).
    pub fn fastest_pole_on(&self, inertia: f64) -> Option<f64> {
        let poles = self.closed_loop_poles_on(inertia)?;
        poles.iter().map(|z| z.norm()).reduce(f64::max)
    }

    /// Checks every field; `name` prefixes the field in errors (e.g. `roll` gives
    /// `roll.kp`).
    pub fn validate(&self, name: &str) -> Result<(), ControlError> {
        let field = |f: &str| format!("{name}.{f}");
        check_non_negative(|| field("kp"), self.kp)?;
        check_non_negative(|| field("ki"), self.ki)?;
        check_non_negative(|| field("kd"), self.kd)?;
        check_non_negative(
            || field("derivative_filter_time_constant_s"),
            self.derivative_filter_time_constant_s,
        )?;
        check_positive(|| field("sample_period_s"), self.period_s())?;
        if let Some(limit) = self.integral_limit {
            check_non_negative(|| field("integral_limit"), limit)?;
        }
        for (value, f) in [
            (self.output_min, "output_min"),
            (self.output_max, "output_max"),
        ] {
            if let Some(v) = value.filter(|v| v.is_nan()) {
                return Err(ControlError::InvalidValue {
                    field: field(f),
                    value: v,
                    requirement: "must be a number",
                });
            }
        }
        let (min, max) = (self.lower_limit(), self.upper_limit());
        if min >= max {
            return Err(ControlError::LimitsReversed {
                field_min: field("output_min"),
                min,
                field_max: field("output_max"),
                max,
            });
        }
        Ok(())
    }

    fn lower_limit(&self) -> f64 {
        self.output_min.unwrap_or(f64::NEG_INFINITY)
    }

    fn upper_limit(&self) -> f64 {
        self.output_max.unwrap_or(f64::INFINITY)
    }

    /// Range of the integral term: the integral limit intersected with the output limits.
    fn integral_range(&self) -> (f64, f64) {
        let limit = self.integral_limit.unwrap_or(f64::INFINITY);
        (
            self.lower_limit().max(-limit),
            self.upper_limit().min(limit),
        )
    }
}

/// A discrete PID controller (see the module documentation for the law).
#[derive(Debug, Clone)]
pub struct Pid {
    config: PidConfig,
    /// Derivative filter coefficient α = T/(τ_f + T).
    filter_alpha: f64,
    /// Range of the integral term, out.
    integral_min: f64,
    integral_max: f64,
    /// Integral term I_k, out.
    integral: f64,
    /// Filtered derivative of the measurement d_k, unit/s.
    derivative: f64,
    /// Measurement at the previous sample; `None` before the first.
    previous_measurement: Option<f64>,
    /// Output of the last sample, out.
    output: f64,
    /// The output limit the last sample's output was clamped to, if any.
    saturated: Option<Saturation>,
}

/// Which output limit a PID's output was clamped to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Saturation {
    /// `output_min`.
    Lower,
    /// `output_max`.
    Upper,
}

impl Pid {
    /// A controller at rest (zero integral, no previous sample).
    pub fn new(config: PidConfig) -> Result<Self, ControlError> {
        config.validate("pid")?;
        let period = config.period_s();
        let (integral_min, integral_max) = config.integral_range();
        Ok(Pid {
            filter_alpha: period / (config.derivative_filter_time_constant_s + period),
            integral_min,
            integral_max,
            config,
            integral: 0.0,
            derivative: 0.0,
            previous_measurement: None,
            output: 0.0,
            saturated: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PidConfig {
        &self.config
    }

    /// Sample period T, s.
    pub fn sample_period_s(&self) -> f64 {
        self.config.period_s()
    }

    /// Integral term I, out.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Output of the last sample, out (0 before the first).
    pub fn output(&self) -> f64 {
        self.output
    }

    /// The limit (`output_min` or `output_max`) the last sample's output was clamped to:
    /// the loop asked for more than it may give (`None` before the first sample).
    pub fn saturated(&self) -> Option<Saturation> {
        self.saturated
    }

    /// Back to rest: zero integral and derivative, no previous sample.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.previous_measurement = None;
        self.output = 0.0;
        self.saturated = None;
    }

    /// Sets the integral term to `value` (out), clamped to its range, so that the output
    /// equals it at zero error and zero rate: a scenario can start trimmed. Returns the
    /// value actually set.
    pub fn preset_integral(&mut self, value: f64) -> f64 {
        self.integral = if value.is_nan() {
            0.0
        } else {
            value.clamp(self.integral_min, self.integral_max)
        };
        self.integral
    }

    /// One sample with the derivative from the backward difference of `measurement`.
    pub fn update(&mut self, setpoint: f64, measurement: f64) -> f64 {
        let rate = match self.previous_measurement {
            Some(previous) => (measurement - previous) / self.sample_period_s(),
            None => 0.0,
        };
        self.update_with_rate(setpoint, measurement, rate)
    }

    /// One sample with the measured rate `measurement_rate` (unit/s) for the derivative.
    pub fn update_with_rate(
        &mut self,
        setpoint: f64,
        measurement: f64,
        measurement_rate: f64,
    ) -> f64 {
        self.derivative = if self.previous_measurement.is_none() {
            measurement_rate // no filter history yet: start settled
        } else {
            self.derivative + self.filter_alpha * (measurement_rate - self.derivative)
        };
        self.previous_measurement = Some(measurement);
        let error = setpoint - measurement;
        let unclamped = self.config.kp * error + self.integral - self.config.kd * self.derivative;
        let (min, max) = (self.config.lower_limit(), self.config.upper_limit());
        self.output = unclamped.clamp(min, max);
        self.saturated = match unclamped {
            u if u < min => Some(Saturation::Lower),
            u if u > max => Some(Saturation::Upper),
            _ => None,
        };
        self.advance_integral(error, unclamped, min, max);
        self.output
    }

    /// Forward-Euler integration with conditional integration and clamping.
    fn advance_integral(&mut self, error: f64, unclamped: f64, min: f64, max: f64) {
        let increment = self.config.ki * self.sample_period_s() * error;
        let winds_up = (unclamped > max && increment > 0.0) || (unclamped < min && increment < 0.0);
        if !winds_up && increment.is_finite() {
            self.integral = (self.integral + increment).clamp(self.integral_min, self.integral_max);
        }
    }
}

/// When a controller sampled every `period_steps` simulation steps is due. Time is the
/// integer step counter (DESIGN.md §3), so sampling does not drift.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SampleClock {
    period_steps: u64,
}

impl SampleClock {
    /// A clock for a controller of period `sample_period_s` in a simulation of step
    /// `step_s`; the period must be a whole multiple of the step (to 1e-9 relative).
    pub fn new(sample_period_s: f64, step_s: f64) -> Result<Self, ControlError> {
        check_positive(|| "step_s".into(), step_s)?;
        check_positive(|| "sample_period_s".into(), sample_period_s)?;
        let ratio = sample_period_s / step_s;
        let steps = ratio.round();
        if steps < 1.0 || (ratio - steps).abs() > 1e-9 * ratio || steps > u64::MAX as f64 {
            return Err(ControlError::SamplePeriodNotMultiple {
                sample_period_s,
                step_s,
            });
        }
        Ok(SampleClock {
            period_steps: steps as u64,
        })
    }

    /// Simulation steps per controller sample.
    pub fn period_steps(&self) -> u64 {
        self.period_steps
    }

    /// Whether the controller samples at simulation step `step` (steps 0, n, 2n, …).
    pub fn is_due(&self, step: u64) -> bool {
        step.is_multiple_of(self.period_steps)
    }
}

/// The roots of the polynomial `p` (coefficients, the highest power first; `p[0] ≠ 0`),
/// as the eigenvalues of its companion matrix; `None` for a constant, or coefficients
/// that are not finite over `p[0]`.
fn polynomial_roots(p: &[f64]) -> Option<Vec<nalgebra::Complex<f64>>> {
    let degree = p.len().checked_sub(1).filter(|d| *d > 0)?;
    let monic: Vec<f64> = p[1..].iter().map(|c| c / p[0]).collect();
    if !monic.iter().all(|c| c.is_finite()) {
        return None;
    }
    let companion = nalgebra::DMatrix::from_fn(degree, degree, |i, j| match i {
        0 => -monic[j],
        _ => f64::from(u8::from(j + 1 == i)),
    });
    // Bounded: the iteration settles in a few sweeps on finite entries.
    let schur = nalgebra::linalg::Schur::try_new(companion, f64::EPSILON, 1000)?;
    Some(schur.complex_eigenvalues().iter().copied().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against Routh–Hurwitz by hand: a PD on `J s²` behind one lag `τ`, `τ J s³ + J s² +
    /// kd s + kp`, is stable exactly for `kp < kd / τ`; with no lags the poles are the
    /// cubic's; no gains leave no pole (the roots at 0 are taken out).
    #[test]
    fn lagged_poles_cross_at_the_hurwitz_bound() {
        let (inertia, kd, tau) = (0.4, 12.0, 0.03);
        let max_re = |kp: f64| {
            let pd = PidConfig::with_gains(kp, 0.0, kd, None);
            let poles = pd.closed_loop_poles_with_lags(inertia, [tau, 0.0]).unwrap();
            assert_eq!(poles.len(), 3, "ki = 0: the root at 0 is taken out");
            poles.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max)
        };
        let bound = kd / tau;
        assert!(max_re(0.99 * bound) < 0.0 && max_re(1.01 * bound) > 0.0);
        let pid = PidConfig::with_gains(120.0, 513.0, 12.0, None);
        let mut lagless = pid
            .closed_loop_poles_with_lags(inertia, [0.0, 0.0])
            .unwrap();
        let mut cubic = pid.closed_loop_poles_on(inertia).unwrap().to_vec();
        for poles in [&mut lagless, &mut cubic] {
            poles.sort_by(|a, b| (a.re, a.im).partial_cmp(&(b.re, b.im)).unwrap());
        }
        for (a, b) in lagless.iter().zip(&cubic) {
            assert!((a - b).norm() < 1e-9 * b.norm(), "{a} against {b}");
        }
        let off = PidConfig::with_gains(0.0, 0.0, 0.0, None);
        assert_eq!(
            off.closed_loop_poles_with_lags(inertia, [tau, 0.001])
                .unwrap()
                .len(),
            2
        );
    }

    /// Gains on `J = 2` whose closed loop has the poles multiplied out by hand: the fastest
    /// real (−10, −3 ± 4j: s³ + 16 s² + 85 s + 250) or complex (−1, −6 ± 8j: s³ + 13 s² +
    /// 112 s + 100), both of magnitude 10.
    #[test]
    fn the_fastest_pole_is_that_of_the_closed_loop_polynomial() {
        for (kd, kp, ki) in [(16.0, 85.0, 250.0), (13.0, 112.0, 100.0)] {
            let config = PidConfig::with_gains(2.0 * kp, 2.0 * ki, 2.0 * kd, None);
            let fastest = config.fastest_pole_on(2.0).unwrap();
            assert!((fastest - 10.0).abs() < 1e-12, "{fastest}");
        }
        let config = PidConfig::with_gains(1.0, 1.0, 1.0, None);
        assert_eq!(config.fastest_pole_on(0.0), None);
        assert_eq!(config.fastest_pole_on(f64::NAN), None);
        let nan = PidConfig::with_gains(f64::NAN, 1.0, 1.0, None);
        assert_eq!(nan.fastest_pole_on(1.0), None);
    }

    fn pid(config: PidConfig) -> Pid {
        Pid::new(config).unwrap()
    }

    #[test]
    fn proportional_step_and_integral_ramp() {
        let mut c = pid(PidConfig {
            kp: 2.0,
            ki: 10.0,
            sample_period_s: Some(0.01),
            ..Default::default()
        });
        // First sample: P only (the integral is advanced after the output).
        assert_eq!(c.update(1.0, 0.0), 2.0);
        // Each later sample adds ki·T·e = 0.1.
        assert!((c.update(1.0, 0.0) - 2.1).abs() < 1e-12);
        assert!((c.update(1.0, 0.0) - 2.2).abs() < 1e-12);
        assert!((c.integral() - 0.3).abs() < 1e-12);
    }

    #[test]
    fn derivative_acts_on_measurement_not_setpoint() {
        let mut c = pid(PidConfig {
            kp: 0.0,
            kd: 1.0,
            sample_period_s: Some(0.1),
            ..Default::default()
        });
        assert_eq!(c.update(0.0, 0.0), 0.0);
        // A set-point step gives no derivative kick.
        assert_eq!(c.update(5.0, 0.0), 0.0);
        // The measurement rising at 1 unit/s gives −kd·1.
        assert!((c.update(5.0, 0.1) + 1.0).abs() < 1e-12);
        // A measured rate is used as given.
        assert!((c.update_with_rate(5.0, 0.1, 3.0) + 3.0).abs() < 1e-12);
    }

    #[test]
    fn derivative_filter_is_first_order() {
        let (tau, period) = (0.05, 0.01);
        let config = PidConfig {
            kp: 0.0,
            kd: 1.0,
            derivative_filter_time_constant_s: tau,
            sample_period_s: Some(period),
            ..Default::default()
        };
        let mut c = pid(config);
        c.update_with_rate(0.0, 0.0, 0.0);
        // Rate steps to 1: the filtered derivative approaches it as 1 − (1 − α)^k.
        let alpha = period / (tau + period);
        for k in 1..=50 {
            let output = c.update_with_rate(0.0, 0.0, 1.0);
            let expected = 1.0 - (1.0 - alpha).powi(k);
            assert!((-output - expected).abs() < 1e-12, "sample {k}");
        }
        // After 5τ the filter is within 1 % of the step.
        assert!(-c.output() > 0.99);
    }

    #[test]
    fn output_limits_hold() {
        let mut c = pid(PidConfig::with_gains(100.0, 0.0, 0.0, Some(3.0)));
        assert_eq!(c.update(1.0, 0.0), 3.0);
        assert_eq!(c.update(-1.0, 0.0), -3.0);
    }

    #[test]
    fn anti_windup_stops_integration_while_saturated() {
        let mut c = pid(PidConfig {
            ki: 50.0,
            ..PidConfig::with_gains(10.0, 0.0, 0.0, Some(1.0))
        });
        // A long saturating error would wind a plain integrator up to 50·0.005·1·1000 = 250.
        for _ in 0..1000 {
            assert_eq!(c.update(1.0, 0.0), 1.0);
        }
        assert!(c.integral() <= 1.0, "integral {}", c.integral());
        // Once the error reverses, the output leaves the limit at once.
        let output = c.update(0.0, 0.05);
        assert!(output < 1.0, "output {output}");
    }

    #[test]
    fn integral_limit_clamps_the_integral() {
        let config = PidConfig {
            kp: 0.0,
            ki: 100.0,
            integral_limit: Some(0.5),
            ..Default::default()
        };
        let mut c = pid(config);
        for _ in 0..100 {
            c.update(1.0, 0.0);
        }
        assert_eq!(c.integral(), 0.5);
        assert_eq!(c.update(1.0, 0.0), 0.5);
    }

    #[test]
    fn preset_integral_starts_trimmed_and_reset_clears() {
        let mut c = pid(PidConfig {
            ki: 1.0,
            ..PidConfig::with_gains(5.0, 0.0, 2.0, Some(10.0))
        });
        assert_eq!(c.preset_integral(4.0), 4.0);
        assert_eq!(c.update(0.0, 0.0), 4.0);
        assert_eq!(c.preset_integral(50.0), 10.0, "clamped to the output range");
        c.reset();
        assert_eq!((c.integral(), c.output()), (0.0, 0.0));
        assert_eq!(c.update(0.0, 0.0), 0.0);
    }

    #[test]
    fn invalid_configs_name_the_field() {
        let cases = [
            (
                PidConfig {
                    kp: -1.0,
                    ..Default::default()
                },
                "pid.kp = -1.0",
            ),
            (
                PidConfig {
                    ki: f64::NAN,
                    ..Default::default()
                },
                "pid.ki = NaN",
            ),
            (
                PidConfig {
                    kd: f64::INFINITY,
                    ..Default::default()
                },
                "pid.kd = inf",
            ),
            (
                PidConfig {
                    sample_period_s: Some(0.0),
                    ..Default::default()
                },
                "pid.sample_period_s = 0.0",
            ),
            (
                PidConfig {
                    derivative_filter_time_constant_s: -0.1,
                    ..Default::default()
                },
                "pid.derivative_filter_time_constant_s = -0.1",
            ),
            (
                PidConfig {
                    integral_limit: Some(-1.0),
                    ..Default::default()
                },
                "pid.integral_limit = -1.0",
            ),
            (
                PidConfig {
                    output_min: Some(2.0),
                    output_max: Some(1.0),
                    ..Default::default()
                },
                "pid.output_min = 2.0 must be below pid.output_max = 1.0",
            ),
            (
                PidConfig {
                    output_min: Some(1.0),
                    output_max: Some(1.0),
                    ..Default::default()
                },
                "pid.output_min = 1.0 must be below pid.output_max = 1.0",
            ),
            (
                PidConfig {
                    output_max: Some(f64::NAN),
                    ..Default::default()
                },
                "pid.output_max = NaN",
            ),
        ];
        for (config, expected) in cases {
            let message = Pid::new(config).unwrap_err().to_string();
            assert!(message.contains(expected), "{message} lacks {expected}");
        }
    }

    #[test]
    fn config_deserializes_with_defaults_and_rejects_typos() {
        let config: PidConfig =
            toml::from_str("kp = 3.0\nki = 0.0\nkd = 1.0\noutput_max = 2.0").unwrap();
        assert_eq!((config.kp, config.kd), (3.0, 1.0));
        assert_eq!(config.output_max, Some(2.0));
        assert_eq!(config.sample_period_s, None);
        assert_eq!(config.period_s(), DEFAULT_SAMPLE_PERIOD_S);
        let message = toml::from_str::<PidConfig>("kp = 3.0\nkd = 1.0")
            .unwrap_err()
            .to_string();
        assert!(message.contains("ki"), "{message}");
        assert!(toml::from_str::<PidConfig>("kp = 3.0\nki = 0.0\nkd = 0.0\nkpp = 3.0").is_err());
    }

    #[test]
    fn sample_clock_counts_steps() {
        let clock = SampleClock::new(0.005, 0.001).unwrap();
        assert_eq!(clock.period_steps(), 5);
        assert!(clock.is_due(0) && clock.is_due(5) && !clock.is_due(7));
        let message = SampleClock::new(0.0055, 0.001).unwrap_err().to_string();
        assert!(message.contains("0.0055"), "{message}");
        assert!(SampleClock::new(0.0005, 0.001).is_err());
    }
}
