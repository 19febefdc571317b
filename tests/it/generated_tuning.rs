//! Runtime tuning of the compile-time specialised controller: the gains and
//! bounds of a `from_spec!` module are inputs, so a module compiled from
//! `motor.toml` run with another tuning must equal the runtime controller of a
//! spec file that writes that tuning out (parsed independently from TOML), and
//! `bake = true` must equal the spec's tuning. Plus the rules `Tuning::check`
//! enforces and the untouched state on a refused `set_tuning`.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::Controller;
use arc::sim::reference::{FadedSine, Reference};
use arc::sim::{LinearMotor, MotorParams, Plant};

use crate::common::{random_input, rel_close, Rng};
use crate::generated::{flat_input, runtime_output};

arc::derive::from_spec!("examples/specs/motor.toml", name = motor_tuned);
arc::derive::from_spec!("examples/specs/motor.toml", name = motor_baked, bake = true);
arc::derive::from_spec!(
    "tests/reference/cases/rho3_known.toml",
    name = rho3_tuned,
    sample_time = 1e-3
);

fn motor_src() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor.toml"))
        .expect("motor.toml")
}

/// `motor.toml` retuned by text substitution: ARC2-like rates (Γ = 0 on the
/// cogging amplitudes), other step gains and wider bounds.
fn retuned_src() -> String {
    let src = motor_src();
    let swaps = [
        (
            "gamma      = [1e6,   0.0, 1e6,    1e6,   1e6,   1e6,   1e6]",
            "gamma      = [2e6,   0.0, 5e5,    0.0,   0.0,   0.0,   0.0]",
        ),
        (
            "theta_min  = [-30.0, 0.0, 10.0, -10.0, -10.0, -10.0, -10.0]",
            "theta_min  = [-40.0, 0.0, 12.0, -20.0, -10.0, -10.0, -5.0]",
        ),
        ("g = 200.0", "g = 150.0"),
        ("g = 210.0", "g = 260.0"),
        ("eps1 = 5e-3", "eps1 = 2e-3"),
        ("eps2 = 1.0", "eps2 = 0.5"),
        (
            "c_theta = [7.072e4, 0.0, 7.072e4, 7.072e4, 7.072e4, 7.072e4, 7.072e4]",
            "c_theta = [8e4, 0.0, 7.5e4, 9e4, 7.1e4, 7.2e4, 7.3e4]",
        ),
    ];
    let mut out = src.clone();
    for (a, b) in swaps {
        assert!(out.contains(a), "motor.toml no longer has {a:?}");
        out = out.replacen(a, b, 1);
    }
    out
}

/// The same retuning written as the module's `Tuning`.
fn retuned() -> motor_tuned::Tuning {
    let mut t = motor_tuned::Tuning::SPEC;
    t.gamma = [2e6, 0.0, 5e5, 0.0, 0.0, 0.0, 0.0];
    t.theta_min = [-40.0, 0.0, 12.0, -20.0, -10.0, -10.0, -5.0];
    t.g = [150.0, 260.0];
    t.eps1[0] = 2e-3;
    t.eps2[1] = 0.5;
    t.c_theta[1] = [8e4, 0.0, 7.5e4, 9e4, 7.1e4, 7.2e4, 7.3e4];
    t
}

#[test]
fn spec_tuning_is_the_spec_file() {
    let spec = Spec::parse(&motor_src()).expect("motor.toml");
    let t = motor_tuned::Tuning::SPEC;
    assert_eq!(&t.theta_min[..], spec.design.theta_min());
    assert_eq!(&t.theta_max[..], spec.design.theta_max());
    assert_eq!(&t.theta_init[..], spec.design.theta_init());
    assert_eq!(&t.gamma[..], spec.design.gamma());
    for i in 1..=2 {
        let s = spec.design.step(i);
        assert_eq!(
            (t.g[i - 1], t.eps1[i - 1], t.eps2[i - 1]),
            (s.g, s.eps1, s.eps2)
        );
        assert_eq!(&t.c_phi[i - 1][..], &s.c_phi[..7]);
    }
    assert_eq!(t.check(), Ok(()));
}

#[test]
fn a_retuned_module_equals_the_runtime_law_of_the_retuned_spec() {
    let spec = Spec::parse(&retuned_src()).expect("retuned spec");
    let layout = arc::codegen::graph::trace::Layout::of(&spec.design);
    let tuning = retuned();
    assert_eq!(tuning.check(), Ok(()));
    let gains = tuning.flat();
    let mut rng = Rng(71);
    for _ in 0..20 {
        let x = random_input(&spec.design, &mut rng);
        let want = runtime_output(&spec.design, &spec.basis, &x);
        let inp: [f64; motor_tuned::IN_LEN] = flat_input(&layout, &x).try_into().expect("IN_LEN");
        let mut out = [0.0; motor_tuned::OUT_LEN];
        motor_tuned::eval_with(&gains, &inp, &mut out);
        for (j, (a, b)) in out.iter().zip(&want).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, 1e-12),
                "out[{j}]: {a} vs runtime {b}"
            );
        }
        // The spec's tuning gives something else here (the test can fail).
        let mut spec_out = [0.0; motor_tuned::OUT_LEN];
        motor_tuned::eval(&inp, &mut spec_out);
        assert!(
            !rel_close(spec_out[0], want[0], 1e-6, 1e-12),
            "u unchanged by the tuning"
        );
    }
}

#[test]
fn baked_and_runtime_tuning_agree_on_the_spec() {
    let spec = Spec::parse(&motor_src()).expect("motor.toml");
    let layout = arc::codegen::graph::trace::Layout::of(&spec.design);
    let mut rng = Rng(72);
    for _ in 0..20 {
        let x = random_input(&spec.design, &mut rng);
        let inp: [f64; motor_tuned::IN_LEN] = flat_input(&layout, &x).try_into().expect("IN_LEN");
        let (mut a, mut b) = ([0.0; motor_tuned::OUT_LEN], [0.0; motor_baked::OUT_LEN]);
        motor_tuned::eval(&inp, &mut a);
        motor_baked::eval(&inp, &mut b);
        // Baked gains fold into constants (`x · 0 → 0` drops whole
        // tangent terms), runtime gains stay inputs: the two graphs sum the
        // same terms in different orders, so they agree to rounding (3e-13
        // relative measured on τ, where the terms cancel), not bit for bit.
        for (j, (a, b)) in a.iter().zip(&b).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, 1e-12),
                "out[{j}]: runtime gains {a} vs baked {b}"
            );
        }
    }
}

#[test]
fn rho3_tuning_reaches_every_step() {
    // ρ = 3 with known parameters: change every step's g and ε and compare
    // with the runtime law of the design rebuilt from the TOML with those values.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/reference/cases/rho3_known.toml");
    let src = std::fs::read_to_string(path).expect("rho3_known.toml");
    let base = Spec::parse(&src).expect("spec");
    let mut t = rho3_tuned::Tuning::SPEC;
    let mut edited = src.clone();
    for i in 0..3 {
        let s = base.design.step(i + 1);
        t.g[i] = s.g * (1.5 + i as f64);
        t.eps1[i] = s.eps1 * 0.5;
        t.eps2[i] = s.eps2 * 2.0;
        // Rewrite the i-th `g = …`, `eps1 = …`, `eps2 = …` lines.
        edited = rewrite_nth(&edited, "g", i, t.g[i]);
        edited = rewrite_nth(&edited, "eps1", i, t.eps1[i]);
        edited = rewrite_nth(&edited, "eps2", i, t.eps2[i]);
    }
    let spec = Spec::parse(&edited).expect("edited spec");
    assert_eq!(spec.design.step(3).g, t.g[2]);
    let layout = arc::codegen::graph::trace::Layout::of(&spec.design);
    let gains = t.flat();
    let mut rng = Rng(73);
    for _ in 0..20 {
        let x = random_input(&spec.design, &mut rng);
        let want = runtime_output(&spec.design, &spec.basis, &x);
        let inp: [f64; rho3_tuned::IN_LEN] = flat_input(&layout, &x).try_into().expect("IN_LEN");
        let mut out = [0.0; rho3_tuned::OUT_LEN];
        rho3_tuned::eval_with(&gains, &inp, &mut out);
        for (j, (a, b)) in out.iter().zip(&want).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-12, 1e-12),
                "out[{j}]: {a} vs runtime {b}"
            );
        }
    }
}

/// `src` with the value of the `i`-th line starting with `key =` replaced.
fn rewrite_nth(src: &str, key: &str, i: usize, value: f64) -> String {
    let mut seen = 0;
    src.lines()
        .map(|line| {
            let trimmed = line.trim_start();
            let is_key = trimmed
                .strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='));
            if is_key {
                seen += 1;
                if seen == i + 1 {
                    return format!("{key} = {value:e}");
                }
            }
            line.to_string()
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_retuned_step_follows_the_runtime_controller() {
    let spec = Spec::parse(&retuned_src()).expect("retuned spec");
    let ts = motor_tuned::SAMPLE_TIME;
    let reference = FadedSine::new(0.05, 1.0, 0.5, 2).expect("reference");
    let mut runtime =
        Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max).expect("ctl");
    let mut gen = motor_tuned::Controller::with_tuning(&retuned()).expect("tuning");
    let mut plant = LinearMotor::new(MotorParams::default());
    let mut worst = 0.0f64;
    for k in 0..3000 {
        let t = k as f64 * ts;
        let y = (plant.output(t) / 1e-6).round() * 1e-6;
        let mut yr = [0.0; 3];
        reference.eval(t, &mut yr);
        let s = runtime.step(t, y, &yr).expect("runtime step");
        let u = gen.step(t, y, &yr).expect("specialised step");
        plant.advance(t, ts, s.u, 10);
        assert!(
            rel_close(u, s.u, 1e-9, 1e-3),
            "sample {k}: u {u} vs {}",
            s.u
        );
        for (a, b) in gen.theta_hat.iter().zip(runtime.theta_hat()) {
            assert!(rel_close(*a, *b, 1e-9, 1.0), "sample {k}: θ̂ {a} vs {b}");
        }
        worst = worst.max((u - s.u).abs());
    }
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn tuning_rules_are_enforced_and_a_refused_tuning_leaves_the_controller() {
    use motor_tuned::{Controller, Tuning, TuningError};
    let ok = Tuning::SPEC;
    type Breaks = Box<dyn Fn(&mut Tuning)>;
    let cases: Vec<(Breaks, TuningError)> = vec![
        (
            Box::new(|t| t.g[1] = 0.0),
            TuningError::NotPositive {
                field: "g",
                index: 1,
            },
        ),
        (
            Box::new(|t| t.eps1[0] = -1.0),
            TuningError::NotPositive {
                field: "eps1",
                index: 0,
            },
        ),
        (
            Box::new(|t| t.eps2[0] = f64::NAN),
            TuningError::NotFinite {
                field: "eps2",
                index: 0,
            },
        ),
        (
            Box::new(|t| t.eps1[0] = 1e-320),
            TuningError::Overflow {
                field: "eps1",
                index: 0,
            },
        ),
        (
            Box::new(|t| t.c_phi[0][3] = -1e-5),
            TuningError::Negative {
                field: "c_phi",
                index: 3,
            },
        ),
        (
            Box::new(|t| t.c_theta[1][4] = 0.0),
            TuningError::NotPositive {
                field: "c_theta",
                index: 4,
            },
        ),
        (
            Box::new(|t| t.gamma[2] = -1.0),
            TuningError::Negative {
                field: "gamma",
                index: 2,
            },
        ),
        (
            Box::new(|t| t.theta_max[0] = -35.0),
            TuningError::Bounds { index: 0 },
        ),
        (
            Box::new(|t| t.theta_max[1] = 1.0),
            TuningError::Structure { index: 1 },
        ),
        (
            Box::new(|t| t.theta_max[3] = t.theta_min[3]),
            TuningError::Structure { index: 3 },
        ),
        (
            Box::new(|t| t.theta_init[2] = 90.0),
            TuningError::OutOfBounds {
                field: "theta_init",
                index: 2,
            },
        ),
        (
            Box::new(|t| {
                t.theta_min[2] = -1.0;
                t.theta_init[2] = 0.0;
            }),
            TuningError::NotPositive {
                field: "theta_min",
                index: 2,
            },
        ),
        (
            Box::new(|t| t.theta_max[4] = f64::INFINITY),
            TuningError::NotFinite {
                field: "theta_max",
                index: 4,
            },
        ),
    ];
    let mut ctl = Controller::new();
    ctl.theta_hat[2] = 70.0;
    // The messages name fields as the spec file does: the first step is
    // `step[1]` (the spec's messages, e.g. tests/it/bad_specs.rs), a
    // parameter by its 0-based θ index.
    let text = |e: TuningError| e.to_string();
    assert_eq!(
        text(TuningError::NotPositive {
            field: "g",
            index: 1
        }),
        "step[2].g must be > 0"
    );
    assert_eq!(
        text(TuningError::Overflow {
            field: "eps1",
            index: 0
        }),
        "step[1].eps1: 1/(4ε) overflows f64"
    );
    assert_eq!(
        text(TuningError::Negative {
            field: "gamma",
            index: 2
        }),
        "gamma[2] must be ≥ 0"
    );
    assert_eq!(
        text(TuningError::OutOfBounds {
            field: "theta_init",
            index: 2
        }),
        "theta_init[2] is outside [theta_min[2], theta_max[2]]"
    );
    let _: &dyn std::error::Error = &TuningError::Bounds { index: 0 };
    for (k, (breaks, want)) in cases.iter().enumerate() {
        let mut t = ok;
        breaks(&mut t);
        assert_eq!(t.check(), Err(*want), "case {k}");
        assert_eq!(Controller::with_tuning(&t), Err(*want), "case {k}");
        let before = ctl;
        assert_eq!(ctl.set_tuning(&t), Err(*want), "case {k}");
        assert_eq!(ctl, before, "case {k}");
    }
    // θ̂ = 70 is outside a tighter θ_max on b0: refused, state kept.
    let mut tight = ok;
    tight.theta_max[2] = 60.0;
    tight.theta_init[2] = 50.0;
    let before = ctl;
    assert_eq!(
        ctl.set_tuning(&tight),
        Err(TuningError::OutOfBounds {
            field: "theta_hat",
            index: 2
        })
    );
    assert_eq!(ctl, before);
    // A valid change is taken.
    assert_eq!(ctl.set_tuning(&retuned()), Ok(()));
    assert_eq!(ctl.gains(), &retuned().flat());
}
