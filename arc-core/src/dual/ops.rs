//! Field operations on [`Dual`]: sums and products by the Leibniz rule.

use super::Dual;
use crate::Scalar;
use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

impl<T: Scalar, const K: usize> Add for Dual<T, K> {
    type Output = Self;
    #[inline]
    fn add(mut self, rhs: Self) -> Self {
        self += rhs;
        self
    }
}

impl<T: Scalar, const K: usize> AddAssign for Dual<T, K> {
    #[inline]
    fn add_assign(&mut self, rhs: Self) {
        self.re += rhs.re;
        for (a, b) in self.eps.iter_mut().zip(rhs.eps.iter()) {
            *a += *b;
        }
    }
}

impl<T: Scalar, const K: usize> Sub for Dual<T, K> {
    type Output = Self;
    #[inline]
    fn sub(mut self, rhs: Self) -> Self {
        self -= rhs;
        self
    }
}

impl<T: Scalar, const K: usize> SubAssign for Dual<T, K> {
    #[inline]
    fn sub_assign(&mut self, rhs: Self) {
        self.re -= rhs.re;
        for (a, b) in self.eps.iter_mut().zip(rhs.eps.iter()) {
            *a -= *b;
        }
    }
}

impl<T: Scalar, const K: usize> Neg for Dual<T, K> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        let mut eps = self.eps;
        for e in eps.iter_mut() {
            *e = -*e;
        }
        Self { re: -self.re, eps }
    }
}

impl<T: Scalar, const K: usize> Mul for Dual<T, K> {
    type Output = Self;
    /// `(a₀ + a ε)(b₀ + b ε) = a₀b₀ + (a₀ b + a b₀) ε`.
    #[inline]
    fn mul(self, rhs: Self) -> Self {
        let mut eps = self.eps;
        for (e, b) in eps.iter_mut().zip(rhs.eps.iter()) {
            *e = *e * rhs.re + self.re * *b;
        }
        Self {
            re: self.re * rhs.re,
            eps,
        }
    }
}

impl<T: Scalar, const K: usize> MulAssign for Dual<T, K> {
    #[inline]
    fn mul_assign(&mut self, rhs: Self) {
        *self = *self * rhs;
    }
}

impl<T: Scalar, const K: usize> Div for Dual<T, K> {
    type Output = Self;
    /// `(a₀ + a ε)/(b₀ + b ε) = q + (a − q b)/b₀ ε` with `q = a₀/b₀`.
    #[inline]
    fn div(self, rhs: Self) -> Self {
        let inv = T::one() / rhs.re;
        let q = self.re * inv;
        let mut eps = self.eps;
        for (e, b) in eps.iter_mut().zip(rhs.eps.iter()) {
            *e = (*e - q * *b) * inv;
        }
        Self { re: q, eps }
    }
}
