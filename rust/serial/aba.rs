//! Forward dynamics `q'' = M^-1 (tau - C q' - G - friction)` by a Cholesky factorisation of `M`
//! (stack storage; `M` is symmetric positive definite for every validated chain). `M` and the
//! bias torques come from one world-frame pass (`rnea_derivatives.rs`: `M_ij = S_i . Ic S_j`,
//! the bias from the same velocities), which costs less than a CRBA and an RNEA each computing
//! its own transforms; the CRBA and the RNEA are its test references.

use nalgebra::{Cholesky, Const, SMatrix, SVector};

use super::model::SerialArm;
use crate::error::{Error, Result};

impl<const N: usize> SerialArm<N> {
    /// The Cholesky factor of `M(q)`; an error if `M` is not numerically positive definite
    /// (non-finite or astronomically large inputs).
    pub fn mass_cholesky(&self, q: &SVector<f64, N>) -> Result<Cholesky<f64, Const<N>>> {
        let m = self.mass_matrix(q);
        Cholesky::new(m).ok_or_else(|| {
            Error::parameter(
                "q",
                "the mass matrix is not positive definite at this q (non-finite input?)",
            )
        })
    }

    /// `q''` for the applied joint torque `tau` (N m or N).
    pub fn forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>> {
        Ok(self.forward_dynamics_world(q, dq, tau)?.2)
    }

    /// `M(q)^-1`.
    pub fn mass_inverse(&self, q: &SVector<f64, N>) -> Result<SMatrix<f64, N, N>> {
        Ok(self.mass_cholesky(q)?.inverse())
    }
}
