//! The integral terminal sliding function (eqs. 10-11), written once over [`Lane`] (issue 18):
//! the `f64` methods are the instances with one lane and [`SurfacePow`] (the lane kernel's `pow` since session 15), the
//! source the lanes of a Monte Carlo batch take too, so that they give the same bits.

use nalgebra::SVector;

use crate::lanes::{Lane, PowSource, SurfacePow};

/// The sign-preserving power `sig(x)^a = |x|^a sign(x)` (the [reading] of `e^alpha` for negative `e`).
#[inline]
pub fn sig_pow(x: f64, alpha: f64) -> f64 {
    sig_pow_lanes::<f64, SurfacePow>(x, alpha)
}

/// `sig(x)^a` of every lane, `|x|^a` from `P`.
#[inline(always)]
pub fn sig_pow_lanes<L: Lane, P: PowSource>(x: L, alpha: f64) -> L {
    P::pow(x.abs(), alpha).copysign(x)
}

/// Parameters of eqs. 10-11.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceParams {
    pub lambda1: f64,
    pub lambda2: f64,
    pub alpha: f64,
    /// Factor on each increment of `F`: 1 as printed (eq. 11), `Ts` for a true integral (pitfall P2).
    pub integral_scale: f64,
}

impl SurfaceParams {
    /// `h(t) = lambda1 e(t) + lambda2 F(t-1)` (eq. 10).
    #[inline]
    pub fn surface<const N: usize>(
        &self,
        e: &SVector<f64, N>,
        f_prev: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let (e, f_prev): ([f64; N], [f64; N]) = ((*e).into(), (*f_prev).into());
        SVector::from(self.surface_lanes::<f64, N>(&e, &f_prev))
    }

    /// `F(t) = F(t-1) + integral_scale sig(e(t))^alpha` (eq. 11).
    #[inline]
    pub fn integrate<const N: usize>(
        &self,
        e: &SVector<f64, N>,
        f_prev: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        let (e, f_prev): ([f64; N], [f64; N]) = ((*e).into(), (*f_prev).into());
        SVector::from(self.integrate_lanes::<f64, SurfacePow, N>(&e, &f_prev))
    }

    /// [`surface`](Self::surface) of every lane.
    #[inline(always)]
    pub fn surface_lanes<L: Lane, const N: usize>(&self, e: &[L; N], f_prev: &[L; N]) -> [L; N] {
        let (l1, l2) = (L::splat(self.lambda1), L::splat(self.lambda2));
        let mut h = *e;
        for i in 0..N {
            h[i] = e[i] * l1 + f_prev[i] * l2;
        }
        h
    }

    /// [`integrate`](Self::integrate) of every lane, `|e|^alpha` from `P`.
    #[inline(always)]
    pub fn integrate_lanes<L: Lane, P: PowSource, const N: usize>(
        &self,
        e: &[L; N],
        f_prev: &[L; N],
    ) -> [L; N] {
        // sig(e)^alpha as in `sig_pow_lanes`, the powers of all joints asked for together.
        let scale = L::splat(self.integral_scale);
        let mut a = *e;
        for v in &mut a {
            *v = v.abs();
        }
        let p = P::pow_each(a, self.alpha);
        let mut f = *f_prev;
        for i in 0..N {
            f[i] = f_prev[i] + scale * p[i].copysign(e[i]);
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn odd_power_keeps_sign() {
        assert_eq!(sig_pow(-8.0, 1.0 / 3.0), -2.0);
        assert_eq!(sig_pow(0.0, 15.0 / 21.0), 0.0);
        assert!((sig_pow(0.25, 0.5) - 0.5).abs() < 1e-15);
    }

    #[test]
    fn hand_computed_surface_step() {
        let p = SurfaceParams {
            lambda1: 0.975,
            lambda2: 1.247,
            alpha: 15.0 / 21.0,
            integral_scale: 1.0,
        };
        let e = Vector2::new(0.01, -0.02);
        let f_prev = Vector2::new(0.1, 0.2);
        let h = p.surface(&e, &f_prev);
        assert!((h[0] - (0.975 * 0.01 + 1.247 * 0.1)).abs() < 1e-16);
        assert!((h[1] - (0.975 * -0.02 + 1.247 * 0.2)).abs() < 1e-16);
        let f = p.integrate(&e, &f_prev);
        // 0.01^(5/7) = 0.0372759372..., 0.02^(5/7) = 0.0611447...
        assert!((f[0] - (0.1 + 0.01f64.powf(5.0 / 7.0))).abs() < 1e-16);
        assert!((f[0] - 0.137_275_937_2).abs() < 1e-9);
        assert!((f[1] - (0.2 - 0.02f64.powf(5.0 / 7.0))).abs() < 1e-16);
    }

    /// The lane forms on every path: with `Libm`, the nalgebra form of eqs. 10-11 as it was
    /// written before (its own expressions, below) bit for bit; with `Kernel`, the scalar
    /// twin's bits on every vector path (the twin takes the joints in an SSE2 pair) and within
    /// 1e-15 of libm's; the controller's methods are the scalar instance with `SurfacePow`.
    #[test]
    fn lane_surface_matches_the_scalar_surface() {
        use crate::lanes::testing::{bits_nan_as_nan, lane_of, vector_paths_here};
        use crate::lanes::{run_on, Kernel, LaneTask, Libm, Path};
        use rand::{Rng, SeedableRng};
        use std::marker::PhantomData;

        let p = SurfaceParams {
            lambda1: 0.975,
            lambda2: 1.247,
            alpha: 5.0 / 7.0,
            integral_scale: 0.01,
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut inputs: Vec<[f64; 4]> = (0..4096)
            .map(|_| {
                std::array::from_fn(|_| {
                    (rng.random::<f64>() - 0.5) * 10f64.powf(rng.random_range(-9.0..2.0))
                })
            })
            .collect();
        for (i, special) in [0.0, -0.0, f64::NAN, f64::INFINITY, -1e-310]
            .into_iter()
            .enumerate()
        {
            // In e (columns 0-1) and in F(t-1) (columns 2-3).
            inputs[7 * i + 3][i % 2] = special;
            inputs[7 * i + 100][2 + i % 2] = special;
        }
        // -0 in e onto +-0 in F(t-1): the sum's sign of zero is seen.
        inputs[500] = [-0.0, -0.0, 0.0, -0.0];
        inputs[501] = [0.0, -0.0, -0.0, -0.0];
        // eqs. 10-11 as the scalar code wrote them before the lane form.
        let reference: Vec<[f64; 4]> = inputs
            .iter()
            .map(|v| {
                let (e, f_prev) = (Vector2::new(v[0], v[1]), Vector2::new(v[2], v[3]));
                let h = e * p.lambda1 + f_prev * p.lambda2;
                let f = f_prev + e.map(|x| p.integral_scale * x.abs().powf(p.alpha).copysign(x));
                [h[0], h[1], f[0], f[1]]
            })
            .collect();
        struct Surface<'a, P> {
            p: SurfaceParams,
            inputs: &'a [[f64; 4]],
            source: PhantomData<P>,
        }
        impl<P: PowSource> LaneTask for Surface<'_, P> {
            type Output = Vec<[f64; 4]>;
            fn run<L: Lane>(self) -> Vec<[f64; 4]> {
                let mut out = Vec::new();
                for g in self.inputs.chunks_exact(L::LANES) {
                    let e = [lane_of::<L, 4>(g, 0), lane_of::<L, 4>(g, 1)];
                    let f_prev = [lane_of::<L, 4>(g, 2), lane_of::<L, 4>(g, 3)];
                    let h = self.p.surface_lanes(&e, &f_prev);
                    let f = self.p.integrate_lanes::<L, P, 2>(&e, &f_prev);
                    let [h0, h1, f0, f1] = [h[0], h[1], f[0], f[1]].map(|v| v.to_array());
                    for i in 0..L::LANES {
                        out.push([h0, h1, f0, f1].map(|a| a.as_ref()[i]));
                    }
                }
                out
            }
        }
        let run = |path, kernel: bool| {
            let inputs = &inputs;
            bits_nan_as_nan(&if kernel {
                run_on(
                    path,
                    Surface::<Kernel> {
                        p,
                        inputs,
                        source: PhantomData,
                    },
                )
            } else {
                run_on(
                    path,
                    Surface::<Libm> {
                        p,
                        inputs,
                        source: PhantomData,
                    },
                )
            })
        };
        let expected = bits_nan_as_nan(&reference);
        let wrappers: Vec<[f64; 4]> = inputs
            .iter()
            .map(|v| {
                let (e, f_prev) = (Vector2::new(v[0], v[1]), Vector2::new(v[2], v[3]));
                let (h, f) = (p.surface(&e, &f_prev), p.integrate(&e, &f_prev));
                [h[0], h[1], f[0], f[1]]
            })
            .collect();
        assert_eq!(run(Path::Scalar, false), expected);
        // The scalar twin evaluates the two joints' powers together (an SSE2 pair on x86-64);
        // the vector paths below, one joint at a time.
        let twin = run(Path::Scalar, true);
        assert_ne!(twin, expected, "the kernel's bits are not libm's");
        let source = bits_nan_as_nan(&run_on(
            Path::Scalar,
            Surface::<SurfacePow> {
                p,
                inputs: &inputs,
                source: PhantomData,
            },
        ));
        assert_eq!(
            bits_nan_as_nan(&wrappers),
            source,
            "the controller's methods take SurfacePow"
        );
        for ((k, l), v) in twin.iter().zip(&expected).zip(&inputs) {
            assert_eq!(k[..2], l[..2], "h takes no power");
            for j in 2..4 {
                let (k, l) = (f64::from_bits(k[j]), f64::from_bits(l[j]));
                // Both powers within an ulp, then the same sum with f(t-1): an ulp of each.
                let step = p.integral_scale * v[j - 2].abs().powf(p.alpha);
                let bound = 1e-15 * (l.abs() + step);
                assert!(
                    (k.is_nan() && l.is_nan()) || k == l || (k - l).abs() <= bound,
                    "kernel {k:e} against libm {l:e}"
                );
            }
        }
        for path in vector_paths_here("SurfaceParams lanes") {
            assert_eq!(run(path, false), expected, "{path:?}, libm");
            assert_eq!(run(path, true), twin, "{path:?}, kernel");
        }
    }
}
