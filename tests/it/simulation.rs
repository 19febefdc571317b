//! The closed-loop simulator: Theorem 1 B for a ρ = 3 plant of the class
//! (parametric uncertainty only: the tracking error keeps falling), the
//! motor experiments keep θ̂ in its bounds and u finite for every controller,
//! and cogging adaptation pays where cogging dominates (slow point-to-point).

use arc::core::{Basis, Complex, Controller, Design, DesignSpec, ObserverSpec, Scalar, StepSpec};
use arc::sim::reference::{FadedSine, SCurve};
use arc::sim::{simulate, ClassPlant, LinearMotor, Metrics, MotorParams, Pid, PidGains, SimConfig};

use crate::motor_law::motor_spec;

/// A bounded, time-dependent basis for the closed loop: q = [sin(y)·cos(2t), atan(y)].
struct BoundedBasis;

impl Basis for BoundedBasis {
    fn len(&self) -> usize {
        2
    }
    fn eval<S: Scalar>(&self, y: S, t: S, _yr: &[S; 3], out: &mut [S]) {
        out[0] = y.sin() * t.scale(2.0).cos();
        out[1] = y.atan();
    }
}

#[test]
fn rho3_plant_tracking_error_keeps_falling() {
    // n = 3, m = 0, l = 1, −a0 known, p = 2; the true θ inside the bounds, θ̂(0)
    // at their middle; C_φ = 1 so that Theorem 1's condition 1 ≥ (3/4)·2/C_θ²
    // holds. The canonical law's gains grow with the state (the (∂α/∂y)²/(4ε)
    // terms), so the sampled loop needs moderate rates: Γ = 5 at 10 kHz (Γ = 10
    // already drives κ·T_s past the discrete stability limit within 1.2 s).
    let dim = 6;
    let (c_phi, c_theta) = (vec![1.0; dim], vec![2.0; dim]);
    let steps: Vec<StepSpec<'_>> = (1..=3)
        .map(|i| StepSpec {
            g: 2.0,
            eps1: 1.0,
            eps2: 1.0,
            c_phi: &c_phi,
            c_theta: if i == 1 { &[] } else { &c_theta },
        })
        .collect();
    let poles = [
        Complex::real(-5.0),
        Complex::real(-6.0),
        Complex::real(-7.0),
    ];
    let (min, max) = (
        [-0.6, -0.6, -0.3, 0.5, -0.6, -0.6],
        [0.6, 0.6, -0.3, 2.0, 0.6, 0.6],
    );
    let init = [0.0, 0.0, -0.3, 1.25, 0.0, 0.0];
    let design = Design::new(&DesignSpec {
        n: 3,
        m: 0,
        d: &[1.0, 1.5],
        p: 2,
        observer: ObserverSpec::Poles(&poles),
        theta_min: &min,
        theta_max: &max,
        theta_init: &init,
        gamma: &[5.0; 6],
        steps: &steps,
    })
    .expect("design");
    assert!(arc::core::theorem::theorem1_condition(&design).all(|r| r.holds()));
    let theta_true = [-0.4, 0.3, -0.3, 1.6, 0.35, -0.25];
    let mut plant = ClassPlant::new(&design, &theta_true, BoundedBasis);
    let mut ctl = Controller::new(design, BoundedBasis, 1e-4, None).expect("controller");
    let reference = FadedSine::new(0.2, 0.2, 2.0, 4).expect("reference");
    let cfg = SimConfig {
        duration: 60.0,
        sample_time: 1e-4,
        substeps: 2,
        quantum: 0.0,
        rho: 3,
        record_every: 10,
    };
    let trace = simulate(&mut ctl, &mut plant, &reference, &cfg).expect("simulation");
    // RMS over 10 s windows (two reference periods; the basis' cos 2t is not
    // commensurate, so window maxima jitter).
    let rms: Vec<f64> = (0..6)
        .map(|w| Metrics::of(&trace, 10.0 * w as f64, 10.0 * (w + 1) as f64).rms_error)
        .collect();
    let peak: Vec<f64> = (0..6)
        .map(|w| Metrics::of(&trace, 10.0 * w as f64, 10.0 * (w + 1) as f64).max_error)
        .collect();
    eprintln!("ρ = 3 RMS e per 10 s: {rms:?}, max |e|: {peak:?}");
    for w in 1..rms.len() {
        assert!(
            rms[w] < rms[w - 1],
            "error did not fall in window {w}: {rms:?}"
        );
    }
    assert!(rms[5] < 0.8 * rms[1], "{rms:?}");
    // Regression ceilings, not expected values: 1.5× what this test measured
    // on its base (main at ff38777): after the first window max |e| ≤ 2.79e-3
    // (window 2) and 2.03e-3 in the last, RMS 1.09e-3 in the last.
    for (w, e) in peak.iter().enumerate().skip(1) {
        assert!(*e <= 4.2e-3, "window {w}: max |e| = {e:e} above 4.2e-3");
    }
    assert!(
        peak[5] <= 3.0e-3,
        "last window: max |e| = {:e} above 3e-3",
        peak[5]
    );
    assert!(
        rms[5] <= 1.6e-3,
        "last window: RMS e = {:e} above 1.6e-3",
        rms[5]
    );
    for th in &trace.theta_hat {
        for (j, v) in th.iter().enumerate() {
            assert!(*v >= min[j] && *v <= max[j]);
        }
    }
}

fn motor_run(
    params: MotorParams,
    gamma_mask: &[bool; 7],
    slow: bool,
    duration: f64,
) -> (Metrics, Vec<Vec<f64>>, Vec<f64>) {
    let spec = motor_spec();
    let gamma: Vec<f64> = spec
        .design
        .gamma()
        .iter()
        .zip(gamma_mask)
        .map(|(g, keep)| if *keep { *g } else { 0.0 })
        .collect();
    let design = spec.design.with_gamma(&gamma).expect("rates");
    let mut ctl =
        Controller::new(design, spec.basis.clone(), 4e-4, Some(10.0)).expect("controller");
    let mut plant = LinearMotor::new(params);
    let cfg = SimConfig {
        duration,
        ..SimConfig::default()
    };
    let trace = if slow {
        simulate(&mut ctl, &mut plant, &SCurve::paper_slow(), &cfg)
    } else {
        simulate(
            &mut ctl,
            &mut plant,
            &FadedSine::new(0.05, 1.0, 0.5, 3).expect("sine"),
            &cfg,
        )
    }
    .expect("simulation");
    (Metrics::of(&trace, 1.0, duration), trace.theta_hat, trace.u)
}

#[test]
fn motor_runs_keep_estimates_in_bounds_and_inputs_finite() {
    let spec = motor_spec();
    let (lo, hi) = (
        spec.design.theta_min().to_vec(),
        spec.design.theta_max().to_vec(),
    );
    // Regression ceilings on max |e| and RMS e over [1, 3] s (µm), one row per
    // (experiment, Γ mask): 1.5× what each run measured on this test's base
    // (main at ff38777), rounded up — not expected values. Measured: sine
    // 18.5/8.6, 50.3/22.3, 52.1/29.0; sine with load 17.7/7.1, 27.5/12.1,
    // 46.0/24.1; slow p2p 17.6/10.8, 26.8/12.4, 36.9/24.4.
    let ceilings: [[(f64, f64); 3]; 3] = [
        [(28.0, 13.0), (76.0, 34.0), (79.0, 44.0)],
        [(27.0, 11.0), (42.0, 19.0), (70.0, 37.0)],
        [(27.0, 17.0), (41.0, 19.0), (56.0, 37.0)],
    ];
    for ((params, slow), ceiling) in [
        (MotorParams::default(), false),
        (MotorParams::default().with_load(), false),
        (MotorParams::default(), true),
    ]
    .into_iter()
    .zip(ceilings)
    {
        for (mask, (max_ceiling, rms_ceiling)) in [
            [true; 7],
            [true, true, true, false, false, false, false],
            [false; 7],
        ]
        .into_iter()
        .zip(ceiling)
        {
            let (metrics, thetas, us) = motor_run(params.clone(), &mask, slow, 3.0);
            eprintln!(
                "load {}, slow {slow}, Γ mask {mask:?}: max |e| {:.3} µm, RMS {:.3} µm",
                params.b0 != 50.0,
                metrics.max_error * 1e6,
                metrics.rms_error * 1e6
            );
            assert!(us.iter().all(|u| u.is_finite() && u.abs() <= 10.0));
            assert!(
                metrics.max_error <= max_ceiling * 1e-6 && metrics.rms_error <= rms_ceiling * 1e-6,
                "slow {slow}, mask {mask:?}: max |e| {:.2} µm / RMS {:.2} µm above the ceilings {max_ceiling} / {rms_ceiling} µm",
                metrics.max_error * 1e6,
                metrics.rms_error * 1e6
            );
            for th in &thetas {
                for j in 0..7 {
                    assert!(
                        th[j] >= lo[j] && th[j] <= hi[j],
                        "θ̂[{j}] = {} outside its bounds",
                        th[j]
                    );
                }
            }
        }
    }
    // The PID through the same driver.
    let init = spec.design.theta_init();
    let mut pid = Pid::new(
        PidGains::for_bandwidth(200.0, -init[0], init[2]),
        4e-4,
        Some(10.0),
    );
    let mut plant = LinearMotor::new(MotorParams::default());
    let cfg = SimConfig {
        duration: 3.0,
        ..SimConfig::default()
    };
    let trace = simulate(&mut pid, &mut plant, &SCurve::paper_fast(), &cfg).expect("PID run");
    assert!(trace.u.iter().all(|u| u.is_finite()));
    let pid_metrics = Metrics::of(&trace, 1.0, 3.0);
    eprintln!(
        "PID: max |e| {:.3} µm, RMS {:.3} µm",
        pid_metrics.max_error * 1e6,
        pid_metrics.rms_error * 1e6
    );
    // Regression ceiling: 1.5× the 55.2 µm (RMS 14.4 µm) measured on this
    // test's base (main at ff38777), not an expected value.
    assert!(
        pid_metrics.max_error <= 83e-6 && pid_metrics.rms_error <= 22e-6,
        "PID: max |e| {:.2} µm / RMS {:.2} µm above the 83 / 22 µm ceilings",
        pid_metrics.max_error * 1e6,
        pid_metrics.rms_error * 1e6
    );
}

#[test]
fn cogging_adaptation_beats_fixed_cogging_at_low_speed() {
    // Slow point-to-point: ARC1 (cogging amplitudes adapted) vs ARC2 (Γ = 0 on them).
    let (arc1, _, _) = motor_run(MotorParams::default(), &[true; 7], true, 10.0);
    let (arc2, _, _) = motor_run(
        MotorParams::default(),
        &[true, true, true, false, false, false, false],
        true,
        10.0,
    );
    eprintln!(
        "slow p2p max |e|: ARC1 {:.2} µm, ARC2 {:.2} µm",
        arc1.max_error * 1e6,
        arc2.max_error * 1e6
    );
    assert!(arc1.max_error < 0.7 * arc2.max_error && arc1.rms_error < 0.7 * arc2.rms_error);
}
