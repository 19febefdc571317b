//! # arc-sim
//!
//! Closed-loop simulation of ARC controllers (`std`, rayon): plants of the
//! class and the linear motor, references with ρ derivatives, a sensor,
//! baselines (PID), the sampled-loop driver, metrics, and parallel sweeps.
//! The controller itself is `arc-core`'s ([`arc_core::Controller`]); this
//! crate only drives it.
//!
//! The loop ([`simulate`]) is the one of docs/design/sampled-loop.md: at `t_k = k T_s` the
//! sensor reads the plant's output (quantised), the reference gives
//! `y_r … y_r^(ρ)`, the controller computes (and saturates) `u_k`, and the plant
//! is integrated over `[t_k, t_k+1]` by RK4 sub-steps with `u_k` held.
#![warn(missing_docs)]

mod driver;
mod experiment;
mod metrics;
mod motor;
mod parallel;
mod pid;
mod plant;
pub mod reference;

pub use driver::{
    quantise, simulate, simulate_into, ControlSample, Recorder, SampleRecord, SampledController,
    SimConfig, SimError, Trace, TraceRecorder, MAX_RK4_STEPS, MAX_SAMPLES, MAX_SUBSTEPS,
};
pub use experiment::{rest_max_error, MotorExperiment};
pub use metrics::{Metrics, MetricsRecorder};
pub use motor::{Harmonic, LinearMotor, MotorParams};
pub use parallel::run_parallel;
pub use pid::{Pid, PidGains};
pub use plant::{ClassPlant, Plant};
pub use reference::Reference;

/// Number of proptest cases: `base`, or `base × ARC_PROPTEST_SCALE` when that
/// environment variable holds a positive integer (run more locally; CI uses the base).
#[cfg(test)]
pub(crate) fn test_cases(base: u32) -> u32 {
    std::env::var("ARC_PROPTEST_SCALE")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .map_or(base, |k| base.saturating_mul(k.max(1)))
}
