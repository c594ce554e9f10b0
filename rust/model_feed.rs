//! Where the closed loop takes each step's linear model from (`model = "reference"`).
//!
//! A batch (`monte_carlo`) prepares the models along the reference once and shares them
//! between seeds (`&[PreparedModel]`). A single run (`simulate`) uses each model once, so
//! there it streams them instead: chunks computed in order by a producer thread and, while
//! its next chunk is still under way, by the loop's own thread, beside the loop. The models and the loop's arithmetic are the same
//! either way (every model is a pure function of its reference sample), so a streamed run is
//! bit-identical to a prepared one; only the wall-clock time (the two overlap) and the
//! memory (a few chunks instead of every model) differ.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Condvar, Mutex, MutexGuard};

use crate::control::Controller;
use crate::error::{Error, Result};
use crate::linear::{Dims, Discretize, PreparedModel};
use crate::plant::Plant;
use crate::scenario::Scenario;

/// Models per streamed chunk: the loop waits for the first one (about 0.1 ms on the 2-DOF
/// arm), and a chunk's hand-over costs one lock.
const STREAM_CHUNK: usize = 256;
/// Chunks computed ahead of the loop at most (bounds the memory of a streamed run).
const STREAM_AHEAD: usize = 8;

/// What the loop gets for step `k`.
pub enum Fed<'a, const N: usize, const K: usize> {
    /// The step's model.
    Model(&'a PreparedModel<N, K>),
    /// No model for this mode: the controller makes its own.
    Own,
    /// The feed failed (a model error or a cancellation): the loop stops; the feed keeps the
    /// error (`StreamedModels::finish`).
    Stopped,
}

/// Where the loop takes each step's model from. One type rather than a trait, so that the
/// closed loop is compiled once: with two instances of it the compiler stopped inlining the
/// plant's step into either, about 90 instructions more per 2-DOF step (callgrind).
pub enum Feed<'s, 'a, const N: usize, const K: usize> {
    /// No models along the reference: the controller makes its own.
    Own,
    /// Prepared for a batch and shared by its seeds.
    Shared(&'s [PreparedModel<N, K>]),
    /// Streamed beside a single run.
    Streamed(StreamedModels<'s, 'a, PreparedModel<N, K>>),
}

impl<const N: usize, const K: usize> Feed<'_, '_, N, K> {
    /// The models of `prepare` (`None`: the controller makes its own).
    pub fn prepared(models: Option<&[PreparedModel<N, K>]>) -> Feed<'_, '_, N, K> {
        models.map_or(Feed::Own, Feed::Shared)
    }

    /// The model of step `k` (asked for in order).
    #[inline(always)]
    pub fn model(&mut self, k: usize) -> Fed<'_, N, K> {
        match self {
            Feed::Own => Fed::Own,
            Feed::Shared(m) => Fed::Model(&m[k]),
            Feed::Streamed(s) => s.model(k),
        }
    }

    /// Whether a stream failed (the loop then saw `Fed::Stopped`).
    pub fn failed(&self) -> bool {
        matches!(self, Feed::Streamed(s) if s.failed())
    }

    /// After the loop: a stream's first error (`StreamedModels::finish`).
    pub fn finish(self) -> Result<()> {
        match self {
            Feed::Streamed(s) => s.finish(),
            _ => Ok(()),
        }
    }
}

/// The chunks of a stream, shared by the producer thread and the loop's thread.
struct Chunks<T> {
    /// The lowest chunk nobody has started (chunks are started in order).
    next: usize,
    /// The chunk the loop needs next; nothing is started `STREAM_AHEAD` chunks beyond it.
    wanted: usize,
    /// Finished chunks not yet taken by the loop.
    done: BTreeMap<usize, Result<Vec<T>>>,
    /// Set when the loop is gone or a chunk failed: nothing new is started.
    stop: bool,
}

/// Work shared between the producer thread and the loop: a chunk is computed by whichever
/// of them takes it first, so that the loop, when its next chunk is still being computed,
/// computes a later one instead of waiting.
struct Stream<'a, T> {
    chunks: Mutex<Chunks<T>>,
    changed: Condvar,
    n_chunks: usize,
    /// Computes chunk `c` (its models in order; the first failing step's error).
    make: &'a (dyn Fn(usize) -> Result<Vec<T>> + Sync),
}

impl<T> Stream<'_, T> {
    /// The state, also after a panic elsewhere (the state is consistent between statements).
    fn lock(&self) -> MutexGuard<'_, Chunks<T>> {
        self.chunks.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Computes chunk `c` outside the lock and files it (a panic becomes the chunk's error,
    /// so that nobody waits for it forever).
    fn compute(&self, c: usize) {
        let chunk = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (self.make)(c)))
            .unwrap_or_else(|_| {
                Err(Error::model(
                    "reference",
                    format!("internal error: the models of chunk {c} panicked"),
                ))
            });
        let mut st = self.lock();
        if chunk.is_err() {
            st.stop = true;
        }
        st.done.insert(c, chunk);
        self.changed.notify_all();
    }

    /// The producer thread: starts the next chunk while there is room ahead of the loop.
    fn produce(&self) {
        let mut st = self.lock();
        loop {
            if st.stop || st.next >= self.n_chunks {
                return;
            }
            if st.next >= st.wanted + STREAM_AHEAD {
                st = self.changed.wait(st).unwrap_or_else(|e| e.into_inner());
                continue;
            }
            let c = st.next;
            st.next += 1;
            drop(st);
            self.compute(c);
            st = self.lock();
        }
    }

    /// Chunk `c` for the loop: taken when finished; computed here when nobody has started
    /// it; otherwise a later chunk is computed here meanwhile (or, with none left to start,
    /// the loop waits).
    fn take(&self, c: usize) -> Result<Vec<T>> {
        let mut st = self.lock();
        st.wanted = c;
        self.changed.notify_all();
        loop {
            if let Some(chunk) = st.done.remove(&c) {
                return chunk;
            }
            if st.next <= c || (!st.stop && st.next < self.n_chunks.min(c + STREAM_AHEAD)) {
                let own = st.next.max(c);
                st.next = own + 1;
                drop(st);
                self.compute(own);
                st = self.lock();
                continue;
            }
            st = self.changed.wait(st).unwrap_or_else(|e| e.into_inner());
        }
    }

    fn stop(&self) {
        self.lock().stop = true;
        self.changed.notify_all();
    }
}

/// The loop's end of a streamed run: the chunk in use and the shared stream.
pub struct StreamedModels<'s, 'a, T> {
    stream: &'s Stream<'a, T>,
    chunk: Vec<T>,
    /// The step of `chunk[0]`.
    first: usize,
    error: Option<Error>,
}

impl<const N: usize, const K: usize> StreamedModels<'_, '_, PreparedModel<N, K>> {
    #[inline(always)]
    fn model(&mut self, k: usize) -> Fed<'_, N, K> {
        if k >= self.first + self.chunk.len() && !self.next_chunk(k) {
            return Fed::Stopped;
        }
        Fed::Model(&self.chunk[k - self.first])
    }
}

impl<T> StreamedModels<'_, '_, T> {
    /// Takes the chunk holding step `k` (the loop asks for every step in order); false when
    /// the stream failed.
    #[cold]
    fn next_chunk(&mut self, k: usize) -> bool {
        if self.error.is_some() {
            return false;
        }
        let c = k / STREAM_CHUNK;
        match self.stream.take(c) {
            Ok(chunk) => {
                self.first = c * STREAM_CHUNK;
                self.chunk = chunk;
                k < self.first + self.chunk.len()
            }
            Err(err) => {
                self.chunk = Vec::new();
                self.error = Some(err);
                false
            }
        }
    }

    /// Whether the stream failed (the loop then saw `Fed::Stopped`).
    pub fn failed(&self) -> bool {
        self.error.is_some()
    }

    /// After the loop: the first error of the stream, if any, looking through the models the
    /// loop did not reach (a run that stopped early, diverged or refused, reports a model error
    /// of a later step exactly as a prepared run, which finds it before starting).
    pub fn finish(mut self) -> Result<()> {
        if let Some(err) = self.error.take() {
            return Err(err);
        }
        let from = match self.chunk.is_empty() {
            true => self.first / STREAM_CHUNK,
            false => self.first / STREAM_CHUNK + 1,
        };
        for c in from..self.stream.n_chunks {
            self.stream.take(c)?;
        }
        Ok(())
    }
}

/// Runs `body` with a stream of the models along `scenario`'s reference for `controller`:
/// chunks computed in order by one scoped producer thread and, when it would otherwise wait,
/// by the loop's own thread. Production stops at the first error, when `cancel` is set, or
/// when `body` returns.
pub fn with_streamed_models<P: Plant<N, K>, const N: usize, const K: usize, R>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    cancel: &AtomicBool,
    body: impl FnOnce(StreamedModels<'_, '_, PreparedModel<N, K>>) -> R,
) -> R
where
    Dims<N, K>: Discretize<N, K>,
{
    let n = scenario.n_steps();
    let make = |c: usize| -> Result<Vec<PreparedModel<N, K>>> {
        (c * STREAM_CHUNK..((c + 1) * STREAM_CHUNK).min(n))
            .map(|k| model_at_step(controller, scenario, k, cancel))
            .collect()
    };
    let stream = Stream {
        chunks: Mutex::new(Chunks {
            next: 0,
            wanted: 0,
            done: BTreeMap::new(),
            stop: false,
        }),
        changed: Condvar::new(),
        n_chunks: n.div_ceil(STREAM_CHUNK),
        make: &make,
    };
    std::thread::scope(|scope| {
        scope.spawn(|| stream.produce());
        // Stops the producer however `body` ends (a panic included), so the scope can join it.
        let _stop = StopOnDrop(&stream);
        body(StreamedModels {
            stream: &stream,
            chunk: Vec::new(),
            first: 0,
            error: None,
        })
    })
}

/// Calls `Stream::stop` when dropped.
struct StopOnDrop<'s, 'a, T>(&'s Stream<'a, T>);

impl<T> Drop for StopOnDrop<'_, '_, T> {
    fn drop(&mut self) {
        self.0.stop();
    }
}

/// The model along the reference at step `k`, its error naming the step; `Error::Cancelled`
/// once `cancel` is set (checked before each model, by `prepare` and by a stream alike).
pub fn model_at_step<P: Plant<N, K>, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    k: usize,
    cancel: &AtomicBool,
) -> Result<PreparedModel<N, K>>
where
    Dims<N, K>: Discretize<N, K>,
{
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    controller
        .reference_model(&scenario.reference_at::<N>(k).q)
        .map_err(|e| match e {
            Error::Parameter { name, message } => Error::parameter(
                "reference",
                format!("no usable linear model at step {k} ({name}: {message})"),
            ),
            Error::Model { name, message } => {
                Error::model(name, format!("at reference step {k}: {message}"))
            }
            other => other,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ControllerConfig, Method};
    use crate::simulate::{prepare, run, simulate, simulate_cancellable, thread_pool};
    use crate::Arm2;

    /// A configuration whose `CB` is worse conditioned than anywhere along `scenario`'s
    /// reference (checked in `controller`).
    const BAD: [f64; 2] = [0.0, 0.0];

    /// 30 s of sampled `[sin 0.05 t, cos 0.05 t + 0.5]` at `Ts = 0.01` (3,000 steps: 12
    /// chunks), with sample `bad` (if any) moved to `BAD`, and torque noise `sigma`.
    fn scenario(bad: Option<usize>, sigma: f64) -> Scenario {
        let n = 3001;
        let t = |k: usize| 0.05 * 0.01 * k as f64;
        let mut q: Vec<Vec<f64>> = (0..n).map(|k| vec![t(k).sin(), t(k).cos() + 0.5]).collect();
        let dq: Vec<Vec<f64>> = (0..n)
            .map(|k| vec![0.05 * t(k).cos(), -0.05 * t(k).sin()])
            .collect();
        if let Some(k) = bad {
            q[k] = BAD.to_vec();
        }
        let reference = serde_json::json!({"kind": "sampled", "q": q, "dq": dq});
        Scenario::from_json(
            &serde_json::json!({"reference": reference, "duration": 30.0, "torque_noise_sigma": sigma})
                .to_string(),
        )
        .unwrap()
    }

    /// The stable preset with `max_condition` between the worst condition number of `CB`
    /// along the reference and the one at `BAD`, so that only `BAD` has no usable model.
    fn controller(method: Method) -> Controller<Arm2, 2> {
        let plain = Controller::new(Arm2::default(), ControllerConfig::stable(method)).unwrap();
        let sc = scenario(None, 0.0);
        let condition = |q: &nalgebra::Vector2<f64>| plain.reference_model(q).unwrap().condition;
        let along = (0..=sc.n_steps())
            .map(|k| condition(&sc.reference_at::<2>(k).q))
            .fold(0.0, f64::max);
        let bad = condition(&nalgebra::Vector2::from(BAD));
        assert!(
            bad > 1.01 * along,
            "CB at BAD: {bad}, along the reference: {along}"
        );
        let mut config = ControllerConfig::stable(method);
        config.shared.max_condition = (bad * along).sqrt();
        Controller::new(Arm2::default(), config).unwrap()
    }

    /// What a prepared run gives (the models first, on a pool of two threads).
    fn prepared(
        c: &Controller<Arm2, 2>,
        sc: &Scenario,
        seed: u64,
        record: bool,
    ) -> Result<crate::RunResult> {
        let (plant, models) = prepare(c, sc, &thread_pool(Some(2))?)?;
        Ok(run(c, sc, &plant, &models, seed, record))
    }

    #[test]
    fn a_streamed_run_equals_a_prepared_run_bit_for_bit() {
        let sc = scenario(None, 0.025);
        for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
            let c = controller(method);
            assert!(c.wants_reference_models());
            for record in [false, true] {
                let streamed = simulate(&c, &sc, 11, record).unwrap();
                assert!(streamed.success, "{}", streamed.message);
                assert_eq!(streamed, prepared(&c, &sc, 11, record).unwrap());
                assert_eq!(
                    streamed.estimate_error.to_bits(),
                    prepared(&c, &sc, 11, record)
                        .unwrap()
                        .estimate_error
                        .to_bits()
                );
            }
        }
    }

    #[test]
    fn runs_of_any_length_around_the_chunk_size_are_the_prepared_ones() {
        let c = controller(Method::Ditsmpc);
        for steps in [
            1,
            STREAM_CHUNK - 1,
            STREAM_CHUNK,
            STREAM_CHUNK + 1,
            9 * STREAM_CHUNK + 1,
        ] {
            let mut sc = scenario(None, 0.025);
            sc.duration = steps as f64 * 0.01;
            assert_eq!(sc.n_steps(), steps);
            let streamed = simulate(&c, &sc, 5, true).unwrap();
            assert_eq!(streamed.metrics.steps, steps);
            assert_eq!(streamed, prepared(&c, &sc, 5, true).unwrap());
        }
    }

    #[test]
    fn a_model_error_beyond_the_first_chunks_is_the_prepared_runs_error() {
        let c = controller(Method::Ditsmpc);
        for bad in [0, 1000, 2999] {
            let sc = scenario(Some(bad), 0.025);
            let expected = prepared(&c, &sc, 3, false).unwrap_err();
            assert!(
                expected.to_string().contains(&format!("step {bad}")),
                "{expected}"
            );
            assert_eq!(simulate(&c, &sc, 3, false).unwrap_err(), expected);
        }
    }

    #[test]
    fn a_run_that_diverges_early_still_reports_a_later_model_error() {
        let c = controller(Method::Ditsmc);
        // Without the bad sample, this noise ends the run within the first chunk.
        let diverging = simulate(&c, &scenario(None, 1e7), 3, false).unwrap();
        assert!(!diverging.success);
        assert!(
            diverging.failed_step.unwrap() < STREAM_CHUNK,
            "{}",
            diverging.message
        );
        let sc = scenario(Some(2000), 1e7);
        let expected = prepared(&c, &sc, 3, false).unwrap_err();
        assert_eq!(simulate(&c, &sc, 3, false).unwrap_err(), expected);
    }

    #[test]
    fn a_loop_that_panics_stops_the_producer_instead_of_hanging() {
        let c = controller(Method::Ditsmc);
        let sc = scenario(None, 0.025); // 12 chunks: the producer would wait for room ahead
        let flag = AtomicBool::new(false);
        let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            with_streamed_models(&c, &sc, &flag, |_feed| -> () { panic!("the loop failed") })
        }));
        assert!(out.is_err());
    }

    #[test]
    fn a_cancelled_streamed_run_is_cancelled() {
        let c = controller(Method::Ditsmpc);
        let flag = AtomicBool::new(true);
        assert_eq!(
            simulate_cancellable(&c, &scenario(None, 0.025), 3, false, &flag),
            Err(Error::Cancelled)
        );
    }
}
