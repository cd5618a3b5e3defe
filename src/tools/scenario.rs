//! MovingAI `.scen` scenario lists: the start/goal cells of the MovingAI grid benchmark.
//!
//! A scenario names cells in the file coordinates of its `.map` grid (column from the left,
//! row from the top line); [`Scenario::start_world`] and [`Scenario::goal_world`] turn them
//! into world points on the loaded grid. Load the grid itself with [`crate::load_map`].

use crate::geometry::Point2;
use crate::map::text::{quote, require_text};
use crate::map::{MapError, OccupancyGrid};
use std::path::{Path, PathBuf};

/// A cell in file coordinates: column from the left, row from the top line (cells).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FileCell {
    /// Column, 0 = leftmost.
    pub col: usize,
    /// Row, 0 = top line of the file.
    pub row: usize,
}

/// One line of a `.scen` file.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Difficulty bucket.
    pub bucket: u32,
    /// The map column as written (a bare name or a relative path).
    pub map: String,
    /// Map width the scenario was made for (cells).
    pub map_width: usize,
    /// Map height the scenario was made for (cells).
    pub map_height: usize,
    /// Start cell.
    pub start: FileCell,
    /// Goal cell.
    pub goal: FileCell,
    /// Optimal octile path length (cells).
    pub optimal_length: f64,
}

impl Scenario {
    fn check(&self, grid: &OccupancyGrid) -> Result<(), MapError> {
        if grid.width() != self.map_width || grid.height() != self.map_height {
            return Err(MapError::ScenarioMapMismatch {
                expected_width: self.map_width,
                expected_height: self.map_height,
                width: grid.width(),
                height: grid.height(),
            });
        }
        Ok(())
    }

    /// World centre of the start cell (m), after checking the map's size matches.
    pub fn start_world(&self, grid: &OccupancyGrid) -> Result<Point2, MapError> {
        self.check(grid)?;
        // In range: parse_scen checked start < size and check() the size.
        Ok(grid
            .file_cell_centre(self.start.col, self.start.row)
            .unwrap_or_default())
    }

    /// World centre of the goal cell (m), after checking the map's size matches.
    pub fn goal_world(&self, grid: &OccupancyGrid) -> Result<Point2, MapError> {
        self.check(grid)?;
        Ok(grid
            .file_cell_centre(self.goal.col, self.goal.row)
            .unwrap_or_default())
    }

    /// The map file for this scenario: `dir/map` if it exists, else `dir/<file name of map>`,
    /// where `dir` is the scenario file's directory.
    pub fn resolve_map(&self, scen_path: &Path) -> PathBuf {
        let dir = scen_path.parent().unwrap_or(Path::new("."));
        let direct = dir.join(&self.map);
        if direct.exists() {
            return direct;
        }
        let name = Path::new(&self.map)
            .file_name()
            .map(PathBuf::from)
            .unwrap_or_default();
        dir.join(name)
    }
}

/// Parses `.scen` text (`version 1` or `version 1.0`, then 9 tab-separated columns per line;
/// lines without a tab are split on spaces, as some published files are).
pub fn parse_scen(text: &str, path: &str) -> Result<Vec<Scenario>, MapError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(k, l)| (k + 1, l.trim_end_matches('\r')));
    match lines.next() {
        Some((_, l))
            if matches!(
                l.split_whitespace().collect::<Vec<_>>()[..],
                ["version", "1" | "1.0"]
            ) => {}
        Some((n, l)) => {
            return Err(MapError::parse(
                path,
                n,
                format!("expected `version 1`, found {}", quote(l)),
            ))
        }
        None => {
            return Err(MapError::parse(
                path,
                1,
                "empty scenario file: expected `version 1`",
            ))
        }
    }
    let mut out = Vec::new();
    for (n, l) in lines {
        if l.trim().is_empty() {
            continue;
        }
        // The format says tabs; some published files use spaces (map names have none).
        let cols: Vec<&str> = if l.contains('\t') {
            l.split('\t').collect()
        } else {
            l.split_whitespace().collect()
        };
        if cols.len() != 9 {
            return Err(MapError::parse(
                path,
                n,
                format!("expected 9 tab-separated columns, found {}", cols.len()),
            ));
        }
        let int = |k: usize, name: &str| -> Result<usize, MapError> {
            cols[k].trim().parse::<usize>().map_err(|_| {
                MapError::parse(
                    path,
                    n,
                    format!(
                        "column {} ({name}) {} is not a non-negative integer",
                        k + 1,
                        quote(cols[k])
                    ),
                )
            })
        };
        let optimal_length = cols[8]
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| {
                MapError::parse(
                    path,
                    n,
                    format!(
                        "column 9 (optimal length) {} is not a non-negative number",
                        quote(cols[8])
                    ),
                )
            })?;
        let s = Scenario {
            bucket: u32::try_from(int(0, "bucket")?)
                .map_err(|_| MapError::parse(path, n, "bucket is too large"))?,
            map: cols[1].to_string(),
            map_width: int(2, "map width")?,
            map_height: int(3, "map height")?,
            start: FileCell {
                col: int(4, "start x")?,
                row: int(5, "start y")?,
            },
            goal: FileCell {
                col: int(6, "goal x")?,
                row: int(7, "goal y")?,
            },
            optimal_length,
        };
        for (what, c) in [("start", s.start), ("goal", s.goal)] {
            if c.col >= s.map_width || c.row >= s.map_height {
                return Err(MapError::parse(
                    path,
                    n,
                    format!(
                        "{what} ({}, {}) lies outside the {} x {} map",
                        c.col, c.row, s.map_width, s.map_height
                    ),
                ));
            }
        }
        out.push(s);
    }
    Ok(out)
}

/// Reads and parses a `.scen` file.
pub fn load_scen(path: &Path) -> Result<Vec<Scenario>, MapError> {
    let bytes = std::fs::read(path).map_err(|e| MapError::io(path, &e))?;
    let shown = path.display().to_string();
    parse_scen(
        require_text(&bytes, &shown, "MovingAI scenario (.scen)")?,
        &shown,
    )
}
