//! Every parameter of a controller, with Table 1's values as defaults and the two presets.
//! The serde names are the Python keywords, so the binding reads its defaults from here.

use serde::{Deserialize, Serialize};

use crate::error::{check_non_negative, check_positive, Error, Result};

/// Which law (Section 2-4 of the paper).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Eq. 16 plus a switching term (eq. 17, or the classical reaching law).
    Ditsmc,
    /// Eqs. 18-19: the switching gain adapts to `|h|`.
    Aditsmc,
    /// Eqs. 54-76: equivalent control plus the predictive term.
    Ditsmpc,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Ditsmc => "ditsmc",
            Method::Aditsmc => "aditsmc",
            Method::Ditsmpc => "ditsmpc",
        }
    }
}

/// Where the linear model (eqs. 3-6) is taken ([unspecified] in the paper; pitfall P4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelMode {
    /// Once, at the equilibrium `(q0, 0, G(q0))`.
    Fixed,
    /// At the equilibrium `(q_r(t), 0, G(q_r(t)))` of each reference sample.
    Reference,
    /// At the measured state every `relinearize_every` steps.
    Measured,
}

/// The torque at which `model = "measured"` linearizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearizationTorque {
    /// The torque applied at the previous step (gravity at the first step).
    Previous,
    /// `G(q)` at the measured position.
    Gravity,
}

/// The switching term of DITSMC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Switching {
    /// `u = u_eq - (CB)^-1 beta sign(h)` (eqs. 16 + 17, the paper's reading).
    Constant,
    /// The classical discrete reaching law `h(t+1) = (1 - reach_rate Ts) h(t) - reach_gain Ts sign(h(t))`
    /// (pitfall P5).
    Reaching,
}

/// All parameters of `Controller`. Field names (after serde renaming) are the Python keywords.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerConfig {
    pub method: Method,
    pub model: ModelMode,
    /// Linearization position for `model = "fixed"` (rad); `None`: the first reference position.
    pub q0: Option<Vec<f64>>,
    pub relinearize_every: usize,
    pub measured_torque: LinearizationTorque,
    pub lambda1: f64,
    pub lambda2: f64,
    pub alpha: f64,
    pub varsigma: f64,
    pub beta: f64,
    /// Sampling period (s).
    #[serde(rename = "Ts")]
    pub ts: f64,
    /// Control weight `Y` of eq. 67.
    #[serde(rename = "Y")]
    pub y_weight: f64,
    /// Prediction horizon `N` of eq. 66.
    #[serde(rename = "N")]
    pub horizon: usize,
    /// Lead of the output `y = q + kappa q'` (s); 0 is the paper's `y = q` (pitfall P1).
    pub kappa: f64,
    /// Factor on each increment of `F` (eq. 11): 1 as printed, `Ts` for a true integral (P2).
    pub integral_scale: f64,
    pub switching: Switching,
    /// `reach_rate` (1/s) of the reaching law; `reach_rate Ts < 1` is required for convergence.
    pub reach_rate: f64,
    /// `reach_gain` (rad/s) of the reaching law.
    pub reach_gain: f64,
    /// Optional torque limit per joint (N m): torque clipped, `F` frozen on saturated joints.
    pub tau_max: Option<Vec<f64>>,
    /// `C D(-1)`, the delay estimate before the first measurement ([unspecified]; zero).
    pub d_init: Option<Vec<f64>>,
    /// `F(-1)` ([unspecified]; zero).
    pub f_init: Option<Vec<f64>>,
    /// Largest accepted 1-norm condition number of `CB`; beyond it the model is refused.
    pub max_condition: f64,
}

impl Default for ControllerConfig {
    /// Table 1 of the paper with DITSMPC, the paper's output `y = q`, the integral as printed and
    /// one fixed linearization: the same as `paper(Method::Ditsmpc)`.
    fn default() -> Self {
        Self {
            method: Method::Ditsmpc,
            model: ModelMode::Fixed,
            q0: None,
            relinearize_every: 1,
            measured_torque: LinearizationTorque::Gravity,
            lambda1: 0.975,
            lambda2: 1.247,
            alpha: 15.0 / 21.0,
            varsigma: 98.0,
            beta: 0.04,
            ts: 0.01,
            y_weight: 4500.0,
            horizon: 10,
            kappa: 0.0,
            integral_scale: 1.0,
            switching: Switching::Constant,
            reach_rate: 10.0,
            reach_gain: 1e-3,
            tau_max: None,
            d_init: None,
            f_init: None,
            max_condition: 1e10,
        }
    }
}

/// Largest prediction horizon `N` accepted. The horizon's eigendecomposition costs `O(N^3)`:
/// 0.6 s at `N = 1000`, about 10 minutes at `N = 10000`, so larger values are refused instead of
/// hanging the caller.
pub const MAX_HORIZON: usize = 1000;

/// Lead `kappa` (s) of the stable preset, chosen by the sweep in docs/REPRODUCTION.md.
pub const STABLE_KAPPA: f64 = 0.02;

impl ControllerConfig {
    /// The paper as transcribed in EQUATIONS.md (its [reading]s that repair the text extraction
    /// kept): Table 1, `y = q`, `integral_scale = 1`, one fixed linearization, constant `beta`.
    pub fn paper(method: Method) -> Self {
        Self {
            method,
            ..Self::default()
        }
    }

    /// The smallest set of documented deviations that works on the nonlinear arm:
    /// a true integral (`integral_scale = Ts`, P2), the lead output (`kappa`, P1), and the model
    /// along the reference (P4). Everything else is Table 1.
    pub fn stable(method: Method) -> Self {
        let paper = Self::paper(method);
        Self {
            model: ModelMode::Reference,
            kappa: STABLE_KAPPA,
            integral_scale: paper.ts,
            ..paper
        }
    }

    /// Checks every range; `n` is the joint count, for the per-joint lists.
    pub fn validate(&self, n: usize) -> Result<()> {
        check_positive("lambda1", self.lambda1)?;
        check_positive("lambda2", self.lambda2)?;
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return Err(Error::parameter(
                "alpha",
                format!("must lie in (0, 1), got {}", self.alpha),
            ));
        }
        check_non_negative("varsigma", self.varsigma)?;
        check_non_negative("beta", self.beta)?;
        check_positive("Ts", self.ts)?;
        check_non_negative("Y", self.y_weight)?;
        if self.horizon < 1 || self.horizon > MAX_HORIZON {
            return Err(Error::parameter(
                "N",
                format!("must lie in [1, {MAX_HORIZON}], got {}", self.horizon),
            ));
        }
        if self.relinearize_every < 1 {
            return Err(Error::parameter("relinearize_every", "must be >= 1"));
        }
        check_non_negative("kappa", self.kappa)?;
        check_non_negative("integral_scale", self.integral_scale)?;
        check_non_negative("reach_rate", self.reach_rate)?;
        check_non_negative("reach_gain", self.reach_gain)?;
        check_positive("max_condition", self.max_condition)?;
        for (name, list) in [
            ("q0", &self.q0),
            ("d_init", &self.d_init),
            ("f_init", &self.f_init),
        ] {
            if let Some(v) = list {
                crate::error::check_len(name, v, n)?;
                crate::error::check_finite(name, v)?;
            }
        }
        if let Some(t) = &self.tau_max {
            crate::error::check_len("tau_max", t, n)?;
            for &v in t {
                if v.is_nan() || v < 0.0 {
                    return Err(Error::parameter(
                        "tau_max",
                        format!("must be >= 0 (inf allowed), got {v}"),
                    ));
                }
            }
        }
        Ok(())
    }
}
