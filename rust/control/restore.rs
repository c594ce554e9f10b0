//! A controller as a JSON document and back. The document carries only what cannot be
//! recomputed: the configuration, the plant's parameters, the user's own model, and the memory
//! (the integral, the estimator, the law's state, the step count, the last torque, and the
//! point a held model was made at). Everything derivable (prepared models, gains, condition
//! numbers, limits) is recomputed when it is read, and every field kept is checked with the
//! constructor's rules, so a tampered document is refused or recomputed, never trusted.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::config::ControllerConfig;
use super::controller::{Controller, Memory};
use super::estimator::AnyEstimator;
use super::law::LawState;
use super::model_source::ModelPoint;
use crate::error::{check_finite, Error, Result};
use crate::linear::{Dims, Discretize};
use crate::plant::Plant;

/// The largest step count a document may carry: counts stay exact in a float64 and never
/// overflow (`2^53` steps at 1 MHz is 285 years).
pub const MAX_STEPS_COUNT: u64 = 1 << 53;

/// The user's discrete model of `from_model`, column-major.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UserModel {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
}

/// The memory as saved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SavedMemory<const N: usize, const K: usize> {
    pub f_prev: SVector<f64, N>,
    pub estimator: AnyEstimator<N, K>,
    pub law: LawState<N>,
    pub steps: u64,
    pub last_tau: Option<SVector<f64, N>>,
    pub model_point: Option<ModelPoint<N, K>>,
}

/// A controller's document. `memory` is `None` in a configuration-only document (`to_json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Document<P, const N: usize, const K: usize> {
    pub config: Value,
    pub plant: P,
    pub user_model: Option<UserModel>,
    pub memory: Option<SavedMemory<N, K>>,
}

impl<P: Plant<N, K>, const N: usize, const K: usize> Controller<P, N, K>
where
    Dims<N, K>: Discretize<N, K>,
{
    /// The document of this controller, with its memory or without (configuration only).
    pub fn document(&self, with_memory: bool) -> Document<P, N, K> {
        let mem = self.memory();
        Document {
            config: self.config().to_value(),
            plant: self.plant().clone(),
            user_model: self.user_model().map(|(a, b)| UserModel {
                a: a.clone(),
                b: b.clone(),
            }),
            memory: with_memory.then_some(SavedMemory {
                f_prev: mem.f_prev,
                estimator: mem.estimator,
                law: mem.law,
                steps: mem.steps,
                last_tau: mem.last_tau,
                model_point: mem.model_point,
            }),
        }
    }

    /// The controller a document describes, rebuilt through the constructors and checked.
    pub fn from_document(doc: Document<P, N, K>) -> Result<Self> {
        doc.plant.validate()?;
        let config = ControllerConfig::from_value(&doc.config)?;
        let mut c = match &doc.user_model {
            None => Controller::new(doc.plant, config)?,
            Some(m) => Controller::from_model(doc.plant, &m.a, &m.b, config)?,
        };
        if let Some(saved) = doc.memory {
            let memory = c.check_memory(saved)?;
            c.set_memory(memory);
        }
        Ok(c)
    }

    /// A saved memory checked against this controller, with its held model recomputed.
    fn check_memory(&self, saved: SavedMemory<N, K>) -> Result<Memory<N, K>> {
        check_finite("memory.f_prev", saved.f_prev.iter())?;
        saved.estimator.check(&self.config().shared)?;
        if std::mem::discriminant(&saved.law) != std::mem::discriminant(&self.law().initial_state())
        {
            return Err(Error::parameter(
                "memory.law",
                format!(
                    "is not the memory of law {:?}",
                    self.config().method().name()
                ),
            ));
        }
        if saved.steps > MAX_STEPS_COUNT {
            return Err(Error::parameter(
                "memory.steps",
                format!("must lie in [0, 2^53], got {}", saved.steps),
            ));
        }
        if let Some(t) = &saved.last_tau {
            check_finite("memory.last_tau", t.iter())?;
        }
        if saved.steps == 0
            && (saved.last_tau.is_some()
                || saved.model_point.is_some()
                || saved.estimator != AnyEstimator::new(&self.config().shared)?)
        {
            return Err(Error::parameter(
                "memory.steps",
                "is 0 but the memory holds a torque, a model or an estimate that is not the initial one (d_init)",
            ));
        }
        // A held model exists only where the policy keeps one made at a step.
        let holds =
            self.law().uses_model() && self.models().keeps() && self.models().fixed().is_none();
        let model_point = saved.model_point;
        let model = match saved.model_point {
            None => None,
            Some(_) if !holds => {
                return Err(Error::parameter(
                    "memory.model_point",
                    "this controller keeps no model between steps",
                ))
            }
            Some(point) => {
                check_finite("memory.model_point", point.s.iter().chain(point.u.iter()))?;
                // Recomputed even where no later step reads it (`relinearize_every = 1`): a
                // point that gives no usable model is refused either way.
                let model = self
                    .models()
                    .at_point(self.plant(), self.law(), &point)
                    .map_err(|e| super::model_source::locate(e, "memory.model_point"))?;
                self.models().reads_kept().then_some(model)
            }
        };
        Ok(Memory {
            f_prev: saved.f_prev,
            estimator: saved.estimator,
            law: saved.law,
            steps: saved.steps,
            last_tau: saved.last_tau,
            model_point,
            model,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Method;
    use crate::plant::{Arm2, State};
    use nalgebra::Vector2;

    #[test]
    fn an_unlimited_joint_survives_the_document() {
        // JSON has no infinity: the unlimited joint is written null and read back as infinity.
        let mut config = ControllerConfig::stable(Method::Ditsmpc);
        config.shared.tau_max = Some(vec![f64::INFINITY, 80.0]);
        let mut c = Controller::new(Arm2::default(), config).unwrap();
        let s = State::new(Vector2::new(0.0, 1.0), Vector2::new(0.05, 0.0));
        c.step(&s.full(), &s, &s).unwrap();
        let text = serde_json::to_string(&c.document(true)).unwrap();
        assert!(text.contains(r#""tau_max":[null,80.0]"#), "{text}");
        let back =
            Controller::from_document(serde_json::from_str::<Document<Arm2, 2, 2>>(&text).unwrap())
                .unwrap();
        assert_eq!(back, c);
    }
}
