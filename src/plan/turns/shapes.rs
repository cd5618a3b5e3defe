//! The candidate shapes of a fitted turn (see the parent module): between two lines, from a
//! run's start and to its end, and the root finding that lands them.

use super::{Fit, Fitter, GRID, MIN_SLIDE_GAIN, MIN_TURN, SCAN};
use crate::geometry::{Point2, Pose2};
use crate::plan::segment::Segment;
use crate::plan::smooth::MIN_PIECE;

/// Unit vector of travel along a line (its heading, reversed when driven backwards).
fn travel_dir(s: &Segment) -> Point2 {
    let d = f64::from(s.direction());
    Point2::new(d * s.start.yaw.cos(), d * s.start.yaw.sin())
}

fn dot(a: Point2, b: Point2) -> f64 {
    a.x * b.x + a.y * b.y
}

fn minus(a: Pose2, b: Pose2) -> Point2 {
    Point2::new(a.x - b.x, a.y - b.y)
}

/// A chain of `(length, curvature, curvature_end)` pieces from `start`, zero lengths left out
/// (none at all when a number is not finite).
fn chain(start: Pose2, pieces: &[(f64, f64, f64)], direction: i8) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::with_capacity(pieces.len());
    for &(length, k0, k1) in pieces {
        if !(length.is_finite() && k0.is_finite() && k1.is_finite()) {
            return Vec::new();
        }
        if length <= 0.0 {
            continue;
        }
        let from = out.last().map_or(start, Segment::end);
        out.push(Segment::transition(from, length, k0, k1, direction));
    }
    out
}

/// A line of `length` (m) from `start`, if it has any length.
fn piece(start: Pose2, length: f64, direction: i8) -> Option<Segment> {
    (length > 0.0).then(|| Segment::drive(start, length, 0.0, direction))
}

/// The candidate whose turn starts `slide` (m) past the end of `line_a` (before it when
/// negative; `None`: at the run's start) and ends `land` (m) past the start of `line_b`
/// (`None`: at the run's end).
fn fit(
    line_a: Option<(Segment, f64)>,
    turn: Vec<Segment>,
    line_b: Option<(Segment, f64)>,
) -> Option<Fit> {
    let last = turn.last()?.end();
    let mut window = Vec::with_capacity(turn.len() + 2);
    let mut new_core = Vec::with_capacity(turn.len() + 2);
    let mut old_lines = [None, None];
    if let Some((a, slide)) = line_a {
        let kept = a.length() + slide.min(0.0);
        if kept < MIN_PIECE {
            return None;
        }
        window.push(Segment::drive(
            a.start,
            a.length() + slide,
            0.0,
            a.direction(),
        ));
        new_core.extend(piece(a.end(), slide, a.direction()));
        old_lines[0] = piece(a.pose_at(kept), -slide, a.direction());
    }
    window.extend(turn.iter().copied());
    new_core.extend(turn.iter().copied());
    if let Some((b, land)) = line_b {
        let rest = b.length() - land.max(0.0);
        if rest < MIN_PIECE {
            return None;
        }
        window.push(Segment::drive(last, b.length() - land, 0.0, b.direction()));
        new_core.extend(piece(last, -land, b.direction()));
        old_lines[1] = piece(b.start, land, b.direction());
    }
    Some(Fit {
        window,
        new_core,
        old_lines,
    })
}

/// What every candidate of one turn shares.
#[derive(Debug, Clone, Copy)]
pub(super) struct TurnShape {
    /// The heading change to make (rad, > 0).
    pub turn: f64,
    /// The curvature sign that makes it in `direction`.
    pub sign: f64,
    /// The clothoids' sharpness (1/m²).
    pub sigma: f64,
    /// Forward (1) or reverse (-1).
    pub direction: i8,
}

impl Fitter<'_> {
    /// Clothoid-arc-clothoid candidates between the first and last segment of `old` (lines).
    pub(super) fn between(&self, old: &[Segment], shape: TurnShape) -> Vec<Fit> {
        let TurnShape {
            turn,
            sign,
            sigma,
            direction: dir,
        } = shape;
        let (line_a, line_b) = (old[0], old[old.len() - 1]);
        let (t0, t1) = (travel_dir(&line_a), travel_dir(&line_b));
        let n1 = Point2::new(-t1.y, t1.x);
        let gain = dot(n1, t0);
        if gain.abs() < MIN_SLIDE_GAIN {
            return Vec::new();
        }
        let (p0, p1) = (line_a.end(), line_b.start);
        let top = self.limits.max_curvature.min((turn * sigma).sqrt());
        let mut out = Vec::new();
        for g in 0..GRID {
            // From an eighth of the top curvature to the top, evenly in log.
            let k = top * 8f64.powf(-(g as f64) / (GRID - 1) as f64);
            let clothoid = k / sigma;
            let kappa = sign * k;
            let pieces = [
                (clothoid, 0.0, kappa),
                ((turn / k - clothoid).max(0.0), kappa, kappa),
                (clothoid, kappa, 0.0),
            ];
            let Some(e) = chain(p0, &pieces, dir).last().map(Segment::end) else {
                continue;
            };
            // Sliding the start by `slide` along the line before moves the end by as much.
            let slide = -dot(n1, minus(e, p1)) / gain;
            let begin = Pose2::new(p0.x + slide * t0.x, p0.y + slide * t0.y, p0.yaw);
            let turn_segs = chain(begin, &pieces, dir);
            let Some(e) = turn_segs.last().map(Segment::end) else {
                continue;
            };
            let land = dot(t1, minus(e, p1));
            out.extend(fit(Some((line_a, slide)), turn_segs, Some((line_b, land))));
        }
        out
    }

    /// Candidates from the run's start (`old` ends with a line): a piece from curvature `k0`
    /// to `k1` (an arc when equal) then a clothoid of sharpness `sigma` to zero, `k0` at least
    /// `k1`; the lengths give the heading change, and `k0` is found for each `k1` so the end
    /// lands on the line, which then starts there.
    pub(super) fn first(&self, old: &[Segment], shape: TurnShape) -> Vec<Fit> {
        let TurnShape {
            turn,
            sign,
            sigma,
            direction: dir,
        } = shape;
        let start = old[0].start;
        let line_b = old[old.len() - 1];
        let t1 = travel_dir(&line_b);
        let n1 = Point2::new(-t1.y, t1.x);
        let p1 = line_b.start;
        let kmax = self.limits.max_curvature;
        let pieces = |k0: f64, k1: f64| {
            let out = k1 / sigma;
            let into = 2.0 * (turn - 0.5 * k1 * out) / (k0 + k1);
            [(into, sign * k0, sign * k1), (out, sign * k1, 0.0)]
        };
        let ends = |k0: f64, k1: f64| chain(start, &pieces(k0, k1), dir).last().map(Segment::end);
        let miss = |k0: f64, k1: f64| ends(k0, k1).map(|e| dot(n1, minus(e, p1)));
        let top = kmax.min((2.0 * turn * sigma).sqrt());
        let (found, _) = landings(miss, top, kmax);
        found
            .into_iter()
            .filter_map(|(k0, k1)| {
                let p = pieces(k0, k1);
                if p[0].0 < 0.0 || (k0 - k1) > self.steepest() * p[0].0 {
                    return None;
                }
                let turn_segs = chain(start, &p, dir);
                let land = dot(t1, minus(turn_segs.last()?.end(), p1));
                fit(None, turn_segs, Some((line_b, land)))
            })
            .collect()
    }

    /// The mirror of [`Self::first`] from a line (`old`'s first segment) to the run's end: a
    /// clothoid of sharpness `sigma` from zero to `k1`, then a piece from `k1` to `k2` (an
    /// arc when equal), `k2` at least `k1`. Near the path's end, also candidates that miss
    /// the end within the goal slack, and the line alone.
    pub(super) fn last(&self, old: &[Segment], shape: TurnShape) -> Vec<Fit> {
        let TurnShape {
            turn,
            sign,
            sigma,
            direction: dir,
        } = shape;
        let line_a = old[0];
        let goal = old[old.len() - 1].end();
        let t0 = travel_dir(&line_a);
        let n0 = Point2::new(-t0.y, t0.x);
        let p0 = line_a.end();
        let kmax = self.limits.max_curvature;
        let mut out: Vec<Fit> = Vec::new();
        if self.goal.is_some() {
            // The line alone, to the goal's foot on it; `best` checks the slack.
            let slide = dot(t0, minus(goal, p0));
            let kept = line_a.length() + slide;
            if kept >= MIN_PIECE {
                let line = Segment::drive(line_a.start, kept, 0.0, dir);
                let dropped = line_a.pose_at(kept.min(line_a.length()));
                out.push(Fit {
                    window: vec![line],
                    new_core: piece(p0, slide, dir).into_iter().collect(),
                    old_lines: [piece(dropped, -slide, dir), None],
                });
            }
        }
        if turn < MIN_TURN {
            return out;
        }
        let pieces = |k1: f64, k2: f64| {
            let into = k1 / sigma;
            let out = 2.0 * (turn - 0.5 * k1 * into) / (k1 + k2);
            [(into, 0.0, sign * k1), (out, sign * k1, sign * k2)]
        };
        let reach = |k1: f64, k2: f64| chain(p0, &pieces(k1, k2), dir).last().map(Segment::end);
        let miss = |k1: f64, k2: f64| reach(k1, k2).map(|e| dot(n0, minus(e, goal)));
        let top = kmax.min((2.0 * turn * sigma).sqrt());
        let (landed, scan) = landings(|tight, soft| miss(soft, tight), top, kmax);
        let mut found: Vec<(f64, f64)> = landed
            .into_iter()
            .map(|(tight, soft)| (soft, tight))
            .collect();
        if let Some(slack) = self.goal {
            // Ending near the goal: every scanned arc whose miss the slack covers.
            found.extend(
                scan.iter()
                    .filter(|(_, m)| m.abs() <= slack.position)
                    .map(|&(k, _)| (k, k)),
            );
        }
        out.extend(found.into_iter().filter_map(|(k1, k2)| {
            let p = pieces(k1, k2);
            if p[1].0 < 0.0 || (k2 - k1) > self.steepest() * p[1].0 {
                return None;
            }
            // The turn starts where the line before must end for it to reach the end.
            let slide = dot(t0, minus(goal, reach(k1, k2)?));
            let begin = Pose2::new(p0.x + slide * t0.x, p0.y + slide * t0.y, p0.yaw);
            fit(Some((line_a, slide)), chain(begin, &p, dir), None)
        }));
        out
    }
}

/// Two numbers: a curvature pair (1/m), or a curvature and its miss (1/m, m).
type Pair = (f64, f64);

/// The curvature pairs `(tight, soft)` (1/m) of a two-piece turn end that land: `miss(tight,
/// soft)` (m) is the lateral miss of the turn whose clothoid reaches `soft` and whose other
/// piece runs between `soft` and `tight`. First the arcs (`tight = soft`, over the [`GRID`]
/// up to `top`) where the miss crosses zero, then for every fourth grid curvature `soft` the
/// `tight` in `[soft, kmax]` where it does; with the scanned arcs and their misses.
fn landings(miss: impl Fn(f64, f64) -> Option<f64>, top: f64, kmax: f64) -> (Vec<Pair>, Vec<Pair>) {
    let (arcs, scan) = roots_and_scan(|k| miss(k, k), grid(top));
    let mut found: Vec<(f64, f64)> = arcs.into_iter().map(|k| (k, k)).collect();
    for soft in grid(top).step_by(4) {
        let tighter = (0..=SCAN).map(|g| soft + (kmax - soft) * g as f64 / SCAN as f64);
        found.extend(
            roots(|tight| miss(tight, soft), tighter)
                .into_iter()
                .map(|tight| (tight, soft)),
        );
    }
    (found, scan)
}

/// [`GRID`] curvatures from `top` (1/m) down to `top / 64`, evenly in log.
fn grid(top: f64) -> impl Iterator<Item = f64> {
    let n = GRID;
    (0..n).map(move |g| top * 64f64.powf(-(g as f64) / (n - 1) as f64))
}

/// The points (curvatures, 1/m) between consecutive `points` where `miss` (m) crosses
/// zero, by the Illinois method.
fn roots(miss: impl Fn(f64) -> Option<f64>, points: impl Iterator<Item = f64>) -> Vec<f64> {
    roots_and_scan(miss, points).0
}

/// [`roots`], and the scanned points with their misses.
fn roots_and_scan(
    miss: impl Fn(f64) -> Option<f64>,
    points: impl Iterator<Item = f64>,
) -> (Vec<f64>, Vec<(f64, f64)>) {
    let mut out = Vec::new();
    let mut scan = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    for k in points {
        let Some(m) = miss(k) else {
            prev = None;
            continue;
        };
        if m == 0.0 {
            out.push(k);
        } else if let Some((kp, mp)) = prev {
            if mp * m < 0.0 {
                out.extend(illinois(&miss, (kp, mp), (k, m)));
            }
        }
        prev = Some((k, m));
        scan.push((k, m));
    }
    (out, scan)
}

/// The root of `miss` between `a` and `b` (each `(k, miss(k))`, of opposite signs) to
/// 1e-10 m, by regula falsi with the Illinois halving; `None` if `miss` fails on the way.
fn illinois(miss: impl Fn(f64) -> Option<f64>, a: (f64, f64), b: (f64, f64)) -> Option<f64> {
    let ((mut ka, mut ma), (mut kb, mut mb)) = (a, b);
    for _ in 0..60 {
        let k = kb - mb * (kb - ka) / (mb - ma);
        let m = miss(k)?;
        if m.abs() < 1e-10 || (kb - ka).abs() <= 1e-15 * kb.abs() {
            return Some(k);
        }
        if m * mb < 0.0 {
            (ka, ma) = (kb, mb);
        } else {
            ma *= 0.5;
        }
        (kb, mb) = (k, m);
    }
    Some(kb)
}
