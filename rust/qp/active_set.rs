//! The shipped QP solver: a primal active-set method (Nocedal and Wright, Numerical
//! Optimization, ch. 16.5) for a strictly convex `H`, solving each equality-constrained
//! subproblem on the working set `W` by the Schur complement `S = A_W H^-1 A_W^T` and its
//! Cholesky factor. Adding a constraint appends one row to the factor (`O(|W|^2)`); removing one
//! recomputes the rows after it. Row `k` of the factor depends only on the entries `0..=k`, so a
//! working set in row order has the factor computed from scratch in that order, bit for bit.
//! After an optimal solve the (row-ordered) factor is kept: the next solve on the same `H^-1`
//! (`Problem::same_hinv`, a fixed model) whose warm start is that working set reuses it without
//! any factorization. Every buffer is sized at construction: `solve` allocates nothing.
//!
//! Exactness: the iterate stays feasible (it starts at a feasible point and every step stops at
//! the first blocking constraint), so a run cut by the iteration cap still returns a point that
//! satisfies every row. At the end the working set is sorted and the subproblem is solved once
//! more from scratch in that order, and the KKT conditions are checked (primal feasibility,
//! multipliers >= 0): the answer depends only on the final working set, not on the path to it
//! nor on the warm start (a hint: the previous step's final working set, tried first and kept
//! only if its subproblem's solution is feasible).

use super::{Problem, NONE};

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The unconstrained minimizer satisfies every row: no iteration.
    Unconstrained,
    /// The KKT conditions hold on the final working set.
    Optimal,
    /// The iteration cap was reached: the last (feasible) iterate is returned.
    IterationCap,
    /// The final check failed: the last (feasible) iterate is returned.
    Fallback,
}

/// The iteration cap for `m` variables: each iteration adds or drops one constraint, and at
/// most `m` independent ones are active at a time. Measured, not proven (docs/CONSTRAINTS.md):
/// the 10^6 random instances of examples/qp_latency.rs (20 variables) took at most 116
/// iterations (p99.9 79) against `8 m + 10` = 170, and none was cut.
pub fn iteration_cap(m: usize) -> usize {
    8 * m + 10
}

/// An entry of the working set: a row and the side of it that holds with equality
/// (`+1`: `a z = hi`, `-1`: `a z = lo`).
type Entry = (usize, f64);

#[derive(Debug, Clone, PartialEq)]
pub struct ActiveSet {
    m_cap: usize,
    rows_cap: usize,
    /// The solution of the last solve.
    x: Vec<f64>,
    zw: Vec<f64>,
    d: Vec<f64>,
    work: Vec<Entry>,
    /// The previous final working set (the warm start).
    prev: Vec<Entry>,
    scratch: Vec<Entry>,
    in_w: Vec<bool>,
    /// Rows found to depend on the working set since it last changed (no blocking direction).
    skip: Vec<bool>,
    /// Column `k`: `H^-1 a_k` of working entry `k` (signed by its side).
    hia: Vec<f64>,
    /// Lower-triangular Cholesky factor `L` of `S`, row `k` at `k * m_cap`.
    chol: Vec<f64>,
    /// The same factor by columns: `L[j, k]` at `k * m_cap + j` (`j >= k`), for the backward
    /// substitution.
    cholt: Vec<f64>,
    tmp: Vec<f64>,
    rhs: Vec<f64>,
    lam: Vec<f64>,
    iterations: usize,
    /// `(m, rows)` of the last solve when it ended optimal: `work`, `hia`, `chol` then hold the
    /// factor of its final working set (`prev`), reusable on the same `H^-1`.
    factored: Option<(usize, usize)>,
}

impl ActiveSet {
    /// A solver for up to `m_cap` variables and `rows_cap` rows.
    pub fn new(m_cap: usize, rows_cap: usize) -> Self {
        Self {
            m_cap,
            rows_cap,
            x: vec![0.0; m_cap],
            zw: vec![0.0; m_cap],
            d: vec![0.0; m_cap],
            work: Vec::with_capacity(m_cap + 1),
            prev: Vec::with_capacity(m_cap + 1),
            scratch: Vec::with_capacity(m_cap + 1),
            in_w: vec![false; rows_cap],
            skip: vec![false; rows_cap],
            hia: vec![0.0; m_cap * m_cap],
            chol: vec![0.0; m_cap * m_cap],
            cholt: vec![0.0; m_cap * m_cap],
            tmp: vec![0.0; m_cap],
            rhs: vec![0.0; m_cap],
            lam: vec![0.0; m_cap],
            iterations: 0,
            factored: None,
        }
    }

    /// The last solution (`m` entries).
    pub fn solution(&self, m: usize) -> &[f64] {
        &self.x[..m]
    }

    /// The final working set of the last solve: (row, side), in row order.
    pub fn active(&self) -> &[(usize, f64)] {
        &self.work
    }

    /// The multipliers of `active()` (>= 0 for inequalities).
    pub fn multipliers(&self) -> &[f64] {
        &self.lam[..self.work.len()]
    }

    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Forgets the warm start.
    pub fn forget(&mut self) {
        self.prev.clear();
        self.factored = None;
    }

    #[inline]
    fn signed_dot(p: &Problem, e: Entry, z: &[f64]) -> f64 {
        e.1 * p.rows[e.0].dot(z)
    }

    #[inline]
    fn bound(p: &Problem, e: Entry) -> f64 {
        if e.1 > 0.0 {
            p.rows[e.0].hi
        } else {
            -p.rows[e.0].lo
        }
    }

    /// Appends `e` to the working set and its row to the factor; `false` (and nothing changed)
    /// if its row depends on the working set's.
    fn push(&mut self, p: &Problem, e: Entry) -> bool {
        let (m, mc, w) = (p.m, self.m_cap, self.work.len());
        // `m` independent rows fix the point: any further row depends on them.
        if w >= m {
            return false;
        }
        let r = p.rows[e.0];
        let col = &mut self.hia[w * mc..w * mc + m];
        let hi = &p.hinv[r.i * m..r.i * m + m];
        if r.j == NONE {
            for (c, &a) in col.iter_mut().zip(hi) {
                *c = e.1 * a;
            }
        } else {
            let hj = &p.hinv[r.j * m..r.j * m + m];
            for ((c, &a), &b) in col.iter_mut().zip(hi).zip(hj) {
                *c = e.1 * (a - b);
            }
        }
        let col = &self.hia[w * mc..w * mc + m];
        let spp = e.1 * r.dot(col);
        let mut sum = 0.0;
        for k in 0..w {
            let mut v = Self::signed_dot(p, self.work[k], col);
            let row = &self.chol[k * mc..k * mc + k];
            for (l, t) in row.iter().zip(&self.tmp[..k]) {
                v -= l * t;
            }
            v /= self.chol[k * mc + k];
            self.tmp[k] = v;
            sum += v * v;
        }
        let d2 = spp - sum;
        if !d2.is_finite() || !spp.is_finite() || d2 <= 1e-13 * spp {
            return false;
        }
        let diag = d2.sqrt();
        self.chol[w * mc..w * mc + w].copy_from_slice(&self.tmp[..w]);
        self.chol[w * mc + w] = diag;
        for (k, &v) in self.tmp[..w].iter().enumerate() {
            self.cholt[k * mc + w] = v;
        }
        self.cholt[w * mc + w] = diag;
        self.work.push(e);
        self.in_w[e.0] = true;
        true
    }

    /// Drops working entry `k` and recomputes the factor's rows after it.
    fn remove(&mut self, p: &Problem, k: usize) {
        self.in_w[self.work[k].0] = false;
        self.scratch.clear();
        self.scratch.extend_from_slice(&self.work[k + 1..]);
        self.work.truncate(k);
        for t in 0..self.scratch.len() {
            let e = self.scratch[t];
            self.in_w[e.0] = false;
            self.push(p, e);
        }
    }

    fn clear(&mut self, rows: usize) {
        self.work.clear();
        self.in_w[..rows].iter_mut().for_each(|b| *b = false);
        self.skip[..rows].iter_mut().for_each(|b| *b = false);
    }

    /// The subproblem on `W`: `lam = S^-1 (A_W z0 - b_W)`, `zw = z0 - H^-1 A_W^T lam`.
    fn eqp(&mut self, p: &Problem) {
        let (m, mc, w) = (p.m, self.m_cap, self.work.len());
        for k in 0..w {
            let e = self.work[k];
            self.rhs[k] = Self::signed_dot(p, e, p.z0) - Self::bound(p, e);
        }
        forward(&self.chol, mc, w, &self.rhs, &mut self.tmp);
        backward(&self.cholt, mc, w, &self.tmp, &mut self.lam);
        self.zw[..m].copy_from_slice(p.z0);
        for k in 0..w {
            let l = self.lam[k];
            let col = &self.hia[k * mc..k * mc + m];
            for (z, c) in self.zw[..m].iter_mut().zip(col) {
                *z -= l * c;
            }
        }
    }

    /// One step of iterative refinement of the subproblem's solution: the working rows'
    /// residual `A_W zw - b_W` (rounding, amplified when `H` is badly conditioned) is solved
    /// for a correction of the multipliers, `zw -= H^-1 A_W^T dlam`.
    fn refine(&mut self, p: &Problem) {
        let (m, mc, w) = (p.m, self.m_cap, self.work.len());
        for k in 0..w {
            let e = self.work[k];
            self.rhs[k] = Self::signed_dot(p, e, &self.zw[..m]) - Self::bound(p, e);
        }
        forward(&self.chol, mc, w, &self.rhs, &mut self.tmp);
        backward(&self.cholt, mc, w, &self.tmp, &mut self.rhs);
        for k in 0..w {
            let dl = self.rhs[k];
            self.lam[k] += dl;
            let col = &self.hia[k * mc..k * mc + m];
            for (z, c) in self.zw[..m].iter_mut().zip(col) {
                *z -= dl * c;
            }
        }
    }

    /// Whether `z` satisfies every row not in `W` (exactly).
    fn feasible_outside(&self, p: &Problem, z: &[f64]) -> bool {
        p.rows.iter().enumerate().all(|(r, row)| {
            if self.in_w[r] {
                return true;
            }
            let v = row.dot(z);
            v >= row.lo && v <= row.hi
        })
    }

    /// Solves `p`; the solution is `solution(p.m)`. `warm`: try the previous working set first.
    pub fn solve(&mut self, p: &Problem, warm: bool) -> Status {
        let m = p.m;
        let nr = p.rows.len();
        assert!(m <= self.m_cap && nr <= self.rows_cap);
        self.iterations = 0;
        // The factor of the previous optimal working set, if this problem has the same `H^-1`.
        let reuse = warm && p.same_hinv && self.factored == Some((m, nr));
        self.factored = None;
        self.in_w[..nr].iter_mut().for_each(|b| *b = false);
        self.skip[..nr].iter_mut().for_each(|b| *b = false);
        // The unconstrained minimizer, if it is feasible.
        if self.feasible_outside(p, p.z0) {
            self.x[..m].copy_from_slice(p.z0);
            self.work.clear();
            self.prev.clear();
            return Status::Unconstrained;
        }
        let mut started = false;
        if reuse && self.work.iter().all(|&e| Self::bound(p, e).is_finite()) {
            // `work == prev`, factored on this `H^-1`: what the pushes below would compute.
            for t in 0..self.work.len() {
                self.in_w[self.work[t].0] = true;
            }
        } else {
            self.work.clear();
            if warm {
                for t in 0..self.prev.len() {
                    let e = self.prev[t];
                    let ok = e.0 < nr && Self::bound(p, e).is_finite() && self.push(p, e);
                    if !ok {
                        break;
                    }
                }
            }
        }
        if warm && !self.prev.is_empty() && self.work.len() == self.prev.len() {
            self.eqp(p);
            let zw = std::mem::take(&mut self.zw);
            started = self.feasible_outside(p, &zw[..m]);
            self.zw = zw;
            if started {
                self.x[..m].copy_from_slice(&self.zw[..m]);
            }
        }
        // `zw`, `lam` hold the subproblem's solution on the working set as it is.
        let mut fresh = started;
        // Whether the last step added a row without moving.
        let mut degenerate = false;
        if !started {
            self.clear(nr);
            self.x[..m].copy_from_slice(p.feasible);
            for (r, row) in p.rows.iter().enumerate() {
                if row.is_equality() && row.hi.is_finite() {
                    self.push(p, (r, 1.0));
                }
            }
        }
        let cap = iteration_cap(m);
        let lam_tol = -1e-12 * p.grad_scale;
        let mut status = Status::IterationCap;
        while self.iterations < cap {
            self.iterations += 1;
            if !fresh {
                self.eqp(p);
            }
            fresh = false;
            for t in 0..m {
                self.d[t] = self.zw[t] - self.x[t];
            }
            let mut alpha = 1.0;
            let mut block = None;
            // A row that depends on the working set's has `a d = 0` exactly (`A_W d = 0`):
            // a rounding-sized `a d` is no blocking direction. With `m` working rows the
            // iterate is their vertex, `d = 0` exactly: no row blocks.
            // A step below rounding of the iterate (`zw` is already the iterate) moves nothing.
            let dmax = self.d[..m].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let xmax = self.x[..m].iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let dn = 1e-12 * dmax;
            let full = self.work.len() >= m || dmax <= 1e-14 * xmax;
            for (r, row) in p.rows.iter().enumerate() {
                if full || self.in_w[r] || self.skip[r] {
                    continue;
                }
                let ad = row.dot(&self.d[..m]);
                if ad.abs() <= dn {
                    continue;
                }
                if ad > 0.0 && row.hi.is_finite() {
                    let a = ((row.hi - row.dot(&self.x[..m])) / ad).max(0.0);
                    if a < alpha {
                        alpha = a;
                        block = Some((r, 1.0));
                    }
                } else if ad < 0.0 && row.lo.is_finite() {
                    let a = ((row.lo - row.dot(&self.x[..m])) / ad).max(0.0);
                    if a < alpha {
                        alpha = a;
                        block = Some((r, -1.0));
                    }
                }
            }
            if let Some(e) = block {
                // A dependent row holds wherever the working rows do (the iterate and the
                // subproblem's solution): it blocks only by rounding, skip it.
                if !self.push(p, e) {
                    // The working set is unchanged, and so is its subproblem's solution.
                    self.skip[e.0] = true;
                    fresh = true;
                    continue;
                }
                for t in 0..m {
                    self.x[t] += alpha * self.d[t];
                }
                degenerate = alpha == 0.0;
                self.skip[..p.rows.len()]
                    .iter_mut()
                    .for_each(|b| *b = false);
                continue;
            }
            self.x[..m].copy_from_slice(&self.zw[..m]);
            // Drop the most negative multiplier; after a step of length zero (a degenerate
            // vertex, where that rule can cycle) the first negative one in row order (Bland's
            // rule).
            let bland = degenerate;
            let mut worst = None;
            let mut most = lam_tol;
            for k in 0..self.work.len() {
                if p.rows[self.work[k].0].is_equality() {
                    continue;
                }
                if self.lam[k] < most {
                    most = self.lam[k];
                    worst = Some(k);
                    if bland {
                        break;
                    }
                }
            }
            match worst {
                Some(k) => {
                    self.remove(p, k);
                    self.skip[..p.rows.len()]
                        .iter_mut()
                        .for_each(|b| *b = false);
                }
                None => {
                    status = Status::Optimal;
                    break;
                }
            }
        }
        if status == Status::Optimal {
            status = self.canonical(p, lam_tol);
            if status == Status::Optimal {
                self.factored = Some((m, nr));
            }
        }
        self.prev.clear();
        self.prev.extend_from_slice(&self.work);
        status
    }

    /// The final working set in row order, solved from scratch if it was not already in that
    /// order (the loop ends right after the subproblem on the final working set: `zw`, `lam`
    /// are its solution), and the KKT check; on failure the feasible iterate stays.
    fn canonical(&mut self, p: &Problem, lam_tol: f64) -> Status {
        let m = p.m;
        // A working set in row order has the factor computed from scratch in that order, bit
        // for bit (row `k` depends only on the entries `0..=k`).
        if !self.work.is_sorted_by_key(|e| e.0) {
            let mut sorted = std::mem::take(&mut self.scratch);
            sorted.clear();
            sorted.extend_from_slice(&self.work);
            sorted.sort_by_key(|a| a.0);
            self.clear(p.rows.len());
            let mut ok = true;
            for &e in &sorted {
                ok &= self.push(p, e);
            }
            self.scratch = sorted;
            if !ok {
                return Status::Fallback;
            }
            self.eqp(p);
        }
        for _ in 0..2 {
            self.refine(p);
        }
        let z = &self.zw[..m];
        let feasible = p
            .rows
            .iter()
            .all(|r| r.violation(z) <= 1e-12 * (1.0 + r.dot(z).abs()));
        let signs = self
            .work
            .iter()
            .zip(&self.lam)
            .all(|(e, &l)| p.rows[e.0].is_equality() || l >= lam_tol);
        if feasible && signs {
            self.x[..m].copy_from_slice(&self.zw[..m]);
            Status::Optimal
        } else {
            Status::Fallback
        }
    }
}
/// `tmp = L^-1 rhs` for the working set's factor `L` (rows of `chol`, stride `mc`, size `w`).
#[inline]
fn forward(chol: &[f64], mc: usize, w: usize, rhs: &[f64], tmp: &mut [f64]) {
    for k in 0..w {
        let mut v = rhs[k];
        let row = &chol[k * mc..k * mc + k];
        for (l, t) in row.iter().zip(&tmp[..k]) {
            v -= l * t;
        }
        tmp[k] = v / chol[k * mc + k];
    }
}

/// `out = L^-T tmp` with `L^T` stored by columns in `cholt` (stride `mc`, size `w`).
#[inline]
fn backward(cholt: &[f64], mc: usize, w: usize, tmp: &[f64], out: &mut [f64]) {
    for k in (0..w).rev() {
        let mut v = tmp[k];
        let col = &cholt[k * mc + k + 1..k * mc + w];
        for (l, x) in col.iter().zip(&out[k + 1..w]) {
            v -= l * x;
        }
        out[k] = v / cholt[k * mc + k];
    }
}
