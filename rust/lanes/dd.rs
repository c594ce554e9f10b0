//! Error-free transformations and polynomial schemes over [`Lane`], shared by the kernels
//! (`trig.rs`, `pow.rs`). No FMA (the bit-identity rule of module `lanes`): Dekker's product
//! splits its factors with Veltkamp's constant. No closures either: every helper is an
//! `#[inline(always)]` function, so that all of it is compiled into the vector entries (a closure
//! outside that entry is not, and one left out of line halved the speed of a lane probe).

use super::Lane;

/// Veltkamp's splitter `2^27 + 1`.
const SPLIT: f64 = 134217729.0;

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

/// Veltkamp's split: `v = hi + lo` with `hi` of 26 significant bits.
#[inline(always)]
pub(crate) fn split<L: Lane>(v: L) -> (L, L) {
    let t = L::splat(SPLIT) * v;
    let hi = t - (t - v);
    (hi, v - hi)
}

/// `c[0] + c[1] z + ... + c[M-1] z^(M-1)` by Horner's scheme on `z2 = z^2` over the pairs
/// `c[2i] + c[2i+1] z` (the second-order Horner, or Estrin's first level): half the latency of
/// Horner's chain, for polynomials whose roundings are far below the result's ulp (the
/// kernels' tails).
#[inline(always)]
pub(crate) fn horner2<L: Lane, const M: usize>(z: L, z2: L, c: &[f64; M]) -> L {
    let mut i = (M - 1) / 2 * 2;
    let mut p = pair(z, c, i);
    while i >= 2 {
        i -= 2;
        p = pair(z, c, i) + z2 * p;
    }
    p
}

/// `c[i] + c[i+1] z` (`c[i]` alone for the last of an odd count).
#[inline(always)]
fn pair<L: Lane, const M: usize>(z: L, c: &[f64; M], i: usize) -> L {
    if i + 1 < M {
        L::splat(c[i]) + L::splat(c[i + 1]) * z
    } else {
        L::splat(c[i])
    }
}
