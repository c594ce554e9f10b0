//! `FlexibleJointArm` for Python: Spong's flexible-joint arm (rust/plant/flexible.rs) on a
//! rigid `Arm2` or one-joint `Pendulums`.

use pyo3::prelude::*;

use super::convert::{real, string, to_array1, vector, IntoPyResult, ParameterError};
use super::plant::{plant_arg, wrap_plant, PyPlant};
use crate::dynamic::{as_flexible, flexible, AnyPlant, FlexibleParameters};
use crate::plant::flexible as defaults;
use crate::plant::FlexModel;

/// Spong's flexible-joint arm on a rigid arm; see the stub for the documentation.
#[pyclass(name = "FlexibleJointArm", module = "ditsmpc._core", extends = PyPlant, frozen)]
pub struct PyFlexibleJointArm;

/// A per-joint parameter: a real number (every joint) or an array of `n` entries.
pub(super) fn per_joint(
    name: &str,
    obj: Option<&Bound<'_, PyAny>>,
    n: usize,
    default: f64,
) -> PyResult<Vec<f64>> {
    match obj {
        Some(o) if !o.is_none() => match real(name, o) {
            Ok(v) => Ok(vec![v; n]),
            Err(_) => vector(name, o, Some(n)),
        },
        _ => Ok(vec![default; n]),
    }
}

fn parts(slf: &PyRef<'_, PyFlexibleJointArm>) -> (AnyPlant, [Vec<f64>; 4], FlexModel) {
    let base = slf.as_super();
    as_flexible(&base.inner)
        .unwrap_or_else(|| (base.inner.clone(), Default::default(), FlexModel::Full))
}

#[pymethods]
impl PyFlexibleJointArm {
    #[new]
    #[pyo3(signature = (rigid=None, stiffness=None, damping=None, rotor_inertia=None, deflection_damping=None, model=None))]
    fn new(
        rigid: Option<&Bound<'_, PyAny>>,
        stiffness: Option<&Bound<'_, PyAny>>,
        damping: Option<&Bound<'_, PyAny>>,
        rotor_inertia: Option<&Bound<'_, PyAny>>,
        deflection_damping: Option<&Bound<'_, PyAny>>,
        model: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let rigid = plant_arg(rigid)?;
        let n = rigid.n_joints();
        let model = match model {
            Some(m) if !m.is_none() => match string("model", m)?.as_str() {
                "full" => FlexModel::Full,
                "rigid" => FlexModel::Rigid,
                other => {
                    return Err(ParameterError::new_err(format!(
                        "model: expected \"full\" or \"rigid\", got {other:?}"
                    )))
                }
            },
            _ => FlexModel::Full,
        };
        let stiffness = per_joint("stiffness", stiffness, n, defaults::DEFAULT_STIFFNESS)?;
        let damping = per_joint("damping", damping, n, defaults::DEFAULT_DAMPING)?;
        let rotor_inertia = per_joint(
            "rotor_inertia",
            rotor_inertia,
            n,
            defaults::DEFAULT_ROTOR_INERTIA,
        )?;
        let deflection_damping = per_joint("deflection_damping", deflection_damping, n, 0.0)?;
        let inner = flexible(
            &rigid,
            &FlexibleParameters {
                stiffness: &stiffness,
                damping: &damping,
                rotor_inertia: &rotor_inertia,
                deflection_damping: &deflection_damping,
                model,
            },
        )
        .py()?;
        Ok(PyClassInitializer::from(PyPlant { inner }).add_subclass(PyFlexibleJointArm))
    }

    #[getter]
    fn rigid<'py>(slf: PyRef<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let py = slf.py();
        wrap_plant(py, parts(&slf).0)
    }
    #[getter]
    fn stiffness<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        let [v, ..] = parts(&slf).1;
        to_array1(slf.py(), v)
    }
    #[getter]
    fn damping<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        let [_, v, ..] = parts(&slf).1;
        to_array1(slf.py(), v)
    }
    #[getter]
    fn rotor_inertia<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        let [_, _, v, _] = parts(&slf).1;
        to_array1(slf.py(), v)
    }
    #[getter]
    fn deflection_damping<'py>(slf: PyRef<'py, Self>) -> Bound<'py, numpy::PyArray1<f64>> {
        let [_, _, _, v] = parts(&slf).1;
        to_array1(slf.py(), v)
    }
    #[getter]
    fn model(slf: PyRef<'_, Self>) -> &'static str {
        match parts(&slf).2 {
            FlexModel::Full => "full",
            FlexModel::Rigid => "rigid",
        }
    }
}
