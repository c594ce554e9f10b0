//! Exact powers of two from a double's exponent bits: the scalings that change no bit of a
//! result (the balanced hold's similarity, `CB`'s inversion) without `log2`/`powi`.

/// The mantissa bits of a double.
pub const MANTISSA: u64 = (1 << 52) - 1;

/// `2^k` exactly, for `k` in the normal range `[-1022, 1023]` (the caller keeps it there).
#[inline]
pub fn power_of_two(k: i32) -> f64 {
    f64::from_bits(((1023 + k) as u64) << 52)
}

/// `e` with `2^e <= x < 2^(e+1)` for a normal `x > 0` (the unbiased exponent field).
#[inline]
pub fn exponent(x: f64) -> i32 {
    ((x.to_bits() >> 52) & 0x7ff) as i32 - 1023
}
