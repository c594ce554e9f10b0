//! `sin_cos`: sine and cosine of every lane, branch-free per lane, the same bits on every
//! [`Path`] (module `lanes`).
//!
//! # Method
//!
//! 1. **Quadrant.** `k = round(x * 2/pi)` (ties to even), `r = x - k pi/2`, `|r| <= pi/4`
//!    (plus rounding); the quadrant `k mod 4` is read from the low bits of `k + 1.5 * 2^52`.
//! 2. **Cody-Waite reduction in double-double.** `pi/2 = P1 + P2 + P3 + P4` with `P1`, `P2`,
//!    `P3` of 36 significant bits each (consecutive truncations of `pi/2`) and `P4` the rest
//!    rounded to 53 bits (residual `2^-168`). For `|x| <= LIMIT = 2^17`, `|k| < 2^17`, so the
//!    products `k P1`, `k P2`, `k P3` are exact; `x - k P1` is exact (Sterbenz), the next two
//!    subtractions are error-free (`two_sum`), and the last product errs by `2^-144` at most.
//!    The reduced argument is the pair `r = rh + rl`; the only roundings left are those of
//!    the small tail `e1 + e2 - k P4` (`|k P4| < 2^-97`) and the truncation of `pi/2`
//!    (`2^-168 k`, below `2^-151`), a relative error of `r` below `2^-88` even at the closest
//!    approach of a double to a multiple of `pi/2` (about `2^-61` in absolute value over all doubles, from the literature on
//!    worst cases of argument reduction, Muller's *Elementary Functions*; not recomputed
//!    here for this range). Three parts of 36 bits alone would leave `2^-108`: a few ulps
//!    of so small an `r`, hence the fourth.
//! 3. **Polynomials: Taylor**, the coefficients `(-1)^n / m!` rounded to the nearest double
//!    (derivation: the Taylor series of sin and cos at 0; the values are `1/m!` computed with
//!    mpmath at 200 bits and rounded). `sin r = r + r^3 S(r^2)` with `S` through `r^17`,
//!    `cos r = 1 - r^2/2 + r^4 C(r^2)` with `C` through `r^18`, both by Horner's scheme; at `|r| = pi/4` the first
//!    dropped terms are `1.2e-19` and `4.6e-21` relative to the value (below `2^-62`). Taylor,
//!    not minimax: one more term than a minimax fit on `[-pi/4, pi/4]` would need, but the
//!    coefficients need no fitting program to check. `r^2` is carried exactly (Dekker's
//!    product, no FMA), so `1 - r^2/2` is formed with its rounding error recovered (the
//!    fdlibm `w` trick); `rl` enters through `sin(rh + rl) = sin rh + rl cos rh` and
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
//! 0.660 ulp (sin) and 0.659 ulp (cos), the same on both paths; the worst cases are
//! `|r|` near `pi/4`, where the rounding of `rh * z` in the `r^3` term shows.

use super::{fallback, map_slice, Lane, LaneMask, Path};
use crate::error::{Error, Result};

/// The largest `|x|` of the vector kernel; beyond it a lane takes `f64::sin_cos`.
pub const SIN_COS_LIMIT: f64 = 131072.0;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// `1.5 * 2^52`: `k + SHIFTER` holds the integer `k` in its low mantissa bits.
const SHIFTER: f64 = 6755399441055744.0;
/// `pi/2` in four parts (mpmath, 400 bits): 36 + 36 + 36 bits, then the rest to 53 bits.
const P1: f64 = 1.5707963267923333;
const P2: f64 = 2.5633441515839558e-12;
const P3: f64 = 1.0562999066944068e-23;
const P4: f64 = 4.3359050650618903e-35;
/// The sign bit.
const SIGN: u64 = 1 << 63;
/// Veltkamp's splitter `2^27 + 1`.
const SPLIT: f64 = 134217729.0;

/// `(-1)^(n+1) / (2n + 3)!`, `n = 0..8`: the Taylor coefficients of `(sin r - r) / r^3` in `r^2`.
const S: [f64; 8] = [
    -0.16666666666666666,
    0.008333333333333333,
    -0.0001984126984126984,
    2.7557319223985893e-06,
    -2.505210838544172e-08,
    1.6059043836821613e-10,
    -7.647163731819816e-13,
    2.8114572543455206e-15,
];
/// `(-1)^n / (2n + 4)!`, `n = 0..8`: the Taylor coefficients of `(cos r - 1 + r^2/2) / r^4`.
const C: [f64; 8] = [
    0.041666666666666664,
    -0.001388888888888889,
    2.48015873015873e-05,
    -2.755731922398589e-07,
    2.08767569878681e-09,
    -1.1470745597729725e-11,
    4.779477332387385e-14,
    -1.5619206968586225e-16,
];

/// `a + b = s + e` exactly (Knuth).
#[inline(always)]
pub(crate) fn two_sum<L: Lane>(a: L, b: L) -> (L, L) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// `a + b = s + e` exactly when `|a| >= |b|` (Dekker).
#[inline(always)]
pub(crate) fn fast_two_sum<L: Lane>(a: L, b: L) -> (L, L) {
    let s = a + b;
    (s, b - (s - a))
}

/// `a b = p + e` exactly (Dekker's product with Veltkamp's split, no FMA) for
/// `|a|, |b| < 2^995`.
#[inline(always)]
pub(crate) fn two_prod<L: Lane>(a: L, b: L) -> (L, L) {
    let split = |v: L| {
        let t = L::splat(SPLIT) * v;
        let hi = t - (t - v);
        (hi, v - hi)
    };
    let p = a * b;
    let (ah, al) = split(a);
    let (bh, bl) = split(b);
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// Horner's scheme, highest coefficient last.
#[inline(always)]
pub(crate) fn horner<L: Lane, const M: usize>(z: L, c: &[f64; M]) -> L {
    let mut p = L::splat(c[M - 1]);
    for k in (0..M - 1).rev() {
        p = L::splat(c[k]) + z * p;
    }
    p
}

/// Sine and cosine of every lane (module doc: method, range, fallback).
#[inline(always)]
pub fn sin_cos<L: Lane>(x: L) -> (L, L) {
    let k = (x * L::splat(FRAC_2_PI)).round();
    let q = k + L::splat(SHIFTER);
    // Reduction: r = rh + rl = x - k pi/2.
    let y1 = x - k * L::splat(P1);
    let (s1, e1) = two_sum(y1, -(k * L::splat(P2)));
    let (s2, e2) = two_sum(s1, -(k * L::splat(P3)));
    let (rh, rl) = fast_two_sum(s2, (e1 + e2) - k * L::splat(P4));
    // Kernels on [-pi/4, pi/4].
    let (z, zl) = two_prod(rh, rh);
    let half = L::splat(0.5);
    let one = L::splat(1.0);
    let sin_tail = (rh * z) * horner(z, &S) + (rh * zl * L::splat(S[0]) + rl * (one - half * z));
    let s = rh + sin_tail;
    let hz = half * z;
    let w = one - hz;
    let cos_tail = (((one - w) - hz) - half * zl) + ((z * z) * horner(z, &C) - rh * rl);
    let c = w + cos_tail;
    // Quadrant n = k mod 4 (the low bits of q): swap when n is odd; the sign of sin is bit 1
    // of n, that of cos bit 1 of n + 1, moved to the sign bit.
    let odd = q.bit_set(0);
    let (sa, ca) = (L::select(odd, c, s), L::select(odd, s, c));
    let sin = sa.bits_xor(q.bits_shl(62).bits_and(SIGN));
    let cos = ca.bits_xor(q.bits_add(1).bits_shl(62).bits_and(SIGN));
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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn sin_cos_avx2(x: &[f64], s: &mut [f64], c: &mut [f64]) {
    map_slice::<super::F64x4, 2>(x, &mut [s, c], 0.0, |v| {
        let (a, b) = sin_cos(v);
        [a, b]
    });
}

/// `s[i], c[i] = sin x[i], cos x[i]` on `path` (over the shortest of the three lengths).
/// An error if the CPU cannot run `path`.
pub fn sin_cos_slice(path: Path, x: &[f64], s: &mut [f64], c: &mut [f64]) -> Result<()> {
    match path {
        Path::Scalar => {
            map_slice::<f64, 2>(x, &mut [s, c], 0.0, |v| {
                let (a, b) = sin_cos(v);
                [a, b]
            });
            Ok(())
        }
        #[cfg(target_arch = "x86_64")]
        Path::Avx2 if path.available() => {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { sin_cos_avx2(x, s, c) };
            Ok(())
        }
        _ => Err(Error::parameter("path", "this CPU has no AVX2")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::testing::{assert_paths_agree, trig_inputs};

    /// The AVX2 kernel equals the scalar twin bit for bit on >= 10^6 inputs (random over the
    /// range, quadrant boundaries and multiples of pi/2 with their neighbours, +-0,
    /// subnormals, huge, inf, NaN), and the tail of a slice shorter than a lane batch.
    #[test]
    fn avx2_equals_scalar_twin() {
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
