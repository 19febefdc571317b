//! Runtime inputs the controller must refuse, with its state untouched bit
//! for bit: non-finite `t`, `y` or `y_r^(k)`, a `yr` of the wrong length, a
//! time that does not increase, and a law or basis that evaluates to a
//! non-finite value. And saturation does not wind up the λ filter: λ is driven
//! by the applied (limited) `u`, checked against an independent RK4
//! integration of `λ' = A0 λ + e_n u`.

use arc::codegen::spec::Spec;
use arc::core::{Controller, StateError};

use crate::motor_law::motor_spec;

/// Every bit of the controller's state: η, λ, ψ, θ̂ and the last sample time.
fn bits<B: arc::core::Basis>(c: &Controller<B>) -> Vec<u64> {
    let mut v: Vec<u64> = c
        .eta()
        .iter()
        .chain(c.lambda())
        .chain(c.psi())
        .chain(c.theta_hat())
        .map(|x| x.to_bits())
        .collect();
    v.push(c.last_time().map_or(u64::MAX, f64::to_bits));
    v
}

/// The motor controller after 200 closed-loop-like samples (y following a
/// slow sine), so that every state is non-trivial.
fn warmed_up() -> (Controller<arc::codegen::spec::BasisExprs>, f64) {
    let spec = motor_spec();
    let ts = spec.sample_time.expect("sample time");
    let mut ctl = Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max).expect("ctl");
    for k in 0..200 {
        let t = k as f64 * ts;
        let y = 0.01 * (3.0 * t).sin();
        ctl.step(
            t,
            y,
            &[0.011 * (3.0 * t).sin(), 0.033 * (3.0 * t).cos(), 0.0],
        )
        .expect("sample");
    }
    (ctl, 200.0 * ts)
}

#[test]
fn refused_samples_leave_the_state_bit_identical() {
    let (mut ctl, t) = warmed_up();
    let before = bits(&ctl);
    let last = ctl.last_time().expect("accepted samples");
    let ok = [0.0; 3];
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    type Case = (&'static str, f64, f64, Vec<f64>);
    let cases: Vec<Case> = vec![
        ("t NaN", nan, 0.0, ok.to_vec()),
        ("t +∞", inf, 0.0, ok.to_vec()),
        ("t −∞", -inf, 0.0, ok.to_vec()),
        ("y NaN", t, nan, ok.to_vec()),
        ("y −∞", t, -inf, ok.to_vec()),
        ("y_r NaN", t, 0.0, vec![nan, 0.0, 0.0]),
        ("ẏ_r +∞", t, 0.0, vec![0.0, inf, 0.0]),
        ("ÿ_r NaN", t, 0.0, vec![0.0, 0.0, nan]),
        ("yr too short", t, 0.0, vec![0.0, 0.0]),
        ("yr too long", t, 0.0, vec![0.0; 4]),
        ("t equal to the last", last, 0.0, ok.to_vec()),
        ("t before the last", last - 1e-3, 0.0, ok.to_vec()),
        ("t = −0 after t > 0", -0.0, 0.0, ok.to_vec()),
        ("huge y overflows the law", t, 1e300, ok.to_vec()),
    ];
    for (name, t, y, yr) in &cases {
        let err = ctl
            .step(*t, *y, yr)
            .expect_err(&format!("{name}: accepted"));
        match (name, err) {
            (n, StateError::NonFinite { field, .. }) if n.starts_with('t') => {
                assert_eq!(field, "t", "{name}")
            }
            (n, StateError::NonFinite { field, .. })
                if n.starts_with('y') && !n.starts_with("y_r") =>
            {
                assert_eq!(field, "y", "{name}")
            }
            (_, StateError::NonFinite { field, .. }) => assert_eq!(field, "yr", "{name}"),
            (_, StateError::Length { field, .. }) => assert_eq!(field, "yr", "{name}"),
            (_, StateError::TimeNotIncreasing { previous, .. }) => {
                assert_eq!(previous, last, "{name}")
            }
            (_, StateError::NonFiniteLaw { .. }) => {}
            (_, other) => panic!("{name}: unexpected {other}"),
        }
        assert_eq!(bits(&ctl), before, "{name}: the state changed");
    }
    // The refusals leave a usable controller: the next sample is accepted.
    ctl.step(last + 4e-4, 0.0, &ok).expect("next sample");
    assert_ne!(bits(&ctl), before);
}

#[test]
fn an_overflowing_basis_is_refused_without_touching_the_state() {
    // q = exp(y): finite at y = 1, infinite at y = 800 (e^800 > f64::MAX).
    let spec = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/specs/motor.toml"
    ))
    .expect("motor.toml")
    .replacen(
        "basis = [\"cos(2*pi*y/P)\", \"sin(2*pi*y/P)\", \"cos(6*pi*y/P)\", \"sin(6*pi*y/P)\"]",
        "basis = [\"exp(y)\", \"sin(2*pi*y/P)\", \"cos(6*pi*y/P)\", \"sin(6*pi*y/P)\"]",
        1,
    );
    let spec = Spec::parse(&spec).expect("spec");
    let mut ctl = Controller::new(spec.design, spec.basis, 4e-4, spec.u_max).expect("ctl");
    ctl.step(0.0, 1.0, &[0.0; 3]).expect("finite");
    let before = bits(&ctl);
    let err = ctl
        .step(4e-4, 800.0, &[0.0; 3])
        .expect_err("overflow accepted");
    assert!(matches!(err, StateError::NonFiniteLaw { .. }), "{err}");
    assert_eq!(bits(&ctl), before);
}

#[test]
fn saturation_does_not_wind_up_the_lambda_filter() {
    // A large error saturates the motor's 10 V limit; λ must then follow the
    // applied 10 V, not the law's u. Expected λ: RK4 with 4000 sub-steps of
    // λ' = A0 λ + e_n u over one sample (A0 from k = [400, 4e4], the motor's
    // poles −200, −200 by hand), independent of the controller's exact ZOH.
    let spec = motor_spec();
    let ts = 4e-4;
    let mut ctl = Controller::new(spec.design, spec.basis.clone(), ts, Some(10.0)).expect("ctl");
    ctl.step(0.0, 0.0, &[0.0; 3]).expect("first");
    let lam0 = ctl.lambda().to_vec();
    let s = ctl.step(ts, 0.05, &[0.0; 3]).expect("second");
    assert!(
        s.saturated && s.u_law.abs() > 10.0 && s.u.abs() == 10.0,
        "{s:?}"
    );
    let (k1, k2) = (400.0, 4e4);
    let rk4 = |u: f64| {
        let f = |l: [f64; 2]| [-k1 * l[0] + l[1], -k2 * l[0] + u];
        let mut l = [lam0[0], lam0[1]];
        let n = 4000;
        let h = ts / n as f64;
        for _ in 0..n {
            let a = f(l);
            let b = f([l[0] + 0.5 * h * a[0], l[1] + 0.5 * h * a[1]]);
            let c = f([l[0] + 0.5 * h * b[0], l[1] + 0.5 * h * b[1]]);
            let d = f([l[0] + h * c[0], l[1] + h * c[1]]);
            for i in 0..2 {
                l[i] += h / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]);
            }
        }
        l
    };
    let applied = rk4(s.u);
    let unlimited = rk4(s.u_law);
    for i in 0..2 {
        let got = ctl.lambda()[i];
        assert!(
            (got - applied[i]).abs() <= 1e-9 * applied[i].abs().max(1e-12),
            "λ[{i}] = {got} vs {} (applied u)",
            applied[i]
        );
        assert!((got - unlimited[i]).abs() > 1e-3 * unlimited[i].abs());
    }
}

/// `step_into` (into one reused `Sample`) is `step`, and `step_u` (the lean
/// sample: the control only, on the step tape) is `step` to rounding: three
/// copies of the motor controller, one stepped with each, along a run whose
/// y swings widely enough to saturate ±10 V on some samples and that
/// includes refused samples (a NaN y, a time that does not increase,
/// y = 1e300), give the same errors, saturation flags and (`step_into`)
/// every output and state bit on every sample; `step_u`'s `u_law` and state
/// stay within a relative 1e-12 of `step`'s (the two tapes group the
/// factored sums differently: a few ulps per sample, which an open-loop run
/// does not amplify).
#[test]
fn the_lean_step_is_the_full_step_without_its_outputs() {
    let (full, t0) = warmed_up();
    let mut lean = full.clone();
    let mut into = full.clone();
    let mut slot = arc::core::Sample::zeros();
    let mut full = full;
    let ts = 4e-4;
    let (mut saturated, mut refused) = (0, 0);
    for k in 0..600 {
        let t = t0 + k as f64 * ts;
        let y = 0.02 * (40.0 * t).sin();
        let yr = [0.011 * (3.0 * t).sin(), 0.033 * (3.0 * t).cos(), 0.0];
        let (t, y) = match k {
            100 => (t, f64::NAN),
            200 => (t - 10.0 * ts, y),
            300 => (t, 1e300),
            _ => (t, y),
        };
        let a = full.step(t, y, &yr);
        let b = lean.step_u(t, y, &yr);
        let c = into.step_into(t, y, &yr, &mut slot);
        assert_eq!(
            a.as_ref().err(),
            c.as_ref().err(),
            "step_into at sample {k}"
        );
        if let Ok(a) = &a {
            // Every output, the entries past ρ and dim θ included.
            assert_eq!(format!("{a:?}"), format!("{slot:?}"), "sample {k}");
            let all = |s: &arc::core::Sample| {
                let l = &s.law;
                let mut v = vec![s.u, s.u_law, l.u];
                v.extend(l.z.iter().chain(&l.alpha).chain(&l.k_s).chain(&l.tau));
                v.extend(l.theta_hat_dot.iter().chain(l.phi.iter().flatten()));
                v.into_iter().map(f64::to_bits).collect::<Vec<_>>()
            };
            assert_eq!(all(a), all(&slot), "step_into's outputs at sample {k}");
        }
        assert_eq!(
            bits(&full),
            bits(&into),
            "step_into's state after sample {k}"
        );
        let near = |x: f64, y: f64| (x - y).abs() <= 1e-12 * x.abs().max(y.abs()).max(1e-300);
        match (a, b) {
            (Ok(a), Ok(b)) => {
                assert!(near(a.u, b.u), "u at sample {k}: {} vs {}", a.u, b.u);
                assert!(near(a.u_law, b.u_law), "u_law at sample {k}");
                assert_eq!(a.saturated, b.saturated, "saturation at sample {k}");
                saturated += usize::from(a.saturated);
            }
            (Err(a), Err(b)) => {
                assert_eq!(a, b, "error at sample {k}");
                refused += 1;
            }
            (a, b) => panic!("sample {k}: step {a:?}, step_u {b:?}"),
        }
        let state = |c: &arc::core::Controller<_>| -> Vec<f64> {
            c.eta()
                .iter()
                .chain(c.lambda())
                .chain(c.psi())
                .chain(c.theta_hat())
                .copied()
                .collect()
        };
        for (j, (x, y)) in state(&full).iter().zip(state(&lean)).enumerate() {
            // θ̂ moves by Γτ·T_s from values of order 1e1: its rounding is
            // relative to its own size, not to the step.
            assert!(near(*x, y), "state entry {j} after sample {k}: {x} vs {y}");
        }
    }
    assert_eq!(refused, 3, "the three refused samples");
    assert!(
        saturated > 0,
        "no sample saturated: the comparison misses the limit"
    );
}
