//! The fitted closed-form turning model (eqs. 21, 22, 27) and its inverse.
//!
//! With `R_ydd`, `w_zdd` the ideal values and `v = w_r - w_l`:
//! `R_y = c1 R_ydd + c2 sgn(R_ydd)`, `w_z = c3 w_zdd`, `alpha = c4 v |v|`.
//! The paper fits `w_r > w_l > 0`; mirror symmetry (swap tracks: `R_y -> -R_y`,
//! `alpha -> -alpha`) and reversal symmetry (negate both: `w_z -> -w_z`, `R_y` kept,
//! `alpha -> -alpha`) extend it to every same-direction command, which is why `c2` carries
//! the sign of `R_ydd` and `alpha` the sign of `w_z`.

use super::ddv;
use super::fit::{fit, FitCoefficients, FitGrid};
use super::kind::{check_limit, ModelError, ModelKind};
use super::measured::MeasuredTurning;
use super::motion::{BodyMotion, SprocketSpeeds};
use super::vehicle::Vehicle;

/// The fitted model bound to a vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FittedModel {
    /// The coefficients.
    pub coefficients: FitCoefficients,
    /// Track gauge `d` (m).
    pub gauge: f64,
    /// Sprocket radius `r` (m).
    pub sprocket_radius: f64,
    /// Sprocket speed limit (rad/s).
    pub max_sprocket_speed: f64,
    /// Smallest slow/fast sprocket ratio in the fit data (dimensionless, in [0, 1)); commands
    /// below it would extrapolate toward counter-rotation and are outside the domain.
    pub min_speed_ratio: f64,
    /// Longitudinal position of the instantaneous centre of rotation (m, body x): the body
    /// origin slides sideways at `-icr_offset w_z`. Zero for the MWD fit (uniform loads).
    pub icr_offset: f64,
}

impl FittedModel {
    /// The model with `coefficients`, valid over the speed ratios that `grid` covered.
    pub fn new(vehicle: &Vehicle, coefficients: FitCoefficients, grid: &FitGrid) -> Self {
        Self {
            coefficients,
            gauge: vehicle.gauge,
            sprocket_radius: vehicle.sprocket_radius,
            max_sprocket_speed: vehicle.max_sprocket_speed,
            min_speed_ratio: grid.min_ratio(),
            icr_offset: 0.0,
        }
    }

    /// The profile's fitted model: its measured `[turning]` constants when it has them, else
    /// `c1..c4` fitted to its MWD physics over the paper's grid (about a millisecond).
    pub fn for_vehicle(vehicle: &Vehicle) -> Result<Self, ModelError> {
        Ok(match &vehicle.turning {
            Some(measured) => Self::measured(vehicle, measured),
            None => {
                let grid = FitGrid::default();
                Self::new(vehicle, fit(vehicle, &grid)?.coefficients, &grid)
            }
        })
    }

    /// The model with constants measured on the robot, valid over the default grid's ratios.
    pub fn measured(vehicle: &Vehicle, measured: &MeasuredTurning) -> Self {
        let coefficients = FitCoefficients {
            c1: measured.c1,
            c2: measured.c2,
            c3: measured.c3,
            c4: measured.c4,
        };
        Self {
            icr_offset: measured.icr_offset,
            ..Self::new(vehicle, coefficients, &FitGrid::default())
        }
    }

    /// Smallest `|R_ydd|` in the domain (m): `(d/2)(1 + q)/(1 - q)` for the ratio `q`.
    fn min_ideal_icr(&self) -> f64 {
        let q = self.min_speed_ratio;
        0.5 * self.gauge * (1.0 + q) / (1.0 - q)
    }

    /// Body motion for `s`.
    pub fn forward(&self, s: SprocketSpeeds) -> Result<BodyMotion, ModelError> {
        check_limit(s, self.max_sprocket_speed)?;
        let (slow, fast) = if s.left.abs() <= s.right.abs() {
            (s.left, s.right)
        } else {
            (s.right, s.left)
        };
        if fast == 0.0 {
            return Ok(BodyMotion::default());
        }
        let ratio = slow / fast;
        if ratio < self.min_speed_ratio - 1e-12 {
            return Err(ModelError::OutsideDomain {
                model: ModelKind::Fitted,
                left: s.left,
                right: s.right,
                reason: if ratio < 0.0 {
                    "counter-rotating tracks are a pivot, not a fitted arc"
                } else {
                    "the slow/fast track ratio is below the fitted range"
                },
            });
        }
        Ok(self.motion(s))
    }

    /// The closed forms for `s` without the domain checks, for replaying logged commands:
    /// below the fitted ratios they extrapolate, and counter-rotating tracks get the fitted
    /// yaw gain (as [`Self::pivot`] assumes) and the speed `c3 c1 r (w_l + w_r) / 2`.
    pub fn motion(&self, s: SprocketSpeeds) -> BodyMotion {
        let c = self.coefficients;
        let r = self.sprocket_radius;
        let diff = s.right - s.left;
        let yaw_rate = c.c3 * ddv::yaw_rate(self.gauge, r, s);
        // v_x = w_z R_y, written so it stays finite as the path straightens.
        let forward_speed = c.c3 * c.c1 * r * 0.5 * (s.left + s.right)
            + c.c3 * c.c2 * r * diff.abs() / self.gauge * (s.left + s.right).signum();
        if s.left * s.right < 0.0 {
            // Counter-rotation: no ICR outside the tracks, so neither the offset c2 nor the
            // dynamic slip of the arcs applies.
            return BodyMotion {
                forward_speed: c.c3 * c.c1 * r * 0.5 * (s.left + s.right),
                lateral_speed: -self.icr_offset * yaw_rate,
                yaw_rate,
            };
        }
        let alpha = c.c4 * diff * diff.abs();
        BodyMotion {
            forward_speed,
            lateral_speed: -forward_speed * alpha.tan() - self.icr_offset * yaw_rate,
            yaw_rate,
        }
    }

    /// Sprockets for curvature `kappa = 1 / R_y` (1/m) at forward speed `speed` (m/s).
    pub fn inverse(&self, curvature: f64, speed: f64) -> Result<SprocketSpeeds, ModelError> {
        let c = self.coefficients;
        let r = self.sprocket_radius;
        if curvature == 0.0 || speed == 0.0 {
            let w = speed / (c.c1 * c.c3 * r);
            return check_limit(SprocketSpeeds::new(w, w), self.max_sprocket_speed);
        }
        let icr = 1.0 / curvature;
        // Invert R_y = c1 R_ydd + c2 sgn(R_ydd).
        let ideal_icr = icr.signum() * (icr.abs() - c.c2) / c.c1;
        let yaw_rate = curvature * speed;
        let diff = yaw_rate * self.gauge / (c.c3 * r);
        let sum = 2.0 * ideal_icr * diff / self.gauge;
        let s = SprocketSpeeds::new(0.5 * (sum - diff), 0.5 * (sum + diff));
        check_limit(s, self.max_sprocket_speed)
    }

    /// Pivot with the fitted yaw gain: `w_z = c3 r (w_r - w_l) / d` with `w_l = -w_r`.
    /// The paper fits same-direction tracks only; the MWD physics confirms the gain holds
    /// for pivots to within a few percent (tested).
    pub fn pivot(&self, yaw_rate: f64) -> Result<SprocketSpeeds, ModelError> {
        let w = yaw_rate * self.gauge / (2.0 * self.coefficients.c3 * self.sprocket_radius);
        check_limit(SprocketSpeeds::new(-w, w), self.max_sprocket_speed)
    }

    /// `1 / (c1 R_ydd,min + c2)` (1/m).
    pub fn max_curvature(&self) -> f64 {
        1.0 / (self.coefficients.c1 * self.min_ideal_icr() + self.coefficients.c2)
    }
}
