//! The occupancy grid: cells, geometry (resolution, origin) and the content hash used as the
//! map's version.
//!
//! Cells are stored bottom-up: cell `(i, j)` (column `i`, row `j`, row 0 at the bottom) covers
//! the square `origin + [i*res, (i+1)*res] x [j*res, (j+1)*res]` and has its centre at
//! `origin + ((i + 0.5) * res, (j + 0.5) * res)`. Files list their top row first; the
//! loaders flip them, see [`OccupancyGrid::file_cell_centre`].

use super::speed::SpeedMask;
use super::MapError;
use crate::geometry::{fast_floor, Point2, Pose2};

/// The state of one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Cell {
    /// Known to be empty.
    Free = 0,
    /// Known to hold an obstacle.
    Occupied = 1,
    /// Never observed. Blocked unless the grid says unknown is free.
    Unknown = 2,
}

/// The smallest accepted cell side (m): 0.1 mm. Finer grids describe no robot's world and
/// mostly come from a typo such as `resolution: 1e-300`.
pub const MIN_RESOLUTION: f64 = 1e-4;

/// The largest accepted cell side (m): 1 km.
pub const MAX_RESOLUTION: f64 = 1e3;

/// The largest accepted magnitude of any map coordinate (m): every corner of the map lies
/// within ±1000 km of the world origin. f64 spacing there is 1.2e-10 m, below the 1e-9 m
/// contact tolerance of the exact footprint check, so its guarantee holds on every accepted
/// map.
pub const MAX_COORDINATE: f64 = 1e6;

/// Size limits applied before anything is allocated, so a corrupt header cannot ask for
/// terabytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapLimits {
    /// Largest accepted `width * height` (cells).
    pub max_cells: usize,
}

impl Default for MapLimits {
    /// 100 million cells (a 500 m x 500 m map at 0.05 m).
    fn default() -> Self {
        Self {
            max_cells: 100_000_000,
        }
    }
}

impl MapLimits {
    /// Checks a size against the limit; zero sizes and overflow are errors too.
    pub fn check(&self, width: usize, height: usize) -> Result<usize, MapError> {
        if width == 0 || height == 0 {
            return Err(MapError::Empty { width, height });
        }
        match width.checked_mul(height) {
            Some(n) if n <= self.max_cells => Ok(n),
            _ => Err(MapError::TooLarge {
                width,
                height,
                max_cells: self.max_cells,
            }),
        }
    }
}

/// The 8-connected neighbourhood of a grid cell as `(di, dj)`: sides first, then diagonals.
pub const NEIGHBOURS_8: [(i64, i64); 8] = [
    (1, 0),
    (-1, 0),
    (0, 1),
    (0, -1),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// An axis-aligned occupancy grid. Immutable geometry; cells may be edited with
/// [`OccupancyGrid::set`] (which changes [`OccupancyGrid::version`]).
///
/// A grid may carry a cost layer ([`OccupancyGrid::with_costs`]): per free cell, a value
/// 0..=[`MAX_COST`] on the Nav2 occupancy scale (0 free, 100 occupied) that the planner
/// prices per metre driven over it. It takes one byte per cell and is held only when some
/// cell's cost is above 0. It may carry a speed mask ([`OccupancyGrid::with_speed_mask`]),
/// likewise one byte per cell, held only when some cell is limited.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    resolution: f64,
    origin: Point2,
    unknown_is_free: bool,
    cells: Vec<Cell>,
    costs: Option<Vec<u8>>,
    speed: Option<SpeedMask>,
}

/// The largest cost a cell may carry: 100 on the same scale is occupied.
pub const MAX_COST: u8 = 99;

impl OccupancyGrid {
    /// Builds a grid from bottom-up rows (`cells[j * width + i]`, row 0 at the bottom).
    ///
    /// `resolution` is the cell side (m); `origin` is the world pose of the lower-left corner
    /// of cell (0, 0). Only `origin.yaw == 0` is supported (a rotated map is an error rather
    /// than silently misplaced obstacles). Size is checked against [`MapLimits::default`].
    pub fn new(
        width: usize,
        height: usize,
        resolution: f64,
        origin: Pose2,
        cells: Vec<Cell>,
    ) -> Result<Self, MapError> {
        Self::new_with_limits(
            width,
            height,
            resolution,
            origin,
            cells,
            MapLimits::default(),
        )
    }

    /// [`OccupancyGrid::new`] with the size checked against `limits`.
    pub fn new_with_limits(
        width: usize,
        height: usize,
        resolution: f64,
        origin: Pose2,
        cells: Vec<Cell>,
        limits: MapLimits,
    ) -> Result<Self, MapError> {
        limits.check(width, height)?;
        Self::validate_geometry(resolution, origin)?;
        Self::validate_extent(width, height, resolution, origin.position())?;
        if cells.len() != width * height {
            return Err(MapError::CellCount {
                width,
                height,
                found: cells.len(),
            });
        }
        Ok(Self {
            width,
            height,
            resolution,
            origin: origin.position(),
            unknown_is_free: false,
            cells,
            costs: None,
            speed: None,
        })
    }

    /// A grid with every cell set to `fill`, size checked against `limits`.
    pub fn filled(
        width: usize,
        height: usize,
        resolution: f64,
        origin: Pose2,
        fill: Cell,
        limits: MapLimits,
    ) -> Result<Self, MapError> {
        let n = limits.check(width, height)?;
        Self::validate_geometry(resolution, origin)?;
        Self::validate_extent(width, height, resolution, origin.position())?;
        Ok(Self {
            width,
            height,
            resolution,
            origin: origin.position(),
            unknown_is_free: false,
            cells: vec![fill; n],
            costs: None,
            speed: None,
        })
    }

    /// Checks a cell side (m) and origin pose: the resolution must lie in
    /// [`MIN_RESOLUTION`]..=[`MAX_RESOLUTION`], the origin be finite within
    /// [`MAX_COORDINATE`] and unrotated.
    pub(crate) fn validate_geometry(resolution: f64, origin: Pose2) -> Result<(), MapError> {
        if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&resolution) {
            return Err(MapError::InvalidResolution { value: resolution });
        }
        let coordinate_ok = |v: f64| v.is_finite() && v.abs() <= MAX_COORDINATE;
        if !(coordinate_ok(origin.x) && coordinate_ok(origin.y) && origin.yaw.is_finite()) {
            return Err(MapError::InvalidOrigin {
                x: origin.x,
                y: origin.y,
                yaw: origin.yaw,
            });
        }
        if origin.yaw != 0.0 {
            return Err(MapError::RotatedOrigin { yaw: origin.yaw });
        }
        Ok(())
    }

    /// Checks that the far corner of a `width x height` grid of `resolution` (m) cells at
    /// `origin` lies within [`MAX_COORDINATE`].
    fn validate_extent(
        width: usize,
        height: usize,
        resolution: f64,
        origin: Point2,
    ) -> Result<(), MapError> {
        let x_max = origin.x + width as f64 * resolution;
        let y_max = origin.y + height as f64 * resolution;
        if x_max.abs() <= MAX_COORDINATE && y_max.abs() <= MAX_COORDINATE {
            return Ok(());
        }
        Err(MapError::OutOfRange {
            width,
            height,
            resolution,
            x_max,
            y_max,
        })
    }

    /// The same map with every cell split into `factor x factor` cells of side
    /// `resolution / factor`. Coarse grids (MovingAI maps at a metre per cell) plan and check
    /// much better this way: clearances are exact only to a cell, and a fine cell keeps that
    /// slack small. The size is checked against `limits` first.
    pub fn upsampled(&self, factor: usize, limits: MapLimits) -> Result<Self, MapError> {
        if factor <= 1 {
            return Ok(self.clone());
        }
        let (w, h) = (
            self.width.saturating_mul(factor),
            self.height.saturating_mul(factor),
        );
        limits.check(w, h)?;
        let resolution = self.resolution / factor as f64;
        Self::validate_geometry(resolution, Pose2::new(self.origin.x, self.origin.y, 0.0))?;
        fn split<T: Copy>(
            values: &[T],
            width: usize,
            factor: usize,
            (w, h): (usize, usize),
        ) -> Vec<T> {
            let mut out = Vec::with_capacity(w * h);
            for j in 0..h {
                let row = &values[(j / factor) * width..(j / factor + 1) * width];
                for i in 0..w {
                    out.push(row[i / factor]);
                }
            }
            out
        }
        Ok(Self {
            width: w,
            height: h,
            resolution,
            origin: self.origin,
            unknown_is_free: self.unknown_is_free,
            cells: split(&self.cells, self.width, factor, (w, h)),
            costs: self
                .costs
                .as_deref()
                .map(|c| split(c, self.width, factor, (w, h))),
            speed: self
                .speed
                .as_ref()
                .map(|m| m.split(self.width, factor, (w, h))),
        })
    }

    /// Sets whether [`Cell::Unknown`] counts as free (default: blocked). Part of the version.
    pub fn with_unknown_is_free(mut self, unknown_is_free: bool) -> Self {
        self.unknown_is_free = unknown_is_free;
        self
    }

    /// True when unknown cells are treated as free.
    pub fn unknown_is_free(&self) -> bool {
        self.unknown_is_free
    }

    /// Columns (cells along world x).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Rows (cells along world y).
    pub fn height(&self) -> usize {
        self.height
    }

    /// Cell side (m).
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// World position of the lower-left corner of cell (0, 0) (m).
    pub fn origin(&self) -> Point2 {
        self.origin
    }

    /// World size along x and y (m).
    pub fn extent(&self) -> (f64, f64) {
        (
            self.width as f64 * self.resolution,
            self.height as f64 * self.resolution,
        )
    }

    /// Heap bytes held by the cells: one per cell, one more per cell with a cost layer, one
    /// more with a speed mask.
    pub fn heap_bytes(&self) -> usize {
        self.cells.len() * std::mem::size_of::<Cell>()
            + self.costs.as_ref().map_or(0, Vec::len)
            + self.speed.as_ref().map_or(0, |m| m.values().len())
    }

    /// The speed mask (Nav2 speed filter), if the grid has one.
    pub fn speed_mask(&self) -> Option<&SpeedMask> {
        self.speed.as_ref()
    }

    /// Sets or clears the speed mask; its length is the caller's to check.
    pub(crate) fn set_speed_mask(&mut self, mask: Option<SpeedMask>) {
        self.speed = mask;
    }

    /// The same grid with the cost layer `costs` (bottom row first, one value 0..=[`MAX_COST`]
    /// per cell; 0 is no extra cost). A layer of zeros is not kept. Costs on cells that are not
    /// free are kept but never priced (those cells block or, when unknown is free, count as
    /// free of cost).
    pub fn with_costs(mut self, costs: Vec<u8>) -> Result<Self, MapError> {
        if costs.len() != self.cells.len() {
            return Err(MapError::CellCount {
                width: self.width,
                height: self.height,
                found: costs.len(),
            });
        }
        if let Some(index) = costs.iter().position(|&c| c > MAX_COST) {
            return Err(MapError::CostValue {
                index,
                value: costs[index],
            });
        }
        self.costs = costs.iter().any(|&c| c > 0).then_some(costs);
        Ok(self)
    }

    /// The cost layer, bottom row first (`[j * width + i]`), if the grid has one.
    pub fn costs(&self) -> Option<&[u8]> {
        self.costs.as_deref()
    }

    /// The cost (0..=[`MAX_COST`]) of free cell (i, j); 0 for other cells, outside the grid,
    /// and on grids without a cost layer.
    #[inline]
    pub fn cost(&self, i: usize, j: usize) -> u8 {
        match &self.costs {
            Some(c) if i < self.width && j < self.height => {
                let k = j * self.width + i;
                if self.cells[k] == Cell::Free {
                    c[k]
                } else {
                    0
                }
            }
            _ => 0,
        }
    }

    /// The cost of the cell containing world point `p` (0 outside the grid or not finite).
    #[inline]
    pub fn cost_at(&self, p: Point2) -> u8 {
        if self.costs.is_none() || !(p.x.is_finite() && p.y.is_finite()) {
            return 0;
        }
        let (i, j) = self.cell_of(p);
        if i < 0 || j < 0 {
            return 0;
        }
        self.cost(i as usize, j as usize)
    }

    /// All cells, bottom row first (`[j * width + i]`).
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// The cell at column `i`, row `j` (row 0 at the bottom); `None` outside the grid.
    pub fn get(&self, i: usize, j: usize) -> Option<Cell> {
        (i < self.width && j < self.height).then(|| self.cells[j * self.width + i])
    }

    /// Overwrites one cell; out-of-range indices are ignored and return false.
    pub fn set(&mut self, i: usize, j: usize, cell: Cell) -> bool {
        if i < self.width && j < self.height {
            self.cells[j * self.width + i] = cell;
            true
        } else {
            false
        }
    }

    /// True when the cell blocks motion: occupied, or unknown unless unknown is free.
    /// Cells outside the grid are blocked.
    pub fn is_blocked(&self, i: i64, j: i64) -> bool {
        if i < 0 || j < 0 || i >= self.width as i64 || j >= self.height as i64 {
            return true;
        }
        self.blocks(self.cells[j as usize * self.width + i as usize])
    }

    /// Whether a cell of this state blocks motion under this grid's unknown policy.
    #[inline]
    pub fn blocks(&self, cell: Cell) -> bool {
        match cell {
            Cell::Free => false,
            Cell::Occupied => true,
            Cell::Unknown => !self.unknown_is_free,
        }
    }

    /// Fraction of cells that are [`Cell::Occupied`] (unknown cells not counted), in [0, 1].
    pub fn occupied_fraction(&self) -> f64 {
        let n = self.cells.iter().filter(|&&c| c == Cell::Occupied).count();
        n as f64 / self.cells.len() as f64
    }

    /// The cell containing world point `p`, as signed indices (may lie outside the grid;
    /// far points saturate, NaN maps to 0, so check finiteness first when it matters).
    #[inline]
    pub fn cell_of(&self, p: Point2) -> (i64, i64) {
        let fx = fast_floor((p.x - self.origin.x) / self.resolution);
        let fy = fast_floor((p.y - self.origin.y) / self.resolution);
        // Saturating casts keep far-away (but finite) points far outside.
        (fx as i64, fy as i64)
    }

    /// World centre of cell (i, j) (m), row 0 at the bottom.
    #[inline]
    pub fn cell_centre(&self, i: i64, j: i64) -> Point2 {
        Point2::new(
            self.origin.x + (i as f64 + 0.5) * self.resolution,
            self.origin.y + (j as f64 + 0.5) * self.resolution,
        )
    }

    /// World centre (m) of the cell at file coordinates (`col`, `row`) where row 0 is the
    /// file's top line (MovingAI scenarios, PGM rows):
    /// `origin + ((col + 0.5) * res, (height - 1 - row + 0.5) * res)`. `None` outside the grid.
    pub fn file_cell_centre(&self, col: usize, row: usize) -> Option<Point2> {
        (col < self.width && row < self.height)
            .then(|| self.cell_centre(col as i64, (self.height - 1 - row) as i64))
    }

    /// True when `p` lies inside the grid's rectangle (closed on the lower edges). False for
    /// a non-finite point.
    pub fn contains(&self, p: Point2) -> bool {
        if !(p.x.is_finite() && p.y.is_finite()) {
            return false;
        }
        let (i, j) = self.cell_of(p);
        i >= 0 && j >= 0 && (i as usize) < self.width && (j as usize) < self.height
    }

    /// The content hash used as this map's version: 64-bit FNV-1a over, in order, the bytes
    /// `b"trackplan-grid-v1"`, width and height (u64 little-endian), resolution, origin x and
    /// origin y (f64 bit patterns, little-endian), the unknown policy (one byte, 1 = free) and
    /// every cell's `u8` code bottom row first, then, only for a grid with a cost layer, the
    /// bytes `b"costs"` and every cost bottom row first, then, only for a grid with a speed
    /// mask, the bytes `b"speed"`, its filter type (one byte), base and multiplier (f64 bit
    /// patterns, little-endian) and every mask value bottom row first. Stable across runs and
    /// platforms.
    pub fn version(&self) -> u64 {
        let mut h = Fnv1a::new();
        h.write(b"trackplan-grid-v1");
        h.write(&(self.width as u64).to_le_bytes());
        h.write(&(self.height as u64).to_le_bytes());
        h.write(&self.resolution.to_bits().to_le_bytes());
        h.write(&self.origin.x.to_bits().to_le_bytes());
        h.write(&self.origin.y.to_bits().to_le_bytes());
        h.write(&[self.unknown_is_free as u8]);
        for &c in &self.cells {
            h.write(&[c as u8]);
        }
        if let Some(costs) = &self.costs {
            h.write(b"costs");
            h.write(costs);
        }
        if let Some(speed) = &self.speed {
            h.write(b"speed");
            h.write(&[speed.unit().filter_type()]);
            h.write(&speed.base().to_bits().to_le_bytes());
            h.write(&speed.multiplier().to_bits().to_le_bytes());
            h.write(speed.values());
        }
        h.finish()
    }
}

/// 64-bit FNV-1a; tiny, deterministic and good enough to tell map versions apart.
struct Fnv1a(u64);

impl Fnv1a {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    fn finish(&self) -> u64 {
        self.0
    }
}
