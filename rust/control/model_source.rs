//! Where the controller's linear model comes from at each step (`model = "fixed" | "reference"
//! | "measured"`, pitfall P4), and the model it holds between steps.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use super::config::{ControllerConfig, LinearizationTorque, ModelMode};
use super::law::AnyLaw;
use crate::error::{Error, Result};
use crate::linear::{Dims, Discretize, OutputMap, PreparedModel};
use crate::plant::{FullState, Plant, State};

/// The point `(s, u)` a model was linearized at: what a saved controller keeps of a held
/// model, so that the model is recomputed (never trusted) when it is read back.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelPoint<const N: usize, const K: usize> {
    pub s: FullState<N, K>,
    pub u: SVector<f64, N>,
}

/// The model-source policy with what it needs to make models.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSource<const N: usize, const K: usize> {
    mode: ModelMode,
    relinearize_every: u64,
    measured_torque: LinearizationTorque,
    ts: f64,
    max_condition: f64,
    output: OutputMap<N, K>,
    /// A model fixed at construction (`q0` given, or the user's `(A, B)`); kept across resets.
    fixed: Option<PreparedModel<N, K>>,
}

/// A discretisation error (named after its internal matrix, `Al`) renamed after the argument
/// whose point gave no usable linear model. Model errors (`CB`) keep their name.
pub fn locate(err: Error, name: &str) -> Error {
    match err {
        Error::Parameter {
            name: inner,
            message,
        } => Error::parameter(
            name,
            format!("no usable linear model at this point ({inner}: {message})"),
        ),
        other => other,
    }
}

/// The accessors (no discretization needed: the lane loop reads them).
impl<const N: usize, const K: usize> ModelSource<N, K> {
    pub fn fixed(&self) -> Option<&PreparedModel<N, K>> {
        self.fixed.as_ref()
    }

    pub fn mode(&self) -> ModelMode {
        self.mode
    }

    pub fn output(&self) -> &OutputMap<N, K> {
        &self.output
    }
}

impl<const N: usize, const K: usize> ModelSource<N, K>
where
    Dims<N, K>: Discretize<N, K>,
{
    /// The policy of `config`; with `model = "fixed"` and `q0`, the model is made now.
    pub fn new<P: Plant<N, K>>(
        plant: &P,
        config: &ControllerConfig,
        output: OutputMap<N, K>,
        law: &AnyLaw<N>,
    ) -> Result<Self> {
        let c = &config.shared;
        let mut source = Self {
            mode: c.model,
            relinearize_every: c.relinearize_every as u64,
            measured_torque: c.measured_torque,
            ts: c.ts,
            max_condition: c.max_condition,
            output,
            fixed: None,
        };
        if let (ModelMode::Fixed, Some(q0), true) = (c.model, &c.q0, law.uses_model()) {
            let model = source
                .at_equilibrium(plant, law, &SVector::from_column_slice(q0))
                .map_err(|e| locate(e, "q0"))?;
            source.fixed = Some(model);
        }
        Ok(source)
    }

    /// Fixes the model to one the user brings (`from_model`).
    pub fn fix(&mut self, model: PreparedModel<N, K>) {
        self.fixed = Some(model);
    }

    /// The model linearized at `point`.
    pub fn at_point<P: Plant<N, K>>(
        &self,
        plant: &P,
        law: &AnyLaw<N>,
        point: &ModelPoint<N, K>,
    ) -> Result<PreparedModel<N, K>> {
        PreparedModel::at_point(
            plant,
            &point.s,
            &point.u,
            self.ts,
            &self.output,
            self.max_condition,
            law,
        )
    }

    /// The model at the equilibrium of link position `q`, as `model = "reference"` uses it.
    pub fn at_equilibrium<P: Plant<N, K>>(
        &self,
        plant: &P,
        law: &AnyLaw<N>,
        q: &SVector<f64, N>,
    ) -> Result<PreparedModel<N, K>> {
        let (_, _, lin) = plant.equilibrium_linearization(q);
        PreparedModel::from_linearization(&lin, self.ts, &self.output, self.max_condition, law)
    }

    /// The model of a `model = "reference"` step at the reference sample `r`, used once (not
    /// kept, so without its point). Errors name `r`.
    #[inline]
    pub fn at_reference<P: Plant<N, K>>(
        &self,
        plant: &P,
        law: &AnyLaw<N>,
        r: &State<N>,
    ) -> Result<PreparedModel<N, K>> {
        self.at_equilibrium(plant, law, &r.q)
            .map_err(|e| locate(e, "r"))
    }

    /// The model this step uses if the controller already holds it: the fixed model, or the
    /// one kept in the memory (`fixed` without `q0` after its first step; `measured` between
    /// re-linearizations). `None`: the step needs a new one (`make`).
    #[inline]
    pub fn held<'a>(
        &'a self,
        kept: Option<&'a PreparedModel<N, K>>,
        steps: u64,
    ) -> Option<&'a PreparedModel<N, K>> {
        // A model fixed at construction exists only in `fixed` mode: checked first, it is the
        // whole cost of this call on the fastest path.
        if let Some(m) = &self.fixed {
            return Some(m);
        }
        match self.mode {
            ModelMode::Fixed => kept,
            ModelMode::Reference => None,
            ModelMode::Measured => kept.filter(|_| !steps.is_multiple_of(self.relinearize_every)),
        }
    }

    /// A new model for this step and its point, at the reference position (`fixed` at its first
    /// step without `q0`; a `reference` step takes `at_reference`, which keeps no point) or at
    /// the measured state (`measured`). Errors are not yet located (`locate_made` names the
    /// argument): the model is returned where `from_linearization` left it, beside its point,
    /// and read there by the caller (a move into a struct or through `map_err` is a copy of the
    /// 400-byte model, callgrind).
    pub fn make<P: Plant<N, K>>(
        &self,
        plant: &P,
        law: &AnyLaw<N>,
        s: &FullState<N, K>,
        r: &State<N>,
        last_tau: Option<&SVector<f64, N>>,
    ) -> (Result<PreparedModel<N, K>>, ModelPoint<N, K>) {
        if self.mode != ModelMode::Measured {
            let (s, u) = plant.equilibrium(&r.q);
            return (self.at_equilibrium(plant, law, &r.q), ModelPoint { s, u });
        }
        match (self.measured_torque, last_tau) {
            (LinearizationTorque::Previous, Some(t)) => {
                let point = ModelPoint { s: *s, u: *t };
                (self.at_point(plant, law, &point), point)
            }
            _ => {
                let (u, lin) = plant.holding_linearization(s);
                let model = PreparedModel::from_linearization(
                    &lin,
                    self.ts,
                    &self.output,
                    self.max_condition,
                    law,
                );
                (model, ModelPoint { s: *s, u })
            }
        }
    }

    /// An error of `make`, named after the argument whose point gave it: the measured state `s`
    /// (`measured`) or the reference sample `r`.
    pub fn locate_made(&self, err: &Error) -> Error {
        let name = if self.mode == ModelMode::Measured {
            "s"
        } else {
            "r"
        };
        locate(err.clone(), name)
    }

    /// Whether a step's new model is kept in the memory (as its point at least): not for
    /// `reference`, which makes one per step (`at_reference`); `make`'s models (`fixed`,
    /// `measured`) are.
    pub fn keeps(&self) -> bool {
        self.mode != ModelMode::Reference
    }

    /// Whether a later step reads the model `make` made, so that the memory keeps the model
    /// and not only its point: `fixed` without `q0` (every step after the first) and
    /// `measured` with `relinearize_every > 1` (the steps between re-linearizations). With
    /// `relinearize_every = 1` every step makes its own, and copying the 400-byte model it
    /// never reads was about 7 % of the re-linearized step (callgrind).
    pub fn reads_kept(&self) -> bool {
        match self.mode {
            ModelMode::Fixed => self.fixed.is_none(),
            ModelMode::Reference => false,
            ModelMode::Measured => self.relinearize_every > 1,
        }
    }
}
