//! The nonlinear disturbance observer of Chen, Ballance, Gawthrop and O'Reilly (IEEE TIE 47(4),
//! 2000) in a discrete form. Their observer `z' = -L z + L (C q' + G - tau - p)`,
//! `d_hat = z + p(q')` with `dp/dt = L M(q) q''` makes the estimation error obey
//! `e' = -L e` without measuring acceleration; with their gain `L = X^-1 M(q)^-1` chosen so that
//! `L M` is `w I`, the error decays at the rate `w` on every joint.
//!
//! Discrete form used here (docs/OBSERVERS.md): what the estimate is fed is the disturbance
//! the model leaves over one period, `r(t) = y(t) - C A s(t-1) - C B u(t-1)` (the residual of
//! eq. 15, which needs no acceleration either), and the error dynamics `e' = -w e` are
//! discretized by forward Euler: `C D_hat(t) = C D_hat(t-1) + w Ts (r(t) - C D_hat(t-1))`. So
//! the error of a constant disturbance is `e(t) = (1 - w Ts)^t e(0)`: one pole `1 - w Ts` per
//! output, stable for `0 < w Ts < 2` (the limit `validate` enforces). It estimates the same
//! lumped `C D` as the delay estimate (gravity remainder included); a scalar gain commutes
//! with `CB`, so on a fixed model it equals the torque-space observer `CB d_hat`. `w Ts = 1`
//! is the delay estimate. `G(t-1) = C D_hat(t) - C D_hat(t-1)`.

use nalgebra::{Complex, SVector};
use serde::{Deserialize, Serialize};

use super::{from_residual, initial, Estimate, Estimator, Observation};
use crate::control::config::SharedConfig;
use crate::error::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ndob<const N: usize, const K: usize> {
    /// `w Ts`.
    gain: f64,
    initial: SVector<f64, N>,
    predicted: Option<SVector<f64, N>>,
    current: SVector<f64, N>,
}

fn gain(shared: &SharedConfig) -> f64 {
    shared.observer_bandwidth.unwrap_or(0.5 / shared.ts) * shared.ts
}

impl<const N: usize, const K: usize> Estimator<N, K> for Ndob<N, K> {
    fn new(shared: &SharedConfig) -> Result<Self> {
        let initial = initial(shared);
        Ok(Self {
            gain: gain(shared),
            initial,
            predicted: None,
            current: initial,
        })
    }

    #[inline(always)]
    fn update(&self, obs: &Observation<'_, N, K>) -> Estimate<N, K> {
        from_residual(self.current, self.predicted, obs.y, |eps| {
            self.current + eps * self.gain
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
        self.current = estimate.cd;
        self.predicted = Some(*predicted);
    }

    fn reset(&mut self, _shared: &SharedConfig) {
        self.predicted = None;
        self.current = self.initial;
    }

    fn check(&self, shared: &SharedConfig) -> Result<()> {
        if self.initial != initial::<N>(shared) || self.gain != gain(shared) {
            return Err(Error::parameter(
                "memory.estimator",
                "its gain or initial estimate differs from the configuration's \
                 observer_bandwidth, Ts or d_init",
            ));
        }
        let values = self
            .current
            .iter()
            .chain(self.predicted.iter().flat_map(|p| p.iter()));
        crate::error::check_finite("memory.estimator", values)
    }

    fn poles(shared: &SharedConfig) -> Vec<Complex<f64>> {
        vec![Complex::new(1.0 - gain(shared), 0.0); N]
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
