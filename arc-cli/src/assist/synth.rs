//! Gain synthesis: every gain of the spec from one number, the loop bandwidth
//! `ω` (1/s), and a finite search over `ω` judged by the sampled-loop check.
//!
//! **The recipe** (for one `ω` and one profile of [`Shares`]). Each κ_i — the
//! total coefficient of `z_i` in `α_i` — is given the budget `ω_i` (`ω_i = ω`
//! for `i ≥ 2`; `ω_1 = ω b_min / b_nom`, so that the `z_1` loop's rate
//! `b_m κ_1` is `ω` at the nominal `b_m`) and each of its terms a share of it
//! *at its largest over the envelope's states of perfect tracking*
//! ([`super::envelope`]):
//!
//! | term of κ_i | share | set by |
//! |---|---|---|
//! | `g_i` | `s_g` | `g_i = s_g ω_i` |
//! | `h_i/4ε_i1`, `h_i = ‖θ_M‖²‖φ_i‖²` | `s_h` | `ε_i1 = max h_i / (4 s_h ω_i)` |
//! | `(∂α_(i−1)/∂y)²/4ε_i2` (step 1: `1/4ε_12`) | `s_e` | `ε_i2 = max (∂α_(i−1)/∂y)² / (4 s_e ω_i)` |
//! | `‖C_φΓφ_i‖² + ‖(∂α_(i−1)/∂θ̂) C_θi‖²` | `s_c` | Γ, C_φ, C_θ below |
//!
//! Step `i`'s terms depend on the gains of steps `1 … i−1` only, so the steps
//! are set in order. Every quantity is a rate (1/s) measured on the plant's
//! own signals, so the recipe does not depend on the units of `y`, `u` or θ:
//! rescaling the input by `s` (`b → s b`) rescales the maxima and the gains
//! with it. For each adapted parameter `r` (uncertain, Γ_r > 0 in the spec),
//! with `P_r = max |φ_i,r|` and `Q_r = max |∂α_(i−1)/∂θ̂_r|` over steps and
//! envelope, `n_a` adapted parameters, `c = √(ρ(ρ−1)/4)` and the C-budget
//! `b_C = s_c min_i ω_i`:
//!
//! ```text
//! Γ_r = b_C / (2 n_a c P_r Q_r),   C_θi,r = √(b_C / 2 n_a) / Q_r,   C_φk,r = 1.01 c / C_θi,r
//! ```
//!
//! so each of the two terms is `b_C / 2 n_a` per parameter at its maximum, and
//! Theorem 1's condition `C_φk,r² ≥ (ρ/4) Σ_(j=2..ρ) 1/C_θj,r²` holds with 2 %
//! to spare (`(ρ/4)(ρ−1)/C_θ² = c²/C_θ²`). Parameters the spec does not adapt
//! (Γ_r = 0) stay unadapted, with `C_θ` so small that their term vanishes.
//! The ε's are then set once more with these in place.
//!
//! **The search** never oscillates: `ω` runs down the finite grid
//! `ω_k = 2^(−k/2)/T_s`, `k = 0 … GRID` (from `κ T_s = 1`, beyond which no
//! sampled loop holds, to `10⁻³/T_s`). Each candidate is *screened* by the
//! check's states that need no run — the initial state and the envelope — and
//! the first (largest) `ω` that passes with the gain margin is refined by
//! [`BISECTIONS`] bisections in `log ω` towards the failing neighbour above,
//! then *verified* by the full check (closed-loop runs of the envelope's
//! references). A candidate that fails verification is dropped and the scan
//! goes on down the grid. Every step either moves strictly down the finite
//! grid or halves a bracket a fixed number of times, so the search ends after
//! at most `GRID + 1` screens, `BISECTIONS` refinements and `GRID + 1`
//! verifications; a profile's descent also ends once the screens' radius
//! has risen over [`RISES`] grid points in a row, every one failing (past
//! its minimum the radius climbs as ω falls, towards the loop without
//! feedback; a pass further down would need it to turn back below 1, which
//! no design we have run shows). Among passing gains the largest `ω` is kept: the fastest
//! loop the sample time supports with the margin, whose price — the bound
//! (57) from the ε's and `λρ = 2 min g_i` — is printed with it. When no `ω`
//! of a profile verifies (typically at ρ ≥ 4, where the closed-loop runs leave
//! the envelope and the signal-dependent terms compound), the search is
//! repeated with the next of the [`PROFILES`], which leave more of κ_i to
//! `g_i`: at most `len(PROFILES)` times the bound above, still finite. The
//! last profile leaves all of it to `g_i` (robust and adaptation terms
//! negligible, see [`PROFILES`]).

use arc_core::stage::StageInput;
use arc_core::theorem::theorem1_condition;
use arc_core::Design;

use super::gains::{design_with_steps, OwnedStep};
use super::kappa::raw_at;
use super::linear::LoopModel;
use super::verdict::{check, initial_state, CheckPlan, EnvelopeStates, Verdict};
use arc_codegen::spec::Spec;

/// How κ_i's budget is shared between its terms (each at its largest over
/// the envelope): the four shares sum to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shares {
    /// `g_i`.
    pub g: f64,
    /// `h_i/4ε_i1`.
    pub h: f64,
    /// `(∂α_(i−1)/∂y)²/4ε_i2` (step 1: `1/4ε_12`).
    pub e: f64,
    /// The adaptation terms `‖C_φΓφ‖² + ‖(∂α/∂θ̂)C_θ‖²`.
    pub c: f64,
}

/// The share profiles, tried in order: the first gives the state-dependent
/// terms the most room (the tightest bound (57) for the bandwidth); the later
/// ones leave more of κ_i to `g_i`, so that signals larger than the
/// envelope's (transients, adaptation) raise κ_i less — `h_i` grows with the
/// square of the signals, so a share `s_h` keeps κ_i within its budget for
/// signals up to about `√(1/s_h)` times the envelope's. The last is the
/// law's linear part: shares of 10⁻³⁰ make every ε about 10³⁰ times its
/// envelope size and Γ about 10⁻³⁰ — still a design of Theorem 1 (ε > 0,
/// Γ > 0 where the spec adapts), but one whose robust and adaptation terms are
/// negligible. It is reached only when no earlier profile survives the
/// closed-loop runs (at ρ = 5 on every plant tried), and the report and the
/// written spec say so.
pub const PROFILES: [Shares; 4] = [
    Shares {
        g: 0.5,
        h: 0.25,
        e: 0.1,
        c: 0.15,
    },
    Shares {
        g: 0.75,
        h: 0.08,
        e: 0.04,
        c: 0.13,
    },
    Shares {
        g: 0.9,
        h: 0.02,
        e: 0.01,
        c: 0.07,
    },
    Shares {
        g: 1.0,
        h: 1e-30,
        e: 1e-30,
        c: 1e-30,
    },
];
/// Grid points below `ω_0 = 1/T_s` (ratio √2: down to about `10⁻³/T_s`).
pub const GRID: usize = 20;
/// Bisections in `log ω` refining the first passing grid point.
pub const BISECTIONS: usize = 3;
/// A profile's descent ends after this many grid points in a row whose screen
/// failed with a score (the larger of the nominal and the margin radius)
/// above 1 and above the previous point's: past its minimum the radius climbs
/// as ω falls, towards the loop with vanishing gains (on the ρ = 5 belt drive
/// of a user's trial to about 1.3, with θ̂ = θ_init and with θ̂ = θ_true
/// alike), so the rest of the grid would only confirm the failure — at
/// ρ = 5 at some seconds a screen.
pub const RISES: usize = 4;

/// One candidate the search looked at.
#[derive(Clone, Debug, PartialEq)]
pub struct Screened {
    /// Its bandwidth (1/s).
    pub omega: f64,
    /// Its share profile (index into [`PROFILES`]).
    pub profile: usize,
    /// The largest spectral radius at the nominal plant (∞ if not computable).
    pub radius: f64,
    /// The largest radius with the plant's gain × and ÷ the margin.
    pub radius_margin: f64,
    /// What happened: `screen` or `verify`, and the outcome.
    pub outcome: String,
}

/// The synthesised gains and how they were found.
#[derive(Clone, Debug)]
pub struct Synthesis {
    /// The chosen bandwidth (1/s).
    pub omega: f64,
    /// The chosen share profile (index into [`PROFILES`]).
    pub profile: usize,
    /// The design with the synthesised gains.
    pub design: Design,
    /// Its steps.
    pub steps: Vec<OwnedStep>,
    /// Its Γ.
    pub gamma: Vec<f64>,
    /// The full check of the chosen gains.
    pub verdict: Verdict,
    /// Every candidate, in the order looked at.
    pub log: Vec<Screened>,
    /// Whether the chosen gains pass the full check and Theorem 1's condition.
    pub passes: bool,
}

/// The gains of the recipe for `omega` (see the module docs), from the
/// perfect-tracking states `env`.
pub fn recipe(
    spec: &Spec,
    shares: &Shares,
    omega: f64,
    env: &[StageInput<f64>],
    b_nom: f64,
) -> Result<(Design, Vec<OwnedStep>, Vec<f64>), String> {
    let d0 = &spec.design;
    let (rho, dim) = (d0.rho(), d0.dim_theta());
    let unc = d0.uncertain().to_vec();
    let theta_m_sq = d0.theta_m_sq();
    let budget = |i: usize| {
        if i == 1 {
            omega * d0.b_min() / b_nom
        } else {
            omega
        }
    };
    let placeholder = |i: usize| OwnedStep {
        g: shares.g * budget(i),
        eps1: 1e100,
        eps2: 1e100,
        c_phi: vec![0.0; dim],
        c_theta: if i == 1 {
            Vec::new()
        } else {
            (0..dim)
                .map(|r| if unc.contains(&r) { 1e-100 } else { 0.0 })
                .collect()
        },
    };
    let mut steps: Vec<OwnedStep> = (1..=rho).map(placeholder).collect();
    let mut gamma = vec![0.0; dim];
    let mut p_max = vec![0.0_f64; dim];
    let mut q_max = vec![0.0_f64; dim];
    // Pass 1 (no adaptation terms) measures P_r, Q_r; pass 2 sets the ε's
    // with the adaptation terms in place.
    for pass in 0..2 {
        for i in 1..=rho {
            let design = design_with_steps(d0, &steps, &gamma)?;
            let raws: Vec<_> = env
                .iter()
                .map(|x| raw_at(&design, &spec.basis, i, x))
                .collect();
            let h = raws
                .iter()
                .map(|r| theta_m_sq * unc.iter().map(|&j| r.phi[j] * r.phi[j]).sum::<f64>())
                .fold(0.0, f64::max);
            let e = raws.iter().map(|r| r.d_y * r.d_y).fold(0.0, f64::max);
            if pass == 0 {
                for r in &raws {
                    for &j in &unc {
                        p_max[j] = p_max[j].max(r.phi[j].abs());
                        if i > 1 {
                            q_max[j] = q_max[j].max(r.d_theta[j].abs());
                        }
                    }
                }
            }
            let w = budget(i);
            let st = &mut steps[i - 1];
            st.eps1 = finite_or(h, 1.0) / (4.0 * shares.h * w);
            st.eps2 = if i == 1 {
                1.0 / (4.0 * shares.e * w)
            } else {
                finite_or(e, 1.0) / (4.0 * shares.e * w)
            };
        }
        if pass == 0 {
            let b_c = shares.c * omega.min(budget(1));
            set_adaptation(d0, &mut steps, &mut gamma, &p_max, &q_max, omega, b_c);
        }
    }
    // Four significant digits: what is written is what is checked.
    for st in &mut steps {
        st.g = round4(st.g);
        st.eps1 = round4(st.eps1);
        st.eps2 = round4(st.eps2);
        st.c_phi.iter_mut().for_each(|c| *c = round4(*c));
        st.c_theta.iter_mut().for_each(|c| *c = round4(*c));
    }
    gamma.iter_mut().for_each(|g| *g = round4(*g));
    let design = design_with_steps(d0, &steps, &gamma)?;
    Ok((design, steps, gamma))
}

/// `v` rounded to four significant digits (as its `{:.3e}` text reads back).
fn round4(v: f64) -> f64 {
    format!("{v:.3e}").parse().unwrap_or(v)
}

/// `v` when it is positive and finite, else `fallback`.
fn finite_or(v: f64, fallback: f64) -> f64 {
    if v.is_finite() && v > 0.0 {
        v
    } else {
        fallback
    }
}

/// Γ, C_φ and C_θ from the envelope maxima (module docs).
fn set_adaptation(
    d0: &Design,
    steps: &mut [OwnedStep],
    gamma: &mut [f64],
    p_max: &[f64],
    q_max: &[f64],
    omega: f64,
    b_c: f64,
) {
    let rho = d0.rho() as f64;
    let c = (rho * (rho - 1.0) / 4.0).sqrt();
    let adapted: Vec<usize> = d0
        .uncertain()
        .iter()
        .copied()
        .filter(|&r| d0.gamma()[r] > 0.0 && p_max[r] * q_max[r] > 0.0)
        .filter(|&r| (p_max[r] * q_max[r]).is_finite())
        .collect();
    let n_a = adapted.len().max(1) as f64;
    for &r in d0.uncertain() {
        if adapted.contains(&r) {
            gamma[r] = b_c / (2.0 * n_a * c * p_max[r] * q_max[r]);
            let c_theta = (b_c / (2.0 * n_a)).sqrt() / q_max[r];
            for (k, st) in steps.iter_mut().enumerate() {
                st.c_phi[r] = 1.01 * c / c_theta;
                if k > 0 {
                    st.c_theta[r] = c_theta;
                }
            }
        } else {
            // Not adapted: the C_θ term must still be > 0; make it negligible.
            gamma[r] = 0.0;
            let c_theta = 1e-6 * omega.sqrt() / finite_or(q_max[r], 1.0);
            for (k, st) in steps.iter_mut().enumerate() {
                st.c_phi[r] = 0.0;
                if k > 0 {
                    st.c_theta[r] = c_theta;
                }
            }
        }
    }
}

/// Screen `model`'s gains on the states that need no run; the largest radii
/// at the nominal plant and with the margin.
fn screen(
    spec: &Spec,
    model: &LoopModel,
    plan: &CheckPlan,
    env: &EnvelopeStates,
) -> (f64, f64, bool) {
    let plan = CheckPlan {
        screen: true,
        ..plan.clone()
    };
    match check(spec, model, &plan, env) {
        Ok(v) => {
            let margin = std::iter::once(&v.initial)
                .chain(v.envelope.iter().map(|(s, _, _)| s))
                .map(|s| s.worst_margin)
                .fold(0.0, f64::max);
            (v.worst_radius(), margin, v.passes())
        }
        Err(_) => (f64::INFINITY, f64::INFINITY, false),
    }
}

/// Synthesise gains for `spec` at the plan's sample time (module docs).
pub fn synthesise(
    spec: &Spec,
    plan: &CheckPlan,
    env: &EnvelopeStates,
    base: &LoopModel,
) -> Result<Synthesis, String> {
    let d0 = &spec.design;
    let (theta, _) = super::verdict::nominal_theta(spec);
    let b_nom = theta[d0.n()];
    if b_nom.is_nan() || b_nom <= 0.0 {
        return Err(format!(
            "the nominal b_m = {b_nom} is not positive: the synthesis needs sgn b_m > 0"
        ));
    }
    let mut states: Vec<StageInput<f64>> = env
        .runs
        .iter()
        .flat_map(|(_, s, _, _)| s.iter().map(|(_, x)| *x))
        .collect();
    states.push(initial_state(spec, plan)?);
    let mut log = Vec::new();
    let mut fallback: Option<Synthesis> = None;
    for (profile, shares) in PROFILES.iter().enumerate() {
        match search(
            spec, plan, env, base, &states, b_nom, profile, shares, &mut log,
        )? {
            Found::Pass(mut syn) => {
                syn.log = log;
                return Ok(syn);
            }
            Found::Fail(syn) => {
                if fallback.is_none() {
                    fallback = Some(syn);
                }
            }
            Found::Nothing => {}
        }
    }
    let mut syn = match fallback {
        Some(s) => s,
        None => {
            // Nothing passed a screen: report the candidate with the smallest radius.
            let pick = log
                .iter()
                .filter(|c| c.radius.is_finite())
                .min_by(|a, b| a.radius.total_cmp(&b.radius))
                .cloned()
                .ok_or("no candidate gain set could be evaluated")?;
            let (design, steps, gamma) =
                recipe(spec, &PROFILES[pick.profile], pick.omega, &states, b_nom)?;
            let verdict = check(spec, &base.with_gains(&design), plan, env)?;
            Synthesis {
                omega: pick.omega,
                profile: pick.profile,
                design,
                steps,
                gamma,
                verdict,
                log: Vec::new(),
                passes: false,
            }
        }
    };
    syn.log = log;
    Ok(syn)
}

/// The early end of a profile's descent ([`RISES`]): the failing screens'
/// scores in grid order.
#[derive(Debug)]
struct Descent {
    previous: f64,
    rises: usize,
}

impl Default for Descent {
    fn default() -> Self {
        Self {
            previous: f64::INFINITY,
            rises: 0,
        }
    }
}

impl Descent {
    /// A failing screen's score (the larger radius); whether the descent
    /// ends here: the [`RISES`]-th finite score above 1 in a row that rose.
    fn failed(&mut self, score: f64) -> bool {
        let rose = score.is_finite() && score > 1.0 && score > self.previous;
        self.rises = if rose { self.rises + 1 } else { 0 };
        self.previous = score;
        self.rises == RISES
    }
}

/// What one profile's search found.
enum Found {
    /// A verified gain set.
    Pass(Synthesis),
    /// The first candidate that passed a screen but failed its verification.
    Fail(Synthesis),
    /// No candidate passed a screen.
    Nothing,
}

/// The search of one share profile down the ω grid (module docs).
fn search(
    spec: &Spec,
    plan: &CheckPlan,
    env: &EnvelopeStates,
    base: &LoopModel,
    states: &[StageInput<f64>],
    b_nom: f64,
    profile: usize,
    shares: &Shares,
    log: &mut Vec<Screened>,
) -> Result<Found, String> {
    let ts = plan.run.sample_time;
    let candidate =
        |omega: f64, log: &mut Vec<Screened>| -> Option<(Design, Vec<OwnedStep>, Vec<f64>, bool)> {
            let (design, steps, gamma) = match recipe(spec, shares, omega, states, b_nom) {
                Ok(v) => v,
                Err(e) => {
                    log.push(Screened {
                        omega,
                        profile,
                        radius: f64::INFINITY,
                        radius_margin: f64::INFINITY,
                        outcome: format!("screen: recipe failed: {e}"),
                    });
                    return None;
                }
            };
            let model = base.with_gains(&design);
            let (radius, radius_margin, passes) = screen(spec, &model, plan, env);
            log.push(Screened {
                omega,
                profile,
                radius,
                radius_margin,
                outcome: format!("screen: {}", if passes { "pass" } else { "fail" }),
            });
            Some((design, steps, gamma, passes))
        };
    let grid: Vec<f64> = (0..=GRID)
        .map(|k| 0.5_f64.powf(k as f64 / 2.0) / ts)
        .collect();
    let mut first_failure = None;
    let mut descent = Descent::default();
    for k in 0..grid.len() {
        let omega = grid[k];
        let Some(c) = candidate(omega, log) else {
            continue;
        };
        if !c.3 {
            let score = log
                .last()
                .map_or(f64::INFINITY, |l| l.radius.max(l.radius_margin));
            if descent.failed(score) {
                log.push(Screened {
                    omega,
                    profile,
                    radius: log.last().map_or(f64::NAN, |l| l.radius),
                    radius_margin: f64::NAN,
                    outcome: format!(
                        "descent ended: the radius rose over the last {RISES} grid points, away from its minimum"
                    ),
                });
                break;
            }
            continue;
        }
        descent = Descent::default();
        // Refine towards the failing neighbour above (if there is one).
        let mut chosen = (omega, c.0, c.1, c.2);
        if k > 0 {
            let (mut lo, mut hi) = (omega.ln(), grid[k - 1].ln());
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (lo + hi);
                match candidate(mid.exp(), log) {
                    Some(m) if m.3 => {
                        lo = mid;
                        chosen = (mid.exp(), m.0, m.1, m.2);
                    }
                    _ => hi = mid,
                }
            }
        }
        // Verify with the closed-loop runs.
        let model = base.with_gains(&chosen.1);
        let verdict = check(spec, &model, plan, env)?;
        let holds = theorem1_condition(&chosen.1).all(|r| r.holds());
        let passes = verdict.passes() && holds;
        log.push(Screened {
            omega: chosen.0,
            profile,
            radius: verdict.worst_radius(),
            radius_margin: f64::NAN,
            outcome: if passes {
                "verify: pass".to_string()
            } else if !holds {
                "verify: Theorem 1's condition fails".to_string()
            } else {
                format!("verify: fails: {}", verdict.failing().join("; "))
            },
        });
        let syn = Synthesis {
            omega: chosen.0,
            profile,
            design: chosen.1,
            steps: chosen.2,
            gamma: chosen.3,
            verdict,
            log: Vec::new(),
            passes,
        };
        if passes {
            return Ok(Found::Pass(syn));
        }
        if first_failure.is_none() {
            first_failure = Some(syn);
        }
    }
    Ok(first_failure.map_or(Found::Nothing, Found::Fail))
}

#[cfg(test)]
mod tests {
    use super::{Descent, RISES};

    /// The belt drive's first profile at T_s = 1 ms (a new user's ρ = 5 plant;
    /// the larger radius of each screen, ω down the grid): past the minimum
    /// 1.0748 the scores rise, and the descent ends at the fourth rise (1.370,
    /// ω T_s = 0.0884), instead of screening the grid's thirteen further
    /// points on the way to 1.56.
    #[test]
    fn a_descent_ends_after_rises_in_a_row_and_not_before() {
        let belt = [
            5.42, 2.54, 1.078, 1.0748, 1.0752, 1.143, 1.284, 1.370, 1.429,
        ];
        let mut d = Descent::default();
        let ends: Vec<bool> = belt.iter().map(|&s| d.failed(s)).collect();
        assert_eq!(RISES, 4);
        assert_eq!(ends.iter().position(|&e| e), Some(7), "{ends:?}");

        // A dip resets the count; so does a score not above 1 (a failure for
        // another reason) and one that is not finite (not computable).
        for interrupted in [
            [1.1, 1.2, 1.3, 1.25, 1.3, 1.4, 1.5],
            [1.1, 1.2, 1.3, 0.99, 1.3, 1.4, 1.5],
            [1.1, 1.2, 1.3, f64::INFINITY, 1.3, 1.4, 1.5],
        ] {
            let mut d = Descent::default();
            assert!(
                interrupted.iter().all(|&s| !d.failed(s)),
                "{interrupted:?} ended the descent"
            );
        }
        // Rises from the first point count from its score, not from ∞.
        let mut d = Descent::default();
        let ends: Vec<bool> = [1.1, 1.2, 1.3, 1.4, 1.5]
            .iter()
            .map(|&s| d.failed(s))
            .collect();
        assert_eq!(ends, [false, false, false, false, true]);
    }
}
