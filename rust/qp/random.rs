//! Random constrained-DITSMPC instances, shared by the tests, the benchmark and the latency
//! script (examples/qp_latency.rs) so that all three measure the same problems.

use nalgebra::{SMatrix, SVector};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::control::law::constrained::{ConstrainedDitsmpc, QpSolver};
use crate::control::law::predictive::PredictiveHorizon;
use crate::error::Result;

/// One step's QP: the model, the law's vectors and the limits.
#[derive(Debug, Clone)]
pub struct Instance<const N: usize> {
    pub nh: usize,
    pub nc: usize,
    pub lambda1: f64,
    pub y: f64,
    pub cb: SMatrix<f64, N, N>,
    pub u_eq: SVector<f64, N>,
    pub h: SVector<f64, N>,
    pub innovation: SVector<f64, N>,
    pub tau_max: SVector<f64, N>,
    pub dtau_max: SVector<f64, N>,
    pub tau_prev: SVector<f64, N>,
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    (rng.random_range(lo.ln()..hi.ln())).exp()
}

impl<const N: usize> Instance<N> {
    /// A random feasible instance (`|tau_prev| <= tau_max`): `CB` well or badly scaled and
    /// conditioned, `Y` from 0 to far above `|lambda1 CB|^2`, limits that bind often, some
    /// infinite, and the sliding variables scaled so that the predictive moves matter.
    pub fn random(rng: &mut ChaCha8Rng, max_horizon: usize) -> Self {
        let nh = rng.random_range(1..=max_horizon);
        let nc = rng.random_range(1..=nh);
        Self::random_sized(rng, nh, nc)
    }

    /// `random` with the horizons given.
    pub fn random_sized(rng: &mut ChaCha8Rng, nh: usize, nc: usize) -> Self {
        let lambda1 = log_uniform(rng, 0.2, 5.0);
        let cb_scale = log_uniform(rng, 1e-6, 1.0);
        let mut cb = SMatrix::<f64, N, N>::from_fn(|_, _| normal(rng) * 0.3);
        for i in 0..N {
            cb[(i, i)] += 1.0 + rng.random_range(0.0..2.0);
        }
        cb *= cb_scale;
        let p2 = (cb * lambda1).norm_squared();
        let y = match rng.random_range(0..6) {
            0 => 0.0,
            _ => p2 * log_uniform(rng, 1e-4, 1e8),
        };
        let s = log_uniform(rng, 0.1, 100.0);
        let u_eq = SVector::<f64, N>::from_fn(|_, _| normal(rng) * 2.0 * s);
        let tau_max = SVector::<f64, N>::from_fn(|_, _| match rng.random_range(0..10) {
            0 => f64::INFINITY,
            _ => rng.random_range(0.2..3.0) * s,
        });
        let dtau_max = SVector::<f64, N>::from_fn(|_, _| match rng.random_range(0..8) {
            0 => f64::INFINITY,
            _ => rng.random_range(0.05..2.0) * s,
        });
        let tau_prev = SVector::<f64, N>::from_fn(|i, _| {
            let t = tau_max[i].min(3.0 * s);
            rng.random_range(-t..=t)
        });
        // Moves of about `s * factor`: `u_mp ~ (P^T P + Y)^-1 P^T h`, so `h ~ s (p2 + y) / p`.
        let p = p2.sqrt();
        let factor = log_uniform(rng, 1e-3, 10.0);
        let hs = s * factor * (p2 + y) / p;
        let h = SVector::<f64, N>::from_fn(|_, _| normal(rng) * hs);
        let innovation = SVector::<f64, N>::from_fn(|_, _| normal(rng) * hs * 0.3);
        Self {
            nh,
            nc,
            lambda1,
            y,
            cb,
            u_eq,
            h,
            innovation,
            tau_max,
            dtau_max,
            tau_prev,
        }
    }

    /// The unconstrained law's torque `u_eq + u_mp` (eq. 74 with its closed-form gains).
    pub fn raw(&self) -> Result<SVector<f64, N>> {
        let g = PredictiveHorizon::blocked(self.nh, self.nc, self.lambda1, self.y)
            .gains(&self.cb, self.lambda1)?;
        Ok(self.u_eq - g.k_h * self.h - g.k_g * self.innovation)
    }

    pub fn stage(&self, solver: QpSolver) -> ConstrainedDitsmpc<N> {
        ConstrainedDitsmpc::new(
            self.nh,
            self.nc,
            self.lambda1,
            self.y,
            solver,
            self.tau_max,
            self.dtau_max,
        )
    }

    /// One constrained step of `stage` on this instance.
    pub fn solve(
        &self,
        stage: &mut ConstrainedDitsmpc<N>,
        raw: &SVector<f64, N>,
    ) -> Result<(SVector<f64, N>, [bool; N])> {
        stage.set_limits(self.tau_max, self.dtau_max);
        stage.solve(
            &self.cb,
            &self.u_eq,
            raw,
            &self.h,
            &self.innovation,
            &self.tau_prev,
        )
    }
}
