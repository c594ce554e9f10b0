//! The closed loop: controller, true plant (the controller's model scaled by the scenario),
//! disturbances and noise, one `Ts` at a time.

use nalgebra::SVector;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use std::ops::AddAssign;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use crate::control::Controller;
use crate::error::{Error, Result};
use crate::linear::{Dims, Discretize, PreparedModel};
use crate::metrics::{EstimateErrorAccumulator, MetricAccumulator, Metrics};
use crate::model_feed::{model_at_step, with_streamed_models, Fed, Feed};
use crate::monte_carlo::MAX_THREADS;
use crate::plant::{all_finite, FullState, Plant};
use crate::scenario::Scenario;

/// The master seed from which every run's random stream is derived: stream `seed` of ChaCha8
/// seeded with this value. Changing it changes every published number.
pub const MASTER_SEED: u64 = 0x5EED_D175_3FC0_2025;

/// The random stream of one seed.
pub fn rng_for_seed(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(MASTER_SEED);
    rng.set_stream(seed);
    rng
}

/// Time series of a run, flat and row-major (time first), for `N` joints.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// `(steps + 1) x N`: positions (rad) and velocities (rad/s), from `t = 0`.
    pub q: Vec<f64>,
    pub dq: Vec<f64>,
    /// `steps x N`: applied torque (N m), disturbance torque (N m), position error
    /// `q - q_r` (rad), sliding variable `h`.
    pub tau: Vec<f64>,
    pub d: Vec<f64>,
    pub e: Vec<f64>,
    pub h: Vec<f64>,
    /// `steps`: how many bounds (`tau_max`, `dtau_max`, per joint) the applied torque lies on
    /// (`Controller::active_bounds`).
    pub active: Vec<u32>,
    /// `steps x N`: the estimate `C D_hat(t)` of the lumped disturbance the step's law used
    /// (the controller's `disturbance_estimate`), and the lumped disturbance it stood for,
    /// `C D(t) = y(t+1) - (C A s(t) + C B u(t))`: the true next output through the
    /// controller's `C` minus the output the step's model predicted from the state the law
    /// used (`predicted_output`). NaN rows for a law without an estimate (`ctc`).
    pub estimate: Vec<f64>,
    pub lumped_disturbance: Vec<f64>,
}

/// The outcome of one run (one row of a batch).
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The seed of the run's random stream.
    pub seed: u64,
    pub metrics: Metrics,
    /// The RMS of the estimate's own error `C D(t) - C D_hat(t)` (`Trajectory::estimate`)
    /// over the steps past the settling time and over outputs; NaN for a law without an
    /// estimate or when no step is past the settling time. Computed in every run, recorded
    /// or not.
    pub estimate_error: f64,
    pub success: bool,
    pub message: String,
    /// The step at which the run stopped, if it failed.
    pub failed_step: Option<usize>,
    /// Present when recording was asked for.
    pub trajectory: Option<Trajectory>,
}

/// Models along the reference, shared by every seed of a batch (`model = "reference"`);
/// `None` for the other modes.
pub type ReferenceModels<const N: usize, const K: usize> = Option<Arc<Vec<PreparedModel<N, K>>>>;

/// Models along the reference prepared per parallel chunk (tens of milliseconds of work).
const PREPARE_CHUNK: usize = 16_384;

/// Checks that controller and scenario fit together and builds what all seeds share.
///
/// The models along the reference are computed in parallel on `pool` (each is a pure function of
/// its reference sample and they are collected in order, so the result is the same on any number
/// of threads). Never rayon's global pool: it does not survive a `fork` (Python's
/// multiprocessing), a pool of the caller's does.
pub fn prepare<P: Plant<N, K>, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    pool: &rayon::ThreadPool,
) -> Result<(P, ReferenceModels<N, K>)>
where
    Dims<N, K>: Discretize<N, K>,
{
    prepare_cancellable(controller, scenario, Some(pool), &AtomicBool::new(false))
}

/// `prepare` that stops with `Error::Cancelled` once `cancel` is set (checked before each model)
/// and builds a pool only if it needs one (`pool = None`: a pool of one thread per core, only
/// for `model = "reference"`).
pub fn prepare_cancellable<P: Plant<N, K>, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    pool: Option<&rayon::ThreadPool>,
    cancel: &AtomicBool,
) -> Result<(P, ReferenceModels<N, K>)>
where
    Dims<N, K>: Discretize<N, K>,
{
    let plant = prepare_plant(controller, scenario)?;
    let models = match controller.wants_reference_models() {
        true => {
            let n = scenario.n_steps();
            let own;
            let pool = match pool {
                Some(p) => p,
                None => {
                    own = thread_pool(None)?;
                    &own
                }
            };
            let model_at = |k: usize| model_at_step(controller, scenario, k, cancel);
            // The first model (`n >= 1`: validated), sequentially: its error is the first
            // step's, and it stands in for any model that fails below (never returned then).
            let first_model = model_at(0)?;
            let mut models = Vec::with_capacity(n);
            models.push(first_model);
            // The earliest failing step of the chunk under way and its error.
            let first_error = Mutex::new(None::<(usize, Error)>);
            // In chunks, so that a cancelled preparation stops within the chunk under way; each
            // model is written in place into `models` (rayon fills the indexed range directly).
            for first in (1..n).step_by(PREPARE_CHUNK) {
                pool.install(|| {
                    models.par_extend((first..(first + PREPARE_CHUNK).min(n)).into_par_iter().map(
                        |k| match model_at(k) {
                            Ok(m) => m,
                            Err(e) => {
                                let mut slot =
                                    first_error.lock().unwrap_or_else(PoisonError::into_inner);
                                if slot.as_ref().is_none_or(|(j, _)| k < *j) {
                                    *slot = Some((k, e));
                                }
                                first_model
                            }
                        },
                    ))
                });
                // The earliest step's error, every time, on any number of threads.
                if let Some((_, e)) = first_error
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .take()
                {
                    return Err(e);
                }
            }
            Some(Arc::new(models))
        }
        false => None,
    };
    Ok((plant, models))
}

/// The checks of `prepare` and the true plant, without the models.
fn prepare_plant<P: Plant<N, K>, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
) -> Result<P>
where
    Dims<N, K>: Discretize<N, K>,
{
    scenario.validate(N, Some(N * K))?;
    let ts = controller.config().ts();
    if (ts - scenario.ts).abs() > 1e-12 * ts {
        return Err(Error::parameter(
            "Ts",
            format!(
                "controller Ts = {ts} differs from scenario Ts = {}",
                scenario.ts
            ),
        ));
    }
    let plant = match scenario.true_plant::<P, N, K>()? {
        Some(p) => p.scaled(&scenario.plant_scale)?,
        None => controller.plant().scaled(&scenario.plant_scale)?,
    };
    // A plant that cannot integrate `Ts` stably from the initial state refuses it here.
    plant.substeps(&scenario.initial(&plant), ts, scenario.substeps)?;
    // Checked here, made again per run (a plant is a few numbers).
    scenario.plant_after::<P, N, K>()?;
    Ok(plant)
}

/// One run from a fresh copy of `controller` (reset), so the caller's controller is unchanged.
pub fn run<P: Plant<N, K>, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    plant: &P,
    models: &ReferenceModels<N, K>,
    seed: u64,
    record: bool,
) -> RunResult
where
    Dims<N, K>: Discretize<N, K>,
{
    run_loop(
        controller,
        scenario,
        plant,
        &mut Feed::prepared(models.as_deref().map(Vec::as_slice)),
        seed,
        record,
        &AtomicBool::new(false),
    )
    .0
}

/// Largest work (`Scenario::work_per_step` units) between two checks of the cancel flag: a few
/// milliseconds at most (about 45 ns per unit), so that a cancelled run stops at once.
pub(crate) const CANCEL_CHECK_WORK: f64 = 65_536.0;

/// `run` that stops with `Error::Cancelled` once `cancel` is set (checked every 4096 steps, or
/// more often for heavy steps: at least every `CANCEL_CHECK_WORK` units).
pub fn run_cancellable<P: Plant<N, K>, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    plant: &P,
    models: &ReferenceModels<N, K>,
    seed: u64,
    record: bool,
    cancel: &AtomicBool,
) -> Result<RunResult>
where
    Dims<N, K>: Discretize<N, K>,
{
    let mut feed = Feed::prepared(models.as_deref().map(Vec::as_slice));
    match run_loop(controller, scenario, plant, &mut feed, seed, record, cancel) {
        (_, true) => Err(Error::Cancelled),
        (res, false) => Ok(res),
    }
}

/// The closed loop; the flag says whether it was cancelled or the feed stopped (then the
/// result is partial).
#[inline]
fn run_loop<P: Plant<N, K>, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    plant: &P,
    models: &mut Feed<'_, '_, N, K>,
    seed: u64,
    record: bool,
    cancel: &AtomicBool,
) -> (RunResult, bool)
where
    Dims<N, K>: Discretize<N, K>,
{
    let check_every = (CANCEL_CHECK_WORK / scenario.work_per_step()).clamp(1.0, 4096.0) as usize;
    let mut countdown = check_every;
    let mut stopped = false;
    let mut ctrl = controller.clone();
    ctrl.reset();
    let mut rng = rng_for_seed(seed);
    let n_steps = scenario.n_steps();
    let ts = scenario.ts;
    let normal = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
    let mut traj = record.then(|| {
        let mut t = Trajectory::default();
        for v in [&mut t.q, &mut t.dq] {
            v.reserve((n_steps + 1) * N);
        }
        for v in [
            &mut t.tau,
            &mut t.d,
            &mut t.e,
            &mut t.h,
            &mut t.estimate,
            &mut t.lumped_disturbance,
        ] {
            v.reserve(n_steps * N);
        }
        t.active.reserve(n_steps);
        t
    });
    let mut acc = MetricAccumulator::<N>::default();
    let mut estimate_error = EstimateErrorAccumulator::<N>::default();
    let output = *ctrl.models().output();
    let mut s: FullState<N, K> = scenario.initial(plant);
    if let Some(t) = traj.as_mut() {
        let link = plant.link(&s);
        t.q.extend(link.q.iter());
        t.dq.extend(link.dq.iter());
    }
    let mut r = scenario.reference_at::<N>(0);
    let mut failure: Option<(usize, String)> = None;
    let friction = scenario.friction::<N>();
    let (switch_at, plant_after) = match scenario.plant_after::<P, N, K>() {
        Ok(Some((k, p))) => (k, Some(p)),
        Ok(None) => (usize::MAX, None),
        Err(err) => {
            failure = Some((0, format!("plant_change: {err}")));
            (usize::MAX, None)
        }
    };
    let steps_to_run = if failure.is_some() { 0 } else { n_steps };
    // Two segments, before and after the plant change, so that the plant stays a loop
    // invariant of each (choosing it per step costs the default path ~2 %).
    let switch_at = switch_at.min(steps_to_run);
    let segments = [
        (plant, 0..switch_at),
        (
            plant_after.as_ref().unwrap_or(plant),
            switch_at..steps_to_run,
        ),
    ];
    'segments: for (plant, range) in segments {
        for k in range {
            countdown -= 1;
            if countdown == 0 {
                countdown = check_every;
                if cancel.load(Ordering::Relaxed) {
                    stopped = true;
                    break 'segments;
                }
            }
            let r_next = scenario.reference_at::<N>(k + 1);
            // Draw order per step: sensor noise on q, on q' (when enabled), then torque noise.
            let mut measured = s;
            if scenario.sensor_noise_q > 0.0 {
                let noise =
                    SVector::<f64, N>::from_fn(|_, _| scenario.sensor_noise_q * normal(&mut rng));
                measured.column_mut(P::POSITION_BLOCK).add_assign(&noise);
            }
            if scenario.sensor_noise_dq > 0.0 {
                let noise =
                    SVector::<f64, N>::from_fn(|_, _| scenario.sensor_noise_dq * normal(&mut rng));
                measured.column_mut(P::VELOCITY_BLOCK).add_assign(&noise);
            }
            let prev = traj.as_ref().map(|_| ctrl.previous_torque(&measured));
            let out = match models.model(k) {
                Fed::Model(m) => ctrl.step_with_model(&measured, &r, &r_next, m),
                Fed::Own => ctrl.step(&measured, &r, &r_next),
                Fed::Stopped => {
                    stopped = true;
                    break 'segments;
                }
            };
            let out = match out {
                Ok(o) => o,
                Err(err) => {
                    failure = Some((k, format!("controller failed at step {k}: {err}")));
                    break 'segments;
                }
            };
            let mut d = scenario.deterministic_disturbance::<N>(k);
            if scenario.torque_noise_sigma > 0.0 {
                d += SVector::<f64, N>::from_fn(|_, _| {
                    scenario.torque_noise_sigma * normal(&mut rng)
                });
            }
            if let Some(f) = &friction {
                d += Scenario::friction_torque(f, &plant.link(&s).dq);
            }
            let next = plant.step(&s, &(out.tau + d), ts, scenario.substeps);
            if let Some(message) = divergence(&next, k, scenario) {
                failure = Some((k, message));
                break 'segments;
            }
            let e = plant.link(&s).q - r.q;
            let settled = k as f64 * ts >= scenario.settling_time - 1e-12;
            acc.push(&e, &out.tau, settled);
            // The lumped disturbance the step's estimate stood for, known here: the true next
            // output minus the step's model prediction (only where it is used).
            let lumped = match settled || traj.is_some() {
                true => {
                    let estimator = &ctrl.memory().estimator;
                    estimator
                        .predicted()
                        .map(|p| (output.measure(&next) - p, estimator.current()))
                }
                false => None,
            };
            if let (true, Some((cd, cd_hat))) = (settled, &lumped) {
                estimate_error.push(&(cd - cd_hat));
            }
            if let Some(t) = traj.as_mut() {
                let link = plant.link(&next);
                t.q.extend(link.q.iter());
                t.dq.extend(link.dq.iter());
                t.tau.extend(out.tau.iter());
                t.d.extend(d.iter());
                t.e.extend(e.iter());
                t.h.extend(out.h.iter());
                if let Some(prev) = &prev {
                    t.active.push(ctrl.active_bounds(&out.tau, prev));
                }
                match &lumped {
                    Some((cd, cd_hat)) => {
                        t.estimate.extend(cd_hat.iter());
                        t.lumped_disturbance.extend(cd.iter());
                    }
                    None => {
                        t.estimate.extend([f64::NAN; N]);
                        t.lumped_disturbance.extend([f64::NAN; N]);
                    }
                }
            }
            s = next;
            r = r_next;
        }
    }

    let (success, message, failed_step) = match failure {
        None => (true, completed(n_steps), None),
        Some((k, m)) => (false, m, Some(k)),
    };
    (
        RunResult {
            seed,
            metrics: acc.finish(),
            estimate_error: estimate_error.finish(),
            success,
            message,
            failed_step,
            trajectory: traj,
        },
        stopped,
    )
}

/// A run's failure at step `k` if its next state `next` is not finite or leaves the scenario's
/// bound (the message of its row). Shared with the lane loop (lane_loop.rs).
#[inline]
pub(crate) fn divergence<const N: usize, const K: usize>(
    next: &FullState<N, K>,
    k: usize,
    scenario: &Scenario,
) -> Option<String> {
    (!all_finite(next) || next.amax() > scenario.divergence_bound).then(|| {
        format!(
            "diverged at step {k} (t = {:.2} s): |state| left the bound {}",
            k as f64 * scenario.ts,
            scenario.divergence_bound
        )
    })
}

/// The message of a row that ran all its `n_steps` steps.
pub(crate) fn completed(n_steps: usize) -> String {
    format!("completed {n_steps} steps")
}

/// `prepare` then `run`: one simulation of `scenario` with `seed`.
pub fn simulate<P: Plant<N, K>, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    seed: u64,
    record: bool,
) -> Result<RunResult>
where
    Dims<N, K>: Discretize<N, K>,
{
    simulate_cancellable(controller, scenario, seed, record, &AtomicBool::new(false))
}

/// `simulate` that stops with `Error::Cancelled` once `cancel` is set (during the preparation
/// of the models or the run). A thread pool is built only for `model = "reference"`.
pub fn simulate_cancellable<P: Plant<N, K>, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    seed: u64,
    record: bool,
    cancel: &AtomicBool,
) -> Result<RunResult>
where
    Dims<N, K>: Discretize<N, K>,
{
    if !controller.wants_reference_models() {
        let (plant, models) = prepare_cancellable(controller, scenario, None, cancel)?;
        return run_cancellable(controller, scenario, &plant, &models, seed, record, cancel);
    }
    // One run uses each model once: streamed beside the loop (model_feed.rs), bit-identical
    // to preparing them first.
    let plant = prepare_plant(controller, scenario)?;
    with_streamed_models(controller, scenario, cancel, |streamed| {
        let mut feed = Feed::Streamed(streamed);
        let (res, stopped) = run_loop(
            controller, scenario, &plant, &mut feed, seed, record, cancel,
        );
        // The loop saw the cancel flag (a stopped feed keeps its own error).
        if stopped && !feed.failed() {
            return Err(Error::Cancelled);
        }
        // A model error of any step comes first, as it does when the models are prepared.
        feed.finish()?;
        Ok(res)
    })
}

/// The stack of a batch's worker threads (bytes). A lane group of a 7-joint arm keeps its
/// kinematics, forces and RK4 stages for 8 lanes on the stack: a debug build overflowed the
/// 2 MiB default (`cargo test`, session 16); reserved, not committed, until touched.
const WORKER_STACK: usize = 16 << 20;

/// A pool of `n_threads` threads (`None`: one per core, at most `MAX_THREADS`; the
/// `RAYON_NUM_THREADS` variable is not read) owned by the caller. `n_threads` must lie in
/// `[1, MAX_THREADS]`.
pub fn thread_pool(n_threads: Option<usize>) -> Result<rayon::ThreadPool> {
    let n = match n_threads {
        Some(n) if (1..=MAX_THREADS).contains(&n) => n,
        Some(n) => {
            return Err(Error::parameter(
                "n_threads",
                format!("must lie in [1, {MAX_THREADS}], got {n}"),
            ))
        }
        None => std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(MAX_THREADS),
    };
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .stack_size(WORKER_STACK)
        .build()
        .map_err(|e| Error::parameter("n_threads", e.to_string()))
}
