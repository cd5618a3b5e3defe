//! The robot's collision footprint: an oriented rectangle whose centre lies on the body x axis
//! at `offset` from the body origin (the reference point poses describe: the point the
//! planner moves and the controller tracks), plus a cover of discs used for cheap clearance
//! bounds. A robot whose reference point is not the middle of its outline (one referenced
//! at an axle, or whose odometry frame sits off-centre) has a non-zero offset; everything
//! measured *about the reference point* (radii, corner speeds) accounts for it.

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
    /// The offset puts the body origin outside the rectangle, or is not finite.
    #[error("footprint offset {offset} m is invalid: it must be finite and at most half the length ({half_length} m), so the body origin lies within the footprint")]
    InvalidOffset {
        /// Rectangle centre along body x (m).
        offset: f64,
        /// Half the footprint length (m).
        half_length: f64,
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

/// A `length` x `width` rectangle with its centre at `offset` along body x from the body
/// origin, long side along body x when `length >= width`.
#[derive(Debug, Clone, PartialEq)]
pub struct Footprint {
    half_length: f64,
    half_width: f64,
    offset: f64,
    /// [`Footprint::circumscribed_radius`], read by every swept-check sample.
    circumscribed: f64,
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
            offset: 0.0,
            circumscribed: (0.5 * length).hypot(0.5 * width),
            cover: cover_discs(length, width, 0.02),
        })
    }

    /// This footprint with its centre at `offset` (m) along body x from the body origin
    /// (positive: ahead of it); `|offset|` at most half the length.
    pub fn with_offset(mut self, offset: f64) -> Result<Self, FootprintError> {
        if !(offset.is_finite() && offset.abs() <= self.half_length) {
            return Err(FootprintError::InvalidOffset {
                offset,
                half_length: self.half_length,
            });
        }
        let shift = offset - self.offset;
        for d in &mut self.cover {
            d.offset_x += shift;
        }
        self.offset = offset;
        self.circumscribed = (self.half_length + offset.abs()).hypot(self.half_width);
        Ok(self)
    }

    /// The vehicle's `footprint_length` x `footprint_width` at its `footprint_offset`. Fails
    /// only for a vehicle built field by field with a bad side or offset (validated profiles
    /// never do).
    pub fn from_vehicle(vehicle: &Vehicle) -> Result<Self, FootprintError> {
        Self::new(vehicle.footprint_length, vehicle.footprint_width)?
            .with_offset(vehicle.footprint_offset)
    }

    /// This footprint grown by `margin` (m, >= 0) on every side, at the same offset.
    pub fn grown(&self, margin: f64) -> Result<Self, FootprintError> {
        Self::new(self.length() + 2.0 * margin, self.width() + 2.0 * margin)?
            .with_offset(self.offset)
    }

    /// The rectangle centre's offset along body x from the body origin (m).
    pub fn offset(&self) -> f64 {
        self.offset
    }

    /// The pose of the rectangle's centre when the body origin is at `pose`.
    #[inline]
    pub fn centre(&self, pose: Pose2) -> Pose2 {
        if self.offset == 0.0 {
            return pose;
        }
        self.centre_trig(pose, pose.yaw.sin_cos())
    }

    /// [`Footprint::centre`] given `(sin, cos)` of the pose's heading.
    #[inline]
    pub(crate) fn centre_trig(&self, pose: Pose2, (s, c): crate::geometry::Trig) -> Pose2 {
        if self.offset == 0.0 {
            return pose;
        }
        Pose2::new(pose.x + c * self.offset, pose.y + s * self.offset, pose.yaw)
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

    /// Radius of the smallest circle about the body origin that holds the rectangle (m):
    /// half the diagonal when the offset is 0.
    #[inline]
    pub fn circumscribed_radius(&self) -> f64 {
        self.circumscribed
    }

    /// Radius of the largest circle about the body origin inside the rectangle (m): half the
    /// shorter side when the offset is 0.
    pub fn inscribed_radius(&self) -> f64 {
        (self.half_length - self.offset.abs()).min(self.half_width)
    }

    /// [`Footprint::inscribed_radius`] about the rectangle's own centre (m).
    pub(crate) fn centred_inscribed_radius(&self) -> f64 {
        self.half_length.min(self.half_width)
    }

    /// Discs whose union covers the rectangle (body frame, about the body origin).
    pub fn cover(&self) -> &[CoverDisc] {
        &self.cover
    }

    /// World corners at `pose`, counter-clockwise from front-left.
    pub fn corners(&self, pose: Pose2) -> [Point2; 4] {
        self.corners_trig(pose, pose.yaw.sin_cos())
    }

    /// [`Footprint::corners`] given `(sin, cos)` of the pose's heading.
    #[inline]
    pub(crate) fn corners_trig(&self, pose: Pose2, (s, c): crate::geometry::Trig) -> [Point2; 4] {
        let (l, w, o) = (self.half_length, self.half_width, self.offset);
        let at = |x: f64, y: f64| Point2::new(pose.x + c * x - s * y, pose.y + s * x + c * y);
        [at(o + l, w), at(o - l, w), at(o - l, -w), at(o + l, -w)]
    }

    /// True when world point `p` lies in the rectangle at `pose` grown by `margin` (m) on
    /// every side.
    #[inline]
    pub fn contains(&self, pose: Pose2, p: Point2, margin: f64) -> bool {
        let b = pose.to_body(p);
        (b.x - self.offset).abs() <= self.half_length + margin
            && b.y.abs() <= self.half_width + margin
    }

    /// Distance (m) from world point `p` to the rectangle at `pose`; 0 inside.
    pub fn distance_to(&self, pose: Pose2, p: Point2) -> f64 {
        let b = pose.to_body(p);
        let outside_x = ((b.x - self.offset).abs() - self.half_length).max(0.0);
        let outside_y = (b.y.abs() - self.half_width).max(0.0);
        outside_x.hypot(outside_y)
    }

    /// Largest speed of any footprint point per unit of arc length of the body origin along
    /// a motion of signed `curvature` (1/m): `max |(1 - k y, k x)|` over the corners, body
    /// frame about the origin (dimensionless).
    pub fn corner_speed_per_metre(&self, curvature: f64) -> f64 {
        let k = curvature.abs();
        (1.0 + k * self.half_width).hypot(k * (self.half_length + self.offset.abs()))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_is_zero_inside_and_euclidean_outside() {
        let f = Footprint::new(0.8, 0.6).unwrap();
        let pose = Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2);
        // Body x is world +y: the 0.8 m side runs along y.
        assert_eq!(f.distance_to(pose, Point2::new(1.0, 2.3)), 0.0);
        assert!((f.distance_to(pose, Point2::new(1.0, 3.0)) - 0.6).abs() < 1e-12);
        assert!((f.distance_to(pose, Point2::new(2.0, 2.0)) - 0.7).abs() < 1e-12);
        // Off a corner: (0.3, 0.4) beyond it is 0.5 away.
        let corner = Point2::new(1.0 + 0.3 + 0.3, 2.0 + 0.4 + 0.4);
        assert!((f.distance_to(pose, corner) - 0.5).abs() < 1e-12);
        // 0.1 m ahead, the rectangle's far end moves 0.1 m closer to a point ahead.
        let ahead = f.with_offset(0.1).unwrap();
        assert!((ahead.distance_to(pose, Point2::new(1.0, 3.0)) - 0.5).abs() < 1e-12);
    }
}
