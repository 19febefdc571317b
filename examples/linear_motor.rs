//! The flagship: the iron-core linear motor of Xu & Yao (2006) §5 in
//! simulation — the paper's four experiments (sine without and with a 9 kg
//! load, fast and slow point-to-point) for ARC1 (cogging adapted), ARC2 (the
//! same law with Γ = 0 on the cogging amplitudes), DRC (Γ = 0 throughout) and a
//! PID with model feed-forward, with the practical gains of ERRATA.md; and once
//! with the gains as printed, to show that they saturate at 2.5 kHz.
//!
//! Plant (DESIGN.md §5, our assumptions for the lost values): M ÿ = u − B ẏ −
//! A_f tanh(ẏ/10⁻³) + F_cog(y), 1st/3rd cogging harmonics plus an unmodelled 5th,
//! 1 µm encoder, 2.5 kHz ZOH, |u| ≤ 10 V, RK4 with 10 sub-steps per sample.
//!
//! Run: `cargo run --release --example linear_motor [-- --out DIR]`. Writes
//! `metrics.json`, CSV traces and SVG figures to `target/linear_motor/`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use arc::codegen::report::svg::{Figure, Panel, Series};
use arc::codegen::report::{write_metrics, write_trace_csv, MetricsFile, RunRecord};
use arc::codegen::spec::{BasisExprs, Spec};
use arc::core::sim::reference::{FadedSine, Reference, SCurve};
use arc::core::sim::{
    run_parallel, simulate, LinearMotor, Metrics, MotorParams, Pid, PidGains, SampledController,
    SimConfig, Trace,
};
use arc::core::{Controller, Design};

/// The four experiments.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Experiment {
    Sine,
    SineLoad,
    P2pFast,
    P2pSlow,
}

impl Experiment {
    const ALL: [Experiment; 4] = [
        Experiment::Sine,
        Experiment::SineLoad,
        Experiment::P2pFast,
        Experiment::P2pSlow,
    ];

    fn name(self) -> &'static str {
        match self {
            Experiment::Sine => "sine",
            Experiment::SineLoad => "sine_load",
            Experiment::P2pFast => "p2p_fast",
            Experiment::P2pSlow => "p2p_slow",
        }
    }

    fn plant(self) -> MotorParams {
        match self {
            Experiment::SineLoad => MotorParams::default().with_load(),
            _ => MotorParams::default(),
        }
    }

    fn reference(self) -> Box<dyn Reference> {
        match self {
            Experiment::Sine | Experiment::SineLoad => {
                Box::new(FadedSine::new(0.05, 1.0, 0.5, 4).expect("valid sine reference"))
            }
            Experiment::P2pFast => Box::new(SCurve::paper_fast()),
            Experiment::P2pSlow => Box::new(SCurve::paper_slow()),
        }
    }

    /// (duration, evaluation window start) in s.
    fn timing(self) -> (f64, f64) {
        match self {
            Experiment::Sine | Experiment::SineLoad => (10.0, 2.0),
            Experiment::P2pFast => (8.0, 2.0),
            Experiment::P2pSlow => (20.0, 2.0),
        }
    }
}

/// The controllers compared.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Arc1,
    Arc2,
    Drc,
    Pid,
    Arc1Paper,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Arc1 => "ARC1",
            Kind::Arc2 => "ARC2",
            Kind::Drc => "DRC",
            Kind::Pid => "PID",
            Kind::Arc1Paper => "ARC1_paper_gains",
        }
    }
}

struct Job {
    experiment: Experiment,
    kind: Kind,
}

struct Outcome {
    experiment: Experiment,
    kind: Kind,
    trace: Trace,
    metrics: Metrics,
    theta_true: Vec<f64>,
}

fn build(kind: Kind, practical: &Spec, paper: &Spec) -> Box<dyn SampledController> {
    let ts = practical.sample_time.unwrap_or(4e-4);
    let arc = |design: Design, basis: BasisExprs| -> Box<dyn SampledController> {
        Box::new(Controller::new(design, basis, ts, Some(10.0)).expect("valid controller"))
    };
    let d = &practical.design;
    let mut gamma = d.gamma().to_vec();
    match kind {
        Kind::Arc1 => arc(*d, practical.basis.clone()),
        Kind::Arc2 => {
            gamma[3..7].iter_mut().for_each(|g| *g = 0.0);
            arc(
                d.with_gamma(&gamma).expect("ARC2 rates"),
                practical.basis.clone(),
            )
        }
        Kind::Drc => {
            gamma.iter_mut().for_each(|g| *g = 0.0);
            arc(
                d.with_gamma(&gamma).expect("DRC rates"),
                practical.basis.clone(),
            )
        }
        Kind::Pid => {
            // Nominal model = the adaptive controllers' θ̂(0): a1 = 6.25, b0 = 25;
            // closed-loop poles at −g1 = −200 rad/s, the ARC's nominal rate.
            let init = d.theta_init();
            Box::new(Pid::new(
                PidGains::for_bandwidth(200.0, -init[0], init[2]),
                ts,
                Some(10.0),
            ))
        }
        Kind::Arc1Paper => arc(paper.design, paper.basis.clone()),
    }
}

fn run(job: &Job, practical: &Spec, paper: &Spec) -> Outcome {
    let params = job.experiment.plant();
    let theta_true = params.theta_true().to_vec();
    let mut plant = LinearMotor::new(params);
    let mut ctl = build(job.kind, practical, paper);
    let reference = job.experiment.reference();
    let (duration, t0) = job.experiment.timing();
    let cfg = SimConfig {
        duration,
        ..SimConfig::default()
    };
    let trace = match simulate(ctl.as_mut(), &mut plant, reference.as_ref(), &cfg) {
        Ok(t) => t,
        Err(e) => panic!("{} / {}: {e}", job.experiment.name(), job.kind.name()),
    };
    let metrics = Metrics::of(&trace, t0, duration);
    Outcome {
        experiment: job.experiment,
        kind: job.kind,
        trace,
        metrics,
        theta_true,
    }
}

fn series(label: &str, t: &[f64], y: impl Iterator<Item = f64>) -> Series {
    Series {
        label: label.into(),
        x: t.to_vec(),
        y: y.collect(),
    }
}

fn find(out: &[Outcome], e: Experiment, k: Kind) -> Option<&Outcome> {
    out.iter().find(|o| o.experiment == e && o.kind == k)
}

fn error_figure(out: &[Outcome], e: Experiment, title: &str, caption: &str) -> Figure {
    let panels = [Kind::Arc1, Kind::Arc2]
        .iter()
        .filter_map(|&k| find(out, e, k))
        .map(|o| Panel {
            y_label: format!("{} error (µm)", o.kind.name()),
            series: vec![series(
                o.kind.name(),
                &o.trace.t,
                o.trace.e.iter().map(|v| v * 1e6),
            )],
            hlines: vec![],
        })
        .collect();
    Figure {
        title: title.into(),
        caption: caption.into(),
        x_label: "time (s)".into(),
        panels,
    }
}

fn write_figures(dir: &Path, out: &[Outcome]) -> std::io::Result<Vec<PathBuf>> {
    let mut figs: Vec<(&str, Figure)> = vec![
        (
            "fig1_sine_errors.svg",
            error_figure(out, Experiment::Sine, "Fig. 1 — tracking errors, sine, no load",
                "y_r = 0.05 sin 2πt (faded in over 0.5 s). ARC1 adapts the cogging amplitudes; ARC2 does not."),
        ),
        (
            "fig4_sine_load_errors.svg",
            error_figure(out, Experiment::SineLoad, "Fig. 4 — tracking errors, sine, 9 kg load",
                "Same reference; plant a1 = 4.2, b0 = 16.7 (θ̂(0) unchanged: a1 = 6.25, b0 = 25)."),
        ),
        (
            "fig6_p2p_fast_errors.svg",
            error_figure(out, Experiment::P2pFast, "Fig. 6 — tracking errors, fast point-to-point",
                "Jerk-limited S-curve, 0.4 m moves at 1 m/s, 12 m/s², 600 m/s³, 0.5 s dwell."),
        ),
        (
            "fig7_p2p_slow_errors.svg",
            error_figure(out, Experiment::P2pSlow, "Fig. 7 — tracking errors, slow point-to-point",
                "S-curve 0.4 m at 0.1 m/s, 2 m/s², 100 m/s³, 0.5 s dwell: low speed, cogging dominates."),
        ),
    ];
    if let Some(o) = find(out, Experiment::Sine, Kind::Arc1) {
        let names = ["−a1", "−a0", "b0", "c1", "c2", "c3", "c4"];
        let panel = |idx: &[usize], label: &str| Panel {
            y_label: label.into(),
            series: idx
                .iter()
                .map(|&j| {
                    series(
                        &format!("θ̂ {}", names[j]),
                        &o.trace.t,
                        o.trace.theta_hat.iter().map(|th| th[j]),
                    )
                })
                .collect(),
            hlines: idx
                .iter()
                .map(|&j| (format!("true {}", names[j]), o.theta_true[j]))
                .collect(),
        };
        figs.push((
            "fig2_sine_theta.svg",
            Figure {
                title: "Fig. 2 — parameter estimates of ARC1, sine, no load".into(),
                caption: "Dashed: the true values of the design model (c = b0 × cogging amplitudes in V).".into(),
                x_label: "time (s)".into(),
                panels: vec![panel(&[0], "−a1 (1/s)"), panel(&[2], "b0 (m/s²/V)"), panel(&[3, 4, 5, 6], "c (m/s²)")],
            },
        ));
    }
    let u_panel = |e: Experiment, k: Kind| {
        find(out, e, k).map(|o| Panel {
            y_label: format!("{} u (V)", k.name()),
            series: vec![series(k.name(), &o.trace.t, o.trace.u.iter().copied())],
            hlines: vec![],
        })
    };
    figs.push((
        "fig3_sine_inputs.svg",
        Figure {
            title: "Fig. 3 — control inputs, sine, no load".into(),
            caption:
                "Practical gains stay well inside ±10 V; the printed paper gains saturate (bottom)."
                    .into(),
            x_label: "time (s)".into(),
            panels: [Kind::Arc1, Kind::Arc2, Kind::Arc1Paper]
                .iter()
                .filter_map(|&k| u_panel(Experiment::Sine, k))
                .collect(),
        },
    ));
    if let Some(o) = find(out, Experiment::P2pFast, Kind::Arc1) {
        figs.push((
            "fig5_p2p_fast_trajectory.svg",
            Figure {
                title: "Fig. 5 — fast point-to-point trajectory".into(),
                caption: "Reference position of the fast back-and-forth motion.".into(),
                x_label: "time (s)".into(),
                panels: vec![Panel {
                    y_label: "y_r (m)".into(),
                    series: vec![series("y_r", &o.trace.t, o.trace.yr.iter().copied())],
                    hlines: vec![],
                }],
            },
        ));
    }
    let mut written = Vec::new();
    for (name, fig) in figs {
        let path = dir.join(name);
        std::fs::write(&path, fig.to_svg(900, 220))?;
        written.push(path);
    }
    Ok(written)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out_dir = root.join("target/linear_motor");
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out_dir = PathBuf::from(it.next().ok_or("--out needs a directory")?),
            "--help" | "-h" => {
                println!("usage: linear_motor [--out DIR]   (default target/linear_motor)");
                return Ok(());
            }
            other => return Err(format!("unknown argument {other}; try --help").into()),
        }
    }
    std::fs::create_dir_all(&out_dir)?;
    let practical = Spec::from_path(&root.join("examples/specs/motor.toml"))?;
    let paper = Spec::from_path(&root.join("examples/specs/motor-paper.toml"))?;

    let mut jobs = Vec::new();
    for e in Experiment::ALL {
        for k in [Kind::Arc1, Kind::Arc2, Kind::Drc, Kind::Pid] {
            jobs.push(Job {
                experiment: e,
                kind: k,
            });
        }
    }
    jobs.push(Job {
        experiment: Experiment::Sine,
        kind: Kind::Arc1Paper,
    });
    println!("linear motor: {} runs ({} experiments × ARC1, ARC2, DRC, PID, + ARC1 with the printed gains)", jobs.len(), 4);
    let started = Instant::now();
    let done = AtomicUsize::new(0);
    let outcomes = run_parallel(&jobs, |job| {
        let o = run(job, &practical, &paper);
        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
        println!(
            "  [{n:>2}/{}] {:<10} {:<17} max |e| = {:>9.2} µm  ({:.1} s)",
            jobs.len(),
            job.experiment.name(),
            job.kind.name(),
            o.metrics.max_error * 1e6,
            started.elapsed().as_secs_f64()
        );
        o
    });

    println!();
    println!(
        "{:<10} {:<17} {:>12} {:>12} {:>10} {:>10}",
        "experiment", "controller", "max |e| µm", "RMS e µm", "max |u| V", "saturated"
    );
    for o in &outcomes {
        let m = &o.metrics;
        println!(
            "{:<10} {:<17} {:>12.2} {:>12.2} {:>10.2} {:>9.1}%",
            o.experiment.name(),
            o.kind.name(),
            m.max_error * 1e6,
            m.rms_error * 1e6,
            m.max_abs_u,
            m.saturated_fraction * 100.0
        );
    }

    let p = MotorParams::default();
    let plant = serde_json::json!({
        "model": "M ÿ = u − B ẏ − A_f tanh(ẏ/v_s) + F_cog(y), M = 1/b0, B = a1/b0 (volts)",
        "a1_no_load": p.a1, "b0_no_load": p.b0, "a1_load": 4.2, "b0_load": 16.7,
        "coulomb_V": p.coulomb, "coulomb_velocity_m_s": p.coulomb_velocity, "pitch_m": p.pitch,
        "cogging": p.cogging.iter().map(|h| serde_json::json!({"k": h.k, "cos_V": h.cos, "sin_V": h.sin, "phase_rad": h.phase})).collect::<Vec<_>>(),
        "encoder_quantum_m": SimConfig::default().quantum, "sample_time_s": SimConfig::default().sample_time,
        "rk4_substeps": SimConfig::default().substeps, "u_max_V": 10.0,
    });
    let runs = outcomes
        .iter()
        .map(|o| {
            RunRecord::new(
                o.experiment.name(),
                o.kind.name(),
                &o.metrics,
                &o.theta_true,
            )
        })
        .collect();
    write_metrics(&out_dir.join("metrics.json"), &MetricsFile { plant, runs })?;
    for o in &outcomes {
        write_trace_csv(
            &out_dir.join(format!("{}_{}.csv", o.experiment.name(), o.kind.name())),
            &o.trace,
        )?;
    }
    let figs = write_figures(&out_dir, &outcomes)?;
    println!();
    println!(
        "wrote {} (metrics.json, {} CSV traces, {} figures) in {:.1} s",
        out_dir.display(),
        outcomes.len(),
        figs.len(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
