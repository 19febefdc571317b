//! # arc-codegen
//!
//! The user-facing languages of ARC and code generation: the basis-expression
//! language ([`expr`]), the spec file ([`spec`]) and the emitters ([`emit`]:
//! the traced law of [`graph`] printed as Rust or C99). Light on purpose — the
//! proc-macros (`arc-derive`) build it; the `arc` command-line tool, the gain
//! assistant, identification and reports are the crate `arc-cli`.
#![warn(missing_docs)]

pub mod emit;
pub mod excerpt;
pub mod expr;
pub use arc_graph as graph;
pub mod spec;
pub use arc_graph::trace;

/// Number of proptest cases: `base`, or `base × ARC_PROPTEST_SCALE` when that
/// environment variable holds a positive integer (run more locally; CI uses the base).
#[cfg(test)]
pub(crate) fn test_cases(base: u32) -> u32 {
    std::env::var("ARC_PROPTEST_SCALE")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .map_or(base, |k| base.saturating_mul(k.max(1)))
}
