//! The ramp hold of `y` (`[controller] output_hold = "ramp"`) in the runtime
//! controller: the η the law reads is the K-filter of `y` drawn straight
//! between consecutive samples, checked against an independent RK4
//! integration of `η' = A0 η + e_n y(t)` along that piecewise-linear `y`; the
//! step hold is the filter of the staircase instead. Plus what the hold
//! remembers (`y` of the last accepted sample) across refusals, `set_state`,
//! `reset_time` and `set_previous_output`, and the spec's bad values.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::{Controller, OutputHold, StateError};
use arc::sim::{ClassPlant, Plant};

use crate::common::{rel_close, Rng};

fn motor() -> Spec {
    Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor.toml"))
        .expect("motor.toml")
}

/// `x' = A0 x + e_n w(t)` over `[t0, t0 + h]` by classical RK4 in `steps`
/// sub-steps (A0: first column `−k`, ones on the super-diagonal).
fn rk4(k: &[f64], x0: &[f64], w: impl Fn(f64) -> f64, t0: f64, h: f64, steps: usize) -> Vec<f64> {
    let n = k.len();
    let f = |t: f64, x: &[f64]| -> Vec<f64> {
        (0..n)
            .map(|j| {
                let next = if j + 1 < n { x[j + 1] } else { 0.0 };
                let input = if j + 1 == n { w(t) } else { 0.0 };
                -k[j] * x[0] + next + input
            })
            .collect()
    };
    let add = |x: &[f64], d: &[f64], s: f64| -> Vec<f64> {
        x.iter().zip(d).map(|(a, b)| a + s * b).collect()
    };
    let dt = h / steps as f64;
    let mut x = x0.to_vec();
    for i in 0..steps {
        let t = t0 + i as f64 * dt;
        let k1 = f(t, &x);
        let k2 = f(t + dt / 2.0, &add(&x, &k1, dt / 2.0));
        let k3 = f(t + dt / 2.0, &add(&x, &k2, dt / 2.0));
        let k4 = f(t + dt, &add(&x, &k3, dt));
        for j in 0..n {
            x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    x
}

#[test]
fn the_law_reads_the_filter_of_y_drawn_straight_between_samples() {
    // Random samples y_k (a rough 2 mm walk); the reference filter integrates
    // the straight line between them (ramp hold) or y_(k−1) held (step hold).
    // Both holds must be exact for their own y(t); each is far from the other's.
    let spec = motor();
    let d = &spec.design;
    let ts = 4e-4;
    let k = d.k().to_vec();
    let mut rng = Rng(7);
    let ys: Vec<f64> = (0..40).map(|_| rng.range(-1e-3, 1e-3)).collect();
    let yr = [0.0; 3];
    for hold in [OutputHold::Ramp, OutputHold::Step] {
        let mut ctl = Controller::new(*d, spec.basis.clone(), ts, None)
            .unwrap()
            .with_output_hold(hold);
        let mut eta_ref = vec![0.0; k.len()];
        let mut worst: f64 = 0.0;
        let mut other: f64 = 0.0;
        let mut eta_other = vec![0.0; k.len()];
        for (i, &y) in ys.iter().enumerate() {
            let t = i as f64 * ts;
            if i > 0 {
                let (y0, y1) = (ys[i - 1], y);
                let line = |s: f64| y0 + (y1 - y0) * (s - (t - ts)) / ts;
                let held = |_: f64| y0;
                let (mine, theirs): (&dyn Fn(f64) -> f64, &dyn Fn(f64) -> f64) = match hold {
                    OutputHold::Ramp => (&line, &held),
                    OutputHold::Step => (&held, &line),
                };
                eta_ref = rk4(&k, &eta_ref, mine, t - ts, ts, 400);
                eta_other = rk4(&k, &eta_other, theirs, t - ts, ts, 400);
            }
            let law_eta = ctl.stage_input(t, y, &yr).unwrap().eta;
            for j in 0..k.len() {
                let scale = eta_ref[j].abs().max(1e-12);
                worst = worst.max((law_eta[j] - eta_ref[j]).abs() / scale);
                other = other.max((law_eta[j] - eta_other[j]).abs() / scale);
            }
            // η does not read u: the law's own u feeds λ only.
            ctl.step_u(t, y, &yr).unwrap();
        }
        eprintln!("{hold:?}: worst relative error {worst:e}, against the other hold's y {other:e}");
        assert!(
            worst < 1e-9,
            "{hold:?}: η off its own y's filter by {worst:e}"
        );
        assert!(other > 1e-3, "{hold:?}: the two holds agree ({other:e})?");
    }
}

#[test]
fn the_remembered_output_survives_refusals_and_is_forgotten_on_restore() {
    let spec = motor();
    let d = &spec.design;
    let mut ctl = Controller::new(*d, spec.basis.clone(), 4e-4, None)
        .unwrap()
        .with_output_hold(OutputHold::Ramp);
    assert_eq!(ctl.output_hold(), OutputHold::Ramp);
    assert_eq!(ctl.previous_output(), None);
    let yr = [0.0; 3];
    ctl.step(0.0, 1e-3, &yr).unwrap();
    assert_eq!(ctl.previous_output(), Some(1e-3));
    // A refused sample (time not increasing, then a non-finite y) changes nothing.
    let before = format!("{ctl:?}");
    assert!(matches!(
        ctl.step(0.0, 2e-3, &yr),
        Err(StateError::TimeNotIncreasing { .. })
    ));
    assert!(ctl.step(4e-4, f64::NAN, &yr).is_err());
    assert_eq!(format!("{ctl:?}"), before);
    assert_eq!(ctl.previous_output(), Some(1e-3));
    // A bad value is refused with its name, and leaves it.
    let e = ctl.set_previous_output(Some(f64::INFINITY)).unwrap_err();
    assert!(e.to_string().contains("previous_output"), "{e}");
    assert_eq!(ctl.previous_output(), Some(1e-3));
    // Restoring a state, or restarting the time, forgets it.
    let (eta, lambda, psi, th) = (
        ctl.eta().to_vec(),
        ctl.lambda().to_vec(),
        ctl.psi().to_vec(),
        ctl.theta_hat().to_vec(),
    );
    ctl.set_state(&eta, &lambda, &psi, &th).unwrap();
    assert_eq!(ctl.previous_output(), None);
    ctl.set_previous_output(Some(5e-4)).unwrap();
    ctl.reset_time();
    assert_eq!(ctl.previous_output(), None);
}

#[test]
fn a_bad_output_hold_is_refused_with_its_field_and_position() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor.toml"),
    )
    .unwrap();
    let bad = text.replace(
        "u_max = 10.0                              # V",
        "u_max = 10.0                              # V\noutput_hold = \"linear\"",
    );
    assert_ne!(bad, text, "the edit applied");
    let e = Spec::parse(&bad).unwrap_err().to_string();
    assert!(
        e.contains("controller.output_hold") && e.contains("\"linear\"") && e.contains("\"ramp\""),
        "{e}"
    );
    let line = bad
        .lines()
        .position(|l| l.starts_with("output_hold"))
        .unwrap()
        + 1;
    assert!(
        e.starts_with(&format!("{line}:")),
        "not at line {line}: {e}"
    );
    // The default, and the accepted values.
    assert_eq!(Spec::parse(&text).unwrap().output_hold, OutputHold::Step);
    let ramp = bad.replace("\"linear\"", "\"ramp\"");
    assert_eq!(Spec::parse(&ramp).unwrap().output_hold, OutputHold::Ramp);
}

arc::derive::plant! {
    /// A belt-driven stage with a constant load, declared with the ramp hold.
    pub mod belt_ramp {
        plant {
            n = 2;
            m = 0;
            d = [1.0];
            basis = [1.0];
        }
        observer {
            poles = [-150.0, -150.0];
        }
        adaptation {
            theta_min  = [-20.0, 0.0, 5.0, -2.0];
            theta_max  = [-1.0,  0.0, 40.0, 2.0];
            theta_init = [-5.0,  0.0, 15.0, 0.0];
            gamma      = [5e5,   0.0, 5e5,  5e5];
        }
        step {
            g = 150.0;
            eps1 = 1e-2;
            eps2 = 1e-2;
            c_phi = [1e-5, 0.0, 1e-5, 1e-5];
        }
        step {
            g = 120.0;
            eps1 = 1.0;
            eps2 = 1.0;
            c_phi = [1e-5, 0.0, 1e-5, 1e-5];
            c_theta = [7.1e4, 0.0, 7.1e4, 7.1e4];
        }
        controller {
            sample_time = 5e-4;
            u_max = 10.0;
            output_hold = "ramp";
        }
    }
}

/// `belt_ramp` as spec text (the TOML reader, an independent path).
const BELT: &str = r#"
[plant]
n = 2
m = 0
d = [1.0]
basis = ["1"]
[observer]
poles = [-150.0, -150.0]
[adaptation]
theta_min  = [-20.0, 0.0, 5.0, -2.0]
theta_max  = [-1.0,  0.0, 40.0, 2.0]
theta_init = [-5.0,  0.0, 15.0, 0.0]
gamma      = [5e5,   0.0, 5e5,  5e5]
[[step]]
g = 150.0
eps1 = 1e-2
eps2 = 1e-2
c_phi = [1e-5, 0.0, 1e-5, 1e-5]
[[step]]
g = 120.0
eps1 = 1.0
eps2 = 1.0
c_phi = [1e-5, 0.0, 1e-5, 1e-5]
c_theta = [7.1e4, 0.0, 7.1e4, 7.1e4]
[controller]
sample_time = 5e-4
u_max = 10.0
output_hold = "ramp"
"#;

#[test]
fn plant_macro_honours_the_ramp_hold_as_the_runtime_does() {
    // The runtime (the spec text, its hold read from it) closes the loop on a
    // 1 Hz, 5 mm sine; the same samples go to the plant! module declared with
    // `output_hold = "ramp"` and to a runtime controller with y_k held.
    let spec = Spec::parse(BELT).unwrap();
    assert_eq!(spec.output_hold, OutputHold::Ramp);
    let ts = belt_ramp::SAMPLE_TIME;
    let runtime_of = |hold| {
        Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max)
            .unwrap()
            .with_output_hold(hold)
    };
    let (mut runtime, mut step) = (runtime_of(spec.output_hold), runtime_of(OutputHold::Step));
    let mut ramp = belt_ramp::Controller::new();
    // The runtime's loop: the class plant with θ = [−a1, −a0, b0, c1] =
    // [−8, 0, 20, 0.4] (a constant load) and a 1 µm encoder.
    let mut plant = ClassPlant::new(&spec.design, &[-8.0, 0.0, 20.0, 0.4], spec.basis.clone());
    let (mut apart, mut us): (f64, Vec<(f64, f64)>) = (0.0, Vec::new());
    for k in 0..600 {
        let t = k as f64 * ts;
        let w = std::f64::consts::TAU;
        let yr = [
            5e-3 * (w * t).sin(),
            5e-3 * w * (w * t).cos(),
            -5e-3 * w * w * (w * t).sin(),
        ];
        let y = (plant.output(t) / 1e-6).round() * 1e-6;
        let a = runtime.step(t, y, &yr).unwrap();
        let b = ramp.step(t, y, &yr).unwrap();
        let c = step.step(t, y, &yr).unwrap();
        plant.advance(t, ts, a.u, 10);
        us.push((a.u, b));
        for i in 0..2 {
            let (x, z) = (runtime.eta()[i], ramp.eta[i]);
            assert!(
                rel_close(x, z, 1e-11, 1e-15),
                "sample {k}: η[{i}] {x} vs {z}"
            );
        }
        assert_eq!(ramp.y_last, y);
        apart = apart.max((b - c.u).abs() / b.abs().max(1e-9));
    }
    // The runtime and the specialised step round the law's sums apart in the
    // last bits (as without the hold), and each one's u feeds its own λ and
    // θ̂: 1e-11 of u's scale over the run.
    let scale = us.iter().fold(0.0f64, |m, (a, _)| m.max(a.abs()));

    for (k, (a, b)) in us.iter().enumerate() {
        assert!(rel_close(*a, *b, 1e-11, scale), "sample {k}: u {a} vs {b}");
    }
    assert!(
        apart > 1e-6,
        "the ramp and step controllers agree ({apart:e})"
    );
}
