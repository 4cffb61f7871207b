//! The scenario reference (`docs/scenario.md`) shows scenarios that load and run: every
//! ```toml block not marked `# fragment` is read as a scenario file in
//! `assets/scenarios/` (where its relative paths point) and simulated for a few steps,
//! and every fragment is at least TOML.

use aeromanip_core::sim::{Scenario, Simulation};
use std::path::Path;

/// The ```toml blocks of `text`, in order.
fn toml_blocks(text: &str) -> Vec<String> {
    let mut blocks = Vec::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        match (&mut current, line.trim_start()) {
            (None, "```toml") => current = Some(String::new()),
            (Some(block), "```") => {
                blocks.push(std::mem::take(block));
                current = None;
            }
            (Some(block), _) => {
                block.push_str(line);
                block.push('\n');
            }
            (None, _) => {}
        }
    }
    blocks
}

#[test]
fn every_scenario_in_the_reference_loads_and_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("docs/scenario.md")).unwrap();
    let blocks = toml_blocks(&text);
    let at = root.join("assets/scenarios/from-the-reference.toml");
    let mut complete = 0;
    for (k, block) in blocks.iter().enumerate() {
        if let Err(e) = block.parse::<toml::Table>() {
            panic!("block {k} is not TOML: {e}\n{block}");
        }
        if block.starts_with("# fragment") {
            continue;
        }
        let scenario = Scenario::from_file_text(block, &at)
            .unwrap_or_else(|e| panic!("block {k} does not load: {e}\n{block}"));
        let mut sim = Simulation::new(&scenario)
            .unwrap_or_else(|e| panic!("block {k} does not build: {e}\n{block}"));
        sim.step_n(50)
            .unwrap_or_else(|e| panic!("block {k} does not run: {e}"));
        complete += 1;
    }
    assert!(
        complete >= 3 && blocks.len() > 10,
        "{complete} of {}",
        blocks.len()
    );
}

/// Every field a full scenario has (the reference's "every table" example written out by
/// `to_toml`, with every default filled in) is named in the reference, as `` `field` ``
/// or, for a table, `[table]`.
#[test]
fn the_reference_names_every_field() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("docs/scenario.md")).unwrap();
    let everything = toml_blocks(&text)
        .into_iter()
        .find(|b| b.contains("name = \"everything\""))
        .expect("the every-table example");
    let at = root.join("assets/scenarios/from-the-reference.toml");
    let written = Scenario::from_file_text(&everything, &at)
        .unwrap()
        .to_toml()
        .unwrap();
    let table: toml::Table = written.parse().unwrap();
    let mut fields = Vec::new();
    collect_fields(&table, &mut fields);
    let missing: Vec<&String> = fields
        .iter()
        .filter(|f| {
            let named = [format!("`{f}`"), format!("[{f}]"), format!(".{f}]")];
            !named.iter().any(|n| text.contains(n.as_str()))
        })
        .collect();
    assert!(fields.len() > 60, "{fields:?}");
    assert!(missing.is_empty(), "not in docs/scenario.md: {missing:?}");
}

/// The names of every field of `table` and of the tables in it (segments included).
fn collect_fields(table: &toml::Table, out: &mut Vec<String>) {
    for (key, value) in table {
        if !out.contains(key) {
            out.push(key.clone());
        }
        match value {
            toml::Value::Table(t) => collect_fields(t, out),
            toml::Value::Array(items) => {
                for t in items.iter().filter_map(|v| v.as_table()) {
                    collect_fields(t, out);
                }
            }
            _ => {}
        }
    }
}

/// The keys of a value serialised to a TOML table: the keys `serde` writes, so those of
/// the CLI's `--json` and of Python's `summary` dict (the same `Serialize` impl; TOML
/// here, as this crate does not depend on `serde_json`). TOML leaves out a `None`, so
/// callers make sure there is none.
fn serialized_keys(table: &toml::Table) -> Vec<String> {
    table.keys().cloned().collect()
}

/// The part of `text` under the heading `## {title}`, up to the next `## ` heading.
fn section<'a>(text: &'a str, title: &str) -> &'a str {
    let heading = format!("\n## {title}\n");
    let start = text
        .find(&heading)
        .unwrap_or_else(|| panic!("no section '## {title}'"))
        + heading.len();
    let rest = &text[start..];
    &rest[..rest.find("\n## ").unwrap_or(rest.len())]
}

/// The keys of `keys` that `text` does not have as a table row, `` | `key` | ``.
fn not_rows<'a>(text: &str, keys: &'a [String]) -> Vec<&'a String> {
    keys.iter()
        .filter(|k| !text.contains(&format!("| `{k}` |")))
        .collect()
}

/// Every key of a real run summary (a short run of a shipped scenario), of its events
/// and of a comparison's errors is a row of a table in its section of `docs/summary.md`
/// ("Fields", "`events`", "`compare --json`").
#[test]
fn the_summary_reference_names_every_field() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("docs/summary.md")).unwrap();
    let short = |name: &str, duration_s: f64| {
        let mut scenario = Scenario::builtin(name).unwrap();
        scenario.file.simulation.duration_s = duration_s;
        scenario
    };

    // A run with an arm.
    let summary = Simulation::new(&short("swing-1dof", 0.2))
        .unwrap()
        .run_to_end()
        .unwrap();
    let keys = serialized_keys(&toml::Table::try_from(&summary).unwrap());
    assert!(keys.len() >= 26, "{keys:?}");
    for key in ["scenario", "peak_rotor_use", "events", "warnings"] {
        assert!(keys.iter().any(|k| k == key), "{key} not in {keys:?}");
    }
    let missing = not_rows(section(&text, "Fields"), &keys);
    assert!(
        missing.is_empty(),
        "summary fields not in docs/summary.md: {missing:?}"
    );

    // A run with an event: rotor 0 fails at 2 s, listed though not reached.
    let failing = Simulation::new(&short("rotor-failure", 0.2))
        .unwrap()
        .run_to_end()
        .unwrap();
    let event = failing.events.first().expect("the rotor failure's event");
    let keys = serialized_keys(&toml::Table::try_from(event).unwrap());
    assert_eq!(keys.len(), 4, "{keys:?}");
    let missing = not_rows(section(&text, "`events`"), &keys);
    assert!(
        missing.is_empty(),
        "event fields not in docs/summary.md: {missing:?}"
    );

    // `compare --json`'s errors: a run that drifts (over 1 mm), so no ratio is `None`.
    let comparison = aeromanip_core::sim::compare(&short("swing-1dof", 20.0)).unwrap();
    let error = comparison.error(aeromanip_core::sim::ModelKind::Decoupled);
    assert!(error.final_lateral_relative_error.is_some(), "{error:?}");
    assert!(error.final_horizontal_relative_error.is_some(), "{error:?}");
    let keys = serialized_keys(&toml::Table::try_from(&error).unwrap());
    assert!(keys.len() >= 9, "{keys:?}");
    let missing = not_rows(section(&text, "`compare --json`"), &keys);
    assert!(
        missing.is_empty(),
        "comparison errors not in docs/summary.md: {missing:?}"
    );

    // What the CLI adds around them.
    let cli_keys: Vec<String> = ["diverged", "models", "errors_vs_coupled"]
        .map(String::from)
        .to_vec();
    let missing = not_rows(&text, &cli_keys);
    assert!(
        missing.is_empty(),
        "CLI keys not in docs/summary.md: {missing:?}"
    );
}

/// Whether two JSON values agree: numbers to 1e-9 (relative; the example's digits are
/// one machine's, and a libm's last bit may differ on another), the rest exactly.
fn close_json(a: &serde_json::Value, b: &serde_json::Value) -> bool {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            (x - y).abs() <= 1e-9 * x.abs().max(y.abs()) + 1e-300
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| close_json(x, y))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| close_json(v, w)))
        }
        _ => a == b,
    }
}

/// The example of `docs/summary.md` is its command's summary, every value but the wall
/// clock's (it showed no warnings after the run had come to warn of a UAV still moving).
#[test]
fn the_summary_example_is_its_commands_summary() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("docs/summary.md")).unwrap();
    let example = section(&text, "Example");
    assert!(example.contains("`aeromanip rotor-failure --no-log --json --duration 3`"));
    let start = example.find("```json\n").expect("a JSON block") + "```json\n".len();
    let end = start + example[start..].find("\n```").unwrap();
    let mut shown: serde_json::Value = serde_json::from_str(&example[start..end]).unwrap();
    let mut scenario = Scenario::builtin("rotor-failure").unwrap();
    scenario.file.simulation.duration_s = 3.0;
    let summary = Simulation::new(&scenario).unwrap().run_to_end().unwrap();
    let mut actual = serde_json::to_value(&summary).unwrap();
    for key in ["wall_s", "realtime_factor"] {
        for value in [&mut shown, &mut actual] {
            value.as_object_mut().unwrap().remove(key);
        }
    }
    assert!(
        close_json(&shown, &actual),
        "{shown:#}\nagainst the run's\n{actual:#}"
    );
}

/// Every key of a run's plan (`Simulation::plan`) is a summary field or a row of the
/// section on it.
#[test]
fn the_summary_reference_names_every_plan_field() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("docs/summary.md")).unwrap();
    let plan = Simulation::new(&Scenario::builtin("rotor-failure").unwrap())
        .unwrap()
        .plan();
    let keys = serialized_keys(&toml::Table::try_from(&plan).unwrap());
    let fields = section(&text, "Fields");
    let before = section(&text, "Before a run: the plan");
    let missing: Vec<_> = (keys.iter())
        .filter(|k| {
            !before.contains(&format!("`{k}`")) || {
                let row = format!("| `{k}` |");
                !fields.contains(&row) && !before.contains(&row)
            }
        })
        .collect();
    assert!(
        missing.is_empty(),
        "plan fields not in docs/summary.md: {missing:?}"
    );
}
