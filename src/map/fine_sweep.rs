//! A swept check for tight spots: exact down to a gap of [`MIN_GAP`].
//!
//! The map's [`CollisionChecker::motion_free`] checks the footprint grown by half its step
//! (1.25 cm at most), so it rejects every motion that starts, passes or ends within 1.25 cm
//! of an obstacle. A MovingAI start at a cell centre next to a wall, with a diagonal heading,
//! is often 5 mm from it: no motion at all can leave. This check keeps the same covering
//! argument with an adaptive step. At each sample `k` it finds a radius `r_k` the footprint
//! is free by (the clearance lower bound, or the largest margin of a halving ladder that the
//! exact grown-rectangle test accepts). Every footprint point moves at most the corner travel
//! `t` between samples `k` and `k + 1`, so when `r_k + r_{k+1} >= t` each intermediate
//! footprint lies within `r_k` of sample `k` or within `r_{k+1}` of sample `k + 1`: the
//! swept area is covered by free sets. The step is halved until that holds; a motion whose
//! free radius falls below [`MIN_GAP`] is rejected.
//!
//! Guarantee: `true` means the swept area is free (no false "free"). It may answer `false`
//! only for motions passing within [`MIN_GAP`] of an obstacle, or needing more than
//! [`MAX_SAMPLES`] samples.

use super::motion::{finite, sweep_extent};
use super::CollisionChecker;
use crate::geometry::{Pose2, Shape};

/// Smallest free radius the fine check works with (m): motions passing closer are rejected.
/// MovingAI starts at cell centres can be 0.04 mm from a wall (a 0.8 m x 0.6 m body at a
/// diagonal heading spans 0.49996 m from its centre); leaving them needs gaps that small.
pub(crate) const MIN_GAP: f64 = 1e-5;

/// Most samples one fine check takes; a motion needing more (grazing an obstacle by
/// micrometres over a long way) is rejected.
pub(crate) const MAX_SAMPLES: usize = 4096;

impl CollisionChecker {
    /// True when the swept footprint along `shape` from `start` is free, exact down to a gap
    /// of [`MIN_GAP`] (see the module docs): [`CollisionChecker::motion_free`] first, then the
    /// adaptive check where that was too conservative. Non-finite input is never free.
    pub fn motion_free_fine(&self, start: Pose2, shape: &Shape) -> bool {
        self.motion_free(start, shape) || adaptive_free(self, start, shape)
    }
}

/// Corner travel between the exact pose tests that reject colliding motions cheaply (m).
const PROBE_STEP: f64 = 0.05;

/// A radius (m, >= `MIN_GAP`) by which the footprint at `pose` is free, or `None` when it is
/// not free by `MIN_GAP`. The margin ladder halves from `hint` (the previous sample's radius
/// doubled, since neighbouring samples have similar radii).
pub(crate) fn free_radius(checker: &CollisionChecker, pose: Pose2, hint: f64) -> Option<f64> {
    // Largest margin asked of the exact test: beyond it the normal check already decides.
    let max_margin = 0.5 * checker.sweep_step();
    let quick = checker.quick_clearance(pose).0;
    if quick >= max_margin {
        return Some(quick);
    }
    let mut margin = hint.clamp(MIN_GAP, max_margin);
    while margin >= MIN_GAP {
        if margin <= quick || checker.pose_free_with_margin(pose, margin) {
            return Some(margin.max(quick));
        }
        margin *= 0.5;
    }
    None
}

fn adaptive_free(checker: &CollisionChecker, start: Pose2, shape: &Shape) -> bool {
    checker
        .slip_scales(shape)
        .iter()
        .all(|&scale| adaptive_free_at(checker, start, shape, scale))
}

/// The adaptive check at one slip scale (see [`CollisionChecker::slip_scales`]).
fn adaptive_free_at(checker: &CollisionChecker, start: Pose2, shape: &Shape, scale: f64) -> bool {
    if !finite(start, shape) {
        return false;
    }
    let ext = sweep_extent(shape);
    let speed = checker.point_speed(shape);
    // Most motions the normal check rejects really collide: find that with a few exact
    // pose tests before walking finely.
    let probes = (ext * speed / PROBE_STEP).ceil().max(1.0);
    let mut k = probes;
    while k >= 0.0 {
        if !checker.pose_free(checker.footprint_pose_scaled(start, shape, ext * k / probes, scale))
        {
            return false;
        }
        k -= 1.0;
    }
    let mut u = 0.0;
    let Some(mut r) = free_radius(
        checker,
        checker.footprint_pose_scaled(start, shape, 0.0, scale),
        0.5 * checker.sweep_step(),
    ) else {
        return false;
    };
    let mut samples = 0usize;
    while u < ext {
        samples += 1;
        if samples > MAX_SAMPLES {
            return false;
        }
        // Try a step the two radii may cover, halving until they do.
        let mut travel = 2.0 * r;
        loop {
            let next = (u + travel / speed).min(ext);
            let t = (next - u) * speed;
            match free_radius(
                checker,
                checker.footprint_pose_scaled(start, shape, next, scale),
                2.0 * r,
            ) {
                Some(r2) if r + r2 >= t => {
                    u = next;
                    r = r2;
                    break;
                }
                _ if travel < MIN_GAP => return false,
                _ => travel *= 0.5,
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Direction;
    use crate::map::{Cell, Footprint, MapHandle, MapLimits, OccupancyGrid};

    /// A drive of signed `length` (m, negative backs up) along `curvature` (1/m).
    fn arc(curvature: f64, length: f64) -> Shape {
        Shape::arc(length.abs(), curvature, Direction::of(length))
    }

    /// A 4 m x 4 m map at 0.1 m with a wall at x >= 2 m.
    fn wall() -> CollisionChecker {
        let mut g = OccupancyGrid::filled(
            40,
            40,
            0.1,
            Pose2::default(),
            Cell::Free,
            MapLimits::default(),
        )
        .unwrap();
        for j in 0..40 {
            for i in 20..40 {
                g.set(i, j, Cell::Occupied);
            }
        }
        CollisionChecker::new(MapHandle::new(g), Footprint::new(0.8, 0.6).unwrap())
    }

    #[test]
    fn leaves_a_wall_it_starts_5_mm_from() {
        let c = wall();
        // Front edge 5 mm from the wall, facing it; backing away is free.
        let start = Pose2::new(2.0 - 0.405, 1.0, 0.0);
        assert!(c.pose_free(start));
        let back = arc(0.0, -0.3);
        assert!(
            !c.motion_free(start, &back),
            "the normal check is conservative here"
        );
        assert!(c.motion_free_fine(start, &back));
        // Driving into it is not.
        assert!(!c.motion_free_fine(start, &arc(0.0, 0.01)));
    }

    #[test]
    fn a_smaller_sweep_step_accepts_what_the_default_rejects() {
        let c = wall();
        let start = Pose2::new(2.0 - 0.405, 1.0, 0.0);
        let back = arc(0.0, -0.3);
        assert!(!c.motion_free(start, &back));
        // Half of a 5 mm step is within the 5 mm gap: the normal check accepts.
        let fine = c.clone().with_sweep_step(0.005).unwrap();
        assert_eq!(fine.sweep_step(), 0.005);
        assert!(fine.motion_free(start, &back));
        assert!(!fine.motion_free(start, &arc(0.0, 0.01)), "into the wall");
        for bad in [f64::NAN, 0.0, -0.01, 1.0] {
            assert!(c.clone().with_sweep_step(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn sliding_along_a_wall_at_2_mm_is_free_and_every_pose_is() {
        let c = wall();
        // Side 2 mm from the wall, driving parallel to it.
        let start = Pose2::new(2.0 - 0.302, 1.0, std::f64::consts::FRAC_PI_2);
        assert!(c.motion_free_fine(start, &arc(0.0, 1.5)));
        // Turning towards the wall while sliding hits it within a few degrees.
        let turn = arc(-2.0, 0.2);
        assert!(!c.motion_free_fine(start, &turn));
        // Independent: every pose along the turn at 1 mm steps, some collides.
        let hit = (0..=200).any(|k| !c.pose_free(turn.pose_at(start, k as f64 * 1e-3)));
        assert!(hit);
    }

    #[test]
    fn accepted_motions_have_every_dense_pose_free() {
        // Random short motions near the wall: whenever the fine check accepts, every pose at
        // 1 mm (or 0.05 degree) spacing passes the exact pose test.
        let c = wall();
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut accepted = 0;
        for _ in 0..400 {
            let yaw = rnd() * std::f64::consts::TAU;
            let reach = 0.4 * yaw.cos().abs() + 0.3 * yaw.sin().abs();
            let start = Pose2::new(2.0 - reach - rnd() * 0.02, 1.0 + rnd() * 2.0, yaw);
            if !c.pose_free(start) {
                continue;
            }
            let shape = if rnd() < 0.3 {
                Shape::Pivot {
                    angle: (rnd() - 0.5) * 0.6,
                }
            } else {
                arc((rnd() - 0.5) * 4.0, (rnd() - 0.5) * 0.6)
            };
            if c.motion_free_fine(start, &shape) {
                accepted += 1;
                let ext = shape.extent();
                let step = match shape {
                    Shape::Pivot { .. } => 0.05f64.to_radians(),
                    Shape::Drive { .. } => 1e-3,
                };
                let n = (ext / step).ceil() as usize;
                for k in 0..=n {
                    let p = shape.pose_at(start, ext * k as f64 / n.max(1) as f64);
                    assert!(c.pose_free(p), "{shape:?} collides at {p:?}");
                }
            }
        }
        assert!(accepted > 50, "{accepted}");
    }
}
