//! The nominal closed-loop run: the spec's controller against the plant of the
//! class with the nominal θ on one reference of the envelope, as `arc sim`
//! runs it (RK4 sub-steps, the spec's `u_max`), recording what the check
//! reports: `max |u|`, `max |α_i|`, saturation and the tracking error at
//! every sample, the κ_i terms and the stage input every
//! [`RunSettings::every`] samples (for the linearisation). A run
//! that diverges keeps everything recorded up to the divergence.

use arc_core::stage::StageInput;
use arc_core::{Controller, Design, StateError};
use arc_sim::{simulate, ClassPlant, ControlSample, SampledController, SimConfig};

use super::envelope::EnvelopeRun;
use super::kappa::{stats, terms_at, StepStats, Terms};
use arc_codegen::spec::{BasisExprs, Spec};

/// Settings of a nominal run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunSettings {
    /// Sample time (s).
    pub sample_time: f64,
    /// Sensor quantum (0 = exact).
    pub quantum: f64,
    /// RK4 sub-steps per sample.
    pub substeps: usize,
    /// Record the stage input and the κ_i terms every this many samples.
    pub every: usize,
}

/// What a nominal run recorded.
#[derive(Clone, Debug)]
pub struct ClosedLoop {
    /// The reference's name.
    pub name: String,
    /// Samples run.
    pub samples: usize,
    /// The κ_i statistics per step.
    pub kappa: Vec<StepStats>,
    /// The fraction of samples at the actuator limit.
    pub saturated_fraction: f64,
    /// `max |u|` the law asked for (before the limit).
    pub max_abs_u: f64,
    /// `max |α_i|` per step.
    pub max_abs_alpha: Vec<f64>,
    /// `max |z_1|` over the run (true output).
    pub max_abs_e: f64,
    /// `max |z_1|` over the second half of the run (after the transient).
    pub late_abs_e: f64,
    /// The fraction of the second half's samples at the actuator limit.
    pub late_saturated_fraction: f64,
    /// `max |y_r|` over the run: the scale [`ClosedLoop::lost`] judges
    /// `late_abs_e` against.
    pub reference_scale: f64,
    /// `(t, x)` every [`RunSettings::every`] samples.
    pub states: Vec<(f64, StageInput<f64>)>,
    /// Why the run stopped early, if it did.
    pub stopped: Option<String>,
}

/// The largest `late_abs_e / reference_scale` of a run that still tracks.
pub const TRACKING_LOST: f64 = 0.25;
/// The largest share of the second half at the actuator limit of a run that
/// has not locked into it.
pub const LOCKED_AT_LIMIT: f64 = 0.5;

impl ClosedLoop {
    /// Why a run that stayed finite still fails, if it does: it locked into
    /// the actuator limit (more than [`LOCKED_AT_LIMIT`] of its second half
    /// saturated), or it does not track (its second half's `max |z_1|` above
    /// [`TRACKING_LOST`] times the reference's `max |y_r|`, when that is not
    /// 0). A loop in a limit cycle at ±u_max, or one that a sensor quantum
    /// drives there, has a linearisation that may look stable; its run does
    /// not.
    pub fn lost(&self) -> Option<String> {
        if self.stopped.is_some() {
            return None;
        }
        if self.late_saturated_fraction > LOCKED_AT_LIMIT {
            return Some(format!(
                "{}: locked at the actuator limit ({:.1} % of the second half saturated)",
                self.name,
                100.0 * self.late_saturated_fraction
            ));
        }
        // A reference at rest has no scale to judge a tracking error by.
        if self.reference_scale > 0.0 && self.late_abs_e > TRACKING_LOST * self.reference_scale {
            return Some(format!(
                "{}: does not track (max |z_1| after the transient {:.4e}, {:.0} % of the reference's max |y_r| = {:.4e})",
                self.name,
                self.late_abs_e,
                100.0 * self.late_abs_e / self.reference_scale,
                self.reference_scale
            ));
        }
        None
    }
}

struct Recording<'a> {
    ctl: Controller<BasisExprs>,
    basis: &'a BasisExprs,
    every: usize,
    k: usize,
    terms: Vec<(f64, Vec<Terms>)>,
    states: Vec<(f64, StageInput<f64>)>,
    saturated: usize,
    max_u: f64,
    max_alpha: Vec<f64>,
}

impl SampledController for Recording<'_> {
    fn sample(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<ControlSample, StateError> {
        let x = self.ctl.stage_input(t, y, yr)?;
        let s = self.ctl.step(t, y, yr)?;
        if self.k % self.every == 0 {
            let ts = self.ctl.zoh().sample_time();
            self.terms
                .push((t, terms_at(self.ctl.design(), self.basis, &x, &s.law, ts)));
            self.states.push((t, x));
        }
        self.k += 1;
        self.saturated += usize::from(s.saturated);
        self.max_u = self.max_u.max(s.u_law.abs());
        for (m, a) in self.max_alpha.iter_mut().zip(&s.law.alpha) {
            *m = m.max(a.abs());
        }
        Ok(ControlSample {
            u: s.u,
            saturated: s.saturated,
        })
    }
    fn theta_hat(&self) -> &[f64] {
        self.ctl.theta_hat()
    }
}

/// Run `design` (with `spec`'s basis and `u_max`) against the plant with
/// parameters `theta` on `run`.
pub fn closed_loop(
    spec: &Spec,
    design: &Design,
    theta: &[f64],
    run: &EnvelopeRun,
    settings: &RunSettings,
) -> Result<ClosedLoop, String> {
    let rho = design.rho();
    let ctl = Controller::new(
        *design,
        spec.basis.clone(),
        settings.sample_time,
        spec.u_max,
    )
    .map_err(|e| e.to_string())?
    .with_output_hold(spec.output_hold);
    let mut rec = Recording {
        ctl,
        basis: &spec.basis,
        every: settings.every.max(1),
        k: 0,
        terms: Vec::new(),
        states: Vec::new(),
        saturated: 0,
        max_u: 0.0,
        max_alpha: vec![0.0; rho],
    };
    // The class plant's disturbance q(y, t)ᵀc reads the run's reference.
    let mut plant = ClassPlant::new(design, theta, spec.basis.clone())
        .with_reference(Box::new(run.reference.clone()));
    let cfg = SimConfig {
        duration: run.duration,
        sample_time: settings.sample_time,
        substeps: settings.substeps,
        quantum: settings.quantum,
        rho,
        record_every: 1,
    };
    let max_abs = |v: &[f64]| v.iter().fold(0.0_f64, |a, e| a.max(e.abs()));
    let (e, late_saturated_fraction, reference_scale, stopped) =
        match simulate(&mut rec, &mut plant, run.reference.as_ref(), &cfg) {
            Ok(trace) => {
                let late = &trace.saturated[trace.saturated.len() / 2..];
                let sat = late.iter().filter(|&&s| s).count() as f64 / late.len().max(1) as f64;
                let scale = max_abs(&trace.yr);
                (trace.e, sat, scale, None)
            }
            Err(err) => (Vec::new(), 1.0, 0.0, Some(err.to_string())),
        };
    let samples = rec.k;
    let half = e.len() / 2;
    Ok(ClosedLoop {
        name: run.name.clone(),
        samples,
        kappa: stats(&rec.terms, rho),
        saturated_fraction: rec.saturated as f64 / samples.max(1) as f64,
        max_abs_u: rec.max_u,
        max_abs_alpha: rec.max_alpha,
        max_abs_e: if stopped.is_some() {
            f64::INFINITY
        } else {
            max_abs(&e)
        },
        late_abs_e: if stopped.is_some() {
            f64::INFINITY
        } else {
            max_abs(&e[half..])
        },
        late_saturated_fraction,
        reference_scale,
        states: rec.states,
        stopped,
    })
}

#[cfg(test)]
mod tests {
    use super::ClosedLoop;

    /// A finite run with the given late error, late saturation and reference
    /// scale (everything else inert).
    fn run(late_abs_e: f64, late_saturated_fraction: f64, reference_scale: f64) -> ClosedLoop {
        ClosedLoop {
            name: "sine".into(),
            samples: 100,
            kappa: Vec::new(),
            saturated_fraction: late_saturated_fraction / 2.0,
            max_abs_u: 1.0,
            max_abs_alpha: Vec::new(),
            max_abs_e: late_abs_e,
            late_abs_e,
            late_saturated_fraction,
            reference_scale,
            states: Vec::new(),
            stopped: None,
        }
    }

    /// The two rules at their thresholds (¼ of max |y_r|, half the second
    /// half saturated), and a reference at rest, which has no scale.
    #[test]
    fn a_run_is_lost_when_locked_or_not_tracking() {
        assert_eq!(run(0.2, 0.0, 1.0).lost(), None);
        assert!(run(0.3, 0.0, 1.0)
            .lost()
            .unwrap()
            .contains("does not track"));
        assert_eq!(run(0.0, 0.5, 1.0).lost(), None);
        assert!(run(0.0, 0.6, 1.0)
            .lost()
            .unwrap()
            .contains("locked at the actuator limit"));
        assert_eq!(run(1e-12, 0.0, 0.0).lost(), None);
        let mut stopped = run(1.0, 1.0, 1.0);
        stopped.stopped = Some("at t = 1 s".into());
        assert_eq!(
            stopped.lost(),
            None,
            "a stopped run fails as diverged, not as lost"
        );
    }
}
