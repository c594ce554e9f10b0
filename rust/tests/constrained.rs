//! The constrained DITSMPC QP (docs/CONSTRAINTS.md) against Clarabel on random instances, with
//! the problem rebuilt here from the paper's matrices (eq. 66: `Phi`, `Psi`, `Gamma` written out
//! densely), the KKT conditions checked on the shipped solver's own multipliers, and the
//! degenerate cases.

use nalgebra::{DMatrix, DVector, SVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::json;

use crate::control::law::constrained::QpSolver;
use crate::control::law::predictive::{blocking, PredictiveHorizon};
use crate::qp::random::Instance;
use crate::qp::{reference, Row, NONE};
use crate::scenario::{Reference, Scenario, Sinusoid};
use crate::simulate::simulate;
use crate::tests::{preset, sin_cos};
use crate::{Arm2, Controller, ControllerConfig, Method};

/// `(H, g)` of eq. 67 (halved) from dense `Phi = Lb (x) P`, `Psi`, `Gamma`, `Xi`.
fn dense<const N: usize>(inst: &Instance<N>) -> (DMatrix<f64>, DVector<f64>) {
    let (nh, nc) = (inst.nh, inst.nc);
    let p = inst.cb * inst.lambda1;
    let lb = blocking(nh, nc);
    let mut phi = DMatrix::zeros(N * nh, N * nc);
    let mut gamma = DMatrix::zeros(N * nh, N * nh);
    let mut psi = DMatrix::zeros(N * nh, N);
    for r in 0..nh {
        for c in 0..nc {
            for i in 0..N {
                for j in 0..N {
                    phi[(r * N + i, c * N + j)] = lb[(r, c)] * p[(i, j)];
                }
            }
        }
        for c in 0..=r {
            for i in 0..N {
                gamma[(r * N + i, c * N + i)] = inst.lambda1;
            }
        }
        for i in 0..N {
            psi[(r * N + i, i)] = 1.0;
        }
    }
    let h = DVector::from_column_slice(inst.h.as_slice());
    let xi = DVector::from_fn(N * nh, |r, _| inst.innovation[r % N]);
    let hess = phi.transpose() * &phi + DMatrix::identity(N * nc, N * nc) * inst.y;
    let g = phi.transpose() * (psi * h + gamma * xi);
    (hess, g)
}

/// The rows from their definition: per move `k < Nc` and joint `i`, the torque box of
/// `u_eq + z_k` and the rate box against the previous move (the clamped previous torque for
/// `k = 0`).
fn rows<const N: usize>(inst: &Instance<N>) -> Vec<Row> {
    let mut out = Vec::new();
    for k in 0..inst.nc {
        for i in 0..N {
            let (t, d, ue) = (inst.tau_max[i], inst.dtau_max[i], inst.u_eq[i]);
            let tp = inst.tau_prev[i].clamp(-t, t);
            let j = k * N + i;
            out.push(Row {
                i: j,
                j: NONE,
                lo: -t - ue,
                hi: t - ue,
            });
            out.push(if t == 0.0 && d == 0.0 {
                let prev = if k == 0 { NONE } else { j - N };
                Row {
                    i: j,
                    j: prev,
                    lo: f64::NEG_INFINITY,
                    hi: f64::INFINITY,
                }
            } else if k == 0 {
                Row {
                    i: j,
                    j: NONE,
                    lo: tp - d - ue,
                    hi: tp + d - ue,
                }
            } else {
                Row {
                    i: j,
                    j: j - N,
                    lo: -d,
                    hi: d,
                }
            });
        }
    }
    out
}

fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// Worst relative errors seen: solution vs Clarabel, KKT residual, bound violation.
#[derive(Default, Debug)]
struct Worst {
    solution: f64,
    kkt: f64,
    violation: f64,
    active: usize,
    iterations: usize,
}

fn check<const N: usize>(inst: &Instance<N>, worst: &mut Worst, label: &str) {
    let raw = inst.raw().unwrap();
    let mut stage = inst.stage(QpSolver::ActiveSet);
    let (tau, _) = inst.solve(&mut stage, &raw).unwrap();
    let m = N * inst.nc;
    let status = stage.report().status;
    assert!(
        status == "optimal" || status == "unconstrained",
        "{label}: status {status}"
    );
    let x: Vec<f64> = if status == "unconstrained" {
        stage.last_unconstrained().to_vec()
    } else {
        stage.last_solution().to_vec()
    };
    let (hess, g) = dense(inst);
    let rows = rows(inst);
    // The stage built the same problem.
    let (h2, g2, r2) = stage.last_problem();
    let hs = amax(hess.as_slice());
    for (a, b) in hess.iter().zip(h2) {
        assert!(
            (a - b).abs() <= 1e-13 * hs,
            "{label}: H differs: {a} vs {b}"
        );
    }
    let gs = amax(g.as_slice());
    for (a, b) in g.iter().zip(g2) {
        assert!(
            (a - b).abs() <= 1e-13 * gs,
            "{label}: g differs: {a} vs {b}"
        );
    }
    assert_eq!(rows.as_slice(), r2, "{label}: rows differ");
    // The problem's scale: torques and moves.
    let finite = |v: f64| if v.is_finite() { v.abs() } else { 0.0 };
    let scale = (0..N)
        .map(|i| {
            finite(inst.tau_max[i])
                .max(inst.u_eq[i].abs())
                .max(inst.tau_prev[i].abs())
                .max(finite(inst.dtau_max[i]))
        })
        .fold(amax(&x), f64::max);
    // Feasibility.
    for r in &rows {
        let v = r.violation(&x) / scale;
        worst.violation = worst.violation.max(v);
        assert!(v <= 1e-12, "{label}: row {r:?} violated by {v:e} relative");
    }
    for i in 0..N {
        assert!(tau[i].abs() <= inst.tau_max[i], "{label}: |tau| > tau_max");
    }
    // KKT on the shipped solver's multipliers.
    let xv = DVector::from_column_slice(&x);
    let hx = &hess * &xv;
    let mut resid = &hx + &g;
    let (active, lam) = stage.last_active();
    if status == "optimal" {
        for (&(r, side), &l) in active.iter().zip(lam) {
            let row = rows[r];
            if !row.is_equality() {
                assert!(
                    l >= -1e-12 * (gs + amax(hx.as_slice())),
                    "{label}: multiplier {l}"
                );
            }
            let bound = if side > 0.0 { row.hi } else { row.lo };
            assert!(
                (row.dot(&x) - bound).abs() <= 1e-12 * scale,
                "{label}: active row off its bound"
            );
            resid[row.i] += side * l;
            if row.j != NONE {
                resid[row.j] -= side * l;
            }
        }
        worst.active = worst.active.max(active.len());
    }
    let gscale = gs + amax(hx.as_slice());
    let kkt = amax(resid.as_slice()) / gscale.max(f64::MIN_POSITIVE);
    worst.kkt = worst.kkt.max(kkt);
    assert!(
        kkt <= 1e-9,
        "{label}: KKT residual {kkt:e} relative (status {status})"
    );
    worst.iterations = worst.iterations.max(stage.report().iterations);
    // Clarabel on the problem built here.
    let sol = reference::solve(m, hess.as_slice(), g.as_slice(), &rows)
        .unwrap_or_else(|e| panic!("{label}: clarabel: {e}"));
    let diff = x
        .iter()
        .zip(&sol.x)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()))
        / scale;
    worst.solution = worst.solution.max(diff);
    assert!(
        diff <= 1e-8,
        "{label}: differs from clarabel by {diff:e} relative\n{inst:?}"
    );
}

fn random_instances<const N: usize>(count: usize, seed: u64) -> Worst {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst = Worst::default();
    for k in 0..count {
        let inst = Instance::<N>::random(&mut rng, 12);
        check(&inst, &mut worst, &format!("N={N} instance {k}"));
    }
    worst
}

#[test]
fn ten_thousand_random_instances_match_clarabel_with_kkt_and_bounds() {
    let w = random_instances::<2>(10_000, 13);
    eprintln!("2 joints, 10,000 instances: {w:?}");
    assert!(w.active > 0, "no instance had an active constraint");
    let w1 = random_instances::<1>(1_000, 14);
    let w3 = random_instances::<3>(1_000, 15);
    eprintln!("1 joint: {w1:?}\n3 joints: {w3:?}");
}

#[test]
fn without_active_limits_the_moves_are_the_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for _ in 0..500 {
        let mut inst = Instance::<2>::random(&mut rng, 15);
        inst.nc = inst.nh;
        inst.tau_max = SVector::repeat(f64::INFINITY);
        inst.dtau_max = SVector::repeat(f64::INFINITY);
        let raw = inst.raw().unwrap();
        let mut stage = inst.stage(QpSolver::ActiveSet);
        let (tau, _) = inst.solve(&mut stage, &raw).unwrap();
        assert_eq!(
            tau, raw,
            "inactive: the unconstrained law's torque bit for bit"
        );
        // The QP's own unconstrained moves equal eq. 74's closed form within 1e-12.
        let z0 = stage.last_unconstrained();
        let g = PredictiveHorizon::new(inst.nh, inst.lambda1, inst.y)
            .gains(&inst.cb, inst.lambda1)
            .unwrap();
        let closed = -(g.k_h * inst.h + g.k_g * inst.innovation);
        let rel = (SVector::<f64, 2>::from_column_slice(&z0[..2]) - closed).amax() / closed.amax();
        assert!(rel <= 1e-12, "relative {rel:e}");
    }
}

#[test]
fn degenerate_and_infeasible_instances_follow_the_rule() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut worst = Worst::default();
    for k in 0..2000 {
        let mut inst = Instance::<2>::random(&mut rng, 10);
        match k % 5 {
            // Equal torque bounds: the torque is 0.
            0 => inst.tau_max[0] = 0.0,
            // Zero rate limit: the torque stays at the previous one.
            1 => inst.dtau_max[1] = 0.0,
            // Both: fixed at 0 (the previous torque is 0 by feasibility).
            2 => {
                inst.tau_max[0] = 0.0;
                inst.dtau_max[0] = 0.0;
                inst.tau_prev[0] = 0.0;
            }
            // Y = 0.
            3 => inst.y = 0.0,
            _ => {
                inst.dtau_max = SVector::repeat(0.0);
            }
        }
        inst.tau_prev =
            SVector::from_fn(|i, _| inst.tau_prev[i].clamp(-inst.tau_max[i], inst.tau_max[i]));
        check(&inst, &mut worst, &format!("degenerate {k}"));
        let raw = inst.raw().unwrap();
        let mut stage = inst.stage(QpSolver::ActiveSet);
        let (tau, _) = inst.solve(&mut stage, &raw).unwrap();
        if inst.tau_max[0] == 0.0 {
            assert_eq!(tau[0], 0.0);
        }
        if inst.dtau_max[1] == 0.0 {
            assert!((tau[1] - inst.tau_prev[1]).abs() <= 1e-12 * inst.tau_prev[1].abs().max(1.0));
        }
    }
    // Infeasible: the previous torque outside the box (first step with gravity above
    // tau_max). The rate limit yields: it is measured from the clamped previous torque.
    for _ in 0..500 {
        let mut inst = Instance::<2>::random(&mut rng, 10);
        inst.tau_max = SVector::from_fn(|_, _| 1.0);
        inst.tau_prev = SVector::from_fn(|i, _| if i == 0 { 3.0 } else { -5.0 });
        let raw = inst.raw().unwrap();
        let mut stage = inst.stage(QpSolver::ActiveSet);
        let (tau, _) = inst.solve(&mut stage, &raw).unwrap();
        for i in 0..2 {
            assert!(tau[i].is_finite() && tau[i].abs() <= 1.0);
            let tp = inst.tau_prev[i].clamp(-1.0, 1.0);
            assert!((tau[i] - tp).abs() <= inst.dtau_max[i] * (1.0 + 1e-12) + 1e-12);
        }
        check(&inst, &mut worst, "infeasible");
    }
    eprintln!("degenerate: {worst:?}");
}

/// `q_r = [sin wt, cos wt]`.
fn fast(omega: f64, fields: &str) -> Scenario {
    let term = |phase| {
        vec![Sinusoid {
            amplitude: 1.0,
            omega,
            phase,
        }]
    };
    let reference = Reference::Sinusoids {
        offset: vec![],
        terms: vec![term(0.0), term(std::f64::consts::FRAC_PI_2)],
    };
    Scenario::with_reference(&reference, fields).unwrap()
}

/// A constrained DITSMPC on the arm, stable preset, with the given limits.
fn arm(extra: &[(&str, serde_json::Value)]) -> Controller<Arm2, 2> {
    Controller::new(
        Arm2::default(),
        preset(ControllerConfig::stable(Method::Ditsmpc), extra),
    )
    .unwrap()
}

#[test]
fn constrained_with_inactive_limits_equals_the_unconstrained_law_over_a_run() {
    let sc = sin_cos(r#""duration": 20.0, "torque_noise_sigma": 0.05"#);
    for (y, nominal) in [(4500.0, "frozen"), (4500.0, "rolled"), (1e-7, "rolled")] {
        let a = simulate(&arm(&[("Y", json!(y))]), &sc, 3, true).unwrap();
        let b = simulate(
            &arm(&[
                ("Y", json!(y)),
                ("constrained", json!(true)),
                ("nominal", json!(nominal)),
                ("tau_max", json!([1e6, 1e6])),
                ("dtau_max", json!([1e6, 1e6])),
            ]),
            &sc,
            3,
            true,
        )
        .unwrap();
        let (ta, tb) = (a.trajectory.unwrap(), b.trajectory.unwrap());
        let worst = ta
            .tau
            .iter()
            .zip(&tb.tau)
            .map(|(x, y)| (x - y).abs() / x.abs().max(1e-300))
            .fold(0.0, f64::max);
        assert!(
            worst <= 1e-12,
            "{nominal}: relative torque difference {worst:e}"
        );
        assert_eq!(ta.tau, tb.tau, "{nominal}: bit for bit");
        assert!(tb.active.iter().all(|&k| k == 0));
    }
}

#[test]
fn rolled_nominal_keeps_the_limits_and_restores_bit_for_bit() {
    let sc = fast(1.5, r#""duration": 6.0, "torque_noise_sigma": 0.05"#);
    let limits = [
        ("constrained", json!(true)),
        ("nominal", json!("rolled")),
        ("tau_max", json!([260.0, 90.0])),
        ("dtau_max", json!([20.0, 20.0])),
    ];
    for y in [4500.0, 1e-7] {
        for solver in ["active_set", "clarabel"] {
            let mut kw = limits.to_vec();
            kw.extend([("Y", json!(y)), ("solver", json!(solver))]);
            let run = simulate(&arm(&kw), &sc, 1, true).unwrap();
            assert!(run.success, "{}", run.message);
            let t = run.trajectory.unwrap();
            assert!(t.active.iter().any(|&k| k > 0), "{solver}: no bound active");
            for k in 0..t.tau.len() / 2 {
                for (i, lim) in [260.0, 90.0].iter().enumerate() {
                    assert!(t.tau[2 * k + i].abs() - lim <= 1e-9, "{solver}: torque");
                    if k > 0 {
                        let rate = (t.tau[2 * k + i] - t.tau[2 * (k - 1) + i]).abs();
                        assert!(rate <= 20.0 * (1.0 + 1e-12), "{solver}: rate {rate}");
                    }
                }
            }
        }
    }
    // The rolled and frozen sequences give different closed loops on this reference at
    // Table 1's Y (the rolled rows see the coming saturation), and the keyword survives the
    // document.
    let frozen = simulate(
        &arm(&[limits[0].clone(), limits[2].clone(), limits[3].clone()]),
        &sc,
        1,
        false,
    )
    .unwrap();
    let mut kw = limits.to_vec();
    kw.push(("Y", json!(4500.0)));
    let c = arm(&kw);
    let rolled = simulate(&c, &sc, 1, false).unwrap();
    assert_ne!(frozen.metrics.mse, rolled.metrics.mse);
    let copy = Controller::<Arm2, 2>::from_document(c.document(true)).unwrap();
    assert_eq!(copy, c);
    let again = simulate(&copy, &sc, 1, false).unwrap();
    assert_eq!(again.metrics.mse, rolled.metrics.mse);
}

#[test]
fn constrained_run_keeps_the_limits_and_restores_bit_for_bit() {
    // A reference fast enough to hit the limits.
    let sc = fast(1.5, r#""duration": 6.0, "torque_noise_sigma": 0.05"#);
    for solver in ["active_set", "clarabel"] {
        let c = arm(&[
            ("constrained", json!(true)),
            ("tau_max", json!([260.0, 90.0])),
            ("dtau_max", json!([20.0, 20.0])),
            ("solver", json!(solver)),
        ]);
        let run = simulate(&c, &sc, 1, true).unwrap();
        assert!(run.success, "{}", run.message);
        let t = run.trajectory.unwrap();
        assert!(
            t.active.iter().any(|&k| k > 0),
            "{solver}: no bound was ever active"
        );
        for k in 0..t.tau.len() / 2 {
            for (i, lim) in [260.0, 90.0].iter().enumerate() {
                assert!(t.tau[2 * k + i].abs() <= *lim);
                if k > 0 {
                    let rate = (t.tau[2 * k + i] - t.tau[2 * (k - 1) + i]).abs();
                    assert!(rate <= 20.0 * (1.0 + 1e-12), "{solver}: rate {rate}");
                }
            }
        }
    }
    // Step by step, a copy made through the document continues bit for bit.
    let mut c = arm(&[
        ("constrained", json!(true)),
        ("tau_max", json!([260.0, 90.0])),
        ("dtau_max", json!([20.0, 20.0])),
    ]);
    let run = simulate(&c, &sc, 1, true).unwrap();
    let t = run.trajectory.unwrap();
    let state = |k: usize| {
        crate::plant::State::new(
            nalgebra::Vector2::new(t.q[2 * k], t.q[2 * k + 1]),
            nalgebra::Vector2::new(t.dq[2 * k], t.dq[2 * k + 1]),
        )
        .full()
    };
    let mut copy = None;
    for k in 0..400 {
        if k == 200 {
            copy = Some(Controller::from_document(c.document(true)).unwrap());
        }
        let (s, r, rn) = (
            state(k),
            sc.reference_at::<2>(k),
            sc.reference_at::<2>(k + 1),
        );
        let a = c.step(&s, &r, &rn).unwrap();
        if let Some(d) = copy.as_mut() {
            let b = d.step(&s, &r, &rn).unwrap();
            assert_eq!(a, b, "step {k}");
        }
    }
}
