//! Metrics of a run: tracking error after the transient, effort, saturation.

use super::{Recorder, SampleRecord, Trace};

/// Summary of a [`Trace`] over an evaluation window.
#[derive(Clone, Debug, PartialEq)]
pub struct Metrics {
    /// max |e| over the window (the output's unit).
    pub max_error: f64,
    /// RMS of e over the window (the output's unit).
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

/// [`Metrics`] accumulated sample by sample (a [`Recorder`]): the same
/// figures as [`Metrics::of`] on a trace of every sample, in constant memory.
#[derive(Clone, Debug)]
pub struct MetricsRecorder {
    window: (f64, f64),
    max_error: f64,
    sum_sq: f64,
    in_window: usize,
    samples: usize,
    saturated: usize,
    max_abs_u: f64,
    theta_hat: Vec<f64>,
}

impl MetricsRecorder {
    /// Errors taken over `t0 ≤ t ≤ t1`.
    pub fn new(t0: f64, t1: f64) -> Self {
        Self {
            window: (t0, t1),
            max_error: 0.0,
            sum_sq: 0.0,
            in_window: 0,
            samples: 0,
            saturated: 0,
            max_abs_u: 0.0,
            theta_hat: Vec::new(),
        }
    }

    /// Samples seen inside the evaluation window.
    pub fn window_samples(&self) -> usize {
        self.in_window
    }

    /// Samples seen.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The metrics so far; `None` when no sample fell inside the window (an
    /// empty window has no error to report, and 0 would read as perfect).
    pub fn metrics(&self) -> Option<Metrics> {
        (self.in_window > 0).then(|| Metrics {
            max_error: self.max_error,
            rms_error: (self.sum_sq / self.in_window as f64).sqrt(),
            eval_window: self.window,
            max_abs_u: self.max_abs_u,
            saturated_fraction: self.saturated as f64 / self.samples.max(1) as f64,
            theta_hat_final: self.theta_hat.clone(),
        })
    }
}

impl Recorder for MetricsRecorder {
    fn record(&mut self, s: &SampleRecord<'_>) -> Result<(), String> {
        let e = s.y - s.yr;
        if s.t >= self.window.0 && s.t <= self.window.1 {
            self.max_error = self.max_error.max(e.abs());
            self.sum_sq += e * e;
            self.in_window += 1;
        }
        self.samples += 1;
        self.saturated += usize::from(s.saturated);
        self.max_abs_u = self.max_abs_u.max(s.u.abs());
        self.theta_hat.clear();
        self.theta_hat.extend_from_slice(s.theta_hat);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_metrics_equal_the_trace_metrics_and_an_empty_window_is_none() {
        // A made-up run: e_k = y_k − 0 with y_k = sin(k), u_k = k − 5.
        let mut trace = Trace::default();
        let mut rec = MetricsRecorder::new(2.0, 7.0);
        for k in 0..10 {
            let (t, y, u) = (k as f64, (k as f64).sin(), k as f64 - 5.0);
            let theta = [k as f64];
            let s = SampleRecord {
                k,
                t,
                y,
                y_measured: y,
                yr: 0.0,
                u,
                saturated: k % 3 == 0,
                theta_hat: &theta,
            };
            rec.record(&s).unwrap();
            trace.t.push(t);
            trace.e.push(y);
            trace.u.push(u);
            trace.saturated.push(s.saturated);
            trace.theta_hat.push(theta.to_vec());
        }
        let (a, b) = (rec.metrics().unwrap(), Metrics::of(&trace, 2.0, 7.0));
        assert_eq!(a, b);
        // By hand: |sin k| for k = 2..7 is 0.909, 0.141, 0.757, 0.959, 0.279, 0.657.
        assert_eq!(a.max_error, 5.0f64.sin().abs());
        assert_eq!(rec.window_samples(), 6);
        assert_eq!(a.saturated_fraction, 0.4, "k = 0, 3, 6, 9");
        assert!(MetricsRecorder::new(20.0, 30.0).metrics().is_none());
    }
}
