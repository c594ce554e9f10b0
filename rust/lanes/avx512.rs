//! `F64x8`: eight `f64` lanes in one AVX-512 register (`__m512d`), a [`Lane`].
//!
//! Only AVX-512F instructions (the foundation every AVX-512 CPU has; no DQ, so the bit
//! operations go through the integer forms). Created only inside
//! `#[target_feature(enable = "avx512f")]` functions reached after
//! `is_x86_feature_detected!("avx512f")` (see `Path`), as `F64x4` is for AVX2; each method
//! is the packed instruction of the scalar twin's operation (`scalar.rs`), with the same
//! rounding. Masks are the `k` registers (`__mmask8`, one bit per lane).

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Not, Sub};

use super::{Lane, LaneMask};

/// Eight `f64` lanes (AVX-512F).
#[derive(Clone, Copy, Debug)]
pub struct F64x8(__m512d);

/// The mask of `F64x8`: bit `i` for lane `i`.
#[derive(Clone, Copy, Debug)]
pub struct M64x8(__mmask8);

// SAFETY (every `unsafe` block of this file): the intrinsics need AVX-512F, which the CPU has
// because an `F64x8` exists only inside functions reached after the run-time check (module
// doc); they take and return registers, no memory beyond the local arrays.

impl BitAnd for M64x8 {
    type Output = M64x8;
    #[inline(always)]
    fn bitand(self, o: M64x8) -> M64x8 {
        M64x8(self.0 & o.0)
    }
}

impl BitOr for M64x8 {
    type Output = M64x8;
    #[inline(always)]
    fn bitor(self, o: M64x8) -> M64x8 {
        M64x8(self.0 | o.0)
    }
}

impl BitXor for M64x8 {
    type Output = M64x8;
    #[inline(always)]
    fn bitxor(self, o: M64x8) -> M64x8 {
        M64x8(self.0 ^ o.0)
    }
}

impl Not for M64x8 {
    type Output = M64x8;
    #[inline(always)]
    fn not(self) -> M64x8 {
        M64x8(!self.0)
    }
}

impl LaneMask for M64x8 {
    #[inline(always)]
    fn bitmask(self) -> u32 {
        u32::from(self.0)
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F64x8 {
            type Output = F64x8;
            #[inline(always)]
            fn $f(self, o: F64x8) -> F64x8 {
                F64x8(unsafe { $intr(self.0, o.0) })
            }
        }
    };
}
binop!(Add, add, _mm512_add_pd);
binop!(Sub, sub, _mm512_sub_pd);
binop!(Mul, mul, _mm512_mul_pd);
binop!(Div, div, _mm512_div_pd);

impl Neg for F64x8 {
    type Output = F64x8;
    #[inline(always)]
    fn neg(self) -> F64x8 {
        self.bits_xor(F64x8::splat(-0.0))
    }
}

impl F64x8 {
    #[inline(always)]
    fn int(self) -> __m512i {
        unsafe { _mm512_castpd_si512(self.0) }
    }
    #[inline(always)]
    fn from_int(v: __m512i) -> F64x8 {
        F64x8(unsafe { _mm512_castsi512_pd(v) })
    }
    #[inline(always)]
    fn splat_bits(m: u64) -> __m512i {
        unsafe { _mm512_set1_epi64(m as i64) }
    }
    #[inline(always)]
    fn count(n: u32) -> __m128i {
        unsafe { _mm_cvtsi64_si128(i64::from(n & 63)) }
    }
}

impl Lane for F64x8 {
    const LANES: usize = 8;
    type Mask = M64x8;
    type Array = [f64; 8];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        F64x8(unsafe { _mm512_set1_pd(v) })
    }
    #[inline(always)]
    fn from_array(a: [f64; 8]) -> Self {
        F64x8(unsafe { _mm512_loadu_pd(a.as_ptr()) })
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 8] {
        let mut a = [0.0; 8];
        unsafe { _mm512_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F64x8(unsafe { _mm512_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn gather_rows<const K: usize, const N: usize>(self, table: &[[f64; K]; N]) -> [Self; K] {
        const { assert!(N.is_power_of_two()) };
        let mut cols = [F64x8::splat(0.0); K];
        // SAFETY: every index is `(bits mod N) K + col < N K`, inside `table`.
        unsafe {
            let row =
                _mm512_and_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(N as i64 - 1));
            let mut at = _mm512_setzero_si512();
            for _ in 0..K {
                at = _mm512_add_epi64(at, row);
            }
            let base = table.as_ptr().cast::<f64>();
            for col in cols.iter_mut() {
                *col = F64x8(_mm512_i64gather_pd::<8>(at, base));
                at = _mm512_add_epi64(at, _mm512_set1_epi64(1));
            }
        }
        cols
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.bits_and(!(1u64 << 63))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M64x8 {
        M64x8(unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn le(self, o: Self) -> M64x8 {
        M64x8(unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M64x8 {
        M64x8(unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn ge(self, o: Self) -> M64x8 {
        M64x8(unsafe { _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M64x8 {
        M64x8(unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn select(m: M64x8, a: Self, b: Self) -> Self {
        // The blend takes its second operand where the mask bit is set.
        F64x8(unsafe { _mm512_mask_blend_pd(m.0, b.0, a.0) })
    }
    #[inline(always)]
    fn round(self) -> Self {
        // Scale 0 (integers), to nearest with ties to even, no exception.
        F64x8(unsafe {
            _mm512_roundscale_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(self.0)
        })
    }
    #[inline(always)]
    fn bits_and(self, m: u64) -> Self {
        F64x8::from_int(unsafe { _mm512_and_si512(self.int(), F64x8::splat_bits(m)) })
    }
    #[inline(always)]
    fn bits_or(self, m: u64) -> Self {
        F64x8::from_int(unsafe { _mm512_or_si512(self.int(), F64x8::splat_bits(m)) })
    }
    #[inline(always)]
    fn bits_add(self, m: u64) -> Self {
        F64x8::from_int(unsafe { _mm512_add_epi64(self.int(), F64x8::splat_bits(m)) })
    }
    #[inline(always)]
    fn bits_sub(self, o: Self) -> Self {
        F64x8::from_int(unsafe { _mm512_sub_epi64(self.int(), o.int()) })
    }
    #[inline(always)]
    fn bits_xor(self, o: Self) -> Self {
        F64x8::from_int(unsafe { _mm512_xor_si512(self.int(), o.int()) })
    }
    #[inline(always)]
    fn bits_shr(self, n: u32) -> Self {
        F64x8::from_int(unsafe { _mm512_srl_epi64(self.int(), F64x8::count(n)) })
    }
    #[inline(always)]
    fn bits_shl(self, n: u32) -> Self {
        F64x8::from_int(unsafe { _mm512_sll_epi64(self.int(), F64x8::count(n)) })
    }
    #[inline(always)]
    fn bit_set(self, n: u32) -> M64x8 {
        M64x8(unsafe { _mm512_test_epi64_mask(self.int(), F64x8::splat_bits(1u64 << (n & 63))) })
    }
}
