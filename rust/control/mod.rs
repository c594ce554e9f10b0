//! The controller and its parts: configuration and presets, the sliding surface, the laws and
//! the estimators (each behind a trait with a registry), the model-source policy, and the
//! controller's document (save and restore).

pub mod config;
pub mod controller;
pub mod estimator;
pub mod lane_step;
pub mod law;
pub mod model_source;
pub mod restore;
pub mod surface;

pub use controller::{Controller, Memory, StepOutput};
pub use lane_step::{LaneMemory, LaneOutput, LanePlan};
