//! Fuzz target: `arc eval`'s streamed JSON reader.
//!
//! Input: the first byte picks a spec (the motor, ρ = 2, or the ρ = 3 case with
//! a time-dependent basis); the rest is the STATE stream, read through
//! [`eval_io::eval_stream`] exactly as `arc eval SPEC -` reads standard input.
//! Properties: it never panics and always ends; every state it answers has a
//! finite `u` and `θ̂'` (the law's guarantee); the answers come in input order
//! and there are never more answers than states could fit in the input.
#![no_main]

use std::sync::OnceLock;

use arc_cli::eval_io::{self, StreamError};
use arc_codegen::spec::Spec;
use libfuzzer_sys::fuzz_target;

fn specs() -> &'static [Spec; 2] {
    static SPECS: OnceLock<[Spec; 2]> = OnceLock::new();
    SPECS.get_or_init(|| {
        let read = |src: &str| Spec::parse(src).expect("a shipped spec");
        [
            read(include_str!("../../examples/specs/motor.toml")),
            read(include_str!("../../tests/reference/cases/rho3_timebasis.toml")),
        ]
    })
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, input)) = data.split_first() else {
        return;
    };
    let spec = &specs()[usize::from(pick & 1)];
    let mut answers = 0usize;
    let result = eval_io::eval_stream(
        spec,
        input,
        |o| {
            assert!(o.u.is_finite(), "an answer with a non-finite u");
            assert!(o.theta_hat_dot.iter().all(|v| v.is_finite()));
            answers += 1;
            Ok(())
        },
        || (),
    );
    // A state is at least `{}` plus its fields: far more than 2 bytes.
    assert!(answers <= input.len() / 2 + 1);
    match result {
        Ok(n) => assert_eq!(n, answers),
        Err(StreamError::Empty) => assert_eq!(answers, 0),
        Err(e) => {
            let _ = e.to_string();
        }
    }
});
