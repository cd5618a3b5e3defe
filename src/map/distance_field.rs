//! Exact Euclidean distance transform of the blocked cells (Felzenszwalb–Huttenlocher).
//!
//! "Distance" here is centre to centre: for each cell, the distance (m) from its centre to
//! the centre of the nearest blocked cell, where the ring of cells just outside the grid
//! counts as blocked (the outside of the map is an obstacle). The true distance from a cell
//! centre to the nearest blocked cell's *square* is up to half a cell diagonal less;
//! [`ClearanceField::clearance_at`] and [`ClearanceField::disc_fits`] subtract that.

use super::{Cell, OccupancyGrid};
use crate::geometry::Point2;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Per-cell distance to the nearest blocked cell centre (m), computed once per map version.
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceField {
    width: usize,
    height: usize,
    resolution: f64,
    /// `1 / resolution` (1/m): lookups multiply, a division costs several times more.
    inverse_resolution: f64,
    /// `width` and `height` as `f64`, for the bounds test of every lookup.
    extent: (f64, f64),
    origin: Point2,
    half_diagonal: f64,
    /// Centre-to-centre distance (m), rounded down, `[j * width + i]`.
    dist: Vec<f32>,
}

impl ClearanceField {
    /// Computes the transform in O(cells): a column pass (two sweeps, row by row so memory
    /// is read in order) then the 1D lower envelope of parabolas along each row, rows shared
    /// out over the available cores.
    ///
    /// Memory: the 4-byte-per-cell output is the only per-cell buffer. The column pass keeps
    /// its integer distances in that same buffer (as `u32` bit patterns in the `f32` slots,
    /// which `f32::from_bits` / `to_bits` carry unchanged: counts are at most the height, far
    /// below any NaN pattern) and the row pass reads each row's counts into a row-sized
    /// scratch before overwriting it with distances.
    pub fn compute(grid: &OccupancyGrid) -> Self {
        match Self::compute_until(grid, None) {
            Some(field) => field,
            None => unreachable!("without a deadline the transform always completes"),
        }
    }

    /// [`ClearanceField::compute`], abandoned (`None`) once `deadline` passes; checked every
    /// [`CHECK_ROWS`] rows of each pass, so it stops within about that many rows' work.
    pub fn compute_until(grid: &OccupancyGrid, deadline: Option<Instant>) -> Option<Self> {
        let late = || deadline.is_some_and(|d| Instant::now() >= d);
        let (w, h) = (grid.width(), grid.height());
        // Column pass: vertical distance (cells) to the nearest blocked cell or the border,
        // a row at a time against the row before (then after), branch-free so it vectorises.
        let mut dist = vec![0f32; w * h];
        let cells = grid.cells();
        let open = |c: Cell| u32::from(!grid.blocks(c));
        for (out, row) in dist[..w].iter_mut().zip(&cells[..w]) {
            *out = f32::from_bits(open(*row));
        }
        for j in 1..h {
            if j % CHECK_ROWS == 0 && late() {
                return abandon(dist);
            }
            let (before, current) = dist[(j - 1) * w..(j + 1) * w].split_at_mut(w);
            let row = &cells[j * w..(j + 1) * w];
            for ((out, below), &c) in current.iter_mut().zip(before.iter()).zip(row) {
                *out = f32::from_bits((below.to_bits() + 1) * open(c));
            }
        }
        for out in dist[(h - 1) * w..].iter_mut() {
            *out = f32::from_bits(out.to_bits().min(1));
        }
        for j in (0..h - 1).rev() {
            if j % CHECK_ROWS == 0 && late() {
                return abandon(dist);
            }
            let (current, after) = dist[j * w..(j + 2) * w].split_at_mut(w);
            for (out, above) in current.iter_mut().zip(after.iter()) {
                *out = f32::from_bits(out.to_bits().min(above.to_bits() + 1));
            }
        }
        // Row pass: rows are independent, so they are shared out over the available cores.
        let res = grid.resolution();
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .clamp(1, h.div_ceil(ROWS_PER_THREAD_MIN));
        let rows_per_thread = h.div_ceil(threads);
        let stopped = AtomicBool::new(false);
        std::thread::scope(|scope| {
            for block in dist.chunks_mut(rows_per_thread * w) {
                let stopped = &stopped;
                scope.spawn(move || {
                    if !row_pass(block, w, res, &late) {
                        stopped.store(true, Ordering::Relaxed);
                    }
                });
            }
        });
        if stopped.load(Ordering::Relaxed) {
            return abandon(dist);
        }
        Some(Self {
            width: w,
            height: h,
            resolution: res,
            inverse_resolution: 1.0 / res,
            extent: (w as f64, h as f64),
            origin: grid.origin(),
            half_diagonal: res * std::f64::consts::FRAC_1_SQRT_2,
            dist,
        })
    }

    /// Heap bytes held: 4 per cell.
    pub fn heap_bytes(&self) -> usize {
        self.dist.len() * std::mem::size_of::<f32>()
    }

    /// Columns.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Cell side (m).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Centre-to-centre distances (m), `[j * width + i]`, row 0 at the bottom.
    pub fn values(&self) -> &[f32] {
        &self.dist
    }

    /// Distance (m) from the centre of cell (i, j) to the nearest blocked cell centre
    /// (0 for a blocked cell); `None` outside the grid.
    pub fn distance(&self, i: usize, j: usize) -> Option<f64> {
        (i < self.width && j < self.height).then(|| self.dist[j * self.width + i] as f64)
    }

    /// True when a disc of `radius` (m) centred on cell (i, j)'s centre touches no blocked
    /// cell square (conservative: half a cell diagonal is subtracted). False outside.
    pub fn disc_fits(&self, i: usize, j: usize, radius: f64) -> bool {
        self.distance(i, j)
            .is_some_and(|d| d - self.half_diagonal >= radius)
    }

    /// A lower bound (m) on the distance from world point `p` to the nearest blocked cell
    /// square (or the outside of the map); 0 inside a blocked cell or outside the grid.
    /// At most one cell diagonal below the true value.
    #[inline]
    pub fn clearance_at(&self, p: Point2) -> f64 {
        let fx = (p.x - self.origin.x) * self.inverse_resolution;
        let fy = (p.y - self.origin.y) * self.inverse_resolution;
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.extent.0 && fy < self.extent.1) {
            return 0.0;
        }
        // In range, so the signed casts are floors (and one instruction each, where the
        // saturating unsigned ones take several).
        let (i, j) = (fx as i64, fy as i64);
        // The offset from the cell's centre in cells, read off the fraction already at hand.
        let (ox, oy) = (fx - i as f64 - 0.5, fy - j as f64 - 0.5);
        let off = (ox * ox + oy * oy).sqrt() * self.resolution;
        let centre = self.dist[j as usize * self.width + i as usize];
        (centre as f64 - off - self.half_diagonal).max(0.0)
    }

    /// The cell (column, row) containing world point `p`; `None` outside the grid or for a
    /// non-finite point.
    #[inline]
    pub(crate) fn locate(&self, p: Point2) -> Option<(usize, usize)> {
        let fx = (p.x - self.origin.x) * self.inverse_resolution;
        let fy = (p.y - self.origin.y) * self.inverse_resolution;
        // The negated comparison also rejects NaN; past it the truncating casts are floors.
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.extent.0 && fy < self.extent.1) {
            return None;
        }
        Some((fx as i64 as usize, fy as i64 as usize))
    }

    /// [`ClearanceField::clearance_at`] for `p` in cell (i, j) whose centre lies `centre`
    /// metres (rounded down) from the nearest blocked cell centre: `centre` less `p`'s offset
    /// from the cell centre and half a cell diagonal, at least 0.
    #[inline]
    pub(crate) fn clearance_from(&self, p: Point2, i: usize, j: usize, centre: f32) -> f64 {
        let (cx, cy) = self.centre_of(i, j);
        // sqrt of squares, not hypot: no overflow at map scales and several times faster.
        let off = ((p.x - cx) * (p.x - cx) + (p.y - cy) * (p.y - cy)).sqrt();
        (centre as f64 - off - self.half_diagonal).max(0.0)
    }

    #[inline]
    fn centre_of(&self, i: usize, j: usize) -> (f64, f64) {
        (
            self.origin.x + (i as f64 + 0.5) * self.resolution,
            self.origin.y + (j as f64 + 0.5) * self.resolution,
        )
    }

    /// How far (m) [`ClearanceField::clearance_at`] can fall below 1-Lipschitz: for any
    /// points `p`, `q`, `clearance_at(q) >= clearance_at(p) - |p - q| - slack`. The centre
    /// distances are exact (1-Lipschitz over centres) and each read subtracts at most a half
    /// diagonal, so the slack is one cell diagonal (plus `f32` rounding).
    pub(crate) fn lipschitz_slack(&self) -> f64 {
        2.0 * self.half_diagonal + 1e-6
    }

    /// An upper bound (m) on the distance from world point `p` to the nearest blocked cell
    /// centre; `None` outside the grid. Used to prove collisions cheaply.
    #[inline]
    pub(crate) fn centre_distance_upper(&self, p: Point2) -> Option<f64> {
        let (i, j) = self.locate(p)?;
        Some(self.upper_from(p, i, j, self.dist[j * self.width + i]))
    }

    /// [`ClearanceField::centre_distance_upper`] for `p` in cell (i, j) whose centre lies
    /// `centre` metres (rounded down) from the nearest blocked cell centre.
    #[inline]
    pub(crate) fn upper_from(&self, p: Point2, i: usize, j: usize, centre: f32) -> f64 {
        let (cx, cy) = self.centre_of(i, j);
        // The stored value was rounded down by a relative 1e-6; undo that for an upper bound.
        centre as f64 * (1.0 + 2e-6) + ((p.x - cx) * (p.x - cx) + (p.y - cy) * (p.y - cy)).sqrt()
    }
}

/// Rows between two deadline checks of [`ClearanceField::compute_until`] (well under 1 ms
/// of work on a 10000-cell-wide map; a check costs about 25 ns).
pub const CHECK_ROWS: usize = 16;

/// Gives up a partial transform: freeing a large buffer of touched pages takes milliseconds
/// (about 8 ms for 400 MB), which a caller out of time should not wait for.
fn abandon(dist: Vec<f32>) -> Option<ClearanceField> {
    if dist.len() >= 1 << 22 {
        // If no thread can be made, the closure (and the buffer) is dropped here instead.
        let _ = std::thread::Builder::new()
            .name("trackplan-free".into())
            .spawn(move || drop(dist));
    }
    None
}

/// Fewer rows than this per thread are not worth a thread.
const ROWS_PER_THREAD_MIN: usize = 256;

/// The row pass over whole rows of `block` (width `w`): each slot holds the column distance
/// (cells, as `u32` bits) on entry and the centre-to-centre distance (m) on exit. Sites run
/// over x = -1..=w; the two border columns are blocked (f = 0). False when `late` stopped it.
fn row_pass(block: &mut [f32], w: usize, res: f64, late: &(dyn Fn() -> bool + Sync)) -> bool {
    let n = w + 2;
    let mut f = vec![0i64; n];
    let mut v = vec![0usize; n];
    let mut z = vec![Break { num: 0, den: 1 }; n];
    for (j, out) in block.chunks_exact_mut(w).enumerate() {
        if j % CHECK_ROWS == CHECK_ROWS - 1 && late() {
            return false;
        }
        f[0] = 0;
        f[n - 1] = 0;
        for (fi, gi) in f[1..n - 1].iter_mut().zip(out.iter()) {
            let g = i64::from(gi.to_bits());
            *fi = g * g;
        }
        let top = lower_envelope(&f, &mut v, &mut z);
        let mut k = 0;
        for (q, o) in (1..n - 1).zip(out.iter_mut()) {
            while k < top && z[k + 1].before(q as i64) {
                k += 1;
            }
            let d = q as i64 - v[k] as i64;
            let d2 = (d * d + f[v[k]]) as f64;
            // Round down so the stored value never overstates the clearance.
            *o = (d2.sqrt() * res * (1.0 - 1e-6)) as f32;
        }
    }
    true
}

/// Scratch for the lower envelope of parabolas over one row of `n` sites, for distance
/// transforms other than the map's own (the sensor point overlay's).
pub(super) struct Envelope {
    v: Vec<usize>,
    z: Vec<Break>,
}

impl Envelope {
    /// Scratch for rows of up to `n` sites.
    pub(super) fn new(n: usize) -> Self {
        Self {
            v: vec![0; n],
            z: vec![Break { num: 0, den: 1 }; n],
        }
    }

    /// Calls `out(q, d2)` for each site `q` of `f` in order, with `d2` the smallest
    /// `(q - x)^2 + f[x]` over all sites `x` (exact integers; `f` holds squared column
    /// distances in cells^2, small enough that `d2` fits an `i64`).
    pub(super) fn squared_distances(&mut self, f: &[i64], mut out: impl FnMut(usize, i64)) {
        let n = f.len();
        if n == 0 {
            return;
        }
        if self.v.len() < n {
            *self = Self::new(n);
        }
        let top = lower_envelope(f, &mut self.v[..n], &mut self.z[..n]);
        let mut k = 0;
        for q in 0..n {
            while k < top && self.z[k + 1].before(q as i64) {
                k += 1;
            }
            let d = q as i64 - self.v[k] as i64;
            out(q, d * d + f[self.v[k]]);
        }
    }
}

/// Where two parabolas of the envelope cross: `x = num / den` with `den > 0`, kept as a
/// fraction so the envelope is built in exact integer arithmetic with no division.
#[derive(Debug, Clone, Copy)]
struct Break {
    num: i64,
    den: i64,
}

impl Break {
    /// `self <= other`, exactly (products in i128 cannot overflow).
    #[inline]
    fn not_after(self, other: Break) -> bool {
        i128::from(self.num) * i128::from(other.den) <= i128::from(other.num) * i128::from(self.den)
    }

    /// `self < x` for a whole number `x`.
    #[inline]
    fn before(self, x: i64) -> bool {
        i128::from(self.num) < i128::from(x) * i128::from(self.den)
    }
}

/// Lower envelope of the parabolas `(x - q)^2 + f[q]` for sites `q = 0..f.len()`: `v[0..=top]`
/// gets the visible sites left to right and `z[k]` (k >= 1) where site `v[k]` takes over from
/// `v[k - 1]` (`z[0]` stands for minus infinity). Returns `top`.
fn lower_envelope(f: &[i64], v: &mut [usize], z: &mut [Break]) -> usize {
    let mut k = 0;
    v[0] = 0;
    for q in 1..f.len() {
        let qi = q as i64;
        loop {
            let p = v[k] as i64;
            let s = Break {
                num: (f[q] + qi * qi) - (f[v[k]] + p * p),
                den: 2 * (qi - p),
            };
            if k > 0 && s.not_after(z[k]) {
                // Site v[k] is hidden by its neighbours.
                k -= 1;
                continue;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            break;
        }
    }
    k
}
