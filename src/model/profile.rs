//! Vehicle profiles of either kind: `kind = "tracked"` (the default when the key is absent)
//! or `kind = "tricycle"`, read from the same TOML files, command line options and service
//! calls.

use super::tricycle_profile::Tricycle;
use super::vehicle::{parse_table, read_profile, Vehicle, VehicleError};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

/// Which kind of vehicle a profile describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VehicleKind {
    /// Skid-steer: two tracks of driven wheels, commanded by sprocket speeds.
    #[default]
    Tracked,
    /// Three wheels: one front wheel that steers and drives, two passive rear wheels.
    Tricycle,
}

impl VehicleKind {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            VehicleKind::Tracked => "tracked",
            VehicleKind::Tricycle => "tricycle",
        }
    }

    /// True for [`VehicleKind::Tracked`].
    pub fn is_tracked(&self) -> bool {
        *self == VehicleKind::Tracked
    }
}

impl fmt::Display for VehicleKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The `kind` key of a profile's table: absent means tracked.
pub(crate) fn kind_of(
    table: &toml::Table,
    file: Option<&str>,
) -> Result<VehicleKind, VehicleError> {
    match table.get("kind") {
        None => Ok(VehicleKind::Tracked),
        Some(toml::Value::String(s)) if s == "tracked" => Ok(VehicleKind::Tracked),
        Some(toml::Value::String(s)) if s == "tricycle" => Ok(VehicleKind::Tricycle),
        Some(other) => Err(VehicleError::UnknownKind {
            file: file.map(str::to_string),
            found: other.to_string(),
        }),
    }
}

/// A vehicle profile of either kind.
#[derive(Debug, Clone, PartialEq)]
pub enum VehicleProfile {
    /// A tracked vehicle.
    Tracked(Vehicle),
    /// A front-steer tricycle.
    Tricycle(Tricycle),
}

impl Default for VehicleProfile {
    /// The built-in tracked vehicle (Table 1 of the tracked-vehicle paper).
    fn default() -> Self {
        VehicleProfile::Tracked(Vehicle::default())
    }
}

impl From<Vehicle> for VehicleProfile {
    fn from(v: Vehicle) -> Self {
        VehicleProfile::Tracked(v)
    }
}

impl From<Tricycle> for VehicleProfile {
    fn from(v: Tricycle) -> Self {
        VehicleProfile::Tricycle(v)
    }
}

impl VehicleProfile {
    /// Parses and validates a profile of either kind from TOML text.
    pub fn from_toml_str(text: &str) -> Result<Self, VehicleError> {
        Self::parse(text, None)
    }

    /// Reads, parses and validates a profile of either kind; errors name the file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, VehicleError> {
        read_profile(path.as_ref(), Self::parse)
    }

    /// Loads `path` if given, else the built-in tracked vehicle.
    pub fn load_or_default(path: Option<&Path>) -> Result<Self, VehicleError> {
        match path {
            Some(p) => Self::from_file(p),
            None => Ok(Self::default()),
        }
    }

    fn parse(text: &str, file: Option<&str>) -> Result<Self, VehicleError> {
        let table = parse_table(text, file)?;
        Ok(match kind_of(&table, file)? {
            VehicleKind::Tracked => VehicleProfile::Tracked(Vehicle::parse(text, file)?),
            VehicleKind::Tricycle => VehicleProfile::Tricycle(Tricycle::parse(text, file)?),
        })
    }

    /// Which kind it is.
    pub fn kind(&self) -> VehicleKind {
        match self {
            VehicleProfile::Tracked(_) => VehicleKind::Tracked,
            VehicleProfile::Tricycle(_) => VehicleKind::Tricycle,
        }
    }

    /// Its human-readable name.
    pub fn name(&self) -> &str {
        match self {
            VehicleProfile::Tracked(v) => &v.name,
            VehicleProfile::Tricycle(v) => &v.name,
        }
    }

    /// The tracked vehicle, if it is one.
    pub fn tracked(&self) -> Option<&Vehicle> {
        match self {
            VehicleProfile::Tracked(v) => Some(v),
            VehicleProfile::Tricycle(_) => None,
        }
    }

    /// The tricycle, if it is one.
    pub fn tricycle(&self) -> Option<&Tricycle> {
        match self {
            VehicleProfile::Tricycle(v) => Some(v),
            VehicleProfile::Tracked(_) => None,
        }
    }

    /// The collision rectangle `(length along body x, width, centre ahead of the reference
    /// point)` (m).
    pub fn footprint(&self) -> (f64, f64, f64) {
        match self {
            VehicleProfile::Tracked(v) => {
                (v.footprint_length, v.footprint_width, v.footprint_offset)
            }
            VehicleProfile::Tricycle(v) => {
                (v.footprint_length, v.footprint_width, v.footprint_offset)
            }
        }
    }

    /// The wheel speed limit (rad/s): per sprocket, or of the tricycle's drive wheel.
    pub fn max_wheel_speed(&self) -> f64 {
        match self {
            VehicleProfile::Tracked(v) => v.max_sprocket_speed,
            VehicleProfile::Tricycle(v) => v.max_drive_speed,
        }
    }

    /// The wheel acceleration limit (rad/s²): per sprocket, or of the tricycle's drive wheel.
    pub fn max_wheel_accel(&self) -> f64 {
        match self {
            VehicleProfile::Tracked(v) => v.max_sprocket_accel,
            VehicleProfile::Tricycle(v) => v.max_drive_accel,
        }
    }

    /// Top speed (m/s): the tracks' surface speed `r max_sprocket_speed`, or the tricycle's
    /// `r max_drive_speed` straight ahead.
    pub fn max_speed(&self) -> f64 {
        match self {
            VehicleProfile::Tracked(v) => v.max_track_speed(),
            VehicleProfile::Tricycle(v) => v.max_speed(),
        }
    }

    /// The profile as TOML text (round-trips through [`VehicleProfile::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        match self {
            VehicleProfile::Tracked(v) => v.to_toml_string(),
            VehicleProfile::Tricycle(v) => v.to_toml_string(),
        }
    }

    /// Checks every field of either kind.
    pub fn validate(&self) -> Result<(), VehicleError> {
        match self {
            VehicleProfile::Tracked(v) => v.validate(),
            VehicleProfile::Tricycle(v) => v.validate(),
        }
    }
}
