//! The `trackplan model` commands as a user runs them.

mod support;

use support::cli::run;

#[test]
fn solve_json_has_the_documented_keys() {
    let (code, out, _) = run(&["model", "solve", "--wl", "5", "--wr", "10", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in ["rx", "ry", "wz", "radius", "alpha", "residual"] {
        assert!(v[key].is_number(), "{key} missing in {out}");
    }
    assert!(
        v["ry"].as_f64().unwrap() > 0.75,
        "wider than the ideal 0.75 m"
    );
    assert!(v["residual"].as_f64().unwrap() < 1e-9);
}

#[test]
fn solve_straight_reports_infinite_radius_as_null() {
    let (code, out, _) = run(&["model", "solve", "--wl", "-3", "--wr", "-3", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["radius"].is_null() && v["ry"].is_null());
    assert_eq!(v["wz"].as_f64(), Some(0.0));
}

#[test]
fn fit_json_has_the_documented_keys() {
    let (code, out, _) = run(&["model", "fit", "--json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for key in [
        "c1",
        "c2",
        "c3",
        "c4_rad",
        "c4_deg",
        "max_rel_err_ry",
        "max_rel_err_wz",
    ] {
        assert!(v[key].is_number(), "{key} missing in {out}");
    }
    assert_eq!(v["points"].as_u64(), Some(190));
    let c1 = v["c1"].as_f64().unwrap();
    assert!((1.55..=1.65).contains(&c1));
}

#[test]
fn bad_input_exits_non_zero_with_one_line() {
    let bad_vehicle = support::write(
        &support::scratch("model-bad-input"),
        "bad.toml",
        trackplan::model::DEFAULT_VEHICLE_TOML.replace("axles = 8", "axles = 0"),
    );
    let bad_vehicle = bad_vehicle.to_str().unwrap();
    let cases: Vec<Vec<&str>> = vec![
        vec!["model", "solve", "--wl", "nan", "--wr", "1"],
        vec!["model", "solve", "--wl", "1", "--wr", "inf"],
        vec![
            "model",
            "solve",
            "--wl",
            "1",
            "--wr",
            "2",
            "--vehicle",
            "/nonexistent.toml",
        ],
        vec![
            "model",
            "solve",
            "--wl",
            "1",
            "--wr",
            "2",
            "--vehicle",
            bad_vehicle,
        ],
        vec!["model", "fit", "--step", "0"],
        vec!["model", "fit", "--min-speed", "30"],
        vec!["model", "solve", "--wl", "fast", "--wr", "1"],
        vec!["model", "solve", "--wl", "1"],
        vec!["model", "frobnicate"],
    ];
    for args in cases {
        let (code, out, err) = run(&args);
        assert_ne!(code, 0, "{args:?}");
        assert!(out.is_empty(), "{args:?} printed {out}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: "), "{err}");
    }
    let (code, _, err) = run(&[
        "model",
        "solve",
        "--wl",
        "1",
        "--wr",
        "2",
        "--vehicle",
        bad_vehicle,
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("axles"), "{err}");
}

#[test]
fn a_standstill_has_no_radius_and_no_icr() {
    let (code, out, err) = run(&["model", "solve", "--wl", "0", "--wr", "0", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["radius"].is_null(), "{out}");
    assert!(v["rx"].is_null() && v["ry"].is_null(), "{out}");
    assert_eq!(v["wz"].as_f64(), Some(0.0));
    let (code, out, _) = run(&["model", "solve", "--wl", "0", "--wr", "0"]);
    assert_eq!(code, 0);
    assert!(out.contains("radius = none (standstill)"), "{out}");
    assert!(!out.contains("radius = 0.0"), "{out}");
}

#[test]
fn speeds_beyond_the_vehicles_limit_are_refused_with_the_limit() {
    let limit = trackplan::model::Vehicle::default().max_sprocket_speed;
    let over = format!("{}", limit * 5.0);
    let under_minus = format!("{}", -limit * 1.01);
    for args in [
        vec!["model", "solve", "--wl", "1", "--wr", over.as_str()],
        vec!["model", "solve", "--wl", under_minus.as_str(), "--wr", "1"],
    ] {
        let (code, out, err) = run(&args);
        assert_eq!(code, 2, "{args:?}");
        assert!(out.is_empty());
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(&format!("±{limit} rad/s")), "{err}");
    }
    // At the limit itself it solves.
    let at = format!("{limit}");
    let (code, _, err) = run(&["model", "solve", "--wl", "1", "--wr", &at]);
    assert_eq!(code, 0, "{err}");
}
