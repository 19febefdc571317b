//! The `arc` command-line tool.
//!
//! ```text
//! arc check SPEC            validate a spec and print the report (exit 1 on errors;
//!                           --strict also fails when Theorem 1's condition fails)
//! arc eval SPEC STATE       evaluate the algebraic law at the state(s) in STATE
//!                           (a JSON object or JSON Lines; `-` reads standard input)
//! ```

use std::io::{Read, Write};
use std::path::Path;
use std::process::ExitCode;

use arc_codegen::{check, eval_io, spec::Spec};

const USAGE: &str = "usage:
  arc check SPEC [--strict]   validate SPEC and print dimensions, θ table, observer and Theorem 1 condition
  arc eval SPEC STATE         evaluate the control law at STATE (one JSON object or JSON Lines; '-' = stdin)
  arc help                    this text";

fn load(path: &str) -> Result<Spec, ExitCode> {
    Spec::from_path(Path::new(path)).map_err(|e| {
        eprintln!("error: {e}");
        ExitCode::from(1)
    })
}

fn cmd_check(args: &[String]) -> ExitCode {
    let strict = args.iter().any(|a| a == "--strict");
    let files: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    if let Some(bad) = args
        .iter()
        .find(|a| a.starts_with("--") && *a != "--strict")
    {
        eprintln!("error: unknown option {bad}\n{USAGE}");
        return ExitCode::from(2);
    }
    let [file] = files.as_slice() else {
        eprintln!("error: arc check takes one SPEC\n{USAGE}");
        return ExitCode::from(2);
    };
    let spec = match load(file) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let report = check::report(&spec);
    print!("{}", report.text);
    if !report.theorem1_holds {
        if strict {
            eprintln!("error: Theorem 1's gain condition fails (--strict)");
            return ExitCode::from(1);
        }
        eprintln!(
            "warning: Theorem 1's gain condition fails: the guarantees of Theorem 1 do not apply"
        );
    }
    ExitCode::SUCCESS
}

fn cmd_eval(args: &[String]) -> ExitCode {
    let [spec_path, state_path] = args else {
        eprintln!("error: arc eval takes SPEC and STATE\n{USAGE}");
        return ExitCode::from(2);
    };
    let spec = match load(spec_path) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let input = if state_path == "-" {
        let mut s = String::new();
        if let Err(e) = std::io::stdin().read_to_string(&mut s) {
            eprintln!("error: cannot read standard input: {e}");
            return ExitCode::from(1);
        }
        s
    } else {
        match std::fs::read_to_string(state_path) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: cannot read {state_path}: {e}");
                return ExitCode::from(1);
            }
        }
    };
    let (outputs, err) = eval_io::eval_all(&spec, &input);
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for o in &outputs {
        match serde_json::to_string(o) {
            Ok(line) => {
                let _ = writeln!(out, "{line}");
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(1);
            }
        }
    }
    if let Some(e) = err {
        eprintln!("error: {state_path}: {e}");
        return ExitCode::from(1);
    }
    if outputs.is_empty() {
        eprintln!("error: {state_path}: no state found (expected a JSON object or JSON Lines)");
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("check") => cmd_check(&args[1..]),
        Some("eval") => cmd_eval(&args[1..]),
        Some("help" | "--help" | "-h") => {
            println!("{USAGE}");
            ExitCode::SUCCESS
        }
        Some(other) => {
            eprintln!("error: unknown command `{other}`\n{USAGE}");
            ExitCode::from(2)
        }
        None => {
            eprintln!("{USAGE}");
            ExitCode::from(2)
        }
    }
}
