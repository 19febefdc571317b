//! The graph derivative engine (tangents on the recorded law, lowered to a
//! tape: `arc::core::law::Law`) against the nested-dual evaluation it
//! replaced (`nested.rs`: stage i re-evaluates stage i − 1 on dense
//! `Dual<_, K>`), on designs the old engine accepted: the motor and plants of
//! ρ = 3..6 no issue lists. Every stage output (α_i, z_i, k_is, φ_i), the
//! law (u, τ) and every jet (∂α_i/∂y, ∂α_i/∂θ̂, α̇_ic) must agree to 1e-12
//! relative at random states near the tracking manifold.
//!
//! The two engines share the stage algebra (`First::eval`, `Next::eval`) and
//! the law's assembly, nothing else: the derivatives come from different
//! code (nested `Dual` arithmetic vs node-by-node tangent rules on the
//! graph), and so do the values of the lower stages inside the upper ones
//! (re-evaluated on duals vs one shared node).

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::law::Law;
use arc::core::stage::{Derivatives, StageInput, StageOut};
use arc::core::{Basis, Design};

use crate::common::{deep_design, random_input, small_design, with_big_stack, Rng, TimeBasis};
use crate::nested::{self, differentiate, Level, L1, L2, L3, L4, L5};

const TOL: f64 = 1e-12;

/// |a − b| ≤ TOL·max(|a|, |b|, floor), with a message.
fn close(what: &str, a: f64, b: f64, floor: f64) {
    assert!(
        (a - b).abs() <= TOL * a.abs().max(b.abs()).max(floor),
        "{what}: graph engine {a:e} vs nested duals {b:e} (rel {:e})",
        (a - b).abs() / a.abs().max(b.abs()).max(floor)
    );
}

/// The largest magnitude in `v` (the floor of a vector's comparison: an
/// entry that cancels to near zero is judged against its vector's scale).
fn scale(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn compare_stage(d: &Design, i: usize, new: &StageOut<f64>, old: &StageOut<f64>) {
    let dim = d.dim_theta();
    close(&format!("α_{i}"), new.alpha, old.alpha, 0.0);
    close(&format!("z_{i}"), new.z, old.z, 0.0);
    close(&format!("k_{i}s"), new.k_s, old.k_s, 0.0);
    let floor = scale(&old.phi[..dim]);
    for j in 0..dim {
        close(&format!("φ_{i}[{j}]"), new.phi[j], old.phi[j], floor);
    }
}

fn compare_jet(d: &Design, i: usize, law: &Law, x: &StageInput<f64>, old: &Derivatives<f64>) {
    let new = law.jet(i, x);
    close(&format!("α_{i} (jet)"), new.alpha, old.alpha, 0.0);
    close(&format!("∂α_{i}/∂y"), new.d_y, old.d_y, 0.0);
    close(&format!("α̇_{i}c"), new.dot_c, old.dot_c, 0.0);
    let floor = scale(&old.d_theta[..d.dim_theta()]);
    for &r in d.uncertain() {
        close(
            &format!("∂α_{i}/∂θ̂_{r}"),
            new.d_theta[r],
            old.d_theta[r],
            floor,
        );
    }
    for j in 0..d.dim_theta() {
        if !d.uncertain().contains(&j) {
            assert_eq!(new.d_theta[j], 0.0, "∂α_{i}/∂θ̂_{j} of a known parameter");
        }
    }
}

/// Compare the law and every stage of `d` (stage ρ = `L`) at `cases` random
/// states; `jets(x)` gives the nested jets of stages 1..ρ−1.
fn check<L: Level, B: Basis>(
    d: &Design,
    basis: &B,
    seed: u64,
    cases: usize,
    jets: impl Fn(&StageInput<f64>) -> Vec<Derivatives<f64>>,
) {
    let law = Law::new(d, basis).expect("law");
    let (rho, dim) = (d.rho(), d.dim_theta());
    let mut rng = Rng(seed);
    for _ in 0..cases {
        let x = random_input(d, &mut rng);
        let (stages, a) = nested::law::<L, B>(d, basis, &x);
        for i in 1..=rho {
            compare_stage(d, i, &law.stage(i, &x), &stages[i - 1]);
        }
        let out = law.evaluate(&x).expect("admissible state");
        close("u", out.u, a.u, 0.0);
        let floor = scale(&a.tau[..dim]);
        for j in 0..dim {
            close(&format!("τ[{j}]"), out.tau[j], a.tau[j], floor);
        }
        for i in 1..=rho {
            close(&format!("law α_{i}"), out.alpha[i - 1], a.alpha[i - 1], 0.0);
            close(&format!("law k_{i}s"), out.k_s[i - 1], a.k_s[i - 1], 0.0);
        }
        for (i, old) in jets(&x).iter().enumerate() {
            compare_jet(d, i + 1, &law, &x, old);
        }
    }
}

fn spec(path: &str) -> Spec {
    Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect("spec")
}

#[test]
fn motor_rho2_six_uncertain() {
    let s = spec("examples/specs/motor.toml");
    let (d, b) = (&s.design, &s.basis);
    assert_eq!((d.rho(), d.uncertain().len()), (2, 6));
    check::<L2<8>, _>(d, b, 21, 8, |x| {
        vec![differentiate::<L1, f64, _, 8>(d, d.tuning(), b, x)]
    });
}

#[test]
fn rho3_five_uncertain() {
    let d = small_design(3, 0, 1, true);
    assert_eq!(d.uncertain().len(), 5);
    check::<L3<7>, _>(&d, &TimeBasis, 22, 6, |x| {
        let t = d.tuning();
        vec![
            differentiate::<L1, f64, _, 7>(&d, t, &TimeBasis, x),
            differentiate::<L2<7>, f64, _, 7>(&d, t, &TimeBasis, x),
        ]
    });
}

#[test]
fn rho3_numerator_ten_uncertain() {
    // n = 5, m = 2, l = 2: b2 s² + b1 s + b0, every parameter uncertain.
    let d = small_design(5, 2, 2, false);
    assert_eq!((d.rho(), d.uncertain().len()), (3, 10));
    check::<L3<12>, _>(&d, &TimeBasis, 23, 4, |x| {
        let t = d.tuning();
        vec![
            differentiate::<L1, f64, _, 12>(&d, t, &TimeBasis, x),
            differentiate::<L2<12>, f64, _, 12>(&d, t, &TimeBasis, x),
        ]
    });
}

#[test]
fn rho4_six_uncertain() {
    with_big_stack(|| {
        let d = small_design(4, 0, 0, true);
        assert_eq!((d.rho(), d.uncertain().len()), (4, 6));
        check::<L4<8>, _>(&d, &TimeBasis, 24, 3, |x| {
            let t = d.tuning();
            vec![
                differentiate::<L1, f64, _, 8>(&d, t, &TimeBasis, x),
                differentiate::<L2<8>, f64, _, 8>(&d, t, &TimeBasis, x),
                differentiate::<L3<8>, f64, _, 8>(&d, t, &TimeBasis, x),
            ]
        });
    });
}

#[test]
fn rho4_reference_case_with_numerator() {
    // The SymPy case n = 5, m = 1, l = 1 (three known parameters).
    with_big_stack(|| {
        let s = spec("tests/reference/cases/rho4_m1_l1.toml");
        let (d, b) = (&s.design, &s.basis);
        assert_eq!((d.rho(), d.uncertain().len()), (4, 5));
        check::<L4<7>, _>(d, b, 25, 3, |x| {
            let t = d.tuning();
            vec![
                differentiate::<L1, f64, _, 7>(d, t, b, x),
                differentiate::<L2<7>, f64, _, 7>(d, t, b, x),
                differentiate::<L3<7>, f64, _, 7>(d, t, b, x),
            ]
        });
    });
}

#[test]
fn rho5_two_uncertain() {
    with_big_stack(|| {
        let d = deep_design(5, &[5, 6]);
        check::<L5<4>, _>(&d, &TimeBasis, 26, 3, |x| {
            let t = d.tuning();
            vec![
                differentiate::<L1, f64, _, 4>(&d, t, &TimeBasis, x),
                differentiate::<L2<4>, f64, _, 4>(&d, t, &TimeBasis, x),
                differentiate::<L3<4>, f64, _, 4>(&d, t, &TimeBasis, x),
                differentiate::<L4<4>, f64, _, 4>(&d, t, &TimeBasis, x),
            ]
        });
    });
}

#[test]
fn rho6_one_uncertain() {
    with_big_stack(|| {
        let d = deep_design(6, &[6]);
        check::<nested::L6<3>, _>(&d, &TimeBasis, 27, 2, |x| {
            let t = d.tuning();
            vec![
                differentiate::<L1, f64, _, 3>(&d, t, &TimeBasis, x),
                differentiate::<L2<3>, f64, _, 3>(&d, t, &TimeBasis, x),
                differentiate::<L3<3>, f64, _, 3>(&d, t, &TimeBasis, x),
                differentiate::<L4<3>, f64, _, 3>(&d, t, &TimeBasis, x),
                differentiate::<L5<3>, f64, _, 3>(&d, t, &TimeBasis, x),
            ]
        });
    });
}

#[test]
fn the_comparison_can_fail() {
    // Positive control: a jet of the wrong stage differs.
    let d = small_design(3, 0, 1, true);
    let law = Law::new(&d, &TimeBasis).expect("law");
    let x = random_input(&d, &mut Rng(28));
    let wrong = differentiate::<L1, f64, _, 7>(&d, d.tuning(), &TimeBasis, &x);
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        compare_jet(&d, 2, &law, &x, &wrong)
    }));
    assert!(caught.is_err(), "the jet of α_2 matched the jet of α_1");
}

#[test]
fn rho3_bounded_robust_terms() {
    // The bounded robust terms (`robust = "bounded"`) go through the same
    // provider of derivatives: compare them too.
    let s = spec("tests/specs/bounded_rho3.toml");
    let (d, b) = (&s.design, &s.basis);
    assert_eq!(d.rho(), 3);
    assert_eq!(d.robust(), arc::core::RobustForm::Bounded);
    let q = d.uncertain().len();
    assert!(q + 2 <= 8, "{q} uncertain");
    check::<L3<8>, _>(d, b, 29, 4, |x| {
        let t = d.tuning();
        vec![
            differentiate::<L1, f64, _, 8>(d, t, b, x),
            differentiate::<L2<8>, f64, _, 8>(d, t, b, x),
        ]
    });
}

#[test]
fn rho3_reference_reading_basis() {
    // A basis that reads y_r, ẏ_r and ÿ_r: their tangents reach α̇_c through ψ.
    let d = small_design(3, 0, 1, true);
    let b = &crate::stage_derivatives::ReferenceBasis;
    check::<L3<7>, _>(&d, b, 30, 4, |x| {
        let t = d.tuning();
        vec![
            differentiate::<L1, f64, _, 7>(&d, t, b, x),
            differentiate::<L2<7>, f64, _, 7>(&d, t, b, x),
        ]
    });
}
