//! File formats: round trips, ROS semantics, MovingAI maps and scenarios, the benchmark
//! maps, and every malformed input, one by one.

mod support;

use support::{data, scratch, write, SplitMix64};
use trackplan::geometry::{Point2, Pose2};
use trackplan::map::movingai::parse_movingai_map;
use trackplan::map::raster::decode_image;
use trackplan::map::ros::{encode_ros, parse_ros_yaml, write_ros, ImageFormat};
use trackplan::map::{load_map, Cell, LoadOptions, MapError, MapLimits, OccupancyGrid};
use trackplan::tools::scenario::parse_scen;

const YAML_OK: &str = "image: m.pgm\nresolution: 0.5\norigin: [1.0, -2.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";

/// Loads `yaml` next to `pgm` bytes named m.pgm.
fn load_pair(name: &str, yaml: &str, pgm: &[u8]) -> Result<OccupancyGrid, MapError> {
    let d = scratch(name);
    write(&d, "m.pgm", pgm);
    let y = write(&d, "m.yaml", yaml);
    load_map(y, &LoadOptions::default())
}

fn err_text(r: Result<OccupancyGrid, MapError>) -> String {
    r.expect_err("expected an error").to_string()
}

#[test]
fn ros_round_trip_keeps_cells_and_version() {
    let mut rng = SplitMix64::new(1);
    let mut g = OccupancyGrid::filled(
        37,
        23,
        0.05,
        Pose2::new(-3.25, 1.5, 0.0),
        Cell::Free,
        MapLimits::default(),
    )
    .unwrap();
    for j in 0..23 {
        for i in 0..37 {
            let r = rng.uniform(0.0, 1.0);
            g.set(
                i,
                j,
                if r < 0.2 {
                    Cell::Occupied
                } else if r < 0.3 {
                    Cell::Unknown
                } else {
                    Cell::Free
                },
            );
        }
    }
    let d = scratch("roundtrip");
    write_ros(&g, &d, "rt", ImageFormat::Pgm).unwrap();
    let back = load_map(d.join("rt.yaml"), &LoadOptions::default()).unwrap();
    assert_eq!(back.cells(), g.cells());
    assert_eq!(
        (
            back.width(),
            back.height(),
            back.resolution(),
            back.origin()
        ),
        (37, 23, 0.05, Point2::new(-3.25, 1.5))
    );
    assert_eq!(back.version(), g.version());
}

#[test]
fn ros_pixels_follow_map_server_semantics_and_top_row_first() {
    // 3 x 2 image, top row [0 205 254], bottom row [254 254 0].
    let pgm = b"P5\n3 2\n255\n\x00\xcd\xfe\xfe\xfe\x00";
    let g = load_pair("semantics", YAML_OK, pgm).unwrap();
    assert_eq!(g.get(0, 1), Some(Cell::Occupied));
    assert_eq!(g.get(1, 1), Some(Cell::Unknown));
    assert_eq!(g.get(2, 1), Some(Cell::Free));
    assert_eq!(g.get(2, 0), Some(Cell::Occupied));
    // Cell (0, 1) (file row 0) has its centre at origin + (0.25, 0.75).
    assert_eq!(g.file_cell_centre(0, 0), Some(Point2::new(1.25, -1.25)));
    assert_eq!(g.cell_centre(0, 1), Point2::new(1.25, -1.25));
    // negate: p = v / 255: 0 -> free, 205 -> 0.80 occupied, 254 -> occupied.
    let neg = load_pair("negate", &YAML_OK.replace("negate: 0", "negate: 1"), pgm).unwrap();
    assert_eq!(neg.get(0, 1), Some(Cell::Free));
    assert_eq!(neg.get(1, 1), Some(Cell::Occupied));
    assert_eq!(neg.get(2, 1), Some(Cell::Occupied));
}

#[test]
fn ascii_p2_with_comments_and_16_bit_p5_load() {
    let p2 = b"P2\n# a comment\n2 2 # trailing\n10\n0 10\n5 10\n";
    let g = load_pair("p2", YAML_OK, p2).unwrap();
    // p = (10 - v) / 10: 0 -> 1.0 occupied, 10 -> 0 free, 5 -> 0.5 unknown.
    assert_eq!(
        g.cells(),
        &[Cell::Unknown, Cell::Free, Cell::Occupied, Cell::Free]
    );
    let p5 = b"P5 2 1 65535\n\x00\x00\xff\xff";
    let g = load_pair("p5_16", YAML_OK, p5).unwrap();
    assert_eq!(g.cells(), &[Cell::Occupied, Cell::Free]);
}

#[test]
fn bare_pgm_uses_map_server_defaults() {
    let d = scratch("bare");
    let p = write(&d, "x.pgm", b"P5\n2 1\n255\n\x00\xfe");
    let g = load_map(
        &p,
        &LoadOptions {
            resolution: Some(0.2),
            ..LoadOptions::default()
        },
    )
    .unwrap();
    assert_eq!((g.resolution(), g.origin()), (0.2, Point2::new(0.0, 0.0)));
    assert_eq!(g.cells(), &[Cell::Occupied, Cell::Free]);
}

#[test]
fn nav2_benchmark_maps_load_with_their_stated_occupancy() {
    let Some(sets) = data::nav2_all() else {
        return;
    };
    for (set, stated) in sets.iter().zip([0.10, 0.15, 0.206]) {
        let g = set.map.grid();
        assert_eq!((g.width(), g.height(), g.resolution()), (2000, 2000, 0.05));
        let f = g.occupied_fraction();
        assert!((f - stated).abs() < 0.006, "{}: {f}", set.density);
    }
}

#[test]
fn movingai_benchmark_scenarios_start_and_end_on_free_cells() {
    for name in data::MOVINGAI_SCENARIO_MAPS {
        let Some((scen, g)) = data::movingai_scenarios(name) else {
            return;
        };
        for s in &scen {
            for (what, p) in [
                ("start", s.start_world(&g).unwrap()),
                ("goal", s.goal_world(&g).unwrap()),
            ] {
                let (i, j) = g.cell_of(p);
                assert!(!g.is_blocked(i, j), "{name}: {what} {s:?} is blocked");
            }
        }
    }
}

#[test]
fn movingai_map_terrain_and_orientation() {
    let text = "type octile\nheight 2\nwidth 4\nmap\nG@TS\n.OW.\n";
    let g = parse_movingai_map(text, "t.map", 0.1, MapLimits::default()).unwrap();
    // File row 0 is the top row (j = 1).
    let top: Vec<Cell> = (0..4).map(|i| g.get(i, 1).unwrap()).collect();
    let bottom: Vec<Cell> = (0..4).map(|i| g.get(i, 0).unwrap()).collect();
    use Cell::*;
    assert_eq!(top, [Free, Occupied, Occupied, Free]);
    assert_eq!(bottom, [Free, Occupied, Occupied, Free]);
    let c = g.file_cell_centre(3, 0).unwrap();
    assert!((c.x - 0.35).abs() < 1e-12 && (c.y - 0.15).abs() < 1e-12);
}

#[test]
fn scenario_lines_parse_and_convert_to_world_points() {
    let text = "version 1\n0\tmaps/x/t.map\t4\t2\t3\t0\t0\t1\t3.5\n";
    let s = parse_scen(text, "t.scen").unwrap();
    assert_eq!(s.len(), 1);
    let g = parse_movingai_map(
        "type octile\nheight 2\nwidth 4\nmap\n....\n....\n",
        "t.map",
        0.5,
        MapLimits::default(),
    )
    .unwrap();
    assert_eq!(s[0].start_world(&g).unwrap(), Point2::new(1.75, 0.75));
    assert_eq!(s[0].goal_world(&g).unwrap(), Point2::new(0.25, 0.25));
    assert_eq!(s[0].optimal_length, 3.5);
    let small = parse_movingai_map(
        "type octile\nheight 1\nwidth 4\nmap\n....\n",
        "t.map",
        0.5,
        MapLimits::default(),
    )
    .unwrap();
    assert!(s[0].start_world(&small).is_err());
}

// ---- malformed input, one case at a time ----

#[test]
fn truncated_pgm_is_an_error() {
    let e = err_text(load_pair("trunc", YAML_OK, b"P5\n3 2\n255\n\x00\x00"));
    assert!(
        e.contains("truncated") && e.contains("expected 6 bytes, found 2"),
        "{e}"
    );
}

#[test]
fn p2_with_too_few_pixels_is_an_error() {
    let e = err_text(load_pair("fewpix", YAML_OK, b"P2\n2 2\n255\n1 2\n3\n"));
    assert!(e.contains("m.pgm: cannot decode the image"), "{e}");
}

#[test]
fn bad_image_magic_is_an_error() {
    let e = err_text(load_pair("magic", YAML_OK, b"P9\n1 1\n255\n\x00"));
    assert!(
        e.contains(":1:") && e.contains("PGM (P2 / P5), PNG or BMP"),
        "{e}"
    );
}

#[test]
fn bad_pgm_header_number_is_an_error_naming_the_image() {
    let e = err_text(load_pair("hdr", YAML_OK, b"P5\n# c\nx 1\n255\n\x00"));
    assert!(e.contains("m.pgm: cannot decode the image"), "{e}");
}

#[test]
fn bad_maxval_is_an_error() {
    for (name, pgm) in [
        ("max0", &b"P5\n1 1\n0\n\x00"[..]),
        ("maxbig", &b"P5\n1 1\n70000\n\x00\x00"[..]),
    ] {
        let e = err_text(load_pair(name, YAML_OK, pgm));
        assert!(
            e.to_lowercase().contains("maxval") && e.contains("m.pgm"),
            "{e}"
        );
    }
}

#[test]
fn a_sample_above_maxval_reads_as_white() {
    // The decoder rescales maxval 10 to 255 and saturates 11 at 255: p = 0, free.
    let g = load_pair("above", YAML_OK, b"P2\n2 1\n10\n10 11\n").unwrap();
    assert_eq!(g.cells(), &[Cell::Free, Cell::Free]);
}

#[test]
fn bad_resolutions_are_errors() {
    for r in ["-0.05", "0", "nan", "inf", "abc"] {
        let y = YAML_OK.replace("resolution: 0.5", &format!("resolution: {r}"));
        let e = parse_ros_yaml(&y, "m.yaml").unwrap_err().to_string();
        assert!(
            e.starts_with("m.yaml:2:") && e.contains("resolution"),
            "{r}: {e}"
        );
    }
    let e = parse_movingai_map(
        "type octile\nheight 1\nwidth 1\nmap\n.\n",
        "t.map",
        -1.0,
        MapLimits::default(),
    )
    .unwrap_err();
    assert!(matches!(e, MapError::InvalidResolution { .. }), "{e}");
    let e = OccupancyGrid::filled(
        1,
        1,
        f64::NAN,
        Pose2::default(),
        Cell::Free,
        MapLimits::default(),
    )
    .unwrap_err();
    assert!(matches!(e, MapError::InvalidResolution { .. }));
}

#[test]
fn bad_thresholds_are_errors() {
    for (occ, free) in [
        ("0.1", "0.5"),
        ("1.5", "0.1"),
        ("0.6", "-0.1"),
        ("0.5", "0.5"),
    ] {
        let y = YAML_OK
            .replace("occupied_thresh: 0.65", &format!("occupied_thresh: {occ}"))
            .replace("free_thresh: 0.196", &format!("free_thresh: {free}"));
        let e = parse_ros_yaml(&y, "m.yaml").unwrap_err().to_string();
        assert!(
            e.starts_with("m.yaml:6: occupied_thresh") && e.contains("are invalid"),
            "{occ} {free}: {e}"
        );
    }
}

#[test]
fn yaml_key_errors_name_their_line() {
    let cases = [
        ("image: m.pgm\nresolution: 0.5\norigin: [1.0, 2.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", ":3:", "3 numbers"),
        ("image: m.pgm\nresolution: 0.5\norigin: [1.0, x, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", ":3:", "finite"),
        ("image: m.pgm\nresolution: 0.5\norigin: [1.0, 2.0, 0.5]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", ":3:", "yaw"),
        ("image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nnegate: 2\noccupied_thresh: 0.65\nfree_thresh: 0.196\n", ":4:", "negate"),
        ("image: m.pgm\nresolution: 0.5\nresolution: 0.5\n", ":3:", "duplicated key"),
        ("image: m.pgm\njust text\n", ":3:", "expect ':'"),
        ("- a\n- b\n", ":1:", "expected `key: value` lines"),
        ("image: m.pgm\nresolution: 0.5\norigin: 3\n", ":3:", "must be a list"),
        ("image: [a]\n", ":1:", "image must be a file name"),
        ("image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\noccupied_thresh: high\nfree_thresh: 0.196\n", ":4:", "occupied_thresh \"high\" is not a number"),
        ("image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\nfree_thresh: 0.196\n", ":4:", "occupied_thresh"),
        ("image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: fancy\n", ":6:", "mode"),
    ];
    for (yaml, line, word) in cases {
        let e = parse_ros_yaml(yaml, "m.yaml").unwrap_err().to_string();
        assert!(e.contains(line) && e.contains(word), "{yaml:?}: {e}");
    }
}

#[test]
fn missing_image_file_is_an_error_naming_it() {
    let d = scratch("noimg");
    let y = write(
        &d,
        "m.yaml",
        YAML_OK.replace("m.pgm", "gone.pgm").as_bytes(),
    );
    let e = err_text(load_map(y, &LoadOptions::default()));
    assert!(e.contains("gone.pgm"), "{e}");
}

#[test]
fn unknown_extension_is_an_error() {
    let e = err_text(load_map("/tmp/whatever.tiff", &LoadOptions::default()));
    assert!(e.contains("unknown map format"), "{e}");
}

#[test]
fn movingai_malformed_inputs_are_errors_with_lines() {
    let cases = [
        (
            "type octile\nheight 2\nwidth 3\nmap\n..x\n...\n",
            ":5:",
            "unknown terrain character 'x' at column 2",
        ),
        (
            "type octile\nheight 2\nwidth 3\nmap\n...\n....\n",
            ":6:",
            "4 characters, expected 3",
        ),
        (
            "type octile\nheight 2\nwidth 3\nmap\n...\n",
            ":5:",
            "1 rows",
        ),
        (
            "type octile\nheight 1\nwidth 3\nmap\n...\n...\n",
            ":6:",
            "extra row",
        ),
        ("type hex\nheight 1\nwidth 1\nmap\n.\n", ":1:", "octile"),
        ("type octile\nwidth 1\nheight 1\nmap\n.\n", ":2:", "height"),
        (
            "type octile\nheight -1\nwidth 1\nmap\n.\n",
            ":2:",
            "non-negative",
        ),
        ("type octile\nheight 1\nwidth 1\n", ":3:", "map"),
    ];
    for (text, line, word) in cases {
        let e = parse_movingai_map(text, "t.map", 0.1, MapLimits::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains(line) && e.contains(word), "{text:?}: {e}");
    }
}

#[test]
fn scen_malformed_inputs_are_errors_with_lines() {
    let cases = [
        ("version 2\n", ":1:", "version 1"),
        ("", ":1:", "version 1"),
        (
            "version 1\n0\tm.map\t4\t2\t3\t0\t0\t1\n",
            ":2:",
            "9 tab-separated columns, found 8",
        ),
        (
            "version 1\n0\tm.map\t4\t2\tx\t0\t0\t1\t1.0\n",
            ":2:",
            "start x",
        ),
        (
            "version 1\n0\tm.map\t4\t2\t4\t0\t0\t1\t1.0\n",
            ":2:",
            "outside",
        ),
        (
            "version 1\n0\tm.map\t4\t2\t3\t0\t0\t1\t-1\n",
            ":2:",
            "optimal length",
        ),
    ];
    for (text, line, word) in cases {
        let e = parse_scen(text, "t.scen").unwrap_err().to_string();
        assert!(e.contains(line) && e.contains(word), "{text:?}: {e}");
    }
}

#[test]
fn huge_dimensions_are_refused_before_allocating() {
    let limits = MapLimits {
        max_cells: 1_000_000,
    };
    let e = decode_image(b"P5\n100000 100000\n255\n", "big.pgm", limits).unwrap_err();
    assert!(matches!(e, MapError::TooLarge { .. }), "{e}");
    let e = decode_image(b"P5\n4294967295 2\n255\n", "big.pgm", MapLimits::default()).unwrap_err();
    assert!(matches!(e, MapError::TooLarge { .. }), "{e}");
    let e = parse_movingai_map(
        "type octile\nheight 1000000000\nwidth 1000000000\nmap\n",
        "t.map",
        0.1,
        MapLimits::default(),
    )
    .unwrap_err();
    assert!(matches!(e, MapError::TooLarge { .. }), "{e}");
    let e = decode_image(b"P5\n0 5\n255\n", "z.pgm", limits).unwrap_err();
    assert!(
        matches!(e, MapError::Empty { .. } | MapError::Image { .. }),
        "{e}"
    );
    let e = decode_image(b"P5\n99999999999999999999999 5\n255\n", "z.pgm", limits).unwrap_err();
    assert!(matches!(e, MapError::Image { .. }), "{e}");
}

#[test]
fn grid_construction_rejects_bad_input() {
    let e = OccupancyGrid::new(2, 2, 0.1, Pose2::default(), vec![Cell::Free; 3]).unwrap_err();
    assert!(matches!(e, MapError::CellCount { found: 3, .. }));
    let e =
        OccupancyGrid::new(2, 2, 0.1, Pose2::new(0.0, 0.0, 0.3), vec![Cell::Free; 4]).unwrap_err();
    assert!(matches!(e, MapError::RotatedOrigin { .. }));
    let e = OccupancyGrid::new(
        2,
        2,
        0.1,
        Pose2::new(f64::NAN, 0.0, 0.0),
        vec![Cell::Free; 4],
    )
    .unwrap_err();
    assert!(matches!(e, MapError::InvalidOrigin { .. }));
    let g = OccupancyGrid::new(2, 2, 0.1, Pose2::default(), vec![Cell::Free; 4]).unwrap();
    assert_eq!(
        encode_ros(&g, "a.pgm", ImageFormat::Pgm)
            .unwrap()
            .image
            .len(),
        "P5\n2 2\n255\n".len() + 4
    );
}
