//! Map images through the `image` crate and map_server YAML through `saphyr`: map_server's
//! documented pixel rules evaluated by hand, pixel by pixel, for PGM, PNG (grey, grey +
//! alpha, RGB, 16 bit) and BMP, ordinary YAML styles, and a PNG copy of a shipped map that
//! plans exactly like the PGM.

mod support;

use image::{DynamicImage, GrayAlphaImage, GrayImage, ImageBuffer, Luma, LumaA, Rgb, RgbImage};
use std::path::Path;
use std::time::Duration;
use support::plan::planner;
use support::{scratch, shipped_path, write};
use trackplan::geometry::Pose2;
use trackplan::map::{load_map, Cell, LoadOptions, MapHandle, OccupancyGrid};
use trackplan::plan::PlanRequest;

const F: Cell = Cell::Free;
const O: Cell = Cell::Occupied;
const U: Cell = Cell::Unknown;

fn yaml(image: &str, extra: &str) -> String {
    format!(
        "image: {image}\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n{extra}"
    )
}

/// Saves `img` as `name` in a fresh folder with a YAML adding `extra` keys, and loads it.
fn load_saved(dir: &str, img: &DynamicImage, name: &str, extra: &str) -> OccupancyGrid {
    let d = scratch(dir);
    img.save(d.join(name)).unwrap();
    let y = write(&d, "m.yaml", yaml(name, extra));
    load_map(y, &LoadOptions::default()).unwrap()
}

/// One row of cells and costs, left to right (a one-row image is row 0 of the grid).
fn row(g: &OccupancyGrid) -> (Vec<Cell>, Vec<u8>) {
    let w = g.width();
    (
        (0..w).map(|i| g.get(i, 0).unwrap()).collect(),
        (0..w).map(|i| g.cost(i, 0)).collect(),
    )
}

fn grey_row(values: &[u8]) -> DynamicImage {
    DynamicImage::ImageLuma8(GrayImage::from_fn(values.len() as u32, 1, |x, _| {
        Luma([values[x as usize]])
    }))
}

#[test]
fn trinary_thresholds_follow_p_is_255_minus_x_over_255() {
    // p = (255 - x) / 255: 254 -> 0.004 free; 206 -> 0.1922 free; 205 -> 0.19608 (not below
    // 0.196) unknown; 90 -> 0.647 unknown; 89 -> 0.651 occupied; 0 -> 1 occupied.
    let img = grey_row(&[254, 206, 205, 90, 89, 0]);
    for name in ["m.pgm", "m.png", "m.bmp"] {
        let g = load_saved("img-trinary", &img, name, "");
        assert_eq!(row(&g), (vec![F, F, U, U, O, O], vec![0; 6]), "{name}");
        assert!(g.costs().is_none());
    }
    // negate: p = x / 255: 254 occupied, 206 -> 0.808 occupied, 90 -> 0.353 unknown, 0 free.
    let d = scratch("img-negate");
    img.save(d.join("m.png")).unwrap();
    let y = write(
        &d,
        "m.yaml",
        yaml("m.png", "").replace("negate: 0", "negate: 1"),
    );
    let neg = load_map(y, &LoadOptions::default()).unwrap();
    assert_eq!(row(&neg).0, vec![O, O, O, U, U, F]);
}

#[test]
fn rgb_pixels_average_their_three_channels() {
    // (254, 0, 0): mean 84.67, p = 0.668 occupied; (200, 210, 220): mean 210, p = 0.176
    // free; (255, 255, 0): mean 170, p = 0.333 unknown.
    let px = [[254, 0, 0], [200, 210, 220], [255, 255, 0]];
    let img = DynamicImage::ImageRgb8(RgbImage::from_fn(3, 1, |x, _| Rgb(px[x as usize])));
    for name in ["m.png", "m.bmp"] {
        let g = load_saved("img-rgb", &img, name, "");
        assert_eq!(row(&g).0, vec![O, F, U], "{name}");
    }
}

#[test]
fn alpha_is_averaged_in_trinary_and_means_unknown_in_scale() {
    // Trinary averages alpha (opaque = 255) with the grey: (254, 255) mean 254.5 free;
    // (254, 0) mean 127 -> p = 0.502 unknown; (0, 255) mean 127.5 -> p = 0.5 unknown;
    // (0, 0) mean 0 -> occupied.
    let px = [[254, 255], [254, 0], [0, 255], [0, 0]];
    let img =
        DynamicImage::ImageLumaA8(GrayAlphaImage::from_fn(4, 1, |x, _| LumaA(px[x as usize])));
    let g = load_saved("img-alpha", &img, "m.png", "");
    assert_eq!(row(&g).0, vec![F, U, U, O]);
    // Scale: any pixel not fully opaque is unknown; opaque ones are thresholded on the grey.
    let px = [[254, 255], [254, 254], [0, 255], [0, 1]];
    let img =
        DynamicImage::ImageLumaA8(GrayAlphaImage::from_fn(4, 1, |x, _| LumaA(px[x as usize])));
    let g = load_saved("img-alpha-scale", &img, "m.png", "mode: scale\n");
    assert_eq!(row(&g).0, vec![F, U, O, U]);
}

#[test]
fn scale_mode_in_between_values_are_costs_99_ratio() {
    // p = (255 - x) / 255, cost = floor(99 (p - 0.196) / (0.65 - 0.196)):
    // 200 -> p 0.2157, 4.29 -> 4; 160 -> 0.3725, 38.50 -> 38; 150 -> 0.4118, 47.05 -> 47;
    // 120 -> 0.5294, 72.70 -> 72. 254 free (no cost), 0 occupied.
    let img = grey_row(&[254, 200, 160, 150, 120, 0]);
    for name in ["m.pgm", "m.png"] {
        let g = load_saved("img-scale", &img, name, "mode: scale\n");
        assert_eq!(
            row(&g),
            (vec![F, F, F, F, F, O], vec![0, 4, 38, 47, 72, 0]),
            "{name}"
        );
        assert_eq!(
            g.heap_bytes(),
            2 * 6,
            "one byte per cell for cells and costs"
        );
    }
    // The same image in trinary has those cells unknown and no cost layer.
    let g = load_saved("img-scale-tri", &img, "m.png", "mode: trinary\n");
    assert_eq!(row(&g), (vec![F, U, U, U, U, O], vec![0; 6]));
    assert_eq!(g.heap_bytes(), 6);
}

#[test]
fn raw_mode_reads_occupancy_values_as_they_are() {
    // v = x: 0 free; 19 <= 19.6 free; 50 cost 50; 64 cost 64; 65 >= 65 occupied; 100
    // occupied; 101 and 255 unknown (only 0..=100 are occupancy values).
    let img = grey_row(&[0, 19, 50, 64, 65, 100, 101, 255]);
    let g = load_saved("img-raw", &img, "m.png", "mode: raw\n");
    assert_eq!(
        row(&g),
        (vec![F, F, F, F, O, O, U, U], vec![0, 0, 50, 64, 0, 0, 0, 0])
    );
}

#[test]
fn sixteen_bit_images_use_their_full_scale() {
    // p = (65535 - v) / 65535: 65535 free, 32768 -> 0.49999 unknown, 22000 -> 0.664 occupied.
    let values = [65535u16, 32768, 22000];
    let img = DynamicImage::ImageLuma16(ImageBuffer::from_fn(3, 1, |x, _| {
        Luma([values[x as usize]])
    }));
    for name in ["m.pgm", "m.png"] {
        let g = load_saved("img-16", &img, name, "");
        assert_eq!(row(&g).0, vec![F, U, O], "{name}");
    }
}

#[test]
fn ordinary_yaml_styles_load() {
    let d = scratch("img-yaml-styles");
    grey_row(&[254, 0]).save(d.join("my map.png")).unwrap();
    let text = "# saved by map_saver\nimage: \"my map.png\"   # the picture\nmode: trinary\nresolution: 0.050000\norigin:\n  - -1.5\n  - 2\n  - 0.0\nnegate: false\noccupied_thresh: 0.65\nfree_thresh: 0.25\n";
    let y = write(&d, "m.yaml", text);
    let g = load_map(y, &LoadOptions::default()).unwrap();
    assert_eq!(row(&g).0, vec![F, O]);
    assert_eq!(
        (g.origin().x, g.origin().y, g.resolution()),
        (-1.5, 2.0, 0.05)
    );
}

#[test]
fn a_png_copy_of_the_warehouse_plans_exactly_like_the_pgm() {
    let pgm = image::open(shipped_path("warehouse.pgm")).unwrap();
    let d = scratch("img-warehouse-png");
    pgm.save(d.join("warehouse.png")).unwrap();
    let text = std::fs::read_to_string(shipped_path("warehouse.yaml"))
        .unwrap()
        .replace("warehouse.pgm", "warehouse.png");
    let png_yaml = write(&d, "warehouse.yaml", text);
    let load = |p: &Path| MapHandle::new(load_map(p, &LoadOptions::default()).unwrap());
    let (a, b) = (load(&shipped_path("warehouse.yaml")), load(&png_yaml));
    assert_eq!(a.grid(), b.grid());
    // The README's `--start 2,3,1.5708 --goal 20,16,0`, as typed.
    #[allow(clippy::approx_constant)]
    let start = Pose2::new(2.0, 3.0, 1.5708);
    let mut req = PlanRequest::new(start, Pose2::new(20.0, 16.0, 0.0));
    // An expansion budget, not the clock, bounds both searches, so they are comparable.
    req.time_budget = Duration::from_secs(60);
    let pa = planner().plan(&a, None, &req).unwrap();
    let pb = planner().plan(&b, None, &req).unwrap();
    assert_eq!(pa.segments, pb.segments);
    assert_eq!(pa.poses, pb.poses);
    assert!(!pa.segments.is_empty());
}
