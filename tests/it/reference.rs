//! `arc eval`'s library path against the independent SymPy implementation of
//! the paper (tests/reference/sympy_reference.py: symbolic differentiation, no
//! dual numbers). Plants no issue lists: ρ = 2 and 3, known parameters, a
//! time-dependent basis, a named constant, k given directly, active projection,
//! ρ = 4, and bases that read the reference (`yr`, `yr1`, `yr2`, differentiated
//! by SymPy through the flow `y_r^(k)' = y_r^(k+1)`). Every output of `arc
//! eval` is compared at 1e-9 relative (the script's f64 conditioning study — its plain-f64 evaluation of the same expressions
//! against the 40-digit values — shows ≤ 1.2e-12 for these cases), and so is
//! `α̇_(i−1)c`, the derivative along the calculable dynamics that stage i
//! differentiates — the one quantity `arc eval` does not print, from the
//! script's `sympy.diff` against the recursion's own jet. The ρ = 4 case's own
//! f64 conditioning is 1.0e-8 (the runtime is 1.2e-8 from the 40-digit values
//! at worst): 5e-8 there, four orders below the 1e-4 its former states (u up
//! to 8·10¹⁵) needed.
//!
//! The golden states lie near the tracking manifold (z_i = O(0.1), filter
//! states scaled by A0⁻ⁿ) where the law is sane: every |u| and k_is below
//! 10⁵ (asserted here), so that a 1e-9 comparison sees every term — a
//! dropped robust term or a wrong gain moves u by far more.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::stage::stage_jet;
use arc_cli::eval_io::{eval_state, stage_input, OutputJson, StateJson};
use serde_json::Value;

use crate::common::rel_close;

/// Golden states must be sane: |u| and every k_is at most this.
const SANE: f64 = 1e5;

fn cases_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/cases")
}

fn compare(case: &str) {
    compare_with(case, 1e-9);
}

fn compare_with(case: &str, tol: f64) {
    let spec = Spec::from_path(&cases_dir().join(format!("{case}.toml"))).expect("spec");
    let lines =
        std::fs::read_to_string(cases_dir().join(format!("{case}.jsonl"))).expect("golden data");
    let mut count = 0;
    for (index, line) in lines.lines().filter(|l| !l.trim().is_empty()).enumerate() {
        let v: Value = serde_json::from_str(line).expect("json");
        let state: StateJson = serde_json::from_value(v["state"].clone()).expect("state");
        let want: OutputJson = serde_json::from_value(v["expected"].clone()).expect("expected");
        let got = eval_state(&spec, &state, index + 1).expect("eval");
        let flat = |o: &OutputJson| {
            let mut f = vec![o.u];
            f.extend(&o.z);
            f.extend(&o.alpha);
            o.phi.iter().for_each(|p| f.extend(p));
            f.extend(&o.k_s);
            f.extend(&o.tau);
            f.extend(&o.theta_hat_dot);
            f
        };
        assert!(
            want.u.abs() <= SANE && want.k_s.iter().all(|k| k.abs() <= SANE),
            "{case} state {index}: not a sane state (u = {}, k_s = {:?})",
            want.u,
            want.k_s
        );
        let (g, w) = (flat(&got), flat(&want));
        assert_eq!(g.len(), w.len(), "{case}: output sizes");
        for (k, (a, b)) in g.iter().zip(&w).enumerate() {
            assert!(
                rel_close(*a, *b, tol, 1e-12),
                "{case} state {index} entry {k}: {a} vs {b}"
            );
        }
        // α̇_(i−1)c, i = 2..ρ, against the script's symbolic derivative.
        let acd: Vec<f64> = serde_json::from_value(v["alpha_dot_c"].clone()).expect("alpha_dot_c");
        assert_eq!(acd.len(), spec.design.rho() - 1, "{case}: α̇c count");
        let x = stage_input(&spec, &state).expect("stage input");
        for (i, want) in acd.iter().enumerate() {
            let got = stage_jet(&spec.design, &spec.basis, i + 1, &x).dot_c;
            assert!(
                rel_close(got, *want, tol, 1e-12),
                "{case} state {index}: α̇_{}c = {got} vs SymPy {want}",
                i + 1
            );
        }
        // The projection decisions must agree exactly (zero vs non-zero).
        for (a, b) in got.theta_hat_dot.iter().zip(&want.theta_hat_dot) {
            assert_eq!(
                *a == 0.0,
                *b == 0.0,
                "{case} state {index}: projection differs"
            );
        }
        count += 1;
    }
    assert_eq!(count, 5, "{case}: five states");
}

#[test]
fn rho2_known_parameter() {
    compare("rho2_known");
}

#[test]
fn rho3_time_dependent_basis() {
    compare("rho3_timebasis");
}

#[test]
fn rho3_known_parameters_k_given() {
    compare("rho3_known");
}

#[test]
fn rho2_active_projection() {
    compare("rho2_projection");
}

#[test]
fn rho3_known_high_frequency_gain_no_basis() {
    // b_m known (θ_min,n = θ_max,n), p = 0, l = 0 < n − 2 (d padded), Γ = 0 on −a2.
    compare("rho3_bm_known_p0");
}

#[test]
fn rho2_basis_reading_the_reference() {
    // q = [tanh(ẏ_r/V_S), 1, sin(y)·ÿ_r + cos(y_r)]: α̇_1c carries q with ÿ_r.
    compare("rho2_reference");
}

#[test]
fn rho3_basis_reading_the_reference() {
    // q = [tanh(ẏ_r/V_S) + ÿ_r·y, cos(w t + y_r)·atan(y)]: stage 3 differentiates
    // q along the flow, where ÿ_r has the tangent y_r^(3).
    compare("rho3_reference");
}

#[test]
fn rho4_with_numerator_and_padded_d() {
    // n = 5, m = 1, l = 1: ρ = 4, three nested dual levels, three known
    // parameters; its f64 conditioning is 1.0e-8 (module docs).
    compare_with("rho4_m1_l1", 5e-8);
}
