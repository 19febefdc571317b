//! Soak: 10⁸ samples (11 h of plant time at 2.5 kHz) of the motor in closed
//! loop with the specialised controller; see `run.rs` for what is measured
//! and checked. Exits with status 1 if a condition fails.
//!
//! Run: `cargo run --release --example soak [-- --samples N] [--window S]`
//! (defaults: N = 10⁸, S = 60 s). The CI-sized version is `tests/it/soak.rs`.

mod run;

use std::process::ExitCode;

fn main() -> ExitCode {
    let mut samples: u64 = 100_000_000;
    let mut window = 60.0;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let value = it.next();
        match (a.as_str(), value) {
            ("--samples", Some(v)) => match v.parse::<f64>() {
                Ok(n) if n >= 1.0 && n.fract() == 0.0 => samples = n as u64,
                _ => {
                    eprintln!("--samples: `{v}` is not a positive whole number");
                    return ExitCode::from(2);
                }
            },
            ("--window", Some(v)) => match v.parse::<f64>() {
                Ok(w) if w.is_finite() && w > 0.0 => window = w,
                _ => {
                    eprintln!("--window: `{v}` is not a positive number of seconds");
                    return ExitCode::from(2);
                }
            },
            _ => {
                eprintln!("usage: soak [--samples N] [--window SECONDS]");
                return ExitCode::from(2);
            }
        }
    }
    let per_window = (window / run::motor_gen::SAMPLE_TIME).round() as u64;
    if samples < 3 * per_window || (samples as usize) < run::REPLAY {
        eprintln!(
            "--samples must cover at least three windows ({} samples)",
            3 * per_window
        );
        return ExitCode::from(2);
    }
    let report = run::soak(&run::SoakConfig {
        samples,
        window,
        progress_every: (samples / 20).max(1),
    });
    println!("{}", run::summary(&report, window));
    let failures = report.failures();
    if failures.is_empty() {
        println!("soak passed");
        ExitCode::SUCCESS
    } else {
        for f in failures {
            println!("FAILED: {f}");
        }
        ExitCode::from(1)
    }
}
