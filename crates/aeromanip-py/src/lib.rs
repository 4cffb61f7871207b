//! Python bindings of aeromanip: the `aeromanip._aeromanip` extension module.
//!
//! Thin by design (DESIGN.md §2): every piece of physics lives in `aeromanip-core`. This
//! crate converts arguments (validated NumPy float64 copies, see `convert.rs`), maps errors
//! to one exception tree (`errors.rs`), and runs long computations with the GIL released
//! while still answering Ctrl-C (`simulation.rs`).

mod convert;
mod errors;
mod model;
mod run_state;
mod scenario;
mod simulation;

use pyo3::prelude::*;

#[pymodule]
fn _aeromanip(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("AeromanipError", py.get_type::<errors::AeromanipError>())?;
    m.add("ModelError", py.get_type::<errors::ModelError>())?;
    m.add("ScenarioError", py.get_type::<errors::ScenarioError>())?;
    m.add("SimulationError", py.get_type::<errors::SimulationError>())?;
    m.add("DivergenceError", py.get_type::<errors::DivergenceError>())?;
    m.add("LogError", py.get_type::<errors::LogError>())?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<simulation::PySimulator>()?;
    m.add_class::<simulation::PyRunResult>()?;
    m.add_class::<simulation::PyComparison>()?;
    m.add_function(wrap_pyfunction!(simulation::load_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::scenario_names, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::run, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::compare, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(simulation::default_thread_count, m)?)?;
    let [a, b, c] = simulation::ALLOCATION_STATUS_NAMES;
    m.add("ALLOCATION_STATUS_NAMES", (a, b, c))?;
    m.add(
        "OVERRIDE_KEYWORDS",
        scenario::KEYWORDS
            .iter()
            .map(|(k, v)| (*k, *v))
            .collect::<std::collections::BTreeMap<_, _>>(),
    )?;
    Ok(())
}
