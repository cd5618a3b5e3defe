//! Dubins paths (forward only): the six words LSL, RSR, LSR, RSL, RLR, LRL.
//!
//! Everything is solved in the start pose's body frame, scaled by the radius so the circles
//! are unit circles: the start is `(0, 0, 0)` with its left circle centred at `(0, 1)` and its
//! right circle at `(0, -1)`. The R-first words are the L-first words of the mirrored problem
//! `(x, -y, -phi)` (reflection y -> -y swaps Left and Right).
//!
//! Invalid input (radius not finite and positive, or a non-finite pose) gives `None`.

use super::path::{AnalyticPath, Steering};
use crate::geometry::Pose2;
use std::f64::consts::{PI, TAU};

/// The six Dubins words, in the order [`dubins_all`] returns them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DubinsWord {
    /// Left, straight, left.
    Lsl,
    /// Right, straight, right.
    Rsr,
    /// Left, straight, right.
    Lsr,
    /// Right, straight, left.
    Rsl,
    /// Right, left, right.
    Rlr,
    /// Left, right, left.
    Lrl,
}

impl DubinsWord {
    /// All six words in [`dubins_all`] order.
    pub const ALL: [DubinsWord; 6] = [
        DubinsWord::Lsl,
        DubinsWord::Rsr,
        DubinsWord::Lsr,
        DubinsWord::Rsl,
        DubinsWord::Rlr,
        DubinsWord::Lrl,
    ];

    /// The word as text, e.g. `"LSL"`.
    pub fn name(self) -> &'static str {
        match self {
            DubinsWord::Lsl => "LSL",
            DubinsWord::Rsr => "RSR",
            DubinsWord::Lsr => "LSR",
            DubinsWord::Rsl => "RSL",
            DubinsWord::Rlr => "RLR",
            DubinsWord::Lrl => "LRL",
        }
    }

    fn steerings(self) -> [Steering; 3] {
        use Steering::{Left as L, Right as R, Straight as S};
        match self {
            DubinsWord::Lsl => [L, S, L],
            DubinsWord::Rsr => [R, S, R],
            DubinsWord::Lsr => [L, S, R],
            DubinsWord::Rsl => [R, S, L],
            DubinsWord::Rlr => [R, L, R],
            DubinsWord::Lrl => [L, R, L],
        }
    }
}

/// Angle in `[0, 2 pi)`.
fn positive_angle(a: f64) -> f64 {
    let w = crate::geometry::positive_angle(a);
    if w >= TAU {
        0.0
    } else {
        w
    }
}

/// Goal in the start's body frame divided by the radius, and the heading change (rad).
pub(crate) fn normalized_goal(start: Pose2, goal: Pose2, radius: f64) -> Option<(f64, f64, f64)> {
    if !(radius.is_finite() && radius > 0.0 && start.is_finite() && goal.is_finite()) {
        return None;
    }
    let body = start.to_body(goal.position());
    Some((body.x / radius, body.y / radius, goal.yaw - start.yaw))
}

/// L+S+L+ on unit circles: normalised lengths `(t, u, v)`, always exists.
fn lsl(x: f64, y: f64, phi: f64) -> [f64; 3] {
    // Centre of the goal's left circle relative to the start's left circle (0, 1).
    let (cx, cy) = (x - phi.sin(), y + phi.cos() - 1.0);
    let t = positive_angle(cy.atan2(cx));
    [t, cx.hypot(cy), positive_angle(phi - t)]
}

/// L+S+R+ on unit circles (inner tangent); needs the circle centres at least 2 apart.
fn lsr(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    // Centre of the goal's right circle relative to the start's left circle.
    let (cx, cy) = (x + phi.sin(), y - phi.cos() - 1.0);
    let centre_distance_sq = cx * cx + cy * cy;
    if centre_distance_sq < 4.0 {
        return None;
    }
    let u = (centre_distance_sq - 4.0).sqrt();
    // The crossing tangent leaves the left circle rotated by atan2(2, u) from the centre line.
    let t = positive_angle(cy.atan2(cx) + 2.0f64.atan2(u));
    Some([t, u, positive_angle(t - phi)])
}

/// L+R+L+ on unit circles: the shorter of the two middle circles tangent to both left
/// circles; needs the circle centres at most 4 apart.
fn lrl(x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    let (c2x, c2y) = (x - phi.sin(), y + phi.cos());
    let (dx, dy) = (c2x, c2y - 1.0);
    let centre_distance = dx.hypot(dy);
    if centre_distance > 4.0 {
        return None;
    }
    let theta = dy.atan2(dx);
    let spread = (centre_distance / 4.0).acos();
    let mut best: Option<[f64; 3]> = None;
    for g in [spread, -spread] {
        // Middle (right) circle centre, 2 from the start's left circle centre (0, 1).
        let (mx, my) = (2.0 * (theta + g).cos(), 1.0 + 2.0 * (theta + g).sin());
        // On a left circle at polar angle a the heading is a + pi/2; on a right one a - pi/2.
        let t = positive_angle(theta + g + PI / 2.0);
        let psi = (c2y - my).atan2(c2x - mx);
        let u = positive_angle(theta + g + PI - psi);
        let v = positive_angle(phi - psi + PI / 2.0);
        let candidate = [t, u, v];
        let better = match best {
            None => true,
            Some(b) => b.iter().sum::<f64>() > candidate.iter().sum::<f64>(),
        };
        if better {
            best = Some(candidate);
        }
    }
    best
}

/// Normalised lengths of one word for the normalised goal `(x, y, phi)`.
fn solve_word(word: DubinsWord, x: f64, y: f64, phi: f64) -> Option<[f64; 3]> {
    match word {
        DubinsWord::Lsl => Some(lsl(x, y, phi)),
        DubinsWord::Rsr => Some(lsl(x, -y, -phi)),
        DubinsWord::Lsr => lsr(x, y, phi),
        DubinsWord::Rsl => lsr(x, -y, -phi),
        DubinsWord::Lrl => lrl(x, y, phi),
        DubinsWord::Rlr => lrl(x, -y, -phi),
    }
}

/// The path of one Dubins `word` from `start` to `goal` on circles of `radius` metres, or
/// `None` if that word cannot connect them (or the input is invalid).
pub fn dubins_word(
    word: DubinsWord,
    start: Pose2,
    goal: Pose2,
    radius: f64,
) -> Option<AnalyticPath> {
    let (x, y, phi) = normalized_goal(start, goal, radius)?;
    let lengths = solve_word(word, x, y, phi)?;
    Some(AnalyticPath::from_normalized(
        word.name(),
        &word.steerings(),
        &lengths,
        radius,
    ))
}

/// Every Dubins word from `start` to `goal` (radius in metres), in [`DubinsWord::ALL`] order;
/// `None` where the word does not exist. All `None` for invalid input.
pub fn dubins_all(start: Pose2, goal: Pose2, radius: f64) -> [Option<AnalyticPath>; 6] {
    DubinsWord::ALL.map(|word| dubins_word(word, start, goal, radius))
}

/// The shortest forward-only path from `start` to `goal` with turning `radius` metres, or
/// `None` for invalid input (radius not finite and positive, or a non-finite pose).
/// Allocation-free.
pub fn dubins_shortest(start: Pose2, goal: Pose2, radius: f64) -> Option<AnalyticPath> {
    let (x, y, phi) = normalized_goal(start, goal, radius)?;
    let (word, lengths) = shortest_normalized(x, y, phi);
    Some(AnalyticPath::from_normalized(
        word.name(),
        &word.steerings(),
        &lengths,
        radius,
    ))
}

/// Shortest word and its normalised lengths for a normalised goal.
fn shortest_normalized(x: f64, y: f64, phi: f64) -> (DubinsWord, [f64; 3]) {
    let mut best = (DubinsWord::Lsl, lsl(x, y, phi));
    for word in &DubinsWord::ALL[1..] {
        if let Some(lengths) = solve_word(*word, x, y, phi) {
            if lengths.iter().sum::<f64>() < best.1.iter().sum::<f64>() {
                best = (*word, lengths);
            }
        }
    }
    best
}

/// Length (in radii) of the shortest Dubins path to the normalised goal `(x, y, phi)`.
pub(crate) fn shortest_normalized_length(x: f64, y: f64, phi: f64) -> f64 {
    shortest_normalized(x, y, phi).1.iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_ahead_is_a_pure_straight() {
        let path = dubins_shortest(Pose2::new(0.0, 0.0, 0.0), Pose2::new(5.0, 0.0, 0.0), 1.0)
            .expect("valid input");
        assert!((path.length() - 5.0).abs() < 1e-12);
        assert_eq!(path.segments().len(), 1);
    }

    #[test]
    fn invalid_radius_or_pose_gives_none() {
        let a = Pose2::new(0.0, 0.0, 0.0);
        assert!(dubins_shortest(a, a, 0.0).is_none());
        assert!(dubins_shortest(a, a, f64::NAN).is_none());
        assert!(dubins_shortest(a, Pose2::new(f64::INFINITY, 0.0, 0.0), 1.0).is_none());
    }
}
