//! A bit per cell saying whether it blocks, row by row, so "is any cell in row j, columns
//! i0..=i1 blocked?" reads the one or two 64-bit words a footprint's row span covers. Used by
//! the exact footprint check.
//!
//! Memory: `ceil(width / 64) * 8` bytes per row, 0.125 bytes per cell (12.5 MB for a
//! 10000 x 10000 map, where per-row prefix counts would take 4 bytes per cell).

use super::distance_field::CHECK_ROWS;
use super::OccupancyGrid;
use std::time::Instant;

/// Blocked cells as bits: bit `i % 64` of word `j * words_per_row + i / 64` is set when cell
/// `(i, j)` blocks (under the grid's unknown policy).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockedRows {
    width: usize,
    height: usize,
    words_per_row: usize,
    bits: Vec<u64>,
}

impl BlockedRows {
    /// Packs the grid once per map version (O(cells)).
    pub fn compute(grid: &OccupancyGrid) -> Self {
        match Self::compute_until(grid, None) {
            Some(rows) => rows,
            None => unreachable!("without a deadline the packing always completes"),
        }
    }

    /// [`BlockedRows::compute`], abandoned (`None`) once `deadline` passes (checked every
    /// [`CHECK_ROWS`] rows).
    pub fn compute_until(grid: &OccupancyGrid, deadline: Option<Instant>) -> Option<Self> {
        let (w, h) = (grid.width(), grid.height());
        let words_per_row = w.div_ceil(64);
        let mut bits = vec![0u64; words_per_row * h];
        for (j, (row, out)) in grid
            .cells()
            .chunks_exact(w)
            .zip(bits.chunks_exact_mut(words_per_row))
            .enumerate()
        {
            if j % CHECK_ROWS == CHECK_ROWS - 1 && deadline.is_some_and(|d| Instant::now() >= d) {
                return None;
            }
            for (cells, word) in row.chunks(64).zip(out.iter_mut()) {
                *word = cells
                    .iter()
                    .enumerate()
                    .fold(0u64, |acc, (k, &c)| acc | ((grid.blocks(c) as u64) << k));
            }
        }
        Some(Self {
            width: w,
            height: h,
            words_per_row,
            bits,
        })
    }

    /// Heap bytes held (the bit words), for memory accounting.
    pub fn heap_bytes(&self) -> usize {
        self.bits.len() * std::mem::size_of::<u64>()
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
        let row = &self.bits[j as usize * self.words_per_row..][..self.words_per_row];
        any_bit(row, i0 as usize, i1 as usize)
    }

    /// True when cell (i, j) blocks; cells outside the grid do.
    #[inline]
    pub(crate) fn is_blocked(&self, i: i64, j: i64) -> bool {
        self.any_blocked(j, i, i)
    }
}

/// True when any of bits `i0..=i1` (`i0 <= i1`, both within the row) of `row` is set.
#[inline]
pub(crate) fn any_bit(row: &[u64], i0: usize, i1: usize) -> bool {
    let (w0, w1) = (i0 / 64, i1 / 64);
    // Bits i0 % 64 and up of the first word, up to i1 % 64 of the last.
    let low = u64::MAX << (i0 % 64);
    let high = u64::MAX >> (63 - i1 % 64);
    if w0 == w1 {
        return row[w0] & low & high != 0;
    }
    row[w0] & low != 0 || row[w1] & high != 0 || row[w0 + 1..w1].iter().any(|&b| b != 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Pose2;
    use crate::map::{Cell, MapLimits};

    /// Every range of every row against a direct scan of the cells, on a width that is not
    /// a multiple of 64 and spans three words.
    #[test]
    fn every_range_agrees_with_a_scan() {
        let (w, h) = (150, 3);
        let mut g = OccupancyGrid::filled(
            w,
            h,
            0.1,
            Pose2::default(),
            Cell::Free,
            MapLimits::default(),
        )
        .unwrap();
        for i in [0, 63, 64, 100, 127, 128, 149] {
            g.set(i, 1, Cell::Occupied);
        }
        g.set(70, 2, Cell::Unknown);
        let rows = BlockedRows::compute(&g);
        for j in 0..h as i64 {
            for i0 in 0..w as i64 {
                for i1 in i0..w as i64 {
                    let scan = (i0..=i1).any(|i| g.is_blocked(i, j));
                    assert_eq!(rows.any_blocked(j, i0, i1), scan, "{j} {i0} {i1}");
                }
            }
        }
        assert!(rows.any_blocked(-1, 0, 0) && rows.any_blocked(0, 0, w as i64));
        assert!(!rows.any_blocked(0, 5, 4));
        assert_eq!(rows.heap_bytes(), 3 * 3 * 8);
    }
}
