//! The generic recursion on the flagship motor against the hand-derived closed
//! form of docs/design/motor-closed-form.md (`motor_closed_form.rs`, no dual numbers): every
//! output of the law to ≤ 1e-12 relative at random states, and the shipped
//! spec gives the same design as the hand-written gains.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::law::evaluate;
use arc::core::stage::StageInput;

use crate::common::rel_close;
use crate::motor_closed_form::{motor_law, random_motor_state, MotorGains, MotorState};

fn input(s: &MotorState) -> StageInput<f64> {
    let mut x = StageInput::zeros();
    x.t = s.t;
    x.y = s.y;
    x.eta[..2].copy_from_slice(&s.eta);
    x.lambda[..2].copy_from_slice(&s.lambda);
    for j in 0..4 {
        x.psi[2 * j..2 * j + 2].copy_from_slice(&s.psi[j]);
    }
    x.theta[..7].copy_from_slice(&s.theta_hat);
    x.yr[..3].copy_from_slice(&s.yr);
    x
}

pub fn motor_spec() -> Spec {
    Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor.toml"))
        .expect("motor.toml")
}

#[test]
fn runtime_law_equals_closed_form() {
    let spec = motor_spec();
    let gains = MotorGains::practical();
    let mut worst = 0.0f64;
    for seed in 1..=200 {
        let s = random_motor_state(seed);
        let want = motor_law(&gains, &s);
        let got = evaluate(&spec.design, &spec.basis, &input(&s)).expect("law");
        let mut check = |a: f64, b: f64, what: &str| {
            // floor: entries that are exactly zero on one side (known index).
            let scale = a.abs().max(b.abs());
            if scale > 1e-300 {
                worst = worst.max((a - b).abs() / scale.max(1e-12));
            }
            assert!(
                rel_close(a, b, 1e-12, 1e-12),
                "seed {seed} {what}: {a} vs {b}"
            );
        };
        check(got.u, want.u, "u");
        for i in 0..2 {
            check(got.z[i], want.z[i], "z");
            check(got.alpha[i], want.alpha[i], "alpha");
            check(got.k_s[i], want.k_s[i], "k_s");
            for r in 0..7 {
                check(got.phi[i][r], want.phi[i][r], "phi");
            }
        }
        for r in 0..7 {
            check(got.tau[r], want.tau[r], "tau");
            check(got.theta_hat_dot[r], want.theta_hat_dot[r], "theta_hat_dot");
        }
    }
    eprintln!("worst relative difference runtime vs closed form: {worst:e}");
}
