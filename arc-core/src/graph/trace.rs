//! Tracing the law: the stage algebra recorded on [`Sym`], its derivatives
//! by tangents on the graph ([`crate::stage::record`]).
//!
//! [`trace_law`] builds a [`StageInput`] whose entries are graph inputs in the
//! flat order of [`Layout`], records the recursion and the law's assembly
//! ([`crate::law::assemble`]) — the code the runtime controller's tape is
//! lowered from — and schedules `u`, `z`, `α` and `τ`. The basis `q(y, t)`
//! (needed by the ψ filters of the sampled loop) is traced on its own. The
//! projection and the filter advance are not traced: they compare and loop
//! over fixed matrices, and the emitters write them out directly (the same
//! formulas as `crate::theta` and `crate::filter::Zoh`).

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

use super::{Graph, Program, ProgramBasis, Sym};
use crate::law::{assemble, Algebraic};
use crate::limits::{MAX_GRAPH_NODES, MAX_P, MAX_RHO};
use crate::stage::{record, Recorded, StageInput};
use crate::{Basis, Design, Tuning};

pub use super::layout::{GainLayout, Layout, TuningInputs};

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
    /// Wall time of trace + schedule (s; 0 without feature `std`).
    pub seconds: f64,
    /// The graph's size after stage `i` at `stage_nodes[i − 1]` (the
    /// recursion's part: stage `i` and the tangents it needed).
    pub stage_nodes: [usize; MAX_RHO],
}

/// The traced law and basis of one design.
#[derive(Clone, Debug)]
pub struct TracedLaw {
    /// Dimensions and layouts.
    pub layout: Layout,
    /// `in (++ gains) → [u, z (ρ), α (ρ), τ (dim θ), q (p)]`: θ̂' is the
    /// projection of Γτ, emitted separately; `q(y, t)` (from output
    /// [`Layout::q_out`] on) is the ψ filters' input, shared with the law.
    pub law: Program,
    /// The layout of the gains after `in`, when they are runtime inputs.
    pub gains: Option<GainLayout>,
    /// `[t, y, y_r, ẏ_r, ÿ_r] → q (p)` (the basis as recorded in the [`ProgramBasis`] given).
    pub basis: Program,
    /// Sizes and timing.
    pub stats: TraceStats,
}

/// Trace `design`'s law with `basis`, its tuning baked in (see [`trace_law_with`]).
pub fn trace_law(design: &Design, basis: &ProgramBasis) -> Result<TracedLaw, String> {
    trace_law_with(design, basis, TuningInputs::Baked)
}

/// Trace `design`'s law with `basis` and the tuning as `tuning` says. Errors
/// if the basis has not `p` functions, the law contains a non-finite
/// constant, or the graph would exceed [`MAX_GRAPH_NODES`].
pub fn trace_law_with(
    design: &Design,
    basis: &ProgramBasis,
    tuning: TuningInputs,
) -> Result<TracedLaw, String> {
    if basis.len() != design.p() {
        return Err(format!(
            "the basis has {} functions, the design's p is {}",
            basis.len(),
            design.p()
        ));
    }
    let clock = Clock::start();
    let layout = Layout::of(design);
    let (rho, dim, p) = (layout.rho, layout.dim, layout.p);
    let g = Graph::with_limit(MAX_GRAPH_NODES);
    let law = record_law(&g, design, basis, tuning);
    let mut outputs = Vec::with_capacity(layout.q_out() + p);
    outputs.push(law.alg.u);
    outputs.extend_from_slice(&law.alg.z[..rho]);
    outputs.extend_from_slice(&law.alg.alpha[..rho]);
    outputs.extend_from_slice(&law.alg.tau[..dim]);
    // q(y, t) once more: the law's own nodes, so the sampled loop's ψ input
    // costs nothing beyond the law.
    outputs.extend_from_slice(&law.q[..p]);
    too_large(&g)?;
    let program = g.schedule(law.inputs, &outputs)?;
    let stats = law.stats(&g, program.len(), &clock);
    Ok(TracedLaw {
        layout,
        law: program,
        gains: law.gains,
        basis: basis.program().clone(),
        stats,
    })
}

/// `Err` when `g` hit its node limit.
pub(crate) fn too_large(g: &Graph) -> Result<(), String> {
    if g.overflowed() {
        return Err(format!(
            "the law needs more than {MAX_GRAPH_NODES} graph nodes (the capacity of this build); make some parameters known (θ_min = θ_max) or lower the relative degree"
        ));
    }
    Ok(())
}

/// The law of one design as nodes of a graph.
pub(crate) struct LawNodes<'g> {
    /// The law's branch-free outputs.
    pub alg: Algebraic<Sym<'g>>,
    /// The recursion (stages and the derivatives of their α).
    pub rec: Recorded<'g>,
    /// `q(y, t)` (p entries).
    pub q: [Sym<'g>; MAX_P],
    /// The number of input slots (state, then gains when they are inputs).
    pub inputs: usize,
    /// The gains' layout when they are inputs.
    pub gains: Option<GainLayout>,
}

impl LawNodes<'_> {
    /// The trace's statistics, `live` instructions scheduled.
    pub(crate) fn stats(&self, g: &Graph, live: usize, clock: &Clock) -> TraceStats {
        TraceStats {
            requested: g.requested(),
            interned: g.len(),
            live,
            seconds: clock.seconds(),
            stage_nodes: self.rec.nodes_after,
        }
    }
}

/// Record `design`'s law with `basis` on `g`: the stage input as the inputs
/// of [`Layout`], the gains as constants or as inputs after it.
pub(crate) fn record_law<'g, B: Basis + ?Sized>(
    g: &'g Graph,
    design: &Design,
    basis: &B,
    mode: TuningInputs,
) -> LawNodes<'g> {
    let layout = Layout::of(design);
    let (n, p, dim, rho) = (layout.n, layout.p, layout.dim, layout.rho);
    let mut x = StageInput::<Sym<'g>>::zeros();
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
    let gain_layout = GainLayout { rho, dim };
    let (gains, inputs) = match mode {
        TuningInputs::Baked => (design.gains().map(Sym::Const), layout.in_len()),
        TuningInputs::Runtime => (
            gain_layout.symbolic(|k| g.input(layout.in_len() + k)),
            layout.in_len() + gain_layout.len(),
        ),
    };
    let tuning = Tuning::from_gains(design, &gains);
    let mut q = [Sym::Const(0.0); MAX_P];
    basis.eval(x.y, x.t, &crate::basis_reference(&x.yr), &mut q[..p]);
    let rec = record(g, design, &tuning, &x, &q[..p]);
    let alg = assemble(design, &x, &rec.stages[..rho]);
    LawNodes {
        alg,
        rec,
        q,
        inputs,
        gains: (mode == TuningInputs::Runtime).then_some(gain_layout),
    }
}

/// Wall time since the start of a trace (with feature `std`).
pub(crate) struct Clock {
    #[cfg(feature = "std")]
    start: std::time::Instant,
}

impl Clock {
    pub(crate) fn start() -> Self {
        Clock {
            #[cfg(feature = "std")]
            start: std::time::Instant::now(),
        }
    }
    pub(crate) fn seconds(&self) -> f64 {
        #[cfg(feature = "std")]
        return self.start.elapsed().as_secs_f64();
        #[cfg(not(feature = "std"))]
        0.0
    }
}
