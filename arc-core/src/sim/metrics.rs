//! Metrics of a run: tracking error after the transient, effort, saturation.

use super::Trace;

/// Summary of a [`Trace`] over an evaluation window.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// max |e| over the window (m).
    pub max_error: f64,
    /// RMS of e over the window (m).
    pub rms_error: f64,
    /// The window `[t0, t1]` (s).
    pub eval_window: (f64, f64),
    /// max |u| over the whole run.
    pub max_abs_u: f64,
    /// Fraction of samples (whole run) with the actuator limit active.
    pub saturated_fraction: f64,
    /// θ̂ at the end (empty without adaptation).
    pub theta_hat_final: Vec<f64>,
}

impl Metrics {
    /// Metrics of `trace` with errors taken over `t0 ≤ t ≤ t1`.
    pub fn of(trace: &Trace, t0: f64, t1: f64) -> Self {
        let (mut max, mut sq, mut count) = (0.0f64, 0.0, 0usize);
        for (t, e) in trace.t.iter().zip(&trace.e) {
            if *t >= t0 && *t <= t1 {
                max = max.max(e.abs());
                sq += e * e;
                count += 1;
            }
        }
        let n = trace.u.len().max(1) as f64;
        Self {
            max_error: max,
            rms_error: if count > 0 {
                (sq / count as f64).sqrt()
            } else {
                0.0
            },
            eval_window: (t0, t1),
            max_abs_u: trace.u.iter().fold(0.0f64, |m, u| m.max(u.abs())),
            saturated_fraction: trace.saturated.iter().filter(|s| **s).count() as f64 / n,
            theta_hat_final: trace.theta_hat.last().cloned().unwrap_or_default(),
        }
    }
}
