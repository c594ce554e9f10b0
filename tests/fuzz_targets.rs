//! The fuzz targets of `fuzz/src/lib.rs` (the same code cargo-fuzz drives) under proptest:
//! random byte strings decoded into hostile configurations, plants, states and scenarios.
//! `cargo test` runs a bounded number of cases per target (256); `scripts/fuzz.sh` runs
//! millions by setting `FUZZ_CASES`, and prints what the cases reached.

#[path = "../fuzz/src/lib.rs"]
#[allow(dead_code)]
mod targets;

use proptest::prelude::*;
use std::sync::Mutex;

fn cases(default: u32) -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn config(default: u32) -> ProptestConfig {
    ProptestConfig {
        cases: cases(default),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Per target: cases, cases accepted, and the `ok` / `err` counts of `targets::Outcome`.
static STATS: Mutex<[(u64, u64, u64, u64); 3]> = Mutex::new([(0, 0, 0, 0); 3]);

fn record(target: usize, o: targets::Outcome) {
    if let Ok(mut s) = STATS.lock() {
        let row = &mut s[target];
        row.0 += 1;
        row.1 += u64::from(o.accepted);
        row.2 += o.ok as u64;
        row.3 += o.err as u64;
    }
}

fn report(target: usize, name: &str, ok: &str, err: &str) {
    if let Ok(s) = STATS.lock() {
        let (n, accepted, o, e) = s[target];
        println!("FUZZ {name}: {n} cases, {accepted} accepted, {o} {ok}, {e} {err}");
    }
}

proptest! {
    #![proptest_config(config(256))]

    #[test]
    fn controller_step(data in prop::collection::vec(any::<u8>(), 0..512)) {
        record(0, targets::controller_step(&data));
    }

    #[test]
    fn closed_loop(data in prop::collection::vec(any::<u8>(), 0..512)) {
        record(1, targets::closed_loop(&data));
    }

    #[test]
    fn zoh(data in prop::collection::vec(any::<u8>(), 0..512)) {
        record(2, targets::zoh_target(&data));
    }
}

/// Runs last in `--test-threads=1` order (alphabetical): prints the statistics of the targets.
#[test]
fn zz_report() {
    report(0, "controller_step", "steps succeeded", "steps refused");
    report(
        1,
        "closed_loop",
        "runs succeeded",
        "runs failed (diverged or refused mid-run)",
    );
    report(2, "zoh", "discretised", "refused");
}

/// A case that proptest found in CI (session 9): computed-torque control at a finite state
/// whose output error overflows; the step returned the infinite error instead of refusing.
#[test]
fn regression_overflowing_output_error() {
    let data: &[u8] = &[
        17, 31, 0, 0, 0, 0, 0, 0, 0, 20, 0, 43, 0, 0, 0, 0, 0, 0, 0, 49, 0, 209, 87, 1, 60, 0, 0,
        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 152, 72, 21, 7, 82,
        186, 69, 40, 83, 229, 34, 48, 77, 65, 180, 218, 74, 137, 39, 23, 2, 252, 36, 135, 2, 107,
        24, 199, 82, 34, 35, 162, 172, 27, 253, 0, 232, 89, 42, 122, 208, 85, 28, 179, 73, 46, 206,
        53, 136, 81, 108,
    ];
    let outcome = targets::controller_step(data);
    assert!(outcome.accepted && outcome.err >= 1, "{outcome:?}");
}
