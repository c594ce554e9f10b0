//! Running generic lane code on a chosen path: the entry the lane loop of issue 18 will use.
//! A task is a generic function of its lane type ([`LaneTask::run`]); [`run_on`]
//! instantiates it for `f64`, for the SSE2 lane type (in the x86-64 baseline: no check) or,
//! inside a `#[target_feature(enable = "avx2")]` (or `"avx512f"`) function reached only after
//! the run-time check, for the AVX2 (AVX-512) one: the aliases below, one register or two
//! side by side. A caller never names the AVX types, so no safe code can create one on a CPU
//! without the extension. Adding a path is its `Lane` type's file, its `Path` variant, its
//! alias and arm here and its arm in `Path::lanes`.

use super::{Lane, Path};
use crate::error::{Error, Result};

/// Code generic over its lane type. `run` must be `#[inline(always)]` (and so must what it
/// calls, closures included: a closure is not): only code inlined into a vector entry is
/// compiled with its extension; a call left out of line would take each vector operation
/// through a function call.
pub trait LaneTask {
    type Output;
    fn run<L: Lane>(self) -> Self::Output;
}

/// The lane type of each vector path: one register, or two side by side (`Twin`, two
/// independent chains of instructions; BENCHMARKS.md, session 19, for the choice on each path).
/// [`Path::lanes`] is its lane count.
#[cfg(target_arch = "x86_64")]
pub(super) type Sse2Lanes = super::Twin<super::F64x2, 4>;
#[cfg(target_arch = "x86_64")]
pub(super) type Avx2Lanes = super::Twin<super::F64x4, 8>;
/// One register: not yet measured in twins (no machine with AVX-512 since session 15).
#[cfg(target_arch = "x86_64")]
pub(super) type Avx512Lanes = super::F64x8;

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2<T: LaneTask>(task: T) -> T::Output {
    task.run::<Avx2Lanes>()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn run_avx512<T: LaneTask>(task: T) -> T::Output {
    task.run::<Avx512Lanes>()
}

/// `task` on `path`; a path the CPU cannot run (`Path::available`) takes the scalar twin, so
/// the result is the same bits either way.
pub fn run_on<T: LaneTask>(path: Path, task: T) -> T::Output {
    match path {
        #[cfg(target_arch = "x86_64")]
        Path::Sse2 => task.run::<Sse2Lanes>(),
        #[cfg(target_arch = "x86_64")]
        Path::Avx2 if path.available() => {
            // SAFETY: the CPU has AVX2 (checked just above).
            unsafe { run_avx2(task) }
        }
        #[cfg(target_arch = "x86_64")]
        Path::Avx512 if path.available() => {
            // SAFETY: the CPU has AVX-512F (checked just above).
            unsafe { run_avx512(task) }
        }
        _ => task.run::<f64>(),
    }
}

/// `task` on `path`, or a `ParameterError` naming `path` if the CPU cannot run it.
pub fn try_run_on<T: LaneTask>(path: Path, task: T) -> Result<T::Output> {
    if !path.available() {
        return Err(Error::parameter(
            "path",
            format!("this CPU cannot run the {} path", path.name()),
        ));
    }
    Ok(run_on(path, task))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::trig::sin_cos;

    struct Sines(Vec<f64>);

    impl LaneTask for Sines {
        type Output = Vec<f64>;
        #[inline(always)]
        fn run<L: Lane>(self) -> Vec<f64> {
            let mut out = Vec::with_capacity(self.0.len());
            for chunk in self.0.chunks(L::LANES) {
                let mut a = L::splat(0.5).to_array();
                a.as_mut()[..chunk.len()].copy_from_slice(chunk);
                let (s, c) = sin_cos(L::from_array(a));
                let (s, c) = (s.to_array(), c.to_array());
                for i in 0..chunk.len() {
                    out.push(s.as_ref()[i] + c.as_ref()[i]);
                }
            }
            out
        }
    }

    /// Both paths give the same bits; an unavailable path falls back to the scalar twin.
    #[test]
    fn every_path_gives_the_scalar_bits() {
        let x: Vec<f64> = (0..1001).map(|i| (i as f64 - 500.0) * 0.37).collect();
        let scalar = run_on(Path::Scalar, Sines(x.clone()));
        for path in Path::VECTOR.into_iter().chain([Path::best()]) {
            let other = run_on(path, Sines(x.clone()));
            assert!(scalar
                .iter()
                .zip(&other)
                .all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!(other.len(), x.len());
        }
        // Independent check of the values themselves (the kernel is within an ulp of libm).
        for (xi, v) in x.iter().zip(&scalar) {
            assert!(
                (v - (xi.sin() + xi.cos())).abs() <= 4.0 * f64::EPSILON,
                "{xi}"
            );
        }
    }
}
