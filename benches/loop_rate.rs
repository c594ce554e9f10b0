//! Loop-rate benchmarks (criterion): one controller step per law and model mode, one closed-loop
//! step, and whole runs of `paper_main` (30,000 steps).
//!
//! Run: `cargo bench --bench loop_rate` (a group: `cargo bench --bench loop_rate -- controller_step`).
//! Figures and targets: BENCHMARKS.md.
//!
//! The controller steps are fed a recorded closed-loop trajectory (measured state and reference
//! samples, cycled), so that the sliding variable, the integral and the delay estimate take the
//! values of a real run instead of one repeated point.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use ditsmpc::config::{ControllerConfig, Method, ModelMode};
use ditsmpc::scenario::{Reference, Scenario};
use ditsmpc::simulate::{prepare, run, thread_pool};
use ditsmpc::{simulate, Arm2, Controller, FullState, State};
use nalgebra::Vector2;
use std::hint::black_box;
use std::time::Duration;

/// Every registered law (`Method::ALL`: the paper's three, then the computed-torque baseline).
const LAWS: &[Method] = Method::ALL;

/// `ditsmpc.scenarios.paper_main` (python/ditsmpc/scenarios.py, `PAPER_SIGMA` = 0.025 N m),
/// `duration` seconds long.
fn paper_main(duration: f64) -> Scenario {
    Scenario::with_reference(
        &Reference::sin_cos(),
        &format!(r#""name": "paper_main", "duration": {duration}, "Ts": 0.01, "torque_noise_sigma": 0.025, "settling_time": 5.0"#),
    )
    .expect("paper_main")
}

/// The stable preset; `fixed` replaces the model along the reference by one linearization at
/// `q0 = (0, 0)` (the fixed model that completes paper_main for every law; `q0` = the first
/// reference sample diverges: see BENCHMARKS.md).
fn config(method: Method, model: ModelMode) -> ControllerConfig {
    let mut c = ControllerConfig::stable(method);
    c.shared.model = model;
    c.shared.q0 = (model == ModelMode::Fixed).then(|| vec![0.0, 0.0]);
    c
}

fn controller(method: Method, model: ModelMode) -> Controller<Arm2, 2> {
    Controller::new(Arm2::default(), config(method, model)).expect("controller")
}

/// `(s, r, r_next)` along a recorded stable-preset run of `steps` steps.
fn recorded_inputs(method: Method, steps: usize) -> Vec<(FullState<2, 2>, State<2>, State<2>)> {
    let sc = paper_main(steps as f64 * 0.01);
    let res = simulate(&controller(method, ModelMode::Reference), &sc, 0, true).expect("simulate");
    assert!(res.success, "{}", res.message);
    let t = res.trajectory.expect("trajectory");
    (0..steps)
        .map(|k| {
            let s = State::new(
                Vector2::new(t.q[2 * k], t.q[2 * k + 1]),
                Vector2::new(t.dq[2 * k], t.dq[2 * k + 1]),
            );
            (
                s.full(),
                sc.reference_at::<2>(k),
                sc.reference_at::<2>(k + 1),
            )
        })
        .collect()
}

fn controller_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("controller_step");
    for model in [ModelMode::Fixed, ModelMode::Reference, ModelMode::Measured] {
        for &method in LAWS {
            let inputs = recorded_inputs(method, 1024);
            let mut ctrl = controller(method, model);
            let mut i = 0;
            let id = BenchmarkId::new(format!("{model:?}").to_lowercase(), method.name());
            group.bench_function(id, |b| {
                b.iter(|| {
                    let (s, r, rn) = &inputs[i];
                    // A compare, not `%`: an integer division would add ~10 ns to a ~35 ns step.
                    i += 1;
                    if i == inputs.len() {
                        i = 0;
                    }
                    black_box(ctrl.step(black_box(s), black_box(r), black_box(rn))).expect("step")
                })
            });
        }
    }
    group.finish();
}

/// One DITSMPC step per disturbance estimator (`EstimatorKind::ALL`, docs/OBSERVERS.md "Cost"),
/// on the fixed model and on `reference` (a new model every step), fed the recorded inputs.
fn estimator_step(c: &mut Criterion) {
    use ditsmpc::control::estimator::EstimatorKind;
    let mut group = c.benchmark_group("estimator_step");
    let method = Method::Ditsmpc;
    let inputs = recorded_inputs(method, 1024);
    for model in [ModelMode::Fixed, ModelMode::Reference] {
        for &kind in EstimatorKind::ALL {
            let mut config = config(method, model);
            config.shared.estimator = kind;
            let mut ctrl = Controller::new(Arm2::default(), config).expect("controller");
            let mut i = 0;
            let id = BenchmarkId::new(format!("{model:?}").to_lowercase(), kind.name());
            group.bench_function(id, |b| {
                b.iter(|| {
                    let (s, r, rn) = &inputs[i];
                    i += 1;
                    if i == inputs.len() {
                        i = 0;
                    }
                    black_box(ctrl.step(black_box(s), black_box(r), black_box(rn))).expect("step")
                })
            });
        }
    }
    group.finish();
}

/// Closed-loop steps: `run` (plant RK4 + controller + noise, no recording) over 3,000 steps of
/// paper_main, reported per step (throughput = steps). For `reference` the models along the
/// reference are prepared once, outside the timing, as `simulate` and `monte_carlo` do.
fn closed_loop_step(c: &mut Criterion) {
    let steps = 3_000;
    let sc = paper_main(steps as f64 * 0.01);
    let mut group = c.benchmark_group("closed_loop_step");
    group.throughput(Throughput::Elements(steps as u64));
    for model in [ModelMode::Fixed, ModelMode::Reference] {
        for &method in LAWS {
            let ctrl = controller(method, model);
            let (plant, models) =
                prepare(&ctrl, &sc, &thread_pool(None).expect("pool")).expect("prepare");
            let id = BenchmarkId::new(format!("{model:?}").to_lowercase(), method.name());
            group.bench_function(id, |b| {
                b.iter(|| {
                    let res = run(black_box(&ctrl), &sc, &plant, &models, 0, false);
                    assert!(res.success);
                    res.metrics
                })
            });
        }
    }
    group.finish();
}

/// Whole runs of paper_main (30,000 steps) through `simulate`: prepare (the 30,001 models along
/// the reference for `reference`) and run, with and without recording the trajectory.
fn paper_main_run(c: &mut Criterion) {
    let sc = paper_main(300.0);
    let mut group = c.benchmark_group("paper_main_run");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    for model in [ModelMode::Fixed, ModelMode::Reference] {
        for &method in LAWS {
            let ctrl = controller(method, model);
            for record in [false, true] {
                let name = format!(
                    "{}{}",
                    format!("{model:?}").to_lowercase(),
                    if record { "+record" } else { "" }
                );
                group.bench_function(BenchmarkId::new(name, method.name()), |b| {
                    b.iter(|| {
                        let res = simulate(black_box(&ctrl), &sc, 0, record).expect("simulate");
                        assert!(res.success);
                        res
                    })
                });
            }
        }
        // The models along the reference alone (what `reference` adds to a run).
        if model == ModelMode::Reference {
            let ctrl = controller(Method::Ditsmpc, model);
            let pool = thread_pool(None).expect("pool");
            group.bench_function("prepare_reference_models/ditsmpc", |b| {
                b.iter(|| prepare(black_box(&ctrl), &sc, &pool).expect("prepare"))
            });
        }
    }
    group.finish();
}

/// DITSMPC's predictive gains alone on the 2-DOF arm's `CB` sizes (stable preset: `Nh = 10`,
/// `Y = 4500`): the two-joint closed form `gains` takes, and the Cholesky route it replaced
/// (the one kept beyond two joints).
fn predictive_gains(c: &mut Criterion) {
    use ditsmpc::control::law::predictive::PredictiveHorizon;
    use nalgebra::Matrix2;
    let horizon = PredictiveHorizon::new(10, 0.975, 4500.0);
    let cbs: Vec<Matrix2<f64>> = (0..1024)
        .map(|k| {
            let t = k as f64 * 0.01;
            let off = -0.01 * t.cos();
            Matrix2::new(0.02 + 0.005 * t.sin(), off, off, 0.05 + 0.01 * t.sin())
        })
        .collect();
    let mut group = c.benchmark_group("predictive_gains");
    let mut i = 0;
    group.bench_function("closed_form_2x2", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            horizon.gains(black_box(&cbs[i]), 0.975).expect("gains")
        })
    });
    group.bench_function("cholesky_2x2", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            horizon
                .gains_cholesky(black_box(&cbs[i]), 0.975)
                .expect("gains")
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    predictive_gains,
    controller_step,
    estimator_step,
    closed_loop_step,
    paper_main_run
);
criterion_main!(benches);
