//! The guaranteed bounds of Theorem 1 (A), eq. (57):
//!
//! ```text
//! V_ρ(t) ≤ e^(−λρ t) V_ρ(0) + (ε̄ρ1 + ε̄ρ2 δ̄²)/λρ · (1 − e^(−λρ t)),
//! λρ = 2 min_i g_i,   ε̄ρ1 = Σ_i ε_i1,   ε̄ρ2 = Σ_i ε_i2,   V_ρ = ½ Σ_i z_i²,
//! ```
//!
//! where δ̄ bounds the lumped uncertainty `Δ̄_1 = a_(n−1) d_y + ḋ_y + ε_u2`
//! entering `ż_1` (eq. 21; units of `ẏ`, the decaying `ε_2` excluded, docs/design/paper-notes.md
//!). Since `½ z_1² ≤ V_ρ`, the tracking error obeys
//! `|z_1(t)| ≤ √(2 V_ρ(t))`, and in steady state `|z_1| ≤ √(2 V_∞)` with
//! `V_∞ = (ε̄ρ1 + ε̄ρ2 δ̄²)/λρ`. `V_ρ` converges with time constant `1/λρ`, so
//! the envelope of `|z_1|` converges with `2/λρ`.
//!
//! Units: `z_1` is in the spec's output unit (metres for the motor), `g_i` in
//! 1/s, so `λρ` is in 1/s and `V_ρ` in (output unit)².

use arc_core::Design;

/// Theorem 1's numbers for a design and a bound δ̄.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Theorem1Bounds {
    /// `λρ = 2 min g_i` (1/s).
    pub lambda: f64,
    /// `ε̄ρ1 = Σ ε_i1`.
    pub eps1_sum: f64,
    /// `ε̄ρ2 = Σ ε_i2`.
    pub eps2_sum: f64,
    /// The δ̄ used.
    pub delta_bar: f64,
    /// `V_∞ = (ε̄ρ1 + ε̄ρ2 δ̄²)/λρ`.
    pub v_inf: f64,
    /// `√(2 V_∞)`: the steady-state bound on `|z_1|`.
    pub z1_inf: f64,
    /// `1/λρ` (s): time constant of `V_ρ`.
    pub tau_v: f64,
    /// `2/λρ` (s): time constant of the `|z_1|` envelope.
    pub tau_z: f64,
}

impl Theorem1Bounds {
    /// The bounds of `design` for `|Δ̄_1| ≤ delta_bar`.
    pub fn of(design: &Design, delta_bar: f64) -> Self {
        let rho = design.rho();
        let steps = (1..=rho).map(|i| design.step(i));
        let g_min = steps.clone().map(|s| s.g).fold(f64::INFINITY, f64::min);
        let eps1_sum: f64 = steps.clone().map(|s| s.eps1).sum();
        let eps2_sum: f64 = steps.map(|s| s.eps2).sum();
        let lambda = 2.0 * g_min;
        let v_inf = (eps1_sum + eps2_sum * delta_bar * delta_bar) / lambda;
        Self {
            lambda,
            eps1_sum,
            eps2_sum,
            delta_bar,
            v_inf,
            z1_inf: (2.0 * v_inf).sqrt(),
            tau_v: 1.0 / lambda,
            tau_z: 2.0 / lambda,
        }
    }

    /// The right-hand side of (57) at time `t` from `V_ρ(0) = v0`.
    pub fn v_bound(&self, v0: f64, t: f64) -> f64 {
        let e = (-self.lambda * t).exp();
        e * v0 + self.v_inf * (1.0 - e)
    }
}

/// `value` in `unit` with an SI prefix (`3.2 µm`, `12 ms`), 3 significant digits.
pub fn si(value: f64, unit: &str) -> String {
    if value == 0.0 || !value.is_finite() {
        return format!("{value} {unit}");
    }
    const PREFIX: [(f64, &str); 9] = [
        (1e9, "G"),
        (1e6, "M"),
        (1e3, "k"),
        (1.0, ""),
        (1e-3, "m"),
        (1e-6, "µ"),
        (1e-9, "n"),
        (1e-12, "p"),
        (1e-15, "f"),
    ];
    let a = value.abs();
    let (scale, p) = PREFIX
        .iter()
        .copied()
        .find(|(s, _)| a >= *s * 0.9995)
        .unwrap_or((1e-15, "f"));
    format!("{:.3} {p}{unit}", value / scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn si_prefixes() {
        assert_eq!(si(3.2e-6, "m"), "3.200 µm");
        assert_eq!(si(0.0025, "s"), "2.500 ms");
        assert_eq!(si(0.071, "m"), "71.000 mm");
        assert_eq!(si(1.0, "m"), "1.000 m");
    }
}
