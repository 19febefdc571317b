//! Cross-crate tests (one binary: one link step).

mod common;
mod motor_closed_form;
mod motor_law;
mod reference;
mod stage_derivatives;
