//! # arc-cli
//!
//! The `arc` command-line tool and what only it (and the gain assistant's
//! users) need: the sampled-loop check and gain synthesis ([`assist`], faer),
//! batch identification of θ ([`identify`], faer), reports (SVG figures,
//! metrics, traces: [`report`]), the JSON Lines of `arc eval` ([`eval_io`]),
//! `arc check`'s text ([`check`]), `arc sim` ([`sim_cmd`]) with its
//! excitation signals ([`excite`]) and `arc gen` ([`gen_cmd`]).
//!
//! The spec reader, the basis-expression language and the emitters are
//! `arc-codegen`'s; the simulator is `arc-sim`.
#![warn(missing_docs)]

pub mod assist;
pub mod check;
pub mod eval_io;
pub mod excite;
pub mod file_error;
pub mod gen_cmd;
pub mod identify;
pub mod report;
pub mod sim_cmd;
