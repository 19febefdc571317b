//! `arc eval`, `arc gen` and `arc identify`.

use std::io::{Read, Write};
use std::path::Path;
use std::process::ExitCode;

use arc_cli::eval_io;
use arc_cli::gen_cmd::{self, GenOptions, Lang};
use arc_cli::identify::{self, data::Data, Hold, IdentifyOptions};
use arc_codegen::trace::TuningInputs;

use crate::args::{EvalArgs, GenArgs, IdentifyArgs, LangKind, TuningKind};
use crate::{emit, load, load_gated, report};

/// Run `arc eval`.
pub fn eval(a: &EvalArgs) -> ExitCode {
    let (spec_path, state_path) = (&a.spec, &a.state);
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

/// Run `arc gen`.
pub fn gen(a: &GenArgs) -> ExitCode {
    let spec_path = a.spec.as_str();
    let o = GenOptions {
        lang: match a.lang {
            LangKind::Rust => Lang::Rust,
            LangKind::C => Lang::C,
        },
        sample_time: a.sample_time,
        name: a.name.clone(),
        out: a.out.clone().into(),
        tuning: match a.tuning {
            TuningKind::Baked => TuningInputs::Baked,
            TuningKind::Runtime => TuningInputs::Runtime,
        },
    };
    let spec = match load_gated(spec_path, a.strict) {
        Ok(s) => s,
        Err(code) => return code,
    };
    if spec.estimator.is_some() {
        report!(
            "note: {spec_path}: the [estimator] table is not generated: the generated controller runs the direct adaptation only (the estimator runs with arc sim and arc_core::Controller::with_estimator)"
        );
    }
    if let Some(k) = spec.input_scale {
        report!(
            "note: {spec_path}: input_scale = {k}: the generated controller's u is in the spec's unit, {k} times the actuator's; drive the actuator with u / {k} (the header comment says so too)"
        );
    }
    match gen_cmd::run(&spec, Path::new(spec_path), &o) {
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

/// Run `arc identify`.
pub fn identify(a: &IdentifyArgs) -> ExitCode {
    let (spec_path, data_path) = (a.spec.as_str(), a.data.as_str());
    let hold = match a.hold.as_str() {
        "zoh" => Hold::Zoh,
        "linear" => Hold::Linear { substeps: 4 },
        other => match other.strip_prefix("linear:").map(str::parse::<usize>) {
            Some(Ok(m)) if m >= 1 => Hold::Linear { substeps: m },
            _ => {
                report!("error: --hold: `{other}` is not zoh, linear or linear:M (M ≥ 1)");
                return ExitCode::from(2);
            }
        },
    };
    let o = IdentifyOptions {
        skip: a.skip,
        sigmas: a.sigmas,
        margin: a.margin,
        hold,
    };
    let out = a.out.clone();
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
