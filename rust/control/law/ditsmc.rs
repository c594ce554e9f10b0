//! DITSMC: the equivalent control of eq. 16 plus a switching term, either the paper's constant
//! `beta sign(h)` (eq. 17) or the classical discrete reaching law (pitfall P5).

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::{mat_vec_lanes, sign, sign_lanes, LaneInput, Law, LawInput, LawParams, ALL_SHARED};
use crate::control::config::SharedConfig;
use crate::error::{check_non_negative, Result};
use crate::lanes::Lane;
use crate::plant::{LaneArm, Plant};

/// The switching term of DITSMC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Switching {
    /// `u = u_eq - (CB)^-1 beta sign(h)` (eqs. 16 + 17, the paper's reading).
    Constant,
    /// `h(t+1) = (1 - reach_rate Ts) h(t) - reach_gain Ts sign(h(t))` (pitfall P5).
    Reaching,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DitsmcParams {
    /// Switching gain `beta` of eq. 17 (Table 1).
    pub beta: f64,
    pub switching: Switching,
    /// `reach_rate` (1/s) of the reaching law; `reach_rate Ts < 1` is required for convergence.
    pub reach_rate: f64,
    /// `reach_gain` (rad/s) of the reaching law.
    pub reach_gain: f64,
}

impl Default for DitsmcParams {
    fn default() -> Self {
        Self {
            beta: 0.04,
            switching: Switching::Constant,
            reach_rate: 10.0,
            reach_gain: 1e-3,
        }
    }
}

impl LawParams for DitsmcParams {
    fn validate(&self, _n: usize) -> Result<()> {
        check_non_negative("beta", self.beta)?;
        check_non_negative("reach_rate", self.reach_rate)?;
        check_non_negative("reach_gain", self.reach_gain)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Ditsmc<const N: usize> {
    params: DitsmcParams,
    lambda1: f64,
    ts: f64,
}

impl<const N: usize> Law<N> for Ditsmc<N> {
    type Params = DitsmcParams;
    type Prepared = ();
    type State = ();
    const SHARED: &'static [&'static str] = ALL_SHARED;
    const USES_MODEL: bool = true;

    fn new(params: &DitsmcParams, shared: &SharedConfig) -> Result<Self> {
        params.validate(N)?;
        Ok(Self {
            params: params.clone(),
            lambda1: shared.lambda1,
            ts: shared.ts,
        })
    }

    fn prepare(&self, _cb: &SMatrix<f64, N, N>) -> Result<()> {
        Ok(())
    }

    #[inline(always)]
    fn torque<P: Plant<N, K>, const K: usize>(
        &self,
        input: LawInput<'_, N, K>,
        _prepared: &(),
        _state: &(),
        _plant: &P,
    ) -> (SVector<f64, N>, ()) {
        let (h, rhs) = (&input.h, &input.rhs);
        let p = &self.params;
        let tau = match p.switching {
            // Eqs. 16 + 17: u = u_eq - (CB)^-1 beta sign(h).
            Switching::Constant => input.cb_inv * (rhs - h.map(sign) * p.beta),
            // The output-space increment of the reaching law divided by lambda1.
            Switching::Reaching => {
                let ts = self.ts;
                let reach =
                    h.map(|x| -p.reach_rate * ts * x - p.reach_gain * ts * sign(x)) / self.lambda1;
                input.cb_inv * (rhs + reach)
            }
        };
        (tau, ())
    }

    const HAS_LANES: bool = true;

    /// [`torque`](Law::torque), the same operations in each lane.
    #[inline(always)]
    fn torque_lanes<L: Lane, A: LaneArm<N>>(
        &self,
        input: &LaneInput<'_, L, N>,
        _prepared: &(),
        _arm: &A,
    ) -> [L; N] {
        let p = &self.params;
        let (h, rhs) = (&input.h, &input.rhs);
        let v: [L; N] = match p.switching {
            Switching::Constant => {
                let beta = L::splat(p.beta);
                crate::lanes::each(|i| rhs[i] - sign_lanes(h[i]) * beta)
            }
            Switching::Reaching => {
                let ts = self.ts;
                let (rate, gain) = (L::splat(-p.reach_rate * ts), L::splat(p.reach_gain * ts));
                let lambda1 = L::splat(self.lambda1);
                crate::lanes::each(|i| rhs[i] + (rate * h[i] - gain * sign_lanes(h[i])) / lambda1)
            }
        };
        mat_vec_lanes(input.cb_inv, &v)
    }
}
