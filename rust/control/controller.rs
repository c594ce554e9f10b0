//! `Controller`: a law with its own memory, stepped once per sampling period. It composes the
//! pieces, each in its own file: the output and the sliding surface (eqs. 9-11), the estimator
//! (estimator/), the law (law/), the model source (model_source.rs), the torque limit with
//! anti-windup, and the commit of the memory.

use nalgebra::{SMatrix, SVector};

use super::config::{ControllerConfig, DInit, ModelMode};
use super::estimator::{AnyEstimator, Estimate, Observation};
use super::lane_step::LanePlan;
use super::law::constrained::{ConstrainedDitsmpc, QpCell, QpReport};
use super::law::nominal::{Nominal, RollInput};
use super::law::{AnyLaw, LawConfig, LawInput, LawState};
use super::model_source::{ModelPoint, ModelSource};
use super::surface::SurfaceParams;
use crate::error::{check_finite, check_len, Error, Result};
use crate::linear::{Dims, DiscreteModel, Discretize, OutputMap, PreparedModel};
use crate::plant::{all_finite, block, FullState, Plant, State};

/// What the controller keeps between steps. After an error in `step` it is left unchanged.
#[derive(Debug, Clone, PartialEq)]
pub struct Memory<const N: usize, const K: usize> {
    /// `F(t-1)` of eq. 11.
    pub f_prev: SVector<f64, N>,
    pub estimator: AnyEstimator<N, K>,
    pub law: LawState<N>,
    /// Steps taken since the last reset.
    pub steps: u64,
    /// The torque applied at the previous step.
    pub last_tau: Option<SVector<f64, N>>,
    /// The point of the model made at a step (`fixed` without `q0`: at the first; `measured`:
    /// at the last re-linearization), what a saved memory keeps of it.
    pub model_point: Option<ModelPoint<N, K>>,
    /// That model, where a later step reads it (`ModelSource::reads_kept`: `fixed` without
    /// `q0`, `measured` with `relinearize_every > 1`); `None` otherwise.
    pub model: Option<PreparedModel<N, K>>,
}

/// What one step produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput<const N: usize> {
    /// Torque to apply (N m), after the optional limit.
    pub tau: SVector<f64, N>,
    /// Sliding variable `h(t)` (eq. 10); the output error for a law without a surface.
    pub h: SVector<f64, N>,
    /// Output error `e(t) = y(t) - y_r(t)` (eq. 9).
    pub e: SVector<f64, N>,
}

/// A step's output and the memory's values after it, computed before any of them is stored
/// (so that an error leaves the memory unchanged).
struct Next<const N: usize, const K: usize> {
    out: StepOutput<N>,
    f: SVector<f64, N>,
    /// The estimate to commit and the model's prediction (`None`: a law without a model).
    estimate: Option<(Estimate<N, K>, SVector<f64, N>)>,
    law: LawState<N>,
}

/// A law for a plant `P` with `N` joints and a state of `K` blocks.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller<P, const N: usize, const K: usize = 2> {
    config: ControllerConfig,
    plant: P,
    law: AnyLaw<N>,
    /// `law.uses_model()`, read at every step.
    uses_model: bool,
    surface: SurfaceParams,
    models: ModelSource<N, K>,
    /// The user's own discrete `(A, B)` (`from_model`), column-major.
    user_model: Option<(Vec<f64>, Vec<f64>)>,
    /// Per-joint torque limit (infinite when none).
    tau_max: SVector<f64, N>,
    /// `d_init = "model"`: the first step gives the estimator `C s - C A s - C B G(q)`.
    model_init: bool,
    /// The rate limit or DITSMPC's constrained QP, when either is asked for; `None` (one
    /// pointer test per step) keeps the default path as it was.
    extra: Option<Box<ExtraLimits<N>>>,
    memory: Memory<N, K>,
}

/// Limits beyond `tau_max` clipping.
#[derive(Debug, Clone, PartialEq)]
enum ExtraLimits<const N: usize> {
    /// `dtau_max` clipped after the law (`limit_rate`).
    Rate(SVector<f64, N>),
    /// DITSMPC's constrained QP (`constrained = true`): both limits inside the optimization.
    Qp(QpCell<N>, Option<SVector<f64, N>>),
}

fn vector_or<const N: usize>(v: &Option<Vec<f64>>, default: f64) -> SVector<f64, N> {
    v.as_ref()
        .map_or(SVector::repeat(default), |v| SVector::from_column_slice(v))
}

/// The accessors and the lane plan: no discretization needed (the lane loop is generic over
/// the arm without one).
impl<P: Plant<N, K>, const N: usize, const K: usize> Controller<P, N, K> {
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    pub fn plant(&self) -> &P {
        &self.plant
    }

    pub fn law(&self) -> &AnyLaw<N> {
        &self.law
    }

    pub fn models(&self) -> &ModelSource<N, K> {
        &self.models
    }

    pub fn memory(&self) -> &Memory<N, K> {
        &self.memory
    }

    /// The constrained QP stage, for tests and benchmarks.
    pub fn constrained_stage(&self) -> Option<&QpCell<N>> {
        match self.extra.as_deref() {
            Some(ExtraLimits::Qp(q, _)) => Some(q),
            _ => None,
        }
    }

    /// Clears the memory: back to the state right after construction.
    pub fn reset(&mut self) {
        if let Some(q) = self.constrained_stage() {
            q.lock().forget();
        }
        self.memory.f_prev = vector_or(&self.config.shared.f_init, 0.0);
        self.memory.estimator.reset(&self.config.shared);
        self.memory.law = self.law.initial_state();
        self.memory.steps = 0;
        self.memory.last_tau = None;
        self.memory.model_point = None;
        self.memory.model = None;
    }

    /// The plan of this controller's step over lanes, several seeds at once (issue 18,
    /// `lane_step.rs`), starting from its present memory; `None` when its configuration is
    /// not covered there.
    pub fn lane_plan(&self) -> Option<LanePlan<'_, N, K>> {
        LanePlan::new(
            &self.law,
            self.uses_model,
            self.surface,
            &self.config.shared,
            self.models.output(),
            self.tau_max,
            self.extra.is_none() && !self.model_init,
            &self.memory,
        )
    }
}

impl<P: Plant<N, K>, const N: usize, const K: usize> Controller<P, N, K>
where
    Dims<N, K>: Discretize<N, K>,
{
    /// A controller for `plant` (its model of the arm) with `config`, checked.
    pub fn new(plant: P, config: ControllerConfig) -> Result<Self> {
        config.validate(N)?;
        let law = AnyLaw::new(&config)?;
        let c = &config.shared;
        let output = match &c.output_matrix {
            Some(rows) => OutputMap::from_rows(rows)?,
            None => OutputMap::lead::<P>(c.kappa),
        };
        let models = ModelSource::new(&plant, &config, output, &law)?;
        let memory = Memory {
            f_prev: vector_or(&c.f_init, 0.0),
            estimator: AnyEstimator::new(c)?,
            law: law.initial_state(),
            steps: 0,
            last_tau: None,
            model_point: None,
            model: None,
        };
        Ok(Self {
            surface: SurfaceParams {
                lambda1: c.lambda1,
                lambda2: c.lambda2,
                alpha: c.alpha,
                integral_scale: config.integral_scale(),
            },
            tau_max: vector_or(&c.tau_max, f64::INFINITY),
            model_init: matches!(c.d_init, Some(DInit::Model)),
            extra: {
                let rate = c.dtau_max.as_ref().map(|v| SVector::from_column_slice(v));
                let qp = match &config.law {
                    LawConfig::Ditsmpc(p) => p.constrained_stage(c).map(QpCell::new),
                    _ => None,
                };
                match (qp, rate) {
                    (Some(q), r) => Some(Box::new(ExtraLimits::Qp(q, r))),
                    (None, Some(r)) => Some(Box::new(ExtraLimits::Rate(r))),
                    (None, None) => None,
                }
            },
            uses_model: law.uses_model(),
            law,
            models,
            config,
            plant,
            user_model: None,
            memory,
        })
    }

    /// A controller on a fixed discrete model `(A, B)` that the user brings: `a` is
    /// `NK x NK`, `b` is `NK x N`, both column-major. Requires `model = "fixed"` and a law
    /// with a linear model; `plant` then serves only the outputs' blocks and the reference.
    pub fn from_model(plant: P, a: &[f64], b: &[f64], config: ControllerConfig) -> Result<Self> {
        if config.shared.model != ModelMode::Fixed {
            return Err(Error::parameter(
                "model",
                "from_model needs model = \"fixed\"",
            ));
        }
        if !config.method().uses_model() {
            return Err(Error::parameter(
                "method",
                format!("{:?} uses no linear model", config.method().name()),
            ));
        }
        let s = N * K;
        check_len("A", a, s * s)?;
        check_len("B", b, s * N)?;
        check_finite("A", a)?;
        check_finite("B", b)?;
        if config.shared.q0.is_some() {
            return Err(Error::parameter(
                "q0",
                "does not apply with from_model: the user's (A, B) is the model",
            ));
        }
        let mut c = Self::new(plant, config)?;
        let d = DiscreteModel::<N, K>::from_flat(a, b);
        let output = c.models.output().project(&d);
        c.models.fix(PreparedModel::new(
            d,
            output,
            c.config.shared.max_condition,
            &c.law,
        )?);
        c.user_model = Some((a.to_vec(), b.to_vec()));
        Ok(c)
    }

    /// The user's `(A, B)` of `from_model`, column-major.
    pub fn user_model(&self) -> Option<&(Vec<f64>, Vec<f64>)> {
        self.user_model.as_ref()
    }

    /// Replaces the memory (restore.rs checks it first).
    pub(crate) fn set_memory(&mut self, memory: Memory<N, K>) {
        self.memory = memory;
    }

    /// What the constrained QP did at the last step (`None` without `constrained = true`).
    pub fn constraint_report(&self) -> Option<QpReport> {
        self.constrained_stage().map(|q| {
            let stage = q.lock();
            let mut report = stage.report().clone();
            if report.solved {
                report.nominal = stage.nominal_sequence();
            }
            report
        })
    }

    /// The rate limit, if one is set.
    fn dtau_max(&self) -> Option<&SVector<f64, N>> {
        match self.extra.as_deref() {
            Some(ExtraLimits::Rate(d)) | Some(ExtraLimits::Qp(_, Some(d))) => Some(d),
            _ => None,
        }
    }

    /// The model at the equilibrium of `q`, as `model = "reference"` uses it.
    pub fn reference_model(&self, q: &SVector<f64, N>) -> Result<PreparedModel<N, K>> {
        self.models.at_equilibrium(&self.plant, &self.law, q)
    }

    /// Whether `simulate` should prepare the models along the reference.
    pub fn wants_reference_models(&self) -> bool {
        self.law.uses_model() && self.models.mode() == ModelMode::Reference
    }

    /// One control step: measured state `s(t)`, reference samples `r(t)` and `r(t+1)`
    /// (`[q_r, q_r']`). On error the memory is unchanged.
    pub fn step(
        &mut self,
        s: &FullState<N, K>,
        r: &State<N>,
        r_next: &State<N>,
    ) -> Result<StepOutput<N>> {
        // Two copies of the step: the default one without any test of the extra limits.
        if self.extra.is_some() {
            return self.step_inner::<true>(s, r, r_next);
        }
        self.step_inner::<false>(s, r, r_next)
    }

    #[inline(always)]
    fn step_inner<const EXTRA: bool>(
        &mut self,
        s: &FullState<N, K>,
        r: &State<N>,
        r_next: &State<N>,
    ) -> Result<StepOutput<N>> {
        if !all_finite(s) {
            return Err(Error::parameter(
                "s",
                "must contain only finite values (no NaN or infinity)",
            ));
        }
        for (name, x) in [("r", r), ("r_next", r_next)] {
            if !x.is_finite() {
                return Err(Error::parameter(
                    name,
                    "must contain only finite values (no NaN or infinity)",
                ));
            }
        }
        if !self.uses_model {
            let next = self.advance::<EXTRA>(s, r, r_next, None)?;
            return Ok(self.commit(next));
        }
        // A held model is borrowed, not copied: `advance` only reads `self`; the memory is
        // updated after it, and only if the whole step succeeded.
        let next = match self
            .models
            .held(self.memory.model.as_ref(), self.memory.steps)
        {
            Some(model) => {
                let next = self.advance::<EXTRA>(s, r, r_next, Some(model))?;
                commit_estimator(&mut self.memory.estimator, &next, model);
                next
            }
            None if !self.models.keeps() => {
                // `reference`: a new model at every step, used once. Read where it was
                // returned (a move out of the `Result` costs a copy of the model).
                let made = self.models.at_reference(&self.plant, &self.law, r);
                let model = match &made {
                    Ok(model) => model,
                    Err(err) => return Err(err.clone()),
                };
                let next = self.advance::<EXTRA>(s, r, r_next, Some(model))?;
                commit_estimator(&mut self.memory.estimator, &next, model);
                next
            }
            None => {
                // Read where `make` returned it; copied into the memory only where a later
                // step reads it (a move out of the `Result` and a fresh `Some` cost two more
                // copies of the model).
                let made =
                    self.models
                        .make(&self.plant, &self.law, s, r, self.memory.last_tau.as_ref());
                let model = match &made.0 {
                    Ok(model) => model,
                    Err(err) => return Err(self.models.locate_made(err)),
                };
                let next = self.advance::<EXTRA>(s, r, r_next, Some(model))?;
                commit_estimator(&mut self.memory.estimator, &next, model);
                self.memory.model_point = Some(made.1);
                if self.models.reads_kept() {
                    match &mut self.memory.model {
                        Some(kept) => *kept = *model,
                        empty => *empty = Some(*model),
                    }
                }
                next
            }
        };
        Ok(self.commit(next))
    }

    /// One step with a model the caller prepared (the closed loop precomputes the models along
    /// the reference once per scenario). Inputs are trusted to be finite. On error (a non-finite
    /// torque) the memory is unchanged.
    pub fn step_with_model(
        &mut self,
        s: &FullState<N, K>,
        r: &State<N>,
        r_next: &State<N>,
        model: &PreparedModel<N, K>,
    ) -> Result<StepOutput<N>> {
        let next = if self.extra.is_some() {
            self.advance::<true>(s, r, r_next, Some(model))?
        } else {
            self.advance::<false>(s, r, r_next, Some(model))?
        };
        commit_estimator(&mut self.memory.estimator, &next, model);
        Ok(self.commit(next))
    }

    /// The law's step on `model`, reading the memory without changing it: the output and the
    /// memory's next values. Always inlined: returned through a call, the ~150-byte result
    /// costs more than the copy it avoids (measured, BENCHMARKS.md).
    #[inline(always)]
    fn advance<const EXTRA: bool>(
        &self,
        s: &FullState<N, K>,
        r: &State<N>,
        r_next: &State<N>,
        model: Option<&PreparedModel<N, K>>,
    ) -> Result<Next<N, K>> {
        let c = &self.config.shared;
        let mem = &self.memory;
        let output = self.models.output();
        // Output y = C s and its reference (eq. 9).
        let y = output.measure(s);
        let y_r = output.reference(&self.plant, r);
        let Some(model) = model else {
            return self.advance_without_model::<EXTRA>(s, r, r_next, &(y - y_r));
        };
        // `d_init = "model"`: at the first step only, a copy of the estimator starts from
        // `C s - C A s - C B G(q)` (config.rs, `DInit::Model`).
        let first;
        let estimator = if self.model_init && mem.steps == 0 {
            let (_, g) = self.plant.equilibrium(&self.plant.link(s).q);
            first = mem.estimator.starting_from(y - model.output.predict(s, &g));
            &first
        } else {
            &mem.estimator
        };
        let estimate = estimator.update(&Observation {
            s,
            y: &y,
            last_input: mem.last_tau.as_ref(),
            model,
        });
        // A filtered state, if the estimator makes one, replaces the measured state.
        let (s, y) = match &estimate.state {
            Some(x) => (x, output.measure(x)),
            None => (s, y),
        };
        let y_r_next = output.reference(&self.plant, r_next);
        let e = y - y_r;
        let h = self.surface.surface(&e, &mem.f_prev);
        let mut f = self.surface.integrate(&e, &mem.f_prev);
        let m = &model.output;
        let mut rhs = h / c.lambda1 - f * (c.lambda2 / c.lambda1) + y_r_next;
        for j in 0..K {
            rhs -= m.ca[j] * block(s, j);
        }
        rhs -= estimate.cd;
        let input = LawInput {
            s,
            r,
            r_next,
            h,
            rhs,
            innovation: estimate.innovation,
            cb_inv: &model.cb_inv,
        };
        let (raw, law) = self.law.torque(input, Some(model), &mem.law, &self.plant)?;
        let tau = match self.extra.as_deref().filter(|_| EXTRA) {
            None => self.limit(&raw, Some((&mut f, &mem.f_prev)))?,
            Some(extra) => {
                let vectors = [rhs, h, estimate.innovation, f, y_r, y_r_next, estimate.cd];
                self.limit_extra(extra, raw, (&mut f, &mem.f_prev), s, model, vectors)?
            }
        };
        let predicted = m.predict(s, &tau);
        if !(f.iter().all(|v| v.is_finite()) && predicted.iter().all(|v| v.is_finite())) {
            return Err(Error::parameter(
                "s",
                "the controller's integral or prediction would overflow at this state",
            ));
        }
        Ok(Next {
            out: StepOutput { tau, h, e },
            f,
            estimate: Some((estimate, predicted)),
            law,
        })
    }

    /// The step of a law without a linear model (no surface, no estimate): `h` reports the
    /// output error, `F` and the estimator stay as they are.
    fn advance_without_model<const EXTRA: bool>(
        &self,
        s: &FullState<N, K>,
        r: &State<N>,
        r_next: &State<N>,
        e: &SVector<f64, N>,
    ) -> Result<Next<N, K>> {
        let mem = &self.memory;
        let zero_matrix = SMatrix::zeros();
        let input = LawInput {
            s,
            r,
            r_next,
            h: *e,
            rhs: SVector::zeros(),
            innovation: SVector::zeros(),
            cb_inv: &zero_matrix,
        };
        let (raw, law) = self.law.torque(input, None, &mem.law, &self.plant)?;
        let tau = match self.extra.as_deref().filter(|_| EXTRA) {
            Some(ExtraLimits::Rate(d)) => self.limit_rate(&raw, None, s, d)?,
            _ => self.limit(&raw, None)?,
        };
        check_output(e)?;
        Ok(Next {
            out: StepOutput { tau, h: *e, e: *e },
            f: mem.f_prev,
            estimate: None,
            law,
        })
    }

    /// The torque limit. With a surface, conditional integration: a saturated joint keeps
    /// `F(t-1)` (anti-windup).
    #[inline(always)]
    fn limit(
        &self,
        raw: &SVector<f64, N>,
        integral: Option<(&mut SVector<f64, N>, &SVector<f64, N>)>,
    ) -> Result<SVector<f64, N>> {
        if !raw.iter().all(|v| v.is_finite()) {
            return Err(Error::parameter(
                "s",
                "the control law produced a non-finite torque at this state",
            ));
        }
        let mut tau = *raw;
        let mut integral = integral;
        for i in 0..N {
            if raw[i].abs() > self.tau_max[i] {
                tau[i] = self.tau_max[i].copysign(raw[i]);
                if let Some((f, f_prev)) = integral.as_mut() {
                    f[i] = f_prev[i];
                }
            }
        }
        Ok(tau)
    }

    /// The torque applied at the previous step; before the first step (for the first rate
    /// limit) the gravity (equilibrium) torque at the measured position `s`.
    pub fn previous_torque(&self, s: &FullState<N, K>) -> SVector<f64, N> {
        match &self.memory.last_tau {
            Some(t) => *t,
            None => self.plant.equilibrium(&self.plant.link(s).q).1,
        }
    }

    /// How many bounds the torque `tau` lies on (`|tau_i| >= tau_max_i` and
    /// `|tau_i - prev_i| >= dtau_max_i`, both within 1e-12 relative), `prev` the previous torque.
    pub fn active_bounds(&self, tau: &SVector<f64, N>, prev: &SVector<f64, N>) -> u32 {
        let on = |v: f64, bound: f64| bound.is_finite() && v >= bound - 1e-12 * bound.max(1.0);
        let mut n = 0;
        for i in 0..N {
            n += u32::from(on(tau[i].abs(), self.tau_max[i]));
            if let Some(d) = self.dtau_max() {
                n += u32::from(on((tau[i] - prev[i]).abs(), d[i]));
            }
        }
        n
    }

    /// Rate clipping after the law: `tau` into `[tau(t-1) - dtau_max, tau(t-1) + dtau_max]`,
    /// then into `[-tau_max, tau_max]` (the torque bound wins); a joint changed by either keeps
    /// `F(t-1)` (anti-windup, as for `tau_max`).
    #[inline(never)]
    fn limit_rate(
        &self,
        raw: &SVector<f64, N>,
        mut integral: Option<(&mut SVector<f64, N>, &SVector<f64, N>)>,
        s: &FullState<N, K>,
        d: &SVector<f64, N>,
    ) -> Result<SVector<f64, N>> {
        if !raw.iter().all(|v| v.is_finite()) {
            return Err(Error::parameter(
                "s",
                "the control law produced a non-finite torque at this state",
            ));
        }
        let prev = self.previous_torque(s);
        let mut tau = *raw;
        for i in 0..N {
            tau[i] = raw[i]
                .clamp(prev[i] - d[i], prev[i] + d[i])
                .clamp(-self.tau_max[i], self.tau_max[i]);
            if tau[i] != raw[i] {
                if let Some((f, f_prev)) = integral.as_mut() {
                    f[i] = f_prev[i];
                }
            }
        }
        Ok(tau)
    }

    /// The limits beyond clipping `tau_max` (out of line: the default path only tests that
    /// there are none). `vectors` = `[rhs, h, G(t-1), F(t), y_r(t), y_r(t+1), C D_hat]` of the
    /// step (the last four for the rolled nominal sequence).
    #[cold]
    #[inline(never)]
    fn limit_extra(
        &self,
        extra: &ExtraLimits<N>,
        raw: SVector<f64, N>,
        integral: (&mut SVector<f64, N>, &SVector<f64, N>),
        s: &FullState<N, K>,
        model: &PreparedModel<N, K>,
        vectors: [SVector<f64, N>; 7],
    ) -> Result<SVector<f64, N>> {
        match extra {
            ExtraLimits::Rate(d) => self.limit_rate(&raw, Some(integral), s, d),
            ExtraLimits::Qp(qp, _) => {
                // Refused before the rolled nominal sequence is moved on: a refused step leaves
                // the QP stage as it was.
                if !raw.iter().all(|v| v.is_finite()) {
                    return Err(Error::parameter(
                        "s",
                        "the control law produced a non-finite torque at this state",
                    ));
                }
                let [rhs, h, innovation, f, y_r, y_r_next, cd] = vectors;
                let u_eq = model.cb_inv * rhs;
                let mut stage = qp.lock();
                if stage.nominal() == Nominal::Rolled {
                    stage.roll_nominal(&RollInput {
                        s,
                        f: &f,
                        y_r: &y_r,
                        y_r_next: &y_r_next,
                        cd: &cd,
                        u_eq: &u_eq,
                        discrete: &model.discrete,
                        output_model: &model.output,
                        cb_inv: &model.cb_inv,
                        output: self.models.output(),
                        surface: &self.surface,
                    });
                }
                self.constrained_torque(
                    &mut stage,
                    &raw,
                    &u_eq,
                    &h,
                    &innovation,
                    s,
                    &model.output.cb,
                    integral,
                )
            }
        }
    }

    /// The constrained DITSMPC step (law/constrained.rs): the QP's first move; a joint whose
    /// first-move torque or rate bound is active keeps `F(t-1)` (anti-windup).
    #[allow(clippy::too_many_arguments)]
    fn constrained_torque(
        &self,
        qp: &mut ConstrainedDitsmpc<N>,
        raw: &SVector<f64, N>,
        u_eq: &SVector<f64, N>,
        h: &SVector<f64, N>,
        innovation: &SVector<f64, N>,
        s: &FullState<N, K>,
        cb: &SMatrix<f64, N, N>,
        integral: (&mut SVector<f64, N>, &SVector<f64, N>),
    ) -> Result<SVector<f64, N>> {
        // `raw` is finite: checked by the caller before the rolled sequence moved on.
        let prev = self.previous_torque(s);
        let (tau, freeze) = qp.solve(cb, u_eq, raw, h, innovation, &prev)?;
        let (f, f_prev) = integral;
        for i in 0..N {
            if freeze[i] {
                f[i] = f_prev[i];
            }
        }
        Ok(tau)
    }

    /// Moves the memory one step on (the estimator: `commit_estimator`, before, with the
    /// step's model); returns the step's output.
    #[inline]
    fn commit(&mut self, next: Next<N, K>) -> StepOutput<N> {
        let mem = &mut self.memory;
        mem.f_prev = next.f;
        mem.law = next.law;
        mem.steps += 1;
        mem.last_tau = Some(next.out.tau);
        next.out
    }
}

/// A law without a surface reports its output error, and a finite state can still overflow
/// `y = C s` or `y - y_r` while its torque stays finite (found by the fuzz target): such a step
/// is refused, not returned. (On the surface a non-finite `e` makes `h` non-finite, `h` enters
/// `rhs` as `h / lambda1`, and every surface law's raw torque contains `(CB)^-1 rhs`: the raw
/// torque is non-finite, which every torque limit refuses before any clamp. The `Law` trait
/// states that rule; `tests/laws.rs` checks every law.)
fn check_output<const N: usize>(e: &SVector<f64, N>) -> Result<()> {
    if e.iter().all(|x| x.is_finite()) {
        return Ok(());
    }
    Err(Error::parameter(
        "s",
        "the output error would overflow at this state",
    ))
}

/// Moves the estimator on with the step's model (`next` succeeded; nothing without a model).
#[inline(always)]
fn commit_estimator<const N: usize, const K: usize>(
    estimator: &mut AnyEstimator<N, K>,
    next: &Next<N, K>,
    model: &PreparedModel<N, K>,
) {
    if let Some((estimate, predicted)) = &next.estimate {
        estimator.commit(estimate, &next.out.tau, predicted, model);
    }
}
