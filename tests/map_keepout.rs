//! Keepout masks (Nav2 `CostmapFilterInfo` type 0): merged into the map's cells and costs
//! by `filter_space_value = base + multiplier * value`, kept out of by plans, served beside
//! their map, and refused, file and key named, when malformed.

mod support;

use std::path::{Path, PathBuf};
use std::time::Duration;
use support::plan::{assert_valid, planner};
use support::{scratch, shipped_path};
use trackplan::geometry::Pose2;
use trackplan::map::filters::{load_keepout, load_map_with_masks, MaskFiles};
use trackplan::map::{load_map, Cell, LoadOptions, MapError, MapHandle, MapRegistry};
use trackplan::plan::PlanRequest;

/// The warehouse's geometry: 600 x 400 cells of 0.05 m from the origin.
const W: u32 = 600;
const H: u32 = 400;

/// Writes `<dir>/<stem>.yaml` + `.png`: a scale-mode mask of the warehouse's geometry whose
/// pixel at (col, row from the top) is `pixel(col, row)`, with `extra` YAML keys from line 8.
fn mask(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    pixel: impl Fn(u32, u32) -> u8,
    extra: &str,
) -> PathBuf {
    let keys = format!("mode: scale\noccupied_thresh: 0.65\nfree_thresh: 0.196\n{extra}");
    support::write_mask(dir, stem, size, pixel, &keys)
}

/// `path` as the keepout mask.
fn keepout(path: &Path) -> MaskFiles<'_> {
    MaskFiles {
        keepout: Some(path),
        speed: None,
    }
}

fn warehouse() -> PathBuf {
    shipped_path("warehouse.yaml")
}

#[test]
fn mask_values_become_lethal_cells_and_costs_by_base_plus_multiplier_value() {
    let d = scratch("keepout-values");
    // Row 60 (image row 339), by the start pose (2, 3): columns 40..44 are 0 (occupied,
    // value 100), 44..47 are 160 (scale cost 38), the rest 254 (free, value 0).
    let pixel = |x: u32, y: u32| match (x, y) {
        (40..=43, 339) => 0,
        (44..=46, 339) => 160,
        _ => 254,
    };
    let plain = load_map(warehouse(), &LoadOptions::default()).unwrap();
    let p = mask(&d, "m", (W, H), pixel, "");
    let g = load_map_with_masks(&warehouse(), keepout(&p), &LoadOptions::default()).unwrap();
    assert!((40..48).all(|i| plain.get(i, 60) == Some(Cell::Free)));
    let row: Vec<(Cell, u8)> = (40..48)
        .map(|i| (g.get(i, 60).unwrap(), g.cost(i, 60)))
        .collect();
    // Defaults base 0, multiplier 1: 100 lethal, 38 cost 38, 0 nothing.
    let want = [(Cell::Occupied, 0); 4]
        .into_iter()
        .chain([(Cell::Free, 38); 3])
        .chain([(Cell::Free, 0)])
        .collect::<Vec<_>>();
    assert_eq!(row, want);
    // base 10, multiplier 0.5: 100 -> 60 (a cost, not lethal), 38 -> 29, 0 -> 10 everywhere
    // the map is free.
    let p = mask(
        &d,
        "m2",
        (W, H),
        pixel,
        "filter_type: 0\nbase: 10\nmultiplier: 0.5\n",
    );
    let g = load_map_with_masks(&warehouse(), keepout(&p), &LoadOptions::default()).unwrap();
    assert_eq!((g.get(40, 60), g.cost(40, 60)), (Some(Cell::Free), 60));
    assert_eq!(g.cost(45, 60), 29);
    let (i, j) = (300, 200);
    assert_eq!(plain.get(i, j), Some(Cell::Free));
    assert_eq!(g.cost(i, j), 10);
    // Occupied map cells stay occupied whatever the mask says.
    let occupied = (0..plain.cells().len())
        .find(|&k| plain.cells()[k] == Cell::Occupied)
        .unwrap();
    assert_eq!(g.cells()[occupied], Cell::Occupied);
}

#[test]
fn a_plan_keeps_out_of_the_masked_block() {
    let start = Pose2::new(2.0, 3.0, std::f64::consts::FRAC_PI_2);
    let mut req = PlanRequest::new(start, Pose2::new(20.0, 16.0, 0.0));
    req.time_budget = Duration::from_secs(30);
    let plain = MapHandle::new(load_map(warehouse(), &LoadOptions::default()).unwrap());
    let free_plan = planner().plan(&plain, None, &req).unwrap();
    // A 1.2 m block on the plain plan's middle pose.
    let mid = free_plan.poses[free_plan.poses.len() / 2];
    let (ci, cj) = ((mid.x / 0.05) as i64, (mid.y / 0.05) as i64);
    let pixel = move |x: u32, y: u32| {
        let (i, j) = (x as i64, (H - 1 - y) as i64);
        if (i - ci).abs() <= 12 && (j - cj).abs() <= 12 {
            0
        } else {
            254
        }
    };
    let d = scratch("keepout-plan");
    let p = mask(&d, "k", (W, H), pixel, "");
    let masked = MapHandle::new(
        load_map_with_masks(&warehouse(), keepout(&p), &LoadOptions::default()).unwrap(),
    );
    assert!(masked.grid().is_blocked(ci, cj));
    let plan = planner().plan(&masked, None, &req).unwrap();
    // Every dense pose's footprint is free on the masked map: the block is kept out of.
    assert_valid(&masked, &req, &plan);
    assert_ne!(plan.segments, free_plan.segments);
}

#[test]
fn bad_masks_are_refused_naming_the_file_and_key() {
    let d = scratch("keepout-bad");
    let white = |_: u32, _: u32| 254;
    let cases: Vec<(PathBuf, &str)> = vec![
        (
            mask(&d, "small", (W - 1, H), white, ""),
            "the mask is 599 x 400 cells",
        ),
        (
            mask(&d, "speed", (W, H), white, "filter_type: 1\n"),
            ":8: filter_type 1 is a speed-limit mask, not a keepout mask",
        ),
        (
            mask(&d, "speed2", (W, H), white, "filter_type: 2\n"),
            ":8: filter_type 2 is a speed-limit mask",
        ),
        (
            mask(&d, "other", (W, H), white, "filter_type: 7\n"),
            ":8: filter_type 7 is unknown",
        ),
        (
            mask(&d, "neg", (W, H), white, "base: -1\n"),
            ":8: base -1.0 is invalid",
        ),
        (
            mask(&d, "negm", (W, H), white, "multiplier: -0.5\n"),
            ":8: multiplier -0.5 is invalid",
        ),
        (
            mask(&d, "word", (W, H), white, "multiplier: lots\n"),
            ":8: multiplier \"lots\" is not a number",
        ),
    ];
    for (path, word) in cases {
        let e = load_map_with_masks(&warehouse(), keepout(&path), &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(e.contains(word), "{word}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
    // Other origin or resolution: refused too.
    let p = mask(&d, "shifted", (W, H), white, "");
    let text = std::fs::read_to_string(&p)
        .unwrap()
        .replace("[0.0, 0.0, 0.0]", "[1.0, 0.0, 0.0]");
    std::fs::write(&p, text).unwrap();
    let e = load_map_with_masks(&warehouse(), keepout(&p), &LoadOptions::default()).unwrap_err();
    assert!(matches!(e, MapError::MaskGeometry { .. }), "{e}");
    // A missing mask names its path.
    let e = load_keepout(&d.join("gone.yaml"), Default::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("gone.yaml"), "{e}");
}

#[test]
fn a_maps_directory_applies_name_keepout_yaml_to_its_map_and_serves_no_mask_as_a_map() {
    let d = scratch("keepout-dir");
    for f in ["warehouse.yaml", "warehouse.pgm"] {
        std::fs::copy(shipped_path(f), d.join(f)).unwrap();
    }
    let block = |x: u32, y: u32| if x < 20 && y >= H - 20 { 0 } else { 254 };
    mask(&d, "warehouse.keepout", (W, H), block, "filter_type: 0\n");
    let reg = MapRegistry::load_dir(&d, &LoadOptions::default()).unwrap();
    assert_eq!(reg.ids().collect::<Vec<_>>(), ["warehouse"]);
    assert!(
        reg.unpaired_images().is_empty(),
        "{:?}",
        reg.unpaired_images()
    );
    let g = reg.get("warehouse").unwrap().grid().clone();
    assert!((0..20).all(|i| g.get(i, 5) == Some(Cell::Occupied)));
    let plain = load_map(warehouse(), &LoadOptions::default()).unwrap();
    assert_ne!(g.version(), plain.version());
}

#[test]
fn plan_keepout_on_the_command_line() {
    let d = scratch("keepout-cli");
    let p = mask(&d, "k", (W, H), |_, _| 254, "");
    let map = warehouse();
    let (code, _, err) = support::cli::run(&[
        "plan",
        "--map",
        map.to_str().unwrap(),
        "--start",
        "2,3,1.5708",
        "--goal",
        "20,16,0",
        "--keepout",
        p.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bad = mask(&d, "bad", (W, H), |_, _| 254, "filter_type: 1\n");
    let (code, _, err) = support::cli::run(&[
        "plan",
        "--map",
        map.to_str().unwrap(),
        "--start",
        "2,3,1.5708",
        "--goal",
        "20,16,0",
        "--keepout",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("filter_type 1 is a speed-limit mask") && err.trim().lines().count() == 1,
        "{err}"
    );
}

#[test]
fn the_service_applies_a_mask_beside_its_map_and_reloads_when_the_mask_changes() {
    use support::service::{config, wait_until, TestServer};
    use trackplan::map::filters::load_map_in_dir;
    let mut cfg = config();
    cfg.reload_interval_ms = 50;
    let dir = cfg.maps_dir.clone();
    let corner = |x: u32, y: u32| if x < 20 && y >= H - 20 { 0 } else { 254 };
    mask(&dir, "warehouse.keepout", (W, H), corner, "");
    let mut server = TestServer::start(cfg);
    let expected = |dir: &Path| {
        let g = load_map_in_dir(&dir.join("warehouse.yaml"), &LoadOptions::default()).unwrap();
        format!("{:016x}", g.version())
    };
    let served = || server.state.map("warehouse").unwrap().version_hex();
    assert_eq!(served(), expected(&dir));
    assert!(server.state.map("warehouse.keepout").is_none());
    // A changed mask is picked up by the poller.
    let wider = |x: u32, y: u32| if x < 60 && y >= H - 20 { 0 } else { 254 };
    mask(&dir, "warehouse.keepout", (W, H), wider, "");
    let want = expected(&dir);
    assert!(
        wait_until(Duration::from_secs(10), || served() == want),
        "the new mask was not applied"
    );
    server.stop();
}

#[test]
fn many_plans_keep_every_footprint_out_of_the_keepout_cells() {
    use support::geometry::{corners, rect_meets_square};
    use trackplan::model::Vehicle;
    let plain = MapHandle::new(load_map(warehouse(), &LoadOptions::default()).unwrap());
    let mut rng = support::SplitMix64::new(11);
    let mut free_pose = || support::free_warehouse_pose(&plain, &mut rng);
    let requests: Vec<PlanRequest> = (0..10)
        .map(|_| PlanRequest::new(free_pose(), free_pose()))
        .collect();
    // A 0.8 m keepout square on the middle of each plain plan, away from every start and goal.
    let ends: Vec<Pose2> = requests.iter().flat_map(|r| [r.start, r.goal]).collect();
    let mut squares = Vec::new();
    for r in &requests {
        let Ok(p) = planner().plan(&plain, None, r) else {
            continue;
        };
        let mid = p.poses[p.poses.len() / 2];
        if ends
            .iter()
            .all(|e| e.position().distance(mid.position()) > 2.0)
        {
            squares.push(((mid.x / 0.05) as i64, (mid.y / 0.05) as i64));
        }
    }
    assert!(squares.len() >= 6, "{} squares", squares.len());
    let inside = |i: i64, j: i64| {
        squares
            .iter()
            .any(|&(ci, cj)| (i - ci).abs() <= 8 && (j - cj).abs() <= 8)
    };
    let pixel = |x: u32, y: u32| {
        if inside(x as i64, (H - 1 - y) as i64) {
            0
        } else {
            254
        }
    };
    let d = scratch("keepout-many");
    let p = mask(&d, "k", (W, H), pixel, "");
    let masked = MapHandle::new(
        load_map_with_masks(&warehouse(), keepout(&p), &LoadOptions::default()).unwrap(),
    );
    let vehicle = Vehicle::default();
    let mut planned = 0;
    for r in &requests {
        let Ok(plan) = planner().plan(&masked, None, r) else {
            continue;
        };
        planned += 1;
        // Independently of the merged grid: no dense pose's footprint meets a mask cell.
        for pose in &plan.poses {
            let rect = corners(*pose, vehicle.footprint_length, vehicle.footprint_width);
            for &(ci, cj) in &squares {
                for j in cj - 8..=cj + 8 {
                    for i in ci - 8..=ci + 8 {
                        let (x, y) = (i as f64 * 0.05, j as f64 * 0.05);
                        assert!(
                            !rect_meets_square(&rect, x, y, x + 0.05, y + 0.05),
                            "{pose:?} meets keepout cell ({i}, {j})"
                        );
                    }
                }
            }
        }
    }
    assert!(planned >= 6, "{planned} plans");
}
