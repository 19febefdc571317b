//! Plants: the trait the driver integrates, and any plant of the class (1) in
//! the observer form (2) of the paper.
//!
//! Observer form with the true θ = [−a_(n−1), …, −a_0, b_m, …, b_0, c_1, …, c_p]:
//!
//! ```text
//! ẋ_i = x_(i+1) + θ_(i−1) x_1 + d_i (q(y, t)ᵀc + Δ̃(y, t)) + b̄_i u,   i = 1..n  (x_(n+1) = 0)
//! y   = x_1 + d_y(t)
//! ```
//!
//! with `d = [0_(n−l−1); d_l … d_0]` and `b̄ = [0_(ρ−1); b_m … b_0]`.
//!
//! A basis that reads the reference (`y_r, ẏ_r, ÿ_r`, see [`arc_core::basis`])
//! needs the plant to know it: [`ClassPlant::with_reference`] gives the plant
//! the run's reference, evaluated at every RK4 stage time. Without one the
//! basis sees `y_r = ẏ_r = ÿ_r = 0`.

use super::Reference;
use arc_core::{Basis, Design, BASIS_REFERENCE_LEN};

/// A continuous-time plant driven through a zero-order hold.
pub trait Plant: Send {
    /// The true output `y(t)` at the current state (before any sensor).
    fn output(&self, t: f64) -> f64;
    /// Integrate over `[t, t + h]` with `u` held, by `substeps` RK4 steps.
    fn advance(&mut self, t: f64, h: f64, u: f64, substeps: usize);
}

/// A bounded-disturbance function of `(y, t)`.
pub type Disturbance = Box<dyn Fn(f64, f64) -> f64 + Send + Sync>;

/// A plant of the class in observer form, with the true parameters.
pub struct ClassPlant<B> {
    n: usize,
    theta: Vec<f64>,
    d: Vec<f64>,
    b: Vec<f64>,
    basis: B,
    x: Vec<f64>,
    scratch: [Vec<f64>; 5],
    q: Vec<f64>,
    /// Unmodelled part Δ̃(y, t) of the disturbance (enters like qᵀc).
    pub delta_tilde: Option<Disturbance>,
    /// Output disturbance d_y(t) (the second argument is t; the first is unused).
    pub output_disturbance: Option<Disturbance>,
    /// The reference the basis reads (`None`: zeros).
    reference: Option<Box<dyn Reference>>,
}

impl<B: Basis> ClassPlant<B> {
    /// The plant with the structure of `design` (n, m, D(s), p), true parameters
    /// `theta` (dim θ entries, same layout) and basis `basis`, at rest.
    ///
    /// # Panics
    /// If `theta.len() != design.dim_theta()` or `basis.len() != design.p()`.
    pub fn new(design: &Design, theta: &[f64], basis: B) -> Self {
        let (n, m, p) = (design.n(), design.m(), design.p());
        assert_eq!(
            theta.len(),
            design.dim_theta(),
            "true θ must have dim θ entries"
        );
        assert_eq!(basis.len(), p, "basis must have p functions");
        let rho = n - m;
        let mut b = vec![0.0; n];
        b[rho - 1..n].copy_from_slice(&theta[n..=n + m]);
        Self {
            n,
            theta: theta.to_vec(),
            d: design.d_vector().to_vec(),
            b,
            basis,
            x: vec![0.0; n],
            scratch: core::array::from_fn(|_| vec![0.0; n]),
            q: vec![0.0; p],
            delta_tilde: None,
            output_disturbance: None,
            reference: None,
        }
    }

    /// The same plant with `reference` (the run's own) supplying the
    /// `y_r, ẏ_r, ÿ_r` its basis reads, so that a reference-dependent
    /// `q(y, t)ᵀc` is the true disturbance.
    pub fn with_reference(mut self, reference: Box<dyn Reference>) -> Self {
        self.reference = Some(reference);
        self
    }

    /// The state x (observer form).
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Set the state x.
    pub fn set_state(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }

    fn y_of(&self, x1: f64, t: f64) -> f64 {
        x1 + self.output_disturbance.as_ref().map_or(0.0, |f| f(0.0, t))
    }

    fn field(&mut self, t: f64, x: &[f64], u: f64, out: &mut [f64]) {
        let n = self.n;
        let y = self.y_of(x[0], t);
        let p = self.q.len();
        let mut yr = [0.0; BASIS_REFERENCE_LEN];
        if let Some(r) = &self.reference {
            r.eval(t, &mut yr);
        }
        self.basis.eval(y, t, &yr, &mut self.q[..p]);
        let mut dist: f64 = self
            .q
            .iter()
            .zip(&self.theta[self.theta.len() - p..])
            .map(|(q, c)| q * c)
            .sum();
        if let Some(f) = &self.delta_tilde {
            dist += f(y, t);
        }
        for i in 0..n {
            let next = if i + 1 < n { x[i + 1] } else { 0.0 };
            out[i] = next + self.theta[i] * x[0] + self.d[i] * dist + self.b[i] * u;
        }
    }
}

impl<B: Basis + Send> Plant for ClassPlant<B> {
    fn output(&self, t: f64) -> f64 {
        self.y_of(self.x[0], t)
    }

    fn advance(&mut self, t: f64, h: f64, u: f64, substeps: usize) {
        let n = self.n;
        let dt = h / substeps.max(1) as f64;
        let mut x = std::mem::take(&mut self.x);
        let mut s = std::mem::take(&mut self.scratch);
        for k in 0..substeps.max(1) {
            let tk = t + k as f64 * dt;
            let [k1, k2, k3, k4, tmp] = &mut s;
            self.field(tk, &x, u, k1);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * dt * k1[i];
            }
            self.field(tk + 0.5 * dt, tmp, u, k2);
            for i in 0..n {
                tmp[i] = x[i] + 0.5 * dt * k2[i];
            }
            self.field(tk + 0.5 * dt, tmp, u, k3);
            for i in 0..n {
                tmp[i] = x[i] + dt * k3[i];
            }
            self.field(tk + dt, tmp, u, k4);
            for i in 0..n {
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        self.x = x;
        self.scratch = s;
    }
}
