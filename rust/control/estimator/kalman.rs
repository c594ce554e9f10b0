//! A Kalman filter on the controller's one-step output model augmented with a random-walk
//! disturbance: `y(t+1) = C A s(t) + C B u(t) + w(t)`, `w(t+1) = w(t) + xi(t)` with
//! `xi ~ N(0, kalman_q I)`, and the residual `r(t) = y(t) - C A s(t-1) - C B u(t-1) = w(t-1) +
//! nu(t)`, `nu ~ N(0, kalman_r I)` standing for the sensor noise that the residual carries.
//! The model (`A`, `B`, which `model = "reference"` changes every step) enters only through the
//! prediction, so the filter's covariance does not depend on it: the gain is the same for every
//! model and costs nothing to follow it. Both noises are the same on every output, so the
//! covariance is one number shared by the outputs.
//!
//! Per step, with the prior variance `P` of `w(t-1)`: `K = P / (P + r)`,
//! `C D_hat(t) = C D_hat(t-1) + K (r(t) - C D_hat(t-1))`, and the next prior `K r + q`
//! (`= P r / (P + r) + q`). `kalman_p0 = None` is the steady-state filter: `P` the Riccati
//! equation's fixed point `P = (q + sqrt(q^2 + 4 q r)) / 2` from the first step (the gain
//! `K = a / (a + 2 r/q)`, `a = 1 + sqrt(1 + 4 r/q)`); a number starts the time-varying filter
//! there. Estimates the same lumped `C D` as the delay estimate (the gravity remainder
//! included); `G(t-1) = C D_hat(t) - C D_hat(t-1)`. It filters the residual's noise; it does
//! not filter the state the law uses (docs/OBSERVERS.md).

use nalgebra::{Complex, SVector};
use serde::{Deserialize, Serialize};

use super::{from_residual, initial, Estimate, Estimator, Observation};
use crate::control::config::SharedConfig;
use crate::error::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Kalman<const N: usize, const K: usize> {
    q: f64,
    r: f64,
    /// The steady-state gain, `None` for the time-varying filter.
    steady: Option<f64>,
    /// The prior variance of the next measured disturbance (time-varying filter; 0 unused).
    variance: f64,
    initial: SVector<f64, N>,
    predicted: Option<SVector<f64, N>>,
    current: SVector<f64, N>,
}

/// The steady-state gain for `q`, `r` (the fixed point of `P -> P r / (P + r) + q`, as a
/// function of `r / q` only).
pub fn steady_gain(q: f64, r: f64) -> f64 {
    let ratio = r / q;
    let a = 1.0 + (1.0 + 4.0 * ratio).sqrt();
    a / (a + 2.0 * ratio)
}

impl<const N: usize, const K: usize> Kalman<N, K> {
    #[inline(always)]
    fn gain(&self) -> f64 {
        match self.steady {
            Some(k) => k,
            None => self.variance / (self.variance + self.r),
        }
    }
}

impl<const N: usize, const K: usize> Estimator<N, K> for Kalman<N, K> {
    fn new(shared: &SharedConfig) -> Result<Self> {
        let (q, r) = (shared.kalman_q, shared.kalman_r);
        let gain = steady_gain(q, r);
        if !(gain.is_finite() && gain > 0.0) {
            return Err(Error::parameter(
                "kalman_r",
                format!(
                    "kalman_r / kalman_q = {:e} is out of range: the steady-state gain is {gain}",
                    r / q
                ),
            ));
        }
        let initial = initial(shared);
        Ok(Self {
            q,
            r,
            steady: shared.kalman_p0.is_none().then_some(gain),
            variance: shared.kalman_p0.unwrap_or(0.0),
            initial,
            predicted: None,
            current: initial,
        })
    }

    #[inline(always)]
    fn update(&self, obs: &Observation<'_, N, K>) -> Estimate<N, K> {
        from_residual(self.current, self.predicted, obs.y, |eps| {
            self.current + eps * self.gain()
        })
    }

    #[inline(always)]
    fn commit(
        &mut self,
        estimate: &Estimate<N, K>,
        _u: &SVector<f64, N>,
        predicted: &SVector<f64, N>,
        _model: &crate::linear::PreparedModel<N, K>,
    ) {
        if self.steady.is_none() && self.predicted.is_some() {
            self.variance = self.gain() * self.r + self.q;
        }
        self.current = estimate.cd;
        self.predicted = Some(*predicted);
    }

    fn reset(&mut self, shared: &SharedConfig) {
        self.predicted = None;
        self.current = self.initial;
        self.variance = shared.kalman_p0.unwrap_or(0.0);
    }

    fn check(&self, shared: &SharedConfig) -> Result<()> {
        let fresh = <Self as Estimator<N, K>>::new(shared)?;
        if self.initial != fresh.initial
            || (self.q, self.r) != (fresh.q, fresh.r)
            || self.steady != fresh.steady
        {
            return Err(Error::parameter(
                "memory.estimator",
                "its noise variances or initial estimate differ from the configuration's \
                 kalman_q, kalman_r, kalman_p0 or d_init",
            ));
        }
        if self.steady.is_none() && !(self.variance.is_finite() && self.variance > 0.0) {
            return Err(Error::parameter(
                "memory.estimator.variance",
                "must be finite and positive",
            ));
        }
        let values = self
            .current
            .iter()
            .chain(self.predicted.iter().flat_map(|p| p.iter()));
        crate::error::check_finite("memory.estimator", values)
    }

    /// `1 - K` per output with the steady-state gain (the limit of the time-varying filter).
    fn poles(shared: &SharedConfig) -> Vec<Complex<f64>> {
        let k = steady_gain(shared.kalman_q, shared.kalman_r);
        vec![Complex::new(1.0 - k, 0.0); N]
    }

    fn current(&self) -> SVector<f64, N> {
        self.current
    }

    fn start_from(&mut self, cd: SVector<f64, N>) {
        self.current = cd;
    }

    fn predicted(&self) -> Option<SVector<f64, N>> {
        self.predicted
    }
}
