//! # arc-codegen
//!
//! The user-facing side of ARC: the basis-expression language ([`expr`]), the
//! spec file ([`spec`]) and the `arc` command-line tool.
#![warn(missing_docs)]

pub mod check;
pub mod eval_io;
pub mod expr;
pub mod report;
pub mod sim_cmd;
pub mod spec;
