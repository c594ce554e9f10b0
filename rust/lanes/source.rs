//! Where lane code takes its transcendental functions from (issue 18, docs/SIMD.md). Code
//! written once over [`Lane`] is generic over a source: with [`Libm`] its `f64` instance is the
//! library's scalar code as it was (the same libm calls, the same bits), with [`Kernel`] every
//! path computes the bits of the kernel's scalar twin (`trig::sin_cos`, `pow::pow_positive`).
//! The arm and the surface take separate sources ([`PlantTrig`], the kernel: the plant since
//! session 13, the controller's models and `M`, `C`, `G` since session 14; [`SurfacePow`], the
//! kernel since session 15, docs/SIMD.md).

use super::pow::pow_positive;
use super::trig::sin_cos;
use super::Lane;

/// Where the 2-DOF arm takes every sine and cosine: its `RigidArm::acceleration` (so `simulate`
/// and the lane loop alike: the scalar path and the lanes keep the same bits, issue 18), its
/// Jacobians (the controller's models) and `M`, `C`, `G`, energy. One source of truth; the
/// models' two angles in one SSE2 pair took about 220 instructions from a re-linearized step
/// (three glibc `sincos` calls before, issue 11, BENCHMARKS.md).
pub type PlantTrig = Kernel;
/// Where the sliding surface (eq. 11) takes its `|e|^alpha`, on the scalar path and in lanes:
/// the kernel's table-driven `pow` (since session 15; at most 0.51 ulp against mpmath), two
/// joints at a time in an SSE2 pair on the scalar path, as fast as glibc's two calls in the
/// controller's step (BENCHMARKS.md). glibc's `powf` before: lane by lane, it was a quarter of
/// the lane loop's instructions.
pub type SurfacePow = Kernel;

/// Sines and cosines, for the plants.
pub trait TrigSource {
    /// `(sin x, cos x)` of every lane.
    fn sin_cos<L: Lane>(x: L) -> (L, L);
    /// `cos(a + b)`, given `(sin a, cos a)` and `(sin b, cos b)`.
    fn cos_sum<L: Lane>(a: L, b: L, sc_a: (L, L), sc_b: (L, L)) -> L;
    /// `sin(a + b)`, given `(sin a, cos a)` and `(sin b, cos b)`.
    fn sin_sum<L: Lane>(a: L, b: L, sc_a: (L, L), sc_b: (L, L)) -> L;
    /// `sin_cos` of `a` and of `b`, the same bits as two calls (a source may evaluate them
    /// together).
    #[inline(always)]
    fn sin_cos2<L: Lane>(a: L, b: L) -> ((L, L), (L, L)) {
        (Self::sin_cos(a), Self::sin_cos(b))
    }
}

/// `x^y` for `x >= 0`, for the sliding surface's `|e|^alpha`.
pub trait PowSource {
    /// `x^y` of every lane (`x >= 0` or NaN).
    fn pow<L: Lane>(x: L, y: f64) -> L;
    /// `pow` of each entry, the same bits as `N` calls (a source may evaluate them together).
    #[inline(always)]
    fn pow_each<L: Lane, const N: usize>(x: [L; N], y: f64) -> [L; N] {
        let mut out = x;
        for v in &mut out {
            *v = Self::pow(*v, y);
        }
        out
    }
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
    #[inline(always)]
    fn sin_sum<L: Lane>(a: L, b: L, _sc_a: (L, L), _sc_b: (L, L)) -> L {
        Self::sin_cos(a + b).0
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
///
/// In one lane (the scalar path) on x86-64, `sin_cos2` and `pow_each` run the kernel on two
/// values at once in an SSE2 register ([`F64x2`](super::F64x2), part of the x86-64 baseline):
/// each lane of it computes the scalar twin's bits, and the pair costs about what one call
/// does, which is what brings the kernel's scalar path to glibc's speed (docs/SIMD.md).
pub struct Kernel;

/// The lane `0` of a one-lane `L` (an `f64`).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn only<L: Lane>(v: L) -> f64 {
    v.to_array().as_ref()[0]
}

impl TrigSource for Kernel {
    #[inline(always)]
    fn sin_cos<L: Lane>(x: L) -> (L, L) {
        sin_cos(x)
    }
    #[inline(always)]
    fn cos_sum<L: Lane>(_a: L, _b: L, (sa, ca): (L, L), (sb, cb): (L, L)) -> L {
        ca * cb - sa * sb
    }
    #[inline(always)]
    fn sin_sum<L: Lane>(_a: L, _b: L, (sa, ca): (L, L), (sb, cb): (L, L)) -> L {
        sa * cb + ca * sb
    }
    #[inline(always)]
    fn sin_cos2<L: Lane>(a: L, b: L) -> ((L, L), (L, L)) {
        #[cfg(target_arch = "x86_64")]
        if L::LANES == 1 {
            let (s, c) = sin_cos(super::F64x2::from_array([only(a), only(b)]));
            let ([sa, sb], [ca, cb]) = (s.to_array(), c.to_array());
            return ((L::splat(sa), L::splat(ca)), (L::splat(sb), L::splat(cb)));
        }
        (sin_cos(a), sin_cos(b))
    }
}

impl PowSource for Kernel {
    #[inline(always)]
    fn pow<L: Lane>(x: L, y: f64) -> L {
        pow_positive(x, y)
    }
    #[inline(always)]
    fn pow_each<L: Lane, const N: usize>(x: [L; N], y: f64) -> [L; N] {
        let mut out = x;
        let mut i = 0;
        #[cfg(target_arch = "x86_64")]
        if L::LANES == 1 {
            while i + 2 <= N {
                let p = pow_positive(super::F64x2::from_array([only(x[i]), only(x[i + 1])]), y);
                let [a, b] = p.to_array();
                (out[i], out[i + 1]) = (L::splat(a), L::splat(b));
                i += 2;
            }
        }
        while i < N {
            out[i] = pow_positive(x[i], y);
            i += 1;
        }
        out
    }
}
