//! Closed-loop checks of the simulation against references: hover trim, the linear
//! closed-loop design, the paper's numbers, the decoupled models against the coupled
//! one, compensation, rotor failure, determinism, and bad input.

use super::*;
use crate::vehicle::Vehicle;
use nalgebra::Vector3;
use toml::Value;

fn scenario(name: &str, overrides: &[(&str, Value)]) -> Scenario {
    let o: Vec<(String, Value)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    Scenario::builtin(name).unwrap().with_overrides(&o).unwrap()
}

/// Why the scenario file at `path` does not load.
fn load_error(path: &std::path::Path) -> String {
    Scenario::load(path.to_str().unwrap())
        .unwrap_err()
        .to_string()
}

fn s(v: &str) -> Value {
    Value::String(v.into())
}

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| Value::Float(x)).collect())
}

fn run(sc: &Scenario) -> (RunSummary, SimLog) {
    let mut sim = Simulation::new(sc).unwrap();
    let summary = sim.run_to_end().unwrap();
    (summary, sim.log().clone())
}

#[test]
fn hover_trim_is_the_analytic_rotor_speed_and_holds_position_for_60_s() {
    let sc = scenario("hover", &[]);
    let vehicle = Vehicle::from_toml_str(
        crate::assets::embedded("vehicles/s1000.toml").unwrap(),
        "s1000",
    )
    .unwrap();
    let k_f = vehicle.rotors()[0].thrust_coefficient;
    let expected = (9.0 * 9.81 / (8.0 * k_f)).sqrt();
    let mut sim = Simulation::new(&sc).unwrap();
    for &w in &sim.state().x {
        assert!(
            (w - expected).abs() < 1e-9,
            "rotor speed {w} vs √(m g / 8 k_f) = {expected}"
        );
    }
    sim.run_to_end().unwrap();
    let p0 = Vector3::new(0.0, 0.0, 10.0);
    let drift = sim
        .log()
        .position_m
        .iter()
        .map(|p| (Vector3::from(*p) - p0).norm())
        .fold(0.0, f64::max);
    assert!(drift < 1e-9, "hover drifted {drift:e} m over 60 s");
    assert_eq!(sim.log().len(), 6001);
}

/// Step response of the linear closed loop: `J ẍ = u`, PID with D on the measurement,
/// first-order motor lag `τ` on u, sampled-and-held control. Integrated finely.
fn linear_step(
    kp: f64,
    ki: f64,
    kd: f64,
    inertia: f64,
    lag_s: f64,
    step: f64,
    duration_s: f64,
) -> Vec<(f64, f64)> {
    let h = 1e-4;
    let (mut x, mut xd, mut integral, mut u) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut out = Vec::new();
    for k in 0..(duration_s / h) as usize {
        integral += ki * (step - x) * h;
        let cmd = kp * (step - x) + integral - kd * xd;
        u += if lag_s > 0.0 {
            (cmd - u) / lag_s * h
        } else {
            cmd - u
        };
        let xdd = u / inertia;
        xd += xdd * h;
        x += xd * h;
        out.push((k as f64 * h, x));
    }
    out
}

/// Overshoot (fraction of the step) and 2 % settling time of a response.
fn overshoot_and_settling(response: &[(f64, f64)], step: f64) -> (f64, f64) {
    let peak = response.iter().map(|r| r.1).fold(f64::MIN, f64::max);
    let settle = response
        .iter()
        .rev()
        .find(|r| (r.1 - step).abs() > 0.02 * step.abs())
        .map_or(0.0, |r| r.0);
    ((peak - step) / step, settle)
}

fn simulated_step(
    sc: &Scenario,
    duration_s: f64,
    set: impl Fn(&mut Simulation),
    read: impl Fn(&SimLog, usize) -> f64,
) -> Vec<(f64, f64)> {
    let mut sim = Simulation::new(sc).unwrap();
    let x0 = read(sim.log(), 0);
    set(&mut sim);
    sim.step_n((duration_s / 1e-3) as u64).unwrap();
    let log = sim.log();
    (0..log.len())
        .map(|k| (log.time_s[k], read(log, k) - x0))
        .collect()
}

#[test]
fn altitude_step_matches_the_linear_design() {
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(20.0))]);
    let step = 0.1;
    let sim = simulated_step(
        &sc,
        15.0,
        |s| {
            s.set_position_setpoint(Vector3::new(0.0, 0.0, 10.0 + step))
                .unwrap()
        },
        |l, k| l.position_m[k][2],
    );
    // Per unit mass: gains (14.4, 9.0, 6.4), poles −1, −2.7 ± 1.3j; rotors lag 0.03 s.
    let linear = linear_step(14.4, 9.0, 6.4, 1.0, 0.03, step, 15.0);
    let (os_sim, ts_sim) = overshoot_and_settling(&sim, step);
    let (os_lin, ts_lin) = overshoot_and_settling(&linear, step);
    assert!(
        (os_sim - os_lin).abs() <= 0.1 * os_lin.abs().max(0.01),
        "overshoot {os_sim} vs linear {os_lin}"
    );
    assert!(
        (ts_sim - ts_lin).abs() <= 0.1 * ts_lin,
        "settling {ts_sim} s vs linear {ts_lin} s"
    );
}

#[test]
fn roll_step_matches_the_linear_design() {
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(5.0))]);
    let step = 2f64.to_radians();
    let sim = simulated_step(
        &sc,
        3.0,
        |s| s.set_attitude_setpoint(step, 0.0, 0.0).unwrap(),
        |l, k| l.attitude_rad[k][0],
    );
    let linear = linear_step(120.0, 513.0, 12.0, 0.40, 0.03, step, 3.0);
    let (os_sim, ts_sim) = overshoot_and_settling(&sim, step);
    let (os_lin, ts_lin) = overshoot_and_settling(&linear, step);
    assert!(
        (os_sim - os_lin).abs() <= 0.1 * os_lin.abs().max(0.01),
        "overshoot {os_sim} vs linear {os_lin}"
    );
    assert!(
        (ts_sim - ts_lin).abs() <= 0.1 * ts_lin,
        "settling {ts_sim} s vs linear {ts_lin} s"
    );
}

/// The position loop (off by default; on with `compensation = "position_hold"`) against
/// its linear design: `ẍ = g θ` with the attitude loop taken as the rotors' lag. The PI
/// zero at −ki/kp = −0.15 rad/s, slower than the dominant poles (−0.30 ± 0.15j), gives a
/// set-point step 24 % overshoot and an 18 s settling: the design, not a fault.
#[test]
fn position_step_matches_the_linear_design() {
    let sc = scenario(
        "hover",
        &[
            ("simulation.duration_s", Value::Float(40.0)),
            ("controller.position_loop", Value::Boolean(true)),
        ],
    );
    let step = 0.5;
    let sim = simulated_step(
        &sc,
        30.0,
        |s| {
            s.set_position_setpoint(Vector3::new(step, 0.0, 10.0))
                .unwrap()
        },
        |l, k| l.position_m[k][0],
    );
    let g = sc.file.controller.gravity_m_s2;
    let linear = linear_step(0.065, 0.01, 0.15, 1.0 / g, 0.03, step, 30.0);
    let (os_sim, ts_sim) = overshoot_and_settling(&sim, step);
    let (os_lin, ts_lin) = overshoot_and_settling(&linear, step);
    assert!((os_lin - 0.24).abs() < 0.01, "linear overshoot {os_lin}");
    assert!(
        (os_sim - os_lin).abs() <= 0.1 * os_lin,
        "overshoot {os_sim} vs linear {os_lin}"
    );
    assert!(
        (ts_sim - ts_lin).abs() <= 0.1 * ts_lin,
        "settling {ts_sim} s vs linear {ts_lin} s"
    );
}

/// Moving arm mass over the mass of the UAV body (with the arm's fixed parts).
fn arm_to_uav_mass_ratio(sc: &Scenario) -> f64 {
    let m = assembly::coupled_model(sc, 0.0).unwrap();
    let uav = m.bodies[0].inertia.mass;
    (m.total_mass() - uav) / uav
}

/// How much larger the decoupled model's final lateral drift is than the coupled one's.
fn overestimate(c: &Comparison) -> f64 {
    c.run(ModelKind::Decoupled).summary.final_lateral_m
        / c.run(ModelKind::Coupled).summary.final_lateral_m
        - 1.0
}

#[test]
fn paper_numbers_are_reproduced_and_the_decoupled_error_explained() {
    // Paper §IV: ≈ 0.06 m, decoupled within ≈ 10 %; §V: ≈ 0.11 m.
    for (name, paper_m) in [("swing-1dof", 0.06), ("pick-place", 0.11)] {
        let sc = scenario(name, &[]);
        let c = compare(&sc).unwrap();
        let coupled = c.run(ModelKind::Coupled).summary.final_lateral_m.abs();
        assert!(
            (coupled - paper_m).abs() < 0.15 * paper_m,
            "{name}: coupled {coupled} m vs paper {paper_m} m"
        );
        // The drift comes from the tilted thrust. In stage B it accelerates the UAV's mass
        // alone, while in reality (and in stage A's sliding base, which never tilts) it
        // accelerates UAV and arm: the decoupled drift is too large by the mass ratio.
        let decoupled = overestimate(&c);
        let ratio = arm_to_uav_mass_ratio(&sc);
        assert!(
            (decoupled - ratio).abs() < 0.002,
            "{name}: decoupled error {decoupled} vs mass ratio {ratio}"
        );
        // The corrected model is the coupled base equation rewritten: only round-off and
        // RK4 stage differences remain.
        let corrected = c.error(ModelKind::Corrected);
        assert!(
            corrected.max_lateral_error_m < 1e-6,
            "{name}: corrected {corrected:?}"
        );
    }
}

/// The corrected model is the coupled one under every compensation: the feed-forward
/// reads the same wrench from both (the arm's on the airframe, weight included: its mount
/// reaction), and so do the logs.
#[test]
fn corrected_matches_coupled_under_every_compensation() {
    // The last case in a wind on an airframe with drag: both models apply it at the
    // airframe frame's origin.
    let windy = [
        (
            "vehicle_overrides",
            toml_value("{ drag = { linear_n_s_m = [0.3, 0.3, 0.5], quadratic_n_s2_m2 = [0.05, 0.05, 0.1] } }"),
        ),
        ("wind.velocity_m_s", floats(&[1.0, 3.0, 0.0])),
    ];
    let cases = [
        ("none", &[][..]),
        ("feed_forward", &[][..]),
        ("feed_forward_and_position_hold", &[][..]),
        ("none", &windy[..]),
    ];
    for (compensation, extra) in cases {
        let mut overrides = vec![
            ("simulation.duration_s", Value::Float(12.0)),
            ("simulation.compensation", s(compensation)),
        ];
        overrides.extend(extra.iter().cloned());
        let sc = scenario("pick-place", &overrides);
        let c = compare(&sc).unwrap();
        let corrected = c.error(ModelKind::Corrected);
        assert!(
            corrected.max_horizontal_error_m < 1e-9 && corrected.max_attitude_error_deg < 1e-7,
            "{compensation}: {corrected:?}"
        );
        let (coupled, corrected) = (
            &c.run(ModelKind::Coupled).log,
            &c.run(ModelKind::Corrected).log,
        );
        let off = |a: &[[f64; 3]], b: &[[f64; 3]]| {
            a.iter()
                .zip(b)
                .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
                .fold(0.0, f64::max)
        };
        let force = off(&coupled.reaction_force_n, &corrected.reaction_force_n);
        let torque = off(&coupled.reaction_torque_n_m, &corrected.reaction_torque_n_m);
        assert!(
            force < 1e-8 && torque < 1e-8,
            "{compensation}: {force} N, {torque} N·m"
        );
    }
}

#[test]
fn decoupled_error_grows_with_the_arm_to_uav_mass_ratio() {
    // Scale the airframe's mass and inertia: the arm's share of the system grows as the
    // UAV gets lighter, and the decoupled model's error follows the mass ratio.
    for scale in [2.0, 0.5] {
        let mut sc = scenario(
            "pick-place",
            &[("simulation.duration_s", Value::Float(15.0))],
        );
        let inertial = &mut sc.body_urdf.robot.links[0].inertial;
        inertial.mass.value *= scale;
        for i in [
            &mut inertial.inertia.ixx,
            &mut inertial.inertia.iyy,
            &mut inertial.inertia.izz,
        ] {
            *i *= scale;
        }
        let c = compare(&sc).unwrap();
        let error = overestimate(&c);
        let ratio = arm_to_uav_mass_ratio(&sc);
        assert!(
            (error - ratio).abs() < 0.02 * ratio,
            "UAV mass ×{scale}: error {error} vs mass ratio {ratio}"
        );
    }
}

#[test]
fn paper_uav_model_agrees_for_small_motions_and_differs_for_large_ones() {
    let roll_response = |uav_model: &str, roll_deg: f64| {
        let sc = scenario(
            "hover",
            &[
                ("simulation.model", s("decoupled")),
                ("simulation.uav_model", s(uav_model)),
                ("simulation.duration_s", Value::Float(3.0)),
            ],
        );
        let mut sim = Simulation::new(&sc).unwrap();
        sim.set_attitude_setpoint(roll_deg.to_radians(), 0.0, 0.0)
            .unwrap();
        sim.run_to_end().unwrap();
        let log = sim.log().clone();
        (
            log.position_m.last().unwrap()[1],
            log.position_m.last().unwrap()[2] - 10.0,
        )
    };
    let (y_small_paper, _) = roll_response("paper", 0.5);
    let (y_small_full, _) = roll_response("nonlinear", 0.5);
    assert!(
        (y_small_paper - y_small_full).abs() < 0.01 * y_small_full.abs(),
        "small roll: {y_small_paper} vs {y_small_full}"
    );
    let (y_big_paper, z_big_paper) = roll_response("paper", 30.0);
    let (y_big_full, z_big_full) = roll_response("nonlinear", 30.0);
    // Large angles: sin φ ≠ φ and the vertical thrust drops by cos φ in the full model.
    assert!(
        (y_big_paper - y_big_full).abs() > 0.03 * y_big_full.abs(),
        "large roll: {y_big_paper} vs {y_big_full}"
    );
    assert!(
        z_big_full < z_big_paper - 0.005,
        "altitude loss {z_big_full} vs {z_big_paper}"
    );
}

#[test]
fn feed_forward_and_position_hold_remove_95_percent_of_the_drift() {
    let (none, _) = run(&scenario("pick-place", &[]));
    let (both, _) = run(&scenario(
        "pick-place",
        &[(
            "simulation.compensation",
            s("feed_forward_and_position_hold"),
        )],
    ));
    let reduction = 1.0 - both.final_lateral_m.abs() / none.final_lateral_m.abs();
    assert!(
        reduction >= 0.95,
        "lateral error {} → {} m ({:.1} % less)",
        none.final_lateral_m,
        both.final_lateral_m,
        100.0 * reduction
    );
}

#[test]
fn qp_allocator_rides_out_a_rotor_failure() {
    let (summary, log) = run(&scenario("rotor-failure", &[]));
    assert!(
        summary.peak_roll_deg < 5.0 && summary.peak_pitch_deg < 5.0,
        "{summary:?}"
    );
    assert!(summary.peak_altitude_error_m < 0.2, "{summary:?}");
    let k = log.time_s.iter().position(|&t| t > 3.0).unwrap();
    assert!(
        log.rotor_speed_rad_s[k * 8] < 1e-6,
        "rotor 0 should have stopped"
    );
    // Told of the failure, the pseudo-inverse redistributes too: the same flight, and no
    // saturation reported for the stopped rotor sitting on its closed bounds.
    let pinv = scenario("rotor-failure", &[("allocator", s("pseudo_inverse"))]);
    let (pinv_summary, _) = run(&pinv);
    assert_eq!(pinv_summary.saturation_s, 0.0, "{pinv_summary:?}");
    assert_eq!(summary.saturation_s, 0.0, "{summary:?}");
    assert!((pinv_summary.final_lateral_m - summary.final_lateral_m).abs() < 1e-9);
}

/// The summary's events fall on the step where `events` applies them, in time order, and
/// each says whether the run got there: an event is applied when the run reaches its
/// time, before that time is logged; the rotor's speed shows the failure in the step
/// after.
#[test]
fn the_summary_lists_each_event_at_its_step_and_whether_the_run_reached_it() {
    let f = Value::Float;
    let at_s = ("rotor_failure.at_s", f(1.0004));
    let sc = scenario("rotor-failure", &[at_s, ("simulation.duration_s", f(3.0))]);
    let mut sim = Simulation::new(&sc).unwrap();
    let event = |sim: &Simulation| {
        let events = sim.summary().events;
        assert_eq!(events.len(), 1, "{events:?}");
        let e = events[0].clone();
        assert_eq!(
            (e.field.as_str(), e.what.as_str()),
            ("rotor_failure.at_s", "rotor 0 fails")
        );
        // 1.0004 s is nearest to step 1000.
        assert_eq!(e.time_s, 1.0);
        e.happened
    };
    assert!(!event(&sim));
    sim.step_n(999).unwrap();
    let hover_speed = sim.state().x[0];
    assert!(!event(&sim), "t = 0.999 s");
    sim.step().unwrap();
    assert!(
        event(&sim),
        "the failure is applied when t = 1 s is reached"
    );
    assert!((sim.state().x[0] - hover_speed).abs() < 1e-9 * hover_speed);
    sim.step().unwrap();
    assert!(
        sim.state().x[0] < 0.995 * hover_speed,
        "rotor 0 spins down in step 1000"
    );

    // Three events, one after the end of the run; listed by time, not by table.
    let events = run(&scenario(
        "pick-place",
        &[
            ("payload.mass_kg", f(0.5)),
            ("payload.release_at_s", f(9.0)),
            ("rotor_failure.rotor", Value::Integer(3)),
            ("rotor_failure.at_s", f(1.5)),
            ("simulation.duration_s", f(7.0)),
        ],
    ))
    .0
    .events;
    let seen: Vec<_> = events
        .iter()
        .map(|e| (e.field.as_str(), e.what.as_str(), e.time_s, e.happened))
        .collect();
    assert_eq!(
        seen,
        [
            ("rotor_failure.at_s", "rotor 3 fails", 1.5, true),
            ("payload.attach_at_s", "payload (0.5 kg) grasped", 5.5, true),
            ("payload.release_at_s", "payload released", 9.0, false),
        ]
    );
    // A payload of no mass is no payload (as in the shipped pick-place): no event.
    assert!(run(&scenario(
        "pick-place",
        &[("simulation.duration_s", f(0.01))]
    ))
    .0
    .events
    .is_empty());
}

/// A plan made before the run says what its summary then says: the choices, the length,
/// the events (none reached yet), the log's sample count (a period that divides the run
/// and one that does not), and the warnings known before it, which the summary repeats.
#[test]
fn the_plan_before_a_run_agrees_with_its_summary_and_log() {
    let f = Value::Float;
    for (log_rate, duration) in [(100.0, 7.0), (40.0, 7.005)] {
        let sc = scenario(
            "pick-place",
            &[
                ("payload.mass_kg", f(0.5)),
                ("payload.release_at_s", f(9.0)),
                ("rotor_failure.rotor", Value::Integer(3)),
                ("rotor_failure.at_s", f(1.5)),
                ("simulation.duration_s", f(duration)),
                ("simulation.log_rate_hz", f(log_rate)),
                ("allocator", s("qp")),
            ],
        );
        let sim = Simulation::new(&sc).unwrap();
        let plan = sim.plan();
        let (summary, log) = run(&sc);
        let choices = |p: &RunPlan| {
            let names = [&p.model, &p.uav_model, &p.allocator, &p.arm_drive];
            (names.map(|n| n.clone()), p.compensation.clone())
        };
        let summary_choices = (
            [
                summary.model.clone(),
                summary.uav_model.clone(),
                summary.allocator.clone(),
                summary.arm_drive.clone(),
            ],
            summary.compensation.clone(),
        );
        assert_eq!(choices(&plan), summary_choices);
        assert_eq!(plan.allocator, "qp");
        assert_eq!(
            (plan.duration_s, plan.step_s, plan.steps),
            (summary.duration_s, summary.step_s, summary.steps)
        );
        assert_eq!((plan.control_rate_hz, plan.log_rate_hz), (500.0, log_rate));
        assert_eq!(
            plan.log_samples,
            log.time_s.len() as u64,
            "log at {log_rate} Hz"
        );
        let unreached = |events: &[RunEvent]| {
            let mut events = events.to_vec();
            events.iter_mut().for_each(|e| e.happened = false);
            events
        };
        assert!(plan.events.iter().all(|e| !e.happened));
        assert_eq!(plan.events, unreached(&summary.events));
        assert_eq!(plan.events.len(), 3);
        for warning in &plan.warnings {
            assert!(summary.warnings.contains(warning), "{warning}");
        }
    }
    // A schedule's warning and a setting's: a failure after the end, a slow controller.
    let sc = scenario(
        "rotor-failure",
        &[
            ("rotor_failure.at_s", f(5.0)),
            ("simulation.duration_s", f(3.0)),
            ("simulation.control_rate_hz", f(25.0)),
            ("simulation.log_rate_hz", f(25.0)),
        ],
    );
    let plan = Simulation::new(&sc).unwrap().plan();
    let starts = |text: &str| plan.warnings.iter().any(|w| w.starts_with(text));
    assert!(
        starts("rotor_failure.at_s = 5 s is not before the run's end (3 s"),
        "{:?}",
        plan.warnings
    );
    assert!(
        starts("simulation.control_rate_hz = 25: the pitch loop"),
        "{:?}",
        plan.warnings
    );
    assert_eq!(plan.log_samples, 76);
}

/// A loop stiff enough for the motors' lag (and the control period's hold) to destabilise
/// is warned of before the run, with its growing pole, and the end-of-run warning blames
/// it rather than advising the position loop. The bound is the runs' own: on the S1000's
/// roll loop (kd 12, ki 513, 0.03 s lag, 500 Hz) it is kp ≈ 359, and a run at 340
/// settles while one at 400 oscillates ever wider.
#[test]
fn a_loop_the_motor_lag_destabilises_is_warned_of_and_blamed() {
    let f = Value::Float;
    let roll_kp = |kp: f64| {
        let duration = ("simulation.duration_s", f(15.0));
        scenario("pick-place", &[("controller.roll.kp", f(kp)), duration])
    };
    let blamed = |warnings: &[String]| {
        let own = |w: &&String| w.starts_with("controller.") && w.contains("loop is unstable");
        let unstable = warnings.iter().filter(own);
        unstable.cloned().collect::<Vec<_>>()
    };
    for name in crate::assets::scenario_names() {
        let plan = Simulation::new(&Scenario::builtin(name).unwrap())
            .unwrap()
            .plan();
        assert_eq!(blamed(&plan.warnings), Vec::<String>::new(), "{name}");
    }
    let (calm, _) = run(&roll_kp(340.0));
    assert!(calm.peak_roll_deg < 0.1, "{}", calm.peak_roll_deg);
    assert_eq!(blamed(&calm.warnings), Vec::<String>::new());
    let (shaking, _) = run(&roll_kp(400.0));
    assert!(shaking.peak_roll_deg > 5.0, "{}", shaking.peak_roll_deg);
    let warned = blamed(&shaking.warnings);
    assert_eq!(warned.len(), 1, "{warned:?}");
    assert!(
        warned[0].starts_with(
            "controller.roll: the roll loop is unstable with the rotors' 0.03 s motor lag and \
             the control period's hold (0.002 s): kp = 400, ki = 513, kd = 12 (on the \
             airframe's 0.4036 kg·m² alone) place a pole at +0.84"
        ),
        "{}",
        warned[0]
    );
    let end = shaking
        .warnings
        .iter()
        .find(|w| w.starts_with("the UAV was still moving"));
    let end = end.expect("an unsettled end");
    assert!(
        end.contains("the roll loop is unstable (the warning on controller.roll)"),
        "{end}"
    );
    assert!(!end.contains("position_hold"), "{end}");
    // Without the lag and at a fast control rate, the same gains are the stable design.
    let no_lag = scenario(
        "pick-place",
        &[
            ("controller.roll.kp", f(400.0)),
            ("simulation.step_s", f(1e-4)),
            ("simulation.control_rate_hz", f(10_000.0)),
            (
                "vehicle_overrides",
                toml_value("{rotor_defaults = {time_constant_s = 0}}"),
            ),
        ],
    );
    let plan = Simulation::new(&no_lag).unwrap().plan();
    assert_eq!(blamed(&plan.warnings), Vec::<String>::new());
    // A loop switched off (no gains: a triple root at 0) is no unstable one, at any rate.
    let off = ["kp", "ki", "kd"].map(|k| (format!("controller.yaw.{k}"), f(0.0)));
    for rate in [50.0, 500.0] {
        let mut settings: Vec<(&str, Value)> =
            off.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
        settings.push(("simulation.control_rate_hz", f(rate)));
        let plan = Simulation::new(&scenario("hover", &settings))
            .unwrap()
            .plan();
        assert_eq!(blamed(&plan.warnings), Vec::<String>::new(), "{rate} Hz");
    }
    // Too little kp for its ki is unstable without any lag: the remedy is the other way.
    let weak = Simulation::new(&roll_kp(10.0)).unwrap().plan();
    let by_design =
        |w: &&String| w.contains("the roll loop is unstable even without the rotors' lag");
    let warned: Vec<&String> = weak.warnings.iter().filter(by_design).collect();
    assert_eq!(warned.len(), 1, "{:?}", weak.warnings);
    assert!(
        warned[0].ends_with("a higher kp or a lower ki steadies it)"),
        "{}",
        warned[0]
    );
}

/// What no error stops but a user should know is said: a prescribed arm asking a joint
/// for more than its effort limit (a heavy payload), a servo arm lagging at its limits,
/// a trajectory longer than the run.
#[test]
fn the_summary_warns_of_effort_overruns_and_a_trajectory_cut_short() {
    let f = Value::Float;
    let plain = run(&scenario("pick-place", &[])).0;
    assert!(plain.warnings.is_empty(), "{:?}", plain.warnings);
    assert!(
        0.0 < plain.peak_effort_use && plain.peak_effort_use < 1.0,
        "{}",
        plain.peak_effort_use
    );
    let (heavy, log) = run(&scenario("pick-place", &[("payload.mass_kg", f(3.0))]));
    assert!(heavy.peak_effort_use > 1.0, "{}", heavy.peak_effort_use);
    // The peak is the logged torques' against the URDF's effort limits (arm_3dof.urdf:
    // 6, 4 and 2 N·m), read from the log apart from the summary's bookkeeping.
    let limits = [6.0, 4.0, 2.0];
    let from_log = (log.joint_torque_n_m.chunks(3))
        .flat_map(|tau| tau.iter().zip(&limits).map(|(t, l)| t.abs() / l))
        .fold(0.0, f64::max);
    assert_eq!(heavy.peak_effort_use, from_log);
    assert_eq!(heavy.warnings.len(), 2, "{:?}", heavy.warnings);
    let w = &heavy.warnings[0];
    assert!(
        w.starts_with("joint 'joint") && w.contains("of its effort limit"),
        "{w}"
    );
    // The hover controller does not hold the payload's position: the UAV drifts on, so
    // its final values are not settled, and the last warning says so, at the speed of
    // `final_velocity_m_s` (the log's last velocity).
    let [vx, vy, vz] = heavy.final_velocity_m_s;
    assert_eq!(heavy.final_velocity_m_s, *log.velocity_m_s.last().unwrap());
    let speed = (vx * vx + vy * vy + vz * vz).sqrt();
    assert!(speed >= UNSETTLED_SPEED_M_S, "{speed}");
    let moving = format!("the UAV was still moving at {speed:.4} m/s at the end (horizontal");
    assert!(
        heavy.warnings[1].starts_with(&moving),
        "{:?}",
        heavy.warnings
    );
    // Without the position loop, the remedy is the loop, not a longer run.
    assert!(
        heavy.warnings[1]
            .ends_with("(simulation.compensation = \"position_hold\" holds the position)"),
        "{:?}",
        heavy.warnings
    );
    let [px, py, pz] = plain.final_velocity_m_s;
    assert!((px * px + py * py + pz * pz).sqrt() < 1e-4, "{plain:?}");
    // The servo holds the limits instead: it lags, in its own fields and a warning of
    // its own (joint 3, the wrist, first).
    let servo = [
        ("payload.mass_kg", f(3.0)),
        ("simulation.arm_drive", s("servo")),
    ];
    let held = run(&scenario("pick-place", &servo)).0;
    assert!(
        held.peak_effort_use <= 1.0 + 1e-12 && held.servo_saturation_s > 0.0,
        "{held:?}"
    );
    // (And the payload's drift, as above.)
    assert_eq!(held.warnings.len(), 2, "{:?}", held.warnings);
    assert!(held.warnings[1].starts_with("the UAV was still moving at "));
    let lag = format!(
        "lagged its trajectory by up to {:.3}°",
        held.peak_servo_error_deg
    );
    assert!(
        held.warnings[0].starts_with("the arm's servo was at a joint's effort limit for ")
            && held.warnings[0].contains("first joint 'joint3' (2 N·m)")
            && held.warnings[0].contains(&lag),
        "{:?}",
        held.warnings
    );
    let short = run(&scenario(
        "pick-place",
        &[("simulation.duration_s", f(5.0))],
    ))
    .0;
    assert_eq!(
        short.warnings,
        [
            "the arm's trajectory lasts 11 s, past the run's 5 s (simulation.duration_s): the run \
          ends before its last segment does"
        ]
    );
}

#[test]
fn stepping_in_chunks_is_timed_as_a_run_is() {
    let mut sim = Simulation::new(&scenario("hover", &[])).unwrap();
    sim.step().unwrap();
    assert_eq!(sim.summary().wall_s, 0.0, "a bare step reads no clock");
    sim.step_n(2000).unwrap();
    let s = sim.summary();
    assert!(s.wall_s > 0.0 && s.realtime_factor.is_finite(), "{s:?}");
}

#[test]
fn repeated_runs_are_bit_identical() {
    for model in ["coupled", "decoupled", "corrected"] {
        let sc = scenario(
            "pick-place",
            &[
                ("simulation.model", s(model)),
                ("simulation.duration_s", Value::Float(6.0)),
                (
                    "allocator",
                    Value::Table(
                        [("qp".to_string(), Value::Table(Default::default()))]
                            .into_iter()
                            .collect(),
                    ),
                ),
            ],
        );
        let (a, la) = run(&sc);
        let (b, lb) = run(&sc);
        assert_eq!(
            serde_json::to_string(&la).unwrap(),
            serde_json::to_string(&lb).unwrap(),
            "{model}: logs differ"
        );
        assert_eq!(
            (a.final_lateral_m.to_bits(), a.peak_roll_deg.to_bits()),
            (b.final_lateral_m.to_bits(), b.peak_roll_deg.to_bits())
        );
    }
    // And in parallel threads, whatever their number.
    let sc = scenario(
        "pick-place",
        &[("simulation.duration_s", Value::Float(3.0))],
    );
    let batch = run_batch(&[sc.clone(), sc.clone(), sc.clone()], 3);
    let serial = run_scenario(&sc).unwrap();
    for r in batch {
        assert_eq!(
            serde_json::to_string(&r.unwrap().log).unwrap(),
            serde_json::to_string(&serial.log).unwrap()
        );
    }
}

/// A log ends where the run does, also when the log period does not divide the duration:
/// the initial state, a sample per period and the final state, the summary's, for each
/// model (the decoupled ones read stage A at any step).
#[test]
fn the_log_ends_with_the_final_state() {
    for model in ["coupled", "decoupled", "corrected"] {
        let sc = scenario(
            "pick-place",
            &[
                ("simulation.duration_s", Value::Float(1.234)),
                ("simulation.model", s(model)),
            ],
        );
        let mut sim = Simulation::new(&sc).unwrap();
        let summary = sim.run_to_end().unwrap();
        let log = sim.log();
        assert_eq!(log.step.len(), 1 + 123 + 1, "{model}");
        assert_eq!(log.step[123..], [1230, 1234], "{model}");
        assert_eq!(*log.time_s.last().unwrap(), sim.time_s());
        // The log's times are its MCAP times to the bit, and the decimals written.
        assert_eq!(sim.time_s(), 1.234, "{model}");
        for (k, &t) in log.time_s.iter().enumerate() {
            assert_eq!(t, log.log_time_ns(k) as f64 / 1e9, "{model}: sample {k}");
        }
        assert_eq!(log.time_s[35], 0.35, "{model}");
        let last = log.position_m.last().unwrap();
        assert_eq!(
            last[1] - log.position_m[0][1],
            summary.final_lateral_m,
            "{model}"
        );
        assert_eq!(*last, <[f64; 3]>::from(sim.kinematics().position_m));
    }
    // An event's time is the log's too.
    let f = Value::Float;
    let sc = scenario(
        "rotor-failure",
        &[
            ("rotor_failure.at_s", f(0.036)),
            ("simulation.log_rate_hz", f(1000.0)),
            ("simulation.duration_s", f(0.1)),
        ],
    );
    let (summary, log) = run(&sc);
    assert_eq!(summary.events[0].time_s, 0.036);
    assert!(log.time_s.contains(&summary.events[0].time_s));
    // A period that divides the run logs its last step once.
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(1.0))]);
    let mut sim = Simulation::new(&sc).unwrap();
    sim.run_to_end().unwrap();
    assert_eq!(sim.log().step[99..], [990, 1000]);
}

/// `threads` workers run at the same time, whatever the machine's load: each run's
/// `finished` waits for the other's, which only a second worker running alongside can
/// give (a minute at most: it never takes that long); one worker never has two runs in
/// flight. (The speed-up itself is a benchmark, `batch/pick_place_x64`, not a test.)
#[test]
fn batch_threads_run_at_the_same_time() {
    use std::sync::{atomic::AtomicBool, Condvar, Mutex};
    use std::time::Duration;
    let short = scenario("hover", &[("simulation.duration_s", Value::Float(0.05))]);
    let met_with = |threads: usize, wait: Duration| {
        let (arrived, cv) = (Mutex::new(0usize), Condvar::new());
        let met = Mutex::new(Vec::new());
        let rendezvous = |i: usize| {
            let mut n = arrived.lock().unwrap();
            *n += 1;
            cv.notify_all();
            let (n, waited) = cv.wait_timeout_while(n, wait, |n| *n < 2).unwrap();
            drop(n);
            met.lock().unwrap().push((i, !waited.timed_out()));
        };
        let never = AtomicBool::new(false);
        let out = compare::run_batch_cancellable(
            &[short.clone(), short.clone()],
            threads,
            &never,
            &rendezvous,
        );
        assert!(out.iter().all(|r| r.as_ref().is_some_and(|r| r.is_ok())));
        let mut met = met.into_inner().unwrap();
        met.sort();
        met
    };
    assert_eq!(met_with(2, Duration::from_secs(60)), [(0, true), (1, true)]);
    // Alone, the first run waits in vain; the second finds the first already there.
    assert_eq!(
        met_with(1, Duration::from_millis(50)),
        [(0, false), (1, true)]
    );
}

#[test]
fn cancelled_batch_skips_and_interrupts_runs() {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let short = scenario("hover", &[("simulation.duration_s", Value::Float(0.2))]);
    // Set before the start: nothing runs.
    let cancel = AtomicBool::new(true);
    let out = compare::run_batch_cancellable(&[short.clone(), short.clone()], 2, &cancel, &|_| {});
    assert!(out.iter().all(Option::is_none));
    // Set when the first run ends, on one thread: the second is skipped.
    let cancel = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let stop = |_| {
        done.fetch_add(1, Ordering::Relaxed);
        cancel.store(true, Ordering::Relaxed);
    };
    let out = compare::run_batch_cancellable(&[short.clone(), short.clone()], 1, &cancel, &stop);
    assert!(out[0].as_ref().is_some_and(|r| r.is_ok()) && out[1].is_none());
    assert_eq!(done.load(Ordering::Relaxed), 1);
    // Set while a long run is going: it stops early with `Interrupted` (600 s of flight,
    // a fraction of a second's work: a 30 s run could end within the 20 ms wait).
    let long = scenario(
        "pick-place",
        &[("simulation.duration_s", Value::Float(600.0))],
    );
    let cancel = AtomicBool::new(false);
    let out = std::thread::scope(|scope| {
        let runner = scope.spawn(|| compare::run_batch_cancellable(&[long], 1, &cancel, &|_| {}));
        std::thread::sleep(std::time::Duration::from_millis(20));
        cancel.store(true, Ordering::Relaxed);
        runner.join().unwrap()
    });
    match &out[0] {
        Some(Err(compare::FailedRun {
            error: SimError::Interrupted { time_s },
            so_far: None,
        })) => assert!(*time_s < 600.0),
        other => panic!("expected an interrupted run, got {other:?}"),
    }
}

/// A diverged run of a batch keeps its flight up to the divergence: the summary and log a
/// serial run of it has when it stops; a run refused at its start has none.
#[test]
fn a_diverged_batch_run_keeps_its_flight_so_far() {
    let diverging = scenario(
        "rotor-failure",
        &[("limits.max_tilt_deg", Value::Float(0.25))],
    );
    let refused = scenario("pick-place", &[("payload.mass_kg", Value::Float(-1.0))]);
    let never = std::sync::atomic::AtomicBool::new(false);
    let scenarios = [diverging.clone(), refused];
    let out = compare::run_batch_cancellable(&scenarios, 2, &never, &|_| {});
    let mut serial = Simulation::new(&diverging).unwrap();
    let error = serial.run_to_end().unwrap_err().to_string();
    match &out[0] {
        Some(Err(compare::FailedRun {
            error: e @ SimError::Diverged { .. },
            so_far: Some(so_far),
        })) => {
            assert_eq!(e.to_string(), error);
            let json = |log: &SimLog| serde_json::to_string(log).unwrap();
            assert_eq!(json(&so_far.log), json(serial.log()));
            // Wall-clock time is the one field that differs from run to run.
            let untimed = |s: &RunSummary| RunSummary {
                wall_s: 0.0,
                realtime_factor: 0.0,
                ..s.clone()
            };
            assert_eq!(untimed(&so_far.summary), untimed(&serial.summary()));
            let diverged = so_far.summary.diverged.as_ref().unwrap();
            assert!(diverged.time_s > 0.0 && diverged.time_s == so_far.summary.duration_s);
        }
        other => panic!("expected a diverged run with its flight, got {other:?}"),
    }
    assert!(matches!(&out[1], Some(Err(f)) if f.so_far.is_none()));
}

/// `run_each_cancellable` (what the CLI's `compare` runs) reports each run's progress: steps
/// done growing by `CANCEL_CHECK_STEPS`, ending at the total even when that is no
/// multiple of it (the bar reaches 100 %), and the runs are bit for bit those without a
/// report.
#[test]
fn run_each_reports_growing_progress_and_the_same_runs() {
    use compare::CANCEL_CHECK_STEPS;
    use std::sync::{atomic::AtomicBool, Mutex};
    let sc = scenario(
        "pick-place",
        &[("simulation.duration_s", Value::Float(4.5))],
    );
    let new_sims = || compare::comparison_scenarios(&sc).map(|s| Simulation::new(&s).unwrap());
    let never = AtomicBool::new(false);
    let reports = Mutex::new(vec![Vec::new(); 3]);
    let record = |i: usize, done, total| reports.lock().unwrap()[i].push((done, total));
    let mut reported = new_sims();
    let reported_outcomes = compare::run_each_cancellable(&mut reported, &never, &record);
    let mut silent = new_sims();
    let silent_outcomes = compare::run_each_cancellable(&mut silent, &never, &|_, _, _| {});
    for (sim, counts) in reported.iter().zip(reports.into_inner().unwrap()) {
        let total = sim.total_steps();
        assert_eq!(total, 4500, "a total that is no multiple of the interval");
        let multiples = (1..).map(|k| k * CANCEL_CHECK_STEPS);
        let expected: Vec<(u64, u64)> = (multiples.take_while(|&done| done < total))
            .chain([total])
            .map(|done| (done, total))
            .collect();
        assert_eq!(counts, expected, "{}", sim.model_kind().name());
    }
    // Wall-clock time is the one field that differs from run to run; JSON writes each
    // float so that it reads back to the same bits.
    let untimed = |s: &Result<RunSummary, SimError>| {
        let s = s.as_ref().unwrap();
        let untimed = RunSummary {
            wall_s: 0.0,
            realtime_factor: 0.0,
            ..s.clone()
        };
        serde_json::to_string(&untimed).unwrap()
    };
    for (a, b) in reported_outcomes.iter().zip(&silent_outcomes) {
        assert_eq!(untimed(a), untimed(b));
    }
    let json = |sim: &Simulation| serde_json::to_string(sim.log()).unwrap();
    for (a, b) in reported.iter().zip(&silent) {
        assert_eq!(json(a), json(b), "{}: logs differ", a.model_kind().name());
    }
}

#[test]
fn compare_runs_corrected_on_the_nonlinear_equations() {
    let sc = scenario(
        "swing-1dof",
        &[
            ("simulation.duration_s", Value::Float(2.0)),
            ("simulation.uav_model", s("paper")),
        ],
    );
    let c = compare(&sc).unwrap();
    let models: Vec<_> = c
        .runs
        .iter()
        .map(|(k, r)| (*k, r.summary.uav_model.clone()))
        .collect();
    assert_eq!(
        models,
        [
            (ModelKind::Coupled, "multibody".to_string()),
            (ModelKind::Decoupled, "paper".to_string()),
            (ModelKind::Corrected, "nonlinear".to_string())
        ]
    );
}

fn error_of(sc: Result<Scenario, ScenarioError>) -> String {
    match sc {
        Err(e) => e.to_string(),
        Ok(sc) => Simulation::new(&sc)
            .expect_err("should be rejected")
            .to_string(),
    }
}

#[test]
fn bad_scenarios_give_errors_that_name_the_file_and_key() {
    let base = crate::assets::embedded("scenarios/pick-place.toml").unwrap();
    let parse = |text: &str| {
        ScenarioFile::parse(text, "bad.toml")
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = parse(&base.replace("[simulation]", "[simulation]\nstep_size = 0.001"));
    assert!(
        e.contains("bad.toml") && e.contains("step_size") && e.contains("line"),
        "{e}"
    );
    let e = parse(&base.replace("duration_s = 30.0", "duration_s = \"long\""));
    assert!(e.contains("bad.toml") && e.contains("duration_s"), "{e}");

    let builtin = Scenario::builtin("pick-place").unwrap();
    let e = error_of(builtin.with_overrides(&[("simulation.step_s".into(), Value::Float(0.0))]));
    assert!(e.contains("simulation.step_s") && e.contains('0'), "{e}");
    let e = error_of(builtin.with_overrides(&[("simulation.step_s".into(), Value::Float(-0.001))]));
    assert!(e.contains("simulation.step_s"), "{e}");
    let e =
        error_of(builtin.with_overrides(&[("simulation.log_rate_hz".into(), Value::Float(1e9))]));
    assert!(
        e.contains("simulation.log_rate_hz") && e.contains("at most 1000 Hz"),
        "{e}"
    );
    // A period between two whole numbers of steps: the rates on either side.
    let e =
        error_of(builtin.with_overrides(&[("simulation.log_rate_hz".into(), Value::Float(7.0))]));
    let want = "simulation.log_rate_hz = 7: its period 0.14285714285714285 s is not a whole \
                number of steps of 0.001 s (simulation.step_s); the nearest rates are \
                6.993007 Hz (143 steps) and 7.042254 Hz (142 steps)";
    assert!(e.ends_with(want), "{e}");
    // Each rate suggested passes as typed (a 3 ms step's 333.3333 Hz was refused).
    let at_3_ms = |key: &str, hz: f64| {
        let step = ("simulation.step_s".to_string(), Value::Float(0.003));
        let e = error_of(builtin.with_overrides(&[step.clone(), (key.into(), Value::Float(hz))]));
        let at_most = "at most 333.3333 Hz (1 step) with simulation.step_s = 0.003 s";
        assert!(e.ends_with(at_most), "{e}");
        let rate = (
            "simulation.control_rate_hz".to_string(),
            Value::Float(333.3333),
        );
        let logged = ("simulation.log_rate_hz".to_string(), Value::Float(111.1111));
        let typed = builtin.with_overrides(&[step, rate, logged]).unwrap();
        assert!(Simulation::new(&typed).is_ok());
    };
    at_3_ms("simulation.control_rate_hz", 500.0);
    // The rate of one step, to seven digits, is a touch slower than the step (1666.667 Hz
    // for 0.6 ms): it passes, as it is suggested.
    let every_step = ["simulation.control_rate_hz", "simulation.log_rate_hz"]
        .map(|key| (key.to_string(), Value::Float(1666.667)));
    let step = ("simulation.step_s".to_string(), Value::Float(0.0006));
    let too_fast = ("simulation.log_rate_hz".to_string(), Value::Float(1e4));
    let e = error_of(builtin.with_overrides(&[step.clone(), every_step[0].clone(), too_fast]));
    let at_most = "at most 1666.667 Hz (1 step) with simulation.step_s = 0.0006 s";
    assert!(e.ends_with(at_most), "{e}");
    let [control, log] = every_step;
    let typed = builtin.with_overrides(&[step, control, log]).unwrap();
    assert!(Simulation::new(&typed).is_ok());
    let unreachable = Value::Array(vec![Value::Table(
        [
            (
                "to_deg".to_string(),
                Value::Array(vec![
                    Value::Float(150.0),
                    Value::Float(0.0),
                    Value::Float(0.0),
                ]),
            ),
            ("duration_s".to_string(), Value::Float(5.0)),
        ]
        .into_iter()
        .collect(),
    )]);
    let e = error_of(builtin.with_overrides(&[("trajectory.segments".into(), unreachable)]));
    assert!(e.contains("joint1") && e.contains("150"), "{e}");
    let e =
        error_of(builtin.with_overrides(&[("simulation.no_such_key".into(), Value::Float(1.0))]));
    assert!(e.contains("no_such_key"), "{e}");
    // A payload on a scenario without one: the missing field and where it goes.
    let swing = Scenario::builtin("swing-1dof").unwrap();
    let e = error_of(swing.with_overrides(&[("payload.mass_kg".into(), Value::Float(0.2))]));
    assert!(
        e.contains("attach_at_s") && e.contains("no [payload] table"),
        "{e}"
    );
    // In words that hold from Python too (it said "payload={field = value, …}").
    assert!(
        e.ends_with("or the whole table in one override of 'payload' by a table of its fields)"),
        "{e}"
    );
    // A table started by one override and completed by the next (on a scenario with an
    // arm, to which a payload can go).
    let base = Scenario::builtin("swing-1dof").unwrap();
    let set = |pairs: &[(&str, Value)]| {
        let pairs: Vec<(String, Value)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        base.with_overrides(&pairs)
    };
    let (rotor, at) = (
        ("rotor_failure.rotor", Value::Integer(2)),
        Value::Float(1.5),
    );
    let failing = set(&[rotor.clone(), ("rotor_failure.at_s", at)]).unwrap();
    let failure = failing.file.rotor_failure.as_ref().unwrap();
    assert_eq!((failure.rotor, failure.at_s), (2, 1.5));
    assert!(
        failure.allocator_informed,
        "the default of the field not set"
    );
    // Left incomplete: the override that started it, the field missing and the remedy.
    let e = error_of(set(&[
        rotor.clone(),
        ("simulation.step_s", Value::Float(0.002)),
    ]));
    let needles = [
        "'rotor_failure.rotor'",
        "at_s",
        "no [rotor_failure] table",
        "other fields",
    ];
    assert!(needles.iter().all(|n| e.contains(n)), "{e}");
    // A wrong type in the table being completed: that override.
    let soon = ("rotor_failure.at_s", Value::String("soon".into()));
    let e = error_of(set(&[rotor.clone(), soon]));
    assert!(
        e.contains("'rotor_failure.at_s'") && e.contains("string"),
        "{e}"
    );
    // Two tables started, the first completed: the second, by the override that started it.
    let payload = |k: &'static str, v: f64| (k, Value::Float(v));
    let e = error_of(set(&[
        payload("payload.mass_kg", 0.3),
        rotor.clone(),
        payload("payload.attach_at_s", 1.0),
    ]));
    assert!(
        e.contains("'rotor_failure.rotor'") && e.contains("[rotor_failure]"),
        "{e}"
    );
    // A whole table that lacks a field while another is being filled: that override.
    // (A table given for one the file has merges into it, so it lacks nothing.)
    let mut partial = toml::Table::new();
    partial.insert("mass_kg".into(), Value::Float(0.3));
    let e = error_of(set(&[
        rotor.clone(),
        ("payload", Value::Table(partial)),
        ("rotor_failure.at_s", Value::Float(1.5)),
    ]));
    assert!(e.contains("'payload'") && e.contains("attach_at_s"), "{e}");
    assert!(!e.contains("rotor_failure"), "{e}");
    // A wrong type in the second table started while the first lacks a field: that override.
    let e = error_of(set(&[
        payload("payload.mass_kg", 0.3),
        rotor.clone(),
        ("rotor_failure.at_s", Value::String("soon".into())),
    ]));
    assert!(
        e.contains("'rotor_failure.at_s'") && e.contains("string"),
        "{e}"
    );
    let e = error_of(Scenario::builtin("no-such-scenario"));
    assert!(
        e.contains("no-such-scenario") && e.contains("pick-place"),
        "{e}"
    );
}

fn refusal(sc: &Scenario) -> String {
    match Simulation::new(sc) {
        Ok(_) => panic!("{} should be refused", sc.source_name),
        Err(e) => e.to_string(),
    }
}

#[test]
fn stage_a_alongside_or_ahead_gives_the_same_run() {
    let sc = scenario(
        "pick-place",
        &[
            ("simulation.model", s("decoupled")),
            ("simulation.duration_s", Value::Float(4.0)),
        ],
    );
    let (alongside_summary, alongside) = run(&sc);
    let mut sim = Simulation::new(&sc).unwrap();
    sim.record_ahead().unwrap();
    sim.run_to_end().unwrap();
    assert_eq!(sim.log().position_m, alongside.position_m);
    assert_eq!(sim.log().joint_torque_n_m, alongside.joint_torque_n_m);
    assert_eq!(sim.log().reaction_force_n, alongside.reaction_force_n);
    assert!(
        alongside_summary.final_lateral_m.abs() > 1e-4,
        "{alongside_summary:?}"
    );
}

#[test]
fn progress_is_reported_every_n_steps_and_at_the_end() {
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(2.5))]);
    let mut calls = Vec::new();
    Simulation::new(&sc)
        .unwrap()
        .run(1000, |done, total| {
            calls.push((done, total));
            std::ops::ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(calls, [(1000, 2500), (2000, 2500), (2500, 2500)]);
}

#[test]
fn impossible_settings_are_refused_before_the_run_with_the_field() {
    // A start position that is not finite: named, not a failed hover trim.
    let sc = scenario(
        "hover",
        &[(
            "initial.position_m",
            Value::Array(vec![
                Value::Float(0.0),
                Value::Float(f64::INFINITY),
                Value::Float(10.0),
            ]),
        )],
    );
    let e = refusal(&sc);
    assert!(
        e.contains("initial.position_m[1]") && e.contains("inf"),
        "{e}"
    );
    // A NaN start angle, a mount or payload out of all range: the field, not an
    // inertia of the airframe or a weight.
    let nan_deg = Value::Array(vec![
        Value::Float(f64::NAN),
        Value::Float(0.0),
        Value::Float(0.0),
    ]);
    let e = refusal(&scenario(
        "pick-place",
        &[("initial.joint_positions_deg", nan_deg)],
    ));
    assert!(
        e.contains("joint_positions_deg[0] = NaN (joint 'joint1')"),
        "{e}"
    );
    let mount = Value::Array(vec![
        Value::Float(0.0),
        Value::Float(1e308),
        Value::Float(0.0),
    ]);
    let e = error_of(
        Scenario::builtin("pick-place")
            .unwrap()
            .with_overrides(&[("mount_xyz_m".into(), mount)]),
    );
    assert!(e.contains("mount_xyz_m[1] = 1e308"), "{e}");
    let e = refusal(&scenario(
        "pick-place",
        &[("payload.mass_kg", Value::Float(1e308))],
    ));
    assert!(e.contains("payload.mass_kg = 1e308"), "{e}");
    // Too many steps to count, at the highest log rate: refused, not an overflow.
    let sc = scenario(
        "pick-place",
        &[
            ("simulation.duration_s", Value::Float(1e17)),
            ("simulation.log_rate_hz", Value::Float(1000.0)),
        ],
    );
    let e = refusal(&sc);
    assert!(
        e.contains("simulation.duration_s") && e.contains("steps"),
        "{e}"
    );
    // Near f64's largest, where the step count is infinite: the bound, not "inf steps".
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(1e308))]);
    let e = refusal(&sc);
    let bound = "simulation.duration_s = 1e308 s is more than the 4.503599627370496e15 steps \
                 of 0.001 s a run can count (at most 4.503599627370496e12 s)";
    assert!(e.contains(bound) && !e.contains("inf"), "{e}");
    // A run whose record cannot be allocated: an error that says why, not an abort.
    for model in ["coupled", "decoupled"] {
        let sc = scenario(
            "pick-place",
            &[
                ("simulation.duration_s", Value::Float(1e12)),
                ("simulation.model", s(model)),
            ],
        );
        let e = refusal(&sc);
        assert!(
            e.contains("simulation.duration_s") && e.contains("GiB") && e.contains("memory"),
            "{model}: {e}"
        );
    }
}

/// Times and limits that would have run silently wrong: a duration of no whole step,
/// events at NaN or in the wrong order, NaN divergence limits (which turned the checks
/// off). Each is refused, naming the field and the value.
#[test]
fn times_and_limits_that_cannot_be_meant_are_refused_with_the_field() {
    let refused = |name: &str, overrides: &[(&str, Value)], field: &str, value: &str| {
        let e = refusal(&scenario(name, overrides));
        assert!(e.contains(field) && e.contains(value), "{field}: {e}");
    };
    let f = Value::Float;
    let duration = "simulation.duration_s";
    refused(
        "hover",
        &[(duration, f(1e-9))],
        duration,
        "whole number of steps",
    );
    refused("hover", &[(duration, f(0.0015))], duration, "0.0015");
    let failure = |at: f64| {
        let table = [
            ("rotor".to_string(), Value::Integer(0)),
            ("at_s".into(), f(at)),
        ];
        Value::Table(table.into_iter().collect())
    };
    refused(
        "hover",
        &[("rotor_failure", failure(f64::NAN))],
        "rotor_failure.at_s",
        "NaN",
    );
    refused(
        "hover",
        &[("rotor_failure", failure(-5.0))],
        "rotor_failure.at_s",
        "-5",
    );
    let payload = "payload.attach_at_s";
    refused("pick-place", &[(payload, f(f64::NAN))], payload, "NaN");
    let release = "payload.release_at_s";
    refused(
        "pick-place",
        &[(release, f(4.0))],
        release,
        "not after the grasp",
    );
    refused(
        "pick-place",
        &[(release, f(5.5))],
        release,
        "not after the grasp",
    );
    refused("pick-place", &[(release, f(f64::INFINITY))], release, "inf");
    // A loop's own period: the control rate sets it (it was overwritten unsaid).
    let period = "controller.roll.sample_period_s";
    refused(
        "hover",
        &[(period, f(5.0))],
        period,
        "simulation.control_rate_hz",
    );
    for limit in ["limits.max_tilt_deg", "limits.max_excursion_m"] {
        refused("swing-1dof", &[(limit, f(f64::NAN))], limit, "NaN");
        refused("swing-1dof", &[(limit, f(-1.0))], limit, "-1");
    }
    // Still accepted: an infinite limit (no check), a duration of whole steps.
    let sc = scenario(
        "hover",
        &[
            ("limits.max_tilt_deg", f(f64::INFINITY)),
            (duration, f(0.003)),
        ],
    );
    assert_eq!(Simulation::new(&sc).unwrap().total_steps(), 3);
}

/// A loop's sample period is the control rate's. One given in the scenario must equal it,
/// even when it is the period a `PidConfig` takes by default (0.005 s at 200 Hz, which
/// the 500 Hz default rate would have replaced unsaid); one left unset stays unset
/// through the overrides, which round-trip the file.
#[test]
fn a_loop_period_set_in_the_scenario_must_be_the_control_rates() {
    let period = |loop_name: &str| format!("controller.{loop_name}.sample_period_s");
    let default_period = Value::Float(crate::control::DEFAULT_SAMPLE_PERIOD_S);
    for loop_name in ["altitude", "yaw", "position_y"] {
        let key = period(loop_name);
        let sc = scenario("hover", &[(key.as_str(), default_period.clone())]);
        let e = refusal(&sc);
        assert!(e.contains(&format!("{key} = 0.005")), "{e}");
        assert!(
            e.contains("simulation.control_rate_hz (500 Hz, 0.002 s)"),
            "{e}"
        );
    }
    // Equal to the control rate's period: accepted, as at 200 Hz the default one is.
    let roll = period("roll");
    let at_500_hz = scenario("hover", &[(roll.as_str(), Value::Float(0.002))]);
    let at_200_hz = scenario(
        "hover",
        &[
            ("simulation.control_rate_hz", Value::Float(200.0)),
            (roll.as_str(), default_period),
        ],
    );
    for (sc, expected) in [(at_500_hz, 0.002), (at_200_hz, 0.005)] {
        let sim = Simulation::new(&sc).unwrap();
        assert_eq!(sim.controller().sample_period_s(), expected);
    }
    // Equal to rounding: nine steps of 1 ms are 0.009000000000000001 s.
    let ninth = scenario(
        "hover",
        &[
            ("simulation.control_rate_hz", Value::Float(1000.0 / 9.0)),
            (roll.as_str(), Value::Float(0.009)),
        ],
    );
    assert!(Simulation::new(&ninth).is_ok());
    // In a whole table, as in a file.
    let table = toml::from_str::<Value>("kp = 100.0\nki = 0.0\nkd = 10.0\nsample_period_s = 0.005");
    let sc = scenario("hover", &[("controller.roll", table.unwrap())]);
    assert!(refusal(&sc).contains("controller.roll.sample_period_s = 0.005"));
    // Unset, and still unset after an override elsewhere in the controller.
    let gain = scenario("hover", &[("controller.roll.kp", Value::Float(100.0))]);
    assert_eq!(gain.file.controller.roll.kp, 100.0);
    assert_eq!(gain.file.controller.roll.sample_period_s, None);
    let sim = Simulation::new(&gain).unwrap();
    assert_eq!(sim.controller().sample_period_s(), 0.002);
}

/// A shipped scenario can take the user's URDF: by an absolute path, or by a path
/// relative to the working directory, even one that also names a shipped asset from the
/// shipped scenarios' folder (it used to load the shipped file instead).
#[test]
fn a_shipped_scenario_takes_an_arm_urdf_from_disk() {
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let path = std::fs::canonicalize(format!("{assets}/urdf/arm_1dof.urdf")).unwrap();
    let swing = Scenario::builtin("swing-1dof").unwrap();
    let on_disk = |arm: &str| swing.with_overrides(&[("arm".into(), s(arm))]);
    let absolute = on_disk(path.to_str().unwrap()).unwrap();
    assert_eq!(
        absolute.arm_urdf.as_ref().unwrap().source_name,
        path.display().to_string()
    );
    // Cargo runs tests in the crate's folder.
    let relative = on_disk("../../assets/urdf/arm_1dof.urdf").unwrap();
    assert_eq!(
        relative.arm_urdf.as_ref().unwrap().source_name,
        format!("{assets}/urdf/arm_1dof.urdf")
    );
    // `../urdf/arm_1dof.urdf` from the shipped scenarios' folder is the shipped arm; from
    // the working directory it is no file.
    let e = on_disk("../urdf/arm_1dof.urdf").unwrap_err().to_string();
    let missing = format!("{}/../urdf/arm_1dof.urdf", env!("CARGO_MANIFEST_DIR"));
    assert!(e.contains(&format!("cannot read '{missing}'")), "{e}");
    let e = on_disk("no/such/arm.urdf").unwrap_err().to_string();
    assert!(
        e.contains("cannot read") && e.contains("no/such/arm.urdf"),
        "{e}"
    );
    let e = on_disk("").unwrap_err().to_string();
    assert!(e.contains("an empty path"), "{e}");
}

/// A state that overflows names the coordinate, not only its index.
#[test]
fn an_overflowing_state_names_its_coordinate() {
    let sc = scenario(
        "pick-place",
        &[
            ("simulation.arm_drive", s("servo")),
            ("servo.bandwidth_rad_s", Value::Float(1e200)),
        ],
    );
    let mut sim = Simulation::new(&sc).unwrap();
    let e = sim.run_to_end().unwrap_err().to_string();
    assert!(
        e.contains("diverged") && e.contains("(base_link_free.wx) = NaN"),
        "{e}"
    );
}

/// The settings a run's model ignores, from the overrides in order: named at all
/// (`uav_model`), named `"servo"` (`arm_drive`), a whole `simulation` table replacing both.
#[test]
fn ignored_overrides_follow_the_order_of_the_overrides() {
    use crate::sim::ignored_override;
    let table = |pairs: &[(&str, &str)]| {
        let t: toml::Table = pairs.iter().map(|(k, v)| (k.to_string(), s(v))).collect();
        ("simulation".to_string(), Value::Table(t))
    };
    let key = |k: &str, v: &str| (format!("simulation.{k}"), s(v));
    let field = |model, o: &[(String, Value)]| ignored_override(model, o).map(|(f, _)| f);
    let (coupled, decoupled) = (ModelKind::Coupled, ModelKind::Decoupled);
    let uav = "simulation.uav_model";
    assert_eq!(field(coupled, &[key("uav_model", "paper")]), Some(uav));
    assert_eq!(field(decoupled, &[key("uav_model", "paper")]), None);
    assert_eq!(
        field(coupled, &[table(&[("uav_model", "paper")])]),
        Some(uav)
    );
    let (servo, drive) = (key("arm_drive", "servo"), "simulation.arm_drive");
    assert_eq!(field(decoupled, std::slice::from_ref(&servo)), Some(drive));
    assert_eq!(field(coupled, std::slice::from_ref(&servo)), None);
    // A later override of the field takes it back; a table without it does not (it merges
    // into the scenario's `simulation`, keeping the field).
    let prescribed = key("arm_drive", "prescribed");
    assert_eq!(field(decoupled, &[servo.clone(), prescribed]), None);
    let without = table(&[("duration_s", "5")]);
    assert_eq!(
        field(decoupled, &[servo.clone(), without.clone()]),
        Some(drive)
    );
    let paper = key("uav_model", "paper");
    assert_eq!(field(coupled, &[paper, without]), Some(uav));
    let servo_in_table = table(&[("arm_drive", "servo")]);
    assert_eq!(field(decoupled, &[servo_in_table]), Some(drive));
    assert_eq!(field(coupled, &[]), None);
}

/// Overrides that fail say what to write: a table where one is due (not a Rust type's
/// name), a number TOML cannot read (so a string), a value in quotes, QP settings on the
/// pseudo-inverse allocator; a vehicle path that cannot be read is given absolute.
#[test]
fn refused_overrides_say_what_to_write() {
    let refused = |key: &str, value: Value| {
        Scenario::builtin("hover")
            .unwrap()
            .with_overrides(&[(key.into(), value)])
            .unwrap_err()
            .to_string()
    };
    let e = refused("simulation", Value::Integer(3));
    assert!(
        e.ends_with("expected a table (field = value, …), got 3"),
        "{e}"
    );
    // An array of another shape (numpy's (3, 1) for 3 numbers) says what it was given.
    for (value, given) in [
        ("[[0], [0], [1]]", "(given a 3×1 array: [[0], [0], [1]])"),
        ("[[0, 0, 1]]", "(given a 1×3 array: [[0, 0, 1]])"),
        ("[1, 2]", "(given an array of 2 numbers: [1, 2])"),
        ("[]", "(given an empty array: [])"),
        ("[[1, 2], 3]", "(given an array of 2 entries: [[1, 2], 3])"),
    ] {
        let e = refused("initial.position_m", toml_value(value));
        assert!(
            e.starts_with("override 'initial.position_m': invalid "),
            "{e}"
        );
        assert!(e.ends_with(given), "{e}");
    }
    let e = refused("simulation.duration_s", toml_value("[1.5]"));
    assert!(
        e.ends_with("expected a number (given an array of 1 number: [1.5])"),
        "{e}"
    );
    // Rust's type names in words, in overrides and in files.
    let e = refused("rotor_failure", toml_value("{ rotor = -1, at_s = 1.0 }"));
    assert!(
        e.ends_with("invalid value: integer `-1`, expected a whole number, 0 or more"),
        "{e}"
    );
    let e = refused("simulation.duration_s", s("abc"));
    assert!(
        e.contains("invalid type: string \"abc\", expected a number"),
        "{e}"
    );
    let text = "name = \"x\"\nvehicle = \"shipped:vehicles/s1000.toml\"\n[simulation]\nduration_s = \"a\"\n";
    let e = Scenario::from_toml_text(text, "t.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("invalid type: string \"a\", expected a number"),
        "{e}"
    );
    for text in ["1e400", "[NaN, 0, 0]", "-Infinity"] {
        let key = match text.starts_with('[') {
            true => "initial.attitude_deg",
            false => "simulation.duration_s",
        };
        let e = refused(key, s(text));
        assert!(
            e.contains("is not a TOML number, so it is a string"),
            "{text}: {e}"
        );
    }
    assert!(!refused("simulation.duration_s", s("ten")).contains("TOML"));
    // A number or an array in quotes (from Python, or quoted on the command line).
    for (key, text, what) in [
        ("simulation.duration_s", "150", "number"),
        ("simulation.duration_s", "nan", "number"),
        ("initial.attitude_deg", "[1, 0, 0]", "array"),
        ("controller.position_loop", "true", "boolean"),
        ("simulation", "{ duration_s = 1.0 }", "table"),
    ] {
        let e = refused(key, s(text));
        let want = format!("('{text}' is a string: give the {what} itself, without quotes)");
        assert!(e.ends_with(&want), "{text}: {e}");
    }
    let e = refused("allocator.qp.max_iter", Value::Integer(10));
    assert!(e.contains("QP settings need the QP allocator"), "{e}");
    let dir = temp_dir("vehicle-path");
    let text = Scenario::builtin("hover").unwrap().to_toml().unwrap();
    let moved = text.replace("shipped:vehicles/s1000.toml", "../vehicles/mine.toml");
    std::fs::write(dir.join("hover.toml"), moved).unwrap();
    let e = load_error(&dir.join("hover.toml"));
    let absolute = dir.join("../vehicles/mine.toml");
    let scenario_file = dir.join("hover.toml");
    assert!(
        e.contains(&format!("cannot read '{}'", absolute.display()))
            && e.contains(&format!(
                "relative to the folder of '{}'",
                scenario_file.display()
            )),
        "{e}"
    );
    assert!(!e.contains("names the shipped one"), "{e}");
    // A scenario copied out of assets/ with its relative paths is pointed to the
    // shipped file of that name.
    let copied = text.replace("shipped:vehicles/s1000.toml", "../vehicles/s1000.toml");
    std::fs::write(dir.join("copied.toml"), copied).unwrap();
    let e = load_error(&dir.join("copied.toml"));
    assert!(
        e.ends_with("; 'shipped:vehicles/s1000.toml' names the shipped one"),
        "{e}"
    );
    // Text without a file (Python's `Scenario.from_toml`) reads from the working
    // directory, and says so (the note named the folder of '').
    let text = Scenario::builtin("pick-place").unwrap().to_toml().unwrap();
    let text = text.replace("shipped:urdf/arm_3dof.urdf", "nope/arm.urdf");
    let e = Scenario::from_toml_text(&text, "mine")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("(the path is relative to the working directory)") && !e.contains("''"),
        "{e}"
    );
    // A vehicle's `body_urdf` is relative to the vehicle file, which the note names (it
    // used to name the scenario's folder).
    let vehicle = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/vehicles/s1000.toml"
    ))
    .unwrap();
    let body = "body_urdf = \"../urdf/s1000_body.urdf\"";
    assert!(vehicle.contains(body), "{vehicle}");
    std::fs::create_dir_all(dir.join("veh/sub")).unwrap();
    let vehicle_file = dir.join("veh/sub/quad.toml");
    let nope = vehicle.replace(body, "body_urdf = \"nope.urdf\"");
    std::fs::write(&vehicle_file, nope).unwrap();
    let uses = text.replace("shipped:vehicles/s1000.toml", "veh/sub/quad.toml");
    std::fs::write(dir.join("uses.toml"), uses).unwrap();
    let e = load_error(&dir.join("uses.toml"));
    assert!(
        e.contains(&format!(
            "cannot read '{}'",
            dir.join("veh/sub/nope.urdf").display()
        )) && e.contains(&format!(
            "relative to the folder of '{}'",
            vehicle_file.display()
        )),
        "{e}"
    );
}

/// Each state's coordinates are named in a divergence: a free joint's position and
/// quaternion, the paper's UAV equations' attitude and rates.
#[test]
fn a_divergence_names_the_coordinate_of_each_state() {
    let diverged = |quantity, index| crate::integrator::StepError::Diverged {
        time_s: 1.0,
        quantity,
        index,
        value: f64::NAN,
    };
    let named = |sc: &Scenario, quantity, index| {
        let sim = Simulation::new(sc).unwrap();
        sim.named(diverged(quantity, index)).to_string()
    };
    let coupled = scenario("pick-place", &[]);
    let decoupled = |uav: &str| {
        scenario(
            "pick-place",
            &[
                ("simulation.model", s("decoupled")),
                ("simulation.uav_model", s(uav)),
            ],
        )
    };
    for (sc, quantity, index, name) in [
        (&coupled, "q", 2, "q[2] (base_link_free.z) = NaN"),
        (&coupled, "q", 6, "q[6] (base_link_free.qw) = NaN"),
        (&coupled, "q", 7, "q[7] (joint1) = NaN"),
        (&coupled, "dv", 6, "dv[6] (joint1) = NaN"),
        (
            &decoupled("nonlinear"),
            "q",
            3,
            "q[3] (base_link_free.qx) = NaN",
        ),
        (&decoupled("paper"), "q", 3, "q[3] (uav roll) = NaN"),
        (&decoupled("paper"), "dv", 5, "dv[5] (uav yaw rate) = NaN"),
    ] {
        let e = named(sc, quantity, index);
        assert!(e.contains(name), "{e}");
    }
}

/// A URDF mass too large for its weight to be a number: named, with the body.
#[test]
fn a_weight_that_overflows_names_the_heaviest_body() {
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let arm = std::fs::read_to_string(format!("{assets}/urdf/arm_3dof.urdf")).unwrap();
    let heavy = arm.replacen("<mass value=\"0.34\"/>", "<mass value=\"1e308\"/>", 1);
    assert_ne!(heavy, arm);
    let dir = temp_dir("heavy");
    let path = dir.join("heavy.urdf");
    std::fs::write(&path, heavy).unwrap();
    let arm_path = s(path.to_str().unwrap());
    let sc = Scenario::builtin("pick-place")
        .unwrap()
        .with_overrides(&[("arm".into(), arm_path)]);
    let e = refusal(&sc.unwrap());
    assert!(
        e.contains("1e308 kg has no finite weight") && e.contains("'link1'"),
        "{e}"
    );
}

/// A vehicle file of the user's, found by a path relative to the working directory, has
/// its own relative paths read from its folder (not as shipped assets).
#[test]
fn a_users_vehicle_reads_its_body_urdf_beside_it() {
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("vehicle");
    let vehicle = std::fs::read_to_string(format!("{assets}/vehicles/s1000.toml")).unwrap();
    let body = body_urdf_line(&vehicle);
    std::fs::write(
        dir.join("v.toml"),
        vehicle.replace(&body, r#"body_urdf = "body.urdf""#),
    )
    .unwrap();
    std::fs::copy(
        format!("{assets}/urdf/s1000_body.urdf"),
        dir.join("body.urdf"),
    )
    .unwrap();
    // The same folder as a path relative to the working directory.
    let cwd = std::env::current_dir().unwrap().canonicalize().unwrap();
    let up = "../".repeat(cwd.components().count() - 1);
    let dir_abs = dir.canonicalize().unwrap();
    let relative = format!(
        "{up}{}/v.toml",
        dir_abs.strip_prefix("/").unwrap().display()
    );
    let sc = Scenario::builtin("swing-1dof")
        .unwrap()
        .with_overrides(&[("vehicle".into(), s(&relative))]);
    let sc = sc.unwrap();
    assert!(
        sc.body_urdf.source_name.ends_with("/body.urdf"),
        "{}",
        sc.body_urdf.source_name
    );
    assert!(!sc.body_urdf.source_name.contains("(shipped)"));
}

/// A scenario keeps the texts of the user's files it read, by the paths its TOML names
/// (`..` and links resolved); one made again from them reads nothing from disk, also
/// after overrides, and runs as the first did. Shipped assets are not copied.
#[test]
fn a_scenario_made_again_from_its_record_reads_the_files_it_was_built_from() {
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("record-files");
    std::fs::create_dir_all(dir.join("scenarios")).unwrap();
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    let vehicle = std::fs::read_to_string(format!("{assets}/vehicles/s1000.toml")).unwrap();
    let vehicle = vehicle.replace(&body_urdf_line(&vehicle), r#"body_urdf = "body.urdf""#);
    let copy = |from: &str, to: &str| std::fs::copy(format!("{assets}/{from}"), dir.join(to));
    copy("urdf/s1000_body.urdf", "robots/body.urdf").unwrap();
    copy("urdf/arm_3dof.urdf", "robots/arm.urdf").unwrap();
    std::fs::write(dir.join("robots/v.toml"), &vehicle).unwrap();
    let text = Scenario::builtin("pick-place").unwrap().to_toml().unwrap();
    let text = (text.replace("shipped:vehicles/s1000.toml", "../robots/v.toml"))
        .replace("shipped:urdf/arm_3dof.urdf", "../robots/./arm.urdf");
    std::fs::write(dir.join("scenarios/mine.toml"), text).unwrap();
    let short = [("simulation.duration_s".to_string(), Value::Float(0.2))];
    let first = Scenario::from_file(dir.join("scenarios/mine.toml")).unwrap();
    let first = first.with_overrides(&short).unwrap();
    let robots = dir.canonicalize().unwrap().join("robots");
    let read: Vec<_> = first.source_files.keys().cloned().collect();
    let names = ["arm.urdf", "body.urdf", "v.toml"].map(|n| robots.join(n));
    assert_eq!(read, names);
    assert_eq!(first.source_files[&names[2]], vehicle);
    let toml = first.to_toml().unwrap();
    for name in [&names[0], &names[2]] {
        assert!(toml.contains(&format!("\"{}\"", name.display())), "{toml}");
    }
    let run = |sc: &Scenario| {
        let mut sim = Simulation::new(sc).unwrap();
        sim.run_to_end().unwrap();
        let state = sim.state();
        [&state.q[..], &state.v, &state.x].concat()
    };
    let expected = run(&first);
    drop(dir);
    assert!(!robots.exists());
    let again = Scenario::from_record(&toml, "again", first.source_files.clone()).unwrap();
    assert_eq!(again.source_files, first.source_files);
    assert_eq!(run(&again), expected);
    let longer = [("simulation.duration_s".to_string(), Value::Float(0.3))];
    let longer = again.with_overrides(&longer).unwrap();
    assert_eq!(longer.source_files, first.source_files);
    let e = Scenario::from_record(&toml, "bare", Default::default()).unwrap_err();
    assert!(e.to_string().contains("cannot read"), "{e}");
    assert!(Scenario::builtin("pick-place")
        .unwrap()
        .source_files
        .is_empty());
}

/// The summary's per-step peaks are those of the full kinematics the log records, for
/// each state layout: with a sample at every step, the maxima over the log, bit for bit.
#[test]
fn the_summary_peaks_are_the_logged_kinematics_maxima_at_every_step() {
    for (model, uav_model) in [
        ("coupled", "nonlinear"),
        ("decoupled", "nonlinear"),
        ("decoupled", "paper"),
    ] {
        let sc = scenario(
            "pick-place",
            &[
                ("simulation.duration_s", Value::Float(6.0)),
                ("simulation.log_rate_hz", Value::Float(1000.0)),
                ("simulation.model", s(model)),
                ("simulation.uav_model", s(uav_model)),
            ],
        );
        let (summary, log) = run(&sc);
        let p0 = log.position_m[0];
        let max = |f: &dyn Fn(usize) -> f64| (0..log.len()).map(f).fold(0.0f64, f64::max);
        let what = format!("{model}/{uav_model}");
        assert_eq!(
            summary.peak_lateral_m,
            max(&|k| (log.position_m[k][1] - p0[1]).abs()),
            "{what}"
        );
        assert_eq!(
            summary.peak_roll_deg,
            max(&|k| log.attitude_rad[k][0].abs()).to_degrees(),
            "{what}"
        );
        assert_eq!(
            summary.peak_pitch_deg,
            max(&|k| log.attitude_rad[k][1].abs()).to_degrees(),
            "{what}"
        );
        assert_eq!(
            summary.final_lateral_m,
            log.position_m[log.len() - 1][1] - p0[1],
            "{what}"
        );
        assert!(summary.peak_roll_deg > 0.01, "{what}: {summary:?}");
    }
}

/// The summary and the divergence limits see every step: a sparse log does not change
/// the summary, and a slow controller does not let the UAV tilt past the limit unseen.
#[test]
fn the_summary_and_the_limits_do_not_depend_on_the_log_or_control_rate() {
    let at = |log_rate: f64| {
        let duration = ("simulation.duration_s", Value::Float(7.0));
        let sc = scenario(
            "pick-place",
            &[duration, ("simulation.log_rate_hz", Value::Float(log_rate))],
        );
        let mut summary = run(&sc).0;
        summary.wall_s = 0.0;
        summary.realtime_factor = 0.0;
        // Taken where the log computes the joint torques, as its doc says.
        assert!(summary.peak_effort_use > 0.0);
        summary.peak_effort_use = 0.0;
        summary
    };
    let dense = at(100.0);
    assert!(dense.final_lateral_m.abs() > 0.05, "{dense:?}");
    assert_eq!(at(0.125), dense);
    assert_eq!(at(1000.0), dense);

    // At 0.5 Hz the controller holds the hover command for 2 s while the arm swings.
    let slow = scenario(
        "pick-place",
        &[
            ("simulation.control_rate_hz", Value::Float(0.5)),
            ("limits.max_tilt_deg", Value::Float(30.0)),
        ],
    );
    let mut sim = Simulation::new(&slow).unwrap();
    let e = sim.run_to_end().unwrap_err().to_string();
    let roll: f64 = e
        .split("roll ")
        .nth(1)
        .unwrap()
        .split('°')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((30.0..30.5).contains(&roll.abs()), "{e}");
    assert!(sim.summary().peak_roll_deg < 30.5, "{:?}", sim.summary());
}

/// `initial.velocity_m_s`, `attitude_deg` and `angular_velocity_deg_s` are the first
/// log sample's, on each model and UAV equations (the paper's in Euler angles and rates,
/// at heading 0, where they hold); the controller levels the UAV and holds the heading.
#[test]
fn the_initial_motion_is_the_first_sample_and_the_controller_recovers() {
    let motion = [
        ("simulation.duration_s", Value::Float(8.0)),
        ("initial.velocity_m_s", floats(&[0.5, -0.2, 0.1])),
        (
            "initial.angular_velocity_deg_s",
            floats(&[20.0, 0.0, -10.0]),
        ),
    ];
    for (model, uav) in [
        ("coupled", "nonlinear"),
        ("decoupled", "nonlinear"),
        ("decoupled", "paper"),
        ("corrected", "nonlinear"),
    ] {
        let yaw = if uav == "paper" { 0.0 } else { 30.0 };
        let mut overrides = motion.to_vec();
        overrides.extend([
            ("simulation.model", s(model)),
            ("simulation.uav_model", s(uav)),
            ("initial.attitude_deg", floats(&[8.0, -5.0, yaw])),
        ]);
        let mut sim = Simulation::new(&scenario("pick-place", &overrides)).unwrap();
        let what = format!("{model}, {uav}");
        let k = sim.kinematics();
        let close = |a: Vector3<f64>, b: [f64; 3], tol: f64| (a - Vector3::from(b)).amax() < tol;
        assert!(
            close(k.velocity_m_s, [0.5, -0.2, 0.1], 1e-15),
            "{what}: {k:?}"
        );
        let deg = k.attitude_rad.map(f64::to_degrees);
        assert!(close(deg, [8.0, -5.0, yaw], 1e-12), "{what}: {deg}");
        let w = k.angular_velocity_rad_s.map(f64::to_degrees);
        // The paper's model keeps Euler rates, which its small-angle equations take as
        // the body rates (its attitude rate is the exact conversion).
        if uav == "nonlinear" {
            assert!(close(w, [20.0, 0.0, -10.0], 1e-12), "{what}: {w}");
        }
        let rates = crate::sim::measurement::euler_rates(
            &k.attitude_rad,
            &Vector3::new(20.0, 0.0, -10.0).map(f64::to_radians),
        );
        assert!((k.attitude_rate_rad_s - rates).amax() < 1e-12, "{what}");
        let logged = Vector3::from(sim.log().velocity_m_s[0]);
        assert!(close(logged, [0.5, -0.2, 0.1], 1e-15), "{what}: {logged}");
        sim.run_to_end().unwrap();
        let end = sim.kinematics().attitude_rad.map(f64::to_degrees);
        assert!(end.x.abs() < 0.5 && end.y.abs() < 0.5, "{what}: {end}");
        assert!((end.z - yaw).abs() < 0.5, "{what}: {end}");
    }
}

/// With level attitude, no rotation and hover thrust, an initial velocity is uniform
/// motion: x(t) = v t, exactly what the controller then has nothing to correct.
#[test]
fn an_initial_horizontal_velocity_coasts() {
    let sc = scenario(
        "hover",
        &[
            ("simulation.duration_s", Value::Float(2.0)),
            ("initial.velocity_m_s", floats(&[1.5, 0.0, 0.0])),
        ],
    );
    let mut sim = Simulation::new(&sc).unwrap();
    sim.run_to_end().unwrap();
    let p = sim.kinematics().position_m;
    assert!(
        (p.x - 3.0).abs() < 1e-9 && p.y.abs() < 1e-12 && (p.z - 10.0).abs() < 1e-9,
        "{p}"
    );
    // The summary says which way it went.
    let [dx, dy, dz] = sim.summary().final_displacement_m;
    assert!((dx - 3.0).abs() < 1e-9 && dy.abs() < 1e-12 && dz.abs() < 1e-9);
}

/// A start past the divergence limits, or not finite, is the scenario's error.
#[test]
fn an_initial_motion_past_the_limits_or_not_finite_is_refused() {
    let tilted = |deg: [f64; 3]| {
        let attitude = ("initial.attitude_deg", floats(&deg));
        Simulation::new(&scenario("hover", &[attitude])).map(|_| ())
    };
    assert!(tilted([10.0, 0.0, 0.0]).is_ok());
    // Past the default 80° limit.
    let e = tilted([0.0, 85.0, 0.0]).unwrap_err().to_string();
    assert!(
        e.contains(
            "initial.attitude_deg = [0.0, 85.0, 0.0]: the UAV starts past the limits: UAV tilted"
        ),
        "{e}"
    );
    // The paper's equations in Euler angles: a pitch near 90° even under a raised limit.
    let paper = [
        ("simulation.model", s("decoupled")),
        ("simulation.uav_model", s("paper")),
        ("limits.max_tilt_deg", Value::Float(120.0)),
        ("initial.attitude_deg", floats(&[0.0, 89.999, 0.0])),
    ];
    let e = Simulation::new(&scenario("hover", &paper))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("initial.attitude_deg[1] = 89.999: the paper's UAV equations"),
        "{e}"
    );
    let e = tilted([0.0, f64::NAN, 0.0]).unwrap_err().to_string();
    assert!(
        e.contains("initial.attitude_deg[1] = NaN: must be finite"),
        "{e}"
    );
}

/// A given `U` replaces the flight controller's output at the control samples: the trim
/// holds the hover, a roll torque rolls the UAV that way, and `None` hands control back to
/// the controller, which levels it again.
#[test]
fn a_given_control_input_replaces_the_controller() {
    use nalgebra::Vector4;
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(8.0))]);
    let mut sim = Simulation::new(&sc).unwrap();
    sim.step_n(500).unwrap();
    let trim = sim.control_output();
    let p0 = sim.kinematics().position_m;
    sim.set_control_input(Some(trim)).unwrap();
    sim.step_n(1000).unwrap();
    let drift = (sim.kinematics().position_m - p0).amax();
    assert!(drift < 1e-6, "{drift}");
    let torque = trim + Vector4::new(0.0, 0.2, 0.0, 0.0);
    sim.set_control_input(Some(torque)).unwrap();
    // Once the motors have settled (30 ms lag), Euler's equation about x: ω̇_x = U2 / I_xx.
    sim.step_n(300).unwrap();
    let w0 = sim.kinematics().angular_velocity_rad_s.x;
    sim.step_n(200).unwrap();
    let w1 = sim.kinematics().angular_velocity_rad_s.x;
    let ixx = crate::algorithms::test_models::s1000_alone().bodies[0]
        .inertia
        .inertia_com[(0, 0)];
    let (measured, euler) = ((w1 - w0) / 0.2, 0.2 / ixx);
    assert!(
        (measured - euler).abs() < 0.01 * euler,
        "{measured} vs {euler} rad/s²"
    );
    let roll = sim.kinematics().attitude_rad.x;
    assert!(roll > 1f64.to_radians(), "{roll}");
    assert_eq!(sim.control_output(), torque);
    assert_eq!(
        *sim.log().control_u.last().unwrap(),
        <[f64; 4]>::from(torque)
    );
    sim.set_control_input(None).unwrap();
    sim.run_to_end().unwrap();
    let roll = sim.kinematics().attitude_rad.x;
    assert!(roll.abs() < 0.1f64.to_radians(), "{roll}");
    let e = sim
        .set_control_input(Some(Vector4::new(1.0, f64::NAN, 0.0, 0.0)))
        .unwrap_err();
    assert_eq!(e, "U2 = NaN: must be finite");
}

/// Rotor speed commands replace the controller and the allocator: the hover speeds hold
/// the hover, equal speeds with 10 % more thrust than the weight climb at g / 10 (Newton's
/// law with `T = k_f Ω²`, once the motor lag has settled), a command past the top speed
/// is held at it and reported saturated, and `None` hands control back.
#[test]
fn rotor_speed_commands_replace_the_controller_and_the_allocator() {
    use crate::model::STANDARD_GRAVITY_M_S2 as G;
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(20.0))]);
    let mut sim = Simulation::new(&sc).unwrap();
    sim.step_n(500).unwrap();
    let (hover, _) = sim.rotors_now();
    let p0 = sim.kinematics().position_m;
    sim.set_rotor_speed_command(Some(&hover)).unwrap();
    sim.step_n(1000).unwrap();
    let drift = (sim.kinematics().position_m - p0).amax();
    assert!(drift < 1e-6, "{drift}");
    assert_eq!(sim.rotors_now().0, hover);
    // The S1000 alone: 9.0 kg, k_f = 7.2e-5 N/(rad/s)² (assets/vehicles/s1000.toml).
    let (mass, k_f) = (
        crate::algorithms::test_models::s1000_alone().total_mass(),
        7.2e-5,
    );
    let climb = vec![(1.1 * mass * G / (8.0 * k_f)).sqrt(); 8];
    sim.set_rotor_speed_command(Some(&climb)).unwrap();
    sim.step_n(500).unwrap();
    let v0 = sim.kinematics().velocity_m_s.z;
    sim.step_n(200).unwrap();
    let a_z = (sim.kinematics().velocity_m_s.z - v0) / 0.2;
    assert!((a_z - 0.1 * G).abs() < 1e-6 * G, "{a_z} m/s²");
    assert_eq!(sim.allocation_now(), (AllocationCode::Solved, 0));
    assert!((sim.control_output().x - 1.1 * mass * G).abs() < 1e-9 * mass * G);
    sim.set_rotor_speed_command(Some(&[1e4; 8])).unwrap();
    sim.step_n(600).unwrap();
    assert_eq!(sim.allocation_now(), (AllocationCode::Saturated, 8));
    let top = sim.rotors_now().0;
    assert!(
        top.iter().all(|w| (w - 650.0).abs() < 1e-6),
        "{top:?}: the top speed"
    );
    sim.set_rotor_speed_command(None).unwrap();
    sim.run_to_end().unwrap();
    let back = (sim.kinematics().position_m - p0).amax();
    assert!(
        back < 0.05,
        "the controller returns to the set-point: {back} m off"
    );
    let mut refused = |speeds: &[f64]| sim.set_rotor_speed_command(Some(speeds)).unwrap_err();
    assert_eq!(
        refused(&[400.0; 4]),
        "4 rotor speeds given; the vehicle has 8 rotors"
    );
    let mut nan = hover.clone();
    nan[5] = f64::NAN;
    assert_eq!(refused(&nan), "rotor 5: speed NaN rad/s: must be finite");
}

/// Held rotor commands after a rotor failure are reported against the vehicle, whether
/// the allocator (which does not run) was told of the failure or not: the failed rotor at
/// zero, no saturation, the thrust of the other seven.
#[test]
fn rotor_commands_after_a_failure_do_not_depend_on_the_allocator() {
    let held = |informed: bool| {
        let sc = scenario(
            "rotor-failure",
            &[
                ("simulation.duration_s", Value::Float(3.0)),
                ("rotor_failure.allocator_informed", Value::Boolean(informed)),
            ],
        );
        let mut sim = Simulation::new(&sc).unwrap();
        sim.step_n(100).unwrap();
        let (w, _) = sim.rotors_now();
        sim.set_rotor_speed_command(Some(&w)).unwrap();
        sim.step_n(2100).unwrap();
        (sim.allocation_now(), sim.control_output(), w[0])
    };
    let (informed, told) = (held(true), held(false));
    assert_eq!(informed, told);
    let ((code, saturated), u, w) = informed;
    assert_eq!((code, saturated), (AllocationCode::Solved, 0));
    let seven = 7.0 * 7.2e-5 * w * w;
    assert!((u.x - seven).abs() < 1e-9 * seven, "{} vs {seven} N", u.x);
}

/// The CLI's short names of the allocator and compensation are the scenario's too, so a
/// value copies from a command line to a file or to Python (`compensation="both"`).
#[test]
fn the_short_names_of_the_command_line_load() {
    use crate::vehicle::AllocatorChoice;
    let sc = scenario(
        "pick-place",
        &[
            ("allocator", s("pinv")),
            ("simulation.compensation", s("both")),
        ],
    );
    assert_eq!(sc.file.allocator, AllocatorChoice::PseudoInverse);
    assert_eq!(
        sc.file.simulation.compensation,
        Compensation::FeedForwardAndPositionHold
    );
    for (cli, kind) in [
        ("position-hold", Compensation::PositionHold),
        ("feed-forward", Compensation::FeedForward),
    ] {
        let sc = scenario("pick-place", &[("simulation.compensation", s(cli))]);
        assert_eq!(sc.file.simulation.compensation, kind, "{cli}");
    }
    let e = Scenario::builtin("pick-place")
        .unwrap()
        .with_overrides(&[("payload.mass_kg".into(), Value::Float(f64::NAN))]);
    let e = e
        .map(|sc| Simulation::new(&sc).map(|_| ()))
        .unwrap()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("payload.mass_kg = NaN: must be finite, ≥ 0 and under 1e6 kg"),
        "{e}"
    );
}

/// A flight is the same at any heading, turned (the world has no preferred yaw): the
/// decoupled model's arm turns with the UAV too, so its drift turns and its error against
/// the coupled model stays the paper's (its reaction used to stay along world axes).
#[test]
fn every_model_is_the_same_flight_at_any_heading_turned() {
    let drift = |model: &str, yaw_deg: f64| {
        let sc = scenario(
            "pick-place",
            &[
                ("simulation.duration_s", Value::Float(12.0)),
                ("simulation.model", s(model)),
                ("initial.attitude_deg", floats(&[0.0, 0.0, yaw_deg])),
            ],
        );
        let log = run_scenario(&sc).unwrap().log;
        let (p0, p1) = (log.position_m[0], *log.position_m.last().unwrap());
        Vector3::new(p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2])
    };
    for model in ["coupled", "decoupled", "corrected"] {
        let level = drift(model, 0.0);
        assert!(level.norm() > 0.05, "{model}: {level}");
        for yaw_deg in [90.0, -30.0] {
            let turned =
                nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), f64::to_radians(yaw_deg))
                    * level;
            let d = drift(model, yaw_deg);
            assert!(
                (d - turned).amax() < 1e-6,
                "{model} at {yaw_deg}°: {d} vs {turned}"
            );
        }
    }
}

/// The paper's small-angle UAV equations hold at heading 0: a start or a set-point that
/// turns them is refused, as an attitude set-point past the tilt limit is on any model.
#[test]
fn the_paper_equations_refuse_a_heading_and_set_points_are_checked() {
    let paper = |attitude: [f64; 3]| {
        let o = [
            ("simulation.model", s("decoupled")),
            ("simulation.uav_model", s("paper")),
            ("initial.attitude_deg", floats(&attitude)),
        ];
        Simulation::new(&scenario("hover", &o))
    };
    let e = paper([0.0, 0.0, 30.0]).unwrap_err().to_string();
    assert!(
        e.contains("initial.attitude_deg[2] = 30: the paper's UAV equations hold at heading 0"),
        "{e}"
    );
    let mut sim = paper([2.0, 0.0, 0.0]).unwrap();
    let e = sim.set_attitude_setpoint(0.0, 0.0, 0.5).unwrap_err();
    assert!(
        e.starts_with("yaw_rad = 0.5: the paper's UAV equations hold at heading 0"),
        "{e}"
    );
    assert_eq!(sim.set_attitude_setpoint(0.1, -0.1, 0.0), Ok(()));
    let mut sim = Simulation::new(&scenario("hover", &[])).unwrap();
    let e = sim.set_attitude_setpoint(0.0, 1.5, 0.0).unwrap_err();
    assert!(
        e.contains("pitch_rad = 1.5 (85.9°): at or past limits.max_tilt_deg = 80"),
        "{e}"
    );
    let e = sim.set_attitude_setpoint(f64::NAN, 0.0, 0.0).unwrap_err();
    assert_eq!(e, "roll_rad = NaN: must be finite");
    assert_eq!(sim.set_attitude_setpoint(0.0, 0.0, 3.0), Ok(()));
}

/// A sample at an event's time is after the event on every model: the 0.3 kg payload
/// grasped at 5.5 s loads the arm's reaction from the 5.5 s sample on, coupled and
/// decoupled alike (the coupled model's sample there used to be the one before).
#[test]
fn every_model_logs_an_event_at_its_time() {
    let mut jumps = vec![];
    for model in ["coupled", "decoupled", "corrected"] {
        let sc = scenario(
            "pick-place",
            &[
                ("simulation.duration_s", Value::Float(5.6)),
                ("simulation.model", s(model)),
                ("payload.mass_kg", Value::Float(0.3)),
            ],
        );
        let log = run_scenario(&sc).unwrap().log;
        let k = log.time_s.iter().position(|&t| t >= 5.5 - 1e-9).unwrap();
        assert_eq!(log.step[k], 5500);
        let fz = |k: usize| log.reaction_force_n[k][2];
        let before = (fz(k - 1) - fz(k - 2)).abs();
        let at = fz(k) - fz(k - 1);
        assert!(before < 0.05, "{model}: {before}");
        jumps.push(at);
    }
    // The payload's weight, 0.3 kg × g, pulls the arm down from the sample at 5.5 s: on
    // stage A's sliding base all of it; on the mount of the coupled and corrected models
    // (the same wrench) less, as the whole UAV sinks under it.
    let weight = 0.3 * 9.81;
    assert!((jumps[1] + weight).abs() < 0.01 * weight, "{jumps:?}");
    assert!(jumps[0] < -0.5 * weight, "{jumps:?}");
    assert!((jumps[2] - jumps[0]).abs() < 1e-6 * weight, "{jumps:?}");
}

/// An event at the run's end is one the run did not reach: no step sees it, and the last
/// sample is before it.
#[test]
fn an_event_at_the_end_of_the_run_is_not_reached() {
    let f = Value::Float;
    let sc = scenario(
        "rotor-failure",
        &[
            ("simulation.duration_s", f(2.0)),
            ("rotor_failure.at_s", f(2.0)),
        ],
    );
    let mut sim = Simulation::new(&sc).unwrap();
    let summary = sim.run_to_end().unwrap();
    assert!(!summary.events[0].happened, "{:?}", summary.events);
    let one_step_more = scenario(
        "rotor-failure",
        &[
            ("simulation.duration_s", f(2.001)),
            ("rotor_failure.at_s", f(2.0)),
        ],
    );
    assert!(run_scenario(&one_step_more).unwrap().summary.events[0].happened);
}

/// A clone of a simulation mid-run continues bit for bit as the original does, for each
/// model and allocator (the QP allocator's clone builds its own solver), and the two are
/// independent: a new setpoint for the clone leaves the original's run unchanged.
#[test]
fn a_cloned_simulation_is_an_independent_branch() {
    let bits = |sim: &Simulation| {
        let st = sim.state();
        let all = st.q.iter().chain(&st.v).chain(&st.x);
        let state: Vec<u64> = all.map(|x| x.to_bits()).collect();
        (state, serde_json::to_string(sim.log()).unwrap())
    };
    for model in ["coupled", "decoupled", "corrected"] {
        for allocator in ["pseudo_inverse", "qp"] {
            let sc = scenario(
                "pick-place",
                &[
                    ("simulation.duration_s", Value::Float(4.0)),
                    ("simulation.model", s(model)),
                    ("allocator", s(allocator)),
                ],
            );
            let mut original = Simulation::new(&sc).unwrap();
            original.step_n(1500).unwrap();
            let mut branch = original.clone();
            let mut moved = original.clone();
            moved
                .set_position_setpoint(Vector3::new(0.0, 0.0, 10.5))
                .unwrap();
            for sim in [&mut original, &mut branch, &mut moved] {
                sim.run_to_end().unwrap();
            }
            let what = format!("{model}, {allocator}");
            assert_eq!(bits(&branch), bits(&original), "{what}");
            assert_ne!(bits(&moved).0, bits(&original).0, "{what}");
            // And as a run from the start: the branch point leaves no trace.
            let whole = run_scenario(&sc).unwrap();
            let log = |l: &SimLog| serde_json::to_string(l).unwrap();
            assert_eq!(log(&whole.log), bits(&original).1, "{what}");
        }
    }
}

/// A simulation rebuilt from its scenario and inputs is the original bit for bit, and
/// goes on as it does: inputs of every kind, two at one step, one replacing another of
/// its kind; a diverged run replays to its divergence; inputs that do not fit are refused.
#[test]
fn a_simulation_replayed_from_its_inputs_is_the_original() {
    use crate::sim::{Input, TimedInput};
    use nalgebra::Vector4;
    let bits = |sim: &Simulation| {
        let st = sim.state();
        let all = st.q.iter().chain(&st.v).chain(&st.x);
        let state: Vec<u64> = all.map(|x| x.to_bits()).collect();
        (
            state,
            serde_json::to_string(sim.log()).unwrap(),
            sim.step_count(),
        )
    };
    for model in ["coupled", "corrected"] {
        let sc = scenario(
            "pick-place",
            &[
                ("simulation.duration_s", Value::Float(4.0)),
                ("simulation.model", s(model)),
                ("simulation.compensation", s("position_hold")),
            ],
        );
        let mut original = Simulation::new(&sc).unwrap();
        original.step_n(300).unwrap();
        original
            .set_position_setpoint(Vector3::new(0.1, 0.0, 10.0))
            .unwrap();
        original
            .set_position_setpoint(Vector3::new(0.2, 0.0, 10.0))
            .unwrap();
        original.set_attitude_setpoint(0.01, 0.0, 0.0).unwrap();
        original.step_n(400).unwrap();
        let trim = original.control_output();
        original
            .set_control_input(Some(trim + Vector4::new(0.0, 0.0, 0.05, 0.0)))
            .unwrap();
        original.step_n(100).unwrap();
        let (speeds, _) = original.rotors_now();
        original.set_rotor_speed_command(Some(&speeds)).unwrap();
        original.step_n(50).unwrap();
        original.set_control_input(None).unwrap();
        original.step_n(150).unwrap();
        let inputs = original.inputs().to_vec();
        assert_eq!(
            inputs.len(),
            5,
            "{model}: the replaced set-point is not kept"
        );
        assert_eq!(
            inputs[0].input,
            Input::PositionSetpoint(Vector3::new(0.2, 0.0, 10.0))
        );
        let step = original.step_count();
        let mut replayed = Simulation::replayed(&sc, &inputs, step, false).unwrap();
        assert_eq!(bits(&replayed), bits(&original), "{model}");
        assert_eq!(replayed.inputs(), original.inputs());
        for sim in [&mut original, &mut replayed] {
            sim.run_to_end().unwrap();
        }
        assert_eq!(
            bits(&replayed),
            bits(&original),
            "{model}: after both went on"
        );
    }
    // Inputs between control samples (every 2 steps here), too.
    let sc = scenario(
        "pick-place",
        &[("simulation.duration_s", Value::Float(2.0))],
    );
    let mut odd = Simulation::new(&sc).unwrap();
    odd.step_n(37).unwrap();
    odd.set_attitude_setpoint(0.02, 0.0, 0.0).unwrap();
    odd.step_n(101).unwrap();
    let (w, _) = odd.rotors_now();
    odd.set_rotor_speed_command(Some(&w)).unwrap();
    odd.set_rotor_speed_command(Some(&w)).unwrap();
    assert_eq!(odd.inputs().len(), 2, "a repeated command is no new input");
    odd.step_n(55).unwrap();
    let step = odd.step_count();
    let replayed = Simulation::replayed(&sc, odd.inputs(), step, false).unwrap();
    assert_eq!(bits(&replayed), bits(&odd));
    // A run whose state turns NaN diverges without advancing its step count: its replay
    // steps once more to diverge there too. Inputs after a divergence are refused.
    let nan = [
        ("initial.angular_velocity_deg_s", floats(&[1e200, 0.0, 0.0])),
        ("limits.max_tilt_deg", Value::Float(f64::INFINITY)),
        ("limits.max_excursion_m", Value::Float(f64::INFINITY)),
    ];
    let sc_nan = scenario("hover", &nan);
    let mut blown = Simulation::new(&sc_nan).unwrap();
    assert!(blown.step_n(5).is_err() && blown.diverged());
    let e = blown.set_control_input(None).unwrap_err();
    assert!(e.contains("it takes no more inputs"), "{e}");
    let again = Simulation::replayed(&sc_nan, blown.inputs(), blown.step_count(), true).unwrap();
    assert!(again.diverged() && again.step_count() == blown.step_count());
    assert_eq!(again.control_output(), blown.control_output());
    // A run pushed over by a large roll torque diverges; its replay does, at the same step.
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(3.0))]);
    let mut toppled = Simulation::new(&sc).unwrap();
    toppled.step_n(10).unwrap();
    let push = toppled.control_output() + Vector4::new(0.0, 40.0, 0.0, 0.0);
    toppled.set_control_input(Some(push)).unwrap();
    assert!(toppled.run_to_end().is_err() && toppled.diverged());
    let (inputs, step) = (toppled.inputs().to_vec(), toppled.step_count());
    let replayed = Simulation::replayed(&sc, &inputs, step, true).unwrap();
    assert!(replayed.diverged());
    assert_eq!(bits(&replayed), bits(&toppled));
    // Told it did not diverge, or given inputs that do not fit: refused, saying why.
    let refused = |inputs: &[TimedInput], step, diverged| {
        Simulation::replayed(&sc, inputs, step, diverged)
            .unwrap_err()
            .to_string()
    };
    let e = refused(&inputs, step, false);
    assert!(
        e.contains("it ends at step") && e.contains("(diverged), not at step"),
        "{e}"
    );
    let late = [TimedInput {
        step: step + 1,
        input: inputs[0].input.clone(),
    }];
    assert!(refused(&late, step, true).contains("out of order"));
    let bad = [TimedInput {
        step: 0,
        input: Input::RotorSpeeds(Some(vec![1.0; 3])),
    }];
    let e = refused(&bad, 10, false);
    assert!(
        e.contains("input 0 (step 0): 3 rotor speeds given; the vehicle has 8"),
        "{e}"
    );
}

/// A vehicle that cannot lift its load says what the load is made of, naming the payload
/// when there is one (the usual culprit in a sweep).
#[test]
fn a_load_too_heavy_to_lift_names_the_payload() {
    let heavy = scenario("pick-place", &[("payload.mass_kg", Value::Float(20.0))]);
    let e = Simulation::new(&heavy).unwrap_err().to_string();
    assert!(e.contains("is below the weight 297.39 N"), "{e}");
    assert!(
        e.ends_with("(30.315 kg: UAV 9.000 kg, arm 1.315 kg, payload.mass_kg = 20)"),
        "{e}"
    );
    // Without a payload: the UAV and the arm.
    let dir = temp_dir("heavy-rod");
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let urdf = std::fs::read_to_string(format!("{assets}/urdf/arm_1dof.urdf")).unwrap();
    let path = dir.join("heavy_rod.urdf");
    std::fs::write(
        &path,
        urdf.replace(r#"<mass value="1.0"/>"#, r#"<mass value="40.0"/>"#),
    )
    .unwrap();
    let heavy_arm = scenario("swing-1dof", &[("arm", s(path.to_str().unwrap()))]);
    let e = Simulation::new(&heavy_arm).unwrap_err().to_string();
    assert!(
        e.ends_with("(49.000 kg: UAV 9.000 kg, arm 40.000 kg)"),
        "{e}"
    );
}

/// The attitude error is the angle of the rotation between two attitudes: `θ` between
/// `a` and `a ⊗ exp(θ n)` for any `a` and unit `n`, whatever the quaternions' signs.
#[test]
fn attitude_difference_is_the_angle_between_attitudes() {
    use nalgebra::{Unit, UnitQuaternion, Vector3};
    let xyzw = |q: &UnitQuaternion<f64>| [q.i, q.j, q.k, q.w];
    let a = UnitQuaternion::from_euler_angles(0.3, -1.1, 2.5);
    let n = Unit::new_normalize(Vector3::new(0.2, -0.7, 0.4));
    for theta in [0.0, 1e-9, 3.7e-5, 0.2, 1.5, 3.0] {
        let b = a * UnitQuaternion::from_axis_angle(&n, theta);
        let d = compare::attitude_difference_rad(&xyzw(&a), &xyzw(&b));
        assert!(
            (d - theta).abs() <= 1e-15 * (1.0 + theta) + 1e-16,
            "{theta}: {d}"
        );
        let minus_b = xyzw(&b).map(|x| -x);
        assert_eq!(compare::attitude_difference_rad(&xyzw(&a), &minus_b), d);
    }
    assert_eq!(compare::attitude_difference_rad(&xyzw(&a), &xyzw(&a)), 0.0);
}

/// An arm that swings in the x–z plane (the pitch plane) drifts the UAV along x: the
/// lateral (y) and roll errors see nothing, the horizontal and attitude errors see the
/// decoupled model's error (the logs, sample by sample).
#[test]
fn the_horizontal_and_attitude_errors_see_an_arm_out_of_the_paper_plane() {
    let dir = temp_dir("pitch-arm");
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let urdf = std::fs::read_to_string(format!("{assets}/urdf/arm_1dof.urdf")).unwrap();
    let pitching = urdf.replace(r#"<axis xyz="1 0 0"/>"#, r#"<axis xyz="0 1 0"/>"#);
    assert_ne!(pitching, urdf);
    let path = dir.join("pitch_arm.urdf");
    std::fs::write(&path, pitching).unwrap();
    let sc = scenario(
        "swing-1dof",
        &[
            ("arm", s(path.to_str().unwrap())),
            ("simulation.duration_s", Value::Float(6.0)),
        ],
    );
    let c = compare(&sc).unwrap();
    let (a, b) = (
        &c.run(ModelKind::Coupled).log,
        &c.run(ModelKind::Decoupled).log,
    );
    let e = c.error(ModelKind::Decoupled);
    assert!(
        e.max_lateral_error_m < 1e-12 && e.max_roll_error_deg < 1e-9,
        "{e:?}"
    );
    assert_eq!(e.final_lateral_relative_error, None);
    let n = a.len();
    let dx = |k: usize| b.position_m[k][0] - a.position_m[k][0];
    let max_dx = (0..n).map(|k| dx(k).abs()).fold(0.0, f64::max);
    assert!(max_dx > 1e-5, "{max_dx}");
    // y stays at round-off: the horizontal error is the x error.
    assert!(
        (e.max_horizontal_error_m - max_dx).abs() < 1e-12,
        "{e:?} vs {max_dx}"
    );
    assert!((e.final_horizontal_error_m - dx(n - 1).abs()).abs() < 1e-12);
    let drift = c.run(ModelKind::Coupled).summary.final_horizontal_m;
    assert_eq!(
        e.final_horizontal_relative_error,
        Some(e.final_horizontal_error_m / drift)
    );
    // The attitude error is the pitch error, as large as the roll error is small.
    let max_dpitch = (0..n)
        .map(|k| (b.attitude_rad[k][1] - a.attitude_rad[k][1]).abs())
        .fold(0.0, f64::max)
        .to_degrees();
    assert!(max_dpitch > 1e-5, "{max_dpitch}");
    assert!(
        (e.max_attitude_error_deg - max_dpitch).abs() < 1e-3 * max_dpitch,
        "{e:?}"
    );
    // The corrected model removes most of it.
    let corrected = c.error(ModelKind::Corrected);
    assert!(
        corrected.max_horizontal_error_m < 0.1 * e.max_horizontal_error_m,
        "{corrected:?}"
    );
}

/// A ratio of drifts only where the coupled model drifts (1 mm or more): a hover's final
/// offset is round-off, a compensated run's some µm, and "+10 %" of either would be noise.
#[test]
fn the_relative_drift_error_is_none_without_drift() {
    let duration = ("simulation.duration_s", Value::Float(2.0));
    let hover = compare(&scenario("hover", std::slice::from_ref(&duration))).unwrap();
    let held = [(
        "simulation.compensation",
        s("feed_forward_and_position_hold"),
    )];
    let compensated = compare(&scenario("pick-place", &held)).unwrap();
    let drift = compensated
        .run(ModelKind::Coupled)
        .summary
        .final_horizontal_m;
    assert!(0.0 < drift && drift < 1e-3, "{drift}");
    for kind in [ModelKind::Decoupled, ModelKind::Corrected] {
        assert_eq!(hover.error(kind).final_lateral_relative_error, None);
        let e = compensated.error(kind);
        assert_eq!(e.final_lateral_relative_error, None);
        assert_eq!(e.final_horizontal_relative_error, None);
    }
    let swing = compare(&scenario(
        "swing-1dof",
        &[("simulation.duration_s", Value::Float(6.0))],
    ))
    .unwrap();
    let e = swing.error(ModelKind::Decoupled);
    let (c, d) = (
        swing.run(ModelKind::Coupled).summary.final_lateral_m,
        swing.run(ModelKind::Decoupled).summary.final_lateral_m,
    );
    assert_eq!(e.final_lateral_relative_error, Some(d / c - 1.0));
}

/// The summary says how the run was set up: allocator, arm drive as this model ran it
/// (the decoupled models replay the prescribed motion whatever the servo setting), and
/// compensation.
#[test]
fn the_summary_names_the_allocator_the_arm_drive_and_the_compensation() {
    let short = ("simulation.duration_s", Value::Float(0.01));
    let setup = |name: &str, model: &str, drive: &str| {
        let sc = scenario(
            name,
            &[
                short.clone(),
                ("simulation.model", s(model)),
                ("simulation.arm_drive", s(drive)),
                ("simulation.compensation", s("feed_forward")),
            ],
        );
        let summary = run(&sc).0;
        (summary.allocator, summary.arm_drive, summary.compensation)
    };
    let expect = |a: &str, d: &str| (a.to_string(), d.to_string(), "feed_forward".to_string());
    assert_eq!(
        setup("pick-place", "coupled", "servo"),
        expect("pseudo_inverse", "servo")
    );
    assert_eq!(
        setup("pick-place", "coupled", "prescribed"),
        expect("pseudo_inverse", "prescribed")
    );
    assert_eq!(
        setup("pick-place", "decoupled", "servo"),
        expect("pseudo_inverse", "prescribed")
    );
    assert_eq!(
        setup("rotor-failure", "coupled", "prescribed"),
        expect("qp", "none")
    );
}

/// Arm settings on a scenario without an arm were accepted and did nothing; a payload
/// frame that is not there lists those that are.
#[test]
fn arm_settings_without_an_arm_are_refused_and_a_missing_frame_lists_the_frames() {
    let table = |text: &str| Value::Table(toml::from_str(text).unwrap());
    let segments: toml::Table =
        toml::from_str("s = [{ to_deg = [10.0], duration_s = 1.0 }]").unwrap();
    let cases = [
        (
            "initial.joint_positions_deg",
            Value::Array(vec![Value::Float(10.0)]),
        ),
        ("trajectory.segments", segments["s"].clone()),
        ("payload", table("mass_kg = 0.3\nattach_at_s = 1.0")),
        ("simulation.arm_drive", s("servo")),
    ];
    for (key, value) in cases {
        let e = error_of(
            Scenario::builtin("hover")
                .unwrap()
                .with_overrides(&[(key.into(), value)]),
        );
        assert!(e.contains("no arm"), "{key}: {e}");
    }
    let frame = [
        ("payload.mass_kg", Value::Float(0.3)),
        ("payload.frame", s("link1")),
    ];
    let e = error_of(Ok(scenario("pick-place", &frame)));
    assert!(
        e.contains("'link1'")
            && e.contains("(it is a moving link: a payload is held on a frame")
            && e.contains("arm_mount, gripper_tip"),
        "{e}"
    );
    let frame = [frame[0].clone(), ("payload.frame", s("nowhere"))];
    let e = error_of(Ok(scenario("pick-place", &frame)));
    assert!(
        e.contains("'nowhere': no such frame; the frames are"),
        "{e}"
    );
}

#[test]
fn a_name_given_as_a_number_says_so() {
    for (key, value) in [
        ("simulation.model", Value::Integer(3)),
        ("simulation.compensation", Value::Boolean(true)),
    ] {
        let o = [(key.to_string(), value.clone())];
        let e = Scenario::builtin("hover")
            .unwrap()
            .with_overrides(&o)
            .unwrap_err()
            .to_string();
        let expected = format!("'{key}': expected a name (a string in quotes), got {value}");
        assert!(e.contains(&expected), "{e}");
    }
}

/// Another kind of file given as a scenario says what it seems to be.
#[test]
fn a_urdf_or_a_binary_file_given_as_a_scenario_says_what_it_is() {
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/urdf/arm_1dof.urdf"
    );
    let e = Scenario::load(urdf).unwrap_err().to_string();
    assert!(
        e.contains("this is XML (a URDF?)") && e.contains("arm = "),
        "{e}"
    );
    let dir = temp_dir("binary-scenario");
    let binary = dir.join("run.mcap");
    std::fs::write(&binary, b"\x89MCAP0\r\n\xff\xfe").unwrap();
    let e = Scenario::from_file(&binary).unwrap_err().to_string();
    assert!(e.contains("run.mcap") && e.contains("not text"), "{e}");
}

/// `to_toml` writes a scenario that loads the same from any folder: shipped assets as
/// `shipped:…`, the user's files by absolute path (the text as read had paths relative to
/// the shipped scenarios, or to the user's file).
#[test]
fn to_toml_gives_a_scenario_that_loads_the_same_from_any_folder() {
    let elsewhere = temp_dir("to-toml-elsewhere");
    let same = |a: &Scenario, b: &Scenario| {
        let (mut fa, mut fb) = (a.file.clone(), b.file.clone());
        (fa.vehicle, fa.arm, fb.vehicle, fb.arm) = (String::new(), None, String::new(), None);
        assert_eq!(fa, fb);
        assert_eq!(a.vehicle.rotors(), b.vehicle.rotors());
        assert_eq!(a.body_urdf.robot.links.len(), b.body_urdf.robot.links.len());
        let arm_text = |s: &Scenario| s.arm_urdf.as_ref().map(|u| format!("{:?}", u.robot));
        assert_eq!(arm_text(a), arm_text(b));
    };
    let reloaded = |sc: &Scenario, name: &str| {
        let path = elsewhere.join(name);
        std::fs::write(&path, sc.to_toml().unwrap()).unwrap();
        Scenario::from_file(&path).unwrap()
    };
    for name in ["pick-place", "swing-1dof", "hover", "rotor-failure"] {
        let sc = scenario(name, &[("simulation.duration_s", Value::Float(2.0))]);
        let text = sc.to_toml().unwrap();
        assert!(
            text.contains("vehicle = \"shipped:vehicles/s1000.toml\""),
            "{text}"
        );
        same(&sc, &reloaded(&sc, &format!("{name}.toml")));
    }
    // A user's scenario with an arm beside it, written to another folder.
    let mine = temp_dir("to-toml-mine");
    let arm = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/urdf/arm_1dof.urdf"
    );
    std::fs::copy(arm, mine.join("my_arm.urdf")).unwrap();
    let shipped = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/scenarios/swing-1dof.toml"
    ))
    .unwrap();
    let text = shipped
        .replace(
            "\"../vehicles/s1000.toml\"",
            "\"shipped:vehicles/s1000.toml\"",
        )
        .replace("\"../urdf/arm_1dof.urdf\"", "\"my_arm.urdf\"");
    assert!(
        text.contains("my_arm.urdf") && text.contains("shipped:"),
        "{text}"
    );
    std::fs::write(mine.join("mine.toml"), &text).unwrap();
    let sc = Scenario::from_file(mine.join("mine.toml")).unwrap();
    let again = reloaded(&sc, "mine.toml");
    same(&sc, &again);
    let arm_path = again.file.arm.clone().unwrap();
    assert!(std::path::Path::new(&arm_path).is_absolute() && arm_path.ends_with("my_arm.urdf"));
    // A shipped name that is not shipped says so, and is not looked for on disk.
    let o = [("arm".to_string(), s("shipped:urdf/none.urdf"))];
    let e = Scenario::builtin("swing-1dof")
        .unwrap()
        .with_overrides(&o)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no shipped asset 'urdf/none.urdf'"), "{e}");
}

/// A name with a separator is a path, however it normalises: `./hover` was the shipped
/// hover, not the user's file.
#[test]
fn a_path_is_never_taken_for_a_shipped_name() {
    assert_eq!(
        Scenario::load("hover").unwrap().source_name,
        "hover (shipped)"
    );
    for path in ["./hover", "foo/../hover", ".//swing-1dof", "hover.toml"] {
        let e = Scenario::load(path).unwrap_err().to_string();
        assert!(e.contains("cannot read") && e.contains(path), "{path}: {e}");
    }
}

/// The name makes the default output file names, so it must be one plain file-name part.
#[test]
fn a_scenario_name_that_is_not_a_plain_file_name_is_refused() {
    for bad in ["../escaped", "a/b", "", " ", "-x", ".hidden", "tab\tname"] {
        let o = [("name".to_string(), Value::String(bad.into()))];
        let e = Scenario::builtin("hover")
            .unwrap()
            .with_overrides(&o)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("name = ") && e.contains("plain file name"),
            "{bad:?}: {e}"
        );
    }
    let o = [("name".to_string(), s("my hover.v2"))];
    assert!(Scenario::builtin("hover")
        .unwrap()
        .with_overrides(&o)
        .is_ok());
}

/// `allocator = "qp"` is the QP allocator with its defaults, as `"pseudo_inverse"` is
/// the other; a table sets the QP allocator's fields; anything else is named.
#[test]
fn the_allocator_is_chosen_by_name_or_by_table() {
    use crate::vehicle::{AllocatorChoice, QpAllocatorSettings};
    let pinv = scenario("rotor-failure", &[("allocator", s("pseudo_inverse"))]);
    assert_eq!(pinv.file.allocator, AllocatorChoice::PseudoInverse);
    let by_name = scenario("pick-place", &[("allocator", s("qp"))]);
    let defaults = AllocatorChoice::Qp(QpAllocatorSettings::default());
    assert_eq!(by_name.file.allocator, defaults);
    let table: toml::Table = toml::from_str("qp = { max_iterations = 7 }").unwrap();
    let by_table = scenario("pick-place", &[("allocator", Value::Table(table))]);
    let AllocatorChoice::Qp(settings) = &by_table.file.allocator else {
        panic!("{:?}", by_table.file.allocator);
    };
    assert_eq!(settings.max_iterations, 7);
    // What a scenario file says, the same way, and it writes back as it reads.
    let text = toml::to_string(&by_name.file).unwrap();
    assert_eq!(
        crate::sim::ScenarioFile::parse(&text, "t")
            .unwrap()
            .allocator,
        defaults
    );
    let bad = |v: Value| {
        let o = [("allocator".to_string(), v)];
        Scenario::builtin("hover")
            .unwrap()
            .with_overrides(&o)
            .unwrap_err()
            .to_string()
    };
    let e = bad(s("qpp"));
    assert!(
        e.contains("'allocator'") && e.contains("`qpp`") && e.contains("`qp`"),
        "{e}"
    );
    let e = bad(Value::Integer(3));
    assert!(
        e.contains("integer `3`") && e.contains("[allocator.qp] table"),
        "{e}"
    );
    let e = bad(Value::Table(
        toml::from_str("qp = { max_iterationz = 3 }").unwrap(),
    ));
    assert!(e.contains("max_iterationz"), "{e}");
    // None or two allocators in the table: it holds exactly one.
    for text in ["", "qp = {}\nzzz = 1", "qp = {}\npseudo_inverse = {}"] {
        let e = bad(Value::Table(toml::from_str(text).unwrap()));
        assert!(
            e.contains("holds exactly one of `qp = { … }`"),
            "{text:?}: {e}"
        );
    }
    let pinv = Value::Table(toml::from_str("pseudo_inverse = {}").unwrap());
    let o = [("allocator".to_string(), pinv)];
    let sc = Scenario::builtin("hover")
        .unwrap()
        .with_overrides(&o)
        .unwrap();
    assert_eq!(sc.file.allocator, AllocatorChoice::PseudoInverse);
    // It has no settings: one given there is refused, not ignored.
    let e = bad(Value::Table(
        toml::from_str("pseudo_inverse = { foo = 3 }").unwrap(),
    ));
    assert!(e.contains("unknown field `foo`"), "{e}");
}

/// A named allocator (`--allocator`, Python's `allocator=`) comes before the dotted
/// overrides, which refine the QP allocator it names; naming the QP allocator keeps a
/// scenario's QP settings; a dotted override that chooses otherwise is refused.
#[test]
fn a_named_allocator_is_refined_by_qp_settings_and_never_silently_replaced() {
    use crate::sim::{with_named_allocator, NamedAllocator};
    use crate::vehicle::AllocatorChoice;
    let iterations = |sc: &Scenario| match &sc.file.allocator {
        AllocatorChoice::Qp(settings) => Some(settings.max_iterations),
        AllocatorChoice::PseudoInverse => None,
    };
    let apply = |name: &str, named, overrides: Vec<(String, Value)>| {
        let base = Scenario::builtin(name).unwrap();
        let list = with_named_allocator(&base.file.allocator, named, overrides)?;
        base.with_overrides(&list)
    };
    let key = |k: &str, v: Value| vec![(k.to_string(), v)];
    let qp = Some(NamedAllocator::Qp);
    // On the pseudo-inverse pick-and-place: a setting, and a whole QP table.
    let set = apply(
        "pick-place",
        qp,
        key("allocator.qp.max_iterations", Value::Integer(20)),
    );
    assert_eq!(iterations(&set.unwrap()), Some(20));
    let table: Value = toml::from_str("qp = { max_iterations = 7 }").unwrap();
    assert_eq!(
        iterations(&apply("pick-place", qp, key("allocator", table)).unwrap()),
        Some(7)
    );
    // A scenario that already uses the QP allocator keeps its settings.
    let base = apply(
        "rotor-failure",
        None,
        key("allocator.qp.max_iterations", Value::Integer(9)),
    );
    let base = base.unwrap();
    let list = with_named_allocator(&base.file.allocator, qp, vec![]).unwrap();
    assert_eq!(iterations(&base.with_overrides(&list).unwrap()), Some(9));
    // Two different choices: refused, naming the override.
    let pinv = Some(NamedAllocator::PseudoInverse);
    let e = apply(
        "rotor-failure",
        pinv,
        key("allocator.qp.max_iterations", Value::Integer(20)),
    );
    let e = e.unwrap_err().to_string();
    assert!(
        e.contains("'allocator.qp.max_iterations'") && e.contains("pseudo-inverse"),
        "{e}"
    );
    let e = apply("pick-place", qp, key("allocator", s("pseudo_inverse"))).unwrap_err();
    assert!(e.to_string().contains("also named (the QP)"), "{e}");
    // Without a named one, the overrides as they are.
    let plain = apply("pick-place", None, key("allocator", s("pseudo_inverse")));
    assert_eq!(iterations(&plain.unwrap()), None);
}

/// A motor lag RK4 cannot integrate at the step is refused with the limit; one just
/// inside it runs.
#[test]
fn a_motor_lag_too_fast_for_the_step_is_refused() {
    let dir = temp_dir("lag");
    let vehicle = s1000_vehicle_with_body("urdf/s1000_body.urdf");
    let with_lag = |tau: f64| {
        let path = dir.join(format!("lag{tau}.toml"));
        let text = vehicle.replace(
            "time_constant_s = 0.03",
            &format!("time_constant_s = {tau:e}"),
        );
        std::fs::write(&path, text).unwrap();
        let overrides = [
            ("vehicle".to_string(), s(path.to_str().unwrap())),
            ("simulation.duration_s".to_string(), Value::Float(1.0)),
        ];
        Scenario::builtin("hover")
            .unwrap()
            .with_overrides(&overrides)
            .unwrap()
    };
    let (fast, inside) = (with_lag(1e-6), with_lag(4e-4));
    let e = refusal(&fast);
    let named = format!(
        "vehicle '{}': rotor 0's time_constant_s = 1e-6 s (its [[rotors]] entry's or \
         rotor_defaults') is too fast",
        dir.join(format!("lag{}.toml", 1e-6))
            .canonicalize()
            .unwrap()
            .display()
    );
    assert!(e.contains(&named), "{e}");
    assert!(e.contains("at most 2.780e-6 s"), "{e}");
    let (summary, _) = run(&inside);
    assert!(summary.peak_altitude_error_m < 1e-3, "{summary:?}");
}

/// The airframe is one rigid body: a vehicle whose body URDF has a moving joint is
/// refused when the scenario loads (it panicked when the simulation set up its state).
#[test]
fn a_vehicle_body_with_a_moving_joint_is_refused() {
    let dir = temp_dir("jointed");
    let path = dir.join("jointed.toml");
    std::fs::write(&path, s1000_vehicle_with_body("urdf/arm_3dof.urdf")).unwrap();
    let result = Scenario::builtin("hover")
        .unwrap()
        .with_overrides(&[("vehicle".into(), s(path.to_str().unwrap()))]);
    let e = result.unwrap_err().to_string();
    assert!(e.contains("vehicle.body_urdf"), "{e}");
    assert!(e.contains("arm_3dof.urdf"), "{e}");
    assert!(e.contains("must be one rigid body"), "{e}");
    assert!(e.contains("joint 'joint1' is not fixed"), "{e}");
}

/// The shipped S1000 vehicle file with its body URDF at the absolute path of the asset
/// `body`, so that the text works from any folder.
fn s1000_vehicle_with_body(body: &str) -> String {
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let vehicle = std::fs::read_to_string(format!("{assets}/vehicles/s1000.toml")).unwrap();
    let body = std::fs::canonicalize(format!("{assets}/{body}")).unwrap();
    let line = format!("body_urdf = {:?}", body.to_str().unwrap());
    vehicle.replace(&body_urdf_line(&vehicle), &line)
}

/// A new temporary folder for the test `tag` of this process, removed when dropped, so
/// that test runs leave nothing in the system's temporary folder; a failing test's
/// folder is kept, for a look at what it wrote.
pub(super) struct TempDir(std::path::PathBuf);

impl std::ops::Deref for TempDir {
    type Target = std::path::Path;
    fn deref(&self) -> &std::path::Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

pub(super) fn temp_dir(tag: &str) -> TempDir {
    let dir = std::env::temp_dir().join(format!("aeromanip-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    TempDir(dir)
}

/// The `body_urdf = "…"` line of a vehicle file.
fn body_urdf_line(vehicle: &str) -> String {
    vehicle
        .lines()
        .find(|l| l.trim_start().starts_with("body_urdf"))
        .expect("a body_urdf line")
        .to_string()
}

/// When one of the compared runs diverges, the error says which model.
#[test]
fn a_diverged_comparison_names_the_model() {
    let sc = scenario(
        "swing-1dof",
        &[
            ("simulation.duration_s", Value::Float(5.0)),
            ("controller.roll.kp", Value::Float(1e308)),
        ],
    );
    let e = crate::sim::compare::compare(&sc).unwrap_err().to_string();
    assert!(
        e.contains("diverged") && e.contains("coupled model:"),
        "{e}"
    );
}

#[test]
fn an_arm_urdf_with_a_bad_link_is_named_with_the_link() {
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("bad-arm");
    let arm = std::fs::read_to_string(format!("{assets}/urdf/arm_3dof.urdf")).unwrap();
    let good = "<mass value=\"0.34\"/>";
    let at = arm.find("<link name=\"link1\"").unwrap();
    let mass = at + arm[at..].find(good).unwrap();
    let bad = format!(
        "{}<mass value=\"-0.34\"/>{}",
        &arm[..mass],
        &arm[mass + good.len()..]
    );
    std::fs::write(dir.join("bad_arm.urdf"), bad).unwrap();
    let scenario = crate::assets::embedded("scenarios/pick-place.toml")
        .unwrap()
        .replace(
            "../vehicles/s1000.toml",
            &format!("{assets}/vehicles/s1000.toml"),
        )
        .replace("../urdf/arm_3dof.urdf", "bad_arm.urdf");
    std::fs::write(dir.join("bad.toml"), scenario).unwrap();
    let e = error_of(Scenario::from_file(dir.join("bad.toml")));
    assert!(
        e.contains("bad.toml")
            && e.contains("bad_arm.urdf")
            && e.contains("'link1'")
            && e.contains("-0.34"),
        "{e}"
    );
}

#[test]
fn a_diverging_run_stops_with_time_and_place() {
    // Roll gains of the wrong sign: the attitude loop pushes the UAV over.
    let sc = scenario("hover", &[("controller.roll.kp", Value::Float(-200.0))]);
    let mut sim = match Simulation::new(&sc) {
        Ok(sim) => sim,
        Err(e) => {
            // Negative gains are rejected up front, which is fine too: then diverge by
            // an absurd integral gain with a slow controller.
            assert!(e.to_string().contains("roll.kp"), "{e}");
            let sc = scenario(
                "hover",
                &[
                    ("simulation.control_rate_hz", Value::Float(10.0)),
                    ("controller.roll.kp", Value::Float(5000.0)),
                ],
            );
            Simulation::new(&sc).unwrap()
        }
    };
    sim.set_attitude_setpoint(0.01, 0.0, 0.0).unwrap();
    let e = sim.run_to_end().expect_err("should diverge");
    let text = e.to_string();
    assert!(matches!(e, SimError::Diverged { .. }), "{text}");
    assert!(
        text.contains("t = ") && text.contains("roll") && text.contains("position"),
        "{text}"
    );
    // The run stays stopped where it diverged: a further step gives the same divergence
    // and does not move (it used to take one step more each time, raising again).
    let (steps, q) = (sim.step_count(), sim.state().q.clone());
    assert!(sim.diverged());
    for _ in 0..3 {
        let again = sim.step().expect_err("stays diverged").to_string();
        assert!(
            again.starts_with(&text) && again.ends_with("(the run stopped there)"),
            "{again}"
        );
    }
    assert_eq!((sim.step_count(), &sim.state().q), (steps, &q));
}

/// The tilt in a divergence message has one decimal more than the limit is written
/// with, and more until it reads past the limit ("pitch 0.25° (limit 0.25°)" and "roll
/// 2.0° (limit 2°)" did not).
#[test]
fn a_tilt_past_the_limit_reads_past_it() {
    let limit = ("limits.max_tilt_deg", Value::Float(0.25));
    let e = Simulation::new(&scenario("rotor-failure", &[limit]))
        .unwrap()
        .run_to_end()
        .unwrap_err()
        .to_string();
    let read_tilt = |e: &str| {
        let angle = |name: &str| -> f64 {
            let after = e.split(&format!("{name} ")).nth(1).unwrap();
            after.split('°').next().unwrap().parse().unwrap()
        };
        angle("roll").abs().max(angle("pitch").abs())
    };
    let spun = [
        ("limits.max_tilt_deg", Value::Float(2.0)),
        ("initial.angular_velocity_deg_s", floats(&[100.0, 0.0, 0.0])),
    ];
    let two = Simulation::new(&scenario("hover", &spun))
        .unwrap()
        .run_to_end()
        .unwrap_err()
        .to_string();
    assert!(two.contains("(limit 2°") && read_tilt(&two) > 2.0, "{two}");
    assert!(read_tilt(&e) > 0.25, "{e}");
    let angle = |name: &str| -> String {
        let after = e.split(&format!("{name} ")).nth(1).unwrap();
        after.split('°').next().unwrap().to_string()
    };
    let (roll, pitch) = (angle("roll"), angle("pitch"));
    for a in [&roll, &pitch] {
        assert_eq!(a.split_once('.').unwrap().1.len(), 3, "{e}");
    }
    let tilt = roll
        .parse::<f64>()
        .unwrap()
        .abs()
        .max(pitch.parse::<f64>().unwrap().abs());
    assert!(tilt > 0.25, "{e}");
}

/// A top-level key written after a table header, where TOML puts it into that table, is
/// named as one; an unknown key is not.
#[test]
fn a_top_level_key_in_a_table_says_where_it_goes() {
    let file = |key: &str| {
        format!("name = \"x\"\nvehicle = \"shipped:vehicles/s1000.toml\"\n[simulation]\nduration_s = 1.0\n{key} = \"y\"\n")
    };
    let e = ScenarioFile::parse(&file("arm"), "mine")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("unknown field `arm`")
            && e.ends_with("(if this is the scenario's top-level `arm`, write it before the first [table] header: TOML puts a key written after a header into that table)"),
        "{e}"
    );
    for key in ["bogus", "duration_s2"] {
        let e = ScenarioFile::parse(&file(key), "mine")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown field") && !e.contains("top-level"),
            "{e}"
        );
    }
}

/// A diverged run's log ends at the divergence, with the state past the limit, as its
/// summary does: it used to end at the log sample before (what the flight looked like
/// when it failed is what a diverged log is opened for).
#[test]
fn a_diverged_log_ends_at_the_divergence() {
    let limit = ("limits.max_tilt_deg", Value::Float(0.25));
    let mut sim = Simulation::new(&scenario("rotor-failure", &[limit])).unwrap();
    let Err(SimError::Diverged { time_s, .. }) = sim.run_to_end() else {
        panic!("the run should diverge");
    };
    let (log, summary) = (sim.log(), sim.summary());
    // Off the log period, so that the sample is the divergence's own.
    assert_ne!(summary.steps % 10, 0, "{}", summary.steps);
    assert_eq!(
        (*log.time_s.last().unwrap(), summary.duration_s),
        (time_s, time_s)
    );
    assert_eq!(*log.step.last().unwrap(), summary.steps);
    let [roll, pitch, _] = *log.attitude_rad.last().unwrap();
    assert!(roll.abs().max(pitch.abs()).to_degrees() > 0.25);
    assert_eq!(log.position_m.last().unwrap()[1], summary.final_lateral_m);
    assert_eq!(log.rotor_speed_rad_s.len(), log.len() * 8);
    // On the log period (decoupled pick-place diverges at step 1660), the divergence's
    // sample is logged once.
    let decoupled = [
        ("simulation.model", s("decoupled")),
        ("limits.max_tilt_deg", Value::Float(0.01)),
    ];
    let mut sim = Simulation::new(&scenario("pick-place", &decoupled)).unwrap();
    assert!(sim.run_to_end().is_err());
    let steps = &sim.log().step;
    assert_eq!(sim.summary().steps % 10, 0, "{}", sim.summary().steps);
    assert_eq!(*steps.last().unwrap(), sim.summary().steps);
    assert!(steps.windows(2).all(|w| w[1] == w[0] + 10), "{steps:?}");
}

/// A prismatic arm joint takes its positions in metres (`initial.joint_positions`,
/// `to_rad`: the joints' own units); degrees, which became metres × π/180, are refused.
#[test]
fn a_prismatic_arm_moves_in_metres_and_refuses_degrees() {
    let rod = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/urdf/arm_1dof.urdf"
    ))
    .unwrap();
    let slider = rod
        .replace("type=\"revolute\"", "type=\"prismatic\"")
        .replace("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"0 0 1\"/>")
        .replace(
            "lower=\"-1.5707963267948966\" upper=\"1.5707963267948966\"",
            "lower=\"-0.2\" upper=\"0.2\"",
        );
    assert_ne!(slider, rod);
    let dir = temp_dir("prismatic-arm");
    let path = dir.join("slider.urdf");
    std::fs::write(&path, slider).unwrap();
    let arm = ("arm", s(path.to_str().unwrap()));
    let table = |text: &str| Value::Table(toml::from_str(text).unwrap());
    let moves: toml::Table = toml::from_str(
        "s = [{ to_rad = [0.1], duration_s = 2.0 }, { to_rad = [0.0], duration_s = 2.0 }]",
    )
    .unwrap();
    let metres = [
        arm.clone(),
        (
            "initial",
            table("position_m = [0.0, 0.0, 10.0]\njoint_positions = [0.05]"),
        ),
        ("trajectory.segments", moves["s"].clone()),
        ("simulation.duration_s", Value::Float(4.0)),
    ];
    let (_, log) = run(&scenario("swing-1dof", &metres));
    let at = |t: f64| log.joint_position_rad[log.time_s.iter().position(|&x| x >= t).unwrap()];
    assert_eq!(at(0.0), 0.05);
    assert!(
        (at(2.0) - 0.1).abs() < 1e-12 && at(4.0).abs() < 1e-12,
        "{} {}",
        at(2.0),
        at(4.0)
    );
    // Degrees anywhere are refused, naming the field and the joint.
    let e = error_of(Ok(scenario("swing-1dof", std::slice::from_ref(&arm))));
    assert!(
        e.contains("initial.joint_positions_deg: joint 'joint1' is prismatic"),
        "{e}"
    );
    let initial = ("initial.joint_positions", floats(&[0.0]));
    let e = error_of(Ok(scenario("swing-1dof", &[arm.clone(), initial])));
    assert!(
        e.contains("trajectory.segments[0].to_deg: joint 'joint1' is prismatic"),
        "{e}"
    );
    let both = (
        "initial",
        table("joint_positions = [0.0]\njoint_positions_deg = [0.0]"),
    );
    let e = error_of(Ok(scenario("swing-1dof", &[both])));
    assert!(e.contains("both set"), "{e}");
    // Limits are stated in metres for it, not in radians and degrees.
    let mut far = metres.clone();
    let beyond: toml::Table = toml::from_str("s = [{ to_rad = [0.5], duration_s = 2.0 }]").unwrap();
    far[2].1 = beyond["s"].clone();
    let e = error_of(Ok(scenario("swing-1dof", &far)));
    assert!(
        e.contains("joint 'joint1' at 0.500000 m is outside its limits [-0.200000, 0.200000] m"),
        "{e}"
    );
    let fast: toml::Table = toml::from_str("s = [{ to_rad = [0.15], duration_s = 0.01 }]").unwrap();
    far[2].1 = fast["s"].clone();
    let e = error_of(Ok(scenario("swing-1dof", &far)));
    assert!(
        e.contains("m/s, above its velocity limit") && !e.contains("rad"),
        "{e}"
    );
}

#[test]
fn servo_drive_tracks_the_trajectory_and_matches_prescribed_motion() {
    let (prescribed, lp) = run(&scenario("pick-place", &[]));
    let (servo, ls) = run(&scenario(
        "pick-place",
        &[("simulation.arm_drive", s("servo"))],
    ));
    let worst = lp
        .joint_position_rad
        .iter()
        .zip(&ls.joint_position_rad)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        worst.to_degrees() < 0.1,
        "servo tracking error {:.3}°",
        worst.to_degrees()
    );
    let d = (servo.final_lateral_m - prescribed.final_lateral_m).abs();
    assert!(
        d < 0.05 * prescribed.final_lateral_m.abs(),
        "servo {servo:?} vs prescribed {prescribed:?}"
    );
    // Torques respect the URDF effort limits (6, 4, 2 N·m).
    for (k, tau) in ls.joint_torque_n_m.iter().enumerate() {
        assert!(tau.abs() <= [6.0, 4.0, 2.0][k % 3] + 1e-12);
    }
    // The summary's tracking error is taken at the servo's samples, of which the log's
    // are some (each log sample's state is a controller tick's): at least the logged
    // worst, and of its size.
    let peak = servo.peak_servo_error_deg;
    assert!(
        peak >= worst.to_degrees() && peak < 2.0 * worst.to_degrees(),
        "{peak} vs {worst}"
    );
    assert_eq!(servo.servo_saturation_s, 0.0);
    assert_eq!(servo.stop_held_s, 0.0);
    assert_eq!(
        (
            prescribed.peak_servo_error_deg,
            prescribed.servo_saturation_s
        ),
        (0.0, 0.0)
    );
    // A payload past the joints' effort limits: the servo saturates and the arm lags,
    // which the summary says (the run used to end with only a large drift to show).
    let heavy = [
        ("simulation.arm_drive", s("servo")),
        ("payload.mass_kg", Value::Float(5.0)),
    ];
    let (summary, log) = run(&scenario("pick-place", &heavy));
    assert!(summary.servo_saturation_s > 1.0, "{summary:?}");
    assert!(summary.peak_servo_error_deg > 10.0, "{summary:?}");
    let saturated = log
        .joint_torque_n_m
        .iter()
        .enumerate()
        .filter(|(k, t)| t.abs() == [6.0, 4.0, 2.0][k % 3]);
    assert!(saturated.count() > 0);
}

#[test]
fn payload_adds_its_weight_at_grasp_and_removes_it_at_release() {
    let kg = 0.5;
    let sc = scenario(
        "pick-place",
        &[
            ("payload.mass_kg", Value::Float(kg)),
            ("payload.attach_at_s", Value::Float(5.5)),
            ("payload.release_at_s", Value::Float(20.0)),
            ("simulation.duration_s", Value::Float(30.0)),
        ],
    );
    let (_, log) = run(&sc);
    let thrust_at = |t: f64| {
        let k = log.time_s.iter().position(|&x| x >= t).unwrap();
        log.control_u[k][0]
    };
    let (before, held, after) = (thrust_at(5.0), thrust_at(19.5), thrust_at(29.5));
    // The altitude loop's integrator picks the weight up: ±5 % of m g.
    assert!(
        ((held - before) - kg * 9.81).abs() < 0.05 * kg * 9.81,
        "thrust {before} → {held} N"
    );
    assert!(
        (after - before).abs() < 0.05 * kg * 9.81,
        "thrust after release {after} N vs {before} N"
    );
}

/// The altitude loop's command is `m (g + a)` with `a` within ±5 m/s² and `m` the
/// controller's mass, which leaves out a payload: it holds a total weight up to
/// `m (g + 5)`, whatever the rotors could give. Beyond it (pick-place with 6 kg) the UAV
/// sinks, and the summary now says why; it used to end with no warning and no
/// saturation. Within it (3 kg), or with feed-forward, there is no such warning.
#[test]
fn an_altitude_loop_at_its_limit_is_a_warning_naming_the_payload() {
    let with = |kg: f64, compensation: &str| {
        let sc = scenario(
            "pick-place",
            &[
                ("payload.mass_kg", Value::Float(kg)),
                ("simulation.duration_s", Value::Float(15.0)),
                ("simulation.compensation", s(compensation)),
            ],
        );
        let mut sim = Simulation::new(&sc).unwrap();
        let summary = sim.run_to_end().unwrap();
        let m = sim.controller().total_mass_kg();
        let warned: Vec<String> = (summary.warnings.iter())
            .filter(|w| w.starts_with("the altitude loop"))
            .cloned()
            .collect();
        (summary, warned, m)
    };
    let g = 9.81;
    let (summary, warned, m) = with(6.0, "none");
    let total_kg = m + 6.0;
    // Newton: the weight is above the most the loop asks for, so the UAV sinks.
    assert!(total_kg * g > m * (g + 5.0));
    assert!(summary.peak_altitude_error_m > 5.0, "{summary:?}");
    assert_eq!(warned.len(), 1, "{:?}", summary.warnings);
    let bound = format!("{m:.3} kg × (g + 5) = {:.1} N", m * (g + 5.0));
    assert!(
        warned[0].contains(&bound)
            && warned[0].contains("leaves out the payload (6 kg)")
            && warned[0].contains("compensation = \"feed_forward\""),
        "{}",
        warned[0]
    );
    // Within the bound, and with the payload's weight fed forward.
    let (held, warned, m) = with(3.0, "none");
    assert!((m + 3.0) * g < m * (g + 5.0));
    assert!(
        warned.is_empty() && held.peak_altitude_error_m < 0.5,
        "{warned:?}"
    );
    let (fed, warned, _) = with(6.0, "feed_forward");
    assert!(
        warned.is_empty() && fed.peak_altitude_error_m < 0.1,
        "{warned:?}"
    );
}

/// A grasp or a rotor failure scheduled at or after the run's end never happens: the
/// summary says so (it used to be only an unhappened event). One inside the run gives no
/// such warning.
#[test]
fn an_event_past_the_end_of_the_run_is_a_warning() {
    let never = |name: &str, overrides: &[(&str, Value)]| {
        let (summary, _) = run(&scenario(name, overrides));
        let w: Vec<String> = (summary.warnings.iter())
            .filter(|w| w.contains("is not before the run's end"))
            .cloned()
            .collect();
        (w, summary.events)
    };
    let grasp = [
        ("payload.mass_kg", Value::Float(0.2)),
        ("payload.attach_at_s", Value::Float(2.0)),
        ("simulation.duration_s", Value::Float(2.0)),
    ];
    let (w, events) = never("pick-place", &grasp);
    assert_eq!(
        w,
        [
            "payload.attach_at_s = 2 s is not before the run's end (2 s, \
          simulation.duration_s): the payload is never grasped"
        ]
    );
    assert!(!events[0].happened);
    let (w, _) = never(
        "rotor-failure",
        &[("simulation.duration_s", Value::Float(1.5))],
    );
    assert!(w.len() == 1 && w[0].ends_with("no rotor fails"), "{w:?}");
    let (w, events) = never(
        "rotor-failure",
        &[("simulation.duration_s", Value::Float(2.5))],
    );
    assert!(w.is_empty() && events[0].happened, "{w:?}");
}

/// A 0.8 kg carriage on a prismatic joint pointing down, between 0 and 0.3 m, with a 3 N
/// effort limit: a servo arm whose load and stops have closed forms.
const CARRIAGE_URDF: &str = r#"<robot name="prism">
  <link name="rail"/>
  <joint name="slider" type="prismatic">
    <parent link="rail"/><child link="carriage"/><axis xyz="0 0 -1"/>
    <limit lower="0" upper="0.3" effort="3" velocity="0.5"/>
  </joint>
  <link name="carriage">
    <inertial><mass value="0.8"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
  </link>
</robot>"#;

/// A servo arm that cannot hold its load: a 0.8 kg carriage on a prismatic joint
/// (downwards) with a 3 N effort limit against its 7.85 N weight. The servo pushes back
/// at its limit throughout, so the carriage falls onto its stop at the 0.3 m upper limit
/// (it fell on, 194 m in 8 s, before the stops), and rests there pressed in by what the
/// servo cannot carry: `δ = (m g − F) / k`, with the stop's `k = m_eff ω²`, `ω = 2π /
/// (20 dt)`, and the carriage's effective mass with the hovering UAV (9 kg) free,
/// `m_eff = m M / (m + M)` (a force on the joint accelerates carriage and UAV apart).
/// The summary warns of the saturation and of the stop.
#[test]
fn a_servo_arm_past_its_effort_and_position_limits_is_warned_of() {
    let dir = temp_dir("weak-slider");
    let urdf = CARRIAGE_URDF;
    std::fs::write(dir.join("prism.urdf"), urdf).unwrap();
    let moves: toml::Table = toml::from_str(
        "s = [{ to_rad = [0.3], duration_s = 2.0 }, { to_rad = [0.0], duration_s = 2.0 }]",
    )
    .unwrap();
    let table = |text: &str| Value::Table(toml::from_str(text).unwrap());
    let sc = scenario(
        "hover",
        &[
            ("arm", s(dir.join("prism.urdf").to_str().unwrap())),
            (
                "initial",
                table("position_m = [0.0, 0.0, 10.0]\njoint_positions = [0.0]"),
            ),
            ("trajectory.segments", moves["s"].clone()),
            ("simulation.duration_s", Value::Float(8.0)),
            ("simulation.arm_drive", s("servo")),
        ],
    );
    let (summary, log) = run(&sc);
    let (m, uav, g, effort) = (0.8, 9.0, 9.81, 3.0);
    let w = std::f64::consts::TAU / (20.0 * 0.001);
    let pressed = (m * g - effort) / (m * uav / (m + uav) * w * w);
    let x = *log.joint_position_rad.last().unwrap();
    assert!(
        ((x - 0.3) - pressed).abs() < 1e-3 * pressed,
        "{} vs {pressed}",
        x - 0.3
    );
    assert!(
        (summary.peak_servo_error_m - 0.3).abs() < 1e-3,
        "{summary:?}"
    );
    assert_eq!(summary.peak_servo_error_deg, 0.0);
    assert!(summary.servo_saturation_s > 7.9, "{summary:?}");
    // Held from its fall onto the stop (0.31 s) to the end, but for the impact's bounce.
    assert!((7.0..7.7).contains(&summary.stop_held_s), "{summary:?}");
    // Without the stops, it falls on: x = ½ (g − F/m) t² (Newton), 194 m after 8 s.
    let free = sc.with_overrides(&[("servo.joint_stops".into(), Value::Boolean(false))]);
    let (unstopped, free_log) = run(&free.unwrap());
    let fall = 0.5 * (g - effort / m) * 8.0f64.powi(2);
    let x_free = *free_log.joint_position_rad.last().unwrap();
    assert!((x_free - fall).abs() < 0.01 * fall, "{x_free} vs {fall}");
    assert_eq!(unstopped.stop_held_s, 0.0);
    let past = format!(
        "joint 'slider' went past its position limits [0, 0.3] m to {x_free:.4} m at t = \
         8.000 s (at the log samples): nothing stops it there (servo.joint_stops = false)"
    );
    assert!(
        unstopped.warnings.contains(&past),
        "{:?}",
        unstopped.warnings
    );
    // The logged force is the servo's (at its limit), not the stop's.
    let last = *log.joint_torque_n_m.last().unwrap();
    assert!((last.abs() - effort).abs() < 1e-9, "{last}");
    let w = &summary.warnings;
    assert!(
        w.iter().any(|w| w.starts_with(
            "the arm's servo was at a joint's effort limit for 8.000 s in all, first joint 'slider' (3 N)"
        )),
        "{w:?}"
    );
    let stop = w
        .iter()
        .find(|w| w.contains("held by their stops"))
        .expect("a stop warning");
    assert!(
        stop.contains("first joint 'slider' at t = 0.")
            && stop.contains("N, joint 'slider' at 0.3 m: the servo cannot keep the arm"),
        "{stop}"
    );
    // Strong enough, it ends on its lower limit within its tracking error, past it by
    // more than round-off but far less than its range: no warning (it warned of
    // "-0.0000 m").
    std::fs::write(
        dir.join("strong.urdf"),
        urdf.replace(r#"effort="3""#, r#"effort="300""#),
    )
    .unwrap();
    let strong = sc.with_overrides(&[("arm".into(), s(dir.join("strong.urdf").to_str().unwrap()))]);
    let (summary, log) = run(&strong.unwrap());
    let lowest = log
        .joint_position_rad
        .iter()
        .fold(f64::INFINITY, |a, &b| a.min(b));
    assert!(-3e-4 < lowest && lowest < -1e-9, "{lowest}");
    assert!(
        !summary
            .warnings
            .iter()
            .any(|w| w.contains("position limits")),
        "{:?}",
        summary.warnings
    );
    // A servo arm that keeps up warns of neither.
    let sc = scenario("pick-place", &[("simulation.arm_drive", s("servo"))]);
    let (summary, _) = run(&sc);
    assert!(
        !summary
            .warnings
            .iter()
            .any(|w| w.contains("servo") || w.contains("position limits")),
        "{:?}",
        summary.warnings
    );
}

/// Joint torques of the caller's drive a servo arm in place of its servo. The 0.8 kg
/// carriage below the hovering UAV (which starts trimmed for the whole weight): held by
/// a force equal to its weight, it stays where it is (carriage and UAV each in balance);
/// given none, it falls, faster than `g` relative to the UAV (which the lost load
/// accelerates up at `m g / M` at most), onto its stop, and rests pressed in by its whole
/// weight, `δ = m g / (m_eff ω²)`. The inputs replay bit for bit; a prescribed arm, a
/// wrong count or a non-finite torque is refused.
#[test]
fn joint_torque_commands_drive_a_servo_arm() {
    let dir = temp_dir("commanded-slider");
    let urdf = CARRIAGE_URDF.replace(r#"effort="3""#, r#"effort="30""#);
    std::fs::write(dir.join("prism.urdf"), urdf).unwrap();
    let still: toml::Table = toml::from_str("s = [{ to_rad = [0.15], duration_s = 2.0 }]").unwrap();
    let table = |text: &str| Value::Table(toml::from_str(text).unwrap());
    let arm = s(dir.join("prism.urdf").to_str().unwrap());
    let with_drive = |drive: &str| {
        scenario(
            "hover",
            &[
                ("arm", arm.clone()),
                (
                    "initial",
                    table("position_m = [0.0, 0.0, 10.0]\njoint_positions = [0.15]"),
                ),
                ("trajectory.segments", still["s"].clone()),
                ("simulation.duration_s", Value::Float(2.0)),
                ("simulation.arm_drive", s(drive)),
            ],
        )
    };
    let sc = with_drive("servo");
    let (m, uav, g) = (0.8, 9.0, 9.81);
    // Held by its weight (upwards: the joint's axis points down).
    let mut held = Simulation::new(&sc).unwrap();
    held.set_joint_torque_command(Some(&[-m * g])).unwrap();
    held.run_to_end().unwrap();
    let x = held.state().q[7];
    assert!((x - 0.15).abs() < 1e-9, "{x}");
    // Let go: a fall onto the stop at 0.3 m.
    let mut fall = Simulation::new(&sc).unwrap();
    fall.set_joint_torque_command(Some(&[0.0])).unwrap();
    fall.step_n(150).unwrap();
    let (t, fallen) = (0.15, fall.state().q[7] - 0.15);
    let (least, most) = (0.5 * g * t * t, 0.5 * g * (1.0 + m / uav) * t * t);
    assert!(
        least < fallen && fallen < most,
        "{least} < {fallen} < {most}"
    );
    let summary = fall.run_to_end().unwrap();
    let w = std::f64::consts::TAU / (20.0 * 0.001);
    let pressed = m * g / (m * uav / (m + uav) * w * w);
    let x = fall.state().q[7];
    assert!(
        ((x - 0.3) - pressed).abs() < 1e-3 * pressed,
        "{} vs {pressed}",
        x - 0.3
    );
    assert!(summary.stop_held_s > 1.5, "{summary:?}");
    // Asking more than the 30 N effort limit is clamped, and said to be the command's.
    let mut pushed = Simulation::new(&sc).unwrap();
    pushed.set_joint_torque_command(Some(&[-100.0])).unwrap();
    let warnings = pushed.run_to_end().unwrap().warnings;
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("first joint 'slider' (30 N)")
                && w.contains(
                    "the joint torque commands (set_joint_torque_command) asked for more"
                )),
        "{warnings:?}"
    );
    // The inputs, replayed, give the same bits.
    let again = Simulation::replayed(&sc, fall.inputs(), fall.step_count(), false).unwrap();
    assert_eq!(again.state().q[7].to_bits(), x.to_bits());
    // Refused: a prescribed arm, a wrong count, a torque that is not finite, no arm.
    let mut prescribed = Simulation::new(&with_drive("prescribed")).unwrap();
    let e = prescribed
        .set_joint_torque_command(Some(&[0.0]))
        .unwrap_err();
    assert!(e.contains("set simulation.arm_drive = \"servo\""), "{e}");
    let mut sim = Simulation::new(&sc).unwrap();
    let e = sim.set_joint_torque_command(Some(&[0.0, 1.0])).unwrap_err();
    assert_eq!(e, "2 joint torques given, one per arm joint: the arm has 1");
    let e = sim.set_joint_torque_command(Some(&[f64::NAN])).unwrap_err();
    assert_eq!(e, "joint 'slider': torque NaN: must be finite");
    let mut bare = Simulation::new(&scenario("hover", &[])).unwrap();
    let e = bare.set_joint_torque_command(None).unwrap_err();
    assert_eq!(e, "the scenario has no arm");
}

/// A QP allocator that fails (three interior-point iterations, on a heavy UAV that lost
/// a rotor, where the limits bind) hands over to the clipped pseudo-inverse: the summary
/// says so (it showed only as saturation time); enough iterations do not fall back.
#[test]
fn a_qp_allocator_that_falls_back_is_a_warning() {
    let table = |text: &str| Value::Table(toml::from_str(text).unwrap());
    let hard = |iterations: i64| {
        scenario(
            "pick-place",
            &[
                ("simulation.duration_s", Value::Float(9.0)),
                ("payload.mass_kg", Value::Float(5.0)),
                (
                    "allocator",
                    table(&format!("qp = {{ max_iterations = {iterations} }}")),
                ),
                ("rotor_failure", table("rotor = 1\nat_s = 6.0")),
            ],
        )
    };
    let (summary, log) = run(&hard(3));
    let fell_back =
        |status: &crate::sim::AllocationCode| *status == crate::sim::AllocationCode::FellBack;
    let first = log.allocation_status.iter().position(fell_back);
    let first_s = log.time_s[first.expect("a fall-back in the log")];
    let w: Vec<&String> = (summary.warnings.iter())
        .filter(|w| w.starts_with("the QP allocator failed at "))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", summary.warnings);
    // The log samples every 5th control sample: the first fall-back is at most one log
    // period before the first one logged.
    let said = w[0]
        .split("from t = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap();
    let said: f64 = said.parse().unwrap();
    assert!(
        said <= first_s && first_s - said <= 0.01 + 1e-9,
        "{said} vs {first_s}"
    );
    assert!(summary.saturation_s > 0.0, "{summary:?}");
    let (fine, _) = run(&hard(100));
    assert!(
        !fine
            .warnings
            .iter()
            .any(|w| w.starts_with("the QP allocator failed")),
        "{:?}",
        fine.warnings
    );
}

/// The altitude warning is about one stretch at one limit: climbs of 0.8 m, each clamped
/// at +5 m/s² for a fraction of a second, add up past 0.5 s without a warning (each is the
/// limit doing its job), while a 30 m drop held at −5 m/s² warns of the lower limit, not
/// of a payload.
#[test]
fn the_altitude_warning_is_of_one_long_stretch_at_one_limit() {
    let altitude_warnings = |sim: &Simulation| -> Vec<String> {
        (sim.summary().warnings.into_iter())
            .filter(|w| w.starts_with("the altitude loop"))
            .collect()
    };
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(20.0))]);
    let mut sim = Simulation::new(&sc).unwrap();
    let home = Vector3::new(0.0, 0.0, 10.0);
    for k in 0..8 {
        let up = if k % 2 == 0 { 0.8 } else { 0.0 };
        sim.set_position_setpoint(home + Vector3::new(0.0, 0.0, up))
            .unwrap();
        sim.step_n(2000).unwrap();
    }
    // Clamped, U1 = m (g + 5) exactly: at the log samples (every 10 ms), over 0.5 s in all.
    let m = sim.controller().total_mass_kg();
    let top = m * (9.81 + 5.0);
    let log = sim.log();
    let clamped = (log.control_u.iter())
        .filter(|u| (u[0] - top).abs() < 1e-9 * top)
        .count();
    assert!(clamped as f64 * 0.01 > 0.5, "{clamped} samples at {top} N");
    assert!(
        altitude_warnings(&sim).is_empty(),
        "{:?}",
        altitude_warnings(&sim)
    );
    let mut sim = Simulation::new(&sc).unwrap();
    sim.set_position_setpoint(home - Vector3::new(0.0, 0.0, 30.0))
        .unwrap();
    sim.step_n(6000).unwrap();
    let w = altitude_warnings(&sim);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("the altitude loop's command was at its lower limit (-5 m/s²) for ")
            && w[0].contains("from t = 0.000 s")
            && w[0].contains("could not come down as fast as asked"),
        "{}",
        w[0]
    );
}

/// A message's time keeps what three decimals would round away (an RK4 stage's half
/// step) and shows no float noise.
#[test]
fn a_messages_time_is_the_summarys_to_the_nanosecond() {
    for (t, text) in [
        (0.0005, "0.0005"),
        (1.0, "1.000"),
        (0.1 + 0.2, "0.300"),
        (12.3456, "12.3456"),
        (29.9995, "29.9995"),
        (0.0, "0.000"),
    ] {
        assert_eq!(time_text(t), text, "{t}");
    }
    let e = SimError::Diverged {
        time_s: 0.0005,
        reason: "state not finite".into(),
    };
    assert_eq!(
        e.to_string(),
        "simulation diverged at t = 0.0005 s: state not finite"
    );
}

/// Rotors at their speed limits are named, with what to do, whatever else the run did:
/// an airframe of a twentieth of the S1000's inertia under the S1000's gains, controlled
/// at 100 Hz, swings its attitude loops into the rotor limits before the payload is
/// grasped, so no warning blames the payload (one did, through the altitude loop).
#[test]
fn rotors_at_their_limits_are_named_and_not_blamed_on_a_later_payload() {
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("light-airframe");
    let body = std::fs::read_to_string(format!("{assets}/urdf/s1000_body.urdf")).unwrap();
    let light = body.replace(
        r#"ixx="0.40" ixy="0" ixz="0" iyy="0.37" iyz="0" izz="0.65""#,
        r#"ixx="0.01" ixy="0" ixz="0" iyy="0.0095" iyz="0" izz="0.017""#,
    );
    assert_ne!(light, body);
    std::fs::write(dir.join("body.urdf"), light).unwrap();
    let vehicle = std::fs::read_to_string(format!("{assets}/vehicles/s1000.toml")).unwrap();
    let vehicle = vehicle.replace(&body_urdf_line(&vehicle), r#"body_urdf = "body.urdf""#);
    std::fs::write(dir.join("v.toml"), vehicle).unwrap();
    let path = dir.join("v.toml").display().to_string();
    let sc = scenario(
        "pick-place",
        &[
            ("vehicle", s(&path)),
            ("payload.mass_kg", Value::Float(0.2)),
            ("simulation.duration_s", Value::Float(4.0)),
            ("simulation.step_s", Value::Float(0.01)),
            ("simulation.control_rate_hz", Value::Float(100.0)),
            (
                "initial.attitude_deg",
                Value::Array([0.0, 0.0, 10.0].map(Value::Float).to_vec()),
            ),
        ],
    );
    let summary = Simulation::new(&sc).unwrap().run_to_end().unwrap();
    assert!(summary.saturation_s >= 0.5, "{summary:?}");
    let rotors: Vec<&String> = (summary.warnings.iter())
        .filter(|w| w.starts_with("the rotors were at their speed limits"))
        .collect();
    assert_eq!(rotors.len(), 1, "{:?}", summary.warnings);
    let said = format!("for {:.3} s in all, first at t = ", summary.saturation_s);
    assert!(
        rotors[0].contains(&said) && rotors[0].contains("tuned for the S1000"),
        "{}",
        rotors[0]
    );
    assert!(
        !summary.warnings.iter().any(|w| w.contains("payload (")),
        "{:?}",
        summary.warnings
    );
    // Rotors at their limits under a load with little thrust to spare are put down to
    // the thrust (the S1000 was told to retune its own gains): 12 kg with its weight fed
    // forward leaves 11 % of thrust above the weight.
    let heavy = scenario(
        "pick-place",
        &[
            ("payload.mass_kg", Value::Float(12.0)),
            ("simulation.compensation", s("feed_forward")),
        ],
    );
    let mut sim = Simulation::new(&heavy).unwrap();
    assert!(sim.run_to_end().is_err(), "it sinks and diverges");
    let warnings = sim.summary().warnings;
    let thin = "the rotors' most thrust, 243.4 N, is only 11 % above the 218.9 N weight carried";
    assert!(warnings.iter().any(|w| w.contains(thin)), "{warnings:?}");
    assert!(
        !warnings.iter().any(|w| w.contains("tuned for the S1000")),
        "{warnings:?}"
    );
}

/// A failure the other rotors cannot fly, with the allocator told of it, is refused when
/// the simulation is built, naming `rotor_failure` and the way out (it failed mid-run,
/// with the rank message of a vehicle file's mistake); not told, the quadrotor flies on
/// and falls.
#[test]
fn a_failure_three_rotors_cannot_fly_is_refused_before_the_run() {
    let dir = temp_dir("quad-failure");
    let rotor = |x: f64, y: f64, spin: &str| {
        format!("[[rotors]]\nposition_m = [{x}, {y}, 0.0]\nspin = \"{spin}\"\n")
    };
    let quad = [
        "name = \"quad\"\nbody_urdf = \"shipped:urdf/s1000_body.urdf\"\n".to_string(),
        "[rotor_defaults]\nthrust_coefficient = 7.2e-5\ndrag_torque_coefficient = 1.8e-6\n\
         time_constant_s = 0.03\nspeed_min_rad_s = 0.0\nspeed_max_rad_s = 900.0\n\
         inertia_kg_m2 = 1.6e-4\n"
            .to_string(),
        rotor(0.35, -0.35, "ccw"),
        rotor(0.35, 0.35, "cw"),
        rotor(-0.35, 0.35, "ccw"),
        rotor(-0.35, -0.35, "cw"),
    ]
    .concat();
    std::fs::write(dir.join("quad.toml"), quad).unwrap();
    let with_failure = |informed: bool, at_s: f64| {
        let failure =
            format!("f = {{ rotor = 0, at_s = {at_s:?}, allocator_informed = {informed} }}");
        let failure: toml::Table = toml::from_str(&failure).unwrap();
        let vehicle = dir.join("quad.toml").display().to_string();
        scenario(
            "hover",
            &[
                ("vehicle", s(&vehicle)),
                ("simulation.duration_s", Value::Float(3.0)),
                ("rotor_failure", failure["f"].clone()),
            ],
        )
    };
    let e = Simulation::new(&with_failure(true, 1.0))
        .map(drop)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("rotor_failure (rotor 0, allocator_informed = true): the other 3 rotors of 'quad'")
            && e.contains("rank 3 < 4")
            && e.ends_with("set rotor_failure.allocator_informed = false to fly it with the allocator not told"),
        "{e}"
    );
    let mut sim = Simulation::new(&with_failure(false, 1.0)).unwrap();
    let fell = sim.run_to_end().map(drop).unwrap_err().to_string();
    assert!(fell.starts_with("simulation diverged at t = "), "{fell}");
    // A failure after the run's end never happens in it: nothing to refuse.
    assert!(Simulation::new(&with_failure(true, 5.0)).is_ok());
}

/// Settings most likely in the wrong unit run on, each with a warning that names it:
/// joint limits in degrees, a mount in millimetres, a motor lag in milliseconds, an arm
/// in grams (heavier than the UAV); the shipped scenarios give none.
#[test]
fn likely_unit_slips_are_warned_of() {
    let assets = format!("{}/../../assets", env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("unit-slips");
    let urdf = std::fs::read_to_string(format!("{assets}/urdf/arm_1dof.urdf")).unwrap();
    let limits = r#"lower="-1.5707963267948966" upper="1.5707963267948966""#;
    let file = |name: &str, text: String| {
        std::fs::write(dir.join(name), text).unwrap();
        s(dir.join(name).to_str().unwrap())
    };
    let degrees = file(
        "deg.urdf",
        urdf.replace(limits, r#"lower="-90" upper="90""#),
    );
    let heavy = urdf.replace(r#"<mass value="1.0"/>"#, r#"<mass value="10.0"/>"#);
    let heavy = file("heavy.urdf", heavy);
    let vehicle = std::fs::read_to_string(format!("{assets}/vehicles/s1000.toml")).unwrap();
    let vehicle = vehicle
        .replace(
            &body_urdf_line(&vehicle),
            r#"body_urdf = "shipped:urdf/s1000_body.urdf""#,
        )
        .replace("time_constant_s = 0.03", "time_constant_s = 30");
    let slow = file("slow.toml", vehicle);
    let mount = Value::Array([0.0, 0.0, -120.0].map(Value::Float).to_vec());
    let short = ("simulation.duration_s", Value::Float(0.5));
    for (key, value, said) in [
        (
            "arm",
            degrees,
            "joint 'joint1' has limits [-5156.6°, 5156.6°], past a full turn",
        ),
        (
            "mount_xyz_m",
            mount,
            "puts the arm's mount 120.0 m from the UAV's centre of mass",
        ),
        (
            "vehicle",
            slow,
            "rotor 0's time_constant_s = 30 s, a motor lag far beyond",
        ),
        (
            "arm",
            heavy,
            "the arm weighs 10.000 kg, more than the UAV's 9.000 kg",
        ),
    ] {
        let sc = scenario("swing-1dof", &[(key, value), short.clone()]);
        let warnings = Simulation::new(&sc).unwrap().summary().warnings;
        assert!(
            warnings.iter().any(|w| w.contains(said)),
            "{said}: {warnings:?}"
        );
    }
    // A full turn written to four decimals is a turn, not a slip.
    let turn = file(
        "turn.urdf",
        urdf.replace(limits, r#"lower="-6.2832" upper="6.2832""#),
    );
    let sc = scenario("swing-1dof", &[("arm", turn), short]);
    let warnings = Simulation::new(&sc).unwrap().summary().warnings;
    assert!(
        !warnings.iter().any(|w| w.contains("past a full turn")),
        "{warnings:?}"
    );
    for name in crate::assets::scenario_names() {
        let sc = Scenario::builtin(name).unwrap();
        let warnings = Simulation::new(&sc).unwrap().summary().warnings;
        assert!(warnings.is_empty(), "{name}: {warnings:?}");
    }
}

/// `vehicle_overrides` replaces the vehicle file's settings by its own keys, for one
/// scenario: a sweep over a rotor coefficient needs no file per value. A default every
/// rotor overrides is refused (it would change nothing), an unknown key is named with
/// the overrides, and the scenario's TOML keeps them.
#[test]
fn vehicle_overrides_replace_the_vehicle_files_settings() {
    let set = |key: &str, value: Value| {
        Scenario::builtin("hover")
            .unwrap()
            .with_overrides(&[(key.to_string(), value)])
    };
    let slower = set(
        "vehicle_overrides.rotor_defaults.time_constant_s",
        Value::Float(0.05),
    );
    let slower = slower.unwrap();
    assert!(slower
        .vehicle
        .rotors()
        .iter()
        .all(|r| r.time_constant_s == 0.05));
    assert_eq!(
        slower.vehicle.rotors()[0].thrust_coefficient,
        7.2e-5,
        "the others stay"
    );
    let again = Scenario::from_toml_text(&slower.to_toml().unwrap(), "again").unwrap();
    assert_eq!(again.vehicle.rotors()[0].time_constant_s, 0.05);
    let e = error_of(set(
        "vehicle_overrides.rotor_defaults.nope",
        Value::Integer(1),
    ));
    assert!(
        e.contains("with vehicle_overrides") && e.contains("unknown field `nope`"),
        "{e}"
    );
    // By the key the override gave, not a line of the merged text.
    for (key, value, at) in [
        (
            "vehicle_overrides.drag.linar_n_s_m",
            floats(&[1.0, 1.0, 1.0]),
            "at drag.linar_n_s_m: unknown field `linar_n_s_m`, expected `linear_n_s_m` or \
             `quadratic_n_s2_m2`",
        ),
        (
            "vehicle_overrides.rotor_defaults.time_constant_s",
            s("fast"),
            "at rotor_defaults.time_constant_s: invalid type: string \"fast\", expected a \
             number",
        ),
    ] {
        let e = error_of(set(key, value));
        assert!(e.ends_with(at), "{e}");
        assert!(!e.contains("line "), "{e}");
    }
    // An entry of a replaced array of rotors, by its index.
    let rotor = "{ position_m = [0.5, 0.0, 0.0], spin = \"ccw\" }";
    let bad = "{ position_m = [-0.5, 0.0, 0.0], spn = \"cw\" }";
    let rotors = toml_value(&format!("[{rotor}, {bad}]"));
    let e = error_of(set("vehicle_overrides.rotors", rotors));
    assert!(e.contains("at rotors[1].spn: unknown field `spn`"), "{e}");
    // Rotors are an array: a table by index cannot be merged into it.
    let e = error_of(set("vehicle_overrides.rotors.0.spin", s("cw")));
    assert!(
        e.contains("vehicle_overrides.rotors = a table")
            && e.contains("the vehicle file's `rotors` is a TOML array"),
        "{e}"
    );
    let plain = Scenario::builtin("hover").unwrap();
    assert_eq!(
        (plain.vehicle_path(), slower.vehicle_path()),
        (
            "shipped:vehicles/s1000.toml".to_string(),
            "shipped:vehicles/s1000.toml with vehicle_overrides".to_string()
        )
    );
    let dir = temp_dir("vehicle-overrides");
    let vehicle = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/vehicles/s1000.toml"
    ))
    .unwrap();
    let each = vehicle.replace("spin = ", "time_constant_s = 0.02\nspin = ");
    let each = each.replace(
        &body_urdf_line(&each),
        r#"body_urdf = "shipped:urdf/s1000_body.urdf""#,
    );
    std::fs::write(dir.join("each.toml"), each).unwrap();
    let path = s(dir.join("each.toml").to_str().unwrap());
    let own = Scenario::builtin("hover").unwrap().with_overrides(&[
        ("vehicle".to_string(), path),
        (
            "vehicle_overrides.rotor_defaults.time_constant_s".to_string(),
            Value::Float(0.05),
        ),
    ]);
    let e = error_of(own);
    assert!(
        e.contains("vehicle_overrides.rotor_defaults.time_constant_s = 0.05")
            && e.contains("every rotor of the vehicle file sets its own time_constant_s"),
        "{e}"
    );
    // A file wrong by itself is reported as the file says it, at its own line (the
    // merged text is reordered): its first line here.
    std::fs::write(dir.join("wrong.toml"), format!("nope = 1\n{vehicle}")).unwrap();
    let path = s(dir.join("wrong.toml").to_str().unwrap());
    let e = error_of(Scenario::builtin("hover").unwrap().with_overrides(&[
        ("vehicle".to_string(), path),
        (
            "vehicle_overrides.rotor_defaults.time_constant_s".to_string(),
            Value::Float(0.05),
        ),
    ]));
    assert!(
        e.contains("unknown field `nope`")
            && e.contains("line 1")
            && !e.contains("with vehicle_overrides"),
        "{e}"
    );
}

/// `arm_mass_scale` makes the same arm of a denser material: every link's mass and
/// inertia times the factor, the centres of mass where they were, the run bit for bit
/// that of the URDF with those numbers written doubled; the scenario's TOML keeps it. Not finite and positive, or without an arm, it is refused.
#[test]
fn arm_mass_scale_scales_every_arm_links_mass_and_inertia() {
    let model_of = |k: f64| {
        let sc = scenario("pick-place", &[("arm_mass_scale", Value::Float(k))]);
        (crate::sim::assembly::coupled_model(&sc, 0.0).unwrap(), sc)
    };
    let ((one, _), (two, sc)) = (model_of(1.0), model_of(2.0));
    for (a, b) in one.bodies[1..].iter().zip(&two.bodies[1..]) {
        assert_eq!(b.inertia.mass, 2.0 * a.inertia.mass, "{}", b.name);
        assert_eq!(b.inertia.com, a.inertia.com, "{}", b.name);
        assert_eq!(
            b.inertia.inertia_com,
            a.inertia.inertia_com * 2.0,
            "{}",
            b.name
        );
    }
    let arm_kg = one.total_mass() - 9.0;
    assert!((two.total_mass() - (9.0 + 2.0 * arm_kg)).abs() < 1e-12);
    // The same run as the arm's URDF with every mass and inertia written doubled (2x is
    // exact in binary, so the doubled text reads back as 2x bit for bit).
    let dir = temp_dir("doubled-arm");
    let urdf = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/urdf/arm_3dof.urdf"
    ))
    .unwrap();
    let doubled: Vec<String> = (urdf.lines())
        .map(
            |line| match line.contains("<mass ") || line.contains("<inertia ") {
                true => (line.split('"').enumerate())
                    .map(|(k, part)| match (k % 2, part.parse::<f64>()) {
                        (1, Ok(x)) => format!("{}", 2.0 * x),
                        _ => part.to_string(),
                    })
                    .collect::<Vec<_>>()
                    .join("\""),
                false => line.to_string(),
            },
        )
        .collect();
    std::fs::write(dir.join("doubled.urdf"), doubled.join("\n")).unwrap();
    let short = ("simulation.duration_s", Value::Float(3.0));
    let by_text = scenario(
        "pick-place",
        &[
            ("arm", s(dir.join("doubled.urdf").to_str().unwrap())),
            short.clone(),
        ],
    );
    let by_scale = scenario(
        "pick-place",
        &[("arm_mass_scale", Value::Float(2.0)), short.clone()],
    );
    let (text_run, scale_run) = (run(&by_text).0, run(&by_scale).0);
    assert_eq!(
        text_run.final_displacement_m,
        scale_run.final_displacement_m
    );
    // And not the unscaled arm's.
    let unscaled = run(&scenario("pick-place", &[short])).0;
    assert_ne!(text_run.final_displacement_m, unscaled.final_displacement_m);
    let again = Scenario::from_toml_text(&sc.to_toml().unwrap(), "again").unwrap();
    assert_eq!(again.file.arm_mass_scale, 2.0);
    assert!(!Scenario::builtin("pick-place")
        .unwrap()
        .to_toml()
        .unwrap()
        .contains("arm_mass_scale"));
    for bad in [0.0, -1.0, f64::NAN, 1e7] {
        let o = [("arm_mass_scale".to_string(), Value::Float(bad))];
        let e = error_of(Scenario::builtin("pick-place").unwrap().with_overrides(&o));
        assert!(
            e.contains("arm_mass_scale") && e.contains("must be finite, > 0"),
            "{bad}: {e}"
        );
    }
    let bare = scenario("hover", &[("arm_mass_scale", Value::Float(2.0))]);
    let e = Simulation::new(&bare).map(drop).unwrap_err().to_string();
    assert!(
        e.contains("arm_mass_scale is set, but the scenario has no arm"),
        "{e}"
    );
}

#[test]
fn settings_the_other_choices_leave_unused_are_warned_of_and_change_nothing() {
    let short = ("simulation.duration_s", Value::Float(2.0));
    let plain = run(&scenario("swing-1dof", std::slice::from_ref(&short))).0;
    let bits = |r: &RunSummary| (r.final_lateral_m.to_bits(), r.peak_roll_deg.to_bits());
    // Servo gains on a prescribed arm, position gains with the loop open: warned of,
    // each group naming its fields and what leaves them unused, and the run unchanged.
    let unused = run(&scenario(
        "swing-1dof",
        &[
            short.clone(),
            ("servo.bandwidth_rad_s", Value::Float(10.0)),
            ("servo.joint_stops", Value::Boolean(false)),
            ("controller.position_y.kp", Value::Float(1.0)),
        ],
    ))
    .0;
    assert_eq!(bits(&unused), bits(&plain));
    let warned = |r: &RunSummary, text: &str| r.warnings.iter().any(|w| w.contains(text));
    assert!(
        warned(
            &unused,
            "servo.bandwidth_rad_s = 10.0, servo.joint_stops = false are set, but the arm is \
             prescribed"
        ),
        "{:?}",
        unused.warnings
    );
    assert!(
        warned(
            &unused,
            "controller.position_y.kp = 1.0 is set, but the position loop is open"
        ),
        "{:?}",
        unused.warnings
    );
    assert!(!warned(&plain, "is set, but"), "{:?}", plain.warnings);
    // Where they are used, no such warning, and the run changes.
    let servo = run(&scenario(
        "swing-1dof",
        &[
            short.clone(),
            ("simulation.arm_drive", s("servo")),
            ("servo.bandwidth_rad_s", Value::Float(10.0)),
        ],
    ))
    .0;
    assert!(!warned(&servo, "unused") && !warned(&servo, "servo.bandwidth_rad_s"));
    for closed in [
        ("controller.position_loop", Value::Boolean(true)),
        ("simulation.compensation", s("position_hold")),
    ] {
        let gains = ("controller.position_y.kp", Value::Float(1.0));
        let held = run(&scenario("swing-1dof", &[short.clone(), closed, gains])).0;
        assert!(
            !warned(&held, "position loop is open"),
            "{:?}",
            held.warnings
        );
        assert_ne!(bits(&held), bits(&plain));
    }
    // The loops' sample period is not a gain (the control rate sets every loop's).
    let period = ("controller.position_x.sample_period_s", Value::Float(0.002));
    let quiet = run(&scenario("swing-1dof", &[short.clone(), period])).0;
    assert!(!warned(&quiet, "is set, but"), "{:?}", quiet.warnings);
    // A file asking the decoupled model for the servo (an override to it is refused).
    let mut servo_file = scenario("swing-1dof", std::slice::from_ref(&short));
    let file = &mut servo_file.file;
    (file.simulation.model, file.simulation.arm_drive) =
        (ModelKind::Decoupled, super::scenario::ArmDriveKind::Servo);
    file.servo.bandwidth_rad_s = 10.0;
    let text = servo_file.to_toml().unwrap();
    let decoupled = run(&Scenario::from_toml_text(&text, "decoupled servo").unwrap()).0;
    assert!(
        warned(
            &decoupled,
            "simulation.arm_drive = \"servo\", servo.bandwidth_rad_s = 10.0 are set, but the \
             decoupled model replays the arm's prescribed motion"
        ),
        "{:?}",
        decoupled.warnings
    );
    // Without an arm, the arm's settings are refused, each with its value.
    for (overrides, named) in [
        (
            vec![("mount_xyz_m", floats(&[0.0, 0.0, -5.0]))],
            "mount_xyz_m = [0, 0, -5] is",
        ),
        (
            vec![
                ("servo.damping_ratio", Value::Float(0.7)),
                ("servo.joint_stops", Value::Boolean(false)),
            ],
            "servo.damping_ratio = 0.7, servo.joint_stops = false are",
        ),
    ] {
        let bare = scenario("hover", &overrides);
        let e = Simulation::new(&bare).map(drop).unwrap_err().to_string();
        assert!(
            e.contains(&format!("{named} set, but the scenario has no arm")),
            "{e}"
        );
    }
}

#[test]
fn a_joint_driven_past_its_velocity_limit_is_a_warning_naming_what_drove_it() {
    let servo = [
        ("simulation.arm_drive", s("servo")),
        ("simulation.duration_s", Value::Float(4.0)),
    ];
    // Let go (zero torque commands), the 3-DOF arm falls and swings far past its joints'
    // 3 rad/s: the warning gives the fastest a joint went past its limit, as the log has it.
    let sc = scenario("pick-place", &servo);
    let mut free = Simulation::new(&sc).unwrap();
    free.set_joint_torque_command(Some(&[0.0; 3])).unwrap();
    let summary = free.run_to_end().unwrap();
    let log = free.log();
    let nj = log.joint_count();
    let (fastest, joint, time_s) = (log.joint_velocity_rad_s.iter().enumerate())
        .map(|(k, v)| (v.abs(), k % nj, log.time_s[k / nj]))
        .fold((0.0, 0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    let urdf = &sc.arm_urdf.as_ref().unwrap().robot;
    let name = &log.joint_names[joint];
    let limit = urdf
        .joints
        .iter()
        .find(|j| &j.name == name)
        .unwrap()
        .limit
        .velocity;
    assert!(fastest > 2.0 * limit, "{fastest} against {limit}");
    let expected = format!(
        "joint '{}' reached {fastest:.3} rad/s at t = {time_s:.3} s, {:.0} % past its URDF \
         velocity limit {} rad/s (at the log samples): nothing in the simulation bounds a \
         joint's speed (the arm under the joint torque commands)",
        log.joint_names[joint],
        100.0 * (fastest / limit - 1.0),
        super::simulation::number(limit)
    );
    assert!(
        summary.warnings.contains(&expected),
        "{:?}",
        summary.warnings
    );
    // The servo on the shipped trajectory (which peaks within the limits) stays within.
    let tracked = run(&scenario("pick-place", &servo)).0;
    assert!(
        !tracked
            .warnings
            .iter()
            .any(|w| w.contains("velocity limit")),
        "{:?}",
        tracked.warnings
    );
}

/// A constant horizontal push on the level UAV at its centre of mass: no torque, so the
/// attitude loop keeps it level, the altitude loop holds its height, and with the
/// position loop open it accelerates at F / m: x = ½ (F / m) t², in every model.
#[test]
fn an_external_force_on_the_hovering_uav_accelerates_it_at_f_over_m() {
    let (force, duration_s) = (2.0, 2.0);
    for (model, uav) in [
        ("coupled", "nonlinear"),
        ("decoupled", "nonlinear"),
        ("decoupled", "paper"),
    ] {
        let sc = scenario(
            "hover",
            &[
                ("simulation.model", s(model)),
                ("simulation.uav_model", s(uav)),
                ("simulation.duration_s", Value::Float(duration_s)),
            ],
        );
        let mass = sc.body_urdf.total_mass();
        let mut sim = Simulation::new(&sc).unwrap();
        sim.set_external_wrench(Some(([force, 0.0, 0.0], [0.0; 3])))
            .unwrap();
        let summary = sim.run_to_end().unwrap();
        let log = sim.log();
        let x = log.position_m.last().unwrap()[0] - log.position_m[0][0];
        let expected = 0.5 * force / mass * duration_s * duration_s;
        assert!(
            (x / expected - 1.0).abs() < 1e-6,
            "{model}/{uav}: x = {x} m against ½ (F/m) t² = {expected} m"
        );
        let v = summary.final_velocity_m_s[0];
        assert!((v / (force / mass * duration_s) - 1.0).abs() < 1e-6, "{v}");
    }
}

/// The wrench is given in world axes: turned by 90° of heading, a torque about world x is
/// one about −body y, so the UAV headed 90° under world (T, 0, 0) tilts as the UAV headed
/// 0° does under world (0, −T, 0): the same roll and pitch, in both kinds of plant.
#[test]
fn an_external_torque_is_in_world_axes() {
    let torque = 1.5;
    for model in ["coupled", "decoupled"] {
        let tilt = |yaw_deg: f64, torque_world: [f64; 3]| {
            let sc = scenario(
                "hover",
                &[
                    ("simulation.model", s(model)),
                    ("simulation.duration_s", Value::Float(1.0)),
                    ("initial.attitude_deg", floats(&[0.0, 0.0, yaw_deg])),
                ],
            );
            let mut sim = Simulation::new(&sc).unwrap();
            sim.set_external_wrench(Some(([0.0; 3], torque_world)))
                .unwrap();
            sim.run_to_end().unwrap();
            let log = sim.log();
            (log.attitude_rad.iter())
                .map(|a| [a[0], a[1]])
                .collect::<Vec<_>>()
        };
        let (turned, straight) = (
            tilt(90.0, [torque, 0.0, 0.0]),
            tilt(0.0, [0.0, -torque, 0.0]),
        );
        let peak_pitch = straight.iter().map(|a| a[1].abs()).fold(0.0, f64::max);
        assert!(peak_pitch > 1e-3, "{model}: pitched {peak_pitch} rad");
        for (a, b) in turned.iter().zip(&straight) {
            let d = (a[0] - b[0]).abs().max((a[1] - b[1]).abs());
            assert!(
                d < 1e-9 * peak_pitch.max(1.0),
                "{model}: {a:?} against {b:?}"
            );
        }
    }
}

#[test]
fn an_external_wrench_replays_bit_for_bit_is_removed_by_none_and_refuses_nan() {
    let sc = scenario("hover", &[("simulation.duration_s", Value::Float(3.0))]);
    let mut sim = Simulation::new(&sc).unwrap();
    sim.set_external_wrench(Some(([1.0, -0.5, 0.0], [0.0, 0.0, 0.2])))
        .unwrap();
    sim.step_n(1000).unwrap();
    sim.set_external_wrench(None).unwrap();
    let v_released = sim.kinematics().velocity_m_s;
    sim.step_n(1000).unwrap();
    // Without it nothing pushes the UAV sideways (no drag): its horizontal velocity holds.
    let v = sim.kinematics().velocity_m_s;
    assert!((v.x - v_released.x).abs() < 1e-6 && (v.y - v_released.y).abs() < 1e-6);
    assert!(v_released.x > 0.1, "{v_released}");
    let again = Simulation::replayed(&sc, sim.inputs(), sim.step_count(), false).unwrap();
    let bits = |s: &Simulation| {
        let st = s.state();
        (st.q.iter().chain(&st.v).chain(&st.x))
            .map(|x| x.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&again), bits(&sim));
    let e = sim.set_external_wrench(Some(([0.0, f64::NAN, 0.0], [0.0; 3])));
    assert_eq!(
        e.unwrap_err(),
        "external wrench force y (N) = NaN: must be finite and under 1e6 in magnitude"
    );
    let e = sim.set_external_wrench(Some(([1e300, 0.0, 0.0], [0.0; 3])));
    assert!(e
        .unwrap_err()
        .contains("force x (N) = 1e300: must be finite and under 1e6"));
}

/// Headed 90°, the push along world x still moves the UAV along world x (the wrench is
/// turned into body axes, not taken as given in them).
#[test]
fn an_external_force_pushes_along_world_axes_whatever_the_heading() {
    let (force, duration_s) = (2.0, 2.0);
    for model in ["coupled", "decoupled", "corrected"] {
        let sc = scenario(
            "hover",
            &[
                ("simulation.model", s(model)),
                ("simulation.duration_s", Value::Float(duration_s)),
                ("initial.attitude_deg", floats(&[0.0, 0.0, 90.0])),
            ],
        );
        let mass = sc.body_urdf.total_mass();
        let mut sim = Simulation::new(&sc).unwrap();
        sim.set_external_wrench(Some(([force, 0.0, 0.0], [0.0; 3])))
            .unwrap();
        sim.run_to_end().unwrap();
        let (first, last) = (
            sim.log().position_m[0],
            *sim.log().position_m.last().unwrap(),
        );
        let expected = 0.5 * force / mass * duration_s * duration_s;
        assert!(
            (last[0] - first[0] - expected).abs() < 1e-6 * expected,
            "{model}: {last:?}"
        );
        assert!((last[1] - first[1]).abs() < 1e-9, "{model}: {last:?}");
    }
}

/// The arm's reaction on the UAV (logged) is the arm's, the push on the airframe not in
/// it: the corrected model, which finds the mount's wrench from the airframe's own
/// equation, agrees with the coupled one (the arm's RNEA reaction) under a push as without.
#[test]
fn an_external_wrench_is_not_counted_in_the_arms_reaction() {
    let run_pushed = |model: &str| {
        let sc = scenario(
            "pick-place",
            &[
                ("simulation.model", s(model)),
                ("simulation.duration_s", Value::Float(4.0)),
            ],
        );
        let mut sim = Simulation::new(&sc).unwrap();
        sim.set_external_wrench(Some(([3.0, 0.0, -2.0], [0.0, 0.5, 0.0])))
            .unwrap();
        sim.run_to_end().unwrap();
        let log = sim.log();
        (log.reaction_force_n.clone(), log.position_m.clone())
    };
    let ((coupled, path), (corrected, corrected_path)) =
        (run_pushed("coupled"), run_pushed("corrected"));
    let worst = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        (a.iter().zip(b))
            .map(|(a, b)| (Vector3::from(*a) - Vector3::from(*b)).norm())
            .fold(0.0, f64::max)
    };
    // The push (3.6 N) would show whole; the models agree to round-off and RK4's error.
    let (reaction, moved) = (worst(&coupled, &corrected), worst(&path, &corrected_path));
    assert!(reaction < 1e-3, "the reactions differ by {reaction} N");
    assert!(moved < 1e-6, "the paths differ by {moved} m");
    let start = Vector3::from(path[0]);
    assert!(
        (Vector3::from(*path.last().unwrap()) - start).norm() > 0.5,
        "not pushed"
    );
}

/// A disturbance's force, torque, `from_s` and `until_s`.
type Span = ([f64; 3], [f64; 3], f64, Option<f64>);

/// The `[[disturbance]]` tables of `spans`, as an override of the whole array.
fn disturbances(spans: &[Span]) -> Value {
    let table = |(force, torque, from, until): &Span| {
        let mut t = toml::Table::new();
        t.insert("force_n".into(), floats(force));
        t.insert("torque_n_m".into(), floats(torque));
        t.insert("from_s".into(), Value::Float(*from));
        if let Some(until) = until {
            t.insert("until_s".into(), Value::Float(*until));
        }
        Value::Table(t)
    };
    Value::Array(spans.iter().map(table).collect())
}

/// The bits of a log's time series (all but the allocation's).
fn log_bits(log: &SimLog) -> Vec<u64> {
    let rows = [
        &log.position_m,
        &log.velocity_m_s,
        &log.attitude_rad,
        &log.angular_velocity_rad_s,
        &log.reaction_force_n,
        &log.reaction_torque_n_m,
        &log.external_force_n,
        &log.external_torque_n_m,
    ];
    let columns = [
        &log.time_s,
        &log.joint_position_rad,
        &log.joint_velocity_rad_s,
        &log.joint_torque_n_m,
        &log.rotor_speed_rad_s,
        &log.rotor_thrust_n,
    ];
    let values = rows.iter().flat_map(|r| r.as_flattened());
    let values = values.chain(columns.into_iter().flatten());
    let values = values.chain(log.control_u.as_flattened());
    values.map(|x| x.to_bits()).collect()
}

/// The bits of a simulation's state.
fn state_bits(sim: &Simulation) -> Vec<u64> {
    let st = sim.state();
    (st.q.iter().chain(&st.v).chain(&st.x))
        .map(|x| x.to_bits())
        .collect()
}

/// A scenario's disturbances are the external wrench, set and removed at their times: the
/// run is bit for bit the one that calls `set_external_wrench` at those steps, in every
/// model; the log shows each from its first sample on.
#[test]
fn scheduled_disturbances_are_the_external_wrench_set_at_their_times_bit_for_bit() {
    let push = ([2.0, -1.0, 0.5], [0.0, 0.1, 0.0]);
    let wind = ([0.0, 1.0, 0.0], [0.0; 3]);
    for (model, uav) in [
        ("coupled", "nonlinear"),
        ("decoupled", "nonlinear"),
        ("decoupled", "paper"),
        ("corrected", "nonlinear"),
    ] {
        let settings = |extra: &[(&str, Value)]| {
            let mut o = vec![
                ("simulation.model", s(model)),
                ("simulation.uav_model", s(uav)),
                ("simulation.duration_s", Value::Float(3.0)),
            ];
            o.extend_from_slice(extra);
            scenario("pick-place", &o)
        };
        let spans = [
            (push.0, push.1, 1.0, Some(1.5)),
            (wind.0, wind.1, 2.0, None),
        ];
        let scheduled = settings(&[("disturbance", disturbances(&spans))]);
        let mut by_file = Simulation::new(&scheduled).unwrap();
        by_file.run_to_end().unwrap();
        let mut by_hand = Simulation::new(&settings(&[])).unwrap();
        for (steps, wrench) in [(1000, Some(push)), (500, None), (500, Some(wind))] {
            by_hand.step_n(steps).unwrap();
            by_hand.set_external_wrench(wrench).unwrap();
        }
        by_hand.run_to_end().unwrap();
        assert_eq!(state_bits(&by_file), state_bits(&by_hand), "{model}/{uav}");
        let log = by_file.log();
        let at = |t: f64| {
            log.time_s
                .iter()
                .position(|&x| (x - t).abs() < 1e-9)
                .unwrap()
        };
        assert_eq!(log.external_force_n[at(0.99)], [0.0; 3]);
        assert_eq!(log.external_force_n[at(1.0)], push.0, "{model}");
        assert_eq!(log.external_torque_n_m[at(1.49)], push.1, "{model}");
        assert_eq!(log.external_force_n[at(1.5)], [0.0; 3]);
        assert_eq!(log.external_force_n[at(3.0)], wind.0);
        // Set between steps, the wrench shows from the next sample: the one at 1 s was
        // taken before it.
        let hand = by_hand.log();
        assert_eq!(hand.external_force_n[at(1.0)], [0.0; 3]);
        assert_eq!(hand.external_force_n[at(1.01)], push.0);
        let moved = log.position_m[at(3.0)][0] - log.position_m[0][0];
        assert!(
            moved.abs() > 1e-3,
            "{model}/{uav}: the push moved the UAV {moved} m"
        );
    }
}

/// Disturbances at the same step add up, in the file's order after the one set.
#[test]
fn overlapping_disturbances_and_a_set_wrench_add_up() {
    let (a, b, c) = ([1.0, 0.25, 0.0], [0.5, 0.0, -0.125], [0.0, 2.0, 0.0]);
    let spans = [
        (a, [0.0, 0.0, 0.3], 0.0, None),
        (b, [0.0; 3], 0.5, Some(1.0)),
    ];
    let sc = scenario(
        "hover",
        &[
            ("simulation.duration_s", Value::Float(1.0)),
            ("disturbance", disturbances(&spans)),
        ],
    );
    let mut sim = Simulation::new(&sc).unwrap();
    sim.set_external_wrench(Some((c, [0.0; 3]))).unwrap();
    sim.run_to_end().unwrap();
    let log = sim.log();
    let sum = |xs: &[[f64; 3]]| {
        xs.iter()
            .fold([0.0; 3], |s, x| [s[0] + x[0], s[1] + x[1], s[2] + x[2]])
    };
    // Sample 0, taken when the simulation was built, is before the wrench was set.
    assert_eq!(log.external_force_n[0], a);
    assert_eq!(log.external_force_n[1], sum(&[c, a]));
    assert_eq!(log.external_force_n[50], sum(&[c, a, b]));
    assert_eq!(log.external_torque_n_m[50], [0.0, 0.0, 0.3]);
    // The last sample (1 s) is the wrench over the last step, b included.
    assert_eq!(*log.external_force_n.last().unwrap(), sum(&[c, a, b]));
}

/// Each bad `[[disturbance]]` is refused, named by its index and field with the value.
#[test]
fn bad_disturbances_are_refused_by_field() {
    let refused = |span: Span| {
        let good = ([1.0, 0.0, 0.0], [0.0; 3], 0.0, None);
        let sc = scenario("hover", &[("disturbance", disturbances(&[good, span]))]);
        Simulation::new(&sc).err().unwrap().to_string()
    };
    let e = refused(([0.0, f64::NAN, 0.0], [0.0; 3], 0.0, None));
    assert!(
        e.contains("disturbance[1].force_n[1] = NaN: must be finite"),
        "{e}"
    );
    let e = refused(([0.0; 3], [0.0, 0.0, f64::INFINITY], 0.0, None));
    assert!(
        e.contains("disturbance[1].torque_n_m[2] = inf: must be finite"),
        "{e}"
    );
    let e = refused(([0.0; 3], [0.0; 3], -1.0, None));
    assert!(
        e.contains("disturbance[1].from_s = -1: must be a finite time ≥ 0 s"),
        "{e}"
    );
    let e = refused(([0.0; 3], [0.0; 3], 2.0, Some(2.0)));
    assert!(
        e.contains(
            "disturbance[1].until_s = 2 s: not after its start (disturbance[1].from_s = 2 s)"
        ),
        "{e}"
    );
    let e = refused(([0.0; 3], [0.0; 3], 2.0, Some(f64::NAN)));
    assert!(e.contains("disturbance[1].until_s = NaN"), "{e}");
    let sc = scenario("hover", &[]);
    let unknown = [(
        "disturbance".to_string(),
        toml_value("[{ force_n = [1.0, 0.0, 0.0], at_s = 1.0 }]"),
    )];
    let e = sc.with_overrides(&unknown).unwrap_err().to_string();
    assert!(
        e.contains("unknown field `at_s`") && e.contains("from_s"),
        "{e}"
    );
    // A dotted key does not reach into the array.
    let sc = scenario(
        "hover",
        &[("disturbance", toml_value("[{ force_n = [1.0, 0.0, 0.0] }]"))],
    );
    let into = [("disturbance.0.from_s".to_string(), Value::Float(1.0))];
    let e = sc.with_overrides(&into).unwrap_err().to_string();
    assert!(
        e.contains("'disturbance' is [{")
            && e.contains("an entry's field is set by its index, disturbance[0].field"),
        "{e}"
    );
}

/// The TOML value written as `text`.
fn toml_value(text: &str) -> Value {
    toml::from_str::<toml::Table>(&format!("x = {text}")).unwrap()["x"].clone()
}

/// A disturbance the run never applies is warned of, and listed as an event that did not
/// happen; one it applies is listed as happened.
#[test]
fn disturbances_out_of_the_run_are_warned_of_and_listed_as_events() {
    let spans = [
        ([1.0, 0.0, 0.0], [0.0; 3], 0.5, Some(0.6)),
        ([0.0, 1.0, 0.0], [0.0; 3], 2.0, None),
        ([0.0, 0.0, 1.0], [0.0; 3], 0.7, Some(0.7004)),
    ];
    let sc = scenario(
        "hover",
        &[
            ("simulation.duration_s", Value::Float(1.0)),
            ("disturbance", disturbances(&spans)),
        ],
    );
    let (summary, log) = run(&sc);
    let warned = |text: &str| summary.warnings.iter().any(|w| w.contains(text));
    assert!(
        warned("disturbance[1].from_s = 2 s is not before the run's end (1 s, simulation.duration_s): it is never applied"),
        "{:?}",
        summary.warnings
    );
    assert!(
        warned(
            "disturbance[2] (from_s = 0.7 s, until_s = 0.7004 s) starts and ends on the same step"
        ),
        "{:?}",
        summary.warnings
    );
    assert!(!warned("disturbance[0]"), "{:?}", summary.warnings);
    let events: Vec<_> = (summary.events.iter())
        .map(|e| (e.field.as_str(), (e.time_s * 1e9).round() / 1e9, e.happened))
        .collect();
    assert_eq!(
        events,
        [
            ("disturbance[0].from_s", 0.5, true),
            ("disturbance[0].until_s", 0.6, true),
            // disturbance[2], never applied, is no event.
            ("disturbance[1].from_s", 2.0, false),
        ]
    );
    assert_eq!(
        summary.events[0].what,
        "disturbance 0 starts: force (1, 0, 0) N, world axes"
    );
    assert!(log
        .external_force_n
        .iter()
        .all(|f| f[1] == 0.0 && f[2] == 0.0));
}

/// A control rate slow for the attitude loops is warned of, naming the fastest loop, its
/// pole on the airframe and the rate that would do; at 50 Hz (19 rad/s × 0.02 s = 0.38)
/// nothing is said.
#[test]
fn a_control_rate_slow_for_the_attitude_loops_is_warned_of() {
    let at = |rate: f64| {
        let sc = scenario(
            "pick-place",
            &[
                ("simulation.duration_s", Value::Float(0.2)),
                ("simulation.control_rate_hz", Value::Float(rate)),
            ],
        );
        run(&sc).0.warnings
    };
    // The pitch loop on the bare airframe's I_y: the companion-matrix pole checked
    // against the root of the cubic by Newton's method from a guess beyond it.
    let sc = scenario("pick-place", &[]);
    let model = Simulation::new(&sc).unwrap().visual_model().unwrap();
    let i_y = model.bodies[0].inertia.inertia_com[(1, 1)];
    let pitch = &sc.file.controller.pitch;
    let (a, b, c) = (pitch.kd / i_y, pitch.kp / i_y, pitch.ki / i_y);
    let mut s = -100.0;
    for _ in 0..100 {
        s -= (((s + a) * s + b) * s + c) / ((3.0 * s + 2.0 * a) * s + b);
    }
    let expected = format!("the pitch loop's fastest closed-loop pole, {:.1} rad/s", -s);
    let warned = at(25.0);
    let slow: Vec<_> = warned
        .iter()
        .filter(|w| w.contains("control_rate_hz"))
        .collect();
    assert_eq!(slow.len(), 1, "{warned:?}");
    assert!(
        slow[0].starts_with("simulation.control_rate_hz = 25: ") && slow[0].contains(&expected),
        "{} against {expected}",
        slow[0]
    );
    assert!(
        slow[0].contains("per control period of 0.04 s"),
        "{}",
        slow[0]
    );
    // The rate it names is one of whole steps, and quiet.
    assert!(
        slow[0].contains("(38.46154 Hz (26 steps) or faster keeps"),
        "{}",
        slow[0]
    );
    let named = at(38.46154);
    assert!(
        !named.iter().any(|w| w.contains("control_rate_hz")),
        "{named:?}"
    );
    let quiet = at(50.0);
    assert!(
        !quiet.iter().any(|w| w.contains("control_rate_hz")),
        "{quiet:?}"
    );
}

/// A simulation cloned mid-gust, and one replayed from the inputs of a run with both a
/// scheduled and a set wrench, go on bit for bit as the original.
#[test]
fn a_run_with_disturbances_clones_and_replays_bit_for_bit() {
    let spans = [([0.0, 2.0, 0.0], [0.0, 0.0, 0.1], 0.3, Some(0.8))];
    let sc = scenario(
        "pick-place",
        &[
            ("simulation.duration_s", Value::Float(1.2)),
            ("disturbance", disturbances(&spans)),
        ],
    );
    let mut sim = Simulation::new(&sc).unwrap();
    sim.step_n(500).unwrap();
    sim.set_external_wrench(Some(([1.0, 0.0, 0.0], [0.0; 3])))
        .unwrap();
    sim.step_n(100).unwrap();
    let mut twin = sim.clone();
    sim.run_to_end().unwrap();
    twin.run_to_end().unwrap();
    assert_eq!(state_bits(&twin), state_bits(&sim));
    assert_eq!(log_bits(twin.log()), log_bits(sim.log()));
    let again = Simulation::replayed(&sc, sim.inputs(), sim.step_count(), false).unwrap();
    assert_eq!(state_bits(&again), state_bits(&sim));
    assert_eq!(log_bits(again.log()), log_bits(sim.log()));
}

/// `[disturbance]` written with single brackets, or a table given for the array, says
/// what to write.
#[test]
fn a_disturbance_written_as_a_table_says_it_is_an_array_of_tables() {
    let dir = std::env::temp_dir().join("aeromanip-single-header");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("single.toml");
    let text = "name = \"x\"\nvehicle = \"shipped:vehicles/s1000.toml\"\n[simulation]\n\
                duration_s = 1.0\n[disturbance]\nforce_n = [1.0, 0.0, 0.0]\n";
    std::fs::write(&path, text).unwrap();
    let e = load_error(&path);
    assert!(
        e.contains("(disturbance is an array of tables: write its header with double brackets, [[disturbance]], once per entry)"),
        "{e}"
    );
    let table = [(
        "disturbance".to_string(),
        toml_value("{ force_n = [1.0, 0.0, 0.0] }"),
    )];
    let e = scenario("hover", &[])
        .with_overrides(&table)
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected an array here, not a table"), "{e}");
    // A torque alone needs no force.
    let torque = toml_value("[{ torque_n_m = [0.0, 0.0, 0.5] }]");
    let sc = scenario("hover", &[("disturbance", torque)]);
    assert_eq!(sc.file.disturbance[0].force_n, [0.0; 3]);
}

/// An override may index an existing array, as the summary's events name its entries;
/// past its end, or on a scenario without it, it says what there is.
#[test]
fn an_override_indexes_an_array_by_the_events_names() {
    let two = disturbances(&[
        ([1.0, 0.0, 0.0], [0.0; 3], 0.0, None),
        ([0.0, 1.0, 0.0], [0.0; 3], 1.0, None),
    ]);
    let sc = scenario("hover", &[("disturbance", two)]);
    let moved = [("disturbance[1].from_s".to_string(), Value::Float(3.0))];
    let changed = sc.with_overrides(&moved).unwrap();
    assert_eq!(changed.file.disturbance[1].from_s, 3.0);
    assert_eq!(changed.file.disturbance[0], sc.file.disturbance[0]);
    let whole = [(
        "disturbance[0]".to_string(),
        toml_value("{ torque_n_m = [0.0, 0.0, 1.0] }"),
    )];
    // A table for an entry replaces it whole (a move becomes a dwell, not both).
    let replaced = sc.with_overrides(&whole).unwrap();
    assert_eq!(replaced.file.disturbance[0].torque_n_m, [0.0, 0.0, 1.0]);
    assert_eq!(replaced.file.disturbance[0].force_n, [0.0; 3]);
    let dwell = [(
        "trajectory.segments[0]".to_string(),
        toml_value("{ dwell_s = 2.0 }"),
    )];
    let paused = scenario("pick-place", &[]).with_overrides(&dwell).unwrap();
    assert!(Simulation::new(&paused).is_ok());
    let refused = |sc: &Scenario, key: &str| {
        let o = [(key.to_string(), Value::Float(1.0))];
        sc.with_overrides(&o).unwrap_err().to_string()
    };
    let e = refused(&sc, "disturbance[2].from_s");
    assert!(
        e.contains(
            "'disturbance' has 2 entries (disturbance[0] to disturbance[1]): no disturbance[2]"
        ),
        "{e}"
    );
    let e = refused(&scenario("hover", &[]), "disturbance[0].from_s");
    assert!(
        e.contains("the scenario has no 'disturbance' to index"),
        "{e}"
    );
    let e = refused(&sc, "disturbance[x].from_s");
    assert!(e.contains("an index is written name[0], name[1], …"), "{e}");
    // Any array: one entry of the initial position.
    let up = [("initial.position_m[2]".to_string(), Value::Float(12.0))];
    let raised = scenario("hover", &[]).with_overrides(&up).unwrap();
    assert_eq!(raised.file.initial.position_m, [0.0, 0.0, 12.0]);
}

/// A table given for one the scenario has sets the fields it names and keeps the file's
/// others, at any depth, as dotted keys would; arrays in it replace the file's; a table
/// naming another allocator replaces the file's choice.
#[test]
fn a_table_override_merges_into_the_files_table() {
    use crate::vehicle::AllocatorChoice;
    let f = Value::Float;
    let file = scenario(
        "hover",
        &[
            ("simulation.step_s", f(0.0005)),
            ("simulation.compensation", s("position_hold")),
            ("controller.roll.ki", f(600.0)),
        ],
    );
    let set = |key: &str, value: &str| {
        let o = [(key.to_string(), toml_value(value))];
        file.with_overrides(&o).unwrap().file
    };
    let dotted = |key: &str, value: Value| {
        let o = [(key.to_string(), value)];
        file.with_overrides(&o).unwrap().file
    };
    let merged = set("simulation", "{ duration_s = 1.0 }");
    assert_eq!(merged, dotted("simulation.duration_s", f(1.0)));
    assert_eq!(merged.simulation.step_s, 0.0005);
    assert_eq!(merged.simulation.compensation, Compensation::PositionHold);
    let roll = set("controller", "{ roll = { kp = 150.0 } }");
    assert_eq!(roll, dotted("controller.roll.kp", f(150.0)));
    assert_eq!(
        (roll.controller.roll.kp, roll.controller.roll.ki),
        (150.0, 600.0)
    );
    let moved = set("initial", "{ position_m = [1.0, 2.0, 3.0] }");
    assert_eq!(moved.initial.position_m, [1.0, 2.0, 3.0]);
    assert_eq!(
        moved.initial,
        dotted("initial.position_m", floats(&[1.0, 2.0, 3.0])).initial
    );
    // The allocator: the QP's settings merge; another allocator replaces it.
    let qp = scenario(
        "rotor-failure",
        &[("allocator.qp.max_iterations", Value::Integer(7))],
    );
    let set_qp = |value: &str| {
        let o = [("allocator".to_string(), toml_value(value))];
        qp.with_overrides(&o).unwrap().file.allocator
    };
    let AllocatorChoice::Qp(settings) = set_qp("{ qp = { solver_tolerance = 1e-7 } }") else {
        panic!("the QP allocator");
    };
    assert_eq!(
        (settings.max_iterations, settings.solver_tolerance),
        (7, 1e-7)
    );
    assert_eq!(
        set_qp("{ pseudo_inverse = {} }"),
        AllocatorChoice::PseudoInverse
    );
    // A setting in other units replaces the file's: the arm's start in rad over degrees
    // (dotted or in a table), a segment's target likewise; both in one override are
    // refused as both in a file are.
    let swing = scenario("swing-1dof", &[]);
    let rad = |o: &[(&str, &str)]| {
        let o: Vec<_> = o
            .iter()
            .map(|(k, v)| (k.to_string(), toml_value(v)))
            .collect();
        swing.with_overrides(&o)
    };
    for (key, value) in [
        ("initial.joint_positions", "[0.1]"),
        ("initial", "{ joint_positions = [0.1] }"),
    ] {
        let initial = rad(&[(key, value)]).unwrap().file.initial;
        assert_eq!(initial.joint_positions, Some(vec![0.1]), "{key}");
        assert_eq!(initial.joint_positions_deg, None, "{key}");
        assert_eq!(initial.position_m, swing.file.initial.position_m, "{key}");
    }
    let target = rad(&[("trajectory.segments[0].to_rad", "[0.5]")]).unwrap();
    let run_to = |sc: &Scenario| {
        let mut sim = Simulation::new(sc).unwrap();
        sim.step_n(5000).unwrap();
        sim.arm_state().0[0]
    };
    assert_eq!(run_to(&target), 0.5);
    let both = "{ joint_positions = [0.1], joint_positions_deg = [5.0] }";
    let sc = rad(&[("initial", both)]).unwrap();
    let refused = Simulation::new(&sc).map(|_| ()).unwrap_err().to_string();
    assert!(refused.contains("are both set: give one"), "{refused}");
}

/// The hover scenario in a wind along x with drag coefficients (linear, quadratic) on a
/// vehicle of isotropic drag, run for `duration` s under `model` (and the paper's UAV
/// equations when `paper`), with `extra` overrides; its log.
fn windy_hover(
    (linear, quadratic): (f64, f64),
    wind: f64,
    model: &str,
    paper: bool,
    duration: f64,
    extra: &[(&str, Value)],
) -> (RunSummary, SimLog) {
    let drag = format!(
        "{{ drag = {{ linear_n_s_m = [{linear:?}, {linear:?}, {linear:?}], quadratic_n_s2_m2 = \
         [{quadratic:?}, {quadratic:?}, {quadratic:?}] }} }}"
    );
    let mut overrides = vec![
        ("vehicle_overrides", toml_value(&drag)),
        ("wind.velocity_m_s", floats(&[wind, 0.0, 0.0])),
        ("simulation.duration_s", Value::Float(duration)),
        ("simulation.model", s(model)),
        (
            "simulation.uav_model",
            s(if paper { "paper" } else { "nonlinear" }),
        ),
    ];
    overrides.extend(extra.iter().cloned());
    run(&scenario("hover", &overrides))
}

/// A level UAV holding its altitude in a wind along x (no torque: the drag acts at the
/// S1000's centre of mass) is carried along as `m v̇ = −(k + c |u|) u`, `u = v − w`: with
/// linear drag `v = w (1 − e^{−k t / m})`, with quadratic `v = w − w / (1 + c w t / m)`,
/// in every model; still air with drag, or a wind without it, moves nothing.
#[test]
fn a_wind_carries_the_uav_as_its_drag_says() {
    let m: f64 = 9.0; // the S1000 airframe, kg
    let (w, t): (f64, f64) = (4.0, 3.0);
    let cases: [((f64, f64), f64); 2] = [
        ((0.6, 0.0), w * (1.0 - (-0.6 * t / m).exp())),
        ((0.0, 0.2), w - w / (1.0 + 0.2 * w * t / m)),
    ];
    for (drag, expected) in cases {
        for (model, paper) in [
            ("coupled", false),
            ("decoupled", false),
            ("decoupled", true),
        ] {
            let (_, log) = windy_hover(drag, w, model, paper, t, &[]);
            let v = log.velocity_m_s.last().unwrap();
            assert!(
                (v[0] - expected).abs() < 1e-9 * expected,
                "{model} (paper {paper}), drag {drag:?}: v_x {} against {expected}",
                v[0]
            );
            assert!(v[1].abs() < 1e-12 && v[2].abs() < 1e-9, "{model}: {v:?}");
            // The log's drag at each sample: −(k + c |u|) u, level (body axes are world's).
            for (f, v) in log.drag_force_n.iter().zip(&log.velocity_m_s) {
                let u = v[0] - w;
                let want = -(drag.0 + drag.1 * u.abs()) * u;
                assert!(
                    (f[0] - want).abs() < 1e-12 && f[1].abs() < 1e-12,
                    "{model}: {f:?}"
                );
            }
        }
    }
    let still = windy_hover((0.6, 0.2), 0.0, "coupled", false, 1.0, &[]).1;
    assert!(still.velocity_m_s.iter().flatten().all(|x| x.abs() < 1e-12));
    // A wind on an airframe without drag: nothing moves, and a warning says why.
    let sc = scenario(
        "hover",
        &[
            ("wind.velocity_m_s", floats(&[4.0, 0.0, 0.0])),
            ("simulation.duration_s", Value::Float(1.0)),
        ],
    );
    let (summary, log) = run(&sc);
    assert!(log.velocity_m_s.iter().flatten().all(|x| x.abs() < 1e-12));
    assert!(
        summary
            .warnings
            .iter()
            .any(|w| w.starts_with("wind.velocity_m_s set, but vehicle 'DJI S1000' has no drag")),
        "{:?}",
        summary.warnings
    );
}

/// Drag in body axes: a UAV heading 90° (body x along world y) in a wind along world x
/// feels its body-y coefficient: `v_x = w (1 − e^{−k_y t / m})`, in both nonlinear UAV
/// equations.
#[test]
fn the_drag_acts_in_body_axes() {
    let (w, t, m, ky): (f64, f64, f64, f64) = (4.0, 5.0, 9.0, 1.2);
    for model in ["coupled", "decoupled"] {
        let sc = scenario(
            "hover",
            &[
                (
                    "vehicle_overrides",
                    toml_value("{ drag = { linear_n_s_m = [0.3, 1.2, 0.5] } }"),
                ),
                ("wind.velocity_m_s", floats(&[w, 0.0, 0.0])),
                ("initial.attitude_deg", floats(&[0.0, 0.0, 90.0])),
                ("simulation.duration_s", Value::Float(t)),
                ("simulation.model", s(model)),
            ],
        );
        let v = run(&sc).1.velocity_m_s.last().copied().unwrap();
        let expected = w * (1.0 - (-ky * t / m).exp());
        assert!(
            (v[0] - expected).abs() < 1e-9 * expected,
            "{model}: {v:?} against {expected}"
        );
        assert!(v[1].abs() < 1e-9, "{model}: {v:?}");
    }
}

/// Holding its position in a steady wind, the UAV leans into it until its thrust's
/// horizontal part meets the drag: `tan θ = k w / (m g)` (isotropic drag, so the
/// airspeed's force is `−k u` in any axes).
#[test]
fn holding_position_in_a_wind_leans_as_the_drag_asks() {
    let (k, w, m, g) = (0.5, 5.0, 9.0, 9.81);
    let hold = [("simulation.compensation", s("position_hold"))];
    let (summary, log) = windy_hover((k, 0.0), w, "coupled", false, 40.0, &hold);
    let pitch = log.attitude_rad.last().unwrap()[1];
    // Into the wind, which blows towards +x: its thrust tilts towards −x, a negative
    // pitch.
    let expected = -(k * w / (m * g)).atan();
    assert!(
        (pitch - expected).abs() < 1e-4 * expected.abs(),
        "pitch {} against {expected}",
        pitch
    );
    let v = log.velocity_m_s.last().unwrap();
    assert!(
        v.iter().all(|x| x.abs() < 1e-4),
        "{v:?}, {:?}",
        summary.warnings
    );
}

/// Bad drag and wind values are refused, naming the field and the value.
#[test]
fn bad_drag_and_wind_are_refused_with_the_field() {
    let refused = |overrides: &[(&str, Value)]| {
        let o: Vec<_> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        match Scenario::builtin("hover").unwrap().with_overrides(&o) {
            Err(e) => e.to_string(),
            Ok(sc) => Simulation::new(&sc).map(|_| ()).unwrap_err().to_string(),
        }
    };
    let e = refused(&[(
        "vehicle_overrides",
        toml_value("{ drag = { linear_n_s_m = [0.1, -0.2, 0.0] } }"),
    )]);
    assert!(
        e.contains("drag.linear_n_s_m[1] = -0.2: must be finite, ≥ 0"),
        "{e}"
    );
    let e = refused(&[("wind.velocity_m_s", floats(&[0.0, f64::NAN, 0.0]))]);
    assert!(
        e.contains("wind.velocity_m_s[1] = NaN m/s: must be finite"),
        "{e}"
    );
    let e = refused(&[("wind.velocity_m_s", floats(&[2000.0, 0.0, 0.0]))]);
    assert!(e.contains("wind.velocity_m_s[0] = 2000 m/s"), "{e}");
    let e = refused(&[("wind", toml_value("{ speed_m_s = 3.0 }"))]);
    assert!(e.contains("unknown field `speed_m_s`"), "{e}");
    // A drag RK4 cannot follow at the step (it diverged a few steps in, blaming the
    // excursion); the quadratic part counts at the wind's speed.
    let stiff = |drag: &str, wind: f64| {
        refused(&[
            ("vehicle_overrides", toml_value(drag)),
            ("wind.velocity_m_s", floats(&[wind, 0.0, 0.0])),
        ])
    };
    let e = stiff("{ drag = { linear_n_s_m = [50000.0, 0.0, 0.0] } }", 0.0);
    assert!(
        e.contains(
            "drag.linear_n_s_m[0] = 50000 and drag.quadratic_n_s2_m2[0] = 0 in a 0 m/s \
                    wind slow the 9 kg airframe at 5555.556 /s, too fast for simulation.step_s"
        ),
        "{e}"
    );
    let e = stiff(
        "{ drag = { quadratic_n_s2_m2 = [0.0, 2000.0, 0.0] } }",
        10.0,
    );
    assert!(
        e.contains("drag.quadratic_n_s2_m2[1] = 2000 in a 10 m/s wind"),
        "{e}"
    );
    let fine = [
        (
            "vehicle_overrides",
            toml_value("{ drag = { linear_n_s_m = [20000.0, 0.0, 0.0] } }"),
        ),
        ("simulation.duration_s", Value::Float(0.1)),
    ];
    assert!(run(&scenario("hover", &fine))
        .1
        .velocity_m_s
        .iter()
        .flatten()
        .all(|x| x.abs() < 1e-9));
}

/// The peak tilt is the angle between the body's z axis and the world's: at the start,
/// `acos(cos roll · cos pitch)` of the initial attitude, in the multibody and the paper's
/// UAV equations; with roll alone, the roll.
#[test]
fn the_peak_tilt_is_roll_and_pitch_together() {
    let at_start = |attitude: [f64; 3], model: &str| {
        let sc = scenario(
            "hover",
            &[
                ("initial.attitude_deg", floats(&attitude)),
                ("simulation.model", s(model)),
                ("simulation.uav_model", s("paper")),
            ],
        );
        Simulation::new(&sc).unwrap().summary()
    };
    let (r, p) = (3f64.to_radians(), 4f64.to_radians());
    let tilt = (r.cos() * p.cos()).acos().to_degrees();
    for model in ["coupled", "decoupled"] {
        let summary = at_start([3.0, 4.0, 0.0], model);
        assert!(
            (summary.peak_tilt_deg - tilt).abs() < 1e-12,
            "{model}: {summary:?}"
        );
        assert!(summary.peak_tilt_deg > summary.peak_pitch_deg.max(summary.peak_roll_deg));
        let rolled = at_start([3.0, 0.0, 0.0], model).peak_tilt_deg;
        assert!((rolled - 3.0).abs() < 1e-12, "{model}: {rolled}");
    }
    // The heading does not tilt (the multibody UAV turns; the paper's holds heading 0).
    let turned = at_start([3.0, 4.0, 20.0], "coupled").peak_tilt_deg;
    assert!((turned - tilt).abs() < 1e-12, "{turned}");
    // Over a run: at least the start's, and the level flight's none.
    let (summary, _) = run(&scenario(
        "hover",
        &[
            ("initial.attitude_deg", floats(&[3.0, 4.0, 0.0])),
            ("simulation.duration_s", Value::Float(2.0)),
        ],
    ));
    assert!(summary.peak_tilt_deg >= tilt - 1e-12, "{summary:?}");
    let level = run(&scenario(
        "hover",
        &[("simulation.duration_s", Value::Float(1.0))],
    ));
    assert!(level.0.peak_tilt_deg < 1e-6, "{:?}", level.0);
}

/// A push the altitude loop cannot answer is named as the cause of its saturation, and
/// one lasting to the end as what kept the UAV moving (they were put down to a payload
/// let go and a run too short).
#[test]
fn warnings_name_the_disturbance_that_caused_them() {
    let warnings = |until_s: Option<f64>, duration: f64| {
        let push = [0.0, 0.0, 1e5];
        let sc = scenario(
            "hover",
            &[
                ("simulation.duration_s", Value::Float(duration)),
                ("limits.max_excursion_m", Value::Float(f64::INFINITY)),
                (
                    "disturbance",
                    disturbances(&[(push, [0.0; 3], 0.1, until_s)]),
                ),
            ],
        );
        run(&sc).0.warnings
    };
    let ongoing = warnings(None, 2.0);
    let pushed = "disturbance[0] was pushing the UAV then, with force (0, 0, 100000) N (world \
                  axes): more than the loop's limits let it answer; else";
    assert!(ongoing.iter().any(|w| w.contains(pushed)), "{ongoing:?}");
    let at_end = "a [[disturbance]] was still pushing it at the end";
    assert!(ongoing.iter().any(|w| w.contains(at_end)), "{ongoing:?}");
    // Ended before the end: still the cause of the saturation, not of the motion at the end.
    let ended = warnings(Some(0.5), 2.0);
    assert!(ended.iter().any(|w| w.contains(pushed)), "{ended:?}");
    assert!(ended.iter().all(|w| !w.contains(at_end)), "{ended:?}");
    // A sideways push is not why a UAV too heavy to hold falls: the payload is named.
    let sideways = disturbances(&[([0.5, 0.0, 0.0], [0.0; 3], 5.5, None)]);
    let heavy = scenario(
        "pick-place",
        &[
            ("payload.mass_kg", Value::Float(8.0)),
            ("simulation.duration_s", Value::Float(12.0)),
            ("limits.max_excursion_m", Value::Float(f64::INFINITY)),
            ("disturbance", sideways),
        ],
    );
    let fell = run(&heavy).0.warnings;
    assert!(
        fell.iter().any(|w| w.contains("leaves out the payload")),
        "{fell:?}"
    );
    assert!(
        fell.iter()
            .all(|w| !w.contains("disturbance[0] was pushing")),
        "{fell:?}"
    );
    assert!(fell.iter().all(|w| !w.contains(at_end)), "{fell:?}");
}

/// A disturbance between two log samples, or of zero wrench, is warned of; a huge one
/// is refused before the run.
#[test]
fn a_disturbance_the_log_cannot_show_is_warned_of() {
    let warnings = |spans: &[Span]| {
        let sc = scenario(
            "hover",
            &[
                ("simulation.duration_s", Value::Float(1.0)),
                ("disturbance", disturbances(spans)),
            ],
        );
        run(&sc).0.warnings
    };
    let push = [5.0, 0.0, 0.0];
    // Samples every 10 ms: steps 2..7 of the 0.5 s sample's interval show in none.
    let between = warnings(&[(push, [0.0; 3], 0.502, Some(0.507))]);
    let expected = "disturbance[0] (from_s = 0.502 s, until_s = 0.507 s) falls between two log \
                    samples (every 0.01 s, simulation.log_rate_hz): the run applies it, the log \
                    never shows it";
    assert!(between.iter().any(|w| w == expected), "{between:?}");
    // One that reaches a sample, or the run's last step, is shown.
    for span in [(0.502, Some(0.511)), (0.995, None), (0.995, Some(2.0))] {
        let seen = warnings(&[(push, [0.0; 3], span.0, span.1)]);
        assert!(
            !seen.iter().any(|w| w.contains("the log never shows it")),
            "{span:?}: {seen:?}"
        );
    }
    let zero = warnings(&[([0.0; 3], [0.0; 3], 0.2, None)]);
    assert!(
        zero.iter().any(|w| w
            == "disturbance[0] (from_s = 0.2 s) has neither force nor torque: it does nothing"),
        "{zero:?}"
    );
    let huge = scenario(
        "hover",
        &[(
            "disturbance",
            disturbances(&[([1e300, 0.0, 0.0], [0.0; 3], 1.0, None)]),
        )],
    );
    let e = Simulation::new(&huge).err().unwrap().to_string();
    assert!(
        e.contains("disturbance[0].force_n[0] = 1e300: must be finite and under 1e6 in magnitude"),
        "{e}"
    );
}

/// A 1 − cos gust on the hovering UAV at its centre of mass, the position loop open: the
/// velocity it leaves is its impulse over the mass, F T / (2 m) (the midpoint samples of
/// a whole cosine period sum to zero), and the log shows it rising to F at the middle.
#[test]
fn a_one_minus_cosine_gust_gives_half_the_constant_impulse() {
    let (force, from, until) = (4.0, 1.0, 1.5);
    let mut gust = toml::Table::new();
    gust.insert("force_n".into(), floats(&[force, 0.0, 0.0]));
    gust.insert("from_s".into(), Value::Float(from));
    gust.insert("until_s".into(), Value::Float(until));
    gust.insert("shape".into(), s("one_minus_cosine"));
    let sc = scenario(
        "hover",
        &[
            ("simulation.duration_s", Value::Float(2.0)),
            (
                "disturbance",
                Value::Array(vec![Value::Table(gust.clone())]),
            ),
        ],
    );
    let mass = sc.body_urdf.total_mass();
    let (summary, log) = run(&sc);
    let expected = force * (until - from) / (2.0 * mass);
    let v = summary.final_velocity_m_s[0];
    assert!(
        (v / expected - 1.0).abs() < 1e-6,
        "{v} against F T / 2m = {expected}"
    );
    let at = |t: f64| {
        log.time_s
            .iter()
            .position(|&x| (x - t).abs() < 1e-9)
            .unwrap()
    };
    let peak = log.external_force_n[at(1.25)][0];
    assert!((peak / force - 1.0).abs() < 1e-4, "{peak}");
    assert!(log.external_force_n[at(1.0)][0] < 1e-4 * force);
    assert_eq!(log.external_force_n[at(1.5)], [0.0; 3]);
    assert!(summary.events[0]
        .what
        .contains("a 1 − cos gust to force (4, 0, 0) N at its middle"));
    // It needs two steps or more, and an end.
    gust.insert("until_s".into(), Value::Float(from + 0.0012));
    let short = scenario(
        "hover",
        &[(
            "disturbance",
            Value::Array(vec![Value::Table(gust.clone())]),
        )],
    );
    let e = Simulation::new(&short).err().unwrap().to_string();
    assert!(
        e.contains("spans 1 step(s) of 0.001 s (simulation.step_s): a gust needs 2 or more"),
        "{e}"
    );
    gust.remove("until_s");
    let open = scenario(
        "hover",
        &[("disturbance", Value::Array(vec![Value::Table(gust)]))],
    );
    let e = Simulation::new(&open).err().unwrap().to_string();
    assert!(
        e.contains("disturbance[0].shape = \"one_minus_cosine\" needs until_s"),
        "{e}"
    );
}
