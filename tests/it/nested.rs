//! The nested-dual derivative provider the recursion used before the graph
//! engine, kept here as an independent reference: stage `i` lifts the stage
//! input to `Dual<S, K>` (K = 2 + #uncertain: ∂/∂y, ∂/∂θ̂_r, the calculable
//! vector field) and re-evaluates stage `i − 1` on it, so stage ρ nests ρ − 1
//! levels of dense dual numbers. Its seeding is the old library code as it
//! was (the vector field written out here, not taken from
//! `arc::core::stage::calculable_field`); the stage algebra is the library's
//! (`First::eval`, `Next::eval`), which both providers feed.
//!
//! Only the (depth, K) pairs a test names are instantiated: a dense number
//! nested d deep holds (K + 1)^d values, so the deep designs need a big stack
//! (`with_big_stack`).

use core::marker::PhantomData;

use arc::core::filter::a0_mul;
use arc::core::law::{assemble, Algebraic};
use arc::core::limits::{MAX_N, MAX_P, MAX_RHO, MAX_THETA};
use arc::core::stage::{Derivatives, First, Next, Regressor, StageInput, StageOut};
use arc::core::{basis_reference, Basis, Design, Dual, Scalar, Tuning};

/// One level of the nested recursion: stage [`Level::INDEX`] on any scalar.
pub trait Level {
    /// The (1-based) stage this level computes.
    const INDEX: usize;
    /// Stage `INDEX` at `x`.
    fn eval<S: Scalar, B: Basis>(
        d: &Design,
        t: &Tuning<S::Real>,
        b: &B,
        x: &StageInput<S>,
    ) -> StageOut<S>;
    /// Stages `1..=INDEX` at `x`, in order, into `out`.
    fn all<S: Scalar, B: Basis>(
        d: &Design,
        t: &Tuning<S::Real>,
        b: &B,
        x: &StageInput<S>,
        out: &mut Vec<StageOut<S>>,
    );
}

/// Stage 1.
pub struct L1;

impl Level for L1 {
    const INDEX: usize = 1;
    fn eval<S: Scalar, B: Basis>(
        d: &Design,
        t: &Tuning<S::Real>,
        _b: &B,
        x: &StageInput<S>,
    ) -> StageOut<S> {
        First::eval(d, t, x)
    }
    fn all<S: Scalar, B: Basis>(
        d: &Design,
        t: &Tuning<S::Real>,
        b: &B,
        x: &StageInput<S>,
        out: &mut Vec<StageOut<S>>,
    ) {
        out.push(Self::eval(d, t, b, x));
    }
}

/// Stage `P::INDEX + 1`, differentiating `P` on `Dual<S, K>`.
pub struct Up<P, const K: usize>(PhantomData<P>);

impl<P: Level, const K: usize> Level for Up<P, K> {
    const INDEX: usize = P::INDEX + 1;
    fn eval<S: Scalar, B: Basis>(
        d: &Design,
        t: &Tuning<S::Real>,
        b: &B,
        x: &StageInput<S>,
    ) -> StageOut<S> {
        let der = differentiate::<P, S, B, K>(d, t, b, x);
        Next::eval(d, t, Self::INDEX, x, &der)
    }
    fn all<S: Scalar, B: Basis>(
        d: &Design,
        t: &Tuning<S::Real>,
        b: &B,
        x: &StageInput<S>,
        out: &mut Vec<StageOut<S>>,
    ) {
        P::all(d, t, b, x, out);
        out.push(Self::eval(d, t, b, x));
    }
}

/// Stage 2..6 over stage 1 with K directions.
pub type L2<const K: usize> = Up<L1, K>;
pub type L3<const K: usize> = Up<L2<K>, K>;
pub type L4<const K: usize> = Up<L3<K>, K>;
pub type L5<const K: usize> = Up<L4<K>, K>;
pub type L6<const K: usize> = Up<L5<K>, K>;

/// Lift `x` to `Dual<S, K>`, seeded along `∂/∂y` (slot 0), `∂/∂θ̂_r` for the
/// uncertain `r` (slots `1..=q`) and the calculable vector field `f(x)` (slot
/// `q + 1`), then evaluate `P` there and read the derivatives off (the old
/// `arc_core::stage::next::differentiate`).
pub fn differentiate<P: Level, S: Scalar, B: Basis, const K: usize>(
    design: &Design,
    tuning: &Tuning<S::Real>,
    basis: &B,
    x: &StageInput<S>,
) -> Derivatives<S> {
    let n = design.n();
    let p = design.p();
    let q = design.uncertain().len();
    let fslot = q + 1;
    assert!(
        K > fslot,
        "K = {K} dual directions cannot hold {} seeds",
        q + 2
    );
    let reg = Regressor::new(design, x);
    let k = design.k();
    let dv = design.d_vector();
    let c = Dual::<S, K>::constant;
    let mut xd = StageInput::<Dual<S, K>>::zeros();

    let mut tan = [S::zero(); MAX_N];
    xd.t = c(x.t);
    xd.t.eps[fslot] = S::one();
    xd.y = c(x.y);
    xd.y.eps[0] = S::one();
    xd.y.eps[fslot] = reg.y_dot_hat(design, &x.theta);
    // η' = A0 η + e_n y
    a0_mul(k, &x.eta[..n], &mut tan[..n]);
    tan[n - 1] += x.y;
    for i in 0..n {
        xd.eta[i] = c(x.eta[i]);
        xd.eta[i].eps[fslot] = tan[i];
    }
    // λ' = A0 λ
    a0_mul(k, &x.lambda[..n], &mut tan[..n]);
    for i in 0..n {
        xd.lambda[i] = c(x.lambda[i]);
        xd.lambda[i].eps[fslot] = tan[i];
    }
    // ψ_j' = A0 ψ_j + d q_j(y, t)
    let mut qv = [S::zero(); MAX_P];
    basis.eval(x.y, x.t, &basis_reference(&x.yr), &mut qv[..p]);
    for j in 0..p {
        let psi = &x.psi[j * n..(j + 1) * n];
        a0_mul(k, psi, &mut tan[..n]);
        for i in 0..n {
            let mut e = c(psi[i]);
            e.eps[fslot] = tan[i] + qv[j].scale(dv[i]);
            xd.psi[j * n + i] = e;
        }
    }
    for j in 0..design.dim_theta() {
        xd.theta[j] = c(x.theta[j]);
    }
    for (slot, &r) in design.uncertain().iter().enumerate() {
        xd.theta[r].eps[1 + slot] = S::one();
    }
    let rho = design.rho();
    for kk in 0..=rho.min(MAX_RHO) {
        xd.yr[kk] = c(x.yr[kk]);
        if kk < rho {
            xd.yr[kk].eps[fslot] = x.yr[kk + 1];
        }
    }

    let prev = P::eval::<Dual<S, K>, B>(design, tuning, basis, &xd);
    let mut d_theta = [S::zero(); MAX_THETA];
    for (slot, &r) in design.uncertain().iter().enumerate() {
        d_theta[r] = prev.alpha.eps[1 + slot];
    }
    Derivatives {
        alpha: prev.alpha.re,
        z_prev: prev.z.re,
        d_y: prev.alpha.eps[0],
        d_theta,
        dot_c: prev.alpha.eps[fslot],
    }
}

/// Every stage of `L` (= stage ρ) at `x` on `f64`, and the law assembled
/// from them (`arc::core::law::assemble`, the library's assembly).
pub fn law<L: Level, B: Basis>(
    d: &Design,
    b: &B,
    x: &StageInput<f64>,
) -> (Vec<StageOut<f64>>, Algebraic<f64>) {
    assert_eq!(L::INDEX, d.rho(), "the level must be stage ρ");
    let mut stages = Vec::new();
    L::all(d, d.tuning(), b, x, &mut stages);
    let a = assemble(d, x, &stages);
    (stages, a)
}
