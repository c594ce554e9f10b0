//! The pyo3 binding, compiled only with the `python` feature. Thin wrappers: every number is
//! computed by the core; this layer converts arrays, maps errors and releases the GIL. Every
//! list of names (laws, estimators, metrics) and every default comes from the core.

mod batch;
mod checks;
mod controller;
mod convert;
mod flexible;
mod hydraulic;
mod lanes;
mod plant;
mod qp;
mod serial;
mod simulate;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use convert::{ModelError, ParameterError, ShapeError};

/// The compiled core of ditsmpc.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("ParameterError", py.get_type::<ParameterError>())?;
    m.add("ShapeError", py.get_type::<ShapeError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add_class::<plant::PyPlant>()?;
    m.add_class::<plant::PyArm2>()?;
    m.add_class::<plant::PyPendulums>()?;
    m.add_class::<flexible::PyFlexibleJointArm>()?;
    m.add_class::<hydraulic::PyHydraulicArm>()?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<serial::PySerialArm>()?;
    m.add_function(wrap_pyfunction!(plant::zoh, m)?)?;
    m.add_function(wrap_pyfunction!(plant::plant_from_json, m)?)?;
    m.add("_plant_from_json", m.getattr("plant_from_json")?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(qp::constrained_qp, m)?)?;
    m.add_function(wrap_pyfunction!(lanes::lane_math, m)?)?;
    m.add_function(wrap_pyfunction!(batch::monte_carlo, m)?)?;
    m.add_function(wrap_pyfunction!(batch::lanes_taken_for, m)?)?;
    m.add_function(wrap_pyfunction!(batch::lane_width, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::metrics, m)?)?;
    m.add_function(wrap_pyfunction!(controller::default_config, m)?)?;
    m.add_function(wrap_pyfunction!(controller::preset_config, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::validate_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::reference_samples, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::scenario_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::check_batch_work, m)?)?;
    m.add("MAX_WORK", crate::scenario::MAX_WORK)?;
    m.add("MAX_BATCH_WORK", crate::scenario::MAX_BATCH_WORK)?;
    m.add(
        "STRUCTURED_ZOH_RANGE",
        crate::linear::structured::STRUCTURED_RANGE,
    )?;
    m.add_function(wrap_pyfunction!(checks::check_real, m)?)?;
    m.add_function(wrap_pyfunction!(checks::check_integer, m)?)?;
    m.add_function(wrap_pyfunction!(checks::check_boolean, m)?)?;
    m.add_function(wrap_pyfunction!(checks::check_string, m)?)?;
    m.add_function(wrap_pyfunction!(checks::check_array, m)?)?;
    m.add("MASTER_SEED", crate::simulate::MASTER_SEED)?;
    m.add("METHODS", controller::methods(py)?)?;
    let estimators: Vec<&str> = crate::control::estimator::EstimatorKind::ALL
        .iter()
        .map(|e| e.name())
        .collect();
    m.add("ESTIMATORS", PyTuple::new(py, estimators)?)?;
    let nominals: Vec<&str> = crate::control::law::Nominal::ALL
        .iter()
        .map(|v| v.name())
        .collect();
    m.add("NOMINAL_SEQUENCES", PyTuple::new(py, nominals)?)?;
    let metrics = PyDict::new(py);
    for (name, unit) in crate::metrics::METRICS {
        metrics.set_item(name, unit)?;
    }
    m.add("METRICS", metrics)?;
    m.add("MAX_THREADS", crate::monte_carlo::MAX_THREADS)?;
    Ok(())
}
