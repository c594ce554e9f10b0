//! The zero-order hold of a rigid arm's linearization by its structure (issue 11, item 7).
//!
//! A rigid arm linearized at a point has `s' = Z s / h + Bl u / h` with
//! `Z = [[0, I], [P, Q]] h`, `Bl = [0; Bq] h` (`P = dq''/dq`, `Q = dq''/dq'`, `Bq = dq''/dtau`).
//! The general route (the exponential of the `3N x 3N` augmented matrix) spends most of its work
//! on zero and identity blocks. Writing the powers `Z^k = [[X_k, Y_k], [U_k, W_k]]`, the top
//! block row of `Z^(k+1)` is `h` times the bottom block row of `Z^k`, and the bottom row obeys
//! `U_(k+1) = h W_k P`, `W_(k+1) = h (U_k + W_k Q)`: two `N x N` products per term. With
//! `U'_k = U_k / k!`, `W'_k = W_k / k!` (`U'_0 = 0`, `W'_0 = I`), the Taylor series give
//!
//! ```text
//! A11 = I + h sum U'_j / (j+1)     A12 = h sum W'_j / (j+1)
//! A21 =     sum U'_k               A22 =   sum W'_k
//! B1  = h^2 sum W'_j / ((j+1)(j+2)) Bq     B2 = A12 Bq
//! ```
//!
//! (`B = h phi1(Z) Bl`, `phi1(Z) = sum Z^k / (k+1)!`). Since
//! `U'_(j+1) = h W'_j P / (j+1)`, the position column follows from the velocity sums,
//! `A21 = A12 P` and `A11 = I + h^2 (sum W'_j / ((j+1)(j+2))) P`: the series accumulates
//! three sums, not five. Each block is a sum with its own scale
//! (`A12 ~ h I`, `A21 ~ h P`, `B1 ~ h^2 Bq / 2`), so the error is small relative to each block,
//! not only to the whole matrix. The series is truncated by a bound from `theta = ||Z||_1`:
//! every block's remainder relative to its leading term is at most `theta^m / (m+1)!` times a
//! geometric factor <= 2, and terms are added until that is below 2^-56. The series is used
//! for `theta <= SERIES_NORM_MAX`; beyond, `Ts` is halved `s` times and the result squared back
//! (`A(2h) = A(h)^2`, `B(2h) = A(h) B(h) + B(h)`), up to `MAX_SQUARINGS`; beyond that range, or
//! for any other structure, the caller uses the general exponential.
//!
//! **Balancing.** `||Z||_1` mixes units: `P h` (1/s) beside `h I` (s). The similarity
//! `D = diag(I, c I)` (the velocity measured in other units) gives the same structure,
//! `D Z D^-1 = [[0, I], [c^2 P, c Q]] h / c`, with input `c^2 Bq`, and `A = D^-1 A~ D`,
//! `B = D^-1 B~`. Every block of every power is only multiplied by a power of `c`, so each
//! block's relative truncation error, and the bound above, are those of the balanced matrix.
//! `c = 2^m` (exact scaling) is chosen to minimize `||D Z D^-1||_1 = max(c h ||P||, h / c +
//! h ||Q||)` (column sums) when the unbalanced norm would need squarings: on a 7-joint arm at
//! `Ts = 0.01` s it takes `theta` from about 0.8 (one squaring, 13 terms) to about 0.1 (no
//! squaring, 8 terms). Below `SERIES_NORM_MAX` it is not applied (`c = 1`). The range in which
//! the structured hold is used stays the unbalanced `theta <= STRUCTURED_RANGE`.
//!
//! **At rest.** A rigid arm linearized at rest without viscous friction in its model (every
//! model of `model = "reference"`) has `Q = 0`; then every other term of the recurrence is a
//! zero block and the series is one of `h^2 P` (`W'_(2j) = (h^2 P)^j / (2j)!`).
//! `velocity_sums::<N, true>` skips the zero halves: the same sums bit for bit, half the products.

use nalgebra::SMatrix;

use super::binary::{exponent, power_of_two};

/// Largest `||Z||_1` summed directly: at most 19 terms (0.5^19 / 20! < 2^-56 is reached by 14).
pub const SERIES_NORM_MAX: f64 = 0.5;
/// Largest number of squarings: `||Z||_1 <= 0.5 * 2^4 = 8`. The accuracy tests (against
/// mpmath at 30 digits) cover this range; each squaring roughly doubles the rounding error.
pub const MAX_SQUARINGS: u32 = 4;
/// Largest `||Z||_1 = ||Al Ts||_1` on which the structured hold is used (the general
/// exponential beyond it).
pub const STRUCTURED_RANGE: f64 = SERIES_NORM_MAX * (1u32 << MAX_SQUARINGS) as f64;
/// Truncation target of the series, relative to each block's leading term.
const SERIES_TOLERANCE: f64 = 1.0 / (1u64 << 56) as f64;
/// Hard cap on the number of terms (never reached for `theta <= SERIES_NORM_MAX`).
const MAX_TERMS: usize = 30;

/// `1 / k` for the series' coefficients (multiplications instead of divisions in the loop).
const RECIPROCALS: [f64; MAX_TERMS + 3] = {
    let mut r = [0.0; MAX_TERMS + 3];
    let mut k = 1;
    while k < MAX_TERMS + 3 {
        r[k] = 1.0 / k as f64;
        k += 1;
    }
    r
};

type Block<const N: usize> = SMatrix<f64, N, N>;

/// `(A, B)` of a rigid arm in `N x N` blocks: `A[i][j]`, `B[i]` (block 0 = positions).
pub type RigidDiscrete<const N: usize> = ([[Block<N>; 2]; 2], [Block<N>; 2]);

/// Largest `|m|` of the balancing factor `c = 2^m` (`c^2 P` stays far from overflow).
const MAX_BALANCE: i32 = 16;

/// The largest column sums of `P` and of `Q`.
fn column_sums<const N: usize>(p: &Block<N>, q: &Block<N>) -> (f64, f64) {
    let mut p_max = 0.0f64;
    let mut q_max = 0.0f64;
    for j in 0..N {
        p_max = p_max.max(p.column(j).iter().map(|v| v.abs()).sum());
        q_max = q_max.max(q.column(j).iter().map(|v| v.abs()).sum());
    }
    (p_max, q_max)
}

/// `||D Z D^-1||_1 = max(c h p_max, h / c + h q_max)` for `D = diag(I, c I)`, `c = 2^m`.
fn balanced_norm(p_max: f64, q_max: f64, h: f64, m: i32) -> f64 {
    let c = power_of_two(m);
    (c * h * p_max).max(h / c + h * q_max)
}

/// The `m` in `[-MAX_BALANCE, MAX_BALANCE]` that minimizes the balanced norm, and that norm;
/// `m = 0` when balancing does not help. The minimum is near `c^2 p_max = 1`: with
/// `2^e <= p_max < 2^(e+1)` (`e` read from the exponent bits), `m` in `-e/2 - 2 ..= -e/2 + 1`.
fn balance(p_max: f64, q_max: f64, h: f64) -> (i32, f64) {
    let mut best = (0, balanced_norm(p_max, q_max, h, 0));
    // Summed directly already: balancing would save a term or two, and cost about as much
    // (measured on the 2-DOF arm), and `m = 0` keeps those results as they were bit for bit.
    if best.1 <= SERIES_NORM_MAX {
        return best;
    }
    let centre = if p_max.is_normal() {
        -(exponent(p_max) >> 1)
    } else {
        // No (or negligible) position feedback: only `h / c` can be reduced.
        MAX_BALANCE
    };
    for m in centre - 2..=centre + 1 {
        let m = m.clamp(-MAX_BALANCE, MAX_BALANCE);
        let theta = balanced_norm(p_max, q_max, h, m);
        if theta < best.1 {
            best = (m, theta);
        }
    }
    best
}

/// The zero-order hold of `q'' = P q + Q q' + Bq tau` over `h`, or `None` when `||Z||_1` is
/// outside the range this method is proven on (or not finite): the caller then uses the
/// general exponential.
pub fn rigid_zoh<const N: usize>(
    p: &Block<N>,
    q: &Block<N>,
    bq: &Block<N>,
    h: f64,
) -> Option<RigidDiscrete<N>> {
    let finite = |m: &Block<N>| m.iter().all(|v| v.is_finite());
    if !(h > 0.0 && h.is_finite() && finite(p) && finite(q) && finite(bq)) {
        return None;
    }
    let (p_max, q_max) = column_sums(p, q);
    let theta = balanced_norm(p_max, q_max, h, 0);
    if theta <= SERIES_NORM_MAX {
        return Some(series(p, q, bq, h, theta));
    }
    // The range: the unbalanced `||Z||_1` (finite: the inputs are).
    if theta > STRUCTURED_RANGE {
        return None;
    }
    balanced_zoh(p, q, bq, h, p_max, q_max)
}

/// The hold of a `Z` whose norm needs squarings: balanced first (module comment), then the
/// series at `h / (c 2^s)`, squared back `s` times, and returned to the arm's units.
#[inline(never)]
fn balanced_zoh<const N: usize>(
    p: &Block<N>,
    q: &Block<N>,
    bq: &Block<N>,
    h: f64,
    p_max: f64,
    q_max: f64,
) -> Option<RigidDiscrete<N>> {
    let (m, theta) = balance(p_max, q_max, h);
    let c = power_of_two(m);
    let mut squarings = 0u32;
    let mut hs = h / c;
    let mut theta_s = theta;
    while theta_s > SERIES_NORM_MAX {
        if squarings == MAX_SQUARINGS {
            return None;
        }
        squarings += 1;
        hs *= 0.5;
        theta_s *= 0.5;
    }
    let (p, q, bq) = (p * (c * c), q * c, bq * (c * c));
    let (mut a, mut b) = series(&p, &q, &bq, hs, theta_s);
    for _ in 0..squarings {
        let [[a11, a12], [a21, a22]] = a;
        let [b1, b2] = b;
        b = [a11 * b1 + a12 * b2 + b1, a21 * b1 + a22 * b2 + b2];
        a = [
            [a11 * a11 + a12 * a21, a11 * a12 + a12 * a22],
            [a21 * a11 + a22 * a21, a21 * a12 + a22 * a22],
        ];
    }
    // Back to the arm's units: `A = D^-1 A~ D`, `B = D^-1 B~`.
    a[0][1] *= c;
    a[1][0] /= c;
    b[1] /= c;
    Some((a, b))
}

/// The series' three velocity sums, `sum W'_k`, `sum W'_j / (j+1)` and
/// `sum W'_j / ((j+1)(j+2))`.
struct VelocitySums<const N: usize> {
    w: Block<N>,
    w1: Block<N>,
    w2: Block<N>,
}

impl<const N: usize> VelocitySums<N> {
    /// The sums of the term `k = 0` (`W'_0 = I`).
    #[inline(always)]
    fn first() -> Self {
        let identity = Block::<N>::identity();
        Self {
            w: identity,
            w1: identity,
            w2: identity * 0.5,
        }
    }

    /// Adds the term `W'_k`, `k >= 1`.
    #[inline(always)]
    fn add(&mut self, w: &Block<N>, k: usize) {
        let r1 = RECIPROCALS[k + 1];
        self.w += w;
        self.w1 += w * r1;
        self.w2 += w * (r1 * RECIPROCALS[k + 2]);
    }
}

/// The velocity sums, terms added until the bound `theta^k / (k+1)!` (the relative remainder
/// of the worst block after term `k`) is below the tolerance, and that `k`.
///
/// With `AT_REST` (for `Q = 0`; `q` is then not read): a rigid arm linearized at rest
/// (`q' = 0`) with no friction in its model, which is every `model = "reference"` model of the
/// 2-DOF arm (a serial arm with smooth Coulomb friction has `Q != 0` at rest and takes the
/// general loop). Then `W'_k = 0` for odd `k` and `U'_k = 0` for even `k`
/// (`W'_(2j) = (h^2 P)^j / (2j)!`), so every other product of the general recurrence
/// multiplies a zero block and every other term adds one. Skipping them changes no bit. The
/// blocks the general loop computes are, entry by entry, those computed at rest or zeros, and
/// they differ at most in the sign of an entry that is zero (`u + w q` is `u` when `w q` is a
/// block of signed zeros, but `-0 + +0 = +0`); such a sign carries into later products only as
/// the sign of a zero term, since every entry is finite (`rigid_zoh` refuses non-finite input,
/// and `theta` bounds every block). The sums never hold `-0` (they start from `+0` or a nonzero
/// value, and `x + -0 = x`, `+0 + -0 = +0`), so adding a signed zero leaves them as they are,
/// and the nonzero terms are the same. The same number of terms (the same bound). Half the
/// products of the general loop.
#[inline(always)]
fn velocity_sums<const N: usize, const AT_REST: bool>(
    p: &Block<N>,
    q: &Block<N>,
    h: f64,
    theta: f64,
) -> (VelocitySums<N>, usize) {
    // Terms k = 0: U'_0 = 0, W'_0 = I.
    let mut u = Block::<N>::zeros();
    let mut w = Block::<N>::identity();
    let mut sums = VelocitySums::first();
    let mut bound = 1.0;
    let mut k = 0usize;
    while bound > SERIES_TOLERANCE && k < MAX_TERMS {
        let step = h * RECIPROCALS[k + 1];
        k += 1;
        if !AT_REST {
            let u_next = (w * p) * step;
            w = (u + w * q) * step;
            u = u_next;
            sums.add(&w, k);
        } else if k % 2 == 1 {
            // U'_k from W'_(k-1); W'_k is zero.
            u = (w * p) * step;
        } else {
            // W'_k from U'_(k-1) (the general `(u + w q) step` with `w = 0`).
            w = u * step;
            sums.add(&w, k);
        }
        bound *= theta * RECIPROCALS[k + 1];
    }
    (sums, k)
}

/// The Taylor series of the module comment at `h` with `||Z||_1 = theta <= SERIES_NORM_MAX`.
/// Inlined into both callers: out of line it costs about 100 instructions more per call on the
/// 2-DOF arm (its six result blocks go through memory).
#[inline(always)]
fn series<const N: usize>(
    p: &Block<N>,
    q: &Block<N>,
    bq: &Block<N>,
    h: f64,
    theta: f64,
) -> RigidDiscrete<N> {
    let identity = Block::<N>::identity();
    let (sums, _) = if q.iter().all(|v| *v == 0.0) {
        velocity_sums::<N, true>(p, q, h, theta)
    } else {
        velocity_sums::<N, false>(p, q, h, theta)
    };
    let VelocitySums {
        w: sum_w,
        w1: sum_w1,
        w2: sum_w2,
    } = sums;
    // The position column from the velocity sums (module comment): `A21 = A12 P`,
    // `A11 = I + h^2 sum_w2 P`, as `B2 = A12 Bq` and `B1 = h^2 sum_w2 Bq`.
    let a12 = sum_w1 * h;
    let s2 = sum_w2 * (h * h);
    let a = [[identity + s2 * p, a12], [a12 * p, sum_w]];
    let b = [s2 * bq, a12 * bq];
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linear::zoh;
    use nalgebra::{Matrix2, SMatrix};

    fn general<const N: usize>(
        p: &Block<N>,
        q: &Block<N>,
        bq: &Block<N>,
        h: f64,
    ) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
        let n = N;
        let mut al = nalgebra::DMatrix::zeros(2 * n, 2 * n);
        let mut bl = nalgebra::DMatrix::zeros(2 * n, n);
        for i in 0..n {
            al[(i, n + i)] = 1.0;
            for j in 0..n {
                al[(n + i, j)] = p[(i, j)];
                al[(n + i, n + j)] = q[(i, j)];
                bl[(n + i, j)] = bq[(i, j)];
            }
        }
        zoh(&al, &bl, h).unwrap()
    }

    #[test]
    fn double_integrator_is_exact() {
        let z = Matrix2::zeros();
        let bq = Matrix2::identity();
        let h = 0.01;
        let (a, b) = rigid_zoh(&z, &z, &bq, h).unwrap();
        assert_eq!(a[0][0], Matrix2::identity());
        assert_eq!(a[0][1], Matrix2::identity() * h);
        assert_eq!(a[1][0], Matrix2::zeros());
        assert_eq!(a[1][1], Matrix2::identity());
        assert_eq!(b[1], Matrix2::identity() * h);
        assert!((b[0] - Matrix2::identity() * (h * h / 2.0)).amax() <= f64::EPSILON * h * h);
    }

    #[test]
    fn agrees_with_the_general_exponential_with_and_without_squaring() {
        let p = SMatrix::<f64, 3, 3>::new(-40.0, 3.0, 1.0, 2.0, -25.0, 0.5, 0.3, 1.0, -60.0);
        let q = SMatrix::<f64, 3, 3>::new(-0.5, 0.1, 0.0, 0.2, -1.0, 0.1, 0.0, 0.3, -2.0);
        let bq = SMatrix::<f64, 3, 3>::new(1.5, -0.2, 0.1, -0.2, 2.0, 0.3, 0.1, 0.3, 8.0);
        for &h in &[1e-4, 1e-3, 0.01, 0.05, 0.1] {
            let (a, b) = rigid_zoh(&p, &q, &bq, h).unwrap();
            let (ag, bg) = general(&p, &q, &bq, h);
            for bi in 0..2 {
                for (bj, block) in a[bi].iter().enumerate() {
                    let g = ag.view((bi * 3, bj * 3), (3, 3));
                    let scale = g.amax();
                    let err = (block - g).amax();
                    assert!(
                        err <= 1e-13 * scale,
                        "h {h} A{bi}{bj}: {err:e} of {scale:e}"
                    );
                }
                let g = bg.view((bi * 3, 0), (3, 3));
                let err = (b[bi] - g).amax();
                assert!(err <= 1e-13 * g.amax(), "h {h} B{bi}: {err:e}");
            }
        }
    }

    /// A stiff arm (`||P||` near 2000 1/s^2): unbalanced `||Z||_1` up to 8 (four squarings),
    /// balanced about 0.2 (none); the result must not depend on which one was summed.
    #[test]
    fn balancing_a_stiff_arm_agrees_with_the_general_exponential() {
        let p = SMatrix::<f64, 3, 3>::new(-1.0e3, 30.0, 10.0, 20.0, -2.0e3, 5.0, 3.0, 10.0, -500.0);
        let q = SMatrix::<f64, 3, 3>::new(-0.5, 0.1, 0.0, 0.2, -1.0, 0.1, 0.0, 0.3, -2.0);
        let bq = SMatrix::<f64, 3, 3>::new(1.5, -0.2, 0.1, -0.2, 2.0, 0.3, 0.1, 0.3, 8.0);
        let (p_max, q_max) = column_sums(&p, &q);
        for &h in &[1e-3, 0.002, 0.0035] {
            let (m, theta) = balance(p_max, q_max, h);
            assert!(m < 0 && theta <= balanced_norm(p_max, q_max, h, 0));
            let (a, b) = rigid_zoh(&p, &q, &bq, h).unwrap();
            let (ag, bg) = general(&p, &q, &bq, h);
            // Against the whole matrix's scale: the general exponential (squared at this norm) is
            // itself accurate only normwise, not per block (the per-block check is mpmath's, in
            // tests/test_structured_zoh.py).
            let (sa, sb) = (ag.amax(), bg.amax());
            for bi in 0..2 {
                for (bj, block) in a[bi].iter().enumerate() {
                    let g = ag.view((bi * 3, bj * 3), (3, 3));
                    let err = (block - g).amax();
                    assert!(err <= 1e-14 * sa, "h {h} A{bi}{bj}: {err:e} of {sa:e}");
                }
                let g = bg.view((bi * 3, 0), (3, 3));
                let err = (b[bi] - g).amax();
                assert!(err <= 1e-14 * sb, "h {h} B{bi}: {err:e} of {sb:e}");
            }
        }
        assert!(
            rigid_zoh(&p, &q, &bq, 0.005).is_none(),
            "unbalanced norm 10 > 8"
        );
    }

    #[test]
    fn balancing_picks_the_best_power_of_two() {
        for m in -MAX_BALANCE..=MAX_BALANCE {
            assert_eq!(power_of_two(m), 2f64.powi(m));
        }
        for &(p_max, q_max, h) in &[
            (16.9, 0.5, 0.01),
            (16.9, 0.5, 0.05),
            (2040.0, 3.4, 1e-3),
            (1e-30, 0.1, 0.01),
            (1e-30, 60.0, 0.01),
            (0.0, 0.0, 0.01),
            (3e5, 0.0, 1e-4),
        ] {
            let (m, theta) = balance(p_max, q_max, h);
            assert_eq!(theta, balanced_norm(p_max, q_max, h, m));
            if balanced_norm(p_max, q_max, h, 0) <= SERIES_NORM_MAX {
                assert_eq!(m, 0, "summed directly: not balanced");
                continue;
            }
            let best = (-MAX_BALANCE..=MAX_BALANCE)
                .map(|k| balanced_norm(p_max, q_max, h, k))
                .fold(f64::INFINITY, f64::min);
            assert!(
                theta <= best * (1.0 + 1e-15),
                "{p_max} {q_max} {h}: {theta} > {best}"
            );
        }
    }

    /// The at-rest sums are the general recurrence's with `Q = 0` bit for bit, with the same
    /// number of terms, whatever the signs of `Q`'s zeros: 1, 2 and 7 joints, `h` from 1e-4 to
    /// 0.05 s, `P` over decades, with `+0` and `-0` entries, and `P = 0`; the cases whose norm
    /// needs squarings are compared on the balanced, halved inputs `balanced_zoh` sums.
    #[test]
    fn the_at_rest_sums_are_the_general_sums_bit_for_bit() {
        use rand::{Rng, SeedableRng};
        use rand_chacha::ChaCha8Rng;
        fn check<const N: usize>(rng: &mut ChaCha8Rng, cases: usize) -> [usize; 2] {
            let mut compared = [0, 0];
            for case in 0..cases {
                let scale = 10f64.powf(rng.random_range(-3.0..5.0));
                let mut p = Block::<N>::from_fn(|_, _| scale * rng.random_range(-1.0..1.0));
                match case % 4 {
                    1 => {
                        p[(0, N - 1)] = 0.0;
                        p[(N - 1, 0)] = -0.0;
                    }
                    2 => p = Block::<N>::from_fn(|i, j| if (i + j) % 2 == 0 { -0.0 } else { 0.0 }),
                    _ => {}
                }
                let q = Block::<N>::from_fn(|_, _| if rng.random::<bool>() { -0.0 } else { 0.0 });
                let h = 10f64.powf(rng.random_range(-4.0..(0.05f64).log10()));
                let (p_max, q_max) = column_sums(&p, &q);
                let theta = balanced_norm(p_max, q_max, h, 0);
                // The inputs `series` gets: directly, or balanced and halved (`balanced_zoh`).
                let (p, q, h, theta, balanced) = if theta <= SERIES_NORM_MAX {
                    (p, q, h, theta, 0)
                } else if theta <= STRUCTURED_RANGE {
                    let (m, mut theta) = balance(p_max, q_max, h);
                    let c = power_of_two(m);
                    let mut hs = h / c;
                    while theta > SERIES_NORM_MAX {
                        hs *= 0.5;
                        theta *= 0.5;
                    }
                    (p * (c * c), q * c, hs, theta, 1)
                } else {
                    continue;
                };
                let (g, gk) = velocity_sums::<N, false>(&p, &q, h, theta);
                let (r, rk) = velocity_sums::<N, true>(&p, &q, h, theta);
                assert_eq!(gk, rk, "P = {p}, h = {h}");
                for (g, r) in [(g.w, r.w), (g.w1, r.w1), (g.w2, r.w2)] {
                    let bits = |m: &Block<N>| m.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&g), bits(&r), "P = {p}, h = {h}");
                }
                compared[balanced] += 1;
            }
            compared
        }
        let mut rng = ChaCha8Rng::seed_from_u64(18);
        let [direct, balanced] = [
            check::<1>(&mut rng, 3000),
            check::<2>(&mut rng, 3000),
            check::<7>(&mut rng, 1000),
        ]
        .iter()
        .fold([0, 0], |acc, c| [acc[0] + c[0], acc[1] + c[1]]);
        assert!(
            direct > 2000 && balanced > 500,
            "{direct} direct, {balanced} balanced"
        );
    }

    #[test]
    fn refuses_outside_its_range() {
        let p = Matrix2::identity() * 1e4;
        let z = Matrix2::zeros();
        assert!(rigid_zoh(&p, &z, &z, 0.01).is_none());
        assert!(rigid_zoh(&z, &z, &z, f64::NAN).is_none());
        assert!(rigid_zoh(&(p * f64::NAN), &z, &z, 0.01).is_none());
    }
}
