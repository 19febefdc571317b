//! The iron-core linear motor of the paper's §5, in volt units (DESIGN.md §5):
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

/// `(sin, cos)` of the cogging angle at a base position.
struct Phase {
    y: f64,
    s: f64,
    c: f64,
}

/// The simulated motor: position and velocity, with an optional external
/// disturbance d(t) (V).
pub struct LinearMotor {
    /// Parameters.
    params: MotorParams,
    /// Cogging as `Σ_k C_k cos kx + S_k sin kx` (phases folded in), indexed by k.
    cogging: Vec<(f64, f64)>,
    /// The same, padded to k = 0..=5, when no harmonic is above the 5th.
    cogging_small: Option<[(f64, f64); 6]>,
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
        let cogging_small = (cogging.len() <= 6).then(|| {
            let mut h = [(0.0, 0.0); 6];
            h[..cogging.len()].copy_from_slice(&cogging);
            h
        });
        let wavenumber = 2.0 * core::f64::consts::PI / params.pitch;
        let inv_vs = 1.0 / params.coulomb_velocity;
        Self {
            params,
            cogging,
            cogging_small,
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

    /// F_cog(y) from one sine/cosine pair (see [`Self::cogging_from`]).
    #[cfg(test)]
    fn cogging_fast(&self, y: f64) -> f64 {
        let (s1, c1) = (self.wavenumber * y).sin_cos();
        self.cogging_from(s1, c1)
    }

    /// F_cog from `(sin x, cos x)`, `x = 2πy/P`: the harmonics from the angle
    /// addition formulas. Up to the 5th harmonic a shallow tree of double and
    /// sum angles (2 = 1 + 1, 3 = 2 + 1, 4 = 2 + 2, 5 = 3 + 2); beyond, a chain.
    #[inline]
    fn cogging_from(&self, s1: f64, c1: f64) -> f64 {
        if let Some(h) = &self.cogging_small {
            let (c2, s2) = (c1 * c1 - s1 * s1, 2.0 * s1 * c1);
            let (c3, s3) = (c2 * c1 - s2 * s1, s2 * c1 + c2 * s1);
            let (c4, s4) = (c2 * c2 - s2 * s2, 2.0 * s2 * c2);
            let (c5, s5) = (c3 * c2 - s3 * s2, s3 * c2 + c3 * s2);
            return h[0].0
                + (h[1].0 * c1 + h[1].1 * s1)
                + (h[2].0 * c2 + h[2].1 * s2)
                + (h[3].0 * c3 + h[3].1 * s3)
                + (h[4].0 * c4 + h[4].1 * s4)
                + (h[5].0 * c5 + h[5].1 * s5);
        }
        let (mut ck, mut sk) = (1.0, 0.0);
        let mut f = 0.0;
        for &(c, s) in &self.cogging {
            f += c * ck + s * sk;
            (ck, sk) = (ck * c1 - sk * s1, sk * c1 + ck * s1);
        }
        f
    }

    /// `(sin x, cos x)` at `x = 2πy/P`, rotated from those at a base point
    /// `y0` of the same sample by `δ = 2π(y − y0)/P`: within a sample `|δ|` is
    /// small, and the Taylor series of `sin δ`, `cos δ` to `δ¹¹`, `δ¹²` are then
    /// exact to rounding (the first dropped terms are below `10⁻²⁰` for
    /// `|δ| ≤ 0.1`; larger `δ` fall back to `sin_cos`). One `sin_cos` per
    /// sample instead of one per right-hand-side evaluation.
    #[inline]
    fn phase(&self, y: f64, base: &Phase) -> (f64, f64) {
        let d = self.wavenumber * (y - base.y);
        if d.abs() > 0.1 {
            return (self.wavenumber * y).sin_cos();
        }
        // sin δ = δ Σ_k (−δ²)^k/(2k+1)!, cos δ = Σ_k (−δ²)^k/(2k)!, k ≤ 5 resp. 6,
        // as polynomials in δ² evaluated by Estrin's scheme (short dependency chains:
        // the plant's right-hand side is latency-bound).
        let d2 = d * d;
        let d4 = d2 * d2;
        let d8 = d4 * d4;
        const S: [f64; 6] = [
            1.0,
            -1.0 / 6.0,
            1.0 / 120.0,
            -1.0 / 5040.0,
            1.0 / 362_880.0,
            -1.0 / 39_916_800.0,
        ];
        const C: [f64; 7] = [
            1.0,
            -0.5,
            1.0 / 24.0,
            -1.0 / 720.0,
            1.0 / 40_320.0,
            -1.0 / 3_628_800.0,
            1.0 / 479_001_600.0,
        ];
        let sd = d * ((S[0] + S[1] * d2) + d4 * (S[2] + S[3] * d2) + d8 * (S[4] + S[5] * d2));
        let cd =
            (C[0] + C[1] * d2) + d4 * (C[2] + C[3] * d2) + d8 * ((C[4] + C[5] * d2) + d4 * C[6]);
        (base.s * cd + base.c * sd, base.c * cd - base.s * sd)
    }

    /// Velocity ẏ (m/s).
    pub fn velocity(&self) -> f64 {
        self.v
    }

    /// ÿ for the input `w = u + d(t)` (V); `base` is this sample's phase point.
    #[inline]
    fn accel(&self, y: f64, v: f64, w: f64, base: &Phase) -> f64 {
        let p = &self.params;
        let friction = p.coulomb * (v * self.inv_vs).tanh();
        let (s1, c1) = self.phase(y, base);
        p.b0 * (w - friction + self.cogging_from(s1, c1)) - p.a1 * v
    }
}

impl Plant for LinearMotor {
    fn output(&self, _t: f64) -> f64 {
        self.y
    }

    fn advance(&mut self, t: f64, h: f64, u: f64, substeps: usize) {
        let n = substeps.max(1);
        let dt = h / n as f64;
        let (mut y, mut v) = (self.y, self.v);
        let w = |s: f64| u + self.disturbance.as_ref().map_or(0.0, |f| f(s));
        let (s0, c0) = (self.wavenumber * y).sin_cos();
        let base = Phase { y, s: s0, c: c0 };
        for k in 0..n {
            let tk = t + k as f64 * dt;
            let (w1, w2, w4) = (w(tk), w(tk + 0.5 * dt), w(tk + dt));
            let a1 = self.accel(y, v, w1, &base);
            let (y2, v2) = (y + 0.5 * dt * v, v + 0.5 * dt * a1);
            let a2 = self.accel(y2, v2, w2, &base);
            let (y3, v3) = (y + 0.5 * dt * v2, v + 0.5 * dt * a2);
            let a3 = self.accel(y3, v3, w2, &base);
            let (y4, v4) = (y + dt * v3, v + dt * a3);
            let a4 = self.accel(y4, v4, w4, &base);
            y += dt / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4);
            v += dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        }
        self.y = y;
        self.v = v;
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

    #[test]
    fn fast_cogging_equals_the_definition() {
        let m = LinearMotor::new(MotorParams::default());
        for i in 0..200 {
            let y = -0.3 + 0.003 * i as f64;
            let (a, b) = (m.cogging_fast(y), m.params.cogging_force(y));
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
    }

    #[test]
    fn rotated_phase_equals_sin_cos() {
        // Against sin_cos directly, across the Taylor range and past the fallback.
        // `2πy/P` itself is rounded (to half an ulp of the angle, 7e-15 at y = 0.5),
        // and the rotation rounds `2πy0/P + 2π(y − y0)/P` instead: both are
        // within a few ulps of the angle of the exact value.
        let m = LinearMotor::new(MotorParams::default());
        for &y0 in &[-0.37, 0.0, 0.123, 0.5] {
            let (s, c) = (m.wavenumber * y0).sin_cos();
            let base = Phase { y: y0, s, c };
            for i in -300..=300 {
                let y = y0 + i as f64 * 5e-6; // δ up to ±0.157 rad
                let (got_s, got_c) = m.phase(y, &base);
                let (s, c) = (m.wavenumber * y).sin_cos();
                let tol = 1e-15 + 4.0 * f64::EPSILON * (m.wavenumber * y).abs();
                assert!(
                    (got_s - s).abs() < tol && (got_c - c).abs() < tol,
                    "y0 = {y0}, y = {y}: ({got_s}, {got_c}) vs ({s}, {c})"
                );
            }
        }
    }

    #[test]
    fn long_cogging_chain_equals_the_definition() {
        // A 7th harmonic takes the chain instead of the tree.
        let mut params = MotorParams::default();
        params.cogging.push(Harmonic {
            k: 7,
            cos: 0.001,
            sin: -0.002,
            phase: 0.3,
        });
        let m = LinearMotor::new(params);
        assert!(m.cogging_small.is_none());
        for i in 0..200 {
            let y = -0.3 + 0.003 * i as f64;
            let (a, b) = (m.cogging_fast(y), m.params.cogging_force(y));
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
    }

    #[test]
    fn theta_true_scales_the_modelled_harmonics() {
        let p = MotorParams::default();
        let th = p.theta_true();
        assert_eq!(th, [-12.5, 0.0, 50.0, 1.0, 1.5, 0.25, 0.5]);
    }
}
