//! The flagship's headline relations on the realistic motor (Coulomb friction
//! 0.05 V, unmodelled 5th cogging harmonic, 1 µm encoder, 2.5 kHz, ±10 V),
//! with shortened runs (CI size; the main job, `cargo run --release --example
//! linear_motor`, runs 8–20 s). Errors count after the 2 s transient.
//!
//! What holds, and is asserted: ARC1 (`motor-friction.toml`: cogging,
//! friction in ẏ_r and a constant load, all adapted, with the spec's
//! least-squares estimator) beats ARC2 (the same law, Γ = 0 and no pull on
//! every disturbance amplitude) and the paper's basis alone on all four
//! experiments; meets the sine targets (max ≤ 8 µm, RMS ≤ 2 µm) and rests
//! within 2 µm on both point-to-point runs; is below the PID tuned for that
//! experiment in max and RMS error on all four, and rests 3× closer on the
//! point-to-point runs; brings b̂0 within 10 % by t = 5 s, which the direct law
//! alone does not; and stays stable with a 1.25× longer sample time and a 1.6×
//! larger plant gain (b0 at its bound). Every ARC controller here feeds its
//! filters `y` under the spec's `output_hold = "ramp"`; with `y_k` held the
//! loaded sine loses to the PID (`ramp_hold_is_what_wins_the_loaded_sine`).

use std::path::Path;

use arc::codegen::spec::{BasisExprs, Spec};
use arc::core::Controller;
use arc::sim::{
    rest_max_error, run_parallel, simulate, LinearMotor, Metrics, MotorExperiment, MotorParams,
    Pid, PidGains, SampledController, SimConfig,
};

/// The runs (s): the sines and the fast moves shortened (long enough for the
/// transient and, for P2P, at least two dwells after it); the slow moves at
/// the main job's 20 s, over which the estimate has settled (over the first
/// 10 s ARC1's RMS error is within 2 % of the tuned PID's, over 20 s 12 %
/// below).
fn duration(e: MotorExperiment) -> f64 {
    match e {
        MotorExperiment::P2pSlow => e.duration(),
        _ => 6.0,
    }
}

fn arc1() -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor-friction.toml");
    Spec::from_path(&path).expect("motor-friction.toml")
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Which {
    /// The spec's law with its estimator.
    Arc1,
    /// The same law without the estimator (the direct adaptation alone).
    Direct,
    /// ARC1's gains with the paper's four cogging functions only.
    Cogging,
    /// Γ = 0 on the disturbance amplitudes.
    Arc2,
    Pid(f64, f64),
}

struct Run {
    metrics: Metrics,
    /// Largest |e| over the dwells after the transient (m); 0 for the sines.
    rest: f64,
    /// b̂0 (θ̂ entry 2) at the first sample at or after t = 5 s.
    b0_at_5s: f64,
}

fn run(
    spec: &Spec,
    which: Which,
    e: MotorExperiment,
    ts: f64,
    plant: MotorParams,
) -> Result<Run, String> {
    let d = &spec.design;
    let first_c = d.n() + d.m() + 1;
    // The spec's sampled loop: T_s = `ts`, ±10 V, `y` fed under its hold.
    let controller = |d: arc::core::Design, basis: BasisExprs| {
        Controller::new(d, basis, ts, Some(10.0))
            .unwrap()
            .with_output_hold(spec.output_hold)
    };
    let estimator = spec
        .estimator
        .as_ref()
        .expect("ARC1's spec has an estimator");
    // The spec's estimator, pulling θ̂_j where `pulled(j)`.
    let estimated = |c: Controller<BasisExprs>, pulled: &dyn Fn(usize) -> bool| {
        let s = estimator.restricted(c.design().dim_theta(), pulled);
        Box::new(c.with_estimator(&s.spec()).unwrap())
    };
    let mut ctl: Box<dyn SampledController> = match which {
        Which::Arc1 => estimated(controller(*d, spec.basis.clone()), &|_| true),
        Which::Direct => Box::new(controller(*d, spec.basis.clone())),
        Which::Arc2 => {
            let mut gamma = d.gamma().to_vec();
            gamma[first_c..].fill(0.0);
            let d2 = d.with_gamma(&gamma).unwrap();
            estimated(controller(d2, spec.basis.clone()), &|j| j < first_c)
        }
        Which::Cogging => {
            let basis = BasisExprs {
                exprs: spec.basis.exprs[..4].to_vec(),
            };
            let d4 = d.first_disturbances(4).unwrap();
            estimated(controller(d4, basis), &|_| true)
        }
        Which::Pid(w, wi) => {
            let init = d.theta_init();
            Box::new(Pid::new(
                PidGains::with_poles(w, wi, -init[0], init[2]),
                ts,
                Some(10.0),
            ))
        }
    };
    let mut motor = LinearMotor::new(plant);
    let reference = e.reference();
    let t1 = duration(e);
    let cfg = SimConfig {
        duration: t1,
        sample_time: ts,
        ..SimConfig::default()
    };
    let trace = simulate(ctl.as_mut(), &mut motor, reference.as_ref(), &cfg)
        .map_err(|err| format!("{} {which:?}: {err}", e.name()))?;
    let t0 = e.eval_from();
    let dwells: Vec<_> = e.dwells(t1).into_iter().filter(|d| d.0 >= t0).collect();
    let k = trace.t.iter().position(|&t| t >= 5.0).unwrap_or(0);
    Ok(Run {
        metrics: Metrics::of(&trace, t0, t1),
        rest: rest_max_error(&trace, &dwells),
        b0_at_5s: trace
            .theta_hat
            .get(k)
            .and_then(|th| th.get(2).copied())
            .unwrap_or(f64::NAN),
    })
}

/// `text` (motor-friction.toml) with the last two basis functions and the
/// last two entries of every θ list (the estimator's too) dropped.
fn cogging_only(text: &str) -> String {
    let mut out = String::new();
    let mut in_basis = false;
    for line in text.lines() {
        let l = line.trim_start();
        if l.starts_with("basis = [") {
            in_basis = true;
        }
        if in_basis {
            if l.starts_with(']') {
                in_basis = false;
                out += "    \"cos(2*pi*y/P)\", \"sin(2*pi*y/P)\", \"cos(6*pi*y/P)\", \"sin(6*pi*y/P)\",\n]\n";
            } else if l.starts_with("basis") {
                out += "basis = [\n";
            }
            continue;
        }
        let list = [
            "theta_min",
            "theta_max",
            "theta_init",
            "gamma",
            "c_phi",
            "c_theta",
            "theta_true",
            "rate",
            "pull",
        ]
        .iter()
        .any(|k| l.starts_with(k));
        match (list, line.find('['), line.rfind(']')) {
            (true, Some(a), Some(b)) => {
                let items: Vec<&str> = line[a + 1..b].split(',').collect();
                out += &format!("{}[{}]\n", &line[..a], items[..items.len() - 2].join(","));
            }
            _ => out += &format!("{line}\n"),
        }
    }
    out
}

#[test]
fn the_cogging_only_design_is_the_spec_without_the_friction_and_load_entries() {
    // Independent of `Design::first_disturbances`: the spec text with q_5, q_6
    // and the last two entries of every list deleted, read by the spec reader.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor-friction.toml"),
    )
    .unwrap();
    let cut = cogging_only(&text);
    let by_hand = Spec::parse(&cut).unwrap_or_else(|e| panic!("{e}\n{cut}"));
    let d4 = arc1().design.first_disturbances(4).unwrap();
    let h = &by_hand.design;
    assert_eq!((d4.p(), d4.dim_theta()), (4, 7));
    assert_eq!(d4.theta_min(), h.theta_min());
    assert_eq!(d4.theta_max(), h.theta_max());
    assert_eq!(d4.theta_init(), h.theta_init());
    assert_eq!(d4.gamma(), h.gamma());
    assert_eq!(d4.k(), h.k());
    assert_eq!(d4.d_vector(), h.d_vector());
    for i in 1..=2 {
        let (a, b) = (d4.step(i), h.step(i));
        assert_eq!((a.g, a.eps1, a.eps2), (b.g, b.eps1, b.eps2));
        assert_eq!(a.c_phi, b.c_phi);
        assert_eq!(a.c_theta, b.c_theta);
    }
    assert_eq!(by_hand.basis.exprs, arc1().basis.exprs[..4]);
    // The estimator's lists are cut alike.
    let full = arc1().estimator.expect("ARC1's estimator");
    assert_eq!(by_hand.estimator, Some(full.restricted(7, |_| true)));
}

#[test]
fn arc1_beats_arc2_and_the_paper_basis_and_meets_its_targets() {
    let spec = arc1();
    let jobs: Vec<(MotorExperiment, Which)> = MotorExperiment::ALL
        .iter()
        .flat_map(|&e| [Which::Arc1, Which::Arc2, Which::Cogging].map(|w| (e, w)))
        .collect();
    let runs = run_parallel(&jobs, |&(e, w)| run(&spec, w, e, 4e-4, e.plant()));
    let get = |e: MotorExperiment, w: Which| {
        let i = jobs.iter().position(|j| *j == (e, w)).unwrap();
        runs[i].as_ref().unwrap_or_else(|err| panic!("{err}"))
    };
    for e in MotorExperiment::ALL {
        let (a1, a2, cog) = (
            get(e, Which::Arc1),
            get(e, Which::Arc2),
            get(e, Which::Cogging),
        );
        let um = |r: &Run| (r.metrics.max_error * 1e6, r.metrics.rms_error * 1e6);
        let ((m1, r1), (m2, r2), (mc, rc)) = (um(a1), um(a2), um(cog));
        eprintln!(
            "{:<10} ARC1 {m1:.2}/{r1:.2}  ARC2 {m2:.2}/{r2:.2}  cogging only {mc:.2}/{rc:.2} µm  rest {:.2} µm",
            e.name(),
            a1.rest * 1e6
        );
        // Margins: ARC2 measured ≥ 5× ARC1, the paper's basis ≥ 2.5×.
        assert!(2.0 * m1 < m2 && 2.0 * r1 < r2, "{}: ARC1 vs ARC2", e.name());
        assert!(
            1.5 * m1 < mc && 1.5 * r1 < rc,
            "{}: ARC1 vs cogging only",
            e.name()
        );
        assert_eq!(a1.metrics.saturated_fraction, 0.0, "{}", e.name());
        if e.moves().is_some() {
            assert!(
                a1.rest < 2e-6,
                "{}: rest error {:.2} µm > 2 µm",
                e.name(),
                a1.rest * 1e6
            );
        }
    }
    let sine = get(MotorExperiment::Sine, Which::Arc1);
    assert!(sine.metrics.max_error < 8e-6 && sine.metrics.rms_error < 2e-6);
}

#[test]
fn arc1_beats_the_tuned_pid_on_all_four_experiments_and_rests_closer() {
    // The PID's bandwidth ω and integral corner ω_i by a small sweep around
    // the main job's choices (best RMS on that experiment, this run length).
    let spec = arc1();
    let grid = [
        (450.0, 360.0),
        (450.0, 270.0),
        (600.0, 360.0),
        (600.0, 480.0),
        (800.0, 400.0),
    ];
    for e in MotorExperiment::ALL {
        let pids = run_parallel(&grid, |&(w, wi)| {
            run(&spec, Which::Pid(w, wi), e, 4e-4, e.plant()).ok()
        });
        let best = pids
            .iter()
            .flatten()
            .filter(|r| r.metrics.saturated_fraction == 0.0)
            .min_by(|a, b| a.metrics.rms_error.total_cmp(&b.metrics.rms_error))
            .expect("a stable PID");
        let a1 = run(&spec, Which::Arc1, e, 4e-4, e.plant()).unwrap();
        let um = |r: &Run| (r.metrics.max_error * 1e6, r.metrics.rms_error * 1e6);
        let ((m1, r1), (mp, rp)) = (um(&a1), um(best));
        eprintln!(
            "{:<10} ARC1 {m1:.2}/{r1:.2} µm, tuned PID {mp:.2}/{rp:.2} µm; rest {:.2} vs {:.2} µm",
            e.name(),
            a1.rest * 1e6,
            best.rest * 1e6,
        );
        assert!(m1 < mp && r1 < rp, "{}: ARC1 not below the PID", e.name());
        if e.moves().is_some() {
            assert!(
                3.0 * a1.rest < best.rest,
                "{}: rest error not 3× below the PID's",
                e.name()
            );
        }
    }
}

#[test]
fn ramp_hold_is_what_wins_the_loaded_sine() {
    // With y_k held the K-filters see a staircase half a sample behind y, and
    // ARC1's loaded-sine error is a 1 Hz sinusoid in phase with ẏ_r (measured
    // 3.68 / 1.98 µm over the main job's run, against the tuned PID's
    // 2.40 / 0.32); with y along the straight line between samples it is 1.12 / 0.26.
    // Asserted: the ramp hold at least halves both, and with y_k held ARC1
    // loses the loaded sine to the main job's tuned PID there (ω = 800,
    // ω_i = 400): its win on that experiment is the hold's.
    let ramp = arc1();
    assert_eq!(ramp.output_hold, arc::core::OutputHold::Ramp);
    let mut step = arc1();
    step.output_hold = arc::core::OutputHold::Step;
    let e = MotorExperiment::SineLoad;
    let runs = run_parallel(&[&ramp, &step], |s| run(s, Which::Arc1, e, 4e-4, e.plant()));
    let um = |r: &Result<Run, String>| {
        let r = r.as_ref().unwrap_or_else(|err| panic!("{err}"));
        (r.metrics.max_error * 1e6, r.metrics.rms_error * 1e6)
    };
    let ((mr, rr), (ms, rs)) = (um(&runs[0]), um(&runs[1]));
    eprintln!("loaded sine, ARC1: ramp hold {mr:.2}/{rr:.2} µm, step hold {ms:.2}/{rs:.2} µm");
    assert!(
        2.0 * mr < ms && 2.0 * rr < rs,
        "the ramp hold does not halve the error"
    );
    let pid = run(&ramp, Which::Pid(800.0, 400.0), e, 4e-4, e.plant()).unwrap();
    assert!(
        rs > pid.metrics.rms_error * 1e6,
        "the step hold already beats the PID"
    );
}

#[test]
fn the_estimator_brings_b0_within_10_percent_where_the_direct_law_does_not() {
    // On the sine, b0 = 50 and b̂0(0) = 25. The direct adaptation learns from
    // tracking errors at the encoder quantum and leaves b̂0 near its start;
    // with the estimator it is within 10 % by t = 5 s (the target).
    let spec = arc1();
    let e = MotorExperiment::Sine;
    let runs = run_parallel(&[Which::Arc1, Which::Direct], |&w| {
        run(&spec, w, e, 4e-4, e.plant())
    });
    let truth = e.plant().b0;
    let err = |r: &Result<Run, String>| {
        let r = r.as_ref().unwrap_or_else(|err| panic!("{err}"));
        (r.b0_at_5s - truth).abs() / truth
    };
    let (with, without) = (err(&runs[0]), err(&runs[1]));
    eprintln!(
        "b̂0 at 5 s: {:+.1} % with the estimator, {:+.1} % without",
        100.0 * with,
        100.0 * without
    );
    assert!(with < 0.10, "with the estimator: {:.1} %", 100.0 * with);
    assert!(without > 0.3, "without: {:.1} %", 100.0 * without);
}

#[test]
fn arc1_is_stable_with_margin() {
    // The sampled loop survives a 1.25× longer sample time (2.5 → 2 kHz) and
    // a 1.6× larger input gain (b0 = 80, the bound of θ, a1 scaled alike),
    // where the estimator takes b̂0 toward 80: no sample saturates and the
    // error stays bounded.
    let spec = arc1();
    let mut heavy = MotorParams::default();
    heavy.b0 *= 1.6;
    heavy.a1 *= 1.6;
    let cases = [
        (MotorExperiment::Sine, 5e-4, MotorParams::default()),
        (MotorExperiment::P2pFast, 5e-4, MotorParams::default()),
        (MotorExperiment::Sine, 4e-4, heavy.clone()),
        (MotorExperiment::P2pFast, 4e-4, heavy.clone()),
        // The slow moves at the bound: their estimate of b0 rises late,
        // where g_1 = 400 was already unstable (20 µm, growing).
        (MotorExperiment::P2pSlow, 4e-4, heavy),
    ];
    let runs = run_parallel(&cases, |(e, ts, p)| {
        run(&spec, Which::Arc1, *e, *ts, p.clone())
    });
    for ((e, ts, p), r) in cases.iter().zip(&runs) {
        let r = r.as_ref().unwrap_or_else(|err| panic!("{err}"));
        let (m, rms) = (r.metrics.max_error * 1e6, r.metrics.rms_error * 1e6);
        eprintln!(
            "{:<10} T_s {ts:e} b0 {}: max {m:.2} µm RMS {rms:.2} µm",
            e.name(),
            p.b0
        );
        assert_eq!(
            r.metrics.saturated_fraction,
            0.0,
            "{} T_s {ts} b0 {}",
            e.name(),
            p.b0
        );
        assert!(
            m < 40.0 && rms < 6.0,
            "{} T_s {ts} b0 {}: {m} / {rms} µm",
            e.name(),
            p.b0
        );
    }
}
