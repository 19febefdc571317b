//! The closed loop the generated steps are compared on: the runtime
//! controller of `tests/it/motor_saturating.toml` on the realistic motor
//! (`LinearMotor`, 1 µm encoder), recorded sample by sample.
//!
//! That spec is the motor of `examples/specs/motor.toml` with two changes that
//! make the wrapper of the law run, not only the law:
//!
//! - `u_max = 0.21 V` against a demand that peaks near 0.27 V, so that about
//!   3 % of the samples saturate while the loop keeps tracking (max |e| after
//!   the first second 24.7 µm, as without the limit). It is no lower because
//!   the loop falls off a cliff there: at 0.19 V 7 % saturate and it still
//!   tracks, at 0.18 V 13 % saturate and the error reaches 2.5 mm (at 0.1 V,
//!   the old test's limit, 87 % and 5 cm: a loop that has lost control);
//! - `c_1`'s box `[−10, 0.5]` below its true value (b0·A1c = 1.0), so that ĉ_1
//!   runs into θ_max: the clamp stops it there (a step from inside that would
//!   cross the bound) and the projection then zeroes an outward Γτ while it
//!   sits on it; an inward Γτ lets it leave again.
//!
//! [`record`] counts each of these events from the runtime's own values (the
//! law's τ and θ̂', θ̂ before and after each sample), so a comparison that
//! uses it can assert that the saturation, the clamp and both branches of the
//! projection ran many times.

use arc::codegen::spec::{BasisExprs, Spec};
use arc::core::Controller;
use arc::sim::reference::{FadedSine, Reference};
use arc::sim::{LinearMotor, MotorParams, Plant};

/// The spec's path, relative to the workspace root (`from_spec!` takes it too).
pub const SPEC: &str = "tests/it/motor_saturating.toml";

/// Samples recorded (2 s at 2.5 kHz).
pub const SAMPLES: usize = 5000;

/// One accepted sample of the runtime loop.
#[derive(Clone, Debug)]
pub struct Row {
    /// `t` (s).
    pub t: f64,
    /// The measured `y` (m, 1 µm quantisation).
    pub y: f64,
    /// `y_r, ẏ_r, ÿ_r`.
    pub yr: [f64; 3],
    /// The applied `u` (V).
    pub u: f64,
    /// θ̂' = Proj(Γτ) the law returned at this sample (before the update).
    pub theta_dot: Vec<f64>,
    /// The state after the sample: η, λ, ψ (row by row), θ̂.
    pub state: Vec<f64>,
}

/// How often the wrapper of the law acted over the run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Events {
    /// Samples with `|u_law| > u_max` (applied `±u_max`).
    pub saturated: usize,
    /// (sample, component) pairs with θ̂_j on a bound and Γτ_j outward.
    pub projected: usize,
    /// … on a bound with Γτ_j inward (Proj passes it).
    pub inward: usize,
    /// … inside the box where `θ̂ + T_s θ̂'` crossed a bound (the clamp acted).
    pub clamped: usize,
    /// max |y − y_r| after the first second (m).
    pub max_error: f64,
}

/// The spec of [`SPEC`].
pub fn spec() -> Spec {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(SPEC);
    Spec::from_path(&path).expect("motor_saturating.toml")
}

/// The reference: 5 cm at 1 Hz, faded in over 0.5 s by an order-2 window.
pub fn reference() -> FadedSine {
    FadedSine::new(0.05, 1.0, 0.5, 2).expect("reference")
}

/// Run the runtime loop for [`SAMPLES`] samples and record every one.
pub fn record() -> (Vec<Row>, Events) {
    let spec = spec();
    let d = spec.design;
    let ts = spec.sample_time.expect("sample time");
    let u_max = spec.u_max.expect("u_max");
    let mut ctl: Controller<BasisExprs> =
        Controller::new(d, spec.basis.clone(), ts, spec.u_max).expect("controller");
    let mut plant = LinearMotor::new(MotorParams::default());
    let reference = reference();
    let (lo, hi) = (d.theta_min(), d.theta_max());
    let mut rows = Vec::with_capacity(SAMPLES);
    let mut ev = Events::default();
    for k in 0..SAMPLES {
        let t = k as f64 * ts;
        let y = (plant.output(t) / 1e-6).round() * 1e-6;
        let mut yr = [0.0; 3];
        reference.eval(t, &mut yr);
        let before = ctl.theta_hat().to_vec();
        let s = ctl.step(t, y, &yr).expect("runtime step");
        if s.u_law.abs() > u_max {
            ev.saturated += 1;
            assert_eq!(s.u, u_max.copysign(s.u_law), "sample {k}: applied u");
        } else {
            assert_eq!(s.u, s.u_law, "sample {k}: applied u");
        }
        for j in 0..d.dim_theta() {
            if lo[j] == hi[j] {
                continue;
            }
            let gt = d.gamma()[j] * s.law.tau[j];
            let (on_hi, on_lo) = (before[j] >= hi[j], before[j] <= lo[j]);
            if (on_hi && gt > 0.0) || (on_lo && gt < 0.0) {
                ev.projected += 1;
            } else if (on_hi || on_lo) && gt != 0.0 {
                ev.inward += 1;
            } else {
                let next = before[j] + ts * s.law.theta_hat_dot[j];
                if next > hi[j] || next < lo[j] {
                    ev.clamped += 1;
                }
            }
        }
        if t >= 1.0 {
            ev.max_error = ev.max_error.max((y - yr[0]).abs());
        }
        let mut state = ctl.eta().to_vec();
        state.extend_from_slice(ctl.lambda());
        state.extend_from_slice(ctl.psi());
        state.extend_from_slice(ctl.theta_hat());
        rows.push(Row {
            t,
            y,
            yr,
            u: s.u,
            theta_dot: s.law.theta_hat_dot[..d.dim_theta()].to_vec(),
            state,
        });
        plant.advance(t, ts, s.u, 10);
    }
    (rows, ev)
}

/// Assert that the run exercised what the comparisons are for, and tracked.
pub fn check_events(ev: &Events) {
    eprintln!("saturating loop: {ev:?}");
    let pct = 100.0 * ev.saturated as f64 / SAMPLES as f64;
    assert!(
        (1.0..=10.0).contains(&pct),
        "{pct:.1} % saturated: the comparison needs a few percent"
    );
    assert!(
        ev.projected >= 100 && ev.inward >= 5 && ev.clamped >= 5,
        "{ev:?}"
    );
    assert!(
        ev.max_error <= MAX_ERROR_CEILING,
        "max |e| after 1 s = {:.2} µm: the loop lost control",
        ev.max_error * 1e6
    );
}

/// max |e| after 1 s must stay below this (m): a regression ceiling, 1.6×
/// the 24.7 µm measured on this branch's base (main at ff38777), not an
/// expected value.
pub const MAX_ERROR_CEILING: f64 = 40e-6;
