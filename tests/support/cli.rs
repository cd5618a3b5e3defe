//! Running the `trackplan` binary from the CLI tests.

use std::process::Command;

/// Runs `trackplan args...` in the crate's directory (so `maps/...` works as in the README);
/// returns (exit code, stdout, stderr).
pub fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_trackplan"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// The path of a file shipped in `maps/`, as an argument.
pub fn shipped(name: &str) -> String {
    super::shipped_path(name).display().to_string()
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

/// Runs `trackplan bench` on the shipped warehouse with the start/goal pairs `pairs_json`
/// (written to the scratch directory `name`, see [`super::scratch`]) and `extra` arguments;
/// returns (exit code, stdout, stderr).
pub fn bench_on_warehouse(name: &str, pairs_json: &str, extra: &[&str]) -> (i32, String, String) {
    let pairs = super::write(&super::scratch(name), "pairs.json", pairs_json);
    let map = shipped("warehouse.yaml");
    let mut args = vec!["bench", "--map", &map, "--pairs", pairs.to_str().unwrap()];
    args.extend(extra);
    run(&args)
}
