//! The flagship: the iron-core linear motor of Xu & Yao (2006) §5 in
//! simulation — the paper's four experiments (sine without and with a 9 kg
//! load, fast and slow point-to-point; [`MotorExperiment`]) on a realistic
//! motor, for
//!
//! - **ARC1** (`examples/specs/motor-friction.toml`): the paper's cogging
//!   harmonics plus a smooth Coulomb friction in the *desired* velocity,
//!   `tanh(ẏ_r/V_S)`, and a constant load, all adapted. The friction and load
//!   are the largest forces the paper's basis leaves to the robust terms; a
//!   basis may read the reference because `y_r` is a known function of time.
//!   ARC1 also runs the spec's `[estimator]`: recursive least squares on the
//!   K-filters' output regression, θ̂ pulled toward its fit
//!   (`arc::core::estimator`), which takes b̂0 to the truth where the direct
//!   adaptation alone leaves it where it starts.
//! - **ARC1_direct**: the same law without the estimator.
//! - **ARC1_cogging**: ARC1 (with its estimator) with the paper's basis only
//!   — the step the friction and load functions make.
//! - **ARC2**: ARC1's law with Γ = 0 and no pull on every disturbance
//!   amplitude (cogging, friction, load stay at θ̂(0) = 0; only a1, b0
//!   adapted, directly and by the estimator), the paper's ARC2 extended to
//!   the new basis; **DRC**: Γ = 0 throughout, no estimator.
//! - **PID** with the nominal model's feed-forward, its bandwidth ω and
//!   integral corner ω_i chosen *per experiment* by a sweep (best RMS error
//!   after the transient over a 10 × 7 grid, runs that saturate excluded;
//!   `controllers::sweep_pid`), so the baseline is the best this PID can do
//!   on each experiment.
//! - **ARC1_paper_gains** (`motor-paper.toml`, sine only): the gains as
//!   printed, which saturate at 2.5 kHz.
//!
//! Plant (`arc::sim::LinearMotor`): M ÿ = u − B ẏ −
//! A_f tanh(ẏ/10⁻³) + F_cog(y), A_f = 0.05 V, 1st/3rd cogging harmonics plus
//! an unmodelled 5th, 1 µm encoder, 2.5 kHz ZOH, |u| ≤ 10 V, RK4 with 10
//! sub-steps per sample.
//!
//! Run: `cargo run --release --example linear_motor [-- --out DIR]`. Writes
//! `metrics.json` (every run, the PID sweep, for P2P runs the largest error
//! at rest over the dwells after the first move, `rest_max_error_um`, and over
//! those after the transient, `…_after_transient_um` — the table's "all /
//! late" —, for ARC runs the final estimate errors), CSV
//! traces and SVG figures (the paper's Figs 1–7 and `arc1_vs_pid_*.svg`) to
//! `target/linear_motor/`.

mod controllers;
mod figures;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use arc::codegen::spec::Spec;
use arc::sim::{
    rest_max_error, run_parallel, Metrics, MotorExperiment, MotorParams, PidGains, SimConfig, Trace,
};
use arc_cli::report::{write_trace_csv, RunRecord};

use controllers::{build, cogging_only, pid_gains, run_on, sweep_pid, Kind, NAMES};

/// One finished run.
pub(crate) struct Outcome {
    pub(crate) experiment: MotorExperiment,
    pub(crate) kind: Kind,
    pub(crate) trace: Trace,
    pub(crate) metrics: Metrics,
    /// The true θ of the run's design model (empty for the PID).
    pub(crate) theta_true: Vec<f64>,
    /// Largest |e| while the reference rests (P2P only), m: over every dwell
    /// after the first move, and over those after the transient.
    pub(crate) rest_max_error: Option<(f64, f64)>,
}

struct Job {
    experiment: MotorExperiment,
    kind: Kind,
    pid: PidGains,
}

fn run(job: &Job, arc1: &Spec, paper: &Spec) -> Outcome {
    let e = job.experiment;
    let mut ctl = build(job.kind, arc1, paper, job.pid);
    let trace = match run_on(e, ctl.as_mut(), e.duration()) {
        Ok(t) => t,
        Err(err) => panic!("{} / {}: {err}", e.name(), job.kind.name()),
    };
    let metrics = Metrics::of(&trace, e.eval_from(), e.duration());
    let full = e.plant().theta_true_friction_load();
    let theta_true = match job.kind {
        Kind::Arc1 | Kind::Arc1Direct | Kind::Arc2 | Kind::Drc => full.to_vec(),
        Kind::Arc1Cogging | Kind::Arc1Paper => full[..7].to_vec(),
        Kind::Pid => Vec::new(),
    };
    let dwells = e.dwells(e.duration());
    let late: Vec<_> = dwells
        .iter()
        .copied()
        .filter(|d| d.0 >= e.eval_from())
        .collect();
    Outcome {
        experiment: e,
        kind: job.kind,
        rest_max_error: (!dwells.is_empty()).then(|| {
            (
                rest_max_error(&trace, &dwells),
                rest_max_error(&trace, &late),
            )
        }),
        trace,
        metrics,
        theta_true,
    }
}

/// The command line: the output directory and ARC1's spec.
struct Args {
    out_dir: PathBuf,
    arc1: PathBuf,
}

fn parse_args() -> Result<Option<Args>, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut args = Args {
        out_dir: root.join("target/linear_motor"),
        arc1: root.join("examples/specs/motor-friction.toml"),
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => args.out_dir = PathBuf::from(it.next().ok_or("--out needs a directory")?),
            "--spec" => args.arc1 = PathBuf::from(it.next().ok_or("--spec needs a spec file")?),
            "--help" | "-h" => {
                println!(
                    "usage: linear_motor [--out DIR] [--spec ARC1.toml]\n  \
                     --out DIR    where to write (default target/linear_motor)\n  \
                     --spec FILE  ARC1's spec (default examples/specs/motor-friction.toml): \
                     n = 2, m = 0, the four cogging functions first, then friction and load"
                );
                return Ok(None);
            }
            other => return Err(format!("unknown argument {other}; try --help")),
        }
    }
    Ok(Some(args))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let Some(Args { out_dir, arc1 }) = parse_args()? else {
        return Ok(());
    };
    std::fs::create_dir_all(&out_dir)?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let arc1 = Spec::from_path(&arc1)?;
    let paper = Spec::from_path(&root.join("examples/specs/motor-paper.toml"))?;
    let started = Instant::now();

    // 1. The PID sweep, per experiment.
    let grid = controllers::SWEEP_OMEGA.len() * controllers::SWEEP_RATIO.len();
    println!("PID sweep: {grid} (ω, ω_i) per experiment, best RMS after the transient");
    let sweeps: Vec<_> = MotorExperiment::ALL
        .iter()
        .map(|&e| sweep_pid(&arc1, e))
        .collect();
    let mut pid_labels = Vec::new();
    for (e, (points, best)) in MotorExperiment::ALL.iter().zip(&sweeps) {
        let b = &points[*best];
        let m = b.metrics.as_ref().expect("the best point ran");
        let label = format!("ω = {} rad/s, ω_i = {} rad/s", b.omega, b.omega_i);
        println!(
            "  {:<10} {label}: max {:.2} µm, RMS {:.2} µm ({} of {grid} stable)  ({:.1} s)",
            e.name(),
            m.max_error * 1e6,
            m.rms_error * 1e6,
            points.iter().filter(|p| p.metrics.is_some()).count(),
            started.elapsed().as_secs_f64()
        );
        pid_labels.push(label);
    }

    // 2. Every controller on every experiment.
    let mut jobs = Vec::new();
    for (i, e) in MotorExperiment::ALL.into_iter().enumerate() {
        let (points, best) = &sweeps[i];
        let pid = pid_gains(&arc1, points[*best].omega, points[*best].omega_i);
        for kind in [
            Kind::Arc1,
            Kind::Arc1Direct,
            Kind::Arc1Cogging,
            Kind::Arc2,
            Kind::Drc,
            Kind::Pid,
        ] {
            jobs.push(Job {
                experiment: e,
                kind,
                pid,
            });
        }
        if e == MotorExperiment::Sine {
            jobs.push(Job {
                experiment: e,
                kind: Kind::Arc1Paper,
                pid,
            });
        }
    }
    println!("linear motor: {} runs", jobs.len());
    let done = AtomicUsize::new(0);
    let outcomes = run_parallel(&jobs, |job| {
        let o = run(job, &arc1, &paper);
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

    print_table(&outcomes);
    print_estimates(&outcomes);

    // 3. metrics.json, traces, figures.
    let (cog_design, _) = cogging_only(&arc1);
    let p = MotorParams::default();
    let plant = serde_json::json!({
        "model": "M ÿ = u − B ẏ − A_f tanh(ẏ/v_s) + F_cog(y), M = 1/b0, B = a1/b0 (volts)",
        "a1_no_load": p.a1, "b0_no_load": p.b0, "a1_load": 4.2, "b0_load": 16.7,
        "coulomb_V": p.coulomb, "coulomb_velocity_m_s": p.coulomb_velocity, "pitch_m": p.pitch,
        "cogging": p.cogging.iter().map(|h| serde_json::json!({"k": h.k, "cos_V": h.cos, "sin_V": h.sin, "phase_rad": h.phase})).collect::<Vec<_>>(),
        "encoder_quantum_m": SimConfig::default().quantum, "sample_time_s": SimConfig::default().sample_time,
        "rk4_substeps": SimConfig::default().substeps, "u_max_V": 10.0,
    });
    let runs: Vec<RunRecord> = outcomes
        .iter()
        .map(|o| {
            let mut r = RunRecord::new(
                o.experiment.name(),
                o.kind.name(),
                &o.metrics,
                &o.theta_true,
                "m",
            );
            if let Some((all, late)) = o.rest_max_error {
                r = r.with_rest_max_error(all, late);
            }
            let d = match o.kind {
                Kind::Arc1Cogging => Some(&cog_design),
                Kind::Arc1 | Kind::Arc1Direct | Kind::Arc2 | Kind::Drc => Some(&arc1.design),
                Kind::Arc1Paper => Some(&paper.design),
                Kind::Pid => None,
            };
            match d {
                Some(d) => r.with_estimate_errors(&NAMES, d.theta_min(), d.theta_max()),
                None => r,
            }
        })
        .collect();
    let sweep_json: Vec<_> = MotorExperiment::ALL
        .iter()
        .zip(&sweeps)
        .map(|(e, (points, best))| {
            serde_json::json!({
                "experiment": e.name(),
                "chosen": {"omega": points[*best].omega, "omega_i": points[*best].omega_i},
                "points": points.iter().map(|p| serde_json::json!({
                    "omega": p.omega, "omega_i": p.omega_i,
                    "max_error_um": p.metrics.as_ref().map(|m| m.max_error * 1e6),
                    "rms_error_um": p.metrics.as_ref().map(|m| m.rms_error * 1e6),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let metrics = serde_json::json!({
        "plant": plant,
        "runs": runs,
        "pid_sweep": {
            "rule": "per experiment, the (omega, omega_i) of the grid with the smallest RMS error after the transient; runs that saturate or diverge excluded",
            "model": "closed-loop poles of b0/(s(s + a1)) at -omega (double) and -omega_i, nominal a1 = 6.25, b0 = 25",
            "experiments": sweep_json,
        },
    });
    std::fs::write(
        out_dir.join("metrics.json"),
        serde_json::to_string_pretty(&metrics)? + "\n",
    )?;
    for o in &outcomes {
        write_trace_csv(
            &out_dir.join(format!("{}_{}.csv", o.experiment.name(), o.kind.name())),
            &o.trace,
        )?;
    }
    let figs = figures::write_all(&out_dir, &outcomes, &pid_labels)?;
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

fn print_table(outcomes: &[Outcome]) {
    println!();
    println!(
        "{:<10} {:<17} {:>12} {:>10} {:>15} {:>10} {:>10}",
        "experiment",
        "controller",
        "max |e| µm",
        "RMS e µm",
        "rest max µm",
        "max |u| V",
        "saturated"
    );
    println!("{:>57}", "(all / late)");
    for o in outcomes {
        let m = &o.metrics;
        let rest = o.rest_max_error.map_or("—".to_string(), |(all, late)| {
            format!("{:.2} / {:.2}", all * 1e6, late * 1e6)
        });
        println!(
            "{:<10} {:<17} {:>12.2} {:>10.2} {:>15} {:>10.2} {:>9.1}%",
            o.experiment.name(),
            o.kind.name(),
            m.max_error * 1e6,
            m.rms_error * 1e6,
            rest,
            m.max_abs_u,
            m.saturated_fraction * 100.0
        );
    }
}

fn print_estimates(outcomes: &[Outcome]) {
    println!();
    println!("ARC1's final estimates (error vs the design model's truth; c_0: absolute):");
    for o in outcomes.iter().filter(|o| o.kind == Kind::Arc1) {
        let th = &o.metrics.theta_hat_final;
        let mut line = format!("  {:<10}", o.experiment.name());
        for (j, name) in NAMES.iter().enumerate().filter(|(j, _)| *j != 1) {
            let (v, t) = (th[j], o.theta_true[j]);
            if t == 0.0 {
                line += &format!(" {name} {v:+.3}");
            } else {
                line += &format!(" {name} {:+.0}%", 100.0 * (v - t) / t.abs());
            }
        }
        if o.experiment == MotorExperiment::Sine {
            let k = o.trace.t.iter().position(|t| *t >= 5.0).unwrap_or(0);
            let b0 = o.trace.theta_hat[k][2];
            line += &format!(
                "   (b̂0 at 5 s: {:+.1}%)",
                100.0 * (b0 / o.theta_true[2] - 1.0)
            );
        }
        println!("{line}");
    }
}
