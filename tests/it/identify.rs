//! `arc identify`: least squares of θ through the controller's K-filters.
//!
//! Truth is the simulation's: the plant of the class with the motor's θ
//! (`MotorParams::default().theta_true()`: a1 = 12.5, b0 = 50, cogging
//! b0·[0.02, 0.03, 0.005, 0.01]), run in closed loop with the practical
//! controller of `motor.toml` plus a PRBS on the input, 1 µm encoder.

use std::path::Path;

use arc::codegen::spec::Spec;
use arc::core::Controller;
use arc::sim::{simulate, ClassPlant, MotorParams, SimConfig};
use arc_cli::excite::{Excitation, Excited, Signal};
use arc_cli::identify::{self, data::Data, Hold, IdentifyError, IdentifyOptions};
use arc_cli::sim_cmd::{build_reference, ReferenceChoice};

fn motor_spec() -> Spec {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor.toml");
    Spec::from_path(&path).expect("motor.toml")
}

/// A closed-loop excitation run of `seconds` on the class plant with the motor's θ.
fn record(spec: &Spec, seconds: f64) -> Data {
    let d = &spec.design;
    let ts = 4e-4;
    let ctl = Controller::new(*d, spec.basis.clone(), ts, None).unwrap();
    let mut exc = Excited::new(
        ctl,
        Signal::new(Excitation::Prbs {
            amplitude: 1.0,
            bit_time: 1.0 / 80.0,
        }),
        spec.u_max,
    );
    let theta = MotorParams::default().theta_true();
    let mut plant = ClassPlant::new(d, &theta, spec.basis.clone());
    let reference = build_reference(
        &ReferenceChoice::Sine {
            amplitude: 0.1,
            frequency: 2.0,
            fade: 0.5,
        },
        d.rho(),
    )
    .unwrap();
    let cfg = SimConfig {
        duration: seconds,
        sample_time: ts,
        substeps: 10,
        quantum: 1e-6,
        rho: d.rho(),
        record_every: 1,
    };
    simulate(&mut exc, &mut plant, reference.as_ref(), &cfg).unwrap();
    Data {
        t: exc.rows.iter().map(|r| r[0]).collect(),
        u: exc.rows.iter().map(|r| r[1]).collect(),
        y: exc.rows.iter().map(|r| r[2]).collect(),
    }
}

#[test]
fn recovers_the_motor_parameters_and_bounds_contain_the_truth() {
    let spec = motor_spec();
    let data = record(&spec, 8.0);
    let id = identify::identify(&spec, &data, &IdentifyOptions::default()).unwrap();
    let truth = MotorParams::default().theta_true();
    let rel = |j: usize| (id.theta[j] - truth[j]).abs() / truth[j].abs();
    assert!(rel(0) < 0.02, "a1: {} vs {}", -id.theta[0], -truth[0]);
    assert!(rel(2) < 0.02, "b0: {} vs {}", id.theta[2], truth[2]);
    for j in 3..7 {
        assert!(rel(j) < 0.10, "c{}: {} vs {}", j - 2, id.theta[j], truth[j]);
    }
    for j in 0..7 {
        assert!(
            id.theta_min[j] <= truth[j] && truth[j] <= id.theta_max[j],
            "θ[{j}] = {} outside [{}, {}]",
            truth[j],
            id.theta_min[j],
            id.theta_max[j]
        );
    }
    // The known a0 = 0 stays known and exact.
    assert_eq!(
        (id.theta[1], id.theta_min[1], id.theta_max[1]),
        (0.0, 0.0, 0.0)
    );
    // The fragment is a valid [adaptation] table: paste it into the spec and it loads.
    let src = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/specs/motor.toml"),
    )
    .unwrap();
    let frag = identify::toml_fragment(&spec, &id);
    let start = src.find("[adaptation]").unwrap();
    let gamma = src[start..].find("gamma").unwrap() + start;
    let patched = format!(
        "{}{}{}",
        &src[..start],
        frag.lines()
            .filter(|l| !l.starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n")
            + "\n",
        &src[gamma..]
    );
    let s2 = Spec::parse(&patched).expect("patched spec loads");
    assert_eq!(s2.design.theta_init()[2], id.theta[2]);
}

#[test]
fn the_controllers_held_y_is_biased_and_linear_interpolation_removes_it() {
    // Independent expectation: holding y over a sample lags the η filter by
    // T_s/2, which on this run biases a1 by far more than 2 %; the linear
    // hold does not (the first test). This pins down why Hold::Linear is the default.
    let spec = motor_spec();
    let data = record(&spec, 3.0);
    let zoh = IdentifyOptions {
        hold: Hold::Zoh,
        ..IdentifyOptions::default()
    };
    let a1_zoh = -identify::identify(&spec, &data, &zoh).unwrap().theta[0];
    let a1_lin = -identify::identify(&spec, &data, &IdentifyOptions::default())
        .unwrap()
        .theta[0];
    assert!((a1_zoh - 12.5).abs() / 12.5 > 0.1, "{a1_zoh}");
    assert!((a1_lin - 12.5).abs() / 12.5 < 0.02, "{a1_lin}");
}

#[test]
fn unexcited_parameters_and_short_files_are_errors() {
    let spec = motor_spec();
    // y never moves: every η column is zero, so −a1 is not excited.
    let n = 2000;
    let data = Data {
        t: (0..n).map(|k| k as f64 * 4e-4).collect(),
        u: (0..n).map(|k| ((k / 7) % 2) as f64).collect(),
        y: vec![0.0; n],
    };
    let e = identify::identify(&spec, &data, &IdentifyOptions::default()).unwrap_err();
    assert!(
        matches!(e, IdentifyError::Unexcited { index: 0, .. }),
        "{e}"
    );
    assert!(e.to_string().contains("-a1"), "{e}");
    // y moves but stays within 1 µm of 0: cos(2πy/P) and cos(6πy/P) are both ≈ 1,
    // so c3's regressor is c1's: unexcited.
    let data = Data {
        y: (0..n).map(|k| 1e-7 * (k as f64 * 0.01).sin()).collect(),
        ..data
    };
    let e = identify::identify(&spec, &data, &IdentifyOptions::default()).unwrap_err();
    assert!(matches!(e, IdentifyError::Unexcited { .. }), "{e}");
    // Too few rows after the 50 ms transient.
    let short = Data::parse("t,u,y\n0,0,0\n0.0004,1,0\n0.0008,1,1e-6\n").unwrap();
    let e = identify::identify(&spec, &short, &IdentifyOptions::default()).unwrap_err();
    assert!(e.to_string().contains("usable rows"), "{e}");
}

#[test]
fn a_true_theta_with_the_motor_plant_is_an_error_not_ignored() {
    // `--plant motor` simulates the motor with its own parameters; a
    // `--theta-true` beside it would be silently dropped, so it is refused
    // before anything runs or is written.
    use arc_cli::sim_cmd::{run, PlantChoice, SimOptions};
    let opts = SimOptions {
        plant: PlantChoice::Motor,
        theta_true: Some(MotorParams::default().theta_true().to_vec()),
        out: std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("never_written"),
        ..SimOptions::default()
    };
    let Err(err) = run(&motor_spec(), &opts) else {
        panic!("--theta-true with --plant motor was accepted");
    };
    assert!(
        matches!(err, arc_cli::sim_cmd::SimCmdError::Option(_)),
        "{err:?}"
    );
    assert!(err.to_string().contains("--theta-true"), "{err}");
    assert!(!opts.out.exists());
}
