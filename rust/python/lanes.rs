//! `_lane_math`: the lane kernels (rust/lanes/) on a chosen path, so that the Python tests can
//! measure their accuracy against mpmath and compare the paths bit for bit. Private.

use numpy::PyArray1;
use pyo3::prelude::*;

use super::convert::{self, to_array1, to_py, IntoPyResult, ShapeError};
use crate::error::Error;
use crate::lanes::{pow, trig, Path};

/// `function` (`"sin"`, `"cos"` or `"pow"`, the last `x^y` by `pow_positive`) of every entry of
/// the 1-D array `x` (any real values, also non-finite) on `path` (`"scalar"`, `"sse2"`,
/// `"avx2"`, `"avx512"`, `"best"`). `y` is required for `"pow"` and refused otherwise.
#[pyfunction]
#[pyo3(name = "_lane_math", signature = (function, x, y=None, path="scalar"))]
pub fn lane_math<'py>(
    py: Python<'py>,
    function: &str,
    x: &Bound<'py, PyAny>,
    y: Option<&Bound<'py, PyAny>>,
    path: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (shape, x) = convert::array("x", x)?;
    if shape.len() != 1 {
        return Err(ShapeError::new_err(format!(
            "x: expected a 1-D array, got shape {shape:?}"
        )));
    }
    let path = Path::from_name(path).ok_or_else(|| {
        let names: Vec<String> = Path::ALL
            .iter()
            .map(|p| format!("{:?}", p.name()))
            .collect();
        to_py(Error::parameter(
            "path",
            format!("expected one of {} or \"best\"", names.join(", ")),
        ))
    })?;
    let y = y.map(|v| convert::real("y", v)).transpose()?;
    let mut out = vec![0.0; x.len()];
    match (function, y) {
        ("sin" | "cos", None) => {
            let mut other = vec![0.0; x.len()];
            let (s, c) = if function == "sin" {
                (&mut out, &mut other)
            } else {
                (&mut other, &mut out)
            };
            py.detach(|| trig::sin_cos_slice(path, &x, s, c)).py()?;
        }
        ("pow", Some(y)) => py.detach(|| pow::pow_slice(path, &x, y, &mut out)).py()?,
        ("sin" | "cos", Some(_)) => {
            return Err(to_py(Error::parameter("y", "only \"pow\" takes y")));
        }
        ("pow", None) => return Err(to_py(Error::parameter("y", "\"pow\" needs y"))),
        _ => {
            return Err(to_py(Error::parameter(
                "function",
                "expected \"sin\", \"cos\" or \"pow\"",
            )))
        }
    }
    Ok(to_array1(py, out))
}
