//! `HydraulicArm` for Python: valve-controlled rotary actuators (rust/plant/hydraulic.rs) on a
//! rigid arm (`Arm2` or a one-joint `Pendulums`).

use pyo3::prelude::*;

use super::convert::{string, to_array1, IntoPyResult, ParameterError};
use super::flexible::per_joint;
use super::plant::{plant_arg, wrap_plant, PyPlant};
use crate::dynamic::{as_hydraulic, hydraulic, AnyPlant};
use crate::plant::hydraulic::{DEFAULTS, PARAMETERS};
use crate::plant::HydraulicModel;

/// A hydraulic arm on a rigid arm; see the stub for the documentation.
#[pyclass(name = "HydraulicArm", module = "ditsmpc._core", extends = PyPlant, frozen)]
pub struct PyHydraulicArm;

fn parts(slf: &PyRef<'_, PyHydraulicArm>) -> (AnyPlant, [Vec<f64>; 11], HydraulicModel) {
    let base = slf.as_super();
    as_hydraulic(&base.inner)
        .unwrap_or_else(|| (base.inner.clone(), Default::default(), HydraulicModel::Full))
}

fn parameter<'py>(
    slf: &PyRef<'py, PyHydraulicArm>,
    name: &str,
) -> Bound<'py, numpy::PyArray1<f64>> {
    let k = PARAMETERS.iter().position(|p| *p == name).unwrap_or(0);
    let values = parts(slf).1;
    to_array1(slf.py(), values[k].clone())
}

#[pymethods]
impl PyHydraulicArm {
    #[new]
    #[pyo3(signature = (rigid=None, displacement=None, total_volume=None, bulk_modulus=None, leakage=None, supply_pressure=None, discharge_coefficient=None, area_gradient=None, spool_travel=None, density=None, friction=None, pressure_loop=None, model=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        rigid: Option<&Bound<'_, PyAny>>,
        displacement: Option<&Bound<'_, PyAny>>,
        total_volume: Option<&Bound<'_, PyAny>>,
        bulk_modulus: Option<&Bound<'_, PyAny>>,
        leakage: Option<&Bound<'_, PyAny>>,
        supply_pressure: Option<&Bound<'_, PyAny>>,
        discharge_coefficient: Option<&Bound<'_, PyAny>>,
        area_gradient: Option<&Bound<'_, PyAny>>,
        spool_travel: Option<&Bound<'_, PyAny>>,
        density: Option<&Bound<'_, PyAny>>,
        friction: Option<&Bound<'_, PyAny>>,
        pressure_loop: Option<&Bound<'_, PyAny>>,
        model: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let rigid = match rigid {
            Some(r) if !r.is_none() => plant_arg(Some(r))?,
            _ => AnyPlant::Pendulums1(crate::plant::Pendulums::default()),
        };
        let n = rigid.n_joints();
        let model = match model {
            Some(m) if !m.is_none() => match string("model", m)?.as_str() {
                "full" => HydraulicModel::Full,
                "rigid" => HydraulicModel::Rigid,
                other => {
                    return Err(ParameterError::new_err(format!(
                        "model: expected \"full\" or \"rigid\", got {other:?}"
                    )))
                }
            },
            _ => HydraulicModel::Full,
        };
        let args = [
            displacement,
            total_volume,
            bulk_modulus,
            leakage,
            supply_pressure,
            discharge_coefficient,
            area_gradient,
            spool_travel,
            density,
            friction,
            pressure_loop,
        ];
        let mut values: [Vec<f64>; 11] = Default::default();
        for k in 0..PARAMETERS.len() {
            values[k] = per_joint(PARAMETERS[k], args[k], n, DEFAULTS[k])?;
        }
        let inner = hydraulic(&rigid, &values, model).py()?;
        Ok(PyClassInitializer::from(PyPlant { inner }).add_subclass(PyHydraulicArm))
    }

    #[getter]
    fn rigid<'py>(slf: PyRef<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        wrap_plant(py, parts(&slf).0)
    }
    #[getter]
    fn displacement<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "displacement")
    }
    #[getter]
    fn total_volume<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "total_volume")
    }
    #[getter]
    fn bulk_modulus<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "bulk_modulus")
    }
    #[getter]
    fn leakage<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "leakage")
    }
    #[getter]
    fn supply_pressure<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "supply_pressure")
    }
    #[getter]
    fn discharge_coefficient<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "discharge_coefficient")
    }
    #[getter]
    fn area_gradient<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "area_gradient")
    }
    #[getter]
    fn spool_travel<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "spool_travel")
    }
    #[getter]
    fn density<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "density")
    }
    #[getter]
    fn friction<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "friction")
    }
    #[getter]
    fn pressure_loop<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        parameter(&slf, "pressure_loop")
    }
    #[getter]
    fn model(slf: PyRef<'_, Self>) -> &'static str {
        match parts(&slf).2 {
            HydraulicModel::Full => "full",
            HydraulicModel::Rigid => "rigid",
        }
    }
}
