//! Generated C99 (`arc gen --lang c`) compiled with the system C compiler
//! (`$CC`, default `cc`) under `-std=c99 -Wall -Wextra -Werror`, run through a
//! plain C harness, and compared with the runtime controller: `NAME_eval` at
//! random states (every output, θ̂' included) and `NAME_step` sample by sample
//! along a recorded closed-loop run of the motor.
//!
//! Needs a C compiler; set `ARC_SKIP_C=1` to skip on a machine without one.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

use arc::codegen::emit::{c, Model};
use arc::core::sim::reference::{FadedSine, Reference};
use arc::core::sim::{LinearMotor, MotorParams, Plant};
use arc::core::{Basis, Controller, Design};

use crate::common::{random_input, rel_close, small_design, Rng, TimeBasis};
use crate::generated::{flat_input, runtime_output};
use crate::motor_law::motor_spec;

const HARNESS: &str = r#"
#include <stdio.h>
#include <string.h>
#include "NAME.h"
/* E in[IN_LEN]            -> out[OUT_LEN]
   S t y yr[RHO + 1]       -> rc u eta lambda psi theta_hat t_last (after the step) */
int main(void)
{
    char tag[4];
    NAME_state s;
    NAME_init(&s);
    while (scanf("%3s", tag) == 1) {
        int i;
        if (strcmp(tag, "E") == 0) {
            double in[UPNAME_IN_LEN], out[UPNAME_OUT_LEN];
            for (i = 0; i < UPNAME_IN_LEN; ++i) {
                if (scanf("%lf", &in[i]) != 1) return 2;
            }
            NAME_eval(in, out);
            for (i = 0; i < UPNAME_OUT_LEN; ++i) printf("%.17g ", out[i]);
            printf("\n");
        } else {
            double t, y, yr[UPNAME_RHO + 1], u = 12345.0; /* sentinel: a refused step leaves it */
            int rc;
            if (scanf("%lf %lf", &t, &y) != 2) return 2;
            for (i = 0; i <= UPNAME_RHO; ++i) {
                if (scanf("%lf", &yr[i]) != 1) return 2;
            }
            rc = NAME_step(&s, t, y, yr, &u);
            printf("%d %.17g", rc, u);
            for (i = 0; i < UPNAME_N; ++i) printf(" %.17g", s.eta[i]);
            for (i = 0; i < UPNAME_N; ++i) printf(" %.17g", s.lambda[i]);
            for (i = 0; i < UPNAME_N * UPNAME_P; ++i) printf(" %.17g", s.psi[i]);
            for (i = 0; i < UPNAME_DIM_THETA; ++i) printf(" %.17g", s.theta_hat[i]);
            printf(" %.17g\n", s.t_last);
        }
    }
    return 0;
}
"#;

/// Emit, write and compile `name`; `None` when `ARC_SKIP_C` is set.
pub(crate) fn build(model: &Model) -> Option<PathBuf> {
    if std::env::var_os("ARC_SKIP_C").is_some() {
        return None;
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("c_{}", model.name));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let src = c::emit(model);
    let name = &model.name;
    std::fs::write(dir.join(format!("{name}.h")), &src.header).expect("write .h");
    std::fs::write(dir.join(format!("{name}.c")), &src.source).expect("write .c");
    std::fs::write(
        dir.join("harness.c"),
        HARNESS
            .replace("UPNAME", &name.to_uppercase())
            .replace("NAME", name),
    )
    .expect("write harness");
    let exe = dir.join("harness");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .current_dir(&dir)
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-pedantic",
            "-O2",
        ])
        .arg(format!("{name}.c"))
        .arg("harness.c")
        .arg("-o")
        .arg(&exe)
        .arg("-lm")
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run the C compiler `{cc}` ({e}); set ARC_SKIP_C=1 to skip")
        });
    assert!(
        out.status.success(),
        "{cc} rejected the generated C:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(exe)
}

/// Run the harness on `input`, one output line per input line.
pub(crate) fn run(exe: &PathBuf, input: &str) -> Vec<Vec<f64>> {
    let mut child = Command::new(exe)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("run harness");
    // Feed from a thread: the harness answers line by line, and a full stdout
    // pipe would otherwise block it while we are still writing.
    let mut stdin = child.stdin.take().expect("stdin");
    let input = input.to_string();
    let feeder = std::thread::spawn(move || stdin.write_all(input.as_bytes()));
    let out = child.wait_with_output().expect("harness output");
    feeder.join().expect("feeder").expect("feed harness");
    assert!(out.status.success(), "harness failed");
    String::from_utf8(out.stdout)
        .expect("utf8")
        .lines()
        .map(|l| {
            l.split_whitespace()
                .map(|v| v.parse().expect("number"))
                .collect()
        })
        .collect()
}

pub(crate) fn line(tag: &str, values: &[f64]) -> String {
    let mut s = tag.to_string();
    for v in values {
        s += &format!(" {v:e}");
    }
    s + "\n"
}

fn c_eval_equals_runtime<B: Basis>(name: &str, design: &Design, basis: &B, seed: u64) {
    let model = Model::new(name, design, basis, 1e-3, None, "test").expect("model");
    let Some(exe) = build(&model) else { return };
    let mut rng = Rng(seed);
    let states: Vec<_> = (0..20).map(|_| random_input(design, &mut rng)).collect();
    let input: String = states
        .iter()
        .map(|x| line("E", &flat_input(&model.traced.layout, x)))
        .collect();
    let got = run(&exe, &input);
    assert_eq!(got.len(), states.len());
    for (x, got) in states.iter().zip(&got) {
        let want = runtime_output(design, basis, x);
        assert_eq!(got.len(), want.len(), "OUT_LEN");
        for (j, (a, b)) in got.iter().zip(&want).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, 1e-12),
                "{name} out[{j}]: C {a} vs runtime {b}"
            );
        }
    }
}

#[test]
fn c_eval_equals_the_runtime_law() {
    let spec = motor_spec();
    c_eval_equals_runtime("motor", &spec.design, &spec.basis, 21);
    c_eval_equals_runtime("rho3", &small_design(3, 0, 0, false), &TimeBasis, 22);
    c_eval_equals_runtime("rho3_m1", &small_design(4, 1, 1, true), &TimeBasis, 23);
    c_eval_equals_runtime("rho4", &small_design(4, 0, 0, true), &TimeBasis, 24);
}

#[test]
fn c_step_follows_the_runtime_controller_sample_by_sample() {
    // A closed loop of the runtime controller on the motor (1 µm encoder,
    // a 0.1 V limit so that saturation is active at the peaks of the sine's
    // acceleration); every sample's (t, y_k, y_r…) is also
    // fed to the generated NAME_step, and u and the whole state are compared.
    let spec = motor_spec();
    let ts = 4e-4;
    let umax = Some(0.1);
    let reference = FadedSine::new(0.05, 1.0, 0.5, 2).expect("reference");
    let model =
        Model::new("motor_step", &spec.design, &spec.basis, ts, umax, "test").expect("model");
    let Some(exe) = build(&model) else { return };
    let mut runtime = Controller::new(spec.design, spec.basis.clone(), ts, umax).expect("ctl");
    let mut plant = LinearMotor::new(MotorParams::default());
    let mut input = String::new();
    let mut want = Vec::new();
    for k in 0..5000 {
        let t = k as f64 * ts;
        let y = (plant.output(t) / 1e-6).round() * 1e-6;
        let mut yr = [0.0; 3];
        reference.eval(t, &mut yr);
        input += &line("S", &[t, y, yr[0], yr[1], yr[2]]);
        let s = runtime.step(t, y, &yr).expect("runtime step");
        plant.advance(t, ts, s.u, 10);
        let mut row = vec![0.0, s.u];
        row.extend_from_slice(runtime.eta());
        row.extend_from_slice(runtime.lambda());
        row.extend_from_slice(runtime.psi());
        row.extend_from_slice(runtime.theta_hat());
        row.push(t);
        want.push(row);
    }
    let got = run(&exe, &input);
    assert_eq!(got.len(), want.len());
    let saturated = want.iter().filter(|r| r[1].abs() == 0.1).count();
    assert!(saturated > 0, "the run should exercise the limit");
    // Relative to each field's scale over the run: u crosses zero, and near a
    // crossing it is a difference of terms of the size of its peaks.
    let scale: Vec<f64> = (0..want[0].len())
        .map(|j| want.iter().fold(0.0f64, |m, r| m.max(r[j].abs())))
        .collect();
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert_eq!(g[0], 0.0, "sample {k}: NAME_step returned {}", g[0]);
        for (j, (a, b)) in g.iter().zip(w).enumerate().skip(1) {
            assert!(
                rel_close(*a, *b, 1e-12, scale[j]),
                "sample {k}, field {j}: C {a} vs runtime {b} (scale {})",
                scale[j]
            );
        }
    }
}

#[test]
fn c_step_refuses_what_the_runtime_refuses_and_keeps_its_state() {
    // After one accepted sample at t = 0.1, a sequence of bad samples: each
    // must return the C code that corresponds to the runtime controller's
    // error on the same sample (NONFINITE_INPUT 1 ↔ StateError::NonFinite,
    // NONFINITE_LAW 2 ↔ NonFiniteLaw, TIME_NOT_INCREASING 4 ↔
    // TimeNotIncreasing), leave *u and the whole state (t_last included) as
    // printed after the accepted sample, bit for bit (%.17g round-trips), and
    // a good sample afterwards is accepted by both.
    use arc::core::StateError;
    let spec = motor_spec();
    let ts = 4e-4;
    let model =
        Model::new("motor_refuse", &spec.design, &spec.basis, ts, None, "test").expect("model");
    let Some(exe) = build(&model) else { return };
    let mut runtime = Controller::new(spec.design, spec.basis.clone(), ts, None).expect("ctl");
    let t0 = 0.1;
    let good = [t0, 1e-3, 2e-3, 0.0, 0.0];
    let (nan, inf) = (f64::NAN, f64::INFINITY);
    let bad: [[f64; 5]; 9] = [
        [nan, 1e-3, 0.0, 0.0, 0.0],
        [t0 + ts, -inf, 0.0, 0.0, 0.0],
        [t0 + ts, 0.0, 0.0, nan, 0.0],
        [t0, 0.0, 0.0, 0.0, 0.0],
        [t0 - ts, 0.0, 0.0, 0.0, 0.0],
        [-inf, 0.0, 0.0, 0.0, 0.0],
        [t0 + ts, 1e300, 0.0, 0.0, 0.0],
        [t0 + ts, -1e300, 0.0, 0.0, 0.0],
        // Two faults at once (a stale time and a NaN measurement): the same
        // error from both, the input check first.
        [t0, nan, 0.0, 0.0, 0.0],
    ];
    let next = [t0 + ts, 1.1e-3, 2e-3, 0.0, 0.0];
    let mut input = line("S", &good);
    for b in &bad {
        input += &line("S", b);
    }
    input += &line("S", &next);
    let got = run(&exe, &input);
    assert_eq!(got.len(), bad.len() + 2);
    let yr = |r: &[f64; 5]| [r[2], r[3], r[4]];
    runtime
        .step(good[0], good[1], &yr(&good))
        .expect("runtime accepts");
    assert_eq!(got[0][0], 0.0, "C refused the good sample");
    assert_eq!(*got[0].last().expect("t_last"), t0);
    let after_good: Vec<u64> = got[0][2..].iter().map(|v| v.to_bits()).collect();
    for (i, b) in bad.iter().enumerate() {
        let want_code = match runtime.step(b[0], b[1], &yr(b)) {
            Ok(s) => panic!("runtime accepted bad sample {i}: {s:?}"),
            Err(StateError::NonFinite { .. }) => 1.0,
            Err(StateError::NonFiniteLaw { .. }) => 2.0,
            Err(StateError::TimeNotIncreasing { .. }) => 4.0,
            Err(e) => panic!("bad sample {i}: unexpected runtime error {e}"),
        };
        let row = &got[i + 1];
        assert_eq!(row[0], want_code, "bad sample {i} {b:?}: C code vs runtime");
        assert_eq!(row[1], 12345.0, "bad sample {i}: *u written");
        let state: Vec<u64> = row[2..].iter().map(|v| v.to_bits()).collect();
        assert_eq!(state, after_good, "bad sample {i}: C state changed");
    }
    let s = runtime
        .step(next[0], next[1], &yr(&next))
        .expect("runtime next");
    let last = &got[bad.len() + 1];
    assert_eq!(last[0], 0.0, "C refused the good sample after the bad ones");
    assert!(
        rel_close(last[1], s.u, 1e-12, 1e-12),
        "u: C {} vs runtime {}",
        last[1],
        s.u
    );
    assert_eq!(*last.last().expect("t_last"), next[0]);
}
