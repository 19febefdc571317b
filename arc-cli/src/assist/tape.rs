//! The traced law ([`arc_graph::Program`]) evaluated on any [`Scalar`].
//!
//! [`Program::eval`] interprets the straight-line code on `f64`; the
//! sampled-loop check needs it on forward-mode dual numbers of run-time width
//! (the derivatives of `u` with respect to `y`, η, λ and ψ, up to
//! `1 + 2n + p·n` directions), which the nested-dual recursion of `arc-core`
//! cannot give without an instantiation per width. Interpreting the recorded
//! program costs one dual operation per instruction, whatever `ρ` is.
//!
//! The interpreter is `arc-graph`'s ([`eval_program`], which the basis
//! programs use too): on `f64` the result is bit-for-bit [`Program::eval`]'s.

use arc_core::Scalar;
use arc_graph::{eval_program, Program};

/// Evaluate `program` at `input` (`program.inputs` entries) on scalar `S`.
///
/// # Errors
/// If `input` does not have `program.inputs` entries.
pub fn eval_on<S: Scalar>(program: &Program, input: &[S]) -> Result<Vec<S>, String> {
    if input.len() != program.inputs {
        return Err(format!(
            "the traced law takes {} inputs, {} given",
            program.inputs,
            input.len()
        ));
    }
    let mut out = vec![S::zero(); program.outputs.len()];
    eval_program(program, input, &mut out);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use arc_codegen::spec::Spec;
    use arc_graph::trace::{trace_law_with, TuningInputs};
    use arc_graph::ProgramBasis;

    /// On `f64` the interpreter is bit-for-bit `Program::eval` (the reference
    /// the emitted code is compared with), on the motor's law with its gains
    /// as inputs, at pseudo-random states.
    #[test]
    fn on_f64_it_is_program_eval_bit_for_bit() {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/specs/motor.toml");
        let spec = Spec::from_path(&path).unwrap();
        let pb = ProgramBasis::trace(&spec.basis).unwrap();
        let traced = trace_law_with(&spec.design, &pb, TuningInputs::Runtime).unwrap();
        let p = &traced.law;
        let gains = traced.gains.unwrap().flatten(&spec.design.gains());
        let mut seed = 0x1234_5678_9ABC_DEF1_u64;
        for _ in 0..20 {
            let mut input: Vec<f64> = (0..p.inputs - gains.len())
                .map(|_| {
                    seed ^= seed << 13;
                    seed ^= seed >> 7;
                    seed ^= seed << 17;
                    (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
                })
                .collect();
            let l = traced.layout;
            // θ̂ inside the motor's bounds: b0 at 25.
            for j in 0..l.dim {
                input[l.theta() + j] = spec.design.theta_init()[j];
            }
            input.extend_from_slice(&gains);
            let a = eval_on::<f64>(p, &input).unwrap();
            let b = p.eval(&input);
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(x.to_bits(), y.to_bits());
            }
        }
        assert!(eval_on::<f64>(p, &[0.0]).is_err());
    }
}
