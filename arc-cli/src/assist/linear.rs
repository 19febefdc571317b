//! The sampled closed loop linearised over one sample: the honest check's map.
//!
//! **The loop.** Between samples `t_k` and `t_(k+1) = t_k + T_s` the plant of
//! the class (observer form with the nominal θ, see `arc_sim::ClassPlant`)
//! runs with `u_k` held; the controller's filters advance exactly
//! (`arc_core::filter::Zoh`) with `y_k`, `u_k` and `q(y_k, t_k)` held; θ̂ is
//! held (adaptation is slow next to one sample, and the check asks whether the
//! loop *with the current estimate* is stable). With the stacked state
//! `X = [x (n), η (n), λ (n), ψ_1 … ψ_p (n each)]`, `y = x_1`:
//!
//! ```text
//! x⁺ = Φ_p x + Γ_p u,       Φ_p = e^(A_p T_s),  Γ_p = ∫_0^T_s e^(A_p s) ds b̄
//! η⁺ = Φ η + Γ_en y,        λ⁺ = Φ λ + Γ_en u,    ψ_j⁺ = Φ ψ_j + Γ_d q_j(y, t)
//! u  = α_ρ(t, y, η, λ, ψ, θ̂, y_r…y_r^(ρ)) − v_m,ρ+1
//! ```
//!
//! where `A_p` is the plant's companion matrix (first column `θ_0 … θ_(n−1)`,
//! ones on the super-diagonal) plus `d (Σ_j c_j ∂q_j/∂y) e_1ᵀ`, the
//! disturbance's own dependence on `y`, and `b̄ = [0_(ρ−1); b_m … b_0]`. The
//! one-sample map's Jacobian is
//!
//! ```text
//!        ⎡ Φ_p + Γ_p u_y e_1ᵀ   Γ_p u_η       Γ_p u_λ          Γ_p u_ψ ⎤
//! J  =   ⎢ Γ_en e_1ᵀ            Φ             0                0       ⎥
//!        ⎢ Γ_en u_y e_1ᵀ        Γ_en u_η      Φ + Γ_en u_λ     Γ_en u_ψ⎥
//!        ⎣ Γ_d q_y e_1ᵀ         0             0                I_p ⊗ Φ ⎦
//! ```
//!
//! with `u_y = ∂u/∂y` etc. as row vectors. Under the ramp hold of `y`
//! (`output_hold = "ramp"`, `arc_core::OutputHold`) the state gains `y_(k−1)`
//! last, and η is the stored `η⁻`: the law reads `η = η⁻ + Γ_r (y − y_(k−1))`,
//! then `η⁻⁺ = Φ η + Γ_en y` and `y_(k−1)⁺ = y`. So `u`'s row becomes
//! `[u_y + u_η Γ_r, u_η, u_λ, u_ψ, −u_η Γ_r]`, the η rows gain `Φ Γ_r` in
//! the `y` column and `−Φ Γ_r` in the last, whose own row is `e_1ᵀ`.
//!
//! At a state where the law asks for
//! more than the actuator limit the map is still the one *with* the law's
//! feedback: a loop that is unstable there lives in a limit cycle at the
//! limit, while a stable one only waits for the demand to come back inside it.
//! The loop is locally stable at a
//! state when every eigenvalue `μ` of `J` lies inside the unit circle; each
//! maps to a continuous-time equivalent `s = ln μ / T_s` (rate `−Re s`,
//! frequency `|Im s|`), which is how modes are reported.
//!
//! **The derivatives** `∂u/∂(y, η, λ, ψ)` and `∂q/∂y` are exact: the law as
//! traced by `arc_graph::trace::trace_law_with` (runtime gains, so one trace
//! serves every gain set of a structure) evaluated on forward-mode duals with
//! one direction per state entry ([`super::tape::eval_on`]). No second
//! controller: the traced program is the law the runtime executes.

use arc_core::filter::expm::{expm, Mat as AugMat, MAX_AUG};
use arc_core::filter::{OutputHold, Zoh};
use arc_core::limits::{MAX_N, MAX_P, MAX_PSI, MAX_RHO};
use arc_core::stage::StageInput;
use arc_core::{Design, Dual};
use arc_graph::trace::{trace_law_with, GainLayout, Layout, TuningInputs};
use arc_graph::{Program, ProgramBasis};
use faer::Mat;

use super::tape::eval_on;
use arc_codegen::spec::BasisExprs;

/// Dual directions: `y`, η (n), λ (n), ψ (p·n) at the largest capacities.
pub const DIRS: usize = 1 + 2 * MAX_N + MAX_PSI;

/// The law and its state derivatives at one state.
#[derive(Clone, Copy, Debug)]
pub struct LawJet {
    /// The control the law asks for (before any limit).
    pub u: f64,
    /// `∂u/∂y`, `∂u/∂η_i`, `∂u/∂λ_i`, `∂u/∂ψ_k` in the order of [`DIRS`].
    pub du: [f64; DIRS],
    /// `α_1 … α_ρ`.
    pub alpha: [f64; MAX_RHO],
    /// `z_1 … z_ρ`.
    pub z: [f64; MAX_RHO],
    /// `∂z_i/∂(y, η, λ, ψ)`, in the order of [`DIRS`].
    pub dz: [[f64; DIRS]; MAX_RHO],
    /// `q(y, t)`.
    pub q: [f64; MAX_P],
    /// `∂q/∂y`.
    pub dq_dy: [f64; MAX_P],
}

/// One eigenvalue of the one-sample map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// `|μ|`.
    pub modulus: f64,
    /// `μ` (real, imaginary).
    pub mu: (f64, f64),
    /// The continuous-time equivalent `s = ln μ / T_s` (1/s).
    pub s: (f64, f64),
}

impl Mode {
    /// The damping ratio `ζ = −Re s / |s|` (1 for a real, positive `μ`).
    pub fn zeta(&self) -> f64 {
        let (re, im) = self.s;
        if im == 0.0 {
            1.0
        } else {
            -re / re.hypot(im)
        }
    }
}

/// The spectrum of the one-sample map at one state.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    /// The mode of largest modulus (the spectral radius is its modulus).
    pub dominant: Mode,
    /// The least damped oscillating mode (smallest ζ), if any oscillates.
    pub weakest: Option<Mode>,
    /// The spectral radius.
    pub radius: f64,
    /// Whether the law asked for more than the actuator limit there.
    pub saturated: bool,
}

/// The sampled closed loop of one design structure (orders, D(s), basis,
/// observer, known parameters) at one sample time, ready to be linearised for
/// any gain set of that structure.
#[derive(Clone, Debug)]
pub struct LoopModel {
    program: Program,
    layout: Layout,
    gains: Vec<f64>,
    gain_layout: GainLayout,
    zoh: Zoh,
    design: Design,
    u_max: Option<f64>,
    hold: OutputHold,
}

impl LoopModel {
    /// Trace `design`'s law (gains as inputs) and discretise its filters at
    /// `sample_time`.
    pub fn new(
        design: &Design,
        basis: &BasisExprs,
        sample_time: f64,
        u_max: Option<f64>,
    ) -> Result<Self, String> {
        let pb = ProgramBasis::trace(basis)?;
        let traced = trace_law_with(design, &pb, TuningInputs::Runtime)?;
        let gain_layout = traced
            .gains
            .ok_or("the law was traced without runtime gains")?;
        let zoh = Zoh::new(design, sample_time).map_err(|e| e.to_string())?;
        Ok(Self {
            gains: gain_layout.flatten(&design.gains()),
            program: traced.law,
            layout: traced.layout,
            gain_layout,
            zoh,
            design: *design,
            u_max,
            hold: OutputHold::Step,
        })
    }

    /// The same loop with the filters fed `y` under `hold` (module docs).
    pub fn with_output_hold(mut self, hold: OutputHold) -> Self {
        self.hold = hold;
        self
    }

    /// The dimension of the one-sample map: `x, η, λ` (n each), the ψ_j (n
    /// each), and `y_(k−1)` under the ramp hold.
    fn states(&self) -> usize {
        let d = &self.design;
        3 * d.n() + d.p() * d.n() + usize::from(self.hold == OutputHold::Ramp)
    }

    /// The same structure with `design`'s gains (it must share the structure
    /// the model was traced for: same orders, D(s), p, observer and known set).
    pub fn with_gains(&self, design: &Design) -> Self {
        let mut m = self.clone();
        m.gains = self.gain_layout.flatten(&design.gains());
        m.design = *design;
        m
    }

    /// The number of gain inputs after the state inputs.
    pub fn gain_count(&self) -> usize {
        self.gains.len()
    }

    /// The design whose gains are in use.
    pub fn design(&self) -> &Design {
        &self.design
    }

    /// The sample time (s).
    pub fn sample_time(&self) -> f64 {
        self.zoh.sample_time()
    }

    /// The filter discretisation.
    pub fn zoh(&self) -> &Zoh {
        &self.zoh
    }

    /// The flat input vector of the traced law at `x` on `f64`.
    pub fn inputs(&self, x: &StageInput<f64>) -> Vec<f64> {
        let l = &self.layout;
        let mut v = Vec::with_capacity(self.program.inputs);
        v.push(x.t);
        v.push(x.y);
        v.extend_from_slice(&x.eta[..l.n]);
        v.extend_from_slice(&x.lambda[..l.n]);
        v.extend_from_slice(&x.psi[..l.n * l.p]);
        v.extend_from_slice(&x.theta[..l.dim]);
        v.extend_from_slice(&x.yr[..=l.rho]);
        v.extend_from_slice(&self.gains);
        v
    }

    /// The traced law on `f64` at the flat inputs `input` (see [`LoopModel::inputs`]): `u`.
    pub fn u_at(&self, input: &[f64]) -> Result<f64, String> {
        Ok(eval_on::<f64>(&self.program, input)?[0])
    }

    /// The law and its state derivatives at `x`.
    pub fn jet(&self, x: &StageInput<f64>) -> Result<LawJet, String> {
        let l = self.layout;
        // As few dual directions as the state needs (y, η, λ, ψ).
        match 1 + 2 * l.n + l.p * l.n {
            0..=9 => self.jet_k::<9>(x),
            10..=17 => self.jet_k::<17>(x),
            18..=25 => self.jet_k::<25>(x),
            _ => self.jet_k::<DIRS>(x),
        }
    }

    fn jet_k<const K: usize>(&self, x: &StageInput<f64>) -> Result<LawJet, String> {
        let l = self.layout;
        let (n, p, rho) = (l.n, l.p, l.rho);
        let flat = self.inputs(x);
        let mut input: Vec<Dual<f64, K>> = flat.iter().map(|&v| Dual::constant(v)).collect();
        // Seeds: y is direction 0, then η, λ, ψ in their input order.
        for (dir, slot) in (1..2 + 2 * n + p * n).enumerate() {
            input[slot].eps[dir] = 1.0;
        }
        let out = eval_on(&self.program, &input)?;
        let mut du = [0.0; DIRS];
        du[..K].copy_from_slice(&out[0].eps);
        let mut jet = LawJet {
            u: out[0].re,
            du,
            alpha: [0.0; MAX_RHO],
            z: [0.0; MAX_RHO],
            dz: [[0.0; DIRS]; MAX_RHO],
            q: [0.0; MAX_P],
            dq_dy: [0.0; MAX_P],
        };
        for i in 0..rho {
            jet.z[i] = out[1 + i].re;
            jet.dz[i][..K].copy_from_slice(&out[1 + i].eps);
            jet.alpha[i] = out[1 + rho + i].re;
        }
        for j in 0..p {
            let q = &out[l.q_out() + j];
            jet.q[j] = q.re;
            jet.dq_dy[j] = q.eps[0];
        }
        Ok(jet)
    }

    /// Whether `u` is beyond the actuator limit.
    pub fn saturates(&self, u: f64) -> bool {
        self.u_max.is_some_and(|m| u.abs() > m)
    }

    /// The one-sample Jacobian `J` (row-major, `N × N`, `N = 3n + p n`, one
    /// more under the ramp hold) at a
    /// state where the law gave `jet`, for the plant with parameters `theta`
    /// (with the law's feedback, saturated or not: see the module docs).
    pub fn jacobian(&self, jet: &LawJet, theta: &[f64]) -> Vec<f64> {
        let d = &self.design;
        let (n, m, p) = (d.n(), d.m(), d.p());
        let big = self.states();
        let mut j = vec![0.0; big * big];
        let mut row_u = vec![0.0; big];
        row_u[0] = jet.du[0];
        for i in 0..n {
            row_u[n + i] = jet.du[1 + i];
            row_u[2 * n + i] = jet.du[1 + n + i];
        }
        for k in 0..p * n {
            row_u[3 * n + k] = jet.du[1 + 2 * n + k];
        }
        let ramp = self.hold == OutputHold::Ramp;
        // Φ Γ_r, and the law's sensitivity to the ramp term u_η Γ_r.
        let mut phi_ramp = [0.0; MAX_N];
        if ramp {
            let gr = self.zoh.gamma_ramp();
            let u_ramp: f64 = (0..n).map(|i| jet.du[1 + i] * gr[i]).sum();
            row_u[0] += u_ramp;
            row_u[big - 1] = -u_ramp;
            for (r, v) in phi_ramp.iter_mut().enumerate().take(n) {
                *v = (0..n).map(|c| self.zoh.phi_row(r)[c] * gr[c]).sum();
            }
        }
        // Plant: companion column θ_0..θ_(n−1) plus d·σ, σ = Σ c_j ∂q_j/∂y.
        let dv = d.d_vector();
        let sigma: f64 = (0..p).map(|k| theta[n + m + 1 + k] * jet.dq_dy[k]).sum();
        let col: Vec<f64> = (0..n).map(|i| theta[i] + dv[i] * sigma).collect();
        let rho = n - m;
        let mut b = vec![0.0; n];
        b[rho - 1..n].copy_from_slice(&theta[n..=n + m]);
        let (phi_p, gamma_p) = plant_zoh(&col, &b, self.sample_time());
        let z = &self.zoh;
        let (gen, gd) = (z.gamma_en(), z.gamma_d());
        let mut set = |r: usize, c: usize, v: f64| j[r * big + c] += v;
        for r in 0..n {
            for c in 0..n {
                set(r, c, phi_p[r][c]);
                let phi = z.phi_row(r)[c];
                set(n + r, n + c, phi);
                set(2 * n + r, 2 * n + c, phi);
                for k in 0..p {
                    set(3 * n + k * n + r, 3 * n + k * n + c, phi);
                }
            }
            set(n + r, 0, gen[r]);
            for k in 0..p {
                set(3 * n + k * n + r, 0, gd[r] * jet.dq_dy[k]);
            }
            for (c, &uc) in row_u.iter().enumerate() {
                set(r, c, gamma_p[r] * uc);
                set(2 * n + r, c, gen[r] * uc);
            }
        }
        if ramp {
            let last = big - 1;
            for (r, &g) in phi_ramp.iter().enumerate().take(n) {
                set(n + r, 0, g);
                set(n + r, last, -g);
            }
            set(last, 0, 1.0);
        }
        j
    }

    /// The spectrum of `J` at a state where the law gave `jet`, for the plant
    /// with parameters `theta`.
    pub fn spectrum_at(&self, jet: &LawJet, theta: &[f64]) -> Result<Spectrum, String> {
        if !jet.u.is_finite() || jet.du.iter().any(|v| !v.is_finite()) {
            return Err("the law or its derivatives are not finite at this state".into());
        }
        let big = self.states();
        let spec = spectrum_of(&self.jacobian(jet, theta), big, self.sample_time())?;
        Ok(Spectrum {
            saturated: self.saturates(jet.u),
            ..spec
        })
    }

    /// The same loop sampled at `f` times the sample time (the check's
    /// sample-time margin): filters and plant discretised at `f T_s`.
    pub fn with_sample_time_scaled(&self, f: f64) -> Result<Self, String> {
        let mut m = self.clone();
        m.zoh = Zoh::new(&self.design, f * self.sample_time()).map_err(|e| e.to_string())?;
        Ok(m)
    }
}

/// The dominant eigenvalue of the `big × big` row-major matrix `j`.
pub fn spectrum_of(j: &[f64], big: usize, ts: f64) -> Result<Spectrum, String> {
    if j.iter().any(|v| !v.is_finite()) {
        return Err("the one-sample map is not finite".into());
    }
    let mut balanced = j.to_vec();
    balance(&mut balanced, big);
    let m = Mat::<f64>::from_fn(big, big, |r, c| balanced[r * big + c]);
    let ev = m
        .eigenvalues()
        .map_err(|e| format!("eigenvalues of the one-sample map: {e:?}"))?;
    let modes: Vec<Mode> = ev
        .iter()
        .map(|c| {
            let modulus = c.re.hypot(c.im);
            Mode {
                modulus,
                mu: (c.re, c.im),
                s: (modulus.ln() / ts, c.im.atan2(c.re).abs() / ts),
            }
        })
        .collect();
    let dominant = *modes
        .iter()
        .max_by(|a, b| a.modulus.total_cmp(&b.modulus))
        .ok_or("empty one-sample map")?;
    let weakest = modes
        .iter()
        .filter(|m| m.s.1 > 0.0)
        .min_by(|a, b| a.zeta().total_cmp(&b.zeta()))
        .copied();
    Ok(Spectrum {
        radius: dominant.modulus,
        dominant,
        weakest,
        saturated: false,
    })
}

/// Balance the `n × n` row-major matrix `a` in place by a diagonal
/// similarity `D⁻¹ a D` with powers of two (Parlett & Reinsch's sweep, as
/// LAPACK's `gebal` without permutations): row and column `i` are scaled
/// until their off-diagonal 1-norms are within a factor 2 of each other.
///
/// The eigenvalues are unchanged (and no rounding is introduced: the scale
/// factors are powers of two), but their computed values are no longer
/// swamped by the spread of the loop's entries. That spread is large: with
/// observer poles at `−ω` the filter states scale as `ω^(−i)` and the law's
/// derivatives with respect to them as `ω^i`, so at `ω = 1000` and `n = 3`
/// the one-sample map has entries from 1e-13 to 1e13, and an unbalanced
/// eigenvalue solver reports radii of order 4 for a loop that is stable.
pub fn balance(a: &mut [f64], n: usize) {
    const RADIX: f64 = 2.0;
    // Each sweep changes every scale by at least a factor 2 or stops; the
    // cap only guards against a pathological input cycling.
    for _sweep in 0..200 {
        let mut converged = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0_f64, 0.0_f64);
            for k in 0..n {
                if k != i {
                    c += a[k * n + i].abs();
                    r += a[i * n + k].abs();
                }
            }
            if c == 0.0 || r == 0.0 || !(c + r).is_finite() {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut cc = c;
            let mut rr = r;
            while cc < rr / RADIX && f < 1e300 {
                f *= RADIX;
                cc *= RADIX;
                rr /= RADIX;
            }
            while cc > rr * RADIX && f > 1e-300 {
                f /= RADIX;
                cc /= RADIX;
                rr *= RADIX;
            }
            if cc + rr < 0.95 * s {
                converged = false;
                // Column i × f, row i ÷ f: D⁻¹ a D with D_ii = f.
                for k in 0..n {
                    a[k * n + i] *= f;
                    a[i * n + k] /= f;
                }
            }
        }
        if converged {
            break;
        }
    }
}

/// Exact ZOH of `ẋ = A x + b u`, `A` the companion matrix with first column
/// `col` and ones on the super-diagonal: `(Φ_p, Γ_p)`.
///
/// Computed as one exponential of `[[A, b], [0, 0]] T_s` in balanced
/// coordinates `D⁻¹ A D`, `D = diag(ω^i)`, `ω = max_i |col_i|^(1/(i+1))`, so
/// that a stiff plant's companion form loses no digits (as the filters' ZOH does).
pub fn plant_zoh(col: &[f64], b: &[f64], h: f64) -> ([[f64; MAX_N]; MAX_N], [f64; MAX_N]) {
    let n = col.len();
    let omega = col
        .iter()
        .enumerate()
        .map(|(i, c)| c.abs().powf(1.0 / (i + 1) as f64))
        .fold(0.0, f64::max);
    let omega = if omega.is_finite() && omega > 0.0 {
        omega
    } else {
        1.0
    };
    let pw = |e: i32| omega.powi(e);
    let mut aug: AugMat = [[0.0; MAX_AUG]; MAX_AUG];
    for i in 0..n {
        aug[i][0] += col[i] * pw(-(i as i32));
        if i + 1 < n {
            aug[i][i + 1] += omega;
        }
        aug[i][n] = b[i] * pw(-(i as i32));
    }
    let e = expm(&aug, h, n + 1);
    let mut phi = [[0.0; MAX_N]; MAX_N];
    let mut gamma = [0.0; MAX_N];
    for i in 0..n {
        for j in 0..n {
            phi[i][j] = e[i][j] * pw(i as i32 - j as i32);
        }
        gamma[i] = e[i][n] * pw(i as i32);
    }
    (phi, gamma)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plant_zoh_matches_closed_forms() {
        // ẋ1 = −a x1 + x2, ẋ2 = b u (closed form by hand):
        // Φ = [[e^(−aT), (1 − e^(−aT))/a], [0, 1]],
        // Γ = b [(T − (1 − e^(−aT))/a)/a, T].
        for (a, t) in [(3.0, 1e-3), (1e4, 1e-4), (0.0, 0.5)] {
            let b = 2.5;
            let (phi, gamma) = plant_zoh(&[-a, 0.0], &[0.0, b], t);
            let e = (-a * t).exp();
            let f = if a == 0.0 { t } else { (1.0 - e) / a };
            let g = if a == 0.0 { t * t / 2.0 } else { (t - f) / a };
            let want_phi = [[e, f], [0.0, 1.0]];
            let want_gamma = [b * g, b * t];
            for i in 0..2 {
                for j in 0..2 {
                    let w: f64 = want_phi[i][j];
                    assert!(
                        (phi[i][j] - w).abs() <= 1e-12 * w.abs().max(1e-3),
                        "a = {a}: Φ[{i}][{j}]"
                    );
                }
                let w: f64 = want_gamma[i];
                assert!(
                    (gamma[i] - w).abs() <= 1e-11 * w.abs(),
                    "a = {a}: Γ[{i}] {} vs {w}",
                    gamma[i]
                );
            }
        }
    }

    /// A stable matrix hidden behind a diagonal similarity with a spread of
    /// 10¹³ (the spread of a loop with observer poles at −1000): the radius
    /// must be the hidden matrix's, computed independently as the roots of
    /// its characteristic polynomial (a 3 × 3 companion with known roots).
    #[test]
    fn a_badly_scaled_stable_map_is_judged_by_its_true_radius() {
        // Roots 0.9, −0.95 and 0.5: (μ − 0.9)(μ + 0.95)(μ − 0.5).
        let (r1, r2, r3) = (0.9_f64, -0.95_f64, 0.5_f64);
        let c2 = -(r1 + r2 + r3);
        let c1 = r1 * r2 + r1 * r3 + r2 * r3;
        let c0 = -r1 * r2 * r3;
        // Companion (last row −c0, −c1, −c2), plus a weak coupling block.
        let a = [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-c0, -c1, -c2]];
        let scale = [1.0, 1e-7, 1e-13];
        let mut j = vec![0.0; 9];
        for r in 0..3 {
            for c in 0..3 {
                // D A D⁻¹: entry (r, c) × d_r / d_c.
                j[r * 3 + c] = a[r][c] * scale[r] / scale[c];
            }
        }
        let s = spectrum_of(&j, 3, 1e-4).unwrap();
        assert!(
            (s.radius - 0.95).abs() < 1e-9,
            "radius {} (want 0.95)",
            s.radius
        );
    }

    #[test]
    fn balancing_equalises_row_and_column_norms_and_keeps_the_trace() {
        let n = 3;
        let mut a = vec![1.0, 1e8, 0.0, 1e-8, 2.0, 1e6, 3.0, 1e-6, -4.0];
        let trace: f64 = (0..n).map(|i| a[i * n + i]).sum();
        balance(&mut a, n);
        let trace_after: f64 = (0..n).map(|i| a[i * n + i]).sum();
        assert_eq!(trace, trace_after);
        for i in 0..n {
            let c: f64 = (0..n).filter(|&k| k != i).map(|k| a[k * n + i].abs()).sum();
            let r: f64 = (0..n).filter(|&k| k != i).map(|k| a[i * n + k].abs()).sum();
            assert!(c / r < 4.0 && r / c < 4.0, "row {i}: c = {c}, r = {r}");
        }
    }

    #[test]
    fn spectrum_of_a_scaled_rotation_and_of_an_alternation() {
        // r·R(θ): eigenvalues r e^(±iθ), so s = (ln r, θ)/T.
        let (r, th, ts) = (0.9_f64, 0.3_f64, 1e-3);
        let j = [r * th.cos(), -r * th.sin(), r * th.sin(), r * th.cos()];
        let s = spectrum_of(&j, 2, ts).unwrap();
        assert!((s.radius - r).abs() < 1e-14);
        assert!((s.dominant.s.0 - r.ln() / ts).abs() < 1e-9);
        assert!((s.dominant.s.1 - th / ts).abs() < 1e-9);
        let w = s.weakest.unwrap();
        let zeta = -r.ln() / r.ln().hypot(th);
        assert!((w.zeta() - zeta).abs() < 1e-12);
        // μ = −1.5: a growing alternation at the Nyquist frequency π/T.
        let s = spectrum_of(&[-1.5], 1, ts).unwrap();
        assert_eq!(s.dominant.mu, (-1.5, 0.0));
        assert!((s.dominant.s.1 - std::f64::consts::PI / ts).abs() < 1e-9);
        assert!(s.dominant.s.0 > 0.0);
    }
}
