//! The overflow rule: a spec whose law is not finite even at the design's
//! nominal state is refused by `check`, `gen` and `sim` alike, with the same
//! message naming the field (`check --strict` passed all of these, and `gen`
//! said "the traced law contains the constant inf").

use super::support::{arc, motor_with, scratch, THETA_TRUE};

/// `(edit of motor.toml, field the error names)`.
const NEVER_FINITE: &[(&str, &str, &str)] = &[
    ("g = 200.0", "g = 1e308", "step[1].g = 1e308"),
    ("eps1 = 5e-3", "eps1 = 1e-308", "step[1].eps1 = 1e-308"),
    (
        "theta_min  = [-30.0,",
        "theta_min  = [-1e150,",
        "adaptation.theta_min[0] = -1e150",
    ),
    (
        "c_phi = [1e-5, 0.0, 1e-5,",
        "c_phi = [1e308, 0.0, 1e-5,",
        "step[1].c_phi[0] = 1e308",
    ),
    (
        "\"cos(2*pi*y/P)\"",
        "\"0/0\"",
        "plant.basis[0] = `0/0`: evaluates to NaN",
    ),
    (
        "\"sin(2*pi*y/P)\"",
        "\"ln(0)*y\"",
        "plant.basis[1] = `ln(0)*y`",
    ),
    ("P = 0.06", "P = 1e-320", "constants.P = 1e-320"),
    (
        "theta_min  = [-30.0, 0.0, 10.0,",
        "theta_min  = [-30.0, 0.0, 1e-320,",
        "adaptation.theta_min[2] = 1e-320",
    ),
];

#[test]
fn never_finite_laws_are_refused_alike_by_check_gen_and_sim() {
    let dir = scratch("spec-rule");
    let out = dir.join("out").to_string_lossy().into_owned();
    for &(from, to, field) in NEVER_FINITE {
        let spec = motor_with(&dir, "bad.toml", &[(from, to)]);
        let check = arc(&["check", &spec, "--strict"]);
        let line = check.refused(&[field]).to_string();
        assert!(
            check.stdout.is_empty(),
            "{field}: no report for a refused spec"
        );
        let gen = arc(&["gen", "--lang", "c", &spec, "--out", &out]);
        assert_eq!(gen.refused(&[field]), line, "gen and check disagree");
        let sim = arc(&[
            "sim",
            &spec,
            THETA_TRUE,
            "--duration",
            "0.1",
            "--eval-from",
            "0",
            "--out",
            &out,
        ]);
        assert_eq!(sim.refused(&[field]), line, "sim and check disagree");
        // One error, at the field's line.
        assert_eq!(
            check.stderr.lines().filter(|l| l.contains("error")).count(),
            1,
            "{}",
            check.stderr
        );
    }
}

#[test]
fn a_basis_defined_on_one_side_is_not_refused() {
    // sqrt(y) is NaN for y < 0 and ln(-y) for y > 0: finite at one of the two
    // nominal states, so the rule leaves them to the runtime's refusals.
    let dir = scratch("spec-rule-side");
    for basis in ["\"sqrt(y)\"", "\"ln(-y)\"", "\"1/y\"", "\"ln(t)\""] {
        let spec = motor_with(&dir, "side.toml", &[("\"cos(2*pi*y/P)\"", basis)]);
        let run = arc(&["check", &spec]);
        assert_eq!(run.code, 0, "{basis}: {run:?}");
    }
}

#[test]
fn every_shipped_spec_passes_the_rule() {
    // No false alarm on the specs of the repository: examples, the SymPy
    // reference cases, the benches' designs and the fuzz seeds that parse.
    let root = super::support::root();
    let mut checked = 0;
    for dir in [
        "examples/specs",
        "tests/reference/cases",
        "benches/specs",
        "fuzz/corpus/spec",
    ] {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        for e in entries.flatten() {
            let path = e.path();
            if path.extension().is_some_and(|x| x == "toml") {
                let run = arc(&["check", &path.to_string_lossy()]);
                assert_eq!(run.code, 0, "{}: {}", path.display(), run.stderr);
                checked += 1;
            }
        }
    }
    assert!(checked >= 10, "{checked} specs");
}
