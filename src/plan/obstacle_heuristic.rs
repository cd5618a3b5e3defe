//! The obstacle-aware 2D heuristic: shortest 8-connected distance to the goal over a coarse
//! grid of cells where the vehicle's inscribed circle may fit.
//!
//! A coarse cell is passable when any map cell inside it has room for the inscribed disc
//! (a relaxation: every pose the real footprint can take lies in a passable cell, so the
//! heuristic never prunes a reachable state). Distances are computed lazily by a Dijkstra
//! search from the goal that settles cells only until the one asked for is settled; the
//! search is cached per (map version, goal cell), so replanning to the same goal reuses it.
//!
//! With a clearance cost the Dijkstra prices each step like the search does, per metre
//! `1 + clearance_penalty(c)`, with `c` the largest centre clearance in the cell less a
//! `reach`: the planner passes the footprint's half length, its clearance where the nearest
//! obstacle is ahead or behind. (The half width would make the heuristic a lower bound of the
//! clearance cost, but so weak that searches expanded several times as many states; the
//! search is weighted anyway.) The heuristic then sees that the middle of an aisle is
//! cheaper. Each cell's penalty is computed once per field, when first needed.

use super::cost::clearance_penalty;
use super::request::Costs;
use crate::geometry::{fast_floor, Point2};
use crate::map::{MapHandle, PointObstacles, NEIGHBOURS_8};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::f32::consts::SQRT_2;

/// Which coarse cells the inscribed disc may occupy.
#[derive(Debug, Clone)]
pub struct PassableGrid {
    origin: Point2,
    cell: f64,
    width: usize,
    height: usize,
    passable: Vec<bool>,
    /// Largest centre-to-obstacle distance of any map cell inside (m, from the clearance
    /// field, plus half a map cell diagonal): an upper bound on any point's clearance there.
    clear: Vec<f32>,
}

impl PassableGrid {
    /// Pools `map` into cells of `cell` metres; passable when some free map cell inside has
    /// clearance of at least `radius` minus half a map cell diagonal (m).
    pub fn new(map: &MapHandle, cell: f64, radius: f64) -> Self {
        let grid = map.grid();
        let field = map.clearance();
        let res = grid.resolution();
        let factor = (cell / res).round().max(1.0) as usize;
        let cell = factor as f64 * res;
        let width = grid.width().div_ceil(factor);
        let height = grid.height().div_ceil(factor);
        // Never a blocked cell, however coarse the map (on a 1.5 m grid the slack exceeds the
        // radius).
        let need = ((radius - 0.5 * std::f64::consts::SQRT_2 * res) as f32).max(f32::MIN_POSITIVE);
        let values = field.values();
        let mut passable = vec![false; width * height];
        let mut clear = vec![0f32; width * height];
        for j in 0..grid.height() {
            let row = &values[j * grid.width()..(j + 1) * grid.width()];
            let cj = j / factor;
            for (i, &d) in row.iter().enumerate() {
                let c = cj * width + i / factor;
                if d >= need {
                    passable[c] = true;
                }
                clear[c] = clear[c].max(d);
            }
        }
        let half_diagonal = (0.5 * std::f64::consts::SQRT_2 * res) as f32;
        for c in &mut clear {
            // The stored distances are rounded down by a relative 1e-6.
            *c = *c * (1.0 + 2e-6) + half_diagonal;
        }
        Self {
            origin: grid.origin(),
            cell,
            width,
            height,
            passable,
            clear,
        }
    }

    /// This grid with the cells that sensor `points` make impassable removed: a cell goes
    /// when all of it lies within `radius` (m) of one point, so no disc of that radius
    /// centred in the cell can avoid the point (the relaxation stays a relaxation).
    pub fn with_points(&self, points: &PointObstacles, radius: f64) -> Self {
        let mut out = self.clone();
        let reach = (radius / self.cell).ceil() as i64 + 1;
        for q in points.points() {
            let ci = fast_floor((q.x - self.origin.x) / self.cell) as i64;
            let cj = fast_floor((q.y - self.origin.y) / self.cell) as i64;
            for j in (cj - reach).max(0)..=(cj + reach).min(self.height as i64 - 1) {
                for i in (ci - reach).max(0)..=(ci + reach).min(self.width as i64 - 1) {
                    let x0 = self.origin.x + i as f64 * self.cell;
                    let y0 = self.origin.y + j as f64 * self.cell;
                    // Farthest corner of the cell from the point.
                    let dx = (q.x - x0).abs().max((q.x - x0 - self.cell).abs());
                    let dy = (q.y - y0).abs().max((q.y - y0 - self.cell).abs());
                    if dx * dx + dy * dy < radius * radius {
                        out.passable[j as usize * self.width + i as usize] = false;
                    }
                }
            }
        }
        out
    }

    /// Coarse cell side (m): the requested size rounded to whole map cells.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// The coarse cell index containing `p`, if on the grid.
    pub fn index_of(&self, p: Point2) -> Option<usize> {
        let fx = ((p.x - self.origin.x) / self.cell).floor();
        let fy = ((p.y - self.origin.y) / self.cell).floor();
        if fx >= 0.0 && fy >= 0.0 && fx < self.width as f64 && fy < self.height as f64 {
            Some(fy as usize * self.width + fx as usize)
        } else {
            None
        }
    }

    /// True when coarse cell `index` is passable.
    pub fn is_passable(&self, index: usize) -> bool {
        self.passable.get(index).copied().unwrap_or(false)
    }
}

/// How the 2D search prices clearance: the request's costs and the footprint's half width.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellPenalty {
    /// The request's costs (only the clearance terms are used).
    pub costs: Costs,
    /// What to subtract from a centre clearance to estimate the footprint's (m).
    pub reach: f64,
}

impl CellPenalty {
    /// Extra cost per metre (m/m) of moving through coarse cell `index` of `grid`.
    fn per_metre(&self, grid: &PassableGrid, index: usize) -> f32 {
        let upper = f64::from(grid.clear[index]) - self.reach;
        clearance_penalty(&self.costs, upper) as f32
    }
}

/// A lazily completed Dijkstra search from one goal cell.
#[derive(Debug, Clone)]
pub struct LazyDistance {
    grid: std::sync::Arc<PassableGrid>,
    penalty: Option<CellPenalty>,
    /// Per-cell penalty (m/m), NaN until computed; empty without a penalty.
    cell_penalty: Vec<f32>,
    /// Distance (m) per cell; `INFINITY` until settled or when unreachable.
    dist: Vec<f32>,
    settled: Vec<bool>,
    settled_total: usize,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
}

impl LazyDistance {
    /// Starts a search from the cell containing `goal` (m); `None` off the grid.
    pub fn new(grid: std::sync::Arc<PassableGrid>, goal: Point2) -> Option<Self> {
        Self::with_penalty(grid, goal, None)
    }

    /// [`LazyDistance::new`], pricing steps with the clearance cost when `penalty` is given:
    /// then "distance" is the cost (m) of the cheapest 8-connected route.
    pub fn with_penalty(
        grid: std::sync::Arc<PassableGrid>,
        goal: Point2,
        penalty: Option<CellPenalty>,
    ) -> Option<Self> {
        let penalty = penalty.filter(|p| p.costs.clearance_weight > 0.0);
        let start = grid.index_of(goal)?;
        let n = grid.width * grid.height;
        let mut dist = vec![f32::INFINITY; n];
        dist[start] = 0.0;
        let mut heap = BinaryHeap::new();
        heap.push(Reverse((0f32.to_bits(), start as u32)));
        let cell_penalty = if penalty.is_some() {
            vec![f32::NAN; n]
        } else {
            Vec::new()
        };
        Some(Self {
            grid,
            penalty,
            cell_penalty,
            dist,
            settled: vec![false; n],
            settled_total: 0,
            heap,
        })
    }

    /// How many cells are settled so far (the work already done).
    pub fn settled_count(&self) -> usize {
        self.settled_total
    }

    /// Shortest passable distance (m) from `p` to the goal; `INFINITY` when unreachable or
    /// off the grid.
    pub fn distance(&mut self, p: Point2) -> f64 {
        match self.grid.index_of(p) {
            Some(i) => f64::from(self.settle(i)),
            None => f64::INFINITY,
        }
    }

    /// The clearance penalty (m/m) of cell `index`, 0 without one.
    #[inline]
    fn penalty_of(&mut self, index: usize) -> f32 {
        let Some(p) = self.penalty else {
            return 0.0;
        };
        let cached = self.cell_penalty[index];
        if !cached.is_nan() {
            return cached;
        }
        let value = p.per_metre(&self.grid, index);
        self.cell_penalty[index] = value;
        value
    }

    fn settle(&mut self, target: usize) -> f32 {
        if self.settled[target] || !self.grid.is_passable(target) {
            return self.dist[target];
        }
        let w = self.grid.width as i64;
        let h = self.grid.height as i64;
        let step = self.grid.cell as f32;
        // Non-negative f32 compare like their bit patterns, so the heap orders by distance.
        while let Some(Reverse((bits, idx))) = self.heap.pop() {
            let u = idx as usize;
            let d = f32::from_bits(bits);
            if self.settled[u] || d > self.dist[u] {
                continue;
            }
            self.settled[u] = true;
            self.settled_total += 1;
            let pen_u = self.penalty_of(u);
            let (ux, uy) = ((u as i64) % w, (u as i64) / w);
            for (dx, dy) in NEIGHBOURS_8 {
                let (vx, vy) = (ux + dx, uy + dy);
                if vx < 0 || vy < 0 || vx >= w || vy >= h {
                    continue;
                }
                let v = (vy * w + vx) as usize;
                if !self.grid.passable[v] || self.settled[v] {
                    continue;
                }
                let length = if dx != 0 && dy != 0 {
                    SQRT_2 * step
                } else {
                    step
                };
                let pen = pen_u.min(self.penalty_of(v));
                let nd = d + length * (1.0 + pen);
                if nd < self.dist[v] {
                    self.dist[v] = nd;
                    self.heap.push(Reverse((nd.to_bits(), v as u32)));
                }
            }
            if u == target {
                break;
            }
        }
        self.dist[target]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;
    use crate::map::{Cell, MapLimits, OccupancyGrid};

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
    fn lazy_distances_match_the_pathfinding_crates_dijkstra() {
        // An independent oracle: `pathfinding`'s Dijkstra over the same passable cells and
        // 8-neighbour moves, in integer micrometres.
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
        let mut lazy = LazyDistance::new(grid.clone(), goal).unwrap();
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
        let mut reachable = 0;
        for j in 0..h {
            for i in 0..w {
                let p = Point2::new((i as f64 + 0.5) * grid.cell, (j as f64 + 0.5) * grid.cell);
                let got = lazy.distance(p);
                let idx = j * w + i;
                match oracle.get(&idx) {
                    Some(&(_, cost)) => {
                        reachable += 1;
                        let want = cost as f64 * 1e-6;
                        assert!((got - want).abs() < 1e-4 * (1.0 + want), "{got} vs {want}");
                    }
                    None if idx == start => assert_eq!(got, 0.0),
                    None => assert!(got.is_infinite(), "cell {i},{j}: {got}"),
                }
            }
        }
        assert!(reachable > 100);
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
