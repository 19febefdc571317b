//! The runtime controller: the sampled loop of docs/design/sampled-loop.md.
//!
//! Per sample `k`, given `y_k` and `y_r..y_r^(ρ)` at `t_k`:
//! 1. compute `u_k` from the filter states and θ̂ (the design's [`Law`],
//!    traced and lowered to a tape at construction); with
//!    [`OutputHold::Ramp`] ([`Controller::with_output_hold`]) η first gains
//!    `Γ_r (y_k − y_(k−1))`, the exact filter of `y` along the straight line
//!    from `y_(k−1)` to `y_k` over the last sample instead of `y_(k−1)` held;
//! 2. saturate it to `±u_max` if a limit is set;
//! 3. `θ̂ ← clamp(θ̂ + T_s Proj(Γτ))`;
//! 4. advance η (input `y_k`), λ (input the *applied* `u_k`) and ψ_j (input
//!    `q_j(y_k, t_k)`, with the sample's `y_r, ẏ_r, ÿ_r` if the basis reads
//!    the reference) exactly over `[t_k, t_k + T_s]` ([`Zoh`]), η from the
//!    state the law read.
//!
//! The caller applies the returned `u` through a zero-order hold. Nothing is
//! allocated after construction (which traces the law: feature `alloc`).
//!
//! # Refused samples
//!
//! [`Controller::step`] checks its inputs before it changes anything: `t`, `y`
//! and every `y_r^(k)` must be finite, `yr` must hold `ρ + 1` entries, and `t`
//! must be strictly greater than the time of the last accepted sample. It then
//! evaluates the law and the basis and refuses the sample if `u`, `θ̂'` or
//! `q(y, t)` is not finite (an overflowing basis function, say). A refused
//! sample returns a [`StateError`] and leaves η, λ, ψ, θ̂, the last time and
//! the ramp hold's previous output bit-identical to what they were.
//!
//! What to apply then: the controller has not advanced, so the safe choices are
//! to hold the last applied control for this sample (what the ZOH does anyway)
//! or to apply a known-safe value (0 for a stage that coasts, or a brake), and
//! to stop the machine when refusals persist. Do not feed a refused `u` to the
//! plant: there is none.
//!
//! The sample time `T_s` is fixed at construction (finite, > 0); the filters
//! advance by exactly `T_s` per accepted sample, so `t` should advance by `T_s`
//! too (only a time-varying basis reads `t`).

use alloc::boxed::Box;
use alloc::sync::Arc;

use crate::error::{DesignError, Field, StateError};
use crate::estimator::{Estimator, EstimatorSpec};
use crate::filter::{OutputHold, Zoh};
use crate::law::{
    check_finite, check_theta_bounds, project_and_check, project_rates, Law, LawOutput,
};
use crate::limits::{MAX_N, MAX_P, MAX_PSI, MAX_THETA};
use crate::stage::StageInput;
use crate::theta::advance_clamped;
use crate::{Basis, Design};

/// One control sample.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// The control to apply (after the actuator limit).
    pub u: f64,
    /// The control the law asked for.
    pub u_law: f64,
    /// Whether the limit was active.
    pub saturated: bool,
    /// The law's outputs at this sample (before the update).
    pub law: LawOutput,
}

impl Sample {
    /// All zeros (not saturated): a slot for [`Controller::step_into`].
    pub fn zeros() -> Self {
        Self {
            u: 0.0,
            u_law: 0.0,
            saturated: false,
            law: LawOutput::zeros(),
        }
    }
}

/// What [`Controller::step_u`] returns: the control and whether the limit
/// acted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied {
    /// The control to apply (after the actuator limit).
    pub u: f64,
    /// The control the law asked for.
    pub u_law: f64,
    /// Whether the limit was active.
    pub saturated: bool,
}

/// Entries of [`Controller`]'s state array: η, λ, ψ and θ̂ at their capacities.
const MAX_STATE: usize = 2 * MAX_N + MAX_PSI + MAX_THETA;

/// Where η, λ, ψ and θ̂ sit in the state array (the order of the law's
/// inputs after `t` and `y`: `[η (n), λ (n), ψ (p rows of n), θ̂ (dim θ)]`).
#[derive(Clone, Copy, Debug)]
struct Slots {
    n: usize,
    p: usize,
    dim: usize,
    rho: usize,
}

impl Slots {
    fn of(d: &Design) -> Self {
        Self {
            n: d.n(),
            p: d.p(),
            dim: d.dim_theta(),
            rho: d.rho(),
        }
    }
    /// End of the filters (η, λ, ψ), where θ̂ starts.
    fn theta(&self) -> usize {
        (2 + self.p) * self.n
    }
    /// Entries in use.
    fn len(&self) -> usize {
        self.theta() + self.dim
    }
}

/// The output-feedback ARC controller with its filter and estimate states.
#[derive(Clone, Debug)]
pub struct Controller<B> {
    basis: B,
    /// The filters' discretisation, shared by clones (read-only, as the
    /// law's design and tape: see [`Law`]).
    zoh: Arc<Zoh>,
    u_max: Option<f64>,
    slots: Slots,
    /// η, λ, ψ and θ̂ in one array, in the order of the law's inputs
    /// ([`Slots`]): a sample writes them into the tape's input registers
    /// with one copy and checks their finiteness with one scan. Entries
    /// past [`Slots::len`] stay zero.
    state: [f64; MAX_STATE],
    /// Time of the last accepted sample (`None` before the first).
    last_t: Option<f64>,
    /// How η sees `y` between samples.
    hold: OutputHold,
    /// `y` of the last accepted sample, for [`OutputHold::Ramp`] (`None`
    /// before the first, and after [`Controller::set_state`] or
    /// [`Controller::reset_time`]: the next sample then adds no ramp term).
    y_last: Option<f64>,
    /// The law, traced and lowered once.
    law: Law,
    /// The indirect estimate beside the direct adaptation, if one is set
    /// ([`Controller::with_estimator`]); boxed, so that a controller without
    /// one stays small. It advances only after every check of the sample
    /// has passed and is left unchanged when its own update is not finite,
    /// so a refused sample never moves it.
    estimator: Option<Box<Estimator>>,
}

impl<B: Basis> Controller<B> {
    /// A controller for `design` with basis `basis` (`basis.len()` must equal
    /// the design's `p`), sample time `sample_time` (s) and optional actuator
    /// limit `|u| ≤ u_max`. Filters start at zero, θ̂ at `θ_init`. Traces
    /// and lowers the law ([`Law::new`]): milliseconds for the motor, under a
    /// second for the largest designs of the README's scaling table.
    ///
    /// # Errors
    /// [`DesignError::ListLength`] for a basis without `p` functions,
    /// [`DesignError::SampleTime`], [`DesignError::UMax`], and
    /// [`DesignError::LawTooLarge`] from [`Law::new`].
    pub fn new(
        design: Design,
        basis: B,
        sample_time: f64,
        u_max: Option<f64>,
    ) -> Result<Self, DesignError> {
        if basis.len() != design.p() {
            return Err(DesignError::ListLength {
                field: Field::Basis,
                expected: design.p(),
                found: basis.len(),
                why: "the design's p",
            });
        }
        if !(sample_time.is_finite() && sample_time > 0.0) {
            return Err(DesignError::SampleTime { value: sample_time });
        }
        if let Some(value) = u_max {
            if !value.is_finite() || value <= 0.0 {
                return Err(DesignError::UMax { value });
            }
        }
        let slots = Slots::of(&design);
        let mut state = [0.0; MAX_STATE];
        state[slots.theta()..slots.len()].copy_from_slice(design.theta_init());
        let zoh = Arc::new(Zoh::new(&design, sample_time)?);
        let law = Law::new(&design, &basis)?;
        Ok(Self {
            zoh,
            law,
            basis,
            u_max,
            slots,
            state,
            last_t: None,
            hold: OutputHold::Step,
            y_last: None,
            estimator: None,
        })
    }

    /// The same controller with an indirect least-squares estimate beside the
    /// direct adaptation ([`crate::estimator`]): each accepted sample then
    /// also updates the estimate from the output regression at the state
    /// *before* the filters advance, and pulls θ̂ toward it after the direct
    /// update. Starts at `θ_ls = θ_init`.
    ///
    /// # Errors
    /// As [`Estimator::new`].
    pub fn with_estimator(mut self, spec: &EstimatorSpec<'_>) -> Result<Self, DesignError> {
        let mut e = Estimator::new(self.law.design(), self.zoh.sample_time(), spec)?;
        e.set_output_hold(self.hold);
        self.estimator = Some(Box::new(e));
        Ok(self)
    }

    /// The same controller with η fed `y` under `hold` ([`OutputHold`]; a
    /// new controller holds `y_k`, [`OutputHold::Step`]). With
    /// [`OutputHold::Ramp`] an estimator fits `y_k` itself rather than the
    /// half-sample output: η is then no longer half a sample behind
    /// ([`crate::estimator`]).
    pub fn with_output_hold(mut self, hold: OutputHold) -> Self {
        self.hold = hold;
        self.y_last = None;
        if let Some(e) = self.estimator.as_deref_mut() {
            e.set_output_hold(hold);
        }
        self
    }

    /// How η sees `y` between samples.
    pub fn output_hold(&self) -> OutputHold {
        self.hold
    }

    /// The estimator, if one is set.
    pub fn estimator(&self) -> Option<&Estimator> {
        self.estimator.as_deref()
    }

    /// The design.
    pub fn design(&self) -> &Design {
        // The law's copy: one design per controller keeps it (and its clones)
        // small.
        self.law.design()
    }
    /// The basis.
    pub fn basis(&self) -> &B {
        &self.basis
    }
    /// The law (its tape, its trace statistics; [`Law::jet`] for the
    /// derivatives of the virtual controls).
    pub fn compiled_law(&self) -> &Law {
        &self.law
    }
    /// The exact filter discretisation in use.
    pub fn zoh(&self) -> &Zoh {
        &self.zoh
    }
    /// The current estimate θ̂.
    pub fn theta_hat(&self) -> &[f64] {
        &self.state[self.slots.theta()..self.slots.len()]
    }
    /// η, advanced over the last sample with its `y` held (under
    /// [`OutputHold::Ramp`] the next sample's law reads it plus `Γ_r (y −
    /// y_(k−1))`: [`Controller::stage_input`]).
    pub fn eta(&self) -> &[f64] {
        &self.state[..self.slots.n]
    }
    /// λ.
    pub fn lambda(&self) -> &[f64] {
        &self.state[self.slots.n..2 * self.slots.n]
    }
    /// ψ, row by row (ψ_j is `psi()[j*n..(j+1)*n]`).
    pub fn psi(&self) -> &[f64] {
        &self.state[2 * self.slots.n..self.slots.theta()]
    }

    /// The time of the last accepted sample (`None` before the first); the next
    /// sample's `t` must be greater.
    pub fn last_time(&self) -> Option<f64> {
        self.last_t
    }

    /// Forget the time of the last accepted sample, so that the next sample may
    /// have any finite `t` (for example to restart a run from `t = 0`).
    pub fn reset_time(&mut self) {
        self.last_t = None;
        self.y_last = None;
    }

    /// Set the filter states and θ̂ (for example to resume from a saved state).
    /// Lengths must be `n`, `n`, `p·n` and `dim θ`; θ̂ must lie in its bounds and
    /// every value must be finite. On error nothing changes. The last sample
    /// time is kept (see [`Controller::reset_time`]). The previous output is
    /// forgotten: with [`OutputHold::Ramp`] the next sample adds no ramp
    /// term rather than draw a line across the jump, and an estimator (which keeps
    /// its estimate and covariance) does not average its half-sample output
    /// across it.
    pub fn set_state(
        &mut self,
        eta: &[f64],
        lambda: &[f64],
        psi: &[f64],
        theta_hat: &[f64],
    ) -> Result<(), StateError> {
        let d = self.law.design();
        let (n, np, dim) = (d.n(), d.n() * d.p(), d.dim_theta());
        let len = |field: &'static str, v: &[f64], expected: usize| {
            if v.len() != expected {
                return Err(StateError::Length {
                    field,
                    expected,
                    found: v.len(),
                });
            }
            check_finite(field, v)
        };
        len("eta", eta, n)?;
        len("lambda", lambda, n)?;
        len("psi", psi, np)?;
        len("theta_hat", theta_hat, dim)?;
        check_theta_bounds(d, theta_hat)?;
        let th = self.slots.theta();
        self.state[..n].copy_from_slice(eta);
        self.state[n..2 * n].copy_from_slice(lambda);
        self.state[2 * n..th].copy_from_slice(psi);
        self.state[th..th + dim].copy_from_slice(theta_hat);
        self.y_last = None;
        if let Some(e) = self.estimator.as_deref_mut() {
            e.forget_previous_output();
        }
        Ok(())
    }

    /// Put θ̂ back to `theta` (dim θ entries, the value θ̂ held before this
    /// sample, so inside its bounds), leaving the filters, the remembered
    /// output and an estimator as they are: the governor's hold of θ̂ on a
    /// saturated sample ([`crate::governor::GovernedController`]).
    pub(crate) fn restore_theta_hat(&mut self, theta: &[f64]) {
        let th = self.slots.theta();
        self.state[th..th + self.slots.dim].copy_from_slice(theta);
        debug_assert!(check_theta_bounds(self.law.design(), self.theta_hat()).is_ok());
    }

    /// `y` of the last accepted sample as the ramp hold remembers it
    /// (`None` before the first sample and after [`Controller::set_state`] or
    /// [`Controller::reset_time`]; kept under either hold).
    pub fn previous_output(&self) -> Option<f64> {
        self.y_last
    }

    /// Set the remembered `y` of the last sample (after [`Controller::set_state`],
    /// to resume a ramp-hold loop exactly where it was saved: the next
    /// sample's ramp term is `Γ_r (y − previous)`); `None` forgets it.
    ///
    /// # Errors
    /// [`StateError::NonFinite`] (`"previous_output"`) for a non-finite value;
    /// nothing changes then.
    pub fn set_previous_output(&mut self, previous: Option<f64>) -> Result<(), StateError> {
        if let Some(v) = previous {
            check_finite("previous_output", &[v])?;
        }
        self.y_last = previous;
        Ok(())
    }

    /// The stage input at `(t, y, yr)` from the current states: what the
    /// law reads at a sample with this `y` (under [`OutputHold::Ramp`], η
    /// with this sample's ramp term added, see [`Controller::eta`]).
    pub fn stage_input(&self, t: f64, y: f64, yr: &[f64]) -> Result<StageInput<f64>, StateError> {
        let rho = self.design().rho();
        if yr.len() != rho + 1 {
            return Err(StateError::Length {
                field: "yr",
                expected: rho + 1,
                found: yr.len(),
            });
        }
        let mut x = self.state_input(t, y);
        x.yr[..=rho].copy_from_slice(yr);
        Ok(x)
    }

    /// The stage input at `(t, y)` from the current states, the reference
    /// entries zero (what the estimator's output regression reads).
    fn state_input(&self, t: f64, y: f64) -> StageInput<f64> {
        let mut x = StageInput::zeros();
        x.t = t;
        x.y = y;
        let n = self.slots.n;
        x.eta[..n].copy_from_slice(self.eta());
        if let Some(dy) = self.ramp_dy(y) {
            self.zoh.add_ramp(&mut x.eta, dy);
        }
        x.lambda[..n].copy_from_slice(self.lambda());
        x.psi[..self.psi().len()].copy_from_slice(self.psi());
        x.theta[..self.slots.dim].copy_from_slice(self.theta_hat());
        x
    }

    /// The law at `(t, y, yr)` without advancing anything (the checks of
    /// [`crate::law::check_state`], in its order, on the current states).
    pub fn law(&self, t: f64, y: f64, yr: &[f64]) -> Result<LawOutput, StateError> {
        let d = self.law.design();
        let rho = self.slots.rho;
        if yr.len() != rho + 1 {
            return Err(StateError::Length {
                field: "yr",
                expected: rho + 1,
                found: yr.len(),
            });
        }
        check_finite("t", &[t])?;
        check_finite("y", &[y])?;
        if !all_finite(&self.state[..self.slots.len()]) {
            self.check_state_finite()?;
        }
        check_finite("yr", yr)?;
        check_theta_bounds(d, self.theta_hat())?;
        let mut out = LawOutput::zeros();
        let mut q = [0.0; MAX_P];
        self.run_law(t, y, yr, &mut out, &mut q);
        project_and_check(d, self.theta_hat(), &mut out)?;
        Ok(out)
    }

    /// The law's tape at `(t, y, yr)` on the current states (no check):
    /// its outputs before the projection into `out`, `q(y, t)` into `q`.
    fn run_law(&self, t: f64, y: f64, yr: &[f64], out: &mut LawOutput, q: &mut [f64; MAX_P]) {
        self.law
            .run(|_, r| self.fill(t, y, yr, r), |s, r| s.read_law(r, out, q));
    }

    /// The law's inputs at `(t, y, yr)` on the current states into the
    /// register file `r`: the state is the law's inputs after t and y, in
    /// their order.
    #[inline]
    fn fill(&self, t: f64, y: f64, yr: &[f64], r: &mut [f64]) {
        let state = &self.state[..self.slots.len()];
        let (ty, rest) = r.split_at_mut(2);
        ty.copy_from_slice(&[t, y]);
        let (s, rest) = rest.split_at_mut(state.len());
        s.copy_from_slice(state);
        if let Some(dy) = self.ramp_dy(y) {
            self.zoh.add_ramp(s, dy);
        }
        rest[..yr.len()].copy_from_slice(yr);
    }

    /// Under [`OutputHold::Ramp`], `y_k − y_(k−1)` (zero at the first sample,
    /// whose `y` is then held); `None` under [`OutputHold::Step`].
    #[inline]
    fn ramp_dy(&self, y: f64) -> Option<f64> {
        (self.hold == OutputHold::Ramp).then(|| y - self.y_last.unwrap_or(y))
    }

    /// One sample of the loop (see the module docs). On error nothing changes;
    /// the caller should then hold the previous control or apply a safe value
    /// (module docs, *Refused samples*).
    ///
    /// Returns the sample by value: a [`LawOutput`] is a kilobyte, zeroed
    /// and filled on every call. A loop that reads the law's outputs every
    /// sample should keep one [`Sample`] and call [`Controller::step_into`]
    /// (the same sample, bit for bit, without the zeroing and the copy);
    /// one that needs only the control, [`Controller::step_u`] (the same
    /// law on a leaner tape, equal to rounding).
    ///
    /// # Errors
    /// [`StateError::NonFinite`] for a non-finite `t`, `y` or `yr` entry,
    /// [`StateError::Length`] for a `yr` without `ρ + 1` entries,
    /// [`StateError::TimeNotIncreasing`] when `t` is not after the last accepted
    /// sample, [`StateError::NonFiniteLaw`] when `u`, `θ̂'` or `q(y, t)` is not
    /// finite, or (`"estimator"`, with an estimator) when the estimator's
    /// prediction error or new state is not. A refusal that persists stops the
    /// loop whatever raised it: a controller without the estimator runs the
    /// direct law alone.
    pub fn step(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<Sample, StateError> {
        let mut sample = Sample::zeros();
        self.step_into(t, y, yr, &mut sample)?;
        Ok(sample)
    }

    /// [`Controller::step`] into the caller's `sample`: the same checks in
    /// the same order, the same state afterwards and the same outputs to the
    /// last bit. Writes `u`, `u_law`, `saturated` and the law's outputs up
    /// to ρ and dim θ; the entries past them are left as they were (zero in
    /// a [`Sample::zeros`] that only this controller writes), so a loop that
    /// reuses one `Sample` reads exactly what `step` would return. On error
    /// the controller is unchanged, and `sample` holds unspecified values
    /// (the refused sample's law outputs, in part).
    ///
    /// # Errors
    /// As [`Controller::step`].
    pub fn step_into(
        &mut self,
        t: f64,
        y: f64,
        yr: &[f64],
        sample: &mut Sample,
    ) -> Result<(), StateError> {
        self.check_sample(t, y, yr)?;
        let mut q = [0.0; MAX_P];
        self.run_law(t, y, yr, &mut sample.law, &mut q);
        let law = &mut sample.law;
        project_and_check(self.design(), self.theta_hat(), law)?;
        let (u, saturated) = self.update(t, y, law.u, &law.theta_hat_dot, &q)?;
        sample.u_law = sample.law.u;
        (sample.u, sample.saturated) = (u, saturated);
        Ok(())
    }

    /// [`Controller::step`] for a loop that needs only the control: the same
    /// sample with the same checks in the same order, without the law's
    /// other outputs (φ, k_s and the
    /// stages' derivatives: a kilobyte that `step` fills and returns, and that
    /// `step_into` fills in part).
    ///
    /// It runs the law's *step tape* ([`Law::step_tape`]): the same law
    /// scheduled and optimised for `u, z, α, τ, q` alone, the outputs the
    /// generated code computes (the motor: 91 operations against the full
    /// tape's 113). Its `u` and the state it leaves therefore agree with
    /// `step`'s to rounding (a relative 1e-14 on the motor, the factored sums
    /// being grouped differently), not bit for bit, and an outcome that
    /// depends on a value at a boundary (a `u` within an ulp of `u_max`, a
    /// value at the edge of overflow) can differ; one controller should be
    /// stepped by one of the two.
    ///
    /// # Errors
    /// As [`Controller::step`].
    pub fn step_u(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<Applied, StateError> {
        self.check_sample(t, y, yr)?;
        let mut u_law = 0.0;
        let mut tau = [0.0; MAX_THETA];
        let mut q = [0.0; MAX_P];
        self.law.run_step(
            |_, r| self.fill(t, y, yr, r),
            |s, r| s.read_update(r, &mut u_law, &mut tau, &mut q),
        );
        let d = self.law.design();
        let mut rates = [0.0; MAX_THETA];
        project_rates(d, self.theta_hat(), u_law, &tau, &mut rates)?;
        let (u, saturated) = self.update(t, y, u_law, &rates, &q)?;
        Ok(Applied {
            u,
            u_law,
            saturated,
        })
    }

    /// The checks of a sample before the law runs: the inputs first, then the
    /// time (the order of the generated Rust and C steps, so that a sample
    /// with several faults gets the same error), then the state's
    /// finiteness (`law::check_state`'s order).
    fn check_sample(&self, t: f64, y: f64, yr: &[f64]) -> Result<(), StateError> {
        if !(t.is_finite() & y.is_finite() & all_finite(yr)) {
            check_finite("t", &[t])?;
            check_finite("y", &[y])?;
            check_finite("yr", yr)?;
        }
        if let Some(previous) = self.last_t {
            if t <= previous {
                return Err(StateError::TimeNotIncreasing { t, previous });
            }
        }
        let rho = self.slots.rho;
        if yr.len() != rho + 1 {
            return Err(StateError::Length {
                field: "yr",
                expected: rho + 1,
                found: yr.len(),
            });
        }
        // One branch-free scan each for the common case; the checks that
        // name the entry only when one fails.
        if !all_finite(&self.state[..self.slots.len()]) {
            self.check_state_finite()?;
        }
        // θ̂ within its bounds is an invariant, not a check: `new` starts
        // from θ_init (inside, by the design's validation), `set_state`
        // refuses a θ̂ outside, and every sample writes θ̂ clamped (the
        // direct update and the estimator's pull alike), from finite values
        // only. The filters' finiteness, by contrast, can be lost to an
        // overflow, hence the scan above.
        debug_assert!(
            check_theta_bounds(self.law.design(), self.theta_hat()).is_ok(),
            "θ̂ left its bounds"
        );
        Ok(())
    }

    /// The finiteness checks of η, λ, ψ and θ̂, in that order, naming the
    /// first non-finite entry.
    fn check_state_finite(&self) -> Result<(), StateError> {
        check_finite("eta", self.eta())?;
        check_finite("lambda", self.lambda())?;
        check_finite("psi", self.psi())?;
        check_finite("theta_hat", self.theta_hat())
    }

    /// The update after the law: the actuator limit, the finiteness of
    /// `q(y, t)`, then θ̂ (clamped), η, λ (fed the applied `u`) and ψ advanced
    /// by one sample. Returns the applied `u` and whether the limit acted.
    fn update(
        &mut self,
        t: f64,
        y: f64,
        u_law: f64,
        theta_hat_dot: &[f64; MAX_THETA],
        q: &[f64; MAX_P],
    ) -> Result<(f64, bool), StateError> {
        let d = self.law.design();
        let (p, dim) = (self.slots.p, self.slots.dim);
        // Selects, not branches on the state (`theta::clamp`); no limit is
        // an infinite one, which no finite `u_law` (checked) reaches.
        let max = self.u_max.unwrap_or(f64::INFINITY);
        let u = crate::theta::clamp(u_law, -max, max);
        let saturated = (u_law > max) | (u_law < -max);
        if !all_finite(&q[..p]) {
            return Err(StateError::NonFiniteLaw {
                what: "basis q(y, t)",
            });
        }
        if self.estimator.is_some() {
            let x = self.state_input(t, y);
            if let Some(e) = self.estimator.as_deref_mut() {
                e.advance(self.law.design(), &x, y)?;
            }
        }
        // The ramp hold: η through the line from y_(k−1) to y_k (what the law
        // read), then advanced with y_k held; the next sample adds its ramp.
        if let Some(dy) = self.ramp_dy(y) {
            self.zoh.add_ramp(&mut self.state[..self.slots.n], dy);
        }
        let h = self.zoh.sample_time();
        let (filters, theta) = self.state[..self.slots.len()].split_at_mut(self.slots.theta());
        crate::limits::with_dim!(dim, advance_theta(d, theta, theta_hat_dot, h));
        self.zoh.advance_filters(filters, y, u, &q[..p]);
        self.y_last = Some(y);
        if let Some(e) = self.estimator.as_deref() {
            e.pull(d, theta);
        }
        self.last_t = Some(t);
        Ok((u, saturated))
    }
}

/// `θ̂_j ← clamp(θ̂_j + h·θ̂'_j, θ_min,j, θ_max,j)` for `j < D` (`D` = dim θ,
/// a constant of the code: [`crate::limits::with_dim`]).
#[inline]
fn advance_theta<const D: usize>(
    d: &Design,
    theta: &mut [f64],
    theta_hat_dot: &[f64; MAX_THETA],
    h: f64,
) {
    let theta: &mut [f64; D] = theta.first_chunk_mut().expect("dim θ entries");
    let rates: &[f64; D] = theta_hat_dot.first_chunk().expect("dim θ entries");
    let min: &[f64; D] = d.theta_min.first_chunk().expect("dim θ entries");
    let max: &[f64; D] = d.theta_max.first_chunk().expect("dim θ entries");
    for j in 0..D {
        theta[j] = advance_clamped(theta[j], rates[j], h, min[j], max[j]);
    }
}

/// Whether every entry is finite: one pass with no early exit, which the
/// compiler can vectorise.
#[inline]
fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(true, |ok, v| ok & v.is_finite())
}
