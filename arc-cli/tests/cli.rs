//! The `arc` binary end to end: `arc eval` on JSON Lines against the SymPy
//! golden data (tests/reference, independent of the Rust code) — which also
//! checks that numbers are printed at full precision — and exit codes and
//! messages of `arc check` / `arc eval` on bad input.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde_json::Value;

// The hardening tests (issue 17): every refusal with its `error:` line, within
// seconds, and the streamed `arc eval`.
#[path = "cli/bounds.rs"]
mod bounds;
#[path = "cli/estimator.rs"]
mod estimator;
#[path = "cli/eval_stream.rs"]
mod eval_stream;
#[path = "cli/gen.rs"]
mod gen;
#[path = "cli/messages.rs"]
mod messages;
#[path = "cli/minimum_phase.rs"]
mod minimum_phase;
#[path = "cli/spec_rule.rs"]
mod spec_rule;
#[path = "cli/support.rs"]
mod support;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

fn arc(args: &[&str], stdin: Option<&str>) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_arc"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run arc");
    if let Some(s) = stdin {
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(s.as_bytes())
            .expect("write stdin");
    }
    drop(child.stdin.take());
    let out = child.wait_with_output().expect("arc output");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn flatten(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Number(n) => out.push(n.as_f64().expect("number")),
        Value::Array(a) => a.iter().for_each(|x| flatten(x, out)),
        Value::Object(o) => {
            for key in ["u", "z", "alpha", "phi", "k_s", "tau", "theta_hat_dot"] {
                flatten(&o[key], out);
            }
        }
        _ => panic!("unexpected JSON {v}"),
    }
}

#[test]
fn eval_json_lines_matches_the_sympy_reference() {
    for case in [
        "rho2_known",
        "rho3_timebasis",
        "rho3_known",
        "rho2_projection",
    ] {
        let golden =
            std::fs::read_to_string(root().join(format!("tests/reference/cases/{case}.jsonl")))
                .expect("golden");
        let lines: Vec<Value> = golden
            .lines()
            .map(|l| serde_json::from_str(l).expect("json"))
            .collect();
        let states: String = lines.iter().map(|l| format!("{}\n", l["state"])).collect();
        let spec = format!("tests/reference/cases/{case}.toml");
        let (code, stdout, stderr) = arc(&["eval", &spec, "-"], Some(&states));
        assert_eq!(code, 0, "{case}: {stderr}");
        let outs: Vec<&str> = stdout.lines().collect();
        assert_eq!(outs.len(), lines.len(), "{case}: one output line per state");
        for (o, l) in outs.iter().zip(&lines) {
            let (mut got, mut want) = (Vec::new(), Vec::new());
            flatten(&serde_json::from_str(o).expect("output json"), &mut got);
            flatten(&l["expected"], &mut want);
            assert_eq!(got.len(), want.len());
            for (a, b) in got.iter().zip(&want) {
                assert!(
                    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12),
                    "{case}: {a} vs {b}"
                );
            }
        }
    }
}

#[test]
fn check_reports_the_theorem_condition_and_exits_zero() {
    let (code, stdout, _) = arc(&["check", "examples/specs/motor.toml"], None);
    assert_eq!(code, 0);
    assert!(stdout.contains("Theorem 1 condition: holds"), "{stdout}");
    assert!(stdout.contains("known"), "θ table lists the known −a0");
}

#[test]
fn bad_inputs_exit_non_zero_with_a_located_message() {
    let (code, _, stderr) = arc(&["check", "does/not/exist.toml"], None);
    assert_ne!(code, 0);
    assert!(
        stderr.contains("does/not/exist.toml") && stderr.contains("cannot read"),
        "{stderr}"
    );

    let (code, _, stderr) = arc(
        &["eval", "examples/specs/motor.toml", "-"],
        Some("{\"t\": 0, \"y\": 0}\n"),
    );
    assert_ne!(code, 0);
    assert!(stderr.contains("state 1"), "{stderr}");

    let state = r#"{"t":0,"y":0,"eta":[0,0],"lambda":[0],"psi":[[0,0],[0,0],[0,0],[0,0]],"theta_hat":[-6.25,0,25,0,0,0,0],"yr":[0,0,0]}"#;
    let (code, _, stderr) = arc(&["eval", "examples/specs/motor.toml", "-"], Some(state));
    assert_ne!(code, 0);
    assert!(
        stderr.contains("lambda: expected 2 entries, found 1"),
        "{stderr}"
    );

    let state = r#"{"t":0,"y":0,"eta":[0,0],"lambda":[0,0],"psi":[[0,0],[0,0],[0,0],[0,0]],"theta_hat":[-6.25,0,95,0,0,0,0],"yr":[0,0,0]}"#;
    let (code, _, stderr) = arc(&["eval", "examples/specs/motor.toml", "-"], Some(state));
    assert_ne!(code, 0);
    assert!(
        stderr.contains("theta_hat[2] = 95 lies outside its bounds [10, 80]"),
        "{stderr}"
    );

    let (code, _, stderr) = arc(&["frobnicate"], None);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("unrecognized subcommand 'frobnicate'"),
        "{stderr}"
    );
}

/// The command line tells what it takes: `--help` (and every command's),
/// `--version`, the spec first and flags anywhere after it, and a bad
/// command line is status 2 naming the flag and the reason.
#[test]
fn the_command_line_explains_itself() {
    let (code, stdout, _) = arc(&["--help"], None);
    assert_eq!(code, 0);
    for cmd in ["check", "eval", "sim", "identify", "gen"] {
        assert!(stdout.contains(cmd), "`{cmd}` not in --help:\n{stdout}");
    }
    let (code, stdout, _) = arc(&["--version"], None);
    assert_eq!(code, 0);
    assert_eq!(stdout.trim(), format!("arc {}", env!("CARGO_PKG_VERSION")));
    let (code, stdout, _) = arc(&["check", "--help"], None);
    assert_eq!(code, 0);
    for flag in [
        "<SPEC>",
        "--sample-time <TS>",
        "--suggest <OUT.toml>",
        "--amplitude <A>",
        "[default: 0.05]",
    ] {
        assert!(
            stdout.contains(flag),
            "`{flag}` not in check --help:\n{stdout}"
        );
    }
    // --suggest without --sample-time, a non-finite number, a bad choice.
    let m = "examples/specs/motor.toml";
    let (code, _, stderr) = arc(&["check", m, "--suggest", "out.toml"], None);
    assert_eq!(code, 2);
    assert!(stderr.contains("--sample-time <TS>"), "{stderr}");
    let (code, _, stderr) = arc(&["check", m, "--sample-time", "nan"], None);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("--sample-time") && stderr.contains("`nan` is not a finite number"),
        "{stderr}"
    );
    let (code, _, stderr) = arc(&["gen", m, "--lang", "fortran", "--out", "x"], None);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("fortran") && stderr.contains("rust") && stderr.contains("c"),
        "{stderr}"
    );
    // Flags before the spec are fine; two specs are not.
    let (code, stdout, stderr) = arc(&["check", "--strict", m], None);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("Theorem 1"), "{stdout}");
    let (code, _, stderr) = arc(&["eval", m, "-", "extra"], None);
    assert_eq!(code, 2);
    assert!(stderr.contains("extra"), "{stderr}");
}

#[test]
fn sim_writes_metrics_trace_and_figures() {
    let out = std::env::temp_dir().join(format!("arc-sim-test-{}", std::process::id()));
    let out_s = out.to_string_lossy().to_string();
    let (code, stdout, stderr) = arc(
        &[
            "sim",
            "examples/specs/motor.toml",
            "--theta-true",
            "-12.5,0,50,1,1.5,0.25,0.5",
            "--reference",
            "p2p",
            "--duration",
            "2",
            "--eval-from",
            "1",
            "--out",
            &out_s,
        ],
        None,
    );
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("max |e|"), "{stdout}");
    let metrics: Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("metrics.json")).expect("metrics.json"),
    )
    .expect("json");
    let run = &metrics["runs"][0];
    assert_eq!(run["theta_true"][2].as_f64(), Some(50.0));
    assert!(
        run["max_error_um"].as_f64().expect("number") < 1000.0,
        "{run}"
    );
    assert_eq!(run["eval_window_s"][0].as_f64(), Some(1.0));
    let csv = std::fs::read_to_string(out.join("trace.csv")).expect("trace.csv");
    assert_eq!(csv.lines().count(), 5001, "header + 2 s at 2.5 kHz");
    for svg in ["error_and_input.svg", "theta.svg"] {
        assert!(std::fs::read_to_string(out.join(svg))
            .expect("svg")
            .contains("<svg"));
    }
    let _ = std::fs::remove_dir_all(&out);
    assert!(!stdout.contains("at its limit"), "{stdout}");

    // An actuator far too weak for the reference (the motor's 10 V cut to
    // 0.01 V): the run completes, and says that it did not track within it.
    let dir = std::env::temp_dir().join(format!("arc-sim-weak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let weak = dir.join("weak.toml");
    let text = std::fs::read_to_string(root().join("examples/specs/motor.toml")).expect("motor");
    assert!(
        text.contains("u_max = 10.0"),
        "motor.toml's u_max line moved"
    );
    std::fs::write(&weak, text.replacen("u_max = 10.0", "u_max = 0.01", 1)).expect("write");
    let (code, stdout, stderr) = arc(
        &[
            "sim",
            &weak.to_string_lossy(),
            "--theta-true",
            "-12.5,0,50,1,1.5,0.25,0.5",
            "--duration",
            "1",
            "--eval-from",
            "0.5",
            "--out",
            &dir.join("out").to_string_lossy(),
        ],
        None,
    );
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("warning: the actuator was at its limit in")
            && stdout.contains("--sample-time 0.0004"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);

    // A sample time that is not positive is a bad flag, as in check and gen.
    let (code, _, stderr) = arc(
        &["sim", "examples/specs/motor.toml", "--sample-time", "0"],
        None,
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("--sample-time"), "{stderr}");

    // Without a true θ it says what to give.
    let (code, _, stderr) = arc(
        &[
            "sim",
            "examples/specs/motor.toml",
            "--duration",
            "0.1",
            "--eval-from",
            "0",
        ],
        None,
    );
    assert_ne!(code, 0);
    assert!(stderr.contains("theta_true"), "{stderr}");
}

/// `--suggest` drops the envelope's *default* step when only that step is
/// beyond the actuator: the motor with `u_max = 0.2` V holds the 0.05 m,
/// 1 Hz sine within the limit but not the default step (0.05 m in 0.25 s;
/// the refusal at a lower limit prints the inputs the plant's inverse needs:
/// 0.15 V and 0.23 V). The synthesis goes on with the sine, says so, and the
/// written spec records `--step 0`; a step the user asks for (`--step`, or
/// only `--step-time`) is still refused.
#[test]
fn suggest_goes_on_without_its_own_default_step_when_only_that_is_infeasible() {
    let src = std::fs::read_to_string(root().join("examples/specs/motor.toml"))
        .expect("motor.toml")
        .lines()
        .map(|l| {
            if l.starts_with("u_max") {
                "u_max = 0.2".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let dir = std::env::temp_dir().join(format!("arc-default-step-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let spec = dir.join("motor_02.toml");
    std::fs::write(&spec, src).expect("write spec");
    let out = dir.join("out.toml");
    let (spec_s, out_s) = (spec.to_str().unwrap(), out.to_str().unwrap());
    let (code, stdout, stderr) = arc(
        &["check", spec_s, "--sample-time", "4e-4", "--suggest", out_s],
        None,
    );
    let all = format!("{stdout}{stderr}");
    assert_eq!(code, 0, "{all}");
    assert!(
        all.contains("note: the envelope's default step")
            && all.contains(
                ", beyond u_max = 2e-1; the check and the synthesis go on with the sine alone"
            ),
        "{all}"
    );
    let written = std::fs::read_to_string(&out).expect("written spec");
    assert!(written.contains("--step 0 "), "{written}");
    for asked in [["--step", "0.05"], ["--step-time", "0.25"]] {
        let mut args = vec!["check", spec_s, "--sample-time", "4e-4", "--suggest", out_s];
        args.extend(asked);
        let (code, stdout, stderr) = arc(&args, None);
        assert_eq!(code, 1, "{asked:?}: {stdout}{stderr}");
        assert!(
            stderr.contains("cannot be tracked within u_max"),
            "{asked:?}: {stderr}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
