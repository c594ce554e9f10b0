//! A fixed amount of constrained-DITSMPC work for an instruction-count profile (callgrind), the
//! workloads of `benches/constrained.rs`:
//!
//! - `step [n]`: `n` (default 20,000) `Controller::step` calls of the constrained DITSMPC
//!   (2-DOF arm, stable preset, fixed model at `q0 = 0`, `N = Nc = 10`, `tau_max = [250, 95]`,
//!   `dtau_max = [2, 2]`, shipped solver) on a recorded run of `q_r = [sin 2t, cos 2t]` where
//!   the limits bind at every step (the benchmark's `constrained_step/active_set`);
//! - `step_rolled [n]`: the same with `nominal = "rolled"` (the QP's rows on eq. 16 rolled
//!   forward, law/nominal.rs);
//! - `qp [n]`: `n` (default 20,000) solves of the random instances of `qp::random` (2 joints,
//!   `N = Nc = 10`, `H^-1` recomputed each call; the benchmark's `qp/active_set`).
//!
//! The recording costs the same for every `n`: per call = the difference between two `n`,
//! divided. Run: `CARGO_PROFILE_RELEASE_DEBUG=line-tables-only cargo build --release --example
//! qp_profile`, then `valgrind --tool=callgrind target/release/examples/qp_profile step 20000`.

use ditsmpc::config::{ControllerConfig, LawConfig, Method, ModelMode};
use ditsmpc::control::law::{Nominal, QpSolver};
use ditsmpc::qp::random::Instance;
use ditsmpc::scenario::{Reference, Scenario, Sinusoid};
use ditsmpc::{simulate, Arm2, Controller, State};
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn controller(nominal: Nominal) -> ditsmpc::Result<Controller<Arm2, 2>> {
    let mut c = ControllerConfig::stable(Method::Ditsmpc);
    c.shared.model = ModelMode::Fixed;
    c.shared.q0 = Some(vec![0.0, 0.0]);
    c.shared.tau_max = Some(vec![250.0, 95.0]);
    c.shared.dtau_max = Some(vec![2.0, 2.0]);
    if let LawConfig::Ditsmpc(p) = &mut c.law {
        p.constrained = true;
        p.solver = QpSolver::ActiveSet;
        p.nominal = nominal;
    }
    Controller::new(Arm2::default(), c)
}

fn main() -> ditsmpc::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let work = args.get(1).map_or("step", String::as_str);
    let n: usize = args.get(2).and_then(|n| n.parse().ok()).unwrap_or(20_000);
    if work == "qp" {
        let mut rng = ChaCha8Rng::seed_from_u64(2026);
        let instances = (0..1000)
            .map(|_| {
                let i = Instance::<2>::random_sized(&mut rng, 10, 10);
                let raw = i.raw()?;
                Ok((i, raw))
            })
            .collect::<ditsmpc::Result<Vec<_>>>()?;
        let mut stage = instances[0].0.stage(QpSolver::ActiveSet);
        for k in 0..n {
            let (inst, raw) = &instances[k % instances.len()];
            black_box(inst.solve(&mut stage, raw)?);
        }
        println!("qp: {n} solves");
        return Ok(());
    }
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
    let sc = Scenario::with_reference(
        &reference,
        r#""duration": 20.0, "torque_noise_sigma": 0.025"#,
    )?;
    let nominal = if work == "step_rolled" {
        Nominal::Rolled
    } else {
        Nominal::Frozen
    };
    let res = simulate(&controller(nominal)?, &sc, 0, true)?;
    let Some(t) = res.trajectory else {
        return Ok(());
    };
    let inputs: Vec<_> = (0..t.active.len())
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
    let mut c = controller(nominal)?;
    let mut iterations = 0usize;
    for k in 0..n {
        let (s, r, rn) = &inputs[k % inputs.len()];
        if k > 0 && k % inputs.len() == 0 {
            c.reset();
        }
        black_box(c.step(black_box(s), r, rn)?);
        // Read through the stage's lock: `constraint_report` clones the report.
        iterations += c
            .constrained_stage()
            .map_or(0, |q| q.lock().report().iterations);
    }
    println!("{work}: {n} steps, {iterations} solver iterations");
    Ok(())
}
