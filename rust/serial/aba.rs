//! Forward dynamics `q'' = M^-1 (tau - C q' - G - friction)` by a Cholesky factorisation of `M`
//! (stack storage; `M` is symmetric positive definite for every validated chain). `M` and the
//! bias torques come from one world-frame pass (`lanes.rs`, the `f64` instance of the lane
//! form: `M_ij = S_i . Ic S_j`, the bias from the same velocities), which costs less than a CRBA
//! and an RNEA each computing its own transforms; the CRBA and the RNEA are its test references.

use nalgebra::{Cholesky, Const, SMatrix, SVector};

use super::lanes::{kinematics_lanes, solve_dynamics};
use super::model::SerialArm;
use super::rnea::to_array;
use super::rnea_derivatives::not_positive_definite;
use crate::error::Result;
use crate::lanes::PlantTrig;

impl<const N: usize> SerialArm<N> {
    /// The Cholesky factor of `M(q)`; an error if `M` is not numerically positive definite
    /// (non-finite or astronomically large inputs).
    pub fn mass_cholesky(&self, q: &SVector<f64, N>) -> Result<Cholesky<f64, Const<N>>> {
        let m = self.mass_matrix(q);
        Cholesky::new(m).ok_or_else(not_positive_definite)
    }

    /// `q''` for the applied joint torque `tau` (N m or N).
    pub fn forward_dynamics(
        &self,
        q: &SVector<f64, N>,
        dq: &SVector<f64, N>,
        tau: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>> {
        let dq = to_array(dq);
        let k = kinematics_lanes::<f64, PlantTrig, N>(self, &to_array(q), &dq);
        let (ddq, _, ok) = solve_dynamics(self, &k, &dq, &to_array(tau));
        if !ok {
            return Err(not_positive_definite());
        }
        Ok(SVector::from(ddq))
    }

    /// `M(q)^-1`.
    pub fn mass_inverse(&self, q: &SVector<f64, N>) -> Result<SMatrix<f64, N, N>> {
        Ok(self.mass_cholesky(q)?.inverse())
    }
}
