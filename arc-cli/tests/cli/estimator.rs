//! The spec's `[estimator]` through the command line: `arc sim` runs it (and
//! `--no-estimator` does not), `arc check` prints it and checks it at its
//! `--sample-time`, `arc gen` says it is not generated (on standard error
//! and in the file's header).

use super::support::{arc, root, scratch};

/// The flagship's ARC1 spec (it has an `[estimator]`).
fn arc1() -> String {
    root()
        .join("examples/specs/motor-friction.toml")
        .to_string_lossy()
        .into_owned()
}

/// `final θ̂ = [...]` of an `arc sim` run.
fn final_theta(stdout: &str) -> Vec<f64> {
    let line = stdout
        .lines()
        .find_map(|l| l.strip_prefix("final θ̂ = ["))
        .expect("a final θ̂ line");
    line.trim_end_matches(']')
        .split(',')
        .map(|v| v.trim().parse().expect("a number"))
        .collect()
}

#[test]
fn arc_sim_runs_the_estimator_and_no_estimator_does_not() {
    // The class plant with the spec's theta_true (b0 = 50, b̂0(0) = 25), 3 s
    // of the 1 Hz sine: the estimator takes b̂0 most of the way; the direct
    // law alone leaves it near 25.
    let dir = scratch("est-sim");
    let spec = arc1();
    let (a, b) = (dir.join("on"), dir.join("off"));
    let (a, b) = (a.to_string_lossy(), b.to_string_lossy());
    let on = arc(&["sim", &spec, "--duration", "3", "--out", &a]);
    let off = arc(&[
        "sim",
        &spec,
        "--duration",
        "3",
        "--no-estimator",
        "--out",
        &b,
    ]);
    assert_eq!((on.code, off.code), (0, 0), "{on:?}\n{off:?}");
    assert!(on.stdout.contains("estimator: on"), "{}", on.stdout);
    assert!(off.stdout.contains("estimator: off"), "{}", off.stdout);
    let (b_on, b_off) = (final_theta(&on.stdout)[2], final_theta(&off.stdout)[2]);
    assert!((b_on - 50.0).abs() < 0.25 * 50.0, "with: b̂0 = {b_on}");
    assert!((b_off - 50.0).abs() > 0.4 * 50.0, "without: b̂0 = {b_off}");
}

#[test]
fn arc_check_prints_the_estimator_and_checks_it_at_the_sample_time() {
    let spec = arc1();
    let run = arc(&["check", &spec]);
    assert_eq!(run.code, 0, "{run:?}");
    assert!(
        run.stdout
            .contains("estimator: least squares beside the direct adaptation"),
        "{}",
        run.stdout
    );
    // T_f = 2 s: at a sample time of 3 s the forgetting factor is negative.
    let bad = arc(&["check", &spec, "--sample-time", "3"]);
    bad.refused(&["estimator.forgetting_time = 2", "T_s = 3 s"]);
}

#[test]
fn arc_gen_says_the_estimator_is_not_generated() {
    let dir = scratch("est-gen");
    let out = dir.join("out").to_string_lossy().into_owned();
    let run = arc(&["gen", "--lang", "rust", &arc1(), "--out", &out]);
    assert_eq!(run.code, 0, "{run:?}");
    assert!(
        run.stderr
            .contains("the [estimator] table is not generated"),
        "{}",
        run.stderr
    );
}
