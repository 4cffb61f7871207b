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
