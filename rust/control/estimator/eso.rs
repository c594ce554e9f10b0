//! A linear extended state observer per output (Gao, "Scaling and bandwidth-parameterization
//! based controller tuning", ACC 2003), on the controller's one-step output model
//! `y(t+1) = C A s(t) + C B u(t) + w(t)`: the model's input gain `C B` enters through the
//! prediction, and the total disturbance `w = C D` is the extended state, with its rate `v`
//! as a second one so that a drifting disturbance (gravity along the reference, a sinusoid)
//! is extrapolated instead of lagged: `w(t+1) = w(t) + Ts v(t)`, `v(t+1) = v(t)`. The output
//! itself is measured, so its own state carries no error and is left out.
//!
//! Discrete form (docs/OBSERVERS.md): the residual `r(t) = y(t) - C A s(t-1) - C B u(t-1)`
//! measures `w(t-1)`; with `eps = r(t) - w_hat(t-1)`, the correction `w += l1 eps`,
//! `v += l2 eps` then the prediction `w_hat(t) = w + Ts v`. Gains by bandwidth placement: both
//! poles of the error dynamics at `beta = 1 - w Ts`, the forward-Euler image of Gao's double
//! pole at `-w`: `l1 = 1 - beta^2`, `l2 = (1 - beta)^2 / Ts` (characteristic polynomial
//! `(z - beta)^2`). Stable for `0 < w Ts < 2`. It estimates the same lumped `C D` as the delay
//! estimate; `G(t-1) = C D_hat(t) - C D_hat(t-1)`.

use nalgebra::{Complex, SVector};
use serde::{Deserialize, Serialize};

use super::{from_residual, initial, Estimate, Estimator, Observation};
use crate::control::config::SharedConfig;
use crate::error::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Eso<const N: usize, const K: usize> {
    /// `Ts`.
    ts: f64,
    /// `l1 + Ts l2 = 2 w Ts`: the gain of `eps` on the next estimate.
    gain: f64,
    /// `l2 / (l1 + Ts l2) = w / 2`: the rate's correction per unit of that step.
    rate_gain: f64,
    initial: SVector<f64, N>,
    predicted: Option<SVector<f64, N>>,
    /// `w_hat(t)`, the estimate the last step used.
    current: SVector<f64, N>,
    /// `v_hat(t)`.
    rate: SVector<f64, N>,
}

/// `(Ts, l1 + Ts l2, l2 / (l1 + Ts l2))` from `w` and `Ts`.
fn gains(shared: &SharedConfig) -> (f64, f64, f64) {
    let ts = shared.ts;
    let w = shared.observer_bandwidth.unwrap_or(0.5 / ts);
    let beta = 1.0 - w * ts;
    let l1 = 1.0 - beta * beta;
    let l2 = (1.0 - beta) * (1.0 - beta) / ts;
    let gain = l1 + ts * l2;
    (ts, gain, l2 / gain)
}

impl<const N: usize, const K: usize> Estimator<N, K> for Eso<N, K> {
    fn new(shared: &SharedConfig) -> Result<Self> {
        let initial = initial(shared);
        let (ts, gain, rate_gain) = gains(shared);
        Ok(Self {
            ts,
            gain,
            rate_gain,
            initial,
            predicted: None,
            current: initial,
            rate: SVector::zeros(),
        })
    }

    #[inline(always)]
    fn update(&self, obs: &Observation<'_, N, K>) -> Estimate<N, K> {
        from_residual(self.current, self.predicted, obs.y, |eps| {
            self.current + self.rate * self.ts + eps * self.gain
        })
    }

    /// The rate's correction `l2 eps` is recovered from the step's innovation
    /// (`innovation = Ts v + (l1 + Ts l2) eps`), so that nothing but the estimate crosses
    /// from `update` to `commit`.
    #[inline(always)]
    fn commit(
        &mut self,
        estimate: &Estimate<N, K>,
        _u: &SVector<f64, N>,
        predicted: &SVector<f64, N>,
        _model: &crate::linear::PreparedModel<N, K>,
    ) {
        if self.predicted.is_some() {
            self.rate += (estimate.innovation - self.rate * self.ts) * self.rate_gain;
        }
        self.current = estimate.cd;
        self.predicted = Some(*predicted);
    }

    fn reset(&mut self, _shared: &SharedConfig) {
        self.predicted = None;
        self.current = self.initial;
        self.rate = SVector::zeros();
    }

    fn check(&self, shared: &SharedConfig) -> Result<()> {
        if self.initial != initial::<N>(shared)
            || (self.ts, self.gain, self.rate_gain) != gains(shared)
        {
            return Err(Error::parameter(
                "memory.estimator",
                "its gains or initial estimate differ from the configuration's \
                 observer_bandwidth, Ts or d_init",
            ));
        }
        let values = self
            .current
            .iter()
            .chain(self.rate.iter())
            .chain(self.predicted.iter().flat_map(|p| p.iter()));
        crate::error::check_finite("memory.estimator", values)
    }

    /// A double pole `1 - w Ts` per output.
    fn poles(shared: &SharedConfig) -> Vec<Complex<f64>> {
        let w = shared.observer_bandwidth.unwrap_or(0.5 / shared.ts);
        vec![Complex::new(1.0 - w * shared.ts, 0.0); 2 * N]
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
