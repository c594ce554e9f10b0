//! Computed-torque control (not in the paper): the baseline that manipulator-control papers
//! compare against. Inverse dynamics through the controller's model of the plant with a PD
//! correction on the error,
//! `tau = M(q) (q''_r + kd (q'_r - q') + kp (q_r - q)) + C(q, q') q' + G(q)`,
//! with the reference acceleration from the two samples a step receives,
//! `q''_r(t) = (q'_r(t + Ts) - q'_r(t)) / Ts`. It uses no linear model and no disturbance
//! estimate: on an exact model the error obeys `e'' + kd e' + kp e = 0`.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::{LaneInput, Law, LawInput, LawParams};
use crate::control::config::SharedConfig;
use crate::error::{check_positive, Result};
use crate::lanes::{Lane, PlantTrig};
use crate::plant::{LaneArm, Plant};

/// A gain per joint, or one for every joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerJoint {
    All(f64),
    Each(Vec<f64>),
}

impl PerJoint {
    fn check(&self, name: &str, n: usize) -> Result<()> {
        match self {
            PerJoint::All(v) => check_positive(name, *v),
            PerJoint::Each(v) => {
                crate::error::check_len(name, v, n)?;
                v.iter().try_for_each(|x| check_positive(name, *x))
            }
        }
    }

    fn vector<const N: usize>(&self) -> SVector<f64, N> {
        match self {
            PerJoint::All(v) => SVector::repeat(*v),
            PerJoint::Each(v) => SVector::from_fn(|i, _| v.get(i).copied().unwrap_or(f64::NAN)),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CtcParams {
    /// Proportional gain (1/s^2) per joint; default `omega^2` with `omega = 10 rad/s`.
    pub kp: PerJoint,
    /// Derivative gain (1/s) per joint; default `2 omega` (critically damped error).
    pub kd: PerJoint,
}

/// The default error bandwidth `omega` (rad/s): `omega Ts = 0.1` at the paper's `Ts = 0.01` s,
/// slow enough for the sampled loop, fast enough to track the paper's references.
pub const CTC_BANDWIDTH: f64 = 10.0;

impl Default for CtcParams {
    fn default() -> Self {
        Self {
            kp: PerJoint::All(CTC_BANDWIDTH * CTC_BANDWIDTH),
            kd: PerJoint::All(2.0 * CTC_BANDWIDTH),
        }
    }
}

impl LawParams for CtcParams {
    fn validate(&self, n: usize) -> Result<()> {
        self.kp.check("kp", n)?;
        self.kd.check("kd", n)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Ctc<const N: usize> {
    kp: SVector<f64, N>,
    kd: SVector<f64, N>,
    ts: f64,
}

impl<const N: usize> Law<N> for Ctc<N> {
    type Params = CtcParams;
    type Prepared = ();
    type State = ();
    const SHARED: &'static [&'static str] = &["Ts", "tau_max", "dtau_max"];
    const USES_MODEL: bool = false;

    fn new(params: &CtcParams, shared: &SharedConfig) -> Result<Self> {
        params.validate(N)?;
        check_positive("Ts", shared.ts)?;
        Ok(Self {
            kp: params.kp.vector(),
            kd: params.kd.vector(),
            ts: shared.ts,
        })
    }

    fn prepare(&self, _cb: &SMatrix<f64, N, N>) -> Result<()> {
        Ok(())
    }

    #[inline]
    fn torque<P: Plant<N, K>, const K: usize>(
        &self,
        input: LawInput<'_, N, K>,
        _prepared: &(),
        _state: &(),
        plant: &P,
    ) -> (SVector<f64, N>, ()) {
        let (s, r) = (plant.link(input.s), input.r);
        let ddq_r = (input.r_next.dq - r.dq) / self.ts;
        let ddq =
            ddq_r + self.kd.component_mul(&(r.dq - s.dq)) + self.kp.component_mul(&(r.q - s.q));
        (plant.inverse_dynamics(&s.q, &s.dq, &ddq), ())
    }

    const HAS_LANES: bool = true;

    /// `torque` of every lane: the reference acceleration is the same for every lane, the PD
    /// correction and the inverse dynamics (`LaneArm::inverse_dynamics_lanes`, the plant's
    /// sines and cosines) lane by lane, in `torque`'s order.
    #[inline(always)]
    fn torque_lanes<L: Lane, A: LaneArm<N>>(
        &self,
        input: &LaneInput<'_, L, N>,
        _prepared: &(),
        arm: &A,
    ) -> [L; N] {
        let r = input.r;
        let ddq_r = (input.r_next.dq - r.dq) / self.ts;
        let mut ddq = [L::splat(0.0); N];
        for (i, v) in ddq.iter_mut().enumerate() {
            let damping = L::splat(self.kd[i]) * (L::splat(r.dq[i]) - input.dq[i]);
            let stiffness = L::splat(self.kp[i]) * (L::splat(r.q[i]) - input.q[i]);
            *v = (L::splat(ddq_r[i]) + damping) + stiffness;
        }
        arm.inverse_dynamics_lanes::<L, PlantTrig>(input.q, input.dq, ddq)
    }
}
