//! Bad map input, one class per test: each is refused with one line that says what is wrong,
//! where (file and line), and what is allowed, with numbers in a readable form.

mod support;

use support::{scratch, write};
use trackplan::geometry::Pose2;
use trackplan::map::ros::parse_ros_yaml;
use trackplan::map::{
    load_map, Cell, LoadOptions, MapError, MapLimits, OccupancyGrid, MAX_COORDINATE,
    MAX_RESOLUTION, MIN_RESOLUTION,
};
use trackplan::tools::scenario::load_scen;

fn yaml(resolution: &str, origin: &str) -> String {
    format!(
        "image: m.pgm\nresolution: {resolution}\norigin: {origin}\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
}

/// A one-line message of reasonable length (no 300-digit numbers, no quoted file contents).
fn assert_one_short_line(e: &str) {
    assert!(!e.contains('\n') && e.len() < 240, "{} chars: {e}", e.len());
}

#[test]
fn absurd_yaml_resolutions_are_refused_on_their_line_with_the_allowed_range() {
    assert_eq!((MIN_RESOLUTION, MAX_RESOLUTION), (1e-4, 1e3));
    for (value, shown) in [
        ("1e-300", "1e-300"),
        ("0.00001", "1e-5"),
        ("1e308", "1e308"),
        ("5000", "5000.0"),
        ("-0.05", "-0.05"),
    ] {
        let e = parse_ros_yaml(&yaml(value, "[0, 0, 0]"), "m.yaml")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "m.yaml:2: resolution {shown} m/cell is invalid: it must be a number from 0.0001 to 1000 m/cell"
            )
        );
    }
    // The range's ends are accepted.
    for value in ["0.0001", "1000"] {
        assert!(parse_ros_yaml(&yaml(value, "[0, 0, 0]"), "m.yaml").is_ok());
    }
}

#[test]
fn absurd_yaml_origins_are_refused_on_their_line() {
    assert_eq!(MAX_COORDINATE, 1e6);
    for (origin, word) in [
        ("[1e300, 0, 0]", "origin x = 1e300 m is out of range"),
        (
            "[0, -2000000, 0]",
            "origin y = -2000000.0 m is out of range",
        ),
        ("[0, 1e999, 0]", "is not a finite number"),
    ] {
        let e = parse_ros_yaml(&yaml("0.05", origin), "m.yaml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m.yaml:3: ") && e.contains(word), "{e}");
        assert_one_short_line(&e);
    }
}

#[test]
fn a_map_reaching_beyond_the_coordinate_range_is_refused_naming_the_file() {
    let d = scratch("extent");
    // 2000 cells of 900 m reach 1800 km.
    let mut pgm = b"P5\n2000 1\n255\n".to_vec();
    pgm.extend(std::iter::repeat_n(254u8, 2000));
    write(&d, "m.pgm", &pgm);
    let y = write(&d, "m.yaml", yaml("900", "[0, 0, 0]"));
    let e = load_map(&y, &LoadOptions::default()).unwrap_err();
    match &e {
        MapError::InFile { path, source } => {
            assert_eq!(path, &y.display().to_string());
            assert!(matches!(**source, MapError::OutOfRange { width: 2000, .. }));
        }
        other => panic!("{other:?}"),
    }
    let text = e.to_string();
    assert!(text.contains("(1800000.0, 900.0) m"), "{text}");
    assert!(text.contains("±1000000 m"), "{text}");
    assert_one_short_line(&text);
}

#[test]
fn grid_constructors_enforce_the_same_ranges() {
    let filled = |res: f64, origin: Pose2| {
        OccupancyGrid::filled(4, 4, res, origin, Cell::Free, MapLimits::default())
    };
    for res in [1e-300, 5e-5, 2e3, f64::INFINITY, f64::NAN] {
        assert!(
            matches!(
                filled(res, Pose2::default()),
                Err(MapError::InvalidResolution { .. })
            ),
            "{res}"
        );
    }
    assert!(matches!(
        filled(0.05, Pose2::new(-2e6, 0.0, 0.0)),
        Err(MapError::InvalidOrigin { .. })
    ));
    assert!(matches!(
        filled(0.05, Pose2::new(1e6 - 0.1, 0.0, 0.0)),
        Err(MapError::OutOfRange { .. })
    ));
    assert!(filled(0.05, Pose2::new(1e6 - 0.2, -1e6, 0.0)).is_ok());
    // Upsampling may not go below the finest resolution either.
    let g = filled(0.001, Pose2::default()).unwrap();
    assert!(matches!(
        g.upsampled(20, MapLimits::default()),
        Err(MapError::InvalidResolution { .. })
    ));
    let e = filled(1e300, Pose2::default()).unwrap_err().to_string();
    assert!(e.contains("resolution 1e300 m/cell"), "{e}");
}

#[test]
fn a_bad_resolution_for_a_bare_image_or_movingai_map_names_the_file() {
    let d = scratch("bare");
    let pgm = write(&d, "m.pgm", b"P2\n1 1\n255\n254\n");
    let map = write(&d, "m.map", b"type octile\nheight 1\nwidth 1\nmap\n.\n");
    for path in [pgm, map] {
        let options = LoadOptions {
            resolution: Some(1e-300),
            ..LoadOptions::default()
        };
        let e = load_map(&path, &options).unwrap_err().to_string();
        assert!(
            e.starts_with(&format!("{}: resolution 1e-300 m/cell", path.display())),
            "{e}"
        );
    }
}

#[test]
fn a_binary_movingai_map_says_what_it_is_not_an_encoding_error() {
    let d = scratch("binary");
    // A PGM image saved under a .map name.
    let mut pgm = b"P5\n2 2\n255\n".to_vec();
    pgm.extend([0u8, 254, 254, 0]);
    let p = write(&d, "image.map", &pgm);
    let e = load_map(&p, &LoadOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            MapError::NotText {
                line: 4,
                offset: 11,
                byte: 0,
                ..
            }
        ),
        "{e:?}"
    );
    let text = e.to_string();
    assert!(
        text.starts_with(&format!(
            "{}:4: not a MovingAI map (.map): byte 0x00 at offset 11 is not text",
            p.display()
        )),
        "{text}"
    );
    assert!(text.contains("looks like an image"), "{text}");
    assert!(!text.contains("UTF-8"), "{text}");
    // Bytes that are not UTF-8 at all, with no recognisable magic.
    let p = write(&d, "noise.map", [b't', b'y', 0xff, 0xfe, b'\n']);
    let text = load_map(&p, &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        text.ends_with(":1: not a MovingAI map (.map): byte 0xff at offset 2 is not text"),
        "{text}"
    );
    // The same for scenarios and map YAML.
    let p = write(&d, "s.scen", [0x1f, 0x8b, 8, 0]);
    let text = load_scen(&p).unwrap_err().to_string();
    assert!(
        text.contains("not a MovingAI scenario (.scen)") && text.contains("gzip"),
        "{text}"
    );
    let p = write(&d, "m.yaml", [0x89, b'P', b'N', b'G', 13, 10, 26, 10]);
    let text = load_map(&p, &LoadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("not a ROS map YAML (.yaml)") && text.contains("looks like an image"),
        "{text}"
    );
}

#[test]
fn a_yaml_naming_a_missing_image_names_the_yaml_its_line_and_the_resolved_path() {
    let d = scratch("noimage");
    let text = "# a map\nresolution: 0.05\nimage: maps/gone.pgm\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    let y = write(&d, "site.yaml", text);
    let e = load_map(&y, &LoadOptions::default()).unwrap_err();
    let resolved = d.join("maps/gone.pgm");
    match &e {
        MapError::MissingImage {
            yaml,
            line,
            image,
            resolved: r,
            ..
        } => {
            assert_eq!(yaml, &y.display().to_string());
            assert_eq!((*line, image.as_str()), (3, "maps/gone.pgm"));
            assert_eq!(r, &resolved.display().to_string());
        }
        other => panic!("{other:?}"),
    }
    let text = e.to_string();
    assert!(
        text.starts_with(&format!(
            "{}:3: image `maps/gone.pgm` cannot be read as {}: ",
            y.display(),
            resolved.display()
        )),
        "{text}"
    );
    assert!(text.contains("YAML file's folder"), "{text}");
}

#[test]
fn quoted_file_contents_are_cut_short() {
    let long = "x".repeat(5000);
    let e = parse_ros_yaml(&format!("image: m.pgm\nresolution: {long}\n"), "m.yaml")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("m.yaml:2: resolution \"xxxx") && e.contains("is not a number"),
        "{e}"
    );
    assert_one_short_line(&e);
    let e = trackplan::map::movingai::parse_movingai_map(
        &format!("{long}\n"),
        "m.map",
        0.1,
        MapLimits::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("m.map:1: expected `type`, found \"xxxx"),
        "{e}"
    );
    assert_one_short_line(&e);
}

#[test]
fn a_caller_built_image_is_checked_against_the_limits() {
    use trackplan::map::ros::{grid_from_image, RosMapMeta};
    let meta = RosMapMeta::defaults("img", 0.05);
    let img =
        image::DynamicImage::ImageLuma8(image::GrayImage::from_pixel(40, 30, image::Luma([254])));
    let small = MapLimits { max_cells: 1000 };
    let e = grid_from_image(&img, &meta, small).unwrap_err();
    assert!(
        matches!(
            e,
            MapError::TooLarge {
                width: 40,
                height: 30,
                ..
            }
        ),
        "{e}"
    );
    let g = grid_from_image(&img, &meta, MapLimits::default()).unwrap();
    assert!(g.cells().iter().all(|&c| c == Cell::Free));
}
