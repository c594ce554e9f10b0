//! A rigid arm's RK4 step over [`Lane`]s (issue 18, docs/SIMD.md): the closed loop of a group
//! of seeds at once integrates each lane's arm with it. With the arm's source
//! ([`PlantTrig`](crate::lanes::PlantTrig)) in one lane it is [`rk4`](super::rk4) of the arm bit
//! for bit (the same operations, entry by entry, in the same order; tested below).

use super::RigidArm;
use crate::lanes::Lane;
use crate::lanes::TrigSource;

#[cfg(doc)]
use crate::lanes::Libm;

/// A rigid arm whose `q''` is written once over [`Lane`], generic over where its sines and
/// cosines come from; its `f64` instance with [`PlantTrig`](crate::lanes::PlantTrig) must be
/// [`RigidArm::acceleration`] (with [`Libm`], libm's form of the same formulas).
pub trait LaneArm<const N: usize>: RigidArm<N> {
    /// `q'' = M^-1 (tau - C q' - G)` of every lane.
    fn acceleration_lanes<L: Lane, T: TrigSource>(
        &self,
        q: [L; N],
        dq: [L; N],
        tau: [L; N],
    ) -> [L; N];

    /// `M(q) q'' + C(q, q') q' + G(q)` of every lane: [`RigidArm::inverse_dynamics`] in one
    /// lane with [`PlantTrig`](crate::lanes::PlantTrig) (the computed-torque law's lane form).
    fn inverse_dynamics_lanes<L: Lane, T: TrigSource>(
        &self,
        q: [L; N],
        dq: [L; N],
        ddq: [L; N],
    ) -> [L; N];
}

/// `[q, q']` of every lane.
pub type LaneState<L, const N: usize> = [[L; N]; 2];

/// `s' = [q', q'']`.
#[inline(always)]
fn derivative<A: LaneArm<N>, L: Lane, T: TrigSource, const N: usize>(
    arm: &A,
    s: &LaneState<L, N>,
    tau: &[L; N],
) -> LaneState<L, N> {
    [s[1], arm.acceleration_lanes::<L, T>(s[0], s[1], *tau)]
}

/// `x + c k`, entry by entry.
#[inline(always)]
fn axpy<L: Lane, const N: usize>(
    x: &LaneState<L, N>,
    k: &LaneState<L, N>,
    c: f64,
) -> LaneState<L, N> {
    let c = L::splat(c);
    // Loops, not `array::from_fn` (`lanes::each`).
    let mut out = *x;
    for (o, k) in out.iter_mut().zip(k) {
        for (v, k) in o.iter_mut().zip(k) {
            *v = *v + *k * c;
        }
    }
    out
}

/// Classical fourth-order Runge-Kutta of every lane's arm over `dt` in `substeps` equal steps,
/// torque held: `rk4` of rust/plant/mod.rs, lane by lane. The caller guarantees `dt > 0` and
/// `substeps >= 1`.
#[inline(always)]
pub fn rk4_lanes<A: LaneArm<N>, L: Lane, T: TrigSource, const N: usize>(
    arm: &A,
    s: &LaneState<L, N>,
    tau: &[L; N],
    dt: f64,
    substeps: usize,
) -> LaneState<L, N> {
    let h = dt / substeps as f64;
    let mut x = *s;
    for _ in 0..substeps {
        let k1 = derivative::<A, L, T, N>(arm, &x, tau);
        let k2 = derivative::<A, L, T, N>(arm, &axpy(&x, &k1, 0.5 * h), tau);
        let k3 = derivative::<A, L, T, N>(arm, &axpy(&x, &k2, 0.5 * h), tau);
        let k4 = derivative::<A, L, T, N>(arm, &axpy(&x, &k3, h), tau);
        let w = L::splat(h / 6.0);
        let two = L::splat(2.0);
        for b in 0..2 {
            for i in 0..N {
                x[b][i] = x[b][i] + (k1[b][i] + (k2[b][i] + k3[b][i]) * two + k4[b][i]) * w;
            }
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::testing::{arm_inputs, bits_nan_as_nan, lane_of, vector_paths_here};
    use crate::lanes::{run_on, LaneTask, Path};
    use crate::lanes::{Libm, PlantTrig};
    use crate::plant::{Arm2, FullState, Plant};
    use nalgebra::{SMatrix, Vector2};
    use std::marker::PhantomData;

    /// One `rk4_lanes` step of every input, lane group by lane group: `[q1, q2, q1', q2']`.
    struct Step<'a, T> {
        inputs: &'a [[f64; 6]],
        substeps: usize,
        source: PhantomData<T>,
    }

    impl<T: TrigSource> LaneTask for Step<'_, T> {
        type Output = Vec<[f64; 4]>;
        fn run<L: Lane>(self) -> Vec<[f64; 4]> {
            let arm = Arm2::default();
            let mut out = Vec::with_capacity(self.inputs.len());
            for group in self.inputs.chunks_exact(L::LANES) {
                let lane = |j| lane_of::<L, 6>(group, j);
                let s = [[lane(0), lane(1)], [lane(2), lane(3)]];
                let tau = [lane(4), lane(5)];
                let x = rk4_lanes::<Arm2, L, T, 2>(&arm, &s, &tau, 0.01, self.substeps);
                let x = x.map(|b| b.map(|v| v.to_array()));
                for i in 0..L::LANES {
                    out.push([x[0][0], x[0][1], x[1][0], x[1][1]].map(|v| v.as_ref()[i]));
                }
            }
            out
        }
    }

    fn step<T: TrigSource>(path: Path, inputs: &[[f64; 6]], substeps: usize) -> Vec<[u64; 4]> {
        let task = Step::<T> {
            inputs,
            substeps,
            source: PhantomData,
        };
        bits_nan_as_nan(&run_on(path, task))
    }

    /// The library's `Plant::step` of the arm is the scalar instance with `PlantTrig`, and every
    /// path gives it bit for bit (NaN as NaN; special inputs mixed into the lane groups); with
    /// `Libm`, every vector path gives libm's scalar instance bit for bit, and those bits are
    /// not the kernel's (so the comparisons can tell the sources apart).
    #[test]
    fn lane_step_is_the_library_step() {
        let arm = Arm2::default();
        let inputs = arm_inputs(2048, 4);
        for substeps in [1, 3] {
            let library: Vec<[f64; 4]> = inputs
                .iter()
                .map(|s| {
                    let x: FullState<2, 2> = SMatrix::from_columns(&[
                        Vector2::new(s[0], s[1]),
                        Vector2::new(s[2], s[3]),
                    ]);
                    let y = arm.step(&x, &Vector2::new(s[4], s[5]), 0.01, substeps);
                    [y[(0, 0)], y[(1, 0)], y[(0, 1)], y[(1, 1)]]
                })
                .collect();
            let library = bits_nan_as_nan(&library);
            assert_eq!(step::<PlantTrig>(Path::Scalar, &inputs, substeps), library);
            let libm = step::<Libm>(Path::Scalar, &inputs, substeps);
            assert_ne!(libm, library, "the kernel's bits are not libm's");
            for path in vector_paths_here("rk4_lanes") {
                assert_eq!(step::<Libm>(path, &inputs, substeps), libm, "{path:?}");
                assert_eq!(
                    step::<PlantTrig>(path, &inputs, substeps),
                    library,
                    "{path:?}"
                );
            }
        }
    }
}
