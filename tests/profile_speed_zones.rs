//! Speed-limit masks (Nav2 `CostmapFilterInfo` types 1 and 2): decoded by map_server's
//! rules and `base + multiplier * value`, refused with file and key named when malformed,
//! and kept by every profile sample by sample wherever the footprint touches a limited cell.

mod support;

use std::path::{Path, PathBuf};
use support::geometry::{corners, rect_meets_square};
use support::plan::{planner, profiler};
use support::{scratch, shipped_path, write_mask as mask, SplitMix64};
use trackplan::geometry::Pose2;
use trackplan::map::filters::{load_map_with_masks, MaskFiles};
use trackplan::map::{load_map, LoadOptions, MapHandle, OccupancyGrid, SpeedMask, SpeedUnit};
use trackplan::model::{ModelKind, Vehicle};
use trackplan::pipeline::{plan_and_time, Timed};
use trackplan::plan::PlanRequest;

/// The warehouse's geometry: 600 x 400 cells of 0.05 m from the origin.
const W: u32 = 600;
const H: u32 = 400;

fn warehouse() -> PathBuf {
    shipped_path("warehouse.yaml")
}

fn speed(path: &Path) -> MaskFiles<'_> {
    MaskFiles {
        keepout: None,
        speed: Some(path),
    }
}

/// The default vehicle's top speed (m/s): both sprockets at their limit on a line.
fn top_speed() -> f64 {
    profiler(ModelKind::Fitted).top_speed()
}

#[test]
fn mask_values_decode_as_nav2_speed_filters() {
    let d = scratch("speed-decode");
    // Nav2's tutorial mask: scale mode, thresholds 0 and 1, base 100, multiplier -1, percent.
    // map_server's scale rule gives value floor(99 p) for occupancy p = 1 - shade.
    let pixel = |x: u32, _: u32| match x {
        0..=9 => 255,   // p = 0: value 0, no limit
        10..=19 => 153, // p = 0.4: value 39, 61 %
        20..=29 => 77,  // p = 0.698: value 69, 31 %
        _ => 254,       // p = 0.0039: value 0
    };
    let p = mask(
        &d,
        "pct",
        (W, H),
        pixel,
        "mode: scale\noccupied_thresh: 1.0\nfree_thresh: 0.0\nfilter_type: 1\nbase: 100\nmultiplier: -1\n",
    );
    let g = load_map_with_masks(&warehouse(), speed(&p), &LoadOptions::default()).unwrap();
    let m = g.speed_mask().expect("a speed mask");
    assert_eq!(m.unit(), SpeedUnit::Percent);
    let top = top_speed();
    let at = |i: usize| m.limit_mps(i, top);
    let value = |shade: f64| (99.0 * (1.0 - shade / 255.0)).floor();
    assert_eq!(at(5), None);
    assert_eq!(at(100), None);
    assert!((at(15).unwrap() - (100.0 - value(153.0)) / 100.0 * top).abs() < 1e-12);
    assert!((at(25).unwrap() - (100.0 - value(77.0)) / 100.0 * top).abs() < 1e-12);
    assert_eq!(value(153.0), 39.0);
    assert_eq!(m.limited_cells(), 20 * H as usize);
    // Metres per second, raw mode: pixel value = mask value; 255 is unknown, no limit.
    let raw = |x: u32, _: u32| match x {
        0..=9 => 30,
        10..=19 => 255,
        20..=29 => 100,
        _ => 0,
    };
    let p = mask(
        &d,
        "mps",
        (W, H),
        raw,
        "mode: raw\noccupied_thresh: 1.0\nfree_thresh: 0.0\nfilter_type: 2\nbase: 0.1\nmultiplier: 0.01\n",
    );
    let g = load_map_with_masks(&warehouse(), speed(&p), &LoadOptions::default()).unwrap();
    let m = g.speed_mask().unwrap();
    assert_eq!(m.unit(), SpeedUnit::MetresPerSecond);
    assert!((m.limit_mps(3, top).unwrap() - 0.4).abs() < 1e-12);
    assert_eq!(m.limit_mps(13, top), None);
    assert!((m.limit_mps(23, top).unwrap() - 1.1).abs() < 1e-12);
    assert_eq!(m.limit_mps(40, top), None);
    // The mask is part of the map's version; the cells are not changed.
    let plain = load_map(warehouse(), &LoadOptions::default()).unwrap();
    assert_eq!(g.cells(), plain.cells());
    assert_ne!(g.version(), plain.version());
}

#[test]
fn bad_speed_masks_are_refused_naming_the_file_and_key() {
    let d = scratch("speed-bad");
    let raw = "mode: raw\noccupied_thresh: 1.0\nfree_thresh: 0.0\n";
    let some = |x: u32, _: u32| if x < 10 { 100 } else { 0 };
    let cases: Vec<(PathBuf, &str)> = vec![
        (
            mask(&d, "untyped", (W, H), some, raw),
            ": a speed mask must state filter_type: 1 (percent of top speed) or 2 (m/s)",
        ),
        (
            mask(&d, "keepout", (W, H), some, &format!("{raw}filter_type: 0\n")),
            ":8: filter_type 0 is a keepout mask",
        ),
        (
            mask(&d, "other", (W, H), some, &format!("{raw}filter_type: 9\n")),
            ":8: filter_type 9 is unknown",
        ),
        (
            // 100 - 1 x 100 = 0 %: a zero limit.
            mask(&d, "zero", (W, H), some, &format!("{raw}filter_type: 1\nbase: 100\nmultiplier: -1\n")),
            ":10: base 100 + multiplier -1 x mask value 100 is a limit of 0 %",
        ),
        (
            mask(&d, "neg", (W, H), some, &format!("{raw}filter_type: 2\nbase: -0.5\nmultiplier: 0\n")),
            ":9: base -0.5 + multiplier 0 x mask value 100 is a limit of -0.5 m/s",
        ),
        (
            mask(&d, "over", (W, H), some, &format!("{raw}filter_type: 1\nbase: 50\nmultiplier: 1\n")),
            ":10: base 50 + multiplier 1 x mask value 100 is a limit of 150 %: a percentage limit must be at most 100",
        ),
        (
            mask(&d, "word", (W, H), some, &format!("{raw}filter_type: 2\nmultiplier: fast\n")),
            ":9: multiplier \"fast\" is not a number",
        ),
        (
            mask(&d, "small", (W, H - 1), some, &format!("{raw}filter_type: 2\n")),
            "the mask is 600 x 399 cells",
        ),
    ];
    for (path, word) in cases {
        let e = load_map_with_masks(&warehouse(), speed(&path), &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(&path.display().to_string()), "{e}");
        assert!(e.contains(word), "{word}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
    // The library refuses the same numbers, naming the key.
    let fault = SpeedMask::new(SpeedUnit::MetresPerSecond, f64::NAN, 1.0, vec![1]).unwrap_err();
    assert_eq!(fault.key, "base");
    let fault = SpeedMask::new(SpeedUnit::MetresPerSecond, 0.0, 1.0, vec![101]).unwrap_err();
    assert_eq!(fault.key, "values");
}

/// Zones over the warehouse: `(x0, y0, x1, y1, limit m/s)` boxes, the lower limit where they
/// overlap, as an m/s mask of value `100 limit` (multiplier 0.01).
fn zoned(zones: &[(f64, f64, f64, f64, f64)]) -> MapHandle {
    let base = load_map(warehouse(), &LoadOptions::default()).unwrap();
    let (w, h, r) = (base.width(), base.height(), base.resolution());
    let mut values = vec![0u8; w * h];
    for j in 0..h {
        for i in 0..w {
            let (x, y) = ((i as f64 + 0.5) * r, (j as f64 + 0.5) * r);
            for &(x0, y0, x1, y1, v) in zones {
                if (x0..x1).contains(&x) && (y0..y1).contains(&y) {
                    let value = (v * 100.0).round() as u8;
                    let k = j * w + i;
                    values[k] = if values[k] == 0 {
                        value
                    } else {
                        values[k].min(value)
                    };
                }
            }
        }
    }
    let mask = SpeedMask::new(SpeedUnit::MetresPerSecond, 0.0, 0.01, values).unwrap();
    MapHandle::new(base.with_speed_mask(mask).unwrap())
}

/// The lowest limit (m/s) of the cells the exact footprint rectangle at `pose` meets, by
/// the separating-axis test against every cell square nearby.
fn limit_under(grid: &OccupancyGrid, pose: Pose2, vehicle: &Vehicle) -> Option<f64> {
    let top = top_speed();
    let mask = grid.speed_mask()?;
    let rect = corners(pose, vehicle.footprint_length, vehicle.footprint_width);
    let r = grid.resolution();
    let reach = 0.5 * vehicle.footprint_length.hypot(vehicle.footprint_width) + r;
    let (i0, i1) = (
        ((pose.x - reach) / r).floor().max(0.0) as usize,
        ((pose.x + reach) / r).ceil() as usize,
    );
    let (j0, j1) = (
        ((pose.y - reach) / r).floor().max(0.0) as usize,
        ((pose.y + reach) / r).ceil() as usize,
    );
    let mut lowest: Option<f64> = None;
    for j in j0..j1.min(grid.height()) {
        for i in i0..i1.min(grid.width()) {
            let Some(v) = mask.limit_mps(j * grid.width() + i, top) else {
                continue;
            };
            let (x, y) = (i as f64 * r, j as f64 * r);
            if rect_meets_square(&rect, x, y, x + r, y + r) {
                lowest = Some(lowest.map_or(v, |l: f64| l.min(v)));
            }
        }
    }
    lowest
}

/// Checks every reference sample of `timed` against the zones under its exact footprint:
/// the path speed at or below the limit, on a pivot the fastest corner too. Returns the
/// highest ratio of speed to limit seen inside a zone.
fn check_zones(map: &MapHandle, timed: &Timed, what: &str) -> f64 {
    let vehicle = Vehicle::default();
    let corner = 0.5 * vehicle.footprint_length.hypot(vehicle.footprint_width);
    let mut highest: f64 = 0.0;
    for r in &timed.reference {
        let Some(limit) = limit_under(map.grid(), r.pose, &vehicle) else {
            continue;
        };
        let speed = if r.direction.is_some() {
            r.v.abs() / r.side_slip.cos()
        } else {
            r.w.abs() * corner
        };
        assert!(
            speed <= limit * (1.0 + 1e-6) + 1e-9,
            "{what}: {speed} m/s where the limit is {limit} m/s, t = {}, at ({}, {})",
            r.t,
            r.pose.x,
            r.pose.y
        );
        highest = highest.max(speed / limit);
    }
    // The sprocket profile ramps within the vehicle's acceleration limit into every zone.
    let accel = Vehicle::default().max_sprocket_accel;
    for w in timed.profile.sprockets().unwrap().samples.windows(2) {
        let dt = w[1].t - w[0].t;
        if dt > 1e-6 {
            let a = (w[1].wl - w[0].wl).abs().max((w[1].wr - w[0].wr).abs()) / dt;
            assert!(a <= accel * 1.005, "{what}: {a} rad/s² at t = {}", w[0].t);
        }
    }
    highest
}

#[test]
fn every_profile_sample_keeps_the_limit_of_every_zone_its_footprint_touches() {
    // Three zones across the warehouse's aisles, one inside another.
    let zones = [
        (5.0, 2.0, 10.0, 8.0, 0.35),
        (7.0, 3.0, 8.0, 5.0, 0.15),
        (13.0, 6.0, 17.0, 18.0, 0.5),
        (17.0, 14.0, 24.0, 18.0, 0.25),
    ];
    let map = zoned(&zones);
    let plain = MapHandle::new(load_map(warehouse(), &LoadOptions::default()).unwrap());
    let profiler = profiler(ModelKind::Fitted);
    let mut rng = SplitMix64::new(7);
    let mut requests = vec![PlanRequest::new(
        Pose2::new(2.0, 3.0, std::f64::consts::FRAC_PI_2),
        Pose2::new(20.0, 16.0, 0.0),
    )];
    while requests.len() < 14 {
        requests.push(PlanRequest::new(
            support::free_warehouse_pose(&map, &mut rng),
            support::free_warehouse_pose(&map, &mut rng),
        ));
    }
    let (mut binding, mut crossing, mut timed_plans) = (0, 0, 0);
    for (n, request) in requests.iter().enumerate() {
        let Ok(zoned) = plan_and_time(planner(), &map, None, request, Some(&profiler)) else {
            continue;
        };
        let Some(timed) = zoned.timed else { continue };
        timed_plans += 1;
        let highest = check_zones(&map, &timed, &format!("plan {n}"));
        if highest > 0.0 {
            crossing += 1;
        }
        // Zones slow a plan to their limit, not far below it.
        if highest > 0.9 {
            binding += 1;
        }
        // The same plan on the map without zones drives faster somewhere in them: the
        // check above is not met by every plan anyway.
        if n == 0 {
            let free = plan_and_time(planner(), &plain, None, request, Some(&profiler))
                .unwrap()
                .timed
                .unwrap();
            let over = free.reference.iter().any(|r| {
                limit_under(map.grid(), r.pose, &Vehicle::default())
                    .is_some_and(|l| r.v.abs() > 1.5 * l)
            });
            assert!(
                over,
                "the README route crosses a zone faster without the mask"
            );
            assert!(timed.trajectory.duration() > free.trajectory.duration() + 1.0);
        }
    }
    assert!(timed_plans >= 12, "{timed_plans} plans timed");
    assert!(crossing >= 6, "only {crossing} plans cross a zone");
    assert!(binding >= 4, "only {binding} plans reach a zone's limit");
}

#[test]
fn a_percent_mask_is_of_the_top_speed_and_pivots_inside_a_zone_turn_slowly() {
    // 20 % of top speed over the whole start area, where the README plan pivots or turns.
    let base = load_map(warehouse(), &LoadOptions::default()).unwrap();
    let (w, h, r) = (base.width(), base.height(), base.resolution());
    let values: Vec<u8> = (0..w * h)
        .map(|k| {
            let (x, y) = ((k % w) as f64 * r, (k / w) as f64 * r);
            u8::from(x < 6.0 && y < 8.0) * 20
        })
        .collect();
    let mask = SpeedMask::new(SpeedUnit::Percent, 0.0, 1.0, values).unwrap();
    let map = MapHandle::new(base.with_speed_mask(mask).unwrap());
    let profiler = profiler(ModelKind::Fitted);
    let limit = 0.2 * profiler.top_speed();
    // Start facing away from the goal: the plan turns around inside the zone.
    let request = PlanRequest::new(
        Pose2::new(3.0, 4.0, std::f64::consts::PI),
        Pose2::new(20.0, 16.0, 0.0),
    );
    let timed = plan_and_time(planner(), &map, None, &request, Some(&profiler))
        .unwrap()
        .timed
        .unwrap();
    let highest = check_zones(&map, &timed, "percent");
    assert!(highest > 0.9, "{highest}");
    let vehicle = Vehicle::default();
    for s in &timed.reference {
        if s.pose.x < 5.0 && s.pose.y < 7.0 {
            assert!(s.v.abs() <= limit * (1.0 + 1e-6), "{} at t = {}", s.v, s.t);
        }
    }
    assert!(limit_under(map.grid(), request.start, &vehicle).is_some());
}
