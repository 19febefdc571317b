//! `arc sim SPEC [options]`: the closed loop against the plant of the class
//! (or the realistic motor), its metrics, trace and figures.

use std::io::Write;
use std::process::ExitCode;

use arc_cli::excite::Excitation;
use arc_cli::sim_cmd::{self, PlantChoice, SimOptions};

use crate::args::{ExciteKind, PlantKind, SimArgs};
use crate::{emit, load_gated, report};

/// Run `arc sim`.
pub fn run(a: &SimArgs) -> ExitCode {
    let spec_path = a.spec.as_str();
    let spec = match load_gated(spec_path, a.strict) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let mut o = SimOptions {
        duration: a.duration,
        eval_from: a.eval_from,
        sample_time: a.sample_time,
        substeps: a.substeps,
        quantum: a.quantum,
        theta_true: a.theta_true.as_ref().map(|l| l.0.clone()),
        out: a.out.clone().into(),
        plant: match a.plant {
            PlantKind::Class => PlantChoice::Class,
            PlantKind::Motor => PlantChoice::Motor,
        },
        record: a.record.clone().map(Into::into),
        ..SimOptions::default()
    };
    let refs = &a.reference;
    let (ex_amp, ex_f0, ex_f1) = (a.excite_amplitude, a.excite_f0, a.excite_f1);
    o.excite = a.excite.map(|kind| match kind {
        ExciteKind::Prbs => Excitation::Prbs {
            amplitude: ex_amp,
            bit_time: 0.5 / ex_f1,
        },
        ExciteKind::Chirp => Excitation::Chirp {
            amplitude: ex_amp,
            f0: ex_f0,
            f1: ex_f1,
            duration: o.duration,
        },
    });
    o.reference = refs.choice();
    o.progress = true;
    o.estimator = !a.no_estimator;
    match sim_cmd::run(&spec, &o) {
        Ok(report) => {
            let m = &report.metrics;
            let unit = spec.output_unit();
            let mut text = match (&spec.estimator, o.estimator) {
                (Some(_), true) => "estimator: on (the spec's [estimator]: θ̂ pulled toward its least-squares fit; --no-estimator runs the direct law alone)\n".to_string(),
                (Some(_), false) => "estimator: off (--no-estimator: the direct law alone)\n".to_string(),
                (None, _) => String::new(),
            };
            text += &format!(
                "max |e| = {:.6e} {unit}, RMS e = {:.6e} {unit} over [{}, {}] s; max |u| = {:.4}; saturated {:.1}%\nfinal θ̂ = {:?}\n",
                m.max_error,
                m.rms_error,
                m.eval_window.0,
                m.eval_window.1,
                m.max_abs_u,
                100.0 * m.saturated_fraction,
                m.theta_hat_final
            );
            if let Some(k) = spec.input_scale {
                text.push_str(&format!(
                    "note: u is in the spec's input unit, {k:e} times the actuator's ([controller] input_scale): the actuator gets u/{k:e}, here max |u|/{k:e} = {:.4}\n",
                    m.max_abs_u / k
                ));
            }
            if report.trace_every > 1 {
                text.push_str(&format!(
                    "{} samples: trace.csv and the figures keep one in {} (the metrics are over all)\n",
                    report.samples, report.trace_every
                ));
            }
            for f in &report.files {
                text.push_str(&format!("wrote {}\n", f.display()));
            }
            for w in &report.warnings {
                text.push_str(&format!("warning: {w}\n"));
            }
            match emit(&text) {
                Ok(()) => ExitCode::SUCCESS,
                Err(code) => code,
            }
        }
        Err(e) => {
            report!("error: {spec_path}: {e}");
            ExitCode::from(1)
        }
    }
}
