//! Timing binary: closed-loop motor samples per second — ARC1 from
//! `motor.toml` + the motor plant (RK4 × 10 sub-steps, cogging, friction) + the
//! 1 µm encoder, one trace point kept per 1000 samples. It times SAMPLES samples
//! on one core, then the same number split over every core (`run_parallel`),
//! each with the runtime controller and with the compile-time specialised one
//! (`arc::derive::from_spec!`), in one run.
//! Run: `cargo run --release --example sim_throughput [-- SAMPLES [runtime|specialised]]`
//! (default 10⁷ samples, both controllers).

use std::path::Path;
use std::time::Instant;

use arc::codegen::spec::Spec;
use arc::core::{Controller, StateError};
use arc::sim::reference::FadedSine;
use arc::sim::{
    run_parallel, simulate, ControlSample, LinearMotor, MotorParams, SampledController, SimConfig,
};

arc::derive::from_spec!("examples/specs/motor.toml", name = motor_gen);

/// The specialised controller in the simulator's interface, with the spec's
/// actuator limit (baked into the generated step) to report saturation.
struct Specialised(motor_gen::Controller, f64);

impl SampledController for Specialised {
    fn sample(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<ControlSample, StateError> {
        let yr: &[f64; motor_gen::RHO + 1] = yr.try_into().map_err(|_| StateError::Length {
            field: "yr",
            expected: motor_gen::RHO + 1,
            found: yr.len(),
        })?;
        let u = self
            .0
            .step(t, y, yr)
            .map_err(|_| StateError::NonFiniteLaw {
                what: "specialised step",
            })?;
        Ok(ControlSample {
            u,
            saturated: u.abs() >= self.1,
        })
    }
    fn theta_hat(&self) -> &[f64] {
        &self.0.theta_hat
    }
}

fn run(spec: &Spec, samples: usize, specialised: bool) -> f64 {
    let mut runtime;
    let mut generated;
    let ctl: &mut dyn SampledController = if specialised {
        generated = Specialised(
            motor_gen::Controller::new(),
            spec.u_max.unwrap_or(f64::INFINITY),
        );
        &mut generated
    } else {
        runtime = Controller::new(
            spec.design,
            spec.basis.clone(),
            motor_gen::SAMPLE_TIME,
            spec.u_max,
        )
        .expect("controller");
        &mut runtime
    };
    let mut plant = LinearMotor::new(MotorParams::default());
    let reference = FadedSine::new(0.05, 1.0, 0.5, 3).expect("reference");
    let cfg = SimConfig {
        duration: samples as f64 * motor_gen::SAMPLE_TIME,
        sample_time: motor_gen::SAMPLE_TIME,
        record_every: 1000,
        ..SimConfig::default()
    };
    let trace = simulate(ctl, &mut plant, &reference, &cfg).expect("simulation");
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
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs: Vec<usize> = (0..cores)
        .map(|i| samples / cores + usize::from(i < samples % cores))
        .collect();
    let only = std::env::args().nth(2);
    for (label, specialised) in [("runtime", false), ("specialised", true)] {
        if only.as_deref().is_some_and(|o| o != label) {
            continue;
        }
        let t0 = Instant::now();
        let max_e = run(&spec, samples, specialised);
        let one = t0.elapsed().as_secs_f64();
        println!(
            "{label:>11}, one core: {samples} samples in {one:.2} s ({:.0} ns/sample); max |e| after the first tenth {:.2} µm",
            one / samples as f64 * 1e9,
            max_e * 1e6
        );
        let t0 = Instant::now();
        let _ = run_parallel(&jobs, |&n| run(&spec, n, specialised));
        let all = t0.elapsed().as_secs_f64();
        println!(
            "{label:>11}, {cores} cores: {samples} samples in {all:.2} s ({:.2} M samples/s)",
            samples as f64 / all / 1e6
        );
    }
}
