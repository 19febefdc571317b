//! Bases that read the reference (`yr`, `yr1`, `yr2`) through every path:
//! the runtime controller, the compile-time specialised module
//! (`from_spec!`, the code `arc gen --lang rust` writes) and the generated C
//! agree to 1e-12 — `eval` at random states and `step` sample by sample along
//! a closed loop of the realistic motor, whose ψ filters are driven by the
//! friction basis `tanh(ẏ_r/V_S)` at the sample's ẏ_r. The independent
//! references for the law itself are the SymPy cases `rho2_reference` and
//! `rho3_reference` (`reference.rs`) and the trajectory derivative checks
//! (`stage_derivatives.rs`).

use std::path::Path;

use arc::codegen::emit::Model;
use arc::codegen::spec::Spec;
use arc::core::{Basis, Controller, OutputHold};
use arc::sim::{LinearMotor, MotorExperiment, Plant};

use crate::common::{random_input, rel_close, Rng};
use crate::generated::{flat_input, runtime_output};
use crate::generated_c::{build, line, run};

arc::derive::from_spec!("examples/specs/motor-friction.toml", name = friction_gen);
arc::derive::from_spec!(
    "tests/reference/cases/rho3_reference.toml",
    name = rho3_reference_gen,
    sample_time = 1e-3
);

fn spec(path: &str) -> Spec {
    Spec::from_path(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect("spec")
}

macro_rules! rust_and_c_eval_equal_runtime {
    ($module:ident, $path:literal, $name:literal, $seed:literal) => {{
        let spec = spec($path);
        assert!(
            spec.basis.first_reference_use().is_some(),
            "the case reads y_r"
        );
        let layout = arc::codegen::graph::trace::Layout::of(&spec.design);
        assert_eq!($module::IN_LEN, layout.in_len());
        let model =
            Model::new($name, &spec.design, &spec.basis, 1e-3, None, "test").expect("model");
        let exe = build(&model);
        let mut rng = Rng($seed);
        let states: Vec<_> = (0..20)
            .map(|_| random_input(&spec.design, &mut rng))
            .collect();
        let c_out = exe.as_ref().map(|exe| {
            let input: String = states
                .iter()
                .map(|x| line("E", &flat_input(&model.traced.layout, x)))
                .collect();
            run(exe, &input)
        });
        for (i, x) in states.iter().enumerate() {
            let want = runtime_output(&spec.design, &spec.basis, x);
            let inp: [f64; $module::IN_LEN] = flat_input(&layout, x).try_into().expect("IN_LEN");
            let mut out = [0.0; $module::OUT_LEN];
            $module::eval(&inp, &mut out);
            for (j, (a, b)) in out.iter().zip(&want).enumerate() {
                assert!(
                    rel_close(*a, *b, 1e-12, 1e-12),
                    "{} out[{j}]: Rust {a} vs runtime {b}",
                    $name
                );
            }
            if let Some(c) = &c_out {
                for (j, (a, b)) in c[i].iter().zip(&want).enumerate() {
                    assert!(
                        rel_close(*a, *b, 1e-12, 1e-12),
                        "{} out[{j}]: C {a} vs runtime {b}",
                        $name
                    );
                }
            }
        }
    }};
}

#[test]
fn generated_rust_and_c_eval_equal_the_runtime_with_a_reference_basis() {
    // ρ = 2: the flagship's friction and load basis; ρ = 3: yr, yr1, yr2, y and t.
    rust_and_c_eval_equal_runtime!(
        friction_gen,
        "examples/specs/motor-friction.toml",
        "friction",
        41
    );
    rust_and_c_eval_equal_runtime!(
        rho3_reference_gen,
        "tests/reference/cases/rho3_reference.toml",
        "rho3_reference",
        42
    );
}

#[test]
fn generated_steps_follow_the_runtime_with_a_reference_basis() {
    // The runtime ARC1 of the flagship on the realistic motor, the fast
    // point-to-point reference (ẏ_r sweeps ±1 m/s, so tanh(ẏ_r/V_S) switches):
    // the same samples fed to the specialised step and to the C step; u and
    // every state entry agree relative to the field's scale over the run.
    let spec = spec("examples/specs/motor-friction.toml");
    let ts = friction_gen::SAMPLE_TIME;
    let e = MotorExperiment::P2pFast;
    let reference = e.reference();
    // The flagship's filters see y along the line between samples
    // (`output_hold = "ramp"`): the three steps all carry `y_last` and add
    // η's ramp term before the law.
    assert_eq!(spec.output_hold, OutputHold::Ramp);
    let model = Model::new(
        "friction_step",
        &spec.design,
        &spec.basis,
        ts,
        spec.u_max,
        "test",
    )
    .expect("model")
    .with_output_hold(spec.output_hold);
    let exe = build(&model);
    let mut runtime = Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max)
        .expect("ctl")
        .with_output_hold(spec.output_hold);
    let mut gen = friction_gen::Controller::new();
    let mut plant = LinearMotor::new(e.plant());
    let (mut input, mut rows) = (String::new(), Vec::new());
    let mut switched = 0;
    for k in 0..3000 {
        let t = k as f64 * ts;
        let y = (plant.output(t) / 1e-6).round() * 1e-6;
        let mut yr = [0.0; 3];
        reference.eval(t, &mut yr);
        let mut q = [0.0; 6];
        spec.basis.eval(y, t, &yr, &mut q);
        switched += usize::from(q[4].abs() > 0.5);
        input += &line("S", &[t, y, yr[0], yr[1], yr[2]]);
        let s = runtime.step(t, y, &yr).expect("runtime step");
        let u = gen.step(t, y, &yr).expect("specialised step");
        plant.advance(t, ts, s.u, 10);
        let mut w = vec![s.u];
        w.extend_from_slice(runtime.eta());
        w.extend_from_slice(runtime.lambda());
        w.extend_from_slice(runtime.psi());
        w.extend_from_slice(runtime.theta_hat());
        let mut g = vec![u];
        g.extend_from_slice(&gen.eta);
        g.extend_from_slice(&gen.lambda);
        g.extend(gen.psi.iter().flatten());
        g.extend_from_slice(&gen.theta_hat);
        rows.push((g, w));
    }
    assert!(
        switched > 500,
        "the friction basis should be active ({switched} samples)"
    );
    let scale: Vec<f64> = (0..rows[0].1.len())
        .map(|j| rows.iter().fold(0.0f64, |m, r| m.max(r.1[j].abs())))
        .collect();
    // Not bit for bit in closed loop: the two steps round their sums in the
    // last bit differently from sample 3 on, and each controller's own u
    // feeds its own λ filter for 3000 samples. Measured with ARC1's gains
    // (g_1 = 350, the fast load adaptation): at most 2.0e-12 of the field's
    // scale (u, at sample 2703, in the fast moves), ~1e-13 elsewhere; hence
    // 1e-11, as for the C step below.
    for (k, (g, w)) in rows.iter().enumerate() {
        for (j, (a, b)) in g.iter().zip(w).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-11, scale[j]),
                "sample {k}, field {j}: specialised {a} vs runtime {b}"
            );
        }
    }
    let Some(exe) = exe else { return };
    let got = run(&exe, &input);
    assert_eq!(got.len(), rows.len());
    for (k, (c, (_, w))) in got.iter().zip(&rows).enumerate() {
        assert_eq!(c[0], 0.0, "sample {k}: the C step refused it");
        // C prints rc, u, η, λ, ψ, θ̂, t_last: compare u … θ̂. The C calls
        // the C library's tanh, sin, cos (the runtime and the Rust module
        // call the `libm` crate's), whose last bits differ; the C's own u
        // then feeds its λ filter and θ̂ for 3000 samples (measured: 1.3e-12
        // of u's scale at sample 1046), hence 1e-11 here.
        for (j, (a, b)) in c[1..].iter().zip(w).enumerate() {
            assert!(
                rel_close(*a, *b, 1e-11, scale[j]),
                "sample {k}, field {j}: C {a} vs runtime {b}"
            );
        }
    }
}
