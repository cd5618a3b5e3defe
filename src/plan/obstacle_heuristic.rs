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

use super::cost::clearance_penalty;
use super::request::Costs;
use crate::geometry::{fast_floor, Point2};
use crate::map::{MapHandle, PointObstacles, WeakMapHandle, NEIGHBOURS_8};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::sync::{Arc, OnceLock};
use std::time::Instant;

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

fn clear_bit(bits: &mut TileBits, k: usize) {
    bits[k >> 6] &= !(1 << (k & 63));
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

/// Where a grid's passable bits come from.
#[derive(Clone)]
enum Source {
    /// Pooled from the map's clearance field tile by tile, on first use, then kept. The map
    /// is held weakly, so a grid cached past its map's use does not keep the map alive; a
    /// search passes the map it runs on (of the same version), which it holds.
    Map {
        map: WeakMapHandle,
        /// The map's version: any map of this version pools the same tiles.
        version: u64,
        /// Map cells per coarse cell side.
        factor: usize,
        /// The clearance (m) a map cell needs.
        need: f32,
        tiles: Vec<OnceLock<TileBits>>,
    },
    /// A grid less the cells sensor points block (per tile: the cells within it).
    Points {
        base: Arc<PassableGrid>,
        blocked: HashMap<usize, Vec<u16>>,
    },
}

/// Which coarse cells the inscribed disc may occupy. Making one costs nothing per cell: each
/// 32 x 32-cell tile is pooled from the map when first asked for.
#[derive(Clone)]
pub struct PassableGrid {
    origin: Point2,
    cell: f64,
    width: usize,
    height: usize,
    tiling: Tiling,
    source: Source,
}

impl std::fmt::Debug for PassableGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PassableGrid")
            .field("origin", &self.origin)
            .field("cell", &self.cell)
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

impl PassableGrid {
    /// Pools `map` into cells of `cell` metres; passable when some free map cell inside has
    /// clearance of at least `radius` minus half a map cell diagonal (m). Tiles are pooled
    /// on first use (the map's clearance field is computed then, if it is not yet).
    pub fn new(map: &MapHandle, cell: f64, radius: f64) -> Self {
        let grid = map.grid();
        let res = grid.resolution();
        let factor = (cell / res).round().max(1.0) as usize;
        let width = grid.width().div_ceil(factor);
        let height = grid.height().div_ceil(factor);
        // Never a blocked cell, however coarse the map (on a 1.5 m grid the slack exceeds the
        // radius).
        let need = ((radius - 0.5 * std::f64::consts::SQRT_2 * res) as f32).max(f32::MIN_POSITIVE);
        let tiling = Tiling::new(width, height);
        Self {
            origin: grid.origin(),
            cell: factor as f64 * res,
            width,
            height,
            tiling,
            source: Source::Map {
                map: map.downgrade(),
                version: map.version(),
                factor,
                need,
                tiles: (0..tiling.count()).map(|_| OnceLock::new()).collect(),
            },
        }
    }

    /// This grid with the cells that sensor `points` make impassable removed: a cell goes
    /// when all of it lies within `radius` (m) of one point, so no disc of that radius
    /// centred in the cell can avoid the point (the relaxation stays a relaxation). Costs
    /// a few cells per point; the tiles themselves stay shared with this grid.
    pub fn with_points(self: &Arc<Self>, points: &PointObstacles, radius: f64) -> Self {
        let mut blocked: HashMap<usize, Vec<u16>> = HashMap::new();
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
                        let (t, k) = self.tiling.locate(i as usize, j as usize);
                        blocked.entry(t).or_default().push(k as u16);
                    }
                }
            }
        }
        Self {
            origin: self.origin,
            cell: self.cell,
            width: self.width,
            height: self.height,
            tiling: self.tiling,
            source: Source::Points {
                base: self.clone(),
                blocked,
            },
        }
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

    /// True when coarse cell `index` is passable (pooled from the map the grid was made
    /// from; false for a tile not pooled yet once that map is no longer held).
    pub fn is_passable(&self, index: usize) -> bool {
        if index >= self.width * self.height {
            return false;
        }
        let (t, k) = self.tiling.locate(index % self.width, index / self.width);
        bit(&self.tile(t, None), k)
    }

    /// Tiles pooled from the map so far, of all there are.
    pub fn pooled_tiles(&self) -> (usize, usize) {
        match &self.source {
            Source::Map { tiles, .. } => (
                tiles.iter().filter(|t| t.get().is_some()).count(),
                tiles.len(),
            ),
            Source::Points { base, .. } => base.pooled_tiles(),
        }
    }

    /// The passable bits of tile `t`, pooled (once) from `map`, a map of this grid's version,
    /// or else from the map the grid was made from. When neither is held the tile reads as
    /// blocked and is not kept.
    fn tile(&self, t: usize, map: Option<&MapHandle>) -> TileBits {
        match &self.source {
            Source::Map {
                map: own,
                version,
                factor: _,
                need,
                tiles,
            } => {
                if let Some(bits) = tiles[t].get() {
                    return *bits;
                }
                match map.cloned().or_else(|| own.upgrade()) {
                    Some(map) => {
                        debug_assert_eq!(map.version(), *version, "a map of another version");
                        *tiles[t].get_or_init(|| self.pool(&map, *need, t))
                    }
                    None => [0; TILE_CELLS / 64],
                }
            }
            Source::Points { base, blocked } => {
                let mut bits = base.tile(t, map);
                for &k in blocked.get(&t).into_iter().flatten() {
                    clear_bit(&mut bits, usize::from(k));
                }
                bits
            }
        }
    }

    /// Map cells per coarse cell side.
    fn factor(&self) -> usize {
        match &self.source {
            Source::Map { factor, .. } => *factor,
            Source::Points { base, .. } => base.factor(),
        }
    }

    /// Calls `f(k, cells)` for each coarse cell `k` of tile `t` and each map row it covers,
    /// with that row's clearance-field values (m) inside the cell.
    fn for_each_pooled(&self, map: &MapHandle, t: usize, mut f: impl FnMut(usize, &[f32])) {
        let factor = self.factor();
        let grid = map.grid();
        let (w, h) = (grid.width(), grid.height());
        let values = map.clearance().values();
        let (x0, y0) = (
            (t % self.tiling.across) * TILE,
            (t / self.tiling.across) * TILE,
        );
        let cols = TILE.min(self.width - x0);
        for j in y0 * factor..((y0 + TILE) * factor).min(h) {
            let row = &values[j * w..(j + 1) * w];
            let cy = j / factor - y0;
            for cx in 0..cols {
                let i0 = (x0 + cx) * factor;
                f((cy << TILE_SHIFT) | cx, &row[i0..(i0 + factor).min(w)]);
            }
        }
    }

    /// The largest centre-to-obstacle distance (m) of any map cell in each coarse cell of tile
    /// `t`, plus half a map cell diagonal: an upper bound on any point's clearance there.
    fn pool_clearance(&self, map: &MapHandle, t: usize) -> Vec<f32> {
        let mut clear = vec![0f32; TILE_CELLS];
        self.for_each_pooled(map, t, |k, cells| {
            clear[k] = cells.iter().fold(clear[k], |m, &d| m.max(d));
        });
        let half_diagonal = (0.5 * std::f64::consts::SQRT_2 * map.grid().resolution()) as f32;
        for c in &mut clear {
            // The stored distances are rounded down by a relative 1e-6.
            *c = *c * (1.0 + 2e-6) + half_diagonal;
        }
        clear
    }

    /// Pools tile `t` from the map: a coarse cell is passable when any of its map cells has
    /// the clearance `need` (m).
    fn pool(&self, map: &MapHandle, need: f32, t: usize) -> TileBits {
        let mut bits = [0; TILE_CELLS / 64];
        self.for_each_pooled(map, t, |k, cells| {
            if !bit(&bits, k) && cells.iter().any(|&d| d >= need) {
                set_bit(&mut bits, k);
            }
        });
        bits
    }
}

/// Distance units per straight step: distances are whole numbers of these, so path lengths
/// and the octile bound compare exactly (ties stay ties).
const STRAIGHT: u64 = 985;
/// Distance units per diagonal step: 1393 / 985 is sqrt(2) to 2.5e-7 (a convergent).
const DIAGONAL: u64 = 1393;
/// Low bits of a heap key that break ties of the estimate (distance + bound): the bound in
/// units of 1024, capped, so the cell nearer the aim comes first. The estimate takes the 48
/// bits above, more than distances and bounds need.
const TIE_BITS: u32 = 16;

/// The heap key of a cell at distance `d` with bound `b` to the aim (units).
#[inline]
fn key(d: u64, b: u64) -> u64 {
    ((d + b) << TIE_BITS) | (b >> 10).min((1 << TIE_BITS) - 1)
}

/// A cell not reached yet.
const UNREACHED: u32 = u32::MAX;
/// The largest distance kept (units): 4.4 million straight steps, which only a maze-like
/// path through millions of cells exceeds (distances beyond are kept as this, a lower bound).
const FARTHEST: u32 = u32::MAX - 1;
/// Work between two clock reads, in settled cells (about 0.1 µs each); making a tile counts
/// as [`TILE_WORK`] of them. So the clock is read about every 25 µs.
const CLOCK_EVERY: usize = 256;
/// The work of making a tile (pooling 32 x 32 coarse cells from the map: about 16 µs at
/// 4 x 4 map cells per coarse cell), in settled cells.
const TILE_WORK: usize = 128;

/// The 8-connected distance (units) across `dx` by `dy` cells with no obstacle.
#[inline]
fn octile(dx: usize, dy: usize) -> u64 {
    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
    lo as u64 * DIAGONAL + (hi - lo) as u64 * STRAIGHT
}

/// One tile of a distance field: its passable bits, which cells are settled and their
/// distances (units, [`UNREACHED`] until reached).
#[derive(Clone)]
struct FieldTile {
    passable: TileBits,
    settled: TileBits,
    dist: [u32; TILE_CELLS],
    /// Extra cost per metre of each cell (the clearance pricing); empty without one.
    penalty: Vec<f32>,
}

/// How the 2D search prices clearance: the request's costs and what to subtract from a
/// centre clearance to estimate the footprint's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellPenalty {
    /// The request's costs (only the clearance terms are used).
    pub costs: Costs,
    /// What to subtract from a centre clearance to estimate the footprint's (m).
    pub reach: f64,
}

/// A lazily completed shortest-distance search from one goal cell.
#[derive(Clone)]
pub struct LazyDistance {
    grid: Arc<PassableGrid>,
    /// How steps are priced beyond their length (`None`: distance only).
    penalty: Option<CellPenalty>,
    /// The goal cell (x, y).
    goal: (usize, usize),
    /// Per tile, made when the search first reaches it.
    tiles: Vec<Option<Box<FieldTile>>>,
    /// The map of the current search (held by its caller), to pool new tiles from.
    map: Option<WeakMapHandle>,
    /// Open cells as ([`key`], cell index), least first.
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    /// The cell the search is aimed at (`None`: plain Dijkstra).
    toward: Option<(usize, usize)>,
    settled_total: usize,
    /// Work since the clock was last read (settled cells and [`TILE_WORK`] per tile made).
    work: usize,
    deadline: Option<Instant>,
    expired: bool,
}

impl std::fmt::Debug for LazyDistance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LazyDistance")
            .field("goal", &self.goal)
            .field("toward", &self.toward)
            .field("settled", &self.settled_total)
            .field("tiles", &self.tile_count())
            .finish_non_exhaustive()
    }
}

impl LazyDistance {
    /// Starts a search from the cell containing `goal` (m); `None` off the grid. Until
    /// [`LazyDistance::begin`] aims it, the search is a plain Dijkstra.
    pub fn new(grid: Arc<PassableGrid>, goal: Point2) -> Option<Self> {
        Self::with_penalty(grid, goal, None)
    }

    /// [`LazyDistance::new`], pricing each step with the clearance cost when `penalty` is
    /// given: per metre `1 + clearance_penalty(c)`, with `c` the cells' best centre clearance
    /// less `reach` (the smaller penalty of the two cells). "Distance" is then that cost (m).
    pub fn with_penalty(
        grid: Arc<PassableGrid>,
        goal: Point2,
        penalty: Option<CellPenalty>,
    ) -> Option<Self> {
        let penalty = penalty.filter(|p| p.costs.clearance_weight > 0.0);
        let start = grid.index_of(goal)?;
        let goal = (start % grid.width, start / grid.width);
        let mut field = Self {
            tiles: vec![None; grid.tiling.count()],
            map: None,
            grid,
            penalty,
            goal,
            heap: BinaryHeap::new(),
            toward: None,
            settled_total: 0,
            work: 0,
            deadline: None,
            expired: false,
        };
        // The goal's tile is made (with the goal at 0) when the search first pops it, so it is
        // pooled from the map `begin` names.
        field.heap.push(Reverse((0, start as u32)));
        Some(field)
    }

    /// Prepares the field for one search on `map` (of the grid's version; new tiles are
    /// pooled from it): aims further settling at the cell containing `from` (m; where the
    /// search starts, so the cells settled first lie between it and the goal) and stops
    /// settling at `deadline`, after which unsettled cells answer their octile lower bound.
    /// Settled distances are kept whatever the aim.
    pub fn begin(&mut self, map: &MapHandle, from: Point2, deadline: Option<Instant>) {
        self.map = Some(map.downgrade());
        self.deadline = deadline;
        self.expired = false;
        let toward = self
            .grid
            .index_of(from)
            .map(|i| (i % self.grid.width, i / self.grid.width));
        if toward == self.toward {
            return;
        }
        let old = self.toward;
        self.toward = toward;
        // Re-key the open cells (their current entries only) for the new aim.
        let entries = std::mem::take(&mut self.heap).into_vec();
        let rekeyed: Vec<_> = entries
            .into_iter()
            .filter_map(|Reverse((k0, idx))| {
                let (x, y) = self.xy(idx);
                let (t, k) = self.grid.tiling.locate(x, y);
                let d = match &self.tiles[t] {
                    Some(tile) if bit(&tile.settled, k) => return None,
                    Some(tile) => u64::from(tile.dist[k]),
                    // Only the goal is queued before its tile is made.
                    None => 0,
                };
                if key(d, bound(old, x, y)) != k0 {
                    return None;
                }
                Some(Reverse((key(d, bound(toward, x, y)), idx)))
            })
            .collect();
        self.heap = BinaryHeap::from(rekeyed);
    }

    /// How many cells are settled so far (the work already done).
    pub fn settled_count(&self) -> usize {
        self.settled_total
    }

    /// How many tiles the field holds (about 4.2 KB each), of all the grid has.
    pub fn tile_count(&self) -> (usize, usize) {
        (
            self.tiles.iter().filter(|t| t.is_some()).count(),
            self.tiles.len(),
        )
    }

    /// True once the deadline stopped the settling (until the next [`LazyDistance::begin`]).
    pub fn expired(&self) -> bool {
        self.expired
    }

    /// Shortest passable distance (m) from `p` to the goal; `INFINITY` when unreachable or
    /// off the grid. After the deadline, a cell not settled yet answers its octile distance
    /// to the goal, a lower bound.
    pub fn distance(&mut self, p: Point2) -> f64 {
        match self.grid.index_of(p) {
            Some(i) => {
                let (x, y) = (i % self.grid.width, i / self.grid.width);
                self.settle(x, y)
            }
            None => f64::INFINITY,
        }
    }

    fn xy(&self, idx: u32) -> (usize, usize) {
        let i = idx as usize;
        (i % self.grid.width, i / self.grid.width)
    }

    fn metres(&self, units: u64) -> f64 {
        if units == u64::from(UNREACHED) {
            f64::INFINITY
        } else {
            units as f64 * self.grid.cell / STRAIGHT as f64
        }
    }

    fn tile_mut(&mut self, t: usize) -> &mut FieldTile {
        let (grid, map, work, goal) = (&self.grid, &self.map, &mut self.work, self.goal);
        let pricing = self.penalty;
        self.tiles[t].get_or_insert_with(|| {
            *work += TILE_WORK;
            let map = map.as_ref().and_then(WeakMapHandle::upgrade);
            let penalty = match (pricing, &map) {
                (Some(p), Some(m)) => {
                    *work += TILE_WORK;
                    grid.pool_clearance(m, t)
                        .into_iter()
                        .map(|c| clearance_penalty(&p.costs, f64::from(c) - p.reach) as f32)
                        .collect()
                }
                // Without the map nothing is passable in the tile anyway.
                (Some(_), None) => vec![0.0; TILE_CELLS],
                (None, _) => Vec::new(),
            };
            let mut tile = Box::new(FieldTile {
                passable: grid.tile(t, map.as_ref()),
                settled: [0; TILE_CELLS / 64],
                dist: [UNREACHED; TILE_CELLS],
                penalty,
            });
            let (goal_tile, k) = grid.tiling.locate(goal.0, goal.1);
            if goal_tile == t {
                tile.dist[k] = 0;
            }
            tile
        })
    }

    fn settle(&mut self, x: usize, y: usize) -> f64 {
        let (t, k) = self.grid.tiling.locate(x, y);
        let tile = self.tile_mut(t);
        if bit(&tile.settled, k) || !bit(&tile.passable, k) {
            let d = u64::from(tile.dist[k]);
            return self.metres(d);
        }
        if self.expired {
            return self.lower_bound(x, y);
        }
        let (w, h) = (self.grid.width as i64, self.grid.height as i64);
        let tiling = self.grid.tiling;
        while let Some(Reverse((_, idx))) = self.heap.pop() {
            let (ux, uy) = self.xy(idx);
            let (tu, ku) = tiling.locate(ux, uy);
            let tile = self.tile_mut(tu);
            if bit(&tile.settled, ku) {
                continue;
            }
            set_bit(&mut tile.settled, ku);
            let d = u64::from(tile.dist[ku]);
            let pen_u = tile.penalty.get(ku).copied().unwrap_or(0.0);
            self.settled_total += 1;
            for (dx, dy) in NEIGHBOURS_8 {
                let (vx, vy) = (ux as i64 + dx, uy as i64 + dy);
                if vx < 0 || vy < 0 || vx >= w || vy >= h {
                    continue;
                }
                let (vx, vy) = (vx as usize, vy as usize);
                let (tv, kv) = tiling.locate(vx, vy);
                let tile = self.tile_mut(tv);
                if !bit(&tile.passable, kv) || bit(&tile.settled, kv) {
                    continue;
                }
                let length = if dx != 0 && dy != 0 {
                    DIAGONAL
                } else {
                    STRAIGHT
                };
                // Priced steps are never shorter than their length: the octile aim stays a
                // lower bound.
                let pen = tile.penalty.get(kv).map_or(0.0, |&p| p.min(pen_u));
                let step = if pen > 0.0 {
                    (length as f32 * (1.0 + pen)).round() as u64
                } else {
                    length
                };
                let nd = d + step;
                let nd = nd.min(u64::from(FARTHEST)) as u32;
                if nd < tile.dist[kv] {
                    tile.dist[kv] = nd;
                    let b = bound(self.toward, vx, vy);
                    let idx = (vy * self.grid.width + vx) as u32;
                    self.heap.push(Reverse((key(u64::from(nd), b), idx)));
                }
            }
            if (ux, uy) == (x, y) {
                break;
            }
            self.work += 1;
            if self.work >= CLOCK_EVERY {
                self.work = 0;
                if self.deadline.is_some_and(|d| Instant::now() >= d) {
                    self.expired = true;
                    break;
                }
            }
        }
        let tile = self.tile_mut(t);
        let (settled, d) = (bit(&tile.settled, k), u64::from(tile.dist[k]));
        if settled {
            self.metres(d)
        } else if self.expired {
            self.lower_bound(x, y)
        } else {
            // Everything reachable is settled.
            f64::INFINITY
        }
    }

    /// The octile distance (m) from cell (x, y) to the goal cell: no path is shorter.
    fn lower_bound(&self, x: usize, y: usize) -> f64 {
        self.metres(octile(x.abs_diff(self.goal.0), y.abs_diff(self.goal.1)))
    }
}

/// The octile bound (units) from cell (x, y) to `toward`; 0 when the search is not aimed.
#[inline]
fn bound(toward: Option<(usize, usize)>, x: usize, y: usize) -> u64 {
    toward.map_or(0, |(tx, ty)| octile(x.abs_diff(tx), y.abs_diff(ty)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;
    use crate::map::{Cell, MapLimits, OccupancyGrid};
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
        for aims in [
            vec![],
            vec![centre(25, 20)],
            vec![centre(28, 3), centre(2, 22)],
        ] {
            let mut lazy = LazyDistance::new(grid.clone(), goal).unwrap();
            let mut reachable = 0;
            for j in 0..h {
                for i in 0..w {
                    // Re-aim after the first aim has settled some cells.
                    if let Some(&aim) = aims.get(usize::from(j >= h / 2)) {
                        lazy.begin(&map, aim, None);
                    }
                    let got = lazy.distance(centre(i, j));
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
        let with = base.with_points(&points, 0.3);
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
