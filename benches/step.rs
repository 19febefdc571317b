//! The runtime motor controller's control sample against the hand-written
//! closed form of MOTOR-RHO2.md, in one criterion group (ratios of medians).
//!
//! Rows: `runtime/step` (law + projection + clamped θ̂ update + exact filter
//! advance), `runtime/law` (the algebraic law only, as `arc eval` computes it)
//! `specialised/step` and `specialised/law` (the compile-time specialised
//! controller of `arc::derive::from_spec!`: the traced law as straight-line
//! code) and `closed_form/law` (the hand-derived law, the flops the law needs).
//! Run: `cargo bench --bench step`.
#![allow(missing_docs)]

use std::hint::black_box;
use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::Controller;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

#[allow(dead_code)]
#[path = "../tests/it/motor_closed_form.rs"]
mod motor_closed_form;

arc::derive::from_spec!("examples/specs/motor.toml", name = motor_gen);

use motor_closed_form::{motor_law_with, random_motor_state, MotorConstants, MotorGains};

fn motor_step(c: &mut Criterion) {
    let spec =
        Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor.toml"))
            .expect("examples/specs/motor.toml");
    let ts = spec.sample_time.expect("sample_time");
    let states: Vec<_> = (1..=64).map(random_motor_state).collect();
    // A controller per seeded state (filters and θ̂ set from it), built outside the timing.
    let controllers: Vec<_> = states
        .iter()
        .map(|s| {
            let mut ctl = Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max)
                .expect("controller");
            let mut psi = [0.0; 8];
            for j in 0..4 {
                psi[2 * j..2 * j + 2].copy_from_slice(&s.psi[j]);
            }
            ctl.set_state(&s.eta, &s.lambda, &psi, &s.theta_hat)
                .expect("state");
            ctl
        })
        .collect();
    let mut group = c.benchmark_group("motor");
    let mut i = 0;
    group.bench_function("runtime/step", |b| {
        b.iter_batched_ref(
            || {
                i = (i + 1) % states.len();
                (controllers[i].clone(), states[i])
            },
            |(ctl, s)| {
                black_box(
                    ctl.step(black_box(s.t), black_box(s.y), black_box(&s.yr))
                        .map(|o| o.u),
                )
            },
            BatchSize::SmallInput,
        )
    });
    let mut i = 0;
    group.bench_function("runtime/law", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            let s = &states[i];
            black_box(
                controllers[i]
                    .law(black_box(s.t), black_box(s.y), black_box(&s.yr))
                    .map(|o| o.u),
            )
        })
    });
    let specialised: Vec<_> = states
        .iter()
        .map(|s| {
            let mut ctl = motor_gen::Controller::new();
            ctl.eta = s.eta;
            ctl.lambda = s.lambda;
            ctl.psi = s.psi;
            ctl.theta_hat = s.theta_hat;
            ctl
        })
        .collect();
    let mut i = 0;
    group.bench_function("specialised/step", |b| {
        b.iter_batched_ref(
            || {
                i = (i + 1) % states.len();
                (specialised[i], states[i])
            },
            |(ctl, s)| black_box(ctl.step(black_box(s.t), black_box(s.y), black_box(&s.yr))),
            BatchSize::SmallInput,
        )
    });
    let mut i = 0;
    group.bench_function("specialised/law", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            let s = &states[i];
            let inp = specialised[i].input(black_box(s.t), black_box(s.y), black_box(&s.yr));
            let mut out = [0.0; motor_gen::OUT_LEN];
            motor_gen::eval(&inp, &mut out);
            black_box(out[0])
        })
    });
    let constants = MotorConstants::new(&MotorGains::practical());
    let mut i = 0;
    group.bench_function("closed_form/law", |b| {
        b.iter(|| {
            i = (i + 1) % states.len();
            black_box(motor_law_with(&constants, black_box(&states[i])).u)
        })
    });
    group.finish();
}

criterion_group!(benches, motor_step);
criterion_main!(benches);
