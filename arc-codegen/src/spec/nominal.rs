//! The overflow rule: a spec whose control law is not finite at the design's
//! own **nominal state** is refused, with the field that makes it so.
//!
//! [`arc_core::Design::new`] rejects the values whose derived gains overflow
//! on their own (`1/(4ε)`, `‖θ_M‖²`). Many more make the law non-finite only
//! through the recursion: `g_1 = 1e308` gives `∂α_1/∂y ≈ −1e308`, which
//! step 2 squares; `C_φ = 1e308`, bounds of `±1e150` (`‖θ_M‖² = 4e300`
//! multiplied by `‖φ‖²`), observer gains of `1e300` (`A0 η`), a basis function
//! `0/0` or `ln(0)`, a constant that divides to infinity. Rather than a list of
//! such cases, the law itself decides: it is evaluated
//! ([`arc_core::law::evaluate`]) at the nominal states, and a spec whose `u` or
//! `θ̂' = Proj(Γτ)` is not finite at **both** is refused.
//!
//! # The nominal states
//!
//! `θ̂ = θ_init` (where the controller starts), and small, non-zero, generic
//! values of everything else — two states of opposite sign — and two *rest
//! states*, whose filters sit where a constant input leaves them (`η`, `λ`,
//! `ψ_j` the solution of `A0 x = −e_n y`, `−e_n u`, `−d q_j` for `y = ±1e-3`,
//! `u = ±0.7e-3`, `q_j = ±0.3 (1 + 0.21 j)`): with a fast observer (gains
//! `k_n` of 10⁷) the generic filter values are far larger than any the plant
//! could produce, and the rest states are the scale the filters really have.
//! A law is refused only when it is non-finite at all four. The generic
//! states:
//!
//! ```text
//! y = ±1e-3,  t = 0.0137 (0.0211 for the second),
//! η_i = ±1e-4 (1 + 0.37 i)(−1)^i,  λ_i = ±0.7e-4 (1 + 0.29 i)(−1)^i,
//! ψ_k = ±0.3e-4 (1 + 0.21 k)(−1)^k (k over the p·n entries),
//! y_r^(k) = ±0.5e-3 (−0.7)^k.
//! ```
//!
//! *Non-zero*: a gain that overflows only once it multiplies a state (`g·(g·z)`
//! with `g = 1e160`) is hidden by an exact zero and shows at any other state.
//! *Small*: a large state overflows a merely large gain that a real loop near
//! its start would not (a law can be finite near the origin and non-finite far
//! from it — the runtime refuses those samples; this rule only refuses laws that
//! are non-finite everywhere). *Generic and of both signs*: no value sits on a
//! special point of a basis function (`ln(t)` at `t = 0`, `1/y` at `y = 0`),
//! and a basis defined on one side only (`sqrt(y)`, `ln(-y)`) is finite at one
//! of the two states, so it is not refused. Overflowing coefficients (a `k_is`
//! of `inf`, a `NaN` basis constant) make every state non-finite, including
//! these.
//!
//! # Which field
//!
//! Each field is *repaired* in turn — set to a moderate value that keeps the
//! design valid (gains and ε's 1, `C_φ` 0, `C_θ` 1, Γ 1, a parameter's bounds
//! `[−1, 1]` around 0 (`[0.5, 2]` around 1 for `b_m`), `D(s) = 1`, observer
//! poles at −1, a basis function 0, a constant 1) — cumulatively in file order
//! — the numeric fields most extreme first (decades from 1), constants, D(s)
//! and the basis first of all — until the law is finite; then every repair
//! that is not needed is undone again. The fields left are named, the most
//! extreme at its line and column.

use std::collections::BTreeMap;

use arc_core::law::Law;
use arc_core::stage::StageInput;
use arc_core::{Basis, Complex, Design, DesignSpec, ObserverSpec, StateError, StepSpec};

use super::BasisExprs;
use crate::expr::{self, Expr};

/// The nominal states of `design` (see the module docs): the two generic
/// states and the two rest states.
pub fn nominal_states(design: &Design) -> [StageInput<f64>; 4] {
    let (n, p, rho) = (design.n(), design.p(), design.rho());
    let alt = |i: usize| if i % 2 == 0 { 1.0 } else { -1.0 };
    let base = |s: f64, t: f64| {
        let mut x = StageInput::zeros();
        x.t = t;
        x.y = s * 1e-3;
        x.theta[..design.dim_theta()].copy_from_slice(design.theta_init());
        for k in 0..=rho {
            x.yr[k] = s * 0.5e-3 * (-0.7f64).powi(k as i32);
        }
        x
    };
    let generic = [(1.0, 0.0137), (-1.0, 0.0211)].map(|(s, t)| {
        let mut x = base(s, t);
        for i in 0..n {
            x.eta[i] = s * 1e-4 * (1.0 + 0.37 * i as f64) * alt(i);
            x.lambda[i] = s * 0.7e-4 * (1.0 + 0.29 * i as f64) * alt(i);
        }
        for k in 0..p * n {
            x.psi[k] = s * 0.3e-4 * (1.0 + 0.21 * k as f64) * alt(k);
        }
        x
    });
    let k = design.k();
    let d = design.d_vector();
    let rest = [(1.0, 0.0137), (-1.0, 0.0211)].map(|(s, t)| {
        let mut x = base(s, t);
        let unit = |v: f64| {
            let mut b = vec![0.0; n];
            b[n - 1] = -v;
            b
        };
        x.eta[..n].copy_from_slice(&steady(k, &unit(x.y)));
        x.lambda[..n].copy_from_slice(&steady(k, &unit(s * 0.7e-3)));
        for j in 0..p {
            let q = s * 0.3 * (1.0 + 0.21 * j as f64);
            let b: Vec<f64> = d.iter().map(|&dv| -dv * q).collect();
            x.psi[j * n..(j + 1) * n].copy_from_slice(&steady(k, &b));
        }
        x
    });
    [generic[0], generic[1], rest[0], rest[1]]
}

/// The `x` with `A0 x = b` (`A0 = [−k | I; 0]`): the rest state of a filter
/// `x' = A0 x − b` (row by row from the last: `x_0 = −b_(n−1)/k_(n−1)`,
/// `x_(j+1) = b_j + k_j x_0`).
fn steady(k: &[f64], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut x = vec![0.0; n];
    x[0] = -b[n - 1] / k[n - 1];
    for j in 0..n - 1 {
        x[j + 1] = b[j] + k[j] * x[0];
    }
    x
}

/// `Ok` if the law of `design` with `basis` is finite at one of the nominal
/// states at least; otherwise the error at the first.
pub fn law_at_nominal<B: Basis>(design: &Design, basis: &B) -> Result<(), StateError> {
    let states = nominal_states(design);
    let law = Law::new(design, basis).map_err(|source| StateError::Law { source })?;
    let first = law.evaluate(&states[0]).map(|_| ());
    if first.is_ok() || states[1..].iter().any(|x| law.evaluate(x).is_ok()) {
        Ok(())
    } else {
        first
    }
}

/// One step's gains, owned.
#[derive(Clone, Debug)]
pub(crate) struct OwnedStep {
    pub g: f64,
    pub eps1: f64,
    pub eps2: f64,
    pub c_phi: Vec<f64>,
    pub c_theta: Vec<f64>,
}

/// The observer as given, owned.
#[derive(Clone, Debug)]
pub(crate) enum OwnedObserver {
    Poles(Vec<Complex>),
    Gains(Vec<f64>),
}

/// A [`DesignSpec`] with owned lists, so that single fields can be changed.
#[derive(Clone, Debug)]
pub(crate) struct OwnedDesign {
    pub n: usize,
    pub m: usize,
    pub p: usize,
    pub d: Vec<f64>,
    pub observer: OwnedObserver,
    pub theta_min: Vec<f64>,
    pub theta_max: Vec<f64>,
    pub theta_init: Vec<f64>,
    pub gamma: Vec<f64>,
    pub steps: Vec<OwnedStep>,
}

impl OwnedDesign {
    /// How far the values `c` names are from 1, in decades (the largest).
    fn extremeness_of(&self, c: &Culprit) -> f64 {
        let most = |v: &[f64]| v.iter().map(|&x| extremeness(x)).fold(0.0, f64::max);
        match *c {
            Culprit::Observer => match &self.observer {
                OwnedObserver::Poles(p) => p
                    .iter()
                    .map(|z| extremeness(z.re).max(extremeness(z.im)))
                    .fold(0.0, f64::max),
                OwnedObserver::Gains(k) => most(k),
            },
            Culprit::Param(j) => most(&[self.theta_min[j], self.theta_max[j], self.theta_init[j]]),
            Culprit::Gamma(j) => extremeness(self.gamma[j]),
            Culprit::G(i) => extremeness(self.steps[i].g),
            Culprit::Eps1(i) => extremeness(self.steps[i].eps1),
            Culprit::Eps2(i) => extremeness(self.steps[i].eps2),
            Culprit::CPhi(i, j) => extremeness(self.steps[i].c_phi[j]),
            Culprit::CTheta(i, j) => extremeness(self.steps[i].c_theta[j]),
            Culprit::Constant(_) | Culprit::D | Culprit::Basis(_) => f64::INFINITY,
        }
    }

    pub(crate) fn from_spec(s: &DesignSpec<'_>) -> Self {
        Self {
            n: s.n,
            m: s.m,
            p: s.p,
            d: s.d.to_vec(),
            observer: match s.observer {
                ObserverSpec::Poles(p) => OwnedObserver::Poles(p.to_vec()),
                ObserverSpec::Gains(k) => OwnedObserver::Gains(k.to_vec()),
            },
            theta_min: s.theta_min.to_vec(),
            theta_max: s.theta_max.to_vec(),
            theta_init: s.theta_init.to_vec(),
            gamma: s.gamma.to_vec(),
            steps: s
                .steps
                .iter()
                .map(|st| OwnedStep {
                    g: st.g,
                    eps1: st.eps1,
                    eps2: st.eps2,
                    c_phi: st.c_phi.to_vec(),
                    c_theta: st.c_theta.to_vec(),
                })
                .collect(),
        }
    }

    fn design(&self) -> Option<Design> {
        let steps: Vec<StepSpec<'_>> = self
            .steps
            .iter()
            .map(|s| StepSpec {
                g: s.g,
                eps1: s.eps1,
                eps2: s.eps2,
                c_phi: &s.c_phi,
                c_theta: &s.c_theta,
            })
            .collect();
        let observer = match &self.observer {
            OwnedObserver::Poles(p) => ObserverSpec::Poles(p),
            OwnedObserver::Gains(k) => ObserverSpec::Gains(k),
        };
        Design::new(&DesignSpec {
            n: self.n,
            m: self.m,
            d: &self.d,
            p: self.p,
            observer,
            theta_min: &self.theta_min,
            theta_max: &self.theta_max,
            theta_init: &self.theta_init,
            gamma: &self.gamma,
            steps: &steps,
        })
        .ok()
    }
}

/// A field that can be repaired (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Culprit {
    Constant(String),
    D,
    Basis(usize),
    Observer,
    Param(usize),
    Gamma(usize),
    G(usize),
    Eps1(usize),
    Eps2(usize),
    CPhi(usize, usize),
    CTheta(usize, usize),
}

/// A spec being repaired: its design lists, constants and basis sources.
struct Trial<'a> {
    design: OwnedDesign,
    constants: BTreeMap<String, f64>,
    exprs: Vec<Expr>,
    sources: &'a [String],
}

impl Trial<'_> {
    fn finite(&self) -> bool {
        let basis = BasisExprs {
            exprs: self.exprs.clone(),
        };
        self.design
            .design()
            .is_some_and(|d| law_at_nominal(&d, &basis).is_ok())
    }

    /// Apply `c`'s repair.
    fn repair(&mut self, c: &Culprit) {
        let d = &mut self.design;
        match *c {
            Culprit::Constant(ref name) => {
                self.constants.insert(name.clone(), 1.0);
                for (e, src) in self.exprs.iter_mut().zip(self.sources) {
                    if let Ok(parsed) = expr::parse(src, &self.constants) {
                        *e = parsed;
                    }
                }
            }
            Culprit::D => {
                d.d.iter_mut().for_each(|v| *v = 0.0);
                d.d[0] = 1.0;
            }
            Culprit::Basis(j) => self.exprs[j] = Expr::Num(0.0),
            Culprit::Observer => {
                d.observer = match d.observer {
                    OwnedObserver::Poles(_) => OwnedObserver::Poles(vec![Complex::real(-1.0); d.n]),
                    // (s + 1)^n: binomial coefficients.
                    OwnedObserver::Gains(_) => OwnedObserver::Gains(
                        (1..=d.n)
                            .scan(1.0, |c, i| {
                                *c = *c * (d.n + 1 - i) as f64 / i as f64;
                                Some(*c)
                            })
                            .collect(),
                    ),
                }
            }
            Culprit::Param(j) => {
                let known = d.theta_min[j] == d.theta_max[j];
                let (lo, mid, hi) = match (j == d.n, known) {
                    (true, true) => (1.0, 1.0, 1.0),
                    (false, true) => (0.0, 0.0, 0.0),
                    (true, false) => (0.5, 1.0, 2.0),
                    (false, false) => (-1.0, 0.0, 1.0),
                };
                (d.theta_min[j], d.theta_init[j], d.theta_max[j]) = (lo, mid, hi);
            }
            Culprit::Gamma(j) => {
                if d.gamma[j] > 0.0 {
                    d.gamma[j] = 1.0;
                }
            }
            Culprit::G(i) => d.steps[i].g = 1.0,
            Culprit::Eps1(i) => d.steps[i].eps1 = 1.0,
            Culprit::Eps2(i) => d.steps[i].eps2 = 1.0,
            Culprit::CPhi(i, j) => d.steps[i].c_phi[j] = 0.0,
            Culprit::CTheta(i, j) => d.steps[i].c_theta[j] = 1.0,
        }
    }
}

/// The fields that make the law non-finite at the nominal states (in file
/// order), or an empty list when repairing every field does not help.
pub(crate) fn culprits(
    design: &OwnedDesign,
    constants: &BTreeMap<String, f64>,
    basis: &BasisExprs,
    sources: &[String],
) -> Vec<Culprit> {
    let dim = design.theta_min.len();
    let mut all: Vec<Culprit> = constants
        .keys()
        .map(|k| Culprit::Constant(k.clone()))
        .collect();
    all.push(Culprit::D);
    all.extend((0..basis.exprs.len()).map(Culprit::Basis));
    all.push(Culprit::Observer);
    all.extend((0..dim).map(Culprit::Param));
    all.extend((0..dim).map(Culprit::Gamma));
    for i in 0..design.steps.len() {
        all.extend([Culprit::G(i), Culprit::Eps1(i), Culprit::Eps2(i)]);
        all.extend((0..dim).map(|j| Culprit::CPhi(i, j)));
        if !design.steps[i].c_theta.is_empty() {
            all.extend((0..dim).map(|j| Culprit::CTheta(i, j)));
        }
    }
    // Numeric fields most extreme first (decades from 1; ties in file
    // order): a gain of 1e308 is repaired before poles of −200 that merely
    // make it overflow sooner. Constants, D and the basis keep their place.
    let numeric_from = all
        .iter()
        .position(|c| matches!(c, Culprit::Observer))
        .unwrap_or(all.len());
    all[numeric_from..].sort_by(|a, b| {
        design
            .extremeness_of(b)
            .total_cmp(&design.extremeness_of(a))
    });
    let start = || Trial {
        design: design.clone(),
        constants: constants.clone(),
        exprs: basis.exprs.clone(),
        sources,
    };
    let finite_with = |set: &[Culprit]| {
        let mut t = start();
        for c in set {
            t.repair(c);
        }
        t.finite()
    };
    // Cumulative repairs in file order until the law is finite…
    let mut trial = start();
    let mut needed = Vec::new();
    for c in all {
        trial.repair(&c);
        needed.push(c);
        if trial.finite() {
            break;
        }
    }
    if !trial.finite() {
        return Vec::new();
    }
    // … then undo each repair that the others do not need.
    let mut k = 0;
    while k + 1 < needed.len() {
        let without: Vec<Culprit> = needed
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != k)
            .map(|(_, c)| c.clone())
            .collect();
        if finite_with(&without) {
            needed = without;
        } else {
            k += 1;
        }
    }
    needed
}

/// How far `v` is from 1 in decades (0 for zero): the most extreme of a
/// parameter's bounds and initial value is the one to name.
pub(crate) fn extremeness(v: f64) -> f64 {
    if v == 0.0 {
        0.0
    } else if v.is_finite() {
        v.abs().log10().abs()
    } else {
        f64::INFINITY
    }
}

/// `q = e(y, t)` at the two nominal states, as text (`NaN / NaN`).
pub(crate) fn nominal_basis_values(e: &Expr) -> String {
    // y, t and the reference (y_r, ẏ_r, ÿ_r) of the two nominal states.
    let [a, b] = [(1.0, 0.0137), (-1.0, 0.0211)].map(|(s, t): (f64, f64)| {
        let yr = [0, 1, 2].map(|k| s * 0.5e-3 * (-0.7f64).powi(k));
        e.eval(s * 1e-3, t, &yr)
    });
    if a.to_bits() == b.to_bits() {
        format!("{a}")
    } else {
        format!("{a} and {b}")
    }
}

#[cfg(test)]
mod tests {
    use crate::spec::Spec;

    const MOTOR: &str = include_str!("../../../examples/specs/motor.toml");

    fn first_error(edits: &[(&str, &str)]) -> crate::spec::SpecError {
        let mut text = MOTOR.to_string();
        for (from, to) in edits {
            assert!(text.contains(from), "{from}");
            text = text.replacen(from, to, 1);
        }
        Spec::parse(&text).expect_err("refused").errors[0].clone()
    }

    #[test]
    fn every_field_needed_is_named_and_the_others_are_not() {
        // Two independent culprits: both named, the first at its line; with
        // one of them, the fields repaired on the way to it are not named.
        // (Two gains of 1e308 at steps 1 and 2 are not such a pair: with the
        // filters at rest, step 2's z_2 is small enough that 1e308·z_2 stays
        // finite once step 1 is repaired.)
        let cphi = ("c_phi = [1e-5, 0.0, 1e-5,", "c_phi = [1e308, 0.0, 1e-5,");
        let e = first_error(&[("g = 200.0", "g = 1e308"), cphi]);
        assert_eq!(e.field, "step[1].g", "{e}");
        assert!(
            e.message.contains("(together with step[1].c_phi[0]);"),
            "{e}"
        );
        let e = first_error(&[cphi]);
        assert_eq!(e.field, "step[1].c_phi[0]", "{e}");
        assert!(!e.message.contains("together"), "{e}");
    }

    #[test]
    fn a_parameter_names_its_most_extreme_entry() {
        let e = first_error(&[
            ("theta_max  = [-1.5,", "theta_max  = [1e150,"),
            ("theta_min  = [-30.0,", "theta_min  = [-10.0,"),
        ]);
        assert_eq!(e.field, "adaptation.theta_max[0]", "{e}");
        let e = first_error(&[(
            "theta_min  = [-30.0, 0.0, 10.0,",
            "theta_min  = [-30.0, 0.0, 1e-320,",
        )]);
        assert_eq!(e.field, "adaptation.theta_min[2]", "{e}");
    }

    #[test]
    fn a_constant_is_named_before_the_expressions_that_use_it() {
        let e = first_error(&[("P = 0.06", "P = 0.0")]);
        assert_eq!(e.field, "constants.P", "{e}");
    }
}
