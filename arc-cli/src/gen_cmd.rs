//! `arc gen --lang rust|c SPEC [--sample-time TS] [--name NAME] [--tuning baked|runtime] --out DIR`:
//! trace the spec's law and write `NAME.rs`, or `NAME.h` + `NAME.c`. The
//! tuning is baked in unless `--tuning runtime` (Rust only) makes the gains
//! and bounds a `Tuning` value of the module.

use std::path::{Path, PathBuf};

use arc_codegen::emit::rust::UnparsableRust;
use arc_codegen::emit::{c, rust, GenError, Model};
use arc_codegen::spec::Spec;
use arc_codegen::trace::TuningInputs;

use crate::file_error::{create_dir, write_error, FileError};

/// The target language.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lang {
    /// A `no_std` Rust module.
    Rust,
    /// C99 header and source.
    C,
}

/// Options of `arc gen`.
#[derive(Clone, Debug, PartialEq)]
pub struct GenOptions {
    /// Target language.
    pub lang: Lang,
    /// Sample time (s); default the spec's `controller.sample_time`.
    pub sample_time: Option<f64>,
    /// Name; default the spec file's stem.
    pub name: Option<String>,
    /// Output directory.
    pub out: PathBuf,
    /// Baked gains, or runtime gains (Rust only).
    pub tuning: TuningInputs,
}

/// Why `arc gen` failed; the messages are the tool's `error:` lines.
#[derive(Debug, thiserror::Error)]
pub enum GenCmdError {
    /// `--out` is an empty path.
    #[error("--out: the output directory is an empty path")]
    EmptyOut,
    /// Neither `--sample-time` nor the spec's `[controller] sample_time`.
    #[error("no sample time: give --sample-time TS or [controller] sample_time in the spec")]
    NoSampleTime,
    /// `--tuning runtime` with `--lang c`.
    #[error("--tuning runtime is for --lang rust: the C API (NAME_eval(in, out), NAME_step) has the tuning baked in")]
    RuntimeTuningInC,
    /// The name taken from the spec file's stem is not usable.
    #[error("{source} (the spec file's name {stem:?} is not usable: give --name)")]
    StemName {
        /// The stem, as made into a name.
        stem: String,
        /// Why it is not usable.
        source: GenError,
    },
    /// The model was refused at the sample time given by `--sample-time`
    /// (named as the flag).
    #[error("{}", .0.to_string().replacen("controller.sample_time", "--sample-time", 1))]
    FlagSampleTime(GenError),
    /// The model was refused.
    #[error(transparent)]
    Model(GenError),
    /// The emitted Rust did not parse (an internal error).
    #[error(transparent)]
    Emit(#[from] UnparsableRust),
    /// A directory or file could not be created or written.
    #[error(transparent)]
    File(#[from] FileError),
}

/// The model `arc gen` prints for `spec` (read from `path`).
pub fn model(spec: &Spec, path: &Path, opts: &GenOptions) -> Result<Model, GenCmdError> {
    let name = match &opts.name {
        Some(n) => n.clone(),
        None => path
            .file_stem()
            .map(|s| s.to_string_lossy().replace(['-', '.', ' '], "_"))
            .unwrap_or_else(|| "controller".into()),
    };
    let ts = opts
        .sample_time
        .or(spec.sample_time)
        .ok_or(GenCmdError::NoSampleTime)?;
    if opts.lang == Lang::C && opts.tuning == TuningInputs::Runtime {
        return Err(GenCmdError::RuntimeTuningInC);
    }
    let mut origin = format!("From {} at sample time {ts:e} s.", path.display());
    if spec.estimator.is_some() {
        origin += " The spec's [estimator] is not part of this controller: it runs the direct adaptation only.";
    }
    if let Some(k) = spec.input_scale {
        origin += &format!(" Its input u is in the spec's unit, input_scale = {k:e} times the actuator's: drive the actuator with u / {k:e}.");
    }
    Model::new_with(
        &name,
        &spec.design,
        &spec.basis,
        ts,
        spec.u_max,
        &origin,
        opts.tuning,
    )
    .map(|m| m.with_output_hold(spec.output_hold))
    .and_then(|m| match spec.governor {
        Some(bandwidth) => m.with_governor(bandwidth),
        None => Ok(m),
    })
    .map_err(|e| match e {
        GenError::Name(_) if opts.name.is_none() => GenCmdError::StemName {
            stem: name.clone(),
            source: e,
        },
        // A sample time from the flag is named as the flag.
        GenError::Design(_) if opts.sample_time.is_some() => GenCmdError::FlagSampleTime(e),
        e => GenCmdError::Model(e),
    })
}

/// Generate and write the files; returns their paths.
pub fn run(spec: &Spec, path: &Path, opts: &GenOptions) -> Result<Vec<PathBuf>, GenCmdError> {
    if opts.out.as_os_str().is_empty() {
        return Err(GenCmdError::EmptyOut);
    }
    let m = model(spec, path, opts)?;
    create_dir(&opts.out)?;
    let files: Vec<(PathBuf, String)> = match opts.lang {
        Lang::Rust => vec![(opts.out.join(format!("{}.rs", m.name)), rust::emit(&m)?)],
        Lang::C => {
            let src = c::emit(&m);
            vec![
                (opts.out.join(format!("{}.h", m.name)), src.header),
                (opts.out.join(format!("{}.c", m.name)), src.source),
            ]
        }
    };
    for (p, text) in &files {
        std::fs::write(p, text).map_err(write_error(p))?;
    }
    Ok(files.into_iter().map(|(p, _)| p).collect())
}
