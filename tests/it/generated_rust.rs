//! The compile-time specialised controllers (`arc::derive::from_spec!`, the
//! same items `arc gen --lang rust` writes) against the runtime controller:
//! `eval` at random states for the motor and ρ = 3 and ρ = 4 plants, and
//! `Controller::step` sample by sample along a closed loop of the motor.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::sim::reference::{FadedSine, Reference};
use arc::core::sim::{LinearMotor, MotorParams, Plant};
use arc::core::Controller;

use crate::common::{random_input, rel_close, Rng};
use crate::generated::{flat_input, runtime_output};

arc::derive::from_spec!("examples/specs/motor.toml", name = motor_gen);
arc::derive::from_spec!(
    "tests/reference/cases/rho3_known.toml",
    name = rho3_gen,
    sample_time = 1e-3
);
arc::derive::from_spec!(
    "tests/reference/cases/rho4_m1_l1.toml",
    name = rho4_gen,
    sample_time = 1e-3
);

fn spec(path: &str) -> Spec {
    Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect("spec")
}

macro_rules! eval_equals_runtime {
    ($module:ident, $path:literal, $seed:literal) => {{
        let spec = spec($path);
        let layout = arc::codegen::graph::trace::Layout::of(&spec.design);
        assert_eq!($module::IN_LEN, layout.in_len());
        assert_eq!($module::OUT_LEN, layout.out_len());
        let mut rng = Rng($seed);
        for _ in 0..20 {
            let x = random_input(&spec.design, &mut rng);
            let want = runtime_output(&spec.design, &spec.basis, &x);
            let inp: [f64; $module::IN_LEN] = flat_input(&layout, &x).try_into().expect("IN_LEN");
            let mut out = [0.0; $module::OUT_LEN];
            $module::eval(&inp, &mut out);
            for (j, (a, b)) in out.iter().zip(&want).enumerate() {
                assert!(
                    rel_close(*a, *b, 1e-12, 1e-12),
                    "{} out[{j}]: specialised {a} vs runtime {b}",
                    stringify!($module)
                );
            }
        }
    }};
}

#[test]
fn specialised_eval_equals_the_runtime_law() {
    eval_equals_runtime!(motor_gen, "examples/specs/motor.toml", 31);
    eval_equals_runtime!(rho3_gen, "tests/reference/cases/rho3_known.toml", 32);
    eval_equals_runtime!(rho4_gen, "tests/reference/cases/rho4_m1_l1.toml", 33);
}

#[test]
fn specialised_step_follows_the_runtime_controller_sample_by_sample() {
    // As the C test: one closed loop of the runtime controller (1 µm encoder,
    // the spec's 10 V limit), the same samples fed to the specialised step,
    // bit-for-bit agreement expected up to the libm/rounding of reordered sums.
    let spec = spec("examples/specs/motor.toml");
    let ts = motor_gen::SAMPLE_TIME;
    let reference = FadedSine::new(0.05, 1.0, 0.5, 2).expect("reference");
    let mut runtime =
        Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max).expect("ctl");
    let mut gen = motor_gen::Controller::new();
    let mut plant = LinearMotor::new(MotorParams::default());
    let mut rows = Vec::new();
    for k in 0..5000 {
        let t = k as f64 * ts;
        let y = (plant.output(t) / 1e-6).round() * 1e-6;
        let mut yr = [0.0; 3];
        reference.eval(t, &mut yr);
        let s = runtime.step(t, y, &yr).expect("runtime step");
        let u = gen.step(t, y, &yr).expect("specialised step");
        plant.advance(t, ts, s.u, 10);
        let mut w = vec![s.u];
        w.extend_from_slice(runtime.eta());
        w.extend_from_slice(runtime.lambda());
        w.extend_from_slice(runtime.psi());
        w.extend_from_slice(runtime.theta_hat());
        let mut g = vec![u];
        g.extend_from_slice(&gen.eta);
        g.extend_from_slice(&gen.lambda);
        g.extend(gen.psi.iter().flatten());
        g.extend_from_slice(&gen.theta_hat);
        rows.push((g, w));
    }
    let scale: Vec<f64> = (0..rows[0].1.len())
        .map(|j| rows.iter().fold(0.0f64, |m, r| m.max(r.1[j].abs())))
        .collect();
    for (k, (g, w)) in rows.iter().enumerate() {
        for (j, (a, b)) in g.iter().zip(w).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, scale[j]),
                "sample {k}, field {j}: specialised {a} vs runtime {b}"
            );
        }
    }
    // A refused sample leaves the state untouched, bit for bit.
    let bits = |c: &motor_gen::Controller| -> Vec<u64> {
        c.eta
            .iter()
            .chain(&c.lambda)
            .chain(c.psi.iter().flatten())
            .chain(&c.theta_hat)
            .chain([&c.t_last])
            .map(|v| v.to_bits())
            .collect()
    };
    let before = bits(&gen);
    let last = gen.t_last;
    assert_eq!(last, 4999.0 * ts);
    for (t, y, yr, want) in [
        (
            last + ts,
            f64::NAN,
            [0.0; 3],
            motor_gen::StepError::NonFiniteInput,
        ),
        (
            f64::INFINITY,
            0.0,
            [0.0; 3],
            motor_gen::StepError::NonFiniteInput,
        ),
        (
            last + ts,
            0.0,
            [0.0, f64::NAN, 0.0],
            motor_gen::StepError::NonFiniteInput,
        ),
        (last, 0.0, [0.0; 3], motor_gen::StepError::TimeNotIncreasing),
        (
            last - ts,
            0.0,
            [0.0; 3],
            motor_gen::StepError::TimeNotIncreasing,
        ),
        (
            last + ts,
            1e300,
            [0.0; 3],
            motor_gen::StepError::NonFiniteLaw,
        ),
    ] {
        assert_eq!(gen.step(t, y, &yr), Err(want), "t = {t}, y = {y}");
        assert_eq!(bits(&gen), before, "t = {t}, y = {y}: state changed");
    }
    assert!(gen.step(last + ts, 0.0, &[0.0; 3]).is_ok());
}
