//! Rigid-body dynamics of serial manipulators (1..=7 joints, revolute or prismatic, on a fixed
//! base): RNEA, CRBA, forward dynamics by Cholesky, the Christoffel Coriolis matrix, energies,
//! and exact Jacobians of `q''` (analytic RNEA derivatives, dual numbers as their reference); builders from DH tables and URDF;
//! the shipped robots. A `SerialArm<N>` is a `RigidArm<N>`, so a `Plant<N, 2>` like `Arm2`
//! (rust/serial/plant.rs); `AnySerialArm` carries the joint count to Python.
//!
//! Friction (true plant only, off unless set): `tau_f = b q' + f_c tanh(q' / v_c)` per joint,
//! a smooth Coulomb law (`v_c` = `SerialChain::coulomb_velocity`, default 0.01 rad/s) so the
//! dynamics stay differentiable for RK4 and the Jacobians; armature adds to `M`'s diagonal.
//! `rnea` includes both; `nonlinear`, `coriolis`, `gravity` are the rigid-body terms only.

mod aba;
pub mod any;
pub mod coriolis;
mod crba;
pub mod derivatives;
pub mod dh;
mod lanes;
pub mod model;
pub mod plant;
pub mod rnea;
mod rnea_derivatives;
pub mod robots;
pub mod spatial;
pub mod urdf;

pub use any::AnySerialArm;
pub use derivatives::AccelJacobians;
pub use dh::{DhConvention, DhLink};
pub use model::{BodyInertia, ChainLink, JointKind, SerialArm, SerialChain, MAX_JOINTS};

#[cfg(test)]
mod tests;
