//! A basis function that overflows at a sample: every step — the runtime
//! `Controller::step`, the generated Rust `Controller::step` and the generated
//! C `NAME_step` — refuses the sample, leaves its state (and the C `*u`)
//! bit-identical, and accepts the next good sample.
//!
//! Which refusal comes out is pinned too. The steps evaluate the law first and
//! check `q(y, t)` after it (`NONFINITE_BASIS` / `StepError::NonFiniteBasis`,
//! the runtime's `NonFiniteLaw { what: "basis q(y, t)" }`). But a non-finite
//! `q_j` always reaches `u` before that check: the law reads `q` through the
//! ψ filter's derivative `ψ_j' = A0 ψ_j + d q_j` in `α̇_(i−1)c`, and with
//! `d = [0_(n−l−1); d_l … d_0]`, `d_l ≠ 0`, the first stage that sees it is
//! `n − l ≤ ρ`; `θ̂_j · ∞` is `±∞` or `NaN` even when `θ̂_j = 0` (the θ̂
//! entries are inputs of the generated law, never folded, known or not). So
//! the answer is `NONFINITE_LAW` / `NonFiniteLaw` — even here, where `c_1` is
//! known to be 0 (`tests/it/exp_basis.toml`) — and the basis check behind it
//! is a second line that no input of a valid spec reaches. The tests say so by
//! asserting the code: if an emitter ever stops reading `q` through the law,
//! the basis check becomes the one that answers and these tests point at it.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::{Controller, StateError};

arc::derive::from_spec!("tests/it/exp_basis.toml", name = exp_gen);

fn spec() -> Spec {
    Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/it/exp_basis.toml"))
        .expect("exp_basis.toml")
}

/// y = 800: exp(y) > f64::MAX.
const OVERFLOW: f64 = 800.0;

#[test]
fn runtime_and_generated_rust_refuse_an_overflowing_basis() {
    let spec = spec();
    let ts = spec.sample_time.expect("sample time");
    let mut ctl = Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max).expect("ctl");
    let mut gen = exp_gen::Controller::new();
    let yr = [0.5, 0.0, 0.0];
    for k in 0..20 {
        let (t, y) = (k as f64 * ts, 0.01 * k as f64);
        let u = ctl.step(t, y, &yr).expect("runtime").u;
        let g = gen.step(t, y, &yr).expect("generated");
        assert!(
            (u - g).abs() <= 1e-12 * u.abs().max(1.0),
            "sample {k}: {u} vs {g}"
        );
    }
    let t = 20.0 * ts;
    let (rt_before, gen_before) = (format!("{ctl:?}"), gen);
    match ctl.step(t, OVERFLOW, &yr) {
        Err(StateError::NonFiniteLaw { .. }) => {}
        other => panic!("runtime: {other:?}"),
    }
    assert_eq!(
        gen.step(t, OVERFLOW, &yr),
        Err(exp_gen::StepError::NonFiniteLaw),
        "the law reads q(y, t) before the step's basis check (module docs)"
    );
    assert_eq!(format!("{ctl:?}"), rt_before, "runtime state changed");
    assert_eq!(gen, gen_before, "generated state changed");
    let u = ctl.step(t, 0.2, &yr).expect("runtime after").u;
    let g = gen.step(t, 0.2, &yr).expect("generated after");
    assert!((u - g).abs() <= 1e-12 * u.abs().max(1.0), "{u} vs {g}");
}

#[test]
fn generated_c_refuses_an_overflowing_basis() {
    let spec = spec();
    let ts = spec.sample_time.expect("sample time");
    let model = crate::generated_c::spec_model("exp_basis", &spec);
    let Some(exe) = crate::generated_c::build(&model) else {
        return;
    };
    let yr = [0.5, 0.0, 0.0];
    let mut input = String::new();
    for k in 0..20 {
        input +=
            &crate::generated_c::line("S", &[k as f64 * ts, 0.01 * k as f64, yr[0], yr[1], yr[2]]);
    }
    let t = 20.0 * ts;
    input += &crate::generated_c::line("S", &[t, OVERFLOW, yr[0], yr[1], yr[2]]);
    input += &crate::generated_c::line("S", &[t, 0.2, yr[0], yr[1], yr[2]]);
    let got = crate::generated_c::run(&exe, &input);
    assert_eq!(got.len(), 22);
    let t_last = crate::generated_c::t_last_index(&spec.design);
    let state = |row: &[f64]| -> Vec<u64> { row[2..=t_last].iter().map(|v| v.to_bits()).collect() };
    assert!(
        got[..20].iter().all(|r| r[0] == 0.0),
        "good samples refused"
    );
    // NAME_NONFINITE_LAW = 2 (the law reads q first; module docs), *u untouched.
    assert_eq!(got[20][0], 2.0, "code for the overflowing sample");
    assert_eq!(got[20][1], 12345.0, "*u written");
    assert_eq!(state(&got[20]), state(&got[19]), "C state changed");
    assert_eq!(got[21][0], 0.0, "the next good sample refused");
}
