//! The shipped maps: registry loading, byte-exact regeneration, and that they are usable.

mod support;

use std::path::PathBuf;
use support::{default_checker, maps_dir, scratch, shipped_path, write};
use trackplan::geometry::Pose2;
use trackplan::map::ros::{encode_ros, ImageFormat};
use trackplan::map::{LoadOptions, MapError, MapRegistry};
use trackplan::tools::generate::{project_maps, CORRIDOR_PATH};

#[test]
fn regenerating_gives_the_shipped_bytes() {
    for (id, grid) in project_maps() {
        let files = encode_ros(&grid, &format!("{id}.pgm"), ImageFormat::Pgm).unwrap();
        let pgm = std::fs::read(maps_dir().join(format!("{id}.pgm"))).unwrap();
        let yaml = std::fs::read_to_string(maps_dir().join(format!("{id}.yaml"))).unwrap();
        assert!(
            files.image == pgm,
            "{id}.pgm differs: run `cargo run --release --bin make_maps -- maps/`"
        );
        assert_eq!(files.yaml, yaml, "{id}.yaml differs");
        assert!(pgm.len() < 1_000_000, "{id}.pgm is {} bytes", pgm.len());
    }
}

#[test]
fn registry_loads_every_shipped_map_by_id_and_version() {
    let reg = MapRegistry::load_dir(maps_dir(), &LoadOptions::default()).unwrap();
    assert_eq!(
        reg.ids().collect::<Vec<_>>(),
        ["corridor", "warehouse", "yard"]
    );
    for (id, grid) in project_maps() {
        let h = reg.get(id).unwrap();
        assert_eq!(h.grid().cells(), grid.cells());
        assert!(reg.get_version(id, grid.version()).is_some());
        assert!(reg.get_version(id, grid.version() ^ 1).is_none());
    }
}

/// A scratch directory `name` with the shipped corridor map and a file `file` holding `text`.
fn corridor_and(name: &str, file: &str, text: &str) -> PathBuf {
    let d = scratch(name);
    for shipped in ["corridor.yaml", "corridor.pgm"] {
        std::fs::copy(shipped_path(shipped), d.join(shipped)).unwrap();
    }
    write(&d, file, text);
    d
}

#[test]
fn a_bad_file_fails_the_registry_naming_it() {
    let d = corridor_and(
        "bad",
        "broken.map",
        "type octile\nheight 1\nwidth 2\nmap\n.?\n",
    );
    let e = MapRegistry::load_dir(&d, &LoadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("broken.map:5:"), "{e}");
}

/// A PGM that no YAML names is not served (it has no resolution or origin) and is reported;
/// the images the YAMLs name are not.
#[test]
fn a_pgm_no_yaml_names_is_reported_not_served() {
    let d = corridor_and("unpaired", "stray.pgm", "P2\n1 1\n255\n254\n");
    let reg = MapRegistry::load_dir(&d, &LoadOptions::default()).unwrap();
    assert_eq!(reg.ids().collect::<Vec<_>>(), ["corridor"]);
    assert_eq!(reg.unpaired_images(), [d.join("stray.pgm")]);
    let shipped = MapRegistry::load_dir(maps_dir(), &LoadOptions::default()).unwrap();
    assert!(shipped.unpaired_images().is_empty());
}

#[test]
fn duplicate_ids_are_an_error() {
    let d = corridor_and(
        "dup",
        "corridor.map",
        "type octile\nheight 1\nwidth 1\nmap\n.\n",
    );
    let e = MapRegistry::load_dir(&d, &LoadOptions::default()).unwrap_err();
    assert!(matches!(e, MapError::DuplicateId { .. }), "{e}");
    assert!(MapRegistry::load_dir(d.join("nope"), &LoadOptions::default()).is_err());
}

#[test]
fn shipped_maps_have_the_advertised_geometry() {
    let reg = MapRegistry::load_dir(maps_dir(), &LoadOptions::default()).unwrap();
    // Warehouse: the robot pivots a full turn in every aisle (aisle centres y = 1.1 + 3k).
    let wh = default_checker(reg.get("warehouse").unwrap());
    for k in 0..6 {
        let pose = Pose2::new(8.5, 1.1 + 3.0 * k as f64, 0.0);
        assert!(wh.pivot_free(pose, std::f64::consts::TAU), "aisle {k}");
    }
    // Corridor: drivable along every straight leg, but too narrow to pivot mid-leg.
    let co = default_checker(reg.get("corridor").unwrap());
    for leg in CORRIDOR_PATH.windows(2) {
        let ((ax, ay), (bx, by)) = (leg[0], leg[1]);
        let yaw = (by - ay).atan2(bx - ax);
        let len = (bx - ax).hypot(by - ay);
        let start = Pose2::new(ax + 0.5 * yaw.cos(), ay + 0.5 * yaw.sin(), yaw);
        assert!(co.arc_free(start, 0.0, len - 1.0), "leg from ({ax}, {ay})");
        let mid = Pose2::new(0.5 * (ax + bx), 0.5 * (ay + by), yaw);
        assert!(
            !co.pivot_free(mid, std::f64::consts::FRAC_PI_2),
            "pivot mid-leg at ({ax}, {ay})"
        );
    }
}
