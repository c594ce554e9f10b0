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
