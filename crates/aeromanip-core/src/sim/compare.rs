//! Coupled vs decoupled vs corrected on one scenario, and batches of runs in parallel.

use super::scenario::{ModelKind, Scenario};
use super::simulation::{RunSummary, SimError, Simulation};
use super::SimLog;
use serde::Serialize;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// One finished run: its summary and log.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// Summary numbers.
    pub summary: RunSummary,
    /// Recorded time series.
    pub log: SimLog,
}

/// Runs `scenario` to the end with the model kind it names.
pub fn run_scenario(scenario: &Scenario) -> Result<RunResult, SimError> {
    run_unless_cancelled(scenario, &AtomicBool::new(false))
}

/// [`run_scenario`], stopped with [`SimError::Interrupted`] within [`CANCEL_CHECK_STEPS`]
/// steps once `cancel` is set.
fn run_unless_cancelled(scenario: &Scenario, cancel: &AtomicBool) -> Result<RunResult, SimError> {
    let mut sim = Simulation::new(scenario)?;
    let stop = |_, _| match cancel.load(Ordering::Relaxed) {
        true => ControlFlow::Break(()),
        false => ControlFlow::Continue(()),
    };
    let summary = sim.run(CANCEL_CHECK_STEPS, stop)?;
    Ok(RunResult {
        summary,
        log: sim.log().clone(),
    })
}

/// The scenario with its model kind replaced.
pub fn with_model(scenario: &Scenario, kind: ModelKind) -> Scenario {
    let mut s = scenario.clone();
    s.file.simulation.model = kind;
    s
}

/// A final lateral displacement below this is no drift to compare against (m).
pub const NO_DRIFT_M: f64 = 1e-9;

/// Errors of the decoupled and corrected models against the coupled one.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelDiscrepancy {
    /// Final lateral displacement minus the coupled model's (m).
    pub final_lateral_error_m: f64,
    /// Final lateral displacement over the coupled model's, minus 1: +0.1 means a drift
    /// 10 % larger in the same direction. `None` when the coupled model does not drift
    /// (under [`NO_DRIFT_M`]: a hover's round-off), where a ratio would be noise.
    pub final_lateral_relative_error: Option<f64>,
    /// Largest |y − y_coupled| over the run (m), at common log times.
    pub max_lateral_error_m: f64,
    /// Largest |roll − roll_coupled| (deg).
    pub max_roll_error_deg: f64,
    /// Largest |z − z_coupled| (m).
    pub max_altitude_error_m: f64,
}

/// The three models on one scenario.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Scenario name.
    pub scenario: String,
    /// Coupled (reference), decoupled, corrected, in that order.
    pub runs: Vec<(ModelKind, RunResult)>,
}

impl Comparison {
    /// The run of `kind`.
    pub fn run(&self, kind: ModelKind) -> &RunResult {
        &self
            .runs
            .iter()
            .find(|(k, _)| *k == kind)
            .expect("every kind is run")
            .1
    }

    /// Error of `kind` against the coupled model.
    pub fn error(&self, kind: ModelKind) -> ModelDiscrepancy {
        let reference = self.run(ModelKind::Coupled);
        let other = self.run(kind);
        let (a, b) = (&reference.log, &other.log);
        let n = a.len().min(b.len());
        let max_diff = |f: &dyn Fn(&SimLog, usize) -> f64| {
            (0..n)
                .map(|k| (f(a, k) - f(b, k)).abs())
                .fold(0.0, f64::max)
        };
        let final_ref = reference.summary.final_lateral_m;
        let final_error = other.summary.final_lateral_m - final_ref;
        ModelDiscrepancy {
            final_lateral_error_m: final_error,
            final_lateral_relative_error: (final_ref.abs() >= NO_DRIFT_M)
                .then(|| other.summary.final_lateral_m / final_ref - 1.0),
            max_lateral_error_m: max_diff(&|l, k| l.position_m[k][1]),
            max_roll_error_deg: max_diff(&|l, k| l.attitude_rad[k][0]).to_degrees(),
            max_altitude_error_m: max_diff(&|l, k| l.position_m[k][2]),
        }
    }
}

/// The three models compared, in the order of [`Comparison::runs`].
pub const COMPARED_MODELS: [ModelKind; 3] = [
    ModelKind::Coupled,
    ModelKind::Decoupled,
    ModelKind::Corrected,
];

/// `scenario` once per model of [`COMPARED_MODELS`]. The corrected model always uses the
/// nonlinear UAV equations (its composite body needs them); its summary's `uav_model`
/// says so.
pub fn comparison_scenarios(scenario: &Scenario) -> [Scenario; 3] {
    let mut scenarios = COMPARED_MODELS.map(|k| with_model(scenario, k));
    scenarios[2].file.simulation.uav_model = super::UavModelKind::Nonlinear;
    scenarios
}

/// Runs the coupled, decoupled and corrected models of `scenario` (in parallel threads).
pub fn compare(scenario: &Scenario) -> Result<Comparison, SimError> {
    let results = run_batch(&comparison_scenarios(scenario), 3);
    Comparison::from_runs(scenario, results)
}

impl Comparison {
    /// The comparison of `scenario` from the results of its [`comparison_scenarios`], in
    /// that order; the first failed run's error if one failed.
    pub fn from_runs(
        scenario: &Scenario,
        results: impl IntoIterator<Item = Result<RunResult, SimError>>,
    ) -> Result<Comparison, SimError> {
        let mut runs = Vec::with_capacity(3);
        for (kind, result) in COMPARED_MODELS.into_iter().zip(results) {
            // Which of the three diverged: the message names the model.
            let named = |e| match e {
                SimError::Diverged { time_s, reason } => SimError::Diverged {
                    time_s,
                    reason: format!("{} model: {reason}", kind.name()),
                },
                e => e,
            };
            runs.push((kind, result.map_err(named)?));
        }
        Ok(Comparison {
            scenario: scenario.file.name.clone(),
            runs,
        })
    }
}

/// Steps between two looks at the cancellation flag of [`run_batch_cancellable`].
pub const CANCEL_CHECK_STEPS: u64 = 2000;

/// Runs every scenario on up to `threads` threads; results in input order, each
/// identical to a serial run (runs share nothing).
pub fn run_batch(scenarios: &[Scenario], threads: usize) -> Vec<Result<RunResult, SimError>> {
    let never = AtomicBool::new(false);
    run_batch_cancellable(scenarios, threads, &never, &|_| {})
        .into_iter()
        .map(|r| r.expect("a batch that is never cancelled runs every scenario"))
        .collect()
}

/// [`run_batch`] that can be stopped: once `cancel` is set, runs not yet started are
/// skipped (`None`) and running ones stop within [`CANCEL_CHECK_STEPS`] steps with
/// [`SimError::Interrupted`]. `finished(i)` is called on the worker thread as soon as
/// run `i` ends (a caller can wait on it, e.g. to check for Ctrl-C in between).
pub fn run_batch_cancellable(
    scenarios: &[Scenario],
    threads: usize,
    cancel: &AtomicBool,
    finished: &(dyn Fn(usize) + Sync),
) -> Vec<Option<Result<RunResult, SimError>>> {
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<Result<RunResult, SimError>>>> =
        scenarios.iter().map(|_| Mutex::new(None)).collect();
    let workers = threads.clamp(1, scenarios.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(scenario) = scenarios.get(i) else {
                    break;
                };
                if cancel.load(Ordering::Relaxed) {
                    break;
                }
                let result = run_unless_cancelled(scenario, cancel);
                *slots[i].lock().unwrap_or_else(|e| e.into_inner()) = Some(result);
                finished(i);
            });
        }
    });
    slots
        .into_iter()
        .map(|s| s.into_inner().unwrap_or_else(|e| e.into_inner()))
        .collect()
}

/// Number of threads to use by default: the machine's parallelism.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod send_check {
    // The Python bindings hold a simulation across calls and release the GIL while it runs.
    fn assert_send<T: Send>() {}
    #[test]
    fn simulation_is_send() {
        assert_send::<super::Simulation>();
        assert_send::<super::Scenario>();
    }
}
