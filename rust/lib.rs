//! ditsmpc: the discrete-time integral terminal sliding mode predictive controller of
//! Xu, Sui and Xu (Sensors 2025, 25(5), 1351), the two laws it is compared with, a
//! computed-torque baseline, the 2-DOF arm it is tested on, and the closed loop to reproduce and
//! extend the paper.
//!
//! Layers (ARCHITECTURE.md): `plant` (plants behind one trait), `linear` (discretisation,
//! output, prepared models), `control` (configuration, laws, estimators, model source,
//! controller), `analysis` (diagnostics), the closed loop (`scenario`, `simulate`,
//! `monte_carlo`, `metrics`), `dynamic` (run-time choice of plant and joint count, for the
//! bindings), and `python` (the pyo3 binding, behind the `python` feature).
//!
//! Equation numbers in doc comments are the paper's; `shared/paper/EQUATIONS.md` transcribes them.

pub mod analysis;
#[cfg(feature = "capi")]
pub mod capi;
pub mod control;
pub mod dynamic;
pub mod error;
pub mod lane_loop;
pub mod lanes;
pub mod linear;
pub mod metrics;
pub mod model_feed;
pub mod monte_carlo;
pub mod plant;
pub mod qp;
pub mod scenario;
pub mod serial;
pub mod simulate;

#[cfg(feature = "python")]
mod python;

pub use analysis::Diagnostics;
pub use control::config::{self, ControllerConfig, LinearizationTorque, ModelMode, Preset};
pub use control::law::{Method, Switching};
pub use control::{Controller, StepOutput};
pub use error::{Error, Result};
pub use linear::{zoh, Dims, Discretize, PreparedModel};
pub use metrics::Metrics;
pub use plant::{AccelJacobian, Arm2, FullState, Pendulums, Plant, RigidArm, State};
pub use scenario::Scenario;
pub use simulate::{simulate, RunResult, Trajectory};

#[cfg(test)]
mod tests;
