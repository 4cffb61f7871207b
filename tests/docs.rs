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
