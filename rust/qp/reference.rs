//! The same QP through Clarabel (an interior-point conic solver in pure Rust): the reference of
//! the tests and `solver = "clarabel"`. It allocates and iterates to its own tolerances (set to
//! 1e-12 here), so it is the slow, independent path.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

use super::{Row, NONE};
use crate::error::{Error, Result};

/// What Clarabel returned.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    pub x: Vec<f64>,
    pub iterations: u32,
}

/// Solves `min 1/2 z^T H z + g^T z` subject to `rows`; `h` is dense `m x m` (column-major).
/// The objective is divided by `max |H_ij|` first (the minimizer is unchanged), because the
/// DITSMPC Hessian's entries range from `Y` down to `|lambda1 CB|^2 ~ 1e-10`.
pub fn solve(m: usize, h: &[f64], g: &[f64], rows: &[Row]) -> Result<Solution> {
    let scale = h.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let scale = if scale > 0.0 && scale.is_finite() {
        scale
    } else {
        1.0
    };
    // Upper triangle of H, column by column.
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..m {
        for r in 0..=c {
            let v = h[c * m + r];
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v / scale);
            }
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(m, m, colptr, rowval, nzval);
    let q: Vec<f64> = g.iter().map(|v| v / scale).collect();
    // Equalities (zero cone) first, then the one-sided rows `s a z <= b` (nonnegative cone).
    let mut triplets: Vec<(usize, usize, f64)> = Vec::new();
    let mut b = Vec::new();
    let mut add = |sign: f64, row: &Row, bound: f64, b: &mut Vec<f64>| {
        let k = b.len();
        triplets.push((k, row.i, sign));
        if row.j != NONE {
            triplets.push((k, row.j, -sign));
        }
        b.push(sign * bound);
    };
    for row in rows.iter().filter(|r| r.is_equality() && r.hi.is_finite()) {
        add(1.0, row, row.hi, &mut b);
    }
    let n_eq = b.len();
    for row in rows.iter().filter(|r| !r.is_equality()) {
        if row.hi.is_finite() {
            add(1.0, row, row.hi, &mut b);
        }
        if row.lo.is_finite() {
            add(-1.0, row, row.lo, &mut b);
        }
    }
    let n_ineq = b.len() - n_eq;
    let a = CscMatrix::new_from_triplets(
        b.len(),
        m,
        triplets.iter().map(|t| t.0).collect(),
        triplets.iter().map(|t| t.1).collect(),
        triplets.iter().map(|t| t.2).collect(),
    );
    let mut cones = Vec::new();
    if n_eq > 0 {
        cones.push(SupportedConeT::ZeroConeT(n_eq));
    }
    if n_ineq > 0 {
        cones.push(SupportedConeT::NonnegativeConeT(n_ineq));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(200)
        .tol_gap_abs(1e-14)
        .tol_gap_rel(1e-14)
        .tol_feas(1e-14)
        .tol_ktratio(1e-10)
        .static_regularization_constant(1e-13)
        .iterative_refinement_reltol(1e-16)
        .iterative_refinement_abstol(1e-16)
        .iterative_refinement_max_iter(30)
        .build()
        .map_err(|e| Error::parameter("solver", format!("clarabel settings: {e}")))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| Error::parameter("solver", format!("clarabel: {e}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Solution {
            x: solver.solution.x.clone(),
            iterations: solver.solution.iterations,
        }),
        s => Err(Error::parameter(
            "solver",
            format!("clarabel did not solve the QP: {s:?}"),
        )),
    }
}
