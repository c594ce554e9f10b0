//! The two-link arm of the paper (eqs. 83-85), the classic example of J. Liu's sliding-mode
//! textbook. M11 carries the factor 2 (see the [reading] in EQUATIONS.md): without it M is not
//! positive definite.

use nalgebra::{Matrix2, Vector2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::{AccelJacobian, LaneArm, RigidArm, State};
use crate::error::{check_positive, Error, Result};
use crate::lanes::Lane;
use crate::lanes::{PlantTrig, TrigSource};

/// Parameters of eqs. 83-85. `g2` equals `q02` only by coincidence: they are separate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm2 {
    pub v: f64,
    pub q01: f64,
    pub q02: f64,
    /// Gravitational acceleration (m/s^2).
    pub g: f64,
    pub g1: f64,
    pub g2: f64,
}

impl Default for Arm2 {
    /// The paper's values (Section 5).
    fn default() -> Self {
        Self {
            v: 13.33,
            q01: 8.98,
            q02: 8.75,
            g: 9.8,
            g1: 15.0,
            g2: 8.75,
        }
    }
}

impl Arm2 {
    /// Parameter names, in the order of `new`.
    pub const PARAMETERS: [&'static str; 6] = ["v", "q01", "q02", "g", "g1", "g2"];

    /// Validated constructor: every parameter finite and > 0 (`g` >= 0), and `v q01 > q02^2`,
    /// which makes `det M = v q01 - q02^2 cos^2 q2` positive for every `q2`.
    pub fn new(v: f64, q01: f64, q02: f64, g: f64, g1: f64, g2: f64) -> Result<Self> {
        for (name, value) in Self::PARAMETERS.iter().zip([v, q01, q02, g, g1, g2]) {
            if *name == "g" {
                crate::error::check_non_negative(name, value)?;
            } else {
                check_positive(name, value)?;
            }
        }
        if v * q01 <= q02 * q02 {
            return Err(Error::parameter(
                "v",
                format!(
                    "v * q01 must exceed q02^2 for a positive definite mass matrix (got {} <= {})",
                    v * q01,
                    q02 * q02
                ),
            ));
        }
        Ok(Self {
            v,
            q01,
            q02,
            g,
            g1,
            g2,
        })
    }

    fn values(&self) -> [f64; 6] {
        [self.v, self.q01, self.q02, self.g, self.g1, self.g2]
    }

    /// Solves `M x = rhs` for the 2x2 mass matrix at `cos q2` (Cramer's rule: a solve, not a
    /// stored inverse).
    #[inline]
    fn solve_mass(&self, c2: f64, rhs: &Vector2<f64>) -> Vector2<f64> {
        let [a, b] = Self::solve_entries(self.mass_entries(c2), [rhs[0], rhs[1]]);
        Vector2::new(a, b)
    }

    // The arm's formulas, written once over `Lane` (issue 18): the `f64` methods of this file
    // are their scalar instances, the lane loop runs them in 4 or 8 lanes
    // (`lanes::Path::lanes`).

    /// `[M11, M12, M22]` (eq. 83) from `cos q2`.
    #[inline(always)]
    fn mass_entries<L: Lane>(&self, c2: L) -> [L; 3] {
        let sp = L::splat;
        [
            sp(self.v) + sp(self.q01) + sp(2.0) * sp(self.q02) * c2,
            sp(self.q01) + sp(self.q02) * c2,
            sp(self.q01),
        ]
    }

    /// `C(q, q')` row by row (eq. 84) from `sin q2`. The zero entry stays a multiplied zero
    /// in `C q'` (`0 * q2'` is NaN for an infinite `q2'`, as in the nalgebra product it
    /// replaces): dropping it would change the bits of a diverging run.
    #[inline(always)]
    fn coriolis_entries<L: Lane>(&self, s2: L, dq: [L; 2]) -> [[L; 2]; 2] {
        let bs = L::splat(self.q02) * s2;
        [
            [-bs * dq[1], -bs * (dq[0] + dq[1])],
            [bs * dq[0], L::splat(0.0)],
        ]
    }

    /// `G(q)` (eq. 85) from `cos q1` and `cos(q1 + q2)`.
    #[inline(always)]
    fn gravity_entries<L: Lane>(&self, c1: L, c12: L) -> [L; 2] {
        let (gg1, gg2) = (L::splat(self.g1 * self.g), L::splat(self.g2 * self.g));
        [gg1 * c1 + gg2 * c12, gg2 * c12]
    }

    /// `M^-1 rhs` by Cramer's rule from `[M11, M12, M22]`.
    #[inline(always)]
    fn solve_entries<L: Lane>([m11, m12, m22]: [L; 3], rhs: [L; 2]) -> [L; 2] {
        let det = m11 * m22 - m12 * m12;
        [
            (m22 * rhs[0] - m12 * rhs[1]) / det,
            (m11 * rhs[1] - m12 * rhs[0]) / det,
        ]
    }

    /// `M^-1 X` column by column, at `cos q2`.
    #[inline]
    fn solve_mass_matrix(&self, c2: f64, x: &Matrix2<f64>) -> Matrix2<f64> {
        let c0 = self.solve_mass(c2, &x.column(0).into_owned());
        let c1 = self.solve_mass(c2, &x.column(1).into_owned());
        Matrix2::from_columns(&[c0, c1])
    }

    /// `q''` (eq. 1) from the angles' sines and cosines: the body of `acceleration_lanes`,
    /// shared with the Jacobians, which have the angles already.
    #[inline(always)]
    fn acceleration_from<L: Lane>(
        &self,
        (sc1, (s2, c2), c12): ((L, L), (L, L), L),
        dq: [L; 2],
        tau: [L; 2],
    ) -> [L; 2] {
        let c = self.coriolis_entries(s2, dq);
        let g = self.gravity_entries(sc1.1, c12);
        let rhs = [
            tau[0] - (c[0][0] * dq[0] + c[0][1] * dq[1]) - g[0],
            tau[1] - (c[1][0] * dq[0] + c[1][1] * dq[1]) - g[1],
        ];
        Self::solve_entries(self.mass_entries(c2), rhs)
    }

    /// The Jacobians of `accel_jacobians` from the sines and cosines of `q1`, `q2` and
    /// `q1 + q2` at `s.q` (`Angles::at`).
    #[inline(always)]
    fn jacobians_from(&self, a: &Angles, s: &State<2>, tau: &Vector2<f64>) -> AccelJacobian<2> {
        let dq = &s.dq;
        let b = self.q02;
        let (s2, c2) = a.q2;
        let s1 = a.q1.0;
        let s12 = a.sum.0;
        let [qdd0, qdd1] =
            self.acceleration_from((a.q1, a.q2, a.sum.1), [dq[0], dq[1]], [tau[0], tau[1]]);
        let qdd = Vector2::new(qdd0, qdd1);

        // c(q, q') = C q' = [-b s2 (2 q1' q2' + q2'^2), b s2 q1'^2]
        let dm_dq2 = Matrix2::new(-2.0 * b * s2, -b * s2, -b * s2, 0.0);
        let dc_dq2 = Vector2::new(
            -b * c2 * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]),
            b * c2 * dq[0] * dq[0],
        );
        let dc_ddq = Matrix2::new(
            -2.0 * b * s2 * dq[1],
            -2.0 * b * s2 * (dq[0] + dq[1]),
            2.0 * b * s2 * dq[0],
            0.0,
        );
        let gg1 = self.g1 * self.g;
        let gg2 = self.g2 * self.g;
        let dg_dq = Matrix2::new(-gg1 * s1 - gg2 * s12, -gg2 * s12, -gg2 * s12, -gg2 * s12);

        let mut rhs_q = -dg_dq;
        let col2 = rhs_q.column(1) - dm_dq2 * qdd - dc_dq2;
        rhs_q.set_column(1, &col2);
        AccelJacobian {
            d_q: self.solve_mass_matrix(c2, &rhs_q),
            d_dq: self.solve_mass_matrix(c2, &(-dc_ddq)),
            d_tau: self.solve_mass_matrix(c2, &Matrix2::identity()),
        }
    }
}

/// `(sin, cos)` of `q1`, `q2` and `q1 + q2`: every transcendental the arm's formulas read at one
/// position, all from [`PlantTrig`] (one source for the plant, the controller's models and the
/// public `M`, `C`, `G`: issue 11). Both angles in one call (an SSE2 pair on the scalar path), the
/// sum's by the angle-sum formulas (no third evaluation).
struct Angles {
    q1: (f64, f64),
    q2: (f64, f64),
    sum: (f64, f64),
}

impl Angles {
    #[inline(always)]
    fn at(q: &Vector2<f64>) -> Self {
        let (q1, q2) = PlantTrig::sin_cos2(q[0], q[1]);
        Self {
            q1,
            q2,
            sum: (
                PlantTrig::sin_sum(q[0], q[1], q1, q2),
                PlantTrig::cos_sum(q[0], q[1], q1, q2),
            ),
        }
    }
}

impl LaneArm<2> for Arm2 {
    /// One set of sines and cosines for `M`, `C` and `G` (three kernel evaluations before: the
    /// computed-torque law's step, BENCHMARKS.md), summed as nalgebra sums `M q'' + C q' + G`
    /// (the default `RigidArm::inverse_dynamics`: the same bits, tested below).
    #[inline(always)]
    fn inverse_dynamics_lanes<L: Lane, T: TrigSource>(
        &self,
        q: [L; 2],
        dq: [L; 2],
        ddq: [L; 2],
    ) -> [L; 2] {
        let (sc1, (s2, c2)) = T::sin_cos2(q[0], q[1]);
        let c12 = T::cos_sum(q[0], q[1], sc1, (s2, c2));
        let [m11, m12, m22] = self.mass_entries(c2);
        let c = self.coriolis_entries(s2, dq);
        let g = self.gravity_entries(sc1.1, c12);
        [
            ((m11 * ddq[0] + m12 * ddq[1]) + (c[0][0] * dq[0] + c[0][1] * dq[1])) + g[0],
            ((m12 * ddq[0] + m22 * ddq[1]) + (c[1][0] * dq[0] + c[1][1] * dq[1])) + g[1],
        ]
    }

    /// With [`PlantTrig`] in one lane this is [`RigidArm::acceleration`] bit for bit (it is its
    /// body); with `Libm`, the arm's libm form (nalgebra's products, tested below).
    #[inline(always)]
    fn acceleration_lanes<L: Lane, T: TrigSource>(
        &self,
        q: [L; 2],
        dq: [L; 2],
        tau: [L; 2],
    ) -> [L; 2] {
        let (sc1, sc2) = T::sin_cos2(q[0], q[1]);
        let c12 = T::cos_sum(q[0], q[1], sc1, sc2);
        self.acceleration_from((sc1, sc2, c12), dq, tau)
    }
}

impl RigidArm<2> for Arm2 {
    const KIND: &'static str = "arm2";

    /// The constructor's checks, for an arm read back from JSON.
    fn validate(&self) -> Result<()> {
        Arm2::new(self.v, self.q01, self.q02, self.g, self.g1, self.g2).map(|_| ())
    }

    #[inline]
    fn mass_matrix(&self, q: &Vector2<f64>) -> Matrix2<f64> {
        let [m11, m12, m22] = self.mass_entries(PlantTrig::sin_cos(q[1]).1);
        Matrix2::new(m11, m12, m12, m22)
    }

    #[inline]
    fn coriolis(&self, q: &Vector2<f64>, dq: &Vector2<f64>) -> Matrix2<f64> {
        let [[c11, c12], [c21, c22]] =
            self.coriolis_entries(PlantTrig::sin_cos(q[1]).0, [dq[0], dq[1]]);
        Matrix2::new(c11, c12, c21, c22)
    }

    #[inline]
    fn gravity(&self, q: &Vector2<f64>) -> Vector2<f64> {
        let a = Angles::at(q);
        let [g1, g2] = self.gravity_entries(a.q1.1, a.sum.1);
        Vector2::new(g1, g2)
    }

    /// [`LaneArm::inverse_dynamics_lanes`] in one lane.
    #[inline]
    fn inverse_dynamics(
        &self,
        q: &Vector2<f64>,
        dq: &Vector2<f64>,
        ddq: &Vector2<f64>,
    ) -> Vector2<f64> {
        let [a, b] = self.inverse_dynamics_lanes::<f64, PlantTrig>(
            [q[0], q[1]],
            [dq[0], dq[1]],
            [ddq[0], ddq[1]],
        );
        Vector2::new(a, b)
    }

    fn potential(&self, q: &Vector2<f64>) -> f64 {
        let a = Angles::at(q);
        self.g1 * self.g * a.q1.0 + self.g2 * self.g * a.sum.0
    }

    #[inline]
    fn acceleration(&self, s: &State<2>, tau: &Vector2<f64>) -> Vector2<f64> {
        let [a, b] = self.acceleration_lanes::<f64, PlantTrig>(
            [s.q[0], s.q[1]],
            [s.dq[0], s.dq[1]],
            [tau[0], tau[1]],
        );
        Vector2::new(a, b)
    }

    /// Analytic Jacobians: `d q''/d q_k = M^-1 (-dM/dq_k q'' - d(C q')/dq_k - dG/dq_k)`,
    /// `d q''/d q' = -M^-1 d(C q')/dq'`, `d q''/d tau = M^-1`. `M`, `C` depend on `q2` only.
    fn accel_jacobians(&self, s: &State<2>, tau: &Vector2<f64>) -> AccelJacobian<2> {
        self.jacobians_from(&Angles::at(&s.q), s, tau)
    }

    /// One set of sines and cosines for `G(q)` and the Jacobians (one `Angles::at`, the
    /// kernel's pair, instead of two, on every re-linearized step of `model = "reference"`, and
    /// of `"measured"` with `measured_torque = "gravity"`). Always inlined: left to the compiler, it was not, and the
    /// reference step took 83 more instructions (callgrind).
    #[inline(always)]
    fn gravity_jacobians(&self, s: &State<2>) -> (Vector2<f64>, AccelJacobian<2>) {
        let a = Angles::at(&s.q);
        let [g1, g2] = self.gravity_entries(a.q1.1, a.sum.1);
        let g = Vector2::new(g1, g2);
        (g, self.jacobians_from(&a, s, &g))
    }

    fn scaled(&self, scale: &BTreeMap<String, f64>) -> Result<Self> {
        let mut values = self.values();
        for (name, factor) in scale {
            let name_key = format!("plant_scale[{name}]");
            check_positive(&name_key, *factor)?;
            let Some(i) = Self::PARAMETERS.iter().position(|p| p == name) else {
                return Err(Error::parameter(
                    name_key,
                    format!(
                        "unknown Arm2 parameter; expected one of {:?}",
                        Self::PARAMETERS
                    ),
                ));
            };
            values[i] *= factor;
        }
        let [v, q01, q02, g, g1, g2] = values;
        Arm2::new(v, q01, q02, g, g1, g2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::testing::{arm_inputs, bits_nan_as_nan, lane_of, vector_paths_here};
    use crate::lanes::{run_on, LaneTask, Path};
    use crate::lanes::{Kernel, Libm};
    use std::marker::PhantomData;

    /// `acceleration_lanes::<L, T>` of every input `[q, q', tau]` (with `inverse`,
    /// `inverse_dynamics_lanes` of `[q, q', q'']`), lane group by lane group.
    struct Accel<'a, T> {
        arm: &'a Arm2,
        inputs: &'a [[f64; 6]],
        source: PhantomData<T>,
        inverse: bool,
    }

    impl<T: TrigSource> LaneTask for Accel<'_, T> {
        type Output = Vec<[f64; 2]>;
        fn run<L: Lane>(self) -> Vec<[f64; 2]> {
            let mut out = Vec::with_capacity(self.inputs.len());
            for group in self.inputs.chunks_exact(L::LANES) {
                let lane = |j| lane_of::<L, 6>(group, j);
                let (q, dq, u) = ([lane(0), lane(1)], [lane(2), lane(3)], [lane(4), lane(5)]);
                let [a, b] = if self.inverse {
                    self.arm.inverse_dynamics_lanes::<L, T>(q, dq, u)
                } else {
                    self.arm.acceleration_lanes::<L, T>(q, dq, u)
                };
                let (a, b) = (a.to_array(), b.to_array());
                out.extend(a.as_ref().iter().zip(b.as_ref()).map(|(x, y)| [*x, *y]));
            }
            out
        }
    }

    fn accel<T: TrigSource>(path: Path, arm: &Arm2, inputs: &[[f64; 6]]) -> Vec<[f64; 2]> {
        let task = Accel::<T> {
            arm,
            inputs,
            source: PhantomData,
            inverse: false,
        };
        run_on(path, task)
    }

    /// `M q'' + C q' + G` of every input `[q, q', q'']` on every path is the scalar arm's
    /// `RigidArm::inverse_dynamics` (the computed-torque law's), bit for bit (NaN as NaN).
    #[test]
    fn lane_inverse_dynamics_is_the_scalar_arms() {
        let arm = Arm2::default();
        let inputs = arm_inputs(4096, 19);
        let scalar: Vec<[f64; 2]> = inputs
            .iter()
            .map(|s| {
                let v = |i: usize| Vector2::new(s[i], s[i + 1]);
                let t = RigidArm::inverse_dynamics(&arm, &v(0), &v(2), &v(4));
                [t[0], t[1]]
            })
            .collect();
        assert!(scalar.iter().flatten().filter(|v| v.is_finite()).count() > 8000);
        for path in [Path::Scalar]
            .into_iter()
            .chain(vector_paths_here("inverse dynamics"))
        {
            let task = Accel::<Kernel> {
                arm: &arm,
                inputs: &inputs,
                source: PhantomData,
                inverse: true,
            };
            assert_eq!(
                bits_nan_as_nan(&run_on(path, task)),
                bits_nan_as_nan(&scalar),
                "{path:?}"
            );
        }
    }

    /// The Jacobians as `accel_jacobians` computed them before the angles were shared
    /// (separate calls of the kernel's one-angle `sin_cos`, the sum's by the angle-sum formulas,
    /// `q''` through `acceleration_lanes`, `M^-1` at `cos q2` per column): the independent
    /// reference of `shared_angles_change_no_bit`.
    fn separate_calls_jacobians(arm: &Arm2, s: &State<2>, tau: &Vector2<f64>) -> AccelJacobian<2> {
        let (q, dq) = (&s.q, &s.dq);
        let b = arm.q02;
        let (sc1, sc2) = (Kernel::sin_cos(q[0]), Kernel::sin_cos(q[1]));
        let (s2, c2) = sc2;
        let s1 = sc1.0;
        let s12 = sc1.0 * sc2.1 + sc1.1 * sc2.0;
        let [a0, a1] =
            arm.acceleration_lanes::<f64, Kernel>([q[0], q[1]], [dq[0], dq[1]], [tau[0], tau[1]]);
        let qdd = Vector2::new(a0, a1);
        let dm_dq2 = Matrix2::new(-2.0 * b * s2, -b * s2, -b * s2, 0.0);
        let dc_dq2 = Vector2::new(
            -b * c2 * (2.0 * dq[0] * dq[1] + dq[1] * dq[1]),
            b * c2 * dq[0] * dq[0],
        );
        let dc_ddq = Matrix2::new(
            -2.0 * b * s2 * dq[1],
            -2.0 * b * s2 * (dq[0] + dq[1]),
            2.0 * b * s2 * dq[0],
            0.0,
        );
        let (gg1, gg2) = (arm.g1 * arm.g, arm.g2 * arm.g);
        let dg_dq = Matrix2::new(-gg1 * s1 - gg2 * s12, -gg2 * s12, -gg2 * s12, -gg2 * s12);
        let mut rhs_q = -dg_dq;
        let col2 = rhs_q.column(1) - dm_dq2 * qdd - dc_dq2;
        rhs_q.set_column(1, &col2);
        let solve = |x: &Matrix2<f64>| {
            let c = |j: usize| arm.solve_mass(c2, &x.column(j).into_owned());
            Matrix2::from_columns(&[c(0), c(1)])
        };
        AccelJacobian {
            d_q: solve(&rhs_q),
            d_dq: solve(&(-dc_ddq)),
            d_tau: solve(&Matrix2::identity()),
        }
    }

    /// The shared-angle routes equal the separate calls they replace, bit for bit (NaN as
    /// NaN): `accel_jacobians` and `gravity_jacobians` equal `separate_calls_jacobians` (and
    /// `gravity`), `inverse_dynamics` the products of `M`, `C`, `G`, `equilibrium_linearization` is `equilibrium` then `model_linearization`,
    /// `holding_linearization` is `equilibrium`'s input then `model_linearization`. Random
    /// states (positions within 4 and 400 rad, velocities or rest) and special angles (signed
    /// zeros, multiples of pi, huge, infinite, NaN); the kernel's SSE2 pair gives the bits of
    /// its one-angle `sin_cos` (tested in module `lanes`).
    #[test]
    fn shared_angles_change_no_bit() {
        use crate::plant::{Linearization, Plant};
        use rand::{Rng, SeedableRng};
        use rand_chacha::ChaCha8Rng;
        let arm = Arm2::default();
        let mut rng = ChaCha8Rng::seed_from_u64(83);
        let bits = |m: &Matrix2<f64>| {
            m.iter()
                .map(|v| if v.is_nan() { u64::MAX } else { v.to_bits() })
                .collect::<Vec<_>>()
        };
        let same_jacobians = |a: &AccelJacobian<2>, b: &AccelJacobian<2>, at: &State<2>| {
            for (x, y) in [(a.d_q, b.d_q), (a.d_dq, b.d_dq), (a.d_tau, b.d_tau)] {
                assert_eq!(bits(&x), bits(&y), "at {at:?}");
            }
        };
        let same = |a: &Linearization<2, 2>, b: &Linearization<2, 2>| {
            for (x, y) in [
                (a.a[1][0], b.a[1][0]),
                (a.a[1][1], b.a[1][1]),
                (a.b[1], b.b[1]),
            ] {
                assert_eq!(bits(&x), bits(&y));
            }
        };
        let pi = std::f64::consts::PI;
        let special = [
            0.0,
            -0.0,
            pi,
            -pi,
            0.5 * pi,
            1.5 * pi,
            1e-300,
            -5e-324,
            1e5,
            -3e7,
            1e22,
            1e300,
            f64::INFINITY,
            f64::NAN,
        ];
        let mut states: Vec<State<2>> = Vec::new();
        for a in special {
            for b in special {
                states.push(State::new(Vector2::new(a, b), Vector2::zeros()));
                states.push(State::new(Vector2::new(a, b), Vector2::new(-0.0, 0.3)));
            }
        }
        for k in 0..20_000 {
            let range = if k % 2 == 0 { 4.0 } else { 400.0 };
            let mut draw = || rng.random_range(-range..range);
            let q = Vector2::new(draw(), draw());
            let dq = if k % 3 == 0 {
                Vector2::zeros()
            } else {
                Vector2::new(draw(), draw())
            };
            states.push(State::new(q, dq));
        }
        for st in &states {
            let q = st.q;
            let g = RigidArm::gravity(&arm, &q);
            let reference = separate_calls_jacobians(&arm, st, &g);
            same_jacobians(&reference, &arm.accel_jacobians(st, &g), st);
            let ddq = Vector2::new(st.dq[1] - 0.5, 2.0 * st.q[0]);
            let composed = RigidArm::mass_matrix(&arm, &q) * ddq
                + RigidArm::coriolis(&arm, &q, &st.dq) * st.dq
                + RigidArm::gravity(&arm, &q);
            let shared_id = RigidArm::inverse_dynamics(&arm, &q, &st.dq, &ddq);
            let nan_as_nan_id = |v: f64| if v.is_nan() { u64::MAX } else { v.to_bits() };
            assert_eq!(
                composed.map(nan_as_nan_id),
                shared_id.map(nan_as_nan_id),
                "at {st:?}"
            );
            let (g_shared, shared) = arm.gravity_jacobians(st);
            let nan_as_nan = |v: f64| if v.is_nan() { u64::MAX } else { v.to_bits() };
            assert_eq!(g.map(nan_as_nan), g_shared.map(nan_as_nan), "at {st:?}");
            same_jacobians(&reference, &shared, st);
            if !q.iter().all(|v| v.is_finite()) {
                continue;
            }
            let (s, u) = arm.equilibrium(&q);
            let (s2, u2, lin2) = arm.equilibrium_linearization(&q);
            assert_eq!((s, u), (s2, u2));
            same(&arm.model_linearization(&s, &u), &lin2);
            let full = st.full();
            let u = arm.equilibrium(&q).1;
            let (u3, lin3) = arm.holding_linearization(&full);
            assert_eq!(u.map(|v| v.to_bits()), u3.map(|v| v.to_bits()));
            same(&arm.model_linearization(&full, &u), &lin3);
        }
    }

    /// `q''` as the scalar arm computed it before its formulas were written over `Lane`
    /// (libm's angles, nalgebra's products and the Cramer solve): the reference of the bit
    /// identity of the `Libm` source.
    fn nalgebra_acceleration(arm: &Arm2, s: &[f64; 6]) -> [f64; 2] {
        let (q, dq) = (Vector2::new(s[0], s[1]), Vector2::new(s[2], s[3]));
        let tau = Vector2::new(s[4], s[5]);
        let b = arm.q02 * q[1].sin();
        let c = Matrix2::new(-b * dq[1], -b * (dq[0] + dq[1]), b * dq[0], 0.0);
        let (gg1, gg2) = (arm.g1 * arm.g, arm.g2 * arm.g);
        let c12 = (q[0] + q[1]).cos();
        let g = Vector2::new(gg1 * q[0].cos() + gg2 * c12, gg2 * c12);
        let rhs = tau - c * dq - g;
        let a = arm.solve_mass(s[1].cos(), &rhs);
        [a[0], a[1]]
    }

    /// With `Libm`, every path gives the nalgebra form's `q''` bit for bit (NaN as NaN); with
    /// `Kernel`, every vector path gives the kernel's scalar twin, which is the library's
    /// `RigidArm::acceleration`, and the twin is within 1e-12 of libm's on the finite inputs
    /// within the kernel's range.
    #[test]
    fn lane_acceleration_matches_the_scalar_arm() {
        let arm = Arm2::default();
        let inputs = arm_inputs(4096, 18);
        let reference: Vec<[f64; 2]> = inputs
            .iter()
            .map(|s| nalgebra_acceleration(&arm, s))
            .collect();
        let expected = bits_nan_as_nan(&reference);
        assert_eq!(
            bits_nan_as_nan(&accel::<Libm>(Path::Scalar, &arm, &inputs)),
            expected
        );
        let twin = accel::<Kernel>(Path::Scalar, &arm, &inputs);
        let library: Vec<[f64; 2]> = inputs
            .iter()
            .map(|s| {
                let st = State::new(Vector2::new(s[0], s[1]), Vector2::new(s[2], s[3]));
                let a = RigidArm::acceleration(&arm, &st, &Vector2::new(s[4], s[5]));
                [a[0], a[1]]
            })
            .collect();
        assert_eq!(bits_nan_as_nan(&library), bits_nan_as_nan(&twin));
        let mut compared = 0;
        for ((k, l), s) in twin.iter().zip(&reference).zip(&inputs) {
            if s.iter().all(|v| v.is_finite() && v.abs() < 1e3) {
                for j in 0..2 {
                    let err = (k[j] - l[j]).abs();
                    assert!(
                        err <= 1e-12 * l[j].abs().max(1.0),
                        "kernel {k:?} against libm {l:?}"
                    );
                }
                compared += 1;
            }
        }
        assert!(compared > 4000, "{compared}");
        for path in vector_paths_here("Arm2::acceleration_lanes") {
            let libm = accel::<Libm>(path, &arm, &inputs);
            assert_eq!(bits_nan_as_nan(&libm), expected, "{path:?}, libm");
            let kernel = accel::<Kernel>(path, &arm, &inputs);
            assert_eq!(
                bits_nan_as_nan(&kernel),
                bits_nan_as_nan(&twin),
                "{path:?}, kernel"
            );
        }
    }
}
