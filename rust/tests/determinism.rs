//! Pinned test vectors: the random stream and a short closed-loop run. A dependency update
//! (rand, rand_chacha, rand_distr) or a change of `MASTER_SEED` that alters the stream fails
//! here instead of silently changing every published number.

use rand_distr::{Distribution, StandardNormal};

use crate::config::{ControllerConfig, Method};
use crate::monte_carlo::{monte_carlo, BatchControl};
use crate::scenario::Scenario;
use crate::simulate::rng_for_seed;
use crate::{simulate, Arm2, Controller};

fn normals(seed: u64, n: usize) -> Vec<f64> {
    let mut rng = rng_for_seed(seed);
    (0..n).map(|_| StandardNormal.sample(&mut rng)).collect()
}

fn scenario() -> Scenario {
    super::sin_cos(r#""duration": 0.05, "torque_noise_sigma": 1.0, "sensor_noise_q": 1e-4"#)
}

/// The first standard normals of two streams, bit for bit.
#[test]
fn random_streams_are_pinned() {
    let seed_0: [u64; 6] = [
        0xbfdf8cc2f47ea733,
        0xbfc5ab2b5b56bd23,
        0x3fb2f6bb6f8a7108,
        0xbfcb6d2990036ca6,
        0xbff0093cdb5d1996,
        0xbfe491cd70721baf,
    ];
    let seed_12345: [u64; 6] = [
        0x3ff3276888de2ef2,
        0x40053e9708ef6795,
        0x3fa8e06914aad7ea,
        0x3fde25b48c2f9e2d,
        0xbfb6a18d59522f99,
        0xbfecd7efbe63a8a1,
    ];
    // The same numbers in decimal, for a reader: -0.49296640278281530, -0.16928617439177981, ...
    // and 1.1971211763765806, 2.655561513715791, ...
    assert_eq!(
        normals(0, 6)
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>(),
        seed_0
    );
    assert_eq!(
        normals(12345, 6)
            .iter()
            .map(|x| x.to_bits())
            .collect::<Vec<_>>(),
        seed_12345
    );
    assert_eq!(normals(0, 1)[0], -0.4929664027828153);
    assert_eq!(normals(12345, 1)[0], 1.1971211763765806);
}

/// The torques of a 5-step run of the stable DITSMPC with torque and sensor noise (seed 7).
/// They depend on the stream (noise of 1 N m moves them by O(1)) and on the arithmetic; the
/// tolerance admits only rounding-level changes from a reordering of floating-point operations.
#[test]
fn closed_loop_torques_are_pinned() {
    let pinned = [
        -73.1667170587717,
        -72.68613857955766,
        353.0657216806749,
        117.26926006060226,
        233.25881502954047,
        64.2722063990846,
        205.6349548164026,
        50.01310306896816,
        271.73966156881323,
        78.68660176494173,
    ];
    let c = Controller::new(Arm2::default(), ControllerConfig::stable(Method::Ditsmpc)).unwrap();
    let tau = simulate(&c, &scenario(), 7, true)
        .unwrap()
        .trajectory
        .unwrap()
        .tau;
    assert_eq!(tau.len(), pinned.len());
    for (k, (got, want)) in tau.iter().zip(pinned).enumerate() {
        assert!(
            (got - want).abs() <= 1e-12 * want.abs(),
            "tau[{k}] = {got:?}, pinned {want:?}"
        );
    }
}

/// The same inputs give bit-identical outputs: twice in a row, and in a batch of any thread
/// count (each seed has its own stream, whatever thread runs it).
#[test]
fn runs_are_bit_identical_across_repeats_and_thread_counts() {
    let sc = scenario();
    for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
        let c = Controller::new(Arm2::default(), ControllerConfig::stable(method)).unwrap();
        let a = simulate(&c, &sc, 11, true).unwrap();
        let b = simulate(&c, &sc, 11, true).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (ta, tb) = (a.trajectory.unwrap(), b.trajectory.unwrap());
        for (x, y) in [
            (&ta.q, &tb.q),
            (&ta.dq, &tb.dq),
            (&ta.tau, &tb.tau),
            (&ta.d, &tb.d),
            (&ta.e, &tb.e),
            (&ta.h, &tb.h),
        ] {
            assert_eq!(bits(x), bits(y));
        }
        let seeds: Vec<u64> = (0..9).map(|k| k * 1_000_003 + 11).collect();
        let rows = |threads| {
            monte_carlo(
                &c,
                &sc,
                &seeds,
                Some(threads),
                false,
                &BatchControl::default(),
            )
            .unwrap()
        };
        let (one, two, three) = (rows(1), rows(2), rows(3));
        assert_eq!(one, two);
        assert_eq!(one, three);
        assert_eq!(one[0].metrics, a.metrics);
    }
}

/// `Controller::step` re-linearizing by itself (`model = "reference"`: its own model at every
/// step, `ModelSource::at_reference`) gives the torques of `simulate`, which streams the same
/// models from `reference_model` into `step_with_model`, bit for bit, on the recorded states.
/// Every law of the stable preset, 20 s of the main reference with torque noise.
#[test]
fn a_self_linearizing_step_equals_simulate_bit_for_bit() {
    use crate::config::ModelMode;
    use crate::State;
    use nalgebra::Vector2;
    let sc = super::sin_cos(r#""duration": 20.0, "torque_noise_sigma": 0.025"#);
    for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
        let c = Controller::new(Arm2::default(), ControllerConfig::stable(method)).unwrap();
        assert_eq!(c.config().shared.model, ModelMode::Reference);
        let res = simulate(&c, &sc, 5, true).unwrap();
        assert!(res.success, "{}", res.message);
        let t = res.trajectory.unwrap();
        let mut stepped = c.clone();
        let steps = t.tau.len() / 2;
        assert_eq!(steps, 2000);
        for k in 0..steps {
            let s = State::new(
                Vector2::new(t.q[2 * k], t.q[2 * k + 1]),
                Vector2::new(t.dq[2 * k], t.dq[2 * k + 1]),
            );
            let out = stepped
                .step(
                    &s.full(),
                    &sc.reference_at::<2>(k),
                    &sc.reference_at::<2>(k + 1),
                )
                .unwrap();
            assert_eq!(
                [out.tau[0].to_bits(), out.tau[1].to_bits()],
                [t.tau[2 * k].to_bits(), t.tau[2 * k + 1].to_bits()],
                "{} step {k}",
                method.name()
            );
        }
    }
}
