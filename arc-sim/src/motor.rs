//! The iron-core linear motor of the paper's §5, in volt units (docs/design/paper-notes.md):
//!
//! ```text
//! M ÿ = u − B ẏ − A_f tanh(ẏ / v_s) + F_cog(y) + d(t),   M = 1/b0, B = a1/b0,
//! F_cog(y) = Σ_k A_kc cos(2πk y/P + φ_k) + A_ks sin(2πk y/P + φ_k)
//! ```
//!
//! `y` in m, `u` and forces in V (the amplifier's units), `v_s = 10⁻³ m/s` the
//! width of the smoothed Coulomb friction. The design model `ÿ + a1 ẏ = b0 u +
//! Δ` sees `Δ = b0 (F_cog − A_f tanh(ẏ/v_s) + d)`, so the cogging amplitudes in
//! θ are `c = b0·[A1c, A1s, A3c, A3s]`.

use super::Plant;

/// One cogging harmonic `A_c cos(k x + φ) + A_s sin(k x + φ)`, `x = 2πy/P`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Harmonic {
    /// Harmonic number k.
    pub k: u32,
    /// Cosine amplitude (V).
    pub cos: f64,
    /// Sine amplitude (V).
    pub sin: f64,
    /// Phase φ (rad).
    pub phase: f64,
}

/// Physical parameters of the motor. [`Default`] holds our assumptions for
/// the paper's stage (its values are lost): see the field docs.
#[derive(Clone, Debug, PartialEq)]
pub struct MotorParams {
    /// Viscous coefficient a1 (1/s); 12.5 without load, 4.2 with the 9 kg load.
    pub a1: f64,
    /// Input gain b0 (m/s²/V); 50 without load, 16.7 with the 9 kg load.
    pub b0: f64,
    /// Coulomb friction level A_f (V); default 0.05.
    pub coulomb: f64,
    /// Friction smoothing velocity v_s (m/s); default 10⁻³.
    pub coulomb_velocity: f64,
    /// Magnet pitch P (m); 0.06.
    pub pitch: f64,
    /// Cogging harmonics; default A1c = 0.02, A1s = 0.03, A3c = 0.005,
    /// A3s = 0.01 V and an unmodelled 5th harmonic 0.005 V at phase 0.7 rad.
    pub cogging: Vec<Harmonic>,
}

impl Default for MotorParams {
    fn default() -> Self {
        Self {
            a1: 12.5,
            b0: 50.0,
            coulomb: 0.05,
            coulomb_velocity: 1e-3,
            pitch: 0.06,
            cogging: vec![
                Harmonic {
                    k: 1,
                    cos: 0.02,
                    sin: 0.03,
                    phase: 0.0,
                },
                Harmonic {
                    k: 3,
                    cos: 0.005,
                    sin: 0.01,
                    phase: 0.0,
                },
                Harmonic {
                    k: 5,
                    cos: 0.005,
                    sin: 0.0,
                    phase: 0.7,
                },
            ],
        }
    }
}

impl MotorParams {
    /// The 9 kg load of the paper: a1 = 4.2, b0 = 16.7, the rest as `self`.
    pub fn with_load(mut self) -> Self {
        self.a1 = 4.2;
        self.b0 = 16.7;
        self
    }

    /// The cogging force F_cog(y) (V), directly from the definition.
    pub fn cogging_force(&self, y: f64) -> f64 {
        let x = 2.0 * core::f64::consts::PI * y / self.pitch;
        self.cogging
            .iter()
            .map(|h| {
                let a = h.k as f64 * x + h.phase;
                h.cos * a.cos() + h.sin * a.sin()
            })
            .sum()
    }

    /// The true θ of the design model `[−a1, −a0 = 0, b0, c1..c4]` with the
    /// modelled harmonics (1st and 3rd, zero phase) scaled by b0.
    pub fn theta_true(&self) -> [f64; 7] {
        let mut c = [0.0; 4];
        for h in &self.cogging {
            match (h.k, h.phase == 0.0) {
                (1, true) => (c[0], c[1]) = (h.cos, h.sin),
                (3, true) => (c[2], c[3]) = (h.cos, h.sin),
                _ => {}
            }
        }
        [
            -self.a1,
            0.0,
            self.b0,
            self.b0 * c[0],
            self.b0 * c[1],
            self.b0 * c[2],
            self.b0 * c[3],
        ]
    }
}

impl MotorParams {
    /// The true θ of the design model whose basis adds a friction in the
    /// desired velocity, `tanh(ẏ_r/v)`, and a constant to the two cogging
    /// harmonics: `[−a1, 0, b0, c1..c4, −b0·A_f, 0]` (the motor has no
    /// constant force, so the constant's coefficient is 0). The friction
    /// coefficient is the one that makes the model exact wherever the motor
    /// moves at the desired velocity faster than both smoothing widths.
    pub fn theta_true_friction_load(&self) -> [f64; 9] {
        let t = self.theta_true();
        [
            t[0],
            t[1],
            t[2],
            t[3],
            t[4],
            t[5],
            t[6],
            -self.b0 * self.coulomb,
            0.0,
        ]
    }
}

/// Degree of the per-sample Taylor expansion of F_cog (see [`Expansion`]).
const DEGREE: usize = 12;

/// Largest `k_max·2π|y − y0|/P` (rad) the expansion is used for: the first
/// dropped term is then below `A·0.25¹³/13! ≈ 2.4·10⁻¹⁸·A`, under the rounding
/// of F_cog itself. Farther points (a move of more than ~1 mm within one
/// sample) take the direct formula.
const REACH: f64 = 0.25;

/// F_cog around this sample's start position `y0`:
/// `F_cog(y0 + d) = Σ_{j ≤ 12} f_j d^j` for `|d| ≤ reach`, with
/// `f_j = (2π/P)^j/j! · Σ_k k^j · d^j/dx^j [C_k cos kx + S_k sin kx]/k^j` at
/// `x0 = 2πy0/P`. One `sin_cos` and ~13·k_max multiply-adds per sample buy a
/// right-hand side of 13 multiply-adds with short dependency chains (the RK4
/// stages are sequential, so the plant is latency-bound).
struct Expansion {
    y0: f64,
    reach: f64,
    f: [f64; DEGREE + 1],
}

/// The simulated motor: position and velocity, with an optional external
/// disturbance d(t) (V).
pub struct LinearMotor {
    /// Parameters.
    params: MotorParams,
    /// Cogging as `Σ_k C_k cos kx + S_k sin kx` (phases folded in), indexed by k.
    cogging: Vec<(f64, f64)>,
    /// `2π/P` (rad/m).
    wavenumber: f64,
    /// `1/v_s` (s/m).
    inv_vs: f64,
    /// External force d(t) (V).
    pub disturbance: Option<Box<dyn Fn(f64) -> f64 + Send + Sync>>,
    y: f64,
    v: f64,
}

impl LinearMotor {
    /// At rest at y = 0.
    pub fn new(params: MotorParams) -> Self {
        let kmax = params
            .cogging
            .iter()
            .map(|h| h.k as usize)
            .max()
            .unwrap_or(0);
        let mut cogging = vec![(0.0, 0.0); kmax + 1];
        for h in &params.cogging {
            let (c, s) = (h.phase.cos(), h.phase.sin());
            let e = &mut cogging[h.k as usize];
            e.0 += h.cos * c + h.sin * s;
            e.1 += h.sin * c - h.cos * s;
        }
        let wavenumber = 2.0 * core::f64::consts::PI / params.pitch;
        let inv_vs = 1.0 / params.coulomb_velocity;
        Self {
            params,
            cogging,
            wavenumber,
            inv_vs,
            disturbance: None,
            y: 0.0,
            v: 0.0,
        }
    }

    /// The parameters.
    pub fn params(&self) -> &MotorParams {
        &self.params
    }

    /// F_cog(y) from one `sin_cos` and the angle-addition chain
    /// `(cos (k+1)x, sin (k+1)x) = (cos kx, sin kx)` rotated by `x`.
    fn cogging_direct(&self, y: f64) -> f64 {
        let (s1, c1) = (self.wavenumber * y).sin_cos();
        let (mut ck, mut sk) = (1.0, 0.0);
        let mut f = 0.0;
        for &(c, s) in &self.cogging {
            f += c * ck + s * sk;
            (ck, sk) = (ck * c1 - sk * s1, sk * c1 + ck * s1);
        }
        f
    }

    /// The Taylor coefficients of F_cog at `y0` (see [`Expansion`]).
    fn expansion(&self, y0: f64) -> Expansion {
        let (s1, c1) = (self.wavenumber * y0).sin_cos();
        let mut f = [0.0; DEGREE + 1];
        let (mut ck, mut sk) = (1.0, 0.0);
        for (k, &(c, s)) in self.cogging.iter().enumerate() {
            // g = F_k(x0), h = F_k'(x0)/k; F_k^(j) = k^j (g, h, −g, −h)[j mod 4].
            let (g, h) = (c * ck + s * sk, s * ck - c * sk);
            let mut kj = 1.0;
            for (j, fj) in f.iter_mut().enumerate() {
                let term = match j % 4 {
                    0 => g,
                    1 => h,
                    2 => -g,
                    _ => -h,
                };
                *fj += kj * term;
                kj *= k as f64;
            }
            (ck, sk) = (ck * c1 - sk * s1, sk * c1 + ck * s1);
        }
        let mut scale = 1.0;
        for (j, fj) in f.iter_mut().enumerate() {
            *fj *= scale;
            scale *= self.wavenumber / (j + 1) as f64;
        }
        let kmax = self.cogging.len().saturating_sub(1).max(1) as f64;
        Expansion {
            y0,
            reach: REACH / (kmax * self.wavenumber),
            f,
        }
    }

    /// F_cog(y) from this sample's expansion (Estrin's scheme), or directly
    /// when `y` is out of its reach.
    #[inline]
    fn cogging_near(&self, y: f64, e: &Expansion) -> f64 {
        let d = y - e.y0;
        if d.abs() > e.reach {
            return self.cogging_direct(y);
        }
        let f = &e.f;
        let d2 = d * d;
        let d4 = d2 * d2;
        let d8 = d4 * d4;
        (f[0] + f[1] * d)
            + d2 * (f[2] + f[3] * d)
            + d4 * ((f[4] + f[5] * d) + d2 * (f[6] + f[7] * d))
            + d8 * ((f[8] + f[9] * d) + d2 * (f[10] + f[11] * d) + d4 * f[12])
    }

    /// Velocity ẏ (m/s).
    pub fn velocity(&self) -> f64 {
        self.v
    }

    /// ÿ for the input `w = u + d(t)` (V); `e` is this sample's expansion.
    #[inline]
    fn accel(&self, y: f64, v: f64, w: f64, e: &Expansion) -> f64 {
        let p = &self.params;
        p.b0 * (w - p.coulomb * saturated_tanh(v * self.inv_vs) + self.cogging_near(y, e))
            - p.a1 * v
    }
}

/// `tanh x`, returning `±1` without the call for `|x| ≥ 20`, where
/// `1 − tanh|x| < 2e^(−40) ≈ 8.5·10⁻¹⁸` is below half an ulp of 1 — the
/// correctly rounded value is ±1 there (the friction is saturated whenever the
/// motor moves faster than 20 v_s).
#[inline]
fn saturated_tanh(x: f64) -> f64 {
    if x.abs() >= 20.0 {
        1.0f64.copysign(x)
    } else {
        x.tanh()
    }
}

impl Plant for LinearMotor {
    fn output(&self, _t: f64) -> f64 {
        self.y
    }

    fn advance(&mut self, t: f64, h: f64, u: f64, substeps: usize) {
        let n = substeps.max(1);
        let dt = h / n as f64;
        let base = self.expansion(self.y);
        let state = (self.y, self.v);
        // Without a disturbance the input is the constant `u` over the sample
        // (a separate instance of the loop, with nothing to call per stage).
        (self.y, self.v) = match &self.disturbance {
            None => self.rk4(state, t, dt, n, |_| u, &base),
            Some(d) => self.rk4(state, t, dt, n, |s| u + d(s), &base),
        };
    }
}

impl LinearMotor {
    /// `n` classical RK4 steps of `dt` from `(y, v)` at `t` with the input
    /// `w(s)` (V) and this sample's cogging expansion.
    #[inline(always)]
    fn rk4(
        &self,
        (mut y, mut v): (f64, f64),
        t: f64,
        dt: f64,
        n: usize,
        w: impl Fn(f64) -> f64,
        base: &Expansion,
    ) -> (f64, f64) {
        let half = 0.5 * dt;
        let sixth = dt / 6.0;
        for k in 0..n {
            let tk = t + k as f64 * dt;
            let (w1, w2, w4) = (w(tk), w(tk + half), w(tk + dt));
            let a1 = self.accel(y, v, w1, base);
            let (y2, v2) = (y + half * v, v + half * a1);
            let a2 = self.accel(y2, v2, w2, base);
            let (y3, v3) = (y + half * v2, v + half * a2);
            let a3 = self.accel(y3, v3, w2, base);
            let (y4, v4) = (y + dt * v3, v + dt * a3);
            let a4 = self.accel(y4, v4, w4, base);
            y += sixth * (v + 2.0 * v2 + 2.0 * v3 + v4);
            v += sixth * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        }
        (y, v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_deceleration_matches_the_closed_form() {
        // Without friction, cogging and input: v(t) = v0 e^(−a1 t), y = v0 (1 − e^(−a1 t))/a1.
        let params = MotorParams {
            coulomb: 0.0,
            cogging: vec![],
            ..MotorParams::default()
        };
        let mut m = LinearMotor::new(params);
        m.v = 0.5;
        for k in 0..100 {
            m.advance(k as f64 * 1e-3, 1e-3, 0.0, 10);
        }
        let t: f64 = 0.1;
        let v = 0.5 * (-12.5 * t).exp();
        let y = 0.5 * (1.0 - (-12.5 * t).exp()) / 12.5;
        assert!(
            (m.v - v).abs() < 1e-12 && (m.y - y).abs() < 1e-12,
            "{} {}",
            m.v,
            m.y
        );
    }

    /// The rounding of the definition itself: its angles `k·2πy/P + φ` carry a
    /// few ulps each, times the harmonic's slope `k·|A_k|`.
    fn tolerance(m: &LinearMotor, y: f64) -> f64 {
        let slope: f64 = m
            .params
            .cogging
            .iter()
            .map(|h| h.k as f64 * (h.cos.abs() + h.sin.abs()))
            .sum();
        1e-15 + 4.0 * f64::EPSILON * (m.wavenumber * y).abs() * slope
    }

    fn with_seventh() -> MotorParams {
        let mut params = MotorParams::default();
        params.cogging.push(Harmonic {
            k: 7,
            cos: 0.001,
            sin: -0.002,
            phase: 0.3,
        });
        params
    }

    #[test]
    fn direct_cogging_equals_the_definition() {
        for params in [MotorParams::default(), with_seventh()] {
            let m = LinearMotor::new(params);
            for i in 0..400 {
                let y = -0.6 + 0.003 * i as f64;
                let (a, b) = (m.cogging_direct(y), m.params.cogging_force(y));
                assert!((a - b).abs() < tolerance(&m, y), "y = {y}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn expansion_equals_the_definition_within_and_beyond_its_reach() {
        // Around several base points, out to twice the reach (the fallback).
        for params in [MotorParams::default(), with_seventh()] {
            let m = LinearMotor::new(params);
            for &y0 in &[-0.37, 0.0, 0.123, 0.5] {
                let e = m.expansion(y0);
                assert!(e.reach > 3e-4, "reach {}", e.reach); // ≈ 0.75 m/s at 2.5 kHz
                for i in -400..=400 {
                    let y = y0 + i as f64 * e.reach / 200.0;
                    let (a, b) = (m.cogging_near(y, &e), m.params.cogging_force(y));
                    assert!(
                        (a - b).abs() < tolerance(&m, y),
                        "y0 = {y0}, y = {y}: {a} vs {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn saturated_tanh_is_tanh_to_the_bit() {
        for i in -40_000..=40_000 {
            let x = i as f64 * 1e-3;
            assert_eq!(saturated_tanh(x), x.tanh(), "x = {x}");
        }
    }

    #[test]
    fn theta_true_scales_the_modelled_harmonics() {
        let p = MotorParams::default();
        let th = p.theta_true();
        assert_eq!(th, [-12.5, 0.0, 50.0, 1.0, 1.5, 0.25, 0.5]);
        // By hand: c_f = −b0·A_f = −50·0.05; with the load −16.7·0.05.
        assert_eq!(p.theta_true_friction_load()[7..], [-2.5, 0.0]);
        assert_eq!(p.with_load().theta_true_friction_load()[7], -16.7 * 0.05);
    }
}
