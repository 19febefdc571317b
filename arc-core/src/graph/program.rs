//! A scheduled graph: the live nodes in topological order as straight-line
//! instructions over numbered temporaries, ready to print or to interpret.

use alloc::format;
use alloc::string::String;
use alloc::vec;
use alloc::vec::Vec;

use super::{Binary, Graph, Id, Node, Sym, Unary};
use crate::Scalar;

/// An instruction operand.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    /// Input slot `k`.
    Input(usize),
    /// A constant.
    Const(f64),
    /// Temporary `k` (the result of instruction `k`).
    Temp(usize),
}

/// One instruction; its result is the next temporary.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Instr {
    /// A one-operand operation.
    Unary(Unary, Operand),
    /// A two-operand operation.
    Binary(Binary, Operand, Operand),
}

/// Straight-line code computing the outputs from the inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    /// Length of the flat input vector.
    pub inputs: usize,
    /// The instructions, temporaries in order.
    pub instrs: Vec<Instr>,
    /// The outputs, in order.
    pub outputs: Vec<Operand>,
}

impl Graph {
    /// Schedule `outputs` (symbols of this graph, or constants) over `inputs`
    /// input slots: the live operations in creation order. Errors if an output
    /// or a live constant is not finite (the traced law would be undefined),
    /// or if an input node lies outside the `inputs` slots.
    pub fn schedule(&self, inputs: usize, outputs: &[Sym<'_>]) -> Result<Program, String> {
        self.schedule_with(inputs, outputs, true)
    }

    /// As [`Graph::schedule`], with non-finite constants allowed when
    /// `finite_constants` is false (the runtime then refuses the samples whose
    /// outputs are not finite, as it would for any other cause).
    pub(crate) fn schedule_with(
        &self,
        inputs: usize,
        outputs: &[Sym<'_>],
        finite_constants: bool,
    ) -> Result<Program, String> {
        self.with_nodes(|nodes| {
            let live = mark_live(nodes, outputs);
            let mut operand = vec![Operand::Const(0.0); nodes.len()];
            let mut instrs = Vec::new();
            for (i, node) in nodes.iter().enumerate() {
                if !live[i] {
                    continue;
                }
                check_leaf(node, inputs, finite_constants)?;
                let of = |id: Id| operand[id.0 as usize];
                operand[i] = match *node {
                    Node::Input(k) => Operand::Input(k as usize),
                    Node::Const(bits) => Operand::Const(f64::from_bits(bits)),
                    Node::Unary(op, a) => {
                        instrs.push(Instr::Unary(op, of(a)));
                        Operand::Temp(instrs.len() - 1)
                    }
                    Node::Binary(op, a, b) => {
                        instrs.push(Instr::Binary(op, of(a), of(b)));
                        Operand::Temp(instrs.len() - 1)
                    }
                };
            }
            let outputs = outputs
                .iter()
                .enumerate()
                .map(|(j, s)| {
                    check_output(j, s, finite_constants)?;
                    Ok(match *s {
                        Sym::Const(v) => Operand::Const(v),
                        Sym::Node(_, id) => operand[id.0 as usize],
                    })
                })
                .collect::<Result<_, String>>()?;
            Ok(Program {
                inputs,
                instrs,
                outputs,
            })
        })
    }
}

/// Which nodes the `outputs` need (operands come before their users, so one
/// backward sweep marks them all).
pub(crate) fn mark_live(nodes: &[Node], outputs: &[Sym<'_>]) -> Vec<bool> {
    let mut live = vec![false; nodes.len()];
    for s in outputs {
        if let Sym::Node(_, id) = s {
            live[id.0 as usize] = true;
        }
    }
    for i in (0..nodes.len()).rev() {
        if !live[i] {
            continue;
        }
        match nodes[i] {
            Node::Unary(_, a) => live[a.0 as usize] = true,
            Node::Binary(_, a, b) => {
                live[a.0 as usize] = true;
                live[b.0 as usize] = true;
            }
            Node::Input(_) | Node::Const(_) => {}
        }
    }
    live
}

/// `Err` for an input slot outside `inputs`, or a non-finite constant when
/// `finite_constants`.
pub(crate) fn check_leaf(node: &Node, inputs: usize, finite_constants: bool) -> Result<(), String> {
    match *node {
        Node::Input(k) if k as usize >= inputs => {
            Err(format!("input slot {k} outside the {inputs} inputs"))
        }
        Node::Const(bits) if finite_constants && !f64::from_bits(bits).is_finite() => Err(format!(
            "the traced law contains the constant {}",
            f64::from_bits(bits)
        )),
        _ => Ok(()),
    }
}

/// `Err` for output `j` being a non-finite constant when `finite_constants`.
pub(crate) fn check_output(j: usize, s: &Sym<'_>, finite_constants: bool) -> Result<(), String> {
    match *s {
        Sym::Const(v) if finite_constants && !v.is_finite() => {
            Err(format!("output {j} is the non-finite constant {v}"))
        }
        _ => Ok(()),
    }
}

/// `op(a)` on any scalar, as the recorded operation (the functions through
/// [`Scalar`], so `f64` gets `libm`'s, exactly [`Unary::apply`]).
#[inline]
pub(crate) fn unary_on<S: Scalar>(op: Unary, a: S) -> S {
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

/// `a op b` on any scalar.
#[inline]
pub(crate) fn binary_on<S: Scalar>(op: Binary, a: S, b: S) -> S {
    match op {
        Binary::Add => a + b,
        Binary::Sub => a - b,
        Binary::Mul => a * b,
        Binary::Div => a / b,
    }
}

impl Program {
    /// Interpret the program (the reference the emitted code is compared with).
    ///
    /// # Panics
    /// If `input.len() != self.inputs`.
    pub fn eval(&self, input: &[f64]) -> Vec<f64> {
        self.eval_on(input)
    }

    /// Interpret the program on any scalar: constants enter as
    /// [`Scalar::from_f64`], every instruction is the scalar's own operation
    /// (on `f64` bit-identical to [`Program::eval`]; on dual numbers the
    /// derivatives of the outputs along the inputs' seeds).
    ///
    /// # Panics
    /// If `input.len() != self.inputs`.
    pub fn eval_on<S: Scalar>(&self, input: &[S]) -> Vec<S> {
        assert_eq!(input.len(), self.inputs, "input length");
        let mut temps: Vec<S> = Vec::with_capacity(self.instrs.len());
        let get = |temps: &Vec<S>, o: Operand| match o {
            Operand::Input(k) => input[k],
            Operand::Const(v) => S::from_f64(v),
            Operand::Temp(k) => temps[k],
        };
        for ins in &self.instrs {
            let v = match *ins {
                Instr::Unary(op, a) => unary_on(op, get(&temps, a)),
                Instr::Binary(op, a, b) => binary_on(op, get(&temps, a), get(&temps, b)),
            };
            temps.push(v);
        }
        self.outputs.iter().map(|&o| get(&temps, o)).collect()
    }

    /// The number of instructions.
    pub fn len(&self) -> usize {
        self.instrs.len()
    }

    /// Whether there is no instruction.
    pub fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }
}
