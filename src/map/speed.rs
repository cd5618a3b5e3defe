//! Speed limits per cell: Nav2's speed filter (`nav2_msgs/CostmapFilterInfo` types 1 and 2)
//! held with its map.
//!
//! A [`SpeedMask`] keeps the mask as Nav2 reads it: one value per map cell (0 to 100 on the
//! occupancy scale, 0 and unknown meaning "no limit"), `base`, `multiplier` and the unit. A
//! cell of value `m > 0` limits the speed to `base + multiplier * m`, in percent of the
//! vehicle's top speed (type 1) or in m/s (type 2). Keeping the mask rather than decoded
//! limits lets a map be written back exactly and resolved for any vehicle.
//!
//! [`OccupancyGrid::speed_limit_under`] is the one query: the lowest limit of any cell a
//! footprint (grown by a margin) touches, in m/s.

use super::{Footprint, MapError, OccupancyGrid};
use crate::geometry::{Point2, Pose2};

/// The largest mask value (Nav2's occupancy scale).
pub const MAX_MASK_VALUE: u8 = 100;

/// What a speed mask's decoded values are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SpeedUnit {
    /// Percent of the vehicle's top speed (Nav2 filter type 1).
    Percent,
    /// Metres per second (Nav2 filter type 2).
    MetresPerSecond,
}

impl SpeedUnit {
    /// Nav2's `filter_type` of this unit: 1 percent, 2 m/s.
    pub fn filter_type(self) -> u8 {
        match self {
            SpeedUnit::Percent => 1,
            SpeedUnit::MetresPerSecond => 2,
        }
    }

    /// The unit of Nav2 `filter_type` 1 or 2.
    pub fn from_filter_type(filter_type: i64) -> Option<Self> {
        match filter_type {
            1 => Some(SpeedUnit::Percent),
            2 => Some(SpeedUnit::MetresPerSecond),
            _ => None,
        }
    }

    /// The unit's symbol: `%` or `m/s`.
    pub fn symbol(self) -> &'static str {
        match self {
            SpeedUnit::Percent => "%",
            SpeedUnit::MetresPerSecond => "m/s",
        }
    }
}

/// Why a speed mask's numbers are refused: the key at fault and a sentence.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedMaskFault {
    /// `base`, `multiplier` or `values`.
    pub key: &'static str,
    /// What is wrong.
    pub message: String,
}

/// A speed-limit mask over a map's cells.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedMask {
    unit: SpeedUnit,
    base: f64,
    multiplier: f64,
    values: Vec<u8>,
}

impl SpeedMask {
    /// A mask of `values` (one per cell, bottom row first, 0..=100; 0 no limit) decoded as
    /// `base + multiplier * value` in `unit`. Every value present must decode to a limit
    /// above 0 (a zone no robot may enter is a keepout) and, in percent, at most 100.
    pub fn new(
        unit: SpeedUnit,
        base: f64,
        multiplier: f64,
        values: Vec<u8>,
    ) -> Result<Self, SpeedMaskFault> {
        for (key, v) in [("base", base), ("multiplier", multiplier)] {
            if !v.is_finite() {
                return Err(SpeedMaskFault {
                    key,
                    message: format!("{key} {v:?} is invalid: it must be a finite number"),
                });
            }
        }
        let mut present = [false; MAX_MASK_VALUE as usize + 1];
        for (index, &v) in values.iter().enumerate() {
            let Some(seen) = present.get_mut(usize::from(v)) else {
                return Err(SpeedMaskFault {
                    key: "values",
                    message: format!(
                        "mask value {v} at cell {index} is invalid: values are 0 to {MAX_MASK_VALUE}"
                    ),
                });
            };
            *seen = true;
        }
        let mask = Self {
            unit,
            base,
            multiplier,
            values,
        };
        for v in (1..=MAX_MASK_VALUE).filter(|&v| present[usize::from(v)]) {
            let limit = mask.decode(v);
            let key = if multiplier == 0.0 {
                "base"
            } else {
                "multiplier"
            };
            let unit = unit.symbol();
            if limit <= 0.0 {
                return Err(SpeedMaskFault {
                    key,
                    message: format!(
                        "base {base} + multiplier {multiplier} x mask value {v} is a limit of {limit} {unit}: a speed limit must be above 0 (keep robots out with a keepout mask)"
                    ),
                });
            }
            if unit == "%" && limit > 100.0 {
                return Err(SpeedMaskFault {
                    key,
                    message: format!(
                        "base {base} + multiplier {multiplier} x mask value {v} is a limit of {limit} %: a percentage limit must be at most 100"
                    ),
                });
            }
        }
        Ok(mask)
    }

    /// The unit of the decoded limits.
    pub fn unit(&self) -> SpeedUnit {
        self.unit
    }

    /// `base` of `base + multiplier * value`.
    pub fn base(&self) -> f64 {
        self.base
    }

    /// `multiplier` of `base + multiplier * value`.
    pub fn multiplier(&self) -> f64 {
        self.multiplier
    }

    /// The mask values, bottom row first (0 no limit).
    pub fn values(&self) -> &[u8] {
        &self.values
    }

    /// Number of cells with a limit.
    pub fn limited_cells(&self) -> usize {
        self.values.iter().filter(|&&v| v > 0).count()
    }

    /// `base + multiplier * value`, in the mask's unit.
    fn decode(&self, value: u8) -> f64 {
        self.base + self.multiplier * f64::from(value)
    }

    /// The limit of cell index `k` in m/s for a vehicle whose top speed is `top_speed` (m/s);
    /// `None` for no limit.
    pub fn limit_mps(&self, k: usize, top_speed: f64) -> Option<f64> {
        match self.values.get(k) {
            Some(&v) if v > 0 => Some(match self.unit {
                SpeedUnit::Percent => 0.01 * self.decode(v) * top_speed,
                SpeedUnit::MetresPerSecond => self.decode(v),
            }),
            _ => None,
        }
    }

    /// The same mask over cells split `factor x factor` (see [`OccupancyGrid::upsampled`]).
    pub(crate) fn split(&self, width: usize, factor: usize, (w, h): (usize, usize)) -> Self {
        let mut values = Vec::with_capacity(w * h);
        for j in 0..h {
            let row = &self.values[(j / factor) * width..(j / factor + 1) * width];
            values.extend((0..w).map(|i| row[i / factor]));
        }
        Self {
            values,
            unit: self.unit,
            base: self.base,
            multiplier: self.multiplier,
        }
    }
}

impl OccupancyGrid {
    /// The lowest speed limit (m/s) of any cell the footprint at `pose`, grown by `margin` (m)
    /// on every side, touches, for a vehicle of top speed `top_speed` (m/s); `None` where no
    /// touched cell is limited (or the grid has no speed mask). A cell counts as touched when
    /// its centre lies within the grown rectangle plus half a cell diagonal, so the answer is
    /// conservative by at most that much.
    pub fn speed_limit_under(
        &self,
        footprint: &Footprint,
        pose: Pose2,
        margin: f64,
        top_speed: f64,
    ) -> Option<f64> {
        let mask = self.speed_mask()?;
        let grow = margin.max(0.0) + std::f64::consts::FRAC_1_SQRT_2 * self.resolution();
        let corners = footprint.corners(pose);
        let (mut lo, mut hi) = (
            Point2::new(f64::INFINITY, f64::INFINITY),
            Point2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for c in corners {
            lo = Point2::new(lo.x.min(c.x - grow), lo.y.min(c.y - grow));
            hi = Point2::new(hi.x.max(c.x + grow), hi.y.max(c.y + grow));
        }
        if !(lo.x.is_finite() && lo.y.is_finite() && hi.x.is_finite() && hi.y.is_finite()) {
            return None;
        }
        let (i0, j0) = self.cell_of(lo);
        let (i1, j1) = self.cell_of(hi);
        let clamp_i = |i: i64| i.clamp(0, self.width() as i64 - 1) as usize;
        let clamp_j = |j: i64| j.clamp(0, self.height() as i64 - 1) as usize;
        if i1 < 0 || j1 < 0 || i0 >= self.width() as i64 || j0 >= self.height() as i64 {
            return None;
        }
        let mut lowest: Option<f64> = None;
        for j in clamp_j(j0)..=clamp_j(j1) {
            for i in clamp_i(i0)..=clamp_i(i1) {
                let k = j * self.width() + i;
                let Some(limit) = mask.limit_mps(k, top_speed) else {
                    continue;
                };
                if lowest.is_some_and(|l| l <= limit) {
                    continue;
                }
                let centre = self.cell_centre(i as i64, j as i64);
                if footprint.contains(pose, centre, grow) {
                    lowest = Some(limit);
                }
            }
        }
        lowest
    }

    /// The same grid with speed mask `mask` (one value per cell); a mask without limits is
    /// not kept.
    pub fn with_speed_mask(mut self, mask: SpeedMask) -> Result<Self, MapError> {
        if mask.values.len() != self.cells().len() {
            return Err(MapError::CellCount {
                width: self.width(),
                height: self.height(),
                found: mask.values.len(),
            });
        }
        self.set_speed_mask((mask.limited_cells() > 0).then_some(mask));
        Ok(self)
    }
}
