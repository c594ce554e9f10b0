//! The control laws behind one trait, and their registry.
//!
//! A law is one file: its keywords (`Params`, with their defaults and checks), which shared
//! keywords it reads, what it derives from each linear model (`Prepared`), any memory of its
//! own (`State`), and the torque. The `laws!` list at the bottom registers it: one line, from
//! which the law's name, its keyword list (`ditsmpc.METHODS` in Python) and the dispatch are
//! generated. The controller (control/controller.rs) composes output, surface, estimator, law,
//! torque limit and commit; a law sees only `LawInput`.

mod aditsmc;
pub mod constrained;
mod ctc;
mod ditsmc;
mod ditsmpc;
pub mod nominal;
pub mod predictive;

use nalgebra::{SMatrix, SVector};
use serde::{de::DeserializeOwned, Deserialize, Serialize};
use serde_json::{Map, Value};

use super::config::{ControllerConfig, SharedConfig};
use crate::error::{Error, Result};
use crate::lanes::Lane;
use crate::linear::PreparedModel;
use crate::plant::{FullState, LaneArm, Plant, State};

pub use aditsmc::AditsmcParams;
pub use constrained::{QpReport, QpSolver};
pub use ctc::{CtcParams, PerJoint, CTC_BANDWIDTH};
pub use ditsmc::{DitsmcParams, Switching};
pub use ditsmpc::DitsmpcParams;
pub use ditsmpc::MAX_HORIZON;
pub use nominal::Nominal;

/// `sign(x)` with `sign(0) = 0` (Rust's `signum` gives `1` at `+0`).
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// [`sign`] of every lane (`0` for `+-0` and NaN, as there).
#[inline(always)]
pub fn sign_lanes<L: Lane>(x: L) -> L {
    let (zero, one) = (L::splat(0.0), L::splat(1.0));
    L::select(x.gt(zero), one, L::select(x.lt(zero), -one, zero))
}

/// `m x` of every lane, entry `i` summed as nalgebra sums it (`m_i0 x_0 + m_i1 x_1 + ...`, left
/// to right), so that each lane is the scalar product's bits.
#[inline(always)]
pub fn mat_vec_lanes<L: Lane, const N: usize>(m: &SMatrix<f64, N, N>, x: &[L; N]) -> [L; N] {
    // A loop, not `array::from_fn`: the compiler left that closure out of the vector entry
    // (callgrind: an out-of-line `try_from_fn` of AVX2 code once per lane step; module `lanes`).
    let mut out = [L::splat(0.0); N];
    for (i, o) in out.iter_mut().enumerate() {
        let mut acc = L::splat(m[(i, 0)]) * x[0];
        for (j, xj) in x.iter().enumerate().skip(1) {
            acc = acc + L::splat(m[(i, j)]) * *xj;
        }
        *o = acc;
    }
    out
}

/// What a law's lane torque sees ([`Law::torque_lanes`]): [`LawInput`]'s vectors for
/// several seeds at once, one lane per seed, and what they share: the `(CB)^-1` and the
/// reference samples.
#[derive(Clone, Copy)]
pub struct LaneInput<'a, L: Lane, const N: usize> {
    pub h: [L; N],
    pub rhs: [L; N],
    pub innovation: [L; N],
    pub cb_inv: &'a SMatrix<f64, N, N>,
    /// The link state `(q, q')` of every lane (`Plant::link` of the measured state).
    pub q: [L; N],
    pub dq: [L; N],
    pub r: &'a State<N>,
    pub r_next: &'a State<N>,
}

/// Every shared keyword (the fields of `SharedConfig`), for laws that read them all.
pub const ALL_SHARED: &[&str] = &[
    "model",
    "q0",
    "relinearize_every",
    "measured_torque",
    "lambda1",
    "lambda2",
    "alpha",
    "Ts",
    "kappa",
    "integral_scale",
    "tau_max",
    "dtau_max",
    "d_init",
    "f_init",
    "max_condition",
    "estimator",
    "observer_bandwidth",
    "kalman_q",
    "kalman_r",
    "kalman_p0",
    "kalman_state_q",
    "kalman_state_qd",
    "kalman_state_r",
    "output_matrix",
];

/// What a law sees at one step. For laws on the sliding surface: `rhs` is eq. 16's
/// right-hand side `h/lambda1 - (lambda2/lambda1) F(t) + y_r(t+1) - C A s(t) - C D(t-1)`, so
/// that `u_eq = (CB)^-1 rhs` keeps `h(t+1) = h(t)` on the model; `innovation` is `G(t-1)`.
/// Passed by value (small vectors and references), so that the optimizer keeps it in
/// registers through the registry's dispatch.
#[derive(Clone, Copy)]
pub struct LawInput<'a, const N: usize, const K: usize> {
    /// The measured (or filtered) state `s(t)`.
    pub s: &'a FullState<N, K>,
    pub r: &'a State<N>,
    pub r_next: &'a State<N>,
    /// The sliding variable `h(t)` (eq. 10).
    pub h: SVector<f64, N>,
    pub rhs: SVector<f64, N>,
    pub innovation: SVector<f64, N>,
    /// `(CB)^-1` of the model in use (zero for laws without a linear model).
    pub cb_inv: &'a SMatrix<f64, N, N>,
}

/// A law's own keywords, with their defaults (`Default`: Table 1 or the law's documented
/// values) and checks.
pub trait LawParams:
    Default + Clone + std::fmt::Debug + PartialEq + Serialize + DeserializeOwned
{
    /// Checks every range; `n` is the joint count, for per-joint lists.
    fn validate(&self, n: usize) -> Result<()>;
}

/// A control law for `N` joints. A law on the sliding surface (`USES_MODEL`) must make its raw
/// torque depend on `rhs` (through `cb_inv`): the controller relies on it to refuse a step whose
/// output error or sliding variable is not finite (controller.rs, `check_output`).
pub trait Law<const N: usize>: Clone + std::fmt::Debug + PartialEq + Send + Sync + Sized {
    type Params: LawParams;
    /// What it derives from each linear model (e.g. predictive gains), computed once per model.
    type Prepared: Copy + std::fmt::Debug + PartialEq + Default + Send + Sync;
    /// Memory of its own between steps (`()` for most).
    type State: Copy
        + std::fmt::Debug
        + PartialEq
        + Default
        + Send
        + Sync
        + Serialize
        + DeserializeOwned;
    /// The shared keywords it reads (`ALL_SHARED` for the laws on the sliding surface).
    const SHARED: &'static [&'static str];
    /// Whether it steps with a linear model (surface, estimate, `CB`). A law without one sees
    /// zero `rhs`, `innovation` and `cb_inv`, and the controller prepares no model for it.
    const USES_MODEL: bool;

    fn new(params: &Self::Params, shared: &SharedConfig) -> Result<Self>;
    fn prepare(&self, cb: &SMatrix<f64, N, N>) -> Result<Self::Prepared>;
    /// The raw torque (before the limit) and the law's next memory.
    fn torque<P: Plant<N, K>, const K: usize>(
        &self,
        input: LawInput<'_, N, K>,
        prepared: &Self::Prepared,
        state: &Self::State,
        plant: &P,
    ) -> (SVector<f64, N>, Self::State);
    /// Matrices worth reporting in `diagnostics()` (name, value).
    fn diagnostics(&self, _prepared: &Self::Prepared) -> Vec<(&'static str, SMatrix<f64, N, N>)> {
        Vec::new()
    }
    /// Whether the law has a lane form ([`torque_lanes`](Self::torque_lanes)): a torque whose
    /// every operation acts lane by lane (issue 18), for a law without a memory of its own
    /// (`State` of size zero: `AnyLaw::has_lanes` checks it). A law without one keeps a batch
    /// of seeds on the scalar path.
    const HAS_LANES: bool = false;
    /// The raw torque of every lane, each lane the bits of [`torque`](Self::torque) on its
    /// seed. Called only when `HAS_LANES`; the default (NaN, which fails every lane) is never
    /// a result.
    #[inline(always)]
    fn torque_lanes<L: Lane, A: LaneArm<N>>(
        &self,
        _input: &LaneInput<'_, L, N>,
        _prepared: &Self::Prepared,
        _arm: &A,
    ) -> [L; N] {
        [L::splat(f64::NAN); N]
    }
}

/// The keys of a law's keyword object, in declaration order.
fn param_names<T: Serialize + Default>() -> Vec<String> {
    match serde_json::to_value(T::default()) {
        Ok(Value::Object(m)) => m.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

macro_rules! laws {
    ($($variant:ident => $name:literal, $module:ident :: $law:ident, $params:ident;)*) => {
        /// Which law. The registry's order: the paper's three first.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum Method {
            $(#[serde(rename = $name)] $variant,)*
        }

        impl Method {
            /// Every registered law, in the registry's order.
            pub const ALL: &'static [Method] = &[$(Method::$variant,)*];

            pub fn name(self) -> &'static str {
                match self { $(Method::$variant => $name,)* }
            }

            pub fn from_name(name: &str) -> Result<Self> {
                let lower = name.to_lowercase();
                $(if lower == $name { return Ok(Method::$variant); })*
                let names: Vec<&str> = Self::ALL.iter().map(|m| m.name()).collect();
                Err(Error::parameter("method", format!("expected one of {names:?}, got {name:?}")))
            }

            /// The shared keywords the law reads.
            pub fn shared_keywords(self) -> &'static [&'static str] {
                match self { $(Method::$variant => <$module::$law<1> as Law<1>>::SHARED,)* }
            }

            /// Every keyword the law accepts: the shared ones it reads, then its own.
            pub fn keywords(self) -> Vec<String> {
                let own = LawConfig::keyword_names(self);
                self.shared_keywords().iter().map(|s| s.to_string()).chain(own).collect()
            }

            pub fn uses_model(self) -> bool {
                match self { $(Method::$variant => <$module::$law<1> as Law<1>>::USES_MODEL,)* }
            }
        }

        /// A law's own keywords.
        #[derive(Debug, Clone, PartialEq)]
        pub enum LawConfig {
            $($variant($module::$params),)*
        }

        impl LawConfig {
            pub fn default_for(method: Method) -> Self {
                match method { $(Method::$variant => LawConfig::$variant(Default::default()),)* }
            }

            pub fn method(&self) -> Method {
                match self { $(LawConfig::$variant(_) => Method::$variant,)* }
            }

            pub fn validate(&self, n: usize) -> Result<()> {
                match self { $(LawConfig::$variant(p) => p.validate(n),)* }
            }

            /// The names of the law's own keywords.
            pub fn keyword_names(method: Method) -> Vec<String> {
                match method { $(Method::$variant => param_names::<$module::$params>(),)* }
            }

            pub fn to_map(&self) -> Map<String, Value> {
                let v = match self { $(LawConfig::$variant(p) => serde_json::to_value(p),)* };
                match v { Ok(Value::Object(m)) => m, _ => Map::new() }
            }

            pub fn from_map(method: Method, map: Map<String, Value>) -> Result<Self> {
                let err = |e: serde_json::Error| Error::parameter("config", e.to_string());
                Ok(match method {
                    $(Method::$variant => LawConfig::$variant(
                        serde_json::from_value(Value::Object(map)).map_err(err)?),)*
                })
            }
        }

        /// A law ready to step, for `N` joints.
        #[derive(Debug, Clone, PartialEq)]
        pub enum AnyLaw<const N: usize> {
            $($variant($module::$law<N>),)*
        }

        /// A law's part of one prepared model.
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum LawData<const N: usize> {
            $($variant(<$module::$law<N> as Law<N>>::Prepared),)*
        }

        /// A law's memory.
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(rename_all = "lowercase")]
        pub enum LawState<const N: usize> {
            $($variant(<$module::$law<N> as Law<N>>::State),)*
        }

        impl<const N: usize> AnyLaw<N> {
            pub fn new(config: &ControllerConfig) -> Result<Self> {
                Ok(match &config.law {
                    $(LawConfig::$variant(p) => AnyLaw::$variant($module::$law::new(p, &config.shared)?),)*
                })
            }

            pub fn method(&self) -> Method {
                match self { $(AnyLaw::$variant(_) => Method::$variant,)* }
            }

            pub fn uses_model(&self) -> bool {
                match self { $(AnyLaw::$variant(_) => <$module::$law<N> as Law<N>>::USES_MODEL,)* }
            }

            pub fn initial_state(&self) -> LawState<N> {
                match self { $(AnyLaw::$variant(_) => LawState::$variant(Default::default()),)* }
            }

            pub fn prepare(&self, cb: &SMatrix<f64, N, N>) -> Result<LawData<N>> {
                Ok(match self { $(AnyLaw::$variant(l) => LawData::$variant(l.prepare(cb)?),)* })
            }

            /// The raw torque and the law's next memory; `model` is `None` for a law without
            /// one. A model or memory prepared for another law is an error, never a panic.
            #[inline(always)]
            pub fn torque<P: Plant<N, K>, const K: usize>(
                &self,
                input: LawInput<'_, N, K>,
                model: Option<&PreparedModel<N, K>>,
                state: &LawState<N>,
                plant: &P,
            ) -> Result<(SVector<f64, N>, LawState<N>)> {
                match self {
                    $(AnyLaw::$variant(l) => {
                        #[allow(irrefutable_let_patterns)]
                        let LawState::$variant(st) = state else { return Err(mismatch()) };
                        let unused;
                        let data = match model.map(|m| &m.law) {
                            Some(LawData::$variant(d)) => d,
                            Some(_) => return Err(mismatch()),
                            None if !<$module::$law<N> as Law<N>>::USES_MODEL => {
                                unused = Default::default();
                                &unused
                            }
                            None => return Err(needs_model()),
                        };
                        let (tau, next) = l.torque(input, data, st, plant);
                        Ok((tau, LawState::$variant(next)))
                    })*
                }
            }

            /// [`Law::HAS_LANES`] of this law, for a law without a memory of its own (the lane
            /// step keeps none).
            pub fn has_lanes(&self) -> bool {
                match self { $(AnyLaw::$variant(_) => <$module::$law<N> as Law<N>>::HAS_LANES
                    && std::mem::size_of::<<$module::$law<N> as Law<N>>::State>() == 0,)* }
            }

            /// The raw torque of every lane ([`Law::torque_lanes`]) with the controller's plant
            /// `arm`; `None` for a law without a lane form, a model prepared for another law or
            /// no model for a law that uses one (`torque`'s refusals).
            #[inline(always)]
            pub fn torque_lanes<L: Lane, A: LaneArm<N>>(
                &self,
                input: &LaneInput<'_, L, N>,
                data: Option<&LawData<N>>,
                arm: &A,
            ) -> Option<[L; N]> {
                match self {
                    $(AnyLaw::$variant(l) if <$module::$law<N> as Law<N>>::HAS_LANES => {
                        let unused;
                        let d = match data {
                            #[allow(irrefutable_let_patterns)]
                            Some(LawData::$variant(d)) => d,
                            None if !<$module::$law<N> as Law<N>>::USES_MODEL => {
                                unused = Default::default();
                                &unused
                            }
                            #[allow(unreachable_patterns)]
                            _ => return None,
                        };
                        Some(l.torque_lanes(input, d, arm))
                    })*
                    _ => None,
                }
            }

            pub fn diagnostics(&self, data: &LawData<N>) -> Vec<(&'static str, SMatrix<f64, N, N>)> {
                match (self, data) {
                    $((AnyLaw::$variant(l), LawData::$variant(d)) => l.diagnostics(d),)*
                    #[allow(unreachable_patterns)]
                    _ => Vec::new(),
                }
            }
        }
    };
}

#[cold]
fn needs_model() -> Error {
    Error::model("model", "this law needs a linear model")
}

#[cold]
fn mismatch() -> Error {
    Error::model("model", "the model or memory was prepared for another law")
}

laws! {
    Ditsmc => "ditsmc", ditsmc::Ditsmc, DitsmcParams;
    Aditsmc => "aditsmc", aditsmc::Aditsmc, AditsmcParams;
    Ditsmpc => "ditsmpc", ditsmpc::Ditsmpc, DitsmpcParams;
    Ctc => "ctc", ctc::Ctc, CtcParams;
}
