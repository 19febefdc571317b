//! Every flag and spec value that sizes work is bounded: each of these asked
//! for hours of work or terabytes of memory on the unhardened `arc` (an abort
//! with "memory allocation of 2e13 bytes failed", or a loop without end) and
//! is now refused at once with the setting named.

use super::support::{arc, motor, motor_with, scratch, THETA_TRUE};

fn sim(extra: &[&str]) -> super::support::Run {
    let out = scratch("bounds-sim").join("out");
    let out = out.to_string_lossy().into_owned();
    let mut args = vec!["sim", "MOTOR", THETA_TRUE, "--out", &out];
    let m = motor();
    args[1] = &m;
    args.extend_from_slice(extra);
    arc(&args)
}

#[test]
fn sim_refuses_a_duration_beyond_the_sample_limit() {
    // 1e9 s at 4e-4 s: 2.5e12 samples (main reserved 2e13 bytes and aborted);
    // 1e5 s: 2.5e8, beyond the 1e8 limit.
    for duration in ["1e9", "1e5"] {
        sim(&["--duration", duration]).refused(&["samples, more than the 1e8", "duration"]);
    }
}

#[test]
fn sim_refuses_a_sample_time_flag_that_asks_for_too_many_samples() {
    sim(&["--sample-time", "1e-12"]).refused(&["1e-12 s", "samples, more than"]);
}

#[test]
fn sim_refuses_a_spec_sample_time_whose_sample_count_overflows() {
    // 5e-324 made the step count saturate at usize::MAX: a loop without end.
    let dir = scratch("bounds-spec-ts");
    for ts in ["1e-308", "5e-324"] {
        let spec = motor_with(
            &dir,
            "ts.toml",
            &[("sample_time = 4e-4", &format!("sample_time = {ts}"))],
        );
        let out = dir.join("out").to_string_lossy().into_owned();
        arc(&["sim", &spec, THETA_TRUE, "--out", &out]).refused(&["samples, more than"]);
    }
}

#[test]
fn sim_refuses_absurd_substeps() {
    sim(&["--substeps", "1000000000"])
        .refused(&["1000000000 RK4 sub-steps", "between 1 and 10000"]);
    sim(&["--substeps", "0"]).refused(&["--substeps", "≥ 1"]);
    // 10⁴ sub-steps are allowed per sample, but not over 2000 s at 4e-4 s:
    // 5e6 samples × 1e4 = 5e10 RK4 steps, beyond the 1e10 limit.
    sim(&["--substeps", "10000", "--duration", "2000"]).refused(&["RK4 steps, more than"]);
}

#[test]
fn check_refuses_nominal_runs_that_are_too_long() {
    let m = motor();
    arc(&["check", &m, "--sample-time", "1e-12"]).refused(&["nominal run", "samples, more than"]);
    // Within the simulator's limit, but each sample keeps its κ terms.
    arc(&["check", &m, "--sample-time", "4e-4", "--duration", "1000"])
        .refused(&["nominal run", "at most 1000000"]);
}

#[test]
fn identify_refuses_absurd_hold_substeps() {
    let dir = scratch("bounds-hold");
    let csv = dir.join("d.csv");
    std::fs::write(&csv, "t,u,y\n0,0,0\n0.0004,0,0\n0.0008,0,0\n").expect("csv");
    let csv = csv.to_string_lossy().into_owned();
    arc(&["identify", &motor(), &csv, "--hold", "linear:1000000000"])
        .refused(&["--hold linear:1000000000", "at most 1000"]);
}

#[test]
fn endless_inputs_are_refused_after_a_bounded_read() {
    if !std::path::Path::new("/dev/zero").exists() {
        return;
    }
    let m = motor();
    arc(&["check", "/dev/zero"]).refused(&["/dev/zero", "larger than 1048576 bytes"]);
    // NUL is not JSON: refused at the first byte.
    arc(&["eval", &m, "/dev/zero"]).refused(&["/dev/zero", "state 1", "expected value"]);
    arc(&["identify", &m, "/dev/zero"])
        .refused(&["/dev/zero", "line 1 is longer than 65536 bytes"]);
}

#[test]
fn a_long_sim_shows_progress_and_keeps_a_bounded_trace() {
    // 60 s at 4e-4 s = 1.5e5 samples: above the progress threshold (1e5) and
    // the trace's 1e5 rows, so progress goes to stderr every 10 % and
    // trace.csv keeps one sample in 2. The metrics still cover every sample.
    let dir = scratch("bounds-long");
    let out = dir.join("out");
    let o = out.to_string_lossy().into_owned();
    let m = motor();
    let run = super::support::arc_limited(
        &["sim", &m, THETA_TRUE, "--duration", "60", "--out", &o],
        None,
        std::time::Duration::from_secs(600),
    );
    assert_eq!(run.code, 0, "{run:?}");
    let progress: Vec<&str> = run
        .stderr
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .collect();
    assert_eq!(progress.len(), 10, "{}", run.stderr);
    assert!(
        progress[9].contains("150000 of 150000 samples"),
        "{}",
        progress[9]
    );
    assert!(
        run.stdout
            .contains("150000 samples: trace.csv and the figures keep one in 2"),
        "{}",
        run.stdout
    );
    let csv = std::fs::read_to_string(out.join("trace.csv")).expect("trace.csv");
    assert_eq!(
        csv.lines().count(),
        75_001,
        "header + every 2nd of 1.5e5 samples"
    );
}

#[test]
fn eval_refuses_a_state_longer_than_its_limit() {
    // An endless JSON array (2 MB and counting): read up to the 1 MiB limit only.
    let mut input = String::from("{\"t\": 0, \"eta\": [");
    while input.len() < 2 << 20 {
        input.push_str("0.125, ");
    }
    let run = super::support::arc_limited(
        &["eval", &motor(), "-"],
        Some(input.into_bytes()),
        std::time::Duration::from_secs(60),
    );
    run.refused(&["state 1 (from line 1) is longer than 1048576 bytes"]);
}
