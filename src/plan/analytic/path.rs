//! The path type shared by Dubins and Reeds–Shepp: up to five constant-curvature segments.
//!
//! # Conventions
//!
//! - World frame x right, y up, yaw CCW from +x (rad). Body frame x forward, y left.
//! - A segment has a positive `length` (m) of travelled arc length `s` and a `direction`:
//!   `+1` drives forward along body +x, `-1` drives backward along body -x.
//! - Its signed curvature `kappa` (1/m) is `+1/radius` for [`Steering::Left`], `-1/radius`
//!   for [`Steering::Right`], `0` for [`Steering::Straight`], whatever the direction.
//! - Kinematics per unit of travelled arc length: `x' = direction * cos(yaw)`,
//!   `y' = direction * sin(yaw)`, `yaw' = direction * kappa`. So steering Left in reverse turns
//!   the heading clockwise (yaw decreases) while the vehicle backs along the same left circle
//!   it would drive forward, exactly as in Reeds & Shepp (1990) and OMPL.

use crate::geometry::{wrap_angle, Direction, Pose2, Shape};
use std::fmt;

/// Steering of one segment: which way the vehicle's wheel (or track difference) points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Steering {
    /// Turn on a circle to the vehicle's left (positive curvature, CCW when driving forward).
    Left,
    /// Drive straight (zero curvature).
    Straight,
    /// Turn on a circle to the vehicle's right (negative curvature, CW when driving forward).
    Right,
}

impl Steering {
    /// The sign of the curvature: `+1` Left, `0` Straight, `-1` Right.
    pub fn curvature_sign(self) -> f64 {
        match self {
            Steering::Left => 1.0,
            Steering::Straight => 0.0,
            Steering::Right => -1.0,
        }
    }

    /// One-letter name: `L`, `S` or `R`.
    pub fn letter(self) -> char {
        match self {
            Steering::Left => 'L',
            Steering::Straight => 'S',
            Steering::Right => 'R',
        }
    }

    /// The mirror image (Left <-> Right), as under the reflection y -> -y.
    pub fn mirrored(self) -> Self {
        match self {
            Steering::Left => Steering::Right,
            Steering::Straight => Steering::Straight,
            Steering::Right => Steering::Left,
        }
    }
}

/// One constant-curvature piece of an [`AnalyticPath`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveSegment {
    /// Which circle (or line) the segment follows.
    pub steering: Steering,
    /// Travelled arc length, metres, always `> 0`.
    pub length: f64,
    /// `+1` forward (body +x), `-1` reverse (body -x).
    pub direction: i8,
}

impl CurveSegment {
    /// Signed curvature (1/m) for a turning `radius` (m): `+1/radius` Left, `-1/radius` Right,
    /// `0` Straight. The same for both directions; see the module docs for the kinematics.
    pub fn curvature(&self, radius: f64) -> f64 {
        self.steering.curvature_sign() / radius
    }

    /// Signed heading change over the whole segment (rad): `direction * curvature * length`.
    pub fn heading_change(&self, radius: f64) -> f64 {
        f64::from(self.direction) * self.curvature(radius) * self.length
    }

    /// The letter as the one motion vocabulary's shape: a line, or an arc of `radius` m.
    pub fn shape(&self, radius: f64) -> Shape {
        Shape::arc(
            self.length,
            self.curvature(radius),
            Direction::of(f64::from(self.direction)),
        )
    }

    /// The pose after travelling `s` metres (clamped to `[0, length]`) from `start` on a
    /// circle of `radius` metres: [`Shape::pose_at`] of [`Self::shape`].
    pub fn pose_at(&self, start: Pose2, radius: f64, s: f64) -> Pose2 {
        self.shape(radius).pose_at(start, s.clamp(0.0, self.length))
    }

    /// The pose at the end of the segment.
    pub fn end_pose(&self, start: Pose2, radius: f64) -> Pose2 {
        self.pose_at(start, radius, self.length)
    }
}

/// Most segments any Dubins or Reeds–Shepp word has.
pub const MAX_SEGMENTS: usize = 5;

/// A word's signed letters, e.g. `L+S+R-`, stored inline (no allocation).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct WordName {
    bytes: [u8; 2 * MAX_SEGMENTS],
    len: u8,
}

impl WordName {
    /// Builds the name from nominal letters and directions (at most [`MAX_SEGMENTS`]).
    pub(crate) fn new(steerings: &[Steering], directions: &[i8]) -> Self {
        let mut bytes = [0u8; 2 * MAX_SEGMENTS];
        let mut len = 0;
        for (steering, &direction) in steerings.iter().zip(directions).take(MAX_SEGMENTS) {
            bytes[len] = steering.letter() as u8;
            bytes[len + 1] = if direction >= 0 { b'+' } else { b'-' };
            len += 2;
        }
        Self {
            bytes,
            len: len as u8,
        }
    }

    /// The name as text, e.g. `"L+R-L+"`.
    pub fn as_str(&self) -> &str {
        std::str::from_utf8(&self.bytes[..usize::from(self.len)]).unwrap_or("?")
    }
}

impl fmt::Debug for WordName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl fmt::Display for WordName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Segments shorter than this fraction of the radius are dropped (they are numerical zeros).
const ZERO_SEGMENT: f64 = 1e-10;

/// A Dubins or Reeds–Shepp path: up to five segments on circles of one turning `radius`.
///
/// Holds no heap memory; copying it is cheap. Zero-length pieces of the nominal word are
/// dropped, so [`AnalyticPath::segments`] may be shorter than the word (even empty when start
/// and goal coincide); [`AnalyticPath::word`] keeps the nominal word.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalyticPath {
    segments: [CurveSegment; MAX_SEGMENTS],
    segment_count: u8,
    /// Turning radius of every arc, metres.
    pub radius: f64,
    /// Family name for debugging: a Dubins word (`"LSL"`) or a Reeds–Shepp family
    /// (`"C|C|C"`, `"CSC"`, `"CC|CC"`, `"C|C[pi/2]SC"`, ...).
    pub family: &'static str,
    /// The nominal signed word, e.g. `L+R-L+` (`+` forward, `-` reverse).
    pub word: WordName,
}

impl AnalyticPath {
    /// Builds a path from a word in normalised units: `lengths[i]` is the signed length of
    /// piece `i` divided by `radius` (negative = reverse); pieces with zero length are dropped.
    pub(crate) fn from_normalized(
        family: &'static str,
        steerings: &[Steering],
        lengths: &[f64],
        radius: f64,
    ) -> Self {
        let placeholder = CurveSegment {
            steering: Steering::Straight,
            length: 0.0,
            direction: 1,
        };
        let mut segments = [placeholder; MAX_SEGMENTS];
        let mut directions = [1i8; MAX_SEGMENTS];
        let mut count = 0;
        for (i, (&steering, &normalized)) in steerings.iter().zip(lengths).enumerate() {
            let direction = if normalized.is_sign_negative() { -1 } else { 1 };
            directions[i] = direction;
            if normalized.abs() > ZERO_SEGMENT {
                segments[count] = CurveSegment {
                    steering,
                    length: normalized.abs() * radius,
                    direction,
                };
                count += 1;
            }
        }
        let n = steerings.len().min(lengths.len());
        Self {
            segments,
            segment_count: count as u8,
            radius,
            family,
            word: WordName::new(&steerings[..n], &directions[..n]),
        }
    }

    /// The non-empty segments in travel order.
    pub fn segments(&self) -> &[CurveSegment] {
        &self.segments[..usize::from(self.segment_count)]
    }

    /// Total travelled length, metres (sum of segment lengths, forward and reverse).
    pub fn length(&self) -> f64 {
        self.segments().iter().map(|s| s.length).sum()
    }

    /// Travelled length in reverse, metres.
    pub fn reverse_length(&self) -> f64 {
        self.segments()
            .iter()
            .filter(|s| s.direction < 0)
            .map(|s| s.length)
            .sum()
    }

    /// Travelled length forward, metres.
    pub fn forward_length(&self) -> f64 {
        self.length() - self.reverse_length()
    }

    /// Number of direction switches (cusps) between consecutive segments.
    pub fn cusps(&self) -> usize {
        self.segments()
            .windows(2)
            .filter(|pair| pair[0].direction != pair[1].direction)
            .count()
    }

    /// Each segment with the pose where it starts, in travel order, for a path from `start`.
    pub fn segments_with_start(
        &self,
        start: Pose2,
    ) -> impl Iterator<Item = (Pose2, CurveSegment)> + '_ {
        let radius = self.radius;
        self.segments().iter().scan(start, move |pose, segment| {
            let segment_start = *pose;
            *pose = segment.end_pose(segment_start, radius);
            Some((segment_start, *segment))
        })
    }

    /// The pose after travelling `s` metres (clamped to `[0, length]`) from `start`;
    /// exact closed form per segment, yaw wrapped to `(-pi, pi]`.
    pub fn pose_at(&self, start: Pose2, s: f64) -> Pose2 {
        let mut remaining = s.max(0.0);
        let mut pose = start;
        for segment in self.segments() {
            if remaining <= segment.length {
                pose = segment.pose_at(pose, self.radius, remaining);
                return Pose2::new(pose.x, pose.y, wrap_angle(pose.yaw));
            }
            pose = segment.end_pose(pose, self.radius);
            remaining -= segment.length;
        }
        Pose2::new(pose.x, pose.y, wrap_angle(pose.yaw))
    }

    /// The pose at the end of the path driven from `start`, yaw wrapped to `(-pi, pi]`.
    pub fn end_pose(&self, start: Pose2) -> Pose2 {
        self.pose_at(start, f64::INFINITY)
    }

    /// Poses along the path from `start`, both ends and every segment joint (cusps included),
    /// consecutive poses at most `max_step` metres of travel apart. A non-positive or
    /// non-finite `max_step` yields just the segment joints.
    pub fn sample(&self, start: Pose2, max_step: f64) -> Vec<Pose2> {
        let wrap = |p: Pose2| Pose2::new(p.x, p.y, wrap_angle(p.yaw));
        let mut poses = vec![wrap(start)];
        for (segment_start, segment) in self.segments_with_start(start) {
            let pieces = if max_step > 0.0 && max_step.is_finite() {
                (segment.length / max_step).ceil().max(1.0) as usize
            } else {
                1
            };
            for k in 1..=pieces {
                let s = segment.length * k as f64 / pieces as f64;
                poses.push(wrap(segment.pose_at(segment_start, self.radius, s)));
            }
        }
        poses
    }
}

impl fmt::Display for AnalyticPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ({}), {:.3} m, radius {:.3} m",
            self.word,
            self.family,
            self.length(),
            self.radius
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn reverse_left_turns_heading_clockwise_on_the_left_circle() {
        let path = AnalyticPath::from_normalized("C", &[Steering::Left], &[-PI / 2.0], 2.0);
        let end = path.end_pose(Pose2::new(0.0, 0.0, 0.0));
        // Backing a quarter of the left circle (centre (0, 2)) ends at (-2, 2) facing -pi/2.
        assert!((end.x + 2.0).abs() < 1e-12 && (end.y - 2.0).abs() < 1e-12);
        assert!((end.yaw + PI / 2.0).abs() < 1e-12);
        assert_eq!(path.reverse_length(), PI);
    }

    #[test]
    fn cusps_and_cost_count_direction_switches() {
        let s = [Steering::Left, Steering::Straight, Steering::Right];
        let path = AnalyticPath::from_normalized("CSC", &s, &[1.0, -2.0, 0.5], 1.0);
        assert_eq!(path.cusps(), 2);
        assert!((path.length() - 3.5).abs() < 1e-12);
        assert_eq!(path.word.as_str(), "L+S-R+");
    }

    #[test]
    fn samples_are_spaced_by_at_most_the_step_and_hit_both_ends() {
        let s = [Steering::Right, Steering::Straight];
        let path = AnalyticPath::from_normalized("CS", &s, &[1.3, 2.2], 1.5);
        let start = Pose2::new(1.0, 2.0, 0.3);
        let poses = path.sample(start, 0.1);
        let end = path.end_pose(start);
        let last = poses[poses.len() - 1];
        assert!((last.x - end.x).abs() < 1e-12 && (last.y - end.y).abs() < 1e-12);
        for pair in poses.windows(2) {
            // Chord length never exceeds the travelled arc length.
            assert!(pair[0].position().distance(pair[1].position()) <= 0.1 + 1e-12);
        }
    }
}
