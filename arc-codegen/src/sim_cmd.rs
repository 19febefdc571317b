//! `arc sim SPEC`: a spec's controller against the matching plant of the class
//! (observer form, true θ from `[simulation] theta_true` or `--theta-true`),
//! with a chosen reference; writes `metrics.json`, the CSV trace and SVG
//! figures (tracking error, control input, θ̂ against the truth).

use std::path::{Path, PathBuf};

use arc_core::sim::reference::{FadedSine, Reference, SCurve, SCurveSpec, SmoothMove};
use arc_core::sim::{
    quantise, simulate, ClassPlant, LinearMotor, Metrics, MotorParams, Plant, SampledController,
    SimConfig, Trace,
};
use arc_core::theta::param_name;
use arc_core::Controller;

use crate::excite::{write_csv, Excitation, Excited, Signal};
use crate::report::svg::{Figure, Panel, Series};
use crate::report::{write_metrics, write_trace_csv, MetricsFile, RunRecord};
use crate::spec::Spec;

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
}

/// Which plant `arc sim` runs against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantChoice {
    /// The plant of the class in observer form with θ_true (exactly the design model).
    Class,
    /// The realistic linear motor of DESIGN.md §5 ([`LinearMotor`] with its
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
        }
    }
}

/// The result of `arc sim`.
pub struct SimReport {
    /// The recorded run.
    pub trace: Trace,
    /// Its metrics.
    pub metrics: Metrics,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// The reference `choice` for a plant of relative degree `rho` (ρ derivatives).
pub fn build_reference(choice: &ReferenceChoice, rho: usize) -> Result<Box<dyn Reference>, String> {
    Ok(match *choice {
        ReferenceChoice::Sine {
            amplitude,
            frequency,
            fade,
        } => Box::new(
            FadedSine::new(amplitude, frequency, fade, rho.max(2)).map_err(|e| e.to_string())?,
        ),
        ReferenceChoice::PointToPoint {
            distance,
            v_max,
            a_max,
            jerk,
            dwell,
        } if rho <= 3 => Box::new(
            SCurve::new(SCurveSpec {
                start: 0.0,
                distance,
                v_max,
                a_max,
                jerk,
                dwell,
            })
            .map_err(|e| e.to_string())?,
        ),
        ReferenceChoice::PointToPoint {
            distance,
            v_max,
            a_max,
            dwell,
            ..
        } => Box::new(
            SmoothMove::new(0.0, distance, v_max, a_max, dwell, rho).map_err(|e| e.to_string())?,
        ),
    })
}

/// Run the simulation and write the report files.
pub fn run(spec: &Spec, opts: &SimOptions) -> Result<SimReport, String> {
    let d = &spec.design;
    let rho = d.rho();
    let motor = MotorParams::default();
    let theta = match opts.plant {
        PlantChoice::Motor => {
            if (d.n(), d.m(), d.p()) != (2, 0, 4) {
                return Err(format!(
                    "--plant motor needs a spec of the motor's shape (n = 2, m = 0, p = 4), not n = {}, m = {}, p = {}",
                    d.n(),
                    d.m(),
                    d.p()
                ));
            }
            if opts.theta_true.is_some() {
                return Err("--theta-true sets the class plant's θ; --plant motor simulates the \
                     linear motor with its own parameters (MotorParams defaults): drop one of the two"
                    .to_string());
            }
            motor.theta_true().to_vec()
        }
        PlantChoice::Class => opts
            .theta_true
            .clone()
            .or_else(|| spec.theta_true.clone())
            .ok_or("no true θ: give [simulation] theta_true in the spec or --theta-true a,b,…")?,
    };
    if theta.len() != d.dim_theta() {
        return Err(format!(
            "--theta-true: expected {} entries (dim θ), found {}",
            d.dim_theta(),
            theta.len()
        ));
    }
    let ts = opts
        .sample_time
        .or(spec.sample_time)
        .ok_or("no sample time: give [controller] sample_time in the spec or --sample-time")?;
    // With an excitation the limit is applied after e(t) is added (by `Excited`).
    let ctl_limit = if opts.excite.is_some() {
        None
    } else {
        spec.u_max
    };
    let ctl = Controller::new(*d, spec.basis.clone(), ts, ctl_limit).map_err(|e| e.to_string())?;
    let reference = build_reference(&opts.reference, rho)?;
    let mut plant: Box<dyn Plant> = match opts.plant {
        // The class plant's disturbance q(y, t)ᵀc reads the run's reference.
        PlantChoice::Class => Box::new(
            ClassPlant::new(d, &theta, spec.basis.clone())
                .with_reference(build_reference(&opts.reference, rho)?),
        ),
        PlantChoice::Motor => Box::new(LinearMotor::new(motor)),
    };
    let cfg = SimConfig {
        duration: opts.duration,
        sample_time: ts,
        substeps: opts.substeps,
        quantum: opts.quantum,
        rho,
        record_every: 1,
    };
    let mut ctl: Box<dyn SampledController> = match &opts.excite {
        Some(e) => Box::new(Excited::new(ctl, Signal::new(e.clone()), spec.u_max)),
        None => Box::new(ctl),
    };
    let trace = simulate(ctl.as_mut(), plant.as_mut(), reference.as_ref(), &cfg)
        .map_err(|e| e.to_string())?;
    let metrics = Metrics::of(&trace, opts.eval_from, opts.duration);
    std::fs::create_dir_all(&opts.out).map_err(|e| format!("{}: {e}", opts.out.display()))?;
    let mut files =
        write_report(spec, opts, &trace, &metrics, &theta).map_err(|e| e.to_string())?;
    if let Some(path) = &opts.record {
        // The applied u and the measured (quantised) y of every sample.
        let rows: Vec<[f64; 3]> = (0..trace.t.len())
            .map(|k| [trace.t[k], trace.u[k], quantise(trace.y[k], opts.quantum)])
            .collect();
        write_csv(path, &rows).map_err(|e| format!("{}: {e}", path.display()))?;
        files.push(path.clone());
    }
    Ok(SimReport {
        trace,
        metrics,
        files,
    })
}

fn write_report(
    spec: &Spec,
    opts: &SimOptions,
    trace: &Trace,
    m: &Metrics,
    theta: &[f64],
) -> std::io::Result<Vec<PathBuf>> {
    let d = &spec.design;
    let dir: &Path = &opts.out;
    let plant = serde_json::json!({
        "n": d.n(), "m": d.m(), "d": d.d_vector(), "basis": spec.basis_src, "theta_true": theta,
        "sample_time_s": trace.t.get(1).copied().unwrap_or(0.0), "rk4_substeps": opts.substeps,
        "quantum": opts.quantum, "u_max": spec.u_max,
    });
    let run = RunRecord::new("sim", "ARC", m, theta);
    let metrics = dir.join("metrics.json");
    write_metrics(
        &metrics,
        &MetricsFile {
            plant,
            runs: vec![run],
        },
    )?;
    let csv = dir.join("trace.csv");
    write_trace_csv(&csv, trace)?;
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
                y_label: "e = y − y_r".into(),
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
    std::fs::write(&f1, fig.to_svg(900, 220))?;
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
    std::fs::write(&f2, fig.to_svg(900, 160))?;
    Ok(vec![metrics, csv, f1, f2])
}
