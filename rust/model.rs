//! The linear model a law uses at one step (eqs. 3-6), prepared once: the output model, the
//! inverse of `CB` with its condition number, and the predictive gains.

use nalgebra::{SMatrix, SVector};

use crate::config::ControllerConfig;
use crate::discretize::{Discretize, Joints, OutputModel};
use crate::error::{Error, Result};
use crate::plant::{Plant, State};
use crate::predictive::{PredictiveGains, PredictiveHorizon};

/// Everything the law needs of one linearization. Absolute coordinates: the affine remainder
/// (gravity at the operating point, linearization error) stays inside `D` and is absorbed by the
/// delay estimate (eq. 15).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PreparedModel<const N: usize> {
    pub output: OutputModel<N>,
    pub cb_inv: SMatrix<f64, N, N>,
    /// 1-norm condition number of `CB`.
    pub condition: f64,
    /// `K_h`, `K_g` of DITSMPC (zero for the other laws, which do not use them).
    pub gains: PredictiveGains<N>,
}

/// A small matrix on one line, row by row: `[[a, b], [c, d]]`.
fn rows<const N: usize>(m: &SMatrix<f64, N, N>) -> String {
    let row = |i: usize| {
        format!(
            "[{}]",
            (0..N)
                .map(|j| format!("{:e}", m[(i, j)]))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    format!("[{}]", (0..N).map(row).collect::<Vec<_>>().join(", "))
}

impl<const N: usize> PreparedModel<N> {
    /// Inverts `CB` (refusing a singular or badly conditioned one) and computes the gains.
    pub fn new(
        output: OutputModel<N>,
        config: &ControllerConfig,
        horizon: Option<&PredictiveHorizon>,
    ) -> Result<Self> {
        let cb = output.cb;
        if !cb.iter().all(|v| v.is_finite()) {
            return Err(Error::model(
                "CB",
                format!("C B = {} is not finite", rows(&cb)),
            ));
        }
        // Invert `CB / 2^k` with `2^k` near its largest entry, then divide by `2^k`: exact scaling
        // (bit-identical to the plain inverse when nothing over- or underflows) that keeps the
        // determinant of a very large or very small but well-conditioned `CB` representable.
        let largest = cb.amax();
        let scale = if largest > 0.0 {
            2f64.powi(largest.log2().round() as i32)
        } else {
            1.0
        };
        let inverse = (cb / scale).try_inverse().map(|m| m / scale);
        let Some(cb_inv) = inverse.filter(|m| m.iter().all(|v| v.is_finite())) else {
            return Err(Error::model(
                "CB",
                format!(
                    "C B = {} is singular (condition number infinite)",
                    rows(&cb)
                ),
            ));
        };
        let one_norm =
            |m: &SMatrix<f64, N, N>| m.column_iter().map(|c| c.lp_norm(1)).fold(0.0, f64::max);
        let condition = one_norm(&cb) * one_norm(&cb_inv);
        // A norm product below 1 means the computed inverse is not one (it under- or overflowed).
        if condition < 1.0 - 1e-9 {
            return Err(Error::model(
                "CB",
                format!("C B = {} could not be inverted accurately", rows(&cb)),
            ));
        }
        if !condition.is_finite() || condition > config.max_condition {
            return Err(Error::model(
                "CB",
                format!("C B is badly conditioned: condition number {condition:.3e} > max_condition = {:.3e}", config.max_condition),
            ));
        }
        let gains = match horizon {
            Some(h) => {
                let g = h.gains(&cb, config.lambda1)?;
                if !g.k_h.iter().chain(g.k_g.iter()).all(|v| v.is_finite()) {
                    return Err(Error::model(
                        "CB",
                        "the predictive gains K_h, K_g are not finite for this C B",
                    ));
                }
                g
            }
            None => PredictiveGains {
                k_h: SMatrix::zeros(),
                k_g: SMatrix::zeros(),
            },
        };
        Ok(Self {
            output,
            cb_inv,
            condition,
            gains,
        })
    }

    /// The model linearized at `(s, tau)`.
    pub fn at_point<P: Plant<N>>(
        plant: &P,
        s: &State<N>,
        tau: &SVector<f64, N>,
        config: &ControllerConfig,
        horizon: Option<&PredictiveHorizon>,
    ) -> Result<Self>
    where
        Joints<N>: Discretize<N>,
    {
        let jac = plant.accel_jacobians(s, tau);
        let output = Joints::<N>::output_model(&jac, config.ts, config.kappa)?;
        Self::new(output, config, horizon)
    }

    /// The model linearized at the equilibrium `(q0, 0, G(q0))`.
    pub fn at_equilibrium<P: Plant<N>>(
        plant: &P,
        q0: &SVector<f64, N>,
        config: &ControllerConfig,
        horizon: Option<&PredictiveHorizon>,
    ) -> Result<Self>
    where
        Joints<N>: Discretize<N>,
    {
        let s = State::new(*q0, SVector::zeros());
        Self::at_point(plant, &s, &plant.gravity(q0), config, horizon)
    }
}
