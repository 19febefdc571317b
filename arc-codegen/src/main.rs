//! The `arc` command-line tool.
//!
//! ```text
//! arc check SPEC            validate a spec and print the report (exit 1 on errors;
//!                           --strict also fails when Theorem 1's condition fails)
//! arc eval SPEC STATE       evaluate the algebraic law at the state(s) in STATE
//!                           (a JSON object or JSON Lines; `-` reads standard input)
//! arc sim SPEC [options]    closed-loop simulation against the plant of the class
//! arc gen --lang rust|c SPEC --out DIR   generate the controller's code
//! ```

use std::io::{Read, Write};
use std::path::Path;
use std::process::ExitCode;

use arc_codegen::assist::envelope::{EnvelopeSpec, StepMove};
use arc_codegen::assist::run::RunSettings;
use arc_codegen::assist::verdict::CheckPlan;
use arc_codegen::assist::{self, AssistOptions};
use arc_codegen::excite::Excitation;
use arc_codegen::gen_cmd::{self, GenOptions, Lang};
use arc_codegen::identify::{self, data::Data, Hold, IdentifyOptions};
use arc_codegen::sim_cmd::{self, PlantChoice, ReferenceChoice, SimOptions};
use arc_codegen::spec::{ParseOptions, Spec};
use arc_codegen::trace::TuningInputs;
use arc_codegen::{check, eval_io};

/// `eprintln!` that cannot panic (a closed standard error is ignored).
macro_rules! report {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// Write `text` to standard output: a closed pipe ends the program quietly
/// (the reader has seen enough), any other write error is reported.
fn emit(text: &str) -> Result<(), ExitCode> {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ExitCode::SUCCESS),
        Err(e) => {
            report!("error: cannot write the output: {e}");
            Err(ExitCode::from(1))
        }
    }
}

const USAGE: &str = "usage:
  arc check SPEC [--strict]   validate SPEC and print dimensions, θ table, observer and Theorem 1 condition
      [--sample-time TS [--delta-bar D] [--duration S (2)] [--quantum Q (0)]
       [--step H (the sine's amplitude; 0: none)] [--step-time S (a quarter period)]
       [--suggest OUT.toml]
       [reference options as for arc sim]]
                              with TS: Theorem 1's bounds (57) for |Δ̄_1| ≤ D and the sampled-loop
                              check: the one-sample map linearised at the initial state, along
                              perfect tracking of the reference and of a step of H, and along the
                              nominal closed-loop runs (--strict: a failed check is an error);
                              --suggest writes the spec with synthesised gains to OUT.toml
  arc eval SPEC STATE         evaluate the control law at STATE (one JSON object or JSON Lines; '-' = stdin)
  arc sim SPEC [options] [--strict]
                              simulate SPEC's controller against its plant (true θ from
                              [simulation] theta_true or --theta-true) and write metrics.json,
                              trace.csv and SVG figures
      --reference sine|p2p    (default sine)      --duration S (10)     --eval-from S (2)
      --amplitude A (0.05)    --frequency HZ (1)  --fade S (0.5)
      --distance D (0.4)      --v-max V (1)       --a-max A (12)        --jerk J (600)   --dwell S (0.5)
      --sample-time TS        --substeps N (10)   --quantum Q (0)       --theta-true a,b,...
      --out DIR (target/arc_sim)
      --plant class|motor     the class plant with θ_true (default) or the realistic linear motor
      --excite chirp|prbs     add an excitation to u: --excite-amplitude A (1) --excite-f0 HZ (1)
                              --excite-f1 HZ (50; PRBS bit time 1/(2·f1))
      --record FILE.csv       write t,u,y (applied u, measured y) of every sample for arc identify
  arc identify SPEC DATA.csv  least-squares θ from a recorded run (columns t,u,y) through the
                              controller's K-filters; prints θ̂, σ and a TOML [adaptation] fragment
      --skip S (10 observer time constants)
      --hold linear|linear:M|zoh  y between samples: linear in M sub-steps (4), or held as the controller does
      --sigmas K (5)  --margin F (0.25): bounds θ̂ ± max(Kσ, F|θ̂|, F·max|θ̂ of its group|)
      --out FILE.toml         also write the fragment there
  arc gen --lang rust|c SPEC --out DIR [--sample-time TS] [--name NAME] [--tuning baked|runtime] [--strict]
                              generate the controller as a no_std Rust module (NAME.rs) or
                              C99 (NAME.h, NAME.c); TS defaults to [controller] sample_time,
                              NAME to the spec file's stem; --tuning runtime (Rust) makes the
                              gains and bounds a run-time `Tuning` (default: baked in)
  --strict (check, gen, sim)  Theorem 1's gain condition failing is an error, not a warning
  arc help                    this text";

/// The reference flags shared by `arc sim` and `arc check --sample-time`.
struct ReferenceFlags {
    p2p: bool,
    amp: f64,
    freq: f64,
    fade: f64,
    dist: f64,
    vmax: f64,
    amax: f64,
    jerk: f64,
    dwell: f64,
}

impl Default for ReferenceFlags {
    fn default() -> Self {
        Self {
            p2p: false,
            amp: 0.05,
            freq: 1.0,
            fade: 0.5,
            dist: 0.4,
            vmax: 1.0,
            amax: 12.0,
            jerk: 600.0,
            dwell: 0.5,
        }
    }
}

fn number(flag: &str, v: &str) -> Result<f64, String> {
    v.parse::<f64>()
        .ok()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("{flag}: `{v}` is not a finite number"))
}

impl ReferenceFlags {
    /// Take `flag` if it is a reference flag (`Ok(false)` otherwise).
    fn take(&mut self, flag: &str, value: &str) -> Result<bool, String> {
        let num = |v: &str| number(flag, v);
        match flag {
            "--reference" => match value {
                "sine" => self.p2p = false,
                "p2p" => self.p2p = true,
                other => return Err(format!("--reference: `{other}` is not sine or p2p")),
            },
            "--amplitude" => self.amp = num(value)?,
            "--frequency" => self.freq = num(value)?,
            "--fade" => self.fade = num(value)?,
            "--distance" => self.dist = num(value)?,
            "--v-max" => self.vmax = num(value)?,
            "--a-max" => self.amax = num(value)?,
            "--jerk" => self.jerk = num(value)?,
            "--dwell" => self.dwell = num(value)?,
            _ => return Ok(false),
        }
        Ok(true)
    }

    fn choice(&self) -> ReferenceChoice {
        if self.p2p {
            ReferenceChoice::PointToPoint {
                distance: self.dist,
                v_max: self.vmax,
                a_max: self.amax,
                jerk: self.jerk,
                dwell: self.dwell,
            }
        } else {
            ReferenceChoice::Sine {
                amplitude: self.amp,
                frequency: self.freq,
                fade: self.fade,
            }
        }
    }
}

fn load(path: &str) -> Result<Spec, ExitCode> {
    Spec::from_path(Path::new(path)).map_err(|e| {
        report!("error: {e}");
        ExitCode::from(1)
    })
}

/// `arc gen` and `arc sim`: with `--strict` a failing Theorem 1 condition is
/// an error at the spec's `c_phi` entry; without it, a warning.
fn load_gated(path: &str, strict: bool) -> Result<Spec, ExitCode> {
    let options = ParseOptions {
        strict_theorem1: strict,
        ..ParseOptions::default()
    };
    let spec = Spec::from_path_with(Path::new(path), options).map_err(|e| {
        report!("error: {e}");
        ExitCode::from(1)
    })?;
    if !check::report(&spec).theorem1_holds {
        report!("warning: {path}: Theorem 1's gain condition fails (see `arc check`): the guarantees of Theorem 1 do not apply; --strict makes this an error");
    }
    Ok(spec)
}

/// `args` without `--strict`, and whether it was there.
fn take_strict(args: &[String]) -> (Vec<String>, bool) {
    let strict = args.iter().any(|a| a == "--strict");
    (
        args.iter().filter(|a| *a != "--strict").cloned().collect(),
        strict,
    )
}

fn cmd_check(args: &[String]) -> ExitCode {
    let strict = args.iter().any(|a| a == "--strict");
    let rest: Vec<String> = args.iter().filter(|a| *a != "--strict").cloned().collect();
    let Some(file) = rest.first().filter(|a| !a.starts_with("--")) else {
        report!("error: arc check takes a SPEC first\n{USAGE}");
        return ExitCode::from(2);
    };
    let pairs = match flag_pairs(&rest[1..]) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let mut refs = ReferenceFlags::default();
    let (mut ts, mut delta_bar, mut duration, mut quantum) = (None, 0.0, 2.0, 0.0);
    let (mut step, mut step_time, mut suggest) = (None, None, None);
    for (flag, value) in &pairs {
        let r: Result<(), String> = (|| {
            if refs.take(flag, value)? {
                return Ok(());
            }
            match flag.as_str() {
                "--sample-time" => ts = Some(number(flag, value)?),
                "--delta-bar" => delta_bar = number(flag, value)?,
                "--duration" => duration = number(flag, value)?,
                "--quantum" => quantum = number(flag, value)?,
                "--step" => step = Some(number(flag, value)?),
                "--step-time" => step_time = Some(number(flag, value)?),
                "--suggest" => suggest = Some(value.clone()),
                other => return Err(format!("unknown option {other}")),
            }
            Ok(())
        })();
        if let Err(e) = r {
            report!("error: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    }
    if delta_bar < 0.0 {
        report!("error: --delta-bar: {delta_bar} must be ≥ 0");
        return ExitCode::from(2);
    }
    if let Some(t) = ts.filter(|t| *t <= 0.0) {
        report!("error: --sample-time: {t} must be > 0");
        return ExitCode::from(2);
    }
    if duration.is_nan() || duration <= 0.0 {
        report!("error: --duration: {duration} must be > 0 s");
        return ExitCode::from(2);
    }
    if suggest.is_some() && ts.is_none() {
        report!(
            "error: --suggest needs --sample-time (the gains are synthesised for one sample time)"
        );
        return ExitCode::from(2);
    }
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
    let Some(sample_time) = ts else {
        return ExitCode::SUCCESS;
    };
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
                let e = e.replacen("controller.sample_time", "--sample-time", 1);
                report!("error: {file}: gain synthesis: {e}");
                return ExitCode::from(1);
            }
        }
    } else if !passes && strict {
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}

fn cmd_eval(args: &[String]) -> ExitCode {
    let [spec_path, state_path] = args else {
        report!("error: arc eval takes SPEC and STATE\n{USAGE}");
        return ExitCode::from(2);
    };
    let spec = match load(spec_path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let input: Box<dyn Read> = if state_path == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        match std::fs::File::open(state_path) {
            Ok(f) => Box::new(f),
            Err(e) => {
                report!("error: cannot read {state_path}: {e}");
                return ExitCode::from(1);
            }
        }
    };
    // One state in, one line out: each output is written as soon as it is
    // computed and flushed whenever the input would block.
    let out = std::cell::RefCell::new(std::io::BufWriter::new(std::io::stdout().lock()));
    let result = eval_io::eval_stream(
        &spec,
        input,
        |o| {
            let mut w = out.borrow_mut();
            serde_json::to_writer(&mut *w, o).map_err(std::io::Error::from)?;
            w.write_all(b"\n")
        },
        || {
            let _ = out.borrow_mut().flush();
        },
    );
    let flushed = out.borrow_mut().flush();
    match (result, flushed) {
        (Err(eval_io::StreamError::Sink(e)), _) | (Ok(_), Err(e))
            if e.kind() == std::io::ErrorKind::BrokenPipe =>
        {
            ExitCode::SUCCESS
        }
        (Err(eval_io::StreamError::Sink(e)), _) | (Ok(_), Err(e)) => {
            report!("error: cannot write the output: {e}");
            ExitCode::from(1)
        }
        (Err(e), _) => {
            let from = if state_path == "-" {
                "standard input"
            } else {
                state_path
            };
            report!("error: {from}: {e}");
            ExitCode::from(1)
        }
        (Ok(_), Ok(())) => ExitCode::SUCCESS,
    }
}

/// `--flag value` or `--flag=value` pairs.
fn flag_pairs(args: &[String]) -> Result<Vec<(String, String)>, ExitCode> {
    let mut pairs = Vec::new();
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        if let Some((flag, value)) = arg.split_once('=') {
            pairs.push((flag.to_string(), value.to_string()));
        } else if let Some(value) = it.next() {
            pairs.push((arg.clone(), value.clone()));
        } else {
            report!("error: {arg} needs a value\n{USAGE}");
            return Err(ExitCode::from(2));
        }
    }
    Ok(pairs)
}

fn cmd_gen(args: &[String]) -> ExitCode {
    let (args, strict) = take_strict(args);
    // The SPEC is the one argument that is neither a flag nor a flag's value.
    let mut rest = Vec::new();
    let mut spec_path = None;
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        if arg.starts_with("--") {
            rest.push(arg.clone());
            if !arg.contains('=') {
                if let Some(v) = it.next() {
                    rest.push(v.clone());
                }
            }
        } else if spec_path.is_none() {
            spec_path = Some(arg.clone());
        } else {
            report!("error: arc gen takes one SPEC (got `{arg}` too)\n{USAGE}");
            return ExitCode::from(2);
        }
    }
    let Some(spec_path) = spec_path else {
        report!("error: arc gen needs a SPEC\n{USAGE}");
        return ExitCode::from(2);
    };
    let pairs = match flag_pairs(&rest) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let mut lang = None;
    let mut o = GenOptions {
        lang: Lang::C,
        sample_time: None,
        name: None,
        out: "".into(),
        tuning: TuningInputs::Baked,
    };
    let mut out = None;
    for (flag, value) in &pairs {
        match flag.as_str() {
            "--lang" => {
                lang = match value.as_str() {
                    "rust" => Some(Lang::Rust),
                    "c" => Some(Lang::C),
                    other => {
                        report!("error: --lang: `{other}` is not rust or c");
                        return ExitCode::from(2);
                    }
                }
            }
            "--sample-time" => match number(flag, value) {
                Ok(v) if v > 0.0 => o.sample_time = Some(v),
                Ok(v) => {
                    report!("error: --sample-time: {v} must be > 0");
                    return ExitCode::from(2);
                }
                Err(e) => {
                    report!("error: {e}");
                    return ExitCode::from(2);
                }
            },
            "--name" => o.name = Some(value.clone()),
            "--tuning" => {
                o.tuning = match value.as_str() {
                    "baked" => TuningInputs::Baked,
                    "runtime" => TuningInputs::Runtime,
                    other => {
                        report!("error: --tuning: `{other}` is not baked or runtime");
                        return ExitCode::from(2);
                    }
                }
            }
            "--out" => out = Some(value.clone()),
            other => {
                report!("error: unknown option {other}\n{USAGE}");
                return ExitCode::from(2);
            }
        }
    }
    let (Some(lang), Some(out)) = (lang, out) else {
        report!("error: arc gen needs --lang rust|c and --out DIR\n{USAGE}");
        return ExitCode::from(2);
    };
    o.lang = lang;
    o.out = out.into();
    let spec = match load_gated(&spec_path, strict) {
        Ok(s) => s,
        Err(code) => return code,
    };
    match gen_cmd::run(&spec, Path::new(&spec_path), &o) {
        Ok(files) => {
            let text: String = files
                .iter()
                .map(|f| format!("wrote {}\n", f.display()))
                .collect();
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

fn cmd_sim(args: &[String]) -> ExitCode {
    let (args, strict) = take_strict(args);
    let Some(spec_path) = args.first().filter(|a| !a.starts_with("--")) else {
        report!("error: arc sim takes a SPEC first\n{USAGE}");
        return ExitCode::from(2);
    };
    let spec = match load_gated(spec_path, strict) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let mut o = SimOptions::default();
    let mut refs = ReferenceFlags::default();
    let (mut excite, mut ex_amp, mut ex_f0, mut ex_f1) = (None::<String>, 1.0, 1.0, 50.0);
    let pairs = match flag_pairs(&args[1..]) {
        Ok(p) => p,
        Err(code) => return code,
    };
    for (flag, value) in &pairs {
        let num = |v: &str| number(flag, v);
        let r: Result<(), String> = (|| {
            if refs.take(flag, value)? {
                return Ok(());
            }
            match flag.as_str() {
                "--duration" => o.duration = num(value)?,
                "--eval-from" => o.eval_from = num(value)?,
                "--sample-time" => o.sample_time = Some(num(value)?),
                "--substeps" => {
                    o.substeps = value
                        .parse()
                        .ok()
                        .filter(|&m| m >= 1)
                        .ok_or_else(|| format!("--substeps: `{value}` is not a count ≥ 1"))?
                }
                "--quantum" => o.quantum = num(value)?,
                "--theta-true" => {
                    o.theta_true = Some(
                        value
                            .split(',')
                            .map(|v| num(v.trim()))
                            .collect::<Result<Vec<_>, _>>()?,
                    )
                }
                "--out" => o.out = value.into(),
                "--plant" => {
                    o.plant = match value.as_str() {
                        "class" => PlantChoice::Class,
                        "motor" => PlantChoice::Motor,
                        other => return Err(format!("--plant: `{other}` is not class or motor")),
                    }
                }
                "--excite" => match value.as_str() {
                    "chirp" | "prbs" => excite = Some(value.clone()),
                    other => return Err(format!("--excite: `{other}` is not chirp or prbs")),
                },
                "--excite-amplitude" => ex_amp = num(value)?,
                "--excite-f0" => ex_f0 = num(value)?,
                "--excite-f1" => ex_f1 = num(value)?,
                "--record" => o.record = Some(value.into()),
                other => return Err(format!("unknown option {other}")),
            }
            Ok(())
        })();
        if let Err(e) = r {
            report!("error: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    }
    if !(ex_amp >= 0.0 && ex_f0 >= 0.0 && ex_f1 > 0.0) {
        report!("error: --excite-amplitude and --excite-f0 must be ≥ 0 and --excite-f1 > 0");
        return ExitCode::from(2);
    }
    o.excite = excite.map(|kind| {
        if kind == "prbs" {
            Excitation::Prbs {
                amplitude: ex_amp,
                bit_time: 0.5 / ex_f1,
            }
        } else {
            Excitation::Chirp {
                amplitude: ex_amp,
                f0: ex_f0,
                f1: ex_f1,
                duration: o.duration,
            }
        }
    });
    o.reference = refs.choice();
    o.progress = true;
    match sim_cmd::run(&spec, &o) {
        Ok(report) => {
            let m = &report.metrics;
            let unit = spec.output_unit();
            let mut text = format!(
                "max |e| = {:.6e} {unit}, RMS e = {:.6e} {unit} over [{}, {}] s; max |u| = {:.4}; saturated {:.1}%\nfinal θ̂ = {:?}\n",
                m.max_error,
                m.rms_error,
                m.eval_window.0,
                m.eval_window.1,
                m.max_abs_u,
                100.0 * m.saturated_fraction,
                m.theta_hat_final
            );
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

fn cmd_identify(args: &[String]) -> ExitCode {
    let (Some(spec_path), Some(data_path)) = (
        args.first().filter(|a| !a.starts_with("--")),
        args.get(1).filter(|a| !a.starts_with("--")),
    ) else {
        report!("error: arc identify takes SPEC and DATA.csv\n{USAGE}");
        return ExitCode::from(2);
    };
    let pairs = match flag_pairs(&args[2..]) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let mut o = IdentifyOptions::default();
    let mut out = None;
    for (flag, value) in &pairs {
        let r: Result<(), String> = (|| {
            match flag.as_str() {
                "--skip" => o.skip = Some(number(flag, value)?),
                "--sigmas" => o.sigmas = number(flag, value)?,
                "--margin" => o.margin = number(flag, value)?,
                "--hold" => {
                    o.hold = match value.as_str() {
                        "zoh" => Hold::Zoh,
                        "linear" => Hold::Linear { substeps: 4 },
                        other => match other.strip_prefix("linear:").map(str::parse::<usize>) {
                            Some(Ok(m)) if m >= 1 => Hold::Linear { substeps: m },
                            _ => {
                                return Err(format!(
                                    "--hold: `{other}` is not zoh, linear or linear:M (M ≥ 1)"
                                ))
                            }
                        },
                    }
                }
                "--out" => out = Some(value.clone()),
                other => return Err(format!("unknown option {other}")),
            }
            Ok(())
        })();
        if let Err(e) = r {
            report!("error: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    }
    let spec = match load(spec_path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let t0 = std::time::Instant::now();
    let file = match std::fs::File::open(data_path) {
        Ok(f) => f,
        Err(e) => {
            report!("error: cannot read {data_path}: {e}");
            return ExitCode::from(1);
        }
    };
    let data = match Data::read(std::io::BufReader::new(file)) {
        Ok(d) => d,
        Err(e) => {
            report!("error: {data_path}: {e}");
            return ExitCode::from(1);
        }
    };
    let t_parse = t0.elapsed().as_secs_f64();
    let id = match identify::identify(&spec, &data, &o) {
        Ok(id) => id,
        Err(e) => {
            report!("error: {data_path}: {e}");
            return ExitCode::from(1);
        }
    };
    let t_all = t0.elapsed().as_secs_f64();
    let mut text = identify::report_text(&spec, &id);
    text.push_str(&format!(
        "# time: read+parse {:.3} s, filters+QR {:.3} s\n",
        t_parse,
        t_all - t_parse
    ));
    if let Some(path) = &out {
        if path.is_empty() {
            report!("error: --out: the file name is an empty path");
            return ExitCode::from(2);
        }
        if let Err(e) = std::fs::write(path, identify::toml_fragment(&spec, &id)) {
            report!("error: cannot write {path}: {e}");
            return ExitCode::from(1);
        }
        text.push_str(&format!("wrote {path}\n"));
    }
    match emit(&text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("check") => cmd_check(&args[1..]),
        Some("eval") => cmd_eval(&args[1..]),
        Some("sim") => cmd_sim(&args[1..]),
        Some("identify") => cmd_identify(&args[1..]),
        Some("gen") => cmd_gen(&args[1..]),
        Some("help" | "--help" | "-h") => match emit(&format!("{USAGE}\n")) {
            Ok(()) => ExitCode::SUCCESS,
            Err(code) => code,
        },
        Some(other) => {
            report!("error: unknown command `{other}`\n{USAGE}");
            ExitCode::from(2)
        }
        None => {
            report!("{USAGE}");
            ExitCode::from(2)
        }
    }
}
