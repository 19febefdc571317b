//! Reports of closed-loop runs: `metrics.json`, CSV traces and SVG figures.
//!
//! `metrics.json` is `{"plant": {…settings…}, "runs": [RunRecord…]}`; errors are
//! in µm of the plant's output unit ×10⁶ (for the motor, y in m gives µm).

mod axis;
mod decimate;
mod draw;
mod legend;
pub mod svg;

use std::fmt::Write as _;
use std::io;
use std::path::Path;

use arc_core::sim::{Metrics, Trace};
use serde::Serialize;

/// One run in `metrics.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RunRecord {
    /// Experiment name (`sine`, `sine_load`, `p2p_fast`, `p2p_slow`, …).
    pub experiment: String,
    /// Controller name (`ARC1`, `ARC2`, `DRC`, `PID`, `ARC1_paper_gains`, …).
    pub controller: String,
    /// max |e| over the window, µm.
    pub max_error_um: f64,
    /// RMS e over the window, µm.
    pub rms_error_um: f64,
    /// The evaluation window `[t0, t1]`, s.
    pub eval_window_s: [f64; 2],
    /// max |u| over the run.
    pub max_abs_u: f64,
    /// Fraction of saturated samples.
    pub saturated_fraction: f64,
    /// Final θ̂ (empty without adaptation).
    pub theta_hat_final: Vec<f64>,
    /// True θ of the design model.
    pub theta_true: Vec<f64>,
}

impl RunRecord {
    /// A record from metrics.
    pub fn new(experiment: &str, controller: &str, m: &Metrics, theta_true: &[f64]) -> Self {
        Self {
            experiment: experiment.into(),
            controller: controller.into(),
            max_error_um: m.max_error * 1e6,
            rms_error_um: m.rms_error * 1e6,
            eval_window_s: [m.eval_window.0, m.eval_window.1],
            max_abs_u: m.max_abs_u,
            saturated_fraction: m.saturated_fraction,
            theta_hat_final: m.theta_hat_final.clone(),
            theta_true: theta_true.to_vec(),
        }
    }
}

/// The whole `metrics.json`.
#[derive(Clone, Debug, Serialize)]
pub struct MetricsFile {
    /// Plant and sensor settings.
    pub plant: serde_json::Value,
    /// Every run.
    pub runs: Vec<RunRecord>,
}

/// Write `metrics.json`.
pub fn write_metrics(path: &Path, file: &MetricsFile) -> io::Result<()> {
    let text = serde_json::to_string_pretty(file).map_err(io::Error::other)?;
    std::fs::write(path, text + "\n")
}

/// Write a trace as CSV: `t,y,yr,e,u,saturated,theta_hat_0,…`.
pub fn write_trace_csv(path: &Path, trace: &Trace) -> io::Result<()> {
    let dim = trace.theta_hat.first().map_or(0, Vec::len);
    let mut s = String::from("t,y,yr,e,u,saturated");
    for j in 0..dim {
        let _ = write!(s, ",theta_hat_{j}");
    }
    s.push('\n');
    for k in 0..trace.t.len() {
        let _ = write!(
            s,
            "{},{},{},{},{},{}",
            trace.t[k],
            trace.y[k],
            trace.yr[k],
            trace.e[k],
            trace.u[k],
            u8::from(trace.saturated[k])
        );
        for v in trace.theta_hat.get(k).map_or(&[][..], Vec::as_slice) {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    std::fs::write(path, s)
}
