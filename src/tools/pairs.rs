//! Nav2 benchmark start/goal pair files: a JSON array of
//! `{"start": [x, y, yaw], "goal": [x, y, yaw]}` (m, m, rad); unknown keys are refused.
//!
//! [`Pair`] deserializes with serde from any format; `read_pairs`, which reads a JSON file,
//! needs the `cli` feature (it brings serde_json).

use crate::geometry::Pose2;
use serde::Deserialize;

/// One entry of a pairs file: `{"start": [x, y, yaw], "goal": [x, y, yaw]}` (m, m, rad).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pair {
    /// Start pose: x (m), y (m), yaw (rad).
    pub start: [f64; 3],
    /// Goal pose: x (m), y (m), yaw (rad).
    pub goal: [f64; 3],
}

impl Pair {
    /// The start and goal as poses (m, m, rad), unchecked.
    pub fn poses(&self) -> (Pose2, Pose2) {
        let pose = |p: [f64; 3]| Pose2::new(p[0], p[1], p[2]);
        (pose(self.start), pose(self.goal))
    }
}

/// Why a pairs file could not be read.
#[cfg(feature = "cli")]
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PairsError {
    /// The file could not be read.
    #[error("cannot read {path}: {message}")]
    Read {
        /// The file.
        path: String,
        /// The system's reason.
        message: String,
    },
    /// The file is not a JSON array of [`Pair`]s.
    #[error("{path}: not a pairs file: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's reason, with line and column.
        message: String,
    },
}

/// Reads a pairs file (a JSON array of [`Pair`]; unknown keys are refused). Needs the `cli`
/// feature.
#[cfg(feature = "cli")]
pub fn read_pairs(path: &std::path::Path) -> Result<Vec<Pair>, PairsError> {
    let text = std::fs::read_to_string(path).map_err(|e| PairsError::Read {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    serde_json::from_str(&text).map_err(|e| PairsError::Parse {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}
