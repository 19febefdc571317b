//! The facade over `arc-core` (re-exported as [`core`], the `no_std`
//! controller), `arc-codegen` ([`codegen`]: spec files, the basis-expression
//! language, the emitters), `arc-derive` ([`derive`](mod@derive)) and
//! `arc-sim` ([`sim`], the closed-loop simulator). The `arc` tool is the crate
//! `arc-cli`. The crate documentation is the README:
//!
#![warn(missing_docs)]
#![doc = include_str!("../README.md")]

pub use arc_codegen as codegen;
pub use arc_core as core;
pub use arc_core::{Basis, Controller, Design, DesignError, Dual, Scalar};
pub use arc_derive as derive;
pub use arc_sim as sim;
