//! Every map decoder under structured-random and mutated input: PGM (P2, P5 8 and 16 bit),
//! PNG and BMP, ROS map YAML with its image, MovingAI `.map` and `.scen`. Seeds are the shipped maps and
//! small files made here; mutations flip, insert and delete bytes, truncate, splice, and put
//! extreme tokens (huge numbers, NaN, infinities) where numbers were.
//!
//! Each case must answer `Ok` or a typed error with a one-line message, within
//! `support::fuzz::CASE_LIMIT`, holding at most a small multiple of its input's size
//! allocated (so a header that declares a huge image over a few bytes is refused before
//! anything of that size is allocated). `PROPTEST_CASES=N` runs N cases per property.

mod support;

use proptest::prelude::*;
use std::path::PathBuf;
use std::sync::OnceLock;
use support::fuzz::{assert_one_line, bounded, config, mutate, mutation, Mutation};
use trackplan::map::movingai::parse_movingai_map;
use trackplan::map::raster::{decode_image, write_pgm_p5, write_png};
use trackplan::map::ros::parse_ros_yaml;
use trackplan::map::{load_map, LoadOptions, MapError, MapLimits};
use trackplan::tools::scenario::parse_scen;

#[global_allocator]
static ALLOCATOR: support::fuzz::Counting = support::fuzz::Counting;

/// What a decoder may hold beyond a few bytes per input byte: lookup tables (65536 entries
/// of a 16-bit image), error messages and the like.
const SLACK_BYTES: usize = 1 << 20;

/// Peak allocation allowed for decoding `len` input bytes: the file's bytes, its pixels as
/// `u16` and the grid's cells are each at most a few bytes per input byte.
fn allowed(len: usize) -> usize {
    8 * len + SLACK_BYTES
}

fn shipped(name: &str) -> Vec<u8> {
    std::fs::read(support::shipped_path(name)).unwrap()
}

/// Small PGMs of every kind, plus the shipped images.
fn pgm_seeds() -> &'static [Vec<u8>] {
    static SEEDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let mut p5_16 = b"P5\n# sixteen bit\n3 2\n65535\n".to_vec();
        for v in [0u16, 65535, 1000, 40000, 3, 65534] {
            p5_16.extend(v.to_be_bytes());
        }
        vec![
            write_pgm_p5(
                5,
                4,
                255,
                &(0..20).map(|k| (k * 13) as u8).collect::<Vec<_>>(),
            ),
            b"P2\n# ascii\n4 3\n255\n0 254 205 10\n255 0 0 0\n1 2 3 254\n".to_vec(),
            b"P2 2 2 65535 0 65535 300 7".to_vec(),
            p5_16,
            shipped("corridor.pgm"),
            shipped("warehouse.pgm"),
        ]
    })
}

/// Small PNGs (grey, grey + alpha, RGB) and a BMP: compressed formats, bounded by the limits.
fn compressed_seeds() -> &'static [Vec<u8>] {
    static SEEDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        let grey: Vec<u8> = (0..48).map(|k| (k * 5) as u8).collect();
        let mut rgb = Vec::new();
        image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(5, 3, |x, y| {
            image::Rgb([(x * 50) as u8, (y * 90) as u8, 205])
        }))
        .write_to(&mut std::io::Cursor::new(&mut rgb), image::ImageFormat::Png)
        .unwrap();
        let mut bmp = Vec::new();
        image::DynamicImage::ImageRgb8(image::RgbImage::from_pixel(
            4,
            4,
            image::Rgb([254, 254, 254]),
        ))
        .write_to(&mut std::io::Cursor::new(&mut bmp), image::ImageFormat::Bmp)
        .unwrap();
        vec![
            write_png(8, 6, false, &grey).unwrap(),
            write_png(6, 4, true, &grey).unwrap(),
            rgb,
            bmp,
        ]
    })
}

/// The limits the compressed formats are fuzzed under, and what they may hold at most: the
/// decoded buffer (at most 8 bytes per cell), the cells and costs.
const SMALL: MapLimits = MapLimits { max_cells: 100_000 };
const SMALL_ALLOWED: usize = 10 * 100_000 + SLACK_BYTES;

fn yaml_seeds() -> &'static [Vec<u8>] {
    static SEEDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    SEEDS.get_or_init(|| {
        vec![
            shipped("warehouse.yaml"),
            shipped("yard.yaml"),
            b"image: \"m.pgm\"\nresolution: 0.1 # m\norigin: [-1.5, 2, 0.0]\nnegate: 1\n\
              occupied_thresh: 0.7\nfree_thresh: 0.2\nmode: scale\n---\n"
                .to_vec(),
        ]
    })
}

fn movingai_seed() -> &'static [u8] {
    b"type octile\nheight 4\nwidth 5\nmap\n.....\n.@@T.\nSWGO.\n.....\n"
}

fn scen_seed() -> &'static [u8] {
    b"version 1\n0\tm.map\t5\t4\t0\t0\t4\t3\t5.24264\n1 m.map 5 4 1 0 3 3 3.5\n"
}

/// A decoder's error must be one line; its `Ok` is checked by the caller.
fn check_error<T>(result: &Result<T, MapError>) {
    if let Err(e) = result {
        assert_one_line(&e.to_string());
    }
}

fn pick(seeds: &[Vec<u8>], k: usize) -> &[u8] {
    &seeds[k % seeds.len()]
}

fn mutations() -> impl Strategy<Value = Vec<Mutation>> {
    prop::collection::vec(mutation(), 0..6)
}

proptest! {
    #![proptest_config(config(3000))]

    #[test]
    fn mutated_pgms_decode_or_are_refused(k in any::<usize>(), m in mutations()) {
        let bytes = mutate(pick(pgm_seeds(), k), &m);
        let len = bytes.len();
        let run = bounded(move || decode_image(&bytes, "fuzz.pgm", MapLimits::default()).map(|i| i.width()));
        check_error(&run.value);
        prop_assert!(run.peak_bytes <= allowed(len), "{} bytes for {len}", run.peak_bytes);
    }

    #[test]
    fn mutated_pngs_and_bmps_decode_or_are_refused(k in any::<usize>(), m in mutations()) {
        let bytes = mutate(pick(compressed_seeds(), k), &m);
        let run = bounded(move || decode_image(&bytes, "fuzz.png", SMALL).map(|i| i.width()));
        check_error(&run.value);
        prop_assert!(run.peak_bytes <= SMALL_ALLOWED, "{} bytes", run.peak_bytes);
    }

    #[test]
    fn mutated_yaml_headers_parse_or_are_refused(k in any::<usize>(), m in mutations()) {
        let text = String::from_utf8_lossy(&mutate(pick(yaml_seeds(), k), &m)).into_owned();
        let run = bounded(move || parse_ros_yaml(&text, "fuzz.yaml"));
        check_error(&run.value);
        if let Ok(meta) = &run.value {
            prop_assert!(meta.resolution > 0.0 && meta.origin.is_finite());
        }
    }

    #[test]
    fn mutated_movingai_maps_decode_or_are_refused(m in mutations(), res in 0.01f64..2.0) {
        let text = String::from_utf8_lossy(&mutate(movingai_seed(), &m)).into_owned();
        let len = text.len();
        let run = bounded(move || parse_movingai_map(&text, "fuzz.map", res, MapLimits::default()));
        check_error(&run.value);
        prop_assert!(run.peak_bytes <= allowed(len), "{} bytes for {len}", run.peak_bytes);
    }

    #[test]
    fn mutated_scenarios_parse_or_are_refused(m in mutations()) {
        let text = String::from_utf8_lossy(&mutate(scen_seed(), &m)).into_owned();
        let len = text.len();
        let run = bounded(move || parse_scen(&text, "fuzz.scen"));
        check_error(&run.value);
        if let Ok(scenarios) = &run.value {
            for s in scenarios {
                prop_assert!(s.start.col < s.map_width && s.goal.row < s.map_height);
                prop_assert!(s.optimal_length.is_finite() && s.optimal_length >= 0.0);
            }
        }
        prop_assert!(run.peak_bytes <= allowed(len));
    }

    #[test]
    fn structured_pgm_headers_with_any_sizes_are_bounded(
        magic in prop::sample::select(vec!["P5", "P2", "P6", "P1", "P", "p5", ""]),
        width in size_token(),
        height in size_token(),
        maxval in prop::sample::select(vec!["0", "1", "255", "256", "65535", "65536", "-3"]),
        comment in prop::sample::select(vec!["", "# c\n", "#\r\n", "#no newline"]),
        separator in prop::sample::select(vec![" ", "\n", "\t", "\r\n", "", "  \n# x\n"]),
        data in prop::collection::vec(any::<u8>(), 0..256),
    ) {
        let mut bytes = format!("{magic}{separator}{comment}{width} {height}{separator}{maxval}")
            .into_bytes();
        bytes.push(b'\n');
        bytes.extend(&data);
        let len = bytes.len();
        let run = bounded(move || decode_image(&bytes, "fuzz.pgm", MapLimits::default()).map(|i| i.width()));
        check_error(&run.value);
        prop_assert!(run.peak_bytes <= allowed(len), "{} bytes for {len}", run.peak_bytes);
    }

    #[test]
    fn structured_movingai_headers_with_any_sizes_are_bounded(
        width in size_token(),
        height in size_token(),
        rows in prop::collection::vec("[.@TSWGO x]{0,8}", 0..6),
    ) {
        let text = format!("type octile\nheight {height}\nwidth {width}\nmap\n{}\n", rows.join("\n"));
        let len = text.len();
        let run = bounded(move || parse_movingai_map(&text, "fuzz.map", 0.1, MapLimits::default()));
        check_error(&run.value);
        prop_assert!(run.peak_bytes <= allowed(len), "{} bytes for {len}", run.peak_bytes);
    }

    #[test]
    fn structured_yaml_values_parse_or_are_refused(
        keys in prop::collection::vec(
            (prop::sample::select(vec![
                "image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh",
                "mode", "other",
            ]), value_token()),
            0..10,
        ),
    ) {
        let text: String = keys.iter().map(|(k, v)| format!("{k}: {v}\n")).collect();
        let run = bounded(move || parse_ros_yaml(&text, "fuzz.yaml"));
        check_error(&run.value);
    }
}

/// Image and map sizes as written in a header: small, at the limits, and far beyond.
fn size_token() -> impl Strategy<Value = String> {
    prop_oneof![
        (0usize..12).prop_map(|n| n.to_string()),
        prop::sample::select(vec![
            "10000",
            "50000",
            "100000000",
            "4294967296",
            "18446744073709551615",
            "18446744073709551616",
            "99999999999999999999999",
            "-1",
            "1e3",
            "NaN",
            "",
        ])
        .prop_map(str::to_string),
    ]
}

/// A YAML value: numbers of every kind, lists, strings.
fn value_token() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        prop::sample::select(support::fuzz::TOKENS.to_vec()).prop_map(str::to_string),
        (any::<f64>(), any::<f64>(), any::<f64>()).prop_map(|(a, b, c)| format!("[{a}, {b}, {c}]")),
        "[-0-9.,e \\[\\]]{0,12}",
        "\"[a-z./]{0,8}\"",
    ]
}

/// The scratch directory of the file-based cases.
fn files_dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| support::scratch("fuzz-map-files"))
}

proptest! {
    #![proptest_config(config(1000))]

    /// The loaders' own path (the raster borrowed from the file, cells built straight from
    /// it), through `load_map` on files: a mutated YAML over a mutated image.
    #[test]
    fn mutated_map_files_load_or_are_refused(
        y in any::<usize>(), p in any::<usize>(), my in mutations(), mp in mutations(),
        unknown_is_free in any::<bool>(),
    ) {
        let image = mutate(pick(pgm_seeds(), p), &mp);
        // The YAML names `m.pgm`; a mutation may rename it (then the image is missing).
        let yaml = String::from_utf8_lossy(&mutate(pick(yaml_seeds(), y), &my))
            .replace("warehouse.pgm", "m.pgm")
            .replace("yard.pgm", "m.pgm");
        let sub = files_dir();
        let len = image.len() + yaml.len();
        std::fs::write(sub.join("m.pgm"), &image).unwrap();
        std::fs::write(sub.join("m.yaml"), yaml).unwrap();
        let options = LoadOptions { unknown_is_free, ..LoadOptions::default() };
        for file in ["m.yaml", "m.pgm"] {
            let path = sub.join(file);
            let run = bounded(move || load_map(&path, &options));
            check_error(&run.value);
            prop_assert!(run.peak_bytes <= allowed(len), "{} bytes for {len}", run.peak_bytes);
        }
    }
}

#[test]
fn huge_declared_sizes_over_a_few_bytes_are_refused_without_allocating() {
    let cases: Vec<(&str, Vec<u8>)> = vec![
        (
            "P5 50000 x 50000",
            b"P5\n50000 50000\n255\n0123456789".to_vec(),
        ),
        (
            "P5 10000 x 10000",
            b"P5\n10000 10000\n255\n0123456789".to_vec(),
        ),
        (
            "P5 16-bit 7000 x 7000",
            b"P5\n7000 7000\n65535\n0123456789".to_vec(),
        ),
        (
            "P2 10000 x 10000",
            b"P2\n10000 10000\n255\n1 2 3 4 5".to_vec(),
        ),
        (
            "P2 u64 overflow",
            b"P2\n18446744073709551615 2\n255\n1 2".to_vec(),
        ),
    ];
    for (what, bytes) in cases {
        let run = bounded(move || {
            decode_image(&bytes, "big.pgm", MapLimits::default()).map(|i| i.width())
        });
        assert!(run.value.is_err(), "{what}");
        assert!(
            run.peak_bytes < 64 * 1024,
            "{what}: {} bytes",
            run.peak_bytes
        );
    }
    for (w, h) in [(10_000, 10_000), (50_000, 50_000), (1, 100_000_000)] {
        let text = format!(
            "type octile\nheight {h}\nwidth {w}\nmap\n{}\n",
            ".".repeat(w.min(20))
        );
        let run = bounded(move || parse_movingai_map(&text, "big.map", 0.1, MapLimits::default()));
        assert!(run.value.is_err(), "{w} x {h}");
        assert!(
            run.peak_bytes < 64 * 1024,
            "{w} x {h}: {} bytes",
            run.peak_bytes
        );
    }
    // A PNG declaring a huge image is refused by its header, before decoding.
    let mut png = write_png(1, 1, false, &[0]).unwrap();
    png[16..20].copy_from_slice(&50_000u32.to_be_bytes());
    png[20..24].copy_from_slice(&50_000u32.to_be_bytes());
    let run =
        bounded(move || decode_image(&png, "big.png", MapLimits::default()).map(|i| i.width()));
    assert!(
        run.value.is_err() && run.peak_bytes < 64 * 1024,
        "{} bytes",
        run.peak_bytes
    );
}

#[test]
fn the_seeds_themselves_decode() {
    for seed in pgm_seeds().iter().chain(compressed_seeds()) {
        decode_image(seed, "seed", MapLimits::default()).unwrap();
    }
    for seed in yaml_seeds() {
        parse_ros_yaml(std::str::from_utf8(seed).unwrap(), "seed.yaml").unwrap();
    }
    let text = std::str::from_utf8(movingai_seed()).unwrap();
    parse_movingai_map(text, "seed.map", 0.1, MapLimits::default()).unwrap();
    assert_eq!(
        parse_scen(std::str::from_utf8(scen_seed()).unwrap(), "s")
            .unwrap()
            .len(),
        2
    );
}
