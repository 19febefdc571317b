//! P1 through the controller: whatever the measurements, θ̂ stays inside
//! [θ_min, θ_max] after every sample of `Controller::step` (discontinuous
//! projection plus the clamp of the sampled update), with rates large enough
//! to hit the bounds; and a rejected sample leaves the controller unchanged.

use arc::core::Controller;
use proptest::prelude::*;

use crate::common::{small_design, TimeBasis};

fn cases() -> u32 {
    std::env::var("ARC_PROPTEST_SCALE")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .map_or(32, |k| 32 * k.max(1))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn estimates_never_leave_their_bounds(
        ys in proptest::collection::vec(-2.0f64..2.0, 50..200),
        log_gamma in 0.0f64..8.0,
        ts in 1e-4f64..1e-1,
    ) {
        let base = small_design(3, 0, 1, true);
        let gamma = vec![10f64.powf(log_gamma); base.dim_theta()];
        let design = base.with_gamma(&gamma).expect("rates");
        let mut ctl = Controller::new(design, TimeBasis, ts, Some(50.0)).expect("controller");
        let (lo, hi) = (design.theta_min().to_vec(), design.theta_max().to_vec());
        for (k, y) in ys.iter().enumerate() {
            let t = k as f64 * ts;
            let yr = [0.3 * t.sin(), 0.3 * t.cos(), -0.3 * t.sin(), -0.3 * t.cos()];
            let before = ctl.clone();
            match ctl.step(t, *y, &yr) {
                Ok(s) => prop_assert!(s.u.is_finite() && s.u.abs() <= 50.0),
                Err(_) => {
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
