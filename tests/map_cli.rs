//! The `trackplan map` commands, run as the real binary.

mod support;

use support::cli::run;

#[test]
fn map_info_json_reports_the_grid() {
    let (code, out, err) = run(&["map", "info", "maps/warehouse.yaml", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["width"], 600);
    assert_eq!(v["height"], 400);
    assert_eq!(v["resolution"], 0.05);
    let f = v["occupied_fraction"].as_f64().unwrap();
    assert!(f > 0.2 && f < 0.4, "{f}");
    let version = v["version"].as_str().unwrap();
    assert_eq!(version.len(), 16);
    assert!(u64::from_str_radix(version, 16).is_ok());
}

#[test]
fn map_info_on_movingai_uses_the_given_resolution() {
    let Some(path) = support::data::bench_data("movingai/den312d.map") else {
        return;
    };
    let path = path.to_str().unwrap();
    let (_, out, _) = run(&["map", "info", path, "--resolution", "0.25", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(65), Some(81))
    );
    assert_eq!(v["resolution"], 0.25);
}

#[test]
fn map_check_reports_free_and_blocked_poses() {
    // Aisle centre (free) and inside a rack (blocked) of the shipped warehouse.
    let (_, out, _) = run(&[
        "map",
        "check",
        "maps/warehouse.yaml",
        "--pose",
        "8.5,1.1,0.3",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["free"], true);
    let c = v["clearance"].as_f64().unwrap();
    assert!(c > 0.1 && c < 0.9, "{c}");
    let (_, out, _) = run(&[
        "map",
        "check",
        "maps/warehouse.yaml",
        "--pose",
        "8.5,2.6,-1.0",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["free"], false);
    assert_eq!(v["clearance"], 0.0);
}

#[test]
fn bad_input_exits_2_with_one_line() {
    for args in [
        &["map", "info", "maps/missing.yaml"][..],
        &["map", "check", "maps/warehouse.yaml", "--pose", "1,nan,0"][..],
    ] {
        let (code, out, err) = run(args);
        assert_eq!(code, 2, "{args:?}");
        assert!(out.is_empty());
        assert!(err.contains("missing.yaml") || err.contains("nan"), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
}
