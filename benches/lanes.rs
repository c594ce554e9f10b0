//! The lane math kernels (rust/lanes/), criterion medians per call of 1024 elements (divide
//! by 1024 for ns per element; for a vector path that is per lane):
//!
//! - `sin_cos/{scalar_twin, avx2, avx512, glibc}`: `lanes::trig::sin_cos_slice` on each path
//!   the CPU has, and `f64::sin_cos` (the platform's libm) in a loop, on the same 1024 inputs
//!   (`|x| <= 10`, the closed loop's range; a fixed pseudo-random spread);
//! - `pow/{scalar_twin, avx2, avx512, glibc}`: `lanes::pow::pow_slice` with `y = 5/7` (the
//!   stable preset's `alpha`) and `f64::powf`, on 1024 `x` log-spread over `[1e-6, 1e3]`;
//! - `gather/{avx2_loads, avx2_hardware, avx512_loads, avx512_hardware}`: the table reads
//!   behind `Lane::gather_rows` (a table of the shape of the `pow` kernel's logarithm table,
//!   128 rows of 3; 1024 row numbers, 256 or 128 lane groups), by one load per lane and
//!   column and by the hardware gather (`vgatherqpd`), where the CPU has the extension: which
//!   is faster depends on the CPU (AVX2 takes the loads, AVX-512 the hardware gather;
//!   BENCHMARKS.md, session 18).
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
    gather::bench(c);
}

/// The two ways to read table rows into lanes, written here with the intrinsics (the library's
/// `Lane` types are internal). Both start, as the library's, from the row numbers in a vector
/// register (masked to the table), and each column is summed so that no read is dropped.
#[cfg(target_arch = "x86_64")]
mod gather {
    use super::{black_box, Criterion, Throughput, N};
    use std::arch::x86_64::*;

    /// The shape of the `pow` kernel's logarithm table: 128 rows of 3.
    type Table = [[f64; 3]; 128];

    #[target_feature(enable = "avx2")]
    fn avx2(table: &Table, rows: &[u64], hardware: bool) -> f64 {
        let mut acc = _mm256_setzero_pd();
        for group in rows.chunks_exact(4) {
            // SAFETY: `group` holds four `u64`.
            let row = unsafe { _mm256_loadu_si256(group.as_ptr().cast()) };
            let row = _mm256_and_si256(row, _mm256_set1_epi64x(127));
            let mut cols = [_mm256_setzero_pd(); 3];
            if hardware {
                let at = _mm256_add_epi64(_mm256_add_epi64(row, row), row);
                let base = table.as_ptr().cast::<f64>();
                for (k, col) in cols.iter_mut().enumerate() {
                    let at = _mm256_add_epi64(at, _mm256_set1_epi64x(k as i64));
                    // SAFETY: every index is `3 row + k < 384` (`row < 128`), inside `table`.
                    *col = unsafe { _mm256_i64gather_pd::<8>(base, at) };
                }
            } else {
                let mut at = [0u64; 4];
                // SAFETY: `at` holds four `u64`.
                unsafe { _mm256_storeu_si256(at.as_mut_ptr().cast(), row) };
                let r = at.map(|i| &table[i as usize]);
                for (k, col) in cols.iter_mut().enumerate() {
                    *col = _mm256_set_pd(r[3][k], r[2][k], r[1][k], r[0][k]);
                }
            }
            acc = _mm256_add_pd(acc, _mm256_add_pd(_mm256_mul_pd(cols[0], cols[1]), cols[2]));
        }
        let mut out = [0.0; 4];
        // SAFETY: `out` holds four `f64`.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), acc) };
        out.iter().sum()
    }

    #[target_feature(enable = "avx512f")]
    fn avx512(table: &Table, rows: &[u64], hardware: bool) -> f64 {
        let mut acc = _mm512_setzero_pd();
        for group in rows.chunks_exact(8) {
            // SAFETY: `group` holds eight `u64`.
            let row = unsafe { _mm512_loadu_si512(group.as_ptr().cast()) };
            let row = _mm512_and_si512(row, _mm512_set1_epi64(127));
            let mut cols = [_mm512_setzero_pd(); 3];
            if hardware {
                let at = _mm512_add_epi64(_mm512_add_epi64(row, row), row);
                let base = table.as_ptr().cast::<f64>();
                for (k, col) in cols.iter_mut().enumerate() {
                    let at = _mm512_add_epi64(at, _mm512_set1_epi64(k as i64));
                    // SAFETY: as in `avx2`.
                    *col = unsafe { _mm512_i64gather_pd::<8>(at, base) };
                }
            } else {
                let mut at = [0u64; 8];
                // SAFETY: `at` holds eight `u64`.
                unsafe { _mm512_storeu_si512(at.as_mut_ptr().cast(), row) };
                let r = at.map(|i| &table[i as usize]);
                for (k, col) in cols.iter_mut().enumerate() {
                    *col = _mm512_set_pd(
                        r[7][k], r[6][k], r[5][k], r[4][k], r[3][k], r[2][k], r[1][k], r[0][k],
                    );
                }
            }
            acc = _mm512_add_pd(acc, _mm512_add_pd(_mm512_mul_pd(cols[0], cols[1]), cols[2]));
        }
        _mm512_reduce_add_pd(acc)
    }

    pub(super) fn bench(c: &mut Criterion) {
        let table: Table = std::array::from_fn(|i| [i as f64, 1.0 / (i as f64 + 1.0), 0.5]);
        // xorshift row numbers (all 64 bits: the mask picks the row), no pattern for the
        // prefetcher or the branch predictor.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let rows: Vec<u64> = (0..N)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state
            })
            .collect();
        let mut g = c.benchmark_group("gather");
        g.throughput(Throughput::Elements(N as u64));
        if is_x86_feature_detected!("avx2") {
            // SAFETY (here and below): the CPU has AVX2 (checked above).
            let same = unsafe { avx2(&table, &rows, true) == avx2(&table, &rows, false) };
            assert!(same, "the two AVX2 forms read different rows");
            for (name, hardware) in [("avx2_loads", false), ("avx2_hardware", true)] {
                g.bench_function(name, |b| {
                    b.iter(|| black_box(unsafe { avx2(&table, black_box(&rows), hardware) }))
                });
            }
        }
        if is_x86_feature_detected!("avx512f") {
            // SAFETY (here and below): the CPU has AVX-512F (checked above).
            let same = unsafe { avx512(&table, &rows, true) == avx512(&table, &rows, false) };
            assert!(same, "the two AVX-512 forms read different rows");
            for (name, hardware) in [("avx512_loads", false), ("avx512_hardware", true)] {
                g.bench_function(name, |b| {
                    b.iter(|| black_box(unsafe { avx512(&table, black_box(&rows), hardware) }))
                });
            }
        }
        g.finish();
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod gather {
    pub(super) fn bench(_: &mut super::Criterion) {}
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
