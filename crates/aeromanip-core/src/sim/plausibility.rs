//! Settings that pass every check but are far from what a real aerial manipulator has,
//! most likely written in the wrong unit (degrees for radians, millimetres for metres,
//! grams for kilograms, milliseconds for seconds): a run goes on with them, and its
//! summary warns of each, naming the field and the value. And one more that is no slip
//! but a run that is not what its settings say: a control rate too slow for the loops
//! its gains place ([`slow_control`]), and loops the motors' lag makes unstable
//! ([`unstable_loops`]).

use super::scenario::Scenario;
use super::simulation::{number, rate_of_steps};
use crate::control::PidConfig;
use crate::model::Model;
use nalgebra::Complex;

/// A mount farther than this from the UAV's centre of mass (m).
const FARTHEST_MOUNT_M: f64 = 2.0;

/// A motor lag longer than this (s): real motors' are tens of milliseconds.
const SLOWEST_MOTOR_S: f64 = 1.0;

/// The warnings of `scenario`'s settings that look like a unit slip; `model` is its
/// coupled model (the UAV's body first, then the arm's).
pub(super) fn unit_slips(scenario: &Scenario, model: &Model) -> Vec<String> {
    let mut warnings = model.limits_past_a_turn();
    warnings.extend(far_mount(scenario));
    warnings.extend(slow_motor(scenario));
    warnings.extend(heavy_arm(scenario));
    warnings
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

/// The attitude loops, each with the airframe's inertia about its axis (`model`'s first
/// body: an arm's inertia only slows them), and the altitude loop, whose gains are per
/// unit mass: what [`slow_control`] and [`unstable_loops`] place poles on.
fn airframe_loops<'s>(
    scenario: &'s Scenario,
    model: &Model,
) -> Option<[(&'static str, &'s PidConfig, f64); 4]> {
    let c = &scenario.file.controller;
    let inertia = &model.bodies.first()?.inertia.inertia_com;
    Some([
        ("roll", &c.roll, inertia[(0, 0)]),
        ("pitch", &c.pitch, inertia[(1, 1)]),
        ("yaw", &c.yaw, inertia[(2, 2)]),
        ("altitude", &c.altitude, 1.0),
    ])
}

/// A loop's fastest closed-loop pole times the control period above which the sampled
/// controller is no longer the continuous design its gains place: its zero-order hold
/// alone lags half a period, 14° of phase at that pole there.
const FASTEST_POLE_PER_PERIOD: f64 = 0.5;

/// The warning for a control period (`control_steps` steps of `step_s`) long for the
/// fastest of the attitude and altitude loops, each on the airframe's inertia about its
/// axis (`model`'s first body; the altitude loop's gains are per unit mass): the arm's
/// inertia only slows them, so the airframe's bounds their poles.
pub(super) fn slow_control(
    scenario: &Scenario,
    model: &Model,
    control_steps: u64,
    step_s: f64,
) -> Option<String> {
    let loops = airframe_loops(scenario, model)?;
    let poles = loops
        .iter()
        .filter_map(|(name, pid, j)| Some((*name, pid.fastest_pole_on(*j)?)));
    let (name, pole) = poles.max_by(|a, b| a.1.total_cmp(&b.1))?;
    let period_s = control_steps as f64 * step_s;
    let per_period = pole * period_s;
    let on = match name {
        "altitude" => "per unit mass",
        _ => "on the airframe's inertia",
    };
    (per_period > FASTEST_POLE_PER_PERIOD).then(|| {
        format!(
            "simulation.control_rate_hz = {}: the {name} loop's fastest closed-loop pole, \
             {pole:.1} rad/s (controller.{name}'s gains {on}), is {per_period:.2} per control \
             period of {} s: a controller sampled this slowly is not the continuous design \
             its gains place, and the run shows the sampling's lag ({})",
            number(scenario.file.simulation.control_rate_hz),
            number(period_s),
            fast_enough(pole, step_s)
        )
    })
}

/// The attitude and altitude loops that the rotors' motor lag and the control period's
/// hold make unstable, each a warning naming the loop, its gains and the growing pole;
/// as [`slow_control`], on the airframe's inertia (the altitude loop's gains per unit
/// mass). Its gains place stable poles on the bare double integrator (the design), but
/// the torque lags the command by the motor's first-order lag `τ` (the slowest rotor's),
/// and a zero-order hold by half a control period `T`: the loop is `(τ s + 1)(T/2 s + 1)
/// J s³ + kd s² + kp s + ki = 0`, whose Hurwitz bound (`kp < kd/τ` without `ki` and
/// hold) a stiff `kp` crosses. On the S1000's roll loop (`kd` = 12, `ki` = 513, `J` =
/// 0.40, `τ` = 0.03 s, 500 Hz) the bound is `kp` ≈ 359, where runs start to oscillate
/// (tests). The first such loop's name comes beside the warnings.
pub(super) fn unstable_loops(
    scenario: &Scenario,
    model: &Model,
    control_steps: u64,
    step_s: f64,
) -> (Vec<String>, Option<&'static str>) {
    let Some(loops) = airframe_loops(scenario, model) else {
        return (Vec::new(), None);
    };
    let rotors = scenario.vehicle.rotors().iter();
    let motor_lag_s = rotors.map(|r| r.time_constant_s).fold(0.0, f64::max);
    let hold_s = 0.5 * control_steps as f64 * step_s;
    let mut first = None;
    let warnings = (loops.iter())
        .filter_map(|&(name, pid, j)| {
            let pole = growing_pole(pid, j, [motor_lag_s, hold_s])?;
            first = first.or(Some(name));
            let on = match name {
                "altitude" => "per unit mass".to_string(),
                _ => format!("on the airframe's {j:.4} kg·m² alone"),
            };
            let gains = format!(
                "kp = {}, ki = {}, kd = {} ({on})",
                number(pid.kp),
                number(pid.ki),
                number(pid.kd)
            );
            let grows = format!(
                "a pole at {:+.3} ± {:.3}j rad/s, which grows e-fold every {:.3} s",
                pole.re,
                pole.im.abs(),
                1.0 / pole.re
            );
            // Unstable without any lag: the integral outweighs the rest (Hurwitz on
            // J s³ + kd s² + kp s + ki needs kd kp > ki J), which a lower kp worsens.
            let by_design = growing_pole(pid, j, [0.0, 0.0]).is_some();
            Some(match by_design {
                true => format!(
                    "controller.{name}: the {name} loop is unstable even without the rotors' \
                     lag: {gains} place {grows} (a PID on the double integrator needs kd·kp > \
                     ki·J; a higher kp or a lower ki steadies it)"
                ),
                false => format!(
                    "controller.{name}: the {name} loop is unstable with the rotors' {} s \
                     motor lag and the control period's hold ({} s): {gains} place {grows} (a \
                     lower kp or a higher kd steadies it)",
                    number(motor_lag_s),
                    number(2.0 * hold_s)
                ),
            })
        })
        .collect();
    (warnings, first)
}

/// The pole of the largest real part of [`PidConfig::closed_loop_poles_with_lags`] when
/// it is past zero by more than rounding; `None` for a stable loop, or numbers that give
/// no polynomial.
fn growing_pole(pid: &PidConfig, inertia: f64, lags_s: [f64; 2]) -> Option<Complex<f64>> {
    let roots = pid.closed_loop_poles_with_lags(inertia, lags_s)?;
    let scale = roots.iter().map(|z| z.norm()).fold(1.0, f64::max);
    let pole = roots.into_iter().max_by(|a, b| a.re.total_cmp(&b.re))?;
    (pole.re > 1e-9 * scale).then_some(pole)
}

/// The slowest control rate of whole steps of `step_s` that keeps `pole` × period under
/// [`FASTEST_POLE_PER_PERIOD`], as advice.
fn fast_enough(pole: f64, step_s: f64) -> String {
    let steps = (FASTEST_POLE_PER_PERIOD / (pole * step_s)).floor();
    if steps < 1.0 {
        return format!(
            "even one step a sample is too long: a shorter simulation.step_s than {} s is \
             needed",
            number(step_s)
        );
    }
    format!(
        "{} or faster keeps that product under {FASTEST_POLE_PER_PERIOD}",
        rate_of_steps(steps, step_s)
    )
}
