//! Lanes: an `f64`-like type of `LANES` lanes, so that one kernel written once over [`Lane`]
//! runs on one value (`f64`, the scalar twin) or on two, four or eight at a time (`F64x2`, SSE2;
//! `F64x4`, AVX2; `F64x8`, AVX-512F; the SSE2 and AVX2 paths run two registers side by side,
//! [`Twin`](twin::Twin)), with the
//! SAME BITS in every lane. This is the foundation of issue 18 (seeds of a Monte Carlo batch
//! in SIMD lanes): row `k` of a lane batch can equal the scalar run of seed `k` only if every
//! operation on a lane rounds exactly as the scalar one does.
//!
//! # The bit-identity rule
//!
//! A kernel generic over [`Lane`] uses only operations whose result is defined by IEEE 754
//! to the bit and is computed identically by the scalar (SSE2 `*sd`) and the packed
//! (AVX `*pd`) instruction:
//!
//! - `+ - * /` and `sqrt` (correctly rounded, round-to-nearest-even, no flush to zero: the
//!   process keeps the default MXCSR), negation and `abs` (sign bit only), comparisons
//!   (ordered, quiet: false on NaN, like Rust's `<`), `select`, `round` (to nearest, ties to
//!   even: `roundpd` with `_MM_FROUND_TO_NEAREST_INT` and `f64::round_ties_even`), and the bit
//!   operations on the 64-bit patterns ([`Lane::bits_and`] and its siblings).
//! - NO fused multiply-add: `mul_add` without hardware FMA is a slow software call, and a
//!   fused product on one path only changes the rounding. Rust never contracts `a * b + c`
//!   by itself, and the crate does not enable the `fma` target feature (docs/SIMD.md records
//!   an experiment with FMA on every path, branch `s8-fma`).
//! - No approximate instruction (`rcp`, `rsqrt`), no `sqrt`-free tricks that differ, no
//!   library call inside the vector part. A lane the kernel does not cover (out of range, NaN,
//!   infinite) is recomputed per lane by the same library function on every path
//!   ([`fallback`]), so its bits agree too.
//! - The operations are written in the same order on every path (the kernel is one generic
//!   function); the compiler does not reassociate floating-point arithmetic.
//!
//! NaN payloads and signs are not part of the rule: when an operation has NaN operands, x86
//! returns one of them by operand position, and the compiler may swap the operands of a
//! commutative `+` or `*` on one path and not on another (and would pick among `vfmadd132`,
//! `213`, `231` if FMA were used), so a NaN result is NaN on every path but not always the
//! same NaN. A kernel's fallback replaces every lane whose input is NaN, so no payload
//! produced inside the vector part reaches its results; the lane loop must compare (or
//! canonicalize) NaN results as NaN, not by their bits.
//!
//! # Picking the path
//!
//! [`Path::best`] is the widest path the CPU offers (AVX-512F, else AVX2, after
//! `is_x86_feature_detected!`; otherwise SSE2, which every x86-64 CPU has; non-x86 targets
//! take the scalar twin). The AVX types are only created inside `#[target_feature]` functions
//! reached after that check (`dispatch.rs`); `F64x2` needs none. The wheel stays portable.
//!
//! # Two registers per group
//!
//! A path's lane type may be two registers side by side ([`Twin`](twin::Twin)): one group
//! of seeds is then two independent chains of instructions, and the CPU overlaps them where
//! one chain alone leaves its units waiting on latencies (the RK4's stages, the polynomials,
//! the divisions). On SSE2 and AVX2 that is about a fifth faster on the first Zen generation
//! (BENCHMARKS.md, session 19); AVX-512 keeps one register until a machine with it measures
//! the twin (docs/SIMD.md, item 10). Lane code must then stay inside its vector entry even
//! when it grows: no `std::array::from_fn` ([`each`]) and no closures kept as values.

#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2;
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx512;
mod dd;
mod dispatch;
pub(crate) mod normal;
pub mod pow;
#[rustfmt::skip] // generated: scripts/pow_tables.py
mod pow_table;
mod scalar;
pub mod source;
#[cfg(target_arch = "x86_64")]
pub(crate) mod sse2;
pub mod trig;
#[cfg(target_arch = "x86_64")]
mod twin;
#[cfg(target_arch = "x86_64")]
pub(crate) use twin::Twin;

use std::ops::{Add, BitAnd, BitOr, BitXor, Div, Mul, Neg, Not, Sub};

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::F64x4;
#[cfg(target_arch = "x86_64")]
pub(crate) use avx512::F64x8;
pub use dispatch::{run_on, try_run_on, LaneTask};
pub use source::{Kernel, Libm, PlantTrig, PowSource, SurfacePow, TrigSource};
#[cfg(target_arch = "x86_64")]
pub(crate) use sse2::F64x2;

/// The lane mask of a [`Lane`] type: one boolean per lane (`bool` for the scalar twin; for
/// AVX2, a lane is true when the sign bit of its 64-bit pattern is set, as `blendv` and
/// `movemask` read it).
pub trait LaneMask:
    Copy + BitAnd<Output = Self> + BitOr<Output = Self> + BitXor<Output = Self> + Not<Output = Self>
{
    /// Bit `i` set when lane `i` is true.
    fn bitmask(self) -> u32;
    /// Any lane true.
    #[inline(always)]
    fn any(self) -> bool {
        self.bitmask() != 0
    }
}

impl LaneMask for bool {
    #[inline(always)]
    fn bitmask(self) -> u32 {
        self as u32
    }
}

/// A `Copy` `f64`-like value of [`Lane::LANES`] lanes. Every method acts lane by lane and
/// follows the bit-identity rule of this module.
pub trait Lane:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The number of lanes.
    const LANES: usize;
    /// One boolean per lane.
    type Mask: LaneMask;
    /// `[f64; LANES]`.
    type Array: Copy + AsRef<[f64]> + AsMut<[f64]>;

    /// Every lane `v`.
    fn splat(v: f64) -> Self;
    /// Lane `i` from `a[i]`.
    fn from_array(a: Self::Array) -> Self;
    /// Lane `i` into `a[i]`.
    fn to_array(self) -> Self::Array;
    /// Every lane from the first `LANES` entries of `s`; `None` if `s` is shorter.
    #[inline(always)]
    fn from_slice(s: &[f64]) -> Option<Self> {
        let mut a = Self::splat(0.0).to_array();
        let src = s.get(..Self::LANES)?;
        a.as_mut().copy_from_slice(src);
        Some(Self::from_array(a))
    }
    /// `|x|` (clears the sign bit).
    fn abs(self) -> Self;
    /// `self < o`.
    fn lt(self, o: Self) -> Self::Mask;
    /// `self <= o`.
    fn le(self, o: Self) -> Self::Mask;
    /// `self > o`.
    fn gt(self, o: Self) -> Self::Mask;
    /// `self >= o`.
    fn ge(self, o: Self) -> Self::Mask;
    /// `self == o` (false on NaN; `-0 == +0`).
    fn eq(self, o: Self) -> Self::Mask;
    /// `a` where `m`, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Round to the nearest integer, ties to even (`-0.4 -> -0.0`, NaN stays NaN).
    fn round(self) -> Self;
    /// Bitwise `and` of the 64-bit patterns with `m`.
    fn bits_and(self, m: u64) -> Self;
    /// Bitwise `or` of the 64-bit patterns with `m`.
    fn bits_or(self, m: u64) -> Self;
    /// Wrapping 64-bit integer addition of `m` to the patterns.
    fn bits_add(self, m: u64) -> Self;
    /// Wrapping 64-bit integer subtraction of the patterns of `o` from those of `self`.
    fn bits_sub(self, o: Self) -> Self;
    /// Bitwise `xor` of the 64-bit patterns of `self` and `o`.
    fn bits_xor(self, o: Self) -> Self;
    /// Logical right shift of the patterns by `n < 64`.
    fn bits_shr(self, n: u32) -> Self;
    /// Left shift of the patterns by `n < 64`.
    fn bits_shl(self, n: u32) -> Self;
    /// The lanes whose pattern has bit `n < 64` set.
    fn bit_set(self, n: u32) -> Self::Mask;
    /// `sqrt(x)`, correctly rounded (IEEE 754: `sqrtsd` and `vsqrtpd` give the same bits).
    fn sqrt(self) -> Self;

    /// Row `bits(self) mod N` of `table` for every lane, one value per column (`N` a power of
    /// two, checked when compiled: the mask keeps every index inside the table, whatever the
    /// lane holds). Loads only, so every path reads the same values as the scalar twin; lane
    /// by lane here and on AVX2 (faster than `vgatherqpd` on Zen 1: avx2.rs), the hardware
    /// gather on AVX-512.
    #[inline(always)]
    fn gather_rows<const K: usize, const N: usize>(self, table: &[[f64; K]; N]) -> [Self; K] {
        const { assert!(N.is_power_of_two()) };
        let mut cols = [Self::splat(0.0).to_array(); K];
        for (lane, v) in self.to_array().as_ref().iter().enumerate() {
            let row = &table[v.to_bits() as usize & (N - 1)];
            for (col, x) in cols.iter_mut().zip(row) {
                col.as_mut()[lane] = *x;
            }
        }
        // A loop, not `array::map` (`each`).
        let mut out = [Self::splat(0.0); K];
        for (o, col) in out.iter_mut().zip(cols) {
            *o = Self::from_array(col);
        }
        out
    }
    /// `|self|` with the sign bit of `sign` (`f64::copysign`).
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        self.abs().bits_xor(sign.bits_and(SIGN_BIT))
    }
    /// The NaN lanes.
    #[inline(always)]
    fn is_nan(self) -> Self::Mask {
        !self.eq(self)
    }
    /// The finite lanes (neither infinite nor NaN).
    #[inline(always)]
    fn is_finite(self) -> Self::Mask {
        self.abs().le(Self::splat(f64::MAX))
    }
    /// The smaller lane by `f64::min`'s rule (IEEE 754-2008 `minNum`, except that a signalling
    /// NaN also gives the other operand, as in Rust): a NaN operand gives the other one. The
    /// packed `vminpd` alone does not (it returns its second operand when either is NaN), and
    /// whether a NaN torque survives a clamp decides whether a run diverges, so the lanes must
    /// follow the scalar rule. Of `-0` and `+0`, `self`.
    #[inline(always)]
    fn min_num(self, o: Self) -> Self {
        Self::select(o.lt(self) | self.is_nan(), o, self)
    }
    /// The larger lane by `maxNum` (`f64::max`'s rule; see [`Lane::min_num`]).
    #[inline(always)]
    fn max_num(self, o: Self) -> Self {
        Self::select(o.gt(self) | self.is_nan(), o, self)
    }
}

/// The sign bit of an `f64` pattern.
pub(crate) const SIGN_BIT: u64 = 1 << 63;

/// `1.5 * 2^52`. For `|t| < 2^51`, `t + SHIFTER` lies in `[2^52, 2^53)`, where the ulp is 1, so
/// the addition rounds `t` to the nearest integer, ties to even (`SHIFTER` is even), and the
/// sum holds that integer in its low mantissa bits.
pub(crate) const SHIFTER: f64 = 6755399441055744.0;

/// `(q, k)` with `k = round_ties_even(t)` and `q = k + SHIFTER` (its low bits: `k` modulo a
/// power of two), for `|t| < 2^51`, by two additions: no rounding instruction, and none of
/// the `rint` calls that `f64::round_ties_even` makes without SSE4.1 (the portable baseline).
/// Where `t` rounds to zero from below, `k` is `+0` (`round_ties_even` gives `-0`). Beyond
/// `2^51` the result is meaningless; the kernels recompute such lanes by libm.
#[inline(always)]
pub(crate) fn round_by_shifter<L: Lane>(t: L) -> (L, L) {
    let q = t + L::splat(SHIFTER);
    (q, q - L::splat(SHIFTER))
}

/// `[f(0), ..., f(N - 1)]` for lane code: `std::array::from_fn` as a plain loop. `from_fn`
/// goes through `try_from_fn`, which the compiler may leave out of line, and so out of the
/// vector entry (module `dispatch`), once the code around it grows: with two registers per
/// lane group (`Twin`), the RK4's and the controller's `from_fn` took a quarter of the lane
/// loop's instructions (callgrind, session 19).
#[inline(always)]
pub(crate) fn each<L: Lane, const N: usize>(mut f: impl FnMut(usize) -> L) -> [L; N] {
    let mut out = [L::splat(0.0); N];
    for (i, v) in out.iter_mut().enumerate() {
        *v = f(i);
    }
    out
}

/// Row `bits(idx) mod N` of `table` for every lane, one value per column ([`Lane::gather_rows`]).
#[inline(always)]
pub(crate) fn gather<L: Lane, const K: usize, const N: usize>(
    idx: L,
    table: &[[f64; K]; N],
) -> [L; K] {
    const { assert!(N.is_power_of_two()) };
    idx.gather_rows(table)
}

/// Which implementation of the lane kernels runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// The scalar twin (`f64`, one lane).
    Scalar,
    /// SSE2 (x86-64 only, where every CPU has it): four seeds, two registers of two lanes.
    Sse2,
    /// AVX2 (x86-64 only): eight seeds, two registers of four lanes.
    Avx2,
    /// AVX-512F (x86-64 only): eight seeds, one register.
    Avx512,
}

impl Path {
    /// Every path, narrowest first.
    pub const ALL: [Path; 4] = [Path::Scalar, Path::Sse2, Path::Avx2, Path::Avx512];
    /// The vector paths, narrowest first (`ALL` without the scalar twin).
    pub const VECTOR: [Path; 3] = [Path::ALL[1], Path::ALL[2], Path::ALL[3]];

    /// The widest path this CPU can run (by register: AVX-512, AVX2, SSE2).
    pub fn best() -> Path {
        Path::ALL
            .into_iter()
            .rev()
            .find(|p| p.available())
            .unwrap_or(Path::Scalar)
    }

    /// Whether this CPU can run the path.
    pub fn available(self) -> bool {
        match self {
            Path::Scalar => true,
            Path::Sse2 => cfg!(target_arch = "x86_64"),
            #[cfg(target_arch = "x86_64")]
            Path::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Path::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            Path::Avx2 | Path::Avx512 => false,
        }
    }

    /// The number of lanes: the seeds of one group, its lane type's `LANES` (`dispatch.rs`),
    /// whether or not this CPU can run the path (1 for the scalar twin, and for the x86 paths
    /// on other targets).
    pub fn lanes(self) -> usize {
        match self {
            #[cfg(target_arch = "x86_64")]
            Path::Sse2 => <dispatch::Sse2Lanes as Lane>::LANES,
            #[cfg(target_arch = "x86_64")]
            Path::Avx2 => <dispatch::Avx2Lanes as Lane>::LANES,
            #[cfg(target_arch = "x86_64")]
            Path::Avx512 => <dispatch::Avx512Lanes as Lane>::LANES,
            _ => 1,
        }
    }

    /// The path's name (`"scalar"`, `"sse2"`, `"avx2"`, `"avx512"`).
    pub fn name(self) -> &'static str {
        match self {
            Path::Scalar => "scalar",
            Path::Sse2 => "sse2",
            Path::Avx2 => "avx2",
            Path::Avx512 => "avx512",
        }
    }

    /// The path of a name ([`Path::name`], or `"best"`).
    pub fn from_name(name: &str) -> Option<Path> {
        if name == "best" {
            return Some(Path::best());
        }
        Path::ALL.into_iter().find(|p| p.name() == name)
    }
}

/// Replace lane `i` of `out` by `f(x[i])` for every lane `i` of `bad`: the per-lane exact path
/// of a kernel, taken identically on every path (one library call per covered lane).
#[inline(always)]
pub fn fallback<L: Lane>(bad: L::Mask, x: L, out: L, f: impl Fn(f64) -> f64) -> L {
    let bits = bad.bitmask();
    if bits == 0 {
        return out;
    }
    let xa = x.to_array();
    let mut oa = out.to_array();
    for (i, (o, xi)) in oa.as_mut().iter_mut().zip(xa.as_ref()).enumerate() {
        if bits & (1 << i) != 0 {
            *o = f(*xi);
        }
    }
    L::from_array(oa)
}

/// A kernel of `M` outputs per input, for [`map_slice`] (a trait, not a closure: see
/// `dd.rs` on closures in lane code).
pub(crate) trait SliceKernel<const M: usize> {
    /// The outputs of the lanes `x`.
    fn apply<L: Lane>(&self, x: L) -> [L; M];
}

/// Apply a lane kernel to a slice: `out[j][i] = k(x[i])[j]`. The tail shorter than `LANES` is
/// padded with `pad` (any value inside the kernel's range) and dropped.
#[inline(always)]
pub(crate) fn map_slice<L: Lane, const M: usize>(
    x: &[f64],
    out: &mut [&mut [f64]; M],
    pad: f64,
    k: &impl SliceKernel<M>,
) {
    let n = out.iter().map(|o| o.len()).fold(x.len(), usize::min);
    let mut i = 0;
    while i < n {
        let take = L::LANES.min(n - i);
        let mut a = L::splat(pad).to_array();
        a.as_mut()[..take].copy_from_slice(&x[i..i + take]);
        let r = k.apply(L::from_array(a));
        for (o, v) in out.iter_mut().zip(r) {
            o[i..i + take].copy_from_slice(&v.to_array().as_ref()[..take]);
        }
        i += take;
    }
}

#[cfg(test)]
pub(crate) mod testing;

#[cfg(test)]
mod tests {
    use super::*;

    /// `round_by_shifter` is `round_ties_even` over its range (ties both ways, small negatives,
    /// +-0, the range's ends, random values), and `q`'s low bits are `k` modulo 4.
    #[test]
    fn shifter_rounds_ties_to_even() {
        use rand::{Rng, SeedableRng};
        let mut t: Vec<f64> = vec![0.0, -0.0, 1e-300, -1e-300, 0.49999999999999994, -0.5];
        for n in -1000..1000 {
            let n = f64::from(n);
            t.extend([n, n + 0.5, n - 0.5, n + 0.25, n + 0.75]);
            t.extend([n + 0.5, n - 0.5].map(|v: f64| f64::from_bits(v.to_bits() + 1)));
        }
        let top = 2f64.powi(51);
        for v in [top - 0.5, top - 1.0, top - 1.5, 2f64.powi(50) + 0.5] {
            t.extend([v, -v]);
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(51);
        for _ in 0..100_000 {
            let e = rng.random_range(-60.0..50.9);
            t.push(rng.random_range(-1.0..1.0) * 2f64.powf(e));
        }
        for &v in &t {
            let (q, k) = round_by_shifter(v);
            assert!(
                k == v.round_ties_even(),
                "{v:e}: {k} against {}",
                v.round_ties_even()
            );
            let low = (q.to_bits() & 3) as i64;
            assert_eq!(low, (k as i64).rem_euclid(4), "{v:e}");
        }
    }

    /// The number of results per lane of [`Ops`].
    const OPS: usize = 29;
    /// Its first results that are arithmetic (the rest are bit operations and masks).
    const ARITHMETIC: usize = 13;

    /// The table of [`Ops`]'s `gather_rows` (64 rows of 3 distinct values).
    fn gather_table() -> [[f64; 3]; 64] {
        std::array::from_fn(|i| std::array::from_fn(|c| (3 * i + c) as f64 + 0.5))
    }

    /// Every method of the trait on the lanes of `(x, y, z)`, as bit patterns (masks as 0/1),
    /// on the lane type of the path; the last three, `gather_rows` by the bits of `x`.
    struct Ops<'a>(&'a [f64], &'a [f64], &'a [f64]);

    impl LaneTask for Ops<'_> {
        type Output = Vec<[u64; OPS]>;
        #[inline(always)]
        fn run<L: Lane>(self) -> Self::Output {
            let mut out = Vec::with_capacity(self.0.len());
            let n = self.0.len() / L::LANES * L::LANES;
            let table = gather_table();
            for i in (0..n).step_by(L::LANES) {
                let lanes = |v: &[f64]| L::from_slice(&v[i..]).expect("a full batch");
                let (x, y, z) = (lanes(self.0), lanes(self.1), lanes(self.2));
                let k = shift(i);
                let m = x.lt(y);
                let v = [
                    x + y,
                    x - y,
                    x * y,
                    x / y,
                    -x,
                    x.abs(),
                    x.sqrt(),
                    x * y + z,
                    x.copysign(y),
                    x.min_num(y),
                    x.max_num(y),
                    x.round(),
                    L::select(m, x, y),
                    x.bits_and(0x800f_ffff_0000_ffff),
                    x.bits_or(0x0010_0000_0000_0001),
                    x.bits_add(0x0000_0001_0000_0003),
                    x.bits_sub(y),
                    x.bits_xor(y),
                    x.bits_shr(k),
                    x.bits_shl(k),
                    // Selects by masks of other origins (SSE2 blends by every bit of the mask).
                    L::select(x.bit_set(k), x, y),
                    L::select(!m & x.is_finite(), x, z),
                ]
                .map(|v| v.to_array());
                let masks = [
                    m,
                    x.le(y),
                    x.gt(y) | x.ge(y) & x.eq(y),
                    x.bit_set(k) ^ x.is_nan() ^ !x.is_finite(),
                ]
                .map(|m| m.bitmask());
                let rows = x.gather_rows(&table).map(|v| v.to_array());
                for j in 0..L::LANES {
                    let mut r = [0u64; OPS];
                    for (k, a) in v.iter().enumerate() {
                        r[k] = a.as_ref()[j].to_bits();
                    }
                    for (k, b) in masks.iter().enumerate() {
                        r[v.len() + k] = u64::from(b >> j & 1);
                    }
                    for (k, col) in rows.iter().enumerate() {
                        r[v.len() + masks.len() + k] = col.as_ref()[j].to_bits();
                    }
                    out.push(r);
                }
            }
            out
        }
    }

    /// The shift count of entry `i`: the same for the sixteen entries of each aligned group,
    /// so that a lane batch of any width up to sixteen (two AVX-512 registers) shares it.
    fn shift(i: usize) -> u32 {
        (i / 16 % 64) as u32
    }

    /// Every triple of specials (zeros, subnormals, MAX, inf, NaN with payloads, powers of
    /// two) and random patterns: every vector path gives the scalar twin's bits for every
    /// method, and the scalar twin gives the standard library's where one exists
    /// (`f64::min`/`max` except for a pair of zeros of opposite sign, where IEEE lets either
    /// be returned and the lanes return `self`; arithmetic, `copysign`, `round_ties_even`,
    /// the masks; `gather_rows`, the row of the bits modulo the table's length). The
    /// cross-path comparison is what guards the lanes' semantics.
    #[test]
    fn every_operation_gives_the_same_bits_on_every_path() {
        let sp = testing::specials();
        let (mut a, mut b, mut c) = (Vec::new(), Vec::new(), Vec::new());
        for &x in &sp {
            for &y in &sp {
                a.push(x);
                b.push(y);
                c.push(sp[(a.len() * 7) % sp.len()]);
            }
        }
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..100_000 {
            for v in [&mut a, &mut b, &mut c] {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                v.push(f64::from_bits(state));
            }
        }
        let n = a.len() / 16 * 16;
        let scalar = run_on(Path::Scalar, Ops(&a[..n], &b[..n], &c[..n]));
        assert_eq!(scalar.len(), n);
        for path in testing::vector_paths_here("every operation") {
            let got = run_on(path, Ops(&a[..n], &b[..n], &c[..n]));
            assert_eq!(got.len(), n);
            for (i, (g, s)) in got.iter().zip(&scalar).enumerate() {
                // A NaN result's payload and sign are not part of the rule (module doc).
                let nan = |v: u64| f64::from_bits(v).is_nan();
                let agree = g
                    .iter()
                    .zip(s)
                    .enumerate()
                    .all(|(k, (u, v))| u == v || (k < ARITHMETIC && nan(*u) && nan(*v)));
                let (x, y, z) = (a[i], b[i], c[i]);
                assert!(
                    agree,
                    "{path:?}: entry {i}: {x:e} {y:e} {z:e}: {g:?} against {s:?}"
                );
            }
        }
        let table = gather_table();
        for ((i, &x), (&y, &z)) in a[..n].iter().enumerate().zip(b.iter().zip(&c)) {
            let r = &scalar[i];
            let same = |got: u64, want: f64| {
                got == want.to_bits() || (want.is_nan() && f64::from_bits(got).is_nan())
            };
            assert!(same(r[2], x * y) && same(r[3], x / y), "{x:e} {y:e}");
            assert!(same(r[7], x * y + z), "x y + z {x:e} {y:e} {z:e}");
            assert_eq!(r[8], x.copysign(y).to_bits(), "copysign {x:e} {y:e}");
            let zeros = x == 0.0 && y == 0.0;
            assert!(zeros || same(r[9], x.min(y)), "min {x:e} {y:e}");
            assert!(zeros || same(r[10], x.max(y)), "max {x:e} {y:e}");
            if zeros {
                assert_eq!((r[9], r[10]), (x.to_bits(), x.to_bits()));
            }
            assert!(same(r[11], x.round_ties_even()), "round {x:e}");
            assert_eq!(
                r[12],
                if x < y { x } else { y }.to_bits(),
                "select {x:e} {y:e}"
            );
            let k = shift(i);
            assert_eq!(
                (r[18], r[19]),
                (x.to_bits() >> k, x.to_bits() << k),
                "shifts"
            );
            let pick = if x.to_bits() >> k & 1 == 1 { x } else { y };
            assert_eq!(r[20], pick.to_bits(), "select by bit_set {x:e} {y:e}");
            let lt = x < y;
            let pick = if !lt && x.is_finite() { x } else { z };
            assert_eq!(r[21], pick.to_bits(), "select by !lt & finite {x:e} {z:e}");
            assert_eq!(r[22] == 1, x < y, "lt {x:e} {y:e}");
            assert_eq!(r[23] == 1, x <= y, "le {x:e} {y:e}");
            assert_eq!(
                r[25] == 1,
                (x.to_bits() >> k & 1 == 1) ^ x.is_nan() ^ !x.is_finite(),
                "bit_set, is_nan, is_finite {x:e}"
            );
            let row = table[x.to_bits() as usize % 64];
            assert_eq!(r[OPS - 3..], row.map(f64::to_bits), "gather_rows {x:e}");
        }
    }
}
