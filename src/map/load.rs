//! One entry point for every supported file format, chosen by extension.

use super::movingai::{load_movingai_map, DEFAULT_MOVINGAI_RESOLUTION};
use super::ros::{load_image, load_ros_yaml};
use super::{MapError, MapLimits, OccupancyGrid};
use std::path::Path;

/// The default resolution for an image given without YAML (m/cell), as in the Nav2 maps.
pub(crate) const DEFAULT_PGM_RESOLUTION: f64 = 0.05;

/// How to load a map. The default: format-specific resolutions, unknown is blocked,
/// [`MapLimits::default`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LoadOptions {
    /// Resolution (m/cell) for formats that carry none (`.map`, a bare image); `None` uses
    /// 0.1 m for MovingAI and 0.05 m for an image. Ignored for ROS YAML, which states its own.
    pub resolution: Option<f64>,
    /// Treat unknown cells as free (default: blocked).
    pub unknown_is_free: bool,
    /// Size limits checked before allocating.
    pub limits: MapLimits,
}

/// Loads a map by extension: `.yaml` / `.yml` ROS map_server, `.pgm` / `.png` / `.bmp` bare
/// image with map_server defaults (origin 0, `negate: 0`, thresholds 0.65 / 0.196), `.map` MovingAI.
pub fn load_map(path: impl AsRef<Path>, options: &LoadOptions) -> Result<OccupancyGrid, MapError> {
    let path = path.as_ref();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let grid = load_by_extension(path, &ext, options).map_err(|e| e.in_file(path))?;
    Ok(grid.with_unknown_is_free(options.unknown_is_free))
}

fn load_by_extension(
    path: &Path,
    ext: &str,
    options: &LoadOptions,
) -> Result<OccupancyGrid, MapError> {
    Ok(match ext {
        "yaml" | "yml" => load_ros_yaml(path, options.limits)?,
        "pgm" | "png" | "bmp" => load_image(
            path,
            options.resolution.unwrap_or(DEFAULT_PGM_RESOLUTION),
            options.limits,
        )?,
        "map" => load_movingai_map(
            path,
            options.resolution.unwrap_or(DEFAULT_MOVINGAI_RESOLUTION),
            options.limits,
        )?,
        _ => {
            return Err(MapError::UnknownFormat {
                path: path.display().to_string(),
            })
        }
    })
}
