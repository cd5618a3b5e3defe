//! The decoders of everything but the map files (those are `tests/fuzz_maps.rs`) under
//! structured-random and mutated input: sensor point clouds (`PointObstacles::new` and
//! their rasterising onto a map), the command line's points file (`trackplan plan --points`),
//! vehicle profiles (TOML) and the service's config (TOML).
//!
//! Each case must answer `Ok` or a typed error with a one-line message, within
//! `support::fuzz::CASE_LIMIT`, with bounded allocation. `PROPTEST_CASES=N` runs N cases per
//! property.

mod support;

use proptest::prelude::*;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};
use support::fuzz::{assert_one_line, bounded, config, mutate, mutation, Mutation};
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::{CollisionChecker, Footprint, MapHandle, PointObstacles, PointOverlay};
use trackplan::model::{ModelKind, Vehicle};
use trackplan::plan::{Planner, PlannerConfig};

#[global_allocator]
static ALLOCATOR: support::fuzz::Counting = support::fuzz::Counting;

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 0..6)
}

/// A coordinate (m) of any kind: ordinary, on the map's edges, huge, non-finite.
fn coordinate() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1.0f64..12.0,
        1 => prop::sample::select(vec![
            0.0, -0.0, 10.0, 9.999999999, 1e9, -1e9, 1e9 + 1.0, 1e300, f64::MAX, f64::MIN,
            f64::INFINITY, f64::NEG_INFINITY, f64::NAN, f64::MIN_POSITIVE, 5e-324,
        ]),
        1 => any::<f64>(),
    ]
}

/// A 10 m x 10 m map at 5 cm with a wall, prepared once.
fn map() -> &'static MapHandle {
    static MAP: OnceLock<MapHandle> = OnceLock::new();
    MAP.get_or_init(|| {
        let mut g = support::geometry::grid_with(200, 200, 0.05, &[]);
        for j in 0..150 {
            g.set(100, j, trackplan::map::Cell::Occupied);
        }
        let map = MapHandle::new(g);
        map.prepare_until(None);
        map
    })
}

proptest! {
    #![proptest_config(config(2000))]

    /// Any cloud is refused with a typed error naming a bad point, or accepted; an accepted
    /// one rasterises onto a map and is checked against without a panic, holding at most a
    /// few bytes per map cell.
    #[test]
    fn point_clouds_are_validated_and_rasterised(
        raw in prop::collection::vec((coordinate(), coordinate()), 0..64),
        reach in prop::sample::select(vec![0.0, 0.5, 3.0, 1e9, f64::INFINITY, -1.0, f64::NAN]),
        pose in (0.0f64..10.0, 0.0f64..10.0, -4.0f64..4.0),
    ) {
        let points: Vec<Point2> = raw.iter().map(|&(x, y)| Point2::new(x, y)).collect();
        // The map and its fields are built before the count starts.
        map();
        let bad = points.iter().position(|p| {
            !(p.x.is_finite() && p.y.is_finite()) || p.x.abs() > 1e7 || p.y.abs() > 1e7
        });
        let run = bounded(move || {
            let cloud = PointObstacles::new(&points).map_err(|e| e.to_string())?;
            let overlay = Arc::new(PointOverlay::new(map(), Arc::new(cloud), reach));
            let footprint = Footprint::new(0.8, 0.6).unwrap();
            let checker = CollisionChecker::new(map().clone(), footprint)
                .with_overlay(overlay.clone())
                .unwrap();
            let pose = Pose2::new(pose.0, pose.1, pose.2);
            Ok::<_, String>((checker.pose_free(pose), checker.clearance_at(pose.position()).0, overlay))
        });
        match (&run.value, bad) {
            (Err(message), Some(k)) => {
                assert_one_line(message);
                prop_assert!(message.contains(&format!("point {k} ")), "{message}");
            }
            (Ok((_, clearance, overlay)), None) => {
                prop_assert!(*clearance >= 0.0 && clearance.is_finite());
                prop_assert!(overlay.kept() <= raw.len());
            }
            (answer, bad) => prop_assert!(false, "{:?} for bad point {bad:?}", answer.as_ref().err()),
        }
        // The overlay holds at most 4.125 bytes per map cell, plus the cloud's 16 bytes per
        // point and a few rows of scratch.
        prop_assert!(
            run.peak_bytes <= 5 * 200 * 200 + 64 * raw.len() + 16 * 1024,
            "{} bytes", run.peak_bytes
        );
    }
}

const VEHICLE: &str = include_str!("../src/model/default_vehicle.toml");

/// A vehicle value of any kind: numbers at and beyond every sensible range, and not numbers.
fn vehicle_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        (-3i64..100).prop_map(|v| v.to_string()),
        prop::sample::select(vec![
            "nan",
            "inf",
            "-inf",
            "1e308",
            "1e-308",
            "0.0",
            "-0.0",
            "1e9",
            "18446744073709551616",
            "\"x\"",
            "[]",
            "{}",
            "true",
        ])
        .prop_map(str::to_string),
    ]
}

proptest! {
    #![proptest_config(config(1500))]

    /// A mutated profile parses and validates, or is refused; one that is accepted builds a
    /// turning model and a planner, or is refused with a typed error.
    #[test]
    fn mutated_vehicle_profiles_are_accepted_or_refused(m in mutations()) {
        let text = String::from_utf8_lossy(&mutate(VEHICLE.as_bytes(), &m)).into_owned();
        check_vehicle(text)?;
    }

    /// Any value in any field: the same.
    #[test]
    fn vehicle_profiles_with_any_values_are_accepted_or_refused(
        field in 0usize..12,
        value in vehicle_value(),
    ) {
        let mut lines: Vec<String> = VEHICLE.lines().map(str::to_string).collect();
        let keyed: Vec<usize> = (0..lines.len()).filter(|&k| lines[k].contains(" = ")).collect();
        let k = keyed[field % keyed.len()];
        let key = lines[k].split(" = ").next().unwrap().to_string();
        lines[k] = format!("{key} = {value}");
        check_vehicle(lines.join("\n"))?;
    }

    /// A profile file that is not UTF-8 (or not text) is refused with its file named.
    #[test]
    fn vehicle_files_of_any_bytes_are_accepted_or_refused(m in mutations(), junk in any::<u8>()) {
        let mut bytes = mutate(VEHICLE.as_bytes(), &m);
        bytes.push(junk);
        let path = scratch_file("fuzz-vehicle", "v.toml", &bytes);
        let run = bounded(move || Vehicle::from_file(&path).map(|_| ()));
        if let Err(e) = &run.value {
            assert_one_line(&e.to_string());
        }
    }
}

fn check_vehicle(text: String) -> Result<(), TestCaseError> {
    let run = bounded(move || {
        let v = Vehicle::from_toml_str(&text).map_err(|e| e.to_string())?;
        let planner = Planner::new(&v, ModelKind::Fitted, PlannerConfig::default());
        Ok::<_, String>(planner.map(|_| ()).map_err(|e| e.to_string()))
    });
    match &run.value {
        Err(e) | Ok(Err(e)) => assert_one_line(e),
        Ok(Ok(())) => {}
    }
    Ok(())
}

/// `bytes` written to `name` in the scratch directory `dir` (one per test).
fn scratch_file(dir: &str, name: &str, bytes: &[u8]) -> PathBuf {
    static DIRS: OnceLock<std::sync::Mutex<std::collections::HashMap<String, PathBuf>>> =
        OnceLock::new();
    let mut dirs = DIRS.get_or_init(Default::default).lock().unwrap();
    let d = dirs
        .entry(dir.to_string())
        .or_insert_with(|| support::scratch(dir));
    support::write(d, name, bytes)
}

#[cfg(feature = "service")]
mod service_config {
    use super::*;
    use trackplan::service::ServiceConfig;

    const DEPLOYED: &str = include_str!("../deploy/trackplan.toml");

    fn config_value() -> impl Strategy<Value = String> {
        prop_oneof![
            (-3i64..1_000_000).prop_map(|v| v.to_string()),
            prop::sample::select(vec![
                "18446744073709551615",
                "18446744073709551616",
                "-1",
                "1e9",
                "nan",
                "inf",
                "\"\"",
                "\"0.0.0.0:0\"",
                "\"[::1]:99999\"",
                "\"x\"",
                "true",
                "[]",
            ])
            .prop_map(str::to_string),
        ]
    }

    proptest! {
        #![proptest_config(config(1500))]

        /// A mutated config loads and validates, or is refused with a typed error.
        #[test]
        fn mutated_service_configs_load_or_are_refused(m in mutations()) {
            check_config(mutate(DEPLOYED.as_bytes(), &m))?;
        }

        /// Any value in any key: the same.
        #[test]
        fn service_configs_with_any_values_load_or_are_refused(
            field in 0usize..20,
            value in config_value(),
        ) {
            let mut lines: Vec<String> = DEPLOYED.lines().map(str::to_string).collect();
            let keyed: Vec<usize> = (0..lines.len()).filter(|&k| lines[k].contains(" = ")).collect();
            let k = keyed[field % keyed.len()];
            let key = lines[k].trim_start_matches("# ").split(" = ").next().unwrap().to_string();
            lines[k] = format!("{key} = {value}");
            check_config(lines.join("\n").into_bytes())?;
        }
    }

    fn check_config(bytes: Vec<u8>) -> Result<(), TestCaseError> {
        let path = scratch_file("fuzz-config", "c.toml", &bytes);
        let run = bounded(move || ServiceConfig::from_file(&path).map(|_| ()));
        if let Err(e) = &run.value {
            // Its TOML errors quote the offending line.
            support::fuzz::assert_one_line_quoting(&e.to_string(), &bytes);
        }
        Ok(())
    }
}

#[cfg(feature = "cli")]
mod points_file {
    use super::*;
    use std::process::Command;

    /// The points file's format, read independently: `x y` or `x,y` per line, blank lines
    /// and `#` comments skipped, a first line of two non-numbers taken as a header; every
    /// point finite and within 1e7 m.
    fn acceptable(text: &str) -> bool {
        let mut first = true;
        for line in text.lines() {
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let fields: Vec<&str> = line
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|f| !f.is_empty())
                .collect();
            let numbers: Vec<f64> = fields.iter().filter_map(|f| f.parse().ok()).collect();
            let header = first && fields.len() == 2 && numbers.len() < 2;
            first = false;
            if header {
                continue;
            }
            let ok = fields.len() == 2
                && numbers.len() == 2
                && numbers.iter().all(|v| v.is_finite() && v.abs() <= 1e7);
            if !ok {
                return false;
            }
        }
        true
    }

    /// Runs `trackplan plan --points FILE` with a vehicle file that does not exist, so a
    /// points file that is read and accepted ends at the vehicle, before any planning.
    fn run(name: &str, bytes: &[u8]) -> (i32, String) {
        let path = scratch_file("fuzz-points", name, bytes);
        let out = Command::new(env!("CARGO_BIN_EXE_trackplan"))
            .args([
                "plan",
                "--map",
                "maps/corridor.yaml",
                "--start",
                "1,1,0",
                "--goal",
                "2,2,0",
            ])
            .arg("--points")
            .arg(&path)
            .args(["--vehicle", "/nonexistent/trackplan-fuzz.toml"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        (out.status.code().unwrap_or(-1), stderr)
    }

    const SEED: &str = "x,y\n# a scan\n1.0 2.0\n3,4\n\n-0.5\t1e3 # trailing\n";

    proptest! {
        // Each case starts the binary (a few milliseconds): fewer cases by default.
        #![proptest_config(config(150))]

        /// A mutated points file is read or refused with the file and line named, as its
        /// format says, and never panics the command.
        #[test]
        fn mutated_points_files_are_read_or_refused(m in mutations()) {
            let bytes = mutate(SEED.as_bytes(), &m);
            let (code, stderr) = run("mutated.txt", &bytes);
            prop_assert!(code == 2 && !stderr.contains("panicked"), "{code}: {stderr}");
            let accepted = stderr.contains("trackplan-fuzz.toml");
            let want = std::str::from_utf8(&bytes).is_ok_and(acceptable);
            prop_assert_eq!(accepted, want, "{}", stderr);
        }

        /// Lines of any tokens: the same.
        #[test]
        fn points_files_of_any_tokens_are_read_or_refused(
            lines in prop::collection::vec(
                (prop::sample::select(support::fuzz::TOKENS.to_vec()),
                 prop::sample::select(support::fuzz::TOKENS.to_vec()),
                 prop::sample::select(vec![" ", ",", "\t", ", ", ",,", "  "])),
                0..6,
            ),
        ) {
            let text: String = lines.iter().map(|(a, b, s)| format!("{a}{s}{b}\n")).collect();
            let (code, stderr) = run("tokens.txt", text.as_bytes());
            prop_assert!(code == 2 && !stderr.contains("panicked"), "{code}: {stderr}");
            prop_assert_eq!(stderr.contains("trackplan-fuzz.toml"), acceptable(&text), "{}", stderr);
        }
    }
}
