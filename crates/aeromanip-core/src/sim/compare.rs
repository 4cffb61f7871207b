//! Coupled vs decoupled vs corrected on one scenario, and batches of runs in parallel.

use super::scenario::{ModelKind, Scenario};
use super::simulation::{RunSummary, SimError, Simulation};
use super::SimLog;
use nalgebra::Vector3;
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

impl RunResult {
    /// The run of `sim` so far: its summary now and a copy of its log.
    pub fn of(sim: &Simulation) -> Self {
        RunResult {
            summary: sim.summary(),
            log: sim.log().clone(),
        }
    }
}

impl From<Simulation> for RunResult {
    /// The run of `sim` so far, its log moved, not copied.
    fn from(sim: Simulation) -> Self {
        let (summary, log) = sim.into_summary_and_log();
        RunResult { summary, log }
    }
}

/// Runs `scenario` to the end with the model kind it names.
pub fn run_scenario(scenario: &Scenario) -> Result<RunResult, SimError> {
    run_unless_cancelled(scenario, &AtomicBool::new(false)).map_err(|failed| failed.error)
}

/// A run of a batch that did not finish: why, and for a diverged run its flight up to
/// the divergence (summary with its `diverged` entry, and log), to look at without a
/// rerun. An interrupted run, or one refused at its start, has none.
#[derive(Debug)]
pub struct FailedRun {
    /// Why the run stopped.
    pub error: SimError,
    /// The diverged run so far (boxed: a summary is large, and a finished run is the
    /// common case).
    pub so_far: Option<Box<RunResult>>,
}

impl From<SimError> for FailedRun {
    fn from(error: SimError) -> Self {
        FailedRun {
            error,
            so_far: None,
        }
    }
}

/// How one run of [`run_batch_cancellable`] ended.
pub type BatchOutcome = Result<RunResult, FailedRun>;

/// [`run_scenario`], stopped with [`SimError::Interrupted`] within [`CANCEL_CHECK_STEPS`]
/// steps once `cancel` is set; a diverged run keeps its flight so far.
fn run_unless_cancelled(scenario: &Scenario, cancel: &AtomicBool) -> BatchOutcome {
    let mut sim = Simulation::new(scenario)?;
    match run_until_cancelled(&mut sim, cancel, |_, _| {}) {
        // The summary `run` returned is the simulation's at its end.
        Ok(_) => Ok(sim.into()),
        Err(error @ SimError::Diverged { .. }) => Err(FailedRun {
            error,
            so_far: Some(Box::new(sim.into())),
        }),
        Err(error) => Err(error.into()),
    }
}

/// Runs `sim` to its end, stopped within [`CANCEL_CHECK_STEPS`] steps once `cancel` is
/// set ([`SimError::Interrupted`]). `progress(done, total)` is called at each look at
/// `cancel` (before it) and at the end, as [`Simulation::run`] calls its callback.
fn run_until_cancelled(
    sim: &mut Simulation,
    cancel: &AtomicBool,
    mut progress: impl FnMut(u64, u64),
) -> Result<RunSummary, SimError> {
    let stop = |done, total| {
        progress(done, total);
        match cancel.load(Ordering::Relaxed) {
            true => ControlFlow::Break(()),
            false => ControlFlow::Continue(()),
        }
    };
    sim.run(CANCEL_CHECK_STEPS, stop)
}

/// Runs every simulation of `sims` to its end, each on a thread of its own, as
/// [`run_batch_cancellable`] stops them; returns how each ended. The simulations keep
/// their state: a diverged one's flight so far is in its log (what `compare` writes).
/// `progress(i, done, total)` reports the steps of `sims[i]` done and in all, on its
/// thread, every [`CANCEL_CHECK_STEPS`] steps and at its end (a caller draws a progress
/// bar from it; it does not change the runs).
pub fn run_each_cancellable(
    sims: &mut [Simulation],
    cancel: &AtomicBool,
    progress: &(dyn Fn(usize, u64, u64) + Sync),
) -> Vec<Result<RunSummary, SimError>> {
    std::thread::scope(|scope| {
        let running: Vec<_> = (sims.iter_mut().enumerate())
            .map(|(i, sim)| {
                let report = move |done, total| progress(i, done, total);
                scope.spawn(move || run_until_cancelled(sim, cancel, report))
            })
            .collect();
        let joined = running.into_iter().map(|run| run.join());
        joined
            .map(|r| r.unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
}

/// The scenario with its model kind replaced.
pub fn with_model(scenario: &Scenario, kind: ModelKind) -> Scenario {
    let mut s = scenario.clone();
    s.file.simulation.model = kind;
    s
}

/// A final lateral (or horizontal) displacement below this is no drift to compare
/// against (m): a ratio to a smaller one says more about the reference than about the
/// error (a compensated run drifts some 10 µm, and a few µm of difference read as
/// hundreds of %). The absolute errors say what there is.
pub const NO_DRIFT_M: f64 = 1e-3;

/// Errors of the decoupled and corrected models against the coupled one. The lateral
/// (y) and roll errors are the paper's, for an arm that moves in the y–z plane; the
/// horizontal and attitude errors hold for an arm moving in any plane.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelDiscrepancy {
    /// Final lateral displacement minus the coupled model's (m).
    pub final_lateral_error_m: f64,
    /// Final lateral displacement over the coupled model's, minus 1: +0.1 means a drift
    /// 10 % larger in the same direction. `None` when the coupled model does not drift
    /// (under [`NO_DRIFT_M`]: a hover, a compensated run), where a ratio would be noise.
    pub final_lateral_relative_error: Option<f64>,
    /// Largest |y − y_coupled| over the run (m), over the log samples of the two runs
    /// paired in order (the three models log at the same times, from one scenario).
    pub max_lateral_error_m: f64,
    /// Largest |roll − roll_coupled| (deg).
    pub max_roll_error_deg: f64,
    /// Largest |z − z_coupled| (m).
    pub max_altitude_error_m: f64,
    /// Horizontal distance between the final positions, |(x, y) − (x, y)_coupled| (m).
    pub final_horizontal_error_m: f64,
    /// That distance over the coupled model's final horizontal displacement; `None`
    /// when the coupled model does not drift (under [`NO_DRIFT_M`]).
    pub final_horizontal_relative_error: Option<f64>,
    /// Largest |(x, y) − (x, y)_coupled| over the run (m).
    pub max_horizontal_error_m: f64,
    /// Largest angle of the rotation between the two attitudes over the run (deg): roll,
    /// pitch and yaw errors together.
    pub max_attitude_error_deg: f64,
}

/// Angle (rad) of the rotation between the attitudes `a` and `b` (unit quaternions,
/// x y z w): `2 atan2(|vec r|, |w r|)` of `r = a⁻¹ b`, accurate for small angles too
/// (an `acos` of the dot product loses half the digits there).
pub fn attitude_difference_rad(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let (av, bv) = (
        Vector3::new(a[0], a[1], a[2]),
        Vector3::new(b[0], b[1], b[2]),
    );
    let w = a[3] * b[3] + av.dot(&bv);
    let v = a[3] * bv - b[3] * av - av.cross(&bv);
    2.0 * v.norm().atan2(w.abs())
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
        let horizontal = |k: usize| {
            let (p, r) = (&b.position_m[k], &a.position_m[k]);
            (p[0] - r[0]).hypot(p[1] - r[1])
        };
        // Both logs end with the final state.
        let final_horizontal = n.checked_sub(1).map_or(0.0, horizontal);
        let drift_ref = reference.summary.final_horizontal_m;
        ModelDiscrepancy {
            final_lateral_error_m: final_error,
            final_lateral_relative_error: (final_ref.abs() >= NO_DRIFT_M)
                .then(|| other.summary.final_lateral_m / final_ref - 1.0),
            max_lateral_error_m: max_diff(&|l, k| l.position_m[k][1]),
            max_roll_error_deg: max_diff(&|l, k| l.attitude_rad[k][0]).to_degrees(),
            max_altitude_error_m: max_diff(&|l, k| l.position_m[k][2]),
            final_horizontal_error_m: final_horizontal,
            final_horizontal_relative_error: (drift_ref >= NO_DRIFT_M)
                .then(|| final_horizontal / drift_ref),
            max_horizontal_error_m: (0..n).map(horizontal).fold(0.0, f64::max),
            max_attitude_error_deg: (0..n)
                .map(|k| attitude_difference_rad(&a.quaternion_xyzw[k], &b.quaternion_xyzw[k]))
                .fold(0.0, f64::max)
                .to_degrees(),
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
        .map(|outcome| outcome.map_err(|failed| failed.error))
        .collect()
}

/// [`run_batch`] that can be stopped: once `cancel` is set, runs not yet started are
/// skipped (`None`) and running ones stop within [`CANCEL_CHECK_STEPS`] steps with
/// [`SimError::Interrupted`]. A diverged run's [`FailedRun`] has its flight so far.
/// `finished(i)` is called on the worker thread as soon as run `i` ends (a caller can
/// wait on it, e.g. to check for Ctrl-C in between).
pub fn run_batch_cancellable(
    scenarios: &[Scenario],
    threads: usize,
    cancel: &AtomicBool,
    finished: &(dyn Fn(usize) + Sync),
) -> Vec<Option<BatchOutcome>> {
    let next = AtomicUsize::new(0);
    let slots: Vec<Mutex<Option<BatchOutcome>>> =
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
