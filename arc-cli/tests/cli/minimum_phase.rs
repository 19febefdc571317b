//! The paper's first assumption in `arc check`, `arc gen` and `arc sim`: the
//! plant minimum phase (`B(s)` Hurwitz) at θ_init and `theta_true`, and over
//! the bounds by Kharitonov's theorem. The expected zeros and verdicts are
//! worked by hand for `B(s) = b_1 s + b_0` (one zero at `−b_0/b_1`) and
//! `B(s) = s² + b_1 s + b_0` (Hurwitz iff `b_1, b_0 > 0`; for an interval
//! quadratic with positive bounds every member is Hurwitz).

use super::support::{arc, scratch};

/// A spec of `n`, `m` and `d` with the given bounds, estimate and (as
/// `[simulation] theta_true`) true θ, one basis function, ρ = n − m steps
/// of ordinary gains and a 1 kHz loop.
fn plant(n: usize, m: usize, d: &str, bounds: [&[f64]; 3], truth: Option<&[f64]>) -> String {
    let list = |v: &[f64]| format!("{v:?}");
    let dim = bounds[0].len();
    let ones = list(&vec![3.0; dim]);
    let poles: Vec<f64> = (0..n).map(|i| -5.0 - i as f64).collect();
    let mut text = format!(
        "[plant]\nn = {n}\nm = {m}\nd = {d}\nbasis = [\"sin(y)\"]\n[observer]\npoles = {}\n\
         [adaptation]\ntheta_min = {}\ntheta_max = {}\ntheta_init = {}\ngamma = {}\n",
        list(&poles),
        list(bounds[0]),
        list(bounds[1]),
        list(bounds[2]),
        list(&vec![1.0; dim]),
    );
    for i in 1..=n - m {
        text += &format!(
            "[[step]]\ng = {}\neps1 = 0.5\neps2 = 0.5\nc_phi = {ones}\n",
            2 * i + 1
        );
        if i > 1 {
            text += &format!("c_theta = {ones}\n");
        }
    }
    text += "[controller]\nsample_time = 1e-3\n";
    if let Some(t) = truth {
        text += &format!("[simulation]\ntheta_true = {}\n", list(t));
    }
    text
}

/// A ρ = 2 plant `(b_1 s + b_0)/(s³ + a_2 s² + a_1 s + a_0)`; `b` the bounds,
/// estimate and true value of `(b_1, b_0)`.
fn spec(b_min: [f64; 2], b_max: [f64; 2], b_init: [f64; 2], b_true: Option<[f64; 2]>) -> String {
    let with = |a: [f64; 3], b: [f64; 2], c: f64| [a[0], a[1], a[2], b[0], b[1], c];
    let truth = b_true.map(|b| with([-1.5, -0.8, -0.5], b, 0.1));
    plant(
        3,
        1,
        "[1.0, 2.0]",
        [
            &with([-2.0, -1.2, -1.0], b_min, -0.3),
            &with([-1.0, -0.4, -0.1], b_max, 0.3),
            &with([-1.5, -0.8, -0.5], b_init, 0.0),
        ],
        truth.as_ref().map(|t| &t[..]),
    )
}

fn write(name: &str, text: &str) -> String {
    let path = scratch(name).join("plant.toml");
    std::fs::write(&path, text).expect("write spec");
    path.to_string_lossy().into_owned()
}

fn line<'a>(stdout: &'a str, start: &str) -> &'a str {
    stdout
        .lines()
        .find(|l| l.trim_start().starts_with(start))
        .unwrap_or_else(|| panic!("no line starting `{start}` in\n{stdout}"))
}

/// The report's line starting `start` contains `needle`.
#[track_caller]
fn has(stdout: &str, start: &str, needle: &str) {
    let l = line(stdout, start);
    assert!(l.contains(needle), "`{needle}` not in `{l}`\n{stdout}");
}

#[test]
fn a_zero_left_of_the_axis_everywhere_in_the_bounds_passes() {
    // b_1 ∈ [0.5, 2], b_0 ∈ [1, 3]: the zero −b_0/b_1 ∈ [−6, −0.5].
    let spec = write(
        "mp-ok",
        &spec([0.5, 1.0], [2.0, 3.0], [1.0, 2.0], Some([1.25, 2.5])),
    );
    let run = arc(&["check", &spec, "--strict"]);
    assert_eq!(run.code, 0, "{run:?}");
    has(
        &run.stdout,
        "Minimum phase",
        "holds for every θ within the bounds",
    );
    // −2/1 and −2.5/1.25.
    has(&run.stdout, "at theta_init", "zeros -2  pass");
    has(&run.stdout, "at theta_true", "zeros -2  pass");
    assert!(!run.stderr.contains("minimum phase"), "{}", run.stderr);
}

#[test]
fn bounds_that_admit_a_right_half_plane_zero_are_reported_but_not_refused() {
    // b_0 ∈ [−0.5, 3]: the corner (b_1, b_0) = (0.5, −0.5) has its zero at +1
    // (Kharitonov's K1 = l_0 + l_1 s takes both lower bounds); the estimate
    // and the true plant (zero at −2) are minimum phase.
    let spec = write(
        "mp-bounds",
        &spec([0.5, -0.5], [2.0, 3.0], [1.0, 2.0], Some([1.0, 2.0])),
    );
    let run = arc(&["check", &spec, "--strict"]);
    assert_eq!(run.code, 0, "{run:?}");
    has(
        &run.stdout,
        "Minimum phase",
        "NOT for every θ within the bounds: B(s) = 0.5 s − 0.5 is inside them, with zeros 1",
    );
    assert!(!run.stderr.contains("minimum phase"), "{}", run.stderr);
}

#[test]
fn a_non_minimum_phase_plant_warns_and_strict_refuses_in_every_command() {
    // θ_init: B = s − 1 (zero at +1); θ_true: B = 1.2 s − 0.6 (zero at +0.5).
    let spec = write(
        "mp-bad",
        &spec([0.5, -3.0], [2.0, -0.2], [1.0, -1.0], Some([1.2, -0.6])),
    );
    let run = arc(&["check", &spec]);
    assert_eq!(run.code, 0, "{run:?}");
    has(
        &run.stdout,
        "at theta_init",
        "B(s) = 1 s − 1, zeros 1  FAIL",
    );
    has(
        &run.stdout,
        "at theta_true",
        "B(s) = 1.2 s − 0.6, zeros 0.5  FAIL",
    );
    assert!(
        run.stderr
            .contains("warning: the plant is not minimum phase"),
        "{}",
        run.stderr
    );
    arc(&["check", &spec, "--strict"]).refused(&["not minimum phase", "--strict"]);

    let out = scratch("mp-bad-out")
        .join("gen")
        .to_string_lossy()
        .into_owned();
    let gen = arc(&["gen", "--lang", "c", &spec, "--out", &out]);
    assert_eq!(gen.code, 0, "{gen:?}");
    assert!(
        gen.stderr
            .contains("not minimum phase at theta_init or theta_true"),
        "{}",
        gen.stderr
    );
    arc(&["gen", "--lang", "c", &spec, "--out", &out, "--strict"])
        .refused(&["not minimum phase", "--strict"]);
}

#[test]
fn an_interval_quadratic_numerator_is_judged_by_its_bounds() {
    // n = 4, m = 2: B = b_2 s² + b_1 s + b_0. Positive bounds: every member
    // Hurwitz (a quadratic with positive coefficients). Let b_1 reach 0:
    // K2 = u_0 + u_1 s + l_2 s² is fine but K1 = l_0 + l_1 s + u_2 s² has
    // l_1 = 0 (zeros on the imaginary axis), so not every member is.
    let quadratic = |b1_min: f64| {
        plant(
            4,
            2,
            "[1.0, 3.0, 2.0]",
            [
                &[-2.0, -1.2, -1.0, -1.0, 0.5, b1_min, 1.0, -0.3],
                &[-1.0, -0.4, -0.1, -0.1, 2.0, 2.0, 4.0, 0.3],
                &[-1.5, -0.8, -0.5, -0.5, 1.0, 1.0, 2.0, 0.0],
            ],
            None,
        )
    };
    let ok = arc(&["check", &write("mp-quad-ok", &quadratic(0.2))]);
    assert_eq!(ok.code, 0, "{ok:?}");
    has(&ok.stdout, "Minimum phase", "holds for every θ");
    // θ_init: s² + s + 2, zeros −1/2 ± i√7/2 = −0.5 ± 1.32288i.
    assert!(
        line(&ok.stdout, "at theta_init")
            .contains("B(s) = 1 s^2 + 1 s + 2, zeros -0.5 +1.32288i, -0.5 −1.32288i")
            || line(&ok.stdout, "at theta_init")
                .contains("B(s) = 1 s^2 + 1 s + 2, zeros -0.5 −1.32288i, -0.5 +1.32288i"),
        "{}",
        ok.stdout
    );
    let edge = arc(&["check", &write("mp-quad-edge", &quadratic(0.0))]);
    has(&edge.stdout, "Minimum phase", "NOT for every θ");
    // K1 (highest power first: u_2, l_1, l_0) = 2 s² + 0 s + 1.
    has(
        &edge.stdout,
        "Minimum phase",
        "B(s) = 2 s^2 + 0 s + 1 is inside them",
    );
}
