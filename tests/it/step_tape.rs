//! The step tape (`Controller::step_u`) and the full tape (`law`, `step`)
//! share one controller's register file: the step tape above the full
//! one's registers when both fit, else from the inputs on with each tape's
//! constants reloaded when a call switches tapes. A controller whose
//! `step_u` samples are interleaved with `law` evaluations (the full tape)
//! and replaced by its clones, taken with either tape's constants loaded,
//! steps bit for bit as one that only ever ran `step_u`. Checked on the
//! motor (stacked registers), the ρ = 3 scaling design (whose step tape
//! shares the full one's registers: asserted, so that the fallback stays
//! covered) and the ρ = 4 one (wide tapes, stacked).

use std::path::Path;

use arc::codegen::spec::{BasisExprs, Spec};
use arc::core::Controller;

fn state(c: &Controller<BasisExprs>) -> Vec<u64> {
    c.eta()
        .iter()
        .chain(c.lambda())
        .chain(c.psi())
        .chain(c.theta_hat())
        .map(|v| v.to_bits())
        .collect()
}

#[test]
fn step_u_between_full_tape_evaluations_and_clones_is_step_u_alone() {
    let mut shared_seen = false;
    for path in [
        "examples/specs/motor.toml",
        "benches/specs/rho3.toml",
        "benches/specs/rho4.toml",
    ] {
        let spec = Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect(path);
        let ts = spec.sample_time.expect("sample time");
        let base =
            Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max).expect("controller");
        let law = base.compiled_law();
        // The step tape's registers from the inputs on, not above the full
        // tape's: the shared file.
        shared_seen |= law.step_tape().registers_used() <= law.tape().registers_used();
        let rho = spec.design.rho();
        let (mut alone, mut mixed) = (base.clone(), base.clone());
        let mut accepted = 0;
        for k in 0..120 {
            let t = k as f64 * ts;
            let y = 0.01 * (7.0 * t).sin();
            let yr: Vec<f64> = (0..=rho)
                .map(|i| 0.01 * 7f64.powi(i as i32) * (7.0 * t + i as f64).sin())
                .collect();
            // A design may refuse a sample (the scaling designs' gains are
            // not tuned for a loop): both controllers then refuse it alike.
            let a = alone.step_u(t, y, &yr);
            let _ = mixed.law(t, y, &yr);
            if k % 4 == 1 {
                // A clone taken with the full tape's constants loaded.
                mixed = mixed.clone();
            }
            let b = mixed.step_u(t, y, &yr);
            if k % 4 == 3 {
                // … and one with the step tape's.
                mixed = mixed.clone();
            }
            match (&a, &b) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a.u.to_bits(), b.u.to_bits(), "{path}: u at sample {k}");
                    accepted += 1;
                }
                (a, b) => assert_eq!(a.as_ref().err(), b.as_ref().err(), "{path}: sample {k}"),
            }
            assert_eq!(
                state(&alone),
                state(&mixed),
                "{path}: state after sample {k}"
            );
        }
        // The ρ = 4 scaling design's untuned gains refuse the loop after a
        // few samples; those still run its wide, stacked tapes.
        let needed = if rho < 4 { 100 } else { 2 };
        assert!(
            accepted >= needed,
            "{path}: only {accepted} samples accepted"
        );
    }
    assert!(shared_seen, "no design took the shared-register path");
}
