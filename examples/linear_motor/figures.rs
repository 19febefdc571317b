//! The flagship's figures: the paper's Figs 1–7 and ARC1 against the tuned PID.

use std::path::{Path, PathBuf};

use arc::sim::MotorExperiment;
use arc_cli::report::svg::{Figure, Panel, Series};

use crate::controllers::{Kind, NAMES};
use crate::Outcome;

fn series(label: &str, t: &[f64], y: impl Iterator<Item = f64>) -> Series {
    Series {
        label: label.into(),
        x: t.to_vec(),
        y: y.collect(),
    }
}

fn find(out: &[Outcome], e: MotorExperiment, k: Kind) -> Option<&Outcome> {
    out.iter().find(|o| o.experiment == e && o.kind == k)
}

fn error_series(o: &Outcome) -> Series {
    series(o.kind.name(), &o.trace.t, o.trace.e.iter().map(|v| v * 1e6))
}

/// One panel per controller of `kinds`: the tracking error of experiment `e`.
fn error_figure(
    out: &[Outcome],
    e: MotorExperiment,
    kinds: &[Kind],
    title: &str,
    caption: &str,
) -> Figure {
    let panels = kinds
        .iter()
        .filter_map(|&k| find(out, e, k))
        .map(|o| Panel {
            y_label: format!("{} error (µm)", o.kind.name()),
            series: vec![error_series(o)],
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

/// ARC1 and the tuned PID of experiment `e` over one panel (whole run) and,
/// below, the window after the transient.
fn versus_pid(out: &[Outcome], e: MotorExperiment, pid_label: &str) -> Option<Figure> {
    let (a, p) = (find(out, e, Kind::Arc1)?, find(out, e, Kind::Pid)?);
    let t0 = e.eval_from();
    let after = |o: &Outcome, label: &str| {
        let k0 = o.trace.t.iter().position(|t| *t >= t0).unwrap_or(0);
        series(
            label,
            &o.trace.t[k0..],
            o.trace.e[k0..].iter().map(|v| v * 1e6),
        )
    };
    let m = |o: &Outcome| (o.metrics.max_error * 1e6, o.metrics.rms_error * 1e6);
    let ((am, ar), (pm, pr)) = (m(a), m(p));
    Some(Figure {
        title: format!("ARC1 against the tuned PID — {}", e.name()),
        caption: format!(
            "After {t0} s: ARC1 max {am:.2} µm, RMS {ar:.2} µm; PID ({pid_label}) max {pm:.2} µm, RMS {pr:.2} µm. \
             Realistic motor: Coulomb friction 0.05 V, unmodelled 5th cogging harmonic, 1 µm encoder, 2.5 kHz, ±10 V."
        ),
        x_label: "time (s)".into(),
        panels: vec![
            Panel {
                y_label: "error (µm), whole run".into(),
                series: vec![error_series(p), error_series(a)],
                hlines: vec![],
            },
            Panel {
                y_label: format!("error (µm) after {t0} s"),
                series: vec![after(p, "PID"), after(a, "ARC1")],
                hlines: vec![],
            },
        ],
    })
}

/// Fig. 2: ARC1's estimates on the sine, with the design model's true values.
fn estimates(o: &Outcome) -> Figure {
    let panel = |idx: &[usize], label: &str| Panel {
        y_label: label.into(),
        series: idx
            .iter()
            .map(|&j| {
                series(
                    &format!("θ̂ {}", NAMES[j]),
                    &o.trace.t,
                    o.trace.theta_hat.iter().map(|th| th[j]),
                )
            })
            .collect(),
        hlines: idx
            .iter()
            .map(|&j| (format!("true {}", NAMES[j]), o.theta_true[j]))
            .collect(),
    };
    Figure {
        title: "Fig. 2 — parameter estimates of ARC1, sine, no load".into(),
        caption: "Dashed: the true values of the design model (c = b0 × the force in V: cogging amplitudes, \
                  c_f = −b0·A_f for the Coulomb friction, c_0 = 0 as the motor has no constant force)."
            .into(),
        x_label: "time (s)".into(),
        panels: vec![
            panel(&[0], "−a1 (1/s)"),
            panel(&[2], "b0 (m/s²/V)"),
            panel(&[3, 4, 5, 6], "cogging c (m/s²)"),
            panel(&[7, 8], "friction, load c (m/s²)"),
        ],
    }
}

/// Write every figure to `dir`; `pid_labels[i]` describes the PID of `MotorExperiment::ALL[i]`.
pub fn write_all(
    dir: &Path,
    out: &[Outcome],
    pid_labels: &[String],
) -> std::io::Result<Vec<PathBuf>> {
    use MotorExperiment::*;
    let pair = [Kind::Arc1, Kind::Arc2];
    let mut figs: Vec<(String, Figure)> = vec![
        (
            "fig1_sine_errors.svg".into(),
            error_figure(out, Sine, &[Kind::Arc1, Kind::Arc1Cogging, Kind::Arc2], "Fig. 1 — tracking errors, sine, no load",
                "y_r = 0.05 sin 2πt (faded in over 0.5 s). ARC1 adapts cogging, friction and load; ARC1_cogging the cogging only; ARC2 none of them."),
        ),
        (
            "fig4_sine_load_errors.svg".into(),
            error_figure(out, SineLoad, &pair, "Fig. 4 — tracking errors, sine, 9 kg load",
                "Same reference; plant a1 = 4.2, b0 = 16.7 (θ̂(0) unchanged: a1 = 6.25, b0 = 25)."),
        ),
        (
            "fig6_p2p_fast_errors.svg".into(),
            error_figure(out, P2pFast, &pair, "Fig. 6 — tracking errors, fast point-to-point",
                "Jerk-limited S-curve, 0.4 m moves at 1 m/s, 12 m/s², 600 m/s³, 0.5 s dwell."),
        ),
        (
            "fig7_p2p_slow_errors.svg".into(),
            error_figure(out, P2pSlow, &pair, "Fig. 7 — tracking errors, slow point-to-point",
                "S-curve 0.4 m at 0.1 m/s, 2 m/s², 100 m/s³, 0.5 s dwell: low speed, friction and cogging dominate."),
        ),
    ];
    if let Some(o) = find(out, Sine, Kind::Arc1) {
        figs.push(("fig2_sine_theta.svg".into(), estimates(o)));
    }
    let u_panel = |k: Kind| {
        find(out, Sine, k).map(|o| Panel {
            y_label: format!("{} u (V)", k.name()),
            series: vec![series(k.name(), &o.trace.t, o.trace.u.iter().copied())],
            hlines: vec![],
        })
    };
    figs.push((
        "fig3_sine_inputs.svg".into(),
        Figure {
            title: "Fig. 3 — control inputs, sine, no load".into(),
            caption:
                "Practical gains stay well inside ±10 V; the printed paper gains saturate (bottom)."
                    .into(),
            x_label: "time (s)".into(),
            panels: [Kind::Arc1, Kind::Arc2, Kind::Arc1Paper]
                .iter()
                .filter_map(|&k| u_panel(k))
                .collect(),
        },
    ));
    if let Some(o) = find(out, P2pFast, Kind::Arc1) {
        figs.push((
            "fig5_p2p_fast_trajectory.svg".into(),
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
    for (e, label) in MotorExperiment::ALL.iter().zip(pid_labels) {
        if let Some(f) = versus_pid(out, *e, label) {
            figs.push((format!("arc1_vs_pid_{}.svg", e.name()), f));
        }
    }
    let mut written = Vec::new();
    for (name, fig) in figs {
        let path = dir.join(name);
        std::fs::write(&path, fig.to_svg(900, 220))?;
        written.push(path);
    }
    Ok(written)
}
