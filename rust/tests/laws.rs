//! Each law against a step computed by hand from the paper's equations, written out here
//! independently of the controller's code (dense matrices, explicit formulas).

use nalgebra::{DMatrix, DVector, SVector, Vector2};

use serde_json::{json, Value};

use crate::config::{ControllerConfig, Method};
use crate::linear::{Dims, Discretize};
use crate::plant::{Arm2, RigidArm, State};
use crate::Controller;

const TS: f64 = 0.01;

/// A made-up but well-conditioned discrete model (column-major flat arrays).
fn model() -> (DMatrix<f64>, DMatrix<f64>) {
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            1.0, 0.001, 0.01, 0.0, //
            0.002, 1.0, 0.0, 0.01, //
            -0.1, 0.02, 0.99, 0.001, //
            0.03, -0.2, 0.002, 0.98,
        ],
    );
    let b = DMatrix::from_row_slice(
        4,
        2,
        &[
            2e-5, -1e-5, //
            -1e-5, 4e-5, //
            4e-3, -2e-3, //
            -2e-3, 8e-3,
        ],
    );
    (a, b)
}

fn config(method: Method, extra: &[(&str, Value)]) -> ControllerConfig {
    let mut all = vec![
        ("kappa", json!(0.1)),
        ("integral_scale", json!(0.5)),
        ("d_init", json!([1e-3, -2e-3])),
        ("f_init", json!([0.01, -0.02])),
    ];
    all.extend_from_slice(extra);
    super::config(method, &all)
}

/// A keyword's value as a number.
fn num(c: &ControllerConfig, name: &str) -> f64 {
    c.to_value()[name].as_f64().unwrap()
}

fn sig(x: f64, a: f64) -> f64 {
    x.abs().powf(a)
        * if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
}

/// The dense first block of `(Phi^T Phi + Y I)^-1 Phi^T [Psi, Gamma Xi]` for `N` = horizon.
fn dense_mpc(
    cb: &DMatrix<f64>,
    c: &ControllerConfig,
    h: &DVector<f64>,
    g: &DVector<f64>,
) -> DVector<f64> {
    let (n, nh, l1) = (2, num(c, "N") as usize, num(c, "lambda1"));
    let mut phi = DMatrix::zeros(n * nh, n * nh);
    let mut gamma = DMatrix::zeros(n * nh, n * nh);
    for i in 0..nh {
        for j in 0..=i {
            phi.view_mut((i * n, j * n), (n, n)).copy_from(&(cb * l1));
            gamma
                .view_mut((i * n, j * n), (n, n))
                .copy_from(&(DMatrix::identity(n, n) * l1));
        }
    }
    let psi_h = DVector::from_fn(n * nh, |k, _| h[k % n]);
    let xi = DVector::from_fn(n * nh, |k, _| g[k % n]);
    let hess = phi.transpose() * &phi + DMatrix::identity(n * nh, n * nh) * num(c, "Y");
    let u = -hess
        .lu()
        .solve(&(phi.transpose() * (psi_h + gamma * xi)))
        .unwrap();
    u.rows(0, n).into_owned()
}

/// One step by hand. Returns the torque and the prediction `C A s + C B u`.
fn by_hand(
    c: &ControllerConfig,
    s: &[f64; 4],
    r: &[f64; 4],
    rn: &[f64; 4],
    f_prev: &DVector<f64>,
    cd: &DVector<f64>,
    innov: &DVector<f64>,
) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let (a, b) = model();
    let k = num(c, "kappa");
    let (l1, l2, alpha) = (num(c, "lambda1"), num(c, "lambda2"), num(c, "alpha"));
    let cm = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, k, 0.0, 0.0, 1.0, 0.0, k]);
    let ca = &cm * &a;
    let cb = &cm * &b;
    let sv = DVector::from_column_slice(s);
    let y = &cm * &sv;
    let yr = &cm * DVector::from_column_slice(r);
    let yrn = &cm * DVector::from_column_slice(rn);
    let e = &y - yr;
    let h = &e * l1 + f_prev * l2; // eq. 10
    let f = f_prev + e.map(|x| c.integral_scale() * sig(x, alpha)); // eq. 11
    let rhs = &h / l1 - &f * (l2 / l1) + yrn - &ca * &sv - cd; // eq. 16
    let cb_inv = cb.clone().try_inverse().unwrap();
    let u_eq = &cb_inv * &rhs;
    let sgn = h.map(|x| {
        if x > 0.0 {
            1.0
        } else if x < 0.0 {
            -1.0
        } else {
            0.0
        }
    });
    let switching = c.to_value()["switching"].as_str().unwrap_or("").to_string();
    let u = match (c.method(), switching.as_str()) {
        (Method::Ditsmc, "constant") => &u_eq - &cb_inv * (&sgn * num(c, "beta")), // eq. 17
        (Method::Ditsmc, _) => {
            &u_eq
                + &cb_inv
                    * ((&h * (-num(c, "reach_rate") * TS) - &sgn * (num(c, "reach_gain") * TS))
                        / l1)
        }
        (Method::Aditsmc, _) => {
            let j = DVector::from_fn(2, |i, _| TS * num(c, "varsigma") * h[i].abs() * sgn[i]); // eq. 18
            &u_eq - &cb_inv * j // eq. 19
        }
        (Method::Ditsmpc, _) => &u_eq + dense_mpc(&cb, c, &h, innov), // eq. 74
        (Method::Ctc, _) => unreachable!("no linear model"),
    };
    let pred = &ca * &sv + &cb * &u;
    (u, pred, f)
}

fn controller(c: ControllerConfig) -> Controller<Arm2, 2> {
    let (a, b) = model();
    Controller::from_model(Arm2::default(), a.as_slice(), b.as_slice(), c).unwrap()
}

fn st(v: &[f64; 4]) -> State<2> {
    State::from_slice("s", v).unwrap()
}

#[test]
fn each_law_matches_two_hand_computed_steps() {
    let s0 = [0.1, -0.2, 0.05, 0.01];
    let r0 = [0.11, -0.19, 0.04, 0.0];
    let r1 = [0.112, -0.188, 0.041, 0.002];
    let s1 = [0.1006, -0.1994, 0.052, 0.015];
    let r2 = [0.114, -0.186, 0.042, 0.003];
    let cases = [
        config(Method::Ditsmc, &[]),
        config(Method::Ditsmc, &[("switching", json!("reaching"))]),
        config(Method::Aditsmc, &[]),
        config(Method::Ditsmpc, &[]),
        config(Method::Ditsmpc, &[("Y", json!(1e-9)), ("N", json!(4))]),
    ];
    for c in cases {
        let mut ctrl = controller(c.clone());
        let f_init = DVector::from_column_slice(c.shared.f_init.as_ref().unwrap());
        let d_init =
            DVector::from_column_slice(c.shared.d_init.as_ref().and_then(|d| d.values()).unwrap());
        // Step 0: the estimate is d_init and the innovation zero.
        let (u0, pred0, f0) = by_hand(&c, &s0, &r0, &r1, &f_init, &d_init, &DVector::zeros(2));
        let out0 = ctrl.step(&st(&s0).full(), &st(&r0), &st(&r1)).unwrap();
        // Step 1: C D(0) = y(1) - prediction; innovation = C D(0) - d_init (eqs. 15, 71-72).
        let k = num(&c, "kappa");
        let y1 = DVector::from_vec(vec![s1[0] + k * s1[2], s1[1] + k * s1[3]]);
        let cd1 = &y1 - &pred0;
        let innov1 = &cd1 - &d_init;
        let (u1, _, _) = by_hand(&c, &s1, &r1, &r2, &f0, &cd1, &innov1);
        let out1 = ctrl.step(&st(&s1).full(), &st(&r1), &st(&r2)).unwrap();
        for (got, want) in [(out0.tau, &u0), (out1.tau, &u1)] {
            let err = (DVector::from_column_slice(got.as_slice()) - want).amax();
            assert!(
                err <= 1e-9 * want.amax().max(1.0),
                "{:?}: got {got}, want {want}",
                c.to_value()
            );
        }
    }
}

#[test]
fn equivalent_control_is_exact_on_the_linear_model() {
    // Plant = the linear model (6) itself, D = 0: with u = u_eq (ADITSMC with varsigma = 0),
    // e(t+1) = h(t)/lambda1 - (lambda2/lambda1) F(t) (eqs. 14, 16).
    let arm = Arm2::default();
    let q0 = Vector2::new(0.3, 0.8);
    let jac = arm.accel_jacobians(
        &State::new(q0, Vector2::zeros()),
        &RigidArm::gravity(&arm, &q0),
    );
    let (a, b) = Dims::<2, 2>::discretize(&jac.linearization(), TS)
        .unwrap()
        .to_flat();
    let c = super::config(
        Method::Aditsmc,
        &[
            ("varsigma", json!(0.0)),
            ("kappa", json!(0.02)),
            ("integral_scale", json!(TS)),
        ],
    );
    let (kappa, l1, l2) = (num(&c, "kappa"), num(&c, "lambda1"), num(&c, "lambda2"));
    let mut ctrl = Controller::from_model(arm, &a, &b, c.clone()).unwrap();
    let am = DMatrix::from_column_slice(4, 4, &a);
    let bm = DMatrix::from_column_slice(4, 2, &b);
    let reference = |k: usize| {
        let t = k as f64 * TS;
        State::new(
            Vector2::new(0.3 + 0.2 * (0.5 * t).sin(), 0.8 + 0.1 * (0.3 * t).cos()),
            Vector2::new(0.1 * (0.5 * t).cos(), -0.03 * (0.3 * t).sin()),
        )
    };
    let mut s = DVector::from_vec(vec![0.31, 0.79, 0.0, 0.0]);
    let mut worst = 0.0f64;
    for k in 0..500 {
        let state = State::from_slice("s", s.as_slice()).unwrap();
        let out = ctrl
            .step(&state.full(), &reference(k), &reference(k + 1))
            .unwrap();
        let f = ctrl.memory().f_prev;
        s = &am * &s + &bm * DVector::from_column_slice(out.tau.as_slice());
        let next = reference(k + 1);
        let y = Vector2::new(s[0] + kappa * s[2], s[1] + kappa * s[3]);
        let e_next = y - (next.q + next.dq * kappa);
        let expected: SVector<f64, 2> = out.h / l1 - f * (l2 / l1);
        worst = worst.max((e_next - expected).amax());
    }
    assert!(worst <= 1e-12, "largest deviation {worst:e}");
}

/// Every law, both presets, every model mode: a step whose output error overflows (a finite
/// state and reference whose `y - y_r` exceeds the largest double) is refused with an error
/// naming `s`, and the controller's memory is unchanged. A contract test: this state also
/// overflows the computed-torque law's own torque, so it passed before the fix of the case
/// where that torque stayed finite; that case is the fuzz input in tests/fuzz_targets.rs.
#[test]
fn an_overflowing_output_error_is_refused_by_every_law() {
    use crate::config::ModelMode;
    for &method in Method::ALL {
        for base in [
            ControllerConfig::paper(method),
            ControllerConfig::stable(method),
        ] {
            for mode in [ModelMode::Fixed, ModelMode::Reference, ModelMode::Measured] {
                let mut cfg = base.clone();
                cfg.shared.model = mode;
                let mut c = Controller::new(Arm2::default(), cfg).unwrap();
                let s = st(&[1.0e308, 1.0e308, 0.0, 0.0]);
                let r = st(&[-1.0e308, -1.0e308, 0.0, 0.0]);
                let before = c.clone();
                let got = c.step(&s.full(), &r, &r);
                let err = got.expect_err(&format!("{method:?} {mode:?}: accepted"));
                assert!(err.to_string().contains("s"), "{method:?} {mode:?}: {err}");
                assert_eq!(c.memory(), before.memory(), "{method:?} {mode:?}");
            }
        }
    }
}
