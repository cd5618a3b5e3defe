//! Calibration as a user runs it: log three routes of a loaded robot with `simulate --csv`,
//! calibrate, then drive six Nav2 routes open loop on that robot with the calibrated and the
//! uncalibrated profile.

mod support;

use support::cli::{run, shipped};
use support::data::bench_data;

const PLANT: &str = "com=0.1,friction=0.7";

/// Three warehouse routes (the shipped pairs file's first, seventh and eighth) driven by the
/// loaded robot, as CSV logs in `dir`.
fn log_routes(dir: &std::path::Path) -> Vec<String> {
    let map = shipped("warehouse.yaml");
    let routes = [
        ("2,3,1.5708", "20,16,0"),
        ("28,3,3.1416", "6,16,1.5708"),
        ("27,10,1.5708", "15,10,3.1416"),
    ];
    routes
        .iter()
        .enumerate()
        .map(|(i, (start, goal))| {
            let csv = dir.join(format!("log{i}.csv")).display().to_string();
            let args = [
                "simulate",
                "--map",
                &map,
                "--start",
                start,
                "--goal",
                goal,
                "--perturb",
                PLANT,
                "--csv",
                &csv,
                "--quiet",
            ];
            let (code, _, err) = run(&args);
            assert_eq!(code, 0, "{err}");
            csv
        })
        .collect()
}

/// Mean and per-route open-loop final position error (m) on `pairs` when the planner and
/// profile use `vehicle` and the robot is the shipped tracked vehicle with [`PLANT`].
fn open_loop_miss(map: &str, pairs: &str, vehicle: &str) -> (f64, Vec<f64>) {
    let plant = "vehicles/tracked.toml";
    let args = [
        "simulate",
        "--map",
        map,
        "--pairs",
        pairs,
        "--count",
        "6",
        "--controller",
        "open-loop",
        "--vehicle",
        vehicle,
        "--plant-vehicle",
        plant,
        "--perturb",
        PLANT,
        "--json",
        "--quiet",
    ];
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let rows: Vec<f64> = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["final_position_error_m"].as_f64().unwrap())
        .collect();
    assert_eq!(rows.len(), 6);
    (
        v["summary"]["final_position_error_m"]["mean"]
            .as_f64()
            .unwrap(),
        rows,
    )
}

#[test]
fn a_calibrated_profile_drives_a_loaded_robot_open_loop_five_times_closer() {
    let dir = support::scratch("calibrate-routes");
    let logs = log_routes(&dir);
    let out = dir.join("calibrated.toml").display().to_string();
    let mut args = vec!["model", "calibrate", "--out", &out, "--json"];
    for log in &logs {
        args.extend(["--log", log]);
    }
    let (code, stdout, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for e in report["estimates"].as_array().unwrap() {
        assert_eq!(e["identified"], true, "{e}");
    }
    let replays = report["replays"].as_array().unwrap();
    assert_eq!(replays.len(), 3);
    // The profile names what it is and parses back.
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("# Calibrated by `trackplan model calibrate` from 3 driving log(s)"));
    let vehicle = trackplan::model::Vehicle::from_file(&out).unwrap();
    assert!(vehicle.turning.unwrap().icr_offset > 0.1);

    let (Some(map), Some(pairs)) = (
        bench_data("nav2/100by100_20.yaml"),
        bench_data("nav2/pairs_20.json"),
    ) else {
        return;
    };
    let (map, pairs) = (map.display().to_string(), pairs.display().to_string());
    let (base, base_rows) = open_loop_miss(&map, &pairs, "vehicles/tracked.toml");
    let (calibrated, rows) = open_loop_miss(&map, &pairs, &out);
    eprintln!("open-loop final error: base {base:.3} m {base_rows:.3?}, calibrated {calibrated:.3} m {rows:.3?}");
    assert!(
        calibrated <= 0.2 * base,
        "calibrated {calibrated} m against {base} m uncalibrated"
    );
    // Route by route it is closer too.
    for (c, b) in rows.iter().zip(&base_rows) {
        assert!(c < b, "{c} m calibrated against {b} m");
    }
}

#[test]
fn short_or_malformed_logs_exit_with_one_line_and_write_nothing() {
    let dir = support::scratch("calibrate-bad");
    let short = dir.join("short.csv");
    let mut text = String::from("t,x,y,yaw,wl,wr\n");
    for i in 0..200 {
        let t = i as f64 * 0.01;
        text += &format!("{t},{},0,0,10,10\n", 0.5 * t);
    }
    std::fs::write(&short, &text).unwrap();
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "t,x,y,yaw,wl,wr\n0,0,0,0,1,1\n0.1,0,zero,0,1,1\n").unwrap();
    let out = dir.join("out.toml");
    for (log, expected) in [
        (&short, "usable samples covering"),
        (&bad, "bad.csv:3: y = `zero` is not a number"),
    ] {
        let (code, stdout, err) = run(&[
            "model",
            "calibrate",
            "--log",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_ne!(code, 0);
        assert!(stdout.is_empty(), "{stdout}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(expected), "{err}");
        assert!(!out.exists());
    }
    let (code, _, err) = run(&[
        "model",
        "calibrate",
        "--log",
        "/no/such.csv",
        "--out",
        "x.toml",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("cannot read --log /no/such.csv"), "{err}");
}
