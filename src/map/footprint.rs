//! The robot's collision footprint: an oriented rectangle centred on the body origin, plus
//! a cover of discs used for cheap clearance bounds.

use crate::geometry::{Point2, Pose2};
use crate::model::Vehicle;
use thiserror::Error;

/// The largest number of cover discs; more buys little once the slack is below a cell.
const MAX_COVER_DISCS: usize = 16;

/// Why a footprint was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FootprintError {
    /// A side is not a finite positive length.
    #[error("footprint {length} m x {width} m is invalid: both sides must be finite and greater than zero")]
    InvalidSize {
        /// Length along body x (m).
        length: f64,
        /// Width along body y (m).
        width: f64,
    },
}

/// A disc in the body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoverDisc {
    /// Centre along body x (m).
    pub offset_x: f64,
    /// Centre along body y (m).
    pub offset_y: f64,
    /// Radius (m).
    pub radius: f64,
}

/// A `length` x `width` rectangle centred on the body origin, long side along body x when
/// `length >= width`.
#[derive(Debug, Clone, PartialEq)]
pub struct Footprint {
    half_length: f64,
    half_width: f64,
    cover: Vec<CoverDisc>,
}

impl Footprint {
    /// A footprint `length` (along body x, m) by `width` (along body y, m). The disc cover
    /// uses the fewest equal pieces (at most 16) whose discs stick out past the long sides
    /// by at most 2 cm; the two end discs stick out further past the short sides.
    pub fn new(length: f64, width: f64) -> Result<Self, FootprintError> {
        if !(length.is_finite() && width.is_finite() && length > 0.0 && width > 0.0) {
            return Err(FootprintError::InvalidSize { length, width });
        }
        Ok(Self {
            half_length: 0.5 * length,
            half_width: 0.5 * width,
            cover: cover_discs(length, width, 0.02),
        })
    }

    /// The vehicle's `footprint_length` x `footprint_width`. Fails only for a vehicle built
    /// field by field with a non-positive or non-finite side (validated profiles never do).
    pub fn from_vehicle(vehicle: &Vehicle) -> Result<Self, FootprintError> {
        Self::new(vehicle.footprint_length, vehicle.footprint_width)
    }

    /// Length along body x (m).
    pub fn length(&self) -> f64 {
        2.0 * self.half_length
    }

    /// Width along body y (m).
    pub fn width(&self) -> f64 {
        2.0 * self.half_width
    }

    /// Half the length (m).
    pub fn half_length(&self) -> f64 {
        self.half_length
    }

    /// Half the width (m).
    pub fn half_width(&self) -> f64 {
        self.half_width
    }

    /// Radius of the enclosing circle: half the diagonal (m).
    pub fn circumscribed_radius(&self) -> f64 {
        self.half_length.hypot(self.half_width)
    }

    /// Radius of the largest inscribed circle: half the shorter side (m).
    pub fn inscribed_radius(&self) -> f64 {
        self.half_length.min(self.half_width)
    }

    /// Discs whose union covers the rectangle (body frame).
    pub fn cover(&self) -> &[CoverDisc] {
        &self.cover
    }

    /// World corners at `pose`, counter-clockwise from front-left.
    pub fn corners(&self, pose: Pose2) -> [Point2; 4] {
        let (s, c) = pose.yaw.sin_cos();
        let (l, w) = (self.half_length, self.half_width);
        let at = |x: f64, y: f64| Point2::new(pose.x + c * x - s * y, pose.y + s * x + c * y);
        [at(l, w), at(-l, w), at(-l, -w), at(l, -w)]
    }

    /// True when world point `p` lies in the rectangle at `pose` grown by `margin` (m) on
    /// every side.
    #[inline]
    pub fn contains(&self, pose: Pose2, p: Point2, margin: f64) -> bool {
        let b = pose.to_body(p);
        b.x.abs() <= self.half_length + margin && b.y.abs() <= self.half_width + margin
    }

    /// Largest speed of any footprint point per unit of arc length along a motion of signed
    /// `curvature` (1/m): `max |(1 - k y, k x)|` over the corners (dimensionless).
    pub fn corner_speed_per_metre(&self, curvature: f64) -> f64 {
        let k = curvature.abs();
        (1.0 + k * self.half_width).hypot(k * self.half_length)
    }
}

/// Splits the rectangle along its long axis into equal pieces, each covered by its
/// circumscribed disc, using as few pieces as give an overhang <= `slack`.
fn cover_discs(length: f64, width: f64, slack: f64) -> Vec<CoverDisc> {
    let along_x = length >= width;
    let (long, short) = if along_x {
        (length, width)
    } else {
        (width, length)
    };
    let mut n = 1;
    while n < MAX_COVER_DISCS && 0.5 * (long / n as f64).hypot(short) - 0.5 * short > slack {
        n += 1;
    }
    let piece = long / n as f64;
    let radius = 0.5 * piece.hypot(short);
    (0..n)
        .map(|k| {
            let c = -0.5 * long + (k as f64 + 0.5) * piece;
            let (offset_x, offset_y) = if along_x { (c, 0.0) } else { (0.0, c) };
            CoverDisc {
                offset_x,
                offset_y,
                radius,
            }
        })
        .collect()
}
