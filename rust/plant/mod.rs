//! Plants: rigid manipulators `M(q) q'' + C(q, q') q' + G(q) = tau + d` (eq. 1) behind one trait,
//! so that the control laws never depend on which arm they drive.

mod arm2;

pub use arm2::Arm2;

use nalgebra::{SMatrix, SVector};
use std::collections::BTreeMap;

use crate::error::Result;

/// A state `s = [q, q']` of an `N`-joint arm, kept as two blocks because stable Rust cannot name
/// a `2N` vector generically. Units: rad and rad/s.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State<const N: usize> {
    pub q: SVector<f64, N>,
    pub dq: SVector<f64, N>,
}

impl<const N: usize> State<N> {
    pub fn new(q: SVector<f64, N>, dq: SVector<f64, N>) -> Self {
        Self { q, dq }
    }

    /// Builds a state from the flat layout `[q (N), q' (N)]`; `name` is used in errors.
    pub fn from_slice(name: &str, s: &[f64]) -> Result<Self> {
        crate::error::check_len(name, s, 2 * N)?;
        crate::error::check_finite(name, s)?;
        Ok(Self {
            q: SVector::from_column_slice(&s[..N]),
            dq: SVector::from_column_slice(&s[N..]),
        })
    }

    /// The flat layout `[q, q']`.
    pub fn to_vec(&self) -> Vec<f64> {
        self.q.iter().chain(self.dq.iter()).copied().collect()
    }

    pub fn is_finite(&self) -> bool {
        self.q.iter().chain(self.dq.iter()).all(|v| v.is_finite())
    }

    /// Largest absolute entry of `[q, q']`.
    pub fn max_abs(&self) -> f64 {
        self.q.amax().max(self.dq.amax())
    }

    fn axpy(&self, h: f64, d: &State<N>) -> Self {
        Self {
            q: self.q + d.q * h,
            dq: self.dq + d.dq * h,
        }
    }
}

/// The Jacobians of `q'' = M^-1 (tau - C q' - G)` (the lower block rows of eqs. 3-5):
/// `Al = [[0, I], [d_q, d_dq]]`, `Bl = [[0], [d_tau]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelJacobian<const N: usize> {
    pub d_q: SMatrix<f64, N, N>,
    pub d_dq: SMatrix<f64, N, N>,
    pub d_tau: SMatrix<f64, N, N>,
}

/// A rigid `N`-joint manipulator. The laws only need `gravity` (for equilibria) and
/// `accel_jacobians` (for the linear model); the closed loop needs `acceleration`.
pub trait Plant<const N: usize>: Clone + Send + Sync {
    fn mass_matrix(&self, q: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    fn coriolis(&self, q: &SVector<f64, N>, dq: &SVector<f64, N>) -> SMatrix<f64, N, N>;
    fn gravity(&self, q: &SVector<f64, N>) -> SVector<f64, N>;
    /// Potential energy `P(q)` with `G = dP/dq` (J).
    fn potential(&self, q: &SVector<f64, N>) -> f64;
    /// Jacobians of the acceleration at `(q, q', tau)`.
    fn accel_jacobians(&self, s: &State<N>, tau: &SVector<f64, N>) -> AccelJacobian<N>;
    /// The same plant with parameters multiplied by `scale` (name -> factor), for model mismatch.
    fn scaled(&self, scale: &BTreeMap<String, f64>) -> Result<Self>;

    /// `q''` from eq. 1 by a Cholesky solve with the symmetric positive definite `M` (NaN if `M`
    /// is not positive definite, which the closed loop reports as a divergence).
    fn acceleration(&self, s: &State<N>, tau: &SVector<f64, N>) -> SVector<f64, N> {
        let rhs = tau - self.coriolis(&s.q, &s.dq) * s.dq - self.gravity(&s.q);
        self.mass_matrix(&s.q)
            .cholesky()
            .map_or_else(|| SVector::repeat(f64::NAN), |m| m.solve(&rhs))
    }

    /// `s' = j(s, tau)` (eq. 2, with gravity).
    fn dynamics(&self, s: &State<N>, tau: &SVector<f64, N>) -> State<N> {
        State::new(s.dq, self.acceleration(s, tau))
    }

    /// Total energy `1/2 q'^T M q' + P(q)` (J), conserved when `tau = d = 0`.
    fn energy(&self, s: &State<N>) -> f64 {
        0.5 * s.dq.dot(&(self.mass_matrix(&s.q) * s.dq)) + self.potential(&s.q)
    }

    /// Classical fourth-order Runge-Kutta over `dt`, in `substeps` equal steps, torque held.
    /// The caller guarantees `dt > 0` and `substeps >= 1` (checked at the public entry points).
    fn step(&self, s: &State<N>, tau: &SVector<f64, N>, dt: f64, substeps: usize) -> State<N> {
        let h = dt / substeps as f64;
        let mut x = *s;
        for _ in 0..substeps {
            let k1 = self.dynamics(&x, tau);
            let k2 = self.dynamics(&x.axpy(0.5 * h, &k1), tau);
            let k3 = self.dynamics(&x.axpy(0.5 * h, &k2), tau);
            let k4 = self.dynamics(&x.axpy(h, &k3), tau);
            x = State::new(
                x.q + (k1.q + (k2.q + k3.q) * 2.0 + k4.q) * (h / 6.0),
                x.dq + (k1.dq + (k2.dq + k3.dq) * 2.0 + k4.dq) * (h / 6.0),
            );
        }
        x
    }
}
