//! Baseline: PID with model feed-forward, in the same sampled loop.
//!
//! `u = (ÿ_r + a1 ẏ_r)/b0 + K_p e + K_i ∫e + K_d ė`, `e = y_r − y`, with the
//! nominal model `a1, b0` (what the adaptive controllers start from), `ė`
//! from `ẏ_r` minus a first-order filtered difference of `y`, forward-Euler
//! integration, anti-windup by not integrating while saturated.
//! [`PidGains::for_bandwidth`] places the closed-loop poles of the nominal
//! plant `b0/(s(s + a1))` at `−ω` (triple); [`PidGains::with_poles`] places a
//! double pole at `−ω` (the bandwidth) and the third at `−ω_i` (the integral
//! action's corner), the two knobs a sweep tunes per experiment.

use super::{ControlSample, SampledController};
use arc_core::StateError;

/// PID and feed-forward settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// Proportional gain (V/m).
    pub kp: f64,
    /// Integral gain (V/(m s)).
    pub ki: f64,
    /// Derivative gain (V s/m).
    pub kd: f64,
    /// Nominal a1 of the feed-forward (1/s).
    pub a1: f64,
    /// Nominal b0 of the feed-forward (m/s²/V).
    pub b0: f64,
    /// Time constant of the velocity filter (s).
    pub tau_d: f64,
}

impl PidGains {
    /// Triple closed-loop pole at `−omega` (rad/s) for `b0/(s(s + a1))`:
    /// `(s + ω)³ = s³ + (a1 + b0 K_d) s² + b0 K_p s + b0 K_i`.
    pub fn for_bandwidth(omega: f64, a1: f64, b0: f64) -> Self {
        Self::with_poles(omega, omega, a1, b0)
    }

    /// Closed-loop poles at `−omega` (double) and `−omega_i` (rad/s) for the
    /// nominal `b0/(s(s + a1))`:
    /// `(s + ω)²(s + ω_i) = s³ + (a1 + b0 K_d) s² + b0 K_p s + b0 K_i`, so
    /// `K_d = (2ω + ω_i − a1)/b0`, `K_p = (ω² + 2ω ω_i)/b0`,
    /// `K_i = ω² ω_i/b0`; the velocity filter's time constant is `1/(10 ω)`.
    pub fn with_poles(omega: f64, omega_i: f64, a1: f64, b0: f64) -> Self {
        Self {
            kp: (omega * omega + 2.0 * omega * omega_i) / b0,
            ki: omega * omega * omega_i / b0,
            kd: (2.0 * omega + omega_i - a1) / b0,
            a1,
            b0,
            tau_d: 1.0 / (10.0 * omega),
        }
    }
}

/// The PID controller's state.
#[derive(Clone, Debug)]
pub struct Pid {
    gains: PidGains,
    sample_time: f64,
    u_max: Option<f64>,
    integral: f64,
    velocity: f64,
    last_y: Option<f64>,
}

impl Pid {
    /// A PID at rest.
    pub fn new(gains: PidGains, sample_time: f64, u_max: Option<f64>) -> Self {
        Self {
            gains,
            sample_time,
            u_max,
            integral: 0.0,
            velocity: 0.0,
            last_y: None,
        }
    }
}

impl SampledController for Pid {
    fn sample(&mut self, _t: f64, y: f64, yr: &[f64]) -> Result<ControlSample, StateError> {
        if !y.is_finite() {
            return Err(StateError::NonFinite {
                field: "y",
                index: 0,
            });
        }
        if let Some(i) = yr.iter().position(|v| !v.is_finite()) {
            return Err(StateError::NonFinite {
                field: "yr",
                index: i,
            });
        }
        let g = &self.gains;
        let h = self.sample_time;
        let raw = self.last_y.map_or(0.0, |last| (y - last) / h);
        let alpha = h / (g.tau_d + h);
        self.velocity += alpha * (raw - self.velocity);
        self.last_y = Some(y);
        let (r, rd) = (yr[0], yr.get(1).copied().unwrap_or(0.0));
        let rdd = yr.get(2).copied().unwrap_or(0.0);
        let e = r - y;
        let ed = rd - self.velocity;
        let u_law = (rdd + g.a1 * rd) / g.b0 + g.kp * e + g.ki * self.integral + g.kd * ed;
        let (u, saturated) = match self.u_max {
            Some(m) if u_law.abs() > m => (m.copysign(u_law), true),
            _ => (u_law, false),
        };
        if !saturated {
            self.integral += h * e;
        }
        Ok(ControlSample { u, saturated })
    }

    fn theta_hat(&self) -> &[f64] {
        &[]
    }
}
