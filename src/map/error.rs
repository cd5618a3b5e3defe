//! Why a map could not be built, read or written.

use super::grid::{MAX_COORDINATE, MAX_RESOLUTION, MIN_RESOLUTION};
use thiserror::Error;

/// Every way loading, parsing or building a map can fail. Each variant displays as one
/// sentence naming the file (and line, where the input is text) at fault.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum MapError {
    /// A file could not be read or written.
    #[error("cannot access {path}: {message}")]
    Io {
        /// The path that was tried.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// A text line (YAML, PGM header, MovingAI map or scenario) is malformed.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file at fault.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong and what was expected.
        message: String,
    },
    /// A PGM ends before all the pixels its header declares.
    #[error("{path}: pixel data is truncated: expected {expected} bytes, found {found}")]
    Truncated {
        /// The image file.
        path: String,
        /// Bytes the header promises.
        expected: usize,
        /// Bytes actually present.
        found: usize,
    },
    /// An image file could not be decoded (the decoder's reason, on one line).
    #[error("{path}: cannot decode the image: {message}")]
    Image {
        /// The image file.
        path: String,
        /// The decoder's reason.
        message: String,
    },
    /// A cost layer holds a value beyond 99 (100 and above is occupied).
    #[error("cost {value} at cell {index} is invalid: costs are 0 to 99 (100 is occupied)")]
    CostValue {
        /// The cell index, bottom row first.
        index: usize,
        /// The offending value.
        value: u8,
    },
    /// A keepout mask does not cover its map cell for cell.
    #[error("{mask}: the mask is {mask_shape} but its map is {map_shape}: a mask must have its map's size, resolution and origin")]
    MaskGeometry {
        /// The mask file.
        mask: String,
        /// The mask's size, resolution and origin, in words.
        mask_shape: String,
        /// The map's, in words.
        map_shape: String,
    },
    /// The resolution is not a finite number of metres per cell within
    /// [`MIN_RESOLUTION`]..=[`MAX_RESOLUTION`].
    #[error("resolution {value:?} m/cell is invalid: it must be a number from {MIN_RESOLUTION} to {MAX_RESOLUTION} m/cell")]
    InvalidResolution {
        /// The offending value (m/cell).
        value: f64,
    },
    /// The origin has a non-finite component or lies farther than [`MAX_COORDINATE`] from
    /// the world origin.
    #[error("map origin ({x:?}, {y:?}) m, yaw {yaw:?} rad is invalid: x and y must be finite numbers within ±{MAX_COORDINATE} m and yaw finite")]
    InvalidOrigin {
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
        /// yaw (rad).
        yaw: f64,
    },
    /// Rotated maps are not supported.
    #[error("map origin yaw {yaw:?} rad is not supported: only axis-aligned maps (yaw 0) are")]
    RotatedOrigin {
        /// The offending yaw (rad).
        yaw: f64,
    },
    /// The map's far corner lies farther than [`MAX_COORDINATE`] from the world origin.
    #[error("map reaches ({x_max:?}, {y_max:?}) m ({width} x {height} cells of {resolution:?} m from the origin): every corner must lie within ±{MAX_COORDINATE} m")]
    OutOfRange {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
        /// Cell side (m).
        resolution: f64,
        /// World x of the right edge (m).
        x_max: f64,
        /// World y of the top edge (m).
        y_max: f64,
    },
    /// Zero width or height.
    #[error("map size {width} x {height} cells is empty")]
    Empty {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
    },
    /// More cells than [`crate::map::MapLimits::max_cells`] allows.
    #[error("map size {width} x {height} cells exceeds the limit of {max_cells} cells")]
    TooLarge {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
        /// The configured limit (cells).
        max_cells: usize,
    },
    /// The cell buffer does not match width x height.
    #[error("map has {found} cells but its size {width} x {height} needs {}", .width.saturating_mul(*.height))]
    CellCount {
        /// Columns.
        width: usize,
        /// Rows.
        height: usize,
        /// Cells supplied.
        found: usize,
    },
    /// The ROS thresholds are out of range or out of order.
    #[error("thresholds occupied_thresh = {occupied:?} and free_thresh = {free:?} are invalid: need 0 <= free_thresh < occupied_thresh <= 1")]
    Thresholds {
        /// `occupied_thresh` (probability).
        occupied: f64,
        /// `free_thresh` (probability).
        free: f64,
    },
    /// A text format's file holds binary data (or text in another encoding).
    #[error(
        "{path}:{line}: not a {format}: byte 0x{byte:02x} at offset {offset} is not text{hint}"
    )]
    NotText {
        /// The file.
        path: String,
        /// The format the extension promised, e.g. "MovingAI map (.map)".
        format: &'static str,
        /// 1-based line of the first offending byte.
        line: usize,
        /// 0-based byte offset of the first offending byte.
        offset: usize,
        /// The offending byte.
        byte: u8,
        /// What the file looks like instead, if recognised (starts with "; ").
        hint: String,
    },
    /// The image a map YAML names cannot be read.
    #[error("{yaml}:{line}: image `{image}` cannot be read as {resolved}: {message} (a relative image path is taken from the YAML file's folder)")]
    MissingImage {
        /// The YAML file.
        yaml: String,
        /// 1-based line of its `image:` key.
        line: usize,
        /// The image path as written.
        image: String,
        /// The path that was tried.
        resolved: String,
        /// The operating system's reason.
        message: String,
    },
    /// An error about a map's contents (size, geometry, thresholds), with the file it came
    /// from.
    #[error("{path}: {source}")]
    InFile {
        /// The file at fault.
        path: String,
        /// What is wrong with it.
        source: Box<MapError>,
    },
    /// The file extension names no supported format.
    #[error("{path}: unknown map format (expected .yaml, .yml, .pgm, .png, .bmp or .map)")]
    UnknownFormat {
        /// The file.
        path: String,
    },
    /// Two files in a registry directory share one id (file stem).
    #[error("map id `{id}` is defined twice: {first} and {second}")]
    DuplicateId {
        /// The shared stem.
        id: String,
        /// One file.
        first: String,
        /// The other file.
        second: String,
    },
    /// A scenario does not fit the map it is applied to.
    #[error("scenario expects a {expected_width} x {expected_height} map but the map is {width} x {height}")]
    ScenarioMapMismatch {
        /// Width the scenario names (cells).
        expected_width: usize,
        /// Height the scenario names (cells).
        expected_height: usize,
        /// Actual map width (cells).
        width: usize,
        /// Actual map height (cells).
        height: usize,
    },
}

impl MapError {
    /// Shorthand for a [`MapError::Parse`].
    pub(crate) fn parse(path: &str, line: usize, message: impl Into<String>) -> Self {
        MapError::Parse {
            path: path.to_string(),
            line,
            message: message.into(),
        }
    }

    /// The same error, naming `path` if it does not already name a file.
    pub(crate) fn in_file(self, path: &std::path::Path) -> Self {
        match self {
            MapError::InvalidResolution { .. }
            | MapError::InvalidOrigin { .. }
            | MapError::RotatedOrigin { .. }
            | MapError::OutOfRange { .. }
            | MapError::Empty { .. }
            | MapError::TooLarge { .. }
            | MapError::CellCount { .. }
            | MapError::CostValue { .. }
            | MapError::Thresholds { .. } => MapError::InFile {
                path: path.display().to_string(),
                source: Box::new(self),
            },
            named => named,
        }
    }

    /// Shorthand for a [`MapError::Io`].
    pub(crate) fn io(path: &std::path::Path, e: &std::io::Error) -> Self {
        MapError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        }
    }
}
