//! [`Scalar`] for [`Dual`]: each elementary function computes the value and the
//! derivative of the real part once (on the inner scalar) and applies the shared
//! chain rule [`Dual::chain`].

use super::Dual;
use crate::Scalar;

impl<T: Scalar, const K: usize> Scalar for Dual<T, K> {
    type Real = T::Real;
    #[inline]
    fn from_real(r: T::Real) -> Self {
        Self::constant(T::from_real(r))
    }
    #[inline]
    fn scale_real(self, r: T::Real) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = e.scale_real(r);
        }
        Self {
            re: self.re.scale_real(r),
            eps,
        }
    }
    #[inline]
    fn from_f64(v: f64) -> Self {
        Self::constant(T::from_f64(v))
    }
    #[inline]
    fn scale(self, c: f64) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = e.scale(c);
        }
        Self {
            re: self.re.scale(c),
            eps,
        }
    }
    #[inline]
    fn add_f64(mut self, c: f64) -> Self {
        self.re = self.re.add_f64(c);
        self
    }
    #[inline]
    fn sin(self) -> Self {
        self.chain(self.re.sin(), self.re.cos())
    }
    #[inline]
    fn cos(self) -> Self {
        self.chain(self.re.cos(), -self.re.sin())
    }
    #[inline]
    fn tan(self) -> Self {
        let t = self.re.tan();
        self.chain(t, (t * t).add_f64(1.0))
    }
    #[inline]
    fn exp(self) -> Self {
        let e = self.re.exp();
        self.chain(e, e)
    }
    #[inline]
    fn ln(self) -> Self {
        self.chain(self.re.ln(), T::one() / self.re)
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.re.sqrt();
        self.chain(s, (T::one() / s).scale(0.5))
    }
    #[inline]
    fn tanh(self) -> Self {
        let th = self.re.tanh();
        self.chain(th, T::one() - th * th)
    }
    #[inline]
    fn atan(self) -> Self {
        self.chain(self.re.atan(), T::one() / (self.re * self.re).add_f64(1.0))
    }
    #[inline]
    fn powi(self, k: i32) -> Self {
        match k {
            0 => Self::one(),
            1 => self,
            _ => self.chain(self.re.powi(k), self.re.powi(k - 1).scale(f64::from(k))),
        }
    }
}
