//! Seeded, composable perturbations of the simulated vehicle, and the noise source.

use crate::geometry::Pose2;
use std::str::FromStr;
use thiserror::Error;

/// Differences between the vehicle the plan was made for and the one simulated. Every field
/// defaults to "none"; any combination may be set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Perturbations {
    /// Centre-of-mass offset from the geometric centre, body x forward (m).
    pub com_x: f64,
    /// Centre-of-mass offset, body y left (m).
    pub com_y: f64,
    /// Friction coefficient factor (dimensionless, > 0; 0.7 is 30 % less).
    pub friction_scale: f64,
    /// Sprocket radius factor (dimensionless, > 0; 1.03 is 3 % larger than the plan assumes).
    pub radius_scale: f64,
    /// Initial pose offset to the left of the start pose, in its body frame (m).
    pub start_lateral: f64,
    /// Initial heading offset (rad, CCW).
    pub start_heading: f64,
    /// Pose-measurement noise: standard deviation of x and y (m); the heading gets the same
    /// number in radians (0.01 m and 0.01 rad = 0.57°).
    pub noise: f64,
}

impl Default for Perturbations {
    fn default() -> Self {
        Self {
            com_x: 0.0,
            com_y: 0.0,
            friction_scale: 1.0,
            radius_scale: 1.0,
            start_lateral: 0.0,
            start_heading: 0.0,
            noise: 0.0,
        }
    }
}

impl Perturbations {
    /// The documented perturbed case (docs/profile-control.md): centre of mass 0.1 m forward,
    /// friction -30 %, sprocket radius +3 %, start 0.2 m to the left and 10° off.
    pub fn reference_case() -> Self {
        Self {
            com_x: 0.1,
            friction_scale: 0.7,
            radius_scale: 1.03,
            start_lateral: 0.2,
            start_heading: 10f64.to_radians(),
            ..Self::default()
        }
    }

    /// The start pose the simulated vehicle really has.
    pub fn start_pose(&self, planned: Pose2) -> Pose2 {
        let p = planned.transform_point(0.0, self.start_lateral);
        Pose2::new(p.x, p.y, planned.yaw + self.start_heading)
    }

    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), PerturbError> {
        let checks = [
            ("com", self.com_x, self.com_x.is_finite()),
            ("com", self.com_y, self.com_y.is_finite()),
            (
                "friction",
                self.friction_scale,
                self.friction_scale.is_finite() && self.friction_scale > 0.0,
            ),
            (
                "radius",
                self.radius_scale,
                self.radius_scale.is_finite() && self.radius_scale > 0.0,
            ),
            ("start", self.start_lateral, self.start_lateral.is_finite()),
            ("start", self.start_heading, self.start_heading.is_finite()),
            (
                "noise",
                self.noise,
                self.noise.is_finite() && self.noise >= 0.0,
            ),
        ];
        match checks.iter().find(|c| !c.2) {
            Some(&(key, value, _)) => Err(PerturbError::Invalid { key, value }),
            None => Ok(()),
        }
    }
}

/// Why a perturbation spec was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PerturbError {
    /// An unknown key.
    #[error("unknown perturbation `{0}`; expected com, friction, radius, start or noise")]
    UnknownKey(String),
    /// A value that is not a number (or not `A/B` where two are needed).
    #[error("perturbation `{key}` has value `{value}`, expected {expected}")]
    BadValue {
        /// The key.
        key: String,
        /// The text given.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A value out of range.
    #[error("perturbation `{key}` = {value} is out of range")]
    Invalid {
        /// The key.
        key: &'static str,
        /// The value.
        value: f64,
    },
}

impl FromStr for Perturbations {
    type Err = PerturbError;

    /// Parses `com=0.1[/DY],friction=0.7,radius=1.03,start=0.2/10,noise=0.01` (any subset, any
    /// order): centre-of-mass offset forward [and left] (m), friction and radius factors,
    /// start offset left (m) / heading (degrees), noise (m and rad).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut p = Perturbations::default();
        for item in s.split(',').map(str::trim).filter(|i| !i.is_empty()) {
            let (key, value) = item.split_once('=').ok_or_else(|| PerturbError::BadValue {
                key: item.to_string(),
                value: String::new(),
                expected: "key=value",
            })?;
            let pair = |expected| parse_pair(key, value, expected);
            match key.trim() {
                "com" => (p.com_x, p.com_y) = pair("metres, or forward/left metres")?,
                "friction" => p.friction_scale = parse_one(key, value)?,
                "radius" => p.radius_scale = parse_one(key, value)?,
                "start" => {
                    let (lateral, degrees) = pair("lateral metres[/degrees]")?;
                    p.start_lateral = lateral;
                    p.start_heading = degrees.to_radians();
                }
                "noise" => p.noise = parse_one(key, value)?,
                other => return Err(PerturbError::UnknownKey(other.to_string())),
            }
        }
        p.validate()?;
        Ok(p)
    }
}

fn parse_one(key: &str, value: &str) -> Result<f64, PerturbError> {
    value.trim().parse().map_err(|_| PerturbError::BadValue {
        key: key.to_string(),
        value: value.to_string(),
        expected: "a number",
    })
}

/// `A` or `A/B` (missing `B` is 0).
fn parse_pair(key: &str, value: &str, expected: &'static str) -> Result<(f64, f64), PerturbError> {
    let bad = || PerturbError::BadValue {
        key: key.to_string(),
        value: value.to_string(),
        expected,
    };
    let mut parts = value.split('/').map(|x| x.trim().parse::<f64>());
    let a = parts.next().ok_or_else(bad)?.map_err(|_| bad())?;
    let b = match parts.next() {
        Some(b) => b.map_err(|_| bad())?,
        None => 0.0,
    };
    if parts.next().is_some() {
        return Err(bad());
    }
    Ok((a, b))
}

/// A small seeded generator (SplitMix64) with Gaussian samples by Box–Muller: the same seed
/// gives the same run on every platform.
#[derive(Debug, Clone)]
pub struct Noise {
    state: u64,
    spare: Option<f64>,
}

impl Noise {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed,
            spare: None,
        }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `(0, 1]`.
    fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64
    }

    /// A standard normal sample.
    pub fn gaussian(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}
