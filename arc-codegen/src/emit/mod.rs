//! Emitters: the traced law plus the sampled loop as Rust or C99 source.
//!
//! Both targets print the same [`Program`] — one
//! `const` per live node, in schedule order — and the same sampled loop as
//! [`arc_core::Controller::step`], with its constants baked in at generation:
//! the exact ZOH matrices Φ, Γ_en, Γ_d for the chosen sample time, the bounds
//! θ_min, θ_max, Γ, θ_init and the actuator limit. Per sample (DESIGN.md §4):
//! `eval` at `(t, y, filters, θ̂, y_r…)`; reject non-finite inputs or outputs
//! with the state untouched; saturate; `θ̂ ← clamp(θ̂ + T_s Proj(Γτ))` (with the
//! bounded robust terms, `Proj(Γτ)` limited to `±θ̇_M` first); advance
//! η (input y), λ (the applied u), ψ_j (input q_j(y, t)) — every sum in the
//! runtime's order, so the generated loop follows the runtime sample by sample.

pub mod c;
mod literal;
pub mod rust;

use arc_core::filter::Zoh;
use arc_core::governor::Governor;
use arc_core::theta::ParamKind;
use arc_core::{Basis, Design, RobustForm};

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
    /// The robust terms of the design (the bounded ones also limit the
    /// adaptation rate, `|θ̂'_j| ≤ rate_max[j]`, after the projection).
    pub robust: RobustForm,
    /// `θ̇_M` (all zero for the canonical terms).
    pub rate_max: Vec<f64>,
    /// The reference governor (saturation recovery), if the spec asks for
    /// one: the generated step then runs the law on the governed reference and
    /// holds θ̂ on saturated samples, as `arc_core::governor::GovernedController`.
    pub governor: Option<Governor>,
    /// One line saying where this came from (printed in the header comment).
    pub origin: String,
}

/// Why generation failed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GenError {
    /// The name is not an identifier in both C and Rust.
    #[error("--name {0:?}: a generated controller's name must match [A-Za-z_][A-Za-z0-9_]* and not be a C or Rust keyword")]
    Name(String),
    /// The sample time or the limit was rejected.
    #[error("{0}")]
    Design(#[from] arc_core::DesignError),
    /// The trace failed.
    #[error("tracing the law: {0}")]
    Trace(String),
}

const KEYWORDS: &[&str] = &[
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else",
    "enum", "extern", "float", "for", "goto", "if", "inline", "int", "long", "register",
    "restrict", "return", "short", "signed", "sizeof", "static", "struct", "switch", "typedef",
    "union", "unsigned", "void", "volatile", "while", "as", "async", "await", "crate", "dyn",
    "false", "fn", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref",
    "self", "Self", "super", "trait", "true", "type", "unsafe", "use", "where", "abstract",
    "become", "box", "final", "macro", "override", "priv", "try", "typeof", "unsized", "virtual",
    "yield", "gen",
];

/// Whether `name` is usable as the generated controller's name.
pub fn valid_name(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !KEYWORDS.contains(&name)
        && name != "_"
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
        if !valid_name(name) {
            return Err(GenError::Name(name.to_string()));
        }
        if let Some(value) = u_max {
            if !(value.is_finite() && value > 0.0) {
                return Err(arc_core::DesignError::UMax { value }.into());
            }
        }
        let zoh = Zoh::new(design, sample_time)?;
        let basis = ProgramBasis::trace(basis).map_err(GenError::Trace)?;
        let traced = trace_law_with(design, &basis, tuning).map_err(GenError::Trace)?;
        let n = design.n();
        let dim = design.dim_theta();
        Ok(Self {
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
            robust: design.robust(),
            rate_max: design.rate_max().to_vec(),
            governor: None,
            origin: origin.to_string(),
        })
    }

    /// The same model with a reference governor of bandwidth `bandwidth`
    /// (rad/s) at the model's sample time (see [`Model::governor`]).
    pub fn with_governor(mut self, bandwidth: f64) -> Result<Self, GenError> {
        let rho = self.traced.layout.rho;
        self.governor = Some(Governor::new(rho, bandwidth, self.sample_time)?);
        Ok(self)
    }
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
