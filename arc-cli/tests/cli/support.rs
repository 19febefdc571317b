//! Running the `arc` binary in the hardening tests: with a watchdog (a run
//! that does not finish within its limit is killed and fails the test: the
//! point is an answer *within seconds*, not a time measurement), stdin fed
//! from a thread, and the first `error:` line picked out.

use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The workspace root (where `examples/specs/motor.toml` lives).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace root")
        .to_path_buf()
}

/// The shipped motor spec.
pub fn motor() -> String {
    root()
        .join("examples/specs/motor.toml")
        .to_string_lossy()
        .into_owned()
}

/// The motor's true θ as the flag `arc sim` takes.
pub const THETA_TRUE: &str = "--theta-true=-12.5,0,50,1,1.5,0.25,0.5";

/// A fresh directory for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

/// `motor.toml` with each `(from, to)` replaced once, written to `dir/file`.
pub fn motor_with(dir: &Path, file: &str, edits: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(motor()).expect("motor.toml");
    for (from, to) in edits {
        assert!(text.contains(from), "motor.toml lacks `{from}`");
        text = text.replacen(from, to, 1);
    }
    let path = dir.join(file);
    std::fs::write(&path, text).expect("write spec");
    path.to_string_lossy().into_owned()
}

/// What a run printed.
#[derive(Debug)]
pub struct Run {
    /// Exit code (-1 if killed by a signal).
    pub code: i32,
    /// Standard output.
    pub stdout: String,
    /// Standard error.
    pub stderr: String,
}

impl Run {
    /// The first line of standard error that starts with `error: `.
    pub fn error_line(&self) -> &str {
        self.stderr
            .lines()
            .find(|l| l.starts_with("error: "))
            .unwrap_or_else(|| panic!("no `error:` line in {:?}", self.stderr))
    }

    /// Assert a refusal: non-zero exit (not a signal) and an `error:` line
    /// containing every one of `needles`.
    #[track_caller]
    pub fn refused(&self, needles: &[&str]) -> &str {
        assert!(
            self.code > 0,
            "expected a refusal, got exit {}: {self:?}",
            self.code
        );
        let line = self.error_line();
        for n in needles {
            assert!(line.contains(n), "`{n}` not in `{line}`");
        }
        line
    }
}

/// The binary under test: this build's `arc`, or `ARC_BIN` (to show that a
/// test fails on another build, e.g. main's).
pub fn arc_bin() -> PathBuf {
    std::env::var_os("ARC_BIN")
        .map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_arc")), PathBuf::from)
}

/// Run `arc args…` in the workspace root with `stdin`, killed after `limit`.
pub fn arc_limited(args: &[&str], stdin: Option<Vec<u8>>, limit: Duration) -> Run {
    let mut child = Command::new(arc_bin())
        .args(args)
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run arc");
    let mut input = child.stdin.take().expect("stdin");
    let feeder = std::thread::spawn(move || {
        if let Some(bytes) = stdin {
            let _ = input.write_all(&bytes);
        }
    });
    let out = child.stdout.take().expect("stdout");
    let err = child.stderr.take().expect("stderr");
    let reader = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            let _ = r.read_to_end(&mut s);
            String::from_utf8_lossy(&s).into_owned()
        })
    };
    let (out_t, err_t) = (reader(Box::new(out)), reader(Box::new(err)));
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("arc {args:?} did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let _ = feeder.join();
    Run {
        code: status.code().unwrap_or(-1),
        stdout: out_t.join().expect("stdout reader"),
        stderr: err_t.join().expect("stderr reader"),
    }
}

/// [`arc_limited`] with a 60 s limit (generous for a loaded machine: every
/// refusal here comes before any real work).
pub fn arc(args: &[&str]) -> Run {
    arc_limited(args, None, Duration::from_secs(60))
}
