//! ROS `map_server` maps: a flat YAML file naming a PGM image, read and written.
//!
//! Pixel semantics follow map_server: `p = (maxval - v) / maxval` (or `v / maxval` when
//! `negate: 1`); occupied if `p > occupied_thresh`, free if `p < free_thresh`, else unknown.
//! `mode: trinary` and `mode: scale` both give three states here (this grid has no cost
//! values; scale's in-between values become unknown). `mode: raw` reads the pixel as an
//! occupancy percentage: `v == 255` unknown, `v <= 100 * free_thresh` free,
//! `v >= 100 * occupied_thresh` occupied, else unknown.
//!
//! Only axis-aligned maps are supported: an `origin` yaw other than 0 is a line-numbered
//! error rather than obstacles silently put in the wrong place. Image row 0 is the map's top.
//!
//! **Advanced API**: the format's parts (YAML, image decoding, writing) for tools and tests; load a
//! map with [`crate::load_map`].

use super::pgm::{parse_pgm_raster, write_pgm_p5, GreyImage, PgmRaster, Pixels};
use super::text::{quote, require_text};
use super::{
    Cell, MapError, MapLimits, OccupancyGrid, MAX_COORDINATE, MAX_RESOLUTION, MIN_RESOLUTION,
};
use crate::geometry::Pose2;
use std::path::{Path, PathBuf};

/// How pixel values become cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RosMode {
    /// Three states by threshold (map_server's default).
    Trinary,
    /// Thresholded like trinary; intermediate values are unknown.
    Scale,
    /// Pixel values are occupancy percentages.
    Raw,
}

/// The contents of a map_server YAML file.
#[derive(Debug, Clone, PartialEq)]
pub struct RosMapMeta {
    /// Image path, relative to the YAML file's directory unless absolute.
    pub image: String,
    /// Cell side (m).
    pub resolution: f64,
    /// World pose of the lower-left pixel's lower-left corner (m, m, rad).
    pub origin: Pose2,
    /// True when white means occupied (`negate: 1`).
    pub negate: bool,
    /// Occupancy probability above which a pixel is occupied (0..=1).
    pub occupied_thresh: f64,
    /// Occupancy probability below which a pixel is free (0..=1).
    pub free_thresh: f64,
    /// Pixel interpretation.
    pub mode: RosMode,
}

impl RosMapMeta {
    /// map_server's conventional values for an image given without YAML:
    /// origin 0, `negate: 0`, thresholds 0.65 / 0.196, trinary.
    pub fn defaults(image: &str, resolution: f64) -> Self {
        Self {
            image: image.to_string(),
            resolution,
            origin: Pose2::default(),
            negate: false,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: RosMode::Trinary,
        }
    }

    fn validate(&self) -> Result<(), MapError> {
        OccupancyGrid::validate_geometry(self.resolution, self.origin)?;
        let (o, f) = (self.occupied_thresh, self.free_thresh);
        if !(o.is_finite() && f.is_finite() && 0.0 <= f && f < o && o <= 1.0) {
            return Err(MapError::Thresholds {
                occupied: o,
                free: f,
            });
        }
        Ok(())
    }

    /// The cell a pixel value becomes under these settings.
    pub fn classify(&self, value: u16, maxval: u16) -> Cell {
        if self.mode == RosMode::Raw {
            let v = value as f64;
            return if value == 255 {
                Cell::Unknown
            } else if v >= 100.0 * self.occupied_thresh {
                Cell::Occupied
            } else if v <= 100.0 * self.free_thresh {
                Cell::Free
            } else {
                Cell::Unknown
            };
        }
        let m = maxval as f64;
        let p = if self.negate {
            value as f64 / m
        } else {
            (m - value as f64) / m
        };
        if p > self.occupied_thresh {
            Cell::Occupied
        } else if p < self.free_thresh {
            Cell::Free
        } else {
            Cell::Unknown
        }
    }
}

/// Parses map_server YAML text (flat `key: value` lines, `origin: [x, y, yaw]`, `#` comments).
/// Unknown keys are ignored, as map_server does; duplicate keys are errors.
pub fn parse_ros_yaml(text: &str, path: &str) -> Result<RosMapMeta, MapError> {
    let mut image = None;
    let mut resolution = None;
    let mut origin = None;
    let mut negate = None;
    let mut occupied = None;
    let mut free = None;
    let mut mode = None;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let content = strip_comment(raw).trim();
        if content.is_empty() || content == "---" {
            continue;
        }
        let Some((key, value)) = content.split_once(':') else {
            return Err(MapError::parse(
                path,
                line,
                format!("expected `key: value`, found {}", quote(content)),
            ));
        };
        let (key, value) = (key.trim(), unquote(value.trim()));
        let number = |name: &str| -> Result<f64, MapError> {
            value.parse::<f64>().map_err(|_| {
                MapError::parse(
                    path,
                    line,
                    format!("{name} {} is not a number", quote(value)),
                )
            })
        };
        let dup = |set: bool| -> Result<(), MapError> {
            if set {
                Err(MapError::parse(
                    path,
                    line,
                    format!("key `{key}` appears twice"),
                ))
            } else {
                Ok(())
            }
        };
        match key {
            "image" => {
                dup(image.is_some())?;
                if value.is_empty() {
                    return Err(MapError::parse(path, line, "image is empty"));
                }
                image = Some(value.to_string());
            }
            "resolution" => {
                dup(resolution.is_some())?;
                let r = number("resolution")?;
                if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&r) {
                    return Err(MapError::parse(
                        path,
                        line,
                        format!(
                            "resolution {r:?} m/cell is invalid: it must be a number from \
                             {MIN_RESOLUTION} to {MAX_RESOLUTION} m/cell"
                        ),
                    ));
                }
                resolution = Some(r);
            }
            "origin" => {
                dup(origin.is_some())?;
                origin = Some(parse_origin(value, path, line)?);
            }
            "negate" => {
                dup(negate.is_some())?;
                negate = Some(match value {
                    "0" | "false" => false,
                    "1" | "true" => true,
                    _ => {
                        return Err(MapError::parse(
                            path,
                            line,
                            format!("negate {} must be 0 or 1", quote(value)),
                        ))
                    }
                });
            }
            "occupied_thresh" => {
                dup(occupied.is_some())?;
                occupied = Some(number("occupied_thresh")?);
            }
            "free_thresh" => {
                dup(free.is_some())?;
                free = Some(number("free_thresh")?);
            }
            "mode" => {
                dup(mode.is_some())?;
                mode = Some(match value {
                    "trinary" => RosMode::Trinary,
                    "scale" => RosMode::Scale,
                    "raw" => RosMode::Raw,
                    _ => {
                        return Err(MapError::parse(
                            path,
                            line,
                            format!("mode {} must be trinary, scale or raw", quote(value)),
                        ))
                    }
                });
            }
            _ => {}
        }
    }
    let end = text.lines().count().max(1);
    let missing =
        |key: &str| MapError::parse(path, end, format!("required key `{key}` is missing"));
    let meta = RosMapMeta {
        image: image.ok_or_else(|| missing("image"))?,
        resolution: resolution.ok_or_else(|| missing("resolution"))?,
        origin: origin.ok_or_else(|| missing("origin"))?,
        negate: negate.unwrap_or(false),
        occupied_thresh: occupied.ok_or_else(|| missing("occupied_thresh"))?,
        free_thresh: free.ok_or_else(|| missing("free_thresh"))?,
        mode: mode.unwrap_or(RosMode::Trinary),
    };
    meta.validate()?;
    Ok(meta)
}

/// The 1-based line on which `key:` is set (1 if it is not found).
fn key_line(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| {
            strip_comment(l)
                .split_once(':')
                .is_some_and(|(k, _)| k.trim() == key)
        })
        .map_or(1, |k| k + 1)
}

fn strip_comment(line: &str) -> &str {
    match line.find('#') {
        Some(k) => &line[..k],
        None => line,
    }
}

fn unquote(s: &str) -> &str {
    let b = s.as_bytes();
    if b.len() >= 2 && (b[0] == b'"' || b[0] == b'\'') && b[b.len() - 1] == b[0] {
        &s[1..s.len() - 1]
    } else {
        s
    }
}

fn parse_origin(value: &str, path: &str, line: usize) -> Result<Pose2, MapError> {
    let inner = value
        .strip_prefix('[')
        .and_then(|v| v.strip_suffix(']'))
        .ok_or_else(|| {
            MapError::parse(
                path,
                line,
                format!("origin {} must look like [x, y, yaw]", quote(value)),
            )
        })?;
    let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(MapError::parse(
            path,
            line,
            format!("origin needs 3 numbers [x, y, yaw], found {}", parts.len()),
        ));
    }
    let mut v = [0.0; 3];
    for (slot, part) in v.iter_mut().zip(&parts) {
        *slot = part
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| {
                MapError::parse(
                    path,
                    line,
                    format!("origin component {} is not a finite number", quote(part)),
                )
            })?;
    }
    for (name, value) in [("x", v[0]), ("y", v[1])] {
        if value.abs() > MAX_COORDINATE {
            return Err(MapError::parse(
                path,
                line,
                format!(
                    "origin {name} = {value:?} m is out of range: it must lie within \
                     ±{MAX_COORDINATE} m"
                ),
            ));
        }
    }
    if v[2] != 0.0 {
        return Err(MapError::parse(
            path,
            line,
            format!(
                "origin yaw {:?} rad is not supported: only axis-aligned maps (yaw 0) are",
                v[2]
            ),
        ));
    }
    Ok(Pose2::new(v[0], v[1], v[2]))
}

/// Turns an image (top row first) into a grid (bottom row first) under `meta`. An image
/// whose pixel count is not `width * height` is a [`MapError::CellCount`].
pub fn grid_from_image(
    image: &GreyImage,
    meta: &RosMapMeta,
    limits: MapLimits,
) -> Result<OccupancyGrid, MapError> {
    if Some(image.pixels.len()) != image.width.checked_mul(image.height) {
        return Err(MapError::CellCount {
            width: image.width,
            height: image.height,
            found: image.pixels.len(),
        });
    }
    let raster = PgmRaster {
        width: image.width,
        height: image.height,
        maxval: image.maxval,
        pixels: Pixels::Values((&image.pixels[..]).into()),
    };
    grid_from_raster(&raster, meta, limits)
}

/// Builds the grid straight from the raster: one byte per cell is allocated, rows are
/// written bottom-up as they are classified.
fn grid_from_raster(
    raster: &PgmRaster<'_>,
    meta: &RosMapMeta,
    limits: MapLimits,
) -> Result<OccupancyGrid, MapError> {
    meta.validate()?;
    let (w, h) = (raster.width, raster.height);
    let n = limits.check(w, h)?;
    let mut cells = vec![Cell::Unknown; n];
    let mut rows = cells.chunks_exact_mut(w).rev();
    raster.for_each_row(
        |v| meta.classify(v, raster.maxval),
        |row| {
            if let Some(out) = rows.next() {
                for (o, c) in out.iter_mut().zip(row) {
                    *o = c;
                }
            }
        },
    );
    OccupancyGrid::new_with_limits(w, h, meta.resolution, meta.origin, cells, limits)
}

fn read(path: &Path) -> Result<Vec<u8>, MapError> {
    std::fs::read(path).map_err(|e| MapError::io(path, &e))
}

/// Loads a map_server YAML file and the image it names.
pub fn load_ros_yaml(path: &Path, limits: MapLimits) -> Result<OccupancyGrid, MapError> {
    let shown = path.display().to_string();
    let bytes = read(path)?;
    let text = require_text(&bytes, &shown, "ROS map YAML (.yaml)")?;
    let meta = parse_ros_yaml(text, &shown)?;
    let image_path = resolve_image(path, &meta.image);
    let image_bytes = std::fs::read(&image_path).map_err(|e| MapError::MissingImage {
        yaml: shown.clone(),
        line: key_line(text, "image"),
        image: meta.image.clone(),
        resolved: image_path.display().to_string(),
        message: e.to_string(),
    })?;
    let raster = parse_pgm_raster(&image_bytes, &image_path.display().to_string(), limits)?;
    grid_from_raster(&raster, &meta, limits)
}

/// Loads a bare PGM with [`RosMapMeta::defaults`] at `resolution` (m/cell).
pub fn load_pgm(
    path: &Path,
    resolution: f64,
    limits: MapLimits,
) -> Result<OccupancyGrid, MapError> {
    let bytes = read(path)?;
    let shown = path.display().to_string();
    let raster = parse_pgm_raster(&bytes, &shown, limits)?;
    grid_from_raster(&raster, &RosMapMeta::defaults(&shown, resolution), limits)
}

fn resolve_image(yaml: &Path, image: &str) -> PathBuf {
    let p = Path::new(image);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        yaml.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// A map in map_server form: YAML text and P5 image bytes. Cells are written as map_saver
/// does (free 254, occupied 0, unknown 205, `negate: 0`, thresholds 0.65 / 0.196), so reading
/// them back gives the same cells and, with the default unknown policy, the same version.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RosFiles {
    /// The YAML text.
    pub yaml: String,
    /// The PGM bytes.
    pub pgm: Vec<u8>,
}

/// Encodes `grid` as map_server files; the YAML names the image `image_name`.
pub fn encode_ros(grid: &OccupancyGrid, image_name: &str) -> RosFiles {
    let (w, h) = (grid.width(), grid.height());
    let mut pixels = Vec::with_capacity(w * h);
    for row in 0..h {
        let j = h - 1 - row;
        for i in 0..w {
            pixels.push(match grid.get(i, j) {
                Some(Cell::Free) => 254,
                Some(Cell::Occupied) => 0,
                _ => 205,
            });
        }
    }
    let o = grid.origin();
    let yaml = format!(
        "image: {image_name}\nresolution: {}\norigin: [{:?}, {:?}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n",
        grid.resolution(),
        o.x,
        o.y
    );
    RosFiles {
        yaml,
        pgm: write_pgm_p5(w, h, 255, &pixels),
    }
}

/// Writes `grid` as `<dir>/<stem>.yaml` and `<dir>/<stem>.pgm`.
pub fn write_ros(grid: &OccupancyGrid, dir: &Path, stem: &str) -> Result<(), MapError> {
    let files = encode_ros(grid, &format!("{stem}.pgm"));
    let write =
        |p: PathBuf, data: &[u8]| std::fs::write(&p, data).map_err(|e| MapError::io(&p, &e));
    write(dir.join(format!("{stem}.pgm")), &files.pgm)?;
    write(dir.join(format!("{stem}.yaml")), files.yaml.as_bytes())
}
