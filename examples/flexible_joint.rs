//! A two-inertia flexible joint (n = 4, m = 0: relative degree 4) whose gains
//! come from `arc check --suggest`, simulated against the *physical* model:
//! motor and link inertias, a gearbox spring, viscous damping on both sides,
//! a constant load torque on the motor — integrated in its own coordinates
//! (θ_m, ω_m, y, ẏ), not in the observer form the controller is designed in.
//!
//! ```text
//! J_m θ̈_m = u + τ_d − k (θ_m − y) − B_m θ̇_m,     J_l ÿ = k (θ_m − y) − B_l ẏ
//! ```
//!
//! with `J_m = 0.05`, `J_l = 0.2` kg m², `k = 20` N m/rad, `B_m = 0.5`,
//! `B_l = 0.2` N m s/rad, `τ_d = 0.5` N m (resonance near 3.6 Hz), the link
//! angle `y` measured, the motor torque `u` (|u| ≤ 10 N m) the input, 10 kHz.
//! The spec's header derives the transfer function `y = b0 (u + τ_d)/A(s)`.
//!
//! The gains: `examples/specs/flexible_joint_start.toml` is a first guess
//! (`g = 10`, `ε = 1` at every step); the committed
//! `examples/specs/flexible_joint.toml` is what
//!
//! ```sh
//! cargo run --release -p arc-cli --bin arc -- check examples/specs/flexible_joint_start.toml \
//!     --sample-time 1e-4 --suggest examples/specs/flexible_joint.toml
//! ```
//!
//! wrote. This example checks both (the guess fails, the synthesis passes),
//! then runs the synthesised controller on the physical joint: a 0.05 rad
//! sine at 1 Hz for 10 s and 0.2 rad point-to-point moves, and writes
//! `metrics.json`, CSV traces and SVG figures to `target/flexible_joint/`
//! (`-- --out DIR` to change).
//!
//! Run: `cargo run --release --example flexible_joint`.

use std::path::{Path, PathBuf};

use arc::codegen::spec::Spec;
use arc::core::Controller;
use arc::sim::reference::{FadedSine, Reference, SmoothMove};
use arc::sim::{simulate, Metrics, Plant, SimConfig, Trace};
use arc_cli::assist::envelope::{EnvelopeSpec, StepMove};
use arc_cli::assist::run::RunSettings;
use arc_cli::assist::verdict::{CheckPlan, Level};
use arc_cli::assist::{AssistOptions, Assistant};
use arc_cli::report::svg::{Figure, Panel, Series};
use arc_cli::report::{write_metrics, write_trace_csv, MetricsFile, RunRecord};
use arc_cli::sim_cmd::ReferenceChoice;

/// The physical joint (module docs), SI units.
#[derive(Clone, Copy, Debug)]
struct Joint {
    j_m: f64,
    j_l: f64,
    k: f64,
    b_m: f64,
    b_l: f64,
    tau_d: f64,
    /// `[θ_m, ω_m, y, ẏ]`.
    x: [f64; 4],
}

impl Joint {
    fn new() -> Self {
        Self {
            j_m: 0.05,
            j_l: 0.2,
            k: 20.0,
            b_m: 0.5,
            b_l: 0.2,
            tau_d: 0.5,
            x: [0.0; 4],
        }
    }

    fn field(&self, x: &[f64; 4], u: f64) -> [f64; 4] {
        let spring = self.k * (x[0] - x[2]);
        [
            x[1],
            (u + self.tau_d - spring - self.b_m * x[1]) / self.j_m,
            x[3],
            (spring - self.b_l * x[3]) / self.j_l,
        ]
    }

    /// θ of the spec's layout `[−a3, −a2, −a1, −a0, b0, c1]` for these values.
    fn theta(&self) -> [f64; 6] {
        let jj = self.j_m * self.j_l;
        let b0 = self.k / jj;
        [
            -(self.b_l / self.j_l + self.b_m / self.j_m),
            -(self.k * (1.0 / self.j_l + 1.0 / self.j_m) + self.b_m * self.b_l / jj),
            -(self.k * (self.b_m + self.b_l) / jj),
            0.0,
            b0,
            b0 * self.tau_d,
        ]
    }
}

impl Plant for Joint {
    fn output(&self, _t: f64) -> f64 {
        self.x[2]
    }

    fn advance(&mut self, _t: f64, h: f64, u: f64, substeps: usize) {
        let dt = h / substeps.max(1) as f64;
        for _ in 0..substeps.max(1) {
            let x = self.x;
            let add = |a: &[f64; 4], k: &[f64; 4], s: f64| -> [f64; 4] {
                std::array::from_fn(|i| a[i] + s * k[i])
            };
            let k1 = self.field(&x, u);
            let k2 = self.field(&add(&x, &k1, dt / 2.0), u);
            let k3 = self.field(&add(&x, &k2, dt / 2.0), u);
            let k4 = self.field(&add(&x, &k3, dt), u);
            self.x = std::array::from_fn(|i| {
                x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
    }
}

fn spec(name: &str) -> Result<Spec, String> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/specs")
        .join(name);
    Spec::from_path(&path).map_err(|e| e.to_string())
}

/// The envelope `arc check` uses by default for a 0.05 rad, 1 Hz sine.
fn options(ts: f64) -> AssistOptions {
    AssistOptions {
        plan: CheckPlan {
            envelope: EnvelopeSpec {
                reference: ReferenceChoice::Sine {
                    amplitude: 0.05,
                    frequency: 1.0,
                    fade: 0.5,
                },
                duration: 2.0,
                step: Some(StepMove {
                    size: 0.05,
                    rise: 0.25,
                }),
            },
            run: RunSettings {
                sample_time: ts,
                quantum: 0.0,
                substeps: 10,
                every: 10,
            },
            closed_loop: true,
            screen: false,
        },
        delta_bar: 0.0,
    }
}

fn series(label: &str, t: &[f64], v: impl Iterator<Item = f64>) -> Series {
    Series::new(label, t.to_vec(), v.collect())
}

fn run(spec: &Spec, reference: &dyn Reference, duration: f64) -> Result<Trace, String> {
    let d = &spec.design;
    let ts = spec.sample_time.ok_or("the spec has no sample_time")?;
    let mut ctl = Controller::new(*d, spec.basis.clone(), ts, spec.u_max)
        .map_err(|e| e.to_string())?
        .with_output_hold(spec.output_hold);
    let mut joint = Joint::new();
    let cfg = SimConfig {
        duration,
        sample_time: ts,
        substeps: 4,
        quantum: 0.0,
        rho: d.rho(),
        record_every: 10,
    };
    simulate(&mut ctl, &mut joint, reference, &cfg).map_err(|e| e.to_string())
}

fn figures(dir: &Path, runs: &[(&str, Trace)], theta: &[f64; 6]) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for (name, tr) in runs {
        let fig = Figure {
            title: format!("Flexible joint, {name}: link angle, tracking error, motor torque"),
            caption:
                "ARC with gains from `arc check --suggest`, on the physical two-inertia model."
                    .into(),
            x_label: "time (s)".into(),
            panels: vec![
                Panel {
                    y_label: "link angle (rad)".into(),
                    series: vec![
                        series("y_r", &tr.t, tr.yr.iter().copied()),
                        series("y", &tr.t, tr.y.iter().copied()),
                    ],
                    hlines: vec![],
                },
                Panel {
                    y_label: "e = y − y_r (mrad)".into(),
                    series: vec![series("e", &tr.t, tr.e.iter().map(|e| e * 1e3))],
                    hlines: vec![],
                },
                Panel {
                    y_label: "u (N m)".into(),
                    series: vec![series("u", &tr.t, tr.u.iter().copied())],
                    hlines: vec![],
                },
            ],
        };
        let path = dir.join(format!("{name}_tracking.svg"));
        std::fs::write(&path, fig.to_svg(900, 200))?;
        out.push(path);
    }
    let (_, tr) = &runs[0];
    let names = ["−a3", "−a2", "−a1", "−a0", "b0", "c1"];
    let panels = [0, 1, 2, 4, 5]
        .iter()
        .map(|&j| Panel {
            y_label: format!("θ[{j}] {}", names[j]),
            series: vec![series(
                &format!("θ̂ {}", names[j]),
                &tr.t,
                tr.theta_hat.iter().map(|th| th[j]),
            )],
            hlines: vec![(format!("true {}", names[j]), theta[j])],
        })
        .collect();
    let fig = Figure {
        title: "Flexible joint, sine: parameter estimates".into(),
        caption: "Dashed: the values of the physical joint (b0 = k/(J_m J_l), c1 = b0 τ_d).".into(),
        x_label: "time (s)".into(),
        panels,
    };
    let path = dir.join("sine_theta.svg");
    std::fs::write(&path, fig.to_svg(900, 150))?;
    out.push(path);
    Ok(out)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let dir = args
        .iter()
        .position(|a| a == "--out")
        .and_then(|i| args.get(i + 1))
        .map_or_else(|| PathBuf::from("target/flexible_joint"), PathBuf::from);
    std::fs::create_dir_all(&dir)?;
    let joint = Joint::new();
    let theta = joint.theta();
    let start = spec("flexible_joint_start.toml")?;
    let tuned = spec("flexible_joint.toml")?;
    let truth = start.theta_true.clone().ok_or("no theta_true")?;
    for (a, b) in truth.iter().zip(&theta) {
        if (a - b).abs() > 1e-9 * b.abs().max(1.0) {
            return Err(
                format!("the spec's theta_true {truth:?} is not the joint's {theta:?}").into(),
            );
        }
    }
    let ts = tuned
        .sample_time
        .ok_or("the tuned spec has no sample_time")?;
    for (name, s) in [("first guess", &start), ("synthesised", &tuned)] {
        let check = Assistant::new(s, &options(ts))?.check()?;
        let level = check.verdict.level();
        println!(
            "arc check --sample-time {ts:e}, {name} gains: {} (largest spectral radius {})",
            match level {
                Level::Pass => "pass",
                Level::Marginal => "MARGINAL",
                Level::Fail => "FAIL",
            },
            arc_cli::assist::text::radius(check.verdict.worst_radius())
        );
    }
    let sine = FadedSine::new(0.05, 1.0, 0.5, 4)?;
    let moves = SmoothMove::new(0.0, 0.2, 0.5, 2.0, 1.0, 4)?;
    let runs = vec![
        ("sine", run(&tuned, &sine, 10.0)?),
        ("p2p", run(&tuned, &moves, 8.0)?),
    ];
    let mut records = Vec::new();
    println!(
        "{:<6} {:>14} {:>14} {:>12} {:>10}",
        "run", "max |e| (rad)", "RMS e (rad)", "max |u| (N m)", "saturated"
    );
    for (name, tr) in &runs {
        let m = Metrics::of(tr, 2.0, tr.t.last().copied().unwrap_or(0.0));
        println!(
            "{name:<6} {:>14.4e} {:>14.4e} {:>12.4} {:>9.1}%",
            m.max_error,
            m.rms_error,
            m.max_abs_u,
            100.0 * m.saturated_fraction
        );
        records.push(RunRecord::new(
            name,
            "ARC (synthesised gains)",
            &m,
            &theta,
            "rad",
        ));
        write_trace_csv(&dir.join(format!("{name}_trace.csv")), tr)?;
    }
    if let Err(e) = run(&start, &sine, 2.0) {
        println!("the first guess on the same sine: {e}");
    }
    let plant = serde_json::json!({
        "model": "two-inertia flexible joint", "J_m": joint.j_m, "J_l": joint.j_l, "k": joint.k,
        "B_m": joint.b_m, "B_l": joint.b_l, "tau_d": joint.tau_d, "sample_time_s": ts,
        "u_max": tuned.u_max, "theta_true": theta,
    });
    write_metrics(
        &dir.join("metrics.json"),
        &MetricsFile {
            plant,
            runs: records,
        },
    )?;
    for f in figures(&dir, &runs, &theta)? {
        println!("wrote {}", f.display());
    }
    Ok(())
}
