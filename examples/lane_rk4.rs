//! Feasibility probe for issue 18 (docs/SIMD.md): one RK4 step (`Ts` = 0.01 s, one substep) of
//! the paper's 2-DOF arm for four (AVX2) or eight (AVX-512) seeds at once, with the lane
//! kernel's `sin_cos`, against the library's scalar `Plant::step` (glibc `sin`/`cos`). Prints
//! nanoseconds per seed-step and the ratios; no result of the library depends on it.
//!
//! The lane arm below restates `Arm2::acceleration` (rust/plant/arm2.rs) over `Lane`: a probe
//! of what lanes can gain, not a second plant (the lane loop will make the plant itself
//! generic). It is checked against the library's arm on the first steps.
//!
//! Usage: cargo run --release --example lane_rk4 [steps]

use std::hint::black_box;
use std::time::Instant;

use ditsmpc::lanes::{run_on, trig::sin_cos, Lane, LaneTask, Path};
use ditsmpc::plant::Plant;
use ditsmpc::Arm2;
use nalgebra::{SMatrix, Vector2};

const TS: f64 = 0.01;

/// `[q1, q2, q1', q2']` of every lane.
type LaneState<L> = [L; 4];

/// `q''` of `Arm2` (eqs. 83-85) per lane: the operations of `Arm2::acceleration` in its order.
#[inline(always)]
fn acceleration<L: Lane>(a: &Arm2, s: &LaneState<L>, tau: &[L; 2]) -> [L; 2] {
    let sp = L::splat;
    let (q1, q2, d1, d2) = (s[0], s[1], s[2], s[3]);
    let (s2, c2) = sin_cos(q2);
    let (_, c1) = sin_cos(q1);
    let (_, c12) = sin_cos(q1 + q2);
    // C q' with C = [[-bs q2', -bs (q1' + q2')], [bs q1', 0]], bs = q02 sin q2.
    let bs = sp(a.q02) * s2;
    let cdq = [
        -bs * d2 * d1 + -(bs * (d1 + d2)) * d2,
        bs * d1 * d1 + sp(0.0) * d2,
    ];
    let g = [
        sp(a.g1 * a.g) * c1 + sp(a.g2 * a.g) * c12,
        sp(a.g2 * a.g) * c12,
    ];
    let rhs = [tau[0] - cdq[0] - g[0], tau[1] - cdq[1] - g[1]];
    let m11 = sp(a.v) + sp(a.q01) + sp(2.0) * sp(a.q02) * c2;
    let m12 = sp(a.q01) + sp(a.q02) * c2;
    let m22 = sp(a.q01);
    let det = m11 * m22 - m12 * m12;
    [
        (m22 * rhs[0] - m12 * rhs[1]) / det,
        (m11 * rhs[1] - m12 * rhs[0]) / det,
    ]
}

/// `s'` of the arm (no closure: a closure is not `#[inline(always)]`, and one left out of line
/// takes every vector operation out of the AVX2 function, which halved the lane path's speed).
#[inline(always)]
fn derivative<L: Lane>(a: &Arm2, x: &LaneState<L>, tau: &[L; 2]) -> LaneState<L> {
    let q = acceleration(a, x, tau);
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
fn rk4<L: Lane>(a: &Arm2, s: &LaneState<L>, tau: &[L; 2], h: f64) -> LaneState<L> {
    let k1 = derivative(a, s, tau);
    let k2 = derivative(a, &axpy(s, &k1, 0.5 * h), tau);
    let k3 = derivative(a, &axpy(s, &k2, 0.5 * h), tau);
    let k4 = derivative(a, &axpy(s, &k3, h), tau);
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
struct Run {
    per_lane: usize,
}

impl LaneTask for Run {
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
            s = rk4(&arm, black_box(&s), &tau, TS);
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

/// The probe's arm against the library's: one seed, 500 steps, on every path.
fn check() {
    let (_, lib) = library(500, 1);
    for path in Path::ALL {
        let (_, lanes) = run_on(path, Run { per_lane: 500 });
        let err = (0..4)
            .map(|j| (lanes[0][j] - lib[j]).abs())
            .fold(0.0, f64::max);
        let scale = lib.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(
            err <= 1e-12 * scale,
            "{path:?}: {err:e} off the library's arm"
        );
    }
}

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2_000_000);
    let per = |t: f64| t / steps as f64 * 1e9;
    let ns = |t: f64| t * 1e9;
    check();
    println!(
        "uptime: {}",
        std::fs::read_to_string("/proc/loadavg")
            .unwrap_or_default()
            .trim()
    );
    for pass in 1..=3 {
        let lib = per(library(steps, 4).0);
        let (scalar, _) = run_on(
            Path::Scalar,
            Run {
                per_lane: steps / 4,
            },
        );
        let mut line = format!(
            "pass {pass}: library Plant::step {lib:.1} ns, scalar twin {:.1} ns",
            ns(scalar)
        );
        for path in Path::VECTOR.into_iter().filter(|p| p.available()) {
            let (t, _) = run_on(
                path,
                Run {
                    per_lane: steps / path.lanes(),
                },
            );
            line += &format!(
                ", {} {} lanes {:.1} ns per seed-step (library / it = {:.2})",
                path.name(),
                path.lanes(),
                ns(t),
                lib / ns(t)
            );
        }
        println!("{line}");
    }
}
