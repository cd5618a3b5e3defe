//! The bounds of a plan request, defined once: the library's validation
//! ([`crate::plan::PlanRequest::validate`]), the command line and the gRPC service all check
//! against these, and the service's messages name them. Vehicle bounds are
//! [`crate::model::FIELD_RANGES`]; sample periods are [`crate::profile::MIN_SAMPLE_PERIOD`] and
//! [`crate::profile::MAX_SAMPLE_PERIOD`].

/// Largest |x|, |y| of a start, goal or obstacle point (m):
/// [`crate::geometry::MAX_WORLD_COORDINATE`], far beyond any map (map origins are within
/// [`crate::map::MAX_COORDINATE`]).
pub const MAX_POSE_COORDINATE: f64 = crate::geometry::MAX_WORLD_COORDINATE;

/// Largest |yaw| of a start or goal (rad); larger values have lost their precision.
pub const MAX_YAW: f64 = 1e4;

/// Largest safety margin (m).
pub const MAX_SAFETY_MARGIN: f64 = 10.0;

/// Largest goal position tolerance (m).
pub const MAX_POSITION_TOLERANCE: f64 = 100.0;

/// Default largest number of extra obstacle points in one request (the service's
/// `max_obstacle_points`; the CLI's `--points` file).
pub const DEFAULT_MAX_OBSTACLE_POINTS: usize = 100_000;

/// True when `(x, y, yaw)` is finite and within the coordinate and yaw bounds.
pub fn pose_in_range(x: f64, y: f64, yaw: f64) -> bool {
    let coordinate = |v: f64| v.is_finite() && v.abs() <= MAX_POSE_COORDINATE;
    coordinate(x) && coordinate(y) && yaw.is_finite() && yaw.abs() <= MAX_YAW
}
