//! Feasibility probe for issue 18 (docs/SIMD.md): one RK4 step (`Ts` = 0.01 s, one substep) of
//! the paper's 2-DOF arm for four (AVX2) or eight (AVX-512) seeds at once, against the library's scalar `Plant::step` (glibc `sin`/`cos`). Prints
//! nanoseconds per seed-step and the ratios; no result of the library depends on it.
//!
//! The arm is the library's `Arm2::acceleration_lanes` (rust/plant/arm2.rs), whose `f64`
//! instance with `Libm` is the library's scalar acceleration; the RK4 around it is the probe's
//! own (the library's is over nalgebra states). Three sources of the sines and cosines: libm
//! lane by lane, the lane kernel with `cos(q1 + q2)` from a third call, and the kernel with the
//! angle sum. Each is checked against the library's arm on 500 steps (the libm scalar twin bit
//! for bit).
//!
//! Usage: cargo run --release --example lane_rk4 [steps]

use std::hint::black_box;
use std::time::Instant;

use std::marker::PhantomData;

use ditsmpc::lanes::trig::{Kernel, Libm, TrigSource};
use ditsmpc::lanes::{run_on, Lane, LaneTask, Path};
use ditsmpc::plant::Plant;
use ditsmpc::Arm2;
use nalgebra::{SMatrix, Vector2};

const TS: f64 = 0.01;

/// `[q1, q2, q1', q2']` of every lane.
type LaneState<L> = [L; 4];

/// The kernel's `sin_cos` with `cos(q1 + q2)` from a third call (the form measured before the
/// angle sum of [`Kernel`]).
struct KernelThreeCalls;

impl TrigSource for KernelThreeCalls {
    #[inline(always)]
    fn sin_cos<L: Lane>(x: L) -> (L, L) {
        Kernel::sin_cos(x)
    }
    #[inline(always)]
    fn cos_sum<L: Lane>(a: L, b: L, _sc_a: (L, L), _sc_b: (L, L)) -> L {
        Kernel::sin_cos(a + b).1
    }
}

/// `s'` of the arm: the library's own `Arm2::acceleration_lanes` (no closure: a closure is not
/// `#[inline(always)]`, and one left out of line takes every vector operation out of the AVX2
/// function, which halved the lane path's speed).
#[inline(always)]
fn derivative<L: Lane, T: TrigSource>(a: &Arm2, x: &LaneState<L>, tau: &[L; 2]) -> LaneState<L> {
    let q = a.acceleration_lanes::<L, T>([x[0], x[1]], [x[2], x[3]], *tau);
    [x[2], x[3], q[0], q[1]]
}

/// `x + c k`, lane by lane.
#[inline(always)]
fn axpy<L: Lane>(x: &LaneState<L>, k: &LaneState<L>, c: f64) -> LaneState<L> {
    let c = L::splat(c);
    [
        x[0] + k[0] * c,
        x[1] + k[1] * c,
        x[2] + k[2] * c,
        x[3] + k[3] * c,
    ]
}

#[inline(always)]
fn rk4<L: Lane, T: TrigSource>(a: &Arm2, s: &LaneState<L>, tau: &[L; 2], h: f64) -> LaneState<L> {
    let k1 = derivative::<L, T>(a, s, tau);
    let k2 = derivative::<L, T>(a, &axpy(s, &k1, 0.5 * h), tau);
    let k3 = derivative::<L, T>(a, &axpy(s, &k2, 0.5 * h), tau);
    let k4 = derivative::<L, T>(a, &axpy(s, &k3, h), tau);
    let mut x = *s;
    for i in 0..4 {
        x[i] = x[i] + (k1[i] + (k2[i] + k3[i]) * L::splat(2.0) + k4[i]) * L::splat(h / 6.0);
    }
    x
}

/// A PD torque so that the arm moves through many angles (the same law for every path).
#[inline(always)]
fn torque<L: Lane>(s: &LaneState<L>, k: usize) -> [L; 2] {
    let r = L::splat((k as f64 * TS).sin());
    [
        L::splat(-200.0) * (s[0] - r) - L::splat(30.0) * s[2],
        L::splat(-200.0) * (s[1] + r) - L::splat(30.0) * s[3],
    ]
}

/// `per_lane` steps of `LANES` seeds in lanes; returns the seconds per seed-step and every
/// lane's final state.
struct Run<T> {
    per_lane: usize,
    trig: std::marker::PhantomData<T>,
}

impl<T: TrigSource> LaneTask for Run<T> {
    type Output = (f64, Vec<[f64; 4]>);
    #[inline(always)]
    fn run<L: Lane>(self) -> Self::Output {
        let arm = Arm2::default();
        let mut s: LaneState<L> = [L::splat(0.0); 4];
        let mut init = L::splat(0.0).to_array();
        for (i, v) in init.as_mut().iter_mut().enumerate() {
            *v = 0.1 * i as f64;
        }
        s[0] = L::from_array(init);
        let t0 = Instant::now();
        for k in 0..self.per_lane {
            let tau = torque(&s, k);
            s = rk4::<L, T>(&arm, black_box(&s), &tau, TS);
        }
        let dt = t0.elapsed().as_secs_f64() / (self.per_lane * L::LANES) as f64;
        let lanes: Vec<[f64; 4]> = (0..L::LANES)
            .map(|i| std::array::from_fn(|j| s[j].to_array().as_ref()[i]))
            .collect();
        (dt, lanes)
    }
}

/// The library's scalar plant step with the same torque, one seed after another; the seconds
/// and the last seed's final state `[q1, q2, q1', q2']`.
fn library(steps: usize, lanes: usize) -> (f64, [f64; 4]) {
    let arm = Arm2::default();
    let t0 = Instant::now();
    let mut last = [0.0; 4];
    for i in 0..lanes {
        let mut s = SMatrix::<f64, 2, 2>::from_columns(&[
            Vector2::new(0.1 * i as f64, 0.0),
            Vector2::zeros(),
        ]);
        for k in 0..steps / lanes {
            let r = (k as f64 * TS).sin();
            let tau = Vector2::new(
                -200.0 * (s[(0, 0)] - r) - 30.0 * s[(0, 1)],
                -200.0 * (s[(1, 0)] + r) - 30.0 * s[(1, 1)],
            );
            s = arm.step(black_box(&s), &tau, TS, 1);
        }
        last = [s[(0, 0)], s[(1, 0)], s[(0, 1)], s[(1, 1)]];
    }
    (t0.elapsed().as_secs_f64(), last)
}

/// `Run` of `per_lane` steps with the sines and cosines from `T`.
fn run<T: TrigSource>(per_lane: usize) -> Run<T> {
    Run {
        per_lane,
        trig: PhantomData,
    }
}

/// The lane arm against the library's: one seed, 500 steps, on every path, every source. With
/// `Libm` the scalar twin is the library's own acceleration and must equal it bit for bit.
fn check() {
    check_source::<Libm>("libm", true);
    check_source::<Kernel>("kernel", false);
    check_source::<KernelThreeCalls>("kernel, three calls", false);
}

fn check_source<T: TrigSource>(name: &str, exact_scalar: bool) {
    let (_, lib) = library(500, 1);
    for path in Path::ALL {
        let (_, lanes) = run_on(path, run::<T>(500));
        let err = (0..4)
            .map(|j| (lanes[0][j] - lib[j]).abs())
            .fold(0.0, f64::max);
        let scale = lib.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let bound = if exact_scalar && path == Path::Scalar {
            0.0
        } else {
            1e-12 * scale
        };
        assert!(
            err <= bound,
            "{path:?} ({name}): {err:e} off the library's arm"
        );
    }
}

/// One pass of every available path with one source: ns per seed-step, and the library's time
/// over each.
fn pass<T: TrigSource>(steps: usize, lib: f64) -> String {
    let mut line = String::new();
    for path in Path::ALL.into_iter().filter(|p| p.available()) {
        let (t, _) = run_on(path, run::<T>(steps / path.lanes()));
        let ns = t * 1e9;
        line += &format!(
            ", {} {:.1} ns (library / it = {:.2})",
            path.name(),
            ns,
            lib / ns
        );
    }
    line
}

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2_000_000);
    check();
    println!(
        "uptime: {}",
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .trim()
    );
    for n in 1..=3 {
        let lib = library(steps, 4).0 / steps as f64 * 1e9;
        println!("pass {n}: library Plant::step {lib:.1} ns per seed-step");
        println!("  libm per lane{}", pass::<Libm>(steps, lib));
        println!(
            "  kernel, three calls{}",
            pass::<KernelThreeCalls>(steps, lib)
        );
        println!("  kernel, angle sum{}", pass::<Kernel>(steps, lib));
    }
}
