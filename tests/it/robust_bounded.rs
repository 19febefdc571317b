//! The bounded robust terms (`controller.robust = "bounded"`) in the law: the
//! paper's two conditions at random states with the unknowns anywhere in
//! their bounds, the terms' magnitude bounds, and the recursion's slope at
//! rest against the canonical terms.
//!
//! **Extracting a term from the law.** At step `i` the bounded law is
//! `α_i = α_ia − g_i z_i + α_is2 + α_is3 + α_is4` (step 1: `α_1a − (g_1 z_1 −
//! α_1s2 − α_1s3)/b_min`... written with the terms already divided by `b_min`).
//! `α_ia` and `z_i` depend on the earlier stages only, `α_is2` and `α_is4` on
//! `ε_i1`, `α_is3` on `ε_i2`. So evaluating stage `i` twice, once with the
//! design's `ε_i1` and once with `ε_i1 = 10¹⁵⁰` (where the terms are
//! `w z κ/10¹⁵⁰ ≈ 0`), gives `α_is2 + α_is4` as the difference, and likewise
//! `α_is3` from `ε_i2`. The conditions are then checked on the law's own
//! outputs — its `φ_i`, `z_i`, and `∂α_(i−1)/∂y`, `∂α_(i−1)/∂θ̂` from
//! [`stage_jet`] — against the paper's definitions, not against the formula
//! the law uses:
//!
//! ```text
//! z_i (α_is2 + α_is4 − θ̃ᵀφ_i − (∂α_(i−1)/∂θ̂) θ̂') ≤ 2 ε_i1   (step 1: z_1 (b_m α_1s2 − θ̃ᵀφ_1) ≤ ε_11)
//! z_i (α_is3 + Δ̄_i) ≤ ε_i2,  Δ̄_i = −(∂α_(i−1)/∂y) Δ̄_1          (step 1: z_1 (b_m α_1s3 + Δ̄_1) ≤ ε_12)
//! z_i (α_is2 + α_is4) ≤ 0,   z_i α_is3 ≤ 0
//! ```
//!
//! for the true θ at the worst corner of the box and at random points in it,
//! `|θ̂'_r| ≤ θ̇_M,r` and `|Δ̄_1| ≤ δ̄` likewise (worst case and random).

use arc::core::stage::{eval_stage, stage_jet, StageInput};
use arc::core::{Complex, Design, DesignSpec, ObserverSpec, RobustForm, RobustSpec, StepSpec};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

use crate::common::{random_input, with_big_stack, Rng, TimeBasis};

fn cases(base: u32) -> u32 {
    std::env::var("ARC_PROPTEST_SCALE")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .map_or(base, |k| base * k.max(1))
}

/// A random bounded design of the given structure (p = 2, [`TimeBasis`]),
/// with `eps[i] = (ε_i1, ε_i2)`.
pub struct Bounded {
    pub n: usize,
    pub m: usize,
    pub l: usize,
    pub min: Vec<f64>,
    pub max: Vec<f64>,
    pub init: Vec<f64>,
    pub gamma: Vec<f64>,
    pub rate: Vec<f64>,
    pub delta_bar: f64,
    pub g: Vec<f64>,
    pub eps: Vec<(f64, f64)>,
    pub poles: Vec<f64>,
}

impl Bounded {
    pub fn random(n: usize, m: usize, l: usize, rng: &mut Rng) -> Self {
        let rho = n - m;
        let dim = n + m + 1 + 2;
        let (mut min, mut max, mut gamma, mut rate) = (
            vec![0.0; dim],
            vec![0.0; dim],
            vec![0.0; dim],
            vec![0.0; dim],
        );
        for j in 0..dim {
            let mid = if j == n { 1.0 } else { rng.range(-0.5, 0.5) };
            let half = if j == n {
                rng.range(0.1, 0.6)
            } else {
                rng.range(0.0, 0.8)
            };
            // About one in five known.
            let half = if j != n && rng.next_f64() < 0.2 {
                0.0
            } else {
                half
            };
            (min[j], max[j]) = (mid - half, mid + half);
            if half > 0.0 && rng.next_f64() < 0.7 {
                gamma[j] = rng.range(0.1, 3.0);
                rate[j] = 10f64.powf(rng.range(-2.0, 1.0));
            }
        }
        let init = (0..dim)
            .map(|j| min[j] + (max[j] - min[j]) * rng.range(0.0, 1.0))
            .collect();
        Bounded {
            n,
            m,
            l,
            min,
            max,
            init,
            gamma,
            rate,
            delta_bar: if rng.next_f64() < 0.3 {
                0.0
            } else {
                rng.range(0.0, 0.5)
            },
            g: (0..rho).map(|_| rng.range(0.5, 5.0)).collect(),
            eps: (0..rho)
                .map(|_| {
                    (
                        10f64.powf(rng.range(-4.0, 2.0)),
                        10f64.powf(rng.range(-4.0, 2.0)),
                    )
                })
                .collect(),
            poles: (0..n).map(|_| -rng.range(1.0, 6.0)).collect(),
        }
    }

    /// The design, optionally with the `ε` of one step replaced.
    pub fn design(&self, eps_of: Option<(usize, (f64, f64))>) -> Design {
        let rho = self.n - self.m;
        let dim = self.min.len();
        let d: Vec<f64> = (0..=self.l).map(|i| 1.0 + 0.3 * i as f64).collect();
        let poles: Vec<Complex> = self.poles.iter().map(|&p| Complex::real(p)).collect();
        let (c_phi, c_theta) = (vec![0.0; dim], vec![1.0; dim]);
        let steps: Vec<StepSpec<'_>> = (0..rho)
            .map(|i| {
                let (eps1, eps2) = match eps_of {
                    Some((k, e)) if k == i => e,
                    _ => self.eps[i],
                };
                StepSpec {
                    g: self.g[i],
                    eps1,
                    eps2,
                    c_phi: &c_phi,
                    c_theta: if i == 0 { &[] } else { &c_theta },
                }
            })
            .collect();
        Design::new(&DesignSpec {
            n: self.n,
            m: self.m,
            d: &d,
            p: 2,
            observer: ObserverSpec::Poles(&poles),
            theta_min: &self.min,
            theta_max: &self.max,
            theta_init: &self.init,
            gamma: &self.gamma,
            steps: &steps,
        })
        .expect("valid design")
        .with_robust(&RobustSpec {
            form: RobustForm::Bounded,
            delta_bar: self.delta_bar,
            rate_max: &self.rate,
        })
        .expect("valid bounded terms")
    }
}

/// Sign that maximises `z · s · v` over `v = ±|v|`.
fn worst_sign(zv: f64) -> f64 {
    if zv >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Check the conditions of every step at `x` (module docs).
fn check_state(b: &Bounded, x: &StageInput<f64>, rng: &mut Rng) -> Result<(), TestCaseError> {
    const OFF: f64 = 1e150;
    let d = b.design(None);
    let rho = d.rho();
    let n = d.n();
    for i in 1..=rho {
        let base = eval_stage(&d, &TimeBasis, i, x);
        let (e1, e2) = b.eps[i - 1];
        let no2 = eval_stage(&b.design(Some((i - 1, (OFF, e2)))), &TimeBasis, i, x);
        let no3 = eval_stage(&b.design(Some((i - 1, (e1, OFF)))), &TimeBasis, i, x);
        prop_assert_eq!(base.z, no2.z);
        let z = base.z;
        let s2 = base.alpha - no2.alpha; // α_is2 (+ α_is4)
        let s3 = base.alpha - no3.alpha; // α_is3
        let scale = |v: f64| 1e-9 * (v.abs() + base.alpha.abs() * z.abs()) + 1e-300;
        prop_assert!(z * s2 <= scale(0.0), "step {i}: z α_s2 = {:e} > 0", z * s2);
        prop_assert!(z * s3 <= scale(0.0), "step {i}: z α_s3 = {:e} > 0", z * s3);
        let phi = &base.phi;
        let (d_y, d_theta) = if i == 1 {
            (0.0, [0.0; arc::core::limits::MAX_THETA])
        } else {
            let j = stage_jet(&d, &TimeBasis, i - 1, x);
            (j.d_y, j.d_theta)
        };
        // Magnitudes: |α_s2| ≤ ‖θ_M‖‖φ_i‖ (+ √w_θ), |α_s3| ≤ |∂α/∂y| δ̄.
        let phi_norm: f64 = d
            .uncertain()
            .iter()
            .map(|&r| phi[r] * phi[r])
            .sum::<f64>()
            .sqrt();
        let w_theta: f64 = d
            .uncertain()
            .iter()
            .map(|&r| (d_theta[r] * b.rate[r]).powi(2))
            .sum::<f64>()
            * d.uncertain().len() as f64;
        let b_scale = if i == 1 { 1.0 / d.b_min() } else { 1.0 };
        let bound2 = b_scale * (d.theta_m_sq().sqrt() * phi_norm + w_theta.sqrt());
        let bound3 = b_scale
            * if i == 1 {
                b.delta_bar
            } else {
                d_y.abs() * b.delta_bar
            };
        prop_assert!(
            s2.abs() <= bound2 * (1.0 + 1e-9) + 1e-300,
            "step {i}: |α_s2| {s2:e} > {bound2:e}"
        );
        prop_assert!(
            s3.abs() <= bound3 * (1.0 + 1e-9) + 1e-300,
            "step {i}: |α_s3| {s3:e} > {bound3:e}"
        );

        // The unknowns: the worst corner, then random points in their boxes.
        for trial in 0..4 {
            let mut theta_term = 0.0; // −θ̃ᵀφ_i
            let mut theta_true = [0.0; arc::core::limits::MAX_THETA];
            for j in 0..d.dim_theta() {
                let (lo, hi) = (d.theta_min()[j], d.theta_max()[j]);
                let th = if trial == 0 {
                    // −z θ̃_j φ_j = z (θ_j − θ̂_j) φ_j: largest at the end with
                    // sign(z φ_j); at step 1, θ_n = b_m also multiplies α_1s2.
                    let coef = if i == 1 && j == n {
                        phi[j] + s2
                    } else {
                        phi[j]
                    };
                    if worst_sign(z * coef) > 0.0 {
                        hi
                    } else {
                        lo
                    }
                } else {
                    rng.range(lo, hi)
                };
                theta_true[j] = th;
                theta_term -= (x.theta[j] - th) * phi[j];
            }
            let mut rate_term = 0.0; // −(∂α_(i−1)/∂θ̂) θ̂'
            for &r in d.uncertain() {
                let cap = d.rate_max()[r];
                let rate = if trial == 0 {
                    -cap * worst_sign(z * d_theta[r])
                } else {
                    rng.range(-cap, cap)
                };
                rate_term -= d_theta[r] * rate;
            }
            let delta1 = if trial == 0 {
                // z Δ̄_i = −z d_y Δ̄_1 (step 1: z Δ̄_1) is largest at Δ̄_1 = ∓δ̄.
                let dir = if i == 1 { z } else { -z * d_y };
                b.delta_bar * worst_sign(dir)
            } else {
                rng.range(-b.delta_bar, b.delta_bar)
            };
            if i == 1 {
                let b_m = theta_true[n];
                let c2 = z * (b_m * s2 + theta_term);
                let c3 = z * (b_m * s3 + delta1);
                prop_assert!(
                    c2 <= e1 * (1.0 + 1e-9) + scale(b_m * s2),
                    "step 1: z(b_m α_1s2 − θ̃ᵀφ_1) = {c2:e} > ε_11 = {e1:e}"
                );
                prop_assert!(
                    c3 <= e2 * (1.0 + 1e-9) + scale(b_m * s3),
                    "step 1: z(b_m α_1s3 + Δ̄_1) = {c3:e} > ε_12 = {e2:e}"
                );
            } else {
                let c2 = z * (s2 + theta_term + rate_term);
                let c3 = z * (s3 - d_y * delta1);
                prop_assert!(
                    c2 <= 2.0 * e1 * (1.0 + 1e-9) + scale(s2),
                    "step {i}: z(α_s2 + α_s4 − θ̃ᵀφ − ∂α/∂θ̂ θ̂') = {c2:e} > 2ε_{i}1 = {:e}",
                    2.0 * e1
                );
                prop_assert!(
                    c3 <= e2 * (1.0 + 1e-9) + scale(s3),
                    "step {i}: z(α_s3 + Δ̄_{i}) = {c3:e} > ε_{i}2 = {e2:e}"
                );
            }
        }
    }
    Ok(())
}

/// (n, m, l) with ρ = n − m ∈ {2, 3}, n ≤ 5.
const STRUCTURES: [(usize, usize, usize); 7] = [
    (2, 0, 0),
    (3, 1, 1),
    (4, 2, 2),
    (3, 0, 0),
    (3, 0, 1),
    (4, 1, 1),
    (5, 2, 3),
];

#[test]
fn bounded_terms_meet_the_papers_conditions_at_random_states() {
    with_big_stack(|| {
        let mut runner = TestRunner::new(Config::with_cases(cases(24)));
        runner
            .run(&(0..STRUCTURES.len(), any::<u64>()), |(s, seed)| {
                let (n, m, l) = STRUCTURES[s];
                let mut rng = Rng(seed | 1);
                let b = Bounded::random(n, m, l, &mut rng);
                let d = b.design(None);
                for _ in 0..4 {
                    let mut x = random_input(&d, &mut rng);
                    // Larger states too: the far field, where the canonical terms grow.
                    let scale = 10f64.powf(rng.range(-3.0, 2.0));
                    x.y *= scale;
                    for v in x.eta.iter_mut().chain(&mut x.lambda).chain(&mut x.psi) {
                        *v *= scale;
                    }
                    check_state(&b, &x, &mut rng)?;
                }
                Ok(())
            })
            .unwrap_or_else(|e| panic!("{e}"));
    });
}

#[test]
fn the_check_sees_a_term_that_is_too_weak() {
    // Live check: with the law's α_1s2 taken at half size (as if ε_11 were
    // doubled behind the check's back), the worst corner of the box violates
    // z_1 (b_m α_1s2 − θ̃ᵀφ_1) ≤ ε_11 at some states, while the full-size term
    // never does (the property above).
    with_big_stack(|| {
        let mut worst = 0.0f64;
        for seed in 1..40u64 {
            let mut rng = Rng(seed);
            let b = Bounded::random(2, 0, 0, &mut rng);
            let d = b.design(None);
            let off = b.design(Some((0, (1e150, b.eps[0].1))));
            for _ in 0..20 {
                let mut x = random_input(&d, &mut rng);
                x.y *= 10f64.powf(rng.range(-2.0, 2.0));
                let base = eval_stage(&d, &TimeBasis, 1, &x);
                let half = 0.5 * (base.alpha - eval_stage(&off, &TimeBasis, 1, &x).alpha);
                // The worst corner of the box: |z| θ_M,r |φ_r| on every row but
                // b_m's; θ_n = b_m at whichever end is worse for both its terms.
                let (n, z) = (d.n(), base.z);
                let others: f64 = d
                    .uncertain()
                    .iter()
                    .filter(|&&r| r != n)
                    .map(|&r| (d.theta_max()[r] - d.theta_min()[r]) * base.phi[r].abs())
                    .sum();
                let c = [d.theta_min()[n], d.theta_max()[n]]
                    .iter()
                    .map(|&b_m| z * (b_m * half + (b_m - x.theta[n]) * base.phi[n]))
                    .fold(f64::NEG_INFINITY, f64::max)
                    + z.abs() * others;
                worst = worst.max(c / b.eps[0].0);
            }
        }
        assert!(
            worst > 1.0,
            "half-size terms still met the condition: max ratio {worst}"
        );
    });
}

#[test]
fn bounded_terms_cut_the_slope_at_rest_of_a_deep_design() {
    // benches/specs/rho4.toml's plant and gains (g = 2…5, ε = 2, poles −2…−5,
    // 6 uncertain): ∂u/∂y at rest (filters zero, y = y_r = 0), by central
    // differences of the law. At rest φ = 0 and ∂α/∂θ̂ = 0, so the canonical
    // slope is the (∂α_(i−1)/∂y)²/(4ε_i2) terms compounding; with δ̄ = 0 the
    // bounded law has none of them.
    with_big_stack(|| {
        let spec = arc::codegen::spec::Spec::from_path(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/specs/rho4.toml"),
        )
        .expect("spec");
        let canonical = spec.design;
        let dim = canonical.dim_theta();
        let rate: Vec<f64> = (0..dim)
            .map(|j| canonical.theta_max()[j] - canonical.theta_min()[j])
            .collect();
        let bounded = canonical
            .with_robust(&RobustSpec {
                form: RobustForm::Bounded,
                delta_bar: 0.0,
                rate_max: &rate,
            })
            .expect("bounded");
        let slope = |d: &Design| {
            let u = |y: f64| {
                let mut x = StageInput::<f64>::zeros();
                x.y = y;
                x.theta[..dim].copy_from_slice(d.theta_init());
                arc::core::law::evaluate(d, &spec.basis, &x).expect("law").u
            };
            let h = 1e-8;
            (u(h) - u(-h)) / (2.0 * h)
        };
        let (c, b) = (slope(&canonical), slope(&bounded));
        eprintln!("∂u/∂y at rest: canonical {c:e}, bounded {b:e}");
        assert!(c.abs() > 1e12, "canonical {c:e}");
        assert!(b.abs() < 1e5, "bounded {b:e}");
    });
}

arc::derive::from_spec!("tests/specs/bounded_rho3.toml", name = bounded_rho3);
arc::derive::from_spec!(
    "tests/specs/bounded_rho3.toml",
    name = bounded_rho3_baked,
    bake = true
);

fn bounded_spec() -> arc::codegen::spec::Spec {
    arc::codegen::spec::Spec::from_path(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/specs/bounded_rho3.toml"),
    )
    .expect("bounded_rho3.toml")
}

#[test]
fn generated_bounded_law_equals_the_runtime_law() {
    // eval (runtime tuning and baked) at random states, every output.
    use crate::generated::{flat_input, runtime_output};
    let spec = bounded_spec();
    let layout = arc::codegen::graph::trace::Layout::of(&spec.design);
    let mut rng = Rng(41);
    for _ in 0..20 {
        let mut x = random_input(&spec.design, &mut rng);
        x.y *= 10f64.powf(rng.range(-1.0, 1.5));
        let want = runtime_output(&spec.design, &spec.basis, &x);
        let inp: [f64; bounded_rho3::IN_LEN] = flat_input(&layout, &x).try_into().expect("IN_LEN");
        for (name, eval) in [
            ("runtime tuning", bounded_rho3::eval as fn(&_, &mut _)),
            ("baked", bounded_rho3_baked::eval),
        ] {
            let mut out = [0.0; bounded_rho3::OUT_LEN];
            eval(&inp, &mut out);
            for (j, (a, b)) in out.iter().zip(&want).enumerate() {
                assert!(
                    crate::common::rel_close(*a, *b, 1e-12, 1e-12),
                    "{name} out[{j}]: generated {a} vs runtime {b}"
                );
            }
        }
    }
    // The runtime Tuning carries δ̄ and θ̇_M, not C_φ/C_θ, and checks them.
    let t = bounded_rho3::Tuning::SPEC;
    assert_eq!(t.delta_bar, spec.design.delta_bar());
    assert_eq!(&t.rate_max[..], spec.design.rate_max());
    let mut bad = t;
    bad.rate_max[0] = 0.0; // Γ_0 = 2 > 0
    assert_eq!(
        bad.check(),
        Err(bounded_rho3::TuningError::NotPositive {
            field: "rate_max",
            index: 0
        })
    );
    let mut bad = t;
    bad.delta_bar = -1.0;
    assert!(bad.check().is_err());
}

#[test]
fn generated_bounded_steps_follow_the_runtime_with_a_governor() {
    // A closed loop of the runtime governed controller (limit active at the
    // fade-in's peak), replayed through the from_spec! step and the C step.
    with_big_stack(|| {
        let spec = bounded_spec();
        let theta = spec.theta_true.clone().expect("theta_true");
        let r = arc::sim::reference::FadedSine::new(0.3, 1.0, 0.05, 3).expect("reference");
        let (inputs, want) = crate::saturation::governed_run(&spec, &theta, &r, 1500);
        let umax = spec.u_max.expect("u_max");
        assert!(
            want.iter().any(|w| w[0].abs() == umax),
            "the run should saturate"
        );
        let mut gen = bounded_rho3::Controller::new();
        crate::saturation::follows(&inputs, &want, |row| {
            let u = gen
                .step(row[0], row[1], &[row[2], row[3], row[4], row[5]])
                .expect("generated step");
            std::iter::once(u).chain(gen.theta_hat).collect()
        });
        crate::saturation::check_c(&spec, "bounded_rho3_c", &inputs, &want);
    });
}
