//! The honest sampled-loop check: the spectral radius of the linearised
//! one-sample map ([`super::linear`]) at the initial state, along the states of
//! perfect tracking of every reference of the envelope
//! ([`super::envelope`]) and along the nominal closed-loop runs
//! ([`super::run`]).
//!
//! **Verdict.** At every state, the one-sample map `J` of the loop with the
//! nominal plant (and the law's feedback, see [`super::linear`]) must have
//! spectral radius
//! `< 1`: otherwise a small deviation grows from sample to sample and
//! `arc sim` diverges (or settles into a limit cycle at the actuator limit).
//! That is the *fail* line, and it is computed before anything is run: the
//! initial state and the perfect-tracking envelope depend only on the plant,
//! the reference and the gains. **Margin:** the loop must stay stable when the
//! plant's input gain `b` is [`GAIN_MARGIN`] times larger or smaller than the
//! nominal one (a 6 dB gain margin, which also covers a truth elsewhere in
//! the box), and when sampled [`SAMPLE_MARGIN`] times slower (the inner
//! loops of the λ filter do not involve `b`; this margin keeps them clear of
//! the sample rate); without it the verdict is *marginal*. The closed-loop runs add
//! what only a run shows: the states the loop really visits (transients,
//! adaptation, saturation), `max |u|`, `max |α_i|`, the float64 conditioning
//! of `u` ([`super::condition`]) and whether the run stayed finite.

use arc_core::stage::StageInput;

use super::condition::{digits, spread_at};
use super::envelope::{ideal_states, on_tracking_manifold, safe_design, EnvelopeSpec};
use super::linear::{LoopModel, Spectrum};
use super::run::{closed_loop, ClosedLoop, RunSettings};
use arc_codegen::spec::Spec;

/// The gain margin asked for: stable with `b × 2` and `b / 2`.
pub const GAIN_MARGIN: f64 = 2.0;
/// The sample-time margin asked for: stable when sampled at `1.5 T_s`.
pub const SAMPLE_MARGIN: f64 = 1.5;
/// States of the envelope examined per reference (evenly spaced).
pub const ENVELOPE_POINTS: usize = 400;

/// How a set of states fared.
#[derive(Clone, Debug, PartialEq)]
pub enum Level {
    /// Stable with the margins at every state.
    Pass,
    /// Stable at the nominal plant, but not with the margin.
    Marginal,
    /// Unstable (or not computable) somewhere at the nominal plant.
    Fail,
}

/// The spectra over a set of states.
#[derive(Clone, Debug)]
pub struct Scan {
    /// What the states are.
    pub what: String,
    /// States examined.
    pub points: usize,
    /// States where the law asked for more than the actuator limit.
    pub saturated: usize,
    /// The largest spectral radius at the nominal plant and where (t).
    pub worst: Option<(f64, Spectrum)>,
    /// The largest spectral radius with the plant's gain × or ÷ [`GAIN_MARGIN`]
    /// or sampled at [`SAMPLE_MARGIN`] `T_s`.
    pub worst_margin: f64,
    /// `max |u|` the law asked for.
    pub max_abs_u: f64,
    /// `max |α_i|` per step.
    pub max_abs_alpha: Vec<f64>,
    /// The largest spread of `u` under 1-ulp input changes, and where (t).
    pub spread: Option<(f64, f64)>,
    /// Why the scan could not be completed, if it could not.
    pub failure: Option<String>,
}

impl Scan {
    fn new(what: String, rho: usize) -> Self {
        Self {
            what,
            points: 0,
            saturated: 0,
            worst: None,
            worst_margin: 0.0,
            max_abs_u: 0.0,
            max_abs_alpha: vec![0.0; rho],
            spread: None,
            failure: None,
        }
    }

    /// The fewest digits of `u` kept under 1-ulp input changes (relative to
    /// `max |u|` over the scan), and where (t).
    pub fn min_digits(&self) -> Option<(f64, f64)> {
        self.spread.map(|(s, t)| (digits(s, self.max_abs_u), t))
    }

    /// The level of this scan.
    pub fn level(&self) -> Level {
        match &self.worst {
            _ if self.failure.is_some() => Level::Fail,
            Some((_, s)) if s.radius >= 1.0 => Level::Fail,
            None if self.points > 0 => Level::Fail,
            _ if self.worst_margin >= 1.0 => Level::Marginal,
            _ => Level::Pass,
        }
    }

    /// Examine the state `x` at time `t` (conditioning too when `digits`);
    /// `slow` is `model` sampled at [`SAMPLE_MARGIN`] `T_s`.
    fn add(
        &mut self,
        models: (&LoopModel, &LoopModel),
        theta: &[f64],
        t: f64,
        x: &StageInput<f64>,
        digits: bool,
    ) {
        let (model, slow) = models;
        if self.failure.is_some() {
            return;
        }
        self.points += 1;
        let spec = model
            .jet(x)
            .and_then(|jet| Ok((jet, model.spectrum_at(&jet, theta)?)));
        let (jet, spec) = match spec {
            Ok(v) => v,
            Err(e) => {
                self.failure = Some(format!("at t = {t} s: {e}"));
                return;
            }
        };
        self.max_abs_u = self.max_abs_u.max(jet.u.abs());
        for (m, a) in self.max_abs_alpha.iter_mut().zip(&jet.alpha) {
            *m = m.max(a.abs());
        }
        if digits {
            if let Some(d) = spread_at(model, x) {
                if self.spread.is_none_or(|(m, _)| d > m) {
                    self.spread = Some((d, t));
                }
            }
        }
        self.saturated += usize::from(spec.saturated);
        if self
            .worst
            .as_ref()
            .is_none_or(|(_, w)| spec.radius > w.radius)
        {
            self.worst = Some((t, spec));
        }
        let radius = |r: Result<Spectrum, String>| r.map_or(f64::INFINITY, |s| s.radius);
        for f in [GAIN_MARGIN, 1.0 / GAIN_MARGIN] {
            let r = radius(model.spectrum_at(&jet, &scaled_gain(model, theta, f)));
            self.worst_margin = self.worst_margin.max(r);
        }
        let r = radius(slow.spectrum_at(&jet, theta));
        self.worst_margin = self.worst_margin.max(r);
    }
}

/// `theta` with the plant's input gain `b_m … b_0` multiplied by `f`.
pub fn scaled_gain(model: &LoopModel, theta: &[f64], f: f64) -> Vec<f64> {
    let d = model.design();
    let mut v = theta.to_vec();
    for b in &mut v[d.n()..=d.n() + d.m()] {
        *b *= f;
    }
    v
}

/// What the check examines and how.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckPlan {
    /// The envelope.
    pub envelope: EnvelopeSpec,
    /// The nominal runs' settings.
    pub run: RunSettings,
    /// Whether to run the closed loops (the synthesis screens candidates
    /// without them).
    pub closed_loop: bool,
    /// Screening (the synthesis): no closed loops, every
    /// [`SCREEN_EVERY`]-th envelope state, and stop at the first state that
    /// fails, nominal or with the margins.
    pub screen: bool,
}

/// The envelope states a screen examines: one in this many.
pub const SCREEN_EVERY: usize = 4;

/// The check's findings.
#[derive(Clone, Debug)]
pub struct Verdict {
    /// The initial state (everything at rest, `t = 0`).
    pub initial: Scan,
    /// Per reference: the perfect-tracking scan, `max |u|` of the ideal input,
    /// and why the perfect-tracking run stopped early, if it did.
    pub envelope: Vec<(Scan, f64, Option<String>)>,
    /// Per reference: the closed-loop scan and run.
    pub closed: Vec<(Scan, ClosedLoop)>,
}

impl Verdict {
    /// The worst level over every scan (and a closed-loop run that stopped fails).
    pub fn level(&self) -> Level {
        let mut level = Level::Pass;
        let scans = std::iter::once(&self.initial)
            .chain(self.envelope.iter().map(|(s, _, _)| s))
            .chain(self.closed.iter().map(|(s, _)| s));
        for s in scans {
            match s.level() {
                Level::Fail => return Level::Fail,
                Level::Marginal => level = Level::Marginal,
                Level::Pass => {}
            }
        }
        if self
            .closed
            .iter()
            .any(|(_, c)| c.stopped.is_some() || c.lost().is_some())
        {
            return Level::Fail;
        }
        level
    }

    /// The scans that do not pass, as `what (level)`.
    pub fn failing(&self) -> Vec<String> {
        let mut out: Vec<String> = std::iter::once(&self.initial)
            .chain(self.envelope.iter().map(|(s, _, _)| s))
            .chain(self.closed.iter().map(|(s, _)| s))
            .filter_map(|s| match s.level() {
                Level::Pass => None,
                Level::Marginal => Some(format!("{} (marginal)", s.what)),
                Level::Fail => Some(format!("{} (unstable)", s.what)),
            })
            .collect();
        for (_, c) in &self.closed {
            if let Some(e) = &c.stopped {
                out.push(format!("{}: the run diverged {e}", c.name));
            }
            if let Some(why) = c.lost() {
                out.push(why);
            }
        }
        out
    }

    /// Whether the loop passes (with its margin).
    pub fn passes(&self) -> bool {
        self.level() == Level::Pass
    }

    /// Every scan: the initial state, the envelope runs, the closed-loop runs.
    fn scans(&self) -> impl Iterator<Item = &Scan> {
        std::iter::once(&self.initial)
            .chain(self.envelope.iter().map(|(s, _, _)| s))
            .chain(self.closed.iter().map(|(s, _)| s))
    }

    /// The largest spectral radius at the nominal plant over every scan, ∞
    /// when a scan could not be completed (the ranking of the synthesis).
    pub fn worst_radius(&self) -> f64 {
        self.scans()
            .map(|s| {
                if s.failure.is_some() {
                    f64::INFINITY
                } else {
                    s.worst.as_ref().map_or(0.0, |(_, w)| w.radius)
                }
            })
            .fold(0.0, f64::max)
    }

    /// What the summary reports: the largest spectral radius over the
    /// states that were linearised (`None` if none was), and how many scans
    /// stopped before their end (a run whose state left the finite numbers,
    /// say). Unlike [`Verdict::worst_radius`], a scan that stopped does not
    /// turn the radii the check did compute into ∞.
    pub fn computed_radius(&self) -> (Option<f64>, usize) {
        let worst = self
            .scans()
            .filter_map(|s| s.worst.as_ref().map(|(_, w)| w.radius))
            .reduce(f64::max);
        let stopped = self.scans().filter(|s| s.failure.is_some()).count();
        (worst, stopped)
    }
}

/// The nominal θ of the check: `[simulation] theta_true`, else θ_init.
pub fn nominal_theta(spec: &Spec) -> (Vec<f64>, &'static str) {
    match &spec.theta_true {
        Some(t) => (t.clone(), "[simulation] theta_true"),
        None => (
            spec.design.theta_init().to_vec(),
            "theta_init (no [simulation] theta_true)",
        ),
    }
}

/// The perfect-tracking states of every reference of `plan` (gain-independent:
/// computed once, shared by every candidate the synthesis screens).
pub struct EnvelopeStates {
    /// Per reference and estimate (θ̂ = θ_init: the loop as it starts; θ̂ =
    /// the nominal θ clamped to its bounds: the loop once adapted, when the
    /// two differ): name, states, `max |u|` of the ideal input, early stop.
    pub runs: Vec<EnvelopeRunStates>,
}

/// One envelope run's states: its name, the `(t, state)` samples, `max |u|`
/// of the ideal input, and why it stopped early (if it did).
pub type EnvelopeRunStates = (String, Vec<(f64, StageInput<f64>)>, f64, Option<String>);

/// Compute the envelope states of `plan` for `spec`; `model` is the traced
/// law of `spec`'s structure (any gains).
pub fn envelope_states(
    spec: &Spec,
    plan: &CheckPlan,
    model: &LoopModel,
) -> Result<EnvelopeStates, String> {
    let d = &spec.design;
    let ts = plan.run.sample_time;
    let safe = model.with_gains(&safe_design(d, ts)?);
    let (theta, _) = nominal_theta(spec);
    let adapted: Vec<f64> = (0..d.dim_theta())
        .map(|j| theta[j].clamp(d.theta_min()[j], d.theta_max()[j]))
        .collect();
    let mut estimates = vec![("θ̂ = θ_init", d.theta_init().to_vec())];
    if adapted != d.theta_init() {
        estimates.push(("θ̂ = the nominal θ", adapted));
    }
    let mut runs = Vec::new();
    for run in plan.envelope.runs(d.rho())? {
        let steps = (run.duration / ts).round().max(1.0) as usize;
        let every = (steps / ENVELOPE_POINTS).max(1);
        for (label, estimate) in &estimates {
            let (states, mut stopped) = ideal_states(spec, &run, ts, estimate, every)?;
            let mut on = Vec::with_capacity(states.len());
            let mut max_u: f64 = 0.0;
            for s in &states {
                match on_tracking_manifold(&safe, s) {
                    Ok((x, residual)) if residual <= 1e-6 => {
                        max_u = max_u.max(safe.jet(&x)?.u.abs());
                        on.push((x.t, x));
                    }
                    Ok((_, residual)) => {
                        stopped = Some(format!(
                            "at t = {} s: perfect tracking not reached (|z| = {residual:e})",
                            s.t
                        ));
                        break;
                    }
                    Err(e) => {
                        stopped = Some(format!("at t = {} s: {e}", s.t));
                        break;
                    }
                }
            }
            // The plant's inverse, where it is a closed form, rather than the
            // law at the recorded states: those are only as good as the safe
            // run that produced them (see `envelope::ideal_input_max`).
            let max_u = super::envelope::ideal_input_max(spec, &run, ts, estimate).unwrap_or(max_u);
            runs.push((format!("{}, {label}", run.name), on, max_u, stopped));
        }
    }
    Ok(EnvelopeStates { runs })
}

/// The initial state: everything at rest, θ̂ = θ_init, the reference at `t = 0`.
pub fn initial_state(spec: &Spec, plan: &CheckPlan) -> Result<StageInput<f64>, String> {
    let d = &spec.design;
    let runs = plan.envelope.runs(d.rho())?;
    let mut x = StageInput::zeros();
    let mut yr = vec![0.0; d.rho() + 1];
    runs[0].reference.eval(0.0, &mut yr);
    x.yr[..=d.rho()].copy_from_slice(&yr);
    x.y = 0.0;
    x.theta[..d.dim_theta()].copy_from_slice(d.theta_init());
    Ok(x)
}

/// Check `model`'s gains (its design) for `spec`'s plant on `plan`, with the
/// envelope states `env` (from [`envelope_states`]).
pub fn check(
    spec: &Spec,
    model: &LoopModel,
    plan: &CheckPlan,
    env: &EnvelopeStates,
) -> Result<Verdict, String> {
    let d = model.design();
    let rho = d.rho();
    let (theta, _) = nominal_theta(spec);
    let slow = model.with_sample_time_scaled(SAMPLE_MARGIN)?;
    let models = (model, &slow);
    let mut initial = Scan::new("initial state (at rest, t = 0)".into(), rho);
    initial.add(models, &theta, 0.0, &initial_state(spec, plan)?, true);
    let mut envelope = Vec::new();
    let stride = if plan.screen { SCREEN_EVERY } else { 1 };
    let failed = |s: &Scan| plan.screen && s.level() != Level::Pass;
    for (name, states, max_u, stopped) in &env.runs {
        let mut scan = Scan::new(format!("{name}: perfect tracking"), rho);
        if !failed(&initial) {
            for (k, (t, x)) in states.iter().enumerate().step_by(stride) {
                scan.add(models, &theta, *t, x, !plan.screen && k % 20 == 0);
                if failed(&scan) {
                    break;
                }
            }
        }
        envelope.push((scan, *max_u, stopped.clone()));
    }
    let mut closed = Vec::new();
    if plan.closed_loop && !plan.screen {
        for run in plan.envelope.runs(rho)? {
            let cl = closed_loop(spec, d, &theta, &run, &plan.run)?;
            let mut scan = Scan::new(format!("{}: closed loop", run.name), rho);
            for (k, (t, x)) in cl.states.iter().enumerate() {
                scan.add(models, &theta, *t, x, k % 20 == 0);
            }
            closed.push((scan, cl));
        }
    }
    Ok(Verdict {
        initial,
        envelope,
        closed,
    })
}

#[cfg(test)]
mod tests {
    use super::super::linear::Mode;
    use super::*;

    /// A scan of one state whose one-sample map has radius `r`.
    fn scan_with_radius(what: &str, r: f64) -> Scan {
        let mode = Mode {
            modulus: r,
            mu: (-r, 0.0),
            s: (r.ln() / 0.01, std::f64::consts::PI / 0.01),
        };
        let mut s = Scan::new(what.to_string(), 2);
        s.points = 1;
        s.worst = Some((
            0.0,
            Spectrum {
                dominant: mode,
                weakest: None,
                radius: r,
                saturated: false,
            },
        ));
        s.worst_margin = r;
        s
    }

    /// A check whose initial state linearises to a finite but huge radius
    /// and whose perfect-tracking scan stopped at a state it could not
    /// linearise (the shape of a design whose runs overflow): the summary
    /// reports the radius it did compute and the stopped scan, not the ∞
    /// the synthesis ranks such a verdict by.
    #[test]
    fn a_scan_that_stopped_does_not_turn_the_computed_radius_into_infinity() {
        let mut stopped = scan_with_radius("sine: perfect tracking", 3.0);
        stopped.failure = Some("at t = 0.5 s: the law is not finite".to_string());
        let v = Verdict {
            initial: scan_with_radius("initial state", 1e112),
            envelope: vec![(stopped, 1.0, None)],
            closed: Vec::new(),
        };
        assert_eq!(v.level(), Level::Fail);
        assert_eq!(v.worst_radius(), f64::INFINITY);
        assert_eq!(v.computed_radius(), (Some(1e112), 1));
        let mut text = String::new();
        super::super::text::verdict(&mut text, &v, None);
        let summary = text.lines().last().unwrap_or_default();
        assert_eq!(
            summary,
            "Sampled-loop check: FAIL: the sampled loop is unstable (largest spectral radius \
             1.0000e112; 1 scan not computable to the end, above)",
            "{text}"
        );

        // Nothing linearised at all: no radius to report.
        let mut none = Scan::new("initial state".to_string(), 2);
        none.failure = Some("at t = 0 s: the law is not finite".to_string());
        let v = Verdict {
            initial: none,
            envelope: Vec::new(),
            closed: Vec::new(),
        };
        assert_eq!(v.computed_radius(), (None, 1));
    }
}
