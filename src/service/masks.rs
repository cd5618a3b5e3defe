//! Costmap-filter masks in messages: a grid's speed mask both ways, and the keepout mask
//! a `Maps.Put` merges into its grid. Violations name the field.

use super::proto;
use super::status::FieldViolation;
use crate::map::filters::apply_keepout;
use crate::map::{OccupancyGrid, SpeedMask, SpeedUnit};

/// A speed mask as a message.
pub(crate) fn speed_mask_msg(m: &SpeedMask) -> proto::SpeedMask {
    proto::SpeedMask {
        filter_type: u32::from(m.unit().filter_type()),
        base: m.base(),
        multiplier: Some(m.multiplier()),
        values: m.values().to_vec(),
    }
}

/// `grid` with the speed mask `msg` (at `field`), if given.
pub(crate) fn with_speed_mask(
    grid: OccupancyGrid,
    msg: Option<&proto::SpeedMask>,
    field: &str,
) -> Result<OccupancyGrid, FieldViolation> {
    let Some(m) = msg else {
        return Ok(grid);
    };
    let Some(unit) = SpeedUnit::from_filter_type(i64::from(m.filter_type)) else {
        return Err(FieldViolation::new(
            format!("{field}.filter_type"),
            format!(
                "is {}; a speed mask is 1 (percent of top speed) or 2 (m/s)",
                m.filter_type
            ),
        ));
    };
    check_len(&grid, m.values.len(), &format!("{field}.values"))?;
    let mask = SpeedMask::new(unit, m.base, m.multiplier.unwrap_or(1.0), m.values.clone())
        .map_err(|fault| FieldViolation::new(format!("{field}.{}", fault.key), fault.message))?;
    grid.with_speed_mask(mask)
        .map_err(|e| FieldViolation::new(field.to_string(), e.to_string()))
}

/// `grid` with the keepout mask `msg` (at `field`) merged in, if given.
pub(crate) fn with_keepout(
    grid: OccupancyGrid,
    msg: Option<&proto::KeepoutMask>,
    field: &str,
) -> Result<OccupancyGrid, FieldViolation> {
    let Some(m) = msg else {
        return Ok(grid);
    };
    let multiplier = m.multiplier.unwrap_or(1.0);
    for (key, v) in [("base", m.base), ("multiplier", multiplier)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(FieldViolation::new(
                format!("{field}.{key}"),
                format!("is {v}; it must be a finite number >= 0"),
            ));
        }
    }
    check_len(&grid, m.values.len(), &format!("{field}.values"))?;
    let mut values = Vec::with_capacity(m.values.len());
    for (i, &b) in m.values.iter().enumerate() {
        values.push(match b {
            0..=100 => Some(b),
            255 => None,
            _ => {
                return Err(FieldViolation::new(
                    format!("{field}.values"),
                    format!("byte {i} is {b}; values are 0 to 100, or 255 for unknown"),
                ))
            }
        });
    }
    apply_keepout(grid, &values, m.base, multiplier)
        .map_err(|e| FieldViolation::new(field.to_string(), e.to_string()))
}

fn check_len(grid: &OccupancyGrid, found: usize, field: &str) -> Result<(), FieldViolation> {
    let (w, h) = (grid.width(), grid.height());
    if found == w * h {
        return Ok(());
    }
    Err(FieldViolation::new(
        field.to_string(),
        format!(
            "has {found} bytes; the grid's width x height = {w} x {h} needs {}",
            w * h
        ),
    ))
}
