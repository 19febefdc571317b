//! The controllers the flagship compares, and the PID's tuning sweep.
//!
//! | row | controller |
//! |---|---|
//! | `ARC1` | `motor-friction.toml`: cogging, friction `tanh(ẏ_r/V_S)` and a constant load, all adapted, with the spec's least-squares estimator pulling θ̂ toward its estimate ([`with_estimator`]) |
//! | `ARC1_direct` | the same law without the estimator: the direct adaptation alone |
//! | `ARC1_cogging` | ARC1 (with its estimator) with the paper's basis only (cogging; friction and load left to the robust terms) |
//! | `ARC2` | ARC1's law with Γ = 0 and no pull on every disturbance amplitude (cogging, friction, load): only a1, b0 adapted (directly and by the estimator) — the paper's ARC2 ("without cogging compensation") extended to the new basis |
//! | `DRC` | ARC1's law with Γ = 0 throughout: the deterministic robust controller |
//! | `PID` | PID + the nominal model's feed-forward, ω and ω_i chosen per experiment by [`sweep_pid`] |
//! | `ARC1_paper_gains` | `motor-paper.toml`: the paper's printed gains (saturate at 2.5 kHz) |

use arc::codegen::spec::{BasisExprs, Spec};
use arc::core::{Basis, Controller, Design};
use arc::sim::{
    run_parallel, simulate, LinearMotor, Metrics, MotorExperiment, Pid, PidGains,
    SampledController, SimConfig,
};

/// The controllers compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    Arc1,
    Arc1Direct,
    Arc1Cogging,
    Arc2,
    Drc,
    Pid,
    Arc1Paper,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Arc1 => "ARC1",
            Kind::Arc1Direct => "ARC1_direct",
            Kind::Arc1Cogging => "ARC1_cogging",
            Kind::Arc2 => "ARC2",
            Kind::Drc => "DRC",
            Kind::Pid => "PID",
            Kind::Arc1Paper => "ARC1_paper_gains",
        }
    }
}

/// Number of cogging functions at the head of ARC1's basis.
pub const COGGING: usize = 4;

/// The parameter names of ARC1's θ (the cogging-only row uses the first 7).
pub const NAMES: [&str; 9] = ["-a1", "-a0", "b0", "c1", "c2", "c3", "c4", "c_f", "c_0"];

/// ARC1's design with only the paper's cogging functions: the same observer,
/// bounds, rates and gains, the friction and load functions dropped.
pub fn cogging_only(spec: &Spec) -> (Design, BasisExprs) {
    let design = spec
        .design
        .first_disturbances(COGGING)
        .expect("a sub-design of a valid design is valid");
    let basis = BasisExprs {
        exprs: spec.basis.exprs[..COGGING].to_vec(),
    };
    (design, basis)
}

/// `controller` with the spec's `[estimator]` (its lists cut to the
/// controller's dim θ), pulling θ̂_j only where `pulled(j)`; `controller`
/// itself when the spec has no estimator.
pub fn with_estimator<B: Basis>(
    spec: &Spec,
    controller: Controller<B>,
    pulled: impl Fn(usize) -> bool,
) -> Controller<B> {
    let Some(settings) = &spec.estimator else {
        return controller;
    };
    let settings = settings.restricted(controller.design().dim_theta(), pulled);
    controller
        .with_estimator(&settings.spec())
        .expect("the spec's estimator is valid at 2.5 kHz")
}

/// An ARC controller at the motor's 2.5 kHz with the ±10 V limit, its
/// filters fed `y` under `spec`'s `[controller] output_hold`.
pub fn controller(spec: &Spec, design: Design, basis: BasisExprs) -> Controller<BasisExprs> {
    Controller::new(design, basis, 4e-4, Some(10.0))
        .expect("valid controller")
        .with_output_hold(spec.output_hold)
}

/// [`controller`], boxed.
fn arc(spec: &Spec, design: Design, basis: BasisExprs) -> Box<dyn SampledController> {
    Box::new(controller(spec, design, basis))
}

/// The controller `kind` (the PID with `pid` gains).
pub fn build(kind: Kind, arc1: &Spec, paper: &Spec, pid: PidGains) -> Box<dyn SampledController> {
    let d = &arc1.design;
    let mut gamma = d.gamma().to_vec();
    let first_c = d.n() + d.m() + 1;
    match kind {
        Kind::Arc1 => Box::new(with_estimator(
            arc1,
            controller(arc1, *d, arc1.basis.clone()),
            |_| true,
        )),
        Kind::Arc1Direct => arc(arc1, *d, arc1.basis.clone()),
        Kind::Arc1Cogging => {
            let (design, basis) = cogging_only(arc1);
            Box::new(with_estimator(
                arc1,
                controller(arc1, design, basis),
                |_| true,
            ))
        }
        Kind::Arc2 => {
            gamma[first_c..].fill(0.0);
            let design = d.with_gamma(&gamma).expect("ARC2 rates");
            Box::new(with_estimator(
                arc1,
                controller(arc1, design, arc1.basis.clone()),
                |j| j < first_c,
            ))
        }
        Kind::Drc => {
            gamma.fill(0.0);
            arc(
                arc1,
                d.with_gamma(&gamma).expect("DRC rates"),
                arc1.basis.clone(),
            )
        }
        Kind::Pid => Box::new(Pid::new(pid, 4e-4, Some(10.0))),
        Kind::Arc1Paper => arc(paper, paper.design, paper.basis.clone()),
    }
}

/// Run `ctl` on experiment `e`'s motor and reference for its duration.
pub fn run_on(
    e: MotorExperiment,
    ctl: &mut dyn SampledController,
    duration: f64,
) -> Result<arc::sim::Trace, arc::sim::SimError> {
    let mut plant = LinearMotor::new(e.plant());
    let reference = e.reference();
    let cfg = SimConfig {
        duration,
        ..SimConfig::default()
    };
    simulate(ctl, &mut plant, reference.as_ref(), &cfg)
}

/// The PID's two knobs: the double closed-loop pole `−ω` (the bandwidth) and
/// the integral corner `−ω_i` (rad/s), both for the nominal model.
pub const SWEEP_OMEGA: [f64; 10] = [
    300.0, 350.0, 400.0, 450.0, 500.0, 550.0, 600.0, 700.0, 800.0, 1000.0,
];
/// `ω_i/ω` of the sweep.
pub const SWEEP_RATIO: [f64; 7] = [0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0];

/// One point of the sweep.
#[derive(Clone, Debug)]
pub struct SweepPoint {
    pub omega: f64,
    pub omega_i: f64,
    /// `None` if the loop diverged or saturated.
    pub metrics: Option<Metrics>,
}

/// The nominal model of the PID's feed-forward and pole placement: the
/// adaptive controllers' θ̂(0), a1 = 6.25, b0 = 25.
pub fn pid_gains(arc1: &Spec, omega: f64, omega_i: f64) -> PidGains {
    let init = arc1.design.theta_init();
    PidGains::with_poles(omega, omega_i, -init[0], init[2])
}

/// The PID sweep of experiment `e`: every (ω, ω_i/ω) of the grid, the whole
/// run; a run that saturates or diverges does not count. Returns the points
/// and the index of the one with the smallest RMS error after the transient.
pub fn sweep_pid(arc1: &Spec, e: MotorExperiment) -> (Vec<SweepPoint>, usize) {
    let grid: Vec<(f64, f64)> = SWEEP_OMEGA
        .iter()
        .flat_map(|&w| SWEEP_RATIO.iter().map(move |&r| (w, w * r)))
        .collect();
    let points = run_parallel(&grid, |&(omega, omega_i)| {
        let mut pid = Pid::new(pid_gains(arc1, omega, omega_i), 4e-4, Some(10.0));
        let metrics = run_on(e, &mut pid, e.duration())
            .ok()
            .map(|t| Metrics::of(&t, e.eval_from(), e.duration()))
            .filter(|m| m.saturated_fraction == 0.0);
        SweepPoint {
            omega,
            omega_i,
            metrics,
        }
    });
    let best = (0..points.len())
        .filter(|&i| points[i].metrics.is_some())
        .min_by(|&a, &b| {
            let rms = |i: usize| {
                points[i]
                    .metrics
                    .as_ref()
                    .map_or(f64::INFINITY, |m| m.rms_error)
            };
            rms(a).total_cmp(&rms(b))
        })
        .expect("some PID of the grid is stable");
    (points, best)
}
