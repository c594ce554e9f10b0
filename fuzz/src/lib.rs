//! Fuzz targets of the ditsmpc core, shared by cargo-fuzz (`fuzz_targets/*.rs`) and by the
//! proptest runs of the main crate (`tests/fuzz_targets.rs`, `scripts/fuzz.sh`), which include
//! this file with `#[path]`: it uses only the public API and the main crate's dependencies.
//!
//! Each target takes raw bytes, decodes a hostile input from them (a configuration, plant,
//! states, a scenario; every real number either raw bits, a special value such as NaN,
//! infinity, 1e308 or 5e-324, or an ordinary value near a typical one) and checks the
//! contract: the core answers with a value or an `Error`, never a panic or a hang, and
//!
//! - a successful `Controller::step` returns a finite torque and leaves a finite memory one
//!   step on; a failing one leaves the controller exactly as it was;
//! - `reset` gives back the memory of a fresh controller; a serde round trip gives back the
//!   same controller;
//! - a closed-loop run has consistent lengths, finite time series, `success` exactly when every
//!   step ran, and the same result when run again or as a `monte_carlo` row.

use ditsmpc::config::{
    ControllerConfig, LawConfig, LinearizationTorque, Method, ModelMode, Switching,
};
use ditsmpc::control::law::PerJoint;
use ditsmpc::control::restore::Document;
use ditsmpc::metrics::Metrics;
use ditsmpc::monte_carlo::{monte_carlo, BatchControl};
use ditsmpc::scenario::{Reference, Scenario, Sinusoid, SinusoidalDisturbance};
use ditsmpc::{simulate, zoh, Arm2, Controller, State};
use nalgebra::{DMatrix, SVector, Vector2};
use std::collections::BTreeMap;

/// Values that break careless numerics.
const SPECIAL: [f64; 16] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    -f64::MAX,
    f64::MIN_POSITIVE,
    5e-324,
    1e-300,
    1e300,
    1e-9,
    1e9,
    f64::EPSILON,
];

/// A reader of fuzzer bytes; past the end it reads zeros (so every input decodes).
pub struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Bytes<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        Self { data, pos: 0 }
    }

    pub fn byte(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }

    pub fn u64(&mut self) -> u64 {
        (0..8).fold(0u64, |acc, _| (acc << 8) | u64::from(self.byte()))
    }

    /// True with probability about `1 / n`.
    pub fn one_in(&mut self, n: u8) -> bool {
        self.byte().is_multiple_of(n)
    }

    /// A real number: mostly near `typical` (within a factor of about 3, either sign now and
    /// then), sometimes a special value or arbitrary bits (NaN payloads, subnormals, 1e+300).
    pub fn real(&mut self, typical: f64) -> f64 {
        match self.byte() % 16 {
            0 => f64::from_bits(self.u64()),
            1 | 2 => SPECIAL[usize::from(self.byte()) % SPECIAL.len()],
            3 => -typical * (1.0 + f64::from(self.byte()) / 64.0),
            _ => typical * (0.25 + f64::from(self.byte()) / 96.0),
        }
    }

    /// A real number near `typical`, hostile (as `real`) once in 48 draws: for inputs with
    /// many fields, so that most cases get past validation with one or two hostile values.
    pub fn mild(&mut self, typical: f64) -> f64 {
        if self.one_in(48) {
            self.real(typical)
        } else {
            typical * (0.25 + f64::from(self.byte()) / 96.0)
        }
    }

    /// A count: mostly in `lo..=hi`, sometimes 0, 1, a huge value or `usize::MAX`.
    pub fn count(&mut self, lo: usize, hi: usize) -> usize {
        match self.byte() % 16 {
            0 => [0, 1, 1001, 10_001, usize::MAX, 1 << 40][usize::from(self.byte()) % 6],
            _ => lo + usize::from(self.byte()) % (hi - lo + 1),
        }
    }

    pub fn vec2(&mut self, typical: f64) -> Vector2<f64> {
        Vector2::new(self.real(typical), self.real(typical))
    }

    pub fn list(&mut self, len: usize, typical: f64) -> Vec<f64> {
        (0..len).map(|_| self.real(typical)).collect()
    }

    /// An optional per-joint list, of the wrong length now and then.
    pub fn opt_list(&mut self, typical: f64) -> Option<Vec<f64>> {
        match self.byte() % 8 {
            0 => Some(self.list(2, typical)),
            1 => {
                let n = usize::from(self.byte() % 4);
                Some(self.list(n, typical))
            }
            _ => None,
        }
    }

    pub fn state(&mut self) -> State<2> {
        State::new(self.vec2(1.0), self.vec2(0.05))
    }
}

/// A configuration with every field possibly hostile.
pub fn config(b: &mut Bytes<'_>) -> ControllerConfig {
    // Every registered law.
    let method = Method::ALL[usize::from(b.byte()) % Method::ALL.len()];
    let base = if b.one_in(2) {
        ControllerConfig::stable(method)
    } else {
        ControllerConfig::paper(method)
    };
    let mut c = base.clone();
    let (s, d) = (&mut c.shared, &base.shared);
    s.model =
        [ModelMode::Fixed, ModelMode::Reference, ModelMode::Measured][usize::from(b.byte() % 3)];
    s.measured_torque = if b.one_in(2) {
        LinearizationTorque::Previous
    } else {
        LinearizationTorque::Gravity
    };
    // Each field: kept (most often) or replaced by a hostile value.
    let mask = b.u64();
    let mask2 = b.u64();
    let on = |k: u32| mask & (1 << k) != 0 && mask & (1 << (k + 20)) != 0 && mask2 & (1 << k) != 0;
    if on(0) {
        s.lambda1 = b.real(d.lambda1);
    }
    if on(1) {
        s.lambda2 = b.real(d.lambda2);
    }
    if on(2) {
        s.alpha = b.real(d.alpha);
    }
    if on(5) {
        s.ts = b.real(d.ts);
    }
    if on(8) {
        s.kappa = b.real(0.02);
    }
    if on(9) {
        s.integral_scale = Some(b.real(d.ts));
    }
    if on(12) {
        s.max_condition = b.real(d.max_condition);
    }
    if on(13) {
        s.relinearize_every = b.count(1, 5);
    }
    if on(14) {
        s.q0 = b.opt_list(1.0);
    }
    if on(15) {
        s.tau_max = b
            .opt_list(50.0)
            .map(|v| v.into_iter().map(f64::abs).collect());
    }
    if on(16) {
        s.d_init = if b.one_in(4) {
            Some(ditsmpc::config::DInit::Model)
        } else {
            b.opt_list(1e-3).map(ditsmpc::config::DInit::Values)
        };
    }
    if on(17) {
        s.f_init = b.opt_list(1e-2);
    }
    match &mut c.law {
        LawConfig::Ditsmc(p) => {
            p.switching = if b.one_in(2) {
                Switching::Constant
            } else {
                Switching::Reaching
            };
            if on(4) {
                p.beta = b.real(0.04);
            }
            if on(10) {
                p.reach_rate = b.real(10.0);
            }
            if on(11) {
                p.reach_gain = b.real(1e-3);
            }
        }
        LawConfig::Aditsmc(p) => {
            if on(3) {
                p.varsigma = b.real(98.0);
            }
        }
        LawConfig::Ditsmpc(p) => {
            if on(6) {
                p.y_weight = b.real(4500.0);
            }
            if on(7) {
                // Horizons up to 40 (the eigendecomposition of a legal N = 1000 costs 0.6 s:
                // legal but slow, so left out), and illegal ones.
                p.horizon = b.count(1, 40);
            }
        }
        LawConfig::Ctc(p) => {
            if on(3) {
                p.kp = PerJoint::All(b.real(100.0));
            }
            if on(4) {
                let len = usize::from(b.byte() % 3);
                p.kd = PerJoint::Each(b.list(len, 20.0));
            }
        }
    }
    c
}

/// The paper's arm, or one with hostile parameters (often refused by `Arm2::new`).
pub fn plant(b: &mut Bytes<'_>) -> Option<Arm2> {
    if b.one_in(4) {
        let d = Arm2::default();
        Arm2::new(
            b.real(d.v),
            b.real(d.q01),
            b.real(d.q02),
            b.real(d.g),
            b.real(d.g1),
            b.real(d.g2),
        )
        .ok()
    } else {
        Some(Arm2::default())
    }
}

fn finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn memory_is_finite(c: &Controller<Arm2, 2>) -> bool {
    // Every number the memory holds, through its Debug form (no field name contains "inf").
    let text = format!("{:?}", c.memory());
    !text.contains("NaN") && !text.contains("inf")
}

/// Builds a controller from bytes: `Controller::new`, or `from_model` with a hostile `(A, B)`.
pub fn controller(b: &mut Bytes<'_>) -> Option<Controller<Arm2, 2>> {
    let arm = plant(b)?;
    let cfg = config(b);
    if b.one_in(6) {
        let a: Vec<f64> = (0..16)
            .map(|k| {
                if k % 5 == 0 {
                    b.real(1.0)
                } else {
                    b.real(0.01)
                }
            })
            .collect();
        let bm: Vec<f64> = (0..8).map(|_| b.real(1e-4)).collect();
        let len_a = if b.one_in(16) { 15 } else { 16 };
        Controller::from_model(arm, &a[..len_a], &bm, {
            let mut cfg = cfg;
            cfg.shared.model = ModelMode::Fixed;
            cfg
        })
        .ok()
    } else {
        Controller::new(arm, cfg).ok()
    }
}

/// What one case reached, for the statistics `scripts/fuzz.sh` prints.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Outcome {
    /// The controller (or scenario and controller) was accepted.
    pub accepted: bool,
    /// Steps that succeeded, steps refused with an error (controller target); runs that
    /// succeeded or failed (closed-loop target).
    pub ok: usize,
    pub err: usize,
}

/// `Controller::step` (and `diagnostics`, `reset`, the serde round trip) on hostile inputs.
pub fn controller_step(data: &[u8]) -> Outcome {
    let mut out = Outcome::default();
    let mut b = Bytes::new(data);
    let Some(mut c) = controller(&mut b) else {
        return out;
    };
    out.accepted = true;
    let fresh = c.clone();
    let steps = b.byte() % 24;
    let mut s = b.state();
    let mut r = b.state();
    for _ in 0..steps {
        // Mostly a small move of the previous point, sometimes a hostile jump.
        if b.one_in(4) {
            s = b.state();
        } else {
            s.q += b.vec2(1e-3);
        }
        let r_next = if b.one_in(8) {
            b.state()
        } else {
            State::new(r.q + r.dq * 0.01, r.dq)
        };
        let before = c.clone();
        match c.step(&s.full(), &r, &r_next) {
            Ok(step) => {
                assert!(
                    finite(&step.tau) && finite(&step.h) && finite(&step.e),
                    "non-finite output {step:?}"
                );
                assert_eq!(c.memory().steps, before.memory().steps + 1);
                assert!(
                    memory_is_finite(&c),
                    "non-finite memory after a successful step: {:?}",
                    c.memory()
                );
                out.ok += 1;
            }
            Err(_) => {
                assert!(c == before, "a failing step changed the controller");
                out.err += 1;
            }
        }
        r = r_next;
    }
    let q = if b.one_in(2) { Some(b.vec2(1.0)) } else { None };
    if let Ok(d) = c.diagnostics(q.as_ref()) {
        assert!(
            d.condition.is_finite() && d.condition >= 1.0 - 1e-9,
            "condition {}",
            d.condition
        );
        assert!(d.cb.iter().all(|v| v.is_finite()));
        assert!(d
            .law
            .iter()
            .all(|(_, m, norm)| m.iter().all(|v| v.is_finite()) && norm.is_finite()));
        assert!(d
            .zero_dynamics
            .iter()
            .all(|z| z.re.is_finite() && z.im.is_finite()));
    }
    if let Ok(text) = serde_json::to_string(&c.document(true)) {
        // A configuration with an infinite torque limit does not survive JSON (null): skipped.
        if let Ok(doc) = serde_json::from_str::<Document<Arm2, 2, 2>>(&text) {
            let back = Controller::from_document(doc).expect("a saved valid controller restores");
            assert!(back == c, "document round trip changed the controller");
        }
        // Truncated or altered text: an error, never a panic.
        let cut = usize::from(b.byte()) * text.len() / 256;
        if let Ok(doc) = serde_json::from_str::<Document<Arm2, 2, 2>>(&text[..cut]) {
            let _ = Controller::from_document(doc);
        }
    }
    c.reset();
    assert_eq!(
        c.memory(),
        fresh.memory(),
        "reset does not give back a fresh memory"
    );
    out
}

/// A scenario from bytes: hostile periods, durations (most runs under 120 steps, some far over
/// the limit), noise, disturbances, plant mismatch, initial states and sampled references.
fn list(
    b: &mut Bytes<'_>,
    x: &dyn Fn(&mut Bytes<'_>, f64) -> f64,
    len: usize,
    typical: f64,
) -> Vec<f64> {
    (0..len).map(|_| x(b, typical)).collect()
}

pub fn scenario(b: &mut Bytes<'_>) -> Scenario {
    // One case in four is hostile throughout; the others have a hostile value now and then.
    let hostile = b.one_in(4);
    let x = |b: &mut Bytes<'_>, typical: f64| {
        if hostile {
            b.real(typical)
        } else {
            b.mild(typical)
        }
    };
    let ts = if b.one_in(8) { b.real(0.01) } else { 0.01 };
    let duration = match b.byte() % 16 {
        0 => x(b, 1.0),
        1 => [1e300, 2e7 * ts, 0.3 * ts, f64::NAN, -1.0][usize::from(b.byte()) % 5],
        _ => ts * f64::from(1 + b.byte() % 120),
    };
    let joints = if b.one_in(16) {
        usize::from(b.byte() % 4)
    } else {
        2
    };
    let reference = if b.one_in(6) {
        let rows = usize::from(b.byte());
        let width = if b.one_in(16) { 3 } else { 2 };
        let q = (0..rows).map(|_| list(b, &x, width, 1.0)).collect();
        let dq = (0..rows).map(|_| list(b, &x, width, 0.05)).collect();
        Reference::Sampled { q, dq }
    } else {
        let terms = (0..joints)
            .map(|_| {
                (0..b.byte() % 3)
                    .map(|_| Sinusoid {
                        amplitude: x(b, 1.0),
                        omega: x(b, 0.05),
                        phase: x(b, 1.0),
                    })
                    .collect()
            })
            .collect();
        let offset = if b.one_in(4) {
            list(b, &x, joints, 0.5)
        } else {
            Vec::new()
        };
        Reference::Sinusoids { offset, terms }
    };
    let mut plant_scale = BTreeMap::new();
    if b.one_in(4) {
        let name = ["v", "q01", "q02", "g", "g1", "g2", "bogus"][usize::from(b.byte() % 7)];
        plant_scale.insert(name.to_string(), x(b, 1.0));
    }
    let sinusoidal_disturbances = (0..b.byte() % 2)
        .map(|_| SinusoidalDisturbance {
            joint: b.count(0, 1),
            amplitude: x(b, 1.0),
            omega: x(b, 1.0),
            phase: x(b, 1.0),
        })
        .collect();
    Scenario {
        name: String::new(),
        reference,
        ts,
        duration,
        initial_state: if b.one_in(4) {
            let len = if b.one_in(16) { 3 } else { 4 };
            Some(list(b, &x, len, 1.0))
        } else {
            None
        },
        torque_noise_sigma: if b.one_in(2) { x(b, 0.5) } else { 0.0 },
        sensor_noise_q: if b.one_in(4) { x(b, 1e-3) } else { 0.0 },
        sensor_noise_dq: if b.one_in(4) { x(b, 1e-2) } else { 0.0 },
        constant_disturbance: if b.one_in(4) {
            let len = if b.one_in(16) { 1 } else { 2 };
            Some(list(b, &x, len, 1.0))
        } else {
            None
        },
        sinusoidal_disturbances,
        step_disturbances: if b.one_in(4) {
            vec![ditsmpc::scenario::StepDisturbance {
                joint: b.count(0, 2),
                amplitude: x(b, 1.0),
                time: x(b, 0.5).abs(),
            }]
        } else {
            Vec::new()
        },
        friction_viscous: b.one_in(4).then(|| list(b, &x, 2, 1.0)),
        friction_coulomb: b.one_in(4).then(|| list(b, &x, 2, 1.0)),
        plant_change: None,
        plant_scale,
        settling_time: if b.one_in(2) { x(b, 0.1) } else { 0.0 },
        substeps: b.count(1, 4),
        divergence_bound: if b.one_in(4) { x(b, 10.0) } else { 1e4 },
        true_plant: None,
    }
}

fn same(a: &Metrics, b: &Metrics) -> bool {
    let bits = |m: &Metrics| {
        [m.mse, m.iafv, m.max_abs_error, m.rms_torque, m.chattering].map(f64::to_bits)
    };
    bits(a) == bits(b) && a.steps == b.steps
}

/// The closed loop (`simulate`, and now and then `monte_carlo`) on hostile inputs.
pub fn closed_loop(data: &[u8]) -> Outcome {
    let mut out = Outcome::default();
    let mut b = Bytes::new(data);
    let sc = scenario(&mut b);
    let Some(mut c) = controller(&mut b) else {
        return out;
    };
    if !b.one_in(8) {
        // Usually the controller's period matches (else the run is refused, which is tested too).
        let mut cfg = c.config().clone();
        cfg.shared.ts = sc.ts;
        match Controller::new(*c.plant(), cfg) {
            Ok(matched) => c = matched,
            Err(_) => return out,
        }
    }
    let seed = b.u64();
    let before = c.clone();
    let Ok(res) = simulate(&c, &sc, seed, true) else {
        return out;
    };
    out.accepted = true;
    assert!(c == before, "simulate changed the controller");
    let t = res.trajectory.as_ref().expect("recorded");
    let k = t.tau.len() / 2;
    assert_eq!(t.tau.len(), 2 * k);
    for v in [&t.d, &t.e, &t.h] {
        assert_eq!(v.len(), 2 * k);
    }
    assert_eq!(t.q.len(), 2 * (k + 1));
    assert_eq!(t.dq.len(), 2 * (k + 1));
    assert_eq!(res.metrics.steps, k);
    assert!(t
        .q
        .iter()
        .chain(&t.dq)
        .chain(&t.tau)
        .chain(&t.d)
        .chain(&t.e)
        .chain(&t.h)
        .all(|v| v.is_finite()));
    if res.success {
        assert_eq!(k, sc.n_steps());
        assert_eq!(res.failed_step, None);
        out.ok += 1;
    } else {
        out.err += 1;
        assert_eq!(res.failed_step, Some(k), "{}", res.message);
        assert!(!res.message.is_empty());
    }
    if b.one_in(4) {
        let again = simulate(&c, &sc, seed, false).expect("the same inputs are accepted again");
        assert!(same(&again.metrics, &res.metrics), "a second run differs");
        let seeds = [seed, seed.wrapping_add(1)];
        let rows = monte_carlo(
            &c,
            &sc,
            &seeds,
            Some(1 + usize::from(b.byte() % 2)),
            false,
            &BatchControl::default(),
        )
        .expect("monte_carlo accepts what simulate accepts");
        assert!(
            same(&rows[0].metrics, &res.metrics),
            "monte_carlo row differs from simulate"
        );
        assert_eq!(rows[0].success, res.success);
        assert_eq!(rows[0].failed_step, res.failed_step);
    }
    out
}

/// `zoh` on hostile matrices of any size up to 6 states and 3 inputs.
pub fn zoh_target(data: &[u8]) -> Outcome {
    let mut b = Bytes::new(data);
    let n = usize::from(b.byte() % 6) + 1;
    let m = usize::from(b.byte() % 3) + 1;
    let scale = b.real(1.0);
    let al = DMatrix::from_fn(n, n, |_, _| b.real(1.0) * scale);
    let bl = DMatrix::from_fn(n, m, |_, _| b.real(1.0));
    let ts = b.real(0.01);
    match zoh(&al, &bl, ts) {
        Ok((a, bd)) => {
            assert!(
                a.iter().chain(bd.iter()).all(|v| v.is_finite()),
                "zoh returned a non-finite model"
            );
            Outcome {
                accepted: true,
                ok: 1,
                err: 0,
            }
        }
        Err(_) => Outcome {
            accepted: true,
            ok: 0,
            err: 1,
        },
    }
}
