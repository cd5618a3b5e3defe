//! The one support module of the tests and the benches: each test file says `mod support;`,
//! each bench `#[path = "../tests/support/mod.rs"] mod support;`.
//!
//! - [`data`]: the benchmark data sets in `../shared/bench-maps` (Nav2 maps and pairs, MovingAI
//!   maps and scenarios), skipped with a note when absent unless `TRACKPLAN_REQUIRE_DATA=1`.
//! - [`control`]: closed-form references for the controller tests.
//! - [`plan`]: the planner and profiler factories, test maps and an independent path checker.
//! - [`geometry`]: independent brute-force geometry for the map tests.
//! - [`fuzz`]: the fuzz tests' mutations, time bound and allocation count.
//! - [`logs`]: driving logs of a perturbed robot for the calibration tests.
//! - `cli` (feature `cli`): running the `trackplan` binary.
//! - `service` (feature `service`): a real gRPC server in process, clients, an HTTP client
//!   and test maps; `browser`: a headless Chromium for the viewer.
//!
//! Here: the one random generator ([`SplitMix64`], the crate's), scratch directories, the
//! shipped maps' paths and the default vehicle's collision checker.
#![allow(dead_code)]

#[cfg(feature = "service")]
pub mod browser;
#[cfg(feature = "cli")]
pub mod cli;
pub mod control;
pub mod data;
pub mod fuzz;
pub mod geometry;
pub mod logs;
pub mod plan;
#[cfg(feature = "service")]
pub mod service;

use std::path::{Path, PathBuf};
use trackplan::geometry::Pose2;
use trackplan::map::{CollisionChecker, Footprint, MapHandle};
use trackplan::model::Vehicle;

pub use trackplan::tools::rng::SplitMix64;

/// A random pose: x and y uniform in `[-half, half)` (m), yaw uniform in `[-pi, pi)` (rad).
pub fn random_pose(rng: &mut SplitMix64, half: f64) -> Pose2 {
    let pi = std::f64::consts::PI;
    Pose2::new(
        rng.uniform(-half, half),
        rng.uniform(-half, half),
        rng.uniform(-pi, pi),
    )
}

/// A fresh, empty directory `<temp>/trackplan-<pid>-<name>` (emptied first if an earlier run
/// left it). Tests in one binary run in parallel: give each its own `name`.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("trackplan-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `data` to `dir/name`; returns that path.
pub fn write(dir: &Path, name: &str, data: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, data).unwrap();
    p
}

/// Writes `<dir>/<stem>.yaml` + `.png`: a map_server image of `size` pixels at 0.05 m from
/// the origin (the shipped warehouse's geometry at 600 x 400), pixel (col, row from the top)
/// `pixel(col, row)`, its YAML the keys `image`, `resolution`, `origin`, `negate` (lines 1-4)
/// then the lines `keys`. Returns the YAML's path.
pub fn write_mask(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    pixel: impl Fn(u32, u32) -> u8,
    keys: &str,
) -> PathBuf {
    image::GrayImage::from_fn(size.0, size.1, |x, y| image::Luma([pixel(x, y)]))
        .save(dir.join(format!("{stem}.png")))
        .unwrap();
    let yaml =
        format!("image: {stem}.png\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n{keys}");
    write(dir, &format!("{stem}.yaml"), yaml)
}

/// A pose on the shipped warehouse (x in 1..29 m, y in 1..19 m, any yaw) whose default
/// footprint is free with 0.3 m to spare, drawn from `rng`.
pub fn free_warehouse_pose(map: &MapHandle, rng: &mut SplitMix64) -> Pose2 {
    let checker = default_checker(map);
    loop {
        let p = Pose2::new(
            rng.uniform(1.0, 29.0),
            rng.uniform(1.0, 19.0),
            rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
        );
        if checker.pose_free_with_margin(p, 0.3) {
            return p;
        }
    }
}

/// The crate's shipped maps, `<crate>/maps`.
pub fn maps_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("maps")
}

/// The path of a file shipped in `maps/`, e.g. `shipped_path("warehouse.yaml")`.
pub fn shipped_path(file: &str) -> PathBuf {
    maps_dir().join(file)
}

/// The collision checker of the default vehicle's footprint on `map`.
pub fn default_checker(map: &MapHandle) -> CollisionChecker {
    checker_for(map, &Vehicle::default())
}

/// A checker on `map` with `vehicle`'s footprint.
pub fn checker_for(map: &MapHandle, vehicle: &Vehicle) -> CollisionChecker {
    CollisionChecker::new(map.clone(), Footprint::from_vehicle(vehicle).unwrap())
}
