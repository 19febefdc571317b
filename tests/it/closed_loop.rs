//! The runtime controller in closed loop with the motor's design model
//! (ÿ = −a1 ẏ + b0 u + qᵀc, true θ inside the bounds, no unmodelled effects),
//! integrated by RK4 with 10 sub-steps per 2.5 kHz sample and the control held.
//! Checks what the theory promises (Theorem 1 B: with parametric uncertainty
//! only, the error keeps falling; P1: θ̂ in its bounds) and that the applied u
//! drives λ.

use arc::core::Controller;

use crate::motor_law::motor_spec;

struct Motor {
    a1: f64,
    b0: f64,
    c: [f64; 4],
}

impl Motor {
    fn accel(&self, y: f64, v: f64, u: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI / 0.06;
        let q = [
            (w * y).cos(),
            (w * y).sin(),
            (3.0 * w * y).cos(),
            (3.0 * w * y).sin(),
        ];
        -self.a1 * v + self.b0 * u + q.iter().zip(&self.c).map(|(a, b)| a * b).sum::<f64>()
    }
    fn advance(&self, s: [f64; 2], u: f64, h: f64) -> [f64; 2] {
        let f = |s: [f64; 2]| [s[1], self.accel(s[0], s[1], u)];
        let add = |a: [f64; 2], k: [f64; 2], c: f64| [a[0] + c * k[0], a[1] + c * k[1]];
        let mut s = s;
        let dt = h / 10.0;
        for _ in 0..10 {
            let k1 = f(s);
            let k2 = f(add(s, k1, dt / 2.0));
            let k3 = f(add(s, k2, dt / 2.0));
            let k4 = f(add(s, k3, dt));
            s = [
                s[0] + dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                s[1] + dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            ];
        }
        s
    }
}

/// y_r = 0.05 sin 2πt faded in by a smooth window w(t) = sin²(πt/2T) on [0, T], T = 0.5 s.
fn reference(t: f64) -> [f64; 3] {
    let om = 2.0 * std::f64::consts::PI;
    let (s, c) = ((om * t).sin(), (om * t).cos());
    let (y, yd, ydd) = (0.05 * s, 0.05 * om * c, -0.05 * om * om * s);
    let big_t = 0.5;
    if t >= big_t {
        return [y, yd, ydd];
    }
    let a = std::f64::consts::PI / (2.0 * big_t);
    let w = (a * t).sin().powi(2);
    let wd = a * (2.0 * a * t).sin();
    let wdd = 2.0 * a * a * (2.0 * a * t).cos();
    [w * y, wd * y + w * yd, wdd * y + 2.0 * wd * yd + w * ydd]
}

#[test]
fn motor_tracking_error_keeps_falling_and_estimates_stay_in_bounds() {
    let spec = motor_spec();
    let ts = spec.sample_time.expect("motor.toml sets the sample time");
    let mut ctl =
        Controller::new(spec.design, spec.basis.clone(), ts, spec.u_max).expect("controller");
    // Cogging in the design model's units: c = b0·[A1c, A1s, A3c, A3s] (V → m/s²).
    let plant = Motor {
        a1: 12.5,
        b0: 50.0,
        c: [1.0, 1.5, 0.25, 0.5],
    };
    let (lo, hi) = (
        ctl.design().theta_min().to_vec(),
        ctl.design().theta_max().to_vec(),
    );
    let mut s = [0.0, 0.0];
    let steps = (8.0 / ts).round() as usize;
    let window = (1.0 / ts) as usize;
    let mut max_err = vec![0.0f64; steps.div_ceil(window)];
    for k in 0..steps {
        let t = k as f64 * ts;
        let yr = reference(t);
        let lambda_before = ctl.lambda().to_vec();
        let sample = ctl.step(t, s[0], &yr).expect("finite law");
        assert!(sample.u.is_finite() && sample.u.abs() <= 10.0);
        for (j, th) in ctl.theta_hat().iter().enumerate() {
            assert!(
                *th >= lo[j] && *th <= hi[j],
                "θ̂[{j}] = {th} left [{}, {}]",
                lo[j],
                hi[j]
            );
        }
        // λ advanced with the applied (saturated) u: λ⁺ = Φ λ + Γ_en u.
        let z = ctl.zoh();
        for i in 0..2 {
            let terms = [
                z.phi_row(i)[0] * lambda_before[0],
                z.phi_row(i)[1] * lambda_before[1],
                z.gamma_en()[i] * sample.u,
            ];
            let want: f64 = terms.iter().sum();
            let scale: f64 = terms.iter().map(|v| v.abs()).sum();
            assert!(
                (ctl.lambda()[i] - want).abs() <= 4.0 * f64::EPSILON * scale,
                "λ[{i}] not driven by the applied u"
            );
        }
        s = plant.advance(s, sample.u, ts);
        let w = k / window;
        max_err[w] = max_err[w].max((s[0] - reference(t + ts)[0]).abs());
    }
    eprintln!(
        "max |e| per second (µm): {:?}",
        max_err.iter().map(|e| e * 1e6).collect::<Vec<_>>()
    );
    // After the transient (the first 3 s, the fade-in and the first adaptation),
    // each second's peak error is below the previous one's (asymptotic tracking,
    // Theorem 1 B). With the practical Γ = 1e6 the fall is slow (≈ 1 %/s: the
    // regressors are filter states of order 1/k2), so the test asks for a
    // monotone fall of at least 3 % over the last five seconds.
    for w in 4..max_err.len() {
        assert!(
            max_err[w] < max_err[w - 1],
            "error did not fall in second {w}: {max_err:?}"
        );
    }
    assert!(
        max_err[max_err.len() - 1] < 0.97 * max_err[3],
        "{max_err:?}"
    );
    // And how well: a regression ceiling, not an expected value — 1.5× the
    // 13.2 µm peak of the worst second measured on this test's base (main at
    // ff38777: 13.2 µm in the first second, 12.3 µm in the last). A falling
    // error at ten times the size would pass the checks above.
    for (w, e) in max_err.iter().enumerate() {
        assert!(
            *e <= 20e-6,
            "second {w}: max |e| = {:.2} µm above the 20 µm ceiling",
            e * 1e6
        );
    }
}
