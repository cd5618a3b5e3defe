//! The maps the project ships in `maps/`, built deterministically (fixed seed, no
//! transcendental functions) so `make_maps` regenerates them byte for byte.
//!
//! For the `make_maps` binary and the tests that rebuild the shipped maps.

use super::rng::SplitMix64;
use crate::geometry::Pose2;
use crate::map::{Cell, MapLimits, OccupancyGrid};

/// Resolution of every generated map (m/cell).
pub const GENERATED_RESOLUTION: f64 = 0.05;

fn blank(width_m: f64, height_m: f64, fill: Cell) -> OccupancyGrid {
    let w = (width_m / GENERATED_RESOLUTION).round() as usize;
    let h = (height_m / GENERATED_RESOLUTION).round() as usize;
    OccupancyGrid::filled(
        w,
        h,
        GENERATED_RESOLUTION,
        Pose2::default(),
        fill,
        MapLimits::default(),
    )
    .expect("generated map sizes are valid")
}

/// Sets every cell whose centre satisfies `inside(x, y)` (world m).
fn paint(grid: &mut OccupancyGrid, cell: Cell, inside: impl Fn(f64, f64) -> bool) {
    for j in 0..grid.height() {
        for i in 0..grid.width() {
            let c = grid.cell_centre(i as i64, j as i64);
            if inside(c.x, c.y) {
                grid.set(i, j, cell);
            }
        }
    }
}

fn rect(grid: &mut OccupancyGrid, cell: Cell, x0: f64, y0: f64, x1: f64, y1: f64) {
    paint(grid, cell, |x, y| x >= x0 && x <= x1 && y >= y0 && y <= y1);
}

fn border(grid: &mut OccupancyGrid, thickness: f64) {
    let (w, h) = grid.extent();
    paint(grid, Cell::Occupied, |x, y| {
        x < thickness || y < thickness || x > w - thickness || y > h - thickness
    });
}

/// A 30 m x 20 m warehouse: walls 0.2 m thick, two banks of six racks (11 m x 1.2 m) with
/// 1.8 m aisles between them (1.6 m along the top wall), a 2 m cross aisle and staging
/// areas at both ends with a few pallets.
pub fn warehouse() -> OccupancyGrid {
    let mut g = blank(30.0, 20.0, Cell::Free);
    border(&mut g, 0.2);
    for k in 0..6 {
        let y0 = 2.0 + 3.0 * k as f64;
        rect(&mut g, Cell::Occupied, 3.0, y0, 14.0, y0 + 1.2);
        rect(&mut g, Cell::Occupied, 16.0, y0, 27.0, y0 + 1.2);
    }
    for (x, y) in [
        (0.8, 4.0),
        (0.8, 9.5),
        (1.2, 15.0),
        (28.4, 6.0),
        (28.8, 12.5),
    ] {
        rect(&mut g, Cell::Occupied, x, y, x + 1.0, y + 1.2);
    }
    g
}

/// A 30 m x 30 m open yard inside a 0.2 m wall: 45 scattered round and box obstacles from a
/// fixed seed, and a 3 m x 3 m unmapped (unknown) patch.
pub fn yard() -> OccupancyGrid {
    let mut g = blank(30.0, 30.0, Cell::Free);
    border(&mut g, 0.2);
    let mut rng = SplitMix64::new(0x7261_636b_706c_616e);
    for k in 0..45 {
        let (cx, cy) = (rng.uniform(2.0, 28.0), rng.uniform(2.0, 28.0));
        if k % 2 == 0 {
            let r = rng.uniform(0.2, 0.8);
            paint(&mut g, Cell::Occupied, |x, y| {
                (x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r
            });
        } else {
            let (hw, hh) = (rng.uniform(0.25, 1.0), rng.uniform(0.25, 1.0));
            rect(&mut g, Cell::Occupied, cx - hw, cy - hh, cx + hw, cy + hh);
        }
    }
    rect(&mut g, Cell::Unknown, 22.0, 3.0, 25.0, 6.0);
    g
}

/// Centreline of the narrow-corridor map (m).
pub const CORRIDOR_PATH: [(f64, f64); 6] = [
    (3.5, 2.5),
    (8.0, 2.5),
    (8.0, 6.0),
    (11.0, 6.0),
    (11.0, 9.5),
    (16.5, 9.5),
];

/// A 20 m x 12 m block of rock with two 3 m x 3 m rooms joined by a 1.0 m wide corridor
/// with four right-angle bends ([`CORRIDOR_PATH`]).
pub fn corridor() -> OccupancyGrid {
    let mut g = blank(20.0, 12.0, Cell::Occupied);
    rect(&mut g, Cell::Free, 1.0, 1.0, 4.0, 4.0);
    rect(&mut g, Cell::Free, 16.0, 8.0, 19.0, 11.0);
    let half = 0.5;
    paint(&mut g, Cell::Free, |x, y| {
        CORRIDOR_PATH.windows(2).any(|s| {
            let ((ax, ay), (bx, by)) = (s[0], s[1]);
            let (dx, dy) = (bx - ax, by - ay);
            let t = (((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            let (px, py) = (ax + t * dx - x, ay + t * dy - y);
            px * px + py * py < half * half
        })
    });
    g
}

/// Every shipped map, by id (file stem).
pub fn project_maps() -> Vec<(&'static str, OccupancyGrid)> {
    vec![
        ("warehouse", warehouse()),
        ("yard", yard()),
        ("corridor", corridor()),
    ]
}
