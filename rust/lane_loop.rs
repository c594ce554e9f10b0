//! The closed loop of several seeds at once, one seed per SIMD lane (issue 18, item 5): a rigid
//! arm with a lane form (`LaneArm`: the 2-DOF arm, the serial arms), a controller with a lane
//! plan (`Controller::lane_plan`), its models fixed or along the reference (or none, for the
//! computed-torque law). Per step, the controller (`LanePlan::step`) and the plant's RK4
//! (`rk4_lanes`, the lane kernel's sines and cosines, `lanes::PlantTrig`) run on every lane; each seed draws its
//! own noise from its own stream in the scalar loop's order (`lanes::normal`: the sampler's
//! first test on every lane at once, its other cases by the sampler itself), and its row's bookkeeping
//! (divergence, metrics, the estimate's error) is the scalar loop's, on its lane's values. So
//! row `k` is `simulate(.., seeds[k])` bit for bit (tests in rust/monte_carlo.rs).
//!
//! A lane whose controller refuses a step (not expected in a closed loop whose state stays
//! bounded: the scalar step's error message is not reproduced here) is reported as `None`, and
//! the caller runs that seed on the scalar path. A seed that diverges ends its row at that step
//! and leaves its neighbours as they were.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::SVector;
use rand_chacha::ChaCha8Rng;

use crate::control::Controller;
use crate::error::{Error, Result};
use crate::lanes::normal::{self, NormalTable};
use crate::lanes::{self, Lane, LaneMask, LaneTask, PlantTrig};
use crate::linear::PreparedModel;
use crate::metrics::LaneMetrics;
use crate::plant::{rk4_lanes, FullState, LaneArm, State};
use crate::scenario::Scenario;
use crate::simulate::{completed, divergence, rng_for_seed, RunResult, CANCEL_CHECK_WORK};

/// Where every lane's model comes from: one per step along the reference, one fixed, or none
/// (a law without a model).
#[derive(Clone, Copy)]
pub(crate) enum LaneModels<'a, const N: usize> {
    Reference(&'a [PreparedModel<N, 2>]),
    Fixed(&'a PreparedModel<N, 2>),
    None,
}

impl<const N: usize> LaneModels<'_, N> {
    #[inline(always)]
    fn at(&self, k: usize) -> Option<&PreparedModel<N, 2>> {
        match self {
            LaneModels::Reference(m) => Some(&m[k]),
            LaneModels::Fixed(m) => Some(m),
            LaneModels::None => None,
        }
    }
}

/// Whether the lane loop runs `scenario` for this controller, and with which models; `None`:
/// the scalar loop (a configuration the lane step does not cover, a recorded run, friction, a
/// plant change, a model the controller makes itself).
pub(crate) fn lane_models<'a, A: LaneArm<N>, const N: usize>(
    controller: &'a Controller<A, N>,
    scenario: &Scenario,
    reference: Option<&'a [PreparedModel<N, 2>]>,
    record: bool,
) -> Option<LaneModels<'a, N>> {
    let plan = controller.lane_plan()?;
    let plain = !record
        && scenario.friction::<N>().is_none()
        && matches!(scenario.plant_after::<A, N, 2>(), Ok(None));
    if !plain {
        return None;
    }
    match (plan.uses_model(), reference, controller.models().fixed()) {
        (false, _, _) => Some(LaneModels::None),
        (true, Some(m), _) => Some(LaneModels::Reference(m)),
        (true, None, Some(m)) => Some(LaneModels::Fixed(m)),
        (true, None, None) => None,
    }
}

/// What every seed of a batch sees at each step and no seed changes: the reference `r(k)`
/// (`k = 0..=n_steps`) and the deterministic disturbance `d(k)`, computed once per batch rather
/// than once per group of lanes (the reference's libm `sin_cos` were 18 % of the lane loop's
/// instructions; BENCHMARKS.md, session 13). The same calls as the scalar loop makes, so the
/// same bits.
pub(crate) struct LaneTrack<const N: usize> {
    reference: Vec<State<N>>,
    disturbance: Vec<SVector<f64, N>>,
}

impl<const N: usize> LaneTrack<N> {
    /// The track of `scenario`; `Error::Cancelled` once `cancel` is set (checked every 4096
    /// steps: a track of the longest scenario takes seconds).
    pub(crate) fn new(scenario: &Scenario, cancel: &AtomicBool) -> Result<Self> {
        let n = scenario.n_steps();
        let mut track = Self {
            reference: Vec::with_capacity(n + 1),
            disturbance: Vec::with_capacity(n),
        };
        for k in 0..=n {
            if k % 4096 == 0 && cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            track.reference.push(scenario.reference_at::<N>(k));
            if k < n {
                track
                    .disturbance
                    .push(scenario.deterministic_disturbance::<N>(k));
            }
        }
        Ok(track)
    }
}

/// The lane loop of up to `L::LANES` seeds (a [`LaneTask`]; seeds beyond the lane count are
/// not run: the caller groups them).
pub(crate) struct LaneRun<'a, A: LaneArm<N>, const N: usize> {
    pub controller: &'a Controller<A, N>,
    pub scenario: &'a Scenario,
    pub plant: &'a A,
    pub models: LaneModels<'a, N>,
    pub track: &'a LaneTrack<N>,
    pub seeds: &'a [u64],
    pub cancel: &'a AtomicBool,
}

/// One seed's row under way (its metrics are in the lanes: `LaneMetrics`; its noise stream in
/// `rngs`).
#[derive(Clone)]
struct Row {
    /// `Some` once the row is over: the failure's step and message, or a refused step (`None`
    /// message: the caller recomputes the seed).
    end: Option<(usize, Option<String>)>,
}

/// The lanes whose row is still running.
#[inline(always)]
fn live_lanes<L: Lane>(rows: &[Row]) -> L::Mask {
    let mut a = L::splat(0.0).to_array();
    for (v, row) in a.as_mut().iter_mut().zip(rows) {
        *v = if row.end.is_none() { 1.0 } else { 0.0 };
    }
    L::from_array(a).gt(L::splat(0.0))
}

/// The lanes whose next state leaves the divergence bound or is not finite (`divergence`'s
/// test, lane by lane): those where not every entry has `|v| <= bound`, which no NaN meets
/// and, the bound capped at `f64::MAX`, no infinity (one compare per entry rather than a
/// finiteness test and a compare: about 70 instructions per AVX2 group-step, session 18).
#[inline(always)]
fn diverged<L: Lane, const N: usize>(next: &[[L; N]; 2], bound: f64) -> L::Mask {
    let bound = L::splat(bound.min(f64::MAX));
    let mut inside = L::splat(0.0).eq(L::splat(0.0));
    // Nested loops over the arrays, which unroll (a `flatten` stayed a loop: session 18).
    for block in next {
        for v in block {
            inside = inside & v.abs().le(bound);
        }
    }
    !inside
}

impl<A: LaneArm<N>, const N: usize> LaneTask for LaneRun<'_, A, N> {
    /// Each seed's row (`None`: recompute it on the scalar path), and whether the batch was
    /// cancelled.
    type Output = (Vec<Option<RunResult>>, bool);

    #[inline(always)]
    fn run<L: Lane>(self) -> Self::Output {
        let (sc, plant) = (self.scenario, self.plant);
        let lanes = self.seeds.len().min(L::LANES);
        // The controller's step is the reset controller's (as `run_loop` clones and resets).
        let mut ctrl = self.controller.clone();
        ctrl.reset();
        let Some(plan) = ctrl.lane_plan() else {
            return (vec![None; self.seeds.len()], false);
        };
        let mut mem = plan.memory::<L>();
        let mut rows: Vec<Row> = vec![Row { end: None }; lanes];
        // Each seed's noise stream, one per lane (`lanes::normal`).
        let mut rngs: Vec<ChaCha8Rng> = self.seeds[..lanes]
            .iter()
            .map(|&s| rng_for_seed(s))
            .collect();
        let normals = NormalTable::get();
        let mut metrics = LaneMetrics::<L, N>::new();
        let mut live = live_lanes::<L>(&rows);
        let s0: FullState<N, 2> = sc.initial(plant);
        let mut s: [[L; N]; 2] =
            std::array::from_fn(|b| std::array::from_fn(|i| L::splat(s0[(i, b)])));
        let track = self.track;
        let mut r = track.reference[0];
        let (n_steps, ts) = (sc.n_steps(), sc.ts);
        let check_every = (CANCEL_CHECK_WORK / sc.work_per_step()).clamp(1.0, 4096.0) as usize;
        let mut countdown = check_every;
        let lane = |v: &[L; N], j: usize| -> SVector<f64, N> {
            SVector::from_fn(|i, _| v[i].to_array().as_ref()[j])
        };
        for k in 0..n_steps {
            if !live.any() {
                break;
            }
            countdown -= 1;
            if countdown == 0 {
                countdown = check_every;
                if self.cancel.load(Ordering::Relaxed) {
                    return (Vec::new(), true);
                }
            }
            let r_next = track.reference[k + 1];
            // Each seed's sensor noise, in the scalar loop's order: on q, then on q' (a row
            // that ended draws no more: its stream is its own).
            let mut measured = s;
            for (b, sigma) in [(0, sc.sensor_noise_q), (1, sc.sensor_noise_dq)] {
                if sigma > 0.0 {
                    for v in measured[b].iter_mut() {
                        *v = *v + L::splat(sigma) * normal::draw::<L>(normals, &mut rngs, live);
                    }
                }
            }
            let out = plan.step(
                ctrl.plant(),
                self.models.at(k),
                &measured,
                &r,
                &r_next,
                &mut mem,
            );
            if (out.failed & live).any() {
                let refused = out.failed.bitmask();
                for (j, row) in rows.iter_mut().enumerate() {
                    if row.end.is_none() && refused & (1 << j) != 0 {
                        row.end = Some((k, None));
                    }
                }
                live = live_lanes::<L>(&rows);
            }
            // tau + d, d the deterministic disturbance plus each seed's torque noise (the
            // scalar loop's `d += noise`, then `tau + d`).
            let d_fixed = track.disturbance[k];
            let mut u: [L; N] = lanes::each(|i| L::splat(d_fixed[i]));
            if sc.torque_noise_sigma > 0.0 {
                let sigma = L::splat(sc.torque_noise_sigma);
                for v in u.iter_mut() {
                    *v = *v + sigma * normal::draw::<L>(normals, &mut rngs, live);
                }
            }
            for (v, t) in u.iter_mut().zip(&out.tau) {
                *v = *t + *v;
            }
            let next = rk4_lanes::<A, L, PlantTrig, N>(plant, &s, &u, ts, sc.substeps);
            let settled = k as f64 * ts >= sc.settling_time - 1e-12;
            // The lane mask only picks the candidates; the scalar loop's `divergence` decides
            // and words the row's end.
            let gone = diverged(&next, sc.divergence_bound) & live;
            if gone.any() {
                let gone = gone.bitmask();
                for (j, row) in rows.iter_mut().enumerate() {
                    if gone & (1 << j) != 0 {
                        let next_j = FullState::<N, 2>::from_columns(&[
                            lane(&next[0], j),
                            lane(&next[1], j),
                        ]);
                        if let Some(message) = divergence(&next_j, k, sc) {
                            row.end = Some((k, Some(message)));
                        }
                    }
                }
                live = live_lanes::<L>(&rows);
            }
            let e: [L; N] = lanes::each(|i| s[0][i] - L::splat(r.q[i]));
            metrics.push(live, &e, &out.tau, settled);
            // A law without a model makes no estimate (its error stays NaN, as `run_loop`'s).
            if settled && plan.uses_model() {
                // The lumped disturbance the step's estimate stood for (as `run_loop`).
                let y = plan.measure(&next);
                let mut error = y;
                for ((v, p), c) in error.iter_mut().zip(&mem.predicted).zip(&mem.current) {
                    *v = (*v - *p) - *c;
                }
                metrics.push_estimate_error(live, &error);
            }
            s = next;
            r = r_next;
        }
        let results = rows
            .iter()
            .zip(self.seeds)
            .enumerate()
            .map(|(j, (row, &seed))| {
                let (success, message, failed_step) = match &row.end {
                    None => (true, completed(n_steps), None),
                    Some((_, None)) => return None,
                    Some((k, Some(m))) => (false, m.clone(), Some(*k)),
                };
                let (acc, estimate_error) = metrics.row(j);
                Some(RunResult {
                    seed,
                    metrics: acc.finish(),
                    estimate_error: estimate_error.finish(),
                    success,
                    message,
                    failed_step,
                    trajectory: None,
                })
            })
            .collect();
        (results, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::testing::{lane_of, vector_paths_here};
    use crate::lanes::{run_on, Path};
    use nalgebra::Matrix2;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// `diverged` of every lane group of `states` (`[q1, q2, q1', q2']` each), as one flag per
    /// state.
    struct Diverged<'a> {
        states: &'a [[f64; 4]],
        bound: f64,
    }

    impl LaneTask for Diverged<'_> {
        type Output = Vec<bool>;
        fn run<L: Lane>(self) -> Vec<bool> {
            let mut out = Vec::with_capacity(self.states.len());
            for group in self.states.chunks_exact(L::LANES) {
                let lane = |i| lane_of::<L, 4>(group, i);
                let next = [[lane(0), lane(1)], [lane(2), lane(3)]];
                let gone = diverged(&next, self.bound).bitmask();
                out.extend((0..L::LANES).map(|j| gone & (1 << j) != 0));
            }
            out
        }
    }

    /// The lane mask is the scalar loop's `divergence` test, state by state, on every path:
    /// entries inside, at and just past the bound, NaN, both infinities, the largest finite
    /// values, mixed into lane groups; for a finite bound and for an infinite one (which only
    /// the non-finite states leave).
    #[test]
    fn diverged_is_the_scalar_test_on_every_path() {
        let b = 3.5f64;
        let specials = [
            0.0,
            -0.0,
            1.0,
            -b,
            b,
            f64::from_bits(b.to_bits() + 1),
            -f64::from_bits(b.to_bits() + 1),
            f64::MAX,
            -f64::MAX,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(18);
        // Mostly inside, so that a group holds both kinds.
        let mut pick = move || match rng.random_range(0..8) {
            0 => specials[rng.random_range(0..specials.len())],
            _ => rng.random_range(-b..b),
        };
        let states: Vec<[f64; 4]> = (0..4096)
            .map(|_| [pick(), pick(), pick(), pick()])
            .collect();
        let sc = Scenario::with_reference(
            &crate::scenario::Reference::sin_cos(),
            &format!(r#""duration": 1.0, "divergence_bound": {b}"#),
        )
        .expect("a scenario");
        for bound in [b, f64::INFINITY] {
            let want: Vec<bool> = states
                .iter()
                .map(|s| {
                    let next = Matrix2::new(s[0], s[2], s[1], s[3]);
                    match bound.is_finite() {
                        true => divergence(&next, 0, &sc).is_some(),
                        false => !next.iter().all(|v| v.is_finite()),
                    }
                })
                .collect();
            assert!(want.iter().any(|w| *w) && want.iter().any(|w| !*w));
            let task = |states| Diverged { states, bound };
            assert_eq!(
                run_on(Path::Scalar, task(&states)),
                want,
                "scalar, bound {bound}"
            );
            for path in vector_paths_here("diverged") {
                assert_eq!(run_on(path, task(&states)), want, "{path:?}, bound {bound}");
            }
        }
    }
}
