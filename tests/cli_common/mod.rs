//! Running the `trackplan` binary from the CLI tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

/// Runs `trackplan args...`; returns (exit code, stdout, stderr).
pub fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_trackplan"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// The path of a map shipped in `maps/`.
pub fn shipped(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("maps")
        .join(name)
        .display()
        .to_string()
}

/// The README's example plan across the shipped warehouse, with `map` the warehouse's path
/// (from [`shipped`]).
pub fn example_plan(map: &str) -> [&str; 7] {
    [
        "plan",
        "--map",
        map,
        "--start",
        "2,3,1.5708",
        "--goal",
        "20,16,0",
    ]
}
