//! Many routes from one file, for `bench` and `simulate`: start/goal pairs from a JSON pairs
//! file or a MovingAI scenario, the first `--count` of them, checked before any work; and the
//! statistics their summaries share.

use super::map::check_yaw;
use super::plan::PlanSetup;
use super::{value, CliError};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use trackplan::geometry::Pose2;
use trackplan::map::OccupancyGrid;
use trackplan::path::MotionState;
use trackplan::plan::{Planner, RequestError};
use trackplan::tools::pairs::read_pairs;
use trackplan::tools::scenario::load_scen;

/// Where the routes come from.
#[derive(Debug, Args)]
pub struct RouteArgs {
    /// Start/goal pairs: a JSON array of `{"start": [x, y, yaw], "goal": [x, y, yaw]}`.
    #[arg(long, value_name = "FILE")]
    pub pairs: Option<PathBuf>,
    /// MovingAI scenario file; headings are taken from the start toward the goal.
    #[arg(long, value_name = "FILE")]
    pub scen: Option<PathBuf>,
    /// Use at most this many pairs (the first ones) [default: all].
    #[arg(long, value_name = "N", allow_hyphen_values = true, value_parser = value::positive_int)]
    pub count: Option<u64>,
}

impl RouteArgs {
    /// True when a pairs or scenario file is given.
    pub fn given(&self) -> bool {
        self.pairs.is_some() || self.scen.is_some()
    }

    /// The routes, in file order: `(start, goal)` in world metres and radians. Scenario
    /// cells refer to `grid`, the file's own grid before any upsampling.
    pub fn load(&self, grid: &OccupancyGrid) -> Result<Vec<(Pose2, Pose2)>, CliError> {
        let mut pairs: Vec<(Pose2, Pose2)> = if let Some(path) = &self.pairs {
            read_pairs(path)?.iter().map(|p| p.poses()).collect()
        } else if let Some(path) = &self.scen {
            let scen = load_scen(path)?;
            let mut out = Vec::with_capacity(scen.len());
            for s in &scen {
                let a = s.start_world(grid)?;
                let b = s.goal_world(grid)?;
                let yaw = (b.y - a.y).atan2(b.x - a.x);
                out.push((Pose2::new(a.x, a.y, yaw), Pose2::new(b.x, b.y, yaw)));
            }
            out
        } else {
            return Err("one of --pairs FILE.json or --scen FILE.scen is required".into());
        };
        if let Some(n) = self.count {
            pairs.truncate(usize::try_from(n).unwrap_or(usize::MAX));
        }
        if pairs.is_empty() {
            return Err("no pairs to run".into());
        }
        for (i, (a, b)) in pairs.iter().enumerate() {
            if !a.is_finite() || !b.is_finite() {
                return Err(format!("pair {i}: poses must be finite numbers").into());
            }
            check_yaw(a.yaw)
                .and_then(|()| check_yaw(b.yaw))
                .map_err(|e| format!("pair {i}: {e}"))?;
        }
        Ok(pairs)
    }
}

/// Refuses `motion`, the start state every route starts in (`--start-speed`,
/// `--start-curvature`), before any route is planned: when a request cannot have it, or
/// `planner`'s vehicle cannot drive it.
pub fn check_start_state(
    setup: &PlanSetup,
    planner: &Planner,
    motion: MotionState,
) -> Result<(), CliError> {
    let bad = |e: RequestError| {
        CliError::from(format!(
            "--start-speed, --start-curvature: {e} (every route starts in this state)"
        ))
    };
    let mut probe = setup.request(Pose2::default(), Pose2::default(), false)?;
    probe.start_state = motion;
    probe.validate().map_err(bad)?;
    planner.check_start_state(motion).map_err(bad)
}

/// The `q` quantile of sorted values, interpolating linearly between neighbours (so the
/// median of an even count is the midpoint of the middle two); NaN when there are none.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let at = (sorted.len() - 1) as f64 * q;
    let (lo, hi) = (at.floor() as usize, at.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (at - lo as f64)
}

/// The mean of `v`; NaN when it is empty.
pub fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

/// `x` as JSON, `null` when it is not finite (an empty mean).
pub fn finite(x: f64) -> serde_json::Value {
    if x.is_finite() {
        json!(x)
    } else {
        serde_json::Value::Null
    }
}
