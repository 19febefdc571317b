//! The operating envelope the check covers, and the states of perfect
//! tracking along it.
//!
//! **What the user states.** The reference of `arc sim` (a faded sine of a
//! given amplitude and frequency, or back-and-forth moves) and, in addition, a
//! step: a `C^ρ` smoothstep move of `size` in `rise` seconds from rest
//! ([`arc_sim::reference::SmoothMove`]), then a dwell. The actuator
//! limit is the spec's `u_max`.
//!
//! **Perfect tracking.** For each reference the check needs the states the
//! controller passes through when the loop does its job, *before* (and
//! whether or not) the closed loop can be run: `y = y_r` and `z_1 = … = z_ρ =
//! 0` with a fixed estimate θ̂. η and ψ are then the filters driven by `y_r`
//! (they see only `y`); λ must put every `z_i` at 0. At `z = 0` every gain
//! term of the law vanishes (`z_1 = 0`, and `ẏ_c − ẏ_r = b̂_m z_2 = 0` kills
//! the gains inside `α̇_(i−1)c`), so these states — and the input there, the
//! feedforward that keeps the model with that θ̂ on `y_r` — are the same for
//! every gain set, which is what lets the synthesis use them for every
//! candidate. They are computed in two stages: the filters run with `y = y_r`
//! and λ driven by a *safe* law (the fixed rate `g_i = 0.1/T_s`, robust and
//! tuning terms switched off by huge ε and tiny `C_θ`, `Γ = 0`), which brings λ
//! near the tracking manifold; then each recorded λ is moved onto it by
//! Newton's method on `z_2(λ) = … = z_ρ(λ) = 0` (minimum-norm steps, exact
//! derivatives of the traced law), [`on_tracking_manifold`]. It is done
//! twice when they differ: with θ̂ = θ_init (the loop as it starts) and with
//! θ̂ = the nominal θ (the loop once adapted).

use arc_core::stage::StageInput;
use arc_core::{Controller, Design};
use arc_sim::reference::{Reference, SmoothMove};
use faer::linalg::solvers::Solve;
use faer::Mat;

use super::linear::LoopModel;

use super::gains::{design_with_steps, OwnedStep};
use crate::sim_cmd::{build_reference, ReferenceChoice};
use arc_codegen::spec::Spec;

/// A step of the envelope: a smoothstep move of `size` in `rise` seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepMove {
    /// Height (output unit).
    pub size: f64,
    /// Rise time (s).
    pub rise: f64,
}

/// The envelope the user states.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvelopeSpec {
    /// The main reference and its duration (s).
    pub reference: ReferenceChoice,
    /// Duration of each run (s).
    pub duration: f64,
    /// An optional step.
    pub step: Option<StepMove>,
}

/// One reference of the envelope.
pub struct EnvelopeRun {
    /// A short name (`sine`, `p2p`, `step`).
    pub name: String,
    /// The reference.
    /// (shared: the class plant's basis may read it too).
    pub reference: std::sync::Arc<dyn Reference>,
    /// Duration (s).
    pub duration: f64,
}

impl EnvelopeSpec {
    /// The references of the envelope, for a plant of relative degree `rho`.
    pub fn runs(&self, rho: usize) -> Result<Vec<EnvelopeRun>, String> {
        let name = match self.reference {
            ReferenceChoice::Sine { .. } => "sine",
            ReferenceChoice::PointToPoint { .. } => "p2p",
        };
        let mut runs = vec![EnvelopeRun {
            name: name.into(),
            reference: build_reference(&self.reference, rho)
                .map_err(|e| e.to_string())?
                .into(),
            duration: self.duration,
        }];
        if let Some(s) = self.step {
            runs.push(EnvelopeRun {
                name: "step".into(),
                reference: std::sync::Arc::new(step_reference(s, rho, self.duration)?),
                duration: self.duration,
            });
        }
        Ok(runs)
    }
}

/// The step of `s` as a `C^ρ` move that rises in `s.rise` seconds and dwells
/// for the rest of a `duration`-long run.
pub fn step_reference(s: StepMove, rho: usize, duration: f64) -> Result<SmoothMove, String> {
    if !(s.size.is_finite() && s.size != 0.0) {
        return Err(format!(
            "--step: {} must be a finite, nonzero height",
            s.size
        ));
    }
    if !(s.rise.is_finite() && s.rise > 0.0) {
        return Err(format!("--step-time: {} must be > 0 s", s.rise));
    }
    let order = rho.max(1);
    // v_max and a_max chosen so that the velocity bound gives exactly `rise`
    // (the acceleration bound is then slack): T_m = |d| σ_1 / v_max.
    let probe =
        SmoothMove::new(0.0, s.size, 1.0, f64::MAX, 0.0, order).map_err(|e| e.to_string())?;
    let sigma1 = probe.move_time() / s.size.abs();
    let v_max = s.size.abs() * sigma1 / s.rise;
    SmoothMove::new(0.0, s.size, v_max, f64::MAX, duration.max(s.rise), order)
        .map_err(|e| e.to_string())
}

/// The gains of the perfect-tracking run (see the module docs).
pub fn safe_design(design: &Design, ts: f64) -> Result<Design, String> {
    let dim = design.dim_theta();
    let steps: Vec<OwnedStep> = (1..=design.rho())
        .map(|i| OwnedStep {
            g: 0.1 / ts,
            eps1: 1e100,
            eps2: 1e100,
            c_phi: vec![0.0; dim],
            c_theta: if i == 1 {
                Vec::new()
            } else {
                vec![1e-100; dim]
            },
        })
        .collect();
    design_with_steps(design, &steps, &vec![0.0; dim])
}

/// The states of the safe run along `run` with the estimate `theta_hat`
/// (clamped to its bounds), every `every`-th sample — near perfect tracking,
/// see [`on_tracking_manifold`] for the last step — and whether (and when)
/// the run stopped early.
pub fn ideal_states(
    spec: &Spec,
    run: &EnvelopeRun,
    ts: f64,
    theta_hat: &[f64],
    every: usize,
) -> Result<(Vec<StageInput<f64>>, Option<String>), String> {
    let d = &spec.design;
    let rho = d.rho();
    let safe = safe_design(d, ts)?;
    let mut ctl = Controller::new(safe, spec.basis.clone(), ts, None)
        .map_err(|e| e.to_string())?
        .with_output_hold(spec.output_hold);
    let theta: Vec<f64> = (0..d.dim_theta())
        .map(|j| theta_hat[j].clamp(d.theta_min()[j], d.theta_max()[j]))
        .collect();
    let (eta, lambda, psi) = (
        ctl.eta().to_vec(),
        ctl.lambda().to_vec(),
        ctl.psi().to_vec(),
    );
    ctl.set_state(&eta, &lambda, &psi, &theta)
        .map_err(|e| e.to_string())?;
    let steps = (run.duration / ts).round() as usize;
    let mut yr = vec![0.0; rho + 1];
    let mut out = Vec::with_capacity(steps / every.max(1) + 1);
    for k in 0..steps {
        let t = k as f64 * ts;
        run.reference.eval(t, &mut yr);
        let x = ctl.stage_input(t, yr[0], &yr).map_err(|e| e.to_string())?;
        match ctl.step(t, yr[0], &yr) {
            Ok(_) => {
                if k % every.max(1) == 0 {
                    out.push(x);
                }
            }
            Err(e) => return Ok((out, Some(format!("at t = {t} s: {e}")))),
        }
    }
    Ok((out, None))
}

/// The largest input that keeps the plant with parameters `theta` exactly on
/// `run`'s reference, over samples `t_k = k T_s`: the plant's inverse, in
/// closed form when `m = 0` and `D(s) = d_0` (then `y = x_1`, the state is
/// the reference's derivatives, and the observer form gives
/// `u = (y_r^(n) − Σ_i θ_i y_r^(n−1−i) − d_0 q(y_r, t)ᵀc)/b_0`). `None` for
/// other structures, whose inverse has dynamics of its own (the zeros of
/// `B(s)`, or derivatives of `q` through `D(s)`), and for a `b_0` that is not
/// positive.
///
/// Unlike the perfect-tracking states of [`ideal_states`], this does not
/// depend on the safe law being stable at `T_s`: when it is not, λ's internal
/// direction (the one the manifold `z_2 = … = z_ρ = 0` leaves free when
/// `n > ρ − 1`) grows along the run and the input there is meaningless — a
/// pneumatic plant at `√(b_m b̂_m) T_s ≈ 1` "needed" 10⁵⁰ V that way.
pub fn ideal_input_max(spec: &Spec, run: &EnvelopeRun, ts: f64, theta: &[f64]) -> Option<f64> {
    let steps = (run.duration / ts).round().max(1.0) as usize;
    let mut yr = vec![0.0; spec.design.rho() + 1];
    let mut max_u: f64 = 0.0;
    for k in 0..=steps {
        let t = k as f64 * ts;
        run.reference.eval(t, &mut yr);
        max_u = max_u.max(ideal_input(spec, theta, t, &yr)?.abs());
    }
    Some(max_u)
}

/// The input that holds the plant with parameters `theta` on the reference
/// at time `t`, `yr = [y_r, ẏ_r, …, y_r^(ρ)]` (see [`ideal_input_max`] for
/// the formula and when it is `None`).
pub fn ideal_input(spec: &Spec, theta: &[f64], t: f64, yr: &[f64]) -> Option<f64> {
    use arc_core::basis::{basis_reference, Basis};
    use arc_core::limits::MAX_P;
    let d = &spec.design;
    let (n, p) = (d.n(), d.p());
    let dv = d.d_vector();
    if d.m() != 0 || dv[..n - 1].iter().any(|&v| v != 0.0) || yr.len() <= n {
        return None;
    }
    let (d0, b0) = (dv[n - 1], theta[n]);
    if b0.is_nan() || b0 <= 0.0 {
        return None;
    }
    let mut q = [0.0; MAX_P];
    spec.basis.eval(yr[0], t, &basis_reference(yr), &mut q[..p]);
    let model: f64 = (0..n).map(|i| theta[i] * yr[n - 1 - i]).sum();
    let disturbance: f64 = (0..p).map(|j| theta[n + 1 + j] * q[j]).sum();
    let u = (yr[n] - model - d0 * disturbance) / b0;
    u.is_finite().then_some(u)
}

/// Newton iterations allowed per state.
pub const NEWTON_STEPS: usize = 12;

/// `x` with λ moved onto the manifold `z_2 = … = z_ρ = 0` (module docs), by
/// minimum-norm Newton steps `Δλ = −Jᵀ (J Jᵀ)⁻¹ z` with `J = ∂(z_2 … z_ρ)/∂λ`
/// from `model`'s traced law; and the largest `|z_i|` left, relative to
/// `1 + max |α_i|`. Errors if the law is not finite there.
pub fn on_tracking_manifold(
    model: &LoopModel,
    x: &StageInput<f64>,
) -> Result<(StageInput<f64>, f64), String> {
    let d = model.design();
    let (n, rho) = (d.n(), d.rho());
    let k = rho - 1;
    let mut x = *x;
    let mut residual = f64::INFINITY;
    for _ in 0..=NEWTON_STEPS {
        let jet = model.jet(&x)?;
        let scale = 1.0 + jet.alpha[..rho].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        residual = jet.z[1..rho].iter().fold(0.0_f64, |a, v| a.max(v.abs())) / scale;
        if !residual.is_finite() {
            return Err("the law is not finite on the way to perfect tracking".into());
        }
        if residual <= 1e-13 || k == 0 {
            break;
        }
        // J: rows z_2..z_ρ, columns λ_1..λ_n (directions 1 + n … 1 + 2n).
        let jm = Mat::<f64>::from_fn(k, n, |r, c| jet.dz[r + 1][1 + n + c]);
        let jjt = Mat::<f64>::from_fn(k, k, |a, b| (0..n).map(|c| jm[(a, c)] * jm[(b, c)]).sum());
        let mut y = Mat::<f64>::from_fn(k, 1, |r, _| jet.z[r + 1]);
        jjt.partial_piv_lu().solve_in_place(y.as_mut());
        for c in 0..n {
            let step: f64 = (0..k).map(|r| jm[(r, c)] * y[(r, 0)]).sum();
            x.lambda[c] -= step;
        }
    }
    Ok((x, residual))
}
