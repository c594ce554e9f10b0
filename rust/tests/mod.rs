//! Cross-module tests of the core (unit tests live beside the code).

mod closed_loop;
mod determinism;
mod generic_plant;
mod laws;
