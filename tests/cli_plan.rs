//! `trackplan plan` and `trackplan bench` as a user runs them.

mod support;

use support::cli::{bench_on_warehouse, example_plan, run, shipped};

use std::process::Command;

#[test]
fn plan_json_has_the_documented_shape() {
    let map = shipped("warehouse.yaml");
    let (code, out, err) = run(&[&example_plan(&map)[..], &["--json"]].concat());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "ok");
    let segs = v["segments"].as_array().unwrap();
    assert!(!segs.is_empty());
    for s in segs {
        for key in ["x", "y", "yaw", "length", "curvature", "direction"] {
            assert!(s[key].is_number(), "{key} in {s}");
        }
        assert!(["line", "arc", "pivot", "transition"].contains(&s["kind"].as_str().unwrap()));
    }
    let poses = v["poses"].as_array().unwrap();
    assert!(poses.iter().all(|p| p.as_array().unwrap().len() == 3));
    for key in [
        "planning_ms",
        "expansions",
        "length",
        "cusps",
        "min_clearance",
    ] {
        assert!(v["stats"][key].is_number(), "stats.{key}");
    }
    // The path ends at the goal.
    let last = poses.last().unwrap();
    assert!((last[0].as_f64().unwrap() - 20.0).abs() < 0.1);
    assert!((last[1].as_f64().unwrap() - 16.0).abs() < 0.1);
}

#[test]
fn plan_errors_exit_non_zero_with_one_line_and_json_status() {
    let map = shipped("warehouse.yaml");
    let cases: Vec<Vec<&str>> = vec![
        vec!["plan", "--map", &map, "--start", "2,3", "--goal", "20,16,0"],
        vec![
            "plan", "--map", &map, "--start", "2,3,nan", "--goal", "20,16,0",
        ],
        vec![
            "plan", "--map", &map, "--start", "2,3,0", "--goal", "200,16,0",
        ],
        vec![
            "plan", "--map", &map, "--start", "5,2.5,0", "--goal", "20,16,0",
        ],
        vec![
            "plan", "--map", &map, "--start", "2,3,0", "--goal", "20,16,0", "--mode", "fly",
        ],
        vec![
            "plan", "--map", &map, "--start", "2,3,0", "--goal", "20,16,0", "--model", "x",
        ],
        vec![
            "plan",
            "--map",
            "/nonexistent.yaml",
            "--start",
            "2,3,0",
            "--goal",
            "20,16,0",
        ],
        vec![
            "plan",
            "--map",
            &map,
            "--start",
            "2,3,0",
            "--goal",
            "20,16,0",
            "--time-budget-ms",
            "0",
        ],
    ];
    for args in &cases {
        let (code, out, err) = run(args);
        assert_ne!(code, 0, "{args:?}");
        assert!(out.is_empty(), "{args:?}: {out}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
    let (code, out, _) = run(&[
        "plan", "--map", &map, "--start", "2,3,0", "--goal", "200,16,0", "--json",
    ]);
    assert_ne!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "goal_outside_map");
}

#[test]
fn a_start_too_fast_to_stop_is_an_error_or_with_stop_when_blocked_a_stopping_plan() {
    // Facing the aisle's end wall 0.6 m ahead at 0.9 m/s: braking takes about 0.9 m.
    let map = shipped("warehouse.yaml");
    let args = [
        "plan",
        "--map",
        &map,
        "--start",
        "2,3,1.5708",
        "--goal",
        "20,16,0",
        "--start-speed",
        "0.9",
        "--json",
    ];
    let (code, out, err) = run(&args);
    assert_ne!(code, 0);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "cannot_stop");
    assert!(!v["stopping"].as_array().unwrap().is_empty());
    let (code, out, err) = run(&[&args[..], &["--stop-when-blocked", "--profile"]].concat());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "ok");
    assert_eq!(v["stats"]["stopping"], true);
    let reference = v["reference"].as_array().unwrap();
    assert_eq!(reference[0]["v"], 0.9);
    assert_eq!(reference.last().unwrap()["v"], 0.0);
    let last = v["profile"].as_array().unwrap().last().unwrap().clone();
    assert_eq!(
        (last["wl"].clone(), last["wr"].clone()),
        (0.0.into(), 0.0.into())
    );
    // The flag is for a moving start only.
    let (code, _, err) = run(&[&example_plan(&map)[..], &["--stop-when-blocked"]].concat());
    assert_ne!(code, 0);
    assert!(err.contains("--start-speed"), "{err}");
}

#[test]
fn bench_json_summarises_every_pair() {
    let pairs = r#"[{"start": [2, 3, 1.5708], "goal": [20, 16, 0]},
                    {"start": [2, 3, 0], "goal": [28.5, 10, 1.5708]},
                    {"start": [5, 2.5, 0], "goal": [20, 16, 0]}]"#;
    let (code, out, err) = bench_on_warehouse("plan-bench", pairs, &["--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let s = &v["summary"];
    assert_eq!(s["pairs"], 3);
    // The third start is inside a rack.
    assert!((s["success_rate"].as_f64().unwrap() - 2.0 / 3.0).abs() < 1e-9);
    for key in [
        "time_ms_mean",
        "time_ms_median",
        "time_ms_p95",
        "time_ms_max",
        "length_mean",
        "lower_bound_mean",
        "reference_sign_changes_mean",
        "cusps_mean",
    ] {
        assert!(s[key].is_number(), "summary.{key}: {s}");
    }
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[2]["status"], "start_occupied");
    for r in &rows[..2] {
        let (len, lb) = (
            r["length"].as_f64().unwrap(),
            r["lower_bound"].as_f64().unwrap(),
        );
        assert!(
            len >= lb * 0.98,
            "a path shorter than the 2D reference: {len} < {lb}"
        );
    }
    let map = shipped("warehouse.yaml");
    let (code, _, err) = run(&["bench", "--map", &map, "--pairs", "/nonexistent.json"]);
    assert_ne!(code, 0);
    assert_eq!(err.trim_end().lines().count(), 1);
}

#[test]
fn a_closed_output_pipe_ends_quietly_not_with_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_trackplan"))
        .args(["model", "fit"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    // Rust's panic exit code is 101; a broken pipe must not look like a crash.
    assert_ne!(out.status.code(), Some(101));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"));
}
