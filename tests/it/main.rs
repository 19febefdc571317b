//! Cross-crate tests (one binary: one link step).

mod assist;
mod bad_specs;
mod closed_loop;
mod common;
mod derived_plant;
mod filters;
mod generated;
mod generated_c;
mod generated_rust;
mod generated_tuning;
mod identify;
mod motor_closed_form;
mod motor_closed_form_checks;
mod motor_law;
mod projection;
mod reference;
mod refused_samples;
mod sampled_check;
mod simulation;
mod soak;
mod stage_derivatives;
mod synthesis;
mod theorem_bound;
