//! Rigid-body dynamics of the 7-DOF Panda: RNEA, CRBA, forward dynamics (CRBA + Cholesky), the
//! Jacobians of q'' (analytic RNEA derivatives), the RNEA derivatives analytic and by dual
//! numbers (their test reference), the Coriolis matrix; the zero-order hold of
//! its 14-state linearization, structured (rust/linear/structured.rs) and general (the
//! exponential of the 21 x 21 augmented matrix), at `Ts = 0.01` s and at `Ts = 0.001` s; and
//! the forward and inverse dynamics of 1024 Panda states in lanes on each path
//! (`serial_lanes`, `LaneArm`: divide by 1024 for the time per lane);
//! one controller step of each law re-linearized at the measured state (the stable preset with
//! `model="measured"`: Jacobians, ZOH of the 14-state model, `(CB)^-1`, the law's gains); one
//! closed-loop step (the law on a fixed model and an RK4 step of the arm).
use criterion::{criterion_group, criterion_main, Criterion};
use ditsmpc::config::{ControllerConfig, Method, ModelMode};
use ditsmpc::lanes::{run_on, Lane, LaneTask, Path, PlantTrig};
use ditsmpc::plant::{LaneArm, Plant};
use ditsmpc::serial::{robots, SerialArm};
use ditsmpc::{zoh, Controller, Dims, Discretize, FullState, State};
use nalgebra::{SMatrix, SVector};
use std::hint::black_box;

fn serial(c: &mut Criterion) {
    let arm = robots::panda().unwrap().try_into_static::<7>().unwrap();
    let q = SVector::<f64, 7>::from_column_slice(&[0.3, -0.5, 0.2, -1.8, 0.1, 1.2, 0.4]);
    let dq = SVector::<f64, 7>::from_column_slice(&[0.5, -0.2, 0.1, 0.4, -0.3, 0.2, 0.6]);
    let tau = SVector::<f64, 7>::from_column_slice(&[1.0, -20.0, 0.5, 10.0, 0.2, 1.0, 0.1]);
    let mut g = c.benchmark_group("serial_panda");
    g.bench_function("rnea", |b| {
        b.iter(|| arm.rnea(black_box(&q), black_box(&dq), black_box(&tau)))
    });
    g.bench_function("crba", |b| b.iter(|| arm.mass_matrix(black_box(&q))));
    g.bench_function("forward_dynamics", |b| {
        b.iter(|| arm.forward_dynamics(black_box(&q), black_box(&dq), black_box(&tau)))
    });
    g.bench_function("accel_jacobians", |b| {
        b.iter(|| arm.accel_jacobians(black_box(&q), black_box(&dq), black_box(&tau)))
    });
    let ddq = arm.forward_dynamics(&q, &dq, &tau).unwrap();
    g.bench_function("rnea_derivatives", |b| {
        b.iter(|| arm.rnea_derivatives(black_box(&q), black_box(&dq), black_box(&ddq)))
    });
    g.bench_function("rnea_derivatives_dual", |b| {
        b.iter(|| arm.rnea_derivatives_dual(black_box(&q), black_box(&dq), black_box(&ddq)))
    });
    g.bench_function("coriolis", |b| {
        b.iter(|| arm.coriolis(black_box(&q), black_box(&dq)))
    });
    let s = SMatrix::<f64, 7, 2>::from_columns(&[q, dq]);
    let lin = arm.linearization(&s, &tau);
    let mut al = SMatrix::<f64, 14, 14>::zeros();
    let mut bl = SMatrix::<f64, 14, 7>::zeros();
    for bi in 0..2 {
        for bj in 0..2 {
            al.fixed_view_mut::<7, 7>(bi * 7, bj * 7)
                .copy_from(&lin.a[bi][bj]);
        }
        bl.fixed_view_mut::<7, 7>(bi * 7, 0).copy_from(&lin.b[bi]);
    }
    for ts in [0.01, 0.001] {
        g.bench_function(format!("zoh_structured/Ts={ts}"), |b| {
            b.iter(|| Dims::<7, 2>::discretize(black_box(&lin), black_box(ts)))
        });
        g.bench_function(format!("zoh_general/Ts={ts}"), |b| {
            b.iter(|| zoh(black_box(&al), black_box(&bl), black_box(ts)))
        });
    }
    g.bench_function("linearize_and_zoh/Ts=0.01", |b| {
        b.iter(|| {
            Dims::<7, 2>::discretize(&arm.linearization(black_box(&s), black_box(&tau)), 0.01)
        })
    });
    g.finish();
}

/// Inputs along a smooth motion about the Panda's ready pose (the step's cost does not depend on
/// the tracking error; a moving state keeps every branch honest).
fn panda_inputs(n: usize) -> Vec<(FullState<7, 2>, State<7>, State<7>)> {
    let q0 = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let at = |t: f64, lag: f64| {
        State::new(
            SVector::<f64, 7>::from_fn(|i, _| q0[i] + 0.2 * (t + i as f64 + lag).sin()),
            SVector::<f64, 7>::from_fn(|i, _| 0.2 * (t + i as f64 + lag).cos()),
        )
    };
    (0..n)
        .map(|k| {
            let t = k as f64 * 0.01;
            (at(t, 0.01).full(), at(t, 0.0), at(t + 0.01, 0.0))
        })
        .collect()
}

fn panda_controller_step(c: &mut Criterion) {
    let arm: SerialArm<7> = robots::panda().unwrap().try_into_static::<7>().unwrap();
    let inputs = panda_inputs(256);
    let mut g = c.benchmark_group("serial_panda_controller");
    for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
        let mut config = ControllerConfig::stable(method);
        config.shared.model = ModelMode::Measured;
        let mut ctrl = Controller::new(arm.clone(), config).unwrap();
        let mut i = 0;
        g.bench_function(format!("step_measured/{}", method.name()), |b| {
            b.iter(|| {
                let (s, r, rn) = &inputs[i];
                i += 1;
                if i == inputs.len() {
                    i = 0;
                }
                black_box(ctrl.step(black_box(s), black_box(r), black_box(rn))).unwrap()
            })
        });
    }
    g.finish();
}

/// One closed-loop step on the Panda: the controller on its fixed model (made at the ready pose)
/// and one RK4 step of the arm (four forward dynamics), holding the ready pose from a start
/// 0.05 rad away on every joint; the loop restarts (a fresh copy of the controller) every 256
/// steps, so each timed step is a transient, not a settled state, however long criterion runs.
fn panda_closed_loop_step(c: &mut Criterion) {
    let arm: SerialArm<7> = robots::panda().unwrap().try_into_static::<7>().unwrap();
    let q0 = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let hold: State<7> = State::new(SVector::from_column_slice(&q0), SVector::zeros());
    let start = State::<7>::new(hold.q.add_scalar(0.05), SVector::zeros()).full();
    let mut g = c.benchmark_group("serial_panda_closed_loop");
    for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
        let mut config = ControllerConfig::stable(method);
        config.shared.model = ModelMode::Fixed;
        config.shared.q0 = Some(q0.to_vec());
        let fresh = Controller::new(arm.clone(), config).unwrap();
        let mut ctrl = fresh.clone();
        let mut s = start;
        let mut i = 0;
        g.bench_function(format!("step_fixed/{}", method.name()), |b| {
            b.iter(|| {
                let out = ctrl.step(black_box(&s), &hold, &hold).unwrap();
                s = arm.step(&s, &out.tau, 0.01, 1);
                i += 1;
                if i == 256 {
                    i = 0;
                    s = start;
                    ctrl = fresh.clone();
                }
            })
        });
    }
    g.finish();
}

/// The Panda's forward dynamics (`LaneArm::acceleration_lanes`, `PlantTrig`) of 1024 states
/// on each path the CPU has (`serial_lanes/acceleration_1024/{scalar, sse2, avx2, avx512}`), and
/// the inverse dynamics likewise; divide the median by 1024 for the time per lane.
struct Lanes<'a> {
    arm: &'a SerialArm<7>,
    rows: &'a [[[f64; 7]; 3]],
    inverse: bool,
}

impl LaneTask for Lanes<'_> {
    type Output = f64;
    #[inline(always)]
    fn run<L: Lane>(self) -> f64 {
        let mut acc = L::splat(0.0);
        for group in self.rows.chunks_exact(L::LANES) {
            let mut x = [[L::splat(0.0); 7]; 3];
            for (b, xb) in x.iter_mut().enumerate() {
                for (i, v) in xb.iter_mut().enumerate() {
                    let mut a = L::splat(0.0).to_array();
                    for (lane, row) in a.as_mut().iter_mut().zip(group) {
                        *lane = row[b][i];
                    }
                    *v = L::from_array(a);
                }
            }
            let y = if self.inverse {
                self.arm
                    .inverse_dynamics_lanes::<L, PlantTrig>(x[0], x[1], x[2])
            } else {
                self.arm
                    .acceleration_lanes::<L, PlantTrig>(x[0], x[1], x[2])
            };
            for v in y {
                acc = acc + v;
            }
        }
        acc.to_array().as_ref().iter().sum()
    }
}

fn serial_lanes(c: &mut Criterion) {
    let arm = robots::panda().unwrap().try_into_static::<7>().unwrap();
    let q0 = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
    let rows: Vec<[[f64; 7]; 3]> = (0..1024)
        .map(|k| {
            let t = k as f64 * 0.01;
            [
                std::array::from_fn(|i| q0[i] + 0.3 * (t + i as f64).sin()),
                std::array::from_fn(|i| 0.5 * (t + i as f64).cos()),
                std::array::from_fn(|i| 5.0 * (2.0 * t + i as f64).sin()),
            ]
        })
        .collect();
    let mut g = c.benchmark_group("serial_lanes");
    for inverse in [false, true] {
        let name = if inverse {
            "inverse_dynamics_1024"
        } else {
            "acceleration_1024"
        };
        for path in Path::ALL.into_iter().filter(|p| p.available()) {
            g.bench_function(format!("{name}/{}", path.name()), |b| {
                b.iter(|| {
                    let task = Lanes {
                        arm: &arm,
                        rows: black_box(&rows),
                        inverse,
                    };
                    run_on(path, task)
                })
            });
        }
    }
    g.finish();
}

criterion_group!(
    benches,
    serial,
    serial_lanes,
    panda_controller_step,
    panda_closed_loop_step
);
criterion_main!(benches);
