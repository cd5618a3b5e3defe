//! Driving logs: what a robot records for calibration, and their CSV form.
//!
//! A log is a CSV file with a header row naming at least the columns `t` (s), `x`, `y` (m,
//! world frame), `yaw` (rad, CCW from +x) and `wl`, `wr` (measured sprocket speeds, rad/s), in
//! any order; other columns are ignored, so `trackplan simulate --csv` output is a log. Lines
//! that are empty or start with `#` are skipped. Time must increase from row to row; any rate
//! will do.

use std::io::{BufRead, Read};
use thiserror::Error;

/// The most rows all logs of one calibration may hold together: about 14 hours at 20 Hz,
/// and 48 MB of samples.
pub const MAX_LOG_ROWS: usize = 1_000_000;

/// The longest log line accepted (bytes).
pub const MAX_LINE_BYTES: usize = 4096;

/// The columns a log must have.
pub const LOG_COLUMNS: [&str; 6] = ["t", "x", "y", "yaw", "wl", "wr"];

/// One logged instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogSample {
    /// Time (s).
    pub t: f64,
    /// World x of the body origin (m).
    pub x: f64,
    /// World y of the body origin (m).
    pub y: f64,
    /// Body heading (rad, CCW from +x; wrapped or not).
    pub yaw: f64,
    /// Measured left sprocket speed (rad/s).
    pub left: f64,
    /// Measured right sprocket speed (rad/s).
    pub right: f64,
}

/// One driving log.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivingLog {
    /// Where it came from (a file name), for reports.
    pub name: String,
    /// The samples, time increasing.
    pub samples: Vec<LogSample>,
}

/// Why a log was rejected; `line` is 1-based.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LogError {
    /// The header lacks a required column.
    #[error("{log}: the header has no `{column}` column (a log needs t, x, y, yaw, wl, wr)")]
    MissingColumn {
        /// The log.
        log: String,
        /// The missing column.
        column: &'static str,
    },
    /// A row that does not parse or holds a value that is not finite.
    #[error("{log}:{line}: {message}")]
    BadRow {
        /// The log.
        log: String,
        /// The line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Time does not increase.
    #[error("{log}:{line}: t = {t} does not increase (previous row t = {previous})")]
    TimeNotIncreasing {
        /// The log.
        log: String,
        /// The line.
        line: usize,
        /// This row's time (s).
        t: f64,
        /// The previous row's time (s).
        previous: f64,
    },
    /// More rows than [`MAX_LOG_ROWS`] in all.
    #[error("the logs hold more than {MAX_LOG_ROWS} rows; downsample them")]
    TooManyRows,
    /// The text could not be read.
    #[error("{log}: {message}")]
    Read {
        /// The log.
        log: String,
        /// The reader's message.
        message: String,
    },
}

/// Reads a CSV log line by line.
#[derive(Debug)]
struct LogReader {
    log: DrivingLog,
    columns: Option<[usize; 6]>,
    width: usize,
    line: usize,
    budget: usize,
}

impl LogReader {
    /// A reader for the log called `name`, allowed `budget` rows (at most [`MAX_LOG_ROWS`]).
    fn new(name: &str, budget: usize) -> Self {
        Self {
            log: DrivingLog {
                name: name.to_string(),
                samples: Vec::new(),
            },
            columns: None,
            width: 0,
            line: 0,
            budget: budget.min(MAX_LOG_ROWS),
        }
    }

    /// Takes one line of the CSV text (without its line break).
    fn line(&mut self, text: &str) -> Result<(), LogError> {
        self.line += 1;
        let text = text.trim_end_matches('\r').trim();
        if text.is_empty() || text.starts_with('#') {
            return Ok(());
        }
        if text.len() > MAX_LINE_BYTES {
            return Err(self.bad(format!("line longer than {MAX_LINE_BYTES} bytes")));
        }
        let Some(columns) = self.columns else {
            return self.header(text);
        };
        if self.log.samples.len() >= self.budget {
            return Err(LogError::TooManyRows);
        }
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        if fields.len() != self.width {
            return Err(self.bad(format!(
                "{} fields where the header has {}",
                fields.len(),
                self.width
            )));
        }
        let mut v = [0.0; 6];
        for (k, &c) in columns.iter().enumerate() {
            v[k] = fields[c].parse().map_err(|_| {
                self.bad(format!(
                    "{} = `{}` is not a number",
                    LOG_COLUMNS[k], fields[c]
                ))
            })?;
        }
        let sample = LogSample {
            t: v[0],
            x: v[1],
            y: v[2],
            yaw: v[3],
            left: v[4],
            right: v[5],
        };
        self.log.push_at(sample, self.line)
    }

    fn header(&mut self, text: &str) -> Result<(), LogError> {
        let names: Vec<&str> = text.split(',').map(str::trim).collect();
        let mut columns = [0; 6];
        for (k, wanted) in LOG_COLUMNS.iter().enumerate() {
            columns[k] =
                names
                    .iter()
                    .position(|n| n == wanted)
                    .ok_or_else(|| LogError::MissingColumn {
                        log: self.log.name.clone(),
                        column: wanted,
                    })?;
        }
        self.columns = Some(columns);
        self.width = names.len();
        Ok(())
    }

    fn bad(&self, message: String) -> LogError {
        LogError::BadRow {
            log: self.log.name.clone(),
            line: self.line,
            message,
        }
    }

    /// The log read; an error if not even the header came.
    fn finish(self) -> Result<DrivingLog, LogError> {
        if self.columns.is_none() {
            return Err(LogError::MissingColumn {
                log: self.log.name,
                column: "t",
            });
        }
        Ok(self.log)
    }
}

impl DrivingLog {
    /// An empty log called `name`.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            samples: Vec::new(),
        }
    }

    /// Appends `sample`, which must be finite and later than the last; errors give the
    /// sample's 1-based number as the line.
    pub fn push(&mut self, sample: LogSample) -> Result<(), LogError> {
        self.push_at(sample, self.samples.len() + 1)
    }

    /// [`Self::push`] with errors naming `line`.
    fn push_at(&mut self, sample: LogSample, line: usize) -> Result<(), LogError> {
        let values = [
            sample.t,
            sample.x,
            sample.y,
            sample.yaw,
            sample.left,
            sample.right,
        ];
        if let Some(k) = values.iter().position(|v| !v.is_finite()) {
            return Err(LogError::BadRow {
                log: self.name.clone(),
                line,
                message: format!("{} = {} is not finite", LOG_COLUMNS[k], values[k]),
            });
        }
        if let Some(last) = self.samples.last() {
            if sample.t <= last.t {
                return Err(LogError::TimeNotIncreasing {
                    log: self.name.clone(),
                    line,
                    t: sample.t,
                    previous: last.t,
                });
            }
        }
        self.samples.push(sample);
        Ok(())
    }

    /// Reads a whole CSV log from `reader`, allowed `budget` rows.
    pub fn read(name: &str, reader: impl BufRead, budget: usize) -> Result<Self, LogError> {
        let mut log = LogReader::new(name, budget);
        let mut buffer = Vec::new();
        let mut reader = reader;
        loop {
            buffer.clear();
            // Read at most one line more than allowed so a huge line cannot fill memory.
            let n = (&mut reader)
                .take(MAX_LINE_BYTES as u64 + 2)
                .read_until(b'\n', &mut buffer)
                .map_err(|e| LogError::Read {
                    log: name.to_string(),
                    message: e.to_string(),
                })?;
            if n == 0 {
                break;
            }
            let text = std::str::from_utf8(&buffer).map_err(|_| LogError::BadRow {
                log: name.to_string(),
                line: log.line + 1,
                message: "not UTF-8 text".into(),
            })?;
            if !text.ends_with('\n') && n > MAX_LINE_BYTES {
                log.line += 1;
                return Err(log.bad(format!("line longer than {MAX_LINE_BYTES} bytes")));
            }
            log.line(text.trim_end_matches('\n'))?;
        }
        log.finish()
    }
}
