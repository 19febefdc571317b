//! # arc-derive
//!
//! Compile-time specialisation of ARC plants. The proc-macros (a plant declared
//! in Rust source, or a spec file path, expanded to straight-line code with
//! const dimensions) are built on arc-codegen's symbolic tracer, which is not
//! part of this release yet; this crate currently exports nothing.
