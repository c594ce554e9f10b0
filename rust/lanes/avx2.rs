//! `F64x4`: four `f64` lanes in one AVX2 register (`__m256d`), a [`Lane`].
//!
//! Only created inside `#[target_feature(enable = "avx2")]` functions reached after
//! `is_x86_feature_detected!("avx2")` (see `Path`): its methods are `#[inline(always)]`, so
//! that they are compiled inside those functions with the AVX2 instructions; an `F64x4` on a
//! CPU without AVX2 would execute an illegal instruction. Each method is the packed
//! instruction of the scalar twin's operation (`scalar.rs`), with the same rounding.

use std::arch::x86_64::*;
use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Not, Sub};

use super::{Lane, LaneMask};

/// Four `f64` lanes (AVX2).
#[derive(Clone, Copy, Debug)]
pub struct F64x4(__m256d);

/// The mask of `F64x4`: a lane is true when its sign bit is set (comparisons give all ones).
#[derive(Clone, Copy, Debug)]
pub struct M64x4(__m256d);

// SAFETY (every `unsafe` block of this file): the intrinsics need AVX/AVX2, which the CPU has
// because an `F64x4` or `M64x4` exists only inside functions reached after the run-time check
// (module doc); they take and return registers, no memory beyond the local arrays.

impl BitAnd for M64x4 {
    type Output = M64x4;
    #[inline(always)]
    fn bitand(self, o: M64x4) -> M64x4 {
        M64x4(unsafe { _mm256_and_pd(self.0, o.0) })
    }
}

impl BitOr for M64x4 {
    type Output = M64x4;
    #[inline(always)]
    fn bitor(self, o: M64x4) -> M64x4 {
        M64x4(unsafe { _mm256_or_pd(self.0, o.0) })
    }
}

impl BitXor for M64x4 {
    type Output = M64x4;
    #[inline(always)]
    fn bitxor(self, o: M64x4) -> M64x4 {
        M64x4(unsafe { _mm256_xor_pd(self.0, o.0) })
    }
}

impl Not for M64x4 {
    type Output = M64x4;
    #[inline(always)]
    fn not(self) -> M64x4 {
        M64x4(unsafe { _mm256_xor_pd(self.0, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) })
    }
}

impl LaneMask for M64x4 {
    #[inline(always)]
    fn bitmask(self) -> u32 {
        (unsafe { _mm256_movemask_pd(self.0) }) as u32
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident, $intr:ident) => {
        impl $tr for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: F64x4) -> F64x4 {
                F64x4(unsafe { $intr(self.0, o.0) })
            }
        }
    };
}
binop!(Add, add, _mm256_add_pd);
binop!(Sub, sub, _mm256_sub_pd);
binop!(Mul, mul, _mm256_mul_pd);
binop!(Div, div, _mm256_div_pd);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        F64x4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
}

impl F64x4 {
    #[inline(always)]
    fn int(self) -> __m256i {
        unsafe { _mm256_castpd_si256(self.0) }
    }
    #[inline(always)]
    fn from_int(v: __m256i) -> F64x4 {
        F64x4(unsafe { _mm256_castsi256_pd(v) })
    }
    #[inline(always)]
    fn splat_bits(m: u64) -> __m256i {
        unsafe { _mm256_set1_epi64x(m as i64) }
    }
}

impl Lane for F64x4 {
    const LANES: usize = 4;
    type Mask = M64x4;
    type Array = [f64; 4];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        F64x4(unsafe { _mm256_set1_pd(v) })
    }
    #[inline(always)]
    fn from_array(a: [f64; 4]) -> Self {
        F64x4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        let mut a = [0.0; 4];
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F64x4(unsafe { _mm256_sqrt_pd(self.0) })
    }
    /// Four loads per column, not `vgatherqpd`: on AMD's first Zen generation the hardware
    /// gather of four lanes takes about 2.4 times as long as the loads
    /// (`cargo bench --bench lanes -- gather/`), and on the Xeon of session 15 it gained
    /// nothing on AVX2 over the lane-by-lane default (BENCHMARKS.md, sessions 15 and 18).
    /// The same values either way.
    #[inline(always)]
    fn gather_rows<const K: usize, const N: usize>(self, table: &[[f64; K]; N]) -> [Self; K] {
        const { assert!(N.is_power_of_two()) };
        // Loops, not closures (lane code stays inside its vector entry: `dd.rs`).
        let mut rows = [&table[0]; 4];
        for (row, v) in rows.iter_mut().zip(self.to_array()) {
            *row = &table[v.to_bits() as usize & (N - 1)];
        }
        let mut cols = [F64x4::splat(0.0); K];
        for (k, col) in cols.iter_mut().enumerate() {
            *col = F64x4(unsafe { _mm256_set_pd(rows[3][k], rows[2][k], rows[1][k], rows[0][k]) });
        }
        cols
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F64x4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M64x4 {
        M64x4(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn le(self, o: Self) -> M64x4 {
        M64x4(unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M64x4 {
        M64x4(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn ge(self, o: Self) -> M64x4 {
        M64x4(unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn eq(self, o: Self) -> M64x4 {
        M64x4(unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn select(m: M64x4, a: Self, b: Self) -> Self {
        F64x4(unsafe { _mm256_blendv_pd(b.0, a.0, m.0) })
    }
    #[inline(always)]
    fn round(self) -> Self {
        F64x4(unsafe {
            _mm256_round_pd::<{ _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC }>(self.0)
        })
    }
    #[inline(always)]
    fn bits_and(self, m: u64) -> Self {
        F64x4::from_int(unsafe { _mm256_and_si256(self.int(), F64x4::splat_bits(m)) })
    }
    #[inline(always)]
    fn bits_or(self, m: u64) -> Self {
        F64x4::from_int(unsafe { _mm256_or_si256(self.int(), F64x4::splat_bits(m)) })
    }
    #[inline(always)]
    fn bits_add(self, m: u64) -> Self {
        F64x4::from_int(unsafe { _mm256_add_epi64(self.int(), F64x4::splat_bits(m)) })
    }
    #[inline(always)]
    fn bits_sub(self, o: Self) -> Self {
        F64x4::from_int(unsafe { _mm256_sub_epi64(self.int(), o.int()) })
    }
    #[inline(always)]
    fn bits_xor(self, o: Self) -> Self {
        F64x4(unsafe { _mm256_xor_pd(self.0, o.0) })
    }
    #[inline(always)]
    fn bits_shr(self, n: u32) -> Self {
        F64x4::from_int(unsafe {
            _mm256_srl_epi64(self.int(), _mm_cvtsi64_si128(i64::from(n & 63)))
        })
    }
    #[inline(always)]
    fn bits_shl(self, n: u32) -> Self {
        F64x4::from_int(unsafe {
            _mm256_sll_epi64(self.int(), _mm_cvtsi64_si128(i64::from(n & 63)))
        })
    }
    #[inline(always)]
    fn bit_set(self, n: u32) -> M64x4 {
        M64x4(self.bits_shl(63 - (n & 63)).0)
    }
}
