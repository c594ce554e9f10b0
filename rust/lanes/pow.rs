//! `pow_positive`: `x^y` for finite `x >= 0` and `0 < y <= 4` (the surface's `|x|^alpha`),
//! branch-free per lane, the same bits on every [`Path`] (module `lanes`).
//!
//! # Method
//!
//! 1. **Logarithm in double-double.** `x = 2^e m`, `m` in `[sqrt(1/2), sqrt(2))` (from the bit
//!    pattern: exponent field and mantissa, one select to halve `m`). With `f = m - 1`
//!    (exact), `s = f / (2 + f)` is carried as `sh + sl` (the division's remainder by
//!    Dekker's product), and `ln m = 2 atanh s = 2s + 2 s^3 T(s^2)`, `T` the minimax polynomial
//!    of degree 6 on `|s| <= 0.1716` (`scripts/fit_lane_polynomials.py`; its absolute error
//!    in `ln m` is `2^-61.8`), by the second-order Horner scheme (`dd::horner2`, as the other
//!    polynomial here). `ln x = e LN2_HI + ln m + e LN2_LO` with `LN2_HI` of 42 bits (`e LN2_HI`
//!    exact), summed error-free into `lh + ll`.
//! 2. **`t = y ln x`** in double-double (Dekker's product, no FMA).
//! 3. **exp with table-free reduction.** `k = round(th / ln 2)` (by `lanes::round_by_shifter`),
//!    `r = th - k LN2_HI - k LN2_LO + tl` (the first difference error-free), `|r| <= ln2/2`;
//!    `e^r = 1 + r + r^2 E(r)` with `E` the minimax polynomial of degree 10 (the same script;
//!    relative error `2^-60.3`), the sum
//!    `1 + rh` formed with its rounding error recovered; then times `2^k`, built from the
//!    bits of `k + 1.5 * 2^52`.
//! 4. **Range.** The kernel covers `x` normal (`2^-1022 <= x <= MAX`) with `|y ln x| <= 700`
//!    (a normal result, `2^k` normal), and `x = 0` (result `+0`). Every other lane (a
//!    subnormal, negative, infinite or NaN `x`, a result beyond `e^+-700`) and every lane
//!    when `y` is outside `(0, 4]` or NaN is computed by `f64::powf` (the platform's libm),
//!    per lane, on every path.
//!
//! Measured error against mpmath at 40 digits (`pytest tests/test_lane_math.py -s`, 20,000
//! `x` log-uniform over `[1e-300, 1e300]` for each of six `y`): at most 0.618 ulp inside the
//! kernel's range, the same on every path.

use super::dd::{fast_two_sum, horner2, two_prod, two_sum};
use super::{
    fallback, map_slice, round_by_shifter, try_run_on, Lane, LaneMask, LaneTask, Path, SliceKernel,
    SHIFTER,
};
use crate::error::Result;
use crate::linear::binary::MANTISSA;

/// The largest `|y ln x|` of the vector kernel.
pub const POW_LOG_LIMIT: f64 = 700.0;
/// The largest `y` of the vector kernel.
pub const POW_Y_MAX: f64 = 4.0;

const LN2_HI: f64 = 0.6931471805598903;
const LN2_LO: f64 = 5.497923018708371e-14;
const INV_LN2: f64 = std::f64::consts::LOG2_E;
const SQRT2: f64 = std::f64::consts::SQRT_2;
/// `2^52` plus the exponent bias: `from_bits(E | bits(2^52)) - BIASED` is the exponent `E - 1023`.
const TWO52: f64 = 4503599627370496.0;
const ONE_BITS: u64 = 0x3ff0_0000_0000_0000;

// The minimax tails (`scripts/fit_lane_polynomials.py`: Remez at 60 digits, rounded to doubles).
/// `ln m = 2s + 2 s^3 T(s^2)` on `|s| <= 0.1716`: the tail's largest absolute error in `ln m`
/// is `2^-61.8`.
const T: [f64; 7] = [
    0.3333333333333405,
    0.199999999995081,
    0.14285714409079672,
    0.11111095837127274,
    0.0909194500298755,
    0.07653179475021508,
    0.07433913579246365,
];
/// `e^r = 1 + r + r^2 E(r)` on `|r| <= ln2/2`: the tail's largest error relative to `e^r` is
/// `2^-60.3`.
const E: [f64; 11] = [
    0.5,
    0.16666666666666682,
    0.041666666666666095,
    0.008333333333317048,
    0.0013888888889115449,
    0.00019841269896350727,
    2.4801586926855206e-05,
    2.7557234895686413e-06,
    2.755758174620045e-07,
    2.5112024842617412e-08,
    2.082663604547572e-09,
];

/// `x^y` of every lane for finite `x >= 0`, `0 < y <= 4` (module doc: method, range,
/// fallback).
#[inline(always)]
pub fn pow_positive<L: Lane>(x: L, y: f64) -> L {
    let one = L::splat(1.0);
    // x = 2^e m, m in [sqrt(1/2), sqrt(2)).
    let m1 = x.bits_and(MANTISSA).bits_or(ONE_BITS);
    let big = m1.gt(L::splat(SQRT2));
    let m = L::select(big, m1 * L::splat(0.5), m1);
    let e = (x.bits_shr(52).bits_or(TWO52.to_bits()) - L::splat(TWO52 + 1023.0))
        + L::select(big, one, L::splat(0.0));
    // ln m = 2s + 2 s^3 T(s^2), s = f / (2 + f) = sh + sl.
    let f = m - one;
    let (dh, dl) = fast_two_sum(L::splat(2.0), f);
    let sh = f / dh;
    let (ph, pl) = two_prod(sh, dh);
    let sl = (((f - ph) - pl) - sh * dl) / dh;
    let s2 = sh * sh;
    let tail = L::splat(2.0) * (sh * s2) * horner2(s2, s2 * s2, &T);
    let (mh, ml) = fast_two_sum(L::splat(2.0) * sh, tail + L::splat(2.0) * sl);
    // ln x = lh + ll.
    let (lh, le) = two_sum(e * L::splat(LN2_HI), mh);
    let (lh, ll) = fast_two_sum(lh, le + ml + e * L::splat(LN2_LO));
    // t = y ln x = th + tl.
    let yl = L::splat(y);
    let (th, te) = two_prod(yl, lh);
    let (th, tl) = fast_two_sum(th, te + yl * ll);
    // e^t = 2^k e^r.
    // k = round(th / ln 2), ties to even.
    let (q, k) = round_by_shifter(th * L::splat(INV_LN2));
    let (a, ae) = two_sum(th, -(k * L::splat(LN2_HI)));
    let (rh, rl) = fast_two_sum(a, (ae + tl) - k * L::splat(LN2_LO));
    let r2 = rh * rh;
    let w = one + rh;
    let we = (one - w) + rh;
    let p = w + (we + (rl + (r2 * horner2(rh, r2, &E) + rh * rl)));
    let scale = q.bits_sub(L::splat(SHIFTER)).bits_add(1023).bits_shl(52);
    let zero = x.eq(L::splat(0.0)) & !x.bit_set(63);
    let r = L::select(zero, L::splat(0.0), p * scale);
    // Beyond the kernel: the library, per lane, on every path.
    let y_ok = y > 0.0 && y <= POW_Y_MAX;
    let inside = (x.ge(L::splat(f64::MIN_POSITIVE))
        & x.le(L::splat(f64::MAX))
        & th.abs().le(L::splat(POW_LOG_LIMIT)))
        | zero;
    let bad = if y_ok { !inside } else { inside | !inside };
    if bad.any() {
        return fallback(bad, x, r, |v| v.powf(y));
    }
    r
}

/// `pow_positive` of one `y` as a slice kernel.
struct Pow(f64);

impl SliceKernel<1> for Pow {
    #[inline(always)]
    fn apply<L: Lane>(&self, x: L) -> [L; 1] {
        [pow_positive(x, self.0)]
    }
}

/// The slice map of `pow_positive` as a lane task.
struct PowSlice<'a>(&'a [f64], f64, [&'a mut [f64]; 1]);

impl LaneTask for PowSlice<'_> {
    type Output = ();
    #[inline(always)]
    fn run<L: Lane>(mut self) {
        map_slice::<L, 1>(self.0, &mut self.2, 1.0, &Pow(self.1));
    }
}

/// `out[i] = x[i]^y` by [`pow_positive`] on `path` (over the shorter length). An error if the
/// CPU cannot run `path`.
pub fn pow_slice(path: Path, x: &[f64], y: f64, out: &mut [f64]) -> Result<()> {
    try_run_on(path, PowSlice(x, y, [out]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::testing::{assert_paths_agree, pow_inputs, ulp};

    const YS: [f64; 8] = [5.0 / 7.0, 0.5, 0.9, 1.0, 2.0, 3.7, 4.0, 1e-3];

    /// Every vector path equals the scalar twin bit for bit on >= 10^6 inputs per `y` class
    /// (the surface's exponents, integers, the ends of the range, and `y` outside it).
    #[test]
    fn vector_paths_equal_scalar_twin() {
        let x = pow_inputs(1_000_000);
        assert!(x.len() >= 1_000_000);
        for y in YS.into_iter().chain([4.5, 0.0, -1.0, f64::NAN]) {
            assert_paths_agree::<1>(&format!("pow y = {y}"), &x, |p, x, a, _| {
                pow_slice(p, x, y, a)
            });
        }
    }

    /// Exact cases (no library involved): `0^y = 0`, `1^y = 1`, `4^0.5 = 2`, `2^k` of
    /// integer powers, `x^1 = x` on a grid.
    #[test]
    fn exact_values() {
        for y in YS {
            assert_eq!(pow_positive(0.0f64, y).to_bits(), 0);
            assert_eq!(pow_positive(1.0f64, y), 1.0);
        }
        assert_eq!(pow_positive(4.0f64, 0.5), 2.0);
        assert_eq!(pow_positive(2.0f64.powi(-600), 0.5), 2.0f64.powi(-300));
        assert_eq!(pow_positive(2.0f64.powi(100), 3.0), 2.0f64.powi(300));
        assert_eq!(pow_positive(9.0f64, 1.5), 27.0);
        // -0 and negative x take powf; powf(-0, 1) = -0.
        assert_eq!(pow_positive(-0.0f64, 1.0).to_bits(), (-0.0f64).to_bits());
        assert!(pow_positive(-2.0f64, 0.5).is_nan());
        assert!(pow_positive(f64::NAN, 0.5).is_nan());
        assert_eq!(pow_positive(f64::INFINITY, 0.5), f64::INFINITY);
    }

    /// Near the platform's libm at 2 ulps on the whole input set (the 1-ulp claim is measured
    /// against mpmath in tests/test_lane_math.py).
    #[test]
    fn near_libm() {
        let x = pow_inputs(200_000);
        for y in YS {
            for &v in &x {
                let (a, b) = (pow_positive(v, y), v.powf(y));
                if b.is_nan() || b == 0.0 || b.is_infinite() {
                    assert!(
                        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()),
                        "{v:e}^{y}"
                    );
                    continue;
                }
                assert!((a - b).abs() <= 2.0 * ulp(b), "{v:e}^{y}: {a:e} vs {b:e}");
            }
        }
    }
}
