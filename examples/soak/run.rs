//! The soak run, shared by `examples/soak` (10⁸ samples) and the CI-sized
//! test `tests/it/soak.rs`: the motor of `examples/specs/motor.toml` in closed
//! loop — the compile-time specialised controller (`from_spec!`), the
//! [`LinearMotor`] plant (RK4 × 10 sub-steps, friction, cogging with an
//! unmodelled 5th harmonic), a 1 µm encoder, 2.5 kHz, following
//! `y_r = 0.05 sin 2πt` m faded in over 0.5 s.
//!
//! What is checked, sample by sample: every sample is accepted, and `u`, `y`,
//! η, λ, ψ and θ̂ are finite, θ̂ inside `[θ_min, θ_max]`, `|u| ≤ u_max`.
//!
//! Per window of `window` seconds (60 s for the full run: "a minute") it keeps
//! the largest and the RMS tracking error `e = y − y_r` (true output) and the
//! envelope `max_k |x_k|` of every filter state. At the end it compares the
//! first window after the transient (window 1, i.e. `[W, 2W)`; window 0 holds
//! the fade-in and the first adaptation) with the last one:
//!
//! - **tracking**: `max|e|` in the last window ≤ `max|e|` in the first window
//!   after the transient + one encoder quantum (1 µm: the error is measured on
//!   the true output but the loop only sees multiples of the quantum);
//! - **no drift of the filters**, two measures: (1) the *envelope ratio*
//!   `max|x|_last / max|x|_first` of each filter state is within `[0.9, 1.1]`
//!   (the reference is periodic, so a stationary loop has stationary filter
//!   envelopes); (2) the *filter identity error*: the K-filters are linear and
//!   exponentially stable (`‖e^(A0 T_s)‖^k → 0`, poles −200 rad/s), so their
//!   state after the run must equal the state obtained by re-filtering only
//!   the last `REPLAY` samples' inputs (y_k, the applied u_k, q(y_k, t_k)) from
//!   zero — integrated here independently by RK4 with 64 sub-steps per sample
//!   of `x' = A0 x + e_n w`, w held. After `REPLAY = 2000` samples (0.8 s) the
//!   forgotten initial state is below `e^(−200·0.8) ≈ 10⁻⁷⁰` of its size, so
//!   any difference beyond rounding is accumulated drift. The largest
//!   difference, relative to the filter state's envelope, must be ≤ 10⁻⁹.

use std::collections::VecDeque;
use std::path::Path;
use std::time::Instant;

use arc::codegen::spec::Spec;
use arc::core::Basis;
use arc::sim::reference::{FadedSine, Reference};
use arc::sim::{LinearMotor, MotorParams, Plant};

arc::derive::from_spec!("examples/specs/motor.toml", name = motor_gen);

/// Samples replayed for the filter identity check.
pub const REPLAY: usize = 2000;

/// Settings of a soak run.
pub struct SoakConfig {
    /// Number of samples.
    pub samples: u64,
    /// Window length (s) of the per-window metrics.
    pub window: f64,
    /// Print progress every this many samples (0: never).
    pub progress_every: u64,
}

/// Per-window metrics.
#[derive(Clone, Debug, Default)]
pub struct Window {
    /// Largest |e| (m).
    pub max_e: f64,
    /// Σ e² (m²), for the RMS.
    pub sum_e2: f64,
    /// Samples in the window.
    pub count: u64,
    /// Envelope max |x| of [η_1, η_2, λ_1, λ_2, ψ_1,1, …, ψ_4,2].
    pub envelope: Vec<f64>,
}

impl Window {
    /// RMS tracking error (m).
    pub fn rms_e(&self) -> f64 {
        (self.sum_e2 / self.count.max(1) as f64).sqrt()
    }
}

/// What a soak run measured.
#[derive(Debug)]
pub struct SoakReport {
    /// Samples run.
    pub samples: u64,
    /// Wall time (s).
    pub seconds: f64,
    /// Refused samples (must be 0).
    pub refused: u64,
    /// Samples with a non-finite value or θ̂ out of its bounds or |u| > u_max.
    pub violations: u64,
    /// Windows of the run.
    pub windows: Vec<Window>,
    /// Largest filter identity error relative to the state's envelope.
    pub identity_error: f64,
    /// Envelope ratios last/first-after-transient window, per filter state.
    pub envelope_ratio: Vec<f64>,
    /// θ̂ at the end.
    pub theta_hat: Vec<f64>,
}

impl SoakReport {
    /// The first window after the transient and the last complete one.
    pub fn first_and_last(&self) -> (&Window, &Window) {
        let full: Vec<&Window> = self.windows.iter().filter(|w| w.count > 0).collect();
        let last = full[full.len() - 1];
        let last = if last.count < full[1].count {
            full[full.len() - 2]
        } else {
            last
        };
        (full[1], last)
    }

    /// The failed conditions, as text (empty: the soak passed).
    pub fn failures(&self) -> Vec<String> {
        let mut f = Vec::new();
        if self.refused > 0 {
            f.push(format!("{} samples refused", self.refused));
        }
        if self.violations > 0 {
            f.push(format!(
                "{} samples with a non-finite value, θ̂ out of bounds or |u| > u_max",
                self.violations
            ));
        }
        let (first, last) = self.first_and_last();
        if last.max_e > first.max_e + 1e-6 {
            f.push(format!(
                "max |e| in the last window {:.3} µm > first after the transient {:.3} µm + 1 µm",
                last.max_e * 1e6,
                first.max_e * 1e6
            ));
        }
        for (i, r) in self.envelope_ratio.iter().enumerate() {
            if !(0.9..=1.1).contains(r) {
                f.push(format!(
                    "filter state {i}: envelope ratio last/first {r:.4} outside [0.9, 1.1]"
                ));
            }
        }
        if self.identity_error.is_nan() || self.identity_error > 1e-9 {
            f.push(format!(
                "filter identity error {:e} > 1e-9",
                self.identity_error
            ));
        }
        f
    }
}

/// `x ← x + h·(A0 x + e_n w)` integrated by RK4 with `sub` sub-steps, n = 2,
/// A0 = [[−k1, 1], [−k2, 0]].
fn rk4_filter(x: [f64; 2], w: f64, k: [f64; 2], h: f64, sub: usize) -> [f64; 2] {
    let f = |x: [f64; 2]| [-k[0] * x[0] + x[1], -k[1] * x[0] + w];
    let dt = h / sub as f64;
    let mut x = x;
    for _ in 0..sub {
        let a = f(x);
        let b = f([x[0] + 0.5 * dt * a[0], x[1] + 0.5 * dt * a[1]]);
        let c = f([x[0] + 0.5 * dt * b[0], x[1] + 0.5 * dt * b[1]]);
        let d = f([x[0] + dt * c[0], x[1] + dt * c[1]]);
        for i in 0..2 {
            x[i] += dt / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * c[i] + d[i]);
        }
    }
    x
}

/// Run the soak.
pub fn soak(cfg: &SoakConfig) -> SoakReport {
    let spec =
        Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor.toml"))
            .expect("motor.toml");
    let d = spec.design;
    assert_eq!((d.n(), d.p()), (2, 4), "the soak is written for the motor");
    let (lo, hi) = (d.theta_min().to_vec(), d.theta_max().to_vec());
    let u_max = spec.u_max.unwrap_or(f64::INFINITY);
    let k = [d.k()[0], d.k()[1]];
    let ts = motor_gen::SAMPLE_TIME;
    let mut ctl = motor_gen::Controller::new();
    let mut plant = LinearMotor::new(MotorParams::default());
    let reference = FadedSine::new(0.05, 1.0, 0.5, 3).expect("reference");
    let per_window = (cfg.window / ts).round() as u64;
    let n_windows = cfg.samples.div_ceil(per_window) as usize;
    let mut windows = vec![
        Window {
            envelope: vec![0.0; 12],
            ..Window::default()
        };
        n_windows
    ];
    let mut replay: VecDeque<(f64, f64, f64)> = VecDeque::with_capacity(REPLAY + 1);
    let (mut refused, mut violations) = (0u64, 0u64);
    let mut yr = [0.0; 3];
    let t0 = Instant::now();
    for s in 0..cfg.samples {
        let t = s as f64 * ts;
        let y_true = plant.output(t);
        let y = (y_true / 1e-6).round() * 1e-6;
        reference.eval(t, &mut yr);
        let u = match ctl.step(t, y, &yr) {
            Ok(u) => u,
            Err(_) => {
                refused += 1;
                0.0
            }
        };
        let states: [f64; 12] = [
            ctl.eta[0],
            ctl.eta[1],
            ctl.lambda[0],
            ctl.lambda[1],
            ctl.psi[0][0],
            ctl.psi[0][1],
            ctl.psi[1][0],
            ctl.psi[1][1],
            ctl.psi[2][0],
            ctl.psi[2][1],
            ctl.psi[3][0],
            ctl.psi[3][1],
        ];
        let ok = u.is_finite()
            && u.abs() <= u_max
            && y_true.is_finite()
            && states.iter().all(|x| x.is_finite())
            && ctl
                .theta_hat
                .iter()
                .enumerate()
                .all(|(j, th)| th.is_finite() && *th >= lo[j] && *th <= hi[j]);
        if !ok {
            violations += 1;
        }
        let w = &mut windows[(s / per_window) as usize];
        let e = y_true - yr[0];
        w.max_e = w.max_e.max(e.abs());
        w.sum_e2 += e * e;
        w.count += 1;
        for (env, x) in w.envelope.iter_mut().zip(&states) {
            *env = env.max(x.abs());
        }
        if cfg.samples - s <= REPLAY as u64 {
            replay.push_back((t, y, u));
        }
        plant.advance(t, ts, u, 10);
        if cfg.progress_every > 0 && (s + 1) % cfg.progress_every == 0 {
            let el = t0.elapsed().as_secs_f64();
            println!(
                "{:>11} samples ({:5.1} %), plant time {:9.1} s, {:7.1} s wall, {:.0} ns/sample, window max|e| {:.3} µm",
                s + 1,
                100.0 * (s + 1) as f64 / cfg.samples as f64,
                t + ts,
                el,
                el / (s + 1) as f64 * 1e9,
                w.max_e * 1e6
            );
        }
    }
    let seconds = t0.elapsed().as_secs_f64();

    // Filter identity: re-filter the last REPLAY samples' inputs from zero.
    let mut fresh = [[0.0; 2]; 6];
    let mut q = [0.0; 4];
    for &(t, y, u) in &replay {
        spec.basis.eval(y, t, &[0.0; 3], &mut q); // the motor's basis: no reference
        let inputs = [y, u, q[0], q[1], q[2], q[3]];
        for (x, w) in fresh.iter_mut().zip(inputs) {
            *x = rk4_filter(*x, w, k, ts, 64);
        }
    }
    let finals = [
        ctl.eta, ctl.lambda, ctl.psi[0], ctl.psi[1], ctl.psi[2], ctl.psi[3],
    ];
    let last_env = &windows[n_windows - 1].envelope;
    let mut identity_error = 0.0f64;
    for (f, (a, b)) in fresh.iter().zip(&finals).enumerate() {
        for i in 0..2 {
            let scale = last_env[2 * f + i].max(1e-300);
            identity_error = identity_error.max((a[i] - b[i]).abs() / scale);
        }
    }
    let mut report = SoakReport {
        samples: cfg.samples,
        seconds,
        refused,
        violations,
        windows,
        identity_error,
        envelope_ratio: Vec::new(),
        theta_hat: ctl.theta_hat.to_vec(),
    };
    let (first, last) = report.first_and_last();
    report.envelope_ratio = first
        .envelope
        .iter()
        .zip(&last.envelope)
        .map(|(a, b)| b / a)
        .collect();
    report
}

/// A readable summary of a report.
pub fn summary(r: &SoakReport, window: f64) -> String {
    let (first, last) = r.first_and_last();
    format!(
        "samples {} ({:.0} s of plant time) in {:.1} s wall ({:.0} ns/sample)\n\
         refused samples {}, samples violating finiteness/bounds/limit {}\n\
         first window after the transient ([{w:.0}, {w2:.0}) s): max|e| {:.3} µm, rms {:.3} µm\n\
         last window: max|e| {:.3} µm, rms {:.3} µm\n\
         filter envelope ratio last/first: min {:.4}, max {:.4}\n\
         filter identity error (relative to the envelope): {:.2e}\n\
         θ̂ at the end: {:?}",
        r.samples,
        r.samples as f64 * motor_gen::SAMPLE_TIME,
        r.seconds,
        r.seconds / r.samples as f64 * 1e9,
        r.refused,
        r.violations,
        first.max_e * 1e6,
        first.rms_e() * 1e6,
        last.max_e * 1e6,
        last.rms_e() * 1e6,
        r.envelope_ratio
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min),
        r.envelope_ratio.iter().cloned().fold(0.0, f64::max),
        r.identity_error,
        r.theta_hat,
        w = window,
        w2 = 2.0 * window,
    )
}
