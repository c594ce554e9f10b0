//! Disturbance estimation behind a small interface. The paper's estimator is the one-step delay
//! estimate (eq. 15): `D(t-1) = s(t) - A s(t-1) - B u(t-1)`, used in place of `D(t)`. The laws
//! only ever see it through the output, `C D`, so that is what is kept.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

/// What the controller needs of a disturbance estimator.
pub trait DisturbanceEstimator<const N: usize>: Clone + Send + Sync {
    /// Takes the measured output `y(t) = C s(t)` and returns the estimate of `C D(t)` to use now.
    fn update(&mut self, y: &SVector<f64, N>) -> SVector<f64, N>;
    /// `G(t-1) = C (D(t-1) - Dhat(t-1))` (eqs. 71-72): the change of the estimate since the
    /// previous step, valid after `update`.
    fn innovation(&self) -> SVector<f64, N>;
    /// Records `C A s(t) + C B u(t)`, the output the model predicts for `t+1` without
    /// disturbance, computed with the model that produced `u(t)`.
    fn record_prediction(&mut self, predicted: SVector<f64, N>);
    /// Forgets everything (back to the first-step choice).
    fn reset(&mut self);
}

/// The delay estimate of eq. 15. Before any prediction exists (the first step) the estimate is
/// `initial` (`C D(-1)`, [unspecified]: zero by default), and the innovation at the first step is
/// zero.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DelayEstimator<const N: usize> {
    initial: SVector<f64, N>,
    predicted: Option<SVector<f64, N>>,
    current: SVector<f64, N>,
    previous: SVector<f64, N>,
}

impl<const N: usize> DelayEstimator<N> {
    pub fn new(initial: SVector<f64, N>) -> Self {
        Self {
            initial,
            predicted: None,
            current: initial,
            previous: initial,
        }
    }
}

impl<const N: usize> DisturbanceEstimator<N> for DelayEstimator<N> {
    #[inline]
    fn update(&mut self, y: &SVector<f64, N>) -> SVector<f64, N> {
        self.previous = self.current;
        if let Some(p) = self.predicted {
            self.current = y - p;
        }
        self.current
    }

    #[inline]
    fn innovation(&self) -> SVector<f64, N> {
        self.current - self.previous
    }

    #[inline]
    fn record_prediction(&mut self, predicted: SVector<f64, N>) {
        self.predicted = Some(predicted);
    }

    fn reset(&mut self) {
        *self = Self::new(self.initial);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn delay_estimate_is_measurement_minus_prediction() {
        let mut est = DelayEstimator::new(Vector2::zeros());
        assert_eq!(est.update(&Vector2::new(1.0, 2.0)), Vector2::zeros());
        assert_eq!(est.innovation(), Vector2::zeros());
        est.record_prediction(Vector2::new(0.5, 2.5));
        assert_eq!(est.update(&Vector2::new(1.0, 2.0)), Vector2::new(0.5, -0.5));
        assert_eq!(est.innovation(), Vector2::new(0.5, -0.5));
        est.record_prediction(Vector2::new(1.0, 1.0));
        assert_eq!(
            est.update(&Vector2::new(1.25, 1.0)),
            Vector2::new(0.25, 0.0)
        );
        assert_eq!(est.innovation(), Vector2::new(-0.25, 0.5));
        est.reset();
        assert_eq!(est.update(&Vector2::new(9.0, 9.0)), Vector2::zeros());
    }
}
