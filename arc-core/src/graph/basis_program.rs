//! [`ProgramBasis`]: a basis recorded once as straight-line code over
//! `[t, y, y_r, ẏ_r, ÿ_r]`, then evaluated on any scalar by interpreting that
//! code.
//!
//! A recorded basis is one concrete type for any user basis (the emitters
//! keep its program to print `q(y, t)` on its own). The interpreter
//! [`eval_program`] uses [`Scalar::scale`] / [`Scalar::add_f64`] for an
//! operation with a constant, as the basis-expression evaluator of
//! `arc-codegen` does.

use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

use super::program::unary_on;
use super::{Binary, Graph, Instr, Operand, Program, Sym};
use crate::{Basis, Scalar, BASIS_REFERENCE_LEN};

/// A basis as a recorded program `[t, y, y_r, ẏ_r, ÿ_r] → q`.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgramBasis {
    program: Program,
}

impl ProgramBasis {
    /// Record `basis` on symbols. Errors if an output is a non-finite constant.
    pub fn trace<B: Basis>(basis: &B) -> Result<Self, String> {
        let g = Graph::new();
        let mut q = vec![Sym::Const(0.0); basis.len()];
        let yr = [g.input(2), g.input(3), g.input(4)];
        basis.eval(g.input(1), g.input(0), &yr, &mut q);
        Ok(Self {
            program: g.schedule(2 + BASIS_REFERENCE_LEN, &q)?,
        })
    }

    /// The recorded program (inputs `[t, y, y_r, ẏ_r, ÿ_r]`, outputs `q_1 … q_p`).
    pub fn program(&self) -> &Program {
        &self.program
    }
}

enum Val<S> {
    C(f64),
    V(S),
}

fn apply_binary<S: Scalar>(op: Binary, a: Val<S>, b: Val<S>) -> S {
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

impl Basis for ProgramBasis {
    fn len(&self) -> usize {
        self.program.outputs.len()
    }

    fn eval<S: Scalar>(&self, y: S, t: S, yr: &[S; BASIS_REFERENCE_LEN], out: &mut [S]) {
        let mut input = [t; 2 + BASIS_REFERENCE_LEN];
        input[1] = y;
        input[2..].copy_from_slice(yr);
        eval_program(&self.program, &input, out);
    }
}

/// `program` evaluated on scalar `S` at `input` (its `program.inputs`
/// entries), the outputs written into `out` (as many as both have). An
/// operation with a constant operand uses [`Scalar::scale`] /
/// [`Scalar::add_f64`], so on `f64` the result is bit-for-bit
/// [`Program::eval`]'s; on dual numbers it carries their tangents.
///
/// # Panics
/// If `input` is shorter than `program.inputs`.
pub fn eval_program<S: Scalar>(program: &Program, input: &[S], out: &mut [S]) {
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
                Val::V(a) => unary_on(op, a),
            },
            Instr::Binary(op, a, b) => apply_binary(op, get(&temps, a), get(&temps, b)),
        };
        temps.push(v);
    }
    for (o, &r) in out.iter_mut().zip(&program.outputs) {
        *o = match get(&temps, r) {
            Val::C(c) => S::from_f64(c),
            Val::V(v) => v,
        };
    }
}
