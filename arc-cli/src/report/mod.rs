//! Reports of closed-loop runs: `metrics.json`, CSV traces and SVG figures.
//!
//! `metrics.json` is `{"plant": {…settings…}, "runs": [RunRecord…]}`. Errors
//! are in the output's own unit (`output_unit`, from the spec's `[plant]
//! output_unit`); when that unit is `m`, the same errors are also given in µm
//! (`…_um`), the unit the linear motor's results are read in.

mod axis;
mod decimate;
mod draw;
mod legend;
pub mod svg;

use std::fmt::Write as _;
use std::io;
use std::path::Path;

use arc_sim::{Metrics, Trace};
use serde::Serialize;

/// One run in `metrics.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RunRecord {
    /// Experiment name (`sine`, `sine_load`, `p2p_fast`, `p2p_slow`, …).
    pub experiment: String,
    /// Controller name (`ARC1`, `ARC2`, `DRC`, `PID`, `ARC1_paper_gains`, …).
    pub controller: String,
    /// The unit of `y` and of every error below without a `_um` suffix
    /// (`"output units"` when the spec names none).
    pub output_unit: String,
    /// max |e| over the window (output unit).
    pub max_error: f64,
    /// RMS e over the window (output unit).
    pub rms_error: f64,
    /// max |e| over the window, µm (only when the output unit is `m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_error_um: Option<f64>,
    /// RMS e over the window, µm (only when the output unit is `m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rms_error_um: Option<f64>,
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
    /// For a point-to-point run: the largest |e| (output unit) while the
    /// reference rests, over the dwells after the first move (see
    /// [`RunRecord::with_rest_max_error`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest_max_error: Option<f64>,
    /// The same over the dwells that start in the evaluation window (after
    /// the transient).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest_max_error_after_transient: Option<f64>,
    /// [`RunRecord::rest_max_error`] in µm (only when the output unit is `m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest_max_error_um: Option<f64>,
    /// [`RunRecord::rest_max_error_after_transient`] in µm (only when the
    /// output unit is `m`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest_max_error_after_transient_um: Option<f64>,
    /// For an adaptive run: the final error of every estimate (see
    /// [`RunRecord::with_estimate_errors`]).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub estimate_errors: Vec<EstimateError>,
}

/// The final error of one parameter estimate.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EstimateError {
    /// The parameter's name (`-a1`, `b0`, `c1`, …).
    pub name: String,
    /// Its true value in the design model.
    pub true_value: f64,
    /// θ̂ at the end of the run.
    pub final_value: f64,
    /// `100 (θ̂ − θ)/|θ|`; `None` when the true value is 0.
    pub error_pct: Option<f64>,
    /// `100 (θ̂ − θ)/(θ_max − θ_min)`: the error relative to the parameter's
    /// range (defined for a true value of 0 too; `None` for a known parameter).
    pub error_pct_of_range: Option<f64>,
}

impl RunRecord {
    /// A record from metrics of a plant whose output is in `unit`.
    pub fn new(
        experiment: &str,
        controller: &str,
        m: &Metrics,
        theta_true: &[f64],
        unit: &str,
    ) -> Self {
        let um = |v: f64| (unit == "m").then_some(v * 1e6);
        Self {
            experiment: experiment.into(),
            controller: controller.into(),
            output_unit: unit.into(),
            max_error: m.max_error,
            rms_error: m.rms_error,
            max_error_um: um(m.max_error),
            rms_error_um: um(m.rms_error),
            eval_window_s: [m.eval_window.0, m.eval_window.1],
            max_abs_u: m.max_abs_u,
            saturated_fraction: m.saturated_fraction,
            theta_hat_final: m.theta_hat_final.clone(),
            theta_true: theta_true.to_vec(),
            rest_max_error: None,
            rest_max_error_after_transient: None,
            rest_max_error_um: None,
            rest_max_error_after_transient_um: None,
            estimate_errors: Vec::new(),
        }
    }

    /// With the largest |e| at rest (output unit; also in µm when that is
    /// `m`): over every dwell after the first move, and over those after the
    /// transient.
    pub fn with_rest_max_error(mut self, all: f64, after_transient: f64) -> Self {
        self.rest_max_error = Some(all);
        self.rest_max_error_after_transient = Some(after_transient);
        if self.output_unit == "m" {
            self.rest_max_error_um = Some(all * 1e6);
            self.rest_max_error_after_transient_um = Some(after_transient * 1e6);
        }
        self
    }

    /// With the final estimate errors of the parameters `names` (dim θ
    /// entries, like `theta_true` and `theta_hat_final`) whose bounds are
    /// `theta_min`, `theta_max`. Does nothing when the run has no estimate.
    pub fn with_estimate_errors(
        mut self,
        names: &[&str],
        theta_min: &[f64],
        theta_max: &[f64],
    ) -> Self {
        let n = self.theta_hat_final.len().min(self.theta_true.len());
        self.estimate_errors = (0..n)
            .map(|j| {
                let (truth, last) = (self.theta_true[j], self.theta_hat_final[j]);
                let range = theta_max.get(j).zip(theta_min.get(j)).map(|(a, b)| a - b);
                EstimateError {
                    name: names
                        .get(j)
                        .map_or_else(|| format!("theta_{j}"), |s| s.to_string()),
                    true_value: truth,
                    final_value: last,
                    error_pct: (truth != 0.0).then(|| 100.0 * (last - truth) / truth.abs()),
                    error_pct_of_range: range
                        .filter(|r| *r > 0.0)
                        .map(|r| 100.0 * (last - truth) / r),
                }
            })
            .collect();
        self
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

#[cfg(test)]
mod tests {
    use super::*;

    fn metrics() -> Metrics {
        Metrics {
            max_error: 2.5e-6,
            rms_error: 1.0e-6,
            eval_window: (2.0, 10.0),
            max_abs_u: 1.0,
            saturated_fraction: 0.0,
            theta_hat_final: vec![],
        }
    }

    /// Errors are in the output's unit; the µm fields (2.5e-6 m = 2.5 µm)
    /// appear only for an output in metres, never for one in rad.
    #[test]
    fn micrometres_only_for_an_output_in_metres() {
        let m = RunRecord::new("sim", "ARC", &metrics(), &[], "m").with_rest_max_error(1e-6, 5e-7);
        let v = serde_json::to_value(&m).unwrap();
        assert_eq!(v["output_unit"], "m");
        assert_eq!(v["max_error"], 2.5e-6);
        assert!((v["max_error_um"].as_f64().unwrap() - 2.5).abs() < 1e-12);
        assert!((v["rest_max_error_um"].as_f64().unwrap() - 1.0).abs() < 1e-12);
        let r =
            RunRecord::new("sim", "ARC", &metrics(), &[], "rad").with_rest_max_error(1e-6, 5e-7);
        let v = serde_json::to_value(&r).unwrap();
        assert_eq!(v["output_unit"], "rad");
        assert_eq!(v["rest_max_error"], 1e-6);
        for k in [
            "max_error_um",
            "rms_error_um",
            "rest_max_error_um",
            "rest_max_error_after_transient_um",
        ] {
            assert!(v.get(k).is_none(), "{k} in a rad record: {v}");
        }
    }
}
