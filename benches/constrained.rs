//! Constrained DITSMPC (docs/CONSTRAINTS.md), criterion medians:
//!
//! - `constrained_step/*`: one `Controller::step` of DITSMPC on the 2-DOF arm (stable preset, one
//!   fixed model at `q0 = 0`, `N = Nc = 10`: 20 decision variables) fed a recorded run on a
//!   fast reference where the limits bind (`tau_max = [250, 95]`, `dtau_max = [2, 2]`), for
//!   the unconstrained law with clipping and for the QP with each solver;
//! - `qp/*`: the QP stage alone on 1,000 random instances (2 joints, `N = Nc = 10`, `CB` new
//!   each call, so `H^-1` is recomputed every time), cycled.
//!
//! Run: `cargo bench --bench constrained`. The latency distribution over 10^6 calls and the
//! Clarabel ratio: `cargo run --release --example qp_latency`.

use criterion::{criterion_group, criterion_main, Criterion};
use ditsmpc::config::{ControllerConfig, Method, ModelMode};
use ditsmpc::control::law::QpSolver;
use ditsmpc::qp::random::Instance;
use ditsmpc::scenario::{Reference, Scenario, Sinusoid};
use ditsmpc::{simulate, Arm2, Controller, FullState, State};
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Duration;

/// `q_r = [sin 2t, cos 2t]`, 20 s, paper_main's noise.
fn fast() -> Scenario {
    let term = |phase| {
        vec![Sinusoid {
            amplitude: 1.0,
            omega: 2.0,
            phase,
        }]
    };
    let reference = Reference::Sinusoids {
        offset: vec![],
        terms: vec![term(0.0), term(std::f64::consts::FRAC_PI_2)],
    };
    Scenario::with_reference(
        &reference,
        r#""duration": 20.0, "torque_noise_sigma": 0.025"#,
    )
    .expect("scenario")
}

fn controller(constrained: bool, solver: QpSolver) -> Controller<Arm2, 2> {
    let mut c = ControllerConfig::stable(Method::Ditsmpc);
    c.shared.model = ModelMode::Fixed;
    c.shared.q0 = Some(vec![0.0, 0.0]);
    c.shared.tau_max = Some(vec![250.0, 95.0]);
    c.shared.dtau_max = Some(vec![2.0, 2.0]);
    if let ditsmpc::config::LawConfig::Ditsmpc(p) = &mut c.law {
        p.constrained = constrained;
        p.solver = solver;
    }
    Controller::new(Arm2::default(), c).expect("controller")
}

fn recorded() -> Vec<(FullState<2, 2>, State<2>, State<2>)> {
    let sc = fast();
    let res = simulate(&controller(true, QpSolver::ActiveSet), &sc, 0, true).expect("run");
    assert!(res.success, "{}", res.message);
    let t = res.trajectory.expect("trajectory");
    let active = t.active.iter().filter(|&&a| a > 0).count();
    eprintln!(
        "recorded run: {} of {} steps with an active bound",
        active,
        t.active.len()
    );
    (0..t.active.len())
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

fn bench_step(c: &mut Criterion) {
    let inputs = recorded();
    let mut g = c.benchmark_group("constrained_step");
    for (name, constrained, solver) in [
        ("clipping", false, QpSolver::ActiveSet),
        ("active_set", true, QpSolver::ActiveSet),
        ("clarabel", true, QpSolver::Clarabel),
    ] {
        let mut ctrl = controller(constrained, solver);
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                let (s, r, rn) = &inputs[k % inputs.len()];
                k += 1;
                if k % inputs.len() == 0 {
                    ctrl.reset();
                }
                black_box(ctrl.step(black_box(s), r, rn).expect("step"))
            })
        });
    }
    g.finish();
}

fn bench_qp(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let instances: Vec<_> = (0..1000)
        .map(|_| {
            let i = Instance::<2>::random_sized(&mut rng, 10, 10);
            let raw = i.raw().expect("raw");
            (i, raw)
        })
        .collect();
    let mut g = c.benchmark_group("qp");
    for (name, solver) in [
        ("active_set", QpSolver::ActiveSet),
        ("clarabel", QpSolver::Clarabel),
    ] {
        let mut stage = instances[0].0.stage(solver);
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                let (inst, raw) = &instances[k % instances.len()];
                k += 1;
                black_box(inst.solve(&mut stage, raw).expect("solve"))
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench_step, bench_qp
}
criterion_main!(benches);
