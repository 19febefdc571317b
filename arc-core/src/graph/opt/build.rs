//! [`Builder`]: a new [`Program`] written instruction by instruction, with the
//! tracer's guarantees — hash-consed (an instruction asked for twice is one
//! temporary; commutative operands in a canonical order), constants folded
//! with the runtime's own operations, the tracer's exact simplifications
//! (`x + 0`, `x · 1`, `x · 0`, `−(−x)` …) — and dead instructions dropped when
//! it is finished.

use std::collections::HashMap;

use crate::graph::{Binary, Instr, Operand, Program, Unary};

/// An operand as a hash key (constants by their bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
enum Key {
    Input(usize),
    Const(u64),
    Temp(usize),
}

fn key(o: Operand) -> Key {
    match o {
        Operand::Input(k) => Key::Input(k),
        Operand::Const(v) => Key::Const(v.to_bits()),
        Operand::Temp(k) => Key::Temp(k),
    }
}

/// An instruction as a hash key.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum InstrKey {
    Unary(Unary, Key),
    Binary(Binary, Key, Key),
}

/// A program under construction.
#[derive(Debug)]
pub(crate) struct Builder {
    instrs: Vec<Instr>,
    index: HashMap<InstrKey, usize>,
    /// Inputs from this slot on are the tuning (gains and bounds read at run time).
    first_tuning: usize,
    /// Whether each temporary depends on the tuning and constants only.
    tuning_only: Vec<bool>,
}

impl Builder {
    /// An empty program whose inputs from slot `first_tuning` on are the
    /// tuning (`usize::MAX`: none).
    pub(crate) fn new(first_tuning: usize) -> Self {
        Self {
            instrs: Vec::new(),
            index: HashMap::new(),
            first_tuning,
            tuning_only: Vec::new(),
        }
    }

    /// Whether `o` depends on the tuning and constants only.
    pub(crate) fn tuning_only(&self, o: Operand) -> bool {
        match o {
            Operand::Const(_) => true,
            Operand::Input(k) => k >= self.first_tuning,
            Operand::Temp(t) => self.tuning_only[t],
        }
    }

    fn push(&mut self, k: InstrKey, ins: Instr) -> Operand {
        if let Some(&t) = self.index.get(&k) {
            return Operand::Temp(t);
        }
        let pure = match ins {
            Instr::Unary(_, a) => self.tuning_only(a),
            Instr::Binary(_, a, b) => self.tuning_only(a) && self.tuning_only(b),
        };
        self.instrs.push(ins);
        self.tuning_only.push(pure);
        let t = self.instrs.len() - 1;
        self.index.insert(k, t);
        Operand::Temp(t)
    }

    /// `op a`, folded when `a` is a constant; `−(−x) = x`.
    pub(crate) fn unary(&mut self, op: Unary, a: Operand) -> Operand {
        if let Operand::Const(v) = a {
            return Operand::Const(op.apply(v));
        }
        if op == Unary::Neg {
            if let Operand::Temp(t) = a {
                if let Instr::Unary(Unary::Neg, inner) = self.instrs[t] {
                    return inner;
                }
            }
        }
        self.push(InstrKey::Unary(op, key(a)), Instr::Unary(op, a))
    }

    /// `a op b`, folded on constants, with the tracer's exact simplifications.
    // The guards spell out `c == 0.0` (true for ±0) instead of float patterns.
    #[allow(clippy::redundant_guards)]
    pub(crate) fn binary(&mut self, op: Binary, a: Operand, b: Operand) -> Operand {
        let konst = |o: Operand| match o {
            Operand::Const(v) => Some(v),
            _ => None,
        };
        match (op, konst(a), konst(b)) {
            (_, Some(x), Some(y)) => return Operand::Const(op.apply(x, y)),
            (Binary::Add | Binary::Sub, _, Some(c)) if c == 0.0 => return a,
            (Binary::Add, Some(c), _) if c == 0.0 => return b,
            (Binary::Sub, Some(c), _) if c == 0.0 => return self.unary(Unary::Neg, b),
            (Binary::Mul | Binary::Div, _, Some(c)) if c == 1.0 => return a,
            (Binary::Mul, Some(c), _) if c == 1.0 => return b,
            (Binary::Mul, _, Some(c)) | (Binary::Div, _, Some(c)) if c == -1.0 => {
                return self.unary(Unary::Neg, a)
            }
            (Binary::Mul, Some(c), _) if c == -1.0 => return self.unary(Unary::Neg, b),
            (Binary::Mul, _, Some(c)) | (Binary::Mul, Some(c), _) if c == 0.0 => {
                return Operand::Const(0.0)
            }
            _ => {}
        }
        let (a, b) = ordered(op, a, b);
        self.push(
            InstrKey::Binary(op, key(a), key(b)),
            Instr::Binary(op, a, b),
        )
    }

    /// Instruction `ins` of another program whose temporaries this builder
    /// computes as `map` (old temporary `k` is `map[k]`).
    pub(crate) fn copy(&mut self, ins: Instr, map: &[Operand]) -> Operand {
        match ins {
            Instr::Unary(op, a) => self.unary(op, mapped(a, map)),
            Instr::Binary(op, a, b) => self.binary(op, mapped(a, map), mapped(b, map)),
        }
    }

    /// The program computing `outputs` from `inputs` slots: the instructions
    /// they need, in the order they were written, renumbered.
    pub(crate) fn finish(self, inputs: usize, outputs: &[Operand]) -> Program {
        let n = self.instrs.len();
        let mut live = vec![false; n];
        let mark = |o: Operand, live: &mut Vec<bool>| {
            if let Operand::Temp(t) = o {
                live[t] = true;
            }
        };
        for &o in outputs {
            mark(o, &mut live);
        }
        for k in (0..n).rev() {
            if !live[k] {
                continue;
            }
            match self.instrs[k] {
                Instr::Unary(_, a) => mark(a, &mut live),
                Instr::Binary(_, a, b) => {
                    mark(a, &mut live);
                    mark(b, &mut live);
                }
            }
        }
        let mut new_index = vec![usize::MAX; n];
        let mut instrs = Vec::with_capacity(live.iter().filter(|&&l| l).count());
        let map = |o: Operand, new_index: &[usize]| match o {
            Operand::Temp(t) => Operand::Temp(new_index[t]),
            o => o,
        };
        for k in 0..n {
            if !live[k] {
                continue;
            }
            instrs.push(match self.instrs[k] {
                Instr::Unary(op, a) => Instr::Unary(op, map(a, &new_index)),
                Instr::Binary(op, a, b) => {
                    Instr::Binary(op, map(a, &new_index), map(b, &new_index))
                }
            });
            new_index[k] = instrs.len() - 1;
        }
        Program {
            inputs,
            instrs,
            outputs: outputs.iter().map(|&o| map(o, &new_index)).collect(),
        }
    }
}

/// Operand `o` of another program whose temporaries are `map`.
pub(crate) fn mapped(o: Operand, map: &[Operand]) -> Operand {
    match o {
        Operand::Temp(t) => map[t],
        o => o,
    }
}

/// Commutative operands in key order (so `a + b` and `b + a` are one entry).
fn ordered(op: Binary, a: Operand, b: Operand) -> (Operand, Operand) {
    if op.commutes() && key(b) < key(a) {
        (b, a)
    } else {
        (a, b)
    }
}
