//! `arc eval`'s library path against the independent SymPy implementation of
//! the paper (tests/reference/sympy_reference.py: symbolic differentiation, no
//! dual numbers). Plants no issue lists: ρ = 2 and 3, known parameters, a
//! time-dependent basis, a named constant, k given directly, active projection,
//! and bases that read the reference (`yr`, `yr1`, `yr2`, differentiated by
//! SymPy through the flow `y_r^(k)' = y_r^(k+1)`).
//! Tolerance 1e-9 relative (the script's f64 conditioning study shows ≤ 4e-13
//! for these cases), except the ρ = 4 case, whose own f64 conditioning (the
//! script evaluates its expressions in f64 too) is 1.9e-5: 1e-4 there.

use std::path::Path;

use arc::codegen::eval_io::{eval_state, OutputJson, StateJson};
use arc::codegen::spec::Spec;
use serde_json::Value;

use crate::common::rel_close;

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
        let (g, w) = (flat(&got), flat(&want));
        assert_eq!(g.len(), w.len(), "{case}: output sizes");
        for (k, (a, b)) in g.iter().zip(&w).enumerate() {
            assert!(
                rel_close(*a, *b, tol, 1e-12),
                "{case} state {index} entry {k}: {a} vs {b}"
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
    // n = 5, m = 1, l = 1: ρ = 4, three nested dual levels, three known parameters.
    compare_with("rho4_m1_l1", 1e-4);
}
