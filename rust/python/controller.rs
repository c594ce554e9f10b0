//! `Controller` for Python: the core's `Controller<Arm2, 2>` with keyword configuration.

use nalgebra::Vector2;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict, PyTuple};

use super::convert::{
    from_json, matrix, matrix_to_py, string, to_json, to_py, vector, IntoPyResult, ParameterError,
};
use super::plant::PyArm2;
use crate::config::{ControllerConfig, Method};
use crate::controller::Controller;
use crate::error::Error;
use crate::plant::{Arm2, State};

pub type ArmController = Controller<Arm2, 2>;

/// A state argument `[q, q']` of `step`. A float64 NumPy array of shape (4,) (the usual argument
/// of a control loop) is read element by element, without the general conversion's borrow
/// bookkeeping and allocations (callgrind: ~190 instructions per argument instead of ~1,990;
/// a whole call ~2,000 instead of ~7,900);
/// anything else goes through `vector`, which accepts every array-like and names what is wrong.
/// Both paths end in the same check (`State::from_slice`: finite values).
fn state_arg(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<State<2>> {
    use numpy::{PyArrayMethods, PyUntypedArrayMethods};
    let direct = obj
        .cast::<PyArray1<f64>>()
        .ok()
        .filter(|a| a.len() == 4)
        .and_then(|a| {
            let mut v = [0.0; 4];
            for (i, x) in v.iter_mut().enumerate() {
                *x = a.get_owned(i)?;
            }
            Some(v)
        });
    match direct {
        Some(v) => State::from_slice(name, &v).py(),
        None => State::from_slice(name, &vector(name, obj, Some(4))?).py(),
    }
}

fn parse_method(method: &Bound<'_, PyAny>) -> PyResult<Method> {
    let method = string("method", method)?;
    serde_json::from_value(serde_json::Value::String(method.to_lowercase())).map_err(|_| {
        ParameterError::new_err(format!(
            "method: expected 'ditsmpc', 'aditsmc' or 'ditsmc', got {method:?}"
        ))
    })
}

/// `base` with the named overrides applied (serde does the type checks and refuses unknown names).
fn with_overrides(
    base: ControllerConfig,
    overrides: &[(String, Bound<'_, PyAny>)],
) -> PyResult<ControllerConfig> {
    let mut value =
        serde_json::to_value(&base).map_err(|e| ParameterError::new_err(e.to_string()))?;
    let known: Vec<String> = value
        .as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default();
    for (name, obj) in overrides {
        if !known.contains(name) || name == "method" {
            return Err(ParameterError::new_err(format!(
                "{name}: unknown parameter; expected one of {known:?}"
            )));
        }
        value[name.as_str()] = to_json(name, obj)?;
    }
    serde_json::from_value(value).map_err(|e| {
        let names: Vec<&str> = overrides.iter().map(|(n, _)| n.as_str()).collect();
        ParameterError::new_err(format!("{}: {e}", names.join(", ")))
    })
}

fn kwargs_pairs<'py>(
    kwargs: Option<&Bound<'py, PyDict>>,
) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
    let mut out = Vec::new();
    if let Some(k) = kwargs {
        for (key, value) in k.iter() {
            out.push((key.extract::<String>()?, value));
        }
    }
    Ok(out)
}

fn config_dict<'py>(py: Python<'py>, config: &ControllerConfig) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(config).map_err(|e| ParameterError::new_err(e.to_string()))?;
    from_json(py, &text)
}

/// Table 1's defaults as a dict (the single source of every default the Python layer shows).
#[pyfunction]
pub fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    config_dict(py, &ControllerConfig::default())
}

/// The configuration of a preset (`"paper"` or `"stable"`) for `method`, as a dict.
#[pyfunction]
pub fn preset_config<'py>(
    py: Python<'py>,
    name: &Bound<'py, PyAny>,
    method: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    config_dict(py, &preset(&string("name", name)?, parse_method(method)?)?)
}

/// The `plant` argument: `None` (the paper's arm) or an `Arm2`.
fn plant_arg(plant: Option<&Bound<'_, PyAny>>) -> PyResult<Option<PyArm2>> {
    match plant {
        Some(p) if !p.is_none() => p.extract::<PyArm2>().map(Some).map_err(|_| {
            ParameterError::new_err(format!(
                "plant: expected a ditsmpc.Arm2 or None, got {}",
                p.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        }),
        _ => Ok(None),
    }
}

fn preset(name: &str, method: Method) -> PyResult<ControllerConfig> {
    match name {
        "paper" => Ok(ControllerConfig::paper(method)),
        "stable" => Ok(ControllerConfig::stable(method)),
        _ => Err(ParameterError::new_err(format!(
            "preset: expected 'paper' or 'stable', got {name:?}"
        ))),
    }
}

/// One of the three laws (`method = "ditsmpc" | "aditsmc" | "ditsmc"`) with its own memory.
///
/// Every keyword left as `None` takes Table 1's value (see `ditsmpc.default_config()`).
/// `step(s, r, r_next)` takes the measured state `[q, q']` and the reference samples
/// `[q_r, q_r']` at `t` and `t + Ts`, and returns the torque (N m).
///
/// Threads: every method holds the GIL and borrows the controller only while pure Rust code
/// runs, so calls from several threads on one Controller never overlap and never fail with
/// pyo3's "Already borrowed"; their steps interleave in one memory. `simulate` and
/// `monte_carlo` work on a copy taken when they are called.
#[pyclass(name = "Controller", module = "ditsmpc._core")]
#[derive(Clone)]
pub struct PyController {
    pub inner: ArmController,
}

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (method, plant=None, *, model=None, q0=None, relinearize_every=None, measured_torque=None,
        lambda1=None, lambda2=None, alpha=None, varsigma=None, beta=None, Ts=None, Y=None, N=None, kappa=None,
        integral_scale=None, switching=None, reach_rate=None, reach_gain=None, tau_max=None, d_init=None,
        f_init=None, max_condition=None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new<'py>(
        py: Python<'py>,
        method: &Bound<'py, PyAny>,
        plant: Option<&Bound<'py, PyAny>>,
        model: Option<Bound<'py, PyAny>>,
        q0: Option<Bound<'py, PyAny>>,
        relinearize_every: Option<Bound<'py, PyAny>>,
        measured_torque: Option<Bound<'py, PyAny>>,
        lambda1: Option<Bound<'py, PyAny>>,
        lambda2: Option<Bound<'py, PyAny>>,
        alpha: Option<Bound<'py, PyAny>>,
        varsigma: Option<Bound<'py, PyAny>>,
        beta: Option<Bound<'py, PyAny>>,
        Ts: Option<Bound<'py, PyAny>>,
        Y: Option<Bound<'py, PyAny>>,
        N: Option<Bound<'py, PyAny>>,
        kappa: Option<Bound<'py, PyAny>>,
        integral_scale: Option<Bound<'py, PyAny>>,
        switching: Option<Bound<'py, PyAny>>,
        reach_rate: Option<Bound<'py, PyAny>>,
        reach_gain: Option<Bound<'py, PyAny>>,
        tau_max: Option<Bound<'py, PyAny>>,
        d_init: Option<Bound<'py, PyAny>>,
        f_init: Option<Bound<'py, PyAny>>,
        max_condition: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Self> {
        let _ = py;
        let named = [
            ("model", model),
            ("q0", q0),
            ("relinearize_every", relinearize_every),
            ("measured_torque", measured_torque),
            ("lambda1", lambda1),
            ("lambda2", lambda2),
            ("alpha", alpha),
            ("varsigma", varsigma),
            ("beta", beta),
            ("Ts", Ts),
            ("Y", Y),
            ("N", N),
            ("kappa", kappa),
            ("integral_scale", integral_scale),
            ("switching", switching),
            ("reach_rate", reach_rate),
            ("reach_gain", reach_gain),
            ("tau_max", tau_max),
            ("d_init", d_init),
            ("f_init", f_init),
            ("max_condition", max_condition),
        ];
        let overrides: Vec<_> = named
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k.to_string(), v)))
            .collect();
        let base = ControllerConfig {
            method: parse_method(method)?,
            ..ControllerConfig::default()
        };
        Self::build(plant_arg(plant)?, with_overrides(base, &overrides)?)
    }

    /// The paper's preset for `method` (EQUATIONS.md as transcribed), with keyword overrides.
    #[staticmethod]
    #[pyo3(signature = (method, plant=None, **overrides))]
    fn paper(
        method: &Bound<'_, PyAny>,
        plant: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        Self::build(
            plant_arg(plant)?,
            with_overrides(
                preset("paper", parse_method(method)?)?,
                &kwargs_pairs(overrides)?,
            )?,
        )
    }

    /// The stable preset for `method` (the documented deviations that work), with overrides.
    /// Its integral scale is `Ts`: overriding `Ts` alone moves `integral_scale` with it.
    #[staticmethod]
    #[pyo3(signature = (method, plant=None, **overrides))]
    fn stable(
        method: &Bound<'_, PyAny>,
        plant: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let pairs = kwargs_pairs(overrides)?;
        let mut config = with_overrides(preset("stable", parse_method(method)?)?, &pairs)?;
        let named = |key: &str| pairs.iter().any(|(k, _)| k == key);
        if named("Ts") && !named("integral_scale") {
            config.integral_scale = config.ts;
        }
        Self::build(plant_arg(plant)?, config)
    }

    /// A controller on the user's fixed discrete model: `A` (4, 4), `B` (4, 2), `s(t+1) = A s + B u + D`.
    #[staticmethod]
    #[pyo3(signature = (A, B, method, **overrides))]
    #[allow(non_snake_case)]
    fn from_model(
        A: &Bound<'_, PyAny>,
        B: &Bound<'_, PyAny>,
        method: &Bound<'_, PyAny>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (ra, ca, a) = matrix("A", A)?;
        let (rb, cb, b) = matrix("B", B)?;
        if (ra, ca) != (4, 4) {
            return Err(to_py(Error::shape("A", "(4, 4)", format!("({ra}, {ca})"))));
        }
        if (rb, cb) != (4, 2) {
            return Err(to_py(Error::shape("B", "(4, 2)", format!("({rb}, {cb})"))));
        }
        let base = ControllerConfig {
            method: parse_method(method)?,
            ..ControllerConfig::default()
        };
        let config = with_overrides(base, &kwargs_pairs(overrides)?)?;
        // Row-major from NumPy to the core's column-major.
        let col = |rows: usize, cols: usize, v: &[f64]| -> Vec<f64> {
            (0..cols)
                .flat_map(|j| (0..rows).map(move |i| v[i * cols + j]))
                .collect()
        };
        let inner =
            Controller::from_model(Arm2::default(), &col(4, 4, &a), &col(4, 2, &b), config).py()?;
        Ok(Self { inner })
    }

    #[staticmethod]
    fn _from_json(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = string("state", text)?;
        let mut inner: ArmController = serde_json::from_str(&text)
            .map_err(|e| ParameterError::new_err(format!("state: {e}")))?;
        inner.restore().py()?;
        Ok(Self { inner })
    }

    fn _to_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.inner).map_err(|e| ParameterError::new_err(e.to_string()))
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let ctor = slf.get_type().getattr("_from_json")?;
        let args = PyTuple::new(py, [slf.borrow()._to_json()?])?;
        PyTuple::new(py, [ctor, args.into_any()])
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    /// The law's name.
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.config().method.name()
    }

    /// Every parameter as a dict (the keywords of the constructor).
    #[getter]
    fn config<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        // Copy under a short borrow: `json.loads` runs Python code, during which another thread
        // may step this controller.
        let config = slf.borrow().inner.config().clone();
        config_dict(slf.py(), &config)
    }

    /// The controller's model of the arm.
    #[getter]
    fn plant(&self) -> PyArm2 {
        PyArm2 {
            inner: *self.inner.plant(),
        }
    }

    /// Steps taken since construction or the last `reset()`.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.memory().steps
    }

    /// One control step: `s` (4,) measured, `r` and `r_next` (4,) reference samples; torque (2,).
    /// On error the memory is unchanged.
    fn step<'py>(
        slf: &Bound<'py, Self>,
        s: &Bound<'py, PyAny>,
        r: &Bound<'py, PyAny>,
        r_next: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        // Convert first (that may run Python code), then borrow for the pure-Rust step only, so
        // that under the GIL no other thread can ever find the controller borrowed.
        let (s, r, rn) = (
            state_arg("s", s)?,
            state_arg("r", r)?,
            state_arg("r_next", r_next)?,
        );
        let out = slf.borrow_mut().inner.step(&s, &r, &rn).py()?;
        // A NumPy-owned copy: cheaper than handing NumPy a Rust `Vec` to own.
        Ok(PyArray1::from_slice(slf.py(), out.tau.as_slice()))
    }

    /// Clears the memory (integral, delay estimates, step counter).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// CB, its condition number, the zero-dynamics eigenvalues and the predictive gains of the
    /// user's model (`from_model`), else of the equilibrium model at `q` (default: `q0`, or 0).
    #[pyo3(signature = (q=None))]
    fn diagnostics<'py>(
        slf: &Bound<'py, Self>,
        q: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let q = match q {
            Some(q) if !q.is_none() => Some(Vector2::from_column_slice(&vector("q", q, Some(2))?)),
            _ => None,
        };
        let d = slf.borrow().inner.diagnostics(q.as_ref()).py()?;
        let out = PyDict::new(py);
        let m2 = |v: &[f64]| matrix_to_py(py, &nalgebra::Matrix2::from_row_slice(v));
        out.set_item("CB", m2(&d.cb)?)?;
        out.set_item("condition", d.condition)?;
        let zeros: Vec<_> = d
            .zero_dynamics
            .iter()
            .map(|z| PyComplex::from_doubles(py, z.re, z.im))
            .collect();
        out.set_item("zero_dynamics", zeros)?;
        out.set_item("K_h", m2(&d.k_h)?)?;
        out.set_item("K_g", m2(&d.k_g)?)?;
        out.set_item("K_h_norm", d.k_h_norm)?;
        out.set_item("K_g_norm", d.k_g_norm)?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "Controller(method={:?}, model={:?}, kappa={}, integral_scale={}, ...)",
            c.method.name(),
            c.model,
            c.kappa,
            c.integral_scale
        )
    }
}

impl PyController {
    fn build(plant: Option<PyArm2>, config: ControllerConfig) -> PyResult<Self> {
        let arm = plant.map_or(Arm2::default(), |p| p.inner);
        Ok(Self {
            inner: Controller::new(arm, config).py()?,
        })
    }
}
