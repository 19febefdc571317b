//! `arc sim SPEC`: a spec's controller against the matching plant of the class
//! (observer form, true θ from `[simulation] theta_true` or `--theta-true`),
//! with a chosen reference; writes `metrics.json`, the CSV trace and SVG
//! figures (tracking error, control input, θ̂ against the truth).

use std::path::{Path, PathBuf};

use arc_core::governor::GovernedController;
use arc_core::theta::param_name;
use arc_core::{Controller, DesignError};
use arc_sim::reference::{FadedSine, Reference, ReferenceError, SCurve, SCurveSpec, SmoothMove};
use arc_sim::{
    simulate_into, ClassPlant, LinearMotor, Metrics, MetricsRecorder, MotorParams, Plant, Recorder,
    SampleRecord, SampledController, SimConfig, SimError, Trace, TraceRecorder,
};

use crate::excite::{Excitation, Excited, Signal};
use crate::file_error::{create_dir, write_error, FileError};
use crate::report::svg::{Figure, Panel, Series};
use crate::report::{write_metrics, write_trace_csv, MetricsFile, RunRecord};
use arc_codegen::spec::Spec;

/// Which reference to follow.
#[derive(Clone, Debug, PartialEq)]
pub enum ReferenceChoice {
    /// `amplitude · sin 2π f t`, faded in over `fade` s (C^ρ window).
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Frequency (Hz).
        frequency: f64,
        /// Fade-in time (s).
        fade: f64,
    },
    /// Back-and-forth moves of `distance` (jerk-limited S-curve when ρ ≤ 3,
    /// a C^ρ smooth move otherwise).
    PointToPoint {
        /// Move length.
        distance: f64,
        /// Peak velocity.
        v_max: f64,
        /// Peak acceleration.
        a_max: f64,
        /// Peak jerk (S-curve only).
        jerk: f64,
        /// Dwell at each end (s).
        dwell: f64,
    },
}

/// Options of `arc sim`.
#[derive(Clone, Debug, PartialEq)]
pub struct SimOptions {
    /// The reference.
    pub reference: ReferenceChoice,
    /// Duration (s).
    pub duration: f64,
    /// Start of the evaluation window (s).
    pub eval_from: f64,
    /// Sample time (s); default the spec's `controller.sample_time`.
    pub sample_time: Option<f64>,
    /// RK4 sub-steps per sample.
    pub substeps: usize,
    /// Sensor quantum (0 = exact).
    pub quantum: f64,
    /// True θ (overrides the spec's `[simulation] theta_true`).
    pub theta_true: Option<Vec<f64>>,
    /// Output directory.
    pub out: PathBuf,
    /// An excitation added to the controller's output (for identification runs).
    pub excite: Option<Excitation>,
    /// Write the recorded `t,u,y` of every sample to this CSV file.
    pub record: Option<PathBuf>,
    /// The simulated plant.
    pub plant: PlantChoice,
    /// Report progress on standard error (every 10 % of runs of more than
    /// [`PROGRESS_FROM`] samples).
    pub progress: bool,
    /// Run the spec's `[estimator]` when it has one (`false`: the direct law
    /// alone).
    pub estimator: bool,
}

/// The most rows `trace.csv` and the figures get: longer runs keep every m-th
/// sample, m the smallest integer that brings them within it (the metrics are
/// over every sample regardless).
pub const MAX_TRACE_ROWS: usize = 100_000;

/// The most samples `--record` writes (what `arc identify` reads at most).
pub const MAX_RECORD_ROWS: usize = 10_000_000;

/// Runs of more samples than this report their progress.
pub const PROGRESS_FROM: usize = 100_000;

/// Which plant `arc sim` runs against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantChoice {
    /// The plant of the class in observer form with θ_true (exactly the design model).
    Class,
    /// The realistic linear motor of docs/design/paper-notes.md ([`LinearMotor`] with its
    /// defaults: Coulomb friction, an unmodelled 5th cogging harmonic); needs a
    /// spec of the motor's shape (n = 2, m = 0, p = 4). θ_true is then the motor's.
    Motor,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            reference: ReferenceChoice::Sine {
                amplitude: 0.05,
                frequency: 1.0,
                fade: 0.5,
            },
            duration: 10.0,
            eval_from: 2.0,
            sample_time: None,
            substeps: 10,
            quantum: 0.0,
            theta_true: None,
            out: PathBuf::from("target/arc_sim"),
            excite: None,
            record: None,
            plant: PlantChoice::Class,
            progress: false,
            estimator: true,
        }
    }
}

/// The result of `arc sim`.
pub struct SimReport {
    /// The recorded run: every [`SimReport::trace_every`]-th sample.
    pub trace: Trace,
    /// The decimation of [`SimReport::trace`] (1: every sample).
    pub trace_every: usize,
    /// Samples simulated.
    pub samples: usize,
    /// Its metrics.
    pub metrics: Metrics,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// What the run's result should be read with (e.g. a true θ outside the
    /// adaptation bounds, where Theorem 1 does not apply).
    pub warnings: Vec<String>,
}

/// Why `arc sim` failed; the messages are the tool's `error:` lines.
#[derive(Debug, thiserror::Error)]
pub enum SimCmdError {
    /// An option's value, or a combination of options (or of options and
    /// the spec), is refused; the message names the flag.
    #[error("{0}")]
    Option(String),
    /// Neither `--theta-true` nor the spec's `[simulation] theta_true`.
    #[error("no true θ: give [simulation] theta_true in the spec or --theta-true a,b,…")]
    NoTheta,
    /// `--theta-true` of the wrong length.
    #[error("--theta-true: expected {expected} entries (dim θ), found {found}")]
    ThetaLength {
        /// dim θ.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// Neither `--sample-time` nor the spec's `[controller] sample_time`.
    #[error("no sample time: give [controller] sample_time in the spec or --sample-time")]
    NoSampleTime,
    /// The reference's parameters are refused.
    #[error(transparent)]
    Reference(#[from] ReferenceError),
    /// The reference or one of its derivatives is not finite during the run.
    #[error("the reference's derivative y_r^({order}) is {value} at t = {t} s: its amplitude and frequency (or distance, speed and acceleration) are beyond f64")]
    NonFiniteReference {
        /// Which derivative.
        order: usize,
        /// Its value.
        value: f64,
        /// At time (s).
        t: f64,
    },
    /// The controller (or its governor) refused the design at this sample time.
    #[error(transparent)]
    Design(#[from] DesignError),
    /// The simulation's settings were refused, or the run failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The evaluation window holds no sample.
    #[error("the evaluation window [{from}, {to}] s holds no sample (T_s = {sample_time} s): lower --eval-from")]
    EmptyWindow {
        /// Its start (s).
        from: f64,
        /// Its end (s).
        to: f64,
        /// The sample time (s).
        sample_time: f64,
    },
    /// A directory or file could not be created or written.
    #[error(transparent)]
    File(#[from] FileError),
}

/// The reference `choice` for a plant of relative degree `rho` (ρ derivatives).
pub fn build_reference(
    choice: &ReferenceChoice,
    rho: usize,
) -> Result<Box<dyn Reference>, ReferenceError> {
    Ok(match *choice {
        ReferenceChoice::Sine {
            amplitude,
            frequency,
            fade,
        } => Box::new(FadedSine::new(amplitude, frequency, fade, rho.max(2))?),
        ReferenceChoice::PointToPoint {
            distance,
            v_max,
            a_max,
            jerk,
            dwell,
        } if rho <= 3 => Box::new(SCurve::new(SCurveSpec {
            start: 0.0,
            distance,
            v_max,
            a_max,
            jerk,
            dwell,
        })?),
        ReferenceChoice::PointToPoint {
            distance,
            v_max,
            a_max,
            dwell,
            ..
        } => Box::new(SmoothMove::new(0.0, distance, v_max, a_max, dwell, rho)?),
    })
}

/// Check the options that do not need the spec: an output directory, a
/// positive duration and an evaluation window inside it.
fn check_options(opts: &SimOptions) -> Result<(), SimCmdError> {
    let refuse = |why: String| Err(SimCmdError::Option(why));
    if opts.out.as_os_str().is_empty() {
        return refuse("--out: the output directory is an empty path".into());
    }
    if opts
        .record
        .as_ref()
        .is_some_and(|p| p.as_os_str().is_empty())
    {
        return refuse("--record: the file name is an empty path".into());
    }
    if !(opts.duration.is_finite() && opts.duration > 0.0) {
        return refuse(format!(
            "--duration {}: must be a finite number of seconds > 0 (a run without samples has no error to report)",
            opts.duration
        ));
    }
    if !(opts.eval_from.is_finite() && opts.eval_from >= 0.0) {
        return refuse(format!(
            "--eval-from {}: must be a finite number of seconds ≥ 0",
            opts.eval_from
        ));
    }
    if opts.eval_from >= opts.duration {
        return refuse(format!(
            "--eval-from {} s is not before the end of the run (--duration {} s): the evaluation window [{}, {}] s would be empty",
            opts.eval_from, opts.duration, opts.eval_from, opts.duration
        ));
    }
    Ok(())
}

/// `Err` when the reference or one of its ρ derivatives is not finite at a
/// few times of the run (an amplitude of 1e300, or a frequency whose ρ-th
/// power overflows): the flags are named instead of the first refused sample.
pub fn finite_reference(
    reference: &dyn Reference,
    rho: usize,
    duration: f64,
) -> Result<(), SimCmdError> {
    let mut yr = vec![0.0; rho + 1];
    for t in [0.0, 0.25, 0.5, 1.0].map(|f| f * duration) {
        reference.eval(t, &mut yr);
        if let Some(k) = yr.iter().position(|v| !v.is_finite()) {
            return Err(SimCmdError::NonFiniteReference {
                order: k,
                value: yr[k],
                t,
            });
        }
    }
    Ok(())
}

/// `--record`: `t,u,y` (applied u, measured y) of every sample, streamed to the file.
struct CsvRecorder {
    path: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
}

impl CsvRecorder {
    fn create(path: &Path) -> Result<Self, SimCmdError> {
        use std::io::Write;
        let file = std::fs::File::create(path).map_err(write_error(path))?;
        let mut out = std::io::BufWriter::new(file);
        writeln!(out, "t,u,y").map_err(write_error(path))?;
        Ok(Self {
            path: path.to_path_buf(),
            out,
        })
    }

    fn finish(mut self) -> Result<(), SimCmdError> {
        use std::io::Write;
        self.out.flush().map_err(write_error(&self.path))?;
        Ok(())
    }
}

impl Recorder for CsvRecorder {
    fn record(&mut self, s: &SampleRecord<'_>) -> Result<(), String> {
        use std::io::Write;
        writeln!(self.out, "{},{},{}", s.t, s.u, s.y_measured)
            .map_err(|e| format!("cannot write {}: {e}", self.path.display()))
    }
}

/// Every recorder of a run, and the progress report.
struct Recorders {
    metrics: MetricsRecorder,
    trace: TraceRecorder,
    csv: Option<CsvRecorder>,
    /// `(samples, next tenth)` when progress is reported.
    progress: Option<(usize, usize)>,
    duration: f64,
}

impl Recorder for Recorders {
    fn record(&mut self, s: &SampleRecord<'_>) -> Result<(), String> {
        self.metrics.record(s)?;
        self.trace.record(s)?;
        if let Some(csv) = &mut self.csv {
            csv.record(s)?;
        }
        if let Some((total, next)) = &mut self.progress {
            if (s.k + 1) * 10 >= *next * *total {
                use std::io::Write;
                let _ = writeln!(
                    std::io::stderr(),
                    "progress: {}0% ({} of {} samples, t = {:.6} of {} s)",
                    *next,
                    s.k + 1,
                    *total,
                    s.t,
                    self.duration
                );
                *next += 1;
            }
        }
        Ok(())
    }
}

/// Run the simulation and write the report files.
///
/// Memory does not grow with the duration: the metrics are accumulated over
/// every sample, `trace.csv` and the figures keep at most [`MAX_TRACE_ROWS`]
/// rows (every m-th sample of longer runs), and `--record` streams every
/// sample to its file (at most [`MAX_RECORD_ROWS`]). The duration and sample
/// time are bounded by [`arc_sim::MAX_SAMPLES`], the sub-steps by
/// [`arc_sim::MAX_SUBSTEPS`].
pub fn run(spec: &Spec, opts: &SimOptions) -> Result<SimReport, SimCmdError> {
    check_options(opts)?;
    let d = &spec.design;
    let rho = d.rho();
    let motor = MotorParams::default();
    let theta = match opts.plant {
        PlantChoice::Motor => {
            if (d.n(), d.m(), d.p()) != (2, 0, 4) {
                return Err(SimCmdError::Option(format!(
                    "--plant motor needs a spec of the motor's shape (n = 2, m = 0, p = 4), not n = {}, m = {}, p = {}",
                    d.n(),
                    d.m(),
                    d.p()
                )));
            }
            if opts.theta_true.is_some() {
                return Err(SimCmdError::Option(
                    "--theta-true sets the class plant's θ; --plant motor simulates the \
                     linear motor with its own parameters (MotorParams defaults): drop one of the two"
                        .to_string(),
                ));
            }
            motor.theta_true().to_vec()
        }
        PlantChoice::Class => opts
            .theta_true
            .clone()
            .or_else(|| spec.theta_true.clone())
            .ok_or(SimCmdError::NoTheta)?,
    };
    if theta.len() != d.dim_theta() {
        return Err(SimCmdError::ThetaLength {
            expected: d.dim_theta(),
            found: theta.len(),
        });
    }
    let mut warnings = Vec::new();
    let (lo, hi) = (d.theta_min(), d.theta_max());
    let outside: Vec<String> = (0..theta.len())
        .filter(|&i| !(lo[i] <= theta[i] && theta[i] <= hi[i]))
        .map(|i| format!("θ[{i}] = {} not in [{}, {}]", theta[i], lo[i], hi[i]))
        .collect();
    if !outside.is_empty() {
        warnings.push(format!(
            "the true θ is outside the adaptation bounds ({}): Theorem 1 does not apply to this run",
            outside.join(", ")
        ));
    }
    let ts = opts
        .sample_time
        .or(spec.sample_time)
        .ok_or(SimCmdError::NoSampleTime)?;
    let cfg = SimConfig {
        duration: opts.duration,
        sample_time: ts,
        substeps: opts.substeps,
        quantum: opts.quantum,
        rho,
        record_every: 1,
    };
    let samples = cfg.samples()?;
    if opts.record.is_some() && samples > MAX_RECORD_ROWS {
        return Err(SimCmdError::Option(format!(
            "--record writes every sample, and this run has {samples} (--duration {} s at T_s = {ts} s): at most {MAX_RECORD_ROWS}, what arc identify reads",
            opts.duration
        )));
    }
    // With an excitation the limit is applied after e(t) is added (by `Excited`).
    let ctl_limit = if opts.excite.is_some() {
        None
    } else {
        spec.u_max
    };
    let ctl =
        Controller::new(*d, spec.basis.clone(), ts, ctl_limit)?.with_output_hold(spec.output_hold);
    let ctl = match &spec.estimator {
        Some(e) if opts.estimator => ctl.with_estimator(&e.spec())?,
        _ => ctl,
    };
    let mut plant: Box<dyn Plant> = match opts.plant {
        // The class plant's disturbance q(y, t)ᵀc reads the run's reference.
        PlantChoice::Class => Box::new(
            ClassPlant::new(d, &theta, spec.basis.clone())
                .with_reference(build_reference(&opts.reference, rho)?),
        ),
        PlantChoice::Motor => Box::new(LinearMotor::new(motor)),
    };
    let reference = build_reference(&opts.reference, rho)?;
    finite_reference(reference.as_ref(), rho, opts.duration)?;
    let mut ctl: Box<dyn SampledController> = match (&opts.excite, spec.governor) {
        (Some(_), Some(_)) => {
            return Err(SimCmdError::Option(
                "--excite adds the excitation after the controller and applies the limit \
                        there, so the spec's reference governor (controller.governor) cannot see \
                        the saturation: drop one of the two"
                    .to_string(),
            ))
        }
        (Some(e), None) => Box::new(Excited::new(ctl, Signal::new(e.clone()), spec.u_max)),
        (None, Some(bandwidth)) => Box::new(GovernedController::new(ctl, bandwidth)?),
        (None, None) => Box::new(ctl),
    };
    create_dir(&opts.out)?;
    let every = samples.div_ceil(MAX_TRACE_ROWS).max(1);
    let mut rec = Recorders {
        metrics: MetricsRecorder::new(opts.eval_from, opts.duration),
        trace: TraceRecorder::new(every, samples),
        csv: opts
            .record
            .as_deref()
            .map(CsvRecorder::create)
            .transpose()?,
        progress: (opts.progress && samples > PROGRESS_FROM).then_some((samples, 1)),
        duration: opts.duration,
    };
    simulate_into(
        ctl.as_mut(),
        plant.as_mut(),
        reference.as_ref(),
        &cfg,
        &mut rec,
    )?;
    let metrics = rec.metrics.metrics().ok_or(SimCmdError::EmptyWindow {
        from: opts.eval_from,
        to: opts.duration,
        sample_time: ts,
    })?;
    if metrics.saturated_fraction > 0.5 {
        warnings.push(format!(
            "the actuator was at its limit in {:.1} % of the samples from t = {} s: the loop does not track within u_max at T_s = {ts} s; `arc check SPEC --sample-time {ts}` says why, and adding `--suggest OUT.toml` synthesises gains for it",
            100.0 * metrics.saturated_fraction,
            opts.eval_from
        ));
    }
    let trace = rec.trace.trace;
    let mut files = write_report(spec, opts, &trace, &metrics, &theta, ts)?;
    if let (Some(csv), Some(path)) = (rec.csv, &opts.record) {
        csv.finish()?;
        files.push(path.clone());
    }
    Ok(SimReport {
        trace,
        trace_every: every,
        samples,
        metrics,
        files,
        warnings,
    })
}

fn write_report(
    spec: &Spec,
    opts: &SimOptions,
    trace: &Trace,
    m: &Metrics,
    theta: &[f64],
    sample_time: f64,
) -> Result<Vec<PathBuf>, SimCmdError> {
    let at = write_error;
    let d = &spec.design;
    let dir: &Path = &opts.out;
    let plant = serde_json::json!({
        "n": d.n(), "m": d.m(), "d": d.d_vector(), "basis": spec.basis_src, "theta_true": theta,
        "output_unit": spec.output_unit(),
        "sample_time_s": sample_time, "rk4_substeps": opts.substeps,
        "quantum": opts.quantum, "u_max": spec.u_max,
    });
    let run = RunRecord::new("sim", "ARC", m, theta, spec.output_unit());
    let metrics = dir.join("metrics.json");
    write_metrics(
        &metrics,
        &MetricsFile {
            plant,
            runs: vec![run],
        },
    )
    .map_err(at(&metrics))?;
    let csv = dir.join("trace.csv");
    write_trace_csv(&csv, trace).map_err(at(&csv))?;
    let line = |label: &str, y: Vec<f64>| Series {
        label: label.into(),
        x: trace.t.clone(),
        y,
    };
    let fig = Figure {
        title: "arc sim — tracking error and control".into(),
        caption: format!(
            "max |e| = {:.4e}, RMS e = {:.4e} over [{}, {}] s",
            m.max_error, m.rms_error, m.eval_window.0, m.eval_window.1
        ),
        x_label: "time (s)".into(),
        panels: vec![
            Panel {
                y_label: format!("e = y − y_r ({})", spec.output_unit()),
                series: vec![line("e", trace.e.clone())],
                hlines: vec![],
            },
            Panel {
                y_label: "u".into(),
                series: vec![line("u", trace.u.clone())],
                hlines: vec![],
            },
        ],
    };
    let f1 = dir.join("error_and_input.svg");
    std::fs::write(&f1, fig.to_svg(900, 220)).map_err(at(&f1))?;
    let panels = d
        .uncertain()
        .iter()
        .map(|&j| {
            let name = param_name(d.n(), d.m(), j).to_string();
            Panel {
                y_label: format!("θ[{j}] {name}"),
                series: vec![line(
                    &format!("θ̂ {name}"),
                    trace.theta_hat.iter().map(|th| th[j]).collect(),
                )],
                hlines: vec![(format!("true {name}"), theta[j])],
            }
        })
        .collect();
    let fig = Figure {
        title: "arc sim — parameter estimates".into(),
        caption: "Dashed: the true parameters.".into(),
        x_label: "time (s)".into(),
        panels,
    };
    let f2 = dir.join("theta.svg");
    std::fs::write(&f2, fig.to_svg(900, 160)).map_err(at(&f2))?;
    Ok(vec![metrics, csv, f1, f2])
}
