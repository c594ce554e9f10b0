//! `Arm2` and `zoh` for Python.

use nalgebra::{DMatrix, SVector, Vector2};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use super::convert::{
    integer, matrix, matrix_to_py, opt_real, real, to_array1, to_array2, to_py, vector,
    IntoPyResult,
};
use crate::discretize::{Discretize, Joints};
use crate::error::{check_positive, Error};
use crate::plant::{Arm2, Plant, State};

/// The two-link arm of the paper (eqs. 83-85), `M q'' + C q' + G = tau + d`.
/// State `s = [q1, q2, q1', q2']` (rad, rad/s); torque (N m). Defaults: the paper's values.
#[pyclass(name = "Arm2", module = "ditsmpc._core", frozen, eq)]
#[derive(Clone, PartialEq)]
pub struct PyArm2 {
    pub inner: Arm2,
}

fn q_arg(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vector2<f64>> {
    Ok(Vector2::from_column_slice(&vector(name, obj, Some(2))?))
}

fn s_arg(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<State<2>> {
    State::from_slice(name, &vector(name, obj, Some(4))?).py()
}

/// `m` if every entry is finite, else a `ParameterError` naming the inputs that overflowed.
fn finite<const R: usize, const C: usize>(
    inputs: &str,
    m: nalgebra::SMatrix<f64, R, C>,
) -> PyResult<nalgebra::SMatrix<f64, R, C>> {
    if m.iter().all(|v| v.is_finite()) {
        Ok(m)
    } else {
        Err(to_py(Error::parameter(
            inputs,
            "the result is not finite (the inputs are too large)",
        )))
    }
}

fn finite_values(inputs: &str, v: Vec<f64>) -> PyResult<Vec<f64>> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(to_py(Error::parameter(
            inputs,
            "the result is not finite (the inputs are too large)",
        )))
    }
}

fn jacobian_arrays<'py>(
    py: Python<'py>,
    s: &State<2>,
    tau: &Vector2<f64>,
    arm: &Arm2,
) -> PyResult<Bound<'py, PyTuple>> {
    let j = arm.accel_jacobians(s, tau);
    let j_all = j.d_q.iter().chain(j.d_dq.iter()).chain(j.d_tau.iter());
    if !j_all.into_iter().all(|v| v.is_finite()) {
        return Err(to_py(Error::parameter(
            "s, tau",
            "the Jacobians are not finite (the inputs are too large)",
        )));
    }
    let mut al = nalgebra::Matrix4::<f64>::zeros();
    al.fixed_view_mut::<2, 2>(0, 2).fill_with_identity();
    al.fixed_view_mut::<2, 2>(2, 0).copy_from(&j.d_q);
    al.fixed_view_mut::<2, 2>(2, 2).copy_from(&j.d_dq);
    let mut bl = nalgebra::SMatrix::<f64, 4, 2>::zeros();
    bl.fixed_view_mut::<2, 2>(2, 0).copy_from(&j.d_tau);
    PyTuple::new(
        py,
        [
            matrix_to_py(py, &al)?.into_any(),
            matrix_to_py(py, &bl)?.into_any(),
        ],
    )
}

#[pymethods]
impl PyArm2 {
    #[new]
    #[pyo3(signature = (v=None, q01=None, q02=None, g=None, g1=None, g2=None))]
    fn new(
        v: Option<&Bound<'_, PyAny>>,
        q01: Option<&Bound<'_, PyAny>>,
        q02: Option<&Bound<'_, PyAny>>,
        g: Option<&Bound<'_, PyAny>>,
        g1: Option<&Bound<'_, PyAny>>,
        g2: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let d = Arm2::default();
        let inner = Arm2::new(
            opt_real("v", v)?.unwrap_or(d.v),
            opt_real("q01", q01)?.unwrap_or(d.q01),
            opt_real("q02", q02)?.unwrap_or(d.q02),
            opt_real("g", g)?.unwrap_or(d.g),
            opt_real("g1", g1)?.unwrap_or(d.g1),
            opt_real("g2", g2)?.unwrap_or(d.g2),
        )
        .py()?;
        Ok(Self { inner })
    }

    #[getter]
    fn v(&self) -> f64 {
        self.inner.v
    }
    #[getter]
    fn q01(&self) -> f64 {
        self.inner.q01
    }
    #[getter]
    fn q02(&self) -> f64 {
        self.inner.q02
    }
    #[getter]
    fn g(&self) -> f64 {
        self.inner.g
    }
    #[getter]
    fn g1(&self) -> f64 {
        self.inner.g1
    }
    #[getter]
    fn g2(&self) -> f64 {
        self.inner.g2
    }

    /// `M(q)` (2, 2).
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_to_py(py, &finite("q", self.inner.mass_matrix(&q_arg("q", q)?))?)
    }

    /// `C(q, q')` (2, 2).
    fn coriolis<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        dq: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        matrix_to_py(
            py,
            &finite(
                "q, dq",
                self.inner.coriolis(&q_arg("q", q)?, &q_arg("dq", dq)?),
            )?,
        )
    }

    /// `G(q)` (2,) (N m).
    fn gravity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Ok(to_array1(
            py,
            finite("q", self.inner.gravity(&q_arg("q", q)?))?
                .as_slice()
                .to_vec(),
        ))
    }

    /// `s' = j(s, tau)` (4,).
    fn dynamics<'py>(
        &self,
        py: Python<'py>,
        s: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let d = self.inner.dynamics(&s_arg("s", s)?, &q_arg("tau", tau)?);
        Ok(to_array1(py, finite_values("s, tau", d.to_vec())?))
    }

    /// `1/2 q'^T M q' + P(q)` (J).
    fn energy(&self, s: &Bound<'_, PyAny>) -> PyResult<f64> {
        let e = self.inner.energy(&s_arg("s", s)?);
        Ok(finite_values("s", vec![e])?[0])
    }

    /// `(Al, Bl)` = Jacobians of eq. 2 at `(s, tau)`: (4, 4) and (4, 2).
    fn jacobians<'py>(
        &self,
        py: Python<'py>,
        s: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        jacobian_arrays(py, &s_arg("s", s)?, &q_arg("tau", tau)?, &self.inner)
    }

    /// `(Al, Bl)` at the equilibrium `(q0, 0, G(q0))`.
    fn linearize<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let q0 = q_arg("q0", q0)?;
        jacobian_arrays(
            py,
            &State::new(q0, SVector::zeros()),
            &self.inner.gravity(&q0),
            &self.inner,
        )
    }

    /// The state after `dt` (s) of classical RK4 in `substeps` steps, torque held.
    #[pyo3(signature = (s, tau, dt, substeps=None), text_signature = "(self, s, tau, dt, substeps=1)")]
    fn step<'py>(
        &self,
        py: Python<'py>,
        s: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        dt: &Bound<'py, PyAny>,
        substeps: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let dt = real("dt", dt)?;
        check_positive("dt", dt).py()?;
        let substeps = match substeps {
            Some(k) if !k.is_none() => integer("substeps", k, 1, 1_000_000)? as usize,
            _ => 1,
        };
        let next = self
            .inner
            .step(&s_arg("s", s)?, &q_arg("tau", tau)?, dt, substeps);
        Ok(to_array1(py, finite_values("s, tau, dt", next.to_vec())?))
    }

    /// The full discrete model `(A, B)` of the zero-order hold at `(s, tau)` over `Ts`.
    #[pyo3(name = "discretize")]
    fn py_discretize<'py>(
        &self,
        py: Python<'py>,
        s: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        ts: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let ts = real("ts", ts)?;
        let j = self
            .inner
            .accel_jacobians(&s_arg("s", s)?, &q_arg("tau", tau)?);
        let (a, b) = Joints::<2>::discrete_ab(&j, ts).py()?;
        let a = DMatrix::from_column_slice(4, 4, &a).transpose();
        let b = DMatrix::from_column_slice(4, 2, &b).transpose();
        PyTuple::new(
            py,
            [
                to_array2(py, 4, 4, a.as_slice().to_vec())?.into_any(),
                to_array2(py, 4, 2, b.as_slice().to_vec())?.into_any(),
            ],
        )
    }

    fn __repr__(&self) -> String {
        let a = &self.inner;
        format!(
            "Arm2(v={}, q01={}, q02={}, g={}, g1={}, g2={})",
            a.v, a.q01, a.q02, a.g, a.g1, a.g2
        )
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let a = slf.get().inner;
        let args = PyTuple::new(py, [a.v, a.q01, a.q02, a.g, a.g1, a.g2])?;
        PyTuple::new(py, [slf.get_type().into_any(), args.into_any()])
    }
}

/// `(A, B)` of the zero-order hold of `s' = Al s + Bl u` over `Ts` (any sizes).
#[pyfunction]
#[pyo3(signature = (Al, Bl, Ts))]
#[allow(non_snake_case)]
pub fn zoh<'py>(
    py: Python<'py>,
    Al: &Bound<'py, PyAny>,
    Bl: &Bound<'py, PyAny>,
    Ts: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyTuple>> {
    let Ts = real("Ts", Ts)?;
    let (n, n2, a) = matrix("Al", Al)?;
    let (nb, m, b) = matrix("Bl", Bl)?;
    if n != n2 || n == 0 {
        return Err(to_py(Error::shape(
            "Al",
            "(n, n) with n >= 1",
            format!("({n}, {n2})"),
        )));
    }
    if nb != n || m == 0 {
        return Err(to_py(Error::shape(
            "Bl",
            format!("({n}, m) with m >= 1"),
            format!("({nb}, {m})"),
        )));
    }
    if n + m > 200 {
        return Err(to_py(Error::shape(
            "Al",
            "n + m <= 200",
            format!("n + m = {}", n + m),
        )));
    }
    let al = DMatrix::from_row_slice(n, n, &a);
    let bl = DMatrix::from_row_slice(n, m, &b);
    let (ad, bd) = py.detach(|| crate::discretize::zoh(&al, &bl, Ts)).py()?;
    let ad = to_array2(py, n, n, ad.transpose().as_slice().to_vec())?;
    let bd = to_array2(py, n, m, bd.transpose().as_slice().to_vec())?;
    PyTuple::new(py, [ad.into_any(), bd.into_any()])
}
