//! The lane math kernels (rust/lanes/), criterion medians per call of 1024 elements (divide
//! by 1024 for ns per element; for a vector path that is per lane):
//!
//! - `sin_cos/{scalar_twin, avx2, avx512, glibc}`: `lanes::trig::sin_cos_slice` on each path
//!   the CPU has, and `f64::sin_cos` (the platform's libm) in a loop, on the same 1024 inputs
//!   (`|x| <= 10`, the closed loop's range; a fixed pseudo-random spread);
//! - `pow/{scalar_twin, avx2, avx512, glibc}`: `lanes::pow::pow_slice` with `y = 5/7` (the
//!   stable preset's `alpha`) and `f64::powf`, on 1024 `x` log-spread over `[1e-6, 1e3]`.
//!
//! Run: `cargo bench --bench lanes`; medians: `python benches/criterion_medians.py`.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use ditsmpc::lanes::{pow, trig, Path};
use std::hint::black_box;
use std::time::Duration;

const N: usize = 1024;

fn inputs(lo: f64, hi: f64, log: bool) -> Vec<f64> {
    // Weyl sequence: deterministic, no repetition pattern a branch predictor could learn.
    let g = 0.618_033_988_749_894_9;
    (0..N)
        .map(|i| {
            let u = (i as f64 * g).fract();
            if log {
                (lo.ln() + u * (hi.ln() - lo.ln())).exp()
            } else {
                lo + u * (hi - lo)
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut paths = vec![("scalar_twin", Path::Scalar)];
    for path in Path::VECTOR {
        if path.available() {
            paths.push((path.name(), path));
        } else {
            eprintln!("note: no {} on this CPU, its rows are missing", path.name());
        }
    }

    let x = inputs(-10.0, 10.0, false);
    let (mut s, mut co) = (vec![0.0; N], vec![0.0; N]);
    let mut g = c.benchmark_group("sin_cos");
    g.throughput(Throughput::Elements(N as u64));
    for (name, path) in &paths {
        g.bench_function(*name, |b| {
            b.iter(|| {
                trig::sin_cos_slice(*path, black_box(&x), &mut s, &mut co).expect("path");
                black_box((&s, &co));
            })
        });
    }
    g.bench_function("glibc", |b| {
        b.iter(|| {
            for ((v, si), ci) in black_box(&x).iter().zip(&mut s).zip(&mut co) {
                (*si, *ci) = v.sin_cos();
            }
            black_box((&s, &co));
        })
    });
    g.finish();

    let x = inputs(1e-6, 1e3, true);
    let y = 5.0 / 7.0;
    let mut g = c.benchmark_group("pow");
    g.throughput(Throughput::Elements(N as u64));
    for (name, path) in &paths {
        g.bench_function(*name, |b| {
            b.iter(|| {
                pow::pow_slice(*path, black_box(&x), y, &mut s).expect("path");
                black_box(&s);
            })
        });
    }
    g.bench_function("glibc", |b| {
        b.iter(|| {
            for (v, o) in black_box(&x).iter().zip(&mut s) {
                *o = v.powf(black_box(y));
            }
            black_box(&s);
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
