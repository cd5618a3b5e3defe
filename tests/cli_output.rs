//! Where the CLI's output goes: a failing stdout is a clean error, a closed pipe is quiet.

mod support;

use std::process::{Command, Stdio};
use support::cli::{example_plan, shipped};

/// Runs `trackplan args...` with stdout on `/dev/full` (every write fails with ENOSPC).
fn run_into_full_disk(args: &[&str]) -> (Option<i32>, String) {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full exists on Linux");
    let out = Command::new(env!("CARGO_BIN_EXE_trackplan"))
        .args(args)
        .stdout(full)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_full_stdout_is_one_line_and_status_1_for_every_output_kind() {
    let map = shipped("warehouse.yaml");
    let cases: Vec<Vec<&str>> = vec![
        // text and JSON of plan, map, model
        example_plan(&map).to_vec(),
        [&example_plan(&map)[..], &["--json"]].concat(),
        vec!["map", "info", &map],
        vec!["map", "info", &map, "--json"],
        vec!["map", "check", &map, "--pose", "8.5,1.1,0.3"],
        vec!["model", "solve", "--wl", "5", "--wr", "10"],
        vec!["model", "solve", "--wl", "5", "--wr", "10", "--json"],
    ];
    for args in &cases {
        let (code, err) = run_into_full_disk(args);
        assert_eq!(code, Some(1), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("No space left on device"), "{args:?}: {err}");
    }
}

#[test]
fn a_closed_pipe_ends_without_a_word_on_stderr() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trackplan"))
        .args(["model", "fit"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_ne!(out.status.code(), Some(101));
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Runs `trackplan args...` with stdout and stderr on a pseudo-terminal (through util-linux
/// `script`); `None` when `script` is not installed.
fn run_on_a_terminal(args: &[&str]) -> Option<String> {
    let command = std::iter::once(env!("CARGO_BIN_EXE_trackplan"))
        .chain(args.iter().copied())
        .collect::<Vec<_>>()
        .join(" ");
    let out = Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::null())
        .output()
        .ok()?;
    assert!(out.status.success(), "{command}: {out:?}");
    Some(String::from_utf8_lossy(&out.stdout).into_owned())
}

#[test]
fn progress_shows_on_a_terminal_only_and_never_under_quiet() {
    let map = shipped("warehouse.yaml");
    // Piped stderr is not a terminal: no spinner, no control characters.
    for args in [vec!["model", "fit"], example_plan(&map).to_vec()] {
        let out = Command::new(env!("CARGO_BIN_EXE_trackplan"))
            .args(&args)
            .output()
            .unwrap();
        assert!(out.status.success(), "{args:?}");
        assert!(
            out.stderr.is_empty(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // Building the planner's tables takes a few tenths of a second, several spinner ticks.
    let plan = example_plan(&map);
    let Some(shown) = run_on_a_terminal(&plan) else {
        println!("note: skipping the terminal half: util-linux `script` is not installed");
        return;
    };
    assert!(shown.contains("building the planner's tables"), "{shown}");
    // --quiet is global: before or after the command.
    let before = [&["--quiet"][..], &plan[..]].concat();
    let after = [&plan[..], &["--quiet"][..]].concat();
    for args in [before, after] {
        let quiet = run_on_a_terminal(&args).unwrap();
        assert!(!quiet.contains("building the planner's tables"), "{quiet}");
        assert!(quiet.contains("segments"), "{quiet}");
    }
}
