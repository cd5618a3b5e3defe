//! The simulated vehicle: MWD steady-state physics for the current sprocket speeds, with
//! uneven axle loads, sprockets that follow commands through a first-order lag and the
//! acceleration limit, and RK4 integration.
//!
//! The sprocket dynamics do not depend on the pose, so they are advanced exactly (a ramp at
//! the acceleration limit, then the exponential of the lag) and the pose is integrated by
//! classical RK4 with the twist solved at the step's start, middle and end sprocket speeds;
//! the end twist is the next step's start, so each step costs two physics solves.
//!
//! The physics is [`crate::model::LoadedMwd`]: the MWD equilibrium with per-wheel loads and
//! a centre-of-mass offset.

use crate::model::{BodyMotion, LoadedMwd, SprocketSpeeds};

/// The plant state: geometric-centre pose (m, rad) and actual sprocket speeds (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantState {
    /// World x (m).
    pub x: f64,
    /// World y (m).
    pub y: f64,
    /// Body heading (rad, not wrapped while integrating).
    pub yaw: f64,
    /// Actual left sprocket speed (rad/s).
    pub left: f64,
    /// Actual right sprocket speed (rad/s).
    pub right: f64,
}

/// Sprocket actuator: first-order lag `tau` (s) with the acceleration clamped to `accel`
/// (rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// Lag time constant (s, > 0).
    pub lag: f64,
    /// Largest `|dw/dt|` (rad/s²).
    pub accel: f64,
    /// Largest `|w|` (rad/s).
    pub speed: f64,
}

impl Actuator {
    /// Sprocket speed after `dt` (s) from `w` (rad/s) under command `c`, exactly:
    /// `dw/dt = clamp((c - w) / lag, -accel, accel)` with `c` clamped to the speed limit.
    pub fn advance(&self, w: f64, c: f64, dt: f64) -> f64 {
        let c = c.clamp(-self.speed, self.speed);
        let e = c - w;
        let knee = self.accel * self.lag;
        if e.abs() > knee {
            let ramp = (e.abs() - knee) / self.accel;
            if dt <= ramp {
                return w + e.signum() * self.accel * dt;
            }
            let w1 = c - e.signum() * knee;
            return c - (c - w1) * (-(dt - ramp) / self.lag).exp();
        }
        c - e * (-dt / self.lag).exp()
    }
}

/// The simulated vehicle.
#[derive(Debug, Clone)]
pub struct Plant {
    physics: LoadedMwd,
    actuator: Actuator,
    /// Twist at the current sprocket speeds.
    twist: BodyMotion,
    /// Current state.
    pub state: PlantState,
    /// Physics solves that failed (the previous twist was then held).
    pub failures: usize,
}

impl Plant {
    /// A plant with `physics` and `actuator`, starting at `state`.
    pub fn new(physics: LoadedMwd, actuator: Actuator, state: PlantState) -> Self {
        let mut plant = Self {
            physics,
            actuator,
            twist: BodyMotion::default(),
            state,
            failures: 0,
        };
        plant.twist = plant.solve(state.left, state.right, None);
        plant
    }

    fn solve(&mut self, left: f64, right: f64, guess: Option<BodyMotion>) -> BodyMotion {
        match self.physics.solve(SprocketSpeeds::new(left, right), guess) {
            Some(m) => m,
            None => {
                self.failures += 1;
                guess.unwrap_or(self.twist)
            }
        }
    }

    /// World-frame velocity of the geometric centre and yaw rate at heading `yaw`.
    fn pose_rate(&self, m: &BodyMotion, yaw: f64) -> (f64, f64, f64) {
        let (vx, vy) = self.physics.centre_velocity(*m);
        let (sn, cs) = yaw.sin_cos();
        (vx * cs - vy * sn, vx * sn + vy * cs, m.yaw_rate)
    }

    /// Advances by `dt` (s) with the command `c` held.
    pub fn step(&mut self, c: SprocketSpeeds, dt: f64) {
        let x0 = self.state;
        let a = self.actuator;
        let half = (
            a.advance(x0.left, c.left, 0.5 * dt),
            a.advance(x0.right, c.right, 0.5 * dt),
        );
        let end = (
            a.advance(x0.left, c.left, dt),
            a.advance(x0.right, c.right, dt),
        );
        let m0 = self.twist;
        let m_half = self.solve(half.0, half.1, Some(m0));
        let m_end = self.solve(end.0, end.1, Some(m_half));
        let k1 = self.pose_rate(&m0, x0.yaw);
        let k2 = self.pose_rate(&m_half, x0.yaw + 0.5 * dt * k1.2);
        let k3 = self.pose_rate(&m_half, x0.yaw + 0.5 * dt * k2.2);
        let k4 = self.pose_rate(&m_end, x0.yaw + dt * k3.2);
        let w = dt / 6.0;
        self.state = PlantState {
            x: x0.x + w * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
            y: x0.y + w * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
            yaw: x0.yaw + w * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2),
            left: end.0,
            right: end.1,
        };
        self.twist = m_end;
    }
}
