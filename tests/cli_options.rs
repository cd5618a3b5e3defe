//! The options a user expects on `plan` and `map check`: goal tolerance, unknown cells,
//! sensor points, writing the path, a pivot's angle, a vehicle's footprint, poses off the map.

mod support;

use serde_json::Value;
use std::f64::consts::FRAC_PI_2;
use support::cli::{example_plan, run, shipped};
use support::{scratch, write};

/// The start yaw as typed on the command line (`1.5708`, not exactly pi/2).
#[allow(clippy::approx_constant)]
const TYPED_NORTH: f64 = 1.5708;

fn ok_json(args: &[&str]) -> Value {
    let (code, out, err) = run(args);
    assert_eq!(code, 0, "{args:?}: {err}");
    serde_json::from_str(&out).unwrap()
}

fn refused(args: &[&str]) -> String {
    let (code, _, err) = run(args);
    assert_eq!(code, 2, "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

#[test]
fn map_check_outside_the_map_is_an_error_on_every_side() {
    // The warehouse is 30 m x 20 m from the origin.
    let map = shipped("warehouse.yaml");
    for pose in ["30.5,5,0", "-0.5,5,0", "5,20.5,0", "5,-0.5,0"] {
        let err = refused(&["map", "check", &map, "--pose", pose]);
        assert!(err.contains("outside the map"), "{pose}: {err}");
        assert!(err.contains("x 0 to 30 m, y 0 to 20 m"), "{pose}: {err}");
    }
    ok_json(&["map", "check", &map, "--pose", "8.5,1.1,0.3", "--json"]);
}

#[test]
fn map_check_uses_the_given_vehicles_footprint() {
    let map = shipped("warehouse.yaml");
    let pose = "8.5,1.1,0.3";
    let default = ok_json(&["map", "check", &map, "--pose", pose, "--json"]);
    assert_eq!(default["free"], true);
    // A footprint 2 m wide cannot stand in a 1.8 m aisle.
    let wide = write(
        &scratch("options-wide"),
        "wide.toml",
        trackplan::model::DEFAULT_VEHICLE_TOML
            .replace("footprint_width = 0.6", "footprint_width = 2.0"),
    );
    let v = ok_json(&[
        "map",
        "check",
        &map,
        "--pose",
        pose,
        "--vehicle",
        wide.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["free"], false, "{v}");
    let err = refused(&[
        "map",
        "check",
        &map,
        "--pose",
        pose,
        "--vehicle",
        "/nonexistent.toml",
    ]);
    assert!(err.contains("/nonexistent.toml"), "{err}");
}

#[test]
fn allow_unknown_frees_the_yards_unknown_patch() {
    // maps/README.md: the yard's unknown patch covers x 22-25 m, y 3-6 m.
    let map = shipped("yard.yaml");
    let inside = "23.5,4.5,0";
    let blocked = ok_json(&["map", "check", &map, "--pose", inside, "--json"]);
    assert_eq!(blocked["free"], false);
    let free = ok_json(&[
        "map",
        "check",
        &map,
        "--pose",
        inside,
        "--allow-unknown",
        "--json",
    ]);
    assert_eq!(free["free"], true);
    let plan = [
        "plan",
        "--map",
        &map,
        "--start",
        "20,4.5,0",
        "--goal",
        "23.5,4.5,0",
    ];
    refused(&plan);
    let mut allowed = plan.to_vec();
    allowed.extend(["--allow-unknown", "--json"]);
    assert_eq!(ok_json(&allowed)["status"], "ok");
}

#[test]
fn a_goal_within_tolerance_says_so_and_a_tighter_tolerance_drives_there() {
    let map = shipped("warehouse.yaml");
    let base = [
        "plan",
        "--map",
        &map,
        "--start",
        "2,3,1.5708",
        "--goal",
        "2.05,3,1.5708",
    ];
    let (code, out, err) = run(&base);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("already within the goal tolerance"), "{out}");
    let mut json = base.to_vec();
    json.push("--json");
    let v = ok_json(&json);
    assert_eq!(v["already_at_goal"], true);
    assert!(v["segments"].as_array().unwrap().is_empty());

    // Nothing to drive is nothing to simulate, said as such.
    let mut sim = base.to_vec();
    sim[0] = "simulate";
    let err = refused(&sim);
    assert!(err.contains("nothing to simulate"), "{err}");

    let mut tight = base.to_vec();
    tight.extend(["--goal-tolerance", "0.01,0.02", "--json"]);
    let v = ok_json(&tight);
    assert_eq!(v["already_at_goal"], false);
    let last = v["poses"].as_array().unwrap().last().unwrap().clone();
    let (x, y, yaw) = (
        last[0].as_f64().unwrap(),
        last[1].as_f64().unwrap(),
        last[2].as_f64().unwrap(),
    );
    assert!(
        ((x - 2.05).powi(2) + (y - 3.0).powi(2)).sqrt() <= 0.01 + 1e-9,
        "{last}"
    );
    let dyaw = (yaw - TYPED_NORTH + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
        - std::f64::consts::PI;
    assert!(dyaw.abs() <= 0.02 + 1e-9, "{last}");

    for bad in ["0", "-0.1", "0.1,0", "0.1,4", "x", "0.1,0.1,0.1"] {
        let mut args = base.to_vec();
        args.extend(["--goal-tolerance", bad]);
        let err = refused(&args);
        assert!(err.contains("--goal-tolerance"), "{bad}: {err}");
    }
}

#[test]
fn sensor_points_from_a_file_block_the_plan_and_bad_lines_name_file_and_line() {
    let map = shipped("warehouse.yaml");
    let plan = example_plan(&map);
    // A ring of points around the goal, as CSV with a header.
    let d = scratch("options-points");
    let mut text = String::from("x,y\n");
    for i in 0..36 {
        let a = f64::from(i) * 10f64.to_radians();
        text.push_str(&format!(
            "{},{}\n",
            20.0 + 0.2 * a.cos(),
            16.0 + 0.2 * a.sin()
        ));
    }
    let csv = write(&d, "ring.csv", text);
    let mut args = plan.to_vec();
    args.extend(["--points", csv.to_str().unwrap(), "--json"]);
    let (code, out, _) = run(&args);
    assert_eq!(code, 2);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["status"], "goal_occupied", "{v}");
    // Points far from the path (space separated, a comment, a blank line) change nothing.
    let far = write(&d, "far.txt", "# far corner\n\n29.5 19.5\n29.4 19.5\n");
    let mut args = plan.to_vec();
    args.extend(["--points", far.to_str().unwrap(), "--json"]);
    assert_eq!(ok_json(&args)["status"], "ok");
    // A bad third line.
    let bad = write(&d, "bad.txt", "1 2\n3 4\n5 nope\n");
    let mut args = plan.to_vec();
    args.extend(["--points", bad.to_str().unwrap()]);
    let err = refused(&args);
    assert!(err.contains(&format!("{}:3:", bad.display())), "{err}");
}

#[test]
fn points_files_are_bounded_by_the_request_limits() {
    let map = shipped("warehouse.yaml");
    let plan = example_plan(&map);
    let d = scratch("options-points-limits");
    let limit = trackplan::plan::limits::DEFAULT_MAX_OBSTACLE_POINTS;
    // One point over the count limit, all far from the path: refused at the extra line.
    let many: String = (0..=limit)
        .map(|i| format!("29.5 {}\n", 19.5 - 1e-6 * i as f64))
        .collect();
    let many = write(&d, "many.txt", many);
    let mut args = plan.to_vec();
    args.extend(["--points", many.to_str().unwrap()]);
    let err = refused(&args);
    assert!(
        err.contains(&format!(
            "{}:{}: more than {limit} points",
            many.display(),
            limit + 1
        )),
        "{err}"
    );
    // Exactly the limit is read and planned around.
    let full: String = (0..limit)
        .map(|i| format!("29.5 {}\n", 19.5 - 1e-6 * i as f64))
        .collect();
    let full = write(&d, "full.txt", full);
    let mut args = plan.to_vec();
    args.extend(["--points", full.to_str().unwrap(), "--json"]);
    assert_eq!(ok_json(&args)["status"], "ok");
    // A coordinate beyond the pose bound is refused on its line, as the service refuses it.
    let far = write(&d, "far.txt", "1 2\n2e7 3\n");
    let mut args = plan.to_vec();
    args.extend(["--points", far.to_str().unwrap()]);
    let err = refused(&args);
    assert!(err.contains(&format!("{}:2:", far.display())), "{err}");
    assert!(err.contains("1e7"), "{err}");
}

#[test]
fn out_writes_the_dense_poses_as_csv_or_json_from_start_to_goal() {
    let map = shipped("warehouse.yaml");
    let d = scratch("options-out");
    let (csv, json) = (d.join("path.csv"), d.join("path.json"));
    let plan = example_plan(&map);
    // One run writes the CSV and prints its poses; another writes the JSON file.
    let mut args = plan.to_vec();
    args.extend(["--out", csv.to_str().unwrap(), "--json"]);
    let printed = ok_json(&args)["poses"].as_array().unwrap().clone();
    let mut args = plan.to_vec();
    args.extend(["--out", json.to_str().unwrap()]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x,y,yaw,path_yaw"));
    let from_csv: Vec<[f64; 3]> = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(v.len(), 4, "{l}");
            // Body heading and path heading differ by the side slip only.
            assert!(
                trackplan::geometry::angle_diff(v[2], v[3]).abs() < 0.2,
                "{l}"
            );
            [v[0], v[1], v[2]]
        })
        .collect();
    assert_eq!(from_csv.len(), printed.len());
    for (c, p) in from_csv.iter().zip(&printed) {
        // serde_json's default parser may be off in the last bit.
        for k in 0..3 {
            assert!((c[k] - p[k].as_f64().unwrap()).abs() < 1e-12);
        }
    }
    let from_json =
        serde_json::from_str::<Value>(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let from_json = from_json.as_array().unwrap();
    assert!(from_json.len() > 10);
    let end = from_json.last().unwrap();
    let (x, y) = (end["x"].as_f64().unwrap(), end["y"].as_f64().unwrap());
    // The turn fitting may end the path within a quarter of the goal tolerance (0.1 m).
    assert!(
        (x - 20.0).hypot(y - 16.0) <= 0.025 + 1e-9,
        "ends at ({x}, {y})"
    );
    assert_eq!(from_csv[0], [2.0, 3.0, TYPED_NORTH]);
    let last = from_csv.last().unwrap();
    assert!(((last[0] - 20.0).powi(2) + (last[1] - 16.0).powi(2)).sqrt() <= 0.1 + 1e-9);
    // Dense: consecutive poses at most one 5 cm map cell apart.
    for w in from_csv.windows(2) {
        let d = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
        assert!(d <= 0.05 + 1e-9, "{d}");
    }
    let mut args = plan.to_vec();
    args.extend(["--out", "/tmp/path.txt"]);
    let err = refused(&args);
    assert!(err.contains(".csv or .json"), "{err}");
}

#[test]
fn a_pivot_shows_its_angle_in_its_own_column_and_curvature_has_units() {
    // Turning on the spot from north to east is a quarter-turn clockwise pivot.
    let map = shipped("warehouse.yaml");
    let (code, out, err) = run(&[
        "plan",
        "--map",
        &map,
        "--start",
        "2,3,1.5708",
        "--goal",
        "2,3,0",
    ]);
    assert_eq!(code, 0, "{err}");
    // Two summary lines, then the table.
    let mut lines = out.lines().skip(2);
    let header: Vec<&str> = lines.next().unwrap().split_whitespace().collect();
    assert!(out.contains("curv 1/m") && out.contains("turn rad") && out.contains("length m"));
    assert_eq!(header[0], "kind");
    let mut turned = 0.0;
    for line in lines {
        let cells: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(cells[0], "pivot", "{out}");
        assert_eq!(cells[4], "-", "a pivot has no length: {line}");
        turned += cells[5].parse::<f64>().unwrap();
    }
    assert!((turned + FRAC_PI_2).abs() < 0.1, "{turned}: {out}");
}

#[test]
fn a_margin_the_planner_refuses_names_the_option_the_value_and_the_range() {
    let map = shipped("warehouse.yaml");
    let args = [&example_plan(&map)[..], &["--safety-margin", "20"]].concat();
    let err = refused(&args);
    for part in ["--safety-margin", "`safety_margin` = 20 m", "0 to 10 m"] {
        assert!(err.contains(part), "`{err}` does not say `{part}`");
    }
}
