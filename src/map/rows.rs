//! Per-row prefix counts of blocked cells, so "is any cell in row j, columns i0..=i1
//! blocked?" is two lookups. Used by the exact footprint check.

use super::OccupancyGrid;

/// Prefix counts of blocked cells per row: `prefix[j * (width + 1) + i]` blocked cells in
/// row j before column i.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockedRows {
    width: usize,
    height: usize,
    prefix: Vec<u32>,
}

impl BlockedRows {
    /// Counts once per map version (O(cells)).
    pub fn compute(grid: &OccupancyGrid) -> Self {
        let (w, h) = (grid.width(), grid.height());
        let mut prefix = Vec::with_capacity(h * (w + 1));
        for row in grid.cells().chunks_exact(w) {
            let mut n = 0u32;
            prefix.push(0);
            for &c in row {
                n += grid.blocks(c) as u32;
                prefix.push(n);
            }
        }
        Self {
            width: w,
            height: h,
            prefix,
        }
    }

    /// True when any cell of row `j`, columns `i0..=i1`, is blocked; indices outside the grid
    /// count as blocked.
    #[inline]
    pub fn any_blocked(&self, j: i64, i0: i64, i1: i64) -> bool {
        if j < 0 || i0 < 0 || j >= self.height as i64 || i1 >= self.width as i64 {
            return true;
        }
        if i1 < i0 {
            return false;
        }
        let base = j as usize * (self.width + 1);
        self.prefix[base + i1 as usize + 1] > self.prefix[base + i0 as usize]
    }
}
