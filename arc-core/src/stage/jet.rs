//! One stage, or one stage's derivatives, at one point (feature `alloc`):
//! conveniences that build the design's [`Law`] for a single call.
//!
//! Building a law traces and lowers it (milliseconds for ρ ≤ 3, up to a
//! second for the largest designs). With feature `std` the last few laws
//! built here are kept per thread, keyed by the design and by the basis as
//! a recorded program (so two bases computing the same expressions share a
//! law): a caller that evaluates many points of one design pays the trace
//! once. Without `std` every call builds its law. To control this, build a
//! [`Law`] once and call [`Law::stage`] / [`Law::jet`] (on `f64`), or
//! evaluate its [`Law::tape`] on another scalar with
//! [`crate::graph::Tape::eval_on`].

use alloc::rc::Rc;
use alloc::vec;

use super::{Jet, StageInput, StageOut};
use crate::graph::trace::Layout;
use crate::law::Law;
use crate::limits::MAX_THETA;
use crate::{Basis, Design, Scalar};

/// Build the law, or panic with the reason (these conveniences have no
/// error channel; [`Law::new`] has).
fn build<B: Basis>(design: &Design, basis: &B) -> Law {
    match Law::new(design, basis) {
        Ok(law) => law,
        Err(e) => panic!("the law of this design cannot be built: {e}"),
    }
}

/// Laws kept per thread (module docs).
#[cfg(feature = "std")]
const KEPT: usize = 4;

#[cfg(feature = "std")]
std::thread_local! {
    /// The most recently used first.
    static LAWS: core::cell::RefCell<alloc::vec::Vec<(Design, crate::graph::Program, Rc<Law>)>> =
        const { core::cell::RefCell::new(alloc::vec::Vec::new()) };
}

/// The law of `design` with `basis` (module docs).
#[cfg(feature = "std")]
fn law<B: Basis>(design: &Design, basis: &B) -> Rc<Law> {
    let Ok(key) = crate::graph::ProgramBasis::trace(basis) else {
        // A basis with a non-finite constant output: no key, no cache.
        return Rc::new(build(design, basis));
    };
    let key = key.program().clone();
    LAWS.with(|laws| {
        let mut laws = laws.borrow_mut();
        if let Some(k) = laws.iter().position(|(d, p, _)| d == design && *p == key) {
            let hit = laws.remove(k);
            let law = Rc::clone(&hit.2);
            laws.insert(0, hit);
            return law;
        }
        let law = Rc::new(build(design, basis));
        laws.insert(0, (*design, key, Rc::clone(&law)));
        laws.truncate(KEPT);
        law
    })
}

/// The law of `design` with `basis` (module docs).
#[cfg(not(feature = "std"))]
fn law<B: Basis>(design: &Design, basis: &B) -> Rc<Law> {
    Rc::new(build(design, basis))
}

/// Evaluate stage `i` (1 ≤ i ≤ ρ) of `design` at `x` with the design's own
/// tuning, on any scalar over `f64` (dual numbers give the derivatives of
/// `α_i`, `z_i`, `k_is` and `φ_i` along `x`'s seeds).
///
/// # Panics
/// If `i` is 0 or above ρ (a programmer error), if `basis` has not `p`
/// functions, or if the law is beyond [`crate::limits::MAX_GRAPH_NODES`].
pub fn eval_stage<S: Scalar<Real = f64>, B: Basis>(
    design: &Design,
    basis: &B,
    i: usize,
    x: &StageInput<S>,
) -> StageOut<S> {
    assert!(i >= 1 && i <= design.rho(), "stage {i} outside 1..=ρ");
    let law = law(design, basis);
    let tape = law.tape();
    let l = Layout::of(design);
    let (n, p, dim, rho) = (l.n, l.p, l.dim, l.rho);
    let mut input = vec![S::zero(); tape.inputs()];
    input[0] = x.t;
    input[1] = x.y;
    input[l.eta()..l.eta() + n].copy_from_slice(&x.eta[..n]);
    input[l.lambda()..l.lambda() + n].copy_from_slice(&x.lambda[..n]);
    input[l.psi()..l.psi() + p * n].copy_from_slice(&x.psi[..p * n]);
    input[l.theta()..l.theta() + dim].copy_from_slice(&x.theta[..dim]);
    input[l.yr()..=l.yr() + rho].copy_from_slice(&x.yr[..=rho]);
    let mut regs = vec![S::zero(); tape.register_count()];
    let mut out = vec![S::zero(); tape.output_count()];
    tape.eval_on(&input, &mut regs, &mut out);
    let (at_phi, at_k_s) = (law.at_phi(i), law.at_k_s());
    let mut phi = [S::zero(); MAX_THETA];
    phi[..dim].copy_from_slice(&out[at_phi..at_phi + dim]);
    StageOut {
        alpha: out[rho + i],
        z: out[i],
        k_s: out[at_k_s + i - 1],
        phi,
    }
}

/// `α_i` with `∂α_i/∂y`, `∂α_i/∂θ̂` and `α̇_ic` at `x`, for `1 ≤ i < ρ` (the
/// virtual controls whose derivatives the law uses).
///
/// # Panics
/// If `i` is 0 or not below ρ, and as [`eval_stage`].
pub fn stage_jet<B: Basis>(design: &Design, basis: &B, i: usize, x: &StageInput<f64>) -> Jet {
    assert!(i >= 1 && i < design.rho(), "jet of stage {i} outside 1..ρ");
    law(design, basis).jet(i, x)
}
