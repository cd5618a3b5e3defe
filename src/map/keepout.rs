//! Keepout masks (Nav2 costmap filters): a map_server YAML + image of the same geometry as
//! its map, whose cells forbid or price the map's.
//!
//! The filter info of Nav2's `nav2_msgs/CostmapFilterInfo` may ride in the mask's YAML as
//! extra keys: `filter_type` (0 keepout, the default; 1 and 2, the speed-limit filters, are
//! refused as not supported yet), `base` (default 0) and `multiplier` (default 1), both
//! finite and >= 0. A mask cell's value is its occupancy on the Nav2 scale (occupied 100,
//! free 0, a scale / raw in-between cell its cost; unknown has none and changes nothing);
//! `filter_space_value = base + multiplier * value`. A value of 100 or more makes the map's
//! cell occupied, so the footprint is kept out of it like any obstacle; a value from 1 to
//! 99 raises a free cell's cost to at least `floor(value)`, priced like the map's own cost
//! layer; below 1 nothing changes.
//!
//! Next to a map `NAME.yaml` (or `NAME.map`) in a served directory, `NAME.keepout.yaml` is
//! the map's mask, applied whenever the map is loaded from the directory.

use super::ros::{load_named_image, read_ros_yaml};
use super::yaml::{Keys, Value};
use super::{load_map, Cell, LoadOptions, MapError, MapLimits, OccupancyGrid, MAX_COST};
use std::path::{Path, PathBuf};

/// The file-name suffix of a keepout mask beside its map: `NAME.keepout.yaml`.
pub const KEEPOUT_SUFFIX: &str = ".keepout.yaml";

/// A keepout mask: its cells and filter info.
#[derive(Debug, Clone, PartialEq)]
pub struct KeepoutMask {
    /// The mask file (for messages).
    pub path: String,
    /// The mask's cells and costs.
    pub grid: OccupancyGrid,
    /// `base` of `filter_space_value = base + multiplier * value`.
    pub base: f64,
    /// `multiplier` of `filter_space_value = base + multiplier * value`.
    pub multiplier: f64,
}

/// True for a file named like a keepout mask (`*.keepout.yaml` / `*.keepout.yml`), which a
/// maps directory does not serve as a map of its own.
pub fn is_keepout_file(path: &Path) -> bool {
    path.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
        let n = n.to_ascii_lowercase();
        n.ends_with(KEEPOUT_SUFFIX) || n.ends_with(".keepout.yml")
    })
}

/// The mask beside map file `map`: `<dir>/<stem>.keepout.yaml`.
pub fn keepout_beside(map: &Path) -> PathBuf {
    let stem = map.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
    map.with_file_name(format!("{stem}{KEEPOUT_SUFFIX}"))
}

fn filter_info(keys: &Keys) -> Result<(f64, f64), MapError> {
    if let Some(e) = keys.get("filter_type") {
        match e.value {
            Value::Int(0) => {}
            Value::Int(t @ (1 | 2)) => {
                return Err(keys.error(
                    e.line,
                    format!(
                        "filter_type {t} (a speed-limit mask) is not supported yet: only 0 (keepout) is"
                    ),
                ))
            }
            _ => {
                return Err(keys.error(
                    e.line,
                    format!(
                        "filter_type {} is unknown: 0 is keepout (1 and 2, speed limits, are not supported yet)",
                        e.value.shown()
                    ),
                ))
            }
        }
    }
    let value = |key: &str, default: f64| -> Result<f64, MapError> {
        match keys.number(key)? {
            None => Ok(default),
            Some((_, v)) if v.is_finite() && v >= 0.0 => Ok(v),
            Some((line, v)) => Err(keys.error(
                line,
                format!("{key} {v:?} is invalid: it must be a finite number >= 0"),
            )),
        }
    };
    Ok((value("base", 0.0)?, value("multiplier", 1.0)?))
}

/// Reads a keepout mask: its YAML (with the filter keys) and image.
pub fn load_keepout(path: &Path, limits: MapLimits) -> Result<KeepoutMask, MapError> {
    let run = || {
        let (meta, keys) = read_ros_yaml(path)?;
        let (base, multiplier) = filter_info(&keys)?;
        let grid = load_named_image(path, &keys, &meta, limits)?;
        Ok(KeepoutMask {
            path: path.display().to_string(),
            grid,
            base,
            multiplier,
        })
    };
    run().map_err(|e: MapError| e.in_file(path))
}

impl KeepoutMask {
    /// `map` with this mask applied: cells whose filter value reaches 100 occupied, others
    /// of 1 to 99 at least that cost. A mask of other geometry than `map` (size, resolution,
    /// origin) is a [`MapError::MaskGeometry`] naming the mask.
    pub fn apply(&self, map: OccupancyGrid) -> Result<OccupancyGrid, MapError> {
        let m = &self.grid;
        let same = m.width() == map.width()
            && m.height() == map.height()
            && (m.resolution() - map.resolution()).abs() <= 1e-9 * map.resolution()
            && (m.origin().x - map.origin().x).abs() <= 1e-6 * map.resolution()
            && (m.origin().y - map.origin().y).abs() <= 1e-6 * map.resolution();
        if !same {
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
            return Err(MapError::MaskGeometry {
                mask: self.path.clone(),
                mask_shape: shape(m),
                map_shape: shape(&map),
            });
        }
        let (w, h) = (map.width(), map.height());
        let mut cells = map.cells().to_vec();
        let mut costs = map.costs().map_or_else(|| vec![0; w * h], <[u8]>::to_vec);
        for j in 0..h {
            for i in 0..w {
                let value = match m.get(i, j) {
                    Some(Cell::Occupied) => 100.0,
                    Some(Cell::Free) => f64::from(m.cost(i, j)),
                    _ => continue,
                };
                let v = self.base + self.multiplier * value;
                let k = j * w + i;
                if v >= 100.0 {
                    cells[k] = Cell::Occupied;
                } else if v >= 1.0 && cells[k] == Cell::Free {
                    costs[k] = costs[k].max((v.floor() as u8).min(MAX_COST));
                }
            }
        }
        let origin = crate::geometry::Pose2::new(map.origin().x, map.origin().y, 0.0);
        let limits = MapLimits {
            max_cells: MapLimits::default().max_cells.max(w * h),
        };
        OccupancyGrid::new_with_limits(w, h, map.resolution(), origin, cells, limits)?
            .with_unknown_is_free(map.unknown_is_free())
            .with_costs(costs)
    }
}

/// [`load_map`], then the mask `keepout` applied when given.
pub fn load_map_with_keepout(
    path: &Path,
    keepout: Option<&Path>,
    options: &LoadOptions,
) -> Result<OccupancyGrid, MapError> {
    let grid = load_map(path, options)?;
    match keepout {
        Some(mask) => load_keepout(mask, options.limits)?.apply(grid),
        None => Ok(grid),
    }
}

/// [`load_map`], then the mask beside the map file ([`keepout_beside`]) applied if there is
/// one: how a maps directory loads its maps.
pub fn load_map_in_dir(path: &Path, options: &LoadOptions) -> Result<OccupancyGrid, MapError> {
    let mask = keepout_beside(path);
    load_map_with_keepout(path, mask.is_file().then_some(mask.as_path()), options)
}
