//! `arc check --sample-time`: Theorem 1's bounds and the sampled-loop check
//! (the linearised one-sample map) against independent derivations.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::{Controller, NoBasis, OutputHold, StateError};
use arc::sim::reference::{FadedSine, Reference};
use arc::sim::{simulate, ClassPlant, ControlSample, Plant, SampledController, SimConfig};
use arc_cli::assist::bounds::Theorem1Bounds;
use arc_cli::assist::envelope::{EnvelopeSpec, StepMove};
use arc_cli::assist::linear::LoopModel;
use arc_cli::assist::run::RunSettings;
use arc_cli::assist::verdict::{CheckPlan, Level};
use arc_cli::assist::{self, AssistOptions};
use arc_cli::sim_cmd::ReferenceChoice;

fn spec(name: &str) -> Spec {
    Spec::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/specs")
            .join(name),
    )
    .unwrap()
}

/// The check's plan: a 0.05 sine at 1 Hz and a step of 0.05 in 0.25 s, `duration` s each.
pub fn plan(sample_time: f64, duration: f64) -> CheckPlan {
    CheckPlan {
        envelope: EnvelopeSpec {
            reference: ReferenceChoice::Sine {
                amplitude: 0.05,
                frequency: 1.0,
                fade: 0.5,
            },
            duration,
            step: Some(StepMove {
                size: 0.05,
                rise: 0.25,
            }),
        },
        run: RunSettings {
            sample_time,
            quantum: 0.0,
            substeps: 10,
            every: 10,
        },
        closed_loop: true,
        screen: false,
    }
}

fn options(sample_time: f64) -> AssistOptions {
    AssistOptions {
        plan: plan(sample_time, 1.0),
        delta_bar: 0.0,
    }
}

#[test]
fn paper_gains_fail_practical_gains_pass() {
    let paper = assist::report(&spec("motor-paper.toml"), &options(4e-4)).unwrap();
    assert_eq!(paper.verdict.level(), Level::Fail, "{}", paper.text);
    // The paper's Γ (10⁶–10⁸ with C_φ ≈ 10⁻⁴) put ‖C_φΓφ‖² of order 10¹⁰ 1/s
    // into step 2 on the runs: the loop alternates sample to sample.
    assert!(paper.verdict.worst_radius() > 10.0, "{}", paper.text);
    assert!(paper.text.contains("Nyquist"), "{}", paper.text);
    let practical = assist::report(&spec("motor.toml"), &options(4e-4)).unwrap();
    assert_eq!(practical.verdict.level(), Level::Pass, "{}", practical.text);
    // The decomposition g + ‖C_φΓφ‖² + ‖C_θ‖² reproduces the law's own k_is
    // (computed by the recursion) along every closed-loop run.
    for (_, cl) in paper.verdict.closed.iter().chain(&practical.verdict.closed) {
        for st in &cl.kappa {
            assert!(
                st.k_s_mismatch < 1e-9,
                "step {}: k_s mismatch {}",
                st.step,
                st.k_s_mismatch
            );
        }
    }
}

/// The one-sample map of the sampled loop, computed from its parts as the
/// simulator runs them: the runtime controller's step (its own recursion on
/// nested duals and its exact filter advance) and the class plant integrated
/// by RK4 in 400 sub-steps, from the stacked state `X = [x, η, λ, ψ]` (and
/// `y_(k−1)` last under the ramp hold).
#[allow(clippy::too_many_arguments)]
fn one_sample(
    spec: &Spec,
    hold: OutputHold,
    theta: &[f64],
    theta_hat: &[f64],
    t: f64,
    yr: &[f64],
    ts: f64,
    x: &[f64],
) -> Vec<f64> {
    let d = &spec.design;
    let (n, p) = (d.n(), d.p());
    let mut plant = ClassPlant::new(d, theta, spec.basis.clone());
    plant.set_state(&x[..n]);
    let mut ctl = Controller::new(*d, spec.basis.clone(), ts, None)
        .unwrap()
        .with_output_hold(hold);
    ctl.set_state(
        &x[n..2 * n],
        &x[2 * n..3 * n],
        &x[3 * n..3 * n + p * n],
        theta_hat,
    )
    .unwrap();
    if hold == OutputHold::Ramp {
        ctl.set_previous_output(Some(x[3 * n + p * n])).unwrap();
    }
    let y = plant.output(t);
    let s = ctl.step(t, y, yr).unwrap();
    plant.advance(t, ts, s.u, 400);
    let mut out = plant.state().to_vec();
    out.extend_from_slice(ctl.eta());
    out.extend_from_slice(ctl.lambda());
    out.extend_from_slice(ctl.psi());
    out.extend(ctl.previous_output().filter(|_| hold == OutputHold::Ramp));
    out
}

/// The Jacobian of [`LoopModel`] (exact derivatives of the traced law,
/// `e^(A_p T_s)` for the plant) against central differences of the sampled
/// loop itself ([`one_sample`]), at a state of a closed-loop run of the motor
/// (ρ = 2, cogging basis in `y`) and of the ρ = 3 servo (ripple basis), each
/// with `y_k` held and with the ramp hold (whose state gains `y_(k−1)`). The
/// plant part linearises `q(y)` at the sample, so the tolerance allows for
/// `q` moving within the sample (relative 10⁻⁵ of the column).
#[test]
fn the_one_sample_jacobian_is_the_sampled_loops_own() {
    let servo = Spec::parse(SERVO3).unwrap();
    let cases = [
        (
            spec("motor.toml"),
            vec![-12.5, 0.0, 50.0, 1.0, 1.5, 0.25, 0.5],
            4e-4,
        ),
        (servo.clone(), servo.theta_true.clone().unwrap(), 1e-4),
    ];
    for ((spec, theta, ts), hold) in cases
        .iter()
        .flat_map(|c| [OutputHold::Step, OutputHold::Ramp].map(move |h| (c, h)))
    {
        let ts = *ts;
        let d = &spec.design;
        let (n, p, rho) = (d.n(), d.p(), d.rho());
        let model = LoopModel::new(d, &spec.basis, ts, None)
            .unwrap()
            .with_output_hold(hold);
        // A state off the envelope: a closed-loop run with θ̂ adapting, 0.3 s in.
        let mut ctl = Controller::new(*d, spec.basis.clone(), ts, None)
            .unwrap()
            .with_output_hold(hold);
        let mut plant = ClassPlant::new(d, theta, spec.basis.clone());
        let reference = FadedSine::new(0.05, 2.0, 0.1, rho).unwrap();
        let mut yr = vec![0.0; rho + 1];
        let steps = (0.3 / ts) as usize;
        for k in 0..steps {
            let t = k as f64 * ts;
            reference.eval(t, &mut yr);
            let s = ctl.step(t, plant.output(t), &yr).unwrap();
            plant.advance(t, ts, s.u, 10);
        }
        let t = steps as f64 * ts;
        reference.eval(t, &mut yr);
        let theta_hat = ctl.theta_hat().to_vec();
        let mut x: Vec<f64> = plant.state().to_vec();
        x.extend_from_slice(ctl.eta());
        x.extend_from_slice(ctl.lambda());
        x.extend_from_slice(ctl.psi());
        if hold == OutputHold::Ramp {
            x.push(ctl.previous_output().expect("a ramp loop remembers y"));
        }
        let big = x.len();
        assert_eq!(big, 3 * n + p * n + usize::from(hold == OutputHold::Ramp));
        let stage = ctl.stage_input(t, plant.output(t), &yr).unwrap();
        let jet = model.jet(&stage).unwrap();
        let j = model.jacobian(&jet, theta);
        // Steps relative to the size of each block (x, η, λ, ψ_j), so that a
        // tiny entry is not perturbed below the rounding of the others.
        let block = |c: usize| {
            if c >= 3 * n + p * n {
                return x[c].abs();
            }
            let b = if c < 3 * n {
                c / n
            } else {
                3 + (c - 3 * n) / n
            };
            let r = if b < 3 {
                b * n..b * n + n
            } else {
                3 * n + (b - 3) * n..3 * n + (b - 2) * n
            };
            x[r].iter().fold(0.0_f64, |a, v| a.max(v.abs()))
        };
        let central = |c: usize, h: f64| -> Vec<f64> {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[c] += h;
            xm[c] -= h;
            let fp = one_sample(spec, hold, theta, &theta_hat, t, &yr, ts, &xp);
            let fm = one_sample(spec, hold, theta, &theta_hat, t, &yr, ts, &xm);
            (0..big).map(|r| (fp[r] - fm[r]) / (2.0 * h)).collect()
        };
        for c in 0..big {
            // Central differences at steps 10⁻¹ … 10⁻⁹ of the block's size;
            // the answer is where two successive steps agree best (below it
            // rounding takes over, above it the law's curvature), their
            // difference the estimate's own error.
            let base = x[c].abs().max(block(c)).max(1e-12);
            let d: Vec<Vec<f64>> = (1..=9).map(|k| central(c, base * 10f64.powi(-k))).collect();
            let diff = |k: usize| {
                (0..big)
                    .map(|r| (d[k][r] - d[k + 1][r]).abs())
                    .fold(0.0, f64::max)
            };
            let best = (0..d.len() - 1)
                .min_by(|&a, &b| diff(a).total_cmp(&diff(b)))
                .unwrap();
            let (fd, err) = (&d[best + 1], diff(best));
            let scale = (0..big)
                .map(|r| fd[r].abs().max(j[r * big + c].abs()))
                .fold(0.0, f64::max);
            for r in 0..big {
                let got = j[r * big + c];
                assert!(
                    err <= 1e-5 * scale + 1e-12
                        && (got - fd[r]).abs() <= 1e-5 * scale + 4.0 * err + 1e-12,
                    "n = {n}, {hold:?}: ∂X⁺[{r}]/∂X[{c}]: J = {got:e}, central difference {:e} (± {err:e})",
                    fd[r]
                );
            }
        }
    }
}

/// A ρ = 3 servo (position in rad, input in V):
/// `y⁽³⁾ + a2 ÿ + a1 ẏ = b0 u + c1 + c2 sin 8y + c3 cos 8y`, a0 = 0 known, six
/// parameters uncertain, b_0 in the thousands (truth 2500, θ_init 2000), and a
/// new user's first gains (g = 100 at every step, robust terms and adaptation
/// weak). The κ_i are tiny (κ_i T_s = 0.02 at rest at T_s = 2·10⁻⁴ s).
pub const SERVO3: &str = r#"
[plant]
n = 3
m = 0
d = [1.0]
basis = ["1", "sin(8*y)", "cos(8*y)"]
[observer]
poles = [-100.0, -100.0, -100.0]
[adaptation]   # theta = [-a2, -a1, -a0, b0, c1, c2, c3]
theta_min  = [-120.0, -1000.0, 0.0, 1500.0, -500.0, -500.0, -500.0]
theta_max  = [ -30.0,  -200.0, 0.0, 3500.0,  500.0,  500.0,  500.0]
theta_init = [ -60.0,  -500.0, 0.0, 2000.0,    0.0,    0.0,    0.0]
gamma      = [ 1e-2,    1e-2,  0.0,  1e-2,    1e-2,   1e-2,   1e-2]
[[step]]
g = 100.0
eps1 = 1e10
eps2 = 1e10
c_phi = [1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0]
[[step]]
g = 100.0
eps1 = 1e10
eps2 = 1e10
c_phi = [1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0]
c_theta = [2.0, 2.0, 1.0, 2.0, 2.0, 2.0, 2.0]
[[step]]
g = 100.0
eps1 = 1e10
eps2 = 1e10
c_phi = [1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 1.0]
c_theta = [2.0, 2.0, 1.0, 2.0, 2.0, 2.0, 2.0]
[controller]
sample_time = 2e-4
[simulation]
theta_true = [-60.0, -500.0, 0.0, 2500.0, -200.0, 300.0, 150.0]
"#;

/// y_r ≡ 1 (all derivatives 0) from rest at 0: z_1(0) = −1.
struct Constant;
impl Reference for Constant {
    fn eval(&self, _t: f64, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        if let Some(v) = out.first_mut() {
            *v = 1.0;
        }
    }
    fn smoothness(&self) -> usize {
        usize::MAX
    }
}

/// The controller, recording V_ρ = ½ Σ z_i² at every sample.
struct Lyapunov {
    ctl: Controller<NoBasis>,
    v: Vec<(f64, f64)>,
}
impl SampledController for Lyapunov {
    fn sample(&mut self, t: f64, y: f64, yr: &[f64]) -> Result<ControlSample, StateError> {
        let s = self.ctl.step(t, y, yr)?;
        let z = &s.law.z[..2];
        self.v.push((t, 0.5 * (z[0] * z[0] + z[1] * z[1])));
        Ok(ControlSample {
            u: s.u,
            saturated: s.saturated,
        })
    }
    fn theta_hat(&self) -> &[f64] {
        self.ctl.theta_hat()
    }
}

/// Theorem 1 (57) in simulation with a known δ̄.
///
/// Plant ÿ + 2ẏ = u + Δ̃, Δ̃(t) = D0 sin 3t (D0 = 1), θ known (θ_min = θ_max,
/// so θ̃ = 0 and the robust terms alone act). Hand derivation of δ̄: with the
/// plant and the filters at rest at t = 0 the zero-input observer error is 0,
/// so Δ̄_1 = ε_u2 = (h ∗ Δ̃)(t) with h the impulse response from d·Δ̃ to ε_2,
/// (s + k_1)/(s² + k_1 s + k_2) = e^(−200t)(1 + 200t) ≥ 0 for k = [400, 4e4];
/// hence |Δ̄_1| ≤ ‖h‖_1 D0 = (k_1/k_2) D0 = 0.01.
/// g_1 = g_2 = 20 and large ε_i2 make V decay at nearly λρ = 2g: the bound is
/// nearly tight on the transient, so a wrong λρ (e.g. 4 min g) or a wrong
/// steady term would be caught.
#[test]
fn bound_57_holds_in_simulation_with_known_delta_bar() {
    let src = r#"
[plant]
n = 2
m = 0
d = [1.0]
basis = []
[observer]
k = [400.0, 40000.0]
[adaptation]
theta_min  = [-2.0, 0.0, 1.0]
theta_max  = [-2.0, 0.0, 1.0]
theta_init = [-2.0, 0.0, 1.0]
gamma      = [0.0, 0.0, 0.0]
[[step]]
g = 20.0
eps1 = 1e-6
eps2 = 100.0
c_phi = [0.0, 0.0, 0.0]
[[step]]
g = 20.0
eps1 = 1e-6
eps2 = 100.0
c_phi = [0.0, 0.0, 0.0]
c_theta = [0.0, 0.0, 0.0]
"#;
    let spec = Spec::parse(src).unwrap();
    let d = spec.design;
    let delta_bar = 400.0 / 40000.0;
    let b = Theorem1Bounds::of(&d, delta_bar);
    assert_eq!(b.lambda, 40.0);
    // The theorem is continuous-time; the sampled loop (y held in η, u held)
    // departs from it by O(κ T_s), about 1 % of V on the transient at T_s = 1e-4,
    // so sample fast enough for the 1 % tolerance below.
    let ts = 2e-5;
    let mut rec = Lyapunov {
        ctl: Controller::new(d, NoBasis, ts, None).unwrap(),
        v: Vec::new(),
    };
    let mut plant = ClassPlant::new(&d, &[-2.0, 0.0, 1.0], NoBasis);
    plant.delta_tilde = Some(Box::new(|_y, t| (3.0 * t).sin()));
    let cfg = SimConfig {
        duration: 0.4,
        sample_time: ts,
        substeps: 2,
        quantum: 0.0,
        rho: 2,
        record_every: 1,
    };
    simulate(&mut rec, &mut plant, &Constant, &cfg).unwrap();
    let v0 = rec.v[0].1;
    let mut tightest: f64 = 0.0;
    for &(t, v) in &rec.v {
        let bound = b.v_bound(v0, t);
        assert!(v <= bound * 1.01, "t = {t}: V = {v:e} > bound {bound:e}");
        tightest = tightest.max(v / bound);
    }
    // Near-tight: the bound is within a factor 2 of V somewhere on the transient.
    assert!(tightest > 0.5, "bound never within 2× of V: {tightest}");
}

/// The plant's closed-form inverse (`envelope::ideal_input`, which the
/// feasibility refusal of `--suggest` uses) checked by integration: the servo
/// of the class (m = 0, D = 1, its true θ, a ripple that depends on y) driven
/// *open loop* by that input, recomputed at every 10 µs from the reference,
/// follows the faded sine from rest to within 10⁻⁷ of its 0.05 amplitude over
/// 0.6 s (RK4 with the input held at its mid-sample value over each 10 µs). A wrong sign or a
/// coefficient off by one place would leave the reference at once.
#[test]
fn the_plant_inverse_holds_the_plant_on_the_reference() {
    use arc::sim::Plant;
    use arc_cli::assist::envelope::ideal_input;
    let spec = Spec::parse(SERVO3).unwrap();
    let d = &spec.design;
    let theta = spec.theta_true.clone().unwrap();
    let reference = FadedSine::new(0.05, 1.0, 0.5, d.rho()).unwrap();
    let mut plant = ClassPlant::new(d, &theta, spec.basis.clone());
    let h = 1e-5;
    let mut yr = vec![0.0; d.rho() + 1];
    let mut worst: f64 = 0.0;
    for k in 0..60_000 {
        let t = k as f64 * h;
        reference.eval(t, &mut yr);
        worst = worst.max((plant.output(t) - yr[0]).abs());
        // Held at its mid-sample value: a hold at the sample's start would
        // lag by h/2, an error of h/2 · max |ẏ_r| = 1.6e-6 of its own.
        reference.eval(t + h / 2.0, &mut yr);
        let u = ideal_input(&spec, &theta, t + h / 2.0, &yr).expect("m = 0, D = 1");
        plant.advance(t, h, u, 1);
    }
    assert!(worst < 0.05 * 1e-7, "open-loop tracking error {worst:e}");
    // Another structure (m > 0) has no closed form: None, not a wrong number.
    let m1 = SERVO3.replace("m = 0", "m = 1");
    if let Ok(other) = Spec::parse(&m1) {
        assert_eq!(ideal_input(&other, &theta, 0.0, &yr), None);
    }
}

/// A new user's first spec (a direct-drive table behind a current loop, ρ =
/// 3, the ramp hold): its gains are far too slow for its fast observer, so
/// the perfect-tracking runs diverge (|u| ~ 1e50 before they stop).
const TABLE3: &str = r#"
[plant]
n = 3
m = 0
d = [1.0, 500.0]
basis = ["sin(NP*y)", "cos(NP*y)", "tanh(yr1/VS)"]
[constants]
NP = 12.0
VS = 0.01
[observer]
poles = [-1500.0, -1500.0, -1500.0]
[adaptation]
theta_min  = [-700.0, -5000.0, 0.0,  8000.0, -20.0, -20.0, -20.0]
theta_max  = [-300.0, -1000.0, 0.0, 25000.0,  20.0,  20.0,  20.0]
theta_init = [-450.0, -3000.0, 0.0, 12000.0,   0.0,   0.0,   0.0]
gamma      = [1e3,    1e4,     0.0,  1e5,      1e2,   1e2,   1e2]
[[step]]
g = 100.0
eps1 = 1.0
eps2 = 1.0
c_phi = [1e-2, 1e-2, 0.0, 1e-2, 1e-2, 1e-2, 1e-2]
[[step]]
g = 200.0
eps1 = 1.0
eps2 = 1.0
c_phi = [1e-2, 1e-2, 0.0, 1e-2, 1e-2, 1e-2, 1e-2]
c_theta = [1e3, 1e3, 0.0, 1e3, 1e3, 1e3, 1e3]
[[step]]
g = 300.0
eps1 = 1.0
eps2 = 1.0
c_phi = [1e-2, 1e-2, 0.0, 1e-2, 1e-2, 1e-2, 1e-2]
c_theta = [1e3, 1e3, 0.0, 1e3, 1e3, 1e3, 1e3]
[controller]
sample_time = 1e-4
u_max = 10.0
output_hold = "ramp"
[simulation]
theta_true = [-505.0, -2500.0, 0.0, 15000.0, 2.0, 1.0, -8.0]
"#;

#[test]
fn a_diverged_perfect_tracking_run_does_not_claim_the_reference_infeasible() {
    // The reference needs about 0.5 A (the plant's inverse, independent of
    // the gains); the diverged runs' 1e50 must not be reported as that need.
    let spec = Spec::parse(TABLE3).unwrap();
    let r = assist::report(&spec, &options(1e-4)).unwrap();
    assert_eq!(r.verdict.level(), Level::Fail, "{}", r.text);
    assert!(
        r.text.contains("the perfect-tracking run did not finish"),
        "{}",
        r.text
    );
    assert!(!r.text.contains("no gain set can track it"), "{}", r.text);
}
