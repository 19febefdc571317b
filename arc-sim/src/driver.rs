//! The sampled-loop driver: run a controller against a plant for a duration
//! and record a trace. Separate from the control step (which is
//! [`arc_core::Controller::step`]).

use super::{Plant, Reference};
use arc_core::governor::GovernedController;
use arc_core::{Basis, Controller, StateError};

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

/// The governed loop (`arc_core::governor`): the governor shapes the reference
/// the controller sees; θ̂ is the inner controller's.
impl<B: Basis + Send> SampledController for GovernedController<B> {
    fn sample(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<ControlSample, StateError> {
        self.step(t, y, yr).map(|s| ControlSample {
            u: s.sample.u,
            saturated: s.sample.saturated,
        })
    }
    fn theta_hat(&self) -> &[f64] {
        self.controller().theta_hat()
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

/// The most samples one run may have: a limit on the work a duration and a
/// sample time can ask for (10⁸ samples, 11 hours of a 2.5 kHz loop, take
/// about ten minutes with the runtime controller). Memory does not grow with
/// the run when it is recorded through a [`Recorder`] that keeps a bounded
/// amount ([`simulate_into`]).
pub const MAX_SAMPLES: u64 = 100_000_000;
/// The most RK4 sub-steps per sample.
pub const MAX_SUBSTEPS: usize = 10_000;
/// The most RK4 steps one run may take (samples × sub-steps).
pub const MAX_RK4_STEPS: u64 = 10_000_000_000;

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
    /// The duration and the sample time ask for more samples than [`MAX_SAMPLES`].
    #[error("a duration of {} s at a sample time of {} s is {samples:.3e} samples, more than the {max:.0e} one run may have: shorten the duration or lengthen the sample time", readable(*duration), readable(*sample_time))]
    TooManySamples {
        /// Duration (s).
        duration: f64,
        /// Sample time (s).
        sample_time: f64,
        /// `duration / sample_time`.
        samples: f64,
        /// [`MAX_SAMPLES`].
        max: f64,
    },
    /// Sub-steps out of `1..=MAX_SUBSTEPS`, or samples × sub-steps above [`MAX_RK4_STEPS`].
    #[error("{substeps} RK4 sub-steps per sample: {why}")]
    Substeps {
        /// The sub-steps asked for.
        substeps: usize,
        /// What is valid.
        why: String,
    },
    /// The recorder failed (a file could not be written, say).
    #[error("{0}")]
    Recorder(String),
}

/// `v` as written by a person: plain from 1e-3 to 1e6, else in exponent form.
fn readable(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-3) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The encoder model: `y` rounded to a multiple of `q` (`q = 0`: exact).
pub fn quantise(y: f64, q: f64) -> f64 {
    if q > 0.0 {
        q * (y / q).round()
    } else {
        y
    }
}

impl SimConfig {
    /// Check the settings and return the number of samples, `round(duration /
    /// sample_time)`: the sample time finite and positive, the duration finite
    /// and ≥ 0, the quantum finite and ≥ 0, at most [`MAX_SAMPLES`] samples,
    /// `1..=MAX_SUBSTEPS` sub-steps and at most [`MAX_RK4_STEPS`] RK4 steps.
    pub fn samples(&self) -> Result<usize, SimError> {
        let bad = |field, value, why| Err(SimError::Config { field, value, why });
        if !(self.sample_time.is_finite() && self.sample_time > 0.0) {
            return bad("sample_time", self.sample_time, "must be positive");
        }
        if !(self.duration.is_finite() && self.duration >= 0.0) {
            return bad("duration", self.duration, "must be ≥ 0");
        }
        if !(self.quantum.is_finite() && self.quantum >= 0.0) {
            return bad("quantum", self.quantum, "must be ≥ 0");
        }
        let samples = (self.duration / self.sample_time).round();
        // Finite over positive finite: a number or +∞, never NaN.
        if samples > MAX_SAMPLES as f64 {
            return Err(SimError::TooManySamples {
                duration: self.duration,
                sample_time: self.sample_time,
                samples,
                max: MAX_SAMPLES as f64,
            });
        }
        if !(1..=MAX_SUBSTEPS).contains(&self.substeps) {
            return Err(SimError::Substeps {
                substeps: self.substeps,
                why: format!("must be between 1 and {MAX_SUBSTEPS}"),
            });
        }
        let rk4 = samples * self.substeps as f64;
        if rk4 > MAX_RK4_STEPS as f64 {
            return Err(SimError::Substeps {
                substeps: self.substeps,
                why: format!(
                    "{samples:.3e} samples × {} sub-steps = {rk4:.3e} RK4 steps, more than the {:.0e} one run may take",
                    self.substeps, MAX_RK4_STEPS as f64
                ),
            });
        }
        // `samples` ≤ 10⁸: exact as an integer.
        Ok(samples as usize)
    }
}

/// One sample of a run, as a [`Recorder`] sees it (after the controller, before
/// the plant advances).
#[derive(Clone, Copy, Debug)]
pub struct SampleRecord<'a> {
    /// Sample index `k` (0-based).
    pub k: usize,
    /// Time `t_k = k T_s` (s).
    pub t: f64,
    /// True output `y(t_k)`.
    pub y: f64,
    /// Measured output (quantised `y`) given to the controller.
    pub y_measured: f64,
    /// Reference `y_r(t_k)`.
    pub yr: f64,
    /// Applied control `u_k`.
    pub u: f64,
    /// Whether `u_k` was saturated.
    pub saturated: bool,
    /// θ̂ after the sample's update (empty for controllers without θ̂).
    pub theta_hat: &'a [f64],
}

/// What a run does with each sample: keep every `m`-th in memory, stream it to
/// a file, accumulate metrics. An error stops the run ([`SimError::Recorder`]).
pub trait Recorder {
    /// Called once per sample, in order.
    fn record(&mut self, sample: &SampleRecord<'_>) -> Result<(), String>;
}

/// Keeps every `every`-th sample in a [`Trace`] (memory grows with the run
/// divided by `every`).
#[derive(Clone, Debug, Default)]
pub struct TraceRecorder {
    /// Keep sample `k` when `k % every == 0` (0 is taken as 1).
    pub every: usize,
    /// The samples kept.
    pub trace: Trace,
}

impl TraceRecorder {
    /// A recorder keeping every `every`-th sample, with room reserved for a run
    /// of `samples` samples (at most 2²⁰ rows are reserved up front).
    pub fn new(every: usize, samples: usize) -> Self {
        let every = every.max(1);
        let cap = (samples / every + 1).min(1 << 20);
        let mut trace = Trace::default();
        for v in [
            &mut trace.t,
            &mut trace.y,
            &mut trace.yr,
            &mut trace.e,
            &mut trace.u,
        ] {
            v.reserve(cap);
        }
        trace.saturated.reserve(cap);
        trace.theta_hat.reserve(cap);
        Self { every, trace }
    }
}

impl Recorder for TraceRecorder {
    fn record(&mut self, s: &SampleRecord<'_>) -> Result<(), String> {
        if s.k % self.every.max(1) == 0 {
            let tr = &mut self.trace;
            tr.t.push(s.t);
            tr.y.push(s.y);
            tr.yr.push(s.yr);
            tr.e.push(s.y - s.yr);
            tr.u.push(s.u);
            tr.saturated.push(s.saturated);
            tr.theta_hat.push(s.theta_hat.to_vec());
        }
        Ok(())
    }
}

/// Run `ctl` against `plant` following `reference` (docs/design/sampled-loop.md) and keep
/// every `cfg.record_every`-th sample in memory. For long runs use
/// [`simulate_into`] with a recorder of bounded memory.
pub fn simulate(
    ctl: &mut dyn SampledController,
    plant: &mut dyn Plant,
    reference: &dyn Reference,
    cfg: &SimConfig,
) -> Result<Trace, SimError> {
    let mut rec = TraceRecorder::new(cfg.record_every, cfg.samples()?);
    simulate_into(ctl, plant, reference, cfg, &mut rec)?;
    Ok(rec.trace)
}

/// Run `ctl` against `plant` following `reference`, handing every sample to
/// `recorder`; returns the number of samples. The settings are checked first
/// ([`SimConfig::samples`]); nothing is allocated per sample here.
pub fn simulate_into(
    ctl: &mut dyn SampledController,
    plant: &mut dyn Plant,
    reference: &dyn Reference,
    cfg: &SimConfig,
    recorder: &mut dyn Recorder,
) -> Result<usize, SimError> {
    let steps = cfg.samples()?;
    let mut yr = vec![0.0; cfg.rho + 1];
    for k in 0..steps {
        let t = k as f64 * cfg.sample_time;
        let y = plant.output(t);
        if !y.is_finite() {
            return Err(SimError::Diverged { t });
        }
        reference.eval(t, &mut yr);
        let y_measured = quantise(y, cfg.quantum);
        let s = ctl
            .sample(t, y_measured, &yr)
            .map_err(|source| SimError::Controller { t, k, source })?;
        recorder
            .record(&SampleRecord {
                k,
                t,
                y,
                y_measured,
                yr: yr[0],
                u: s.u,
                saturated: s.saturated,
                theta_hat: ctl.theta_hat(),
            })
            .map_err(SimError::Recorder)?;
        plant.advance(t, cfg.sample_time, s.u, cfg.substeps);
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(duration: f64, sample_time: f64, substeps: usize) -> SimConfig {
        SimConfig {
            duration,
            sample_time,
            substeps,
            ..SimConfig::default()
        }
    }

    #[test]
    fn the_sample_count_is_bounded_before_anything_runs() {
        assert_eq!(cfg(1.0, 4e-4, 10).samples(), Ok(2500));
        assert_eq!(cfg(0.0, 4e-4, 10).samples(), Ok(0));
        // 4e4 s at 4e-4 s is 1e8 samples exactly: the limit is inclusive.
        assert_eq!(cfg(4e4, 4e-4, 1).samples(), Ok(100_000_000));
        for (d, ts) in [(1e9, 4e-4), (10.0, 1e-12), (10.0, 5e-324), (1e308, 1e-308)] {
            let e = cfg(d, ts, 10).samples().unwrap_err();
            assert!(
                matches!(e, SimError::TooManySamples { .. }),
                "{d}, {ts}: {e}"
            );
        }
        assert!(cfg(1.0, 4e-4, 0).samples().is_err());
        assert!(cfg(1.0, 4e-4, MAX_SUBSTEPS + 1).samples().is_err());
        // 1e7 samples × 1e4 sub-steps = 1e11 RK4 steps > 1e10.
        let e = cfg(4e3, 4e-4, MAX_SUBSTEPS).samples().unwrap_err();
        assert!(e.to_string().contains("RK4 steps, more than"), "{e}");
        assert!(cfg(f64::NAN, 4e-4, 10).samples().is_err());
        assert!(cfg(1.0, f64::INFINITY, 10).samples().is_err());
    }

    #[test]
    fn the_message_reads_like_the_flags() {
        let e = cfg(1e9, 4e-4, 10).samples().unwrap_err().to_string();
        assert!(
            e.starts_with("a duration of 1e9 s at a sample time of 4e-4 s is 2.500e12 samples"),
            "{e}"
        );
    }
}
