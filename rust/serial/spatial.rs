//! Spatial (6-D) algebra in Featherstone's convention ("Rigid Body Dynamics Algorithms", 2008,
//! ch. 2): a motion vector is `[w; v]` (angular, then linear velocity of the body-fixed point at
//! the frame's origin), a force vector `[n; f]` (moment about the origin, then force).
//!
//! Everything is generic over the scalar `T: Real` so that the same recursive algorithms run on
//! `f64` (the plant) and on forward-mode dual numbers (`num_dual::DualSVec64<N>`, the exact
//! derivatives). The small fixed-size types here are plain arrays on the stack: nothing allocates.

use nalgebra::{Matrix3, Vector3};
use num_dual::DualNum;

/// A real scalar the algorithms can run on: `f64` or a forward-mode dual number over `f64`.
pub trait Real: DualNum<f64> + Copy {
    /// `(sin, cos)` of a joint angle: [`PlantTrig`](crate::lanes::PlantTrig) for `f64` (one
    /// source for the plant, its models and `M`, `C`, `G`, the lane loop's included: issue 18),
    /// the dual numbers' own (libm's, with their derivatives) for a dual number.
    fn joint_sin_cos(self) -> (Self, Self);
}

impl Real for f64 {
    #[inline(always)]
    fn joint_sin_cos(self) -> (f64, f64) {
        <crate::lanes::PlantTrig as crate::lanes::TrigSource>::sin_cos(self)
    }
}

impl<const N: usize> Real for num_dual::DualSVec64<N> {
    #[inline]
    fn joint_sin_cos(self) -> (Self, Self) {
        self.sin_cos()
    }
}

/// A 3-vector of `T`.
#[derive(Clone, Copy, Debug)]
pub struct V3<T>(pub [T; 3]);

/// A 3x3 matrix of `T`, row-major (`self.0[row][col]`).
#[derive(Clone, Copy, Debug)]
pub struct M3<T>(pub [[T; 3]; 3]);

impl<T: Real> V3<T> {
    #[inline]
    pub fn zero() -> Self {
        let z = T::from(0.0);
        V3([z, z, z])
    }
    #[inline]
    pub fn lift(v: &Vector3<f64>) -> Self {
        V3([T::from(v[0]), T::from(v[1]), T::from(v[2])])
    }
    #[inline]
    pub fn plus(self, o: Self) -> Self {
        V3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
    #[inline]
    pub fn minus(self, o: Self) -> Self {
        V3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
    #[inline]
    pub fn scale(self, s: T) -> Self {
        V3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    #[inline]
    pub fn dot(self, o: Self) -> T {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    /// `self x o`.
    #[inline]
    pub fn cross(self, o: Self) -> Self {
        let (a, b) = (self.0, o.0);
        V3([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }
    /// Dot product with a constant vector.
    #[inline]
    pub fn dot_f(self, o: &Vector3<f64>) -> T {
        self.0[0] * o[0] + self.0[1] * o[1] + self.0[2] * o[2]
    }
}

impl<T: Real> M3<T> {
    #[inline]
    pub fn lift(m: &Matrix3<f64>) -> Self {
        let mut out = [[T::from(0.0); 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = T::from(m[(i, j)]);
            }
        }
        M3(out)
    }
    /// `self v`.
    #[inline]
    pub fn mul_v(&self, v: V3<T>) -> V3<T> {
        let m = &self.0;
        V3([
            m[0][0] * v.0[0] + m[0][1] * v.0[1] + m[0][2] * v.0[2],
            m[1][0] * v.0[0] + m[1][1] * v.0[1] + m[1][2] * v.0[2],
            m[2][0] * v.0[0] + m[2][1] * v.0[1] + m[2][2] * v.0[2],
        ])
    }
    /// `self^T v`.
    #[inline]
    pub fn tr_mul_v(&self, v: V3<T>) -> V3<T> {
        let m = &self.0;
        V3([
            m[0][0] * v.0[0] + m[1][0] * v.0[1] + m[2][0] * v.0[2],
            m[0][1] * v.0[0] + m[1][1] * v.0[1] + m[2][1] * v.0[2],
            m[0][2] * v.0[0] + m[1][2] * v.0[1] + m[2][2] * v.0[2],
        ])
    }
    /// `self c` for a constant matrix `c`.
    #[inline]
    pub fn mul_f(&self, c: &Matrix3<f64>) -> Self {
        let mut out = [[T::from(0.0); 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = self.0[i][0] * c[(0, j)] + self.0[i][1] * c[(1, j)] + self.0[i][2] * c[(2, j)];
            }
        }
        M3(out)
    }
    /// `self^T a self` (the congruence that rotates an inertia from child to parent
    /// coordinates when `self` maps parent to child coordinates).
    #[inline]
    pub fn congruence_t(&self, a: &M3<T>) -> M3<T> {
        // t = a self
        let mut t = [[T::from(0.0); 3]; 3];
        for (i, row) in t.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = a.0[i][0] * self.0[0][j] + a.0[i][1] * self.0[1][j] + a.0[i][2] * self.0[2][j];
            }
        }
        let mut out = [[T::from(0.0); 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = self.0[0][i] * t[0][j] + self.0[1][i] * t[1][j] + self.0[2][i] * t[2][j];
            }
        }
        M3(out)
    }
}

/// A spatial motion vector `[w; v]`.
#[derive(Clone, Copy, Debug)]
pub struct Motion<T> {
    pub w: V3<T>,
    pub v: V3<T>,
}

/// A spatial force vector `[n; f]`.
#[derive(Clone, Copy, Debug)]
pub struct Force<T> {
    pub n: V3<T>,
    pub f: V3<T>,
}

impl<T: Real> Motion<T> {
    #[inline]
    pub fn zero() -> Self {
        Self {
            w: V3::zero(),
            v: V3::zero(),
        }
    }
    #[inline]
    pub fn plus(self, o: Self) -> Self {
        Self {
            w: self.w.plus(o.w),
            v: self.v.plus(o.v),
        }
    }
    #[inline]
    pub fn scale(self, s: T) -> Self {
        Self {
            w: self.w.scale(s),
            v: self.v.scale(s),
        }
    }
    /// The motion cross product `self x m` (Featherstone's `crm`).
    #[inline]
    pub fn cross_m(self, m: Self) -> Self {
        Self {
            w: self.w.cross(m.w),
            v: self.w.cross(m.v).plus(self.v.cross(m.w)),
        }
    }
    /// The force cross product `self x* f` (Featherstone's `crf`).
    #[inline]
    pub fn cross_f(self, f: Force<T>) -> Force<T> {
        Force {
            n: self.w.cross(f.n).plus(self.v.cross(f.f)),
            f: self.w.cross(f.f),
        }
    }
    /// The pairing `self . f` (power).
    #[inline]
    pub fn dot(self, f: Force<T>) -> T {
        self.w.dot(f.n) + self.v.dot(f.f)
    }
}

impl<T: Real> Force<T> {
    #[inline]
    pub fn zero() -> Self {
        Self {
            n: V3::zero(),
            f: V3::zero(),
        }
    }
    #[inline]
    pub fn plus(self, o: Self) -> Self {
        Self {
            n: self.n.plus(o.n),
            f: self.f.plus(o.f),
        }
    }
    #[inline]
    pub fn minus(self, o: Self) -> Self {
        Self {
            n: self.n.minus(o.n),
            f: self.f.minus(o.f),
        }
    }
}

/// A Pluecker transform from frame A (parent) to frame B (child) coordinates: `e` rotates
/// A-coordinates into B-coordinates, `r` is B's origin in A-coordinates.
#[derive(Clone, Copy, Debug)]
pub struct Xform<T> {
    pub e: M3<T>,
    pub r: V3<T>,
}

impl<T: Real> Xform<T> {
    /// `X m`: a motion from A- to B-coordinates.
    #[inline]
    pub fn motion(&self, m: Motion<T>) -> Motion<T> {
        Motion {
            w: self.e.mul_v(m.w),
            v: self.e.mul_v(m.v.minus(self.r.cross(m.w))),
        }
    }
    /// `X^T f` (= `X^* ^-1 f`): a force from B- back to A-coordinates.
    #[inline]
    pub fn force_back(&self, f: Force<T>) -> Force<T> {
        let fa = self.e.tr_mul_v(f.f);
        Force {
            n: self.e.tr_mul_v(f.n).plus(self.r.cross(fa)),
            f: fa,
        }
    }
    /// `X^-1 m`: a motion from B- back to A-coordinates.
    #[inline]
    pub fn motion_back(&self, m: Motion<T>) -> Motion<T> {
        let wa = self.e.tr_mul_v(m.w);
        Motion {
            w: wa,
            v: self.e.tr_mul_v(m.v).plus(self.r.cross(wa)),
        }
    }
}

/// A rigid-body spatial inertia about a frame's origin: mass `m`, first moment `h = m c`
/// (`c` the centre of mass) and the rotational inertia `ibar` about the origin.
#[derive(Clone, Copy, Debug)]
pub struct Inertia<T> {
    pub m: T,
    pub h: V3<T>,
    pub ibar: M3<T>,
}

/// `[a]x [b]x` as a 3x3 matrix (`= b a^T - (a . b) I`).
#[inline]
fn skew_skew<T: Real>(a: V3<T>, b: V3<T>) -> M3<T> {
    let d = a.dot(b);
    let mut out = [[T::from(0.0); 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = b.0[i] * a.0[j];
        }
        row[i] -= d;
    }
    M3(out)
}

impl<T: Real> Inertia<T> {
    /// `I m`.
    #[inline]
    pub fn mul(&self, m: Motion<T>) -> Force<T> {
        Force {
            n: self.ibar.mul_v(m.w).plus(self.h.cross(m.v)),
            f: m.v.scale(self.m).minus(self.h.cross(m.w)),
        }
    }
    #[inline]
    pub fn plus(&self, o: &Self) -> Self {
        let mut ibar = self.ibar;
        for (row, orow) in ibar.0.iter_mut().zip(o.ibar.0.iter()) {
            for (x, y) in row.iter_mut().zip(orow.iter()) {
                *x += *y;
            }
        }
        Self {
            m: self.m + o.m,
            h: self.h.plus(o.h),
            ibar,
        }
    }
    /// `X^T I X`: this inertia (in B-coordinates) expressed in A-coordinates.
    #[inline]
    pub fn to_parent(&self, x: &Xform<T>) -> Self {
        let hr = x.e.tr_mul_v(self.h);
        let mut ibar = x.e.congruence_t(&self.ibar);
        // ibar' = E^T ibar E - ([hr]x [r]x + [r]x [hr]x) - m [r]x^2
        let a = skew_skew(hr, x.r);
        let b = skew_skew(x.r, hr);
        let c = skew_skew(x.r, x.r);
        for i in 0..3 {
            for j in 0..3 {
                ibar.0[i][j] -= a.0[i][j] + b.0[i][j] + c.0[i][j] * self.m;
            }
        }
        Self {
            m: self.m,
            h: hr.plus(x.r.scale(self.m)),
            ibar,
        }
    }
}

/// `Rot(axis, angle)^T` for a unit axis (Rodrigues): `c I - s [a]x + (1 - c) a a^T`.
#[inline]
pub fn rot_t<T: Real>(a: &Vector3<f64>, angle: T) -> M3<T> {
    let (s, c) = angle.joint_sin_cos();
    let one_c = T::from(1.0) - c;
    let mut out = [[T::from(0.0); 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = one_c * (a[i] * a[j]);
        }
        row[i] += c;
    }
    // - s [a]x
    out[0][1] += s * a[2];
    out[0][2] -= s * a[1];
    out[1][0] -= s * a[2];
    out[1][2] += s * a[0];
    out[2][0] += s * a[1];
    out[2][1] -= s * a[0];
    M3(out)
}
