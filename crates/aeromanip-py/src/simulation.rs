//! `Simulator`, `RunResult`, `Comparison` and the functions that run scenarios (one,
//! three models, or a batch on threads).
//!
//! Every long call releases the GIL and takes it back every [`CHECK_EVERY_STEPS`] steps (a
//! batch or a log being written: every [`CHECK_EVERY`]) to run Python's signal handlers,
//! so Ctrl-C raises `KeyboardInterrupt` in the caller; the run stops at a step boundary and
//! the simulator stays usable; a log being written leaves no file.

use crate::convert::{matrix, real_vector, rows, serde_to_py, type_name, vector};
use crate::errors::{to_py_err, DivergenceError};
use crate::run_state;
use crate::scenario::{collect_overrides, scenario_arg, PyScenario};
use aeromanip_cli::atomic::{extension_mismatch, Interrupt};
use aeromanip_cli::mcap_log::write_run_mcap_interruptible;
use aeromanip_core::sim::compare::{
    comparison_scenarios, default_threads, run_batch_cancellable, BatchOutcome, FailedRun,
};
use aeromanip_core::sim::{
    ignored_override, sets_model, AllocationCode, Comparison, Input, ModelKind, RunResult,
    RunSummary, Scenario, SimError, SimLog, Simulation, TimedInput,
};
use nalgebra::{Vector3, Vector4};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList, PyString, PyTuple};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{mpsc, Mutex, MutexGuard};
use std::time::Duration;

/// Steps between two checks for Ctrl-C (and progress calls) in a single run.
pub const CHECK_EVERY_STEPS: u64 = 2000;
/// Wall time between two checks for Ctrl-C while a batch runs.
pub const CHECK_EVERY: Duration = Duration::from_millis(50);

/// Names of the allocation status codes, indexed by code.
pub const ALLOCATION_STATUS_NAMES: [&str; 3] = ["solved", "saturated", "fell_back"];

fn allocation_code(code: AllocationCode) -> i8 {
    match code {
        AllocationCode::Solved => 0,
        AllocationCode::Saturated => 1,
        AllocationCode::FellBack => 2,
    }
}

/// The summary as a dict of its serde fields (the CLI's `--json` fields).
fn summary_dict<'py>(py: Python<'py>, summary: &RunSummary) -> PyResult<Bound<'py, PyAny>> {
    let dict = serde_to_py(py, summary)?;
    // JSON has no infinity: put back what serde_json turned into null.
    if !summary.realtime_factor.is_finite() {
        dict.set_item("realtime_factor", summary.realtime_factor)?;
    }
    Ok(dict)
}

/// Runs `sim` to the end with the GIL released, checking for signals and calling
/// `progress(done, total)` every [`CHECK_EVERY_STEPS`] steps. An exception from either
/// stops the run and is raised as is.
fn run_checked(
    py: Python<'_>,
    sim: &mut Simulation,
    progress: Option<Py<PyAny>>,
) -> PyResult<RunSummary> {
    check_progress(py, progress.as_ref(), "progress(done_steps, total_steps)")?;
    let mut pending: Option<PyErr> = None;
    let result = py.detach(|| {
        sim.run(CHECK_EVERY_STEPS, |done, total| {
            Python::attach(|py| {
                let outcome = py.check_signals().and_then(|_| match &progress {
                    Some(callback) => callback.call1(py, (done, total)).map(drop),
                    None => Ok(()),
                });
                match outcome {
                    Ok(()) => ControlFlow::Continue(()),
                    Err(e) => {
                        pending = Some(e);
                        ControlFlow::Break(())
                    }
                }
            })
        })
    });
    match (result, pending) {
        (Ok(summary), _) => Ok(summary),
        (Err(SimError::Interrupted { .. }), Some(e)) => Err(e),
        (Err(e), _) => Err(to_py_err(e)),
    }
}

/// Refuses a `progress` that cannot be called as `signature`, before the work starts
/// (not at its first report, thousands of steps in).
fn check_progress(py: Python<'_>, progress: Option<&Py<PyAny>>, signature: &str) -> PyResult<()> {
    match progress {
        Some(p) if !p.bind(py).is_callable() => Err(PyTypeError::new_err(format!(
            "progress must be callable as {signature}, got {}",
            type_name(p.bind(py))
        ))),
        _ => Ok(()),
    }
}

/// The run of `sim` so far: its log and summary up to now.
fn run_so_far(sim: &Simulation) -> PyRunResult {
    PyRunResult::new(RunResult::of(sim), sim.scenario().clone())
        .with_inputs_given(sim.inputs().len())
}

/// A setter's refusal: after a divergence, the `DivergenceError` a step raises (with the
/// run so far); otherwise a `ValueError` saying why.
fn refused_input(py: Python<'_>, sim: &Simulation, why: String) -> PyErr {
    match sim.divergence() {
        Some((time_s, reason)) => {
            let reason = format!("{reason} (the run stopped there; it takes no more inputs)");
            with_run_so_far(py, to_py_err(SimError::Diverged { time_s, reason }), sim)
        }
        None => PyValueError::new_err(why),
    }
}

/// `e` with the run so far as its `result` when it is a `DivergenceError`: the flight up
/// to the failure, to look at without a rerun. Other errors (Ctrl-C, a callback's) are
/// returned as they are, without a copy of the log.
fn with_run_so_far(py: Python<'_>, e: PyErr, sim: &Simulation) -> PyErr {
    match e.is_instance_of::<DivergenceError>(py) {
        true => with_result(py, e, Some(run_so_far(sim))),
        false => e,
    }
}

/// `e` with `so_far` as its `result` when it is a `DivergenceError` (a run that diverged
/// in a batch or a comparison), and the run's warnings as notes of the exception (shown
/// under its message from Python 3.11): what led to the divergence, such as a loop at its
/// limits, is often there.
fn with_result(py: Python<'_>, e: PyErr, so_far: Option<PyRunResult>) -> PyErr {
    if let (true, Some(so_far)) = (e.is_instance_of::<DivergenceError>(py), so_far) {
        let value = e.value(py);
        for warning in &so_far.result.summary.warnings {
            if value.hasattr("add_note").unwrap_or(false) {
                let _ = value.call_method1("add_note", (format!("warning: {warning}"),));
            }
        }
        if let Ok(result) = Bound::new(py, so_far) {
            let _ = value.setattr("result", result);
        }
    }
    e
}

/// Runs every scenario on up to `threads` threads, results in input order; each run is
/// the same computation as a serial `Simulation::run_to_end` (core's
/// `run_batch_cancellable`), under [`with_signal_checks`]: a signal, or an exception
/// from `progress(done_runs, total_runs)`, cancels the rest. `progress` is called on the
/// calling thread when runs have finished since its last call (checked every
/// [`CHECK_EVERY`]), and at the end.
fn batch(
    py: Python<'_>,
    scenarios: &[Scenario],
    threads: usize,
    progress: Option<&Py<PyAny>>,
) -> PyResult<Vec<BatchOutcome>> {
    let finished = AtomicUsize::new(0);
    let mut reported = 0;
    let report = |py: Python<'_>| match progress {
        Some(callback) => {
            let done = finished.load(Ordering::SeqCst);
            if done == reported {
                return Ok(());
            }
            reported = done;
            callback.call1(py, (done, scenarios.len())).map(drop)
        }
        None => Ok(()),
    };
    let outcomes = with_signal_checks(
        py,
        |cancel| {
            let count = |_| {
                finished.fetch_add(1, Ordering::SeqCst);
            };
            run_batch_cancellable(scenarios, threads, cancel, &count)
        },
        report,
    )?;
    Ok(outcomes
        .into_iter()
        .map(|o| o.expect("an uncancelled batch runs every scenario"))
        .collect())
}

/// Runs `work` on a thread of its own with the GIL released, while the calling thread runs
/// Python's signal handlers, then `poll`, at least every [`CHECK_EVERY`] until `work`
/// returns, and `poll` once more at the end. An exception from a handler (Ctrl-C's
/// `KeyboardInterrupt`) or from `poll` sets the flag `work` is given, waits for `work`
/// to see it and return, and is raised.
fn with_signal_checks<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
    mut poll: impl FnMut(Python<'_>) -> PyResult<()> + Send,
) -> PyResult<T> {
    let cancel = AtomicBool::new(false);
    let mut pending: Option<PyErr> = None;
    let outcome = py.detach(|| {
        // Nothing is sent: the channel closes when `work` returns, which wakes this thread.
        let (done_tx, done_rx) = mpsc::channel::<()>();
        let cancel = &cancel;
        std::thread::scope(|scope| {
            let worker = scope.spawn(move || {
                let _closes_when_done = done_tx;
                work(cancel)
            });
            while done_rx.recv_timeout(CHECK_EVERY) != Err(mpsc::RecvTimeoutError::Disconnected) {
                if let Err(e) = Python::attach(|py| py.check_signals().and_then(|_| poll(py))) {
                    pending = Some(e);
                    cancel.store(true, Ordering::SeqCst);
                    break;
                }
            }
            worker.join()
        })
    });
    if let Some(e) = pending {
        return Err(e);
    }
    let outcome = outcome.map_err(|_| {
        PyRuntimeError::new_err("a worker thread panicked (a bug: please report it)")
    })?;
    poll(py)?;
    Ok(outcome)
}

/// A keyword or override that a single run of the scenario's model ignores
/// (`uav_model=` on the coupled model, `arm_drive="servo"` on the others, or the same
/// fields in `overrides`), as the command line refuses it.
fn refuse_settings_without_effect(
    overrides: Option<&Bound<'_, PyAny>>,
    keywords: Option<&Bound<'_, PyDict>>,
    sc: &Scenario,
) -> PyResult<()> {
    let (list, _) = collect_overrides(overrides, keywords)?;
    match ignored_override(sc.file.simulation.model, &list) {
        None => Ok(()),
        Some((field, why)) => {
            let word = field.trim_start_matches("simulation.");
            Err(crate::errors::ScenarioError::new_err(format!(
                "{word}: {why} (pass model=..., or use compare)"
            )))
        }
    }
}

fn thread_count(threads: Option<i64>) -> PyResult<usize> {
    match threads {
        None => Ok(default_threads()),
        Some(n) if n >= 1 => usize::try_from(n).map_err(|_| too_many_threads(n)),
        Some(n) => Err(PyValueError::new_err(format!(
            "threads = {n}: must be >= 1 (or None for one per core)"
        ))),
    }
}

fn too_many_threads(n: i64) -> PyErr {
    PyValueError::new_err(format!("threads = {n}: more than this platform can count"))
}

// ---- RunResult --------------------------------------------------------------------------

/// The recorded time series and summary of one run. Every signal is a new NumPy array,
/// one row per log sample (`len(result)` samples: at the scenario's log rate, and the
/// final state last, which is off that rate when the duration is not a whole number of
/// log periods).
#[pyclass(module = "aeromanip._aeromanip", name = "RunResult", frozen)]
pub struct PyRunResult {
    result: RunResult,
    scenario: Scenario,
    kind: ModelKind,
    /// Inputs a `Simulator` was given besides its scenario: its log says so, as the
    /// scenario alone does not make the run again.
    inputs_given: usize,
}

/// What `RunResult.__reduce__` gives pickle: the function that rebuilds it and its
/// arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (PyScenario, Bound<'py, PyBytes>, usize));

impl PyRunResult {
    fn new(result: RunResult, scenario: Scenario) -> Self {
        let kind = scenario.file.simulation.model;
        Self {
            result,
            scenario,
            kind,
            inputs_given: 0,
        }
    }

    fn with_inputs_given(self, inputs_given: usize) -> Self {
        Self {
            inputs_given,
            ..self
        }
    }

    fn log(&self) -> &SimLog {
        &self.result.log
    }

    fn joints<'py>(&self, py: Python<'py>, values: &[f64]) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let nj = self.log().joint_count();
        let n = values.len().checked_div(nj).unwrap_or(self.log().len());
        matrix(py, values.to_vec(), n, nj)
    }

    fn rotors<'py>(&self, py: Python<'py>, values: &[f64]) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let nr = self.log().rotor_count;
        matrix(py, values.to_vec(), self.log().len(), nr)
    }
}

#[pymethods]
impl PyRunResult {
    /// Names of the allocation status codes: `allocation_status_names[code]`.
    #[classattr]
    fn allocation_status_names() -> (&'static str, &'static str, &'static str) {
        (
            ALLOCATION_STATUS_NAMES[0],
            ALLOCATION_STATUS_NAMES[1],
            ALLOCATION_STATUS_NAMES[2],
        )
    }

    /// Scenario name.
    #[getter]
    fn scenario(&self) -> &str {
        &self.scenario.file.name
    }

    /// Model kind of the run (`coupled`, `decoupled`, `corrected`).
    #[getter]
    fn model(&self) -> &'static str {
        self.kind.name()
    }

    /// Every setting of the scenario it ran (after overrides), as
    /// `Scenario.to_dict()` gives them: what tells the runs of a sweep apart.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_to_py(py, &self.scenario.portable_file())
    }

    /// Summary numbers: the fields of `aeromanip ... --json` (`final_lateral_m`,
    /// `peak_roll_deg`, ..., `wall_s`, `realtime_factor`), and `events`: the scheduled
    /// events as dicts (`field`, `what`, `time_s`, `happened`), in time order. A key's
    /// suffix names its unit (`_m`, `_deg`, `_s`); a `_use` key is a fraction of a limit,
    /// not a percent. Every key, its unit and meaning: docs/summary.md in the repository.
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        summary_dict(py, &self.result.summary)
    }

    /// Arm joint names (columns of the joint arrays).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.log().joint_names.clone()
    }

    /// Number of rotors (columns of the rotor arrays).
    #[getter]
    fn rotor_count(&self) -> usize {
        self.log().rotor_count
    }

    /// Integration step (ns); sample k was logged at `step[k] * step_ns` ns (the MCAP
    /// log's timestamps; `time_s` is that over 1e9, bit for bit, when the step is a whole
    /// number of nanoseconds, as every shipped scenario's).
    #[getter]
    fn step_ns(&self) -> u64 {
        self.log().step_ns
    }

    /// Step counter of each sample, shape (n,), uint64.
    #[getter]
    fn step<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, &self.log().step)
    }

    /// Time of each sample (s), shape (n,).
    #[getter]
    fn time_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.log().time_s)
    }

    /// UAV CoM position in the world `p_WB` (m), shape (n, 3).
    #[getter]
    fn position_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().position_m)
    }

    /// UAV CoM velocity in world axes (m/s), shape (n, 3).
    #[getter]
    fn velocity_m_s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().velocity_m_s)
    }

    /// Roll, pitch, yaw: ZYX Euler angles of the body in the world (rad), shape (n, 3).
    #[getter]
    fn attitude_rad<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().attitude_rad)
    }

    /// Body angular velocity ω_B (rad/s), shape (n, 3).
    #[getter]
    fn angular_velocity_rad_s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().angular_velocity_rad_s)
    }

    /// Orientation quaternion of the body in the world (x, y, z, w), shape (n, 4).
    #[getter]
    fn quaternion_xyzw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().quaternion_xyzw)
    }

    /// Arm joint positions (rad; m for a prismatic joint), shape (n, joints).
    #[getter]
    fn joint_position_rad<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.joints(py, &self.log().joint_position_rad)
    }

    /// Arm joint rates (rad/s; m/s for a prismatic joint), shape (n, joints).
    #[getter]
    fn joint_velocity_rad_s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.joints(py, &self.log().joint_velocity_rad_s)
    }

    /// Arm joint torques (N·m; forces in N for a prismatic joint), shape (n, joints).
    #[getter]
    fn joint_torque_n_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.joints(py, &self.log().joint_torque_n_m)
    }

    /// Rotor speeds (rad/s), shape (n, rotors).
    #[getter]
    fn rotor_speed_rad_s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.rotors(py, &self.log().rotor_speed_rad_s)
    }

    /// Rotor thrusts (N), shape (n, rotors).
    #[getter]
    fn rotor_thrust_n<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.rotors(py, &self.log().rotor_thrust_n)
    }

    /// Force the arm exerts on the UAV, body axes (N), shape (n, 3): its mount's reaction,
    /// the arm's weight included (in the decoupled model, stage A's sliding base's).
    #[getter]
    fn reaction_force_n<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().reaction_force_n)
    }

    /// Torque the arm exerts on the UAV about its CoM, body axes (N·m), shape (n, 3), as
    /// the force.
    #[getter]
    fn reaction_torque_n_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().reaction_torque_n_m)
    }

    /// External force on the UAV from each sample on, world axes (N), shape (n, 3): the
    /// scenario's disturbances active then plus the one `Simulator.set_external_wrench`
    /// set (which shows from the sample after the call); zero without one.
    #[getter]
    fn external_force_n<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().external_force_n)
    }

    /// External torque with that force, world axes (N·m), at the airframe's origin, shape
    /// (n, 3).
    #[getter]
    fn external_torque_n_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().external_torque_n_m)
    }

    /// The airframe's aerodynamic drag at each sample (the vehicle's `[drag]` in the
    /// scenario's `[wind]`), world axes (N), shape (n, 3); zero without drag. Not part of
    /// `external_force_n`.
    #[getter]
    fn drag_force_n<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().drag_force_n)
    }

    /// Controller outputs U1 (N), U2, U3, U4 (N·m), shape (n, 4).
    #[getter]
    fn control_u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        rows(py, &self.log().control_u)
    }

    /// Allocation outcome of the latest control sample, shape (n,), int8 codes into
    /// `allocation_status_names` (0 solved, 1 saturated, 2 fell_back).
    #[getter]
    fn allocation_status<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i8>> {
        let codes: Vec<i8> = self
            .log()
            .allocation_status
            .iter()
            .map(|c| allocation_code(*c))
            .collect();
        PyArray1::from_vec(py, codes)
    }

    /// Number of rotors at a limit after allocation, shape (n,), uint32.
    #[getter]
    fn saturated_rotors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_slice(py, &self.log().saturated_rotors)
    }

    /// Every signal as a dict of arrays (the getters' names), plus `joint_names`.
    fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let dict = PyDict::new(slf.py());
        for name in SIGNALS {
            dict.set_item(*name, slf.getattr(*name)?)?;
        }
        dict.set_item("joint_names", slf.get().joint_names())?;
        Ok(dict)
    }

    /// Writes the run to an MCAP file (Foxglove schemas): byte for byte the file the CLI's
    /// `--out FILE.mcap` writes for the same run. Returns the number of bytes written.
    /// As the CLI, refuses (`ValueError`) a name with another extension than `.mcap`
    /// (a name without one, a FIFO or a device is taken as is). Ctrl-C stops the write at
    /// its next chunk: its temporary file is removed, a file already at `path` is left as
    /// it was, and `KeyboardInterrupt` is raised (also when the write had just completed:
    /// the file is then whole). A FIFO or device stops where it was; a FIFO that never
    /// gets a reader blocks, as any writer does.
    fn write_mcap(&self, py: Python<'_>, path: PathBuf) -> PyResult<u64> {
        if let Some(message) = extension_mismatch("log", &path, "mcap") {
            return Err(PyValueError::new_err(message));
        }
        let temp_files = AtomicUsize::new(0);
        let stats = with_signal_checks(
            py,
            |cancel| {
                let interrupt = Interrupt {
                    requested: cancel,
                    temp_files: &temp_files,
                };
                write_run_mcap_interruptible(
                    &path,
                    &self.scenario,
                    self.kind,
                    &self.result.log,
                    &self.result.summary,
                    self.inputs_given,
                    Some(interrupt),
                )
            },
            |_| Ok(()),
        )?;
        match stats {
            Ok(stats) => Ok(stats.bytes),
            Err(e) => Err(to_py_err(e)),
        }
    }

    /// Pickling (multiprocessing, joblib, a cache on disk): the scenario as its portable
    /// TOML text and the run as bytes, every value given back bit for bit.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        let this = slf.get();
        let state = run_state::encode(&this.result)
            .map_err(|e| PyValueError::new_err(format!("cannot pickle this RunResult: {e}")))?;
        let scenario = PyScenario {
            scenario: this.scenario.clone(),
        };
        let from_state = slf.get_type().getattr("_from_state")?;
        let state = PyBytes::new(slf.py(), &state);
        Ok((from_state, (scenario, state, this.inputs_given)))
    }

    /// The run a pickle holds (see `__reduce__`); a pickle without `inputs_given` (of an
    /// earlier version) has none.
    #[staticmethod]
    #[pyo3(signature = (scenario, state, inputs_given = 0))]
    fn _from_state(
        scenario: PyRef<'_, PyScenario>,
        state: &[u8],
        inputs_given: usize,
    ) -> PyResult<Self> {
        let result = run_state::decode(state)
            .map_err(|e| PyValueError::new_err(format!("not a pickled RunResult: {e}")))?;
        Ok(PyRunResult::new(result, scenario.scenario.clone()).with_inputs_given(inputs_given))
    }

    fn __len__(&self) -> usize {
        self.log().len()
    }

    fn __repr__(&self) -> String {
        let s = &self.result.summary;
        format!(
            "RunResult(scenario='{}', model='{}', samples={}, duration_s={}, final_lateral_m={:.6})",
            s.scenario,
            s.model,
            self.log().len(),
            s.duration_s,
            s.final_lateral_m
        )
    }
}

/// The array signals of a `RunResult`, by getter name.
pub const SIGNALS: &[&str] = &[
    "step",
    "time_s",
    "position_m",
    "velocity_m_s",
    "attitude_rad",
    "angular_velocity_rad_s",
    "quaternion_xyzw",
    "joint_position_rad",
    "joint_velocity_rad_s",
    "joint_torque_n_m",
    "rotor_speed_rad_s",
    "rotor_thrust_n",
    "reaction_force_n",
    "reaction_torque_n_m",
    "external_force_n",
    "external_torque_n_m",
    "drag_force_n",
    "control_u",
    "allocation_status",
    "saturated_rotors",
];

// ---- Simulator --------------------------------------------------------------------------

/// Two new 1-D arrays.
type VectorPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A [`TimedInput`] as a pickle holds it: its step, kind and values (`None` for an input
/// that hands control back).
type EncodedInput = (u64, String, Option<Vec<f64>>);

fn encode_input(timed: &TimedInput) -> EncodedInput {
    let (kind, values) = match &timed.input {
        Input::PositionSetpoint(p) => ("position_setpoint", Some(p.as_slice().to_vec())),
        Input::AttitudeSetpoint(rpy) => ("attitude_setpoint", Some(rpy.to_vec())),
        Input::ControlInput(u) => ("control_input", u.map(|u| u.as_slice().to_vec())),
        Input::RotorSpeeds(w) => ("rotor_speeds", w.clone()),
        Input::JointTorques(tau) => ("joint_torques", tau.clone()),
        Input::ExternalWrench(w) => ("external_wrench", w.map(|(f, t)| [f, t].concat())),
    };
    (timed.step, kind.to_string(), values)
}

fn decode_input((step, kind, values): EncodedInput) -> PyResult<TimedInput> {
    let wrong = || PyValueError::new_err(format!("a pickled input '{kind}' with {values:?}"));
    let fixed = |n: usize| match &values {
        Some(v) if v.len() == n => Ok(v.clone()),
        _ => Err(wrong()),
    };
    let input = match kind.as_str() {
        "position_setpoint" => Input::PositionSetpoint(Vector3::from_column_slice(&fixed(3)?)),
        "attitude_setpoint" => {
            let v = fixed(3)?;
            Input::AttitudeSetpoint([v[0], v[1], v[2]])
        }
        "control_input" if values.is_none() => Input::ControlInput(None),
        "control_input" => Input::ControlInput(Some(Vector4::from_column_slice(&fixed(4)?))),
        "rotor_speeds" => Input::RotorSpeeds(values.clone()),
        "joint_torques" => Input::JointTorques(values.clone()),
        "external_wrench" if values.is_none() => Input::ExternalWrench(None),
        "external_wrench" => {
            let v = fixed(6)?;
            Input::ExternalWrench(Some(([v[0], v[1], v[2]], [v[3], v[4], v[5]])))
        }
        _ => return Err(wrong()),
    };
    Ok(TimedInput { step, input })
}

/// A simulation of one scenario, stepped from Python or run to the end.
///
/// `Simulator(scenario, *, overrides=None, **keywords)` takes a `Scenario`, a shipped name
/// or a path, with the same overrides as `Scenario`. It starts trimmed in hover at t = 0.
#[pyclass(module = "aeromanip._aeromanip", name = "Simulator", frozen)]
pub struct PySimulator {
    inner: Mutex<Simulation>,
}

impl PySimulator {
    fn lock(&self) -> PyResult<MutexGuard<'_, Simulation>> {
        self.inner.try_lock().map_err(|_| {
            PyRuntimeError::new_err(
                "this Simulator is busy: it is running (in another thread, or in the call \
                     whose progress callback is asking)",
            )
        })
    }
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (scenario, /, *, overrides = None, **keywords))]
    fn py_new(
        py: Python<'_>,
        scenario: &Bound<'_, PyAny>,
        overrides: Option<&Bound<'_, PyAny>>,
        keywords: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let sc = scenario_arg(scenario, overrides, keywords)?;
        refuse_settings_without_effect(overrides, keywords, &sc)?;

        let sim = py.detach(|| Simulation::new(&sc)).map_err(to_py_err)?;
        Ok(Self {
            inner: Mutex::new(sim),
        })
    }

    /// A branch of this simulator: a new one at the same state (time, flight, controller,
    /// setpoint, log so far) that continues bit for bit as this one would, and apart from
    /// it: an MPC rollout or a what-if from mid-run without replaying from t = 0. Also
    /// `copy.copy(sim)` and `copy.deepcopy(sim)`. The branch's `wall_s` starts from the
    /// original's (the run so far is both's); a QP allocator builds its solver again at
    /// the branch's first solve.
    fn copy(&self) -> PyResult<PySimulator> {
        let branch = self.lock()?.clone();
        Ok(PySimulator {
            inner: Mutex::new(branch),
        })
    }

    fn __copy__(&self) -> PyResult<PySimulator> {
        self.copy()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyResult<PySimulator> {
        self.copy()
    }

    /// Pickling (multiprocessing, checkpoints): the scenario, the inputs given so far
    /// (set-points, control inputs, rotor and joint commands, external wrenches, each at
    /// its step) and the step count.
    /// Unpickling runs the simulation again to that step, with those inputs: the same
    /// simulator bit for bit, as runs are deterministic (the replay runs at the
    /// simulation's speed, a few hundred times real time); its `wall_s` is the replay's.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let st = slf.get().lock()?;
        let inputs: Vec<EncodedInput> = st.inputs().iter().map(encode_input).collect();
        let scenario = PyScenario {
            scenario: st.scenario().clone(),
        };
        let state = (scenario, inputs, st.step_count(), st.diverged());
        Ok((
            slf.get_type().getattr("_from_replay")?,
            state.into_pyobject(py)?,
        ))
    }

    /// Unpickling: the simulator of `scenario` given `inputs` and run to `step`.
    #[staticmethod]
    fn _from_replay(
        py: Python<'_>,
        scenario: PyRef<'_, PyScenario>,
        inputs: Vec<EncodedInput>,
        step: u64,
        diverged: bool,
    ) -> PyResult<Self> {
        let inputs = inputs
            .into_iter()
            .map(decode_input)
            .collect::<PyResult<Vec<_>>>()?;
        let sc = &scenario.scenario;
        let sim = py
            .detach(|| Simulation::replayed(sc, &inputs, step, diverged))
            .map_err(to_py_err)?;
        Ok(Self {
            inner: Mutex::new(sim),
        })
    }

    /// Advances `n` RK4 steps (fewer at the end of the run); returns the steps taken.
    #[pyo3(signature = (n = None), text_signature = "($self, n=1)")]
    fn step(&self, py: Python<'_>, n: Option<&Bound<'_, PyAny>>) -> PyResult<u64> {
        let n = n.map_or(Ok(1), step_count_arg)?;
        let mut st = self.lock()?;
        let start = st.step_count();
        let mut left = n;
        while left > 0 && st.step_count() < st.total_steps() {
            let chunk = left.min(CHECK_EVERY_STEPS);
            let sim = &mut *st;
            let stepped = match chunk < 64 {
                true => sim.step_n(chunk),
                false => py.detach(|| sim.step_n(chunk)),
            };
            stepped.map_err(|e| with_run_so_far(py, to_py_err(e), sim))?;
            if chunk >= 64 {
                py.check_signals()?;
            }
            left -= chunk;
        }
        Ok(st.step_count() - start)
    }

    /// Runs to the end and returns the whole run. `progress(done_steps, total_steps)` is
    /// called every few thousand steps; an exception it raises (or Ctrl-C) stops the run.
    #[pyo3(signature = (*, progress = None))]
    fn run(&self, py: Python<'_>, progress: Option<Py<PyAny>>) -> PyResult<PyRunResult> {
        let mut st = self.lock()?;
        run_checked(py, &mut st, progress).map_err(|e| with_run_so_far(py, e, &st))?;
        Ok(run_so_far(&st))
    }

    /// The run so far: the summary up to now, and the log's samples so far, at the log
    /// rate: the last is the latest sample on that rate (the state now is `state` and
    /// `kinematics`), except at the end of the run, whose state is always logged, as is a
    /// divergence past the scenario's limits (a non-finite state is not).
    fn result(&self) -> PyResult<PyRunResult> {
        Ok(run_so_far(&*self.lock()?))
    }

    /// Summary of the run so far (dict).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let st = self.lock()?;
        summary_dict(py, &st.summary())
    }

    /// What the run does, known before it runs (dict, as `aeromanip inspect --json`'s
    /// `run`): model and choices, `duration_s`, `steps`, `control_rate_hz`,
    /// `log_rate_hz`, `log_samples` (the whole run's log), `events` (each with whether
    /// the run has reached it) and the `warnings` its settings and schedule give.
    #[getter]
    fn plan<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_to_py(py, &self.lock()?.plan())
    }

    /// The integrated state: `q`, `v` (multibody coordinates of the plant: the full UAV +
    /// arm for the coupled model, the UAV alone otherwise: `q = [p_WB, quaternion xyzw,
    /// joints]`, `v = [ω_B, v_B, joint rates]`), `x` (motor speeds, rad/s), `time_s` and
    /// `step`. With the paper's UAV equations (`uav_model="paper"`) the UAV is
    /// `q = [x, y, z, roll, pitch, yaw]` and `v` their rates, world axes, linear first.
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let st = self.lock()?;
        let s = st.state();
        let dict = PyDict::new(py);
        dict.set_item("q", vector(py, &s.q))?;
        dict.set_item("v", vector(py, &s.v))?;
        dict.set_item("x", vector(py, &s.x))?;
        dict.set_item("time_s", st.time_s())?;
        dict.set_item("step", st.step_count())?;
        Ok(dict)
    }

    /// UAV kinematics now: `position_m`, `velocity_m_s` (world axes), `attitude_rad`
    /// (roll, pitch, yaw), `angular_velocity_rad_s` (body axes), `quaternion_xyzw`.
    #[getter]
    fn kinematics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let st = self.lock()?;
        let k = st.kinematics();
        let dict = PyDict::new(py);
        dict.set_item("position_m", vector(py, k.position_m.as_slice()))?;
        dict.set_item("velocity_m_s", vector(py, k.velocity_m_s.as_slice()))?;
        dict.set_item("attitude_rad", vector(py, k.attitude_rad.as_slice()))?;
        dict.set_item(
            "angular_velocity_rad_s",
            vector(py, k.angular_velocity_rad_s.as_slice()),
        )?;
        dict.set_item("quaternion_xyzw", vector(py, &k.quaternion_xyzw))?;
        Ok(dict)
    }

    /// Arm joint positions (rad) and rates (rad/s) now: from the state for the coupled
    /// model, from the prescribed motion the decoupled and corrected models replay (their
    /// state is the UAV alone), at the current time. Empty arrays for a bare UAV.
    #[getter]
    fn arm_state<'py>(&self, py: Python<'py>) -> PyResult<VectorPair<'py>> {
        let st = self.lock()?;
        let (q, v) = st.arm_state();
        Ok((vector(py, &q), vector(py, &v)))
    }

    /// Latest controller output U1 (N), U2, U3, U4 (N·m), shape (4,).
    #[getter]
    fn control_u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let st = self.lock()?;
        Ok(vector(py, st.control_output().as_slice()))
    }

    /// Rotor speeds now (rad/s), shape (rotors,), in the vehicle file's order.
    #[getter]
    fn rotor_speed_rad_s<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vector(py, &self.lock()?.rotors_now().0))
    }

    /// Rotor thrusts now (N), shape (rotors,).
    #[getter]
    fn rotor_thrust_n<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(vector(py, &self.lock()?.rotors_now().1))
    }

    /// The latest control sample's allocation: `(status, saturated_rotors)`, the status
    /// one of `RunResult.allocation_status_names` ("solved", "saturated", "fell_back").
    #[getter]
    fn allocation(&self) -> PyResult<(&'static str, u32)> {
        let (code, saturated) = self.lock()?.allocation_now();
        Ok((
            ALLOCATION_STATUS_NAMES[allocation_code(code) as usize],
            saturated,
        ))
    }

    /// Moves the position set-point (m, world, shape (3,)). The altitude loop always
    /// tracks z; x and y are tracked only when the position loop is on (scenario
    /// `compensation` = `position_hold` or `feed_forward_and_position_hold`): a new x or
    /// y without it warns (`UserWarning`) that it changes nothing; the set-point is held
    /// all the same (also where warnings are errors, `-W error`). Every setter raises
    /// `DivergenceError` once the run has diverged: it takes no more inputs.
    fn set_position_setpoint(&self, py: Python<'_>, position_m: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = real_vector(position_m, "position_m", 3, "3")?;
        let mut st = self.lock()?;
        let before = st.setpoint().position_m;
        let set = st.set_position_setpoint(Vector3::new(p[0], p[1], p[2]));
        set.map_err(|why| refused_input(py, &st, why))?;
        let moved_xy = (before.x, before.y) != (p[0], p[1]);
        if moved_xy && !st.controller().config().position_loop {
            let message = c"set_position_setpoint: x and y are tracked only with the position \
                loop on (compensation = \"position_hold\" or \"feed_forward_and_position_hold\"): \
                this set-point's x and y change nothing";
            let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
            drop(st);
            PyErr::warn(py, category.as_any(), message, 1)?;
        }
        Ok(())
    }

    /// The position set-point (m), shape (3,); starts at the scenario's initial position.
    #[getter]
    fn position_setpoint_m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let st = self.lock()?;
        Ok(vector(py, st.setpoint().position_m.as_slice()))
    }

    /// Sets the attitude set-points roll, pitch, yaw (rad, Z-Y-X): the attitude loops
    /// track them; with the position loop on, roll and pitch add to its output (a trim).
    /// They start level, at the initial yaw. `ValueError` for a value that is not finite,
    /// a roll or pitch at or past `limits.max_tilt_deg`, or a yaw other than 0 under the
    /// paper's UAV equations (they hold at heading 0); `DivergenceError` after a divergence.
    fn set_attitude_setpoint(
        &self,
        py: Python<'_>,
        roll_rad: f64,
        pitch_rad: f64,
        yaw_rad: f64,
    ) -> PyResult<()> {
        let mut st = self.lock()?;
        let set = st.set_attitude_setpoint(roll_rad, pitch_rad, yaw_rad);
        set.map_err(|why| refused_input(py, &st, why))
    }

    /// Gives the allocator `u = [U1 (N), U2, U3, U4 (N·m)]` (shape (4,)) at every control
    /// sample from the next one on, instead of the flight controller's output: thrust and
    /// body torques straight from an RL policy or your own controller (the flight
    /// controller does not run meanwhile). `None` hands control back to it. `control_u`
    /// reads what was given. It replaces a `set_rotor_speed_command`.
    #[pyo3(signature = (u))]
    fn set_control_input(&self, py: Python<'_>, u: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let u = match u {
            Some(u) => {
                let u = real_vector(u, "u", 4, "4")?;
                Some(nalgebra::Vector4::new(u[0], u[1], u[2], u[3]))
            }
            None => None,
        };
        let mut st = self.lock()?;
        let set = st.set_control_input(u);
        set.map_err(|why| refused_input(py, &st, why))
    }

    /// Holds rotor speed commands (rad/s, shape (rotor_count,), in the vehicle file's
    /// order) at every control sample from the next one on, in place of the flight
    /// controller and the allocator: motor-level control for an RL policy. Each command
    /// is limited to its rotor's speed range (`allocation` then says "saturated"), and
    /// the motors follow it with their lag; a failed rotor stays stopped. `control_u`
    /// reads the thrust and torques the limited commands give. `None` hands control back
    /// to the flight controller (as `set_control_input` does). `ValueError` for a wrong
    /// shape or an entry that is not finite.
    #[pyo3(signature = (speeds_rad_s))]
    fn set_rotor_speed_command(
        &self,
        py: Python<'_>,
        speeds_rad_s: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let mut st = self.lock()?;
        let speeds = match speeds_rad_s {
            Some(w) => Some(real_vector(
                w,
                "speeds_rad_s",
                st.rotor_count(),
                "rotor_count",
            )?),
            None => None,
        };
        let set = st.set_rotor_speed_command(speeds.as_deref());
        set.map_err(|why| refused_input(py, &st, why))
    }

    /// Holds the joint torques `torques` (N·m, or N for a prismatic joint; one per arm
    /// joint, in `arm_state`'s order) at every control sample from the next one on, in
    /// place of the arm's servo: an arm controller of your own. Each is limited to its
    /// joint's URDF effort limit (counted in `servo_saturation_s`), and the joints' stops
    /// at their position limits still act. `None` hands the arm back to the servo.
    /// `ValueError` unless the arm is torque-driven (`simulation.arm_drive = "servo"` in
    /// the coupled model), for a wrong shape or an entry that is not finite.
    #[pyo3(signature = (torques))]
    fn set_joint_torque_command(
        &self,
        py: Python<'_>,
        torques: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let mut st = self.lock()?;
        let n = st.log().joint_count();
        let torques = match torques {
            Some(tau) => Some(real_vector(tau, "torques", n, &n.to_string())?),
            None => None,
        };
        let set = st.set_joint_torque_command(torques.as_deref());
        set.map_err(|why| refused_input(py, &st, why))
    }

    /// Applies a wrench from outside (wind, a push, a tether) to the UAV body from the next
    /// step on, until changed: `force_n` (N) and `torque_n_m` (N·m, zeros when left out),
    /// each shape (3,), world axes, at the origin of the airframe's frame (the bare
    /// S1000's centre of mass), constant over each step, in every model. `None` for both removes
    /// it; the scenario's `[[disturbance]]`s act besides it, added to it, and stay. The log
    /// (`external_force_n`) shows it from the next sample on. `ValueError` for a wrong shape
    /// or an entry that is not finite.
    #[pyo3(signature = (force_n, torque_n_m=None))]
    fn set_external_wrench(
        &self,
        py: Python<'_>,
        force_n: Option<&Bound<'_, PyAny>>,
        torque_n_m: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let mut st = self.lock()?;
        let three = |x: Option<&Bound<'_, PyAny>>, name: &str| -> PyResult<[f64; 3]> {
            match x {
                Some(x) => {
                    let v = real_vector(x, name, 3, "3")?;
                    Ok([v[0], v[1], v[2]])
                }
                None => Ok([0.0; 3]),
            }
        };
        let wrench = match (force_n, torque_n_m) {
            (None, None) => None,
            (f, t) => Some((three(f, "force_n")?, three(t, "torque_n_m")?)),
        };
        let set = st.set_external_wrench(wrench);
        set.map_err(|why| refused_input(py, &st, why))
    }

    /// Number of rotors (the length of the rotor arrays).
    #[getter]
    fn rotor_count(&self) -> PyResult<usize> {
        Ok(self.lock()?.rotor_count())
    }

    /// The attitude set-points roll, pitch, yaw (rad), shape (3,).
    #[getter]
    fn attitude_setpoint_rad<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let st = self.lock()?;
        let s = st.setpoint();
        Ok(vector(py, &[s.roll_rad, s.pitch_rad, s.yaw_rad]))
    }

    /// Simulated time (s).
    #[getter]
    fn time_s(&self) -> PyResult<f64> {
        Ok(self.lock()?.time_s())
    }

    /// Steps taken.
    #[getter]
    fn step_count(&self) -> PyResult<u64> {
        Ok(self.lock()?.step_count())
    }

    /// Steps of the whole run.
    #[getter]
    fn total_steps(&self) -> PyResult<u64> {
        Ok(self.lock()?.total_steps())
    }

    /// Whether the run has reached its duration, or diverged (a further `step` raises
    /// that divergence again).
    #[getter]
    fn done(&self) -> PyResult<bool> {
        let st = self.lock()?;
        Ok(st.step_count() >= st.total_steps() || st.diverged())
    }

    /// Whether a step diverged (`done` is true then too, before the run's end).
    #[getter]
    fn diverged(&self) -> PyResult<bool> {
        Ok(self.lock()?.diverged())
    }

    /// RK4 step (s).
    #[getter]
    fn step_s(&self) -> PyResult<f64> {
        Ok(self.lock()?.scenario().file.simulation.step_s)
    }

    /// Model kind (`coupled`, `decoupled`, `corrected`).
    #[getter]
    fn model(&self) -> PyResult<&'static str> {
        Ok(self.lock()?.model_kind().name())
    }

    /// The scenario being simulated.
    #[getter]
    fn scenario(&self) -> PyResult<PyScenario> {
        Ok(PyScenario {
            scenario: self.lock()?.scenario().clone(),
        })
    }

    fn __repr__(&self) -> PyResult<String> {
        let st = self.lock()?;
        Ok(format!(
            "Simulator(scenario='{}', model='{}', step={}/{})",
            st.scenario().file.name,
            st.model_kind().name(),
            st.step_count(),
            st.total_steps()
        ))
    }
}

// ---- Comparison ---------------------------------------------------------------------------

/// The coupled (reference), decoupled and corrected models on one scenario.
#[pyclass(module = "aeromanip._aeromanip", name = "Comparison", frozen)]
pub struct PyComparison {
    scenario: String,
    runs: Py<PyDict>,
    errors: Py<PyDict>,
}

#[pymethods]
impl PyComparison {
    /// Pickling: its runs pickle as `RunResult`s do, its errors as the dict they are.
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let (py, this) = (slf.py(), slf.get());
        let parts = (
            this.scenario.clone(),
            this.runs.clone_ref(py),
            this.errors.clone_ref(py),
        );
        Ok((
            slf.get_type().getattr("_from_parts")?,
            parts.into_pyobject(py)?,
        ))
    }

    /// A comparison of its parts, for unpickling.
    #[staticmethod]
    fn _from_parts(scenario: String, runs: Py<PyDict>, errors: Py<PyDict>) -> Self {
        PyComparison {
            scenario,
            runs,
            errors,
        }
    }

    /// Scenario name.
    #[getter]
    fn scenario(&self) -> &str {
        &self.scenario
    }

    /// `{"coupled": RunResult, "decoupled": RunResult, "corrected": RunResult}`.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> Bound<'py, PyDict> {
        self.runs
            .bind(py)
            .copy()
            .unwrap_or_else(|_| PyDict::new(py))
    }

    /// Errors against the coupled model, `{"decoupled": {...}, "corrected": {...}}`, each
    /// with the paper's `final_lateral_error_m`, `final_lateral_relative_error` (None when
    /// the coupled model drifts less than 1 mm), `max_lateral_error_m`, `max_roll_error_deg`,
    /// `max_altitude_error_m`, and for an arm moving in any plane
    /// `final_horizontal_error_m`, `final_horizontal_relative_error`,
    /// `max_horizontal_error_m` and `max_attitude_error_deg` (roll, pitch and yaw).
    #[getter]
    fn errors<'py>(&self, py: Python<'py>) -> Bound<'py, PyDict> {
        self.errors
            .bind(py)
            .copy()
            .unwrap_or_else(|_| PyDict::new(py))
    }

    fn __getitem__<'py>(&self, py: Python<'py>, model: &str) -> PyResult<Bound<'py, PyAny>> {
        self.runs
            .bind(py)
            .get_item(model)?
            .ok_or_else(|| pyo3::exceptions::PyKeyError::new_err(model.to_string()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Comparison(scenario='{}', models=['coupled', 'decoupled', 'corrected'])",
            self.scenario
        )
    }
}

// ---- functions ----------------------------------------------------------------------------

/// Loads a scenario: `load_scenario(name_or_path, *, overrides=None, **keywords)`: a
/// shipped name, a scenario file, or an MCAP log of aeromanip's (the scenario it ran,
/// every setting and override, so that the run can be made again bit for bit). A setting
/// that a run would refuse raises `ScenarioError` here.
#[pyfunction]
#[pyo3(signature = (name_or_path, /, *, overrides = None, **keywords))]
pub fn load_scenario(
    name_or_path: &Bound<'_, PyAny>,
    overrides: Option<&Bound<'_, PyAny>>,
    keywords: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyScenario> {
    let scenario = scenario_arg(name_or_path, overrides, keywords)?;
    Ok(PyScenario {
        scenario: crate::scenario::runnable(name_or_path.py(), scenario)?,
    })
}

/// Names of the shipped scenarios.
#[pyfunction]
pub fn scenario_names() -> Vec<&'static str> {
    aeromanip_core::assets::scenario_names()
}

/// Runs a scenario to the end: `run(scenario, *, progress=None, overrides=None, **keywords)`.
/// `scenario` is a shipped name, a file, an MCAP log of aeromanip's or a `Scenario`;
/// `overrides` and `keywords` as for `load_scenario`. `progress(done_steps, total_steps)`,
/// if given, is called every few thousand steps and at the end; an exception it raises
/// (or Ctrl-C) stops the run. Returns the `RunResult`; a run that diverges raises
/// `DivergenceError`, whose `result` is the flight up to the divergence.
#[pyfunction]
#[pyo3(signature = (scenario, /, *, progress = None, overrides = None, **keywords))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    progress: Option<Py<PyAny>>,
    overrides: Option<&Bound<'_, PyAny>>,
    keywords: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyRunResult> {
    let sc = scenario_arg(scenario, overrides, keywords)?;
    refuse_settings_without_effect(overrides, keywords, &sc)?;
    let mut sim = py.detach(|| Simulation::new(&sc)).map_err(to_py_err)?;
    run_checked(py, &mut sim, progress).map_err(|e| with_run_so_far(py, e, &sim))?;
    Ok(PyRunResult::new(sim.into(), sc))
}

/// Runs the coupled, decoupled and corrected models of a scenario in parallel.
#[pyfunction]
#[pyo3(signature = (scenario, /, *, threads = None, overrides = None, **keywords))]
pub fn compare(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    threads: Option<i64>,
    overrides: Option<&Bound<'_, PyAny>>,
    keywords: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyComparison> {
    let (list, _) = collect_overrides(overrides, keywords)?;
    if sets_model(&list) {
        return Err(PyTypeError::new_err(
            "compare runs the coupled, decoupled and corrected models: 'model' cannot be set",
        ));
    }
    let sc = scenario_arg(scenario, overrides, keywords)?;
    let threads = thread_count(threads)?.min(3);
    let scenarios = comparison_scenarios(&sc);
    let mut outcomes = batch(py, &scenarios, threads, None)?;
    // `from_runs` raises the first failure, in model order: with that model's flight so
    // far, if it diverged.
    let first_failure = outcomes.iter().position(Result::is_err);
    let so_far = first_failure.and_then(|i| match &mut outcomes[i] {
        Err(failed) => (failed.so_far.take()).map(|r| PyRunResult::new(*r, scenarios[i].clone())),
        Ok(_) => None,
    });
    let runs = outcomes
        .into_iter()
        .map(|o| o.map_err(|failed| failed.error));
    let comparison =
        Comparison::from_runs(&sc, runs).map_err(|e| with_result(py, to_py_err(e), so_far))?;
    let errors = PyDict::new(py);
    for kind in [ModelKind::Decoupled, ModelKind::Corrected] {
        errors.set_item(kind.name(), serde_to_py(py, &comparison.error(kind))?)?;
    }
    let run_dict = PyDict::new(py);
    for ((kind, result), scenario) in comparison.runs.into_iter().zip(scenarios) {
        run_dict.set_item(
            kind.name(),
            Bound::new(py, PyRunResult::new(result, scenario))?,
        )?;
    }
    Ok(PyComparison {
        scenario: comparison.scenario,
        runs: run_dict.unbind(),
        errors: errors.unbind(),
    })
}

/// Runs many scenarios on `threads` threads (None: one per core) with the GIL released;
/// results in input order, each identical to a serial run. A failed run raises its error,
/// or with `return_exceptions=True` takes its place in the list as the exception; either
/// names the run by its index (`scenarios[2]: …`; a `DivergenceError`'s `reason` starts
/// with it, and its `result` is that run's flight up to the divergence). An item that is
/// not a scenario (an unknown name, a bad file) raises before any run starts, naming its
/// index, whatever `return_exceptions` says: it is bad input, not a run. So does a
/// setting every run checks at its start (a negative payload, a trajectory past a
/// joint's limits) in a name or file given here, unless `return_exceptions=True`, where
/// it takes that run's place (a `Scenario` object with one cannot be made: its
/// `load_scenario` raised already).
/// `progress(done_runs, total_runs)`, if given, is called as runs finish (looked at every
/// 50 ms) and at the end; an exception from it, or Ctrl-C, stops the batch and is raised.
#[pyfunction]
#[pyo3(signature = (scenarios, /, *, threads = None, return_exceptions = false, progress = None))]
pub fn run_batch<'py>(
    py: Python<'py>,
    scenarios: &Bound<'py, PyAny>,
    threads: Option<i64>,
    return_exceptions: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyList>> {
    let threads = thread_count(threads)?;
    check_progress(py, progress.as_ref(), "progress(done_runs, total_runs)")?;
    if scenarios.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(
            "scenarios: a list of scenarios (names, paths or Scenario objects), not one str; \
             run() takes a single scenario",
        ));
    }
    let mut list = Vec::new();
    for (i, item) in scenarios.try_iter()?.enumerate() {
        let item = item?;
        list.push(scenario_arg(&item, None, None).map_err(|e| indexed(py, i, e))?);
    }
    if !return_exceptions {
        // What a run would refuse at its start, before any run: a sweep with one bad
        // point fails at once, not after the others have run.
        let refused = py.detach(|| {
            (list.iter().enumerate())
                .find_map(|(i, scenario)| Simulation::new(scenario).err().map(|e| (i, e)))
        });
        if let Some((i, e)) = refused {
            return Err(indexed(py, i, to_py_err(e)));
        }
    }
    let outcomes = batch(py, &list, threads, progress.as_ref())?;
    let out = PyList::empty(py);
    for (i, (outcome, scenario)) in outcomes.into_iter().zip(list).enumerate() {
        // Which run diverged, as `compare` says which model did.
        let named = |e: SimError| match e {
            SimError::Diverged { time_s, reason } => SimError::Diverged {
                time_s,
                reason: format!("scenarios[{i}] ({}): {reason}", scenario.file.name),
            },
            e => e,
        };
        // A setting refused at the start of the run (a payload too heavy to lift) is
        // named by its index, as an item that fails to load is.
        let to_error = |e: SimError| match e {
            e @ SimError::Diverged { .. } => to_py_err(e),
            e => indexed(py, i, to_py_err(e)),
        };
        let failed = match outcome {
            Ok(result) => {
                out.append(Bound::new(py, PyRunResult::new(result, scenario))?)?;
                continue;
            }
            Err(FailedRun { error, so_far }) => {
                let error = to_error(named(error));
                let so_far = so_far.map(|r| PyRunResult::new(*r, scenario));
                with_result(py, error, so_far)
            }
        };
        match return_exceptions {
            true => out.append(failed.into_value(py))?,
            false => return Err(failed),
        }
    }
    Ok(out)
}

/// `e` with its message prefixed by `scenarios[i]: ` (its type kept, `e` as its cause).
fn indexed(py: Python<'_>, i: usize, e: PyErr) -> PyErr {
    let message = format!("scenarios[{i}]: {}", e.value(py));
    let new = PyErr::from_type(e.get_type(py), message);
    new.set_cause(py, Some(e));
    new
}

/// `Simulator.step`'s `n`: an int ≥ 0; one past `u64` runs to the end all the same (the
/// end comes first), rather than raising an `OverflowError` that does not name `n`.
fn step_count_arg(n: &Bound<'_, PyAny>) -> PyResult<u64> {
    // Any integer, NumPy's included (`operator.index`), but not a bool.
    let index = n.py().import("operator")?.getattr("index")?;
    let not_an_int =
        || PyTypeError::new_err(format!("n must be an int (steps), got {}", type_name(n)));
    let n = match index.call1((n,)) {
        _ if n.is_instance_of::<pyo3::types::PyBool>() => return Err(not_an_int()),
        Ok(i) => i,
        // Only "not an integer" is renamed: what a user's `__index__` raised stays.
        Err(e) if e.is_instance_of::<PyTypeError>(n.py()) => return Err(not_an_int()),
        Err(e) => return Err(e),
    };
    if n.lt(0)? {
        return Err(PyValueError::new_err(format!(
            "n = {n}: must be >= 0 steps"
        )));
    }
    Ok(n.extract::<u64>().unwrap_or(u64::MAX))
}

/// Number of threads `run_batch` uses by default (the machine's parallelism).
#[pyfunction]
pub fn default_thread_count() -> usize {
    default_threads()
}
