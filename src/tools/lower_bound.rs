//! The 2D reference length used by the planner benchmark: the any-angle shortest path of a
//! disc (the vehicle's inscribed circle, radius `r`, m) between two positions, found with
//! Lazy Theta* (Nash, Koenig & Tovey 2010; the lazy variant of Theta*, Nash et al. 2007) on
//! the map's cells. Every collision-free pose of the real rectangular vehicle also has its
//! inscribed disc collision-free, so the shortest disc path is a lower bound on the length
//! of any feasible vehicle path.
//!
//! # Free space
//!
//! Cell `(i, j)` is free for the disc iff `clearance.distance(i, j) >= r`, i.e. its centre
//! is at least `r` from the centre of every blocked cell (and of the ring of cells just
//! outside the map). Let `h = res / sqrt(2)` be half a cell diagonal (m). Precisely:
//!
//! - *Optimistic by up to `h`*: a free cell's centre is only guaranteed to be `r - h` from
//!   the nearest blocked cell *square*, so a disc on a free centre may overlap a blocked
//!   cell by up to `h`. This is what keeps the result a lower bound up to the
//!   discretisation. Along a visible segment every point lies in a free cell's closed
//!   square, so it keeps at least `r - h` from every blocked centre (`r - 2h` from every
//!   blocked square).
//! - *Pessimistic by up to `h` too*: cells whose centre is in `[r - h, r)` of a blocked
//!   centre are excluded although a truly clear disc position may lie in them, and the
//!   conservative visibility test only guarantees that points at least `r + h` from every
//!   blocked centre are usable. Wrapping a corner through an angle `phi` can therefore cost
//!   up to about `h * phi` more than the exact disc path, and a passage within `h` of the
//!   disc's width may be closed (longer length or `None`).
//!
//! # Paths
//!
//! Vertices are the exact start point, cell centres and the exact goal point; a segment is
//! visible iff every cell whose *closed* square it touches is free (a supercover traversal
//! that counts corner-touching cells as traversed, and cells outside the map as blocked).
//! Theta* is not always optimal on this graph: its polyline may be a few percent longer
//! than the shortest visible polyline through cell centres (the tests bound it at 2 % on
//! random maps), so the result is a lower bound up to the discretisation above and that
//! slack, not an exact one.
//!
//! Search arrays are flat (`Vec<f64>`, `Vec<u32>`, `Vec<u8>`, one slot per cell) and
//! zero-initialised, so the allocator hands out untouched zero pages: a search pays only for
//! the pages of the cells it reaches, even on a 2000 x 2000 map.
//!
//! The reference column of `trackplan bench` and its tests; the planner does not use it.

use crate::geometry::Point2;
use crate::map::{MapHandle, OccupancyGrid, NEIGHBOURS_8};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Slack (cell units) for touching tests: segments within this of a cell edge touch it.
const TOUCH_EPS: f64 = 1e-9;
/// How far (cells, Chebyshev) a blocked start or goal may move to reach a free cell.
pub const SNAP_CELLS: i64 = 2;

const UNSEEN: u8 = 0;
const OPEN: u8 = 1;
const CLOSED: u8 = 2;

/// Length (m) of the any-angle shortest path of a disc of `radius` (m) from `start` to
/// `goal` (world frame, m), found by Lazy Theta* over the cells free for the disc (see the
/// module docs for what "free" and "visible" mean and how close to a lower bound this is).
///
/// The returned length is the Euclidean length of the polyline whose first and last
/// vertices are the exact `start` and `goal` points; visibility is checked from those
/// points too. If the cell containing `start` (or `goal`) is not free for the disc, the
/// path first moves in a straight line, unchecked, to the free cell centre nearest to the
/// point among the cells within [`SNAP_CELLS`] cells (Chebyshev) of it, and that distance
/// is added; with no such cell the result is `None`.
///
/// `None` also when `start` or `goal` is outside the map (or not finite), `radius` is
/// negative or not finite, no path exists, or more than `max_expansions` cells would be
/// expanded.
pub fn any_angle_length(
    map: &MapHandle,
    radius: f64,
    start: Point2,
    goal: Point2,
    max_expansions: usize,
) -> Option<f64> {
    any_angle_route(map, radius, start, goal, max_expansions).map(|r| r.length)
}

/// The 2D reference route: its [`any_angle_length`] and the route pulled taut.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// What [`any_angle_length`] returns (m).
    pub length: f64,
    /// Vertices (world frame, m) from the start to the goal point, keeping from each vertex
    /// only the farthest later one it sees, so no vertex is left that a visible shortcut
    /// could skip (Lazy Theta* bends at cell centres and leaves small kinks); at most
    /// `length` long.
    pub taut: Vec<Point2>,
}

/// [`any_angle_length`] with the route behind it (pulling it taut costs a few visibility
/// checks per vertex); `None` where that is.
pub fn any_angle_route(
    map: &MapHandle,
    radius: f64,
    start: Point2,
    goal: Point2,
    max_expansions: usize,
) -> Option<Route> {
    if !(radius.is_finite() && radius >= 0.0) {
        return None;
    }
    let grid = map.grid();
    let free = FreeCells::new(map, radius);
    let s = Endpoint::snap(grid, &free, start)?;
    let g = Endpoint::snap(grid, &free, goal)?;
    // Vertices in cell units (for visibility) and in the world frame.
    let mut route = vec![(s.local, s.world)];
    let mut length = s.extra + g.extra;
    if s.cell == g.cell || free.visible(s.local, g.local) {
        length += s.world.distance(g.world);
    } else {
        let mut search = Search::new(grid, &free, &s, &g);
        length += search.run(max_expansions)?;
        route.extend(search.interior_vertices());
    }
    route.push((g.local, g.world));
    let mut path = vec![start];
    if s.extra > 0.0 {
        path.push(s.world);
    }
    let mut i = 0;
    while i + 1 < route.len() {
        // Consecutive vertices see each other, so this stops at i + 1 at the latest.
        let j = (i + 1..route.len())
            .rev()
            .find(|&j| j == i + 1 || free.visible(route[i].0, route[j].0))
            .unwrap_or(i + 1);
        path.push(route[j].1);
        i = j;
    }
    if g.extra > 0.0 {
        path.push(goal);
    } else if let Some(last) = path.last_mut() {
        *last = goal;
    }
    Some(Route { length, taut: path })
}

/// The disc-free cells of one map for one radius.
struct FreeCells<'a> {
    /// Centre-to-centre clearance (m), `[j * width + i]`.
    values: &'a [f32],
    width: i64,
    height: i64,
    /// Disc radius (m).
    radius: f64,
}

impl<'a> FreeCells<'a> {
    fn new(map: &'a MapHandle, radius: f64) -> Self {
        let grid = map.grid();
        FreeCells {
            values: map.clearance().values(),
            width: grid.width() as i64,
            height: grid.height() as i64,
            radius,
        }
    }

    /// True when cell (i, j) lies in the grid and has room for the disc at its centre.
    #[inline]
    fn at(&self, i: i64, j: i64) -> bool {
        i >= 0
            && j >= 0
            && i < self.width
            && j < self.height
            && self.values[(j * self.width + i) as usize] as f64 >= self.radius
    }

    /// True when every cell whose closed square the segment `a`-`b` (cell units: world
    /// minus origin, over resolution) touches is free. Sweeps the columns the segment
    /// touches; within each, the rows its sub-segment's y-range touches.
    fn visible(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        let (a, b) = if a.0 <= b.0 { (a, b) } else { (b, a) };
        let dx = b.0 - a.0;
        let slope = if dx > 0.0 { (b.1 - a.1) / dx } else { 0.0 };
        let i0 = (a.0 - TOUCH_EPS).ceil() as i64 - 1;
        let i1 = (b.0 + TOUCH_EPS).floor() as i64;
        for i in i0..=i1 {
            let (ya, yb) = if dx > 0.0 {
                let xl = a.0.max(i as f64).min(b.0);
                let xr = b.0.min((i + 1) as f64).max(xl);
                (a.1 + (xl - a.0) * slope, a.1 + (xr - a.0) * slope)
            } else {
                (a.1, b.1)
            };
            let (lo, hi) = if ya <= yb { (ya, yb) } else { (yb, ya) };
            let j0 = (lo - TOUCH_EPS).ceil() as i64 - 1;
            let j1 = (hi + TOUCH_EPS).floor() as i64;
            for j in j0..=j1 {
                if !self.at(i, j) {
                    return false;
                }
            }
        }
        true
    }
}

/// A start or goal after snapping.
struct Endpoint {
    /// Search cell index `j * width + i`.
    cell: u32,
    /// First (last) polyline vertex in cell units.
    local: (f64, f64),
    /// The same vertex in the world frame (m).
    world: Point2,
    /// Unchecked straight distance (m) from the given point to `world` (0 unless snapped).
    extra: f64,
}

impl Endpoint {
    fn snap(grid: &OccupancyGrid, free: &FreeCells, p: Point2) -> Option<Self> {
        if !grid.contains(p) {
            return None;
        }
        let (res, o) = (grid.resolution(), grid.origin());
        let (ci, cj) = grid.cell_of(p);
        let index = |i: i64, j: i64| (j * free.width + i) as u32;
        if free.at(ci, cj) {
            return Some(Self {
                cell: index(ci, cj),
                local: ((p.x - o.x) / res, (p.y - o.y) / res),
                world: p,
                extra: 0.0,
            });
        }
        let mut best: Option<(f64, i64, i64)> = None;
        for j in cj - SNAP_CELLS..=cj + SNAP_CELLS {
            for i in ci - SNAP_CELLS..=ci + SNAP_CELLS {
                if free.at(i, j) {
                    let d = p.distance(grid.cell_centre(i, j));
                    if best.is_none_or(|(bd, _, _)| d < bd) {
                        best = Some((d, i, j));
                    }
                }
            }
        }
        let (d, i, j) = best?;
        Some(Self {
            cell: index(i, j),
            local: (i as f64 + 0.5, j as f64 + 0.5),
            world: grid.cell_centre(i, j),
            extra: d,
        })
    }
}

/// An open-list entry: a cell and its key `g + h` (cells); ordered as a min-heap.
#[derive(Clone, Copy)]
struct Entry {
    f: f64,
    cell: u32,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| other.cell.cmp(&self.cell))
    }
}

/// One Lazy Theta* search; all lengths inside are in cell units.
struct Search<'a> {
    grid: &'a OccupancyGrid,
    free: &'a FreeCells<'a>,
    start: &'a Endpoint,
    goal: &'a Endpoint,
    /// Cost from the start (cells); meaningful once `state` is not `UNSEEN`.
    g: Vec<f64>,
    parent: Vec<u32>,
    state: Vec<u8>,
    open: BinaryHeap<Entry>,
}

impl<'a> Search<'a> {
    fn new(
        grid: &'a OccupancyGrid,
        free: &'a FreeCells<'a>,
        start: &'a Endpoint,
        goal: &'a Endpoint,
    ) -> Self {
        let n = grid.width() * grid.height();
        // Zero-filled vectors come from the allocator's zeroed pages: untouched cells cost
        // no memory traffic.
        Self {
            grid,
            free,
            start,
            goal,
            g: vec![0.0; n],
            parent: vec![0; n],
            state: vec![UNSEEN; n],
            open: BinaryHeap::with_capacity(1024),
        }
    }

    /// Vertex position of a cell (cell units): the exact endpoint for the start and goal
    /// cells, else the cell centre.
    #[inline]
    fn pos(&self, cell: u32) -> (f64, f64) {
        if cell == self.start.cell {
            self.start.local
        } else if cell == self.goal.cell {
            self.goal.local
        } else {
            let w = self.free.width as u32;
            ((cell % w) as f64 + 0.5, (cell / w) as f64 + 0.5)
        }
    }

    #[inline]
    fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
        (a.0 - b.0).hypot(a.1 - b.1)
    }

    /// True when the edge between two adjacent free cells is visible.
    #[inline]
    fn adjacent_visible(&self, a: u32, b: u32) -> bool {
        let special = |c: u32| c == self.start.cell || c == self.goal.cell;
        if special(a) || special(b) {
            return self.free.visible(self.pos(a), self.pos(b));
        }
        let w = self.free.width as u32;
        let (ai, aj) = ((a % w) as i64, (a / w) as i64);
        let (bi, bj) = ((b % w) as i64, (b / w) as i64);
        // Orthogonal: the segment stays inside the two cells. Diagonal: it also touches the
        // two cells sharing the corner it passes through.
        ai == bi || aj == bj || (self.free.at(ai, bj) && self.free.at(bi, aj))
    }

    /// Runs the search; the world-frame polyline length (m) on success.
    fn run(&mut self, max_expansions: usize) -> Option<f64> {
        let (s, goal) = (self.start.cell, self.goal.cell);
        let gpos = self.goal.local;
        self.g[s as usize] = 0.0;
        self.parent[s as usize] = s;
        self.state[s as usize] = OPEN;
        self.open.push(Entry {
            f: Self::dist(self.start.local, gpos),
            cell: s,
        });
        let (w, h) = (self.free.width, self.free.height);
        let mut expansions = 0usize;
        while let Some(Entry { cell, .. }) = self.open.pop() {
            let k = cell as usize;
            if self.state[k] == CLOSED {
                continue;
            }
            if expansions >= max_expansions {
                return None;
            }
            expansions += 1;
            let here = self.pos(cell);
            let (ci, cj) = ((cell % w as u32) as i64, (cell / w as u32) as i64);
            let p = self.parent[k];
            if p != cell && !self.free.visible(self.pos(p), here) {
                // Lazy Theta*'s SetVertex: the assumed shortcut is blocked; take the best
                // closed neighbour instead (one exists: the cell that opened this one).
                let mut best = (f64::INFINITY, u32::MAX);
                for (di, dj) in NEIGHBOURS_8 {
                    let (ni, nj) = (ci + di, cj + dj);
                    if ni < 0 || nj < 0 || ni >= w || nj >= h {
                        continue;
                    }
                    let nb = (nj * w + ni) as u32;
                    if self.state[nb as usize] == CLOSED && self.adjacent_visible(nb, cell) {
                        let c = self.g[nb as usize] + Self::dist(self.pos(nb), here);
                        if c < best.0 {
                            best = (c, nb);
                        }
                    }
                }
                if best.1 == u32::MAX {
                    self.state[k] = CLOSED;
                    continue;
                }
                self.g[k] = best.0;
                self.parent[k] = best.1;
            }
            self.state[k] = CLOSED;
            if cell == goal {
                return Some(self.polyline_length());
            }
            let pp = self.parent[k];
            let (gp, ppos) = (self.g[pp as usize], self.pos(pp));
            for (di, dj) in NEIGHBOURS_8 {
                let (ni, nj) = (ci + di, cj + dj);
                if !self.free.at(ni, nj) {
                    continue;
                }
                let nb = (nj * w + ni) as u32;
                let nk = nb as usize;
                if self.state[nk] == CLOSED || !self.adjacent_visible(cell, nb) {
                    continue;
                }
                if self.state[nk] == UNSEEN {
                    self.state[nk] = OPEN;
                    self.g[nk] = f64::INFINITY;
                }
                // Path 2, assumed: the shortcut from this cell's parent is checked lazily
                // when the neighbour is expanded.
                let npos = self.pos(nb);
                let c = gp + Self::dist(ppos, npos);
                if c < self.g[nk] {
                    self.g[nk] = c;
                    self.parent[nk] = pp;
                    self.open.push(Entry {
                        f: c + Self::dist(npos, gpos),
                        cell: nb,
                    });
                }
            }
        }
        None
    }

    /// World position (m) of a polyline vertex.
    fn world(&self, cell: u32) -> Point2 {
        if cell == self.start.cell {
            self.start.world
        } else if cell == self.goal.cell {
            self.goal.world
        } else {
            let w = self.free.width as u32;
            self.grid.cell_centre((cell % w) as i64, (cell / w) as i64)
        }
    }

    /// Euclidean length (m) of the parent chain from the goal back to the start.
    fn polyline_length(&self) -> f64 {
        let mut len = 0.0;
        let mut c = self.goal.cell;
        while c != self.start.cell {
            let p = self.parent[c as usize];
            len += self.world(c).distance(self.world(p));
            c = p;
        }
        len
    }

    /// The polyline's vertices between the start and goal cells, in order: cell units and
    /// world frame (m).
    fn interior_vertices(&self) -> Vec<((f64, f64), Point2)> {
        let mut out = Vec::new();
        let mut c = self.parent[self.goal.cell as usize];
        while c != self.start.cell {
            out.push((self.pos(c), self.world(c)));
            c = self.parent[c as usize];
        }
        out.reverse();
        out
    }
}
