//! The lazily completed, aimed shortest-distance search over a passable grid.

use super::*;
use crate::geometry::Point2;
use crate::map::{MapHandle, WeakMapHandle, NEIGHBOURS_8};
use crate::plan::cost::clearance_penalty;
use crate::plan::request::Costs;
use radix_heap::RadixHeapMap;
use std::cmp::Reverse;
use std::sync::Arc;
use std::time::Instant;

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
pub(super) const CLOCK_EVERY: usize = 256;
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
    /// Per tile, made when the search first reaches it; shared with the fields cloned from
    /// this one until one of them writes to it (a clone costs a pointer per tile).
    tiles: Vec<Option<Arc<FieldTile>>>,
    /// The map of the current search (held by its caller), to pool new tiles from.
    map: Option<WeakMapHandle>,
    /// Open cells as ([`key`], cell index), least first: a monotone queue, since with the
    /// consistent octile bound no cell is keyed below the last one settled, except by the
    /// tie bits of an equal estimate ([`LazyDistance::push`] lifts those to the last key; the
    /// estimate's order, which makes the distances exact, is kept).
    heap: RadixHeapMap<Reverse<u64>, u32>,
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
            heap: RadixHeapMap::new(),
            toward: None,
            settled_total: 0,
            work: 0,
            deadline: None,
            expired: false,
        };
        // The goal's tile is made (with the goal at 0) when the search first pops it, so it is
        // pooled from the map `begin` names.
        field.heap.push(Reverse(0), start as u32);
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
        let entries = std::mem::take(&mut self.heap);
        let rekeyed: Vec<_> = entries
            .into_iter()
            .filter_map(|(Reverse(k0), idx)| {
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
                Some((Reverse(key(d, bound(toward, x, y))), idx))
            })
            .collect();
        // A new queue takes any keys until its first pop.
        self.heap = RadixHeapMap::new();
        self.heap.extend(rekeyed);
    }

    /// Frees the open list's spare room: its buckets keep the capacity of their fullest
    /// moment, several times what a cached field holds.
    pub fn shrink_to_fit(&mut self) {
        self.heap.shrink_to_fit();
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

    /// Tile `t`, made first if the search has not reached it yet.
    fn tile(&mut self, t: usize) -> &Arc<FieldTile> {
        if self.tiles[t].is_none() {
            self.tiles[t] = Some(Arc::new(self.make_tile(t)));
        }
        self.tiles[t].as_ref().expect("made above")
    }

    /// Tile `t` to write to: made first, and copied first while a clone shares it.
    fn tile_mut(&mut self, t: usize) -> &mut FieldTile {
        self.tile(t);
        Arc::make_mut(self.tiles[t].as_mut().expect("made above"))
    }

    /// True when cell `k` of tile `t` is settled (a tile not made yet has none settled).
    #[inline]
    fn is_settled(&self, t: usize, k: usize) -> bool {
        self.tiles[t]
            .as_ref()
            .is_some_and(|tile| bit(&tile.settled, k))
    }

    /// Tile `t` as the search first reaches it: pooled from the map, the goal at 0.
    fn make_tile(&mut self, t: usize) -> FieldTile {
        self.work += TILE_WORK;
        let map = self.map.as_ref().and_then(WeakMapHandle::upgrade);
        let penalty = match (self.penalty, &map) {
            (Some(p), Some(m)) => {
                self.work += TILE_WORK;
                self.grid
                    .pool_clearance(m, t)
                    .iter()
                    .map(|&c| clearance_penalty(&p.costs, f64::from(c) - p.reach) as f32)
                    .collect()
            }
            // Without the map nothing is passable in the tile anyway.
            (Some(_), None) => vec![0.0; TILE_CELLS],
            (None, _) => Vec::new(),
        };
        let mut tile = FieldTile {
            passable: self.grid.tile(t, map.as_ref()),
            settled: [0; TILE_CELLS / 64],
            dist: [UNREACHED; TILE_CELLS],
            penalty,
        };
        let (goal_tile, k) = self.grid.tiling.locate(self.goal.0, self.goal.1);
        if goal_tile == t {
            tile.dist[k] = 0;
        }
        tile
    }

    fn settle(&mut self, x: usize, y: usize) -> f64 {
        let (t, k) = self.grid.tiling.locate(x, y);
        let tile = self.tile(t);
        if bit(&tile.settled, k) || !bit(&tile.passable, k) {
            let d = u64::from(tile.dist[k]);
            return self.metres(d);
        }
        if self.expired {
            return self.lower_bound(x, y);
        }
        let (w, h) = (self.grid.width as i64, self.grid.height as i64);
        let tiling = self.grid.tiling;
        while let Some((_, idx)) = self.heap.pop() {
            let (ux, uy) = self.xy(idx);
            let (tu, ku) = tiling.locate(ux, uy);
            if self.is_settled(tu, ku) {
                continue;
            }
            // The popped cell's tile is held out of the list while its neighbours are
            // relaxed: most lie in it, and each other tile is made unique when reached.
            self.tile(tu);
            let mut own = self.tiles[tu].take().expect("made above");
            let own_tile = Arc::make_mut(&mut own);
            set_bit(&mut own_tile.settled, ku);
            let d = u64::from(own_tile.dist[ku]);
            let pen_u = own_tile.penalty.get(ku).copied().unwrap_or(0.0);
            self.settled_total += 1;
            for (dx, dy) in NEIGHBOURS_8 {
                let (vx, vy) = (ux as i64 + dx, uy as i64 + dy);
                if vx < 0 || vy < 0 || vx >= w || vy >= h {
                    continue;
                }
                let (vx, vy) = (vx as usize, vy as usize);
                let (tv, kv) = tiling.locate(vx, vy);
                let tile = if tv == tu {
                    &mut *own_tile
                } else {
                    self.tile_mut(tv)
                };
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
                    self.push(key(u64::from(nd), b), idx);
                }
            }
            self.tiles[tu] = Some(own);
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
        let tile = self.tile(t);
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

    /// Queues cell `idx` at `key`, lifted to the last key popped where only its tie bits are
    /// below it (an equal estimate nearer the aim).
    #[inline]
    fn push(&mut self, key: u64, idx: u32) {
        let key = match self.heap.top() {
            Some(Reverse(last)) => key.max(last),
            None => key,
        };
        self.heap.push(Reverse(key), idx);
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
