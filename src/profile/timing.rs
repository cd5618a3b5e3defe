//! Timing a path: runs between stops, the curvature the tracks can follow, the TOPP-RA
//! constraints, and pivot time laws.
//!
//! A *run* is a maximal stretch of drive shapes with one direction; the vehicle is at rest
//! at both ends of every run (path start and end, cusps, pivots).
//!
//! **Curvature steps.** Where two shapes meet with different curvature the sprocket speeds
//! would have to jump, which no finite acceleration does at non-zero speed. The tracks can
//! only change their speeds over some distance, so the profile follows the planned curvature
//! averaged over a window of `curvature_window` (default 0.2 m) centred on each point: a step
//! becomes a linear ramp over the window, and a short arc (the planner emits arcs of a few
//! centimetres at the tightest curvature) becomes a lower, wider bump with the same heading
//! change. The speed there is whatever the sprocket acceleration limit allows: with
//! `w_j = g_j(kappa) v`, a ramp of length `l` at constant speed needs
//! `|dw_j/dt| = |Δg_j| v² / l <= A`, so `v <= sqrt(A l / |Δg_j|)`; nothing is pretended
//! drivable at speed. A step followed as a ramp leaves the planned curve by `|Δkappa| l² / 24`
//! (3.7 mm for the default vehicle's line-to-tightest-arc step); the reference poses stay on
//! the planned geometry and the controller absorbs the difference. At the ends of a run the
//! curvature is mirrored, which makes the followed curve turn by exactly the planned heading.
//! Wider windows are faster and less faithful: on the Nav2 forward-mode paths the mean
//! duration ratio is 1.46 at 0.2 m, 1.42 at 0.3 m, 1.35 at 0.5 m, but at 0.3 m the README
//! example's closed-loop cross-track error grows from 1.6 cm to 0.5 m (the feed-forward cuts
//! the S-turns the reference keeps, and the 10 % reserve cannot make up the difference).
//! Continuous-curvature paths need no averaging.
//!
//! **Constraints.** Per track `j`, at every grid point, `w_j = g_j v` with
//! `g_j = inverse(kappa, dir v) / v` from the turning model (linear in `v` for the ideal and
//! fitted models; re-evaluated at the first pass's speed for the physics table), so
//! `|g_j| sqrt(u) <= W'` and `dw_j/dt = g_j a + (dg_j/ds) u` with `u = v²`, `a = u'/2`, where
//! `W' = (1 - reserve) max_sprocket_speed` and `|dw_j/dt| <= A' = (1 - reserve)
//! max_sprocket_accel`. Both ends of each grid interval are constrained; with `g_j` affine in
//! `s` inside an interval (true for the ideal and fitted models) that bounds the whole interval.
//! An optional lateral acceleration limit gives `|kappa| u <= a_lat`.

use super::steer::{SteerRun, SteerState, Steering, PIVOT_STEERING};
use super::stop::Stop;
use super::topp::{self, HalfPlane, ToppProblem};
use super::zones::PathCaps;
use super::ProfileError;
use crate::model::{SprocketSpeeds, TurningModel};
use crate::path::{Direction, MotionState, Path, Shape};

/// Squared-speed grid of one drive run.
#[derive(Debug, Clone)]
pub(crate) struct DriveRun {
    /// Path segment indices covered, in order.
    pub segments: Vec<usize>,
    /// Run-local arc length where each covered segment starts (m).
    pub offsets: Vec<f64>,
    /// Forward or reverse.
    pub direction: Direction,
    /// Arc length of each grid point from the run start (m).
    pub s: Vec<f64>,
    /// Followed curvature at each grid point (1/m).
    pub kappa: Vec<f64>,
    /// Squared path speed at each grid point (m²/s²).
    pub u: Vec<f64>,
    /// Time of each grid point from the run start (s).
    pub t: Vec<f64>,
    /// Steady side-slip angle the model predicts at each grid point (rad).
    pub slip: Vec<f64>,
}

/// Time law of one pivot: trapezoidal (or triangular) yaw rate.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PivotRun {
    /// Path segment index.
    pub segment: usize,
    /// Signed angle (rad).
    pub angle: f64,
    /// Peak yaw rate reached (rad/s, > 0).
    pub peak_rate: f64,
    /// Yaw acceleration (rad/s², > 0).
    pub accel: f64,
    /// Total time (s).
    pub duration: f64,
}

impl PivotRun {
    /// `(angle turned, rate, rate derivative)` at time `tau` into the pivot, unsigned.
    pub(crate) fn state(&self, tau: f64) -> (f64, f64, f64) {
        let theta = self.angle.abs();
        let t_acc = self.peak_rate / self.accel;
        let tau = tau.clamp(0.0, self.duration);
        if tau <= t_acc {
            (0.5 * self.accel * tau * tau, self.accel * tau, self.accel)
        } else if tau >= self.duration - t_acc {
            let r = (self.duration - tau).max(0.0);
            (
                theta - 0.5 * self.accel * r * r,
                self.accel * r,
                -self.accel,
            )
        } else {
            let cruise = tau - t_acc;
            (
                0.5 * self.peak_rate * t_acc + self.peak_rate * cruise,
                self.peak_rate,
                0.0,
            )
        }
    }
}

/// A timed piece of the path.
#[derive(Debug, Clone)]
pub(crate) enum Piece {
    Drive(DriveRun),
    Pivot(PivotRun),
    Steer(SteerRun),
}

impl Piece {
    pub(crate) fn duration(&self) -> f64 {
        match self {
            Piece::Drive(r) => *r.t.last().unwrap_or(&0.0),
            Piece::Pivot(p) => p.duration,
            Piece::Steer(s) => s.duration,
        }
    }
}

/// Limits after the controller's reserve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    /// `W'` (rad/s).
    pub sprocket_speed: f64,
    /// `A'` (rad/s²).
    pub sprocket_accel: f64,
    /// Lateral acceleration limit (m/s²), if any.
    pub lateral_accel: Option<f64>,
    /// Curvature averaging window (m).
    pub curvature_window: f64,
    /// Largest grid spacing (m).
    pub grid_step: f64,
    /// The steering rate limit, for a vehicle that steers.
    pub steering: Option<Steering>,
}

/// What one piece's sprocket limits are scaled by: `(speed, acceleration)`, each in
/// `(0, 1]` (1 for a piece not listed).
pub(crate) type Scales = [(f64, f64)];

/// What one path is timed within: the vehicle's limits less the reserve, each piece's
/// scales, and the speed zones it meets.
pub(crate) struct Bounds<'a> {
    /// The limits after the reserve.
    pub limits: &'a Limits,
    /// Piece `i` within `limits` scaled by `scales[i]`.
    pub scales: &'a Scales,
    /// Speed limits from the map, per segment.
    pub caps: &'a PathCaps,
}

/// Splits `path` into runs and times each one, the first from `start` (at rest, or in
/// motion along the path's first drive), within `bounds`.
pub(crate) fn time_path(
    path: &Path,
    model: &TurningModel,
    bounds: &Bounds<'_>,
    stop: &Stop,
    start: MotionState,
) -> Result<Vec<Piece>, ProfileError> {
    let (limits, scales) = (bounds.limits, bounds.scales);
    check_start(path, model, start)?;
    let mut pieces = Vec::new();
    let mut current: Vec<usize> = Vec::new();
    let mut current_dir = Direction::Forward;
    // The squared speed the next run starts at: the start's for the first, rest after.
    let mut entry = start.speed * start.speed;
    let scaled = |piece: usize| {
        let (speed, accel) = scales.get(piece).copied().unwrap_or((1.0, 1.0));
        Limits {
            sprocket_speed: speed * limits.sprocket_speed,
            sprocket_accel: accel * limits.sprocket_accel,
            ..*limits
        }
    };
    let mut steer = SteerState::new(limits.steering, start);
    let run = |segs: &[usize], entry: &mut f64, pieces: &mut Vec<Piece>, steer: &mut SteerState| {
        let moving = *entry > 0.0;
        // Steering pieces do not count in `scales`' indices.
        let index = pieces.len() - steer.inserted;
        let drive = time_run(path, segs, model, &scaled(index), *entry, bounds.caps)?;
        *entry = 0.0;
        let (first, last) = (drive.kappa[0], drive.kappa[drive.kappa.len() - 1]);
        steer.before(segs[0], first, moving, pieces);
        steer.after(last);
        pieces.push(Piece::Drive(drive));
        Ok::<(), ProfileError>(())
    };
    for (k, seg) in path.segments().iter().enumerate() {
        match seg.shape {
            Shape::Drive { direction, .. } => {
                if !current.is_empty() && direction != current_dir {
                    stop.check("timing")?;
                    run(&current, &mut entry, &mut pieces, &mut steer)?;
                    current.clear();
                }
                current_dir = direction;
                current.push(k);
            }
            Shape::Pivot { angle } => {
                stop.check("timing")?;
                if !current.is_empty() {
                    run(&current, &mut entry, &mut pieces, &mut steer)?;
                    current.clear();
                }
                let cap = bounds.caps.pivot_rate(k);
                let pivot = time_pivot(k, angle, model, limits, cap)?;
                steer.turn_to(k, PIVOT_STEERING, &mut pieces);
                pieces.push(Piece::Pivot(pivot));
            }
        }
    }
    if !current.is_empty() {
        stop.check("timing")?;
        run(&current, &mut entry, &mut pieces, &mut steer)?;
    }
    Ok(pieces)
}

/// A start in motion must continue the path's first shape: a drive in the start's
/// direction, at its curvature, at a speed the tracks can drive there.
fn check_start(path: &Path, model: &TurningModel, start: MotionState) -> Result<(), ProfileError> {
    if !(start.speed.is_finite() && start.curvature.is_finite()) {
        return Err(ProfileError::Start {
            speed: start.speed,
            curvature: start.curvature,
            reason: "speed and curvature must be finite",
        });
    }
    let Some(direction) = start.direction() else {
        return Ok(());
    };
    let refuse = |reason| {
        Err(ProfileError::Start {
            speed: start.speed,
            curvature: start.curvature,
            reason,
        })
    };
    let Some(first) = path.segments().first() else {
        return refuse("the path is empty");
    };
    match first.shape {
        Shape::Pivot { .. } => refuse("the path begins with a pivot"),
        Shape::Drive { direction: d, .. } if d != direction => {
            refuse("the path's first drive goes the other way")
        }
        Shape::Drive { curvature, .. } if (curvature - start.curvature).abs() > 1e-6 => {
            refuse("the path's first drive begins at another curvature")
        }
        Shape::Drive { .. } => match model.command(start.curvature, start.speed) {
            Ok(c) if c.max_wheel_speed() <= model.max_wheel_speed() * (1.0 + 1e-9) => Ok(()),
            _ => refuse("the wheels cannot drive that curvature at that speed"),
        },
    }
}

/// Yaw rate and yaw acceleration limits of a pivot, from the same sprocket limits, the
/// rate at most `rate_cap` (rad/s) when a speed zone limits it.
pub(crate) fn time_pivot(
    segment: usize,
    angle: f64,
    model: &TurningModel,
    limits: &Limits,
    rate_cap: Option<f64>,
) -> Result<PivotRun, ProfileError> {
    // Sprocket speed per unit yaw rate on the pivot ray, refined at the top rate (the physics
    // table's pivot gain varies slowly with speed; the others are linear).
    let probe = 0.1;
    let per_rate = model.pivot_command(probe)?.max_wheel_speed() / probe;
    let mut rate = limits.sprocket_speed / per_rate;
    let per_rate_top = model.pivot_command(rate)?.max_wheel_speed() / rate;
    rate = limits.sprocket_speed / per_rate_top;
    let accel = limits.sprocket_accel / per_rate_top.max(per_rate);
    if let Some(cap) = rate_cap {
        rate = rate.min(cap);
    }
    let theta = angle.abs();
    let (peak, duration) = if theta >= rate * rate / accel {
        (
            rate,
            2.0 * rate / accel + (theta - rate * rate / accel) / rate,
        )
    } else {
        let peak = (theta * accel).sqrt();
        (peak, 2.0 * peak / accel)
    };
    Ok(PivotRun {
        segment,
        angle,
        peak_rate: peak,
        accel,
        duration,
    })
}

/// Curvature as planned along one run: piecewise linear in `s`, with a running heading
/// integral `psi(s) = int_0^s kappa`.
struct RunCurvature {
    /// Run-local start of each shape, and the run length last (m).
    bounds: Vec<f64>,
    /// `(kappa at start, kappa at end)` of each shape (1/m).
    ends: Vec<(f64, f64)>,
    /// `psi` at each shape start (rad per unit direction).
    psi: Vec<f64>,
}

impl RunCurvature {
    fn new(path: &Path, segs: &[usize]) -> Self {
        let (mut bounds, mut ends, mut psi) = (vec![0.0], Vec::new(), vec![0.0]);
        for &k in segs {
            if let Shape::Drive {
                length,
                curvature,
                curvature_end,
                ..
            } = path.segments()[k].shape
            {
                ends.push((curvature, curvature_end));
                let last = *bounds.last().unwrap_or(&0.0);
                bounds.push(last + length);
                let p = *psi.last().unwrap_or(&0.0);
                psi.push(p + 0.5 * (curvature + curvature_end) * length);
            }
        }
        Self { bounds, ends, psi }
    }

    fn length(&self) -> f64 {
        *self.bounds.last().unwrap_or(&0.0)
    }

    /// True when consecutive shapes join with equal curvature (to 1e-9 1/m).
    fn is_continuous(&self) -> bool {
        self.ends
            .windows(2)
            .all(|w| (w[1].0 - w[0].1).abs() <= 1e-9)
    }

    /// The shape `s` (m, within the run) falls in.
    fn shape_at(&self, s: f64) -> usize {
        self.bounds
            .partition_point(|&b| b <= s)
            .clamp(1, self.ends.len())
            - 1
    }

    /// The planned curvature at `s` (1/m), clamped to the run.
    fn planned(&self, s: f64) -> f64 {
        let s = s.clamp(0.0, self.length());
        let i = self.shape_at(s);
        let (k0, k1) = self.ends[i];
        let len = self.bounds[i + 1] - self.bounds[i];
        k0 + (k1 - k0) * ((s - self.bounds[i]) / len).clamp(0.0, 1.0)
    }

    /// `psi(s)`, extended beyond the run by odd reflection about its end values
    /// (`psi(-x) = 2 psi(0) - psi(x)`), i.e. with the curvature mirrored evenly.
    fn heading(&self, s: f64) -> f64 {
        let len = self.length();
        if s < 0.0 {
            return 2.0 * self.psi[0] - self.heading(-s);
        }
        if s > len {
            return 2.0 * self.heading(len) - self.heading(2.0 * len - s);
        }
        let i = self.shape_at(s);
        let (k0, k1) = self.ends[i];
        let len = self.bounds[i + 1] - self.bounds[i];
        let x = s - self.bounds[i];
        self.psi[i] + k0 * x + 0.5 * (k1 - k0) * x * x / len
    }

    /// The followed curvature: the planned one averaged over `[s - h, s + h]`,
    /// `h = min(width, L) / 2`, on the reflected extension. The moving average of `psi` then
    /// equals `psi` at both run ends, so the followed curve turns by exactly the planned
    /// heading change. A run entered in motion (`moving`) must begin at the curvature the
    /// vehicle is on, so there the window narrows to `h <= s`: the followed curvature starts
    /// at the planned one (a lead-in's clothoid, linear in `s`, is followed exactly).
    fn followed(&self, s: f64, width: f64, moving: bool) -> f64 {
        if width <= 0.0 {
            return self.planned(s);
        }
        let mut h = 0.5 * width.min(self.length());
        if moving {
            h = h.min(s);
            if h <= 0.0 {
                return self.planned(s);
            }
        }
        (self.heading(s + h) - self.heading(s - h)) / (2.0 * h)
    }

    /// Grid points: shape boundaries and their ± width/2 neighbours (where the average
    /// bends), refined to at most `step` apart, and at least three on a run of any length.
    fn grid(&self, width: f64, step: f64) -> Vec<f64> {
        let len = self.length();
        let mut knots: Vec<f64> = self
            .bounds
            .iter()
            .flat_map(|&b| [b - 0.5 * width, b, b + 0.5 * width])
            .map(|x| x.clamp(0.0, len))
            .collect();
        knots.sort_by(f64::total_cmp);
        knots.dedup_by(|a, b| (*a - *b).abs() <= 1e-9);
        let mut s = vec![knots[0]];
        for w in knots.windows(2) {
            // A hair below the ratio so 0.1 / 0.02 is 5 intervals, not 6.
            let n = ((w[1] - w[0]) / step - 1e-9).ceil().max(1.0) as usize;
            s.extend((1..=n).map(|i| w[0] + (w[1] - w[0]) * i as f64 / n as f64));
        }
        // A run from rest to rest needs a point between its ends to move at all: one
        // shorter than a step gets its midpoint, where its triangle peaks.
        if s.len() == 2 {
            s.insert(1, 0.5 * (s[0] + s[1]));
        }
        s
    }
}

/// Wheel speeds per unit path speed `(g_l, g_r)` at curvature `kappa`, direction `dir`,
/// speed `v` (a tricycle's drive wheel in both).
fn gains(model: &TurningModel, kappa: f64, dir: f64, v: f64) -> Result<(f64, f64), ProfileError> {
    let [l, r] = model.wheel_gains(kappa, dir * v)?;
    Ok((l, r))
}

/// TOPP-RA over one run from squared speed `entry` (m²/s², 0 at rest) to rest, within the
/// speed zones `caps`; the physics table gets a second pass at the first pass's speeds.
fn time_run(
    path: &Path,
    segs: &[usize],
    model: &TurningModel,
    limits: &Limits,
    entry: f64,
    caps: &PathCaps,
) -> Result<DriveRun, ProfileError> {
    let direction = match path.segments()[segs[0]].shape {
        Shape::Drive { direction, .. } => direction,
        Shape::Pivot { .. } => Direction::Forward,
    };
    let dir = direction.sign();
    let curve = RunCurvature::new(path, segs);
    let offsets = curve.bounds[..curve.bounds.len() - 1].to_vec();
    // A curvature-continuous run is followed as planned: averaging it would only bend the
    // followed curvature between grid points.
    let width = if curve.is_continuous() {
        0.0
    } else {
        limits.curvature_window
    };
    let moving = entry > 0.0;
    let s = curve.grid(width, limits.grid_step);
    let kappa: Vec<f64> = s
        .iter()
        .map(|&x| curve.followed(x, width, moving))
        .collect();
    let u_cap = squared_caps(&s, segs, &offsets, caps);
    let probe = 0.1;
    let mut g: Vec<(f64, f64)> = kappa
        .iter()
        .map(|&k| gains(model, k, dir, probe))
        .collect::<Result<_, _>>()?;
    let solve = |g: &[(f64, f64)]| {
        topp::solve_from(&problem(&s, &kappa, g, limits, &u_cap, entry), entry).ok_or(
            ProfileError::CannotStop {
                speed: entry.sqrt(),
                length: curve.length(),
            },
        )
    };
    let mut u = solve(&g)?;
    if matches!(model, TurningModel::Physics(_)) {
        for ((gi, &k), &ui) in g.iter_mut().zip(&kappa).zip(&u) {
            if let Ok(better) = gains(model, k, dir, ui.sqrt().max(probe)) {
                *gi = better;
            }
        }
        u = solve(&g)?;
    }
    let mut t = Vec::with_capacity(s.len());
    t.push(0.0);
    for i in 1..s.len() {
        let v = u[i - 1].sqrt() + u[i].sqrt();
        if v <= 0.0 {
            return Err(ProfileError::Stalled { at: s[i] });
        }
        t.push(t[i - 1] + 2.0 * (s[i] - s[i - 1]) / v);
    }
    // Side slip at each grid point, from the sprockets the gains give at that speed.
    let slip = g
        .iter()
        .zip(&u)
        .map(|(&(gl, gr), &ui)| {
            let v = ui.sqrt();
            if v <= 1e-9 || !model.may_slip() {
                return 0.0;
            }
            model
                .forward(SprocketSpeeds::new(gl * v, gr * v))
                .map(|m| m.side_slip())
                .unwrap_or(0.0)
        })
        .collect();
    Ok(DriveRun {
        slip,
        segments: segs.to_vec(),
        offsets,
        direction,
        s,
        kappa,
        u,
        t,
    })
}

/// Per grid point of a run, the squared speed cap (m²/s², infinite where unlimited) of the
/// speed zones: the lowest `v_max²` of the limited pieces meeting either grid interval the
/// point ends, so an interval that meets a zone starts and ends within its limit.
fn squared_caps(s: &[f64], segs: &[usize], offsets: &[f64], caps: &PathCaps) -> Vec<f64> {
    let mut u_cap = vec![f64::INFINITY; s.len()];
    for (&k, &offset) in segs.iter().zip(offsets) {
        for &(a, b, v) in caps.of(k) {
            let (a, b) = (a + offset, b + offset);
            // Grid intervals [s_i, s_i+1] overlapping (a, b): i from the last s_i <= a.
            let first = s.partition_point(|&x| x <= a).saturating_sub(1);
            let mut i = first;
            while i + 1 < s.len() && s[i] < b {
                u_cap[i] = u_cap[i].min(v * v);
                u_cap[i + 1] = u_cap[i + 1].min(v * v);
                i += 1;
            }
        }
    }
    u_cap
}

/// The TOPP-RA problem of a run's grid, entered at squared speed `entry` (m²/s²), each grid
/// point's squared speed at most `u_cap`. A start faster than the reserve or a zone allows
/// (the controller was using it, or it is already in the zone) may stay above the speed
/// bound while it brakes at the acceleration limit: the bound is raised to
/// `entry - 2 int a_max ds`, `a_max = A' / max |g_j|`, until that falls below it.
fn problem(
    s: &[f64],
    kappa: &[f64],
    g: &[(f64, f64)],
    limits: &Limits,
    u_cap: &[f64],
    entry: f64,
) -> ToppProblem {
    let n = s.len();
    let w = limits.sprocket_speed;
    let acc = limits.sprocket_accel;
    let gmax = |i: usize| g[i].0.abs().max(g[i].1.abs());
    let mut braking = entry;
    let mut u_max: Vec<f64> = (0..n)
        .map(|i| {
            if i > 0 {
                braking -= 2.0 * acc / gmax(i - 1).max(gmax(i)) * (s[i] - s[i - 1]);
            }
            let mut m = (w / gmax(i)).powi(2).min(u_cap[i]);
            if let Some(st) = limits.steering {
                // Both intervals the point ends: |d gamma / ds| v <= rate.
                let rate = |a: usize| st.interval_rate(kappa[a], kappa[a + 1], s[a + 1] - s[a]);
                let before = if i > 0 { rate(i - 1) } else { 0.0 };
                let after = if i + 1 < n { rate(i) } else { 0.0 };
                let steepest = before.max(after);
                if steepest > 0.0 {
                    m = m.min((st.rate / steepest).powi(2));
                }
            }
            if let Some(lat) = limits.lateral_accel {
                if kappa[i] != 0.0 {
                    m = m.min(lat / kappa[i].abs());
                }
            }
            m.max(braking)
        })
        .collect();
    u_max[0] = entry;
    u_max[n - 1] = 0.0;
    let mut problem = ToppProblem::new(u_max);
    for i in 0..n - 1 {
        let ds = s[i + 1] - s[i];
        let h = 0.5 / ds;
        let mut planes = [HalfPlane {
            p: 0.0,
            q: 0.0,
            c: 0.0,
        }; 8];
        let mut k = 0;
        for (g0, g1) in [(g[i].0, g[i + 1].0), (g[i].1, g[i + 1].1)] {
            let slope = (g1 - g0) / ds;
            // At the start: g0 a + slope u_i; at the end: g1 a + slope u_{i+1}.
            for (p, q) in [(-g0 * h + slope, g0 * h), (-g1 * h, g1 * h + slope)] {
                planes[k] = HalfPlane { p, q, c: acc };
                planes[k + 1] = HalfPlane {
                    p: -p,
                    q: -q,
                    c: acc,
                };
                k += 2;
            }
        }
        problem.push_interval(&planes);
    }
    problem
}
