//! Fuzz target: the spec reader and everything a valid spec feeds.
//!
//! Input: UTF-8 text. Everything before an optional line `#--state--` is a
//! spec file; the rest is `arc eval` input (JSON lines of states).
//! Properties: [`Spec::parse`] returns `Ok` or `Err` with at least one error
//! and never panics; for an accepted spec `arc check`'s report, `arc eval` on
//! the state lines, and a few samples of the runtime [`Controller`] do not
//! panic, and every accepted sample has a finite `u` and θ̂ within its bounds.
#![no_main]

use arc_codegen::spec::Spec;
use arc_cli::{check, eval_io};
use arc_core::Controller;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let (spec_text, states) = match text.split_once("\n#--state--\n") {
        Some((s, st)) => (s, Some(st)),
        None => (text, None),
    };
    let spec = match Spec::parse(spec_text) {
        Ok(spec) => spec,
        Err(e) => {
            assert!(!e.errors.is_empty(), "an Err without errors");
            let _ = e.to_string();
            return;
        }
    };
    let _ = check::report(&spec);
    if let Some(states) = states {
        let _ = eval_io::eval_all(&spec, states);
    }
    let d = spec.design;
    let ts = spec.sample_time.unwrap_or(1e-3);
    let Ok(ctl) = Controller::new(d, spec.basis.clone(), ts, spec.u_max) else {
        return;
    };
    let mut ctl = ctl.with_output_hold(spec.output_hold);
    let yr = vec![0.0; d.rho() + 1];
    for k in 0..4 {
        let t = k as f64 * ts;
        let y = [0.0, 1e-3, -0.5, 10.0][k];
        if let Ok(s) = ctl.step(t, y, &yr) {
            assert!(s.u.is_finite());
            for (j, &th) in ctl.theta_hat().iter().enumerate() {
                assert!(th >= d.theta_min()[j] && th <= d.theta_max()[j]);
            }
        }
    }
});
