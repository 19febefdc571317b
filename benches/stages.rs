//! One stage of the recursion on each scalar: what our dual type costs, next
//! to num-dual's.
//!
//! The kernel is stage 1 of the motor (`examples/specs/motor.toml`):
//! `arc::core::stage::First::eval`, which computes the regressor ω, α_1a, φ_1,
//! k_1s and α_1 — exactly the function the motor's stage 2 evaluates on dual
//! numbers to get ∂α_1/∂y, ∂α_1/∂θ̂ and α̇_1c. The motor needs K = 8 directions
//! (∂/∂y, six uncertain θ̂_r, the calculable vector field), and a ρ = 3 design's
//! last stage evaluates stage 1 on duals nested two deep.
//!
//! The *same generic source* runs on every scalar. num-dual's `DualVec` cannot
//! implement our `Scalar` trait directly (both are foreign to this crate), so it
//! runs through `Nd<T>`, a `Copy` newtype whose every operation is one inlined
//! call of num-dual's own operator or `DualNum` method (`scale` is num-dual's
//! `T * f64`, `add_f64` its `T + f64`, `from_f64` its `From<f64>`): the
//! arithmetic timed is num-dual's.
//!
//! | row | scalar |
//! |---|---|
//! | `stage1/f64` | `f64` (no derivatives) |
//! | `stage1/arc/K8` | `arc::core::Dual<f64, 8>` |
//! | `stage1/num-dual/K8` | `num_dual::DualSVec64<8>` (= `DualVec<f64, f64, Const<8>>`) |
//! | `stage1/arc/K8x8` | `Dual<Dual<f64, 8>, 8>` |
//! | `stage1/num-dual/K8x8` | `DualVec<DualSVec64<8>, f64, Const<8>>` |
//! | `stage2/f64` | the motor's whole law on `f64` (`Law::stage(2, …)`: the traced recursion's tape, derivatives included), for scale |
//!
//! The inputs are seeded outside the timing exactly as the recursion seeds
//! them (slot 0 = ∂/∂y, slots 1..=6 the uncertain θ̂_r, slot 7 the calculable
//! vector field; the nested level seeds the once-seeded input again), from a
//! seeded random motor state; the set-up checks that both dual types give the
//! same value and every derivative. One difference is by design, not by
//! set-up: num-dual stores a derivative part as an `Option` and skips it for
//! constants (the known θ̂_1, the gains), our `Dual` always carries `K` slots.
//!
//! Run: `cargo bench --bench stages`.
#![allow(missing_docs)]

use std::hint::black_box;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};
use std::path::Path;
use std::time::SystemTime;

use arc::codegen::spec::Spec;
use arc::core::filter::a0_mul;
use arc::core::law::Law;
use arc::core::limits::{MAX_N, MAX_P, MAX_RHO};
use arc::core::stage::{First, Regressor, StageInput};
use arc::core::{Basis, Design, Dual, Scalar};
use criterion::Criterion;
use nalgebra::{Const, SVector, U1};
use num_dual::{Derivative, DualNum, DualSVec64, DualVec};

mod support;

#[allow(dead_code)]
#[path = "../tests/it/motor_closed_form.rs"]
mod motor_closed_form;

/// The motor's dual directions: 2 + 6 uncertain parameters.
const K: usize = 8;

/// num-dual's number `T` as our [`Scalar`]: every operation forwards to num-dual.
#[derive(Clone, Copy, Debug)]
struct Nd<T>(T);

macro_rules! forward_binary {
    ($($tr:ident $f:ident $atr:ident $af:ident),*) => {$(
        impl<T: DualNum<f64> + Copy> $tr for Nd<T> {
            type Output = Self;
            #[inline]
            fn $f(self, rhs: Self) -> Self {
                Nd($tr::$f(self.0, rhs.0))
            }
        }
        impl<T: DualNum<f64> + Copy> $atr for Nd<T> {
            #[inline]
            fn $af(&mut self, rhs: Self) {
                $atr::$af(&mut self.0, rhs.0)
            }
        }
    )*};
}
forward_binary!(Add add AddAssign add_assign, Sub sub SubAssign sub_assign, Mul mul MulAssign mul_assign);

impl<T: DualNum<f64> + Copy> Div for Nd<T> {
    type Output = Self;
    #[inline]
    fn div(self, rhs: Self) -> Self {
        Nd(self.0 / rhs.0)
    }
}

impl<T: DualNum<f64> + Copy> Neg for Nd<T> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Nd(-self.0)
    }
}

impl<T: DualNum<f64> + Copy> Scalar for Nd<T> {
    type Real = f64;
    #[inline]
    fn from_real(r: f64) -> Self {
        Nd(T::from(r))
    }
    #[inline]
    fn scale_real(self, r: f64) -> Self {
        Nd(self.0 * r)
    }
    #[inline]
    fn from_f64(v: f64) -> Self {
        Nd(T::from(v))
    }
    #[inline]
    fn scale(self, c: f64) -> Self {
        Nd(self.0 * c)
    }
    #[inline]
    fn add_f64(self, c: f64) -> Self {
        Nd(self.0 + c)
    }
    #[inline]
    fn sin(self) -> Self {
        Nd(self.0.sin())
    }
    #[inline]
    fn cos(self) -> Self {
        Nd(self.0.cos())
    }
    #[inline]
    fn tan(self) -> Self {
        Nd(self.0.tan())
    }
    #[inline]
    fn exp(self) -> Self {
        Nd(self.0.exp())
    }
    #[inline]
    fn ln(self) -> Self {
        Nd(self.0.ln())
    }
    #[inline]
    fn sqrt(self) -> Self {
        Nd(self.0.sqrt())
    }
    #[inline]
    fn tanh(self) -> Self {
        Nd(self.0.tanh())
    }
    #[inline]
    fn atan(self) -> Self {
        Nd(self.0.atan())
    }
    #[inline]
    fn powi(self, k: i32) -> Self {
        Nd(DualNum::powi(&self.0, k))
    }
}

/// A dual number over `S` built from its value and some derivative slots.
trait Lift<S>: Scalar {
    fn lift(re: S, eps: &[(usize, S)]) -> Self;
}

impl<S: Scalar, const N: usize> Lift<S> for Dual<S, N> {
    fn lift(re: S, eps: &[(usize, S)]) -> Self {
        let mut d = Dual::constant(re);
        for &(k, v) in eps {
            d.eps[k] = v;
        }
        d
    }
}

/// Set slots as `Some`, no slot as `None` (how num-dual builds constants).
fn nd_eps<T: DualNum<f64> + Copy, const N: usize>(
    eps: &[(usize, T)],
) -> Derivative<T, f64, Const<N>, U1> {
    if eps.is_empty() {
        return Derivative::none();
    }
    let mut v = SVector::<T, N>::from_element(T::zero());
    for &(k, x) in eps {
        v[k] = x;
    }
    Derivative::some(v)
}

impl<const N: usize> Lift<f64> for Nd<DualSVec64<N>> {
    fn lift(re: f64, eps: &[(usize, f64)]) -> Self {
        Nd(DualVec::new(re, nd_eps(eps)))
    }
}

impl<T: DualNum<f64> + Copy, const N: usize> Lift<Nd<T>> for Nd<DualVec<T, f64, Const<N>>> {
    fn lift(re: Nd<T>, eps: &[(usize, Nd<T>)]) -> Self {
        let eps: Vec<(usize, T)> = eps.iter().map(|&(k, v)| (k, v.0)).collect();
        Nd(DualVec::new(re.0, nd_eps(&eps)))
    }
}

/// `x` lifted to duals as the recursion seeds it for stage i − 1
/// (`arc_core::stage::next::differentiate`): ∂/∂y in slot 0, ∂/∂θ̂_r for the
/// uncertain r in slots 1..=q, the calculable vector field f(x) in slot q + 1.
fn seed<S: Scalar, D: Lift<S>, B: Basis>(
    d: &Design,
    basis: &B,
    x: &StageInput<S>,
) -> StageInput<D> {
    let (n, p, rho) = (d.n(), d.p(), d.rho());
    let fslot = d.uncertain().len() + 1;
    let reg = Regressor::new(d, x);
    let mut xd = StageInput::<D>::zeros();
    xd.t = D::lift(x.t, &[(fslot, S::one())]);
    let y_dot = reg.y_dot_hat(d, &x.theta);
    xd.y = D::lift(x.y, &[(0, S::one()), (fslot, y_dot)]);
    let mut tan = [S::zero(); MAX_N];
    a0_mul(d.k(), &x.eta[..n], &mut tan[..n]);
    tan[n - 1] += x.y;
    for i in 0..n {
        xd.eta[i] = D::lift(x.eta[i], &[(fslot, tan[i])]);
    }
    a0_mul(d.k(), &x.lambda[..n], &mut tan[..n]);
    for i in 0..n {
        xd.lambda[i] = D::lift(x.lambda[i], &[(fslot, tan[i])]);
    }
    let mut q = [S::zero(); MAX_P];
    basis.eval(x.y, x.t, &arc::core::basis_reference(&x.yr), &mut q[..p]);
    for j in 0..p {
        let psi = &x.psi[j * n..(j + 1) * n];
        a0_mul(d.k(), psi, &mut tan[..n]);
        for i in 0..n {
            let f = tan[i] + q[j].scale(d.d_vector()[i]);
            xd.psi[j * n + i] = D::lift(psi[i], &[(fslot, f)]);
        }
    }
    for j in 0..d.dim_theta() {
        xd.theta[j] = D::lift(x.theta[j], &[]);
    }
    for (slot, &r) in d.uncertain().iter().enumerate() {
        xd.theta[r] = D::lift(x.theta[r], &[(1 + slot, S::one())]);
    }
    for k in 0..=rho.min(MAX_RHO) {
        xd.yr[k] = if k < rho {
            D::lift(x.yr[k], &[(fslot, x.yr[k + 1])])
        } else {
            D::lift(x.yr[k], &[])
        };
    }
    xd
}

/// Every value and derivative of a (nested) dual number, flattened.
trait Flat {
    fn flat(&self, out: &mut Vec<f64>);
}

impl Flat for f64 {
    fn flat(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
}

impl<T: Flat, const N: usize> Flat for Dual<T, N> {
    fn flat(&self, out: &mut Vec<f64>) {
        self.re.flat(out);
        for e in &self.eps {
            e.flat(out);
        }
    }
}

impl<T: Flat + DualNum<f64> + Copy, const N: usize> Flat for DualVec<T, f64, Const<N>> {
    fn flat(&self, out: &mut Vec<f64>) {
        self.re.flat(out);
        for e in self.eps.unwrap_generic(Const::<N>, U1).iter() {
            e.flat(out);
        }
    }
}

impl<T: Flat> Flat for Nd<T> {
    fn flat(&self, out: &mut Vec<f64>) {
        self.0.flat(out);
    }
}

fn flat<T: Flat>(x: &T) -> Vec<f64> {
    let mut v = Vec::new();
    x.flat(&mut v);
    v
}

/// Both dual types agree on α_1 and every derivative of it.
fn assert_same(ours: &[f64], theirs: &[f64], what: &str) {
    assert_eq!(ours.len(), theirs.len(), "{what}: lengths");
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= 1e-9 * (1.0 + a.abs().max(b.abs())),
            "{what}: entry {i}: {a} vs {b}"
        );
    }
}

type NdK = Nd<DualSVec64<K>>;
type NdKK = Nd<DualVec<DualSVec64<K>, f64, Const<K>>>;

const ROWS: [&str; 6] = [
    "stage1/f64",
    "stage1/arc/K8",
    "stage1/num-dual/K8",
    "stage1/arc/K8x8",
    "stage1/num-dual/K8x8",
    "stage2/f64",
];

fn stages(c: &mut Criterion) {
    let spec = Spec::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/specs/motor.toml"),
    )
    .expect("examples/specs/motor.toml");
    let (d, basis) = (&spec.design, &spec.basis);
    assert_eq!(d.uncertain().len() + 2, K, "the motor's direction count");
    let s = motor_closed_form::random_motor_state(7);
    let mut x0 = StageInput::<f64>::zeros();
    (x0.t, x0.y) = (s.t, s.y);
    x0.eta[..2].copy_from_slice(&s.eta);
    x0.lambda[..2].copy_from_slice(&s.lambda);
    for j in 0..4 {
        x0.psi[2 * j..2 * j + 2].copy_from_slice(&s.psi[j]);
    }
    x0.theta[..7].copy_from_slice(&s.theta_hat);
    x0.yr[..3].copy_from_slice(&s.yr);

    let x1: StageInput<Dual<f64, K>> = seed(d, basis, &x0);
    let x2: StageInput<Dual<Dual<f64, K>, K>> = seed(d, basis, &x1);
    let n1: StageInput<NdK> = seed(d, basis, &x0);
    let n2: StageInput<NdKK> = seed(d, basis, &n1);
    assert_same(
        &flat(&First::eval(d, d.tuning(), &x1).alpha),
        &flat(&First::eval(d, d.tuning(), &n1).alpha),
        "K8",
    );
    assert_same(
        &flat(&First::eval(d, d.tuning(), &x2).alpha),
        &flat(&First::eval(d, d.tuning(), &n2).alpha),
        "K8x8",
    );

    let since = SystemTime::now();
    let mut group = c.benchmark_group("stages");
    group.bench_function("stage1/f64", |b| {
        b.iter(|| {
            let o = First::eval(d, d.tuning(), black_box(&x0));
            black_box((o.alpha, o.z))
        })
    });
    group.bench_function("stage1/arc/K8", |b| {
        b.iter(|| {
            let o = First::eval(d, d.tuning(), black_box(&x1));
            black_box((o.alpha, o.z))
        })
    });
    group.bench_function("stage1/num-dual/K8", |b| {
        b.iter(|| {
            let o = First::eval(d, d.tuning(), black_box(&n1));
            black_box((o.alpha, o.z))
        })
    });
    group.bench_function("stage1/arc/K8x8", |b| {
        b.iter(|| {
            let o = First::eval(d, d.tuning(), black_box(&x2));
            black_box((o.alpha, o.z))
        })
    });
    group.bench_function("stage1/num-dual/K8x8", |b| {
        b.iter(|| {
            let o = First::eval(d, d.tuning(), black_box(&n2));
            black_box((o.alpha, o.z))
        })
    });
    let law = Law::new(d, basis).expect("the motor's law");
    group.bench_function("stage2/f64", |b| {
        b.iter(|| {
            let o = law.stage(2, black_box(&x0));
            black_box((o.alpha, o.z))
        })
    });
    group.finish();
    support::print_table(
        "stages",
        &ROWS,
        &[
            ("stage1/arc/K8", "stage1/num-dual/K8", None),
            ("stage1/arc/K8x8", "stage1/num-dual/K8x8", None),
            ("stage1/arc/K8", "stage1/f64", None),
            ("stage1/arc/K8x8", "stage1/arc/K8", None),
        ],
        since,
    );
}

fn main() {
    let mut c = support::config();
    stages(&mut c);
    c.final_summary();
}
