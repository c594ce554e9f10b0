//! The paper's estimator, the one-step delay estimate (eq. 15):
//! `D(t-1) = s(t) - A s(t-1) - B u(t-1)`, used in place of `D(t)`. The laws only ever see it
//! through the output, `C D`, so that is what is kept: the measured output minus the output
//! the model predicted for it. Before any prediction exists (the first step) the estimate is
//! `d_init` (`C D(-1)`, [unspecified]: zero by default; `"model"`: `start_from`), and the
//! innovation at the first step is zero.

use nalgebra::{Complex, SVector};
use serde::{Deserialize, Serialize};

use super::{Estimate, Estimator, Observation};
use crate::control::config::SharedConfig;
use crate::error::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Delay<const N: usize, const K: usize> {
    initial: SVector<f64, N>,
    predicted: Option<SVector<f64, N>>,
    current: SVector<f64, N>,
    previous: SVector<f64, N>,
}

impl<const N: usize, const K: usize> Delay<N, K> {
    pub fn with_initial(initial: SVector<f64, N>) -> Self {
        Self {
            initial,
            predicted: None,
            current: initial,
            previous: initial,
        }
    }
}

use super::initial;

impl<const N: usize, const K: usize> Estimator<N, K> for Delay<N, K> {
    fn new(shared: &SharedConfig) -> Result<Self> {
        Ok(Self::with_initial(initial(shared)))
    }

    #[inline(always)]
    fn update(&self, obs: &Observation<'_, N, K>) -> Estimate<N, K> {
        let current = match self.predicted {
            Some(p) => obs.y - p,
            None => self.current,
        };
        Estimate {
            cd: current,
            innovation: current - self.current,
            state: None,
            disturbance: SVector::zeros(),
        }
    }

    #[inline(always)]
    fn commit(
        &mut self,
        estimate: &Estimate<N, K>,
        _u: &SVector<f64, N>,
        predicted: &SVector<f64, N>,
        _model: &crate::linear::PreparedModel<N, K>,
    ) {
        self.previous = self.current;
        self.current = estimate.cd;
        self.predicted = Some(*predicted);
    }

    fn reset(&mut self, _shared: &SharedConfig) {
        *self = Self::with_initial(self.initial);
    }

    fn check(&self, shared: &SharedConfig) -> Result<()> {
        if self.initial != initial::<N>(shared) {
            return Err(Error::parameter(
                "memory.estimator.initial",
                "differs from the configuration's d_init",
            ));
        }
        let values = self
            .current
            .iter()
            .chain(self.previous.iter())
            .chain(self.predicted.iter().flat_map(|p| p.iter()));
        crate::error::check_finite("memory.estimator", values)
    }

    /// Deadbeat: the error `C D(t) - C D(t-1)` vanishes one step after a constant disturbance
    /// is seen.
    fn poles(_shared: &SharedConfig) -> Vec<Complex<f64>> {
        vec![Complex::new(0.0, 0.0); N]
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
