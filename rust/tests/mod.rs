//! Cross-module tests of the core (unit tests live beside the code).

mod closed_loop;
mod determinism;
mod generic_plant;
mod laws;

use crate::scenario::{Reference, Scenario, Sinusoid};

/// `q_r = [sin 0.05t, cos 0.05t]` (the main reference) with extra scenario fields as JSON
/// (e.g. `"duration": 10.0, "torque_noise_sigma": 1.0`).
pub(crate) fn sin_cos(fields: &str) -> Scenario {
    let terms = vec![
        vec![Sinusoid {
            amplitude: 1.0,
            omega: 0.05,
            phase: 0.0,
        }],
        vec![Sinusoid {
            amplitude: 1.0,
            omega: 0.05,
            phase: std::f64::consts::FRAC_PI_2,
        }],
    ];
    let reference = serde_json::to_string(&Reference::Sinusoids {
        offset: vec![],
        terms,
    })
    .unwrap();
    Scenario::from_json(&format!(r#"{{"reference": {reference}, {fields}}}"#)).unwrap()
}
