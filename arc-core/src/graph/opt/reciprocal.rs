//! One reciprocal for repeated divisions by the same value: when a program
//! divides by the same (non-constant) `d` twice or more — the law divides by
//! b̂ in α₁ₐ and in every derivative lane of it — it computes `1/d` once, at the
//! first division, and multiplies by it (a division costs 4–5 times a product
//! in throughput and more in latency). A single division, or one by a constant
//! (the factoring pass has folded those into coefficients), is left as it is.
//!
//! **Rounding.** `a · fl(1/d)` differs from `fl(a/d)` by at most 1.5 ulps.

use std::collections::HashMap;

use super::build::{mapped, Builder};
use crate::graph::{Binary, Instr, Operand, Program};

/// A divisor's identity.
fn divisor(o: Operand) -> Option<(u8, usize)> {
    match o {
        Operand::Input(i) => Some((0, i)),
        Operand::Temp(t) => Some((1, t)),
        Operand::Const(_) => None,
    }
}

/// Rewrite repeated divisions of `program` (see the module docs).
pub(crate) fn share_reciprocals(program: &Program) -> Program {
    let mut count: HashMap<(u8, usize), usize> = HashMap::new();
    for ins in &program.instrs {
        if let Instr::Binary(Binary::Div, _, d) = *ins {
            if let Some(key) = divisor(d) {
                *count.entry(key).or_default() += 1;
            }
        }
    }
    if count.values().all(|&c| c < 2) {
        return program.clone();
    }
    let mut b = Builder::new(usize::MAX);
    let mut map: Vec<Operand> = Vec::with_capacity(program.instrs.len());
    for ins in &program.instrs {
        let o = match *ins {
            Instr::Binary(Binary::Div, a, d)
                if divisor(d).is_some_and(|k| count.get(&k).copied().unwrap_or(0) >= 2) =>
            {
                let (a, d) = (mapped(a, &map), mapped(d, &map));
                let inv = b.binary(Binary::Div, Operand::Const(1.0), d);
                b.binary(Binary::Mul, a, inv)
            }
            ins => b.copy(ins, &map),
        };
        map.push(o);
    }
    let outputs: Vec<Operand> = program.outputs.iter().map(|&o| mapped(o, &map)).collect();
    b.finish(program.inputs, &outputs)
}
