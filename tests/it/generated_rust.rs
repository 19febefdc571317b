//! The compile-time specialised controllers (`arc::derive::from_spec!`, the
//! same items `arc gen --lang rust` writes) against the runtime controller:
//! `eval` at random states and at states with θ̂ on its bounds for the motor
//! and ρ = 3 and ρ = 4 plants, and `Controller::step` sample by sample along
//! a closed loop of the motor that saturates and drives θ̂ onto a bound.

use std::path::Path;

use arc::codegen::spec::Spec;

use crate::common::{check_projection, eval_states, rel_close, ProjectionCounts, Rng};
use crate::generated::{flat_input, runtime_output};
use crate::saturating_loop;

arc::derive::from_spec!("examples/specs/motor.toml", name = motor_gen);
arc::derive::from_spec!("tests/it/motor_saturating.toml", name = sat_gen);
arc::derive::from_spec!(
    "tests/reference/cases/rho3_known.toml",
    name = rho3_gen,
    sample_time = 1e-3
);
arc::derive::from_spec!(
    "tests/reference/cases/rho4_m1_l1.toml",
    name = rho4_gen,
    sample_time = 1e-3
);

fn spec(path: &str) -> Spec {
    Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect("spec")
}

/// `eval` at 20 random states and the same 20 with θ̂ components on their
/// bounds, against the runtime law (every output), and θ̂' against the
/// projection rule written out in the test; evaluates to the cases seen.
macro_rules! eval_equals_runtime {
    ($module:ident, $path:literal, $seed:literal) => {{
        let spec = spec($path);
        let layout = arc::codegen::graph::trace::Layout::of(&spec.design);
        assert_eq!($module::IN_LEN, layout.in_len());
        assert_eq!($module::OUT_LEN, layout.out_len());
        let (dim, rho) = (spec.design.dim_theta(), spec.design.rho());
        let mut seen = ProjectionCounts::default();
        let mut rng = Rng($seed);
        for x in eval_states(&spec.design, &mut rng, 20) {
            let want = runtime_output(&spec.design, &spec.basis, &x);
            let inp: [f64; $module::IN_LEN] = flat_input(&layout, &x).try_into().expect("IN_LEN");
            let mut out = [0.0; $module::OUT_LEN];
            $module::eval(&inp, &mut out);
            for (j, (a, b)) in out.iter().zip(&want).enumerate() {
                assert!(
                    rel_close(*a, *b, 1e-12, 1e-12),
                    "{} out[{j}]: specialised {a} vs runtime {b}",
                    stringify!($module)
                );
            }
            // out = [u, z (ρ), α (ρ), τ (dim θ), θ̂' (dim θ)].
            let tau = 1 + 2 * rho;
            seen += check_projection(
                &spec.design,
                &x.theta[..dim],
                &out[tau..tau + dim],
                &out[tau + dim..tau + 2 * dim],
                stringify!($module),
            );
        }
        seen
    }};
}

#[test]
fn specialised_eval_equals_the_runtime_law() {
    let mut seen = eval_equals_runtime!(motor_gen, "examples/specs/motor.toml", 31);
    seen += eval_equals_runtime!(rho3_gen, "tests/reference/cases/rho3_known.toml", 32);
    seen += eval_equals_runtime!(rho4_gen, "tests/reference/cases/rho4_m1_l1.toml", 33);
    // Every branch of the emitted projection ran, many times.
    eprintln!("projection cases: {seen:?}");
    assert!(
        seen.outward >= 20 && seen.inward >= 20 && seen.inside >= 100,
        "{seen:?}"
    );
}

#[test]
fn specialised_step_follows_the_runtime_controller_sample_by_sample() {
    // As the C test: the saturating loop of the runtime controller
    // (saturating_loop.rs: a few percent saturated, ĉ_1 clamped onto θ_max
    // and held there by the projection), the same samples fed to the
    // specialised step; u and the state after each sample, and `eval`'s θ̂'
    // before it, agree up to the rounding of reordered sums.
    let (rows, events) = saturating_loop::record();
    saturating_loop::check_events(&events);
    let mut gen = sat_gen::Controller::new();
    let mut pairs = Vec::with_capacity(rows.len());
    for r in &rows {
        let mut out = [0.0; sat_gen::OUT_LEN];
        sat_gen::eval(&gen.input(r.t, r.y, &r.yr), &mut out);
        let u = gen.step(r.t, r.y, &r.yr).expect("specialised step");
        let mut g = vec![u];
        g.extend_from_slice(&gen.eta);
        g.extend_from_slice(&gen.lambda);
        g.extend(gen.psi.iter().flatten());
        g.extend_from_slice(&gen.theta_hat);
        g.extend_from_slice(&out[sat_gen::OUT_LEN - sat_gen::DIM_THETA..]);
        let mut w = vec![r.u];
        w.extend_from_slice(&r.state);
        w.extend_from_slice(&r.theta_dot);
        pairs.push((g, w));
    }
    let scale: Vec<f64> = (0..pairs[0].1.len())
        .map(|j| pairs.iter().fold(0.0f64, |m, r| m.max(r.1[j].abs())))
        .collect();
    for (k, (g, w)) in pairs.iter().enumerate() {
        assert_eq!(g.len(), w.len());
        for (j, (a, b)) in g.iter().zip(w).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, scale[j]),
                "sample {k}, field {j}: specialised {a} vs runtime {b}"
            );
        }
    }
    // A refused sample leaves the state untouched, bit for bit.
    let bits = |c: &sat_gen::Controller| -> Vec<u64> {
        c.eta
            .iter()
            .chain(&c.lambda)
            .chain(c.psi.iter().flatten())
            .chain(&c.theta_hat)
            .chain([&c.t_last])
            .map(|v| v.to_bits())
            .collect()
    };
    let before = bits(&gen);
    let last = gen.t_last;
    let ts = sat_gen::SAMPLE_TIME;
    assert_eq!(last, rows[rows.len() - 1].t);
    for (t, y, yr, want) in [
        (
            last + ts,
            f64::NAN,
            [0.0; 3],
            sat_gen::StepError::NonFiniteInput,
        ),
        (
            f64::INFINITY,
            0.0,
            [0.0; 3],
            sat_gen::StepError::NonFiniteInput,
        ),
        (
            last + ts,
            0.0,
            [0.0, f64::NAN, 0.0],
            sat_gen::StepError::NonFiniteInput,
        ),
        (last, 0.0, [0.0; 3], sat_gen::StepError::TimeNotIncreasing),
        (
            last - ts,
            0.0,
            [0.0; 3],
            sat_gen::StepError::TimeNotIncreasing,
        ),
        (last + ts, 1e300, [0.0; 3], sat_gen::StepError::NonFiniteLaw),
    ] {
        assert_eq!(gen.step(t, y, &yr), Err(want), "t = {t}, y = {y}");
        assert_eq!(bits(&gen), before, "t = {t}, y = {y}: state changed");
    }
    assert!(gen.step(last + ts, 0.0, &[0.0; 3]).is_ok());
}
