//! The emitters' rewrites (`arc::codegen::emit::opt`: factored sums of
//! products, shared harmonics, reciprocals and pairs) change the rounding of
//! the printed law, so the law the emitters print is checked here as a
//! program: against the runtime controller (the same generic recursion on
//! `f64`) within 10⁻¹² relative on random states of the motor and of ρ = 3…6
//! designs, and on the motor against the hand-derived closed form of
//! `motor_closed_form.rs` — an independent derivation. The generated C and
//! Rust are checked against the runtime with the same bound in
//! `generated_c.rs` and `generated_rust.rs`.

use arc::codegen::emit::opt::Passes;
use arc::codegen::emit::{c, rust, Model};
use arc::codegen::graph::{Instr, Unary};
use arc::core::{Basis, Design};

use crate::common::{
    deep_design, random_input, rel_close, small_design, with_big_stack, Rng, TimeBasis,
};
use crate::generated::{flat_input, runtime_output};
use crate::motor_closed_form::{motor_law_with, random_motor_state, MotorConstants, MotorGains};
use crate::motor_law::motor_spec;

/// The printed law against the runtime on 20 random states; the printed law's
/// size against the traced one's.
fn printed_law_equals_runtime<B: Basis>(design: &Design, basis: &B, seed: u64) -> (usize, usize) {
    let model = Model::new("law", design, basis, 1e-3, None, "test").expect("model");
    let layout = model.traced.layout;
    let mut rng = Rng(seed);
    for _ in 0..20 {
        let x = random_input(design, &mut rng);
        let want = runtime_output(design, basis, &x);
        let got = model.law.eval(&flat_input(&layout, &x));
        for (j, (a, b)) in got[..layout.q_out()].iter().zip(&want).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, 1e-12),
                "output {j}: printed law {a} vs runtime {b}"
            );
        }
    }
    (model.law.len(), model.traced.law.len())
}

#[test]
fn printed_laws_equal_the_runtime_within_1e_12() {
    let spec = motor_spec();
    let (opt, traced) = printed_law_equals_runtime(&spec.design, &spec.basis, 41);
    // The motor: 367 traced instructions, about 200 printed.
    assert!(2 * opt < traced + traced / 5, "motor: {opt} of {traced}");
    let (opt, traced) = printed_law_equals_runtime(&small_design(3, 0, 0, false), &TimeBasis, 42);
    assert!(2 * opt < traced, "rho 3: {opt} of {traced}");
    let (opt, traced) = printed_law_equals_runtime(&small_design(4, 0, 0, true), &TimeBasis, 43);
    assert!(2 * opt < traced, "rho 4: {opt} of {traced}");
    printed_law_equals_runtime(&small_design(4, 1, 1, true), &TimeBasis, 44);
}

#[test]
fn deep_printed_laws_equal_the_runtime_within_1e_12() {
    with_big_stack(|| {
        printed_law_equals_runtime(&deep_design(5, &[2, 4]), &TimeBasis, 45);
        printed_law_equals_runtime(&deep_design(6, &[2]), &TimeBasis, 46);
    });
}

#[test]
fn printed_motor_law_equals_the_hand_derived_closed_form() {
    // Every output of the law (u, z, α, τ; θ̂' is the projection, printed
    // apart) on the closed form's realistic states.
    let spec = motor_spec();
    let model =
        Model::new("motor", &spec.design, &spec.basis, 4e-4, Some(10.0), "test").expect("model");
    let consts = MotorConstants::new(&MotorGains::practical());
    for seed in 1..=64 {
        let s = random_motor_state(seed);
        let mut inp = vec![s.t, s.y];
        inp.extend_from_slice(&s.eta);
        inp.extend_from_slice(&s.lambda);
        inp.extend(s.psi.iter().flatten());
        inp.extend_from_slice(&s.theta_hat);
        inp.extend_from_slice(&s.yr);
        let got = model.law.eval(&inp);
        let cf = motor_law_with(&consts, &s);
        let mut want = vec![cf.u];
        want.extend_from_slice(&cf.z);
        want.extend_from_slice(&cf.alpha);
        want.extend_from_slice(&cf.tau);
        for (j, (a, b)) in got.iter().zip(&want).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, 1e-12),
                "state {seed}, output {j}: printed law {a} vs closed form {b}"
            );
        }
    }
    // The four basis functions from one sin and one cos (harmonics of 2πy/P).
    let trig = |f: Unary| {
        model
            .law
            .instrs
            .iter()
            .filter(|i| matches!(i, Instr::Unary(u, _) if *u == f))
            .count()
    };
    assert_eq!((trig(Unary::Sin), trig(Unary::Cos)), (1, 1));
    // As traced: one sin and one cos per harmonic.
    let plain = model.with_passes(Passes::NONE);
    assert_eq!(plain.law, plain.traced.law);
}

#[test]
fn deep_laws_are_printed_in_parts() {
    // ρ = 4: several functions sharing a work array (the agreement tests run
    // this code: `generated_c.rs` compiles it with -pedantic, and
    // `generated_rust.rs`'s rho4 module is the same emitter's).
    let model = Model::new(
        "rho4",
        &small_design(4, 0, 0, true),
        &TimeBasis,
        1e-3,
        None,
        "t",
    )
    .expect("model");
    let src = c::emit(&model);
    assert!(
        src.source
            .matches("static ARC_NOINLINE void arc_law_")
            .count()
            >= 2
    );
    let items = rust::items(&model);
    assert!(items.contains("fn law_part_1(") && items.contains("const WORK_LEN: usize"));
    // Registers are reused: far fewer declared than instructions printed.
    let declared = src.source.matches("double r").count();
    assert!(declared * 10 < model.law.len(), "{declared} declarations");
}
