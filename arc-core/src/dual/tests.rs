//! Dual derivatives against central finite differences (independent of the
//! chain rule implementation), for single and nested duals.

use super::Dual;
use crate::Scalar;
use proptest::prelude::*;

/// A test function using every operation of [`Scalar`]; `x > 0` keeps ln/sqrt real.
fn f<S: Scalar>(x: S, y: S) -> S {
    let a = (x * y).sin() + x.cos() * y.exp().scale(0.3) - (x / (y.square().add_f64(1.0))).tanh();
    let b = x.ln() * y.atan() + x.sqrt().powi(3) - y.powi(-2).scale(0.01) + (x.scale(0.2)).tan();
    a * b - b / (a.square().add_f64(2.0))
}

fn fd<F: Fn(f64) -> f64>(g: F, x: f64) -> f64 {
    let h = 1e-5 * (1.0 + x.abs());
    (g(x + h) - g(x - h)) / (2.0 * h)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(crate::test_cases(256)))]

    #[test]
    fn first_derivatives_match_central_differences(x in 0.2f64..2.0, y in 0.5f64..2.0) {
        let d = f(Dual::<f64, 2>::variable(x, 0), Dual::variable(y, 1));
        prop_assert!(close(d.re, f(x, y), 1e-15));
        prop_assert!(close(d.eps[0], fd(|s| f(s, y), x), 1e-7), "{} vs {}", d.eps[0], fd(|s| f(s, y), x));
        prop_assert!(close(d.eps[1], fd(|s| f(x, s), y), 1e-7));
    }

    #[test]
    fn nested_duals_give_second_derivatives(x in 0.2f64..2.0, y in 0.5f64..2.0) {
        // Inner level seeds x (slot 0); outer level seeds x and y.
        type D1 = Dual<f64, 2>;
        type D2 = Dual<D1, 1>;
        let xv = D2 { re: D1::variable(x, 0), eps: [D1::constant(1.0)] };
        let mut yv = D2::constant(D1::variable(y, 1));
        yv.eps = [D1::constant(0.0)];
        let d = f(xv, yv);
        // d.eps[0].eps[0] = ∂²f/∂x², d.eps[0].eps[1] = ∂²f/∂x∂y, checked by FD of the analytic-by-FD first derivatives.
        let dfx = |s: f64, t: f64| fd(|u| f(u, t), s);
        prop_assert!(close(d.eps[0].re, dfx(x, y), 1e-7));
        prop_assert!(close(d.eps[0].eps[0], fd(|s| f(Dual::<f64, 1>::variable(s, 0), Dual::constant(y)).eps[0], x), 1e-6));
        prop_assert!(close(d.eps[0].eps[1], fd(|t| f(Dual::<f64, 1>::variable(x, 0), Dual::constant(t)).eps[0], y), 1e-6));
        // The pure second difference, fully independent of the dual arithmetic.
        let h = 1e-4;
        let second = (f(x + h, y) - 2.0 * f(x, y) + f(x - h, y)) / (h * h);
        prop_assert!(close(d.eps[0].eps[0], second, 1e-4), "{} vs {}", d.eps[0].eps[0], second);
    }
}

#[test]
fn three_levels_third_derivative() {
    // d³/dx³ of x⁵ sin x at x = 0.7 (closed form: 60x² sin x + 60x³ cos x − 15x⁴ sin x − x⁵ cos x).
    type D1 = Dual<f64, 1>;
    type D2 = Dual<D1, 1>;
    type D3 = Dual<D2, 1>;
    let x = 0.7f64;
    let one2 = D2::constant(D1::constant(1.0));
    let xv = D3 {
        re: D2 {
            re: D1::variable(x, 0),
            eps: [D1::constant(1.0)],
        },
        eps: [one2],
    };
    let v = xv.powi(5) * xv.sin();
    let want = 60.0 * x * x * x.sin() + 60.0 * x.powi(3) * x.cos()
        - 15.0 * x.powi(4) * x.sin()
        - x.powi(5) * x.cos();
    assert!((v.eps[0].eps[0].eps[0] - want).abs() < 1e-12 * want.abs().max(1.0));
}
