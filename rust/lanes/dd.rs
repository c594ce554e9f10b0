//! Error-free transformations and polynomial schemes over [`Lane`], shared by the kernels
//! (`trig.rs`, `pow.rs`), with fused multiply-adds where written ([`Lane::mul_add`], the same
//! bits on every path). No closures: every helper is an
//! `#[inline(always)]` function, so that all of it is compiled into the vector entries (a closure
//! outside that entry is not, and one left out of line halved the speed of a lane probe).

use super::Lane;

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

/// `a b = p + e` exactly (the error of the product by one fused multiply-add) for
/// `|a b| < 2^1023` and `e` normal.
#[inline(always)]
pub(crate) fn two_prod<L: Lane>(a: L, b: L) -> (L, L) {
    let p = a * b;
    (p, a.mul_add(b, -p))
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
        p = z2.mul_add(p, pair(z, c, i));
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
