//! A flexible-joint arm (Spong's model, issue 14): each joint is a motor of reflected inertia
//! `B` driving its link through a spring of stiffness `K` and a damper `D`,
//!
//! ```text
//! links:  M(q) q'' + C(q, q') q' + G(q) = K (theta - q) + D (theta' - q')
//! motors: B theta'' + K (theta - q) + D (theta' - q') = tau - K_v (theta' - q')
//! ```
//!
//! on any rigid arm `M, C, G` (M. W. Spong, "Modeling and control of elastic joint robots",
//! ASME J. Dyn. Syst. Meas. Control 109 (1987) 310-319: the rotors' kinetic energy is their own
//! spin only, the springs are linear). State `[q, theta, q', theta']` (`K = 4` blocks).
//! `K_v` (`deflection_damping`, default 0) is the composite design's fast damping term on the
//! joint deflection rate (Spong 1987, section 4; design (d) of docs/COMPLIANCE.md), idealised as
//! continuous: a drive's inner loop runs far faster than `Ts`.
//!
//! `model` says which linearization the controller's model is made from: `"full"` (this
//! plant's own: designs (b) and (c)) or `"rigid"` (the rigid arm with `M(q) + B` driven by `tau`,
//! the stiff limit: designs (a) and (d)). The plant itself always integrates the full model.
//!
//! Integration: classical RK4 is stable for `|lambda| h < 2.8`; the plant picks at least
//! `ceil(dt rho / 0.2)` substeps, `rho` a bound of the fastest mode's `|lambda|` at the current
//! configuration, and refuses (`substeps`) a `dt` that needs more than `MAX_SUBSTEPS`.

use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use super::{block, FullState, Linearization, Plant, RigidArm, State};
use crate::error::{check_non_negative, check_positive, Error, Result};

/// The largest `|lambda| h` the plant accepts for its fastest mode (RK4 is stable to 2.8).
pub const OMEGA_H: f64 = 0.2;
/// The most RK4 substeps the plant takes over one `dt`.
pub const MAX_SUBSTEPS: usize = 100_000;

/// Which linearization the controller's model comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FlexModel {
    /// The full model's linearization (`4N` states).
    #[default]
    Full,
    /// The rigid arm with `M(q) + B`, embedded in the `4N` layout (`theta` follows `q`).
    Rigid,
}

/// The name of a flexible-joint arm on a rigid arm, in JSON documents.
pub trait FlexibleBase<const N: usize>: RigidArm<N> {
    const FLEXIBLE_KIND: &'static str;
}

impl FlexibleBase<2> for super::Arm2 {
    const FLEXIBLE_KIND: &'static str = "flexible_arm2";
}

impl<const N: usize> FlexibleBase<N> for super::Pendulums<N> {
    const FLEXIBLE_KIND: &'static str = "flexible_pendulums";
}

/// Spong's flexible-joint arm on the rigid arm `R`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlexibleJointArm<R, const N: usize> {
    pub rigid: R,
    /// Joint stiffness `K` per joint (N m/rad).
    pub stiffness: SVector<f64, N>,
    /// Joint damping `D` per joint (N m s/rad).
    pub damping: SVector<f64, N>,
    /// Motor inertia reflected through the gear, `B = J_m n^2` per joint (kg m^2).
    pub rotor_inertia: SVector<f64, N>,
    /// The composite design's damping on the deflection rate, `K_v` (N m s/rad).
    #[serde(default = "zeros")]
    pub deflection_damping: SVector<f64, N>,
    /// The controller's model: `"full"` or `"rigid"`.
    #[serde(default)]
    pub model: FlexModel,
}

fn zeros<const N: usize>() -> SVector<f64, N> {
    SVector::zeros()
}

/// Default stiffness (N m/rad). Assumption, of the order of a size-25 to -32 harmonic drive's
/// torsional stiffness (1e4 to 5e4 N m/rad in the makers' catalogues); with the paper's arm and
/// the default rotor inertia its fastest joint mode is near 140 rad/s (`omega Ts = 1.4` at
/// `Ts = 0.01`).
pub const DEFAULT_STIFFNESS: f64 = 1.0e4;
/// Default joint damping (N m s/rad). Assumption: a lightly damped gear (damping ratio about 1 %
/// of the fastest joint mode).
pub const DEFAULT_DAMPING: f64 = 1.0;
/// Default reflected rotor inertia (kg m^2). Assumption: a 1e-4 kg m^2 rotor behind a 1:70
/// gear (`B = J_m n^2 = 0.49`), rounded to 0.5.
pub const DEFAULT_ROTOR_INERTIA: f64 = 0.5;

impl<R: FlexibleBase<N>, const N: usize> FlexibleJointArm<R, N> {
    pub const PARAMETERS: [&'static str; 4] = [
        "stiffness",
        "damping",
        "rotor_inertia",
        "deflection_damping",
    ];

    /// Validated constructor: stiffness and rotor inertia finite and > 0, dampings >= 0.
    pub fn new(
        rigid: R,
        stiffness: SVector<f64, N>,
        damping: SVector<f64, N>,
        rotor_inertia: SVector<f64, N>,
        deflection_damping: SVector<f64, N>,
        model: FlexModel,
    ) -> Result<Self> {
        rigid.validate()?;
        for i in 0..N {
            check_positive(&Self::named("stiffness", i), stiffness[i])?;
            check_non_negative(&Self::named("damping", i), damping[i])?;
            check_positive(&Self::named("rotor_inertia", i), rotor_inertia[i])?;
            check_non_negative(&Self::named("deflection_damping", i), deflection_damping[i])?;
        }
        Ok(Self {
            rigid,
            stiffness,
            damping,
            rotor_inertia,
            deflection_damping,
            model,
        })
    }

    fn named(name: &str, i: usize) -> String {
        if N == 1 {
            name.to_string()
        } else {
            format!("{name}[{i}]")
        }
    }

    /// The defaults above on the rigid arm `rigid`.
    pub fn with_defaults(rigid: R) -> Result<Self> {
        Self::new(
            rigid,
            SVector::repeat(DEFAULT_STIFFNESS),
            SVector::repeat(DEFAULT_DAMPING),
            SVector::repeat(DEFAULT_ROTOR_INERTIA),
            SVector::zeros(),
            FlexModel::Full,
        )
    }

    /// The spring and damper torque on the links, `K (theta - q) + D (theta' - q')`.
    #[inline]
    fn joint_torque(&self, s: &FullState<N, 4>) -> SVector<f64, N> {
        let (q, th, dq, dth) = (block(s, 0), block(s, 1), block(s, 2), block(s, 3));
        self.stiffness.component_mul(&(th - q)) + self.damping.component_mul(&(dth - dq))
    }

    /// A bound of the fastest mode's `|lambda|` (1/s) at link position `q`: per joint,
    /// `max(sqrt(k mu), (d + k_v) mu)` with `mu = 1/b + trace(M(q)^-1) >= 1/b + 1/lambda_min`,
    /// which bounds the roots of `s^2 + c s + omega^2` of the spring between the rotor and the
    /// lightest link direction (the slower gravity and Coriolis terms are neglected).
    pub fn fastest_mode(&self, q: &SVector<f64, N>) -> f64 {
        // `1 / lambda_min(M) <= trace(M^-1)` for a positive definite `M`.
        let Some(m_inv_trace) = RigidArm::mass_matrix(&self.rigid, q)
            .cholesky()
            .map(|c| c.inverse().trace())
            .filter(|t| t.is_finite() && *t > 0.0)
        else {
            return f64::INFINITY;
        };
        (0..N)
            .map(|i| {
                let mu = 1.0 / self.rotor_inertia[i] + m_inv_trace;
                let omega = (self.stiffness[i] * mu).sqrt();
                let c = (self.damping[i] + self.deflection_damping[i]) * mu;
                omega.max(c)
            })
            .fold(0.0, f64::max)
    }

    /// The substeps that keep `rho h <= OMEGA_H` over `dt` from link position `q` (at least
    /// `requested`), `None` beyond `MAX_SUBSTEPS`.
    pub fn needed_substeps(&self, q: &SVector<f64, N>, dt: f64, requested: usize) -> Option<usize> {
        let n = (dt * self.fastest_mode(q) / OMEGA_H).ceil();
        if !n.is_finite() || n > MAX_SUBSTEPS as f64 {
            return None;
        }
        Some((n as usize).max(requested).max(1))
    }

    /// The rigid arm with `M + B`: `q'' = (M + B)^-1 (u - C q' - G)` and its Jacobians
    /// `(d_q, d_dq, d_u)`, from the rigid arm's own Jacobians at the torque that gives it the
    /// same acceleration (`d/dq (M^-1 v) = -M^-1 (dM/dq) M^-1 v`, so
    /// `d_q = (M + B)^-1 M d_q,rigid` and likewise for `d_dq`).
    fn stiff_limit_jacobians(
        &self,
        link: &State<N>,
        u: &SVector<f64, N>,
    ) -> (SMatrix<f64, N, N>, SMatrix<f64, N, N>, SMatrix<f64, N, N>) {
        let m = RigidArm::mass_matrix(&self.rigid, &link.q);
        let mb = m + SMatrix::from_diagonal(&self.rotor_inertia);
        let h = RigidArm::coriolis(&self.rigid, &link.q, &link.dq) * link.dq
            + RigidArm::gravity(&self.rigid, &link.q);
        let nan = || SMatrix::repeat(f64::NAN);
        let Some(chol) = mb.cholesky() else {
            return (nan(), nan(), nan());
        };
        let acc = chol.solve(&(u - h));
        let jac = self.rigid.accel_jacobians(link, &(m * acc + h));
        let mb_inv = chol.inverse();
        (mb_inv * m * jac.d_q, mb_inv * m * jac.d_dq, mb_inv)
    }
}

impl<R: FlexibleBase<N>, const N: usize> Plant<N, 4> for FlexibleJointArm<R, N> {
    const KIND: &'static str = R::FLEXIBLE_KIND;
    const POSITION_BLOCK: usize = 0;
    const VELOCITY_BLOCK: usize = 2;

    fn validate(&self) -> Result<()> {
        Self::new(
            self.rigid.clone(),
            self.stiffness,
            self.damping,
            self.rotor_inertia,
            self.deflection_damping,
            self.model,
        )
        .map(|_| ())
    }

    #[inline]
    fn dynamics(&self, s: &FullState<N, 4>, u: &SVector<f64, N>) -> FullState<N, 4> {
        let (q, dq, dth) = (block(s, 0), block(s, 2), block(s, 3));
        let spring = self.joint_torque(s);
        let ddq = self.rigid.acceleration(&State::new(q, dq), &spring);
        let motor = u - spring - self.deflection_damping.component_mul(&(dth - dq));
        let ddth = motor.component_div(&self.rotor_inertia);
        FullState::from_columns(&[dq, dth, ddq, ddth])
    }

    /// The input enters linearly (`B` is constant), so the point's torque does not matter.
    fn linearization(&self, s: &FullState<N, 4>, _u: &SVector<f64, N>) -> Linearization<N, 4> {
        let link = State::new(block(s, 0), block(s, 2));
        let jac = self.rigid.accel_jacobians(&link, &self.joint_torque(s));
        let k = SMatrix::from_diagonal(&self.stiffness);
        let d = SMatrix::from_diagonal(&self.damping);
        let dv = SMatrix::from_diagonal(&(self.damping + self.deflection_damping));
        let b_inv = SMatrix::from_diagonal(&self.rotor_inertia.map(|b| 1.0 / b));
        let zero = SMatrix::zeros();
        let eye = SMatrix::identity();
        Linearization {
            a: [
                [zero, zero, eye, zero],
                [zero, zero, zero, eye],
                [
                    jac.d_q - jac.d_tau * k,
                    jac.d_tau * k,
                    jac.d_dq - jac.d_tau * d,
                    jac.d_tau * d,
                ],
                [b_inv * k, -b_inv * k, b_inv * dv, -b_inv * dv],
            ],
            b: [zero, zero, zero, b_inv],
        }
    }

    fn model_linearization(&self, s: &FullState<N, 4>, u: &SVector<f64, N>) -> Linearization<N, 4> {
        match self.model {
            FlexModel::Full => self.linearization(s, u),
            FlexModel::Rigid => {
                let (d_q, d_dq, d_u) =
                    self.stiff_limit_jacobians(&State::new(block(s, 0), block(s, 2)), u);
                let zero = SMatrix::zeros();
                let eye = SMatrix::identity();
                Linearization {
                    a: [
                        [zero, zero, eye, zero],
                        [zero, zero, zero, eye],
                        [d_q, zero, d_dq, zero],
                        [d_q, zero, d_dq, zero],
                    ],
                    b: [zero, zero, d_u, d_u],
                }
            }
        }
    }

    /// At rest at `q`: the springs carry gravity, `theta = q + K^-1 G(q)`, `tau = G(q)`.
    fn equilibrium(&self, q: &SVector<f64, N>) -> (FullState<N, 4>, SVector<f64, N>) {
        let g = RigidArm::gravity(&self.rigid, q);
        let theta = q + g.component_div(&self.stiffness);
        let zero = SVector::zeros();
        (FullState::from_columns(&[*q, theta, zero, zero]), g)
    }

    /// The reference's links, the motors preloaded by gravity and moving with the links.
    #[inline]
    fn reference_state(&self, r: &State<N>) -> FullState<N, 4> {
        let g = RigidArm::gravity(&self.rigid, &r.q);
        FullState::from_columns(&[r.q, r.q + g.component_div(&self.stiffness), r.dq, r.dq])
    }

    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        RigidArm::mass_matrix(&self.rigid, q)
    }

    fn coriolis(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> SMatrix<f64, N, N> {
        RigidArm::coriolis(&self.rigid, q, dq)
    }

    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N> {
        RigidArm::gravity(&self.rigid, q)
    }

    /// Links, rotors and springs: `1/2 q'^T M q' + P(q) + 1/2 theta'^T B theta'
    /// + 1/2 (theta - q)^T K (theta - q)`.
    fn energy(&self, s: &FullState<N, 4>) -> f64 {
        let (q, th, dq, dth) = (block(s, 0), block(s, 1), block(s, 2), block(s, 3));
        let defl = th - q;
        self.rigid.rigid_energy(&State::new(q, dq))
            + 0.5 * dth.dot(&self.rotor_inertia.component_mul(&dth))
            + 0.5 * defl.dot(&self.stiffness.component_mul(&defl))
    }

    /// `stiffness`, `damping`, `rotor_inertia`, `deflection_damping` scale every joint's value;
    /// any other name scales the rigid arm's parameter.
    fn scaled(&self, scale: &BTreeMap<String, f64>) -> Result<Self> {
        let mut out = self.clone();
        let mut rest = BTreeMap::new();
        for (name, factor) in scale {
            check_positive(&format!("plant_scale[{name}]"), *factor)?;
            match name.as_str() {
                "stiffness" => out.stiffness *= *factor,
                "damping" => out.damping *= *factor,
                "rotor_inertia" => out.rotor_inertia *= *factor,
                "deflection_damping" => out.deflection_damping *= *factor,
                _ => {
                    rest.insert(name.clone(), *factor);
                }
            }
        }
        if !rest.is_empty() {
            out.rigid = RigidArm::scaled(&self.rigid, &rest)?;
        }
        out.validate()?;
        Ok(out)
    }

    fn substeps(&self, s: &FullState<N, 4>, dt: f64, requested: usize) -> Result<usize> {
        let q = block(s, 0);
        self.needed_substeps(&q, dt, requested).ok_or_else(|| {
            Error::parameter(
                "Ts",
                format!(
                    "the flexible joints' fastest mode (|lambda| = {:.3e} 1/s) needs more than \
                     {MAX_SUBSTEPS} RK4 substeps over {dt} s for |lambda| h <= {OMEGA_H}; use a \
                     shorter Ts (or a softer joint: the plant always integrates its springs)",
                    self.fastest_mode(&q)
                ),
            )
        })
    }

    /// RK4 with at least the substeps that keep `rho h <= 0.2` at the start of the interval
    /// (at most `MAX_SUBSTEPS`; `substeps` refuses a `dt` that needs more).
    #[inline]
    fn step(
        &self,
        s: &FullState<N, 4>,
        u: &SVector<f64, N>,
        dt: f64,
        substeps: usize,
    ) -> FullState<N, 4> {
        let n = self
            .needed_substeps(&block(s, 0), dt, substeps)
            .unwrap_or(MAX_SUBSTEPS.max(substeps));
        super::rk4(self, s, u, dt, n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{Arm2, Pendulums};

    fn arm() -> FlexibleJointArm<Arm2, 2> {
        FlexibleJointArm::new(
            Arm2::default(),
            SVector::from([2.0e3, 5.0e3]),
            SVector::from([0.7, 1.1]),
            SVector::from([0.4, 0.6]),
            SVector::from([0.3, 0.2]),
            FlexModel::Full,
        )
        .unwrap()
    }

    fn point() -> (FullState<2, 4>, SVector<f64, 2>) {
        let s =
            FullState::<2, 4>::from_column_slice(&[0.3, -0.7, 0.31, -0.68, 0.9, -1.3, 0.5, -1.1]);
        (s, SVector::from([12.0, -4.0]))
    }

    /// Central differences of `f` in every state and input entry, against `lin`.
    fn check_fd(
        f: impl Fn(&FullState<2, 4>, &SVector<f64, 2>) -> FullState<2, 4>,
        lin: &Linearization<2, 4>,
        s: &FullState<2, 4>,
        u: &SVector<f64, 2>,
    ) {
        let dense = |bi: usize, bj: usize, i: usize, j: usize| lin.a[bi][bj][(i, j)];
        for col in 0..8 {
            let h = 1e-6 * (1.0 + s[col].abs());
            let (mut sp, mut sm) = (*s, *s);
            sp[col] += h;
            sm[col] -= h;
            let fd = (f(&sp, u) - f(&sm, u)) / (2.0 * h);
            for row in 0..8 {
                let exact = dense(row / 2, col / 2, row % 2, col % 2);
                let err = (fd[row] - exact).abs();
                assert!(
                    err <= 1e-6 * exact.abs().max(1.0),
                    "A[{row}, {col}]: {exact} vs {}",
                    fd[row]
                );
            }
        }
        for col in 0..2 {
            let h = 1e-6 * (1.0 + u[col].abs());
            let (mut up, mut um) = (*u, *u);
            up[col] += h;
            um[col] -= h;
            let fd = (f(s, &up) - f(s, &um)) / (2.0 * h);
            for row in 0..8 {
                let exact = lin.b[row / 2][(row % 2, col)];
                assert!((fd[row] - exact).abs() <= 1e-6 * exact.abs().max(1.0));
            }
        }
    }

    #[test]
    fn linearization_matches_central_differences() {
        let p = arm();
        let (s, u) = point();
        check_fd(|s, u| p.dynamics(s, u), &p.linearization(&s, &u), &s, &u);
    }

    #[test]
    fn rigid_model_matches_differences_of_the_stiff_limit() {
        let p = FlexibleJointArm {
            model: FlexModel::Rigid,
            ..arm()
        };
        let (s, u) = point();
        // The rigid arm with M + B, written out with a plain solve.
        let f = |s: &FullState<2, 4>, u: &SVector<f64, 2>| {
            let (q, dq) = (block(s, 0), block(s, 2));
            let mb = RigidArm::mass_matrix(&p.rigid, &q) + SMatrix::from_diagonal(&p.rotor_inertia);
            let rhs =
                u - RigidArm::coriolis(&p.rigid, &q, &dq) * dq - RigidArm::gravity(&p.rigid, &q);
            let acc = mb.try_inverse().unwrap() * rhs;
            FullState::from_columns(&[dq, block(s, 3), acc, acc])
        };
        check_fd(f, &p.model_linearization(&s, &u), &s, &u);
    }

    #[test]
    fn equilibrium_is_at_rest() {
        let p = arm();
        let (s, u) = p.equilibrium(&SVector::from([0.4, -0.9]));
        assert!(p.dynamics(&s, &u).amax() < 1e-12);
        assert_eq!(
            p.reference_state(&State::new(block(&s, 0), SVector::zeros())),
            s
        );
    }

    #[test]
    fn bad_parameters_are_named() {
        let one = SVector::<f64, 1>::from([1.0]);
        let r = Pendulums::<1>::default();
        let err = FlexibleJointArm::new(r, -one, one, one, one * 0.0, FlexModel::Full).unwrap_err();
        assert!(err.to_string().contains("stiffness"), "{err}");
        let err =
            FlexibleJointArm::new(r, one, one, one * 0.0, one * 0.0, FlexModel::Full).unwrap_err();
        assert!(err.to_string().contains("rotor_inertia"), "{err}");
    }

    #[test]
    fn substeps_follow_the_fastest_mode() {
        let p = arm();
        let q = SVector::from([0.0, 0.5]);
        let n = p.needed_substeps(&q, 0.01, 1).unwrap();
        let rho = p.fastest_mode(&q);
        assert!(rho * 0.01 / n as f64 <= OMEGA_H && rho * 0.01 / (n as f64 - 1.0) > OMEGA_H);
        let stiff = FlexibleJointArm {
            stiffness: SVector::repeat(1e15),
            ..arm()
        };
        let (s, _) = stiff.equilibrium(&q);
        assert!(matches!(
            stiff.substeps(&s, 1.0, 1),
            Err(Error::Parameter { .. })
        ));
    }
}
