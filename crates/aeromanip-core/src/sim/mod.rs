//! Simulation: scenarios, plants (coupled, decoupled, corrected; nonlinear or paper UAV),
//! and the run loop with control, allocation, events and logging.

pub mod assembly;
pub mod compare;
pub mod coupled;
pub mod drag;
pub mod log;
pub mod measurement;
mod plausibility;
pub mod replay;
pub mod rotors;
pub mod scenario;
pub mod simulation;
pub mod stage_a;
pub mod uav_only;

pub use crate::integrator::time_text;
pub use compare::{compare, run_batch, run_scenario, Comparison, RunResult};
pub use log::{AllocationCode, SimLog};
pub use replay::{Input, TimedInput};
pub use scenario::{
    ignored_override, is_shipped_name, looks_like_path, sets_model, with_named_allocator,
    Compensation, ModelKind, NamedAllocator, Scenario, ScenarioError, ScenarioFile, SourceFiles,
    UavModelKind,
};
pub use simulation::{
    Divergence, RunEvent, RunPlan, RunSummary, SimError, Simulation, UNSETTLED_SPEED_M_S,
};

#[cfg(test)]
mod tests;
