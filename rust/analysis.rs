//! `diagnostics`: what a controller's linear model implies (pitfalls P1 and P3): `CB` with its
//! condition number, the zero dynamics (the dynamics left when the output is held at zero,
//! whose eigenvalues must lie inside the unit circle), and the law's own matrices.

use nalgebra::{Complex, DMatrix, SMatrix, SVector};

use crate::control::estimator::AnyEstimator;
use crate::control::model_source::locate;
use crate::control::Controller;
use crate::error::{Error, Result};
use crate::linear::{Dims, DiscreteModel, Discretize, OutputMap};
use crate::plant::Plant;

/// What `diagnostics` reports about one linear model.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// `CB`, row-major.
    pub cb: Vec<f64>,
    pub condition: f64,
    /// Eigenvalues of the zero dynamics.
    pub zero_dynamics: Vec<Complex<f64>>,
    /// The law's matrices (name, row-major values, Frobenius norm), e.g. DITSMPC's `K_h`, `K_g`.
    pub law: Vec<(&'static str, Vec<f64>, f64)>,
    /// Poles of the disturbance estimator's error dynamics (estimator/), every output's.
    pub observer_poles: Vec<Complex<f64>>,
    /// The discrete model itself, row-major: `A` (`NK x NK`), `B` (`NK x N`) and the output
    /// `C` (`N x NK`, eq. 10's `y = C s`), so that users can rebuild it (`to_control`).
    pub a: Vec<f64>,
    pub b: Vec<f64>,
    pub c: Vec<f64>,
    /// Constrained DITSMPC: what the QP did at the last step (active rows, iterations).
    pub constraints: Option<crate::control::law::QpReport>,
}

/// The Frobenius norm without overflow or underflow in the squares: the plain norm when it is
/// finite and non-zero, else the norm of `m / max |m_ij|` times that maximum.
pub fn frobenius<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> f64 {
    let plain = m.norm();
    let scale = m.amax();
    if (plain.is_finite() && plain > 0.0) || scale == 0.0 || !scale.is_finite() {
        return plain;
    }
    (m / scale).norm() * scale
}

/// A basis `W` of `ker C` and its pseudo-inverse, for the zero dynamics `W^+ A_z W`.
fn kernel<const N: usize, const K: usize>(
    output: &OutputMap<N, K>,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let s = N * K;
    match output {
        // `C = [I at p, kappa I at v]`: for each other block a unit column, and for the
        // velocity block the column `(-kappa at p, 1 at v)`; the columns are orthogonal.
        OutputMap::Lead {
            kappa,
            position,
            velocity,
        } => {
            let mut w = DMatrix::zeros(s, s - N);
            let mut col = 0;
            let mut scale = Vec::new();
            for b in (0..K).filter(|b| b != position) {
                for i in 0..N {
                    if b == *velocity {
                        w[(position * N + i, col)] = -kappa;
                        w[(b * N + i, col)] = 1.0;
                        scale.push(1.0 + kappa * kappa);
                    } else {
                        w[(b * N + i, col)] = 1.0;
                        scale.push(1.0);
                    }
                    col += 1;
                }
            }
            let mut pinv = w.transpose();
            for (r, sc) in scale.iter().enumerate() {
                pinv.row_mut(r).iter_mut().for_each(|x| *x /= sc);
            }
            (w, pinv)
        }
        // A general `C`: the eigenvectors of `C^T C` for its `NK - N` smallest eigenvalues.
        OutputMap::Matrix(_) => {
            let c = DMatrix::from_row_slice(N, s, &output.dense());
            let eig = (c.transpose() * &c).symmetric_eigen();
            let mut order: Vec<usize> = (0..s).collect();
            order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
            let w = DMatrix::from_fn(s, s - N, |i, j| eig.eigenvectors[(i, order[j])]);
            let pinv = w.transpose();
            (w, pinv)
        }
    }
}

impl<P: Plant<N, K>, const N: usize, const K: usize> Controller<P, N, K>
where
    Dims<N, K>: Discretize<N, K>,
{
    /// Diagnostics of one model: the user's `(A, B)` for `from_model`, otherwise the
    /// equilibrium model at link position `q` (default: `q0`, or zero), i.e. the model `fixed`
    /// or `reference` would use there. (The model a `measured` controller holds in memory is
    /// not reported.)
    pub fn diagnostics(&self, q: Option<&SVector<f64, N>>) -> Result<Diagnostics> {
        if !self.law().uses_model() {
            return Err(Error::parameter(
                "method",
                format!(
                    "{:?} uses no linear model: there is nothing to diagnose",
                    self.config().method().name()
                ),
            ));
        }
        let s = N * K;
        let (model, a, b) = match (self.models().fixed(), self.user_model()) {
            (Some(m), Some((a, b))) => (*m, a.clone(), b.clone()),
            _ => {
                let q = match q {
                    Some(q) => *q,
                    None => self
                        .config()
                        .shared
                        .q0
                        .as_ref()
                        .map_or(SVector::zeros(), |v| SVector::from_column_slice(v)),
                };
                let (st, u) = self.plant().equilibrium(&q);
                let d: DiscreteModel<N, K> = Dims::<N, K>::discretize(
                    &self.plant().model_linearization(&st, &u),
                    self.config().ts(),
                )
                .map_err(|e| locate(e, "q"))?;
                let (a, b) = d.to_flat();
                (self.reference_model(&q).map_err(|e| locate(e, "q"))?, a, b)
            }
        };
        let a = DMatrix::from_column_slice(s, s, &a);
        let b = DMatrix::from_column_slice(s, N, &b);
        let output = self.models().output();
        let cmat = DMatrix::from_row_slice(N, s, &output.dense());
        // Zero dynamics: A_z = A - B (CB)^-1 C A maps into ker C = span W; restrict it there.
        let cb_inv = DMatrix::from_column_slice(N, N, model.cb_inv.as_slice());
        let az = &a - &b * cb_inv * &cmat * &a;
        let (w, w_pinv) = kernel(output);
        let z = w_pinv * az * &w;
        // A bounded Schur iteration (nalgebra's `complex_eigenvalues` iterates without limit).
        let zero_dynamics: Vec<Complex<f64>> = if z.iter().all(|v| v.is_finite()) {
            nalgebra::linalg::Schur::try_new(z, f64::EPSILON, 10_000)
                .map(|schur| schur.complex_eigenvalues().iter().copied().collect())
                .unwrap_or_default()
        } else {
            Vec::new()
        };
        if zero_dynamics.len() != s - N
            || !zero_dynamics
                .iter()
                .all(|v| v.re.is_finite() && v.im.is_finite())
        {
            return Err(Error::model(
                "A",
                "the zero dynamics are not finite: the model's entries overflow",
            ));
        }
        let row_major = |m: &SMatrix<f64, N, N>| m.transpose().as_slice().to_vec();
        let dense_rows = |m: &DMatrix<f64>| m.transpose().as_slice().to_vec();
        Ok(Diagnostics {
            a: dense_rows(&a),
            b: dense_rows(&b),
            c: dense_rows(&cmat),
            cb: row_major(&model.output.cb),
            condition: model.condition,
            zero_dynamics,
            law: self
                .law()
                .diagnostics(&model.law)
                .into_iter()
                .map(|(name, m)| (name, row_major(&m), frobenius(&m)))
                .collect(),
            observer_poles: AnyEstimator::<N, K>::poles(&self.config().shared),
            constraints: self.constraint_report(),
        })
    }
}
