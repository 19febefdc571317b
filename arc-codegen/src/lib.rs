//! # arc-codegen
//!
//! The user-facing side of ARC: the basis-expression language ([`expr`]), the
//! spec file ([`spec`]), code generation ([`emit`]: the traced law of
//! [`graph`] printed as Rust or C99) and the `arc` command-line tool.
#![warn(missing_docs)]

#[cfg(feature = "assist")]
pub mod assist;
pub mod check;
pub mod emit;
pub mod eval_io;
pub mod excerpt;
pub mod excite;
pub mod expr;
pub mod gen_cmd;
#[cfg(feature = "identify")]
pub mod identify;
pub use arc_graph as graph;
pub mod report;
pub mod sim_cmd;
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
