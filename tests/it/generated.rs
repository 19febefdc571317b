//! The traced law (the generic recursion run on the symbolic scalar, then
//! scheduled as straight-line code) against the runtime law on f64 — two runs
//! of the same generic source on different scalars, so any difference comes
//! from the tracer: folding, simplification, sharing, scheduling. Expected
//! values are the runtime's, which the SymPy reference and the hand-derived
//! motor closed form check independently (reference.rs, motor_closed_form.rs).

use arc::codegen::graph::trace::{trace_law, Layout};
use arc::codegen::graph::ProgramBasis;
use arc::core::law::evaluate;
use arc::core::stage::StageInput;
use arc::core::{Basis, Design};

use crate::common::{
    deep_design, random_input, rel_close, small_design, with_big_stack, Rng, TimeBasis,
};
use crate::motor_law::motor_spec;

/// The flat `in` vector of the generated `eval` for a stage input.
pub fn flat_input(layout: &Layout, x: &StageInput<f64>) -> Vec<f64> {
    let (n, p, dim, rho) = (layout.n, layout.p, layout.dim, layout.rho);
    let mut v = vec![x.t, x.y];
    v.extend_from_slice(&x.eta[..n]);
    v.extend_from_slice(&x.lambda[..n]);
    v.extend_from_slice(&x.psi[..p * n]);
    v.extend_from_slice(&x.theta[..dim]);
    v.extend_from_slice(&x.yr[..=rho]);
    assert_eq!(v.len(), layout.in_len());
    v
}

/// The runtime's `[u, z, α, τ, θ̂']` in the generated `out` order.
pub fn runtime_output<B: Basis>(design: &Design, basis: &B, x: &StageInput<f64>) -> Vec<f64> {
    let (rho, dim) = (design.rho(), design.dim_theta());
    let law = evaluate(design, basis, x).expect("admissible state");
    let mut v = vec![law.u];
    v.extend_from_slice(&law.z[..rho]);
    v.extend_from_slice(&law.alpha[..rho]);
    v.extend_from_slice(&law.tau[..dim]);
    v.extend_from_slice(&law.theta_hat_dot[..dim]);
    v
}

fn traced_equals_runtime<B: Basis>(design: &Design, basis: &B, seed: u64) {
    let traced = trace_law(design, &ProgramBasis::trace(basis).expect("basis")).expect("trace");
    let layout = traced.layout;
    let mut rng = Rng(seed);
    for _ in 0..20 {
        let x = random_input(design, &mut rng);
        let want = runtime_output(design, basis, &x);
        let got = traced.law.eval(&flat_input(&layout, &x));
        // The traced program has no projection: compare u, z, α, τ; then q.
        assert_eq!(got.len(), layout.q_out() + layout.p);
        for (j, (a, b)) in got[..layout.q_out()].iter().zip(&want).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, 1e-12),
                "output {j}: traced {a} vs runtime {b}"
            );
        }
        let mut q = vec![0.0; layout.p];
        basis.eval(x.y, x.t, &arc::core::basis_reference(&x.yr), &mut q);
        for (j, (a, b)) in got[layout.q_out()..].iter().zip(&q).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, 1e-12),
                "q_{}: traced {a} vs basis {b}",
                j + 1
            );
        }
    }
}

#[test]
fn traced_motor_law_equals_the_runtime() {
    let spec = motor_spec();
    traced_equals_runtime(&spec.design, &spec.basis, 11);
}

#[test]
fn traced_rho3_and_rho4_laws_equal_the_runtime() {
    traced_equals_runtime(&small_design(3, 0, 0, false), &TimeBasis, 12);
    traced_equals_runtime(&small_design(4, 1, 1, true), &TimeBasis, 13);
    traced_equals_runtime(&small_design(4, 0, 0, true), &TimeBasis, 14);
}

#[test]
fn traced_rho6_law_equals_the_runtime() {
    // The runtime side needs more than a test thread's stack at this depth.
    with_big_stack(|| traced_equals_runtime(&deep_design(6, &[2]), &TimeBasis, 15));
}
