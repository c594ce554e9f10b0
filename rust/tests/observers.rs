//! The disturbance observers (estimator/) on the linear model they are designed on: the plant
//! is the controller's own discrete model `s(t+1) = A s + B u + D` with a constant `D`, so the
//! residual each observer is fed is exactly `C D` and its estimation error must follow the
//! sequence its design predicts in closed form (written out here, not computed by the code
//! under test): `(1 - w Ts)^t` (ndob), the double pole's `beta^t I + t beta^(t-1) (M - beta I)`
//! (eso), the scalar Riccati recursion (kalman), zero after one step (delay).

use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use serde_json::{json, Value};

use crate::config::{ControllerConfig, Method, ModelMode};
use crate::linear::{Dims, Discretize};
use crate::plant::{Arm2, Plant, State};
use crate::Controller;

const TS: f64 = 0.01;
const KAPPA: f64 = 0.02;

/// The arm's own ZOH model at the equilibrium of `q = (0.3, -0.2)`, column-major.
fn model() -> (Vec<f64>, Vec<f64>) {
    let arm = Arm2::default();
    let (s, u) = arm.equilibrium(&Vector2::new(0.3, -0.2));
    Dims::<2, 2>::discretize(&arm.linearization(&s, &u), TS)
        .unwrap()
        .to_flat()
}

fn controller(method: Method, overrides: &[(&str, Value)]) -> Controller<Arm2, 2> {
    let mut all = vec![("model", json!("fixed")), ("kappa", json!(KAPPA))];
    all.extend_from_slice(overrides);
    let config = super::preset(ControllerConfig::stable(method), &all);
    assert_eq!(config.shared.model, ModelMode::Fixed);
    let (a, b) = model();
    Controller::from_model(Arm2::default(), &a, &b, config).unwrap()
}

/// Runs `steps` steps of the closed loop on the linear model with constant `D` and returns the
/// estimation error `C D - C D_hat(t)` of every step, with `C D`.
fn errors(mut c: Controller<Arm2, 2>, steps: usize) -> (Vec<Vector2<f64>>, Vector2<f64>) {
    let (a, b) = model();
    let a = DMatrix::from_column_slice(4, 4, &a);
    let b = DMatrix::from_column_slice(4, 2, &b);
    // A constant disturbance on every state (not only through B), as eq. 6 allows.
    let d = DVector::from_row_slice(&[2e-4, -3e-4, 0.03, -0.05]);
    let cd = Vector2::new(d[0] + KAPPA * d[2], d[1] + KAPPA * d[3]);
    let mut s = DVector::from_row_slice(&[0.3, -0.2, 0.0, 0.0]);
    let mut out = Vec::new();
    for k in 0..steps {
        let t = k as f64 * TS;
        let reference = |t: f64| {
            State::new(
                Vector2::new(0.3 + 0.1 * (0.5 * t).sin(), -0.2 + 0.1 * (0.4 * t).cos()),
                Vector2::new(0.05 * (0.5 * t).cos(), -0.04 * (0.4 * t).sin()),
            )
        };
        let state = State::from_slice("s", s.as_slice()).unwrap();
        let u = c
            .step(&state.full(), &reference(t), &reference(t + TS))
            .unwrap()
            .tau;
        out.push(cd - c.memory().estimator.current());
        s = &a * &s + &b * DVector::from_column_slice(u.as_slice()) + &d;
        assert!(s.amax() < 10.0, "the loop must stay bounded");
    }
    (out, cd)
}

fn assert_sequence(
    name: &str,
    got: &[Vector2<f64>],
    want: impl Fn(usize) -> Vector2<f64>,
    scale: f64,
) {
    for (k, g) in got.iter().enumerate() {
        let w = want(k);
        assert!(
            (g - w).amax() <= 1e-9 * scale,
            "{name}: step {k}: error {g:?}, closed form {w:?}"
        );
    }
}

const D_INIT: [f64; 2] = [1e-4, 2e-4];

#[test]
fn the_delay_estimate_is_exact_after_one_step() {
    for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
        let c = controller(method, &[("d_init", json!(D_INIT))]);
        let (e, cd) = errors(c, 300);
        let e0 = cd - Vector2::from(D_INIT);
        assert_sequence(
            "delay",
            &e,
            |k| if k == 0 { e0 } else { Vector2::zeros() },
            e0.amax(),
        );
    }
}

#[test]
fn the_ndob_error_decays_as_one_minus_w_ts_to_the_power_t() {
    for (method, w) in [
        (Method::Ditsmpc, 20.0),
        (Method::Ditsmc, 150.0),
        (Method::Aditsmc, 50.0),
    ] {
        let c = controller(
            method,
            &[
                ("estimator", json!("ndob")),
                ("observer_bandwidth", json!(w)),
                ("d_init", json!(D_INIT)),
            ],
        );
        let (e, cd) = errors(c, 300);
        let e0 = cd - Vector2::from(D_INIT);
        let pole: f64 = 1.0 - w * TS;
        assert_sequence("ndob", &e, |k| e0 * pole.powi(k as i32), e0.amax());
    }
}

#[test]
fn the_eso_error_follows_its_double_pole() {
    for (method, w) in [
        (Method::Ditsmpc, 20.0),
        (Method::Ditsmc, 150.0),
        (Method::Aditsmc, 50.0),
    ] {
        let c = controller(
            method,
            &[
                ("estimator", json!("eso")),
                ("observer_bandwidth", json!(w)),
                ("d_init", json!(D_INIT)),
            ],
        );
        let (e, cd) = errors(c, 300);
        let e0 = cd - Vector2::from(D_INIT);
        // Error state [e, Ts v_hat error]: e(t) = (1 - 2g) e - Ts v, Ts v(t) = g^2 e + Ts v
        // with g = w Ts; characteristic polynomial (z - beta)^2, beta = 1 - g.
        let g = w * TS;
        let beta = 1.0 - g;
        let m = Matrix2::new(1.0 - 2.0 * g, -1.0, g * g, 1.0);
        assert!(
            (m.trace() - 2.0 * beta).abs() < 1e-15 && (m.determinant() - beta * beta).abs() < 1e-15
        );
        let closed = |k: usize| -> Matrix2<f64> {
            // (M - beta I)^2 = 0 for a double eigenvalue (Cayley-Hamilton).
            if k == 0 {
                return Matrix2::identity();
            }
            Matrix2::identity() * beta.powi(k as i32)
                + (m - Matrix2::identity() * beta) * (k as f64 * beta.powi(k as i32 - 1))
        };
        assert_sequence(
            "eso",
            &e,
            |k| {
                let p = closed(k);
                Vector2::new(p[(0, 0)] * e0[0], p[(0, 0)] * e0[1])
            },
            e0.amax(),
        );
    }
}

#[test]
fn the_kalman_error_follows_the_riccati_gains() {
    let (q, r): (f64, f64) = (4e-8, 1e-8);
    // Steady state: P = (q + sqrt(q^2 + 4 q r)) / 2, K = P / (P + r).
    let p = (q + (q * q + 4.0 * q * r).sqrt()) / 2.0;
    let k_inf = p / (p + r);
    let c = controller(
        Method::Ditsmpc,
        &[
            ("estimator", json!("kalman")),
            ("kalman_q", json!(q)),
            ("kalman_r", json!(r)),
            ("d_init", json!(D_INIT)),
        ],
    );
    let (e, cd) = errors(c, 300);
    let e0 = cd - Vector2::from(D_INIT);
    assert_sequence(
        "kalman steady",
        &e,
        |k| e0 * (1.0 - k_inf).powi(k as i32),
        e0.amax(),
    );
    // Time-varying from P0: the error is multiplied by 1 - K_j, K_j = P_j / (P_j + r),
    // P_{j+1} = P_j r / (P_j + r) + q.
    let p0 = 1e-6;
    let c = controller(
        Method::Ditsmc,
        &[
            ("estimator", json!("kalman")),
            ("kalman_q", json!(q)),
            ("kalman_r", json!(r)),
            ("kalman_p0", json!(p0)),
            ("d_init", json!(D_INIT)),
        ],
    );
    let (e, _) = errors(c, 300);
    let mut factors = vec![1.0];
    let mut pj = p0;
    for _ in 1..300 {
        let kj = pj / (pj + r);
        factors.push(factors.last().unwrap() * (1.0 - kj));
        pj = pj * r / (pj + r) + q;
    }
    assert_sequence("kalman varying", &e, |k| e0 * factors[k], e0.amax());
}

#[test]
fn diagnostics_report_the_observer_poles() {
    for (estimator, count, pole) in [("delay", 2, 0.0), ("ndob", 2, 0.6), ("eso", 4, 0.6)] {
        let c = controller(
            Method::Ditsmpc,
            &[
                ("estimator", json!(estimator)),
                ("observer_bandwidth", json!(40.0)),
            ],
        );
        let poles = c.diagnostics(None).unwrap().observer_poles;
        assert_eq!(poles.len(), count, "{estimator}");
        for z in poles {
            assert!(
                (z.re - pole).abs() < 1e-12 && z.im == 0.0,
                "{estimator}: {z}"
            );
        }
    }
}

#[test]
fn a_bandwidth_beyond_the_stability_limit_is_refused_with_the_limit() {
    for w in [200.0, 1e6, -1.0, 0.0] {
        let config = ControllerConfig::stable(Method::Ditsmpc).with_overrides(&[
            ("estimator".into(), json!("eso")),
            ("observer_bandwidth".into(), json!(w)),
        ]);
        let err = config
            .and_then(|c| Controller::new(Arm2::default(), c))
            .unwrap_err()
            .to_string();
        assert!(err.contains("observer_bandwidth"), "{err}");
        if w > 0.0 {
            assert!(err.contains("200"), "the largest stable value: {err}");
        }
    }
    let just_below = ControllerConfig::stable(Method::Ditsmpc)
        .with_overrides(&[
            ("estimator".into(), json!("ndob")),
            ("observer_bandwidth".into(), json!(199.9)),
        ])
        .unwrap();
    Controller::new(Arm2::default(), just_below).unwrap();
    for (name, v) in [
        ("kalman_q", 0.0),
        ("kalman_r", -1e-9),
        ("kalman_p0", 0.0),
        ("kalman_q", f64::NAN),
    ] {
        let config = ControllerConfig::stable(Method::Ditsmpc).with_overrides(&[
            ("estimator".into(), json!("kalman")),
            (name.into(), json!(v)),
        ]);
        let err = config
            .and_then(|c| Controller::new(Arm2::default(), c))
            .unwrap_err()
            .to_string();
        assert!(err.contains(name) || v.is_nan(), "{name} = {v}: {err}");
    }
}
