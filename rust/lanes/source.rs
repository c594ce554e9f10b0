//! Where lane code takes its transcendental functions from (issue 18, docs/SIMD.md). Code
//! written once over [`Lane`] is generic over a source: with [`Libm`] its `f64` instance is the
//! library's scalar code as it was (the same libm calls, the same bits), with [`Kernel`] every
//! path computes the bits of the kernel's scalar twin (`trig::sin_cos`, `pow::pow_positive`).
//! The plant and the controller take separate sources: the budget in docs/SIMD.md keeps the
//! controller's `pow` on libm while the plant may move to the kernel.

use super::pow::pow_positive;
use super::trig::sin_cos;
use super::Lane;

/// Sines and cosines, for the plants.
pub trait TrigSource {
    /// `(sin x, cos x)` of every lane.
    fn sin_cos<L: Lane>(x: L) -> (L, L);
    /// `cos(a + b)`, given `(sin a, cos a)` and `(sin b, cos b)`.
    fn cos_sum<L: Lane>(a: L, b: L, sc_a: (L, L), sc_b: (L, L)) -> L;
}

/// `x^y` for `x >= 0`, for the sliding surface's `|e|^alpha`.
pub trait PowSource {
    /// `x^y` of every lane (`x >= 0` or NaN).
    fn pow<L: Lane>(x: L, y: f64) -> L;
}

/// The platform's libm, lane by lane; `cos(a + b)` of the rounded sum (the scalar code's
/// formulas). Unused results are dropped by the optimizer (libm's functions are pure).
pub struct Libm;

impl TrigSource for Libm {
    #[inline(always)]
    fn sin_cos<L: Lane>(x: L) -> (L, L) {
        let mut s = x.to_array();
        let mut c = s;
        for (si, ci) in s.as_mut().iter_mut().zip(c.as_mut()) {
            (*si, *ci) = (si.sin(), ci.cos());
        }
        (L::from_array(s), L::from_array(c))
    }
    #[inline(always)]
    fn cos_sum<L: Lane>(a: L, b: L, _sc_a: (L, L), _sc_b: (L, L)) -> L {
        Self::sin_cos(a + b).1
    }
}

impl PowSource for Libm {
    #[inline(always)]
    fn pow<L: Lane>(x: L, y: f64) -> L {
        let mut v = x.to_array();
        for vi in v.as_mut() {
            *vi = vi.powf(y);
        }
        L::from_array(v)
    }
}

/// The lane kernels; `cos(a + b) = cos a cos b - sin a sin b` from the two `sin_cos` the
/// caller has, not a third (the RK4 probe: 150-154 -> 122-124 ns per step in the scalar twin,
/// 40-41 -> 33 ns per seed-step on AVX2; docs/SIMD.md).
pub struct Kernel;

impl TrigSource for Kernel {
    #[inline(always)]
    fn sin_cos<L: Lane>(x: L) -> (L, L) {
        sin_cos(x)
    }
    #[inline(always)]
    fn cos_sum<L: Lane>(_a: L, _b: L, (sa, ca): (L, L), (sb, cb): (L, L)) -> L {
        ca * cb - sa * sb
    }
}

impl PowSource for Kernel {
    #[inline(always)]
    fn pow<L: Lane>(x: L, y: f64) -> L {
        pow_positive(x, y)
    }
}
