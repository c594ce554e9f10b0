//! Seeds in lanes against one seed at a time (issue 18), in one run on one thread:
//! `cargo run --release --example monte_carlo_lanes [seeds] [duration_s] [threads]` runs
//! `monte_carlo_on` of paper_main (stable preset, torque noise) on every path this CPU has, on
//! `threads` threads (default 1), and prints the wall time per seed-step and the ratio to the
//! one-seed-at-a-time path measured in the same round (rows are the same bits on every path: the tests in rust/monte_carlo.rs).
//! A fourth argument, a path's name or `none` (one seed at a time), runs only that path, once,
//! for DITSMPC: for a profiler (`valgrind --tool=callgrind`).

use ditsmpc::config::{ControllerConfig, Method};
use ditsmpc::lanes::Path;
use ditsmpc::monte_carlo::{monte_carlo_on, BatchControl};
use ditsmpc::scenario::{Reference, Scenario};
use ditsmpc::{Arm2, Controller};
use std::time::Instant;

fn main() -> ditsmpc::Result<()> {
    let mut args = std::env::args().skip(1);
    let n_seeds: u64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(400);
    let duration: f64 = args.next().and_then(|a| a.parse().ok()).unwrap_or(10.0);
    let threads: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(1);
    // An optional path name (`scalar`, `sse2`, `avx2`, `avx512`, `none`): run only that one,
    // one round, one law (DITSMPC), for a profiler.
    let only: Option<Option<Path>> = match args.next() {
        None => None,
        Some(a) if a == "none" => Some(None),
        Some(a) => Some(Some(Path::from_name(&a).ok_or_else(|| {
            ditsmpc::Error::parameter("path", format!("unknown path {a:?}"))
        })?)),
    };
    let sc = Scenario::with_reference(
        &Reference::sin_cos(),
        &format!(r#""duration": {duration}, "torque_noise_sigma": 0.025, "settling_time": 5.0"#),
    )?;
    let seeds: Vec<u64> = (0..n_seeds).collect();
    let steps = (seeds.len() * sc.n_steps()) as f64;
    let paths = [
        None,
        Some(Path::Scalar),
        Some(Path::Sse2),
        Some(Path::Avx2),
        Some(Path::Avx512),
    ];
    let (methods, rounds) = match only {
        Some(_) => (&[Method::Ditsmpc][..], 1),
        None => (&[Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc][..], 3),
    };
    for &method in methods {
        let c = Controller::new(Arm2::default(), ControllerConfig::stable(method))?;
        for round in 0..rounds {
            let mut base = f64::NAN;
            for path in paths {
                if path.is_some_and(|p| !p.available()) || only.is_some_and(|o| o != path) {
                    continue;
                }
                let t = Instant::now();
                let rows = monte_carlo_on(
                    &c,
                    &sc,
                    &seeds,
                    Some(threads),
                    false,
                    &BatchControl::default(),
                    path,
                )?;
                let ns = t.elapsed().as_secs_f64() / steps * 1e9;
                if path.is_none() {
                    base = ns;
                }
                let name = path.map_or("one seed at a time", |p| p.name());
                let ok = rows.iter().filter(|r| r.success).count();
                println!(
                    "{:8} round {round} {name:20} {ns:7.1} ns per seed-step, x{:.2}, {ok} rows ok",
                    method.name(),
                    base / ns
                );
            }
        }
    }
    Ok(())
}
