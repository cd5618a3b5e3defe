//! References in closed form for the controller tests.

use trackplan::geometry::Pose2;
use trackplan::path::Direction;
use trackplan::profile::Reference;

/// The reference at time `t` (s) moving at body speed `v` (m/s) and yaw rate `w` (rad/s)
/// from the origin along +x: a circle, a line (`w = 0`) or a pivot in place (`v = 0`).
pub fn unicycle_reference(v: f64, w: f64, t: f64) -> Reference {
    let yaw = w * t;
    let (x, y) = if w == 0.0 {
        (v * t, 0.0)
    } else {
        ((v / w) * yaw.sin(), (v / w) * (1.0 - yaw.cos()))
    };
    Reference {
        t,
        pose: Pose2::new(x, y, yaw),
        v,
        w,
        dv: 0.0,
        dw: 0.0,
        curvature: if v == 0.0 { 0.0 } else { w / v },
        direction: (v != 0.0).then(|| Direction::of(v)),
        segment: 0,
        travelled: v.abs() * t,
        side_slip: 0.0,
    }
}
