//! What an operation costs the runtime's tape interpreter, by the shape of
//! the program: the same number of products, all independent or all in one
//! chain, and the motor's step tape for scale.
//!
//! | row | program |
//! |---|---|
//! | `tape/independent` | 96 products `x_i · x_j` of distinct input pairs: every operation reads inputs alone (depth 1) |
//! | `tape/chain` | `x_0 · x_1 · … `: 96 products, each reading the one before (depth 96) |
//! | `tape/motor_step` | the motor's step tape (`Controller::step_u`'s, `examples/specs/motor.toml`) |
//!
//! The two synthetic tapes have the same operations, one code, and the same
//! words (runs of eight products), so the difference between their rows is
//! the cost of waiting for the previous result: the interpreter writes every
//! result to the register file and the next operation loads it back, so each
//! step of a dependency chain pays a store forwarded to a load on top of the
//! multiplication's own latency. Specialised code keeps such a chain in
//! machine registers. The table printed after the group gives each row per
//! operation and the motor's critical path ([`arc::core::graph::Tape::depth`]).
//!
//! Each row times [`arc::core::graph::Tape::run`] alone, on a register file
//! with its inputs written once before the timing (a run reads them and never
//! writes them).
//!
//! Run: `cargo bench --bench tape`.
#![allow(missing_docs)]

use std::hint::black_box;
use std::path::Path;
use std::time::SystemTime;

use arc::codegen::spec::Spec;
use arc::core::graph::{Graph, Sym, Tape};
use arc::core::Controller;
use criterion::Criterion;

// The table printer goes unused: the per-operation figures are printed here.
#[allow(dead_code)]
mod support;

/// Products in each synthetic tape.
const OPS: usize = 96;
/// Inputs of the synthetic tapes (enough distinct pairs for `OPS`).
const INPUTS: usize = 24;

const ROWS: [&str; 3] = ["independent", "chain", "motor_step"];

/// The two synthetic tapes (module docs), checked to have the same
/// operations and words and the depths they are built to have.
fn synthetic() -> (Tape, Tape) {
    let g = Graph::new();
    let x: Vec<Sym> = (0..INPUTS).map(|k| g.input(k)).collect();
    let pairs: Vec<(usize, usize)> = (0..INPUTS)
        .flat_map(|i| (i + 1..INPUTS).map(move |j| (i, j)))
        .take(OPS)
        .collect();
    let independent: Vec<Sym> = pairs.iter().map(|&(i, j)| x[i] * x[j]).collect();
    let independent = g
        .lower(INPUTS, &independent, true)
        .expect("independent products");
    let mut acc = x[0];
    for k in 0..OPS {
        acc *= x[1 + k % (INPUTS - 1)];
    }
    let chain = g.lower(INPUTS, &[acc], true).expect("a chain of products");
    assert_eq!((independent.len(), chain.len()), (OPS, OPS));
    assert_eq!((independent.depth(), chain.depth()), (1, OPS));
    assert_eq!(independent.dispatch_count(), chain.dispatch_count());
    (independent, chain)
}

/// A register file for `tape` with `inputs` written.
fn loaded(tape: &Tape, inputs: &[f64]) -> Vec<f64> {
    let mut regs = tape.registers();
    regs[..inputs.len()].copy_from_slice(inputs);
    regs
}

fn tape(c: &mut Criterion) {
    let (independent, chain) = synthetic();
    // Factors near 1: the chain's product stays normal.
    let x: Vec<f64> = (0..INPUTS).map(|k| 1.0 + 1e-3 * k as f64).collect();

    let spec = Spec::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/specs/motor.toml"),
    )
    .expect("examples/specs/motor.toml");
    let ctl = Controller::new(
        spec.design,
        spec.basis.clone(),
        spec.sample_time.expect("sample_time"),
        spec.u_max,
    )
    .expect("the motor's controller");
    let motor = ctl.compiled_law().step_tape();
    // A state inside the bounds: θ̂ at its initial value, small filters.
    let mut motor_in = vec![1e-3; motor.inputs()];
    let dim = spec.design.dim_theta();
    let at = motor.inputs() - (spec.design.rho() + 1) - dim;
    motor_in[at..at + dim].copy_from_slice(ctl.theta_hat());
    let mut out = vec![0.0; motor.output_count()];
    motor.eval(&motor_in, &mut motor.registers(), &mut out);
    assert!(out[0].is_finite(), "the motor's u at the state");

    let since = SystemTime::now();
    let mut group = c.benchmark_group("tape");
    for (name, tape, inputs) in [
        ("independent", &independent, &x[..]),
        ("chain", &chain, &x[..]),
        ("motor_step", motor, &motor_in[..]),
    ] {
        let mut regs = loaded(tape, inputs);
        let first = tape.output_register(0);
        group.bench_function(name, |b| {
            b.iter(|| {
                tape.run(black_box(&mut regs));
                black_box(regs[first])
            })
        });
    }
    group.finish();

    let ops = [independent.len(), chain.len(), motor.len()];
    let medians: Vec<Option<f64>> = ROWS
        .iter()
        .map(|r| support::median_ns("tape", r, since))
        .collect();
    println!("tape: medians of this run, per operation");
    for ((row, m), n) in ROWS.iter().zip(&medians).zip(ops) {
        if let Some(m) = m {
            println!(
                "  {row:<12} {:>10}  {n:>3} operations  {:.2} ns / operation",
                support::fmt_ns(*m),
                m / n as f64
            );
        }
    }
    if let [Some(ind), Some(ch), _] = medians[..] {
        println!(
            "  a dependent operation costs {:.1}× an independent one",
            ch / ind
        );
    }
    println!(
        "  motor step tape: {} operations, {} words, depth {} (the critical path in operations)",
        motor.len(),
        motor.dispatch_count(),
        motor.depth()
    );
}

fn main() {
    let mut c = support::config();
    tape(&mut c);
    c.final_summary();
}
