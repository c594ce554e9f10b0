//! Every trajectory bit for bit: a hash of each run over 3 references x 3 laws x 3 model modes x
//! both presets, computed before a refactor and committed here. A change that alters any bit of
//! any run (a reordered sum, another rounding) fails this test; a deliberate change updates the
//! table in the same commit and says why in the CHANGELOG.
//!
//! Regenerate with `DITSMPC_PRINT_HASHES=1 cargo test trajectory_hashes -- --nocapture`.

use crate::config::{ControllerConfig, Method, ModelMode};
use crate::scenario::{Reference, Scenario, Sinusoid};
use crate::simulate::RunResult;
use crate::{simulate, Arm2, Controller};

/// FNV-1a over 64-bit words: stable across Rust versions (unlike `DefaultHasher`).
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn word(&mut self, w: u64) {
        for b in w.to_le_bytes() {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn floats(&mut self, v: &[f64]) {
        self.word(v.len() as u64);
        v.iter().for_each(|x| self.word(x.to_bits()));
    }
}

fn hash(res: &RunResult) -> u64 {
    let mut h = Fnv::new();
    let m = &res.metrics;
    h.floats(&[m.mse, m.iafv, m.max_abs_error, m.rms_torque, m.chattering]);
    h.word(m.steps as u64);
    h.word(res.success as u64);
    h.word(res.failed_step.map_or(u64::MAX, |k| k as u64));
    res.message.bytes().for_each(|b| h.word(b as u64));
    let t = res.trajectory.as_ref().expect("recorded");
    for v in [&t.q, &t.dq, &t.tau, &t.d, &t.e, &t.h] {
        h.floats(v);
    }
    h.0
}

/// The three references: the main one, the complex one, and a sampled one (offset sinusoid).
fn scenarios() -> Vec<(&'static str, Scenario)> {
    let fields = r#""duration": 4.0, "torque_noise_sigma": 0.025, "sensor_noise_q": 1e-5, "settling_time": 1.0"#;
    let complex_joint = vec![
        Sinusoid {
            amplitude: 3.0,
            omega: 0.02,
            phase: 0.0,
        },
        Sinusoid {
            amplitude: 2.0,
            omega: 0.097,
            phase: std::f64::consts::FRAC_PI_2,
        },
    ];
    let complex = Reference::Sinusoids {
        offset: vec![],
        terms: vec![complex_joint.clone(), complex_joint],
    };
    let n = 401;
    let ts = 0.01;
    let sampled = Reference::Sampled {
        q: (0..n)
            .map(|k| {
                let t = k as f64 * ts;
                vec![0.3 + 0.5 * (0.4 * t).sin(), -0.2 + 0.25 * (0.7 * t).cos()]
            })
            .collect(),
        dq: (0..n)
            .map(|k| {
                let t = k as f64 * ts;
                vec![0.2 * (0.4 * t).cos(), -0.175 * (0.7 * t).sin()]
            })
            .collect(),
    };
    vec![
        (
            "main",
            Scenario::with_reference(&Reference::sin_cos(), fields).unwrap(),
        ),
        (
            "complex",
            Scenario::with_reference(&complex, fields).unwrap(),
        ),
        (
            "sampled",
            Scenario::with_reference(&sampled, fields).unwrap(),
        ),
    ]
}

/// `(reference, preset, law, model) -> hash`, computed at commit 63efb25 (before "Open core"),
/// recomputed for the structured zero-order hold (issue 11 item 7) and for its three-sum
/// series (session 10; CHANGELOG).
const PINNED: &[(&str, &str, &str, &str, u64)] = &[
    ("main", "paper", "ditsmc", "fixed", 0xd2354de54ef6b43d),
    ("main", "paper", "ditsmc", "reference", 0x56d578f1f6d69ea5),
    ("main", "paper", "ditsmc", "measured", 0x6e89ec0b17eb63e9),
    ("main", "paper", "aditsmc", "fixed", 0xd81142c8f8f8b84b),
    ("main", "paper", "aditsmc", "reference", 0xc27966a7633a4c01),
    ("main", "paper", "aditsmc", "measured", 0x2ea7a3624f5df3f4),
    ("main", "paper", "ditsmpc", "fixed", 0xd549202f8d2b1829),
    ("main", "paper", "ditsmpc", "reference", 0xf6f5843a7a1d8e78),
    ("main", "paper", "ditsmpc", "measured", 0x5b85a2bd369bae65),
    ("main", "stable", "ditsmc", "fixed", 0xcf550aaac58bdbf1),
    ("main", "stable", "ditsmc", "reference", 0x0d10a2e17ced6026),
    ("main", "stable", "ditsmc", "measured", 0xb8983fdee584590f),
    ("main", "stable", "aditsmc", "fixed", 0x0430120b658767e9),
    ("main", "stable", "aditsmc", "reference", 0xa680281ca92fcd1a),
    ("main", "stable", "aditsmc", "measured", 0x18f6a485fee6bf5f),
    ("main", "stable", "ditsmpc", "fixed", 0x468d1832a248f268),
    ("main", "stable", "ditsmpc", "reference", 0xe642533741e08e88),
    ("main", "stable", "ditsmpc", "measured", 0x85f15ef5b584431a),
    ("complex", "paper", "ditsmc", "fixed", 0x108589391db71c4e),
    (
        "complex",
        "paper",
        "ditsmc",
        "reference",
        0xac5015792df8ff4c,
    ),
    ("complex", "paper", "ditsmc", "measured", 0xf3b04f7eb741e30c),
    ("complex", "paper", "aditsmc", "fixed", 0x21b31f7d197c3d53),
    (
        "complex",
        "paper",
        "aditsmc",
        "reference",
        0xa73cacf7c04c27ee,
    ),
    (
        "complex",
        "paper",
        "aditsmc",
        "measured",
        0x9cd55008a56009b3,
    ),
    ("complex", "paper", "ditsmpc", "fixed", 0x6cde3648bc00960a),
    (
        "complex",
        "paper",
        "ditsmpc",
        "reference",
        0xe61b52c957c9d327,
    ),
    (
        "complex",
        "paper",
        "ditsmpc",
        "measured",
        0x5dea6f64586fe1cb,
    ),
    ("complex", "stable", "ditsmc", "fixed", 0xc8f514b6a2456860),
    (
        "complex",
        "stable",
        "ditsmc",
        "reference",
        0x1717b7b47c86daa8,
    ),
    (
        "complex",
        "stable",
        "ditsmc",
        "measured",
        0xd56fa228f71188e8,
    ),
    ("complex", "stable", "aditsmc", "fixed", 0x57721e3e6fbb01df),
    (
        "complex",
        "stable",
        "aditsmc",
        "reference",
        0x4c4463594ce3b747,
    ),
    (
        "complex",
        "stable",
        "aditsmc",
        "measured",
        0xd0f09b885b434156,
    ),
    ("complex", "stable", "ditsmpc", "fixed", 0x6ddfdfd81201c188),
    (
        "complex",
        "stable",
        "ditsmpc",
        "reference",
        0x26ed97eb410e2c96,
    ),
    (
        "complex",
        "stable",
        "ditsmpc",
        "measured",
        0xf6c760054b76231c,
    ),
    ("sampled", "paper", "ditsmc", "fixed", 0xaa0d0afa670d17af),
    (
        "sampled",
        "paper",
        "ditsmc",
        "reference",
        0x07ebaa561d7d4cc7,
    ),
    ("sampled", "paper", "ditsmc", "measured", 0x92b97ab6c93bab03),
    ("sampled", "paper", "aditsmc", "fixed", 0xc166e44b14ffe8d6),
    (
        "sampled",
        "paper",
        "aditsmc",
        "reference",
        0x8fb97f6f0f71eec3,
    ),
    (
        "sampled",
        "paper",
        "aditsmc",
        "measured",
        0x14c968daceac0274,
    ),
    ("sampled", "paper", "ditsmpc", "fixed", 0xb0d3e16cd004242f),
    (
        "sampled",
        "paper",
        "ditsmpc",
        "reference",
        0x06d6a0349620247b,
    ),
    (
        "sampled",
        "paper",
        "ditsmpc",
        "measured",
        0xaa62ed7a0708c1d1,
    ),
    ("sampled", "stable", "ditsmc", "fixed", 0x9b85bfdf206aaa57),
    (
        "sampled",
        "stable",
        "ditsmc",
        "reference",
        0xd5a69cf870816302,
    ),
    (
        "sampled",
        "stable",
        "ditsmc",
        "measured",
        0x535c378beabe40a7,
    ),
    ("sampled", "stable", "aditsmc", "fixed", 0x07e30fd987056ea5),
    (
        "sampled",
        "stable",
        "aditsmc",
        "reference",
        0x25a5e8feb64eb419,
    ),
    (
        "sampled",
        "stable",
        "aditsmc",
        "measured",
        0x6377b9afa2f43e04,
    ),
    ("sampled", "stable", "ditsmpc", "fixed", 0xd5146d164aaeb56c),
    (
        "sampled",
        "stable",
        "ditsmpc",
        "reference",
        0x10c5a33fc9dfc387,
    ),
    (
        "sampled",
        "stable",
        "ditsmpc",
        "measured",
        0xd8fe2f697ab4eb8b,
    ),
];

#[test]
fn every_trajectory_is_bit_identical_to_the_pinned_hash() {
    let print = std::env::var_os("DITSMPC_PRINT_HASHES").is_some();
    let mut got = Vec::new();
    for (ref_name, sc) in scenarios() {
        for preset in ["paper", "stable"] {
            for method in [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc] {
                for model in [ModelMode::Fixed, ModelMode::Reference, ModelMode::Measured] {
                    let base = match preset {
                        "paper" => ControllerConfig::paper(method),
                        _ => ControllerConfig::stable(method),
                    };
                    let mut config = base;
                    config.shared.model = model;
                    let c = Controller::new(Arm2::default(), config).unwrap();
                    let res = simulate(&c, &sc, 7, true).unwrap();
                    let model_name = match model {
                        ModelMode::Fixed => "fixed",
                        ModelMode::Reference => "reference",
                        ModelMode::Measured => "measured",
                    };
                    got.push((ref_name, preset, method.name(), model_name, hash(&res)));
                }
            }
        }
    }
    if print {
        for (r, p, m, mo, h) in &got {
            println!("    (\"{r}\", \"{p}\", \"{m}\", \"{mo}\", 0x{h:016x}),");
        }
    }
    assert_eq!(got.len(), 54);
    assert_eq!(got.as_slice(), PINNED, "a trajectory changed");
}

/// The whole 300 s of paper_main (30,000 steps) for the stable preset's three laws
/// (`model = "reference"`): about 14 % of its models take the structured hold's squaring path
/// (`||Z||_1 > 0.5`), and a change of that path once left every 4 s run above unchanged while
/// it changed these runs in the last bits (session 5, CHANGELOG). Computed at f05bd1a,
/// recomputed for the hold's three-sum series (session 10).
const PINNED_PAPER_MAIN: &[(&str, u64)] = &[
    ("ditsmc", 0x63058970ebdea92b),
    ("aditsmc", 0x0380eab05508faab),
    ("ditsmpc", 0xdc8b29aa0c8abbde),
];

#[test]
fn a_whole_paper_main_run_is_bit_identical_to_its_pinned_hash() {
    let sc = Scenario::with_reference(
        &Reference::sin_cos(),
        r#""duration": 300.0, "torque_noise_sigma": 0.025, "settling_time": 5.0"#,
    )
    .unwrap();
    let got: Vec<(&str, u64)> = [Method::Ditsmc, Method::Aditsmc, Method::Ditsmpc]
        .into_iter()
        .map(|method| {
            let c = Controller::new(Arm2::default(), ControllerConfig::stable(method)).unwrap();
            let res = simulate(&c, &sc, 0, true).unwrap();
            assert!(res.success, "{}", res.message);
            (method.name(), hash(&res))
        })
        .collect();
    if std::env::var_os("DITSMPC_PRINT_HASHES").is_some() {
        for (m, h) in &got {
            println!("    (\"{m}\", 0x{h:016x}),");
        }
    }
    assert_eq!(
        got.as_slice(),
        PINNED_PAPER_MAIN,
        "a paper_main trajectory changed"
    );
}
