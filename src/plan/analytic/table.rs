//! A precomputed obstacle-free distance table: the shortest Dubins or Reeds–Shepp length from
//! a pose to a goal, as a fast heuristic for the search.
//!
//! # Layout
//!
//! The goal sits at the origin of its own frame, heading 0. The table stores the shortest
//! length `d(x, y, phi)` from the relative start pose `(x, y, phi)` (m, m, rad; goal frame) to
//! the goal at the lattice vertices `x, y = k * cell` for `|k| <= n` (`n = round(half_extent /
//! cell)`) and `phi = j * 2 pi / heading_bins`.
//!
//! # Lookup and error bound
//!
//! A lookup returns the smallest of the 8 lattice values around the query (the corners of its
//! lattice cell in `(x, y, phi)`), raised to the Euclidean distance (a true lower bound). The
//! distance is a minimum of smooth functions, so the corner minimum is at most the true value
//! except near the goal, where `d` behaves like `sqrt` of a lateral offset; queries closer than
//! [`TableConfig::near_goal`] metres to the goal are therefore computed directly (exact).
//! Elsewhere, measured over 20 000 random queries per kind and radius (0.8, 1, 1.5 m) with
//! the default configuration (`tests/analytic_table.rs`):
//!
//! - overestimate (lookup - true): at most [`CurveDistanceTable::OVERESTIMATE_BOUND`] metres
//!   per metre of radius (measured <= 0.013 m for Dubins, 0 for Reeds–Shepp);
//! - underestimate (true - lookup): Reeds–Shepp at most `2 * (cell + radius * 2 pi / bins)`
//!   (measured <= 0.39 m at r = 1.5 m). The Dubins length is discontinuous (it jumps by up to
//!   a full loop where the best word changes), so a Dubins lookup may underestimate by up to
//!   about `2 pi * radius` more near those jumps; it stays a usable lower bound.
//!
//! Queries outside the extent are computed directly (exact).
//!
//! # Symmetry
//!
//! Both kinds are invariant under the mirror `(x, y, phi) -> (x, -y, -phi)` (Left <-> Right);
//! Reeds–Shepp also under the timeflip `(x, y, phi) -> (-x, y, -phi)`. The build computes only
//! `y >= 0` (and `x >= 0` for Reeds–Shepp) and copies the rest.

use super::{dubins, reeds_shepp};
use crate::geometry::{wrap_angle, Pose2};
use std::f64::consts::TAU;

/// Which family of curves the table measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CurveKind {
    /// Forward-only Dubins paths.
    Dubins,
    /// Forward-and-reverse Reeds–Shepp paths (unweighted length).
    ReedsShepp,
}

/// Shape of a [`CurveDistanceTable`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableConfig {
    /// Turning radius, metres (> 0).
    pub radius: f64,
    /// Lattice spacing in x and y, metres (> 0).
    pub cell: f64,
    /// The table covers `|x|, |y| <= half_extent` metres around the goal.
    pub half_extent: f64,
    /// Number of heading samples over a full turn (>= 4).
    pub heading_bins: usize,
    /// Queries closer than this to the goal (metres) are computed directly.
    pub near_goal: f64,
}

impl TableConfig {
    /// The default shape for `radius` metres: +-8 m, 0.2 m cells, 72 headings, direct
    /// computation within `2 * radius` of the goal.
    pub fn new(radius: f64) -> Self {
        Self {
            radius,
            cell: 0.2,
            half_extent: 8.0,
            heading_bins: 72,
            near_goal: 2.0 * radius,
        }
    }
}

/// Shortest obstacle-free lengths to a goal at the origin, on a lattice; `Send + Sync`.
#[derive(Debug, Clone)]
pub struct CurveDistanceTable {
    kind: CurveKind,
    config: TableConfig,
    /// Vertices per axis side: indices run over `-n..=n`.
    n: usize,
    /// Lengths (m), index `(heading * side + iy) * side + ix` with `side = 2 n + 1`.
    values: Vec<f32>,
}

impl CurveDistanceTable {
    /// Measured largest overestimate of a lookup away from the goal, metres per metre of
    /// radius, for the default configuration (see the module docs and the table tests).
    pub const OVERESTIMATE_BOUND: f64 = 0.05;

    /// Builds the table for `kind` and `config`. Returns `None` if the configuration is
    /// invalid (non-positive or non-finite sizes, fewer than 4 heading bins).
    pub fn build(kind: CurveKind, config: TableConfig) -> Option<Self> {
        let valid = config.radius.is_finite()
            && config.radius > 0.0
            && config.cell.is_finite()
            && config.cell > 0.0
            && config.half_extent.is_finite()
            && config.half_extent >= config.cell
            && config.heading_bins >= 4
            && config.near_goal.is_finite();
        if !valid {
            return None;
        }
        let n = (config.half_extent / config.cell).round() as usize;
        let side = 2 * n + 1;
        let bins = config.heading_bins;
        let mut values = vec![f32::NAN; side * side * bins];
        let index = |h: usize, iy: usize, ix: usize| (h * side + iy) * side + ix;
        let shortest: fn(f64, f64, f64) -> f64 = match kind {
            CurveKind::Dubins => dubins::shortest_normalized_length,
            CurveKind::ReedsShepp => reeds_shepp::shortest_normalized_length,
        };
        let r = config.radius;
        let x_first = match kind {
            CurveKind::Dubins => 0,
            CurveKind::ReedsShepp => n,
        };
        // The independent part of each heading plane, computed on every core; the symmetric
        // copies are scattered afterwards.
        let plane = |h: usize| -> Vec<f32> {
            let phi = TAU * h as f64 / bins as f64;
            let (s, c) = phi.sin_cos();
            let mut out = Vec::with_capacity((side - n) * (side - x_first));
            for iy in n..side {
                let y = (iy as f64 - n as f64) * config.cell;
                for ix in x_first..side {
                    let x = (ix as f64 - n as f64) * config.cell;
                    // Goal at the origin seen from start (x, y, phi): in the start's frame.
                    let (gx, gy) = (-(c * x + s * y), s * x - c * y);
                    out.push((r * shortest(gx / r, gy / r, -phi)) as f32);
                }
            }
            out
        };
        let threads = std::thread::available_parallelism()
            .map_or(1, |t| t.get())
            .clamp(1, bins);
        let mut planes: Vec<Vec<f32>> = vec![Vec::new(); bins];
        std::thread::scope(|scope| {
            let workers: Vec<_> = (0..threads)
                .map(|t| {
                    let plane = &plane;
                    scope.spawn(move || {
                        (t..bins)
                            .step_by(threads)
                            .map(|h| (h, plane(h)))
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            for w in workers {
                for (h, p) in w.join().expect("table workers do not panic") {
                    planes[h] = p;
                }
            }
        });
        for (h, plane) in planes.iter().enumerate() {
            let mirrored_h = (bins - h) % bins;
            let mut k = 0;
            for iy in n..side {
                for ix in x_first..side {
                    let length = plane[k];
                    k += 1;
                    values[index(h, iy, ix)] = length;
                    values[index(mirrored_h, 2 * n - iy, ix)] = length;
                    if kind == CurveKind::ReedsShepp {
                        values[index(mirrored_h, iy, 2 * n - ix)] = length;
                        values[index(h, 2 * n - iy, 2 * n - ix)] = length;
                    }
                }
            }
        }
        Some(Self {
            kind,
            config,
            n,
            values,
        })
    }

    /// The curve family of this table.
    pub fn kind(&self) -> CurveKind {
        self.kind
    }

    /// The configuration the table was built with.
    pub fn config(&self) -> TableConfig {
        self.config
    }

    /// Heuristic length (m) from `from` to `goal`; see the module docs for the error bound.
    pub fn lookup(&self, from: Pose2, goal: Pose2) -> f64 {
        let rel = goal.to_body(from.position());
        self.lookup_relative(rel.x, rel.y, from.yaw - goal.yaw)
    }

    /// Like [`CurveDistanceTable::lookup`], but `None` outside the table's extent instead of
    /// an exact (and 40x slower) direct computation: for a search heuristic, where far
    /// from the goal the straight-line distance is nearly as good.
    pub fn lookup_inside(&self, from: Pose2, goal: Pose2) -> Option<f64> {
        let rel = goal.to_body(from.position());
        let limit = self.n as f64 * self.config.cell;
        (rel.x.abs() < limit && rel.y.abs() < limit)
            .then(|| self.lookup_relative(rel.x, rel.y, from.yaw - goal.yaw))
    }

    /// Heuristic length (m) from the relative pose `(x, y, yaw)` (m, m, rad; goal frame, goal at
    /// the origin heading 0) to the goal.
    pub fn lookup_relative(&self, x: f64, y: f64, yaw: f64) -> f64 {
        let euclid = (x * x + y * y).sqrt();
        let cfg = &self.config;
        let limit = self.n as f64 * cfg.cell;
        if !(x.abs() < limit && y.abs() < limit) || euclid < cfg.near_goal {
            return self.direct(x, y, yaw);
        }
        let side = 2 * self.n + 1;
        let bins = cfg.heading_bins;
        let fx = x / cfg.cell + self.n as f64;
        let fy = y / cfg.cell + self.n as f64;
        let fh = crate::geometry::positive_angle(wrap_angle(yaw)) / TAU * bins as f64;
        let (ix, iy) = (fx.floor() as usize, fy.floor() as usize);
        let h0 = (fh.floor() as usize) % bins;
        let h1 = (h0 + 1) % bins;
        let mut best = f32::INFINITY;
        for h in [h0, h1] {
            let plane = h * side * side;
            for jy in [iy, iy + 1] {
                let row = plane + jy * side;
                best = best
                    .min(self.values[row + ix])
                    .min(self.values[row + ix + 1]);
            }
        }
        f64::from(best).max(euclid)
    }

    /// Exact shortest length (m) from the relative pose to the goal, by direct computation.
    pub fn direct(&self, x: f64, y: f64, yaw: f64) -> f64 {
        let r = self.config.radius;
        let (s, c) = yaw.sin_cos();
        let (gx, gy) = (-(c * x + s * y), s * x - c * y);
        match self.kind {
            CurveKind::Dubins => r * dubins::shortest_normalized_length(gx / r, gy / r, -yaw),
            CurveKind::ReedsShepp => {
                r * reeds_shepp::shortest_normalized_length(gx / r, gy / r, -yaw)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_send_and_sync() {
        fn assert_send_sync<T: Send + Sync>() {}
        assert_send_sync::<CurveDistanceTable>();
    }

    #[test]
    fn every_vertex_is_filled_and_matches_direct() {
        let mut cfg = TableConfig::new(1.0);
        cfg.half_extent = 2.0;
        cfg.cell = 0.5;
        cfg.heading_bins = 8;
        for kind in [CurveKind::Dubins, CurveKind::ReedsShepp] {
            let table = CurveDistanceTable::build(kind, cfg).unwrap();
            let side = 2 * table.n + 1;
            for (i, &v) in table.values.iter().enumerate() {
                let (ix, iy, h) = (i % side, (i / side) % side, i / (side * side));
                let x = (ix as f64 - table.n as f64) * cfg.cell;
                let y = (iy as f64 - table.n as f64) * cfg.cell;
                let yaw = TAU * h as f64 / cfg.heading_bins as f64;
                let direct = table.direct(x, y, yaw);
                assert!(
                    (f64::from(v) - direct).abs() < 1e-5,
                    "{kind:?} {x} {y} {yaw}"
                );
            }
        }
    }
}
