//! The passes on small programs written with the symbolic scalar: each
//! rewrite checked for what it saves (instruction counts) and against values
//! computed directly in `f64` (std's functions, not the tracer's `libm`).

use crate::Scalar;

use super::{optimise, Passes};
use crate::graph::{Binary, Graph, Instr, Program, Sym, Unary};

/// `program` on `input`, traced as it is and optimised: both outputs.
fn both(program: &Program, input: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let opt = optimise(program, Passes::ALL, None).law;
    (program.eval(input), opt.eval(input))
}

fn count(p: &Program, f: impl Fn(&Instr) -> bool) -> usize {
    p.instrs.iter().filter(|i| f(i)).count()
}

fn is_binary(op: Binary) -> impl Fn(&Instr) -> bool {
    move |i| matches!(i, Instr::Binary(o, ..) if *o == op)
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

#[test]
fn constant_factors_cost_nothing() {
    // −(2·(3x)) + (x + x)·0.5 − x/4 = −5.25 x: one product.
    let g = Graph::new();
    let x = g.input(0);
    let e = -(x.scale(3.0).scale(2.0)) + (x + x).scale(0.5) - x / Sym::from_f64(4.0);
    let p = g.schedule(1, &[e]).expect("schedule");
    assert!(p.len() >= 7, "as traced: {p:?}");
    let o = optimise(&p, Passes::ALL, None).law;
    assert_eq!(o.len(), 1, "{o:?}");
    for v in [1.0, -3.5, 1e-8, 7e5] {
        assert!(rel(o.eval(&[v])[0], -5.25 * v) <= 2.0 * f64::EPSILON);
    }
}

#[test]
fn a_common_factor_of_every_lane_is_computed_once() {
    // The shape of ∂α₁/∂θ̂_r: ℓ_r − c·z·(a·ℓ_r), ℓ_r = ω_r/b, a = (ω₀ + ω₁)/b.
    // Factored: ℓ_r·(1 − c·z·a), the bracket shared, one product a lane.
    let g = Graph::new();
    let b = g.input(6);
    let z = g.input(7);
    let a = (g.input(0) + g.input(1)) / b;
    let lanes: Vec<Sym<'_>> = (0..6)
        .map(|r| {
            let l = g.input(r) / b;
            l - (z * (a * l)).scale(7.3)
        })
        .collect();
    let p = g.schedule(8, &lanes).expect("schedule");
    let o = optimise(&p, Passes::ALL, None).law;
    assert_eq!(
        count(&o, is_binary(Binary::Div)),
        1,
        "one reciprocal: {o:?}"
    );
    assert!(
        count(&o, is_binary(Binary::Mul)) <= 6 + 4,
        "{} products for 6 lanes: {o:?}",
        count(&o, is_binary(Binary::Mul))
    );
    assert!(o.len() < p.len() / 2, "{} of {}", o.len(), p.len());
    let input = [0.3, -1.2, 2.5, 0.7, -0.4, 1.9, 1.7, 0.05];
    let (want, got) = both(&p, &input);
    for r in 0..6 {
        // Directly: ℓ_r (1 − 7.3 z a).
        let (bb, zz) = (input[6], input[7]);
        let direct = input[r] / bb * (1.0 - 7.3 * zz * (input[0] + input[1]) / bb);
        assert!(
            rel(got[r], direct) <= 1e-14,
            "lane {r}: {} vs {direct}",
            got[r]
        );
        assert!(rel(got[r], want[r]) <= 1e-14);
    }
}

#[test]
fn squares_of_products_expand_and_share_the_sum() {
    // Σ (s·ω_r)² = s²·Σ ω_r²: the sum of squares once, the factor once.
    let g = Graph::new();
    let s = g.input(5) + g.input(6);
    let mut total = Sym::from_f64(0.0);
    for r in 0..5 {
        let t = s * g.input(r);
        total += t * t;
    }
    let p = g.schedule(7, &[total]).expect("schedule");
    let o = optimise(&p, Passes::ALL, None).law;
    assert!(count(&o, is_binary(Binary::Mul)) <= 5 + 2, "{o:?}");
    let input = [0.5, -1.5, 2.0, 0.25, 3.0, 0.7, -0.2];
    let (want, got) = both(&p, &input);
    let ss: f64 = input[..5].iter().map(|w| w * w).sum();
    assert!(rel(got[0], (input[5] + input[6]).powi(2) * ss) <= 1e-14);
    assert!(rel(got[0], want[0]) <= 1e-14);
}

#[test]
fn harmonics_of_one_angle_take_one_sincos() {
    // The motor's basis as the spec writes it: cos/sin(2πy/P), cos/sin(6πy/P),
    // and a 5th and a negative 2nd harmonic.
    let g = Graph::new();
    let y = g.input(0);
    let pi = core::f64::consts::PI;
    let angle = |k: f64| (y.scale(k * pi)) / Sym::from_f64(0.06);
    let outs = [
        angle(2.0).cos(),
        angle(2.0).sin(),
        angle(6.0).cos(),
        angle(6.0).sin(),
        angle(10.0).cos(),
        angle(-4.0).sin(),
        angle(-4.0).cos(),
    ];
    let p = g.schedule(1, &outs).expect("schedule");
    let trig = |p: &Program| count(p, |i| matches!(i, Instr::Unary(Unary::Sin | Unary::Cos, _)));
    assert_eq!(trig(&p), 7);
    let o = optimise(&p, Passes::ALL, None).law;
    assert_eq!(trig(&o), 2, "{o:?}");
    for k in 0..=40 {
        let yv = -0.1 + 0.005 * k as f64;
        let got = o.eval(&[yv]);
        // std's sin/cos of the arguments as the spec computes them.
        let x = |m: f64| m * pi * yv / 0.06;
        let want = [
            x(2.0).cos(),
            x(2.0).sin(),
            x(6.0).cos(),
            x(6.0).sin(),
            x(10.0).cos(),
            x(-4.0).sin(),
            x(-4.0).cos(),
        ];
        for (j, (a, b)) in got.iter().zip(&want).enumerate() {
            assert!((a - b).abs() <= 1e-13, "y = {yv}, output {j}: {a} vs {b}");
        }
    }
}

#[test]
fn repeated_divisions_share_one_reciprocal() {
    let g = Graph::new();
    let (x, y, d) = (g.input(0), g.input(1), g.input(2) + g.input(3));
    let p = g
        .schedule(4, &[x / d, y / d, (x * y) / d])
        .expect("schedule");
    let o = optimise(&p, Passes::ALL, None).law;
    assert_eq!(count(&o, is_binary(Binary::Div)), 1, "{o:?}");
    let input = [1.5, -0.3, 0.7, 2.2];
    let (want, got) = both(&p, &input);
    for j in 0..3 {
        assert!(rel(got[j], want[j]) <= 4.0 * f64::EPSILON);
    }
}

#[test]
fn sums_share_their_common_terms() {
    // a + b + c + d and b + c + d + e: b + c + d once; 4 additions, not 6.
    let g = Graph::new();
    let v: Vec<Sym<'_>> = (0..5).map(|k| g.input(k)).collect();
    let s1 = v[0] + v[1] + v[2] + v[3];
    let s2 = v[1] + v[2] + v[3] + v[4];
    let p = g.schedule(5, &[s1, s2]).expect("schedule");
    let o = optimise(&p, Passes::ALL, None).law;
    assert_eq!(count(&o, is_binary(Binary::Add)), 4, "{o:?}");
    let input = [1.0, 2.0, 4.0, 8.0, 16.0];
    assert_eq!(o.eval(&input), vec![15.0, 30.0]);
}

#[test]
fn no_coefficient_overflows_where_the_traced_program_does_not() {
    // (x·1e200)·1e200 / 1e300 at x = 1e-250: 1e-150 as traced; a folded
    // coefficient 1e100 would be fine, but 1e400 must never be formed.
    let g = Graph::new();
    let x = g.input(0);
    let e = x.scale(1e200).scale(1e200) / Sym::from_f64(1e300);
    let p = g.schedule(1, &[e]).expect("schedule");
    let (want, got) = both(&p, &[1e-250]);
    assert!(
        got[0].is_finite() && rel(got[0], want[0]) <= 1e-15,
        "{got:?} vs {want:?}"
    );
}

#[test]
fn no_passes_is_the_traced_program() {
    let g = Graph::new();
    let x = g.input(0);
    let p = g.schedule(1, &[-(x + x).scale(3.0)]).expect("schedule");
    assert_eq!(optimise(&p, Passes::NONE, None).law, p);
}
