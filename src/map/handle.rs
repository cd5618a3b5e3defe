//! A cheaply clonable, shared map: the grid plus its derived fields, each computed once
//! per map (and so per version) on first use.
//!
//! Memory per cell, once both fields are built (what [`MapHandle::heap_bytes`] counts):
//!
//! | part | bytes per cell | 10000 x 10000 map |
//! |---|---|---|
//! | grid ([`OccupancyGrid`], one `u8` [`super::Cell`]) | 1 | 100 MB |
//! | clearance ([`ClearanceField`], `f32` metres) | 4 | 400 MB |
//! | blocked rows ([`BlockedRows`], one bit) | 0.125 | 12.5 MB |
//! | total | 5.125 | 512.5 MB |
//!
//! Transient peaks: loading a PGM holds the file's bytes (1 per cell, 2 for 16-bit images)
//! beside the grid; the distance transform needs no per-cell scratch beyond its output.

use super::{BlockedRows, ClearanceField, OccupancyGrid};
use std::sync::{Arc, OnceLock, Weak};
use std::time::Instant;

#[derive(Debug)]
struct MapData {
    grid: OccupancyGrid,
    version: u64,
    clearance: OnceLock<ClearanceField>,
    rows: OnceLock<BlockedRows>,
}

/// A shared, immutable map. Cloning copies one `Arc`. The clearance field and row counts are
/// computed lazily, once, and shared by every clone and thread.
#[derive(Debug, Clone)]
pub struct MapHandle(Arc<MapData>);

impl MapHandle {
    /// Wraps a grid; its version (content hash) is computed now.
    pub fn new(grid: OccupancyGrid) -> Self {
        let version = grid.version();
        Self(Arc::new(MapData {
            grid,
            version,
            clearance: OnceLock::new(),
            rows: OnceLock::new(),
        }))
    }

    /// The grid.
    pub fn grid(&self) -> &OccupancyGrid {
        &self.0.grid
    }

    /// The content hash of the grid (see [`OccupancyGrid::version`]).
    pub fn version(&self) -> u64 {
        self.0.version
    }

    /// The distance transform, computed on first call.
    #[inline]
    pub fn clearance(&self) -> &ClearanceField {
        self.0
            .clearance
            .get_or_init(|| ClearanceField::compute(&self.0.grid))
    }

    /// True when the distance transform and the blocked-cell bits are ready.
    pub fn is_prepared(&self) -> bool {
        self.0.clearance.get().is_some() && self.0.rows.get().is_some()
    }

    /// Computes the distance transform and the blocked-cell bits now unless `deadline`
    /// passes first: true when both are ready. Abandoned work is not kept (a later call
    /// starts over); what a concurrent call finished first is used as it is.
    pub fn prepare_until(&self, deadline: Option<Instant>) -> bool {
        if self.0.clearance.get().is_none() {
            match ClearanceField::compute_until(&self.0.grid, deadline) {
                Some(field) => {
                    let _ = self.0.clearance.set(field);
                }
                None => return false,
            }
        }
        if self.0.rows.get().is_none() {
            match BlockedRows::compute_until(&self.0.grid, deadline) {
                Some(rows) => {
                    let _ = self.0.rows.set(rows);
                }
                None => return false,
            }
        }
        true
    }

    /// Blocked-cell bits (one per cell, row by row), computed on first call.
    #[inline]
    pub fn blocked_rows(&self) -> &BlockedRows {
        self.0
            .rows
            .get_or_init(|| BlockedRows::compute(&self.0.grid))
    }

    /// Heap bytes held by the grid and whichever derived fields have been built (see the
    /// module docs for the per-cell costs).
    pub fn heap_bytes(&self) -> usize {
        self.0.grid.heap_bytes()
            + self.0.clearance.get().map_or(0, ClearanceField::heap_bytes)
            + self.0.rows.get().map_or(0, BlockedRows::heap_bytes)
    }

    /// True when both handles share one allocation.
    pub fn ptr_eq(&self, other: &MapHandle) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }

    /// A handle that does not keep the map alive, for caches that outlive a map's use.
    pub(crate) fn downgrade(&self) -> WeakMapHandle {
        WeakMapHandle(Arc::downgrade(&self.0))
    }
}

/// A [`MapHandle`] that does not keep the map alive.
#[derive(Debug, Clone)]
pub(crate) struct WeakMapHandle(Weak<MapData>);

impl WeakMapHandle {
    /// The map, if some [`MapHandle`] still holds it.
    pub(crate) fn upgrade(&self) -> Option<MapHandle> {
        self.0.upgrade().map(MapHandle)
    }
}
