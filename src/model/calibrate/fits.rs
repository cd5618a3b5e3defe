//! The three robust fits of a calibration, each holding what the logs do not excite at its
//! base value, and the replays and residuals that judge the result.

use super::robust::huber;
use super::{Estimate, Observation, Replay, TwistResiduals, NAMES, TOLERANCE, UNITS};
use crate::geometry::wrap_angle;
use crate::model::fit::FitCoefficients;
use crate::model::fitted::FittedModel;
use crate::model::motion::{BodyMotion, SprocketSpeeds};
use nalgebra::{DMatrix, DVector};

/// One constant as a fit found it.
#[derive(Debug, Clone, Copy)]
struct Constant {
    value: f64,
    /// `None`: not excited.
    std_error: Option<f64>,
    identified: bool,
}

/// What the fits found: c1, c2, c3, c4, icr_offset.
#[derive(Debug, Clone)]
pub(super) struct Fits {
    constants: [Constant; 5],
    /// The pivots' own yaw gain, when there are pivots.
    pub pivot_gain: Option<f64>,
    /// The most rows one fit down-weighted.
    pub downweighted: usize,
}

/// One linear fit's outcome per column.
struct Group {
    value: Vec<f64>,
    std_error: Vec<Option<f64>>,
    identified: Vec<bool>,
    downweighted: usize,
}

impl Group {
    fn constant(&self, column: usize) -> Constant {
        Constant {
            value: self.value[column],
            std_error: self.std_error[column],
            identified: self.identified[column],
        }
    }
}

/// Fits `y = sum_j theta_j x_j` robustly; `base` holds each column's value when the logs
/// do not determine it to `tolerance`. Columns are in priority order: when two are
/// collinear over the rows, the later one is held.
fn fit_group(
    columns: &[Vec<f64>],
    y: &[f64],
    base: &[f64],
    tolerance: &[f64],
    correlation: f64,
) -> Group {
    let p = columns.len();
    let mut group = Group {
        value: base.to_vec(),
        std_error: vec![None; p],
        identified: vec![false; p],
        downweighted: 0,
    };
    // A column without energy is not excited at all.
    let mut free: Vec<bool> = columns
        .iter()
        .map(|c| c.iter().map(|v| v * v).sum::<f64>() > 0.0)
        .collect();
    loop {
        let active: Vec<usize> = (0..p).filter(|&j| free[j]).collect();
        if active.is_empty() {
            return group;
        }
        let n = y.len();
        let x = DMatrix::from_fn(n, active.len(), |i, k| columns[active[k]][i]);
        let rhs = DVector::from_fn(n, |i, _| {
            y[i] - (0..p)
                .filter(|&j| !free[j])
                .map(|j| base[j] * columns[j][i])
                .sum::<f64>()
        });
        let Some(fit) = huber(&x, &rhs, correlation) else {
            let last = *active.last().expect("not empty");
            free[last] = false;
            continue;
        };
        let loose: Vec<usize> = active
            .iter()
            .enumerate()
            .filter(|&(k, &j)| fit.std_error[k] > tolerance[j])
            .map(|(_, &j)| j)
            .collect();
        for (k, &j) in active.iter().enumerate() {
            group.std_error[j] = Some(fit.std_error[k]);
        }
        if loose.is_empty() {
            for (k, &j) in active.iter().enumerate() {
                group.value[j] = fit.theta[k];
                group.identified[j] = true;
            }
            group.downweighted = fit.downweighted;
            return group;
        }
        for j in loose {
            free[j] = false;
        }
    }
}

impl Fits {
    /// Runs the yaw, forward and lateral fits on `obs`, starting from `base`.
    pub(super) fn run(base: &FittedModel, obs: &[Observation], correlation: f64) -> Self {
        let c0 = base.coefficients;
        let (r, d) = (base.sprocket_radius, base.gauge);
        let arcs: Vec<&Observation> = obs.iter().filter(|o| !o.pivot).collect();
        let diff = |o: &Observation| o.sprockets.right - o.sprockets.left;
        let sum = |o: &Observation| o.sprockets.right + o.sprockets.left;

        // w_z = c3 r (w_r - w_l) / d over the arcs.
        let yaw = fit_group(
            &[arcs.iter().map(|o| r * diff(o) / d).collect()],
            &arcs.iter().map(|o| o.twist.yaw_rate).collect::<Vec<_>>(),
            &[c0.c3],
            &[TOLERANCE[2]],
            correlation,
        );
        let c3 = yaw.value[0];

        // v_x = (c3 c1) r (w_l + w_r) / 2 + (c3 c2) r |w_r - w_l| / d sgn(w_l + w_r).
        let forward = fit_group(
            &[
                arcs.iter().map(|o| 0.5 * r * sum(o)).collect(),
                arcs.iter()
                    .map(|o| r * diff(o).abs() / d * sum(o).signum())
                    .collect(),
            ],
            &arcs
                .iter()
                .map(|o| o.twist.forward_speed)
                .collect::<Vec<_>>(),
            &[c3 * c0.c1, c3 * c0.c2],
            &[TOLERANCE[0] * c3, TOLERANCE[1] * c3],
            correlation,
        );
        let (c1, c2) = (forward.value[0] / c3, forward.value[1] / c3);

        // v_y = -x_0 w_z - v_x c4 v|v|, with the twist the fits so far predict.
        let kinematic = FittedModel {
            coefficients: FitCoefficients {
                c1,
                c2,
                c3,
                c4: 0.0,
            },
            icr_offset: 0.0,
            ..*base
        };
        let predicted: Vec<BodyMotion> =
            obs.iter().map(|o| kinematic.motion(o.sprockets)).collect();
        let lateral = fit_group(
            &[
                predicted.iter().map(|m| -m.yaw_rate).collect(),
                obs.iter()
                    .zip(&predicted)
                    .map(|(o, m)| match o.pivot {
                        true => 0.0,
                        false => -m.forward_speed * diff(o) * diff(o).abs(),
                    })
                    .collect(),
            ],
            &obs.iter()
                .map(|o| o.twist.lateral_speed)
                .collect::<Vec<_>>(),
            &[base.icr_offset, c0.c4],
            &[TOLERANCE[4], TOLERANCE[3]],
            correlation,
        );

        let pivots: Vec<&Observation> = obs.iter().filter(|o| o.pivot).collect();
        let pivot_gain = (pivots.len() >= super::MIN_USABLE_SAMPLES)
            .then(|| {
                let x = DMatrix::from_fn(pivots.len(), 1, |i, _| r * diff(pivots[i]) / d);
                let y = DVector::from_fn(pivots.len(), |i, _| pivots[i].twist.yaw_rate);
                huber(&x, &y, correlation).map(|f| f.theta[0])
            })
            .flatten();

        // The speed fit measures c3 c1 and c3 c2: without c3 neither factor is known.
        let over_c3 = |c: Constant| Constant {
            value: c.value / c3,
            std_error: c.std_error.map(|s| s / c3),
            identified: c.identified && yaw.identified[0],
        };
        Fits {
            constants: [
                over_c3(forward.constant(0)),
                over_c3(forward.constant(1)),
                yaw.constant(0),
                lateral.constant(1),
                lateral.constant(0),
            ],
            pivot_gain,
            downweighted: yaw
                .downweighted
                .max(forward.downweighted)
                .max(lateral.downweighted),
        }
    }

    /// The constants in the order c1, c2, c3, c4, icr_offset.
    pub(super) fn estimates(&self, base: &FittedModel) -> Vec<Estimate> {
        let c = base.coefficients;
        let base_values = [c.c1, c.c2, c.c3, c.c4, base.icr_offset];
        (0..5)
            .map(|j| {
                let c = self.constants[j];
                Estimate {
                    name: NAMES[j],
                    unit: UNITS[j],
                    value: if c.identified {
                        c.value
                    } else {
                        base_values[j]
                    },
                    base: base_values[j],
                    std_error: c.std_error,
                    tolerance: TOLERANCE[j],
                    identified: c.identified,
                }
            })
            .collect()
    }
}

/// RMS twist residuals of `model` over `obs`.
pub(super) fn residuals(model: &FittedModel, obs: &[Observation]) -> TwistResiduals {
    let n = obs.len().max(1) as f64;
    let mut sums = [0.0; 3];
    for o in obs {
        let m = model.motion(o.sprockets);
        sums[0] += (m.forward_speed - o.twist.forward_speed).powi(2);
        sums[1] += (m.lateral_speed - o.twist.lateral_speed).powi(2);
        sums[2] += (m.yaw_rate - o.twist.yaw_rate).powi(2);
    }
    TwistResiduals {
        forward_speed: (sums[0] / n).sqrt(),
        lateral_speed: (sums[1] / n).sqrt(),
        yaw_rate: (sums[2] / n).sqrt(),
    }
}

/// Dead reckoning of `log` from its first pose with `base` and `model`: midpoint steps with
/// the mean sprocket speeds of each interval. The distance is measured between poses at
/// least `window` (s) apart, so pose noise does not lengthen it.
pub(super) fn replay(
    log: &super::DrivingLog,
    base: &FittedModel,
    model: &FittedModel,
    window: f64,
) -> Replay {
    let s = &log.samples;
    let run = |m: &FittedModel| {
        let Some(first) = s.first() else {
            return (0.0, 0.0);
        };
        let (mut x, mut y, mut yaw) = (first.x, first.y, first.yaw);
        for pair in s.windows(2) {
            let dt = pair[1].t - pair[0].t;
            let twist = m.motion(SprocketSpeeds::new(
                0.5 * (pair[0].left + pair[1].left),
                0.5 * (pair[0].right + pair[1].right),
            ));
            let mid = yaw + 0.5 * dt * twist.yaw_rate;
            let (sn, cs) = mid.sin_cos();
            x += dt * (twist.forward_speed * cs - twist.lateral_speed * sn);
            y += dt * (twist.forward_speed * sn + twist.lateral_speed * cs);
            yaw += dt * twist.yaw_rate;
        }
        let last = s.last().expect("not empty");
        (
            (x - last.x).hypot(y - last.y),
            wrap_angle(yaw - last.yaw).abs(),
        )
    };
    let (base_position_error, base_heading_error) = run(base);
    let (position_error, heading_error) = run(model);
    Replay {
        log: log.name.clone(),
        duration: match (s.first(), s.last()) {
            (Some(a), Some(b)) => b.t - a.t,
            _ => 0.0,
        },
        distance: travelled(s, window),
        base_position_error,
        position_error,
        base_heading_error,
        heading_error,
    }
}

/// Path length through the poses at least `spacing` (s) apart, and the last one.
fn travelled(s: &[super::LogSample], spacing: f64) -> f64 {
    let Some(mut at) = s.first() else {
        return 0.0;
    };
    let mut length = 0.0;
    for (i, p) in s.iter().enumerate() {
        if p.t - at.t >= spacing || i + 1 == s.len() {
            length += (p.x - at.x).hypot(p.y - at.y);
            at = p;
        }
    }
    length
}
