//! Occupancy grids, map formats, clearance and footprint collision checks.
