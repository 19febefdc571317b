//! Timing binary: closed-loop motor samples per second — ARC1 from
//! `motor.toml` + the motor plant (RK4 × 10 sub-steps, cogging, friction) + the
//! 1 µm encoder, one trace point kept per 1000 samples. It times SAMPLES samples
//! on one core, then the same number split over every core (`run_parallel`).
//! Run: `cargo run --release --example sim_throughput [-- SAMPLES]` (default 10⁷).

use std::path::Path;
use std::time::Instant;

use arc::codegen::spec::Spec;
use arc::core::sim::reference::FadedSine;
use arc::core::sim::{run_parallel, simulate, LinearMotor, MotorParams, SimConfig};
use arc::core::Controller;

fn run(spec: &Spec, samples: usize) -> f64 {
    let mut ctl =
        Controller::new(spec.design, spec.basis.clone(), 4e-4, Some(10.0)).expect("controller");
    let mut plant = LinearMotor::new(MotorParams::default());
    let reference = FadedSine::new(0.05, 1.0, 0.5, 3).expect("reference");
    let cfg = SimConfig {
        duration: samples as f64 * 4e-4,
        record_every: 1000,
        ..SimConfig::default()
    };
    let trace = simulate(&mut ctl, &mut plant, &reference, &cfg).expect("simulation");
    trace
        .e
        .iter()
        .skip(trace.e.len() / 10)
        .fold(0.0f64, |m, e| m.max(e.abs()))
}

fn main() {
    let samples: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000_000);
    let spec =
        Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor.toml"))
            .expect("spec");
    let t0 = Instant::now();
    let max_e = run(&spec, samples);
    let one = t0.elapsed().as_secs_f64();
    println!(
        "one core:  {samples} samples in {one:.2} s ({:.0} ns/sample); max |e| after the first tenth {:.2} µm",
        one / samples as f64 * 1e9,
        max_e * 1e6
    );
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs: Vec<usize> = (0..cores)
        .map(|i| samples / cores + usize::from(i < samples % cores))
        .collect();
    let t0 = Instant::now();
    let _ = run_parallel(&jobs, |&n| run(&spec, n));
    let all = t0.elapsed().as_secs_f64();
    println!(
        "{cores} cores: {samples} samples in {all:.2} s ({:.2} M samples/s)",
        samples as f64 / all / 1e6
    );
}
