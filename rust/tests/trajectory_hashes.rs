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
/// recomputed for the structured zero-order hold (issue 11 item 7), for its three-sum
/// series (session 10), for the 2-DOF plant's sines and cosines from the lane kernel
/// (issue 18, session 13), for the controller's models taking theirs from it too (issue 11,
/// session 14) and for the surface's `pow` from it (issue 18, session 15; CHANGELOG).
const PINNED: &[(&str, &str, &str, &str, u64)] = &[
    ("main", "paper", "ditsmc", "fixed", 0xd2354de54ef6b43d),
    ("main", "paper", "ditsmc", "reference", 0x56d578f1f6d69ea5),
    ("main", "paper", "ditsmc", "measured", 0x6e89ec0b17eb63e9),
    ("main", "paper", "aditsmc", "fixed", 0xd81142c8f8f8b84b),
    ("main", "paper", "aditsmc", "reference", 0xa8366ad2af1834e9),
    ("main", "paper", "aditsmc", "measured", 0x1e18781631705d35),
    ("main", "paper", "ditsmpc", "fixed", 0xb735f1f41d30d3ae),
    ("main", "paper", "ditsmpc", "reference", 0x287b8c3fa2c4cc37),
    ("main", "paper", "ditsmpc", "measured", 0x154091b2d541b23e),
    ("main", "stable", "ditsmc", "fixed", 0x0b913b1c680453a6),
    ("main", "stable", "ditsmc", "reference", 0xff137916156749eb),
    ("main", "stable", "ditsmc", "measured", 0x37c5c1f312474255),
    ("main", "stable", "aditsmc", "fixed", 0xa30369ed505d9dec),
    ("main", "stable", "aditsmc", "reference", 0xb3cfe081c168ac6d),
    ("main", "stable", "aditsmc", "measured", 0x993c5917e5a76465),
    ("main", "stable", "ditsmpc", "fixed", 0x5e3eaa125b53f014),
    ("main", "stable", "ditsmpc", "reference", 0x5e1063beee711ee4),
    ("main", "stable", "ditsmpc", "measured", 0xf14238ffb59f7d46),
    ("complex", "paper", "ditsmc", "fixed", 0x108589391db71c4e),
    (
        "complex",
        "paper",
        "ditsmc",
        "reference",
        0xac5015792df8ff4c,
    ),
    ("complex", "paper", "ditsmc", "measured", 0xf3b04f7eb741e30c),
    ("complex", "paper", "aditsmc", "fixed", 0xb228d3b1334cde8c),
    (
        "complex",
        "paper",
        "aditsmc",
        "reference",
        0xde29f7b61d047f15,
    ),
    (
        "complex",
        "paper",
        "aditsmc",
        "measured",
        0x9cd55008a56009b3,
    ),
    ("complex", "paper", "ditsmpc", "fixed", 0x57e2c5c700952951),
    (
        "complex",
        "paper",
        "ditsmpc",
        "reference",
        0x5d3697393eab13e9,
    ),
    (
        "complex",
        "paper",
        "ditsmpc",
        "measured",
        0x810bbba35e4935b7,
    ),
    ("complex", "stable", "ditsmc", "fixed", 0x8fab8a866d1f964d),
    (
        "complex",
        "stable",
        "ditsmc",
        "reference",
        0x5498ee289f4b5606,
    ),
    (
        "complex",
        "stable",
        "ditsmc",
        "measured",
        0x9e39b5edc889b8c3,
    ),
    ("complex", "stable", "aditsmc", "fixed", 0x51ec0c091fa3c244),
    (
        "complex",
        "stable",
        "aditsmc",
        "reference",
        0x206b1187158e9a9a,
    ),
    (
        "complex",
        "stable",
        "aditsmc",
        "measured",
        0x8ab031e2abd7eba1,
    ),
    ("complex", "stable", "ditsmpc", "fixed", 0xa6ed3cc2ddc71634),
    (
        "complex",
        "stable",
        "ditsmpc",
        "reference",
        0xf33e9872bb0c0d41,
    ),
    (
        "complex",
        "stable",
        "ditsmpc",
        "measured",
        0x34e9574323b32b35,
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
    ("sampled", "paper", "aditsmc", "fixed", 0x773b42640145a6d8),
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
        0xf912ae545baf1813,
    ),
    ("sampled", "paper", "ditsmpc", "fixed", 0xe0ef3dbc1bc26cb2),
    (
        "sampled",
        "paper",
        "ditsmpc",
        "reference",
        0x465bca0f88098a89,
    ),
    (
        "sampled",
        "paper",
        "ditsmpc",
        "measured",
        0xdb51c55096f3bec3,
    ),
    ("sampled", "stable", "ditsmc", "fixed", 0xba6fcf429323c99b),
    (
        "sampled",
        "stable",
        "ditsmc",
        "reference",
        0x923674f0553475d6,
    ),
    (
        "sampled",
        "stable",
        "ditsmc",
        "measured",
        0x85fddd744d9e888d,
    ),
    ("sampled", "stable", "aditsmc", "fixed", 0x4e73e88882ba0c10),
    (
        "sampled",
        "stable",
        "aditsmc",
        "reference",
        0x7abaaa1e8ddcb7d0,
    ),
    (
        "sampled",
        "stable",
        "aditsmc",
        "measured",
        0xf7cc06d708229c9d,
    ),
    ("sampled", "stable", "ditsmpc", "fixed", 0x13205121abb66dab),
    (
        "sampled",
        "stable",
        "ditsmpc",
        "reference",
        0x6550b9bfbb48d297,
    ),
    (
        "sampled",
        "stable",
        "ditsmpc",
        "measured",
        0x7a52ae3aff0e9c15,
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
/// recomputed for the hold's three-sum series (session 10), for the plant's lane-kernel
/// sines and cosines (session 13), for the models' (session 14) and for the surface's `pow`
/// (session 15).
const PINNED_PAPER_MAIN: &[(&str, u64)] = &[
    ("ditsmc", 0x2f99c7c0f98fadca),
    ("aditsmc", 0x638a34942bbb0754),
    ("ditsmpc", 0x541878704724993f),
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
