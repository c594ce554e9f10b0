//! `simulate` and `metrics` for Python. Long work runs with the GIL released.

use nalgebra::SVector;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::controller::PyController;
use super::convert::{matrix, to_array1, to_array2, to_py, IntoPyResult};
use crate::error::Error;
use crate::metrics::{MetricAccumulator, Metrics, METRICS};
use crate::scenario::Scenario;
use crate::simulate::RunResult;

type Array2<'py> = Bound<'py, numpy::PyArray2<f64>>;

/// The metrics as a dict, every name from `METRICS`, and the step count.
pub fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for ((name, _), value) in METRICS.iter().zip(m.values()) {
        d.set_item(*name, value)?;
    }
    d.set_item("steps", m.steps)?;
    Ok(d)
}

/// Checks a scenario (JSON) for the joint count of its reference (the plant's state length is
/// checked when it runs); returns its step count.
#[pyfunction]
pub fn validate_scenario(scenario: &str) -> PyResult<usize> {
    let sc = Scenario::from_json(scenario).py()?;
    sc.validate(sc.n_joints(), None).py()?;
    Ok(sc.n_steps())
}

/// Checks the work of `seeds` runs of a scenario (JSON) against the batch bound (seeds x
/// steps x substeps x (reference terms + disturbances + 1)), before a batch is split up (e.g.
/// for an executor).
#[pyfunction]
pub fn check_batch_work(scenario: &str, seeds: usize) -> PyResult<()> {
    let sc = Scenario::from_json(scenario).py()?;
    sc.validate(sc.n_joints(), None).py()?;
    sc.check_batch_work(seeds).py()
}

/// `(q_r, q_r')` at every step `k = 0..=n_steps`, each (n_steps + 1, 2), computed by the core.
#[pyfunction]
pub fn reference_samples<'py>(
    py: Python<'py>,
    scenario: &str,
) -> PyResult<(Array2<'py>, Array2<'py>)> {
    let sc = Scenario::from_json(scenario).py()?;
    let joints = sc.n_joints();
    sc.validate(joints, None).py()?;
    let n = sc.n_steps() + 1;
    let (mut q, mut dq) = (vec![0.0; joints * n], vec![0.0; joints * n]);
    for k in 0..n {
        let rows = k * joints..(k + 1) * joints;
        sc.reference_into(k, &mut q[rows.clone()], &mut dq[rows]);
    }
    Ok((to_array2(py, n, joints, q)?, to_array2(py, n, joints, dq)?))
}

/// One closed-loop run of `controller` on `scenario` (JSON) with `seed`; a dict of arrays
/// and metrics. The controller passed in is not changed. Ctrl-C stops the run
/// (`KeyboardInterrupt`).
#[pyfunction]
#[pyo3(signature = (controller, scenario, seed=0, record=true))]
pub fn simulate<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyController>,
    scenario: &str,
    seed: u64,
    record: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let sc = Scenario::from_json(scenario).py()?;
    // A copy taken under a short borrow: the run (GIL released) never holds the Python object,
    // so other threads may step the controller meanwhile.
    let ctrl = controller.borrow().inner.clone();
    let n = ctrl.n_joints();
    // On a worker thread, so that Ctrl-C stops the run (checked every few thousand steps).
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let res = super::batch::interruptible(
        py,
        &cancel,
        || ctrl.simulate(&sc, seed, record, &cancel),
        || Ok(()),
    )?;
    run_dict(py, res, n, sc.ts)
}

/// One run as a dict: success, message, failed_step, metrics, estimate_error, and (if recorded)
/// `t`, `q`, `dq` ((steps + 1) rows) and `tau`, `d`, `e`, `h`, `estimate`,
/// `lumped_disturbance` (steps rows).
/// `n` is the joint count (the arrays' second dimension).
pub fn run_dict<'py>(
    py: Python<'py>,
    res: RunResult,
    n: usize,
    ts: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("seed", res.seed)?;
    out.set_item("success", res.success)?;
    out.set_item("message", &res.message)?;
    out.set_item("failed_step", res.failed_step)?;
    out.set_item("metrics", metrics_dict(py, &res.metrics)?)?;
    out.set_item("estimate_error", res.estimate_error)?;
    let Some(t) = res.trajectory else {
        return Ok(out);
    };
    let steps = t.tau.len() / n;
    let time: Vec<f64> = (0..=steps).map(|k| k as f64 * ts).collect();
    out.set_item("t", to_array1(py, time))?;
    out.set_item("q", to_array2(py, steps + 1, n, t.q)?)?;
    out.set_item("dq", to_array2(py, steps + 1, n, t.dq)?)?;
    for (name, v) in [
        ("tau", t.tau),
        ("d", t.d),
        ("e", t.e),
        ("h", t.h),
        ("estimate", t.estimate),
        ("lumped_disturbance", t.lumped_disturbance),
    ] {
        out.set_item(name, to_array2(py, steps, n, v)?)?;
    }
    out.set_item(
        "active_constraints",
        numpy::PyArray1::from_vec(py, t.active),
    )?;
    Ok(out)
}

/// The paper's metrics for the user's own arrays: `e` and `tau` of shape (n_steps, n);
/// `max_abs_error` counts rows with `t = k Ts >= settling_time`.
#[pyfunction]
#[pyo3(signature = (e, tau, Ts=0.01, settling_time=0.0))]
#[allow(non_snake_case)]
pub fn metrics<'py>(
    py: Python<'py>,
    e: &Bound<'py, PyAny>,
    tau: &Bound<'py, PyAny>,
    Ts: f64,
    settling_time: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let (re, ce, ev) = matrix("e", e)?;
    let (rt, ct, tv) = matrix("tau", tau)?;
    if (re, ce) != (rt, ct) {
        return Err(to_py(Error::shape(
            "tau",
            format!("({re}, {ce}) like e"),
            format!("({rt}, {ct})"),
        )));
    }
    crate::error::check_positive("Ts", Ts).py()?;
    crate::error::check_non_negative("settling_time", settling_time).py()?;
    let m = match ce {
        1 => accumulate::<1>(&ev, &tv, Ts, settling_time),
        2 => accumulate::<2>(&ev, &tv, Ts, settling_time),
        3 => accumulate::<3>(&ev, &tv, Ts, settling_time),
        4 => accumulate::<4>(&ev, &tv, Ts, settling_time),
        5 => accumulate::<5>(&ev, &tv, Ts, settling_time),
        6 => accumulate::<6>(&ev, &tv, Ts, settling_time),
        7 => accumulate::<7>(&ev, &tv, Ts, settling_time),
        _ => {
            return Err(to_py(Error::shape(
                "e",
                "(n_steps, n) with 1 <= n <= 7",
                format!("({re}, {ce})"),
            )))
        }
    };
    metrics_dict(py, &m)
}

fn accumulate<const N: usize>(e: &[f64], tau: &[f64], ts: f64, settling: f64) -> Metrics {
    let mut acc = MetricAccumulator::<N>::default();
    for (k, (er, tr)) in e.chunks_exact(N).zip(tau.chunks_exact(N)).enumerate() {
        acc.push(
            &SVector::from_column_slice(er),
            &SVector::from_column_slice(tr),
            k as f64 * ts >= settling - 1e-12,
        );
    }
    acc.finish()
}

/// The default of every optional scenario field (from the core's `Scenario`), as a dict: the
/// Python `Scenario` fills the fields it is not given from here.
#[pyfunction]
pub fn scenario_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    let minimal = r#"{"reference": {"kind": "sinusoids", "terms": []}, "duration": 1.0}"#;
    let sc = Scenario::from_json(minimal).py()?;
    let mut value = serde_json::to_value(&sc)
        .map_err(|e| to_py(Error::parameter("scenario", e.to_string())))?;
    if let Some(map) = value.as_object_mut() {
        map.remove("reference");
        map.remove("duration");
    }
    super::convert::from_json(py, &value.to_string())
}
