//! [`Law`]: a design's law traced once and lowered to a [`Tape`] (feature
//! `alloc`), evaluated on `f64` without allocating.
//!
//! Construction records the recursion on the graph ([`crate::stage::record`],
//! the design's tuning baked in as constants), schedules every output the
//! runtime reads and lowers the schedule to a tape. Its outputs, in order:
//!
//! ```text
//! [u, z (ρ), α (ρ), τ (dim θ), q (p), φ (ρ rows of dim θ), k_s (ρ),
//!  then for i = 1..ρ−1: ∂α_i/∂y, α̇_ic, ∂α_i/∂θ̂ (dim θ)]
//! ```
//!
//! — the emitted program's outputs first, then what `arc eval`, the sampled
//! loop and the gain checks read as well. All of them are nodes the law
//! computes anyway, but not free: an output must be materialised, which
//! keeps the rewriting passes from folding it into its readers (the motor:
//! 113 operations with every output, 91 with the first five groups alone).
//!
//! So a law holds a second tape, the *step tape*: the first five groups
//! `[u, z, α, τ, q]` alone (the code generators' outputs), scheduled,
//! optimised and lowered on their own, for the sample that needs only the
//! control ([`crate::Controller::step_u`]). The two tapes compute the same
//! law with the factored sums grouped differently, so they agree to
//! rounding, not bit for bit. The step tape sits above the full one in one
//! register file ([`Tape::above`]), both with their constants loaded.

use alloc::sync::Arc;
use alloc::vec;
use alloc::vec::Vec;
use core::cell::{Cell, RefCell};

use super::{check_state, project_and_check, LawOutput};
use crate::error::{DesignError, Field, StateError};
use crate::graph::trace::{record_law, Clock, Layout, TraceStats, TuningInputs};
use crate::graph::{Graph, Sym, Tape};
use crate::limits::{MAX_GRAPH_NODES, MAX_P, MAX_THETA};
use crate::stage::{Jet, StageInput, StageOut};
use crate::{Basis, Design};

/// A design's law, traced and lowered once (see the module docs).
///
/// Cloning shares the design, the tape and the trace statistics (one
/// allocation, read-only after construction: a clone is a few words and its
/// register file, so many controllers of one design keep one copy of
/// what every sample reads hot in the cache) and copies the register file.
/// The register file is scratch space (every evaluation writes its inputs
/// first), so it is no part of the law's state: `Debug` leaves it out, and
/// a refused sample that ran the tape leaves a controller's `Debug` output
/// unchanged.
#[derive(Clone)]
pub struct Law {
    layout: Layout,
    fixed: Arc<Fixed>,
    /// The register file, behind a `RefCell` so that the evaluation methods
    /// take `&self`. It holds both tapes' constants, or, when the step tape
    /// shares the full one's registers, one tape's at a time: `loaded` says
    /// which.
    regs: RefCell<Vec<f64>>,
    /// Whose constants the register file holds: the two tapes read their
    /// inputs from the same registers; the step's tape normally sits above
    /// the full one's registers (both loaded for good), else each has its
    /// constants after the inputs, reloaded when a call switches tapes.
    loaded: Cell<Loaded>,
}

/// One of a [`Law`]'s two tapes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Which {
    Full,
    Step,
}

/// Which tapes' constants a [`Law`]'s register file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Loaded {
    /// One tape's: the step tape shares the full one's registers.
    One(Which),
    /// Both, for good: the step's tape sits above the full one's registers.
    Both,
}

/// What a [`Law`]'s clones share.
struct Fixed {
    design: Design,
    tape: Tape,
    /// The sampled step's tape: the outputs a sample needs (`u, z, α, τ, q`,
    /// the full tape's first outputs in its order), scheduled and optimised
    /// on their own — the program the code generators emit. `None` when the
    /// passes did not rewrite the law (larger than [`OPTIMISE_MAX`], or
    /// without feature `std`): the outputs then cost their readers nothing
    /// and the step runs the full tape.
    step: Option<Tape>,
    stats: TraceStats,
}

impl core::fmt::Debug for Law {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Law")
            .field("layout", &self.layout)
            .field("operations", &self.fixed.tape.len())
            .field("registers", &self.fixed.tape.registers_used())
            .field("stats", &self.fixed.stats)
            .finish_non_exhaustive()
    }
}

/// The most traced instructions [`Law::new`] rewrites with the emitters'
/// passes before lowering (feature `std`). Trace and passes together took
/// 19 ms for a law of 14.7 k instructions and 0.22 s for 125 k (release,
/// `examples/scaling.rs`: ρ = 4 and 5 with every parameter uncertain, where
/// the passes shrink the tape 3.7× and 3.3×), before the step tape ran the
/// passes a second time (0.56 s for the 125 k law, on a machine about 1.4×
/// slower); a larger law (ρ = 6 with every parameter uncertain: 1.2 M) is
/// lowered as traced, once, so that construction stays under a second.
#[cfg(feature = "std")]
pub const OPTIMISE_MAX: usize = 200_000;

/// Schedule `outputs` over `inputs` and lower them to a tape: with feature
/// `std` and a law of at most [`OPTIMISE_MAX`] instructions, rewritten first
/// by the emitters' passes ([`crate::graph::opt`]: factored sums of
/// products, shared harmonics and reciprocals, shared pairs), as the
/// generated code is — the rewritten law agrees with the traced one to about
/// 10⁻¹⁴ relative. Returns the tape, the traced law's live instructions
/// and whether the passes rewrote it.
fn lower_law(
    g: &Graph,
    inputs: usize,
    base: usize,
    outputs: &[Sym<'_>],
) -> Result<(Tape, usize, bool), alloc::string::String> {
    #[cfg(feature = "std")]
    {
        use crate::graph::opt::{optimise, Passes};
        use crate::graph::Operand;
        let program = g.schedule_with(inputs, outputs, false)?;
        let finite = |o: &Operand| !matches!(o, Operand::Const(c) if !c.is_finite());
        let all_finite = program.outputs.iter().all(finite)
            && program.instrs.iter().all(|i| match i {
                crate::graph::Instr::Unary(_, a) => finite(a),
                crate::graph::Instr::Binary(_, a, b) => finite(a) && finite(b),
            });
        let live = program.len();
        if live <= OPTIMISE_MAX && all_finite {
            let passes = Passes {
                hoist: false,
                ..Passes::ALL
            };
            return Ok((
                Tape::above(&optimise(&program, passes, None).law, base),
                live,
                true,
            ));
        }
        Ok((Tape::above(&program, base), live, false))
    }
    #[cfg(not(feature = "std"))]
    {
        let tape = g.lower_above(inputs, base, outputs, false)?;
        let live = tape.len();
        Ok((tape, live, false))
    }
}

/// Offsets of the outputs (module docs).
impl Law {
    pub(crate) fn at_q(&self) -> usize {
        self.layout.q_out()
    }
    pub(crate) fn at_phi(&self, i: usize) -> usize {
        self.at_q() + self.layout.p + (i - 1) * self.layout.dim
    }
    pub(crate) fn at_k_s(&self) -> usize {
        self.at_phi(self.layout.rho + 1)
    }
    pub(crate) fn at_jet(&self, i: usize) -> usize {
        self.at_k_s() + self.layout.rho + (i - 1) * (2 + self.layout.dim)
    }
}

impl Law {
    /// Trace `design`'s law with `basis` and lower it.
    ///
    /// # Errors
    /// [`DesignError::ListLength`] when `basis` has not `p` functions,
    /// [`DesignError::LawTooLarge`] when the law needs more than
    /// [`MAX_GRAPH_NODES`] graph nodes.
    pub fn new<B: Basis>(design: &Design, basis: &B) -> Result<Self, DesignError> {
        if basis.len() != design.p() {
            return Err(DesignError::ListLength {
                field: Field::Basis,
                expected: design.p(),
                found: basis.len(),
                why: "the design's p",
            });
        }
        let clock = Clock::start();
        let layout = Layout::of(design);
        let (rho, dim, p) = (layout.rho, layout.dim, layout.p);
        let g = Graph::with_limit(MAX_GRAPH_NODES);
        let law = record_law(&g, design, basis, TuningInputs::Baked);
        if g.overflowed() {
            return Err(DesignError::LawTooLarge {
                rho,
                uncertain: design.uncertain().len(),
                max_nodes: MAX_GRAPH_NODES,
            });
        }
        let a = &law.alg;
        let mut outputs = Vec::new();
        outputs.push(a.u);
        outputs.extend_from_slice(&a.z[..rho]);
        outputs.extend_from_slice(&a.alpha[..rho]);
        outputs.extend_from_slice(&a.tau[..dim]);
        outputs.extend_from_slice(&law.q[..p]);
        for phi in &a.phi[..rho] {
            outputs.extend_from_slice(&phi[..dim]);
        }
        outputs.extend_from_slice(&a.k_s[..rho]);
        for jet in &law.rec.jets[..rho - 1] {
            outputs.push(jet.d_y);
            outputs.push(jet.dot_c);
            outputs.extend_from_slice(&jet.d_theta[..dim]);
        }
        // Non-finite constants are allowed: the samples they reach are
        // refused as non-finite, as for any other cause.
        let too_large = |_| DesignError::LawTooLarge {
            rho,
            uncertain: design.uncertain().len(),
            max_nodes: MAX_GRAPH_NODES,
        };
        let (tape, live, rewritten) =
            lower_law(&g, law.inputs, law.inputs, &outputs).map_err(too_large)?;
        // The step's tape above the full one's registers, so that both keep
        // their constants loaded; unless that would push a tape of
        // byte-sized registers past them, when it shares the full one's
        // and the constants are reloaded on a switch.
        let lean = &outputs[..layout.q_out() + p];
        let mut resident = true;
        let step = if rewritten {
            let (mut step, ..) =
                lower_law(&g, law.inputs, tape.registers_used(), lean).map_err(too_large)?;
            if tape.register_count() == 256 && step.register_count() > 256 {
                let (shared, ..) =
                    lower_law(&g, law.inputs, law.inputs, lean).map_err(too_large)?;
                // Sharing pays only if it keeps the step tape byte-sized.
                if shared.register_count() == 256 {
                    (step, resident) = (shared, false);
                }
            }
            Some(step)
        } else {
            None
        };
        let mut stats = law.stats(&g, live, &clock);
        drop(g);
        stats.seconds = clock.seconds();
        let step_regs = step.as_ref().map_or(0, Tape::register_count);
        let mut regs = vec![0.0; tape.register_count().max(step_regs)];
        tape.load_constants(&mut regs);
        if let Some(step) = step.as_ref().filter(|_| resident) {
            step.load_constants(&mut regs);
        }
        Ok(Self {
            layout,
            fixed: Arc::new(Fixed {
                design: *design,
                tape,
                step,
                stats,
            }),
            regs: RefCell::new(regs),
            loaded: Cell::new(if resident {
                Loaded::Both
            } else {
                Loaded::One(Which::Full)
            }),
        })
    }

    /// The design.
    pub fn design(&self) -> &Design {
        &self.fixed.design
    }

    /// The tape (its inputs in the order of [`Layout`]'s `in`).
    pub fn tape(&self) -> &Tape {
        &self.fixed.tape
    }

    /// The sampled step's tape ([`crate::Controller::step_u`]): the same
    /// inputs, the outputs `[u, z (ρ), α (ρ), τ (dim θ), q (p)]` (the full
    /// tape's first ones) scheduled and optimised without the others, as
    /// the code generators emit the law; the full tape itself when the
    /// passes did not rewrite the law (larger than [`OPTIMISE_MAX`], or
    /// without feature `std`).
    pub fn step_tape(&self) -> &Tape {
        self.fixed.step.as_ref().unwrap_or(&self.fixed.tape)
    }

    /// Sizes and timing of the trace (`seconds` covers trace, schedule and
    /// lowering).
    pub fn stats(&self) -> &TraceStats {
        &self.fixed.stats
    }

    /// Run the tape with the inputs `fill` writes (the flat `in` of
    /// [`Layout`]), then hand the register file to `read`.
    #[inline]
    pub(crate) fn run<R>(
        &self,
        fill: impl FnOnce(&Layout, &mut [f64]),
        read: impl FnOnce(&Self, &[f64]) -> R,
    ) -> R {
        self.run_tape(Which::Full, fill, read)
    }

    /// [`Law::run`] on the step's tape ([`Law::step_tape`]); `read` then
    /// reads its outputs with [`Law::read_update`].
    #[inline]
    pub(crate) fn run_step<R>(
        &self,
        fill: impl FnOnce(&Layout, &mut [f64]),
        read: impl FnOnce(&Self, &[f64]) -> R,
    ) -> R {
        self.run_tape(Which::Step, fill, read)
    }

    #[inline]
    fn run_tape<R>(
        &self,
        which: Which,
        fill: impl FnOnce(&Layout, &mut [f64]),
        read: impl FnOnce(&Self, &[f64]) -> R,
    ) -> R {
        let tape = self.tape_of(which);
        let mut regs = self.regs.borrow_mut();
        if let Loaded::One(other) = self.loaded.get() {
            if other != which {
                tape.load_constants(&mut regs);
                self.loaded.set(Loaded::One(which));
            }
        }
        fill(&self.layout, &mut regs);
        tape.run(&mut regs);
        read(self, &regs)
    }

    #[inline]
    fn tape_of(&self, which: Which) -> &Tape {
        match which {
            Which::Step => self.step_tape(),
            Which::Full => &self.fixed.tape,
        }
    }

    /// Write stage input `x` into the first registers.
    fn fill(layout: &Layout, x: &StageInput<f64>, regs: &mut [f64]) {
        let (n, p, dim, rho) = (layout.n, layout.p, layout.dim, layout.rho);
        regs[0] = x.t;
        regs[1] = x.y;
        regs[layout.eta()..layout.eta() + n].copy_from_slice(&x.eta[..n]);
        regs[layout.lambda()..layout.lambda() + n].copy_from_slice(&x.lambda[..n]);
        regs[layout.psi()..layout.psi() + p * n].copy_from_slice(&x.psi[..p * n]);
        regs[layout.theta()..layout.theta() + dim].copy_from_slice(&x.theta[..dim]);
        regs[layout.yr()..=layout.yr() + rho].copy_from_slice(&x.yr[..=rho]);
    }

    /// Output `j` in the register file `regs`.
    #[inline]
    fn out(&self, regs: &[f64], j: usize) -> f64 {
        regs[self.fixed.tape.output_register(j)]
    }

    /// Write the law's outputs before the projection into `o` (u, z, α, φ,
    /// k_s, τ; entries past ρ and dim θ untouched) and `q(y, t)` into `q`.
    #[inline]
    pub(crate) fn read_law(&self, regs: &[f64], o: &mut LawOutput, q: &mut [f64; MAX_P]) {
        // A tape of byte-sized registers has a 256-entry file, which a byte
        // indexes without a bounds check (its output registers fit a byte).
        match <&[f64; 256]>::try_from(regs) {
            Ok(file) if self.fixed.tape.register_count() == 256 => {
                self.read_with(|r| file[usize::from(r as u8)], o, q)
            }
            _ => self.read_with(|r| regs[r as usize], o, q),
        }
    }

    /// What a sample's update needs of the law's outputs: `u`, `τ` (dim θ
    /// entries) and `q(y, t)`, from the register file after
    /// [`Law::run_step`] (the lean read of [`crate::Controller::step_u`]).
    #[inline]
    pub(crate) fn read_update(
        &self,
        regs: &[f64],
        u: &mut f64,
        tau: &mut [f64; MAX_THETA],
        q: &mut [f64; MAX_P],
    ) {
        match <&[f64; 256]>::try_from(regs) {
            Ok(file) if self.step_tape().register_count() == 256 => {
                self.read_update_with(|r| file[usize::from(r as u8)], u, tau, q)
            }
            _ => self.read_update_with(|r| regs[r as usize], u, tau, q),
        }
    }

    /// [`Law::read_update`] with `get(r)` reading register `r`.
    #[inline]
    fn read_update_with(
        &self,
        get: impl Fn(u32) -> f64,
        u: &mut f64,
        tau: &mut [f64; MAX_THETA],
        q: &mut [f64; MAX_P],
    ) {
        let (dim, p) = (self.layout.dim, self.layout.p);
        let outs = self.step_tape().output_registers();
        *u = get(outs[0]);
        for (v, &r) in tau[..dim].iter_mut().zip(&outs[self.layout.tau()..]) {
            *v = get(r);
        }
        for (v, &r) in q[..p].iter_mut().zip(&outs[self.at_q()..]) {
            *v = get(r);
        }
    }

    /// [`Law::read_law`] with `get(r)` reading register `r`.
    #[inline]
    fn read_with(&self, get: impl Fn(u32) -> f64, o: &mut LawOutput, q: &mut [f64; MAX_P]) {
        let (rho, dim, p) = (self.layout.rho, self.layout.dim, self.layout.p);
        let outs = self.fixed.tape.output_registers();
        // Outputs `at ..` into `dst`.
        let read = |dst: &mut [f64], at: usize| {
            for (v, &r) in dst.iter_mut().zip(&outs[at..]) {
                *v = get(r);
            }
        };
        o.u = get(outs[0]);
        read(&mut o.z[..rho], 1);
        read(&mut o.alpha[..rho], 1 + rho);
        read(&mut o.tau[..dim], self.layout.tau());
        read(&mut q[..p], self.at_q());
        for (i, phi) in o.phi[..rho].iter_mut().enumerate() {
            read(&mut phi[..dim], self.at_phi(i + 1));
        }
        read(&mut o.k_s[..rho], self.at_k_s());
    }

    /// The law at `x`: [`check_state`] first, then the tape, `Proj(Γτ)` and
    /// the finiteness of `u` and `θ̂'` (as [`evaluate`]).
    pub fn evaluate(&self, x: &StageInput<f64>) -> Result<LawOutput, StateError> {
        check_state(self.design(), x)?;
        let mut out = LawOutput::zeros();
        let mut q = [0.0; MAX_P];
        self.run(
            |l, r| Self::fill(l, x, r),
            |s, r| s.read_law(r, &mut out, &mut q),
        );
        project_and_check(self.design(), &x.theta, &mut out)?;
        Ok(out)
    }

    /// Stage `i`'s outputs at `x` (`1 ≤ i ≤ ρ`; no check of `x`).
    ///
    /// # Panics
    /// If `i` is 0 or above ρ.
    pub fn stage(&self, i: usize, x: &StageInput<f64>) -> StageOut<f64> {
        assert!(i >= 1 && i <= self.layout.rho, "stage {i} outside 1..=ρ");
        self.run(
            |l, r| Self::fill(l, x, r),
            |s, r| {
                let rho = s.layout.rho;
                let mut phi = [0.0; MAX_THETA];
                let at = s.at_phi(i);
                for (j, v) in phi[..s.layout.dim].iter_mut().enumerate() {
                    *v = s.out(r, at + j);
                }
                StageOut {
                    alpha: s.out(r, rho + i),
                    z: s.out(r, i),
                    k_s: s.out(r, s.at_k_s() + i - 1),
                    phi,
                }
            },
        )
    }

    /// `α_i` with `∂α_i/∂y`, `∂α_i/∂θ̂` and `α̇_ic` at `x`, for `1 ≤ i < ρ`
    /// (the derivatives stage `i + 1` uses; no check of `x`).
    ///
    /// # Panics
    /// If `i` is 0 or not below ρ.
    pub fn jet(&self, i: usize, x: &StageInput<f64>) -> Jet {
        assert!(
            i >= 1 && i < self.layout.rho,
            "jet of stage {i} outside 1..ρ"
        );
        self.run(
            |l, r| Self::fill(l, x, r),
            |s, r| {
                let at = s.at_jet(i);
                let mut d_theta = [0.0; MAX_THETA];
                for (j, v) in d_theta[..s.layout.dim].iter_mut().enumerate() {
                    *v = s.out(r, at + 2 + j);
                }
                Jet {
                    alpha: s.out(r, s.layout.rho + i),
                    d_y: s.out(r, at),
                    d_theta,
                    dot_c: s.out(r, at + 1),
                }
            },
        )
    }
}

/// Evaluate the law of `design` with `basis` at `x` (checked with
/// [`check_state`] first). Errors if any output is non-finite.
///
/// This traces and lowers the law on every call (milliseconds for ρ ≤ 3):
/// to evaluate many states, build a [`Law`] once and call
/// [`Law::evaluate`].
///
/// # Errors
/// [`StateError`] for an inadmissible state or a non-finite output;
/// [`StateError::Law`] when the law cannot be built for this design and
/// basis (see [`Law::new`]).
pub fn evaluate<B: Basis>(
    design: &Design,
    basis: &B,
    x: &StageInput<f64>,
) -> Result<LawOutput, StateError> {
    check_state(design, x)?;
    let law = Law::new(design, basis).map_err(|source| StateError::Law { source })?;
    law.evaluate(x)
}
