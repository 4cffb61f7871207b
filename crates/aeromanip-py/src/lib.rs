use pyo3::prelude::*;
#[pymodule]
fn _aeromanip(_m: &Bound<'_, PyModule>) -> PyResult<()> { Ok(()) }
