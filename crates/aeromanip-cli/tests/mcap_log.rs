//! MCAP log: written for a synthetic run and read back with the mcap crate's reader.
#![allow(non_snake_case)]

mod common;

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use aeromanip_cli::mcap_log::{write_mcap, LogError, McapRun, CHANNELS, TIME_SERIES_TOPICS};
use aeromanip_core::algorithms::{forward_kinematics, frame_pose};
use aeromanip_core::data::Data;
use aeromanip_core::model::joint::quaternion_to_matrix;
use aeromanip_core::model::Model;
use aeromanip_core::sim::SimLog;
use aeromanip_core::vehicle::Vehicle;
#[cfg(unix)]
use common::{fifo_reader, is_fifo, received};
use common::{files_in, model, scratch_dir, synthetic_log, vehicle};
use nalgebra::{Matrix3, Vector3};
use serde_json::{json, Value};

const SAMPLES: usize = 50;

fn run<'a>(
    model: &'a Model,
    vehicle: &'a Vehicle,
    log: &'a SimLog,
    summary: Option<&'a Value>,
) -> McapRun<'a> {
    McapRun {
        scenario: "pick-place",
        model_kind: "coupled",
        model,
        vehicle,
        log,
        summary_json: summary,
        scenario_record: None,
        visuals: &[],
        payload: None,
    }
}

// ---- hand-rolled schema check ----------------------------------------------------------------

/// Checks `value` against the subset of JSON Schema our schemas use: `type`, `required`
/// (recursively through `properties` and array `items`), `enum`, `oneOf` of consts,
/// `minimum`, `maximum`. Returns the number of required fields checked.
fn check_against_schema(
    schema: &Value,
    value: &Value,
    at: &str,
    errors: &mut Vec<String>,
) -> usize {
    let mut checked = 0;
    if let Some(t) = schema.get("type") {
        let types: Vec<&str> = match t {
            Value::String(s) => vec![s.as_str()],
            Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
            _ => vec![],
        };
        let ok = types.iter().any(|t| match *t {
            "object" => value.is_object(),
            "array" => value.is_array(),
            "number" => value.is_number(),
            "integer" => value.is_i64() || value.is_u64(),
            "string" => value.is_string(),
            "boolean" => value.is_boolean(),
            "null" => value.is_null(),
            _ => false,
        });
        if !ok {
            errors.push(format!("{at}: {value} is not of type {t}"));
            return checked;
        }
    }
    if let Some(e) = schema.get("enum").and_then(Value::as_array) {
        if !e.contains(value) {
            errors.push(format!("{at}: {value} not in enum {e:?}"));
        }
    }
    if let Some(one_of) = schema.get("oneOf").and_then(Value::as_array) {
        if !one_of.iter().any(|o| o.get("const") == Some(value)) {
            errors.push(format!("{at}: {value} matches no oneOf const"));
        }
    }
    if let Some(x) = value.as_f64() {
        if schema
            .get("minimum")
            .and_then(Value::as_f64)
            .is_some_and(|m| x < m)
        {
            errors.push(format!("{at}: {x} below minimum"));
        }
        if schema
            .get("maximum")
            .and_then(Value::as_f64)
            .is_some_and(|m| x > m)
        {
            errors.push(format!("{at}: {x} above maximum"));
        }
    }
    if let Some(obj) = value.as_object() {
        for r in schema
            .get("required")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
        {
            let key = r.as_str().unwrap();
            checked += 1;
            if !obj.contains_key(key) {
                errors.push(format!("{at}: missing required field `{key}`"));
            }
        }
        if let Some(props) = schema.get("properties").and_then(Value::as_object) {
            for (key, sub) in props {
                if let Some(v) = obj.get(key) {
                    checked += check_against_schema(sub, v, &format!("{at}.{key}"), errors);
                }
            }
        }
    }
    if let (Some(items), Some(arr)) = (schema.get("items"), value.as_array()) {
        for (i, v) in arr.iter().enumerate() {
            checked += check_against_schema(items, v, &format!("{at}[{i}]"), errors);
        }
    }
    checked
}

#[test]
fn schema_check_catches_missing_nested_fields() {
    let schema: Value = serde_json::from_str(aeromanip_cli::mcap_log::SCHEMAS[0].1).unwrap();
    let good = json!({"transforms": [{"timestamp": {"sec": 1, "nsec": 2}, "parent_frame_id": "world",
        "child_frame_id": "base_link", "translation": {"x": 0.0, "y": 0.0, "z": 0.0},
        "rotation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}]});
    let mut errors = Vec::new();
    assert!(check_against_schema(&schema, &good, "$", &mut errors) > 10);
    assert!(errors.is_empty(), "{errors:?}");
    let mut bad = good.clone();
    bad["transforms"][0]["rotation"]
        .as_object_mut()
        .unwrap()
        .remove("w");
    bad["transforms"][0]["timestamp"]["nsec"] = json!(1_000_000_000u64);
    check_against_schema(&schema, &bad, "$", &mut errors);
    assert_eq!(errors.len(), 2, "{errors:?}");
}

// ---- reading back ------------------------------------------------------------------------------

struct ReadBack {
    /// topic → (schema name, schema encoding, message encoding, parsed schema)
    channels: BTreeMap<String, (String, String, String, Value)>,
    /// topic → (log time, sequence, parsed message)
    messages: BTreeMap<String, Vec<(u64, u32, Value)>>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
}

/// The frames the first `/tf` message publishes (its children).
fn published_frames(rb: &ReadBack) -> Vec<String> {
    rb.messages["/tf"][0].2["transforms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["child_frame_id"].as_str().unwrap().to_string())
        .collect()
}

fn read_back(path: &Path) -> ReadBack {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    let mut channels = BTreeMap::new();
    for ch in summary.channels.values() {
        let schema = ch.schema.as_ref().expect("channel has a schema");
        let parsed: Value = serde_json::from_slice(&schema.data).expect("schema is JSON");
        channels.insert(
            ch.topic.clone(),
            (
                schema.name.clone(),
                schema.encoding.clone(),
                ch.message_encoding.clone(),
                parsed,
            ),
        );
    }
    let mut messages: BTreeMap<String, Vec<(u64, u32, Value)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: Value = serde_json::from_slice(&m.data)
            .unwrap_or_else(|e| panic!("message on {} is not JSON: {e}", m.channel.topic));
        messages
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, m.sequence, v));
    }
    let mut metadata = BTreeMap::new();
    for index in &summary.metadata_indexes {
        let md = mcap::read::metadata(&bytes, index).unwrap();
        metadata.insert(md.name, md.metadata);
    }
    ReadBack {
        channels,
        messages,
        metadata,
    }
}

fn vec3(v: &Value) -> Vector3<f64> {
    Vector3::new(
        v["x"].as_f64().unwrap(),
        v["y"].as_f64().unwrap(),
        v["z"].as_f64().unwrap(),
    )
}

fn rot(v: &Value) -> Matrix3<f64> {
    let q: Vec<f64> = ["x", "y", "z", "w"]
        .iter()
        .map(|k| v[*k].as_f64().unwrap())
        .collect();
    quaternion_to_matrix(&q)
}

#[test]
fn mcap_reads_back_with_every_channel_schema_and_message() {
    let (model, vehicle, log) = (model(), vehicle(), synthetic_log(SAMPLES, 0.0));
    let summary = json!({"final_y_m": 0.0598, "max_roll_deg": 2.9, "allocator": "qp"});
    let dir = scratch_dir("readback");
    let path = dir.join("run.mcap");
    let stats = write_mcap(&path, &run(&model, &vehicle, &log, Some(&summary))).unwrap();
    assert_eq!(stats.sample_count, SAMPLES);
    assert_eq!(
        stats.message_count,
        (TIME_SERIES_TOPICS.len() * SAMPLES + 1) as u64
    );
    assert_eq!(stats.channel_count, CHANNELS.len());
    assert_eq!(stats.bytes, std::fs::metadata(&path).unwrap().len());
    assert_eq!(
        files_in(&dir),
        ["run.mcap"],
        "no temporary file left behind"
    );

    let rb = read_back(&path);
    // Every channel, with its schema named by the schema's title.
    assert_eq!(rb.channels.len(), CHANNELS.len());
    for (topic, schema_name) in CHANNELS {
        let (name, encoding, message_encoding, schema) = &rb.channels[topic];
        assert_eq!(name, schema_name, "{topic}");
        assert_eq!(encoding, "jsonschema");
        assert_eq!(message_encoding, "json");
        assert_eq!(schema["title"], *schema_name);
    }

    // Every message has every field its schema requires, recursively.
    let mut required_checked = 0;
    for (topic, msgs) in &rb.messages {
        let schema = &rb.channels[topic].3;
        for (_, _, m) in msgs {
            let mut errors = Vec::new();
            required_checked += check_against_schema(schema, m, topic, &mut errors);
            assert!(errors.is_empty(), "{errors:?}");
        }
    }
    assert!(
        required_checked > 5_000,
        "the check walked {required_checked} required fields"
    );

    // Counts, monotonic times, sequence numbers, log time from the step counter.
    assert_eq!(rb.messages["/scene"].len(), 1);
    assert_eq!(rb.messages["/scene"][0].0, log.log_time_ns(0));
    for (topic, msgs) in &rb.messages {
        assert!(
            msgs.windows(2).all(|w| w[0].0 <= w[1].0),
            "{topic}: log times decrease"
        );
        assert!(
            msgs.iter().enumerate().all(|(i, m)| m.1 == i as u32),
            "{topic}: sequence"
        );
    }
    for topic in TIME_SERIES_TOPICS {
        let msgs = &rb.messages[topic];
        assert_eq!(msgs.len(), SAMPLES, "{topic}: one message per sample");
        for (k, (t, _, m)) in msgs.iter().enumerate() {
            assert_eq!(*t, log.log_time_ns(k), "{topic}");
            let stamp = if topic == "/tf" {
                &m["transforms"][0]["timestamp"]
            } else {
                &m["timestamp"]
            };
            let ns =
                stamp["sec"].as_u64().unwrap() * 1_000_000_000 + stamp["nsec"].as_u64().unwrap();
            assert_eq!(ns, log.log_time_ns(k), "{topic}: header stamp");
        }
    }

    // Values: a spot check of each time series at one sample.
    let k = 37;
    let uav = &rb.messages["/uav/state"][k].2;
    assert_eq!(
        uav["position_m"]["y"].as_f64().unwrap(),
        log.position_m[k][1]
    );
    assert_eq!(
        uav["roll_deg"].as_f64().unwrap(),
        log.attitude_rad[k][0].to_degrees()
    );
    let joints = &rb.messages["/arm/joints"][k].2;
    assert_eq!(joints["name"], json!(["joint1", "joint2", "joint3"]));
    assert_eq!(
        joints["position_rad"][2].as_f64().unwrap(),
        log.joints_at(k)[2]
    );
    let rotors = &rb.messages["/rotors"][k].2;
    assert_eq!(rotors["speed_rad_s"].as_array().unwrap().len(), 8);
    let frac = rotors["speed_fraction"][3].as_f64().unwrap();
    assert!((frac - log.rotor_speeds_at(k)[3] / 650.0).abs() < 1e-15);
    let alloc = &rb.messages["/allocation"][5].2;
    assert_eq!(alloc["status"], "saturated");
    assert_eq!(alloc["saturated_rotors"], 2);
    assert_eq!(
        rb.messages["/control"][k].2["u1_n"].as_f64().unwrap(),
        log.control_u[k][0]
    );
    assert_eq!(
        rb.messages["/arm/reaction_wrench"][k].2["force_n"]["z"]
            .as_f64()
            .unwrap(),
        log.reaction_force_n[k][2]
    );

    // /tf: a tree rooted at `world`; chaining it reproduces forward kinematics.
    let mut data = Data::new(&model);
    for k in [0, 23, SAMPLES - 1] {
        let tf = rb.messages["/tf"][k].2["transforms"]
            .as_array()
            .unwrap()
            .clone();
        let mut parent_of: HashMap<String, (String, Matrix3<f64>, Vector3<f64>)> = HashMap::new();
        for t in &tf {
            let child = t["child_frame_id"].as_str().unwrap().to_string();
            let entry = (
                t["parent_frame_id"].as_str().unwrap().to_string(),
                rot(&t["rotation"]),
                vec3(&t["translation"]),
            );
            assert!(
                parent_of.insert(child.clone(), entry).is_none(),
                "frame {child} published twice"
            );
        }
        for name in [
            "base_link",
            "link1",
            "link2",
            "link3",
            "arm_mount",
            "gripper_tip",
        ] {
            assert!(parent_of.contains_key(name), "{name} missing from /tf");
        }
        assert_eq!(parent_of["base_link"].0, "world");
        let world_pose = |name: &str| {
            let (mut R, mut p) = (Matrix3::identity(), Vector3::zeros());
            let mut f = name.to_string();
            for _ in 0..32 {
                if f == "world" {
                    return (R, p);
                }
                let (parent, R_pf, p_pf) = &parent_of[&f];
                p = R_pf * p + p_pf;
                R = R_pf * R;
                f = parent.clone();
            }
            panic!("{name} does not reach world");
        };
        let mut q = model.neutral_configuration();
        q[..3].copy_from_slice(&log.position_m[k]);
        q[3..7].copy_from_slice(&log.quaternion_xyzw[k]);
        q[7..10].copy_from_slice(log.joints_at(k));
        forward_kinematics(&model, &mut data, &q);
        let tip = frame_pose(&model, &data, model.frame_index("gripper_tip").unwrap());
        let (R, p) = world_pose("gripper_tip");
        assert!(
            (p - tip.translation).norm() < 1e-12,
            "tip position {p} vs {}",
            tip.translation
        );
        assert!((R - tip.rotation).norm() < 1e-12);
        let (_, p3) = world_pose("link3");
        assert!((p3 - data.X_world[model.body_index("link3").unwrap()].translation).norm() < 1e-12);
    }

    // /scene: airframe, 8 rotors, 3 links, mount and gripper, each on a published frame.
    let scene = &rb.messages["/scene"][0].2;
    let entities = scene["entities"].as_array().unwrap();
    assert_eq!(entities.len(), 1 + 8 + 3 + 2);
    let frames = published_frames(&rb);
    for e in entities {
        assert!(
            frames.iter().any(|f| f == e["frame_id"].as_str().unwrap()),
            "{}",
            e["frame_id"]
        );
        assert_eq!(e["frame_locked"], true);
        let primitives =
            e["cubes"].as_array().unwrap().len() + e["cylinders"].as_array().unwrap().len();
        assert!(primitives > 0, "entity {} draws nothing", e["id"]);
    }
    let rotor_discs = entities
        .iter()
        .filter(|e| e["id"].as_str().unwrap().starts_with("rotor_"))
        .count();
    assert_eq!(rotor_discs, 8);

    // Metadata.
    let md = &rb.metadata["aeromanip.run"];
    assert_eq!(md["scenario"], "pick-place");
    assert_eq!(md["model_kind"], "coupled");
    assert_eq!(md["aeromanip_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(md["sample_count"], SAMPLES.to_string());
    let s = &rb.metadata["aeromanip.summary"];
    assert_eq!(s["allocator"], "qp");
    assert_eq!(s["final_y_m"], "0.0598");
}

#[test]
fn identical_inputs_give_identical_bytes() {
    let (model, vehicle, log) = (model(), vehicle(), synthetic_log(SAMPLES, 0.3));
    let summary = json!({"b": 1, "a": [1.5, 2.25]});
    let dir = scratch_dir("deterministic");
    let (a, b) = (dir.join("a.mcap"), dir.join("b.mcap"));
    write_mcap(&a, &run(&model, &vehicle, &log, Some(&summary))).unwrap();
    write_mcap(&b, &run(&model, &vehicle, &log, Some(&summary))).unwrap();
    let (ba, bb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert!(ba.len() > 1000);
    assert!(ba == bb, "two writes of the same run differ");
    // And overwriting an existing file replaces it with the same bytes.
    write_mcap(&a, &run(&model, &vehicle, &log, Some(&summary))).unwrap();
    assert!(std::fs::read(&a).unwrap() == bb);
}

#[test]
fn write_into_missing_directory_fails_naming_the_path_and_leaves_nothing() {
    let (model, vehicle, log) = (model(), vehicle(), synthetic_log(SAMPLES, 0.0));
    let dir = scratch_dir("missing-dir");
    let path = dir.join("no/such/dir/run.mcap");
    let err = write_mcap(&path, &run(&model, &vehicle, &log, None)).unwrap_err();
    assert!(matches!(err, LogError::Io { .. }), "{err:?}");
    assert!(
        err.to_string().contains(&path.display().to_string()),
        "{err}"
    );
    assert!(!path.exists());
    assert_eq!(files_in(&dir), Vec::<String>::new());
}

#[test]
fn inconsistent_or_non_finite_logs_fail_and_keep_the_previous_file() {
    let (model, vehicle, log) = (model(), vehicle(), synthetic_log(SAMPLES, 0.0));
    let dir = scratch_dir("bad-input");
    let path = dir.join("run.mcap");
    write_mcap(&path, &run(&model, &vehicle, &log, None)).unwrap();
    let before = std::fs::read(&path).unwrap();

    let mut short = log.clone();
    short.control_u.pop();
    let err = write_mcap(&path, &run(&model, &vehicle, &short, None)).unwrap_err();
    assert!(
        err.to_string().contains("control_u") && err.to_string().contains("run.mcap"),
        "{err}"
    );

    let mut nan = log.clone();
    nan.joint_velocity_rad_s[3 * 12 + 1] = f64::NAN;
    let err = write_mcap(&path, &run(&model, &vehicle, &nan, None)).unwrap_err();
    assert!(
        err.to_string().contains("joint_velocity_rad_s") && err.to_string().contains("sample 12"),
        "{err}"
    );

    let mut unknown = log.clone();
    unknown.joint_names[1] = "elbow".into();
    let err = write_mcap(&path, &run(&model, &vehicle, &unknown, None)).unwrap_err();
    assert!(err.to_string().contains("elbow"), "{err}");

    assert!(
        std::fs::read(&path).unwrap() == before,
        "a failed write touched the existing file"
    );
    assert_eq!(files_in(&dir), ["run.mcap"]);
}

#[test]
fn empty_log_gives_a_valid_file_with_only_the_scene() {
    let (model, vehicle) = (model(), vehicle());
    let log = synthetic_log(0, 0.0);
    let dir = scratch_dir("empty");
    let path = dir.join("empty.mcap");
    let stats = write_mcap(&path, &run(&model, &vehicle, &log, None)).unwrap();
    assert_eq!(stats.message_count, 1);
    let rb = read_back(&path);
    assert_eq!(rb.channels.len(), CHANNELS.len());
    assert_eq!(rb.messages.keys().collect::<Vec<_>>(), ["/scene"]);
}

/// Real runs of every model kind (not a synthetic log) read back: every channel, every
/// message valid against its schema, one message per log sample, monotonic times.
#[test]
fn real_runs_of_each_model_read_back_valid() {
    use aeromanip_core::sim::{Scenario, Simulation};
    for model_kind in ["coupled", "decoupled", "corrected"] {
        let sc = Scenario::builtin("pick-place")
            .unwrap()
            .with_overrides(&[
                ("simulation.duration_s".into(), toml::Value::Float(2.0)),
                (
                    "simulation.model".into(),
                    toml::Value::String(model_kind.into()),
                ),
            ])
            .unwrap();
        let mut sim = Simulation::new(&sc).unwrap();
        sim.run_to_end().unwrap();
        let visual = sim.visual_model().unwrap();
        let dir = scratch_dir(&format!("real-{model_kind}"));
        let path = dir.join("run.mcap");
        let mcap_run = McapRun {
            scenario: "pick-place",
            model_kind,
            model: &visual,
            vehicle: &sc.vehicle,
            log: sim.log(),
            summary_json: None,
            scenario_record: None,
            visuals: &[],
            payload: None,
        };
        write_mcap(&path, &mcap_run).unwrap();
        let rb = read_back(&path);
        assert_eq!(rb.channels.len(), CHANNELS.len());
        let samples = sim.log().len();
        assert_eq!(samples, 201);
        for topic in TIME_SERIES_TOPICS {
            let msgs = &rb.messages[&topic.to_string()];
            assert_eq!(msgs.len(), samples, "{model_kind} {topic}");
            assert!(
                msgs.windows(2).all(|w| w[0].0 <= w[1].0),
                "{model_kind} {topic}: times not monotonic"
            );
            let schema = &rb.channels[&topic.to_string()].3;
            for (_, _, m) in msgs {
                let mut errors = Vec::new();
                check_against_schema(schema, m, topic, &mut errors);
                assert!(errors.is_empty(), "{model_kind}: {errors:?}");
            }
        }
    }
}

/// Runs shipped scenario `name` with `overrides` to its end and writes its log as the CLI
/// does (`write_run_mcap`) to `path`; returns the log read back and the simulation.
fn logged_run(
    name: &str,
    overrides: &[(String, toml::Value)],
    path: &Path,
) -> (ReadBack, aeromanip_core::sim::Simulation) {
    use aeromanip_cli::mcap_log::write_run_mcap;
    use aeromanip_core::sim::{Scenario, Simulation};
    let sc = Scenario::builtin(name)
        .unwrap()
        .with_overrides(overrides)
        .unwrap();
    let mut sim = Simulation::new(&sc).unwrap();
    let summary = sim.run_to_end().unwrap();
    write_run_mcap(path, &sc, sim.model_kind(), sim.log(), &summary).unwrap();
    (read_back(path), sim)
}

/// A scenario's log carries the scenario as run (`aeromanip.scenario`, its key `toml`),
/// overrides applied: loaded back, it runs the same flight, bit for bit. The log said
/// only the scenario's name, so a run with overrides could not be told from the default.
#[test]
fn a_scenario_log_carries_the_scenario_it_ran() {
    use aeromanip_core::sim::{Scenario, Simulation};
    let overrides = [
        ("simulation.duration_s".into(), toml::Value::Float(0.5)),
        ("controller.roll.kp".into(), toml::Value::Float(150.0)),
        ("payload.mass_kg".into(), toml::Value::Float(0.3)),
    ];
    let path = scratch_dir("scenario-record").join("run.mcap");
    let (rb, sim) = logged_run("pick-place", &overrides, &path);
    let toml = &rb.metadata["aeromanip.scenario"]["toml"];
    assert!(
        toml.contains("kp = 150.0") && toml.contains("mass_kg = 0.3"),
        "{toml}"
    );
    let again = Scenario::from_toml_text(toml, "run.mcap").unwrap();
    let mut rerun = Simulation::new(&again).unwrap();
    rerun.run_to_end().unwrap();
    let json = |log: &aeromanip_core::sim::SimLog| serde_json::to_string(log).unwrap();
    assert_eq!(json(rerun.log()), json(sim.log()));
}

/// A scenario's log draws the URDFs' own `<visual>` shapes (the airframe's plate, arms
/// and batteries, the arm's servo, tubes and gripper), each on its link's published
/// frame and valid against the SceneUpdate schema; the generic parts only stand in for
/// links without one (the rotors, which live in the vehicle file). The shapes the URDF
/// gives used to be ignored.
#[test]
fn a_scenario_log_draws_the_urdf_visuals() {
    let short = [("simulation.duration_s".into(), toml::Value::Float(0.1))];
    let path = scratch_dir("urdf-visuals").join("run.mcap");
    let (rb, _) = logged_run("pick-place", &short, &path);
    let scene = &rb.messages["/scene"][0].2;
    let entities = scene["entities"].as_array().unwrap();
    let ids: Vec<&str> = entities.iter().map(|e| e["id"].as_str().unwrap()).collect();
    for link in ["base_link", "arm_mount", "link1", "link2", "link3"] {
        assert!(
            ids.contains(&format!("visual_{link}").as_str()),
            "{link}: {ids:?}"
        );
    }
    assert!(
        !ids.iter()
            .any(|id| *id == "airframe" || id.starts_with("link_")),
        "{ids:?}"
    );
    assert_eq!(ids.iter().filter(|id| id.starts_with("rotor_")).count(), 8);
    // The 3-DOF arm's first tube: 0.015 m radius, 0.22 m long, 0.11 m below link1's origin.
    let link1 = &entities[ids.iter().position(|id| *id == "visual_link1").unwrap()];
    let tube = &link1["cylinders"][0];
    assert_eq!(
        (tube["size"]["x"].as_f64(), tube["size"]["z"].as_f64()),
        (Some(0.03), Some(0.22))
    );
    assert_eq!(tube["pose"]["position"]["z"].as_f64(), Some(-0.11));
    let schema = &rb.channels["/scene"].3;
    let mut errors = Vec::new();
    check_against_schema(schema, scene, "/scene", &mut errors);
    assert!(errors.is_empty(), "{errors:?}");
    let frames = published_frames(&rb);
    for e in entities {
        let frame = e["frame_id"].as_str().unwrap();
        assert!(
            frames.iter().any(|f| f == frame),
            "{frame} is not in /tf: {frames:?}"
        );
    }
}

/// World pose of `frame` in a `/tf` message, composed along its parents up to `world`
/// (the message's own transforms, apart from the writer's forward kinematics).
fn world_pose_in_tf(tf: &Value, frame: &str) -> (Matrix3<f64>, Vector3<f64>) {
    let transforms = tf["transforms"].as_array().unwrap();
    let (mut R, mut p) = (Matrix3::identity(), Vector3::zeros());
    let mut child = frame.to_string();
    while child != "world" {
        let t = (transforms.iter())
            .find(|t| t["child_frame_id"] == child.as_str())
            .unwrap_or_else(|| panic!("{child} is not in /tf"));
        let (Rt, pt) = (rot(&t["rotation"]), vec3(&t["translation"]));
        (R, p) = (Rt * R, Rt * p + pt);
        child = t["parent_frame_id"].as_str().unwrap().to_string();
    }
    (R, p)
}

/// A payload is drawn where the gripper picks it up (from the first sample), on the
/// gripper's frame from the grasp, and where it was let go from the release: a sphere
/// of water's density, each update valid against the schema. The log used to show no
/// payload at all.
#[test]
fn the_scene_draws_the_payload_picked_up_carried_and_let_go() {
    let set = |field: &str, x: f64| (field.to_string(), toml::Value::Float(x));
    let overrides = [
        set("simulation.duration_s", 11.5),
        set("payload.mass_kg", 0.5),
        set("payload.release_at_s", 11.0),
    ];
    let path = scratch_dir("payload-scene").join("run.mcap");
    let (rb, _) = logged_run("pick-place", &overrides, &path);
    let scenes = &rb.messages["/scene"];
    let times: Vec<u64> = scenes.iter().map(|(t, _, _)| *t).collect();
    // Grasp at 5.5 s and release at 11 s fall on log samples (100 Hz).
    assert_eq!(times, [0, 5_500_000_000, 11_000_000_000]);
    let payload = |k: usize| {
        let entities = scenes[k].2["entities"].as_array().unwrap();
        let found = entities.iter().filter(|e| e["id"] == "payload");
        let found: Vec<&Value> = found.collect();
        assert_eq!(found.len(), 1, "scene {k}");
        found[0].clone()
    };
    let tf_at = |t: u64| {
        let at = rb.messages["/tf"].iter().find(|(time, _, _)| *time == t);
        at.unwrap().2.clone()
    };
    let diameter = 2.0 * (3.0 * 0.5 / (4.0 * std::f64::consts::PI * 1000.0)).cbrt();
    let mut spots = Vec::new();
    for (k, (frame, tf_time)) in [
        ("world", 5_500_000_000),
        ("gripper_tip", 0),
        ("world", 11_000_000_000),
    ]
    .into_iter()
    .enumerate()
    {
        let e = payload(k);
        assert_eq!(e["frame_id"], frame, "scene {k}");
        let sphere = &e["spheres"][0];
        let size = vec3(&sphere["size"]);
        assert!((size - Vector3::repeat(diameter)).amax() < 1e-12, "{size}");
        let at = vec3(&sphere["pose"]["position"]);
        let want = match frame {
            "world" => world_pose_in_tf(&tf_at(tf_time), "gripper_tip").1,
            _ => Vector3::zeros(),
        };
        assert!((at - want).amax() < 1e-9, "scene {k}: {at} vs {want}");
        spots.push(at);
        let mut errors = Vec::new();
        check_against_schema(
            &rb.channels["/scene"].3,
            &scenes[k].2,
            "/scene",
            &mut errors,
        );
        assert!(errors.is_empty(), "{errors:?}");
    }
    // Carried: picked up below the UAV, let go stowed.
    assert!((spots[0] - spots[2]).norm() > 0.1, "{spots:?}");
}

/// `/arm/joints` says each joint's unit: a prismatic joint's position is in metres, with
/// no degrees (null), where it used to be labelled an angle and converted to degrees; a
/// revolute joint's degrees are its radians converted.
#[test]
fn arm_joints_give_each_joint_its_unit() {
    let rod = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../assets/urdf/arm_1dof.urdf"
    ))
    .unwrap();
    let mut slider = rod.clone();
    for (from, to) in [
        ("type=\"revolute\"", "type=\"prismatic\""),
        ("<axis xyz=\"1 0 0\"/>", "<axis xyz=\"0 0 1\"/>"),
        (
            "lower=\"-1.5707963267948966\" upper=\"1.5707963267948966\"",
            "lower=\"-0.2\" upper=\"0.2\"",
        ),
    ] {
        assert!(slider.contains(from), "{from} is not in arm_1dof.urdf");
        slider = slider.replace(from, to);
    }
    let dir = scratch_dir("joint-units");
    let urdf = dir.join("slider.urdf");
    std::fs::write(&urdf, slider).unwrap();
    let table = |text: &str| toml::Value::Table(toml::from_str(text).unwrap());
    let moves = table("s = [{ to_rad = [0.1], duration_s = 1.0 }]")["s"].clone();
    let slider_run = [
        (
            "arm".into(),
            toml::Value::String(urdf.display().to_string()),
        ),
        (
            "initial".into(),
            table("position_m = [0.0, 0.0, 10.0]\njoint_positions = [0.05]"),
        ),
        ("trajectory.segments".into(), moves),
        ("simulation.duration_s".into(), toml::Value::Float(1.0)),
    ];
    let short = [("simulation.duration_s".into(), toml::Value::Float(0.5))];
    let cases = [
        ("swing-1dof", &slider_run[..], "m"),
        ("pick-place", &short[..], "rad"),
    ];
    for (name, overrides, unit) in cases {
        let (rb, sim) = logged_run(name, overrides, &dir.join(format!("{name}.mcap")));
        let log = sim.log();
        let messages = &rb.messages["/arm/joints"];
        assert_eq!(messages.len(), log.len());
        for (k, (_, _, m)) in messages.iter().enumerate() {
            let units = m["unit"].as_array().unwrap();
            assert_eq!(units.len(), log.joint_count(), "{name}");
            assert!(units.iter().all(|u| u == unit), "{name}: {units:?}");
            for (j, &x) in log.joints_at(k).iter().enumerate() {
                assert_eq!(m["position_rad"][j].as_f64(), Some(x), "{name}");
                let degrees = (unit == "rad").then(|| x.to_degrees());
                assert_eq!(m["position_deg"][j].as_f64(), degrees, "{name}");
                assert!(unit == "rad" || m["position_deg"][j].is_null(), "{name}");
            }
            let mut errors = Vec::new();
            check_against_schema(&rb.channels["/arm/joints"].3, m, "/arm/joints", &mut errors);
            assert!(errors.is_empty(), "{errors:?}");
        }
        if unit == "m" {
            let last = log.joints_at(log.len() - 1)[0];
            assert!(
                (last - 0.1).abs() < 1e-9,
                "the slider ends at 0.1 m: {last}"
            );
        }
    }
}

// ---- what is at the path: links, FIFOs, devices, folders ----------------------------------

/// Used to replace the link by a regular file: the log never reached where it pointed.
#[cfg(unix)]
#[test]
fn symlinked_log_is_written_through_the_link_and_the_link_kept() {
    let (model, vehicle, log) = (model(), vehicle(), synthetic_log(SAMPLES, 0.0));
    let dir = scratch_dir("symlink");
    std::fs::create_dir(dir.join("logs")).unwrap();
    let link = dir.join("link.mcap");
    // Relative to the link's folder, and dangling: the first write creates the target.
    std::os::unix::fs::symlink("logs/run.mcap", &link).unwrap();
    let direct = dir.join("direct.mcap");
    write_mcap(&direct, &run(&model, &vehicle, &log, None)).unwrap();
    write_mcap(&link, &run(&model, &vehicle, &log, None)).unwrap();
    let is_link = |p: &Path| {
        std::fs::symlink_metadata(p)
            .unwrap()
            .file_type()
            .is_symlink()
    };
    assert!(is_link(&link), "the link was replaced");
    let target = dir.join("logs/run.mcap");
    assert!(std::fs::read(&target).unwrap() == std::fs::read(&direct).unwrap());

    // Again, onto the target that now exists.
    let other = synthetic_log(SAMPLES, 0.9);
    write_mcap(&link, &run(&model, &vehicle, &other, None)).unwrap();
    assert!(is_link(&link));
    assert!(std::fs::read(&target).unwrap() != std::fs::read(&direct).unwrap());
    assert_eq!(read_back(&target).messages["/tf"].len(), SAMPLES);
    assert_eq!(
        files_in(&dir.join("logs")),
        ["run.mcap"],
        "no temporary file left"
    );
}

/// Used to rename a regular file onto the FIFO (as onto `/dev/null`, as root).
#[cfg(unix)]
#[test]
fn fifo_log_is_streamed_in_place_with_the_same_bytes() {
    let (model, vehicle, log) = (model(), vehicle(), synthetic_log(SAMPLES, 0.0));
    let dir = scratch_dir("fifo");
    let direct = dir.join("direct.mcap");
    write_mcap(&direct, &run(&model, &vehicle, &log, None)).unwrap();
    let fifo = dir.join("run.mcap");
    let rx = fifo_reader(&fifo);
    let stats = write_mcap(&fifo, &run(&model, &vehicle, &log, None)).unwrap();
    assert!(is_fifo(&fifo), "the FIFO was replaced by a regular file");
    let got = received(&rx);
    assert!(
        got == std::fs::read(&direct).unwrap(),
        "streamed bytes differ"
    );
    assert_eq!(stats.bytes, got.len() as u64);
    assert_eq!(files_in(&dir), ["direct.mcap", "run.mcap"]);
}

/// `/dev/full` used to be replaced (as root) and the write to succeed. A private device
/// node stands in for it; the case is skipped where one cannot be made.
#[cfg(target_os = "linux")]
#[test]
fn full_device_reports_no_space_and_stays_a_device() {
    let (model, vehicle, log) = (model(), vehicle(), synthetic_log(SAMPLES, 0.0));
    let dir = scratch_dir("full-device");
    let full = dir.join("full");
    if !common::full_device(&full) {
        return;
    }
    let err = write_mcap(&full, &run(&model, &vehicle, &log, None)).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, LogError::Io { .. }), "{err:?}");
    assert!(
        text.contains("No space left") && text.contains("full'"),
        "{text}"
    );
    assert!(common::is_char_device(&full), "the device was replaced");
    assert_eq!(files_in(&dir), ["full"]);
}

#[test]
fn folder_as_target_fails_naming_it() {
    let (model, vehicle, log) = (model(), vehicle(), synthetic_log(SAMPLES, 0.0));
    let dir = scratch_dir("folder-target");
    let err = write_mcap(&dir, &run(&model, &vehicle, &log, None)).unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains(&dir.display().to_string()) && text.contains("is a folder"),
        "{text}"
    );
    assert!(dir.is_dir() && files_in(&dir).is_empty());
}

/// Overwriting used to reset a private (0600) log to the umask's default mode.
#[cfg(unix)]
#[test]
fn overwriting_a_log_keeps_its_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let (model, vehicle, log) = (model(), vehicle(), synthetic_log(SAMPLES, 0.0));
    let dir = scratch_dir("permissions");
    let path = dir.join("run.mcap");
    write_mcap(&path, &run(&model, &vehicle, &log, None)).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
    write_mcap(&path, &run(&model, &vehicle, &log, None)).unwrap();
    let mode = std::fs::metadata(&path).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o600);
}

/// `/uav/external_wrench` carries the airframe's drag beside the push, as the log holds
/// it: world axes, at every sample; zero in still air without drag.
#[test]
fn the_external_wrench_channel_carries_the_drag() {
    let drag = toml::from_str::<toml::Table>("x = { drag = { linear_n_s_m = [0.6, 0.6, 0.6] } }")
        .unwrap()["x"]
        .clone();
    let windy = [
        ("vehicle_overrides".to_string(), drag),
        (
            "wind".to_string(),
            toml::from_str::<toml::Value>("velocity_m_s = [4.0, 0.0, 0.0]").unwrap(),
        ),
        ("simulation.duration_s".into(), toml::Value::Float(1.0)),
    ];
    let path = scratch_dir("drag-channel").join("run.mcap");
    let (rb, sim) = logged_run("hover", &windy, &path);
    let log = sim.log();
    let messages = &rb.messages["/uav/external_wrench"];
    assert_eq!(messages.len(), log.len());
    for ((_, _, m), want) in messages.iter().zip(&log.drag_force_n) {
        let got = [
            m["drag_force_n"]["x"].as_f64(),
            m["drag_force_n"]["y"].as_f64(),
        ];
        assert_eq!(got, [Some(want[0]), Some(want[1])]);
        assert_eq!(m["force_n"]["x"].as_f64(), Some(0.0));
    }
    assert!(
        log.drag_force_n.last().unwrap()[0] > 0.5,
        "{:?}",
        log.drag_force_n.last()
    );
}
