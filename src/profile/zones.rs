//! Speed zones along a path: the map's speed mask ([`crate::map::SpeedMask`]) seen through
//! the vehicle's footprint.
//!
//! Each drive segment is cut into pieces of at most [`ZONE_STEP`] (and at most a cell); a
//! piece's limit is the lowest limit of any cell the footprint touches anywhere on it,
//! found by one query at the piece's middle with the footprint grown by what can move
//! within the piece: half its length times the fastest corner's speed per metre at the
//! segment's tightest curvature, plus the rotation the side slip may add
//! (`r |alpha_max|`, `r` the circumscribed radius). The profile then keeps the path speed
//! at or below the limit at both ends of every TOPP interval that meets a limited piece;
//! the speed is linear in `s²` between them, so it holds in between too, and the ramp down
//! before a zone is the time-optimal one within the acceleration limits. A pivot sweeps at
//! most the circumscribed disc, so its yaw rate is kept at or below `v_max / r` for the
//! lowest limit under that disc: no footprint point moves faster than the limit.
//!
//! Percent limits (Nav2 filter type 1) are of the vehicle's top speed: the path speed on a
//! straight line with both sprockets at `max_sprocket_speed` (no reserve).

use super::stop::CHECK_EVERY;
use super::{ProfileError, Stop};
use crate::geometry::Pose2;
use crate::map::{Footprint, MapHandle, SlipCurve};
use crate::path::{Path, Shape};
use std::sync::Arc;

/// Longest piece of a drive given one limit (m).
pub const ZONE_STEP: f64 = 0.05;

/// The speed limits a plan meets on one map, for one vehicle.
#[derive(Debug, Clone)]
pub struct SpeedZones {
    map: MapHandle,
    footprint: Footprint,
    slip: Option<Arc<SlipCurve>>,
    top_speed: f64,
}

/// The limits one path meets, per segment.
#[derive(Debug, Clone, Default)]
pub(crate) struct PathCaps {
    /// Per segment: `(start, end, v_max)` pieces of a drive (segment-local arc length, m;
    /// m/s), only limited ones, in order; for a pivot, one piece `(0, 0, yaw rate max)`
    /// (rad/s) when limited.
    pub segments: Vec<Vec<(f64, f64, f64)>>,
}

impl PathCaps {
    /// The pieces of segment `k` (none for an unlimited or unknown segment).
    pub(crate) fn of(&self, k: usize) -> &[(f64, f64, f64)] {
        self.segments.get(k).map_or(&[], Vec::as_slice)
    }

    /// The yaw-rate cap of pivot segment `k` (rad/s), if limited.
    pub(crate) fn pivot_rate(&self, k: usize) -> Option<f64> {
        self.of(k).first().map(|&(_, _, rate)| rate)
    }
}

impl SpeedZones {
    /// The zones of `map`'s speed mask for a vehicle of `footprint`, side slip `slip` (body
    /// minus path heading per curvature, if the planner models it) and top speed
    /// `top_speed` (m/s). `None` when the map has no speed mask, or when its limits are in
    /// percent and `top_speed` is not a positive number (m/s limits do not need it).
    pub fn new(
        map: &MapHandle,
        footprint: &Footprint,
        slip: Option<Arc<SlipCurve>>,
        top_speed: f64,
    ) -> Option<Self> {
        let mask = map.grid().speed_mask()?;
        let known = top_speed.is_finite() && top_speed > 0.0;
        (known || mask.unit() == crate::map::SpeedUnit::MetresPerSecond).then(|| Self {
            map: map.clone(),
            footprint: footprint.clone(),
            slip,
            top_speed,
        })
    }

    /// The lowest limit (m/s) under the footprint at body pose `pose` grown by `margin` (m).
    pub fn limit_at(&self, pose: Pose2, margin: f64) -> Option<f64> {
        self.map
            .grid()
            .speed_limit_under(&self.footprint, pose, margin, self.top_speed)
    }

    /// The limits along `path`, segment by segment; stops with an error at `stop`'s deadline
    /// or cancel flag (checked every few hundred queries).
    pub(crate) fn caps(&self, path: &Path, stop: &Stop) -> Result<PathCaps, ProfileError> {
        let grid = self.map.grid();
        let step = ZONE_STEP.min(grid.resolution());
        let radius = self.footprint.circumscribed_radius();
        let slip_turn = self.slip.as_ref().map_or(0.0, |s| s.max_abs()) * radius;
        let mut queries = 0_usize;
        let mut segments = Vec::with_capacity(path.segments().len());
        for seg in path.segments() {
            segments.push(match seg.shape {
                Shape::Pivot { .. } => {
                    let disc = Footprint::new(2.0 * radius, 2.0 * radius).ok();
                    let limit = disc
                        .and_then(|d| grid.speed_limit_under(&d, seg.start, 0.0, self.top_speed));
                    limit.map_or_else(Vec::new, |v| vec![(0.0, 0.0, v / radius)])
                }
                Shape::Drive {
                    length,
                    curvature,
                    curvature_end,
                    ..
                } => {
                    let n = (length / step).ceil().max(1.0) as usize;
                    let piece = length / n as f64;
                    let corner = self
                        .footprint
                        .corner_speed_per_metre(curvature.abs().max(curvature_end.abs()));
                    let margin = 0.5 * piece * corner + slip_turn;
                    let mut pieces = Vec::new();
                    for i in 0..n {
                        queries += 1;
                        if queries.is_multiple_of(CHECK_EVERY) {
                            stop.check("timing")?;
                        }
                        let s = (i as f64 + 0.5) * piece;
                        if let Some(v) = self.limit_at(seg.pose_at(s), margin) {
                            pieces.push((i as f64 * piece, (i + 1) as f64 * piece, v));
                        }
                    }
                    pieces
                }
            });
        }
        Ok(PathCaps { segments })
    }
}
