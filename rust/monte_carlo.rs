//! Many seeds of one (controller, scenario) in parallel with rayon. Row `k` equals
//! `simulate(.., seeds[k])` whatever the thread count: each seed has its own random stream
//! (`rng_for_seed`), the models along the reference are computed once and shared, and only the
//! per-seed summaries are kept (memory in the number of seeds, not seeds x steps).

use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::OnceLock;

use std::any::Any;

use crate::control::Controller;
use crate::error::{Error, Result};
use crate::lane_loop::{lane_models, LaneModels, LaneRun, LaneTrack};
use crate::lanes::{run_on, Path};
use crate::linear::{Dims, Discretize};
use crate::plant::{Arm2, LaneArm, Plant};
use crate::scenario::Scenario;
use crate::serial::SerialArm;
use crate::simulate::{
    prepare_cancellable, run_cancellable, thread_pool, ReferenceModels, RunResult,
};

/// Largest thread count accepted: rows do not depend on it, and asking the system for
/// millions of threads would only exhaust it.
pub const MAX_THREADS: usize = 1024;

/// Shared flags between a batch and whoever watches it: seeds done, a stop request, and the
/// path the batch took (set once it is chosen: `Some(path)` for seeds in lanes, `None` for one
/// seed at a time).
#[derive(Debug, Default)]
pub struct BatchControl {
    pub done: AtomicUsize,
    pub cancel: AtomicBool,
    pub path: OnceLock<Option<Path>>,
}

/// Runs every seed on `n_threads` threads (`None`: one per core); with `record`, each row keeps
/// its time series (memory then grows with seeds x steps). Stops early with `Error::Cancelled`
/// once `control.cancel` is set (checked between seeds, or groups of seeds in lanes, and inside
/// each run, every few thousand steps); a seed that diverges is reported in its row, never as an error of the batch. The
/// batch's work (seeds x `Scenario::work`) is checked against `MAX_BATCH_WORK` first.
pub fn monte_carlo<P: Plant<N, K> + 'static, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    seeds: &[u64],
    n_threads: Option<usize>,
    record: bool,
    control: &BatchControl,
) -> Result<Vec<RunResult>>
where
    Dims<N, K>: Discretize<N, K>,
{
    monte_carlo_on(
        controller,
        scenario,
        seeds,
        n_threads,
        record,
        control,
        default_lanes(),
    )
}

/// The lane path `monte_carlo` takes where the lane loop covers a batch: the widest the CPU
/// has (AVX-512, AVX2, SSE2 on every x86-64 CPU; one seed at a time elsewhere). Since the
/// surface's `pow` is the lane kernel's (session 15), eight AVX-512 lanes are faster than four
/// AVX2 ones (59-62 against 82-87 ns per seed-step, BENCHMARKS.md, "Seeds in lanes (issue 18),
/// session 15"); AVX2's groups of eight in two registers (session 19) have not been compared
/// with AVX-512 on one machine. `monte_carlo_on` runs any path.
pub fn default_lanes() -> Option<Path> {
    [Path::Avx512, Path::Avx2, Path::Sse2]
        .into_iter()
        .find(|p| p.available())
}

/// [`monte_carlo`] with the seeds in the lanes of `lanes` where the lane loop covers the batch
/// (lane_loop.rs: the 2-DOF arm, a controller with a lane plan, models fixed or along the
/// reference, no recording, friction or plant change), one seed at a time otherwise or with
/// `lanes = None`. The rows are the same bits on every path.
pub fn monte_carlo_on<P: Plant<N, K> + 'static, const N: usize, const K: usize>(
    controller: &Controller<P, N, K>,
    scenario: &Scenario,
    seeds: &[u64],
    n_threads: Option<usize>,
    record: bool,
    control: &BatchControl,
    lanes: Option<Path>,
) -> Result<Vec<RunResult>>
where
    Dims<N, K>: Discretize<N, K>,
{
    scenario.validate(N, Some(N * K))?;
    scenario.check_batch_work(seeds.len())?;
    let pool = thread_pool(n_threads)?;
    let (plant, models) = prepare_cancellable(controller, scenario, Some(&pool), &control.cancel)?;
    // Lanes only when every thread gets a full group: with fewer seeds, groups of 4 or 8 on fewer
    // threads are slower than one seed per thread.
    // A path the CPU cannot run is its scalar twin (the same bits), and is reported as such.
    let lanes = lanes
        .map(|p| if p.available() { p } else { Path::Scalar })
        .filter(|p| seeds.len() >= p.lanes() * pool.current_num_threads());
    // One seed on the scalar loop, counted once done.
    let one = |&seed: &u64| -> Result<RunResult> {
        if control.cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        let r = run_cancellable(
            controller,
            scenario,
            &plant,
            &models,
            seed,
            record,
            &control.cancel,
        )?;
        control.done.fetch_add(1, Ordering::Relaxed);
        Ok(r)
    };
    if let Some(path) = lanes {
        let batch = Batch {
            controller,
            scenario,
            plant: &plant,
            models: &models,
            seeds,
            record,
            pool: &pool,
            control,
        };
        if let Some(rows) = batch.in_lanes(path) {
            let rows = rows?;
            // A seed whose controller refused a step in its lane: its row from the scalar
            // loop, which reports the refusal (it has the error's message).
            let rerun = |(seed, row): (&u64, Option<RunResult>)| row.map_or_else(|| one(seed), Ok);
            return pool.install(|| seeds.par_iter().zip(rows).map(rerun).collect());
        }
    }
    let _ = control.path.set(None);
    pool.install(|| seeds.par_iter().with_min_len(1).map(one).collect())
}

/// A batch of `monte_carlo_on`, prepared: what the lane loop needs to take it.
struct Batch<'a, P, const N: usize, const K: usize> {
    controller: &'a Controller<P, N, K>,
    scenario: &'a Scenario,
    plant: &'a P,
    models: &'a ReferenceModels<N, K>,
    seeds: &'a [u64],
    record: bool,
    pool: &'a rayon::ThreadPool,
    control: &'a BatchControl,
}

impl<P: Plant<N, K> + 'static, const N: usize, const K: usize> Batch<'_, P, N, K> {
    /// Every seed's row from the lane loop on `path` (`None` rows: refused in a lane), or
    /// `None` if the lane loop does not cover the batch. The arms with a lane form
    /// (`LaneArm`), one line each.
    fn in_lanes(&self, path: Path) -> Option<Result<Vec<Option<RunResult>>>> {
        self.on_arm::<Arm2, 2>(path)
            .or_else(|| self.on_arm::<SerialArm<N>, N>(path))
    }

    /// [`in_lanes`](Self::in_lanes) if the plant is an `A`.
    fn on_arm<A: LaneArm<M> + 'static, const M: usize>(
        &self,
        path: Path,
    ) -> Option<Result<Vec<Option<RunResult>>>> {
        let c = (self.controller as &dyn Any).downcast_ref::<Controller<A, M, 2>>()?;
        let plant = (self.plant as &dyn Any).downcast_ref::<A>()?;
        let models = (self.models as &dyn Any).downcast_ref::<ReferenceModels<M, 2>>()?;
        let reference = models.as_deref().map(Vec::as_slice);
        let lane_models = lane_models(c, self.scenario, reference, self.record)?;
        let _ = self.control.path.set(Some(path));
        Some(in_lanes(
            c,
            self.scenario,
            plant,
            lane_models,
            self.seeds,
            path,
            self.pool,
            self.control,
        ))
    }
}

/// The lane loop over `seeds`, `path`'s lane count at a time, on `pool`.
#[allow(clippy::too_many_arguments)]
fn in_lanes<A: LaneArm<N>, const N: usize>(
    controller: &Controller<A, N>,
    scenario: &Scenario,
    plant: &A,
    models: LaneModels<'_, N>,
    seeds: &[u64],
    path: Path,
    pool: &rayon::ThreadPool,
    control: &BatchControl,
) -> Result<Vec<Option<RunResult>>> {
    let width = if path.available() { path.lanes() } else { 1 };
    let track = LaneTrack::new(scenario, &control.cancel)?;
    let group = |chunk: &[u64]| -> Result<Vec<Option<RunResult>>> {
        if control.cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        let task = LaneRun {
            controller,
            scenario,
            plant,
            models,
            track: &track,
            seeds: chunk,
            cancel: &control.cancel,
        };
        let (rows, cancelled) = run_on(path, task);
        if cancelled {
            return Err(Error::Cancelled);
        }
        control.done.fetch_add(
            rows.iter().filter(|r| r.is_some()).count(),
            Ordering::Relaxed,
        );
        Ok(rows)
    };
    let groups: Vec<Vec<Option<RunResult>>> = pool.install(|| {
        seeds
            .par_chunks(width)
            .with_min_len(1)
            .map(group)
            .collect::<Result<_>>()
    })?;
    Ok(groups.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{ControllerConfig, Method};
    use crate::scenario::Reference;
    use crate::{simulate, Arm2};

    fn scenario() -> Scenario {
        let reference: Reference = serde_json::from_str(
            r#"{"kind": "sinusoids", "terms": [[{"amplitude": 1.0, "omega": 0.05}], [{"amplitude": 1.0, "omega": 0.05, "phase": 1.5707963267948966}]]}"#,
        )
        .unwrap();
        Scenario::from_json(&format!(
            r#"{{"reference": {}, "duration": 3.0, "torque_noise_sigma": 1.0}}"#,
            serde_json::to_string(&reference).unwrap()
        ))
        .unwrap()
    }

    /// Every path (one seed at a time, and the lane loop on the scalar twin, AVX2 and AVX-512
    /// where the CPU has them) gives each seed's `simulate` row bit for bit: the laws with a
    /// lane form on models along the reference and on a fixed model, and the computed-torque
    /// law (no model; clipped by a `tau_max`), with sensor and torque noise, a true plant
    /// heavier than the controller's, and with a bound that some seeds leave (their rows end
    /// there, at different steps, their neighbours' do not). The lane loop's own rows are
    /// compared too (so the test fails if a batch silently ran one seed at a time).
    #[test]
    fn every_path_gives_each_seeds_simulate_row() {
        let set = |key: &str, value: serde_json::Value| (key.to_string(), value);
        let fixed = [
            set("model", serde_json::Value::String("fixed".into())),
            set("q0", serde_json::json!([0.0, 0.0])),
        ];
        let configs = [
            ControllerConfig::stable(Method::Ditsmc),
            ControllerConfig::stable(Method::Aditsmc),
            ControllerConfig::stable(Method::Ditsmpc),
            ControllerConfig::stable(Method::Ditsmpc)
                .with_overrides(&fixed)
                .unwrap(),
            ControllerConfig::stable(Method::Ctc),
            ControllerConfig::stable(Method::Ctc)
                .with_overrides(&[set("tau_max", serde_json::json!([40.0, 8.0]))])
                .unwrap(),
        ];
        let noisy = |bound: f64| {
            let mut sc = scenario();
            sc.sensor_noise_q = 1e-3;
            sc.sensor_noise_dq = 1e-2;
            sc.torque_noise_sigma = 5.0;
            sc.divergence_bound = bound;
            sc.settling_time = 1.0;
            sc.plant_scale.insert("q01".into(), 1.1);
            sc.substeps = 2;
            // The shared track's disturbances (lane_loop::LaneTrack): constant and sinusoidal.
            sc.constant_disturbance = Some(vec![0.5, -0.25]);
            sc.sinusoidal_disturbances = vec![crate::scenario::SinusoidalDisturbance {
                joint: 1,
                amplitude: 2.0,
                omega: 3.0,
                phase: 0.1,
            }];
            sc
        };
        let paths: Vec<Option<Path>> = [None, Some(Path::Scalar)]
            .into_iter()
            .chain(
                crate::lanes::testing::vector_paths_here("monte_carlo")
                    .into_iter()
                    .map(Some),
            )
            .collect();
        let seeds: Vec<u64> = (0..19).map(|k| k * 11 + 3).collect();
        let mut diverged = 0;
        for config in &configs {
            let c = Controller::new(Arm2::default(), config.clone()).unwrap();
            for sc in [noisy(1e6), noisy(2.2)] {
                let (plant, models) =
                    prepare_cancellable(&c, &sc, None, &AtomicBool::new(false)).unwrap();
                let lane_models = lane_models(&c, &sc, models.as_deref().map(Vec::as_slice), false)
                    .expect("the lane loop covers the batch");
                let expected: Vec<String> = seeds
                    .iter()
                    .map(|&seed| format!("{:?}", simulate(&c, &sc, seed, false).unwrap()))
                    .collect();
                // The lane loop itself: every row from it (none handed to the scalar path).
                let pool = thread_pool(Some(2)).unwrap();
                for &path in paths.iter().flatten() {
                    let rows = in_lanes(
                        &c,
                        &sc,
                        &plant,
                        lane_models,
                        &seeds,
                        path,
                        &pool,
                        &BatchControl::default(),
                    )
                    .unwrap();
                    let got: Vec<String> = rows
                        .iter()
                        .map(|r| format!("{:?}", r.as_ref().expect("a lane row")))
                        .collect();
                    assert_eq!(
                        got,
                        expected,
                        "lane loop, {:?} on {path:?}",
                        config.law.method()
                    );
                }
                diverged += expected
                    .iter()
                    .filter(|r| r.contains("success: false"))
                    .count();
                for &path in &paths {
                    let control = BatchControl::default();
                    let rows =
                        monte_carlo_on(&c, &sc, &seeds, Some(2), false, &control, path).unwrap();
                    let got: Vec<String> = rows.iter().map(|r| format!("{r:?}")).collect();
                    assert_eq!(got, expected, "{:?} on {path:?}", config.law.method());
                    // The path taken is reported: lanes when every thread gets a full group.
                    let taken = path
                        .map(|p| if p.available() { p } else { Path::Scalar })
                        .filter(|p| seeds.len() >= p.lanes() * 2);
                    assert_eq!(control.path.get(), Some(&taken), "{path:?}");
                }
            }
        }
        assert!(
            diverged > 5 && diverged < 4 * seeds.len(),
            "{diverged} of the runs with the tight bound diverged"
        );
    }

    /// Each seed's `simulate` row, by its full `Debug` text, is its row from the lane loop
    /// itself on every path (every row from a lane: none handed to the scalar path) and from
    /// `monte_carlo_on`, which reports the lane path. Returns how many rows succeeded and
    /// how many diverged.
    fn rows_are_simulates<P: Plant<N, 2> + 'static, const N: usize>(
        c: &Controller<P, N>,
        sc: &Scenario,
        seeds: &[u64],
    ) -> (usize, usize)
    where
        Dims<N, 2>: Discretize<N, 2>,
    {
        let expected: Vec<String> = seeds
            .iter()
            .map(|&seed| format!("{:?}", crate::simulate(c, sc, seed, false).unwrap()))
            .collect();
        let (plant, models) = prepare_cancellable(c, sc, None, &AtomicBool::new(false)).unwrap();
        let pool = thread_pool(Some(1)).unwrap();
        let paths = [Path::Scalar]
            .into_iter()
            .chain(crate::lanes::testing::vector_paths_here("serial batch"));
        for path in paths {
            let control = BatchControl::default();
            let batch = Batch {
                controller: c,
                scenario: sc,
                plant: &plant,
                models: &models,
                seeds,
                record: false,
                pool: &pool,
                control: &control,
            };
            let rows = batch.in_lanes(path).expect("the lane loop covers it");
            let got: Vec<String> = rows
                .unwrap()
                .iter()
                .map(|r| format!("{:?}", r.as_ref().expect("a lane row")))
                .collect();
            let law = c.config().law.method();
            assert_eq!(got, expected, "lane loop, {law:?} on {path:?}");
            for path in [None, Some(path)] {
                let control = BatchControl::default();
                let rows = monte_carlo_on(c, sc, seeds, Some(1), false, &control, path).unwrap();
                let got: Vec<String> = rows.iter().map(|r| format!("{r:?}")).collect();
                assert_eq!(got, expected, "{law:?} on {path:?}");
                assert_eq!(control.path.get(), Some(&path), "the path taken");
            }
        }
        let count = |s: &str| expected.iter().filter(|r| r.contains(s)).count();
        (count("success: true"), count("diverged at step"))
    }

    /// Serial arms take the lane loop (`SerialArm<N>: LaneArm<N>`): every path gives each
    /// seed's `simulate` row bit for bit for the Panda (bare, and with friction and armature)
    /// and a 3-joint planar arm, under every law with a lane form (DITSMC, ADITSMC and DITSMPC
    /// on models along the reference and on a fixed model, and the computed-torque law), with
    /// sensor and torque noise, a true plant 10 % heavier, and, in a second scenario, a bound
    /// that some seeds leave inside their lane groups.
    #[test]
    fn serial_arms_in_lanes_give_each_seeds_simulate_row() {
        use crate::scenario::{Reference, Sinusoid};
        use crate::serial::{robots, SerialChain};
        fn batch<const N: usize>(chain: SerialChain, offset: [f64; N]) -> (usize, usize)
        where
            Dims<N, 2>: Discretize<N, 2>,
        {
            let arm = chain.try_into_static::<N>().unwrap();
            let reference = Reference::Sinusoids {
                offset: offset.to_vec(),
                terms: (0..N)
                    .map(|i| {
                        vec![Sinusoid {
                            amplitude: 0.2,
                            omega: 0.5 + 0.1 * i as f64,
                            phase: 0.3 * i as f64,
                        }]
                    })
                    .collect(),
            };
            let mut sc = Scenario::from_json(&format!(
                r#"{{"reference": {}, "duration": 0.5, "torque_noise_sigma": 0.5, "settling_time": 0.2}}"#,
                serde_json::to_string(&reference).unwrap()
            ))
            .unwrap();
            sc.sensor_noise_q = 1e-4;
            sc.plant_scale.insert("mass".into(), 1.1);
            // A bound some seeds leave: the reference swings 0.2 rad about the offset.
            let mut tight = sc.clone();
            tight.torque_noise_sigma = 20.0;
            tight.divergence_bound = offset.iter().fold(0.0, |m: f64, v| m.max(v.abs())) + 0.35;
            let fixed = [
                ("model".to_string(), serde_json::json!("fixed")),
                ("q0".to_string(), serde_json::json!(offset.to_vec())),
            ];
            let mut configs = vec![ControllerConfig::stable(Method::Ctc)];
            for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
                configs.push(ControllerConfig::stable(method));
                configs.push(
                    ControllerConfig::stable(method)
                        .with_overrides(&fixed)
                        .unwrap(),
                );
            }
            let seeds: Vec<u64> = (0..9).collect();
            let mut counts = (0, 0);
            for config in configs {
                let c = Controller::new(arm.clone(), config).unwrap();
                for sc in [&sc, &tight] {
                    let (ok, gone) = rows_are_simulates(&c, sc, &seeds);
                    counts = (counts.0 + ok, counts.1 + gone);
                }
            }
            counts
        }
        let home = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
        let mut rough = robots::panda().unwrap();
        for (k, l) in rough.links.iter_mut().enumerate() {
            l.armature = 0.1 * (k + 1) as f64;
            l.viscous = 0.5;
            l.coulomb = 0.3;
        }
        let runs = [
            batch::<7>(robots::panda().unwrap(), home),
            batch::<7>(rough, home),
            batch::<3>(robots::planar(3).unwrap(), [0.3, -0.2, 0.4]),
        ];
        // Of 3 arms x 7 controllers x 2 scenarios x 9 seeds = 378 rows: most of the loose
        // scenario's track to the end, some of the tight one's diverge inside lane groups.
        let (ok, gone) = runs.iter().fold((0, 0), |a, r| (a.0 + r.0, a.1 + r.1));
        assert!(ok > 150, "{ok} of 378 rows tracked to the end ({runs:?})");
        assert!(
            gone > 10 && gone < 189,
            "{gone} of 378 rows diverged ({runs:?})"
        );
    }

    /// A batch the lane loop does not cover (`model = "measured"`) runs one seed at a time
    /// and says so, whatever path is asked for.
    #[test]
    fn an_uncovered_batch_reports_one_seed_at_a_time() {
        let taken = |model| {
            let mut config = ControllerConfig::stable(Method::Ditsmpc);
            config.shared.model = model;
            let c = Controller::new(Arm2::default(), config).unwrap();
            let seeds: Vec<u64> = (0..16).collect();
            let control = BatchControl::default();
            let lanes = Some(Path::Sse2);
            monte_carlo_on(&c, &scenario(), &seeds, Some(1), false, &control, lanes).unwrap();
            control.path.get().copied()
        };
        use crate::config::ModelMode;
        assert_eq!(taken(ModelMode::Measured), Some(None));
        // (A CPU without SSE2, not x86-64, runs and reports the scalar twin.)
        let sse2 = Some(if Path::Sse2.available() {
            Path::Sse2
        } else {
            Path::Scalar
        });
        assert_eq!(taken(ModelMode::Reference), Some(sse2));
    }

    #[test]
    fn rows_equal_single_runs_for_any_thread_count() {
        let c =
            Controller::new(Arm2::default(), ControllerConfig::stable(Method::Ditsmpc)).unwrap();
        let sc = scenario();
        // 20 seeds: lanes on one and on two threads, with a group that is not full.
        let seeds: Vec<u64> = (0..20).map(|k| k * 7 + 1).collect();
        let one = monte_carlo(&c, &sc, &seeds, Some(1), false, &BatchControl::default()).unwrap();
        let two = monte_carlo(&c, &sc, &seeds, Some(2), false, &BatchControl::default()).unwrap();
        assert_eq!(one, two);
        for row in &one {
            let single = simulate(&c, &sc, row.seed, false).unwrap();
            assert_eq!(single.metrics, row.metrics);
            assert!(row.estimate_error.is_finite());
            assert_eq!(
                single.estimate_error.to_bits(),
                row.estimate_error.to_bits()
            );
        }
        let recorded = monte_carlo(
            &c,
            &sc,
            &seeds[..2],
            Some(2),
            true,
            &BatchControl::default(),
        )
        .unwrap();
        assert_eq!(
            recorded[1].trajectory,
            simulate(&c, &sc, seeds[1], true).unwrap().trajectory
        );
    }

    #[test]
    fn cancellation_stops_a_run_inside_and_an_unset_flag_changes_nothing() {
        use crate::simulate::{prepare_cancellable, run, run_cancellable};
        let c =
            Controller::new(Arm2::default(), ControllerConfig::stable(Method::Ditsmpc)).unwrap();
        let sc = Scenario {
            duration: 100.0, // 10,000 steps: checked at 4096 and 8192
            ..scenario()
        };
        let flag = AtomicBool::new(false);
        let (plant, models) = prepare_cancellable(&c, &sc, None, &flag).unwrap();
        let full = run_cancellable(&c, &sc, &plant, &models, 7, true, &flag).unwrap();
        assert_eq!(full, run(&c, &sc, &plant, &models, 7, true));
        flag.store(true, Ordering::Relaxed);
        assert_eq!(
            run_cancellable(&c, &sc, &plant, &models, 7, true, &flag),
            Err(Error::Cancelled)
        );
        assert_eq!(
            prepare_cancellable(&c, &sc, None, &flag).map(|_| ()),
            Err(Error::Cancelled)
        );
        // Shorter than one check interval: nothing to stop.
        let short = Scenario {
            duration: 40.0,
            ..scenario()
        };
        let (plant, models) =
            prepare_cancellable(&c, &short, None, &AtomicBool::new(false)).unwrap();
        assert!(run_cancellable(&c, &short, &plant, &models, 7, false, &flag).is_ok());
    }

    #[test]
    fn work_is_bounded_per_run_and_per_batch() {
        let sc = scenario(); // 300 steps x 1 substep x (2 terms + 1)
        assert_eq!(sc.work(), 900.0);
        let mut heavy = Scenario {
            duration: 3333.33,
            substeps: 1000,
            ..scenario()
        };
        assert_eq!(heavy.work(), 999_999_000.0);
        assert!(heavy.validate(2, Some(4)).is_ok());
        assert!(heavy.check_batch_work(1000).is_ok());
        let c = Controller::new(Arm2::default(), ControllerConfig::stable(Method::Ditsmc)).unwrap();
        let err = monte_carlo(
            &c,
            &heavy,
            &[0; 1001],
            Some(1),
            false,
            &BatchControl::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.starts_with("seeds: 1001 seeds x 1.000e9 work units"),
            "{err}"
        );
        heavy.duration = 3333.34;
        let err = heavy.validate(2, Some(4)).unwrap_err().to_string();
        assert!(
            err.starts_with("scenario: ") && err.contains("1.000e9 work units"),
            "{err}"
        );
    }

    #[test]
    fn cancellation_stops_the_batch() {
        let c =
            Controller::new(Arm2::default(), ControllerConfig::stable(Method::Aditsmc)).unwrap();
        let control = BatchControl::default();
        control.cancel.store(true, Ordering::Relaxed);
        let err = monte_carlo(&c, &scenario(), &[1, 2, 3], Some(1), false, &control).unwrap_err();
        assert_eq!(err, Error::Cancelled);
    }
}
