//! Emitters: the traced law plus the sampled loop as Rust or C99 source.
//!
//! Both targets print the same [`Program`] — the traced law rewritten by the
//! passes of [`opt`] (factored sums of products, shared harmonics, one
//! reciprocal per divisor, shared pairs; with a run-time tuning, the work on
//! the tuning alone hoisted into a `derive` step) — and the same sampled loop
//! as [`arc_core::Controller::step`], with its constants baked in at
//! generation: the exact ZOH matrices Φ, Γ_en, Γ_d for the chosen sample time,
//! the bounds θ_min, θ_max, Γ, θ_init and the actuator limit. Per sample
//! (`docs/design/sampled-loop.md`): `eval` at `(t, y, filters, θ̂, y_r…)`;
//! reject non-finite inputs or outputs with the state untouched; saturate;
//! `θ̂ ← clamp(θ̂ + T_s Proj(Γτ))`; advance η (input y), λ (the applied u), ψ_j
//! (input q_j(y, t)) — every sum in the runtime's order, so the generated loop
//! follows the runtime sample by sample (the law to 10⁻¹² relative: the
//! rewrites change its rounding, see [`opt`]).
//!
//! **Shape of the code.** The law's statements assign registers — local
//! variables reused once their value is dead — and, past
//! [`DEFAULT_PART_SIZE`] instructions, are cut into functions that share a
//! work array (see `plan.rs`): no compiler ever sees one function of ten
//! thousand statements, so deep designs compile in seconds.

pub mod c;
mod literal;
pub mod opt;
mod plan;
pub mod rust;
mod statements;

use arc_core::filter::Zoh;
use arc_core::theta::ParamKind;
use arc_core::{Basis, Design};

use crate::graph::trace::{trace_law_with, GainLayout, TracedLaw, TuningInputs};
use crate::graph::Program;
use crate::graph::ProgramBasis;

/// Everything an emitter prints: the traced law and the loop's constants.
#[derive(Clone, Debug)]
pub struct Model {
    /// Name of the generated controller (an identifier).
    pub name: String,
    /// The traced law and basis.
    pub traced: TracedLaw,
    /// The program the emitters print: the traced law rewritten by `passes`.
    /// Its inputs are the state, then (with a run-time tuning) the values
    /// `derive` computes from the tuning.
    pub law: Program,
    /// With a run-time tuning: the flat gains → the derived values `law`
    /// reads (see [`opt::Optimised::derive`]).
    pub derive: Option<Program>,
    /// The rewrites applied to the traced law ([`opt::Passes::ALL`] by default).
    pub passes: opt::Passes,
    /// The most instructions one function of the printed law holds (see
    /// [`DEFAULT_PART_SIZE`]).
    pub part_size: usize,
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
        let printed = optimise(&traced, opt::Passes::ALL);
        Ok(Self {
            name: name.to_string(),
            law: printed.law,
            derive: printed.derive,
            passes: opt::Passes::ALL,
            part_size: DEFAULT_PART_SIZE,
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
        })
    }
}

/// `traced`'s law rewritten by `passes` (its run-time tuning, if any, starts
/// after the state inputs).
fn optimise(traced: &TracedLaw, passes: opt::Passes) -> opt::Optimised {
    let first_tuning = traced.gains.map(|_| traced.layout.in_len());
    opt::optimise(&traced.law, passes, first_tuning)
}

/// The default [`Model::part_size`]: laws up to this many instructions (the
/// motor, ρ = 3 designs) are one function; deeper ones are cut into functions
/// of this size, which gcc and rustc optimise in bounded time.
pub const DEFAULT_PART_SIZE: usize = 1000;

impl Model {
    /// The same model with the traced law rewritten by `passes` instead
    /// ([`opt::Passes::NONE`]: printed as traced).
    pub fn with_passes(mut self, passes: opt::Passes) -> Self {
        let printed = optimise(&self.traced, passes);
        self.law = printed.law;
        self.derive = printed.derive;
        self.passes = passes;
        self
    }

    /// The derived values of the design's own tuning ([`Model::gains`]), when
    /// the law reads a run-time tuning (computed with the runtime's `libm`,
    /// as the generated code computes them).
    pub fn spec_derived(&self) -> Option<Vec<f64>> {
        self.derive.as_ref().map(|d| d.eval(&self.gains))
    }

    /// The same model with its law printed in functions of at most
    /// `part_size` instructions (≥ 1; see [`DEFAULT_PART_SIZE`]).
    pub fn with_part_size(mut self, part_size: usize) -> Self {
        self.part_size = part_size.max(1);
        self
    }

    /// The printing plan of [`Model::law`] (parts, registers, work slots).
    pub(crate) fn plan(&self, pair_sincos: bool) -> plan::Plan {
        plan::plan(&self.law, self.part_size, pair_sincos)
    }
}
