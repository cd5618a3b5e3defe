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
