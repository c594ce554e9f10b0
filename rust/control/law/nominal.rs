//! The nominal `u_eq` sequence of constrained DITSMPC (docs/CONSTRAINTS.md, keyword `nominal`):
//! the equivalent controls `u_eq_k` of the predicted moves `k = 0, ..., Nc-1`, fixed before the
//! QP's solve so that its torque rows `|u_eq_k + u_mp(t+k)| <= tau_max` stay linear in the
//! moves. `u_eq_0 = u_eq(t)` (eq. 16) is exact in both variants.
//!
//! - `frozen` (default): `u_eq_k = u_eq(t)` for every `k`.
//! - `rolled`: eq. 16 rolled forward on the step's linear model with `u_mp = 0`:
//!
//!   ```text
//!       s_k+1 = A s_k + B (u_eq_k + (CB)^-1 C D_hat)          (D_hat held, eq. 73's convention)
//!       e_k+1 = C s_k+1 - y_r(t+k+1)
//!       h_k+1 = lambda1 e_k+1 + lambda2 F_k,   F_k+1 = F_k + scale sig(e_k+1)^alpha   (eqs. 10-11)
//!       u_eq_k+1 = (CB)^-1 [h_k+1/lambda1 - (lambda2/lambda1) F_k+1 + y_r(t+k+2) - C A s_k+1 - C D_hat]
//!   ```
//!
//!   from `s_0 = s(t)`, `F_0 = F(t)`. Assumptions: the held disturbance enters the state
//!   through the input (`B (CB)^-1 C D_hat`, the one such vector whose output part is the
//!   estimate `C D_hat`); the reference beyond `r(t+1)`, unknown to the controller, is
//!   extrapolated with its last increment, `y_r(t+1+j) = y_r(t+1) + j (y_r(t+1) - y_r(t))`.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use crate::control::surface::SurfaceParams;
use crate::linear::{DiscreteModel, OutputMap, OutputModel};
use crate::plant::{block, FullState};

/// Which nominal `u_eq` sequence the constrained QP's torque and rate rows use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Nominal {
    /// `u_eq_k = u_eq(t)` for every predicted move.
    #[default]
    Frozen,
    /// Eq. 16 rolled forward on the linear model with `u_mp = 0` (module docs).
    Rolled,
}

impl Nominal {
    /// Every variant, in the order of the keyword's documentation.
    pub const ALL: &'static [Nominal] = &[Nominal::Frozen, Nominal::Rolled];

    /// The keyword's value.
    pub fn name(self) -> &'static str {
        match self {
            Nominal::Frozen => "frozen",
            Nominal::Rolled => "rolled",
        }
    }
}

/// What the roll-forward reads of the step (all of it already computed by the controller).
#[derive(Clone, Copy)]
pub struct RollInput<'a, const N: usize, const K: usize> {
    /// The (measured or filtered) state `s(t)` the law used.
    pub s: &'a FullState<N, K>,
    /// `F(t)` of eq. 11 (before any anti-windup of this step).
    pub f: &'a SVector<f64, N>,
    /// `y_r(t)` and `y_r(t+1)`.
    pub y_r: &'a SVector<f64, N>,
    pub y_r_next: &'a SVector<f64, N>,
    /// The estimate `C D_hat` used in eq. 16 at this step.
    pub cd: &'a SVector<f64, N>,
    /// `u_eq(t)`.
    pub u_eq: &'a SVector<f64, N>,
    pub discrete: &'a DiscreteModel<N, K>,
    pub output_model: &'a OutputModel<N, K>,
    pub cb_inv: &'a SMatrix<f64, N, N>,
    pub output: &'a OutputMap<N, K>,
    pub surface: &'a SurfaceParams,
}

/// Writes `u_eq_0, ..., u_eq_{nc-1}` (`nc = out.len() / N`, joint-fastest) rolled forward as in
/// the module docs. No allocation.
pub fn roll<const N: usize, const K: usize>(input: &RollInput<'_, N, K>, out: &mut [f64]) {
    let nc = out.len() / N;
    let lambda1 = input.surface.lambda1;
    let lambda2 = input.surface.lambda2;
    let step = input.y_r_next - input.y_r;
    let dist = input.cb_inv * input.cd;
    let mut x = *input.s;
    let mut f = *input.f;
    let mut u = *input.u_eq;
    out[..N].copy_from_slice(u.as_slice());
    for k in 1..nc {
        let w = u + dist;
        let mut next = FullState::<N, K>::zeros();
        for bi in 0..K {
            let mut v = input.discrete.b[bi] * w;
            for bj in 0..K {
                v += input.discrete.a[bi][bj] * block(&x, bj);
            }
            next.set_column(bi, &v);
        }
        x = next;
        // y_r(t+k) and y_r(t+k+1), extrapolated beyond y_r(t+1).
        let yr_k = input.y_r_next + step * (k - 1) as f64;
        let yr_k1 = input.y_r_next + step * k as f64;
        let e = input.output.measure(&x) - yr_k;
        let h = input.surface.surface(&e, &f);
        f = input.surface.integrate(&e, &f);
        let mut rhs = h / lambda1 - f * (lambda2 / lambda1) + yr_k1;
        for j in 0..K {
            rhs -= input.output_model.ca[j] * block(&x, j);
        }
        rhs -= input.cd;
        u = input.cb_inv * rhs;
        out[k * N..(k + 1) * N].copy_from_slice(u.as_slice());
    }
}
