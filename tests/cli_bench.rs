//! `trackplan bench`: summaries computed from its own rows by the usual definitions, its
//! inputs, its CSV and its exit status.

mod support;

use serde_json::Value;
use support::cli::{bench_on_warehouse, run, shipped};
use support::{scratch, write};

/// One real plan and one start == goal pair (0 m path, 0 m reference: no ratio).
const TWO_PAIRS: &str = r#"[{"start": [2, 3, 1.5708], "goal": [20, 16, 0]},
                            {"start": [2, 3, 1.5708], "goal": [2, 3, 1.5708]}]"#;

/// `bench --json` on [`TWO_PAIRS`] (in the scratch directory `name`) with `extra` arguments.
fn bench_json(name: &str, extra: &[&str]) -> Value {
    let mut args = vec!["--json"];
    args.extend(extra);
    let (code, out, err) = bench_on_warehouse(name, TWO_PAIRS, &args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).unwrap()
}

#[test]
fn a_start_equal_to_goal_pair_is_left_out_of_the_ratio_and_the_median_of_two_is_their_midpoint() {
    let v = bench_json("bench-ratio", &[]);
    let rows = v["rows"].as_array().unwrap();
    let s = &v["summary"];
    assert_eq!(rows[1]["status"], "ok");
    // The one defined ratio is the mean.
    let ratio = rows[0]["length"].as_f64().unwrap() / rows[0]["lower_bound"].as_f64().unwrap();
    let mean = s["length_ratio_mean"].as_f64().expect("a number, not null");
    assert!((mean - ratio).abs() < 1e-12, "{mean} vs {ratio}");
    let (t0, t1) = (
        rows[0]["planning_ms"].as_f64().unwrap(),
        rows[1]["planning_ms"].as_f64().unwrap(),
    );
    let median = s["time_ms_median"].as_f64().unwrap();
    assert!(
        (median - 0.5 * (t0 + t1)).abs() < 1e-9,
        "{median} vs {t0}, {t1}"
    );
}

#[test]
fn stage_times_and_expansions_are_the_means_of_the_rows_and_fit_in_the_plan_time() {
    let v = bench_json("bench-stages", &["--no-reference"]);
    let rows = v["rows"].as_array().unwrap();
    let s = &v["summary"];
    let stages = [
        "prepare", "reuse", "search", "shortcut", "relax", "smooth", "verify",
    ];
    for row in rows {
        let ms = &row["stage_ms"];
        let sum: f64 = stages.iter().map(|k| ms[k].as_f64().unwrap()).sum();
        // The stages run inside the plan, one after the other.
        assert!(sum <= row["planning_ms"].as_f64().unwrap() + 1e-9, "{row}");
    }
    // The real plan searched; the start == goal pair did not need to.
    assert!(rows[0]["expansions"].as_u64().unwrap() > 0);
    assert!(rows[0]["stage_ms"]["search"].as_f64().unwrap() > 0.0);
    for key in stages {
        let mean = rows
            .iter()
            .map(|r| r["stage_ms"][key].as_f64().unwrap())
            .sum::<f64>()
            / rows.len() as f64;
        let got = s["stage_ms_mean"][key].as_f64().unwrap();
        assert!((got - mean).abs() < 1e-9, "{key}: {got} vs {mean}");
    }
    let expansions = rows
        .iter()
        .map(|r| r["expansions"].as_f64().unwrap())
        .sum::<f64>()
        / rows.len() as f64;
    assert!((s["expansions_mean"].as_f64().unwrap() - expansions).abs() < 1e-9);
}

#[test]
fn no_reference_skips_the_2d_reference_and_csv_has_one_row_per_pair() {
    let csv = scratch("bench-csv-out").join("rows.csv");
    let v = bench_json(
        "bench-csv",
        &["--no-reference", "--csv", csv.to_str().unwrap()],
    );
    let rows = v["rows"].as_array().unwrap();
    assert!(rows.iter().all(|r| r["lower_bound"].is_null()));
    assert!(v["summary"]["length_ratio_mean"].is_null());
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + rows.len());
    let header: Vec<&str> = lines[0].split(',').collect();
    let length_col = header.iter().position(|h| *h == "length").unwrap();
    let status_col = header.iter().position(|h| *h == "status").unwrap();
    for (line, row) in lines[1..].iter().zip(rows) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len());
        assert_eq!(cells[status_col], row["status"].as_str().unwrap());
        let len: f64 = cells[length_col].parse().unwrap();
        assert!((len - row["length"].as_f64().unwrap()).abs() < 1e-9);
    }
}

#[test]
fn text_output_is_a_table_with_a_header_and_a_summary_line_not_json() {
    let (code, out, err) = bench_on_warehouse("bench-text", TWO_PAIRS, &["--no-reference"]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 5, "{out}");
    assert!(lines[0].contains("status") && lines[0].contains("length m"));
    assert!(lines[3].starts_with("2 pairs, 100.0 % succeeded"), "{out}");
    assert!(lines[4].starts_with("stage ms mean (plans that succeeded): prepare "));
    assert!(lines[4].contains("search ") && lines[4].contains("; expansions mean "));
    assert!(!out.contains('{'), "{out}");
}

#[test]
fn min_success_turns_a_failed_pair_into_exit_status_1() {
    // The second start is inside a rack: 50 % succeed.
    let half = r#"[{"start": [2, 3, 1.5708], "goal": [20, 16, 0]},
                   {"start": [5, 2.5, 0], "goal": [20, 16, 0]}]"#;
    let with = |r: &str| {
        let extra = ["--no-reference", "--min-success", r, "--json"];
        bench_on_warehouse("bench-half", half, &extra)
    };
    let (code, out, err) = with("0.6");
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("50.0 %"), "{err}");
    // The report is still printed.
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["summary"]["success_rate"], 0.5);
    assert_eq!(with("0.5").0, 0);
    let (code, _, err) = with("1.5");
    assert_eq!(code, 2);
    assert!(
        err.contains("--min-success") && err.contains("between 0 and 1"),
        "{err}"
    );
}

#[test]
fn bad_pairs_files_and_missing_inputs_are_one_line_errors() {
    let map = shipped("warehouse.yaml");
    let d = scratch("bench-bad");
    let unknown_key = write(
        &d,
        "extra.json",
        r#"[{"start": [2, 3, 0], "goal": [20, 16, 0], "tolerance": 1}]"#,
    );
    let huge_yaw = write(
        &d,
        "yaw.json",
        r#"[{"start": [2, 3, 1e300], "goal": [20, 16, 0]}]"#,
    );
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "bench",
                "--map",
                &map,
                "--pairs",
                unknown_key.to_str().unwrap(),
            ],
            "unknown field `tolerance`",
        ),
        (
            vec![
                "bench",
                "--map",
                &map,
                "--pairs",
                huge_yaw.to_str().unwrap(),
            ],
            "1e4",
        ),
        (vec!["bench", "--map", &map], "--pairs"),
        (
            vec![
                "bench", "--map", &map, "--pairs", "a.json", "--scen", "b.scen",
            ],
            "cannot be used with",
        ),
    ];
    for (args, needle) in cases {
        let (code, out, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}: {out}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    // The usage says one of the two is required.
    let (_, help, _) = run(&["bench", "--help"]);
    assert!(help.contains("<--pairs <FILE>|--scen <FILE>>"), "{help}");
}

#[test]
fn a_start_speed_plans_every_pair_in_motion_and_a_bad_one_is_one_line() {
    // The README start faces up its aisle: at 0.5 m/s straight on, the plan continues.
    let pairs = r#"[{"start": [2, 3, 1.5708], "goal": [20, 16, 0]},
                    {"start": [2, 3, 1.5708], "goal": [2, 12, 1.5708]}]"#;
    let (code, out, err) = bench_on_warehouse(
        "bench-moving",
        pairs,
        &["--json", "--no-reference", "--start-speed", "0.5"],
    );
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let rows = v["rows"].as_array().unwrap();
    assert!(rows.iter().all(|r| r["status"] == "ok"), "{rows:?}");
    // From rest, the same pairs make other (shorter-beginning) plans.
    let (_, rest, _) = bench_on_warehouse("bench-rest", pairs, &["--json", "--no-reference"]);
    let rest: Value = serde_json::from_str(&rest).unwrap();
    assert_ne!(rows[0]["length"], rest["rows"][0]["length"]);
    // A state the tracks cannot drive is refused before any plan, in one line.
    let (code, _, err) = bench_on_warehouse(
        "bench-moving-bad",
        pairs,
        &["--start-speed", "5", "--start-curvature", "2"],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--start-speed, --start-curvature"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
