//! The Python exception tree, and the one place where core errors become Python errors.
//!
//! ```text
//! AeromanipError(Exception)
//! ├── ModelError          invalid URDF or model
//! ├── ScenarioError       invalid scenario file, override or setting
//! ├── SimulationError     a run that did not finish
//! │   └── DivergenceError the UAV tilted or drifted past the limits, or a state went NaN
//! └── LogError            an MCAP log could not be written
//! ```
//!
//! Messages are the core errors' `Display`, the same text the CLI prints. The orphan rule
//! forbids `impl From<CoreError> for PyErr` here, so every conversion goes through
//! [`to_py_err`] (via [`CoreError`]).

use aeromanip_cli::mcap_log::LogError as CoreLogError;
use aeromanip_core::model::ModelError as CoreModelError;
use aeromanip_core::sim::{ScenarioError as CoreScenarioError, SimError};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::types::PyAnyMethods;
use pyo3::{PyErr, Python};

create_exception!(
    aeromanip,
    AeromanipError,
    PyException,
    "Base class of every error aeromanip raises."
);
create_exception!(
    aeromanip,
    ModelError,
    AeromanipError,
    "A URDF or model is invalid (a bad state argument is a ValueError)."
);
create_exception!(
    aeromanip,
    ScenarioError,
    AeromanipError,
    "A scenario file, override or scenario setting is invalid."
);
create_exception!(
    aeromanip,
    SimulationError,
    AeromanipError,
    "A simulation run did not finish."
);
create_exception!(aeromanip, DivergenceError, SimulationError, "The simulated UAV diverged (tilt or excursion past the scenario's limits, or a non-finite state); `time_s` and `reason` say when and what, and `result` is the run up to then (a RunResult; from `compare`, the diverged model's, the first if several diverged).");
create_exception!(
    aeromanip,
    LogError,
    AeromanipError,
    "An MCAP log could not be written."
);

/// Every error of the Rust crates that can reach Python.
pub enum CoreError {
    /// Model construction or state validation.
    Model(CoreModelError),
    /// Scenario loading and overrides.
    Scenario(CoreScenarioError),
    /// Building or running a simulation.
    Sim(SimError),
    /// Writing an MCAP log.
    Log(CoreLogError),
}

impl From<CoreModelError> for CoreError {
    fn from(e: CoreModelError) -> Self {
        CoreError::Model(e)
    }
}
impl From<CoreScenarioError> for CoreError {
    fn from(e: CoreScenarioError) -> Self {
        CoreError::Scenario(e)
    }
}
impl From<SimError> for CoreError {
    fn from(e: SimError) -> Self {
        CoreError::Sim(e)
    }
}
impl From<CoreLogError> for CoreError {
    fn from(e: CoreLogError) -> Self {
        CoreError::Log(e)
    }
}

/// The Python exception for a core error, with the core's message.
pub fn to_py_err(error: impl Into<CoreError>) -> PyErr {
    match error.into() {
        CoreError::Model(e) => ModelError::new_err(e.to_string()),
        CoreError::Scenario(e) => ScenarioError::new_err(e.to_string()),
        CoreError::Sim(e) => {
            let message = e.to_string();
            match e {
                SimError::Scenario(_) | SimError::Invalid { .. } => ScenarioError::new_err(message),
                SimError::Diverged { time_s, reason } => {
                    let err = DivergenceError::new_err(message);
                    // Where and why, for code that handles it (a sweep that logs failures).
                    Python::attach(|py| {
                        let value = err.value(py);
                        // `result`, the run up to the failure, is set where the run is
                        // at hand (`with_run_so_far`, `with_result`).
                        value
                            .setattr("time_s", time_s)
                            .and_then(|_| value.setattr("reason", reason))
                            .and_then(|_| value.setattr("result", py.None()))
                            .map_or_else(|e| e, |_| err.clone_ref(py))
                    })
                }
                SimError::Interrupted { .. } => SimulationError::new_err(message),
            }
        }
        CoreError::Log(e) => LogError::new_err(e.to_string()),
    }
}
