//! Every rule of the spec, broken one at a time on the shipped motor spec:
//! each must give an error that names the field, on the line where the field
//! is written (and the column, for expressions) — never a panic.

use arc::codegen::spec::Spec;

const MOTOR: &str = include_str!("../../examples/specs/motor.toml");

/// `(name, from, to, field named in the message, text whose line the error must be on)`.
const CASES: &[(&str, &str, &str, &str, &str)] = &[
    ("order too small", "\nn = 2", "\nn = 1", "plant.n", "n = 1"),
    ("relative degree below 2", "\nm = 0", "\nm = 1", "plant.m", "m = 1"),
    ("empty D(s)", "d = [1.0]", "d = []", "plant.d", "d = []"),
    ("leading d_l zero", "d = [1.0]", "d = [0.0]", "plant.d", "d = [0.0]"),
    ("disturbance degree too high", "d = [1.0]", "d = [1.0, 2.0]", "plant.d", "d = [1.0, 2.0]"),
    ("unbalanced parenthesis", "\"cos(2*pi*y/P)\"", "\"cos(2*pi*y/P\"", "plant.basis[0]", "basis ="),
    ("unknown variable", "\"sin(2*pi*y/P)\"", "\"sin(2*pi*x/P)\"", "plant.basis[1]", "basis ="),
    ("unknown function", "\"cos(6*pi*y/P)\"", "\"cosh(6*pi*y/P)\"", "plant.basis[2]", "basis ="),
    ("reference derivative too high", "\"cos(6*pi*y/P)\"", "\"tanh(yr3/P)\"", "plant.basis[2]", "basis ="),
    ("unknown reference name", "\"sin(6*pi*y/P)\"", "\"tanh(yr_dot/P)\"", "plant.basis[3]", "basis ="),
    ("reserved reference name as constant", "P = 0.06", "P = 0.06\nyr1 = 3.0", "constants.yr1", "yr1 = 3.0"),
    ("reserved constant name", "P = 0.06", "P = 0.06\npi = 3.0", "constants.pi", "pi = 3.0"),
    ("pole count", "poles = [-200.0, -200.0]", "poles = [-200.0]", "observer.poles", "poles = [-200.0]"),
    ("unstable pole", "poles = [-200.0, -200.0]", "poles = [10.0, -200.0]", "observer.poles", "poles = [10.0"),
    ("unpaired complex pole", "poles = [-200.0, -200.0]", "poles = [[-200.0, 50.0], -200.0]", "observer.poles", "poles = [["),
    ("k not Hurwitz", "poles = [-200.0, -200.0]", "k = [-1.0, 4.0]", "observer.k", "k = [-1.0"),
    ("poles and k", "poles = [-200.0, -200.0]", "poles = [-200.0, -200.0]\nk = [400.0, 40000.0]", "observer", "k = [400.0"),
    ("no observer", "poles = [-200.0, -200.0]", "", "observer", "[observer]"),
    ("theta list length", "theta_min  = [-30.0, 0.0, 10.0, -10.0, -10.0, -10.0, -10.0]", "theta_min  = [-30.0, 0.0, 10.0, -10.0, -10.0, -10.0]", "adaptation.theta_min", "theta_min  ="),
    ("bounds reversed", "theta_max  = [-1.5,", "theta_max  = [-31.0,", "adaptation.theta_min[0]", "theta_min  ="),
    ("init outside bounds", "theta_init = [-6.25,", "theta_init = [-60.25,", "adaptation.theta_init[0]", "theta_init ="),
    ("b_min not positive", "theta_min  = [-30.0, 0.0, 10.0,", "theta_min  = [-30.0, 0.0, 0.0,", "adaptation.theta_min[2]", "theta_min  ="),
    ("negative gamma", "gamma      = [1e6,", "gamma      = [-1e6,", "adaptation.gamma[0]", "gamma      ="),
    ("gain g not positive", "g = 200.0", "g = 0.0", "step[1].g", "g = 0.0"),
    ("eps1 not positive", "eps1 = 1.0", "eps1 = -1.0", "step[2].eps1", "eps1 = -1.0"),
    ("non-finite gain", "eps2 = 5e-3", "eps2 = nan", "step[1].eps2", "eps2 = nan"),
    ("negative c_phi", "c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]\n\n[[step]]", "c_phi = [-1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]\n\n[[step]]", "step[1].c_phi[0]", "c_phi = [-1e-5"),
    ("c_theta zero on uncertain", "c_theta = [7.072e4, 0.0, 7.072e4,", "c_theta = [7.072e4, 0.0, 0.0,", "step[2].c_theta[2]", "c_theta ="),
    ("c_theta on step 1", "c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]\n\n[[step]]", "c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]\nc_theta = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]\n\n[[step]]", "step[1].c_theta", "c_theta = [1.0"),
    ("tiny eps overflows", "eps1 = 5e-3", "eps1 = 1e-320", "step[1].eps1", "eps1 = 1e-320"),
    ("huge bounds overflow", "theta_max  = [-1.5,", "theta_max  = [1e200,", "adaptation.theta_max", "theta_max  ="),
    ("poles underflow", "poles = [-200.0, -200.0]", "poles = [-1e-200, -1e-200]", "observer.poles", "poles = [-1e-200"),
    ("c_theta missing", "c_theta = [7.072e4, 0.0, 7.072e4, 7.072e4, 7.072e4, 7.072e4, 7.072e4]", "", "step[2].c_theta", "g = 210.0"),
    ("unknown table", "[[step]]                                  # step 2", "[not_a_step]", "unknown field `not_a_step`", "[not_a_step]"),
    ("missing step", "[[step]]                                  # step 2\ng = 210.0\neps1 = 1.0\neps2 = 1.0\nc_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]\nc_theta = [7.072e4, 0.0, 7.072e4, 7.072e4, 7.072e4, 7.072e4, 7.072e4]", "", "step", "[[step]]"),
    ("unknown key", "gamma      =", "gama       =", "adaptation.gama", "gama"),
    ("dashed key", "u_max = 10.0", "u-max = 10.0", "controller.u-max", "u-max = 10.0"),
    ("dotted key where a value belongs", "u_max = 10.0", "u_max.value = 10.0", "controller.u_max.value: a dotted key", "u_max.value"),
    ("unknown output hold", "u_max = 10.0", "u_max = 10.0\noutput_hold = \"Ramp\"", "controller.output_hold", "output_hold = \"Ramp\""),
    ("wrong type", "\nn = 2", "\nn = \"two\"", "plant.n", "n = \"two\""),
    ("negative sample time", "sample_time = 4e-4", "sample_time = -4e-4", "controller.sample_time", "sample_time = -4e-4"),
    ("zero actuator limit", "u_max = 10.0", "u_max = 0.0", "controller.u_max", "u_max = 0.0"),
    ("toml syntax", "[plant]", "[plant", "invalid table header", "[plant"),
    ("negative m", "\nm = 0", "\nm = -1", "plant.m", "m = -1"),
    ("order beyond capacity", "\nn = 2", "\nn = 9", "plant.n", "n = 9"),
    ("disturbance degree below m", "\nn = 2\nm = 0", "\nn = 3\nm = 1", "plant.d", "d = [1.0]"),
    ("non-finite d", "d = [1.0]", "d = [inf]", "plant.d[0]", "d = [inf]"),
    ("non-finite constant", "P = 0.06", "P = inf", "constants.P", "P = inf"),
    ("number out of range in basis", "\"cos(2*pi*y/P)\"", "\"cos(2*pi*y/P*1e400)\"", "plant.basis[0]", "basis ="),
    ("function with two arguments", "\"sin(6*pi*y/P)\"", "\"sin(6*pi*y, P)\"", "plant.basis[3]", "basis ="),
    ("pole not a number", "poles = [-200.0, -200.0]", "poles = [nan, -200.0]", "observer.poles[0]", "poles = [nan"),
    ("unstable complex pair", "poles = [-200.0, -200.0]", "poles = [[10.0, 5.0], [10.0, -5.0]]", "observer.poles[0]", "poles = [[10.0"),
    ("k count", "poles = [-200.0, -200.0]", "k = [400.0]", "observer.k", "k = [400.0]"),
    ("k not finite", "poles = [-200.0, -200.0]", "k = [400.0, nan]", "observer.k[1]", "k = [400.0, nan]"),
    ("theta_init length", "theta_init = [-6.25, 0.0, 25.0,   0.0,   0.0,   0.0,   0.0]", "theta_init = [-6.25, 0.0, 25.0]", "adaptation.theta_init", "theta_init ="),
    ("gamma length", "gamma      = [1e6,   0.0, 1e6,    1e6,   1e6,   1e6,   1e6]", "gamma      = [1e6]", "adaptation.gamma", "gamma      ="),
    ("non-finite bound", "theta_min  = [-30.0,", "theta_min  = [-inf,", "adaptation.theta_min[0]", "theta_min  ="),
    ("init not a number", "theta_init = [-6.25,", "theta_init = [nan,", "adaptation.theta_init[0]", "theta_init ="),
    ("c_phi length", "c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]\n\n[[step]]", "c_phi = [1e-5]\n\n[[step]]", "step[1].c_phi", "c_phi = [1e-5]"),
    ("c_phi not a number", "c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]\n\n[[step]]", "c_phi = [1e-5, nan, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]\n\n[[step]]", "step[1].c_phi[1]", "c_phi = [1e-5, nan"),
    ("c_theta length", "c_theta = [7.072e4, 0.0, 7.072e4, 7.072e4, 7.072e4, 7.072e4, 7.072e4]", "c_theta = [7.072e4]", "step[2].c_theta", "c_theta = [7.072e4]"),
    ("eps2 not positive", "eps2 = 5e-3", "eps2 = 0.0", "step[1].eps2", "eps2 = 0.0"),
    ("g infinite", "g = 210.0", "g = inf", "step[2].g", "g = inf"),
    ("too many steps", "[controller]", "[[step]]\ng = 1.0\neps1 = 1.0\neps2 = 1.0\nc_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]\nc_theta = [7.072e4, 0.0, 7.072e4, 7.072e4, 7.072e4, 7.072e4, 7.072e4]\n\n[controller]", "step", "[[step]]"),
    ("duplicate key", "g = 200.0", "g = 200.0\ng = 201.0", "step[1].g: duplicate key", "g = 201.0"),
    ("sample time not a number", "sample_time = 4e-4", "sample_time = nan", "controller.sample_time", "sample_time = nan"),
    ("order not a whole number", "n = 2\n", "n = 2.0\n", "plant.n: invalid type: floating point `2.0`, expected a whole number ≥ 0", "n = 2.0"),
    ("missing field of a table", "gamma      = [1e6,   0.0, 1e6,    1e6,   1e6,   1e6,   1e6]\n", "", "adaptation: missing field `gamma`", "[adaptation]"),
    ("output unit too long", "output_unit = \"m\"", "output_unit = \"metres per second\"", "plant.output_unit", "output_unit = \"metres"),
    ("theta_true outside its bounds", "u_max = 10.0                              # V", "u_max = 10.0\n\n[simulation]\ntheta_true = [-12.5, 0.0, 500.0, 1.0, 1.0, 0.0, 0.0]", "simulation.theta_true[2] = 500 is outside adaptation.theta_min[2]", "theta_true = [-12.5"),
    ("theta_true length", "u_max = 10.0                              # V", "u_max = 10.0\n\n[simulation]\ntheta_true = [1.0]", "simulation.theta_true", "theta_true = [1.0]"),
    ("estimator p0 not positive", "u_max = 10.0                              # V", "u_max = 10.0\n\n[estimator]\nforgetting_time = 2.0\np0 = 0.0\np_max = 1e5\nrate = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]\npull = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]", "estimator.p0", "p0 = 0.0"),
    ("estimator pull length", "u_max = 10.0                              # V", "u_max = 10.0\n\n[estimator]\np0 = 1e12\np_max = 1e5\nrate = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]\npull = [1.0, 0.0, 1.0]", "estimator.pull", "pull = [1.0, 0.0, 1.0]"),
    ("estimator rate negative", "u_max = 10.0                              # V", "u_max = 10.0\n\n[estimator]\np0 = 1e12\np_max = 1e5\nrate = [1.0, 0.0, -1.0, 1.0, 1.0, 1.0, 1.0]\npull = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]", "estimator.rate[2]", "rate = [1.0, 0.0, -1.0"),
    ("estimator forgets within a sample", "u_max = 10.0                              # V", "u_max = 10.0\n\n[estimator]\nforgetting_time = 1e-4\np0 = 1e12\np_max = 1e5\nrate = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]\npull = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]", "estimator.forgetting_time", "forgetting_time = 1e-4"),
    ("estimator covariance overflows", "u_max = 10.0                              # V", "u_max = 10.0\n\n[estimator]\np0 = 1e300\np_max = 1e5\nrate = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]\npull = [1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]", "estimator.p0", "p0 = 1e300"),
    ("input scale not positive", "u_max = 10.0                              # V", "u_max = 10.0\ninput_scale = -1.0", "controller.input_scale", "input_scale = -1.0"),
    // The overflow rule: the law is not finite even at the design's nominal state.
    ("gain overflows the law", "g = 200.0", "g = 1e308", "step[1].g", "g = 1e308"),
    ("tiny eps overflows the law", "eps1 = 5e-3", "eps1 = 1e-308", "step[1].eps1", "eps1 = 1e-308"),
    ("wide bounds overflow the law", "theta_min  = [-30.0,", "theta_min  = [-1e150,", "adaptation.theta_min[0]", "theta_min  ="),
    ("tiny b_min overflows the law", "theta_min  = [-30.0, 0.0, 10.0,", "theta_min  = [-30.0, 0.0, 1e-320,", "adaptation.theta_min[2]", "theta_min  ="),
    ("huge complex poles", "poles = [-200.0, -200.0]", "poles = [[-200.0, 1e100], [-200.0, -1e100]]", "controller.sample_time", "sample_time = 4e-4"),
    ("huge c_phi", "c_phi = [1e-5, 0.0, 1e-5,", "c_phi = [1e308, 0.0, 1e-5,", "step[1].c_phi[0]", "c_phi = [1e308"),
    ("basis NaN", "\"cos(2*pi*y/P)\"", "\"0/0\"", "plant.basis[0]", "basis ="),
    ("basis infinite", "\"sin(2*pi*y/P)\"", "\"ln(0)*y\"", "plant.basis[1]", "basis ="),
    ("constant overflows the basis", "P = 0.06", "P = 1e-320", "constants.P", "P = 1e-320"),
    ("sample time beyond the ZOH", "sample_time = 4e-4", "sample_time = 1e308", "controller.sample_time", "sample_time = 1e308"),
    ("sum with too many terms", "\"cos(2*pi*y/P)\"", "\"y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y+y\"", "plant.basis[0]", "basis ="),
];

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .map(|i| i + 1)
        .unwrap_or_else(|| panic!("`{needle}` not in text"))
}

#[test]
fn every_broken_rule_names_its_field_and_line() {
    for &(name, from, to, field, marker) in CASES {
        assert!(MOTOR.contains(from), "{name}: motor.toml lacks `{from}`");
        let text = MOTOR.replacen(from, to, 1);
        let err = match Spec::parse(&text) {
            Ok(_) => panic!("{name}: accepted"),
            Err(e) => e,
        };
        let first = &err.errors[0];
        let msg = first.to_string();
        if std::env::var_os("ARC_SHOW_ERRORS").is_some() {
            eprintln!("{name:<28} | {err}");
        }
        assert!(
            msg.contains(field),
            "{name}: `{msg}` does not name `{field}`"
        );
        let want_line = line_of(&text, marker);
        assert_eq!(
            first.line, want_line,
            "{name}: `{msg}` on line {} not {want_line}",
            first.line
        );
    }
}

#[test]
fn expression_errors_point_at_the_column_in_the_file() {
    let text = MOTOR.replacen("\"sin(2*pi*y/P)\"", "\"sin(2*pi*x/P)\"", 1);
    let err = Spec::parse(&text).unwrap_err();
    let e = &err.errors[0];
    let line = text.lines().nth(e.line - 1).unwrap();
    let col_byte = line
        .char_indices()
        .nth(e.column - 1)
        .map(|(b, _)| b)
        .unwrap();
    assert_eq!(
        &line[col_byte..col_byte + 1],
        "x",
        "error at `{}`: {e}",
        &line[col_byte..]
    );
}

#[test]
fn a_reference_derivative_beyond_the_second_is_refused_with_the_reason_at_its_column() {
    // The rule derived in arc_core::basis: a term in y_r^(j) needs y_r^(j+ρ−2)
    // of a controller that receives y_r … y_r^(ρ).
    let text = MOTOR.replacen("\"cos(6*pi*y/P)\"", "\"cos(6*pi*y/P)*yr12\"", 1);
    let err = Spec::parse(&text).unwrap_err();
    let e = &err.errors[0];
    assert_eq!(e.field, "plant.basis[2]", "{err}");
    assert!(
        e.message
            .contains("`yr12` is the reference's derivative of order 12")
            && e.message
                .contains("a basis term in y_r^(j) needs y_r^(j+ρ−2), so j ≤ 2"),
        "{err}"
    );
    let line = text.lines().nth(e.line - 1).unwrap();
    let col_byte = line
        .char_indices()
        .nth(e.column - 1)
        .map(|(b, _)| b)
        .unwrap();
    assert!(
        line[col_byte..].starts_with("yr12"),
        "error at `{}`",
        &line[col_byte..]
    );
    // yr, yr1, yr2 are accepted.
    let ok = MOTOR.replacen("\"cos(6*pi*y/P)\"", "\"tanh(yr1/P) + yr*yr2\"", 1);
    assert!(Spec::parse(&ok).is_ok());
}

#[test]
fn several_bad_expressions_are_reported_together() {
    let text = MOTOR
        .replacen("\"sin(2*pi*y/P)\"", "\"sin(2*pi*x/P)\"", 1)
        .replacen("\"cos(6*pi*y/P)\"", "\"cos(6*pi*y/)\"", 1);
    let err = Spec::parse(&text).unwrap_err();
    assert_eq!(err.errors.len(), 2, "{err}");
    assert!(err.errors[0].field == "plant.basis[1]" && err.errors[1].field == "plant.basis[2]");
}

#[test]
fn independent_design_mistakes_are_reported_together() {
    // Three independent mistakes: a short theta_init, a NaN in step 1's c_phi
    // and a zero g in step 2; all three reported, in file order.
    let text = MOTOR
        .replacen(
            "theta_init = [-6.25, 0.0, 25.0,   0.0,   0.0,   0.0,   0.0]",
            "theta_init = [-6.25, 0.0]",
            1,
        )
        .replacen("c_phi = [1e-5, 0.0,", "c_phi = [nan, 0.0,", 1)
        .replacen("g = 210.0", "g = 0.0", 1);
    let err = Spec::parse(&text).unwrap_err();
    let fields: Vec<&str> = err.errors.iter().map(|e| e.field.as_str()).collect();
    assert_eq!(
        fields,
        ["adaptation.theta_init", "step[1].c_phi[0]", "step[2].g"],
        "{err}"
    );
    assert_eq!(err.errors[2].line, line_of(&text, "g = 0.0"));
}

/// A plant n = `n`, m = 0 with every parameter of −a_(n−1)..−a0, b0 uncertain.
fn all_uncertain_spec(n: usize) -> String {
    let list = |v: &str| vec![v; n + 1].join(", ");
    let poles: Vec<String> = (1..=n).map(|i| format!("-{i}.0")).collect();
    let mut spec = format!(
        "[plant]\nn = {n}\nm = 0\nd = [1.0]\n[observer]\npoles = [{}]\n[adaptation]\n\
         theta_min = [{}, 0.5]\ntheta_max = [{}, 2.0]\ntheta_init = [{}, 1.0]\ngamma = [{}]\n",
        poles.join(", "),
        vec!["-1.0"; n].join(", "),
        vec!["1.0"; n].join(", "),
        vec!["0.0"; n].join(", "),
        list("1.0"),
    );
    for i in 1..=n {
        let ct = if i == 1 {
            String::new()
        } else {
            format!("c_theta = [{}]\n", list("2.0"))
        };
        spec += &format!(
            "[[step]]\ng = 1.0\neps1 = 1.0\neps2 = 1.0\nc_phi = [{}]\n{ct}",
            list("0.5")
        );
    }
    spec
}

#[test]
fn deep_designs_with_every_parameter_uncertain_are_accepted() {
    // ρ = 6 with 7 uncertain parameters: beyond the old nested-dual budget
    // (ρ = 6 allowed 1), inside the capacities.
    let spec = Spec::parse(&all_uncertain_spec(6)).expect("ρ = 6, 7 uncertain");
    assert_eq!((spec.design.rho(), spec.design.uncertain().len()), (6, 7));
}

#[test]
fn designs_beyond_the_capacities_are_rejected_with_the_limits() {
    // ρ = 7 > 6: the error names the field, the value and every capacity.
    let err = Spec::parse(&all_uncertain_spec(7)).unwrap_err().to_string();
    assert!(
        err.contains("plant.m")
            && err.contains("ρ = n − m = 7")
            && err.contains("capacity of 6")
            && err.contains("n ≤ 8, ρ = n − m ≤ 6, p ≤ 8, dim θ = n + m + 1 + p ≤ 16"),
        "{err}"
    );
}

#[test]
fn theorem_1_is_an_error_only_under_the_strict_option() {
    use arc::codegen::spec::ParseOptions;
    // c_φ = 1e-6 on every uncertain parameter: c_φ² = 1e-12 < (2/4)/c_θ² = 1e-10.
    let text = MOTOR.replace(
        "c_phi = [1e-5, 0.0, 1e-5, 1e-5, 1e-5, 1e-5, 1e-5]",
        "c_phi = [1e-6, 0.0, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6]",
    );
    assert!(Spec::parse(&text).is_ok(), "the default only warns");
    let strict = ParseOptions {
        strict_theorem1: true,
        ..ParseOptions::default()
    };
    let err = Spec::parse_with(&text, strict).expect_err("strict accepted a failing condition");
    let e = &err.errors[0];
    if std::env::var_os("ARC_SHOW_ERRORS").is_some() {
        eprintln!("{:<28} | {err}", "Theorem 1 (strict)");
    }
    assert_eq!(e.field, "step[1].c_phi[0]", "{err}");
    assert!(e.message.contains("Theorem 1 needs"), "{err}");
    assert_eq!(e.line, line_of(&text, "c_phi = [1e-6"));
    assert!(
        Spec::parse_with(MOTOR, strict).is_ok(),
        "motor.toml meets Theorem 1"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(cases()))]

    /// The spec reader never panics on arbitrary text, and an error always
    /// carries at least one message with a line in the text (0 only for I/O).
    #[test]
    fn spec_reader_never_panics_on_arbitrary_text(src in proptest::prelude::any::<String>()) {
        if let Err(e) = Spec::parse(&src) {
            proptest::prop_assert!(!e.errors.is_empty());
            let _ = e.to_string();
        }
    }

    /// … nor on mutations of the shipped spec: a byte range replaced by
    /// spec-like text (numbers, brackets, keys, quotes, nan/inf).
    #[test]
    fn spec_reader_never_panics_on_mutated_specs(
        at in 0usize..2000, len in 0usize..20,
        with in "[-+.0-9eE\\[\\], =\"a-z_\n#]{0,12}|nan|inf|-inf|1e400|\\[\\[step\\]\\]"
    ) {
        let mut text = MOTOR.to_string();
        let start = at.min(text.len());
        let start = (0..=start).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
        let end = (start + len).min(text.len());
        let end = (end..=text.len()).find(|&i| text.is_char_boundary(i)).unwrap_or(text.len());
        text.replace_range(start..end, &with);
        match Spec::parse(&text) {
            Err(e) => proptest::prop_assert!(!e.errors.is_empty()),
            Ok(spec) => {
                // An accepted mutation is a real design: a few samples run.
                let ts = spec.sample_time.unwrap_or(4e-4);
                if let Ok(mut ctl) = arc::core::Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max) {
                    let yr = vec![0.0; spec.design.rho() + 1];
                    for k in 0..3 {
                        if let Ok(s) = ctl.step(k as f64 * ts, 1e-3 * k as f64, &yr) {
                            proptest::prop_assert!(s.u.is_finite());
                        }
                    }
                }
            }
        }
    }
}

fn cases() -> u32 {
    crate::common::proptest_cases(256)
}
