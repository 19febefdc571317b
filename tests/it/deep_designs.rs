//! The three deep test plants of the derivative engine through every path:
//! `tests/specs/rho4_nine_uncertain.toml` (ρ = 4, all 9 parameters
//! uncertain), `rho5_seven_uncertain.toml` (ρ = 5 with m = 1, 7 uncertain)
//! and `rho6_nine_uncertain.toml` (ρ = 6, all 9 uncertain) — each beyond what
//! the nested-dual engine accepted (ρ = 4 with 6, ρ = 5 with 2, ρ = 6 with 1).
//!
//! - the spec reader (`arc check`'s front end) accepts them;
//! - `arc eval` (`eval_io::eval_all`, one law for the stream) gives the
//!   runtime law's outputs;
//! - the code generator's traced program (`arc gen`, `from_spec!`; baked and
//!   runtime gains) gives the runtime law's `u, z, α, τ` to 1e-12 relative;
//! - the runtime `Controller`'s sample computes the same law and advances.
//!
//! The independent reference for these designs' derivatives is in
//! `stage_derivatives.rs` (finite differences and the exact calculable
//! flow at the same capacities); here the paths are checked against each
//! other.

use std::path::Path;

use arc::codegen::emit::Model;
use arc::codegen::graph::trace::TuningInputs;
use arc::codegen::spec::Spec;
use arc::core::law::Law;
use arc::core::Controller;
use arc_cli::eval_io::eval_all;

use crate::common::{random_input, rel_close, Rng};
use crate::generated::flat_input;

fn spec(name: &str) -> Spec {
    Spec::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/specs")
            .join(name),
    )
    .expect("the spec is accepted")
}

/// Every path of `name` (module docs), with `rho` and `uncertain` asserted.
fn every_path(name: &str, rho: usize, uncertain: usize, seed: u64) {
    let s = spec(name);
    let d = &s.design;
    assert_eq!((d.rho(), d.uncertain().len()), (rho, uncertain), "{name}");
    let law = Law::new(d, &s.basis).expect("the runtime law");
    let (n, p, dim) = (d.n(), d.p(), d.dim_theta());
    let mut rng = Rng(seed);
    let states: Vec<_> = (0..3).map(|_| random_input(d, &mut rng)).collect();

    // arc eval: the states as JSON Lines.
    let lines: Vec<String> = states
        .iter()
        .map(|x| {
            let psi: Vec<Vec<f64>> = (0..p).map(|j| x.psi[j * n..(j + 1) * n].to_vec()).collect();
            serde_json::json!({
                "t": x.t, "y": x.y, "eta": &x.eta[..n], "lambda": &x.lambda[..n],
                "psi": psi, "theta_hat": &x.theta[..dim], "yr": &x.yr[..=rho],
            })
            .to_string()
        })
        .collect();
    let (outs, err) = eval_all(&s, &lines.join("\n"));
    assert!(err.is_none(), "{name}: arc eval: {err:?}");
    assert_eq!(outs.len(), states.len());
    for (x, o) in states.iter().zip(&outs) {
        let want = law.evaluate(x).expect("admissible state");
        assert_eq!(o.u.to_bits(), want.u.to_bits(), "{name}: arc eval u");
        assert_eq!(o.tau, want.tau[..dim].to_vec(), "{name}: arc eval τ");
    }

    // arc gen / from_spec!: the traced program, gains baked and at run time.
    let ts = s.sample_time.expect("sample_time");
    for tuning in [TuningInputs::Baked, TuningInputs::Runtime] {
        let model = Model::new_with("deep", d, &s.basis, ts, s.u_max, name, tuning)
            .expect("the generator accepts the design");
        let traced = &model.traced;
        let gains = traced.gains.map(|g| g.flatten(&d.gains()));
        for x in &states {
            let mut input = flat_input(&traced.layout, x);
            if let Some(g) = &gains {
                input.extend_from_slice(g);
            }
            let got = traced.law.eval(&input);
            let want = law.evaluate(x).expect("admissible state");
            let mut expect = vec![want.u];
            expect.extend_from_slice(&want.z[..rho]);
            expect.extend_from_slice(&want.alpha[..rho]);
            expect.extend_from_slice(&want.tau[..dim]);
            for (j, (a, b)) in got.iter().zip(&expect).enumerate() {
                assert!(
                    rel_close(*a, *b, 1e-12, 1e-12),
                    "{name} ({tuning:?}): program out[{j}] {a:e} vs runtime {b:e}"
                );
            }
        }
    }

    // The runtime controller: one sample from each state (set with
    // `set_state`; open loop, these high-gain designs' u grows by orders of
    // magnitude per sample, so each state is a fresh start). The sample's law
    // is the law at that state, bit for bit, and its state advances.
    let mut ctl = Controller::new(*d, s.basis.clone(), ts, s.u_max).expect("controller");
    for x in &states {
        ctl.set_state(
            &x.eta[..n],
            &x.lambda[..n],
            &x.psi[..n * p],
            &x.theta[..dim],
        )
        .expect("an admissible state");
        ctl.reset_time();
        let sample = ctl.step(x.t, x.y, &x.yr[..=rho]).expect("a sample");
        let want = law.evaluate(x).expect("admissible state");
        assert_eq!(sample.u_law.to_bits(), want.u.to_bits(), "{name}: step u");
        assert_ne!(ctl.eta()[..n], x.eta[..n], "{name}: η advanced");
    }
}

#[test]
fn rho4_nine_uncertain_every_path() {
    every_path("rho4_nine_uncertain.toml", 4, 9, 41);
}

#[test]
fn rho5_seven_uncertain_every_path() {
    every_path("rho5_seven_uncertain.toml", 5, 7, 42);
}

#[test]
fn rho6_nine_uncertain_every_path() {
    every_path("rho6_nine_uncertain.toml", 6, 9, 43);
}
