//! P1 through the controller: whatever the measurements, θ̂ stays inside
//! [θ_min, θ_max] after every sample of `Controller::step` (discontinuous
//! projection plus the clamp of the sampled update), with rates large enough
//! to hit the bounds; a rejected sample leaves the controller unchanged. And
//! the projection itself, pinned where it decides: at every accepted sample
//! with θ̂_j on a bound, the law's θ̂'_j is 0 for an outward Γτ_j and Γτ_j for
//! an inward one (eq. 16 written out in `common::check_projection`), and the
//! property counts how often each happened — it fails if the bounds were
//! never reached or the samples were mostly refused, instead of passing
//! without having looked.

use arc::core::{Controller, StateError};
use proptest::prelude::*;

use crate::common::{check_projection, small_design, ProjectionCounts, TimeBasis};

fn cases() -> u32 {
    crate::common::proptest_cases(32)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn estimates_never_leave_their_bounds(
        ys in proptest::collection::vec(-2.0f64..2.0, 50..200),
        log_gamma in 3.0f64..8.0,
        ts in 1e-4f64..1e-1,
    ) {
        let base = small_design(3, 0, 1, true);
        let gamma = vec![10f64.powf(log_gamma); base.dim_theta()];
        let design = base.with_gamma(&gamma).expect("rates");
        let mut ctl = Controller::new(design, TimeBasis, ts, Some(50.0)).expect("controller");
        let (lo, hi) = (design.theta_min().to_vec(), design.theta_max().to_vec());
        let dim = design.dim_theta();
        let mut seen = ProjectionCounts::default();
        let (mut accepted, mut clamped) = (0usize, 0usize);
        for (k, y) in ys.iter().enumerate() {
            let t = k as f64 * ts;
            let yr = [0.3 * t.sin(), 0.3 * t.cos(), -0.3 * t.sin(), -0.3 * t.cos()];
            let before = ctl.clone();
            match ctl.step(t, *y, &yr) {
                Ok(s) => {
                    accepted += 1;
                    prop_assert!(s.u.is_finite() && s.u.abs() <= 50.0);
                    seen += check_projection(
                        &design,
                        before.theta_hat(),
                        &s.law.tau[..dim],
                        &s.law.theta_hat_dot[..dim],
                        &format!("sample {k}"),
                    );
                    for j in 0..dim {
                        let next = before.theta_hat()[j] + ts * s.law.theta_hat_dot[j];
                        if next > hi[j] || next < lo[j] {
                            clamped += 1;
                            prop_assert!(ctl.theta_hat()[j] == hi[j] || ctl.theta_hat()[j] == lo[j]);
                        } else {
                            prop_assert_eq!(ctl.theta_hat()[j], next);
                        }
                    }
                }
                Err(e) => {
                    // Only a law that overflowed may be refused here (the
                    // inputs are finite and the times increase).
                    prop_assert!(matches!(e, StateError::NonFiniteLaw { .. }), "sample {}: {}", k, e);
                    // A rejected sample changes nothing.
                    prop_assert_eq!(ctl.theta_hat(), before.theta_hat());
                    prop_assert_eq!(ctl.eta(), before.eta());
                    prop_assert_eq!(ctl.lambda(), before.lambda());
                    prop_assert_eq!(ctl.psi(), before.psi());
                }
            }
            for (j, th) in ctl.theta_hat().iter().enumerate() {
                prop_assert!(*th >= lo[j] && *th <= hi[j], "θ̂[{}] = {} outside [{}, {}]", j, th, lo[j], hi[j]);
            }
        }
        // With Γ ≥ 10³ the estimates reach their bounds within a few samples:
        // the clamp stops them there and the projection acts on them.
        prop_assert!(accepted * 2 >= ys.len(), "only {} of {} samples accepted", accepted, ys.len());
        prop_assert!(clamped > 0 && seen.outward > 0, "bounds never reached: clamped {}, {:?}", clamped, seen);
    }
}

#[test]
fn non_finite_inputs_are_rejected_and_change_nothing() {
    let design = small_design(3, 0, 1, true);
    let mut ctl = Controller::new(design, TimeBasis, 1e-3, None).expect("controller");
    ctl.step(0.0, 0.1, &[0.0, 0.0, 0.0, 0.0])
        .expect("finite sample");
    let before = format!("{ctl:?}");
    for (t, y, yr) in [
        (f64::NAN, 0.1, [0.0; 4]),
        (0.001, f64::INFINITY, [0.0; 4]),
        (0.001, 0.1, [0.0, f64::NAN, 0.0, 0.0]),
    ] {
        assert!(ctl.step(t, y, &yr).is_err());
        assert_eq!(
            format!("{ctl:?}"),
            before,
            "state changed by a rejected sample"
        );
    }
    assert!(
        ctl.step(0.001, 0.1, &[0.0; 3]).is_err(),
        "wrong yr length is rejected"
    );
    assert_eq!(format!("{ctl:?}"), before);
}
