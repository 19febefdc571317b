//! # arc
//!
//! Output-feedback adaptive robust control (Xu & Yao 2006) as a library: the
//! facade over [`core`] (the `no_std` controller), [`codegen`] (spec files, the
//! basis-expression language, the `arc` tool) and the compile-time
//! specialisation macros of `arc-derive`.
#![warn(missing_docs)]

pub use arc_codegen as codegen;
pub use arc_core as core;
pub use arc_core::{Basis, Controller, Design, DesignError, Dual, Scalar};
