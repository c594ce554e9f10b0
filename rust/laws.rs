//! The three control laws, written for `N` joints. Each returns the torque from the
//! equivalent-control right-hand side (eq. 16) and the sliding variable.

use nalgebra::SVector;

use crate::config::{ControllerConfig, Method, Switching};
use crate::model::PreparedModel;

/// `sign(x)` with `sign(0) = 0` (Rust's `signum` gives `1` at `+0`).
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// The torque of the chosen law.
///
/// `rhs = h/lambda1 - (lambda2/lambda1) F(t) + y_r(t+1) - C A s(t) - C D(t-1)`, so that
/// `u_eq = (CB)^-1 rhs` (eq. 16) keeps `h(t+1) = h(t)` on the model. `innovation` is `G(t-1)`.
#[inline]
pub fn torque<const N: usize>(
    config: &ControllerConfig,
    model: &PreparedModel<N>,
    rhs: &SVector<f64, N>,
    h: &SVector<f64, N>,
    innovation: &SVector<f64, N>,
) -> SVector<f64, N> {
    let ts = config.ts;
    match config.method {
        // Eqs. 16 + 17: u = u_eq - (CB)^-1 beta sign(h).
        Method::Ditsmc => match config.switching {
            Switching::Constant => model.cb_inv * (rhs - h.map(sign) * config.beta),
            // h(t+1) = (1 - q Ts) h - eps Ts sign(h): the output-space increment divided by lambda1.
            Switching::Reaching => {
                let reach = h
                    .map(|x| -config.reach_rate * ts * x - config.reach_gain * ts * sign(x))
                    / config.lambda1;
                model.cb_inv * (rhs + reach)
            }
        },
        // Eqs. 18-19: J_i = beta_i sign(h_i), beta_i = Ts varsigma |h_i|.
        Method::Aditsmc => {
            let j = h.map(|x| ts * config.varsigma * x.abs() * sign(x));
            model.cb_inv * (rhs - j)
        }
        // Eqs. 74-76: U = u_eq + u_mp, u_mp = -K_h h(t) - K_g G(t-1).
        Method::Ditsmpc => model.cb_inv * rhs - model.gains.k_h * h - model.gains.k_g * innovation,
    }
}
