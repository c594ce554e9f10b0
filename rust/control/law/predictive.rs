//! The closed-form predictive gain of DITSMPC (eqs. 66-74).
//!
//! With `P = lambda1 CB`, `Phi = L (x) P` (`L` the `Nh x Nh` lower-triangular matrix of ones),
//! `Psi = 1 (x) I`, `Gamma = L (x) lambda1 I`, and the future innovations taken equal to the last
//! one (eq. 73), the first block of eq. 74 is `u_mp = -K_h h(t) - K_g G(t-1)`. Diagonalising
//! `L^T L = Q diag(l) Q^T` once per horizon turns `(Phi^T Phi + Y I)^-1` into `Nh` small
//! `n x n` solves:
//!
//! `K_h = sum_k a_k (l_k P^T P + Y I)^-1 P^T`, `a = Q[0, :] .* (Q^T L^T 1)`,
//! `K_g = sum_k b_k (l_k P^T P + Y I)^-1 P^T`, `b = lambda1 Q[0, :] .* (Q^T L^T L 1)`.
//!
//! On two joints the sum has a closed form without any factorization (`gains_2x2`); on more,
//! each term is a Cholesky solve.
//!
//! The dense `2nNh x 2nNh` formula is kept in the tests as the oracle.

use nalgebra::{DMatrix, DVector, SMatrix};

use crate::error::{Error, Result};
use crate::linear::binary::{exponent, power_of_two};

/// The horizon's part of the gain: independent of the model, computed once per (Nh, lambda1).
#[derive(Debug, Clone, PartialEq)]
pub struct PredictiveHorizon {
    /// Eigenvalues `l_k` of `L^T L` (all > 0).
    eigenvalues: Vec<f64>,
    /// The largest of them (the closed form's scale).
    max_eigenvalue: f64,
    /// `[l_k, a_k, a_k l_k, b_k, b_k l_k]` for two eigenvalues at a time (lane `t` of each
    /// entry is eigenvalue `2i + t`; an odd count is padded with a term of zero weight at
    /// `l_max`): the closed form's loop reads one row per two terms.
    terms_2x2: Vec<[[f64; 2]; 5]>,
    /// Weights `a_k` of `K_h`.
    weight_h: Vec<f64>,
    /// Weights `b_k` of `K_g` (they include `lambda1`, from `Gamma`).
    weight_g: Vec<f64>,
    /// The control weight `Y` of eq. 67.
    y_weight: f64,
}

/// The two `n x n` gains of `u_mp = -K_h h - K_g G`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictiveGains<const N: usize> {
    pub k_h: SMatrix<f64, N, N>,
    pub k_g: SMatrix<f64, N, N>,
}

impl<const N: usize> Default for PredictiveGains<N> {
    fn default() -> Self {
        Self {
            k_h: SMatrix::zeros(),
            k_g: SMatrix::zeros(),
        }
    }
}

/// `Lb = L E`: entry `(r, c)` counts the steps `k <= r` whose move is block `c`
/// (`min(k, Nc - 1) = c`).
pub fn blocking(horizon: usize, control: usize) -> DMatrix<f64> {
    DMatrix::from_fn(horizon, control, |r, c| {
        if c + 1 < control {
            f64::from(u8::from(r >= c))
        } else if r + 1 >= control {
            (r + 2 - control) as f64
        } else {
            0.0
        }
    })
}

impl PredictiveHorizon {
    /// `horizon` = Nh >= 1, `lambda1` > 0, `y_weight` = Y >= 0 (validated by the caller's config).
    pub fn new(horizon: usize, lambda1: f64, y_weight: f64) -> Self {
        Self::blocked(horizon, horizon, lambda1, y_weight)
    }

    /// The gain with move blocking over `control` = Nc in `[1, Nh]` moves.
    pub fn blocked(horizon: usize, control: usize, lambda1: f64, y_weight: f64) -> Self {
        let l = DMatrix::from_fn(horizon, horizon, |i, j| if i >= j { 1.0 } else { 0.0 });
        let lb = if control == horizon {
            l.clone()
        } else {
            blocking(horizon, control)
        };
        let ltl = lb.transpose() * &lb;
        let eig = ltl.clone().symmetric_eigen();
        let q = &eig.eigenvectors;
        let ones = DVector::from_element(horizon, 1.0);
        let lt1 = lb.transpose() * &ones;
        let ltl1 = lb.transpose() * (&l * &ones);
        let a = q.transpose() * lt1;
        let b = q.transpose() * ltl1 * lambda1;
        let eigenvalues: Vec<f64> = eig.eigenvalues.iter().copied().collect();
        let weight_h: Vec<f64> = (0..control).map(|k| q[(0, k)] * a[k]).collect();
        let weight_g: Vec<f64> = (0..control).map(|k| q[(0, k)] * b[k]).collect();
        let max_eigenvalue = eig.eigenvalues.max();
        let term = |k: usize| match (eigenvalues.get(k), weight_h.get(k), weight_g.get(k)) {
            (Some(&l), Some(&a), Some(&b)) => [l, a, a * l, b, b * l],
            _ => [max_eigenvalue, 0.0, 0.0, 0.0, 0.0],
        };
        let terms_2x2 = (0..control.div_ceil(2))
            .map(|i| {
                let (even, odd) = (term(2 * i), term(2 * i + 1));
                std::array::from_fn(|j| [even[j], odd[j]])
            })
            .collect();
        Self {
            max_eigenvalue,
            eigenvalues,
            weight_h,
            weight_g,
            terms_2x2,
            y_weight,
        }
    }

    /// `K_h`, `K_g` for `CB` (eq. 74). Fails if some `l_k P^T P + Y I` is not positive definite,
    /// which happens only for a singular `CB` with `Y = 0` (or one so close to it, or so large
    /// or small, that the sum cannot be formed in doubles).
    pub fn gains<const N: usize>(
        &self,
        cb: &SMatrix<f64, N, N>,
        lambda1: f64,
    ) -> Result<PredictiveGains<N>> {
        if N == 2 {
            if let Some(g) = self.gains_2x2(cb, lambda1) {
                return g;
            }
        }
        self.gains_cholesky(cb, lambda1)
    }

    /// The two-joint gains in closed form. With `P = lambda1 CB`, `d = det P` and
    /// `f = ||P||_F^2`, `det(l P^T P + Y I) = l^2 d^2 + l Y f + Y^2`, a sum of non-negative
    /// terms (no cancellation, unlike `det(P^T P)` formed from `P^T P`), and
    /// `adj(P^T P) P^T = d adj(P)`, so that
    ///
    /// `sum_k w_k (l_k P^T P + Y I)^-1 P^T = (sum_k w_k l_k / det_k) d adj(P) + Y (sum_k w_k / det_k) P^T`:
    ///
    /// one division per eigenvalue instead of a factorization and two triangular solves (111 ns
    /// against 28 ns on the stable preset's `Nh = 10`, BENCHMARKS.md). `d`, `f` and `Y` are
    /// divided by the power of two `t` nearest below `max(Y, l_max f)`, which changes no bit
    /// where nothing over- or underflows and keeps every `det_k / t^2` in `(0, 9)`. `None` (the
    /// Cholesky path decides) when that scale is not a normal double (`P = 0` with `Y = 0`,
    /// non-finite `Y`, subnormal or huge magnitudes); a NaN in `CB` is refused here as not
    /// positive definite.
    ///
    /// Like the Cholesky route, this refuses a singular `CB` with `Y = 0` only when it is
    /// singular in floating point (`det P` rounds to 0); a `CB` singular in exact arithmetic
    /// whose computed `det P` is a rounding error gets huge finite gains. `PreparedModel::new`
    /// refuses such a `CB` before, by its condition number (`max_condition`).
    #[inline(always)]
    fn gains_2x2<const N: usize>(
        &self,
        cb: &SMatrix<f64, N, N>,
        lambda1: f64,
    ) -> Option<Result<PredictiveGains<N>>> {
        let p = cb * lambda1;
        let (p11, p21, p12, p22) = (p[(0, 0)], p[(1, 0)], p[(0, 1)], p[(1, 1)]);
        let f = p11 * p11 + p21 * p21 + p12 * p12 + p22 * p22;
        let y = self.y_weight;
        let scale = y.max(self.max_eigenvalue * f);
        if !(f64::MIN_POSITIVE..f64::MAX).contains(&scale) || !y.is_finite() {
            return None;
        }
        // `t <= scale < 2t`; `1 / t` is a normal power of two for every normal `scale < 2^1023`.
        let exp = exponent(scale);
        if exp >= 1023 {
            return None;
        }
        let inv_t = power_of_two(-exp);
        let d = (p11 * p22 - p12 * p21) * inv_t;
        let (f, y) = (f * inv_t, y * inv_t);
        let (mut h0, mut h1, mut g0, mut g1) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
        for [l, a, al, b, bl] in &self.terms_2x2 {
            let det: [f64; 2] = std::array::from_fn(|t| {
                let ld = l[t] * d;
                ld * ld + l[t] * y * f + y * y
            });
            // Subnormal (or NaN): `P` singular to working precision with a negligible `Y`.
            let normal = |v: f64| v >= f64::MIN_POSITIVE;
            if !(normal(det[0]) & normal(det[1])) {
                return Some(Err(not_positive_definite()));
            }
            let r = det.map(|v| 1.0 / v);
            for t in 0..2 {
                h0[t] += a[t] * r[t];
                h1[t] += al[t] * r[t];
                g0[t] += b[t] * r[t];
                g1[t] += bl[t] * r[t];
            }
        }
        let (h0, h1, g0, g1) = (h0[0] + h0[1], h1[0] + h1[1], g0[0] + g0[1], g1[0] + g1[1]);
        let gain = |s0: f64, s1: f64| {
            let (c_adj, c_t) = (s1 * d * inv_t, y * s0 * inv_t);
            SMatrix::<f64, N, N>::from_fn(|i, j| match (i, j) {
                (0, 0) => c_adj * p22 + c_t * p11,
                (0, 1) => -c_adj * p12 + c_t * p21,
                (1, 0) => -c_adj * p21 + c_t * p12,
                _ => c_adj * p11 + c_t * p22,
            })
        };
        Some(Ok(PredictiveGains {
            k_h: gain(h0, h1),
            k_g: gain(g0, g1),
        }))
    }

    /// The gains by one Cholesky solve per eigenvalue.
    ///
    /// The `Nh` factorizations and solves run on stack arrays with fixed loop bounds, two
    /// eigenvalues side by side; per entry they repeat, operation for operation, nalgebra's
    /// `cholesky()` and `solve()` (`gains_nalgebra`, the test oracle), so the gains are the
    /// same bits.
    #[inline(never)]
    pub fn gains_cholesky<const N: usize>(
        &self,
        cb: &SMatrix<f64, N, N>,
        lambda1: f64,
    ) -> Result<PredictiveGains<N>> {
        // nalgebra's dot product switches to eight accumulators from eight terms on (a back
        // substitution row of `N - 1` terms), which `solve_sum` does not repeat.
        if N > UNROLLED_MAX {
            return self.gains_nalgebra(cb, lambda1);
        }
        let p = cb * lambda1;
        let pt = p.transpose();
        let ptp = pt * p;
        self.solve_sum(&ptp, &pt).ok_or_else(not_positive_definite)
    }

    /// `sum_k w_k (l_k P^T P + Y I)^-1 P^T` for both weights, in nalgebra's order of
    /// operations; `None` when a factorization meets a pivot that is not positive.
    ///
    /// Two eigenvalues at a time, one per lane of `[f64; LANES]`: the compiler packs the lanes
    /// (one `divpd`/`sqrtpd` for two divisions or roots), and the divider's throughput is what
    /// bounds this function on small `N`. An odd last eigenvalue fills both lanes and is added
    /// once; the sums over `k` keep their order (lane 0, then lane 1).
    // Index loops: each line is one of nalgebra's operations on entry `(i, j)` of lane `t`.
    #[allow(clippy::needless_range_loop)]
    #[inline]
    fn solve_sum<const N: usize>(
        &self,
        ptp: &SMatrix<f64, N, N>,
        pt: &SMatrix<f64, N, N>,
    ) -> Option<PredictiveGains<N>> {
        let mut sum_h = [[0.0f64; N]; N];
        let mut sum_g = [[0.0f64; N]; N];
        for ((l, w_h), w_g) in self
            .eigenvalues
            .chunks(LANES)
            .zip(self.weight_h.chunks(LANES))
            .zip(self.weight_g.chunks(LANES))
        {
            let l: [f64; LANES] = std::array::from_fn(|t| l[t.min(l.len() - 1)]);
            // `m = l P^T P + Y I`, lower triangle, column-major (`c[j][i]` = entry `(i, j)`);
            // the factor `L` overwrites it (`Cholesky::new`: the upper triangle is never read).
            let mut c = [[[0.0f64; LANES]; N]; N];
            for j in 0..N {
                for i in j..N {
                    for t in 0..LANES {
                        c[j][i][t] = ptp[(i, j)] * l[t];
                    }
                }
                for t in 0..LANES {
                    c[j][j][t] += self.y_weight;
                }
            }
            for j in 0..N {
                for k in 0..j {
                    // `col_j[j..].axpy(-L[j][k], col_k[j..], 1)`.
                    let f = c[k][j];
                    for i in j..N {
                        for t in 0..LANES {
                            c[j][i][t] += -f[t] * c[k][i][t];
                        }
                    }
                }
                // nalgebra refuses a zero pivot, then one whose square root fails (< 0, NaN).
                let d = c[j][j];
                if !d.iter().all(|&v| v > 0.0) {
                    return None;
                }
                let s = d.map(f64::sqrt);
                c[j][j] = s;
                for i in j + 1..N {
                    for t in 0..LANES {
                        c[j][i][t] /= s[t];
                    }
                }
            }
            // `L L^T X = P^T`, one right-hand side per column of `x[i][col]`.
            let mut x = [[[0.0f64; LANES]; N]; N];
            for i in 0..N {
                for col in 0..N {
                    x[i][col] = [pt[(i, col)]; LANES];
                }
            }
            // Forward: `b_i /= L_ii`, then `b[i+1..].axpy(-b_i, L[i+1.., i], 1)`.
            for i in 0..N {
                for col in 0..N {
                    for t in 0..LANES {
                        x[i][col][t] /= c[i][i][t];
                    }
                }
                for r in i + 1..N {
                    let l_ri = c[i][r];
                    for col in 0..N {
                        for t in 0..LANES {
                            x[r][col][t] += -x[i][col][t] * l_ri[t];
                        }
                    }
                }
            }
            // Backward with `L^T`: `b_i = (b_i - L[i+1.., i] . b[i+1..]) / L_ii`, the dot
            // product summed from `0.0` in index order (fewer than eight terms).
            for i in (0..N).rev() {
                for col in 0..N {
                    let mut dot = [0.0f64; LANES];
                    for k in i + 1..N {
                        for t in 0..LANES {
                            dot[t] += c[i][k][t] * x[k][col][t];
                        }
                    }
                    for t in 0..LANES {
                        x[i][col][t] = (x[i][col][t] - dot[t]) / c[i][i][t];
                    }
                }
            }
            for (t, (&a, &b)) in w_h.iter().zip(w_g).enumerate() {
                for i in 0..N {
                    for col in 0..N {
                        sum_h[i][col] += x[i][col][t] * a;
                        sum_g[i][col] += x[i][col][t] * b;
                    }
                }
            }
        }
        Some(PredictiveGains {
            k_h: SMatrix::from_fn(|i, col| sum_h[i][col]),
            k_g: SMatrix::from_fn(|i, col| sum_g[i][col]),
        })
    }

    /// `gains_cholesky` with nalgebra's `cholesky()` and `solve()`: the reference it reproduces
    /// bit for bit (tested), and the path taken for `N > UNROLLED_MAX`.
    pub(crate) fn gains_nalgebra<const N: usize>(
        &self,
        cb: &SMatrix<f64, N, N>,
        lambda1: f64,
    ) -> Result<PredictiveGains<N>> {
        let p = cb * lambda1;
        let pt = p.transpose();
        let ptp = pt * p;
        let mut k_h = SMatrix::<f64, N, N>::zeros();
        let mut k_g = SMatrix::<f64, N, N>::zeros();
        for ((&l, &a), &b) in self
            .eigenvalues
            .iter()
            .zip(&self.weight_h)
            .zip(&self.weight_g)
        {
            let mut m = ptp * l;
            for i in 0..N {
                m[(i, i)] += self.y_weight;
            }
            let Some(chol) = m.cholesky() else {
                return Err(not_positive_definite());
            };
            let solved = chol.solve(&pt);
            k_h += solved * a;
            k_g += solved * b;
        }
        Ok(PredictiveGains { k_h, k_g })
    }
}

/// Largest `N` on which `gains` uses its own loops (nalgebra's beyond).
const UNROLLED_MAX: usize = 8;

/// Eigenvalues factorized side by side in `solve_sum`.
const LANES: usize = 2;

#[cold]
fn not_positive_definite() -> Error {
    Error::model(
        "CB",
        "Phi^T Phi + Y I is not positive definite (C B singular with Y = 0, or C B too large or small)",
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, SVector};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The dense formula `V (Phi^T Phi + Y I)^-1 Phi^T [Psi, Gamma 1]` with explicit blocks,
    /// and the condition number of the matrix it inverts.
    fn dense(
        cb: &Matrix2<f64>,
        lambda1: f64,
        y: f64,
        nh: usize,
    ) -> (Matrix2<f64>, Matrix2<f64>, f64) {
        let n = 2;
        let big = n * nh;
        let mut phi = DMatrix::zeros(big, big);
        let mut gamma = DMatrix::zeros(big, big);
        let mut psi = DMatrix::zeros(big, n);
        for i in 0..nh {
            for j in 0..=i {
                phi.view_mut((i * n, j * n), (n, n))
                    .copy_from(&(cb * lambda1));
                gamma
                    .view_mut((i * n, j * n), (n, n))
                    .copy_from(&(Matrix2::identity() * lambda1));
            }
            psi.view_mut((i * n, 0), (n, n))
                .copy_from(&Matrix2::identity());
        }
        let hess = phi.transpose() * &phi + DMatrix::identity(big, big) * y;
        let sv = hess.clone().singular_values();
        let cond = sv.max() / sv.min();
        let w = hess.lu().solve(&phi.transpose()).unwrap();
        let kh = (&w * &psi).rows(0, n).into_owned();
        let kg = (&w * &gamma * &psi).rows(0, n).into_owned();
        (
            Matrix2::from_column_slice(kh.as_slice()),
            Matrix2::from_column_slice(kg.as_slice()),
            cond,
        )
    }

    #[test]
    fn closed_form_equals_dense_formula() {
        let cbs = [
            Matrix2::new(4.0e-6, -1.5e-6, -1.5e-6, 9.0e-6),
            Matrix2::new(1.0, 0.2, -0.3, 0.8),
            Matrix2::new(2.0e-3, 1.0e-3, 0.0, 5.0e-4),
        ];
        for cb in &cbs {
            for &nh in &[1usize, 2, 10, 30] {
                for &y in &[0.0, 1e-3, 1.0, 4500.0] {
                    let lambda1 = 0.975;
                    let g = PredictiveHorizon::new(nh, lambda1, y)
                        .gains(cb, lambda1)
                        .unwrap();
                    let (kh, kg, cond) = dense(cb, lambda1, y, nh);
                    let tol = 1e-13 * cond;
                    let rel_h = (g.k_h - kh).norm() / kh.norm();
                    let rel_g = (g.k_g - kg).norm() / kg.norm();
                    assert!(
                        rel_h <= tol,
                        "K_h: N={nh} Y={y} cb={cb} rel {rel_h:e} > {tol:e}"
                    );
                    assert!(
                        rel_g <= tol,
                        "K_g: N={nh} Y={y} cb={cb} rel {rel_g:e} > {tol:e}"
                    );
                }
            }
        }
    }

    /// A random `N x N` `CB` of one of several kinds: well scaled, entries spread over many
    /// decades, a whole matrix very large or very small, near-singular (rank one plus a
    /// perturbation down to 1e-16), exactly singular, or with tiny or huge rows.
    fn random_cb<const N: usize>(rng: &mut ChaCha8Rng, kind: u32) -> SMatrix<f64, N, N> {
        let mut uniform = || rng.random::<f64>() * 2.0 - 1.0;
        let mut m = SMatrix::<f64, N, N>::from_fn(|_, _| uniform());
        match kind {
            0 => {}
            1 => m
                .iter_mut()
                .for_each(|v| *v *= 10f64.powf(12.0 * uniform())),
            2 => m *= 10f64.powf(150.0 * uniform()),
            3 => {
                let u = SVector::<f64, N>::from_fn(|_, _| uniform());
                let v = SVector::<f64, N>::from_fn(|_, _| uniform());
                m = u * v.transpose() + m * 10f64.powf(-16.0 * (uniform() + 1.0) / 2.0);
            }
            4 => {
                let u = SVector::<f64, N>::from_fn(|_, _| uniform());
                let v = SVector::<f64, N>::from_fn(|_, _| uniform());
                m = u * v.transpose();
            }
            _ => {
                for mut row in m.row_iter_mut() {
                    row *= 10f64.powf(40.0 * uniform());
                }
            }
        }
        m
    }

    /// One random gain problem, `(nh, nc, lambda1, y, horizon, cb)`: case `case` of a sweep
    /// over horizons `nh`, move blocking `nc`, `lambda1`, `Y` (zero to 1e200) and the kinds of
    /// `random_cb`.
    type Case<const N: usize> = (
        usize,
        usize,
        f64,
        f64,
        PredictiveHorizon,
        SMatrix<f64, N, N>,
    );

    fn draw_case<const N: usize>(case: usize, rng: &mut ChaCha8Rng) -> Case<N> {
        let nh = [1usize, 2, 3, 10, 25][case % 5];
        let nc = 1 + rng.random_range(0..nh);
        let lambda1 = [0.975, 1.0, 0.3, 7.5][case / 5 % 4];
        let y = [0.0, 1e-300, 1e-12, 1e-3, 1.0, 4500.0, 1e200][case / 20 % 7];
        let horizon = PredictiveHorizon::blocked(nh, nc, lambda1, y);
        (
            nh,
            nc,
            lambda1,
            y,
            horizon,
            random_cb::<N>(rng, (case / 140 % 6) as u32),
        )
    }

    /// Equal bits, NaN standing for any NaN (its payload is the hardware's choice).
    fn same_bits<const N: usize>(a: &SMatrix<f64, N, N>, b: &SMatrix<f64, N, N>) -> bool {
        a.iter()
            .zip(b.iter())
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
    }

    fn unrolled_equals_nalgebra<const N: usize>(seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut failures = 0;
        let mut compared = 0;
        for case in 0..600 {
            let (nh, nc, lambda1, y, horizon, cb) = draw_case::<N>(case, &mut rng);
            let fast = horizon.gains_cholesky(&cb, lambda1);
            let reference = horizon.gains_nalgebra(&cb, lambda1);
            match (&fast, &reference) {
                (Ok(f), Ok(r)) => {
                    compared += 1;
                    assert!(
                        same_bits(&f.k_h, &r.k_h) && same_bits(&f.k_g, &r.k_g),
                        "N={N} case {case} Nh={nh} Nc={nc} Y={y:e} cb={cb}: {f:?} != {r:?}"
                    );
                }
                (
                    Err(Error::Model {
                        name: a,
                        message: b,
                    }),
                    Err(Error::Model {
                        name: c,
                        message: d,
                    }),
                ) => {
                    assert_eq!((a, b), (c, d));
                    failures += 1;
                }
                _ => panic!("N={N} case {case} Y={y:e} cb={cb}: {fast:?} against {reference:?}"),
            }
        }
        // A zero `CB` without weight: both refuse it.
        let zero = PredictiveHorizon::new(4, 1.0, 0.0);
        for g in [
            zero.gains(&SMatrix::<f64, N, N>::zeros(), 1.0),
            zero.gains_cholesky(&SMatrix::<f64, N, N>::zeros(), 1.0),
            zero.gains_nalgebra(&SMatrix::<f64, N, N>::zeros(), 1.0),
        ] {
            assert!(matches!(g, Err(Error::Model { .. })));
        }
        assert!(
            compared > 300,
            "N={N}: {compared} compared, {failures} refused"
        );
    }

    /// The two-joint closed form against nalgebra's Cholesky solves, over every kind of
    /// `CB` and weight: normwise within `64 eps cond`, `cond` the largest condition number of
    /// the `l_k P^T P + Y I` (the Cholesky path's own error bound); refused by both, or (only
    /// where `cond` or the scale of `P` is beyond what doubles resolve) by one.
    #[test]
    fn closed_form_2x2_agrees_with_cholesky() {
        let mut rng = ChaCha8Rng::seed_from_u64(22);
        let (mut compared, mut tight) = (0, 0);
        let mut worst = 0.0f64;
        for case in 0..4200 {
            let (nh, nc, lambda1, y, horizon, cb) = draw_case::<2>(case, &mut rng);
            let sv = (cb * lambda1).singular_values();
            let (lo, hi) = (horizon.eigenvalues.iter().copied())
                .fold((f64::INFINITY, 0.0f64), |(lo, hi), l| {
                    (lo.min(l), hi.max(l))
                });
            let cond = [lo, hi]
                .iter()
                .map(|l| (l * sv.max() * sv.max() + y) / (l * sv.min() * sv.min() + y))
                .fold(1.0f64, f64::max);
            let closed = horizon.gains(&cb, lambda1);
            let reference = horizon.gains_nalgebra(&cb, lambda1);
            let finite =
                |g: &PredictiveGains<2>| g.k_h.iter().chain(g.k_g.iter()).all(|v| v.is_finite());
            // Where doubles cannot resolve the problem one route may refuse (or overflow) and
            // the other not.
            let unresolved = cond > 1e12 || !(1e-120..1e120).contains(&sv.max());
            match (&closed, &reference) {
                (Ok(c), Ok(r)) if finite(c) && finite(r) => {
                    compared += 1;
                    // Both zero (gains below the smallest double) counts as agreement.
                    let relative = |a: &Matrix2<f64>, b: &Matrix2<f64>| {
                        if b.norm() == 0.0 {
                            a.norm()
                        } else {
                            (a - b).norm() / b.norm()
                        }
                    };
                    let rel_h = relative(&c.k_h, &r.k_h);
                    let rel_g = relative(&c.k_g, &r.k_g);
                    for rel in [rel_h, rel_g] {
                        assert!(
                            rel <= 64.0 * f64::EPSILON * cond,
                            "case {case} Nh={nh} Nc={nc} Y={y:e} cb={cb}: rel {rel:e}, cond {cond:e}"
                        );
                    }
                    if cond < 10.0 {
                        tight += 1;
                        worst = worst.max(rel_h).max(rel_g);
                    }
                }
                (Err(_), Err(_)) => {}
                _ => {
                    assert!(
                        unresolved,
                        "case {case} Y={y:e} cb={cb}: {closed:?} against {reference:?} (cond {cond:e})"
                    );
                }
            }
        }
        assert!(
            compared > 2500 && tight > 1000,
            "{compared} compared, {tight} well conditioned"
        );
        assert!(
            worst <= 8.0 * f64::EPSILON,
            "worst well-conditioned difference {worst:e}"
        );
    }

    #[test]
    fn unrolled_gains_are_nalgebras_bits() {
        unrolled_equals_nalgebra::<1>(1);
        unrolled_equals_nalgebra::<2>(2);
        unrolled_equals_nalgebra::<3>(3);
        unrolled_equals_nalgebra::<4>(4);
        unrolled_equals_nalgebra::<5>(5);
        unrolled_equals_nalgebra::<6>(6);
        unrolled_equals_nalgebra::<7>(7);
        unrolled_equals_nalgebra::<8>(8);
    }

    #[test]
    fn singular_cb_without_weight_is_a_model_error() {
        let h = PredictiveHorizon::new(3, 1.0, 0.0);
        assert!(matches!(
            h.gains(&Matrix2::zeros(), 1.0),
            Err(Error::Model { .. })
        ));
    }
}
