//! Costmap-filter masks (Nav2's `nav2_msgs/CostmapFilterInfo`): a map_server YAML + image of
//! the same geometry as its map, whose cells forbid, price or slow the map's.
//!
//! The filter info may ride in the mask's YAML as extra keys: `filter_type` (0 keepout, 1
//! speed limit in percent of the vehicle's top speed, 2 speed limit in m/s), `base` and
//! `multiplier`. A mask cell's value is its occupancy on the Nav2 scale (occupied 100, free 0,
//! a scale / raw in-between cell its cost; unknown has none), and
//! `filter_space_value = base + multiplier * value`.
//!
//! - **Keepout** (type 0, the default of a keepout mask; `base` 0 and `multiplier` 1 by
//!   default, both finite and >= 0): a value of 100 or more makes the map's cell occupied, so
//!   the footprint is kept out of it like any obstacle; a value from 1 to 99 raises a free
//!   cell's cost to at least `floor(value)`, priced like the map's own cost layer; below 1
//!   nothing changes.
//! - **Speed** (type 1 or 2, which a speed mask must state; `base` 0 and `multiplier` 1 by
//!   default, any finite numbers): a cell of value 0 (or unknown) has no limit; any other
//!   limits the speed of a footprint touching it to the decoded value, which must be above 0
//!   (and at most 100 %), see [`super::speed`].
//!
//! A mask must have its map's size, resolution and origin: it is not resampled, so what a
//! mask cell covers is exactly what its map cell covers.
//!
//! Next to a map `NAME.yaml` (or `NAME.map`) in a served directory, `NAME.keepout.yaml` and
//! `NAME.speed.yaml` are the map's masks, applied whenever the map is loaded from the
//! directory.

use super::raster::{write_pgm_p5, write_png};
use super::ros::{load_named_image, read_ros_yaml, ImageFormat, RosFiles};
use super::speed::{SpeedMask, SpeedUnit};
use super::yaml::{Keys, Value};
use super::{load_map, Cell, LoadOptions, MapError, MapLimits, OccupancyGrid, MAX_COST};
use std::path::{Path, PathBuf};

/// The file-name suffix of a keepout mask beside its map: `NAME.keepout.yaml`.
pub const KEEPOUT_SUFFIX: &str = ".keepout.yaml";

/// The file-name suffix of a speed mask beside its map: `NAME.speed.yaml`.
pub const SPEED_SUFFIX: &str = ".speed.yaml";

/// The stem tails of mask files, which a maps directory does not serve as maps.
pub const MASK_STEM_TAILS: [&str; 2] = [".keepout", ".speed"];

/// Which filter a mask file is read as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MaskRole {
    /// A keepout mask (`--keepout`, `NAME.keepout.yaml`).
    Keepout,
    /// A speed-limit mask (`--speed-mask`, `NAME.speed.yaml`).
    Speed,
}

/// What a loaded mask does.
#[derive(Debug, Clone, PartialEq)]
pub enum MaskEffect {
    /// Keepout: `base + multiplier * value` occupies or prices cells.
    Keepout {
        /// `base` (>= 0).
        base: f64,
        /// `multiplier` (>= 0).
        multiplier: f64,
    },
    /// Speed limits over the mask's cells.
    Speed(SpeedMask),
}

/// A costmap-filter mask: its file, cells and effect.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterMask {
    /// The mask file (for messages).
    pub path: String,
    /// The mask's cells and costs.
    pub grid: OccupancyGrid,
    /// What it does to its map.
    pub effect: MaskEffect,
}

/// True for a file named like a mask (`*.keepout.yaml`, `*.speed.yaml`, or `.yml`), which a
/// maps directory does not serve as a map of its own.
pub fn is_mask_file(path: &Path) -> bool {
    path.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
        let n = n.to_ascii_lowercase();
        MASK_STEM_TAILS
            .iter()
            .any(|t| n.ends_with(&format!("{t}.yaml")) || n.ends_with(&format!("{t}.yml")))
    })
}

/// The keepout mask beside map file `map`: `<dir>/<stem>.keepout.yaml`.
pub fn keepout_beside(map: &Path) -> PathBuf {
    beside(map, KEEPOUT_SUFFIX)
}

/// The speed mask beside map file `map`: `<dir>/<stem>.speed.yaml`.
pub fn speed_beside(map: &Path) -> PathBuf {
    beside(map, SPEED_SUFFIX)
}

fn beside(map: &Path, suffix: &str) -> PathBuf {
    let stem = map.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    map.with_file_name(format!("{stem}{suffix}"))
}

/// The filter type the YAML states, read as `role`.
fn filter_type(keys: &Keys, role: MaskRole) -> Result<Option<SpeedUnit>, MapError> {
    let entry = keys.get("filter_type");
    let stated = match entry.map(|e| &e.value) {
        None => None,
        Some(Value::Int(t @ 0..=2)) => Some(*t),
        Some(other) => {
            return Err(keys.error(
                entry.map_or(1, |e| e.line),
                format!(
                    "filter_type {} is unknown: 0 is keepout, 1 a speed limit in percent, 2 a speed limit in m/s",
                    other.shown()
                ),
            ))
        }
    };
    let line = entry.map_or(keys.end_line, |e| e.line);
    match (role, stated) {
        (MaskRole::Keepout, None | Some(0)) => Ok(None),
        (MaskRole::Keepout, Some(t)) => Err(keys.error(
            line,
            format!("filter_type {t} is a speed-limit mask, not a keepout mask (give it as the speed mask)"),
        )),
        (MaskRole::Speed, Some(t @ 1..=2)) => Ok(SpeedUnit::from_filter_type(t)),
        (MaskRole::Speed, Some(_)) => Err(keys.error(
            line,
            "filter_type 0 is a keepout mask, not a speed mask (give it as the keepout mask)",
        )),
        (MaskRole::Speed, None) => Err(keys.error(
            line,
            "a speed mask must state filter_type: 1 (percent of top speed) or 2 (m/s)",
        )),
    }
}

/// `base` and `multiplier` (defaults 0 and 1), each finite and, when `non_negative`, >= 0.
fn base_multiplier(keys: &Keys, non_negative: bool) -> Result<(f64, f64), MapError> {
    let value = |key: &str, default: f64| -> Result<f64, MapError> {
        match keys.number(key)? {
            None => Ok(default),
            Some((_, v)) if v.is_finite() && (v >= 0.0 || !non_negative) => Ok(v),
            Some((line, v)) => {
                let need = if non_negative {
                    "a finite number >= 0"
                } else {
                    "a finite number"
                };
                Err(keys.error(line, format!("{key} {v:?} is invalid: it must be {need}")))
            }
        }
    };
    Ok((value("base", 0.0)?, value("multiplier", 1.0)?))
}

/// Each mask cell's value on the Nav2 scale: occupied 100, free its cost, unknown `None`.
pub fn mask_values(mask: &OccupancyGrid) -> Vec<Option<u8>> {
    let w = mask.width();
    (0..mask.cells().len())
        .map(|k| match mask.get(k % w, k / w) {
            Some(Cell::Occupied) => Some(100),
            Some(Cell::Free) => Some(mask.cost(k % w, k / w)),
            _ => None,
        })
        .collect()
}

/// Reads a mask as `role`: its YAML (with the filter keys) and image.
pub fn load_mask(path: &Path, role: MaskRole, limits: MapLimits) -> Result<FilterMask, MapError> {
    let run = || {
        let (meta, keys) = read_ros_yaml(path)?;
        let unit = filter_type(&keys, role)?;
        let (base, multiplier) = base_multiplier(&keys, unit.is_none())?;
        let grid = load_named_image(path, &keys, &meta, limits)?;
        let effect = match unit {
            None => MaskEffect::Keepout { base, multiplier },
            Some(unit) => {
                let values = mask_values(&grid)
                    .into_iter()
                    .map(Option::unwrap_or_default)
                    .collect();
                let mask = SpeedMask::new(unit, base, multiplier, values).map_err(|fault| {
                    let line = keys.get(fault.key).map_or(1, |e| e.line);
                    keys.error(line, fault.message)
                })?;
                MaskEffect::Speed(mask)
            }
        };
        Ok(FilterMask {
            path: path.display().to_string(),
            grid,
            effect,
        })
    };
    run().map_err(|e: MapError| e.in_file(path))
}

/// Reads a keepout mask ([`load_mask`] as [`MaskRole::Keepout`]).
pub fn load_keepout(path: &Path, limits: MapLimits) -> Result<FilterMask, MapError> {
    load_mask(path, MaskRole::Keepout, limits)
}

/// A [`MapError::MaskGeometry`] unless `mask` and `map` have one size, resolution and origin.
pub fn check_geometry(
    mask_name: &str,
    mask: &OccupancyGrid,
    map: &OccupancyGrid,
) -> Result<(), MapError> {
    let same = mask.width() == map.width()
        && mask.height() == map.height()
        && (mask.resolution() - map.resolution()).abs() <= 1e-9 * map.resolution()
        && (mask.origin().x - map.origin().x).abs() <= 1e-6 * map.resolution()
        && (mask.origin().y - map.origin().y).abs() <= 1e-6 * map.resolution();
    if same {
        return Ok(());
    }
    let shape = |g: &OccupancyGrid| {
        format!(
            "{} x {} cells of {} m from ({}, {}) m",
            g.width(),
            g.height(),
            g.resolution(),
            g.origin().x,
            g.origin().y
        )
    };
    Err(MapError::MaskGeometry {
        mask: mask_name.to_string(),
        mask_shape: shape(mask),
        map_shape: shape(map),
    })
}

/// `map` with keepout `values` (one per map cell, `None` unknown) applied through
/// `base + multiplier * value`: cells reaching 100 occupied, others of 1 to 99 at least that
/// cost.
pub fn apply_keepout(
    map: OccupancyGrid,
    values: &[Option<u8>],
    base: f64,
    multiplier: f64,
) -> Result<OccupancyGrid, MapError> {
    let (w, h) = (map.width(), map.height());
    if values.len() != w * h {
        return Err(MapError::CellCount {
            width: w,
            height: h,
            found: values.len(),
        });
    }
    let mut cells = map.cells().to_vec();
    let mut costs = map.costs().map_or_else(|| vec![0; w * h], <[u8]>::to_vec);
    for (k, value) in values.iter().enumerate() {
        let Some(value) = value else { continue };
        let v = base + multiplier * f64::from(*value);
        if v >= 100.0 {
            cells[k] = Cell::Occupied;
        } else if v >= 1.0 && cells[k] == Cell::Free {
            costs[k] = costs[k].max((v.floor() as u8).min(MAX_COST));
        }
    }
    let origin = crate::geometry::Pose2::new(map.origin().x, map.origin().y, 0.0);
    let limits = MapLimits {
        max_cells: MapLimits::default().max_cells.max(w * h),
    };
    let mut out = OccupancyGrid::new_with_limits(w, h, map.resolution(), origin, cells, limits)?
        .with_unknown_is_free(map.unknown_is_free())
        .with_costs(costs)?;
    out.set_speed_mask(map.speed_mask().cloned());
    Ok(out)
}

impl FilterMask {
    /// `map` with this mask applied (see the module notes). A mask of other geometry than
    /// `map` (size, resolution, origin) is a [`MapError::MaskGeometry`] naming the mask.
    pub fn apply(&self, map: OccupancyGrid) -> Result<OccupancyGrid, MapError> {
        check_geometry(&self.path, &self.grid, &map)?;
        match &self.effect {
            MaskEffect::Keepout { base, multiplier } => {
                apply_keepout(map, &mask_values(&self.grid), *base, *multiplier)
            }
            MaskEffect::Speed(mask) => map.with_speed_mask(mask.clone()),
        }
    }
}

/// The mask files to apply to a map.
#[derive(Debug, Clone, Copy, Default)]
pub struct MaskFiles<'a> {
    /// A keepout mask.
    pub keepout: Option<&'a Path>,
    /// A speed mask.
    pub speed: Option<&'a Path>,
}

/// [`load_map`], then the masks given applied (keepout first).
pub fn load_map_with_masks(
    path: &Path,
    masks: MaskFiles<'_>,
    options: &LoadOptions,
) -> Result<OccupancyGrid, MapError> {
    let mut grid = load_map(path, options)?;
    if let Some(p) = masks.keepout {
        grid = load_mask(p, MaskRole::Keepout, options.limits)?.apply(grid)?;
    }
    if let Some(p) = masks.speed {
        grid = load_mask(p, MaskRole::Speed, options.limits)?.apply(grid)?;
    }
    Ok(grid)
}

/// [`load_map`], then the masks beside the map file ([`keepout_beside`], [`speed_beside`])
/// applied if they exist: how a maps directory loads its maps.
pub fn load_map_in_dir(path: &Path, options: &LoadOptions) -> Result<OccupancyGrid, MapError> {
    let (keepout, speed) = (keepout_beside(path), speed_beside(path));
    let masks = MaskFiles {
        keepout: keepout.is_file().then_some(keepout.as_path()),
        speed: speed.is_file().then_some(speed.as_path()),
    };
    load_map_with_masks(path, masks, options)
}

/// The speed mask of `grid`, if it has one, as map_server files a speed filter reads
/// unchanged: `mode: raw` (pixel value = mask value, 0 to 100), thresholds 0 / 1, and the
/// filter keys `filter_type`, `base`, `multiplier`; the YAML names the image `image_name`.
/// Reading them back as a speed mask gives the same mask.
pub fn encode_speed_mask(
    grid: &OccupancyGrid,
    image_name: &str,
    format: ImageFormat,
) -> Result<Option<RosFiles>, MapError> {
    let Some(mask) = grid.speed_mask() else {
        return Ok(None);
    };
    let (w, h) = (grid.width(), grid.height());
    let values = mask.values();
    let pixels: Vec<u8> = (0..h)
        .rev()
        .flat_map(|j| values[j * w..(j + 1) * w].iter().copied())
        .collect();
    let o = grid.origin();
    let yaml = format!(
        "image: {}\nresolution: {}\norigin: [{:?}, {:?}, 0.0]\nnegate: 0\noccupied_thresh: 1.0\nfree_thresh: 0.0\nmode: raw\nfilter_type: {}\nbase: {:?}\nmultiplier: {:?}\n",
        super::ros::yaml_string(image_name),
        grid.resolution(),
        o.x,
        o.y,
        mask.unit().filter_type(),
        mask.base(),
        mask.multiplier(),
    );
    let image = match format {
        ImageFormat::Pgm => write_pgm_p5(w, h, 255, &pixels),
        ImageFormat::Png => write_png(w, h, false, &pixels)?,
    };
    Ok(Some(RosFiles { yaml, image }))
}
