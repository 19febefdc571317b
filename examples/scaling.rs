//! Scaling report of the code generator: for ρ = 2..6 (n = ρ, m = 0, p = 2,
//! a time-dependent basis), trace the law and print the graph sizes
//! (operations requested by the recursion, nodes after hash-consing and
//! folding, live instructions as traced, instructions after the emitters'
//! rewrites), how the printed law is cut (functions, work-array slots), the
//! generation time, the compile times of the generated C (`cc -O2`) and of the
//! generated `no_std` Rust module (`rustc`, opt-level 3, one codegen unit: the
//! bench profile's LLVM work, no LTO) and the generated `NAME_eval`'s median
//! time, with the rewrites and without (`--no-passes` variant compiled
//! alongside). The number of uncertain parameters is kept where it was before
//! the derivative engine (ρ ≤ 3: all 5; ρ = 4: 6; ρ = 5: 2; ρ = 6: 1), so
//! that the compile-time columns stay comparable; every parameter uncertain
//! at ρ = 6 prints a law too large to compile in reasonable time.
//!
//! Compile times are CPU seconds of the compiler (user + system, from
//! `/proc/self/stat`'s waited-for children; wall seconds elsewhere), so that
//! other jobs on the machine do not inflate them; the load average is printed
//! with the table.
//!
//! First, the derivative engine's own table for ρ = 2..6 (n = ρ, m = 0,
//! p = 2) with **every** parameter uncertain: the graph's size after each
//! stage (stage `i` and the tangents it needed), the live operations of the
//! runtime tape, its registers and bytes, the wall time of trace + tangents +
//! lowering (`Law::new`, one run; the runtime `Controller` does this at
//! construction) and the medians of the runtime law (`Law::evaluate`) and of
//! one runtime control sample (`Controller::step` on fresh copies).
//!
//! Run: `cargo run --release --example scaling [-- --no-rustc | --engine]`
//! (needs `cc`; rustc and the `libm` rlib of this build for the Rust column;
//! `--engine` prints the engine's table only).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use arc::codegen::emit::opt::Passes;
use arc::codegen::emit::{c, rust, Model};
use arc::core::law::Law;
use arc::core::stage::StageInput;
use arc::core::{Basis, Complex, Controller, Design, DesignSpec, ObserverSpec, Scalar, StepSpec};

/// q = [sin(y)·cos(2t), atan(y) + t/2].
#[derive(Clone, Copy)]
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

/// CPU seconds (user + system) of the waited-for children so far, where
/// `/proc/self/stat` has them (Linux; clock ticks of 1/100 s).
fn children_cpu() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; cutime, cstime are 16, 17.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(13)?.parse::<f64>().ok()? + f.get(14)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Run `cmd`; its CPU seconds (wall seconds where those are unknown), or why it failed.
fn timed(cmd: &mut Command) -> Result<f64, String> {
    let (cpu0, t0) = (children_cpu(), Instant::now());
    let out = cmd.output().map_err(|e| format!("cannot run: {e}"))?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr)
            .lines()
            .take(3)
            .collect::<Vec<_>>()
            .join(" / "));
    }
    Ok(match (cpu0, children_cpu()) {
        (Some(a), Some(b)) => b - a,
        _ => t0.elapsed().as_secs_f64(),
    })
}

/// The `libm` rlib next to this binary (`target/<profile>/deps`), for rustc.
fn libm_rlib() -> Option<PathBuf> {
    let deps = std::env::current_exe()
        .ok()?
        .parent()?
        .parent()?
        .join("deps");
    std::fs::read_dir(&deps)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("liblibm-") && n.ends_with(".rlib"))
        })
        .min()
}

/// Compile `NAME.c` (with `-O2`) and time its `NAME_eval` (median ns).
fn c_column(dir: &Path, name: &str, src: &c::CSource, reps: usize) -> (String, String) {
    std::fs::write(dir.join(format!("{name}.h")), &src.header).expect("write");
    std::fs::write(dir.join(format!("{name}.c")), &src.source).expect("write");
    let timer = TIMER
        .replace("UP_", &format!("{}_", name.to_uppercase()))
        .replace("NAME", name)
        .replace("REPS", &reps.to_string());
    std::fs::write(dir.join(format!("{name}_timer.c")), timer).expect("write");
    let compiled = timed(
        Command::new("cc")
            .current_dir(dir)
            .args([
                "-std=c99",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-O2",
                "-c",
            ])
            .arg(format!("{name}.c")),
    );
    let gcc = match &compiled {
        Ok(s) => format!("{s:.2}"),
        Err(e) => {
            eprintln!("{name}: cc failed: {e}");
            return ("cc failed".into(), "-".into());
        }
    };
    let linked = timed(
        Command::new("cc")
            .current_dir(dir)
            .args(["-std=c99", "-O2", "-o"])
            .arg(format!("{name}_timer"))
            .arg(format!("{name}_timer.c"))
            .arg(format!("{name}.o"))
            .arg("-lm"),
    );
    let ns = linked
        .ok()
        .and_then(|_| {
            Command::new(dir.join(format!("{name}_timer")))
                .output()
                .ok()
        })
        .and_then(|o| {
            String::from_utf8_lossy(&o.stdout)
                .split_whitespace()
                .next()
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or("-".to_string(), |s| format!("{:.0}", s * 1e9));
    (gcc, ns)
}

/// Median of `f`'s wall time over `reps` calls (ns), `f` called on call `k`.
fn median_ns(reps: usize, mut f: impl FnMut(usize)) -> f64 {
    let mut v: Vec<f64> = (0..reps)
        .map(|k| {
            let t = Instant::now();
            f(k);
            t.elapsed().as_secs_f64() * 1e9
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[reps / 2]
}

/// The engine's table (module docs).
fn engine_table() {
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "derivative engine, every parameter uncertain (n = ρ, m = 0, p = 2); one trace each; load average {}",
        load.split_whitespace().next().unwrap_or("?")
    );
    println!(
        "{:>2} {:>4} {:>44} {:>8} {:>5} {:>9} {:>9} {:>10} {:>10}",
        "ρ",
        "unc",
        "graph nodes after stage 1..ρ",
        "tape ops",
        "regs",
        "tape KiB",
        "build ms",
        "law ns",
        "step ns"
    );
    for rho in 2..=6 {
        let d = design(rho, rho + 3);
        let t0 = Instant::now();
        let law = Law::new(&d, &TimeBasis).expect("law");
        let build_ms = t0.elapsed().as_secs_f64() * 1e3;
        let stats = law.stats();
        let nodes: Vec<String> = stats.stage_nodes[..rho]
            .iter()
            .map(|n| n.to_string())
            .collect();
        let tape = law.tape();
        let kib = (tape.bytes() + 8 * tape.register_count()) as f64 / 1024.0;
        // A state near rest: small filter values, θ̂ at the centre.
        let mut x = StageInput::zeros();
        x.t = 0.1;
        x.y = 1e-3;
        x.theta[..d.dim_theta()].copy_from_slice(d.theta_init());
        x.yr[0] = 1e-3;
        let reps = (20_000_000 / tape.len().max(1)).clamp(21, 20_001);
        let law_ns = median_ns(reps, |k| {
            x.y = 1e-3 + 1e-9 * k as f64;
            std::hint::black_box(law.evaluate(std::hint::black_box(&x)).expect("law"));
        });
        let ctl = Controller::new(d, TimeBasis, 1e-3, None).expect("controller");
        // Fresh copies, each stepped once (open loop, u grows within a few
        // samples of a deep design); made before the timing.
        let steps = reps.min(2001);
        let mut copies = vec![ctl; steps];
        let yr = [1e-3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let step_ns = median_ns(steps, |k| {
            std::hint::black_box(
                copies[k]
                    .step(0.0, std::hint::black_box(1e-3), &yr[..=rho])
                    .expect("sample"),
            );
        });
        println!(
            "{rho:>2} {:>4} {:>44} {:>8} {:>5} {kib:>9.1} {build_ms:>9.1} {law_ns:>10.0} {step_ns:>10.0}",
            d.uncertain().len(),
            nodes.join(" "),
            tape.len(),
            tape.registers_used(),
        );
    }
    println!();
}

fn main() {
    let no_rustc = std::env::args().any(|a| a == "--no-rustc");
    engine_table();
    if std::env::args().any(|a| a == "--engine") {
        return;
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/scaling");
    std::fs::create_dir_all(&dir).expect("target/scaling");
    let libm = if no_rustc { None } else { libm_rlib() };
    if !no_rustc && libm.is_none() {
        eprintln!("no libm rlib next to this binary: the rustc column is left out");
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "load average {} on {} cpus; compile times in CPU seconds",
        load.split_whitespace().next().unwrap_or("?"),
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    println!(
        "{:>2} {:>4} {:>9} {:>8} {:>7} {:>6} {:>5} {:>5} {:>7} {:>7} {:>8} {:>7} {:>9}",
        "ρ",
        "unc",
        "requested",
        "interned",
        "traced",
        "opt",
        "parts",
        "work",
        "gen ms",
        "gcc -O2",
        "rustc -O",
        "eval ns",
        "unopt ns"
    );
    for (rho, unc) in [(2, 5), (3, 5), (4, 6), (5, 2), (6, 1)] {
        let d = design(rho, unc);
        let name = format!("rho{rho}");
        let t0 = Instant::now();
        let model = Model::new(&name, &d, &TimeBasis, 1e-3, None, "scaling").expect("model");
        let src = c::emit(&model);
        let gen_ms = t0.elapsed().as_secs_f64() * 1e3;
        let reps = (2_000_000 / model.law.len().max(1)).clamp(100, 1_000_000);
        let (gcc, ns) = c_column(&dir, &name, &src, reps);
        // The traced program printed as it is, for the eval comparison.
        let mut plain = model.clone().with_passes(Passes::NONE);
        plain.name = format!("{name}_plain");
        let (_, plain_ns) = c_column(&dir, &format!("{name}_plain"), &c::emit(&plain), reps);
        let rustc = match &libm {
            None => "-".to_string(),
            Some(libm) => {
                let file = dir.join(format!("{name}.rs"));
                std::fs::write(&file, rust::emit(&model).expect("Rust parses")).expect("write");
                match timed(
                    Command::new("rustc")
                        .current_dir(&dir)
                        .args(["--edition", "2021", "--crate-type", "lib", "--crate-name"])
                        .arg(&name)
                        .args(["-C", "opt-level=3", "-C", "codegen-units=1", "--extern"])
                        .arg(format!("libm={}", libm.display()))
                        .arg("-o")
                        .arg(dir.join(format!("lib{name}.rlib")))
                        .arg(&file),
                ) {
                    Ok(s) => format!("{s:.2}"),
                    Err(e) => {
                        eprintln!("{name}: rustc failed: {e}");
                        "failed".into()
                    }
                }
            }
        };
        let s = model.traced.stats;
        let plan = (
            src.source
                .matches("static ARC_NOINLINE void")
                .count()
                .max(1),
            src.source
                .lines()
                .find_map(|l| {
                    l.trim()
                        .strip_prefix("double w[")
                        .and_then(|r| r.strip_suffix("];"))
                })
                .unwrap_or("0")
                .to_string(),
        );
        println!(
            "{rho:>2} {unc:>4} {:>9} {:>8} {:>7} {:>6} {:>5} {:>5} {gen_ms:>7.0} {gcc:>7} {rustc:>8} {ns:>7} {plain_ns:>9}",
            s.requested,
            s.interned,
            s.live,
            model.law.len(),
            plan.0,
            plan.1,
        );
    }
}
