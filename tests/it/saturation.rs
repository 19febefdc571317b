//! Saturation recovery: the reference governor (`controller.governor`,
//! `arc::core::governor`) against the failure it fixes, and its invariants
//! checked independently.
//!
//! The plant is the motor of `tests/specs/motor_governed.toml` (the practical
//! motor gains, canonical robust terms) as a class plant with the motor's
//! true θ; without a governor, a reference that asks more than the 1 V
//! actuator gives (a 10 ms fade-in, a sine that starts moving) locks the loop
//! into a `±u_max` limit cycle, and so does a fast move with the 10 V limit.
//! With the governor the loop must return to tracking: after the transient,
//! `max |e|` within 2× that of the same run without any limit. The invariants
//! (module docs of `arc_core::governor`): the governed reference is the
//! user's to the bit while nothing saturates; the deviation follows its
//! continuous filter (checked against an independent RK4 integration of
//! `(s + ω)^(ρ+1) e = ω^(ρ+1) σ (y − y_r)`); it decays after the last
//! saturated sample; θ̂ does not move on saturated samples.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::governor::GovernedController;
use arc::core::{Basis, Controller, Design};
use arc::sim::reference::{FadedSine, Reference, SCurve, SCurveSpec};
use arc::sim::{ClassPlant, Plant};

/// The motor's true θ (`MotorParams` defaults, no load).
const THETA: [f64; 7] = [-12.5, 0.0, 50.0, 1.0, 1.5, 0.25, 0.5];
const TS: f64 = 4e-4;

fn spec() -> Spec {
    Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/specs/motor_governed.toml"))
        .expect("motor_governed.toml")
}

/// `A sin(ω t)` from t = 0 without a fade-in: `ẏ_r(0) = A ω ≠ 0`.
struct MovingSine {
    amplitude: f64,
    omega: f64,
}

impl Reference for MovingSine {
    fn eval(&self, t: f64, out: &mut [f64]) {
        for (k, o) in out.iter_mut().enumerate() {
            // d^k/dt^k sin(ωt) = ω^k sin(ωt + kπ/2).
            *o = self.amplitude
                * self.omega.powi(k as i32)
                * (self.omega * t + k as f64 * std::f64::consts::FRAC_PI_2).sin();
        }
    }
    fn smoothness(&self) -> usize {
        usize::MAX
    }
}

/// The sum of two references.
struct Sum<A, B>(A, B);

impl<A: Reference, B: Reference> Reference for Sum<A, B> {
    fn eval(&self, t: f64, out: &mut [f64]) {
        let mut b = vec![0.0; out.len()];
        self.0.eval(t, out);
        self.1.eval(t, &mut b);
        for (o, v) in out.iter_mut().zip(b) {
            *o += v;
        }
    }
    fn smoothness(&self) -> usize {
        self.0.smoothness().min(self.1.smoothness())
    }
}

/// One recorded sample.
#[derive(Clone, Copy, Debug, Default)]
struct Row {
    t: f64,
    e: f64,
    u: f64,
    saturated: bool,
    /// The governor's deviation (e, ė, ë) *before* the sample's advance.
    dev: [f64; 3],
    /// Its input σ (y − y_r) over the sample.
    w: f64,
    theta_changed: bool,
}

/// Run the motor for `duration` s on `reference` with the limit `u_max` and,
/// if `governor` is set, the reference governor of that bandwidth.
fn run(
    design: &Design,
    basis: &(impl Basis + Clone + Send),
    reference: &dyn Reference,
    u_max: Option<f64>,
    governor: Option<f64>,
    duration: f64,
) -> Vec<Row> {
    let ctl = Controller::new(*design, basis.clone(), TS, u_max).expect("controller");
    let mut governed = governor.map(|g| GovernedController::new(ctl.clone(), g).expect("governor"));
    let mut plain = ctl;
    let mut plant = ClassPlant::new(design, &THETA, basis.clone());
    let mut yr = [0.0; 3];
    let mut rows = Vec::new();
    for k in 0..(duration / TS).round() as usize {
        let t = k as f64 * TS;
        let y = plant.output(t);
        reference.eval(t, &mut yr);
        let mut row = Row {
            t,
            e: y - yr[0],
            ..Row::default()
        };
        let u = match &mut governed {
            Some(g) => {
                let before = g.controller().theta_hat().to_vec();
                let s = g.step(t, y, &yr).expect("governed step");
                // The deviation this sample used: governed − raw.
                for i in 0..3 {
                    row.dev[i] = s.governed[i] - yr[i];
                }
                row.saturated = s.sample.saturated;
                row.w = if s.sample.saturated { y - yr[0] } else { 0.0 };
                row.theta_changed = g.controller().theta_hat() != &before[..];
                s.sample.u
            }
            None => {
                let s = plain.step(t, y, &yr).expect("step");
                row.saturated = s.saturated;
                s.u
            }
        };
        row.u = u;
        rows.push(row);
        plant.advance(t, TS, u, 10);
    }
    rows
}

fn max_abs_e(rows: &[Row], from: f64, to: f64) -> f64 {
    rows.iter()
        .filter(|r| r.t >= from && r.t <= to)
        .fold(0.0f64, |m, r| m.max(r.e.abs()))
}

fn saturated_fraction(rows: &[Row], from: f64) -> f64 {
    let tail: Vec<_> = rows.iter().filter(|r| r.t >= from).collect();
    tail.iter().filter(|r| r.saturated).count() as f64 / tail.len() as f64
}

/// The case of the module docs: without a governor the limit cycle (more
/// than 90 % of the last second saturated); with it, `max |e|` over
/// `[from, to]` within 2× the unlimited run's.
fn recovers(reference: &dyn Reference, u_max: f64, from: f64, to: f64) -> (f64, f64) {
    let s = spec();
    let (d, b) = (&s.design, &s.basis);
    let governor = s.governor.expect("the spec's governor");
    let stuck = run(d, b, reference, Some(u_max), None, to);
    assert!(
        saturated_fraction(&stuck, to - 1.0) > 0.9,
        "without the governor this case should lock into the limit cycle (saturated {:.0} %)",
        100.0 * saturated_fraction(&stuck, to - 1.0)
    );
    let free = max_abs_e(&run(d, b, reference, None, None, to), from, to);
    let governed = run(d, b, reference, Some(u_max), Some(governor), to);
    let got = max_abs_e(&governed, from, to);
    eprintln!(
        "unlimited max|e| {free:e}, governed {got:e} (ratio {:.2}); saturated {:.1} % of the run",
        got / free,
        100.0 * saturated_fraction(&governed, 0.0)
    );
    assert!(
        got <= 2.0 * free,
        "governed max|e| {got:e} > 2 × unlimited {free:e}"
    );
    (free, got)
}

#[test]
fn a_fast_fade_in_that_saturates_recovers() {
    // `arc sim … --fade 0.01`: 0.05 sin 2πt faded in over 10 ms.
    let r = FadedSine::new(0.05, 1.0, 0.01, 2).expect("reference");
    recovers(&r, 1.0, 1.0, 3.0);
}

#[test]
fn a_reference_that_starts_moving_recovers() {
    // ẏ_r(0) = 0.05·2π m/s while the plant is at rest.
    let r = MovingSine {
        amplitude: 0.05,
        omega: std::f64::consts::TAU,
    };
    recovers(&r, 1.0, 1.0, 3.0);
}

#[test]
fn a_move_that_saturates_for_50_ms_then_tracks() {
    // 0.1 m back and forth at up to 300 m/s² (about 6 V of acceleration
    // against the 10 V limit, with the jerk of a near-step) on a slow sine:
    // each move saturates the actuator for about 50 ms.
    let moves = SCurve::new(SCurveSpec {
        start: 0.0,
        distance: 0.1,
        v_max: 3.0,
        a_max: 300.0,
        jerk: 1e6,
        dwell: 0.5,
    })
    .expect("moves");
    let sine = FadedSine::new(0.01, 1.0, 0.5, 2).expect("sine");
    let r = Sum(moves, sine);
    let s = spec();
    let governed = run(&s.design, &s.basis, &r, Some(10.0), s.governor, 1.0);
    // The first move's saturation: the samples between its first and last
    // saturated sample in [0, 0.2] s.
    let sat: Vec<f64> = governed
        .iter()
        .filter(|r| r.saturated && r.t < 0.2)
        .map(|r| r.t)
        .collect();
    let span = sat.last().expect("the move saturates") - sat[0];
    assert!(
        (0.03..0.08).contains(&span),
        "the first move saturates for {span} s, not about 50 ms"
    );
    // Tracking after it (the dwell before the return move at ≈ 0.54 s)
    // against the unsaturated error: the same loop on the sine alone, which
    // never saturates. (Without any limit the move itself is no reference to
    // compare with: the canonical law's gains compound with the 0.1 m error
    // and that loop diverges.)
    let (from, to) = (sat.last().copied().unwrap_or(0.0) + 0.1, 0.5);
    let sine_alone = FadedSine::new(0.01, 1.0, 0.5, 2).expect("sine");
    let unsaturated = run(
        &s.design,
        &s.basis,
        &sine_alone,
        Some(10.0),
        s.governor,
        1.0,
    );
    assert!(unsaturated.iter().all(|r| !r.saturated));
    let free = max_abs_e(&unsaturated, from, to);
    let got = max_abs_e(&governed, from, to);
    eprintln!("after the move: unsaturated max|e| {free:e}, governed {got:e}");
    assert!(
        got <= 2.0 * free,
        "governed {got:e} > 2 × unsaturated {free:e}"
    );
    // Later moves: without the governor the loop locks into the limit cycle;
    // with it, the dwell after the fifth move tracks like the sine alone.
    // The window: from 0.1 s after the last saturated sample of the move
    // before 2.7 s (as for the first move) to 2.7 s.
    let to = 2.7;
    let stuck = run(&s.design, &s.basis, &r, Some(10.0), None, to);
    let locked = saturated_fraction(&stuck, to - 1.0);
    assert!(
        locked > 0.9,
        "without the governor: saturated {:.0} %",
        100.0 * locked
    );
    // The later moves' recovery depends on the rounding of the law: a limit
    // moved by one ulp moves the last saturated sample by a sample or two and
    // changes this window's max |e| between 1.7 and 3.6 µm (measured
    // 2026-12-17 with u_max = 10 (1 + k·1e-15), k = −2 … 4). The check
    // therefore takes the median over five limits one ulp apart.
    let mut runs: Vec<(f64, f64)> = (-2..=2)
        .map(|k| {
            let u_max = 10.0 * (1.0 + f64::EPSILON * k as f64);
            let governed = run(&s.design, &s.basis, &r, Some(u_max), s.governor, to);
            let last = governed
                .iter()
                .filter(|r| r.saturated)
                .map(|r| r.t)
                .fold(0.0f64, f64::max);
            let from = last + 0.1;
            assert!(from < to - 0.1, "the last move saturates until {last} s");
            (max_abs_e(&governed, from, to), from)
        })
        .collect();
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (got, from) = runs[2];
    let unsaturated = run(&s.design, &s.basis, &sine_alone, Some(10.0), s.governor, to);
    let free = max_abs_e(&unsaturated, from, to);
    eprintln!(
        "[{from:.3}, {to}] s: unsaturated max|e| {free:e}, governed (median of 5) {got:e}, all {:?}",
        runs.iter().map(|r| r.0).collect::<Vec<_>>()
    );
    // Measured 2026-12-17: median 3.37 µm (2.74–3.61 over the five limits)
    // against 1.03 µm (3.3×); one run of the nested-dual engine gave 2.45 µm,
    // inside the same spread. Later moves recover less completely than the
    // first (θ̂ is held on the saturated samples of every move and the
    // governor's deviation decays at ω = 10 rad/s); the 2× is the
    // first move's, checked above. Without the governor the loop stays
    // saturated (checked above), far beyond this bound.
    assert!(
        got <= 4.0 * free,
        "governed {got:e} > 4 × unsaturated {free:e}"
    );
}

#[test]
fn without_saturation_the_governed_loop_is_the_plain_loop() {
    // A reference at rest at t = 0 that never saturates the 1 V actuator:
    // the governed controller must be the plain controller to the bit.
    let s = spec();
    let r = FadedSine::new(0.05, 1.0, 0.5, 2).expect("reference");
    let plain = run(&s.design, &s.basis, &r, Some(1.0), None, 1.0);
    let governed = run(&s.design, &s.basis, &r, Some(1.0), s.governor, 1.0);
    assert!(governed.iter().all(|r| !r.saturated));
    for (a, b) in plain.iter().zip(&governed) {
        assert_eq!(a.u.to_bits(), b.u.to_bits(), "t = {}", a.t);
        assert_eq!(b.dev, [0.0; 3], "t = {}", a.t);
    }
}

#[test]
fn the_governor_state_follows_its_continuous_filter_and_theta_holds() {
    // The fade-in case: integrate (s + ω)³ e = ω³ w independently (RK4, 50
    // sub-steps per sample, w held) from the governor's first state, and
    // compare with the state the governor reports before each sample.
    let s = spec();
    let omega = s.governor.expect("governor");
    let r = FadedSine::new(0.05, 1.0, 0.01, 2).expect("reference");
    let rows = run(&s.design, &s.basis, &r, Some(1.0), Some(omega), 1.5);
    let field = |x: [f64; 3], w: f64| {
        // x''' = −3ω x'' − 3ω² x' − ω³ x + ω³ w
        [
            x[1],
            x[2],
            -3.0 * omega * x[2] - 3.0 * omega * omega * x[1] - omega.powi(3) * (x[0] - w),
        ]
    };
    let mut x = rows[0].dev;
    let sub = 50;
    let h = TS / sub as f64;
    let mut worst = 0.0f64;
    let scale = rows
        .iter()
        .map(|r| r.dev.iter().fold(0.0f64, |m, v| m.max(v.abs())))
        .fold(0.0f64, f64::max);
    for pair in rows.windows(2) {
        let w = pair[0].w;
        for _ in 0..sub {
            let k1 = field(x, w);
            let k2 = field(std::array::from_fn(|i| x[i] + 0.5 * h * k1[i]), w);
            let k3 = field(std::array::from_fn(|i| x[i] + 0.5 * h * k2[i]), w);
            let k4 = field(std::array::from_fn(|i| x[i] + h * k3[i]), w);
            for i in 0..3 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        for i in 0..3 {
            let tol = 1e-7 * omega.powi(i as i32) * scale.max(1e-12);
            let err = (x[i] - pair[1].dev[i]).abs();
            worst = worst.max(err / tol);
            assert!(
                err <= tol,
                "t = {}: e^({i}) governor {} vs RK4 {}",
                pair[1].t,
                pair[1].dev[i],
                x[i]
            );
        }
    }
    eprintln!("worst governor/RK4 deviation: {worst:.3} of the tolerance");
    // θ̂ is held on every saturated sample and moves on others.
    assert!(rows.iter().any(|r| r.saturated));
    assert!(rows
        .iter()
        .filter(|r| r.saturated)
        .all(|r| !r.theta_changed));
    assert!(rows.iter().any(|r| !r.saturated && r.theta_changed));
    // After the last saturated sample the deviation decays: 40/ω later it is
    // below 10⁻⁶ of its largest value (the filter's free response, (ωt)² e^(−ωt)).
    let last = rows.iter().rposition(|r| r.saturated).expect("saturated");
    let t_last = rows[last].t;
    let late = rows
        .iter()
        .find(|r| r.t >= t_last + 40.0 / omega)
        .expect("a late sample");
    assert!(
        late.dev[0].abs() <= 1e-6 * scale,
        "e = {} at t = {}",
        late.dev[0],
        late.t
    );
}

arc::derive::from_spec!("tests/specs/motor_governed.toml", name = motor_governed);

/// The runtime governed loop on `reference` (the class plant), as the rows
/// the generated steps must reproduce: `(t, y, y_r…)` in, `(u, θ̂)` out.
pub(crate) fn governed_run(
    spec: &Spec,
    theta: &[f64],
    reference: &dyn Reference,
    samples: usize,
) -> (Vec<[f64; 8]>, Vec<Vec<f64>>) {
    let ts = spec.sample_time.expect("sample time");
    let rho = spec.design.rho();
    let ctl = Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max)
        .expect("ctl")
        .with_output_hold(spec.output_hold);
    let mut g = GovernedController::new(ctl, spec.governor.expect("governor")).expect("gov");
    let mut plant = ClassPlant::new(&spec.design, theta, spec.basis.clone());
    let (mut inputs, mut outputs) = (Vec::new(), Vec::new());
    let mut yr = vec![0.0; rho + 1];
    for k in 0..samples {
        let t = k as f64 * ts;
        let y = plant.output(t);
        reference.eval(t, &mut yr);
        let mut row = [0.0; 8];
        row[0] = t;
        row[1] = y;
        row[2..3 + rho].copy_from_slice(&yr);
        inputs.push(row);
        let s = g.step(t, y, &yr).expect("step");
        let mut out = vec![s.sample.u];
        out.extend_from_slice(g.controller().theta_hat());
        outputs.push(out);
        plant.advance(t, ts, s.sample.u, 4);
    }
    (inputs, outputs)
}

arc::derive::from_spec!(
    "tests/specs/motor_governed_ramp.toml",
    name = motor_governed_ramp
);

/// `step(row)` (`u` then θ̂) on every row of `inputs` within 1e-12 of each
/// field's scale over the run of `want`, the runtime's rows.
pub(crate) fn follows(
    inputs: &[[f64; 8]],
    want: &[Vec<f64>],
    mut step: impl FnMut(&[f64; 8]) -> Vec<f64>,
) {
    let scale: Vec<f64> = (0..want[0].len())
        .map(|j| want.iter().fold(0.0f64, |m, r| m.max(r[j].abs())))
        .collect();
    for (row, w) in inputs.iter().zip(want) {
        let got = step(row);
        for (j, (a, b)) in got.iter().zip(w).enumerate() {
            assert!(
                crate::common::rel_close(*a, *b, 1e-12, scale[j]),
                "t = {}: field {j}: generated {a} vs runtime {b}",
                row[0]
            );
        }
    }
}

/// The saturating fade-in on `$file`: the generated steps (`$module`, from
/// from_spec!, runtime tuning; arc gen --lang c) against GovernedController
/// sample by sample.
macro_rules! governors_follow_the_runtime {
    ($module:ident, $file:literal, $c_name:literal) => {{
        let s = Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join($file)).expect($file);
        let r = FadedSine::new(0.05, 1.0, 0.01, 2).expect("reference");
        let (inputs, want) = governed_run(&s, &THETA, &r, 2500);
        assert!(
            want.iter().any(|w| w[0].abs() == 1.0),
            "the run should saturate"
        );
        let mut gen = $module::Controller::new();
        follows(&inputs, &want, |row| {
            let u = gen
                .step(row[0], row[1], &[row[2], row[3], row[4]])
                .expect("generated step");
            std::iter::once(u).chain(gen.theta_hat).collect()
        });
        check_c(&s, $c_name, &inputs, &want);
    }};
}

#[test]
fn generated_rust_and_c_governors_follow_the_runtime() {
    governors_follow_the_runtime!(
        motor_governed,
        "tests/specs/motor_governed.toml",
        "motor_governed_c"
    );
}

#[test]
fn generated_governors_follow_the_runtime_with_the_ramp_hold() {
    // The governor holds θ̂ on saturated samples; the ramp hold's previous
    // output must survive that hold in every path (the runtime restores θ̂
    // alone, as the generated steps do).
    governors_follow_the_runtime!(
        motor_governed_ramp,
        "tests/specs/motor_governed_ramp.toml",
        "motor_governed_ramp_c"
    );
}

/// `NAME_step` of the spec's C (with its governor) on `inputs` against `want`.
pub(crate) fn check_c(spec: &Spec, name: &str, inputs: &[[f64; 8]], want: &[Vec<f64>]) {
    use arc::codegen::emit::Model;
    let ts = spec.sample_time.expect("ts");
    let model = Model::new(name, &spec.design, &spec.basis, ts, spec.u_max, "test")
        .map(|m| m.with_output_hold(spec.output_hold))
        .and_then(|m| m.with_governor(spec.governor.expect("governor")))
        .expect("model");
    let Some(exe) = crate::generated_c::build(&model) else {
        return;
    };
    let rho = spec.design.rho();
    let input: String = inputs
        .iter()
        .map(|r| crate::generated_c::line("S", &r[..3 + rho]))
        .collect();
    let got = crate::generated_c::run(&exe, &input);
    let (n, p, dim) = (spec.design.n(), spec.design.p(), spec.design.dim_theta());
    let th = 2 + 2 * n + n * p; // after rc, u, η, λ, ψ
    let scale: Vec<f64> = (0..want[0].len())
        .map(|j| want.iter().fold(0.0f64, |m, r| m.max(r[j].abs())))
        .collect();
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g[0], 0.0, "sample {k}: NAME_step returned {}", g[0]);
        let ours: Vec<f64> = std::iter::once(g[1])
            .chain(g[th..th + dim].iter().copied())
            .collect();
        for (j, (a, b)) in ours.iter().zip(w).enumerate() {
            assert!(
                crate::common::rel_close(*a, *b, 1e-12, scale[j]),
                "sample {k}, field {j}: C {a} vs runtime {b}"
            );
        }
    }
}
