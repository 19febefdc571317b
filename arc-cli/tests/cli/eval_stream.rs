//! `arc eval` reads and writes one state at a time: an answer comes out before
//! the next state goes in, memory stays flat however many lines there are, and
//! a bad line stops the run after every good one before it has been printed.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::time::Duration;

use super::support::{arc_limited, motor, root};

fn states() -> Vec<String> {
    std::fs::read_to_string(root().join("examples/states/motor.jsonl"))
        .expect("motor.jsonl")
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn eval_answers_each_state_before_the_next_arrives() {
    let mut child = Command::new(super::support::arc_bin())
        .args(["eval", &motor(), "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("run arc");
    let mut input = child.stdin.take().expect("stdin");
    let (tx, rx) = std::sync::mpsc::channel();
    let out = child.stdout.take().expect("stdout");
    std::thread::spawn(move || {
        for line in BufReader::new(out).lines() {
            if tx.send(line.expect("utf-8")).is_err() {
                break;
            }
        }
    });
    // With the input still open, each answer arrives (a reader that waited for
    // the end of the input would print nothing here).
    for state in states() {
        writeln!(input, "{state}").expect("write");
        input.flush().expect("flush");
        let answer = rx
            .recv_timeout(Duration::from_secs(60))
            .expect("an answer before the next state");
        assert!(answer.starts_with("{\"u\":"), "{answer}");
    }
    drop(input);
    assert!(child.wait().expect("wait").success());
}

/// Peak resident memory (kB) of a running process, from /proc (Linux).
fn peak_rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

#[test]
fn eval_memory_stays_flat_over_many_lines() {
    // ARC_EVAL_LINES (default 2·10⁵; the note's figure is for 10⁶) states are
    // piped in while the answers are read and counted; with the input still
    // open, the child's peak resident memory is read from /proc. Before
    // streaming, 10⁶ lines took 1.78 GB (≈ 1.8 kB a line).
    let n: usize = std::env::var("ARC_EVAL_LINES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(200_000);
    let mut child = Command::new(super::support::arc_bin())
        .args(["eval", &motor(), "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("run arc");
    let pid = child.id();
    let mut input = child.stdin.take().expect("stdin");
    let out = child.stdout.take().expect("stdout");
    let counter = std::thread::spawn(move || BufReader::new(out).lines().count());
    let lines = states();
    let mut text = String::new();
    for k in 0..n {
        text.push_str(&lines[k % lines.len()]);
        text.push('\n');
        if text.len() > 1 << 16 {
            input.write_all(text.as_bytes()).expect("write");
            text.clear();
        }
    }
    input.write_all(text.as_bytes()).expect("write");
    input.flush().expect("flush");
    // Give the child time to consume what is in the pipe, then read its peak.
    std::thread::sleep(Duration::from_millis(500));
    let peak = peak_rss_kb(pid);
    drop(input);
    let count = counter.join().expect("counter");
    assert!(child.wait().expect("wait").success());
    assert_eq!(count, n, "one answer per state");
    if let Some(kb) = peak {
        eprintln!("arc eval: {n} states, peak resident memory {kb} kB");
        assert!(
            kb < 64 * 1024,
            "peak RSS {kb} kB for {n} states: memory grows with the input"
        );
    }
}

#[test]
fn a_bad_line_stops_eval_after_the_good_ones_are_printed() {
    let lines = states();
    let input = format!(
        "{}\n{}\n\n{}\n{{\"t\": 1, \"y\": 0}}\n{}\n",
        lines[0], lines[1], lines[2], lines[0]
    );
    let run = arc_limited(
        &["eval", &motor(), "-"],
        Some(input.into_bytes()),
        Duration::from_secs(60),
    );
    assert_eq!(
        run.stdout.lines().count(),
        3,
        "the three good states before it"
    );
    // State 4 is on line 5 (line 3 is blank).
    run.refused(&["state 4", "line 5", "missing field"]);
}

#[test]
fn a_state_error_names_its_line() {
    let lines = states();
    let bad = lines[0].replace("\"yr\": [", "\"yr\": [0.0, ");
    let run = arc_limited(
        &["eval", &motor(), "-"],
        Some(format!("{}\n{bad}\n", lines[1]).into_bytes()),
        Duration::from_secs(60),
    );
    assert_eq!(run.stdout.lines().count(), 1);
    run.refused(&["line 2: state 2: yr: expected 3 entries, found 4"]);
}

#[test]
fn eval_skips_a_byte_order_mark() {
    let lines = states();
    let mut input = vec![0xEF, 0xBB, 0xBF];
    input.extend_from_slice(format!("{}\n", lines[0]).as_bytes());
    let run = arc_limited(
        &["eval", &motor(), "-"],
        Some(input),
        Duration::from_secs(60),
    );
    assert_eq!(run.code, 0, "{run:?}");
    assert_eq!(run.stdout.lines().count(), 1);
}
