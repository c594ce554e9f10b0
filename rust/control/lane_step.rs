//! One controller step for several seeds at once, one seed per lane (issue 18, item 3).
//!
//! The seeds of a Monte Carlo batch share the controller, the reference and, with a fixed
//! model or `model = "reference"`, the step's prepared model; only the state and the memory
//! differ. [`LanePlan::step`] is `Controller::step_with_model` for every lane of a [`Lane`]
//! type: the same operations in the same order on each lane (the module comment of
//! `lanes`), so lane `k` is the bits of the scalar step of seed `k` (the tests compare them on
//! every path). The branches of the step are lane masks: the torque limit and its
//! anti-windup, and the step's refusal (a non-finite state, torque, integral or prediction),
//! which here marks the lane as failed and leaves its memory as it was, without touching its
//! neighbours.
//!
//! Covered: the output `y = q + kappa q'`, the laws with a lane form (`Law::HAS_LANES`:
//! DITSMC, ADITSMC, DITSMPC on the sliding surface, with the delay estimate (`d_init` a
//! constant, not `"model"`) and a model fixed or along the reference, one for every lane; the
//! computed-torque law, which uses no model, through the controller's plant's
//! `LaneArm::inverse_dynamics_lanes`), `tau_max` clipping, the surface's `pow` from
//! [`SurfacePow`](crate::lanes::SurfacePow) (the lane kernel's, as on the scalar path).
//! Anything else (`model = "measured"`, another output matrix or estimator, `dtau_max`, the
//! constrained QP, a law without a lane form or with a memory of its own) has no plan
//! ([`Controller::lane_plan`] is `None`): such a batch keeps the scalar path. A non-finite
//! reference, a model prepared for another law or none for a law that uses one refuses every
//! lane, as the scalar step refuses it.

use std::marker::PhantomData;

use nalgebra::SVector;

use super::config::{DInit, ModelMode, SharedConfig};
use super::controller::Memory;
use super::estimator::EstimatorKind;
use super::law::{mat_vec_lanes, AnyLaw, LaneInput};
use super::surface::SurfaceParams;
use crate::lanes::{self, Lane, SurfacePow};
use crate::linear::{OutputMap, PreparedModel};
use crate::plant::{LaneArm, State};

/// What every lane's step shares: the controller's law and parameters.
#[derive(Debug, Clone)]
pub struct LanePlan<'a, const N: usize, const K: usize> {
    law: &'a AnyLaw<N>,
    /// Whether the law steps on a model (the surface, the estimate); without one, `h` is the
    /// output error and the memory does not move (`Controller::advance_without_model`).
    uses_model: bool,
    surface: SurfaceParams,
    lambda1: f64,
    lambda2: f64,
    kappa: f64,
    position: usize,
    velocity: usize,
    tau_max: SVector<f64, N>,
    /// The controller's memory the lanes start from: `F`, the delay estimate `C D`, the
    /// model's last prediction.
    start: (SVector<f64, N>, SVector<f64, N>, Option<SVector<f64, N>>),
    /// The state blocks are `K` (`position`, `velocity` index them).
    blocks: PhantomData<[(); K]>,
}

/// The memory of every lane's controller: the part the covered step's results depend on (the
/// scalar memory's `steps`, `last_tau` and the delay estimate's `previous` are not kept).
#[derive(Debug, Clone, Copy)]
pub struct LaneMemory<L: Lane, const N: usize> {
    /// `F(t-1)` (eq. 11).
    pub f_prev: [L; N],
    /// The delay estimate `C D` the last step used (`d_init` before the first step).
    pub current: [L; N],
    /// The output the last step's model predicted for this step, in the lanes of
    /// `has_prediction` (the others have taken no step: a lane whose first step failed).
    pub predicted: [L; N],
    pub has_prediction: L::Mask,
}

/// One step of every lane: `StepOutput`'s vectors, and the lanes whose step was refused
/// (their torque is not a result and their memory did not move).
#[derive(Debug, Clone, Copy)]
pub struct LaneOutput<L: Lane, const N: usize> {
    pub tau: [L; N],
    pub h: [L; N],
    pub e: [L; N],
    pub failed: L::Mask,
}

#[inline(always)]
fn splat<L: Lane, const N: usize>(v: &SVector<f64, N>) -> [L; N] {
    lanes::each(|i| L::splat(v[i]))
}

/// `old` in the lanes of `failed`, else `new` (the commit of a step) (a function, not a closure: lane code stays
/// inside its vector entry, `lanes::each`).
#[inline(always)]
fn unless_failed<L: Lane, const N: usize>(failed: L::Mask, old: &[L; N], new: &[L; N]) -> [L; N] {
    lanes::each(|i| L::select(failed, old[i], new[i]))
}

/// Every lane `ok`.
#[inline(always)]
fn mask<L: Lane>(ok: bool) -> L::Mask {
    L::splat(f64::from(u8::from(ok))).gt(L::splat(0.0))
}

impl<'a, const N: usize, const K: usize> LanePlan<'a, N, K> {
    /// The plan of a controller with these parts (`Controller::lane_plan`); `None` when its
    /// configuration is not covered (module comment). `plain` is the controller's own part
    /// of the test: no extra limits, no `d_init = "model"` step to come.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        law: &'a AnyLaw<N>,
        uses_model: bool,
        surface: SurfaceParams,
        shared: &SharedConfig,
        output: &OutputMap<N, K>,
        tau_max: SVector<f64, N>,
        plain: bool,
        memory: &Memory<N, K>,
    ) -> Option<Self> {
        // `measured` linearizes each seed at its own state: no model for the whole batch.
        let model_covered = shared.model != ModelMode::Measured
            && shared.estimator == EstimatorKind::Delay
            && !matches!(shared.d_init, Some(DInit::Model));
        let covered = plain && law.has_lanes() && (model_covered || !uses_model);
        let OutputMap::Lead {
            kappa,
            position,
            velocity,
        } = *output
        else {
            return None;
        };
        covered.then(|| LanePlan {
            law,
            uses_model,
            surface,
            lambda1: shared.lambda1,
            lambda2: shared.lambda2,
            kappa,
            position,
            velocity,
            tau_max,
            start: (
                memory.f_prev,
                memory.estimator.current(),
                memory.estimator.predicted(),
            ),
            blocks: PhantomData,
        })
    }
}

impl<const N: usize, const K: usize> LanePlan<'_, N, K> {
    /// Whether the law steps on a model ([`step`](Self::step) needs one).
    pub fn uses_model(&self) -> bool {
        self.uses_model
    }

    /// Every lane's memory as the controller's is now.
    pub fn memory<L: Lane>(&self) -> LaneMemory<L, N> {
        let (f_prev, current, predicted) = &self.start;
        LaneMemory {
            f_prev: splat(f_prev),
            current: splat(current),
            predicted: splat(&predicted.unwrap_or_else(SVector::zeros)),
            has_prediction: mask::<L>(predicted.is_some()),
        }
    }

    /// `y = q + kappa q'` of every lane of `s` (`s[j]` the state block `j`).
    #[inline(always)]
    pub(crate) fn measure<L: Lane>(&self, s: &[[L; N]; K]) -> [L; N] {
        let kappa = L::splat(self.kappa);
        // The blocks are picked once (indexing `s` inside the closure kept it out of line:
        // about 110 instructions a call, callgrind, session 17).
        let (q, dq) = (&s[self.position], &s[self.velocity]);
        lanes::each(|i| q[i] + dq[i] * kappa)
    }

    /// `y_r = q_r + kappa q_r'`, the same for every lane.
    #[inline(always)]
    fn reference<L: Lane>(&self, r: &State<N>) -> [L; N] {
        splat(&(r.q + r.dq * self.kappa))
    }

    /// `Controller::step_with_model` (for a law without a model, `Controller::step`) of every
    /// lane: the state `s` (block `j` of lane `k` is `s[j]` in lane `k`), the reference
    /// samples `r`, `r_next`, the `model` all lanes share and the controller's plant `arm`.
    /// The memory of the lanes that did not fail moves on.
    #[inline(always)]
    pub fn step<L: Lane, A: LaneArm<N>>(
        &self,
        arm: &A,
        model: Option<&PreparedModel<N, K>>,
        s: &[[L; N]; K],
        r: &State<N>,
        r_next: &State<N>,
        mem: &mut LaneMemory<L, N>,
    ) -> LaneOutput<L, N> {
        // A lane with a non-finite state is refused, and every lane for a non-finite
        // reference. The scalar step does not test its inputs, but refuses the same steps: a
        // non-finite entry reaches `rhs` and so every joint's raw torque (`(CB)^-1 rhs`), or,
        // without a model, the output error it checks.
        let mut finite = mask::<L>(r.is_finite() && r_next.is_finite());
        for block in s {
            for v in block {
                finite = finite & v.is_finite();
            }
        }
        if !self.uses_model {
            return self.step_without_model(arm, s, r, r_next, finite);
        }
        let Some(model) = model else {
            // A law on a model without one: every lane refused (`AnyLaw::torque`).
            let nan = [L::splat(f64::NAN); N];
            return LaneOutput {
                tau: nan,
                h: nan,
                e: nan,
                failed: mask::<L>(true),
            };
        };
        let m = &model.output;
        let y = self.measure(s);
        let (y_r, y_r_next) = (self.reference::<L>(r), self.reference::<L>(r_next));
        // The delay estimate (estimator/delay.rs, `update`).
        let cd: [L; N] = lanes::each(|i| {
            L::select(mem.has_prediction, y[i] - mem.predicted[i], mem.current[i])
        });
        let innovation: [L; N] = lanes::each(|i| cd[i] - mem.current[i]);
        let e: [L; N] = lanes::each(|i| y[i] - y_r[i]);
        let h = self.surface.surface_lanes(&e, &mem.f_prev);
        let mut f = self
            .surface
            .integrate_lanes::<L, SurfacePow, N>(&e, &mem.f_prev);
        // Eq. 16's right-hand side, in the order of `Controller::advance`.
        let (lambda1, ratio) = (
            L::splat(self.lambda1),
            L::splat(self.lambda2 / self.lambda1),
        );
        let mut rhs: [L; N] = lanes::each(|i| h[i] / lambda1 - f[i] * ratio + y_r_next[i]);
        for (ca, block) in m.ca.iter().zip(s) {
            let free = mat_vec_lanes(ca, block);
            rhs = lanes::each(|i| rhs[i] - free[i]);
        }
        let rhs: [L; N] = lanes::each(|i| rhs[i] - cd[i]);
        let input = LaneInput {
            h,
            rhs,
            innovation,
            cb_inv: &model.cb_inv,
            q: s[self.position],
            dq: s[self.velocity],
            r,
            r_next,
        };
        let raw = self
            .law
            .torque_lanes(&input, Some(&model.law), arm)
            .unwrap_or([L::splat(f64::NAN); N]);
        // The torque limit (`Controller::limit`): a clipped joint keeps `F(t-1)`.
        let mut tau = raw;
        for i in 0..N {
            finite = finite & raw[i].is_finite();
            let bound = L::splat(self.tau_max[i]);
            let over = raw[i].abs().gt(bound);
            tau[i] = L::select(over, bound.copysign(raw[i]), raw[i]);
            f[i] = L::select(over, mem.f_prev[i], f[i]);
        }
        // `C A s + C B u` (`OutputModel::predict`).
        let mut predicted = mat_vec_lanes(&m.ca[0], &s[0]);
        // Slices rather than `skip(1)`, whose `nth` stayed out of line.
        for (ca, block) in m.ca[1..].iter().zip(&s[1..]) {
            let free = mat_vec_lanes(ca, block);
            predicted = lanes::each(|i| predicted[i] + free[i]);
        }
        let pushed = mat_vec_lanes(&m.cb, &tau);
        let predicted: [L; N] = lanes::each(|i| predicted[i] + pushed[i]);
        for i in 0..N {
            finite = finite & f[i].is_finite() & predicted[i].is_finite();
        }
        let failed = !finite;
        // The commit, lane by lane: a failed lane keeps its memory.
        *mem = LaneMemory {
            f_prev: unless_failed(failed, &mem.f_prev, &f),
            current: unless_failed(failed, &mem.current, &cd),
            predicted: unless_failed(failed, &mem.predicted, &predicted),
            has_prediction: mem.has_prediction | finite,
        };
        LaneOutput { tau, h, e, failed }
    }

    /// `Controller::advance_without_model` of every lane: `h` is the output error, the raw
    /// torque is clipped to `tau_max` (no integral to hold) and the memory does not move. A
    /// lane is refused where the torque or the output error is not finite (`finite` the
    /// lanes whose inputs are).
    #[inline(always)]
    fn step_without_model<L: Lane, A: LaneArm<N>>(
        &self,
        arm: &A,
        s: &[[L; N]; K],
        r: &State<N>,
        r_next: &State<N>,
        mut finite: L::Mask,
    ) -> LaneOutput<L, N> {
        let y = self.measure(s);
        let y_r = self.reference::<L>(r);
        let e: [L; N] = lanes::each(|i| y[i] - y_r[i]);
        let zero = [L::splat(0.0); N];
        let cb_inv = nalgebra::SMatrix::zeros();
        let input = LaneInput {
            h: e,
            rhs: zero,
            innovation: zero,
            cb_inv: &cb_inv,
            q: s[self.position],
            dq: s[self.velocity],
            r,
            r_next,
        };
        let raw = self
            .law
            .torque_lanes(&input, None, arm)
            .unwrap_or([L::splat(f64::NAN); N]);
        let mut tau = raw;
        for i in 0..N {
            finite = finite & raw[i].is_finite() & e[i].is_finite();
            let bound = L::splat(self.tau_max[i]);
            let over = raw[i].abs().gt(bound);
            tau[i] = L::select(over, bound.copysign(raw[i]), raw[i]);
        }
        LaneOutput {
            tau,
            h: e,
            e,
            failed: !finite,
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Matrix2, Vector2};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use serde_json::Value;

    use crate::config::{ControllerConfig, Method};
    use crate::lanes::testing::vector_paths_here;
    use crate::lanes::{run_on, Lane, LaneMask, LaneTask, Path};
    use crate::plant::{Arm2, State};
    use crate::{Controller, PreparedModel};

    /// One step's inputs: the reference samples, the model (none for a law without one),
    /// each seed's state `[q, q']`.
    struct Step {
        r: State<2>,
        r_next: State<2>,
        model: Option<PreparedModel<2, 2>>,
        states: Vec<Matrix2<f64>>,
    }

    /// `Controller::step_with_model`, or `Controller::step` for a law without a model.
    fn scalar_step(
        c: &mut Controller<Arm2, 2>,
        s: &Matrix2<f64>,
        st: &Step,
    ) -> crate::Result<crate::StepOutput<2>> {
        match &st.model {
            Some(m) => c.step_with_model(s, &st.r, &st.r_next, m),
            None => c.step(s, &st.r, &st.r_next),
        }
    }

    /// Per step, per seed: the bits of `(tau, h, e)`, or `None` for a refused step.
    type Results = Vec<Vec<Option<[u64; 6]>>>;

    fn bits(tau: [f64; 2], h: [f64; 2], e: [f64; 2]) -> [u64; 6] {
        [tau[0], tau[1], h[0], h[1], e[0], e[1]].map(f64::to_bits)
    }

    fn reference(t: f64) -> State<2> {
        State {
            q: Vector2::new(t.sin(), 1.0 + 0.5 * t.cos()),
            dq: Vector2::new(t.cos(), -0.5 * t.sin()),
        }
    }

    /// `steps` steps of `seeds` seeds near the reference; at `(seed, step)` in `bad`, a state
    /// that overflows the step, one with a NaN, one with an infinity (normal states before and
    /// after); the reference is NaN at the step after `bad_reference`.
    fn inputs(
        c: &Controller<Arm2, 2>,
        seeds: usize,
        steps: usize,
        bad: [(usize, usize); 3],
        bad_reference: usize,
    ) -> Vec<Step> {
        let mut rng = ChaCha8Rng::seed_from_u64(18);
        let ts = c.config().shared.ts;
        (0..steps)
            .map(|k| {
                let (r, mut r_next) = (reference(k as f64 * ts), reference((k + 1) as f64 * ts));
                if k == bad_reference {
                    r_next.dq[1] = f64::NAN;
                }
                let model = c
                    .config()
                    .law
                    .method()
                    .uses_model()
                    .then(|| c.reference_model(&r.q).expect("a model at the reference"));
                let states = (0..seeds)
                    .map(|j| {
                        if (j, k) == bad[0] {
                            return Matrix2::new(f64::MAX, -f64::MAX, f64::MAX, f64::MAX);
                        }
                        if (j, k) == bad[1] {
                            return Matrix2::new(0.1, f64::NAN, 0.2, 0.3);
                        }
                        if (j, k) == bad[2] {
                            return Matrix2::new(0.1, 0.2, 0.3, f64::NEG_INFINITY);
                        }
                        // Some seeds far off (clipped by a `tau_max`, where one is set).
                        let spread = if j % 3 == 0 { 2.0 } else { 0.05 };
                        Matrix2::from_fn(|i, b| {
                            let centre = if b == 0 { r.q[i] } else { r.dq[i] };
                            centre + spread * rng.random_range(-1.0..1.0)
                        })
                    })
                    .collect();
                Step {
                    r,
                    r_next,
                    model,
                    states,
                }
            })
            .collect()
    }

    /// Every seed's controller on its own: `Controller::step_with_model`.
    fn scalar(c: &Controller<Arm2, 2>, steps: &[Step]) -> Results {
        let mut seeds: Vec<Controller<Arm2, 2>> = vec![c.clone(); steps[0].states.len()];
        steps
            .iter()
            .map(|st| {
                seeds
                    .iter_mut()
                    .zip(&st.states)
                    .map(|(c, s)| {
                        scalar_step(c, s, st)
                            .ok()
                            .map(|o| bits(o.tau.into(), o.h.into(), o.e.into()))
                    })
                    .collect()
            })
            .collect()
    }

    struct Lanes<'a> {
        c: &'a Controller<Arm2, 2>,
        steps: &'a [Step],
    }

    impl LaneTask for Lanes<'_> {
        type Output = Results;
        #[inline(always)]
        fn run<L: Lane>(self) -> Results {
            let plan = self.c.lane_plan().expect("a covered configuration");
            let seeds = self.steps[0].states.len();
            let mut out: Results = vec![Vec::new(); self.steps.len()];
            for first in (0..seeds).step_by(L::LANES) {
                let mut mem = plan.memory::<L>();
                for (st, row) in self.steps.iter().zip(out.iter_mut()) {
                    // Lane `k` is seed `first + k`; lanes past the last seed repeat it.
                    let entry = |b: usize, i: usize| {
                        let mut a = L::splat(0.0).to_array();
                        for (k, v) in a.as_mut().iter_mut().enumerate() {
                            *v = st.states[(first + k).min(seeds - 1)][(i, b)];
                        }
                        L::from_array(a)
                    };
                    let s = [[entry(0, 0), entry(0, 1)], [entry(1, 0), entry(1, 1)]];
                    let (arm, model) = (self.c.plant(), st.model.as_ref());
                    let o = plan.step(arm, model, &s, &st.r, &st.r_next, &mut mem);
                    let lane = |v: &[L; 2], k: usize| v.map(|x| x.to_array().as_ref()[k]);
                    let failed = o.failed.bitmask();
                    for k in 0..L::LANES.min(seeds - first) {
                        row.push(
                            (failed & (1 << k) == 0)
                                .then(|| bits(lane(&o.tau, k), lane(&o.h, k), lane(&o.e, k))),
                        );
                    }
                }
            }
            out
        }
    }

    /// Every lane of every path is its seed's scalar step, bit for bit, for each covered law
    /// and both presets, with and without a torque limit that clips, from a fresh controller
    /// and from one that has stepped (`f_init`, `d_init` values, a prediction in its memory).
    /// A seed whose step overflows or whose state is not finite is refused in its lane alone,
    /// and its later steps (its memory left as it was, as the scalar controller's) still agree;
    /// a NaN reference refuses every lane.
    #[test]
    fn every_lane_is_its_seeds_scalar_step_bit_for_bit() {
        let set = |key: &str, value: Value| (key.to_string(), value);
        let mut configs = Vec::new();
        for method in [
            Method::Ditsmc,
            Method::Aditsmc,
            Method::Ditsmpc,
            Method::Ctc,
        ] {
            configs.push(ControllerConfig::stable(method));
            configs.push(ControllerConfig::paper(method));
            let limited = [set("tau_max", serde_json::json!([3.0, 1.5]))];
            configs.push(
                ControllerConfig::stable(method)
                    .with_overrides(&limited)
                    .unwrap(),
            );
        }
        let reaching = [
            set("switching", Value::String("reaching".into())),
            set("f_init", serde_json::json!([0.01, -0.02])),
            set("d_init", serde_json::json!([0.3, -0.1])),
        ];
        configs.push(
            ControllerConfig::stable(Method::Ditsmc)
                .with_overrides(&reaching)
                .unwrap(),
        );
        let paths: Vec<Path> = [Path::Scalar]
            .into_iter()
            .chain(vector_paths_here("lane step"))
            .collect();
        let mut clipped = 0;
        for (config, warm) in configs.iter().flat_map(|c| [(c, false), (c, true)]) {
            let mut c = Controller::new(Arm2::default(), config.clone()).unwrap();
            if warm {
                // Three steps first: the plan starts from a memory with a prediction in it.
                for st in &inputs(&c, 1, 3, [(9, 9); 3], 99) {
                    scalar_step(&mut c, &st.states[0], st).unwrap();
                }
            }
            let steps = inputs(&c, 11, 60, [(4, 23), (9, 0), (2, 31)], 40);
            let expected = scalar(&c, &steps);
            assert!(
                expected[23][4].is_none() && expected[0][9].is_none() && expected[31][2].is_none(),
                "bad states refused"
            );
            assert!(
                expected[40].iter().all(Option::is_none),
                "a NaN reference refuses all"
            );
            assert!(expected.iter().flatten().filter(|r| r.is_some()).count() > 600);
            if let Some(limit) = config.shared.tau_max.as_ref() {
                clipped += expected
                    .iter()
                    .flatten()
                    .flatten()
                    .filter(|b| (0..2).any(|i| f64::from_bits(b[i]).abs() == limit[i]))
                    .count();
            }
            for &path in &paths {
                let got = run_on(
                    path,
                    Lanes {
                        c: &c,
                        steps: &steps,
                    },
                );
                assert_eq!(
                    got,
                    expected,
                    "{:?} on {}",
                    config.law.method(),
                    path.name()
                );
            }
        }
        assert!(clipped > 100, "the torque limit clipped {clipped} steps");
    }

    /// Configurations the lane step does not cover have no plan.
    #[test]
    fn uncovered_configurations_have_no_plan() {
        let with = |method: Method, key: &str, value: Value| {
            let config = ControllerConfig::stable(method)
                .with_overrides(&[(key.to_string(), value)])
                .unwrap();
            Controller::new(Arm2::default(), config).unwrap()
        };
        assert!(
            Controller::new(Arm2::default(), ControllerConfig::stable(Method::Ditsmpc))
                .unwrap()
                .lane_plan()
                .is_some()
        );
        assert!(with(
            Method::Ditsmc,
            "estimator",
            Value::String("kalman_state".into())
        )
        .lane_plan()
        .is_none());
        assert!(
            with(Method::Ditsmc, "d_init", Value::String("model".into()))
                .lane_plan()
                .is_none()
        );
        assert!(
            with(Method::Ditsmc, "dtau_max", serde_json::json!([1.0, 1.0]))
                .lane_plan()
                .is_none()
        );
        assert!(
            Controller::new(Arm2::default(), ControllerConfig::stable(Method::Ctc))
                .unwrap()
                .lane_plan()
                .is_some()
        );
        assert!(with(Method::Ctc, "dtau_max", serde_json::json!([1.0, 1.0]))
            .lane_plan()
            .is_none());
    }
}
