//! What a plan request asks for, and the planner's tunables.

use super::error::{ConfigError, RequestError, MAX_LATTICE_CELLS, MAX_SAFETY_MARGIN};
use super::segment::Segment;
use crate::geometry::Pose2;
use crate::path::MotionState;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::sync::Arc;
use std::time::Duration;

/// Which motions the planner may use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlanMode {
    /// Forward and reverse arcs plus pivots in place (counter-rotating tracks).
    #[default]
    Tracked,
    /// Forward arcs only (Dubins-like).
    Forward,
    /// Forward and reverse arcs (Reeds–Shepp-like).
    Reverse,
}

impl PlanMode {
    /// Every mode.
    pub const ALL: [PlanMode; 3] = [PlanMode::Tracked, PlanMode::Forward, PlanMode::Reverse];

    /// The lowercase name.
    pub fn name(self) -> &'static str {
        match self {
            PlanMode::Tracked => "tracked",
            PlanMode::Forward => "forward",
            PlanMode::Reverse => "reverse",
        }
    }

    /// True when reverse driving is allowed.
    pub fn allows_reverse(self) -> bool {
        self != PlanMode::Forward
    }

    /// True when pivots in place are allowed.
    pub fn allows_pivot(self) -> bool {
        self == PlanMode::Tracked
    }
}

impl fmt::Display for PlanMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A mode name that is not `tracked`, `forward` or `reverse`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown mode `{0}`; expected tracked, forward or reverse")]
pub struct UnknownMode(pub String);

impl FromStr for PlanMode {
    type Err = UnknownMode;
    fn from_str(s: &str) -> Result<Self, UnknownMode> {
        PlanMode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| UnknownMode(s.to_string()))
    }
}

/// How close the end of the path must be to the goal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GoalTolerance {
    /// Largest distance of the final position from the goal (m, > 0).
    pub position: f64,
    /// Largest heading error (rad, > 0); `None` accepts any heading.
    pub yaw: Option<f64>,
}

impl Default for GoalTolerance {
    fn default() -> Self {
        Self {
            position: 0.1,
            yaw: Some(0.1),
        }
    }
}

/// Path costs, in metres of forward driving. One cost model prices every motion the planner
/// considers (search moves, analytic shots, shortcuts, smoothing); the defaults keep paths
/// off obstacles like a Nav2 inflation layer and prefer wide turns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Costs {
    /// Cost per metre driven in reverse (>= 1: reversing is slower and blind).
    pub reverse_multiplier: f64,
    /// Cost per direction switch (m).
    pub cusp_penalty: f64,
    /// Cost per radian pivoted in place (m/rad).
    pub pivot_per_radian: f64,
    /// Extra cost per metre driven with the footprint touching an obstacle (m/m, >= 0; 2 by
    /// default, which keeps paths in the middle of aisles; 0 disables the clearance cost; the
    /// README says what it costs in planning time). It falls off like a Nav2 inflation
    /// layer: with footprint clearance `c` (m), `R = inflation_radius` and `k =
    /// clearance_decay`, the extra cost per metre is `clearance_weight * (exp(-k c) -
    /// exp(-k R)) / (1 - exp(-k R))` for `c < R`, and 0 beyond.
    pub clearance_weight: f64,
    /// Footprint clearance beyond which no clearance cost applies (m, > 0).
    pub inflation_radius: f64,
    /// How fast the clearance cost falls off with clearance (1/m, >= 0; 0 is a linear ramp),
    /// Nav2's `cost_scaling_factor`.
    pub clearance_decay: f64,
    /// Cost per metre per squared curvature (m per (1/m)² per m, >= 0): `bending_weight *
    /// integral of kappa² ds` prefers wide turns over tight ones and straight over wiggles.
    pub bending_weight: f64,
    /// Cost per change of turn direction (m, >= 0): each time the drives' curvature changes
    /// sign (left to right or back, straights in between ignored), like Nav2 Smac's
    /// `change_penalty`. It keeps the shots between the search's poses from bending into
    /// S-shapes where the route bends one way.
    pub turn_change_penalty: f64,
    /// Extra cost per metre driven over a map cell of cost 100 (m/m, >= 0; 2 by default, as
    /// Nav2 Smac's `cost_penalty`): over a cell of the map's cost layer with cost `c`
    /// (0..=99, from `mode: scale` or `raw` maps and keepout masks) a metre costs `1 +
    /// map_cost_weight * c / 100`. 0 ignores the cost layer.
    #[serde(default = "default_map_cost_weight")]
    pub map_cost_weight: f64,
}

fn default_map_cost_weight() -> f64 {
    Costs::default().map_cost_weight
}

impl Default for Costs {
    fn default() -> Self {
        Self {
            reverse_multiplier: 1.5,
            cusp_penalty: 1.0,
            pivot_per_radian: 0.4,
            clearance_weight: 2.0,
            inflation_radius: 0.6,
            clearance_decay: 3.0,
            bending_weight: 0.05,
            turn_change_penalty: 0.5,
            map_cost_weight: 2.0,
        }
    }
}

/// What a cost or tunable may be.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rule {
    /// Finite and >= 1.
    AtLeastOne,
    /// Finite and >= 0.
    NonNegative,
    /// Finite and > 0.
    Positive,
    /// Finite and within the bounds (inclusive), with the text that says so.
    Within(f64, f64, &'static str),
}

impl Rule {
    fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Rule::AtLeastOne => v >= 1.0,
                Rule::NonNegative => v >= 0.0,
                Rule::Positive => v > 0.0,
                Rule::Within(lo, hi, _) => (lo..=hi).contains(&v),
            }
    }

    fn allowed(self) -> &'static str {
        match self {
            Rule::AtLeastOne => "finite and >= 1",
            Rule::NonNegative => "finite and >= 0",
            Rule::Positive => "finite and > 0",
            Rule::Within(_, _, text) => text,
        }
    }

    /// The first `(field, value, allowed)` whose value its rule refuses.
    fn first_refused<const N: usize>(
        checks: [(&'static str, f64, Rule); N],
    ) -> Option<(&'static str, f64, &'static str)> {
        checks
            .into_iter()
            .find(|&(_, value, rule)| !rule.admits(value))
            .map(|(field, value, rule)| (field, value, rule.allowed()))
    }
}

impl Costs {
    /// Checks every cost, naming the first one out of range.
    pub fn validate(&self) -> Result<(), RequestError> {
        // One line per field: (name, value, rule).
        let refused = Rule::first_refused([
            (
                "reverse_multiplier",
                self.reverse_multiplier,
                Rule::AtLeastOne,
            ),
            ("cusp_penalty", self.cusp_penalty, Rule::NonNegative),
            ("pivot_per_radian", self.pivot_per_radian, Rule::NonNegative),
            ("clearance_weight", self.clearance_weight, Rule::NonNegative),
            ("inflation_radius", self.inflation_radius, Rule::Positive),
            ("clearance_decay", self.clearance_decay, Rule::NonNegative),
            ("bending_weight", self.bending_weight, Rule::NonNegative),
            (
                "turn_change_penalty",
                self.turn_change_penalty,
                Rule::NonNegative,
            ),
            ("map_cost_weight", self.map_cost_weight, Rule::NonNegative),
        ]);
        match refused {
            Some((field, value, allowed)) => Err(RequestError::Cost {
                field,
                value,
                allowed,
            }),
            None => Ok(()),
        }
    }
}

/// One planning problem.
#[derive(Debug, Clone)]
pub struct PlanRequest {
    /// Start pose (world frame).
    pub start: Pose2,
    /// Goal pose (world frame).
    pub goal: Pose2,
    /// Allowed motions.
    pub mode: PlanMode,
    /// Goal tolerance.
    pub tolerance: GoalTolerance,
    /// Costs.
    pub costs: Costs,
    /// Wall-clock budget; running out is a `Timeout`.
    pub time_budget: Duration,
    /// Node expansion budget; running out is a `Timeout` too.
    pub max_expansions: usize,
    /// Set to `true` from another thread to stop the search (`Cancelled`).
    pub cancel: Option<Arc<AtomicBool>>,
    /// When set, the search stores its expansion count here every 64 expansions, for
    /// progress reports from another thread.
    pub progress: Option<Arc<AtomicU64>>,
    /// How the vehicle moves at `start` (default at rest): its signed speed along the path
    /// (m/s) and the curvature it is on (1/m), with `start.yaw` its direction of travel (the
    /// path heading). A plan from a moving state begins by continuing that motion until the
    /// vehicle could stop (see `plan/lead_in.rs`), and its profile starts at that speed.
    pub start_state: MotionState,
    /// Clearance to keep from every obstacle along the path (m, >= 0): the footprint is
    /// grown by this much on every side for the search and its checks. It is reduced to the
    /// clearance the start and goal poses have, so a robot already closer than this can still
    /// leave; [`crate::plan::PlanStats::safety_margin`] reports what was used.
    pub safety_margin: f64,
    /// The plan the vehicle is following (world frame), for a replan toward the same goal:
    /// when `start` lies on it (within 1 cm and 0.01 rad; in motion, in its direction on a
    /// curvature within 1e-3 1/m of the start state's) and the rest of it still serves (it is free on the current map and
    /// points with the safety margin, ends within the goal tolerance, uses only motions the
    /// mode allows, and a moving vehicle can stop before its first pivot or cusp), the plan is
    /// that rest, placed from `start`, without a search ([`crate::plan::PlanStats::reused`]);
    /// otherwise the request is planned afresh. At most [`MAX_PREVIOUS_SEGMENTS`] segments.
    pub previous: Option<Arc<[Segment]>>,
    /// What a moving start that cannot stop before an obstacle is answered with (see
    /// [`crate::pipeline::plan_and_time`]): `false` (the default), the error
    /// [`crate::plan::PlanError::CannotStop`]; `true`, its stopping path as the plan, marked
    /// [`crate::plan::PlanStats::stopping`], for a caller that follows every answer.
    pub stop_when_blocked: bool,
}

/// The most segments a previous plan may have ([`PlanRequest::previous`]).
pub const MAX_PREVIOUS_SEGMENTS: usize = 10_000;

impl PlanRequest {
    /// A request with default mode, tolerance, costs and budgets (1 s, 2 million expansions).
    pub fn new(start: Pose2, goal: Pose2) -> Self {
        Self {
            start,
            goal,
            mode: PlanMode::default(),
            tolerance: GoalTolerance::default(),
            costs: Costs::default(),
            time_budget: Duration::from_secs(1),
            max_expansions: 2_000_000,
            cancel: None,
            progress: None,
            start_state: MotionState::REST,
            safety_margin: 0.0,
            previous: None,
            stop_when_blocked: false,
        }
    }

    /// The same request from `start` in `arriving`: where the search begins after a lead-in,
    /// which it treats as rest except in the costs (see `cost::Arrival::moving`).
    pub(crate) fn starting_at(mut self, start: Pose2, arriving: MotionState) -> Self {
        self.start = start;
        self.start_state = arriving;
        self
    }

    /// The same request in `mode`.
    pub fn with_mode(mut self, mode: PlanMode) -> Self {
        self.mode = mode;
        self
    }

    /// Checks every number, naming the first field out of range. Yaws may be any finite
    /// angle (the planner wraps them).
    pub fn validate(&self) -> Result<(), RequestError> {
        let (s, g) = (self.start, self.goal);
        if !s.is_finite() {
            return Err(RequestError::NonFiniteStart {
                x: s.x,
                y: s.y,
                yaw: s.yaw,
            });
        }
        if !g.is_finite() {
            return Err(RequestError::NonFiniteGoal {
                x: g.x,
                y: g.y,
                yaw: g.yaw,
            });
        }
        for (field, p) in [("start", s), ("goal", g)] {
            if !super::limits::pose_in_range(p.x, p.y, p.yaw) {
                return Err(RequestError::PoseOutOfRange {
                    field,
                    x: p.x,
                    y: p.y,
                    yaw: p.yaw,
                });
            }
        }
        let t = self.tolerance;
        if !(Rule::Positive.admits(t.position)
            && t.position <= super::limits::MAX_POSITION_TOLERANCE)
        {
            return Err(RequestError::PositionTolerance { value: t.position });
        }
        if let Some(value) = t.yaw.filter(|&y| !Rule::Positive.admits(y)) {
            return Err(RequestError::YawTolerance { value });
        }
        self.costs.validate()?;
        let state = self.start_state;
        let refuse = |reason| {
            Err(RequestError::StartState {
                speed: state.speed,
                curvature: state.curvature,
                reason,
            })
        };
        if !(state.speed.is_finite() && state.curvature.is_finite()) {
            return refuse("speed and curvature must be finite");
        }
        if state.speed < 0.0 && !self.mode.allows_reverse() {
            return refuse("a negative speed is reversing, which forward mode does not allow");
        }
        if let Some(previous) = &self.previous {
            check_previous(previous)?;
        }
        let m = self.safety_margin;
        if !(m.is_finite() && (0.0..=MAX_SAFETY_MARGIN).contains(&m)) {
            return Err(RequestError::SafetyMargin { value: m });
        }
        if self.time_budget.is_zero() {
            return Err(RequestError::ZeroTimeBudget);
        }
        if self.max_expansions == 0 {
            return Err(RequestError::ZeroExpansions);
        }
        Ok(())
    }
}

/// Search tunables, fixed per planner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlannerConfig {
    /// Heading bins of the search lattice (over a full turn).
    pub yaw_bins: usize,
    /// Position cell of the search lattice (m); also the 2D heuristic's grid.
    pub cell: f64,
    /// Heuristic weight (1 = plain A*). 1.2 plans 5x faster than 1.0 on the Nav2 benchmark
    /// for paths 0.8 % longer (see the README).
    pub heuristic_weight: f64,
    /// Analytic expansion is tried every `floor(h / analytic_near)` expansions (h the
    /// heuristic, m; every expansion below `2 * analytic_near`), at most this many.
    pub analytic_interval: usize,
    /// Distance scale of the analytic-expansion interval (m); within it shots also try more
    /// candidates.
    pub analytic_near: f64,
    /// Non-zero curvature levels per side, evenly spaced up to the model's tightest arc.
    pub turn_levels: usize,
    /// Pivot primitives turn by these many yaw bins (each both ways).
    pub pivot_bins: [usize; 2],
    /// Shortcut attempts in post-processing.
    pub shortcut_attempts: usize,
}

impl PlannerConfig {
    /// Checks every field, naming the first one out of range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        // One line per field: (name, value, rule).
        if let Some((field, value, allowed)) = Rule::first_refused([
            (
                "cell",
                self.cell,
                Rule::Within(0.01, 10.0, "finite, 0.01 to 10 m"),
            ),
            (
                "heuristic_weight",
                self.heuristic_weight,
                Rule::Within(1.0, 10.0, "finite, 1 to 10"),
            ),
            ("analytic_near", self.analytic_near, Rule::Positive),
        ]) {
            return Err(ConfigError::Number {
                field,
                value,
                allowed,
            });
        }
        for (field, value, (lo, hi), allowed) in [
            ("yaw_bins", self.yaw_bins, (8, 720), "8 to 720"),
            (
                "analytic_interval",
                self.analytic_interval,
                (1, usize::MAX),
                "at least 1",
            ),
            ("turn_levels", self.turn_levels, (1, 8), "1 to 8"),
        ] {
            if !(lo..=hi).contains(&value) {
                return Err(ConfigError::Count {
                    field,
                    value: value as u64,
                    allowed,
                });
            }
        }
        let half = self.yaw_bins / 2;
        if !self.pivot_bins.iter().all(|b| (1..=half).contains(b)) {
            return Err(ConfigError::PivotBins {
                bins: self.pivot_bins,
                yaw_bins: self.yaw_bins,
            });
        }
        Ok(())
    }

    /// Checks that a map of `width` x `height` (m) fits the lattice keys at this cell size.
    pub fn check_map_extent(&self, width: f64, height: f64) -> Result<(), RequestError> {
        let max_side = f64::from(MAX_LATTICE_CELLS) * self.cell;
        if width.max(height) >= max_side {
            return Err(RequestError::MapTooLarge {
                width,
                height,
                cell: self.cell,
                max_side,
            });
        }
        Ok(())
    }
}

impl Default for PlannerConfig {
    fn default() -> Self {
        Self {
            yaw_bins: 72,
            cell: 0.2,
            heuristic_weight: 1.2,
            analytic_interval: 10,
            analytic_near: 3.0,
            turn_levels: 2,
            pivot_bins: [2, 6],
            shortcut_attempts: 200,
        }
    }
}

/// A previous plan must be a placeable path of at most [`MAX_PREVIOUS_SEGMENTS`] segments
/// whose segments join up (to 1 cm and 0.01 rad).
fn check_previous(previous: &[Segment]) -> Result<(), RequestError> {
    let refuse = |index, reason| Err(RequestError::Previous { index, reason });
    if previous.len() > MAX_PREVIOUS_SEGMENTS {
        return refuse(previous.len(), "a previous plan has at most 10000 segments");
    }
    for (index, s) in previous.iter().enumerate() {
        if !(s.start.is_finite() && super::limits::pose_in_range(s.start.x, s.start.y, s.start.yaw))
        {
            return refuse(
                index,
                "its start must be a finite pose within the map range",
            );
        }
        if crate::path::Path::new(s.start, &[s.shape]).is_err() {
            return refuse(
                index,
                "its shape must have a finite positive length and finite curvatures",
            );
        }
        if let Some(next) = previous.get(index + 1) {
            let end = s.end();
            let gap = end.position().distance(next.start.position());
            if !(gap <= 0.01 && crate::geometry::angle_diff(end.yaw, next.start.yaw).abs() <= 0.01)
            {
                return refuse(index + 1, "it must start where the segment before it ends");
            }
        }
    }
    Ok(())
}
