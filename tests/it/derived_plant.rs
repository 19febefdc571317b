//! Plants declared in Rust source (`arc::derive::plant!`) against the runtime
//! law of the same plants written as spec text (`Spec::parse`, an independent
//! path through the TOML reader and the expression parser): `eval` at random
//! states to ≤ 1e-12 relative, for the motor of `examples/specs/motor.toml`
//! and a ρ = 3 plant with a time-dependent basis that no other test uses. The
//! motor declared with `plant!` must also give exactly the code `from_spec!`
//! gives for the file (same design, same trees, same trace).

use arc::codegen::graph::trace::Layout;
use arc::codegen::spec::Spec;

use crate::common::{random_input, rel_close, Rng};
use crate::generated::{flat_input, runtime_output};

arc::derive::plant! {
    /// `examples/specs/motor.toml`, in Rust.
    pub mod motor_plant {
        /// Magnet pitch (m).
        const P: f64 = 0.06;
        plant {
            n = 2;
            m = 0;
            d = [1.0];
            basis = [
                (2.0 * PI * y / P).cos(),
                (2.0 * PI * y / P).sin(),
                (6.0 * PI * y / P).cos(),
                (6.0 * PI * y / P).sin(),
            ];
        }
        observer {
            poles = [-200.0, -200.0];
        }
        adaptation {
            theta_min  = [-30.0, 0.0, 10.0, -10.0, -10.0, -10.0, -10.0];
            theta_max  = [-1.5,  0.0, 80.0,  10.0,  10.0,  10.0,  10.0];
            theta_init = [-6.25, 0.0, 25.0,   0.0,   0.0,   0.0,   0.0];
            gamma      = [1e6,   0.0, 1e6,    1e6,   1e6,   1e6,   1e6];
        }
        step {
            g = 200.0;
            eps1 = 5e-3;
            eps2 = 5e-3;
            c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5];
        }
        step {
            g = 210.0;
            eps1 = 1.0;
            eps2 = 1.0;
            c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5];
            c_theta = [7.072e4, 0.0, 7.072e4, 7.072e4, 7.072e4, 7.072e4, 7.072e4];
        }
        controller {
            sample_time = 4e-4;
            u_max = 10.0;
        }
    }
}

arc::derive::from_spec!("examples/specs/motor.toml", name = motor_file);

const MOTOR_TOML: &str = r#"
[plant]
n = 2
m = 0
d = [1.0]
basis = ["cos(2*pi*y/P)", "sin(2*pi*y/P)", "cos(6*pi*y/P)", "sin(6*pi*y/P)"]
[constants]
P = 0.06
[observer]
poles = [-200.0, -200.0]
[adaptation]
theta_min  = [-30.0, 0.0, 10.0, -10.0, -10.0, -10.0, -10.0]
theta_max  = [-1.5,  0.0, 80.0,  10.0,  10.0,  10.0,  10.0]
theta_init = [-6.25, 0.0, 25.0,   0.0,   0.0,   0.0,   0.0]
gamma      = [1e6,   0.0, 1e6,    1e6,   1e6,   1e6,   1e6]
[[step]]
g = 200.0
eps1 = 5e-3
eps2 = 5e-3
c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]
[[step]]
g = 210.0
eps1 = 1.0
eps2 = 1.0
c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]
c_theta = [7.072e4, 0.0, 7.072e4, 7.072e4, 7.072e4, 7.072e4, 7.072e4]
[controller]
sample_time = 4e-4
u_max = 10.0
"#;

arc::derive::plant! {
    /// ρ = 3: n = 3, m = 0, l = 1, a complex observer pair, −a_0 known, and a
    /// basis that depends on t.
    mod rho3_plant {
        const W: f64 = 0.7;
        const W2: f64 = 2.0 * W;
        plant {
            n = 3;
            m = 0;
            d = [1.0, 0.5];
            basis = [
                (2.0 * t).sin() * y,
                y.powi(2),
                f64::atan(y / W2) - (-t / W).exp() * 0.25,
            ];
        }
        observer {
            poles = [(-3.0, 1.0), (-3.0, -1.0), -4.0];
        }
        adaptation {
            //           −a2   −a1   −a0   b0   c1    c2    c3
            theta_min  = [-0.8, -0.6, -0.3, 0.5, -0.5, -0.4, -0.6];
            theta_max  = [ 0.4,  0.6, -0.3, 2.0,  0.5,  0.4,  0.6];
            theta_init = [-0.2,  0.0, -0.3, 1.0,  0.0,  0.1, -0.1];
            gamma      = [ 0.8,  0.6,  0.0, 1.2,  0.9,  0.7,  0.5];
        }
        step {
            g = 1.5;
            eps1 = 1.0;
            eps2 = 0.8;
            c_phi = [0.2, 0.15, 0.0, 0.25, 0.1, 0.3, 0.2];
        }
        step {
            g = 2.5;
            eps1 = 0.9;
            eps2 = 1.1;
            c_phi = [0.2, 0.15, 0.0, 0.25, 0.1, 0.3, 0.2];
            c_theta = [1.5, 2.0, 0.0, 1.2, 3.0, 2.5, 1.8];
        }
        step {
            g = 4.0;
            eps1 = 1.0;
            eps2 = 1.0;
            c_phi = [0.2, 0.15, 0.0, 0.25, 0.1, 0.3, 0.2];
            c_theta = [1.2, 1.5, 0.0, 2.0, 1.0, 3.0, 2.2];
        }
        controller {
            sample_time = 1e-3;
        }
    }
}

const RHO3_TOML: &str = r#"
[plant]
n = 3
m = 0
d = [1.0, 0.5]
basis = ["sin(2*t)*y", "y^2", "atan(y/W2) - exp(-t/W)*0.25"]
[constants]
W = 0.7
W2 = 1.4
[observer]
poles = [[-3.0, 1.0], [-3.0, -1.0], -4.0]
[adaptation]
theta_min  = [-0.8, -0.6, -0.3, 0.5, -0.5, -0.4, -0.6]
theta_max  = [ 0.4,  0.6, -0.3, 2.0,  0.5,  0.4,  0.6]
theta_init = [-0.2,  0.0, -0.3, 1.0,  0.0,  0.1, -0.1]
gamma      = [ 0.8,  0.6,  0.0, 1.2,  0.9,  0.7,  0.5]
[[step]]
g = 1.5
eps1 = 1.0
eps2 = 0.8
c_phi = [0.2, 0.15, 0.0, 0.25, 0.1, 0.3, 0.2]
[[step]]
g = 2.5
eps1 = 0.9
eps2 = 1.1
c_phi = [0.2, 0.15, 0.0, 0.25, 0.1, 0.3, 0.2]
c_theta = [1.5, 2.0, 0.0, 1.2, 3.0, 2.5, 1.8]
[[step]]
g = 4.0
eps1 = 1.0
eps2 = 1.0
c_phi = [0.2, 0.15, 0.0, 0.25, 0.1, 0.3, 0.2]
c_theta = [1.2, 1.5, 0.0, 2.0, 1.0, 3.0, 2.2]
"#;

macro_rules! derived_equals_runtime {
    ($module:ident, $toml:expr, $seed:literal) => {{
        let spec = Spec::parse($toml).expect("inline spec");
        let layout = Layout::of(&spec.design);
        assert_eq!(
            ($module::N, $module::P, $module::DIM_THETA, $module::RHO),
            (
                spec.design.n(),
                spec.design.p(),
                spec.design.dim_theta(),
                spec.design.rho()
            )
        );
        assert_eq!($module::IN_LEN, layout.in_len());
        assert_eq!($module::OUT_LEN, layout.out_len());
        let mut rng = Rng($seed);
        for _ in 0..20 {
            let x = random_input(&spec.design, &mut rng);
            let want = runtime_output(&spec.design, &spec.basis, &x);
            let inp: [f64; $module::IN_LEN] = flat_input(&layout, &x).try_into().expect("IN_LEN");
            let mut out = [0.0; $module::OUT_LEN];
            $module::eval(&inp, &mut out);
            for (j, (a, b)) in out.iter().zip(&want).enumerate() {
                assert!(
                    rel_close(*a, *b, 1e-12, 1e-12),
                    "{} out[{j}]: derived {a} vs runtime {b}",
                    stringify!($module)
                );
            }
        }
    }};
}

#[test]
fn derived_motor_eval_equals_the_runtime_law() {
    derived_equals_runtime!(motor_plant, MOTOR_TOML, 41);
}

#[test]
fn derived_rho3_eval_equals_the_runtime_law() {
    derived_equals_runtime!(rho3_plant, RHO3_TOML, 42);
}

#[test]
fn derived_motor_is_the_spec_files_motor_exactly() {
    assert_eq!(motor_plant::SAMPLE_TIME, motor_file::SAMPLE_TIME);
    assert_eq!(motor_plant::IN_LEN, motor_file::IN_LEN);
    let spec = Spec::parse(MOTOR_TOML).expect("inline spec");
    let layout = Layout::of(&spec.design);
    let mut rng = Rng(43);
    for _ in 0..50 {
        let x = random_input(&spec.design, &mut rng);
        let inp: [f64; motor_plant::IN_LEN] = flat_input(&layout, &x).try_into().expect("IN_LEN");
        let (mut a, mut b) = ([0.0; motor_plant::OUT_LEN], [0.0; motor_file::OUT_LEN]);
        motor_plant::eval(&inp, &mut a);
        motor_file::eval(&inp, &mut b);
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
    }
    // The sampled loops too: same constants, same filters, same limit.
    let (mut p, mut f) = (
        motor_plant::Controller::new(),
        motor_file::Controller::new(),
    );
    for k in 0..500 {
        let t = k as f64 * motor_plant::SAMPLE_TIME;
        let y = 0.02 * (3.0 * t).sin();
        let yr = [
            0.02 * (3.0 * t).sin(),
            0.06 * (3.0 * t).cos(),
            -0.18 * (3.0 * t).sin(),
        ];
        let (up, uf) = (
            p.step(t, y, &yr).expect("step"),
            f.step(t, y, &yr).expect("step"),
        );
        assert_eq!(up.to_bits(), uf.to_bits(), "sample {k}");
        assert_eq!(p.theta_hat.map(f64::to_bits), f.theta_hat.map(f64::to_bits));
        assert_eq!(p.eta.map(f64::to_bits), f.eta.map(f64::to_bits));
    }
}
