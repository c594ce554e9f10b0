//! Exact Jacobians of the forward dynamics: `d q''/d x = -M^-1 d RNEA/d x` at `(q, q', q'')`,
//! `d q''/d tau = M^-1` (the identity `RNEA(q, q', FD(q, q', tau)) = tau` differentiated), with
//! `d RNEA/d x` from the analytic recursion of `rnea_derivatives.rs`. The same derivatives by
//! forward-mode dual numbers (`num-dual`: one pass of the generic RNEA with `N` derivative
//! directions for `q`, one for `q'`) stay as the reference the analytic ones are tested
//! against (about 4 times slower on the Panda: `benches/serial.rs`); the dual CRBA gives
//! `dM/dq_k`.

#![allow(clippy::needless_range_loop)] // index recursions over parent/child bodies

use nalgebra::{Const, SMatrix, SVector, U1};
use num_dual::DualSVec64;

use super::crba::crba_generic;
use super::model::SerialArm;
use super::rnea::{rnea_generic, Terms};
use crate::error::Result;

/// Jacobians of `q''(q, q', tau)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelJacobians<const N: usize> {
    pub d_q: SMatrix<f64, N, N>,
    pub d_dq: SMatrix<f64, N, N>,
    pub d_tau: SMatrix<f64, N, N>,
    /// `q''` at the point.
    pub ddq: SVector<f64, N>,
}

fn seeded<const N: usize>(x: &SVector<f64, N>) -> [DualSVec64<N>; N] {
    std::array::from_fn(|k| DualSVec64::<N>::from_re(x[k]).derivative(k))
}

fn lifted<const N: usize>(x: &SVector<f64, N>) -> [DualSVec64<N>; N] {
    std::array::from_fn(|k| DualSVec64::<N>::from_re(x[k]))
}

/// Rows `i`: the gradient of output `i`.
fn jacobian<const N: usize>(out: [DualSVec64<N>; N]) -> SMatrix<f64, N, N> {
    let mut j = SMatrix::<f64, N, N>::zeros();
    for (i, o) in out.into_iter().enumerate() {
        let g = o.eps.unwrap_generic(Const::<N>, U1);
        j.row_mut(i).copy_from(&g.transpose());
    }
    j
}

impl<const N: usize> SerialArm<N> {
    /// `d RNEA / d q` and `d RNEA / d q'` at `(q, q', q'')` (friction and armature included),
    /// by dual numbers: the reference for the analytic `rnea_derivatives`.
    pub fn rnea_derivatives_dual(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        ddq: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
        let a = lifted(ddq);
        let by_q = rnea_generic(self, &seeded(q), &lifted(dq), &a, Terms::ALL);
        let by_dq = rnea_generic(self, &lifted(q), &seeded(dq), &a, Terms::ALL);
        (jacobian(by_q), jacobian(by_dq))
    }

    /// The analytic Jacobians of `q''` with respect to `q`, `q'` and `tau` (one world-frame
    /// pass for `M`, `q''` and the RNEA derivatives: `rnea_derivatives.rs`).
    pub fn accel_jacobians(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<AccelJacobians<N>> {
        let (chol, ddq, rq, rdq) = self.dynamics_and_derivatives(q, dq, tau)?;
        let inv = chol.inverse();
        Ok(AccelJacobians {
            d_q: -(inv * rq),
            d_dq: -(inv * rdq),
            d_tau: inv,
            ddq,
        })
    }

    /// `dM/dq_k` for every `k` (exact, by the dual CRBA): element `k` of the array.
    pub fn mass_matrix_derivatives(&self, q: &SVector<f64, N>) -> [SMatrix<f64, N, N>; N] {
        let m = crba_generic(self, &seeded(q));
        let mut out = [SMatrix::<f64, N, N>::zeros(); N];
        for i in 0..N {
            for j in 0..N {
                let g = m[i][j].eps.unwrap_generic(Const::<N>, U1);
                for (k, o) in out.iter_mut().enumerate() {
                    o[(i, j)] = g[k];
                }
            }
        }
        out
    }

    /// `M'(q, q') = sum_k dM/dq_k q'_k` (exact).
    pub fn mass_matrix_dot(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        let dm = self.mass_matrix_derivatives(q);
        let mut out = SMatrix::<f64, N, N>::zeros();
        for (k, d) in dm.iter().enumerate() {
            out += d * dq[k];
        }
        out
    }
}
