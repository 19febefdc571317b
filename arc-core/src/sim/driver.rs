//! The sampled-loop driver: run a controller against a plant for a duration
//! and record a trace. Separate from the control step (which is
//! [`crate::Controller::step`]).

use super::{Plant, Reference};
use crate::{Basis, Controller, StateError};

/// What a controller returns for one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlSample {
    /// The applied control (after the actuator limit).
    pub u: f64,
    /// Whether the limit was active.
    pub saturated: bool,
}

/// Anything that maps a measurement and the reference to a control each sample.
pub trait SampledController: Send {
    /// One sample at time `t` with measurement `y` and `yr = [y_r, …, y_r^(ρ)]`.
    fn sample(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<ControlSample, StateError>;
    /// The current parameter estimate (empty if the controller has none).
    fn theta_hat(&self) -> &[f64];
}

impl<B: Basis + Send> SampledController for Controller<B> {
    fn sample(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<ControlSample, StateError> {
        self.step(t, y, yr).map(|s| ControlSample {
            u: s.u,
            saturated: s.saturated,
        })
    }
    fn theta_hat(&self) -> &[f64] {
        Controller::theta_hat(self)
    }
}

/// Settings of one simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Simulated time (s).
    pub duration: f64,
    /// Sample time T_s (s).
    pub sample_time: f64,
    /// RK4 sub-steps per sample (≥ 1; 10 or more for the motor).
    pub substeps: usize,
    /// Encoder quantum (m); 0 for an exact measurement.
    pub quantum: f64,
    /// Derivatives of the reference the controller needs (its ρ).
    pub rho: usize,
    /// Record every `record_every`-th sample (≥ 1).
    pub record_every: usize,
}

impl Default for SimConfig {
    /// The motor experiments: 2.5 kHz, 10 sub-steps, 1 µm encoder, ρ = 2.
    fn default() -> Self {
        Self {
            duration: 1.0,
            sample_time: 4e-4,
            substeps: 10,
            quantum: 1e-6,
            rho: 2,
            record_every: 1,
        }
    }
}

/// A recorded run (one entry per recorded sample, at the sample instants).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Time t_k (s).
    pub t: Vec<f64>,
    /// True output y(t_k).
    pub y: Vec<f64>,
    /// Reference y_r(t_k).
    pub yr: Vec<f64>,
    /// Tracking error e = y − y_r (true output).
    pub e: Vec<f64>,
    /// Applied control u_k.
    pub u: Vec<f64>,
    /// Whether u_k was saturated.
    pub saturated: Vec<bool>,
    /// θ̂ after the sample's update (empty rows for controllers without θ̂).
    pub theta_hat: Vec<Vec<f64>>,
}

/// Why a simulation stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The controller rejected a sample.
    #[error("at t = {t} s (sample {k}): {source}")]
    Controller {
        /// Time of the sample.
        t: f64,
        /// Sample index.
        k: usize,
        /// The controller's error.
        source: StateError,
    },
    /// The plant's output became non-finite.
    #[error("at t = {t} s the plant's output is not finite (the loop diverged)")]
    Diverged {
        /// Time.
        t: f64,
    },
    /// A setting is out of range.
    #[error("simulation setting {field} = {value}: {why}")]
    Config {
        /// Which setting.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What is valid.
        why: &'static str,
    },
}

/// The encoder model: `y` rounded to a multiple of `q` (`q = 0`: exact).
pub fn quantise(y: f64, q: f64) -> f64 {
    if q > 0.0 {
        q * (y / q).round()
    } else {
        y
    }
}

/// Run `ctl` against `plant` following `reference` (DESIGN.md §4).
pub fn simulate(
    ctl: &mut dyn SampledController,
    plant: &mut dyn Plant,
    reference: &dyn Reference,
    cfg: &SimConfig,
) -> Result<Trace, SimError> {
    let bad = |field, value, why| Err(SimError::Config { field, value, why });
    if !(cfg.sample_time.is_finite() && cfg.sample_time > 0.0) {
        return bad("sample_time", cfg.sample_time, "must be positive");
    }
    if !(cfg.duration.is_finite() && cfg.duration >= 0.0) {
        return bad("duration", cfg.duration, "must be ≥ 0");
    }
    if !(cfg.quantum.is_finite() && cfg.quantum >= 0.0) {
        return bad("quantum", cfg.quantum, "must be ≥ 0");
    }
    let steps = (cfg.duration / cfg.sample_time).round() as usize;
    let every = cfg.record_every.max(1);
    let mut trace = Trace::default();
    let cap = steps / every + 1;
    for v in [
        &mut trace.t,
        &mut trace.y,
        &mut trace.yr,
        &mut trace.e,
        &mut trace.u,
    ] {
        v.reserve(cap);
    }
    let mut yr = vec![0.0; cfg.rho + 1];
    for k in 0..steps {
        let t = k as f64 * cfg.sample_time;
        let y = plant.output(t);
        if !y.is_finite() {
            return Err(SimError::Diverged { t });
        }
        reference.eval(t, &mut yr);
        let s = ctl
            .sample(t, quantise(y, cfg.quantum), &yr)
            .map_err(|source| SimError::Controller { t, k, source })?;
        if k % every == 0 {
            trace.t.push(t);
            trace.y.push(y);
            trace.yr.push(yr[0]);
            trace.e.push(y - yr[0]);
            trace.u.push(s.u);
            trace.saturated.push(s.saturated);
            trace.theta_hat.push(ctl.theta_hat().to_vec());
        }
        plant.advance(t, cfg.sample_time, s.u, cfg.substeps);
    }
    Ok(trace)
}
