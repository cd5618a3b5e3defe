//! Trajectory tracking by Lyapunov backstepping (Kanayama et al. 1990;
//! docs/profile-control.md), with an integral variant (as in the three-wheel paper's
//! integral backstepping) and a pivot-safe variant, turned into sprocket speeds through the
//! inverse turning model.
//!
//! Errors in the robot frame: `[e_x, e_y] = R(theta)^T [x_r - x, y_r - y]`,
//! `e_theta = theta_r - theta`. The law is
//!
//! - `v = v_r cos(e_theta) + k_x e_x`
//! - `w = w_r + v_r k_y e_y + (|v_r| k_theta + k_p(v_r)) sin(e_theta)`
//!
//! With unicycle error dynamics `e_x' = w e_y - v + v_r cos e_theta`,
//! `e_y' = -w e_x + v_r sin e_theta`, `e_theta' = w_r - w` and Kanayama's
//! `V = (e_x² + e_y²)/2 + (1 - cos e_theta)/k_y`, this gives
//! `V' = -k_x e_x² - (|v_r| k_theta + k_p(v_r)) sin²(e_theta) / k_y <= 0`.
//! Kanayama writes the heading term as `v_r k_theta sin e_theta`; for `v_r < 0` (reversing)
//! that makes `V'` positive, so we use `|v_r|`. `k_p(v_r) = k_pivot max(0, 1 - |v_r| / v_p)`
//! is the pivot-safe term: at `v_r = 0` (pivots, stops) Kanayama's heading feedback vanishes
//! and a heading error would be left uncorrected; `k_p` keeps it, and the Lyapunov argument
//! is unchanged for any non-negative heading gain. It fades out by `v_p = 0.1 m/s` because
//! while driving a stiffer heading loop fights the cross-track correction, which works
//! *through* the heading: in simulation a constant `k_p` doubled the nominal cross-track
//! error and saturated the sprockets on 9 % of the steps.
//!
//! **Default gains** from the linearised lateral error on a straight at speed `v_r`:
//! `e_y'' + |v_r| k_theta e_y' + v_r² k_y e_y = 0`, i.e. per metre travelled
//! `e_y'' + k_theta e_y' + k_y e_y = 0`, critically damped when `k_theta = 2 sqrt(k_y)`.
//! `k_y = 4 /m²` (decay length `1/sqrt(k_y) = 0.5 m`, about a footprint length, and gentle
//! enough that the correcting curvature stays well inside the vehicle's 2.2 /m) gives
//! `k_theta = 4 /m`. `k_x = 2 /s` (0.5 s along-track time constant: a 0.2 m lag asks 0.4 m/s
//! extra, which the sprocket acceleration limit delivers within a second) and `k_p = 2 /s`
//! (the same time constant for heading at rest). The integral variant feeds
//! `e + k_i ∫e` for `e_x, e_y`; along track the linearisation is `z'' + k_x z' + k_x k_i z = 0`
//! with `z = ∫e_x`, critically damped at `k_i = k_x / 4 = 0.5 /s`; the integrals are clamped
//! to `±integral_limit` (0.1 m s) against wind-up.
//!
//! **Adaptive variant.** A skid-steer robot whose centre of mass sits ahead of its geometric
//! centre turns about a point ahead of it too: the centre slides sideways at `-x_0 w`, with
//! `x_0` the ICR offset along the body x axis (0.126 m at walking speed for a 0.1 m offset;
//! docs/model.md). The variant tracks the point `q = p + lambda x̂ h` (`h` the heading's unit
//! vector) instead of the centre, with `lambda` moving toward 1 while the reference moves and
//! toward 0 at rest (at `icr_blend_rate`), and subtracts the point's own speed along the body
//! `d(lambda x̂)/dt` from `v`. For `q` the cross-track dynamics gain `(x_0 - x̂) w`; with
//! `V_a = V + (x_0 - x̂)² / (2 gamma)` the update `x̂' = gamma e_y w` cancels that term, so
//! `V_a' = V'` above (once `lambda = 1`). The update is gated, `x̂' = gamma lambda g e_y w`
//! with `g = max(0, 1 - |e| / adapt_gate)`: large errors (a displaced start, a disturbance)
//! are not the offset's, and learning from them winds the estimate up. The gate leaves
//! `(1 - g)` of the term in `V_a'`, small where the errors are small. The cross-track
//! integral takes the other share, `(1 - g) e_y`: it still works against a large error, but
//! it does not absorb the offset's small steady one, which would stall the estimate (the
//! update then uses the `e_y` the law does, integral included). On a turn of curvature
//! `kappa` the estimate error decays over `k_y / (gamma k_theta kappa²)` m of travel;
//! `gamma = 1` makes that `1 / kappa²`, slower than the lateral loop's 0.5 m for
//! `kappa < 1.4 /m`, so the two do not interact. `x̂` is clamped to `±icr_limit` and
//! survives [`Controller::reset`].
//!
//! Depends on `model` and `profile`, never on `plan`.

use crate::geometry::{angle_diff, Pose2};
use crate::model::{ModelError, SprocketSpeeds, TurningModel};
use crate::profile::{body_to_sprockets, saturate, Reference};
use std::sync::Arc;
use thiserror::Error;

/// Backstepping gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains {
    /// Along-track gain `k_x` (1/s).
    pub k_x: f64,
    /// Cross-track gain `k_y` (1/m²).
    pub k_y: f64,
    /// Heading gain `k_theta` per unit reference speed (1/m).
    pub k_theta: f64,
    /// Heading gain at zero reference speed `k_p` (1/s); used by the pivot-safe variant.
    pub k_pivot: f64,
    /// Reference speed by which the pivot-safe term has faded out, `v_p` (m/s, > 0).
    pub pivot_fade_speed: f64,
    /// Integral gain `k_i` (1/s); used by the integral variant.
    pub k_integral: f64,
    /// Clamp on each error integral (m s).
    pub integral_limit: f64,
    /// Adaptation gain `gamma` of the ICR-offset estimate (dimensionless; see the module
    /// notes); used by the adaptive variant.
    pub k_adapt: f64,
    /// Largest ICR offset the estimate may take, either way along the body x axis (m).
    pub icr_limit: f64,
    /// How fast the control point moves between the geometric centre and the estimated ICR
    /// (share of the offset per second, > 0).
    pub icr_blend_rate: f64,
    /// Position error at which adaptation stops, fading in linearly below it (m, > 0): errors
    /// this large come from a displaced start or a disturbance, not from the ICR offset.
    pub adapt_gate: f64,
}

impl Default for Gains {
    /// Critically damped linearised error dynamics (see the module notes).
    fn default() -> Self {
        Self {
            k_x: 2.0,
            k_y: 4.0,
            k_theta: 4.0,
            k_pivot: 2.0,
            pivot_fade_speed: 0.1,
            k_integral: 0.5,
            integral_limit: 0.1,
            k_adapt: 1.0,
            icr_limit: 0.3,
            icr_blend_rate: 2.0,
            adapt_gate: 0.1,
        }
    }
}

/// Which terms of the law are active.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Variant {
    /// Integral action on the along- and cross-track errors.
    pub integral: bool,
    /// Heading feedback that does not vanish at zero reference speed.
    pub pivot_safe: bool,
    /// Online estimate of the ICR offset, tracked at the estimated ICR while moving.
    pub adaptive: bool,
}

impl Variant {
    /// Kanayama's law (with `|v_r|` in the heading term).
    pub const PLAIN: Variant = Variant {
        integral: false,
        pivot_safe: false,
        adaptive: false,
    };
    /// Plain plus integral action.
    pub const INTEGRAL: Variant = Variant {
        integral: true,
        pivot_safe: false,
        adaptive: false,
    };
    /// Plain plus heading feedback at rest.
    pub const PIVOT_SAFE: Variant = Variant {
        integral: false,
        pivot_safe: true,
        adaptive: false,
    };
    /// Both extra terms; the default.
    pub const FULL: Variant = Variant {
        integral: true,
        pivot_safe: true,
        adaptive: false,
    };
    /// [`Variant::FULL`] plus the ICR-offset estimate.
    pub const ADAPTIVE: Variant = Variant {
        integral: true,
        pivot_safe: true,
        adaptive: true,
    };
}

impl Default for Variant {
    fn default() -> Self {
        Variant::FULL
    }
}

/// Why a controller could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControlError {
    /// A gain is negative, zero where it must be positive, or not finite.
    #[error("controller gain `{field}` = {value} {reason}")]
    InvalidGain {
        /// The gain.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What a valid value looks like.
        reason: &'static str,
    },
    /// The sprocket speed limit is not positive.
    #[error("sprocket speed limit {0} rad/s must be finite and positive")]
    InvalidLimit(f64),
}

/// Pose error in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackingError {
    /// Along-track `e_x` (m, positive: the reference is ahead).
    pub along: f64,
    /// Cross-track `e_y` (m, positive: the reference is to the left).
    pub cross: f64,
    /// Heading `e_theta = theta_r - theta` (rad, in `(-pi, pi]`).
    pub heading: f64,
}

impl TrackingError {
    /// The error of `pose` against reference pose `r`.
    pub fn between(r: Pose2, pose: Pose2) -> Self {
        let b = pose.to_body(r.position());
        Self {
            along: b.x,
            cross: b.y,
            heading: angle_diff(r.yaw, pose.yaw),
        }
    }
}

/// One control step's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Sprocket speeds to command (rad/s), within the limit.
    pub sprockets: SprocketSpeeds,
    /// Commanded body forward speed before saturation (m/s).
    pub v: f64,
    /// Commanded yaw rate before saturation (rad/s).
    pub w: f64,
    /// True when the sprockets were scaled down to the limit.
    pub saturated: bool,
    /// The tracking error this step saw.
    pub error: TrackingError,
}

/// A backstepping tracking controller with its integral state.
#[derive(Debug, Clone)]
pub struct Controller {
    model: Arc<TurningModel>,
    gains: Gains,
    variant: Variant,
    limit: f64,
    /// `(∫e_x, ∫e_y)` (m s).
    integral: (f64, f64),
    /// The ICR offset estimate `x̂` (m, ahead of the geometric centre).
    icr: f64,
    /// The share `lambda` of the estimate the control point sits at (0 at rest, 1 moving).
    blend: f64,
    /// The control point's last offset ahead of the geometric centre, `lambda x̂` (m).
    offset: f64,
}

impl Controller {
    /// A controller commanding sprockets through `model`, saturated at `limit` (rad/s).
    pub fn new(
        model: Arc<TurningModel>,
        gains: Gains,
        variant: Variant,
        limit: f64,
    ) -> Result<Self, ControlError> {
        for (field, value) in [
            ("k_x", gains.k_x),
            ("k_y", gains.k_y),
            ("k_theta", gains.k_theta),
            ("k_pivot", gains.k_pivot),
            ("pivot_fade_speed", gains.pivot_fade_speed),
            ("k_integral", gains.k_integral),
            ("integral_limit", gains.integral_limit),
            ("k_adapt", gains.k_adapt),
            ("icr_limit", gains.icr_limit),
            ("icr_blend_rate", gains.icr_blend_rate),
            ("adapt_gate", gains.adapt_gate),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ControlError::InvalidGain {
                    field,
                    value,
                    reason: "must be finite and non-negative",
                });
            }
        }
        if gains.pivot_fade_speed <= 0.0 {
            return Err(ControlError::InvalidGain {
                field: "pivot_fade_speed",
                value: gains.pivot_fade_speed,
                reason: "must be positive (m/s)",
            });
        }
        for (field, value) in [
            ("icr_blend_rate", gains.icr_blend_rate),
            ("adapt_gate", gains.adapt_gate),
        ] {
            if value <= 0.0 {
                return Err(ControlError::InvalidGain {
                    field,
                    value,
                    reason: "must be positive",
                });
            }
        }
        if gains.k_y <= 0.0 {
            return Err(ControlError::InvalidGain {
                field: "k_y",
                value: gains.k_y,
                reason: "must be positive (it scales the Lyapunov function)",
            });
        }
        if !(limit.is_finite() && limit > 0.0) {
            return Err(ControlError::InvalidLimit(limit));
        }
        Ok(Self {
            model,
            gains,
            variant,
            limit,
            integral: (0.0, 0.0),
            icr: 0.0,
            blend: 0.0,
            offset: 0.0,
        })
    }

    /// Clears the integral state and puts the control point back at the geometric centre;
    /// the ICR estimate, which describes the robot rather than the trajectory, is kept.
    pub fn reset(&mut self) {
        self.integral = (0.0, 0.0);
        self.blend = 0.0;
        self.offset = 0.0;
    }

    /// The ICR offset estimate `x̂` (m, ahead of the geometric centre; 0 unless adaptive).
    pub fn icr_estimate(&self) -> f64 {
        self.icr
    }

    /// Starts the estimate at `x̂` (m; clamped to the limit), e.g. from an earlier run.
    pub fn set_icr_estimate(&mut self, icr: f64) {
        let lim = self.gains.icr_limit;
        self.icr = if icr.is_finite() {
            icr.clamp(-lim, lim)
        } else {
            0.0
        };
    }

    /// Where the control point sits ahead of the geometric centre this step (m), moving the
    /// blend toward 1 while the reference moves and toward 0 at rest. Returns the offset and
    /// its rate (m/s).
    fn control_point(&mut self, r: &Reference, dt: f64) -> (f64, f64) {
        if !self.variant.adaptive {
            return (0.0, 0.0);
        }
        let target = if r.v != 0.0 || r.w != 0.0 { 1.0 } else { 0.0 };
        let step = self.gains.icr_blend_rate * dt;
        self.blend += (target - self.blend).clamp(-step, step);
        let offset = self.blend * self.icr;
        // Both the blend and the estimate move the point: its rate covers both.
        let rate = if dt > 0.0 {
            (offset - self.offset) / dt
        } else {
            0.0
        };
        self.offset = offset;
        (offset, rate)
    }

    /// The body command `(v, w)` (m/s, rad/s) for reference `r` and measured `pose`, advancing
    /// the integrals by `dt` (s).
    pub fn body_command(
        &mut self,
        r: &Reference,
        pose: Pose2,
        dt: f64,
    ) -> (f64, f64, TrackingError) {
        let (offset, offset_rate) = self.control_point(r, dt);
        let g = &self.gains;
        // The tracked point: the geometric centre unless the adaptive variant moved it.
        let point = if offset == 0.0 {
            pose
        } else {
            let (sin, cos) = pose.yaw.sin_cos();
            Pose2::new(pose.x + offset * cos, pose.y + offset * sin, pose.yaw)
        };
        let e = TrackingError::between(r.pose, point);
        let (mut ex, mut ey) = (e.along, e.cross);
        // The gate `g`: the adaptation's share of the cross-track error (0 without it).
        let gate = if self.variant.adaptive {
            (1.0 - e.along.hypot(e.cross) / g.adapt_gate).max(0.0)
        } else {
            0.0
        };
        if self.variant.integral {
            let lim = g.integral_limit;
            self.integral.0 = (self.integral.0 + e.along * dt).clamp(-lim, lim);
            let cross = (1.0 - gate) * e.cross;
            self.integral.1 = (self.integral.1 + cross * dt).clamp(-lim, lim);
            ex += g.k_integral * self.integral.0;
            ey += g.k_integral * self.integral.1;
        }
        let at_rest = if self.variant.pivot_safe {
            g.k_pivot * (1.0 - r.v.abs() / g.pivot_fade_speed).max(0.0)
        } else {
            0.0
        };
        let heading_gain = r.v.abs() * g.k_theta + at_rest;
        // The control point moving along the body adds its own rate to the along-track error.
        let v = r.v * e.heading.cos() + g.k_x * ex - offset_rate;
        let w = r.w + r.v * g.k_y * ey + heading_gain * e.heading.sin();
        if self.variant.adaptive {
            // x̂' = gamma lambda g e_y w: cancels the estimate error's term in V' (module notes).
            let lim = g.icr_limit;
            let rate = g.k_adapt * gate * self.blend * ey * w;
            self.icr = (self.icr + rate * dt).clamp(-lim, lim);
        }
        (v, w, e)
    }

    /// One control step: the law, then the inverse turning model, then saturation that keeps
    /// the commanded curvature.
    pub fn step(&mut self, r: &Reference, pose: Pose2, dt: f64) -> Result<Command, ModelError> {
        let (v, w, error) = self.body_command(r, pose, dt);
        let raw = body_to_sprockets(&self.model, v, w)?;
        let (sprockets, saturated) = saturate(raw, self.limit);
        Ok(Command {
            sprockets,
            v,
            w,
            saturated,
            error,
        })
    }
}
