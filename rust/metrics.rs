//! The paper's metrics, accumulated online so that a long run or a batch keeps no trajectory:
//! `MSE = 1/(n Tt) sum_i sum_t e_i(t)^2`, `IAFV = sum_i sum_{t>=2} |u_i(t) - u_i(t-1)|`
//! (Section 5), plus the largest error after settling, the RMS torque and a chattering share.

use nalgebra::SVector;

use crate::lanes::Lane;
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

/// `MetricAccumulator` and `EstimateErrorAccumulator` of the rows in `L::LANES` lanes at once (the
/// lane loop, issue 18). Each lane does the scalar accumulators' operations in their order
/// (nalgebra's `norm_squared` and `sum` run from zero over the entries in turn, `amax` from
/// `|e_0|` by simba's `simd_max`: `if a >= b { a } else { b }`), so
/// [`LaneMetrics::row`] is what the scalar loop holds: the same bits. A lane that is not `live`
/// keeps its values (its row ended).
pub(crate) struct LaneMetrics<L: Lane, const N: usize> {
    sum_e2: L,
    sum_tau2: L,
    iafv: L,
    max_abs_error: L,
    /// Counts, exact in an `f64` below `2^53`.
    settled_steps: L,
    sign_changes: L,
    steps: L,
    /// The group's pushes: every live lane's own count of steps.
    pushed: usize,
    last_tau: [L; N],
    last_delta: [L; N],
    estimate_sum: L,
    estimate_steps: L,
}

/// `sum_i v_i^2` from zero, in order (nalgebra's `norm_squared` of a vector).
#[inline(always)]
fn squares<L: Lane, const N: usize>(v: &[L; N]) -> L {
    let mut acc = L::splat(0.0);
    for x in v {
        acc = acc + *x * *x;
    }
    acc
}

/// `new` in the `live` lanes, `old` in the others (a function, not a closure: lane code stays
/// inside its vector entry, module `lanes`).
#[inline(always)]
fn keep<L: Lane>(live: L::Mask, old: L, new: L) -> L {
    L::select(live, new, old)
}

impl<L: Lane, const N: usize> LaneMetrics<L, N> {
    pub(crate) fn new() -> Self {
        let zero = L::splat(0.0);
        Self {
            sum_e2: zero,
            sum_tau2: zero,
            iafv: zero,
            max_abs_error: zero,
            settled_steps: zero,
            sign_changes: zero,
            steps: zero,
            pushed: 0,
            last_tau: [zero; N],
            last_delta: [zero; N],
            estimate_sum: zero,
            estimate_steps: zero,
        }
    }

    /// `MetricAccumulator::push` of the `live` lanes.
    #[inline(always)]
    pub(crate) fn push(&mut self, live: L::Mask, e: &[L; N], tau: &[L; N], settled: bool) {
        let one = L::splat(1.0);
        self.sum_e2 = keep(live, self.sum_e2, self.sum_e2 + squares(e));
        self.sum_tau2 = keep(live, self.sum_tau2, self.sum_tau2 + squares(tau));
        if settled {
            // nalgebra's `amax`: `|e_0|`, then `simd_max(amax, |e_i|)`, which keeps `amax` where
            // `amax >= |e_i|` (so a NaN `amax` gives way, as in the scalar fold).
            let mut amax = e[0].abs();
            for v in &e[1..] {
                amax = L::select(amax.ge(v.abs()), amax, v.abs());
            }
            self.max_abs_error = keep(live, self.max_abs_error, self.max_abs_error.max_num(amax));
            self.settled_steps = keep(live, self.settled_steps, self.settled_steps + one);
        }
        if self.pushed >= 1 {
            let mut delta = *tau;
            let mut abs_sum = L::splat(0.0);
            for (d, last) in delta.iter_mut().zip(&self.last_tau) {
                *d = *d - *last;
                abs_sum = abs_sum + d.abs();
            }
            self.iafv = keep(live, self.iafv, self.iafv + abs_sum);
            if self.pushed >= 2 {
                for (d, last) in delta.iter().zip(&self.last_delta) {
                    let flips = (*d * *last).lt(L::splat(0.0));
                    let counted = self.sign_changes + L::select(flips, one, L::splat(0.0));
                    self.sign_changes = keep(live, self.sign_changes, counted);
                }
            }
            for (last, d) in self.last_delta.iter_mut().zip(delta) {
                *last = keep(live, *last, d);
            }
        }
        for (last, t) in self.last_tau.iter_mut().zip(tau) {
            *last = keep(live, *last, *t);
        }
        self.steps = keep(live, self.steps, self.steps + one);
        self.pushed += 1;
    }

    /// `EstimateErrorAccumulator::push` of the `live` lanes.
    #[inline(always)]
    pub(crate) fn push_estimate_error(&mut self, live: L::Mask, error: &[L; N]) {
        self.estimate_sum = keep(live, self.estimate_sum, self.estimate_sum + squares(error));
        let steps = self.estimate_steps + L::splat(1.0);
        self.estimate_steps = keep(live, self.estimate_steps, steps);
    }

    /// Lane `j`'s accumulators, as the scalar loop would hold them.
    pub(crate) fn row(&self, j: usize) -> (MetricAccumulator<N>, EstimateErrorAccumulator<N>) {
        let at = |v: &L| v.to_array().as_ref()[j];
        let steps = at(&self.steps) as usize;
        let acc = MetricAccumulator {
            sum_e2: at(&self.sum_e2),
            sum_tau2: at(&self.sum_tau2),
            iafv: at(&self.iafv),
            max_abs_error: at(&self.max_abs_error),
            settled_steps: at(&self.settled_steps) as usize,
            sign_changes: at(&self.sign_changes) as u64,
            increments: (N * steps.saturating_sub(2)) as u64,
            steps,
            last_tau: (steps > 0).then(|| SVector::from_fn(|i, _| at(&self.last_tau[i]))),
            last_delta: SVector::from_fn(|i, _| at(&self.last_delta[i])),
        };
        let estimate = EstimateErrorAccumulator {
            sum: at(&self.estimate_sum),
            steps: at(&self.estimate_steps) as usize,
        };
        (acc, estimate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// `LaneMetrics` of two rows in an SSE2 pair (and of one in an `f64`) gives each row the
    /// scalar accumulators' results bit for bit: random errors and torques with NaN entries and
    /// sign changes, settled and unsettled steps, one row ending early at each of steps 0-3 and
    /// 40, the other running on.
    #[test]
    fn lane_metrics_are_the_scalar_accumulators() {
        use crate::lanes::Lane;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut draw = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            match seed % 23 {
                0 => f64::NAN,
                1 => 0.0,
                _ => (seed >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0,
            }
        };
        for end in [0usize, 1, 2, 3, 40] {
            let steps = 60;
            let values: Vec<[[f64; 2]; 4]> = (0..steps)
                .map(|_| std::array::from_fn(|_| [draw(), draw()]))
                .collect();
            // values[k] = [e row 0, e row 1, tau row 0, tau row 1].
            let check = |lanes: &dyn Fn(usize) -> (Metrics, f64), row: usize, last: usize| {
                let mut acc = MetricAccumulator::<2>::default();
                let mut est = EstimateErrorAccumulator::<2>::default();
                for (k, v) in values.iter().enumerate().take(last) {
                    let settled = k >= 10;
                    acc.push(&SVector::from(v[row]), &SVector::from(v[2 + row]), settled);
                    if settled {
                        est.push(&SVector::from(v[2 + row]));
                    }
                }
                let (m, e) = lanes(row);
                assert_eq!(
                    format!("{:?} {:?}", m, e.to_bits()),
                    format!("{:?} {:?}", acc.finish(), est.finish().to_bits()),
                    "row {row}, ending at {last}"
                );
            };
            #[cfg(target_arch = "x86_64")]
            {
                use crate::lanes::F64x2;
                let mut lm = LaneMetrics::<F64x2, 2>::new();
                for (k, v) in values.iter().enumerate() {
                    let live = F64x2::from_array([1.0, if k < end { 1.0 } else { 0.0 }])
                        .gt(F64x2::splat(0.0));
                    let pair = |a: usize| [0, 1].map(|i| F64x2::from_array([v[a][i], v[a + 1][i]]));
                    let settled = k >= 10;
                    lm.push(live, &pair(0), &pair(2), settled);
                    if settled {
                        lm.push_estimate_error(live, &pair(2));
                    }
                }
                let finish = |row: usize| {
                    let (a, e) = lm.row(row);
                    (a.finish(), e.finish())
                };
                check(&finish, 0, steps);
                check(&finish, 1, end);
            }
            let mut one = LaneMetrics::<f64, 2>::new();
            for (k, v) in values.iter().enumerate().take(end) {
                one.push(true, &v[0], &v[2], k >= 10);
                if k >= 10 {
                    one.push_estimate_error(true, &v[2]);
                }
            }
            let finish = |_: usize| {
                let (a, e) = one.row(0);
                (a.finish(), e.finish())
            };
            check(&finish, 0, end);
        }
        // nalgebra's `amax` of `(NaN, 5)` is 5 (`simd_max` keeps its first operand only when
        // `a >= b`), which the largest error then takes.
        let (e, tau) = (Vector2::new(f64::NAN, 5.0), Vector2::zeros());
        let mut acc = MetricAccumulator::<2>::default();
        acc.push(&e, &tau, true);
        let mut one = LaneMetrics::<f64, 2>::new();
        one.push(true, &[f64::NAN, 5.0], &[0.0, 0.0], true);
        assert_eq!(acc.finish().max_abs_error, 5.0);
        assert_eq!(one.row(0).0.finish().max_abs_error, 5.0);
    }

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
