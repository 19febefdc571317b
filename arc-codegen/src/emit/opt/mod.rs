//! Rewrites of the traced law before it is printed: passes over the scheduled
//! [`Program`], each rebuilding it hash-consed and without dead instructions.
//!
//! | pass | what | rounding |
//! |---|---|---|
//! | [`Passes::scales`] | constant factors carried as scales, not computed: `−x`, `c·x`, `x + x`, `x/c` fold into their uses ([`scale`]) | changes: reassociated constant factors |
//! | [`Passes::harmonics`] | `sin`/`cos` of integer multiples of one angle from one `sincos` and Chebyshev's recurrence ([`harmonics`]) | changes: `(|x| + k²)·2⁻⁵²` absolutely |
//! | [`Passes::reciprocals`] | one `1/d` for repeated divisions by the same `d` ([`reciprocal`]) | changes: ≤ 1.5 ulps |
//!
//! The rewrites that change rounding change it by a few ulps of each rewritten
//! operation's terms, the order of the traced program's own rounding: the
//! agreement tests hold the optimised generated code (C and Rust) to the
//! runtime controller within 10⁻¹² relative, the same bound as the traced law
//! (`tests/it/generated*.rs`, and `optimised_law_agrees_with_the_traced_law`
//! here for the program itself). The runtime controller is not rewritten.
//!
//! [`Passes::NONE`] prints the traced program as it is (bit-for-bit the
//! recursion on `f64`, up to the tracer's documented simplifications).

mod algebra;
mod build;
mod harmonics;
mod reciprocal;
mod scale;

use crate::graph::Program;

/// Which rewrites [`optimise`] applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Passes {
    /// Fold constant factors into scales ([`scale`]).
    pub scales: bool,
    /// Rewrite through factored sums of products ([`algebra`]; subsumes `scales`).
    pub factor: bool,
    /// Share one `sincos` among the harmonics of an angle ([`harmonics`]).
    pub harmonics: bool,
    /// One reciprocal for repeated divisions ([`reciprocal`]).
    pub reciprocals: bool,
}

impl Passes {
    /// Every pass (the emitters' default).
    pub const ALL: Passes = Passes {
        scales: true,
        factor: true,
        harmonics: true,
        reciprocals: true,
    };
    /// None: the traced program as it is.
    pub const NONE: Passes = Passes {
        scales: false,
        factor: false,
        harmonics: false,
        reciprocals: false,
    };
}

impl Default for Passes {
    fn default() -> Self {
        Self::ALL
    }
}

/// `program` rewritten by `passes`, in the order scales, harmonics,
/// reciprocals, then scales once more (the recurrence's `2 cos x` and the
/// reciprocals' products are new factors to fold).
pub fn optimise(program: &Program, passes: Passes) -> Program {
    let mut p = program.clone();
    if passes.factor {
        p = algebra::factor(&p);
    } else if passes.scales {
        p = scale::fold_scales(&p);
    }
    if passes.harmonics {
        p = harmonics::share_harmonics(&p);
    }
    if passes.reciprocals {
        p = reciprocal::share_reciprocals(&p);
    }
    if passes.factor && (passes.harmonics || passes.reciprocals) {
        p = algebra::factor(&p);
    } else if passes.scales && (passes.harmonics || passes.reciprocals) {
        p = scale::fold_scales(&p);
    }
    p
}
