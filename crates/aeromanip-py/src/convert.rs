//! NumPy in and out: validated float64 copies of arguments, fresh arrays for results.
//!
//! Every array argument goes through [`real_vector`]: any real array-like (NumPy array of a
//! float or integer dtype, list, tuple) is accepted and converted to float64; a wrong shape
//! raises `ValueError`, a non-numeric dtype (bool, complex, object, strings) `TypeError`,
//! a NaN or infinity `ValueError`, each naming the argument and the expected shape. Results
//! are new arrays owned by Python: nothing returned aliases Rust memory.

use numpy::{
    PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// Copies `obj` into a `Vec<f64>` after checking it is a real array of exactly `shape`.
/// `shape_text` describes the shape in messages, e.g. `"(nq,) = (10,)"`.
pub fn real_array(
    obj: &Bound<'_, PyAny>,
    name: &str,
    shape: &[usize],
    shape_text: &str,
) -> PyResult<Vec<f64>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let array = if obj.is_instance_of::<PyUntypedArray>() {
        obj.clone()
    } else {
        np.call_method1("asarray", (obj,)).map_err(|e| {
            PyTypeError::new_err(format!(
                "{name} must be a real array of shape {shape_text}: {e}"
            ))
        })?
    };
    let array = array.cast::<PyUntypedArray>().map_err(|_| {
        PyTypeError::new_err(format!("{name} must be a real array of shape {shape_text}"))
    })?;
    let dtype = array.dtype();
    let kind = dtype.kind();
    if !matches!(kind, b'f' | b'i' | b'u') {
        return Err(PyTypeError::new_err(format!(
            "{name} must have a real numeric dtype (float or integer), got dtype {}",
            dtype
                .str()
                .map(|s| s.to_string())
                .unwrap_or_else(|_| "?".into())
        )));
    }
    if array.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape {shape_text}, got {}",
            shape_repr(array.shape())
        )));
    }
    // A no-op for C-contiguous float64; a converted copy otherwise.
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    let contiguous = np
        .getattr("ascontiguousarray")?
        .call((array,), Some(&kwargs))?;
    let contiguous = contiguous
        .cast::<PyArrayDyn<f64>>()
        .map_err(|_| PyTypeError::new_err(format!("{name}: cannot convert to float64")))?;
    if !contiguous.is_c_contiguous() {
        return Err(PyValueError::new_err(format!(
            "{name}: could not make a C-contiguous copy"
        )));
    }
    let values = contiguous
        .readonly()
        .as_slice()
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?
        .to_vec();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        let index = unravel(i, shape);
        return Err(PyValueError::new_err(format!(
            "{name}{index} = {} is not finite",
            values[i]
        )));
    }
    Ok(values)
}

/// A real vector of length `len`; `len_name` names the length in messages (`"nq"`).
pub fn real_vector(
    obj: &Bound<'_, PyAny>,
    name: &str,
    len: usize,
    len_name: &str,
) -> PyResult<Vec<f64>> {
    // `(nv,) = (9,)` for a size with a name; `(3,)` once for a literal one.
    let shape = match len_name == len.to_string() {
        true => format!("({len},)"),
        false => format!("({len_name},) = ({len},)"),
    };
    real_array(obj, name, &[len], &shape)
}

/// `(3, 4)` as Python prints shapes.
fn shape_repr(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `[i]` or `[i, j]` of flat index `flat` in a C-ordered array of `shape`.
fn unravel(mut flat: usize, shape: &[usize]) -> String {
    let mut index = vec![0; shape.len()];
    for (k, n) in shape.iter().enumerate().rev() {
        if *n > 0 {
            index[k] = flat % n;
            flat /= n;
        }
    }
    format!(
        "[{}]",
        index
            .iter()
            .map(|i| i.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// A new 1-D float64 array.
pub fn vector<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// A new `(rows, cols)` array from row-major `values`.
pub fn matrix<'py, T: numpy::Element>(
    py: Python<'py>,
    values: Vec<T>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<T>>> {
    debug_assert_eq!(values.len(), rows * cols);
    PyArray1::from_vec(py, values).reshape([rows, cols])
}

/// A new `(n, N)` array from rows of `N`.
pub fn rows<'py, const N: usize>(
    py: Python<'py>,
    values: &[[f64; N]],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    matrix(
        py,
        values.iter().flatten().copied().collect(),
        values.len(),
        N,
    )
}

/// A `(nrows, ncols)` matrix from an nalgebra matrix (column-major inside).
pub fn dmatrix<'py>(
    py: Python<'py>,
    m: &nalgebra::DMatrix<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let (r, c) = m.shape();
    let mut values = Vec::with_capacity(r * c);
    for i in 0..r {
        for j in 0..c {
            values.push(m[(i, j)]);
        }
    }
    matrix(py, values, r, c)
}

/// A serde value as the Python object `json.loads` gives for its JSON: dicts in field
/// order, ints, floats, str, None for absent options (and for non-finite floats, which
/// JSON cannot carry).
pub fn serde_to_py<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// The name of `obj`'s type, for messages ("got int").
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// A Python value as a TOML value for a scenario override of `key`: bool, int, float, str,
/// lists/tuples/arrays of those, dicts with string keys (an entry of None left out).
/// NumPy scalars and `os.PathLike` paths are accepted.
pub fn py_to_toml(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    let unsupported = || {
        let type_name = type_name(obj);
        PyTypeError::new_err(format!("override '{key}': values must be bool, int, float, str, os.PathLike, lists or dicts of those, got {type_name}"))
    };
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj
            .extract::<i64>()
            .map(toml::Value::Integer)
            .map_err(|e| PyValueError::new_err(format!("override '{key}': {e}")));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for item in obj.try_iter()? {
            items.push(py_to_toml(&item?, key)?);
        }
        return Ok(toml::Value::Array(items));
    }
    if let Ok(dict) = obj.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in dict.iter() {
            let k: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("override '{key}': table keys must be str"))
            })?;
            // An entry of None is left out: the field's default, as `to_dict` shows an
            // optional field that is not set (so its tables can be given back).
            if v.is_none() {
                continue;
            }
            let sub_key = format!("{key}.{k}");
            table.insert(k, py_to_toml(&v, &sub_key)?);
        }
        return Ok(toml::Value::Table(table));
    }
    // A path (`pathlib.Path`, for `arm`, `vehicle`): its text.
    if obj.hasattr("__fspath__")? {
        let path = obj.py().import("os")?.call_method1("fspath", (obj,))?;
        if path.is_instance_of::<PyString>() {
            return Ok(toml::Value::String(path.extract()?));
        }
    }
    // NumPy arrays and scalars: through their Python equivalents.
    if obj.hasattr("dtype")? && obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        if !plain.is(obj)
            && (plain.is_instance_of::<PyBool>()
                || plain.is_instance_of::<PyInt>()
                || plain.is_instance_of::<PyFloat>()
                || plain.is_instance_of::<PyList>())
        {
            return py_to_toml(&plain, key);
        }
    }
    Err(unsupported())
}
