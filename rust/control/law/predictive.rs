//! The closed-form predictive gain of DITSMPC (eqs. 66-74).
//!
//! With `P = lambda1 CB`, `Phi = L (x) P` (`L` the `Nh x Nh` lower-triangular matrix of ones),
//! `Psi = 1 (x) I`, `Gamma = L (x) lambda1 I`, and the future innovations taken equal to the last
//! one (eq. 73), the first block of eq. 74 is `u_mp = -K_h h(t) - K_g G(t-1)`. Diagonalising
//! `L^T L = Q diag(l) Q^T` once per horizon turns `(Phi^T Phi + Y I)^-1` into `Nh` small
//! `n x n` solves:
//!
//! `K_h = sum_k a_k (l_k P^T P + Y I)^-1 P^T`, `a = Q[0, :] .* (Q^T L^T 1)`,
//! `K_g = sum_k b_k (l_k P^T P + Y I)^-1 P^T`, `b = lambda1 Q[0, :] .* (Q^T L^T L 1)`.
//!
//! The dense `2nNh x 2nNh` formula is kept in the tests as the oracle.

use nalgebra::{DMatrix, DVector, SMatrix};

use crate::error::{Error, Result};

/// The horizon's part of the gain: independent of the model, computed once per (Nh, lambda1).
#[derive(Debug, Clone, PartialEq)]
pub struct PredictiveHorizon {
    /// Eigenvalues `l_k` of `L^T L` (all > 0).
    eigenvalues: Vec<f64>,
    /// Weights `a_k` of `K_h`.
    weight_h: Vec<f64>,
    /// Weights `b_k` of `K_g` (they include `lambda1`, from `Gamma`).
    weight_g: Vec<f64>,
    /// The control weight `Y` of eq. 67.
    y_weight: f64,
}

/// The two `n x n` gains of `u_mp = -K_h h - K_g G`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictiveGains<const N: usize> {
    pub k_h: SMatrix<f64, N, N>,
    pub k_g: SMatrix<f64, N, N>,
}

impl<const N: usize> Default for PredictiveGains<N> {
    fn default() -> Self {
        Self {
            k_h: SMatrix::zeros(),
            k_g: SMatrix::zeros(),
        }
    }
}

/// `Lb = L E`: entry `(r, c)` counts the steps `k <= r` whose move is block `c`
/// (`min(k, Nc - 1) = c`).
pub fn blocking(horizon: usize, control: usize) -> DMatrix<f64> {
    DMatrix::from_fn(horizon, control, |r, c| {
        if c + 1 < control {
            f64::from(u8::from(r >= c))
        } else if r + 1 >= control {
            (r + 2 - control) as f64
        } else {
            0.0
        }
    })
}

impl PredictiveHorizon {
    /// `horizon` = Nh >= 1, `lambda1` > 0, `y_weight` = Y >= 0 (validated by the caller's config).
    pub fn new(horizon: usize, lambda1: f64, y_weight: f64) -> Self {
        Self::blocked(horizon, horizon, lambda1, y_weight)
    }

    /// The gain with move blocking over `control` = Nc in `[1, Nh]` moves.
    pub fn blocked(horizon: usize, control: usize, lambda1: f64, y_weight: f64) -> Self {
        let l = DMatrix::from_fn(horizon, horizon, |i, j| if i >= j { 1.0 } else { 0.0 });
        let lb = if control == horizon {
            l.clone()
        } else {
            blocking(horizon, control)
        };
        let ltl = lb.transpose() * &lb;
        let eig = ltl.clone().symmetric_eigen();
        let q = &eig.eigenvectors;
        let ones = DVector::from_element(horizon, 1.0);
        let lt1 = lb.transpose() * &ones;
        let ltl1 = lb.transpose() * (&l * &ones);
        let a = q.transpose() * lt1;
        let b = q.transpose() * ltl1 * lambda1;
        Self {
            eigenvalues: eig.eigenvalues.iter().copied().collect(),
            weight_h: (0..control).map(|k| q[(0, k)] * a[k]).collect(),
            weight_g: (0..control).map(|k| q[(0, k)] * b[k]).collect(),
            y_weight,
        }
    }

    /// `K_h`, `K_g` for `CB` (eq. 74). Fails if some `l_k P^T P + Y I` is not positive definite,
    /// which happens only for a singular `CB` with `Y = 0`.
    pub fn gains<const N: usize>(
        &self,
        cb: &SMatrix<f64, N, N>,
        lambda1: f64,
    ) -> Result<PredictiveGains<N>> {
        let p = cb * lambda1;
        let pt = p.transpose();
        let ptp = pt * p;
        let mut k_h = SMatrix::<f64, N, N>::zeros();
        let mut k_g = SMatrix::<f64, N, N>::zeros();
        for ((&l, &a), &b) in self
            .eigenvalues
            .iter()
            .zip(&self.weight_h)
            .zip(&self.weight_g)
        {
            let mut m = ptp * l;
            for i in 0..N {
                m[(i, i)] += self.y_weight;
            }
            let Some(chol) = m.cholesky() else {
                return Err(Error::model(
                    "CB",
                    "Phi^T Phi + Y I is not positive definite (C B singular with Y = 0, or C B too large or small)",
                ));
            };
            let solved = chol.solve(&pt);
            k_h += solved * a;
            k_g += solved * b;
        }
        Ok(PredictiveGains { k_h, k_g })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    /// The dense formula `V (Phi^T Phi + Y I)^-1 Phi^T [Psi, Gamma 1]` with explicit blocks,
    /// and the condition number of the matrix it inverts.
    fn dense(
        cb: &Matrix2<f64>,
        lambda1: f64,
        y: f64,
        nh: usize,
    ) -> (Matrix2<f64>, Matrix2<f64>, f64) {
        let n = 2;
        let big = n * nh;
        let mut phi = DMatrix::zeros(big, big);
        let mut gamma = DMatrix::zeros(big, big);
        let mut psi = DMatrix::zeros(big, n);
        for i in 0..nh {
            for j in 0..=i {
                phi.view_mut((i * n, j * n), (n, n))
                    .copy_from(&(cb * lambda1));
                gamma
                    .view_mut((i * n, j * n), (n, n))
                    .copy_from(&(Matrix2::identity() * lambda1));
            }
            psi.view_mut((i * n, 0), (n, n))
                .copy_from(&Matrix2::identity());
        }
        let hess = phi.transpose() * &phi + DMatrix::identity(big, big) * y;
        let sv = hess.clone().singular_values();
        let cond = sv.max() / sv.min();
        let w = hess.lu().solve(&phi.transpose()).unwrap();
        let kh = (&w * &psi).rows(0, n).into_owned();
        let kg = (&w * &gamma * &psi).rows(0, n).into_owned();
        (
            Matrix2::from_column_slice(kh.as_slice()),
            Matrix2::from_column_slice(kg.as_slice()),
            cond,
        )
    }

    #[test]
    fn closed_form_equals_dense_formula() {
        let cbs = [
            Matrix2::new(4.0e-6, -1.5e-6, -1.5e-6, 9.0e-6),
            Matrix2::new(1.0, 0.2, -0.3, 0.8),
            Matrix2::new(2.0e-3, 1.0e-3, 0.0, 5.0e-4),
        ];
        for cb in &cbs {
            for &nh in &[1usize, 2, 10, 30] {
                for &y in &[0.0, 1e-3, 1.0, 4500.0] {
                    let lambda1 = 0.975;
                    let g = PredictiveHorizon::new(nh, lambda1, y)
                        .gains(cb, lambda1)
                        .unwrap();
                    let (kh, kg, cond) = dense(cb, lambda1, y, nh);
                    let tol = 1e-13 * cond;
                    let rel_h = (g.k_h - kh).norm() / kh.norm();
                    let rel_g = (g.k_g - kg).norm() / kg.norm();
                    assert!(
                        rel_h <= tol,
                        "K_h: N={nh} Y={y} cb={cb} rel {rel_h:e} > {tol:e}"
                    );
                    assert!(
                        rel_g <= tol,
                        "K_g: N={nh} Y={y} cb={cb} rel {rel_g:e} > {tol:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn singular_cb_without_weight_is_a_model_error() {
        let h = PredictiveHorizon::new(3, 1.0, 0.0);
        assert!(matches!(
            h.gains(&Matrix2::zeros(), 1.0),
            Err(Error::Model { .. })
        ));
    }
}
