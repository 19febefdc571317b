//! `arc eval`'s library path against the independent SymPy implementation of
//! the paper (tests/reference/sympy_reference.py: symbolic differentiation, no
//! dual numbers). Plants no issue lists: ρ = 2 and 3, known parameters, a
//! time-dependent basis, a named constant, k given directly, active projection.
//! Tolerance 1e-9 relative (the script's f64 conditioning study shows ≤ 3e-12).

use std::path::Path;

use arc::codegen::eval_io::{eval_state, OutputJson, StateJson};
use arc::codegen::spec::Spec;
use serde_json::Value;

use crate::common::rel_close;

fn cases_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/cases")
}

fn compare(case: &str) {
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
                rel_close(*a, *b, 1e-9, 1e-12),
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
