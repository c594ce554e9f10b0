//! `Twin<L, M>`: two values of a lane type side by side, a [`Lane`] of `M = 2 * L::LANES`
//! lanes (lanes `0..L::LANES` in the first half). Each operation is the half type's operation
//! on both halves, so every lane rounds as the half type's lane does (the same bits as the
//! scalar twin), and the two halves are independent chains of instructions: while one half
//! waits on the latency of a division or of a polynomial's next term, the CPU works on the
//! other. The lane loop's step is one long dependent chain per group (the RK4's stages, the
//! sines' polynomials), so two groups interleaved in one instruction stream keep more of the
//! vector units busy than one (BENCHMARKS.md, session 19).

use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Not, Sub};

use super::{Lane, LaneMask};

/// Two `L` side by side: `M = 2 * L::LANES` lanes (checked when compiled).
#[derive(Clone, Copy, Debug)]
pub struct Twin<L, const M: usize>(L, L);

/// The mask of a `Twin`: the halves' masks.
pub struct TwinMask<L: Lane>(L::Mask, L::Mask);

impl<L: Lane> Clone for TwinMask<L> {
    #[inline(always)]
    fn clone(&self) -> Self {
        *self
    }
}

impl<L: Lane> Copy for TwinMask<L> {}

macro_rules! mask_op {
    ($tr:ident, $f:ident) => {
        impl<L: Lane> $tr for TwinMask<L> {
            type Output = TwinMask<L>;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                TwinMask(self.0.$f(o.0), self.1.$f(o.1))
            }
        }
    };
}
mask_op!(BitAnd, bitand);
mask_op!(BitOr, bitor);
mask_op!(BitXor, bitxor);

impl<L: Lane> Not for TwinMask<L> {
    type Output = TwinMask<L>;
    #[inline(always)]
    fn not(self) -> Self {
        TwinMask(!self.0, !self.1)
    }
}

impl<L: Lane> LaneMask for TwinMask<L> {
    #[inline(always)]
    fn bitmask(self) -> u32 {
        self.0.bitmask() | (self.1.bitmask() << L::LANES)
    }
}

macro_rules! binop {
    ($tr:ident, $f:ident) => {
        impl<L: Lane, const M: usize> $tr for Twin<L, M> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Twin(self.0.$f(o.0), self.1.$f(o.1))
            }
        }
    };
}
binop!(Add, add);
binop!(Sub, sub);
binop!(Mul, mul);
binop!(Div, div);

impl<L: Lane, const M: usize> Neg for Twin<L, M> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Twin(-self.0, -self.1)
    }
}

/// A method of both halves: `Twin(self.0.f(args), self.1.f(args))` (or the masks').
macro_rules! halves {
    ($(fn $f:ident(self $(, $a:ident: $t:ty)*) -> $out:ident;)*) => {
        $(
            #[inline(always)]
            fn $f(self $(, $a: $t)*) -> halves!(@ty $out) {
                halves!(@make $out, self.0.$f($($a),*), self.1.$f($($a),*))
            }
        )*
    };
    (@ty Lane) => { Self };
    (@ty Mask) => { TwinMask<L> };
    (@make Lane, $x:expr, $y:expr) => { Twin($x, $y) };
    (@make Mask, $x:expr, $y:expr) => { TwinMask($x, $y) };
}

/// `o`'s halves, for the methods of two operands.
macro_rules! halves2 {
    ($(fn $f:ident(self, o) -> $out:ident;)*) => {
        $(
            #[inline(always)]
            fn $f(self, o: Self) -> halves!(@ty $out) {
                halves!(@make $out, self.0.$f(o.0), self.1.$f(o.1))
            }
        )*
    };
}

impl<L: Lane, const M: usize> Lane for Twin<L, M> {
    const LANES: usize = {
        assert!(M == 2 * L::LANES);
        M
    };
    type Mask = TwinMask<L>;
    type Array = [f64; M];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        Twin(L::splat(v), L::splat(v))
    }
    #[inline(always)]
    fn from_array(a: [f64; M]) -> Self {
        const { assert!(M == 2 * L::LANES) };
        let (mut lo, mut hi) = (L::splat(0.0).to_array(), L::splat(0.0).to_array());
        lo.as_mut().copy_from_slice(&a[..L::LANES]);
        hi.as_mut().copy_from_slice(&a[L::LANES..]);
        Twin(L::from_array(lo), L::from_array(hi))
    }
    #[inline(always)]
    fn to_array(self) -> [f64; M] {
        const { assert!(M == 2 * L::LANES) };
        let mut a = [0.0; M];
        a[..L::LANES].copy_from_slice(self.0.to_array().as_ref());
        a[L::LANES..].copy_from_slice(self.1.to_array().as_ref());
        a
    }
    #[inline(always)]
    fn select(m: TwinMask<L>, a: Self, b: Self) -> Self {
        Twin(L::select(m.0, a.0, b.0), L::select(m.1, a.1, b.1))
    }
    #[inline(always)]
    fn gather_rows<const K: usize, const N: usize>(self, table: &[[f64; K]; N]) -> [Self; K] {
        const { assert!(N.is_power_of_two()) };
        let (lo, hi) = (self.0.gather_rows(table), self.1.gather_rows(table));
        let mut cols = [Self::splat(0.0); K];
        for (col, (l, h)) in cols.iter_mut().zip(lo.into_iter().zip(hi)) {
            *col = Twin(l, h);
        }
        cols
    }
    halves! {
        fn abs(self) -> Lane;
        fn round(self) -> Lane;
        fn sqrt(self) -> Lane;
        fn bits_and(self, m: u64) -> Lane;
        fn bits_or(self, m: u64) -> Lane;
        fn bits_add(self, m: u64) -> Lane;
        fn bits_shr(self, n: u32) -> Lane;
        fn bits_shl(self, n: u32) -> Lane;
        fn bit_set(self, n: u32) -> Mask;
    }
    halves2! {
        fn lt(self, o) -> Mask;
        fn le(self, o) -> Mask;
        fn gt(self, o) -> Mask;
        fn ge(self, o) -> Mask;
        fn eq(self, o) -> Mask;
        fn bits_sub(self, o) -> Lane;
        fn bits_xor(self, o) -> Lane;
    }
}
