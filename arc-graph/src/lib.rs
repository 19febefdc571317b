//! ARC's symbolic scalar, expression graph and law tracer, re-exported from
//! [`arc_core::graph`] (where they live so that the runtime controller can
//! trace and lower its law at construction).
//!
//! The paths of this crate stay as they were: [`Sym`], [`Graph`],
//! [`Program`], [`Instr`], [`Operand`], [`ProgramBasis`], [`eval_program`]
//! and [`trace`]`::{trace_law, trace_law_with, TracedLaw, Layout,
//! GainLayout, TuningInputs, TraceStats}`.

pub use arc_core::graph::*;
