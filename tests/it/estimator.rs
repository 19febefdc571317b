//! The least-squares estimator (`arc_core::estimator`) in a closed loop on a
//! plant of the class.
//!
//! The regression it fits, `y = ξ_n,1 + θᵀω⁽¹⁾`, holds in continuous time; the
//! sampled filters see `y_k` held over each sample, a staircase that lags
//! `y` by `T_s/2` on average. Derived by hand (docs of the estimator module):
//! fitting `y_k` itself leaves the error `≈ (T_s/2) ẏ`, and since the
//! velocity regressor `ξ_1,1 ≈ ẏ/k_2` at low frequency, the fit's `−â_1`
//! comes out too large by about `k_2 T_s/2` (5.12 here); fitting the half-sample
//! output `ȳ_k = (y_k + y_(k−1))/2` removes it. A batch least-squares fit
//! written here (normal equations, Gaussian elimination) on the controller's
//! own recorded filter states measures both, and the online estimate is
//! checked against the truth.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::stage::{output_regressor, StageInput};
use arc::core::{Controller, OutputHold, StateError};
use arc::sim::{ClassPlant, MotorExperiment, Plant};

fn arc1() -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor-friction.toml");
    Spec::from_path(&path).expect("motor-friction.toml")
}

/// Solve the small dense system `a x = b` (partial pivoting).
fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        a.swap(c, p);
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r][c] / a[c][c];
            for k in c..n {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| a[r][k] * x[k]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x
}

#[test]
fn the_half_sample_output_removes_the_lag_bias_of_the_velocity_parameter() {
    // With each sample held, the fit to y_k is biased by k_2 T_s/2 and the
    // fit to ȳ_k is not; with the ramp hold (the law's η is the filter of y
    // drawn straight between samples, no lag) it is the other way round, which
    // is why the estimator fits y_k under that hold.
    for hold in [OutputHold::Step, OutputHold::Ramp] {
        lag_fit(hold);
    }
}

fn lag_fit(hold: OutputHold) {
    let spec = arc1();
    let d = spec.design;
    let theta = spec.theta_true.clone().expect("[simulation] theta_true");
    let est = spec.estimator.as_ref().expect("[estimator]");
    let ts = 4e-4;
    let e = MotorExperiment::Sine;
    let mut plant = ClassPlant::new(&d, &theta, spec.basis.clone()).with_reference(e.reference());
    let reference = e.reference();
    let mut ctl = Controller::new(d, spec.basis.clone(), ts, Some(10.0))
        .unwrap()
        .with_output_hold(hold)
        .with_estimator(&est.spec())
        .unwrap();
    let dim = d.dim_theta();
    let estimated: Vec<usize> = d.uncertain().to_vec();
    let q = estimated.len();
    // Normal equations of the fits to y_k and to ȳ_k, from t = 1 s.
    let mut ata = vec![vec![0.0; q]; q];
    let (mut atb_y, mut atb_mid) = (vec![0.0; q], vec![0.0; q]);
    let mut y_prev = 0.0;
    let samples = (6.0 / ts) as usize;
    for k in 0..samples {
        let t = k as f64 * ts;
        let y = plant.output(t);
        let mut yr = [0.0; 3];
        reference.eval(t, &mut yr);
        let x: StageInput<f64> = ctl.stage_input(t, y, &yr).unwrap();
        let mut w = [0.0; 16];
        let xi = output_regressor(&d, &x, &mut w);
        if t >= 1.0 {
            // Known parameters enter with their value (a0 = 0 here).
            let known: f64 = (0..dim)
                .filter(|j| !estimated.contains(j))
                .map(|j| theta[j] * w[j])
                .sum();
            let mid = 0.5 * (y + y_prev);
            for (a, &r) in estimated.iter().enumerate() {
                atb_y[a] += w[r] * (y - xi - known);
                atb_mid[a] += w[r] * (mid - xi - known);
                for (b, &s) in estimated.iter().enumerate() {
                    ata[a][b] += w[r] * w[s];
                }
            }
        }
        y_prev = y;
        let s = ctl.step(t, y, &yr).unwrap();
        plant.advance(t, ts, s.u, 10);
    }
    let fit_y = solve(ata.clone(), atb_y);
    let fit_mid = solve(ata, atb_mid);
    let k2 = d.k()[1];
    let predicted = k2 * ts / 2.0;
    let bias_y = fit_y[0] - theta[0];
    let bias_mid = fit_mid[0] - theta[0];
    eprintln!(
        "{hold:?}: −a1: truth {}, fit to y_k {:.3} (bias {bias_y:+.3}, predicted {predicted:+.3}), fit to ȳ_k {:.3} (bias {bias_mid:+.3})",
        theta[0], fit_y[0], fit_mid[0]
    );
    // Within 20 %: the fit also lets the friction regressor tanh(ẏ_r/V_S),
    // which correlates with ẏ, take part of the (T_s/2) ẏ error (measured:
    // 87 % of it lands on −a1).
    let (lagged, level) = match hold {
        OutputHold::Step => (bias_y, bias_mid),
        // The law's η is a half sample ahead of the held one: ȳ now lags.
        OutputHold::Ramp => (-bias_mid, bias_y),
    };
    assert!(
        (lagged / predicted - 1.0).abs() < 0.2,
        "{hold:?}: the lag bias {lagged} is not k_2 T_s/2 = {predicted}"
    );
    assert!(
        level.abs() < 0.05 * predicted,
        "{hold:?}: the unbiased fit leaves {level}"
    );
    // The online estimate (forgetting over 2 s, rate limit and cap
    // included): within 5 %.
    let online = ctl.estimator().unwrap().estimate(&d);
    for (j, name) in [(0, "−a1"), (2, "b0")] {
        let rel = (online[j] - theta[j]).abs() / theta[j].abs();
        eprintln!(
            "{hold:?}: online {name}: {:.3} (truth {})",
            online[j], theta[j]
        );
        assert!(
            rel < 0.05,
            "{hold:?}: {name}: {} vs {}",
            online[j],
            theta[j]
        );
    }
}

/// ARC1 with its estimator after five samples (`y` rising by 0.1 mm per
/// sample at a fixed reference `yr`), with its spec and that `yr`.
fn warmed_up() -> (Spec, Controller<arc::codegen::spec::BasisExprs>, [f64; 3]) {
    let spec = arc1();
    let est = spec.estimator.clone().unwrap();
    let mut ctl = Controller::new(spec.design, spec.basis.clone(), 4e-4, Some(10.0))
        .unwrap()
        .with_estimator(&est.spec())
        .unwrap();
    let yr = [1e-3, 1e-2, 0.1];
    for k in 0..5 {
        ctl.step(k as f64 * 4e-4, 1e-4 * k as f64, &yr).unwrap();
    }
    (spec, ctl, yr)
}

#[test]
fn a_refused_sample_leaves_the_estimator_untouched() {
    let (_, mut ctl, yr) = warmed_up();
    let before = ctl.estimator().unwrap().clone();
    let theta_before = ctl.theta_hat().to_vec();
    // Time not increasing: refused before anything moves.
    let err = ctl.step(0.0, 1e-3, &yr).unwrap_err();
    assert!(matches!(err, StateError::TimeNotIncreasing { .. }), "{err}");
    assert_eq!(ctl.estimator().unwrap(), &before);
    assert_eq!(ctl.theta_hat(), &theta_before[..]);
    // The next accepted sample moves it.
    ctl.step(5.0 * 4e-4, 1e-3, &yr).unwrap();
    assert_ne!(ctl.estimator().unwrap(), &before);
}

#[test]
fn a_sample_refused_after_the_law_leaves_the_estimator_untouched() {
    // A refusal that comes after check_sample passes: the basis exp(y)
    // overflows at y = 800, so the law (which reads q through ψ') is not
    // finite (tests/it/nonfinite_basis.rs). The estimator would run later in
    // the same sample; it must not have moved.
    let spec =
        Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/it/exp_basis.toml"))
            .expect("exp_basis.toml");
    let ts = spec.sample_time.expect("sample time");
    let (rate, pull) = ([1.0, 1.0, 1.0, 0.0, 1.0], [5.0, 5.0, 5.0, 0.0, 5.0]);
    let est = arc::core::estimator::EstimatorSpec {
        forgetting_time: 2.0,
        p0: 10.0,
        p_max: 10.0,
        rate: &rate,
        pull: &pull,
    };
    let mut ctl = Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max)
        .unwrap()
        .with_estimator(&est)
        .unwrap();
    let yr = [0.5, 0.0, 0.0];
    for k in 0..20 {
        ctl.step(k as f64 * ts, 0.01 * k as f64, &yr).unwrap();
    }
    let (before, state) = (ctl.estimator().unwrap().clone(), format!("{ctl:?}"));
    let t = 20.0 * ts;
    assert!(matches!(
        ctl.step_u(t, 800.0, &yr),
        Err(StateError::NonFiniteLaw { .. })
    ));
    assert_eq!(ctl.estimator().unwrap(), &before);
    assert_eq!(
        format!("{ctl:?}"),
        state,
        "the whole controller is unchanged"
    );
    ctl.step(t, 0.2, &yr).unwrap();
    assert_ne!(ctl.estimator().unwrap(), &before);
}

#[test]
fn restoring_a_state_forgets_the_previous_output() {
    // After set_state the next half-sample output is the sample's own y (the
    // estimator's y_(k−1), visible in its Debug form, is gone), while the
    // estimate and covariance are kept.
    let (spec, mut ctl, _) = warmed_up();
    let before = ctl.estimator().unwrap().clone();
    assert!(
        format!("{before:?}").contains("y_prev: Some(0.0004)"),
        "{before:?}"
    );
    let (eta, lambda, psi) = (
        ctl.eta().to_vec(),
        ctl.lambda().to_vec(),
        ctl.psi().to_vec(),
    );
    let theta = ctl.theta_hat().to_vec();
    ctl.set_state(&eta, &lambda, &psi, &theta).unwrap();
    let after = ctl.estimator().unwrap();
    assert!(format!("{after:?}").contains("y_prev: None"), "{after:?}");
    assert_eq!(after.estimate(&spec.design), before.estimate(&spec.design));
    assert_eq!(after.covariance(2, 2), before.covariance(2, 2));
}
