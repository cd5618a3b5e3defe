//! The planner: validates a request, runs hybrid A* over turning-model primitives and
//! post-processes the result. One `Planner` serves many requests and threads; per-vehicle
//! tables are built once and per-map data is cached by map version.

use super::analytic::{CurveDistanceTable, CurveKind, TableConfig};
use super::budget::{Budget, StageReport, Stages};
use super::error::{ConfigError, PlanError};
use super::obstacle_heuristic::{CellPenalty, LazyDistance, PassableGrid};
use super::primitives::arc_command;
use super::primitives::PrimitiveSet;
use super::request::{PlanMode, PlanRequest, PlannerConfig};
use super::result::PlanResult;
use super::smooth::SmoothLimits;
use crate::geometry::{wrap_angle, Pose2};
use crate::map::{CollisionChecker, Footprint, MapHandle, PointObstacles, PointOverlay, SlipCurve};
use crate::model::{ModelError, ModelKind, TurningModel, Vehicle, VehicleProfile};
use crate::path::MotionState;
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Instant;

mod finish;
mod motion;
mod passes;
mod reuse;

use passes::Searched;

/// A shared, lazily completed goal distance field.
type SharedField = Arc<Mutex<LazyDistance>>;

/// (map version, disc radius bits).
type PassableKey = (u64, u64);

/// (map version, disc radius bits, goal cell, clearance pricing bits).
type FieldKey = (u64, u64, usize, [u64; 4]);

/// How many goal distance fields to keep per planner: [`crate::plan::Tuning::distance_cache`].
const DISTANCE_CACHE: usize = crate::plan::tuning::TUNING.distance_cache;

/// How many passable grids to keep per planner: [`crate::plan::Tuning::passable_cache`].
const PASSABLE_CACHE: usize = crate::plan::tuning::TUNING.passable_cache;

/// Plans for one vehicle and turning model.
pub struct Planner {
    vehicle: VehicleProfile,
    model: TurningModel,
    /// Per sprocket or drive wheel (rad/s²).
    max_wheel_accel: f64,
    footprint: Footprint,
    config: PlannerConfig,
    primitives: Vec<(PlanMode, PrimitiveSet)>,
    /// Side slip at the planned speed per curvature, for footprint checks and body headings.
    slip: Arc<SlipCurve>,
    smooth_limits: SmoothLimits,
    dubins: OnceLock<Option<CurveDistanceTable>>,
    reeds_shepp: OnceLock<Option<CurveDistanceTable>>,
    /// Keyed by (map version, disc radius bits).
    passable: Mutex<VecDeque<(PassableKey, Arc<PassableGrid>)>>,
    /// Keyed by (map version, disc radius bits, goal cell).
    distances: Mutex<VecDeque<(FieldKey, SharedField)>>,
}

impl std::fmt::Debug for Planner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Planner")
            .field("vehicle", &self.vehicle.name())
            .field("model", &self.model.kind())
            .field("config", &self.config)
            .finish()
    }
}

/// Why a planner could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlannerError {
    /// The turning model failed to build or to produce primitives.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The footprint is unusable.
    #[error("bad footprint: {0}")]
    Footprint(#[from] crate::map::FootprintError),
    /// A config field is out of range.
    #[error("invalid planner config: {0}")]
    Config(#[from] ConfigError),
}

impl Planner {
    /// A planner for the tracked `vehicle` using the turning model `kind`.
    pub fn new(
        vehicle: &Vehicle,
        kind: ModelKind,
        config: PlannerConfig,
    ) -> Result<Self, PlannerError> {
        Self::for_profile(&VehicleProfile::Tracked(vehicle.clone()), kind, config)
    }

    /// A planner for a vehicle of either kind, using the turning model `kind` (a tricycle
    /// has one model, its kinematics, whichever is asked).
    pub fn for_profile(
        vehicle: &VehicleProfile,
        kind: ModelKind,
        config: PlannerConfig,
    ) -> Result<Self, PlannerError> {
        config.validate()?;
        let model = TurningModel::for_profile(kind, vehicle)?;
        let (length, width, offset) = vehicle.footprint();
        let footprint = Footprint::new(length, width)?.with_offset(offset)?;
        let primitives = PlanMode::ALL
            .iter()
            .map(|&m| PrimitiveSet::new(&model, &config, m).map(|p| (m, p)))
            .collect::<Result<Vec<_>, _>>()?;
        let slip = Arc::new(slip_curve(&model)?);
        let max_wheel_accel = vehicle.max_wheel_accel();
        let smooth_limits = smooth_limits(&model, vehicle)?;
        Ok(Self {
            vehicle: vehicle.clone(),
            model,
            max_wheel_accel,
            footprint,
            config,
            primitives,
            slip,
            smooth_limits,
            dubins: OnceLock::new(),
            reeds_shepp: OnceLock::new(),
            passable: Mutex::new(VecDeque::new()),
            distances: Mutex::new(VecDeque::new()),
        })
    }

    /// The turning model in use.
    pub fn model(&self) -> &TurningModel {
        &self.model
    }

    /// The vehicle profile.
    pub fn vehicle(&self) -> &VehicleProfile {
        &self.vehicle
    }

    /// The search config.
    pub fn config(&self) -> &PlannerConfig {
        &self.config
    }

    /// The footprint collision checks use.
    pub fn footprint(&self) -> &Footprint {
        &self.footprint
    }

    /// Side slip (body minus path heading, rad) per curvature at the planned speed, which
    /// footprint checks rotate the body by.
    pub fn slip(&self) -> &Arc<SlipCurve> {
        &self.slip
    }

    /// Minimum turning radius of the analytic curves (m): the model's tightest arc.
    pub fn min_radius(&self) -> f64 {
        1.0 / self.model.max_curvature()
    }

    /// The primitive set for `mode`.
    pub fn primitives(&self, mode: PlanMode) -> &PrimitiveSet {
        &self
            .primitives
            .iter()
            .find(|(m, _)| *m == mode)
            .expect("every mode has primitives")
            .1
    }

    /// Builds the per-vehicle heuristic tables now instead of at the first request.
    pub fn warm_up(&self) {
        self.curve_table(CurveKind::Dubins);
        self.curve_table(CurveKind::ReedsShepp);
    }

    /// Prepares `map` now instead of inside a plan's budget: its distance transform and row
    /// bits (whole-map work that the first plan on an unprepared map otherwise does inside
    /// its budget, answering `Timeout` if the budget runs out first), and the 2D heuristic's
    /// passable grid for the footprint without a safety margin. The grid's tiles and the
    /// per-goal distance fields are made lazily inside each search's budget, in proportion to
    /// the area it reaches.
    pub fn prepare(&self, map: &MapHandle) {
        map.prepare_until(None);
        self.passable_grid(map, self.footprint.inscribed_radius());
    }

    /// Drops the cached goal distance fields: the next plan to any goal computes its field
    /// afresh, as a plan to a goal not seen before does (to measure a cold plan, or to free
    /// their memory).
    pub fn forget_goal_fields(&self) {
        self.distances
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clear();
    }

    fn curve_table(&self, kind: CurveKind) -> Option<&CurveDistanceTable> {
        let cell = match kind {
            CurveKind::Dubins => &self.dubins,
            CurveKind::ReedsShepp => &self.reeds_shepp,
        };
        cell.get_or_init(|| {
            // Exact lengths only within one radius of the goal: they cost 2 µs each.
            let mut config = TableConfig::new(self.min_radius());
            config.near_goal = self.min_radius();
            CurveDistanceTable::build(kind, config)
        })
        .as_ref()
    }

    fn passable_grid(&self, map: &MapHandle, radius: f64) -> Arc<PassableGrid> {
        let key = (map.version(), radius.to_bits());
        let mut cache = self.passable.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((_, g)) = cache.iter().find(|(k, _)| *k == key) {
            return g.clone();
        }
        let g = Arc::new(PassableGrid::new(map, self.config.cell, radius));
        cache.push_front((key, g.clone()));
        cache.truncate(PASSABLE_CACHE);
        g
    }

    fn distance_field(
        &self,
        map: &MapHandle,
        radius: f64,
        goal: Pose2,
        penalty: Option<CellPenalty>,
    ) -> Option<SharedField> {
        let grid = self.passable_grid(map, radius);
        let pricing = penalty.map_or([0; 4], |p| {
            [
                p.costs.clearance_weight.to_bits(),
                p.costs.inflation_radius.to_bits(),
                p.costs.clearance_decay.to_bits(),
                p.reach.to_bits(),
            ]
        });
        let key = (
            map.version(),
            radius.to_bits(),
            grid.index_of(goal.position())?,
            pricing,
        );
        let mut cache = self.distances.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(pos) = cache.iter().position(|(k, _)| *k == key) {
            let entry = cache.remove(pos)?;
            let field = entry.1.clone();
            cache.push_front(entry);
            return Some(field);
        }
        let field = Arc::new(Mutex::new(LazyDistance::with_penalty(
            grid,
            goal.position(),
            penalty,
        )?));
        cache.push_front((key, field.clone()));
        cache.truncate(DISTANCE_CACHE);
        Some(field)
    }

    /// Plans on `map` (plus optional sensor `obstacles`) for `request`, within its
    /// `time_budget`: the stages (see [`crate::plan::Stages`]) share one deadline; a timeout
    /// means the search found no path in time, and once it has one the answer is that path,
    /// improved as far as the budget allows.
    pub fn plan(
        &self,
        map: &MapHandle,
        obstacles: Option<Arc<PointObstacles>>,
        request: &PlanRequest,
    ) -> Result<PlanResult, PlanError> {
        let budget = Budget::new(Instant::now(), request.time_budget);
        let request = self.normalise(request)?;
        self.check_map_size(map)?;
        let mut stages = Stages::default();
        // Whole-map work on a map not prepared yet counts against the budget too.
        let began = Instant::now();
        let prepared = map.is_prepared();
        if !map.prepare_until(budget.deadline()) {
            return Err(PlanError::Timeout {
                elapsed_ms: budget.elapsed_ms(),
                expansions: 0,
                closest: None,
            });
        }
        if !prepared {
            stages.prepare = StageReport::since(began, true);
        }
        let overlay = self.overlay(map, obstacles, &request, &budget)?;
        let with_points = |c: CollisionChecker| match &overlay {
            Some(o) => c.with_own_overlay(o.clone()),
            None => c,
        };
        let exact = with_points(CollisionChecker::new(map.clone(), self.footprint.clone()))
            .with_slip(self.slip.clone());
        self.check_ends(&exact, &request)?;
        if let Some(previous) = request.previous.clone() {
            let began = Instant::now();
            let margin = usable_margin(&exact, &request);
            let checker = with_points(CollisionChecker::new(map.clone(), self.grown(margin)?))
                .with_slip(self.slip.clone());
            let rest = self.reusable_rest(&checker, &request, &previous, budget.deadline());
            stages.reuse = StageReport::since(began, true);
            if let Some(rest) = rest {
                let searched = Searched {
                    raw: Vec::new(),
                    expansions: 0,
                    shots: 0,
                };
                let mut result = self.assemble(
                    map, &exact, &checker, &request, rest, searched, margin, &budget, stages,
                );
                result.stats.reused = true;
                return Ok(result);
            }
        }
        // A moving start: the search starts where a lead-in ends (see `plan/lead_in.rs`).
        let mut leads = if request.start_state.is_moving() {
            self.free_lead_ins(&exact, &request)?
        } else {
            Vec::new()
        };
        let margin = leads
            .iter()
            .map(|l| {
                usable_margin(
                    &exact,
                    &request.clone().starting_at(l.end(), MotionState::REST),
                )
            })
            .fold(usable_margin(&exact, &request), f64::min);
        let checker = with_points(CollisionChecker::new(map.clone(), self.grown(margin)?))
            .with_slip(self.slip.clone());
        let (cached, mut distance) = self.goal_field(map, overlay.as_ref(), &checker, &request)?;
        let began = Instant::now();
        self.rank_lead_ins(map, &mut distance, &mut leads, &budget);
        let (searched, lead, search_request) =
            self.search_after_lead_ins(map, &checker, &mut distance, &request, leads, &budget);
        if let Some(shared) = cached {
            give_back(&shared, distance);
        }
        let searched = searched?;
        stages.search = StageReport::since(began, true);
        let mut segments = self.post_process(
            searched.raw,
            &checker,
            &search_request,
            &budget,
            &mut stages,
        )?;
        if let Some(lead) = lead {
            segments.splice(0..0, lead.segments);
        }
        Ok(self.assemble(
            map,
            &exact,
            &checker,
            &request,
            segments,
            Searched {
                raw: Vec::new(),
                ..searched
            },
            margin,
            &budget,
            stages,
        ))
    }

    /// Sensor points rasterised onto `map` once for this request (both checkers and the goal
    /// field share it); `None` when no point blocks anything the map does not, so the plan
    /// is the one without them. Exact clearances are held within the reach of every check and
    /// cost this request makes: the footprint grown by the largest margin, plus the clearance
    /// cost's inflation radius.
    fn overlay(
        &self,
        map: &MapHandle,
        obstacles: Option<Arc<PointObstacles>>,
        request: &PlanRequest,
        budget: &Budget,
    ) -> Result<Option<Arc<PointOverlay>>, PlanError> {
        let Some(points) = obstacles.filter(|o| !o.is_empty()) else {
            return Ok(None);
        };
        let reach = self.footprint.circumscribed_radius()
            + std::f64::consts::SQRT_2 * request.safety_margin
            + request.costs.inflation_radius;
        let overlay = PointOverlay::build_until(map, points, reach, budget.deadline()).ok_or(
            PlanError::Timeout {
                elapsed_ms: budget.elapsed_ms(),
                expansions: 0,
                closest: None,
            },
        )?;
        Ok((!overlay.is_empty()).then(|| Arc::new(overlay)))
    }

    /// Refuses maps too large for the lattice keys.
    fn check_map_size(&self, map: &MapHandle) -> Result<(), PlanError> {
        let (w, h) = map.grid().extent();
        Ok(self.config.check_map_extent(w, h)?)
    }

    /// The footprint grown by `margin` (m) on every side.
    fn grown(&self, margin: f64) -> Result<Footprint, PlanError> {
        if margin <= 0.0 {
            return Ok(self.footprint.clone());
        }
        self.footprint
            .grown(margin)
            .map_err(|e| PlanError::Internal(e.into()))
    }

    /// The 2D distance field to the goal, and the shared cached field it was copied from.
    /// Sensor points change per request, so a field with them is neither cached nor shared;
    /// otherwise the search runs on a private copy of the cached field, so concurrent plans
    /// to one goal run in parallel.
    fn goal_field(
        &self,
        map: &MapHandle,
        overlay: Option<&Arc<PointOverlay>>,
        checker: &CollisionChecker,
        request: &PlanRequest,
    ) -> Result<(Option<SharedField>, LazyDistance), PlanError> {
        let radius = checker.footprint().inscribed_radius();
        let penalty = Some(CellPenalty {
            costs: request.costs,
            // The footprint's half length: its clearance where an obstacle is ahead or
            // behind. The half width (less the estimate's slack) would make the 2D cost a
            // bound, but so weak a one that searches expand several times more states.
            reach: checker.footprint().half_length(),
        });
        let goal_outside = || PlanError::GoalOutsideMap {
            x: request.goal.x,
            y: request.goal.y,
        };
        match overlay {
            Some(overlay) => {
                let grid = self
                    .passable_grid(map, radius)
                    .with_overlay(overlay.clone());
                let field =
                    LazyDistance::with_penalty(Arc::new(grid), request.goal.position(), penalty)
                        .ok_or_else(goal_outside)?;
                Ok((None, field))
            }
            None => {
                let shared = self
                    .distance_field(map, radius, request.goal, penalty)
                    .ok_or_else(goal_outside)?;
                let copy = shared.lock().unwrap_or_else(|e| e.into_inner()).clone();
                Ok((Some(shared), copy))
            }
        }
    }

    fn check_ends(&self, checker: &CollisionChecker, r: &PlanRequest) -> Result<(), PlanError> {
        let (s, g) = (r.start, r.goal);
        if !checker.in_bounds(s.position()) {
            return Err(PlanError::StartOutsideMap { x: s.x, y: s.y });
        }
        if !checker.in_bounds(g.position()) {
            return Err(PlanError::GoalOutsideMap { x: g.x, y: g.y });
        }
        if !checker.pose_free(s) {
            return Err(PlanError::StartOccupied {
                x: s.x,
                y: s.y,
                yaw: s.yaw,
            });
        }
        let goal_free = match r.tolerance.yaw {
            Some(_) => checker.pose_free(g),
            None => (0..36).any(|k| {
                checker.pose_free(Pose2::new(
                    g.x,
                    g.y,
                    k as f64 * std::f64::consts::TAU / 36.0,
                ))
            }),
        };
        if !goal_free {
            return Err(PlanError::GoalOccupied {
                x: g.x,
                y: g.y,
                yaw: g.yaw,
            });
        }
        Ok(())
    }
}

/// Side slip (rad, body heading minus path heading) at each curvature, driven with the
/// faster wheel at its limit (the speed the plan's commands ask for).
fn slip_curve(model: &TurningModel) -> Result<SlipCurve, PlannerError> {
    let kmax = model.max_curvature();
    let mut failure = None;
    let curve = SlipCurve::sample(kmax, 65, |k, dir| {
        match arc_command(model, k, dir).and_then(|c| model.motion(c)) {
            Ok(m) => Some(m.side_slip()),
            Err(e) => {
                failure = Some(e);
                None
            }
        }
    });
    match (curve, failure) {
        (Some(c), _) => Ok(c),
        (None, Some(e)) => Err(e.into()),
        (None, None) => Err(PlannerError::Model(ModelError::NonFinite {
            what: "side slip",
            value: f64::NAN,
        })),
    }
}

/// The smoother's limits: the curvature cap, and the window per unit curvature step that
/// makes a step's ramp drivable at top speed within the wheels' acceleration limit and, for
/// a tricycle, its steering rate (`dkappa/ds <= gamma' / (d cos² gamma v)`, tightest straight
/// ahead at top speed).
fn smooth_limits(
    model: &TurningModel,
    vehicle: &VehicleProfile,
) -> Result<SmoothLimits, PlannerError> {
    let kmax = model.max_curvature();
    let top = vehicle.max_speed();
    let max_wheel_accel = vehicle.max_wheel_accel();
    // Largest |d (w_j / v) / d kappa| over the curvature range (rad/s per m/s per 1/m).
    let n = 32;
    let mut slope: f64 = 0.0;
    // At a tenth of top speed the inverse stays within the wheel limit; g is per m/s.
    let probe = 0.1 * top;
    let mut prev = model.wheel_gains(0.0, probe)?;
    for k in 1..=n {
        let kappa = kmax * k as f64 / n as f64;
        let next = model.wheel_gains(kappa, probe)?;
        let dk = kmax / n as f64;
        slope = slope
            .max((next[0] - prev[0]).abs() / dk)
            .max((next[1] - prev[1]).abs() / dk);
        prev = next;
    }
    let mut window = slope * top * top / max_wheel_accel;
    if let Some((wheel_base, rate)) = model.steering_limit() {
        window = window.max(wheel_base * top / rate);
    }
    Ok(SmoothLimits {
        max_curvature: kmax,
        window_per_curvature: window,
    })
}

/// Aims `distance` at the start with the search's deadline: the budget less the reserve for
/// the path expected, whose length is about the 2D route's cost from the start (what the
/// search's first heuristic call settles anyway; at least the straight distance).
fn aim_search(
    map: &MapHandle,
    distance: &mut LazyDistance,
    request: &PlanRequest,
    budget: &Budget,
) -> Option<Instant> {
    let start = request.start.position();
    let straight = start.distance(request.goal.position());
    distance.begin(map, start, budget.search_deadline(straight));
    let route = distance.distance(start);
    let metres = if route.is_finite() {
        route.max(straight)
    } else {
        straight
    };
    let deadline = budget.search_deadline(metres);
    distance.begin(map, start, deadline);
    deadline
}

/// The request's safety margin, reduced to what the ends allow less room for the swept
/// checks' own half step (pose clearance is a lower bound, so the grown footprint is free at
/// both ends and can move).
fn usable_margin(exact: &CollisionChecker, request: &PlanRequest) -> f64 {
    let room = 2.0 * exact.sweep_step();
    request
        .safety_margin
        .min(exact.pose_clearance(request.start).0 - room)
        .min(exact.pose_clearance(request.goal).0 - room)
        .max(0.0)
}

/// Puts a search's copy of a cached goal field back when it settled more cells.
fn give_back(shared: &Mutex<LazyDistance>, distance: LazyDistance) {
    let mut field = shared.lock().unwrap_or_else(|e| e.into_inner());
    if distance.settled_count() > field.settled_count() {
        let mut distance = distance;
        distance.shrink_to_fit();
        *field = distance;
    }
}

impl Planner {
    /// Checks the request's numbers and wraps its headings; a vehicle that cannot turn in
    /// place (a tricycle steering short of a right angle) plans `tracked`, every motion it
    /// has, as `reverse`: forward and reverse without pivots.
    fn normalise(&self, r: &PlanRequest) -> Result<PlanRequest, PlanError> {
        r.validate()?;
        let mut out = r.clone();
        out.start.yaw = wrap_angle(r.start.yaw);
        out.goal.yaw = wrap_angle(r.goal.yaw);
        if out.mode == PlanMode::Tracked && !self.model.can_pivot() {
            out.mode = PlanMode::Reverse;
        }
        Ok(out)
    }
}
