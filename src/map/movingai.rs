//! MovingAI grid benchmark files: `.map` grids (the `.scen` scenario lists are benchmark
//! tooling, in [`crate::tools::scenario`]).
//!
//! Terrain characters: `.` and `G` are free; `@`, `O` and `T` are occupied; `S` (swamp) is
//! free (passable at a cost in the benchmark, and this grid has no costs); `W` (water) is
//! occupied (a tracked robot does not ford it). Anything else is an error. The files carry no
//! resolution; the caller picks one. Row 0 of the file is the top line; cell (col, row) has
//! its centre at `origin + ((col + 0.5) * res, (height - 1 - row + 0.5) * res)`.
//!
//! **Advanced API**: the format's parts for the benchmark tools; load a map with
//! [`crate::load_map`].

use super::text::{quote, require_text};
use super::{Cell, MapError, MapLimits, OccupancyGrid};
use crate::geometry::Pose2;
use std::path::Path;

/// The default resolution for MovingAI maps (m/cell).
pub const DEFAULT_MOVINGAI_RESOLUTION: f64 = 0.1;

/// Parses `.map` text at `resolution` (m/cell), origin (0, 0).
pub fn parse_movingai_map(
    text: &str,
    path: &str,
    resolution: f64,
    limits: MapLimits,
) -> Result<OccupancyGrid, MapError> {
    OccupancyGrid::validate_geometry(resolution, Pose2::default())?;
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim_end_matches('\r')));
    let mut header = |key: &str| -> Result<(usize, String), MapError> {
        loop {
            match lines.next() {
                None => {
                    return Err(MapError::parse(
                        path,
                        text.lines().count().max(1),
                        format!("file ends before the `{key}` line"),
                    ))
                }
                Some((_, l)) if l.trim().is_empty() => continue,
                Some((n, l)) => {
                    let mut parts = l.split_whitespace();
                    if parts.next() != Some(key) {
                        return Err(MapError::parse(
                            path,
                            n,
                            format!("expected `{key}`, found {}", quote(l)),
                        ));
                    }
                    return Ok((n, parts.collect::<Vec<_>>().join(" ")));
                }
            }
        }
    };
    let (n, kind) = header("type")?;
    if kind != "octile" {
        return Err(MapError::parse(
            path,
            n,
            format!(
                "map type {} is not supported (expected octile)",
                quote(&kind)
            ),
        ));
    }
    let dim = |(n, v): (usize, String), key: &str| -> Result<usize, MapError> {
        v.parse::<usize>().map_err(|_| {
            MapError::parse(
                path,
                n,
                format!("{key} {} is not a non-negative integer", quote(&v)),
            )
        })
    };
    let height = dim(header("height")?, "height")?;
    let width = dim(header("width")?, "width")?;
    let (n, rest) = header("map")?;
    if !rest.is_empty() {
        return Err(MapError::parse(path, n, "expected `map` alone on its line"));
    }
    limits.check(width, height)?;
    // Each row takes `width` bytes: a header cannot make the reader allocate more cells than
    // the file could describe.
    if text.len() < width * height {
        return Err(MapError::parse(
            path,
            n,
            format!(
                "the header declares {height} rows of {width} cells, more than the file's {} \
                 bytes can hold",
                text.len()
            ),
        ));
    }
    let mut grid = OccupancyGrid::filled(
        width,
        height,
        resolution,
        Pose2::default(),
        Cell::Unknown,
        limits,
    )?;
    let mut row = 0;
    let mut last_line = n;
    for (n, l) in lines {
        last_line = n;
        if row == height {
            if l.trim().is_empty() {
                continue;
            }
            return Err(MapError::parse(
                path,
                n,
                format!("extra row after the {height} rows the header declares"),
            ));
        }
        if l.len() != width {
            return Err(MapError::parse(
                path,
                n,
                format!(
                    "row {row} has {} characters, expected {width}",
                    l.chars().count()
                ),
            ));
        }
        let j = height - 1 - row;
        for (col, b) in l.bytes().enumerate() {
            let cell = match b {
                b'.' | b'G' | b'S' => Cell::Free,
                b'@' | b'O' | b'T' | b'W' => Cell::Occupied,
                _ => {
                    return Err(MapError::parse(
                        path,
                        n,
                        format!(
                            "unknown terrain character {:?} at column {col}",
                            l[col..].chars().next().unwrap_or('?')
                        ),
                    ))
                }
            };
            grid.set(col, j, cell);
        }
        row += 1;
    }
    if row < height {
        return Err(MapError::parse(
            path,
            last_line,
            format!("file has {row} rows, the header declares {height}"),
        ));
    }
    Ok(grid)
}

/// Loads a `.map` file at `resolution` (m/cell).
pub fn load_movingai_map(
    path: &Path,
    resolution: f64,
    limits: MapLimits,
) -> Result<OccupancyGrid, MapError> {
    let bytes = std::fs::read(path).map_err(|e| MapError::io(path, &e))?;
    let shown = path.display().to_string();
    let text = require_text(&bytes, &shown, "MovingAI map (.map)")?;
    parse_movingai_map(text, &shown, resolution, limits)
}
