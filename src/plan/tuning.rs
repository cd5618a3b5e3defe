//! The planner's fixed tunables, in one place.
//!
//! What a request or a planner may choose is in [`crate::plan::Costs`] (the objective) and
//! [`crate::plan::PlannerConfig`] (the lattice); the values below are the design choices
//! behind the stages after and around the search, fixed at build time and read by the stages
//! through [`TUNING`]. Each says what it trades; the measured effect of the defaults is in
//! `docs/planner.md` and `docs/benchmarks.md`.

/// The planner's fixed tunables (see the module docs). Units per field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    // The search.
    /// Most fine motions in a row near a tight spot: enough to pivot and back out of a
    /// pocket, few enough that the fine lattice stays small (each fine state takes about 30
    /// fine checks).
    pub max_fine_depth: u8,
    /// Fine lattice cells per lattice cell side, and fine heading bins per lattice bin.
    pub fine_refine: f64,
    /// Longest straight slide into a tight goal that the stand-in goal targets consider (m).
    pub max_goal_slide: f64,
    /// How much closer than its ends an analytic shot may pass an obstacle without the cost
    /// bound (m).
    pub shot_floor_slack: f64,
    /// What an analytic shot may cost beyond `heuristic_weight` times the heuristic (m): the
    /// curve table's lookup is coarse near the goal.
    pub shot_cost_slack: f64,
    /// Cost of refining a dead end onto the fine lattice (m): done only when the search has
    /// nothing much cheaper to do (about one primitive's length).
    pub refine_cost: f64,
    /// Goal distance fields kept per planner.
    pub distance_cache: usize,
    /// Passable grids (one per map version and footprint radius) kept per planner.
    pub passable_cache: usize,

    // Pricing.
    /// Curvatures closer to zero than this (1/m) have no turn direction: for the turn-change
    /// penalty and the sign-change measure.
    pub sign_deadband: f64,
    /// Longest piece of a drive priced at one clearance sample (m): one sample per search
    /// primitive (0.29 m by default), a few per shot or smoothed segment.
    pub clearance_step: f64,

    // Joint relaxation.
    /// Heading offsets tried at a shortcut joint (rad): up to about two lattice bins either
    /// way.
    pub relax_turns: [f64; 8],
    /// Passes over the joints; a pass that moves none ends early.
    pub relax_passes: usize,

    // The smoother.
    /// Shortest drive piece the smoother and the turn fitting emit (m).
    pub min_piece: f64,
    /// Pivots turning less than this (rad) are folded into a neighbouring run.
    pub min_pivot: f64,
    /// Curvature differences (1/m) the smoother treats as none: a knot this close to zero is
    /// a line's, and knots this close to each other bound one arc (0.005 1/m is a 200 m
    /// radius, whose sagitta over a 5 m piece is 1.6 cm).
    pub kind_tolerance: f64,
    /// The narrowest averaging window tried (m).
    pub last_window: f64,
    /// A smoothed section may cost this fraction more than the one it replaces: smoothness
    /// is worth a little length or clearance cost, not a lot.
    pub smooth_cost_slack: f64,
    /// Length (m) over which a folded pivot's heading change is spread.
    pub fold_length: f64,
    /// Largest curvature step (1/m) between drives in one direction that counts as
    /// continuous (a path with a larger one is replaced by the search's chain, smoothed,
    /// when that has none).
    pub step_tolerance: f64,

    // Turn fitting.
    /// A fitted turn's core may cost this fraction more than the core it replaces: one arc
    /// per turn is worth a little, not a lot.
    pub turn_cost_slack: f64,
    /// A fitted turn's clearance samples may fall this far (m) below the least of the
    /// stretch it replaces (capped at the inflation radius).
    pub turn_clearance_give: f64,
    /// The share of the goal tolerance a fitted last turn may use (the end may land this
    /// fraction of the tolerance from the goal).
    pub goal_slack: f64,

    // Starting in motion.
    /// The share of the sprocket acceleration limit a lead-in's clothoid may use to change
    /// curvature, and the same share to brake while it does (dimensionless): the two add to
    /// 0.8, within the profile's default 10 % reserve, so the profile can always follow it.
    pub lead_in_share: f64,
    /// Length added to a lead-in beyond its stopping distance (m): room for the profile's
    /// curvature window where the search's path joins it.
    pub lead_in_slack: f64,

    // The budget.
    /// The result's reserve: a fixed part (s) ...
    pub reserve_fixed: f64,
    /// ... and a part per metre of path (s/m).
    pub reserve_per_metre: f64,
    /// The search's reserve is at most this fraction of the budget.
    pub search_reserve_cap: f64,
}

impl Tuning {
    /// The values the planner uses.
    pub const DEFAULT: Tuning = Tuning {
        max_fine_depth: 4,
        fine_refine: 4.0,
        max_goal_slide: 2.0,
        shot_floor_slack: 0.05,
        shot_cost_slack: 0.5,
        refine_cost: 0.3,
        distance_cache: 16,
        passable_cache: 16,
        sign_deadband: 1e-3,
        clearance_step: 0.3,
        relax_turns: [-0.2, -0.1, -0.05, -0.02, 0.02, 0.05, 0.1, 0.2],
        relax_passes: 3,
        min_piece: 0.05,
        min_pivot: 0.5 * std::f64::consts::PI / 180.0,
        kind_tolerance: 0.005,
        last_window: 0.1,
        smooth_cost_slack: 0.03,
        fold_length: 0.1,
        step_tolerance: 0.01,
        turn_cost_slack: 0.03,
        turn_clearance_give: 0.01,
        goal_slack: 0.25,
        lead_in_share: 0.4,
        lead_in_slack: 0.2,
        reserve_fixed: 0.3e-3,
        reserve_per_metre: 4e-6,
        search_reserve_cap: 0.1,
    };
}

impl Default for Tuning {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The tunables the stages read.
pub const TUNING: Tuning = Tuning::DEFAULT;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tunables_keep_what_the_stages_rely_on() {
        let t = TUNING;
        // Relaxation treats left and right alike: offsets come in opposite pairs, sorted.
        let turns = t.relax_turns;
        for k in 0..turns.len() {
            assert_eq!(turns[k], -turns[turns.len() - 1 - k]);
        }
        assert!(turns.windows(2).all(|w| w[0] < w[1]) && !turns.contains(&0.0));
        // A fitted end stays inside the goal tolerance.
        assert!(t.goal_slack > 0.0 && t.goal_slack <= 1.0);
        // The narrowest window leaves room for the shortest piece on both sides of a knot.
        assert!(t.min_piece > 0.0 && 2.0 * t.min_piece <= t.last_window);
        // Curvature the smoother leaves (above the kind tolerance) has a turn direction.
        assert!(t.sign_deadband <= t.kind_tolerance);
        // A lead-in's bending and braking together stay within the profile's default reserve.
        assert!(t.lead_in_share > 0.0 && 2.0 * t.lead_in_share <= 0.9);
        // The result's reserve is a share of the budget.
        assert!(t.search_reserve_cap > 0.0 && t.search_reserve_cap < 1.0);
    }
}
