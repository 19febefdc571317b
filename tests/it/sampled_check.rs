//! The sampled-loop check against long simulations: random plants and gains
//! at ρ = 2, 3 and 4, each judged by `arc check`'s verdict and by a 10 s
//! `arc sim`-style run on both references of the check's envelope (the sine
//! and the step). The check predicts *unstable* exactly when its verdict is
//! FAIL (a spectral radius ≥ 1 of the one-sample map somewhere on the
//! envelope, at rest or along its own 2 s runs); the long run is *unstable*
//! when it stops on a non-finite value or when its error grows: `max |e|`
//! over its last 2 s more than 10× `max |e|` over `[1, 2]` s (a stable loop
//! on the periodic reference repeats its error; an unstable mode grows until
//! it diverges or the robust terms' nonlinear damping holds it in a limit
//! cycle, which a bound on `|e|` alone would call stable). Verdict and run
//! must agree on every case but those whose largest radius lies in
//! `(1, 1.0005)`: at `T_s = 10⁻³ s` such a mode grows by less than `e^4` in
//! the 8 s between the two windows, which the factor 10 may not see; they
//! are counted and left out (and must stay a minority).
//!
//! Each random plant has θ_init = its true θ (the uncertainty is in the
//! bounds): the check then judges the same estimate the run starts and stays
//! with, so the comparison is of the sampled loop and nothing else. The
//! servo of `assist.rs` covers a wrong θ_init. Case counts are CI-sized
//! (`ARC_PROPTEST_SCALE` multiplies them), and the test insists that both
//! outcomes occur often enough to make the agreement mean something.

use arc::codegen::spec::{ParseOptions, Spec};
use arc::core::Controller;
use arc::sim::reference::{FadedSine, Reference};
use arc::sim::{simulate, ClassPlant, SimConfig};
use arc_cli::assist::envelope::StepMove;
use arc_cli::assist::verdict::Level;
use arc_cli::assist::{self, AssistOptions};

use crate::assist::plan;
use crate::common::Rng;

fn scale() -> usize {
    std::env::var("ARC_PROPTEST_SCALE")
        .ok()
        .and_then(|s| s.parse::<usize>().ok())
        .map_or(1, |k| k.max(1))
}

/// Log-uniform in `[a, b)`.
fn log_range(rng: &mut Rng, a: f64, b: f64) -> f64 {
    rng.range(a.ln(), b.ln()).exp()
}

/// Coefficients of `∏ (s + r_i)`, highest power first.
fn poly(roots: &[f64]) -> Vec<f64> {
    let mut c = vec![1.0];
    for &r in roots {
        let mut next = vec![0.0; c.len() + 1];
        for (i, &a) in c.iter().enumerate() {
            next[i] += a;
            next[i + 1] += a * r;
        }
        c = next;
    }
    c
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:e}")).collect();
    format!("[{}]", items.join(", "))
}

/// A random spec of relative degree `rho` (see the module docs).
fn random_spec(rng: &mut Rng, rho: usize) -> String {
    let m = if rho < 4 && rng.next_f64() < 0.4 {
        1
    } else {
        0
    };
    let n = rho + m;
    let l = m + (rng.next_f64() * (n - 1 - m) as f64) as usize;
    let l = l.min(n - 2);
    let p = (rng.next_f64() * 3.0) as usize;
    let basis: Vec<&str> = ["sin(y)", "1"].iter().copied().take(p.min(2)).collect();
    let p = basis.len();
    let d_roots: Vec<f64> = (0..l).map(|_| rng.range(1.0, 10.0)).collect();
    let d = poly(&d_roots);
    // A(s) with poles from a mildly unstable −(−2) to 20; B(s) minimum phase.
    let a_roots: Vec<f64> = (0..n).map(|_| rng.range(-2.0, 20.0)).collect();
    let a = poly(&a_roots);
    let b_m = log_range(rng, 0.3, 300.0);
    let b_roots: Vec<f64> = (0..m).map(|_| rng.range(1.0, 10.0)).collect();
    let b: Vec<f64> = poly(&b_roots).iter().map(|c| c * b_m).collect();
    let mut theta: Vec<f64> = a[1..].iter().map(|c| -c).collect();
    theta.extend_from_slice(&b);
    theta.extend((0..p).map(|_| rng.range(-2.0, 2.0)));
    let dim = theta.len();
    // Uncertain: b_m always, the rest at random (at most 6 at ρ = 4).
    let mut uncertain = vec![false; dim];
    uncertain[n] = true;
    let mut count = 1;
    for (j, u) in uncertain.iter_mut().enumerate() {
        if j != n && (j < n || j > n + m) && count < 6 && rng.next_f64() < 0.5 {
            *u = true;
            count += 1;
        }
    }
    let (mut lo, mut hi) = (theta.clone(), theta.clone());
    for j in 0..dim {
        if uncertain[j] {
            let w = 0.5 * theta[j].abs() + 0.1;
            lo[j] = theta[j] - w;
            hi[j] = theta[j] + w;
            if j == n {
                lo[j] = 0.5 * theta[j];
                hi[j] = 1.5 * theta[j];
            }
        }
    }
    let gamma: Vec<f64> = (0..dim)
        .map(|j| {
            if uncertain[j] {
                log_range(rng, 1e-3, 10.0)
            } else {
                0.0
            }
        })
        .collect();
    let poles: Vec<f64> = (0..n).map(|_| -rng.range(5.0, 80.0)).collect();
    let mut s = format!(
        "[plant]\nn = {n}\nm = {m}\nd = {}\nbasis = [{}]\n[observer]\npoles = {}\n",
        list(&d),
        basis
            .iter()
            .map(|b| format!("\"{b}\""))
            .collect::<Vec<_>>()
            .join(", "),
        list(&poles)
    );
    s += &format!(
        "[adaptation]\ntheta_min = {}\ntheta_max = {}\ntheta_init = {}\ngamma = {}\n",
        list(&lo),
        list(&hi),
        list(&theta),
        list(&gamma)
    );
    for i in 1..=rho {
        let c_phi: Vec<f64> = (0..dim)
            .map(|j| {
                if uncertain[j] {
                    log_range(rng, 0.01, 1.0)
                } else {
                    0.0
                }
            })
            .collect();
        s += &format!(
            "[[step]]\ng = {:e}\neps1 = {:e}\neps2 = {:e}\nc_phi = {}\n",
            log_range(rng, 0.3, 3000.0),
            log_range(rng, 1e-2, 1e4),
            log_range(rng, 1e-2, 1e4),
            list(&c_phi)
        );
        if i > 1 {
            let c_theta: Vec<f64> = (0..dim)
                .map(|j| {
                    if uncertain[j] {
                        log_range(rng, 0.1, 10.0)
                    } else {
                        0.0
                    }
                })
                .collect();
            s += &format!("c_theta = {}\n", list(&c_theta));
        }
    }
    s += &format!("[simulation]\ntheta_true = {}\n", list(&theta));
    s
}

/// Whether a 10 s run of `spec` on `reference` stays bounded (module docs).
fn long_run_is_stable(spec: &Spec, reference: &dyn Reference, ts: f64) -> bool {
    let d = &spec.design;
    let theta = spec.theta_true.clone().unwrap();
    let mut ctl = Controller::new(*d, spec.basis.clone(), ts, None).unwrap();
    let mut plant = ClassPlant::new(d, &theta, spec.basis.clone());
    let cfg = SimConfig {
        duration: 10.0,
        sample_time: ts,
        substeps: 10,
        quantum: 0.0,
        rho: d.rho(),
        record_every: 1,
    };
    match simulate(&mut ctl, &mut plant, reference, &cfg) {
        Err(_) => false,
        Ok(tr) => {
            let window = |a: f64, b: f64| {
                tr.t.iter()
                    .zip(&tr.e)
                    .filter(|(t, _)| **t >= a && **t <= b)
                    .fold(0.0_f64, |m, (_, e)| m.max(e.abs()))
            };
            let (early, late) = (window(1.0, 2.0), window(8.0, 10.0));
            late.is_finite() && late <= 10.0 * early.max(1e-12)
        }
    }
}

#[test]
fn the_check_fails_exactly_where_long_runs_diverge() {
    let ts = 1e-3;
    let per_rho = [(2, 10), (3, 6), (4, 3)];
    let (mut agree, mut stable, mut unstable, mut skipped) = (0, 0, 0, 0);
    let mut rng = Rng(0x5EED_C4EC_13D5_A3F1);
    for (rho, count) in per_rho {
        for case in 0..count * scale() {
            let src = random_spec(&mut rng, rho);
            // Random gains may overflow f64 at the nominal states (which
            // the spec reader refuses unless asked): the check must then
            // say FAIL, and the run diverge.
            let options = ParseOptions {
                allow_overflowing_gains: true,
                ..ParseOptions::default()
            };
            let spec = Spec::parse_with(&src, options).unwrap_or_else(|e| panic!("{e}\n{src}"));
            let o = AssistOptions {
                plan: plan(ts, 2.0),
                delta_bar: 0.0,
            };
            let a = assist::report(&spec, &o).unwrap();
            let predicted_stable = a.verdict.level() != Level::Fail;
            let radius = a.verdict.worst_radius();
            let sine = FadedSine::new(0.05, 1.0, 0.5, rho.max(2)).unwrap();
            let step = arc_cli::assist::envelope::step_reference(
                StepMove {
                    size: 0.05,
                    rise: 0.25,
                },
                rho,
                10.0,
            )
            .unwrap();
            let ran_stable =
                long_run_is_stable(&spec, &sine, ts) && long_run_is_stable(&spec, &step, ts);
            if !predicted_stable && ran_stable && radius < 1.0005 {
                skipped += 1;
                continue;
            }
            assert_eq!(
                predicted_stable, ran_stable,
                "ρ = {rho}, case {case}: the check says {}, a 10 s run {} (largest radius {radius})\n{src}\n{}",
                if predicted_stable { "stable" } else { "unstable" },
                if ran_stable { "stays bounded" } else { "diverges" },
                a.text
            );
            agree += 1;
            if ran_stable {
                stable += 1;
            } else {
                unstable += 1;
            }
        }
    }
    let total = agree + skipped;
    eprintln!("sampled check vs 10 s runs: {agree} agree ({stable} stable, {unstable} unstable), {skipped} too close to judge");
    assert!(
        skipped * 5 <= total,
        "{skipped} of {total} cases too close to the boundary to judge"
    );
    assert!(
        stable >= 3 && unstable >= 3,
        "both outcomes must occur: {stable} stable, {unstable} unstable of {agree}"
    );
}

/// A loop that a sensor quantum locks at its actuator limit
/// (`tests/specs/servo3_quantised.toml`): its one-sample map is stable
/// (radius < 1) with or without the quantum, so a verdict from the spectra
/// alone passes it both ways. The check's closed-loop runs decide: with the
/// exact sensor the check passes and an independent 10 s run (runtime
/// controller, class plant, RK4) tracks within 5 % of the amplitude; with a
/// quantum of 10⁻⁵ rad the check fails, naming the lock at the limit, and the
/// same independent run spends most of its second half saturated.
#[test]
fn a_loop_locked_at_the_limit_by_the_sensor_quantum_fails() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/specs/servo3_quantised.toml");
    let spec = Spec::from_path(&path).unwrap();
    let ts = 1e-4;
    let d = &spec.design;
    let long_run = |quantum: f64| {
        let mut ctl = Controller::new(*d, spec.basis.clone(), ts, spec.u_max).unwrap();
        let mut plant = ClassPlant::new(d, spec.theta_true.as_ref().unwrap(), spec.basis.clone());
        let reference = FadedSine::new(0.05, 1.0, 0.5, d.rho()).unwrap();
        let cfg = SimConfig {
            duration: 10.0,
            sample_time: ts,
            substeps: 10,
            quantum,
            rho: d.rho(),
            record_every: 1,
        };
        let tr = simulate(&mut ctl, &mut plant, &reference, &cfg).unwrap();
        let late = tr.t.iter().position(|&t| t >= 5.0).unwrap();
        let sat =
            tr.saturated[late..].iter().filter(|&&s| s).count() as f64 / (tr.t.len() - late) as f64;
        let e = tr.e[late..].iter().fold(0.0_f64, |a, e| a.max(e.abs()));
        (sat, e)
    };
    for (quantum, passes) in [(0.0, true), (1e-5, false)] {
        let mut p = plan(ts, 2.0);
        p.run.quantum = quantum;
        let r = assist::report(
            &spec,
            &AssistOptions {
                plan: p,
                delta_bar: 0.0,
            },
        )
        .unwrap();
        assert!(r.verdict.worst_radius() < 1.0, "{}", r.text);
        let (sat, e) = long_run(quantum);
        if passes {
            assert_eq!(r.verdict.level(), Level::Pass, "{}", r.text);
            assert!(
                sat == 0.0 && e < 0.05 * 0.05,
                "exact sensor: saturated {sat}, max |e| {e}"
            );
        } else {
            assert_eq!(r.verdict.level(), Level::Fail, "{}", r.text);
            assert!(
                r.verdict
                    .failing()
                    .iter()
                    .any(|f| f.contains("locked at the actuator limit")),
                "{:?}",
                r.verdict.failing()
            );
            assert!(
                sat > 0.5,
                "quantum {quantum}: saturated {sat} of the late run"
            );
        }
    }
}
