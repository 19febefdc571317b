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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::Spec;
    use arc_graph::trace::{trace_law_with, TuningInputs};
    use arc_graph::ProgramBasis;

    /// On `f64` the interpreter is bit-for-bit `Program::eval` (the reference
    /// the emitted code is compared with), on the motor's law with its gains
    /// as inputs, at pseudo-random states.
    #[test]
    fn on_f64_it_is_program_eval_bit_for_bit() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/specs/motor.toml");
        let spec = Spec::from_path(&path).unwrap();
        let pb = ProgramBasis::trace(&spec.basis).unwrap();
        let traced = trace_law_with(&spec.design, &pb, TuningInputs::Runtime).unwrap();
        let p = &traced.law;
        let gains = traced.gains.unwrap().flatten(&spec.design.gains());
        let mut seed = 0x1234_5678_9ABC_DEF1_u64;
        for _ in 0..20 {
            let mut input: Vec<f64> = (0..p.inputs - gains.len())
                .map(|_| {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                })
                .collect();
            let l = traced.layout;
            // θ̂ inside the motor's bounds: b0 at 25.
            for j in 0..l.dim {
                input[l.theta() + j] = spec.design.theta_init()[j];
            }
            input.extend_from_slice(&gains);
            let a = eval_on::<f64>(p, &input).unwrap();
            let b = p.eval(&input);
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(x.to_bits(), y.to_bits());
            }
        }
        assert!(eval_on::<f64>(p, &[0.0]).is_err());
    }
}
