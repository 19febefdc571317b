//! Gain synthesis (`arc check --sample-time TS --suggest OUT.toml`): on the
//! ρ = 3 servo whose first gains fail, at two scales of its input (b_0 = 2500
//! and, with the input in units 50× smaller, b_0 = 50), the written spec passes
//! its own check and runs; the search is finite; the rewritten spec keeps
//! everything but the gains.

use arc::codegen::spec::Spec;
use arc::core::Controller;
use arc::sim::reference::FadedSine;
use arc::sim::{simulate, ClassPlant, SimConfig, Trace};
use arc_cli::assist::spec_out::rewrite;
use arc_cli::assist::synth::{BISECTIONS, GRID};
use arc_cli::assist::verdict::Level;
use arc_cli::assist::{AssistOptions, Assistant};

use crate::assist::{plan, SERVO3};

const TS: f64 = 2e-4;

fn options() -> AssistOptions {
    AssistOptions {
        plan: plan(TS, 1.0),
        delta_bar: 0.0,
    }
}

/// `SERVO3` with its input in units `s` times smaller (`u' = s u`): every
/// `b` divided by `s`, the same plant.
fn servo_scaled(s: f64) -> String {
    SERVO3
        .replace(
            "theta_min  = [-120.0, -1000.0, 0.0, 1500.0,",
            &format!("theta_min  = [-120.0, -1000.0, 0.0, {:e},", 1500.0 / s),
        )
        .replace(
            "theta_max  = [ -30.0,  -200.0, 0.0, 3500.0,",
            &format!("theta_max  = [ -30.0,  -200.0, 0.0, {:e},", 3500.0 / s),
        )
        .replace(
            "theta_init = [ -60.0,  -500.0, 0.0, 2000.0,",
            &format!("theta_init = [ -60.0,  -500.0, 0.0, {:e},", 2000.0 / s),
        )
        .replace(
            "theta_true = [-60.0, -500.0, 0.0, 2500.0,",
            &format!("theta_true = [-60.0, -500.0, 0.0, {:e},", 2500.0 / s),
        )
}

/// `duration` s of `amplitude · sin 2πt` (faded in over 0.5 s) at `ts`, no limit.
fn run(spec: &Spec, duration: f64, ts: f64) -> Result<Trace, String> {
    let d = &spec.design;
    let mut ctl = Controller::new(*d, spec.basis.clone(), ts, None).unwrap();
    let mut plant = ClassPlant::new(d, spec.theta_true.as_ref().unwrap(), spec.basis.clone());
    let reference = FadedSine::new(0.05, 1.0, 0.5, d.rho()).unwrap();
    let cfg = SimConfig {
        duration,
        sample_time: ts,
        substeps: 10,
        quantum: 0.0,
        rho: d.rho(),
        record_every: 1,
    };
    simulate(&mut ctl, &mut plant, &reference, &cfg).map_err(|e| e.to_string())
}

fn late_max(tr: &Trace, from: f64, v: &[f64]) -> f64 {
    tr.t.iter()
        .zip(v)
        .filter(|(t, _)| **t >= from)
        .fold(0.0_f64, |a, (_, x)| a.max(x.abs()))
}

/// The servo: κ_i·T_s ≈ 0.02 at rest (the old rule of thumb passed),
/// yet the one-sample map has an unstable oscillation near √(b_0 b̂_0) =
/// √(2500·2000) ≈ 2236 rad/s — the `ż_1 ∋ b z_2`, `ż_2 ∋ −b̂ z_1` coupling,
/// damped by rates of only ≈ 100 1/s and lost to the hold's delay — and the
/// run chatters. The synthesis's spec passes and tracks.
#[test]
fn the_servo_fails_where_its_run_chatters_and_the_synthesis_repairs_it() {
    let spec = Spec::parse(SERVO3).unwrap();
    let a = Assistant::new(&spec, &options()).unwrap();
    let check = a.check().unwrap();
    let v = &check.verdict;
    assert_eq!(v.initial.level(), Level::Fail, "{}", check.text);
    let (_, w) = v.initial.worst.as_ref().unwrap();
    let (re, im) = w.dominant.s;
    assert!(
        re > 0.0 && (1500.0..3000.0).contains(&im),
        "{:?}\n{}",
        w,
        check.text
    );
    let rest = &v.closed[0].1.kappa;
    assert!(
        rest.iter().take(2).all(|k| k.median < 0.05),
        "{}",
        check.text
    );
    // The run: unbounded chatter (or divergence) within 2 s.
    let chatters = match run(&spec, 2.0, TS) {
        Err(_) => true,
        Ok(tr) => late_max(&tr, 1.0, &tr.u) > 1e3,
    };
    assert!(chatters, "the servo's own gains should not run");

    suggest_check_and_track(&a, SERVO3);
}

/// `a`'s synthesis for the spec text `src`: it passes and prints its bound,
/// the written spec passes its own check (a fresh assistant), and 10 s of the
/// 0.05 sine track within 5 % of the amplitude after 2 s.
fn suggest_check_and_track(a: &Assistant, src: &str) {
    let s = a.suggest(src).unwrap();
    assert!(s.synthesis.passes, "{}", s.text);
    let toml = s.toml.as_deref().unwrap_or_else(|| panic!("{}", s.text));
    let out = Spec::parse(toml).unwrap();
    assert!(
        s.text.contains("guaranteed: steady state |z_1|"),
        "{}",
        s.text
    );
    let again = Assistant::new(&out, &options()).unwrap().check().unwrap();
    assert_eq!(again.verdict.level(), Level::Pass, "{}", again.text);
    let tr = run(&out, 10.0, TS).unwrap();
    let e = late_max(&tr, 2.0, &tr.e);
    assert!(e < 0.05 * 0.05, "max |e| after 2 s = {e}");
}

/// The same plant with its input in units 50× smaller (b_0 = 50): the recipe
/// measures rates on the plant's own signals, so the synthesis picks the same
/// bandwidth (within one grid step, √2), the loop tracks as well (within 5×),
/// and `u` is the same signal in the other unit (ratio 50 within a factor 1.5).
#[test]
fn the_synthesis_does_not_depend_on_the_input_unit() {
    let mut results = Vec::new();
    for s in [1.0, 50.0] {
        let src = servo_scaled(s);
        let spec = Spec::parse(&src).unwrap();
        let a = Assistant::new(&spec, &options()).unwrap();
        let r = a.suggest(&src).unwrap();
        assert!(r.synthesis.passes, "scale {s}: {}", r.text);
        let toml = r.toml.unwrap_or_else(|| panic!("scale {s}: {}", r.text));
        let out = Spec::parse(&toml).unwrap();
        let tr = run(&out, 4.0, TS).unwrap();
        results.push((
            r.synthesis.omega,
            late_max(&tr, 2.0, &tr.e),
            late_max(&tr, 2.0, &tr.u),
        ));
    }
    let (w1, e1, u1) = results[0];
    let (w50, e50, u50) = results[1];
    assert!(w1 / w50 < 1.42 && w50 / w1 < 1.42, "ω: {w1} vs {w50}");
    assert!(e1 < 1e-3 && e50 < 1e-3, "max |e|: {e1} vs {e50}");
    assert!(e1 / e50 < 5.0 && e50 / e1 < 5.0, "max |e|: {e1} vs {e50}");
    let ratio = u50 / u1;
    assert!((50.0 / 1.5..50.0 * 1.5).contains(&ratio), "u ratio {ratio}");
}

/// The servo with its input in units 50 times *larger* (b_0 = 125 000): the
/// z_1–z_2 coupling √(b_0 b̂_0)·T_s = √(125 000 · 100 000)·2·10⁻⁴ = 22.4 (hand
/// computation) is past what any gain can damp, so the synthesis works in a
/// unit k = 10^⌈log₁₀(22.4/0.1)⌉ = 1000 times smaller and says so; the spec it
/// writes is that plant (b entries ÷ 1000, the same physics as the servo with
/// b_0 = 125), passes its own check and tracks the sine within 5 %.
#[test]
fn an_input_unit_too_large_for_the_sample_time_is_rescaled() {
    let src = servo_scaled(1.0 / 50.0);
    let spec = Spec::parse(&src).unwrap();
    let a = Assistant::new(&spec, &options()).unwrap();
    let r = a.suggest(&src).unwrap();
    assert_eq!(r.input_scale, 1000.0, "{}", r.text);
    assert!(r.synthesis.passes, "{}", r.text);
    assert!(
        r.text.starts_with("Input unit: √(b_m b̂_m)·T_s = 22.361"),
        "{}",
        r.text
    );
    let toml = r.toml.unwrap();
    assert!(
        toml.starts_with("# INPUT UNIT: u in this spec is 1e3 times your input"),
        "{toml}"
    );
    let out = Spec::parse(&toml).unwrap();
    let n = out.design.n();
    assert_eq!(out.design.theta_init()[n], 100.0);
    assert_eq!(out.theta_true.as_ref().unwrap()[n], 125.0);
    let again = Assistant::new(&out, &options()).unwrap().check().unwrap();
    assert_eq!(again.verdict.level(), Level::Pass, "{}", again.text);
    let tr = run(&out, 10.0, TS).unwrap();
    let e = late_max(&tr, 2.0, &tr.e);
    assert!(e < 0.05 * 0.05, "max |e| after 2 s = {e}");
}

/// The search looks at most at GRID + 1 grid points, refines each passing one
/// at most BISECTIONS times, and moves down the grid between verifications:
/// it cannot cycle.
/// The servo with observer poles ten times faster (−1000): the filter states
/// then scale as 10⁻³ⁱ and the law's derivatives as 10³ⁱ, so the one-sample
/// map's entries spread over about 26 decades. Before the map was balanced,
/// its eigenvalue solver reported radii of 1.9–427 for every candidate, and a
/// new user's servo like this one got no gains at all, although the check's
/// own closed-loop runs tracked to 10⁻⁶. Now the synthesis's spec passes its
/// own check, and 10 s of the sine (an independent run of the runtime
/// controller and the class plant, RK4) track within 5 % of the amplitude.
#[test]
fn a_fast_observer_does_not_fool_the_check() {
    let src = SERVO3.replace(
        "poles = [-100.0, -100.0, -100.0]",
        "poles = [-1000.0, -1000.0, -1000.0]",
    );
    assert_ne!(src, SERVO3, "the servo's observer line moved");
    let spec = Spec::parse(&src).unwrap();
    let a = Assistant::new(&spec, &options()).unwrap();
    suggest_check_and_track(&a, &src);
}

/// The reference envelope needs more input than the actuator has (u_max far
/// below the ideal input of the step, which no gains change): the synthesis
/// says so at once, naming the limit and the reference, instead of scanning.
#[test]
fn an_envelope_beyond_the_actuator_limit_is_refused_up_front() {
    let src = SERVO3.replace("[controller]\n", "[controller]\nu_max = 0.01\n");
    assert_ne!(src, SERVO3, "the servo's [controller] line moved");
    let spec = Spec::parse(&src).unwrap();
    let a = Assistant::new(&spec, &options()).unwrap();
    let e = match a.suggest(&src) {
        Ok(r) => panic!("a synthesis was attempted:\n{}", r.text),
        Err(arc_cli::assist::AssistError::Infeasible(e)) => e,
        Err(e) => panic!("not refused as infeasible: {e:?}"),
    };
    assert!(
        e.contains("cannot be tracked within u_max = 1e-2") && e.contains("needs |u| up to"),
        "{e}"
    );
}

#[test]
fn the_search_is_finite_and_never_goes_back_up() {
    let spec = Spec::parse(SERVO3).unwrap();
    let r = Assistant::new(&spec, &options())
        .unwrap()
        .suggest(SERVO3)
        .unwrap();
    let log = &r.synthesis.log;
    let verifies = log
        .iter()
        .filter(|c| c.outcome.starts_with("verify"))
        .count();
    assert!(log.len() <= (GRID + 1) * (1 + BISECTIONS + 1), "{}", r.text);
    assert!((1..=GRID + 1).contains(&verifies));
    // Grid points (ω T_s = 2^(−k/2)) appear in decreasing order.
    let grid: Vec<f64> = log
        .iter()
        .filter(|c| c.outcome.starts_with("screen"))
        .map(|c| c.omega * TS)
        .filter(|w| {
            let k = -2.0 * w.log2();
            (k - k.round()).abs() < 1e-9
        })
        .collect();
    assert!(grid.windows(2).all(|p| p[1] < p[0]), "{grid:?}");
}

/// `rewrite` changes the gains, Γ and the sample time and nothing else: every
/// other line of the spec (comments included) is kept verbatim, and the
/// result reads back to exactly the written numbers.
#[test]
fn the_written_spec_keeps_every_other_section() {
    let src = format!("# my servo\n{SERVO3}");
    let spec = Spec::parse(&src).unwrap();
    let d = &spec.design;
    let mut steps = arc_cli::assist::gains::steps_of(d);
    for (i, st) in steps.iter_mut().enumerate() {
        st.g = 1234.5 + i as f64;
        st.eps1 = 0.125;
    }
    let gamma = vec![1.5, 2.5, 0.0, 3.5, 4.5, 5.5, 6.5];
    let out = rewrite(&src, "# header\n", &gamma, &steps, 1e-4).unwrap();
    let back = Spec::parse(&out).unwrap();
    assert_eq!(back.design.gamma(), &gamma[..]);
    assert_eq!(back.design.step(2).g, 1235.5);
    assert_eq!(back.sample_time, Some(1e-4));
    let changed = |l: &str| {
        [
            "g =",
            "eps1",
            "eps2",
            "c_phi",
            "c_theta",
            "gamma",
            "sample_time",
        ]
        .iter()
        .any(|k| l.trim_start().starts_with(k))
    };
    let kept: Vec<&str> = src.lines().filter(|l| !changed(l)).collect();
    let now: Vec<&str> = out.lines().skip(1).filter(|l| !changed(l)).collect();
    assert_eq!(kept, now);
}

/// A ρ = 5 plant (`tests/specs/rho5_flexible_lag.toml`, six parameters
/// uncertain, the truth away from θ_init): no profile whose robust and
/// adaptation terms act survives the closed-loop runs, so the synthesis ends
/// on the last, linear profile — and says so; its spec passes its own check
/// and 10 s of the 0.05 sine track within 5 % of the amplitude after 2 s
/// (measured: 3.8·10⁻⁶ rad with `arc sim`, T_s = 1e-4). The search screens
/// ~170 candidates and verifies ~30: the slowest test of the suite (about
/// 200 s in the test profile on two cores).
#[test]
fn a_rho5_plant_gets_a_working_design_from_the_linear_profile() {
    let src = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/specs/rho5_flexible_lag.toml"),
    )
    .unwrap();
    let spec = Spec::parse(&src).unwrap();
    let opts = AssistOptions {
        plan: plan(1e-4, 2.0),
        delta_bar: 0.0,
    };
    let a = Assistant::new(&spec, &opts).unwrap();
    let s = a.suggest(&src).unwrap();
    assert!(s.synthesis.passes, "{}", s.text);
    assert!(s.text.contains("the law's linear part"), "{}", s.text);
    let toml = s.toml.as_deref().unwrap();
    assert!(toml.contains("# NOTE: Profile 4"), "{toml}");
    let out = Spec::parse(toml).unwrap();
    let again = Assistant::new(&out, &opts).unwrap().check().unwrap();
    assert_eq!(again.verdict.level(), Level::Pass, "{}", again.text);
    let tr = run(&out, 10.0, 1e-4).unwrap();
    let e = late_max(&tr, 2.0, &tr.e);
    assert!(e < 0.05 * 0.05, "max |e| after 2 s = {e}");
}
