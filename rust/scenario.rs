//! `Scenario`: what the closed loop runs (reference, period, duration, disturbances, plant
//! mismatch). Serde gives the JSON form the Python mirror exchanges.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use crate::error::{check_finite, check_len, check_non_negative, check_positive, Error, Result};
use crate::plant::{FullState, Plant, State};

/// `amplitude sin(omega t + phase)` (rad, rad/s, rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sinusoid {
    pub amplitude: f64,
    pub omega: f64,
    #[serde(default)]
    pub phase: f64,
}

impl Sinusoid {
    /// `(amplitude sin(omega t + phase), amplitude omega cos(omega t + phase))`: value and
    /// derivative from one argument, so that the compiler can make one `sincos` call of them
    /// (bit-identical to separate `sin` and `cos` calls).
    #[inline]
    fn value_and_derivative(&self, t: f64) -> (f64, f64) {
        let (sin, cos) = (self.omega * t + self.phase).sin_cos();
        (self.amplitude * sin, self.amplitude * self.omega * cos)
    }
}

/// The reference trajectory `q_r(t)` with its derivative.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum Reference {
    /// Per joint `offset + sum of sinusoids`, with the exact derivative.
    Sinusoids {
        #[serde(default)]
        offset: Vec<f64>,
        terms: Vec<Vec<Sinusoid>>,
    },
    /// Samples at `t = k Ts`, `k = 0..=n_steps` (at least `n_steps + 1` rows), time first.
    Sampled { q: Vec<Vec<f64>>, dq: Vec<Vec<f64>> },
    /// Point-to-point motion through via points `q[j]` (one row of joint positions each) at
    /// strictly increasing times `t[j] >= 0` (s): between two points the minimum-jerk quintic
    /// `q_j + (q_{j+1} - q_j) (10 u^3 - 15 u^4 + 6 u^5)`, `u = (t - t_j) / (t_{j+1} - t_j)`,
    /// with zero velocity and acceleration at every via point; `q[0]` before `t[0]`, the last
    /// point after the last time. Exact derivative.
    #[serde(rename = "via_points")]
    ViaPoints { q: Vec<Vec<f64>>, t: Vec<f64> },
}

/// The minimum-jerk blend `s(u) = 10 u^3 - 15 u^4 + 6 u^5` and `ds/du` on `[0, 1]`.
#[inline]
fn min_jerk(u: f64) -> (f64, f64) {
    let u2 = u * u;
    (
        u2 * u * (10.0 + u * (-15.0 + 6.0 * u)),
        u2 * (30.0 + u * (-60.0 + 30.0 * u)),
    )
}

/// A disturbance torque `amplitude sin(omega t + phase)` on one joint (N m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinusoidalDisturbance {
    pub joint: usize,
    pub amplitude: f64,
    pub omega: f64,
    #[serde(default)]
    pub phase: f64,
}

/// A disturbance torque `amplitude` on one joint from `time` on (N m, s): a load or contact
/// that starts mid-run (assumption: a step, the hardest case for a delay or low-pass estimate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepDisturbance {
    pub joint: usize,
    pub amplitude: f64,
    pub time: f64,
}

/// The true plant switching to another at `time` (s): a payload picked up, a parameter that
/// changes mid-run. `plant` is a plant's JSON document (`Plant.to_json()`) of the same kind and
/// joint count; `plant_scale` scales it too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantChange {
    pub time: f64,
    pub plant: serde_json::Value,
}

fn default_ts() -> f64 {
    0.01
}
fn default_substeps() -> usize {
    1
}
fn default_bound() -> f64 {
    1e4
}

/// Largest number of steps in one run (27.8 h at `Ts = 0.01` s). A recorded run keeps 96 bytes
/// per step and `model = "reference"` one prepared model (200 bytes) per step, so this bounds
/// a run to about 3 GB and tens of seconds; longer scenarios are refused, not started.
pub const MAX_STEPS: usize = 10_000_000;

/// Largest work of one run, in units of `steps x substeps x (reference terms + disturbances +
/// 1)` (`Scenario::work`). Measured (BENCHMARKS.md, "Work budget"): a unit costs about 31 ns on
/// one core of the reference machine in the heaviest steps (10,000 RK4 substeps), 9-13 ns with
/// 1,000 reference terms or disturbances; the controller adds at most about 1.6 us per step
/// (`model = "reference"`), which `MAX_STEPS` bounds to 16 s. So a run within the bound takes
/// at most about 35 s + 16 s of one core. A larger study is a batch of runs, which is
/// cancellable.
pub const MAX_WORK: f64 = 1e9;

/// Largest work of one batch (`monte_carlo`, one call): seeds x `Scenario::work`, at most a few
/// hours of one core.
pub const MAX_BATCH_WORK: f64 = 1e12;

/// Largest number of sinusoid terms of a reference (all joints together) and of sinusoidal
/// disturbances of a scenario.
pub const MAX_TERMS: usize = 1000;

/// Largest magnitude of a scenario's amplitudes, noise levels and divergence bound. With it
/// every sample, error and squared error of a run stays finite (`1e100^2 = 1e200`).
pub const MAX_MAGNITUDE: f64 = 1e100;

fn check_magnitude(name: &str, value: f64) -> Result<()> {
    if value.abs() <= MAX_MAGNITUDE {
        Ok(())
    } else {
        Err(Error::parameter(
            name,
            format!("magnitude {value:e} exceeds {MAX_MAGNITUDE:e}"),
        ))
    }
}

/// The estimated time of `units` work units on one core (35 ns each, about the heaviest case
/// measured), for messages.
fn duration_of(units: f64) -> String {
    let seconds = units * 35e-9;
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

/// A plant of type `P` from its JSON document (`Plant.to_json()`), which must be of the same
/// kind and joint count; `name` is the field, for errors.
fn plant_from_document<P: Plant<N, K>, const N: usize, const K: usize>(
    name: &str,
    doc: &serde_json::Value,
) -> Result<P> {
    let serde_json::Value::Object(map) = doc else {
        return Err(Error::parameter(name, "expected a JSON object"));
    };
    let kind = map
        .get("kind")
        .and_then(serde_json::Value::as_str)
        .unwrap_or("");
    let n = map
        .get("n_joints")
        .and_then(serde_json::Value::as_u64)
        .unwrap_or(0);
    if kind != P::KIND || n != N as u64 {
        return Err(Error::parameter(
            name,
            format!(
                "a {kind:?} plant with {n} joints cannot stand for the controller's {:?} plant \
                 with {N} joints (same kind, joint count and state layout needed)",
                P::KIND
            ),
        ));
    }
    let mut params = map.clone();
    params.remove("kind");
    params.remove("n_joints");
    let plant: P = serde_json::from_value(serde_json::Value::Object(params))
        .map_err(|e| Error::parameter(name, e.to_string()))?;
    plant.validate()?;
    Ok(plant)
}

/// One closed-loop experiment. Units: s, rad, N m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default)]
    pub name: String,
    pub reference: Reference,
    /// Sampling period (s); the controller's `Ts` must match.
    #[serde(rename = "Ts", default = "default_ts")]
    pub ts: f64,
    /// The plant the closed loop runs on, as its JSON document (`Plant.to_json()`), when it
    /// differs from the controller's model (same kind, joint count and state layout);
    /// `plant_scale` then scales it. `None`: the controller's own plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub true_plant: Option<serde_json::Value>,
    /// Length of the run (s); `n_steps = round(duration / Ts)`.
    pub duration: f64,
    /// `[q, q']` at `t = 0`; `None`: on the reference.
    #[serde(default)]
    pub initial_state: Option<Vec<f64>>,
    /// White torque noise `N(0, sigma^2)` per joint, held over each period (N m).
    #[serde(default)]
    pub torque_noise_sigma: f64,
    /// Sensor noise on the measured `q` (rad) and `q'` (rad/s); the plant is not affected.
    #[serde(default)]
    pub sensor_noise_q: f64,
    #[serde(default)]
    pub sensor_noise_dq: f64,
    /// A constant disturbance torque per joint (N m).
    #[serde(default)]
    pub constant_disturbance: Option<Vec<f64>>,
    #[serde(default)]
    pub sinusoidal_disturbances: Vec<SinusoidalDisturbance>,
    #[serde(default)]
    pub step_disturbances: Vec<StepDisturbance>,
    /// Viscous friction per joint in the true plant, `-b q'` (N m s/rad), evaluated at the
    /// state at the start of each period and held over it like the other disturbances.
    #[serde(default)]
    pub friction_viscous: Option<Vec<f64>>,
    /// Coulomb friction per joint in the true plant, `-c sign(q')` (N m), held the same way.
    #[serde(default)]
    pub friction_coulomb: Option<Vec<f64>>,
    /// The true plant switching to another plant mid-run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_change: Option<PlantChange>,
    /// Factors on the true plant's parameters against the controller's model (name -> factor).
    #[serde(default)]
    pub plant_scale: BTreeMap<String, f64>,
    /// `max_abs_error` counts only `t >= settling_time` (s).
    #[serde(default)]
    pub settling_time: f64,
    /// RK4 steps per sampling period for the plant.
    #[serde(default = "default_substeps")]
    pub substeps: usize,
    /// A run whose state leaves `|x| <= divergence_bound` (rad, rad/s) is stopped as diverged.
    #[serde(default = "default_bound")]
    pub divergence_bound: f64,
}

impl Reference {
    /// The reference of `paper_main`: `q_r = [sin 0.05t, cos 0.05t]` (rad).
    pub fn sin_cos() -> Self {
        let term = |phase| {
            vec![Sinusoid {
                amplitude: 1.0,
                omega: 0.05,
                phase,
            }]
        };
        Reference::Sinusoids {
            offset: vec![],
            terms: vec![term(0.0), term(std::f64::consts::FRAC_PI_2)],
        }
    }
}

impl Scenario {
    /// A scenario on `reference` with its other fields given as JSON members, e.g.
    /// `"duration": 300.0, "torque_noise_sigma": 0.025` (the rest at their defaults).
    pub fn with_reference(reference: &Reference, fields: &str) -> Result<Self> {
        let reference = serde_json::to_string(reference)
            .map_err(|e| Error::parameter("reference", e.to_string()))?;
        Self::from_json(&format!(r#"{{"reference": {reference}, {fields}}}"#))
    }

    pub fn from_json(json: &str) -> Result<Self> {
        serde_json::from_str(json).map_err(|e| Error::parameter("scenario", e.to_string()))
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }

    /// Number of control steps.
    pub fn n_steps(&self) -> usize {
        (self.duration / self.ts).round() as usize
    }

    /// The joint count the reference is written for.
    pub fn n_joints(&self) -> usize {
        match &self.reference {
            Reference::Sinusoids { terms, .. } => terms.len(),
            Reference::Sampled { q, .. } | Reference::ViaPoints { q, .. } => {
                q.first().map_or(0, |r| r.len())
            }
        }
    }

    /// Work units of one step: `substeps x (reference terms + disturbances + 1)`, where a
    /// sampled or via-point reference counts one term per joint.
    pub fn work_per_step(&self) -> f64 {
        let terms = match &self.reference {
            Reference::Sinusoids { terms, .. } => terms.iter().map(Vec::len).sum::<usize>(),
            Reference::Sampled { q, .. } | Reference::ViaPoints { q, .. } => {
                q.first().map_or(0, Vec::len)
            }
        };
        self.substeps as f64
            * (terms + self.sinusoidal_disturbances.len() + self.step_disturbances.len() + 1) as f64
    }

    /// Work units of one run: `steps x substeps x (reference terms + disturbances + 1)`.
    pub fn work(&self) -> f64 {
        self.n_steps() as f64 * self.work_per_step()
    }

    /// Checks the work of `seeds` runs against `MAX_BATCH_WORK` (each run is checked against
    /// `MAX_WORK` by `validate`).
    pub fn check_batch_work(&self, seeds: usize) -> Result<()> {
        let total = seeds as f64 * self.work();
        if total > MAX_BATCH_WORK {
            return Err(Error::parameter(
                "seeds",
                format!(
                    "{seeds} seeds x {:.3e} work units per run = {total:.3e} units (about {}) \
                     exceed the bound of {MAX_BATCH_WORK:.0e} units per call; split the study \
                     into several calls",
                    self.work(),
                    duration_of(total),
                ),
            ));
        }
        Ok(())
    }

    /// Checks every field for a plant of `n` joints and `n_states` states (`None`: the plant is
    /// not known yet, the initial state's length is not checked).
    pub fn validate(&self, n: usize, n_states: Option<usize>) -> Result<()> {
        check_positive("Ts", self.ts)?;
        check_positive("duration", self.duration)?;
        let steps = self.duration / self.ts;
        if steps.is_nan() || steps > MAX_STEPS as f64 {
            return Err(Error::parameter(
                "duration",
                format!("duration / Ts = {steps:.3e} steps exceeds the limit of {MAX_STEPS} steps per run"),
            ));
        }
        if self.n_steps() == 0 {
            return Err(Error::parameter(
                "duration",
                format!("duration / Ts = {steps:.3e} rounds to 0 steps; need at least 1"),
            ));
        }
        for (name, v) in [
            ("torque_noise_sigma", self.torque_noise_sigma),
            ("sensor_noise_q", self.sensor_noise_q),
            ("sensor_noise_dq", self.sensor_noise_dq),
            ("settling_time", self.settling_time),
        ] {
            check_non_negative(name, v)?;
        }
        for (name, v) in [
            ("torque_noise_sigma", self.torque_noise_sigma),
            ("sensor_noise_q", self.sensor_noise_q),
            ("sensor_noise_dq", self.sensor_noise_dq),
        ] {
            check_magnitude(name, v)?;
        }
        check_positive("divergence_bound", self.divergence_bound)?;
        check_magnitude("divergence_bound", self.divergence_bound)?;
        // The largest time a sample is taken at (r(t+1) of the last step), for phase arguments.
        let t_end = (self.n_steps() + 1) as f64 * self.ts;
        let argument = |name: &str, omega: f64, phase: f64| -> Result<()> {
            if (omega.abs() * t_end + phase.abs()).is_finite() {
                Ok(())
            } else {
                Err(Error::parameter(name, format!("omega t + phase overflows before t = {t_end} (omega = {omega}, phase = {phase})")))
            }
        };
        let documents = [
            ("true_plant", self.true_plant.as_ref()),
            (
                "plant_change.plant",
                self.plant_change.as_ref().map(|c| &c.plant),
            ),
        ];
        for (name, doc) in documents {
            let Some(doc) = doc else { continue };
            let joints = doc.get("n_joints").and_then(serde_json::Value::as_u64);
            if doc
                .get("kind")
                .and_then(serde_json::Value::as_str)
                .is_none()
                || joints.is_none()
            {
                return Err(Error::parameter(
                    name,
                    "expected a plant's JSON document (Plant.to_json()) with kind and n_joints",
                ));
            }
            if joints != Some(n as u64) {
                return Err(Error::shape(
                    name,
                    format!("{n} joints"),
                    format!("{} joints", joints.unwrap_or(0)),
                ));
            }
        }
        if let Some(c) = &self.plant_change {
            check_finite("plant_change.time", &[c.time])?;
            check_non_negative("plant_change.time", c.time)?;
        }
        for (name, list) in [
            ("friction_viscous", &self.friction_viscous),
            ("friction_coulomb", &self.friction_coulomb),
        ] {
            if let Some(v) = list {
                check_len(name, v, n)?;
                for &x in v {
                    check_non_negative(name, x)?;
                    check_magnitude(name, x)?;
                }
            }
        }
        for (name, factor) in &self.plant_scale {
            check_positive(&format!("plant_scale[{name}]"), *factor)?;
        }
        if self.substeps < 1 || self.substeps > 10_000 {
            return Err(Error::parameter(
                "substeps",
                format!("must lie in [1, 10000], got {}", self.substeps),
            ));
        }
        if let Reference::Sinusoids { terms, .. } = &self.reference {
            let count: usize = terms.iter().map(Vec::len).sum();
            if count > MAX_TERMS {
                return Err(Error::parameter(
                    "reference.terms",
                    format!("{count} sinusoid terms exceed the limit of {MAX_TERMS}"),
                ));
            }
        }
        if self.sinusoidal_disturbances.len() > MAX_TERMS {
            return Err(Error::parameter(
                "sinusoidal_disturbances",
                format!(
                    "{} disturbances exceed the limit of {MAX_TERMS}",
                    self.sinusoidal_disturbances.len()
                ),
            ));
        }
        let work = self.work();
        if work > MAX_WORK {
            return Err(Error::parameter(
                "scenario",
                format!(
                    "steps x substeps x (reference terms + disturbances + 1) = {} x {} x {} = \
                     {work:.3e} work units (about {}) exceed the bound of {MAX_WORK:.0e} units \
                     (about 35 s) per run; shorten the run, use fewer substeps or terms, or \
                     split it into a batch",
                    self.n_steps(),
                    self.substeps,
                    self.work_per_step() / self.substeps as f64,
                    duration_of(work),
                ),
            ));
        }
        if let Some(s) = &self.initial_state {
            if let Some(n_states) = n_states {
                check_len("initial_state", s, n_states)?;
            }
            check_finite("initial_state", s)?;
            if let Some(x) = s.iter().find(|x| x.abs() > self.divergence_bound) {
                return Err(Error::parameter(
                    "initial_state",
                    format!(
                        "{x} lies outside divergence_bound = {}",
                        self.divergence_bound
                    ),
                ));
            }
        }
        let mut disturbance = vec![0.0; n];
        if let Some(d) = &self.constant_disturbance {
            check_len("constant_disturbance", d, n)?;
            check_finite("constant_disturbance", d)?;
            disturbance
                .iter_mut()
                .zip(d)
                .for_each(|(sum, x)| *sum += x.abs());
        }
        for d in &self.sinusoidal_disturbances {
            if d.joint >= n {
                return Err(Error::parameter(
                    "sinusoidal_disturbances",
                    format!("joint {} out of range 0..{n}", d.joint),
                ));
            }
            check_finite("sinusoidal_disturbances", &[d.amplitude, d.omega, d.phase])?;
            argument("sinusoidal_disturbances", d.omega, d.phase)?;
            disturbance[d.joint] += d.amplitude.abs();
        }
        if self.step_disturbances.len() > MAX_TERMS {
            return Err(Error::parameter(
                "step_disturbances",
                format!(
                    "{} disturbances exceed the limit of {MAX_TERMS}",
                    self.step_disturbances.len()
                ),
            ));
        }
        for d in &self.step_disturbances {
            if d.joint >= n {
                return Err(Error::parameter(
                    "step_disturbances",
                    format!("joint {} out of range 0..{n}", d.joint),
                ));
            }
            check_finite("step_disturbances", &[d.amplitude, d.time])?;
            check_non_negative("step_disturbances.time", d.time)?;
            disturbance[d.joint] += d.amplitude.abs();
        }
        for sum in disturbance {
            check_magnitude(
                "constant_disturbance + sinusoidal_disturbances + step_disturbances (sum of |amplitudes|)",
                sum,
            )?;
        }
        match &self.reference {
            Reference::Sinusoids { offset, terms } => {
                if terms.len() != n {
                    return Err(Error::shape(
                        "reference.terms",
                        format!("{n} joints"),
                        format!("{} joints", terms.len()),
                    ));
                }
                if !offset.is_empty() {
                    check_len("reference.offset", offset, n)?;
                    check_finite("reference.offset", offset)?;
                }
                for (i, joint) in terms.iter().enumerate() {
                    let (mut size, mut rate) = (offset.get(i).map_or(0.0, |o| o.abs()), 0.0);
                    for s in joint {
                        check_finite("reference.terms", &[s.amplitude, s.omega, s.phase])?;
                        argument("reference.terms", s.omega, s.phase)?;
                        size += s.amplitude.abs();
                        rate += (s.amplitude * s.omega).abs();
                    }
                    check_magnitude("reference.terms (|offset| + sum of |amplitude|)", size)?;
                    check_magnitude("reference.terms (sum of |amplitude omega|)", rate)?;
                }
            }
            Reference::Sampled { q, dq } => {
                let need = self.n_steps() + 1;
                for (name, rows) in [("reference.q", q), ("reference.dq", dq)] {
                    if rows.len() < need {
                        return Err(Error::shape(
                            name,
                            format!("at least ({need}, {n}) (n_steps + 1 rows)"),
                            format!("({}, ...)", rows.len()),
                        ));
                    }
                    for row in rows {
                        check_len(name, row, n)?;
                        check_finite(name, row)?;
                        row.iter().try_for_each(|x| check_magnitude(name, *x))?;
                    }
                }
            }
            Reference::ViaPoints { q, t } => {
                if q.is_empty() || q.len() != t.len() {
                    return Err(Error::shape(
                        "reference.q",
                        format!("one row per via time ({} times, at least 1)", t.len()),
                        format!("{} rows", q.len()),
                    ));
                }
                check_finite("reference.t", t)?;
                if t[0] < 0.0 || t.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(Error::parameter(
                        "reference.t",
                        "via times must be >= 0 and strictly increasing",
                    ));
                }
                t.iter()
                    .try_for_each(|x| check_magnitude("reference.t", *x))?;
                for row in q {
                    check_len("reference.q", row, n)?;
                    check_finite("reference.q", row)?;
                    row.iter()
                        .try_for_each(|x| check_magnitude("reference.q", *x))?;
                }
                // The velocity peaks at 15/8 |dq| / dt: keep it finite.
                for (w, pair) in t.windows(2).zip(q.windows(2)) {
                    let dt = w[1] - w[0];
                    for (a, b) in pair[0].iter().zip(&pair[1]) {
                        check_magnitude("reference (via point velocity)", 1.875 * (b - a) / dt)?;
                    }
                }
            }
        }
        Ok(())
    }

    /// `[q_r, q_r']` at step `k` (`t = k Ts`).
    #[inline]
    pub fn reference_at<const N: usize>(&self, k: usize) -> State<N> {
        let mut r = State::<N>::new(SVector::zeros(), SVector::zeros());
        self.reference_into(k, r.q.as_mut_slice(), r.dq.as_mut_slice());
        r
    }

    /// `q_r` and `q_r'` at step `k` written into `q` and `dq` (one entry per joint).
    #[inline]
    pub fn reference_into(&self, k: usize, q: &mut [f64], dq: &mut [f64]) {
        let t = k as f64 * self.ts;
        match &self.reference {
            Reference::Sinusoids { offset, terms } => {
                for (i, joint) in terms.iter().take(q.len()).enumerate() {
                    // Sums in term order from -0.0, as `Iterator::sum` adds: the same bits.
                    let (mut qi, mut dqi) = (-0.0, -0.0);
                    for s in joint {
                        let (v, d) = s.value_and_derivative(t);
                        qi += v;
                        dqi += d;
                    }
                    q[i] = offset.get(i).copied().unwrap_or(0.0) + qi;
                    dq[i] = dqi;
                }
            }
            Reference::Sampled { q: qs, dq: dqs } => {
                q.copy_from_slice(&qs[k][..q.len()]);
                dq.copy_from_slice(&dqs[k][..dq.len()]);
            }
            Reference::ViaPoints { q: qs, t: ts } => {
                // Segment j: t_j <= t < t_{j+1}; before the first or after the last: at rest.
                let j = ts.partition_point(|&tj| tj <= t);
                if j == 0 || j >= ts.len() {
                    let row = if j == 0 { &qs[0] } else { &qs[qs.len() - 1] };
                    q.copy_from_slice(&row[..q.len()]);
                    dq.iter_mut().for_each(|v| *v = 0.0);
                } else {
                    let (t0, t1) = (ts[j - 1], ts[j]);
                    let h = t1 - t0;
                    let (s, ds) = min_jerk((t - t0) / h);
                    let (a, b) = (&qs[j - 1], &qs[j]);
                    for i in 0..q.len() {
                        let delta = b[i] - a[i];
                        q[i] = a[i] + delta * s;
                        dq[i] = delta * ds / h;
                    }
                }
            }
        }
    }

    /// The true plant of a run for a controller on plant type `P` (`None`: the controller's
    /// own). It must be of the same kind and joint count.
    pub fn true_plant<P: Plant<N, K>, const N: usize, const K: usize>(&self) -> Result<Option<P>> {
        self.true_plant
            .as_ref()
            .map(|doc| plant_from_document::<P, N, K>("true_plant", doc))
            .transpose()
    }

    /// The deterministic part of the disturbance at step `k` (N m).
    pub fn deterministic_disturbance<const N: usize>(&self, k: usize) -> SVector<f64, N> {
        let t = k as f64 * self.ts;
        let mut d = self
            .constant_disturbance
            .as_ref()
            .map_or(SVector::zeros(), |c| SVector::from_column_slice(c));
        for s in &self.sinusoidal_disturbances {
            d[s.joint] += s.amplitude * (s.omega * t + s.phase).sin();
        }
        for s in &self.step_disturbances {
            if t >= s.time {
                d[s.joint] += s.amplitude;
            }
        }
        d
    }

    /// The friction coefficients `(viscous, coulomb)` per joint, `None` without friction.
    pub fn friction<const N: usize>(&self) -> Option<(SVector<f64, N>, SVector<f64, N>)> {
        let vector = |v: &Option<Vec<f64>>| {
            v.as_ref()
                .map_or(SVector::zeros(), |v| SVector::from_column_slice(v))
        };
        (self.friction_viscous.is_some() || self.friction_coulomb.is_some()).then(|| {
            (
                vector(&self.friction_viscous),
                vector(&self.friction_coulomb),
            )
        })
    }

    /// The friction torque `-b q' - c sign(q')` at joint velocity `dq` (N m).
    pub fn friction_torque<const N: usize>(
        (b, c): &(SVector<f64, N>, SVector<f64, N>),
        dq: &SVector<f64, N>,
    ) -> SVector<f64, N> {
        -(b.component_mul(dq) + c.component_mul(&dq.map(crate::control::law::sign)))
    }

    /// The plant the loop switches to and the first step that runs on it (`k Ts >= time`),
    /// scaled by `plant_scale`; `None` without a change.
    pub fn plant_after<P: Plant<N, K>, const N: usize, const K: usize>(
        &self,
    ) -> Result<Option<(usize, P)>> {
        let Some(change) = &self.plant_change else {
            return Ok(None);
        };
        let plant = plant_from_document::<P, N, K>("plant_change.plant", &change.plant)?
            .scaled(&self.plant_scale)?;
        let first = (0..=self.n_steps())
            .find(|&k| k as f64 * self.ts >= change.time)
            .unwrap_or(usize::MAX);
        Ok(Some((first, plant)))
    }

    /// The initial state of `plant` (following the reference unless given).
    pub fn initial<P: Plant<N, K>, const N: usize, const K: usize>(
        &self,
        plant: &P,
    ) -> FullState<N, K> {
        match &self.initial_state {
            Some(s) => FullState::from_column_slice(s),
            None => plant.reference_state(&self.reference_at(0)),
        }
    }
}
