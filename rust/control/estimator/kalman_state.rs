//! A Kalman filter on the discrete model augmented with a random-walk disturbance state
//! (`estimator = "kalman_state"`, docs/OBSERVERS.md): the state `x = [s; D]`, `s` the plant's
//! full state (`NK` entries), `D` a torque-like disturbance entering like the input,
//!
//! ```text
//!     s(t+1) = A s(t) + B u(t) + B D(t) + w_s,    w_s ~ N(0, kalman_state_q I)
//!     D(t+1) = D(t) + w_d,                         w_d ~ N(0, kalman_state_qd I)
//!     z(t)   = s(t) + v,                           v   ~ N(0, kalman_state_r I)
//! ```
//!
//! (`z` the measured state, `A`, `B` the step's discrete model). `D` is the *lumped*
//! disturbance as a torque: on a rigid arm the affine remainder of the linearization (gravity
//! at the operating point) and the external torque both enter the velocity rows through the
//! input matrix, so `B D` carries them and the law's `C D` is `C B D_hat`: the gravity
//! compensation is kept, as with the delay estimate. The law uses the filtered state.
//!
//! Per step: the prediction `x(t|t-1) = F x(t-1|t-1) + [B; 0] u(t-1)`, `F = [[A, B], [0, I]]`,
//! made at the previous commit with the model of that step; the update `x(t|t) = x(t|t-1) +
//! K (z(t) - s(t|t-1))`. `model = "fixed"` without `kalman_p0`: `K` is the steady-state gain of
//! the fixed model, from the prior covariance that solves the filter's discrete algebraic
//! Riccati equation, found once (when the model is first seen, at the first step) by iterating
//! the Riccati recursion to its fixed point. Otherwise (`reference`, `measured`, or a
//! `kalman_p0`): the time-varying filter, its covariance propagated with each step's model,
//! starting from the steady state of the first step's model (or from
//! `blockdiag(kalman_state_r I, kalman_p0 I)` when `kalman_p0` is given).
//!
//! Matrices are kept in `N x N` blocks (stable Rust cannot name `NK + N`): `Sq` is `NK x NK`,
//! `Col` is `NK x N` (block rows), `Row` is `N x NK` (block columns).

#![allow(clippy::needless_range_loop)] // the block formulas index blocks by (row, column)

use nalgebra::{Complex, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::{initial, Estimate, Estimator, Observation};
use crate::control::config::{ModelMode, SharedConfig};
use crate::error::{Error, Result};
use crate::linear::{DiscreteModel, PreparedModel};
use crate::plant::{block, FullState};

type M<const N: usize> = SMatrix<f64, N, N>;
type Sq<const N: usize, const K: usize> = [[M<N>; K]; K];
type Col<const N: usize, const K: usize> = [M<N>; K];
type Row<const N: usize, const K: usize> = [M<N>; K];

/// Most Riccati iterations for the steady-state gain (beyond, the last iterate is used: the
/// gain of the time-varying filter after that many steps).
pub const MAX_RICCATI_ITERATIONS: usize = 100_000;

/// The prior covariance `P(t|t-1)` in blocks and the gain made from it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Filter<const N: usize, const K: usize> {
    #[serde(with = "sq")]
    pub pss: Sq<N, K>,
    #[serde(with = "line")]
    pub psd: Col<N, K>,
    pub pdd: M<N>,
    /// Gain on the state, `NK x NK`.
    #[serde(with = "sq")]
    pub ks: Sq<N, K>,
    /// Gain on the disturbance, `N x NK`.
    #[serde(with = "line")]
    pub kd: Row<N, K>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KalmanState<const N: usize, const K: usize> {
    qs: f64,
    qd: f64,
    r: f64,
    p0: Option<f64>,
    steady: bool,
    initial: SVector<f64, N>,
    current: SVector<f64, N>,
    predicted: Option<SVector<f64, N>>,
    /// `s(t|t-1)`, `D(t|t-1)` for the coming update (`None` before the first step).
    prior: Option<(FullState<N, K>, SVector<f64, N>)>,
    /// The prior covariance and gain for the coming update (`None` before the first step).
    filter: Option<Filter<N, K>>,
    /// `s(t|t)`, the filtered state the last committed step's law used.
    filtered: Option<FullState<N, K>>,
}

fn zeros_sq<const N: usize, const K: usize>() -> Sq<N, K> {
    [[M::<N>::zeros(); K]; K]
}

fn sq_vec<const N: usize, const K: usize>(m: &Sq<N, K>, x: &FullState<N, K>) -> FullState<N, K> {
    let mut out = FullState::<N, K>::zeros();
    for i in 0..K {
        let mut acc = m[i][0] * block(x, 0);
        for j in 1..K {
            acc += m[i][j] * block(x, j);
        }
        out.set_column(i, &acc);
    }
    out
}

fn row_vec<const N: usize, const K: usize>(m: &Row<N, K>, x: &FullState<N, K>) -> SVector<f64, N> {
    let mut acc = m[0] * block(x, 0);
    for j in 1..K {
        acc += m[j] * block(x, j);
    }
    acc
}

/// `(P + P') / 2` of a block matrix.
fn symmetric<const N: usize, const K: usize>(p: &Sq<N, K>) -> Sq<N, K> {
    std::array::from_fn(|i| std::array::from_fn(|j| (p[i][j] + p[j][i].transpose()) * 0.5))
}

fn get<const N: usize, const K: usize>(m: &Sq<N, K>, i: usize, j: usize) -> f64 {
    m[i / N][j / N][(i % N, j % N)]
}

fn set<const N: usize, const K: usize>(m: &mut Sq<N, K>, i: usize, j: usize, v: f64) {
    m[i / N][j / N][(i % N, j % N)] = v;
}

/// In-place Gauss-Jordan inverse of a symmetric positive definite `NK x NK` matrix (no
/// pivoting: the pivots of such a matrix are positive); `false` if a pivot is not.
fn invert_spd<const N: usize, const K: usize>(m: &mut Sq<N, K>) -> bool {
    let n = N * K;
    for p in 0..n {
        let pivot = get(m, p, p);
        if !(pivot.is_finite() && pivot > 0.0) {
            return false;
        }
        let inv = 1.0 / pivot;
        set(m, p, p, 1.0);
        for j in 0..n {
            set(m, p, j, get(m, p, j) * inv);
        }
        for i in 0..n {
            if i != p {
                let f = get(m, i, p);
                set(m, i, p, 0.0);
                for j in 0..n {
                    set(m, i, j, get(m, i, j) - f * get(m, p, j));
                }
            }
        }
    }
    true
}

impl<const N: usize, const K: usize> Filter<N, K> {
    /// The gain of the prior `(pss, psd, pdd)`: `S = Pss + r I`, `Ks = Pss S^-1`,
    /// `Kd = Psd' S^-1`. `None` if `S` is not positive definite.
    fn with_gain(pss: Sq<N, K>, psd: Col<N, K>, pdd: M<N>, r: f64) -> Option<Self> {
        let mut s = pss;
        for (i, row) in s.iter_mut().enumerate() {
            row[i] += M::<N>::identity() * r;
        }
        if !invert_spd(&mut s) {
            return None;
        }
        let ks = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let mut acc = pss[i][0] * s[0][j];
                for k in 1..K {
                    acc += pss[i][k] * s[k][j];
                }
                acc
            })
        });
        let kd = std::array::from_fn(|j| {
            let mut acc = psd[0].transpose() * s[0][j];
            for k in 1..K {
                acc += psd[k].transpose() * s[k][j];
            }
            acc
        });
        Some(Self {
            pss,
            psd,
            pdd,
            ks,
            kd,
        })
    }

    /// The posterior covariance `(I - K H) P(t|t-1)`, its diagonal blocks made symmetric
    /// (`(P + P') / 2`; the state-disturbance block is kept as `P_sd`, `P_ds = P_sd'`): the
    /// plain form lets rounding's antisymmetric part grow when `A` has an unstable mode.
    fn posterior(&self) -> (Sq<N, K>, Col<N, K>, M<N>) {
        let pss: Sq<N, K> = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let mut acc = self.pss[i][j];
                for k in 0..K {
                    acc -= self.ks[i][k] * self.pss[k][j];
                }
                acc
            })
        });
        let psd = std::array::from_fn(|i| {
            let mut acc = self.psd[i];
            for k in 0..K {
                acc -= self.ks[i][k] * self.psd[k];
            }
            acc
        });
        let mut pdd = self.pdd;
        for k in 0..K {
            pdd -= self.kd[k] * self.psd[k];
        }
        (symmetric(&pss), psd, (pdd + pdd.transpose()) * 0.5)
    }

    /// The prior of the next step from a posterior: `F P F' + Q`, and its gain.
    fn predict(
        post: (Sq<N, K>, Col<N, K>, M<N>),
        d: &DiscreteModel<N, K>,
        qs: f64,
        qd: f64,
        r: f64,
    ) -> Option<Self> {
        let (pss, psd, pdd) = post;
        // X = A Pss + B Pds, Y = A Psd + B Pdd.
        let x: Sq<N, K> = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                let mut acc = d.b[i] * psd[j].transpose();
                for k in 0..K {
                    acc += d.a[i][k] * pss[k][j];
                }
                acc
            })
        });
        let y: Col<N, K> = std::array::from_fn(|i| {
            let mut acc = d.b[i] * pdd;
            for k in 0..K {
                acc += d.a[i][k] * psd[k];
            }
            acc
        });
        let mut next = zeros_sq::<N, K>();
        for i in 0..K {
            for j in 0..K {
                let mut acc = y[i] * d.b[j].transpose();
                for k in 0..K {
                    acc += x[i][k] * d.a[j][k].transpose();
                }
                if i == j {
                    acc += M::<N>::identity() * qs;
                }
                next[i][j] = acc;
            }
        }
        Self::with_gain(symmetric(&next), y, pdd + M::<N>::identity() * qd, r)
    }

    /// The steady-state prior and gain of model `d`: the Riccati recursion iterated from the
    /// prior `blockdiag(qs I, qd I)` until no entry changes by more than `8 eps` of itself, or
    /// the change, below `1e-12`, stops shrinking (about 1,000-2,500 iterations on the 2-DOF
    /// arm).
    pub fn steady(d: &DiscreteModel<N, K>, qs: f64, qd: f64, r: f64) -> Option<Self> {
        let mut pss = zeros_sq::<N, K>();
        for (i, row) in pss.iter_mut().enumerate() {
            row[i] = M::<N>::identity() * qs;
        }
        let mut f = Self::with_gain(pss, [M::<N>::zeros(); K], M::<N>::identity() * qd, r)?;
        let mut last = f64::INFINITY;
        for _ in 0..MAX_RICCATI_ITERATIONS {
            let next = Self::predict(f.posterior(), d, qs, qd, r)?;
            // The largest change of an entry relative to itself.
            let moved = |a: &M<N>, b: &M<N>| {
                a.iter().zip(b.iter()).fold(0.0f64, |m, (x, y)| {
                    let dx = (x - y).abs();
                    m.max(if dx == 0.0 { 0.0 } else { dx / x.abs() })
                })
            };
            let change = next
                .pss
                .iter()
                .flatten()
                .zip(f.pss.iter().flatten())
                .chain(next.psd.iter().zip(f.psd.iter()))
                .map(|(a, b)| moved(a, b))
                .fold(moved(&next.pdd, &f.pdd), f64::max);
            f = next;
            // Converged: no entry moved by more than 8 eps of itself, or, below 1e-12, the
            // change stopped shrinking (rounding decides the last bits).
            if change <= 8.0 * f64::EPSILON || (change <= 1e-12 && change >= last) {
                break;
            }
            last = change;
        }
        Some(f)
    }

    fn values(&self) -> impl Iterator<Item = &f64> {
        self.pss
            .iter()
            .flatten()
            .chain(self.psd.iter())
            .chain(std::iter::once(&self.pdd))
            .chain(self.ks.iter().flatten())
            .chain(self.kd.iter())
            .flat_map(|m| m.iter())
    }
}

impl<const N: usize, const K: usize> KalmanState<N, K> {
    /// The posterior covariance at the first step: the steady state of the first model, or
    /// `blockdiag(r I, p0 I)`.
    fn first_posterior(&self, d: &DiscreteModel<N, K>) -> Option<(Sq<N, K>, Col<N, K>, M<N>)> {
        match self.p0 {
            Some(p0) => {
                let mut pss = zeros_sq::<N, K>();
                for (i, row) in pss.iter_mut().enumerate() {
                    row[i] = M::<N>::identity() * self.r;
                }
                Some((pss, [M::<N>::zeros(); K], M::<N>::identity() * p0))
            }
            None => Filter::steady(d, self.qs, self.qd, self.r).map(|f| f.posterior()),
        }
    }
}

impl<const N: usize, const K: usize> Estimator<N, K> for KalmanState<N, K> {
    fn new(shared: &SharedConfig) -> Result<Self> {
        let initial = initial(shared);
        Ok(Self {
            qs: shared.kalman_state_q,
            qd: shared.kalman_state_qd,
            r: shared.kalman_state_r,
            p0: shared.kalman_p0,
            steady: shared.model == ModelMode::Fixed && shared.kalman_p0.is_none(),
            initial,
            current: initial,
            predicted: None,
            prior: None,
            filter: None,
            filtered: None,
        })
    }

    #[inline(always)]
    fn update(&self, obs: &Observation<'_, N, K>) -> Estimate<N, K> {
        match (&self.prior, &self.filter) {
            (Some((s_prior, d_prior)), Some(f)) => {
                let nu = obs.s - s_prior;
                let s = s_prior + sq_vec(&f.ks, &nu);
                let d = d_prior + row_vec(&f.kd, &nu);
                let cd = obs.model.output.cb * d;
                Estimate {
                    cd,
                    innovation: cd - self.current,
                    state: Some(s),
                    disturbance: d,
                }
            }
            // The first step: the measured state, `d_init` (as a torque: `(CB)^-1 d_init`).
            _ => Estimate {
                cd: self.current,
                innovation: SVector::zeros(),
                state: Some(*obs.s),
                disturbance: obs.model.cb_inv * self.current,
            },
        }
    }

    #[inline(always)]
    fn commit(
        &mut self,
        estimate: &Estimate<N, K>,
        u: &SVector<f64, N>,
        predicted: &SVector<f64, N>,
        model: &PreparedModel<N, K>,
    ) {
        let Some(s) = estimate.state else {
            return;
        };
        let d = &model.discrete;
        let dist = estimate.disturbance;
        let filter = match (self.steady, self.filter) {
            (true, Some(f)) => Some(f),
            (true, None) => Filter::steady(d, self.qs, self.qd, self.r),
            (false, Some(f)) if self.prior.is_some() => {
                Filter::predict(f.posterior(), d, self.qs, self.qd, self.r)
            }
            (false, _) => self
                .first_posterior(d)
                .and_then(|post| Filter::predict(post, d, self.qs, self.qd, self.r)),
        };
        // A covariance that lost positive definiteness (not expected) keeps the last gain.
        if filter.is_some() {
            self.filter = filter;
        }
        let mut s_next = FullState::<N, K>::zeros();
        let push = u + dist;
        for i in 0..K {
            let mut acc = d.b[i] * push;
            for j in 0..K {
                acc += d.a[i][j] * block(&s, j);
            }
            s_next.set_column(i, &acc);
        }
        self.prior = Some((s_next, dist));
        self.filtered = Some(s);
        self.current = estimate.cd;
        self.predicted = Some(*predicted);
    }

    fn reset(&mut self, _shared: &SharedConfig) {
        self.current = self.initial;
        self.predicted = None;
        self.prior = None;
        self.filter = None;
        self.filtered = None;
    }

    fn check(&self, shared: &SharedConfig) -> Result<()> {
        let fresh = <Self as Estimator<N, K>>::new(shared)?;
        if (self.qs, self.qd, self.r, self.p0, self.steady, self.initial)
            != (
                fresh.qs,
                fresh.qd,
                fresh.r,
                fresh.p0,
                fresh.steady,
                fresh.initial,
            )
        {
            return Err(Error::parameter(
                "memory.estimator",
                "its noise variances or initial estimate differ from the configuration's \
                 kalman_state_q, kalman_state_qd, kalman_state_r, kalman_p0, model or d_init",
            ));
        }
        if self.prior.is_some() != self.filter.is_some() {
            return Err(Error::parameter(
                "memory.estimator",
                "has a prediction without a covariance, or the reverse",
            ));
        }
        let values = self
            .current
            .iter()
            .chain(self.predicted.iter().flat_map(|p| p.iter()))
            .chain(
                self.prior
                    .iter()
                    .flat_map(|(s, d)| s.iter().chain(d.iter())),
            )
            .chain(self.filter.iter().flat_map(|f| f.values()))
            .chain(self.filtered.iter().flat_map(|s| s.iter()));
        crate::error::check_finite("memory.estimator", values)
    }

    /// The error dynamics depend on the model (`A`, `B`): none are listed.
    fn poles(_shared: &SharedConfig) -> Vec<Complex<f64>> {
        Vec::new()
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

    fn filtered(&self) -> Option<FullState<N, K>> {
        self.filtered
    }
}

/// Serde of `[[T; K]; K]` as one flat sequence, row of blocks by row of blocks.
mod sq {
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, T: Serialize, const K: usize>(
        m: &[[T; K]; K],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        s.collect_seq(m.iter().flatten())
    }

    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de> + Copy, const K: usize>(
        d: D,
    ) -> Result<[[T; K]; K], D::Error> {
        let v = Vec::<T>::deserialize(d)?;
        if v.len() != K * K {
            return Err(D::Error::custom(format!(
                "expected {} blocks, got {}",
                K * K,
                v.len()
            )));
        }
        Ok(std::array::from_fn(|i| {
            std::array::from_fn(|j| v[i * K + j])
        }))
    }
}

/// Serde of `[T; K]` as a sequence.
mod line {
    use serde::de::Error as _;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer, T: Serialize, const K: usize>(
        m: &[T; K],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        s.collect_seq(m.iter())
    }

    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de> + Copy, const K: usize>(
        d: D,
    ) -> Result<[T; K], D::Error> {
        let v = Vec::<T>::deserialize(d)?;
        if v.len() != K {
            return Err(D::Error::custom(format!(
                "expected {K} blocks, got {}",
                v.len()
            )));
        }
        Ok(std::array::from_fn(|i| v[i]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear::{Dims, Discretize};
    use crate::plant::{Arm2, Plant};

    /// The steady-state prior is a fixed point of the Riccati recursion (to rounding), on the
    /// arm's model at an unstable equilibrium (the upright second link).
    #[test]
    fn the_steady_prior_is_a_fixed_point_of_the_recursion() {
        let arm = Arm2::default();
        let q = SVector::<f64, 2>::new(0.0, 1.0);
        let (s, u) = arm.equilibrium(&q);
        let d = Dims::<2, 2>::discretize(&arm.linearization(&s, &u), 0.01).unwrap();
        for (qs, qd, r) in [(1e-12, 1e-2, 1e-8), (1e-10, 1e-6, 1e-6), (1e-8, 1.0, 1e-10)] {
            let f = Filter::steady(&d, qs, qd, r).unwrap();
            let g = Filter::predict(f.posterior(), &d, qs, qd, r).unwrap();
            let scale = f
                .pss
                .iter()
                .flatten()
                .map(|m| m.amax())
                .fold(f.pdd.amax(), f64::max);
            let change = f
                .pss
                .iter()
                .flatten()
                .zip(g.pss.iter().flatten())
                .map(|(a, b)| (a - b).amax())
                .fold((f.pdd - g.pdd).amax(), f64::max);
            assert!(
                change <= 1e-13 * scale,
                "{qs} {qd} {r}: {change} vs {scale}"
            );
        }
    }
}
