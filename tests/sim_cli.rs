//! `trackplan plan --profile` and `trackplan simulate` as a user runs them.

mod support;

use support::cli::{run, shipped};

const README: [&str; 4] = ["--start", "2,3,1.5708", "--goal", "20,16,0"];

#[test]
fn plan_profile_json_has_the_documented_shape() {
    let map = shipped("warehouse.yaml");
    let mut args = vec!["plan", "--map", &map, "--profile", "--dt", "0.05", "--json"];
    args.extend(README);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let duration = v["stats"]["duration_s"].as_f64().unwrap();
    assert!(v["stats"]["energy_j"].as_f64().unwrap() > 0.0);
    let profile = v["profile"].as_array().unwrap();
    let reference = v["reference"].as_array().unwrap();
    for s in profile {
        for key in ["t", "wl", "wr", "torque_l", "torque_r"] {
            assert!(s[key].is_number(), "profile.{key}");
        }
    }
    for r in reference {
        for key in ["t", "x", "y", "yaw", "v", "w", "dv", "dw", "curvature"] {
            assert!(r[key].is_number(), "reference.{key}");
        }
    }
    // Samples every 50 ms from 0, plus the end; the last reference is the goal, at rest.
    assert_eq!(profile.len(), (duration / 0.05).floor() as usize + 2);
    let last = reference.last().unwrap();
    assert!((last["t"].as_f64().unwrap() - duration).abs() < 1e-9);
    assert!((last["x"].as_f64().unwrap() - 20.0).abs() < 0.1);
    assert!(last["v"].as_f64().unwrap().abs() < 1e-9);
}

#[test]
fn simulate_reports_every_metric_and_rejects_bad_perturbations() {
    let map = shipped("warehouse.yaml");
    let mut args = vec![
        "simulate",
        "--map",
        &map,
        "--json",
        "--perturb",
        "start=0.1/5",
    ];
    args.extend(README);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "max_cross_track_m",
        "rms_cross_track_m",
        "max_cross_track_after_3s_m",
        "final_position_error_m",
        "final_heading_error_rad",
        "saturated_fraction",
    ] {
        assert!(v[key].is_number(), "{key}");
    }
    assert!(v["collision_free"].is_boolean());
    // The 0.1 m start offset is the largest cross-track error, measured at t = 0.
    assert!((v["max_cross_track_m"].as_f64().unwrap() - 0.1).abs() < 0.02);

    let mut bad = vec!["simulate", "--map", &map, "--perturb", "mass=2"];
    bad.extend(README);
    let (code, _, err) = run(&bad);
    assert_eq!(code, 2);
    assert!(err.contains("unknown perturbation `mass`"), "{err}");
    assert_eq!(err.trim().lines().count(), 1);
}

#[test]
fn simulate_many_routes_gives_each_route_its_single_run_and_a_summary_of_them() {
    let map = shipped("warehouse.yaml");
    let pairs = shipped("warehouse_pairs.json");
    let perturb = "com=0.1,start=0.1/5,noise=0.01";
    let (code, out, err) = run(&[
        "simulate",
        "--map",
        &map,
        "--pairs",
        &pairs,
        "--count",
        "3",
        "--seed",
        "7",
        "--perturb",
        perturb,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let batch: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(batch["routes"], 3);
    let rows = batch["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    let keys = [
        "max_cross_track_m",
        "max_cross_track_after_3s_m",
        "final_position_error_m",
        "saturated_fraction",
    ];
    // Route i is the single run from its pair with seed 7 + i.
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&pairs).unwrap()).unwrap();
    for (i, row) in rows.iter().enumerate() {
        let pose = |p: &serde_json::Value| {
            let v: Vec<String> = p
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.to_string())
                .collect();
            v.join(",")
        };
        let (start, goal) = (pose(&file[i]["start"]), pose(&file[i]["goal"]));
        let seed = (7 + i).to_string();
        let (code, out, err) = run(&[
            "simulate",
            "--map",
            &map,
            "--start",
            &start,
            "--goal",
            &goal,
            "--seed",
            &seed,
            "--perturb",
            perturb,
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let single: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(row["seed"], 7 + i);
        for key in keys.iter().chain(&["collision_free", "path_length_m"]) {
            assert_eq!(row[key], single[key], "route {i}: {key}");
        }
    }
    // The summary is the rows' mean and maximum.
    let simulated: Vec<&serde_json::Value> = rows.iter().filter(|r| r["status"] == "ok").collect();
    assert_eq!(batch["simulated"], simulated.len());
    for key in keys {
        let values: Vec<f64> = simulated.iter().map(|r| r[key].as_f64().unwrap()).collect();
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let max = values.iter().copied().fold(f64::MIN, f64::max);
        let got = &batch["summary"][key];
        assert!(
            (got["mean"].as_f64().unwrap() - mean).abs() < 1e-12,
            "{key}"
        );
        assert_eq!(got["max"].as_f64().unwrap(), max, "{key}");
    }
    let collided = simulated
        .iter()
        .filter(|r| r["collision_free"] == false)
        .count();
    assert_eq!(batch["collisions"], collided);
}

#[test]
fn simulate_routes_refuse_single_route_options_and_report_unplannable_routes() {
    let map = shipped("warehouse.yaml");
    let pairs = shipped("warehouse_pairs.json");
    for extra in [
        &["--csv", "x.csv"][..],
        &["--svg", "x.svg"],
        &["--obstacle", "4,10,3.8,0.2"],
        &["--start", "2,3,0", "--goal", "20,16,0"],
    ] {
        let (code, _, err) =
            run(&[&["simulate", "--map", &map, "--pairs", &pairs][..], extra].concat());
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains("cannot be used with"), "{extra:?}: {err}");
    }
    let (code, _, err) = run(&["simulate", "--map", &map]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = run(&["simulate", "--map", &map, "--start", "2,3,0"]);
    assert_eq!(code, 2, "{err}");
    // A route into a wall is a row with the planner's reason, not the end of the batch.
    let file = support::scratch("sim-routes").join("pairs.json");
    std::fs::write(
        &file,
        r#"[{"start": [2, 3, 1.5708], "goal": [20, 16, 0]},
            {"start": [2, 3, 1.5708], "goal": [5, 2.5, 0]}]"#,
    )
    .unwrap();
    let file = file.to_str().unwrap();
    let (code, out, err) = run(&["simulate", "--map", &map, "--pairs", file, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["simulated"], 1);
    assert_eq!(v["rows"][0]["status"], "ok");
    assert_eq!(v["rows"][1]["status"], "goal_occupied");
    assert!(v["rows"][1]["message"].as_str().unwrap().contains("goal"));
    let (code, _, err) = run(&["simulate", "--map", &map, "--pairs", "/nonexistent.json"]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn a_plant_vehicle_is_the_robot_and_open_loop_drives_without_feedback() {
    let map = shipped("warehouse.yaml");
    let sim = |extra: &[&str]| {
        let mut args = vec!["simulate", "--map", &map, "--json"];
        args.extend(README);
        args.extend(extra);
        let (code, out, err) = run(&args);
        assert_eq!(code, 0, "{extra:?}: {err}");
        serde_json::from_str::<serde_json::Value>(&out).unwrap()
    };
    // A plant whose friction and sprocket radius differ from the planned vehicle's is the
    // same robot as the planned vehicle perturbed by those factors.
    let default = include_str!("../src/model/default_vehicle.toml");
    let plant = default
        .lines()
        .map(|l| match l.split('=').next().map(str::trim) {
            Some("friction") => "friction = 0.42".to_string(),
            Some("sprocket_radius") => "sprocket_radius = 0.0515".to_string(),
            _ => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    let file = support::scratch("plant-vehicle").join("plant.toml");
    std::fs::write(&file, plant).unwrap();
    let file = file.to_str().unwrap();
    let keys = [
        "max_cross_track_m",
        "rms_cross_track_m",
        "final_position_error_m",
        "final_heading_error_rad",
        "saturated_fraction",
    ];
    for controller in ["full", "open-loop"] {
        let perturbed = sim(&[
            "--controller",
            controller,
            "--perturb",
            "friction=0.7,radius=1.03",
        ]);
        let on_plant = sim(&["--controller", controller, "--plant-vehicle", file]);
        for key in keys {
            let (a, b) = (
                perturbed[key].as_f64().unwrap(),
                on_plant[key].as_f64().unwrap(),
            );
            assert!(
                (a - b).abs() <= 1e-9 * a.abs().max(1e-3),
                "{controller} {key}: {a} vs {b}"
            );
        }
    }
    // Open loop, the profile alone nearly reaches the goal on the planned vehicle and misses
    // by far on the perturbed one, which feedback corrects.
    let final_error = |v: &serde_json::Value| v["final_position_error_m"].as_f64().unwrap();
    let open = sim(&["--controller", "open-loop"]);
    assert!(final_error(&open) < 0.1, "{open}");
    assert_eq!(open["saturated_fraction"], 0.0);
    let open_off = sim(&["--controller", "open-loop", "--plant-vehicle", file]);
    let closed_off = sim(&["--plant-vehicle", file]);
    assert!(final_error(&open_off) > 0.3, "{open_off}");
    assert!(final_error(&closed_off) < 0.05, "{closed_off}");
    // Replanning needs feedback; a plant profile that does not load is one line.
    let mut args = vec!["simulate", "--map", &map, "--controller", "open-loop"];
    args.extend(README);
    let (code, _, err) = run(&[&args[..], &["--obstacle", "4,10,3.8,0.2"]].concat());
    assert_ne!(code, 0);
    assert!(err.contains("feedback"), "{err}");
    let (code, _, err) = run(&[&args[..], &["--plant-vehicle", "/nonexistent.toml"]].concat());
    assert_ne!(code, 0);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn simulate_monitor_reports_its_events_and_is_not_for_obstacles() {
    let map = shipped("warehouse.yaml");
    let mut args = vec![
        "simulate",
        "--map",
        &map,
        "--monitor",
        "--json",
        "--perturb",
        "com=0.1",
    ];
    args.extend(README);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["slowdowns", "stops", "replans"] {
        assert!(v["monitor"][key].is_u64(), "{key}: {v}");
    }
    assert!(v["monitor"]["slowdowns"].as_u64().unwrap() > 0, "{v}");
    let (code, _, err) = run(&[&args[..], &["--obstacle", "4,10,3.8,0.2"]].concat());
    assert_eq!(code, 2, "{err}");
}

#[test]
fn a_tricycle_drives_every_warehouse_route_and_refuses_the_tracked_options() {
    let map = shipped("warehouse.yaml");
    let pairs = shipped("warehouse_pairs.json");
    let tricycle = "vehicles/tricycle.toml";
    // The long footprint's search from the confined start needs about half the default
    // budget alone; a generous one keeps the test free of the machine's load.
    let batch = [
        "simulate",
        "--map",
        &map,
        "--pairs",
        &pairs,
        "--vehicle",
        tricycle,
    ];
    let (code, out, err) = run(&[&batch[..], &["--time-budget-ms", "10000", "--json"]].concat());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // Every route, pivots and reversals included, stays within a centimetre of its path.
    assert_eq!(v["simulated"], 8, "{out}");
    assert_eq!(v["collisions"], 0, "{out}");
    for key in ["max_cross_track_m", "final_position_error_m"] {
        let worst = v["summary"][key]["max"].as_f64().unwrap();
        assert!(worst <= 0.01, "{key}: {worst}");
    }
    let single = ["simulate", "--map", &map, "--vehicle", tricycle];
    let single = [&single[..], &README[..]].concat();
    for (extra, named) in [
        (
            &["--plant-vehicle", "vehicles/tracked.toml"][..],
            "--plant-vehicle",
        ),
        (&["--monitor"], "--monitor"),
        (&["--obstacle", "4,10,3.8,0.2"], "--obstacle"),
        (&["--controller", "open-loop"], "open-loop"),
        (&["--perturb", "com=0.1"], "com"),
        (&["--perturb", "friction=1.2"], "friction"),
    ] {
        let (code, _, err) = run(&[&single[..], extra].concat());
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(err.contains(named), "{extra:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{extra:?}: {err}");
    }
}
