//! The obstacle-aware 2D heuristic: shortest 8-connected distance to the goal over a coarse
//! grid of cells where the vehicle's inscribed circle may fit.
//!
//! A coarse cell is passable when any map cell inside it has room for the inscribed disc
//! (a relaxation: every pose the real footprint can take lies in a passable cell, so the
//! heuristic never prunes a reachable state). Distances are computed lazily by a search from
//! the goal that settles cells only until the one asked for is settled; the search is cached
//! per (map version, goal cell), so replanning to the same goal reuses it.
//!
//! Work and memory are proportional to what a plan touches, not to the map: both structures
//! are kept in tiles of 32 x 32 coarse cells (6.4 m x 6.4 m at 0.2 m) made on first use. The
//! passable bits of a tile are pooled from the map's clearance field when a distance field
//! first reaches it, and the field's search is an A* aimed at the plan's start
//! ([`LazyDistance::begin`]), so it settles a band around the start–goal line instead of a disc
//! around the goal. Every settled cell still holds its exact shortest distance (a consistent
//! heuristic closes cells at their optimal distance whatever it aims at), so a cached field
//! serves later requests from other starts after a re-aim. A deadline stops the settling
//! promptly; a query then answers the octile lower bound and the caller's budget check ends
//! the search.
//!
//! With a clearance cost ([`CellPenalty`]) each step is priced like the search prices it, per
//! metre `1 + clearance_penalty(c)` with `c` the cell's best centre clearance less a `reach`
//! (the planner passes the footprint's half length; the half width would make this a bound
//! of the clearance cost, but so weak that searches expanded up to 4.6 times as many states).
//! A tile's penalties are pooled with its passable bits. Priced steps are never shorter than
//! their length, so the octile aim stays a lower bound.
//!
//! **Advanced API**: public for its benchmarks and tests; [`crate::Planner`] builds, aims and
//! caches these itself.

mod field;
mod passable;

pub use field::{CellPenalty, LazyDistance};
pub use passable::PassableGrid;

/// log2 of the tile side (coarse cells).
const TILE_SHIFT: usize = 5;
/// Tile side (coarse cells).
const TILE: usize = 1 << TILE_SHIFT;
/// Cells per tile.
const TILE_CELLS: usize = TILE * TILE;

/// One bit per cell of a tile, row by row.
type TileBits = [u64; TILE_CELLS / 64];

fn bit(bits: &TileBits, k: usize) -> bool {
    bits[k >> 6] >> (k & 63) & 1 == 1
}

fn set_bit(bits: &mut TileBits, k: usize) {
    bits[k >> 6] |= 1 << (k & 63);
}

/// How a coarse grid is cut into tiles.
#[derive(Debug, Clone, Copy)]
struct Tiling {
    /// Tiles per row.
    across: usize,
    /// Tile rows.
    down: usize,
}

impl Tiling {
    fn new(width: usize, height: usize) -> Self {
        Self {
            across: width.div_ceil(TILE),
            down: height.div_ceil(TILE),
        }
    }

    fn count(self) -> usize {
        self.across * self.down
    }

    /// (tile, cell within the tile) of coarse cell (x, y).
    #[inline]
    fn locate(self, x: usize, y: usize) -> (usize, usize) {
        (
            (y >> TILE_SHIFT) * self.across + (x >> TILE_SHIFT),
            ((y & (TILE - 1)) << TILE_SHIFT) | (x & (TILE - 1)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::field::CLOCK_EVERY;
    use super::*;
    use crate::geometry::Point2;
    use crate::geometry::Pose2;
    use crate::map::{Cell, MapLimits, OccupancyGrid};
    use crate::map::{MapHandle, PointObstacles, PointOverlay};
    use std::time::Instant;

    fn open_map(w: usize, h: usize) -> OccupancyGrid {
        OccupancyGrid::filled(
            w,
            h,
            0.1,
            Pose2::default(),
            Cell::Free,
            MapLimits::default(),
        )
        .unwrap()
    }

    #[test]
    fn open_space_distance_is_octile() {
        let map = MapHandle::new(open_map(100, 100));
        let grid = std::sync::Arc::new(PassableGrid::new(&map, 0.2, 0.3));
        let mut d = LazyDistance::new(grid, Point2::new(1.1, 1.1)).unwrap();
        // 10 cells right and 4 up: 4 diagonal + 6 straight steps of 0.2 m.
        let got = d.distance(Point2::new(3.1, 1.9));
        let want = 0.2 * (4.0 * 2f64.sqrt() + 6.0);
        assert!((got - want).abs() < 1e-5, "{got} vs {want}");
    }

    #[test]
    fn pooled_clearance_is_each_coarse_cells_largest_value_and_is_kept() {
        let mut g = open_map(70, 45);
        for k in 0..40 {
            g.set((k * 17) % 70, (k * 11) % 45, Cell::Occupied);
        }
        let map = MapHandle::new(g);
        let grid = PassableGrid::new(&map, 0.2, 0.3);
        let values = map.clearance().values();
        let half_diagonal = (0.5 * 2f64.sqrt() * 0.1) as f32;
        for t in 0..grid.tiling.count() {
            let pooled = grid.pool_clearance(&map, t);
            // Kept: a second goal field reads the same tile, not a fresh pooling.
            assert!(std::sync::Arc::ptr_eq(
                &pooled,
                &grid.pool_clearance(&map, t)
            ));
            for cy in 0..grid.height {
                for cx in 0..grid.width {
                    let (tc, k) = grid.tiling.locate(cx, cy);
                    if tc != t {
                        continue;
                    }
                    // Brute force: 2 x 2 map cells per coarse cell, cut at the map's edge.
                    let mut most = 0f32;
                    for j in (2 * cy)..(2 * cy + 2).min(45) {
                        for i in (2 * cx)..(2 * cx + 2).min(70) {
                            most = most.max(values[j * 70 + i]);
                        }
                    }
                    let want = most * (1.0 + 2e-6) + half_diagonal;
                    assert_eq!(pooled[k], want, "cell {cx},{cy}");
                }
            }
        }
    }

    #[test]
    fn lazy_distances_match_the_pathfinding_crates_dijkstra() {
        // An independent oracle: `pathfinding`'s Dijkstra over the same passable cells and
        // 8-neighbour moves, in integer micrometres. Checked plain, aimed at a far cell, and
        // re-aimed half-way through as a cached field is for a second start.
        let mut g = open_map(60, 50);
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..400 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            g.set(
                (seed % 60) as usize,
                ((seed >> 20) % 50) as usize,
                Cell::Occupied,
            );
        }
        let map = MapHandle::new(g);
        let grid = std::sync::Arc::new(PassableGrid::new(&map, 0.2, 0.1));
        let goal = Point2::new(0.5, 0.5);
        let (w, h) = (grid.width as i64, grid.height as i64);
        let start = grid.index_of(goal).unwrap() as i64;
        let step = (grid.cell * 1e6).round() as u64;
        let diag = (grid.cell * 2f64.sqrt() * 1e6).round() as u64;
        let oracle = pathfinding::directed::dijkstra::dijkstra_all(&start, |&u| {
            let (ux, uy) = (u % w, u / w);
            let grid = grid.clone();
            (-1..=1i64)
                .flat_map(move |dy| (-1..=1i64).map(move |dx| (dx, dy)))
                .filter(|&(dx, dy)| dx != 0 || dy != 0)
                .filter_map(move |(dx, dy)| {
                    let (vx, vy) = (ux + dx, uy + dy);
                    let v = vy * w + vx;
                    let inside = vx >= 0 && vy >= 0 && vx < w && vy < h;
                    (inside && grid.is_passable(v as usize))
                        .then_some((v, if dx != 0 && dy != 0 { diag } else { step }))
                })
                .collect::<Vec<_>>()
        });
        let centre = |i: i64, j: i64| {
            Point2::new((i as f64 + 0.5) * grid.cell, (j as f64 + 0.5) * grid.cell)
        };
        let check = |lazy: &mut LazyDistance, i: i64, j: i64| {
            let got = lazy.distance(centre(i, j));
            let idx = j * w + i;
            match oracle.get(&idx) {
                Some(&(_, cost)) => {
                    let want = cost as f64 * 1e-6;
                    assert!((got - want).abs() < 1e-4 * (1.0 + want), "{got} vs {want}");
                    true
                }
                None if idx == start => {
                    assert_eq!(got, 0.0);
                    false
                }
                None => {
                    assert!(got.is_infinite(), "cell {i},{j}: {got}");
                    false
                }
            }
        };
        // The last case clones the field half-way (as the planner's cache hands out fields)
        // and completes both: tiles they share are copied before either writes to them.
        for (aims, clone_half_way) in [
            (vec![], false),
            (vec![centre(25, 20)], false),
            (vec![centre(28, 3), centre(2, 22)], false),
            (vec![centre(28, 3), centre(2, 22)], true),
        ] {
            let mut lazy = LazyDistance::new(grid.clone(), goal).unwrap();
            let mut copy = None;
            let mut reachable = 0;
            for j in 0..h {
                if clone_half_way && j == h / 2 {
                    copy = Some(lazy.clone());
                }
                for i in 0..w {
                    // Re-aim after the first aim has settled some cells.
                    if let Some(&aim) = aims.get(usize::from(j >= h / 2)) {
                        lazy.begin(&map, aim, None);
                    }
                    reachable += usize::from(check(&mut lazy, i, j));
                }
            }
            assert!(reachable > 100);
            if let Some(mut copy) = copy {
                // Aimed elsewhere and completed in the other order.
                copy.begin(&map, centre(58, 48), None);
                for j in (0..h).rev() {
                    for i in (0..w).rev() {
                        check(&mut copy, i, j);
                    }
                }
            }
        }
    }

    #[test]
    fn an_aimed_field_settles_a_band_not_a_disc() {
        // 100 m x 100 m open: 500 x 500 coarse cells. The goal at one corner, the start at the
        // far one: Dijkstra settles the whole square, the aimed search the diagonal.
        let map = MapHandle::new(open_map(1000, 1000));
        let grid = std::sync::Arc::new(PassableGrid::new(&map, 0.2, 0.3));
        let (goal, start) = (Point2::new(1.0, 1.0), Point2::new(99.0, 97.0));
        let mut plain = LazyDistance::new(grid.clone(), goal).unwrap();
        let mut aimed = LazyDistance::new(grid.clone(), goal).unwrap();
        aimed.begin(&map, start, None);
        assert_eq!(plain.distance(start), aimed.distance(start));
        let cells = 500 * 500;
        assert!(
            plain.settled_count() > cells * 9 / 10,
            "{}",
            plain.settled_count()
        );
        // The diagonal is about 500 cells; allow a band a few cells wide.
        assert!(aimed.settled_count() < 5_000, "{}", aimed.settled_count());
        let (tiles, of) = aimed.tile_count();
        assert!(tiles < 60 && of == 16 * 16, "{tiles} of {of}");
        // Only the tiles the searches reached were pooled from the map.
        let (pooled, of) = grid.pooled_tiles();
        assert!(
            pooled == of,
            "the plain search reached every tile: {pooled} of {of}"
        );
        let fresh = std::sync::Arc::new(PassableGrid::new(&map, 0.2, 0.3));
        let mut d = LazyDistance::new(fresh.clone(), goal).unwrap();
        d.begin(&map, start, None);
        d.distance(start);
        assert!(fresh.pooled_tiles().0 < 60, "{:?}", fresh.pooled_tiles());
    }

    #[test]
    fn after_the_deadline_unsettled_cells_answer_a_lower_bound() {
        let mut g = open_map(400, 400);
        // A wall with one gap at the top: the true distance is a long detour.
        for j in 0..390 {
            g.set(200, j, Cell::Occupied);
        }
        let map = MapHandle::new(g);
        let grid = std::sync::Arc::new(PassableGrid::new(&map, 0.2, 0.3));
        let (goal, start) = (Point2::new(15.0, 1.0), Point2::new(25.0, 1.0));
        let mut field = LazyDistance::new(grid.clone(), goal).unwrap();
        field.begin(&map, start, Some(Instant::now()));
        let bound = field.distance(start);
        assert!(field.expired());
        // The octile distance between the two cells: 50 cells straight.
        assert!((bound - 10.0).abs() < 1e-3, "{bound}");
        assert!(
            field.settled_count() <= CLOCK_EVERY,
            "{}",
            field.settled_count()
        );
        // A new search without a deadline completes what the first left.
        field.begin(&map, start, None);
        assert!(!field.expired());
        let exact = field.distance(start);
        let mut oracle = LazyDistance::new(grid, goal).unwrap();
        assert_eq!(exact, oracle.distance(start));
        assert!(exact > 2.0 * 38.0, "{exact}");
    }

    #[test]
    fn a_cached_grid_does_not_keep_its_map_alive() {
        let map = MapHandle::new(open_map(100, 100));
        let grid = PassableGrid::new(&map, 0.2, 0.3);
        let at = grid.index_of(Point2::new(5.0, 5.0)).unwrap();
        assert!(grid.is_passable(at));
        let weak = map.downgrade();
        drop(map);
        assert!(weak.upgrade().is_none());
        // A tile not pooled yet has nothing to pool from, and is not kept blocked: a search
        // on an equal map (same version) pools it from that one.
        let far = grid.index_of(Point2::new(9.0, 9.0)).unwrap();
        assert!(!grid.is_passable(far));
        let again = MapHandle::new(open_map(100, 100));
        let mut d = LazyDistance::new(std::sync::Arc::new(grid), Point2::new(5.0, 5.0)).unwrap();
        d.begin(&again, Point2::new(9.0, 9.0), None);
        let got = d.distance(Point2::new(9.0, 9.0));
        assert!((got - 0.2 * 20.0 * 2f64.sqrt()).abs() < 1e-4, "{got}");
    }

    #[test]
    fn sensor_points_block_cells_without_touching_the_shared_grid() {
        let map = MapHandle::new(open_map(100, 100));
        let base = std::sync::Arc::new(PassableGrid::new(&map, 0.2, 0.3));
        let points = PointObstacles::new(&[Point2::new(5.0, 5.0)]).unwrap();
        let overlay = PointOverlay::new(&map, std::sync::Arc::new(points), 1.0);
        let with = base.with_overlay(std::sync::Arc::new(overlay));
        let at = base.index_of(Point2::new(5.05, 5.05)).unwrap();
        assert!(base.is_passable(at));
        assert!(!with.is_passable(at));
        // A cell 1 m away keeps its room.
        let far = base.index_of(Point2::new(6.1, 5.1)).unwrap();
        assert!(with.is_passable(far));
    }

    #[test]
    fn a_wall_forces_a_detour_and_a_sealed_room_is_unreachable() {
        let mut g = open_map(100, 100);
        // Wall at x = 5 m from y = 0 to 8 m.
        for j in 0..80 {
            g.set(50, j, Cell::Occupied);
        }
        let map = MapHandle::new(g.clone());
        let grid = std::sync::Arc::new(PassableGrid::new(&map, 0.2, 0.3));
        let mut d = LazyDistance::new(grid, Point2::new(4.0, 1.0)).unwrap();
        let around = d.distance(Point2::new(6.0, 1.0));
        // Straight through would be 2 m; around the wall's end at y = 8 m is more than 14 m.
        assert!(around > 14.0 && around < 16.0, "{around}");
        // Seal a box around (8, 8).
        for k in 70..=90 {
            g.set(k, 70, Cell::Occupied);
            g.set(k, 90, Cell::Occupied);
            g.set(70, k, Cell::Occupied);
            g.set(90, k, Cell::Occupied);
        }
        let map = MapHandle::new(g);
        let grid = std::sync::Arc::new(PassableGrid::new(&map, 0.2, 0.3));
        let mut d = LazyDistance::new(grid, Point2::new(4.0, 1.0)).unwrap();
        assert!(d.distance(Point2::new(8.0, 8.0)).is_infinite());
        assert!(d.distance(Point2::new(-1.0, 1.0)).is_infinite());
    }
}
