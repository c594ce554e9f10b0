//! The scalar twin: `f64` as a [`Lane`] of one lane. Every method is the scalar instruction
//! of the AVX2 one in `avx2.rs` (same IEEE operation, same bits).

use super::Lane;

impl Lane for f64 {
    const LANES: usize = 1;
    type Mask = bool;
    type Array = [f64; 1];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn from_array(a: [f64; 1]) -> Self {
        a[0]
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 1] {
        [self]
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        f64::mul_add(self, b, c)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn eq(self, o: Self) -> bool {
        self == o
    }
    /// By the bit patterns, not a branch: a kernel's selects depend on the data (the
    /// quadrant), and a mispredicted branch costs more than the three integer operations.
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        let mask = (m as u64).wrapping_neg();
        f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
    }
    #[inline(always)]
    fn round(self) -> Self {
        self.round_ties_even()
    }
    #[inline(always)]
    fn bits_and(self, m: u64) -> Self {
        f64::from_bits(self.to_bits() & m)
    }
    #[inline(always)]
    fn bits_or(self, m: u64) -> Self {
        f64::from_bits(self.to_bits() | m)
    }
    #[inline(always)]
    fn bits_add(self, m: u64) -> Self {
        f64::from_bits(self.to_bits().wrapping_add(m))
    }
    #[inline(always)]
    fn bits_sub(self, o: Self) -> Self {
        f64::from_bits(self.to_bits().wrapping_sub(o.to_bits()))
    }
    #[inline(always)]
    fn bits_xor(self, o: Self) -> Self {
        f64::from_bits(self.to_bits() ^ o.to_bits())
    }
    #[inline(always)]
    fn bits_shr(self, n: u32) -> Self {
        f64::from_bits(self.to_bits() >> (n & 63))
    }
    #[inline(always)]
    fn bits_shl(self, n: u32) -> Self {
        f64::from_bits(self.to_bits() << (n & 63))
    }
    #[inline(always)]
    fn bit_set(self, n: u32) -> bool {
        (self.to_bits() >> (n & 63)) & 1 == 1
    }
}
