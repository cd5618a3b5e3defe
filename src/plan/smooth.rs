//! The smoother: turns the search's lines and arcs into curvature-continuous drives.
//!
//! The path is cut into *runs*: maximal stretches driven in one direction without stopping
//! (between the ends, cusps and pivots, where the vehicle is at rest and curvature may jump).
//! A run's curvature `kappa(s)` is piecewise constant. The smoother replaces it by its moving
//! average over a window `w`: `kappa_w(s) = (K(s + w/2) - K(s - w/2)) / w` with `K` the
//! integral of `kappa` (continued straight past the run's ends). That is continuous and
//! piecewise linear, so every piece is a clothoid (a
//! [`crate::plan::SegmentKind::Transition`]) or an arc or line; it never exceeds the largest
//! |curvature| of the run; wiggles shorter than the window average out; and the heading
//! change is the run's own. The averaged curve ends a little off the run's end pose, so a
//! Newton solve on three parameters puts it back exactly: the run's
//! length scale and two curvature corrections `a1 sin(pi t) + a2 sin(2 pi t)` (`t = s / L`),
//! which vanish at the run's ends and keep the end curvatures.
//!
//! **Window.** A curvature step `dk` averaged over `w` becomes a ramp of sharpness `dk / w`.
//! At speed `v` the tracks must change speed at `|dw_j/dt| = |dg_j/dkappa| sharpness v²`, so
//! the sprocket acceleration limit `A` allows sharpness up to `A / (|dg/dkappa| v²)`. The
//! first window tried is the one whose steepest ramp is drivable at the vehicle's top speed
//! (from [`SmoothLimits::window_per_curvature`]); then half, a quarter and an eighth of it, then
//! [`LAST_WINDOW`]: the profile slows where a narrow window makes a ramp steep. A window is
//! accepted when its run is collision free (the fine swept check, side slip included), within
//! the curvature limit, has every piece at least [`MIN_PIECE`] long (knots closer than that are
//! merged into one that keeps the heading change), and costs at most [`COST_SLACK`] more than
//! the run it replaces under the one cost model (the last window is accepted on the first
//! three alone). A result with more curvature sign changes than the run had (the bump
//! correction can add an S-bend) is kept only if no narrower window gives one without. Runs
//! are cut into sections in the middle of long constant-curvature pieces; a section no window
//! fits is smoothed joint by joint, and a
//! joint that still fits no window (a path hugging an obstacle to the millimetre) keeps its
//! curvature step, which the profile then drives by slowing down.
//!
//! Pivots shorter than [`MIN_PIVOT`] are folded into the run they touch: the Newton solve
//! absorbs their heading change.

use super::budget::past;
use super::cost::{Arrival, CostModel};
use super::measures::sign_changes;
use super::segment::Segment;
use crate::geometry::{angle_diff, Pose2};
use crate::map::CollisionChecker;
use std::time::Instant;

/// Shortest drive piece the smoother emits (m): [`crate::plan::Tuning::min_piece`].
pub const MIN_PIECE: f64 = crate::plan::tuning::TUNING.min_piece;

/// Pivots turning less than this (rad) are folded into a neighbouring run:
/// [`crate::plan::Tuning::min_pivot`].
pub const MIN_PIVOT: f64 = crate::plan::tuning::TUNING.min_pivot;

/// Curvature differences (1/m) the smoother treats as none:
/// [`crate::plan::Tuning::kind_tolerance`].
pub const KIND_TOLERANCE: f64 = crate::plan::tuning::TUNING.kind_tolerance;

/// The narrowest window tried (m): [`crate::plan::Tuning::last_window`].
pub const LAST_WINDOW: f64 = crate::plan::tuning::TUNING.last_window;

/// What a smoothed section may cost more: [`crate::plan::Tuning::smooth_cost_slack`].
const COST_SLACK: f64 = crate::plan::tuning::TUNING.smooth_cost_slack;

/// Length (m) a folded pivot is spread over: [`crate::plan::Tuning::fold_length`].
const FOLD_LENGTH: f64 = crate::plan::tuning::TUNING.fold_length;

/// What the smoother needs to know of the vehicle.
#[derive(Debug, Clone, Copy)]
pub struct SmoothLimits {
    /// Largest |curvature| a drive may have (1/m).
    pub max_curvature: f64,
    /// Window (m) that makes the largest curvature step drivable at top speed, per unit of
    /// curvature step (m per 1/m): `w = step * window_per_curvature`.
    pub window_per_curvature: f64,
}

/// Smooths `segments` (see the module docs); runs no window fits are returned unchanged, and
/// so is every section not reached by `deadline`. The flag says whether all were tried.
pub fn smooth(
    segments: &[Segment],
    checker: &CollisionChecker,
    model: &CostModel<'_>,
    limits: SmoothLimits,
    deadline: Option<Instant>,
) -> (Vec<Segment>, bool) {
    let mut out: Vec<Segment> = Vec::with_capacity(segments.len());
    let mut complete = true;
    for item in fold_tiny_pivots(segments) {
        match item {
            Item::Pivot(p) => out.push(p),
            Item::Run(run) => {
                let top = widest_window(&run, limits);
                for section in sections(&run, top) {
                    // Continue exactly from what is already out (equal to round-off).
                    let start = out.last().map_or(section.start, |s| s.end());
                    let smoothed = (!past(deadline))
                        .then(|| smooth_run(&section, start, checker, model, limits, deadline))
                        .flatten();
                    if let Some(mut segs) = smoothed {
                        out.append(&mut segs);
                        continue;
                    }
                    // Too close to obstacles to reshape the whole section: smooth each joint
                    // on its own, cutting in every piece with room for the narrowest window.
                    for part in sections(&section, LAST_WINDOW) {
                        let start = out.last().map_or(part.start, |s| s.end());
                        if past(deadline) {
                            complete = false;
                            out.extend(part.original.iter().copied());
                            continue;
                        }
                        match smooth_run(&part, start, checker, model, limits, deadline) {
                            Some(mut segs) => out.append(&mut segs),
                            None => out.extend(part.original.iter().copied()),
                        }
                    }
                }
            }
        }
    }
    (out, complete && !past(deadline))
}

/// A pivot, or a run of drives in one direction (tiny pivots folded in).
#[derive(Debug, Clone)]
enum Item {
    Pivot(Segment),
    Run(Run),
}

/// One run: its curvature as pieces, where it starts and must end.
#[derive(Debug, Clone)]
struct Run {
    start: Pose2,
    end: Pose2,
    direction: i8,
    /// (length m, curvature 1/m) in order.
    pieces: Vec<(f64, f64)>,
    /// The segments it replaces (tiny pivots included).
    original: Vec<Segment>,
}

impl Run {
    /// Appends a drive, or a tiny pivot as a [`FOLD_LENGTH`] piece of the same heading change.
    fn push(&mut self, s: &Segment) {
        let piece = if s.is_pivot() {
            let kappa = s.heading_change() * f64::from(self.direction) / FOLD_LENGTH;
            (FOLD_LENGTH, kappa)
        } else {
            (s.length(), s.curvature())
        };
        self.pieces.push(piece);
        self.original.push(*s);
        self.end = s.end();
    }
}

/// Groups the path into pivots and runs, folding pivots under [`MIN_PIVOT`] into the run
/// before them (into the next one at the start of the path). Tiny pivots with no run on
/// either side (a plan that only turns in place) stay.
fn fold_tiny_pivots(segments: &[Segment]) -> Vec<Item> {
    let mut items: Vec<Item> = Vec::new();
    let mut pending: Vec<Segment> = Vec::new();
    for (k, s) in segments.iter().enumerate() {
        let tiny = s.is_pivot() && s.length() < MIN_PIVOT;
        let drives_later = segments[k..].iter().any(|x| !x.is_pivot());
        match items.last_mut() {
            Some(Item::Run(run)) if tiny => run.push(s),
            // Turns in place in a row are one turn.
            Some(Item::Pivot(p)) if s.is_pivot() => {
                *p = Segment::pivot(p.start, p.heading_change() + s.heading_change())
            }
            _ if tiny && drives_later => pending.push(*s),
            _ if s.is_pivot() => {
                let start = pending.first().map_or(s.start, |p| p.start);
                let turn: f64 = pending.drain(..).map(|p| p.heading_change()).sum();
                items.push(Item::Pivot(Segment::pivot(
                    start,
                    turn + s.heading_change(),
                )));
            }
            Some(Item::Run(run)) if run.direction == s.direction() => run.push(s),
            _ => {
                let first = pending.first().unwrap_or(s);
                let mut run = Run {
                    start: first.start,
                    end: first.start,
                    direction: s.direction(),
                    pieces: Vec::new(),
                    original: Vec::new(),
                };
                for p in pending.drain(..) {
                    run.push(&p);
                }
                run.push(s);
                items.push(Item::Run(run));
            }
        }
    }
    items
}

/// The widest window tried on `run` (m): the one that makes its largest curvature step
/// drivable at top speed.
fn widest_window(run: &Run, limits: SmoothLimits) -> f64 {
    let largest_step = run
        .pieces
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).abs())
        .fold(0.0, f64::max);
    (largest_step * limits.window_per_curvature).max(LAST_WINDOW)
}

/// Cuts `run` into sections smoothed on their own, in the middle of every drive of
/// constant curvature long enough that a window of `top` (m) leaves its middle untouched: the
/// averaged curvature there is the drive's own on both sides, so the joint stays continuous
/// and a section that cannot be smoothed does not hold back the others.
fn sections(run: &Run, top: f64) -> Vec<Run> {
    let mut out: Vec<Run> = Vec::new();
    let mut current: Option<Run> = None;
    let last = run.original.len().saturating_sub(1);
    for (k, s) in run.original.iter().enumerate() {
        let splits = !s.is_pivot() && k > 0 && k < last && s.length() >= top + 2.0 * MIN_PIECE;
        let pieces: Vec<Segment> = if splits {
            let half = 0.5 * s.length();
            let a = Segment::drive(s.start, half, s.curvature(), s.direction());
            vec![
                a,
                Segment::drive(a.end(), s.length() - half, s.curvature(), s.direction()),
            ]
        } else {
            vec![*s]
        };
        for (j, piece) in pieces.iter().enumerate() {
            let section = current.get_or_insert_with(|| Run {
                start: piece.start,
                end: piece.start,
                direction: run.direction,
                pieces: Vec::new(),
                original: Vec::new(),
            });
            section.push(piece);
            if splits && j == 0 {
                out.extend(current.take());
            }
        }
    }
    out.extend(current);
    out
}

/// The smoothed run from `start`, or `None` when no window fits before `deadline`.
fn smooth_run(
    run: &Run,
    start: Pose2,
    checker: &CollisionChecker,
    model: &CostModel<'_>,
    limits: SmoothLimits,
    deadline: Option<Instant>,
) -> Option<Vec<Segment>> {
    let steps = run.pieces.windows(2).map(|w| (w[1].1 - w[0].1).abs());
    let largest_step = steps.fold(0.0, f64::max);
    if largest_step == 0.0 && run.original.iter().all(|s| !s.is_pivot()) {
        return None; // one curvature: nothing to smooth
    }
    // Runs start from rest: no cusp inside a run, and the turn before does not change.
    let before = Arrival::REST;
    let old_cost = model.path(&run.original, before);
    let top = widest_window(run, limits);
    let ladder = [top, 0.5 * top, 0.25 * top, 0.125 * top, LAST_WINDOW];
    // A candidate that adds curvature sign changes (an S-bend from the correction) is kept
    // only if no narrower window gives one that does not.
    let signs = sign_changes(&run.original);
    let mut fallback: Option<Vec<Segment>> = None;
    let mut tried = f64::INFINITY;
    for (k, &w) in ladder.iter().enumerate() {
        let last = k + 1 == ladder.len();
        if w >= tried || (w < LAST_WINDOW && !last) {
            continue;
        }
        tried = w;
        for segs in averaged(run, start, w, limits.max_curvature, deadline) {
            if past(deadline) {
                return None;
            }
            let adds_signs = sign_changes(&segs) > signs;
            if adds_signs && fallback.is_some() {
                continue;
            }
            if !segs
                .iter()
                .all(|s| checker.motion_free_fine(s.start, &s.shape))
            {
                continue;
            }
            if last || model.path(&segs, before) <= old_cost * (1.0 + COST_SLACK) {
                if !adds_signs {
                    return Some(segs);
                }
                fallback = Some(segs);
            }
        }
    }
    fallback
}

/// Knots `(s, kappa)` of the run's curvature averaged over window `w` (m).
fn average_knots(pieces: &[(f64, f64)], w: f64) -> Vec<(f64, f64)> {
    let mut bounds = vec![0.0];
    for &(len, _) in pieces {
        bounds.push(bounds.last().copied().unwrap_or(0.0) + len);
    }
    let total = *bounds.last().unwrap_or(&0.0);
    let (first, last) = (pieces[0].1, pieces[pieces.len() - 1].1);
    // K(s): the integral of kappa, continued straight past both ends.
    let integral = |s: f64| -> f64 {
        if s <= 0.0 {
            return first * s;
        }
        let mut acc = 0.0;
        for (k, &(len, kappa)) in pieces.iter().enumerate() {
            let b = bounds[k];
            if s <= b + len {
                return acc + kappa * (s - b);
            }
            acc += kappa * len;
        }
        acc + last * (s - total)
    };
    let mut at: Vec<f64> = vec![0.0, total];
    for &b in &bounds[1..bounds.len() - 1] {
        for s in [b - 0.5 * w, b + 0.5 * w] {
            if s > 0.0 && s < total {
                at.push(s);
            }
        }
    }
    at.sort_by(f64::total_cmp);
    at.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    at.into_iter()
        .map(|s| (s, (integral(s + 0.5 * w) - integral(s - 0.5 * w)) / w))
        .collect()
}

/// Merges knots so every piece is at least [`MIN_PIECE`] (keeping both ends and their
/// curvatures), preserving the integral of curvature (the heading change), so the
/// correction only has second-order position errors to remove; adds knots so the
/// corrections have room to act.
fn tidy_knots(mut kept: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let total = kept.last().map_or(0.0, |k| k.0);
    // The tolerance: a knot moved to `total - MIN_PIECE` may sit a rounding error closer.
    let short = |a: f64, b: f64| b - a < MIN_PIECE - 1e-9;
    while let Some(j) = (0..kept.len().saturating_sub(1))
        .find(|&j| short(kept[j].0, kept[j + 1].0) && kept.len() > 2)
    {
        let last = kept.len() - 1;
        if total < 2.0 * MIN_PIECE {
            // No room for an interior knot: the run is one piece.
            kept = vec![kept[0], kept[last]];
            break;
        }
        // The knots replaced, and where their one replacement goes. A short piece at an end
        // moves its inner knot out to MIN_PIECE when that leaves room behind it; otherwise
        // two interior knots become one (each of those passes removes a knot).
        let (first, end, at) = if j == 0 && (last == 2 || kept[2].0 >= 2.0 * MIN_PIECE) {
            (1, 1, MIN_PIECE)
        } else if j + 1 == last && (last == 2 || total - kept[last - 2].0 >= 2.0 * MIN_PIECE) {
            (last - 1, last - 1, total - MIN_PIECE)
        } else {
            let j = j.max(1).min(last.saturating_sub(2).max(1));
            (j, j + 1, 0.5 * (kept[j].0 + kept[j + 1].0))
        };
        // The replacement's curvature keeps the area (heading change) between its neighbours.
        let (a, b) = (kept[first - 1], kept[end + 1]);
        let area: f64 = kept[first - 1..=end + 1]
            .windows(2)
            .map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1))
            .sum();
        let kappa = if b.0 - a.0 > 0.0 {
            (2.0 * area - (at - a.0) * a.1 - (b.0 - at) * b.1) / (b.0 - a.0)
        } else {
            0.5 * (a.1 + b.1)
        };
        kept.splice(first..=end, [(at, kappa)]);
    }
    // Corrections need interior knots: at least four pieces when the run is long enough.
    while kept.len() < 5 {
        // Split the longest piece in two, while that leaves no piece short.
        let (i, longest) = kept
            .windows(2)
            .enumerate()
            .map(|(i, w)| (i, w[1].0 - w[0].0))
            .fold((0, 0.0), |b, x| if x.1 > b.1 { x } else { b });
        if longest < 2.0 * MIN_PIECE {
            break;
        }
        let (a, b) = (kept[i], kept[i + 1]);
        kept.insert(i + 1, (0.5 * (a.0 + b.0), 0.5 * (a.1 + b.1)));
    }
    kept
}

/// Makes curvature residue exact: knots within [`KIND_TOLERANCE`] of zero become 0, and each
/// stretch of consecutive knots within it of the stretch's first takes their mean, weighted by
/// the pieces they bound. The [`Correction::Pieces`] correction keeps zero and equal knots so,
/// and its Newton solve puts the run's end back exactly, so its lines and arcs come out as
/// lines and arcs rather than clothoids with a residue.
fn snap_knots(mut knots: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    for k in &mut knots {
        if k.1.abs() <= KIND_TOLERANCE {
            k.1 = 0.0;
        }
    }
    let mut first = 0;
    while first < knots.len() {
        let base = knots[first].1;
        let mut last = first;
        while last + 1 < knots.len() && (knots[last + 1].1 - base).abs() <= KIND_TOLERANCE {
            last += 1;
        }
        if last > first && base != 0.0 {
            // Each knot weighs the half pieces on either side inside the stretch.
            let weight = |i: usize| {
                let before = if i > first {
                    knots[i].0 - knots[i - 1].0
                } else {
                    0.0
                };
                let after = if i < last {
                    knots[i + 1].0 - knots[i].0
                } else {
                    0.0
                };
                0.5 * (before + after)
            };
            let total: f64 = (first..=last).map(weight).sum();
            if total > 0.0 {
                let mean = (first..=last).map(|i| weight(i) * knots[i].1).sum::<f64>() / total;
                for k in &mut knots[first..=last] {
                    k.1 = mean;
                }
            }
        }
        first = last + 1;
    }
    knots
}

/// How the three correction parameters reshape a run.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Correction {
    /// Scale the lengths of the constant-curvature pieces in the first half (every piece of
    /// that half when it has none), those in the second half (which moves the turns along
    /// the run), and the curvatures (by `1 + a room` at each knot): lines stay lines and no
    /// new turn appears.
    Pieces,
    /// Scale every length, and add `room (a1 sin(pi t) + a2 sin(2 pi t))` to the curvature.
    Bumps,
}

/// The run rebuilt from knots with the three correction parameters applied. Curvature
/// corrections are scaled by the room left below `max_curvature` (1/m) at each knot, so a
/// correction no larger than the cap cannot push a knot past it.
fn build(
    knots: &[(f64, f64)],
    start: Pose2,
    direction: i8,
    params: [f64; 3],
    max_curvature: f64,
    how: Correction,
) -> Vec<Segment> {
    let total = knots.last().map_or(0.0, |k| k.0);
    let kappa = |s: f64, k: f64| corrected_curvature(s / total, k, params, max_curvature, how);
    // Pieces scales the constant-curvature pieces of each half (all of that half's pieces
    // when it has none), by the half's parameter.
    let first_half = |w: &[(f64, f64)]| w[0].0 + w[1].0 < total;
    let constant = |w: &[(f64, f64)]| w[0].1 == w[1].1;
    let has_constant = |first: bool| {
        knots
            .windows(2)
            .any(|w| constant(w) && first_half(w) == first)
    };
    let scaled = [has_constant(true), has_constant(false)];
    let mut out = Vec::with_capacity(knots.len());
    let mut pose = start;
    for w in knots.windows(2) {
        let (s0, k0) = w[0];
        let (s1, k1) = w[1];
        let scale = match how {
            Correction::Pieces => {
                let half = usize::from(!first_half(w));
                if constant(w) || !scaled[half] {
                    params[half]
                } else {
                    1.0
                }
            }
            Correction::Bumps => params[0],
        };
        let seg = Segment::transition(
            pose,
            (s1 - s0) * scale,
            kappa(s0, k0),
            kappa(s1, k1),
            direction,
        );
        pose = seg.end();
        out.push(seg);
    }
    out
}

/// A knot's curvature `k` (1/m) at `t` (0..1 along the run) after the correction `params`.
fn corrected_curvature(
    t: f64,
    k: f64,
    params: [f64; 3],
    max_curvature: f64,
    how: Correction,
) -> f64 {
    let room = (1.0 - k.abs() / max_curvature).max(0.0);
    match how {
        Correction::Pieces => k * (1.0 + params[2] * room),
        Correction::Bumps => {
            let bump = params[1] * (std::f64::consts::PI * t).sin()
                + params[2] * (std::f64::consts::TAU * t).sin();
            k + room * bump
        }
    }
}

/// End pose error (x, y, yaw) of `segs` against `target`.
fn residual(segs: &[Segment], target: Pose2) -> [f64; 3] {
    let end = segs.last().map_or(target, |s| s.end());
    [
        end.x - target.x,
        end.y - target.y,
        angle_diff(end.yaw, target.yaw),
    ]
}

/// The run averaged over `w` and corrected to end at the run's end pose, by each correction
/// that converges within the curvature limit (lines kept straight first).
fn averaged(
    run: &Run,
    start: Pose2,
    w: f64,
    max_curvature: f64,
    deadline: Option<Instant>,
) -> Vec<Vec<Segment>> {
    let knots = snap_knots(tidy_knots(average_knots(&run.pieces, w)));
    if knots.len() < 2 {
        return Vec::new();
    }
    [Correction::Pieces, Correction::Bumps]
        .into_iter()
        .filter_map(|how| corrected(run, &knots, start, max_curvature, how, deadline))
        .collect()
}

/// Newton on the three correction parameters; `None` unless it lands on the end pose within
/// the curvature limit before `deadline`.
fn corrected(
    run: &Run,
    knots: &[(f64, f64)],
    start: Pose2,
    max_curvature: f64,
    how: Correction,
    deadline: Option<Instant>,
) -> Option<Vec<Segment>> {
    let make = |p: [f64; 3]| build(knots, start, run.direction, p, max_curvature, how);
    let mut p = match how {
        Correction::Pieces => [1.0, 1.0, 0.0],
        Correction::Bumps => [1.0, 0.0, 0.0],
    };
    let mut segs = make(p);
    let mut r = residual(&segs, run.end);
    let done = |r: &[f64; 3]| r[0].abs() < 1e-9 && r[1].abs() < 1e-9 && r[2].abs() < 1e-10;
    for _ in 0..20 {
        if done(&r) {
            break;
        }
        if past(deadline) {
            return None;
        }
        let mut jac = nalgebra::Matrix3::zeros();
        for j in 0..3 {
            let h = 1e-6;
            let mut q = p;
            q[j] += h;
            let rq = residual(&make(q), run.end);
            for i in 0..3 {
                jac[(i, j)] = (rq[i] - r[i]) / h;
            }
        }
        let step = jac.lu().solve(&nalgebra::Vector3::new(r[0], r[1], r[2]))?;
        for j in 0..3 {
            p[j] -= step[j];
        }
        let scales_ok = match how {
            Correction::Pieces => p[0] > 0.5 && p[0] < 2.0 && p[1] > 0.5 && p[1] < 2.0,
            Correction::Bumps => p[0] > 0.5 && p[0] < 2.0,
        };
        // An iterate far past the curvature cap is not coming back, and its clothoids would
        // take the integrator up to a million pieces each (a 38 s plan on a Nav2 pair).
        let total = knots.last().map_or(0.0, |k| k.0);
        let wild = knots.iter().any(|&(s, k)| {
            corrected_curvature(s / total, k, p, max_curvature, how).abs() > 2.0 * max_curvature
        });
        if !scales_ok || wild || !p.iter().all(|v| v.is_finite()) {
            return None;
        }
        segs = make(p);
        r = residual(&segs, run.end);
    }
    let converged = r[0].abs() < 1e-7 && r[1].abs() < 1e-7 && r[2].abs() < 1e-8;
    let within = segs
        .iter()
        .all(|s| s.curvature().abs().max(s.curvature_end().abs()) <= max_curvature * (1.0 + 1e-9));
    let long_enough = segs.iter().all(|s| s.length() >= MIN_PIECE * 0.9);
    (converged && within && long_enough).then(|| merge_equal(segs))
}

/// Joins consecutive pieces that continue one line, arc or clothoid.
fn merge_equal(segs: Vec<Segment>) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::with_capacity(segs.len());
    for s in segs {
        if let Some(last) = out.last_mut() {
            let same_slope =
                (last.sharpness() - s.sharpness()).abs() <= 1e-9 * (1.0 + last.sharpness().abs());
            if same_slope && (last.curvature_end() - s.curvature()).abs() <= 1e-12 {
                let joined = Segment::transition(
                    last.start,
                    last.length() + s.length(),
                    last.curvature(),
                    s.curvature_end(),
                    s.direction(),
                );
                *last = joined;
                continue;
            }
        }
        out.push(s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(knots: &[(f64, f64)]) -> f64 {
        knots
            .windows(2)
            .map(|w| 0.5 * (w[1].0 - w[0].0) * (w[0].1 + w[1].1))
            .sum()
    }

    #[test]
    fn tidy_knots_keeps_ends_and_heading_and_leaves_no_short_piece() {
        let mut rng = crate::tools::rng::SplitMix64::new(11);
        let mut next = || rng.uniform(0.0, 1.0);
        for case in 0..3000 {
            // Knots with gaps from 1 mm to 0.3 m, some clustered below MIN_PIECE.
            let n = 2 + case % 9;
            let mut s = 0.0;
            let mut knots = Vec::new();
            for i in 0..n {
                if i > 0 {
                    s += if next() < 0.5 {
                        0.001 + 0.04 * next()
                    } else {
                        0.3 * next() + 0.001
                    };
                }
                knots.push((s, 4.0 * next() - 2.0));
            }
            let total = s;
            let tidy = tidy_knots(knots.clone());
            assert_eq!(tidy[0], knots[0]);
            assert_eq!(tidy[tidy.len() - 1], knots[n - 1]);
            for w in tidy.windows(2) {
                assert!(w[1].0 > w[0].0, "{knots:?} -> {tidy:?}");
                if total >= 2.0 * MIN_PIECE {
                    assert!(w[1].0 - w[0].0 >= MIN_PIECE - 1e-9, "{knots:?} -> {tidy:?}");
                }
            }
            if total >= 2.0 * MIN_PIECE {
                assert!(
                    (area(&tidy) - area(&knots)).abs() < 1e-9,
                    "{knots:?} -> {tidy:?}"
                );
            }
        }
    }
}
