//! `Model`: a multibody model with its dynamics algorithms (RNEA, CRBA, ABA, kinematics).
#![allow(non_snake_case)]

use crate::convert::{dmatrix, matrix, real_vector, vector};
use crate::errors::{to_py_err, ModelError};
use crate::scenario::scenario_arg;
use aeromanip_core::algorithms::{aba, center_of_mass, crba, forward_kinematics, frame_pose, rnea};
use aeromanip_core::data::Data;
use aeromanip_core::model::{BaseKind, Model, UrdfSource};
use aeromanip_core::sim::assembly::coupled_model;
use aeromanip_core::sim::Scenario;
use aeromanip_core::spatial::Transform;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::PathBuf;

/// A multibody model and its workspace.
///
/// `q = [p_WB (3), quat_WB (x, y, z, w), joint angles]` for a floating base (joint angles
/// only for a fixed base); `v = [ω_B (3), v_B (3), joint rates]`, the base's spatial
/// velocity in body axes, angular first. Every array argument is a real array-like of the
/// stated shape (converted to float64); every result is a new float64 array.
#[pyclass(module = "aeromanip._aeromanip", name = "Model")]
pub struct PyModel {
    pub model: Model,
    data: Data,
    /// What the model was built from, to build it again when unpickled.
    recipe: Recipe,
}

/// The arguments of the constructor a model came from (`Model.__reduce__`).
enum Recipe {
    /// `from_urdf_string(text, floating_base=…, source_name=…)`.
    Urdf {
        text: String,
        floating_base: bool,
        source_name: String,
    },
    /// `from_scenario(…, payload_kg=…)` of the scenario of `toml` and the texts of the
    /// user's files it was built from (a pickled `Scenario`'s parts).
    Scenario {
        toml: String,
        source_name: String,
        files: Vec<(PathBuf, String)>,
        payload_kg: f64,
    },
}

impl PyModel {
    /// The coupled model of `sc` with `payload_kg` at the payload frame (`from_scenario`).
    fn of_scenario(sc: &Scenario, payload_kg: f64) -> PyResult<Self> {
        let model = coupled_model(sc, payload_kg).map_err(to_py_err)?;
        let recipe = Recipe::Scenario {
            toml: sc.to_toml().map_err(to_py_err)?,
            source_name: sc.source_name.clone(),
            files: sc.source_files.clone().into_iter().collect(),
            payload_kg,
        };
        Ok(Self::new(model, recipe))
    }

    fn new(model: Model, recipe: Recipe) -> Self {
        let data = Data::new(&model);
        Self {
            model,
            data,
            recipe,
        }
    }

    fn q(&self, q: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
        real_vector(q, "q", self.model.nq(), "nq")
    }

    fn v(&self, v: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
        real_vector(v, name, self.model.nv(), "nv")
    }

    /// Rejects a non-unit base quaternion (sizes and finiteness are already checked).
    fn check(&self, q: &[f64], v: Option<&[f64]>) -> PyResult<()> {
        let zeros;
        let v = match v {
            Some(v) => v,
            None => {
                zeros = vec![0.0; self.model.nv()];
                &zeros
            }
        };
        self.model
            .check_state(q, v)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

/// `values`, the result `name` of `function`, when every entry is finite: finite inputs
/// so large that the dynamics overflow give an error, not a silent NaN.
fn finite_result<'a>(function: &str, name: &str, values: &'a [f64]) -> PyResult<&'a [f64]> {
    match values.iter().position(|x| !x.is_finite()) {
        None => Ok(values),
        Some(k) => Err(PyValueError::new_err(format!(
            "{function}: {name}[{k}] = {}: the inputs overflow double precision",
            values[k]
        ))),
    }
}

/// `(4, 4)` homogeneous matrix of a transform.
fn homogeneous(X: &Transform) -> [f64; 16] {
    let (R, p) = (&X.rotation, &X.translation);
    [
        R[(0, 0)],
        R[(0, 1)],
        R[(0, 2)],
        p.x,
        R[(1, 0)],
        R[(1, 1)],
        R[(1, 2)],
        p.y,
        R[(2, 0)],
        R[(2, 1)],
        R[(2, 2)],
        p.z,
        0.0,
        0.0,
        0.0,
        1.0,
    ]
}

#[pymethods]
impl PyModel {
    /// Loads a URDF file, or a shipped one (`"shipped:urdf/arm_3dof.urdf"`); its root link
    /// becomes a floating base (`floating_base=True`) or is fixed to the world.
    #[staticmethod]
    #[pyo3(signature = (path, *, floating_base = true))]
    fn from_urdf(py: Python<'_>, path: PathBuf, floating_base: bool) -> PyResult<Self> {
        let base = if floating_base {
            BaseKind::Floating
        } else {
            BaseKind::Fixed
        };
        let model = py
            .detach(|| Model::from_urdf_file(&path, base))
            .map_err(to_py_err)?;
        // Read again for the recipe: the file just read as a URDF.
        let cannot_read =
            |e: String| ModelError::new_err(format!("cannot read URDF '{}': {e}", path.display()));
        let text = match aeromanip_core::assets::shipped(&path.display().to_string()) {
            Some(shipped) => shipped.map_err(cannot_read)?.to_string(),
            None => std::fs::read_to_string(&path).map_err(|e| cannot_read(e.to_string()))?,
        };
        let recipe = Recipe::Urdf {
            text,
            floating_base,
            source_name: path.display().to_string(),
        };
        Ok(Self::new(model, recipe))
    }

    /// Builds a model from URDF text; `source_name` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, *, floating_base = true, source_name = "<string>"))]
    fn from_urdf_string(text: &str, floating_base: bool, source_name: &str) -> PyResult<Self> {
        let base = if floating_base {
            BaseKind::Floating
        } else {
            BaseKind::Fixed
        };
        let src = UrdfSource::from_str(text, source_name)
            .map_err(|e| to_py_err(e.in_file(source_name)))?;
        let model = Model::from_urdf(&src, base).map_err(|e| to_py_err(e.in_file(source_name)))?;
        let recipe = Recipe::Urdf {
            text: text.into(),
            floating_base,
            source_name: source_name.into(),
        };
        Ok(Self::new(model, recipe))
    }

    /// The coupled model of a scenario: the airframe on a floating base with the arm
    /// mounted, and a point mass `payload_kg` at the payload frame when positive. The
    /// scenario's own payload is not in it (the run grasps it mid-flight): for the model
    /// while it is held, pass its mass, `payload_kg=scenario.to_dict()["payload"]["mass_kg"]`.
    #[staticmethod]
    #[pyo3(signature = (scenario, *, payload_kg = 0.0))]
    fn from_scenario(scenario: &Bound<'_, PyAny>, payload_kg: f64) -> PyResult<Self> {
        // The payload's range is the scenario's (`ScenarioError`, as `run(payload_kg=…)`).
        Self::of_scenario(&scenario_arg(scenario, None, None)?, payload_kg)
    }

    /// Pickling (multiprocessing) and `copy.deepcopy`: the model is built again from what
    /// it was built from (the URDF text, or the scenario as its portable TOML and the texts
    /// of the user's files it read).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let class = slf.get_type();
        match &slf.borrow().recipe {
            Recipe::Urdf {
                text,
                floating_base,
                source_name,
            } => Ok((
                class.getattr("_from_urdf_recipe")?,
                (text.clone(), *floating_base, source_name.clone()).into_pyobject(py)?,
            )),
            Recipe::Scenario {
                toml,
                source_name,
                files,
                payload_kg,
            } => Ok((
                class.getattr("_from_scenario_recipe")?,
                (
                    toml.clone(),
                    source_name.clone(),
                    files.clone(),
                    *payload_kg,
                )
                    .into_pyobject(py)?,
            )),
        }
    }

    /// `from_urdf_string` with positional arguments, for unpickling.
    #[staticmethod]
    fn _from_urdf_recipe(text: &str, floating_base: bool, source_name: &str) -> PyResult<Self> {
        Self::from_urdf_string(text, floating_base, source_name)
    }

    /// `from_scenario` of a scenario's TOML and its user's files, for unpickling.
    #[staticmethod]
    fn _from_scenario_recipe(
        toml: &str,
        source_name: &str,
        files: Vec<(PathBuf, String)>,
        payload_kg: f64,
    ) -> PyResult<Self> {
        let files = files.into_iter().collect();
        let sc = Scenario::from_record(toml, source_name, files).map_err(to_py_err)?;
        Self::of_scenario(&sc, payload_kg)
    }

    /// Name of the model (the URDF robot name).
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// Number of configuration coordinates.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq()
    }

    /// Number of velocity coordinates (degrees of freedom).
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv()
    }

    /// Number of bodies.
    #[getter]
    fn nbodies(&self) -> usize {
        self.model.body_count()
    }

    /// Whether the root body is on a free (floating-base) joint.
    #[getter]
    fn floating_base(&self) -> bool {
        self.model.has_floating_base()
    }

    /// Body names, in topological order (the rows of `forward_kinematics`).
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.model.bodies().iter().map(|b| b.name.clone()).collect()
    }

    /// Joint names; `joint_names[i]` moves body `i`.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Each joint's limits from its URDF `<limit>`, `{joint: {"lower", "upper",
    /// "effort", "velocity"}}`, in the joint's units (rad, rad/s, N·m; m, m/s, N for a
    /// prismatic joint); ±inf where none (the floating base's free joint has none).
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let out = PyDict::new(py);
        for joint in self.model.joints() {
            let l = &joint.limits;
            let limits = PyDict::new(py);
            limits.set_item("lower", l.lower)?;
            limits.set_item("upper", l.upper)?;
            limits.set_item("effort", l.effort)?;
            limits.set_item("velocity", l.velocity)?;
            out.set_item(&joint.name, limits)?;
        }
        Ok(out)
    }

    /// Names of the operational frames (merged fixed links, tool tips).
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames().iter().map(|f| f.name.clone()).collect()
    }

    /// Name of each entry of `v` (e.g. `base_link_free.wx`, `joint1`).
    #[getter]
    fn velocity_names(&self) -> Vec<String> {
        self.model.velocity_names()
    }

    /// Total mass (kg).
    #[getter]
    fn total_mass_kg(&self) -> f64 {
        self.model.total_mass()
    }

    /// Gravity acceleration in the world frame (m/s²), shape (3,).
    #[getter]
    fn gravity_m_s2<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, self.model.gravity.as_slice())
    }

    /// The neutral configuration (identity base pose, zero joint angles), shape (nq,).
    fn neutral_configuration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.model.neutral_configuration())
    }

    /// Inverse dynamics: generalised forces `tau = M(q) a + h(q, v)` (with gravity), shape (nv,).
    fn rnea<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        a: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v, a) = (self.q(q)?, self.v(v, "v")?, self.v(a, "a")?);
        self.check(&q, Some(&v))?;
        let tau = rnea(&self.model, &mut self.data, &q, &v, &a);
        Ok(vector(py, finite_result("rnea", "tau", tau.as_slice())?))
    }

    /// Joint-space mass matrix `M(q)`, shape (nv, nv).
    fn crba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(q)?;
        self.check(&q, None)?;
        let M = crba(&self.model, &mut self.data, &q);
        if let Some((k, x)) = M.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            let (r, c) = (k % M.nrows(), k / M.nrows());
            return Err(PyValueError::new_err(format!(
                "crba: M[{r}, {c}] = {x}: the inputs overflow double precision"
            )));
        }
        dmatrix(py, M)
    }

    /// Forward dynamics (articulated-body algorithm): accelerations `M⁻¹(tau − h)`, shape (nv,).
    fn aba<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        v: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (q, v, tau) = (self.q(q)?, self.v(v, "v")?, self.v(tau, "tau")?);
        self.check(&q, Some(&v))?;
        match aba(&self.model, &mut self.data, &q, &v, &tau) {
            Some(ddq) => Ok(vector(py, finite_result("aba", "ddq", ddq.as_slice())?)),
            None => Err(ModelError::new_err(format!(
                "model '{}': an articulated-body inertia is singular (a massless end body)",
                self.model.name
            ))),
        }
    }

    /// World pose of every body as homogeneous matrices `X_WB`, shape (nbodies, 4, 4):
    /// `X[i, :3, :3]` is body i's orientation, `X[i, :3, 3]` its origin (m).
    fn forward_kinematics<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let q = self.q(q)?;
        self.check(&q, None)?;
        forward_kinematics(&self.model, &mut self.data, &q);
        let nb = self.model.body_count();
        let values: Vec<f64> = self.data.X_world.iter().flat_map(homogeneous).collect();
        PyArray1::from_vec(py, values).reshape([nb, 4, 4])
    }

    /// World pose of the operational frame (or body) `name` as a (4, 4) homogeneous matrix.
    fn frame_pose<'py>(
        &mut self,
        py: Python<'py>,
        name: &str,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.q(q)?;
        self.check(&q, None)?;
        forward_kinematics(&self.model, &mut self.data, &q);
        let X = if let Some(f) = self.model.frame_index(name) {
            frame_pose(&self.model, &self.data, f)
        } else if let Some(b) = self.model.body_index(name) {
            self.data.X_world[b]
        } else {
            let bodies = self.model.bodies().iter().map(|b| b.name.as_str());
            let frames = self.model.frames().iter().map(|f| f.name.as_str());
            let known: Vec<&str> = bodies.chain(frames).collect();
            return Err(PyKeyError::new_err(format!(
                "no frame or body named '{name}' in model '{}'; it has {}",
                self.model.name,
                known.join(", ")
            )));
        };
        matrix(py, homogeneous(&X).to_vec(), 4, 4)
    }

    /// Total mass (kg) and world position of the centre of mass (m), shape (3,).
    fn center_of_mass<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<(f64, Bound<'py, PyArray1<f64>>)> {
        let q = self.q(q)?;
        self.check(&q, None)?;
        forward_kinematics(&self.model, &mut self.data, &q);
        let (mass, com) = center_of_mass(&self.model, &self.data);
        let com = finite_result("center_of_mass", "com", com.as_slice())?;
        Ok((mass, vector(py, com)))
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(name='{}', nq={}, nv={}, bodies={})",
            self.model.name,
            self.model.nq(),
            self.model.nv(),
            self.model.body_count()
        )
    }
}
