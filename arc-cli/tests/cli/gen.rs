//! `arc gen` writes code that compiles or nothing: no `NaN` literal from a
//! ZOH that is not finite, no clash of the name with internal or system
//! symbols, no path text escaping its comment.

use std::path::Path;

use super::support::{arc, motor, motor_with, scratch};

fn files(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn gen_refuses_a_zoh_that_is_not_finite_instead_of_printing_nan() {
    let dir = scratch("gen-zoh");
    let out = dir.join("out");
    let o = out.to_string_lossy().into_owned();
    let spec_ts = motor_with(
        &dir,
        "ts.toml",
        &[("sample_time = 4e-4", "sample_time = 1e308")],
    );
    let spec_poles = motor_with(
        &dir,
        "poles.toml",
        &[(
            "poles = [-200.0, -200.0]",
            "poles = [[-200.0, 1e100], [-200.0, -1e100]]",
        )],
    );
    let m = motor();
    for lang in ["c", "rust"] {
        arc(&["gen", "--lang", lang, &spec_ts, "--out", &o]).refused(&[
            "controller.sample_time = 1e308 s",
            "ZOH",
            "not finite",
        ]);
        arc(&[
            "gen",
            "--lang",
            lang,
            &m,
            "--sample-time",
            "1e300",
            "--out",
            &o,
        ])
        .refused(&["--sample-time = 1e300 s", "not finite"]);
        arc(&["gen", "--lang", lang, &spec_poles, "--out", &o]).refused(&["observer.poles"]);
    }
    assert!(files(&out).is_empty(), "nothing written: {:?}", files(&out));
}

/// Compile `NAME.c` as the README says, if a C compiler is installed.
fn compiles(c_file: &Path) -> Option<bool> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let obj = c_file.with_extension("o");
    let status = std::process::Command::new(cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O0", "-c"])
        .arg(c_file)
        .arg("-o")
        .arg(&obj)
        .status()
        .ok()?;
    Some(status.success())
}

#[test]
fn names_next_to_internal_symbols_generate_code_that_compiles() {
    // `--name arc_theta` made `arc_theta_init` both the public init function
    // and the internal θ_init table.
    let dir = scratch("gen-names");
    let o = dir.to_string_lossy().into_owned();
    let m = motor();
    for name in [
        "arc_theta",
        "arc_gamma",
        "arc",
        "arc_known",
        "arc_law",
        "Motor",
    ] {
        let run = arc(&["gen", "--lang", "c", &m, "--name", name, "--out", &o]);
        assert_eq!(run.code, 0, "{name}: {run:?}");
        match compiles(&dir.join(format!("{name}.c"))) {
            Some(ok) => assert!(ok, "{name}.c does not compile"),
            None => eprintln!("no C compiler: {name}.c not compiled"),
        }
    }
}

#[test]
fn names_reserved_in_c_are_refused() {
    let dir = scratch("gen-reserved");
    let o = dir.to_string_lossy().into_owned();
    let m = motor();
    for (name, why) in [
        ("_math", "`_MATH_H`"),
        ("_features", "`_FEATURES_H`"),
        ("_STDC_PREDEF", "`_STDC_PREDEF_H`"),
        ("_Motor", "reserved in C"),
        ("motor__x", "double underscore"),
        ("r", "`R_OK`"),
        ("x", "`X_OK`"),
        ("static", "keyword"),
        ("bad-name", "a letter followed by"),
    ] {
        arc(&["gen", "--lang", "c", &m, "--name", name, "--out", &o]).refused(&["--name", why]);
    }
    assert!(files(&dir).is_empty(), "{:?}", files(&dir));
}

#[test]
fn the_spec_path_cannot_inject_code_into_a_comment() {
    // A newline in the file name used to end the `//!` line: the rest became
    // an inner attribute of the module (or, in C, `*/` ended the comment).
    let dir = scratch("gen-path");
    // The path reads `…/x*/ int injected; /*??/m⏎#![doc = "injected"]⏎fn injected() {}⏎.toml`.
    let nest = dir.join("x*").join(" int injected; ").join("*??");
    std::fs::create_dir_all(&nest).expect("dirs");
    let evil = nest.join("m\n#![doc = \"injected\"]\nfn injected() {}\n.toml");
    std::fs::copy(motor(), &evil).expect("copy");
    let spec = evil.to_string_lossy().into_owned();
    let out = dir.join("out");
    let o = out.to_string_lossy().into_owned();
    for lang in ["rust", "c"] {
        let run = arc(&["gen", "--lang", lang, &spec, "--name", "evil", "--out", &o]);
        assert_eq!(run.code, 0, "{run:?}");
    }
    let rust = std::fs::read_to_string(out.join("evil.rs")).expect("evil.rs");
    assert!(
        !rust
            .lines()
            .any(|l| l.trim_start().starts_with("fn injected")),
        "{}",
        &rust[..600]
    );
    assert!(
        !rust.lines().any(|l| l.starts_with("#![doc")),
        "{}",
        &rust[..600]
    );
    assert!(
        rust.contains("\\u{a}#![doc"),
        "the newline is escaped: {}",
        &rust[..600]
    );
    let header = std::fs::read_to_string(out.join("evil.h")).expect("evil.h");
    assert!(
        !header.contains("int injected;\n") && !header.contains("*/ int"),
        "{header}"
    );
    assert!(!header.contains("??/"), "no trigraph left: {header}");
    if let Some(ok) = compiles(&out.join("evil.c")) {
        assert!(ok, "evil.c does not compile");
    }
}

#[test]
fn gen_refuses_an_empty_out() {
    arc(&["gen", "--lang", "c", &motor(), "--out", ""]).refused(&["--out", "empty path"]);
}
