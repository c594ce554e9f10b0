//! ADITSMC: the equivalent control of eq. 16 with a switching gain that adapts to `|h|`
//! (eqs. 18-19: `J_i = beta_i sign(h_i)`, `beta_i = Ts varsigma |h_i|`).

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::{mat_vec_lanes, sign, sign_lanes, LaneInput, Law, LawInput, LawParams, ALL_SHARED};
use crate::control::config::SharedConfig;
use crate::error::{check_non_negative, Result};
use crate::lanes::Lane;
use crate::plant::{LaneArm, Plant};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AditsmcParams {
    /// Adaptation rate `varsigma` of eq. 19 (Table 1).
    pub varsigma: f64,
}

impl Default for AditsmcParams {
    fn default() -> Self {
        Self { varsigma: 98.0 }
    }
}

impl LawParams for AditsmcParams {
    fn validate(&self, _n: usize) -> Result<()> {
        check_non_negative("varsigma", self.varsigma)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Aditsmc<const N: usize> {
    varsigma: f64,
    ts: f64,
}

impl<const N: usize> Law<N> for Aditsmc<N> {
    type Params = AditsmcParams;
    type Prepared = ();
    type State = ();
    const SHARED: &'static [&'static str] = ALL_SHARED;
    const USES_MODEL: bool = true;

    fn new(params: &AditsmcParams, shared: &SharedConfig) -> Result<Self> {
        params.validate(N)?;
        Ok(Self {
            varsigma: params.varsigma,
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
        let j = input.h.map(|x| self.ts * self.varsigma * x.abs() * sign(x));
        (input.cb_inv * (input.rhs - j), ())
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
        let gain = L::splat(self.ts * self.varsigma);
        let (h, rhs) = (&input.h, &input.rhs);
        let v: [L; N] = crate::lanes::each(|i| rhs[i] - gain * h[i].abs() * sign_lanes(h[i]));
        mat_vec_lanes(input.cb_inv, &v)
    }
}
