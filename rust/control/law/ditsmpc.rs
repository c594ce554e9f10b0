//! DITSMPC (eqs. 54-76): the equivalent control plus the predictive term
//! `u_mp = -K_h h(t) - K_g G(t-1)`, whose gains (predictive.rs) are derived from each model's
//! `CB` once and kept with the model.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::constrained::{ConstrainedDitsmpc, QpSolver, MAX_QP_VARIABLES};
use super::nominal::Nominal;
use super::predictive::{PredictiveGains, PredictiveHorizon};
use super::{mat_vec_lanes, LaneInput, Law, LawInput, LawParams, ALL_SHARED};
use crate::control::config::SharedConfig;
use crate::error::{check_non_negative, Error, Result};
use crate::lanes::Lane;
use crate::plant::{LaneArm, Plant};

/// Largest prediction horizon `N` accepted. The horizon's eigendecomposition costs `O(N^3)`:
/// 0.6 s at `N = 1000`, about 10 minutes at `N = 10000`, so larger values are refused instead of
/// hanging the caller.
pub const MAX_HORIZON: usize = 1000;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DitsmpcParams {
    /// Control weight `Y` of eq. 67 (Table 1).
    #[serde(rename = "Y")]
    pub y_weight: f64,
    /// Prediction horizon `N` of eq. 66 (Table 1).
    #[serde(rename = "N")]
    pub horizon: usize,
    /// Control horizon `Nc` (move blocking: `u_mp(t+k) = u_mp(t+Nc-1)` for `k >= Nc`);
    /// `None`: `N` (the paper's eq. 66).
    #[serde(rename = "Nc")]
    pub control_horizon: Option<usize>,
    /// Torque and rate limits inside the predictive QP (docs/CONSTRAINTS.md) instead of
    /// clipping after the closed form.
    pub constrained: bool,
    /// The QP solver of `constrained = true`.
    pub solver: QpSolver,
    /// The nominal `u_eq` sequence of the QP's rows (nominal.rs); `frozen` keeps the results
    /// of the configurations saved before it existed.
    #[serde(default)]
    pub nominal: Nominal,
}

impl Default for DitsmpcParams {
    fn default() -> Self {
        Self {
            y_weight: 4500.0,
            horizon: 10,
            control_horizon: None,
            constrained: false,
            solver: QpSolver::ActiveSet,
            nominal: Nominal::Frozen,
        }
    }
}

impl LawParams for DitsmpcParams {
    fn validate(&self, n: usize) -> Result<()> {
        check_non_negative("Y", self.y_weight)?;
        if self.horizon < 1 || self.horizon > MAX_HORIZON {
            return Err(Error::parameter(
                "N",
                format!("must lie in [1, {MAX_HORIZON}], got {}", self.horizon),
            ));
        }
        if let Some(nc) = self.control_horizon {
            if nc < 1 || nc > self.horizon {
                return Err(Error::parameter(
                    "Nc",
                    format!("must lie in [1, N = {}], got {nc}", self.horizon),
                ));
            }
        }
        if self.constrained && n * self.control() > MAX_QP_VARIABLES {
            return Err(Error::parameter(
                if self.control_horizon.is_some() { "Nc" } else { "N" },
                format!(
                    "the constrained QP has n_joints * Nc = {} variables, at most {MAX_QP_VARIABLES} are accepted (set Nc smaller)",
                    n * self.control()
                ),
            ));
        }
        if !self.constrained && self.solver != QpSolver::ActiveSet {
            return Err(Error::parameter(
                "solver",
                "applies only with constrained=True",
            ));
        }
        if !self.constrained && self.nominal != Nominal::Frozen {
            return Err(Error::parameter(
                "nominal",
                "applies only with constrained=True",
            ));
        }
        Ok(())
    }
}

impl DitsmpcParams {
    /// `Nc` in force.
    pub fn control(&self) -> usize {
        self.control_horizon.unwrap_or(self.horizon)
    }

    /// The QP stage of `constrained = true` with the shared limits (infinite when absent).
    pub fn constrained_stage<const N: usize>(
        &self,
        shared: &SharedConfig,
    ) -> Option<ConstrainedDitsmpc<N>> {
        let limit = |v: &Option<Vec<f64>>| {
            v.as_ref().map_or(SVector::repeat(f64::INFINITY), |v| {
                SVector::from_column_slice(v)
            })
        };
        self.constrained.then(|| {
            ConstrainedDitsmpc::new(
                self.horizon,
                self.control(),
                shared.lambda1,
                self.y_weight,
                self.solver,
                limit(&shared.tau_max),
                limit(&shared.dtau_max),
            )
            .with_nominal(self.nominal)
        })
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Ditsmpc<const N: usize> {
    horizon: PredictiveHorizon,
    lambda1: f64,
}

impl<const N: usize> Law<N> for Ditsmpc<N> {
    type Params = DitsmpcParams;
    type Prepared = PredictiveGains<N>;
    type State = ();
    const SHARED: &'static [&'static str] = ALL_SHARED;
    const USES_MODEL: bool = true;

    fn new(params: &DitsmpcParams, shared: &SharedConfig) -> Result<Self> {
        params.validate(N)?;
        Ok(Self {
            horizon: PredictiveHorizon::blocked(
                params.horizon,
                params.control(),
                shared.lambda1,
                params.y_weight,
            ),
            lambda1: shared.lambda1,
        })
    }

    fn prepare(&self, cb: &SMatrix<f64, N, N>) -> Result<Self::Prepared> {
        let g = self.horizon.gains(cb, self.lambda1)?;
        if !g.k_h.iter().chain(g.k_g.iter()).all(|v| v.is_finite()) {
            return Err(Error::model(
                "CB",
                "the predictive gains K_h, K_g are not finite for this C B",
            ));
        }
        Ok(g)
    }

    /// Eqs. 74-76: `U = u_eq + u_mp`.
    #[inline(always)]
    fn torque<P: Plant<N, K>, const K: usize>(
        &self,
        input: LawInput<'_, N, K>,
        gains: &PredictiveGains<N>,
        _state: &(),
        _plant: &P,
    ) -> (SVector<f64, N>, ()) {
        (
            input.cb_inv * input.rhs - gains.k_h * input.h - gains.k_g * input.innovation,
            (),
        )
    }

    const HAS_LANES: bool = true;

    /// [`torque`](Law::torque), the same operations in each lane.
    #[inline(always)]
    fn torque_lanes<L: Lane, A: LaneArm<N>>(
        &self,
        input: &LaneInput<'_, L, N>,
        gains: &PredictiveGains<N>,
        _arm: &A,
    ) -> [L; N] {
        let equivalent = mat_vec_lanes(input.cb_inv, &input.rhs);
        let surface = mat_vec_lanes(&gains.k_h, &input.h);
        let innovation = mat_vec_lanes(&gains.k_g, &input.innovation);
        crate::lanes::each(|i| equivalent[i] - surface[i] - innovation[i])
    }

    fn diagnostics(&self, gains: &PredictiveGains<N>) -> Vec<(&'static str, SMatrix<f64, N, N>)> {
        vec![("K_h", gains.k_h), ("K_g", gains.k_g)]
    }
}
