//! A fixed amount of work for an instruction-count profile (valgrind's callgrind counts
//! instructions deterministically, unlike timers on a shared machine). See BENCHMARKS.md.
//!
//! Run: `CARGO_PROFILE_RELEASE_DEBUG=line-tables-only cargo build --release --example loop_profile`
//! then `valgrind --tool=callgrind target/release/examples/loop_profile <work> <law> [n]` with
//! `<work>` one of
//! - `prepare`: the 3,001 models along 30 s of paper_main's reference (`model = "reference"`),
//! - `run_fixed`, `run_reference`, `run_measured`: one closed-loop run of 3,000 steps,
//! - `step_fixed`, `step_reference`, `step_measured`: `[n]` (default 100,000)
//!   `Controller::step` calls on recorded inputs (the recording itself costs the same for
//!   every `n`: per call = the difference between two `n`, divided),
//! - `panda_step_measured`: `[n]` re-linearized steps of the 7-DOF Panda on the inputs of
//!   `benches/serial.rs` (a smooth motion about the ready pose),
//!
//! and `<law>` one of `ditsmc`, `aditsmc`, `ditsmpc` (the stable preset; `fixed` at `q0 = 0`).
//! The environment variable `DITSMPC_ESTIMATOR` (default `delay`) picks the estimator.
//! `callgrind_annotate` then splits the count by function.

use ditsmpc::config::{ControllerConfig, Method, ModelMode};
use ditsmpc::scenario::{Reference, Scenario};
use ditsmpc::simulate::{prepare, run, thread_pool};
use ditsmpc::{simulate, Arm2, Controller, State};
use nalgebra::Vector2;
use std::hint::black_box;

/// paper_main (python/ditsmpc/scenarios.py), `duration` seconds long.
fn paper_main(duration: f64) -> ditsmpc::Result<Scenario> {
    Scenario::with_reference(
        &Reference::sin_cos(),
        &format!(r#""duration": {duration}, "torque_noise_sigma": 0.025, "settling_time": 5.0"#),
    )
}

fn controller(method: Method, model: ModelMode) -> ditsmpc::Result<Controller<Arm2, 2>> {
    let mut c = ControllerConfig::stable(method);
    if let Ok(name) = std::env::var("DITSMPC_ESTIMATOR") {
        c = c.with_overrides(&[("estimator".into(), serde_json::Value::String(name))])?;
    }
    c.shared.model = model;
    c.shared.q0 = (model == ModelMode::Fixed).then(|| vec![0.0, 0.0]);
    Controller::new(Arm2::default(), c)
}

fn main() -> ditsmpc::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let work = args.get(1).map_or("run_fixed", String::as_str);
    let method = Method::from_name(args.get(2).map_or("ditsmpc", String::as_str))?;
    let sc = paper_main(30.0)?;
    let closed_loop = |model: ModelMode| -> ditsmpc::Result<()> {
        let c = controller(method, model)?;
        let (plant, models) = prepare(&c, &sc, &thread_pool(None)?)?;
        let res = run(&c, &sc, &plant, &models, 0, false);
        println!("{}: {}", work, res.message);
        black_box(res);
        Ok(())
    };
    let steps = |model: ModelMode| -> ditsmpc::Result<()> {
        let res = simulate(
            &controller(method, ModelMode::Reference)?,
            &paper_main(10.24)?,
            0,
            true,
        )?;
        let Some(t) = res.trajectory else {
            return Ok(());
        };
        let inputs: Vec<_> = (0..1024)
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
            .collect();
        let n = args.get(3).and_then(|n| n.parse().ok()).unwrap_or(100_000);
        let mut c = controller(method, model)?;
        for k in 0..n {
            let (s, r, rn) = &inputs[k % inputs.len()];
            black_box(c.step(black_box(s), black_box(r), black_box(rn))?);
        }
        println!("{work}: {} steps", c.memory().steps);
        Ok(())
    };
    let panda_steps = || -> ditsmpc::Result<()> {
        use nalgebra::SVector;
        let arm = ditsmpc::serial::robots::panda()?.try_into_static::<7>()?;
        let mut config = ControllerConfig::stable(method);
        config.shared.model = ModelMode::Measured;
        let mut c = Controller::new(arm, config)?;
        let q0 = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
        let at = |t: f64, lag: f64| {
            State::new(
                SVector::<f64, 7>::from_fn(|i, _| q0[i] + 0.2 * (t + i as f64 + lag).sin()),
                SVector::<f64, 7>::from_fn(|i, _| 0.2 * (t + i as f64 + lag).cos()),
            )
        };
        let n = args.get(3).and_then(|n| n.parse().ok()).unwrap_or(1000);
        for k in 0..n {
            let t = (k % 256) as f64 * 0.01;
            black_box(c.step(&at(t, 0.01).full(), &at(t, 0.0), &at(t + 0.01, 0.0))?);
        }
        println!("{work}: {} steps", c.memory().steps);
        Ok(())
    };
    match work {
        "panda_step_measured" => panda_steps()?,
        "prepare" => {
            let (_, models) = prepare(
                &controller(method, ModelMode::Reference)?,
                &sc,
                &thread_pool(None)?,
            )?;
            println!("prepare: {} models", models.map_or(0, |m| m.len()));
        }
        "run_reference" => closed_loop(ModelMode::Reference)?,
        "run_measured" => closed_loop(ModelMode::Measured)?,
        "step_fixed" => steps(ModelMode::Fixed)?,
        "step_measured" => steps(ModelMode::Measured)?,
        "step_reference" => steps(ModelMode::Reference)?,
        _ => closed_loop(ModelMode::Fixed)?,
    }
    Ok(())
}
