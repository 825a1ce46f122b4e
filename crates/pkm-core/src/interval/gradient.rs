//! First-order interval gradients: an enclosure of a value over a box and of its `N` partial
//! derivatives over the same box, by forward-mode differentiation in interval arithmetic.

use super::Interval;
use crate::scalar::{Scalar, Sign};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A value's enclosure over a box and enclosures of its partial derivatives there.
///
/// Where the function is not differentiable inside the box (`|x|` at 0: the hull of the
/// one-sided derivatives; a jump, `signum0` at 0 or `√` at 0: [`Interval::ENTIRE`]) the
/// derivative enclosure stays sound for the mean-value form or says nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gradient<const N: usize> {
    /// Enclosure of the value over the box.
    pub value: Interval,
    /// Enclosures of the partial derivatives over the box.
    pub partials: [Interval; N],
}

const ZERO: Interval = Interval { lo: 0.0, hi: 0.0 };

impl<const N: usize> Gradient<N> {
    /// Independent variable `i` ranging over `x`.
    pub fn variable(x: Interval, i: usize) -> Self {
        let mut partials = [ZERO; N];
        partials[i] = Interval::point(1.0);
        Gradient { value: x, partials }
    }

    /// A constant enclosure (zero derivatives).
    pub fn constant(x: Interval) -> Self {
        Gradient {
            value: x,
            partials: [ZERO; N],
        }
    }

    /// The chain rule through a function of one argument with derivative `df` over the box.
    #[inline]
    fn chain(self, value: Interval, df: Interval) -> Self {
        Gradient {
            value,
            partials: self.partials.map(|d| if d == ZERO { ZERO } else { d * df }),
        }
    }

    /// The mean-value form over the box `x` (the variables' ranges) around `c` (a point of it),
    /// `f(c) + Σ ∂f/∂xᵢ(X)·(Xᵢ − cᵢ)`, given an enclosure `at_c` of f(c); intersected with the
    /// natural enclosure. Both are sound, so the result is.
    pub fn mean_value(&self, at_c: Interval, x: &[Interval; N], c: &[f64; N]) -> Interval {
        let mut e = at_c;
        for i in 0..N {
            if self.partials[i] != ZERO {
                e += self.partials[i] * (x[i] - c[i]);
            }
        }
        e.intersect(&self.value)
    }
}

impl<const N: usize> Add for Gradient<N> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Gradient {
            value: self.value + o.value,
            partials: std::array::from_fn(|i| {
                if o.partials[i] == ZERO {
                    self.partials[i]
                } else if self.partials[i] == ZERO {
                    o.partials[i]
                } else {
                    self.partials[i] + o.partials[i]
                }
            }),
        }
    }
}

impl<const N: usize> Sub for Gradient<N> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Gradient {
            value: self.value - o.value,
            partials: std::array::from_fn(|i| {
                if o.partials[i] == ZERO {
                    self.partials[i]
                } else if self.partials[i] == ZERO {
                    -o.partials[i]
                } else {
                    self.partials[i] - o.partials[i]
                }
            }),
        }
    }
}

// The product and quotient rules use the other operators on purpose.
#[allow(clippy::suspicious_arithmetic_impl)]
impl<const N: usize> Mul for Gradient<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Gradient {
            value: self.value * o.value,
            // Most partials of the model are structurally zero (a limb reads 3 of the 11
            // layout numbers): skipping them is most of the speed.
            partials: std::array::from_fn(|i| {
                match (self.partials[i] == ZERO, o.partials[i] == ZERO) {
                    (true, true) => ZERO,
                    (false, true) => self.partials[i] * o.value,
                    (true, false) => self.value * o.partials[i],
                    (false, false) => self.partials[i] * o.value + self.value * o.partials[i],
                }
            }),
        }
    }
}

#[allow(clippy::suspicious_arithmetic_impl)]
impl<const N: usize> Div for Gradient<N> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let value = self.value / o.value;
        Gradient {
            value,
            partials: std::array::from_fn(|i| {
                match (self.partials[i] == ZERO, o.partials[i] == ZERO) {
                    (true, true) => ZERO,
                    (false, true) => self.partials[i] / o.value,
                    _ => (self.partials[i] - value * o.partials[i]) / o.value,
                }
            }),
        }
    }
}

impl<const N: usize> Neg for Gradient<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Gradient {
            value: -self.value,
            partials: self.partials.map(|d| -d),
        }
    }
}

impl<const N: usize> Add<f64> for Gradient<N> {
    type Output = Self;
    #[inline]
    fn add(self, o: f64) -> Self {
        Gradient {
            value: self.value + o,
            partials: self.partials,
        }
    }
}

impl<const N: usize> Sub<f64> for Gradient<N> {
    type Output = Self;
    #[inline]
    fn sub(self, o: f64) -> Self {
        Gradient {
            value: self.value - o,
            partials: self.partials,
        }
    }
}

impl<const N: usize> Mul<f64> for Gradient<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: f64) -> Self {
        Gradient {
            value: self.value * o,
            partials: self.partials.map(|d| if d == ZERO { ZERO } else { d * o }),
        }
    }
}

impl<const N: usize> Div<f64> for Gradient<N> {
    type Output = Self;
    #[inline]
    fn div(self, o: f64) -> Self {
        Gradient {
            value: self.value / o,
            partials: self.partials.map(|d| if d == ZERO { ZERO } else { d / o }),
        }
    }
}

macro_rules! assign {
    ($atr:ident, $af:ident, $f:ident) => {
        impl<const N: usize> $atr for Gradient<N> {
            #[inline]
            fn $af(&mut self, o: Self) {
                *self = (*self).$f(o);
            }
        }
    };
}

assign!(AddAssign, add_assign, add);
assign!(SubAssign, sub_assign, sub);
assign!(MulAssign, mul_assign, mul);
assign!(DivAssign, div_assign, div);

impl<const N: usize> num_traits::Zero for Gradient<N> {
    fn zero() -> Self {
        Gradient::constant(ZERO)
    }
    fn is_zero(&self) -> bool {
        self.value == ZERO && self.partials.iter().all(|d| *d == ZERO)
    }
}

impl<const N: usize> num_traits::One for Gradient<N> {
    fn one() -> Self {
        Gradient::constant(Interval::point(1.0))
    }
}

impl<const N: usize> Scalar for Gradient<N> {
    #[inline]
    fn from_f64(v: f64) -> Self {
        Gradient::constant(Interval::point(v))
    }
    #[inline]
    fn value(&self) -> f64 {
        self.value.mid()
    }
    fn sqrt(self) -> Self {
        let v = self.value.sqrt();
        self.chain(v, Interval::point(0.5) / v)
    }
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.value.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    fn atan2(self, x: Self) -> Self {
        let y = self;
        let r2 = y.value.sq() + x.value.sq();
        Gradient {
            value: y.value.atan2(x.value),
            partials: std::array::from_fn(|i| {
                (x.value * y.partials[i] - y.value * x.partials[i]) / r2
            }),
        }
    }
    fn tanh(self) -> Self {
        let v = self.value.tanh();
        self.chain(v, -v.sq() + 1.0)
    }
    fn abs(self) -> Self {
        match self.value.sign() {
            Sign::Positive => self,
            Sign::Negative => -self,
            _ if self.value.lo >= 0.0 => self,
            _ if self.value.hi <= 0.0 => -self,
            _ => self.chain(self.value.abs(), Interval::new(-1.0, 1.0)),
        }
    }
    fn sign(&self) -> Sign {
        self.value.sign()
    }
    fn signum0(self) -> Self {
        let v = self.value.signum0();
        // A jump inside the box has no derivative bound.
        let d = if v.lo == v.hi { ZERO } else { Interval::ENTIRE };
        self.chain(v, d)
    }
    fn is_finite(&self) -> bool {
        self.value.is_finite()
    }
    fn sq(self) -> Self {
        self.chain(self.value.sq(), self.value * 2.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_value_form_is_tighter_than_natural_and_encloses() {
        // f(x) = x·(1 − x) over [0.4, 0.6]: natural evaluation [0.16, 0.36], true [0.24, 0.25].
        let x = Interval::new(0.4, 0.6);
        let f = |v: Gradient<1>| v * (-v + 1.0);
        let over = f(Gradient::variable(x, 0));
        let c = 0.5;
        let at_c = f(Gradient::constant(Interval::point(c))).value;
        let mv = over.mean_value(at_c, &[x], &[c]);
        assert!(over.value.lo <= 0.16 + 1e-12 && over.value.hi >= 0.36 - 1e-12);
        assert!(mv.width() < 0.5 * over.value.width(), "{mv:?} vs {over:?}");
        for k in 0..=20 {
            let v = 0.4 + 0.01 * k as f64;
            assert!(mv.contains(v * (1.0 - v)));
        }
        // Derivatives enclose the pointwise ones (f' = 1 − 2x over [0.4, 0.6]).
        assert!(over.partials[0].contains(0.2) && over.partials[0].contains(-0.2));
    }

    #[test]
    fn chain_rule_through_every_function() {
        let x = Interval::new(0.30, 0.31);
        let g = Gradient::<2>::variable(x, 0);
        let h = Gradient::<2>::variable(Interval::new(1.0, 1.01), 1);
        let f = (g.sq() + h.sq()).sqrt() * g.sin_cos().0 + h.atan2(g) + g.tanh().abs();
        let fv = |a: f64, b: f64| (a * a + b * b).sqrt() * a.sin() + b.atan2(a) + a.tanh().abs();
        let eps = 1e-7;
        for (a, b) in [(0.30, 1.0), (0.305, 1.005), (0.31, 1.01)] {
            assert!(f.value.contains(fv(a, b)));
            let d0 = (fv(a + eps, b) - fv(a - eps, b)) / (2.0 * eps);
            let d1 = (fv(a, b + eps) - fv(a, b - eps)) / (2.0 * eps);
            assert!(f.partials[0].lo - 1e-6 <= d0 && d0 <= f.partials[0].hi + 1e-6);
            assert!(f.partials[1].lo - 1e-6 <= d1 && d1 <= f.partials[1].hi + 1e-6);
        }
        let s = Gradient::<1>::variable(Interval::new(-1.0, 1.0), 0).signum0();
        assert!(!s.partials[0].is_finite());
    }
}
