//! Control-sample time against the relative degree: ρ = 2..6 (n = ρ, m = 0,
//! p = 2, basis `[sin(y)·cos(2t), atan(y) + t/2]`), the runtime controller
//! against the compile-time specialised one, on the same spec files.
//!
//! The designs are those of `examples/scaling.rs`, written as spec files in
//! `benches/specs/rho{2..6}.toml`: as many uncertain parameters as the runtime
//! accepts at each depth (ρ = 2: 5 of 5, ρ = 3: 5 of 6, ρ = 4: 6 of 7, ρ = 5:
//! 2 of 8, ρ = 6: 1 of 9), the others known. Stage ρ nests ρ − 1 dual levels
//! with K = 2 + #uncertain directions (rounded up to an instantiated K), so the
//! runtime's cost grows like (2K + 1)^(ρ−1); the specialised code is the traced
//! graph (rewritten by the emitters), whose size grows the same way before
//! hash-consing and folding.
//!
//! Rows: `runtime/rhoN` and `specialised/rhoN`, one full control sample (law,
//! clamped θ̂ update, exact filter advance). Each timed sample steps a fresh
//! copy of the controller as constructed (filters at zero, θ̂ = θ_init; copies
//! made outside the timing, in batches of 64) at one of 64 seeded inputs
//! (y_r = 0.01 sin(2π t) and its ρ derivatives, y a little off it), all
//! checked to give a finite sample first. Fresh copies, because these designs
//! are only a scaling workload: open loop (no plant), their gains drive λ and u
//! to overflow within a few samples at ρ ≥ 4.
//!
//! Every depth is specialised. The generated modules are cut into functions
//! of at most 1000 statements with reused locals, so rustc at the bench
//! profile builds each in seconds (the module alone as an rlib, `-C
//! opt-level=3 -C codegen-units=1`, no LTO: ρ = 4 about 1 s, ρ = 6 about 3.5 s
//! of CPU, `cargo run --release --example scaling`); before that split,
//! ρ = 4..6 took 141–407 s each and were opt-in.
//!
//! Run: `cargo bench --bench scaling`. The runtime at ρ ≥ 4 needs a few MiB of
//! stack (see `arc_core::stage`), which the main thread criterion runs on has.
#![allow(missing_docs)]

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, SystemTime};

use arc::codegen::spec::Spec;
use arc::core::Controller;
use criterion::measurement::WallTime;
use criterion::{BatchSize, BenchmarkGroup, Criterion};

mod support;

arc::derive::from_spec!("specs/rho2.toml", name = rho2);
arc::derive::from_spec!("specs/rho3.toml", name = rho3);
arc::derive::from_spec!("specs/rho4.toml", name = rho4);
arc::derive::from_spec!("specs/rho5.toml", name = rho5);
arc::derive::from_spec!("specs/rho6.toml", name = rho6);

/// Sample time of every scaling spec (s).
const TS: f64 = 1e-3;

/// The seeded inputs `(t, y, [y_r, ẏ_r, …, y_r^(ρ)])`: t = k T_s (k = 0..64),
/// y_r = 0.01 sin(2π t) with its ρ derivatives, y a little off it.
fn inputs<const R: usize>() -> Vec<(f64, f64, [f64; R])> {
    (0..64)
        .map(|k| {
            let t = k as f64 * TS;
            let w = std::f64::consts::TAU;
            let mut yr = [0.0; R];
            let mut amp = 0.01;
            for (i, v) in yr.iter_mut().enumerate() {
                // d^i/dt^i sin(w t) = w^i sin(w t + i π/2)
                *v = amp * (w * t + i as f64 * std::f64::consts::FRAC_PI_2).sin();
                amp *= w;
            }
            (t, yr[0] + 1e-3 * (3.0 * t + 1.0).cos(), yr)
        })
        .collect()
}

/// Fresh copies of the seeded controller per batch (the copies are made
/// outside the timing).
const BATCH: BatchSize = BatchSize::NumIterations(64);

fn runtime_row<const R: usize>(group: &mut BenchmarkGroup<'_, WallTime>, rho: usize) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("specs/rho{rho}.toml"));
    let spec = Spec::from_path(&path).expect("scaling spec");
    assert_eq!(spec.design.rho() + 1, R);
    assert_eq!(spec.sample_time, Some(TS));
    let ctl = Controller::new(spec.design, spec.basis, TS, spec.u_max).expect("controller");
    let inputs = inputs::<R>();
    for (k, (t, y, yr)) in inputs.iter().enumerate() {
        ctl.clone()
            .step(*t, *y, yr)
            .unwrap_or_else(|e| panic!("ρ = {rho}, input {k}: {e}"));
    }
    let mut k = 0;
    group.bench_function(format!("runtime/rho{rho}"), |b| {
        b.iter_batched_ref(
            || {
                k = (k + 1) % inputs.len();
                (ctl.clone(), inputs[k])
            },
            |(ctl, (t, y, yr))| {
                black_box(
                    ctl.step(black_box(*t), black_box(*y), black_box(yr))
                        .map(|s| s.u),
                )
            },
            BATCH,
        )
    });
}

macro_rules! specialised_row {
    ($group:expr, $module:ident, $rho:literal) => {{
        let ctl = $module::Controller::new();
        let inputs = inputs::<{ $rho + 1 }>();
        for (k, (t, y, yr)) in inputs.iter().enumerate() {
            { ctl }
                .step(*t, *y, yr)
                .unwrap_or_else(|e| panic!("ρ = {}, input {k}: {e:?}", $rho));
        }
        let mut k = 0;
        $group.bench_function(concat!("specialised/rho", $rho), |b| {
            b.iter_batched_ref(
                || {
                    k = (k + 1) % inputs.len();
                    (ctl, inputs[k])
                },
                |(ctl, (t, y, yr))| {
                    black_box(ctl.step(black_box(*t), black_box(*y), black_box(yr)))
                },
                BATCH,
            )
        });
    }};
}

fn scaling(c: &mut Criterion) {
    let since = SystemTime::now();
    let mut group = c.benchmark_group("scaling");
    // ρ = 6 on the runtime takes milliseconds per sample: fewer, flat samples.
    group.sample_size(20);
    group.sampling_mode(criterion::SamplingMode::Flat);
    group.measurement_time(Duration::from_secs(3));
    runtime_row::<3>(&mut group, 2);
    specialised_row!(group, rho2, 2);
    runtime_row::<4>(&mut group, 3);
    specialised_row!(group, rho3, 3);
    runtime_row::<5>(&mut group, 4);
    specialised_row!(group, rho4, 4);
    runtime_row::<6>(&mut group, 5);
    specialised_row!(group, rho5, 5);
    runtime_row::<7>(&mut group, 6);
    specialised_row!(group, rho6, 6);
    group.finish();

    let rows: Vec<String> = (2..=6)
        .flat_map(|r| [format!("runtime/rho{r}"), format!("specialised/rho{r}")])
        .collect();
    let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
    let pairs: Vec<(String, String)> = (2..=6)
        .map(|r| (format!("runtime/rho{r}"), format!("specialised/rho{r}")))
        .collect();
    let ratios: Vec<(&str, &str, Option<f64>)> = pairs
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str(), None))
        .collect();
    support::print_table("scaling", &rows, &ratios, since);
}

fn main() {
    let mut c = support::config();
    scaling(&mut c);
    c.final_summary();
}
