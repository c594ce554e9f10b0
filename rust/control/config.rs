//! Every parameter of a controller: the keywords every law shares (`SharedConfig`, Table 1's
//! values as defaults), the law's own (`LawConfig`, defined in each law's file), and the two
//! presets with their rules. The serde names are the Python keywords; the binding reads every
//! default, every list of names and every rule from here.

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use super::estimator::EstimatorKind;
pub use super::law::{LawConfig, Method, Switching};
use crate::error::{check_non_negative, check_positive, Error, Result};

/// Where the linear model (eqs. 3-6) is taken ([unspecified] in the paper; pitfall P4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelMode {
    /// Once, at the equilibrium of `q0` (or of the first reference position).
    Fixed,
    /// At the equilibrium of each reference position `q_r(t)`.
    Reference,
    /// At the measured state every `relinearize_every` steps.
    Measured,
}

/// The torque at which `model = "measured"` linearizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearizationTorque {
    /// The torque applied at the previous step (the equilibrium input at the first step).
    Previous,
    /// The equilibrium input at the measured position (`G(q)` for a rigid arm).
    Gravity,
}

/// Which preset a configuration started from. It decides the rules that follow other keywords
/// (the stable preset's integral scale follows `Ts`) however the controller is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The paper as transcribed (EQUATIONS.md), Table 1; also `Controller(method, ...)`.
    Paper,
    /// The documented deviations that work on the nonlinear arm (docs/PRESETS.md).
    Stable,
}

/// The keywords shared by the laws (each law says which of them it reads: `Method::keywords`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SharedConfig {
    pub model: ModelMode,
    /// Linearization position for `model = "fixed"` (rad); `None`: the first reference position.
    pub q0: Option<Vec<f64>>,
    pub relinearize_every: usize,
    pub measured_torque: LinearizationTorque,
    pub lambda1: f64,
    pub lambda2: f64,
    pub alpha: f64,
    /// Sampling period (s).
    #[serde(rename = "Ts")]
    pub ts: f64,
    /// Lead of the output `y = q + kappa q'` (s); 0 is the paper's `y = q` (pitfall P1).
    pub kappa: f64,
    /// Factor on each increment of `F` (eq. 11). `None`: the preset's rule (paper: 1 as
    /// printed; stable: `Ts`, a true integral, P2).
    pub integral_scale: Option<f64>,
    /// Optional torque limit per joint (N m): torque clipped, `F` frozen on saturated joints.
    /// An infinite entry (no limit on that joint) is `null` in JSON.
    #[serde(with = "limits")]
    pub tau_max: Option<Vec<f64>>,
    /// Optional torque-rate limit per joint (N m per step): `|tau(t) - tau(t-1)|`, with
    /// `tau(-1)` the gravity torque at the first measured position. Without DITSMPC's
    /// `constrained = true`, the rate is clipped after the law (then `tau_max`: the torque
    /// bound wins) and `F` frozen on the clipped joints, like `tau_max`.
    #[serde(with = "limits")]
    pub dtau_max: Option<Vec<f64>>,
    /// `C D(-1)`, the disturbance estimate before the first measurement ([unspecified]; zero):
    /// one value per output, or `"model"` (`DInit::Model`).
    pub d_init: Option<DInit>,
    /// `F(-1)` ([unspecified]; zero).
    pub f_init: Option<Vec<f64>>,
    /// Largest accepted 1-norm condition number of `CB`; beyond it the model is refused.
    pub max_condition: f64,
    /// The disturbance estimator (`"delay"`: eq. 15; the others: docs/OBSERVERS.md).
    pub estimator: EstimatorKind,
    /// Bandwidth `w` (rad/s) of `ndob` and `eso`: their poles sit at `z = 1 - w Ts`, stable for
    /// `0 < w Ts < 2`. `None`: `0.5 / Ts` (poles at `z = 0.5`).
    pub observer_bandwidth: Option<f64>,
    /// `kalman`: variance of the disturbance's random walk per step (output units squared).
    pub kalman_q: f64,
    /// `kalman`: variance of the noise on the one-step residual (output units squared).
    pub kalman_r: f64,
    /// `kalman`: variance of the initial estimate; `None`: the steady-state filter from the
    /// first step (its variance the Riccati equation's fixed point).
    pub kalman_p0: Option<f64>,
    /// `kalman_state`: variance of the process noise on each plant-state entry per step.
    pub kalman_state_q: f64,
    /// `kalman_state`: variance of the random walk of the disturbance torque per step (N m)^2.
    pub kalman_state_qd: f64,
    /// `kalman_state`: variance of the noise on each measured state entry.
    pub kalman_state_r: f64,
    /// `C` of the output `y = C s` (`N` rows of `n_states` entries); `None`: the plant's link
    /// position with the lead `kappa`.
    pub output_matrix: Option<Vec<Vec<f64>>>,
}

impl Default for SharedConfig {
    /// Table 1 of the paper, the output `y = q`, one fixed linearization.
    fn default() -> Self {
        Self {
            model: ModelMode::Fixed,
            q0: None,
            relinearize_every: 1,
            measured_torque: LinearizationTorque::Gravity,
            lambda1: 0.975,
            lambda2: 1.247,
            alpha: 15.0 / 21.0,
            ts: 0.01,
            kappa: 0.0,
            integral_scale: None,
            tau_max: None,
            dtau_max: None,
            d_init: None,
            f_init: None,
            max_condition: 1e10,
            estimator: EstimatorKind::Delay,
            observer_bandwidth: None,
            kalman_q: 1e-8,
            kalman_r: 1e-8,
            kalman_p0: None,
            kalman_state_q: 1e-12,
            kalman_state_qd: 1e-2,
            kalman_state_r: 1e-8,
            output_matrix: None,
        }
    }
}

/// The initial disturbance estimate `C D(-1)` (the `d_init` keyword).
#[derive(Debug, Clone, PartialEq)]
pub enum DInit {
    /// One value per output.
    Values(Vec<f64>),
    /// `"model"`: `C D(-1) = C s(0) - C A s(0) - C B G(q(0))` at the first measured state
    /// `s(0)` with `G(q(0))` the model's equilibrium torque there (its gravity torque for a
    /// rigid arm): the delay estimate of a previous period spent at `s(0)` under `G(q(0))`,
    /// so that the first torque is about `G(q(0))` instead of about 0.
    Model,
}

impl DInit {
    /// The values, `None` for `"model"`.
    pub fn values(&self) -> Option<&[f64]> {
        match self {
            DInit::Values(v) => Some(v),
            DInit::Model => None,
        }
    }
}

impl Serialize for DInit {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            DInit::Values(v) => v.serialize(s),
            DInit::Model => s.serialize_str("model"),
        }
    }
}

impl<'de> Deserialize<'de> for DInit {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        match Value::deserialize(d)? {
            Value::String(w) if w == "model" => Ok(DInit::Model),
            v @ Value::Array(_) => serde_json::from_value(v)
                .map(DInit::Values)
                .map_err(serde::de::Error::custom),
            other => Err(serde::de::Error::custom(format!(
                "d_init: expected a list of numbers or \"model\", got {other}"
            ))),
        }
    }
}

/// Per-joint limits in JSON: an infinite entry (no limit) is written `null` and read back as
/// infinity, so that every valid configuration survives its document (JSON has no infinity).
pub mod limits {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &Option<Vec<f64>>, s: S) -> Result<S::Ok, S::Error> {
        v.as_ref()
            .map(|v| {
                v.iter()
                    .map(|x| x.is_finite().then_some(*x))
                    .collect::<Vec<_>>()
            })
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
        let v: Option<Vec<Option<f64>>> = Option::deserialize(d)?;
        Ok(v.map(|v| v.into_iter().map(|x| x.unwrap_or(f64::INFINITY)).collect()))
    }
}

/// The keywords whose value is a matrix (a list of rows).
pub const MATRIX_KEYWORDS: &[&str] = &["output_matrix"];

/// Lead `kappa` (s) of the stable preset, chosen by the sweep in docs/REPRODUCTION.md.
pub const STABLE_KAPPA: f64 = 0.02;

/// A controller's whole configuration: its preset, the shared keywords and the law's own.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerConfig {
    pub preset: Preset,
    pub shared: SharedConfig,
    pub law: LawConfig,
}

impl Default for ControllerConfig {
    /// The paper preset of DITSMPC.
    fn default() -> Self {
        Self::paper(Method::Ditsmpc)
    }
}

impl ControllerConfig {
    /// The paper as transcribed in EQUATIONS.md (its [reading]s that repair the text extraction
    /// kept): Table 1, `y = q`, the integral as printed, one fixed linearization.
    pub fn paper(method: Method) -> Self {
        Self::preset(Preset::Paper, method)
    }

    /// The smallest set of documented deviations that works on the nonlinear arm: a true
    /// integral (`integral_scale = Ts`, P2), the lead output (`kappa`, P1), and the model along
    /// the reference (P4), for the laws that read these keywords; everything else is Table 1.
    pub fn stable(method: Method) -> Self {
        Self::preset(Preset::Stable, method)
    }

    pub fn preset(preset: Preset, method: Method) -> Self {
        let mut shared = SharedConfig::default();
        if preset == Preset::Stable {
            let uses = |k: &str| method.shared_keywords().contains(&k);
            if uses("model") {
                shared.model = ModelMode::Reference;
            }
            if uses("kappa") {
                shared.kappa = STABLE_KAPPA;
            }
        }
        Self {
            preset,
            shared,
            law: LawConfig::default_for(method),
        }
    }

    pub fn method(&self) -> Method {
        self.law.method()
    }

    /// Sampling period (s).
    pub fn ts(&self) -> f64 {
        self.shared.ts
    }

    /// The integral scale in force: the one given, else the preset's rule (stable: `Ts`).
    pub fn integral_scale(&self) -> f64 {
        self.shared.integral_scale.unwrap_or(match self.preset {
            Preset::Paper => 1.0,
            Preset::Stable => self.shared.ts,
        })
    }

    /// Checks every range; `n` is the joint count, for the per-joint lists.
    pub fn validate(&self, n: usize) -> Result<()> {
        let c = &self.shared;
        check_positive("lambda1", c.lambda1)?;
        check_positive("lambda2", c.lambda2)?;
        if !(c.alpha > 0.0 && c.alpha < 1.0) {
            return Err(Error::parameter(
                "alpha",
                format!("must lie in (0, 1), got {}", c.alpha),
            ));
        }
        check_positive("Ts", c.ts)?;
        if c.relinearize_every < 1 {
            return Err(Error::parameter("relinearize_every", "must be >= 1"));
        }
        check_non_negative("kappa", c.kappa)?;
        if let Some(s) = c.integral_scale {
            check_non_negative("integral_scale", s)?;
        }
        check_positive("max_condition", c.max_condition)?;
        let d_init = c
            .d_init
            .as_ref()
            .and_then(|d| d.values().map(<[f64]>::to_vec));
        for (name, list) in [("q0", &c.q0), ("d_init", &d_init), ("f_init", &c.f_init)] {
            if let Some(v) = list {
                crate::error::check_len(name, v, n)?;
                crate::error::check_finite(name, v)?;
            }
        }
        for (name, limit) in [("tau_max", &c.tau_max), ("dtau_max", &c.dtau_max)] {
            if let Some(t) = limit {
                crate::error::check_len(name, t, n)?;
                for &v in t {
                    if v.is_nan() || v < 0.0 {
                        return Err(Error::parameter(
                            name,
                            format!("must be >= 0 (inf allowed), got {v}"),
                        ));
                    }
                }
            }
        }
        self.validate_estimator()?;
        self.law.validate(n)
    }

    /// The bandwidth of `ndob` and `eso` in force: the one given, else `0.5 / Ts`.
    pub fn observer_bandwidth(&self) -> f64 {
        self.shared
            .observer_bandwidth
            .unwrap_or(0.5 / self.shared.ts)
    }

    /// The estimators' keywords, whichever estimator is chosen (a document stays valid when
    /// only `estimator` changes). The discrete observers' poles `1 - w Ts` (forward Euler of
    /// the continuous designs) leave the unit circle at `w Ts = 2`: beyond it, refused.
    fn validate_estimator(&self) -> Result<()> {
        let c = &self.shared;
        if let Some(w) = c.observer_bandwidth {
            check_positive("observer_bandwidth", w)?;
            let limit = 2.0 / c.ts;
            if w >= limit {
                return Err(Error::parameter(
                    "observer_bandwidth",
                    format!(
                        "{w} rad/s is unstable at Ts = {} s: the observer's poles 1 - w Ts leave \
                         the unit circle at w = 2 / Ts; the largest stable value is just below \
                         {limit} rad/s",
                        c.ts
                    ),
                ));
            }
        }
        check_positive("kalman_q", c.kalman_q)?;
        check_positive("kalman_r", c.kalman_r)?;
        if let Some(p) = c.kalman_p0 {
            check_positive("kalman_p0", p)?;
        }
        check_positive("kalman_state_q", c.kalman_state_q)?;
        check_positive("kalman_state_qd", c.kalman_state_qd)?;
        check_positive("kalman_state_r", c.kalman_state_r)?;
        Ok(())
    }

    /// The whole configuration as one JSON object: `preset`, `method`, every shared keyword as
    /// stored (`integral_scale` null when it follows the preset) and the law's keywords.
    pub fn to_value(&self) -> Value {
        let mut out = Map::new();
        out.insert(
            "preset".into(),
            serde_json::to_value(self.preset).unwrap_or(Value::Null),
        );
        out.insert("method".into(), Value::String(self.method().name().into()));
        if let Ok(Value::Object(shared)) = serde_json::to_value(&self.shared) {
            out.extend(shared);
        }
        out.extend(self.law.to_map());
        Value::Object(out)
    }

    /// The inverse of `to_value`, strict: every key present, no unknown key (a document that
    /// lacks one is refused, never completed with defaults).
    pub fn from_value(value: &Value) -> Result<Self> {
        let Value::Object(map) = value else {
            return Err(Error::parameter("config", "expected a JSON object"));
        };
        let method = match map.get("method") {
            Some(Value::String(m)) => Method::from_name(m)?,
            _ => return Err(Error::parameter("method", "missing or not a string")),
        };
        let preset: Preset =
            serde_json::from_value(map.get("preset").cloned().unwrap_or(Value::Null))
                .map_err(|_| Error::parameter("preset", "expected \"paper\" or \"stable\""))?;
        let expected = Self::paper(method).to_value();
        let Value::Object(expected) = expected else {
            return Err(Error::parameter("config", "internal: not an object"));
        };
        if let Some(k) = map.keys().find(|k| !expected.contains_key(*k)) {
            return Err(Error::parameter(
                k.clone(),
                format!("unknown keyword for law {:?}", method.name()),
            ));
        }
        if let Some(k) = expected.keys().find(|k| !map.contains_key(*k)) {
            return Err(Error::parameter(
                k.clone(),
                "missing from the configuration",
            ));
        }
        let law_keys = LawConfig::keyword_names(method);
        let mut shared = Map::new();
        let mut own = Map::new();
        for (k, v) in map {
            if k == "method" || k == "preset" {
                continue;
            }
            if law_keys.iter().any(|l| l == k) {
                own.insert(k.clone(), v.clone());
            } else {
                shared.insert(k.clone(), v.clone());
            }
        }
        let shared: SharedConfig = serde_json::from_value(Value::Object(shared))
            .map_err(|e| Error::parameter("config", e.to_string()))?;
        Ok(Self {
            preset,
            shared,
            law: LawConfig::from_map(method, own)?,
        })
    }

    /// The keywords of this controller as a flat object (`method` and the law's keywords, with
    /// the integral scale in force): what Python shows as `Controller.config`.
    pub fn keywords(&self) -> Value {
        let mut all = self.to_value();
        let allowed = self.method().keywords();
        if let Value::Object(map) = &mut all {
            map.insert("integral_scale".into(), Value::from(self.integral_scale()));
            map.retain(|k, _| k == "method" || allowed.iter().any(|a| a == k));
        }
        all
    }

    /// This configuration with some keywords changed, checked by name against the law's list
    /// (a keyword of another law, or an unknown one, is refused). The preset's rules keep
    /// following: overriding `Ts` of a stable configuration moves its integral scale too.
    pub fn with_overrides(&self, overrides: &[(String, Value)]) -> Result<Self> {
        let method = self.method();
        let allowed = method.keywords();
        let mut value = self.to_value();
        for (name, v) in overrides {
            if !allowed.iter().any(|a| a == name) {
                let known = Method::ALL
                    .iter()
                    .any(|m| m.keywords().iter().any(|k| k == name));
                return Err(Error::parameter(
                    name.clone(),
                    if known {
                        format!(
                            "does not apply to law {:?}; its keywords are {:?}",
                            method.name(),
                            allowed
                        )
                    } else {
                        format!("unknown parameter; expected one of {allowed:?}")
                    },
                ));
            }
            // A nested list is a matrix: only a matrix keyword takes one (the others are
            // numbers or per-joint lists).
            let nested = matches!(v, Value::Array(items) if items.iter().any(Value::is_array));
            if nested && !MATRIX_KEYWORDS.contains(&name.as_str()) {
                return Err(Error::shape(
                    name.clone(),
                    "a number or a 1-D list",
                    "a nested list",
                ));
            }
            value[name.as_str()] = v.clone();
        }
        Self::from_value(&value).map_err(|e| match e {
            // serde names the type, not the field: say which overrides were given.
            Error::Parameter { name, message } if name == "config" => {
                let given: Vec<&str> = overrides.iter().map(|(k, _)| k.as_str()).collect();
                Error::parameter(given.join(", "), message)
            }
            other => other,
        })
    }
}
