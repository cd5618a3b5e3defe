//! ROS `map_server` maps: a YAML file naming an image (PGM, PNG or BMP), read and written.
//!
//! The YAML is read with `saphyr` ([`super::yaml`]), the image with the `image` crate
//! ([`super::raster`]). Pixels follow map_server (ROS 1 `image_loader`, Nav2 `map_io`): a
//! pixel's shade is the mean of its colour channels on 0..=1 (for RGB, the three; in
//! `mode: trinary` an alpha channel is averaged in as a fourth, opaque counting as white);
//! `p = 1 - shade`, or `p = shade` with `negate: 1`. Then:
//!
//! - `trinary`: occupied if `p > occupied_thresh`, free if `p < free_thresh`, else unknown.
//! - `scale`: a pixel that is not fully opaque is unknown; occupied and free as trinary; in
//!   between the cell is free with the cost `floor(99 (p - free_thresh) / (occupied_thresh -
//!   free_thresh))` (0..=99; the ROS wiki's value, truncated as ROS 1 stores it).
//! - `raw`: `v = round(255 shade)` is an occupancy value (no negation): above 100 unknown,
//!   `v >= 100 occupied_thresh` occupied, `v <= 100 free_thresh` free, else free with cost `v`.
//!
//! Only axis-aligned maps are supported: an `origin` yaw other than 0 is a line-numbered
//! error rather than obstacles silently put in the wrong place. Image row 0 is the map's top.
//!
//! **Advanced API**: the format's parts (YAML, image decoding, writing) for tools and tests; load a
//! map with [`crate::load_map`].

use super::raster::{decode_image, for_each_pixel, pixel_format, write_pgm_p5, write_png};
use super::text::require_text;
use super::yaml::{parse_keys, Keys, Value};
use super::{
    Cell, MapError, MapLimits, OccupancyGrid, MAX_COORDINATE, MAX_RESOLUTION, MIN_RESOLUTION,
};
use crate::geometry::Pose2;
use image::DynamicImage;
use std::path::{Path, PathBuf};

/// How pixel values become cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RosMode {
    /// Three states by threshold (map_server's default).
    Trinary,
    /// Thresholded like trinary; in-between values are costs, transparent pixels unknown.
    Scale,
    /// Pixel values are occupancy percentages.
    Raw,
}

impl RosMode {
    /// The name written in YAML.
    pub fn name(self) -> &'static str {
        match self {
            RosMode::Trinary => "trinary",
            RosMode::Scale => "scale",
            RosMode::Raw => "raw",
        }
    }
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
        if !thresholds_ok(o, f) {
            return Err(MapError::Thresholds {
                occupied: o,
                free: f,
            });
        }
        Ok(())
    }

    /// The cell and cost (0..=99, 0 unless the cell is free between the thresholds) of a
    /// pixel whose `channels` values (colour channels, plus alpha in trinary mode) sum to
    /// `sum` on a scale of `0..=maxval` each. Transparency in scale mode is the caller's.
    pub fn classify(&self, sum: u32, channels: u32, maxval: u32) -> (Cell, u8) {
        let shade = sum as f64 / (channels.max(1) as f64 * maxval.max(1) as f64);
        let (occ, free) = (self.occupied_thresh, self.free_thresh);
        if self.mode == RosMode::Raw {
            let v = (255.0 * shade).round();
            return if v > 100.0 {
                (Cell::Unknown, 0)
            } else if v >= 100.0 * occ {
                (Cell::Occupied, 0)
            } else if v <= 100.0 * free {
                (Cell::Free, 0)
            } else {
                (Cell::Free, v as u8)
            };
        }
        let p = if self.negate { shade } else { 1.0 - shade };
        if p > occ {
            (Cell::Occupied, 0)
        } else if p < free {
            (Cell::Free, 0)
        } else if self.mode == RosMode::Trinary {
            (Cell::Unknown, 0)
        } else {
            let cost = (99.0 * (p - free) / (occ - free)).floor().clamp(0.0, 99.0);
            (Cell::Free, cost as u8)
        }
    }
}

fn thresholds_ok(o: f64, f: f64) -> bool {
    o.is_finite() && f.is_finite() && 0.0 <= f && f < o && o <= 1.0
}

/// Parses map_server YAML text: `image`, `resolution`, `origin` (`[x, y, yaw]` or a block
/// list), `occupied_thresh` and `free_thresh` required; `negate` (0, 1, true, false) and
/// `mode` (trinary, scale, raw) optional. Unknown keys are ignored, as map_server does;
/// duplicate keys are errors. `path` is only used in messages.
pub fn parse_ros_yaml(text: &str, path: &str) -> Result<RosMapMeta, MapError> {
    meta_from_keys(&parse_keys(text, path)?)
}

pub(crate) fn meta_from_keys(keys: &Keys) -> Result<RosMapMeta, MapError> {
    let image = keys.require("image")?;
    let image_name = match &image.value {
        Value::Text(s) if !s.is_empty() => s.clone(),
        Value::Int(_) | Value::Float(_) => image.value.shown(),
        Value::Text(_) => return Err(keys.error(image.line, "image is empty")),
        other => {
            return Err(keys.error(
                image.line,
                format!("image must be a file name, found {}", other.shown()),
            ))
        }
    };
    keys.require("resolution")?;
    let (line, resolution) = keys.number("resolution")?.unwrap_or_default();
    if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&resolution) {
        return Err(keys.error(
            line,
            format!(
                "resolution {resolution:?} m/cell is invalid: it must be a number from \
                 {MIN_RESOLUTION} to {MAX_RESOLUTION} m/cell"
            ),
        ));
    }
    let origin = parse_origin(keys)?;
    let negate = match keys.get("negate") {
        None => false,
        Some(e) => match e.value {
            Value::Int(0) | Value::Bool(false) => false,
            Value::Int(1) | Value::Bool(true) => true,
            ref v => return Err(keys.error(e.line, format!("negate {} must be 0 or 1", v.shown()))),
        },
    };
    keys.require("occupied_thresh")?;
    keys.require("free_thresh")?;
    let (occ_line, occupied) = keys.number("occupied_thresh")?.unwrap_or_default();
    let (free_line, free) = keys.number("free_thresh")?.unwrap_or_default();
    if !thresholds_ok(occupied, free) {
        return Err(keys.error(
            occ_line.max(free_line),
            format!(
                "occupied_thresh {occupied:?} and free_thresh {free:?} are invalid: need \
                 0 <= free_thresh < occupied_thresh <= 1"
            ),
        ));
    }
    let mode = match keys.get("mode") {
        None => RosMode::Trinary,
        Some(e) => match &e.value {
            Value::Text(s) if s == "trinary" => RosMode::Trinary,
            Value::Text(s) if s == "scale" => RosMode::Scale,
            Value::Text(s) if s == "raw" => RosMode::Raw,
            v => {
                return Err(keys.error(
                    e.line,
                    format!("mode {} must be trinary, scale or raw", v.shown()),
                ))
            }
        },
    };
    let meta = RosMapMeta {
        image: image_name,
        resolution,
        origin,
        negate,
        occupied_thresh: occupied,
        free_thresh: free,
        mode,
    };
    meta.validate()?;
    Ok(meta)
}

fn parse_origin(keys: &Keys) -> Result<Pose2, MapError> {
    let e = keys.require("origin")?;
    let line = e.line;
    let Value::List(items) = &e.value else {
        return Err(keys.error(
            line,
            format!("origin {} must be a list [x, y, yaw]", e.value.shown()),
        ));
    };
    if items.len() != 3 {
        return Err(keys.error(
            line,
            format!("origin needs 3 numbers [x, y, yaw], found {}", items.len()),
        ));
    }
    let mut v = [0.0; 3];
    for (slot, (_, item)) in v.iter_mut().zip(items) {
        *slot = item.number().filter(|x| x.is_finite()).ok_or_else(|| {
            keys.error(
                line,
                format!("origin component {} is not a finite number", item.shown()),
            )
        })?;
    }
    for (name, value) in [("x", v[0]), ("y", v[1])] {
        if value.abs() > MAX_COORDINATE {
            return Err(keys.error(
                line,
                format!(
                    "origin {name} = {value:?} m is out of range: it must lie within \
                     ±{MAX_COORDINATE} m"
                ),
            ));
        }
    }
    if v[2] != 0.0 {
        return Err(keys.error(
            line,
            format!(
                "origin yaw {:?} rad is not supported: only axis-aligned maps (yaw 0) are",
                v[2]
            ),
        ));
    }
    Ok(Pose2::new(v[0], v[1], v[2]))
}

/// Turns a decoded image (top row first) into a grid (bottom row first) under `meta`: one
/// byte per cell, plus one per cell for costs when any pixel has one. The size is checked
/// against `limits` first.
pub fn grid_from_image(
    image: &DynamicImage,
    meta: &RosMapMeta,
    limits: MapLimits,
) -> Result<OccupancyGrid, MapError> {
    meta.validate()?;
    let (w, h) = (image.width() as usize, image.height() as usize);
    let n = limits.check(w, h)?;
    let format = pixel_format(image);
    let trinary_alpha = meta.mode == RosMode::Trinary && format.alpha;
    let scale_alpha = meta.mode == RosMode::Scale && format.alpha;
    let channels = format.colours + u32::from(trinary_alpha);
    // One classification per possible channel sum (at most 4 x 65535 + 1 entries).
    let lut: Vec<(Cell, u8)> = (0..=channels * format.maxval)
        .map(|sum| meta.classify(sum, channels, format.maxval))
        .collect();
    let mut cells = vec![Cell::Unknown; n];
    let mut costs: Vec<u8> = Vec::new();
    for_each_pixel(image, |row, col, sum, alpha| {
        let key = sum + if trinary_alpha { alpha.unwrap_or(0) } else { 0 };
        let (cell, cost) = if scale_alpha && alpha != Some(format.maxval) {
            (Cell::Unknown, 0)
        } else {
            lut.get(key as usize).copied().unwrap_or((Cell::Unknown, 0))
        };
        let k = (h - 1 - row) * w + col;
        cells[k] = cell;
        if cost > 0 {
            if costs.is_empty() {
                costs = vec![0; n];
            }
            costs[k] = cost;
        }
    });
    let grid = OccupancyGrid::new_with_limits(w, h, meta.resolution, meta.origin, cells, limits)?;
    if costs.is_empty() {
        Ok(grid)
    } else {
        grid.with_costs(costs)
    }
}

fn read(path: &Path) -> Result<Vec<u8>, MapError> {
    std::fs::read(path).map_err(|e| MapError::io(path, &e))
}

/// The meta of a map_server YAML file and its parsed keys (for the keys other readers add).
pub(crate) fn read_ros_yaml(path: &Path) -> Result<(RosMapMeta, Keys), MapError> {
    let shown = path.display().to_string();
    let bytes = read(path)?;
    let text = require_text(&bytes, &shown, "ROS map YAML (.yaml)")?;
    let keys = parse_keys(text, &shown)?;
    Ok((meta_from_keys(&keys)?, keys))
}

/// Loads the image `meta` names for the YAML at `yaml` (read as `keys`) into a grid.
pub(crate) fn load_named_image(
    yaml: &Path,
    keys: &Keys,
    meta: &RosMapMeta,
    limits: MapLimits,
) -> Result<OccupancyGrid, MapError> {
    let image_path = resolve_image(yaml, &meta.image);
    let image_bytes = std::fs::read(&image_path).map_err(|e| MapError::MissingImage {
        yaml: keys.path.clone(),
        line: keys.get("image").map_or(1, |e| e.line),
        image: meta.image.clone(),
        resolved: image_path.display().to_string(),
        message: e.to_string(),
    })?;
    let image = decode_image(&image_bytes, &image_path.display().to_string(), limits)?;
    drop(image_bytes);
    grid_from_image(&image, meta, limits)
}

/// Loads a map_server YAML file and the image it names.
pub fn load_ros_yaml(path: &Path, limits: MapLimits) -> Result<OccupancyGrid, MapError> {
    let (meta, keys) = read_ros_yaml(path)?;
    load_named_image(path, &keys, &meta, limits)
}

/// Loads a bare image (PGM, PNG or BMP) with [`RosMapMeta::defaults`] at `resolution`
/// (m/cell).
pub fn load_image(
    path: &Path,
    resolution: f64,
    limits: MapLimits,
) -> Result<OccupancyGrid, MapError> {
    let bytes = read(path)?;
    let shown = path.display().to_string();
    let image = decode_image(&bytes, &shown, limits)?;
    drop(bytes);
    grid_from_image(&image, &RosMapMeta::defaults(&shown, resolution), limits)
}

fn resolve_image(yaml: &Path, image: &str) -> PathBuf {
    let p = Path::new(image);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        yaml.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// The image format [`encode_ros`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImageFormat {
    /// Binary 8-bit PGM (P5).
    #[default]
    Pgm,
    /// 8-bit greyscale PNG.
    Png,
}

impl ImageFormat {
    /// The file extension (without the dot).
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Pgm => "pgm",
            ImageFormat::Png => "png",
        }
    }
}

/// A map in map_server form: YAML text and image bytes.
///
/// A grid without costs is written as map_saver does (`mode: trinary`, free 254, occupied 0,
/// unknown 205, `negate: 0`, thresholds 0.65 / 0.196). A grid with costs is written in
/// `mode: raw`, whose pixel values are the occupancy values themselves (free 0, occupied 100,
/// unknown 255, a cost `c` as `c`, thresholds 0 / 1), so ROS 1 and Nav2 map_server and this
/// reader all read back the same cells and costs. Reading either back gives the same grid
/// and, with the default unknown policy, the same version.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RosFiles {
    /// The YAML text.
    pub yaml: String,
    /// The image bytes, in the format asked for.
    pub image: Vec<u8>,
}

/// Encodes `grid` as map_server files; the YAML names the image `image_name`.
pub fn encode_ros(
    grid: &OccupancyGrid,
    image_name: &str,
    format: ImageFormat,
) -> Result<RosFiles, MapError> {
    let (w, h) = (grid.width(), grid.height());
    let raw = grid.costs().is_some();
    let mut pixels = Vec::with_capacity(w * h);
    for row in 0..h {
        let j = h - 1 - row;
        for i in 0..w {
            let cell = grid.get(i, j).unwrap_or(Cell::Unknown);
            pixels.push(match (raw, cell) {
                (false, Cell::Free) => 254,
                (false, Cell::Occupied) => 0,
                (false, Cell::Unknown) => 205,
                (true, Cell::Free) => grid.cost(i, j),
                (true, Cell::Occupied) => 100,
                (true, Cell::Unknown) => 255,
            });
        }
    }
    let o = grid.origin();
    let (mode, occupied, free) = if raw {
        ("raw", "1.0", "0.0")
    } else {
        ("trinary", "0.65", "0.196")
    };
    let yaml = format!(
        "image: {}\nresolution: {}\norigin: [{:?}, {:?}, 0.0]\nnegate: 0\noccupied_thresh: {occupied}\nfree_thresh: {free}\nmode: {mode}\n",
        yaml_string(image_name),
        grid.resolution(),
        o.x,
        o.y
    );
    let image = match format {
        ImageFormat::Pgm => write_pgm_p5(w, h, 255, &pixels),
        ImageFormat::Png => write_png(w, h, false, &pixels)?,
    };
    Ok(RosFiles { yaml, image })
}

/// `s` as a YAML scalar: plain when that reads back as the same string, else double-quoted.
pub(crate) fn yaml_string(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '/'))
        && !s.starts_with(['-', '.'])
        && s.parse::<f64>().is_err();
    if plain {
        s.to_string()
    } else {
        let escaped: String = s
            .chars()
            .flat_map(|c| match c {
                '"' => vec!['\\', '"'],
                '\\' => vec!['\\', '\\'],
                c => vec![c],
            })
            .collect();
        format!("\"{escaped}\"")
    }
}

/// Writes `grid` as `<dir>/<stem>.yaml` and `<dir>/<stem>.<pgm|png>`.
pub fn write_ros(
    grid: &OccupancyGrid,
    dir: &Path,
    stem: &str,
    format: ImageFormat,
) -> Result<(), MapError> {
    let image = format!("{stem}.{}", format.extension());
    let files = encode_ros(grid, &image, format)?;
    let write =
        |p: PathBuf, data: &[u8]| std::fs::write(&p, data).map_err(|e| MapError::io(&p, &e));
    write(dir.join(&image), &files.image)?;
    write(dir.join(format!("{stem}.yaml")), files.yaml.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_that_yaml_would_read_otherwise_are_quoted() {
        assert_eq!(yaml_string("map.pgm"), "map.pgm");
        assert_eq!(yaml_string("a b.png"), "\"a b.png\"");
        assert_eq!(yaml_string("1.5"), "\"1.5\"");
        assert_eq!(yaml_string("x\"y"), "\"x\\\"y\"");
    }
}
