//! `_constrained_qp`: one constrained DITSMPC QP (law/constrained.rs) for 2 joints, so that
//! the Python tests can check the shipped solver against an independent QP solver (DAQP) on
//! problems they build themselves.

use nalgebra::{Matrix2, Vector2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{to_array1, to_py, vector, IntoPyResult};
use crate::control::law::constrained::{ConstrainedDitsmpc, QpSolver};
use crate::error::Error;
use crate::qp::random::Instance;

/// The QP of one step: `cb` (2 x 2, row-major flat), `u_eq`, `h`, `innovation` (`G(t-1)`),
/// `tau_prev`, the limits (inf allowed), `N`, `Nc`, `lambda1`, `Y`. Returns the applied torque,
/// all moves, the active rows `(kind, k, joint, side)`, iterations and status.
#[pyfunction]
#[pyo3(name = "_constrained_qp", signature = (cb, u_eq, h, innovation, tau_prev, tau_max, dtau_max, N, Nc, lambda1, Y, solver="active_set"))]
#[allow(non_snake_case, clippy::too_many_arguments)]
pub fn constrained_qp<'py>(
    py: Python<'py>,
    cb: &Bound<'py, PyAny>,
    u_eq: &Bound<'py, PyAny>,
    h: &Bound<'py, PyAny>,
    innovation: &Bound<'py, PyAny>,
    tau_prev: &Bound<'py, PyAny>,
    tau_max: &Bound<'py, PyAny>,
    dtau_max: &Bound<'py, PyAny>,
    N: usize,
    Nc: usize,
    lambda1: f64,
    Y: f64,
    solver: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let v2 = |name: &str, o: &Bound<'py, PyAny>| -> PyResult<Vector2<f64>> {
        Ok(Vector2::from_column_slice(&vector(name, o, Some(2))?))
    };
    let cbv = vector("cb", cb, Some(4))?;
    let cbm = Matrix2::new(cbv[0], cbv[1], cbv[2], cbv[3]);
    if Nc < 1 || Nc > N || 2 * Nc > crate::control::law::constrained::MAX_QP_VARIABLES {
        return Err(to_py(Error::parameter("Nc", "must lie in [1, N]")));
    }
    let solver = match solver {
        "active_set" => QpSolver::ActiveSet,
        "clarabel" => QpSolver::Clarabel,
        _ => {
            return Err(to_py(Error::parameter(
                "solver",
                "expected \"active_set\" or \"clarabel\"",
            )))
        }
    };
    let (tm, dm) = (v2("tau_max", tau_max)?, v2("dtau_max", dtau_max)?);
    if tm.iter().chain(dm.iter()).any(|v| v.is_nan() || *v < 0.0) {
        return Err(to_py(Error::parameter("tau_max", "limits must be >= 0")));
    }
    if !(lambda1 > 0.0 && lambda1.is_finite() && Y >= 0.0 && Y.is_finite()) {
        return Err(to_py(Error::parameter(
            "Y",
            "lambda1 > 0 and Y >= 0, finite",
        )));
    }
    let inst = Instance {
        nh: N,
        nc: Nc,
        lambda1,
        y: Y,
        cb: cbm,
        u_eq: v2("u_eq", u_eq)?,
        h: v2("h", h)?,
        innovation: v2("innovation", innovation)?,
        tau_max: tm,
        dtau_max: dm,
        tau_prev: v2("tau_prev", tau_prev)?,
    };
    let raw = inst.raw().py()?;
    let mut stage: ConstrainedDitsmpc<2> = inst.stage(solver);
    let (tau, _) = inst.solve(&mut stage, &raw).py()?;
    let out = PyDict::new(py);
    let rep = stage.report().clone();
    let moves = if rep.status == "unconstrained" {
        stage.last_unconstrained().to_vec()
    } else {
        stage.last_solution().to_vec()
    };
    out.set_item("tau", to_array1(py, tau.as_slice().to_vec()))?;
    out.set_item("moves", to_array1(py, moves))?;
    out.set_item("active", rep.active)?;
    out.set_item("iterations", rep.iterations)?;
    out.set_item("status", rep.status)?;
    Ok(out)
}
