//! The derivatives the recursion gets from tangents on the law's graph,
//! checked without any automatic differentiation: ∂α/∂θ̂ and ∂α/∂y by central finite differences of the
//! f64 law, and α̇_c by a 4-point time derivative of α along an RK4 trajectory
//! of the calculable dynamics (θ̂ frozen, any u — α never depends on λ_n).
//! The vector field is written here from the paper's filter equations (A0,
//! the padded D(s) vector and the regressor ω from their definitions), not
//! with the library's filter or regressor code. The law is built once per
//! design ([`Law`]); every difference evaluates its tape on f64.
//!
//! Along that trajectory the reference is the polynomial whose derivatives
//! are the state's `y_r … y_r^(ρ)` (so `y_r^(k)' = y_r^(k+1)`, `y_r^(ρ)`
//! constant), and the ψ filters are driven by the basis evaluated at the
//! trajectory's own `y`, `t` and `y_r, ẏ_r, ÿ_r` — which checks, for a basis
//! that reads the reference, that the recursion hands it the right entries
//! and their tangents.

use arc::core::law::Law;
use arc::core::stage::{stage_jet, StageInput};
use arc::core::{basis_reference, Basis, Design, Scalar};

use crate::common::{
    a0_times, deep_design, observer_gains, padded_d, random_input, rel_close, small_d,
    small_design, small_poles, Rng, TimeBasis,
};

/// A basis that reads every reference entry it may (y_r, ẏ_r, ÿ_r) next to
/// y and t: a smooth friction in the desired velocity, a constant, and mixed
/// terms, so that each entry's tangent matters.
pub struct ReferenceBasis;

impl Basis for ReferenceBasis {
    fn len(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, y: S, t: S, yr: &[S; 3], out: &mut [S]) {
        // tanh(ẏ_r/0.3) + 0.5 + sin(y)·ÿ_r ,  cos(y_r + t)·ÿ_r + atan(y)
        out[0] = yr[1].scale(1.0 / 0.3).tanh().add_f64(0.5) + y.sin() * yr[2];
        out[1] = (yr[0] + t).cos() * yr[2] + y.atan();
    }
}

/// The calculable vector field, written independently of the library's
/// regressor: ẏ = ξ_n,2 + θ̂ᵀω with ξ_i = A0^i η, v_i = A0^i λ.
fn field<B: Basis>(d: &Design, basis: &B, x: &StageInput<f64>, u: f64) -> StageInput<f64> {
    let (n, m, p, rho) = (d.n(), d.m(), d.p(), d.rho());
    let k = &observer_gains(d, &small_poles(n));
    let mut pow = vec![x.eta[..n].to_vec()];
    for i in 0..n {
        let next = a0_times(k, &pow[i]);
        pow.push(next);
    }
    let mut vpow = vec![x.lambda[..n].to_vec()];
    for i in 0..m {
        let next = a0_times(k, &vpow[i]);
        vpow.push(next);
    }
    let mut omega = Vec::new();
    for i in (0..n).rev() {
        omega.push(pow[i][1]);
    }
    omega[0] += x.y;
    for i in (0..=m).rev() {
        omega.push(vpow[i][1]);
    }
    for j in 0..p {
        omega.push(x.psi[j * n + 1]);
    }
    let y_dot = -pow[n][1] + omega.iter().zip(&x.theta).map(|(a, b)| a * b).sum::<f64>();
    let mut f = StageInput::zeros();
    f.t = 1.0;
    f.y = y_dot;
    let mut tmp = a0_times(k, &x.eta[..n]);
    tmp[n - 1] += x.y;
    f.eta[..n].copy_from_slice(&tmp);
    let mut tmp = a0_times(k, &x.lambda[..n]);
    tmp[n - 1] += u;
    f.lambda[..n].copy_from_slice(&tmp);
    let mut q = vec![0.0; p];
    basis.eval(x.y, x.t, &basis_reference(&x.yr), &mut q);
    // small_design and deep_design both use D(s) = small_d(l).
    let dv = padded_d(n, &small_d(d.l()));
    for j in 0..p {
        let tmp = a0_times(k, &x.psi[j * n..(j + 1) * n]);
        for i in 0..n {
            f.psi[j * n + i] = tmp[i] + dv[i] * q[j];
        }
    }
    // y_r(t) = Σ_k yr_k t^k / k! locally: its derivatives shift.
    for kk in 0..rho {
        f.yr[kk] = x.yr[kk + 1];
    }
    f
}

fn axpy(x: &StageInput<f64>, a: f64, f: &StageInput<f64>) -> StageInput<f64> {
    let mut o = *x;
    o.t += a * f.t;
    o.y += a * f.y;
    for i in 0..o.eta.len() {
        o.eta[i] += a * f.eta[i];
        o.lambda[i] += a * f.lambda[i];
    }
    for i in 0..o.psi.len() {
        o.psi[i] += a * f.psi[i];
    }
    for i in 0..o.yr.len() {
        o.yr[i] += a * f.yr[i];
    }
    o
}

/// Integrate the calculable dynamics for time `h` (either sign) by RK4.
fn flow<B: Basis>(d: &Design, basis: &B, x0: &StageInput<f64>, h: f64) -> StageInput<f64> {
    let steps = 400;
    let dt = h / steps as f64;
    let mut x = *x0;
    for _ in 0..steps {
        let u = |s: &StageInput<f64>| 0.3 * s.t.cos();
        let k1 = field(d, basis, &x, u(&x));
        let x2 = axpy(&x, dt / 2.0, &k1);
        let k2 = field(d, basis, &x2, u(&x2));
        let x3 = axpy(&x, dt / 2.0, &k2);
        let k3 = field(d, basis, &x3, u(&x3));
        let x4 = axpy(&x, dt, &k3);
        let k4 = field(d, basis, &x4, u(&x4));
        x = axpy(&x, dt / 6.0, &k1);
        x = axpy(&x, dt / 3.0, &k2);
        x = axpy(&x, dt / 3.0, &k3);
        x = axpy(&x, dt / 6.0, &k4);
    }
    x
}

/// 4-point central difference of `f` at 0 (error O(h⁴)).
fn stencil(h: f64, f: &impl Fn(f64) -> f64) -> f64 {
    (-f(2.0 * h) + 8.0 * f(h) - 8.0 * f(-h) + f(-2.0 * h)) / (12.0 * h)
}

/// The smallest relative difference between `want` and the 4-point difference
/// of `f` over steps h = 2⁻ᵏ·10⁻³ (k = 0..10): finite differences at their best
/// step, which truncation (large h) and rounding (small h) both move away from.
/// Deep stages vary on shorter scales, so no single step suits every design.
fn best_difference(want: f64, scale: f64, f: impl Fn(f64) -> f64) -> (f64, f64) {
    (0..=10)
        .map(|k| {
            let fd = stencil(1e-3 / f64::powi(2.0, k), &f);
            ((want - fd).abs() / want.abs().max(fd.abs()).max(scale), fd)
        })
        .fold((f64::INFINITY, 0.0), |best, cur| {
            if cur.0 < best.0 {
                cur
            } else {
                best
            }
        })
}

/// Check every jet of `d` at `cases` random states against finite differences.
fn check_design(d: &Design, seed: u64, cases: usize) {
    check_design_with(d, &TimeBasis, seed, cases);
}

/// [`check_design`] with the basis `basis`.
fn check_design_with<B: Basis>(d: &Design, basis: &B, seed: u64, cases: usize) {
    let law = Law::new(d, basis).expect("law");
    let alpha = |i: usize, x: &StageInput<f64>| law.stage(i, x).alpha;
    let mut rng = Rng(seed);
    for _case in 0..cases {
        let x = random_input(d, &mut rng);
        for i in 1..d.rho() {
            let jet = law.jet(i, &x);
            assert!(
                rel_close(jet.alpha, alpha(i, &x), 1e-13, 1e-12),
                "α_{i} value"
            );
            let scale = jet.alpha.abs().max(1.0);
            // ∂α_i/∂θ̂_r and ∂α_i/∂y by central differences.
            for &r in d.uncertain() {
                let (err, fd) = best_difference(jet.d_theta[r], scale, |h| {
                    let mut xp = x;
                    xp.theta[r] += h;
                    alpha(i, &xp)
                });
                assert!(err < 1e-7, "∂α_{i}/∂θ̂_{r}: {} vs {fd}", jet.d_theta[r]);
            }
            let (err, fd) = best_difference(jet.d_y, scale, |h| {
                let mut xp = x;
                xp.y += h;
                alpha(i, &xp)
            });
            assert!(err < 1e-7, "∂α_{i}/∂y: {} vs {fd}", jet.d_y);
            // α̇_ic along the exact trajectory of the calculable dynamics.
            let (err, dt) = best_difference(jet.dot_c, scale, |s| alpha(i, &flow(d, basis, &x, s)));
            assert!(err < 1e-7, "α̇_{i}c: {} vs {dt}", jet.dot_c);
        }
    }
}

#[test]
fn rho2_reference_basis_derivatives_match_numerical() {
    // n = 2: α̇_1c holds q through the ψ tangent, with ÿ_r inside q.
    check_design_with(&small_design(2, 0, 0, false), &ReferenceBasis, 16, 4);
}

#[test]
fn rho3_reference_basis_derivatives_match_numerical() {
    // n = 3, l = 1: α̇_2c differentiates q once more, ÿ_r carrying y_r^(3).
    check_design_with(&small_design(3, 0, 1, true), &ReferenceBasis, 17, 4);
}

#[test]
fn rho3_derivatives_match_numerical() {
    // n = 3, m = 0, l = 1, −a0 known.
    check_design(&small_design(3, 0, 1, true), 11, 4);
}

#[test]
fn rho3_with_numerator_derivatives_match_numerical() {
    // n = 4, m = 1, l = 2: ρ = 3 with a b1 s + b0 numerator.
    check_design(&small_design(4, 1, 2, false), 12, 4);
}

#[test]
fn rho4_derivatives_match_numerical() {
    // n = 4, m = 0, l = 0: ρ = 4.
    check_design(&small_design(4, 0, 0, true), 13, 4);
}

#[test]
fn rho5_derivatives_match_numerical() {
    // n = 5: b0 and c1 uncertain.
    check_design(&deep_design(5, &[5, 6]), 14, 4);
}

#[test]
fn rho6_derivatives_match_numerical() {
    // n = 6: b0 uncertain.
    check_design(&deep_design(6, &[6]), 15, 4);
}

#[test]
fn rho4_nine_uncertain_derivatives_match_numerical() {
    // n = 5, m = 1, l = 1, p = 2: ρ = 4 with every one of the 9 parameters
    // uncertain (beyond the old nested-dual budget of 6 at ρ = 4).
    let d = small_design(5, 1, 1, false);
    assert_eq!((d.rho(), d.uncertain().len()), (4, 9));
    check_design(&d, 16, 2);
}

#[test]
fn rho5_seven_uncertain_derivatives_match_numerical() {
    // n = 5, m = 0, p = 2, −a0 known: ρ = 5 with 7 uncertain (old budget: 2).
    let d = small_design(5, 0, 0, true);
    assert_eq!((d.rho(), d.uncertain().len()), (5, 7));
    check_design(&d, 17, 1);
}

#[test]
fn rho6_nine_uncertain_derivatives_match_numerical() {
    // n = 6, m = 0, p = 2: ρ = 6 with every one of the 9 parameters uncertain
    // (old budget: 1).
    let d = small_design(6, 0, 0, false);
    assert_eq!((d.rho(), d.uncertain().len()), (6, 9));
    check_design(&d, 18, 1);
}

#[test]
fn stage_jet_is_the_laws_jet() {
    // The one-call convenience builds the same law.
    let d = small_design(3, 0, 1, true);
    let law = Law::new(&d, &TimeBasis).expect("law");
    let x = random_input(&d, &mut Rng(19));
    for i in 1..3 {
        let (a, b) = (stage_jet(&d, &TimeBasis, i, &x), law.jet(i, &x));
        assert_eq!(
            (a.alpha, a.d_y, a.dot_c, a.d_theta),
            (b.alpha, b.d_y, b.dot_c, b.d_theta)
        );
    }
}
