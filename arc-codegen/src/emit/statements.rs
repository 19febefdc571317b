//! The statements of one part of a [`Plan`]: one assignment per instruction
//! to its place (register or work slot), then, in the last part, the outputs.

use std::collections::BTreeSet;
use std::fmt::Write;

use super::literal::number;
use super::plan::Plan;
use crate::graph::{Instr, Operand, Program, Unary};

/// `(prefix, s, c, a)` to the statement assigning `(sin a, cos a)` to `(s, c)`.
pub(crate) type SinCos = fn(&str, &str, &str, &str) -> String;

/// How one target language spells the straight-line code.
pub(crate) struct Spelling<'a> {
    /// Input slot `k` (`in[3]`, `gains[2]`).
    pub input: &'a dyn Fn(usize) -> String,
    /// The place output `j` is written to (`out[0]`, `q[1]`).
    pub output: &'a dyn Fn(usize) -> String,
    /// Prefix of the elementary functions (`""` for C's `<math.h>`,
    /// `"::libm::"`, `"::arc::core::__private::libm::"`).
    pub function_prefix: &'a str,
    /// The one statement assigning `(sin a, cos a)` to the places `(s, c)`,
    /// `(prefix, s, c, a)`, where the target has one; otherwise the two calls
    /// are printed side by side.
    pub sincos: Option<SinCos>,
}

/// The statements of part `p` and the arrays they touch.
pub(crate) struct PartText {
    /// The statements, one per line, each prefixed by the indent.
    pub text: String,
    /// The array names the statements read or write (`in`, `w`, `out`, …).
    pub arrays: BTreeSet<String>,
}

/// Print part `p` of `plan` for `program`.
pub(crate) fn part(
    program: &Program,
    plan: &Plan,
    p: usize,
    sp: &Spelling<'_>,
    indent: &str,
) -> PartText {
    let operand = |o: Operand| match o {
        Operand::Input(k) => (sp.input)(k),
        Operand::Const(v) => number(v),
        Operand::Temp(k) => plan.place[k].name(),
    };
    let mut lines: Vec<(String, String)> = Vec::new();
    for k in plan.parts[p].instrs.clone() {
        if plan.skip[k] {
            continue;
        }
        let dst = plan.place[k].name();
        if let (Some(j), Instr::Unary(op, a)) = (plan.partner[k], program.instrs[k]) {
            let a = operand(a);
            let other = plan.place[j].name();
            let (sin, cos) = if op == Unary::Sin {
                (dst, other)
            } else {
                (other, dst)
            };
            match sp.sincos {
                Some(both) => lines.push((String::new(), both(sp.function_prefix, &sin, &cos, &a))),
                None => {
                    let f = sp.function_prefix;
                    lines.push((sin, format!("{f}sin({a})")));
                    lines.push((cos, format!("{f}cos({a})")));
                }
            }
            continue;
        }
        let rhs = match program.instrs[k] {
            Instr::Unary(op, a) => match op.function() {
                Some(f) => format!("{}{f}({})", sp.function_prefix, operand(a)),
                None => format!("-{}", operand(a)),
            },
            Instr::Binary(op, a, b) => {
                let (a, b) = (operand(a), operand(b));
                format!("{a} {} {b}", op.symbol())
            }
        };
        lines.push((dst, rhs));
    }
    if p + 1 == plan.parts.len() {
        for (j, &o) in program.outputs.iter().enumerate() {
            let rhs = operand(o);
            lines.push(((sp.output)(j), rhs));
        }
    }
    let mut text = String::new();
    for (dst, rhs) in &lines {
        if dst.is_empty() {
            let _ = writeln!(text, "{indent}{rhs}");
        } else {
            let _ = writeln!(text, "{indent}{dst} = {rhs};");
        }
    }
    let arrays = array_names(&text);
    PartText { text, arrays }
}

/// The identifiers directly followed by `[` in `text`.
fn array_names(text: &str) -> BTreeSet<String> {
    let bytes = text.as_bytes();
    let mut names = BTreeSet::new();
    for (i, &b) in bytes.iter().enumerate() {
        if b != b'[' {
            continue;
        }
        let start = bytes[..i]
            .iter()
            .rposition(|c| !(c.is_ascii_alphanumeric() || *c == b'_'))
            .map_or(0, |p| p + 1);
        if start < i {
            names.insert(text[start..i].to_string());
        }
    }
    names
}
