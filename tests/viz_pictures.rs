//! The pictures: what they mark is what the plan reports, the map is drawn blocked wherever
//! the planner sees an obstacle, and the commands write them.

mod support;

use support::cli::{example_plan, run, shipped};
use support::plan::{planner, shipped as shipped_map};
use trackplan::geometry::Pose2;
use trackplan::map::{Cell, Footprint, MapLimits, OccupancyGrid};
use trackplan::model::Vehicle;
use trackplan::plan::PlanRequest;
use trackplan::viz::{min_clearance_point, MapPicture};

/// The README example's start yaw as typed (`1.5708`, not exactly pi/2).
#[allow(clippy::approx_constant)]
const TYPED_NORTH: f64 = 1.5708;

/// The fill of obstacle blocks in map pictures.
const OBSTACLE_FILL: &str = "fill=\"#3C3C3C\"";

fn is_svg(text: &str) -> bool {
    text.trim_start().starts_with("<svg") && text.trim_end().ends_with("</svg>")
}

#[test]
fn the_marked_least_clearance_is_the_plans_reported_minimum() {
    let map = shipped_map("warehouse");
    let planner = planner();
    planner.prepare(&map);
    let request = PlanRequest::new(
        Pose2::new(2.0, 3.0, TYPED_NORTH),
        Pose2::new(20.0, 16.0, 0.0),
    );
    let plan = planner.plan(&map, None, &request).unwrap();
    let checker = support::default_checker(&map);
    // A cap far beyond any clearance on the map: every pose's exact distance is taken.
    let point = min_clearance_point(&checker, &plan.poses, 100.0).unwrap();
    assert!(
        (point.clearance - plan.stats.min_clearance).abs() < 1e-9,
        "marked {} m, reported {} m",
        point.clearance,
        plan.stats.min_clearance
    );
    assert!(plan.poses.contains(&point.pose));
}

/// Row runs of blocked `k x k` blocks, counted cell by cell.
fn brute_runs(grid: &OccupancyGrid, k: usize) -> usize {
    let (cols, rows) = (grid.width().div_ceil(k), grid.height().div_ceil(k));
    let blocked = |bi: usize, bj: usize| {
        (bj * k..(bj * k + k).min(grid.height())).any(|j| {
            (bi * k..(bi * k + k).min(grid.width())).any(|i| grid.is_blocked(i as i64, j as i64))
        })
    };
    (0..rows)
        .map(|bj| {
            (0..cols)
                .filter(|&bi| blocked(bi, bj) && (bi == 0 || !blocked(bi - 1, bj)))
                .count()
        })
        .sum()
}

#[test]
fn a_big_map_is_drawn_in_blocks_blocked_where_any_cell_is() {
    // 2500 x 1200 cells: blocks of 3 x 3 cells keep the longer side within 1000 blocks.
    let mut grid = OccupancyGrid::filled(
        2500,
        1200,
        0.05,
        Pose2::default(),
        Cell::Free,
        MapLimits::default(),
    )
    .unwrap();
    let mut rng = support::SplitMix64::new(7);
    for _ in 0..400 {
        let i = (rng.uniform(0.0, 2500.0) as usize).min(2499);
        let j = (rng.uniform(0.0, 1200.0) as usize).min(1199);
        grid.set(
            i,
            j,
            if rng.uniform(0.0, 1.0) < 0.5 {
                Cell::Occupied
            } else {
                Cell::Unknown
            },
        );
    }
    let footprint = Footprint::from_vehicle(&Vehicle::default()).unwrap();
    let svg = MapPicture::new(&grid, &footprint).to_svg().unwrap();
    assert!(is_svg(&svg));
    assert_eq!(svg.matches(OBSTACLE_FILL).count(), brute_runs(&grid, 3));
    // Unknown cells count as free when the map says so: fewer blocked runs.
    let open = grid.clone().with_unknown_is_free(true);
    let svg = MapPicture::new(&open, &footprint).to_svg().unwrap();
    assert_eq!(svg.matches(OBSTACLE_FILL).count(), brute_runs(&open, 3));
    assert!(brute_runs(&open, 3) < brute_runs(&grid, 3));
}

#[test]
fn plan_writes_the_map_and_profile_pictures_it_reports() {
    let dir = support::scratch("viz-plan");
    let (map_svg, profile_svg) = (dir.join("plan.svg"), dir.join("profile.svg"));
    let map = shipped("warehouse.yaml");
    let mut args = example_plan(&map).to_vec();
    let files = [map_svg.to_str().unwrap(), profile_svg.to_str().unwrap()];
    args.extend(["--json", "--svg", files[0], "--profile-svg", files[1]]);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // --profile-svg times the path without adding the profile to the output.
    assert!(v.get("profile").is_none());
    let picture = std::fs::read_to_string(&map_svg).unwrap();
    assert!(is_svg(&picture));
    let clearance = v["stats"]["min_clearance"].as_f64().unwrap();
    assert!(picture.contains(&format!("min clearance {clearance:.3} m")));
    let length = v["stats"]["length"].as_f64().unwrap();
    assert!(picture.contains(&format!("{length:.2} m")));
    let profile = std::fs::read_to_string(&profile_svg).unwrap();
    assert!(is_svg(&profile));
    let vehicle = Vehicle::default();
    assert!(profile.contains(&format!("limit ±{:.2}", vehicle.max_sprocket_speed)));
    assert!(profile.contains(&format!("limit ±{:.2}", vehicle.max_track_speed())));
}

/// The shipped tricycle's profile file.
const TRICYCLE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/vehicles/tricycle.toml");

#[test]
fn a_tricycles_profile_picture_draws_its_steering_and_drive_against_its_limits() {
    let dir = support::scratch("viz-tricycle");
    let file = dir.join("profile.svg");
    let map = shipped("warehouse.yaml");
    let mut args = example_plan(&map).to_vec();
    args.extend(["--vehicle", TRICYCLE, "--profile", "--json"]);
    args.extend(["--profile-svg", file.to_str().unwrap()]);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let samples = v["profile"].as_array().unwrap();
    let peak = |key: &str| {
        samples
            .iter()
            .map(|s| s[key].as_f64().unwrap().abs())
            .fold(0.0, f64::max)
    };
    let picture = std::fs::read_to_string(&file).unwrap();
    assert!(is_svg(&picture));
    assert!(picture.contains("steering angle") && picture.contains("drive wheel speed"));
    // The shipped limits: +-pi/2 of steering at 1.5 rad/s, 73 rad/s of drive.
    for limit in ["limit ±1.57", "limit ±73.00", "(limit 1.50)"] {
        assert!(picture.contains(limit), "{limit}");
    }
    // The title's peaks are the printed samples' (the same sampling).
    let title = format!(
        "peak steering rate {:.2} rad/s (limit 1.50), peak drive {:.2} rad/s",
        peak("steering_rate"),
        peak("drive_speed")
    );
    assert!(picture.contains(&title), "{title}");
}

#[test]
fn simulate_draws_a_tricycles_trace_and_refuses_its_csv() {
    let dir = support::scratch("viz-tricycle-sim");
    let file = dir.join("sim.svg");
    let map = shipped("warehouse.yaml");
    let route = [
        "--start",
        "5,4,0",
        "--goal",
        "15,4,0",
        "--vehicle",
        TRICYCLE,
    ];
    let mut args = vec!["simulate", "--map", map.as_str()];
    args.extend(route);
    args.extend(["--json", "--svg", file.to_str().unwrap()]);
    let (code, out, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let picture = std::fs::read_to_string(&file).unwrap();
    assert!(is_svg(&picture) && picture.contains("simulated"));
    let title = format!(
        "on the tricycle dynamics: max cross-track {:.3} m",
        v["max_cross_track_m"].as_f64().unwrap()
    );
    assert!(picture.contains(&title), "{title}");

    let mut args = vec!["simulate", "--map", map.as_str()];
    args.extend(route);
    args.extend(["--csv", "x.csv"]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--csv") && err.lines().count() == 1, "{err}");
}

#[test]
fn simulate_draws_the_trace_and_a_bad_file_is_one_error_line() {
    let dir = support::scratch("viz-sim");
    let file = dir.join("sim.svg");
    let map = shipped("warehouse.yaml");
    let mut args = example_plan(&map).to_vec();
    args[0] = "simulate";
    args.extend(["--svg", file.to_str().unwrap()]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let picture = std::fs::read_to_string(&file).unwrap();
    assert!(is_svg(&picture) && picture.contains("simulated"));

    let mut args = example_plan(&map).to_vec();
    let missing = dir.join("no-such-dir").join("plan.svg");
    args.extend(["--svg", missing.to_str().unwrap()]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 2);
    assert!(
        err.contains("cannot write") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn sensor_points_are_drawn_and_a_failed_plan_still_gets_its_picture() {
    let dir = support::scratch("viz-points");
    let map = shipped("warehouse.yaml");
    let points = support::write(&dir, "points.txt", "10 6.5\n12 6.6\n14 6.7\n");
    let file = dir.join("points.svg");
    let mut args = example_plan(&map).to_vec();
    args.extend([
        "--points",
        points.to_str().unwrap(),
        "--svg",
        file.to_str().unwrap(),
    ]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
    let picture = std::fs::read_to_string(&file).unwrap();
    // Filled dots in the sensor points' colour, one per point (the legend's sample is a line).
    assert_eq!(picture.matches("fill=\"#8C564B\"").count(), 3);

    // The goal inside a rack: no plan, but the picture shows the request and why.
    let file = dir.join("failed.svg");
    let args = [
        "plan",
        "--map",
        &map,
        "--start",
        "2,3,1.5708",
        "--goal",
        "8,17.5,0",
        "--svg",
        file.to_str().unwrap(),
    ];
    let (code, _, _) = run(&args);
    assert_ne!(code, 0);
    let picture = std::fs::read_to_string(&file).unwrap();
    assert!(is_svg(&picture) && picture.contains("no plan: goal_occupied"));
}
