//! Cross-module tests of the core (unit tests live beside the code).

mod closed_loop;
mod constrained;
mod determinism;
mod estimate_error;
mod generic_plant;
mod laws;
mod observers;
mod prepare;
mod trajectory_hashes;

use crate::config::{ControllerConfig, Method};
use crate::scenario::{Reference, Scenario};

/// The paper preset of `method` with keyword overrides (the path every binding takes).
pub(crate) fn config(method: Method, overrides: &[(&str, serde_json::Value)]) -> ControllerConfig {
    preset(ControllerConfig::paper(method), overrides)
}

/// `base` with keyword overrides.
pub(crate) fn preset(
    base: ControllerConfig,
    overrides: &[(&str, serde_json::Value)],
) -> ControllerConfig {
    let pairs: Vec<(String, serde_json::Value)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    base.with_overrides(&pairs).unwrap()
}

/// `q_r = [sin 0.05t, cos 0.05t]` (the main reference) with extra scenario fields as JSON
/// (e.g. `"duration": 10.0, "torque_noise_sigma": 1.0`).
pub(crate) fn sin_cos(fields: &str) -> Scenario {
    Scenario::with_reference(&Reference::sin_cos(), fields).unwrap()
}
