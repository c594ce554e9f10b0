//! Wall-clock of `simulate` on paper_main (30,000 steps, recorded) with the stable preset
//! (`model = "reference"`): the models streamed beside the loop (what `simulate` does,
//! rust/model_feed.rs) against preparing them all first on a pool of one thread per core
//! (what it did before, and what a batch does), alternated in one run, results compared.
//!
//! `cargo run --release --example stream_bench -- [ditsmc|aditsmc|ditsmpc] [repeats]`
use ditsmpc::config::{ControllerConfig, Method};
use ditsmpc::scenario::Reference;
use ditsmpc::simulate::{prepare, run, simulate, thread_pool};
use ditsmpc::{Arm2, Controller, Scenario};
use std::time::Instant;

fn main() -> ditsmpc::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let method = Method::from_name(args.get(1).map_or("ditsmpc", String::as_str))?;
    let reps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let sc = Scenario::with_reference(
        &Reference::sin_cos(),
        r#""duration": 300.0, "torque_noise_sigma": 0.025, "settling_time": 5.0"#,
    )?;
    let c = Controller::new(Arm2::default(), ControllerConfig::stable(method))?;
    let mut streamed = Vec::new();
    let mut prepared = Vec::new();
    for _ in 0..reps {
        let t0 = Instant::now();
        let a = simulate(&c, &sc, 0, true)?;
        streamed.push(t0.elapsed().as_secs_f64() * 1e3);
        let t0 = Instant::now();
        let (plant, models) = prepare(&c, &sc, &thread_pool(None)?)?;
        let b = run(&c, &sc, &plant, &models, 0, true);
        prepared.push(t0.elapsed().as_secs_f64() * 1e3);
        assert_eq!(a, b);
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        (v[v.len() / 2], v[0])
    };
    let (sm, smin) = med(&mut streamed);
    let (pm, pmin) = med(&mut prepared);
    println!(
        "{}: streamed median {sm:.2} ms (min {smin:.2}), prepared median {pm:.2} ms (min {pmin:.2}), ratio of medians {:.3}",
        method.name(),
        sm / pm
    );
    Ok(())
}
