//! The paper's metrics, accumulated online so that a long run or a batch keeps no trajectory:
//! `MSE = 1/(n Tt) sum_i sum_t e_i(t)^2`, `IAFV = sum_i sum_{t>=2} |u_i(t) - u_i(t-1)|`
//! (Section 5), plus the largest error after settling, the RMS torque and a chattering share.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// Every metric's name (as in `Metrics`, Python's result columns and `ditsmpc.METRICS`) with
/// its unit, in the order of `Metrics::values`.
pub const METRICS: [(&str, &str); 5] = [
    ("mse", "rad^2"),
    ("iafv", "N m"),
    ("max_abs_error", "rad"),
    ("rms_torque", "N m"),
    ("chattering", "1"),
];

/// The summary of one run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub mse: f64,
    pub iafv: f64,
    /// Largest `|e_i(t)|` with `t >= settling_time` (rad); NaN when no step is past it.
    pub max_abs_error: f64,
    /// `sqrt(mean tau_i^2)` (N m).
    pub rms_torque: f64,
    /// Share of consecutive torque increments that change sign, over joints (0: smooth, 1: period-2).
    pub chattering: f64,
    /// Number of steps the metrics cover.
    pub steps: usize,
}

impl Metrics {
    /// The values in the order of `METRICS`.
    pub fn values(&self) -> [f64; 5] {
        [
            self.mse,
            self.iafv,
            self.max_abs_error,
            self.rms_torque,
            self.chattering,
        ]
    }
}

/// Online accumulator of `Metrics`.
#[derive(Debug, Clone, Copy)]
pub struct MetricAccumulator<const N: usize> {
    sum_e2: f64,
    sum_tau2: f64,
    iafv: f64,
    max_abs_error: f64,
    settled_steps: usize,
    sign_changes: u64,
    increments: u64,
    steps: usize,
    last_tau: Option<SVector<f64, N>>,
    last_delta: SVector<f64, N>,
}

impl<const N: usize> Default for MetricAccumulator<N> {
    fn default() -> Self {
        Self {
            sum_e2: 0.0,
            sum_tau2: 0.0,
            iafv: 0.0,
            max_abs_error: 0.0,
            settled_steps: 0,
            sign_changes: 0,
            increments: 0,
            steps: 0,
            last_tau: None,
            last_delta: SVector::zeros(),
        }
    }
}

impl<const N: usize> MetricAccumulator<N> {
    /// Adds one step: position error `e`, torque `tau`, and whether it is past the settling time.
    #[inline]
    pub fn push(&mut self, e: &SVector<f64, N>, tau: &SVector<f64, N>, settled: bool) {
        self.sum_e2 += e.norm_squared();
        self.sum_tau2 += tau.norm_squared();
        if settled {
            self.max_abs_error = self.max_abs_error.max(e.amax());
            self.settled_steps += 1;
        }
        if let Some(last) = self.last_tau {
            let delta = tau - last;
            self.iafv += delta.abs().sum();
            if self.steps >= 2 {
                for i in 0..N {
                    if delta[i] * self.last_delta[i] < 0.0 {
                        self.sign_changes += 1;
                    }
                }
                self.increments += N as u64;
            }
            self.last_delta = delta;
        }
        self.last_tau = Some(*tau);
        self.steps += 1;
    }

    pub fn finish(&self) -> Metrics {
        let count = (self.steps * N) as f64;
        let mean = |sum: f64| {
            if self.steps == 0 {
                f64::NAN
            } else {
                sum / count
            }
        };
        Metrics {
            mse: mean(self.sum_e2),
            iafv: self.iafv,
            max_abs_error: if self.settled_steps == 0 {
                f64::NAN
            } else {
                self.max_abs_error
            },
            rms_torque: mean(self.sum_tau2).sqrt(),
            chattering: if self.increments == 0 {
                0.0
            } else {
                self.sign_changes as f64 / self.increments as f64
            },
            steps: self.steps,
        }
    }
}

/// Online RMS of the disturbance estimate's own error, `C D(t) - C D_hat(t)`, over the steps
/// past the settling time that have an estimate (the closed loop's `estimate_error`).
#[derive(Debug, Clone, Copy, Default)]
pub struct EstimateErrorAccumulator<const N: usize> {
    sum: f64,
    steps: usize,
}

impl<const N: usize> EstimateErrorAccumulator<N> {
    /// Adds one step's error `C D(t) - C D_hat(t)`.
    #[inline]
    pub fn push(&mut self, error: &SVector<f64, N>) {
        self.sum += error.norm_squared();
        self.steps += 1;
    }

    /// `sqrt(mean over steps and outputs of the squared error)`; NaN when no step was added.
    pub fn finish(&self) -> f64 {
        if self.steps == 0 {
            f64::NAN
        } else {
            (self.sum / (self.steps * N) as f64).sqrt()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn hand_computed_metrics() {
        let mut acc = MetricAccumulator::<2>::default();
        let taus = [
            Vector2::new(1.0, 0.0),
            Vector2::new(3.0, -1.0),
            Vector2::new(2.0, 1.0),
        ];
        let errs = [
            Vector2::new(0.1, 0.0),
            Vector2::new(-0.2, 0.1),
            Vector2::new(0.0, 0.3),
        ];
        for (k, (e, t)) in errs.iter().zip(&taus).enumerate() {
            acc.push(e, t, k >= 1);
        }
        let m = acc.finish();
        assert!((m.mse - (0.01 + 0.04 + 0.01 + 0.09) / 6.0).abs() < 1e-15);
        assert!((m.iafv - (2.0 + 1.0 + 1.0 + 2.0)).abs() < 1e-15);
        assert_eq!(m.max_abs_error, 0.3);
        // Increments: (2, -1) then (-1, 2): both joints change sign.
        assert_eq!(m.chattering, 1.0);
        let mut unsettled = MetricAccumulator::<2>::default();
        unsettled.push(&errs[0], &taus[0], false);
        assert!(unsettled.finish().max_abs_error.is_nan());
        assert!((m.rms_torque - ((1.0 + 9.0 + 1.0 + 4.0 + 1.0) / 6.0f64).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn estimate_error_is_the_rms_over_steps_and_outputs() {
        let mut acc = EstimateErrorAccumulator::<2>::default();
        assert!(acc.finish().is_nan());
        acc.push(&Vector2::new(3.0, 0.0));
        acc.push(&Vector2::new(-1.0, 2.0));
        assert!((acc.finish() - (14.0f64 / 4.0).sqrt()).abs() < 1e-15);
    }
}
