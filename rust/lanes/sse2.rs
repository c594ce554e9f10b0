//! `F64x2`: two `f64` lanes in one SSE2 register (`__m128d`), a [`Lane`].
//!
//! SSE2 is part of the x86-64 baseline, so an `F64x2` needs no run-time check and may be used
//! anywhere on x86-64. Besides being the narrowest vector path, it is how the scalar path
//! evaluates the lane kernels two at a time with the scalar twin's bits: the 2-DOF arm's two
//! `sin_cos` per evaluation and the surface's two `pow` per step ([`Kernel`](super::Kernel)).
//! Each method is the packed instruction of the scalar twin's operation (`scalar.rs`), with the
//! same rounding. SSE2 has no `blendv` and no packed rounding: a select is `and`/`andnot`/`or`
//! on full masks, and `round` is the scalar rounding per lane (no kernel uses it in its hot
//! part; they round by the shifter).

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Not, Sub};

use super::{Lane, LaneMask};

/// Two `f64` lanes (SSE2).
#[derive(Clone, Copy, Debug)]
pub struct F64x2(__m128d);

/// The mask of `F64x2`: every bit of a true lane set (as the comparisons give it), so that a
/// select is a bitwise blend.
#[derive(Clone, Copy, Debug)]
pub struct M64x2(__m128d);

// SAFETY (every `unsafe` block of this file): the intrinsics need SSE2, which every x86-64 CPU
// has; they take and return registers, no memory beyond the local arrays.

impl BitAnd for M64x2 {
    type Output = M64x2;
    #[inline(always)]
    fn bitand(self, o: M64x2) -> M64x2 {
        M64x2(unsafe { _mm_and_pd(self.0, o.0) })
    }
}

impl BitOr for M64x2 {
    type Output = M64x2;
    #[inline(always)]
    fn bitor(self, o: M64x2) -> M64x2 {
        M64x2(unsafe { _mm_or_pd(self.0, o.0) })
    }
}

impl BitXor for M64x2 {
    type Output = M64x2;
    #[inline(always)]
    fn bitxor(self, o: M64x2) -> M64x2 {
        M64x2(unsafe { _mm_xor_pd(self.0, o.0) })
    }
}

impl Not for M64x2 {
    type Output = M64x2;
    #[inline(always)]
    fn not(self) -> M64x2 {
        M64x2(unsafe { _mm_xor_pd(self.0, _mm_castsi128_pd(_mm_set1_epi64x(-1))) })
    }
}

impl LaneMask for M64x2 {
    #[inline(always)]
    fn bitmask(self) -> u32 {
        (unsafe { _mm_movemask_pd(self.0) }) as u32
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F64x2 {
            type Output = F64x2;
            #[inline(always)]
            fn $f(self, o: F64x2) -> F64x2 {
                F64x2(unsafe { $intr(self.0, o.0) })
            }
        }
    };
}
binop!(Add, add, _mm_add_pd);
binop!(Sub, sub, _mm_sub_pd);
binop!(Mul, mul, _mm_mul_pd);
binop!(Div, div, _mm_div_pd);

impl Neg for F64x2 {
    type Output = F64x2;
    #[inline(always)]
    fn neg(self) -> F64x2 {
        F64x2(unsafe { _mm_xor_pd(self.0, _mm_set1_pd(-0.0)) })
    }
}

impl F64x2 {
    #[inline(always)]
    fn int(self) -> __m128i {
        unsafe { _mm_castpd_si128(self.0) }
    }
    #[inline(always)]
    fn from_int(v: __m128i) -> F64x2 {
        F64x2(unsafe { _mm_castsi128_pd(v) })
    }
    #[inline(always)]
    fn splat_bits(m: u64) -> __m128i {
        unsafe { _mm_set1_epi64x(m as i64) }
    }
}

impl Lane for F64x2 {
    const LANES: usize = 2;
    type Mask = M64x2;
    type Array = [f64; 2];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        F64x2(unsafe { _mm_set1_pd(v) })
    }
    #[inline(always)]
    fn from_array(a: [f64; 2]) -> Self {
        F64x2(unsafe { _mm_loadu_pd(a.as_ptr()) })
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 2] {
        let mut a = [0.0; 2];
        unsafe { _mm_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F64x2(unsafe { _mm_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F64x2(unsafe { _mm_andnot_pd(_mm_set1_pd(-0.0), self.0) })
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M64x2 {
        M64x2(unsafe { _mm_cmplt_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn le(self, o: Self) -> M64x2 {
        M64x2(unsafe { _mm_cmple_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M64x2 {
        M64x2(unsafe { _mm_cmpgt_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn ge(self, o: Self) -> M64x2 {
        M64x2(unsafe { _mm_cmpge_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M64x2 {
        M64x2(unsafe { _mm_cmpeq_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn select(m: M64x2, a: Self, b: Self) -> Self {
        F64x2(unsafe { _mm_or_pd(_mm_and_pd(m.0, a.0), _mm_andnot_pd(m.0, b.0)) })
    }
    #[inline(always)]
    fn round(self) -> Self {
        let [a, b] = self.to_array();
        Self::from_array([a.round_ties_even(), b.round_ties_even()])
    }
    #[inline(always)]
    fn bits_and(self, m: u64) -> Self {
        F64x2::from_int(unsafe { _mm_and_si128(self.int(), F64x2::splat_bits(m)) })
    }
    #[inline(always)]
    fn bits_or(self, m: u64) -> Self {
        F64x2::from_int(unsafe { _mm_or_si128(self.int(), F64x2::splat_bits(m)) })
    }
    #[inline(always)]
    fn bits_add(self, m: u64) -> Self {
        F64x2::from_int(unsafe { _mm_add_epi64(self.int(), F64x2::splat_bits(m)) })
    }
    #[inline(always)]
    fn bits_sub(self, o: Self) -> Self {
        F64x2::from_int(unsafe { _mm_sub_epi64(self.int(), o.int()) })
    }
    #[inline(always)]
    fn bits_xor(self, o: Self) -> Self {
        F64x2(unsafe { _mm_xor_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn bits_shr(self, n: u32) -> Self {
        F64x2::from_int(unsafe { _mm_srl_epi64(self.int(), _mm_cvtsi64_si128(i64::from(n & 63))) })
    }
    #[inline(always)]
    fn bits_shl(self, n: u32) -> Self {
        F64x2::from_int(unsafe { _mm_sll_epi64(self.int(), _mm_cvtsi64_si128(i64::from(n & 63))) })
    }
    /// Bit `n` moved to the sign bit, then the sign spread over the lane (`psrad` fills each
    /// 32-bit half with its sign; the shuffle copies the high half's to both).
    #[inline(always)]
    fn bit_set(self, n: u32) -> M64x2 {
        let top = self.bits_shl(63 - (n & 63)).int();
        M64x2(unsafe {
            _mm_castsi128_pd(_mm_shuffle_epi32::<0b11_11_01_01>(_mm_srai_epi32::<31>(
                top,
            )))
        })
    }
}
