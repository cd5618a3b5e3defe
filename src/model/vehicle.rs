//! The vehicle profile: track geometry, mass, friction and actuator limits.
//!
//! The built-in default is Table 1 of the tracked-vehicle paper, kept as a TOML file
//! (`default_vehicle.toml`) that the binary embeds so users can read and copy the format.

use super::measured::MeasuredTurning;
use super::profile::{kind_of, VehicleKind};
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// Standard gravity (m/s²), used to turn weight into mass.
pub(crate) const GRAVITY: f64 = 9.80665;

/// The largest axle count accepted; more would only slow the solver without changing answers.
pub(crate) const MAX_AXLES: u32 = 4096;

/// The longest vehicle name (characters).
pub const MAX_NAME_CHARS: usize = 128;

/// The range one numeric field of a profile (or of its `[turning]` table, `T`) may take
/// (inclusive, SI units).
#[derive(Debug, Clone, Copy)]
pub struct FieldRange<T = Vehicle> {
    /// The TOML key (and gRPC `VehicleProfile` field).
    pub field: &'static str,
    /// Smallest value accepted.
    pub min: f64,
    /// Largest value accepted.
    pub max: f64,
    /// The rule in words, with its unit.
    pub allowed: &'static str,
    value: fn(&T) -> f64,
}

impl<T> FieldRange<T> {
    /// This field's value in `item`.
    pub fn value(&self, item: &T) -> f64 {
        (self.value)(item)
    }

    /// Checks this field of `item`: finite and within the range, else an error naming it.
    pub fn check(&self, item: &T) -> Result<(), VehicleError> {
        let value = self.value(item);
        if !value.is_finite() {
            return Err(invalid(self.field, value, "must be a finite number"));
        }
        if !(self.min..=self.max).contains(&value) {
            return Err(invalid(self.field, value, self.allowed));
        }
        Ok(())
    }
}

/// The one set of limits every vehicle profile is checked against (files, the command line
/// and the gRPC service alike). The bounds are generous for real robots and keep every
/// derived quantity finite and every request's work bounded: a 0.01 rad/s² acceleration limit
/// already makes a 30 m path last minutes.
pub const FIELD_RANGES: [FieldRange; 9] = [
    range("gauge", 0.01, 100.0, "must be within [0.01, 100] m", |v| {
        v.gauge
    }),
    range(
        "contact_length",
        1e-4,
        100.0,
        "must be within [0.0001, 100] m",
        |v| v.contact_length,
    ),
    range(
        "sprocket_radius",
        0.001,
        10.0,
        "must be within [0.001, 10] m",
        |v| v.sprocket_radius,
    ),
    range("weight", 0.1, 1e7, "must be within [0.1, 1e7] N", |v| {
        v.weight
    }),
    range("friction", 0.01, 10.0, "must be within [0.01, 10]", |v| {
        v.friction
    }),
    range(
        "footprint_length",
        0.01,
        100.0,
        "must be within [0.01, 100] m",
        |v| v.footprint_length,
    ),
    range(
        "footprint_width",
        0.01,
        100.0,
        "must be within [0.01, 100] m",
        |v| v.footprint_width,
    ),
    range(
        "max_sprocket_speed",
        0.01,
        1e4,
        "must be within [0.01, 1e4] rad/s",
        |v| v.max_sprocket_speed,
    ),
    range(
        "max_sprocket_accel",
        0.01,
        1e5,
        "must be within [0.01, 1e5] rad/s²",
        |v| v.max_sprocket_accel,
    ),
];

pub(crate) const fn range<T>(
    field: &'static str,
    min: f64,
    max: f64,
    allowed: &'static str,
    value: fn(&T) -> f64,
) -> FieldRange<T> {
    FieldRange {
        field,
        min,
        max,
        allowed,
        value,
    }
}

/// The embedded default profile (Table 1 of the paper), as TOML text.
pub const DEFAULT_VEHICLE_TOML: &str = include_str!("default_vehicle.toml");

/// A tracked vehicle, in SI units. Construct with [`Vehicle::from_toml_str`],
/// [`Vehicle::from_file`] or [`Vehicle::default`]; all of them validate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Human-readable name.
    pub name: String,
    /// Always [`VehicleKind::Tracked`]; the key may be left out.
    #[serde(default, skip_serializing_if = "VehicleKind::is_tracked")]
    pub kind: VehicleKind,
    /// Track gauge `d`: distance between the left and right track centre lines (m).
    pub gauge: f64,
    /// Contact length `b`: distance between the first and last axle (m).
    pub contact_length: f64,
    /// Sprocket (and wheel) radius `r` (m).
    pub sprocket_radius: f64,
    /// Axles per track `k` in the multiple-wheels-drive model (count, >= 1).
    pub axles: u32,
    /// Vehicle weight `W` (N).
    pub weight: f64,
    /// Effective Coulomb friction coefficient `mu` (dimensionless).
    pub friction: f64,
    /// Collision footprint length along body x (m), centred at `footprint_offset`.
    #[serde(default = "default_footprint_length")]
    pub footprint_length: f64,
    /// Collision footprint width along body y (m), centred on the body x axis.
    #[serde(default = "default_footprint_width")]
    pub footprint_width: f64,
    /// Where the footprint's centre lies along body x from the body origin (m, positive:
    /// ahead). 0 centres the footprint on the origin; a robot whose pose is reported at
    /// another point (a sensor mount, an axle) sets it.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub footprint_offset: f64,
    /// Largest sprocket speed magnitude (rad/s).
    #[serde(default = "default_max_sprocket_speed")]
    pub max_sprocket_speed: f64,
    /// Largest sprocket angular acceleration magnitude (rad/s²).
    #[serde(default = "default_max_sprocket_accel")]
    pub max_sprocket_accel: f64,
    /// Turning constants measured on the robot (`trackplan model calibrate`); when set, the
    /// fitted turning model uses them instead of fitting `c1..c4` to this profile's physics.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turning: Option<MeasuredTurning>,
}

fn is_zero(value: &f64) -> bool {
    *value == 0.0
}

fn default_footprint_length() -> f64 {
    0.8
}
fn default_footprint_width() -> f64 {
    0.6
}
fn default_max_sprocket_speed() -> f64 {
    20.0
}
fn default_max_sprocket_accel() -> f64 {
    10.0
}

/// Keys a profile must set (the others have defaults), with what each one is.
const REQUIRED_KEYS: [(&str, &str); 7] = [
    ("name", "a human-readable name, in quotes"),
    ("gauge", "track gauge d, m"),
    ("contact_length", "contact length b, m"),
    ("sprocket_radius", "sprocket radius r, m"),
    ("axles", "axles per track k, a whole number"),
    ("weight", "vehicle weight W, N"),
    ("friction", "Coulomb friction coefficient mu"),
];

/// Why a vehicle profile was rejected. `file` is the profile's path when it was read from a
/// file, `None` for text given directly.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum VehicleError {
    /// The TOML text does not parse, or a key has the wrong type or is unknown.
    #[error("{}: {message}", place(.file, Some((*.line, *.column))))]
    Parse {
        /// The profile's path, if read from a file.
        file: Option<String>,
        /// 1-based line of the offending text.
        line: usize,
        /// 1-based column (characters) of the offending text.
        column: usize,
        /// What is wrong, on one line.
        message: String,
    },
    /// A required key is absent.
    #[error("{}: required key `{key}` is missing: add a line `{key} = <value>` ({meaning})", place(.file, None))]
    MissingKey {
        /// The profile's path, if read from a file.
        file: Option<String>,
        /// The TOML key.
        key: &'static str,
        /// What the key is, with its unit.
        meaning: &'static str,
    },
    /// The file could not be read.
    #[error("cannot read vehicle profile {path}: {message}")]
    Io {
        /// The path that was tried.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// The `kind` key names no vehicle kind.
    #[error("{}: `kind` = {found} is not a vehicle kind: use \"tracked\" or \"tricycle\"", place(.file, None))]
    UnknownKind {
        /// The profile's path, if read from a file.
        file: Option<String>,
        /// The value found, as TOML.
        found: String,
    },
    /// A tricycle profile where only a tracked vehicle will do.
    #[error("{}: a tricycle profile; this needs a tracked vehicle (kind = \"tracked\")", place(.file, None))]
    NotTracked {
        /// The profile's path, if read from a file.
        file: Option<String>,
    },
    /// A field has a value outside its valid range.
    #[error("vehicle field `{field}` = {value} is invalid: {reason}")]
    Invalid {
        /// The TOML key.
        field: &'static str,
        /// The offending value (shortest round-trip form, exponent notation for very large
        /// or small numbers).
        value: String,
        /// What a valid value looks like.
        reason: &'static str,
    },
    /// A profile file whose values are invalid.
    #[error("{path}: {source}")]
    InFile {
        /// The profile's path.
        path: String,
        /// The invalid field.
        source: Box<VehicleError>,
    },
}

/// Where a profile error is: `path:line:column`, or `vehicle profile, line L, column C`.
fn place(file: &Option<String>, at: Option<(usize, usize)>) -> String {
    match (file, at) {
        (Some(f), Some((l, c))) => format!("{f}:{l}:{c}"),
        (Some(f), None) => f.clone(),
        (None, Some((l, c))) => format!("vehicle profile, line {l}, column {c}"),
        (None, None) => "vehicle profile".to_string(),
    }
}

/// 1-based line and column (characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line_start = before.rfind('\n').map_or(0, |k| k + 1);
    (
        1 + before.matches('\n').count(),
        1 + before[line_start..].chars().count(),
    )
}

impl Default for Vehicle {
    /// Table 1 of the paper (the embedded TOML).
    fn default() -> Self {
        Self::from_toml_str(DEFAULT_VEHICLE_TOML).expect("embedded default vehicle is valid")
    }
}

impl Vehicle {
    /// Parses and validates a profile from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, VehicleError> {
        Self::parse(text, None)
    }

    /// Reads, parses and validates a profile from a TOML file; errors name the file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, VehicleError> {
        read_profile(path.as_ref(), Self::parse)
    }

    pub(crate) fn parse(text: &str, file: Option<&str>) -> Result<Self, VehicleError> {
        if kind_of(&parse_table(text, file)?, file)? != VehicleKind::Tracked {
            return Err(VehicleError::NotTracked {
                file: file.map(str::to_string),
            });
        }
        let v: Vehicle = parse_toml(text, file, &REQUIRED_KEYS)?;
        v.validate()?;
        Ok(v)
    }

    /// Loads `path` if given, else the built-in default.
    pub fn load_or_default(path: Option<&Path>) -> Result<Self, VehicleError> {
        match path {
            Some(p) => Self::from_file(p),
            None => Ok(Self::default()),
        }
    }

    /// Checks every field; the first violation is returned, naming the field.
    pub fn validate(&self) -> Result<(), VehicleError> {
        check_name_and_kind(
            &self.name,
            self.kind,
            VehicleKind::Tracked,
            "a tracked profile has kind = \"tracked\" or no kind",
        )?;
        for range in &FIELD_RANGES {
            range.check(self)?;
        }
        if self.axles == 0 {
            return Err(VehicleError::Invalid {
                field: "axles",
                value: "0".into(),
                reason: "a track needs at least one axle",
            });
        }
        if self.axles > MAX_AXLES {
            return Err(VehicleError::Invalid {
                field: "axles",
                value: self.axles.to_string(),
                reason: "must be at most 4096",
            });
        }
        if self.footprint_length < self.contact_length {
            return Err(invalid(
                "footprint_length",
                self.footprint_length,
                "must be at least contact_length (the tracks lie inside the footprint)",
            ));
        }
        if !(self.footprint_offset.is_finite()
            && 2.0 * self.footprint_offset.abs() <= self.footprint_length - self.contact_length)
        {
            return Err(invalid(
                "footprint_offset",
                self.footprint_offset,
                "must be finite and keep the tracks inside the footprint: |footprint_offset| <= (footprint_length - contact_length) / 2",
            ));
        }
        if self.footprint_width < self.gauge {
            return Err(invalid(
                "footprint_width",
                self.footprint_width,
                "must be at least gauge (the tracks lie inside the footprint)",
            ));
        }
        if let Some(t) = &self.turning {
            t.validate(self.gauge, self.contact_length)?;
        }
        Ok(())
    }

    /// Mass `m = W / g` (kg).
    pub fn mass(&self) -> f64 {
        self.weight / GRAVITY
    }

    /// Largest track surface speed `r * max_sprocket_speed` (m/s).
    pub fn max_track_speed(&self) -> f64 {
        self.sprocket_radius * self.max_sprocket_speed
    }

    /// The profile as TOML text (round-trips through [`Vehicle::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a vehicle always serialises")
    }
}

/// Reads the profile file at `path` and parses it with `parse`; a value error is wrapped
/// with the file's path, and bytes that are not UTF-8 text are reported where they start.
pub(crate) fn read_profile<T>(
    path: &Path,
    parse: impl FnOnce(&str, Option<&str>) -> Result<T, VehicleError>,
) -> Result<T, VehicleError> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| VehicleError::Io {
        path: shown.clone(),
        message: e.to_string(),
    })?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        let (line, column) = line_column(
            std::str::from_utf8(&bytes[..e.valid_up_to()]).unwrap_or(""),
            e.valid_up_to(),
        );
        VehicleError::Parse {
            file: Some(shown.clone()),
            line,
            column,
            message: format!(
                "not a TOML vehicle profile: byte 0x{:02x} is not UTF-8 text",
                bytes[e.valid_up_to()]
            ),
        }
    })?;
    parse(text, Some(shown.as_str())).map_err(|e| match e {
        invalid @ VehicleError::Invalid { .. } => VehicleError::InFile {
            path: shown,
            source: Box::new(invalid),
        },
        other => other,
    })
}

/// Parses a profile so each failure says the right thing: TOML syntax, types and unknown
/// keys with their line and column, a missing `required` key by name and meaning.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    file: Option<&str>,
    required: &[(&'static str, &'static str)],
) -> Result<T, VehicleError> {
    let table = parse_table(text, file)?;
    toml::from_str(text).map_err(|e| {
        // serde reports a missing field only after every present key parsed: name it (and
        // its meaning) rather than point at line 1.
        let missing = required.iter().find(|(k, _)| !table.contains_key(*k));
        match missing {
            Some(&(key, meaning)) if e.message().starts_with("missing field") => {
                VehicleError::MissingKey {
                    file: file.map(str::to_string),
                    key,
                    meaning,
                }
            }
            _ => toml_error(text, file, &e),
        }
    })
}

/// The profile as a TOML table, or where its syntax is wrong.
pub(crate) fn parse_table(text: &str, file: Option<&str>) -> Result<toml::Table, VehicleError> {
    toml::from_str(text).map_err(|e| toml_error(text, file, &e))
}

fn toml_error(text: &str, file: Option<&str>, e: &toml::de::Error) -> VehicleError {
    let (line, column) = line_column(text, e.span().map_or(0, |s| s.start));
    VehicleError::Parse {
        file: file.map(str::to_string),
        line,
        column,
        message: one_line(e.message()),
    }
}

/// Checks what every profile has: a name of at most [`MAX_NAME_CHARS`] characters and the
/// kind `expected` (`reason` says which).
pub(crate) fn check_name_and_kind(
    name: &str,
    kind: VehicleKind,
    expected: VehicleKind,
    reason: &'static str,
) -> Result<(), VehicleError> {
    let chars = name.chars().count();
    if chars > MAX_NAME_CHARS {
        return Err(VehicleError::Invalid {
            field: "name",
            value: format!("{chars} characters"),
            reason: "must be at most 128 characters",
        });
    }
    if kind != expected {
        return Err(VehicleError::Invalid {
            field: "kind",
            value: kind.to_string(),
            reason,
        });
    }
    Ok(())
}

pub(crate) fn invalid(field: &'static str, value: f64, reason: &'static str) -> VehicleError {
    VehicleError::Invalid {
        field,
        // Debug: the shortest round-trip form, and 1e308 rather than 309 digits.
        value: format!("{value:?}"),
        reason,
    }
}

/// Parser messages span lines; the CLI prints one line.
fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_table_1() {
        let v = Vehicle::default();
        assert_eq!(
            (v.gauge, v.contact_length, v.sprocket_radius, v.axles),
            (0.5, 0.7, 0.05, 8)
        );
        assert_eq!((v.weight, v.friction), (600.0, 0.6));
        assert_eq!((v.footprint_length, v.footprint_width), (0.8, 0.6));
        assert_eq!((v.max_sprocket_speed, v.max_sprocket_accel), (20.0, 10.0));
    }

    #[test]
    fn optional_keys_take_their_defaults() {
        let v = Vehicle::from_toml_str(
            "name='x'\ngauge=0.5\ncontact_length=0.7\nsprocket_radius=0.05\naxles=8\nweight=600\nfriction=0.6\n",
        )
        .unwrap();
        assert_eq!(v.footprint_length, 0.8);
        assert_eq!(v.max_sprocket_speed, 20.0);
    }

    #[test]
    fn toml_round_trip_is_exact() {
        let v = Vehicle::default();
        assert_eq!(Vehicle::from_toml_str(&v.to_toml_string()).unwrap(), v);
    }
}
