//! Emitters: the traced law plus the sampled loop as Rust or C99 source.
//!
//! Both targets print the same [`Program`] — one
//! `const` per live node, in schedule order — and the same sampled loop as
//! [`arc_core::Controller::step`], with its constants baked in at generation:
//! the exact ZOH matrices Φ, Γ_en, Γ_d for the chosen sample time, the bounds
//! θ_min, θ_max, Γ, θ_init and the actuator limit. Per sample (DESIGN.md §4):
//! `eval` at `(t, y, filters, θ̂, y_r…)`; reject non-finite inputs or outputs
//! with the state untouched; saturate; `θ̂ ← clamp(θ̂ + T_s Proj(Γτ))`; advance
//! η (input y), λ (the applied u), ψ_j (input q_j(y, t)) — every sum in the
//! runtime's order, so the generated loop follows the runtime sample by sample.

pub mod c;
mod literal;
pub mod rust;

use arc_core::filter::Zoh;
use arc_core::theta::ParamKind;
use arc_core::{Basis, Design};

use std::fmt::Write;

use crate::graph::trace::{trace_law_with, GainLayout, TracedLaw, TuningInputs};
use crate::graph::ProgramBasis;
use crate::graph::{Instr, Operand, Program};

/// Everything an emitter prints: the traced law and the loop's constants.
#[derive(Clone, Debug)]
pub struct Model {
    /// Name of the generated controller (an identifier).
    pub name: String,
    /// The traced law and basis.
    pub traced: TracedLaw,
    /// Sample time T_s (s).
    pub sample_time: f64,
    /// `Φ = e^(A0 T_s)`, row by row.
    pub phi: Vec<Vec<f64>>,
    /// `Γ_en`.
    pub gamma_en: Vec<f64>,
    /// `Γ_d`.
    pub gamma_d: Vec<f64>,
    /// θ_min.
    pub theta_min: Vec<f64>,
    /// θ_max.
    pub theta_max: Vec<f64>,
    /// θ_init.
    pub theta_init: Vec<f64>,
    /// Γ (zero on known parameters).
    pub gamma: Vec<f64>,
    /// Whether each parameter is known.
    pub known: Vec<bool>,
    /// The design's gains flattened in [`GainLayout`] order (the runtime
    /// gains' defaults when the law reads them at run time).
    pub gains: Vec<f64>,
    /// Actuator limit, if any.
    pub u_max: Option<f64>,
    /// One line saying where this came from (printed in the header comment).
    pub origin: String,
}

/// Why generation failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GenError {
    /// The name is not usable for the generated controller (see [`name_problem`]).
    #[error("--name {name:?}: {why}", name = .0, why = name_problem(.0).unwrap_or_default())]
    Name(String),
    /// The sample time or the limit was rejected.
    #[error("{0}")]
    Design(#[from] arc_core::DesignError),
    /// The trace failed.
    #[error("tracing the law: {0}")]
    Trace(String),
    /// A constant of the generated code is not finite.
    #[error("{0}")]
    NonFinite(String),
}

const KEYWORDS: &[&str] = &[
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "as",
    "async",
    "await",
    "crate",
    "dyn",
    "false",
    "fn",
    "impl",
    "in",
    "let",
    "loop",
    "match",
    "mod",
    "move",
    "mut",
    "pub",
    "ref",
    "self",
    "Self",
    "super",
    "trait",
    "true",
    "type",
    "unsafe",
    "use",
    "where",
    "abstract",
    "become",
    "box",
    "final",
    "macro",
    "override",
    "priv",
    "try",
    "typeof",
    "unsized",
    "virtual",
    "yield",
    "gen",
    "bool",
    "nullptr",
    "alignas",
    "alignof",
    "static_assert",
    "thread_local",
    "constexpr",
];

/// Macros of the C and POSIX headers a controller's header is included next
/// to that a generated macro `NAME_…` could redefine (`R_OK` of `<unistd.h>`
/// for `--name r`).
const LIBRARY_MACROS: &[&str] = &["F_OK", "R_OK", "W_OK", "X_OK"];

/// The longest accepted name of a generated controller.
pub const MAX_NAME_LEN: usize = 64;

/// Why `name` cannot name a generated controller, or `None` if it can.
///
/// The name prefixes every public C symbol (`NAME_eval`, `NAME_state`, …),
/// upper-cased every macro (`NAME_H`, `NAME_OK`, …) and is the Rust module's
/// file name, so it must be an identifier in both languages that is not a
/// keyword, and must not produce a name reserved to the C implementation: no
/// leading underscore (reserved at file scope, and `_` + capital — the header
/// guard of `--name _math` is glibc's `_MATH_H` — everywhere), no double
/// underscore, no macro of the C/POSIX headers. The generated file's internal
/// symbols cannot collide with any accepted name (see [`c::INTERNAL_SYMBOLS`]).
pub fn name_problem(name: &str) -> Option<String> {
    let mut chars = name.chars();
    let shape = matches!(chars.next(), Some(c) if c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_');
    if name.starts_with('_') {
        return Some(format!(
            "a name starting with `_` is reserved in C: its header guard `{}_H` would have the form of the system headers' own (glibc's <math.h> is guarded by `_MATH_H`); start with a letter",
            name.to_uppercase()
        ));
    }
    if !shape {
        return Some(
            "a generated controller's name must be a letter followed by letters, digits or `_` ([A-Za-z][A-Za-z0-9_]*)"
                .into(),
        );
    }
    if name.len() > MAX_NAME_LEN {
        return Some(format!(
            "{} characters: at most {MAX_NAME_LEN} (it names the files and prefixes every symbol)",
            name.len()
        ));
    }
    if name.contains("__") {
        return Some("a double underscore is reserved to C and C++ implementations".into());
    }
    if KEYWORDS.contains(&name) {
        return Some(format!("`{name}` is a C or Rust keyword"));
    }
    let up = name.to_uppercase();
    if let Some(m) = c::MACRO_SUFFIXES
        .iter()
        .map(|s| format!("{up}_{s}"))
        .find(|m| LIBRARY_MACROS.contains(&m.as_str()))
    {
        return Some(format!(
            "its macro `{m}` would redefine the C library's (<unistd.h>)"
        ));
    }
    None
}

/// Whether `name` is usable as the generated controller's name ([`name_problem`]).
pub fn valid_name(name: &str) -> bool {
    name_problem(name).is_none()
}

/// `text` made safe inside a generated comment — `//` or `//!` in Rust,
/// `/* */` in C: control characters (a newline would end the comment and let
/// the rest be code), Unicode line separators and bidirectional controls are
/// written as `\u{…}` escapes; with `c_block`, also `*/`, `/*` and `??`
/// (a trigraph) are broken up.
pub fn comment_text(text: &str, c_block: bool) -> String {
    let mut out = String::with_capacity(text.len());
    for ch in text.chars() {
        let bidi = matches!(ch, '\u{202A}'..='\u{202E}' | '\u{2066}'..='\u{2069}' | '\u{200E}' | '\u{200F}' | '\u{061C}');
        if ch.is_control() || bidi || matches!(ch, '\u{2028}' | '\u{2029}' | '\u{85}') {
            out.push_str(&format!("\\u{{{:x}}}", ch as u32));
        } else {
            out.push(ch);
        }
    }
    if c_block {
        out = out
            .replace("*/", "*\\/")
            .replace("/*", "/\\*")
            .replace("??", "?\\?");
    }
    out
}

impl Model {
    /// Trace `design` with `basis`, its tuning baked in, and collect the
    /// loop's constants for sample time `sample_time` (s) and the optional
    /// limit `|u| ≤ u_max`.
    pub fn new<B: Basis>(
        name: &str,
        design: &Design,
        basis: &B,
        sample_time: f64,
        u_max: Option<f64>,
        origin: &str,
    ) -> Result<Self, GenError> {
        Self::new_with(
            name,
            design,
            basis,
            sample_time,
            u_max,
            origin,
            TuningInputs::Baked,
        )
    }

    /// As [`Model::new`], with the gains and bounds baked in or read at run
    /// time as `tuning` says (the Rust emitter then generates a `Tuning`
    /// type; the C emitter reads them from a table of the design's values).
    pub fn new_with<B: Basis>(
        name: &str,
        design: &Design,
        basis: &B,
        sample_time: f64,
        u_max: Option<f64>,
        origin: &str,
        tuning: TuningInputs,
    ) -> Result<Self, GenError> {
        if name_problem(name).is_some() {
            return Err(GenError::Name(name.to_string()));
        }
        if let Some(value) = u_max {
            if !(value.is_finite() && value > 0.0) {
                return Err(arc_core::DesignError::UMax { value }.into());
            }
        }
        let zoh = Zoh::new(design, sample_time)?;
        let basis = ProgramBasis::trace(basis).map_err(GenError::Trace)?;
        let traced = trace_law_with(design, &basis, tuning).map_err(|e| {
            if e.contains("constant") && tuning == TuningInputs::Baked {
                GenError::NonFinite(format!(
                    "{e}: the spec's gains and bounds, folded together at generation, overflow f64 \
                     (the most extreme: {}); moderate them, or generate with --tuning runtime \
                     (Rust), which computes them at run time",
                    most_extreme_gain(design)
                ))
            } else {
                GenError::Trace(e)
            }
        })?;
        let n = design.n();
        let dim = design.dim_theta();
        Self {
            name: name.to_string(),
            traced,
            sample_time,
            phi: (0..n).map(|i| zoh.phi_row(i).to_vec()).collect(),
            gamma_en: zoh.gamma_en().to_vec(),
            gamma_d: zoh.gamma_d().to_vec(),
            theta_min: design.theta_min().to_vec(),
            theta_max: design.theta_max().to_vec(),
            theta_init: design.theta_init().to_vec(),
            gamma: design.gamma().to_vec(),
            known: (0..dim)
                .map(|j| design.kind(j) == ParamKind::Known)
                .collect(),
            gains: GainLayout {
                rho: design.rho(),
                dim,
            }
            .flatten(&design.gains()),
            u_max,
            origin: origin.to_string(),
        }
        .checked()
    }

    fn checked(self) -> Result<Self, GenError> {
        self.check_finite()?;
        Ok(self)
    }

    /// `Err` naming the first constant of the generated code that is not
    /// finite (none should be: the design, the ZOH and the trace check theirs;
    /// this keeps the emitters from ever printing `NaN` or `inf`).
    pub fn check_finite(&self) -> Result<(), GenError> {
        let phi: Vec<f64> = self.phi.iter().flatten().copied().collect();
        let u_max: Vec<f64> = self.u_max.into_iter().collect();
        let lists: [(&str, &[f64]); 10] = [
            ("the sample time", std::slice::from_ref(&self.sample_time)),
            ("adaptation.theta_min", &self.theta_min),
            ("adaptation.theta_max", &self.theta_max),
            ("adaptation.theta_init", &self.theta_init),
            ("adaptation.gamma", &self.gamma),
            ("the gains", &self.gains),
            ("the ZOH matrix Φ = e^(A0·T_s) (row by row)", &phi),
            ("the ZOH vector Γ_en", &self.gamma_en),
            ("the ZOH vector Γ_d", &self.gamma_d),
            ("controller.u_max", &u_max),
        ];
        for (what, values) in lists {
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(GenError::NonFinite(format!(
                    "{what}[{i}] = {} is not finite: refusing to generate code with it",
                    values[i]
                )));
            }
        }
        Ok(())
    }
}

/// The gain or bound of `design` furthest from 1 in decades, as `field = value`.
fn most_extreme_gain(design: &Design) -> String {
    let decades = |v: f64| if v == 0.0 { 0.0 } else { v.abs().log10().abs() };
    let mut best = (String::new(), 0.0, -1.0);
    let mut consider = |field: String, v: f64| {
        if decades(v) > best.2 {
            best = (field, v, decades(v));
        }
    };
    for i in 1..=design.rho() {
        let s = design.step(i);
        consider(format!("step[{i}].g"), s.g);
        consider(format!("step[{i}].eps1"), s.eps1);
        consider(format!("step[{i}].eps2"), s.eps2);
        for j in 0..design.dim_theta() {
            consider(format!("step[{i}].c_phi[{j}]"), s.c_phi[j]);
            if i > 1 {
                consider(format!("step[{i}].c_theta[{j}]"), s.c_theta[j]);
            }
        }
    }
    for j in 0..design.dim_theta() {
        consider(format!("adaptation.gamma[{j}]"), design.gamma()[j]);
        consider(format!("adaptation.theta_min[{j}]"), design.theta_min()[j]);
        consider(format!("adaptation.theta_max[{j}]"), design.theta_max()[j]);
    }
    format!("{} = {:e}", best.0, best.1)
}

/// How one target language spells the straight-line code of a [`Program`].
pub(crate) struct Syntax {
    /// Temporary `k` as an operand (`t12`, `t[12]`).
    pub temp: fn(usize) -> String,
    /// The statement assigning `rhs` to temporary `k`, without the newline.
    pub assign: fn(usize, &str) -> String,
    /// Prefix of the elementary functions (`""` for C's `<math.h>`, `"::libm::"`).
    pub function_prefix: &'static str,
    /// The statement assigning `(sin a, cos a)` to temporaries `(s, c)` in one
    /// call, `(s, c, a)`, where the target has one (C99 has no `sincos`).
    pub sincos: Option<fn(usize, usize, &str) -> String>,
}

/// For each instruction, the partner of a `sin a` / `cos a` pair on the same
/// operand: `Some(j)` on the first of the two (which then computes both) and
/// `None` elsewhere; the second is marked in `skip`.
fn sincos_pairs(program: &Program) -> (Vec<Option<usize>>, Vec<bool>) {
    use crate::graph::Unary;
    let n = program.instrs.len();
    let (mut partner, mut skip) = (vec![None; n], vec![false; n]);
    // Operands are compared by their bits (constants are folded, so `a` is an
    // input or a temporary in practice).
    let key = |o: Operand| match o {
        Operand::Input(k) => (0u8, k as u64),
        Operand::Const(v) => (1, v.to_bits()),
        Operand::Temp(k) => (2, k as u64),
    };
    let mut first: std::collections::HashMap<((u8, u64), bool), usize> = Default::default();
    for (k, ins) in program.instrs.iter().enumerate() {
        let Instr::Unary(op @ (Unary::Sin | Unary::Cos), a) = *ins else {
            continue;
        };
        let is_sin = op == Unary::Sin;
        match first.remove(&(key(a), !is_sin)) {
            Some(j) => {
                partner[j] = Some(k);
                skip[k] = true;
            }
            None => {
                first.entry((key(a), is_sin)).or_insert(k);
            }
        }
    }
    (partner, skip)
}

/// The statements of `program`: one per instruction, then `output(j) = …`,
/// each line prefixed by `indent`; input slot `k` is read as `input(k)`,
/// output `j` written to the place `output(j)`.
pub(crate) fn print_program(
    syntax: &Syntax,
    program: &Program,
    input: &dyn Fn(usize) -> String,
    output: &dyn Fn(usize) -> String,
    indent: &str,
) -> String {
    let operand = |o: Operand| match o {
        Operand::Input(k) => input(k),
        Operand::Const(v) => literal::number(v),
        Operand::Temp(k) => (syntax.temp)(k),
    };
    let (partner, skip) = match syntax.sincos {
        Some(_) => sincos_pairs(program),
        None => (
            vec![None; program.instrs.len()],
            vec![false; program.instrs.len()],
        ),
    };
    let mut s = String::new();
    for (k, ins) in program.instrs.iter().enumerate() {
        if skip[k] {
            continue;
        }
        if let (Some(j), Some(both), Instr::Unary(op, a)) = (partner[k], syntax.sincos, *ins) {
            let (sin, cos) = if op == crate::graph::Unary::Sin {
                (k, j)
            } else {
                (j, k)
            };
            let _ = writeln!(s, "{indent}{}", both(sin, cos, &operand(a)));
            continue;
        }
        let rhs = match *ins {
            Instr::Unary(op, a) => match op.function() {
                Some(f) => format!("{}{f}({})", syntax.function_prefix, operand(a)),
                None => format!("-{}", operand(a)),
            },
            Instr::Binary(op, a, b) => format!("{} {} {}", operand(a), op.symbol(), operand(b)),
        };
        let _ = writeln!(s, "{indent}{}", (syntax.assign)(k, &rhs));
    }
    for (j, &o) in program.outputs.iter().enumerate() {
        let _ = writeln!(s, "{indent}{} = {};", output(j), operand(o));
    }
    s
}
