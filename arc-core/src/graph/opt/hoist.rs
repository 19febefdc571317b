//! Work on the tuning alone taken out of the law: with gains and bounds read
//! at run time (a generated `Tuning`), everything the law computes from them
//! and constants only — `(c_φ Γ)²`, `‖θ_M‖²/(4ε)`, `1/b_min`, products of
//! gains the factoring pass puts at the front of a monomial — is the same at
//! every sample. It is split into a program of its own, `derive`: tuning →
//! derived values, run once when the tuning is set; the law reads the derived
//! values as inputs instead of the tuning.
//!
//! Exact: the same operations on the same values, in the same order.

use super::build::{mapped, Builder};
use crate::graph::{Instr, Operand, Program};

/// `program` with inputs `[state (first_tuning), tuning]` split into
/// `(derive, law)`: `derive` maps the tuning (its inputs `0..`) to the derived
/// values; `law` reads `[state, derived]`.
pub(crate) fn hoist(program: &Program, first_tuning: usize) -> (Program, Program) {
    let n = program.instrs.len();
    let mut only = vec![false; n];
    let is_only = |o: Operand, only: &[bool]| match o {
        Operand::Const(_) => true,
        Operand::Input(k) => k >= first_tuning,
        Operand::Temp(t) => only[t],
    };
    for (k, ins) in program.instrs.iter().enumerate() {
        only[k] = match *ins {
            Instr::Unary(_, a) => is_only(a, &only),
            Instr::Binary(_, a, b) => is_only(a, &only) && is_only(b, &only),
        };
    }
    // The frontier: tuning-only values read by the rest of the law or output.
    let mut derived: Vec<Operand> = Vec::new();
    let mut slot_of_input = vec![usize::MAX; program.inputs];
    let mut slot_of_temp = vec![usize::MAX; n];
    let mut need = |o: Operand, derived: &mut Vec<Operand>| {
        let slot = match o {
            Operand::Input(k) if k >= first_tuning => &mut slot_of_input[k],
            Operand::Temp(t) if only[t] => &mut slot_of_temp[t],
            _ => return,
        };
        if *slot == usize::MAX {
            *slot = derived.len();
            derived.push(o);
        }
    };
    for (k, ins) in program.instrs.iter().enumerate() {
        if only[k] {
            continue;
        }
        match *ins {
            Instr::Unary(_, a) => need(a, &mut derived),
            Instr::Binary(_, a, b) => {
                need(a, &mut derived);
                need(b, &mut derived);
            }
        }
    }
    for &o in &program.outputs {
        need(o, &mut derived);
    }

    // derive: the tuning-only instructions, inputs renumbered from 0.
    let shift = |o: Operand| match o {
        Operand::Input(k) => Operand::Input(k - first_tuning),
        o => o,
    };
    let mut d = Builder::new(usize::MAX);
    let mut map = vec![Operand::Const(0.0); n];
    for (k, ins) in program.instrs.iter().enumerate() {
        if !only[k] {
            continue;
        }
        let ins = match *ins {
            Instr::Unary(op, a) => Instr::Unary(op, shift(a)),
            Instr::Binary(op, a, b) => Instr::Binary(op, shift(a), shift(b)),
        };
        map[k] = d.copy(ins, &map);
    }
    let outs: Vec<Operand> = derived.iter().map(|&o| mapped(shift(o), &map)).collect();
    let derive = d.finish(program.inputs - first_tuning, &outs);

    // law: the rest, a derived value read as input `first_tuning + slot`.
    let mut l = Builder::new(usize::MAX);
    let mut map = vec![Operand::Const(0.0); n];
    let read = |o: Operand, map: &[Operand]| match o {
        Operand::Input(k) if k >= first_tuning => Operand::Input(first_tuning + slot_of_input[k]),
        Operand::Temp(t) if only[t] => Operand::Input(first_tuning + slot_of_temp[t]),
        o => mapped(o, map),
    };
    for (k, ins) in program.instrs.iter().enumerate() {
        if only[k] {
            continue;
        }
        map[k] = match *ins {
            Instr::Unary(op, a) => l.unary(op, read(a, &map)),
            Instr::Binary(op, a, b) => l.binary(op, read(a, &map), read(b, &map)),
        };
    }
    let outs: Vec<Operand> = program.outputs.iter().map(|&o| read(o, &map)).collect();
    let law = l.finish(first_tuning + derived.len(), &outs);
    (derive, law)
}
