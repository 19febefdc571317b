//! `arc check SPEC [--sample-time TS [--suggest OUT.toml]]`: the spec's
//! report, Theorem 1's bounds and the sampled-loop check, and the gain
//! synthesis.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use arc_cli::assist::envelope::{EnvelopeSpec, StepMove};
use arc_cli::assist::run::RunSettings;
use arc_cli::assist::verdict::CheckPlan;
use arc_cli::assist::{self, AssistOptions};
use arc_cli::check;
use arc_cli::sim_cmd::ReferenceChoice;
use arc_codegen::spec::{ParseOptions, Spec};

use crate::args::CheckArgs;
use crate::{emit, report};

/// Run `arc check`.
pub fn run(a: &CheckArgs) -> ExitCode {
    let file = a.spec.as_str();
    let strict = a.strict;
    let (ts, delta_bar, duration, quantum) = (a.sample_time, a.delta_bar, a.duration, a.quantum);
    let (step, step_time, suggest) = (a.step, a.step_time, a.suggest.clone());
    let refs = &a.reference;
    // --suggest replaces every gain: it may start from gains whose law
    // overflows f64 (which every other command refuses).
    let options = ParseOptions {
        allow_overflowing_gains: suggest.is_some(),
        ..ParseOptions::default()
    };
    let spec = match Spec::from_path_with(Path::new(file), options) {
        Ok(s) => s,
        Err(e) => {
            report!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let report = check::report(&spec);
    if let Err(code) = emit(&report.text) {
        return code;
    }
    if !report.theorem1_holds {
        if strict {
            let why = spec
                .design
                .require_theorem1()
                .err()
                .map_or(String::new(), |e| format!(": {e}"));
            report!("error: Theorem 1's gain condition fails (--strict){why}");
            return ExitCode::from(1);
        }
        report!(
            "warning: Theorem 1's gain condition fails: the guarantees of Theorem 1 do not apply"
        );
    }
    if !report.minimum_phase_holds {
        if strict {
            report!("error: the plant is not minimum phase (--strict): B(s) has a zero in the closed right half plane (see the report above)");
            return ExitCode::from(1);
        }
        report!("warning: the plant is not minimum phase (B(s) has a zero in the closed right half plane): the guarantees of Theorem 1 do not apply");
    }
    let Some(sample_time) = ts else {
        return ExitCode::SUCCESS;
    };
    // The estimator's rules that read the sample time (T_f > T_s, T_s σ ≤ 1)
    // at the one the check runs at: `arc sim` would refuse it there.
    if let Some(e) = &spec.estimator {
        if let Err(err) = arc_core::estimator::Estimator::new(&spec.design, sample_time, &e.spec())
        {
            report!("error: {file}: at --sample-time {sample_time}: {err}");
            return ExitCode::from(1);
        }
    }
    let reference = refs.choice();
    // Default: with a sine, a step of its amplitude rising in a quarter
    // period (as steep as the sine); the moves of p2p are steps already.
    let (step_size, default_rise) = match reference {
        ReferenceChoice::Sine {
            amplitude,
            frequency,
            ..
        } => (
            step.unwrap_or(amplitude),
            if frequency > 0.0 {
                0.25 / frequency
            } else {
                0.25
            },
        ),
        ReferenceChoice::PointToPoint { .. } => (step.unwrap_or(0.0), 0.05),
    };
    let step_time = step_time.unwrap_or(default_rise);
    let o = AssistOptions {
        plan: CheckPlan {
            envelope: EnvelopeSpec {
                reference,
                duration,
                step: (step_size != 0.0).then_some(StepMove {
                    size: step_size,
                    rise: step_time,
                }),
            },
            run: RunSettings {
                sample_time,
                quantum,
                substeps: 10,
                every: 10,
            },
            closed_loop: true,
            screen: false,
        },
        delta_bar,
    };
    // The default step is ours, not the user's: when --suggest could track
    // the reference but not that step within u_max, go on without it.
    let mut o = o;
    if suggest.is_some()
        && step.is_none()
        && a.step_time.is_none()
        && o.plan.envelope.step.is_some()
    {
        // Only the step is beyond the limit: the step run alone is over it.
        if let Ok([(name, need)]) = assist::beyond_the_limit(&spec, &o.plan).as_deref() {
            if name == "step" {
                let limit = spec.u_max.unwrap_or(f64::INFINITY);
                report!("note: the envelope's default step (the sine's amplitude, rising in {step_time:e} s) needs |u| up to {need:.4e}, beyond u_max = {limit:e}; the check and the synthesis go on with the sine alone (give --step H and --step-time S to include a step you need)");
                o.plan.envelope.step = None;
            }
        }
    }
    let assistant = match assist::Assistant::new(&spec, &o) {
        Ok(a) => a,
        Err(e) => {
            report!("error: {file}: {e}");
            return ExitCode::from(1);
        }
    };
    let passes = match assistant.check() {
        Ok(a) => {
            if let Err(code) = emit(&format!("\n{}", a.text)) {
                return code;
            }
            a.verdict.passes()
        }
        Err(e) => {
            report!("error: {file}: {e}");
            return ExitCode::from(1);
        }
    };
    if !passes {
        report!("warning: the sampled-loop check does not pass at T_s = {sample_time} s (see the scans marked FAIL or MARGINAL)");
    }
    if let Some(out) = &suggest {
        let src = match std::fs::read_to_string(file) {
            Ok(s) => s,
            Err(e) => {
                report!("error: {file}: {e}");
                return ExitCode::from(1);
            }
        };
        match assistant.suggest(&src) {
            Ok(r) => {
                if let Err(code) = emit(&format!("\n{}", r.text)) {
                    return code;
                }
                match &r.toml {
                    Some(text) => {
                        if let Err(e) = std::fs::write(out, text) {
                            report!("error: {out}: {e}");
                            return ExitCode::from(1);
                        }
                        if !r.synthesis.passes {
                            report!("error: no synthesised gain set passes the check at T_s = {sample_time} s; the closest was written to {out} with a warning at its top (a starting point, not a working controller)");
                            return ExitCode::from(1);
                        }
                        report!("wrote {out}");
                    }
                    None => {
                        report!("error: no synthesised gain set passes the check at T_s = {sample_time} s; {out} not written");
                        return ExitCode::from(1);
                    }
                }
            }
            Err(e) => {
                // The sample time here is the flag's, not the spec's.
                let e = e
                    .to_string()
                    .replacen("controller.sample_time", "--sample-time", 1);
                report!("error: {file}: gain synthesis: {e}");
                return ExitCode::from(1);
            }
        }
    } else if !passes && strict {
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}
