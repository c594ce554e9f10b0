//! `Controller` for Python: the core's `AnyController` (any compiled plant and joint count)
//! with keyword configuration. Every shape comes from the plant; every keyword, default and
//! rule from the core's configuration (control/config.rs and the law registry).

use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyComplex, PyDict, PyTuple};

use super::convert::{
    from_json, matrix, string, to_array2, to_json, to_py, vector, IntoPyResult, ParameterError,
};
use super::plant::{plant_arg, wrap_plant};
use crate::config::{ControllerConfig, Preset};
use crate::control::law::Method;
use crate::dynamic::{AnyController, AnyPlant};
use crate::error::Error;

/// Largest state length read without allocating (7 joints x 4 blocks, with room).
const MAX_FLAT: usize = 64;

/// A vector argument of `step` into `buf` (`len` entries). A float64 NumPy array of the right
/// length (the usual argument of a control loop) is read element by element, without the
/// general conversion's borrow bookkeeping and allocations (callgrind: ~190 instructions per
/// argument instead of ~1,990); anything else goes through `vector`, which accepts every
/// array-like and names what is wrong. The core checks finiteness either way.
fn flat_arg<'a>(
    name: &str,
    obj: &Bound<'_, PyAny>,
    len: usize,
    buf: &'a mut [f64; MAX_FLAT],
) -> PyResult<&'a [f64]> {
    use numpy::{PyArrayMethods, PyUntypedArrayMethods};
    if len <= MAX_FLAT {
        if let Ok(a) = obj.cast::<PyArray1<f64>>() {
            if a.len() == len {
                let mut ok = true;
                for (i, x) in buf[..len].iter_mut().enumerate() {
                    match a.get_owned(i) {
                        Some(v) => *x = v,
                        None => {
                            ok = false;
                            break;
                        }
                    }
                }
                if ok {
                    return Ok(&buf[..len]);
                }
            }
        }
    }
    let v = vector(name, obj, Some(len))?;
    if len <= MAX_FLAT {
        buf[..len].copy_from_slice(&v);
        Ok(&buf[..len])
    } else {
        Err(to_py(Error::shape(name, format!("({len},)"), "too long")))
    }
}

fn parse_method(method: &Bound<'_, PyAny>) -> PyResult<Method> {
    Method::from_name(&string("method", method)?).py()
}

fn parse_preset(name: &Bound<'_, PyAny>) -> PyResult<Preset> {
    match string("name", name)?.as_str() {
        "paper" => Ok(Preset::Paper),
        "stable" => Ok(Preset::Stable),
        other => Err(ParameterError::new_err(format!(
            "preset: expected 'paper' or 'stable', got {other:?}"
        ))),
    }
}

/// Keyword arguments as `(name, JSON value)` pairs, converted by the binding's one policy.
fn overrides(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, serde_json::Value)>> {
    let mut out = Vec::new();
    if let Some(k) = kwargs {
        for (key, value) in k.iter() {
            let name = string("keyword", &key)?;
            let v = to_json(&name, &value)?;
            out.push((name, v));
        }
    }
    Ok(out)
}

fn config_dict<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    from_json(py, &value.to_string())
}

/// Table 1's defaults for DITSMPC as a dict (every keyword a `Controller("ditsmpc")` takes).
#[pyfunction]
pub fn default_config(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    config_dict(py, &ControllerConfig::default().keywords())
}

/// The configuration of a preset (`"paper"` or `"stable"`) for `method`, as a dict.
#[pyfunction]
pub fn preset_config<'py>(
    py: Python<'py>,
    name: &Bound<'py, PyAny>,
    method: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let config = ControllerConfig::preset(parse_preset(name)?, parse_method(method)?);
    config_dict(py, &config.keywords())
}

/// The registered laws: law name -> tuple of its keyword names (the paper's three first).
pub fn methods<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for m in Method::ALL {
        d.set_item(m.name(), PyTuple::new(py, m.keywords())?)?;
    }
    Ok(d)
}

/// A control law (`ditsmpc.METHODS` lists them with their keywords) with its own memory, for
/// any plant (`plant=None`: the paper's `Arm2`).
///
/// Keywords left out take their defaults (`ditsmpc.default_config()`, the law's own in
/// `preset_config`); a keyword the law does not read, or an unknown one, is refused with a
/// `ParameterError` naming it. `step(s, r, r_next)` takes the measured state (`n_states`,),
/// the reference samples `[q_r, q_r']` (`2 n_joints`,) at `t` and `t + Ts`, and returns the
/// torque (`n_joints`,) in N m.
///
/// Threads: every method holds the GIL and borrows the controller only while pure Rust code
/// runs, so calls from several threads on one Controller never overlap and never fail with
/// pyo3's "Already borrowed"; their steps interleave in one memory. `simulate` and
/// `monte_carlo` work on a copy taken when they are called.
#[pyclass(name = "Controller", module = "ditsmpc._core")]
#[derive(Clone)]
pub struct PyController {
    pub inner: AnyController,
}

impl PyController {
    fn build(
        preset: Preset,
        method: &Bound<'_, PyAny>,
        plant: Option<&Bound<'_, PyAny>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let config = ControllerConfig::preset(preset, parse_method(method)?)
            .with_overrides(&overrides(kwargs)?)
            .py()?;
        Ok(Self {
            inner: AnyController::new(plant_arg(plant)?, config).py()?,
        })
    }
}

#[pymethods]
impl PyController {
    /// `Controller(method, plant=None, **keywords)`: the paper preset's values for every
    /// keyword not given.
    #[new]
    #[pyo3(signature = (method, plant=None, **keywords))]
    fn new(
        method: &Bound<'_, PyAny>,
        plant: Option<&Bound<'_, PyAny>>,
        keywords: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        // As for any Python function, a keyword that no law has is a wrong signature
        // (TypeError); a keyword of another law is a ParameterError naming it.
        if let Some(k) = keywords {
            for key in k.keys() {
                let name = string("keyword", &key)?;
                if !Method::ALL.iter().any(|m| m.keywords().contains(&name)) {
                    return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                        "Controller() got an unexpected keyword argument '{name}'"
                    )));
                }
            }
        }
        Self::build(Preset::Paper, method, plant, keywords)
    }

    /// The paper's preset for `method` (EQUATIONS.md as transcribed), with keyword overrides.
    #[staticmethod]
    #[pyo3(signature = (method, plant=None, **overrides))]
    fn paper(
        method: &Bound<'_, PyAny>,
        plant: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        Self::build(Preset::Paper, method, plant, overrides)
    }

    /// The stable preset for `method` (the documented deviations that work), with overrides.
    /// Its integral scale follows `Ts` unless `integral_scale` is given (also through
    /// `replace` and `sweep`).
    #[staticmethod]
    #[pyo3(signature = (method, plant=None, **overrides))]
    fn stable(
        method: &Bound<'_, PyAny>,
        plant: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        Self::build(Preset::Stable, method, plant, overrides)
    }

    /// A controller on the user's fixed discrete model `s(t+1) = A s + B u + D`: `A`
    /// (`n_states`, `n_states`), `B` (`n_states`, `n_joints`) of `plant` (default `Arm2`).
    #[staticmethod]
    #[pyo3(signature = (A, B, method, *, plant=None, **overrides))]
    #[allow(non_snake_case)]
    fn from_model(
        A: &Bound<'_, PyAny>,
        B: &Bound<'_, PyAny>,
        method: &Bound<'_, PyAny>,
        plant: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let plant: AnyPlant = plant_arg(plant)?;
        let (ns, n) = (plant.n_states(), plant.n_joints());
        let (ra, ca, a) = matrix("A", A)?;
        let (rb, cb, b) = matrix("B", B)?;
        if (ra, ca) != (ns, ns) {
            return Err(to_py(Error::shape(
                "A",
                format!("({ns}, {ns})"),
                format!("({ra}, {ca})"),
            )));
        }
        if (rb, cb) != (ns, n) {
            return Err(to_py(Error::shape(
                "B",
                format!("({ns}, {n})"),
                format!("({rb}, {cb})"),
            )));
        }
        let config = ControllerConfig::paper(parse_method(method)?)
            .with_overrides(&self::overrides(overrides)?)
            .py()?;
        // Row-major from NumPy to the core's column-major.
        let col = |rows: usize, cols: usize, v: &[f64]| -> Vec<f64> {
            (0..cols)
                .flat_map(|j| (0..rows).map(move |i| v[i * cols + j]))
                .collect()
        };
        let inner =
            AnyController::from_model(plant, &col(ns, ns, &a), &col(ns, n, &b), config).py()?;
        Ok(Self { inner })
    }

    /// A copy with some keywords changed (memory cleared): the same plant, preset and model
    /// source, every keyword checked by name, the preset's rules kept (the stable preset's
    /// integral scale follows a new `Ts`).
    #[pyo3(signature = (**overrides))]
    fn replace(&self, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let config = self
            .inner
            .config()
            .with_overrides(&self::overrides(overrides)?)
            .py()?;
        let plant = self.inner.plant();
        let inner = match self.inner.user_model() {
            None => AnyController::new(plant, config),
            Some((a, b)) => AnyController::from_model(plant, &a, &b, config),
        }
        .py()?;
        Ok(Self { inner })
    }

    /// The configuration as JSON (plant, preset, every keyword, the user's model; no memory):
    /// the document `from_json` reads, and the C interface will.
    fn to_json(&self) -> PyResult<String> {
        Ok(self.inner.to_document(false).py()?.to_string())
    }

    /// A controller from `to_json`'s document (or a pickle's, with memory), every field
    /// checked; a missing or unknown key is refused.
    #[staticmethod]
    fn from_json(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        Self::_from_json(text)
    }

    #[staticmethod]
    fn _from_json(text: &Bound<'_, PyAny>) -> PyResult<Self> {
        let text = string("state", text)?;
        let value: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| ParameterError::new_err(format!("state: {e}")))?;
        Ok(Self {
            inner: AnyController::from_document(&value).py()?,
        })
    }

    /// The document with the memory (what a pickle carries).
    fn _to_json(&self) -> PyResult<String> {
        Ok(self.inner.to_document(true).py()?.to_string())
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
        self.inner.config().method().name()
    }

    /// The law's keywords as a dict (with the integral scale in force).
    #[getter]
    fn config<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        // Copy under a short borrow: `json.loads` runs Python code, during which another thread
        // may step this controller.
        let value = slf.borrow().inner.config().keywords();
        config_dict(slf.py(), &value)
    }

    /// The preset the configuration started from (`"paper"` or `"stable"`).
    #[getter]
    fn preset(&self) -> &'static str {
        match self.inner.config().preset {
            Preset::Paper => "paper",
            Preset::Stable => "stable",
        }
    }

    /// The controller's model of the plant.
    #[getter]
    fn plant<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyAny>> {
        let plant = slf.borrow().inner.plant();
        wrap_plant(slf.py(), plant)
    }

    #[getter]
    fn n_joints(&self) -> usize {
        self.inner.n_joints()
    }

    #[getter]
    fn n_states(&self) -> usize {
        self.inner.n_states()
    }

    /// Steps taken since construction or the last `reset()`.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }

    /// The estimate of `C D` (output units, one per output) the last step used: `d_init`
    /// (zero) before any step.
    #[getter]
    fn disturbance_estimate<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.disturbance_estimate().into_pyarray(py)
    }

    /// The output `C A s + C B u(t)` the last step's model predicted for `y(t+1)` without
    /// disturbance (`None` before any step and for a law without a linear model): with it,
    /// `y(t+1) - predicted_output` is the lumped disturbance `C D(t)` the estimate stood for.
    #[getter]
    fn predicted_output<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.predicted_output().map(|p| p.into_pyarray(py))
    }

    /// The filtered state `s(t|t)` the last step's law used in place of the measured one
    /// (`estimator = "kalman_state"`; `None` for the other estimators and before any step).
    #[getter]
    fn filtered_state<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.filtered_state().map(|p| p.into_pyarray(py))
    }

    /// One control step: `s` (n_states,) measured, `r` and `r_next` (2 n_joints,) reference
    /// samples; the torque (n_joints,). On error the memory is unchanged.
    fn step<'py>(
        slf: &Bound<'py, Self>,
        s: &Bound<'py, PyAny>,
        r: &Bound<'py, PyAny>,
        r_next: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (ns, n) = {
            let c = slf.borrow();
            (c.inner.n_states(), c.inner.n_joints())
        };
        // Convert first (that may run Python code), then borrow for the pure-Rust step only, so
        // that under the GIL no other thread can ever find the controller borrowed.
        let (mut bs, mut br, mut brn) = ([0.0; MAX_FLAT], [0.0; MAX_FLAT], [0.0; MAX_FLAT]);
        let s = flat_arg("s", s, ns, &mut bs)?;
        let r = flat_arg("r", r, 2 * n, &mut br)?;
        let rn = flat_arg("r_next", r_next, 2 * n, &mut brn)?;
        let mut tau = [0.0; MAX_FLAT];
        slf.borrow_mut()
            .inner
            .step_into(s, r, rn, &mut tau[..n])
            .py()?;
        // A NumPy-owned copy: cheaper than handing NumPy a Rust `Vec` to own.
        Ok(PyArray1::from_slice(slf.py(), &tau[..n]))
    }

    /// Clears the memory (integral, estimates, law memory, step counter).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// CB, its condition number, the zero-dynamics eigenvalues and the law's matrices (with
    /// their norms) of the user's model (`from_model`), else of the equilibrium model at link
    /// position `q` (default: `q0`, or 0).
    #[pyo3(signature = (q=None))]
    fn diagnostics<'py>(
        slf: &Bound<'py, Self>,
        q: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let py = slf.py();
        let n = slf.borrow().inner.n_joints();
        let q = match q {
            Some(q) if !q.is_none() => Some(vector("q", q, Some(n))?),
            _ => None,
        };
        let d = slf.borrow().inner.diagnostics(q.as_deref()).py()?;
        let out = PyDict::new(py);
        out.set_item("CB", to_array2(py, n, n, d.cb)?)?;
        out.set_item("condition", d.condition)?;
        let zeros: Vec<_> = d
            .zero_dynamics
            .iter()
            .map(|z| PyComplex::from_doubles(py, z.re, z.im))
            .collect();
        out.set_item("zero_dynamics", zeros)?;
        let poles: Vec<_> = d
            .observer_poles
            .iter()
            .map(|z| PyComplex::from_doubles(py, z.re, z.im))
            .collect();
        out.set_item("observer_poles", poles)?;
        for (name, values, norm) in d.law {
            out.set_item(name, to_array2(py, n, n, values)?)?;
            out.set_item(format!("{name}_norm"), norm)?;
        }
        // The model itself (`Controller.to_control` builds a python-control system from it).
        let ns = slf.borrow().inner.n_states();
        out.set_item("A", to_array2(py, ns, ns, d.a)?)?;
        out.set_item("B", to_array2(py, ns, n, d.b)?)?;
        out.set_item("C", to_array2(py, n, ns, d.c)?)?;
        // Constrained DITSMPC: the last step's QP (none before the first step).
        if let Some(rep) = d.constraints {
            out.set_item("active_constraints", rep.active.len())?;
            out.set_item(
                "active_first_move",
                rep.active.iter().filter(|a| a.1 == 0).count(),
            )?;
            out.set_item("active", rep.active)?;
            out.set_item("solver_iterations", rep.iterations)?;
            if !rep.nominal.is_empty() {
                let nc = rep.nominal.len() / n;
                out.set_item("nominal_u_eq", to_array2(py, nc, n, rep.nominal)?)?;
            }
            out.set_item(
                "solver_status",
                if rep.solved { rep.status } else { "not_run" },
            )?;
        }
        Ok(out)
    }

    /// The discrete model the controller uses at link position `q` (`diagnostics(q)`'s `A`,
    /// `B`, `C`) as a python-control `StateSpace`, built by `ditsmpc.interop`.
    #[pyo3(signature = (q=None))]
    fn to_control<'py>(
        slf: &Bound<'py, Self>,
        q: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let build = slf
            .py()
            .import("ditsmpc.interop")?
            .getattr("controller_to_control")?;
        build.call1((slf, q))
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "Controller(method={:?}, preset={:?}, plant={:?}, model={:?}, kappa={}, integral_scale={}, ...)",
            c.method().name(),
            self.preset(),
            self.inner.plant().kind(),
            c.shared.model,
            c.shared.kappa,
            c.integral_scale()
        )
    }
}
