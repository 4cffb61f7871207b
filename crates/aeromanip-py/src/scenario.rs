//! `Scenario`: a scenario file (shipped name or path) with its overrides applied.
//!
//! Overrides come as keywords with units in their names (`duration_s=2.0`,
//! `payload_kg=0.2`, `model="decoupled"`), mapped to the dotted keys of the scenario file
//! by [`KEYWORDS`], or as a generic `overrides={"dotted.key": value}` dict.

use crate::convert::{py_to_toml, serde_to_py, type_name};
use crate::errors::to_py_err;
use aeromanip_core::assets;
use aeromanip_core::sim::{with_named_allocator, NamedAllocator, Scenario};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyString};
use std::path::PathBuf;

/// What `Scenario.__reduce__` gives pickle: TOML text, source name and the user's files.
type Pickled = (String, String, Vec<(PathBuf, String)>);

/// Override keywords and the dotted scenario keys they set.
pub const KEYWORDS: &[(&str, &str)] = &[
    ("duration_s", "simulation.duration_s"),
    ("step_s", "simulation.step_s"),
    ("control_rate_hz", "simulation.control_rate_hz"),
    ("log_rate_hz", "simulation.log_rate_hz"),
    ("model", "simulation.model"),
    ("uav_model", "simulation.uav_model"),
    ("arm_drive", "simulation.arm_drive"),
    ("compensation", "simulation.compensation"),
    ("allocator", "allocator"),
    ("payload_kg", "payload.mass_kg"),
    ("payload_attach_s", "payload.attach_at_s"),
    ("initial_position_m", "initial.position_m"),
    ("initial_joint_positions_deg", "initial.joint_positions_deg"),
    ("initial_joint_positions", "initial.joint_positions"),
    ("initial_velocity_m_s", "initial.velocity_m_s"),
    ("initial_attitude_deg", "initial.attitude_deg"),
    (
        "initial_angular_velocity_deg_s",
        "initial.angular_velocity_deg_s",
    ),
    ("arm", "arm"),
    ("mount_xyz_m", "mount_xyz_m"),
    ("max_tilt_deg", "limits.max_tilt_deg"),
    ("max_excursion_m", "limits.max_excursion_m"),
];

/// Dotted-key overrides, in order.
pub type Overrides = Vec<(String, toml::Value)>;

/// The dotted-key overrides of keyword arguments `kwargs` and a generic `overrides` dict,
/// and the allocator named by `allocator="qp"` or `"pseudo_inverse"`, which the scenario
/// applies first (`sim::with_named_allocator`) so that `allocator.qp.*` overrides refine
/// it.
pub fn collect_overrides(
    overrides: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<(Overrides, Option<NamedAllocator>)> {
    let mut out: Overrides = Vec::new();
    let mut named_allocator = None;
    if let Some(given) = overrides {
        // Any mapping (a dict, a `MappingProxyType`), as the stub says; a list of pairs
        // is the usual slip, named as such.
        let d = given.cast::<pyo3::types::PyMapping>().map_err(|_| {
            PyTypeError::new_err(format!(
                "overrides: a mapping of dotted scenario keys to values, e.g. \
                 {{'simulation.step_s': 0.002}}; got {}",
                crate::convert::type_name(given)
            ))
        })?;
        for item in d.items()?.iter() {
            let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(
                    "overrides: keys must be dotted scenario keys (str), e.g. 'simulation.step_s'",
                )
            })?;
            out.push((key.clone(), py_to_toml(&v, &key)?));
        }
    }
    if let Some(d) = kwargs {
        for (k, v) in d.iter() {
            let word: String = k.extract()?;
            let Some((_, key)) = KEYWORDS.iter().find(|(w, _)| *w == word) else {
                let known: Vec<&str> = KEYWORDS.iter().map(|(w, _)| *w).collect();
                return Err(PyTypeError::new_err(format!(
                    "unexpected override keyword '{word}' (known: {}; give any other scenario field as overrides={{'dotted.key': value}})",
                    known.join(", ")
                )));
            };
            if out.iter().any(|(k, _)| k == key) {
                return Err(PyTypeError::new_err(format!(
                    "'{key}' is overridden twice (by keyword '{word}' and in overrides)"
                )));
            }
            let value = py_to_toml(&v, key)?;
            match (*key, value.as_str()) {
                ("allocator", Some("qp")) => named_allocator = Some(NamedAllocator::Qp),
                ("allocator", Some("pseudo_inverse")) => {
                    named_allocator = Some(NamedAllocator::PseudoInverse)
                }
                _ => out.push((key.to_string(), value)),
            }
        }
    }
    Ok((out, named_allocator))
}

/// A scenario from a `Scenario`, a shipped name or a path (str or os.PathLike) of a
/// scenario file or an MCAP log (the scenario it ran), with overrides applied.
pub fn scenario_arg(
    obj: &Bound<'_, PyAny>,
    overrides: Option<&Bound<'_, PyAny>>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Scenario> {
    let (list, named_allocator) = collect_overrides(overrides, kwargs)?;
    let py = obj.py();
    let (base, logged) = if let Ok(s) = obj.cast::<PyScenario>() {
        (s.borrow().scenario.clone(), false)
    } else {
        let text = name_or_path(obj)?;
        // An MCAP log of aeromanip's: the scenario it ran.
        match py.detach(|| aeromanip_cli::mcap_info::logged_scenario(&text)) {
            Some(logged) => {
                let logged = logged.map_err(crate::errors::ScenarioError::new_err)?;
                warn_each(py, &logged.notes)?;
                (logged.scenario, true)
            }
            None => (
                py.detach(|| Scenario::load(&text)).map_err(to_py_err)?,
                false,
            ),
        }
    };
    let list =
        with_named_allocator(&base.file.allocator, named_allocator, list).map_err(to_py_err)?;
    let scenario = match list.is_empty() {
        true => base,
        false => py
            .detach(|| base.with_overrides(&list))
            .map_err(to_py_err)?,
    };
    if logged {
        warn_each(py, &aeromanip_cli::mcap_info::changed_copy_notes(&scenario))?;
    }
    Ok(scenario)
}

/// `scenario` if a run of it would start: a setting a run refuses (a negative payload, a
/// duration of no whole step, an initial joint position past a limit, an arm that cannot
/// be lifted) raises `ScenarioError` where the scenario is made, on the caller's line,
/// not where it is run. The check is building the run itself (its log reserved, not
/// written): no second list of rules to drift from the run's.
pub fn runnable(py: Python<'_>, scenario: Scenario) -> PyResult<Scenario> {
    py.detach(|| aeromanip_core::sim::Simulation::new(&scenario).map(drop))
        .map_err(to_py_err)?;
    Ok(scenario)
}

/// Each of `notes` as a `UserWarning` (of the caller's line).
fn warn_each(py: Python<'_>, notes: &[String]) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for note in notes {
        // A note is text of ours, without NUL; one with it would be cut there.
        let text = std::ffi::CString::new(note.replace('\0', "")).unwrap_or_default();
        PyErr::warn(py, category.as_any(), &text, 1)?;
    }
    Ok(())
}

/// A shipped scenario name or a path, from str, bytes (UTF-8) or os.PathLike.
fn name_or_path(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    if obj.is_instance_of::<PyString>() {
        return obj.extract();
    }
    let py = obj.py();
    let fspath = py.import("os")?.getattr("fspath")?;
    let path = fspath.call1((obj,)).map_err(|_| {
        PyTypeError::new_err(format!(
            "scenario must be a Scenario, a shipped scenario name or a path, got {}",
            type_name(obj)
        ))
    })?;
    // os.fspath gives bytes for a bytes path: its text when that is UTF-8.
    let text = match path.cast::<PyBytes>() {
        Ok(bytes) => std::str::from_utf8(bytes.as_bytes())
            .map(str::to_owned)
            .map_err(drop),
        Err(_) => path.extract::<String>().map_err(drop),
    };
    text.map_err(|()| {
        let shown = path.repr().map(|r| r.to_string()).unwrap_or_default();
        PyValueError::new_err(format!("scenario path {shown} is not valid UTF-8"))
    })
}

/// A scenario: what to simulate, with which vehicle, arm, gains and options.
///
/// `Scenario(name_or_path, *, overrides=None, **keywords)`: a shipped name (see
/// `scenario_names()`) or a TOML file, with keyword overrides (`OVERRIDE_KEYWORDS` maps
/// each to its field) and any other field as `overrides={"dotted.key": value}`:
///
/// - run: `duration_s`, `step_s`, `control_rate_hz`, `log_rate_hz`, `model`, `uav_model`
///   (the decoupled models' UAV equations), `arm_drive` (the coupled model's),
///   `compensation`, `allocator`;
/// - payload: `payload_kg`, `payload_attach_s`;
/// - start: `initial_position_m` and `initial_velocity_m_s` (world axes),
///   `initial_attitude_deg` (roll, pitch, yaw, Z-Y-X), `initial_angular_velocity_deg_s`
///   (body axes), `initial_joint_positions_deg`, `initial_joint_positions` (rad, or m for
///   a prismatic joint);
/// - robot and limits: `arm` (a URDF path), `mount_xyz_m`, `max_tilt_deg`,
///   `max_excursion_m`.
///
/// A field that applies to other models only (`uav_model` on a coupled scenario) is kept,
/// for `compare`; a single run ignores it, and its summary says what ran (`run` refuses
/// such a keyword given to it directly).
#[pyclass(module = "aeromanip._aeromanip", name = "Scenario", frozen)]
pub struct PyScenario {
    pub scenario: Scenario,
}

#[pymethods]
impl PyScenario {
    #[new]
    #[pyo3(signature = (name_or_path, /, *, overrides = None, **keywords))]
    fn py_new(
        name_or_path: &Bound<'_, PyAny>,
        overrides: Option<&Bound<'_, PyAny>>,
        keywords: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let scenario = scenario_arg(name_or_path, overrides, keywords)?;
        Ok(Self {
            scenario: runnable(name_or_path.py(), scenario)?,
        })
    }

    /// Names of the shipped scenarios.
    #[staticmethod]
    fn names() -> Vec<&'static str> {
        assets::scenario_names()
    }

    /// A scenario from TOML text (as `to_toml()` writes it); `source_name` names it in
    /// messages, and relative paths in it are relative to the working directory.
    #[staticmethod]
    #[pyo3(signature = (text, /, source_name = "<text>"))]
    fn from_toml(py: Python<'_>, text: &str, source_name: &str) -> PyResult<Self> {
        let scenario = py.detach(|| Scenario::from_toml_text(text, source_name));
        Ok(Self {
            scenario: scenario.map_err(to_py_err)?,
        })
    }

    /// Pickling (for multiprocessing): the scenario as its portable TOML text and the
    /// texts of the user's files it was built from, which the copy reads instead of the
    /// files (as a run made again from a log does): a worker runs what was pickled even
    /// where a file has changed since, or is not there.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Pickled)> {
        let this = slf.get();
        let text = this.scenario.to_toml().map_err(to_py_err)?;
        let files = (this.scenario.source_files.iter())
            .map(|(path, text)| (path.clone(), text.clone()))
            .collect();
        let from_record = slf.get_type().getattr("_from_record")?;
        Ok((
            from_record,
            (text, this.scenario.source_name.clone(), files),
        ))
    }

    /// Unpickling: the scenario of `text` with the user's files' texts `files`.
    #[staticmethod]
    fn _from_record(
        py: Python<'_>,
        text: &str,
        source_name: &str,
        files: Vec<(PathBuf, String)>,
    ) -> PyResult<Self> {
        let files = files.into_iter().collect();
        let scenario = py.detach(|| Scenario::from_record(text, source_name, files));
        Ok(Self {
            scenario: scenario.map_err(to_py_err)?,
        })
    }

    /// A copy with more overrides applied (same keywords as the constructor).
    #[pyo3(signature = (*, overrides = None, **keywords))]
    fn with_overrides(
        slf: &Bound<'_, Self>,
        overrides: Option<&Bound<'_, PyAny>>,
        keywords: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let scenario = scenario_arg(slf.as_any(), overrides, keywords)?;
        Ok(Self {
            scenario: runnable(slf.py(), scenario)?,
        })
    }

    /// Scenario name (e.g. `pick-place`).
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.file.name
    }

    /// What the scenario shows.
    #[getter]
    fn description(&self) -> &str {
        &self.scenario.file.description
    }

    /// Where it was loaded from, as error messages name it.
    #[getter]
    fn source_name(&self) -> &str {
        &self.scenario.source_name
    }

    /// Interaction model: `coupled`, `decoupled` or `corrected`.
    #[getter]
    fn model(&self) -> &'static str {
        self.scenario.file.simulation.model.name()
    }

    /// Simulated time (s).
    #[getter]
    fn duration_s(&self) -> f64 {
        self.scenario.file.simulation.duration_s
    }

    /// RK4 step (s).
    #[getter]
    fn step_s(&self) -> f64 {
        self.scenario.file.simulation.step_s
    }

    /// Every setting of the scenario file (after overrides) as nested dicts; absent
    /// optional sections are None. The vehicle and arm are named as `to_toml` names them
    /// (`shipped:…`, or an absolute path), so they load from any folder: the paths as
    /// written were relative to the scenario's.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serde_to_py(py, &self.scenario.portable_file())
    }

    /// The scenario file (after overrides) as TOML text that loads again from any folder:
    /// the vehicle and arm are named where they were found (`shipped:…` for a shipped
    /// asset, an absolute path for a file).
    fn to_toml(&self) -> PyResult<String> {
        self.scenario.to_toml().map_err(to_py_err)
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario('{}', model='{}', duration_s={})",
            self.scenario.file.name,
            self.model(),
            self.duration_s()
        )
    }
}
