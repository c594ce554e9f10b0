//! The closed loop's record of the disturbance estimate (`Trajectory::estimate`,
//! `Trajectory::lumped_disturbance`, `RunResult::estimate_error`) on a plant whose lumped
//! disturbance is known in closed form: `Pendulums` without gravity is the linear double
//! integrator `M q'' = tau + d` (constant `M`, no Coriolis term), which RK4 integrates exactly
//! (its solution over a period is quadratic in time) and whose ZOH model is exact. The lumped
//! disturbance of a step with the torque `d(t)` held over it is then `C D(t) = C B d(t)` with
//! `C B = (Ts^2 / 2 + kappa Ts) M^-1`, written out here.

use nalgebra::{Matrix2, Vector2};
use serde_json::json;

use crate::config::{ControllerConfig, Method};
use crate::scenario::Scenario;
use crate::simulate::RunResult;
use crate::{simulate, Controller, Pendulums};

const TS: f64 = 0.01;
const KAPPA: f64 = 0.02;
const INERTIA: f64 = 2.0;
const COUPLING: f64 = 0.5;

fn controller(method: Method, estimator: &str) -> Controller<Pendulums<2>, 2> {
    let config = super::preset(
        ControllerConfig::stable(method),
        &[
            ("model", json!("fixed")),
            ("kappa", json!(KAPPA)),
            ("estimator", json!(estimator)),
        ],
    );
    Controller::new(Pendulums::new(INERTIA, COUPLING, 0.0).unwrap(), config).unwrap()
}

/// A 3 s run (300 steps) without noise, the disturbance given as scenario fields.
fn scenario(disturbance: &str, settling_time: f64) -> Scenario {
    Scenario::from_json(&format!(
        r#"{{"reference": {{"kind": "sinusoids", "terms": [[{{"amplitude": 0.3, "omega": 0.5}}], [{{"amplitude": 0.2, "omega": 0.4, "phase": 1.0}}]]}},
            "duration": 3.0, "torque_noise_sigma": 0.0, "settling_time": {settling_time}, {disturbance}}}"#
    ))
    .unwrap()
}

/// `C B` of the exact ZOH model, from `M^-1` by the 2 x 2 inverse.
fn cb() -> Matrix2<f64> {
    let (a, c) = (INERTIA, COUPLING);
    let inv = Matrix2::new(a, -c, -c, a) / (a * a - c * c);
    inv * (TS * TS / 2.0 + KAPPA * TS)
}

fn rows(v: &[f64]) -> Vec<Vector2<f64>> {
    v.chunks_exact(2).map(Vector2::from_column_slice).collect()
}

fn run(method: Method, estimator: &str, sc: &Scenario) -> RunResult {
    let res = simulate(&controller(method, estimator), sc, 0, true).unwrap();
    assert!(res.success, "{}", res.message);
    res
}

const SINUSOIDS: &str = r#""sinusoidal_disturbances": [{"joint": 0, "amplitude": 3.0, "omega": 7.0, "phase": 0.4}, {"joint": 1, "amplitude": 2.0, "omega": 4.0}]"#;

#[test]
fn the_lumped_disturbance_is_c_b_d_on_the_linear_plant() {
    let cb = cb();
    // Not `kalman_state`: its prediction starts from its filtered state, so the lumped
    // disturbance it stood for holds that state's error too (`C A (s - s_hat)`).
    for estimator in ["delay", "ndob", "eso", "kalman"] {
        let res = run(Method::Ditsmpc, estimator, &scenario(SINUSOIDS, 0.0));
        let t = res.trajectory.unwrap();
        let d = rows(&t.d);
        let lumped = rows(&t.lumped_disturbance);
        assert_eq!((lumped.len(), t.estimate.len()), (300, 600));
        let scale = d.iter().map(|d| (cb * d).amax()).fold(0.0, f64::max);
        for (k, (got, d)) in lumped.iter().zip(&d).enumerate() {
            assert!(
                (got - cb * d).amax() <= 1e-9 * scale,
                "{estimator}: step {k}: C D = {got:?}, C B d = {:?}",
                cb * d
            );
        }
    }
}

#[test]
fn the_delay_estimate_is_last_steps_lumped_disturbance_and_its_error_the_change_of_c_b_d() {
    let cb = cb();
    for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
        let res = run(method, "delay", &scenario(SINUSOIDS, 0.0));
        let t = res.trajectory.as_ref().unwrap();
        let (estimate, lumped, d) = (rows(&t.estimate), rows(&t.lumped_disturbance), rows(&t.d));
        // Eq. 15: the estimate a step uses is the previous step's lumped disturbance, bit for
        // bit (the same output minus the same prediction); `d_init` (zero) at the first step.
        assert_eq!(estimate[0], Vector2::zeros());
        for k in 1..estimate.len() {
            assert_eq!(estimate[k], lumped[k - 1], "step {k}");
        }
        // The RMS over every step (settling 0) and output of C B (d(t) - d(t-1)), d(-1) = 0.
        let sum: f64 = (0..d.len())
            .map(|k| {
                let before = if k == 0 { Vector2::zeros() } else { d[k - 1] };
                (cb * (d[k] - before)).norm_squared()
            })
            .sum();
        let want = (sum / (2 * d.len()) as f64).sqrt();
        assert!(
            (res.estimate_error - want).abs() <= 1e-9 * want,
            "{method:?}: {} against {want}",
            res.estimate_error
        );
    }
}

#[test]
fn with_a_constant_disturbance_the_delay_estimate_error_vanishes_after_the_first_step() {
    let d = Vector2::new(4.0, -2.5);
    let constant = format!(r#""constant_disturbance": [{}, {}]"#, d[0], d[1]);
    let cd = cb() * d;
    // From the second step on (settling = Ts): zero up to the rounding of the model and RK4.
    let res = run(Method::Ditsmpc, "delay", &scenario(&constant, TS));
    assert!(
        res.estimate_error <= 1e-12 * cd.amax(),
        "{}",
        res.estimate_error
    );
    // Over every step: only the first step's error `C D - d_init` remains, over 300 x 2 entries.
    let res = run(Method::Ditsmpc, "delay", &scenario(&constant, 0.0));
    let want = (cd.norm_squared() / 600.0).sqrt();
    assert!(
        (res.estimate_error - want).abs() <= 1e-9 * want,
        "{} against {want}",
        res.estimate_error
    );
    // An observer with a slower pole keeps an error after the first step.
    let res = run(Method::Ditsmpc, "ndob", &scenario(&constant, TS));
    assert!(
        res.estimate_error > 1e-3 * cd.amax(),
        "{}",
        res.estimate_error
    );
}

#[test]
fn a_law_without_an_estimate_has_none() {
    let config = ControllerConfig::stable(Method::Ctc);
    let c: Controller<Pendulums<2>, 2> =
        Controller::new(Pendulums::new(INERTIA, COUPLING, 0.0).unwrap(), config).unwrap();
    let res = simulate(&c, &scenario(SINUSOIDS, 0.0), 0, true).unwrap();
    assert!(res.success && res.estimate_error.is_nan());
    let t = res.trajectory.unwrap();
    assert_eq!(t.estimate.len(), 600);
    assert!(t
        .estimate
        .iter()
        .chain(&t.lumped_disturbance)
        .all(|v| v.is_nan()));
}

#[test]
fn recorded_or_not_the_error_is_the_same() {
    for estimator in ["delay", "eso", "kalman_state"] {
        let c = controller(Method::Aditsmc, estimator);
        let sc = scenario(SINUSOIDS, 1.0);
        let recorded = simulate(&c, &sc, 3, true).unwrap();
        let bare = simulate(&c, &sc, 3, false).unwrap();
        assert!(bare.estimate_error.is_finite());
        assert_eq!(
            recorded.estimate_error.to_bits(),
            bare.estimate_error.to_bits()
        );
    }
}
