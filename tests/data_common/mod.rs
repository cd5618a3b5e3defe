//! The one place tests find the benchmark data sets (Nav2 maps and pairs, MovingAI maps and
//! scenarios), which live outside the repository in `../shared/bench-maps`.
//!
//! A user's clone has no such folder, so a test that needs it skips politely, and says so on
//! both stdout and stderr (visible with `--nocapture`). With `TRACKPLAN_REQUIRE_DATA=1` in the
//! environment (CI always has the data) a missing data set fails the test instead, so the
//! test cannot pass there without having run.
#![allow(dead_code)]

use std::path::PathBuf;

/// The environment variable that turns a missing data set into a failure.
pub const REQUIRE_DATA: &str = "TRACKPLAN_REQUIRE_DATA";

/// The environment variable naming another benchmark data root (a downloaded copy).
pub const DATA_ROOT: &str = "TRACKPLAN_BENCH_MAPS";

/// The benchmark data root: [`DATA_ROOT`] if set, else `<crate>/../shared/bench-maps`.
pub fn bench_maps_root() -> PathBuf {
    match std::env::var_os(DATA_ROOT) {
        Some(root) => PathBuf::from(root),
        None => PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/bench-maps")),
    }
}

/// `relative` (a file or folder) under the benchmark data root, if it exists. When it does
/// not: prints a skip note and returns `None`, or panics when [`REQUIRE_DATA`] is `1`.
pub fn bench_data(relative: &str) -> Option<PathBuf> {
    let path = bench_maps_root().join(relative);
    if path.exists() {
        return Some(path);
    }
    if std::env::var(REQUIRE_DATA).is_ok_and(|v| v == "1") {
        panic!(
            "benchmark data {} is missing and {REQUIRE_DATA}=1 requires it",
            path.display()
        );
    }
    let note = format!(
        "note: skipping: benchmark data {} is absent (set {REQUIRE_DATA}=1 to make this a failure)",
        path.display()
    );
    println!("{note}");
    eprintln!("{note}");
    None
}
