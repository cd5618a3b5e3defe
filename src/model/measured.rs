//! Turning constants measured on a robot rather than fitted to its MWD physics: the
//! optional `[turning]` table of a vehicle profile, written by `trackplan model calibrate`.

use super::vehicle::{invalid, range, FieldRange, VehicleError};
use serde::{Deserialize, Serialize};

/// The fitted model's constants as measured on the robot, plus the longitudinal offset of
/// the instantaneous centre of rotation that a load shift causes. With this table a profile's
/// fitted model uses these numbers instead of fitting `c1..c4` to the profile's physics.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasuredTurning {
    /// Gain on the ideal ICR distance, `R_y = c1 R_ydd + c2 sgn(R_ydd)` (dimensionless).
    pub c1: f64,
    /// Offset of the ICR distance (m).
    pub c2: f64,
    /// Gain on the ideal yaw rate, `w_z = c3 w_zdd` (dimensionless).
    pub c3: f64,
    /// Side-slip coefficient, `alpha = c4 v |v|` with `v = w_r - w_l` (rad per (rad/s)²).
    pub c4: f64,
    /// Where the vehicle turns about along body x (m, forward positive): the body origin then
    /// slides sideways at `-icr_offset w_z`. A centre of mass ahead of the geometric centre
    /// moves it forward.
    #[serde(default)]
    pub icr_offset: f64,
}

/// Generous physical bounds: a robot outside them is not the skid-steer the model describes,
/// and inside them every derived radius and speed stays finite.
const BOUNDS: [FieldRange<MeasuredTurning>; 5] = [
    range("turning.c1", 0.2, 20.0, "must be within [0.2, 20]", |t| {
        t.c1
    }),
    range(
        "turning.c2",
        -100.0,
        100.0,
        "must be within [-100, 100] m",
        |t| t.c2,
    ),
    range("turning.c3", 0.2, 1.5, "must be within [0.2, 1.5]", |t| {
        t.c3
    }),
    range(
        "turning.c4",
        -0.1,
        0.1,
        "must be within [-0.1, 0.1] rad per (rad/s)²",
        |t| t.c4,
    ),
    range(
        "turning.icr_offset",
        -100.0,
        100.0,
        "must be within [-100, 100] m",
        |t| t.icr_offset,
    ),
];

impl MeasuredTurning {
    /// Checks every constant; `gauge` and `contact_length` (m) are the profile's. The
    /// straight-line speed `c1 c3 r w` must be within half and one and a half of `r w`, the
    /// tightest arc (`w_l / w_r = 1/20`) must keep a positive radius, and the ICR must lie
    /// within the track contact.
    pub fn validate(&self, gauge: f64, contact_length: f64) -> Result<(), VehicleError> {
        for bound in &BOUNDS {
            bound.check(self)?;
        }
        // Straight ahead the tracks barely slip, so the speed is close to r w.
        let straight = self.c1 * self.c3;
        if !(0.5..=1.5).contains(&straight) {
            return Err(invalid(
                "turning.c1",
                self.c1,
                "with c3 gives a straight-line speed c1 c3 r w outside [0.5, 1.5] r w",
            ));
        }
        let q = super::fit::FitGrid::default().min_ratio();
        let tightest = self.c1 * 0.5 * gauge * (1.0 + q) / (1.0 - q) + self.c2;
        if tightest <= 0.01 * gauge {
            return Err(invalid(
                "turning.c2",
                self.c2,
                "leaves the tightest fitted arc without a positive radius (c1 R_ydd,min + c2 must exceed 1 % of the gauge)",
            ));
        }
        if self.icr_offset.abs() > 0.5 * contact_length {
            return Err(invalid(
                "turning.icr_offset",
                self.icr_offset,
                "must lie within the track contact (|icr_offset| <= contact_length / 2)",
            ));
        }
        Ok(())
    }
}
