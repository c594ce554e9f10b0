//! Latency of the constrained DITSMPC QP (docs/CONSTRAINTS.md): `[calls]` (default 10^6) solves
//! of random instances (2 joints, `N = Nc = 10`, 20 variables, `CB` new each call so `H^-1`
//! is recomputed every time, `qp::random`), each timed alone. Prints p50, p99, p99.9 and max,
//! the iterations, the cost per iteration, the worst-case bound `setup + cap x per iteration`,
//! and Clarabel on the first `[clarabel_calls]` (default 10^4) of the same instances with the
//! ratio of medians.
//!
//! Run: `cargo run --release --example qp_latency [calls] [clarabel_calls]`.

use std::hint::black_box;
use std::time::Instant;

use ditsmpc::control::law::QpSolver;
use ditsmpc::qp::active_set::iteration_cap;
use ditsmpc::qp::random::Instance;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn quantile(sorted: &[f64], q: f64) -> f64 {
    let k = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[k]
}

fn main() -> ditsmpc::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let calls: usize = args
        .get(1)
        .and_then(|v| v.parse().ok())
        .unwrap_or(1_000_000);
    let clarabel_calls: usize = args
        .get(2)
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
        .min(calls);
    // A pool of instances generated up front (the generator is not timed), cycled.
    let pool = calls.min(100_000);
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let instances: Vec<_> = (0..pool)
        .map(|_| {
            let i = Instance::<2>::random_sized(&mut rng, 10, 10);
            let raw = i.raw()?;
            Ok((i, raw))
        })
        .collect::<ditsmpc::Result<_>>()?;
    let mut stage = instances[0].0.stage(QpSolver::ActiveSet);
    let m = stage.variables();
    let mut times = Vec::with_capacity(calls);
    let mut iterations = Vec::with_capacity(calls);
    let mut capped = 0usize;
    for k in 0..calls {
        let (inst, raw) = &instances[k % pool];
        let t0 = Instant::now();
        let out = inst.solve(&mut stage, raw)?;
        let dt = t0.elapsed().as_secs_f64();
        black_box(out);
        times.push(dt);
        iterations.push(stage.report().iterations);
        capped += usize::from(stage.report().status == "iteration_cap");
    }
    // Setup (factor, gradient, rows, feasibility of the unconstrained moves): the calls without
    // iteration. Cost per iteration: per call with iterations, (time - setup p50) / iterations.
    let mut setup: Vec<f64> = times
        .iter()
        .zip(&iterations)
        .filter(|(_, &i)| i == 0)
        .map(|(t, _)| *t)
        .collect();
    setup.sort_by(f64::total_cmp);
    let setup_p50 = if setup.is_empty() {
        0.0
    } else {
        quantile(&setup, 0.5)
    };
    let mut per_iter: Vec<f64> = times
        .iter()
        .zip(&iterations)
        .filter(|(_, &i)| i > 0)
        .map(|(t, &i)| (t - setup_p50).max(0.0) / i as f64)
        .collect();
    per_iter.sort_by(f64::total_cmp);
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let us = 1e6;
    let max_iter = iterations.iter().copied().max().unwrap_or(0);
    let mean_iter = iterations.iter().sum::<usize>() as f64 / calls as f64;
    let cap = iteration_cap(m);
    // Iterations of the calls that reached the optimum (the cut ones stop at the cap).
    let mut solved: Vec<usize> = iterations.iter().copied().filter(|&i| i < cap).collect();
    solved.sort_unstable();
    println!("active set, {calls} calls, 2 joints, N = Nc = 10 ({m} variables), H^-1 recomputed each call");
    println!(
        "  p50 {:.3} us  p99 {:.3} us  p99.9 {:.3} us  max {:.3} us",
        quantile(&sorted, 0.5) * us,
        quantile(&sorted, 0.99) * us,
        quantile(&sorted, 0.999) * us,
        sorted[sorted.len() - 1] * us
    );
    println!(
        "  iterations: mean {mean_iter:.2}, max {max_iter}, cap {cap}; calls without iteration: {}; calls cut by the cap (feasible, not optimal): {capped}",
        setup.len()
    );
    if !solved.is_empty() {
        let q = |f: f64| solved[((solved.len() - 1) as f64 * f).round() as usize];
        println!(
            "  iterations of the calls below the cap: p50 {}, p99 {}, p99.9 {}, max {}",
            q(0.5),
            q(0.99),
            q(0.999),
            solved[solved.len() - 1]
        );
    }
    if !per_iter.is_empty() {
        let setup_p999 = if setup.is_empty() {
            0.0
        } else {
            quantile(&setup, 0.999)
        };
        let it_p50 = quantile(&per_iter, 0.5);
        let it_p999 = quantile(&per_iter, 0.999);
        println!(
            "  setup p50 {:.3} us, p99.9 {:.3} us; per iteration p50 {:.3} us, p99.9 {:.3} us",
            setup_p50 * us,
            setup_p999 * us,
            it_p50 * us,
            it_p999 * us
        );
        println!(
            "  worst-case bound: setup p99.9 + cap x per-iteration p99.9 = {:.3} + {cap} x {:.3} = {:.3} us (max measured {:.3} us)",
            setup_p999 * us,
            it_p999 * us,
            (setup_p999 + cap as f64 * it_p999) * us,
            sorted[sorted.len() - 1] * us
        );
    }
    // Clarabel on the same instances.
    let mut reference = instances[0].0.stage(QpSolver::Clarabel);
    let mut ct = Vec::with_capacity(clarabel_calls);
    for (inst, raw) in instances.iter().cycle().take(clarabel_calls) {
        let t0 = Instant::now();
        let out = inst.solve(&mut reference, raw)?;
        ct.push(t0.elapsed().as_secs_f64());
        black_box(out);
    }
    ct.sort_by(f64::total_cmp);
    let mut same: Vec<f64> = times[..clarabel_calls].to_vec();
    same.sort_by(f64::total_cmp);
    println!(
        "clarabel, the first {clarabel_calls} instances: p50 {:.3} us  p99 {:.3} us  max {:.3} us",
        quantile(&ct, 0.5) * us,
        quantile(&ct, 0.99) * us,
        ct[ct.len() - 1] * us
    );
    println!(
        "ratio of medians on these instances (clarabel / active set): {:.1}",
        quantile(&ct, 0.5) / quantile(&same, 0.5)
    );
    Ok(())
}
