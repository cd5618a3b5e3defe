//! Sensor points as blocked cells: a per-request overlay on the static map's derived fields,
//! built once per request so that checks cost the same with points as without.
//!
//! **Semantics.** A sensor point blocks the map cell containing it (the cell's closed
//! square). A footprint that touches a point touches that square, so the checker's guarantee
//! (never a false "free") covers the points; a clearance lower bound to the squares is one to
//! the points. Points off the map, or in cells the map already blocks, add nothing (a free
//! footprint lies inside the map and off its blocked cells) and are dropped.
//!
//! **What it holds.**
//! - The blocked bits of the point cells over their bounding box of cells.
//! - Centre distances over the *field box*, that bounding box grown by `reach` (plus a cell)
//!   and clipped to the map: per cell the smaller of the static field's value and the exact
//!   centre-to-centre distance to the nearest point cell, rounded down as the static field is,
//!   so readings over it keep the static field's guarantees (a lower bound, at most one cell
//!   diagonal below the truth).
//! - Beyond the field box every point cell is more than `reach` away; there the distance to
//!   the rectangle the point cells span is the (exact, cheap) lower bound used for them, so a
//!   reading there is within a cell diagonal of the truth or at least `reach`.
//!
//! **Cost and cap.** Building is O(N) over the points (two passes, no sorting) plus O(cells)
//! of the field box (one exact Felzenszwalb–Huttenlocher transform of the point cells, in
//! integer arithmetic like the map's own). The field box is at most the whole map: points
//! spread over all of it cost what preparing the map costs, 4.125 bytes per map cell, which
//! the map's own size limit ([`super::MapLimits`]) bounds. Points clustered around a robot
//! cost only their neighbourhood: the box of their cells grown by the reach.

use super::distance_field::{Envelope, CHECK_ROWS};
use super::rows::any_bit;
use super::{BlockedRows, ClearanceField, MapHandle, OccupancyGrid, PointObstacles};
use crate::geometry::Point2;
use std::sync::Arc;
use std::time::Instant;

/// A rectangle of map cells: columns `i0..i0 + w`, rows `j0..j0 + h`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
struct CellBox {
    i0: usize,
    j0: usize,
    w: usize,
    h: usize,
}

impl CellBox {
    #[inline]
    fn contains(&self, i: usize, j: usize) -> bool {
        i.wrapping_sub(self.i0) < self.w && j.wrapping_sub(self.j0) < self.h
    }

    #[inline]
    fn index(&self, i: usize, j: usize) -> usize {
        (j - self.j0) * self.w + (i - self.i0)
    }
}

/// Sensor points rasterised onto one map: the cells they block and the clearance they take
/// away, over the region they touch (see the module docs). Immutable; share it with an
/// `Arc` between the checkers of one request.
pub struct PointOverlay {
    points: Arc<PointObstacles>,
    version: u64,
    kept: usize,
    reach: f64,
    /// The point cells' bounding box (empty when no point is kept).
    cells: CellBox,
    words_per_row: usize,
    /// Bit `x % 64` of word `y * words_per_row + x / 64`: cell `(i0 + x, j0 + y)` of `cells`.
    bits: Vec<u64>,
    /// The cells whose centre distances are held (empty when no point is kept).
    field: CellBox,
    /// Centre-to-centre distance (m, rounded down) to the nearest blocked or point cell.
    dist: Vec<f32>,
    /// World rectangle (m) the cells of `cells` cover: x0, y0, x1, y1.
    bounds: [f64; 4],
}

impl std::fmt::Debug for PointOverlay {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PointOverlay")
            .field("points", &self.points.len())
            .field("kept", &self.kept)
            .field("reach", &self.reach)
            .field("field_cells", &(self.field.w * self.field.h))
            .finish()
    }
}

impl PointOverlay {
    /// Rasterises `points` onto `map` with centre distances held within `reach` (m) of every
    /// point cell (see the module docs); the map's fields are computed first if they are not
    /// yet. A non-finite or negative `reach` counts as 0; beyond the map's diagonal it is
    /// capped there.
    pub fn new(map: &MapHandle, points: Arc<PointObstacles>, reach: f64) -> Self {
        match Self::build_until(map, points, reach, None) {
            Some(overlay) => overlay,
            None => unreachable!("without a deadline the overlay always completes"),
        }
    }

    /// [`PointOverlay::new`], abandoned (`None`) once `deadline` passes: the map's own fields
    /// (if not prepared) and the points' transform check it every [`CHECK_ROWS`] rows.
    pub fn build_until(
        map: &MapHandle,
        points: Arc<PointObstacles>,
        reach: f64,
        deadline: Option<Instant>,
    ) -> Option<Self> {
        if !map.prepare_until(deadline) {
            return None;
        }
        let grid = map.grid();
        let rows = map.blocked_rows();
        let (width, height) = grid.extent();
        let reach = if reach >= 0.0 {
            reach.min(width.hypot(height))
        } else {
            0.0
        };
        let mut out = Self {
            points,
            version: map.version(),
            kept: 0,
            reach,
            cells: CellBox::default(),
            words_per_row: 0,
            bits: Vec::new(),
            field: CellBox::default(),
            dist: Vec::new(),
            bounds: [
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ],
        };
        let Some(cells) = out.bounding_box(grid, rows) else {
            return Some(out);
        };
        out.mark(grid, rows, cells);
        let res = grid.resolution();
        // Whole cells beyond `reach`; `reach` is at most the map's diagonal, so this is too.
        let grow = (reach / res).ceil() as usize + 1;
        let (i1, j1) = (
            (cells.i0 + cells.w - 1 + grow).min(grid.width() - 1),
            (cells.j0 + cells.h - 1 + grow).min(grid.height() - 1),
        );
        let (i0, j0) = (cells.i0.saturating_sub(grow), cells.j0.saturating_sub(grow));
        out.field = CellBox {
            i0,
            j0,
            w: i1 - i0 + 1,
            h: j1 - j0 + 1,
        };
        let o = grid.origin();
        out.bounds = [
            o.x + cells.i0 as f64 * res,
            o.y + cells.j0 as f64 * res,
            o.x + (cells.i0 + cells.w) as f64 * res,
            o.y + (cells.j0 + cells.h) as f64 * res,
        ];
        out.dist = out.transform(map.clearance(), res, deadline)?;
        Some(out)
    }

    /// The cell of `p` when it is on the map and not blocked by it.
    #[inline]
    fn free_cell(grid: &OccupancyGrid, rows: &BlockedRows, p: Point2) -> Option<(usize, usize)> {
        let (i, j) = grid.cell_of(p);
        (!rows.is_blocked(i, j)).then_some((i as usize, j as usize))
    }

    /// First pass: counts the kept points and returns their cells' bounding box.
    fn bounding_box(&mut self, grid: &OccupancyGrid, rows: &BlockedRows) -> Option<CellBox> {
        let (mut i0, mut j0, mut i1, mut j1) = (usize::MAX, usize::MAX, 0, 0);
        for p in self.points.points() {
            if let Some((i, j)) = Self::free_cell(grid, rows, p) {
                self.kept += 1;
                (i0, j0, i1, j1) = (i0.min(i), j0.min(j), i1.max(i), j1.max(j));
            }
        }
        (self.kept > 0).then(|| CellBox {
            i0,
            j0,
            w: i1 - i0 + 1,
            h: j1 - j0 + 1,
        })
    }

    /// Second pass: sets the bits of the kept points' cells within `cells`.
    fn mark(&mut self, grid: &OccupancyGrid, rows: &BlockedRows, cells: CellBox) {
        self.cells = cells;
        self.words_per_row = cells.w.div_ceil(64);
        self.bits = vec![0; self.words_per_row * cells.h];
        for p in self.points.points() {
            if let Some((i, j)) = Self::free_cell(grid, rows, p) {
                let (x, y) = (i - cells.i0, j - cells.j0);
                self.bits[y * self.words_per_row + x / 64] |= 1 << (x % 64);
            }
        }
    }

    /// True when cell `(i, j)` of the map is a point cell.
    #[inline]
    fn point_cell(&self, i: usize, j: usize) -> bool {
        if !self.cells.contains(i, j) {
            return false;
        }
        let (x, y) = (i - self.cells.i0, j - self.cells.j0);
        self.bits[y * self.words_per_row + x / 64] >> (x % 64) & 1 == 1
    }

    /// The field box's centre distances: the exact transform of the point cells (a column
    /// pass, then the lower envelope along each row), each the smaller of that and `field`'s.
    fn transform(
        &self,
        field: &ClearanceField,
        res: f64,
        deadline: Option<Instant>,
    ) -> Option<Vec<f32>> {
        let late = || deadline.is_some_and(|d| Instant::now() >= d);
        let b = self.field;
        let (w, h) = (b.w, b.h);
        // Farther (cells) than any distance within the box: a column with no point cell.
        let none = (w + h + 1) as u32;
        // Column pass: vertical distance (cells) to the nearest point cell, kept as `u32`
        // bits in the output's `f32` slots like the map's own transform does.
        let mut dist = vec![0f32; w * h];
        for y in 0..h {
            if y % CHECK_ROWS == CHECK_ROWS - 1 && late() {
                return None;
            }
            for x in 0..w {
                let below = if y == 0 {
                    none
                } else {
                    dist[(y - 1) * w + x].to_bits()
                };
                let v = if self.point_cell(b.i0 + x, b.j0 + y) {
                    0
                } else {
                    (below + 1).min(none)
                };
                dist[y * w + x] = f32::from_bits(v);
            }
        }
        for y in (0..h.saturating_sub(1)).rev() {
            for x in 0..w {
                let above = dist[(y + 1) * w + x].to_bits();
                let v = dist[y * w + x].to_bits().min(above + 1);
                dist[y * w + x] = f32::from_bits(v);
            }
        }
        // Row pass: exact squared distances, then the smaller of them and the map's.
        let (values, map_w) = (field.values(), field.width());
        let mut f = vec![0i64; w];
        let mut envelope = Envelope::new(w);
        for (y, row) in dist.chunks_exact_mut(w).enumerate() {
            if y % CHECK_ROWS == CHECK_ROWS - 1 && late() {
                return None;
            }
            for (fx, g) in f.iter_mut().zip(row.iter()) {
                let g = i64::from(g.to_bits());
                *fx = g * g;
            }
            let map_row = &values[(b.j0 + y) * map_w + b.i0..][..w];
            envelope.squared_distances(&f, |x, d2| {
                // Round down so the stored value never overstates the clearance.
                let local = ((d2 as f64).sqrt() * res * (1.0 - 1e-6)) as f32;
                row[x] = local.min(map_row[x]);
            });
        }
        Some(dist)
    }

    /// The points the overlay was built from.
    pub fn points(&self) -> &Arc<PointObstacles> {
        &self.points
    }

    /// How many points block a cell the map does not (duplicates in one cell counted each).
    pub fn kept(&self) -> usize {
        self.kept
    }

    /// True when no point blocks anything the map does not: the overlay changes no answer.
    pub fn is_empty(&self) -> bool {
        self.kept == 0
    }

    /// How many map cells the points block that the map does not.
    pub fn blocked_cells(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// How far (m) from the point cells the centre distances are held exactly (see the
    /// module docs).
    pub fn reach(&self) -> f64 {
        self.reach
    }

    /// The version of the map it was built on; it answers for maps of that version only.
    pub fn map_version(&self) -> u64 {
        self.version
    }

    /// Heap bytes held: the point cells' bits and 4 per cell of the field box.
    pub fn heap_bytes(&self) -> usize {
        self.bits.len() * std::mem::size_of::<u64>() + self.dist.len() * std::mem::size_of::<f32>()
    }

    /// True when map cell `(i, j)` holds a kept point.
    pub fn is_blocked(&self, i: i64, j: i64) -> bool {
        i >= 0 && j >= 0 && self.point_cell(i as usize, j as usize)
    }

    /// True when any cell of map row `j`, columns `i0..=i1`, holds a kept point.
    #[inline]
    pub(crate) fn any_blocked(&self, j: i64, i0: i64, i1: i64) -> bool {
        let c = self.cells;
        if self.kept == 0 || j < c.j0 as i64 || j >= (c.j0 + c.h) as i64 {
            return false;
        }
        let (lo, hi) = (i0.max(c.i0 as i64), i1.min((c.i0 + c.w) as i64 - 1));
        if lo > hi {
            return false;
        }
        let row = &self.bits[(j as usize - c.j0) * self.words_per_row..][..self.words_per_row];
        any_bit(row, lo as usize - c.i0, hi as usize - c.i0)
    }

    /// [`ClearanceField::clearance_at`] of `field` (the map's) with the points included: a
    /// lower bound (m) on the distance from `p` to the nearest blocked cell, point cell or the
    /// outside of the map, within a cell diagonal of the truth or at least [`Self::reach`].
    #[inline]
    pub(crate) fn clearance_at(&self, field: &ClearanceField, p: Point2) -> f64 {
        let Some((i, j)) = field.locate(p) else {
            return 0.0;
        };
        if self.field.contains(i, j) {
            return field.clearance_from(p, i, j, self.dist[self.field.index(i, j)]);
        }
        let d = field.values()[j * field.width() + i];
        field
            .clearance_from(p, i, j, d)
            .min(self.bounds_distance(p))
    }

    /// An upper bound (m) on the distance from `p` to the nearest blocked or point cell
    /// centre; `None` outside the map. (Beyond the field box the map's own bound is one.)
    #[inline]
    pub(crate) fn centre_distance_upper(&self, field: &ClearanceField, p: Point2) -> Option<f64> {
        let (i, j) = field.locate(p)?;
        let d = if self.field.contains(i, j) {
            self.dist[self.field.index(i, j)]
        } else {
            field.values()[j * field.width() + i]
        };
        Some(field.upper_from(p, i, j, d))
    }

    /// Distance (m) from `p` to the rectangle the point cells span (infinite when none is
    /// kept): a lower bound on the distance to every point cell.
    #[inline]
    fn bounds_distance(&self, p: Point2) -> f64 {
        let [x0, y0, x1, y1] = self.bounds;
        let dx = (x0 - p.x).max(p.x - x1).max(0.0);
        let dy = (y0 - p.y).max(p.y - y1).max(0.0);
        (dx * dx + dy * dy).sqrt()
    }

    /// Overwrites `row`, the map field's values of row `j` from column `c0` on, with the
    /// overlay's where it holds them.
    pub(crate) fn patch_row(&self, j: usize, c0: usize, row: &mut [f32]) {
        let b = self.field;
        if !(b.j0..b.j0 + b.h).contains(&j) {
            return;
        }
        let (lo, hi) = (c0.max(b.i0), (c0 + row.len()).min(b.i0 + b.w));
        if lo >= hi {
            return;
        }
        let from = &self.dist[(j - b.j0) * b.w + (lo - b.i0)..][..hi - lo];
        row[lo - c0..hi - c0].copy_from_slice(from);
    }

    /// True when the field box meets map columns `i0..i1` and rows `j0..j1` (half-open).
    pub(crate) fn meets(&self, i0: usize, i1: usize, j0: usize, j1: usize) -> bool {
        let b = self.field;
        b.w > 0 && i0 < b.i0 + b.w && b.i0 < i1 && j0 < b.j0 + b.h && b.j0 < j1
    }
}
