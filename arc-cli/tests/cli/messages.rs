//! Messages that said the wrong thing, or too much: each now names what is
//! wrong, briefly, and results that would be empty or infinite are errors.

use super::support::{arc, motor, motor_with, scratch, THETA_TRUE};

/// A recorded motor run (PRBS on a 2 Hz sine, 3 s) for `arc identify`.
fn record(dir: &std::path::Path) -> String {
    let csv = dir.join("run.csv").to_string_lossy().into_owned();
    let out = dir.join("sim").to_string_lossy().into_owned();
    let m = motor();
    let run = arc(&[
        "sim",
        &m,
        THETA_TRUE,
        "--amplitude",
        "0.1",
        "--frequency",
        "2",
        "--excite",
        "prbs",
        "--excite-f1",
        "40",
        "--duration",
        "3",
        "--eval-from",
        "1",
        "--quantum",
        "1e-6",
        "--record",
        &csv,
        "--out",
        &out,
    ]);
    assert_eq!(run.code, 0, "{run:?}");
    csv
}

/// `arc identify`'s output without its timing line.
fn untimed(s: &str) -> String {
    s.lines()
        .filter(|l| !l.starts_with("# time:"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn huge_values_are_printed_in_exponent_form_not_300_digits() {
    // Large but valid (the law stays finite at the nominal state): printed
    // with `{}`, 1e25 is 26 digits, 1e300 is 301.
    let dir = scratch("msg-digits");
    let spec = motor_with(
        &dir,
        "g.toml",
        &[
            ("gamma      = [1e6,", "gamma      = [1e25,"),
            (
                "theta_max  = [-1.5,  0.0, 80.0,  10.0,",
                "theta_max  = [-1.5,  0.0, 80.0,  1e30,",
            ),
            ("u_max = 10.0", "u_max = 1e300"),
        ],
    );
    let run = arc(&["check", &spec]);
    assert_eq!(run.code, 0, "{run:?}");
    let longest = run
        .stdout
        .split(|c: char| !c.is_ascii_digit())
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest < 20, "a {longest}-digit number in:\n{}", run.stdout);
    assert!(run.stdout.contains("1e300"), "{}", run.stdout);
}

#[test]
fn a_huge_csv_cell_is_quoted_in_part() {
    let dir = scratch("msg-cell");
    let csv = dir.join("d.csv");
    std::fs::write(
        &csv,
        format!("t,u,y\n0,0,0\n0.0004,{},0\n", "9".repeat(60_000) + "x"),
    )
    .expect("csv");
    let run = arc(&["identify", &motor(), &csv.to_string_lossy()]);
    let line = run.refused(&[
        "line 3: column `u`",
        "… (60001 bytes)",
        "is not a finite number",
    ]);
    assert!(line.len() < 300, "{} bytes of message", line.len());
}

#[test]
fn decreasing_times_are_called_so() {
    let dir = scratch("msg-time");
    let csv = dir.join("d.csv");
    std::fs::write(&csv, "t,u,y\n0.0008,0,0\n0.0004,0,0\n0,0,0\n").expect("csv");
    arc(&["identify", &motor(), &csv.to_string_lossy()])
        .refused(&["line 3: t = 4e-4 s is not after the previous sample's t = 8e-4 s"]);
}

#[test]
fn a_long_flat_sum_is_called_too_many_terms() {
    let dir = scratch("msg-sum");
    let sum = vec!["y"; 200].join("+");
    let spec = motor_with(
        &dir,
        "sum.toml",
        &[("\"cos(2*pi*y/P)\"", &format!("\"{sum}\""))],
    );
    arc(&["check", &spec]).refused(&[
        "plant.basis[0]",
        "this sum has too many terms",
        "parentheses",
    ]);
    // Grouped, the same sum is accepted.
    let grouped = format!(
        "({})+({})",
        vec!["y"; 100].join("+"),
        vec!["y"; 100].join("+")
    );
    let spec = motor_with(
        &dir,
        "sum.toml",
        &[("\"cos(2*pi*y/P)\"", &format!("\"{grouped}\""))],
    );
    assert_eq!(arc(&["check", &spec]).code, 0);
}

#[test]
fn a_byte_order_mark_is_skipped_in_csv_and_spec() {
    let dir = scratch("msg-bom");
    let csv = record(&dir);
    let plain = arc(&["identify", &motor(), &csv]);
    let mut bytes = vec![0xEF, 0xBB, 0xBF];
    bytes.extend(std::fs::read(&csv).expect("csv"));
    let bom = dir.join("bom.csv");
    std::fs::write(&bom, bytes).expect("bom csv");
    let with_bom = arc(&["identify", &motor(), &bom.to_string_lossy()]);
    assert_eq!(plain.code, 0, "{plain:?}");
    assert_eq!(
        (with_bom.code, untimed(&with_bom.stdout)),
        (0, untimed(&plain.stdout))
    );
    let mut spec = vec![0xEF, 0xBB, 0xBF];
    spec.extend(std::fs::read(motor()).expect("motor.toml"));
    let spec_path = dir.join("bom.toml");
    std::fs::write(&spec_path, spec).expect("bom spec");
    assert_eq!(arc(&["check", &spec_path.to_string_lossy()]).code, 0);
}

#[test]
fn a_bad_constant_does_not_cascade_into_unknown_names() {
    let dir = scratch("msg-cascade");
    let spec = motor_with(&dir, "p.toml", &[("P = 0.06", "P = inf")]);
    let run = arc(&["check", &spec]);
    run.refused(&["constants.P: must be finite"]);
    assert!(!run.stderr.contains("unknown name"), "{}", run.stderr);
}

#[test]
fn write_errors_name_the_path() {
    // The output directory holds a directory where a file must go (a
    // permission error would not reproduce as root).
    let dir = scratch("msg-write");
    let blocked = dir.join("out");
    std::fs::create_dir_all(blocked.join("metrics.json")).expect("dir");
    let o = blocked.to_string_lossy().into_owned();
    let m = motor();
    arc(&[
        "sim",
        &m,
        THETA_TRUE,
        "--duration",
        "0.1",
        "--eval-from",
        "0",
        "--out",
        &o,
    ])
    .refused(&[
        "cannot write",
        &blocked.join("metrics.json").to_string_lossy(),
    ]);
    std::fs::create_dir_all(blocked.join("motor.h")).expect("dir");
    arc(&["gen", "--lang", "c", &m, "--out", &o])
        .refused(&["cannot write", &blocked.join("motor.h").to_string_lossy()]);
    let file = dir.join("file");
    std::fs::write(&file, "").expect("file");
    let under_file = file.join("sub").to_string_lossy().into_owned();
    arc(&[
        "sim",
        &m,
        THETA_TRUE,
        "--duration",
        "0.1",
        "--eval-from",
        "0",
        "--out",
        &under_file,
    ])
    .refused(&["cannot create", &under_file]);
}

#[test]
fn empty_and_infinite_results_are_errors() {
    let dir = scratch("msg-empty");
    let o = dir.join("out").to_string_lossy().into_owned();
    let m = motor();
    arc(&["sim", &m, THETA_TRUE, "--duration", "0", "--out", &o]).refused(&["--duration 0", "> 0"]);
    arc(&[
        "sim",
        &m,
        THETA_TRUE,
        "--duration",
        "1",
        "--eval-from",
        "5",
        "--out",
        &o,
    ])
    .refused(&[
        "--eval-from 5 s is not before the end",
        "[5, 1] s would be empty",
    ]);
    // A window inside the run but between two samples holds none.
    arc(&[
        "sim",
        &m,
        THETA_TRUE,
        "--duration",
        "0.0009",
        "--eval-from",
        "0.00081",
        "--out",
        &o,
    ])
    .refused(&["holds no sample"]);
    arc(&["sim", &m, THETA_TRUE, "--duration", "1", "--out", ""]).refused(&["--out", "empty path"]);
    arc(&["check", &m, "--sample-time", "4e-4", "--delta-bar", "1e308"]).refused(&[
        "--delta-bar",
        "V_∞",
        "inf is not finite",
    ]);
    let csv = record(&dir);
    arc(&["identify", &m, &csv, "--margin", "1e308"]).refused(&["--margin 1e308", "not finite"]);
    arc(&["identify", &m, &csv, "--out", ""]).refused(&["--out", "empty path"]);
    assert!(!std::path::Path::new("").exists());
}

/// A true θ outside the adaptation bounds: refused in the spec (Theorem 1
/// assumes θ inside them), run with a warning from `--theta-true` (a
/// robustness study is a deliberate choice). motor.toml bounds b_0 by
/// [10, 80]; 500 is outside.
#[test]
fn a_true_theta_outside_the_bounds_is_refused_or_warned() {
    let dir = scratch("theta-true-bounds");
    let bad = motor_with(
        &dir,
        "outside.toml",
        &[(
            "u_max = 10.0",
            "u_max = 10.0\n\n[simulation]\ntheta_true = [-12.5, 0.0, 500.0, 1.0, 1.0, 0.0, 0.0]",
        )],
    );
    arc(&["check", &bad]).refused(&[
        "simulation.theta_true[2] = 500 is outside",
        "[10, 80]",
        "--theta-true",
    ]);
    let o = dir.join("sim").to_string_lossy().into_owned();
    let m = motor();
    let run = arc(&[
        "sim",
        &m,
        "--theta-true=-12.5,0,500,1,1.5,0.25,0.5",
        "--duration",
        "0.2",
        "--eval-from",
        "0",
        "--out",
        &o,
    ]);
    assert_eq!(run.code, 0, "{run:?}");
    assert!(
        run.stdout.contains(
            "warning: the true θ is outside the adaptation bounds (θ[2] = 500 not in [10, 80])"
        ),
        "{run:?}"
    );
    // Inside the bounds: no warning.
    let run = arc(&[
        "sim",
        &m,
        THETA_TRUE,
        "--duration",
        "0.2",
        "--eval-from",
        "0",
        "--out",
        &o,
    ]);
    assert_eq!(run.code, 0, "{run:?}");
    assert!(!run.stdout.contains("warning"), "{run:?}");
}
