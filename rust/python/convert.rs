//! Conversions between NumPy arrays and the core's types, and the mapping of core errors to
//! Python exceptions (all subclasses of `ValueError`).

use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::error::Error;

pyo3::create_exception!(ditsmpc._core, ParameterError, PyValueError, "A parameter or value is out of range, not finite, or of the wrong kind.");
pyo3::create_exception!(ditsmpc._core, ShapeError, PyValueError, "An array has the wrong shape.");
pyo3::create_exception!(ditsmpc._core, ModelError, PyValueError, "The linear model is unusable: a singular or badly conditioned C B.");

/// Maps a core error to its Python exception.
pub fn to_py(err: Error) -> PyErr {
    let msg = err.to_string();
    match err {
        Error::Parameter { .. } => ParameterError::new_err(msg),
        Error::Shape { .. } => ShapeError::new_err(msg),
        Error::Model { .. } => ModelError::new_err(msg),
    }
}

/// Extension for `Result<T, Error>` -> `PyResult<T>`.
pub trait IntoPyResult<T> {
    fn py(self) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for Result<T, Error> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

/// Any array-like of numbers as float64 (converted if needed), with its shape, row-major.
pub fn array(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|_| ParameterError::new_err(format!("{name}: expected an array of real numbers (converted to float64)")))?;
    let view = arr.as_array();
    Ok((view.shape().to_vec(), view.iter().copied().collect()))
}

/// A 1-D array of `len` entries (`None`: any length), finite.
pub fn vector(name: &str, obj: &Bound<'_, PyAny>, len: Option<usize>) -> PyResult<Vec<f64>> {
    let (shape, data) = array(name, obj)?;
    let ok = shape.len() == 1 && len.is_none_or(|n| shape[0] == n);
    if !ok {
        let expected = len.map_or("(n,)".to_string(), |n| format!("({n},)"));
        return Err(to_py(Error::shape(name, expected, format!("{shape:?}"))));
    }
    crate::error::check_finite(name, &data).py()?;
    Ok(data)
}

/// A 2-D array, finite, returned as (rows, cols, row-major data).
pub fn matrix(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<(usize, usize, Vec<f64>)> {
    let (shape, data) = array(name, obj)?;
    if shape.len() != 2 {
        return Err(to_py(Error::shape(name, "(rows, cols)", format!("{shape:?}"))));
    }
    crate::error::check_finite(name, &data).py()?;
    Ok((shape[0], shape[1], data))
}

pub fn to_array1<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from(v).into_pyarray(py)
}

/// A row-major `rows x cols` array.
pub fn to_array2<'py>(py: Python<'py>, rows: usize, cols: usize, v: Vec<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let a = Array2::from_shape_vec((rows, cols), v).map_err(|e| ShapeError::new_err(e.to_string()))?;
    Ok(a.into_pyarray(py))
}

/// A nalgebra matrix (column-major storage) as a NumPy array (row-major).
pub fn matrix_to_py<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, R, C>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    to_array2(py, R, C, m.transpose().as_slice().to_vec())
}

/// A Python value as JSON, for building configurations and scenarios from keywords.
pub fn to_json(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyString};
    use serde_json::Value;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract()?));
    }
    if obj.is_instance_of::<PyFloat>() {
        let x: f64 = obj.extract()?;
        return serde_json::Number::from_f64(x)
            .map(Value::Number)
            .ok_or_else(|| ParameterError::new_err(format!("{name}: must be finite, got {x}")));
    }
    // NumPy scalars and arrays, lists and tuples of numbers.
    let (shape, data) = array(name, obj)?;
    crate::error::check_finite(name, &data).py()?;
    let num = |x: f64| serde_json::Number::from_f64(x).map(Value::Number).unwrap_or(Value::Null);
    match shape.len() {
        // A NumPy integer scalar stays an integer (for `N`, `relinearize_every`, ...).
        0 => Ok(data.first().copied().map_or(Value::Null, |x| {
            if x.fract() == 0.0 && x.abs() < 9.0e15 { Value::from(x as i64) } else { num(x) }
        })),
        1 => Ok(Value::Array(data.into_iter().map(num).collect())),
        _ => Err(to_py(Error::shape(name, "a scalar or a 1-D list", format!("{shape:?}")))),
    }
}

/// A JSON value as a Python object (through the `json` module: plain dicts, lists, floats).
pub fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}
