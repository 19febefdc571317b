//! Tracing the law: the runtime's generic recursion run on [`Sym`].
//!
//! [`trace_law`] builds a [`StageInput`] whose entries are graph inputs in the
//! flat order of [`Layout`] and runs [`arc_core::law::algebraic`] on it — the
//! same code the runtime controller runs on `f64` — then schedules `u`, `z`,
//! `α` and `τ`. The basis `q(y, t)` (needed by the ψ filters of the sampled
//! loop) is traced on its own. The projection and the filter advance are not
//! traced: they compare and loop over fixed matrices, and the emitters write
//! them out directly (the same formulas as `arc_core::theta` and
//! `arc_core::filter::Zoh`).

use std::time::Instant;

use arc_core::law::algebraic;
use arc_core::stage::StageInput;
use arc_core::{Basis, Design};

use crate::{Graph, Program, ProgramBasis, Sym};

/// Dimensions and the flat layouts of the generated `eval`:
///
/// `in  = [t, y, η (n), λ (n), ψ (p rows of n), θ̂ (dim θ), y_r … y_r^(ρ)]`,
/// `out = [u, z (ρ), α (ρ), τ (dim θ), θ̂' (dim θ)]` — the `arc eval` fields in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// deg A.
    pub n: usize,
    /// Number of basis functions.
    pub p: usize,
    /// dim θ.
    pub dim: usize,
    /// Relative degree.
    pub rho: usize,
}

impl Layout {
    /// The layout of `design`.
    pub fn of(design: &Design) -> Self {
        Self {
            n: design.n(),
            p: design.p(),
            dim: design.dim_theta(),
            rho: design.rho(),
        }
    }
    /// Offset of η in `in`.
    pub fn eta(&self) -> usize {
        2
    }
    /// Offset of λ in `in`.
    pub fn lambda(&self) -> usize {
        2 + self.n
    }
    /// Offset of ψ in `in`.
    pub fn psi(&self) -> usize {
        2 + 2 * self.n
    }
    /// Offset of θ̂ in `in`.
    pub fn theta(&self) -> usize {
        2 + 2 * self.n + self.p * self.n
    }
    /// Offset of `y_r` in `in`.
    pub fn yr(&self) -> usize {
        self.theta() + self.dim
    }
    /// Length of `in`.
    pub fn in_len(&self) -> usize {
        self.yr() + self.rho + 1
    }
    /// Offset of τ in `out` (`u` at 0, z at 1, α at `1 + ρ`).
    pub fn tau(&self) -> usize {
        1 + 2 * self.rho
    }
    /// Offset of θ̂' in `out`.
    pub fn theta_dot(&self) -> usize {
        self.tau() + self.dim
    }
    /// Length of `out`.
    pub fn out_len(&self) -> usize {
        self.theta_dot() + self.dim
    }
}

/// Sizes and timings of one trace (the scaling report's columns).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceStats {
    /// Operations the recursion asked for (a tree without sharing or folding
    /// would have had this many nodes, up to folded constants).
    pub requested: usize,
    /// Nodes after hash-consing and folding.
    pub interned: usize,
    /// Instructions after dropping dead nodes.
    pub live: usize,
    /// Wall time of trace + schedule (s).
    pub seconds: f64,
}

/// The traced law and basis of one design.
#[derive(Clone, Debug)]
pub struct TracedLaw {
    /// Dimensions and layouts.
    pub layout: Layout,
    /// `in → [u, z (ρ), α (ρ), τ (dim θ)]` (θ̂' is the projection of Γτ, emitted
    /// separately).
    pub law: Program,
    /// `[t, y] → q (p)` (the basis as traced by [`ProgramBasis::trace`]).
    pub basis: Program,
    /// Sizes and timing.
    pub stats: TraceStats,
}

/// Stack for the trace thread: nested duals of symbols are twice the size of
/// nested duals of `f64` (see `arc_core::stage`'s stack table).
const TRACE_STACK: usize = 64 << 20;

/// Trace `design`'s law with `basis` (run on a thread with a large stack).
/// Errors if the basis has not `p` functions or the law contains a
/// non-finite constant.
pub fn trace_law(design: &Design, basis: &ProgramBasis) -> Result<TracedLaw, String> {
    if basis.len() != design.p() {
        return Err(format!(
            "the basis has {} functions, the design's p is {}",
            basis.len(),
            design.p()
        ));
    }
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .stack_size(TRACE_STACK)
            .spawn_scoped(s, || trace_on_this_thread(design, basis))
            .map_err(|e| format!("cannot start the trace thread: {e}"))?
            .join()
            .map_err(|_| "the trace thread panicked".to_string())?
    })
}

fn trace_on_this_thread(design: &Design, basis: &ProgramBasis) -> Result<TracedLaw, String> {
    let start = Instant::now();
    let layout = Layout::of(design);
    let (n, p, dim, rho) = (layout.n, layout.p, layout.dim, layout.rho);
    let g = Graph::new();
    let mut x = StageInput::<Sym<'_>>::zeros();
    x.t = g.input(0);
    x.y = g.input(1);
    for i in 0..n {
        x.eta[i] = g.input(layout.eta() + i);
        x.lambda[i] = g.input(layout.lambda() + i);
    }
    for i in 0..p * n {
        x.psi[i] = g.input(layout.psi() + i);
    }
    for j in 0..dim {
        x.theta[j] = g.input(layout.theta() + j);
    }
    for k in 0..=rho {
        x.yr[k] = g.input(layout.yr() + k);
    }
    let a = algebraic(design, basis, &x);
    let mut outputs = vec![a.u];
    outputs.extend_from_slice(&a.z[..rho]);
    outputs.extend_from_slice(&a.alpha[..rho]);
    outputs.extend_from_slice(&a.tau[..dim]);
    let law = g.schedule(layout.in_len(), &outputs)?;

    let basis_program = basis.program().clone();

    let stats = TraceStats {
        requested: g.requested(),
        interned: g.len(),
        live: law.len(),
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok(TracedLaw {
        layout,
        law,
        basis: basis_program,
        stats,
    })
}
