//! Turning a search result into the final path: shortcutting, merging, sprocket commands,
//! validation and statistics.

use super::budget::past;
use super::cost::{geometric_cost, Arrival, CostModel, Priced};
use super::primitives::{arc_command, pivot_command};
use super::request::{Costs, PlanMode};
use super::segment::{merge, Segment};
use super::shots::candidates;
use crate::geometry::Pose2;
use crate::map::CollisionChecker;
use crate::model::{ModelError, TurningModel};
use std::collections::HashMap;
use std::time::Instant;

/// Replaces sub-paths by cheaper collision-free analytic shots, greedily from the start:
/// from each joint, the farthest later joint that a shot reaches (searched by halving the
/// span) replaces everything in between; passes repeat while they replace something. Shots
/// and the sub-paths they replace are priced by the one cost model (clearance included). At
/// most `attempts` shots are tried, and none after the context's deadline. Returns the path
/// and whether the passes completed (false: stopped at the deadline with the replacements
/// made by then).
pub(crate) fn shortcut(
    segments: Vec<Segment>,
    shot: &ShotContext<'_>,
    attempts: usize,
) -> (Vec<Segment>, bool) {
    let late = || past(shot.deadline);
    let model = shot.model;
    let costs = model.costs();
    let mut segs = merge(&segments);
    let mut prices = Prices {
        model,
        known: HashMap::default(),
    };
    let mut clearance: Vec<f64> = segs.iter().map(|s| prices.of(s)).collect();
    let mut tries = 0usize;
    // Passes until one replaces nothing: a replacement's new joints open longer spans.
    loop {
        let mut changed = false;
        let mut i = 0usize;
        while i + 1 < segs.len() && tries < attempts {
            let before = shot.arrival.after(&segs[..i]);
            let mut span = segs.len() - i;
            let mut replaced = false;
            while span >= 2 && tries < attempts {
                if late() {
                    return (segs, false);
                }
                let j = i + span;
                let old = &segs[i..j];
                let old_cost = geometric_cost(old, costs, before)
                    + clearance[i..j].iter().sum::<f64>()
                    + junction(&segs[j..], before.after(old), costs);
                let from = segs[i].start;
                let to = segs[j - 1].end();
                tries += 1;
                let rest = &segs[j..];
                let best = best_shot(
                    from,
                    to,
                    before,
                    |d| junction(rest, d, costs),
                    old_cost - 1e-6,
                    shot,
                );
                if let Some((_, new)) = best {
                    let n = new.len();
                    segs.splice(i..j, new);
                    segs = merge(&segs);
                    clearance = segs.iter().map(|s| prices.of(s)).collect();
                    // Continue from the last new joint; merging may have shortened the list.
                    i = (i + n).min(segs.len()).saturating_sub(1);
                    replaced = true;
                    changed = true;
                    break;
                }
                span /= 2;
            }
            if !replaced {
                i += 1;
            }
        }
        if !changed || tries >= attempts {
            break;
        }
    }
    (segs, true)
}

/// What picking a shot needs: the map, the turning radius (m), the mode, the prices and
/// when to give up.
pub(crate) struct ShotContext<'a> {
    /// How the path arrives at its start.
    pub arrival: Arrival,
    pub checker: &'a CollisionChecker,
    pub radius: f64,
    pub mode: PlanMode,
    pub model: &'a CostModel<'a>,
    pub deadline: Option<Instant>,
}

/// The cheapest collision-free shot from `from` to `to` after arriving in `before`, with its
/// cost (m) including `after(how it arrives at its end)`, if one costs less than `bound` (m).
pub(crate) fn best_shot(
    from: Pose2,
    to: Pose2,
    before: Arrival,
    after: impl Fn(Arrival) -> f64,
    bound: f64,
    ctx: &ShotContext<'_>,
) -> Option<(f64, Vec<Segment>)> {
    let costs = ctx.model.costs();
    // Without the map a shot can only cost more, so the map-free cost orders and prunes; the
    // full cost and the swept check run on what is left, cheapest first.
    let mut cheaper: Vec<(f64, Vec<Segment>)> =
        candidates(from, to, ctx.radius, ctx.mode, costs, false)
            .into_iter()
            .map(|(_, c)| {
                let extra = after(before.after(&c));
                (geometric_cost(&c, costs, before) + extra, c)
            })
            .filter(|(cost, _)| *cost < bound)
            .collect();
    cheaper.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut best: Option<(f64, Vec<Segment>)> = None;
    for (lower, c) in cheaper {
        let bound = best.as_ref().map_or(bound, |b| b.0);
        if lower >= bound {
            break;
        }
        // Collision first (it stops at the first hit), then the clearance term, which stops
        // once the shot cannot win.
        if !c.iter().all(|s| ctx.checker.motion_free(s.start, &s.shape)) {
            continue;
        }
        let extra = lower - geometric_cost(&c, costs, before);
        if let Priced::Cost(cost) =
            ctx.model
                .path_within(&c, before, f64::NEG_INFINITY, bound - extra)
        {
            if cost + extra < bound {
                best = Some((cost + extra, c));
            }
        }
    }
    best
}

/// Clearance terms of segments already priced: a replacement leaves most of the path as it
/// was, and pricing a segment samples its whole length.
struct Prices<'a> {
    model: &'a CostModel<'a>,
    known: HashMap<[u64; 7], f64, foldhash::fast::RandomState>,
}

impl Prices<'_> {
    fn of(&mut self, s: &Segment) -> f64 {
        let key = [
            s.start.x.to_bits(),
            s.start.y.to_bits(),
            s.start.yaw.to_bits(),
            s.length().to_bits(),
            s.curvature().to_bits(),
            s.curvature_end().to_bits(),
            (s.direction() as u64) << 8 | s.is_pivot() as u64,
        ];
        *self
            .known
            .entry(key)
            .or_insert_with(|| self.model.clearance_cost(s))
    }
}

/// The cusp and turn-change penalties owed where the rest of the path starts after
/// arriving as `arrival` (the rest's own changes are the same whatever came before).
pub(crate) fn junction(rest: &[Segment], arrival: Arrival, costs: &Costs) -> f64 {
    let mut owed = 0.0;
    if let Some(s) = rest.iter().find(|s| !s.is_pivot()) {
        if arrival.direction != 0 && s.direction() != arrival.direction {
            owed += costs.cusp_penalty;
        }
    }
    owed + costs.turn_change_penalty * arrival.changes_into(rest) as f64
}

/// Fills each segment's actuator command from the turning model.
pub(crate) fn assign_commands(
    segments: &mut [Segment],
    model: &TurningModel,
) -> Result<(), ModelError> {
    for s in segments {
        s.command = if s.is_pivot() {
            pivot_command(model, s.direction())?
        } else {
            arc_command(model, s.curvature(), s.direction())?
        };
    }
    Ok(())
}

/// Direction switches between forward and reverse driving (pivots in between do not count
/// as driving).
pub(crate) fn cusps(segments: &[Segment]) -> usize {
    let mut dir = 0i8;
    let mut n = 0;
    for s in segments.iter().filter(|s| !s.is_pivot()) {
        if dir != 0 && s.direction() != dir {
            n += 1;
        }
        dir = s.direction();
    }
    n
}
