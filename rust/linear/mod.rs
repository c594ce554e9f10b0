//! The linear side: discretisation of a plant's linearization, the output it is seen through,
//! and the prepared model a law steps with.

pub mod binary;
pub mod discretize;
pub mod output;
pub mod prepared;
pub mod structured;

pub use discretize::{zoh, Dims, DiscreteModel, Discretize};
pub use output::{OutputMap, OutputModel};
pub use prepared::PreparedModel;
