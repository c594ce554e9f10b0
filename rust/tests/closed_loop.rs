//! The closed loop on the nonlinear arm: the paper preset's failures end cleanly, the stable
//! preset stays bounded, the controller given to `simulate` is unchanged.

use crate::config::{ControllerConfig, Method};
use crate::scenario::Scenario;
use crate::{simulate, Arm2, Controller};

fn sin_cos(duration: f64, sigma: f64) -> Scenario {
    super::sin_cos(&format!(
        r#""duration": {duration}, "torque_noise_sigma": {sigma}, "settling_time": 5.0"#
    ))
}

#[test]
fn paper_preset_diverges_cleanly() {
    for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
        let c = Controller::new(Arm2::default(), ControllerConfig::paper(method)).unwrap();
        let res = simulate(&c, &sin_cos(10.0, 1.0), 0, true).unwrap();
        assert!(!res.success, "{method:?} did not fail");
        let k = res.failed_step.unwrap();
        let traj = res.trajectory.unwrap();
        assert_eq!(traj.tau.len(), 2 * k);
        assert_eq!(traj.q.len(), 2 * (k + 1));
        assert!(traj.q.iter().chain(&traj.tau).all(|v| v.is_finite()));
        // Period-2 torque (P1): every torque increment changes sign.
        assert!(
            res.metrics.chattering > 0.8,
            "{method:?}: chattering {}",
            res.metrics.chattering
        );
    }
}

#[test]
fn stable_preset_stays_bounded_and_leaves_the_controller_unchanged() {
    let sc = sin_cos(30.0, 1.0);
    for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
        let c = Controller::new(Arm2::default(), ControllerConfig::stable(method)).unwrap();
        let before = c.clone();
        let res = simulate(&c, &sc, 3, false).unwrap();
        assert!(res.success, "{method:?}: {}", res.message);
        assert!(
            res.metrics.max_abs_error < 0.05,
            "{method:?}: max |e| = {}",
            res.metrics.max_abs_error
        );
        assert_eq!(c, before);
        // Same seed, same numbers.
        assert_eq!(simulate(&c, &sc, 3, false).unwrap().metrics, res.metrics);
    }
}
