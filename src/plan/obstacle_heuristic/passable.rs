//! Which coarse cells the inscribed disc may occupy, pooled from the map tile by tile.

use super::*;
use crate::geometry::Point2;
use crate::map::{MapHandle, PointOverlay, WeakMapHandle};
use std::sync::{Arc, OnceLock};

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
        /// Each tile's pooled clearance ([`PassableGrid::pool_clearance`], 4 KB), pooled
        /// once for every goal field that prices this grid's cells.
        clearances: Vec<OnceLock<Arc<[f32]>>>,
    },
    /// A grid with sensor points: tiles the overlay's field box meets are pooled from the
    /// map's clearance with the overlay's in it (not kept: a search makes each tile once),
    /// the others are the base grid's.
    Points {
        base: Arc<PassableGrid>,
        overlay: Arc<PointOverlay>,
    },
}

/// Which coarse cells the inscribed disc may occupy. Making one costs nothing per cell: each
/// 32 x 32-cell tile is pooled from the map when first asked for.
#[derive(Clone)]
pub struct PassableGrid {
    origin: Point2,
    pub(super) cell: f64,
    pub(super) width: usize,
    pub(super) height: usize,
    pub(super) tiling: Tiling,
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
                clearances: (0..tiling.count()).map(|_| OnceLock::new()).collect(),
            },
        }
    }

    /// This grid with sensor points: a coarse cell is passable when some map cell inside has
    /// the clearance the disc needs with the points' cells counted as blocked (the rule the
    /// map's cells follow, read from `overlay`, so the relaxation stays a relaxation). Costs
    /// nothing now; tiles near the points are pooled when a search first reaches them.
    /// `overlay` must be of this grid's map version (else the map's tiles are used as they
    /// are).
    pub fn with_overlay(self: &Arc<Self>, overlay: Arc<PointOverlay>) -> Self {
        Self {
            origin: self.origin,
            cell: self.cell,
            width: self.width,
            height: self.height,
            tiling: self.tiling,
            source: Source::Points {
                base: self.clone(),
                overlay,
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
    pub(super) fn tile(&self, t: usize, map: Option<&MapHandle>) -> TileBits {
        match &self.source {
            Source::Map {
                map: own,
                version,
                need,
                tiles,
                ..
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
            Source::Points { base, overlay } => {
                let held = map.cloned().or_else(|| self.held_map());
                match &held {
                    Some(m) if m.version() == overlay.map_version() && self.meets(overlay, t) => {
                        self.pool(m, self.need(), t)
                    }
                    _ => base.tile(t, held.as_ref()),
                }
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

    /// The clearance (m) a map cell needs for its coarse cell to be passable.
    fn need(&self) -> f32 {
        match &self.source {
            Source::Map { need, .. } => *need,
            Source::Points { base, .. } => base.need(),
        }
    }

    /// The map the grid was made from, if some handle still holds it.
    fn held_map(&self) -> Option<MapHandle> {
        match &self.source {
            Source::Map { map, .. } => map.upgrade(),
            Source::Points { base, .. } => base.held_map(),
        }
    }

    /// The sensor points' overlay, if the grid has one.
    fn overlay(&self) -> Option<&PointOverlay> {
        match &self.source {
            Source::Map { .. } => None,
            Source::Points { overlay, .. } => Some(overlay),
        }
    }

    /// The map cells tile `t` covers: columns `i0..i1`, rows `j0..j1`.
    fn tile_cells(&self, t: usize) -> (usize, usize, usize, usize) {
        let factor = self.factor();
        let (x0, y0) = (
            (t % self.tiling.across) * TILE,
            (t / self.tiling.across) * TILE,
        );
        let (x1, y1) = ((x0 + TILE).min(self.width), (y0 + TILE).min(self.height));
        (x0 * factor, x1 * factor, y0 * factor, y1 * factor)
    }

    /// True when the overlay's field box meets tile `t`.
    fn meets(&self, overlay: &PointOverlay, t: usize) -> bool {
        let (i0, i1, j0, j1) = self.tile_cells(t);
        overlay.meets(i0, i1, j0, j1)
    }

    /// Calls `f(k, cells)` for each coarse cell `k` of tile `t` and each map row it covers,
    /// with that row's clearance-field values (m) inside the cell (the overlay's where it
    /// holds them).
    fn for_each_pooled(&self, map: &MapHandle, t: usize, mut f: impl FnMut(usize, &[f32])) {
        let factor = self.factor();
        let grid = map.grid();
        let (w, h) = (grid.width(), grid.height());
        let values = map.clearance().values();
        let (i0, i1, j0, j1) = self.tile_cells(t);
        let (i1, j1) = (i1.min(w), j1.min(h));
        let overlay = self
            .overlay()
            .filter(|o| o.map_version() == map.version() && o.meets(i0, i1, j0, j1));
        let mut patched = Vec::new();
        for j in j0..j1 {
            let mut row = &values[j * w + i0..j * w + i1];
            if let Some(o) = overlay {
                patched.clear();
                patched.extend_from_slice(row);
                o.patch_row(j, i0, &mut patched);
                row = &patched;
            }
            let cy = (j - j0) / factor;
            for (cx, cells) in row.chunks(factor).enumerate() {
                f((cy << TILE_SHIFT) | cx, cells);
            }
        }
    }

    /// The largest centre-to-obstacle distance (m) of any map cell in each coarse cell of tile
    /// `t`, plus half a map cell diagonal: an upper bound on any point's clearance there. From
    /// `map`, of this grid's version, it is pooled once and kept (tiles near sensor points
    /// are pooled afresh, as their bits are).
    pub(super) fn pool_clearance(&self, map: &MapHandle, t: usize) -> Arc<[f32]> {
        match &self.source {
            Source::Map {
                version,
                clearances,
                ..
            } if map.version() == *version => clearances[t]
                .get_or_init(|| self.pool_clearance_now(map, t))
                .clone(),
            Source::Points { base, overlay }
                if map.version() != overlay.map_version() || !self.meets(overlay, t) =>
            {
                base.pool_clearance(map, t)
            }
            _ => self.pool_clearance_now(map, t),
        }
    }

    /// [`PassableGrid::pool_clearance`], pooled now.
    fn pool_clearance_now(&self, map: &MapHandle, t: usize) -> Arc<[f32]> {
        let mut clear = vec![0f32; TILE_CELLS];
        self.for_each_pooled(map, t, |k, cells| {
            clear[k] = cells.iter().fold(clear[k], |m, &d| m.max(d));
        });
        let half_diagonal = (0.5 * std::f64::consts::SQRT_2 * map.grid().resolution()) as f32;
        for c in &mut clear {
            // The stored distances are rounded down by a relative 1e-6.
            *c = *c * (1.0 + 2e-6) + half_diagonal;
        }
        clear.into()
    }

    /// Pools tile `t` from the map (and the overlay, if any): a coarse cell is passable when
    /// any of its map cells has the clearance `need` (m).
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
