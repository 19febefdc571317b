//! Scaling report of the code generator: for ρ = 2..6 (n = ρ, m = 0, p = 2,
//! a time-dependent basis), trace the law and print the graph sizes (operations
//! requested by the recursion, nodes after hash-consing and folding, live
//! instructions), the emitted C lines, the generation time, the `gcc -O2`
//! compile time and the generated `NAME_eval`'s median time (timed in C over
//! many calls). The number of uncertain parameters is the most the runtime
//! accepts at that depth (ρ ≤ 3: all 5; ρ = 4: 6; ρ = 5: 2; ρ = 6: 1).
//! Run: `cargo run --release --example scaling` (needs `cc`).

use std::process::Command;
use std::time::Instant;

use arc::codegen::emit::{c, Model};
use arc::core::{Basis, Complex, Design, DesignSpec, ObserverSpec, Scalar, StepSpec};

/// q = [sin(y)·cos(2t), atan(y) + t/2].
struct TimeBasis;

impl Basis for TimeBasis {
    fn len(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, y: S, t: S, _yr: &[S; 3], out: &mut [S]) {
        out[0] = y.sin() * t.scale(2.0).cos();
        out[1] = y.atan() + t.scale(0.5);
    }
}

fn design(rho: usize, uncertain: usize) -> Design {
    let n = rho;
    let dim = n + 1 + 2;
    let range = |j: usize| if j == n { (0.5, 2.0) } else { (-0.6, 0.6) };
    let (mut min, mut max): (Vec<f64>, Vec<f64>) = (0..dim).map(range).unzip();
    // Uncertain: b0 first, then the a's, then the c's.
    let order: Vec<usize> = std::iter::once(n)
        .chain((0..dim).filter(|&j| j != n))
        .collect();
    for &j in &order[uncertain.min(dim)..] {
        let mid = 0.5 * (min[j] + max[j]);
        (min[j], max[j]) = (mid, mid);
    }
    let init: Vec<f64> = (0..dim).map(|j| 0.5 * (min[j] + max[j])).collect();
    let gamma = vec![1.0; dim];
    let poles: Vec<Complex> = (0..n).map(|i| Complex::real(-2.0 - i as f64)).collect();
    let (c_phi, c_theta) = (vec![0.2; dim], vec![2.0; dim]);
    let steps: Vec<StepSpec<'_>> = (1..=rho)
        .map(|i| StepSpec {
            g: 1.0 + i as f64,
            eps1: 2.0,
            eps2: 2.0,
            c_phi: &c_phi,
            c_theta: if i == 1 { &[] } else { &c_theta },
        })
        .collect();
    Design::new(&DesignSpec {
        n,
        m: 0,
        d: &[1.0],
        p: 2,
        observer: ObserverSpec::Poles(&poles),
        theta_min: &min,
        theta_max: &max,
        theta_init: &init,
        gamma: &gamma,
        steps: &steps,
    })
    .expect("valid design")
}

const TIMER: &str = r#"
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "NAME.h"
static double now(void) { struct timespec ts; clock_gettime(CLOCK_MONOTONIC, &ts); return ts.tv_sec + 1e-9 * ts.tv_nsec; }
int main(void) {
    double in[UP_IN_LEN], out[UP_OUT_LEN], best[9], acc = 0.0;
    int i, r, k;
    for (i = 0; i < UP_IN_LEN; ++i) in[i] = 0.01 * (i % 7) - 0.02;
    in[2 + 2 * UP_N + 2 * UP_N + UP_N] = 1.0; /* b0 estimate of a sane size */
    for (r = 0; r < 9; ++r) {
        double t0 = now();
        for (k = 0; k < REPS; ++k) { in[1] = 1e-3 * (k & 15); NAME_eval(in, out); acc += out[0]; }
        best[r] = (now() - t0) / REPS;
    }
    for (r = 1; r < 9; ++r) { double v = best[r]; k = r - 1; while (k >= 0 && best[k] > v) { best[k + 1] = best[k]; --k; } best[k + 1] = v; }
    printf("%.6g %g\n", best[4], acc);
    return 0;
}
"#;

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("target/scaling");
    std::fs::create_dir_all(&dir).expect("target/scaling");
    println!(
        "{:>3} {:>9} {:>10} {:>9} {:>8} {:>8} {:>9} {:>10} {:>11}",
        "ρ",
        "uncertain",
        "requested",
        "interned",
        "live",
        "C lines",
        "gen ms",
        "gcc -O2 s",
        "eval ns"
    );
    for (rho, unc) in [(2, 5), (3, 5), (4, 6), (5, 2), (6, 1)] {
        let d = design(rho, unc);
        let name = format!("rho{rho}");
        let t0 = Instant::now();
        let model = Model::new(&name, &d, &TimeBasis, 1e-3, None, "scaling").expect("model");
        let src = c::emit(&model);
        let gen_ms = t0.elapsed().as_secs_f64() * 1e3;
        std::fs::write(dir.join(format!("{name}.h")), &src.header).expect("write");
        std::fs::write(dir.join(format!("{name}.c")), &src.source).expect("write");
        let reps = (2_000_000 / model.traced.law.len().max(1)).clamp(100, 1_000_000);
        let timer = TIMER
            .replace("UP_", &format!("{}_", name.to_uppercase()))
            .replace("NAME", &name)
            .replace("REPS", &reps.to_string());
        std::fs::write(dir.join(format!("{name}_timer.c")), timer).expect("write");
        let t0 = Instant::now();
        let ok = Command::new("cc")
            .current_dir(&dir)
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2", "-c"])
            .arg(format!("{name}.c"))
            .status()
            .map(|s| s.success())
            .unwrap_or(false);
        let gcc_s = t0.elapsed().as_secs_f64();
        let eval_ns = if ok {
            let built = Command::new("cc")
                .current_dir(&dir)
                .args(["-std=c99", "-O2", "-o"])
                .arg(format!("{name}_timer"))
                .arg(format!("{name}_timer.c"))
                .arg(format!("{name}.o"))
                .arg("-lm")
                .status()
                .map(|s| s.success())
                .unwrap_or(false);
            let out = built
                .then(|| {
                    Command::new(dir.join(format!("{name}_timer")))
                        .output()
                        .ok()
                })
                .flatten();
            out.and_then(|o| {
                String::from_utf8_lossy(&o.stdout)
                    .split_whitespace()
                    .next()
                    .and_then(|v| v.parse::<f64>().ok())
            })
            .map_or("-".to_string(), |s| format!("{:.0}", s * 1e9))
        } else {
            "cc failed".to_string()
        };
        let s = model.traced.stats;
        println!(
            "{rho:>3} {unc:>9} {:>10} {:>9} {:>8} {:>8} {gen_ms:>9.1} {gcc_s:>10.2} {eval_ns:>11}",
            s.requested,
            s.interned,
            s.live,
            src.source.lines().count()
        );
    }
}
