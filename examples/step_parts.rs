//! The per-seed parts of a closed-loop step that the lane loop of issue 18 cannot share between
//! seeds, timed one by one on one core (docs/SIMD.md, "A budget of the lane loop"): the two
//! torque-noise draws (ChaCha8 and `StandardNormal`, per seed and in order, for bit identity),
//! the surface's two `|e|^alpha` by libm's `powf` and by the lane kernel's scalar twin, and one
//! reference sample (shared by the seeds of a lane group). Prints nanoseconds per closed-loop
//! step, three passes.
//!
//! Usage: cargo run --release --example step_parts [steps]

use std::hint::black_box;
use std::time::Instant;

use ditsmpc::lanes::pow::pow_positive;
use ditsmpc::scenario::Reference;
use ditsmpc::simulate::rng_for_seed;
use ditsmpc::Scenario;
use rand::distr::Distribution;
use rand_distr::StandardNormal;

/// The stable preset's `alpha` (Table 1: 15/21).
const ALPHA: f64 = 5.0 / 7.0;

/// Nanoseconds per iteration of `body` over `n` iterations.
fn per_step(n: usize, mut body: impl FnMut(usize) -> f64) -> (f64, f64) {
    let t0 = Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        acc += body(k);
    }
    (t0.elapsed().as_secs_f64() / n as f64 * 1e9, acc)
}

/// Two error-like magnitudes of step `k` (the surface's `|e|` of both joints).
fn errors(k: usize) -> (f64, f64) {
    let x = black_box((k % 1000) as f64 * 1e-4 + 1e-7);
    (x, 0.7 * x)
}

fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(3_000_000);
    let sc = Scenario::with_reference(
        &Reference::sin_cos(),
        r#""duration": 300.0, "torque_noise_sigma": 0.025"#,
    )
    .expect("paper_main");
    for pass in 1..=3 {
        let mut rng = rng_for_seed(3);
        let (normals, a) = per_step(n, |_| {
            let x: f64 = StandardNormal.sample(&mut rng);
            let y: f64 = StandardNormal.sample(&mut rng);
            black_box(x) + black_box(y)
        });
        let (libm, b) = per_step(n, |k| {
            let (x, y) = errors(k);
            x.powf(ALPHA) + y.powf(ALPHA)
        });
        let (kernel, c) = per_step(n, |k| {
            let (x, y) = errors(k);
            pow_positive(x, ALPHA) + pow_positive(y, ALPHA)
        });
        let (reference, d) = per_step(n, |k| {
            let r = sc.reference_at::<2>(black_box(k % 30_000));
            r.q[0] + r.dq[1]
        });
        println!(
            "pass {pass}: two normals {normals:.1} ns, two powf {libm:.1} ns, two kernel pow \
             (scalar twin) {kernel:.1} ns, one reference sample {reference:.1} ns ({:e})",
            a + b + c + d
        );
    }
}
