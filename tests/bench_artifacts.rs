//! `bench --ompl-log` and `bench --svg-dir`: the log, read by a parser written here from
//! OMPL's grammar of the format, says what the bench's JSON says; OMPL's own script turns it
//! into a database when it is installed; the pictures are the ones promised.

mod support;

use serde_json::Value as Json;
use std::collections::HashMap;
use std::path::Path;
use std::process::Command;
use support::cli::bench_on_warehouse;

/// Five plans, a goal inside a shelf and a start inside a wall.
const PAIRS: &str = r#"[{"start": [2, 3, 1.5708], "goal": [20, 16, 0]},
 {"start": [20, 16, 0], "goal": [2, 3, 0]},
 {"start": [2, 3, 1.5708], "goal": [8, 17.5, 0]},
 {"start": [15, 10, 0], "goal": [25, 10, 3.1416]},
 {"start": [15, 10, 1.5708], "goal": [15, 4, 1.5708]},
 {"start": [2, 16, 0], "goal": [28, 3, 0]},
 {"start": [15, 8, 0], "goal": [15, 12, 0]}]"#;

/// A log as OMPL's grammar describes it.
#[derive(Debug, Default)]
struct Log {
    header: HashMap<&'static str, String>,
    enums: HashMap<String, Vec<String>>,
    planners: Vec<Planner>,
}

#[derive(Debug, Default)]
struct Planner {
    name: String,
    common: Vec<String>,
    properties: Vec<(String, String)>,
    runs: Vec<Vec<String>>,
}

/// The `n` of a line `<n> <suffix>`.
fn count(line: &str, suffix: &str) -> usize {
    let n = line
        .strip_suffix(suffix)
        .unwrap_or_else(|| panic!("`{line}` does not end in `{suffix}`"));
    n.trim().parse().unwrap()
}

fn parse(text: &str) -> Log {
    let mut lines = text.lines();
    let mut next = || lines.next().expect("the log ends early");
    let mut log = Log::default();
    let version = next();
    assert!(version.contains(" version "), "{version}");
    let keyed = [
        ("experiment", "Experiment "),
        ("host", "Running on "),
        ("date", "Starting at "),
    ];
    for (key, prefix) in keyed {
        let line = next();
        log.header
            .insert(key, line.strip_prefix(prefix).unwrap().into());
    }
    assert_eq!(next(), "<<<|");
    let mut setup = Vec::new();
    loop {
        match next() {
            "|>>>" => break,
            line => setup.push(line.to_string()),
        }
    }
    log.header.insert("setup", setup.join("\n"));
    let numbered = [
        ("seed", " is the random seed"),
        ("time limit", " seconds per run"),
        ("memory limit", " MB per run"),
        ("runs", " runs per planner"),
        ("total time", " seconds spent to collect the data"),
    ];
    for (key, suffix) in numbered {
        let line = next();
        log.header
            .insert(key, line.strip_suffix(suffix).unwrap().into());
    }
    for _ in 0..count(next(), " enum types") {
        let mut fields = next().split('|').map(String::from);
        let name = fields.next().unwrap();
        log.enums.insert(name, fields.collect());
    }
    for _ in 0..count(next(), " planners") {
        let mut p = Planner {
            name: next().into(),
            ..Planner::default()
        };
        for _ in 0..count(next(), " common properties") {
            p.common.push(next().into());
        }
        for _ in 0..count(next(), " properties for each run") {
            let (name, kind) = next().rsplit_once(' ').unwrap();
            p.properties.push((name.into(), kind.into()));
        }
        for _ in 0..count(next(), " runs") {
            // Every field is followed by "; ", so the last piece is empty.
            let row: Vec<String> = next().split("; ").map(String::from).collect();
            assert_eq!(row.last().map(String::as_str), Some(""));
            p.runs.push(row[..row.len() - 1].to_vec());
        }
        assert_eq!(next(), ".");
        log.planners.push(p);
    }
    assert!(lines.next().is_none(), "text after the last planner");
    log
}

/// One bench run for the whole file, with both outputs: its JSON and its scratch folder.
fn bench() -> &'static (Json, std::path::PathBuf) {
    static RUN: std::sync::OnceLock<(Json, std::path::PathBuf)> = std::sync::OnceLock::new();
    RUN.get_or_init(|| run_bench("bench-artifacts"))
}

fn run_bench(name: &str) -> (Json, std::path::PathBuf) {
    let dir = support::scratch(name);
    let log = dir.join("bench.log");
    let pictures = dir.join("svg");
    let extra = [
        "--json",
        "--no-reference",
        "--ompl-log",
        log.to_str().unwrap(),
        "--svg-dir",
        pictures.to_str().unwrap(),
    ];
    let (code, out, err) = bench_on_warehouse(name, PAIRS, &extra);
    assert_eq!(code, 0, "{err}");
    (serde_json::from_str(&out).unwrap(), dir)
}

fn field(row: &[String], props: &[(String, String)], name: &str) -> Option<f64> {
    let i = props.iter().position(|(n, _)| n == name).unwrap();
    (!row[i].is_empty()).then(|| row[i].parse().unwrap())
}

#[test]
fn the_ompl_log_says_what_the_bench_json_says() {
    let (json, dir) = bench();
    let log = parse(&std::fs::read_to_string(dir.join("bench.log")).unwrap());
    let rows = json["rows"].as_array().unwrap();
    assert_eq!(log.header["runs"], rows.len().to_string());
    assert_eq!(log.header["time limit"], "1");
    assert!(log.header["experiment"].starts_with("trackplan_bench_warehouse"));
    assert_eq!(log.planners.len(), 1);
    let p = &log.planners[0];
    assert_eq!(p.name, "trackplan_fitted_tracked");
    assert_eq!(p.runs.len(), rows.len());
    let statuses = &log.enums["status"];
    let types: HashMap<&str, &str> = p
        .properties
        .iter()
        .map(|(n, t)| (n.as_str(), t.as_str()))
        .collect();
    assert_eq!(
        (types["time"], types["solved"], types["status"]),
        ("REAL", "BOOLEAN", "ENUM")
    );
    let same = |a: Option<f64>, b: &Json| match (a, b.as_f64()) {
        (Some(a), Some(b)) => (a - b).abs() <= 1e-12 * b.abs().max(1.0),
        (None, None) => true,
        _ => false,
    };
    for (run, row) in p.runs.iter().zip(rows) {
        let get = |name: &str| field(run, &p.properties, name);
        let ok = row["status"] == "ok";
        assert_eq!(get("solved"), Some(if ok { 1.0 } else { 0.0 }));
        let status = get("status").unwrap() as usize;
        assert_eq!(statuses[status], row["status"].as_str().unwrap());
        let time = get("time").unwrap();
        if ok {
            let ms = row["planning_ms"].as_f64().unwrap();
            assert!((time - ms / 1000.0).abs() < 1e-12, "{time} s vs {ms} ms");
        } else {
            assert!(
                (0.0..1.0).contains(&time),
                "a failed call's own time, {time} s"
            );
        }
        let pairs = [
            ("solution length", "length"),
            ("solution clearance", "min_clearance"),
            ("solution smoothness", "bending_energy"),
            ("solution segments", "segments"),
            ("pivot angle", "pivot_angle"),
            ("reference length", "lower_bound"),
        ];
        for (log_name, json_name) in pairs {
            assert!(
                same(get(log_name), &row[json_name]),
                "{log_name} vs {json_name}: {row}"
            );
        }
        if ok {
            assert!(same(get("cusps"), &row["cusps"]));
        }
    }
}

/// `ompl_benchmark_statistics` if it runs here (`pip install ompl` installs it).
fn ompl_statistics() -> Option<&'static str> {
    let name = "ompl_benchmark_statistics";
    let runs = Command::new(name)
        .arg("--help")
        .output()
        .is_ok_and(|o| o.status.success());
    if !runs {
        println!("note: skipping: {name} is not installed (pip install ompl)");
        eprintln!("note: skipping: {name} is not installed (pip install ompl)");
    }
    runs.then_some(name)
}

/// `query` on the SQLite database `db`, through Python's sqlite3, as JSON rows.
fn sql(db: &Path, query: &str) -> Json {
    let script = "import json, sqlite3, sys\n\
                  rows = sqlite3.connect(sys.argv[1]).execute(sys.argv[2]).fetchall()\n\
                  print(json.dumps(rows))";
    let out = Command::new("python3")
        .args(["-c", script, db.to_str().unwrap(), query])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn ompl_benchmark_statistics_turns_the_log_into_a_database() {
    let Some(statistics) = ompl_statistics() else {
        return;
    };
    let (json, dir) = bench();
    let db = dir.join("bench.db");
    let out = Command::new(statistics)
        .arg(dir.join("bench.log"))
        .arg("-d")
        .arg(&db)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = json["rows"].as_array().unwrap();
    let solved = rows.iter().filter(|r| r["status"] == "ok").count();
    let counts = sql(&db, "SELECT COUNT(*), SUM(solved) FROM runs");
    assert_eq!(counts, serde_json::json!([[rows.len(), solved]]));
    let experiment = sql(&db, "SELECT runcount, timelimit FROM experiments");
    assert_eq!(experiment, serde_json::json!([[rows.len(), 1.0]]));
    let lengths = sql(&db, "SELECT solution_length FROM runs ORDER BY id");
    for (got, row) in lengths.as_array().unwrap().iter().zip(rows) {
        assert_eq!(got[0], row["length"]);
    }
    let enums = sql(
        &db,
        "SELECT description FROM enums WHERE name = 'status' AND value = 0",
    );
    assert_eq!(enums, serde_json::json!([["ok"]]));
}

#[test]
fn svg_dir_holds_each_failure_the_slowest_plans_and_a_histogram() {
    let (json, dir) = bench();
    let rows = json["rows"].as_array().unwrap();
    let pictures = dir.join("svg");
    let mut names: Vec<String> = std::fs::read_dir(&pictures)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut expected = vec!["planning_times.svg".to_string()];
    for (i, _) in rows.iter().enumerate().filter(|(_, r)| r["status"] != "ok") {
        expected.push(format!("failed_pair_{i}.svg"));
    }
    // The five slowest successful plans by the JSON's planning times, slowest first.
    let mut ok: Vec<(usize, f64)> = rows
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r["planning_ms"].as_f64().map(|t| (i, t)))
        .collect();
    ok.sort_by(|a, b| b.1.total_cmp(&a.1));
    for (rank, (i, _)) in ok.iter().take(5).enumerate() {
        expected.push(format!("slowest_{}_pair_{i}.svg", rank + 1));
    }
    expected.sort();
    assert_eq!(names, expected);
    for name in &names {
        let text = std::fs::read_to_string(pictures.join(name)).unwrap();
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{name}"
        );
    }
    let failed = std::fs::read_to_string(pictures.join("failed_pair_2.svg")).unwrap();
    assert!(failed.contains("pair 2: goal_occupied"));
}
