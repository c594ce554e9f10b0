//! Small dense strictly convex QPs with two-term constraints, for the constrained DITSMPC
//! (docs/CONSTRAINTS.md):
//!
//! `min 1/2 z^T H z + g^T z` subject to `lo_r <= z[i_r] - z[j_r] <= hi_r` (or `lo_r <= z[i_r] <= hi_r`).
//!
//! `active_set`: the shipped solver (primal active set on the Schur complement, allocation-free
//! after construction). `reference`: the same problem through Clarabel (interior point), the
//! test reference and `solver = "clarabel"`.

pub mod active_set;
#[doc(hidden)]
pub mod random;
pub mod reference;

pub use active_set::{ActiveSet, Status};

/// No second variable in a row.
pub const NONE: usize = usize::MAX;

/// One constraint row `lo <= z[i] - z[j] <= hi` (`j = NONE`: `lo <= z[i] <= hi`). An infinite
/// side is absent; `lo == hi` is an equality.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Row {
    pub i: usize,
    pub j: usize,
    pub lo: f64,
    pub hi: f64,
}

impl Row {
    /// `a^T z`.
    #[inline]
    pub fn dot(&self, z: &[f64]) -> f64 {
        if self.j == NONE {
            z[self.i]
        } else {
            z[self.i] - z[self.j]
        }
    }

    pub fn is_equality(&self) -> bool {
        self.lo == self.hi
    }

    /// By how much `z` violates this row (0 when it holds).
    pub fn violation(&self, z: &[f64]) -> f64 {
        let v = self.dot(z);
        (self.lo - v).max(v - self.hi).max(0.0)
    }
}

/// A problem given by `H^-1` (dense `m x m`, symmetric, column-major) and the unconstrained
/// minimizer `z0 = -H^-1 g`: every equality-constrained subproblem is solved from these two.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    pub m: usize,
    pub hinv: &'a [f64],
    pub z0: &'a [f64],
    pub rows: &'a [Row],
    /// A point that satisfies every row (the primal method's start).
    pub feasible: &'a [f64],
    /// Scale of the gradient (`|g| + |H z0|`): multipliers below `-1e-12` of it count as negative.
    pub grad_scale: f64,
    /// `hinv` and the rows' pattern (`i`, `j`) are those of the previous solve (only `z0`, the
    /// bounds and `feasible` changed): the solver may reuse its factorization.
    pub same_hinv: bool,
}
