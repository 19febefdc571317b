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

use arc_core::law::algebraic_with;
use arc_core::limits::{MAX_RHO, MAX_THETA};
use arc_core::stage::StageInput;
use arc_core::{Basis, Design, Gains, Tuning};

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
    /// Index of `q_1` among the traced program's outputs (which stop after τ
    /// and continue with `q`, not θ̂': see [`TracedLaw::law`]).
    pub fn q_out(&self) -> usize {
        self.theta_dot()
    }
}

/// Whether the traced law has its tuning baked in or reads it at run time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TuningInputs {
    /// The design's gains and bounds are constants of the program (folded).
    Baked,
    /// They are inputs after the state: `program.inputs = in_len + gains_len`,
    /// laid out by [`GainLayout`].
    Runtime,
}

/// The flat layout of runtime gains (after the state inputs):
/// `[g (ρ), ε1 (ρ), ε2 (ρ), C_φ (ρ rows of dim θ), C_θ (ρ rows of dim θ),
/// Γ (dim θ), θ_min (dim θ), θ_max (dim θ), δ̄, θ̇_M (dim θ)]` — the spec's
/// fields, step by step (δ̄ and θ̇_M are read by the bounded robust terms only,
/// C_φ and C_θ by the canonical ones).
/// Entries the structure never reads (known parameters, step 1's C_θ) are
/// slots all the same, so the layout depends on ρ and dim θ only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GainLayout {
    /// Relative degree.
    pub rho: usize,
    /// dim θ.
    pub dim: usize,
}

impl GainLayout {
    /// Offset of `g_i` (`i` 1-based).
    pub fn g(&self, i: usize) -> usize {
        i - 1
    }
    /// Offset of `ε_i1`.
    pub fn eps1(&self, i: usize) -> usize {
        self.rho + i - 1
    }
    /// Offset of `ε_i2`.
    pub fn eps2(&self, i: usize) -> usize {
        2 * self.rho + i - 1
    }
    /// Offset of `C_φi,j`.
    pub fn c_phi(&self, i: usize, j: usize) -> usize {
        3 * self.rho + (i - 1) * self.dim + j
    }
    /// Offset of `C_θi,j`.
    pub fn c_theta(&self, i: usize, j: usize) -> usize {
        3 * self.rho + (self.rho + i - 1) * self.dim + j
    }
    /// Offset of `Γ_j`.
    pub fn gamma(&self, j: usize) -> usize {
        3 * self.rho + 2 * self.rho * self.dim + j
    }
    /// Offset of `θ_min,j`.
    pub fn theta_min(&self, j: usize) -> usize {
        self.gamma(self.dim) + j
    }
    /// Offset of `θ_max,j`.
    pub fn theta_max(&self, j: usize) -> usize {
        self.gamma(2 * self.dim) + j
    }
    /// Offset of `δ̄`.
    pub fn delta_bar(&self) -> usize {
        self.gamma(3 * self.dim)
    }
    /// Offset of `θ̇_M,j`.
    pub fn rate_max(&self, j: usize) -> usize {
        self.delta_bar() + 1 + j
    }
    /// Number of gain slots.
    pub fn len(&self) -> usize {
        self.rate_max(self.dim)
    }
    /// Whether there is none (never: ρ ≥ 1).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// `gains` flattened in this layout (the design's own: [`Design::gains`]).
    pub fn flatten(&self, gains: &Gains<f64>) -> Vec<f64> {
        let mut v = vec![0.0; self.len()];
        self.for_each(|k, get| v[k] = get(gains));
        v
    }
    /// Visit every slot with its offset and its accessor.
    fn for_each(&self, mut f: impl FnMut(usize, &dyn Fn(&Gains<f64>) -> f64)) {
        for i in 1..=self.rho {
            f(self.g(i), &|g| g.g[i - 1]);
            f(self.eps1(i), &|g| g.eps1[i - 1]);
            f(self.eps2(i), &|g| g.eps2[i - 1]);
            for j in 0..self.dim {
                f(self.c_phi(i, j), &|g| g.c_phi[i - 1][j]);
                f(self.c_theta(i, j), &|g| g.c_theta[i - 1][j]);
            }
        }
        for j in 0..self.dim {
            f(self.gamma(j), &|g| g.gamma[j]);
            f(self.theta_min(j), &|g| g.theta_min[j]);
            f(self.theta_max(j), &|g| g.theta_max[j]);
            f(self.rate_max(j), &|g| g.rate_max[j]);
        }
        f(self.delta_bar(), &|g| g.delta_bar);
    }
    /// Gains whose every used slot is `slot(offset)`.
    fn symbolic<'g>(&self, slot: impl Fn(usize) -> Sym<'g>) -> Gains<Sym<'g>> {
        let mut g = Gains::filled(Sym::Const(0.0));
        debug_assert!(self.rho <= MAX_RHO && self.dim <= MAX_THETA);
        for i in 1..=self.rho {
            g.g[i - 1] = slot(self.g(i));
            g.eps1[i - 1] = slot(self.eps1(i));
            g.eps2[i - 1] = slot(self.eps2(i));
            for j in 0..self.dim {
                g.c_phi[i - 1][j] = slot(self.c_phi(i, j));
                g.c_theta[i - 1][j] = slot(self.c_theta(i, j));
            }
        }
        for j in 0..self.dim {
            g.gamma[j] = slot(self.gamma(j));
            g.theta_min[j] = slot(self.theta_min(j));
            g.theta_max[j] = slot(self.theta_max(j));
            g.rate_max[j] = slot(self.rate_max(j));
        }
        g.delta_bar = slot(self.delta_bar());
        g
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
    /// `in (++ gains) → [u, z (ρ), α (ρ), τ (dim θ), q (p)]`: θ̂' is the
    /// projection of Γτ, emitted separately; `q(y, t)` (from output
    /// [`Layout::q_out`] on) is the ψ filters' input, shared with the law
    /// (it reads the same `y_r` inputs as the law).
    pub law: Program,
    /// The layout of the gains after `in`, when they are runtime inputs.
    pub gains: Option<GainLayout>,
    /// `[t, y, y_r, ẏ_r, ÿ_r] → q (p)` (the basis as traced by [`ProgramBasis::trace`]).
    pub basis: Program,
    /// Sizes and timing.
    pub stats: TraceStats,
}

/// Stack for the trace thread: nested duals of symbols are twice the size of
/// nested duals of `f64` (see `arc_core::stage`'s stack table).
const TRACE_STACK: usize = 64 << 20;

/// Trace `design`'s law with `basis`, its tuning baked in (see [`trace_law_with`]).
pub fn trace_law(design: &Design, basis: &ProgramBasis) -> Result<TracedLaw, String> {
    trace_law_with(design, basis, TuningInputs::Baked)
}

/// Trace `design`'s law with `basis` and the tuning as `tuning` says (run on a
/// thread with a large stack). Errors if the basis has not `p` functions or
/// the law contains a non-finite constant.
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
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .stack_size(TRACE_STACK)
            .spawn_scoped(s, || trace_on_this_thread(design, basis, tuning))
            .map_err(|e| format!("cannot start the trace thread: {e}"))?
            .join()
            .map_err(|_| "the trace thread panicked".to_string())?
    })
}

fn trace_on_this_thread(
    design: &Design,
    basis: &ProgramBasis,
    mode: TuningInputs,
) -> Result<TracedLaw, String> {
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
    let gain_layout = GainLayout { rho, dim };
    let (gains, inputs) = match mode {
        TuningInputs::Baked => (design.gains().map(Sym::Const), layout.in_len()),
        TuningInputs::Runtime => (
            gain_layout.symbolic(|k| g.input(layout.in_len() + k)),
            layout.in_len() + gain_layout.len(),
        ),
    };
    let tuning = Tuning::from_gains(design, &gains);
    let a = algebraic_with(design, &tuning, basis, &x);
    let mut outputs = vec![a.u];
    outputs.extend_from_slice(&a.z[..rho]);
    outputs.extend_from_slice(&a.alpha[..rho]);
    outputs.extend_from_slice(&a.tau[..dim]);
    // q(y, t) once more: hash-consing returns the law's own nodes, so the
    // sampled loop's ψ input costs nothing beyond the law.
    let mut q = [Sym::Const(0.0); arc_core::limits::MAX_P];
    basis.eval(x.y, x.t, &arc_core::basis_reference(&x.yr), &mut q[..p]);
    outputs.extend_from_slice(&q[..p]);
    let law = g.schedule(inputs, &outputs)?;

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
        gains: (mode == TuningInputs::Runtime).then_some(gain_layout),
        basis: basis_program,
        stats,
    })
}
