//! Theorem 1 (57) near-tight, at ρ = 2, 3 and 4, with positive controls that
//! are not a bound of 0.
//!
//! The random runs of `theorem_bound.rs` start at `V_ρ(0) = 0` and stay far
//! below the bound, so they show (57) holds but would pass a bound too loose by
//! any factor. Here the loop is set up so that (57) is an equality to first
//! order, derived by hand:
//!
//! - every parameter known except `c_1` (basis `q = sin y`), whose box is
//!   ±0.05 around the true value with θ̂(0) = θ: `h_i = ‖θ_M‖²‖φ_i‖²` and the
//!   `c_θ`, `c_φ Γ` damping terms are small, so `k_is ≈ g_i`;
//! - `g_i = g` at every step, `ε_i2 = 10⁶` (it weighs only `δ̄_1`, which is
//!   0: the plant is of the class, at rest, with exact initial filters, as in
//!   `theorem_bound.rs`), so `(∂α_(i−1)/∂y)²/(4ε_i2)` and `1/(4ε_12)` are
//!   small too (with ε_i2 = 100 they already take V/bound down to 0.23 at
//!   ρ = 3 and 4: the ∂α_(i−1)/∂y grow with i);
//! - a step reference `y_r ≡ y_0` (all derivatives 0) from rest, so that
//!   `z(0) ≠ 0`.
//!
//! Then the cross terms of `V̇_ρ = Σ z_i ż_i` cancel (`b_m z_1 z_2` against
//! `−b_m z_1 z_2`, `z_i z_(i+1)` against `−z_i z_(i+1)`) and
//! `V̇_ρ ≈ −Σ g z_i² = −λ_ρ V_ρ` with `λ_ρ = 2g`: `V_ρ(t) ≈ e^(−λ_ρ t) V_ρ(0)`,
//! the transient term of (57), while the floor `ε̄_ρ1/λ_ρ` (ε_i1 = 10⁻³) stays
//! below it over the run. So V/bound stays near 1 for several time constants:
//! the test asks for V/bound > 0.5 after `t = 3/λ_ρ`, where a bound with λ_ρ
//! halved is at most e^(−1.5) ≈ 0.22 of this one — a λ_ρ off by 2 (in the
//! bound or, the other way, in the law's decay) fails it. The positive
//! controls are that bound with λ_ρ halved (loose: V/bound < 0.3 late) and
//! with λ_ρ doubled (violated).

use arc::core::{Complex, Design, DesignSpec, ObserverSpec, StepSpec};
use arc::sim::reference::Reference;

use crate::common::with_big_stack;
use crate::theorem_bound::{run, run_within_premise, Case, RunError, RunSpec, Stats};

/// `y_r ≡ y_0`: every derivative 0.
struct Step(f64);

impl Reference for Step {
    fn eval(&self, _t: f64, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        out[0] = self.0;
    }
    fn smoothness(&self) -> usize {
        usize::MAX
    }
}

/// The step gain `g` of every stage (1/s): λ_ρ = 2g.
const G: f64 = 5.0;

/// The near-tight case at relative degree `rho` (n = ρ, m = 0, D = 1, p = 1):
/// θ = [−0.2, −0.3, …, b_0 = 1, c_1 = 0.3], observer poles −1.5, −2, …
fn tight_case(rho: usize) -> Case {
    let n = rho;
    let dim = n + 2;
    let mut theta = vec![0.0; dim];
    for (j, th) in theta.iter_mut().take(n).enumerate() {
        *th = -0.2 - 0.1 * j as f64;
    }
    theta[n] = 1.0;
    theta[n + 1] = 0.3;
    let (mut min, mut max) = (theta.clone(), theta.clone());
    let mut gamma = vec![0.0; dim];
    (min[n + 1], max[n + 1], gamma[n + 1]) = (0.25, 0.35, 0.5);
    let poles: Vec<Complex> = (0..n)
        .map(|i| Complex::real(-1.5 - 0.5 * i as f64))
        .collect();
    // Theorem 1's condition for c_1: c_φ² = 1 ≥ (ρ/4)(ρ − 1)/c_θ² = ρ(ρ − 1)/16.
    let (c_phi, c_theta) = (vec![1.0; dim], vec![2.0; dim]);
    let steps: Vec<StepSpec<'_>> = (0..rho)
        .map(|i| StepSpec {
            g: G,
            eps1: 1e-3,
            eps2: 1e6,
            c_phi: &c_phi,
            c_theta: if i == 0 { &[] } else { &c_theta },
        })
        .collect();
    let design = Design::new(&DesignSpec {
        n,
        m: 0,
        d: &[1.0],
        p: 1,
        observer: ObserverSpec::Poles(&poles),
        theta_min: &min,
        theta_max: &max,
        theta_init: &theta,
        gamma: &gamma,
        steps: &steps,
    })
    .expect("tight case design");
    assert!(arc::core::theorem::theorem1_condition(&design).all(|r| r.holds()));
    Case {
        design,
        theta,
        p: 1,
    }
}

/// Run the tight case of `rho` at sample time `ts` against the bound with λ_ρ
/// scaled by `lambda_scale`, over 8 time constants `1/λ_ρ`.
fn tight_run(rho: usize, ts: f64, lambda_scale: f64) -> Result<Stats, RunError> {
    let case = tight_case(rho);
    let reference = Step(0.5);
    run(
        &case,
        &RunSpec {
            reference: &reference,
            ts,
            duration: 8.0 / (2.0 * G),
            lambda_scale,
        },
    )
}

/// The three checks at one ρ (module docs).
fn tight_at(rho: usize, ts: f64) {
    let st = tight_run(rho, ts, 1.0).unwrap_or_else(|e| panic!("ρ = {rho}: {e:?}"));
    eprintln!("ρ = {rho}: {st:?}");
    assert!(
        st.worst_late > 0.5,
        "ρ = {rho}: V/bound ≤ {:.3} after 3/λρ: the bound is not tight",
        st.worst_late
    );
    assert!(
        st.worst_late_halved < 0.3,
        "ρ = {rho}: with λρ halved V/bound still reaches {:.3}",
        st.worst_late_halved
    );
    match tight_run(rho, ts, 2.0) {
        Err(RunError::Fail(m)) => eprintln!("ρ = {rho}, 2λρ: violated as it must be: {m}"),
        other => panic!("ρ = {rho}: a bound with twice the decay rate was not violated: {other:?}"),
    }
}

#[test]
fn theorem_1_bound_is_nearly_tight_at_relative_degree_2() {
    tight_at(2, 1e-4);
}

#[test]
fn theorem_1_bound_is_nearly_tight_at_relative_degree_3() {
    with_big_stack(|| tight_at(3, 1e-4));
}

#[test]
fn theorem_1_bound_is_nearly_tight_at_relative_degree_4() {
    with_big_stack(|| tight_at(4, 1e-4));
}

/// The cases that made `lyapunov_function_stays_under_the_theorem_1_bound`
/// fail on the sampling premise (`theorem_bound.rs`, "Flakiness"): the first
/// two leave it at T_s = 10⁻⁴ and meet the bound at T_s/4; the third, whose
/// loop gain grows with the reference, leaves it at both and is therefore
/// rejected by the property, not failed.
#[test]
fn past_premise_failures_meet_the_bound_at_a_finer_sample_time() {
    use crate::theorem_bound::{random_case, reference};
    with_big_stack(|| {
        for ((n, m, l, p), seed, amp, w, recovers) in [
            (
                (4, 2, 2, 0),
                3246909716880343978u64,
                0.33961408822884526,
                2.9967641608914266,
                true,
            ),
            (
                (2, 0, 0, 0),
                3846835801737675266,
                0.4689608040464126,
                2.3723937719870807,
                true,
            ),
            (
                (2, 0, 0, 2),
                11272402352536077376,
                0.30837539748008386,
                2.642286141619557,
                false,
            ),
        ] {
            let case = random_case(n, m, l, p, seed);
            let reference = reference(amp, w, 2);
            let spec = RunSpec {
                reference: &reference,
                ts: 1e-4,
                duration: 1.0,
                lambda_scale: 1.0,
            };
            assert!(
                matches!(run(&case, &spec), Err(RunError::Premise(_))),
                "seed {seed}: no longer leaves the premise at T_s = 1e-4"
            );
            match run_within_premise(&case, &spec) {
                Ok(st) if recovers => {
                    eprintln!("seed {seed}: {st:?}");
                    assert_eq!(st.ts, 2.5e-5);
                }
                Err(RunError::Premise(m)) if !recovers => eprintln!("seed {seed}: {m}"),
                other => panic!("seed {seed} at T_s/4: {other:?}"),
            }
        }
    });
}
