//! `arc check --sample-time`: Theorem 1's bounds, the sampled-loop check and
//! the suggested gains.

use std::path::Path;

use arc::codegen::assist::bounds::Theorem1Bounds;
use arc::codegen::assist::kappa::NominalRun;
use arc::codegen::assist::{self, AssistOptions};
use arc::codegen::sim_cmd::{build_reference, ReferenceChoice};
use arc::codegen::spec::Spec;
use arc::core::sim::reference::Reference;
use arc::core::sim::{
    simulate, ClassPlant, ControlSample, MotorParams, SampledController, SimConfig,
};
use arc::core::{Controller, NoBasis, StateError};

fn spec(name: &str) -> Spec {
    Spec::from_path(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/specs")
            .join(name),
    )
    .unwrap()
}

fn options() -> AssistOptions {
    AssistOptions {
        run: NominalRun {
            reference: ReferenceChoice::Sine {
                amplitude: 0.05,
                frequency: 1.0,
                fade: 0.5,
            },
            duration: 1.0,
            sample_time: 4e-4,
            quantum: 0.0,
            substeps: 10,
        },
        delta_bar: 0.0,
        suggest: true,
    }
}

#[test]
fn paper_gains_warn_at_step_2_practical_gains_pass() {
    let paper = assist::report(&spec("motor-paper.toml"), &options()).unwrap();
    assert!(!paper.check.passes());
    assert!(!paper.check.steps[1].passes(), "step 2 must fail");
    assert!(paper.text.contains("warning: step 2"), "{}", paper.text);
    // ERRATA.md estimates κ2 ≳ 2e6 1/s for these gains: κ2·T_s ≫ 1.
    assert!(paper.check.steps[1].max > 100.0);
    let practical = assist::report(&spec("motor.toml"), &options()).unwrap();
    assert!(practical.check.passes(), "{}", practical.text);
    assert!(practical.fragment.is_none());
    // The decomposition g + ‖C_φΓφ‖² + ‖C_θ‖² reproduces the law's own k_is
    // (computed by the recursion) along both runs.
    for st in paper.check.steps.iter().chain(&practical.check.steps) {
        assert!(
            st.k_s_mismatch < 1e-9,
            "step {}: k_s mismatch {}",
            st.step,
            st.k_s_mismatch
        );
    }
}

#[test]
fn the_suggestion_passes_its_own_check_and_runs_without_saturating() {
    let paper = spec("motor-paper.toml");
    let a = assist::report(&paper, &options()).unwrap();
    assert_eq!(a.suggestion_passes, Some(true), "{}", a.text);
    // Paste the fragment into the paper spec: Γ into [adaptation], the steps replaced.
    let frag = a.fragment.unwrap();
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor-paper.toml"),
    )
    .unwrap();
    let gamma_line = frag.lines().find(|l| l.starts_with("gamma")).unwrap();
    let steps: String = frag
        .lines()
        .skip_while(|l| !l.starts_with("[[step]]"))
        .map(|l| format!("{l}\n"))
        .collect();
    let head: String = src
        .lines()
        .take_while(|l| !l.starts_with("[[step]]"))
        .map(|l| {
            if l.starts_with("gamma") {
                gamma_line.to_string()
            } else {
                l.to_string()
            }
        })
        .map(|l| format!("{l}\n"))
        .collect();
    let tail = &src[src.find("[controller]").unwrap()..];
    let suggested = Spec::parse(&format!("{head}{steps}{tail}")).expect("suggested spec loads");
    // Its own check (a fresh run through the public path) passes.
    let again = assist::report(&suggested, &options()).unwrap();
    assert!(again.check.passes(), "{}", again.text);
    // And against the motor's true θ (not the θ_init the check uses) it does not saturate.
    let d = &suggested.design;
    let mut ctl = Controller::new(*d, suggested.basis.clone(), 4e-4, suggested.u_max).unwrap();
    let mut plant = ClassPlant::new(
        d,
        &MotorParams::default().theta_true(),
        suggested.basis.clone(),
    );
    let reference = build_reference(&options().run.reference, 2).unwrap();
    let cfg = SimConfig {
        duration: 3.0,
        sample_time: 4e-4,
        substeps: 10,
        quantum: 1e-6,
        rho: 2,
        record_every: 1,
    };
    let tr = simulate(&mut ctl, &mut plant, reference.as_ref(), &cfg).unwrap();
    assert!(tr.saturated.iter().all(|s| !s), "saturated");
    let max_e = tr.e.iter().skip(5000).fold(0.0_f64, |a, e| a.max(e.abs()));
    assert!(max_e < 1e-4, "max |e| after 2 s = {max_e}");
}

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
