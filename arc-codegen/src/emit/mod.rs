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
//! `θ̂ ← clamp(θ̂ + T_s Proj(Γτ))` (with the bounded robust terms, `Proj(Γτ)`
//! limited to `±θ̇_M` first); advance η (input y), λ (the applied u), ψ_j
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
pub use arc_core::graph::opt;
mod plan;
pub mod rust;
mod statements;

use arc_core::filter::Zoh;
use arc_core::governor::Governor;
use arc_core::theta::ParamKind;
use arc_core::{Basis, Design, RobustForm};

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
    /// How η sees `y` between samples ([`Model::with_output_hold`]; `Step`
    /// unless the spec says `output_hold = "ramp"`).
    pub output_hold: arc_core::OutputHold,
    /// `Γ_r`, η's ramp term under [`arc_core::OutputHold::Ramp`]
    /// (`arc_core::filter::Zoh::gamma_ramp`).
    pub gamma_ramp: Vec<f64>,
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
        let printed = optimise(&traced, opt::Passes::ALL);
        Self {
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
            output_hold: arc_core::OutputHold::Step,
            gamma_ramp: zoh.gamma_ramp().to_vec(),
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
        let lists: [(&str, &[f64]); 11] = [
            ("the sample time", std::slice::from_ref(&self.sample_time)),
            ("adaptation.theta_min", &self.theta_min),
            ("adaptation.theta_max", &self.theta_max),
            ("adaptation.theta_init", &self.theta_init),
            ("adaptation.gamma", &self.gamma),
            ("the gains", &self.gains),
            ("the ZOH matrix Φ = e^(A0·T_s) (row by row)", &phi),
            ("the ZOH vector Γ_en", &self.gamma_en),
            ("the ZOH vector Γ_d", &self.gamma_d),
            ("the ramp-hold vector Γ_r", &self.gamma_ramp),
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

    /// The same model with η fed `y` under `hold` (`arc_core::OutputHold`):
    /// under `Ramp` the generated state keeps `y_last`, and the step adds
    /// `Γ_r (y_k − y_(k−1))` to the η the law reads and commits it before η's
    /// advance, as `arc_core::Controller` does.
    pub fn with_output_hold(mut self, hold: arc_core::OutputHold) -> Self {
        self.output_hold = hold;
        self
    }

    /// Whether the generated step uses the ramp hold of `y`.
    pub fn ramp_hold(&self) -> bool {
        self.output_hold == arc_core::OutputHold::Ramp
    }

    /// The same model with a reference governor of bandwidth `bandwidth`
    /// (rad/s) at the model's sample time (see [`Model::governor`]).
    pub fn with_governor(mut self, bandwidth: f64) -> Result<Self, GenError> {
        let rho = self.traced.layout.rho;
        self.governor = Some(Governor::new(rho, bandwidth, self.sample_time)?);
        Ok(self)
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
