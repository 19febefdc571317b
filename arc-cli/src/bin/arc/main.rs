//! The `arc` command-line tool: `arc --help`, `arc <command> --help`.
//!
//! ```text
//! arc check SPEC [--sample-time TS [--suggest OUT.toml]]   validate, check, synthesise
//! arc eval SPEC STATE                                      the law at given states
//! arc sim SPEC [options]                                   closed-loop simulation
//! arc identify SPEC DATA.csv                               least-squares θ
//! arc gen SPEC --lang rust|c --out DIR                     the controller's code
//! ```
//!
//! The command line is declared in [`args`] (clap); each command is a
//! function of its parsed arguments that reports on standard output and
//! standard error and returns the exit status.

mod args;
mod check;
mod sim;
mod tools;

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use arc_cli::check as spec_check;
use arc_cli::sim_cmd::ReferenceChoice;
use arc_codegen::spec::{ParseOptions, Spec};
use clap::Parser;

use args::{Cli, Command, ReferenceArgs, ReferenceKind};

/// `eprintln!` that cannot panic (a closed standard error is ignored).
macro_rules! report {
    ($($arg:tt)*) => {{
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
pub(crate) use report;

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

/// The spec at `path`, or the reported error.
fn load(path: &str) -> Result<Spec, ExitCode> {
    Spec::from_path(Path::new(path)).map_err(|e| {
        report!("error: {e}");
        ExitCode::from(1)
    })
}

/// `arc gen` and `arc sim`: with `--strict` a failing Theorem 1 condition is
/// an error at the spec's `c_phi` entry and a plant that is not minimum phase
/// at θ_init or `theta_true` an error; without it, warnings.
fn load_gated(path: &str, strict: bool) -> Result<Spec, ExitCode> {
    let options = ParseOptions {
        strict_theorem1: strict,
        ..ParseOptions::default()
    };
    let spec = Spec::from_path_with(Path::new(path), options).map_err(|e| {
        report!("error: {e}");
        ExitCode::from(1)
    })?;
    let check = spec_check::report(&spec);
    if !check.theorem1_holds {
        report!("warning: {path}: Theorem 1's gain condition fails (see `arc check`): the guarantees of Theorem 1 do not apply; --strict makes this an error");
    }
    if !check.minimum_phase_holds {
        if strict {
            report!("error: {path}: the plant is not minimum phase at theta_init or theta_true (--strict; see `arc check`): B(s) has a zero in the closed right half plane");
            return Err(ExitCode::from(1));
        }
        report!("warning: {path}: the plant is not minimum phase at theta_init or theta_true (see `arc check`): B(s) has a zero in the closed right half plane and the guarantees of Theorem 1 do not apply; --strict makes this an error");
    }
    Ok(spec)
}

impl ReferenceArgs {
    /// The reference these flags describe.
    fn choice(&self) -> ReferenceChoice {
        match self.reference {
            ReferenceKind::P2p => ReferenceChoice::PointToPoint {
                distance: self.distance,
                v_max: self.v_max,
                a_max: self.a_max,
                jerk: self.jerk,
                dwell: self.dwell,
            },
            ReferenceKind::Sine => ReferenceChoice::Sine {
                amplitude: self.amplitude,
                frequency: self.frequency,
                fade: self.fade,
            },
        }
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // --help and --version print to standard output and succeed;
            // a bad command line is status 2 with clap's message.
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match cli.command {
        Command::Check(a) => check::run(&a),
        Command::Eval(a) => tools::eval(&a),
        Command::Sim(a) => sim::run(&a),
        Command::Identify(a) => tools::identify(&a),
        Command::Gen(a) => tools::gen(&a),
    }
}
