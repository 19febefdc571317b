//! The recursion on the graph (feature `alloc`): stage `i` built on the
//! tangents of stage `i − 1`'s nodes.
//!
//! Stage 1 is recorded on [`Sym`] as it is. For `i ≥ 2`, the derivatives of
//! `α_(i−1)` come from forward-mode tangents of width `W = 2 + #uncertain`
//! pushed through the recorded nodes ([`Tangents`]): slot 0 is `∂/∂y`,
//! slots `1..=q` are `∂/∂θ̂_r` for the uncertain `r` in θ order, slot `q + 1`
//! is the calculable vector field `f(x)` ([`calculable_field`]). The seeds
//! are those of the stage input:
//!
//! | input | `∂/∂y` | `∂/∂θ̂_r` | `f` |
//! |---|---|---|---|
//! | `y` | 1 | 0 | `ŷ̇ = ξ_n,2 + θ̂ᵀω` |
//! | `θ̂_r`, uncertain | 0 | 1 in its own slot | 0 |
//! | `t`, `η`, `λ`, `ψ`, `y_r^(k)` | 0 | 0 | the component of `f(x)` |
//! | known `θ̂_j`, gains | 0 | 0 | 0 |
//!
//! so the tangent of `α_(i−1)` is `(∂α_(i−1)/∂y, ∂α_(i−1)/∂θ̂, α̇_(i−1)c)`.
//! Stage `i`'s algebra ([`Next::eval`]) runs on those nodes, and stage
//! `i + 1` differentiates its `α_i` with the same [`Tangents`]: the
//! tangents every earlier stage formed are reused, and the tangent of a
//! tangent (a second derivative) is formed once, where it is first needed.
//! The work therefore grows with the graph, not with a nesting of types.

use alloc::vec;

use super::{calculable_field, Derivatives, First, Next, StageInput, StageOut};
use crate::graph::{Graph, Sym, Tangents};
use crate::limits::{MAX_RHO, MAX_THETA};
use crate::{Design, Scalar, Tuning};

/// The recursion's nodes: every stage's outputs and the derivatives of every
/// `α_i` a later stage used.
#[derive(Clone, Copy, Debug)]
pub struct Recorded<'g> {
    /// Stage `i`'s outputs at `stages[i − 1]` (`i = 1..ρ`).
    pub stages: [StageOut<Sym<'g>>; MAX_RHO],
    /// The derivatives of `α_i` at `jets[i − 1]` (`i = 1..ρ − 1`; `z_prev`
    /// is `z_i`).
    pub jets: [Derivatives<Sym<'g>>; MAX_RHO],
    /// The graph's size after stage `i` at `nodes_after[i − 1]`.
    pub nodes_after: [usize; MAX_RHO],
}

/// Record the recursion of `design` with `tuning` at the symbolic stage
/// input `x` (its entries nodes of `graph`), with `q = q(y, t)` recorded
/// there (p entries).
pub fn record<'g>(
    graph: &'g Graph,
    design: &Design,
    tuning: &Tuning<Sym<'g>>,
    x: &StageInput<Sym<'g>>,
    q: &[Sym<'g>],
) -> Recorded<'g> {
    let (n, p, rho) = (design.n, design.p, design.rho());
    let uncertain = design.uncertain();
    let width = 2 + uncertain.len();
    let fslot = width - 1;
    let zero = Sym::Const(0.0);
    // ∂/∂y and the ∂/∂θ̂_r are partial derivatives in the input coordinates:
    // they commute (see `crate::graph::tangent`); the vector field does not.
    let mut tangents = Tangents::new(graph, width, width - 1);
    let f = calculable_field(design, x, q);
    let mut seed = vec![zero; width];
    let mut put = |tangents: &mut Tangents<'g>, s: Sym<'g>, slot: Option<usize>, fs: Sym<'g>| {
        seed.fill(zero);
        if let Some(k) = slot {
            seed[k] = Sym::one();
        }
        seed[fslot] = fs;
        tangents.seed(s, &seed);
    };
    put(&mut tangents, x.t, None, f.t);
    put(&mut tangents, x.y, Some(0), f.y);
    for i in 0..n {
        put(&mut tangents, x.eta[i], None, f.eta[i]);
        put(&mut tangents, x.lambda[i], None, f.lambda[i]);
    }
    for i in 0..p * n {
        put(&mut tangents, x.psi[i], None, f.psi[i]);
    }
    for (slot, &r) in uncertain.iter().enumerate() {
        put(&mut tangents, x.theta[r], Some(1 + slot), zero);
    }
    for k in 0..=rho.min(MAX_RHO) {
        put(&mut tangents, x.yr[k], None, f.yr[k]);
    }

    let none = Derivatives {
        alpha: zero,
        z_prev: zero,
        d_y: zero,
        d_theta: [zero; MAX_THETA],
        dot_c: zero,
    };
    let first = First::eval(design, tuning, x);
    let mut rec = Recorded {
        stages: [first; MAX_RHO],
        jets: [none; MAX_RHO],
        nodes_after: [0; MAX_RHO],
    };
    rec.nodes_after[0] = graph.len();
    let mut tangent = vec![zero; width];
    for i in 2..=rho {
        let prev = rec.stages[i - 2];
        tangents.tangent(prev.alpha, &mut tangent);
        let mut d_theta = [zero; MAX_THETA];
        for (slot, &r) in uncertain.iter().enumerate() {
            d_theta[r] = tangent[1 + slot];
        }
        let der = Derivatives {
            alpha: prev.alpha,
            z_prev: prev.z,
            d_y: tangent[0],
            d_theta,
            dot_c: tangent[fslot],
        };
        rec.jets[i - 2] = der;
        rec.stages[i - 1] = Next::eval(design, tuning, i, x, &der);
        rec.nodes_after[i - 1] = graph.len();
    }
    rec
}
