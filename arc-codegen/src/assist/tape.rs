//! The traced law ([`arc_graph::Program`]) evaluated on any [`Scalar`].
//!
//! [`Program::eval`] interprets the straight-line code on `f64`; the
//! sampled-loop check needs it on forward-mode dual numbers of run-time width
//! (the derivatives of `u` with respect to `y`, η, λ and ψ, up to
//! `1 + 2n + p·n` directions), which the nested-dual recursion of `arc-core`
//! cannot give without an instantiation per width. Interpreting the recorded
//! program costs one dual operation per instruction, whatever `ρ` is.
//!
//! An operation with a constant operand uses [`Scalar::scale`] /
//! [`Scalar::add_f64`], as the basis interpreter of `arc-graph` does, so on
//! `f64` the result is bit-for-bit [`Program::eval`]'s.

use arc_core::Scalar;
use arc_graph::{Binary, Instr, Operand, Program, Unary};

fn unary<S: Scalar>(op: Unary, a: S) -> S {
    match op {
        Unary::Neg => -a,
        Unary::Sin => a.sin(),
        Unary::Cos => a.cos(),
        Unary::Tan => a.tan(),
        Unary::Exp => a.exp(),
        Unary::Ln => a.ln(),
        Unary::Sqrt => a.sqrt(),
        Unary::Tanh => a.tanh(),
        Unary::Atan => a.atan(),
    }
}

/// An operand: a plain constant or a value of `S`.
enum Val<S> {
    C(f64),
    V(S),
}

fn binary<S: Scalar>(op: Binary, a: Val<S>, b: Val<S>) -> S {
    match (a, b) {
        (Val::C(x), Val::C(y)) => S::from_f64(op.apply(x, y)),
        (Val::V(a), Val::C(c)) => match op {
            Binary::Add => a.add_f64(c),
            Binary::Sub => a.add_f64(-c),
            Binary::Mul => a.scale(c),
            Binary::Div => a / S::from_f64(c),
        },
        (Val::C(c), Val::V(b)) => match op {
            Binary::Add => b.add_f64(c),
            Binary::Sub => (-b).add_f64(c),
            Binary::Mul => b.scale(c),
            Binary::Div => S::from_f64(c) / b,
        },
        (Val::V(a), Val::V(b)) => match op {
            Binary::Add => a + b,
            Binary::Sub => a - b,
            Binary::Mul => a * b,
            Binary::Div => a / b,
        },
    }
}

/// Evaluate `program` at `input` (`program.inputs` entries) on scalar `S`.
///
/// # Errors
/// If `input` does not have `program.inputs` entries.
pub fn eval_on<S: Scalar>(program: &Program, input: &[S]) -> Result<Vec<S>, String> {
    if input.len() != program.inputs {
        return Err(format!(
            "the traced law takes {} inputs, {} given",
            program.inputs,
            input.len()
        ));
    }
    let mut temps: Vec<S> = Vec::with_capacity(program.instrs.len());
    let get = |temps: &Vec<S>, o: Operand| match o {
        Operand::Input(k) => Val::V(input[k]),
        Operand::Const(c) => Val::C(c),
        Operand::Temp(k) => Val::V(temps[k]),
    };
    for ins in &program.instrs {
        let v = match *ins {
            Instr::Unary(op, a) => match get(&temps, a) {
                Val::C(c) => S::from_f64(op.apply(c)),
                Val::V(a) => unary(op, a),
            },
            Instr::Binary(op, a, b) => binary(op, get(&temps, a), get(&temps, b)),
        };
        temps.push(v);
    }
    Ok(program
        .outputs
        .iter()
        .map(|&o| match get(&temps, o) {
            Val::C(c) => S::from_f64(c),
            Val::V(v) => v,
        })
        .collect())
}
