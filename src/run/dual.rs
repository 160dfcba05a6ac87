//! Forward-mode dual numbers (docs/tracking.md#gradients): a value and its derivatives with
//! respect to K inputs, carried through every operation by the chain rule. As a [`Real`] they
//! run through the spatial closed form of the map engine ([`crate::engine::cpu::spatial`]) unchanged,
//! which then returns every index together with its exact gradient.

use crate::engine::cpu::lanes::Real;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A value x and its partial derivatives ∂x/∂uₖ with respect to K inputs u.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const K: usize> {
    /// The value.
    pub re: f64,
    /// ∂/∂uₖ of the value.
    pub du: [f64; K],
}

/// 0, a constant.
impl<const K: usize> Default for Dual<K> {
    fn default() -> Self {
        Dual::constant(0.0)
    }
}

impl<const K: usize> Dual<K> {
    /// A constant (every derivative 0).
    pub fn constant(re: f64) -> Self {
        Dual { re, du: [0.0; K] }
    }

    /// Input k with value `re` (∂/∂uₖ = 1).
    pub fn input(re: f64, k: usize) -> Self {
        let mut du = [0.0; K];
        du[k] = 1.0;
        Dual { re, du }
    }

    /// cos and sin of input k at angle `angle` (rad): (cos, −sin·eₖ) and (sin, cos·eₖ).
    pub fn cos_sin(angle: f64, k: usize) -> (Self, Self) {
        let (s, c) = angle.sin_cos();
        let (mut dc, mut ds) = ([0.0; K], [0.0; K]);
        dc[k] = -s;
        ds[k] = c;
        (Dual { re: c, du: dc }, Dual { re: s, du: ds })
    }

    /// The derivatives scaled by `f` and shifted by `g` times another's: `f·self.du + g·other.du`.
    #[inline(always)]
    fn combine(f: f64, a: &[f64; K], g: f64, b: &[f64; K]) -> [f64; K] {
        let mut du = [0.0; K];
        for k in 0..K {
            du[k] = f * a[k] + g * b[k];
        }
        du
    }
}

impl<const K: usize> Add for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Dual {
            re: self.re + o.re,
            du: Self::combine(1.0, &self.du, 1.0, &o.du),
        }
    }
}

impl<const K: usize> Sub for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Dual {
            re: self.re - o.re,
            du: Self::combine(1.0, &self.du, -1.0, &o.du),
        }
    }
}

impl<const K: usize> Mul for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Dual {
            re: self.re * o.re,
            du: Self::combine(o.re, &self.du, self.re, &o.du),
        }
    }
}

impl<const K: usize> Div for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let re = self.re / o.re;
        // (a/b)' = (a' − (a/b) b') / b
        let inv = 1.0 / o.re;
        Dual {
            re,
            du: Self::combine(inv, &self.du, -re * inv, &o.du),
        }
    }
}

impl<const K: usize> Neg for Dual<K> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Dual {
            re: -self.re,
            du: self.du.map(|d| -d),
        }
    }
}

impl<const K: usize> Real for Dual<K> {
    type Scalar = f64;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        Dual::constant(x)
    }

    /// √x, (√x)' = x'/(2√x). At x = 0 a derivative that is 0 stays 0 (the square root of a
    /// quantity that is identically zero, such as a planar arm's out-of-plane row), and any
    /// other is infinite.
    #[inline(always)]
    fn sqrt(self) -> Self {
        let re = self.re.sqrt();
        let f = 0.5 / re;
        Dual {
            re,
            du: self
                .du
                .map(|d| if d == 0.0 && re == 0.0 { 0.0 } else { f * d }),
        }
    }

    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        let mut du = b.du;
        for k in 0..K {
            du[k] += a.re * self.du[k] + self.re * a.du[k];
        }
        Dual {
            re: self.re.mul_add(a.re, b.re),
            du,
        }
    }

    /// Compares the values; the chosen operand keeps its derivatives.
    #[inline(always)]
    fn select_gt(a: Self, b: Self, yes: Self, no: Self) -> Self {
        if a.re > b.re { yes } else { no }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chain_rule_holds_for_every_operation() {
        let x = Dual::<2>::input(1.3, 0);
        let y = Dual::<2>::input(-0.4, 1);
        // f(x, y) = (x y + x / y − √x) · (−y) + fma(x, y, x)
        let f = (x * y + x / y - x.sqrt()) * (-y) + x.mul_add(y, x);
        let v = |x: f64, y: f64| (x * y + x / y - x.sqrt()) * (-y) + x.mul_add(y, x);
        assert!((f.re - v(1.3, -0.4)).abs() < 1e-15);
        let h = 1e-6;
        let dx = (v(1.3 + h, -0.4) - v(1.3 - h, -0.4)) / (2.0 * h);
        let dy = (v(1.3, -0.4 + h) - v(1.3, -0.4 - h)) / (2.0 * h);
        assert!(
            (f.du[0] - dx).abs() < 1e-8 && (f.du[1] - dy).abs() < 1e-8,
            "{f:?}"
        );
        let (c, s) = Dual::<2>::cos_sin(0.7, 1);
        assert_eq!((c.du[1], s.du[1]), (-(0.7f64).sin(), (0.7f64).cos()));
        // √0 of a constant zero has no slope; the chosen branch keeps its derivatives
        assert_eq!(Dual::<2>::constant(0.0).sqrt().du, [0.0, 0.0]);
        assert_eq!(Dual::select_gt(x, y, x, y), x);
        assert_eq!(Dual::select_gt(y, x, x, y), y);
    }
}
