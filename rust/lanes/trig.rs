//! `sin_cos`: sine and cosine of every lane, branch-free per lane, the same bits on every
//! [`Path`] (module `lanes`).
//!
//! # Method
//!
//! 1. **Quadrant.** `k = round(x * 2/pi)` (ties to even), `r = x - k pi/2`, `|r| <= pi/4`
//!    (plus rounding), by `lanes::round_by_shifter`: `q = x * 2/pi + 1.5 * 2^52` (whose ulp is 1,
//!    so the addition rounds to the nearest integer, ties to even) and `k = q - 1.5 * 2^52`
//!    (exact); the quadrant `k mod 4` is read from the low bits of `q`. (It replaced
//!    `round_ties_even`, which without SSE4.1 is a call of `rint`: the same bits, and in the
//!    arm's step the same speed, docs/SIMD.md.)
//! 2. **Cody-Waite reduction in double-double.** `pi/2 = P1 + P2 + P3 + P4` with `P1`, `P2`,
//!    `P3` of 36 significant bits each (consecutive truncations of `pi/2`) and `P4` the rest
//!    rounded to 53 bits (residual `2^-168`). For `|x| <= LIMIT = 2^17`, `|k| < 2^17`, so the
//!    products `k P1`, `k P2`, `k P3` are exact; `x - k P1` is exact (Sterbenz), the next two
//!    subtractions are error-free (`two_sum`), and the last product errs by `2^-144` at most.
//!    The reduced argument is the pair `r = rh + rl`; the only roundings left are those of
//!    the small tail `e1 + e2 - k P4` (`|k P4| < 2^-97`) and the truncation of `pi/2`
//!    (`2^-168 k`, below `2^-151`), a relative error of `r` below `2^-88` even at the closest
//!    approach of a double to a multiple of `pi/2` (about `2^-61` in absolute value over all
//!    doubles, from the literature on worst cases of argument reduction, Muller's
//!    *Elementary Functions*; not recomputed here for this range). Three parts of 36 bits alone would leave `2^-108`: a few ulps
//!    of so small an `r`, hence the fourth.
//! 3. **Polynomials: minimax** on `z = rh^2` over `|r| <= pi/4`, fitted by
//!    `scripts/fit_lane_polynomials.py` (Remez's exchange in mpmath at 60 digits, the
//!    coefficients rounded to doubles): `sin r = r + r z S(z)` and
//!    `cos r = 1 - z/2 + z^2 C(z)`, `S` and `C` of degree 5, evaluated by the second-order
//!    Horner scheme (`dd::horner2`: half the latency of Horner's; at `|r| = pi/4` the tails
//!    are about `r/10` and `1/64`, so their own roundings stay far below the result's ulp).
//!    The tails' approximation errors relative to the functions are `2^-57.9` (sin) and
//!    `2^-63.9` (cos). `z` is rounded once, not carried exactly (no Dekker product, as in
//!    fdlibm): its error, at most `2^-54` since `z < 1`, enters `1 - z/2` as `2^-55`, a quarter
//!    of an ulp of `cos r >= 0.707`; `1 - z/2` is formed with its rounding error recovered
//!    (the fdlibm `w` trick); `rl` enters through `sin(rh + rl) = sin rh + rl cos rh` and
//!    `cos(rh + rl) = cos rh - rl sin rh` to first order.
//! 4. **Quadrant by selects and sign bits**: `(sin, cos)` of `x` is `(s, c)`, `(c, -s)`,
//!    `(-s, -c)`, `(-c, s)` for `k mod 4 = 0, 1, 2, 3` (a select swaps, the signs are bit 1
//!    of `k` and of `k + 1` moved into the sign bit).
//! 5. **Beyond the kernel** (`|x| > LIMIT`, infinite, NaN) a lane is recomputed by
//!    `f64::sin_cos` (the platform's libm) on every path, so the bits still agree.
//!
//! `sin(+-0) = +-0`, `cos(+-0) = 1`, a subnormal `x` gives `sin x = x`. Measured error
//! against mpmath at 40 digits (`pytest tests/test_lane_math.py -s`, 20,004 samples: dense
//! over `|x| <= 10`, log-spread to the limit, doubles next to multiples of `pi/2`): at most
//! 0.733 ulp (sin) and 0.706 ulp (cos), the same on every path; the worst cases are
//! `|r|` near `pi/4`, where the roundings of `z` and of the tails show.

use super::dd::{fast_two_sum, horner2, two_sum};
use super::{
    fallback, map_slice, round_by_shifter, try_run_on, Lane, LaneMask, LaneTask, Path, SliceKernel,
    SIGN_BIT,
};
use crate::error::Result;

/// The largest `|x|` of the vector kernel; beyond it a lane takes `f64::sin_cos`.
pub const SIN_COS_LIMIT: f64 = 131072.0;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// `pi/2` in four parts (mpmath, 400 bits): 36 + 36 + 36 bits, then the rest to 53 bits.
const P1: f64 = 1.5707963267923333;
const P2: f64 = 2.5633441515839558e-12;
const P3: f64 = 1.0562999066944068e-23;
const P4: f64 = 4.3359050650618903e-35;

// The minimax tails on `z = r^2`, `|r| <= pi/4` (`scripts/fit_lane_polynomials.py`: Remez at 60
// digits, rounded to doubles lowest first with a refit of the rest after each rounding).
/// `sin r = r + r z S(z)`: the tail's largest error relative to `sin r` is `2^-57.9`.
const S: [f64; 6] = [
    -0.1666666666666663,
    0.00833333333332184,
    -0.00019841269829358528,
    2.7557313538514276e-06,
    -2.505073438927831e-08,
    1.5895433291806346e-10,
];
/// `cos r = 1 - z/2 + z^2 C(z)`: the tail's largest error relative to `cos r` is `2^-63.9`.
const C: [f64; 6] = [
    0.041666666666666595,
    -0.0013888888888873342,
    2.480158728900208e-05,
    -2.755731421703886e-07,
    2.0875705396028975e-09,
    -1.1358749239890034e-11,
];

/// Sine and cosine of every lane (module doc: method, range, fallback).
#[inline(always)]
pub fn sin_cos<L: Lane>(x: L) -> (L, L) {
    // k = round(x 2/pi), ties to even (module doc, step 1).
    let (q, k) = round_by_shifter(x * L::splat(FRAC_2_PI));
    // Reduction: r = rh + rl = x - k pi/2.
    let y1 = x - k * L::splat(P1);
    let (s1, e1) = two_sum(y1, -(k * L::splat(P2)));
    let (s2, e2) = two_sum(s1, -(k * L::splat(P3)));
    let (rh, rl) = fast_two_sum(s2, (e1 + e2) - k * L::splat(P4));
    // Kernels on [-pi/4, pi/4]: z = rh^2 rounded once (its error costs at most a quarter of
    // an ulp of the cosine, module doc), the tails by the second-order Horner scheme.
    let z = rh * rh;
    let z2 = z * z;
    let half = L::splat(0.5);
    let one = L::splat(1.0);
    let s = rh + ((rh * z) * horner2(z, z2, &S) + rl * (one - half * z));
    let hz = half * z;
    let w = one - hz;
    let c = w + (((one - w) - hz) + (z2 * horner2(z, z2, &C) - rh * rl));
    // Quadrant n = k mod 4 (the low bits of q): swap when n is odd; the sign of sin is bit 1
    // of n, that of cos bit 1 of n + 1, moved to the sign bit.
    let odd = q.bit_set(0);
    let (sa, ca) = (L::select(odd, c, s), L::select(odd, s, c));
    let sin = sa.bits_xor(q.bits_shl(62).bits_and(SIGN_BIT));
    let cos = ca.bits_xor(q.bits_add(1).bits_shl(62).bits_and(SIGN_BIT));
    // sin(+-0) = +-0 (the reduction gives +0 for -0).
    let sin = L::select(x.eq(L::splat(0.0)), x, sin);
    // Beyond the kernel: the library, per lane, on every path.
    let bad = !x.abs().le(L::splat(SIN_COS_LIMIT));
    if bad.any() {
        let sin = fallback(bad, x, sin, f64::sin);
        let cos = fallback(bad, x, cos, f64::cos);
        return (sin, cos);
    }
    (sin, cos)
}

/// `sin_cos` as a slice kernel.
struct SinCos;

impl SliceKernel<2> for SinCos {
    #[inline(always)]
    fn apply<L: Lane>(&self, x: L) -> [L; 2] {
        let (s, c) = sin_cos(x);
        [s, c]
    }
}

/// The slice map of `sin_cos` as a lane task.
struct SinCosSlice<'a>(&'a [f64], [&'a mut [f64]; 2]);

impl LaneTask for SinCosSlice<'_> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lane>(mut self) {
        map_slice::<L, 2>(self.0, &mut self.1, 0.0, &SinCos);
    }
}

/// `s[i], c[i] = sin x[i], cos x[i]` on `path` (over the shortest of the three lengths).
/// An error if the CPU cannot run `path`.
pub fn sin_cos_slice(path: Path, x: &[f64], s: &mut [f64], c: &mut [f64]) -> Result<()> {
    try_run_on(path, SinCosSlice(x, [s, c]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::testing::{assert_paths_agree, trig_inputs};

    /// Every vector path equals the scalar twin bit for bit on >= 10^6 inputs (random over the
    /// range, quadrant boundaries and multiples of pi/2 with their neighbours, +-0,
    /// subnormals, huge, inf, NaN), and the tail of a slice shorter than a lane batch.
    #[test]
    fn vector_paths_equal_scalar_twin() {
        let x = trig_inputs(1_100_000);
        assert!(x.len() >= 1_000_000);
        assert_paths_agree::<2>("sin_cos", &x, sin_cos_slice);
    }

    /// Special values and symmetry, against their exact values (not against a library).
    #[test]
    fn exact_values() {
        let (s, c) = sin_cos(0.0f64);
        assert_eq!((s.to_bits(), c), (0.0f64.to_bits(), 1.0));
        let (s, c) = sin_cos(-0.0f64);
        assert_eq!((s.to_bits(), c), ((-0.0f64).to_bits(), 1.0));
        let tiny = f64::from_bits(1);
        assert_eq!(sin_cos(tiny), (tiny, 1.0));
        assert_eq!(sin_cos(-1e-300), (-1e-300, 1.0));
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan());
        }
        // Odd sine, even cosine, bit for bit (the reduction is symmetric).
        let mut v = 0.37f64;
        while v < SIN_COS_LIMIT {
            let (s, c) = sin_cos(v);
            let (sm, cm) = sin_cos(-v);
            assert_eq!(
                (s.to_bits(), c.to_bits()),
                ((-sm).to_bits(), cm.to_bits()),
                "{v}"
            );
            v *= 1.37;
        }
    }

    /// Independent check of the reduction and the polynomials against the platform's libm
    /// at two ulps (the 1-ulp claim is measured against mpmath in tests/test_lane_math.py).
    #[test]
    fn near_libm() {
        let x = trig_inputs(200_000);
        for &v in &x {
            let (s, c) = sin_cos(v);
            let (ls, lc) = v.sin_cos();
            for (a, b) in [(s, ls), (c, lc)] {
                if b.is_nan() {
                    assert!(a.is_nan());
                    continue;
                }
                let ulp = crate::lanes::testing::ulp(b);
                assert!((a - b).abs() <= 2.0 * ulp, "x = {v:e}: {a:e} vs {b:e}");
            }
        }
    }
}
