//! A scheduled graph: the live nodes in topological order as straight-line
//! instructions over numbered temporaries, ready to print or to interpret.

use crate::{Binary, Graph, Id, Node, Sym, Unary};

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
    /// or a live constant is not finite (the traced law would be undefined).
    pub fn schedule(&self, inputs: usize, outputs: &[Sym<'_>]) -> Result<Program, String> {
        let nodes = self.nodes.borrow();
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
        let mut operand = vec![Operand::Const(0.0); nodes.len()];
        let mut instrs = Vec::new();
        for (i, node) in nodes.iter().enumerate() {
            if !live[i] {
                continue;
            }
            let of = |id: Id| operand[id.0 as usize];
            operand[i] = match *node {
                Node::Input(k) => {
                    let k = k as usize;
                    if k >= inputs {
                        return Err(format!("input slot {k} outside the {inputs} inputs"));
                    }
                    Operand::Input(k)
                }
                Node::Const(bits) => {
                    let v = f64::from_bits(bits);
                    if !v.is_finite() {
                        return Err(format!("the traced law contains the constant {v}"));
                    }
                    Operand::Const(v)
                }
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
            .map(|(j, s)| match *s {
                Sym::Const(v) if !v.is_finite() => {
                    Err(format!("output {j} is the non-finite constant {v}"))
                }
                Sym::Const(v) => Ok(Operand::Const(v)),
                Sym::Node(_, id) => Ok(operand[id.0 as usize]),
            })
            .collect::<Result<_, _>>()?;
        Ok(Program {
            inputs,
            instrs,
            outputs,
        })
    }
}

impl Program {
    /// Interpret the program (the reference the emitted code is compared with).
    ///
    /// # Panics
    /// If `input.len() != self.inputs`.
    pub fn eval(&self, input: &[f64]) -> Vec<f64> {
        assert_eq!(input.len(), self.inputs, "input length");
        let mut temps = Vec::with_capacity(self.instrs.len());
        let get = |temps: &Vec<f64>, o: Operand| match o {
            Operand::Input(k) => input[k],
            Operand::Const(v) => v,
            Operand::Temp(k) => temps[k],
        };
        for ins in &self.instrs {
            let v = match *ins {
                Instr::Unary(op, a) => op.apply(get(&temps, a)),
                Instr::Binary(op, a, b) => op.apply(get(&temps, a), get(&temps, b)),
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
