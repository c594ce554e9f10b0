//! Disturbance estimators behind one trait, and their registry.
//!
//! The laws work in absolute coordinates, so the lumped disturbance `D` of eq. 6 holds the
//! external torque and everything the linear model does not explain (at the paper's operating
//! points, hundreds of N m of gravity torque). An estimator returns the estimate of `C D` to use
//! now and `G(t-1)`, the change of that estimate (eqs. 71-72), and may return a filtered state
//! for the law to use. It sees the measured state, the torque applied at the previous step and
//! the model in use. An estimator is one file plus one line of `estimators!` below.

mod delay;
mod eso;
mod kalman;
mod kalman_state;
mod ndob;

use nalgebra::{Complex, SVector};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

use super::config::SharedConfig;
use crate::error::{Error, Result};
use crate::linear::PreparedModel;
use crate::plant::FullState;

/// What an estimator sees at a step, before the law.
pub struct Observation<'a, const N: usize, const K: usize> {
    /// The measured state `s(t)`.
    pub s: &'a FullState<N, K>,
    /// The measured output `y(t) = C s(t)`.
    pub y: &'a SVector<f64, N>,
    /// The torque applied at the previous step (`None` at the first step).
    pub last_input: Option<&'a SVector<f64, N>>,
    /// The model this step uses.
    pub model: &'a PreparedModel<N, K>,
}

/// The initial estimate the configuration gives: the `d_init` values, zero for none or for
/// `"model"` (which the first observation then supplies).
/// The estimate of an observer driven by the one-period residual
/// `eps = y(t) - predicted - C D_hat(t-1)`: `next(eps)` is the observer's new `C D_hat(t)`,
/// the innovation its change; before any prediction exists, the current estimate unchanged.
#[inline(always)]
pub(crate) fn from_residual<const N: usize, const K: usize>(
    current: SVector<f64, N>,
    predicted: Option<SVector<f64, N>>,
    y: &SVector<f64, N>,
    next: impl FnOnce(SVector<f64, N>) -> SVector<f64, N>,
) -> Estimate<N, K> {
    let (cd, innovation) = match predicted {
        Some(p) => {
            let cd = next(y - p - current);
            (cd, cd - current)
        }
        None => (current, SVector::zeros()),
    };
    Estimate {
        cd,
        innovation,
        state: None,
        disturbance: SVector::zeros(),
    }
}

pub(crate) fn initial<const N: usize>(shared: &SharedConfig) -> SVector<f64, N> {
    shared
        .d_init
        .as_ref()
        .and_then(|d| d.values())
        .map_or(SVector::zeros(), SVector::from_column_slice)
}

/// What an estimator returns at a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate<const N: usize, const K: usize> {
    /// The estimate of `C D` to use now.
    pub cd: SVector<f64, N>,
    /// `G(t-1)`, the change of the estimate since the previous step (DITSMPC's eq. 72).
    pub innovation: SVector<f64, N>,
    /// A filtered state for the law to use instead of the measured one, if the estimator
    /// makes one.
    pub state: Option<FullState<N, K>>,
    /// The estimator's own disturbance estimate carried from `update` to `commit` (the
    /// torque-like `D` of `kalman_state`; zero for the others).
    pub disturbance: SVector<f64, N>,
}

/// A disturbance estimator. A step reads it (`update`, before the law) and, only when the whole
/// step succeeded, moves it on (`commit`, after the law), so that a failed step leaves it as it
/// was without a copy of it being made. `Copy`, so that nothing allocates per step.
pub trait Estimator<const N: usize, const K: usize>:
    Copy + std::fmt::Debug + PartialEq + Send + Sync + Serialize + DeserializeOwned
{
    fn new(shared: &SharedConfig) -> Result<Self>;
    /// The estimate for this step, from the observation; the estimator is not changed.
    fn update(&self, obs: &Observation<'_, N, K>) -> Estimate<N, K>;
    /// Moves the estimator on: `estimate` is what `update` returned this step (an estimator
    /// that needs more of the step, e.g. a filter's covariance, computes it in `update` and
    /// carries it there), `u` the torque `u(t)` applied, and `predicted = C A s + C B u` the
    /// output the step's model predicts for `t + 1` without disturbance, `model` the step's
    /// model.
    fn commit(
        &mut self,
        estimate: &Estimate<N, K>,
        u: &SVector<f64, N>,
        predicted: &SVector<f64, N>,
        model: &PreparedModel<N, K>,
    );
    /// Back to the state right after construction (from the shared keywords, e.g. `d_init`).
    fn reset(&mut self, shared: &SharedConfig);
    /// Checks a memory read back from a document against the configuration.
    fn check(&self, shared: &SharedConfig) -> Result<()>;
    /// The poles of the estimation error's dynamics on the linear model with a constant
    /// disturbance (each output's, listed once per output), for `diagnostics()`.
    fn poles(shared: &SharedConfig) -> Vec<Complex<f64>>;
    /// The estimate of `C D` the last committed step used (`d_init` before any step).
    fn current(&self) -> SVector<f64, N>;
    /// Makes `cd` the estimate before the first step (`d_init = "model"`, computed by the
    /// controller at its first step on a copy of the estimator).
    fn start_from(&mut self, cd: SVector<f64, N>);
    /// The output the last committed step's model predicted for the next step without
    /// disturbance, `C A s + C B u` (`None` before any step).
    fn predicted(&self) -> Option<SVector<f64, N>>;
    /// The filtered state the last committed step's law used, for an estimator that makes
    /// one (`None` otherwise and before any step).
    fn filtered(&self) -> Option<FullState<N, K>> {
        None
    }
}

macro_rules! estimators {
    ($($variant:ident => $name:literal, $module:ident :: $est:ident;)*) => {
        /// Which estimator (the `estimator` keyword).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum EstimatorKind {
            $(#[serde(rename = $name)] $variant,)*
        }

        impl EstimatorKind {
            pub const ALL: &'static [EstimatorKind] = &[$(EstimatorKind::$variant,)*];
            pub fn name(self) -> &'static str {
                match self { $(EstimatorKind::$variant => $name,)* }
            }
        }

        /// An estimator ready to step.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(rename_all = "lowercase")]
        pub enum AnyEstimator<const N: usize, const K: usize> {
            $($variant($module::$est<N, K>),)*
        }

        impl<const N: usize, const K: usize> AnyEstimator<N, K> {
            pub fn new(shared: &SharedConfig) -> Result<Self> {
                Ok(match shared.estimator {
                    $(EstimatorKind::$variant => AnyEstimator::$variant($module::$est::new(shared)?),)*
                })
            }
            pub fn kind(&self) -> EstimatorKind {
                match self { $(AnyEstimator::$variant(_) => EstimatorKind::$variant,)* }
            }
            #[inline(always)]
            pub fn update(&self, obs: &Observation<'_, N, K>) -> Estimate<N, K> {
                match self { $(AnyEstimator::$variant(e) => e.update(obs),)* }
            }
            #[inline(always)]
            pub fn commit(&mut self, estimate: &Estimate<N, K>, u: &SVector<f64, N>, predicted: &SVector<f64, N>, model: &PreparedModel<N, K>) {
                match self { $(AnyEstimator::$variant(e) => e.commit(estimate, u, predicted, model),)* }
            }
            pub fn reset(&mut self, shared: &SharedConfig) {
                match self { $(AnyEstimator::$variant(e) => e.reset(shared),)* }
            }
            /// The error dynamics' poles of the estimator `shared` chooses, once per output.
            pub fn poles(shared: &SharedConfig) -> Vec<Complex<f64>> {
                match shared.estimator {
                    $(EstimatorKind::$variant => <$module::$est<N, K> as Estimator<N, K>>::poles(shared),)*
                }
            }
            /// The estimate of `C D` the last committed step used.
            pub fn current(&self) -> SVector<f64, N> {
                match self { $(AnyEstimator::$variant(e) => e.current(),)* }
            }
            /// A copy whose estimate before the first step is `cd` (`d_init = "model"`).
            pub fn starting_from(&self, cd: SVector<f64, N>) -> Self {
                let mut copy = *self;
                match &mut copy { $(AnyEstimator::$variant(e) => e.start_from(cd),)* }
                copy
            }
            /// The last committed step's prediction `C A s + C B u`.
            pub fn predicted(&self) -> Option<SVector<f64, N>> {
                match self { $(AnyEstimator::$variant(e) => e.predicted(),)* }
            }
            /// The filtered state of the last committed step, if the estimator makes one.
            pub fn filtered(&self) -> Option<FullState<N, K>> {
                match self { $(AnyEstimator::$variant(e) => e.filtered(),)* }
            }
            pub fn check(&self, shared: &SharedConfig) -> Result<()> {
                if self.kind() != shared.estimator {
                    return Err(Error::parameter("memory.estimator", format!(
                        "is a {:?} estimator, the configuration names {:?}",
                        self.kind().name(), shared.estimator.name())));
                }
                match self { $(AnyEstimator::$variant(e) => e.check(shared),)* }
            }
        }
    };
}

estimators! {
    Delay => "delay", delay::Delay;
    Ndob => "ndob", ndob::Ndob;
    Eso => "eso", eso::Eso;
    Kalman => "kalman", kalman::Kalman;
    KalmanState => "kalman_state", kalman_state::KalmanState;
}
