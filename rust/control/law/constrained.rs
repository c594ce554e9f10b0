//! Constrained DITSMPC (docs/CONSTRAINTS.md): the predictive moves of eqs. 66-70 chosen by a QP
//! that knows the torque and torque-rate limits, instead of clipping after the closed form.
//!
//! Moves `z = [u_mp(t); ...; u_mp(t+Nc-1)]` (move blocking: `u_mp(t+k) = u_mp(t+Nc-1)` for
//! `k >= Nc`), cost eq. 67 halved: `1/2 z^T H z + g^T z` with `H = (Lb^T Lb) (x) P^T P + Y I`,
//! `P = lambda1 CB`, `Lb = L E` (`L` the `N x N` lower-triangular ones, `E` the blocking), and
//! `g = (Lb^T 1) (x) P^T h + lambda1 (Lb^T L 1) (x) P^T G(t-1)` (eq. 73's repeated innovation).
//! Constraints over the control horizon, per joint `i` and `k < Nc`, on
//! `tau_k = u_eq_k + z_k` with the nominal `u_eq_k` frozen at `u_eq(t)` or rolled forward on the
//! linear model (nominal.rs, keyword `nominal`):
//! `|tau_k,i| <= tau_max_i`, `|tau_0,i - tau_prev_i| <= dtau_max_i`,
//! `|tau_k,i - tau_k-1,i| <= dtau_max_i`. `tau_prev` is the torque applied at `t-1` (the gravity
//! torque at the first measured position before the first step), projected onto the torque box
//! (the only case where the two boxes could be disjoint: the rate limit yields to the torque
//! bound). The problem is then always feasible: `tau_k = tau_prev` satisfies every row.

use std::sync::{Mutex, MutexGuard};

use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::{Deserialize, Serialize};

use super::nominal::{self, Nominal, RollInput};
use crate::error::{Error, Result};
use crate::qp::{self, ActiveSet, Problem, Row, Status, NONE};

/// Which QP solver the constrained law uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum QpSolver {
    /// The shipped allocation-free primal active-set method (qp/active_set.rs).
    #[default]
    ActiveSet,
    /// Clarabel (interior point), for reference and comparison.
    Clarabel,
}

/// Largest number of decision variables `n_joints * Nc` accepted (the solver's work per
/// iteration grows as its square, the cap of iterations linearly).
pub const MAX_QP_VARIABLES: usize = 240;

/// What the last constrained step did (for `diagnostics()`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct QpReport {
    /// Active rows: (kind `"tau"` or `"dtau"`, move `k`, joint, side `+1` upper / `-1` lower).
    pub active: Vec<(&'static str, usize, usize, i8)>,
    pub iterations: usize,
    pub status: &'static str,
    /// Whether any step has been solved yet.
    pub solved: bool,
    /// The last step's nominal `u_eq_0, ..., u_eq_{Nc-1}` (joint-fastest), filled when the
    /// report is read (`Controller::constraint_report`), not per step.
    pub nominal: Vec<f64>,
}

/// The constrained step's data: the horizon's part (fixed), the model's part (`H^-1`, cached
/// while `CB` is unchanged), the QP's rows and the solver's workspace, all allocated once.
#[derive(Debug, Clone)]
pub struct ConstrainedDitsmpc<const N: usize> {
    nh: usize,
    nc: usize,
    lambda1: f64,
    y: f64,
    solver: QpSolver,
    tau_max: SVector<f64, N>,
    dtau_max: SVector<f64, N>,
    nominal: Nominal,
    /// The nominal sequence `u_eq_0, ..., u_eq_{Nc-1}` of the last step (joint-fastest;
    /// `nominal = "rolled"` only, written by `roll_nominal` before `solve`).
    u_nom: Vec<f64>,
    /// `u_eq(t)` of the last step (the frozen sequence, for `nominal_sequence`).
    last_u_eq: SVector<f64, N>,
    /// `Lb^T Lb` (`Nc x Nc`, column-major), its eigenvalues and eigenvectors.
    ltl: Vec<f64>,
    eig: Vec<f64>,
    q: Vec<f64>,
    /// `Lb^T 1` and `lambda1 Lb^T L 1`: the gradient's weights.
    wh: Vec<f64>,
    wg: Vec<f64>,
    /// `P = lambda1 CB` of the cached `H^-1`.
    cached: Option<SMatrix<f64, N, N>>,
    hinv: Vec<f64>,
    hess: Vec<f64>,
    hess_norm: f64,
    g: Vec<f64>,
    z0: Vec<f64>,
    feasible: Vec<f64>,
    rows: Vec<Row>,
    active_set: ActiveSet,
    report: QpReport,
}

impl<const N: usize> ConstrainedDitsmpc<N> {
    /// `nh` = N, `nc` = Nc (validated by the law's keywords).
    pub fn new(
        nh: usize,
        nc: usize,
        lambda1: f64,
        y: f64,
        solver: QpSolver,
        tau_max: SVector<f64, N>,
        dtau_max: SVector<f64, N>,
    ) -> Self {
        let lb = super::predictive::blocking(nh, nc);
        let l = DMatrix::from_fn(nh, nh, |i, j| f64::from(u8::from(i >= j)));
        let ltl = lb.transpose() * &lb;
        let eig = ltl.clone().symmetric_eigen();
        let ones = DVector::from_element(nh, 1.0);
        let wh = lb.transpose() * &ones;
        let wg = lb.transpose() * (&l * &ones) * lambda1;
        let m = N * nc;
        Self {
            nh,
            nc,
            lambda1,
            y,
            solver,
            tau_max,
            dtau_max,
            nominal: Nominal::Frozen,
            u_nom: vec![0.0; m],
            last_u_eq: SVector::zeros(),
            ltl: ltl.as_slice().to_vec(),
            eig: eig.eigenvalues.as_slice().to_vec(),
            q: eig.eigenvectors.as_slice().to_vec(),
            wh: wh.as_slice().to_vec(),
            wg: wg.as_slice().to_vec(),
            cached: None,
            hinv: vec![0.0; m * m],
            hess: vec![0.0; m * m],
            hess_norm: 0.0,
            g: vec![0.0; m],
            z0: vec![0.0; m],
            feasible: vec![0.0; m],
            rows: vec![
                Row {
                    i: 0,
                    j: NONE,
                    lo: f64::NEG_INFINITY,
                    hi: f64::INFINITY
                };
                2 * m
            ],
            active_set: ActiveSet::new(m, 2 * m),
            report: QpReport {
                active: Vec::with_capacity(2 * m),
                ..QpReport::default()
            },
        }
    }

    /// Replaces the limits (the random instances of the tests and benchmarks).
    pub fn set_limits(&mut self, tau_max: SVector<f64, N>, dtau_max: SVector<f64, N>) {
        self.tau_max = tau_max;
        self.dtau_max = dtau_max;
    }

    /// The nominal sequence of the QP's rows (`Nominal::Frozen` unless set).
    pub fn with_nominal(mut self, nominal: Nominal) -> Self {
        self.nominal = nominal;
        self
    }

    pub fn nominal(&self) -> Nominal {
        self.nominal
    }

    /// `nominal = "rolled"`: rolls eq. 16 forward on the step's model (nominal.rs) into the
    /// workspace, for the next `solve`. No allocation.
    pub fn roll_nominal<const K: usize>(&mut self, input: &RollInput<'_, N, K>) {
        nominal::roll(input, &mut self.u_nom);
    }

    /// The last step's nominal sequence `u_eq_0, ..., u_eq_{Nc-1}` (joint-fastest).
    pub fn nominal_sequence(&self) -> Vec<f64> {
        match self.nominal {
            Nominal::Rolled => self.u_nom.clone(),
            Nominal::Frozen => (0..self.nc)
                .flat_map(|_| self.last_u_eq.iter().copied())
                .collect(),
        }
    }

    pub fn variables(&self) -> usize {
        N * self.nc
    }

    /// Forgets the solver's warm start and the report (`reset`).
    pub fn forget(&mut self) {
        self.active_set.forget();
        self.report.active.clear();
        self.report.iterations = 0;
        self.report.status = "";
        self.report.solved = false;
    }

    pub fn report(&self) -> &QpReport {
        &self.report
    }

    /// `H` and `H^-1` for `P = lambda1 CB`, via `Lb^T Lb = Q diag(l) Q^T`:
    /// `H^-1 = sum_p (q_p q_p^T) (x) (l_p P^T P + Y I)^-1`.
    fn factor(&mut self, p: &SMatrix<f64, N, N>) -> Result<()> {
        let (nc, m) = (self.nc, N * self.nc);
        let ptp = p.transpose() * p;
        self.hinv.iter_mut().for_each(|v| *v = 0.0);
        for e in 0..nc {
            let mut mp = ptp * self.eig[e];
            for i in 0..N {
                mp[(i, i)] += self.y;
            }
            let inv = mp
                .cholesky()
                .map(|c| c.inverse())
                .filter(|v| v.iter().all(|x| x.is_finite()))
                .ok_or_else(|| {
                    Error::model(
                        "CB",
                        "the constrained QP's Hessian Phi^T Phi + Y I is not positive definite (C B singular with Y = 0)",
                    )
                })?;
            for l in 0..nc {
                let ql = self.q[e * nc + l];
                for k in 0..nc {
                    let w = self.q[e * nc + k] * ql;
                    for j in 0..N {
                        for i in 0..N {
                            self.hinv[(l * N + j) * m + k * N + i] += w * inv[(i, j)];
                        }
                    }
                }
            }
        }
        let mut norm = 0.0f64;
        for c in 0..m {
            let mut row_sum = 0.0;
            for r in 0..m {
                let (k, i, l, j) = (r / N, r % N, c / N, c % N);
                let mut v = self.ltl[l * nc + k] * ptp[(i, j)];
                if r == c {
                    v += self.y;
                }
                self.hess[c * m + r] = v;
                row_sum += v.abs();
            }
            norm = norm.max(row_sum);
        }
        self.hess_norm = norm;
        self.cached = Some(*p);
        Ok(())
    }

    /// The torque of one constrained step and, per joint, whether a bound of the applied
    /// torque is active (anti-windup: such a joint keeps `F(t-1)`). `raw` is the unconstrained
    /// law's torque `u_eq + u_mp` (eq. 76), returned bit for bit when the unconstrained moves
    /// are feasible and `Nc = N`; `u_eq` is `u_eq(t)` (eq. 16); `tau_prev` the previous torque.
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        cb: &SMatrix<f64, N, N>,
        u_eq: &SVector<f64, N>,
        raw: &SVector<f64, N>,
        h: &SVector<f64, N>,
        innovation: &SVector<f64, N>,
        tau_prev: &SVector<f64, N>,
    ) -> Result<(SVector<f64, N>, [bool; N])> {
        let p = cb * self.lambda1;
        let same_hinv = self.cached == Some(p);
        if !same_hinv {
            self.factor(&p)?;
        }
        let (nc, m) = (self.nc, N * self.nc);
        let pth = p.transpose() * h;
        let ptg = p.transpose() * innovation;
        for k in 0..nc {
            for i in 0..N {
                self.g[k * N + i] = self.wh[k] * pth[i] + self.wg[k] * ptg[i];
            }
        }
        // `z0 = -H^-1 g` column by column (each entry summed in the same order as row by row).
        self.z0.iter_mut().for_each(|v| *v = 0.0);
        for (col, &gc) in self.hinv.chunks_exact(m).zip(&self.g) {
            for (v, &h) in self.z0.iter_mut().zip(col) {
                *v -= h * gc;
            }
        }
        let (t, d) = (self.tau_max, self.dtau_max);
        let (t, d) = (&t, &d);
        // The rule for disjoint boxes: the rate limit is measured from the admissible torque
        // nearest to the previous one.
        let tp = SVector::<f64, N>::from_fn(|i, _| tau_prev[i].clamp(-t[i], t[i]));
        self.last_u_eq = *u_eq;
        self.build_rows(u_eq, &tp);
        let gmax = self.g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let zmax = self
            .z0
            .iter()
            .chain(&self.feasible)
            .fold(0.0f64, |a, v| a.max(v.abs()));
        let problem = Problem {
            m,
            hinv: &self.hinv,
            z0: &self.z0,
            rows: &self.rows,
            feasible: &self.feasible,
            grad_scale: gmax + self.hess_norm * zmax,
            same_hinv,
        };
        let mut freeze = [false; N];
        self.report.active.clear();
        self.report.solved = true;
        let first: SVector<f64, N> = match self.solver {
            QpSolver::ActiveSet => {
                let status = self.active_set.solve(&problem, true);
                self.report.iterations = self.active_set.iterations();
                self.report.status = match status {
                    Status::Unconstrained => "unconstrained",
                    Status::Optimal => "optimal",
                    Status::IterationCap => "iteration_cap",
                    Status::Fallback => "fallback",
                };
                if status == Status::Unconstrained && nc == self.nh {
                    return Ok((clamp(raw, &tp, d, t), freeze));
                }
                for &(r, side) in self.active_set.active() {
                    let (k, i) = ((r / 2) / N, (r / 2) % N);
                    let kind = if r % 2 == 0 { "tau" } else { "dtau" };
                    self.report.active.push((kind, k, i, side as i8));
                    if k == 0 {
                        freeze[i] = true;
                    }
                }
                SVector::from_column_slice(&self.active_set.solution(m)[..N])
            }
            QpSolver::Clarabel => {
                let sol = qp::reference::solve(m, &self.hess, &self.g, &self.rows)?;
                self.report.iterations = sol.iterations as usize;
                self.report.status = "clarabel";
                let tol = 1e-9;
                for (r, row) in self.rows.iter().enumerate() {
                    let v = row.dot(&sol.x);
                    let scale = 1.0 + v.abs();
                    for (side, bound) in [(1i8, row.hi), (-1, row.lo)] {
                        if bound.is_finite() && (v - bound).abs() <= tol * scale {
                            let (k, i) = ((r / 2) / N, (r / 2) % N);
                            let kind = if r % 2 == 0 { "tau" } else { "dtau" };
                            self.report.active.push((kind, k, i, side));
                            if k == 0 {
                                freeze[i] = true;
                            }
                            break;
                        }
                    }
                }
                if self.report.active.is_empty() && nc == self.nh {
                    return Ok((clamp(raw, &tp, d, t), freeze));
                }
                SVector::from_column_slice(&sol.x[..N])
            }
        };
        // The applied torque never leaves the boxes, whatever the solver returned (a no-op up
        // to rounding for an optimal or capped active-set solve, whose iterates are feasible).
        let tau = clamp(&(u_eq + first), &tp, d, t);
        if !tau.iter().all(|v| v.is_finite()) {
            return Err(Error::parameter(
                "s",
                "the constrained QP produced a non-finite torque at this state",
            ));
        }
        Ok((tau, freeze))
    }

    /// The rows on `tau_k = u_eq_k + z_k` for the nominal sequence in use: frozen
    /// (`u_eq_k = u_eq(t)`) or rolled (`u_nom`, `roll_nominal`). Torque rows
    /// `-t - u_eq_k <= z_k <= t - u_eq_k`, rate rows
    /// `-d - (u_eq_k - u_eq_k-1) <= z_k - z_k-1 <= d - (u_eq_k - u_eq_k-1)` (the difference is 0
    /// when frozen); `tau_k = tp` (every `k`) is feasible, and is stored as the starting point.
    fn build_rows(&mut self, u_eq: &SVector<f64, N>, tp: &SVector<f64, N>) {
        let rolled = self.nominal == Nominal::Rolled;
        let Self {
            tau_max: t,
            dtau_max: d,
            u_nom,
            rows,
            feasible,
            nc,
            ..
        } = self;
        let nominal = |j: usize, i: usize| if rolled { u_nom[j] } else { u_eq[i] };
        for k in 0..*nc {
            for i in 0..N {
                let j = k * N + i;
                let u = nominal(j, i);
                rows[2 * j] = Row {
                    i: j,
                    j: NONE,
                    lo: -t[i] - u,
                    hi: t[i] - u,
                };
                // Torque fixed at zero: the rate rows are redundant (and would be dependent).
                let (lo, hi) = if t[i] == 0.0 && d[i] == 0.0 {
                    (f64::NEG_INFINITY, f64::INFINITY)
                } else if k == 0 {
                    (tp[i] - d[i] - u, tp[i] + d[i] - u)
                } else if rolled {
                    let du = u - nominal(j - N, i);
                    (-d[i] - du, d[i] - du)
                } else {
                    (-d[i], d[i])
                };
                rows[2 * j + 1] = Row {
                    i: j,
                    j: if k == 0 { NONE } else { j - N },
                    lo,
                    hi,
                };
                feasible[j] = tp[i] - u;
            }
        }
    }

    /// The problem of the last step, for tests: `(H, g, rows)`.
    pub fn last_problem(&self) -> (&[f64], &[f64], &[Row]) {
        (&self.hess, &self.g, &self.rows)
    }

    /// The shipped solver's last solution (all moves).
    pub fn last_solution(&self) -> &[f64] {
        self.active_set.solution(self.variables())
    }

    /// The shipped solver's last working set (row, side) and its multipliers.
    pub fn last_active(&self) -> (&[(usize, f64)], &[f64]) {
        (self.active_set.active(), self.active_set.multipliers())
    }

    /// The unconstrained moves `-H^-1 g` of the last step.
    pub fn last_unconstrained(&self) -> &[f64] {
        &self.z0
    }
}

/// `tau` inside the rate box around `tp` and then the torque box (the torque bound wins); the
/// identity on a torque inside both.
fn clamp<const N: usize>(
    tau: &SVector<f64, N>,
    tp: &SVector<f64, N>,
    d: &SVector<f64, N>,
    t: &SVector<f64, N>,
) -> SVector<f64, N> {
    SVector::from_fn(|i, _| tau[i].clamp(tp[i] - d[i], tp[i] + d[i]).clamp(-t[i], t[i]))
}

/// The constrained step behind a lock, so that the controller's read-only step can use its
/// workspace; the warm start inside is a hint (qp/active_set.rs), so a copy (`Clone`) or a
/// restored controller continues bit for bit. Equality compares the configuration only.
#[derive(Debug)]
pub struct QpCell<const N: usize>(Mutex<Box<ConstrainedDitsmpc<N>>>);

impl<const N: usize> QpCell<N> {
    pub fn new(stage: ConstrainedDitsmpc<N>) -> Self {
        Self(Mutex::new(Box::new(stage)))
    }

    pub fn lock(&self) -> MutexGuard<'_, Box<ConstrainedDitsmpc<N>>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

impl<const N: usize> Clone for QpCell<N> {
    fn clone(&self) -> Self {
        Self::new((**self.lock()).clone())
    }
}

impl<const N: usize> PartialEq for QpCell<N> {
    fn eq(&self, other: &Self) -> bool {
        if std::ptr::eq(self, other) {
            return true;
        }
        let (a, b) = (self.lock(), other.lock());
        (
            a.nh, a.nc, a.lambda1, a.y, a.solver, a.tau_max, a.dtau_max, a.nominal,
        ) == (
            b.nh, b.nc, b.lambda1, b.y, b.solver, b.tau_max, b.dtau_max, b.nominal,
        )
    }
}
